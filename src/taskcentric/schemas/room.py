"""The room file schema (see :mod:`taskcentric.models.room` for the format and roles).

Any number may be given in degrees instead by adding ``_deg`` to its key
(``yaw_deg``, ``bounds_deg``, ``theta_deg``...); a model that has both ``key`` and
``key_deg`` refuses a file that gives both. Lengths are [m], angles [rad].
"""

from __future__ import annotations

import dataclasses
import math
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, Field, create_model, model_validator

from taskcentric.schemas.common import (
    UNION_TAGS,
    Coordinate,
    FileModel,
    Finite,
    Length,
    Name,
    Pair,
    Text,
    bounded,
    one_of,
)

PERSON_DOFS = ("offset_x", "offset_y", "yaw", "neck_rotation")
ROLES = ("fixed", "controllable", "uncontrollable", "free")
MAX_ANGLE_DEG = 720.0  # base theta bounds span two turns ([-360, 360] deg)
MAX_ANGLE = math.radians(MAX_ANGLE_DEG)

Angle = bounded(-MAX_ANGLE, MAX_ANGLE, unit="rad")
AngleDeg = bounded(-MAX_ANGLE_DEG, MAX_ANGLE_DEG, unit="deg")


def _bounded_pair(lo: float, hi: float) -> Any:
    def check(v: list[float]) -> list[float]:
        if not (lo <= v[0] and v[1] <= hi):
            raise ValueError(f"[lo, hi] within [{lo:g}, {hi:g}]")
        return v

    return Annotated[Pair, AfterValidator(check)]


ValuePair = _bounded_pair(-20.0, 20.0)
ValuePairDeg = _bounded_pair(-MAX_ANGLE_DEG, MAX_ANGLE_DEG)


class _Units(FileModel):
    """A model whose keys may each come as ``key`` or ``key_deg`` (not both)."""

    @model_validator(mode="after")
    def _not_both(self) -> _Units:
        for name in type(self).model_fields:
            if name.endswith("_deg") and name[:-4] in type(self).model_fields:
                if getattr(self, name) is not None and getattr(self, name[:-4]) is not None:
                    raise ValueError(f"only one of {name[:-4]!r} and {name!r}")
        return self

    def unit(self, key: str) -> tuple[Any, bool]:
        """``(value in m or rad, given in degrees)``; ``(None, False)`` when absent."""
        deg = getattr(self, f"{key}_deg", None)
        if deg is not None:
            if isinstance(deg, list):
                return [math.radians(v) for v in deg], True
            return math.radians(deg), True
        return getattr(self, key, None), False


class Pose(_Units):
    """Where an object stands: x, y, z [m] and yaw about z."""

    x: Coordinate = 0.0
    y: Coordinate = 0.0
    z: Coordinate = 0.0
    yaw: Angle | None = None
    yaw_deg: AngleDeg | None = None


# ---------------------------------------------------------------------------- furniture

_SIZE_WORDS = ("width", "height", "thickness", "length", "radius", "depth", "size", "breadth")


def _spec_field(name: str, default: Any) -> tuple[Any, Any]:
    if isinstance(default, tuple):
        kind = ValuePairDeg if name.endswith("_deg") else ValuePair
        unit = "deg" if name.endswith("_deg") else "m"
        return kind | None, Field(default=None, description=f"[lo, hi] [{unit}]; default "
                                  f"{list(default)}")
    if name.endswith("_deg"):
        return (bounded(-180.0, 180.0, unit="deg") | None,
                Field(default=None, description=f"[deg]; default {default:g}"))
    if any(w in name for w in _SIZE_WORDS):
        return Length | None, Field(default=None, description=f"a size > 0 [m]; default "
                                    f"{default:g}")
    return Coordinate | None, Field(default=None, description=f"[m]; default {default:g}")


def spec_model(kind: str, spec_type: type) -> type[FileModel]:
    """The model of a furniture type's ``spec:`` overrides (fields of its dataclass)."""
    defaults = spec_type()
    fields = {f.name: _spec_field(f.name, getattr(defaults, f.name))
              for f in dataclasses.fields(spec_type)}
    return create_model(f"{spec_type.__name__}Overrides", __base__=FileModel,
                        __doc__=f"Overrides of the {kind}'s dimensions ({spec_type.__name__}).",
                        **fields)


def _object_models() -> dict[str, type[FileModel]]:
    from taskcentric.models.room import OBJECT_TYPES

    out = {}
    for kind, t in OBJECT_TYPES.items():
        out[kind] = create_model(
            f"{kind.title().replace('_', '')}Object",
            __base__=FileModel,
            __doc__=f"A {kind.replace('_', ' ')} in the room.",
            type=(Literal[kind], Field(description="the kind of object")),
            name=(Name | None, Field(default=None, description="its name (default: the type), "
                                     "the prefix of its joints: <name>/<joint>")),
            pose=(Pose | None, Field(default=None, description="where it stands")),
            spec=(spec_model(kind, t.spec_type) | None, None),
            placed_on=(Name | None, Field(default=None, description="an earlier nightstand or "
                                          "overbed table it stands on (pose relative to its top)")),
        )
    return out


OBJECT_MODELS = _object_models()
UNION_TAGS.update(OBJECT_MODELS)


