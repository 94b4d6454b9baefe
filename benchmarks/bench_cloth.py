"""Cloth simulation of a sleeve pull (MuJoCo flex): seconds per simulation, and Fig. 4.4's counts.

    python benchmarks/bench_cloth.py [--json docs/benchmarks/cloth.json] [--repeats 5]
        [--grid-csv out/fig44/fig_4_4.csv | --workers 1]

Part 1 times one pull on one core (BLAS pinned to one thread): the policy's
forearm pull (0 deg forearm, tool 10 cm above the axis) at our time step
(4 ms) and at the cloth notes' 2 ms (the reference path, same run), and a
whole-arm pull (hand -> elbow -> shoulder -> above the shoulder) of a seated
pose, the unit of the feasibility study's budget: wall and thread CPU seconds
per simulation, steps per second, and simulated over wall time. The issue's
target is <= 15 s of wall time per pull.

Part 2 runs (or, with ``--grid-csv``, reads) the Fig. 4.4 grid - forearm angle
-60..60 deg x tool offset 2..26 cm - and reports its outcome counts and the
success centroids. The machine's load average is recorded with the times;
a loaded machine inflates them.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import load_line, machine, write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402

TARGET_WALL_S = 15.0
SEATED_POSE = (90.0, 50.0, 0.0, 30.0)  # upper arm 40 deg below horizontal, elbow bent 30


def time_pull(pose, subtask: str, timestep: float, repeats: int, offset=(0.0, 0.10)) -> dict:
    import mujoco

    from taskcentric.dressing.cloth import ClothParams, build_scene, simulate_pull
    from taskcentric.dressing.participant import load_participant
    from taskcentric.dressing.policy import sleeve_trajectory

    person = load_participant("male_50th")
    arm = person.pose("right", pose)
    traj = sleeve_trajectory(arm, subtask, offset)
    wall, cpu, build, results = [], [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        scene = build_scene(arm, traj, params=ClothParams(timestep=timestep))
        build.append(time.perf_counter() - t0)
        t0, c0 = time.perf_counter(), time.thread_time()
        r, _ = simulate_pull(scene, subtask)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        results.append(r)
    r = results[0]
    med = float(np.median(wall))
    return {"pose_deg": list(pose), "subtask": subtask, "timestep_s": timestep,
            "repeats": repeats, "outcome": r.outcome, "reason": r.reason,
            "outcomes_agree": len({x.outcome for x in results}) == 1,
            "dressed_fraction": round(r.dressed_fraction, 4),
            "peak_force_n": round(r.peak_force, 3), "steps": r.steps,
            "sim_seconds": round(r.sim_seconds, 3), "path_m": round(traj.length, 3),
            "vertices": int(scene.model.nflexvert), "held_vertices": int(len(scene.held)),
            "wall_s_median": round(med, 3), "wall_s_min": round(float(np.min(wall)), 3),
            "cpu_s_median": round(float(np.median(cpu)), 3),
            "build_s_median": round(float(np.median(build)), 4),
            "steps_per_s": round(r.steps / med, 1),
            "realtime_factor": round(r.sim_seconds / med, 3),
            "mujoco": mujoco.__version__}


def main(argv: list[str] | None = None) -> int:
    from taskcentric.dressing import fig44

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--grid-csv", default="", help="read the Fig. 4.4 grid from this CSV "
                    "(written by `taskcentric dressing fig44`) instead of running it")
    ap.add_argument("--workers", type=int, default=1, help="processes for the grid")
    ap.add_argument("--no-grid", action="store_true", help="time single pulls only")
    ap.add_argument("--json", default="docs/benchmarks/cloth.json")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    t_all = time.perf_counter()
    timings = {
        "forearm_dt4ms": time_pull(fig44.fig44_pose(0.0), "forearm", 0.004, a.repeats),
        "forearm_dt2ms_reference": time_pull(fig44.fig44_pose(0.0), "forearm", 0.002,
                                             max(1, a.repeats // 2)),
        "whole_arm_dt4ms": time_pull(SEATED_POSE, "whole_arm", 0.004, max(1, a.repeats // 2)),
    }
    for k, v in timings.items():
        print(f"{k:<24} {v['outcome']:>8} ({v['reason']}): {v['wall_s_median']:.2f} s wall "
              f"(cpu {v['cpu_s_median']:.2f} s) per simulation, {v['steps_per_s']:.0f} steps/s, "
              f"{v['realtime_factor']:.2f}x real time, {v['steps']} steps, {v['vertices']} "
              f"vertices")
    grid = None
    if not a.no_grid:
        if a.grid_csv:
            rows = fig44.read_csv(Path(a.grid_csv))
            source = a.grid_csv
        else:
            t0 = time.perf_counter()
            rows = fig44.run_grid(workers=a.workers)
            source = f"run here, {a.workers} worker(s), {time.perf_counter() - t0:.0f} s"
        grid = {"source": source, **fig44.summary(rows)}
        c = grid["counts"]
        print(f"Fig. 4.4 grid ({grid['cells']} cells, {source}): {c['success']} success, "
              f"{c['caught']} caught, {c['missed']} missed; reasons {grid['reasons']}")
        print(f"  success centroid z per angle [m]: {grid['success_centroid_z_m']}")
    out = {"version": __version__, "command": " ".join(sys.argv), "target_wall_s": TARGET_WALL_S,
           "timings": timings, "fig_4_4": grid,
           "wall_s": round(time.perf_counter() - t_all, 1),
           **machine(load0)}
    print(load_line(load0))
    if a.json:
        write_json(a.json, out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
