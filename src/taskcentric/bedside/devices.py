"""The devices of the bedside system, as protocols a real robot could implement.

The system (planner, executor, web interface) talks to the hardware only
through these: a robotic bed with its pressure mat, and a mobile manipulator
with a base, a torso, arms, a pan-tilt head with a camera, and an AR-tag
detector. :mod:`taskcentric.bedside.sim` implements them on the MuJoCo scene
over simulated time; a ROS bridge would implement them on a real PR2 and
Autobed.

Conventions: lengths [m], angles [rad], times [s]. Poses of the base are
``(x, y, theta)`` in the room frame (the bed's frame: x along the bed from the
head end, y to the person's left, z up). Every command returns at once; the
motion happens over the following control cycles, and its progress is read
from the device's ``state``. ``stop()`` halts a motion within one control
cycle; a device that cannot move (blocked, at a limit, stuck) says so in its
state instead of raising.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class Motion(StrEnum):
    """What a device's motion is doing."""

    IDLE = "idle"  # nothing commanded, or the last command was stopped
    MOVING = "moving"
    REACHED = "reached"  # the last command's target is reached (within tolerance)
    BLOCKED = "blocked"  # a collision or a joint limit stops it
    STUCK = "stuck"  # commanded, but the actuator does not move (a fault)
    TIMEOUT = "timeout"  # gave up after the command's time limit
    STOPPED = "stopped"  # halted by stop() or RUN-STOP


# ---------------------------------------------------------------------------- bed


@dataclass(frozen=True)
class BedState:
    """The bed's sensed configuration and what its controller is doing.

    ``height`` [m] above its lowest, ``head_rest`` and ``leg_rest`` [rad];
    ``target`` the commanded values (``None`` where a DoF is not commanded).
    """

    height: float
    head_rest: float
    leg_rest: float
    motion: Motion
    target: tuple[float | None, float | None, float | None] = (None, None, None)


@runtime_checkable
class Bed(Protocol):
    """A robotic bed (Autobed): height, head rest and leg rest."""

    def command(self, *, height: float | None = None, head_rest: float | None = None,
                leg_rest: float | None = None) -> None:
        """Move toward these values; ``None`` keeps a DoF where it is."""

    def stop(self) -> None:
        """Stop every actuator now."""

    @property
    def state(self) -> BedState:
        """The sensed configuration (with sensor noise) and the controller's motion."""

    @property
    def tolerance(self) -> Mapping[str, float]:
        """How far from a target the controller stops: ``height`` [m], ``head_rest``
        and ``leg_rest`` [rad] (the Autobed's deadband: 1 cm, 2 deg, 4 deg)."""


# ---------------------------------------------------------------------------- mat


@dataclass(frozen=True)
class PressureImage:
    """One reading of the pressure mat.

    ``taxels`` ``(rows, cols)`` [kPa]: row 0 at the head end of the mat, column 0
    at the person's right (-y); ``time`` [s]; ``pitch`` the taxel spacing [m];
    ``origin`` the bed-frame ``(x, y)`` [m] of the centre of taxel (0, 0).
    """

    taxels: FloatArray
    time: float
    pitch: float
    origin: tuple[float, float]

    @property
    def total_force(self) -> float:
        """Summed load [N]."""
        return float(self.taxels.sum() * 1e3 * self.pitch**2)


@runtime_checkable
class PressureMat(Protocol):
    """A pressure-sensing mat on the mattress."""

    def read(self) -> PressureImage | None:
        """The latest image, or ``None`` when the mat sends nothing (unplugged)."""

    def occupied(self) -> bool | None:
        """Whether someone lies on the bed (summed load over a threshold); ``None``
        when the mat sends nothing."""


# ---------------------------------------------------------------------------- robot


@dataclass(frozen=True)
class BaseState:
    """The base's pose estimate ``(x, y, theta)`` in the room frame and its motion."""

    pose: tuple[float, float, float]
    motion: Motion
    goal: tuple[float, float, float] | None = None
    message: str = ""


