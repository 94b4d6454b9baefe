"""``taskcentric toc build`` (offline sweep + lookup) and ``toc query`` (online lookup).

The main CLI registers these on its ``toc`` sub-command::

    toc build --task wiping_mouth --env bed --samples 9 --store wm.sqlite --out wm.json
    toc query --lookup wm.json --person-x 0.05 --person-y -0.02 --json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

from taskcentric import cli_args as ca
from taskcentric.errors import InvalidInputError
from taskcentric.toc import TOC_METHODS

# query flag -> (lookup feature, conversion to the feature's unit)
QUERY_FEATURES = {
    "person/offset_x": ("person_x", "--person-x", 1.0),
    "person/offset_y": ("person_y", "--person-y", 1.0),
    "person/yaw": ("person_yaw_deg", "--person-yaw-deg", math.pi / 180.0),
}
# The least a query may lie outside the sampled range along a feature [m, rad]:
# the largest standard deviation of the built-in rooms' person-position estimates
# (5 cm for offsets, 5 deg for the yaw); a query that close to a sample is within
# the noise of the estimate it was made from. See query_tolerance.
QUERY_SLACK = {"person/offset_x": 0.05, "person/offset_y": 0.05, "person/yaw": math.radians(5)}


def add_build_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``build`` to the ``toc`` sub-command's subparsers."""
    b = subparsers.add_parser(
        "build",
        help="optimize over samples of where the person is, and fit the online lookup",
        description="Run one TOC optimization per sample of the uncontrollable parameters "
        "(resumable: finished samples are kept in --store) and write the nearest-sample lookup.",
    )
    task = b.add_mutually_exclusive_group(required=True)
    task.add_argument("--task", type=ca.path_arg, help="task name (see 'taskcentric tasks list')")
    task.add_argument("--task-file", type=ca.path_arg, help="a task file instead of --task")
    b.add_argument("--env", default="bed", type=ca.path_arg,
                   help="room name or file (bed, bed_no_wall, wheelchair)")
    who = b.add_mutually_exclusive_group()
    who.add_argument("--person", default="male_50th", type=ca.path_arg, help="person name")
    who.add_argument("--person-file", type=ca.path_arg, help="a person file instead of --person")
    b.add_argument(
        "--samples",
        type=ca.samples_arg,
        required=True,
        help="number of samples, 1..100000 (9, 25, ... give a regular grid in a bed)",
    )
    b.add_argument("--store", required=True, type=ca.path_arg,
                   help="SQLite file of finished samples (resumable)")
    b.add_argument("--budget", choices=("quick", "paper"), default="paper")
    b.add_argument("--max-configs", type=ca.max_configs_arg, default=2, help="1 or 2")
    b.add_argument("--seed", type=ca.seed_arg, default=0,
                   help=f"random seed, a whole number in [0, {ca.SEED_MAX}] (default 0)")
    b.add_argument("--method", choices=TOC_METHODS, default=TOC_METHODS[0],
                   help="toc_robust (default): each sample's configurations chosen for success "
                        "under the room's error model; toc: the dissertation's objective")
    where = b.add_mutually_exclusive_group()
    where.add_argument("--workers", type=ca.workers_arg, default=1,
                       help="local processes, 1..256 (default 1)")
    where.add_argument("--scheduler", type=ca.path_arg,
                       help="Dask scheduler tcp://HOST:PORT ([cluster] extra)")
    b.add_argument("--out", required=True, type=ca.path_arg, help="lookup file to write (JSON)")
    b.set_defaults(func=cmd_build)
    return b


def add_query_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``query`` to the ``toc`` sub-command's subparsers."""
    q = subparsers.add_parser(
        "query",
        help="configurations for an observed person position, from a built lookup",
    )
    q.add_argument("--lookup", required=True, type=ca.path_arg,
                   help="lookup file written by 'toc build'")
    q.add_argument("--person-x", type=ca.finite_arg, required=True, help="person offset x [m]")
    q.add_argument("--person-y", type=ca.finite_arg, required=True, help="person offset y [m]")
    q.add_argument(
        "--person-yaw-deg", type=ca.finite_arg,
        help="person yaw [deg] (wheelchair lookups; default 0)"
    )
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_query)
    return q


