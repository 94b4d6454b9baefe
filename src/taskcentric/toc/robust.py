"""``toc_robust``, the default method: configurations chosen for success under error.

TOC (dissertation 2.3) scores a configuration set for the person where they are
estimated to be and relies on safety margins and TC-manipulability to make the
choice hold when the person and the robot are elsewhere; the dissertation names
an explicit robustness term as future work (2.5.2, 5.2.1). Measured here, TOC's
objective has many optima within 1e-4 of each other whose Monte Carlo success
ranges from 0 to 95 % (issue 8), so the score alone cannot pick a robust one.

``toc_robust`` keeps TOC's search and adds what the Monte Carlo evaluation asks:

1. **Candidates.** TOC's CMA-ES search on the optimization (inflated) models, as
   the dissertation's, keeping each generation's best member of every run (the
   search's archive); a diverse dozen of them, best score first, are the
   candidates (:func:`diverse_candidates`), and every pair also as its two singles.
2. **Screening on the exact models.** Each candidate is scored by its expected
   *success* -- every goal reached -- over ``K`` (``--robust-samples``) fixed draws
   of the room's error model (person offsets, one base error per configuration;
   common random numbers for every candidate), on the exact (test) geometry,
   every draw of every candidate in one batched reach evaluation
   (:class:`SuccessEstimator`). A stage of the evaluation is one configuration and
   one value of the free parameters and evaluates only the goals no earlier stage
   reached.
3. **Refinement, one configuration at a time.** Short CMA-ES runs move one
   configuration with the others fixed (what they reach in each draw computed
   once), maximizing the estimate (success, plus smaller terms for the fraction
   of goals reached and for JLWKI, which break its plateaus): the best single;
   then, for two configurations, every other screened single tried as its
   partner where the single fails, the best refined beside it and the single
   again beside that; and the best screened pair, each of its two in turn.
   Steps 2 and 3 run as two chains (:data:`CHAINS`): one on draws of the true error
   model, one on draws with its sigmas x 1.5, which show the failures of a set
   that succeeds 90-95 % of the time within a few dozen draws (32 true draws of
   such a set all succeed one time in ten, leaving nothing to improve).
4. **Selection on held-out draws.** Both chains' best screened and refined sets
   (pairs also as their singles) are scored on ``VALIDATION_SAMPLES`` fresh draws
   of another stream and the best is kept; a second configuration is kept only
   when it adds at least ``PAIR_MARGIN`` success. The draws of steps 2-4 come
   from the search seed, never from the evaluation's trial seed.

The first version of ``toc_robust`` (issue 4) ranked by the expected TOC score on
the inflated models over 8 draws and refined nothing: 497 s per task, and worse
than TOC on two tasks. Moving the robust part onto the exact models, the
redundancy of a partner configuration and the staged evaluation are what this
version changed; the figures are in the README.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cma
import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import Scene
from taskcentric.tasks.spec import TaskSpec
from taskcentric.toc import EFFORT_NAMES, ROBUST_SAMPLES
from taskcentric.toc.montecarlo import ERROR_MODELS, error_sigmas
from taskcentric.toc.scoring import SetScore, TocScorer
from taskcentric.toc.search import SearchResult, TocSearch, cma_bounds

FloatArray = NDArray[np.float64]

VALIDATION_SAMPLES = 128  # held-out draws that choose the final set
N_CANDIDATES = 12  # diverse archive members screened
N_FINALISTS = 4  # best screened candidates that go on to the held-out draws unrefined
ACCURACY_WEIGHT = 0.25  # objective: success + 0.25 accuracy + 0.02 JLWKI
MANIP_WEIGHT = 0.02
PAIR_MARGIN = 0.02  # success a second configuration must add to be kept
SEARCH_STREAM, VALIDATION_STREAM = 0x70B57, 0x7A11D
BASE_KEYS = ("base_x", "base_y", "base_theta")


def check_samples(samples: object) -> None:
    """``--robust-samples``: a whole number of draws >= 2."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InvalidInputError("--robust-samples", samples, "a whole number >= 2")


