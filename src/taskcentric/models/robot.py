"""Robot descriptions as data, their numpy kinematics, and their MuJoCo model.

A robot file (``data/robots/pr2.yaml`` is the built-in PR2) gives the mobile
base, a prismatic torso, a head and one or more serial arms. This module reads
it into frozen dataclasses, computes batched forward kinematics and geometric
Jacobians of each arm's tool frame in ``base_link``, and adds the robot to an
``MjSpec`` with planar base joints (x, y, theta) so that one MuJoCo model holds
robot, person and furniture.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.fileio import load_yaml, read_yaml
from taskcentric.kinematics.base import Arm
from taskcentric.schemas.common import validate
from taskcentric.schemas.robot import (
    BASE_LINK,
    TORSO_LINK,
    BoxFile,
    CameraFile,
    CapsuleFile,
    PrismaticJointFile,
    RevoluteJointFile,
    RobotFile,
    SphereFile,
    shape_name_link,
)

FloatArray = NDArray[np.float64]

ROBOT_PREFIX = "robot/"
BASE_JOINTS = ("base_x", "base_y", "base_theta")


@dataclass(frozen=True)
class JointDesc:
    """One joint: ``origin`` [m] in the parent frame, unit ``axis``, limits [rad or m].

    ``hard``/``soft`` are ``None`` for a continuous joint.
    """

    name: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    hard: tuple[float, float] | None
    soft: tuple[float, float] | None
    prismatic: bool = False

    @property
    def continuous(self) -> bool:
        return self.hard is None


@dataclass(frozen=True)
class Shape:
    """A collision primitive in the frame of ``link`` (a joint name, or base/torso)."""

    name: str
    link: str
    type: str  # box | capsule | sphere
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)  # full extents of a box
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # capsule segment
    end: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0


@dataclass(frozen=True)
class ArmDesc:
    side: Arm
    joints: tuple[JointDesc, ...]
    tool_offset: tuple[float, float, float]
    collision: tuple[Shape, ...]
    postures: dict[str, tuple[float, ...]]

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def limits(self, kind: str = "soft") -> tuple[FloatArray, FloatArray]:
        """``(lower, upper)`` arrays ``(n_joints,)``; continuous joints get ``-inf, inf``."""
        lo, hi = [], []
        for j in self.joints:
            lim = j.soft if kind == "soft" else j.hard
            lo.append(-np.inf if lim is None else lim[0])
            hi.append(np.inf if lim is None else lim[1])
        return np.array(lo), np.array(hi)

    @property
    def continuous(self) -> tuple[bool, ...]:
        return tuple(j.continuous for j in self.joints)

    def posture(self, name: str) -> FloatArray:
        """A named arm posture, clipped into the soft limits."""
        if name not in self.postures:
            raise UnknownNameError("arm posture", name, self.postures)
        lo, hi = self.limits("soft")
        return np.clip(np.array(self.postures[name], dtype=float), lo, hi)


@dataclass(frozen=True)
class RobotDesc:
    name: str
    footprint_to_base_link: tuple[float, float, float]
    base_collision: tuple[Shape, ...]
    torso: JointDesc
    torso_collision: tuple[Shape, ...]
    head_joints: tuple[JointDesc, ...]
    head_collision: tuple[Shape, ...]
    camera_position: tuple[float, float, float]
    camera_fovy_deg: float
    arms: dict[str, ArmDesc]
    ik_backend: str
    source: str

    def arm(self, side: str) -> ArmDesc:
        if side not in self.arms:
            raise UnknownNameError("arm", side, self.arms)
        return self.arms[side]


# ---------------------------------------------------------------------------
# Loading


def _vec(v: list[float]) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def _joint(j: RevoluteJointFile | PrismaticJointFile, prismatic: bool = False) -> JointDesc:
    axis = np.array(j.axis, dtype=float)
    soft = j.soft_limits()
    return JointDesc(
        name=j.name,
        origin=_vec(j.origin),  # type: ignore[arg-type]
        axis=tuple(float(a) for a in axis / np.linalg.norm(axis)),  # type: ignore[arg-type]
        hard=None if j.hard is None else _vec(j.hard),  # type: ignore[arg-type]
        soft=None if soft is None else _vec(soft),  # type: ignore[arg-type]
        prismatic=prismatic,
    )


def _shape(s: BoxFile | CapsuleFile | SphereFile, default_link: str) -> Shape:
    name, link = shape_name_link(s, default_link)
    if isinstance(s, BoxFile):
        return Shape(name, link, s.type, center=_vec(s.center), size=_vec(s.size))  # type: ignore[arg-type]
    if isinstance(s, SphereFile):
        return Shape(name, link, s.type, center=_vec(s.center), radius=float(s.radius))  # type: ignore[arg-type]
    return Shape(name, link, s.type, start=_vec(s.start), end=_vec(s.end),  # type: ignore[arg-type]
                 radius=float(s.radius))


def load_robot(name_or_path: str = "pr2") -> RobotDesc:
    """Read a robot description: a built-in name (``pr2``) or a YAML file path.

    The file is checked against :class:`taskcentric.schemas.robot.RobotFile` (types,
    units and ranges, and the cross-field rules listed there); results are cached
    per name or path.

    Raises:
        UnknownNameError: an unknown built-in name (the message lists the built-ins).
        ModelFileError: a missing, unreadable or malformed (not YAML) file.
        InvalidInputError: the first invalid field, naming the file, the field path
            (``arms.left.joints[3].origin``), the value and what would be valid.
    """
    return _load_robot_cached(str(name_or_path))


def builtin_robots() -> list[str]:
    root = resources.files("taskcentric") / "data" / "robots"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


@cache
def _load_robot_cached(name_or_path: str) -> RobotDesc:
    if name_or_path.endswith((".yaml", ".yml")) or "/" in name_or_path:
        path = Path(name_or_path)
        d = read_yaml(path, kind="robot file")
    else:
        if name_or_path not in builtin_robots():
            raise UnknownNameError("robot", name_or_path, builtin_robots())
        res = resources.files("taskcentric") / "data" / "robots" / f"{name_or_path}.yaml"
        path = Path(str(res))
        d = load_yaml(res.read_text(encoding="utf-8"), str(path))
    return robot_from_file(validate(RobotFile, d, str(path)), str(path))


def robot_from_file(f: RobotFile, source: str) -> RobotDesc:
    """The :class:`RobotDesc` of a validated robot file read from ``source``."""
    arms: dict[str, ArmDesc] = {}
    for side, a in f.arms.items():
        joints = tuple(_joint(j) for j in a.joints)
        arms[side] = ArmDesc(
            side=side,  # type: ignore[arg-type]
            joints=joints,
            tool_offset=_vec(a.tool_offset),  # type: ignore[arg-type]
            collision=tuple(_shape(s, joints[-1].name) for s in a.collision),
            postures={k: _vec(v) for k, v in a.postures.items()},
        )
    head_joints = tuple(_joint(j) for j in f.head.joints)
    cam = f.head.camera or CameraFile()
    head_link = head_joints[-1].name if head_joints else TORSO_LINK
    return RobotDesc(
        name=f.name or Path(source).stem,
        footprint_to_base_link=_vec(f.base.footprint_to_base_link),  # type: ignore[arg-type]
        base_collision=tuple(_shape(s, BASE_LINK) for s in f.base.collision),
        torso=_joint(f.torso.joint, prismatic=True),
        torso_collision=tuple(_shape(s, TORSO_LINK) for s in f.torso.collision),
        head_joints=head_joints,
        head_collision=tuple(_shape(s, head_link) for s in f.head.collision),
        camera_position=_vec(cam.position),  # type: ignore[arg-type]
        camera_fovy_deg=float(cam.fovy_deg),
        arms=arms,
        ik_backend=f.ik_backend,
        source=source,
    )


# ---------------------------------------------------------------------------
# Numpy kinematics of an arm (batched)


def _axis_angle(axis: FloatArray, q: FloatArray) -> FloatArray:
    """Rotations ``(n, 3, 3)`` about a fixed unit ``axis`` by angles ``q`` ``(n,)``."""
    x, y, z = axis
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]], dtype=float)
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


class ArmKinematics:
    """Batched FK and geometric Jacobian of one arm's tool frame in ``base_link``.

    The chain is base_link -> torso joint -> arm joints -> tool offset, with the
    joint origins' rotations taken as identity (true for the PR2 and checked at
    construction: only translations are read from the description).
    """

    def __init__(self, robot: RobotDesc, side: str) -> None:
        self.robot = robot
        self.arm = robot.arm(side)
        self.side = self.arm.side
        self.n_joints = self.arm.n_joints
        self._origins = np.array([j.origin for j in self.arm.joints])
        self._axes = np.array([j.axis for j in self.arm.joints])
        self._torso_origin = np.array(robot.torso.origin)
        self._torso_axis = np.array(robot.torso.axis)
        self._tool = np.array(self.arm.tool_offset)

    def _chain(
        self, torso: float | FloatArray, q: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = q.shape[0]
        t = np.broadcast_to(np.asarray(torso, dtype=float), (n,))
        p = self._torso_origin + t[:, None] * self._torso_axis  # torso_lift_link origin
        R = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        joint_pos = np.empty((n, self.n_joints, 3))
        joint_axis = np.empty((n, self.n_joints, 3))
        for i in range(self.n_joints):
            p = p + R @ self._origins[i]
            joint_pos[:, i] = p
            joint_axis[:, i] = R @ self._axes[i]
            R = R @ _axis_angle(self._axes[i], q[:, i])
        tool = p + R @ self._tool
        return tool, R, joint_pos, joint_axis

    def link_poses(self, torso: float | FloatArray, q: FloatArray) -> FloatArray:
        """``base_T_link`` ``(n, n_joints, 4, 4)``: the frame each joint moves, batched."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = q.shape[0]
        t = np.broadcast_to(np.asarray(torso, dtype=float), (n,))
        p = self._torso_origin + t[:, None] * self._torso_axis
        R = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        out = np.zeros((n, self.n_joints, 4, 4))
        out[:, :, 3, 3] = 1.0
        for i in range(self.n_joints):
            p = p + R @ self._origins[i]
            R = R @ _axis_angle(self._axes[i], q[:, i])
            out[:, i, :3, :3] = R
            out[:, i, :3, 3] = p
        return out

    def fk(self, torso: float | FloatArray, q: FloatArray) -> FloatArray:
        """``base_T_tool`` ``(n, 4, 4)`` for joint values ``q`` ``(n, n_joints)`` [rad]."""
        tool, R, _, _ = self._chain(torso, q)
        T = np.zeros((tool.shape[0], 4, 4))
        T[:, :3, :3] = R
        T[:, :3, 3] = tool
        T[:, 3, 3] = 1.0
        return T

    def jacobian(self, torso: float | FloatArray, q: FloatArray) -> FloatArray:
        """Geometric Jacobian ``(n, 6, n_joints)`` at the tool point in ``base_link``.

        Rows 0-2 are linear velocity [m/rad], rows 3-5 angular velocity.
        """
        tool, _, jp, ja = self._chain(torso, q)
        lin = np.cross(ja, tool[:, None, :] - jp)  # (n, n_joints, 3)
        return np.concatenate([lin, ja], axis=2).transpose(0, 2, 1)

    def joint_positions(self, torso: float | FloatArray, q: FloatArray) -> FloatArray:
        """World-free joint origins ``(n, n_joints + 1, 3)`` in base_link, tool last."""
        tool, _, jp, _ = self._chain(torso, q)
        return np.concatenate([jp, tool[:, None]], axis=1)


