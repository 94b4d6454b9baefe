"""The offline sweep's results on disk: one SQLite file per (task, room, person, budget, seed).

Two tables::

    meta     (key TEXT PRIMARY KEY, value TEXT)    task, env, person, budget, seed,
                                                   version, created
    samples  (key TEXT PRIMARY KEY, params JSON,   one finished TOC optimization per
              result JSON, seconds REAL,           sample of the uncontrollable
              finished TEXT)                       parameters

Every :meth:`ResultStore.put` commits at once (WAL journal), so a run that is
killed loses only the optimizations still in flight; rerunning the same
command skips what is stored. The store refuses to mix runs: reopening it for
another task, room, person, budget or seed is an :class:`InvalidInputError`
naming the file and the field.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from taskcentric import __version__
from taskcentric.errors import InvalidInputError, ModelFileError

# The fields a store is bound to; a resumed run must ask for the same values.
CHECKED_FIELDS = ("task", "env", "person", "budget", "seed", "method")
# a store with samples but no recorded method was written before the method was
# recorded: its samples are the dissertation's TOC
LEGACY_METHOD = "toc"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS samples (
    key TEXT PRIMARY KEY,
    params JSON NOT NULL,
    result JSON NOT NULL,
    seconds REAL,
    finished TEXT NOT NULL
);
"""


@dataclass(frozen=True)
class StoredSample:
    """One finished optimization: ``params`` are the uncontrollable values [m, rad]."""

    key: str
    params: dict[str, float]
    result: dict[str, Any]
    seconds: float | None
    finished: str


class ResultStore:
    """Results of one sweep, keyed by sample key.

    Args:
        path: the SQLite file (created if missing).
        task, env, person, budget, seed, method: what the results are for. Given on a new
            store they are recorded; given on an existing one they must match what
            is recorded. Leave them out to open a store only for reading.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        task: str | None = None,
        env: str | None = None,
        person: str | None = None,
        budget: str | None = None,
        seed: int | None = None,
        method: str | None = None,
    ) -> None:
        self.path = Path(path)
        requested = dict(task=task, env=env, person=person, budget=budget, seed=seed,
                         method=method)
        if not self.path.exists() and all(v is None for v in requested.values()):
            raise ModelFileError(
                str(self.path), "no such result store (create one with 'taskcentric toc build')"
            )
        try:
            self._db = sqlite3.connect(self.path)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.executescript(_SCHEMA)
            self._db.commit()
            cols = [r[1] for r in self._db.execute("PRAGMA table_info(samples)")]
        except sqlite3.DatabaseError as e:
            raise ModelFileError(str(self.path), f"not a taskcentric result store ({e})") from None
        missing = {"key", "params", "result", "seconds", "finished"} - set(cols)
        if missing:
            self._db.close()
            raise ModelFileError(
                str(self.path), f"samples table lacks columns {sorted(missing)}; not a result store"
            )
        if any(v is not None for v in requested.values()):
            try:
                self.check_meta(**requested)
            except InvalidInputError:
                self._db.close()
                raise

    # ------------------------------------------------------------------ meta
    @property
    def meta(self) -> dict[str, str]:
        """What the store is for, as recorded (all values as text)."""
        return dict(self._db.execute("SELECT key, value FROM meta").fetchall())

    def check_meta(
        self,
        *,
        task: str | None = None,
        env: str | None = None,
        person: str | None = None,
        budget: str | None = None,
        seed: int | None = None,
        method: str | None = None,
    ) -> None:
        """Record these fields if the store has none yet; otherwise they must match."""
        requested = {
            k: str(v)
            for k, v in dict(task=task, env=env, person=person, budget=budget, seed=seed,
                             method=method).items()
            if v is not None
        }
        stored = self.meta
        if "task" in stored and "method" not in stored and len(self):
            stored["method"] = LEGACY_METHOD  # samples computed before methods were recorded
        for field in CHECKED_FIELDS:
            if field in requested and field in stored and stored[field] != requested[field]:
                raise InvalidInputError(
                    field,
                    requested[field],
                    f"{stored[field]!r} as stored in this result store (use another --store "
                    "file for another run)",
                    source=str(self.path),
                )
        new = {k: v for k, v in requested.items() if k not in stored}
        if new:
            if "version" not in stored:
                new["version"] = __version__
            if "created" not in stored:
                new["created"] = _now()
            with self._db:
                self._db.executemany("INSERT INTO meta VALUES (?, ?)", sorted(new.items()))

    # ------------------------------------------------------------------ samples
    def put(
        self,
        key: str,
        params: Mapping[str, float],
        result: Mapping[str, Any],
        seconds: float | None = None,
    ) -> None:
        """Store (or replace) one finished optimization; committed before returning."""
        if seconds is None and isinstance(result.get("seconds"), int | float):
            seconds = float(result["seconds"])
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO samples VALUES (?, ?, ?, ?, ?)",
                (key, json.dumps(dict(params)), json.dumps(dict(result)), seconds, _now()),
            )

    def get(self, key: str) -> StoredSample | None:
        row = self._db.execute("SELECT * FROM samples WHERE key = ?", (key,)).fetchone()
        return None if row is None else self._sample(row)

    def delete(self, key: str) -> bool:
        """Forget one sample (it is recomputed on the next run); True if it was stored."""
        with self._db:
            cur = self._db.execute("DELETE FROM samples WHERE key = ?", (key,))
        return cur.rowcount > 0

    def keys(self) -> list[str]:
        return [r[0] for r in self._db.execute("SELECT key FROM samples ORDER BY key")]

    def missing(self, keys: Iterable[str]) -> list[str]:
        """The keys not stored yet, in the order given."""
        have = set(self.keys())
        return [k for k in keys if k not in have]

    def items(self) -> Iterator[tuple[str, StoredSample]]:
        for row in self._db.execute("SELECT * FROM samples ORDER BY key").fetchall():
            s = self._sample(row)
            yield s.key, s

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM samples").fetchone()[0])

    def __contains__(self, key: object) -> bool:
        return (
            self._db.execute("SELECT 1 FROM samples WHERE key = ?", (key,)).fetchone() is not None
        )

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ResultStore({str(self.path)!r})"

    def _sample(self, row: tuple) -> StoredSample:
        key, params, result, seconds, finished = row
        try:
            return StoredSample(key, json.loads(params), json.loads(result), seconds, finished)
        except json.JSONDecodeError as e:
            raise ModelFileError(
                str(self.path), f"sample {key!r} is not valid JSON ({e})"
            ) from None


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
