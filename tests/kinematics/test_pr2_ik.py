"""PR2 arm IK: closed-form numpy solver against the ikfast reference, solution for solution."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.kinematics.base import ARMS, IKSolver
from taskcentric.kinematics.ikfast_backend import IkfastIK, ikfast_fk, ikfast_raw
from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK, pr2_arm_fk, solve_all_branches
from taskcentric.kinematics.pr2_limits import (
    PR2_CONTINUOUS,
    PR2_SOFT_LIMITS,
    JointLimits,
    make_pr2_solver,
    sweep_values,
)
from taskcentric.spatial import wrap_angle

TORSO_RANGE = (0.0, 0.33)


def random_in_limits(rng: np.random.Generator, arm: str, n: int) -> np.ndarray:
    lo, hi = PR2_SOFT_LIMITS[arm]
    return rng.uniform(lo, hi, size=(n, 7))


def pose_errors(T_a: np.ndarray, T_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation [rad] errors; the rotation via quaternions, exact near 0."""
    dp = np.linalg.norm(T_a[..., :3, 3] - T_b[..., :3, 3], axis=-1)
    R = np.swapaxes(T_a[..., :3, :3], -1, -2) @ T_b[..., :3, :3]
    dr = Rotation.from_matrix(R.reshape(-1, 3, 3)).magnitude().reshape(R.shape[:-2])
    return dp, dr


