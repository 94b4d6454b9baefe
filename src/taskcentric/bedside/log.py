"""The run's trace: every state change and device command, with simulated and wall time."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class Trace:
    """An append-only list of events; listeners (a web page) get each one as it comes.

    Each event is a dict with ``sim_s`` (simulated time [s]), ``wall_s`` (seconds since
    the trace began), ``kind`` (``state``, ``command``, ``plan``, ``fault``, ``user``,
    ``safety``, ``message``) and the event's fields.
    """

    clock: Callable[[], float]
    events: list[dict[str, Any]] = field(default_factory=list)
    listeners: list[Callable[[dict[str, Any]], None]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._t0 = time.perf_counter()

    def log(self, kind: str, **fields: Any) -> dict[str, Any]:
        event = {"sim_s": round(float(self.clock()), 3),
                 "wall_s": round(time.perf_counter() - self._t0, 4), "kind": kind, **fields}
        self.events.append(event)
        for fn in list(self.listeners):
            fn(event)
        return event

    def of_kind(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e["kind"] == kind]

    def write_jsonl(self, path: str | Path) -> None:
        from taskcentric.fileio import atomic_write_text

        atomic_write_text(path, "".join(json.dumps(e, default=_plain) + "\n"
                                        for e in self.events))


def _plain(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    if hasattr(o, "value"):
        return o.value
    return str(o)
