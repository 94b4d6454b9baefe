"""The simulated arms: the task-area pose reached without collision, an obstacle that
appears on the path, timeout, stop, postures and teleoperation steps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.bedside.devices import Arm, Motion
from taskcentric.bedside.sim.arm import HOME, ORIGINAL_HOME, POINT_SPEED, SimArm
from taskcentric.bedside.sim.world import DT, SimWorld
from taskcentric.models.robot import ROBOT_PREFIX
from taskcentric.spatial import make_transform, quat_xyzw_to_matrix, rotation_angle
from taskcentric.tasks.spec import ours_R_original

# taskcentric toc optimize --task scratching_knee_left --env bed --budget quick
# --method toc (seed 0): the robot on the person's left, facing the headboard
TOC = {"base_x": 1.568, "base_y": 0.899, "base_theta": math.radians(178.0), "torso": 0.187,
       "bed/height": 0.048, "bed/head_rest": math.radians(17.7)}


# run.py's start: ~1 m from the bed's right side, facing it
START = {"base_x": 1.07, "base_y": -(0.49 + 1.0 + 0.35), "base_theta": math.pi / 2,
         "torso": 0.187}


def task_area(world: SimWorld, frame: str = "knee_left",
              pos=(0.28, 0.0, -0.10)) -> np.ndarray:
    """MoveArmState's goal (original_system.md §8): 28 cm above the knee, 10 cm toward
    the feet, the gripper pointing down (the original's mannequin frame convention)."""
    R = ours_R_original(frame, "original_mannequin")
    local = make_transform(R @ np.array(pos), R @ quat_xyzw_to_matrix((0.0, 0.0, 1.0, 0.0)))
    return world.scene.world_T_frame(frame) @ local


@pytest.fixture()
def bedside():
    w = SimWorld("bed", "male_50th")
    arms = {s: SimArm(w, s) for s in ("left", "right")}
    for k, v in TOC.items():
        w.set(k, v)
    for s, a in arms.items():
        w.set_arm_q(s, a.home)
    w.sync()
    return w, arms


def bad_contacts(w: SimWorld, side: str) -> list:
    """The arm's contacts with anything but the robot itself, in the world's state."""
    w.sync()
    w.scene.arm_collides(w.arm_q(side), side)
    return [(a, b) for a, b, _ in w.scene.contacts()
            if not (a.startswith(ROBOT_PREFIX) and b.startswith(ROBOT_PREFIX))]


def run(w: SimWorld, arm: SimArm, max_ticks: int = 400, check=None) -> int:
    n = 0
    while arm.state.motion == Motion.MOVING and n < max_ticks:
        w.step()
        n += 1
        if check is not None:
            check()
    return n


def test_implements_the_protocol_and_its_tool_pose_is_the_scenes(bedside):
    w, arms = bedside
    for side, arm in arms.items():
        assert isinstance(arm, Arm)
        s = arm.state
        assert s.q == pytest.approx(arm.home)
        assert np.allclose(s.world_T_tool, w.scene.tool_world(side), atol=1e-9)


def test_postures_are_in_limits_and_free_of_collision(bedside):
    w, arms = bedside
    for arm in arms.values():
        lo, hi = arm.lower, arm.upper
        for q in (arm.home, arm.tuck):
            q = np.array(q)
            assert np.all(arm.continuous | ((q >= lo) & (q <= hi)))
    # the left home is the original's, clipped; the right is its mirror (see HOME)
    left = arms["left"]
    assert left.home == pytest.approx(left._clip(np.array(ORIGINAL_HOME["left"])))
    assert HOME["right"][:3] == pytest.approx((-HOME["left"][0], HOME["left"][1],
                                               -HOME["left"][2]))
    for ql, qr in ((arms["left"].home, arms["right"].home), (arms["left"].home,
                                                            arms["right"].tuck),
                   (arms["left"].tuck, arms["right"].home)):
        w.set_arm_q("left", ql)
        w.set_arm_q("right", qr)
        w.sync()
        assert not w.scene.robot_in_collision()
        for side in arms:
            w.scene.arm_collides(w.arm_q(side), side)
            assert w.scene.contacts() == [], (side, ql, qr)


def test_both_arms_unfold_from_the_tuck_to_home_together():
    w = SimWorld("bed", "male_50th")  # arms tucked, as the scene starts
    arms = {s: SimArm(w, s) for s in ("left", "right")}
    for k, v in START.items():  # configured before the drive, 1 m from the bed
        w.set(k, v)
    for a in arms.values():
        a.move_joints(a.home)
    n = 0
    while any(a.state.motion == Motion.MOVING for a in arms.values()) and n < 200:
        w.step()
        n += 1
        for side in arms:  # never against the room or the person on the way
            assert bad_contacts(w, side) == []
    for a in arms.values():
        assert a.state.motion == Motion.REACHED, a.state.message
        d = np.array(a.state.q) - np.array(a.home)  # continuous joints: the nearest turn
        assert np.remainder(d + np.pi, 2 * np.pi) - np.pi == pytest.approx(0.0, abs=1e-9)
    assert n * DT <= 15.0  # within the executor's (and the original's) 15 s


def test_reaches_the_task_area_by_the_knee_without_collision(bedside):
    w, arms = bedside
    arm = arms["left"]
    goal = task_area(w)
    arm.move_to(goal)
    assert arm.state.motion == Motion.MOVING, arm.state.message
    touched = []
    speeds = []

    def check():
        touched.extend(bad_contacts(w, "left"))
        speeds.append(np.linalg.norm(arm.tool_velocity))

    ticks = run(w, arm, check=check)
    s = arm.state
    assert s.motion == Motion.REACHED, s.message
    assert touched == []
    d = np.linalg.norm(s.world_T_tool[:3, 3] - goal[:3, 3])
    a = rotation_angle(s.world_T_tool[:3, :3], goal[:3, :3])
    assert d <= 0.05 and a <= math.radians(10.0)
    assert max(speeds) <= POINT_SPEED + 1e-9  # the tool never faster than the limit
    assert ticks * DT <= 15.0


def test_an_obstacle_on_the_path_stops_the_arm_short_of_it(bedside):
    w, arms = bedside
    arm = arms["left"]
    goal = task_area(w)
    arm.move_to(goal)
    for _ in range(3):
        w.step()
    ahead = arm.remaining_tool_path()
    box = ahead[len(ahead) // 2]  # the arm_blocked fault: a box half way along
    w.move_obstacle(tuple(box))
    touched = []
    run(w, arm, check=lambda: touched.extend(bad_contacts(w, "left")))
    s = arm.state
    assert s.motion == Motion.BLOCKED
    assert "obstacle" in s.message and "fault/obstacle_box" in s.message
    assert touched == []  # stopped short: never inside the box
    assert np.linalg.norm(s.world_T_tool[:3, 3] - goal[:3, 3]) > 0.05
    held = s.q
    w.step()
    assert arm.state.q == held
    # with the box gone the same command reaches
    w.move_obstacle(None)
    arm.move_to(goal)
    run(w, arm)
    assert arm.state.motion == Motion.REACHED, arm.state.message


def test_an_obstacle_on_the_goal_blocks_before_moving(bedside):
    w, arms = bedside
    arm = arms["left"]
    goal = task_area(w)
    w.move_obstacle(tuple(goal[:3, 3]))
    arm.move_to(goal)
    s = arm.state
    assert s.motion == Motion.BLOCKED
    assert "collides" in s.message


def test_timeout(bedside):
    w, arms = bedside
    arm = arms["left"]
    arm.move_to(task_area(w), timeout_s=0.5)
    ticks = run(w, arm)
    assert arm.state.motion == Motion.TIMEOUT
    assert ticks == pytest.approx(0.5 / DT, abs=1)


def test_out_of_reach_is_blocked(bedside):
    w, arms = bedside
    far = make_transform([-2.0, 3.0, 1.0])
    arms["left"].move_to(far)
    s = arms["left"].state
    assert s.motion == Motion.BLOCKED and "reach" in s.message


def test_stop_halts_within_one_cycle(bedside):
    w, arms = bedside
    arm = arms["left"]
    arm.move_to(task_area(w))
    for _ in range(4):
        w.step()
    assert arm.moved
    arm.stop()
    held = arm.state.q
    for _ in range(5):
        w.step()
        assert not arm.moved and np.all(arm.tool_velocity == 0)
    assert arm.state.q == held and arm.state.motion == Motion.STOPPED


def test_teleop_step_moves_the_tool_along_its_own_axes(bedside):
    w, arms = bedside
    arm = arms["left"]
    arm.move_to(task_area(w))
    run(w, arm)
    T0 = arm.state.world_T_tool
    arm.step(translation=(0.0, 0.04, 0.0), rotation=(0.0, 0.0, 0.0))
    run(w, arm)
    assert arm.state.motion == Motion.REACHED
    T1 = arm.state.world_T_tool
    assert T1[:3, 3] == pytest.approx(T0[:3, 3] + 0.04 * T0[:3, 1], abs=1e-3)
    assert rotation_angle(T0[:3, :3], T1[:3, :3]) < math.radians(0.5)
    arm.step(rotation=(math.radians(10), 0.0, 0.0))  # a turn about the approach axis
    run(w, arm)
    T2 = arm.state.world_T_tool
    assert T2[:3, 3] == pytest.approx(T1[:3, 3], abs=1e-3)
    assert rotation_angle(T1[:3, :3], T2[:3, :3]) == pytest.approx(math.radians(10), abs=1e-3)


def test_teleop_refuses_to_press_into_the_person_or_leave_the_reach(bedside):
    w, arms = bedside
    arm = arms["left"]
    arm.move_to(task_area(w))
    run(w, arm)
    q = arm.state.q
    arm.step(translation=(0.40, 0.0, 0.0))  # along the approach axis: down into the knee
    s = arm.state
    assert s.motion == Motion.BLOCKED and "person/" in s.message
    w.step()
    assert arm.state.q == q
    arm.step(translation=(0.0, 0.0, 1.5))  # out of reach
    assert arm.state.motion == Motion.BLOCKED
    assert "IK" in arm.state.message or "joint limit" in arm.state.message
    assert arm.state.q == q


def test_teleop_may_touch_the_person_lightly_with_the_tool(bedside):
    w, arms = bedside
    arm = arms["left"]
    arm.move_to(task_area(w))
    run(w, arm)
    # step down along the approach axis until refused: the last accepted pose may touch
    # the knee with the tool, no deeper than the touch depth
    for _ in range(60):
        arm.step(translation=(0.01, 0.0, 0.0))
        if arm.state.motion == Motion.BLOCKED:
            break
        run(w, arm)
    assert arm.state.motion == Motion.BLOCKED
    w.sync()
    w.scene.arm_collides(w.arm_q("left"), "left")
    for a, b, dist in w.scene.contacts():
        assert {a.split("_")[0], b.split("/")[0]} <= {"robot/left", "person", "robot"}
        assert -dist <= arm.touch_depth + 1e-9
