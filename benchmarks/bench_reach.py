"""Goal evaluations per second: the batched reach evaluator vs the plain reference path.

A goal evaluation is one goal pose from one robot configuration: the full
redundant-joint sweep, the joint-limit filter, the JLWKI of every solution,
and collision checks best-first until one solution is collision-free.

* ours: ``ReachEvaluator`` with the vectorized closed-form PR2 solver (shoulder
  pan swept at 0.1 rad), all goals of a configuration in one batch.
* reference: per goal, one ``pr2-ikfast`` call per upper-arm-roll value (0.1 rad
  over the whole soft range), limit filter, JLWKI of every solution, and one
  collision call per solution.

Both run on one core (BLAS threads pinned to 1) over the same configurations
and goals: every built-in task's goals in the bed scene (optimization variant),
seen from random base poses beside the bed.

    python benchmarks/bench_reach.py --json out.json [--configs 60]
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from taskcentric import __version__  # noqa: E402
from taskcentric.kinematics.dexterity import jlwki  # noqa: E402
from taskcentric.kinematics.solvers import make_solver  # noqa: E402
from taskcentric.models.scene import Scene  # noqa: E402
from taskcentric.reach import ReachEvaluator  # noqa: E402
from taskcentric.spatial import invert_transform  # noqa: E402
from taskcentric.tasks import list_tasks, load_task  # noqa: E402


def sample_configs(rng: np.random.Generator, n: int) -> list[dict[str, float]]:
    """Base poses beside the bed facing it (with noise), torso and head rest random."""
    out = []
    for _ in range(n):
        side = rng.choice([-1.0, 1.0])
        out.append({
            "base_x": float(rng.uniform(0.0, 1.9)),
            "base_y": float(side * rng.uniform(0.55, 1.1)),
            "base_theta": float(-side * np.pi / 2 + rng.normal(0, 0.5)),
            "torso": float(rng.uniform(0.0115, 0.3)),
            "bed/head_rest": float(rng.uniform(0.0, np.radians(60))),
            "bed/height": float(rng.uniform(0.0, 0.2)),
        })
    return out


def reference_eval(scene: Scene, solver, kin, base_T_goals: np.ndarray) -> np.ndarray:
    lower, upper = kin.arm.limits("soft")
    torso = scene.values["torso"]
    reached = np.zeros(len(base_T_goals), dtype=bool)
    for i, T in enumerate(base_T_goals):
        q = solver.solve(T[None], torso).q  # one ikfast call per roll value
        if q.shape[0] == 0:
            continue
        score = jlwki(kin.jacobian(torso, q), q, lower, upper)
        hit = scene.arm_collides(q)  # one collision call per solution
        if (~hit).any():
            reached[i] = True
            _ = score[~hit].max()
    return reached


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=60, help="robot configurations")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of ours (median)")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    scene = Scene("bed", variant="optimization")
    tasks = [load_task(t) for t in list_tasks()]
    configs = sample_configs(rng, args.configs)
    ev = ReachEvaluator(scene, "left")
    ref_solver = make_solver("ikfast", ev.kin, 0.1)

    goal_sets = []
    for c in configs:
        scene.configure(c)
        goal_sets.append(np.concatenate([scene.goals_base(t) for t in tasks]))
    n_goals = sum(len(g) for g in goal_sets)

    def run_ours() -> tuple[float, np.ndarray, int]:
        t0 = time.perf_counter()
        reached, checks = [], 0
        for c, G in zip(configs, goal_sets):
            scene.configure(c)
            r = ev.evaluate_base(G)
            reached.append(r.reached)
            checks += r.n_collision_checks
        return time.perf_counter() - t0, np.concatenate(reached), checks

    run_ours()  # warm-up
    times = []
    for _ in range(args.repeats):
        dt, ours_reached, checks = run_ours()
        times.append(dt)
    t_ours = float(np.median(times))

    t0 = time.perf_counter()
    ref_reached = []
    for c, G in zip(configs, goal_sets):
        scene.configure(c)
        ref_reached.append(reference_eval(scene, ref_solver, ev.kin, G))
    t_ref = time.perf_counter() - t0
    ref_reached = np.concatenate(ref_reached)

    out = {
        "goal_evals_per_s": n_goals / t_ours,
        "reference_goal_evals_per_s": n_goals / t_ref,
        "speedup": t_ref / t_ours,
        "goal_evaluations": n_goals,
        "configurations": len(configs),
        "reached_fraction_ours": float(ours_reached.mean()),
        "reached_fraction_reference": float(ref_reached.mean()),
        "reach_agreement": float((ours_reached == ref_reached).mean()),
        "collision_checks_per_goal_ours": checks / n_goals,
        "seconds_ours_median": t_ours,
        "seconds_reference": t_ref,
        "seed": args.seed,
        "version": __version__,
        "python": sys.version.split()[0],
        "machine": platform.machine(),
    }
    print(json.dumps(out, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
