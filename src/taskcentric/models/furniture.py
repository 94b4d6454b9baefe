"""Furniture builders: the Autobed, the wall, the wheelchair, tables and a laptop.

Every builder adds one piece of furniture to an :class:`mujoco.MjSpec` under a
parent body and names everything it creates (bodies, joints, geoms, sites) with
its own prefix (``bed/``, ``wall/``, ``wheelchair/``, ``nightstand/``,
``overbed_table/``, ``laptop/``). Each returns its root body, named
``<prefix>base``.

Geometry conventions:

* Collision geometry is boxes, cylinders and capsules in ``group=1`` with
  ``contype=0, conaffinity=0``; the scene sets the collision bits later.
  Visual-only things (vision rays) are in ``group=2``; the collision copy of the
  vision rays is in :data:`RAY_COLLISION_GROUP`, which the scene may switch on.
* ``inflate_m`` grows every collision geom by that margin on every side (box
  half-sizes, radii and cylinder half-lengths). The optimization models use
  0.03 m (the "expanded" models of the original system, §2.1 of
  original_system.md); evaluation uses 0, the exact geometry.
* Positions are in the furniture's own frame unless they say ``world``. With the
  default :class:`Placement` the bed frame is the world frame: origin on the
  floor at the head end, x toward the feet, y to the left of a supine person,
  z up.

The numbers come from §3 of original_system.md (simulated Autobed URDF and the
wheelchair mesh) and the DART box wheelchair of §2.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from taskcentric.errors import InvalidInputError

FloatArray = NDArray[np.float64]

COLLISION_GROUP = 1
VISUAL_GROUP = 2
RAY_COLLISION_GROUP = 3
"""Geom group of the collision copy of the vision rays (off unless the scene enables it)."""

_BOX = mujoco.mjtGeom.mjGEOM_BOX
_CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
_CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE

_WOOD = (0.62, 0.45, 0.30, 1.0)
_FRAME = (0.55, 0.57, 0.60, 1.0)
_MATTRESS = (0.85, 0.88, 0.95, 1.0)
_WALL = (0.92, 0.90, 0.85, 1.0)
_DARK = (0.15, 0.15, 0.17, 1.0)
_RAY = (1.0, 0.85, 0.1, 0.5)


# ---------------------------------------------------------------------------
# placement and geom helpers


@dataclass(frozen=True)
class Placement:
    """Where a piece of furniture stands: ``x, y, z`` [m] in the parent frame, ``yaw`` [rad]."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    yaw: float = 0.0

    def quat_wxyz(self) -> list[float]:
        """MuJoCo body quaternion (w, x, y, z) of the yaw rotation."""
        return [math.cos(self.yaw / 2), 0.0, 0.0, math.sin(self.yaw / 2)]

    def apply(self, local: ArrayLike) -> FloatArray:
        """Map points ``(..., 3)`` from the furniture frame into the parent frame."""
        p = np.asarray(local, dtype=float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return p @ R.T + np.array([self.x, self.y, self.z])


def _quat_y(angle: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about y."""
    return [math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0]


_QUAT_Z_TO_Y = [math.cos(-math.pi / 4), math.sin(-math.pi / 4), 0.0, 0.0]


def _range(body: mujoco.MjsBody, lo_rad: float, hi_rad: float) -> list[float]:
    """A hinge range in the unit the spec's compiler expects (MjSpec defaults to degrees)."""
    if body.compiler.degree:
        return [math.degrees(lo_rad), math.degrees(hi_rad)]
    return [lo_rad, hi_rad]


def _box(
    body: mujoco.MjsBody,
    name: str,
    lo: ArrayLike,
    hi: ArrayLike,
    inflate_m: float,
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsGeom:
    """An axis-aligned collision box between corners ``lo`` and ``hi`` [m] of ``body``."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return _oriented_box(body, name, (lo + hi) / 2, (hi - lo) / 2, None, inflate_m, rgba)


def _oriented_box(
    body: mujoco.MjsBody,
    name: str,
    center: ArrayLike,
    half: ArrayLike,
    quat_wxyz: list[float] | None,
    inflate_m: float,
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsGeom:
    g = body.add_geom(
        name=name,
        type=_BOX,
        size=[float(h) + inflate_m for h in half],
        pos=[float(c) for c in center],
        group=COLLISION_GROUP,
        contype=0,
        conaffinity=0,
        rgba=list(rgba),
    )
    if quat_wxyz is not None:
        g.quat = quat_wxyz
    return g


def _cylinder(
    body: mujoco.MjsBody,
    name: str,
    center: ArrayLike,
    radius: float,
    half_length: float,
    quat_wxyz: list[float] | None,
    inflate_m: float,
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsGeom:
    g = body.add_geom(
        name=name,
        type=_CYLINDER,
        size=[radius + inflate_m, half_length + inflate_m, 0.0],
        pos=[float(c) for c in center],
        group=COLLISION_GROUP,
        contype=0,
        conaffinity=0,
        rgba=list(rgba),
    )
    if quat_wxyz is not None:
        g.quat = quat_wxyz
    return g


def _check_inflate(inflate_m: float) -> None:
    if not (math.isfinite(inflate_m) and inflate_m >= 0.0):
        raise InvalidInputError("inflate_m", inflate_m, "a finite margin >= 0 [m]")


def spec_fields(spec_type: type) -> list[str]:
    """Names of the fields of a furniture spec dataclass (what a room file may override)."""
    return [f.name for f in fields(spec_type)]


# ---------------------------------------------------------------------------
# Autobed


@dataclass(frozen=True)
class BedSpec:
    """The simulated Autobed (original_system.md §3). Lengths [m] in the bed frame.

    The mattress is flat at ``mattress_top_z`` when the bed is at its lowest height.
    The head-rest and leg-rest hinge lines are modelled at mattress-surface level,
    so the mattress top faces meet on the hinge lines at every angle.
    """

    base_x_min: float = -0.06
    base_x_max: float = 2.20
    base_width: float = 0.983
    base_height: float = 0.43
    frame_x_min: float = -0.03
    frame_x_max: float = 2.171
    frame_width: float = 0.943
    frame_z_min: float = 0.08
    platform_top_z: float = 0.43
    board_top_z: float = 0.67
    board_thickness: float = 0.03
    mattress_top_z: float = 0.58
    mattress_width: float = 0.875
    head_rest_hinge_x: float = 0.755
    head_rest_length: float = 0.68
    leg_rest_hinge_x: float = 1.075
    leg_rest_upper_length: float = 0.37
    leg_rest_lower_length: float = 0.65
    height_range: tuple[float, float] = (0.0, 0.25)
    head_rest_range_deg: tuple[float, float] = (0.0, 75.0)
    leg_rest_range_deg: tuple[float, float] = (0.0, 45.0)

    def joint_ranges(self) -> dict[str, tuple[float, float]]:
        """Range of each joint (without prefix) [m or rad]."""
        return {
            "height": tuple(self.height_range),
            "head_rest": tuple(math.radians(v) for v in self.head_rest_range_deg),
            "leg_rest": tuple(math.radians(v) for v in self.leg_rest_range_deg),
        }


@dataclass(frozen=True)
class BedSupport:
    """Where a person lies on the bed, for the person model (world values).

    Attributes:
        hinge_x: world x of the head-rest hinge line, at mattress-surface level [m].
        hinge_z: world z of that line [m].
        surface_z: world z of the flat mattress surface [m] (equals ``hinge_z``).
        head_rest: head-rest angle [rad]; the head-rest surface is the plane through
            the hinge line rising toward -x at this angle from horizontal.
        hinge_y: world y of the bed's centre line [m].
        yaw: yaw of the bed frame in the world [rad].
    """

    hinge_x: float
    hinge_z: float
    surface_z: float
    head_rest: float
    hinge_y: float = 0.0
    yaw: float = 0.0


def bed_support(
    spec: BedSpec, height: float, head_rest: float, placement: Placement = Placement()
) -> BedSupport:
    """The support surface of the bed at ``height`` [m] and ``head_rest`` [rad]."""
    ranges = spec.joint_ranges()
    for name, value in (("height", height), ("head_rest", head_rest)):
        lo, hi = ranges[name]
        if not (lo - 1e-9 <= value <= hi + 1e-9):
            raise InvalidInputError(f"bed/{name}", value, f"a value in [{lo:g}, {hi:g}]")
    z = spec.mattress_top_z + height
    hinge = placement.apply([spec.head_rest_hinge_x, 0.0, z])
    return BedSupport(
        hinge_x=float(hinge[0]),
        hinge_z=float(hinge[2]),
        surface_z=float(hinge[2]),
        head_rest=float(head_rest),
        hinge_y=float(hinge[1]),
        yaw=placement.yaw,
    )


def add_bed(
    parent: mujoco.MjsBody,
    spec: BedSpec = BedSpec(),
    *,
    placement: Placement = Placement(),
    inflate_m: float = 0.0,
    prefix: str = "bed/",
) -> mujoco.MjsBody:
    """Add the Autobed under ``parent``.

    Bodies: ``base`` (static), ``frame`` (slide joint ``height``, z), ``head_rest``
    (hinge ``head_rest``, axis +y; positive raises the head side, x < hinge) and
    ``leg_rest`` (hinge ``leg_rest``, axis -y; positive raises the knee; the leg
    rest tilts as one piece, it is not actuated in TOC). Sites ``head_rest_hinge``
    and ``mattress_top`` (top centre of the flat mattress section).
    """
    _check_inflate(inflate_m)
    s = spec
    base = parent.add_body(name=f"{prefix}base", pos=[placement.x, placement.y, placement.z])
    base.quat = placement.quat_wxyz()
    hb = s.base_width / 2
    _box(
        base,
        f"{prefix}base",
        [s.base_x_min, -hb, 0.0],
        [s.base_x_max, hb, s.base_height],
        inflate_m,
        _FRAME,
    )

    frame = base.add_body(name=f"{prefix}frame")
    frame.add_joint(
        name=f"{prefix}height",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0.0, 0.0, 1.0],
        range=list(s.height_range),
    )
    hf = s.frame_width / 2
    _box(
        frame,
        f"{prefix}frame",
        [s.frame_x_min, -hf, s.frame_z_min],
        [s.frame_x_max, hf, s.platform_top_z],
        inflate_m,
        _FRAME,
    )
    _box(
        frame,
        f"{prefix}headboard",
        [s.frame_x_min, -hf, s.platform_top_z],
        [s.frame_x_min + s.board_thickness, hf, s.board_top_z],
        inflate_m,
        _WOOD,
    )
    _box(
        frame,
        f"{prefix}footboard",
        [s.frame_x_max - s.board_thickness, -hf, s.platform_top_z],
        [s.frame_x_max, hf, s.board_top_z],
        inflate_m,
        _WOOD,
    )
    hm = s.mattress_width / 2
    top, thick = s.mattress_top_z, s.mattress_top_z - s.platform_top_z
    _box(
        frame,
        f"{prefix}mattress_seat",
        [s.head_rest_hinge_x, -hm, top - thick],
        [s.leg_rest_hinge_x, hm, top],
        inflate_m,
        _MATTRESS,
    )
    frame.add_site(name=f"{prefix}head_rest_hinge", pos=[s.head_rest_hinge_x, 0.0, top])
    frame.add_site(
        name=f"{prefix}mattress_top", pos=[(s.head_rest_hinge_x + s.leg_rest_hinge_x) / 2, 0, top]
    )

    head = frame.add_body(name=f"{prefix}head_rest", pos=[s.head_rest_hinge_x, 0.0, top])
    lo, hi = s.joint_ranges()["head_rest"]
    head.add_joint(
        name=f"{prefix}head_rest",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0.0, 1.0, 0.0],
        range=_range(head, lo, hi),
    )
    _box(
        head,
        f"{prefix}head_rest_mattress",
        [-s.head_rest_length, -hm, -thick],
        [0.0, hm, 0.0],
        inflate_m,
        _MATTRESS,
    )

    leg = frame.add_body(name=f"{prefix}leg_rest", pos=[s.leg_rest_hinge_x, 0.0, top])
    lo, hi = s.joint_ranges()["leg_rest"]
    leg.add_joint(
        name=f"{prefix}leg_rest",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0.0, -1.0, 0.0],
        range=_range(leg, lo, hi),
    )
    upper = s.leg_rest_upper_length
    _box(leg, f"{prefix}leg_rest_upper", [0.0, -hm, -thick], [upper, hm, 0.0], inflate_m, _MATTRESS)
    _box(
        leg,
        f"{prefix}leg_rest_lower",
        [upper, -hm, -thick],
        [upper + s.leg_rest_lower_length, hm, 0.0],
        inflate_m,
        _MATTRESS,
    )
    return base


# ---------------------------------------------------------------------------
# wall


@dataclass(frozen=True)
class WallSpec:
    """A wall panel [m]. Its frame origin is on the floor at the centre of the face
    toward +x (toward the bed); the panel extends to -x by ``thickness``."""

    width: float = 3.0
    height: float = 2.5
    thickness: float = 0.05

    def joint_ranges(self) -> dict[str, tuple[float, float]]:
        return {}


def add_wall(
    parent: mujoco.MjsBody,
    spec: WallSpec = WallSpec(),
    *,
    placement: Placement = Placement(x=-0.09),
    inflate_m: float = 0.0,
    prefix: str = "wall/",
) -> mujoco.MjsBody:
    """Add a wall whose face is at ``placement`` (default world x = -0.09, behind the
    headboard). Geom ``panel``, site ``face`` (centre of the face)."""
    _check_inflate(inflate_m)
    body = parent.add_body(name=f"{prefix}base", pos=[placement.x, placement.y, placement.z])
    body.quat = placement.quat_wxyz()
    hw = spec.width / 2
    _box(
        body,
        f"{prefix}panel",
        [-spec.thickness, -hw, 0.0],
        [0.0, hw, spec.height],
        inflate_m,
        _WALL,
    )
    body.add_site(name=f"{prefix}face", pos=[0.0, 0.0, spec.height / 2])
    return body


# ---------------------------------------------------------------------------
# wheelchair


@dataclass(frozen=True)
class WheelchairSpec:
    """A box/cylinder wheelchair with an over-lap table [m], person facing +x.

    Fitted to the mesh envelope of the original (1.293 x 0.74 x 1.194 m,
    x -0.067..1.226, y +-0.37) and its horizontal surfaces (seat 0.45 m over
    x 0.42..0.98, tray 0.91 m up to x 0.82), with part sizes from the DART box
    model. The tray wraps the torso: a front part in front of the chest and two
    side arms where the forearms rest. The front casters swivel, so each is
    modelled by its swept volume, a vertical cylinder of radius
    ``caster_sweep_radius`` (trail plus wheel radius).
    """

    seat_z: float = 0.45
    seat_back_x: float = 0.42
    seat_front_x: float = 0.98
    seat_width: float = 0.46
    seat_frame_z_min: float = 0.15
    backrest_recline_deg: float = 15.0
    backrest_top_z: float = 1.194
    backrest_thickness: float = 0.04
    armrest_y: float = 0.255
    armrest_width: float = 0.05
    armrest_x_min: float = 0.37
    armrest_x_max: float = 0.87
    armrest_top_z: float = 0.83
    rear_wheel_radius: float = 0.305
    rear_wheel_width: float = 0.06
    rear_wheel_x: float = 0.238
    rear_wheel_y: float = 0.30
    caster_x: float = 0.93
    caster_y: float = 0.22
    caster_sweep_radius: float = 0.10
    caster_height: float = 0.20
    footrest_x_min: float = 1.00
    footrest_x_max: float = 1.226
    footrest_z: float = 0.10
    footrest_thickness: float = 0.04
    footrest_width: float = 0.44
    table_z: float = 0.91
    table_thickness: float = 0.02
    table_x_min: float = 0.30
    table_cutout_x: float = 0.58
    table_x_max: float = 0.82
    table_half_width: float = 0.34
    table_cutout_half_width: float = 0.22

    def joint_ranges(self) -> dict[str, tuple[float, float]]:
        return {}


@dataclass(frozen=True)
class WheelchairSupport:
    """Where a person sits in the wheelchair, for the person model (world values).

    Attributes:
        seat_z: world z of the seat top [m].
        seat_back_x: world x of the line where seat top meets the backrest front [m].
        seat_y: world y of the seat centre line [m].
        table_z: world z of the over-lap table top [m].
        backrest_recline: backrest tilt back from vertical [rad].
        yaw: yaw of the wheelchair in the world [rad] (0: person faces +x).
    """

    seat_z: float
    seat_back_x: float
    seat_y: float
    table_z: float
    backrest_recline: float = 0.0
    yaw: float = 0.0


def wheelchair_support(
    spec: WheelchairSpec, placement: Placement = Placement()
) -> WheelchairSupport:
    """The seat and table of the wheelchair placed at ``placement``."""
    p = placement.apply([spec.seat_back_x, 0.0, spec.seat_z])
    return WheelchairSupport(
        seat_z=float(p[2]),
        seat_back_x=float(p[0]),
        seat_y=float(p[1]),
        table_z=placement.z + spec.table_z,
        backrest_recline=math.radians(spec.backrest_recline_deg),
        yaw=placement.yaw,
    )


def add_wheelchair(
    parent: mujoco.MjsBody,
    spec: WheelchairSpec = WheelchairSpec(),
    *,
    placement: Placement = Placement(),
    inflate_m: float = 0.0,
    prefix: str = "wheelchair/",
) -> mujoco.MjsBody:
    """Add the wheelchair (static, no joints) under ``parent``.

    Geoms: ``seat``, ``seat_frame``, ``backrest``, ``armrest_{left,right}``,
    ``rear_wheel_{left,right}``, ``caster_{left,right}``, ``footrest``,
    ``table_front``, ``table_{left,right}``. Sites ``seat_back`` and ``table_top``.
    """
    _check_inflate(inflate_m)
    s = spec
    body = parent.add_body(name=f"{prefix}base", pos=[placement.x, placement.y, placement.z])
    body.quat = placement.quat_wxyz()
    hs = s.seat_width / 2
    _box(
        body,
        f"{prefix}seat",
        [s.seat_back_x, -hs, s.seat_z - 0.02],
        [s.seat_front_x, hs, s.seat_z],
        inflate_m,
        _DARK,
    )
    _box(
        body,
        f"{prefix}seat_frame",
        [s.seat_back_x, -hs, s.seat_frame_z_min],
        [s.seat_front_x, hs, s.seat_z - 0.02],
        inflate_m,
        _FRAME,
    )

    # Backrest: front face through the seat-back line, reclined back by r.
    r = math.radians(s.backrest_recline_deg)
    up = np.array([-math.sin(r), 0.0, math.cos(r)])
    front = np.array([math.cos(r), 0.0, math.sin(r)])
    length = (s.backrest_top_z - s.seat_z) / math.cos(r)
    center = (
        np.array([s.seat_back_x, 0.0, s.seat_z])
        + up * length / 2
        - front * (s.backrest_thickness / 2)
    )
    _oriented_box(
        body,
        f"{prefix}backrest",
        center,
        [s.backrest_thickness / 2, hs, length / 2],
        _quat_y(-r),
        inflate_m,
        _DARK,
    )

    for side, sign in (("left", 1.0), ("right", -1.0)):
        y = sign * s.armrest_y
        _box(
            body,
            f"{prefix}armrest_{side}",
            [s.armrest_x_min, y - s.armrest_width / 2, s.seat_z],
            [s.armrest_x_max, y + s.armrest_width / 2, s.armrest_top_z],
            inflate_m,
            _DARK,
        )
        _cylinder(
            body,
            f"{prefix}rear_wheel_{side}",
            [s.rear_wheel_x, sign * s.rear_wheel_y, s.rear_wheel_radius],
            s.rear_wheel_radius,
            s.rear_wheel_width / 2,
            _QUAT_Z_TO_Y,
            inflate_m,
            _FRAME,
        )
        _cylinder(
            body,
            f"{prefix}caster_{side}",
            [s.caster_x, sign * s.caster_y, s.caster_height / 2],
            s.caster_sweep_radius,
            s.caster_height / 2,
            None,
            inflate_m,
            _FRAME,
        )
        # the tray's side arm, beside the torso, under the forearm
        y_in, y_out = sorted((sign * s.table_cutout_half_width, sign * s.table_half_width))
        _box(
            body,
            f"{prefix}table_{side}",
            [s.table_x_min, y_in, s.table_z - s.table_thickness],
            [s.table_cutout_x, y_out, s.table_z],
            inflate_m,
            _WOOD,
        )
    hfr = s.footrest_width / 2
    _box(
        body,
        f"{prefix}footrest",
        [s.footrest_x_min, -hfr, s.footrest_z - s.footrest_thickness],
        [s.footrest_x_max, hfr, s.footrest_z],
        inflate_m,
        _FRAME,
    )
    # hangers joining the footrest to the seat front
    _box(
        body,
        f"{prefix}hangers",
        [s.seat_front_x - 0.03, -hfr, s.footrest_z],
        [s.footrest_x_min + 0.03, hfr, s.seat_frame_z_min],
        inflate_m,
        _FRAME,
    )
    ht = s.table_half_width
    _box(
        body,
        f"{prefix}table_front",
        [s.table_cutout_x, -ht, s.table_z - s.table_thickness],
        [s.table_x_max, ht, s.table_z],
        inflate_m,
        _WOOD,
    )
    body.add_site(name=f"{prefix}seat_back", pos=[s.seat_back_x, 0.0, s.seat_z])
    body.add_site(
        name=f"{prefix}table_top", pos=[(s.table_cutout_x + s.table_x_max) / 2, 0.0, s.table_z]
    )
    return body


# ---------------------------------------------------------------------------
# nightstand, overbed table, laptop


@dataclass(frozen=True)
class NightstandSpec:
    """A box nightstand [m]; frame origin on the floor under its centre."""

    depth: float = 0.45
    width: float = 0.45
    height: float = 0.60

    def joint_ranges(self) -> dict[str, tuple[float, float]]:
        return {}


def add_nightstand(
    parent: mujoco.MjsBody,
    spec: NightstandSpec = NightstandSpec(),
    *,
    placement: Placement = Placement(),
    inflate_m: float = 0.0,
    prefix: str = "nightstand/",
) -> mujoco.MjsBody:
    """Add a nightstand: geom ``body``; body ``top`` with its frame at the top centre."""
    _check_inflate(inflate_m)
    body = parent.add_body(name=f"{prefix}base", pos=[placement.x, placement.y, placement.z])
    body.quat = placement.quat_wxyz()
    hd, hw = spec.depth / 2, spec.width / 2
    _box(body, f"{prefix}body", [-hd, -hw, 0.0], [hd, hw, spec.height], inflate_m, _WOOD)
    body.add_body(name=f"{prefix}top", pos=[0.0, 0.0, spec.height])
    return body


@dataclass(frozen=True)
class OverbedTableSpec:
    """An overbed table [m]: a top cantilevered from one column on a floor foot.

    Frame origin on the floor under the centre of the top; the top spans
    ``top_depth`` along x and ``top_length`` along y; the column stands at
    ``column_y``.
    """

    top_height: float = 0.95
    top_depth: float = 0.40
    top_length: float = 0.90
    top_thickness: float = 0.025
    column_y: float = -0.62
    column_size: float = 0.06
    foot_length: float = 0.60
    foot_width: float = 0.08
    foot_height: float = 0.05

    def joint_ranges(self) -> dict[str, tuple[float, float]]:
        return {}


def add_overbed_table(
    parent: mujoco.MjsBody,
    spec: OverbedTableSpec = OverbedTableSpec(),
    *,
    placement: Placement = Placement(),
    inflate_m: float = 0.0,
    prefix: str = "overbed_table/",
) -> mujoco.MjsBody:
    """Add an overbed table: geoms ``top``, ``column``, ``foot``; body ``top`` whose
    frame is at the centre of the top surface (things stand on it)."""
    _check_inflate(inflate_m)
    s = spec
    body = parent.add_body(name=f"{prefix}base", pos=[placement.x, placement.y, placement.z])
    body.quat = placement.quat_wxyz()
    hd, hl, hc = s.top_depth / 2, s.top_length / 2, s.column_size / 2
    _box(
        body,
        f"{prefix}top",
        [-hd, -hl, s.top_height - s.top_thickness],
        [hd, hl, s.top_height],
        inflate_m,
        _WOOD,
    )
    _box(
        body,
        f"{prefix}column",
        [-hc, s.column_y - hc, s.foot_height],
        [hc, s.column_y + hc, s.top_height - s.top_thickness],
        inflate_m,
        _FRAME,
    )
    hf = s.foot_width / 2
    _box(
        body,
        f"{prefix}foot",
        [-s.foot_length / 2, s.column_y - hf, 0.0],
        [s.foot_length / 2, s.column_y + hf, s.foot_height],
        inflate_m,
        _FRAME,
    )
    body.add_body(name=f"{prefix}top", pos=[0.0, 0.0, s.top_height])
    return body


@dataclass(frozen=True)
class LaptopSpec:
    """An open laptop [m]. Frame origin under the centre of its base; the user sits
    on the +x side; the screen hinges at the -x edge and leans back (toward -x) by
    ``screen_tilt_deg`` from vertical."""

    base_depth: float = 0.23
    width: float = 0.33
    base_thickness: float = 0.02
    screen_height: float = 0.22
    screen_thickness: float = 0.008
    screen_tilt_deg: float = 15.0

    def joint_ranges(self) -> dict[str, tuple[float, float]]:
        return {}


def laptop_screen_corners(spec: LaptopSpec) -> FloatArray:
    """The four corners of the screen's front face in the laptop frame, ``(4, 3)`` [m].

    Order: 0 bottom -y, 1 bottom +y, 2 top +y, 3 top -y.
    """
    t = math.radians(spec.screen_tilt_deg)
    hinge = np.array([-spec.base_depth / 2, 0.0, spec.base_thickness])
    up = np.array([-math.sin(t), 0.0, math.cos(t)]) * spec.screen_height
    hw = np.array([0.0, spec.width / 2, 0.0])
    return np.stack([hinge - hw, hinge + hw, hinge + hw + up, hinge - hw + up])


def add_laptop(
    parent: mujoco.MjsBody,
    spec: LaptopSpec = LaptopSpec(),
    *,
    placement: Placement = Placement(),
    inflate_m: float = 0.0,
    prefix: str = "laptop/",
) -> mujoco.MjsBody:
    """Add a laptop: geoms ``keyboard`` and ``screen``; sites ``screen_corner_{0..3}``
    (order of :func:`laptop_screen_corners`) on the front face of the screen."""
    _check_inflate(inflate_m)
    s = spec
    body = parent.add_body(name=f"{prefix}base", pos=[placement.x, placement.y, placement.z])
    body.quat = placement.quat_wxyz()
    hd, hw = s.base_depth / 2, s.width / 2
    _box(body, f"{prefix}keyboard", [-hd, -hw, 0.0], [hd, hw, s.base_thickness], inflate_m, _DARK)
    t = math.radians(s.screen_tilt_deg)
    screen = body.add_body(name=f"{prefix}screen", pos=[-hd, 0.0, s.base_thickness])
    screen.quat = _quat_y(-t)
    _box(
        screen,
        f"{prefix}screen",
        [-s.screen_thickness, -hw, 0.0],
        [0.0, hw, s.screen_height],
        inflate_m,
        _DARK,
    )
    for i, corner in enumerate(laptop_screen_corners(s)):
        body.add_site(name=f"{prefix}screen_corner_{i}", pos=[float(c) for c in corner])
    return body


# ---------------------------------------------------------------------------
# vision rays


def vision_rays(eye_positions: ArrayLike, corners: ArrayLike) -> FloatArray:
    """Segments from every eye to every screen corner, ``(k * n_corners, 2, 3)`` [m].

    Args:
        eye_positions: ``(k, 3)`` eye positions.
        corners: ``(n_corners, 3)`` screen corners (usually 4), same frame.

    Returns:
        ``segments[i, 0]`` is the eye and ``segments[i, 1]`` the corner, eye-major
        (all corners of eye 0 first).
    """
    eyes = np.atleast_2d(np.asarray(eye_positions, dtype=float))
    ends = np.atleast_2d(np.asarray(corners, dtype=float))
    if eyes.shape[-1] != 3 or ends.shape[-1] != 3 or eyes.ndim != 2 or ends.ndim != 2:
        raise InvalidInputError(
            "eye_positions/corners", (eyes.shape, ends.shape), "arrays of shape (k, 3) and (n, 3)"
        )
    k, n = len(eyes), len(ends)
    seg = np.empty((k, n, 2, 3))
    seg[:, :, 0] = eyes[:, None, :]
    seg[:, :, 1] = ends[None, :, :]
    return seg.reshape(k * n, 2, 3)


def segment_distances(points: ArrayLike, segments: ArrayLike) -> FloatArray:
    """Distance from each point to each segment, ``(n_points, n_segments)`` [m]."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    seg = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    a, b = seg[:, 0], seg[:, 1]
    ab = b - a
    denom = np.maximum(np.einsum("sj,sj->s", ab, ab), 1e-18)
    ap = p[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("psj,sj->ps", ap, ab) / denom, 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None, :] - closest, axis=-1)


def crosses_rays(points: ArrayLike, segments: ArrayLike, *, radius: float = 0.0) -> NDArray:
    """Whether each point ``(n, 3)`` lies within ``radius`` [m] of any ray segment, ``(n,)``."""
    d = segment_distances(points, segments)
    return np.any(d <= radius + 1e-9, axis=1)


def add_vision_rays(
    parent: mujoco.MjsBody,
    segments: ArrayLike,
    *,
    radius: float = 0.005,
    inflate_m: float = 0.0,
    prefix: str = "laptop/",
) -> list[str]:
    """Add the rays as thin capsules under ``parent`` (segments in its frame).

    Each ray ``i`` gets a visual capsule ``<prefix>ray_<i>`` (group 2) and a
    collision copy ``<prefix>ray_<i>_collision`` in :data:`RAY_COLLISION_GROUP`,
    grown by ``inflate_m``. Returns the names of the collision copies.
    """
    _check_inflate(inflate_m)
    seg = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    names = []
    for i, (a, b) in enumerate(seg):
        fromto = [float(v) for v in (*a, *b)]
        parent.add_geom(
            name=f"{prefix}ray_{i}",
            type=_CAPSULE,
            fromto=fromto,
            size=[radius, 0, 0],
            group=VISUAL_GROUP,
            contype=0,
            conaffinity=0,
            rgba=list(_RAY),
            mass=0.0,
            density=0.0,
        )
        name = f"{prefix}ray_{i}_collision"
        parent.add_geom(
            name=name,
            type=_CAPSULE,
            fromto=fromto,
            size=[radius + inflate_m, 0, 0],
            group=RAY_COLLISION_GROUP,
            contype=0,
            conaffinity=0,
            rgba=list(_RAY),
            mass=0.0,
            density=0.0,
        )
        names.append(name)
    return names