# ---------------------------------------------------------------------------
# MuJoCo model


def _add_shape(body: mujoco.MjsBody, shape: Shape, prefix: str, rgba: tuple[float, ...]) -> None:
    g = body.add_geom()
    g.name = f"{prefix}{shape.name}"
    g.rgba = rgba
    g.group = 1
    g.contype = 0
    g.conaffinity = 0
    if shape.type == "box":
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [s / 2 for s in shape.size]
        g.pos = shape.center
    elif shape.type == "sphere":
        g.type = mujoco.mjtGeom.mjGEOM_SPHERE
        g.size = [shape.radius, 0, 0]
        g.pos = shape.center
    else:
        g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        g.fromto = [*shape.start, *shape.end]
        g.size = [shape.radius, 0, 0]


def _add_joint(body: mujoco.MjsBody, jd: JointDesc, name: str) -> None:
    j = body.add_joint()
    j.name = name
    j.type = mujoco.mjtJoint.mjJNT_SLIDE if jd.prismatic else mujoco.mjtJoint.mjJNT_HINGE
    j.axis = jd.axis
    if jd.hard is not None:
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.range = jd.hard
    else:
        j.limited = mujoco.mjtLimited.mjLIMITED_FALSE


ROBOT_RGBA = {
    "base": (0.35, 0.35, 0.4, 1.0),
    "torso": (0.8, 0.8, 0.82, 1.0),
    "head": (0.3, 0.3, 0.35, 1.0),
    "left": (0.25, 0.45, 0.85, 1.0),
    "right": (0.85, 0.45, 0.25, 1.0),
}


