"""TOC figures of issue 3: optimize time per budget, Monte Carlo quality, online query time.

    python benchmarks/bench_toc.py --json out/bench_toc.json [--trials 200]

* ``paper`` budget, one task on one core (BLAS threads pinned to 1): wiping the
  mouth and shaving in the robotic bed (wall behind it), two configurations
  allowed, seeds 0, 1, 2 (the search's outcome depends on the seed: the
  objective has many near-equal optima of very different robustness); each
  result evaluated by 200 Monte Carlo trials (error model of dissertation
  §2.4.2, exact test models).
* ``quick`` budget: the same two tasks.
* ``--method``: ``toc`` (the dissertation's objective, issue 3's figures) or
  ``toc_robust`` (the default method since issue 8).

The online query's time is measured by ``benchmarks/bench_query.py``.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.toc.api import evaluate, optimize  # noqa: E402


def run_task(task: str, env: str, budget: str, trials: int, seed: int, method: str) -> dict:
    t0 = time.perf_counter()
    result = optimize(task, env, budget=budget, seed=seed, max_configs=2, method=method)
    seconds = time.perf_counter() - t0
    mc = evaluate(result, trials=trials, seed=seed)
    row = {"task": task, "env": env, "budget": budget, "method": method, "seconds": seconds,
           "evaluations": result["evaluations"], "score": result["score"],
           "reachability": result["reachability"], "n_configs": result["n_configs"],
           "reason": result["reason"], **mc.summary(), "configs": result["configs"]}
    print(f"{task:>14} {env:<12} {budget:<6} {seconds:6.1f} s  {result['evaluations']:6d} evals  "
          f"score {result['score']:.4f}  configs {result['n_configs']}  "
          f"MC success {100 * mc.success_rate:5.1f} %  accuracy {100 * mc.accuracy_mean:5.1f} %",
          flush=True)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="wiping_mouth,shaving")
    ap.add_argument("--env", default="bed")
    ap.add_argument("--budgets", default="paper,quick")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", default="0,1,2", help="paper-budget runs repeated per seed")
    ap.add_argument("--method", default="toc", choices=("toc", "toc_robust"))
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    rows = []
    for b in args.budgets.split(","):
        seeds = [int(x) for x in args.seeds.split(",")] if b == "paper" else [args.seed]
        for t in args.tasks.split(","):
            rows += [run_task(t, args.env, b, args.trials, sd, args.method) for sd in seeds]
    out = {"runs": rows, "version": __version__, "seed": args.seed,
           "python": sys.version.split()[0]}
    if args.json:
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
