"""What every benchmark script records beside its figures, and how it writes them.

The scripts run as ``python benchmarks/<name>.py``, which puts this folder on the
import path, so they import this module as ``_common``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def machine(load_start: Sequence[float]) -> dict[str, Any]:
    """The load average at the start (``os.getloadavg()`` taken before timing) and now,
    and the CPU count: a loaded machine inflates wall times, so they go with them."""
    return {"load_average": {"start": list(load_start), "end": list(os.getloadavg())},
            "cpus": os.cpu_count()}


def load_line(load_start: Sequence[float]) -> str:
    """One line for the console: the 1-minute load average at the start and now."""
    return (f"load average {load_start[0]:.1f} -> {os.getloadavg()[0]:.1f} on "
            f"{os.cpu_count()} cpus")


def write_json(path: str | Path, record: Mapping[str, Any], indent: int = 2, **dump: Any
               ) -> Path:
    """Write ``record`` as JSON to ``path`` whole or not at all (its folder made), and
    say so on the console."""
    from taskcentric.fileio import atomic_write_text

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(record, indent=indent, **dump) + "\n")
    print(f"wrote {path}")
    return path
