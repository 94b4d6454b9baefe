"""Chapter 4's confirmation: each plan executed with what its validation never saw.

A plan is chosen and validated in cloth simulation with the model's cloth
(:class:`~taskcentric.dressing.cloth.ClothParams`), the model's gown
(:class:`~taskcentric.dressing.garment.GownSpec`), the participant's modelled arm
and 5 deg of involuntary arm motion, and then executed under the same model with
other seeds. Here the person and the gown differ from the model, one perturbation
at a time and all at once (docs/PROTOCOL.md, issue 22):

``friction``
    cloth-on-skin friction times a draw in [0.7, 1.3].
``stretch``
    the sleeve's stretch stiffness times a draw in [0.7, 1.3]. The model keeps each
    edge's length by an equality constraint as stiff as MuJoCo integrates stably
    (solref time constant two steps); a stiffness ``k`` scales as the time constant's
    inverse square, so a draw ``s`` sets it to ``2 dt / sqrt(s)``. MuJoCo does not
    integrate a constraint stiffer than two steps (it clamps the time constant), so
    the draws above 1 run at the model's stiffness: only the softer half differs.
``bending``
    the model's sleeve has no bending stiffness at all; the perturbed sleeve has a
    fabric's, :data:`FABRIC_BENDING_NM` (0.05 gf cm^2/cm, a light woven shirting's
    Kawabata bending rigidity) times a draw in [0.7, 1.3], in MuJoCo's 2-D flex
    bending elasticity (which needs the discrete integrator, so the step differs
    too). The gap is larger than +-30 % of the model's: it is a fabric against none.
``gown_size``
    the sleeve's armhole and cuff circumference and its length times one draw in
    [0.7, 1.3] (a smaller or larger gown than the planner's).
``arm_dimensions``
    each arm's three lengths (upper arm, forearm, hand) and five radii (two of the
    upper arm, two of the forearm, the fist) each moved by a draw in +-1 cm, the two
    arms drawn apart (radii kept >= 0.8 cm); the plan's waypoints and poses stay those
    planned for the modelled arm.
``arm_motion_10deg``
    involuntary arm motion of 10 deg instead of the 5 deg validation used.
``all``
    every one of the above at once.

Each trial draws its perturbation from ``SeedSequence([seed, crc32(participant),
k, trial, 1])`` (``k`` the perturbation's index) and runs
:func:`~taskcentric.dressing.execution.run_trial` with a seed of its own; the
seed is :data:`taskcentric.protocol.MODEL_GAP_SEED`, never used before the run.

A trial's *arm fraction* is the field's measure (e.g. Wang et al., RSS 2023): for
each arm of the plan, the share of the arm's length (fingertip to shoulder) inside
the sleeve when that arm's pulling ended, 0 for an arm never started; the trial's is
the mean over the plan's arms.

Finished trials are appended to ``model_gap_trials.jsonl`` as they end, so a killed
run resumes where it stopped; ``model_gap.csv``, ``model_gap_trials.csv`` and
``model_gap.json`` are written at the end.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import sys
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from taskcentric.dressing.arm import ArmDimensions
from taskcentric.dressing.cloth import ClothParams
from taskcentric.dressing.execution import (
    ControllerParams,
    ExecutionPlan,
    TrialRecord,
    _init_worker,
    run_trial,
)
from taskcentric.dressing.garment import GownSpec
from taskcentric.dressing.participant import Participant

PERTURBATIONS = ("friction", "stretch", "bending", "gown_size", "arm_dimensions",
                 "arm_motion_10deg", "all")
KINDS = (*PERTURBATIONS, "matched")
"""Every kind of trial: the perturbations, then ``matched`` (no departure from the model:
5 deg of arm motion, the model's cloth, gown and arms), the matched-model figure under the
same seed and controller. A kind's index (which seeds its draws) never changes."""
SCALE_GAP = 0.30
"""Cloth friction, stretch stiffness, bending stiffness and gown size: a draw in 1 +- this."""
ARM_GAP_M = 0.01
"""Arm lengths and radii: a draw in +- this [m]."""
MIN_RADIUS_M = 0.008
MODEL_ARM_MOTION_DEG = 5.0
"""The involuntary motion validation and the matched-model execution used [deg]."""
GAP_ARM_MOTION_DEG = 10.0
FABRIC_BENDING_NM = 0.05 * 9.80665e-3 * 1e-4 / 1e-2
"""A light woven fabric's bending rigidity, 0.05 gf cm^2/cm (about 4.9e-6 N m)."""
TRIAL_COLUMNS = ("participant", "perturbation", "trial", "success", "arm_fraction", "failure",
                 "friction", "stretch_scale", "bending_stiffness_nm", "gown_scale",
                 "arm_motion_deg", "arm_deltas_cm", "wall_seconds")
SUMMARY_COLUMNS = ("participant", "perturbation", "trials", "success_rate", "arm_fraction_mean")
_ARM_FIELDS = ("upper_arm_length", "forearm_length", "hand_length", "upper_arm_radius_shoulder",
               "upper_arm_radius_elbow", "forearm_radius_elbow", "forearm_radius_wrist",
               "fist_radius")


@dataclass(frozen=True)
class Draw:
    """One trial's departure from the model (1 and 0 where it does not depart).

    Attributes:
        friction_scale, stretch_scale, gown_scale: factors on the model's.
        bending_stiffness: the sleeve's bending rigidity [N m] (the model: 0).
        arm_deltas: side -> the eight changes of :data:`_ARM_FIELDS` [m].
        arm_motion_deg: the involuntary motion's bound [deg].
    """

    friction_scale: float = 1.0
    stretch_scale: float = 1.0
    bending_stiffness: float = 0.0
    gown_scale: float = 1.0
    arm_deltas: Mapping[str, tuple[float, ...]] = dataclasses.field(default_factory=dict)
    arm_motion_deg: float = MODEL_ARM_MOTION_DEG

    def cloth(self, base: ClothParams | None = None) -> ClothParams:
        """The cloth settings of the trial."""
        p = base or ClothParams()
        edge = (2.0 * p.timestep / math.sqrt(self.stretch_scale)
                if self.stretch_scale != 1.0 else p.edge_timeconst)
        return dataclasses.replace(p, friction=p.friction * self.friction_scale,
                                   edge_timeconst=edge, bending_stiffness=self.bending_stiffness)

    def gown(self, base: GownSpec | None = None) -> GownSpec:
        """The gown of the trial."""
        g = base or GownSpec()
        s = self.gown_scale
        return dataclasses.replace(g, armhole_circumference=g.armhole_circumference * s,
                                   cuff_circumference=g.cuff_circumference * s,
                                   sleeve_length=g.sleeve_length * s)

    def person(self, p: Participant) -> Participant:
        """The participant with the drawn arms."""
        if not self.arm_deltas:
            return p
        arms = dict(p.arms)
        for side, d in self.arm_deltas.items():
            arms[side] = _moved_arm(arms[side], d)
        return dataclasses.replace(p, arms=arms)


def _moved_arm(a: ArmDimensions, d: Sequence[float]) -> ArmDimensions:
    def r(x: float) -> float:
        return max(MIN_RADIUS_M, x)

    return dataclasses.replace(
        a, upper_arm_length=a.upper_arm_length + d[0], forearm_length=a.forearm_length + d[1],
        hand_length=a.hand_length + d[2],
        upper_arm_radii=(r(a.upper_arm_radii[0] + d[3]), r(a.upper_arm_radii[1] + d[4])),
        forearm_radii=(r(a.forearm_radii[0] + d[5]), r(a.forearm_radii[1] + d[6])),
        fist_radius=r(a.fist_radius + d[7]))


def draw(perturbation: str, rng: np.random.Generator, sides: Sequence[str]) -> Draw:
    """The departure of one trial of ``perturbation`` (one of :data:`KINDS`)."""
    if perturbation not in KINDS:
        raise ValueError(f"unknown perturbation {perturbation!r}; known: {KINDS}")
    every = perturbation == "all"

    def scale() -> float:
        return float(rng.uniform(1.0 - SCALE_GAP, 1.0 + SCALE_GAP))

    kw: dict[str, Any] = {}
    if every or perturbation == "friction":
        kw["friction_scale"] = scale()
    if every or perturbation == "stretch":
        kw["stretch_scale"] = scale()
    if every or perturbation == "bending":
        kw["bending_stiffness"] = FABRIC_BENDING_NM * scale()
    if every or perturbation == "gown_size":
        kw["gown_scale"] = scale()
    if every or perturbation == "arm_dimensions":
        kw["arm_deltas"] = {s: tuple(float(x) for x in rng.uniform(-ARM_GAP_M, ARM_GAP_M,
                                                                   len(_ARM_FIELDS)))
                            for s in sides}
    if every or perturbation == "arm_motion_10deg":
        kw["arm_motion_deg"] = GAP_ARM_MOTION_DEG
    return Draw(**kw)


def arm_fraction(plan: ExecutionPlan, rec: TrialRecord) -> float:
    """The trial's mean over the plan's arms of the share of the arm inside the sleeve
    when its pulling ended (0 for an arm never started)."""
    fractions = []
    for side, _ in plan.arms():
        run = [s for s in rec.subtasks if s.arm == side and s.outcome != "not_run"]
        fractions.append(run[-1].dressed_fraction if run else 0.0)
    return float(np.mean(fractions)) if fractions else 0.0


def _failure(rec: TrialRecord) -> str:
    for s in rec.subtasks:
        if s.outcome not in ("success", "not_run"):
            return f"{s.arm} {s.subtask}: {s.outcome} ({s.reason})"
    return ""


def _seed(seed: int, name: str, *rest: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(seed), zlib.crc32(name.encode()), *map(int, rest)])


