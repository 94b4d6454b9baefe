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

then ``report.md`` beside the dissertation's results. Each participant's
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
    """Accuracy of ``model``'s two heads on the held-out poses ``test``, measured now."""
    import numpy as np

    out = {}
    for head, subtask in (("forearm", "forearm"), ("whole", "whole_arm")):
        y = test.labels(head)
        pred = model.feasible(subtask, test.q)
        tp, tn = int((pred & y).sum()), int((~pred & ~y).sum())
        out[head] = {"accuracy": round(float((pred == y).mean()), 4),
                     "balanced_accuracy": round(0.5 * (tp / max(1, int(y.sum()))
                                                       + tn / max(1, int((~y).sum()))), 4),
                     "n": int(len(y)), "feasible_share": round(float(np.mean(y)), 4),
                     "precision": round(tp / max(1, int(pred.sum())), 4)}
    return out


def feasibility_report() -> dict:
    """The shipped feasibility data and classifier (``feasibility.json``): the model's
    summary, and both rules' accuracy re-measured on the shipped held-out simulations
    (splits ``test`` and ``test2``: uniformly random poses of the domain, never trained
    on), pooled and per set."""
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
    test = labelled_set(rows, HELD_OUT_SPLITS)
    s["held_out"] = _held_out(learned, test)
    per_set = {k: labelled_set(rows, k) for k in HELD_OUT_SPLITS}
    s["held_out_sets"] = {k: _held_out(learned, t) for k, t in per_set.items() if len(t.q)}
    s["accuracy"] = {h: v["accuracy"] for h, v in s["held_out"].items()}
    try:
        radius = load_feasibility(rule="radius")
        s["radius_rule"] = {**radius.summary(), "held_out": _held_out(radius, test)}
        s["radius_rule"]["accuracy"] = {h: v["accuracy"]
                                        for h, v in s["radius_rule"]["held_out"].items()}
    except TaskcentricError as e:
        s["radius_rule"] = {"error": str(e)}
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


def report(res: StudyResult, *, budget: str, seed: int, command: str, trials: int) -> str:
    """``report.md``: each result beside the dissertation's."""
    from taskcentric.evaluation.study import wilson_interval

    f, fe, rows = res.fig44, res.feasibility, res.participants
    c = f.get("counts", {})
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
         "same folder (the last section names the commit that computed each); this run "
         "wrote the report and re-measured the feasibility figures."), "",
        "## Fig. 4.4: where the sleeve-pulling policy works", "",
        "![Fig. 4.4](fig_4_4.png)", "",
        f"{f.get('cells', '?')} simulations: {c.get('success', 0)} success, "
        f"{c.get('caught', 0)} caught, {c.get('missed', 0)} missed. Success centroid within "
        f"+-30 deg of horizontal: {f.get('success_centroid_z_m_within_30deg')} m above the "
        f"forearm's axis (dissertation: the success region is centred near "
        f"{DISSERTATION['fig44_success_offset_m']:.2f} m, with collisions below about 0.05 m "
        "and misses far above).", "",
        "## The feasibility space", "",
        *_feasibility_lines(fe), "",
        "## Participants: plan, cloth simulation, execution with arm motion", "",
        f"Execution: {trials} trials per participant with {ARM_MOTION_DEG:g} deg of "
        "involuntary arm motion (target: >= 90 % each); the plan time's target is 30 min on "
        "this 2-core machine (the original: about "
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
    good = sum(r["execution_success_rate"] >= 0.9 for r in rows)
    longest = max((r["plan_seconds"] for r in rows), default=0.0)
    lines += [
        "", f"Plans that succeed in cloth simulation: {ok} of {len(rows)}; participants "
        f"at >= 90 % execution success: {good} of {len(rows)}; longest plan "
        f"{longest / 60:.1f} min.", "",
        "The dissertation: four participants with disabilities were dressed, each "
        f"{DISSERTATION['consecutive_successes_each']} times in a row, and TOORAD chose "
        f"{DISSERTATION['sequence']}.", "",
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
              + "; ".join(f"{', '.join(v)}: `{k}`" for k, v in by.items()) + ".", ""]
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


def _feasibility_lines(fe: dict) -> list[str]:
    ho = fe.get("held_out", {})
    rr = (fe.get("radius_rule") or {}).get("held_out", {})
    out = [
        f"Simulations behind the classifier: {fe.get('simulations')} whole-arm pulls on "
        "the 50th-percentile participant (a 2.5 deg grid of the four arm angles, the "
        "original's coarse search, has 4.8 million poses; its PhysX labels were never "
        "released). Each held-out figure below is measured in this run on the shipped "
        "held-out simulations (uniformly random poses of the domain, never trained on).",
        "",
        "| rule | head | held-out accuracy | balanced | precision | poses | feasible share |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, d in (("learned (" + "/".join(sorted(set((fe.get("classifier") or {})
                                                      .values()))) + ")", ho),
                    ("radius 7.5 deg (original)", rr)):
        for head, v in d.items():
            out.append(f"| {name} | {head} | {_pct(v['accuracy'])} | "
                       f"{_pct(v['balanced_accuracy'])} | {_pct(v['precision'])} | {v['n']} | "
                       f"{_pct(v['feasible_share'])} |")
    sets = fe.get("held_out_sets") or {}
    if len(sets) > 1:
        names = {"test": "the campaign's first set", "test2": "its second, drawn later with "
                 "its own seed when the first left the whole-arm figure one pose short"}
        out += ["", "The held-out poses are two sets, pooled in the table: " + "; ".join(
            f"{names.get(k, k)} ({v['whole']['n']} poses): learned forearm "
            f"{_pct(v['forearm']['accuracy'])}, whole arm {_pct(v['whole']['accuracy'])}"
            for k, v in sets.items()) + "."]
    out += ["", "Target: >= 95 % held-out accuracy. The radius rule needs labelled neighbours "
            "within 7.5 deg: with a few thousand simulations most poses have none and it "
            "calls them infeasible (the original's grid was dense).", ""]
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

