"""The robot file schema (see :mod:`taskcentric.models.robot` and ``data/robots/pr2.yaml``).

A robot file gives the mobile base, a prismatic torso, an optional head with a
camera and one or two serial arms (``left``, ``right``), each with collision
primitives and named postures. Units: m, rad (``fovy_deg`` in degrees). Every
joint origin is a pure translation in its parent link's frame.

Beyond types and ranges (finite numbers; coordinates within 20 m; shape sizes
and radii of 1 mm to 20 m; revolute limits within one turn either way; a
camera fovy in (0, 180) deg), :class:`RobotFile` refuses what would load but
make no physical sense or that the program would choke on or mis-handle:

* soft limits outside the hard ones, soft limits on a continuous joint, or
  ``soft: null`` on a limited one; ``hard`` is required (``null`` = continuous);
* a torso axis that is not a unit vector, or a torso without limits;
* a capsule whose ends coincide; a base, torso or head link without a shape
  (its mass in the MuJoCo model comes from its shapes);
* repeated joint names, joint names that give two joints one link
  (``<name without _joint>_link``) or that taskcentric uses itself, repeated
  shape names (per arm for arm shapes);
* a shape whose ``link`` names no joint of its chain (with the closest name),
  an arm or head shape without ``link``;
* postures with a number of values other than the arm's joints; an arm
  without a ``tucked`` posture or without joints; no arm at all;
* a camera or head shapes without head joints;
* an unknown ``ik_backend``, and arms it cannot solve: every backend of
  :func:`taskcentric.kinematics.solvers.make_solver` solves the 7-DoF PR2 arm
  (closed form or ikfast, with the PR2's link lengths, axes and tool offset
  built in, sweeping shoulder pan or upper-arm roll over their limits), so
  the arms must have that geometry, with those two joints limited.

``null`` is not a way to leave a field out (only ``hard``/``soft`` take it).
Postures may lie outside the soft limits (the built-in ``up`` posture does):
they are clipped into the soft limits when used (:meth:`ArmDesc.posture`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    Field,
    Strict,
    ValidationError,
    WrapValidator,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

from taskcentric.kinematics.solvers import BACKENDS
from taskcentric.schemas.common import (
    MAX_LENGTH_M,
    FileModel,
    Name,
    Pair,
    Vec3,
    bounded,
    expected_name,
    field_path,
    vec,
)

TWO_PI = 2.0 * math.pi
MAX_ARM_JOINTS = 32
MAX_HEAD_JOINTS = 8
MAX_SHAPES = 256
MAX_POSTURES = 64
# a collision primitive's smallest extent [m]: smaller is no physical part, and a link
# whose mass comes from its shapes needs some (MuJoCo refuses massless moving bodies)
MIN_SHAPE_M = 1e-3
CAPSULE_MIN_M = 1e-6  # shorter than this, MuJoCo refuses the capsule ("fromto points too close")
AXIS_UNIT_TOL = 1e-3  # |norm - 1| of a prismatic axis
PR2_TOL = 1e-6  # [m or unit-axis component] geometry the PR2 IK backends assume
SHAPE_TYPES = ("box", "capsule", "sphere")
REST_POSTURE = "tucked"
# MuJoCo names add_robot gives itself (taskcentric.models.robot.add_robot)
RESERVED_JOINTS = ("base_x", "base_y", "base_theta", "torso")
RESERVED_BODIES = ("base_footprint", "base_link", "torso_lift_link")
BASE_LINK = "base_link"
TORSO_LINK = "torso"


def _error_at(loc: tuple[int | str, ...], value: object, expected: str) -> ValidationError:
    """A validation error at ``loc`` (relative to the model raising it), for nested checks.

    Raised from a model validator, pydantic prefixes ``loc`` with the model's own
    path, so the message names ``arms.left.collision[2].link``, not ``arms.left``.
    """
    err = PydanticCustomError("value_error", "{error}", {"error": expected})
    return ValidationError.from_exception_data(
        "RobotFile", [InitErrorDetails(type=err, loc=loc, input=value)]
    )


def _fmt(v: Iterable[float]) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


# ---------------------------------------------------------------------------- field types


def _nonzero_axis(v: list[float]) -> list[float]:
    if not math.hypot(*v) > 1e-9:
        raise ValueError("a non-zero direction [x, y, z] (it is normalized)")
    return v


Axis = Annotated[vec(3, bounded(-1e3, 1e3)), AfterValidator(_nonzero_axis)]
"""A direction ``[x, y, z]`` of non-zero norm (normalized when read)."""

Angle = bounded(-TWO_PI, TWO_PI, unit="rad")
"""An angle within one turn either way [rad]."""


def _within(lo: float, hi: float, what: str, note: str = "") -> Any:
    def check(v: list[float]) -> list[float]:
        if v[0] < lo or v[1] > hi:
            raise ValueError(f"{what} within [{lo:.4g}, {hi:.4g}]{note}")
        return v

    return AfterValidator(check)


RevoluteLimits = Annotated[
    Pair,
    _within(-TWO_PI, TWO_PI, "limits [lower, upper] [rad]", " (null for a continuous joint)"),
]
PrismaticLimits = Annotated[Pair, _within(-MAX_LENGTH_M, MAX_LENGTH_M, "limits [lower, upper] [m]")]
ShapeLength = bounded(MIN_SHAPE_M, MAX_LENGTH_M, unit="m")
FovY = Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0.0, lt=180.0)]


# ---------------------------------------------------------------------------- joints


class RevoluteJointFile(FileModel):
    """A revolute joint of an arm or the head (a hinge about ``axis``)."""

    name: Name
    """The joint's name, unique in the robot; the link it moves is named after it
    (``l_elbow_flex_joint`` moves ``l_elbow_flex_link``)."""
    origin: Vec3
    """Joint origin [x, y, z] [m] in the parent link's frame (axes parallel to the parent's)."""
    axis: Axis
    """Rotation axis [x, y, z] in the parent link's frame (normalized when read)."""
    hard: RevoluteLimits | None
    """Hard limits [lower, upper] [rad], within one turn either way; null for a continuous
    joint. Required, so that a forgotten limit is not read as a continuous joint."""
    soft: RevoluteLimits | None = None
    """Soft limits [lower, upper] [rad] within the hard ones (the IK and the search use
    these); default: the hard limits. Null only for a continuous joint."""

    @model_validator(mode="after")
    def _limits(self) -> RevoluteJointFile:
        given = "soft" in self.model_fields_set
        if self.hard is None:
            if self.soft is not None:
                raise _error_at(("soft",), self.soft,
                                "null or no soft limits (the joint is continuous: hard is null)")
        elif given and self.soft is None:
            raise _error_at(("soft",), None, f"[lower, upper] within hard {_fmt(self.hard)} "
                            "(only a continuous joint, hard: null, has soft: null)")
        _soft_within_hard(self.hard, self.soft)
        return self

    def soft_limits(self) -> list[float] | None:
        """The soft limits, defaulting to the hard ones."""
        return self.soft if "soft" in self.model_fields_set else self.hard


