"""PR2 arm soft joint limits, and the limit handling every IK backend shares.

Joint order (both arms): shoulder pan, shoulder lift, upper-arm roll, elbow flex,
forearm roll, wrist flex, wrist roll. Forearm roll and wrist roll are continuous;
their entries in :data:`PR2_SOFT_LIMITS` are ``(-pi, pi]``, the range solutions
are wrapped into, and are never used to reject a solution.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.kinematics.base import ARMS, Arm
from taskcentric.spatial import wrap_angle

if TYPE_CHECKING:
    from taskcentric.kinematics.ikfast_backend import IkfastIK
    from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK

PR2_JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan",
    "shoulder_lift",
    "upper_arm_roll",
    "elbow_flex",
    "forearm_roll",
    "wrist_flex",
    "wrist_roll",
)

PR2_CONTINUOUS: tuple[bool, ...] = (False, False, False, False, True, False, True)

# Soft limits [rad] (safety_controller soft_lower/upper_limit of pr2.urdf for pan, lift,
# roll; elbow and wrist flex stop 0.15 / 0.1 rad short of straight).
_LIFT = (-0.3536, 1.2963)
_ELBOW = (-2.1213, -0.15)
_WRIST_FLEX = (-2.0, -0.1)
_PI = float(np.pi)

PR2_SOFT_LIMITS: dict[Arm, tuple[NDArray[np.float64], NDArray[np.float64]]] = {
    "left": (
        np.array([-0.564601836603, _LIFT[0], -0.65, _ELBOW[0], -_PI, _WRIST_FLEX[0], -_PI]),
        np.array([2.1353981634, _LIFT[1], 3.75, _ELBOW[1], _PI, _WRIST_FLEX[1], _PI]),
    ),
    "right": (
        np.array([-2.1353981634, _LIFT[0], -3.75, _ELBOW[0], -_PI, _WRIST_FLEX[0], -_PI]),
        np.array([0.564601836603, _LIFT[1], 0.65, _ELBOW[1], _PI, _WRIST_FLEX[1], _PI]),
    ),
}
for _lo, _hi in PR2_SOFT_LIMITS.values():
    _lo.flags.writeable = False
    _hi.flags.writeable = False


def check_arm(arm: str) -> Arm:
    """``arm`` if it is ``"left"`` or ``"right"``, else :class:`UnknownNameError`."""
    if arm not in ARMS:
        raise UnknownNameError("arm", arm, ARMS)
    return arm  # type: ignore[return-value]


def sweep_values(lower: float, upper: float, step: float) -> NDArray[np.float64]:
    """Evenly spaced values covering ``[lower, upper]``, both ends included, spacing <= ``step``."""
    if not step > 0:
        raise InvalidInputError("step", step, "a positive angle [rad]")
    n = int(np.ceil((upper - lower) / step - 1e-9)) + 1
    return np.linspace(lower, upper, max(n, 1))


class JointLimits:
    """Limits of a serial arm and the unwrap / filter / wrap rule every backend applies.

    Args:
        lower: ``(n_joints,)`` lower limits [rad]; ignored for continuous joints.
        upper: ``(n_joints,)`` upper limits [rad]; ignored for continuous joints.
        continuous: ``(n_joints,)`` which joints are continuous.
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike, continuous: ArrayLike) -> None:
        self.lower = np.array(lower, dtype=float)
        self.upper = np.array(upper, dtype=float)
        self.continuous = np.array(continuous, dtype=bool)
        n = self.lower.shape
        if len(n) != 1 or self.upper.shape != n or self.continuous.shape != n:
            raise InvalidInputError(
                "lower/upper/continuous shapes",
                (self.lower.shape, self.upper.shape, self.continuous.shape),
                "three equal 1-D shapes (n_joints,)",
            )
        bad = ~self.continuous & ~(self.lower <= self.upper)
        if bad.any():
            raise InvalidInputError(
                "lower <= upper", np.flatnonzero(bad).tolist(), "for every joint"
            )
        self.n_joints = int(n[0])

    def apply(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Unwrap revolute joints into limits, wrap continuous ones; mask rows within limits.

        A revolute joint value ``v`` is replaced by the first of ``v``, ``v + 2 pi``,
        ``v - 2 pi`` that lies within its limits (solvers return angles in
        ``(-pi, pi]`` while e.g. the PR2 left upper-arm roll reaches 3.75 rad).

        Args:
            q: ``(..., n_joints)`` joint values [rad]; NaNs are rejected, not propagated.

        Returns:
            The adjusted ``(..., n_joints)`` values and the ``(...)`` in-limit mask.
        """
        lo, hi = self.lower, self.upper
        two_pi = 2.0 * np.pi
        out = np.empty_like(q)
        ok = np.ones(q.shape[:-1], dtype=bool)
        for j in range(self.n_joints):
            v = q[..., j]
            if self.continuous[j]:
                with np.errstate(invalid="ignore"):  # inf -> NaN, masked just below
                    out[..., j] = wrap_angle(v)
                ok &= np.isfinite(v)
                continue
            inside = (v >= lo[j]) & (v <= hi[j])
            vp, vm = v + two_pi, v - two_pi
            inside_p = (vp >= lo[j]) & (vp <= hi[j])
            inside_m = (vm >= lo[j]) & (vm <= hi[j])
            out[..., j] = np.where(inside, v, np.where(inside_p, vp, vm))
            ok &= inside | inside_p | inside_m
        return out, ok


def make_pr2_solver(
    arm: Arm, backend: Literal["analytic", "ikfast"] = "analytic", step: float = 0.1
) -> Pr2AnalyticIK | IkfastIK:
    """A PR2 arm IK solver with :data:`PR2_SOFT_LIMITS`.

    Args:
        arm: ``"left"`` or ``"right"``.
        backend: ``"analytic"`` (vectorized numpy, closed form, sweeps upper-arm
            roll like ikfast) or ``"ikfast"`` (``pr2_ikfast``, one call per roll value).
        step: spacing of the redundancy sweep [rad].
    """
    arm = check_arm(arm)
    lower, upper = PR2_SOFT_LIMITS[arm]
    if backend == "analytic":
        from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK

        return Pr2AnalyticIK(arm, lower, upper, PR2_CONTINUOUS, pan_step=step, refine_step=None,
                             sweep="roll")
    if backend == "ikfast":
        from taskcentric.kinematics.ikfast_backend import IkfastIK

        return IkfastIK(arm, lower, upper, PR2_CONTINUOUS, roll_step=step)
    raise UnknownNameError("IK backend", backend, ("analytic", "ikfast"))


def check_goals(
    base_T_tool: ArrayLike, torso: float | ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Goals as ``(n, 4, 4)`` (a single ``(4, 4)`` is a batch of one) and torso as ``(n,)`` [m]."""
    T = np.asarray(base_T_tool, dtype=float)
    if T.ndim == 2:
        T = T[None]
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise InvalidInputError("base_T_tool shape", T.shape, "(n, 4, 4) or (4, 4)")
    t = np.asarray(torso, dtype=float)
    if t.ndim > 1 or (t.ndim == 1 and t.shape[0] != T.shape[0]):
        raise InvalidInputError("torso shape", t.shape, f"a scalar or ({T.shape[0]},)")
    return T, np.broadcast_to(t, (T.shape[0],)).astype(float)
