"""The Chapter 4 study: TOORAD in simulation, beside dissertation §4.4.

``taskcentric reproduce chapter4 [--budget quick|paper] [--workers K] --out DIR``
runs, in simulation, what Chapter 4 reports and what its system could not measure:

* Fig. 4.4: outcomes of the sleeve-pulling policy over the forearm's angle from
  the horizontal x the tool's offset above the forearm's axis
  (:mod:`taskcentric.dressing.fig44`; ``fig_4_4.png``, ``fig_4_4.csv``);
* the policy's feasibility space: the shipped labelled simulations and the
  classifier the optimizer uses (:mod:`taskcentric.dressing.feasibility`), its
  accuracy re-measured here on the shipped held-out simulations
  (``feasibility.json``);
* for every built-in participant: ``taskcentric dressing plan`` (the three-level
  optimization; ``plans/<name>/plan.json``, pictures, ``instructions.html``),
  the plan's nominal execution in cloth simulation (``cloth_success``), and
  its execution with involuntary arm motion of :data:`ARM_MOTION_DEG` over
  ``trials`` trials (``execution_success_rate``); ``participants.csv``. The plan
  is read back as ``dressing simulate`` reads one
  (:func:`taskcentric.dressing.plan_file.read_plan`), so a plan the study runs is
  one that command would run (a plan marked infeasible stops the study, naming it);

then ``report.md`` beside the dissertation's results. The report leads with the
confirmation run when its files are in the folder: the plans executed under a model gap
(``model_gap.csv`` and ``model_gap_trials.csv``, :mod:`taskcentric.dressing.model_gap`,
seed :data:`taskcentric.protocol.MODEL_GAP_SEED`), beside the matched-model figures of this
development run; and it ends with the design changes made after looking at the study's
results (:data:`HISTORY`). Each participant's
finished result is written to ``plans/<name>/result.json`` at once, so a killed
study reruns only the participants that are missing; a folder resumed with
another budget or seed is refused.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from taskcentric import __version__
from taskcentric.errors import InvalidInputError, TaskcentricError
from taskcentric.provenance import source_commit

ARM_MOTION_DEG = 5.0
"""The issue's involuntary arm motion during execution [deg]."""
METHOD = 3
"""The study's method (1: plans unchecked; 2: plans validated in cloth simulation, rings
around a bent elbow counted; 3: feasibility labels on the execution's 24-point mesh, 12
validation trials): a folder written by another is refused, not mixed."""
PARTICIPANT_COLUMNS = ("participant", "sleeves", "sequence", "plan_seconds", "cloth_success",
                       "execution_success_rate", "trials", "max_force_n", "stops", "reach_min",
                       "feasible", "validated")
ACCURACY_TARGET = 0.95
"""The feasibility classifier's held-out accuracy target, each head."""
EXECUTION_TARGET = 0.90
"""Execution success per participant (matched model: each; model gap: pooled per participant)."""
ARM_FRACTION_TARGET = 0.90
"""The mean share of the arm dressed over the model-gap trials."""
PLAN_MINUTES_TARGET = 30.0
"""The plan time's target on this 2-core machine [min]."""
HEADLINE_SET = "test2"
"""The held-out set the classifier's headline figure is measured on: drawn after the
shipped design was chosen, never used to choose one (``test`` was used to compare designs)."""
HELD_OUT_ROLES = {
    "test": "the campaign's first set, on which designs A-F were compared",
    "test2": "the second set, drawn afterwards with its own seed after the shipped design was "
             "chosen; no design was chosen on it",
}
RADIUS_READINGS = {
    "radius_rule": "radius 7.5 deg, the original's rule (no labelled neighbour: feasible)",
    "radius_rule_strict": "radius 7.5 deg, our strict reading (no labelled neighbour: "
                          "infeasible; not the original's)",
}
"""The radius rules ``feasibility.json`` reports (its keys), as the report names them."""
DISSERTATION = {
    "participants_dressed": 4,
    "consecutive_successes_each": 4,
    "core_hours_per_participant": 190,
    "fig44_success_offset_m": 0.10,
    "sequence": "a single subtask (the whole arm) per sleeve, for all four participants",
}


@dataclass(frozen=True)
class StudySize:
    """What a budget runs: the Fig. 4.4 grid, the participants, the plan budget and trials."""

    fig44_angles: tuple[float, ...]
    fig44_z: tuple[float, ...]
    participants: tuple[str, ...] | None  # None: every built-in participant
    plan_budget: str
    trials: int


def budgets() -> dict[str, StudySize]:
    from taskcentric.dressing import fig44

    return {
        "quick": StudySize((-30.0, 0.0, 30.0), (0.04, 0.10), ("participant3",), "quick", 2),
        "paper": StudySize(fig44.ANGLES_DEG, fig44.Z_OFFSETS_M, None, "paper", 20),
    }


@dataclass(frozen=True)
class StudyResult:
    """Where the study wrote, and its rows."""

    out: Path
    participants: list[dict]
    feasibility: dict
    fig44: dict
    wall_seconds: float
    computed: int
    pending: tuple[str, ...] = ()
    """Built-in participants not computed yet (the report says it is partial)."""


@dataclass(frozen=True)
class DesignChange:
    """A design change made after looking at the study's results: one row of the report's
    "How this figure was reached" (figures quoted from the commits' reports and messages)."""

    change: str
    commit: str
    """The commit that made the change (short hash)."""
    prompted_by: str
    figure: str
    before: str
    after: str


