"""The Chapter 2 study: TOC against the baselines, by Monte Carlo, in the bed and the chair.

For every (room, task) pair each method chooses configurations for the person
at the centre of the bed or chair; then ``trials`` Monte Carlo trials with the
error model of dissertation 2.4.2 on the exact models, the same error draws for
every method of a pair (the trial seed depends on the room and task only).
Per pair and pooled, a Wilcoxon rank-sum test (scipy) of each baseline's
per-trial success against TOC's.

Every finished (room, task, method) is written to an SQLite store at once, so
an interrupted study resumes where it stopped; jobs run in-process, on local
processes or on a Dask cluster, like the offline sweep. The store is bound to
:func:`study_problem` (the rooms', tasks', person's and robot's content, the
methods, budget, trials, seed and version): a study folder resumed with other
settings, or after a room or task changed, is refused saying what differs.

:func:`render_report` writes a finished folder's report again from its store
alone (no job, no capability map, no robustness map recomputed):
``taskcentric reproduce chapter2 --report-only --out FOLDER``. The
report's text is :mod:`taskcentric.evaluation.study_report`'s.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taskcentric import __version__
from taskcentric.errors import InvalidInputError, ModelFileError, TaskcentricError
from taskcentric.evaluation.methods import METHODS
from taskcentric.evaluation.study_report import report_markdown, wilson_interval
from taskcentric.fileio import atomic_output, atomic_write_text

BED_TASKS = ("shaving", "feeding", "wiping_mouth", "cleaning_arms", "cleaning_legs",
             "scratching_upper_arm_left", "scratching_upper_arm_right",
             "scratching_knee_left", "scratching_knee_right")
WHEELCHAIR_TASKS = tuple(t for t in BED_TASKS if t != "cleaning_legs")  # none in the original
CSV_COLUMNS = ("env", "task", "method", "n_configs", "success_rate", "accuracy_mean",
               "accuracy_std", "p_value_vs_toc", "seconds")
# resolution [m] and orientations of the capability map per budget (original: 3 cm)
CMAP_SETTINGS = {"paper": (0.05, 64), "quick": (0.15, 16)}


def study_pairs(envs: Sequence[str], tasks: Sequence[str] | None) -> list[tuple[str, str]]:
    """(room, task) pairs: the dissertation's 9 bed tasks and 8 wheelchair tasks."""
    from taskcentric.tasks import list_tasks

    known = list_tasks()
    for t in tasks or ():
        if t not in known:
            raise InvalidInputError("--tasks", t, choices=known)
    pairs = []
    for env in envs:
        chair = "wheelchair" in env
        chosen = list(tasks) if tasks else list(WHEELCHAIR_TASKS if chair else BED_TASKS)
        pairs += [(env, t) for t in chosen if not (chair and t == "cleaning_legs")]
    return pairs


def has_wall_job(envs: Sequence[str], tasks: Sequence[str] | None) -> bool:
    """Whether the study runs Fig. 2.14's shaving without the wall."""
    return "bed" in envs and (not tasks or "shaving" in tasks)


def study_problem(
    envs: Sequence[str],
    tasks: Sequence[str] | None,
    methods: Sequence[str],
    *,
    budget: str,
    trials: int,
    seed: int,
    person: str = "male_50th",
    robot: str = "pr2",
):
    """The :class:`~taskcentric.digest.Problem` a study's store is bound to: the content of
    every room and task it runs (with Fig. 2.13's wiping the mouth and Fig. 2.14's
    bed without the wall), the person and robot, and its settings. Names are sorted:
    the order they are given in does not change a row."""
    from taskcentric.digest import Problem, canonical, digest, load_input

    pairs = study_pairs(envs, tasks)
    rooms = {env for env, _ in pairs} | set(envs)
    names = {task for _, task in pairs}
    if "bed" in envs:
        names.add("wiping_mouth")  # the correlation figure
    if has_wall_job(envs, tasks):
        rooms.add("bed_no_wall")
        names.add("shaving")
    contents = {
        "rooms": {r: canonical(load_input("room", r)) for r in sorted(rooms)},
        "tasks": {t: canonical(load_input("task", t)) for t in sorted(names)},
        "person": canonical(load_input("person", person)),
        "robot": canonical(load_input("robot", robot)),
    }
    components = {k: digest(v) for k, v in contents.items()}
    components |= {"methods": ",".join(sorted(methods)), "budget": str(budget),
                   "trials": str(int(trials)), "seed": str(int(seed)), "version": __version__}
    labels = {"envs": ",".join(envs), "tasks": ",".join(tasks) if tasks else "",
              "person": str(person), "robot": str(robot)}
    return Problem("chapter2_study", components, contents, labels)


