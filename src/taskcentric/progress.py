"""A small progress line on stderr for long runs (no dependency, throttled)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``Progress(total, label)``; call ``update(done, note)``; ``close()`` at the end.

    On a terminal the line is redrawn in place; otherwise a line is printed at
    most every ``interval`` seconds, so logs of cluster jobs stay short.
    """

    def __init__(
        self, total: int | None, label: str, *, enabled: bool = True, interval: float | None = None
    ) -> None:
        self.total = total
        self.label = label
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.interval = interval if interval is not None else (0.2 if self.tty else 10.0)
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._shown = False

    def update(self, done: int, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < self.interval and (self.total is None or done < self.total):
            return
        self._last = now
        el = now - self.t0
        if self.total:
            frac = min(done / self.total, 1.0)
            bar = "#" * int(24 * frac) + "-" * (24 - int(24 * frac))
            eta = el / frac - el if frac > 0 else 0.0
            text = f"{self.label} [{bar}] {done}/{self.total} {el:5.1f}s eta {eta:4.0f}s {note}"
        else:
            text = f"{self.label} {done} {el:5.1f}s {note}"
        if self.tty:
            sys.stderr.write("\r\x1b[2K" + text)
        else:
            sys.stderr.write(text + "\n")
        sys.stderr.flush()
        self._shown = True

    def close(self) -> None:
        if self.enabled and self.tty and self._shown:
            sys.stderr.write("\n")
            sys.stderr.flush()
