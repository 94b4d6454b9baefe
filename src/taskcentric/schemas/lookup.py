"""The lookup file schema written by ``toc build`` (see :mod:`taskcentric.toc.lookup`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field

from taskcentric.schemas.common import FileModel, Finite, Name


class LookupFile(FileModel):
    """A nearest-sample lookup: uncontrollable samples ``X`` and the result of each."""

    model_config = ConfigDict(extra="allow", frozen=True)

    format: Literal["taskcentric.config_lookup"]
    format_version: int
    version: Name
    n_neighbors: Annotated[int, Field(ge=1)]
    feature_names: list[Name]
    meta: dict[str, Any] = Field(default_factory=dict)
    X: Annotated[list[list[Finite]], Field(min_length=1)]
    results: Annotated[list[dict[str, Any]], Field(min_length=1)]
