"""Wall time of one simulated bedside run once TOC's lookups exist (target <= 3 s).

    python benchmarks/bench_bedside.py [--json docs/benchmarks/bedside.json]
        [--budget paper] [--seeds 3]

Runs the Chapter 3 mannequin setups (feeding, arm hygiene, bathing the legs, the
mannequin shifted -15 / 0 / +15 cm, the full system) in this process, one after
the other, on one core (BLAS pinned to one thread, the process to one CPU when
the OS allows), after one warm-up run that pays the imports and the planner's
first start. Each run is the whole of ``taskcentric bedside run`` without writing
its files but for loading the lookup: the online selection (the library selector
over the lookup's stored configurations, as the command), the simulated world, head
registration, plan, base, bed, arm, the simulated user's part and the success
check. Prints the median, 90th percentile and maximum wall time per run, per task,
and the simulated seconds per wall second (the real-time factor). The lookups are
built first if the cache lacks them (not timed). The machine's load average is
recorded with the times, which a loaded machine inflates.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from _common import load_line, machine, write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402

TASKS = ("feeding", "arm_hygiene", "bathing_legs")
SHIFTS = (-0.15, 0.0, 0.15)
TARGET_S = 3.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", choices=("quick", "paper"), default="paper",
                    help="the lookups' budget (default paper, as `bedside run`; built on "
                         "first use, not timed)")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per (task, shift)")
    ap.add_argument("--json", default="docs/benchmarks/bedside.json")
    a = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    from taskcentric.bedside.estimation import known_model
    from taskcentric.bedside.lookups import LibrarySelector, build_lookup
    from taskcentric.bedside.run import RunSpec, run_setup
    from taskcentric.models.human import load_person

    model = known_model(load_person("mannequin"))
    # the lookups are loaded once (built first if missing; not timed: loading one takes
    # about 1.2 s, its checks included); the online selection is made per run
    lookups = {t: build_lookup(t, "bed", "mannequin", budget=a.budget, progress=True)
               for t in TASKS}

    def select(task: str):
        return LibrarySelector(lookups[task], task, "bed", model)

    run_setup(RunSpec(task="feeding", person="mannequin"), select("feeding"))  # warm-up
    load0 = os.getloadavg()
    rows = []
    for task in TASKS:
        for shift in SHIFTS:
            for seed in range(a.seeds):
                t0 = time.perf_counter()
                cpu0 = time.process_time()
                rec = run_setup(RunSpec(task=task, person="mannequin", shift_y=shift, seed=seed),
                                select(task)).record
                rows.append({"task": task, "shift_y": shift, "seed": seed,
                             "wall_s": time.perf_counter() - t0,
                             "cpu_s": time.process_time() - cpu0,
                             "sim_s": rec["sim_seconds"], "outcome": rec["outcome"]})
                print(f"{task:<13} {shift:+.2f} seed {seed}: {rows[-1]['wall_s']:.2f} s wall, "
                      f"{rec['sim_seconds']:.0f} s simulated, {rec['outcome']}", flush=True)
    wall = np.array([r["wall_s"] for r in rows])
    sim = np.array([r["sim_s"] for r in rows])
    per_task = {t: {"median_wall_s": float(np.median([r["wall_s"] for r in rows
                                                      if r["task"] == t])),
                    "median_sim_s": float(np.median([r["sim_s"] for r in rows
                                                     if r["task"] == t]))}
                for t in TASKS}
    out = {
        "version": __version__, "command": " ".join(["benchmarks/bench_bedside.py", *sys.argv[1:]]),
        "budget": a.budget, "runs": len(rows), "target_s": TARGET_S,
        "median_wall_s": float(np.median(wall)), "p90_wall_s": float(np.percentile(wall, 90)),
        "max_wall_s": float(wall.max()), "median_cpu_s": float(np.median([r["cpu_s"]
                                                                          for r in rows])),
        "real_time_factor": float(np.median(sim / wall)), "per_task": per_task, "rows": rows,
        **machine(load0),
    }
    print(f"\n{len(rows)} runs: median {out['median_wall_s']:.2f} s wall per run (target "
          f"<= {TARGET_S:g} s), p90 {out['p90_wall_s']:.2f} s, max {out['max_wall_s']:.2f} s; "
          f"median CPU {out['median_cpu_s']:.2f} s; {out['real_time_factor']:.0f}x real time")
    for t, v in per_task.items():
        print(f"  {t:<13} median {v['median_wall_s']:.2f} s wall for {v['median_sim_s']:.0f} s "
              "simulated")
    print(load_line(load0))
    if a.json:
        write_json(a.json, out, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
