"""One-call entry points of TOC: optimize a task in a room, evaluate a result.

These are what the CLI, the offline sweep (one call per sample of the
uncontrollable parameters, possibly on another machine) and the benchmarks use.
Everything in and out is plain data (names, paths, numbers, dicts), so a call
can be shipped to a worker process or a Dask cluster.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from typing import Any

from taskcentric import __version__
from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task
from taskcentric.toc import ROBUST_SAMPLES, TOC_METHODS
from taskcentric.toc.montecarlo import ERROR_MODELS, MonteCarloResult, monte_carlo
from taskcentric.toc.result import config_bounds, config_to_json, parse_configs
from taskcentric.toc.robust import EFFORTS, RobustToc, check_samples
from taskcentric.toc.scoring import TocScorer
from taskcentric.toc.search import SearchSettings, TocSearch

BUDGETS = ("quick", "paper")
METHODS = TOC_METHODS  # the default first


def make_scene(env: str, person: str = "male_50th", *, variant: str = "optimization") -> Scene:
    return Scene(env, person, variant=variant)  # type: ignore[arg-type]


def optimize(
    task: str,
    env: str = "bed",
    *,
    person: str = "male_50th",
    budget: str = "paper",
    seed: int = 0,
    max_configs: int = 2,
    arm: str | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    uncontrollable: Mapping[str, float] | None = None,
    progress: Callable[[int, str], None] | None = None,
    scene: Scene | None = None,
    objective: str = "toc",
    capability_map=None,
    target: float | None = None,
    method: str = "toc_robust",
    robust_samples: int = ROBUST_SAMPLES,
    exact_scene: Scene | None = None,
    error_model: str = "dissertation",
    effort: str = "standard",
    pair_start: str = "sides",
) -> dict[str, Any]:
    """Choose configurations for ``task`` in room ``env``; returns the result dict.

    ``method`` ``toc_robust`` (the default, :mod:`taskcentric.toc.robust`) chooses
    among TOC's candidates and refines them for success under ``error_model`` on
    the exact models (``exact_scene``, built when not given), with
    ``robust_samples`` draws and ``effort`` (:data:`~taskcentric.toc.robust.EFFORTS`);
    ``toc`` is the dissertation's objective alone. ``pair_start`` how the search
    starts its pair of configurations (:class:`~taskcentric.toc.search.TocSearch`).

    ``objective``/``capability_map``/``target`` select a baseline's objective (see
    :class:`~taskcentric.toc.scoring.TocScorer`) and an early-stop score.

    ``task``/``env``/``person`` are built-in names or file paths. ``bounds`` narrow
    parameters (user constraints, on top of the task's own, e.g. feeding's head
    rest >= 55 deg). ``uncontrollable`` sets where the person is (default: nominal).
    """
    if budget not in BUDGETS:
        raise InvalidInputError("--budget", budget, choices=BUDGETS)
    if method not in METHODS:
        raise InvalidInputError("--method", method, choices=METHODS)
    if error_model not in ERROR_MODELS:
        raise InvalidInputError("--error-model", error_model, choices=ERROR_MODELS)
    if effort not in EFFORTS:
        raise InvalidInputError("--effort", effort, choices=EFFORTS)
    robust = method == "toc_robust" and objective == "toc"
    if robust:
        check_samples(robust_samples)  # before the search, not after it
    t0 = time.perf_counter()
    spec = load_task(task)
    scene = scene or make_scene(env, person)
    all_bounds = {k: v["bounds"] for k, v in spec.constraints.items()}
    for k, v in (bounds or {}).items():
        if k in all_bounds:
            lo, hi = all_bounds[k]
            all_bounds[k] = (max(lo, v[0]), min(hi, v[1]))
        else:
            all_bounds[k] = (float(v[0]), float(v[1]))
    controllable = set(scene.parameter_names("controllable"))
    for k in list(all_bounds):
        if k not in controllable:
            if k in spec.constraints:  # a task constraint on a DoF this room does not move
                del all_bounds[k]
            else:
                raise InvalidInputError("bound on", k, choices=controllable)
    kw = dict(uncontrollable=uncontrollable, arm=arm, objective=objective,
              capability_map=capability_map)
    scorer = TocScorer(scene, spec, **kw)
    settings = dataclasses.replace(SearchSettings.for_budget(budget), target=target)
    search = TocSearch(scorer, bounds=all_bounds, settings=settings, seed=seed, progress=progress,
                       pair_start=pair_start)
    res = search.search(max_configs)
    validation = None
    if robust:
        exact = exact_scene or make_scene(env, person, variant="exact")
        rob = RobustToc(search, exact, spec, samples=robust_samples, max_configs=max_configs,
                        error_model=error_model, nominal=uncontrollable, arm=scorer.arm,
                        chains=EFFORTS[effort], progress=progress)
        res, validation = rob.run(res)
    return {
        "task": spec.name,
        "env": scene.room.name,
        "configs": [config_to_json(c) for c in res.configs],
        "score": res.score.score,
        "reachability": res.score.reachability,
        "manipulability": res.score.manipulability,
        "evaluations": res.evaluations,
        "seconds": time.perf_counter() - t0,
        "seed": seed,
        "version": __version__,
        "budget": budget,
        "objective": objective,
        "method": method if objective == "toc" else objective,
        "robust_samples": robust_samples if robust else 0,
        "error_model": error_model if robust else None,
        "effort": effort if robust else None,
        # the models score, reachability and per_config are measured on
        "score_model": "exact" if robust else "optimization",
        "validation": validation,
        "n_configs": len(res.configs),
        "reason": res.reason,
        "arm": scorer.arm,
        "task_source": task,
        "env_source": env,
        "person": person,
        "uncontrollable": dict(scorer.uncontrollable),
        "bounds": {k: list(v) for k, v in all_bounds.items()},
        "runs": [
            {"label": r.label, "n_configs": r.n_configs, "score": r.score,
             "reachability": r.reachability, "manipulability": r.manipulability,
             "iterations": r.iterations, "evaluations": r.evaluations, "stop": r.stop}
            for r in res.runs
        ],
        "per_config": [
            {"reached": [bool(v) for v in pc.reached], "jlwki": [float(v) for v in pc.manip],
             "status": pc.status}
            for pc in res.score.per_config
        ],
    }


def _result_inputs(result: Mapping[str, Any], scene: Scene | None, source: str | None):
    """The task and exact scene a result names, each checked against the name it records;
    a problem names the result file and its field."""
    from taskcentric.errors import TaskcentricError

    def named(field: str, value: object, e: Exception) -> InvalidInputError:
        why = str(e).split(": ", 1)[-1] if source and str(e).startswith(source) else str(e)
        return InvalidInputError(field, value, f"a task, room or person taskcentric can load "
                                 f"({why})", source=source)

    task_src = result.get("task_source") or result["task"]
    try:
        spec = load_task(task_src)
    except TaskcentricError as e:
        raise named("task_source" if result.get("task_source") else "task", task_src, e) from None
    if spec.name != result["task"]:
        raise InvalidInputError("task", result["task"], f"{spec.name!r}, the name of the task "
                                f"in task_source ({task_src})", source=source)
    env_src = result.get("env_source") or result["env"]
    person = result.get("person") or "male_50th"
    if scene is None:
        try:
            scene = make_scene(env_src, person, variant="exact")
        except TaskcentricError as e:
            raise named("env_source/person", f"{env_src}, {person}", e) from None
    if scene.room.name != result["env"]:
        raise InvalidInputError("env", result["env"], f"{scene.room.name!r}, the name of the "
                                f"room in env_source ({env_src})", source=source)
    return spec, scene


def evaluate(
    result: Mapping[str, Any],
    *,
    trials: int = 200,
    seed: int = 0,
    progress: Callable[[int], None] | None = None,
    scene: Scene | None = None,
    error_model: str = "dissertation",
) -> MonteCarloResult:
    """Monte Carlo success of a result dict's configurations (exact test models) under
    one of :data:`~taskcentric.toc.montecarlo.ERROR_MODELS`.

    Every configuration must be finite and within the room's bounds (base x, y,
    theta, torso, furniture): otherwise an ``InvalidInputError`` names the field
    (``configs[0].torso``), the value and the valid range. A configuration
    outside them would be scored as if the robot could take it.
    """
    if error_model not in ERROR_MODELS:
        raise InvalidInputError("--error-model", error_model, choices=ERROR_MODELS)
    source = result.get("__source__")
    spec, scene = _result_inputs(result, scene, source)
    configs = parse_configs(result.get("configs"), config_bounds(scene), source=source)
    return monte_carlo(scene, spec, configs, trials=trials, seed=seed,
                       nominal=result.get("uncontrollable") or None, progress=progress,
                       **ERROR_MODELS[error_model])
