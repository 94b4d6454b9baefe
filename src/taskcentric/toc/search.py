"""CMA-ES search for one or two configurations (pycma, ask/tell, seeded, silent).

Settings follow the original journal runs (original_system.md §4): sigma0 = 1
with per-variable standard deviations (max - min) / 8 ((max - min) / 16 for
the lateral base position y), population 40, up to 1000 iterations, tolfun
1e-3, tolx 5e-4, tolstagnation 100, maxstd 4, restarting with a doubled
population when a run stops without converging; one deliberate change, the
mean update CMA_cmean 1 instead of 0.25 (see ``SearchSettings.cmean``). Initial means put
x, torso and furniture at the middle of their bounds, and the base on each
side of the bed or chair (the room's ``robot.initial``).

The search for a task runs one single configuration from each side and, when
two are allowed, a pair initialised one on each side (the original,
``pair_start="sides"``, the default). ``"auto"`` adds a second pair started
where the two single runs ended when the first pair leaves goals unreached,
``"singles"`` runs only that one and ``"both"`` always runs both. The pair
landscape has many near-equal optima of very different robustness; measured on
shaving with seed 0, ``auto`` turned 7 of 8 goals into 8 of 8 (score 0.9032 ->
1.0335) but took 69 s instead of 42 s and its Monte Carlo success was 41.5 %,
so the default stays the original. It keeps the best set, and reports the score
of each run and of each subset.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import cma
import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.toc.scoring import SetScore, TocScorer, controllable_names

FloatArray = NDArray[np.float64]
Budget = Literal["quick", "paper"]


@dataclass(frozen=True)
class SearchSettings:
    """CMA-ES settings; ``paper`` is the original's, ``quick`` a short budget for CI."""

    popsize: int = 40
    maxiter: int = 1000
    tolfun: float = 1e-3
    tolfunhist: float = 1e-12
    tolx: float = 5e-4
    tolstagnation: int = 100
    maxstd: float = 4.0
    # The original ran CMA_cmean 0.25; pycma's default 1.0 reaches the same or a
    # better optimum in a third to half of the evaluations (measured: wiping the
    # mouth 1.0372 in 14k evaluations vs 1.0363 in 65k; shaving 1.0334 in 22k vs
    # 1.0333 in 51k), which is what brings a task under a minute.
    cmean: float = 1.0
    restarts: int = 1  # restarts with doubled population when a run does not converge
    max_evaluations: int = 100_000
    # stop as soon as a set scores this much (the IK baseline stops at full reach, 1.0)
    target: float | None = None

    @staticmethod
    def for_budget(budget: str) -> SearchSettings:
        if budget == "paper":
            return SearchSettings()
        if budget == "quick":
            # the standard mean update (cmean 1) converges in a fraction of the paper's
            # iterations: on wiping the mouth it finds the paper budget's optimum
            return SearchSettings(popsize=24, maxiter=120, tolfun=1e-3, restarts=0,
                                  max_evaluations=3_000, cmean=1.0)
        raise InvalidInputError("--budget", budget, choices=("quick", "paper"))


def cma_bounds(lower: FloatArray, upper: FloatArray) -> list[list[float]]:
    """pycma's ``bounds`` option; a variable fixed by its bounds gets a 2e-9 window,
    as pycma needs lower < upper."""
    fixed = upper - lower <= 0
    return [np.where(fixed, lower - 1e-9, lower).tolist(),
            np.where(fixed, upper + 1e-9, upper).tolist()]


CONVERGED = {"tolfun", "tolfunhist", "tolx", "tolstagnation", "conditioncov", "ftarget"}


@dataclass
class RunReport:
    """One CMA-ES run (with its restarts)."""

    label: str
    n_configs: int
    score: float
    reachability: float
    manipulability: float
    iterations: int
    evaluations: int
    stop: dict[str, object]
    x: list[float]


@dataclass
class SearchResult:
    """The chosen configurations and how they were chosen."""

    configs: list[dict[str, float]]
    score: SetScore
    runs: list[RunReport]
    evaluations: int
    seconds: float
    reason: str
    names: list[str] = field(default_factory=list)


