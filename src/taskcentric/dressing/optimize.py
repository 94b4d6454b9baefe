"""The three-level TOORAD optimization (dissertation Eq. 4.8-4.10, original_system.md §9).

* **Inner (robot)**, :func:`optimize_robot` (Eq. 4.10): CMA-ES over the PR2's base
  pose and torso ``(x, y, theta, torso)`` in the person frame, from the original's
  five starts plus one facing the waypoints (one CMA-ES iteration from each as a
  screen, then the best one continues), scored by the PR2 score of §9 from the
  layered graph of IK solutions (:mod:`.graph`) along the tool's waypoints.
* **Middle (the person's arm pose, per subtask)**, :func:`optimize_subtask`
  (Eq. 4.9): a coarse grid over the four arm angles keeps the poses inside the
  range of motion, with the forearm within 30 deg of horizontal, free of
  self-collision and in the policy's feasible set; K-means (3) on them gives the
  starts (each cluster's feasible pose nearest its centre) of CMA-ES over the
  pose, whose fitness runs the inner optimization.
* **Outer**, :func:`plan` (Eq. 4.8): every subtask sequence (per sleeve
  ``whole_arm`` or ``forearm`` then ``upper_arm``; with two sleeves both orders),
  the gown's stretch from the first dressed arm's last waypoint constraining
  later subtasks; the lowest ``0.1 N + mean(subtask scores)`` wins (C_n(N) = N,
  psi = 0.1, Eq. 4.12). Subtask results are cached by (arm, subtask, fixed
  point), so the eight two-sleeve sequences need twelve subtask optimizations
  (six with no stretch, six constrained by the other shoulder's fixed point),
  run in parallel processes (``workers``).
* **Validation**, :mod:`taskcentric.dressing.validate`: the best sequences are run
  in cloth simulation on the participant's model with the execution controller
  and involuntary arm motion; a subtask's pose that fails is replaced by the
  middle level's next-best reached pose (``SubtaskResult.alternatives``, refined
  by :func:`finish_candidate`).

Scores (§9; >= 20 infeasible pose, >= 10 the robot fails):

=========================================  ============================
range of motion broken                      21 + excess [deg]
forearm beyond 30 deg from horizontal       20 + 10 (|angle| - 30)
arm in the body or the wheelchair           22 + depth [cm]
outside the policy's feasible set           24 + (1 - P(feasible))
stretch excess > 0.04 m                     21 + 10 excess
otherwise                                   0.5 torque + PR2 + 5 excess
                                            (+ 10 when PR2 >= 0)
=========================================  ============================

The random ``U`` terms of the original are replaced by deterministic ones
(above; for the robot, "nothing reached" scores ``b + 1 + 2 (1 - share of
waypoints with a collision-free IK solution)``), so equal inputs give equal
plans and CMA-ES has a slope to follow.

Budgets (:data:`BUDGETS`): the original ran popsize 20 x 50 iterations x 3
starts at the middle level, each evaluation running popsize 20 x 20 inner
iterations, on a 2.5 deg grid (~190 core-hours). Here ``paper``: a 10 deg grid,
middle popsize 8 x 6 iterations x 3 starts, inner popsize 8 x 6 iterations after a
one-iteration screen of the five starts (the pose's CMA-ES warm-starts the inner
search from the best base found so far, screening only the five starts' means
and that base), then a final robot-only refinement with 8 interpolation steps
per segment (popsize 8 x 8, the §9 refinement's halved stds and b = beta = 100).
``quick`` (tests, CI) is a 15 deg grid and a few evaluations per level.
"""

from __future__ import annotations

import math
import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from taskcentric.dressing import costs
from taskcentric.dressing.arm import DOF_NAMES
from taskcentric.dressing.garment import GownSpec
from taskcentric.dressing.graph import GraphResult, best_path
from taskcentric.dressing.policy import DEFAULT_OFFSET, Trajectory, sleeve_trajectory
from taskcentric.dressing.robot_scene import ROBOT_ARM, DressingScene, person_T_gripper
from taskcentric.dressing.rom import ArmRangeOfMotion
from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.kinematics.dexterity import jlwki
from taskcentric.kinematics.solvers import make_solver
from taskcentric.spatial import invert_transform

FloatArray = NDArray[np.float64]
Progress = Callable[[str], None]

PR2_STARTS = ((0.1, 0.6, math.radians(215.0), 0.3), (0.1, -0.6, math.radians(35.0), 0.3),
              (0.8, -0.3, math.radians(45.0), 0.3), (0.8, 0.3, math.radians(-115.0), 0.3),
              (0.8, 0.0, math.radians(135.0), 0.3))
"""The original's five starts (x [m], y [m], theta [rad], torso [m])."""
PR2_STDS = (0.1, 0.1, math.radians(10.0), 0.02)
PR2_STDS_FINAL = (0.05, 0.05, math.radians(5.0), 0.01)
PR2_LOWER = (-1.5, -1.5, -6.5 * math.pi, 0.0)
PR2_UPPER = (1.5, 1.5, 6.5 * math.pi, 0.3)
BASE_CLEARANCE_M = 0.334
FAR_M = 1.25
ARM_STD_DEG = 10.0
N_CLUSTERS = 3
TORQUE_WEIGHT = 0.5
PSI = 0.1
"""psi: the cost per subtask, C_n(N) = N (Eq. 4.8, 4.12)."""


@runtime_checkable
class Feasibility(Protocol):
    """The policy's feasible set (:mod:`taskcentric.dressing.feasibility`): by the same
    angles for either arm (mirror symmetry)."""

    def feasible(self, subtask: str, q_deg: FloatArray) -> NDArray[np.bool_]: ...

    def probability(self, subtask: str, q_deg: FloatArray) -> FloatArray: ...

    def summary(self) -> dict: ...


