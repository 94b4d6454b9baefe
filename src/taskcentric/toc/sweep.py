"""The offline part of TOC: one optimization per sample of the uncontrollable parameters.

Dissertation §2.3 (Fig. 2.4): TOC optimizes configurations ``r`` for samples
``h`` of the uncontrollable parameters (where the person lies on the bed or
sits in the chair) and fits a function ``f(h) -> r`` used online (see
:mod:`taskcentric.toc.lookup`). This module draws the samples and runs the
optimizations, in-process, on a local process pool or on a Dask cluster, writing
each result to a :class:`~taskcentric.toc.store.ResultStore` as it arrives so an
interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import math
import multiprocessing
import os
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import qmc

from taskcentric.digest import sweep_problem
from taskcentric.errors import InvalidInputError, MissingDependencyError
from taskcentric.models.scene import Scene
from taskcentric.progress import Progress
from taskcentric.toc.api import BUDGETS, METHODS, optimize
from taskcentric.toc.lifeline import die_with_parent
from taskcentric.toc.store import ResultStore

# Sample values are rounded to this many decimals (0.1 mm, 0.1 mrad) before
# anything uses them, so the key spells exactly what was optimized and a resumed
# run recognises its samples.
KEY_DECIMALS = 4

ProgressCallback = Callable[[int, str], None]


@dataclass(frozen=True)
class SweepFailure:
    key: str
    message: str


@dataclass(frozen=True)
class SweepReport:
    """What one :func:`run_sweep` call did. ``seconds`` is wall time [s]."""

    total: int
    computed: int
    skipped: int
    failed: tuple[SweepFailure, ...]
    seconds: float
    keys: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.failed


# ---------------------------------------------------------------------------- samples


def sample_key(sample: Mapping[str, float]) -> str:
    """Stable text key of a sample: ``name=value`` pairs, sorted, fixed decimals."""
    # "+ 0.0" turns -0.0 into 0.0 so both spell the same key
    return ";".join(
        f"{k}={round(float(v), KEY_DECIMALS) + 0.0:.{KEY_DECIMALS}f}"
        for k, v in sorted(sample.items())
    )


def sample_seed(seed: int, key: str) -> int:
    """The optimizer seed of one sample, from the run seed and the sample key."""
    digest = hashlib.sha256(f"{seed}:{key}".encode()).digest()
    # below 10**6: the search derives its CMA-ES seeds as seed * 1000 + ..., which
    # pycma hands to numpy's legacy seeding (< 2**32)
    return int.from_bytes(digest[:8], "little") % 1_000_000


def sample_uncontrollable(scene: Scene, n: int, seed: int = 0) -> list[dict[str, float]]:
    """``n`` deterministic samples of the scene's uncontrollable parameters [m, rad].

    The first sample is always the nominal point (every default: the person
    centred). When ``n = m**d`` for an odd ``m >= 3`` (``d`` parameters) the
    samples are the regular ``m``-per-axis grid over the parameters' ``bounds``,
    whose centre node is the nominal point (nodes nearest a default are moved
    onto it if the default is off-centre). Otherwise the other ``n - 1`` samples
    are scrambled Sobol points when ``n - 1`` is a power of two and Latin
    hypercube points when not (Sobol loses its balance off powers of two), both
    seeded by ``seed``. Values are rounded to :data:`KEY_DECIMALS`; the key of a
    sample is :func:`sample_key`.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InvalidInputError("--samples", n, "a whole number of samples >= 1")
    params = [scene.parameters[k] for k in scene.parameter_names("uncontrollable")]
    if not params:
        if n != 1:
            raise InvalidInputError(
                "--samples", n, f"1 (room {scene.room.name!r} has no uncontrollable parameters)"
            )
        return [{}]
    d = len(params)
    lo = np.array([p.bounds[0] for p in params])
    hi = np.array([p.bounds[1] for p in params])
    nominal = np.array([p.default for p in params])
    m = round(n ** (1.0 / d))
    if n > 1 and m**d == n and m >= 3 and m % 2 == 1:
        axes = []
        for i in range(d):
            nodes = np.linspace(lo[i], hi[i], m)
            nodes[np.argmin(np.abs(nodes - nominal[i]))] = nominal[i]
            axes.append(nodes)
        points = np.array(list(itertools.product(*axes)))
        # nominal first, then the grid in its natural order
        centre = np.flatnonzero(np.all(points == nominal, axis=1))
        points = np.vstack([nominal, np.delete(points, centre, axis=0)])
    else:
        points = nominal[None]
        if n > 1:
            k = n - 1
            if k & (k - 1) == 0:
                engine = qmc.Sobol(d, scramble=True, **_qmc_seed(qmc.Sobol, seed))
            else:
                engine = qmc.LatinHypercube(d, scramble=True, **_qmc_seed(qmc.LatinHypercube, seed))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                unit = engine.random(k)
            points = np.vstack([points, qmc.scale(unit, lo, hi)])
    names = [p.name for p in params]
    return [
        {name: round(float(v), KEY_DECIMALS) + 0.0 for name, v in zip(names, row)} for row in points
    ]


