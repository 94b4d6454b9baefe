"""The ``result.json`` schema of ``toc optimize`` (see :mod:`taskcentric.toc.result`).

Only the fields taskcentric reads back are typed (task, room, configurations,
scores); the many fields a run records for reproduction are kept as written
(``extra="allow"``). Whether configurations lie within the room's bounds is
checked against the room when the result is evaluated.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import ConfigDict, Field

from taskcentric.schemas.common import Coordinate, FileModel, Finite, Name, bounded
from taskcentric.schemas.room import Angle, AngleDeg


class Base(FileModel):
    """The mobile base: x, y [m], theta [rad] in the room frame."""

    x: Coordinate
    y: Coordinate
    theta: Angle


class Bed(FileModel):
    """The bed's configuration: height [m] and head-rest angle [deg]."""

    height: Coordinate
    head_rest_deg: AngleDeg


class Config(FileModel):
    """One configuration: base, torso height and furniture."""

    base: Base
    torso: bounded(0.0, 2.0, unit="m")
    bed: Bed | None = None
    furniture: dict[Name, Finite] | None = Field(
        default=None, description="other controllable furniture DoFs [m, rad]")


class ResultFile(FileModel):
    """A TOC result: the configurations chosen for a task in a room, and how."""

    model_config = ConfigDict(extra="allow", frozen=True)

    task: Name
    env: Name
    configs: Annotated[list[Config], Field(min_length=1, max_length=2)]
    score: Finite | None = None
    reachability: bounded(0.0, 1.0) | None = None
    manipulability: Finite | None = None
    seed: Annotated[int, Field(ge=0, lt=2**32)] | None = None
    version: Name | None = None
    method: Name | None = None
    checksum: Name | None = Field(default=None, description="digest of the decisive fields, "
                                  "written by taskcentric; a mismatch means the file was edited")
