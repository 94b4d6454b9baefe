"""The default method under error (issue 8): success, seconds, seeds, other people.

    python benchmarks/bench_robust.py --json out/bench_robust.json \\
        [--pairs bed:shaving,wheelchair:feeding] [--seeds 0,1,2,3,4] \\
        [--people male_50th,PATH.yaml] [--methods toc_robust,toc] [--budget paper] \\
        [--trials 200] [--workers 2]

Every (person, room, task, seed, method) is optimized on one core (BLAS pinned to
one thread) and its configurations evaluated by Monte Carlo on the exact models,
with the Chapter 2 study's trial seed for the room and task (so figures compare
with the study's) under both error models. The default pairs are the study's 17.
Prints one line per run and, per method, the mean seconds and pooled success.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.toc import EFFORT_NAMES  # noqa: E402


def default_pairs() -> list[tuple[str, str]]:
    from taskcentric.evaluation.study import BED_TASKS, WHEELCHAIR_TASKS

    return [("bed", t) for t in BED_TASKS] + [("wheelchair", t) for t in WHEELCHAIR_TASKS]


def run_one(job: dict) -> dict:
    from taskcentric.evaluation.study import pair_seed
    from taskcentric.toc.api import evaluate, optimize

    t0 = time.perf_counter()
    res = optimize(job["task"], job["env"], person=job["person"], budget=job["budget"],
                   seed=job["seed"], method=job["method"], effort=job["effort"])
    seconds = time.perf_counter() - t0
    mc_seed = pair_seed(0, job["env"], job["task"])
    mc = evaluate(res, trials=job["trials"], seed=mc_seed)
    orig = evaluate(res, trials=job["trials"], seed=mc_seed, error_model="original_code")
    row = {**job, "seconds": seconds, "n_configs": res["n_configs"], "score": res["score"],
           "success": mc.success_rate, "accuracy": mc.accuracy_mean,
           "success_original_code": orig.success_rate,
           "expected_success": (res["validation"] or {}).get("expected_success"),
           "configs": res["configs"], "reason": res["reason"]}
    print(f"{Path(job['person']).stem:>12} {job['env']:<10} {job['task']:<26} seed {job['seed']} "
          f"{job['method']:<10} {seconds:6.1f} s  configs {res['n_configs']}  "
          f"success {100 * mc.success_rate:5.1f} % (original code's model "
          f"{100 * orig.success_rate:5.1f} %)", flush=True)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", help="ROOM:TASK,... (default: the study's 17)")
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--people", default="male_50th")
    ap.add_argument("--methods", default="toc_robust")
    ap.add_argument("--budget", default="paper", choices=("quick", "paper"))
    ap.add_argument("--effort", default=EFFORT_NAMES[0], choices=EFFORT_NAMES)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="write the rows and the summary here")
    a = ap.parse_args(argv)
    pairs = ([tuple(p.split(":", 1)) for p in a.pairs.split(",") if p] if a.pairs
             else default_pairs())
    jobs = [dict(person=person, env=env, task=task, seed=int(seed), method=m, budget=a.budget,
                 trials=a.trials, effort=a.effort)
            for person in a.people.split(",") for env, task in pairs
            for seed in a.seeds.split(",") for m in a.methods.split(",")]
    t0 = time.perf_counter()
    rows: list[dict] = []

    def write(summary: dict | None = None) -> None:
        # after every finished run, so an interrupted benchmark keeps what it measured
        if a.json:
            write_json(a.json, {"version": __version__, "command": " ".join(sys.argv),
                                "wall_seconds": time.perf_counter() - t0,
                                "finished": summary is not None, "summary": summary,
                                "rows": rows}, indent=1)

    if a.workers > 1:
        with ProcessPoolExecutor(a.workers) as ex:
            for row in ex.map(run_one, jobs):
                rows.append(row)
                write()
    else:
        for j in jobs:
            rows.append(run_one(j))
            write()
    summary = {}
    for m in a.methods.split(","):
        rs = [r for r in rows if r["method"] == m]
        summary[m] = {"runs": len(rs), "mean_seconds": float(np.mean([r["seconds"] for r in rs])),
                      "pooled_success": float(np.mean([r["success"] for r in rs])),
                      "pooled_success_original_code":
                          float(np.mean([r["success_original_code"] for r in rs])),
                      "min_success": float(min(r["success"] for r in rs))}
        s = summary[m]
        print(f"{m}: {s['runs']} runs, mean {s['mean_seconds']:.1f} s, pooled success "
              f"{100 * s['pooled_success']:.1f} % (min {100 * s['min_success']:.1f} %), original "
              f"code's model {100 * s['pooled_success_original_code']:.1f} %")
    wall = time.perf_counter() - t0
    print(f"wall {wall:.0f} s on {a.workers} worker(s)")
    write(summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
