"""Rooms as data files: the furniture, the person's support, every DoF and its role.

Built-in rooms (``list_rooms()``) live in ``taskcentric/data/rooms/<name>.yaml``;
``load_room`` also takes a path to a user's file. Schema (angles may be given
in degrees by adding ``_deg`` to any key; everything is stored in m and rad)::

    name: bed                            # required
    description: free text               # optional
    objects:                             # required, non-empty list
      - type: bed                        # bed | wall | wheelchair | nightstand |
                                         #   overbed_table | laptop
        name: bed                        # optional, default = type; prefix of every
                                         #   body/joint/geom/site ("bed/height")
        pose: {x: 0, y: 0, z: 0, yaw_deg: 0}   # optional, default all 0
        spec: {}                         # optional overrides of the type's spec
                                         #   dataclass fields (BedSpec, ...)
        placed_on: overbed_table         # optional: stand on the top of that
                                         #   (earlier) nightstand/overbed_table;
                                         #   pose is then relative to its top
    person: {support: bed}               # required: name of a bed or wheelchair object
    parameters:                          # optional: name -> role and numbers
      bed/height:    {role: controllable, bounds: [0.0, 0.25], default: 0.0}
      bed/head_rest: {role: controllable, bounds_deg: [0, 75]}   # default: midpoint
      bed/leg_rest:  {role: fixed, value: 0}
      person/offset_x: {role: uncontrollable, sigma: 0.025, bounds: [-0.15, 0.15]}
      person/neck_rotation: {role: free, values_deg: [-45, 0, 45]}
    robot:                               # required
      bounds: {x: [0.3, 3.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0, 0.3]}
      initial: [{y: -0.85, theta_deg: 0}]   # optional; missing keys = bound midpoints
      error: {x: 0.01, y: 0.01, theta_deg: 5}   # optional Monte Carlo sigmas, default 0

Parameter names are ``<object name>/<joint>`` (the joint must exist on that
object: bed has ``height``, ``head_rest``, ``leg_rest``) or ``person/<dof>``.
Roles:

* ``fixed``: held at ``value`` (required).
* ``controllable``: joins the robot configuration in optimization; ``bounds``
  required, ``default`` optional (the midpoint, as the original initialization).
* ``uncontrollable``: not chosen, only estimated; ``sigma`` (Monte Carlo error,
  required) and ``bounds`` (offline sweep range, optional, default +-3 sigma);
  nominal ``default`` 0.
* ``free``: the person chooses; scores are maximized over ``values`` (required).

Joints of the room's objects that ``parameters`` does not name are fixed at 0.
Every error names the file, the field path (``parameters.bed/height.bounds``),
the value and what would be valid.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import mujoco

from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.fileio import SMALL_FILE_BYTES, is_file, read_yaml
from taskcentric.models import furniture as fu
from taskcentric.schemas.common import validate

Role = Literal["fixed", "controllable", "uncontrollable", "free"]
ROLES: tuple[str, ...] = ("fixed", "controllable", "uncontrollable", "free")
ROBOT_DOFS: tuple[str, ...] = ("x", "y", "theta", "torso")
_ANGULAR_ROBOT_DOFS = ("theta",)
ROOMS_DIR = Path(__file__).resolve().parent.parent / "data" / "rooms"


@dataclass(frozen=True)
class _ObjectType:
    spec_type: type
    builder: Callable[..., mujoco.MjsBody]
    joints: tuple[str, ...] = ()
    has_top: bool = False


OBJECT_TYPES: dict[str, _ObjectType] = {
    "bed": _ObjectType(fu.BedSpec, fu.add_bed, ("height", "head_rest", "leg_rest")),
    "wall": _ObjectType(fu.WallSpec, fu.add_wall),
    "wheelchair": _ObjectType(fu.WheelchairSpec, fu.add_wheelchair),
    "nightstand": _ObjectType(fu.NightstandSpec, fu.add_nightstand, has_top=True),
    "overbed_table": _ObjectType(fu.OverbedTableSpec, fu.add_overbed_table, has_top=True),
    "laptop": _ObjectType(fu.LaptopSpec, fu.add_laptop),
}
SUPPORT_TYPES = ("bed", "wheelchair")


@dataclass(frozen=True)
class ParameterSpec:
    """One DoF of the room and its role. Values [m] or [rad].

    Attributes:
        name: ``<object>/<joint>`` or ``person/<dof>``.
        role: fixed, controllable, uncontrollable or free.
        bounds: (lo, hi): optimization bounds (controllable), offline sweep range
            (uncontrollable; +-3 sigma unless given), (value, value) for fixed,
            (min, max) of the values for free.
        default: the fixed value, the optimizer's initial value, the nominal value
            (uncontrollable, 0) or the default choice (free: the value nearest 0).
        sigma: Monte Carlo error standard deviation (uncontrollable only).
        values: the choices maximized over (free only).
        angular: the file gave it in degrees (for display).
    """

    name: str
    role: Role
    bounds: tuple[float, float]
    default: float
    sigma: float | None = None
    values: tuple[float, ...] | None = None
    angular: bool = False


@dataclass(frozen=True)
class RoomObject:
    """One piece of furniture: its type, name (prefix), placement and spec."""

    type: str
    name: str
    placement: fu.Placement
    spec: Any
    placed_on: str | None = None

    @property
    def prefix(self) -> str:
        return f"{self.name}/"


@dataclass(frozen=True)
class RobotSetup:
    """The robot's search space in this room.

    Attributes:
        bounds: ``x``, ``y``, ``theta``, ``torso`` -> (lo, hi) [m, rad].
        initial: starting configurations (each with all four keys) [m, rad].
        error: Monte Carlo base error sigmas ``x``, ``y``, ``theta`` [m, rad].
    """

    bounds: Mapping[str, tuple[float, float]]
    initial: tuple[Mapping[str, float], ...]
    error: Mapping[str, float]


@dataclass(frozen=True)
class Room:
    """A room loaded from a file: see the module docstring for the schema."""

    name: str
    description: str
    objects: tuple[RoomObject, ...]
    person_support: Literal["bed", "wheelchair"]  # type of the supporting object
    support_object: str  # name of the object the person lies or sits on
    parameters: Mapping[str, ParameterSpec]
    robot: RobotSetup
    source: str

    @property
    def robot_bounds(self) -> Mapping[str, tuple[float, float]]:
        """Robot ``x``, ``y``, ``theta``, ``torso`` bounds [m, rad] (``robot.bounds``)."""
        return self.robot.bounds

    def object(self, name: str) -> RoomObject:
        """The object called ``name``."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise UnknownNameError(
            "room object", name, [o.name for o in self.objects], source=self.source
        )

    def parameters_with_role(self, role: Role) -> dict[str, ParameterSpec]:
        """The parameters with ``role``, in file order."""
        return {k: p for k, p in self.parameters.items() if p.role == role}