@dataclass(frozen=True)
class ErrorDraws:
    """``K`` draws of an error model: person offsets and one base error per slot.

    ``person`` ``(K, P)`` offsets of ``person_names``; ``base`` ``(K, slots, 3)``
    errors of (x, y, theta). Draw 0 is not special: every draw is random.
    """

    person_names: tuple[str, ...]
    person: FloatArray
    base: FloatArray

    @property
    def k(self) -> int:
        return int(self.person.shape[0])

    @classmethod
    def sample(cls, scene: Scene, k: int, *, seed: int, stream: int, slots: int = 2,
               error_model: str = "dissertation", scale: float = 1.0) -> ErrorDraws:
        if error_model not in ERROR_MODELS:
            raise InvalidInputError("error model", error_model, choices=ERROR_MODELS)
        sig_person, sig_b = error_sigmas(scene, **ERROR_MODELS[error_model])
        rng = np.random.default_rng([abs(int(seed)), int(stream), int(seed < 0)])
        person = rng.normal(size=(k, len(sig_person))) * np.array(list(sig_person.values()))
        base = rng.normal(size=(k, slots, 3)) * sig_b
        return cls(tuple(sig_person), person * scale, base * scale)


@dataclass(frozen=True)
class RobustScore:
    """A set's estimate over draws: ``success`` (fraction of draws reaching every
    goal), ``accuracy`` (mean fraction of goals reached), ``manip`` (mean weighted
    JLWKI of the reached goals), ``value`` (the objective) and ``per_draw`` success."""

    success: float
    accuracy: float
    manip: float
    value: float
    per_draw: NDArray[np.bool_]


class SuccessEstimator:
    """Expected success of configuration sets on a scene under fixed error draws.

    Args:
        scene: the scene to test on (the exact variant for the method).
        task: the task.
        draws: the error draws (common to every set scored).
        arm: which arm (default: the task's).
        nominal: where the person is estimated to be (default: nominal values).
    """

    def __init__(self, scene: Scene, task: TaskSpec, draws: ErrorDraws, *,
                 arm: str | None = None, nominal: Mapping[str, float] | None = None) -> None:
        # the person where estimated: what the draws perturb, and the error-free case
        self.scorer = TocScorer(scene, task, arm=arm, uncontrollable=nominal)
        self.draws = draws
        self.weights = np.asarray(task.weights, dtype=float)
        base = {n: p.default for n, p in scene.parameters.items() if p.role == "uncontrollable"}
        base.update(nominal or {})
        self.person = np.array([base[n] for n in draws.person_names]) + draws.person
        self.n_evaluations = 0

    def score_sets(self, sets: Sequence[Sequence[Mapping[str, float]]],
                   prior: tuple[NDArray[np.bool_], FloatArray] | None = None,
                   first_slot: int = 0) -> list[RobustScore]:
        """The estimate of each set; ``prior`` (reached and JLWKI per draw and goal, as
        :meth:`reach` returns) is what configurations outside the sets already reach,
        and the sets' configurations take the base errors from ``first_slot`` on."""
        reached, manip = self.reach(sets, prior, first_slot)
        out = []
        for i in range(len(sets)):
            ok = reached[i].all(axis=1)
            succ, acc = float(ok.mean()), float(reached[i].mean())
            pm = float(np.mean((manip[i] * reached[i]) @ self.weights))
            out.append(RobustScore(succ, acc, pm,
                                   succ + ACCURACY_WEIGHT * acc + MANIP_WEIGHT * pm, ok))
        return out

    def reach(self, sets: Sequence[Sequence[Mapping[str, float]]],
              prior: tuple[NDArray[np.bool_], FloatArray] | None = None,
              first_slot: int = 0) -> tuple[NDArray[np.bool_], FloatArray]:
        """Reached ``(sets, K, goals)`` and the JLWKI of the stage that reached each.

        Every draw of every set, in stages: a stage is one configuration slot and one
        value of the free parameters (e.g. the person's head angle), and evaluates only
        the goals no earlier stage (nor ``prior``) reached, all draws of all sets in one
        batch."""
        d, sc = self.draws, self.scorer
        for cs in sets:
            if not 1 <= len(cs) <= d.base.shape[1] - first_slot:
                raise InvalidInputError("configs", len(cs),
                                        f"1 to {d.base.shape[1] - first_slot} configurations")
        n_goals = self.weights.shape[0]
        reached = np.zeros((len(sets), d.k, n_goals), dtype=bool)
        manip = np.zeros((len(sets), d.k, n_goals))
        if prior is not None:
            reached |= prior[0]
            manip += prior[1]
        person = [dict(zip(d.person_names, row.tolist())) for row in self.person]
        for slot in range(max((len(cs) for cs in sets), default=0)):
            for free in sc.free_grid:
                free_values = dict(zip(sc.free_names, free))
                cases, owners = [], []
                for i, cs in enumerate(sets):
                    if slot >= len(cs):
                        continue
                    c = cs[slot]
                    for t in range(d.k):
                        todo = ~reached[i, t]
                        if not todo.any():
                            continue
                        values = {**sc._nominal, **c, **person[t], **free_values}
                        for j, key in enumerate(BASE_KEYS):
                            values[key] = float(c[key] + d.base[t, first_slot + slot, j])
                        self.n_evaluations += 1
                        goals, _, placed = sc.place(values)
                        if placed != "ok":
                            continue
                        idx = np.flatnonzero(todo)
                        cases.append(sc.evaluator.case(goals[idx]))
                        owners.append((i, t, idx))
                for (i, t, idx), res in zip(owners, sc.evaluator.evaluate_many(cases)):
                    reached[i, t, idx] |= res.reached
                    manip[i, t, idx] = np.maximum(manip[i, t, idx], res.jlwki)
        return reached, manip