def _soft_within_hard(hard: list[float] | None, soft: list[float] | None) -> None:
    if hard is not None and soft is not None and (soft[0] < hard[0] or soft[1] > hard[1]):
        raise _error_at(("soft",), soft, f"[lower, upper] within hard {_fmt(hard)}")


class PrismaticJointFile(FileModel):
    """The torso lift: a prismatic joint sliding along a unit ``axis``."""

    name: Name
    """The joint's name (the PR2's is ``torso_lift_joint``)."""
    origin: Vec3
    """Origin [x, y, z] [m] of the torso link in ``base_link`` at lift 0."""
    axis: Axis
    """Unit sliding direction [x, y, z] in ``base_link`` (the lift value is a distance along it)."""
    hard: PrismaticLimits
    """Hard limits [lower, upper] [m] of the lift."""
    soft: PrismaticLimits = None  # type: ignore[assignment]
    """Soft limits [lower, upper] [m] within the hard ones; default: the hard limits."""

    @model_validator(mode="after")
    def _unit_and_limits(self) -> PrismaticJointFile:
        norm = math.hypot(*self.axis)
        if abs(norm - 1.0) > AXIS_UNIT_TOL:
            raise _error_at(("axis",), self.axis, f"a unit vector [x, y, z] (its norm is "
                            f"{norm:.4g}; the lift value is a distance along it)")
        _soft_within_hard(self.hard, self.soft)
        return self

    def soft_limits(self) -> list[float]:
        return self.hard if self.soft is None else self.soft


# ---------------------------------------------------------------------------- shapes