# ---------------------------------------------------------------------------
# loading


def list_rooms() -> list[str]:
    """Names of the built-in rooms."""
    return sorted(p.stem for p in ROOMS_DIR.glob("*.yaml"))


def load_room(name_or_path: str | os.PathLike[str]) -> Room:
    """Load a built-in room by name (``list_rooms()``) or a room file by path."""
    text = os.fspath(name_or_path)
    path = Path(text)
    if text in list_rooms():
        path = ROOMS_DIR / f"{text}.yaml"
    elif not path.suffix and os.sep not in text and not is_file(path):
        raise UnknownNameError("room", text, list_rooms())
    data = read_yaml(path, kind="room file", max_bytes=SMALL_FILE_BYTES)
    return room_from_dict(data, source=str(path))


def room_from_dict(data: object, *, source: str = "<dict>") -> Room:
    """Validate a parsed room file (see the module docstring) into a :class:`Room`.

    The schema (:class:`taskcentric.schemas.room.RoomFile`) checks every field's
    type, unit and range; this function checks what spans fields (names that
    exist, bounds within joint ranges, defaults within bounds).
    """
    from taskcentric.schemas.room import RoomFile

    f = validate(RoomFile, data, source)
    b = _Builder(source)
    objects = b.objects(f.objects)
    candidates = [o.name for o in objects if o.type in SUPPORT_TYPES]
    if f.person.support not in candidates:
        raise UnknownNameError("person.support", f.person.support, candidates, source=source)
    support_type = next(o.type for o in objects if o.name == f.person.support)
    parameters = b.parameters(f.parameters or {}, objects)
    robot = b.robot(f.robot)
    return Room(f.name, f.description, tuple(objects), support_type, f.person.support,
                parameters, robot, source)


