"""The ``result.json`` schema of ``toc optimize`` (see :mod:`taskcentric.toc.result`).

Only the fields taskcentric reads back are typed (task, room, configurations,
scores); the many fields a run records for reproduction are kept as written
(``extra="allow"``). Whether configurations lie within the room's bounds is
checked against the room when the result is evaluated.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import ConfigDict, Field, Strict

from taskcentric.schemas.common import Coordinate, FileModel, Finite, Name, bounded
from taskcentric.schemas.room import Angle, AngleDeg, ParameterName

Source = Annotated[str, Strict(), Field(min_length=1, max_length=4096)]
"""A built-in name or a file path."""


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
    torso: Coordinate  # the room's own bounds are checked when the result is evaluated
    bed: Bed | None = None
    furniture: dict[Name, Finite] | None = Field(
        default=None, description="other controllable furniture DoFs [m, rad]")


class Checksum(FileModel):
    """What taskcentric wrote: a digest per checked field."""

    algorithm: Literal["sha256"]
    fields: dict[Name, Name]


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
    task_source: Source | None = Field(default=None, description="the task file or name")
    env_source: Source | None = Field(default=None, description="the room file or name")
    person: Source | None = Field(default=None, description="the person file or name")
    uncontrollable: dict[ParameterName, Finite] | None = Field(
        default=None, description="where the person was taken to be [m, rad]")
    checksum: Checksum | None = Field(
        default=None, description="digests of the fields toc evaluate reads, written by "
        "taskcentric; a mismatch means the file was edited (delete it to evaluate "
        "hand-chosen configurations on purpose)")
