"""The one question: from this configuration, which goals can the arm reach, how well?

For a batch of goal poses the :class:`ReachEvaluator` runs, per goal, the full
sweep of the arm's redundant joint (every IK solution within the soft limits),
the JLWKI of every solution (Eq. 2.7), and collision checks best-first (highest
JLWKI first) until one solution is collision-free. A goal is reached when such
a solution exists; its dexterity is that solution's JLWKI, the maximum over
collision-free solutions (Eq. 2.8). Everything except the collision calls is
batched across goals and solutions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taskcentric.kinematics.base import IKSolver
from taskcentric.kinematics.solvers import make_solver
from taskcentric.kinematics.dexterity import jlwki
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

    @property
    def n_goals(self) -> int:
        return int(self.reached.shape[0])


class ReachEvaluator:
    """Reachability and dexterity of goal poses from the scene's current configuration.

    Args:
        scene: the scene; its robot base, torso, furniture and person are used as
            currently configured.
        arm: ``left`` or ``right``.
        solver: an :class:`IKSolver`; defaults to the robot file's backend.
        step: sweep step of the redundant joint [rad] for the default solver.
        check_collisions: ``False`` gives kinematic reachability only.
    """

    def __init__(
        self,
        scene: Scene,
        arm: str = "left",
        solver: IKSolver | None = None,
        *,
        step: float = 0.1,
        check_collisions: bool = True,
    ) -> None:
        self.scene = scene
        self.kin = ArmKinematics(scene.robot, arm)
        self.arm = self.kin.side
        self.solver = solver or make_solver(scene.robot.ik_backend, self.kin, step)
        self.lower, self.upper = self.kin.arm.limits("soft")
        self.check_collisions = check_collisions

    def evaluate_task(self, task) -> ReachResult:
        """Evaluate a task's goals in the scene's current configuration."""
        return self.evaluate_world(self.scene.goals_world(task))

    def evaluate_world(self, world_T_goals: FloatArray) -> ReachResult:
        base_T_goals = invert_transform(self.scene.world_T_base()) @ world_T_goals
        return self.evaluate_base(base_T_goals)

    def evaluate_base(self, base_T_goals: FloatArray) -> ReachResult:
        """Evaluate goals given in ``base_link`` ``(n, 4, 4)`` at the scene's torso height."""
        base_T_goals = np.asarray(base_T_goals, dtype=float).reshape(-1, 4, 4)
        n = base_T_goals.shape[0]
        torso = self.scene.values["torso"]
        ik = self.solver.solve(base_T_goals, torso)
        reached = np.zeros(n, dtype=bool)
        best = np.zeros(n)
        q_best = np.full((n, self.kin.n_joints), np.nan)
        counts = np.bincount(ik.goal_index, minlength=n).astype(np.int64)
        if ik.q.shape[0] == 0:
            return ReachResult(reached, best, q_best, counts, 0)
        J = self.kin.jacobian(torso, ik.q)
        score = jlwki(J, ik.q, self.lower, self.upper)
        # best first within each goal
        order = np.lexsort((-score, ik.goal_index))
        gi, sc, qs = ik.goal_index[order], score[order], ik.q[order]
        starts = np.searchsorted(gi, np.arange(n))
        rank = np.arange(gi.shape[0]) - starts[gi]
        checks = 0
        if not self.check_collisions:
            first = rank == 0
            reached[gi[first]] = True
            best[gi[first]] = sc[first]
            q_best[gi[first]] = qs[first]
            return ReachResult(reached, best, q_best, counts, 0)
        pending = np.ones(gi.shape[0], dtype=bool)
        r = 0
        while pending.any():
            sel = np.flatnonzero(pending & (rank == r))
            if sel.size == 0:
                break
            hit = self.scene.arm_collides(qs[sel], self.arm)
            checks += sel.size
            free = sel[~hit]
            reached[gi[free]] = True
            best[gi[free]] = sc[free]
            q_best[gi[free]] = qs[free]
            pending &= ~reached[gi]
            r += 1
        return ReachResult(reached, best, q_best, counts, checks)