@dataclass(frozen=True)
class Budget:
    """Sizes of the three levels (see the module docstring)."""

    name: str
    grid_step_deg: float
    middle_popsize: int
    middle_iters: int
    n_starts: int
    inner_popsize: int
    inner_iters: int
    final_popsize: int
    final_iters: int
    steps: int = 2
    final_steps: int = 8
    ik_step: float = 0.2
    alternatives: int = 5
    """Besides the best pose, this many other reached poses are kept per subtask for the
    validation in cloth simulation (:mod:`taskcentric.dressing.validate`)."""
    alternative_separation_deg: float = 8.0
    """Kept poses differ from each other by at least this in some angle [deg]."""


BUDGETS: dict[str, Budget] = {
    "quick": Budget("quick", 15.0, 4, 2, 1, 4, 2, 4, 2, steps=2, final_steps=4,
                    alternatives=1),
    "paper": Budget("paper", 10.0, 8, 6, N_CLUSTERS, 8, 6, 8, 8),
}


def get_budget(name: str) -> Budget:
    if name not in BUDGETS:
        raise UnknownNameError("budget", name, BUDGETS)
    return BUDGETS[name]


# ---------------------------------------------------------------------- waypoints
def interpolate(traj: Trajectory, steps: int) -> tuple[FloatArray, list[str]]:
    """The policy's waypoints with each straight segment split into ``steps`` equal steps:
    ``person_T_tool`` ``(N, 4, 4)`` and labels (a knot keeps its label; between knots
    ``"a->b k/steps"``)."""
    pts = np.stack([w.position for w in traj.waypoints])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    knots = np.concatenate([[0.0], np.cumsum(seg)])
    s, labels = [0.0], [traj.waypoints[0].label]
    for i in range(len(seg)):
        for k in range(1, steps + 1):
            s.append(knots[i] + seg[i] * k / steps)
            labels.append(traj.waypoints[i + 1].label if k == steps else
                          f"{traj.waypoints[i].label}->{traj.waypoints[i + 1].label} {k}/{steps}")
    pos, quat = traj.at(np.array(s), knots)
    T = np.tile(np.eye(4), (len(s), 1, 1))
    T[:, :3, :3] = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix()
    T[:, :3, 3] = pos
    return T, labels


# ---------------------------------------------------------------------- inner level
@dataclass(frozen=True)
class RobotEval:
    """One PR2 configuration's score (§9) and its graph."""

    score: float
    base: tuple[float, float, float]
    torso: float
    graph: GraphResult | None
    why: str


@dataclass(frozen=True)
class RobotResult:
    """The inner optimization's best configuration."""

    best: RobotEval
    evaluations: int
    seconds: float


class RobotProblem:
    """The PR2 score of base poses for one trajectory in the scene as posed.

    Args:
        scene: the collision scene, the person's arms already posed.
        person_T_tool: ``(N, 4, 4)`` the tool's waypoints.
        side: the dressed arm (chooses the gripper mapping).
        ik_step: the IK sweep's step of the redundant joint [rad].
    """

    def __init__(self, scene: DressingScene, person_T_tool: FloatArray, side: str, *,
                 ik_step: float = 0.2) -> None:
        self.scene = scene
        self.tool = np.asarray(person_T_tool, float)
        self.gripper = person_T_gripper(self.tool, side)
        self.solver = make_solver(scene.robot.ik_backend, scene.kin, ik_step)
        self.lower, self.upper = scene.kin.arm.limits("soft")
        self.n_evals = 0

    def facing_start(self, reach_m: float = 0.65) -> tuple[float, float, float, float]:
        """A start derived from the gripper poses: the base behind the waypoints' centroid
        along the fingers' mean horizontal direction, facing it, the right shoulder
        ``reach_m`` from the centroid (added to the original's five starts: they
        assume the original's gripper mapping and person frame)."""
        f = self.gripper[:, :3, 0].mean(axis=0)
        f = f[:2] / max(float(np.linalg.norm(f[:2])), 1e-9)
        th = math.atan2(f[1], f[0])
        c = self.gripper[:, :2, 3].mean(axis=0)
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        xy = c - reach_m * f - R @ np.array([-0.05, -0.188])
        xy = np.clip(xy, -1.45, 1.45)
        return (float(xy[0]), float(xy[1]), th, 0.2)

    def evaluate(self, x: float, y: float, theta: float, torso: float, *,
                 b: float = 10.0, beta: float = 10.0, gamma: float = 1.0) -> RobotEval:
        """The PR2 score of §9 for base ``(x, y, theta)`` [m, m, rad] and torso [m]."""
        self.n_evals += 1
        base = (float(x), float(y), float(theta))
        d0 = math.hypot(x, y)
        if d0 < BASE_CLEARANCE_M:
            return RobotEval(b + 1 + (0.4 - d0), base, torso, None, "base at the person")
        dg = float(np.hypot(self.tool[:, 0, 3] - x, self.tool[:, 1, 3] - y).min())
        if dg > FAR_M:
            return RobotEval(b + 1 + 20 * (dg - FAR_M), base, torso, None, "too far")
        sc = self.scene
        sc.set_robot(x, y, theta, torso)
        if sc.base_in_collision():
            return RobotEval(b + 1 + (FAR_M - dg), base, torso, None, "base in collision")
        B = invert_transform(sc.person_T_base()) @ self.gripper
        ik = self.solver.solve(B, torso)
        n = len(B)
        layers: list[FloatArray] = []
        vals: list[FloatArray] = []
        if ik.q.shape[0]:
            free = sc.arm_free(ik.q, torso).free
            q, gi = ik.q[free], ik.goal_index[free]
            v = (jlwki(sc.kin.jacobian(torso, q), q, self.lower, self.upper) if len(q)
                 else np.zeros(0))
            order = np.argsort(gi, kind="stable")
            q, gi, v = q[order], gi[order], v[order]
            starts = np.searchsorted(gi, np.arange(n + 1))
            for i in range(n):
                layers.append(q[starts[i]:starts[i + 1]])
                vals.append(v[starts[i]:starts[i + 1]])
        else:
            layers = [np.empty((0, 7))] * n
            vals = [np.empty(0)] * n
        g = best_path(layers, vals)
        if g.reach == 0.0:
            share = float((g.nodes_per_layer > 0).mean())
            return RobotEval(b + 1 + 2 * (1 - share), base, torso, g, "nothing reached")
        return RobotEval(b - beta * g.reach - gamma * g.manipulability, base, torso, g,
                         "reached" if g.complete else "partly reached")


