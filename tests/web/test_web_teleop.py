"""The page's manual controls as system commands, without a server or threads.

Each test drives a :class:`BedsideRunner`'s control cycle by hand: a message is
applied as the control thread would (``_apply``), then cycles run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import make_runner
from taskcentric.bedside.devices import Motion
from taskcentric.bedside.web.protocol import (
    HOLD_DEADMAN_S,
    STEP_M,
    STEP_RAD,
    Click,
    Plain,
    StepControl,
)
from taskcentric.bedside.web.teleop import TeleopRefused, blocked_kind, ready_posture


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture(scope="module")
def runner():
    r = make_runner()
    clock = Clock()
    r.teleop.clock = clock
    r.clock = clock
    # both arms out of the tuck to the ready posture, where the hands can move freely
    for side, arm in r.system.robot.arms.items():
        arm.move_joints(ready_posture(arm, r.system.home_q(side)))
    for _ in range(200):
        r._cycle()
        if all(a.state.motion == Motion.REACHED for a in r.system.robot.arms.values()):
            break
    assert all(a.state.motion == Motion.REACHED for a in r.system.robot.arms.values())
    return r


def run(r, msg, cycles=0):
    with r.lock:
        r._apply(msg)
    for _ in range(cycles):
        r.clock.t += r.period
        r._cycle()


def hand_in_base(r, side="left"):
    return np.array(r.state()["devices"]["arms"][side]["in_base"])


def settle(r, cycles=30):
    for _ in range(cycles):
        r.clock.t += r.period
        r._cycle()


def test_a_hand_step_moves_the_tool_by_the_step_in_the_base_frame(runner):
    p0 = hand_in_base(runner)
    run(runner, StepControl(type="step", control="hand.left.down", size="S"), cycles=10)
    p1 = hand_in_base(runner)
    assert p1 - p0 == pytest.approx([0.0, 0.0, -STEP_M["S"]], abs=3e-3)
    run(runner, StepControl(type="step", control="hand.left.forward", size="XS"), cycles=10)
    assert hand_in_base(runner) - p1 == pytest.approx([STEP_M["XS"], 0.0, 0.0], abs=3e-3)
    assert runner.teleop.blocked == {}


def test_a_wrist_step_turns_the_tool_about_its_axis(runner):
    arm = runner.system.robot.arms["left"]
    R0 = np.asarray(arm.state.world_T_tool)[:3, :3]
    p0 = hand_in_base(runner)
    run(runner, StepControl(type="step", control="wrist.left.roll_right", size="S"), cycles=30)
    R1 = np.asarray(arm.state.world_T_tool)[:3, :3]
    angle = math.acos(np.clip((np.trace(R0.T @ R1) - 1) / 2, -1, 1))
    assert angle == pytest.approx(STEP_RAD["S"], abs=math.radians(1.0))
    assert np.allclose(R0[:, 0], R1[:, 0], atol=1e-2)  # about the tool's x axis
    assert np.allclose(hand_in_base(runner), p0, atol=3e-3)


def test_a_step_into_a_joint_limit_marks_the_button_blocked(runner):
    for _ in range(12):  # lift the hand step by step until the arm cannot follow
        run(runner, StepControl(type="step", control="hand.left.up", size="L"), cycles=20)
        if "hand.left.up" in runner.teleop.blocked:
            break
    info = runner.teleop.blocked["hand.left.up"]
    assert info["kind"] in ("joint_limit", "unreachable") and info["message"]
    assert runner.state()["teleop"]["blocked"]["hand.left.up"] == info
    # held against the block: one attempt, then the refreshes wait for a release
    run(runner, StepControl(type="hold", control="hand.left.up", size="L"), cycles=2)
    n = sum(e["kind"] == "user" for e in runner.system.trace.events)
    for _ in range(3):
        run(runner, StepControl(type="hold", control="hand.left.up", size="L"), cycles=2)
    assert sum(e["kind"] == "user" for e in runner.system.trace.events) == n
    assert runner.teleop.motion is None
    run(runner, Plain(type="release"))
    # a motion the other way clears it
    for _ in range(12):
        run(runner, StepControl(type="step", control="hand.left.down", size="L"), cycles=20)
        if "hand.left.down" not in runner.teleop.blocked:
            break
    assert "hand.left.up" not in runner.teleop.blocked


def test_a_hold_moves_until_released_and_the_deadman_stops_it(runner):
    torso = runner.system.robot.torso
    h0 = torso.state.position[0]
    run(runner, StepControl(type="hold", control="spine.up", size="S"), cycles=5)
    assert runner.teleop.status()["active"] == "spine.up"
    # refreshed in time: it keeps moving
    for _ in range(4):
        run(runner, StepControl(type="hold", control="spine.up", size="S"), cycles=3)
    h1 = torso.state.position[0]
    assert h1 > h0 + 0.01
    # no refresh: the deadman stops it within HOLD_DEADMAN_S plus one cycle
    cycles = math.ceil(HOLD_DEADMAN_S / runner.period) + 2
    settle(runner, cycles)
    assert runner.teleop.motion is None
    h2 = torso.state.position[0]
    settle(runner, 10)
    assert torso.state.position[0] == pytest.approx(h2, abs=1e-9)
    # a release stops at once
    run(runner, StepControl(type="hold", control="spine.down", size="S"), cycles=3)
    run(runner, Plain(type="release"), cycles=1)
    h3 = torso.state.position[0]
    settle(runner, 5)
    assert torso.state.position[0] == pytest.approx(h3, abs=2e-3)


def test_bed_steps_and_limits(runner):
    bed = runner.system.devices.bed
    run(runner, StepControl(type="step", control="bed.head_rest.down", size="S"), cycles=2)
    assert runner.teleop.blocked["bed.head_rest.down"]["kind"] == "joint_limit"  # flat already
    run(runner, StepControl(type="step", control="bed.head_rest.up", size="XS"), cycles=60)
    # the Autobed's controller stops within its 2 deg deadband of the target
    assert math.degrees(bed.state.head_rest) == pytest.approx(10.0, abs=3.5)
    assert "bed.head_rest.down" not in runner.teleop.blocked


def test_a_drive_step_moves_the_base_by_the_step(runner):
    x0, y0, th0 = runner.system.robot.base.state.pose
    run(runner, StepControl(type="step", control="drive.back", size="S"), cycles=20)
    x1, y1, th1 = runner.system.robot.base.state.pose
    # back: -x of the base frame, which faces the bed
    moved = np.array([x1 - x0, y1 - y0])
    forward = np.array([math.cos(th0), math.sin(th0)])
    assert float(moved @ forward) == pytest.approx(-STEP_M["S"], abs=2e-3)
    assert th1 == pytest.approx(th0, abs=1e-6)


def test_click_to_look_turns_the_head_toward_the_click(runner):
    pan0, tilt0 = runner.system.robot.head.state.position[:2]
    run(runner, Click(type="look_at", u=0.9, v=0.5), cycles=20)
    pan1, tilt1 = runner.system.robot.head.state.position[:2]
    assert pan1 < pan0 - math.radians(10)  # a click right of centre pans right
    assert tilt1 == pytest.approx(tilt0, abs=math.radians(1))


def test_refusals_while_latched_or_busy(runner):
    with runner.lock:
        runner.system.command("run_stop", source="test")
    with pytest.raises(TeleopRefused, match="RUN-STOP is latched"):
        run(runner, StepControl(type="step", control="hand.left.up", size="S"))
    run(runner, Plain(type="reset"), cycles=2)
    assert not runner.system.latched


def test_blocked_kinds():
    assert blocked_kind("joint limit: r_elbow_flex_joint") == "joint_limit"
    assert blocked_kind("the step would touch: robot/l_forearm touches bed/frame") == "collision"
    assert blocked_kind("no IK solution for that step") == "unreachable"


def _system_takes_postures() -> bool:
    import inspect

    from taskcentric.bedside.system import BedsideSystem

    return '"q" in d' in inspect.getsource(BedsideSystem._teleop)


@pytest.mark.skipif(not _system_takes_postures(), reason="BedsideSystem's teleop command "
                    "does not take a posture (q=) yet")
def test_the_ready_posture_frees_the_hand_from_home(runner):
    arm = runner.system.robot.arms["right"]
    home = runner.system.home_q("right")
    with runner.lock:
        arm.move_joints(home)
    settle(runner, 60)
    assert arm.state.motion == Motion.REACHED
    # from home (on three joint limits) a step up is refused
    run(runner, StepControl(type="step", control="hand.right.up", size="S"), cycles=3)
    assert runner.teleop.blocked["hand.right.up"]["kind"] == "joint_limit"
    # the ready posture, then the same step goes
    run(runner, StepControl(type="step", control="hand.right.ready"), cycles=60)
    assert np.allclose(arm.state.q, ready_posture(arm, home), atol=1e-3)
    p0 = hand_in_base(runner, "right")
    run(runner, StepControl(type="step", control="hand.right.up", size="S"), cycles=10)
    assert hand_in_base(runner, "right")[2] == pytest.approx(p0[2] + STEP_M["S"], abs=3e-3)
    assert "hand.right.up" not in runner.teleop.blocked


def test_look_at_the_hand_centres_it_in_the_view(runner):
    arm = runner.system.robot.arms["right"]
    run(runner, StepControl(type="step", control="look.hand_right"), cycles=40)
    w = runner.world
    w.sync()
    cid = w.model.camera(runner.camera.camera).id
    to_hand = np.asarray(arm.state.world_T_tool)[:3, 3] - w.data.cam_xpos[cid]
    axis = -w.data.cam_xmat[cid].reshape(3, 3)[:, 2]  # MuJoCo cameras look along -z
    angle = math.degrees(math.acos(float(axis @ to_hand) / float(np.linalg.norm(to_hand))))
    assert angle < 10.0


@pytest.mark.skipif(_system_takes_postures(), reason="the system takes postures")
def test_a_posture_the_system_cannot_take_is_shown_blocked(runner):
    run(runner, StepControl(type="step", control="hand.left.ready"), cycles=2)
    assert "takes no posture" in runner.teleop.blocked["hand.left.ready"]["message"]