def add_robot(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    robot: RobotDesc,
    *,
    prefix: str = ROBOT_PREFIX,
    inflate_m: float = 0.0,
    base_inflate_m: float = 0.0,
) -> None:
    """Add the robot under ``parent`` with planar base joints and named tool sites.

    Names (with ``prefix``): joints ``base_x``, ``base_y``, ``base_theta``,
    ``torso``, the arm and head joints by their description names; bodies by
    the link they model; sites ``tool_left``/``tool_right``; camera ``head_camera``.
    Collision geoms have ``group=1`` and no collision bits: the scene sets them.
    ``inflate_m`` grows every collision shape, ``base_inflate_m`` the mobile
    base's shapes only, horizontally (safety margins of the optimization model).
    """
    if inflate_m < 0 or base_inflate_m < 0:
        raise InvalidInputError("inflate_m", (inflate_m, base_inflate_m), "margins >= 0 [m]")

    def grown(s: Shape, extra_xy: float = 0.0) -> Shape:
        if inflate_m == 0 and extra_xy == 0:
            return s
        if s.type == "box":
            grow = (inflate_m + extra_xy, inflate_m + extra_xy, inflate_m)
            size = tuple(v + 2 * e for v, e in zip(s.size, grow))
            return Shape(s.name, s.link, s.type, center=s.center, size=size)  # type: ignore[arg-type]
        return Shape(s.name, s.link, s.type, center=s.center, start=s.start, end=s.end,
                     radius=s.radius + inflate_m + extra_xy)

    fp = parent.add_body()
    fp.name = f"{prefix}base_footprint"
    for name, axis, slide in (
        ("base_x", (1, 0, 0), True),
        ("base_y", (0, 1, 0), True),
        ("base_theta", (0, 0, 1), False),
    ):
        j = fp.add_joint()
        j.name = f"{prefix}{name}"
        j.type = mujoco.mjtJoint.mjJNT_SLIDE if slide else mujoco.mjtJoint.mjJNT_HINGE
        j.axis = axis
        j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    base = fp.add_body()
    base.name = f"{prefix}base_link"
    base.pos = robot.footprint_to_base_link
    for s in robot.base_collision:
        _add_shape(base, grown(s, base_inflate_m), prefix, ROBOT_RGBA["base"])
    torso = base.add_body()
    torso.name = f"{prefix}torso_lift_link"
    torso.pos = robot.torso.origin
    _add_joint(torso, robot.torso, f"{prefix}torso")
    for s in robot.torso_collision:
        _add_shape(torso, grown(s), prefix, ROBOT_RGBA["torso"])

    parent_body = torso
    for jd in robot.head_joints:
        b = parent_body.add_body()
        b.name = link_body_name(jd.name, prefix)
        b.pos = jd.origin
        _add_joint(b, jd, f"{prefix}{jd.name}")
        for s in robot.head_collision:
            if s.link == jd.name:
                _add_shape(b, grown(s), prefix, ROBOT_RGBA["head"])
        parent_body = b
    if robot.head_joints:
        cam = parent_body.add_camera()
        cam.name = f"{prefix}head_camera"
        cam.pos = robot.camera_position
        # MuJoCo cameras look along -z with +y up; turn that to look along +x.
        cam.quat = [0.5, 0.5, -0.5, -0.5]
        cam.fovy = robot.camera_fovy_deg

    for side, arm in robot.arms.items():
        parent_body = torso
        for jd in arm.joints:
            b = parent_body.add_body()
            b.name = link_body_name(jd.name, prefix)
            b.pos = jd.origin
            # Small inertias keep the model valid for rendering/simulation later.
            b.mass = 1.0
            b.inertia = [0.01, 0.01, 0.01]
            b.explicitinertial = True
            _add_joint(b, jd, f"{prefix}{jd.name}")
            for s in arm.collision:
                if s.link == jd.name:
                    _add_shape(b, grown(s), f"{prefix}{side}_", ROBOT_RGBA[side])
            parent_body = b
        site = parent_body.add_site()
        site.name = f"{prefix}tool_{side}"
        site.pos = arm.tool_offset
        site.size = [0.01, 0, 0]
        site.group = 3


def link_body_name(joint_name: str, prefix: str = ROBOT_PREFIX) -> str:
    """The MuJoCo body a joint moves: ``l_shoulder_pan_joint`` -> ``robot/l_shoulder_pan_link``."""
    return f"{prefix}{joint_name.removesuffix('_joint')}_link"


def arm_joint_names(robot: RobotDesc, side: str, prefix: str = ROBOT_PREFIX) -> list[str]:
    return [f"{prefix}{j.name}" for j in robot.arm(side).joints]
