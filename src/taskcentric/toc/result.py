"""The ``result.json`` a TOC run writes, and reading it back.

Contract (metres, radians except where a name ends in ``_deg``)::

    {"task", "env", "configs": [{"base": {"x", "y", "theta"}, "torso",
      "bed": {"height", "head_rest_deg"} or null}], "score", "reachability",
      "manipulability", "evaluations", "seconds", "seed", "version", ...,
      "checksum": {"algorithm": "sha256", "fields": {field: digest}}}

Extra fields record what is needed to reproduce and evaluate the run: the
task/room/person files, the nominal uncontrollable values, the budget, every
CMA-ES run and the subset scores that decided one or two configurations.

``checksum`` holds, for each of :data:`CHECKED_FIELDS` (what ``toc evaluate``
reads and what the run reports), the first 16 hex digits of the SHA-256 of its
canonical form (:func:`taskcentric.digest.digest`). :func:`read_result` refuses
a file whose checked fields no longer match, naming them: a result edited by
hand is no longer what the run chose. To evaluate hand-chosen configurations on
purpose, delete the ``checksum`` field: a result without one is taken as written
by a person. Either way every configuration is checked: finite numbers
(:func:`parse_configs`), and within the room's bounds when the room is known
(:func:`config_bounds`), naming the field (``configs[0].torso``), the value and
the valid range.
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from taskcentric import __version__
from taskcentric.digest import digest
from taskcentric.errors import InvalidInputError, ModelFileError

# what a checksum covers: everything `toc evaluate` reads, and what the run reports
CHECKED_FIELDS = ("task", "env", "task_source", "env_source", "person", "uncontrollable",
                  "configs", "n_configs", "score", "reachability", "manipulability", "seed",
                  "budget", "method", "version")
FIELD_DIGEST_HEX = 16
# a configuration may lie this far outside the room's bounds [m, rad] (the optimizer's
# fixed-variable window is 1e-9; JSON and degree round trips add rounding)
BOUNDS_TOLERANCE = 1e-6

MAX_RESULT_BYTES = 8 * 1024 * 1024  # a result is a few kB; its run records a few 100 kB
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


def config_from_json(
    d: Mapping[str, Any],
    where: str = "configs[]",
    bounds: Mapping[str, tuple[float, float]] | None = None,
    *,
    source: str | None = None,
) -> dict[str, float]:
    """Back to scene parameter values [m, rad]; every value must be a finite number,
    and within ``bounds`` (parameter -> (lo, hi), e.g. :func:`config_bounds`) if given.

    Errors name the field (``configs[0].torso``), the value and what is valid.
    """
    if not isinstance(d, Mapping):
        raise InvalidInputError(where, d, "a configuration {base: {x, y, theta}, torso, bed}",
                                source=source)
    base = d.get("base")
    if not isinstance(base, Mapping):
        raise InvalidInputError(f"{where}.base", base, "a mapping {x, y, theta} [m, m, rad]",
                                source=source)
    entries = [("base_x", f"{where}.base.x", base.get("x"), "m"),
               ("base_y", f"{where}.base.y", base.get("y"), "m"),
               ("base_theta", f"{where}.base.theta", base.get("theta"), "rad"),
               ("torso", f"{where}.torso", d.get("torso"), "m")]
    bed = d.get("bed")
    if bed is not None:
        if not isinstance(bed, Mapping):
            raise InvalidInputError(f"{where}.bed", bed, "null or {height, head_rest_deg}",
                                    source=source)
        entries += [("bed/height", f"{where}.bed.height", bed.get("height"), "m"),
                    ("bed/head_rest", f"{where}.bed.head_rest_deg", bed.get("head_rest_deg"),
                     "deg")]
    other = d.get("furniture") or {}
    if not isinstance(other, Mapping):
        raise InvalidInputError(f"{where}.furniture", other, "a mapping {parameter: value}",
                                source=source)
    entries += [(str(k), f"{where}.furniture.{k}", v, "") for k, v in other.items()]
    c: dict[str, float] = {}
    for name, field, value, unit in entries:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise InvalidInputError(field, value, f"a number{f' [{unit}]' if unit else ''}",
                                    source=source)
        x = float(value)
        if not math.isfinite(x):
            raise InvalidInputError(field, value, "a finite number", source=source)
        si = math.radians(x) if unit == "deg" else x
        if bounds is not None:
            if name not in bounds:
                raise InvalidInputError(
                    field, value, f"a parameter of this room (it has no {name}; its "
                    f"configuration parameters: {', '.join(bounds)})", source=source)
            lo, hi = bounds[name]
            if not lo - BOUNDS_TOLERANCE <= si <= hi + BOUNDS_TOLERANCE:
                k = 180.0 / math.pi if unit == "deg" else 1.0
                raise InvalidInputError(
                    field, value, f"a value within the room's bounds [{lo * k:.6g}, "
                    f"{hi * k:.6g}]{f' {unit}' if unit else ''}", source=source)
        c[name] = si
    return c


def parse_configs(
    configs: Any,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    *,
    where: str = "configs",
    source: str | None = None,
) -> list[dict[str, float]]:
    """A result's ``configs`` list as scene parameter values, each checked by
    :func:`config_from_json` (``where[i]`` names the i-th in errors)."""
    if not isinstance(configs, list) or not configs:
        raise InvalidInputError(where, configs, "a non-empty list of configurations",
                                source=source)
    return [config_from_json(c, f"{where}[{i}]", bounds, source=source)
            for i, c in enumerate(configs)]


def config_bounds(scene: Any) -> dict[str, tuple[float, float]]:
    """(lo, hi) [m, rad] of every parameter a configuration may set in ``scene``'s room:
    the controllable ones (robot base and torso, furniture) and the fixed ones (lo = hi)."""
    return {name: (float(p.bounds[0]), float(p.bounds[1]))
            for name, p in scene.parameters.items() if p.role in ("controllable", "fixed")}


# ---------------------------------------------------------------------------- files


def result_checksum(result: Mapping[str, Any]) -> dict[str, Any]:
    """The ``checksum`` field of a result: a digest per checked field present."""
    return {"algorithm": "sha256",
            "fields": {f: digest(result[f])[:FIELD_DIGEST_HEX] for f in CHECKED_FIELDS
                       if f in result}}


def write_result(path: str | Path, result: Mapping[str, Any]) -> None:
    """Write ``result`` as JSON with its checksum, atomically (a crash leaves the old file)."""
    from taskcentric.fileio import atomic_write_text

    doc = {k: v for k, v in result.items() if k != "checksum" and not k.startswith("__")}
    doc["checksum"] = result_checksum(doc)
    atomic_write_text(path, json.dumps(doc, indent=2))


def read_result(path: str | Path) -> dict[str, Any]:
    """A result file, checked: JSON, the fields ``toc evaluate`` needs, the checksum
    (if it has one) and finite configurations (their bounds need the room: see
    :func:`~taskcentric.toc.api.evaluate`)."""
    from taskcentric.fileio import read_json
    from taskcentric.schemas.common import validate
    from taskcentric.schemas.result import ResultFile

    p = Path(path)
    if not p.exists():  # anything else (a FIFO, a folder) is refused by read_json
        raise ModelFileError(
            str(p), "no such result file (write one with 'taskcentric toc optimize ... --out DIR')"
        )
    d = read_json(p, kind="result file", max_bytes=MAX_RESULT_BYTES)
    if not isinstance(d, dict):
        raise ModelFileError(str(p), f"a result must be a JSON object, not {type(d).__name__}")
    validate(ResultFile, d, str(p))  # types, units and ranges of what is read back
    check_result_checksum(d, str(p))
    parse_configs(d["configs"], source=str(p))
    check_sources(d, str(p))
    d["__source__"] = str(p)  # where it was read, for messages (not part of the file)
    return d


def check_sources(d: Mapping[str, Any], source: str) -> None:
    """The task, room and person a result names can be loaded, and the task's and room's
    names are the ones the result records (a renamed field is an edited result)."""
    from taskcentric.errors import TaskcentricError
    from taskcentric.models.human import load_person
    from taskcentric.models.room import load_room
    from taskcentric.tasks import load_task

    checks = (("task_source" if d.get("task_source") else "task", d.get("task_source")
               or d["task"], load_task, "task"),
              ("env_source" if d.get("env_source") else "env", d.get("env_source") or d["env"],
               load_room, "env"),
              ("person", d.get("person") or "male_50th", load_person, None))
    for field, value, load, name_field in checks:
        try:
            obj = load(value)
        except TaskcentricError as e:
            raise InvalidInputError(field, value, f"a task, room or person taskcentric can load "
                                    f"({e})", source=source) from None
        if name_field is not None and obj.name != d[name_field]:
            raise InvalidInputError(name_field, d[name_field], f"{obj.name!r}, the name in "
                                    f"{field} ({value})", source=source)


def check_result_checksum(d: Mapping[str, Any], source: str) -> None:
    """Refuse a result whose checked fields changed after it was written (see module doc)."""
    if "checksum" not in d:
        return  # written by a person: evaluated as given
    on_purpose = ('to evaluate hand-chosen configurations on purpose, delete its "checksum" '
                  "field")
    ck = d["checksum"]
    fields = ck.get("fields") if isinstance(ck, Mapping) else None
    if not isinstance(fields, Mapping) or ck.get("algorithm") != "sha256":
        raise ModelFileError(source, f"its checksum field is not one taskcentric writes; "
                                     f"{on_purpose}")
    changed = [f for f, h in fields.items()
               if (digest(d[f])[:FIELD_DIGEST_HEX] if f in d else None) != h]
    if changed:
        raise ModelFileError(
            source, f"{', '.join(changed)} changed after taskcentric wrote this result (its "
            f"checksum does not match: edited by hand or damaged); {on_purpose}, or rerun "
            "'taskcentric toc optimize'")


def file_hash(path: str | Path | None) -> str | None:
    if path is None:
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def version() -> str:
    return __version__


__all__ = ["CHECKED_FIELDS", "check_result_checksum", "config_bounds", "config_from_json",
           "config_to_json", "parse_configs", "read_result", "result_checksum", "write_result"]