# ---------------------------------------------------------------------------- handlers


def cmd_build(args: argparse.Namespace) -> int:
    from taskcentric.models.scene import Scene
    from taskcentric.toc.lookup import ConfigLookup
    from taskcentric.toc.store import ResultStore
    from taskcentric.toc.sweep import run_sweep, sample_uncontrollable, summarize_scores

    task = args.task_file or args.task
    if not task:
        raise InvalidInputError("--task", None, "a task name, or --task-file FILE")
    person = args.person_file or args.person
    _check_build_paths(args)
    from taskcentric.errors import TaskcentricError
    from taskcentric.tasks import load_task

    try:
        load_task(task)  # an unknown task or a bad task file, before the sweep
    except TaskcentricError as e:
        raise ca.relabel(e, {"--task": args.task}) from None
    scene = Scene(args.env, person)
    samples = sample_uncontrollable(scene, args.samples, args.seed)
    from taskcentric.digest import sweep_problem

    # the store is bound to the digest of everything that decides its samples; a second
    # build on it waits for the first (it then finds the samples that one finished)
    problem = sweep_problem(task, args.env, person=person, budget=args.budget,
                            method=args.method, max_configs=args.max_configs, seed=args.seed)
    with ResultStore(args.store, problem) as store:
        try:
            report = run_sweep(
                task,
                args.env,
                person=person,
                samples=samples,
                store=store,
                budget=args.budget,
                seed=args.seed,
                max_configs=args.max_configs,
                method=args.method,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=True,
            )
        except KeyboardInterrupt:
            print(
                f"taskcentric: interrupted; {len(store)} finished samples are kept in "
                f"{args.store}; rerun the same command to resume",
                file=sys.stderr,
            )
            return 130
        if report.failed and not any(k in store for k in report.keys):
            f0 = report.failed[0]
            print(
                f"taskcentric: all {len(report.failed)} samples failed; first ({f0.key}): "
                f"{f0.message}",
                file=sys.stderr,
            )
            return 1
        lookup = ConfigLookup.from_store(store, keys=report.keys)
    lookup.save(args.out)
    stats = summarize_scores(lookup.results_)
    names = ", ".join(lookup.feature_names_) or "no uncontrollable parameters"
    text = (
        f"Built a nearest-sample lookup for {task} in {args.env} ({person}, {args.budget} budget, "
        f"seed {args.seed}) over {stats['n']} of {report.total} samples of {names}: "
        f"{report.computed} optimized now in {report.seconds:.1f} s, {report.skipped} already in "
        f"{args.store}, {len(report.failed)} failed. Scores {stats['min']:.3f} to "
        f"{stats['max']:.3f} (median {stats['median']:.3f}); {stats['two_configs']} samples "
        f"chose two configurations. Wrote {args.out}."
    )
    if report.failed:
        f0 = report.failed[0]
        text += (
            f" First failure ({f0.key}): {f0.message}. Rerun the same command to retry "
            "the failed samples."
        )
    print(text)
    return 1 if report.failed else 0


def _check_build_paths(args: argparse.Namespace) -> None:
    """``--out`` (the lookup) and ``--store`` are writable files, and not the same one."""
    import os

    from taskcentric.errors import OutputError

    out = ca.file_path(args.out, "--out", "lookup file (JSON)")
    store = ca.file_path(args.store, "--store", "SQLite file")
    if out.resolve() == store.resolve():
        raise InvalidInputError("--out", args.out, "a file other than --store (the lookup would "
                                "overwrite the store of finished samples)")
    for p in (out, store):
        if (p.exists() and not os.access(p, os.W_OK)) or not os.access(p.parent, os.W_OK | os.X_OK):
            raise OutputError(str(p), "no permission to write there")