class _ShapeFile(FileModel):
    name: Name = None  # type: ignore[assignment]
    """The shape's name, unique in the robot (per arm for arm shapes); default
    ``<link>_<type>``."""
    link: Name = None  # type: ignore[assignment]
    """The link the shape is fixed to, named by the joint that moves it; required for arm
    and head shapes (base shapes: ``base_link``, torso shapes: ``torso``, may be left out)."""


class BoxFile(_ShapeFile):
    """A box given by its center and full extents, axes along the link's."""

    type: Literal["box"]
    """The shape type: box, capsule or sphere."""
    center: Vec3 = [0.0, 0.0, 0.0]
    """Center [x, y, z] [m] in the link frame."""
    size: vec(3, ShapeLength)
    """Full extents [x, y, z] [m], each 0.001 to 20."""


class CapsuleFile(_ShapeFile):
    """A capsule: the segment ``from`` -> ``to`` grown by ``radius``."""

    type: Literal["capsule"]
    """The shape type: box, capsule or sphere."""
    start: Vec3 = Field(alias="from")
    """One end of the axis segment [x, y, z] [m] in the link frame."""
    end: Vec3 = Field(alias="to")
    """The other end [x, y, z] [m], distinct from ``from`` (else write a sphere)."""
    radius: ShapeLength = Field(description="Radius [m], 0.001 to 20.")

    @model_validator(mode="after")
    def _ends_apart(self) -> CapsuleFile:
        if math.dist(self.start, self.end) < CAPSULE_MIN_M:
            raise _error_at(("to",), self.end, f"a point apart from 'from' {_fmt(self.start)} "
                            "(a capsule with equal ends is a sphere: write type: sphere)")
        return self


class SphereFile(_ShapeFile):
    """A sphere."""

    type: Literal["sphere"]
    """The shape type: box, capsule or sphere."""
    center: Vec3 = [0.0, 0.0, 0.0]
    """Center [x, y, z] [m] in the link frame."""
    radius: ShapeLength = Field(description="Radius [m], 0.001 to 20.")


_SHAPE_MODELS: dict[str, type[_ShapeFile]] = {
    "box": BoxFile, "capsule": CapsuleFile, "sphere": SphereFile}


def _shape_by_type(v: object, handler: Any) -> Any:
    """Validate a shape mapping with the model its ``type`` names.

    Pydantic's own discriminated union would put the tag into the error path
    (``collision[0].box.size``) and report a wrong ``type`` without the valid ones;
    the union stays in the annotation for the JSON Schema.
    """
    if not isinstance(v, dict):
        return handler(v)
    if "type" not in v:
        raise ValidationError.from_exception_data(
            "RobotFile", [InitErrorDetails(type="missing", loc=("type",), input=v)])
    kind = v["type"]
    if not isinstance(kind, str) or kind not in _SHAPE_MODELS:
        raise _error_at(("type",), kind, expected_name(kind, SHAPE_TYPES, "a shape type:"))
    model = _SHAPE_MODELS[kind]
    try:
        return model.model_validate(v)
    except ValidationError as e:
        unknown = [err for err in e.errors() if err["type"] == "extra_forbidden"]
        if not unknown:
            raise
        # name the valid fields of this shape type (the union has no single parent model)
        key = str(unknown[0]["loc"][-1])
        fields = [f.alias or n for n, f in model.model_fields.items()]
        text = expected_name(key, fields, "its fields:").replace("fields: one of:", "fields:")
        raise _error_at(tuple(unknown[0]["loc"]), unknown[0]["input"],
                        f"no field {key!r} in a {kind}; {text}") from None


ShapeFile = Annotated[
    BoxFile | CapsuleFile | SphereFile, Field(discriminator="type"), WrapValidator(_shape_by_type)
]
Shapes = Annotated[list[ShapeFile], Field(max_length=MAX_SHAPES)]


def shape_name_link(shape: BoxFile | CapsuleFile | SphereFile,
                    default_link: str) -> tuple[str, str]:
    """``(name, link)`` of a shape with the defaults filled in."""
    return (shape.name or f"{default_link}_{shape.type}", shape.link or default_link)


def _check_links(shapes: list[Any], links: list[str], what: str,
                 at: tuple[int | str, ...] = ()) -> None:
    for i, s in enumerate(shapes):
        if s.link is None and len(links) > 1:  # on a chain, a forgotten link is no default
            raise ValidationError.from_exception_data("RobotFile", [InitErrorDetails(
                type="missing", loc=(*at, "collision", i, "link"), input=None)])
        if s.link is not None and s.link not in links:
            expected = (f"{links[0]!r} ({what} {links[0]}; link may be left out)"
                        if len(links) == 1 else expected_name(s.link, links, what))
            raise _error_at((*at, "collision", i, "link"), s.link, expected)


