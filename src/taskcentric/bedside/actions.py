"""One state per PDDL action (as the original's ``adl_states.py``): what each step does.

Each :class:`Step` starts its devices in :meth:`Step.start`, is ticked every
control cycle by the executor until it returns an :class:`Outcome`, and is
cancelled safely by :meth:`Step.cancel` (RUN-STOP, timeout, replan). A step
never raises for a device problem: it ends with a failed outcome whose
message says what happened and what the user can do.

Where the original's behaviour is known (original_system.md §8) the step
follows it: MoveArm skips the reach for tasks around the head (feeding,
wiping the mouth or forehead, shaving) and otherwise reaches to a task-area
pose in a body frame (knee tasks: (0.28, 0, -0.10) in knee_left with
q = (0, 0, 1, 0); arm hygiene: (0.30, 0, -0.10) in the upper arm), in the
original mannequin model's frame convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from taskcentric.bedside.devices import Motion

if TYPE_CHECKING:
    from taskcentric.bedside.system import BedsideSystem


@dataclass(frozen=True)
class Outcome:
    """How a step ended: ``ok``, and a message for the user (what happened, what to do).

    ``final``: no replan can help (nobody on the bed): the system stops safely at once.
    """

    ok: bool
    message: str = ""
    final: bool = False


OK = Outcome(True)

HEAD_TASKS = ("feeding", "wiping_mouth", "wiping_forehead", "shaving")
# task-area reach per task: (frame, position, quaternion xyzw) in the original
# mannequin convention (original_system.md §8, MoveArmState)
TASK_AREA = {
    "scratching_knee_left": ("knee_left", (0.28, 0.0, -0.10), (0.0, 0.0, 1.0, 0.0)),
    "adjusting_blanket": ("knee_left", (0.28, 0.0, -0.10), (0.0, 0.0, 1.0, 0.0)),
    "bathing_legs": ("knee_left", (0.28, 0.0, -0.10), (0.0, 0.0, 1.0, 0.0)),
    "arm_hygiene": ("upper_arm_left", (0.30, 0.0, -0.10), (0.0, 0.0, 1.0, 0.0)),
}
ARM_HOME = {  # original_system.md §8 (ConfigureModelRobotState), clipped to the soft limits
    "right": (-1.8, 2.45, -1.9, -2.0, 3.5, -1.5, 0.0),
    "left": (3 * math.pi / 4, -0.6, math.radians(20), math.radians(-150), math.radians(150),
             math.radians(-110), 0.0),
}


class Step:
    """The behaviour of one PDDL action."""

    name = ""
    timeout_s = 30.0
    needs_user = False  # waits for the user's "done" (move back, do the task)
    help = ""  # one line for the interface

    def __init__(self, system: BedsideSystem, args: tuple[str, ...]) -> None:
        self.sys = system
        self.args = args
        self.elapsed = 0.0
        self.waiting_for = ""  # what the step waits for, shown to the user

    def start(self) -> None:
        """Begin (command the devices)."""

    def tick(self, dt: float) -> Outcome | None:
        """One control cycle; an :class:`Outcome` when the step has ended."""
        return OK

    def cancel(self) -> None:
        """Stop what this step moves."""


class FindTag(Step):
    name = "find_tag"
    timeout_s = 60.0
    help = "Looking for the bed's AR tag; move the head with Look if it is not in view."

    def start(self) -> None:
        self.sweep = [0.0, 0.6, -0.6, 1.2, -1.2, 1.8, -1.8, 2.4, -2.4]
        self.i = 0

    def tick(self, dt: float) -> Outcome | None:
        if self.sys.tag_seen_recently(0.5):
            self.sys.robot.head.stop()
            return OK
        head = self.sys.robot.head
        if head.state.motion != Motion.MOVING and not self.sys.user_controls_head:
            if self.i < len(self.sweep):  # a slow scan, tilted toward bed height
                head.set_pan_tilt(self.sweep[self.i], 0.35)
                self.i += 1
            else:
                self.waiting_for = "the user to point the head at the bed's tag (Look mode)"
        return None

    def cancel(self) -> None:
        self.sys.robot.head.stop()


class CheckOccupancy(Step):
    name = "check_occupancy"
    timeout_s = 5.0
    help = "Checking that someone is in the bed (pressure mat)."

    def tick(self, dt: float) -> Outcome | None:
        occ = self.sys.devices.mat.occupied()
        if occ is None:
            return Outcome(False, "the pressure mat sends nothing; check that it is plugged "
                                  "in, then press Start again")
        if occ:
            return OK
        return None if self.elapsed < self.timeout_s - 0.2 else Outcome(
            False, "nobody is detected on the bed; the task needs the person lying on it",
            final=True)


class RegisterHead(Step):
    name = "register_head"
    timeout_s = 12.0
    help = "Finding where the person's head is from the pressure mat."

    def start(self) -> None:
        self.sys.estimator.reset()
        self.sys._images_seen = 0

    def tick(self, dt: float) -> Outcome | None:
        est = self.sys.collect_head_estimate()
        if est is None:
            if self.sys.devices.mat.read() is None:
                return Outcome(False, "the pressure mat sends nothing; check that it is "
                                      "plugged in, then press Start again")
            return None
        return OK


class TrackTag(Step):
    name = "track_tag"
    timeout_s = 10.0
    help = "Following the bed's AR tag with the head."

    def start(self) -> None:
        self.sys.robot.head.track_tag(True)

    def tick(self, dt: float) -> Outcome | None:
        return OK if self.sys.tag_seen_recently(0.5) else None

    def cancel(self) -> None:
        self.sys.robot.head.track_tag(False)


class MoveBack(Step):
    name = "move_back"
    timeout_s = 300.0
    needs_user = True
    help = "The robot is too close to the bed: drive it back (Drive mode), then press Done."

    def start(self) -> None:
        self.waiting_for = "the user to drive the robot back from the bed and press Done"

    def tick(self, dt: float) -> Outcome | None:
        if self.sys.take_user_done():
            return OK if not self.sys.too_close() else Outcome(
                False, "the robot is still too close to the bed; drive it back further")
        return None


class CallBaseSelection(Step):
    name = "call_base_selection"
    timeout_s = 10.0
    help = "Choosing where the robot stands and how the bed is set (TOC lookup)."

    def tick(self, dt: float) -> Outcome | None:
        return self.sys.select_configs()


class ConfigureModelRobot(Step):
    name = "configure_model_robot"
    timeout_s = 180.0
    help = "Setting the bed and the robot's torso and arms for the task."

    def start(self) -> None:
        # the arms go home first and only then do the bed and the torso move: no arm
        # motion while the bed moves under the person
        self.phase = "arms"
        for side, arm in self.sys.robot.arms.items():
            arm.move_joints(self.sys.home_q(side))

    def _command_bed_and_torso(self) -> None:
        c = self.sys.selected_config()
        if c.get("bed") and self.sys.bed_movable:
            self.sys.devices.bed.command(**self.sys.bed_targets(c))
        self.sys.robot.torso.command(c["torso"])
        self.phase = "bed"
        self.waiting_for = ""

    def tick(self, dt: float) -> Outcome | None:
        arms = [a.state for a in self.sys.robot.arms.values()]
        for a in arms:
            if a.motion in (Motion.BLOCKED, Motion.TIMEOUT):
                return Outcome(False, f"an arm could not reach its home posture ({a.message})")
        if self.phase == "arms":
            if not all(a.motion == Motion.REACHED for a in arms):
                return None
            if self.sys.bed_moves_under_person():
                self.phase = "confirm"
                self.waiting_for = "the user to confirm that the bed may move"
                self.sys.ask_confirmation("The bed will move (height and head rest) with you "
                                          "on it. Confirm to continue.")
            else:
                self._command_bed_and_torso()
            return None
        if self.phase == "confirm":
            answer = self.sys.take_confirmation()
            if answer is None:
                return None
            if not answer:
                return Outcome(False, "the user declined the bed motion")
            self._command_bed_and_torso()
            return None
        bed = self.sys.devices.bed.state
        if bed.motion == Motion.STUCK:
            return Outcome(False, "the bed stopped moving (an actuator is stuck); check the "
                                  "bed, then press Start again")
        torso = self.sys.robot.torso.state
        if bed.motion in (Motion.REACHED, Motion.IDLE) and torso.motion == Motion.REACHED:
            return OK
        return None

    def cancel(self) -> None:
        self.sys.devices.bed.stop()
        self.sys.robot.torso.stop()
        for arm in self.sys.robot.arms.values():
            arm.stop()


class MoveRobot(Step):
    name = "move_robot"
    timeout_s = 240.0
    help = "Driving to the chosen place beside the bed, then servoing on the tag."

    def start(self) -> None:
        c = self.sys.selected_config()
        b = c["base"]
        self.goal = (b["x"], b["y"], b["theta"])
        self.sys.robot.base.drive_to(self.goal, servo_on_tag=True,
                                     timeout_s=self.timeout_s - 1.0)

    def tick(self, dt: float) -> Outcome | None:
        s = self.sys.robot.base.state
        if s.motion == Motion.REACHED:
            return OK
        if s.motion in (Motion.BLOCKED, Motion.TIMEOUT, Motion.STUCK, Motion.STOPPED):
            why = s.message or s.motion.value
            return Outcome(False, f"the base did not reach its goal ({why}); check the way "
                                  "around the bed, then press Start again")
        return None

    def cancel(self) -> None:
        self.sys.robot.base.stop()


class StopTracking(Step):
    name = "stop_tracking"
    timeout_s = 2.0
    help = "Stopping the head's tag tracking; the head is yours again."

    def start(self) -> None:
        self.sys.robot.head.track_tag(False)


class MoveArm(Step):
    name = "move_arm"
    timeout_s = 16.0
    help = "Bringing the hand to the task area."

    def start(self) -> None:
        task = self.sys.task_name
        if task in HEAD_TASKS or task not in TASK_AREA:
            self.skip = True  # as the original: arm motion near the head is the user's
            return
        self.skip = False
        self.arm = self.sys.robot.arms[self.sys.arm_side]
        self.arm.move_to(self.sys.task_area_goal(), timeout_s=15.0)

    def tick(self, dt: float) -> Outcome | None:
        if self.skip:
            return OK
        s = self.arm.state
        if s.motion == Motion.REACHED:
            return OK
        if s.motion in (Motion.BLOCKED, Motion.TIMEOUT, Motion.STOPPED):
            why = s.message or s.motion.value
            if self.sys.note_arm_failure():  # tried again already: the user takes the hand
                self.sys.trace.log("message", text=f"the hand could not reach the task area "
                                   f"({why}); it stays where it is for the user")
                return OK
            return Outcome(False, f"the hand could not reach the task area ({why}); move it "
                                  "with the Hand controls, or press Start again")
        return None

    def cancel(self) -> None:
        if not self.skip:
            self.arm.stop()


class DoTask(Step):
    name = "do_task"
    timeout_s = 1800.0
    needs_user = True
    help = "Your turn: move the hand to do the task, then press Done."

    def start(self) -> None:
        self.sys.handover()
        self.waiting_for = "the user to do the task and press Done"

    def tick(self, dt: float) -> Outcome | None:
        return OK if self.sys.take_user_done() else None


STEPS: dict[str, type[Step]] = {s.name: s for s in (
    FindTag, CheckOccupancy, RegisterHead, TrackTag, MoveBack, CallBaseSelection,
    ConfigureModelRobot, MoveRobot, StopTracking, MoveArm, DoTask)}


def task_area_frame(task: str, robot_side: float) -> str | None:
    """The body frame of the task-area reach: the limb on the robot's side of the bed
    (``robot_side`` > 0: the person's left, +y)."""
    if task not in TASK_AREA:
        return None
    frame = TASK_AREA[task][0]
    return frame.replace("_left", "_right") if robot_side < 0 else frame


def task_area_pose(frame_world: np.ndarray, task: str, frame: str | None = None
                   ) -> np.ndarray | None:
    """World pose ``(4, 4)`` of the task-area goal given the body frame's world pose."""
    from taskcentric.spatial import make_transform, quat_xyzw_to_matrix
    from taskcentric.tasks.spec import ours_R_original

    if task not in TASK_AREA:
        return None
    default, pos, quat = TASK_AREA[task]
    frame = frame or default
    R = ours_R_original(frame, "original_mannequin")
    local = make_transform(R @ np.array(pos), R @ quat_xyzw_to_matrix(quat))
    return frame_world @ local
