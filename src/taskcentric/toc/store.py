"""Finished results on disk: one SQLite file per problem, safe to kill, resume and share.

A store holds the results of one :class:`~taskcentric.digest.Problem` (the
offline sweep of ``toc build``, or the Chapter 2 study). Two tables::

    meta     (key TEXT PRIMARY KEY, value TEXT)   schema, kind, digest, one
                                                  component.<name> row per
                                                  component, content.<name>
                                                  (canonical JSON, for messages),
                                                  label.<name>, created; rows =
                                                  hmac-sha256 in a cache's store
    samples  (key TEXT PRIMARY KEY, params JSON,  one finished result per key, with
              result JSON, seconds REAL,          checksum = SHA-256 of the store's
              finished TEXT, checksum TEXT)       digest, key, params and result (a
                                                  cache's: HMAC-SHA256 under its key)

What a store promises, and how it keeps the promise:

* **It serves only the problem it was built for.** Opened with a problem, a
  store records it (a new store) or compares it with the recorded one, and a
  difference is a :class:`~taskcentric.digest.ProblemMismatchError` naming the
  component and the field ("the task differs from what this store was built
  for (goals[0].position[2]: -0.065 stored, -0.07 now); use another --store").
  A store with samples whose meta rows are missing or do not add up to the
  recorded digest, and a store written before digests were recorded, are
  refused: they can no longer say what their samples are for.
* **One writer at a time.** A writing run holds an exclusive advisory lock
  (``flock``) on the sidecar ``<store>.lock``, which names its pid and command.
  A second writer *waits* for it (saying for whom) and then finds the samples
  the first one finished, so two identical builds compute each sample once;
  ``wait=False`` refuses instead (:class:`StoreBusyError`). The kernel drops the
  lock when its holder dies, also by ``kill -9``. Readers do not lock (WAL).
* **Nothing half-written.** A new store is created beside its path (with a rollback
  journal, so a write that fails fails its commit instead of staying behind in a
  WAL file), read back, and only then renamed into place with its meta rows: a
  full disk or a kill while creating leaves no store under its name, and the next
  run starts afresh. Every :meth:`ResultStore.put` commits at once (WAL journal),
  so a killed run loses only the work still in flight and rerunning the same
  command skips what is stored. SQLite's "database or disk is full" and its
  write errors are an :class:`~taskcentric.errors.OutputError` naming the store
  and why (the disk is full, a file-size limit), not "damaged".
* **Damage is found, not served.** A file that is not SQLite, is truncated or
  fails SQLite's ``quick_check`` is a :class:`~taskcentric.errors.ModelFileError`
  naming it, at open or at any later query; a row whose checksum does not match
  (edited by hand, or copied from another store) is refused naming its key and
  how to drop it (it is recomputed on the next run).
* **A cache's store is signed.** Opened with ``key`` (the installation's cache key,
  :mod:`taskcentric.cache_key`), each row's checksum is an HMAC-SHA256 that nobody
  without the key can recompute after an edit; with ``untrusted="rebuild"`` a
  store that fails any check (damaged, another problem, unsigned or wrongly signed
  rows) is deleted under the lock, with a message, and built afresh instead of
  refused.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import sqlite3
import stat
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

from taskcentric.digest import (
    Problem,
    ProblemMismatchError,
    differences,
    keyed_digest,
    sweep_problem,
    text_digest,
)
from taskcentric.errors import ModelFileError, OutputError, TaskcentricError

try:
    import fcntl
except ImportError:  # Windows: no advisory locks; one writer is then the user's care
    fcntl = None  # type: ignore[assignment]

SCHEMA_VERSION = "2"
SAMPLE_COLUMNS = ("key", "params", "result", "seconds", "finished", "checksum")
_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS samples (
    key TEXT PRIMARY KEY,
    params JSON NOT NULL,
    result JSON NOT NULL,
    seconds REAL,
    finished TEXT NOT NULL,
    checksum TEXT NOT NULL
);
"""
REBUILD = "delete it (or use another --store) and rerun to rebuild it"
BUSY_TIMEOUT_S = 30.0  # SQLite's own wait for a reader during a checkpoint
KEYED_ROWS = "hmac-sha256"  # meta 'rows': the rows' checksums are keyed (a cache's store)
# SQLite's extended I/O error codes of a write that failed (a full disk or a size limit)
_WRITE_ERRORS = ("WRITE", "FSYNC", "TRUNCATE", "SHMSIZE", "SHMMAP", "DIR_FSYNC")


