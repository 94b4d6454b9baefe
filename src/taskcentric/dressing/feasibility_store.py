"""The feasibility campaign: a resumable store of simulations, executors, the design.

Store: JSON Lines, one line per finished simulation (``"kind": "sim"``, keyed by
:func:`taskcentric.dressing.feasibility.pose_key`) and one per chosen batch of
poses (``"kind": "plan"``: the phase, its tasks in order), each line appended with
write + flush + fsync; a truncated last line (a crash mid-write) is ignored on load.
Re-running the same campaign reuses the recorded plans (so a resumed design makes
the same choices even if the classifier code changed) and skips finished keys.

Design (:func:`run_campaign`), in this order so that a shortened run still has
every part: an initial scrambled-Sobol set over the box, rejected to the domain;
two held-out test sets of uniformly random domain poses (each its own seed; never
used to train or to choose; the second, ``test2``, was added when the first's 150
poses left the whole-arm figure one pose short of the target, to measure it closer:
the reports give each set's figure and the pooled one); the label-flip study (a
sample of the initial poses, stratified by label, re-simulated with each
:data:`FLIP_VARIANTS` change); then
rounds of uncertainty sampling: fit the learned classifier of both heads on
everything labelled for training, score a pool of domain poses, choose those
whose probability is nearest 0.5 in either head, at least ``min_dist_deg``
apart, simulate, refit.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.feasibility import (
    FLIP_VARIANTS,
    HEADS,
    PARTICIPANT,
    LearnedClassifier,
    pose_key,
    run_task,
    sample_domain,
    sobol_domain,
)


# ---------------------------------------------------------------------- the store
class Store:
    """A JSON Lines file of finished simulations and recorded plans."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.sims: dict[str, dict] = {}
        self.plans: dict[str, list[dict]] = {}
        self.ignored_lines = 0
        self._load()
        self.loaded_sims = len(self.sims)

    def _load(self) -> None:
        if not self.path.is_file():
            return
        with open(self.path, "rb") as fh:
            data = fh.read()
        lines = data.split(b"\n")
        for k, raw in enumerate(lines):
            if not raw.strip():
                continue
            try:
                rec = json.loads(raw)
            except ValueError:
                self.ignored_lines += 1  # a truncated last line, or a corrupt one
                continue
            if k == len(lines) - 1 and not data.endswith(b"\n"):
                self.ignored_lines += 1  # complete JSON but no newline: still a torn write
                continue
            self._take(rec)
        if data and not data.endswith(b"\n"):  # cut the torn tail so appends stay aligned
            with open(self.path, "r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def _take(self, rec: Mapping) -> None:
        if rec.get("kind") == "sim":
            self.sims[rec["key"]] = dict(rec)
        elif rec.get("kind") == "plan":
            self.plans[rec["phase"]] = list(rec["tasks"])

    def _append(self, rec: Mapping) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = json.dumps(rec, separators=(",", ":")) + "\n"
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
        self._take(rec)

    def add_sim(self, rec: Mapping) -> None:
        self._append({"kind": "sim", **{k: v for k, v in rec.items() if k != "kind"}})

    def add_plan(self, phase: str, tasks: Sequence[Mapping]) -> None:
        self._append({"kind": "plan", "phase": phase, "tasks": [dict(t) for t in tasks]})

    def __contains__(self, key: str) -> bool:
        return key in self.sims


def make_task(q: Sequence[float], variant: str = "label", participant: str = PARTICIPANT
              ) -> dict:
    qq = [round(float(x), 3) for x in q]
    return {"key": pose_key(qq, variant, participant), "q": qq, "variant": variant,
            "participant": participant}


# ---------------------------------------------------------------------- executors
def _pin_threads() -> None:
    for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[v] = "1"


class LocalRunner:
    """``workers`` local processes (1: in this process)."""

    def __init__(self, workers: int = 1, task_fn: Callable[[Mapping], dict] | None = None
                 ) -> None:
        self.workers = workers
        self.task_fn = task_fn or run_task
        self._ex = None

    def __enter__(self) -> LocalRunner:
        if self.workers > 1:
            from concurrent.futures import ProcessPoolExecutor

            self._ex = ProcessPoolExecutor(max_workers=self.workers, initializer=_pin_threads)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._ex is not None:
            self._ex.shutdown(wait=exc[0] is None, cancel_futures=True)

    def imap(self, tasks: Sequence[Mapping]) -> Iterator[dict]:
        if self._ex is None:
            for t in tasks:
                yield self.task_fn(t)
            return
        from concurrent.futures import as_completed

        futs = [self._ex.submit(self.task_fn, t) for t in tasks]
        try:
            for f in as_completed(futs):
                yield f.result()
        finally:
            for f in futs:
                f.cancel()


SCHEDULER_TIMEOUT_S = 10.0
"""How long to wait for a Dask scheduler to answer [s]."""


class DaskRunner:
    """Tasks submitted to a Dask ``distributed`` scheduler at ``address`` (or a given
    ``client``); the same task function as :class:`LocalRunner`."""

    def __init__(self, address: str | None = None, client=None,
                 task_fn: Callable[[Mapping], dict] | None = None,
                 timeout: float | None = None) -> None:
        self.address = address
        self.client = client
        self.task_fn = task_fn or run_task
        self.timeout = SCHEDULER_TIMEOUT_S if timeout is None else timeout
        self._own = False

    def __enter__(self) -> DaskRunner:
        if self.client is None:
            from distributed import Client

            from taskcentric.errors import InvalidInputError

            try:
                self.client = Client(self.address, timeout=self.timeout)
            except (OSError, TimeoutError, ValueError, TypeError) as e:
                raise InvalidInputError("--scheduler", self.address,
                                        f"a reachable Dask scheduler address such as "
                                        f"tcp://host:8786 ({type(e).__name__})") from None
            self._own = True
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._own and self.client is not None:
            self.client.close()

    @property
    def workers(self) -> int:
        try:
            return len(self.client.scheduler_info()["workers"])
        except Exception:  # noqa: BLE001 - informational only
            return 0

    def imap(self, tasks: Sequence[Mapping]) -> Iterator[dict]:
        from distributed import as_completed

        futs = [self.client.submit(self.task_fn, dict(t), key=f"feas-{t['key']}", pure=False)
                for t in tasks]
        try:
            for f in as_completed(futs):
                yield f.result()
        finally:
            for f in futs:
                f.cancel()


# ---------------------------------------------------------------------- budgets
@dataclass(frozen=True)
class Budget:
    """How many simulations each phase gets."""

    name: str
    initial: int
    test: int
    flip_poses: int
    flip_variants: tuple[str, ...]
    rounds: int
    batch: int
    pool: int
    min_dist_deg: float = 6.0
    test2: int = 0
    """The second held-out set's size (see the module docstring)."""


BUDGETS: dict[str, Budget] = {
    "quick": Budget("quick", initial=8, test=4, flip_poses=1,
                    flip_variants=("friction_x0.8", "offset_z+1cm"), rounds=1, batch=2,
                    pool=2000, test2=2),
    "paper": Budget("paper", initial=250, test=150, flip_poses=30, flip_variants=FLIP_VARIANTS,
                    rounds=8, batch=60, pool=20000, test2=300),
}


# ---------------------------------------------------------------------- the campaign
@dataclass
class Progress:
    """What the progress callback receives."""

    phase: str
    done: int
    total: int
    rate: float
    eta_s: float


def _simulate(store: Store, runner, tasks: Sequence[Mapping], phase: str,
              progress: Callable[[Progress], None] | None,
              deadline: float | None = None) -> bool:
    """Simulate the unfinished ``tasks`` into ``store``; False when ``deadline``
    (``time.perf_counter()``) cut the phase short (the rest is cancelled)."""
    if deadline is not None and time.perf_counter() > deadline:
        return all(t["key"] in store for t in tasks)
    todo = [t for t in tasks if t["key"] not in store]
    seen: set[str] = set()
    todo = [t for t in todo if not (t["key"] in seen or seen.add(t["key"]))]
    total = len(tasks)
    done0 = total - len(todo)
    t0 = time.perf_counter()
    if progress:
        progress(Progress(phase, done0, total, 0.0, float("nan")))
    for k, rec in enumerate(runner.imap(todo), 1):
        store.add_sim(rec)
        if progress:
            dt = time.perf_counter() - t0
            rate = k / dt if dt > 0 else 0.0
            progress(Progress(phase, done0 + k, total, rate,
                              (len(todo) - k) / rate if rate > 0 else float("nan")))
        if deadline is not None and time.perf_counter() > deadline and k < len(todo):
            return False
    return True


def _planned(store: Store, phase: str, make: Callable[[], list[dict]]) -> list[dict]:
    if phase not in store.plans:
        store.add_plan(phase, make())
    return store.plans[phase]


def rows_of(store: Store, tasks: Iterable[Mapping]) -> list[dict]:
    """The finished, stable simulations of ``tasks``."""
    out = []
    for t in tasks:
        r = store.sims.get(t["key"])
        if r is not None and r.get("stable", True):
            out.append(r)
    return out


def arrays(rows: Sequence[Mapping]) -> tuple[NDArray, NDArray, NDArray]:
    q = np.array([r["q"] for r in rows], float).reshape(-1, 4)
    return (q, np.array([bool(r["forearm_ok"]) for r in rows], bool),
            np.array([bool(r["whole_ok"]) for r in rows], bool))


def choose_uncertain(prob: NDArray[np.float64], pool: NDArray[np.float64], n: int,
                     min_dist_deg: float, avoid: NDArray[np.float64] | None = None
                     ) -> NDArray[np.int64]:
    """Indices of ``n`` pool poses with ``prob`` (m,) nearest 0.5 (the most uncertain),
    greedily, each at least ``min_dist_deg`` (Euclidean, four angles) from the chosen
    ones and from ``avoid`` (k, 4)."""
    order = np.argsort(np.abs(prob - 0.5), kind="stable")
    chosen: list[int] = []
    ref = [] if avoid is None or not len(avoid) else [np.asarray(avoid, float)]
    taken = np.empty((0, 4))
    base = np.vstack(ref) if ref else np.empty((0, 4))
    for i in order:
        x = pool[i]
        if len(base) and np.min(np.linalg.norm(base - x, axis=1)) < min_dist_deg:
            continue
        if len(taken) and np.min(np.linalg.norm(taken - x, axis=1)) < min_dist_deg:
            continue
        chosen.append(int(i))
        taken = np.vstack([taken, x])
        if len(chosen) >= n:
            break
    return np.asarray(chosen, dtype=np.int64)


def flip_sample(rows: Sequence[Mapping], n: int, rng: np.random.Generator) -> list[dict]:
    """``n`` rows stratified by the (forearm, whole) label pair, proportionally with at
    least one of each pair present."""
    groups: dict[tuple[bool, bool], list[dict]] = {}
    for r in rows:
        groups.setdefault((bool(r["forearm_ok"]), bool(r["whole_ok"])), []).append(r)
    if not rows or n <= 0:
        return []
    keys = sorted(groups)
    share = {k: max(1, int(round(n * len(groups[k]) / len(rows)))) for k in keys}
    while sum(share.values()) > n:
        k = max(share, key=lambda k: share[k])
        share[k] -= 1
    while sum(share.values()) < n and any(share[k] < len(groups[k]) for k in keys):
        k = max((k for k in keys if share[k] < len(groups[k])),
                key=lambda k: len(groups[k]) - share[k])
        share[k] += 1
    out = []
    for k in keys:
        g = groups[k]
        idx = rng.choice(len(g), size=min(share[k], len(g)), replace=False)
        out += [g[i] for i in sorted(idx)]
    return out


def run_campaign(store: Store, runner, budget: Budget, seed: int = 0,
                 progress: Callable[[Progress], None] | None = None,
                 time_limit_s: float | None = None,
                 participant: str = PARTICIPANT) -> dict:
    """Run (or resume) the design; returns the phases' task lists and what was run."""
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + time_limit_s
    phases: dict[str, list[dict]] = {}
    complete: dict[str, bool] = {}

    init = _planned(store, "initial", lambda: [make_task(q, "label", participant) for q in
                                               sobol_domain(budget.initial, seed, participant)])
    complete["initial"] = _simulate(store, runner, init, "initial", progress, deadline)
    phases["initial"] = init

    test = _planned(store, "test", lambda: [make_task(q, "label", participant) for q in
                                            sample_domain(budget.test,
                                                          np.random.default_rng(seed + 1_000_003),
                                                          participant)])
    complete["test"] = _simulate(store, runner, test, "test", progress, deadline)
    test2 = _planned(store, "test2", lambda: [make_task(q, "label", participant) for q in
                                              sample_domain(budget.test2,
                                                            np.random.default_rng(seed + 9_000_011),
                                                            participant)])
    complete["test2"] = _simulate(store, runner, test2, "test2", progress, deadline)
    phases["test1"], phases["test2"] = test, test2
    phases["test"] = test + test2  # the pooled held-out set

    def make_flip() -> list[dict]:
        base = flip_sample(rows_of(store, init), budget.flip_poses,
                           np.random.default_rng(seed + 2_000_003))
        return [make_task(r["q"], v, participant) for r in base for v in budget.flip_variants]

    flip = _planned(store, "flip", make_flip)
    complete["flip"] = _simulate(store, runner, flip, "flip", progress, deadline)
    phases["flip"] = flip

    train_tasks = list(init)
    stopped_early = False
    fit_seconds = 0.0
    for r in range(1, budget.rounds + 1):
        phase = f"round{r}"
        if phase not in store.plans and deadline is not None and \
                time.perf_counter() > deadline:
            stopped_early = True
            break

        def make_round(train_tasks=train_tasks, r=r) -> list[dict]:
            q, yf, yw = arrays(rows_of(store, train_tasks))
            pool = sample_domain(budget.pool, np.random.default_rng(seed + 3_000_017 * r),
                                 participant)
            u = np.full(len(pool), np.inf)
            for y in (yf, yw):
                c = LearnedClassifier(cv=3, seed=seed).fit(q, y)
                u = np.minimum(u, np.abs(c.predict_proba(pool)[:, 1] - 0.5))
            idx = choose_uncertain(u + 0.5, pool, budget.batch, budget.min_dist_deg, avoid=q)
            return [make_task(pool[i], "label", participant) for i in idx]

        tf = time.perf_counter()
        if progress and phase not in store.plans:
            progress(Progress(f"{phase}: fitting", 0, budget.batch, 0.0, float("nan")))
        tasks = _planned(store, phase, make_round)
        fit_seconds += time.perf_counter() - tf
        complete[phase] = _simulate(store, runner, tasks, phase, progress, deadline)
        phases[phase] = tasks
        train_tasks = train_tasks + tasks
    phases["train"] = train_tasks
    stopped_early = stopped_early or not all(complete.values())
    return {"phases": phases, "stopped_early": stopped_early, "complete": complete,
            "rounds_run": sum(1 for k in phases if k.startswith("round")),
            "fit_seconds": fit_seconds, "seconds": time.perf_counter() - t0}


# ---------------------------------------------------------------------- the report
def _balance(y: NDArray[np.bool_]) -> dict:
    return {"feasible": int(y.sum()), "infeasible": int((~y).sum()),
            "feasible_fraction": round(float(y.mean()), 4) if len(y) else None}


def evaluate(rule: str, q_tr: NDArray, y_tr: NDArray, q_te: NDArray, y_te: NDArray,
             model: str = "auto", seed: int = 0,
             sets: Mapping[str, NDArray[np.bool_]] | None = None) -> dict:
    """Held-out and CV figures of one rule on one head; with ``sets`` (name: a mask over
    the held-out rows) each set's accuracy too."""
    from sklearn.metrics import balanced_accuracy_score

    from taskcentric.dressing.feasibility import cv_accuracy, make_rule

    t = time.perf_counter()
    c = make_rule(rule, model, seed).fit(q_tr, y_tr)
    out: dict[str, Any] = {"fit_seconds": round(time.perf_counter() - t, 2)}
    if rule == "learned":
        out["model"] = c.model_
        out["cv_selection"] = {k: round(v, 4) for k, v in c.cv_scores_.items()}
    if len(q_te):
        pred = c.predict(q_te)
        out["test_accuracy"] = round(float((pred == y_te).mean()), 4)
        out["test_balanced_accuracy"] = (round(float(balanced_accuracy_score(y_te, pred)), 4)
                                         if len(np.unique(y_te)) > 1 else None)
        out["test_predicted_feasible"] = int(pred.sum())
        out["test_n"] = int(len(y_te))
        if sets:
            out["test_sets"] = {k: {"n": int(m.sum()), "correct": int((pred == y_te)[m].sum()),
                                    "accuracy": round(float((pred == y_te)[m].mean()), 4)
                                    if m.any() else None} for k, m in sets.items()}
        if rule == "radius":
            c.predict(q_te)
            out["test_no_neighbour_fraction"] = round(c.no_neighbour_fraction_, 4)
    else:
        out["test_accuracy"] = out["test_balanced_accuracy"] = None
    cv = cv_accuracy(rule, q_tr, y_tr, getattr(c, "model_", model) if rule == "learned"
                     else model, seed=seed)
    out["cv_accuracy"] = None if cv is None else round(cv["accuracy"], 4)
    out["cv_balanced_accuracy"] = None if cv is None else round(cv["balanced_accuracy"], 4)
    out["cv_folds"] = None if cv is None else cv["folds"]
    if rule == "radius":
        c.predict(q_tr)
        out["train_no_neighbour_fraction"] = round(c.no_neighbour_fraction_, 4)
    return out


def flip_rates(store: Store, flip_tasks: Sequence[Mapping]) -> dict:
    """How often each label flips under each variant, against the labelling run."""
    from taskcentric.dressing.feasibility import pose_key

    per: dict[str, dict[str, int]] = {}
    for t in flip_tasks:
        r = store.sims.get(t["key"])
        base = store.sims.get(pose_key(t["q"], "label", t.get("participant", PARTICIPANT)))
        if r is None or base is None or not r.get("stable", True) or \
                not base.get("stable", True):
            continue
        d = per.setdefault(t["variant"], {"n": 0, "forearm_flips": 0, "whole_flips": 0,
                                           "whole_to_infeasible": 0, "whole_to_feasible": 0})
        d["n"] += 1
        d["forearm_flips"] += int(r["forearm_ok"] != base["forearm_ok"])
        d["whole_flips"] += int(r["whole_ok"] != base["whole_ok"])
        d["whole_to_infeasible"] += int(base["whole_ok"] and not r["whole_ok"])
        d["whole_to_feasible"] += int(r["whole_ok"] and not base["whole_ok"])
    for d in per.values():
        d["forearm_flip_rate"] = round(d["forearm_flips"] / d["n"], 4) if d["n"] else None
        d["whole_flip_rate"] = round(d["whole_flips"] / d["n"], 4) if d["n"] else None
    n = sum(d["n"] for d in per.values())
    overall = {"n": n,
               "forearm_flip_rate": round(sum(d["forearm_flips"] for d in per.values()) / n, 4)
               if n else None,
               "whole_flip_rate": round(sum(d["whole_flips"] for d in per.values()) / n, 4)
               if n else None,
               "poses": len({tuple(t["q"]) for t in flip_tasks})}
    return {"per_variant": per, "overall": overall}


def campaign_report(store: Store, result: Mapping, budget: Budget, seed: int = 0,
                    command: str = "", executor: str = "", elapsed_s: float = 0.0) -> dict:
    """The campaign's figures: simulations, per-rule accuracy, CV, flips, counts, time."""
    import mujoco

    from taskcentric import __version__
    from taskcentric.dressing.feasibility import (
        FOREARM_ELEVATION_LIMIT_DEG,
        LABEL_PARAMS,
        RADIUS_DEG,
        SIDE,
        UNIT_VERSION,
        make_rule,
    )

    ph = result["phases"]
    train = rows_of(store, ph["train"])
    test = rows_of(store, ph["test"])
    q_tr, yf_tr, yw_tr = arrays(train)
    q_te, yf_te, yw_te = arrays(test)
    keys_te = np.array([r["key"] for r in test])
    # each held-out set by its name in the shipped CSV: "test" (the first), "test2"
    sets = {name: np.isin(keys_te, [t["key"] for t in ph[k]])
            for name, k in (("test", "test1"), ("test2", "test2")) if ph[k]}
    all_keys = {t["key"] for k, ts in ph.items() if k != "train" for t in ts}
    sims = [store.sims[k] for k in all_keys if k in store.sims]
    rules: dict[str, dict] = {}
    for rule in ("learned", "radius"):
        rules[rule] = {}
        for head, ytr, yte in (("forearm", yf_tr, yf_te), ("whole", yw_tr, yw_te)):
            rules[rule][head] = evaluate(rule, q_tr, ytr, q_te, yte, seed=seed, sets=sets)
    reasons: dict[str, int] = {}
    outcomes: dict[str, int] = {}
    for r in sims:
        reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    walls = np.array([r["wall_seconds"] for r in sims]) if sims else np.zeros(1)
    cpus = np.array([r["cpu_seconds"] for r in sims]) if sims else np.zeros(1)
    simulated = np.array([r["steps"] > 0 for r in sims]) if sims else np.zeros(1, bool)
    acc = {h: rules["learned"][h]["test_accuracy"] for h in HEADS}
    return {
        "format": "taskcentric-dressing-feasibility/1",
        "simulations": len(sims),
        "classifier": {h: rules["learned"][h]["model"] for h in HEADS},
        "accuracy": acc,
        "accuracy_target": 0.95,
        "rules": rules,
        "participant": PARTICIPANT, "side": SIDE,
        "unit": {"version": UNIT_VERSION, "subtask": "whole_arm",
                 "labels": {"forearm": "forearm_outcome == success",
                            "whole": "outcome == success"},
                 "cloth_params": {k: v for k, v in LABEL_PARAMS.__dict__.items()},
                 "scene": "right arm, body and wheelchair"},
        "domain": {"forearm_elevation_limit_deg": FOREARM_ELEVATION_LIMIT_DEG,
                   "self_collision": "excluded, never simulated",
                   "radius_rule_deg": RADIUS_DEG,
                   # the reading rules["radius"] was measured with (the original's)
                   "radius_rule_no_neighbour": make_rule("radius").no_neighbour},
        "design": {"budget": budget.name, "initial_sobol": budget.initial,
                   "test_uniform": budget.test, "test2_uniform": budget.test2,
                   "rounds_planned": budget.rounds,
                   "rounds_run": result["rounds_run"], "batch": budget.batch,
                   "pool": budget.pool, "min_dist_deg": budget.min_dist_deg,
                   "stopped_early_by_time_limit": result["stopped_early"],
                   "phases_complete": result.get("complete", {}), "seed": seed},
        "counts": {"train": len(train), "test": len(test),
                   "flip": len(rows_of(store, ph["flip"])),
                   "per_phase": {k: len(v) for k, v in ph.items()},
                   "unstable_dropped": sum(1 for r in sims if not r.get("stable", True)),
                   "tool_collision_skipped": int((~simulated).sum()),
                   "new_this_run": len(store.sims) - store.loaded_sims,
                   "outcomes": outcomes, "reasons": reasons},
        "class_balance": {"train": {"forearm": _balance(yf_tr), "whole": _balance(yw_tr)},
                          "test": {"forearm": _balance(yf_te), "whole": _balance(yw_te)}},
        "flip": flip_rates(store, ph["flip"]),
        "seconds": {"campaign_wall": round(float(result["seconds"]), 1),
                    "command_wall": round(float(elapsed_s), 1),
                    "fit_in_rounds": round(float(result["fit_seconds"]), 1),
                    "sim_wall_median": round(float(np.median(walls)), 3),
                    "sim_cpu_median_simulated": round(float(np.median(cpus[simulated])), 3)
                    if simulated.any() else None,
                    "sim_cpu_total": round(float(cpus.sum()), 1)},
        "executor": executor,
        "command": command,
        "version": __version__, "mujoco": mujoco.__version__,
    }


def write_report(rep: Mapping, store: Store, result: Mapping, out: Path) -> None:
    """``feasibility.json`` and ``feasibility.png`` in ``out``."""
    from taskcentric.fileio import atomic_write_text

    atomic_write_text(out / "feasibility.json", json.dumps(rep, indent=2) + "\n")
    plot(store, result, out / "feasibility.png", rep, seed=rep.get("design", {}).get("seed", 0))


PLOT_POOL = 20000
"""Random domain poses the figure averages the classifier's probability over."""


def plot(store: Store, result: Mapping, path: Path, rep: Mapping | None = None,
         seed: int = 0) -> None:
    """Labels projected on elbow angle x forearm elevation (both heads; training and
    held-out poses) over the learned classifier's probability averaged over the hidden
    shoulder angles (20,000 random domain poses binned), with its 0.5 contour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taskcentric.dressing.feasibility import forearm_elevation_deg, make_rule
    from taskcentric.fileio import atomic_output

    ph = result["phases"]
    tr, te = rows_of(store, ph["train"]), rows_of(store, ph["test"])
    q_tr, yf, yw = arrays(tr)
    q_te, yf_te, yw_te = arrays(te)
    pool = sample_domain(PLOT_POOL, np.random.default_rng(seed + 99))
    pe, pf = pool[:, 3], forearm_elevation_deg(pool)
    ebins, fbins = np.linspace(0, 135, 28), np.linspace(-30, 30, 25)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), constrained_layout=True)
    for ax, head, y, yt in ((axes[0], "forearm", yf, yf_te), (axes[1], "whole", yw, yw_te)):
        if len(q_tr) and len(np.unique(y)) > 1:
            model = (rep or {}).get("classifier", {}).get(head, "auto")
            c = make_rule("learned", model, seed).fit(q_tr, y)
            P = c.predict_proba(pool)[:, 1]
            num, _, _ = np.histogram2d(pe, pf, [ebins, fbins], weights=P)
            cnt, _, _ = np.histogram2d(pe, pf, [ebins, fbins])
            mean = np.where(cnt > 0, num / np.maximum(cnt, 1), np.nan)
            im = ax.pcolormesh(ebins, fbins, mean.T, cmap="RdYlGn", vmin=0, vmax=1,
                               alpha=0.55, shading="flat")
            ec, fc = 0.5 * (ebins[1:] + ebins[:-1]), 0.5 * (fbins[1:] + fbins[:-1])
            if np.nanmin(mean) < 0.5 < np.nanmax(mean):
                ax.contour(ec, fc, np.nan_to_num(mean, nan=1.0).T, levels=[0.5], colors="k",
                           linewidths=1.2)
            fig.colorbar(im, ax=ax, label="learned P(success), mean over shoulder angles")
        if len(q_tr):
            e = forearm_elevation_deg(q_tr)
            ax.scatter(q_tr[y, 3], e[y], s=7, c="darkgreen", label="train feasible")
            ax.scatter(q_tr[~y, 3], e[~y], s=12, c="darkred", marker="x",
                       label="train infeasible")
        if len(q_te):
            e = forearm_elevation_deg(q_te)
            ax.scatter(q_te[yt, 3], e[yt], s=26, facecolors="none", edgecolors="darkgreen",
                       label="held-out feasible")
            ax.scatter(q_te[~yt, 3], e[~yt], s=26, facecolors="none", edgecolors="darkred",
                       marker="s", label="held-out infeasible")
        ax.plot([], [], "k-", lw=1.2, label="mean P = 0.5")
        acc = (rep or {}).get("rules", {}).get("learned", {}).get(head, {}).get("test_accuracy")
        what = "forearm pull (forearm stage)" if head == "forearm" else "whole-arm pull"
        ax.set_title(f"{what}" + (f": held-out accuracy {100 * acc:.1f} %" if acc else ""))
        ax.set_xlabel("elbow [deg]")
        ax.set_ylabel("forearm elevation above horizontal [deg]")
        ax.set_xlim(0, 135)
        ax.set_ylim(-30, 30)
        ax.legend(fontsize=7, loc="lower left", framealpha=0.85)
    fig.suptitle(f"Sleeve-pulling feasibility, {PARTICIPANT} right arm "
                 f"({len(tr)} training, {len(te)} held-out simulations)")
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


SHIP_DIR = Path(__file__).resolve().parent.parent / "data" / "dressing"
"""Where ``--ship`` writes the labelled data (the package's ``data/dressing``)."""


def head_weights(csv_path: Path, models: Mapping[str, str]) -> dict:
    """The learned MLP heads fitted on ``csv_path``'s training rows, as weights (with
    the digest of the rows they fit), so loading the shipped data does not refit."""
    from taskcentric.dressing.feasibility import (
        HEADS,
        LearnedClassifier,
        MLPWeights,
        labelled_set,
        read_labels,
        training_digest,
    )

    train = labelled_set(read_labels(csv_path), "train")
    out = {}
    for h in HEADS:
        if models.get(h) != "mlp":
            continue
        c = LearnedClassifier(model="mlp").fit(train.q, train.labels(h))
        if c.estimator_ is None:
            continue
        out[h] = {**MLPWeights.from_estimator(c.estimator_).as_dict(),
                  "training_digest": training_digest(train.q, train.labels(h))}
    return out


def ship(store: Store, result: Mapping, rep: Mapping, folder: Path | None = None
         ) -> list[Path]:
    """Write the labelled rows (compact CSV) and their metadata JSON to ``folder``
    (default: the package's ``data/dressing``)."""
    import csv
    import io

    from taskcentric.dressing.feasibility import CSV_COLUMNS, DATA_CSV, DATA_META
    from taskcentric.fileio import atomic_write_text

    folder = Path(folder) if folder is not None else SHIP_DIR
    folder.mkdir(parents=True, exist_ok=True)
    ph = result["phases"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for split, tasks in (("train", ph["train"]), ("test", ph["test1"]),
                         ("test2", ph["test2"]), ("flip", ph["flip"])):
        for r in rows_of(store, tasks):
            w.writerow([*(f"{v:.3f}" for v in r["q"]), int(r["forearm_ok"]),
                        int(r["whole_ok"]), r["outcome"], r["reason"], split, r["variant"]])
    atomic_write_text(folder / DATA_CSV, buf.getvalue())
    meta = {"format": "taskcentric-dressing-feasibility-data/1", "participant": PARTICIPANT,
            "side": rep["side"], "models": rep["classifier"], "simulations": rep["simulations"],
            "rules": {r: {h: {k: v for k, v in d.items() if k in
                              ("test_accuracy", "test_balanced_accuracy", "cv_accuracy",
                               "model", "test_n", "test_sets")} for h, d in heads.items()}
                      for r, heads in rep["rules"].items()},
            "flip": {**rep["flip"]["overall"], "per_variant": rep["flip"]["per_variant"]},
            "unit": rep["unit"], "domain": rep["domain"],
            "command": rep["command"], "version": rep["version"]}
    meta["weights"] = head_weights(folder / DATA_CSV, meta["models"])
    atomic_write_text(folder / DATA_META, json.dumps(meta, indent=2) + "\n")
    return [folder / DATA_CSV, folder / DATA_META]