@runtime_checkable
class Base(Protocol):
    """An omnidirectional mobile base."""

    def drive_to(self, goal: tuple[float, float, float], *, servo_on_tag: bool = True,
                 timeout_s: float = 120.0) -> None:
        """Drive a collision-free path to ``goal`` (room frame), ending with a servo
        on the bed's AR tag when ``servo_on_tag``."""

    def velocity(self, vx: float, vy: float, wz: float) -> None:
        """Teleoperation: a velocity in the base frame [m/s, rad/s] (speed limited),
        held for one control cycle unless repeated."""

    def stop(self) -> None: ...

    @property
    def state(self) -> BaseState: ...


@dataclass(frozen=True)
class JointState:
    """A single-DoF joint (the torso) or a chain: positions and motion."""

    position: tuple[float, ...]
    motion: Motion
    target: tuple[float, ...] | None = None


@runtime_checkable
class Torso(Protocol):
    """The prismatic torso (spine)."""

    def command(self, height: float) -> None: ...

    def stop(self) -> None: ...

    @property
    def state(self) -> JointState: ...


@dataclass(frozen=True)
class ArmState:
    """An arm's joint values, its tool pose in the room frame ``(4, 4)`` and motion."""

    q: tuple[float, ...]
    world_T_tool: FloatArray
    motion: Motion
    message: str = ""


@runtime_checkable
class Arm(Protocol):
    """A 7-DoF arm with a Cartesian controller."""

    def move_to(self, world_T_goal: FloatArray, *, position_tol: float = 0.05,
                angle_tol: float = np.radians(10.0), timeout_s: float = 15.0) -> None:
        """Move the tool to a pose without collision; done within the tolerances."""

    def step(self, translation: tuple[float, float, float] = (0.0, 0.0, 0.0),
             rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Teleoperation: move the tool by a small step (tool frame translation [m],
        rotation vector [rad]); refused with BLOCKED on collision or joint limit."""

    def move_joints(self, q: tuple[float, ...], *, timeout_s: float = 15.0) -> None:
        """Move to joint values (a named posture such as tucked or home)."""

    def stop(self) -> None: ...

    @property
    def state(self) -> ArmState: ...


@dataclass(frozen=True)
class CameraImage:
    """An RGB image ``(h, w, 3)`` uint8 from the head camera, with its time."""

    pixels: NDArray[np.uint8]
    time: float
    fovy_deg: float


@runtime_checkable
class Head(Protocol):
    """The pan-tilt head with its camera."""

    def look_at(self, world_point: tuple[float, float, float]) -> None: ...

    def set_pan_tilt(self, pan: float, tilt: float) -> None: ...

    def track_tag(self, on: bool) -> None:
        """Keep the bed's AR tag in the middle of the view while ``on``."""

    def stop(self) -> None: ...

    @property
    def state(self) -> JointState: ...

    def capture(self, width: int = 640, height: int = 480) -> CameraImage: ...


@dataclass(frozen=True)
class TagDetection:
    """The bed's AR tag seen by the head camera: ``world_T_tag`` ``(4, 4)`` as
    estimated (with noise), its distance [m] and the time."""

    world_T_tag: FloatArray
    distance: float
    time: float


@runtime_checkable
class TagDetector(Protocol):
    """Finds the bed's AR tag in the head camera's images."""

    def detect(self) -> TagDetection | None:
        """The tag if it is in the view, within range and not occluded."""


@dataclass
class Robot:
    """The mobile manipulator's devices."""

    base: Base
    torso: Torso
    arms: dict[str, Arm]
    head: Head
    tag_detector: TagDetector


@dataclass
class Devices:
    """Everything the bedside system drives."""

    bed: Bed
    mat: PressureMat
    robot: Robot
    extra: dict[str, object] = field(default_factory=dict)
