"""The simulated Autobed: an on-off controller with a deadband, at 10 Hz, over its joints.

Numbers and where they come from:

* deadband (2 deg head rest, 1 cm height, 4 deg leg rest): the real Autobed
  engine's ERROR_OFFSET (original_system.md §3, ``autobed_engine.py``);
* 10 Hz control loop: the same engine;
* joint limits: the bed model of the room (BedSpec ranges: height 0-0.25 m,
  head rest 0-75 deg, leg rest 0-45 deg for the built-in Autobed); the real
  engine clamps to 65 deg / 8 cm / 45 deg for Henry's bed, which the
  ``bedroom_home`` room's bounds reflect;
* actuator speeds: not in the reference. Assumed from electric homecare beds
  of the Invacare kind (a full head-rest travel in about 25-30 s, a full
  height travel in about 25 s): height 1.0 cm/s, head rest 2.5 deg/s, leg rest
  2.5 deg/s. They set the simulated time of CONFIGURE ROBOTS, nothing else;
* sensing: the height from a floor-facing laser line fit (RANSAC) and the
  head-rest angle from an accelerometer (dissertation §3.3.1); modelled as
  Gaussian noise of 2 mm and 0.5 deg on each reading (assumed).

Faults: ``bed_stuck`` makes every actuator stop moving while commanded; the
controller then reports ``STUCK`` after 2 s without progress.
"""

from __future__ import annotations

import math

from taskcentric.bedside.devices import BedState, Motion
from taskcentric.bedside.sim.world import SimWorld

DEADBAND = {"height": 0.01, "head_rest": math.radians(2.0), "leg_rest": math.radians(4.0)}
SPEED = {"height": 0.010, "head_rest": math.radians(2.5), "leg_rest": math.radians(2.5)}
NOISE = {"height": 0.002, "head_rest": math.radians(0.5), "leg_rest": math.radians(0.5)}
STUCK_AFTER_S = 2.0
DOFS = ("height", "head_rest", "leg_rest")


class SimBed:
    """The bed of a :class:`SimWorld` (its support object, e.g. ``bed``)."""

    def __init__(self, world: SimWorld, name: str | None = None) -> None:
        self.world = world
        room = world.scene.room
        self.name = name or room.support_object
        obj = room.object(self.name)
        if obj.type != "bed":
            raise ValueError(f"{self.name} is a {obj.type}, not a bed")
        self.ranges = obj.spec.joint_ranges()
        self.joint = {d: f"{self.name}/{d}" for d in DOFS}
        self.target: dict[str, float | None] = dict.fromkeys(DOFS)
        self.motion = Motion.IDLE
        self._since_progress = 0.0
        self.moving = False  # any actuator moved in the last cycle (for safety checks)
        world.add_ticker("bed", self.tick)

    # -------------------------------------------------------------- protocol
    def command(self, *, height: float | None = None, head_rest: float | None = None,
                leg_rest: float | None = None) -> None:
        for dof, v in (("height", height), ("head_rest", head_rest), ("leg_rest", leg_rest)):
            if v is None or math.isnan(v):
                continue
            lo, hi = self.ranges[dof]
            self.target[dof] = min(max(float(v), lo), hi)  # the engine clamps, as the real one
        self.motion = Motion.MOVING
        self._since_progress = 0.0

    @property
    def tolerance(self) -> dict[str, float]:
        return dict(DEADBAND)

    def stop(self) -> None:
        self.target = dict.fromkeys(DOFS)
        self.motion = Motion.STOPPED
        self.moving = False

    @property
    def state(self) -> BedState:
        rng = self.world.rng
        sensed = {d: self.true(d) + float(rng.normal(0.0, NOISE[d])) for d in DOFS}
        return BedState(sensed["height"], sensed["head_rest"], sensed["leg_rest"], self.motion,
                        tuple(self.target[d] for d in DOFS))

    # -------------------------------------------------------------- simulation
    def true(self, dof: str) -> float:
        return self.world.get(self.joint[dof])

    def tick(self, dt: float) -> None:
        self.moving = False
        if self.motion != Motion.MOVING:
            return
        active = False
        stuck = self.world.fault_active("bed_stuck")
        for dof in DOFS:
            goal = self.target[dof]
            if goal is None:
                continue
            err = goal - self.true(dof)
            if abs(err) <= DEADBAND[dof]:  # on-off control: inside the deadband, off
                self.target[dof] = None
                continue
            active = True
            if stuck:
                continue
            step = math.copysign(min(SPEED[dof] * dt, abs(err)), err)
            self.world.set(self.joint[dof], self.true(dof) + step)
            self.moving = True
        if not active:
            self.motion = Motion.REACHED
        elif stuck and not self.moving:
            self._since_progress += dt
            if self._since_progress >= STUCK_AFTER_S:
                self.motion = Motion.STUCK
                self.target = dict.fromkeys(DOFS)
