"""The protocol every IK backend implements, so another robot's solver plugs in.

A backend answers, for a batch of tool poses expressed in the robot's
``base_link`` frame, *all* arm solutions within the joint limits it was built
with, sweeping the arm's redundant degree of freedom over its whole range.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

Arm = Literal["left", "right"]
ARMS: tuple[Arm, ...] = ("left", "right")


@dataclass(frozen=True)
class IKBatchResult:
    """All IK solutions for a batch of goal poses.

    Attributes:
        q: ``(n_solutions, n_joints)`` joint values [rad], every row within limits,
            continuous joints wrapped into ``(-pi, pi]``.
        goal_index: ``(n_solutions,)`` index of the goal each row solves.
        n_goals: number of goals in the query (some may have no row).
    """

    q: NDArray[np.float64]
    goal_index: NDArray[np.int64]
    n_goals: int

    def for_goal(self, i: int) -> NDArray[np.float64]:
        """The ``(k, n_joints)`` solutions of goal ``i``."""
        return self.q[self.goal_index == i]


@runtime_checkable
class IKSolver(Protocol):
    """An arm's IK: ``solve`` maps base-frame tool poses to every in-limit solution."""

    arm: Arm
    n_joints: int

    def solve(
        self, base_T_tool: NDArray[np.float64], torso: float | NDArray[np.float64]
    ) -> IKBatchResult:
        """Solve for ``base_T_tool`` ``(n, 4, 4)`` at torso height(s) [m] (scalar or ``(n,)``)."""
        ...
