"""The simulated bedside: one MuJoCo scene, a simulated clock and the truth.

:class:`SimWorld` holds the exact scene (room, person, robot) with the person
where they really lie (``shift``), the joint values every simulated device
moves, and a control loop: :meth:`SimWorld.step` advances simulated time by
one control cycle (``DT`` = 0.1 s, the Autobed engine's 10 Hz loop) and ticks
every device. The devices (:mod:`taskcentric.bedside.sim.devices`) read and
write the joint values; :meth:`SimWorld.sync` puts them into the scene before
anything looks at it (collision checks, ray casts, rendering, the pressure mat).

The world also carries what a simulator needs and a robot does not: the
faults that are active (``faults``), a hidden obstacle box a fault can move into
the arm's path, and a random generator for sensor noise (seeded).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.models.robot import ROBOT_PREFIX
from taskcentric.models.room import load_room
from taskcentric.models.scene import Scene

FloatArray = NDArray[np.float64]
DT = 0.1  # control cycle [s] (the Autobed engine's 10 Hz loop, original_system.md §3)
OBSTACLE = "fault/obstacle"
_PARKED = (0.0, 0.0, -10.0)  # the obstacle's place when no fault uses it


@dataclass
class Truth:
    """Where the person really is: offsets from the nominal pose [m, rad]."""

    offset_x: float = 0.0
    offset_y: float = 0.0
    yaw: float = 0.0
    neck_rotation: float = 0.0
    present: bool = True


TAG_SITE = "ar_tag"  # on the bed's frame: <bed>/ar_tag
TAG_HALF = 0.075  # a 15 cm marker (original_system.md §8)
TAG_POST_M = 0.45  # height of the tag's centre above the headboard [m]


def _add_sim_bodies(spec: mujoco.MjSpec, bed: str | None) -> None:
    """The fault obstacle (parked away) and, on a bed, the AR tag above its headboard."""
    if bed is not None:
        board = spec.geom(f"{bed}/headboard")
        frame = spec.body(f"{bed}/frame")
        site = frame.add_site()
        site.name = f"{bed}/{TAG_SITE}"
        site.type = mujoco.mjtGeom.mjGEOM_BOX
        site.size = [TAG_HALF, TAG_HALF, 0.003]
        # on a post 0.45 m above the headboard, tilted 45 deg up toward the foot of the bed
        # (z = its normal): on the board itself the raised head rest hides it from a
        # robot beside the bed (measured in the bed room with the head rest at 63 deg)
        site.pos = [float(board.pos[0]) + 0.02, float(board.pos[1]),
                    float(board.pos[2]) + float(board.size[2]) + TAG_POST_M]
        c, s = np.cos(np.pi / 8), np.sin(np.pi / 8)
        site.quat = [c, 0.0, s, 0.0]
        site.rgba = [0.05, 0.05, 0.05, 1.0]
        site.group = 2
    body = spec.worldbody.add_body()
    body.name = OBSTACLE
    body.mocap = True
    body.pos = list(_PARKED)
    g = body.add_geom()
    g.name = f"{OBSTACLE}_box"
    g.type = mujoco.mjtGeom.mjGEOM_BOX
    g.size = [0.08, 0.08, 0.08]
    g.rgba = [0.9, 0.2, 0.2, 1.0]
    g.group = 1
    g.contype = 0
    g.conaffinity = 0


@dataclass
class Ticker:
    """A device's control step, called every cycle with the cycle length [s]."""

    name: str
    tick: Callable[[float], None]