def diverse_candidates(search: TocSearch, result: SearchResult, n: int
                       ) -> list[tuple[str, list[dict[str, float]]]]:
    """Up to ``n`` candidate sets: the search's chosen set and each run's best first,
    then archive members by score, each at least 5 % of the bounds' span (in every
    variable's own scale) from those already taken."""
    span = np.where(search.upper > search.lower, search.upper - search.lower, 1.0)
    out: list[tuple[str, list[dict[str, float]]]] = [("toc", list(result.configs))]
    seen: list[FloatArray] = []

    def norm(configs: Sequence[Mapping[str, float]]) -> FloatArray:
        return np.concatenate([[c[k] for k in search.names] for c in configs]) / np.tile(
            span, len(configs))

    def far(v: FloatArray) -> bool:
        return all(len(s) != len(v) or np.max(np.abs(s - v)) > 0.05 for s in seen)

    seen.append(norm(result.configs))
    for r in result.runs:
        cs = search.decode(r.x)
        v = norm(cs)
        if far(v):
            seen.append(v)
            out.append((r.label, cs))
    best_reach = max((a[1] for a in search.archive), default=0.0)
    ranked = sorted(search.archive, key=lambda a: (a[1] >= best_reach - 1e-9, a[0]), reverse=True)
    for score, _, x in ranked:
        if len(out) >= n:
            break
        cs = search.decode(x)
        v = norm(cs)
        if far(v):
            seen.append(v)
            out.append((f"archive/{score:.4f}", cs))
    return out[:n]


@dataclass(frozen=True)
class Chain:
    """One screening-and-refining chain: its draws' ``scale`` (times the error model's
    sigmas) and its CMA-ES settings; ``sigma0`` is in TOC's per-variable standard
    deviations."""

    scale: float = 1.0
    sigma0: float = 0.25
    popsize: int = 10
    maxiter: int = 12
    patience: int = 4  # generations without a better set before a run stops


# Two chains, measured on the study's 17 pairs (paper budget, seed 0, 200 trials):
# true sigmas and steps of 0.25 std alone: pooled 95.9 %, worst pair 86.0 % (bed
# wiping the mouth 88 %); sigmas x 1.5 and steps of 0.1 std alone: 96.4 %, worst
# 69.5 % (cleaning legs, which the inflated draws rank wrongly); both, choosing on
# the held-out draws of the true model: the README's figures.
CHAINS = (Chain(1.0, 0.25), Chain(1.5, 0.1))
# ``--effort thorough``: the same chains with larger refinement runs (popsize 16, up
# to 30 generations, patience 8), about 2.5x the default's time on a hard pair;
# measured on the tall heavy man cleaning the arms in the bed: 69 % -> 97.5 %
EFFORTS = dict(zip(EFFORT_NAMES, (
    CHAINS, (Chain(1.0, 0.25, 16, 30, 8), Chain(1.5, 0.1, 16, 30, 8)))))