HISTORY: tuple[DesignChange, ...] = (
    DesignChange(
        "the outcome's pierce test (a ring the arm's axis passes through is around the arm); "
        "each plan validated in cloth simulation (8 trials per candidate, the next-best pose "
        "when one fails)", "56f2ebf",
        "the first paper study (aebff01): 2 plans failing in cloth simulation; forearm pulls "
        "over elbows bent >= 100 deg judged 'wrapped'",
        "plans that succeed in cloth simulation; participants at >= 90 % execution",
        "4 of 6; 2 of 6 (aebff01)", "6 of 6; 4 of 6 (da50f4b, run at d4ad591)"),
    DesignChange(
        "feasibility labels re-simulated with the pierce test, 8 uncertainty rounds (design C; "
        "design B, shipped before, had 14, and designs A and B had been compared on the first "
        "held-out set)", "54c61d9", "row 1's outcome rule changed the labels",
        "learned classifier, whole arm, first held-out set (150 poses)",
        "91.3 % (design B, f59314d)", "89.3 % (design C, 54c61d9)"),
    DesignChange(
        "validation candidates filled with the best pose's neighbours 8 deg away when a subtask "
        "has fewer than 5 reached alternatives", "18e5ba2",
        "participant1 failed validation (left whole_arm 7/8) and 4 of 20 execution trials "
        "(da50f4b)", "participant1's execution; participants at >= 90 % execution",
        "16/20; 4 of 6 (da50f4b)", "20/20; 5 of 6 (97270db, participant1 re-run at 18e5ba2)"),
    DesignChange(
        "feasibility labels on the execution's 24-point cloth instead of the 16-point mesh "
        "(design D, shipped)", "7af6113",
        "the whole-arm classifier at 89.3 % on the first held-out set (target 95 %); the "
        "16-point labels disagreed with the 24-point cloth the plans run on",
        "learned classifier on the first held-out set, forearm / whole arm",
        "97.3 / 89.3 % (design C, 54c61d9)", "98.0 / 94.7 % (design D, f6e40ac)"),
    DesignChange(
        "plan validation: 12 cloth-simulation trials per candidate instead of 8 (paper budget; "
        "the study's method 3)", "b58ce06",
        "participant6's upper-arm pose passed 8 validation trials, then failed 3 of 20 "
        "execution trials (da50f4b)", "participant6's execution; participants at >= 90 % "
        "execution", "17/20; 5 of 6 (97270db)",
        "20/20 re-planned alone on the same labels (docs/chapter4/validation12, 97270db); "
        "6 of 6 in the next whole study (2549f59, on row 4's labels too)"),
    DesignChange(
        "a second held-out set (300 uniformly random poses, its own seed), pooled with the "
        "first in the reports", "b3b7e9c",
        "the first set's whole-arm figure 94.7 % (142 of 150), one pose short of the 95 % "
        "target", "learned classifier, whole arm",
        "94.7 % on the first set (f6e40ac)",
        "96.0 % pooled over 450 poses; 96.7 % on the second set alone (b3b7e9c)"),
    DesignChange(
        "the radius baseline read as the original ran it (a pose is rejected only when a "
        "labelled neighbour within 7.5 deg is bad) instead of ours (no neighbour: infeasible); "
        "the classifier's headline on the second held-out set alone", "6294442",
        "issue 22: 89 % of the held-out poses have no labelled neighbour within 7.5 deg",
        "radius rule, pooled held-out, forearm / whole arm",
        "24.0 / 26.2 % (our strict reading)", "83.6 / 80.9 % (the original's reading)"),
)
"""The design changes made after looking at the Chapter 4 study's results, oldest first
(``git log -- src/taskcentric/dressing docs/chapter4``); an empty commit: not committed yet."""


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _check_settings(out: Path, settings: dict) -> None:
    """Refuse a folder a study with other settings wrote."""
    from taskcentric.fileio import atomic_write_text

    path = out / "study.json"
    old = _read_json(path)
    if old is not None:
        diff = [k for k in settings if old.get(k) != settings[k]]
        if diff:
            raise InvalidInputError(
                "--out", str(out), "an empty folder or one this study wrote with the same "
                + ", ".join(f"{k} (it has {old.get(k)!r}, not {settings[k]!r})" for k in diff))
        return
    atomic_write_text(path, json.dumps(settings, indent=2) + "\n")


def run_fig44(out: Path, size: StudySize, workers: int,
              progress: Callable[[str], None] | None = None) -> dict:
    """Fig. 4.4 into ``out`` (reused when its CSV holds the same grid)."""
    from taskcentric.dressing import fig44

    csv_path = out / "fig_4_4.csv"
    want = {(float(a), 0.0, float(z)) for a in size.fig44_angles for z in size.fig44_z}
    rows = None
    if csv_path.exists():
        try:
            old = fig44.read_csv(csv_path)
        except (OSError, ValueError, KeyError):
            old = []
        if {(r["angle_deg"], r["y_m"], r["z_m"]) for r in old} == want:
            rows = old
    if rows is None:
        rows = fig44.run_grid(size.fig44_angles, size.fig44_z, (0.0,), workers=workers,
                              progress=(lambda k, n, _r: progress(f"Fig. 4.4 {k}/{n}"))
                              if progress else None)
        fig44.write_csv(rows, csv_path)
    fig44.plot(rows, out / "fig_4_4.png")
    return fig44.summary(rows)


def _held_out(model, test) -> dict:
    """Accuracy of ``model``'s two heads on the held-out poses ``test``, measured now; for a
    radius rule also the share of poses with no labelled neighbour and the accuracy on the
    others."""
    import numpy as np

    from taskcentric.dressing.feasibility import RadiusRule

    out = {}
    for head, subtask in (("forearm", "forearm"), ("whole", "whole_arm")):
        y = test.labels(head)
        pred = model.feasible(subtask, test.q)
        tp, tn = int((pred & y).sum()), int((~pred & ~y).sum())
        d = {"accuracy": round(float((pred == y).mean()), 4), "correct": int((pred == y).sum()),
             "balanced_accuracy": round(0.5 * (tp / max(1, int(y.sum()))
                                               + tn / max(1, int((~y).sum()))), 4),
             "n": int(len(y)), "feasible_share": round(float(np.mean(y)), 4),
             "precision": round(tp / max(1, int(pred.sum())), 4)}
        clf = model.heads[head]
        if isinstance(clf, RadiusRule):
            some = clf.neighbour_counts(test.q).all > 0
            d["no_neighbour_share"] = round(float(np.mean(~some)), 4)
            d["with_neighbour"] = {"n": int(some.sum()), "accuracy": round(
                float((pred == y)[some].mean()), 4) if some.any() else None}
        out[head] = d
    return out


def _rule_figures(model, sets: dict, pooled) -> dict:
    """One rule's figures on each held-out set and pooled; ``accuracy`` is the headline
    set's (:data:`HEADLINE_SET`; the pooled figure when the data have no such set)."""
    per = {k: _held_out(model, t) for k, t in sets.items() if len(t.q)}
    both = _held_out(model, pooled)
    head = HEADLINE_SET if HEADLINE_SET in per else "pooled"
    return {"headline_set": head,
            "accuracy": {h: v["accuracy"] for h, v in (per.get(head) or both).items()},
            "accuracy_pooled": {h: v["accuracy"] for h, v in both.items()},
            "held_out_sets": per, "held_out_pooled": both}