def _cma(x0: Sequence[float], stds: Sequence[float], lower: Sequence[float],
         upper: Sequence[float], popsize: int, seed: int):
    import cma

    opts = {"bounds": [list(lower), list(upper)], "CMA_stds": list(stds), "popsize": popsize,
            "seed": int(seed) % (2**31 - 1) + 1, "verbose": -9, "verb_log": 0,
            "verb_disp": 0, "CMA_cmean": 0.5, "tolfun": 1e-3, "tolx": 5e-4, "maxstd": 4}
    x0 = np.clip(np.asarray(x0, float), np.asarray(lower) + 1e-9, np.asarray(upper) - 1e-9)
    return cma.CMAEvolutionStrategy(list(x0), 1.0, opts)


def optimize_robot(problem: RobotProblem, *, popsize: int, iters: int, seed: int,
                   warm: tuple[float, float, float, float] | None = None,
                   stds: Sequence[float] = PR2_STDS, b: float = 10.0, beta: float = 10.0,
                   starts: Sequence[Sequence[float]] = PR2_STARTS) -> RobotResult:
    """CMA-ES (ask/tell, seeded) over ``(x, y, theta, torso)``.

    Without ``warm``: one iteration from each of ``starts`` (the screen), then the start
    whose population held the best score continues for ``iters - 1`` iterations. With
    ``warm`` (a base found for a neighbouring pose): the starts and ``warm`` are scored
    once each and CMA-ES runs ``iters`` iterations from the best of them. The starts
    are ``starts`` plus :meth:`RobotProblem.facing_start`."""
    t0 = time.perf_counter()
    n0 = problem.n_evals
    best: RobotEval | None = None
    starts = [*starts, problem.facing_start()]

    def score(x) -> float:
        nonlocal best
        r = problem.evaluate(*x, b=b, beta=beta)
        if best is None or r.score < best.score:
            best = r
        return r.score

    def run(es, n_iter: int) -> None:
        for _ in range(n_iter):
            if es.stop():
                break
            xs = es.ask()
            es.tell(xs, [score(x) for x in xs])

    if warm is None:
        runs = []
        for k, s in enumerate(starts):
            es = _cma(s, stds, PR2_LOWER, PR2_UPPER, popsize, seed + 7919 * k)
            before = best.score if best is not None else math.inf
            run(es, 1)
            runs.append((min(es.result.fbest, before), es))
        es = min(runs, key=lambda r: r[0])[1]
        run(es, max(0, iters - 1))
    else:
        pts = [tuple(warm), *map(tuple, starts)]
        vals = [score(p) for p in pts]
        x0 = pts[int(np.argmin(vals))]
        es = _cma(x0, stds, PR2_LOWER, PR2_UPPER, popsize, seed)
        run(es, iters)
    assert best is not None
    return RobotResult(best, problem.n_evals - n0, time.perf_counter() - t0)


# ---------------------------------------------------------------------- middle level
@dataclass(frozen=True)
class SubtaskResult:
    """One subtask's chosen arm pose and robot configuration (a plan.json entry)."""

    side: str
    subtask: str
    q_deg: tuple[float, float, float, float]
    other_q_deg: tuple[float, float, float, float]
    score: float
    feasible: bool
    torque_cost: float
    stretch_m: float | None
    stretch_excess_m: float
    fixed_point: tuple[float, float, float] | None
    base: tuple[float, float, float]
    torso: float
    reach: float
    manipulability: float
    robot_score: float
    person_T_tool: FloatArray
    labels: tuple[str, ...]
    person_T_gripper: FloatArray
    joint_path: FloatArray
    n_feasible_grid: int
    evaluations: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    why: str = ""
    alternatives: tuple[tuple[float, tuple[float, ...], tuple[float, ...]], ...] = ()
    """The next-best distinct poses the robot reached, best first: (middle score, arm
    angles [deg], base x, y, theta + torso), not yet refined (:func:`finish_candidate`)."""
    other_q_given: tuple[float, ...] | None = None
    """The other arm's pose the optimization was given (None: its rest pose)."""

    def last_waypoint(self) -> FloatArray:
        return self.person_T_tool[-1, :3, 3]