@dataclass
class SimWorld:
    """The exact scene of a room, a person and a robot, over simulated time.

    Args:
        room, person, robot: names or files (as :class:`~taskcentric.models.scene.Scene`).
        truth: where the person really is.
        seed: the seed of every sensor's noise.
    """

    room: str
    person: str
    robot: str = "pr2"
    truth: Truth = field(default_factory=Truth)
    seed: int = 0

    def __post_init__(self) -> None:
        room = load_room(self.room)
        bed = room.support_object if room.person_support == "bed" else None
        self.scene = Scene(room, self.person, self.robot, variant="exact",
                           extend=lambda spec: _add_sim_bodies(spec, bed))
        self.bed_name = bed
        self.model = self.scene.model
        self.data = self.scene.data
        self.rng = np.random.default_rng(self.seed)
        self.time = 0.0
        self.faults: dict[str, float] = {}  # fault name -> time it starts [s]
        self._tickers: list[Ticker] = []
        self._params: dict[str, float] = dict(self.scene.values)
        self._joints: dict[str, float] = {}  # extra joint values by MuJoCo joint name
        self._qadr = {self.model.joint(j).name: int(self.model.jnt_qposadr[j])
                      for j in range(self.model.njnt)}
        self._obstacle = self.model.body(OBSTACLE).mocapid[0]
        self._dirty = True
        self.sync()

    # ------------------------------------------------------------------ values
    def get(self, name: str) -> float:
        """A value: a scene parameter (``base_x``, ``torso``, ``bed/height``) or a joint
        by its MuJoCo name (``robot/l_shoulder_pan_joint``, ``bed/leg_rest``)."""
        if name in self._joints:
            return self._joints[name]
        if name in self._params:
            return self._params[name]
        return float(self.data.qpos[self._qadr[name]])

    def set(self, name: str, value: float) -> None:
        """Set a value (as :meth:`get`); the scene follows at the next :meth:`sync`."""
        value = float(value)
        if name in self._params and name not in self._fixed_params():
            self._params[name] = value
        elif name in self._qadr:
            self._joints[name] = value
        else:
            raise KeyError(name)
        self._dirty = True

    def _fixed_params(self) -> set[str]:
        return {n for n, p in self.scene.parameters.items() if p.role == "fixed"}

    def arm_q(self, side: str) -> FloatArray:
        names = [f"{ROBOT_PREFIX}{j.name}" for j in self.scene.robot.arm(side).joints]
        return np.array([self.get(n) for n in names])

    def set_arm_q(self, side: str, q: FloatArray) -> None:
        for j, v in zip(self.scene.robot.arm(side).joints, q):
            self.set(f"{ROBOT_PREFIX}{j.name}", float(v))

    def move_obstacle(self, position: tuple[float, float, float] | None) -> None:
        """Put the fault obstacle at ``position`` (world) or park it away (``None``)."""
        self.data.mocap_pos[self._obstacle] = _PARKED if position is None else position
        self._dirty = True

    # ------------------------------------------------------------------ scene
    def sync(self) -> None:
        """Put every value into the scene and run kinematics (cheap when nothing moved)."""
        if not self._dirty:
            return
        t = self.truth
        person = {"person/offset_x": t.offset_x, "person/offset_y": t.offset_y,
                  "person/yaw": t.yaw, "person/neck_rotation": t.neck_rotation}
        values = {k: v for k, v in self._params.items() if k not in self._fixed_params()}
        values.update({k: v for k, v in person.items() if k in self.scene.parameters})
        mocap = self.data.mocap_pos.copy()
        self.scene.configure(values)
        qpos = self.data.qpos
        for name, v in self._joints.items():
            qpos[self._qadr[name]] = v
        if not t.present:  # the person left the bed: park the body far below the floor
            root = [n for n in self._qadr if n.startswith("person/") and "root" in n]
            for n in root:
                if n.endswith("z") or n.endswith("_z"):
                    qpos[self._qadr[n]] = -20.0
        self.data.mocap_pos[:] = mocap
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)  # camera poses (the head camera)
        self._dirty = False

    # ------------------------------------------------------------------ time
    def add_ticker(self, name: str, tick: Callable[[float], None]) -> None:
        """Call ``tick(dt)`` every control cycle (devices register here)."""
        self._tickers.append(Ticker(name, tick))

    def step(self, dt: float = DT) -> None:
        """One control cycle: every device ticks, then simulated time advances."""
        for t in self._tickers:
            t.tick(dt)
        self.time += dt

    def fault_active(self, name: str) -> bool:
        """Whether fault ``name`` is injected and its start time has come."""
        return name in self.faults and self.time >= self.faults[name]