def feasibility_report() -> dict:
    """The shipped feasibility data and classifier (``feasibility.json``): the model's
    summary, and each rule's accuracy re-measured on the shipped held-out simulations
    (splits ``test`` and ``test2``: uniformly random poses of the domain, never trained
    on), per set and pooled. ``accuracy`` is the headline: the set :data:`HEADLINE_SET`
    alone (the other was used to compare designs); ``accuracy_pooled`` both. The rules:
    the learned classifier, the radius rule as the original ran it (``radius_rule``) and
    our strict reading of it (``radius_rule_strict``)."""
    from taskcentric.dressing.feasibility import (
        HELD_OUT_SPLITS,
        labelled_set,
        load_feasibility,
        read_labels,
        shipped_path,
    )

    learned = load_feasibility(rule="learned")
    s = dict(learned.summary())
    rows = read_labels(shipped_path())
    sets = {k: labelled_set(rows, k) for k in HELD_OUT_SPLITS}
    pooled = labelled_set(rows, HELD_OUT_SPLITS)
    s.update(_rule_figures(learned, sets, pooled))
    s["held_out_roles"] = {k: HELD_OUT_ROLES.get(k, "") for k in s["held_out_sets"]}
    for key, rule in (("radius_rule", "radius"), ("radius_rule_strict", "radius_strict")):
        try:
            m = load_feasibility(rule=rule)
            s[key] = {**m.summary(), "reading": RADIUS_READINGS[key],
                      **_rule_figures(m, sets, pooled)}
        except TaskcentricError as e:
            s[key] = {"error": str(e)}
    s["flip"] = learned.meta.get("flip")
    s["campaign"] = {k: learned.meta.get(k) for k in ("command", "version", "unit")}
    for key in ("simulations", "classifier", "accuracy"):
        if key not in s:
            raise TaskcentricError(f"the feasibility summary lacks {key!r}")
    return s


def run_participant(name: str, out: Path, size: StudySize, seed: int, workers: int,
                    progress: Callable[[str], None] | None = None) -> dict:
    """Plan, nominal execution and trials with arm motion for one participant."""
    from taskcentric.cli import main
    from taskcentric.dressing.execution import failure_counts, simulate_plan
    from taskcentric.dressing.plan_file import read_plan
    from taskcentric.fileio import atomic_write_text

    pdir = out / "plans" / name
    done = _read_json(pdir / "result.json")
    if done is not None and done.get("trials") == size.trials:
        return done
    if progress:
        progress(f"{name}: planning")
    rc = main(["dressing", "plan", "--participant", name, "--budget", size.plan_budget,
               "--seed", str(seed), "--workers", str(workers), "--out", str(pdir)])
    if rc == 1:
        raise TaskcentricError(f"dressing plan for {name} found no feasible plan (see "
                               f"{pdir / 'plan.json'}); the study stops rather than simulate it")
    if rc != 0:
        raise TaskcentricError(f"dressing plan for {name} exited {rc}")
    plan, parsed = read_plan(pdir / "plan.json")
    if progress:
        progress(f"{name}: nominal execution")
    nominal = simulate_plan(parsed, trials=1, arm_motion_deg=0.0, seed=seed, workers=1)
    if progress:
        progress(f"{name}: {size.trials} trials with {ARM_MOTION_DEG:g} deg of arm motion")
    ex = simulate_plan(parsed, trials=size.trials, arm_motion_deg=ARM_MOTION_DEG, seed=seed,
                       workers=workers)
    subs = plan["subtasks"]
    row = {
        "participant": name,
        "sleeves": "+".join(dict.fromkeys(s["arm"] for s in subs)),
        "sequence": plan.get("sequence") or " -> ".join(f"{s['arm']} {s['subtask']}"
                                                        for s in subs),
        "plan_seconds": round(float(plan["plan_seconds"]), 1),
        "cloth_success": bool(nominal.success_rate == 1.0),
        "execution_success_rate": round(float(ex.success_rate), 4),
        "trials": int(ex.trials),
        "max_force_n": round(float(ex.max_force_n), 3),
        "stops": int(ex.stops),
        "reach_min": round(min(float(s["reach"]) for s in subs), 3),
        "feasible": all(bool(s["feasible"]) for s in subs),
        "execution_seconds": round(float(getattr(ex, "seconds", 0.0)), 1),
        "validated": bool((plan.get("validation") or {}).get("validated", False)),
        "validation": {k: v for k, v in (plan.get("validation") or {}).items()
                       if k in ("simulations", "seconds", "subtasks", "sequences_tried")},
        "failures": failure_counts(ex.records),
        "commit": source_commit(),
    }
    atomic_write_text(pdir / "result.json", json.dumps(row, indent=2) + "\n")
    return row


def run_study(out: str | Path, *, budget: str = "paper", seed: int = 0, workers: int = 1,
              progress: Callable[[str], None] | None = None, command: str = "") -> StudyResult:
    """The whole study into ``out`` (see the module docstring)."""
    from taskcentric.dressing.participant import builtin_participants
    from taskcentric.fileio import atomic_write_text, output_dir

    sizes = budgets()
    if budget not in sizes:
        raise InvalidInputError("--budget", budget, choices=tuple(sizes))
    size = sizes[budget]
    out = output_dir(str(out))
    _check_settings(out, {"budget": budget, "seed": seed, "version": __version__,
                          "method": METHOD})
    t0 = time.perf_counter()
    fig = run_fig44(out, size, workers, progress)
    feas = feasibility_report()
    atomic_write_text(out / "feasibility.json", json.dumps(feas, indent=2) + "\n")
    names = list(size.participants or builtin_participants())
    rows: list[dict] = []
    computed = 0
    res = StudyResult(out, rows, feas, fig, 0.0, 0)  # (no participants: nothing to run)
    for k, name in enumerate(names):
        had = (out / "plans" / name / "result.json").exists()
        rows.append(run_participant(name, out, size, seed, workers, progress))
        computed += 0 if had else 1
        # the table and the report after each participant: an interrupted run shows
        # what it finished (and the same command resumes it)
        res = StudyResult(out, list(rows), feas, fig, time.perf_counter() - t0, computed,
                          tuple(names[k + 1:]))
        _write_tables(res, budget=budget, seed=seed, command=command, trials=size.trials)
    return res