def _needs_a_shape(shapes: list[Any], link: str, at: tuple[int | str, ...] = ()) -> None:
    if not shapes:
        raise _error_at((*at, "collision"), shapes, f"at least one shape on the {link} (its mass "
                        "in the MuJoCo model comes from its shapes)")


# ---------------------------------------------------------------------------- parts


class BaseFile(FileModel):
    """The mobile base."""

    footprint_to_base_link: Vec3 = [0.0, 0.0, 0.0]
    """Origin [x, y, z] [m] of ``base_link`` in ``base_footprint`` (the floor frame)."""
    collision: Shapes = []
    """Collision shapes in ``base_link``, at least one (they give the base its mass)."""

    @model_validator(mode="after")
    def _links(self) -> BaseFile:
        _needs_a_shape(self.collision, "base_link")
        _check_links(self.collision, [BASE_LINK], "base shapes are fixed to")
        return self


class TorsoFile(FileModel):
    """The torso: a prismatic lift from ``base_link`` to ``torso_lift_link``."""

    joint: PrismaticJointFile
    """The lift joint."""
    collision: Shapes = []
    """Collision shapes in the torso link (link ``torso``), at least one (they give it mass)."""

    @model_validator(mode="after")
    def _links(self) -> TorsoFile:
        _needs_a_shape(self.collision, "torso link")
        _check_links(self.collision, [TORSO_LINK], "torso shapes are fixed to")
        return self


class CameraFile(FileModel):
    """The head camera, in the last head link, looking along its +x with +z up."""

    position: Vec3 = [0.0, 0.0, 0.0]
    """Position [x, y, z] [m] in the last head link."""
    fovy_deg: FovY = 55.0
    """Vertical field of view [deg], in (0, 180)."""


class HeadFile(FileModel):
    """The head: a chain of revolute joints from the torso link, and its camera."""

    joints: Annotated[list[RevoluteJointFile], Field(max_length=MAX_HEAD_JOINTS)] = []
    """Head joints, from the torso link outwards (e.g. pan, tilt); none: no head."""
    camera: CameraFile = None  # type: ignore[assignment]
    """The camera in the last head link (needs head joints); default position the link
    origin, fovy 55 deg."""
    collision: Shapes = []
    """Collision shapes, each on a head link, at least one per link (they give it mass)."""

    @model_validator(mode="after")
    def _needs_joints(self) -> HeadFile:
        if not self.joints:
            if self.camera is not None:
                raise _error_at(("camera",), self.camera.model_dump(),
                                "no camera without head joints (it is mounted on the last head "
                                "link): add head.joints or remove head.camera")
            if self.collision:
                raise _error_at(("collision",), [c.name or c.type for c in self.collision],
                                "no head shapes without head joints (each is fixed to a head "
                                "link): add head.joints or move the shapes to torso.collision")
        return self


class ArmFile(FileModel):
    """One serial arm from the torso link to the tool frame."""

    joints: Annotated[list[RevoluteJointFile], Field(min_length=1, max_length=MAX_ARM_JOINTS)]
    """The arm's revolute joints from the torso link outwards."""
    tool_offset: Vec3 = [0.0, 0.0, 0.0]
    """Tool frame origin [x, y, z] [m] in the last link (translation only)."""
    collision: Shapes = []
    """Collision shapes, each on the link a joint of this arm moves."""
    postures: Annotated[
        dict[Name, list[Angle]], Field(max_length=MAX_POSTURES)
    ] = Field(description=f"Named postures: one value [rad] per joint; '{REST_POSTURE}' (the "
              "rest posture while the base is placed) is required. Values outside the soft "
              "limits are clipped into them when used.")

    @model_validator(mode="after")
    def _chain(self) -> ArmFile:
        n = len(self.joints)
        for key, values in self.postures.items():
            if len(values) != n:
                raise _error_at(("postures", key), values,
                                f"one value [rad] per arm joint ({n} numbers, got {len(values)})")
        if REST_POSTURE not in self.postures:
            raise _error_at(("postures",), sorted(self.postures),
                            f"a '{REST_POSTURE}' posture (the arm's rest posture while the base "
                            "is placed) among the postures")
        return self


