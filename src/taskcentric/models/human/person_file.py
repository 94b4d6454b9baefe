"""The person: a profile (name, body, joint limits) and person files."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from taskcentric.errors import ModelFileError, UnknownNameError
from taskcentric.fileio import SMALL_FILE_BYTES, is_file, read_yaml
from taskcentric.models.human.dimensions import (
    BodyDimensions,
    Sex,
    _check_sex,
    _override,
    default_body,
    scaled_body,
)
from taskcentric.models.human.joints import _rom_rad
from taskcentric.schemas.common import validate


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
    if not is_file(path):
        name = str(path_or_name)
        builtins = builtin_people()
        if name not in builtins:
            if path.suffix in (".yaml", ".yml") or "/" in name:
                raise ModelFileError(name, "no such person file")
            raise UnknownNameError("person file or built-in person", name, builtins)
        path = Path(str(resources.files("taskcentric") / "data" / "people" / f"{name}.yaml"))
    src = str(path)
    from taskcentric.schemas.person import PersonFile

    f = validate(PersonFile, read_yaml(path, kind="person file", max_bytes=SMALL_FILE_BYTES), src)
    body = scaled_body(f.stature_m, f.mass_kg, f.sex)
    if f.segments is not None:
        body = _override(body, f.segments.model_dump(exclude_none=True), src, label="segments.")
    rom: dict[str, tuple[float, float]] = {}
    if f.range_of_motion_deg is not None:
        for joint, limits in f.range_of_motion_deg.model_dump(exclude_none=True).items():
            rom[joint] = (float(limits[0]), float(limits[1]))
    return PersonProfile(name=f.name, sex=f.sex, body=body, range_of_motion=_rom_rad(rom))