def _write_tables(res: StudyResult, *, budget: str, seed: int, command: str, trials: int
                  ) -> None:
    """``participants.csv`` and ``report.md`` of the participants finished so far."""
    from taskcentric.fileio import atomic_write_text

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(PARTICIPANT_COLUMNS), extrasaction="ignore")
    w.writeheader()
    for r in res.participants:
        w.writerow(r)
    atomic_write_text(res.out / "participants.csv", buf.getvalue())
    atomic_write_text(res.out / "report.md", report(res, budget=budget, seed=seed,
                                                    command=command, trials=trials))


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _met(ok: bool) -> str:
    return "met" if ok else "not met"


def _kn(k: int, n: int) -> str:
    return f"{k}/{n}"


def _reaches(k: int, n: int, target: float) -> bool:
    """``k`` of ``n`` is at or above the share ``target`` (no float edge at 72 of 80)."""
    return n > 0 and k >= math.ceil(round(target * n, 9))


# ---------------------------------------------------------------------- the model gap
@dataclass(frozen=True)
class ModelGapRun:
    """The confirmation run's files in a study folder (:func:`read_model_gap`).

    Attributes:
        summary: ``model_gap.csv``'s rows, one per participant and perturbation (its
            ``pooled`` and ``matched`` rows left out), with ``trials`` (int) and
            ``success_rate`` (float).
        trials: ``model_gap_trials.csv``'s model-gap rows with ``success`` (bool) and
            ``arm_fraction`` (float); empty when the file is absent.
        matched: its ``matched`` rows (the model itself under the same seed and
            controller, ``dressing model-gap --kinds``): not part of the gap's figures.
        seed: the run's seed (``model_gap.json``'s; :data:`protocol.MODEL_GAP_SEED` when
            the folder has no such file, see ``seed_recorded``).
        seed_recorded: whether ``model_gap.json`` recorded the seed.
        commit: the commit that ran it (``model_gap.json``), or ``None``.
    """

    summary: tuple[dict, ...]
    trials: tuple[dict, ...]
    seed: int
    seed_recorded: bool
    commit: str | None
    matched: tuple[dict, ...] = ()


def _bool(v: str) -> bool:
    if str(v).strip().lower() in ("1", "true", "yes"):
        return True
    if str(v).strip().lower() in ("0", "false", "no", ""):
        return False
    raise ValueError(f"not a yes/no value: {v!r}")


def read_model_gap(out: str | Path) -> ModelGapRun | None:
    """The model-gap run in the folder ``out``, or ``None`` when ``model_gap.csv`` is not
    there. A malformed file raises :class:`~taskcentric.errors.ModelFileError`."""
    from taskcentric.errors import ModelFileError
    from taskcentric.protocol import MODEL_GAP_SEED

    out = Path(out)
    path = out / "model_gap.csv"
    if not path.is_file():
        return None
    summary, trials, matched = [], [], []
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            for r in csv.DictReader(fh):
                if r["perturbation"] in ("pooled", "matched"):
                    continue
                summary.append({**r, "trials": int(r["trials"]),
                                "success_rate": float(r["success_rate"]),
                                "arm_fraction_mean": float(r["arm_fraction_mean"])})
        path = out / "model_gap_trials.csv"
        if path.is_file():
            with path.open(newline="", encoding="utf-8") as fh:
                for r in csv.DictReader(fh):
                    row = {**r, "trial": int(r["trial"]), "success": _bool(r["success"]),
                           "arm_fraction": float(r["arm_fraction"]),
                           "failure": r.get("failure") or ""}
                    (matched if r["perturbation"] == "matched" else trials).append(row)
    except (OSError, KeyError, ValueError, TypeError) as e:
        raise ModelFileError(str(path), f"not a model-gap table ({type(e).__name__}: {e})"
                             ) from None
    info = _read_json(out / "model_gap.json") or {}
    seed = info.get("seed")
    return ModelGapRun(tuple(summary), tuple(trials),
                       int(seed) if seed is not None else MODEL_GAP_SEED, seed is not None,
                       info.get("commit"), tuple(matched))


def _span(shares: list[float]) -> str:
    """"a %" or "a %-b %" (lowest to highest), "n/a" for none."""
    if not shares:
        return "n/a"
    lo, hi = _pct(min(shares)), _pct(max(shares))
    return lo if lo == hi else f"{lo}-{hi}"