class _PoseScorer:
    """The middle level's fitness of an arm pose for one subtask."""

    def __init__(self, scene: DressingScene, side: str, subtask: str,
                 feasibility: Feasibility, fixed_point: FloatArray | None, budget: Budget,
                 seed: int, gown: GownSpec) -> None:
        self.scene, self.side, self.subtask = scene, side, subtask
        self.person = scene.participant
        self.rom = self.person.rom[side]
        self.feas = feasibility
        self.fixed = None if fixed_point is None else np.asarray(fixed_point, float)
        self.budget, self.seed, self.gown = budget, seed, gown
        self.warm: tuple[float, float, float, float] | None = None
        self.best: tuple[float, np.ndarray, RobotResult | None] | None = None
        self.reached: list[tuple[float, tuple[float, ...], tuple[float, ...]]] = []
        """Every evaluated pose the robot reached completely: (score, q, base + torso)."""
        self.n_inner = 0
        self.n_robot_evals = 0

    def rules(self, q: FloatArray) -> FloatArray:
        """The infeasible score of each pose ``(n,)`` (0 where every rule holds)."""
        q = np.atleast_2d(q)
        out = np.zeros(len(q))
        rom = costs.rom_penalty_batch(self.rom, self.side, q)
        fa = costs.forearm_rule_excess(q, self.side)
        sc = costs.self_collision_depth(self.person, self.side, q)
        todo = (rom == 0) & (fa == 0) & (sc == 0)
        feas = np.zeros(len(q), dtype=bool)
        prob = np.zeros(len(q))
        if todo.any():
            feas[todo] = self.feas.feasible(self.subtask, q[todo])
            out_set = todo & ~feas
            if out_set.any():  # the probability only shapes the infeasible score
                try:
                    prob[out_set] = self.feas.probability(self.subtask, q[out_set])
                except (AttributeError, NotImplementedError):
                    prob[out_set] = 0.0
        out = np.where(rom > 0, 21 + rom, out)
        out = np.where((out == 0) & (fa > 0), 20 + 10 * fa, out)
        out = np.where((out == 0) & (sc > 0), 22 + 100 * sc, out)
        out = np.where((out == 0) & ~feas, 24 + np.clip(1 - prob, 0, 1), out)
        return out

    def alternatives(self, n: int, separation_deg: float
                     ) -> tuple[tuple[float, tuple[float, ...], tuple[float, ...]], ...]:
        """Up to ``n`` poses other than the best, each at least ``separation_deg`` from
        the best and from each other in some angle: first the reached poses, best first;
        then, when those are too few (a narrow feasible region, as the gown's stretch
        makes for a second arm), the best pose's neighbours ``separation_deg`` away along
        one angle that keep every rule (range of motion, forearm, self-collision, the
        feasible set, the stretch), by their cheap score (:meth:`coarse`), with the best
        pose's base and torso as their start and a score ranked after the reached ones
        (the robot has not been optimized for them yet)."""
        if self.best is None or n <= 0:
            return ()
        best_q = np.asarray(self.best[1], float)
        kept = [best_q]
        out = []
        for total, q, base in sorted(self.reached, key=lambda r: r[0]):
            qa = np.asarray(q)
            if all(np.abs(qa - k).max() >= separation_deg for k in kept):
                kept.append(qa)
                out.append((float(total), q, base))
                if len(out) == n:
                    return tuple(out)
        rr = self.best[2]
        if rr is None:
            return tuple(out)
        start = (*map(float, rr.best.base), float(rr.best.torso))
        neigh = np.repeat(best_q[None], 8, axis=0)
        for i in range(4):
            neigh[2 * i, i] -= separation_deg
            neigh[2 * i + 1, i] += separation_deg
        neigh = neigh[self.rules(neigh) == 0]
        if len(neigh) == 0:
            return tuple(out)
        cheap = self.coarse(neigh)
        worst = max([self.best[0], *(o[0] for o in out)])
        for j in np.argsort(cheap, kind="stable"):
            if not np.isfinite(cheap[j]):
                continue
            if all(np.abs(neigh[j] - k).max() >= separation_deg - 1e-9 for k in kept):
                kept.append(neigh[j])
                out.append((float(worst + 1.0 + cheap[j]), tuple(map(float, neigh[j])), start))
                if len(out) == n:
                    break
        return tuple(out)

    def trajectory(self, q: Sequence[float], steps: int) -> tuple[FloatArray, list[str]]:
        arm = self.person.pose(self.side, q)
        return interpolate(sleeve_trajectory(arm, self.subtask, DEFAULT_OFFSET), steps)

    def coarse(self, q: FloatArray) -> FloatArray:
        """The cheap score of feasible poses: torque + 5 stretch excess (``inf`` if the
        stretch is infeasible)."""
        tq = costs.shoulder_torque_cost(self.person.arms[self.side], q, self.side)
        if self.fixed is None:
            return tq
        out = tq.copy()
        for i, row in enumerate(q):
            T, _ = self.trajectory(row, 1)
            st = costs.stretch(T[:, :3, 3], self.fixed, self.gown)
            out[i] = math.inf if st.infeasible else tq[i] + st.cost
        return out

    def fitness(self, q: Sequence[float]) -> float:
        q = np.asarray(q, float)
        bad = float(self.rules(q[None])[0])
        if bad > 0:
            return bad
        T, _ = self.trajectory(q, self.budget.steps)
        st = costs.stretch(T[:, :3, 3], self.fixed, self.gown)
        if st.infeasible:
            return st.infeasible_score
        self.scene.set_person_arm(self.side, q)
        prob = RobotProblem(self.scene, T, self.side, ik_step=self.budget.ik_step)
        seed = self.seed + 104729 * self.n_inner
        rr = optimize_robot(prob, popsize=self.budget.inner_popsize,
                            iters=self.budget.inner_iters, seed=seed, warm=self.warm)
        self.n_inner += 1
        self.n_robot_evals += rr.evaluations
        tq = float(costs.shoulder_torque_cost(self.person.arms[self.side], q[None],
                                              self.side)[0])
        total = TORQUE_WEIGHT * tq + rr.best.score + st.cost
        if rr.best.score >= 0:
            total += 10.0
        elif rr.best.graph is not None and rr.best.graph.complete:
            self.reached.append((total, tuple(map(float, q)),
                                 (*map(float, rr.best.base), float(rr.best.torso))))
        if self.best is None or total < self.best[0]:
            self.best = (total, q.copy(), rr)
            self.warm = (*rr.best.base, rr.best.torso)
        return total


