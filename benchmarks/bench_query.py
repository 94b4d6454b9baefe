"""The online query (issue 8): time of one 1-NN lookup of a built sweep, in-process.

    python benchmarks/bench_query.py --json out/bench_query.json [--queries 1000]

Builds a lookup the way ``taskcentric toc build`` does (an offline sweep of
wiping the mouth in the bed over 3 x 3 person positions, quick budget, the
dissertation's TOC so the build takes seconds: the query does not depend on
what the samples hold), saves and reloads it, then times ``predict`` on one
query row at a time at random positions inside the swept region, one core
(BLAS pinned to one thread). Also times lookups fitted on larger synthetic
sample sets (same code path) to show how the query scales. Reports the median
and the 99th percentile [ms]; the target is p99 <= 0.5 ms.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import gc  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402


def time_queries(lookup, n: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    lo, hi = lookup.X_.min(axis=0), lookup.X_.max(axis=0)
    Q = rng.uniform(lo, hi, (n, lookup.X_.shape[1]))
    for q in Q[:50]:  # warm-up
        lookup.predict(q[None])
    times = np.empty(n)
    gc.disable()
    try:
        for i, q in enumerate(Q):
            t = time.perf_counter()
            lookup.predict(q[None])
            times[i] = (time.perf_counter() - t) * 1e3
    finally:
        gc.enable()
    return {"queries": n, "median_ms": float(np.median(times)),
            "p99_ms": float(np.percentile(times, 99)), "max_ms": float(times.max())}


def main(argv: list[str] | None = None) -> int:
    from taskcentric.models.scene import Scene
    from taskcentric.toc.lookup import ConfigLookup
    from taskcentric.toc.store import ResultStore
    from taskcentric.toc.sweep import run_sweep, sample_uncontrollable

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    out: dict = {"version": __version__, "command": " ".join(sys.argv)}
    with tempfile.TemporaryDirectory() as tmp:
        samples = sample_uncontrollable(Scene("bed"), 9, a.seed)
        with ResultStore(Path(tmp) / "sweep.sqlite", task="wiping_mouth", env="bed",
                         person="male_50th", budget="quick", seed=a.seed, method="toc",
                         max_configs=1) as store:
            run_sweep("wiping_mouth", "bed", samples=samples, store=store, budget="quick",
                      seed=a.seed, max_configs=1, method="toc", progress=False)
            lookup = ConfigLookup.from_store(store)
        lookup.save(Path(tmp) / "lookup.json")
        lookup = ConfigLookup.load(Path(tmp) / "lookup.json")
    out["built"] = {"samples": len(lookup.results_), **time_queries(lookup, a.queries, a.seed)}
    r = out["built"]
    print(f"lookup of {r['samples']} samples from a sweep: median {r['median_ms']:.4f} ms, "
          f"p99 {r['p99_ms']:.4f} ms over {r['queries']} queries")
    rng = np.random.default_rng(a.seed)
    out["synthetic"] = []
    for n in (100, 1000, 10000):
        X = rng.uniform(-0.15, 0.15, (n, 2))
        fake = ConfigLookup().fit(X, [lookup.results_[i % len(lookup.results_)]
                                      for i in range(n)], feature_names=lookup.feature_names_)
        r = {"samples": n, **time_queries(fake, a.queries, a.seed)}
        out["synthetic"].append(r)
        print(f"lookup of {n} synthetic samples: median {r['median_ms']:.4f} ms, "
              f"p99 {r['p99_ms']:.4f} ms")
    if a.json:
        write_json(a.json, out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