def _model_gap_lines(out: Path, rows: list[dict], seed: int) -> list[str]:
    """The section "Execution under a model gap (confirmation)", the report's lead."""
    import numpy as np

    from taskcentric.dressing.participant import builtin_participants
    from taskcentric.errors import ModelFileError
    from taskcentric.evaluation.study import wilson_interval
    from taskcentric.protocol import MODEL_GAP_SEED, protocol

    head = ["## Execution under a model gap (confirmation)", ""]
    try:
        run = read_model_gap(out)
    except ModelFileError as e:
        return head + [f"The confirmation run's files cannot be read: {e}. The figures below "
                       "are development figures (the matched model).", ""]
    if run is None:
        return head + [f"Not run yet: this folder has no `model_gap.csv` (the confirmation, "
                       f"execution seed {MODEL_GAP_SEED}, `protocol.MODEL_GAP_SEED`). Every "
                       "figure below is a development figure: the plans executed with the "
                       "model they were planned and validated on.", ""]
    confirm = run.seed == MODEL_GAP_SEED
    registered = [c for c in protocol("chapter4").confirmations if c.seed == run.seed]
    names = list(dict.fromkeys([r["participant"] for r in run.summary]
                               + [t["participant"] for t in run.trials]))
    perts = list(dict.fromkeys(r["perturbation"] for r in run.summary))
    cell = {(r["participant"], r["perturbation"]): r for r in run.summary}
    mine = {n: [t for t in run.trials if t["participant"] == n] for n in names}
    dev = {r["participant"]: r for r in rows}
    # pooled per participant: over its trials when the trial table is there
    pooled: dict[str, tuple[int, int]] = {}
    for n in names:
        if mine[n]:
            pooled[n] = (sum(t["success"] for t in mine[n]), len(mine[n]))
        else:
            cs = [r for r in run.summary if r["participant"] == n]
            pooled[n] = (sum(round(r["success_rate"] * r["trials"]) for r in cs),
                         sum(r["trials"] for r in cs))
    counts = sorted({r["trials"] for r in run.summary if r["perturbation"] != "all"})
    n_all = sorted({r["trials"] for r in run.summary if r["perturbation"] == "all"})
    lines = head + [
        ("**Confirmation run**" if confirm else f"**Not the confirmation**: this run's seed "
         f"{run.seed} is not the registered confirmation seed {MODEL_GAP_SEED}; the run")
        + f": execution seed {run.seed}" + (" (`protocol.MODEL_GAP_SEED`; a confirmation is "
                                            "run once, after the method is frozen, and reported "
                                            "whatever it shows: `taskcentric.protocol`)"
                                            if confirm else "")
        + (f", frozen at `{registered[0].frozen_at}`" if registered else "")
        + (f", computed at `{run.commit}`" if run.commit else "")
        + (". " if run.seed_recorded else " (the folder has no `model_gap.json`; the seed is "
           "the protocol's). ")
        + "Each plan of the development run below is executed with the cloth, the gown or "
        "the person unlike the model it was planned and validated on, one perturbation at a "
        "time and all at once (`model_gap.csv`, `model_gap_trials.csv` with every trial's "
        "drawn parameters); "
        + (f"{'/'.join(map(str, counts))} trials per perturbation" if counts else "")
        + (f"{', ' if counts else ''}{'/'.join(map(str, n_all))} for `all`" if n_all else "")
        + ".", ""]
    if confirm and not registered:
        lines += ["The run is not yet listed in `protocol.PROTOCOLS['chapter4']`.", ""]
    # the two files agree?
    if run.trials:
        off = []
        for (n, pert), r in cell.items():
            ts = [t for t in mine.get(n, []) if t["perturbation"] == pert]
            k = sum(t["success"] for t in ts)
            if len(ts) != r["trials"] or k != round(r["success_rate"] * r["trials"]):
                off.append(f"{n} {pert} ({_kn(round(r['success_rate'] * r['trials']), r['trials'])}"
                           f" in `model_gap.csv`, {_kn(k, len(ts))} in the trials)")
        if off:
            lines += ["**The two files disagree** for " + "; ".join(off) + "; the pooled "
                      "figures and the arm fractions below are from the trials.", ""]
    builtin = list(builtin_participants())
    missing = [n for n in builtin if n not in pooled]
    below = [n for n in builtin if n in pooled and not _reaches(*pooled[n], EXECUTION_TARGET)]
    at = [n for n in builtin if n in pooled and n not in below]
    rates = [pooled[n][0] / pooled[n][1] for n in names if pooled[n][1]]
    all_af = [t["arm_fraction"] for t in run.trials]
    if not all_af:  # the summary's means, weighted by trials
        w = [(r["arm_fraction_mean"], r["trials"]) for r in run.summary]
        mean_af = (sum(a * k for a, k in w) / sum(k for _, k in w)) if w else float("nan")
    else:
        mean_af = float(np.mean(all_af))
    n_trials = sum(pooled[n][1] for n in names)
    lines += [
        "**Headline (confirmation):** pooled execution success under the model gap "
        f"{_span(rates)} across the {len(rates)} participant{'s' * (len(rates) != 1)} run; "
        "the matched model "
        f"(development, seed {seed}) gave "
        + (_span([dev[n]["execution_success_rate"] for n in names if n in dev])
           if any(n in dev for n in names) else "no figure for these participants")
        + f". Mean arm fraction dressed over the {n_trials} trials: "
        + (f"{mean_af:.3f}" if mean_af == mean_af else "n/a") + "."
        + (" The matched model in the same run (its seed and controller, no departure): "
           + ", ".join(f"{n} {_kn(sum(t['success'] for t in ts), len(ts))}"
                       for n in names if (ts := [t for t in run.matched
                                                 if t["participant"] == n]))
           + " (not part of the gap's figures)." if run.matched else ""), "",
        f"Targets: execution >= {_pct(EXECUTION_TARGET)} pooled under the model gap for every "
        f"built-in participant: **{_met(not missing and not below)}** ({len(at)} of "
        f"{len(builtin)} at or above"
        + (f"; below: {', '.join(f'{n} {_pct(pooled[n][0] / pooled[n][1])}' for n in below)}"
           if below else "")
        + (f"; not run: {', '.join(missing)}" if missing else "") + "). Mean arm fraction "
        f"dressed >= {ARM_FRACTION_TARGET:g}: **{_met(mean_af >= ARM_FRACTION_TARGET)}** "
        + (f"({mean_af:.3f})" if mean_af == mean_af else "(no arm fractions)") + ".", "",
        "| participant | " + " | ".join(perts) + " | pooled under the model gap (95 % CI) | "
        "matched model, development (95 % CI) | target >= "
        f"{_pct(EXECUTION_TARGET)} pooled |",
        "|---|" + "---|" * (len(perts) + 3),
    ]
    for n in names:
        cells = []
        for pert in perts:
            r = cell.get((n, pert))
            cells.append("-" if r is None else _kn(round(r["success_rate"] * r["trials"]),
                                                   r["trials"]))
        k, m = pooled[n]
        lo, hi = wilson_interval(k, m)
        d = dev.get(n)
        if d is not None:
            dk = round(d["execution_success_rate"] * d["trials"])
            dlo, dhi = wilson_interval(dk, d["trials"])
            dtxt = f"{_kn(dk, d['trials'])} ({_pct(dlo)}-{_pct(dhi)})"
        else:
            dtxt = "-"
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {_kn(k, m)} ({_pct(lo)}-{_pct(hi)})"
                     f" | {dtxt} | {_met(_reaches(k, m, EXECUTION_TARGET))} |")
    lines.append("")
    if run.trials:
        lines += ["Arm fraction dressed (the share of each arm inside the sleeve when its pull "
                  "ended, mean over the plan's arms), over each participant's model-gap "
                  "trials:", "",
                  "| participant | trials | mean | min | 10th percentile | median |",
                  "|---|---|---|---|---|---|"]
        for n, ts in [*((n, [t["arm_fraction"] for t in mine[n]]) for n in names),
                      ("all", all_af)]:
            if ts:
                a = np.asarray(ts, float)
                lines.append(f"| {n} | {len(a)} | {a.mean():.3f} | {a.min():.3f} | "
                             f"{np.percentile(a, 10):.3f} | {np.median(a):.3f} |")
        lines.append("")
        failed = [t for t in run.trials if not t["success"]]
        if failed:
            by: dict[str, dict[str, list[str]]] = {}
            for t in failed:
                by.setdefault(t["participant"], {}).setdefault(
                    t["failure"] or "failed (no reason recorded)", []).append(t["perturbation"])
            lines += [f"Failing trials ({len(failed)} of {len(run.trials)}): " + "; ".join(
                f"{n}: " + ", ".join(
                    f"{why} x{len(ps)} (" + ", ".join(
                        f"{p} {ps.count(p)}" for p in dict.fromkeys(ps)) + ")"
                    for why, ps in f.items()) for n, f in by.items()) + ".", ""]
        else:
            lines += [f"No trial failed ({len(run.trials)} trials).", ""]
    else:
        lines += ["The per-trial table `model_gap_trials.csv` is not in this folder: the arm "
                  "fractions' distribution and the failing trials' reasons are not shown.", ""]
    return lines


