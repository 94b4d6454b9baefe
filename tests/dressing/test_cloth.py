"""The sleeve-pulling policy in cloth simulation: a clear success and clear failures."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from taskcentric.dressing.cloth import arm_contact_force, build_scene, simulate_pull, tool_hits_arm
from taskcentric.dressing.fig44 import fig44_pose
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.policy import sleeve_trajectory, target_arc_length


def _scene(angle: float, z: float, y: float = 0.0):
    arm = load_participant("male_50th").pose("right", fig44_pose(angle))
    return build_scene(arm, sleeve_trajectory(arm, "forearm", (y, z)))


def test_policy_waypoints_are_10cm_above_the_forearm_axis():
    arm = load_participant("male_50th").pose("right", fig44_pose(30.0))
    traj = sleeve_trajectory(arm, "forearm")
    for w in traj.waypoints:
        rel = w.position - arm.elbow
        along = rel @ arm.forearm_axis
        perp = rel - along * arm.forearm_axis
        assert np.linalg.norm(perp) == pytest.approx(0.10)
        assert perp[2] > 0  # above the arm
    start, end = traj.waypoints
    assert (start.position - arm.fingertip) @ arm.forearm_axis == pytest.approx(0.10)
    assert (end.position - arm.elbow) @ arm.forearm_axis == pytest.approx(-0.03)


def test_contact_force_on_the_arm_has_the_right_sign_and_size():
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="arm/forearm_0", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                            fromto=[-0.2, 0, 0, 0.2, 0, 0], size=[0.04, 0, 0])
    opt = spec.option
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    b = spec.worldbody.add_body(name="weight", pos=[0, 0, 0.1])
    b.add_freejoint()
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], mass=2.0)
    m = spec.compile()
    d = mujoco.MjData(m)
    for _ in range(1500):
        mujoco.mj_step(m, d)
    f = arm_contact_force(m, d, np.array([m.geom("arm/forearm_0").id]))
    np.testing.assert_allclose(f, [0.0, 0.0, -2.0 * 9.81], atol=0.05)


def test_clear_success_inside_the_success_band():
    # forearm horizontal, tool 8 cm above its axis: the middle of Fig. 4.4's band
    scene = _scene(0.0, 0.08)
    r, _ = simulate_pull(scene, "forearm")
    assert (r.outcome, r.reason) == ("success", "dressed")
    assert r.stable and not r.tool_collision and not r.force_stopped
    assert r.target_fraction == pytest.approx(1.0)
    assert r.armhole_s >= target_arc_length(scene.arm, "forearm") - 0.02
    assert abs(r.armhole_winding) == pytest.approx(1.0)
    assert 0.0 < r.peak_force < 5.0
    assert r.path_done == pytest.approx(1.0)


def test_clear_miss_when_the_tool_is_far_above_the_arm():
    r, _ = simulate_pull(_scene(0.0, 0.28), "forearm")
    assert r.outcome == "missed"
    assert r.dressed_length == 0.0 and r.armhole_winding == pytest.approx(0.0, abs=1e-6)


def test_tool_too_low_hits_the_arm():
    assert tool_hits_arm(_scene(0.0, 0.03))
    assert not tool_hits_arm(_scene(0.0, 0.10))


def test_whole_arm_waypoints_follow_the_policy():
    arm = load_participant("participant0").pose("left", (90, 50, 0, 30))
    traj = sleeve_trajectory(arm, "whole_arm")
    assert [w.label for w in traj.waypoints] == ["start", "elbow", "shoulder", "above_shoulder"]
    sh = traj.waypoints[2].position - arm.shoulder
    along = sh @ arm.upper_arm_axis
    assert along == pytest.approx(-0.05)  # 5 cm past the shoulder
    assert np.linalg.norm(sh - along * arm.upper_arm_axis) == pytest.approx(0.10)
    top = traj.waypoints[3].position - arm.shoulder
    np.testing.assert_allclose(top, [0.0, 0.0, 0.10], atol=1e-12)  # above the shoulder
    assert traj.length > 0.6
    assert target_arc_length(arm, "whole_arm") == pytest.approx(arm.dims.length)
