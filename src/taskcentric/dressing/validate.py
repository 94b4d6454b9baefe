"""The plan checked in cloth simulation before it is handed out: the outer level's last step.

The optimizer (:mod:`taskcentric.dressing.optimize`) calls an arm pose feasible when
the policy's feasibility classifier does, and the classifier was learned from
pulls on the 50th-percentile model with the policy run open loop. The plan is
executed on the participant's own arm with the closed-loop controller of §9 and
with involuntary arm motion (:mod:`taskcentric.dressing.execution`). So before
a plan is written, each of its subtasks is run in cloth simulation the way it
will be executed, and a pose that fails is replaced by the optimizer's next-best
one (the original validated its plans in simulation too, dissertation §4.4.3).

For each subtask of the best sequence, in execution order, the candidates are
the middle level's best pose and its ``alternatives`` (other poses the robot
reached, best first, at least ``Budget.alternative_separation_deg`` apart; when
those are too few, as in the narrow region the gown's stretch leaves a second
arm, the best pose's neighbours that far along one angle), each refined as the
best one is (:func:`taskcentric.dressing.optimize.finish_candidate`).
A candidate is run in ``trials`` trials of that arm's sleeve through the arm's
subtasks chosen so far and the candidate (one continuous simulation, as
execution runs it): one without arm motion, the rest with ``arm_motion_deg`` of
it. The first candidate that succeeds in every trial is kept; if none does, the
one with the most successes (the optimizer's order breaks ties) is kept and the
next sequence (by the outer level's total) is tried, up to ``max_sequences``;
the best validated one wins, or, if none validates, the one with the most
successful trials.

The trials draw their randomness from ``SeedSequence([seed, VALIDATION_INDEX + i])``,
a stream disjoint from the trials of ``taskcentric dressing simulate`` (indices
0, 1, ...), so the validation does not see the trials a plan is later judged by.
For a second arm, the gown's stretch is re-checked against the first arm's
validated last waypoint (a candidate that breaks it is infeasible).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from taskcentric.dressing.execution import (
    ExecutionPlan,
    PlannedSubtask,
    TrialRecord,
    _init_worker,
    _trial_job,
    failure_counts,
)
from taskcentric.dressing.optimize import (
    PSI,
    Budget,
    Feasibility,
    SubtaskResult,
    finish_candidate,
    stop_pool,
)
from taskcentric.dressing.policy import Waypoint
from taskcentric.errors import InvalidInputError

VALIDATION_INDEX = 1_000_000
"""Validation trial ``i`` is seeded by ``SeedSequence([seed, VALIDATION_INDEX + i])``."""
Progress = Callable[[str], None]


@dataclass(frozen=True)
class ValidationSettings:
    """How hard a plan is checked in cloth simulation.

    Attributes:
        trials: per candidate pose (the first without arm motion); 0 turns validation off.
        arm_motion_deg: the other trials' involuntary arm motion [deg].
        candidates: poses tried per subtask, the optimizer's best included.
        max_sequences: subtask sequences tried, best total first.
    """

    trials: int = 12
    arm_motion_deg: float = 5.0
    candidates: int = 6
    max_sequences: int = 3

    def __post_init__(self) -> None:
        for name, lo, hi in (("trials", 0, 200), ("candidates", 1, 50),
                             ("max_sequences", 1, 8)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InvalidInputError(f"validation {name}", v,
                                        f"a whole number in [{lo}, {hi}]")
        a = self.arm_motion_deg
        if not isinstance(a, int | float) or not math.isfinite(a) or not 0 <= a <= 45:
            raise InvalidInputError("validation arm_motion_deg", a, "an angle in [0, 45] deg")


VALIDATION = {"quick": ValidationSettings(trials=1, candidates=2, max_sequences=1),
              "paper": ValidationSettings()}
"""The default validation of each optimization budget."""


def planned(r: SubtaskResult) -> PlannedSubtask:
    """A subtask result as execution runs it (its tool waypoints in the person frame)."""
    wps = tuple(Waypoint(T[:3, 3].copy(), T[:3, :3].copy(), lab)
                for T, lab in zip(r.person_T_tool, r.labels, strict=True))
    return PlannedSubtask(r.side, r.subtask, tuple(float(v) for v in r.q_deg),  # type: ignore[arg-type]
                          wps)


class _Trials:
    """Validation trials of one arm's chain of subtasks, in processes, cached by chain."""

    def __init__(self, participant, settings: ValidationSettings, seed: int, workers: int
                 ) -> None:
        self.participant, self.s, self.seed = participant, settings, int(seed)
        self.cache: dict[tuple, tuple[int, int, list[TrialRecord]]] = {}
        self.simulations = 0
        self.pool = None
        if workers > 1 and settings.trials > 1:
            self.pool = cf.ProcessPoolExecutor(max_workers=min(workers, settings.trials),
                                               initializer=_init_worker,
                                               mp_context=mp.get_context("fork"))

    def close(self, cancel: bool = False) -> None:
        if self.pool is not None:
            if cancel:
                stop_pool(self.pool)
            else:
                self.pool.shutdown(wait=True)
            self.pool = None

    @staticmethod
    def key(chain: Sequence[SubtaskResult]) -> tuple:
        return tuple((r.side, r.subtask, tuple(np.round(r.q_deg, 3)),
                      tuple(np.round(r.person_T_tool[:, :3, 3], 4).ravel())) for r in chain)

    def run(self, chain: Sequence[SubtaskResult]) -> tuple[int, int, list[TrialRecord]]:
        """(successes, trials run, records) of the chain; stops at the first failure."""
        k = self.key(chain)
        if k in self.cache:
            return self.cache[k]
        ep = ExecutionPlan(self.participant, tuple(planned(r) for r in chain), "validation")
        jobs = [(ep, VALIDATION_INDEX + i, 0.0 if i == 0 else float(self.s.arm_motion_deg),
                 self.seed, None, None) for i in range(self.s.trials)]
        recs: list[TrialRecord] = []
        if self.pool is None:
            for j in jobs:
                recs.append(_trial_job(j))
                if not recs[-1].success:
                    break
        else:
            futs = [self.pool.submit(_trial_job, j) for j in jobs]
            seen: set[int] = set()
            for f in cf.as_completed(futs):
                seen.add(id(f))
                recs.append(f.result())
                if not recs[-1].success:
                    for g in futs:
                        g.cancel()
                    break
            for g in futs:  # the ones already running when a trial failed: count them too
                if id(g) not in seen and not g.cancelled():
                    recs.append(g.result())
        self.simulations += len(recs)
        ok = sum(r.success for r in recs)
        out = (ok, len(recs), recs)
        self.cache[k] = out
        return out


