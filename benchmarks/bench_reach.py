"""Goal evaluations per second: the batched reach evaluator vs the plain reference path.

A goal evaluation is one goal pose from one robot configuration: the full
redundant-joint sweep, the joint-limit filter, the JLWKI of every solution,
and collision checks best-first until one solution is collision-free.

* ours: ``ReachEvaluator.evaluate_many`` with the vectorized closed-form PR2
  solver (shoulder pan swept at 0.1 rad, 0.025 rad second pass where that finds
  nothing), 40 configurations per call (a CMA-ES population), all their goals
  in one batch.
* reference: per goal, one ``pr2-ikfast`` call per upper-arm-roll value (0.1 rad
  over the whole soft range), limit filter, JLWKI of every solution, and one
  collision call per solution.

Both run on one core (BLAS threads pinned to 1) over the same configurations
and goals: in the bed scene (optimization variant), one built-in task's goals
per configuration, seen from collision-free base poses beside the bed near the goals (as a
search visits them).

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

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from taskcentric import __version__  # noqa: E402
from taskcentric.kinematics.dexterity import jlwki  # noqa: E402
from taskcentric.kinematics.solvers import make_solver  # noqa: E402
from taskcentric.models.scene import Scene  # noqa: E402
from taskcentric.reach import ReachEvaluator  # noqa: E402
from taskcentric.tasks import list_tasks, load_task  # noqa: E402


def sample_configs(
    rng: np.random.Generator, scene: Scene, tasks: list, n: int
) -> list[tuple[dict[str, float], object]]:
    """(configuration, task) pairs a search would visit: for a random task, the base 0.35-0.95 m
    from the goals' centre on a random side of the bed, the goals 0.2-1.5 rad to
    its left (the left arm's side), collision-free; torso, bed height and head
    rest random."""
    out: list[tuple[dict[str, float], object]] = []
    while len(out) < n:
        task = tasks[rng.integers(len(tasks))]
        c = {
            "torso": float(rng.uniform(0.0115, 0.3)),
            "bed/head_rest": float(rng.uniform(0.0, np.radians(60))),
            "bed/height": float(rng.uniform(0.0, 0.2)),
        }
        scene.configure(c)
        centre = scene.goals_world(task)[:, :3, 3].mean(axis=0)
        side = rng.choice([-1.0, 1.0])
        r = rng.uniform(0.35, 0.95)
        a = side * rng.uniform(0.35, 0.65) * np.pi  # toward the side of the bed
        x, y = centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)
        # the left arm works best with the goals ahead and to the left of the base
        bearing = np.arctan2(centre[1] - y, centre[0] - x)
        c.update(
            base_x=float(x), base_y=float(y), base_theta=float(bearing - rng.uniform(0.2, 1.5))
        )
        scene.configure(c)
        if not scene.robot_in_collision():
            out.append((c, task))
    return out


def reference_eval(scene: Scene, solver, kin, base_T_goals: np.ndarray, torso: float) -> np.ndarray:
    lower, upper = kin.arm.limits("soft")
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
    ap.add_argument("--configs", type=int, default=400, help="robot configurations")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--batch",
        type=int,
        default=40,
        help="configurations per call of ours (a CMA-ES population)",
    )
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of ours (median)")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    scene = Scene("bed", variant="optimization")
    tasks = [load_task(t) for t in list_tasks()]
    pairs = sample_configs(rng, scene, tasks, args.configs)
    configs = [c for c, _ in pairs]
    ev = ReachEvaluator(scene, "left")
    ref_solver = make_solver("ikfast", ev.kin, 0.1)

    # Scene set-up (posture, furniture) is done once per configuration, outside the
    # timing of both paths: each path restores the configured state before its goals.
    cases = []
    for c, task in pairs:
        scene.configure(c)
        cases.append(ev.case(scene.goals_world(task)))
    n_goals = sum(len(k.base_T_goals) for k in cases)

    def run_ours() -> tuple[float, np.ndarray, int]:
        t0 = time.perf_counter()
        results = []
        for i in range(0, len(cases), args.batch):
            results += ev.evaluate_many(cases[i : i + args.batch])
        dt = time.perf_counter() - t0
        return (
            dt,
            np.concatenate([r.reached for r in results]),
            sum(r.n_collision_checks for r in results),
        )

    run_ours()  # warm-up
    times = []
    for _ in range(args.repeats):
        dt, ours_reached, checks = run_ours()
        times.append(dt)
    t_ours = float(np.median(times))

    t0 = time.perf_counter()
    ref_reached = []
    for k in cases:
        scene.data.qpos[:] = k.qpos
        mujoco.mj_kinematics(scene.model, scene.data)
        ref_reached.append(reference_eval(scene, ref_solver, ev.kin, k.base_T_goals, k.torso))
    t_ref = time.perf_counter() - t0
    ref_reached = np.concatenate(ref_reached)
    out = {
        "goal_evals_per_s": n_goals / t_ours,
        "reference_goal_evals_per_s": n_goals / t_ref,
        "speedup": t_ref / t_ours,
        "goal_evaluations": n_goals,
        "configurations": len(configs),
        "configurations_per_call_ours": args.batch,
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