def jobs(plans: Mapping[str, ExecutionPlan], seed: int, trials_each: int = 10,
         trials_all: int = 20, kinds: Sequence[str] = PERTURBATIONS) -> list[dict[str, Any]]:
    """Every trial of the run (of the ``kinds`` asked for), each with its draw and seeds."""
    out = []
    for name, plan in plans.items():
        sides = [s for s, _ in plan.arms()]
        for k, pert in enumerate(KINDS):
            if pert not in kinds:
                continue
            run_seed = int(_seed(seed, name, k).generate_state(1)[0])
            for i in range(trials_all if pert in ("all", "matched") else trials_each):
                d = draw(pert, np.random.default_rng(_seed(seed, name, k, i, 1)), sides)
                out.append({"participant": name, "perturbation": pert, "trial": i,
                            "run_seed": run_seed, "draw": d})
    return out


def _trial(args: tuple[ExecutionPlan, dict[str, Any], ControllerParams | None]
           ) -> dict[str, Any]:
    plan, job, controller = args
    d: Draw = job["draw"]
    ep = ExecutionPlan(participant=d.person(plan.participant), subtasks=plan.subtasks,
                       source=plan.source)
    cloth = d.cloth()
    rec, _ = run_trial(ep, job["trial"], arm_motion_deg=d.arm_motion_deg, seed=job["run_seed"],
                       params=cloth, gown=d.gown(), controller=controller)
    return {"participant": job["participant"], "perturbation": job["perturbation"],
            "trial": job["trial"], "success": bool(rec.success),
            "arm_fraction": round(arm_fraction(ep, rec), 4), "failure": _failure(rec),
            "friction": round(cloth.friction, 4), "stretch_scale": round(d.stretch_scale, 4),
            "bending_stiffness_nm": float(f"{d.bending_stiffness:.4g}"),
            "gown_scale": round(d.gown_scale, 4), "arm_motion_deg": d.arm_motion_deg,
            "arm_deltas_cm": ";".join(f"{side}:" + ",".join(f"{100 * x:.2f}" for x in v)
                                      for side, v in d.arm_deltas.items()),
            "wall_seconds": rec.wall_seconds}