class TocSearch:
    """Search configurations for a scorer's task.

    Args:
        scorer: the :class:`TocScorer` (its scene is configured by every evaluation).
        bounds: parameter name -> (lo, hi) overriding the scene's bounds (user
            constraints: e.g. head rest >= 55 deg, one side of the bed only).
        settings: CMA-ES settings.
        seed: the run's seed (each run derives its own from it).
        progress: called as ``progress(done_evaluations, label)`` after each generation.
    """

    def __init__(
        self,
        scorer: TocScorer,
        *,
        bounds: Mapping[str, tuple[float, float]] | None = None,
        settings: SearchSettings | None = None,
        seed: int = 0,
        progress: Callable[[int, str], None] | None = None,
        pair_start: str = "sides",
    ) -> None:
        if pair_start not in ("sides", "singles", "both", "auto"):
            raise InvalidInputError("pair_start", pair_start,
                                    choices=("sides", "singles", "both", "auto"))
        self.pair_start = pair_start
        self.scorer = scorer
        self.scene = scorer.scene
        self.names = controllable_names(self.scene)
        self.settings = settings or SearchSettings()
        self.seed = int(seed)
        self.progress = progress
        lo = np.array([self.scene.parameters[n].bounds[0] for n in self.names], dtype=float)
        hi = np.array([self.scene.parameters[n].bounds[1] for n in self.names], dtype=float)
        for name, (a, b) in (bounds or {}).items():
            if name not in self.names:
                raise InvalidInputError("bound on", name, choices=self.names)
            i = self.names.index(name)
            if a > b:
                raise InvalidInputError(f"bounds of {name}", (a, b), "lower <= upper")
            lo[i], hi[i] = max(lo[i], a), min(hi[i], b)
            if lo[i] > hi[i]:
                raise InvalidInputError(
                    f"bounds of {name}",
                    (a, b),
                    f"a range overlapping the room's [{self.scene.parameters[name].bounds[0]}, "
                    f"{self.scene.parameters[name].bounds[1]}]",
                )
        self.lower, self.upper = lo, hi
        self.evaluations = 0
        # each generation's best member of every run: (score, reachability, x), the
        # candidates a robust selection ranks (many optima score within 1e-4 of each
        # other and differ widely in robustness)
        self.archive: list[tuple[float, float, FloatArray]] = []

    # ----------------------------------------------------------------- helpers
    def initial_means(self) -> list[FloatArray]:
        """One initial configuration per side (the room's ``robot.initial``)."""
        mid = 0.5 * (self.lower + self.upper)
        out = []
        key = {"base_x": "x", "base_y": "y", "base_theta": "theta", "torso": "torso"}
        for init in self.scene.room.robot.initial or ({},):
            x0 = mid.copy()
            for n, k in key.items():
                if k in init:
                    i = self.names.index(n)
                    x0[i] = float(np.clip(init[k], self.lower[i], self.upper[i]))
            out.append(x0)
        return out

    def stds(self, n_configs: int) -> FloatArray:
        """CMA-ES's per-variable standard deviations of ``n_configs`` configurations."""
        r = self.upper - self.lower
        s = r / 8.0
        s[self.names.index("base_y")] = r[self.names.index("base_y")] / 16.0
        s = np.where(s > 0, s, 1e-9)
        return np.tile(s, n_configs)

    def decode(self, x: Sequence[float]) -> list[dict[str, float]]:
        d = len(self.names)
        x = np.asarray(x, dtype=float)
        return [dict(zip(self.names, x[k * d : (k + 1) * d].tolist())) for k in range(len(x) // d)]

    # ----------------------------------------------------------------- one run
    def run(self, x0: FloatArray, label: str, sigma0: float = 1.0) -> tuple[RunReport, SetScore]:
        """One CMA-ES run (plus restarts with doubled population if not converged)."""
        n_configs = len(x0) // len(self.names)
        lower = np.tile(self.lower, n_configs)
        upper = np.tile(self.upper, n_configs)
        best: tuple[float, FloatArray, SetScore] | None = None
        iterations = 0
        stop: dict[str, object] = {}
        popsize = self.settings.popsize
        evals_start = self.evaluations
        # each run its own stream, derived from the search seed and the run's label
        seed = (self.seed * 1000 + sum(ord(c) for c in label)) % (2**31 - 1) + 1
        for attempt in range(self.settings.restarts + 1):
            opts = cma.CMAOptions()
            opts.set(
                {
                    "popsize": popsize,
                    "maxiter": self.settings.maxiter,
                    "tolfun": self.settings.tolfun,
                    "tolfunhist": self.settings.tolfunhist,
                    "tolx": self.settings.tolx,
                    "tolstagnation": self.settings.tolstagnation,
                    "maxstd": self.settings.maxstd,
                    "CMA_cmean": self.settings.cmean,
                    "CMA_stds": self.stds(n_configs).tolist(),
                    "bounds": cma_bounds(lower, upper),
                    "seed": seed + attempt,
                    "ftarget": -np.inf if self.settings.target is None else -self.settings.target,
                "verbose": -9,
                    "verb_log": 0,
                    "verb_disp": 0,
                    "maxfevals": max(
                        1, self.settings.max_evaluations - (self.evaluations - evals_start)
                    ),
                }
            )
            es = cma.CMAEvolutionStrategy(np.asarray(x0, dtype=float).tolist(), sigma0, opts)
            while not es.stop():
                X = es.ask()
                XS = [np.clip(x, lower, upper) for x in X]
                scores = self.scorer.score_sets([self.decode(xs) for xs in XS])
                self.evaluations += len(X)
                f = []
                for xs, sc in zip(XS, scores):
                    f.append(-sc.score)
                    if best is None or sc.score > best[0]:
                        best = (sc.score, xs.copy(), sc)
                g = int(np.argmin(f))
                self.archive.append((scores[g].score, scores[g].reachability, XS[g].copy()))
                es.tell(X, f)
                iterations += 1
                if self.progress:
                    self.progress(self.evaluations, label)
            stop = dict(es.stop())
            if CONVERGED & set(stop) or self.evaluations - evals_start >= (
                self.settings.max_evaluations
            ):
                break
            popsize *= 2
        assert best is not None
        score, x, sc = best
        report = RunReport(
            label,
            n_configs,
            score,
            sc.reachability,
            sc.manipulability,
            iterations,
            self.evaluations - evals_start,
            {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in stop.items()},
            x.tolist(),
        )
        return report, sc

    # ----------------------------------------------------------------- the search
    def search(self, max_configs: int = 2) -> SearchResult:
        """Singles from each side, then (``max_configs >= 2``) a pair; keep the best set."""
        if max_configs not in (1, 2):
            raise InvalidInputError("--max-configs", max_configs, "1 or 2")
        t0 = time.perf_counter()
        means = self.initial_means()
        runs: list[RunReport] = []
        candidates: list[tuple[SetScore, list[dict[str, float]]]] = []
        for i, x0 in enumerate(means):
            rep, sc = self.run(x0, f"single_{i}")
            runs.append(rep)
            candidates.append((sc, self.decode(rep.x)))
        if max_configs >= 2 and len(means) >= 1:
            # the original's pair: one configuration initialised on each side
            pair0 = np.concatenate([means[0], means[-1] if len(means) > 1 else means[0]])
            starts = [("pair", pair0, 1.0)] if self.pair_start in ("sides", "both", "auto") else []
            for label, x0, sigma0 in starts:
                rep, sc = self.run(x0, label, sigma0)
                runs.append(rep)
                configs = self.decode(rep.x)
                candidates.append((sc, [configs[i] for i in sc.used]))
            best_reach = max(c[0].reachability for c in candidates)
            warm = self.pair_start in ("singles", "both") or (
                self.pair_start == "auto" and best_reach < 1.0)
            if warm and len(runs) >= 2:
                # a second pair started where the two sides' single runs ended, with a
                # smaller step: a restart for when the first left goals unreached
                x0 = np.concatenate([np.asarray(runs[0].x), np.asarray(runs[1].x)])
                rep, sc = self.run(x0, "pair_from_singles", 0.5)
                runs.append(rep)
                configs = self.decode(rep.x)
                candidates.append((sc, [configs[i] for i in sc.used]))
        # the best set; ties go to fewer configurations (earlier candidates)
        best_sc, best_cfg = max(candidates, key=lambda c: c[0].score)
        singles = [c for c in candidates if len(c[1]) == 1]
        best_single = max(singles, key=lambda c: c[0].score)[0].score if singles else -math.inf
        if len(best_cfg) == 2:
            reason = (
                f"two configurations: together they score {best_sc.score:.4f} "
                f"(reach {best_sc.reachability:.3f}) against {best_single:.4f} for the "
                f"best single configuration"
            )
        else:
            pair_score = next(
                (
                    c[0].subset_scores.get((0, 1))
                    for c in candidates
                    if c[0].subset_scores.get((0, 1)) is not None
                ),
                None,
            )
            reason = (
                f"one configuration: it scores {best_sc.score:.4f} (reach "
                f"{best_sc.reachability:.3f})"
                + (
                    f"; the best pair together scored {pair_score:.4f}, not more"
                    if pair_score is not None
                    else ""
                )
            )
        return SearchResult(
            best_cfg, best_sc, runs, self.evaluations, time.perf_counter() - t0, reason, self.names
        )