def joint_distance(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Max over joints of the angular difference, modulo 2 pi, ``(...)``."""
    return np.abs(wrap_angle(q_a - q_b)).max(axis=-1)


def in_limits(arm: str, q: np.ndarray) -> bool:
    lo, hi = PR2_SOFT_LIMITS[arm]
    cont = np.array(PR2_CONTINUOUS)
    ok_rev = ((q >= lo) & (q <= hi))[:, ~cont].all()
    ok_cont = ((q > -np.pi) & (q <= np.pi))[:, cont].all()
    return bool(ok_rev and ok_cont)


def analytic(arm: str, **kw) -> Pr2AnalyticIK:
    lo, hi = PR2_SOFT_LIMITS[arm]
    return Pr2AnalyticIK(arm, lo, hi, PR2_CONTINUOUS, **kw)


def ikfast(arm: str, **kw) -> IkfastIK:
    lo, hi = PR2_SOFT_LIMITS[arm]
    return IkfastIK(arm, lo, hi, PR2_CONTINUOUS, **kw)


@pytest.mark.parametrize("arm", ARMS)
def test_fk_matches_ikfast_fk(arm):
    rng = np.random.default_rng(1)
    q = random_in_limits(rng, arm, 500)
    torso = rng.uniform(*TORSO_RANGE, size=500)
    T = pr2_arm_fk(arm, torso, q)
    T_ref = np.stack([ikfast_fk(arm, torso[i], q[i]) for i in range(500)])
    dp, dr = pose_errors(T, T_ref)
    assert dp.max() < 1e-9
    assert dr.max() < 1e-9
    # Spot value from the facts table: tool at q = 0.
    T0 = pr2_arm_fk(arm, 0.1, np.zeros(7))[0]
    y = 0.188 if arm == "left" else -0.188
    np.testing.assert_allclose(T0[:3, 3], [0.951, y, 0.839675], atol=1e-12)
    np.testing.assert_allclose(T0[:3, :3], np.eye(3), atol=1e-12)


@pytest.mark.parametrize("arm", ARMS)
def test_analytic_solutions_reproduce_goal_and_respect_limits(arm):
    rng = np.random.default_rng(2)
    n = 300
    q = random_in_limits(rng, arm, n)
    torso = rng.uniform(*TORSO_RANGE, size=n)
    goals = pr2_arm_fk(arm, torso, q)
    res = analytic(arm).solve(goals, torso)
    assert res.n_goals == n
    assert res.q.shape[1] == 7 and res.q.shape[0] == res.goal_index.shape[0] > n
    assert np.isfinite(res.q).all()
    assert in_limits(arm, res.q)
    gi = res.goal_index
    dp, dr = pose_errors(pr2_arm_fk(arm, torso[gi], res.q), goals[gi])
    assert dp.max() < 1e-6 and dr.max() < 1e-6
    T_ref = np.stack(
        [ikfast_fk(arm, torso[g], qq) for g, qq in zip(gi[::7], res.q[::7], strict=True)]
    )
    dp, dr = pose_errors(T_ref, goals[gi[::7]])
    assert dp.max() < 1e-6 and dr.max() < 1e-6
    # Goals reached with an in-limit q are solved at some pan on the 0.1 rad grid, bar the
    # odd one whose self-motion leaves the limits between grid points.
    solved = np.bincount(gi, minlength=n) > 0
    assert solved.mean() >= 0.97


@pytest.mark.parametrize("arm", ARMS)
def test_analytic_contains_the_generating_configuration(arm):
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = random_in_limits(rng, arm, 1)[0]
        torso = rng.uniform(*TORSO_RANGE)
        goal = pr2_arm_fk(arm, torso, q)
        sols = analytic(arm, pan_values=[q[0]]).solve(goal, torso).for_goal(0)
        assert len(sols) > 0
        assert joint_distance(sols, q).min() < 1e-6
        # And the roll is returned inside limits, not 2 pi away.
        assert np.abs(sols[np.argmin(joint_distance(sols, q)), 2] - q[2]) < 1e-6


@pytest.mark.parametrize("arm", ARMS)
def test_analytic_solutions_are_ikfast_solutions(arm):
    """Each analytic solution, fed to ikfast at its roll, is among ikfast's answers."""
    rng = np.random.default_rng(4)
    n = 40
    q = random_in_limits(rng, arm, n)
    torso = rng.uniform(*TORSO_RANGE, size=n)
    goals = pr2_arm_fk(arm, torso, q)
    res = analytic(arm, pan_step=0.25).solve(goals, torso)
    assert len(res.q) > n
    worst = 0.0
    for g, sol in zip(res.goal_index, res.q, strict=True):
        raw = ikfast_raw(arm, goals[g], torso[g], sol[2])
        assert len(raw) > 0
        assert np.all(raw[:, 2] == sol[2])  # the free value is echoed exactly
        worst = max(worst, joint_distance(raw, sol).min())
    assert worst < 1e-6


@pytest.mark.parametrize("arm", ARMS)
def test_ikfast_contains_the_generating_configuration(arm):
    rng = np.random.default_rng(5)
    lo, hi = PR2_SOFT_LIMITS[arm]
    for _ in range(200):
        q = random_in_limits(rng, arm, 1)[0]
        torso = rng.uniform(*TORSO_RANGE)
        goal = pr2_arm_fk(arm, torso, q)[0]
        raw = ikfast_raw(arm, goal, torso, q[2])
        assert joint_distance(raw, q).min() < 1e-6
        # The backend at a roll grid holding q's roll returns q itself, unwrapped.
        sols = IkfastIK(arm, lo, hi, PR2_CONTINUOUS, roll_values=[q[2]]).solve(goal, torso).q
        expect = q.copy()
        expect[[4, 6]] = wrap_angle(q[[4, 6]])
        assert np.abs(sols - expect).max(axis=1).min() < 1e-6


def test_ikfast_sweep_reaches_left_roll_beyond_pi():
    arm = "left"
    solver = ikfast(arm)
    assert solver.roll_values[0] == PR2_SOFT_LIMITS[arm][0][2]
    assert solver.roll_values[-1] == PR2_SOFT_LIMITS[arm][1][2]
    assert (solver.roll_values > np.pi).sum() >= 5
    assert np.diff(solver.roll_values).max() <= 0.1 + 1e-12
    rng = np.random.default_rng(6)
    big_rolls = solver.roll_values[solver.roll_values > np.pi]
    for roll in big_rolls:
        q = random_in_limits(rng, arm, 1)[0]
        q[2] = roll
        goal = pr2_arm_fk(arm, 0.2, q)
        res = solver.solve(goal, 0.2)
        assert (res.q[:, 2] > np.pi).any()
        # The generating q (roll beyond pi) is itself returned.
        expect = q.copy()
        expect[[4, 6]] = wrap_angle(q[[4, 6]])
        assert np.abs(res.q - expect).max(axis=1).min() < 1e-6
        dp, dr = pose_errors(pr2_arm_fk(arm, 0.2, res.q), np.broadcast_to(goal, (len(res.q), 4, 4)))
        assert dp.max() < 1e-9 and dr.max() < 1e-9
        assert in_limits(arm, res.q)


def test_right_arm_sweeps_negative_rolls_beyond_minus_pi():
    solver = ikfast("right")
    assert solver.roll_values.min() == -3.75
    q = np.array([-0.5, 0.3, -3.5, -1.0, 0.2, -0.8, 0.1])
    res = analytic("right").solve(pr2_arm_fk("right", 0.1, q), 0.1)
    assert (res.q[:, 2] < -np.pi).any()


@pytest.mark.parametrize("backend", ["analytic", "ikfast"])
@pytest.mark.parametrize("arm", ARMS)
def test_batch_shapes(arm, backend):
    solver = make_pr2_solver(arm, backend)
    assert isinstance(solver, IKSolver) and solver.arm == arm and solver.n_joints == 7
    empty = solver.solve(np.empty((0, 4, 4)), 0.1)
    assert empty.q.shape == (0, 7) and empty.goal_index.shape == (0,) and empty.n_goals == 0
    goal = pr2_arm_fk(arm, 0.1, np.array([0.2 if arm == "left" else -0.2, 0.3, 0, -1, 0, -1, 0]))
    one = solver.solve(goal[0], 0.1)
    assert one.n_goals == 1 and one.q.shape[1] == 7 and len(one.q) > 0
    assert one.goal_index.dtype == np.int64 and (one.goal_index == 0).all()
    far = np.repeat(goal, 3, axis=0)
    far[:, :3, 3] += [[3.0, 0, 0], [0, 0, 5.0], [-2.0, 1.0, 0]]
    none = solver.solve(far, np.array([0.0, 0.1, 0.2]))
    assert none.q.shape == (0, 7) and none.goal_index.shape == (0,) and none.n_goals == 3
    mixed = solver.solve(np.concatenate([far[:1], goal, far[1:]]), 0.1)
    assert mixed.n_goals == 4 and set(mixed.goal_index.tolist()) == {1}
    assert len(mixed.for_goal(1)) == len(one.q) and len(mixed.for_goal(0)) == 0


def test_singular_and_degenerate_goals_leak_no_nans():
    """Wrist flex 0, elbow straight, wrist centre on the pan axis: finite, correct or absent."""
    arm = "left"
    wide = Pr2AnalyticIK(arm, -np.full(7, 4.0), np.full(7, 4.0), PR2_CONTINUOUS, pan_step=0.05)
    qs = np.array(
        [
            [0.3, 0.2, 0.5, -1.0, 0.4, 0.0, 0.7],  # wrist flex exactly 0
            [0.3, 0.2, 0.5, 0.0, 0.4, -0.5, 0.7],  # elbow straight
            [0.3, 0.2, 0.5, -1.0, 0.4, 1e-9, 0.7],  # wrist flex nearly 0
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # everything singular at once
        ]
    )
    goals = pr2_arm_fk(arm, 0.1, qs)
    q_all, valid = solve_all_branches(arm, goals, np.full(len(qs), 0.1), wide.pan_values)
    assert np.isfinite(q_all).all()
    assert valid.any(axis=(1, 2)).all()
    res = wide.solve(goals, 0.1)
    assert set(res.goal_index.tolist()) == {0, 1, 2, 3}
    dp, dr = pose_errors(pr2_arm_fk(arm, 0.1, res.q), goals[res.goal_index])
    assert dp.max() < 1e-6 and dr.max() < 1e-6
    # Wrist centre on the pan axis and the lift axis: degenerate, still finite.
    T = np.eye(4)
    T[:3, 3] = [-0.05 + 0.18, 0.188, 0.839675]
    q_all, valid = solve_all_branches(arm, T[None], np.array([0.1]), wide.pan_values)
    assert np.isfinite(q_all).all()


def test_joint_limits_unwrap_and_filter():
    lim = JointLimits([-0.65, -1.0], [3.75, 1.0], [False, True])
    q = np.array([[-2.8, 5.0], [3.0, -3.5], [-0.7, 0.0], [np.nan, 0.0], [0.0, np.inf]])
    out, ok = lim.apply(q)
    np.testing.assert_allclose(out[0], [-2.8 + 2 * np.pi, 5.0 - 2 * np.pi])
    np.testing.assert_allclose(out[1], [3.0, -3.5 + 2 * np.pi])
    assert ok.tolist() == [True, True, False, False, False]


def test_sweep_values_include_both_ends():
    v = sweep_values(-0.65, 3.75, 0.1)
    assert v[0] == -0.65 and v[-1] == 3.75 and len(v) == 45
    assert len(sweep_values(0.0, 0.25, 0.1)) == 4
    with pytest.raises(InvalidInputError, match="step"):
        sweep_values(0.0, 1.0, 0.0)


def test_bad_inputs_raise():
    with pytest.raises(UnknownNameError, match="left, right"):
        make_pr2_solver("middle")
    with pytest.raises(UnknownNameError, match="analytic, ikfast"):
        make_pr2_solver("left", backend="openrave")
    solver = make_pr2_solver("left")
    with pytest.raises(InvalidInputError, match="base_T_tool shape"):
        solver.solve(np.zeros((2, 3, 4)), 0.1)
    with pytest.raises(InvalidInputError, match="torso shape"):
        solver.solve(np.zeros((2, 4, 4)), np.zeros(3))
    with pytest.raises(InvalidInputError, match="q shape"):
        pr2_arm_fk("left", 0.1, np.zeros((2, 6)))


def test_refinement_pass_recovers_goals_the_coarse_pan_grid_misses():
    from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK
    from taskcentric.kinematics.pr2_limits import PR2_CONTINUOUS, PR2_SOFT_LIMITS

    lo, hi = PR2_SOFT_LIMITS["left"]
    rng = np.random.default_rng(11)
    q = rng.uniform(
        np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi), (3000, 7)
    )
    T = pr2_arm_fk("left", 0.1, q)
    coarse = Pr2AnalyticIK("left", lo, hi, PR2_CONTINUOUS, pan_step=0.1, refine_step=None)
    refined = Pr2AnalyticIK("left", lo, hi, PR2_CONTINUOUS, pan_step=0.1, refine_step=0.025)
    rc, rr = coarse.solve(T, 0.1), refined.solve(T, 0.1)
    found_c = np.isin(np.arange(3000), rc.goal_index)
    found_r = np.isin(np.arange(3000), rr.goal_index)
    assert np.all(found_r >= found_c)  # never loses a goal
    assert found_r.mean() > 0.995 and found_r.sum() > found_c.sum()
    Tq = pr2_arm_fk("left", 0.1, rr.q)
    assert np.abs(Tq[:, :3, 3] - T[rr.goal_index, :3, 3]).max() < 1e-6
    assert np.all(np.diff(rr.goal_index) >= 0)  # rows grouped by goal


