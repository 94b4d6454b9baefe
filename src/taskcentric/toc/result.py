"""The ``result.json`` a TOC run writes, and reading it back.

Contract (metres, radians except where a name ends in ``_deg``)::

    {"task", "env", "configs": [{"base": {"x", "y", "theta"}, "torso",
      "bed": {"height", "head_rest_deg"} or null}], "score", "reachability",
      "manipulability", "evaluations", "seconds", "seed", "version", ...}

Extra fields record what is needed to reproduce and evaluate the run: the
task/room/person files, the nominal uncontrollable values, the budget, every
CMA-ES run and the subset scores that decided one or two configurations.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from taskcentric import __version__
from taskcentric.errors import InvalidInputError, ModelFileError

FURNITURE_KEYS = {"bed/height": "height", "bed/head_rest": "head_rest"}


def config_to_json(c: Mapping[str, float]) -> dict[str, Any]:
    """One configuration in the result format."""
    out: dict[str, Any] = {
        "base": {"x": c["base_x"], "y": c["base_y"], "theta": c["base_theta"]},
        "torso": c["torso"],
        "bed": None,
    }
    if "bed/height" in c or "bed/head_rest" in c:
        out["bed"] = {
            "height": c.get("bed/height", 0.0),
            "head_rest_deg": math.degrees(c.get("bed/head_rest", 0.0)),
        }
    other = {k: v for k, v in c.items() if "/" in k and k not in FURNITURE_KEYS}
    if other:
        out["furniture"] = other
    return out


def config_from_json(d: Mapping[str, Any], where: str = "configs[]") -> dict[str, float]:
    """Back to scene parameter values."""
    try:
        c = {
            "base_x": float(d["base"]["x"]),
            "base_y": float(d["base"]["y"]),
            "base_theta": float(d["base"]["theta"]),
            "torso": float(d["torso"]),
        }
        if d.get("bed"):
            c["bed/height"] = float(d["bed"]["height"])
            c["bed/head_rest"] = math.radians(float(d["bed"]["head_rest_deg"]))
        for k, v in (d.get("furniture") or {}).items():
            c[str(k)] = float(v)
    except (KeyError, TypeError, ValueError) as e:
        raise InvalidInputError(
            where,
            dict(d),
            f"a configuration with base x/y/theta and torso ({type(e).__name__}: {e})",
        ) from None
    return c


def write_result(path: Path, result: Mapping[str, Any]) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, indent=2))
    tmp.replace(path)


def read_result(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise ModelFileError(
            str(p), "no such result file (write one with 'taskcentric toc optimize ... --out DIR')"
        )
    try:
        d = json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise ModelFileError(str(p), f"not valid JSON: {e}") from None
    for key in ("task", "env", "configs"):
        if key not in d:
            raise ModelFileError(str(p), f"missing field '{key}'; is this a TOC result.json?")
    if not isinstance(d["configs"], list) or not d["configs"]:
        raise ModelFileError(str(p), "'configs' must be a non-empty list")
    return d


def file_hash(path: str | Path | None) -> str | None:
    if path is None:
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def version() -> str:
    return __version__