def pair_seed(seed: int, env: str, task: str) -> int:
    h = hashlib.sha256(f"{seed}|{env}|{task}".encode()).hexdigest()
    return int(h[:8], 16) % 1_000_000


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """One (room, task, method): choose configurations, then Monte Carlo. Picklable."""
    from taskcentric.evaluation.capability_map import CapabilityMap
    from taskcentric.evaluation.methods import select
    from taskcentric.toc.api import evaluate

    cmap = CapabilityMap.load(job["cmap"]) if job.get("cmap") else None
    t0 = time.perf_counter()
    result = select(job["method"], job["task"], job["env"], person=job["person"],
                    budget=job["budget"], seed=job["seed"], capability_map=cmap)
    seconds = time.perf_counter() - t0
    mc = evaluate(result, trials=job["trials"], seed=job["mc_seed"])
    # the same configurations under the error model the original's code ran (no base
    # error): measures how much of a difference from the dissertation that explains
    orig = evaluate(result, trials=job["trials"], seed=job["mc_seed"], error_model="original_code")
    return {"env": job["env"], "task": job["task"], "method": job["method"],
            "n_configs": result["n_configs"], "success_rate": mc.success_rate,
            "accuracy_mean": mc.accuracy_mean, "accuracy_std": mc.accuracy_std,
            "seconds": seconds, "score": result["score"], "configs": result["configs"],
            "success": [bool(v) for v in mc.success], "accuracy": [float(v) for v in mc.accuracy],
            "success_original_code": [bool(v) for v in orig.success],
            "evaluations": result["evaluations"]}


def study_rows(store, trials: int, methods: Sequence[str],
               pairs: set[tuple[str, str]]) -> list[dict[str, Any]]:
    """The stored method rows of these pairs and trial count (not the stored
    correlation figure, which has no method)."""
    return [s.result for k, s in store.items()
            if k.endswith(f"|{trials}") and s.result.get("method") in methods
            and (s.result["env"], s.result["task"]) in pairs]


@dataclass
class StudyResult:
    rows: list[dict[str, Any]]
    pooled: dict[str, dict[str, float]]
    out: Path


def open_study_store(out: Path, problem):
    """The study store ``out/study.sqlite`` (the folder created if needed) bound to
    ``problem``; another study's store is refused saying what differs."""
    from taskcentric.digest import ProblemMismatchError
    from taskcentric.toc.store import ResultStore

    out.mkdir(parents=True, exist_ok=True)
    try:
        return ResultStore(out / "study.sqlite", problem)
    except ProblemMismatchError as e:
        raise ProblemMismatchError(e.path, e.differences, "this study's store",
                                   "use another --out folder (or delete its study.sqlite "
                                   "to start over)") from None


