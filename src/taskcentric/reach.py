"""The one question: from this configuration, which goals can the arm reach, how well?

For a batch of goal poses the :class:`ReachEvaluator` runs, per goal, the full
sweep of the arm's redundant joint (every IK solution within the soft limits;
a second, finer sweep for the goals the first leaves unreached),
the JLWKI of every solution (Eq. 2.7), and collision checks best-first (highest
JLWKI first) until one solution is collision-free. A goal is reached when such
a solution exists; its dexterity is that solution's JLWKI, the maximum over
collision-free solutions (Eq. 2.8). Everything except the collision calls is
batched across goals and solutions.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.kinematics.base import IKSolver
from taskcentric.kinematics.dexterity import jlwki
from taskcentric.kinematics.solvers import make_solver_pair
from taskcentric.models.robot import ArmKinematics
from taskcentric.models.scene import Scene
from taskcentric.spatial import invert_transform

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ReachResult:
    """Per goal: ``reached`` ``(n,)``, ``jlwki`` ``(n,)`` (0 if not reached), the chosen
    ``q`` ``(n, 7)`` (NaN if not reached), ``n_solutions`` ``(n,)`` in-limit IK
    solutions, and ``n_collision_checks`` made."""

    reached: NDArray[np.bool_]
    jlwki: FloatArray
    q: FloatArray
    n_solutions: NDArray[np.int64]
    n_collision_checks: int
    checks_per_goal: NDArray[np.int64] | None = None

    @property
    def n_goals(self) -> int:
        return int(self.reached.shape[0])


@dataclass(frozen=True)
class ReachCase:
    """One configured scene and the goals to evaluate from it.

    ``qpos`` is the scene's full joint state ``(nq,)`` (the configuration),
    ``torso`` [m] its torso height, ``base_T_goals`` ``(k, 4, 4)`` the goals.
    """

    qpos: FloatArray
    torso: float
    base_T_goals: FloatArray
    world_T_base: FloatArray | None = None


class ReachEvaluator:
    """Reachability and dexterity of goal poses from the scene's current configuration.

    Args:
        scene: the scene; its robot base, torso, furniture and person are used as
            currently configured.
        arm: ``left`` or ``right``.
        solver: an :class:`IKSolver`; defaults to the robot file's backend.
        fine_solver: a finer solver for the goals the first pass leaves unreached
            (no IK solution, or every one in collision); the default backend's
            is the same sweep at a quarter of the step. ``None`` with a given
            ``solver``: one pass only.
        step: sweep step of the redundant joint [rad] for the default solver.
        check_collisions: ``False`` gives kinematic reachability only.
    """

    def __init__(
        self,
        scene: Scene,
        arm: str = "left",
        solver: IKSolver | None = None,
        *,
        fine_solver: IKSolver | None = None,
        step: float = 0.1,
        check_collisions: bool = True,
    ) -> None:
        self.scene = scene
        self.kin = ArmKinematics(scene.robot, arm)
        self.arm = self.kin.side
        if solver is None:
            solver, fine_solver = make_solver_pair(scene.robot.ik_backend, self.kin, step)
        self.solver = solver
        self.fine_solver = fine_solver
        self.lower, self.upper = self.kin.arm.limits("soft")
        self.check_collisions = check_collisions
        self._geom_ids, self._geom_link, self._link_T_geom = scene.arm_geom_layout(self.arm)
        ids = self._geom_ids
        if ids.size and np.array_equal(ids, np.arange(ids[0], ids[0] + ids.size)):
            self._geom_ids = slice(int(ids[0]), int(ids[0]) + ids.size)  # a view, not a copy

    def case(self, world_T_goals: FloatArray) -> ReachCase:
        """Snapshot the scene's current configuration with goals given in the world."""
        base_T = invert_transform(self.scene.world_T_base()) @ np.asarray(world_T_goals)
        return ReachCase(
            self.scene.data.qpos.copy(), float(self.scene.values["torso"]), base_T.reshape(-1, 4, 4)
        )

    def evaluate_many(self, cases: list[ReachCase]) -> list[ReachResult]:
        """Evaluate many configurations at once: one IK and one JLWKI batch for all
        their goals, then collision checks best-first, each configuration's goals in
        its own scene state. This is how a search evaluates a population. The scene's
        state is restored afterwards."""
        if not cases:
            return []
        sizes = np.array([c.base_T_goals.shape[0] for c in cases])
        T = np.concatenate([c.base_T_goals for c in cases])
        torso = np.repeat([c.torso for c in cases], sizes)
        owner = np.repeat(np.arange(len(cases)), sizes)
        W = np.stack([self._world_T_base(c) for c in cases])[owner]
        saved = self.scene.data.qpos.copy()
        try:
            flat = self._evaluate(
                T, torso, owner, lambda k: self.scene.begin_arm_checks(self.arm, cases[k].qpos), W
            )
        finally:
            self.scene.data.qpos[:] = saved
            mujoco.mj_kinematics(self.scene.model, self.scene.data)
        out, start = [], 0
        for k in sizes:
            sl = slice(start, start + k)
            cpg = flat.checks_per_goal[sl]
            out.append(
                ReachResult(
                    flat.reached[sl],
                    flat.jlwki[sl],
                    flat.q[sl],
                    flat.n_solutions[sl],
                    int(cpg.sum()),
                    cpg,
                )
            )
            start += k
        return out

    def evaluate_task(self, task) -> ReachResult:
        """Evaluate a task's goals in the scene's current configuration."""
        return self.evaluate_world(self.scene.goals_world(task))

    def evaluate_world(self, world_T_goals: FloatArray) -> ReachResult:
        base_T_goals = invert_transform(self.scene.world_T_base()) @ world_T_goals
        return self.evaluate_base(base_T_goals)

    def evaluate_base(self, base_T_goals: FloatArray) -> ReachResult:
        """Evaluate goals given in ``base_link`` ``(n, 4, 4)`` in the scene as configured."""
        base_T_goals = np.asarray(base_T_goals, dtype=float).reshape(-1, 4, 4)
        n = base_T_goals.shape[0]
        torso = np.full(n, float(self.scene.values["torso"]))
        adr = self.scene.arm_qpos_adr[self.arm]
        saved = self.scene.data.qpos[adr].copy()
        try:
            return self._evaluate(
                base_T_goals,
                torso,
                np.zeros(n, dtype=np.int64),
                lambda k: self.scene.begin_arm_checks(self.arm),
                np.broadcast_to(self.scene.world_T_base(), (n, 4, 4)),
            )
        finally:
            self.scene.data.qpos[adr] = saved
            mujoco.mj_kinematics(self.scene.model, self.scene.data)

    def _world_T_base(self, case: ReachCase) -> FloatArray:
        if case.world_T_base is not None:
            return case.world_T_base
        saved = self.scene.data.qpos.copy()
        self.scene.data.qpos[:] = case.qpos
        mujoco.mj_kinematics(self.scene.model, self.scene.data)
        W = self.scene.world_T_base()
        self.scene.data.qpos[:] = saved
        mujoco.mj_kinematics(self.scene.model, self.scene.data)
        return W

    def _evaluate(
        self,
        base_T_goals: FloatArray,
        torso: FloatArray,
        owner: NDArray[np.int64],
        enter,
        world_T_base: FloatArray,
    ) -> ReachResult:
        res = self._pass(self.solver, base_T_goals, torso, owner, enter, world_T_base)
        if self.fine_solver is None or res.reached.all():
            return res
        todo = np.flatnonzero(~res.reached)
        fine = self._pass(self.fine_solver, base_T_goals[todo], torso[todo], owner[todo], enter,
                          world_T_base[todo])
        reached, jl, q = res.reached.copy(), res.jlwki.copy(), res.q.copy()
        n_sol, checks = res.n_solutions.copy(), res.checks_per_goal.copy()
        reached[todo] = fine.reached
        jl[todo] = fine.jlwki
        q[todo] = fine.q
        n_sol[todo] += fine.n_solutions
        checks[todo] += fine.checks_per_goal
        return ReachResult(reached, jl, q, n_sol, int(checks.sum()), checks)

    def _pass(
        self,
        solver: IKSolver,
        base_T_goals: FloatArray,
        torso: FloatArray,
        owner: NDArray[np.int64],
        enter,
        world_T_base: FloatArray,
    ) -> ReachResult:
        """One sweep: IK, JLWKI, then per goal (grouped by ``owner``, whose scene state
        ``enter(owner)`` loads) collision checks in decreasing JLWKI until one is free.

        The arm's collision geoms are placed for every candidate at once by batched
        forward kinematics (``world_T_base`` per goal), so a check is one
        ``mj_collision`` call with no kinematics."""
        n = base_T_goals.shape[0]
        ik = solver.solve(base_T_goals, torso)
        reached = np.zeros(n, dtype=bool)
        best = np.zeros(n)
        q_best = np.full((n, self.kin.n_joints), np.nan)
        counts = np.bincount(ik.goal_index, minlength=n).astype(np.int64)
        checks = np.zeros(n, dtype=np.int64)
        if ik.q.shape[0] == 0:
            return ReachResult(reached, best, q_best, counts, 0, checks)
        J = self.kin.jacobian(torso[ik.goal_index], ik.q)
        score = jlwki(J, ik.q, self.lower, self.upper)
        order = np.lexsort((-score, ik.goal_index))  # best first within each goal
        gi, sc, qs = ik.goal_index[order], score[order], ik.q[order]
        starts = np.searchsorted(gi, np.arange(n + 1))
        goals = np.flatnonzero(counts)
        if not self.check_collisions:
            first = starts[goals]
            reached[goals] = True
            best[goals] = sc[first]
            q_best[goals] = qs[first]
            return ReachResult(reached, best, q_best, counts, 0, checks)
        # world poses of the arm's collision geoms for every candidate: (N, k, 4, 4)
        links = self.kin.link_poses(torso[gi], qs)[:, self._geom_link]
        G = world_T_base[gi][:, None] @ links @ self._link_T_geom
        gpos = G[:, :, :3, 3]
        gmat = G[:, :, :3, :3].reshape(G.shape[0], G.shape[1], 9)
        ids = self._geom_ids
        hits = self.scene.arm_hits_posed
        current = None
        for g in goals[np.argsort(owner[goals], kind="stable")]:
            if owner[g] != current:
                current = owner[g]
                enter(current)
            for i in range(starts[g], starts[g + 1]):
                checks[g] += 1
                if not hits(ids, gpos[i], gmat[i]):
                    reached[g] = True
                    best[g] = sc[i]
                    q_best[g] = qs[i]
                    break
        return ReachResult(reached, best, q_best, counts, int(checks.sum()), checks)
