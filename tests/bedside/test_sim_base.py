"""The simulated base: planned drives that never touch the room, the servo's residual
error from the room's error model, tag loss, stop, teleoperation and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.bedside.devices import Base, Motion, TagDetection
from taskcentric.bedside.sim.arm import HOME
from taskcentric.bedside.sim.base import (
    SERVO_DISTANCE,
    SERVO_SPEED,
    SPEED,
    TELEOP_SPEED,
    FootprintPlanner,
    PoseChecker,
    SimBase,
)
from taskcentric.bedside.sim.world import DT, SimWorld

# taskcentric toc optimize --task bathing_legs --env bed --budget quick --method toc
# (seed 0): base x, y, theta; torso 0.144 m; bed height 0.018 m, head rest 19.4 deg
TOC_BATHING = (1.4668, -0.8863, 0.0)
# ... --task scratching_knee_left: the other side of the bed, facing the headboard
TOC_SCRATCHING = (1.568, 0.899, math.radians(178.0))
# ~1 m from the bed's right side (its base is 0.98 m wide), facing it (run.py's start)
START = (1.07, -(0.49 + 1.0 + 0.35), math.pi / 2)
SERVO_DISTANCE_TICKS = int(SERVO_DISTANCE / SERVO_SPEED / DT)


class SeenTag:
    """A detector that sees the tag until ``hidden`` (a stand-in for SimTagDetector)."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.hidden = False
        self.calls = 0

    def detect(self) -> TagDetection | None:
        self.calls += 1
        if self.hidden:
            return None
        return TagDetection(np.eye(4), 1.5, self.world.time)


def make(seed: int = 0, start=START, tag: bool = False, **kw) -> tuple[SimWorld, SimBase]:
    w = SimWorld("bed", "male_50th", seed=seed)
    for k, v in zip(("base_x", "base_y", "base_theta"), start):
        w.set(k, v)
    w.sync()
    return w, SimBase(w, tag_detector=SeenTag(w) if tag else None, **kw)


def run(w: SimWorld, base: SimBase, max_ticks: int = 2000, check=None) -> int:
    n = 0
    while base.state.motion == Motion.MOVING and n < max_ticks:
        w.step()
        n += 1
        if check is not None:
            check()
    return n


def test_implements_the_protocol():
    w, base = make()
    assert isinstance(base, Base)
    assert base.state.pose == pytest.approx(START)
    assert base.state.motion == Motion.IDLE


def test_drives_beside_the_bed_and_ends_within_the_error_model():
    errors = []
    for seed in range(6):
        w, base = make(seed, tag=True)
        base.drive_to(TOC_BATHING)
        assert base.state.motion == Motion.MOVING, base.state.message
        run(w, base)
        s = base.state
        assert s.motion == Motion.REACHED, s.message
        assert s.goal == pytest.approx(TOC_BATHING)
        e = np.array(s.pose) - np.array(TOC_BATHING)
        e[2] = math.remainder(e[2], 2 * math.pi)
        errors.append(e / base.sigma)
        assert np.allclose(e, base.offset)  # the drawn residual, nothing else
        assert base.tag_detector.calls >= SERVO_DISTANCE_TICKS  # it servoed on the tag
    z = np.array(errors)
    assert np.all(np.abs(z) < 4.0)  # within four sigma of the room's error model
    assert np.all(z.std(axis=0) > 0.2)  # and the error is drawn, not zero


def test_without_residual_the_base_ends_on_the_goal():
    w, base = make(residual=False)
    base.drive_to(TOC_BATHING)
    run(w, base)
    assert base.state.motion == Motion.REACHED
    assert base.state.pose == pytest.approx(TOC_BATHING, abs=1e-9)


@pytest.mark.parametrize("goal", [TOC_BATHING, TOC_SCRATCHING])
def test_the_footprint_never_touches_the_room(goal):
    w, base = make(seed=3)
    hits = []

    def check():
        w.sync()
        if w.scene.robot_in_collision():
            hits.append((w.time, w.scene.contacts()))

    base.drive_to(goal)
    ticks = run(w, base, check=check)
    assert base.state.motion == Motion.REACHED, base.state.message
    assert hits == []
    # the other side of the bed is reached around its foot, never over it
    if goal is TOC_SCRATCHING:  # past the footboard (x 2.17) by half the base (0.33)
        assert base.plan.waypoints[:, 0].max() > 2.17 + 0.33
    # speeds: no cycle moves farther than the autonomous speed allows
    assert ticks * DT >= base.plan.length / SPEED - DT


