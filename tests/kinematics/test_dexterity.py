"""Kinematic isotropy (Eq. 2.2) and JLWKI (Eq. 2.5-2.7)."""

import numpy as np
import pytest

from taskcentric.kinematics.dexterity import jlwki, joint_limit_weights, kinematic_isotropy
from taskcentric.models.robot import ArmKinematics, load_robot


def test_isotropy_is_one_for_equal_singular_values_and_zero_when_singular():
    J = np.concatenate([np.eye(6), np.zeros((6, 1))], axis=1)[None] * 0.3
    assert kinematic_isotropy(J)[0] == pytest.approx(1.0)
    J2 = J.copy()
    J2[0, 5, :] = 0
    assert kinematic_isotropy(J2)[0] == pytest.approx(0.0, abs=1e-12)
    # a known anisotropic case: singular values (2, 1, 1, 1, 1, 1)
    J3 = J.copy() / 0.3
    J3[0, 0, 0] = 2.0
    expected = (4.0 ** (1 / 6)) / (9.0 / 6)
    assert kinematic_isotropy(J3)[0] == pytest.approx(expected)


def test_weights_halve_at_limits_and_stay_one_mid_range():
    lo, hi = np.array([-1.0, 0.0, -np.inf]), np.array([1.0, 2.0, np.inf])
    at_lower = joint_limit_weights(np.array([[-1.0, 0.0, 5.0]]), lo, hi)[0]
    at_upper = joint_limit_weights(np.array([[1.0, 2.0, -5.0]]), lo, hi)[0]
    mid = joint_limit_weights(np.array([[0.0, 1.0, 0.0]]), lo, hi)[0]
    np.testing.assert_allclose(at_lower[:2], 0.5)
    np.testing.assert_allclose(at_upper[:2], 0.5)
    assert at_lower[2] == 1.0 and at_upper[2] == 1.0  # continuous joint
    assert np.all(mid[:2] > 0.999999)
    # within 75 % of the range the penalty is small, beyond it it grows fast (Fig. 2.6)
    w75 = joint_limit_weights(np.array([[0.5, 1.5, 0]]), lo, hi)[0][0]
    w95 = joint_limit_weights(np.array([[0.9, 1.9, 0]]), lo, hi)[0][0]
    assert w75 > 0.99 and w95 < 0.9


def test_jlwki_equals_isotropy_mid_range_and_drops_at_a_limit():
    robot = load_robot("pr2")
    kin = ArmKinematics(robot, "left")
    lo, hi = kin.arm.limits("soft")
    q_mid = np.where(np.isfinite(lo), 0.5 * (np.nan_to_num(lo) + np.nan_to_num(hi)), 0.3)
    J = kin.jacobian(0.1, q_mid[None])
    iso = kinematic_isotropy(J)[0]
    assert jlwki(J, q_mid[None], lo, hi)[0] == pytest.approx(iso, rel=1e-4)
    # the weighted matrix at a joint limit: that joint's column is scaled by 1/sqrt(2)
    q_lim = q_mid.copy()
    q_lim[3] = lo[3]
    J = kin.jacobian(0.1, q_lim[None])
    Jw = J.copy()
    Jw[0, :, 3] *= np.sqrt(0.5)
    assert jlwki(J, q_lim[None], lo, hi)[0] == pytest.approx(kinematic_isotropy(Jw)[0], rel=1e-3)
    assert jlwki(J, q_lim[None], lo, hi)[0] < kinematic_isotropy(J)[0]
    # every joint at a limit halves every column's weight: the index is scale-free
    Jall = J.copy()
    Tall = np.full((1, 7), 0.5)
    assert kinematic_isotropy(Jall * np.sqrt(Tall)[:, None, :])[0] == pytest.approx(
        kinematic_isotropy(Jall)[0]
    )


def test_batches_of_any_size():
    kin = ArmKinematics(load_robot("pr2"), "left")
    lo, hi = kin.arm.limits("soft")
    for n in (0, 1, 17):
        q = np.zeros((n, 7))
        out = jlwki(kin.jacobian(0.0, q), q, lo, hi)
        assert out.shape == (n,)
        assert np.all((out >= 0) & (out <= 1))
