"""Choosing an IK backend by the name a robot file gives."""

from __future__ import annotations

from taskcentric.errors import UnknownNameError
from taskcentric.kinematics.base import IKSolver

BACKENDS = ("pr2_analytic", "pr2_analytic_pan", "ikfast")


def make_solver(backend: str, arm, step: float = 0.1) -> IKSolver:
    """The named IK backend for ``arm`` (an ``ArmKinematics``), with the arm's soft limits.

    ``pr2_analytic`` sweeps upper-arm roll in closed form, vectorized (ikfast's
    parameterization: the same solutions at the same roll values);
    ``pr2_analytic_pan`` sweeps shoulder pan instead, with a 4x finer second pass
    for goals the sweep finds nothing for;
    ``ikfast`` calls ``pr2-ikfast`` once per upper-arm-roll value (the reference).
    """
    lower, upper = arm.arm.limits("soft")
    cont = arm.arm.continuous
    if backend == "pr2_analytic":
        from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK

        return Pr2AnalyticIK(
            arm.side, lower, upper, cont, pan_step=step, refine_step=None, sweep="roll"
        )
    if backend == "pr2_analytic_pan":
        from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK

        # a second, 4x finer pass for the goals the sweep misses (see Pr2AnalyticIK)
        return Pr2AnalyticIK(arm.side, lower, upper, cont, pan_step=step, refine_step=step / 4)
    if backend == "ikfast":
        from taskcentric.kinematics.ikfast_backend import IkfastIK

        return IkfastIK(arm.side, lower, upper, cont, roll_step=step)
    raise UnknownNameError("IK backend", backend, BACKENDS)


def make_solver_pair(backend: str, arm, step: float = 0.1) -> tuple[IKSolver, IKSolver | None]:
    """A coarse solver for every goal and a finer one for the goals it leaves unreached.

    For ``pr2_analytic_pan`` the coarse sweep is ``step`` and the fine one ``step / 4``
    (no internal second pass in either: the reach evaluator decides which goals
    need the fine sweep, after collision checks). Other backends: ``(solver, None)``.
    """
    if backend != "pr2_analytic_pan":
        return make_solver(backend, arm, step), None
    from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK

    lower, upper = arm.arm.limits("soft")
    cont = arm.arm.continuous
    return (
        Pr2AnalyticIK(arm.side, lower, upper, cont, pan_step=step, refine_step=None),
        Pr2AnalyticIK(arm.side, lower, upper, cont, pan_step=step / 4, refine_step=None),
    )