def test_drives_with_the_arms_held_at_home_around_the_bed():
    """The executor sends the arms home before it drives (configure_model_robot comes
    before move_robot): the left arm then reaches out 0.6 m at 1.3 m, above the bed
    beside it but not the floor; the floor images by height band keep that apart."""
    w, base = make(seed=2)
    for side in ("left", "right"):
        w.set_arm_q(side, np.clip(HOME[side], *w.scene.robot.arm(side).limits("soft")))
    w.sync()
    assert not w.scene.robot_in_collision()
    hits = []

    def check():
        w.sync()
        hits.extend(w.scene.contacts() if w.scene.robot_in_collision() else [])

    base.drive_to(TOC_SCRATCHING)
    run(w, base, check=check)
    assert base.state.motion == Motion.REACHED, base.state.message
    assert hits == []


def test_speeds_per_cycle():
    w, base = make(seed=1)
    base.drive_to(TOC_BATHING)
    steps, servo = [], []
    while base.state.motion == Motion.MOVING:
        phase = base.phase
        w.step()
        steps.append(np.hypot(*base.velocity_world[:2]))
        servo.append(phase == "servo")
    v = np.array(steps)
    assert v.max() <= SPEED + 1e-9
    assert np.any(np.array(servo))
    # the servo's own speed (its residual blended in adds at most a few mm per cycle)
    assert v[np.array(servo)].max() <= SERVO_SPEED + 0.02


def test_grid_is_conservative_against_the_exact_model():
    w, _ = make()
    planner = FootprintPlanner(w.scene)
    assert planner.plan(START, TOC_BATHING).waypoints is not None
    checker = PoseChecker(w.scene)
    rng = np.random.default_rng(0)
    for key, heading in (("start", START[2]), ("goal", TOC_BATHING[2])):
        free = np.argwhere(planner.free_[key])
        grid = planner.grid_
        xy = free * grid.resolution + np.array(grid.origin)
        # free cells within 0.6 m of the bed, where it matters
        near = xy[(np.abs(xy[:, 1]) < 0.49 + 0.6) & (xy[:, 0] > -0.5) & (xy[:, 0] < 2.8)]
        pick = near[rng.choice(len(near), size=150, replace=False)]
        poses = np.column_stack([pick, np.full(len(pick), heading)])
        for p in poses:
            assert checker.first_collision(p[None])[0] < 0, p


def test_goal_in_collision_is_blocked():
    w, base = make()
    base.drive_to((1.0, 0.0, 0.0))  # on the bed
    s = base.state
    assert s.motion == Motion.BLOCKED
    assert "in collision" in s.message and "bed/" in s.message
    w.step()
    assert base.state.pose == pytest.approx(START)


ENCLOSED_ROOM = """
name: pen
objects:
  - {type: bed, name: bed, pose: {x: 0.0, y: 0.0, yaw_deg: 0}, spec: {}}
  - {type: wall, name: wall, pose: {x: -0.09}}
  - {type: wall, name: pen_w, pose: {x: 2.9}, spec: {width: 1.6, height: 1.0}}
  - {type: wall, name: pen_e, pose: {x: 4.3, yaw_deg: 180}, spec: {width: 1.6, height: 1.0}}
  - {type: wall, name: pen_s, pose: {x: 3.6, y: -0.75, yaw_deg: 90},
     spec: {width: 1.6, height: 1.0}}
  - {type: wall, name: pen_n, pose: {x: 3.6, y: 0.75, yaw_deg: -90},
     spec: {width: 1.6, height: 1.0}}
person: {support: bed}
parameters:
  bed/height:    {role: controllable, bounds: [0.0, 0.25], default: 0.125}
  bed/head_rest: {role: controllable, bounds_deg: [0, 75], default_deg: 37.5}
  bed/leg_rest:  {role: fixed, value: 0}
robot:
  bounds: {x: [0.3, 5.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
  initial: [{y: -0.85, theta_deg: 0}]
  error: {x: 0.01, y: 0.01, theta_deg: 5}
"""


def test_enclosed_goal_is_blocked(tmp_path):
    room = tmp_path / "pen.yaml"
    room.write_text(ENCLOSED_ROOM)
    w = SimWorld(str(room), "male_50th")
    for k, v in zip(("base_x", "base_y", "base_theta"), START):
        w.set(k, v)
    w.sync()
    base = SimBase(w)
    base.drive_to((3.6, 0.0, 0.0))  # inside the pen: free, but no way in
    s = base.state
    assert s.motion == Motion.BLOCKED
    assert "no collision-free path" in s.message


