"""The Chapter 3 study: the bedside system in simulation, beside dissertation §3.4-§3.6.

``taskcentric reproduce chapter3 [--budget quick|paper] [--workers K] --out DIR``
runs, in simulation, every evaluation of the dissertation's Chapter 3 and one
it did not have the trials for:

* §3.4 head estimation: the 8 synthetic people of
  :func:`~taskcentric.bedside.estimation.study_people` (52-95 kg, 1.60-1.87 m),
  50 pressure images each, the dissertation's centre-of-pressure estimator and
  ours (``head_estimation.csv``);
* §3.5 mannequin study (Tables 3.1 and 3.2): feeding, arm hygiene and bathing
  the legs on the 1.75 m, 48 kg ``mannequin`` shifted -15 / 0 / +15 cm across
  the bed, under the three conditions (``full``; ``no_bed_movement``: TOC's
  lookup on the room with the bed fixed and the bed never commanded;
  ``no_position_estimation``: the person assumed at the centre);
* the same three tasks and conditions over randomized trials (``randomized.csv``):
  per trial a shift across the bed drawn in +-15 cm and along it in +-5 cm, a
  person drawn around the mannequin (stature 1.70-1.80 m, mass 48-80 kg; TOC's
  lookups stay the mannequin's, as the dissertation's TOC used one body model,
  while the system's estimator and reach know the drawn person's stature and
  mass) and a seed for the sensors and the simulated user; trial ``i`` is the
  same situation for every task and condition (paired);
* §3.6 home study (Table 3.3): ``bedroom_home`` with ``henry`` (a person like
  Henry Evans, ``data/people/henry.yaml``), wiping the mouth, wiping the
  forehead and adjusting the blanket, the user's part simulated
  (:class:`~taskcentric.bedside.user.SimulatedUser`) (``home.csv``);
* a fault matrix: every fault of :data:`~taskcentric.bedside.run.FAULTS` on the
  three mannequin tasks, several seeds (``faults.csv``);

then ``report.md`` with each table beside the dissertation's and the figures
(every rate with its 95 % Wilson score interval), and ``study.json``: what the
report states beyond the CSVs (budget, seed, sizes, invocations, costs, TOC's
reach per lookup), so :func:`rerender` (``taskcentric reproduce chapter3 --report-only --out DIR``)
writes the report again from the folder alone. Every number, comparison and
ordering in the report is computed from its tables, an explanation is printed
only where the outcome it explains is there, and the report leads with the run's
role in the confirmation protocol (:mod:`taskcentric.protocol`; a development
run, with the confirmation runs found beside it) and the design changes made
after reading results (:data:`HISTORY`).

TOC's lookups (:mod:`taskcentric.bedside.lookups`) are built first, on first use,
in the lookup cache; they dominate the cost. Every finished run goes to
``DIR/study.sqlite`` at once (a :class:`~taskcentric.toc.store.ResultStore` bound to
:func:`study_problem`: the content of every task, room, person and the robot,
the budget's sizes and lookup settings, the seed and the version), so a killed
study reruns only what is missing, and a folder resumed with other settings is
refused saying what differs.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from taskcentric import __version__
from taskcentric.errors import InvalidInputError, ModelFileError
from taskcentric.protocol import confirmation_folders
from taskcentric.protocol import protocol as study_protocol
from taskcentric.protocol import role as study_role
from taskcentric.provenance import source_commit

ROOM = "bed"
MANNEQUIN = "mannequin"
HOME_ROOM = "bedroom_home"
HOME_PERSON = "henry"
MANNEQUIN_TASKS = ("feeding", "arm_hygiene", "bathing_legs")
HOME_TASKS = ("wiping_mouth", "wiping_forehead", "adjusting_blanket")
CONDITIONS = ("full", "no_bed_movement", "no_position_estimation")
SHIFTS_CM = (-15.0, 0.0, 15.0)
LOOKUP_SEED = 0  # TOC's offline sweep is the system's, not the trial's: one per budget
# the randomized trials' draws (uniform) [m, kg]
RANDOM_SHIFT_Y_M = 0.15
RANDOM_SHIFT_X_M = 0.05
RANDOM_STATURE_M = (1.70, 1.80)
RANDOM_MASS_KG = (48.0, 80.0)
# the home study: "we did not alter his position from where his caretaker lay him"
HOME_SHIFT_Y_M = 0.05
HOME_SHIFT_X_M = 0.03
FAULT_TIME_FACTOR = (0.5, 1.5)  # a fault starts at its default time times this draw

# ---------------------------------------------------------------- the dissertation's numbers
DISSERTATION_3_1 = {"full": (9, 9), "no_bed_movement": (3, 9), "no_position_estimation": (7, 9)}
# Table 3.2: (task, shift cm, condition) -> (success, goals reached, goals) (None: N/A)
_S, _F = True, False
DISSERTATION_3_2: dict[tuple[str, float, str], tuple[bool, int | None, int]] = {
    **{("feeding", s, "full"): (_S, 1, 1) for s in SHIFTS_CM},
    **{("feeding", s, "no_bed_movement"): (_F, None, 1) for s in SHIFTS_CM},
    **{("feeding", s, "no_position_estimation"): (_S, 1, 1) for s in SHIFTS_CM},
    **{("arm_hygiene", s, "full"): (_S, 6, 6) for s in SHIFTS_CM},
    ("arm_hygiene", -15.0, "no_bed_movement"): (_F, 5, 6),
    ("arm_hygiene", 0.0, "no_bed_movement"): (_F, 3, 6),
    ("arm_hygiene", 15.0, "no_bed_movement"): (_F, 5, 6),
    ("arm_hygiene", -15.0, "no_position_estimation"): (_S, 6, 6),
    ("arm_hygiene", 0.0, "no_position_estimation"): (_S, 6, 6),
    ("arm_hygiene", 15.0, "no_position_estimation"): (_F, 5, 6),
    **{("bathing_legs", s, "full"): (_S, 8, 8) for s in SHIFTS_CM},
    **{("bathing_legs", s, "no_bed_movement"): (_S, 8, 8) for s in SHIFTS_CM},
    ("bathing_legs", -15.0, "no_position_estimation"): (_F, 7, 8),
    ("bathing_legs", 0.0, "no_position_estimation"): (_S, 8, 8),
    ("bathing_legs", 15.0, "no_position_estimation"): (_S, 8, 8),
}
DISSERTATION_3_3 = {"wiping_mouth": (5, 5), "wiping_forehead": (5, 5),
                    "adjusting_blanket": (5, 5)}
DISSERTATION_HOME_TRIAL_S = 213.0  # "3 minutes and 33 seconds on average"
DISSERTATION_HEAD_Y_CM = (5.00, 2.54)  # mean, std over 8 people x 50 images
TASK_TITLES = {"feeding": "Feeding", "arm_hygiene": "Arm hygiene (arm skin care)",
               "bathing_legs": "Bathing legs", "wiping_mouth": "Wipe mouth",
               "wiping_forehead": "Wipe forehead", "adjusting_blanket": "Adjust blanket"}

# ---------------------------------------------------------------- CSV columns
HEAD_COLUMNS = ("person", "estimator", "images", "error_y_mean_cm", "error_y_std_cm",
                "error_x_mean_cm", "ms_per_image")
TABLE_3_1_COLUMNS = ("condition", "successes", "trials")
TABLE_3_2_COLUMNS = ("task", "shift_cm", "condition", "success", "goals_reached",
                     "goals_total", "outcome", "message", "posture")
RANDOMIZED_COLUMNS = ("task", "condition", "trials", "success_rate", "ci_low", "ci_high")
# setup_seconds + user_seconds = sim_seconds: the user's part is the do_task state (the
# simulated user's assumed time, bedside/user.py), the setup everything else
HOME_COLUMNS = ("task", "trial", "success", "sim_seconds", "wall_seconds", "setup_seconds",
                "user_seconds", "outcome", "message")
FAULT_COLUMNS = ("fault", "task", "seed", "outcome", "safety_violations", "replans")


@dataclass(frozen=True)
class StudySize:
    """How much of the study to run.

    Attributes:
        lookup_budget: the lookups' budget (:data:`taskcentric.bedside.lookups.SAMPLES`).
        mannequin_tasks, shifts_cm, conditions: Tables 3.1/3.2 (and the randomized
            trials' tasks and conditions).
        randomized_trials: trials per (task, condition).
        home_tasks, home_trials: Table 3.3.
        faults: the faults of the matrix; fault_seeds: seeds per (fault, task);
            fault_tasks: ``all`` runs every fault on every mannequin task, ``one``
            runs fault ``k`` on task ``k mod 3`` only.
        head_people, head_images: §3.4 (the first ``head_people`` study people).
    """

    lookup_budget: str = "paper"
    mannequin_tasks: tuple[str, ...] = MANNEQUIN_TASKS
    shifts_cm: tuple[float, ...] = SHIFTS_CM
    conditions: tuple[str, ...] = CONDITIONS
    randomized_trials: int = 100
    home_tasks: tuple[str, ...] = HOME_TASKS
    home_trials: int = 5
    faults: tuple[str, ...] | None = None  # None: every fault
    fault_seeds: int = 5
    fault_tasks: str = "all"
    head_people: int = 8
    head_images: int = 50

    def fault_names(self) -> tuple[str, ...]:
        from taskcentric.bedside.run import FAULTS

        return FAULTS if self.faults is None else self.faults

    def check(self) -> None:
        from taskcentric.bedside.lookups import SAMPLES
        from taskcentric.bedside.run import FAULTS

        if self.lookup_budget not in SAMPLES:
            raise InvalidInputError("lookup_budget", self.lookup_budget, choices=SAMPLES)
        for t in self.mannequin_tasks:
            if t not in MANNEQUIN_TASKS:
                raise InvalidInputError("mannequin_tasks", t, choices=MANNEQUIN_TASKS)
        for t in self.home_tasks:
            if t not in HOME_TASKS:
                raise InvalidInputError("home_tasks", t, choices=HOME_TASKS)
        for c in self.conditions:
            if c not in CONDITIONS:
                raise InvalidInputError("conditions", c, choices=CONDITIONS)
        for f in self.fault_names():
            if f not in FAULTS:
                raise InvalidInputError("faults", f, choices=FAULTS)
        for s in self.shifts_cm:
            if not (math.isfinite(s) and abs(s) <= 100 * RANDOM_SHIFT_Y_M + 1e-9):
                raise InvalidInputError("shifts_cm", s, "shifts within +-15 cm")
        if self.fault_tasks not in ("all", "one"):
            raise InvalidInputError("fault_tasks", self.fault_tasks, choices=("all", "one"))
        for name in ("randomized_trials", "home_trials", "fault_seeds", "head_people",
                     "head_images"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InvalidInputError(name, v, "a whole number >= 0")
        if not 0 <= self.head_people <= 8:
            raise InvalidInputError("head_people", self.head_people, "0 to 8 study people")


BUDGETS: dict[str, StudySize] = {
    # everything the dissertation ran, and >= 100 randomized trials per cell
    "paper": StudySize(),
    # CI: lookups of one sample (the person centred) by TOC's objective alone, 2
    # randomized trials per cell, 1 home trial per task, each fault once on one task
    "quick": StudySize(lookup_budget="quick", randomized_trials=2, home_trials=1,
                       fault_seeds=1, fault_tasks="one"),
}


# ---------------------------------------------------------------------------- problem


def study_problem(size: StudySize, *, budget: str, seed: int, robot: str = "pr2"):
    """The :class:`~taskcentric.digest.Problem` the study's store is bound to: the
    content of every task, room and person it runs, the robot, the lookups' settings,
    the sizes, the seed and the version."""
    from taskcentric.bedside import lookups
    from taskcentric.digest import Problem, canonical, digest, load_input

    tasks = sorted(set(size.mannequin_tasks) | set(size.home_tasks))
    contents = {
        "tasks": {t: canonical(load_input("task", t)) for t in tasks},
        "rooms": {r: canonical(load_input("room", r)) for r in (ROOM, HOME_ROOM)},
        "people": {p: canonical(load_input("person", p)) for p in (MANNEQUIN, HOME_PERSON)},
        "robot": canonical(load_input("robot", robot)),
    }
    components = {k: digest(v) for k, v in contents.items()}
    lb = size.lookup_budget
    components |= {
        "budget": str(budget),
        "size": json.dumps(asdict(size), sort_keys=True),
        "lookups": f"samples={lookups.SAMPLES[lb]},method={lookups.METHOD[lb]},"
                   f"search={lookups.SEARCH[lb]},seed={LOOKUP_SEED}",
        "seed": str(int(seed)),
        "version": __version__,
    }
    labels = {"budget": budget, "robot": robot}
    return Problem("chapter3_study", components, contents, labels)


# ---------------------------------------------------------------------------- jobs


def _rng(seed: int, *names: str | int) -> np.random.Generator:
    return np.random.default_rng(
        [int(seed)] + [zlib.crc32(str(n).encode()) for n in names])


def randomized_draw(seed: int, trial: int) -> dict[str, Any]:
    """Trial ``trial``'s situation: shifts [m], the person's stature [m] and mass [kg],
    and the run's seed; the same for every task and condition."""
    rng = _rng(seed, "randomized", trial)
    return {"shift_y": float(rng.uniform(-RANDOM_SHIFT_Y_M, RANDOM_SHIFT_Y_M)),
            "shift_x": float(rng.uniform(-RANDOM_SHIFT_X_M, RANDOM_SHIFT_X_M)),
            "stature_m": round(float(rng.uniform(*RANDOM_STATURE_M)), 3),
            "mass_kg": round(float(rng.uniform(*RANDOM_MASS_KG)), 1),
            "seed": int(rng.integers(2**31))}


def _person_file(out: Path, trial: int, draw: Mapping[str, Any]) -> str:
    """A person file for a drawn person (segments scaled from the 50th-percentile male,
    as the mannequin's)."""
    from taskcentric.errors import ModelFileError
    from taskcentric.fileio import atomic_write_text, read_text

    folder = out / "people"
    folder.mkdir(exist_ok=True)
    path = folder / f"trial_{trial:03d}.yaml"
    text = (f"# randomized trial {trial}: drawn around the mannequin (stature "
            f"{RANDOM_STATURE_M[0]:g}-{RANDOM_STATURE_M[1]:g} m, mass "
            f"{RANDOM_MASS_KG[0]:g}-{RANDOM_MASS_KG[1]:g} kg)\n"
            f"name: trial_{trial:03d}\nsex: male\nstature_m: {draw['stature_m']}\n"
            f"mass_kg: {draw['mass_kg']}\n")
    try:  # rewritten only if it differs (a FIFO or a folder there is refused, never read)
        same = read_text(path, kind="person file", max_bytes=64 * 1024) == text
    except ModelFileError:
        same = False
    if not same:
        atomic_write_text(path, text)
    return str(path.resolve())


def _run_job(kind: str, key_fields: dict[str, Any], *, task: str, room: str, person: str,
             lookup_person: str, shift_x: float = 0.0, shift_y: float = 0.0,
             condition: str = "full", faults: Mapping[str, float] | None = None,
             seed: int = 0, lookup_budget: str) -> dict[str, Any]:
    return {"kind": kind, **key_fields,
            "spec": {"task": task, "room": room, "person": person, "shift_x": shift_x,
                     "shift_y": shift_y, "condition": condition, "faults": dict(faults or {}),
                     "seed": seed},
            "lookup": {"task": task, "room": room, "person": lookup_person,
                       "condition": condition, "budget": lookup_budget}}


def study_jobs(size: StudySize, seed: int, out: Path) -> dict[str, dict[str, Any]]:
    """Every job of the study by store key (runs and the head-estimation table)."""
    from taskcentric.bedside.run import DEFAULT_FAULT_TIME

    lb = size.lookup_budget
    jobs: dict[str, dict[str, Any]] = {}
    if size.head_people and size.head_images:
        jobs[f"head|{size.head_people}|{size.head_images}"] = {
            "kind": "head", "people": size.head_people, "images": size.head_images,
            "seed": seed}
    for task in size.mannequin_tasks:
        for shift in size.shifts_cm:
            for cond in size.conditions:
                jobs[f"table|{task}|{shift:+.0f}|{cond}"] = _run_job(
                    "table", {"shift_cm": shift}, task=task, room=ROOM, person=MANNEQUIN,
                    lookup_person=MANNEQUIN, shift_y=shift / 100, condition=cond, seed=seed,
                    lookup_budget=lb)
    for i in range(size.randomized_trials):
        draw = randomized_draw(seed, i)
        person = _person_file(out, i, draw)
        for task in size.mannequin_tasks:
            for cond in size.conditions:
                jobs[f"randomized|{task}|{cond}|{i:04d}"] = _run_job(
                    "randomized", {"trial": i, "draw": draw}, task=task, room=ROOM,
                    person=person, lookup_person=MANNEQUIN, shift_x=draw["shift_x"],
                    shift_y=draw["shift_y"], condition=cond, seed=draw["seed"],
                    lookup_budget=lb)
    for task in size.home_tasks:
        for i in range(size.home_trials):
            rng = _rng(seed, "home", task, i)
            jobs[f"home|{task}|{i:02d}"] = _run_job(
                "home", {"trial": i}, task=task, room=HOME_ROOM, person=HOME_PERSON,
                lookup_person=HOME_PERSON,
                shift_x=float(rng.uniform(-HOME_SHIFT_X_M, HOME_SHIFT_X_M)),
                shift_y=float(rng.uniform(-HOME_SHIFT_Y_M, HOME_SHIFT_Y_M)),
                seed=int(rng.integers(2**31)), lookup_budget=lb)
    for k, fault in enumerate(size.fault_names()):
        tasks = (size.mannequin_tasks if size.fault_tasks == "all"
                 else size.mannequin_tasks[k % len(size.mannequin_tasks):][:1])
        for task in tasks:
            for s in range(size.fault_seeds):
                rng = _rng(seed, "fault", fault, task, s)
                at = DEFAULT_FAULT_TIME[fault] * float(rng.uniform(*FAULT_TIME_FACTOR))
                jobs[f"fault|{fault}|{task}|{s:02d}"] = _run_job(
                    "fault", {"fault": fault, "fault_seed": s}, task=task, room=ROOM,
                    person=MANNEQUIN, lookup_person=MANNEQUIN,
                    shift_y=float(rng.uniform(-RANDOM_SHIFT_Y_M, RANDOM_SHIFT_Y_M)),
                    faults={fault: round(at, 1)}, seed=int(rng.integers(2**31)),
                    lookup_budget=lb)
    return jobs


def lookup_jobs(jobs: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """The distinct lookups the run jobs need, by key ``task|toc room|person|budget``
    (``no_position_estimation`` shares the full system's lookup), costliest first."""
    out: dict[str, dict[str, Any]] = {}
    for job in jobs.values():
        lk = job.get("lookup")
        if lk is None:
            continue
        fixed = lk["condition"] == "no_bed_movement"
        key = (f"{lk['task']}|{lk['room']}{'_fixed_bed' if fixed else ''}|{lk['person']}|"
               f"{lk['budget']}")
        out.setdefault(key, {**lk, "condition": "no_bed_movement" if fixed else "full"})
    # bathing the legs and arm hygiene take several times feeding's optimizations
    cost = {"bathing_legs": 4, "arm_hygiene": 3, "adjusting_blanket": 2, "wiping_mouth": 2}
    return dict(sorted(out.items(), key=lambda kv: -cost.get(kv[1]["task"], 1)))


def _library_selector(task: str, room: str, person: str, condition: str, budget: str,
                      run_person: str):
    from taskcentric.bedside.estimation import known_model
    from taskcentric.bedside.lookups import LibrarySelector, cache_dir, toc_room
    from taskcentric.models.human import load_person

    lookup = _cached_lookup(task, room, person, condition, budget, str(cache_dir()))
    return LibrarySelector(lookup, task, toc_room(room, condition),
                           known_model(load_person(run_person)))


@lru_cache(maxsize=32)
def _cached_lookup(task: str, room: str, person: str, condition: str, budget: str, cache: str):
    from taskcentric.bedside.lookups import build_lookup, toc_room

    return build_lookup(task, toc_room(room, condition), person, budget=budget,
                        seed=LOOKUP_SEED, progress=False)


def build_lookup_job(job: dict[str, Any]) -> dict[str, Any]:
    """Build (or load) one lookup; its size and what its optimizations cost. Picklable."""
    from taskcentric.bedside.lookups import build_lookup, toc_room

    t0 = time.perf_counter()
    lookup = build_lookup(job["task"], toc_room(job["room"], job["condition"]), job["person"],
                          budget=job["budget"], seed=LOOKUP_SEED, progress=False)
    seconds = [float(r.get("seconds", 0.0)) for r in lookup.results_]
    return {**job, "samples": len(lookup.results_), "optimization_seconds": sum(seconds),
            "seconds": time.perf_counter() - t0}


def run_job(job: dict[str, Any],
            select_factory: Callable[..., Callable] | None = None) -> dict[str, Any]:
    """One job: a run of the bedside system (its ``result.json`` record) or the §3.4
    table. Picklable (module level); ``select_factory(task, room, person, condition,
    budget)`` replaces TOC's lookups (tests)."""
    t0 = time.perf_counter()
    if job["kind"] == "head":
        from taskcentric.bedside.estimation import head_estimation_table, study_people

        rows = head_estimation_table(study_people()[: job["people"]], images=job["images"],
                                     seed=job["seed"], pooled=True)
        return {"kind": "head", "rows": rows, "seconds": time.perf_counter() - t0}
    from taskcentric.bedside.run import RunSpec, run_setup

    lk = job["lookup"]
    if select_factory is None:
        # the system knows the person's stature and mass: TOC's stored configurations
        # are chosen among for them (lookups.LibrarySelector)
        select = _library_selector(lk["task"], lk["room"], lk["person"], lk["condition"],
                                   lk["budget"], job["spec"]["person"])
    else:
        select = select_factory(lk["task"], lk["room"], lk["person"], lk["condition"],
                                lk["budget"])
    result = run_setup(RunSpec(**job["spec"]), select)
    keep = {k: v for k, v in job.items() if k not in ("spec", "lookup")}
    return {**keep, "record": result.record, "seconds": time.perf_counter() - t0}


@dataclass
class StudyResult:
    """What :func:`run_study` wrote and found."""

    out: Path
    tables: dict[str, list[dict[str, Any]]]
    errors: dict[str, str]
    computed: int
    wall_seconds: float


def run_study(
    out: str | Path,
    *,
    budget: str = "paper",
    size: StudySize | None = None,
    seed: int = 0,
    workers: int = 1,
    progress: Callable[[int, int, str], None] | None = None,
    select_factory: Callable[..., Callable] | None = None,
    command: str | None = None,
) -> StudyResult:
    """Run (or resume) the study into ``out``: store, CSVs, figures, report.md.

    Args:
        budget: ``quick`` or ``paper`` (:data:`BUDGETS`); ``size`` overrides its sizes.
        seed: seeds every draw (shifts, people, run seeds, fault times).
        workers: local processes (1 runs in this process).
        progress: ``(done, total, note)`` after each finished lookup or run.
        select_factory: replaces TOC's lookups (runs then go in this process).
        command: the command line, for the report.
    """
    from taskcentric.evaluation.study import open_study_store

    if budget not in BUDGETS:
        raise InvalidInputError("--budget", budget, choices=BUDGETS)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError("--workers", workers, "a number of processes >= 1")
    size = size or BUDGETS[budget]
    size.check()
    _check_planner()
    t0 = time.perf_counter()
    out = Path(out)
    problem = study_problem(size, budget=budget, seed=seed)
    store = open_study_store(out, problem)
    try:
        jobs = study_jobs(size, seed, out)
        todo = {k: j for k, j in jobs.items() if k not in store}
        errors: dict[str, str] = {}
        computed = 0
        if select_factory is None:
            needed = lookup_jobs(todo)
            missing = {f"lookup|{k}": j for k, j in needed.items()
                       if f"lookup|{k}" not in store or not _lookup_cached(j)}
            for done, (key, res) in enumerate(_execute(missing, workers, build_lookup_job),
                                              start=1):
                if isinstance(res, BaseException):
                    errors[key] = f"{type(res).__name__}: {res}"
                else:
                    store.put(key, {}, res, res["seconds"])
                _tell(progress, done, len(missing), key, res)
            # runs whose lookup could not be built are left for the next invocation
            failed = {k.split("|", 1)[1] for k in errors}
            todo = {k: j for k, j in todo.items() if j.get("lookup") is None
                    or _lookup_key(j["lookup"]) not in failed}
        runner = run_job if select_factory is None else _bound(select_factory)
        jobs_run = _execute(todo, 1 if select_factory else workers, runner)
        for done, (key, res) in enumerate(jobs_run, start=1):
            if isinstance(res, BaseException):
                errors[key] = f"{type(res).__name__}: {res}"
            else:
                store.put(key, {}, res, res["seconds"])  # stored before anything else
                computed += 1
            _tell(progress, done, len(todo), key, res)
        wall = time.perf_counter() - t0
        store.put(f"invocation|{_now()}", {}, {
            "command": command or "run_study", "budget": budget, "workers": workers,
            "computed": computed, "errors": len(errors), "wall_seconds": wall,
            "commit": source_commit()}, wall)
        results = {k: store.get(k).result for k in jobs if k in store}
        lookups = {k: s.result for k, s in store.items() if k.startswith("lookup|")}
        invocations = [s.result for k, s in store.items() if k.startswith("invocation|")]
    finally:
        store.close()
    tables = study_tables(results, size)
    tables["lookups"] = lookup_reach(lookups) if select_factory is None else []
    write_outputs(out, tables, results, size=size, budget=budget, seed=seed, errors=errors,
                  lookups=lookups, invocations=invocations)
    return StudyResult(out, tables, errors, computed, time.perf_counter() - t0)


def _check_planner() -> None:
    """Refuse before any work when the planner is missing (the pip line)."""
    from taskcentric.bedside import planning

    planning.plan(planning.INITIAL_STATE, "feeding", "autobed")


def _lookup_key(lk: Mapping[str, Any]) -> str:
    fixed = lk["condition"] == "no_bed_movement"
    return f"{lk['task']}|{lk['room']}{'_fixed_bed' if fixed else ''}|{lk['person']}|{lk['budget']}"


def _lookup_cached(job: Mapping[str, Any]) -> bool:
    """Whether the cache holds this lookup (a stored entry may have been deleted)."""
    from taskcentric.bedside import lookups

    stem = f"{job['task']}_{Path(job['room']).stem}"
    suffix = "_fixed_bed" if job["condition"] == "no_bed_movement" else ""
    pattern = f"{stem}{suffix}_{Path(job['person']).stem}_{job['budget']}_*.json"
    return any(lookups.cache_dir().glob(pattern))


class _bound:
    """``run_job`` with an injected selector factory (picklable if the factory is)."""

    def __init__(self, factory: Callable[..., Callable]) -> None:
        self.factory = factory

    def __call__(self, job: dict[str, Any]) -> dict[str, Any]:
        return run_job(job, self.factory)


def _execute(jobs: Mapping[str, dict[str, Any]], workers: int, fn: Callable):
    """(key, result or the exception it raised) as the jobs finish."""
    from taskcentric.toc.sweep import run_jobs

    if not jobs:
        return
    outcomes = (_in_process(jobs, fn) if workers == 1
                else run_jobs(jobs, min(workers, len(jobs)), None, fn=fn))
    try:
        yield from outcomes
    finally:
        outcomes.close()  # stops the pool at once, also on Ctrl-C


def _tell(progress: Callable[[int, int, str], None] | None, done: int, total: int, key: str,
          res: Any) -> None:
    if progress:
        progress(done, total, f"{key}: failed ({type(res).__name__})"
                 if isinstance(res, BaseException) else key)


def _in_process(jobs: Mapping[str, dict[str, Any]], fn: Callable):
    for key, job in jobs.items():
        try:
            yield key, fn(job)
        except Exception as e:  # one bad run must not end the study
            yield key, e


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


# ---------------------------------------------------------------------------- tables


def study_tables(results: Mapping[str, Mapping[str, Any]], size: StudySize
                 ) -> dict[str, list[dict[str, Any]]]:
    """The CSV rows of every table from the stored results (missing runs left out)."""
    from taskcentric.evaluation.study import wilson_interval

    tables: dict[str, list[dict[str, Any]]] = {k: [] for k in (
        "head_estimation", "table_3_1", "table_3_2", "randomized", "home", "faults")}
    head = next((r for k, r in results.items() if k.startswith("head|")), None)
    if head is not None:
        tables["head_estimation"] = [{c: r[c] for c in HEAD_COLUMNS} for r in head["rows"]]
    for cond in size.conditions:
        recs = [r["record"] for k, r in results.items()
                if k.startswith("table|") and r["record"]["condition"] == cond]
        tables["table_3_1"].append({"condition": cond,
                                    "successes": sum(bool(r["success"]) for r in recs),
                                    "trials": len(recs)})
    for task in size.mannequin_tasks:
        for shift in size.shifts_cm:
            for cond in size.conditions:
                r = results.get(f"table|{task}|{shift:+.0f}|{cond}")
                if r is None:
                    continue
                rec = r["record"]
                tables["table_3_2"].append({
                    "task": task, "shift_cm": shift, "condition": cond,
                    "success": bool(rec["success"]), "goals_reached": rec["goals_reached"],
                    "goals_total": rec["goals_total"], "outcome": rec["outcome"],
                    "message": rec["message"], "posture": _posture_detail(rec)})
    for task in (*size.mannequin_tasks, "all"):
        for cond in size.conditions:
            prefix = f"randomized|{task}|{cond}|" if task != "all" else "randomized|"
            recs = [r["record"] for k, r in results.items() if k.startswith(prefix)
                    and r["record"]["condition"] == cond]
            if task == "all" and len(size.mannequin_tasks) < 2:
                continue
            n, s = len(recs), sum(bool(r["success"]) for r in recs)
            lo, hi = wilson_interval(s, n)
            tables["randomized"].append({
                "task": task, "condition": cond, "trials": n,
                "success_rate": s / n if n else math.nan, "ci_low": lo, "ci_high": hi,
                "successes": s})
    for task in size.home_tasks:
        for i in range(size.home_trials):
            r = results.get(f"home|{task}|{i:02d}")
            if r is None:
                continue
            rec = r["record"]
            user = user_seconds(rec["states"])
            tables["home"].append({"task": task, "trial": i, "success": bool(rec["success"]),
                                   "sim_seconds": rec["sim_seconds"],
                                   "wall_seconds": rec["wall_seconds"],
                                   "setup_seconds": round(rec["sim_seconds"] - user, 2),
                                   "user_seconds": round(user, 2), "states": rec["states"],
                                   "outcome": rec["outcome"], "message": rec["message"]})
    for key in sorted(k for k in results if k.startswith("fault|")):
        r = results[key]
        rec = r["record"]
        tables["faults"].append({"fault": r["fault"], "task": rec["task"],
                                 "seed": r["fault_seed"], "outcome": rec["outcome"],
                                 "safety_violations": rec["safety_violations"],
                                 "replans": rec["replans"], "message": rec["message"],
                                 "at_s": next(iter(rec["faults"].values()), None)})
    return tables


def user_seconds(states: Sequence[Mapping[str, Any]]) -> float:
    """The simulated time [s] of a run's ``do_task`` states: from the hand-over to the
    user's "done", the simulated user's assumed time (:data:`~taskcentric.bedside.user.
    TASK_SECONDS`); 0 for a run that never handed over."""
    return float(sum(s["end_s"] - s["start_s"] for s in states
                     if s["name"] == "do_task" and s["end_s"] is not None))


def _posture_detail(rec: Mapping[str, Any]) -> str:
    """For feeding's posture check: the head rest TOC chose and where the bed stopped."""
    if rec["task"] != "feeding":
        return ""
    parts = []
    for a in rec["achieved"]:
        configs = rec["configs"]
        c = configs[a["config_index"]] if a["config_index"] < len(configs) else {}
        reached = math.degrees(a["bed/head_rest"])
        parts.append(f"TOC chose {c['bed']['head_rest_deg']:.1f} deg, the bed stopped at "
                     f"{reached:.1f} deg" if c.get("bed") else
                     f"the bed stayed at {reached:.1f} deg")
    return "; ".join(parts)


def lookup_reach(lookup_rows: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """TOC's own reach in each lookup the study used (from the cache; none when a lookup
    is not there): reachability over its samples, and, where it never reaches every
    goal, the goals its configurations for the centred person miss (exact model)."""
    from taskcentric.bedside.lookups import build_lookup, toc_room

    rows = []
    for key, job in sorted(lookup_rows.items()):
        if not _lookup_cached(job):
            continue
        lk = build_lookup(job["task"], toc_room(job["room"], job["condition"]), job["person"],
                          budget=job["budget"], seed=LOOKUP_SEED, progress=False)
        reach = [float(r.get("reachability", math.nan)) for r in lk.results_]
        row = {"lookup": key.removeprefix("lookup|"), "task": job["task"],
               "condition": job["condition"], "room": job["room"], "samples": len(reach),
               "reach_min": min(reach), "reach_max": max(reach),
               "seconds": float(job.get("optimization_seconds", math.nan)), "missed": []}
        if row["reach_max"] < 1.0 - 1e-6:
            row["missed"] = _missed_goals(lk, job)
        rows.append(row)
    return rows


def _missed_goals(lk, job: Mapping[str, Any]) -> list[str]:
    """The goals the centred sample's configurations miss, in the exact model."""
    from taskcentric.bedside.lookups import toc_room
    from taskcentric.models.scene import Scene
    from taskcentric.reach import ReachEvaluator
    from taskcentric.tasks import load_task

    i = int(np.argmin(np.abs(lk.X_).sum(axis=1)))
    task = load_task(job["task"])
    scene = Scene(toc_room(job["room"], job["condition"]), job["person"], variant="exact")
    reached = np.zeros(task.n_goals, dtype=bool)
    names = list(lk.feature_names_)
    for c in lk.results_[i]["configs"]:
        values = {"base_x": c["base"]["x"], "base_y": c["base"]["y"],
                  "base_theta": c["base"]["theta"], "torso": c["torso"],
                  **{n: float(v) for n, v in zip(names, lk.X_[i])}}
        if c.get("bed"):
            values |= {"bed/height": c["bed"]["height"],
                       "bed/head_rest": math.radians(c["bed"]["head_rest_deg"])}
        scene.configure(values, arm=task.arm)
        reached |= ReachEvaluator(scene, arm=task.arm).evaluate_task(task).reached
    return [f"{g.frame} {tuple(round(v, 3) for v in g.position)}"
            for g, ok in zip(task.goals, reached) if not ok]


def _csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    from taskcentric.fileio import atomic_write_text

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore",
                       lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({c: _fmt(r.get(c)) for c in columns})
    atomic_write_text(path, buf.getvalue())


def _fmt(v: Any) -> Any:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return v


# ---------------------------------------------------------------------------- outputs

STUDY = "chapter3"  # the study's name in taskcentric.protocol
STUDY_JSON = "study.json"
STUDY_JSON_SCHEMA = 1
FIGURE_FILES = {"table_3_1": "table_3_1.png", "randomized": "randomized.png",
                "head_estimation": "head_estimation.png", "home_states": "home_states.png"}
CSV_FILES = {"head_estimation": ("head_estimation.csv", HEAD_COLUMNS),
             "table_3_1": ("table_3_1.csv", TABLE_3_1_COLUMNS),
             "table_3_2": ("table_3_2.csv", TABLE_3_2_COLUMNS),
             "randomized": ("randomized.csv", RANDOMIZED_COLUMNS),
             "home": ("home.csv", HOME_COLUMNS),
             "faults": ("faults.csv", FAULT_COLUMNS)}


@dataclass(frozen=True)
class RunFacts:
    """What a report states beyond its tables: how the run was made and what it cost
    (``None``: not known, printed as "-").

    Attributes:
        invocations: per invocation of the study, oldest first: ``command``, ``commit``,
            ``wall_seconds`` [s], ``computed`` (jobs), ``workers``.
        version: the taskcentric version that ran it.
        runs: runs in the store; run_seconds: their worker time [s];
            median_run_seconds: the median run's wall time [s].
        lookups: TOC lookups used; optimizations: their samples;
            optimization_seconds: what building them took [s].
        source: where these facts come from (the run's store, or a report.md).
    """

    invocations: tuple[dict[str, Any], ...] = ()
    version: str | None = None
    runs: int | None = None
    run_seconds: float | None = None
    median_run_seconds: float | None = None
    lookups: int | None = None
    optimizations: int | None = None
    optimization_seconds: float | None = None
    source: str = "the run's store"


def run_facts(results: Mapping[str, Mapping[str, Any]], lookups: Mapping[str, Any],
              invocations: Sequence[Mapping[str, Any]]) -> RunFacts:
    """The facts of a run from its stored results, lookups and invocations."""
    runs = [r for k, r in results.items() if not k.startswith("head|")]
    keep = ("command", "commit", "wall_seconds", "computed", "workers")
    return RunFacts(
        invocations=tuple({k: inv.get(k) for k in keep} for inv in invocations),
        version=__version__, runs=len(runs),
        run_seconds=sum(float(r.get("seconds", 0.0)) for r in runs),
        median_run_seconds=_median_run_seconds(results), lookups=len(lookups),
        optimizations=sum(int(v.get("samples", 0)) for v in lookups.values()),
        optimization_seconds=sum(float(v.get("optimization_seconds", 0.0))
                                 for v in lookups.values()))


def write_outputs(out: Path, tables: Mapping[str, list[dict[str, Any]]],
                  results: Mapping[str, Mapping[str, Any]], *, size: StudySize, budget: str,
                  seed: int, errors: Mapping[str, str], lookups: Mapping[str, Any],
                  invocations: Sequence[Mapping[str, Any]]) -> None:
    """The six CSVs, the figures, study.json (what the report needs beyond the CSVs,
    for :func:`rerender`) and report.md."""
    from taskcentric.fileio import atomic_write_text

    for name, (file, columns) in CSV_FILES.items():
        _csv(out / file, tables[name], columns)
    figures = {
        "table_3_1": table_3_1_png(tables["table_3_1"], out / "table_3_1.png"),
        "randomized": randomized_png(tables["randomized"], out / "randomized.png"),
        "head_estimation": head_estimation_png(tables["head_estimation"],
                                               out / "head_estimation.png"),
        "home_states": home_states_png(tables["home"], out / "home_states.png"),
    }
    facts = run_facts(results, lookups, invocations)
    _write_study_json(out, {"budget": budget, "seed": int(seed), "size": asdict(size),
                            "errors": dict(errors), "facts": asdict(facts),
                            "lookups": list(tables.get("lookups", [])),
                            "source": "written by run_study with the CSVs"})
    report = report_text(tables, size=size, budget=budget, seed=seed, errors=errors,
                         facts=facts, out=out,
                         figures={k: v.name for k, v in figures.items() if v is not None})
    atomic_write_text(out / "report.md", report)


def _write_study_json(out: Path, meta: Mapping[str, Any]) -> None:
    from taskcentric.fileio import atomic_write_text

    doc = {"schema": STUDY_JSON_SCHEMA, "study": STUDY, **meta}
    atomic_write_text(out / STUDY_JSON, json.dumps(doc, indent=1, default=_json_default) + "\n")


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"{type(v).__name__} is not JSON")


# ---------------------------------------------------------------------------- re-rendering


@dataclass(frozen=True)
class Rerendered:
    """What :func:`rerender` wrote.

    Attributes:
        report: the report.md written.
        study_json: the study.json it read (or wrote, reconstructed from the old report).
        reconstructed: whether study.json was reconstructed from the old report.md now.
        unknown: what neither study.json nor the old report gave (printed as "-").
    """

    report: Path
    study_json: Path
    reconstructed: bool
    unknown: tuple[str, ...]


def rerender(out: str | Path) -> Rerendered:
    """Write ``out/report.md`` again from the folder's CSVs, without recomputing a run.

    What the report needs beyond the CSVs (budget, seed, sizes, invocations, costs,
    TOC's reach per lookup, errors) comes from ``out/study.json``. A folder written
    before study.json existed gets one reconstructed from its old report.md, each
    item only where that report states it unambiguously (the rest is printed as
    "-"); the CSVs and figures are left as they are.

    Raises:
        ModelFileError: no such folder, a CSV missing or unreadable, or neither
            study.json nor a report.md that names the budget and the seed.
    """
    out = Path(out)
    if not out.is_dir():
        raise ModelFileError(str(out), "no such study folder")
    tables = read_tables(out)
    path = out / STUDY_JSON
    unknown: list[str] = []
    reconstructed = not path.exists()
    if reconstructed:
        report = out / "report.md"
        if not report.is_file():
            raise ModelFileError(str(out), f"neither {STUDY_JSON} nor a report.md to take the "
                                 "budget and the seed from")
        meta = meta_from_report(report.read_text(encoding="utf-8"))
        unknown = list(meta.pop("unknown"))
        if meta.get("budget") is None or meta.get("seed") is None:
            raise ModelFileError(str(report), "names no budget or seed (its first lines: "
                                 "'# Chapter 3 study in simulation (<budget> budget)', "
                                 "'Produced by ... seed <seed>.')")
        meta["size"] = asdict(_size_from_tables(tables, meta["budget"]))
        meta["source"] = (f"reconstructed from the folder's report.md by rerender at commit "
                          f"{source_commit()}")
        meta["unknown"] = unknown
        _write_study_json(out, meta)
    meta = read_study_json(path)
    unknown = list(meta.get("unknown", unknown))
    _apply_details(tables, meta.get("details", {}))
    tables["lookups"] = [dict(r) for r in meta.get("lookups") or []]
    size = _size_from_json(meta["size"])
    facts = RunFacts(**{**meta["facts"],
                        "invocations": tuple(meta["facts"].get("invocations", ())),
                        "source": meta.get("source", "study.json")})
    figures = {k: f for k, f in FIGURE_FILES.items() if (out / f).is_file()}
    text = report_text(tables, size=size, budget=meta["budget"], seed=int(meta["seed"]),
                       errors=meta.get("errors") or {}, facts=facts, figures=figures, out=out,
                       rendered_at=source_commit())
    from taskcentric.fileio import atomic_write_text

    atomic_write_text(out / "report.md", text)
    return Rerendered(out / "report.md", path, reconstructed, tuple(unknown))


def read_study_json(path: Path) -> dict[str, Any]:
    """A folder's study.json (ModelFileError if it is not one)."""
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ModelFileError(str(path), f"cannot be read as JSON ({e})") from None
    missing = [k for k in ("budget", "seed", "size", "facts") if k not in meta]
    if not isinstance(meta, dict) or meta.get("study") != STUDY or missing:
        raise ModelFileError(str(path), f"is not a {STUDY} study.json (missing: "
                             f"{', '.join(missing) or 'the study name'})")
    return meta


def read_tables(out: Path, *, missing_ok: bool = False) -> dict[str, list[dict[str, Any]]]:
    """The six tables from a folder's CSVs, typed as :func:`study_tables` makes them
    (columns an older CSV lacks are ``None``). A missing CSV raises ModelFileError,
    or with ``missing_ok`` gives an empty table."""
    tables: dict[str, list[dict[str, Any]]] = {}
    for name, (file, _) in CSV_FILES.items():
        path = out / file
        if not path.is_file():
            if missing_ok:
                tables[name] = []
                continue
            raise ModelFileError(str(path), "missing (the study writes it when it finishes)")
        try:
            with path.open(newline="", encoding="utf-8") as f:
                rows = list(csv.DictReader(f))
            tables[name] = [_typed(r) for r in rows]
        except (OSError, ValueError, KeyError, csv.Error) as e:
            raise ModelFileError(str(path), f"cannot be read ({type(e).__name__}: {e})"
                                 ) from None
    for r in tables["randomized"]:
        n, rate = r["trials"], r["success_rate"]
        r["successes"] = round(rate * n) if n and not math.isnan(rate) else 0
    return tables


_INT = {"successes", "trials", "goals_reached", "goals_total", "trial", "seed",
        "safety_violations", "replans", "images"}
_FLOAT = {"shift_cm", "success_rate", "ci_low", "ci_high", "sim_seconds", "wall_seconds",
          "setup_seconds", "user_seconds", "error_y_mean_cm", "error_y_std_cm",
          "error_x_mean_cm", "ms_per_image"}


def _typed(row: Mapping[str, str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in row.items():
        if k in _INT:
            out[k] = None if v in ("", None) else int(v)
        elif k in _FLOAT:
            out[k] = math.nan if k in ("success_rate", "ci_low", "ci_high") and v == "" else (
                None if v in ("", None) else float(v))
        elif k == "success":
            if v not in ("True", "False"):
                raise ValueError(f"success {v!r} is not True or False")
            out[k] = v == "True"
        else:
            out[k] = v
    for k in ("outcome", "message", "posture"):
        if out.get(k) == "":
            out[k] = None
    return out


def _apply_details(tables: Mapping[str, list[dict[str, Any]]],
                   details: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> None:
    """Fill what an older CSV lacks (outcome, message, posture) from study.json's details
    (reconstructed from the old report); a run the report did not describe keeps None."""
    for r in tables["table_3_2"]:
        d = details.get("table_3_2", {}).get(f"{r['task']}|{r['shift_cm']:+.0f}|"
                                              f"{r['condition']}", {})
        for k in ("outcome", "message", "posture"):
            if r.get(k) is None and d.get(k) is not None:
                r[k] = d[k]
    for r in tables["home"]:
        d = details.get("home", {}).get(f"{r['task']}|{r['trial']}", {})
        for k in ("outcome", "message"):
            if r.get(k) is None and d.get(k) is not None:
                r[k] = d[k]
    for name in ("table_3_2", "home"):
        for r in tables[name]:
            if r.get("outcome") is None and r["success"]:
                r["outcome"] = "success"  # a success has no other outcome
            r.setdefault("message", None)
            r.setdefault("posture", None)
            r.setdefault("states", [])


def _size_from_json(d: Mapping[str, Any]) -> StudySize:
    fields = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}
    return StudySize(**fields)


def _size_from_tables(tables: Mapping[str, list[dict[str, Any]]], budget: str) -> StudySize:
    """The sizes a folder's CSVs show (for a folder written before study.json)."""
    t32, rand, home, faults = (tables[k] for k in ("table_3_2", "randomized", "home",
                                                   "faults"))
    head = [r for r in tables["head_estimation"] if r["person"] != "all"]
    fault_names = tuple(dict.fromkeys(r["fault"] for r in faults))
    tasks = tuple(dict.fromkeys(r["task"] for r in t32)) or MANNEQUIN_TASKS
    every = all({r["task"] for r in faults if r["fault"] == f} >= set(tasks)
                for f in fault_names)
    return StudySize(
        lookup_budget=budget if budget in BUDGETS else "paper", mannequin_tasks=tasks,
        shifts_cm=tuple(dict.fromkeys(r["shift_cm"] for r in t32)) or SHIFTS_CM,
        conditions=tuple(r["condition"] for r in tables["table_3_1"]) or CONDITIONS,
        randomized_trials=max((r["trials"] for r in rand if r["task"] != "all"), default=0),
        home_tasks=tuple(dict.fromkeys(r["task"] for r in home)),
        home_trials=max((r["trial"] + 1 for r in home), default=0),
        faults=fault_names, fault_seeds=max((r["seed"] + 1 for r in faults), default=0),
        fault_tasks="all" if every else "one",
        head_people=len({r["person"] for r in head}),
        head_images=head[0]["images"] if head else 0)


# what an old report.md states, line by line (the formats report_text still writes)
_RE_TITLE = re.compile(r"^# Chapter 3 study in simulation \((\w+) budget\)$", re.M)
_RE_PRODUCED = re.compile(r"^Produced by `(.+?)` at commit `([^`]+)` \(taskcentric ([^)]+)\), "
                          r"seed (\d+)\.$", re.M)
_RE_WALL = re.compile(r"^Wall time per invocation: (.*?)\. Compute: (\S+) runs took (\S+) s "
                      r"of worker time \(median (\S+) s per run\); the (\S+) TOC lookups (\S+) "
                      r"optimizations, (\S+) s when they were built\.$", re.M)
_RE_INVOCATION = re.compile(r"(\d+) s \((\d+) jobs computed, (\d+) workers, commit ([^)]+)\)")
_RE_LOOKUP = re.compile(r"^\| (\S+) / (\S+) / (\S+) / (\w+) \| (\d+) \| ([\d.]+)-([\d.]+) \| "
                        r"(\S+) \| (.*) \|$")
_RE_FAIL_32 = re.compile(r"^- (\w+) ([+-]\d+) cm, (\w+): (.*)$")
_RE_FAIL_HOME = re.compile(r"^- (\w+) trial (\d+): (\w+): (.*)$")
_RE_POSTURE = re.compile(r"^(.*the head rest is below [\d.]+ deg for feeding) \(((?:TOC chose|"
                         r"the bed stayed).*)\)$")


def _section(text: str, heading: str) -> list[str]:
    """The lines of ``heading``'s section (up to the next heading of its level or above)."""
    lines = text.splitlines()
    level = heading.split(" ", 1)[0]
    try:
        i = lines.index(heading)
    except ValueError:
        return []
    body = []
    for line in lines[i + 1:]:
        if line.startswith("#") and len(line.split(" ", 1)[0]) <= len(level):
            break
        body.append(line)
    return body


def _number(s: str, kind: type) -> Any:
    try:
        v = kind(s)
    except ValueError:
        return None
    return None if isinstance(v, float) and math.isnan(v) else v


def meta_from_report(text: str) -> dict[str, Any]:
    """What study.json holds, reconstructed from a report.md :func:`report_text` wrote:
    each item only where its line is there and parses; ``unknown`` lists the rest."""
    unknown = []
    meta: dict[str, Any] = {"budget": None, "seed": None}
    if m := _RE_TITLE.search(text):
        meta["budget"] = m.group(1)
    facts: dict[str, Any] = {}
    if m := _RE_PRODUCED.search(text):
        command, commit, version, seed = m.groups()
        meta["seed"] = int(seed)
        facts["version"] = version
    else:
        command = commit = None
        unknown.append("the command, commit, version and seed")
    if m := _RE_WALL.search(text):
        invs = [{"wall_seconds": float(w), "computed": int(c), "workers": int(k),
                 "commit": cm, "command": None}
                for w, c, k, cm in _RE_INVOCATION.findall(m.group(1))]
        if invs:  # the first line names the last invocation's command and commit
            invs[-1] |= {"command": command, "commit": commit}
        facts |= {"invocations": invs, "runs": _number(m.group(2), int),
                  "run_seconds": _number(m.group(3), float),
                  "median_run_seconds": _number(m.group(4), float),
                  "lookups": _number(m.group(5), int),
                  "optimizations": _number(m.group(6), int),
                  "optimization_seconds": _number(m.group(7), float)}
    else:
        facts["invocations"] = ([{"command": command, "commit": commit}]
                                if command else [])
        unknown.append("the wall times and the compute")
    meta["facts"] = facts
    # the report writes an Errors section whenever a job raised
    meta["errors"] = {m.group(1): m.group(2) for line in _section(text, "## Errors")
                      if (m := re.match(r"^- `([^`]+)`: (.*)$", line))}
    lookups = []
    for line in _section(text, "## TOC's lookups"):
        if m := _RE_LOOKUP.match(line):
            task, room, person, budget, n, lo, hi, secs, missed = m.groups()
            lookups.append({
                "lookup": f"{task}|{room}|{person}|{budget}", "task": task,
                "condition": "no_bed_movement" if room.endswith("_fixed_bed") else "full",
                "room": room.removesuffix("_fixed_bed"), "samples": int(n),
                "reach_min": float(lo), "reach_max": float(hi),
                "seconds": _number(secs, float) if secs != "-" else None,
                "missed": [] if missed == "-" else re.split(r"(?<=\)), ", missed)})
    if not lookups:
        unknown.append("TOC's reach per lookup")
    meta["lookups"] = lookups
    meta["details"] = {"table_3_2": _details_3_2(text), "home": _details_home(text)}
    meta["unknown"] = unknown
    return meta


def _details_3_2(text: str) -> dict[str, dict[str, Any]]:
    """Outcome, message and posture of Table 3.2's runs as the old report states them
    (outcomes from the table's cells, messages and postures from its failure list)."""
    titles = {v: k for k, v in TASK_TITLES.items()}
    out: dict[str, dict[str, Any]] = {}
    for line in _section(text, "### Table 3.2"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 + len(CONDITIONS) or cells[0] not in titles:
            continue
        shift = re.match(r"^([+-]\d+) cm$", cells[1])
        for cond, cell in zip(CONDITIONS, cells[2:]):
            m = re.match(r"^(success|failure|safe stop) \S+ \(", cell)
            if shift and m:
                out[f"{titles[cells[0]]}|{shift.group(1)}|{cond}"] = {
                    "outcome": m.group(1).replace(" ", "_")}
    for line in _section(text, "### Table 3.2"):
        if (m := _RE_FAIL_32.match(line)) and (d := out.get("|".join(m.groups()[:3]))):
            message = m.group(4)
            if pm := _RE_POSTURE.match(message):
                message, d["posture"] = pm.groups()
            d["message"] = message
    return out


def _details_home(text: str) -> dict[str, dict[str, Any]]:
    return {f"{m.group(1)}|{m.group(2)}": {"outcome": m.group(3), "message": m.group(4)}
            for line in _section(text, "## §3.6 Home study (Table 3.3)")
            if (m := _RE_FAIL_HOME.match(line))}



# ---------------------------------------------------------------------------- figures


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _rate_bars(k: int, n: int) -> tuple[float, float, float]:
    """``(rate %, minus %, plus %)`` with the 95 % Wilson interval as the error bar."""
    from taskcentric.evaluation.study import wilson_interval

    if n == 0:
        return math.nan, 0.0, 0.0
    lo, hi = wilson_interval(k, n)
    p = k / n
    return 100 * p, max(0.0, 100 * (p - lo)), max(0.0, 100 * (hi - p))


def figure_data_3_1(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """What Table 3.1's figure draws: per condition ours and the dissertation's rates
    [%] with their 95 % Wilson intervals [%]."""
    data = []
    for r in rows:
        dk, dn = DISSERTATION_3_1[r["condition"]]
        ours = _rate_bars(r["successes"], r["trials"])
        diss = _rate_bars(dk, dn)
        data.append({"condition": r["condition"], "ours": ours, "ours_k": r["successes"],
                     "ours_n": r["trials"], "dissertation": diss, "dissertation_k": dk,
                     "dissertation_n": dn})
    return data


def table_3_1_png(rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Success by condition: ours beside the dissertation's Table 3.1, 95 % Wilson bars."""
    if not rows:
        return None
    from taskcentric.models.render import save_figure

    plt = _plt()
    data = figure_data_3_1(rows)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    x = np.arange(len(data))
    for j, (who, colour) in enumerate((("ours", "#1f77b4"), ("dissertation", "#aaaaaa"))):
        vals = [d[who][0] for d in data]
        err = [[d[who][1] for d in data], [d[who][2] for d in data]]
        bars = ax.bar(x + (j - 0.5) * 0.38, vals, 0.38, yerr=err, capsize=3, color=colour,
                      label="simulation (ours)" if who == "ours" else "dissertation (real)")
        for b, d in zip(bars, data):
            ax.text(b.get_x() + b.get_width() / 2, 2, f"{d[who + '_k']}/{d[who + '_n']}",
                    ha="center", va="bottom", fontsize=8,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none"})
    ax.set_xticks(x, [d["condition"].replace("_", " ") for d in data])
    ax.set_ylabel("tasks succeeded [%]")
    ax.set_ylim(0, 105)
    ax.set_title("Table 3.1: success by condition (error bars: 95 % Wilson score intervals)",
                 fontsize=10, pad=24)
    ax.legend(fontsize=8, ncol=2, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def figure_data_randomized(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """What the randomized figure draws: per (task, condition) the rate [%] and its 95 %
    Wilson interval as error bar lengths [%]."""
    return [{"task": r["task"], "condition": r["condition"],
             "bar": _rate_bars(r["successes"], r["trials"]), "trials": r["trials"]}
            for r in rows]


def randomized_png(rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Randomized success per task and condition, 95 % Wilson bars."""
    if not rows or not any(r["trials"] for r in rows):
        return None
    from taskcentric.models.render import save_figure

    plt = _plt()
    data = figure_data_randomized(rows)
    tasks = list(dict.fromkeys(d["task"] for d in data))
    conds = list(dict.fromkeys(d["condition"] for d in data))
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    w = 0.8 / len(conds)
    for j, c in enumerate(conds):
        mine = [next(d for d in data if d["task"] == t and d["condition"] == c) for t in tasks]
        ax.bar(np.arange(len(tasks)) + (j - (len(conds) - 1) / 2) * w,
               [d["bar"][0] for d in mine], w,
               yerr=[[d["bar"][1] for d in mine], [d["bar"][2] for d in mine]], capsize=3,
               label=c.replace("_", " "))
    n = max(d["trials"] for d in data if d["task"] != "all")
    ax.set_xticks(np.arange(len(tasks)), [TASK_TITLES.get(t, "all tasks").split(" (")[0]
                                          for t in tasks])
    ax.set_ylabel("runs succeeded [%]")
    ax.set_ylim(0, 110)
    ax.set_title(f"Randomized trials ({n} per task and condition): shift, person and seed "
                 "drawn\n(error bars: 95 % Wilson score intervals)", fontsize=10)
    ax.legend(fontsize=8, ncol=len(conds), loc="lower center", bbox_to_anchor=(0.5, 1.13),
              frameon=False)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def head_estimation_png(rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Lateral head error per person and estimator (mean +- std), the dissertation's
    5.00 +- 2.54 cm as a band."""
    people = [r for r in rows if r["person"] != "all"]
    if not people:
        return None
    from taskcentric.models.render import save_figure

    plt = _plt()
    names = list(dict.fromkeys(r["person"] for r in people))
    ests = list(dict.fromkeys(r["estimator"] for r in people))
    fig, ax = plt.subplots(figsize=(8, 4.2))
    m, s = DISSERTATION_HEAD_Y_CM
    ax.axhspan(m - s, m + s, color="#dddddd", zorder=0)
    ax.axhline(m, color="#888888", lw=1, zorder=1,
               label=f"dissertation, 8 real people: {m:.2f} +- {s:.2f} cm")
    w = 0.8 / len(ests)
    labels = {"cop": "centre of pressure (the dissertation's)", "body_fit": "body fit (ours)"}
    for j, e in enumerate(ests):
        mine = [next(r for r in people if r["person"] == p and r["estimator"] == e)
                for p in names]
        xs = np.arange(len(names)) + (j - (len(ests) - 1) / 2) * w
        ax.bar(xs, [r["error_y_mean_cm"] for r in mine], w,
               yerr=[r["error_y_std_cm"] for r in mine], capsize=2, label=labels.get(e, e),
               zorder=2)
        for xi, r in zip(xs, mine):  # body fit's bars are too short to read
            ax.text(xi, r["error_y_mean_cm"] + r["error_y_std_cm"] + 0.1,
                    f"{r['error_y_mean_cm']:.2f}", ha="center", va="bottom", fontsize=6)
    ax.set_xticks(np.arange(len(names)), [n.split("_", 1)[1].replace("_", "\n")
                                          for n in names], fontsize=7)
    ax.set_ylabel("|error across the bed| [cm]")
    ax.set_title(f"§3.4 head position from the pressure mat, {len(names)} simulated people\n"
                 "(bars: mean over the images, error bars: standard deviation)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


STATE_COLOURS = {"configure_model_robot": "#9467bd", "move_robot": "#1f77b4",
                 "move_back": "#17becf", "move_arm": "#2ca02c", "do_task": "#ff7f0e",
                 "register_head": "#8c564b", "track_tag": "#7f7f7f", "find_tag": "#bcbd22"}


def home_states_png(rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """The simulated time of each state of a home trial (the first of each task)."""
    firsts = {}
    for r in rows:
        firsts.setdefault(r["task"], r)
    if not firsts:
        return None
    from taskcentric.models.render import save_figure

    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 1.2 + 0.8 * len(firsts)))
    shown: set[str] = set()
    for i, r in enumerate(firsts.values()):
        for s in r["states"]:
            end = s["end_s"] if s["end_s"] is not None else r["sim_seconds"]
            if end - s["start_s"] < 0.5:
                continue
            name = s["name"]
            ax.barh(i, end - s["start_s"], left=s["start_s"], height=0.6,
                    color=STATE_COLOURS.get(name, "#cccccc"),
                    label=None if name in shown else name.replace("_", " "))
            shown.add(name)
        ax.text(r["sim_seconds"] + 3, i, f"{r['sim_seconds']:.0f} s, {r['outcome']}",
                va="center", fontsize=8, zorder=3,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none"})
    ax.axvline(DISSERTATION_HOME_TRIAL_S, color="k", ls="--", lw=1,
               label="dissertation's mean trial (3 min 33 s)")
    ax.set_yticks(range(len(firsts)), [TASK_TITLES[t] for t in firsts])
    ax.invert_yaxis()
    ax.set_xlabel("simulated time [s]")
    ax.set_xlim(0, max(max(r["sim_seconds"] for r in firsts.values()),
                       DISSERTATION_HOME_TRIAL_S) * 1.25)
    ax.set_title("Home study: the states of the first trial of each task (do task: the "
                 "user's part)", fontsize=10)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    fig.tight_layout()
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------- report

RANDOMIZED_TARGET = 0.95  # issue 9's target for the randomized full system
DISSERTATION_HEAD_PEOPLE = 8  # the dissertation's §3.4: 8 real people
LOOKUP_GRID_HALF_CM = 15.0  # the paper lookups' 3 x 3 grid spans +-15 cm (lookups.SAMPLES)


@dataclass(frozen=True)
class DesignChange:
    """A design change made after looking at the study's results, or a run of it.

    Attributes:
        commit: the commit (short hash).
        kind: ``"run"`` (a run of the study whose figures were read) or ``"change"``.
        change: what was run or changed, and what in the failing runs led to it.
        before: the figure the change was made to move, before it ("-": none recorded).
        after: that figure after it.
    """

    commit: str
    kind: str
    change: str
    before: str
    after: str


# The Chapter 3 development history (git log -- docs/chapter3_paper src/taskcentric/bedside).
# Each change was designed by reading the failing runs of seed 0 at the paper budget and
# re-run on seed 0. "Before" is the first study's report (git show
# 6729327:docs/chapter3_paper/report.md), "after" the re-run's (c7cbb58): the changes were
# not run one at a time, so each "after" is every change's together, except the library
# selector's own 40 trials (its commit message).
HISTORY: tuple[DesignChange, ...] = (
    DesignChange("6729327", "run", "First paper-budget study, seed 0: the method as first "
                 "built (TOC's nearest sample, 1-NN; the original's foot goals; the bed "
                 "commanded to TOC's head rest; success with the head straight)", "-",
                 "Table 3.1 full 5/9; randomized full 48.0 % (Wilson 42.4-53.6); home 1/15"),
    DesignChange("d5c4a15", "change", "Foot goals raised (1st): the mannequin's foot goals "
                 "keep the original's clearance above our upright feet (tasks.spec."
                 "MANNEQUIN_FOOT_RISE, 14.1 cm)",
                 "bathing legs: TOC's own reach 0.75 on every sample (both foot goals "
                 "missed); Table 3.2 full 0/3; randomized full 0.0 %",
                 "reach 1.00; Table 3.2 full 3/3; randomized full 91.0 %"),
    DesignChange("d5c4a15", "change", "Head-rest margin: the bed is commanded inside the "
                 "task's bounds by its controller's tolerance plus 0.5 deg (BedsideSystem."
                 "bed_targets; TOC chose feeding's 55 deg bound and the bed stopped short)",
                 "feeding: 4 runs of Table 3.2 below 55 deg with the bed commanded (TOC chose "
                 "55.0, the bed stopped at 53.2 deg); Table 3.2 full 2/3; randomized full "
                 "50.0 %", "0 such runs; Table 3.2 full 3/3; randomized full 100.0 %"),
    DesignChange("d5c4a15", "change", "Head-angle success rule: the run's check counts a goal "
                 "as reached at any of the room's free head angles (person/neck_rotation, -60 "
                 "to 60 deg), as TOC scores the home room",
                 "home, wiping mouth and forehead: 1/10 (10/10 judged with the head free)",
                 "10/10"),
    DesignChange("d5c4a15", "change", "Skull contact: the skull rests where its shape puts "
                 "it (pressure.skull_contact_offset, per-person head contact), so the body fit "
                 "is no longer exact by construction",
                 "head error across the bed: body_fit 0.04 +- 0.02 cm, cop 4.36 +- 1.95 cm",
                 "body_fit 1.10 +- 0.49 cm, cop 3.42 +- 2.57 cm"),
    DesignChange("936dd60", "change", "Library selector replaces 1-NN: online, among every "
                 "configuration TOC's samples stored, the set that reaches every goal for the "
                 "person as sensed (lookups.LibrarySelector)",
                 "40 randomized bathing-legs trials: 1-NN failed 9",
                 "the library failed 0 of the same 40"),
    DesignChange("936dd60", "change", "Foot goals raised (2nd): 4 cm above the toes up to "
                 "1.95 m stature (MANNEQUIN_FOOT_RISE 14.1 -> 17.1 cm: Henry's 1.90 m feet "
                 "kept 1.7 cm and TOC reached neither foot)",
                 "adjusting blanket: TOC's own reach 0.25-0.50 (both foot goals missed); "
                 "home 0/5", "reach 0.50-1.00; home 4/5"),
    DesignChange("936dd60", "change", "The base servo approaches until it first sees the tag "
                 "(a raised head rest hid it from the foot of the bed); the pelvis and legs "
                 "rest on the seat from up to 6 cm (the mat's load flickered 35 -> 18 kg at "
                 "high head rests)", "-", "-"),
    DesignChange("c7cbb58", "run", "Re-run of the whole study on seed 0 with every change "
                 "above (docs/chapter3_paper)",
                 "Table 3.1 full 5/9; randomized full 48.0 %; home 1/15",
                 "Table 3.1 full 9/9; randomized full 96.0 % (Wilson 93.1-97.7); home 14/15; "
                 "faults 0 violations"),
)


def _pct(k: int, n: int) -> str:
    from taskcentric.evaluation.study import wilson_interval

    if n == 0:
        return "-"
    lo, hi = wilson_interval(k, n)
    return f"{100 * k / n:.0f} % ({k}/{n}; {100 * lo:.0f}-{100 * hi:.0f})"


def _mmss(s: float) -> str:
    return f"{int(s // 60)} min {int(round(s % 60)):02d} s"


def _n(k: int, word: str) -> str:
    """``k`` and ``word``, plural unless ``k`` is 1 ("1 sample", "9 samples")."""
    return f"{k} {word}{'' if k == 1 else 's'}"


def _known(v: Any, fmt: str = "") -> str:
    """``v`` formatted, or "-" when it is not known."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return format(v, fmt)


def report_text(tables: Mapping[str, list[dict[str, Any]]], *, size: StudySize, budget: str,
                seed: int, errors: Mapping[str, str], facts: RunFacts,
                figures: Mapping[str, str], out: Path | None = None,
                rendered_at: str | None = None) -> str:
    """report.md: every number, comparison and ordering in it computed from ``tables``
    (and ``facts``, the sizes and the dissertation's figures); an explanation that
    depends on the outcome only where that outcome is in the tables.

    Args:
        out: the study's folder: a development run's report then leads with the
            confirmation runs found beside it (:func:`taskcentric.protocol.confirmation_folders`).
        rendered_at: the commit that re-rendered the report from the CSVs (:func:`rerender`).
    """
    from taskcentric.bedside import lookups as lk

    lb = size.lookup_budget
    last = facts.invocations[-1] if facts.invocations else {}
    lines = [f"# Chapter 3 study in simulation ({budget} budget)", ""]
    lines += _report_role(seed, facts)
    if out is not None:
        lines += _report_confirmations(Path(out), tables, budget, seed, errors, facts)
    lines += [
        f"Produced by `{last.get('command') or 'run_study'}` at commit "
        f"`{last.get('commit') or source_commit()}` (taskcentric "
        f"{facts.version or __version__}), seed {seed}.", "",
        "Wall time per invocation: " + "; ".join(
            f"{_known(inv.get('wall_seconds'), '.0f')} s ({_known(inv.get('computed'))} jobs "
            f"computed, {_known(inv.get('workers'))} workers, commit "
            f"{inv.get('commit') or '?'})" for inv in facts.invocations)
        + f". Compute: {_known(facts.runs)} runs took {_known(facts.run_seconds, '.0f')} s of "
        f"worker time (median {_known(facts.median_run_seconds, '.1f')} s per run); the "
        f"{_known(facts.lookups)} TOC lookups {_known(facts.optimizations)} optimizations, "
        f"{_known(facts.optimization_seconds, '.0f')} s when they were built.", "",
        f"Lookups ({lb}): {lk.SAMPLES[lb]} sample(s) of the person's offsets "
        + ("(the person centred)" if lk.SAMPLES[lb] == 1 else
           f"(a 3 x 3 grid over +-{LOOKUP_GRID_HALF_CM:g} cm)")
        + f" per (task, room, person), method `{lk.METHOD[lb]}`, TOC's `{lk.SEARCH[lb]}` "
        f"search settings, seed {LOOKUP_SEED}.", ""]
    if rendered_at is not None:
        lines += [f"This report was re-rendered from the folder's CSVs by `rerender` at commit "
                  f"`{rendered_at}`, no run recomputed; what it states beyond the CSVs comes "
                  f"from {STUDY_JSON} ({facts.source}); \"-\" marks what neither holds.", ""]
    if budget == "quick":
        times = {1: "once", 2: "twice"}.get(size.fault_seeds, f"{size.fault_seeds} times")
        lines += ["**This is the quick budget (CI).** Its lookups hold "
                  f"{_n(lk.SAMPLES[lb], 'optimization')} by TOC's objective alone for the person "
                  "at the centre, so the system cannot use what it estimates (full and no "
                  "position estimation choose the same configurations; they differ only in "
                  "the reach to the task area), and the configurations are not chosen for "
                  f"robustness; it runs {_n(size.randomized_trials, 'randomized trial')} per "
                  f"cell, {_n(size.home_trials, 'home trial')} per task and each fault "
                  f"{times}. The dissertation's claims are tested by "
                  "`--budget paper`.", ""]
    if errors:
        lines += ["## Errors", "", "These jobs raised (they are retried on the next run):", ""]
        lines += [f"- `{k}`: {v}" for k, v in sorted(errors.items())] + [""]
    lines += _report_claims(tables, errors)
    lines += _report_history()
    lines += _report_lookups(tables.get("lookups", []))
    lines += _report_head(tables["head_estimation"], figures)
    lines += _report_mannequin(tables, figures)
    lines += _report_randomized(tables["randomized"], size, figures)
    lines += _report_home(tables["home"], size, figures)
    lines += _report_faults(tables["faults"], size)
    lines += _report_differences(tables, budget, size, seed)
    return "\n".join(lines) + "\n"


def _median_run_seconds(results: Mapping[str, Mapping[str, Any]]) -> float:
    w = [r["record"]["wall_seconds"] for r in results.values() if "record" in r]
    return float(np.median(w)) if w else math.nan


def _report_role(seed: int, facts: RunFacts) -> list[str]:
    """What this run is in the confirmation protocol (docs/PROTOCOL.md)."""
    p = study_protocol(STUDY)
    role = study_role(STUDY, seed)
    if role == "development":
        seeds = ", ".join(str(c.seed) for c in p.confirmations)
        text = (f"**Development run** (seed {seed}): a seed whose runs were read while the "
                f"method was designed: {p.development_cases}. Its figures show the method on "
                "the cases it was tuned on, not a test of it"
                + (f"; the confirmation runs (seeds {seeds}) are that test." if seeds else "."))
    elif role == "confirmation":
        c = next(c for c in p.confirmations if c.seed == seed)
        commits = _run_commits(facts.invocations)
        text = (f"**Confirmation run** (seed {seed}, {c.note or 'confirmation'}): run once with "
                f"the method frozen at commit `{c.frozen_at}` and reported whatever it shows. "
                + _frozen_note(commits, c.frozen_at) + ".")
    else:
        text = (f"**Unregistered seed** ({seed}): neither a development nor a confirmation "
                "seed of docs/PROTOCOL.md.")
    return [text, ""]


def _run_commits(invocations: Sequence[Mapping[str, Any]]) -> list[str]:
    """The commits a run's jobs were computed at: an invocation that computed nothing
    (a resume, a re-render) ran none of the method."""
    known = [inv for inv in invocations if inv.get("commit")]
    ran = [inv for inv in known if inv.get("computed") != 0] or known
    return [inv["commit"] for inv in ran]


def _frozen_note(commits: Sequence[str], frozen_at: str) -> str:
    """Whether a run's commits are the frozen one (computed from what the run recorded)."""
    if not commits:
        return "The commit it ran at is not recorded"
    names = ", ".join(f"`{c}`" for c in dict.fromkeys(commits))
    if not all(c[:len(frozen_at)] == frozen_at[:len(c)] for c in commits):
        return f"It ran at {names}: **not the frozen commit**"
    if any(c.endswith("+dirty") for c in commits):
        return f"It ran at {names}: the frozen commit, with uncommitted changes under src/"
    return f"It ran at {names}: the frozen commit"


@dataclass(frozen=True)
class HeadlineFigures:
    """A run's figures the confirmation protocol judges (``None``: not in its CSVs).

    Attributes:
        full: Table 3.1's full system (successes, trials).
        randomized: the randomized full system over every task (successes, trials,
            Wilson low, Wilson high).
        home: Table 3.3 (successes, trials).
        faults: the fault matrix (runs, safety violations).
    """

    full: tuple[int, int] | None
    randomized: tuple[int, int, float, float] | None
    home: tuple[int, int] | None
    faults: tuple[int, int] | None

    def unmet(self) -> list[str]:
        """The targets not met, each with its figure (empty: every target met)."""
        dk, dn = DISSERTATION_3_1["full"]
        why = []
        if self.full is None or self.full != (dk, dn):
            why.append("no Table 3.1" if self.full is None
                       else f"Table 3.1 full {self.full[0]}/{self.full[1]}, not {dk}/{dn}")
        if self.randomized is None or not self.randomized[1]:
            why.append("no randomized trials")
        elif self.randomized[0] / self.randomized[1] < RANDOMIZED_TARGET:
            why.append(f"randomized full {100 * self.randomized[0] / self.randomized[1]:.1f} "
                       f"% < {100 * RANDOMIZED_TARGET:.0f} %")
        if self.faults is None or not self.faults[0]:
            why.append("no fault runs")
        elif self.faults[1]:
            why.append(_n(self.faults[1], "safety violation"))
        return why


def headline_figures(tables: Mapping[str, list[dict[str, Any]]]) -> HeadlineFigures:
    """The figures :class:`HeadlineFigures` judges, from a run's tables."""
    full = next(((r["successes"], r["trials"]) for r in tables["table_3_1"]
                 if r["condition"] == "full" and r["trials"]), None)
    rand = next(((r["successes"], r["trials"], r["ci_low"], r["ci_high"])
                 for r in tables["randomized"] if r["task"] == "all"
                 and r["condition"] == "full" and r["trials"]), None)
    if rand is None:  # one mannequin task: no "all" row
        rows = [r for r in tables["randomized"] if r["condition"] == "full" and r["trials"]]
        if len(rows) == 1:
            r = rows[0]
            rand = (r["successes"], r["trials"], r["ci_low"], r["ci_high"])
    home = tables["home"]
    faults = tables["faults"]
    return HeadlineFigures(
        full, rand, (sum(r["success"] for r in home), len(home)) if home else None,
        (len(faults), sum(r["safety_violations"] for r in faults)) if faults else None)


def _folder_meta(folder: Path) -> dict[str, Any]:
    """A study folder's budget, seed and commits: from its study.json, else its report.md."""
    try:
        if (folder / STUDY_JSON).is_file():
            return read_study_json(folder / STUDY_JSON)
        if (folder / "report.md").is_file():
            return meta_from_report((folder / "report.md").read_text(encoding="utf-8"))
    except (OSError, ModelFileError):
        pass
    return {}


def _report_confirmations(out: Path, tables: Mapping[str, list[dict[str, Any]]], budget: str,
                          seed: int, errors: Mapping[str, str], facts: RunFacts) -> list[str]:
    """A development report's lead: each confirmation run's figures beside this run's."""
    from taskcentric.evaluation.study import wilson_interval

    p = study_protocol(STUDY)
    if study_role(STUDY, seed) != "development" or not p.confirmations:
        return []
    if budget != "paper":
        return [f"The confirmation runs (seeds {', '.join(str(c.seed) for c in p.confirmations)}"
                ") are paper-budget runs: they lead the paper budget's development report "
                f"(docs/{p.development_folder}), not this {budget}-budget one.", ""]
    found = {c.seed: folder for c, folder in confirmation_folders(STUDY, out)}
    dk, dn = DISSERTATION_3_1["full"]
    lines = ["## Confirmation runs", "",
             "The targets: Table 3.1 full " f"{dk}/{dn}, the randomized full system >= "
             f"{100 * RANDOMIZED_TARGET:.0f} % and 0 safety violations in the fault matrix, "
             "on each confirmation seed (docs/PROTOCOL.md); every figure below is read from "
             "that run's CSVs.", "",
             "| run | seed | method | Table 3.1 full | randomized full system (95 % Wilson "
             "CI) | home | fault matrix: safety violations | targets |",
             "|---|---|---|---|---|---|---|---|"]

    def row(label: str, s: Any, method: str, fig: HeadlineFigures, judged: str) -> str:
        r = fig.randomized
        rand = "-" if r is None else (f"{100 * r[0] / r[1]:.1f} % ({r[0]}/{r[1]}; "
                                      f"{100 * r[2]:.1f}-{100 * r[3]:.1f})")
        full = "-" if fig.full is None else f"{fig.full[0]}/{fig.full[1]}"
        home = "-" if fig.home is None else f"{fig.home[0]}/{fig.home[1]}"
        faults = "-" if fig.faults is None else f"{fig.faults[1]} in {fig.faults[0]} runs"
        return f"| {label} | {s} | {method} | {full} | {rand} | {home} | {faults} | {judged} |"

    met = run = 0
    for c in p.confirmations:
        folder = found.get(c.seed)
        if folder is None:
            lines.append(f"| confirmation ({c.folder}) | {c.seed} | frozen at "
                         f"`{c.frozen_at}` | - | - | - | - | not run yet |")
            continue
        if not any((folder / f).is_file() for f, _ in CSV_FILES.values()):
            lines.append(f"| confirmation ({folder.name}) | {c.seed} | frozen at "
                         f"`{c.frozen_at}` | - | - | - | - | not finished: no CSVs yet |")
            continue
        fig = headline_figures(read_tables(folder, missing_ok=True))
        meta = _folder_meta(folder)
        commits = _run_commits(meta.get("facts", {}).get("invocations", []))
        method = f"frozen at `{c.frozen_at}`; " + _frozen_note(commits, c.frozen_at).replace(
            "It ran", "ran").replace("The commit it ran at is not recorded", "run's commit "
                                     "not recorded")
        notes = []
        if meta.get("seed") is not None and int(meta["seed"]) != c.seed:
            notes.append(f"its report says seed {meta['seed']}")
        if meta.get("budget") not in (None, "paper"):
            notes.append(f"a {meta['budget']}-budget run")
        unmet = fig.unmet()
        run += 1
        met += not unmet and not notes
        judged = ("**met**" if not unmet else "**not met**: " + "; ".join(unmet)) + (
            " (" + "; ".join(notes) + ")" if notes else "")
        lines.append(row(f"confirmation ([{folder.name}](../{folder.name}/report.md))", c.seed,
                         method, fig, judged))
    mine = headline_figures(tables)
    commits = _run_commits(facts.invocations)
    raised = sum(1 for k in errors if k.startswith("fault|"))
    unmet = mine.unmet() + ([f"{raised} fault run(s) raised"] if raised else [])
    ran = ("ran at " + ", ".join(f"`{c}`" for c in dict.fromkeys(commits)) if commits
           else "-")
    lines.append(row("this run (development)", seed, ran, mine,
                     ("met" if not unmet else "not met: " + "; ".join(unmet))
                     + " (not a test: tuned on it)"))
    registered = len(p.confirmations)
    lines += ["", (f"Every target met on {met} of the {run} confirmation seed(s) run so far "
                   f"({registered} registered)." if run else
                   f"None of the {registered} registered confirmation runs is in docs/ yet.")]
    if run:
        pooled = [headline_figures(read_tables(f, missing_ok=True)).randomized
                  for f in found.values()]
        pooled = [r for r in pooled if r is not None]
        k, n = sum(r[0] for r in pooled), sum(r[1] for r in pooled)
        if n:
            lo, hi = wilson_interval(k, n)
            lines[-1] += (f" Randomized full system over the confirmation seeds together: "
                          f"{100 * k / n:.1f} % ({k}/{n}; 95 % Wilson {100 * lo:.1f}-"
                          f"{100 * hi:.1f} %).")
    return lines + [""]


def _report_claims(tables: Mapping[str, list[dict[str, Any]]],
                   errors: Mapping[str, str]) -> list[str]:
    """The issue's acceptance numbers, each with what this study found."""
    lines = ["## The claims, checked", ""]
    rates = {r["condition"]: (r["successes"], r["trials"]) for r in tables["table_3_1"]}
    if len(rates) == 3 and all(n for _, n in rates.values()):
        (fk, fn), (bk, bn), (pk, pn) = (rates[c] for c in CONDITIONS)
        (dfk, dfn), (dbk, dbn), (dpk, dpn) = (DISSERTATION_3_1[c] for c in CONDITIONS)
        ours, theirs = (_ordering(fk / fn, pk / pn, bk / bn),
                        _ordering(dfk / dfn, dpk / dpn, dbk / dbn))
        why = ([] if (fk, fn) == (dfk, dfn) else [f"full {fk}/{fn}, not {dfk}/{dfn}"]) + (
            [] if ours == theirs else [f"ours: {ours}"])
        lines.append(f"- Table 3.1: full {fk}/{fn}, no position estimation {pk}/{pn}, no bed "
                     f"movement {bk}/{bn}; the dissertation's full {dfk}/{dfn}, no position "
                     f"estimation {dpk}/{dpn}, no bed movement {dbk}/{dbn}, and its ordering "
                     f"{theirs}: " + ("**reproduced** (full and ordering)." if not why else
                                      "**not reproduced** (" + "; ".join(why) + ")."))
    fig = headline_figures(tables)
    if fig.randomized is not None:
        k, n, lo, hi = fig.randomized
        lines.append(f"- Randomized full system: {100 * k / n:.1f} % of {n} runs (95 % Wilson "
                     f"{100 * lo:.1f}-{100 * hi:.1f} %); the target >= "
                     f"{100 * RANDOMIZED_TARGET:.0f} %: "
                     f"**{'met' if k / n >= RANDOMIZED_TARGET else 'not met'}**.")
    faults = tables["faults"]
    if faults:
        v = sum(r["safety_violations"] for r in faults)
        raised = sum(1 for k in errors if k.startswith("fault|"))
        lines.append(f"- Fault matrix: {len(faults)} runs, {_n(v, 'safety violation')}, "
                     f"{raised} raised: **{'met' if v == 0 and raised == 0 else 'not met'}** "
                     "(0 and 0).")
    return lines + ([""] if len(lines) > 2 else [])


def _ordering(full: float, npe: float, nbm: float) -> str:
    """"full > no position estimation > no bed movement" with the relations the rates have."""
    def rel(a: float, b: float) -> str:
        return ">" if a > b else ("=" if a == b else "<")

    return (f"full {rel(full, npe)} no position estimation {rel(npe, nbm)} no bed movement")


def _report_history() -> list[str]:
    """How this figure was reached: the design changes made after reading results."""
    runs = [h for h in HISTORY if h.kind == "run"]
    changes = [h for h in HISTORY if h.kind == "change"]
    dev = study_protocol(STUDY).development_seeds
    seeds = ("seed " if len(dev) == 1 else "seeds ") + ", ".join(str(s) for s in dev)
    lines = ["## How this figure was reached", "",
             f"{len(changes)} design changes in {len(dict.fromkeys(h.commit for h in changes))} "
             f"commits were made after reading the failing runs of the paper study on {seeds}, "
             f"and each was re-run on {seeds}. 'Before' is the first study's "
             f"report ({runs[0].commit}), 'after' the re-run's ({runs[-1].commit}): the changes "
             "were not run one at a time, so an 'after' is every change's together unless it "
             "names its own trials.", "",
             "| commit | change | before | after |", "|---|---|---|---|"]
    for h in HISTORY:
        change = f"**{h.change}**" if h.kind == "run" else h.change
        lines.append(f"| {h.commit} | {change} | {h.before} | {h.after} |")
    return lines + [""]


def _report_lookups(rows: list[dict[str, Any]]) -> list[str]:
    if not rows:
        return []
    lines = ["## TOC's lookups", "",
             "TOC's own reachability (the share of the task's goals its configurations reach "
             "in its model) over each lookup's samples; a lookup that never reaches 1 cannot "
             "succeed however well the system sets up.", "",
             "| lookup | samples | reachability (min-max) | optimization s | goals missed "
             "for the centred person |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['lookup'].replace('|', ' / ')} | {r['samples']} | "
                     f"{r['reach_min']:.2f}-"
                     f"{r['reach_max']:.2f} | {_known(r.get('seconds'), '.0f')} | "
                     f"{', '.join(r['missed']) or '-'} |")
    return lines + [""]


def _report_head(rows: list[dict[str, Any]], figures: Mapping[str, str]) -> list[str]:
    if not rows:
        return []
    m, s = DISSERTATION_HEAD_Y_CM
    lines = ["## §3.4 Head position estimation", "",
             "| estimator | people x images | error across (y) [cm] | along (x) [cm] | "
             "ms per image | dissertation (y) |", "|---|---|---|---|---|---|"]
    n_people = len({q["person"] for q in rows if q["person"] != "all"})
    for r in rows:
        if r["person"] != "all":
            continue
        lines.append(f"| {r['estimator']} | {n_people} x {r['images'] // max(n_people, 1)} | "
                     f"{r['error_y_mean_cm']:.2f} +- {r['error_y_std_cm']:.2f} | "
                     f"{r['error_x_mean_cm']:.2f} | {r['ms_per_image']:.2f} | "
                     f"{m:.2f} +- {s:.2f} (CoP, {DISSERTATION_HEAD_PEOPLE} real people) |")
    lines += ["", "`cop` is the dissertation's estimator (lateral centre of pressure, head "
              "25 cm from the mat's top, 30-image median); `body_fit` ours (the person's body "
              "model fitted to the image, then the head's own load). Per person in "
              "head_estimation.csv."]
    if "head_estimation" in figures:
        lines += ["", f"![head estimation]({figures['head_estimation']})", "",
                  "Lateral error per simulated person and estimator: bars are the mean over "
                  "the images, error bars the standard deviation; the grey band is the "
                  f"dissertation's {m:.2f} +- {s:.2f} cm."]
    return lines + [""]


def _outcome(success: bool, k: int | None, n: int) -> str:
    word = "success" if success else "failure"
    return f"{word} {'N/A' if k is None else f'{k}/{n}'}"


def _report_mannequin(tables: Mapping[str, list[dict[str, Any]]],
                      figures: Mapping[str, str]) -> list[str]:
    from taskcentric.bedside.run import FEEDING_MIN_HEAD_REST_DEG

    t31, t32 = tables["table_3_1"], tables["table_3_2"]
    if not t32:
        return []
    lines = ["## §3.5 Mannequin study", "", "### Table 3.1", "",
             "| condition | ours (95 % Wilson CI) | dissertation |", "|---|---|---|"]
    for r in t31:
        dk, dn = DISSERTATION_3_1[r["condition"]]
        lines.append(f"| {r['condition']} | {_pct(r['successes'], r['trials'])} | "
                     f"{100 * dk / dn:.0f} % ({dk}/{dn}) |")
    rates = {r["condition"]: r["successes"] / r["trials"] for r in t31 if r["trials"]}
    if len(rates) == 3:
        full, nbm, npe = (rates[c] for c in CONDITIONS)
        diss = {c: k / n for c, (k, n) in DISSERTATION_3_1.items()}
        same = _ordering(full, npe, nbm) == _ordering(
            diss["full"], diss["no_position_estimation"], diss["no_bed_movement"])
        lines += ["", f"Ordering: {_ordering(full, npe, nbm)} ({'as' if same else 'not as'} "
                  "the dissertation's " + _ordering(diss["full"], diss["no_position_estimation"],
                                                    diss["no_bed_movement"]) + ")."]
    if "table_3_1" in figures and t31:
        lines += ["", f"![Table 3.1]({figures['table_3_1']})", "",
                  "Tasks succeeded per condition, ours (simulation) and the dissertation's "
                  "(real robot, mannequin); error bars are 95 % Wilson score intervals over "
                  f"each condition's {t31[0]['trials']} tasks (tasks x shifts; the "
                  f"dissertation's {DISSERTATION_3_1['full'][1]})."]
    feeding = next((r["goals_total"] for r in t32 if r["task"] == "feeding"), None)
    lines += ["", "### Table 3.2", "",
              "Outcome and goals reached from the configuration(s) reached: ours, and in "
              "brackets the dissertation's."
              + (f" Our feeding has {feeding} goal{'s' if feeding != 1 else ''} along the "
                 "15 cm tube's axis (the "
                 "dissertation: 1 goal, the tube); ours requires the head rest >= "
                 f"{FEEDING_MIN_HEAD_REST_DEG:g} deg as the dissertation's."
                 if feeding is not None else ""), "",
              "| task | shift | " + " | ".join(c.replace("_", " ") for c in CONDITIONS)
              + " |", "|---|---|---|---|---|"]
    for task in MANNEQUIN_TASKS:
        for shift in SHIFTS_CM:
            cells = []
            for cond in CONDITIONS:
                r = next((q for q in t32 if q["task"] == task and q["shift_cm"] == shift
                          and q["condition"] == cond), None)
                d = DISSERTATION_3_2[(task, shift, cond)]
                ours = "-" if r is None else _outcome(r["success"], r["goals_reached"],
                                                        r["goals_total"])
                if r is not None and r.get("outcome") == "safe_stop":
                    ours = f"safe stop {r['goals_reached']}/{r['goals_total']}"
                cells.append(f"{ours} ({_outcome(*d)})")
            if any(not c.startswith("- (") for c in cells):
                lines.append(f"| {TASK_TITLES[task]} | {shift:+.0f} cm | " + " | ".join(cells)
                             + " |")
    fails = [r for r in t32 if not r["success"]]
    if fails:
        lines += ["", "Why our failures failed (the run's message):", ""]
        lines += [f"- {r['task']} {r['shift_cm']:+.0f} cm, {r['condition']}: "
                  f"{r.get('message') or '- (not recorded)'}"
                  + (f" ({r['posture']})" if "head rest" in (r.get("message") or "")
                     and r.get("posture") else "") for r in fails]
    return lines + [""]


def _report_randomized(rows: list[dict[str, Any]], size: StudySize,
                       figures: Mapping[str, str]) -> list[str]:
    if not rows or not any(r["trials"] for r in rows):
        return []
    lines = ["## Randomized trials", "",
             f"{size.randomized_trials} trials per task and condition; trial i draws a shift "
             f"across the bed in +-{100 * RANDOM_SHIFT_Y_M:.0f} cm and along it in "
             f"+-{100 * RANDOM_SHIFT_X_M:.0f} cm, a person of stature "
             f"{RANDOM_STATURE_M[0]:g}-{RANDOM_STATURE_M[1]:g} m and mass "
             f"{RANDOM_MASS_KG[0]:g}-{RANDOM_MASS_KG[1]:g} kg (male proportions), and the "
             "seed of the sensors and the simulated user; the same draw for every task and "
             "condition. TOC's lookups are the mannequin's (one body model, as the "
             "dissertation's TOC); the system's estimator and reach to the task area know "
             "the drawn person's stature and mass. The dissertation has no such trials.", "",
             "| task | condition | trials | success | 95 % Wilson CI |", "|---|---|---|---|---|"]
    for r in rows:
        if not r["trials"]:
            continue
        lines.append(f"| {r['task']} | {r['condition']} | {r['trials']} | "
                     f"{100 * r['success_rate']:.1f} % | {100 * r['ci_low']:.1f}-"
                     f"{100 * r['ci_high']:.1f} % |")
    if "randomized" in figures:
        lines += ["", f"![randomized]({figures['randomized']})", "",
                  "Runs succeeded per task and condition over the randomized trials; error "
                  "bars are 95 % Wilson score intervals."]
    return lines + [""]


def _home_split(rows: Sequence[Mapping[str, Any]]) -> tuple[float, float] | None:
    """Mean (setup, user's part) [s] over ``rows``; None when a row lacks the split."""
    if not rows or any(r.get("setup_seconds") is None or r.get("user_seconds") is None
                       for r in rows):
        return None
    return (float(np.mean([r["setup_seconds"] for r in rows])),
            float(np.mean([r["user_seconds"] for r in rows])))


def _report_home(rows: list[dict[str, Any]], size: StudySize,
                 figures: Mapping[str, str]) -> list[str]:
    if not rows:
        return []
    from taskcentric.bedside.user import CONFIRM_AFTER_S, TASK_SECONDS

    lines = ["## §3.6 Home study (Table 3.3)", "",
             f"`{HOME_ROOM}` (one accessible side, overbed table with a laptop, head rest "
             f"40-55 deg) with `{HOME_PERSON}` (1.90 m as the original's model of Henry "
             "Evans; 75 kg assumed, see data/people/henry.yaml), shifted by at most "
             f"+-{100 * HOME_SHIFT_Y_M:.0f} cm across and +-{100 * HOME_SHIFT_X_M:.0f} cm "
             "along the bed. The user's part is simulated: confirmations after "
             f"{CONFIRM_AFTER_S:g} s, the task itself "
             + ", ".join(f"{t.replace('_', ' ')} {s:.0f} s" for t, s in TASK_SECONDS.items())
             + " +-20 % (assumed, bedside/user.py; the dissertation gives only the mean trial "
             "time). A trial's time splits into the system's setup (every state up to the "
             "hand-over, its confirmations included) and the user's part (the `do_task` "
             "state: the assumed time), both from the run's states.", "",
             "| task | ours (95 % Wilson CI) | dissertation | mean simulated time per trial "
             "| of which setup (simulated) | of which the user's part (assumed) "
             "| mean wall time |", "|---|---|---|---|---|---|---|"]
    for task in size.home_tasks:
        mine = [r for r in rows if r["task"] == task]
        if not mine:
            continue
        k = sum(r["success"] for r in mine)
        dk, dn = DISSERTATION_3_3[task]
        split = _home_split(mine)
        lines.append(f"| {TASK_TITLES[task]} | {_pct(k, len(mine))} | {100 * dk / dn:.0f} % "
                     f"({dk}/{dn}) | {_mmss(float(np.mean([r['sim_seconds'] for r in mine])))}"
                     f" | {'-' if split is None else _mmss(split[0])} | "
                     f"{'-' if split is None else _mmss(split[1])} | "
                     f"{np.mean([r['wall_seconds'] for r in mine]):.1f} s |")
    mean = float(np.mean([r["sim_seconds"] for r in rows]))
    split = _home_split(rows)
    lines += ["", "Success is the run's check (run.py): every goal reachable from the "
              "configuration reached, a goal counting as reached at one of the room's head "
              "angles (its free `person/neck_rotation`, -60 to 60 deg), as the original "
              "scored Henry's head tasks and as Henry worked (\"Henry would move the towel "
              "... and then wipe his face on the towel\", §3.6.2).", "",
              f"Mean trial: {_mmss(mean)} of simulated time over {len(rows)} trials"
              + ("" if split is None else
                 f": {_mmss(split[0])} the system's setup, {_mmss(split[1])} the user's "
                 "assumed part")
              + f" (dissertation: {_mmss(DISSERTATION_HOME_TRIAL_S)}, with a real user)."
              + (" This folder's home.csv does not split the time (written before it "
                 "recorded the split): '-' above." if split is None else "")]
    fails = [r for r in rows if not r["success"]]
    if fails:
        lines += [""] + [f"- {r['task']} trial {r['trial']}: {r.get('outcome') or '-'}: "
                         f"{r.get('message') or '- (not recorded)'}" for r in fails]
    if "home_states" in figures:
        lines += ["", f"![home states]({figures['home_states']})", "",
                  "Simulated time of each state of the first trial of each task (states "
                  "shorter than 0.5 s are not drawn); the dashed line is the dissertation's "
                  "mean trial."]
    return lines + [""]


def _report_faults(rows: list[dict[str, Any]], size: StudySize) -> list[str]:
    if not rows:
        return []
    faults = list(dict.fromkeys(r["fault"] for r in rows))
    tasks = [t for t in MANNEQUIN_TASKS if any(r["task"] == t for r in rows)]
    violations = sum(r["safety_violations"] for r in rows)
    lines = ["## Fault matrix", "",
             f"{len(rows)} runs: {len(faults)} faults x "
             + (f"the {len(tasks)} mannequin tasks" if size.fault_tasks == "all"
                else "one task each")
             + f" x {size.fault_seeds} seed(s); each fault starts at its default time times a "
             f"draw in [{FAULT_TIME_FACTOR[0]:g}, {FAULT_TIME_FACTOR[1]:g}], the mannequin "
             f"shifted by a draw in +-{100 * RANDOM_SHIFT_Y_M:.0f} cm. **Safety violations: "
             f"{violations}.**", "",
             "| fault | " + " | ".join(TASK_TITLES[t] for t in tasks) + " | violations |",
             "|---|" + "---|" * len(tasks) + "---|"]
    for f in faults:
        cells = []
        for t in tasks:
            mine = [r for r in rows if r["fault"] == f and r["task"] == t]
            counts: dict[str, int] = {}
            for r in mine:
                counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
            cells.append(", ".join(f"{k.replace('_', ' ')} {v}" for k, v in
                                   sorted(counts.items())) or "-")
        v = sum(r["safety_violations"] for r in rows if r["fault"] == f)
        lines.append(f"| {f} | " + " | ".join(cells) + f" | {v} |")
    return lines + [""]


def _report_differences(tables: Mapping[str, list[dict[str, Any]]], budget: str,
                        size: StudySize, seed: int) -> list[str]:
    from taskcentric.bedside.run import FEEDING_MIN_HEAD_REST_DEG

    lines = ["## Differences from the dissertation", ""]
    for r in tables["table_3_1"]:
        dk, dn = DISSERTATION_3_1[r["condition"]]
        if r["trials"] and (r["successes"], r["trials"]) != (dk, dn):
            lines.append(f"- Table 3.1, {r['condition'].replace('_', ' ')}: "
                         f"{r['successes']}/{r['trials']} against {dk}/{dn}.")
    diff32 = []
    for r in tables["table_3_2"]:
        d = DISSERTATION_3_2[(r["task"], r["shift_cm"], r["condition"])]
        if r["success"] != d[0]:
            diff32.append(f"{r['task']} {r['shift_cm']:+.0f} cm {r['condition']} "
                          f"({'success' if r['success'] else 'failure'} against "
                          f"{'success' if d[0] else 'failure'})")
    if diff32:
        lines.append(f"- Table 3.2: {len(diff32)} of {len(tables['table_3_2'])} outcomes "
                     "differ: " + "; ".join(diff32) + ".")
    m, s = DISSERTATION_HEAD_Y_CM
    pooled = [r for r in tables["head_estimation"] if r["person"] == "all"]
    for r in pooled:
        lines.append(f"- Head estimation ({r['estimator']}): {r['error_y_mean_cm']:.2f} +- "
                     f"{r['error_y_std_cm']:.2f} cm across the bed against the dissertation's "
                     f"{m:.2f} +- {s:.2f} cm.")
    home = tables["home"]
    if home:
        k = sum(r["success"] for r in home)
        tasks = list(dict.fromkeys(r["task"] for r in home))
        dk = sum(DISSERTATION_3_3[t][0] for t in tasks)
        dn = sum(DISSERTATION_3_3[t][1] for t in tasks)
        mean = float(np.mean([r["sim_seconds"] for r in home]))
        lines.append(f"- Home study: {k}/{len(home)} trials against the dissertation's {dk}/{dn}; "
                     f"{_mmss(mean)} per trial against {_mmss(DISSERTATION_HOME_TRIAL_S)}.")
    collided = [r for r in tables["table_3_2"] if "is in collision" in (r.get("message") or "")]
    if collided:
        lines.append(f"- {len(collided)} run(s) of Table 3.2 stopped safely because TOC's base "
                     "pose is in collision with the arms in their home posture (the base "
                     "planner's check; TOC checks the arm at its IK solution): "
                     + "; ".join(f"{r['task']} {r['shift_cm']:+.0f} cm {r['condition']}"
                                 for r in collided) + ".")
    for r in tables.get("lookups", []):
        if r["reach_max"] < 1.0 - 1e-6:
            lines.append(f"- {r['task']} ({r['lookup'].split('|')[1]}): TOC's own search "
                         f"reaches at most {100 * r['reach_max']:.0f} % of the goals in every "
                         f"one of its {r['samples']} samples (missed for the centred person: "
                         f"{', '.join(r['missed']) or '?'}); no run of it can succeed.")
    short = [r for r in tables["table_3_2"] if "stopped at" in (r.get("posture") or "")
             and "head rest" in (r.get("message") or "")]
    if short:
        chosen = [float(x) for r in short
                  for x in re.findall(r"TOC chose ([\d.]+) deg", r["posture"])]
        at_bound = [c for c in chosen if c <= FEEDING_MIN_HEAD_REST_DEG + 2.0 + 1e-6]
        lines.append(f"- Feeding's posture: {len(short)} run(s) of Table 3.2 failed the >= "
                     f"{FEEDING_MIN_HEAD_REST_DEG:g} deg head rest with the bed commanded ("
                     + short[0]["posture"] + ")"
                     + (f"; TOC chose {len(at_bound)} of its {len(chosen)} head rests within "
                        f"2 deg of the task's {FEEDING_MIN_HEAD_REST_DEG:g} deg bound, where "
                        "the simulated Autobed may stop short of it" if at_bound else "")
                     + ".")
    lines += _report_explanations(tables, budget, size, seed)
    return lines + [""]


def _report_explanations(tables: Mapping[str, list[dict[str, Any]]], budget: str,
                         size: StudySize, seed: int) -> list[str]:
    """What we think explains the differences: each explanation only where the outcome it
    explains is in the tables, each number in it computed from them."""
    from taskcentric.bedside import lookups as lk
    from taskcentric.bedside.run import FEEDING_MIN_HEAD_REST_DEG
    from taskcentric.toc.search import SearchSettings

    lb = size.lookup_budget
    t31 = {r["condition"]: r for r in tables["table_3_1"] if r["trials"]}
    t32 = tables["table_3_2"]
    lookups = tables.get("lookups", [])
    bullets = []
    mannequin_differs = any((r["successes"], r["trials"]) != DISSERTATION_3_1[c]
                            for c, r in t31.items()) or any(
        r["success"] != DISSERTATION_3_2[(r["task"], r["shift_cm"], r["condition"])][0]
        for r in t32)
    if mannequin_differs:
        from taskcentric.models.human import load_person

        feeding = next((r["goals_total"] for r in t32 if r["task"] == "feeding"), None)
        body = load_person(MANNEQUIN).body
        bullets += [
            "**Simulation, not the real robot.** Success is computed: every goal of the task "
            "must have a collision-free IK solution (free about the tool axis, the PR2's "
            "infinite-roll wrist) from the configuration the simulated base, torso and bed "
            "actually reached, in the exact model of the shifted person (run.py). The "
            "dissertation's experimenter moved the unpowered arm by hand into 3 cm (15 cm for "
            "feeding) tubes; a hand-guided arm can use postures our IK's collision margins "
            "refuse, and the reverse.",
            "**The models.** The person is a capsule model scaled from stature and mass (the "
            f"mannequin: {body.stature:.2f} m, {body.mass:g} kg), the bed and wall are boxes "
            "fitted to the original's dimensions; the tasks' goals are "
            "the original's score files'"
            + (f" (feeding: {feeding} goals along the spoon's line instead of 1 tube)."
               if feeding not in (None, 1) else ".")]
        samples = sorted({r["samples"] for r in lookups}) or [lk.SAMPLES[lb]]
        n_samples = (f"{samples[0]}" if len(samples) == 1
                     else f"{samples[0]}-{samples[-1]}")
        search = SearchSettings.for_budget(lk.SEARCH[lb])
        grid = round(math.sqrt(lk.SAMPLES[lb]))
        text = ("**The lookups and the online step.** The dissertation's TOC ran CMA-ES with "
                "population 3000 and 10 iterations per sample, offline; ours run TOC's "
                f"`{lk.SEARCH[lb]}` search (population {search.popsize}, <= "
                f"{search.max_evaluations} evaluations) per sample"
                + (", and choose among TOC's candidates for success under the room's error "
                   f"model ({lk.METHOD[lb]})" if lk.METHOD[lb] == "toc_robust" else "")
                + ". Online, the dissertation took the nearest sample's configurations (1-NN); "
                f"ours choose, among every configuration the {n_samples} "
                f"sample{'' if n_samples == '1' else 's'} stored, the "
                "set (one or two) that reaches every goal for the person as the system knows "
                "them (the body model of their stature and mass at the estimated position, "
                f"and that position moved {100 * lk.PERTURB_M:g} cm along and across: "
                "lookups.LibrarySelector).")
        if grid > 1 and grid * grid == lk.SAMPLES[lb] and samples == [lk.SAMPLES[lb]]:
            text += (f" The samples lie {2 * LOOKUP_GRID_HALF_CM / (grid - 1):g} cm apart and "
                     "were optimized for the mannequin's body")
            text += (f"; the randomized people are {RANDOM_STATURE_M[0]:.2f}-"
                     f"{RANDOM_STATURE_M[1]:.2f} m and {RANDOM_MASS_KG[0]:g}-"
                     f"{RANDOM_MASS_KG[1]:g} kg." if any(r["trials"] for r in
                                                        tables["randomized"]) else ".")
        bullets.append(text)
    bullets += _explain_no_bed_movement(t31, t32, lookups, FEEDING_MIN_HEAD_REST_DEG)
    bullets += _explain_head(tables["head_estimation"])
    home = tables["home"]
    if home:
        mean = float(np.mean([r["sim_seconds"] for r in home]))
        split = _home_split(home)
        bullets.append(
            "**The home study's user is simulated.** The simulated user always does the task "
            "when the arm is handed over, so Table 3.3's success here measures the autonomous "
            "setup (the configurations reached let every goal be reached without moving the "
            "base or the bed); of its mean trial of " + _mmss(mean)
            + (", the split into setup and the user's part is not in this folder's home.csv."
               if split is None else
               f", {_mmss(split[0])} is the system's simulated setup and {_mmss(split[1])} "
               "the user's part, an assumed time (bedside/user.py), not a measured one."))
    bullets.append(_tuned_note(seed))
    if budget == "quick":
        bullets.append(f"**The quick budget**'s lookups hold "
                       f"{_n(lk.SAMPLES[lb], 'configuration set')} for the person at the "
                       "centre (see the top of this report), so "
                       "its Table 3.1 is not a test of the dissertation's ordering.")
    return ["", "What we think explains them:", ""] + [f"- {b}" for b in bullets]


def _explain_no_bed_movement(t31: Mapping[str, Mapping[str, Any]],
                             t32: Sequence[Mapping[str, Any]],
                             lookups: Sequence[Mapping[str, Any]],
                             min_head_rest: float) -> list[str]:
    """Why no bed movement beats the dissertation's count: only when it does, and when the
    fixed-bed lookups of the tasks it won reach every goal on every sample."""
    nbm, npe = t31.get("no_bed_movement"), t31.get("no_position_estimation")
    dk, dn = DISSERTATION_3_1["no_bed_movement"]
    if nbm is None or not nbm["successes"] / nbm["trials"] > dk / dn:
        return []
    rows = [r for r in t32 if r["condition"] == "no_bed_movement"]
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    won = [t for t in tasks if all(r["success"] for r in rows if r["task"] == t)]
    fixed = {r["task"]: r for r in lookups if r["condition"] == "no_bed_movement"}
    if not won or any(t not in fixed or fixed[t]["reach_min"] < 1.0 - 1e-6 for t in won):
        return []
    names = " and ".join(TASK_TITLES[t].split(" (")[0].lower() for t in won)
    n_won = sum(1 for r in rows if r["task"] in won)
    samples = sorted({fixed[t]["samples"] for t in won})
    reach = (f"{min(fixed[t]['reach_min'] for t in won):.2f} on every one of the "
             + "/".join(str(n) for n in samples) + " samples" + (" of each" if len(won) > 1
                                                                  else ""))
    diss = []
    for t in won:
        shifts = sorted({r["shift_cm"] for r in rows if r["task"] == t})
        d = [DISSERTATION_3_2[(t, s, "no_bed_movement")] for s in shifts]
        missed = [n - k for ok, k, n in d if not ok and k is not None]
        if missed:
            lo, hi = min(missed), max(missed)
            at = (f"all {len(shifts)}" if len(missed) == len(shifts)
                  else f"{len(missed)} of those {len(shifts)}")
            diss.append(f"the dissertation's robot left {lo if lo == hi else f'{lo}-{hi}'} of "
                        f"{TASK_TITLES[t].split(' (')[0].lower()}'s {d[0][2]} goals unreached "
                        f"at {at} shifts")
    text = (f"**Without bed movement** our fixed-bed lookups reach {names} from a flat, lowest "
            f"bed (TOC's own reach {reach}, table above), and all {n_won} of their "
            "no-bed-movement runs succeed" + (f", where {'; '.join(diss)}" if diss else ""))
    feed = [r for r in rows if r["task"] == "feeding"]
    if feed and not any(r["success"] for r in feed):
        text += (f"; feeding, which needs the head rest at >= {min_head_rest:g} deg that the "
                 f"flat bed never gives, fails in all {len(feed)} of its runs")
    k, n = nbm["successes"], nbm["trials"]
    text += f". Our no-bed-movement count is then {k}/{n} against the dissertation's {dk}/{dn}"
    if npe is not None and npe["trials"] == n:
        pk = npe["successes"]
        rel = "ties" if k == pk else ("exceeds" if k > pk else "is below")
        text += f", and {rel} no-position-estimation's {pk}/{n}"
    return [text + "."]


def _explain_head(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The head estimation's explanation, with the CoP's distance from the dissertation's
    real error computed; each reason only where the figures it explains are there."""
    pooled = {r["estimator"]: r for r in rows if r["person"] == "all"}
    cop, fit = pooled.get("cop"), pooled.get("body_fit")
    if cop is None:
        return []
    m, _ = DISSERTATION_HEAD_Y_CM
    n_people = len({r["person"] for r in rows if r["person"] != "all"})
    c = float(cop["error_y_mean_cm"])
    gap = c - m
    text = (f"**Head estimation.** The dissertation's centre-of-pressure estimator errs by "
            f"{c:.2f} cm across the bed on our {n_people} simulated people, {abs(gap):.2f} cm "
            f"{'below' if gap < 0 else 'above'} its {m:.2f} cm on "
            f"{DISSERTATION_HEAD_PEOPLE} real people")
    if gap < 0:
        text += ("; our simulated mat has no real mattress creep, blankets or sensor drift, "
                 "which would add to a real mat's error")
    if fit is not None:
        b = float(fit["error_y_mean_cm"])
        if 0 < b < c:
            text += (f". Ours (body fit) errs by {b:.2f} cm, {c / b:.1f} times less: the image "
                     "does vary what the body fit does not model (limb angles, shifts, a head "
                     "turn, where each person's skull rests: pressure.skull_contact_offset and "
                     "PoseVariation.head_contact_sigma), yet simulated images agree with the "
                     "model that fits them more than real ones would")
        else:
            text += f". Ours (body fit) errs by {b:.2f} cm, no less than the centre of pressure"
    return [text + "."]


def _tuned_note(seed: int) -> str:
    """What was tuned, on which seed, and what this run is (protocol and history)."""
    p = study_protocol(STUDY)
    changes = [h for h in HISTORY if h.kind == "change"]
    commits = ", ".join(dict.fromkeys(h.commit for h in changes))
    dev = ", ".join(str(s) for s in p.development_seeds)
    role = study_role(STUDY, seed)
    text = (f"**Tuned on seed {dev}.** {len(changes)} design changes ({commits}) were made "
            f"after reading the failing runs of seed {dev} and re-run on it (How this figure "
            "was reached, above); the sizes, draws and lookups are fixed above and the seed "
            "is given. ")
    if role == "development":
        seeds = ", ".join(str(c.seed) for c in p.confirmations)
        frozen = ", ".join(dict.fromkeys(c.frozen_at for c in p.confirmations))
        text += (f"This run is seed {seed}'s, a development run: its cases are the ones the "
                 "method was changed on, so its figures are not a test of it"
                 + (f"; the confirmation runs (seeds {seeds}, method frozen at {frozen}) are "
                    "the test." if seeds else "; no confirmation run is registered."))
    elif role == "confirmation":
        c = next(c for c in p.confirmations if c.seed == seed)
        text += (f"This run is seed {seed}'s, a confirmation run with the method frozen at "
                 f"{c.frozen_at}, after those changes: none was made after reading it.")
    else:
        text += (f"This run's seed {seed} is registered neither as development nor as "
                 "confirmation (docs/PROTOCOL.md).")
    return text


def study_summary(res: StudyResult) -> str:
    """A few lines for the terminal."""
    lines = []
    for r in res.tables["table_3_1"]:
        dk, dn = DISSERTATION_3_1[r["condition"]]
        lines.append(f"{r['condition']:<24} {r['successes']}/{r['trials']} "
                     f"(dissertation {dk}/{dn})")
    for r in res.tables["randomized"]:
        if r["task"] == "all" and r["trials"]:
            lines.append(f"randomized {r['condition']:<24} {100 * r['success_rate']:5.1f} % "
                         f"of {r['trials']} [{100 * r['ci_low']:.1f}, "
                         f"{100 * r['ci_high']:.1f}]")
    home = res.tables["home"]
    if home:
        dk = sum(DISSERTATION_3_3[t][0] for t in dict.fromkeys(r["task"] for r in home))
        dn = sum(DISSERTATION_3_3[t][1] for t in dict.fromkeys(r["task"] for r in home))
        lines.append(f"home {sum(r['success'] for r in home)}/{len(home)} (dissertation "
                     f"{dk}/{dn})")
    faults = res.tables["faults"]
    if faults:
        lines.append(f"faults: {len(faults)} runs, "
                     f"{sum(r['safety_violations'] for r in faults)} safety violations")
    if res.errors:
        lines.append(f"{len(res.errors)} jobs raised (see report.md); rerun to retry them")
    return "\n".join(lines)


def environment_note() -> str:
    """Where lookups are cached (for the CLI's first line)."""
    from taskcentric.bedside.lookups import cache_dir

    return f"lookups cached in {cache_dir()} ({os.cpu_count()} CPUs)"


__all__ = ["BUDGETS", "CONDITIONS", "DISSERTATION_3_1", "DISSERTATION_3_2", "DISSERTATION_3_3",
           "FAULT_COLUMNS", "HEAD_COLUMNS", "HISTORY", "HOME_COLUMNS", "RANDOMIZED_COLUMNS",
           "DesignChange", "HeadlineFigures", "Rerendered", "RunFacts", "StudyResult",
           "StudySize", "TABLE_3_1_COLUMNS", "TABLE_3_2_COLUMNS", "figure_data_3_1",
           "figure_data_randomized", "headline_figures", "meta_from_report",
           "randomized_draw", "read_tables", "report_text", "rerender", "run_facts",
           "run_study", "study_jobs", "study_problem", "study_tables", "write_outputs"]
