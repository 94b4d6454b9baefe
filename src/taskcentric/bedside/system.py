"""The bedside system: sensed state, plan, execution, RUN-STOP, and the user's commands.

:class:`BedsideSystem` drives :class:`~taskcentric.bedside.devices.Devices` toward
one task. Every control cycle (:meth:`BedsideSystem.step`) it

1. handles the user's commands (start a task, Done, confirm, teleoperation);
2. while RUN-STOP is latched, keeps every device stopped and does nothing else;
   after a reset, continues the paused task by a new plan;
3. otherwise ticks the running step of the plan (:mod:`taskcentric.bedside.actions`);
   when a step ends it checks the step's PDDL effects against the sensed state
   (:meth:`sensed_state`), and before a step starts, its preconditions. A failed
   step, a failed check or a timeout updates the state and replans, at most
   ``max_replans`` times; then the system stops safely with the last message.

The latch is not a queued command. :meth:`BedsideSystem.run_stop` and
:meth:`BedsideSystem.reset` change it at once, from any thread, under one small
lock of its own, in the order they are called: a reset clears only the RUN-STOPs
received before it, never one that comes after it, and what a reset continues
(the paused task) is done by the next control cycle only while the latch is still
the one that reset left. A caller that runs the cycle in another thread (the web
page's runner) latches from its receiving thread and lets the cycle stop the
devices; see :mod:`taskcentric.bedside.web.runner`.

The planner is Unified Planning with Fast Downward on the ``adl`` domain
(:mod:`taskcentric.bedside.planning`); each plan is validated before it runs.
Everything that happens goes to :attr:`trace` with simulated and wall time, and
:meth:`snapshot` gives the state a web page shows.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from taskcentric.bedside import planning as pl
from taskcentric.bedside.actions import ARM_HOME, STEPS, Outcome, Step, task_area_pose
from taskcentric.bedside.devices import Devices, Motion
from taskcentric.bedside.log import Trace
from taskcentric.errors import TaskcentricError
from taskcentric.tasks.spec import load_task

MODEL = "autobed"
CONDITIONS = ("full", "no_bed_movement", "no_position_estimation")
TOO_CLOSE_M = 0.30  # base footprint closer than this to the bed: too close to start
BASE_REACHED_M = 0.10
BASE_REACHED_RAD = math.radians(10.0)
TORSO_TOL = 0.01
HOME_TOL = 0.15  # [rad] per joint
OCCUPANCY_POLL_S = 1.0
# steps whose success the sensed state remembers (per configuration)
_REACHED = {"move_robot": "base", "move_arm": "arm", "do_task": "task"}


@dataclass
class Command:
    """A user's command: ``kind`` (start, done, confirm, run_stop, reset, ...) and data."""

    kind: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class Selection:
    """What TOC's lookup chose: configurations (result format) and the query."""

    configs: list[dict[str, Any]]
    query: dict[str, float]
    distance: float
    score: float | None = None
    how: str = "nearest sample"


