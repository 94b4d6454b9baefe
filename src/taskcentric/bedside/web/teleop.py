"""The page's manual controls as commands of the bedside system.

:class:`Teleop` turns a control of the page (``hand.left.up`` by a step of size
``S``, a press-and-hold on ``bed.head_rest.up``, a click on the camera view) into
the system's own ``teleop`` commands (:meth:`BedsideSystem.command`), the same the
simulated user and the CLI send: the page is a view of the system, not a second
controller. It reads the devices only through their protocols' ``state``.

* **Steps.** Hand: a Cartesian step of 1.5 / 4 / 11 / 25 cm (XS / S / M / L) in
  the robot's base frame (x forward, y left, z up), turned into the tool frame
  the arm protocol takes; wrist: a rotation of 10 / 18 / 36 / 60 deg about a tool
  axis. Head: pan or tilt by the rotation step. Spine, bed height: the
  translation step; head and leg rest: the rotation step. Drive: the step's
  distance (or angle) at the size's speed, over as many control cycles as it
  takes.
* **Holds** repeat the motion every control cycle while the page refreshes them
  (at least every :data:`~.protocol.HOLD_DEADMAN_S`); a hold not refreshed in
  time, a ``release``, another command or RUN-STOP stops it. Position devices
  (head, spine, bed) are commanded a little ahead of where they are each cycle
  and, at the end, to where they are (which stops them within one cycle); the
  hand repeats its step; the base gets its velocity every cycle.
* **Blocked.** A step the arm or base refuses (a collision, a joint limit, no
  IK solution) or a position device clipped at its limit marks the control as
  blocked, with the reason, until that device moves again.
* **Busy.** A device the running plan step is moving (the bed while
  CONFIGURE ROBOTS sets it, the base during MOVE ROBOT, the hand during
  MOVE ARM) refuses manual commands, with the step named.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from taskcentric.bedside.devices import Motion
from taskcentric.bedside.web.protocol import (
    CONTROLS,
    DRIVE_SPEED,
    HOLD_DEADMAN_S,
    STEP_M,
    STEP_RAD,
    TURN_SPEED,
)

# plan steps that move a device themselves: manual commands to it wait
BUSY = {
    "configure_model_robot": {"bed", "torso", "arm"},
    "move_robot": {"base"},
    "move_arm": {"arm"},
    "track_tag": {"head"},
}
# how far ahead of where it is a held position device is commanded each cycle
HOLD_LEAD = {"head": 0.25, "torso": 0.01, "height": 0.03, "head_rest": math.radians(6.0),
             "leg_rest": math.radians(10.0)}
LIMIT_EPS = {"head": math.radians(0.5), "torso": 0.002, "height": 0.002,
             "head_rest": math.radians(0.5), "leg_rest": math.radians(0.5)}
STOP_SHORT_M = 0.45  # click-to-drive stops this far short of the clicked floor point [m]
READY_MARGIN = 0.5  # [rad] the ready posture: home pulled this far inside every joint limit


def ready_posture(arm, home: tuple[float, ...]) -> tuple[float, ...]:
    """The hand's ready posture: ``home`` pulled :data:`READY_MARGIN` inside the arm's
    limits (where it has them: ``lower``/``upper``). The original's home posture sits
    on three of the PR2's soft limits (shoulder pan, shoulder lift, elbow), where most
    Cartesian steps would need a joint past its limit; from here every direction of
    the hand and the wrist is free of them."""
    lo, hi = getattr(arm, "lower", None), getattr(arm, "upper", None)
    q = np.array(home, dtype=float)
    if lo is None or hi is None:
        return tuple(q)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi - lo > 2 * READY_MARGIN)
    q = np.where(finite, np.clip(q, lo + READY_MARGIN, hi - READY_MARGIN), q)
    return tuple(float(v) for v in q)


class TeleopRefused(ValueError):
    """A manual command the system cannot take now, with why (shown to the user)."""


@dataclass
class _Motion:
    """A manual motion in progress: a hold, or a timed base step."""

    control: str
    size: str
    deadline: float  # wall time [s] after which a hold stops without a refresh
    cycles: int | None = None  # a timed step: control cycles left (None: a hold)
    velocity: tuple[float, float, float] | None = None  # base (vx, vy, wz)


def blocked_kind(message: str) -> str:
    """``collision``, ``joint_limit``, ``unreachable`` or ``blocked`` from a device message."""
    m = message.lower()
    if "joint limit" in m or "limit" in m:
        return "joint_limit"
    if "touch" in m or "collision" in m or "obstacle" in m or "collides" in m:
        return "collision"
    if "ik" in m or "reach" in m or "singular" in m:
        return "unreachable"
    return "blocked"


class Teleop:
    """Manual control of a :class:`~taskcentric.bedside.system.BedsideSystem`.

    Args:
        system: the system (its ``command`` API and its ``devices``).
        camera_ray: ``(u, v) -> (origin (3,), direction (3,))`` in the room frame for
            image coordinates in [0, 1], or ``None`` (no click-to-drive).
        fovy_deg: the camera's vertical field of view [deg] and ``aspect`` its
            width / height, for click-to-look.
        clock: wall time [s] (deadlines of holds).
    """

    def __init__(self, system, *, camera_ray: Callable[[float, float], tuple] | None = None,
                 fovy_deg: float = 55.0, aspect: float = 4 / 3,
                 clock: Callable[[], float]) -> None:
        self.system = system
        self.camera_ray = camera_ray
        self.fovy = math.radians(fovy_deg)
        self.aspect = aspect
        self.clock = clock
        self.motion: _Motion | None = None
        self.blocked: dict[str, dict[str, str]] = {}
        self._checks: list[tuple[str, str, Any]] = []  # (control, device, requested)
        self.last_command: str | None = None
        self._once: str | None = None  # the act-once control being held
        self._stalled: str | None = None  # the held control that ran into a block

    # ------------------------------------------------------------------ helpers
    @property
    def robot(self):
        return self.system.robot

    def _refuse_if_unavailable(self, device: str) -> None:
        s = self.system
        if s.latched:
            raise TeleopRefused("RUN-STOP is latched: press Reset RUN-STOP first")
        cur = s.current
        if cur is not None and device in BUSY.get(cur.name, ()):
            raise TeleopRefused(f"the system is moving the {device} ({cur.name}); wait for "
                                "it, or press Undo or RUN-STOP")

    def _send(self, **data: Any) -> None:
        self.system.command("teleop", **data)

    # ------------------------------------------------------------------ commands
    def step(self, control: str, size: str) -> None:
        """One step of ``control`` (a :data:`~.protocol.CONTROLS` name) of ``size``."""
        c = CONTROLS[control]
        self._refuse_if_unavailable(c["device"])
        self.stop_motion()
        self._stalled = None
        self.last_command = control
        dev = c["device"]
        if c["kind"] == "target":  # look at a hand
            self._look_at_point(np.asarray(self.robot.arms[c["side"]].state.world_T_tool)[:3, 3])
            return
        if c["kind"] == "posture":
            side = c["side"]
            q = ready_posture(self.robot.arms[side], self.system.home_q(side))
            self._send(device="arm", side=side, q=q)
            self._checks.append((control, "posture", q))
            return
        if dev == "base":
            self._start_base(control, size, timed=True)
            return
        self._position_step(control, size, scale=1.0)

    def hold(self, control: str, size: str) -> None:
        """Start or refresh a press-and-hold of ``control``."""
        now = self.clock()
        m = self.motion
        if m is not None and m.control == control and m.cycles is None:
            m.deadline = now + HOLD_DEADMAN_S
            m.size = size
            return
        c = CONTROLS[control]
        if c["kind"] in ("target", "posture"):  # these act once, however long held
            if self._once != control:
                self.step(control, size)
            self._once = control
            return
        if self._stalled == control:  # held into a collision or a limit: wait for release
            return
        self._once = self._stalled = None
        self._refuse_if_unavailable(c["device"])
        self.stop_motion()
        self.last_command = control
        if c["device"] == "base":
            self._start_base(control, size, timed=False)
        else:
            self.motion = _Motion(control, size, now + HOLD_DEADMAN_S)
            self._hold_cycle()

    def release(self) -> None:
        """End a hold (the pointer was lifted or left the button)."""
        self._once = self._stalled = None
        if self.motion is not None and self.motion.cycles is None:
            self.stop_motion()

    def look_at(self, u: float, v: float) -> None:
        """Point the head at image point ``(u, v)`` of the current view."""
        self._refuse_if_unavailable("head")
        self.stop_motion()
        pan, tilt = self.robot.head.state.position[:2]
        f = 0.5 / math.tan(self.fovy / 2)  # focal length in units of the image height
        dx = (u - 0.5) * self.aspect
        dy = v - 0.5
        self.last_command = "look_at"
        self._send(device="head", pan=float(pan - math.atan2(dx, f)),
                   tilt=float(tilt + math.atan2(dy, f)))

    def _look_at_point(self, point: np.ndarray) -> None:
        """Point the head at a room-frame point, as pan and tilt (the system's head
        command); the head's own aim (``pan_tilt_for``) where it has one."""
        head = self.robot.head
        aim = getattr(head, "pan_tilt_for", None)
        if aim is None:
            raise TeleopRefused("this robot's head cannot aim at a point")
        pan, tilt = aim(np.asarray(point, dtype=float))
        self._send(device="head", pan=float(pan), tilt=float(tilt))

    def drive_toward(self, u: float, v: float, size: str) -> None:
        """Drive by up to the step of ``size`` toward the floor point seen at ``(u, v)``."""
        self._refuse_if_unavailable("base")
        if self.camera_ray is None:
            raise TeleopRefused("click-to-drive needs the camera's pose, which this robot "
                                "does not give")
        origin, direction = self.camera_ray(u, v)
        if direction[2] > -1e-3:
            raise TeleopRefused("that point is above the horizon: click on the floor")
        t = -origin[2] / direction[2]
        point = np.asarray(origin) + t * np.asarray(direction)
        x, y, th = self.robot.base.state.pose
        d = np.array([point[0] - x, point[1] - y])
        c, s = math.cos(th), math.sin(th)
        local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        dist = min(float(np.linalg.norm(local)) - STOP_SHORT_M, STEP_M[size])
        if dist <= 0.005:
            raise TeleopRefused("that point is right at the robot: nothing to drive")
        self.stop_motion()
        self.last_command = "drive_toward"
        speed = DRIVE_SPEED[size]
        cycles = max(1, math.ceil(dist / (speed * self._dt())))
        v_ = local / np.linalg.norm(local) * dist / (cycles * self._dt())
        self.motion = _Motion("drive_toward", size, math.inf, cycles,
                              (float(v_[0]), float(v_[1]), 0.0))

    def stop_motion(self) -> None:
        """Stop the manual motion in progress, if any (within one control cycle)."""
        m, self.motion = self.motion, None
        if m is None:
            return
        dev = CONTROLS[m.control]["device"] if m.control in CONTROLS else "base"
        if self.system.latched:
            return  # RUN-STOP already holds everything
        if dev == "base":
            self._send(device="base", vx=0.0, vy=0.0, wz=0.0)
        elif dev == "arm":
            side = CONTROLS[m.control]["side"]
            self._send(device="arm", side=side, translation=(0.0, 0.0, 0.0))
        else:
            self._command_position(m.control, here=True)

    # ------------------------------------------------------------------ control cycle
    def tick(self) -> None:
        """Before each control cycle: continue the motion in progress, and stop a hold
        whose deadman ran out."""
        m = self.motion
        if m is None:
            return
        if self.system.latched:
            self.motion = None
            return
        if m.cycles is not None:  # a timed base step
            if m.cycles <= 0:
                self.stop_motion()
                return
            m.cycles -= 1
            self._send(device="base", vx=m.velocity[0], vy=m.velocity[1], wz=m.velocity[2])
            return
        if self.clock() > m.deadline:
            self.system.trace.log("message", text=f"hold of {m.control} stopped: no refresh "
                                  f"for {HOLD_DEADMAN_S:g} s (deadman)")
            self.stop_motion()
            return
        self._hold_cycle()

    def _hold_cycle(self) -> None:
        m = self.motion
        assert m is not None
        c = CONTROLS[m.control]
        if c["device"] == "base":
            self._send(device="base", vx=m.velocity[0], vy=m.velocity[1], wz=m.velocity[2])
        elif c["device"] == "arm":
            arm = self.robot.arms[c["side"]]
            if arm.state.motion != Motion.MOVING and not self._pending(m.control):
                self._position_step(m.control, m.size, scale=1.0)
        else:
            self._command_position(m.control, lead=True)

    # ------------------------------------------------------------------ devices
    def _dt(self) -> float:
        from taskcentric.bedside.sim.world import DT

        return DT

    def _start_base(self, control: str, size: str, *, timed: bool) -> None:
        c = CONTROLS[control]
        if c["kind"] == "rotate":
            speed = TURN_SPEED[size]
            total = STEP_RAD[size]
            vel = (0.0, 0.0, c["sign"] * speed)
        else:
            speed = DRIVE_SPEED[size]
            total = STEP_M[size]
            vx = c["sign"] * speed if c["axis"] == "x" else 0.0
            vy = c["sign"] * speed if c["axis"] == "y" else 0.0
            vel = (vx, vy, 0.0)
        if timed:
            cycles = max(1, math.ceil(total / (speed * self._dt()) - 1e-9))
            f = total / (cycles * self._dt() * speed)
            vel = tuple(v * f for v in vel)
            self.motion = _Motion(control, size, math.inf, cycles, vel)
        else:
            self.motion = _Motion(control, size, self.clock() + HOLD_DEADMAN_S, None, vel)
            self._hold_cycle()
        self._checks.append((control, "base", None))

    def _position_step(self, control: str, size: str, scale: float) -> None:
        c = CONTROLS[control]
        dev = c["device"]
        step = (STEP_RAD if c["kind"] == "rotate" else STEP_M)[size] * c["sign"] * scale
        if dev == "arm":
            side = c["side"]
            arm = self.robot.arms[side]
            if c["kind"] == "rotate":
                rot = [0.0, 0.0, 0.0]
                rot["xyz".index(c["axis"])] = step
                self._send(device="arm", side=side, translation=(0.0, 0.0, 0.0),
                           rotation=tuple(rot))
            else:
                t_base = np.zeros(3)
                t_base["xyz".index(c["axis"])] = step
                th = self.robot.base.state.pose[2]
                R_wb = np.array([[math.cos(th), -math.sin(th), 0.0],
                                 [math.sin(th), math.cos(th), 0.0], [0.0, 0.0, 1.0]])
                R_wt = np.asarray(arm.state.world_T_tool)[:3, :3]
                t_tool = R_wt.T @ R_wb @ t_base
                self._send(device="arm", side=side,
                           translation=tuple(float(v) for v in t_tool),
                           rotation=(0.0, 0.0, 0.0))
            self._checks.append((control, "arm", None))
            return
        self._command_position(control, delta=step)

    def _current(self, control: str) -> float:
        c = CONTROLS[control]
        dev = c["device"]
        if dev == "head":
            pan, tilt = self.robot.head.state.position[:2]
            return float(pan if c["axis"] == "pan" else tilt)
        if dev == "torso":
            return float(self.robot.torso.state.position[0])
        bed = self.system.devices.bed.state
        return float(getattr(bed, c["axis"]))

    def _command_position(self, control: str, *, delta: float = 0.0, lead: bool = False,
                          here: bool = False) -> None:
        c = CONTROLS[control]
        dev = c["device"]
        key = dev if dev in ("head", "torso") else c["axis"]
        now = self._current(control)
        target = now if here else now + (c["sign"] * HOLD_LEAD[key] if lead else delta)
        if dev == "head":
            pan, tilt = self.robot.head.state.position[:2]
            pan, tilt = (target, tilt) if c["axis"] == "pan" else (pan, target)
            self._send(device="head", pan=float(pan), tilt=float(tilt))
        elif dev == "torso":
            self._send(device="torso", height=float(target))
        else:
            self._send(device="bed", **{c["axis"]: float(target)})
        if not here:
            self._checks.append((control, dev, target))

    def _pending(self, control: str) -> bool:
        return any(ch[0] == control for ch in self._checks)

    def after_system_step(self) -> None:
        """After the system took the commands (its ``step``): which of them were refused
        (blocked, at a limit)."""
        checks, self._checks = self._checks, []
        for control, dev, requested in checks:
            c = CONTROLS[control]
            if dev == "posture":
                st = self.robot.arms[c["side"]].state
                ignored = st.motion == Motion.REACHED and float(
                    np.max(np.abs(np.subtract(st.q, requested)))) > 0.05
                self._mark(control, st.motion == Motion.BLOCKED or ignored,
                           "this system's arm command takes no posture" if ignored
                           else st.message)
            elif dev == "arm":
                st = self.robot.arms[c["side"]].state
                self._mark(control, st.motion == Motion.BLOCKED, st.message)
            elif dev == "base":
                st = self.robot.base.state
                self._mark(control, st.motion == Motion.BLOCKED, st.message)
            else:
                target = self._device_target(control)
                key = dev if dev in ("head", "torso") else c["axis"]
                clipped = target is not None and (requested - target) * c["sign"] > \
                    LIMIT_EPS[key]
                at = abs(self._current(control) - target) <= 3 * LIMIT_EPS[key] + (
                    0.02 if dev == "bed" else 0.0) if target is not None else False
                if target is None and dev == "bed":  # already inside the deadband of a limit
                    clipped = at = False
                self._mark(control, clipped and at, "at its joint limit")

    def _device_target(self, control: str) -> float | None:
        c = CONTROLS[control]
        dev = c["device"]
        if dev == "head":
            t = self.robot.head.state.target
            return None if not t else float(t[0 if c["axis"] == "pan" else 1])
        if dev == "torso":
            t = self.robot.torso.state.target
            return None if not t else float(t[0])
        t = self.system.devices.bed.state.target
        i = ("height", "head_rest", "leg_rest").index(c["axis"])
        return None if t[i] is None else float(t[i])

    def _mark(self, control: str, blocked: bool, message: str) -> None:
        dev = CONTROLS[control]["device"]
        side = CONTROLS[control]["side"]
        if blocked:
            self.blocked[control] = {"kind": blocked_kind(message), "message": message}
            if self.motion is not None and self.motion.control == control:
                if self.motion.cycles is None:
                    self._stalled = control  # its refreshes are ignored until released
                self.motion = None  # a hold into a wall ends
            return
        # the device moved: what blocked its other controls may no longer hold
        for k in [k for k in self.blocked if CONTROLS[k]["device"] == dev
                  and CONTROLS[k]["side"] == side]:
            del self.blocked[k]

    def status(self) -> dict[str, Any]:
        """What the page shows about the manual controls."""
        m = self.motion
        return {"active": None if m is None else m.control,
                "active_kind": None if m is None else ("step" if m.cycles is not None
                                                       else "hold"),
                "blocked": dict(self.blocked)}