class StoreLockedError(ModelFileError):
    """SQLite reports the store busy or locked (another connection in the way): try again."""


class StoreBusyError(TaskcentricError):
    """Another process is writing this store (and the caller chose not to wait)."""

    def __init__(self, path: str, holder: str) -> None:
        self.path = path
        self.holder = holder
        super().__init__(
            f"{path}: being written by {holder}; wait for it to finish, or use another --store"
        )


@dataclass(frozen=True)
class StoredSample:
    """One finished result: ``params`` are the uncontrollable values [m, rad]."""

    key: str
    params: dict[str, float]
    result: dict[str, Any]
    seconds: float | None
    finished: str


# ---------------------------------------------------------------------------- lock

_HELD: set[str] = set()  # lock files this process holds (flock would deadlock on a second)


class StoreLock:
    """Exclusive advisory lock on ``<store>.lock`` for one writing run.

    Args:
        store: the store's path.
        wait: ``True`` waits as long as it takes, ``False`` refuses at once, a
            number waits that many seconds [s] and then refuses.
        notify: called once with a sentence when it has to wait (default: stderr).

    The lock file stays after release: removing it would let a third process lock a
    new file while a second still holds the old one.
    """

    def __init__(
        self,
        store: str | Path,
        *,
        wait: bool | float = True,
        notify: Callable[[str], None] | None = None,
    ) -> None:
        self.store = Path(store)
        self.path = self.store.with_name(self.store.name + ".lock")
        self.wait = wait
        self.notify = notify or (lambda text: print(text, file=sys.stderr, flush=True))
        self._fd: int | None = None

    def acquire(self) -> StoreLock:
        key = os.path.realpath(self.path)
        if key in _HELD:
            raise TaskcentricError(
                f"{self.store}: already open for writing in this process; close it first"
            )
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            from taskcentric.fileio import output_error

            raise output_error(self.path, e) from None
        if fcntl is not None:
            deadline = None if isinstance(self.wait, bool) else time.monotonic() + self.wait
            told = False
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    holder = _holder(fd)
                    if self.wait is False or (deadline is not None and time.monotonic() > deadline):
                        os.close(fd)
                        raise StoreBusyError(str(self.store), holder) from None
                    if not told:
                        self.notify(
                            f"taskcentric: {self.store} is being written by {holder}; "
                            "waiting for it to finish (Ctrl-C to stop)"
                        )
                        told = True
                    time.sleep(0.2)
                except BaseException:
                    os.close(fd)
                    raise
        try:  # who holds it, for a waiting writer's message; a full disk only loses that
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} ({_command()})\n".encode(), 0)
        except OSError:
            pass
        self._fd = fd
        _HELD.add(key)
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        _HELD.discard(os.path.realpath(self.path))
        try:
            os.ftruncate(fd, 0)
        finally:
            os.close(fd)  # closing drops the flock


def _holder(fd: int) -> str:
    try:
        text = os.pread(fd, 4096, 0).decode(errors="replace").strip()
    except OSError:
        text = ""
    return text or "another process"


