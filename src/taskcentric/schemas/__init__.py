"""Typed schemas (pydantic v2) of every file taskcentric reads.

One model per format: ``task``, ``person``, ``room``, ``robot``, ``participant``
(the YAML files a user writes; ``participant`` is dressing's seated person) and
``result``, ``lookup``, ``plan`` (the JSON files taskcentric writes and reads back;
``plan`` is dressing's ``plan.json``).
:func:`json_schemas` gives a JSON Schema per format for editors (``taskcentric
schema export --out DIR``).
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any

# format -> (module, model class); modules are imported when first asked for
FORMATS: dict[str, tuple[str, str]] = {
    "task": ("taskcentric.schemas.task", "TaskFile"),
    "person": ("taskcentric.schemas.person", "PersonFile"),
    "room": ("taskcentric.schemas.room", "RoomFile"),
    "robot": ("taskcentric.schemas.robot", "RobotFile"),
    "result": ("taskcentric.schemas.result", "ResultFile"),
    "lookup": ("taskcentric.schemas.lookup", "LookupFile"),
    "participant": ("taskcentric.schemas.participant", "ParticipantFile"),
    "plan": ("taskcentric.schemas.plan", "PlanFile"),
}


def model(fmt: str) -> Any:
    """The pydantic model class of format ``fmt``."""
    from taskcentric.errors import UnknownNameError

    if fmt not in FORMATS:
        raise UnknownNameError("file format", fmt, FORMATS)
    module, name = FORMATS[fmt]
    return getattr(importlib.import_module(module), name)


def available_formats() -> list[str]:
    """The formats whose schema module exists in this installation."""
    out = []
    for fmt, (module, _) in FORMATS.items():
        try:
            importlib.import_module(module)
        except ModuleNotFoundError:
            continue
        out.append(fmt)
    return out


def json_schemas() -> dict[str, dict[str, Any]]:
    """``format -> JSON Schema`` (draft 2020-12) of every available format."""
    from taskcentric import __version__

    out = {}
    for fmt in available_formats():
        schema = model(fmt).model_json_schema()
        schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
        schema["$id"] = f"https://taskcentric.invalid/schemas/{__version__}/{fmt}.schema.json"
        schema.setdefault("title", f"taskcentric {fmt} file")
        out[fmt] = schema
    return out


def export_json_schemas(out_dir: str | Path) -> list[Path]:
    """Write ``<format>.schema.json`` per format into ``out_dir``; returns the paths."""
    from taskcentric.fileio import atomic_write_text, output_dir

    out = output_dir(str(out_dir))
    paths = []
    for fmt, schema in json_schemas().items():
        path = out / f"{fmt}.schema.json"
        atomic_write_text(path, json.dumps(schema, indent=2) + "\n")
        paths.append(path)
    return paths