def run_study(
    out: str | Path,
    *,
    envs: Sequence[str] = ("bed", "wheelchair"),
    tasks: Sequence[str] | None = None,
    methods: Sequence[str] = METHODS,
    budget: str = "paper",
    trials: int = 200,
    seed: int = 0,
    person: str = "male_50th",
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> StudyResult:
    """Run (or resume) the study into ``out``: store, results.csv, report.md, figures."""
    for m in methods:
        if m not in METHODS:
            raise InvalidInputError("--methods", m, choices=METHODS)
    if "toc" not in methods:
        raise InvalidInputError("--methods", ",".join(methods), "a list that includes toc")
    if budget not in CMAP_SETTINGS:
        raise InvalidInputError("--budget", budget, choices=CMAP_SETTINGS)
    if trials < 1:
        raise InvalidInputError("--trials", trials, "a positive number of trials")
    from taskcentric.models.room import load_room

    for env in envs:
        load_room(env)  # an unknown room fails here, naming the valid ones
    study_pairs(envs, tasks)  # and an unknown task, before anything is written
    problem = study_problem(envs, tasks, methods, budget=budget, trials=trials, seed=seed,
                            person=person)
    out = Path(out)
    store = open_study_store(out, problem)
    try:
        return _run_study(out, store, envs=envs, tasks=tasks, methods=methods, budget=budget,
                          trials=trials, seed=seed, person=person, workers=workers,
                          scheduler=scheduler, progress=progress)
    finally:
        store.close()


def _run_study(out: Path, store, *, envs: Sequence[str], tasks: Sequence[str] | None,
               methods: Sequence[str], budget: str, trials: int, seed: int, person: str,
               workers: int, scheduler: str | None,
               progress: Callable[[int, int, str], None] | None) -> StudyResult:
    from taskcentric.evaluation.capability_map import cached
    from taskcentric.kinematics.solvers import make_solver
    from taskcentric.models.robot import ArmKinematics, load_robot
    from taskcentric.toc.sweep import run_jobs

    cmap_path = None
    if any(m.startswith("capability_map") for m in methods):
        kin = ArmKinematics(load_robot("pr2"), "left")
        res, n_or = CMAP_SETTINGS[budget]
        cmap = cached(kin, make_solver("pr2_analytic", kin, 0.1), out / "cache",
                      resolution=res, n_orientations=n_or)
        cmap_path = str(next((out / "cache").glob("capability_*.npz")))
        del cmap
    jobs: dict[str, dict[str, Any]] = {}
    for env, task in study_pairs(envs, tasks):
        for method in methods:
            key = f"{env}|{task}|{method}|{trials}"
            if key in store:
                continue
            jobs[key] = {"env": env, "task": task, "method": method, "person": person,
                         "budget": budget, "seed": seed, "trials": trials,
                         "mc_seed": pair_seed(seed, env, task),
                         "cmap": cmap_path if method.startswith("capability_map") else None}
    # Fig. 2.14: shaving with the wall moved away, TOC only
    wall_key = None
    if has_wall_job(envs, tasks):
        wall_key = f"bed_no_wall|shaving|toc|{trials}"
        if wall_key not in store:
            jobs[wall_key] = {"env": "bed_no_wall", "task": "shaving", "method": "toc",
                              "person": person, "budget": budget, "seed": seed,
                              "trials": trials, "mc_seed": pair_seed(seed, "bed", "shaving"),
                              "cmap": None}
    total = len(jobs)
    done = 0
    for key, outcome in run_jobs(jobs, workers, scheduler, fn=run_job):
        done += 1
        if isinstance(outcome, BaseException):
            if progress:
                progress(done, total, f"{key}: failed ({type(outcome).__name__}: {outcome})")
            continue
        store.put(key, {}, outcome, outcome["seconds"])
        if progress:
            progress(done, total, key)
    pairs = set(study_pairs(envs, tasks))
    rows = study_rows(store, trials, methods, pairs)
    pooled = _statistics(rows)
    maps = _robustness_figures(out, rows, person)
    extras: dict[str, Any] = {}
    if wall_key is not None and store.get(wall_key) is not None:
        extras["wall"] = (next((r for r in rows if r["env"] == "bed" and r["task"] == "shaving"
                                and r["method"] == "toc"), None), store.get(wall_key).result)
    if "bed" in envs:
        extras["correlation"] = _correlation_figure(out, store, budget, seed, person)
    write_outputs(out, rows, pooled, budget=budget, trials=trials, seed=seed, maps=maps,
                  extras=extras)
    return StudyResult(rows, pooled, out)


def _correlation_figure(out: Path, store, budget: str, seed: int, person: str) -> dict:
    """Fig. 2.13 for wiping the mouth in the bed (stored, so a resumed study reuses it)."""
    from taskcentric.evaluation.correlation import (
        Correlation,
        correlation_png,
        score_accuracy_correlation,
    )
    from taskcentric.tasks import load_task

    n, trials, max_samples = (50, 200, 400_000) if budget == "paper" else (12, 40, 40_000)
    key = f"correlation|wiping_mouth|bed|{n}|{trials}"
    stored = store.get(key)
    if stored is None:
        c = score_accuracy_correlation(load_task("wiping_mouth"), "bed", n=n, trials=trials,
                                       seed=seed, max_samples=max_samples, person=person)
        data = {"scores": c.scores.tolist(), "accuracy": c.accuracy.tolist(),
                "success": c.success.tolist(), "pearson": c.pearson, "spearman": c.spearman,
                "sampled": c.sampled}
        store.put(key, {}, data)
    else:
        data = stored.result
    c = Correlation(np.array(data["scores"]), np.array(data["accuracy"]),
                    np.array(data["success"]), data["pearson"], data["spearman"], data["sampled"])
    correlation_png(c, out / "correlation_wiping_mouth.png")
    return {**data, "figure": "correlation_wiping_mouth.png"}


ROBUSTNESS_TASKS = ("shaving", "cleaning_arms")  # Fig. 2.10-2.12
ROBUSTNESS_GRID = (0.35, 0.05)  # the maps' person offsets: half range, step [m]


def robustness_figure_name(env: str, task: str, method: str) -> str:
    return f"robustness_{env}_{task}{'' if method == 'toc' else '_robust'}.png"


def _robustness_figures(out: Path, rows: list[dict[str, Any]], person: str) -> dict[str, str]:
    """Robustness maps of TOC's configurations for shaving and cleaning arms."""
    from taskcentric.evaluation.robustness import robustness_map, robustness_map_png
    from taskcentric.models.scene import Scene
    from taskcentric.tasks import load_task
    from taskcentric.toc.result import config_from_json

    figs = {}
    for r in rows:
        if r["method"] not in ("toc", "toc_robust") or r["task"] not in ROBUSTNESS_TASKS:
            continue
        scene = Scene(r["env"], person, variant="exact")
        configs = [config_from_json(c) for c in r["configs"]]
        half, step = ROBUSTNESS_GRID
        rmap = robustness_map(scene, load_task(r["task"]), configs, half_range=half, step=step)
        name = robustness_figure_name(r["env"], r["task"], r["method"])
        robustness_map_png(rmap, out / name, title=f"{r['method']}, {r['task']} in {r['env']}: "
                           f"full reach over {rmap.full_reach_area():.3f} m^2")
        figs[f"{r['env']}|{r['task']}|{r['method']}"] = name
    return figs


def _statistics(rows: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """p-values per pair (into each row) and pooled per method (returned)."""
    from scipy.stats import ranksums

    toc = {(r["env"], r["task"]): r for r in rows if r["method"] == "toc"}
    for r in rows:
        ref = toc.get((r["env"], r["task"]))
        if r["method"] == "toc" or ref is None:
            r["p_value_vs_toc"] = None
            continue
        a, b = np.asarray(ref["success"], float), np.asarray(r["success"], float)
        r["p_value_vs_toc"] = 1.0 if np.array_equal(a, b) else float(ranksums(a, b).pvalue)
    pooled: dict[str, dict[str, float]] = {}

    def pooled_success(method: str, field: str = "success") -> NDArray[np.float64]:
        mine = [r for r in rows if r["method"] == method and field in r]
        return (np.concatenate([np.asarray(r[field], float) for r in mine]) if mine
                else np.array([]))

    refs = {m: pooled_success(m) for m in ("toc", "toc_robust")}
    for method in sorted({r["method"] for r in rows}):
        mine = [r for r in rows if r["method"] == method]
        succ = pooled_success(method)
        acc = np.concatenate([np.asarray(r["accuracy"], float) for r in mine])
        orig = pooled_success(method, "success_original_code")
        entry = {"success_rate": float(succ.mean()), "accuracy_mean": float(acc.mean()),
                 "pairs": len(mine),
                 "seconds_mean": float(np.mean([r["seconds"] for r in mine])),
                 "success_original_code": float(orig.mean()) if orig.size else None}
        for ref, ref_succ in refs.items():
            p = None
            if method != ref and ref_succ.size and succ.size:
                p = float(ranksums(ref_succ, succ).pvalue)
            entry[f"p_value_vs_{ref}"] = p
        pooled[method] = entry
    return pooled


def write_outputs(out: Path, rows: list[dict[str, Any]], pooled: dict[str, dict[str, float]], *,
                  budget: str, trials: int, seed: int, maps: dict[str, str] | None = None,
                  extras: dict[str, Any] | None = None, keep_figures: bool = False,
                  store_note: str | None = None) -> None:
    """results.csv, pooled.json, the bar charts (those already there kept with
    ``keep_figures``) and report.md, in that order."""
    order = {m: i for i, m in enumerate(METHODS)}
    rows = sorted(rows, key=lambda r: (r["env"], r["task"], order[r["method"]]))
    # every file whole or not at all; report.md, which links the others, comes last
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS)
    w.writeheader()
    for r in rows:
        w.writerow({k: r.get(k) for k in CSV_COLUMNS})
    atomic_write_text(out / "results.csv", buf.getvalue())
    atomic_write_text(out / "pooled.json", json.dumps(pooled, indent=2))
    figs = _bar_charts(out, rows, keep=keep_figures)
    text = report_markdown(rows, pooled, out=out, budget=budget, trials=trials, seed=seed,
                           figs=figs, maps=maps, extras=extras,
                           robustness_grid=ROBUSTNESS_GRID, store_note=store_note)
    atomic_write_text(out / "report.md", text)


def render_report(out: str | Path) -> StudyResult:
    """Write ``out``'s results.csv, pooled.json and report.md again from its study.sqlite
    alone: no job, no capability map, no robustness map or correlation recomputed (the
    figures already in ``out`` are kept; a missing bar chart or correlation figure is drawn
    from the stored rows). A store that records its problem must match today's rooms, tasks
    and person; one written before stores recorded it is read as it is, and the report
    says so."""
    from taskcentric.digest import ProblemMismatchError, differences
    from taskcentric.toc.store import ResultStore

    out = Path(out)
    if not (out / "study.sqlite").is_file():
        raise ModelFileError(str(out / "study.sqlite"), "no such file: not a Chapter 2 study "
                             "folder (a study writes it: taskcentric reproduce chapter2 --out)")
    store = ResultStore(out / "study.sqlite", legacy_ok=True)  # read-only
    try:
        meta = store.meta
        if store.problem is not None:
            comps, labels = store.problem.components, store.problem.labels
            budget, seed, trials = comps["budget"], int(comps["seed"]), int(comps["trials"])
            methods = comps["methods"].split(",")
            problem = study_problem(labels["envs"].split(","),
                                    labels["tasks"].split(",") if labels["tasks"] else None,
                                    methods, budget=budget, trials=trials, seed=seed,
                                    person=labels["person"], robot=labels["robot"])
            if problem.digest != store.problem.digest:
                raise ProblemMismatchError(
                    str(store.path), differences(store.problem, problem), "this study's store",
                    "its rows were computed for other inputs than today's; re-run the study "
                    "into another --out folder")
            note = None
        else:
            budget, seed = meta.get("budget", "paper"), int(meta.get("seed", 0))
            counts = {k.rsplit("|", 1)[1] for k in store.keys()
                      if k.count("|") == 3 and not k.startswith("correlation|")}
            if len(counts) != 1:
                raise TaskcentricError(f"{store.path}: rows of {len(counts)} trial counts "
                                       f"({', '.join(sorted(counts)) or 'none'}); expected one")
            trials = int(counts.pop())
            methods = list(METHODS)
            note = (f"Rows read from a store written before stores recorded what their rows "
                    f"were computed for (created {meta.get('created', '?')}, taskcentric "
                    f"{meta.get('version', '?')}): the rooms, tasks and person they were "
                    "computed with are not checked against today's.")
        keys = [k for k in store.keys() if k.endswith(f"|{trials}") and k.count("|") == 3]
        pairs = {(k.split("|")[0], k.split("|")[1]) for k in keys
                 if k.split("|")[2] in methods and not k.startswith("bed_no_wall|")}
        rows = study_rows(store, trials, methods, pairs)
        if not rows:
            raise TaskcentricError(f"{store.path}: no study rows of {trials} trials to report")
        pooled = _statistics(rows)
        maps = {f"{r['env']}|{r['task']}|{r['method']}": name for r in rows
                if r["method"] in ("toc", "toc_robust") and r["task"] in ROBUSTNESS_TASKS
                and (out / (name := robustness_figure_name(r["env"], r["task"],
                                                           r["method"]))).is_file()}
        extras: dict[str, Any] = {}
        wall = store.get(f"bed_no_wall|shaving|toc|{trials}")
        toc_shaving = next((r for r in rows if (r["env"], r["task"], r["method"])
                            == ("bed", "shaving", "toc")), None)
        if wall is not None and toc_shaving is not None:
            extras["wall"] = (toc_shaving, wall.result)
        corr = next((s.result for k, s in store.items() if k.startswith("correlation|")), None)
        if corr is not None:
            extras["correlation"] = _stored_correlation(out, corr)
        write_outputs(out, rows, pooled, budget=budget, trials=trials, seed=seed, maps=maps,
                      extras=extras, keep_figures=True, store_note=note)
        return StudyResult(rows, pooled, out)
    finally:
        store.close()


def _stored_correlation(out: Path, data: dict[str, Any]) -> dict[str, Any]:
    """Fig. 2.13's stored data; its figure drawn only if ``out`` lacks it."""
    name = "correlation_wiping_mouth.png"
    if not (out / name).is_file():
        from taskcentric.evaluation.correlation import Correlation, correlation_png

        correlation_png(Correlation(np.array(data["scores"]), np.array(data["accuracy"]),
                                    np.array(data["success"]), data["pearson"],
                                    data["spearman"], data["sampled"]), out / name)
    return {**data, "figure": name}


def _bar_charts(out: Path, rows: list[dict[str, Any]], *, keep: bool = False) -> dict[str, str]:
    """Fig. 2.8 / 2.9: success per task and method, one chart per room (with ``keep``,
    a room's chart already in ``out`` is kept)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {}
    methods = [m for m in METHODS if any(r["method"] == m for r in rows)]
    for env in sorted({r["env"] for r in rows}):
        name = f"success_{env}.png"
        if keep and (out / name).is_file():
            figs[env] = name
            continue
        mine = [r for r in rows if r["env"] == env]
        tasks = sorted({r["task"] for r in mine})
        fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(tasks)), 4.6))
        wdt = 0.8 / len(methods)
        for i, m in enumerate(methods):
            vals, errs = [], [[], []]
            for t in tasks:
                r = next((r for r in mine if r["task"] == t and r["method"] == m), None)
                k, n = (int(np.sum(r["success"])), len(r["success"])) if r else (0, 0)
                lo, hi = wilson_interval(k, n)
                p = k / n if n else np.nan
                vals.append(100 * p)
                # max(0, .): at 0 or 1 successes the bound equals p up to rounding
                errs[0].append(max(0.0, 100 * (p - lo)) if n else 0.0)
                errs[1].append(max(0.0, 100 * (hi - p)) if n else 0.0)
            ax.bar(np.arange(len(tasks)) + (i - (len(methods) - 1) / 2) * wdt, vals, wdt,
                   yerr=errs, capsize=2, label=m.replace("_", " "))
        ax.set_xticks(np.arange(len(tasks)), [t.replace("_", "\n") for t in tasks], fontsize=8)
        ax.set_ylabel("Monte Carlo success [%]")
        ax.set_ylim(0, 105)
        ax.set_title(f"TOC vs baselines: {env} (bars: 95 % Wilson intervals)", pad=22)
        # above the axes: below them it would cover the wrapped task names
        ax.legend(fontsize=8, ncol=len(methods), loc="lower center", bbox_to_anchor=(0.5, 1.0),
                  frameon=False)
        fig.tight_layout()
        try:
            with atomic_output(out / name) as tmp:
                fig.savefig(tmp, format="png", dpi=120)
        finally:
            plt.close(fig)
        figs[env] = name
    return figs
