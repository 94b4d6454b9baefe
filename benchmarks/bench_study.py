"""Chapter 2 study figures of issue 4: wall time of the study and what each method reached.

    python benchmarks/bench_study.py --json out/bench_study.json            # CI's quick study
    python benchmarks/bench_study.py --from-store docs/chapter2_paper/study.sqlite \\
        --json out/bench_study_paper.json                                   # the paper study

* Quick study (default): ``--budget quick`` on two tasks in the robotic bed
  (wiping the mouth, cleaning arms), every method, 200 Monte Carlo trials, one
  process, in a fresh directory (capability map built, nothing reused): its wall
  time is the "quick study on two tasks in CI <= 5 min" figure.
* ``--from-store``: the figures of a finished study read from its store (pooled
  success per method and under the original code's error model, p-values,
  seconds per method), without recomputing anything.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.evaluation.study import _statistics, run_study  # noqa: E402


def summarize(rows: list[dict], pooled: dict) -> dict:
    per_method = {}
    for m, p in pooled.items():
        per_method[m] = {
            "pairs": p["pairs"], "success_rate": p["success_rate"],
            "success_original_code": p.get("success_original_code"),
            "p_value_vs_toc": p.get("p_value_vs_toc"),
            "p_value_vs_toc_robust": p.get("p_value_vs_toc_robust"),
            "seconds_mean": p["seconds_mean"],
            "seconds_total": float(sum(r["seconds"] for r in rows if r["method"] == m)),
        }
    pairs = {f"{r['env']}|{r['task']}|{r['method']}": r["success_rate"] for r in rows}
    return {"methods": per_method, "pairs": pairs}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="wiping_mouth,cleaning_arms")
    ap.add_argument("--env", default="bed")
    ap.add_argument("--budget", default="quick", choices=("quick", "paper"))
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--from-store", help="read a finished study's store instead of running")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    if args.from_store:
        from taskcentric.toc.store import ResultStore

        # legacy_ok: the committed paper study's store predates problem digests
        store = ResultStore(args.from_store, legacy_ok=True)
        rows = [s.result for _, s in store.items() if "method" in s.result
                and s.result["env"] != "bed_no_wall"]
        out = {"source": args.from_store, **summarize(rows, _statistics(rows))}
    else:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_study(tmp, envs=(args.env,), tasks=args.tasks.split(","),
                            budget=args.budget, trials=args.trials, seed=0)
            wall = time.perf_counter() - t0
        out = {"wall_seconds": wall, "budget": args.budget, "tasks": args.tasks,
               "env": args.env, "trials": args.trials, **summarize(res.rows, res.pooled)}
        print(f"quick study, {args.tasks} in {args.env}: {wall:.0f} s wall")
    for m, p in out["methods"].items():
        orig = p["success_original_code"]
        print(f"{m:<26} success {100 * p['success_rate']:5.1f} %"
              + ("" if orig is None else f"  (original code's error model {100 * orig:5.1f} %)")
              + f"  {p['seconds_mean']:7.1f} s per pair")
    out.update({"version": __version__, "python": sys.version.split()[0]})
    if args.json:
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
