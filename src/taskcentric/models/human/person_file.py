"""The person: a profile (name, body, joint limits) and person files."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models.human.dimensions import (
    SEXES,
    BodyDimensions,
    Sex,
    _check_sex,
    _check_value,
    _override,
    default_body,
    scaled_body,
)
from taskcentric.models.human.joints import BODY_JOINTS, _rom_rad


@dataclass(frozen=True)
class PersonProfile:
    """A person: a name, a body and joint limits.

    Attributes:
        name: a label, e.g. "male_50th".
        sex: "male" or "female".
        body: the dimensions.
        range_of_motion: limits ``(low, high)`` [rad] of every non-root joint.
    """

    name: str
    sex: str
    body: BodyDimensions
    range_of_motion: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: _rom_rad({}), compare=False, hash=False
    )


def default_profile(sex: Sex = "male") -> PersonProfile:
    """The 50th-percentile person of ``sex`` with default joint limits."""
    return PersonProfile(name=f"{_check_sex(sex)}_50th", sex=sex, body=default_body(sex))


_PERSON_KEYS = ("name", "sex", "stature_m", "mass_kg", "segments", "range_of_motion_deg")


def builtin_people() -> tuple[str, ...]:
    """Names of the person files shipped in ``taskcentric/data/people``."""
    folder = resources.files("taskcentric") / "data" / "people"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")))


def load_person(path_or_name: str | Path) -> PersonProfile:
    """Read a person file, or a built-in person by name (e.g. "male_50th").

    The YAML file holds ``name``, ``sex`` ("male"/"female"), ``stature_m``,
    ``mass_kg``, optionally ``segments: {field: value [m or kg]}`` (fields of
    :class:`BodyDimensions`) and ``range_of_motion_deg: {joint: [low, high]}``.
    The body is :func:`scaled_body` of stature and mass, then the segment
    overrides.

    Raises:
        UnknownNameError: neither a file nor a built-in name; an unknown segment
            or joint name in the file.
        ModelFileError: the file cannot be read or is not a YAML mapping.
        InvalidInputError: a field with a bad value (the message names the file,
            the field, the value and what would be valid).
    """
    path = Path(path_or_name)
    if not path.is_file():
        name = str(path_or_name)
        builtins = builtin_people()
        if name not in builtins:
            raise UnknownNameError("person file or built-in person", name, builtins)
        path = Path(str(resources.files("taskcentric") / "data" / "people" / f"{name}.yaml"))
    src = str(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ModelFileError(src, f"cannot read person file: {exc}") from exc
    if not isinstance(raw, dict):
        raise ModelFileError(src, "a person file must be a YAML mapping of fields")
    for key in raw:
        if key not in _PERSON_KEYS:
            raise UnknownNameError("field", str(key), _PERSON_KEYS, source=src)
    for key in ("name", "sex", "stature_m", "mass_kg"):
        if key not in raw:
            raise InvalidInputError(key, None, "a value (the field is required)", source=src)
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise InvalidInputError("name", name, "a non-empty string", source=src)
    sex = _check_sex(raw["sex"], src) if isinstance(raw["sex"], str) else None
    if sex is None:
        raise InvalidInputError("sex", raw["sex"], source=src, choices=SEXES)
    stature = _check_value("stature", raw["stature_m"], src, label="stature_m")
    mass = _check_value("mass", raw["mass_kg"], src, label="mass_kg")
    body = scaled_body(stature, mass, sex)
    segments = raw.get("segments") or {}
    if not isinstance(segments, dict):
        raise InvalidInputError("segments", segments, "a mapping {field: value}", source=src)
    body = _override(body, segments, src, label="segments.")
    rom_raw = raw.get("range_of_motion_deg") or {}
    if not isinstance(rom_raw, dict):
        raise InvalidInputError(
            "range_of_motion_deg", rom_raw, "a mapping {joint: [low, high]}", source=src
        )
    rom: dict[str, tuple[float, float]] = {}
    for joint, limits in rom_raw.items():
        if joint not in BODY_JOINTS:
            raise UnknownNameError("joint", str(joint), BODY_JOINTS, source=src)
        ok = (
            isinstance(limits, (list, tuple))
            and len(limits) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in limits)
            and -360.0 <= limits[0] < limits[1] <= 360.0
        )
        if not ok:
            raise InvalidInputError(
                f"range_of_motion_deg.{joint}", limits,
                "[low, high] in degrees with -360 <= low < high <= 360", source=src,
            )  # fmt: skip
        rom[joint] = (float(limits[0]), float(limits[1]))
    return PersonProfile(name=name, sex=sex, body=body, range_of_motion=_rom_rad(rom))