def query_tolerance(X, name: str) -> tuple[float, float, float]:
    """``(lo, hi, tol)`` of one lookup feature: the sampled range and how far outside
    it a query is still answered [m, rad].

    ``tol`` is the largest of half the widest gap between neighbouring sampled
    values (a query that far outside is no farther from its nearest sample along
    this axis than a query between two samples can be), 10 % of the sampled span,
    and :data:`QUERY_SLACK` (the estimate's own noise).
    """
    import numpy as np

    v = np.unique(np.asarray(X, dtype=float))
    lo, hi = float(v[0]), float(v[-1])
    gap = float(np.max(np.diff(v))) if v.size > 1 else 0.0
    return lo, hi, max(0.5 * gap, 0.1 * (hi - lo), QUERY_SLACK.get(name, 0.0))


def cmd_query(args: argparse.Namespace) -> int:
    import numpy as np

    from taskcentric.toc.lookup import ConfigLookup

    lookup = ConfigLookup.load(args.lookup)
    given = vars(args)
    row = []
    for name in lookup.feature_names_:
        if name not in QUERY_FEATURES:
            raise InvalidInputError(
                "lookup feature",
                name,
                f"one this command can set ({', '.join(QUERY_FEATURES)})",
                source=args.lookup,
            )
        attr, _, scale = QUERY_FEATURES[name]
        value = given.get(attr)
        row.append(0.0 if value is None else float(value) * scale)
    for name, (attr, flag, _) in QUERY_FEATURES.items():
        if given.get(attr) is not None and name not in lookup.feature_names_:
            raise InvalidInputError(
                flag,
                given[attr],
                f"no {flag} for this lookup (its features: {', '.join(lookup.feature_names_)})",
                source=args.lookup,
            )
    X = np.array([row])
    for j, name in enumerate(lookup.feature_names_):
        attr, flag, scale = QUERY_FEATURES[name]
        lo, hi, tol = query_tolerance(lookup.X_[:, j], name)
        v = float(X[0, j])
        if not np.isfinite(v) or not lo - tol <= v <= hi + tol:
            unit, k = ("deg", 1 / scale) if scale != 1.0 else ("m", 1.0)
            raise InvalidInputError(
                flag, given.get(attr) if given.get(attr) is not None else 0.0,
                f"a value within the range {args.lookup} was sampled over, "
                f"[{lo * k:.4g}, {hi * k:.4g}] {unit}, or at most {tol * k:.3g} {unit} outside "
                "it; build a lookup over a wider range for this person",
            )
    t0 = time.perf_counter()
    result = lookup.predict(X)[0]
    query_ms = (time.perf_counter() - t0) * 1e3
    i = int(lookup.predict_index(X)[0])
    distance = float(np.linalg.norm(lookup.X_[i] - X[0]))
    out = {
        "configs": result.get("configs", []),
        "score": result.get("score"),
        "reachability": result.get("reachability"),
        "sample": dict(zip(lookup.feature_names_, (float(v) for v in lookup.X_[i]))),
        "distance": distance,
        "query_ms": query_ms,
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"nearest sample {out['sample']} (distance {distance:.4f}), looked up in {query_ms:.3f} ms"
    )
    print(f"score {out['score']:.3f}, reachability {out['reachability']:.3f}")
    for j, c in enumerate(out["configs"]):
        b = c["base"]
        line = (
            f"config {j + 1}: base x {b['x']:.3f} m, y {b['y']:.3f} m, "
            f"theta {math.degrees(b['theta']):.1f} deg, torso {c['torso']:.3f} m"
        )
        if c.get("bed"):
            line += (
                f", bed height {c['bed']['height']:.3f} m, head rest "
                f"{c['bed']['head_rest_deg']:.1f} deg"
            )
        print(line)
    return 0