def _history_lines() -> list[str]:
    """The section "How this figure was reached" (:data:`HISTORY`)."""
    out = ["## How this figure was reached", "",
           "The design changes made after looking at this study's results, oldest first, with "
           "the figure each moved (the commits' own figures; this run does not recompute the "
           "earlier ones):", "",
           "| change | commit | after looking at | figure | before | after |",
           "|---|---|---|---|---|---|"]
    for h in HISTORY:
        out.append(f"| {h.change} | {f'`{h.commit}`' if h.commit else 'not committed yet'} | "
                   f"{h.prompted_by} | {h.figure} | {h.before} | {h.after} |")
    return out + [""]


def report(res: StudyResult, *, budget: str, seed: int, command: str, trials: int) -> str:
    """``report.md``: the confirmation run first when it is there, then each result beside
    the dissertation's, then how the figures were reached."""
    from taskcentric.evaluation.study import wilson_interval

    f, fe, rows = res.fig44, res.feasibility, res.participants
    c = f.get("counts", {})
    centroid = f.get("success_centroid_z_m_within_30deg")
    diss_z = DISSERTATION["fig44_success_offset_m"]
    lines = [
        "# Chapter 4 in simulation: TOORAD (robot-assisted dressing of a hospital gown)", "",
        *([f"> **Partial study: {len(rows)} of {len(rows) + len(res.pending)} participants.** "
           f"{', '.join(res.pending)} not computed yet; the command below resumes the run "
           "(finished participants are reused) and rewrites this report. Everything below is "
           "about the finished participants only.", ""] if res.pending else []),
        f"Command: `{command or f'taskcentric reproduce chapter4 --budget {budget}'}`; commit "
        f"`{source_commit()}` (taskcentric {__version__}), seed {seed}, budget {budget}; "
        + (f"{res.wall_seconds:.0f} s of wall time for the {res.computed} participant(s) "
         "computed in this run (results of earlier runs of the same folder are reused)."
         if res.computed else "every participant's result is reused from earlier runs of the "
         "same folder (the plans' section names the commit that computed each); this run "
         "wrote the report and re-measured the feasibility figures."), "",
        *_model_gap_lines(res.out, rows, seed),
        "## Fig. 4.4: where the sleeve-pulling policy works", "",
        "![Fig. 4.4](fig_4_4.png)", "",
        f"{f.get('cells', '?')} simulations: {c.get('success', 0)} success, "
        f"{c.get('caught', 0)} caught, {c.get('missed', 0)} missed. Success centroid within "
        f"+-30 deg of horizontal: "
        + (f"{centroid} m above the forearm's axis, {100 * abs(centroid - diss_z):.1f} cm "
           f"{'above' if centroid > diss_z else 'below' if centroid < diss_z else 'at'} the "
           "dissertation's" if centroid is not None else "none (no success in that band); "
           "the dissertation's")
        + f" (its success region is centred near {diss_z:.2f} m, with collisions below about "
        "0.05 m and misses far above).", "",
        "## The feasibility space", "",
        *_feasibility_lines(fe), "",
        "## Participants: plan, cloth simulation, execution with arm motion (development: the "
        "matched model)", "",
        f"Execution: {trials} trials per participant with {ARM_MOTION_DEG:g} deg of "
        f"involuntary arm motion (target: >= {_pct(EXECUTION_TARGET)} each); the plan time's "
        f"target is {PLAN_MINUTES_TARGET:g} min on this 2-core machine (the original: about "
        f"{DISSERTATION['core_hours_per_participant']} core-hours).", "",
        *_validation_lines(rows),
        "| participant | sleeves | sequence | plan [s] | cloth success | execution "
        "(95 % CI) | max force [N] | stops |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        k = round(r["execution_success_rate"] * r["trials"])
        lo, hi = wilson_interval(k, r["trials"])
        lines.append(
            f"| {r['participant']} | {r['sleeves']} | {r['sequence']} | {r['plan_seconds']:.0f} "
            f"| {'yes' if r['cloth_success'] else 'no'} | {k}/{r['trials']} "
            f"({_pct(lo)}-{_pct(hi)}) | {r['max_force_n']:.2f} | {r['stops']} |")
    fails = {r["participant"]: r.get("failures") for r in rows if r.get("failures")}
    if fails:
        lines += ["", "Failed trials: " + "; ".join(
            f"{p}: " + ", ".join(f"{k} x{n}" for k, n in f.items()) for p, f in fails.items())
            + "."]
    ok = sum(bool(r["cloth_success"]) for r in rows)
    good = sum(_reaches(round(r["execution_success_rate"] * r["trials"]), r["trials"],
                        EXECUTION_TARGET) for r in rows)
    longest = max((r["plan_seconds"] for r in rows), default=0.0)
    single = sum(all(step.strip().endswith("whole_arm") for step in r["sequence"].split("->"))
                 for r in rows)
    lines += [
        "", f"Plans that succeed in cloth simulation: {ok} of {len(rows)}; participants "
        f"at >= {_pct(EXECUTION_TARGET)} execution success: {good} of {len(rows)}; longest "
        f"plan {longest / 60:.1f} min (target {PLAN_MINUTES_TARGET:g} min: "
        f"{_met(longest <= 60 * PLAN_MINUTES_TARGET)}).", "",
        "The dissertation: four participants with disabilities were dressed, each "
        f"{DISSERTATION['consecutive_successes_each']} times in a row, and TOORAD chose "
        f"{DISSERTATION['sequence']}. Here {single} of {len(rows)} plans dress each sleeve "
        "with a single whole-arm subtask.", "",
        "### The plans' subtasks", "",
        "| participant | step | arm | subtask | arm angles x, y, z, elbow [deg] | base x, y "
        "[m], theta [deg] | torso [m] | reach | manipulability | torque cost | stretch [m] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        plan = _read_json(res.out / "plans" / r["participant"] / "plan.json") or {}
        for i, st in enumerate(plan.get("subtasks", []), 1):
            a, bp = st["arm_angles_deg"], st["base"]
            stretch = st.get("stretch_m")
            lines.append(
                f"| {r['participant']} | {i} | {st['arm']} | {st['subtask']} | "
                f"{a['shoulder_x']:.0f}, {a['shoulder_y']:.0f}, {a['shoulder_z']:.0f}, "
                f"{a['elbow']:.0f} | {bp['x']:.2f}, {bp['y']:.2f}, "
                f"{math.degrees(bp['theta']):.0f} | {st['torso']:.3f} | {st['reach']:.2f} | "
                f"{st['manipulability']:.3f} | {st['torque_cost']:.2f} | "
                f"{'-' if stretch is None else f'{stretch:.3f}'} |")
    by: dict[str, list[str]] = {}
    for r in rows:
        by.setdefault(r.get("commit") or "an earlier version (no commit recorded)",
                      []).append(r["participant"])
    lines += ["", "Each participant's folder `plans/<name>/` holds `plan.json`, the pictures "
              "of every subtask from three viewpoints and `instructions.html`. Computed at: "
              + "; ".join(f"{', '.join(v)}: `{k}`" for k, v in by.items()) + ".", "",
              *_history_lines()]
    return "\n".join(lines) + "\n"


def _validation_lines(rows: list[dict]) -> list[str]:
    """The plans' check in cloth simulation (:mod:`taskcentric.dressing.validate`)."""
    val = [r for r in rows if r.get("validation")]
    if not val:
        return ["The plans were not checked in cloth simulation before they were written.", ""]
    out = ["Before it is written, each plan is checked in cloth simulation on the "
           "participant's model with the execution controller (`taskcentric dressing plan`'s "
           "validation): each subtask's pose in trials of its own (the first without arm "
           f"motion, the others with {ARM_MOTION_DEG:g} deg; seeds disjoint from the execution "
           "trials below), replaced by the optimizer's next-best pose when a trial fails.", "",
           "| participant | validated | candidates tried per subtask (kept) | validation "
           "simulations | validation [s] |", "|---|---|---|---|---|"]
    for r in val:
        v = r["validation"]
        per = ", ".join(f"{s['arm']} {s['subtask']} {s['candidates_tried']} "
                        f"(#{s['candidate']}, {s['successes']}/{s['trials']})"
                        for s in v.get("subtasks", []))
        out.append(f"| {r['participant']} | {'yes' if r.get('validated') else 'no'} | {per} | "
                   f"{v.get('simulations', 0)} | {v.get('seconds', 0):.0f} |")
    return out + [""]


_HEADS = (("forearm", "forearm"), ("whole", "whole arm"))


def _lead(a: float, b: float) -> str:
    """How share ``a`` stands to share ``b``: "ahead of it by 1.2 points" and the like."""
    d = round(100 * (a - b), 1)
    return (f"ahead of it by {d:.1f} points" if d > 0 else f"behind it by {-d:.1f} points"
            if d < 0 else "level with it")


def _feasibility_lines(fe: dict) -> list[str]:
    """The feasibility section: the headline on :data:`HEADLINE_SET`, every rule per set."""
    sets = fe.get("held_out_sets") or {}
    pooled = fe.get("held_out_pooled") or {}
    hs = fe.get("headline_set", HEADLINE_SET)
    headline = sets.get(hs) or pooled
    others = [k for k in sets if k != hs]
    learned = "learned (" + "/".join(sorted(set((fe.get("classifier") or {}).values()))) + ")"
    out = [
        f"Simulations behind the classifier: {fe.get('simulations')} whole-arm pulls on "
        "the 50th-percentile participant (a 2.5 deg grid of the four arm angles, the "
        "original's coarse search, has 4.8 million poses; its PhysX labels were never "
        "released). Each held-out figure below is measured in this run on the shipped "
        "held-out simulations (uniformly random poses of the domain, never trained on).", ""]
    if headline:
        meets = [lab for h, lab in _HEADS if headline[h]["accuracy"] >= ACCURACY_TARGET]
        out += [
            f"**Headline: the learned classifier on the held-out set `{hs}` alone** "
            f"({headline['whole']['n']} poses"
            + (f"; {HELD_OUT_ROLES[hs]}" if hs in HELD_OUT_ROLES else "")
            + f"): forearm {_pct(headline['forearm']['accuracy'])}, whole arm "
            f"{_pct(headline['whole']['accuracy'])}; target >= {_pct(ACCURACY_TARGET)}: "
            + ("met by both heads" if len(meets) == 2 else f"met by the {meets[0]} only"
               if meets else "not met") + "."
            + (f" Pooled with {', '.join(f'`{k}`' for k in others)} "
               f"({pooled['whole']['n']} poses; second, because "
               + "; ".join(f"`{k}` is {HELD_OUT_ROLES.get(k, 'another held-out set')}"
                           for k in others)
               + f"): forearm {_pct(pooled['forearm']['accuracy'])}, whole arm "
               f"{_pct(pooled['whole']['accuracy'])}." if others and pooled else ""), ""]
    rules = [(learned, fe)] + [(RADIUS_READINGS[k], fe[k]) for k in RADIUS_READINGS
                               if (fe.get(k) or {}).get("held_out_sets")]
    cols = [hs] + others if hs in sets else others
    out += ["| rule | head | " + " | ".join(
                f"`{k}` ({(sets[k]['whole']['n'])} poses{', headline' if k == hs else ''})"
                for k in cols) + f" | pooled ({pooled.get('whole', {}).get('n', 0)}) | "
            f"balanced (`{cols[0]}`) | precision (`{cols[0]}`) | feasible share (`{cols[0]}`) |"
            if cols else "| rule | head | pooled | balanced | precision | feasible share |",
            "|---|---|" + "---|" * (len(cols) + 4 if cols else 4)]
    for name, d in rules:
        per = d.get("held_out_sets") or {}
        both = d.get("held_out_pooled") or {}
        for h, _lab in _HEADS:
            first = (per.get(cols[0]) if cols else both) or {}
            if not first:
                continue
            out.append(f"| {name} | {h} | " + " | ".join(
                _pct(per[k][h]["accuracy"]) if k in per else "-" for k in cols)
                + (f" | {_pct(both[h]['accuracy'])}" if both else " | -")
                + f" | {_pct(first[h]['balanced_accuracy'])} | {_pct(first[h]['precision'])} | "
                f"{_pct(first[h]['feasible_share'])} |")
    if len(sets) > 1:
        out += ["", "The held-out poses are two sets: " + "; ".join(
            f"`{k}`, {HELD_OUT_ROLES.get(k, 'a held-out set')} ({v['whole']['n']} poses): "
            + ", ".join(f"{lab} {v[h].get('correct', round(v[h]['accuracy'] * v[h]['n']))} of "
                        f"{v[h]['n']} ({_pct(v[h]['accuracy'])}, target "
                        f"{_met(v[h]['accuracy'] >= ACCURACY_TARGET)})" for h, lab in _HEADS)
            for k, v in sets.items()) + "."]
    out += _radius_lines(fe, hs)
    out.append("")
    flip = fe.get("flip") or {}
    per = flip.get("per_variant") or {}
    if per:
        out += ["Labels re-simulated with one setting changed (how often a label flips):", "",
                "| change | poses | forearm flips | whole-arm flips |", "|---|---|---|---|"]
        for k, v in per.items():
            out.append(f"| {k} | {v['n']} | {_pct(v['forearm_flip_rate'])} | "
                       f"{_pct(v['whole_flip_rate'])} |")
        out += ["", f"Overall {_pct(flip.get('forearm_flip_rate', 0))} (forearm) and "
                f"{_pct(flip.get('whole_flip_rate', 0))} (whole arm) of {flip.get('n')} "
                "re-simulations.", *_flip_ranges(per)]
    return out


def _radius_lines(fe: dict, hs: str) -> list[str]:
    """The radius rules beside the classifier, on the headline set (pooled without one)."""
    rr = fe.get("radius_rule") or {}
    if "error" in rr:
        return ["", f"The radius rule could not be measured: {rr['error']}."]
    ours = ((fe.get("radius_rule") or {}).get("held_out_sets") or {}).get(hs) \
        or (fe.get("radius_rule") or {}).get("held_out_pooled")
    mine = (fe.get("held_out_sets") or {}).get(hs) or fe.get("held_out_pooled")
    strict = ((fe.get("radius_rule_strict") or {}).get("held_out_sets") or {}).get(hs) \
        or (fe.get("radius_rule_strict") or {}).get("held_out_pooled")
    if not ours or not mine:
        return []
    where = f"`{hs}`" if hs in (fe.get("held_out_sets") or {}) else "the pooled held-out poses"
    out = ["", f"The radius rule as the original ran it (original_system.md §9) rejects a pose "
           "only when a labelled neighbour within 7.5 deg is bad, so a pose with no labelled "
           f"neighbour is feasible. On {where}: "
           + ", ".join(f"{lab} {_pct(ours[h]['accuracy'])}" for h, lab in _HEADS)
           + "; the learned classifier is "
           + ", ".join(f"{_lead(mine[h]['accuracy'], ours[h]['accuracy'])} ({lab})"
                       for h, lab in _HEADS) + "."]
    share = ours["whole"].get("no_neighbour_share")
    if share is not None:
        wn = ours["whole"].get("with_neighbour") or {}
        out[-1] += (f" {_pct(share)} of these poses have no labelled pose within 7.5 deg"
                    + (f"; on the {wn['n']} that have one it scores "
                       + ", ".join(f"{_pct(ours[h]['with_neighbour']['accuracy'])} ({lab})"
                                   for h, lab in _HEADS) if wn.get("n") else "") + ".")
        close = all(abs(ours[h]["accuracy"] - ours[h]["feasible_share"]) < 0.05
                    for h, _ in _HEADS)
        if share > 0.5 and close:
            out[-1] += (" With most poses lacking a neighbour, its figure stays within 5 points "
                        "of the share of feasible poses (" + ", ".join(
                            f"{_pct(ours[h]['feasible_share'])} {lab}" for h, lab in _HEADS)
                        + "): it says little beyond that share.")
    if strict:
        out[-1] += (" Our stricter reading (no labelled neighbour: infeasible; not the "
                    "original's) scores " + ", ".join(
                        f"{_pct(strict[h]['accuracy'])} ({lab})" for h, lab in _HEADS) + ".")
    return out


def _flip_ranges(per: dict) -> list[str]:
    """A sentence on the flip rates: the gown's size apart from the other changes."""
    gown = {k: v for k, v in per.items() if k.startswith("gown")}
    rest = {k: v for k, v in per.items() if not k.startswith("gown")}

    def rng(d: dict, key: str) -> str:
        lo, hi = (f"{x:.0f}" for x in (min(100 * v[key] for v in d.values()),
                                        max(100 * v[key] for v in d.values())))
        return f"{lo} %" if lo == hi else f"{lo}-{hi} %"

    out = []
    if rest:
        out.append(f" The other changes ({', '.join(rest)}) flip {rng(rest, 'forearm_flip_rate')} "
                   f"of the forearm labels and {rng(rest, 'whole_flip_rate')} of the whole-arm "
                   "labels.")
    if gown:
        to_inf = sum(v.get("whole_to_infeasible", 0) for v in gown.values())
        flips = sum(v.get("whole_flips", 0) for v in gown.values())
        out.append(f" The gown's size flips {rng(gown, 'forearm_flip_rate')} (forearm) and "
                   f"{rng(gown, 'whole_flip_rate')} (whole arm), {to_inf} of its {flips} "
                   "whole-arm flips from feasible to infeasible.")
    return ["".join(out).strip()] if out else []