def _grid(rom, step: float) -> FloatArray:
    axes = [np.arange(lo, hi + 1e-9, step) if hi > lo else np.array([lo])
            for lo, hi in (rom.bounds_deg[n] for n in DOF_NAMES)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


@dataclass(frozen=True)
class GridCensus:
    """The middle level's arm-pose grid for one arm and subtask, and how many of its poses
    each of its rules keeps, in the order it applies them (each count is of the poses the
    previous rule kept): ``grid`` poses within the joint bounds, ``range_of_motion`` that
    keep the pose rules too, ``forearm`` the forearm within 30 deg of horizontal, ``body``
    the arm clear of the body and the wheelchair, ``feasible`` in the policy's feasible
    set for ``subtask``. The middle level starts only from the ``feasible`` ones."""

    side: str
    subtask: str
    step_deg: float
    grid: int
    range_of_motion: int
    forearm: int
    body: int
    feasible: int


def grid_census(participant, side: str, feasibility: Feasibility, step_deg: float,
                subtasks: Sequence[str] = ("whole_arm", "forearm", "upper_arm")
                ) -> dict[str, GridCensus]:
    """:class:`GridCensus` of each of ``subtasks`` for the ``side`` arm: the rules of
    :meth:`_PoseScorer.rules` over the grid :func:`optimize_subtask` searches (without the
    gown's stretch, which only a second arm has), in well under a second."""
    rom = participant.rom[side]
    q = _grid(rom, step_deg)
    counts = [len(q)]
    q = q[costs.rom_penalty_batch(rom, side, q) == 0]
    counts.append(len(q))
    q = q[costs.forearm_rule_excess(q, side) == 0] if len(q) else q
    counts.append(len(q))
    q = q[costs.self_collision_depth(participant, side, q) == 0] if len(q) else q
    counts.append(len(q))
    return {t: GridCensus(side, t, float(step_deg), *counts,
                          int(np.count_nonzero(feasibility.feasible(t, q))) if len(q) else 0)
            for t in subtasks}


def require_feasible_poses(participant, feasibility: Feasibility, budget: str | Budget, *,
                           source: str | None = None) -> dict[str, dict[str, GridCensus]]:
    """Refuse a participant whose range of motion leaves a sleeve no pose to dress it in.

    A sleeve can be dressed when the grid of :func:`optimize_subtask` holds a feasible
    pose for ``whole_arm``, or for both ``forearm`` and ``upper_arm`` (the middle level
    starts only from such poses; with none, the plan would tell the person to take a pose
    that breaks a rule). Returns the census of every sleeve (:func:`grid_census`).

    Raises:
        InvalidInputError: naming the participant's rules that leave no pose
            (``range_of_motion.<side>.rules[i]`` when one rule alone does, the rules
            together, or the range of motion with what the policy's rules left of it).
    """
    b = budget if isinstance(budget, Budget) else get_budget(budget)
    out: dict[str, dict[str, GridCensus]] = {}
    for side in participant.sleeves:
        cs = grid_census(participant, side, feasibility, b.grid_step_deg)
        out[side] = cs
        if cs["whole_arm"].feasible or (cs["forearm"].feasible and cs["upper_arm"].feasible):
            continue
        raise _no_pose(participant, side, cs, source)
    return out


def _no_pose(participant, side: str, cs: dict[str, GridCensus], source: str | None
             ) -> InvalidInputError:
    rom = participant.rom[side]
    c = cs["whole_arm"]
    grid = (f"the {c.grid:,} poses of the planner's {c.step_deg:g} deg grid within the "
            f"{side} arm's joint bounds")
    where = f"range_of_motion.{side}"
    if c.range_of_motion == 0 and rom.rules:
        q = _grid(rom, c.step_deg)
        alone = [int(np.count_nonzero(costs.rom_penalty_batch(
            ArmRangeOfMotion(rom.bounds_deg, (r,)), side, q) == 0)) for r in rom.rules]
        if 0 in alone:
            j = alone.index(0)
            return InvalidInputError(f"{where}.rules[{j}]", rom.rules[j].describe(),
                                     f"a rule that leaves the {side} arm a pose to dress it "
                                     f"in: alone it keeps none of {grid}", source=source)
        return InvalidInputError(f"{where}.rules", [r.describe() for r in rom.rules],
                                 f"rules that leave the {side} arm a pose to dress it in: "
                                 f"together they keep none of {grid}", source=source)
    shown = ([r.describe() for r in rom.rules] if rom.rules else
             {n: list(v) for n, v in rom.bounds_deg.items()})
    said = f"of {grid}, {c.range_of_motion:,} keep its rules"
    for n, what in ((c.forearm, f"the forearm within {costs.FOREARM_LIMIT_DEG:g} deg of "
                                "horizontal (the policy's rule)"),
                    (c.body, "the arm clear of the body and the wheelchair")):
        said += f", {n:,} of them {what}"
        if n == 0:
            break
    else:
        said += ", and the policy's feasible set holds " + ", ".join(
            f"{cs[t].feasible:,} of those for {t}" for t in ("whole_arm", "forearm",
                                                               "upper_arm"))
        said += " (a sleeve needs whole_arm, or forearm and upper_arm)"
    return InvalidInputError(where, shown, f"a range of motion that leaves the {side} arm a "
                             f"pose the policy can dress: {said}", source=source)


def _seed_for(seed: int, key: str) -> int:
    return (int(seed) * 1_000_003 + zlib.crc32(key.encode())) % (2**31 - 2)


def _scorer(scene: DressingScene, side: str, subtask: str, feasibility: Feasibility,
            budget: Budget, seed: int, fixed_point: FloatArray | None,
            other_q_deg: Sequence[float] | None, gown: GownSpec) -> tuple[_PoseScorer, int]:
    """The subtask's pose scorer and its seed (from the seed and the subtask's key), the
    other arm posed (None: at rest)."""
    other = "left" if side == "right" else "right"
    scene.set_person_arm(other, other_q_deg if other_q_deg is not None else scene.rest_q[other])
    key = f"{side}/{subtask}/{None if fixed_point is None else np.round(fixed_point, 3)}"
    sd = _seed_for(seed, key)
    return _PoseScorer(scene, side, subtask, feasibility, fixed_point, budget, sd, gown), sd


def optimize_subtask(scene: DressingScene, side: str, subtask: str, feasibility: Feasibility,
                     *, budget: Budget, seed: int = 0,
                     fixed_point: FloatArray | None = None,
                     other_q_deg: Sequence[float] | None = None,
                     gown: GownSpec | None = None,
                     progress: Progress | None = None) -> SubtaskResult:
    """The middle level for one subtask: the person's pose and the robot's configuration.

    ``fixed_point`` [m] is the first dressed arm's last waypoint (None for the first
    arm); ``other_q_deg`` the other arm's pose (None: its rest pose)."""
    t0 = time.perf_counter()
    gown = gown or GownSpec()
    ps, sd = _scorer(scene, side, subtask, feasibility, budget, seed, fixed_point, other_q_deg,
                     gown)
    rom = scene.participant.rom[side]
    grid = _grid(rom, budget.grid_step_deg)
    ok = ps.rules(grid) == 0
    cand = grid[ok]
    coarse = ps.coarse(cand) if len(cand) else np.zeros(0)
    keep = np.isfinite(coarse)
    cand, coarse = cand[keep], coarse[keep]
    if progress:
        progress(f"{side} {subtask}: {len(cand)} of {len(grid)} grid poses feasible")
    if len(cand) == 0:
        # nothing feasible: report the least-bad grid pose
        scores = ps.rules(grid)
        q = grid[int(np.argmin(scores))]
        return _finish(scene, ps, side, subtask, q, float(scores.min()), None, budget, sd,
                       fixed_point, gown, 0, t0, "no feasible arm pose on the grid")
    k = min(budget.n_starts, len(cand))
    if k > 1:
        from sklearn.cluster import KMeans

        km = KMeans(n_clusters=k, n_init=4, random_state=sd % (2**31)).fit(cand)
        # each cluster's feasible pose nearest its centre (a centre may be infeasible)
        starts = [cand[km.labels_ == c][np.argmin(np.linalg.norm(
            cand[km.labels_ == c] - km.cluster_centers_[c], axis=1))] for c in range(k)]
    else:
        starts = [cand[int(np.argmin(coarse))]]
    lo, hi = rom.lower(), rom.upper()
    for si, x0 in enumerate(starts):
        es = _cma(x0, [ARM_STD_DEG] * 4, lo, hi + 1e-6, budget.middle_popsize, sd + 31 * si)
        for it in range(budget.middle_iters):
            if es.stop():
                break
            xs = es.ask()
            es.tell(xs, [ps.fitness(x) for x in xs])
            if progress and ps.best is not None:
                progress(f"{side} {subtask}: start {si + 1}/{len(starts)} iteration "
                         f"{it + 1}/{budget.middle_iters}, best {ps.best[0]:.3f}")
    if ps.best is None:  # every CMA-ES sample broke a rule: take the best grid pose
        q = starts[0]
        ps.fitness(q)
    assert ps.best is not None
    _, q, _ = ps.best
    res = _finish(scene, ps, side, subtask, q, ps.best[0], ps.best[2], budget, sd,
                  fixed_point, gown, len(cand), t0, "")
    return replace(res, alternatives=ps.alternatives(budget.alternatives,
                                                     budget.alternative_separation_deg),
                   other_q_given=None if other_q_deg is None else tuple(map(float, other_q_deg)))


def finish_candidate(scene: DressingScene, result: SubtaskResult, q_deg: Sequence[float],
                     base_torso: Sequence[float], feasibility: Feasibility, *, budget: Budget,
                     seed: int = 0, fixed_point: FloatArray | None = None,
                     gown: GownSpec | None = None) -> SubtaskResult:
    """Another arm pose for ``result``'s subtask (one of its ``alternatives``, or any pose)
    refined and scored as the middle level's best is: the final robot-only refinement
    warm-started from ``base_torso`` (x, y, theta, torso), with ``fixed_point`` the first
    dressed arm's last waypoint (default: ``result``'s)."""
    t0 = time.perf_counter()
    gown = gown or GownSpec()
    side, subtask = result.side, result.subtask
    if fixed_point is None and result.fixed_point is not None:
        fixed_point = np.asarray(result.fixed_point, float)
    ps, sd = _scorer(scene, side, subtask, feasibility, budget, seed, fixed_point,
                     result.other_q_given, gown)
    bt = tuple(float(v) for v in base_torso)
    warm = RobotResult(RobotEval(0.0, bt[:3], bt[3], None, ""), 0, 0.0)  # type: ignore[arg-type]
    res = _finish(scene, ps, side, subtask, np.asarray(q_deg, float), 0.0, warm, budget, sd,
                  fixed_point, gown, result.n_feasible_grid, t0, "")
    return replace(res, other_q_given=result.other_q_given)


def _finish(scene: DressingScene, ps: _PoseScorer, side: str, subtask: str, q: FloatArray,
            middle_score: float, rr: RobotResult | None, budget: Budget, seed: int,
            fixed_point: FloatArray | None, gown: GownSpec, n_feasible: int, t0: float,
            why: str) -> SubtaskResult:
    """The final robot-only refinement at the high-resolution interpolation, and the result."""
    q = np.asarray(q, float)
    T, labels = ps.trajectory(q, budget.final_steps)
    st = costs.stretch(T[:, :3, 3], fixed_point, gown)
    tq = float(costs.shoulder_torque_cost(scene.participant.arms[side], q[None], side)[0])
    rules = float(ps.rules(q[None])[0])
    scene.set_person_arm(side, q)
    prob = RobotProblem(scene, T, side, ik_step=budget.ik_step)
    warm = None if rr is None else (*rr.best.base, rr.best.torso)
    fin = optimize_robot(prob, popsize=budget.final_popsize, iters=budget.final_iters,
                         seed=seed + 17, warm=warm, stds=PR2_STDS_FINAL, b=100.0, beta=100.0)
    best = fin.best
    # keep the middle level's configuration when the refinement found nothing better
    if rr is not None and (best.graph is None or best.graph.reach < 1.0):
        again = prob.evaluate(*rr.best.base, rr.best.torso, b=100.0, beta=100.0)
        if again.score < best.score:
            best = again
    g = best.graph
    reach = g.reach if g is not None else 0.0
    manip = g.manipulability if g is not None else 0.0
    jp = g.joint_path if g is not None else np.empty((0, 7))
    feasible = rules == 0 and not st.infeasible and g is not None and g.complete
    if rules > 0:
        score = rules
    elif st.infeasible:
        score = st.infeasible_score
    else:  # the plan's score on the middle level's scale (b = beta = 10)
        pr2 = prob.evaluate(*best.base, best.torso).score
        score = TORQUE_WEIGHT * tq + pr2 + st.cost + (10.0 if pr2 >= 0 else 0.0)
    other = "left" if side == "right" else "right"
    return SubtaskResult(
        side=side, subtask=subtask, q_deg=tuple(float(v) for v in q),  # type: ignore[arg-type]
        other_q_deg=tuple(scene.person_arm_q[other]),  # type: ignore[arg-type]
        score=float(score), feasible=bool(feasible), torque_cost=tq,
        stretch_m=st.distance_m, stretch_excess_m=st.excess_m,
        fixed_point=None if fixed_point is None else tuple(float(v) for v in fixed_point),
        base=best.base, torso=float(best.torso), reach=float(reach), manipulability=float(manip),
        robot_score=float(best.score), person_T_tool=T, labels=tuple(labels),
        person_T_gripper=person_T_gripper(T, side), joint_path=jp,
        n_feasible_grid=int(n_feasible),
        evaluations={"middle": ps.n_inner, "robot": ps.n_robot_evals + fin.evaluations},
        seconds=time.perf_counter() - t0, why=why or best.why)


# ---------------------------------------------------------------------- outer level
@dataclass(frozen=True)
class Plan:
    """The chosen subtask sequence (execution order) and every sequence's total."""

    subtasks: tuple[SubtaskResult, ...]
    sequence: str
    total: float
    candidates: dict[str, float]
    seconds: float
    budget: str
    seed: int
    validation: dict = field(default_factory=dict)
    """The check in cloth simulation (:func:`taskcentric.dressing.validate.validate`);
    empty when the plan was not validated."""


def sequences(sleeves: Sequence[str]) -> list[tuple[tuple[str, str], ...]]:
    """Every subtask sequence: per sleeve ``whole_arm`` or ``forearm`` then ``upper_arm``;
    with two sleeves both orders of the arms."""
    opts = (("whole_arm",), ("forearm", "upper_arm"))
    if len(sleeves) == 1:
        return [tuple((sleeves[0], s) for s in o) for o in opts]
    out = []
    for first, second in ((sleeves[0], sleeves[1]), (sleeves[1], sleeves[0])):
        for o1 in opts:
            for o2 in opts:
                out.append(tuple((first, s) for s in o1) + tuple((second, s) for s in o2))
    return out


def label(seq: Sequence[tuple[str, str]]) -> str:
    return " -> ".join(f"{a} {s}" for a, s in seq)


def stop_pool(pool) -> None:
    """Stop a process pool now: pending work cancelled, its workers terminated (Ctrl-C)."""
    pool.shutdown(wait=False, cancel_futures=True)
    for p in list(getattr(pool, "_processes", {}).values()):
        p.terminate()


_WORKER: dict[str, Any] = {}


def _worker_init() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C


def _scene_for(participant) -> DressingScene:
    key = repr(participant)
    if _WORKER.get("key") != key:
        _WORKER["key"] = key
        _WORKER["scene"] = DressingScene(participant)
    return _WORKER["scene"]


def _run_task(args: tuple) -> SubtaskResult:
    participant, side, subtask, feas, budget, seed, fixed, other_q = args
    scene = _scene_for(participant)
    return optimize_subtask(scene, side, subtask, feas, budget=budget, seed=seed,
                            fixed_point=None if fixed is None else np.asarray(fixed),
                            other_q_deg=other_q)


def plan(participant, feasibility: Feasibility, *, budget: str | Budget = "paper",
         seed: int = 0, workers: int = 1, progress: Progress | None = None,
         validation: Any = "default") -> Plan:
    """The outer level: the best subtask sequence for the participant's sleeves.

    Phase 1 optimizes every subtask of every sleeve as the first dressed arm (no
    stretch); phase 2 (two sleeves) every subtask of each arm as the second, with the
    fixed point of the first arm's last subtask (cache key: arm, subtask, fixed point
    rounded to 1 mm). While an arm is dressed the other one rests at its side
    (:func:`taskcentric.dressing.robot_scene.rest_pose`): before it is dressed, and
    after, when the stretch constraint holds its sleeve at the shoulder; so a result
    depends only on its key. Tasks of a phase run in ``workers`` processes.

    ``validation`` (a :class:`taskcentric.dressing.validate.ValidationSettings`, None for
    none, "default" for the budget's) then checks the best sequences in cloth simulation
    and may replace a subtask's pose by the next-best one (:mod:`.validate`)."""
    t0 = time.perf_counter()
    b = budget if isinstance(budget, Budget) else get_budget(budget)
    if not isinstance(workers, int) or workers < 1:
        raise InvalidInputError("workers", workers, "a number of processes >= 1")
    sleeves = tuple(participant.sleeves)
    if not sleeves:
        raise InvalidInputError("participant.sleeves", list(sleeves),
                                "at least one sleeve the person needs help with")
    require_feasible_poses(participant, feasibility, b)
    cache: dict[tuple, SubtaskResult] = {}
    pool = None
    if workers > 1:
        import concurrent.futures as cf
        import multiprocessing as mp

        pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_worker_init,
                                      mp_context=mp.get_context("fork"))
    done = 0

    def run(tasks: list[tuple[tuple, tuple]]) -> None:
        nonlocal done
        todo = [(k, a) for k, a in tasks if k not in cache]
        if pool is None:
            for k, a in todo:
                cache[k] = _run_task(a)
                done += 1
                if progress:
                    r = cache[k]
                    progress(f"[{done}] {r.side} {r.subtask}: score {r.score:.3f}, reach "
                             f"{r.reach:.2f} ({r.seconds:.0f} s)")
            return
        futs = {pool.submit(_run_task, a): k for k, a in todo}
        import concurrent.futures as cf

        for f in cf.as_completed(futs):
            cache[futs[f]] = f.result()
            done += 1
            if progress:
                r = cache[futs[f]]
                progress(f"[{done}] {r.side} {r.subtask}: score {r.score:.3f}, reach "
                         f"{r.reach:.2f} ({r.seconds:.0f} s)")

    try:
        subs = ("whole_arm", "forearm", "upper_arm")
        first = [((s, t, None), (participant, s, t, feasibility, b, seed, None, None))
                 for s in sleeves for t in subs]
        run(first)
        if len(sleeves) == 2:
            second = []
            for a in sleeves:
                o = sleeves[1] if a == sleeves[0] else sleeves[0]
                for last in ("whole_arm", "upper_arm"):
                    fp = tuple(np.round(cache[(a, last, None)].last_waypoint(), 3))
                    for t in subs:
                        if (o, t, fp) not in [k for k, _ in second]:
                            second.append(((o, t, fp), (participant, o, t, feasibility, b, seed,
                                                        fp, None)))
            run(second)
    except BaseException:
        if pool is not None:
            stop_pool(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True)
    results: dict[str, tuple[float, tuple[SubtaskResult, ...]]] = {}
    for seq in sequences(sleeves):
        chosen: list[SubtaskResult] = []
        first_arm = seq[0][0]
        first_last: SubtaskResult | None = None
        for arm, t in seq:
            if arm == first_arm:
                chosen.append(cache[(arm, t, None)])
                first_last = chosen[-1]
            else:
                assert first_last is not None
                fp = tuple(np.round(first_last.last_waypoint(), 3))
                chosen.append(cache[(arm, t, fp)])
        # Eq. 4.8 as a minimisation: psi C_n(N) + the mean of the subtask scores
        total = PSI * len(chosen) + float(np.mean([r.score for r in chosen]))
        results[label(seq)] = (total, tuple(chosen))
    best = min(results, key=lambda k: results[k][0])
    cands = {k: round(v[0], 4) for k, v in results.items()}
    if validation == "default":
        from taskcentric.dressing.validate import VALIDATION

        validation = VALIDATION.get(b.name)
    if validation is None or validation.trials == 0:
        return Plan(results[best][1], best, results[best][0], cands, time.perf_counter() - t0,
                    b.name, int(seed))
    from taskcentric.dressing.validate import validate

    ranked = sorted(((k, v[0], v[1]) for k, v in results.items()), key=lambda r: r[1])
    lab, subs_v, total, report = validate(participant, ranked, feasibility, budget=b,
                                          seed=seed, workers=workers, settings=validation,
                                          progress=progress)
    return Plan(subs_v, lab, total, cands, time.perf_counter() - t0, b.name, int(seed),
                validation=report)