def test_stop_halts_within_one_cycle_and_nothing_moves_until_a_new_command():
    w, base = make(residual=False)
    base.drive_to(TOC_BATHING)
    for _ in range(5):
        w.step()
    assert base.moved
    base.stop()
    held = base.state.pose
    for _ in range(10):
        w.step()
        assert not base.moved
    assert base.state.pose == held
    assert base.state.motion == Motion.STOPPED
    base.drive_to(TOC_BATHING)  # a new command moves again
    run(w, base)
    assert base.state.motion == Motion.REACHED


def test_tag_lost_mid_servo_stops_and_says_so():
    w, base = make(tag=True)
    base.drive_to(TOC_BATHING)
    while base.phase != "servo":
        w.step()
    for _ in range(3):  # servoing on the tag
        w.step()
    w.faults["tag_lost"] = w.time  # the tag is occluded from now on
    w.step()
    held = base.state.pose
    ticks = run(w, base)
    s = base.state
    assert s.motion == Motion.BLOCKED
    assert s.message.startswith("tag lost")
    assert s.pose == held  # it held still, never drove blind
    assert ticks * DT <= base.tag_patience_s + 2 * DT
    d = math.hypot(s.pose[0] - TOC_BATHING[0], s.pose[1] - TOC_BATHING[1])
    assert d > 0.05  # it stopped short, where it lost the tag


def test_a_tag_never_seen_never_ends_the_servo_at_the_goal():
    w, base = make(tag=True)
    base.tag_detector.hidden = True
    base.drive_to(TOC_BATHING)
    last = base.trajectory[-1].copy()
    run(w, base)
    assert base.state.motion == Motion.BLOCKED and "tag lost" in base.state.message
    assert base.tag_detector.calls >= int(base.tag_patience_s / DT)
    # it approached, but held before the servo's last pose
    assert 0 < math.hypot(*(np.array(base.state.pose[:2]) - last[:2])) < 0.05


def test_the_servo_approaches_until_the_tag_comes_into_view():
    # from the foot of the bed a raised head rest hides the tag until ~0.15 m before
    # the goal: the servo approaches, then servoes once it sees the tag
    w, base = make(tag=True)
    base.tag_detector.hidden = True
    base.drive_to(TOC_BATHING)
    while base.phase != "servo":
        w.step()
    for _ in range(SERVO_DISTANCE_TICKS // 2):  # well beyond the 1 s patience
        w.step()
    assert base.state.motion == Motion.MOVING
    base.tag_detector.hidden = False
    run(w, base)
    assert base.state.motion == Motion.REACHED


def test_timeout():
    w, base = make()
    base.drive_to(TOC_BATHING, timeout_s=1.0)
    ticks = run(w, base)
    assert base.state.motion == Motion.TIMEOUT
    assert ticks == pytest.approx(1.0 / DT, abs=1)


def test_teleop_is_clamped_held_for_one_cycle_and_refuses_the_bed():
    w, base = make()
    base.velocity(1.0, 0.0, 0.0)  # forward = toward the bed (facing +y)
    w.step()
    p = np.array(base.state.pose)
    assert p[1] - START[1] == pytest.approx(TELEOP_SPEED * DT)
    w.step()  # not repeated: the command ran out
    assert base.state.motion == Motion.IDLE
    assert np.array(base.state.pose) == pytest.approx(p)
    checker = PoseChecker(w.scene)
    for _ in range(200):
        base.velocity(0.2, 0.0, 0.0)
        w.step()
        w.sync()
        assert checker.first_collision(np.array([base.state.pose]))[0] < 0
        if base.state.motion == Motion.BLOCKED:
            break
    assert base.state.motion == Motion.BLOCKED
    assert "bed/" in base.state.message
    assert -0.49 - 0.334 - TELEOP_SPEED * DT <= base.state.pose[1] <= -0.49 - 0.334


def test_drive_to_where_it_is_servos_in_place():
    w, base = make(start=TOC_BATHING)
    base.drive_to(TOC_BATHING)
    run(w, base)
    assert base.state.motion == Motion.REACHED
    e = np.array(base.state.pose) - np.array(TOC_BATHING)
    assert np.allclose(e, base.offset)
