"""Choosing an IK backend by the name a robot file gives."""

from __future__ import annotations

from taskcentric.errors import UnknownNameError
from taskcentric.kinematics.base import IKSolver

BACKENDS = ("pr2_analytic", "ikfast")


def make_solver(backend: str, arm, step: float = 0.1) -> IKSolver:
    """The named IK backend for ``arm`` (an ``ArmKinematics``), with the arm's soft limits.

    ``pr2_analytic`` sweeps shoulder pan in closed form (vectorized);
    ``ikfast`` calls ``pr2-ikfast`` once per upper-arm-roll value (the reference).
    """
    lower, upper = arm.arm.limits("soft")
    cont = arm.arm.continuous
    if backend == "pr2_analytic":
        from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK

        return Pr2AnalyticIK(arm.side, lower, upper, cont, pan_step=step)
    if backend == "ikfast":
        from taskcentric.kinematics.ikfast_backend import IkfastIK

        return IkfastIK(arm.side, lower, upper, cont, roll_step=step)
    raise UnknownNameError("IK backend", backend, BACKENDS)
