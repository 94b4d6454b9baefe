"""``taskcentric dressing plan`` end to end: wall seconds for one participant.

    python benchmarks/bench_dressing_plan.py [--participants male_50th,participant1]
        [--budget paper] [--workers 2] [--seed 0] [--json docs/benchmarks/dressing_plan.json]

Runs the command in this process (``taskcentric.cli.main``) for each participant,
with the shipped feasibility data when it loads; when it does not (the data file
is not shipped yet), with a stand-in rule (feasible iff the forearm is within
30 deg of horizontal and the elbow under 100 deg), and says so in the JSON. The
issue's target is <= 30 min (1800 s) per participant on this 2-core machine. The
load average and the CPU seconds (this process and its workers) are recorded beside
the wall time: a machine shared with other work inflates the wall time, not the CPU.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402

TARGET_S = 1800.0


class StandInFeasibility:
    """Feasible iff the forearm is within 30 deg of horizontal and the elbow < 100 deg."""

    def feasible(self, subtask, q_deg):
        from taskcentric.dressing.costs import forearm_elevation_deg

        q = np.atleast_2d(np.asarray(q_deg, float))
        return (np.abs(forearm_elevation_deg(q, "right")) <= 30.0) & (q[:, 3] < 100.0)

    def probability(self, subtask, q_deg):
        return self.feasible(subtask, q_deg).astype(float)

    def summary(self):
        return {"rule": "stand-in (benchmark): forearm within 30 deg of horizontal, elbow < 100"}


def feasibility_source() -> tuple[str, object | None]:
    try:
        from taskcentric.dressing.feasibility import load_feasibility

        load_feasibility()
        return "shipped", None
    except Exception as e:  # noqa: BLE001 - any failure means: no shipped data to use
        return f"stand-in ({type(e).__name__}: {str(e)[:120]})", StandInFeasibility()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--participants", default="male_50th,participant1")
    ap.add_argument("--budget", default="paper")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--keep", default=None, help="keep each plan in KEEP/<participant>/")
    args = ap.parse_args()
    from taskcentric.cli import main as cli
    from taskcentric.dressing import plan_cli

    source, stand_in = feasibility_source()
    if stand_in is not None:
        plan_cli._load_feasibility = lambda path: stand_in  # type: ignore[assignment]
    rows = []
    for name in args.participants.split(","):
        with tempfile.TemporaryDirectory() as tmp_dir:
            tmp = str(Path(args.keep) / name) if args.keep else tmp_dir
            load0 = os.getloadavg()[0]
            ru0 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
                resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            code = cli(["dressing", "plan", "--participant", name, "--budget", args.budget,
                        "--workers", str(args.workers), "--seed", str(args.seed),
                        "--out", tmp])
            wall = time.perf_counter() - t0
            ru1 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
                resource.RUSAGE_CHILDREN)
            cpu = sum(b.ru_utime + b.ru_stime - a.ru_utime - a.ru_stime
                      for a, b in zip(ru0, ru1, strict=True))
            doc = json.loads((Path(tmp) / "plan.json").read_text()) if code == 0 else {}
        subs = doc.get("subtasks", [])
        row = {"participant": name, "exit_code": code, "wall_seconds": round(wall, 1),
               "cpu_seconds": round(cpu, 1),
               "within_target": wall <= TARGET_S, "sequence": doc.get("sequence"),
               "feasible": doc.get("feasible"),
               "reach": [s["reach"] for s in subs],
               "robot_evaluations": sum(s["evaluations"]["robot"] for s in subs),
               "load_average_start": round(load0, 2),
               "load_average_end": round(os.getloadavg()[0], 2)}
        rows.append(row)
        print(f"{name}: {wall:.0f} s wall, {cpu:.0f} s CPU (target {TARGET_S:.0f} s wall), "
              f"{row['sequence']}, feasible "
              f"{row['feasible']}, reach {row['reach']}, load {load0:.1f}", flush=True)
    rec = {"benchmark": "dressing_plan", "version": __version__, "budget": args.budget,
           "workers": args.workers, "seed": args.seed, "cpus": os.cpu_count(),
           "feasibility": source, "target_seconds": TARGET_S, "participants": rows,
           "command": "python " + " ".join(sys.argv)}
    if args.json:
        write_json(args.json, rec)
    return 0


if __name__ == "__main__":
    sys.exit(main())