def _command() -> str:
    argv = [Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python", *sys.argv[1:]]
    return shlex.join(argv)[:300]


# ---------------------------------------------------------------------------- store


class ResultStore:
    """Results of one problem, keyed by sample key.

    Args:
        path: the SQLite file.
        problem: what the results are for (e.g. :func:`~taskcentric.digest.sweep_problem`;
            ``task``, ``env``, ``budget``, ``seed`` and optionally ``person``, ``method``
            and ``max_configs`` are a shorthand for a sweep's). Given, the store is opened
            for writing: it is created if missing (bound to ``problem``), or must have
            been built for ``problem``; the writer lock is held until :meth:`close`.
            Left out, the store must exist and is opened for reading only, bound to
            what it records (:attr:`problem`).
        wait: what a writer does when another process writes the store (see
            :class:`StoreLock`).
        legacy_ok: read a store written before problems were recorded (no digest,
            no checksums) as it is; reading only, for reports on old studies.
        key: a cache's key (:func:`~taskcentric.cache_key.installation_key`): rows are
            signed with it (HMAC-SHA256) and must carry its signature.
        untrusted: what a writer does with an existing store that fails a check
            (damaged, built for another problem, rows unsigned or wrongly signed):
            ``"refuse"`` it (a user's store: they decide), or ``"rebuild"`` it (a
            cache: it is deleted, saying why on stderr, and made afresh).

    Raises:
        ModelFileError: no such store (reading), not a store, damaged, truncated,
            a row that fails its checksum, meta rows missing or inconsistent, or a
            store from before digests were recorded.
        ProblemMismatchError: opened for another problem.
        StoreBusyError: another process writes it and ``wait`` ran out.
        OutputError: it cannot be written (the disk is full, a file-size limit, no
            permission), naming the file.
    """

    def __init__(
        self,
        path: str | Path,
        problem: Problem | None = None,
        *,
        wait: bool | float = True,
        legacy_ok: bool = False,
        task: str | None = None,
        env: str | None = None,
        person: str = "male_50th",
        budget: str | None = None,
        seed: int | None = None,
        method: str = "toc_robust",
        max_configs: int = 2,
        key: bytes | None = None,
        untrusted: Literal["refuse", "rebuild"] = "refuse",
    ) -> None:
        if task is not None or env is not None:
            if problem is not None or None in (task, env, budget, seed):
                raise TaskcentricError(
                    "give a problem, or task, env, budget and seed (a sweep's problem)")
            problem = sweep_problem(task, env, person=person, budget=budget, method=method,
                                    max_configs=max_configs, seed=seed)
        self.path = Path(path)
        self.writable = problem is not None
        self._key = key
        if untrusted not in ("refuse", "rebuild"):
            raise TaskcentricError(f"untrusted={untrusted!r}: 'refuse' or 'rebuild'")
        self.problem: Problem | None = None
        self._legacy = False
        self._select = _SELECT
        self._db: sqlite3.Connection | None = None
        self._lock: StoreLock | None = None
        if legacy_ok and problem is not None:
            raise TaskcentricError("legacy_ok opens a store for reading only; give no problem")
        try:
            if problem is None:
                self._open_for_reading(legacy_ok)
            else:
                self._lock = StoreLock(self.path, wait=wait).acquire()
                try:
                    self._open_for_writing(problem)
                except (ModelFileError, ProblemMismatchError) as e:
                    if untrusted != "rebuild" or isinstance(e, StoreLockedError):
                        raise
                    self._discard(e)
                    self._open_for_writing(problem)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ opening
    def _open_for_reading(self, legacy_ok: bool) -> None:
        if not self.path.exists():
            raise ModelFileError(
                str(self.path), "no such result store (create one with 'taskcentric toc build')"
            )
        self._connect(writer=False)
        self._check_file()
        meta = self.meta
        if legacy_ok and "schema" not in meta:
            self._legacy = True
            self._select = _SELECT_LEGACY
            return
        self.problem = self._recorded_problem(meta)
        if self.problem is None:
            raise ModelFileError(
                str(self.path), "records no problem (it was never written by a taskcentric run)"
            )
        self._check_signed(meta)
        self.verify()

    def _open_for_writing(self, problem: Problem) -> None:
        if not self.path.exists():
            self._create(problem)
        self._connect(writer=True)
        self._check_file()
        recorded = self._recorded_problem(self.meta)
        if recorded is None:  # an empty store without meta: bind it
            self._record(problem)
            recorded = self._recorded_problem(self.meta)
        assert recorded is not None
        self.problem = recorded
        self.check(problem)
        self._check_signed(self.meta)
        self.verify()

    def _check_signed(self, meta: Mapping[str, str]) -> None:
        """A store opened with a key must say its rows are keyed; one whose rows are
        keyed cannot be checked without the key."""
        keyed = meta.get("rows") == KEYED_ROWS
        if self._key is not None and not keyed:
            raise ModelFileError(str(self.path), "its rows are not signed with this "
                                                 "installation's cache key: it was not "
                                                 "written into this cache by taskcentric")
        if self._key is None and keyed:
            raise ModelFileError(str(self.path), "is a cache's store: its rows are signed "
                                                 "with its installation's key, which cannot "
                                                 "be checked here")

    def _discard(self, why: TaskcentricError) -> None:
        """Delete an untrusted store (under the writer lock), saying why on stderr."""
        self._close_db()
        self.problem = None
        print(f"taskcentric: not trusting {self.path} ({_reason(why, self.path)}); "
              "deleting it and building it afresh", file=sys.stderr, flush=True)
        for p in _sqlite_files(self.path):
            try:
                p.unlink(missing_ok=True)
            except OSError as e:
                from taskcentric.fileio import output_error

                raise output_error(p, e) from None

    def _connect(self, *, writer: bool) -> None:
        try:
            mode = os.stat(self.path).st_mode
        except OSError:
            mode = None
        if mode is not None and not stat.S_ISREG(mode):  # a FIFO would hang SQLite's read
            raise ModelFileError(
                str(self.path), "is not a regular file (a folder, a FIFO or a device); "
                "expected a result store (an SQLite file)")
        if self.path.is_file() and self.path.stat().st_size == 0:
            raise ModelFileError(
                str(self.path), f"is empty (0 bytes): truncated, not a result store; {REBUILD}"
            )
        uri = self.path.resolve().as_uri()
        try:
            try:
                # rw even to read: the last connection to close removes the -wal and -shm
                # files (a read-only one leaves them beside the store)
                self._db = sqlite3.connect(
                    f"{uri}?mode=rw", uri=True, timeout=BUSY_TIMEOUT_S, isolation_level=None
                )
            except sqlite3.OperationalError:
                if writer:
                    raise
                self._db = sqlite3.connect(
                    f"{uri}?mode=ro", uri=True, timeout=BUSY_TIMEOUT_S, isolation_level=None
                )
            if writer:
                self._q("PRAGMA journal_mode=WAL")
        except sqlite3.Error as e:
            raise self._sqlite_error(e) from None

    def _check_file(self) -> None:
        problems = [r[0] for r in self._q("PRAGMA quick_check").fetchall()]
        if problems != ["ok"]:
            raise ModelFileError(
                str(self.path), f"is damaged (SQLite quick_check: {problems[0]}); {REBUILD}"
            )
        tables = {r[0] for r in self._q("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not {"meta", "samples"} <= tables:
            if not tables:
                return  # an empty SQLite file (a writer adds the tables)
            raise ModelFileError(
                str(self.path), f"has tables {sorted(tables)}, not meta and samples; not a store"
            )
        cols = [r[1] for r in self._q("PRAGMA table_info(samples)")]
        if "checksum" not in cols and set(cols) >= set(SAMPLE_COLUMNS[:5]):
            return  # written before checksums: _recorded_problem says so
        missing = set(SAMPLE_COLUMNS) - set(cols)
        if missing:
            raise ModelFileError(
                str(self.path), f"samples table lacks columns {sorted(missing)}; not a result store"
            )

    def _create(self, problem: Problem) -> None:
        """A new store, bound to ``problem``, renamed into place complete (under the lock).

        The temporary store uses a rollback journal: a write that fails (a full disk)
        fails the commit, where in WAL mode the rows could stay in the WAL file, which
        the rename would leave behind. It is read back before it is renamed.
        """
        d = self.path.parent
        for stale in d.glob(f".{self.path.name}.new-*"):  # left by a run killed while creating
            stale.unlink(missing_ok=True)
        tmp = d / f".{self.path.name}.new-{os.getpid()}"
        rows = _meta_rows(problem, keyed=self._key is not None)
        try:
            db = sqlite3.connect(tmp, isolation_level=None)
            try:
                db.execute("PRAGMA journal_mode=DELETE")
                db.execute("PRAGMA synchronous=FULL")
                db.execute("BEGIN IMMEDIATE")
                for stmt in _SCHEMA.strip().split(";"):
                    if stmt.strip():
                        db.execute(stmt)
                db.executemany("INSERT INTO meta VALUES (?, ?)", rows)
                db.execute("COMMIT")
            finally:
                db.close()
            check = sqlite3.connect(f"{tmp.resolve().as_uri()}?mode=ro", uri=True)
            try:
                ok = check.execute("PRAGMA quick_check").fetchone()[0] == "ok"
                n = check.execute("SELECT COUNT(*) FROM meta").fetchone()[0]
            finally:
                check.close()
            if not ok or n != len(rows):
                raise OutputError(str(self.path), "the new store did not read back whole "
                                                  "(is the disk full or failing?)")
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        except OSError as e:
            _remove(_sqlite_files(tmp))
            if isinstance(e, OutputError):
                raise
            from taskcentric.fileio import output_error

            raise output_error(self.path, e) from None
        except sqlite3.Error as e:
            _remove(_sqlite_files(tmp))
            raise self._sqlite_error(e) from None
        except BaseException:
            _remove(_sqlite_files(tmp))
            raise

    def _record(self, problem: Problem) -> None:
        """Bind a store with no meta rows; race-free (IMMEDIATE, OR IGNORE, re-read)."""
        self._q("BEGIN IMMEDIATE")
        try:
            for stmt in _SCHEMA.strip().split(";"):
                if stmt.strip():
                    self._q(stmt)
            if int(self._q("SELECT COUNT(*) FROM samples").fetchone()[0]):
                raise ModelFileError(
                    str(self.path),
                    "has finished samples but no record of what they are for (its meta rows "
                    f"are gone); it can no longer say what it holds: {REBUILD}",
                )
            self._q("DELETE FROM meta")  # partial rows of an empty store: nothing to keep
            self._db.executemany("INSERT OR IGNORE INTO meta VALUES (?, ?)",
                                 _meta_rows(problem, keyed=self._key is not None))
            self._q("COMMIT")
        except BaseException:
            self._q("ROLLBACK")
            raise

    def _recorded_problem(self, meta: Mapping[str, str]) -> Problem | None:
        """The problem the meta rows record; None for no meta rows on an empty store."""
        n = len(self)
        if not meta and not n:
            return None
        if not meta:
            raise ModelFileError(
                str(self.path),
                f"has {n} finished samples but no record of what they are for (its meta rows "
                f"are gone); it can no longer say what it holds: {REBUILD}",
            )
        if "schema" not in meta or "checksum" not in self._columns():
            raise ModelFileError(
                str(self.path),
                "was written by an older taskcentric that did not record a digest of what its "
                f"samples are for, so it cannot be trusted for this run; {REBUILD}",
            )
        if meta["schema"] != SCHEMA_VERSION:
            raise ModelFileError(
                str(self.path),
                f"store schema {meta['schema']!r}; this taskcentric reads {SCHEMA_VERSION!r}; "
                + REBUILD,
            )
        comps = {k.removeprefix("component."): v for k, v in meta.items()
                 if k.startswith("component.")}
        contents: dict[str, Any] = {}
        for k, v in meta.items():
            if k.startswith("content."):
                try:
                    contents[k.removeprefix("content.")] = json.loads(v)
                except json.JSONDecodeError:
                    pass  # only used to word a mismatch
        labels = {k.removeprefix("label."): v for k, v in meta.items() if k.startswith("label.")}
        problem = Problem(meta.get("kind", ""), comps, contents, labels)
        if not n and (meta.get("digest") != problem.digest or not comps):
            return None  # partial meta rows of an empty store: rebound by a writer
        if "digest" not in meta or not comps or meta.get("kind") is None:
            missing = [k for k in ("kind", "digest") if k not in meta] or ["component rows"]
            raise ModelFileError(
                str(self.path),
                f"has {n} finished samples but its meta rows are incomplete (missing: "
                f"{', '.join(missing)}); it can no longer say what they are for: {REBUILD}",
            )
        if meta["digest"] != problem.digest:
            raise ModelFileError(
                str(self.path),
                "its meta rows do not add up to its recorded digest (rows lost or edited); it "
                f"can no longer say what its {n} samples are for: {REBUILD}",
            )
        return problem

    def _columns(self) -> list[str]:
        return [r[1] for r in self._q("PRAGMA table_info(samples)")]

    # ------------------------------------------------------------------ problem
    @property
    def meta(self) -> dict[str, str]:
        """The meta rows as recorded (all values as text)."""
        tables = {r[0] for r in self._q("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if "meta" not in tables:
            return {}
        return dict(self._q("SELECT key, value FROM meta").fetchall())

    def check(self, problem: Problem, *, fix: str = "use another --store") -> None:
        """Refuse, saying what differs, unless this store was built for ``problem``."""
        if self.problem is None:
            raise TaskcentricError(f"{self.path}: records no problem (opened as a legacy store)")
        if self.problem.digest != problem.digest:
            raise ProblemMismatchError(
                str(self.path), differences(self.problem, problem), "this store", fix
            )

    # ------------------------------------------------------------------ samples
    def put(
        self,
        key: str,
        params: Mapping[str, float],
        result: Mapping[str, Any],
        seconds: float | None = None,
    ) -> None:
        """Store (or replace) one finished result; committed before returning."""
        self._check_writable()
        if seconds is None and isinstance(result.get("seconds"), int | float):
            seconds = float(result["seconds"])
        p_text, r_text = json.dumps(dict(params)), json.dumps(dict(result))
        self._q(
            "INSERT OR REPLACE INTO samples VALUES (?, ?, ?, ?, ?, ?)",
            (key, p_text, r_text, seconds, _now(), self._checksum(key, p_text, r_text)),
        )

    def get(self, key: str) -> StoredSample | None:
        row = self._q(self._select + " WHERE key = ?", (key,)).fetchone()
        return None if row is None else self._sample(row)

    def delete(self, key: str) -> bool:
        """Forget one sample (it is recomputed on the next run); True if it was stored."""
        self._check_writable()
        return self._q("DELETE FROM samples WHERE key = ?", (key,)).rowcount > 0

    def keys(self) -> list[str]:
        return [r[0] for r in self._q("SELECT key FROM samples ORDER BY key")]

    def missing(self, keys: Iterable[str]) -> list[str]:
        """The keys not stored yet, in the order given."""
        have = set(self.keys())
        return [k for k in keys if k not in have]

    def items(self) -> Iterator[tuple[str, StoredSample]]:
        for row in self._q(self._select + " ORDER BY key").fetchall():
            s = self._sample(row)
            yield s.key, s

    def damaged(self) -> list[str]:
        """Keys of the rows whose checksum does not match their content."""
        if self._legacy:
            return []
        rows = self._q("SELECT key, params, result, checksum FROM samples ORDER BY key")
        return [k for k, p, r, c in rows.fetchall() if c != self._checksum(k, p, r)]

    def verify(self) -> None:
        """Refuse if any row fails its checksum (hand-edited, damaged or copied in)."""
        bad = self.damaged()
        if bad:
            raise self._damaged_row(bad[0], len(bad))

    def __len__(self) -> int:
        tables = {r[0] for r in self._q("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if "samples" not in tables:
            return 0
        return int(self._q("SELECT COUNT(*) FROM samples").fetchone()[0])

    def __contains__(self, key: object) -> bool:
        return self._q("SELECT 1 FROM samples WHERE key = ?", (key,)).fetchone() is not None

    def _close_db(self) -> None:
        if self._db is not None:
            try:
                self._db.close()
            except sqlite3.Error:
                pass
            self._db = None

    def close(self) -> None:
        self._close_db()
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ResultStore({str(self.path)!r})"

    # ------------------------------------------------------------------ internals
    def _q(self, sql: str, args: tuple = ()) -> sqlite3.Cursor:
        """One statement; SQLite's errors become a ModelFileError naming the file."""
        if self._db is None:
            raise TaskcentricError(f"{self.path}: the store is closed")
        try:
            return self._db.execute(sql, args)
        except sqlite3.Error as e:
            raise self._sqlite_error(e) from None

    def _sqlite_error(self, e: sqlite3.Error) -> TaskcentricError:
        """SQLite's error as ours: a write that failed is an OutputError (a full disk, a
        size limit), busy a StoreLockedError, anything else damage, all naming the file."""
        text = str(e)
        name = str(getattr(e, "sqlite_errorname", "") or "")
        if name == "SQLITE_FULL" or "database or disk is full" in text:
            return OutputError(str(self.path), f"the disk is full (SQLite: {text})")
        if name.startswith("SQLITE_IOERR_") and name.removeprefix("SQLITE_IOERR_") in (
                _WRITE_ERRORS):
            return OutputError(str(self.path), _write_failure(self.path, f"{text}, {name}"))
        if "locked" in text or "busy" in text:
            return StoreLockedError(str(self.path), f"is busy ({text}); try again")
        if "unable to open" in text:
            return ModelFileError(str(self.path), f"cannot be opened ({text})")
        return ModelFileError(
            str(self.path), f"is damaged or not a taskcentric result store ({text}); {REBUILD}"
        )

    def _damaged_row(self, key: str, n: int) -> ModelFileError:
        more = f" ({n - 1} more rows too)" if n > 1 else ""
        sql = f"DELETE FROM samples WHERE key = '{key}'"
        return ModelFileError(
            str(self.path),
            f"sample {key!r} does not match its checksum{more}: edited by hand, damaged or "
            f"copied from another store. Drop it and rerun the same command to recompute it: "
            f'sqlite3 {shlex.quote(str(self.path))} "{sql}"',
        )

    def _checksum(self, key: str, params: str, result: str) -> str:
        digest = self.problem.digest if self.problem is not None else ""
        text = f"{digest}\n{key}\n{params}\n{result}"
        if self._key is not None:
            return f"{KEYED_ROWS}:{keyed_digest(self._key, text)}"
        return text_digest(text)

    def _check_writable(self) -> None:
        if not self.writable:
            raise TaskcentricError(
                f"{self.path}: opened for reading; open it with its problem to write"
            )

    def _sample(self, row: tuple) -> StoredSample:
        key, params, result, seconds, finished, checksum = row
        if not self._legacy and checksum != self._checksum(key, params, result):
            raise self._damaged_row(key, 1)
        try:
            return StoredSample(key, json.loads(params), json.loads(result), seconds, finished)
        except (json.JSONDecodeError, TypeError) as e:
            raise ModelFileError(
                str(self.path), f"sample {key!r} is not valid JSON ({e})"
            ) from None


def _meta_rows(problem: Problem, *, keyed: bool = False) -> list[tuple[str, str]]:
    rows = [("schema", SCHEMA_VERSION), ("kind", problem.kind), ("digest", problem.digest),
            ("created", _now())]
    if keyed:
        rows.append(("rows", KEYED_ROWS))
    rows += [(f"component.{k}", v) for k, v in problem.components.items()]
    rows += [(f"content.{k}", json.dumps(v)) for k, v in problem.contents.items()]
    rows += [(f"label.{k}", v) for k, v in problem.labels.items()]
    return rows


_SELECT = "SELECT key, params, result, seconds, finished, checksum FROM samples"
# a store from before checksums (read with legacy_ok)
_SELECT_LEGACY = "SELECT key, params, result, seconds, finished, NULL FROM samples"


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _sqlite_files(path: Path) -> list[Path]:
    """A database and the journal, WAL and shared-memory files SQLite keeps beside it."""
    return [path] + [path.with_name(path.name + s) for s in ("-journal", "-wal", "-shm")]


def _remove(paths: Iterable[Path]) -> None:
    for p in paths:
        try:
            p.unlink(missing_ok=True)
        except OSError:
            pass


def _reason(e: TaskcentricError, path: Path) -> str:
    text = str(e)
    return text.removeprefix(f"{path}: ")


def _write_failure(path: Path, sqlite_says: str) -> str:
    """Why writing ``path`` failed, as far as can be told: a file-size limit, a full disk."""
    try:
        import resource

        limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
        if limit != resource.RLIM_INFINITY:
            return (f"a file-size limit (ulimit -f) of {limit} bytes stops it growing "
                    f"(SQLite: {sqlite_says})")
    except (ImportError, OSError, ValueError):
        pass
    try:
        if shutil.disk_usage(path.parent).free < 1024 * 1024:
            return f"the disk is full (SQLite: {sqlite_says})"
    except OSError:
        pass
    return f"writing it failed: the disk may be full or failing (SQLite: {sqlite_says})"