_OBJECT_UNION = Annotated[
    Union[tuple(OBJECT_MODELS.values())],  # noqa: UP007
    Field(discriminator="type"),
]


# ---------------------------------------------------------------------------- parameters


class FixedParameter(_Units):
    """Held at ``value``."""

    role: Literal["fixed"]
    value: Finite | None = None
    value_deg: AngleDeg | None = None

    @model_validator(mode="after")
    def _required(self) -> FixedParameter:
        if self.value is None and self.value_deg is None:
            raise ValueError("'value' or 'value_deg' (a fixed parameter needs its value)")
        return self


class ControllableParameter(_Units):
    """Chosen with the robot's configuration, within ``bounds``."""

    role: Literal["controllable"]
    bounds: ValuePair | None = None
    bounds_deg: ValuePairDeg | None = None
    default: Finite | None = Field(default=None, description="initial value (default: midpoint)")
    default_deg: AngleDeg | None = None

    @model_validator(mode="after")
    def _required(self) -> ControllableParameter:
        if self.bounds is None and self.bounds_deg is None:
            raise ValueError("'bounds' or 'bounds_deg' (a controllable parameter needs them)")
        return self


class UncontrollableParameter(_Units):
    """Not chosen, only estimated: ``sigma`` is its error, ``bounds`` the sweep range."""

    role: Literal["uncontrollable"]
    sigma: bounded(0.0, 5.0, unit="m or rad") | None = None
    sigma_deg: bounded(0.0, 180.0, unit="deg") | None = None
    bounds: ValuePair | None = Field(default=None, description="sweep range (default +-3 sigma)")
    bounds_deg: ValuePairDeg | None = None

    @model_validator(mode="after")
    def _required(self) -> UncontrollableParameter:
        if self.sigma is None and self.sigma_deg is None:
            raise ValueError("'sigma' or 'sigma_deg' (an uncontrollable parameter needs it)")
        return self


class FreeParameter(_Units):
    """The person chooses; scores are maximized over ``values``."""

    role: Literal["free"]
    values: Annotated[list[Finite], Field(min_length=1, max_length=1000)] | None = None
    values_deg: Annotated[list[AngleDeg], Field(min_length=1, max_length=1000)] | None = None
    default: Finite | None = None
    default_deg: AngleDeg | None = None

    @model_validator(mode="after")
    def _required(self) -> FreeParameter:
        if self.values is None and self.values_deg is None:
            raise ValueError("'values' or 'values_deg' (a free parameter needs its choices)")
        return self


ParameterEntry = Annotated[
    FixedParameter | ControllableParameter | UncontrollableParameter | FreeParameter,
    Field(discriminator="role"),
]
UNION_TAGS.update(ROLES)


def _parameter_name(name: str) -> str:
    obj, sep, dof = name.partition("/")
    if not sep or not obj or not dof:
        raise ValueError("a parameter name <object>/<joint> or person/<dof>")
    if obj == "person":
        one_of(name, [f"person/{d}" for d in PERSON_DOFS], "a person parameter:")
    return name


ParameterName = Annotated[str, AfterValidator(_parameter_name)]


# ---------------------------------------------------------------------------- robot


class RobotDofs(_Units):
    """x, y [m], theta [rad] (or theta_deg) and torso [m] of the robot."""

    x: ValuePair | None = None
    y: ValuePair | None = None
    theta: _bounded_pair(-MAX_ANGLE, MAX_ANGLE) | None = None
    theta_deg: ValuePairDeg | None = None
    torso: _bounded_pair(0.0, 2.0) | None = None

    @model_validator(mode="after")
    def _all(self) -> RobotDofs:
        missing = [d for d in ("x", "y", "theta", "torso") if self.unit(d)[0] is None]
        if missing:
            raise ValueError(f"bounds of every robot DoF; missing: {', '.join(missing)}")
        return self


class RobotStart(_Units):
    """One starting configuration; missing keys take the bound midpoints."""

    x: Coordinate | None = None
    y: Coordinate | None = None
    theta: Angle | None = None
    theta_deg: AngleDeg | None = None
    torso: bounded(0.0, 2.0, unit="m") | None = None


class RobotError(_Units):
    """Monte Carlo base error sigmas: x, y [m], theta [rad] (or theta_deg)."""

    x: bounded(0.0, 1.0, unit="m") | None = None
    y: bounded(0.0, 1.0, unit="m") | None = None
    theta: bounded(0.0, math.pi, unit="rad") | None = None
    theta_deg: bounded(0.0, 180.0, unit="deg") | None = None


class RobotSection(FileModel):
    """The robot's search space in this room."""

    bounds: RobotDofs
    initial: Annotated[list[RobotStart], Field(min_length=1, max_length=100)] | None = None
    error: RobotError | None = None


class PersonSection(FileModel):
    """Where the person is."""

    support: Name = Field(description="the name of the bed or wheelchair object")


class RoomFile(FileModel):
    """A room: furniture, the person's support, every DoF's role, the robot's bounds."""

    name: Name
    description: Text = ""
    objects: Annotated[list[_OBJECT_UNION], Field(min_length=1, max_length=200)]
    person: PersonSection
    parameters: dict[ParameterName, ParameterEntry] | None = None
    robot: RobotSection
