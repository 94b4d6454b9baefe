"""Plan time of the bedside planner (issue 9): Fast Downward on the adl domain, per task.

    python benchmarks/bench_planning.py --json docs/benchmarks/planning.json [--repeats 7]

For each task of the original's task menu (``planning.MENU_TASKS``), on the Autobed,
from two states:

* ``init``: the original problem's init, ``(too-close autobed)``: the full 11-step plan;
* ``mid``: the state after ``configure_model_robot`` of that plan (what a replan after
  a failed ``move_robot`` starts from): 4 steps left;

it reports the median, min and max wall time [ms] of ``planning.plan`` (problem
generation, Unified Planning writing PDDL, Fast Downward's translator and search as
subprocesses, reading the plan back), of ``planning.validate``, and, as a reference
measured in the same run, a breadth-first search in Python over the same ground
actions (``planning.apply``/``holds``), which proves the plan length minimal. Also the
one-off cost of importing Unified Planning and reading the domain.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402
from importlib.metadata import version  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.bedside import planning as P  # noqa: E402


def _times_ms(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(1e3 * (time.perf_counter() - t0))
    return out


def _bfs_length(domain: P.Domain, state: P.State, task: str, model: str) -> int:
    """Shortest plan length by breadth-first search over the actions of this goal."""
    actions = [g for g in domain.ground_actions() if set(g.args) <= {task, model}]
    goal = ("task-completed", task, model)
    seen, frontier, depth = {state}, [state], 0
    while frontier:
        if any(goal in s for s in frontier):
            return depth
        nxt = []
        for s in frontier:
            for a in actions:
                if P.holds(a.pre, s) and (s2 := P.apply(a, s)) not in seen:
                    seen.add(s2)
                    nxt.append(s2)
        frontier, depth = nxt, depth + 1
    return -1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    domain = P.default_domain()  # imports Unified Planning, reads the domain
    load_s = time.perf_counter() - t0
    P.plan(P.INITIAL_STATE, "feeding", "autobed")  # warm the engine (first fork, caches)

    rows = []
    for task in P.MENU_TASKS.values():
        full = P.plan(P.INITIAL_STATE, task, "autobed")
        mid = P.INITIAL_STATE
        for a in full.actions[: full.names.index("configure_model_robot") + 1]:
            mid = P.apply(a, mid)
        for label, state in (("init", P.INITIAL_STATE), ("mid", mid)):
            p = P.plan(state, task, "autobed")
            n = args.repeats
            plan_ms = _times_ms(partial(P.plan, state, task, "autobed"), n)
            val_ms = _times_ms(partial(P.validate, p, state, task, "autobed"), n)
            bfs_ms = _times_ms(partial(_bfs_length, domain, state, task, "autobed"), n)
            rows.append({
                "task": task, "state": label, "steps": len(p),
                "shortest": _bfs_length(domain, state, task, "autobed"),
                "plan_ms": statistics.median(plan_ms), "plan_min_ms": min(plan_ms),
                "plan_max_ms": max(plan_ms), "validate_ms": statistics.median(val_ms),
                "bfs_ms": statistics.median(bfs_ms),
            })  # fmt: skip

    w = max(len(r["task"]) for r in rows)
    print(f"domain load (import Unified Planning + parse): {load_s:.2f} s")
    print(
        f"{'task':<{w}}  state  steps  plan [ms]: median (min-max)  validate  BFS ref  "
        f"[median of {args.repeats}]"
    )
    for r in rows:
        print(
            f"{r['task']:<{w}}  {r['state']:<5}  {r['steps']:>2}/{r['shortest']:<2}  "
            f"{r['plan_ms']:8.1f} ({r['plan_min_ms']:.1f}-{r['plan_max_ms']:.1f})"
            f"       {r['validate_ms']:6.2f}  {r['bfs_ms']:7.2f}"
        )
    summary = {}
    for label in ("init", "mid"):
        sel = [r for r in rows if r["state"] == label]
        summary[label] = {
            "plan_ms_median": statistics.median(r["plan_ms"] for r in sel),
            "plan_ms_max": max(r["plan_max_ms"] for r in sel),
            "validate_ms_median": statistics.median(r["validate_ms"] for r in sel),
            "bfs_ms_median": statistics.median(r["bfs_ms"] for r in sel),
            "all_minimal": all(r["steps"] == r["shortest"] for r in sel),
        }
        s = summary[label]
        print(
            f"{label}: plan {s['plan_ms_median']:.1f} ms median over tasks (max "
            f"{s['plan_ms_max']:.1f}), validate {s['validate_ms_median']:.2f} ms, "
            f"BFS reference {s['bfs_ms_median']:.2f} ms "
            f"(Fast Downward / BFS = {s['plan_ms_median'] / s['bfs_ms_median']:.0f}x); "
            f"plans minimal: {s['all_minimal']}"
        )
    if args.json:
        out = {
            "version": __version__,
            "unified_planning": version("unified-planning"),
            "up_fast_downward": version("up-fast-downward"),
            "engine": P.DEFAULT_ENGINE, "python": platform.python_version(),
            "machine": platform.machine(), "repeats": args.repeats,
            "domain_load_s": load_s, "summary": summary, "rows": rows,
            "command": "python benchmarks/bench_planning.py " + " ".join(argv or sys.argv[1:]),
        }  # fmt: skip
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
