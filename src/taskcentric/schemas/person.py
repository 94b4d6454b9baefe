"""The person file schema (see :func:`taskcentric.models.human.load_person`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, create_model

from taskcentric.models.human.dimensions import _BOUNDS, GIRTH_FIELDS, LENGTH_FIELDS
from taskcentric.models.human.joints import BODY_JOINTS, DEFAULT_RANGE_OF_MOTION_DEG
from taskcentric.schemas.common import FileModel, Name, Pair, bounded


def _segment_field(name: str) -> tuple[Any, Any]:
    lo, hi = _BOUNDS[name]
    unit = "kg" if name == "mass" else "m"
    kind = "girth (radius, depth or breadth)" if name in GIRTH_FIELDS else "length"
    if name in ("stature", "mass"):
        kind = name
    return (bounded(lo, hi, lo_open=True, unit=unit) | None,
            Field(default=None, description=f"{kind} [{unit}], in ({lo:g}, {hi:g}]"))


Segments = create_model(
    "Segments",
    __base__=FileModel,
    __doc__="Dimensions that replace the scaled ones [m] (fields of BodyDimensions).",
    **{n: _segment_field(n) for n in ("stature", "mass", *LENGTH_FIELDS, *GIRTH_FIELDS)},
)


def _rom_range(v: list[float]) -> list[float]:
    if not (-360.0 <= v[0] < v[1] <= 360.0):
        raise ValueError("[low, high] in degrees with -360 <= low < high <= 360")
    return v


RomPair = Annotated[Pair, AfterValidator(_rom_range)]

RangeOfMotion = create_model(
    "RangeOfMotion",
    __base__=FileModel,
    __doc__="Joint limits [low, high] in degrees that replace the defaults.",
    **{
        j: (RomPair | None, Field(default=None, description=(
            f"[low, high] [deg]; default {list(DEFAULT_RANGE_OF_MOTION_DEG[j])}")))
        for j in BODY_JOINTS
    },
)


class PersonFile(FileModel):
    """A person: sex, stature and mass (the body is scaled from them), and overrides."""

    name: Name = Field(description="a label, e.g. male_50th")
    sex: Literal["male", "female"] = Field(description="the reference body that is scaled")
    stature_m: bounded(*_BOUNDS["stature"], lo_open=True, unit="m") = Field(
        description="standing height [m]")
    mass_kg: bounded(*_BOUNDS["mass"], lo_open=True, unit="kg") = Field(
        description="body mass [kg]")
    segments: Segments | None = Field(default=None, description=Segments.__doc__)
    range_of_motion_deg: RangeOfMotion | None = Field(
        default=None, description=RangeOfMotion.__doc__)