def subtask_record(r: SubtaskResult) -> dict:
    """One plan.json ``subtasks`` entry (the contract of ``dressing plan``)."""

    def wp(T: FloatArray, lab: str | None) -> dict:
        q = Rotation.from_matrix(T[:3, :3]).as_quat()[[3, 0, 1, 2]]
        d = {"position": [round(float(v), 6) for v in T[:3, 3]],
             "quaternion_wxyz": [round(float(v), 6) for v in q]}
        if lab is not None:
            d = {"label": lab, **d}
        return d

    other = "left" if r.side == "right" else "right"
    return {
        "arm": r.side, "subtask": r.subtask,
        "arm_angles_deg": {n: round(float(v), 3) for n, v in zip(DOF_NAMES, r.q_deg,
                                                                  strict=True)},
        "other_arm": {"arm": other, "arm_angles_deg": {
            n: round(float(v), 3) for n, v in zip(DOF_NAMES, r.other_q_deg, strict=True)}},
        "base": {"x": round(r.base[0], 6), "y": round(r.base[1], 6),
                 "theta": round(float(math.remainder(r.base[2], 2 * math.pi)), 6)},
        "torso": round(r.torso, 6),
        "waypoints": [wp(T, lab) for T, lab in zip(r.person_T_tool, r.labels, strict=True)],
        "gripper_waypoints": [wp(T, None) for T in r.person_T_gripper],
        "joint_path": [[round(float(v), 6) for v in row] for row in r.joint_path],
        "reach": round(r.reach, 6), "manipulability": round(r.manipulability, 6),
        "torque_cost": round(r.torque_cost, 6),
        "stretch_m": None if r.stretch_m is None else round(r.stretch_m, 6),
        "fixed_point": None if r.fixed_point is None else [round(v, 6) for v in r.fixed_point],
        "feasible": r.feasible, "score": round(r.score, 6),
        "robot_arm": ROBOT_ARM, "evaluations": dict(r.evaluations),
        "seconds": round(r.seconds, 2), "note": r.why,
    }


__all__ = ["BUDGETS", "Budget", "Feasibility", "GridCensus", "Plan", "RobotProblem",
           "RobotResult", "SubtaskResult", "finish_candidate", "get_budget", "grid_census",
           "interpolate", "optimize_robot", "optimize_subtask", "plan",
           "require_feasible_poses", "sequences", "stop_pool", "subtask_record"]
