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
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import mujoco
import yaml

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models import furniture as fu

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


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


_MISSING = _Missing()


def list_rooms() -> list[str]:
    """Names of the built-in rooms."""
    return sorted(p.stem for p in ROOMS_DIR.glob("*.yaml"))


def load_room(name_or_path: str | os.PathLike[str]) -> Room:
    """Load a built-in room by name (``list_rooms()``) or a room file by path."""
    text = os.fspath(name_or_path)
    path = Path(text)
    if text in list_rooms():
        path = ROOMS_DIR / f"{text}.yaml"
    elif not path.suffix and os.sep not in text and not path.exists():
        raise UnknownNameError("room", text, list_rooms())
    if not path.is_file():
        raise ModelFileError(str(path), "no such room file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ModelFileError(str(path), f"not valid YAML: {exc}") from exc
    return room_from_dict(data, source=str(path))


def room_from_dict(data: object, *, source: str = "<dict>") -> Room:
    """Validate a parsed room file (see the module docstring) into a :class:`Room`."""
    r = _Reader(source)
    top = r.mapping(data, "", {"name", "description", "objects", "person", "parameters", "robot"})
    name = r.string(r.get(top, "name", ""), "name")
    description = str(top.get("description", ""))
    objects = r.objects(r.get(top, "objects", ""))
    person = r.mapping(r.get(top, "person", ""), "person", {"support"})
    support = r.string(r.get(person, "support", "person"), "person.support")
    candidates = [o.name for o in objects if o.type in SUPPORT_TYPES]
    if support not in candidates:
        raise UnknownNameError("person.support", support, candidates, source=source)
    support_type = next(o.type for o in objects if o.name == support)
    parameters = r.parameters(top.get("parameters", {}) or {}, objects)
    robot = r.robot(r.get(top, "robot", ""))
    return Room(name, description, tuple(objects), support_type, support, parameters, robot, source)


class _Reader:
    """Field-by-field validation that names the file and field path in every error."""

    def __init__(self, source: str) -> None:
        self.source = source

    # --- primitives -----------------------------------------------------
    def fail(self, field: str, value: object, expected: str) -> InvalidInputError:
        return InvalidInputError(field or "<top level>", value, expected, source=self.source)

    def get(self, m: Mapping[str, Any], key: str, path: str) -> Any:
        if key not in m:
            field = f"{path}.{key}" if path else key
            raise self.fail(field, _MISSING, "a value (required field)")
        return m[key]

    def mapping(self, value: object, path: str, allowed: set[str] | None = None) -> dict:
        if not isinstance(value, Mapping):
            raise self.fail(path, value, "a mapping")
        if allowed is not None:
            for key in value:
                if key not in allowed:
                    raise UnknownNameError(
                        f"{path} key" if path else "key", str(key), allowed, source=self.source
                    )
        return dict(value)

    def string(self, value: object, path: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(path, value, "a non-empty string")
        return value

    def number(self, value: object, path: str) -> float:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise self.fail(path, value, "a finite number")
        return float(value)

    def pair(self, value: object, path: str) -> tuple[float, float]:
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise self.fail(path, value, "a list [lo, hi]")
        lo, hi = (self.number(v, path) for v in value)
        if lo > hi:
            raise self.fail(path, list(value), "[lo, hi] with lo <= hi")
        return lo, hi

    def unit_value(
        self, m: Mapping[str, Any], key: str, path: str, kind: str, required: bool = False
    ) -> tuple[Any, bool]:
        """Read ``key`` or ``key_deg`` (converted to rad); returns (value or None, was_deg)."""
        plain, deg = key in m, f"{key}_deg" in m
        if plain and deg:
            raise self.fail(f"{path}.{key}_deg", m[f"{key}_deg"], f"only one of {key}, {key}_deg")
        if not plain and not deg:
            if required:
                raise self.fail(f"{path}.{key}", _MISSING, f"a value ({key} or {key}_deg)")
            return None, False
        field = f"{path}.{key}_deg" if deg else f"{path}.{key}"
        raw = m[f"{key}_deg"] if deg else m[key]
        scale = math.pi / 180.0 if deg else 1.0
        if kind == "number":
            return self.number(raw, field) * scale, deg
        if kind == "pair":
            lo, hi = self.pair(raw, field)
            return (lo * scale, hi * scale), deg
        if not isinstance(raw, list | tuple) or not raw:
            raise self.fail(field, raw, "a non-empty list of numbers")
        return tuple(self.number(v, field) * scale for v in raw), deg

    # --- sections -------------------------------------------------------
    def placement(self, value: object, path: str) -> fu.Placement:
        m = self.mapping(value, path, {"x", "y", "z", "yaw", "yaw_deg"})
        yaw, _ = self.unit_value(m, "yaw", path, "number")
        return fu.Placement(
            x=self.number(m.get("x", 0.0), f"{path}.x"),
            y=self.number(m.get("y", 0.0), f"{path}.y"),
            z=self.number(m.get("z", 0.0), f"{path}.z"),
            yaw=yaw or 0.0,
        )

    def spec(self, spec_type: type, value: object, path: str) -> Any:
        m = self.mapping(value, path, set(fu.spec_fields(spec_type)))
        defaults = spec_type()
        changes: dict[str, Any] = {}
        for key, raw in m.items():
            current = getattr(defaults, key)
            if isinstance(current, tuple):
                changes[key] = self.pair(raw, f"{path}.{key}")
            else:
                changes[key] = self.number(raw, f"{path}.{key}")
        return dataclasses.replace(defaults, **changes)

    def objects(self, value: object) -> list[RoomObject]:
        if not isinstance(value, list) or not value:
            raise self.fail("objects", value, "a non-empty list of objects")
        out: list[RoomObject] = []
        for i, item in enumerate(value):
            path = f"objects[{i}]"
            m = self.mapping(item, path, {"type", "name", "pose", "spec", "placed_on"})
            kind = self.get(m, "type", path)
            if kind not in OBJECT_TYPES:
                raise UnknownNameError(f"{path}.type", str(kind), OBJECT_TYPES, source=self.source)
            name = self.string(m.get("name", kind), f"{path}.name")
            if "/" in name:
                raise self.fail(f"{path}.name", name, "a name without '/'")
            if name in {o.name for o in out} or name == "person":
                raise self.fail(f"{path}.name", name, "a name not used by another object")
            on = m.get("placed_on")
            if on is not None:
                tops = [o.name for o in out if OBJECT_TYPES[o.type].has_top]
                if on not in tops:
                    raise UnknownNameError(f"{path}.placed_on", str(on), tops, source=self.source)
            out.append(
                RoomObject(
                    type=kind,
                    name=name,
                    placement=self.placement(m.get("pose", {}) or {}, f"{path}.pose"),
                    spec=self.spec(
                        OBJECT_TYPES[kind].spec_type, m.get("spec", {}) or {}, f"{path}.spec"
                    ),
                    placed_on=on,
                )
            )
        return out

    def parameters(self, value: object, objects: list[RoomObject]) -> dict[str, ParameterSpec]:
        m = self.mapping(value, "parameters")
        joints = {f"{o.name}/{j}": (o, j) for o in objects for j in OBJECT_TYPES[o.type].joints}
        out: dict[str, ParameterSpec] = {}
        for name, entry in m.items():
            path = f"parameters.{name}"
            if not (isinstance(name, str) and (name in joints or name.startswith("person/"))):
                raise UnknownNameError(
                    "parameters", str(name), [*joints, "person/<dof>"], source=self.source
                )
            p = self.parameter(str(name), entry, path)
            if name in joints:
                obj, joint = joints[name]
                lo, hi = obj.spec.joint_ranges()[joint]
                if p.bounds[0] < lo - 1e-9 or p.bounds[1] > hi + 1e-9:
                    raise self.fail(
                        f"{path}.bounds",
                        list(p.bounds),
                        f"bounds within the joint range [{lo:g}, {hi:g}] (m or rad)",
                    )
            out[str(name)] = p
        for name in joints:  # joints the file does not mention are fixed at 0
            out.setdefault(name, ParameterSpec(name, "fixed", (0.0, 0.0), 0.0))
        return out

    def parameter(self, name: str, entry: object, path: str) -> ParameterSpec:
        common = {"role"}
        allowed = {
            "fixed": {"value"},
            "controllable": {"bounds", "default"},
            "uncontrollable": {"sigma", "bounds"},
            "free": {"values", "default"},
        }
        m = self.mapping(entry, path)
        role = self.get(m, "role", path)
        if role not in ROLES:
            raise UnknownNameError(f"{path}.role", str(role), ROLES, source=self.source)
        keys = common | {k for a in allowed[role] for k in (a, f"{a}_deg")}
        for key in m:
            if key not in keys:
                raise UnknownNameError(f"{path} key", str(key), keys, source=self.source)
        if role == "fixed":
            value, deg = self.unit_value(m, "value", path, "number", required=True)
            return ParameterSpec(name, "fixed", (value, value), value, angular=deg)
        if role == "controllable":
            bounds, deg = self.unit_value(m, "bounds", path, "pair", required=True)
            default, _ = self.unit_value(m, "default", path, "number")
            default = (bounds[0] + bounds[1]) / 2 if default is None else default
            self.within(default, bounds, f"{path}.default", deg)
            return ParameterSpec(name, "controllable", bounds, default, angular=deg)
        if role == "uncontrollable":
            sigma, deg = self.unit_value(m, "sigma", path, "number", required=True)
            if sigma < 0:
                raise self.fail(f"{path}.sigma", sigma, "a standard deviation >= 0")
            bounds, bdeg = self.unit_value(m, "bounds", path, "pair")
            if bounds is None:
                bounds = (-3.0 * sigma, 3.0 * sigma)
            else:
                self.within(0.0, bounds, f"{path}.bounds", bdeg, what="bounds containing 0")
            return ParameterSpec(
                name, "uncontrollable", bounds, 0.0, sigma=sigma, angular=deg or bdeg
            )
        values, deg = self.unit_value(m, "values", path, "list", required=True)
        default, _ = self.unit_value(m, "default", path, "number")
        if default is None:
            default = min(values, key=abs)
        elif not any(abs(default - v) < 1e-12 for v in values):
            raise self.fail(f"{path}.default", default, "one of the values")
        return ParameterSpec(
            name, "free", (min(values), max(values)), default, values=tuple(values), angular=deg
        )

    def within(
        self,
        value: float,
        bounds: tuple[float, float],
        field: str,
        deg: bool,
        what: str | None = None,
    ) -> None:
        if bounds[0] - 1e-12 <= value <= bounds[1] + 1e-12:
            return
        k = 180.0 / math.pi if deg else 1.0
        shown = round(value * k, 9)
        lo, hi = bounds[0] * k, bounds[1] * k
        raise self.fail(field, shown, what or f"a value within bounds [{lo:g}, {hi:g}]")

    def robot(self, value: object) -> RobotSetup:
        m = self.mapping(value, "robot", {"bounds", "initial", "error"})
        bm = self.mapping(
            self.get(m, "bounds", "robot"),
            "robot.bounds",
            {k for d in ROBOT_DOFS for k in (d, f"{d}_deg")},
        )
        bounds = {
            d: self.unit_value(bm, d, "robot.bounds", "pair", required=True)[0] for d in ROBOT_DOFS
        }
        initial = []
        for i, item in enumerate(m.get("initial", [{}]) or [{}]):
            path = f"robot.initial[{i}]"
            im = self.mapping(item, path, {k for d in ROBOT_DOFS for k in (d, f"{d}_deg")})
            config = {}
            for d in ROBOT_DOFS:
                v, deg = self.unit_value(im, d, path, "number")
                v = sum(bounds[d]) / 2 if v is None else v
                self.within(v, bounds[d], f"{path}.{d}_deg" if deg else f"{path}.{d}", deg)
                config[d] = v
            initial.append(config)
        em = self.mapping(
            m.get("error", {}) or {},
            "robot.error",
            {k for d in ("x", "y", "theta") for k in (d, f"{d}_deg")},
        )
        error = {}
        for d in ("x", "y", "theta"):
            v, _ = self.unit_value(em, d, "robot.error", "number")
            if v is not None and v < 0:
                raise self.fail(f"robot.error.{d}", v, "a standard deviation >= 0")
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