class ArmsFile(FileModel):
    """The arms; at least one."""

    left: ArmFile = None  # type: ignore[assignment]
    """The left arm (shoulder at +y); leave the key out for no left arm."""
    right: ArmFile = None  # type: ignore[assignment]
    """The right arm (shoulder at -y); leave the key out for no right arm."""

    @model_validator(mode="after")
    def _one(self) -> ArmsFile:
        if self.left is None and self.right is None:
            raise _error_at((), {}, "at least one arm: left and/or right")
        return self

    def items(self) -> Iterator[tuple[str, ArmFile]]:
        for side in ("left", "right"):
            arm = getattr(self, side)
            if arm is not None:
                yield side, arm


# ---------------------------------------------------------------------------- the file


class RobotFile(FileModel):
    """A robot: a mobile base, a prismatic torso, an optional head and one or two arms.

    Units: m, rad. Every joint origin is a translation in the parent link's frame.
    """

    name: Name | None = None
    """The robot's name; default: the file name without .yaml. The name ``pr2`` also
    selects the PR2's own arm tuck as the rest posture."""
    ik_backend: Literal[BACKENDS] = "pr2_analytic"  # type: ignore[valid-type]
    """The arm IK: ``pr2_analytic`` (closed form, sweeping upper-arm roll), ``pr2_analytic_pan``
    (sweeping shoulder pan) or ``ikfast``. All three solve the PR2 arm, so the arms' geometry
    must be the PR2's."""
    base: BaseFile
    """The mobile base."""
    torso: TorsoFile
    """The torso lift."""
    head: HeadFile = HeadFile()
    """The head; default: none."""
    arms: ArmsFile
    """The arms: ``left`` and/or ``right``."""

    @model_validator(mode="after")
    def _names_and_backend(self) -> RobotFile:
        self._check_unique_joints()  # first: a repeated name also breaks the links below
        if self.head.joints:
            names = [j.name for j in self.head.joints]
            _check_links(self.head.collision, names, "a head joint:", ("head",))
            links = {shape_name_link(s, names[-1])[1] for s in self.head.collision}
            bare = [n for n in names if n not in links]
            if bare:
                _needs_a_shape([], f"link of {bare[0]}", ("head",))
        for side, arm in self.arms.items():
            _check_links(arm.collision, [j.name for j in arm.joints], "a joint of this arm:",
                         ("arms", side))
        self._check_unique_shapes()
        self._check_pr2_geometry()
        return self

    def _joints(self) -> Iterator[tuple[tuple[int | str, ...], str]]:
        """``(path, name)`` of every joint whose name reaches the MuJoCo model."""
        for i, j in enumerate(self.head.joints):
            yield ("head", "joints", i, "name"), j.name
        for side, arm in self.arms.items():
            for i, j in enumerate(arm.joints):
                yield ("arms", side, "joints", i, "name"), j.name

    def _check_unique_joints(self) -> None:
        from taskcentric.models.robot import link_body_name

        reserved = ("a name other than those taskcentric gives its own joints "
                    f"({', '.join(RESERVED_JOINTS)})")
        joints: dict[str, str] = {self.torso.joint.name: "torso.joint.name"}
        bodies: dict[str, str] = {}
        for loc, name in self._joints():
            where = field_path(loc)
            if name in RESERVED_JOINTS:
                raise _error_at(loc, name, reserved)
            if name in joints:
                raise _error_at(loc, name, f"a joint name not used elsewhere in the robot "
                                f"({joints[name]} has it too)")
            joints[name] = where
            body = link_body_name(name, prefix="")
            if body in RESERVED_BODIES:
                raise _error_at(loc, name, f"a name whose link, {body!r}, is not one of "
                                f"taskcentric's own ({', '.join(RESERVED_BODIES)})")
            if body in bodies:
                raise _error_at(loc, name, f"a name whose link, {body!r}, is not also the link "
                                f"of {bodies[body]} (a joint moves the link <name without "
                                "_joint>_link)")
            bodies[body] = where

    def _check_unique_shapes(self) -> None:
        geoms: dict[str, str] = {}
        parts = [(("base",), self.base.collision, BASE_LINK, ""),
                 (("torso",), self.torso.collision, TORSO_LINK, "")]
        if self.head.joints:
            parts.append((("head",), self.head.collision, self.head.joints[-1].name, ""))
        for side, arm in self.arms.items():
            parts.append((("arms", side), arm.collision, arm.joints[-1].name, f"{side}_"))
        for loc, shapes, default_link, prefix in parts:
            for i, s in enumerate(shapes):
                name, _ = shape_name_link(s, default_link)
                where = field_path((*loc, "collision", i, "name"))
                full = prefix + name
                if full in geoms:
                    raise _error_at((*loc, "collision", i, "name"), name,
                                    f"a shape name not used elsewhere ({geoms[full]} has it too"
                                    f"{'' if s.name else '; it is the default name'})")
                geoms[full] = where

    def _check_pr2_geometry(self) -> None:
        """The backends solve the PR2 arm: refuse an arm they would silently mis-solve."""
        from taskcentric.kinematics import pr2_analytic as pr2

        why = (f"(ik_backend {self.ik_backend!r} solves the PR2 arm, whose geometry it "
               "assumes; valid backends: " + ", ".join(BACKENDS) + ")")
        torso = self.torso.joint
        axis_t = _unit(torso.axis)
        if not _close(axis_t, (0.0, 0.0, 1.0)):
            raise _error_at(("torso", "joint", "axis"), torso.axis, f"[0, 0, 1] {why}")
        lengths = (0.0, pr2.PAN_TO_LIFT, 0.0, pr2.UPPER_ARM, 0.0, pr2.FOREARM, 0.0)
        axes = ((0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0))
        names = ("shoulder pan", "shoulder lift", "upper-arm roll", "elbow flex",
                 "forearm roll", "wrist flex", "wrist roll")
        for side, arm in self.arms.items():
            at = ("arms", side)
            if len(arm.joints) != 7:
                raise _error_at((*at, "joints"), f"<{len(arm.joints)} joints>",
                                f"7 joints ({', '.join(names)}) {why}")
            shoulder = (pr2.PAN_AXIS_X, pr2.SHOULDER_Y[side], pr2.PAN_HEIGHT)
            first = arm.joints[0].origin
            if not _close([a + b for a, b in zip(torso.origin, first)], shoulder):
                pr2_first = (0.0, pr2.SHOULDER_Y[side], 0.0)
                if _close(first, pr2_first):  # the arm is the PR2's: the torso moved
                    want = [s - f for s, f in zip(shoulder, first)]
                    raise _error_at(("torso", "joint", "origin"), torso.origin,
                                    f"{_fmt(want)}, which puts the {side} shoulder at the "
                                    f"PR2's {_fmt(shoulder)} in base_link {why}")
                want = [s - t for s, t in zip(shoulder, torso.origin)]
                raise _error_at((*at, "joints", 0, "origin"), first,
                                f"{_fmt(want)}, which puts the {side} shoulder at the PR2's "
                                f"{_fmt(shoulder)} in base_link {why}")
            for i, (j, length, axis) in enumerate(zip(arm.joints, lengths, axes)):
                if i and not _close(j.origin, (length, 0.0, 0.0)):
                    raise _error_at((*at, "joints", i, "origin"), j.origin,
                                    f"{_fmt((length, 0, 0))} ({names[i]}) {why}")
                if not _close(_unit(j.axis), axis):
                    raise _error_at((*at, "joints", i, "axis"), j.axis,
                                    f"{_fmt(axis)} ({names[i]}) {why}")
            for i in (0, 2):  # the backends sweep these joints over their soft limits
                if arm.joints[i].hard is None:
                    raise _error_at((*at, "joints", i, "hard"), None,
                                    f"[lower, upper] [rad]: the IK sweeps the {names[i]} over "
                                    f"its limits {why}")
            if not _close(arm.tool_offset, (pr2.WRIST_TO_TOOL, 0.0, 0.0)):
                raise _error_at((*at, "tool_offset"), arm.tool_offset,
                                f"{_fmt((pr2.WRIST_TO_TOOL, 0, 0))} {why}")


def _unit(v: list[float]) -> tuple[float, ...]:
    n = math.hypot(*v)
    return tuple(x / n for x in v)


def _close(a: Iterable[float], b: Iterable[float]) -> bool:
    return all(abs(x - y) <= PR2_TOL for x, y in zip(a, b, strict=True))


__all__ = [
    "ArmFile",
    "ArmsFile",
    "BaseFile",
    "BoxFile",
    "CameraFile",
    "CapsuleFile",
    "HeadFile",
    "PrismaticJointFile",
    "RevoluteJointFile",
    "RobotFile",
    "SphereFile",
    "TorsoFile",
    "shape_name_link",
]
