"""The feasibility study's costs: one labelling simulation, and the model's feasible() on 20k poses.

    python benchmarks/bench_feasibility.py [--json docs/benchmarks/feasibility.json]
        [--repeats 3] [--labels PATH]

Part 1 times the study's unit (:func:`taskcentric.dressing.feasibility.simulate_pose`:
one whole-arm pull on male_50th's right arm, body and wheelchair in the scene, at
the labelling mesh ``LABEL_PARAMS``) on one core: wall and process CPU seconds per
simulation. Part 2 loads the feasibility model (the shipped data, or ``--labels``)
and times ``feasible()`` and ``probability()`` on 20,000 random poses of the box
(the optimizer's batch; target < 0.5 s), for both rules. The machine's load average
is recorded; a loaded machine inflates wall times, not CPU times.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402

POSE = (30.0, 20.0, 10.0, 40.0)  # a simulated (not tool-collision) pose of the domain
TARGET_FEASIBLE_S = 0.5
N_POSES = 20_000


def time_unit(repeats: int) -> dict:
    from taskcentric.dressing.feasibility import LABEL_PARAMS, simulate_pose

    recs = [simulate_pose(POSE) for _ in range(repeats)]
    return {"pose_deg": list(POSE), "repeats": repeats, "outcome": recs[0]["outcome"],
            "forearm_outcome": recs[0]["forearm_outcome"], "steps": recs[0]["steps"],
            "wall_seconds": [r["wall_seconds"] for r in recs],
            "cpu_seconds": [r["cpu_seconds"] for r in recs],
            "wall_seconds_median": float(np.median([r["wall_seconds"] for r in recs])),
            "cpu_seconds_median": float(np.median([r["cpu_seconds"] for r in recs])),
            "mesh": {"n_around": LABEL_PARAMS.n_around, "spacing": LABEL_PARAMS.spacing}}


def time_model(labels: str | None, repeats: int) -> dict:
    from taskcentric.dressing.feasibility import LOWER, UPPER, in_domain, load_feasibility

    q = np.random.default_rng(0).uniform(LOWER, UPPER, size=(N_POSES, 4))
    out: dict = {"poses": N_POSES, "in_domain_fraction": float(in_domain(q).mean())}
    for rule in ("learned", "radius"):
        t0 = time.perf_counter()
        m = load_feasibility(labels, rule=rule)
        load_s = time.perf_counter() - t0
        m.feasible("forearm", q[:10])
        wall, cpu = [], []
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            f = m.feasible("whole_arm", q)
            wall.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
        t = time.perf_counter()
        m.probability("forearm", q)
        prob_s = time.perf_counter() - t
        out[rule] = {"load_seconds": round(load_s, 3), "classifier": m.summary()["classifier"],
                     "feasible_wall_seconds": [round(x, 4) for x in wall],
                     "feasible_cpu_seconds": [round(x, 4) for x in cpu],
                     "feasible_wall_seconds_min": round(min(wall), 4),
                     "probability_wall_seconds": round(prob_s, 4),
                     "feasible_fraction": float(f.mean()),
                     "meets_target": bool(min(wall) < TARGET_FEASIBLE_S)}
    t = time.perf_counter()
    in_domain(q)
    out["in_domain_wall_seconds"] = round(time.perf_counter() - t, 4)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=None, help="write the results here")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--labels", default=None, help="a label CSV (default: the shipped data)")
    args = ap.parse_args()
    rec = {"version": __version__, "load_average": list(os.getloadavg()),
           "unit": time_unit(args.repeats), "model": time_model(args.labels, args.repeats),
           "target_feasible_seconds": TARGET_FEASIBLE_S}
    u, m = rec["unit"], rec["model"]
    print(f"unit: {u['outcome']} ({u['forearm_outcome']} forearm), {u['steps']} steps, "
          f"wall {u['wall_seconds_median']:.2f} s, CPU {u['cpu_seconds_median']:.2f} s "
          f"(median of {u['repeats']})")
    for rule in ("learned", "radius"):
        print(f"feasible() on {N_POSES} poses, {rule}: {m[rule]['feasible_wall_seconds_min']:.3f} s"
              f" wall (target < {TARGET_FEASIBLE_S} s), load {m[rule]['load_seconds']:.2f} s")
    print(f"load average {rec['load_average'][0]:.2f}")
    if args.json:
        write_json(args.json, rec)


if __name__ == "__main__":
    main()
