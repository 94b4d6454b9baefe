"""The simulated Autobed, torso, head and AR-tag detector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.bedside.devices import Motion
from taskcentric.bedside.sim.bed import DEADBAND, SPEED, SimBed
from taskcentric.bedside.sim.head import SimHead, SimTagDetector, SimTorso, tag_world_pose
from taskcentric.bedside.sim.world import DT, SimWorld


@pytest.fixture()
def world():
    w = SimWorld("bed", "mannequin", seed=3)
    for k, v in (("bed/height", 0.0), ("bed/head_rest", 0.0), ("base_x", 1.07),
                 ("base_y", -1.85), ("base_theta", math.pi / 2), ("torso", 0.1)):
        w.set(k, v)
    return w


def test_bed_on_off_control_stops_inside_the_deadband(world):
    bed = SimBed(world)
    bed.command(height=0.2, head_rest=math.radians(60))
    steps = 0
    while bed.state.motion == Motion.MOVING and steps < 2000:
        world.step(DT)
        steps += 1
    assert bed.state.motion == Motion.REACHED
    assert abs(bed.true("height") - 0.2) <= DEADBAND["height"] + 1e-9
    assert abs(bed.true("head_rest") - math.radians(60)) <= DEADBAND["head_rest"] + 1e-9
    # the slower actuator sets the time: 60 deg at 2.5 deg/s, minus the deadband
    expected = (math.radians(60) - DEADBAND["head_rest"]) / SPEED["head_rest"]
    assert steps * DT == pytest.approx(expected, abs=0.25)
    assert world.get("bed/head_rest") == bed.true("head_rest")  # the scene follows


def test_bed_clamps_commands_and_stop_halts_at_once(world):
    bed = SimBed(world)
    bed.command(height=9.0)
    assert bed.state.target[0] == pytest.approx(0.25)
    world.step(DT)
    h = bed.true("height")
    bed.stop()
    for _ in range(10):
        world.step(DT)
    assert bed.true("height") == h and bed.state.motion == Motion.STOPPED


def test_stuck_bed_reports_stuck(world):
    bed = SimBed(world)
    world.faults["bed_stuck"] = 0.0
    bed.command(head_rest=math.radians(40))
    for _ in range(40):
        world.step(DT)
    assert bed.state.motion == Motion.STUCK and bed.true("head_rest") == 0.0


def test_sensing_is_noisy_but_unbiased(world):
    bed = SimBed(world)
    h = np.array([bed.state.height for _ in range(400)])
    assert 0.0005 < h.std() < 0.005 and abs(h.mean()) < 0.0005


def test_torso_moves_at_the_urdf_speed(world):
    torso = SimTorso(world)
    torso.command(0.2)
    for _ in range(10):
        world.step(DT)
    assert world.get("torso") == pytest.approx(0.1 + 0.013, abs=1e-6)


def test_tag_seen_in_view_lost_when_hidden_or_looked_away(world):
    det = SimTagDetector(world)
    head = SimHead(world, det)
    head.look_at(tuple(tag_world_pose(world)[:3, 3]))
    for _ in range(20):
        world.step(DT)
    d = det.detect()
    assert d is not None and 1.0 < d.distance < 5.0
    assert np.linalg.norm(d.world_T_tag[:3, 3] - tag_world_pose(world)[:3, 3]) < 0.05
    assert det.predict_visible() is True
    world.faults["tag_lost"] = 0.0
    assert det.detect() is None and det.predict_visible() is True  # lost, not out of view
    del world.faults["tag_lost"]
    head.set_pan_tilt(-1.5, 0.0)  # look away from the bed
    for _ in range(40):
        world.step(DT)
    assert det.detect() is None and det.predict_visible() is False


def test_tag_occluded_by_an_obstacle(world):
    det = SimTagDetector(world)
    head = SimHead(world, det)
    head.look_at(tuple(tag_world_pose(world)[:3, 3]))
    for _ in range(20):
        world.step(DT)
    cam = world.data.cam_xpos[world.model.camera("robot/head_camera").id].copy()
    tag = tag_world_pose(world)[:3, 3]
    world.move_obstacle(tuple(0.5 * (cam + tag)))
    seen, why, _, _ = det.visible()
    assert not seen and "occluded by fault/obstacle" in why


def test_head_tracking_keeps_the_tag_while_the_base_turns(world):
    det = SimTagDetector(world)
    head = SimHead(world, det)
    head.look_at(tuple(tag_world_pose(world)[:3, 3]))
    for _ in range(20):
        world.step(DT)
    head.track_tag(True)
    for k in range(30):  # turn the base by 0.6 rad over 3 s
        world.set("base_theta", math.pi / 2 + 0.02 * (k + 1))
        world.step(DT)
    assert det.detect() is not None
