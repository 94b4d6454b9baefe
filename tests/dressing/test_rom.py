"""The arm's 4-DoF kinematics and the range-of-motion rules (original_system.md §9)."""

from __future__ import annotations

import numpy as np
import pytest

from taskcentric.dressing.arm import ArmDimensions, arm_directions, pose_arm
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.rom import pose_quantities, require_pose, rom_penalty, violations
from taskcentric.errors import InvalidInputError


@pytest.mark.parametrize(
    ("q", "ua", "fa"),
    [
        ((0, 0, 0, 0), (0, 1, 0), (0, 1, 0)),  # T-pose: straight out to the left
        ((0, 0, 0, 90), (0, 1, 0), (1, 0, 0)),  # elbow bent: forearm forward
        ((90, 0, 0, 90), (0, 0, -1), (1, 0, 0)),  # seated: upper arm down, forearm ahead
        ((90, 90, 0, 0), (1, 0, 0), (1, 0, 0)),  # arm straight ahead
        ((90, 0, 90, 90), (0, 0, -1), (0, -1, 0)),  # internal rotation: forearm to midline
    ],
)
def test_left_arm_directions(q, ua, fa):
    u, f = arm_directions(q, "left")
    np.testing.assert_allclose(u, ua, atol=1e-12)
    np.testing.assert_allclose(f, fa, atol=1e-12)


def test_right_arm_is_the_mirror_image():
    rng = np.random.default_rng(0)
    M = np.diag([1.0, -1.0, 1.0])
    for q in rng.uniform([-5, -10, -10, 0], [100, 100, 100, 135], size=(20, 4)):
        ul, fl = arm_directions(q, "left")
        ur, fr = arm_directions(q, "right")
        np.testing.assert_allclose(M @ ul, ur, atol=1e-12)
        np.testing.assert_allclose(M @ fl, fr, atol=1e-12)


def test_posed_arm_lengths_and_capsules():
    d = ArmDimensions()
    arm = pose_arm(d, "right", (90, 70, 0, 20), (0.0, -0.18, 1.0))
    assert np.linalg.norm(arm.elbow - arm.shoulder) == pytest.approx(d.upper_arm_length)
    assert np.linalg.norm(arm.fingertip - arm.shoulder) < d.length
    assert np.linalg.norm(np.diff(arm.polyline(), axis=0), axis=1).sum() == pytest.approx(d.length)
    assert arm.capsules[0].radius < d.upper_arm_radii[0]  # tapering down the upper arm
    assert arm.capsules[-1].radius == d.fist_radius


def test_participant0_rules_upper_arm_not_above_horizontal_and_azimuth():
    rom = load_participant("participant0").rom
    # seated pose (upper arm hanging): every rule holds
    assert violations(rom["left"], "left", (90, 0, 0, 90)) == []
    # upper arm raised 5 deg above horizontal: the elevation rule breaks by 5 deg
    bad = violations(rom["left"], "left", (-5, 0, 0, 90))
    assert [v.what for v in bad] == ["upper_arm_elevation_deg"]
    assert bad[0].excess_deg == pytest.approx(5.0)
    # upper arm horizontal and straight ahead: the left arm must be 30..93 deg to the left
    q = (90, 90, 0, 30)
    assert pose_quantities(q, "left")["upper_arm_azimuth_deg"] == pytest.approx(0.0, abs=1e-9)
    assert [v.what for v in violations(rom["left"], "left", q)] == ["upper_arm_azimuth_deg"]
    assert rom_penalty(rom["left"], "left", q) == pytest.approx(30.0)
    # the right arm's elbow must be bent at least 30 deg; the left's 10 deg
    assert rom_penalty(rom["right"], "right", (90, 0, 0, 20)) == pytest.approx(10.0)
    assert rom_penalty(rom["left"], "left", (90, 0, 0, 20)) == 0.0


def test_default_rom_is_the_optimizer_bounds():
    rom = load_participant("participant1").rom["right"]
    assert violations(rom, "right", (100, 100, 100, 135)) == []
    assert [v.what for v in violations(rom, "right", (101, 0, 0, 0))] == ["shoulder_x"]


def test_require_pose_names_the_broken_rule():
    rom = load_participant("participant0").rom["right"]
    with pytest.raises(InvalidInputError, match=r"--pose = \[90\.0, 0\.0, 0\.0, 10\.0\] is not "
                       r"valid; expected a right-arm pose of participant0 .*elbow = 10 breaks "
                       r"\[30, 135\] deg"):
        require_pose(rom, "right", [90.0, 0.0, 0.0, 10.0], name="--pose", who="participant0")