class _Builder:
    """Checks across fields of a validated room file; every error names the field path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, field: str, value: object, expected: str) -> InvalidInputError:
        return InvalidInputError(field, value, expected, source=self.source)

    def objects(self, entries: list[Any]) -> list[RoomObject]:
        out: list[RoomObject] = []
        for i, e in enumerate(entries):
            path = f"objects[{i}]"
            name = e.name or e.type
            if "/" in name:
                raise self.fail(f"{path}.name", name, "a name without '/'")
            if name in {o.name for o in out} or name == "person":
                raise self.fail(f"{path}.name", name, "a name not used by another object "
                                "(nor 'person')")
            if e.placed_on is not None:
                tops = [o.name for o in out if OBJECT_TYPES[o.type].has_top]
                if e.placed_on not in tops:
                    raise UnknownNameError(f"{path}.placed_on", e.placed_on, tops,
                                           source=self.source)
            pose = e.pose
            yaw = pose.unit("yaw")[0] if pose is not None else None
            placement = fu.Placement(
                x=pose.x if pose else 0.0, y=pose.y if pose else 0.0, z=pose.z if pose else 0.0,
                yaw=yaw or 0.0,
            )
            spec = self.spec(OBJECT_TYPES[e.type].spec_type, e.spec, f"{path}.spec")
            out.append(RoomObject(type=e.type, name=name, placement=placement, spec=spec,
                                  placed_on=e.placed_on))
        return out

    def spec(self, spec_type: type, overrides: Any, path: str) -> Any:
        changes = {} if overrides is None else overrides.model_dump(exclude_none=True)
        changes = {k: tuple(v) if isinstance(v, list) else v for k, v in changes.items()}
        spec = dataclasses.replace(spec_type(), **changes)
        for field in fu.spec_fields(spec_type):  # an x_min must stay below its x_max
            if field.endswith("_min") and hasattr(spec, field[:-4] + "_max"):
                lo, hi = getattr(spec, field), getattr(spec, field[:-4] + "_max")
                if not lo < hi:
                    key = field if field in changes else field[:-4] + "_max"
                    raise self.fail(f"{path}.{key}", changes.get(key),
                                    f"{field} < {field[:-4]}_max (now {lo:g} >= {hi:g})")
        return spec

    def parameters(self, entries: Mapping[str, Any], objects: list[RoomObject]
                   ) -> dict[str, ParameterSpec]:
        joints = {f"{o.name}/{j}": (o, j) for o in objects for j in OBJECT_TYPES[o.type].joints}
        out: dict[str, ParameterSpec] = {}
        for name, entry in entries.items():
            path = f"parameters.{name}"
            if name not in joints and not name.startswith("person/"):
                raise UnknownNameError("parameters", name, [*joints, "person/<dof>"],
                                       source=self.source)
            p = self.parameter(name, entry, path)
            if name in joints:
                obj, joint = joints[name]
                lo, hi = obj.spec.joint_ranges()[joint]
                if p.bounds[0] < lo - 1e-9 or p.bounds[1] > hi + 1e-9:
                    raise self.fail(f"{path}.bounds", list(p.bounds),
                                    f"bounds within the joint range [{lo:g}, {hi:g}] (m or rad)")
            out[name] = p
        for name in joints:  # joints the file does not mention are fixed at 0
            out.setdefault(name, ParameterSpec(name, "fixed", (0.0, 0.0), 0.0))
        return out

    def parameter(self, name: str, m: Any, path: str) -> ParameterSpec:
        if m.role == "fixed":
            value, deg = m.unit("value")
            return ParameterSpec(name, "fixed", (value, value), value, angular=deg)
        if m.role == "controllable":
            bounds, deg = m.unit("bounds")
            default, ddeg = m.unit("default")
            default = (bounds[0] + bounds[1]) / 2 if default is None else default
            self.within(default, bounds, f"{path}.default{'_deg' if ddeg else ''}", deg)
            return ParameterSpec(name, "controllable", tuple(bounds), default, angular=deg)
        if m.role == "uncontrollable":
            sigma, deg = m.unit("sigma")
            bounds, bdeg = m.unit("bounds")
            if bounds is None:
                bounds = (-3.0 * sigma, 3.0 * sigma)
            else:
                self.within(0.0, bounds, f"{path}.bounds{'_deg' if bdeg else ''}", bdeg,
                            what="bounds containing 0")
            return ParameterSpec(name, "uncontrollable", tuple(bounds), 0.0, sigma=sigma,
                                 angular=deg or bdeg)
        values, deg = m.unit("values")
        default, ddeg = m.unit("default")
        if default is None:
            default = min(values, key=abs)
        elif not any(abs(default - v) < 1e-12 for v in values):
            raise self.fail(f"{path}.default{'_deg' if ddeg else ''}",
                            m.default_deg if ddeg else m.default, "one of the values")
        return ParameterSpec(name, "free", (min(values), max(values)), default,
                             values=tuple(values), angular=deg)

    def within(self, value: float, bounds: Sequence[float], field: str, deg: bool,
               what: str | None = None) -> None:
        if bounds[0] - 1e-12 <= value <= bounds[1] + 1e-12:
            return
        k = 180.0 / math.pi if deg else 1.0
        shown = round(value * k, 9)
        lo, hi = bounds[0] * k, bounds[1] * k
        raise self.fail(field, shown, what or f"a value within bounds [{lo:g}, {hi:g}]")

    def robot(self, m: Any) -> RobotSetup:
        bounds = {d: tuple(m.bounds.unit(d)[0]) for d in ROBOT_DOFS}
        initial = []
        for i, start in enumerate(m.initial or [None]):
            path = f"robot.initial[{i}]"
            config = {}
            for d in ROBOT_DOFS:
                v, deg = start.unit(d) if start is not None else (None, False)
                v = sum(bounds[d]) / 2 if v is None else v
                self.within(v, bounds[d], f"{path}.{d}_deg" if deg else f"{path}.{d}", deg)
                config[d] = v
            initial.append(config)
        error = {}
        for d in ("x", "y", "theta"):
            v = m.error.unit(d)[0] if m.error is not None else None
            error[d] = v or 0.0
        return RobotSetup(bounds, tuple(initial), error)


# ---------------------------------------------------------------------------
# building


def add_room(spec: mujoco.MjSpec, room: Room, *, inflate_m: float) -> None:
    """Add every object of ``room`` under the world body, plus a ``floor`` plane (group 1).

    ``inflate_m`` grows the furniture's collision geoms (0.03 m for optimization,
    0 for evaluation); the floor is not grown.
    """
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        group=fu.COLLISION_GROUP,
        contype=0,
        conaffinity=0,
        rgba=[0.8, 0.8, 0.8, 1.0],
    )
    for obj in room.objects:
        parent = spec.worldbody if obj.placed_on is None else spec.body(f"{obj.placed_on}/top")
        OBJECT_TYPES[obj.type].builder(
            parent, obj.spec, placement=obj.placement, inflate_m=inflate_m, prefix=obj.prefix
        )


def support_for(
    room: Room, qpos_values: Mapping[str, float]
) -> fu.BedSupport | fu.WheelchairSupport:
    """The person's support for the current joint values (``"bed/height"`` -> [m], ...).

    Joints missing from ``qpos_values`` take their parameter default.
    """
    obj = room.object(room.support_object)
    if obj.type == "wheelchair":
        return fu.wheelchair_support(obj.spec, obj.placement)

    def value(joint: str) -> float:
        name = f"{obj.name}/{joint}"
        if name in qpos_values:
            return float(qpos_values[name])
        return room.parameters[name].default

    return fu.bed_support(obj.spec, value("height"), value("head_rest"), obj.placement)