def _qmc_seed(engine: type, seed: int) -> dict[str, int]:
    # scipy >= 1.15 names the generator argument ``rng``; older versions ``seed``
    name = "rng" if "rng" in inspect.signature(engine.__init__).parameters else "seed"
    return {name: int(seed)}


# ---------------------------------------------------------------------------- sweep


def _optimize_job(job: dict[str, Any]) -> dict[str, Any]:
    """One sample's optimization; module level so process pools and Dask can ship it."""
    return optimize(
        job["task"],
        job["env"],
        person=job["person"],
        budget=job["budget"],
        seed=job["seed"],
        max_configs=job["max_configs"],
        uncontrollable=job["uncontrollable"],
        method=job.get("method", "toc_robust"),
        pair_start=job.get("pair_start", "sides"),
    )


def run_sweep(
    task: str,
    env: str,
    *,
    person: str = "male_50th",
    samples: Sequence[Mapping[str, float]],
    store: ResultStore,
    budget: str = "paper",
    seed: int = 0,
    max_configs: int = 2,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool | ProgressCallback = True,
    method: str = "toc_robust",
    pair_start: str = "sides",
) -> SweepReport:
    """Optimize every sample not yet in ``store``; each result is stored as it arrives.

    Args:
        task, env, person: built-in names or files (as :func:`~taskcentric.toc.api.optimize`).
        samples: uncontrollable values per sample, e.g. from :func:`sample_uncontrollable`.
        store: where results go, opened for writing for this very problem
            (:func:`~taskcentric.digest.sweep_problem` of these arguments); another
            problem is refused, saying what differs.
        budget, max_configs, method, pair_start: as for ``optimize``. Each sample's
            optimizer seed is :func:`sample_seed` of ``seed`` and the sample key.
        workers: 1 runs in this process; more runs a local process pool.
        scheduler: ``tcp://HOST:PORT`` of a Dask scheduler to run on instead (needs
            ``distributed``, and taskcentric installed on the workers).
        progress: ``True`` for a progress line on stderr, ``False`` for none, or a
            callback ``(done, note)`` called after each finished sample.

    A sample whose optimization raises is reported in ``failed`` and not stored
    (the next run retries it). Ctrl-C (``KeyboardInterrupt``) cancels the pending
    samples and propagates; everything finished before it stays in the store.
    """
    t0 = time.perf_counter()
    if budget not in BUDGETS:
        raise InvalidInputError("--budget", budget, choices=BUDGETS)
    if max_configs not in (1, 2):
        raise InvalidInputError("--max-configs", max_configs, "1 or 2")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError("--workers", workers, "a number of processes >= 1")
    if scheduler is not None and workers != 1:
        raise InvalidInputError("--workers", workers, "1 with --scheduler (the cluster decides)")
    if scheduler is not None and "://" not in scheduler:
        raise InvalidInputError(
            "--scheduler", scheduler, "a Dask scheduler address tcp://HOST:PORT"
        )
    if method not in METHODS:
        raise InvalidInputError("--method", method, choices=METHODS)
    if not store.writable:
        raise InvalidInputError("store", str(store.path), "a store opened for writing")
    store.check(sweep_problem(task, env, person=person, budget=budget, method=method,
                              max_configs=max_configs, seed=seed, pair_start=pair_start))

    allowed = set(Scene(env, person).parameter_names("uncontrollable"))
    by_key: dict[str, dict[str, float]] = {}
    for i, s in enumerate(samples):
        unknown = set(s) - allowed
        if unknown:
            raise InvalidInputError(
                f"samples[{i}]", sorted(unknown)[0], choices=allowed or ["(none in this room)"]
            )
        by_key.setdefault(sample_key(s), {k: float(v) for k, v in s.items()})
    todo = store.missing(by_key)
    jobs = {
        key: dict(
            task=task,
            env=env,
            person=person,
            budget=budget,
            max_configs=max_configs,
            method=method,
            pair_start=pair_start,
            seed=sample_seed(seed, key),
            uncontrollable=by_key[key],
        )
        for key in todo
    }

    bar = Progress(len(todo), f"sweep {task} in {env}") if progress is True else None
    callback = bar.update if bar is not None else (progress or None)
    computed = 0
    failed: list[SweepFailure] = []
    outcomes = run_jobs(jobs, workers, scheduler)
    try:
        if todo:
            for done, (key, outcome) in enumerate(outcomes, start=1):
                if isinstance(outcome, BaseException):
                    failed.append(SweepFailure(key, f"{type(outcome).__name__}: {outcome}"))
                    note = f"{key} failed"
                else:
                    store.put(key, by_key[key], outcome)
                    computed += 1
                    note = f"score {outcome.get('score', float('nan')):.3f}"
                if callback:
                    callback(done, note)
    finally:
        outcomes.close()  # stops the pool now, also when the callback raised
        if bar is not None:
            bar.close()
    return SweepReport(
        total=len(by_key),
        computed=computed,
        skipped=len(by_key) - len(todo),
        failed=tuple(failed),
        seconds=time.perf_counter() - t0,
        keys=tuple(by_key),
    )