def test_goals_beyond_reach_are_rejected_early():
    from taskcentric.kinematics.pr2_analytic import Pr2AnalyticIK
    from taskcentric.kinematics.pr2_limits import PR2_CONTINUOUS, PR2_SOFT_LIMITS

    lo, hi = PR2_SOFT_LIMITS["left"]
    solver = Pr2AnalyticIK("left", lo, hi, PR2_CONTINUOUS)
    far = np.eye(4)[None].repeat(2, axis=0)
    far[0, :3, 3] = [1.2, 0.188, 0.74]  # wrist 1.02 m from the pan axis: beyond 0.821
    far[1, :3, 3] = [0.9, 0.188, 0.74]  # wrist 0.77 m away: reachable
    res = solver.solve(far, 0.0)
    assert res.n_goals == 2
    assert 0 not in res.goal_index and 1 in res.goal_index


@pytest.mark.parametrize("arm", ["left", "right"])
def test_roll_sweep_returns_exactly_ikfasts_solutions(arm):
    """sweep='roll' solves ikfast's parameterization in closed form: at the same roll
    values, the same solution set (count and values), goal for goal."""
    from taskcentric.kinematics.pr2_analytic import solve_roll_branches
    from taskcentric.kinematics.pr2_limits import PR2_SOFT_LIMITS

    lo, hi = PR2_SOFT_LIMITS[arm]
    rng = np.random.default_rng(21)
    q = rng.uniform(np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi),
                    (150, 7))
    t = rng.uniform(0.0, 0.33, 150)
    T = pr2_arm_fk(arm, t, q)
    rolls = np.array([-0.5, 0.4, 1.3, 2.9, 3.6]) * (1 if arm == "left" else -1)
    Q, V = solve_roll_branches(arm, T, t, rolls)
    n_ours = n_ref = 0
    for i in range(150):
        for j, r in enumerate(rolls):
            ours = Q[i, j][V[i, j]]
            ref = ikfast_raw(arm, T[i], t[i], r)
            n_ours += len(ours)
            n_ref += len(ref)
            for row in ref:
                d = np.abs(wrap_angle(ours - row)).max(axis=1)
                assert d.min() < 1e-6
            Tq = pr2_arm_fk(arm, t[i], ours)
            assert np.abs(Tq - T[i]).max() < 1e-9 if len(ours) else True
    assert n_ours == n_ref > 0


def test_default_solver_sweeps_roll_and_agrees_with_the_ikfast_backend():
    from taskcentric.kinematics.solvers import make_solver
    from taskcentric.models.robot import ArmKinematics, load_robot

    kin = ArmKinematics(load_robot("pr2"), "left")
    ours, ref = make_solver("pr2_analytic", kin), make_solver("ikfast", kin)
    assert ours.sweep == "roll"
    lo, hi = kin.arm.limits("soft")
    rng = np.random.default_rng(5)
    q = rng.uniform(np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi),
                    (200, 7))
    T = pr2_arm_fk("left", 0.2, q)
    a, b = ours.solve(T, 0.2), ref.solve(T, 0.2)
    assert a.q.shape == b.q.shape
    for g in range(200):
        qa, qb = a.for_goal(g), b.for_goal(g)
        assert len(qa) == len(qb)
        for row in qb:
            assert np.abs(wrap_angle(qa - row)).max(axis=1).min() < 1e-6
