"""The lookup file schema written by ``toc build`` (see :mod:`taskcentric.toc.lookup`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field

from taskcentric.schemas.common import Coordinate, FileModel, Finite, Name
from taskcentric.schemas.result import Config
from taskcentric.schemas.room import ParameterName


class SampleResult(FileModel):
    """One sample's TOC result: its configurations are typed, the rest kept as written."""

    model_config = ConfigDict(extra="allow", frozen=True)

    configs: Annotated[list[Config], Field(min_length=1, max_length=2)]
    score: Finite | None = None


class LookupFile(FileModel):
    """A nearest-sample lookup: uncontrollable samples ``X`` and the result of each."""

    format: Literal["taskcentric.config_lookup"]
    format_version: int
    version: Name
    n_neighbors: Annotated[int, Field(ge=1)]
    feature_names: list[ParameterName]
    meta: dict[str, Any] = Field(default_factory=dict)
    problem: dict[str, Any] | None = Field(
        default=None, description="what the sweep was for: the digest of the task, room, "
        "person and robot content, budget, method, seed and version")
    bounds: dict[Name, Annotated[list[Finite], Field(min_length=2, max_length=2)]] | None = (
        Field(default=None, description="the room's bounds of every configuration parameter"))
    X: Annotated[list[list[Coordinate]], Field(min_length=1)]
    results: Annotated[list[SampleResult], Field(min_length=1)]
    checksum: Name | None = Field(default=None, description="digest of the file's content")
