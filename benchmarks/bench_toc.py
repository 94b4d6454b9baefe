"""TOC figures of issue 3: optimize time per budget, Monte Carlo quality, online query time.

    python benchmarks/bench_toc.py --json out/bench_toc.json [--trials 200]

* ``paper`` budget, one task on one core (BLAS threads pinned to 1): wiping the
  mouth and shaving in the robotic bed (wall behind it), two configurations
  allowed, seeds 0, 1, 2 (the search's outcome depends on the seed: the
  objective has many near-equal optima of very different robustness); each
  result evaluated by 200 Monte Carlo trials (error model of dissertation
  §2.4.2, exact test models).
* ``quick`` budget: the same two tasks.
* online query: a 1-NN lookup built by the offline sweep (quick budget, 3 x 3
  samples of the person's position on the bed) queried 2000 times at random
  positions; median and 99th percentile [ms].
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from taskcentric import __version__  # noqa: E402
from taskcentric.toc.api import evaluate, optimize  # noqa: E402


def run_task(task: str, env: str, budget: str, trials: int, seed: int) -> dict:
    t0 = time.perf_counter()
    result = optimize(task, env, budget=budget, seed=seed, max_configs=2)
    seconds = time.perf_counter() - t0
    mc = evaluate(result, trials=trials, seed=seed)
    row = {"task": task, "env": env, "budget": budget, "seconds": seconds,
           "evaluations": result["evaluations"], "score": result["score"],
           "reachability": result["reachability"], "n_configs": result["n_configs"],
           "reason": result["reason"], **mc.summary(), "configs": result["configs"]}
    print(f"{task:>14} {env:<12} {budget:<6} {seconds:6.1f} s  {result['evaluations']:6d} evals  "
          f"score {result['score']:.4f}  configs {result['n_configs']}  "
          f"MC success {100 * mc.success_rate:5.1f} %  accuracy {100 * mc.accuracy_mean:5.1f} %",
          flush=True)
    return row


def query_timing(n_queries: int, seed: int) -> dict:
    from taskcentric.models.scene import Scene
    from taskcentric.toc.lookup import ConfigLookup
    from taskcentric.toc.store import ResultStore
    from taskcentric.toc.sweep import run_sweep, sample_uncontrollable

    with tempfile.TemporaryDirectory() as tmp:
        scene = Scene("bed")
        samples = sample_uncontrollable(scene, 9, seed)
        store = ResultStore(Path(tmp) / "sweep.sqlite", task="wiping_mouth", env="bed",
                            person="male_50th", budget="quick", seed=seed)
        t0 = time.perf_counter()
        run_sweep("wiping_mouth", "bed", person="male_50th", samples=samples, store=store,
                  budget="quick", seed=seed, max_configs=1, progress=False)
        build_s = time.perf_counter() - t0
        lookup = ConfigLookup.from_store(store)
        path = Path(tmp) / "lookup.json"
        lookup.save(path)
        lookup = ConfigLookup.load(path)
        rng = np.random.default_rng(seed)
        X = rng.uniform([-0.15, -0.15], [0.15, 0.15], (n_queries, 2))
        times = []
        for x in X:
            t = time.perf_counter()
            lookup.predict(x[None])
            times.append((time.perf_counter() - t) * 1e3)
    return {"query_ms_median": float(np.median(times)), "query_ms_p99": float(np.percentile(
        times, 99)), "queries": n_queries, "sweep_samples": len(samples),
        "sweep_seconds": build_s}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="wiping_mouth,shaving")
    ap.add_argument("--env", default="bed")
    ap.add_argument("--budgets", default="paper,quick")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", default="0,1,2", help="paper-budget runs repeated per seed")
    ap.add_argument("--no-query", action="store_true")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    rows = []
    for b in args.budgets.split(","):
        seeds = [int(x) for x in args.seeds.split(",")] if b == "paper" else [args.seed]
        for t in args.tasks.split(","):
            rows += [run_task(t, args.env, b, args.trials, sd) for sd in seeds]
    out = {"runs": rows, "version": __version__, "seed": args.seed,
           "python": sys.version.split()[0]}
    if not args.no_query:
        out["query"] = query_timing(2000, args.seed)
        print(f"query: median {out['query']['query_ms_median']:.3f} ms, "
              f"p99 {out['query']['query_ms_p99']:.3f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
