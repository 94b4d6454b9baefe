"""Reference PR2 arm IK on ``pr2_ikfast`` (OpenRAVE ikfast, Transform6D), sweeping upper-arm roll.

ikfast takes ``[torso, upper_arm_roll]`` as free values, targets the gripper tool
frame in ``base_link`` and returns every solution in ``(-pi, pi]`` without
looking at joint limits. ``pr2_ikfast.sample_ik_solution`` samples the roll only
in ``[-pi, pi]`` and expects base_footprint targets; this backend instead sweeps
the whole roll range (the left arm's reaches 3.75 rad, the right's -3.75 rad),
like OpenRAVE's ``FindIKSolutions`` with free increment 0.1 rad.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pr2_ikfast.ikLeft import leftFK, leftIK
from pr2_ikfast.ikRight import rightFK, rightIK

from taskcentric.errors import InvalidInputError
from taskcentric.kinematics.base import Arm, IKBatchResult
from taskcentric.kinematics.pr2_limits import JointLimits, check_arm, check_goals, sweep_values

FloatArray = NDArray[np.float64]

_IK = {"left": leftIK, "right": rightIK}
_FK = {"left": leftFK, "right": rightFK}
ROLL_INDEX = 2  # upper-arm roll among the 7 arm joints


def ikfast_fk(arm: Arm, torso: float, q7: ArrayLike) -> FloatArray:
    """``base_T_tool`` ``(4, 4)`` from ikfast's FK for torso [m] and ``(7,)`` arm joints [rad]."""
    arm = check_arm(arm)
    q = np.asarray(q7, dtype=float)
    if q.shape != (7,):
        raise InvalidInputError("q7 shape", q.shape, "(7,)")
    pos, rot = _FK[arm]([float(torso), *map(float, q)])
    T = np.eye(4)
    T[:3, :3] = rot
    T[:3, 3] = pos
    return T


def ikfast_raw(arm: Arm, base_T_tool: ArrayLike, torso: float, roll: float) -> FloatArray:
    """ikfast's own solutions ``(k, 7)`` [rad] at one roll value, unfiltered (``k`` may be 0).

    The roll column echoes ``roll`` exactly; the others are in ``(-pi, pi]``.
    """
    arm = check_arm(arm)
    T = np.asarray(base_T_tool, dtype=float)
    sols = _IK[arm](T[:3, :3].tolist(), T[:3, 3].tolist(), [float(torso), float(roll)])
    if not sols:
        return np.empty((0, 7))
    return np.asarray(sols, dtype=float)[:, 1:]


class IkfastIK:
    """All in-limit PR2 arm IK solutions from ikfast over a sweep of upper-arm roll.

    Args:
        arm: ``"left"`` or ``"right"``.
        lower: ``(7,)`` lower joint limits [rad].
        upper: ``(7,)`` upper joint limits [rad].
        continuous: ``(7,)`` which joints are continuous (wrapped, never limit-checked).
        roll_step: spacing of the upper-arm roll sweep [rad]; the sweep covers
            ``[lower[2], upper[2]]`` with both ends included.
        roll_values: explicit roll samples [rad] instead of the sweep.
    """

    n_joints = 7

    def __init__(
        self,
        arm: Arm,
        lower: ArrayLike,
        upper: ArrayLike,
        continuous: Sequence[bool] | ArrayLike,
        roll_step: float = 0.1,
        roll_values: ArrayLike | None = None,
    ) -> None:
        self.arm: Arm = check_arm(arm)
        self.limits = JointLimits(lower, upper, continuous)
        if self.limits.n_joints != 7:
            raise InvalidInputError("number of joint limits", self.limits.n_joints, "7")
        self.roll_step = roll_step
        if roll_values is None:
            lo, hi = self.limits.lower[ROLL_INDEX], self.limits.upper[ROLL_INDEX]
            self.roll_values = sweep_values(lo, hi, roll_step)
        else:
            self.roll_values = np.atleast_1d(np.asarray(roll_values, dtype=float))
            if self.roll_values.ndim != 1 or self.roll_values.size == 0:
                raise InvalidInputError("roll_values", roll_values, "a non-empty 1-D array [rad]")

    def solve(self, base_T_tool: ArrayLike, torso: float | ArrayLike) -> IKBatchResult:
        """All in-limit solutions for goals ``(n, 4, 4)`` in base_link at torso [m]."""
        T, t = check_goals(base_T_tool, torso)
        ik = _IK[self.arm]
        rolls = [float(r) for r in self.roll_values]
        rows: list[list[float]] = []
        idx: list[int] = []
        for i in range(T.shape[0]):
            rot, trans, torso_i = T[i, :3, :3].tolist(), T[i, :3, 3].tolist(), float(t[i])
            for r in rolls:
                sols = ik(rot, trans, [torso_i, r])
                if sols:
                    rows.extend(s[1:] for s in sols)
                    idx.extend([i] * len(sols))
        if not rows:
            return IKBatchResult(np.empty((0, 7)), np.empty(0, dtype=np.int64), int(T.shape[0]))
        # An in-limit roll sample is echoed and kept as is; the rest are unwrapped.
        q, ok = self.limits.apply(np.asarray(rows, dtype=float))
        return IKBatchResult(q[ok], np.asarray(idx, dtype=np.int64)[ok], int(T.shape[0]))