class BedsideSystem:
    """One robot, one bed, one person, one task at a time.

    Args:
        devices: the bed, mat and robot.
        clock: the current time [s] (simulated time in simulation).
        select: ``select(offsets) -> Selection``: TOC's online lookup for the task
            and condition, queried with the estimated person offsets.
        estimator: the head-position estimator (``reset()``, ``update(image)``,
            ``estimate()`` -> bed-frame (x, y) or None).
        head_to_offsets: ``(x, y) -> {"person/offset_x": ..., "person/offset_y": ...}``.
        frame_world: ``(frame, offsets, bed_values) -> world_T_frame`` in the model the
            system believes (the person where estimated), for the task-area reach.
        bed_geometry: ``(x_min, x_max, y_half)`` of the bed's footprint in the world.
        condition: full, no_bed_movement (the bed is not commanded) or
            no_position_estimation (the person is assumed at the centre).
        max_replans: replans before the system stops safely.
    """

    def __init__(
        self,
        devices: Devices,
        clock: Callable[[], float],
        *,
        task: str,
        select: Callable[[Mapping[str, float]], Selection],
        estimator: Any,
        head_to_offsets: Callable[[tuple[float, float]], dict[str, float]],
        frame_world: Callable[[str, Mapping[str, float]], np.ndarray],
        bed_geometry: tuple[float, float, float],
        condition: str = "full",
        arm: str = "left",
        max_replans: int = 5,
        planner: Callable[..., pl.Plan] = pl.plan,
    ) -> None:
        if condition not in CONDITIONS:
            raise ValueError(condition)
        self.devices = devices
        self.robot = devices.robot
        self.clock = clock
        self.task_name = task
        self._select = select
        self.estimator = estimator
        self._head_to_offsets = head_to_offsets
        self._frame_world = frame_world
        self.bed_geometry = bed_geometry
        self.condition = condition
        self.bed_movable = condition != "no_bed_movement"
        self.arm_side = arm
        self.max_replans = max_replans
        self._planner = planner
        self.trace = Trace(clock)
        self.inbox: deque[Command] = deque()
        self._latch_lock = threading.Lock()
        self.latched = False
        self.latch_seq = 0  # every change of the latch counts, in the order received
        self.run_stops = 0  # every RUN-STOP press counts, latched already or not
        self._resume_seq: int | None = None  # the reset whose resume the next cycle makes
        self.status = "idle"  # idle, running, paused, waiting, done, safe_stop
        self.outcome_message = ""
        self.plan: pl.Plan | None = None
        self.step_index = 0
        self.current: Step | None = None
        self.replans = 0
        self.plan_calls_left = 20  # plans made because the world differs from the plan
        self.states: list[dict[str, Any]] = []
        self.selection: Selection | None = None
        self.config_index = 0
        self.done_configs: list[int] = []
        self.head_estimate: tuple[float, float] | None = None
        self.offsets_used: dict[str, float] | None = None
        self.achieved: list[dict[str, Any]] = []  # per config: what the setup reached
        self._last_tag_time = -math.inf
        self._user_done = False
        self._confirmation: bool | None = None
        self._pending_question = ""
        self._reached_flags: dict[tuple[str, int], bool] = {}
        self.user_controls_head = False
        self.handed_over = False
        self.status_detail = ""
        self.last_tag = None
        self.last_mat_image = None
        self._last_image_time = -math.inf
        self._images_seen = 0
        self._occ: bool | None = None
        self._occ_time = -math.inf

    # ================================================================ commands
    def command(self, kind: str, **data: Any) -> None:
        """Queue a user command; RUN-STOP and reset change the latch at once, not queued."""
        if kind == "run_stop":
            self.run_stop(str(data.get("source", "user")))
            return
        if kind == "reset":
            self.reset()
            return
        self.inbox.append(Command(kind, data))

    def latch(self, source: str) -> int:
        """Latch RUN-STOP now, from any thread, without waiting for the control cycle.

        The devices are stopped by the caller that owns them (:meth:`run_stop`, or
        the next control cycle, which holds everything while latched). Returns the
        latch's sequence number after this press."""
        with self._latch_lock:
            first = not self.latched
            self.latched = True
            self.latch_seq += 1
            self.run_stops += 1
            self._resume_seq = None  # a reset before this press continues nothing
            seq = self.latch_seq
        if first:
            self.trace.log("safety", event="run_stop", source=source)
        return seq

    def run_stop(self, source: str = "user") -> None:
        """RUN-STOP: latch now and stop every device (call where the devices are owned:
        the control thread, or under the runner's lock)."""
        self.latch(source)
        self.hold_latched()

    def reset(self) -> bool:
        """Reset RUN-STOP now, from any thread: it clears the RUN-STOPs received before
        this call. A paused task continues at the next control cycle, by a new plan,
        unless RUN-STOP is pressed again first. Returns whether the latch was set."""
        self.trace.log("user", command="reset")
        with self._latch_lock:
            if not self.latched:
                return False
            self.latched = False
            self.latch_seq += 1
            self._resume_seq = self.latch_seq
        self.trace.log("safety", event="reset")
        return True

    def hold_latched(self) -> None:
        """While latched: every device stopped, the running step cancelled, the task
        paused. Idempotent; a no-op when not latched."""
        if not self.latched:
            return
        self._stop_everything()
        if self.current is not None:
            self.current.cancel()
            self._end_state("stopped", "RUN-STOP")
            self.current = None
        if self.status in ("running", "waiting"):
            self.status = "paused"

    def _resume_after_reset(self) -> None:
        """The cycle's half of a reset: continue the paused task, if the latch is still
        the one the reset left (no RUN-STOP came after it)."""
        with self._latch_lock:
            if self._resume_seq is None or self._resume_seq != self.latch_seq or self.latched:
                return
            self._resume_seq = None
        if self.status == "paused":  # continue from what is sensed now, by a new plan
            self.status = "running"
            self._replan("RUN-STOP was reset", count=False)

    def _stop_everything(self) -> None:
        d = self.devices
        d.bed.stop()
        r = self.robot
        r.base.stop()
        r.torso.stop()
        r.head.stop()
        for arm in r.arms.values():
            arm.stop()

    def _handle(self, c: Command) -> None:
        self.trace.log("user", command=c.kind, **c.data)
        if c.kind == "start":
            self.start(str(c.data.get("task", self.task_name)))
        elif c.kind == "done":
            self._user_done = True
        elif c.kind == "confirm":
            self._confirmation = bool(c.data.get("yes", True))
        elif c.kind == "undo":
            self._stop_everything()
            if self.current is not None:
                self.current.cancel()
                self._end_state("cancelled", "undo")
                self.current = None
            self.status = "idle"
        elif c.kind == "teleop":
            if not self.latched:
                self._teleop(c.data)

    def _teleop(self, d: Mapping[str, Any]) -> None:
        dev = d.get("device")
        r = self.robot
        if dev == "head":
            self.user_controls_head = True
            r.head.set_pan_tilt(float(d["pan"]), float(d["tilt"]))
        elif dev == "base":
            r.base.velocity(float(d.get("vx", 0)), float(d.get("vy", 0)), float(d.get("wz", 0)))
        elif dev == "arm":
            arm = r.arms[str(d.get("side", self.arm_side))]
            if "q" in d:  # a posture (the web page's Ready posture)
                arm.move_joints(tuple(float(v) for v in d["q"]))
            else:
                arm.step(tuple(d.get("translation", (0, 0, 0))),
                         tuple(d.get("rotation", (0, 0, 0))))
        elif dev == "torso":
            r.torso.command(float(d["height"]))
        elif dev == "bed":
            self.devices.bed.command(height=d.get("height"), head_rest=d.get("head_rest"),
                                     leg_rest=d.get("leg_rest"))

    # ================================================================ the task
    def start(self, task: str | None = None) -> None:
        """Plan and begin the task (the web page's Start)."""
        if self.latched:
            self.trace.log("message", text="RUN-STOP is latched; reset it before starting")
            return
        self.task_name = task or self.task_name
        self.status = "running"
        self.replans = 0
        self._sense()
        self._new_plan("start")

    def _new_plan(self, why: str) -> bool:
        state = self.sensed_state()
        try:
            plan = self._planner(state, self.task_name, MODEL)
            pl.validate(plan, state, self.task_name, MODEL)
        except TaskcentricError as e:
            self.trace.log("plan", ok=False, why=why, error=str(e), state=str(state))
            return self._replan(f"planning failed: {e}")
        self.plan = plan
        self.step_index = 0
        self.trace.log("plan", ok=True, why=why, state=str(state), steps=list(plan.names),
                       planner_s=round(plan.time_s, 4))
        return True

    def _replan(self, reason: str, *, count: bool = True) -> bool:
        if count:
            self.replans += 1
        if self.replans > self.max_replans:
            self._safe_stop(f"{reason}; gave up after {self.max_replans} replans")
            return False
        self.trace.log("message", text=f"replanning: {reason}", replans=self.replans)
        self.plan = None
        return self._new_plan(reason)

    def _safe_stop(self, message: str) -> None:
        self._stop_everything()
        if self.current is not None:
            self.current.cancel()
            self._end_state("failed", message)
            self.current = None
        self.status = "safe_stop"
        self.outcome_message = message
        self.trace.log("message", text=f"stopped safely: {message}")

    # ================================================================ control cycle
    def step(self, dt: float) -> None:
        """One control cycle of the system (devices are ticked by their own loop)."""
        while self.inbox:
            self._handle(self.inbox.popleft())
        self._sense()
        if self.latched:
            self.hold_latched()  # a latched RUN-STOP holds everything, every cycle
            return
        self._resume_after_reset()
        if self.latched:  # pressed while the resume planned
            self.hold_latched()
            return
        if self.status != "running" or self.plan is None:
            return
        if self.current is None:
            self._begin_next()
            if self.current is None:
                return
        step = self.current
        if self._person_left(dt):  # an invariant of every step after registration
            step.cancel()
            self._finish(step, Outcome(False, "the person is no longer on the bed (the "
                                              "pressure mat reads nobody); the task stopped",
                                       final=True))
            return
        step.elapsed += dt
        try:
            outcome = step.tick(dt)
        except TaskcentricError as e:
            outcome = Outcome(False, str(e))
        if self.latched:  # pressed while the step waited for the selection (web runner)
            self.hold_latched()
            return
        if outcome is None and step.elapsed > step.timeout_s:
            step.cancel()
            outcome = Outcome(False, f"{step.name} timed out after {step.timeout_s:g} s")
        if outcome is None:
            self.status_detail = step.waiting_for
            return
        self._finish(step, outcome)

    def _begin_next(self) -> None:
        assert self.plan is not None
        if self.step_index >= len(self.plan):
            self._plan_complete()
            return
        action = self.plan.actions[self.step_index]
        state = self.sensed_state()
        missing = pl.unmet(action.pre, state)
        if missing:  # the world is not as planned (often better: an effect already holds)
            self.plan_calls_left -= 1
            if self.plan_calls_left <= 0:
                self._safe_stop(f"the sensed state keeps differing from the plan ({missing})")
                return
            self.trace.log("message", text=f"before {action.name}, the sensed state lacks "
                                           f"{missing}; a new plan from what is sensed")
            self._new_plan(f"preconditions of {action.name}")
            return
        step = STEPS[action.name](self, action.args)
        self.current = step
        self.states.append({"name": action.name, "start_s": self.clock(), "end_s": None,
                            "outcome": "running"})
        self.trace.log("state", name=action.name, event="start", args=list(action.args))
        step.start()

    def _finish(self, step: Step, outcome: Outcome) -> None:
        self.current = None
        if outcome.ok and step.name in _REACHED:  # memory the sensed state needs
            self.mark_reached(_REACHED[step.name])
        if outcome.ok:
            action = self.plan.actions[self.step_index]
            state = self.sensed_state()
            missing = pl.unmet(action.post, state)
            if missing:
                outcome = Outcome(False, f"{action.name} ended but the sensed state lacks "
                                         f"{missing}")
        self._end_state("succeeded" if outcome.ok else "failed", outcome.message)
        if outcome.ok:
            self.step_index += 1
            return
        self.outcome_message = outcome.message
        if outcome.final:
            self._safe_stop(outcome.message)
            return
        self._replan(outcome.message)

    def _end_state(self, how: str, message: str) -> None:
        if self.states and self.states[-1]["end_s"] is None:
            self.states[-1].update(end_s=self.clock(), outcome=how)
            self.trace.log("state", name=self.states[-1]["name"], event="end", outcome=how,
                           message=message)

    def _plan_complete(self) -> None:
        """The plan ran: the task is done for this configuration; the next one, if any."""
        self.done_configs.append(self.config_index)
        n = len(self.selection.configs) if self.selection else 1
        if self.config_index + 1 < n:
            self.config_index += 1
            self.handed_over = False
            self.trace.log("message", text=f"configuration {self.config_index + 1} of {n}")
            self._new_plan("next configuration")
            return
        self.status = "done"
        self.trace.log("message", text="task completed")

    # ================================================================ sensing
    def _sense(self) -> None:
        det = self.robot.tag_detector.detect()
        if det is not None:
            self._last_tag_time = self.clock()
            self.last_tag = det

    def _person_left(self, dt: float) -> bool:
        """The mat has read nobody for a second since the head was registered."""
        if self.head_estimate is None or self.occupancy() is not False:
            self._unoccupied_s = 0.0
            return False
        self._unoccupied_s = getattr(self, "_unoccupied_s", 0.0) + dt
        return self._unoccupied_s >= 1.0

    def occupancy(self) -> bool | None:
        """The mat's occupancy, polled once a second (the original asked a service,
        ``autobed_occ_status``; a frame a cycle is not needed to see someone leave)."""
        now = self.clock()
        if now - self._occ_time >= OCCUPANCY_POLL_S - 1e-9:
            self._occ = self.devices.mat.occupied()
            self._occ_time = now
        return self._occ

    def tag_seen_recently(self, within_s: float) -> bool:
        return self.clock() - self._last_tag_time <= within_s + 1e-9

    def sensed_state(self) -> pl.State:
        """The PDDL atoms that the devices' readings make true now."""
        t, m = self.task_name, MODEL
        atoms: list[tuple[str, ...]] = []
        if self.tag_seen_recently(10.0):
            atoms.append(("found-tag", m))
        head = self.robot.head
        if getattr(head, "tracking", False) and self.tag_seen_recently(1.0):
            atoms.append(("is-tracking-tag", m))
        occupied = self.occupancy()
        if occupied:
            atoms.append(("occupied", m))
            if self.head_estimate is not None:
                atoms.append(("head-registered", m))
        if self.too_close():
            atoms.append(("too-close", m))
        if self.selection is not None:
            atoms.append(("base-selected", t, m))
            c = self.selected_config()
            if self._bed_configured(c):
                atoms.append(("configured", "bed", t, m))
            if abs(self.robot.torso.state.position[0] - c["torso"]) <= TORSO_TOL:
                atoms.append(("configured", "spine", t, m))
            if self._base_at_goal(c) and self._reached_flags.get(("base", self.config_index)):
                atoms.append(("base-reached", t, m))
        if self._arm_home():
            atoms.append(("arm-home", t, m))
        if self._reached_flags.get(("arm", self.config_index)):
            atoms.append(("arm-reached", t, m))
        if self._reached_flags.get(("task", self.config_index)):
            atoms.append(("task-completed", t, m))
        return pl.State(atoms)

    def too_close(self) -> bool:
        x, y, _ = self.robot.base.state.pose
        x0, x1, half = self.bed_geometry
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(abs(y) - half, 0.0)
        near = math.hypot(dx, dy) < TOO_CLOSE_M + 0.35  # 0.35: half the base's footprint
        at_goal = self.selection is not None and self._base_at_goal(self.selected_config())
        return near and not at_goal

    def bed_targets(self, c: Mapping[str, Any]) -> dict[str, float]:
        """What to command the bed for configuration ``c``: ``height`` [m], ``head_rest`` [rad].

        The bed's controller stops anywhere within its tolerance of a target, so a
        target on the edge of the task's own bounds (feeding needs the head rest
        at 55 deg or more; TOC often chooses exactly 55) is moved inside them by
        the tolerance plus half a degree / half a centimetre: the bed then
        stops inside the bounds whichever side it comes from.
        """
        targets = {"height": float(c["bed"]["height"]),
                   "head_rest": math.radians(c["bed"]["head_rest_deg"])}
        tol = self.devices.bed.tolerance
        margin = {"height": 0.005, "head_rest": math.radians(0.5)}
        for name, cons in load_task(self.task_name).constraints.items():
            dof = name.rsplit("/", 1)[-1]
            if dof in targets:
                lo, hi = cons["bounds"]
                pad = tol[dof] + margin[dof]
                targets[dof] = min(max(targets[dof], lo + pad), max(hi - pad, lo + pad))
        return targets

    def _bed_configured(self, c: Mapping[str, Any]) -> bool:
        if not c.get("bed") or not self.bed_movable:
            return True
        s = self.devices.bed.state
        target = self.bed_targets(c)
        tol = self.devices.bed.tolerance
        return (abs(s.height - target["height"]) <= tol["height"] + 0.005 and
                abs(s.head_rest - target["head_rest"]) <= tol["head_rest"] + math.radians(1.0))

    def _base_at_goal(self, c: Mapping[str, Any]) -> bool:
        x, y, th = self.robot.base.state.pose
        b = c["base"]
        dth = (th - b["theta"] + math.pi) % (2 * math.pi) - math.pi
        return math.hypot(x - b["x"], y - b["y"]) <= BASE_REACHED_M and abs(dth) <= BASE_REACHED_RAD

    def _arm_home(self) -> bool:
        arm = self.robot.arms[self.arm_side]
        q = np.array(arm.state.q)
        home = np.array(self.home_q(self.arm_side))
        d = np.abs((q - home + np.pi) % (2 * np.pi) - np.pi)
        return bool(np.all(d <= HOME_TOL))

    # ================================================================ used by the steps
    def home_q(self, side: str) -> tuple[float, ...]:
        return tuple(getattr(self.robot.arms[side], "home", ARM_HOME[side]))

    def collect_head_estimate(self) -> tuple[float, float] | None:
        """Stream the mat's new frames into the estimator; the head once its window is
        full (the dissertation's estimator: a 30-sample median, 6 s at 5 Hz)."""
        img = self.devices.mat.read()
        if img is None:
            return None
        if img.time <= self._last_image_time:
            return None
        self._last_image_time = img.time
        self.last_mat_image = img
        self._images_seen += 1
        est = self.estimator.update(img)
        if est is None or self._images_seen < getattr(self.estimator, "window", 1):
            return None
        self.head_estimate = (float(est[0]), float(est[1]))
        self.trace.log("message", text="head registered", head_estimate=self.head_estimate)
        return self.head_estimate

    def select_configs(self) -> Outcome:
        if self.head_estimate is None:
            return Outcome(False, "no head position to select configurations for")
        if self.condition == "no_position_estimation":
            offsets = {"person/offset_x": 0.0, "person/offset_y": 0.0}
        else:
            offsets = self._head_to_offsets(self.head_estimate)
        try:
            sel = self._select(offsets)
        except TaskcentricError as e:
            return Outcome(False, f"no configuration for this position: {e}")
        if not sel.configs:
            return Outcome(False, "TOC's lookup has no configuration for this task")
        # the original picked the configuration closest to the robot first
        x, y, _ = self.robot.base.state.pose
        order = sorted(range(len(sel.configs)), key=lambda i: math.hypot(
            sel.configs[i]["base"]["x"] - x, sel.configs[i]["base"]["y"] - y))
        sel = Selection([sel.configs[i] for i in order], sel.query, sel.distance, sel.score,
                        sel.how)
        self.selection = sel
        self.offsets_used = dict(offsets)
        self.trace.log("message", text="configurations selected", query=sel.query,
                       configs=sel.configs, distance=sel.distance, how=sel.how)
        return Outcome(True)

    def selected_config(self) -> dict[str, Any]:
        assert self.selection is not None
        return self.selection.configs[self.config_index]

    def bed_moves_under_person(self) -> bool:
        c = self.selected_config()
        if not c.get("bed") or not self.bed_movable:
            return False
        return not self._bed_configured(c)

    def ask_confirmation(self, question: str) -> None:
        self._confirmation = None
        self._pending_question = question
        self.trace.log("message", text=question, needs="confirmation")

    def take_confirmation(self) -> bool | None:
        a = self._confirmation
        if a is not None:
            self._confirmation = None
            self._pending_question = ""
        return a

    def take_user_done(self) -> bool:
        done, self._user_done = self._user_done, False
        return done

    def task_area_goal(self) -> np.ndarray:
        from taskcentric.bedside.actions import task_area_frame

        side = self.selected_config()["base"]["y"]  # the bed's centre line is y = 0
        frame = task_area_frame(self.task_name, side)
        bed = self.devices.bed.state
        offsets = dict(self.offsets_used or {})
        W = self._frame_world(frame, {**offsets, "bed/height": bed.height,
                                      "bed/head_rest": bed.head_rest})
        return task_area_pose(W, self.task_name, frame)

    def note_arm_failure(self) -> bool:
        """Count a failed reach for this configuration; True if it had failed before."""
        key = ("arm_failed", self.config_index)
        before = bool(self._reached_flags.get(key))
        self._reached_flags[key] = True
        return before

    def mark_reached(self, what: str) -> None:
        self._reached_flags[(what, self.config_index)] = True

    def handover(self) -> None:
        """Control passes to the user: record what the autonomous setup reached."""
        self.handed_over = True
        self.achieved.append({"config_index": self.config_index, "time_s": self.clock()})
        self.trace.log("message", text="control passes to the user", config=self.config_index)

    # ================================================================ the stream
    def snapshot(self) -> dict[str, Any]:
        """What a web page shows: status, plan with the current step, waiting for, devices."""
        plan = [] if self.plan is None else list(self.plan.names)
        cur = self.current
        bed = self.devices.bed.state
        return {
            "time_s": self.clock(), "status": self.status, "latched": self.latched,
            "latch_seq": self.latch_seq,
            "task": self.task_name, "plan": plan, "step_index": self.step_index,
            "step": None if cur is None else cur.name,
            "help": None if cur is None else cur.help,
            "waiting_for": None if cur is None else (cur.waiting_for or None),
            "question": self._pending_question or None,
            "replans": self.replans, "message": self.outcome_message,
            "bed": {"height": bed.height, "head_rest_deg": math.degrees(bed.head_rest),
                    "leg_rest_deg": math.degrees(bed.leg_rest), "motion": bed.motion.value},
            "occupied": self._occ,
            "head_estimate": self.head_estimate,
            "base": list(self.robot.base.state.pose),
        }


__all__ = ["BedsideSystem", "Command", "Selection", "CONDITIONS", "MODEL", "Motion"]