class RobustToc:
    """The ``toc_robust`` pipeline around a plain TOC search (see the module doc).

    Args:
        search: the plain TOC search (optimization scene, its bounds and seed).
        exact: the exact scene the estimates are made on.
        task: the task.
        samples: draws of each chain that screen and refine.
        max_configs: the largest set (1 or 2).
        error_model: the error model to hold under (``ERROR_MODELS``).
        nominal: where the person is estimated to be.
        chains: the screening-and-refining chains.
    """

    def __init__(self, search: TocSearch, exact: Scene, task: TaskSpec, *,
                 samples: int = ROBUST_SAMPLES, max_configs: int = 2,
                 error_model: str = "dissertation", nominal: Mapping[str, float] | None = None,
                 arm: str | None = None, chains: Sequence[Chain] = CHAINS,
                 progress: Callable[[int, str], None] | None = None) -> None:
        check_samples(samples)
        if not chains:
            raise InvalidInputError("chains", chains, "at least one chain")
        self.search, self.exact, self.task = search, exact, task
        self.max_configs = max_configs
        self.progress = progress
        seed = search.seed
        mk = dict(slots=max_configs, error_model=error_model)
        self.chains = [
            (ch, SuccessEstimator(
                exact, task, ErrorDraws.sample(exact, samples, seed=seed,
                                               stream=SEARCH_STREAM + i, scale=ch.scale, **mk),
                arm=arm, nominal=nominal))
            for i, ch in enumerate(chains)]
        self.valid = SuccessEstimator(
            exact, task, ErrorDraws.sample(exact, VALIDATION_SAMPLES, seed=seed,
                                           stream=VALIDATION_STREAM, **mk),
            arm=arm, nominal=nominal)

    def refine(self, chain: Chain, train: SuccessEstimator,
               configs: Sequence[Mapping[str, float]], slot: int, label: str
               ) -> list[dict[str, float]]:
        """A short CMA-ES run moving configuration ``slot`` of ``configs`` (the others
        fixed: what they reach in each draw is computed once) to maximize ``train``'s
        estimate of the whole set."""
        s = self.search
        others = [c for j, c in enumerate(configs) if j != slot]
        prior = _prior(train, others)
        lo, hi = s.lower, s.upper
        x0 = np.clip([configs[slot][k] for k in s.names], lo, hi)
        opts = {"popsize": chain.popsize, "maxiter": chain.maxiter,
                "CMA_stds": s.stds(1).tolist(), "bounds": cma_bounds(lo, hi),
                "seed": (s.seed * 7919 + sum(map(ord, label))) % (2**31 - 1) + 1,
                "verbose": -9, "verb_log": 0, "verb_disp": 0, "tolfun": 1e-4,
                "tolflatfitness": 3}
        es = cma.CMAEvolutionStrategy(x0.tolist(), chain.sigma0, opts)
        n = len(configs)
        best = (_values(train, [configs[slot]], prior, n)[0], dict(configs[slot]))
        stale = 0
        while not es.stop() and stale < chain.patience:
            stale += 1
            X = es.ask()
            cands = [s.decode(np.clip(x, lo, hi))[0] for x in X]
            values = _values(train, cands, prior, n)
            for c, v in zip(cands, values):
                if v > best[0] + 1e-9:
                    best, stale = (v, c), 0
            es.tell(X, [-v for v in values])
            if self.progress:
                self.progress(s.evaluations + train.n_evaluations, f"refine/{label}")
            if best[0] >= 1.0 + ACCURACY_WEIGHT:  # every draw succeeds
                break
        out = [dict(c) for c in configs]
        out[slot] = dict(best[1])
        return out

    def _chain(self, chain: Chain, train: SuccessEstimator,
               cands: list[tuple[str, list[dict[str, float]]]], tag: str
               ) -> list[tuple[str, list[dict[str, float]]]]:
        """One chain's finalists: its best screened candidates and its refined sets."""
        screened = train.score_sets([cs for _, cs in cands])
        order = sorted(range(len(cands)), key=lambda i: (-screened[i].value, len(cands[i][1])))
        finals = [cands[i] for i in order[:N_FINALISTS]]
        singles = [i for i in order if len(cands[i][1]) == 1]
        pairs = [i for i in order if len(cands[i][1]) == 2]

        def refine(cs, slot, label):
            return self.refine(chain, train, cs, slot, f"{tag}/{label}")

        if singles:
            label, cs = cands[singles[0]]
            single = refine(cs, 0, "single")
            finals.append((f"{tag}/refined/{label}", single))
            partners = [cands[j][1][0] for j in singles[1:]]
            if partners and self.max_configs >= 2:
                # a second configuration where the best single fails: every other
                # screened single tried as its partner (only the goals and draws the
                # single misses are evaluated), the best refined, then the single
                # refined again beside it
                values = _values(train, partners, _prior(train, single), 2)
                pair = [single[0], partners[int(np.argmax(values))]]
                pair = refine(refine(pair, 1, "partner"), 0, "partner_back")
                finals.append((f"{tag}/refined_pair/{label}", pair))
        if pairs and (not singles or screened[pairs[0]].value > screened[singles[0]].value):
            label, cs = cands[pairs[0]]
            finals.append((f"{tag}/refined/{label}",
                           refine(refine(cs, 0, "pair_a"), 1, "pair_b")))
        for label, cs in list(finals):  # a refined pair's singles, too
            if len(cs) == 2 and "refined" in label:
                finals += [(f"{label}[{j}]", [cs[j]]) for j in range(2)]
        return finals

    def run(self, result: SearchResult) -> tuple[SearchResult, dict[str, Any]]:
        """From TOC's search result to the robust choice, with what decided it."""
        t0 = time.perf_counter()
        cands = diverse_candidates(self.search, result, N_CANDIDATES)
        # every pair is also tried as its two singles (a second configuration must earn
        # its place on held-out draws)
        for label, cs in list(cands):
            if len(cs) == 2:
                cands += [(f"{label}[{j}]", [cs[j]]) for j in range(2)]
        finals: list[tuple[str, list[dict[str, float]]]] = []
        for i, (chain, train) in enumerate(self.chains):
            finals += self._chain(chain, train, cands, f"chain{i}")
        t_refine = time.perf_counter()
        val = self.valid.score_sets([cs for _, cs in finals])
        key = [v.value - PAIR_MARGIN * (len(cs) - 1) for v, (_, cs) in zip(val, finals)]
        best = max(range(len(finals)), key=lambda i: (key[i], -len(finals[i][1]), -i))
        label, configs = finals[best]
        v = val[best]
        # the result's score, reach and per-configuration goals are on the exact
        # models the choice was made on, the person where estimated: a set chosen
        # there may reach less on the inflated optimization models
        nominal = self.valid.scorer.score_sets([configs])[0]
        reason = (f"{len(configs)} configuration(s) of candidate {label}: success in "
                  f"{100 * v.success:.1f} % of {self.valid.draws.k} held-out draws of the error "
                  f"model on the exact models (goals reached {100 * v.accuracy:.1f} %), best of "
                  f"{len(finals)} finalists of {len(self.chains)} chains from {len(cands)} "
                  "candidates")
        score = SetScore(nominal.score, nominal.reachability, nominal.manipulability,
                         tuple(range(len(configs))), nominal.subset_scores, nominal.per_config)
        exact_evals = sum(t.n_evaluations for _, t in self.chains) + self.valid.n_evaluations
        info = {
            "samples": self.chains[0][1].draws.k,
            "chains": [dataclasses.asdict(c) for c, _ in self.chains],
            "validation_samples": self.valid.draws.k,
            "chosen": label,
            "expected_success": v.success,
            "expected_accuracy": v.accuracy,
            "candidates": [{"label": lb, "n_configs": len(cs)} for lb, cs in cands],
            "finalists": [{"label": lb, "n_configs": len(cs), "success": sv.success,
                           "accuracy": sv.accuracy} for (lb, cs), sv in zip(finals, val)],
            "exact_evaluations": exact_evals,
            "seconds": time.perf_counter() - t0,
            "seconds_screen_refine": t_refine - t0,
            "seconds_validate": time.perf_counter() - t_refine,
        }
        out = dataclasses.replace(result, configs=[dict(c) for c in configs], score=score,
                                  reason=reason, evaluations=result.evaluations + exact_evals)
        return out, info


def _prior(train: SuccessEstimator, others: Sequence[Mapping[str, float]]
           ) -> tuple[NDArray[np.bool_], FloatArray] | None:
    """What fixed configurations reach in each of ``train``'s draws, each with the base
    error of its own slot (a moving configuration takes the next slot)."""
    if not others:
        return None
    r, m = train.reach([list(others)])
    return r[0], m[0]


def _values(train: SuccessEstimator, moving: Sequence[Mapping[str, float]], prior,
            n: int) -> list[float]:
    """``train``'s objective of each configuration taking the last slot of an ``n``-set
    whose other configurations reach ``prior``."""
    return [v.value for v in train.score_sets([[c] for c in moving], prior, n - 1)]
