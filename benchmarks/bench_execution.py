"""A plan's execution in cloth simulation: seconds per trial and a 20-trial run at 5 deg.

    python benchmarks/bench_execution.py [--json docs/benchmarks/execution.json]
        [--plans whole_arm,two_subtask] [--trials 20] [--arm-motion-deg 5] [--workers 2]

The plans are written by hand (:func:`taskcentric.dressing.execution.hand_made_plan`,
participant ``male_50th``, right arm): ``whole_arm`` at the arm angles (90, 50, 0, 30)
and ``two_subtask`` (forearm at (90, 50, 0, 30), then upper arm at (80, 60, 0, 40)),
the policy's waypoints every 5 cm. Part 1 times one nominal trial (no arm motion) of
each on one core (BLAS pinned to one thread): wall and thread CPU seconds, simulated
seconds. Part 2 runs ``--trials`` trials with involuntary arm motion of
``--arm-motion-deg`` on ``--workers`` processes and reports success_rate, max_force_n,
stops, the wall time of the run and the median per-trial wall time. The machine's load
average is recorded with the times; a loaded machine inflates them.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402

PLANS = {
    "whole_arm": [("whole_arm", (90.0, 50.0, 0.0, 30.0))],
    "two_subtask": [("forearm", (90.0, 50.0, 0.0, 30.0)), ("upper_arm", (80.0, 60.0, 0.0, 40.0))],
}


def time_one(name: str) -> dict:
    from taskcentric.dressing.execution import hand_made_plan, parse_plan, run_trial

    plan = parse_plan(hand_made_plan(steps=PLANS[name]))
    t0, c0 = time.perf_counter(), time.thread_time()
    rec, _ = run_trial(plan, 0, arm_motion_deg=0.0, seed=0)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    sim = sum(s.sim_seconds for s in rec.subtasks)
    return {"plan": name, "success": rec.success, "max_force_n": round(rec.max_force_n, 3),
            "outcomes": [f"{s.subtask}:{s.outcome}:{s.reason}" for s in rec.subtasks],
            "wall_seconds": round(wall, 2), "cpu_seconds": round(cpu, 2),
            "sim_seconds": round(sim, 2), "load_average": list(os.getloadavg())}


def run_many(name: str, trials: int, s: float, workers: int, seed: int) -> dict:
    from taskcentric.dressing.execution import hand_made_plan, simulate_plan

    def progress(k: int, n: int, rec) -> None:
        print(f"\r  {name}: {k}/{n} trials", end="", file=sys.stderr, flush=True)

    rep = simulate_plan(hand_made_plan(steps=PLANS[name]), trials=trials, arm_motion_deg=s,
                        seed=seed, workers=workers, progress=progress)
    print(file=sys.stderr)
    per = [r.wall_seconds for r in rep.records]
    fails: dict[str, int] = {}
    for r in rep.records:
        for x in r.subtasks:
            if x.outcome not in ("success", "not_run"):
                key = f"{x.subtask}:{x.outcome}:{x.reason}"
                fails[key] = fails.get(key, 0) + 1
    return {"plan": name, "trials": rep.trials, "arm_motion_deg": s, "workers": workers,
            "seed": seed, "success_rate": rep.success_rate,
            "max_force_n": round(rep.max_force_n, 3), "stops": rep.stops, "failures": fails,
            "run_wall_seconds": round(rep.seconds, 1),
            "trial_wall_seconds_median": round(statistics.median(per), 2),
            "trial_wall_seconds_max": round(max(per), 2),
            "max_drift_deg": round(max(x.max_drift_deg for r in rep.records for x in r.subtasks),
                                   2),
            "load_average": list(os.getloadavg())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=None, help="save the figures here")
    ap.add_argument("--plans", default="whole_arm,two_subtask",
                    help="comma-separated: " + ", ".join(PLANS))
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--arm-motion-deg", type=float, default=5.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    names = [n.strip() for n in args.plans.split(",") if n.strip()]
    bad = [n for n in names if n not in PLANS]
    if bad:
        ap.error(f"--plans: unknown {bad}; expected some of {list(PLANS)}")
    import mujoco

    out = {"benchmark": "execution", "version": __version__, "mujoco": mujoco.__version__,
           "cpus": os.cpu_count(), "one_trial": [], "runs": []}
    for n in names:
        r = time_one(n)
        out["one_trial"].append(r)
        print(f"one nominal trial, {n}: {'success' if r['success'] else 'FAILED'} "
              f"{r['outcomes']}; {r['wall_seconds']} s wall, {r['cpu_seconds']} s CPU for "
              f"{r['sim_seconds']} s simulated (load {r['load_average'][0]:.1f})")
    for n in names:
        r = run_many(n, args.trials, args.arm_motion_deg, args.workers, args.seed)
        out["runs"].append(r)
        print(f"{r['trials']} trials, {n}, S = {r['arm_motion_deg']:g} deg, {r['workers']} "
              f"workers: success_rate {r['success_rate']:.2f}, max_force_n {r['max_force_n']}, "
              f"stops {r['stops']}, failures {r['failures']}; {r['run_wall_seconds']} s "
              f"(median trial {r['trial_wall_seconds_median']} s; load "
              f"{r['load_average'][0]:.1f})")
    if args.json is not None:
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