def run_jobs(
    jobs: Mapping[str, dict[str, Any]],
    workers: int,
    scheduler: str | None,
    fn: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
) -> Iterator[tuple[str, dict[str, Any] | BaseException]]:
    """(key, ``fn(job)`` or the exception it raised) in the order the jobs finish:
    in-process (``workers=1``), on local processes, or on a Dask cluster. ``fn`` must
    be importable by name (default: one TOC optimization per job)."""
    fn = fn or _optimize_job
    if scheduler is None and workers == 1:
        for key, job in jobs.items():
            try:
                yield key, fn(job)
            except Exception as e:  # one bad sample must not end the sweep
                yield key, e
        return
    executor, close = _make_executor(workers, scheduler)
    futures: dict[Future, str] = {}
    try:
        futures = {executor.submit(fn, job): key for key, job in jobs.items()}
        for fut in as_completed(futures):
            try:
                yield futures[fut], fut.result()
            except Exception as e:
                yield futures[fut], e
    finally:
        # reached on normal exit, on Ctrl-C and when the caller stops iterating
        for fut in futures:
            fut.cancel()
        close()


def _make_executor(workers: int, scheduler: str | None) -> tuple[Executor, Callable[[], None]]:
    """The executor and how to stop it without waiting for work still running."""
    if scheduler is None:
        # spawn, not fork: MuJoCo and BLAS threads in the parent do not survive a fork;
        # the workers die with this process, also when it is killed (toc.lifeline)
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=die_with_parent, initargs=(os.getpid(),))
        return pool, lambda: pool.shutdown(wait=False, cancel_futures=True)
    try:
        from distributed import Client
    except ImportError:
        raise MissingDependencyError("distributed", "cluster") from None
    try:
        client = Client(scheduler)
    except (OSError, TimeoutError) as e:
        raise InvalidInputError(
            "--scheduler", scheduler, f"a reachable Dask scheduler ({type(e).__name__}: {e})"
        ) from None
    executor = client.get_executor()

    def stop() -> None:
        executor.shutdown(wait=False)  # Dask's executor has no cancel_futures
        client.close()

    return executor, stop


def summarize_scores(results: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Min / median / max score and how many samples chose two configurations."""
    scores = np.array([float(r.get("score", math.nan)) for r in results])
    if scores.size == 0:
        return {"n": 0}
    return {
        "n": int(scores.size),
        "min": float(np.nanmin(scores)),
        "median": float(np.nanmedian(scores)),
        "max": float(np.nanmax(scores)),
        "two_configs": int(sum(len(r.get("configs", [])) >= 2 for r in results)),
    }
