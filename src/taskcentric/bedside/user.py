"""A simulated user at the bedside: the person's part of a run, as commands.

The person confirms bed motions, points the head at the tag when the system
asks (Look mode), drives the robot back when it is too close, does the task
when control passes to them, and presses RUN-STOP when a ``run_stop`` fault
says so (then resets it after a pause). Each of these goes through
:meth:`BedsideSystem.command`, exactly as the web page's buttons will.

Times (simulated): a confirmation 2 s after the question; the task itself
``TASK_SECONDS`` after the hand-over (the home study's trials took 3 min 33 s
in all, autonomous setup included; dissertation §3.6.2), +-20 % seeded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from taskcentric.bedside.system import BedsideSystem

CONFIRM_AFTER_S = 2.0
LOOK_AFTER_S = 3.0
RESET_AFTER_S = 5.0
TASK_SECONDS = {"wiping_mouth": 120.0, "wiping_forehead": 80.0, "adjusting_blanket": 90.0}
DEFAULT_TASK_SECONDS = 60.0


@dataclass
class SimulatedUser:
    """The person's commands over simulated time."""

    system: BedsideSystem
    seed: int = 0
    run_stop_at: float | None = None
    tag_position: object = None  # callable -> world (x, y, z) of the tag, for Look mode
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed + 7919)
        self._asked_at: float | None = None
        self._handover_at: float | None = None
        self._stopped_at: float | None = None
        self._looked = False
        self._backing = 0.0
        base = TASK_SECONDS.get(self.system.task_name, DEFAULT_TASK_SECONDS)
        self.task_seconds = float(base * self.rng.uniform(0.8, 1.2))

    def tick(self, now: float, dt: float) -> None:
        s = self.system
        if self.run_stop_at is not None and self._stopped_at is None and now >= self.run_stop_at:
            s.command("run_stop", source="user")
            self._stopped_at = now
        if self._stopped_at is not None and s.latched and now >= self._stopped_at + RESET_AFTER_S:
            s.command("reset")
        snap_q = s._pending_question
        if snap_q and self._asked_at is None:
            self._asked_at = now
        if snap_q and self._asked_at is not None and now >= self._asked_at + CONFIRM_AFTER_S:
            s.command("confirm", yes=True)
            self._asked_at = None
        step = s.current
        if step is None:
            return
        if step.name == "find_tag" and step.waiting_for and not self._looked and \
                step.elapsed >= LOOK_AFTER_S and self.tag_position is not None:
            x, y, z = self.tag_position()  # type: ignore[operator]
            pan, tilt = s.robot.head.pan_tilt_for(np.array([x, y, z]))
            s.command("teleop", device="head", pan=pan, tilt=tilt)
            self._looked = True
        if step.name == "move_back":
            if s.too_close() and self._backing < 20.0:
                x, y, th = s.robot.base.state.pose
                # drive straight away from the bed's long axis, in the base frame
                away = math.copysign(1.0, y)
                vx = math.cos(th) * 0 + 0.15 * away * math.sin(th)
                vy = 0.15 * away * math.cos(th)
                s.command("teleop", device="base", vx=vx, vy=vy, wz=0.0)
                self._backing += dt
            else:
                s.command("done")
        if step.name == "do_task":
            if self._handover_at is None:
                self._handover_at = now
            if now >= self._handover_at + self.task_seconds:
                s.command("done")
                self._handover_at = None