def _fp(r: SubtaskResult) -> tuple[float, ...]:
    return tuple(float(v) for v in np.round(r.last_waypoint(), 3))


def _failure(recs: list[TrialRecord]) -> str:
    return next(iter(failure_counts(recs)), "")


def validate(participant, ranked: Sequence[tuple[str, float, Sequence[SubtaskResult]]],
             feasibility: Feasibility, *, budget: Budget, seed: int, workers: int,
             settings: ValidationSettings, progress: Progress | None = None
             ) -> tuple[str, tuple[SubtaskResult, ...], float, dict]:
    """Check the best sequences of ``ranked`` ((label, total, subtasks) best first) in cloth
    simulation and return the chosen (label, subtasks, total, report); see the module
    docstring."""
    from taskcentric.dressing.robot_scene import DressingScene

    t0 = time.perf_counter()
    scene: DressingScene | None = None
    trials = _Trials(participant, settings, seed, workers)
    finished: dict[tuple, SubtaskResult] = {}

    def say(msg: str) -> None:
        if progress:
            progress(f"validation: {msg}")

    def candidates(r: SubtaskResult, fp: tuple[float, ...] | None):
        """The subtask's candidates, refined lazily: (rank, result)."""
        nonlocal scene
        same_fp = fp is None or r.fixed_point is None or \
            tuple(np.round(r.fixed_point, 3)) == fp
        if same_fp:
            yield 0, r
        pool = [] if same_fp else [(r.score, r.q_deg, (*r.base, r.torso))]
        pool += list(r.alternatives)
        for i, (_, q, bt) in enumerate(pool[:settings.candidates - (1 if same_fp else 0)]):
            k = (r.side, r.subtask, tuple(np.round(q, 3)), fp)
            if k not in finished:
                if scene is None:
                    scene = DressingScene(participant)
                finished[k] = finish_candidate(
                    scene, r, q, bt, feasibility, budget=budget, seed=seed,
                    fixed_point=None if fp is None or r.fixed_point is None
                    else np.asarray(fp, float))
            yield i + (1 if same_fp else 0), finished[k]

    tried: list[dict] = []
    best_choice: tuple[tuple, str, tuple[SubtaskResult, ...], float, list[dict]] | None = None
    try:
        for label, _total, subs in list(ranked)[:settings.max_sequences]:
            say(f"sequence {label}")
            chosen: list[SubtaskResult] = []
            records: list[dict] = []
            all_ok, succ_total, run_total = True, 0, 0
            first_arm = subs[0].side
            first_fp: tuple[float, ...] | None = None
            for r in subs:
                if r.side != first_arm and first_fp is None:
                    first_fp = _fp(chosen[-1])
                fp = first_fp if r.side != first_arm else None
                prefix = [c for c in chosen if c.side == r.side]
                pick: tuple[tuple, int, SubtaskResult, tuple[int, int, list]] | None = None
                n_tried = 0
                for rank, c in candidates(r, fp):
                    n_tried += 1
                    if not c.feasible:
                        say(f"{r.side} {r.subtask} candidate {rank}: not feasible "
                            f"({c.why or 'rules or reach'})")
                        continue
                    ok, n, recs = trials.run([*prefix, c])
                    q = ", ".join(f"{v:.0f}" for v in c.q_deg)
                    say(f"{r.side} {r.subtask} candidate {rank} ({q}) deg: {ok}/{n} trials"
                        + ("" if ok == n else f", {_failure(recs)}"))
                    merit = (ok == n == settings.trials, ok / max(n, 1), -rank)
                    if pick is None or merit > pick[0]:
                        pick = (merit, rank, c, (ok, n, recs))
                    if ok == n == settings.trials:
                        break
                if pick is None:  # nothing feasible: keep the optimizer's choice, unchecked
                    c, rank, (ok, n) = r, 0, (0, 0)
                    all_ok = False
                else:
                    _, rank, c, (ok, n, _recs) = pick
                    all_ok &= ok == n == settings.trials
                succ_total += ok
                run_total += n
                chosen.append(c)
                records.append({"arm": c.side, "subtask": c.subtask, "candidate": rank,
                                "candidates_tried": n_tried, "successes": ok, "trials": n,
                                "validated": ok == n == settings.trials})
            total = PSI * len(chosen) + float(np.mean([c.score for c in chosen]))
            tried.append({"sequence": label, "validated": all_ok,
                          "successes": succ_total, "trials": run_total,
                          "total_score": round(total, 4)})
            merit = (all_ok, succ_total / max(run_total, 1), -len(tried))
            if best_choice is None or merit > best_choice[0]:
                best_choice = (merit, label, tuple(chosen), total, records)
            if all_ok:
                break
    except BaseException:
        trials.close(cancel=True)
        raise
    trials.close()
    assert best_choice is not None
    _, label, chosen_t, total, records = best_choice
    report = {"settings": asdict(settings), "validated": bool(best_choice[0][0]),
              "sequence": label, "subtasks": records, "sequences_tried": tried,
              "simulations": trials.simulations, "trial_index_from": VALIDATION_INDEX,
              "seconds": round(time.perf_counter() - t0, 2)}
    return label, chosen_t, total, report


def summary(report: dict) -> str:
    """One line about a validation report."""
    if not report:
        return "not validated in cloth simulation"
    subs = "; ".join(f"{s['arm']} {s['subtask']} {s['successes']}/{s['trials']}"
                     for s in report.get("subtasks", []))
    word = "validated" if report.get("validated") else "NOT validated"
    return (f"{word} in cloth simulation ({report.get('simulations', 0)} simulations, "
            f"{report.get('seconds', 0):.0f} s): {subs}")


__all__ = ["VALIDATION", "VALIDATION_INDEX", "ValidationSettings", "planned", "summary",
           "validate"]