def _key(row: Mapping[str, Any]) -> tuple[str, str, int]:
    return (str(row["participant"]), str(row["perturbation"]), int(row["trial"]))


def read_finished(path: Path) -> dict[tuple[str, str, int], dict[str, Any]]:
    """The finished trials of an earlier run (a torn last line is ignored)."""
    done: dict[tuple[str, str, int], dict[str, Any]] = {}
    if not path.is_file():
        return done
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and {"participant", "perturbation", "trial"} <= row.keys():
            done[_key(row)] = row
    return done


def summarize(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per participant: one row per kind of trial and one ``pooled`` row over the model-gap
    trials (every kind but ``matched``)."""
    out = []
    names = list(dict.fromkeys(r["participant"] for r in rows))
    for name in names:
        mine = [r for r in rows if r["participant"] == name]
        groups = [(p, [r for r in mine if r["perturbation"] == p]) for p in KINDS]
        gap = [r for r in mine if r["perturbation"] != "matched"]
        for pert, rs in [*groups, ("pooled", gap)]:
            if not rs:
                continue
            out.append({"participant": name, "perturbation": pert, "trials": len(rs),
                        "success_rate": round(sum(bool(r["success"]) for r in rs) / len(rs), 4),
                        "arm_fraction_mean": round(float(np.mean([r["arm_fraction"]
                                                                  for r in rs])), 4)})
    return out


def _write_csv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    from taskcentric.fileio import atomic_output

    with atomic_output(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def run_model_gap(plans: Mapping[str, ExecutionPlan], out: str | Path, *, seed: int,
                  trials_each: int = 10, trials_all: int = 20, workers: int = 1,
                  progress: Callable[[int, int, dict[str, Any]], None] | None = None,
                  perturbations: Sequence[str] = PERTURBATIONS,
                  controller: ControllerParams | None = None) -> dict[str, Any]:
    """Run (or resume) the model-gap trials of ``plans`` (name -> plan) into ``out``.

    ``perturbations`` (a subset of :data:`KINDS`) and ``controller`` (default
    :class:`~taskcentric.dressing.execution.ControllerParams`, the plans' own) serve the
    comparison of designs on development seeds (``benchmarks/bench_model_gap_designs.py``).

    Returns the summary written to ``model_gap.json``: the settings, the per-participant
    rows of :func:`summarize` and the wall time of this invocation.
    """
    from taskcentric.fileio import atomic_write_text
    from taskcentric.provenance import source_commit

    commit = source_commit()  # the code this run loads now, not the tree's at its end
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log = out / "model_gap_trials.jsonl"
    done = read_finished(log)
    every = jobs(plans, seed, trials_each, trials_all, perturbations)
    todo = [j for j in every if _key(j) not in done]
    order = [_key(j) for j in every]
    total, t0 = len(order), time.perf_counter()
    torn = log.is_file() and log.stat().st_size > 0 and not log.read_bytes().endswith(b"\n")
    with log.open("a", encoding="utf-8") as f:
        if torn:  # a kill mid-line: the next row starts on a line of its own
            f.write("\n")
        def keep(row: dict[str, Any]) -> None:
            done[_key(row)] = row
            f.write(json.dumps(row) + "\n")
            f.flush()
            os.fsync(f.fileno())
            if progress:
                progress(len(done), total, row)

        args = [(plans[j["participant"]], j, controller) for j in todo]
        if workers <= 1:
            for a in args:
                keep(_trial(a))
        else:
            with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as ex:
                for fut in as_completed([ex.submit(_trial, a) for a in args]):
                    keep(fut.result())
    rows = [done[k] for k in order if k in done]
    summary = summarize(rows)
    _write_csv(out / "model_gap_trials.csv", TRIAL_COLUMNS, rows)
    _write_csv(out / "model_gap.csv", SUMMARY_COLUMNS, summary)
    info = {"seed": seed, "trials_each": trials_each, "trials_all": trials_all,
            "perturbations": list(perturbations), "scale_gap": SCALE_GAP,
            "arm_gap_m": ARM_GAP_M, "model_arm_motion_deg": MODEL_ARM_MOTION_DEG,
            "gap_arm_motion_deg": GAP_ARM_MOTION_DEG, "fabric_bending_nm": FABRIC_BENDING_NM,
            "controller": dataclasses.asdict(controller or ControllerParams()),
            "commit": commit, "computed_this_run": len(todo),
            "wall_seconds_this_run": round(time.perf_counter() - t0, 1),
            "trial_core_seconds": round(sum(float(r["wall_seconds"]) for r in rows), 1),
            "summary": summary}
    atomic_write_text(out / "model_gap.json", json.dumps(info, indent=1) + "\n")
    return info


def load_study_plans(plans_dir: str | Path, names: Sequence[str] | None = None
                     ) -> dict[str, ExecutionPlan]:
    """The Chapter 4 study's plans (``plans_dir/<participant>/plan.json``) of the built-in
    participants (or ``names``), in name order, parsed as ``dressing simulate`` parses a
    plan. They are the study's own outputs, read as they are: the committed ones predate
    plan.json's ``made_for`` record, so :func:`~taskcentric.dressing.plan_file.read_plan`'s
    checks are not made."""
    from taskcentric.dressing.execution import parse_plan
    from taskcentric.dressing.participant import builtin_participants
    from taskcentric.errors import InvalidInputError
    from taskcentric.fileio import read_json

    root = Path(plans_dir)
    out: dict[str, ExecutionPlan] = {}
    for name in names or builtin_participants():
        f = root / name / "plan.json"
        if not f.is_file():
            if names:
                raise InvalidInputError("participant", name,
                                        f"a participant with a plan under {root}")
            continue
        plan = read_json(f, kind="plan file")
        out[name] = parse_plan(plan, source=str(f), base_dir=f.parent)
    if not out:
        raise InvalidInputError("plans", str(root), "a folder of <participant>/plan.json "
                                "(the Chapter 4 study's plans/)")
    return out


def print_progress(done: int, total: int, row: Mapping[str, Any]) -> None:
    """One stderr line per finished trial."""
    ok = "ok" if row["success"] else f"FAILED {row['failure']}"
    print(f"[{done}/{total}] {row['participant']} {row['perturbation']} #{row['trial']}: "
          f"{ok}, arm {row['arm_fraction']:.2f} ({row['wall_seconds']:.0f} s)",
          file=sys.stderr, flush=True)
