"""Run one fuzz input in-process and say what happened.

Every generated input is a :class:`Case`: a command line (``argv``, possibly with
``{FILE}`` standing for a file the case brings along in ``files``) or a call of a
loader on such a file, and an expectation known by construction: ``invalid``
(the input breaks the documented domain), ``valid`` (an unmodified built-in, or
a change that stays in the domain) or ``any`` (no claim either way; only a
traceback or a hang is a failure).

:func:`run_case` runs it and :func:`verdict` compares the outcome with the
expectation:

==================  ===========================================================
outcome             meaning
==================  ===========================================================
``clean_error``     exit 2 and stderr is one line starting ``taskcentric`` that
                    names the input (the flag or the file); for a loader, a
                    ``TaskcentricError`` whose one-line message names the file
``messy_error``     exit 2 (or a TaskcentricError) whose message is not one line
                    or does not name the input
``accepted``        exit 0 (or the loader returned)
``reached_work``    validation passed and the expensive part began (a seam in
                    :data:`SEAMS` was called): counts as accepted
``traceback``       an exception escaped (not a TaskcentricError), "Traceback"
                    on stderr, or exit 3 (the CLI's internal-error last resort)
``hang``            the per-input timeout (``TASKCENTRIC_FUZZ_TIMEOUT`` s) hit
``other_exit``      any other exit code
==================  ===========================================================

Failure classes (:func:`verdict`): ``traceback``, ``hang``, ``silent_accept``
(an invalid input accepted or reaching the work), ``false_reject`` (a valid
input refused), ``messy_error``, ``other_exit``.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import itertools
import os
import shlex
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

os.environ.setdefault("MUJOCO_GL", "egl")

Expect = Literal["invalid", "valid", "any"]
OUTCOMES = ("clean_error", "messy_error", "accepted", "reached_work", "traceback", "hang",
            "other_exit")
FAILURES = ("traceback", "hang", "silent_accept", "false_reject", "messy_error", "other_exit")

TIMEOUT_S = float(os.environ.get("TASKCENTRIC_FUZZ_TIMEOUT", "30"))
FILE = "{FILE}"  # placeholder in argv for the case's file


# ---------------------------------------------------------------------------- cases


@dataclass(frozen=True)
class Case:
    """One generated input.

    Attributes:
        suite: where it belongs, e.g. ``cli:fk`` or ``file:task`` (counted per suite).
        argv: the command line, ``{FILE}`` for the case's file; ``None`` for a loader call.
        loader: for a loader call, the format (``task``, ``person``, ...) whose loader
            reads the file.
        content: the file's bytes (for ``{FILE}`` or the loader), if any.
        suffix: the file's name ending (``.yaml``, ``.json``, ...).
        expect: ``invalid``, ``valid`` or ``any``.
        names: what an error message must mention (any one of them); the file's path is
            always accepted for a case with a file.
        note: the mutation, in words (for reproducers).
    """

    suite: str
    expect: Expect
    argv: tuple[str, ...] | None = None
    loader: str | None = None
    content: bytes | None = field(default=None, repr=False)
    suffix: str = ".yaml"
    names: tuple[str, ...] = ()
    note: str = ""

    def describe(self, path: str | None = None) -> str:
        """A reproducer: the command line or the loader call, and the mutation."""
        shown = path or f"FILE{self.suffix}"
        if self.argv is not None:
            text = "taskcentric " + " ".join(
                shlex.quote(a.replace(FILE, shown)) for a in self.argv
            )
        else:
            text = f"load {self.loader}({shown})"
        if self.note:
            text += f"   # {self.note}"
        return text


@dataclass
class Outcome:
    """What one run did."""

    outcome: str
    code: int | None
    stdout: str
    stderr: str
    detail: str = ""  # exception type and message, the seam reached, ...
    seconds: float = 0.0
    path: str | None = None  # where the case's file was written


@dataclass(frozen=True)
class Verdict:
    ok: bool
    failure: str | None  # one of FAILURES
    outcome: Outcome
    case: Case

    def report(self, width: int = 400) -> str:
        o = self.outcome
        seen = o.stderr.strip() or o.detail or " ".join(o.stdout.split())
        seen = seen if len(seen) <= width else seen[: width - 3] + "..."
        return (f"[{self.failure or 'ok'}] expected {self.case.expect}, got {o.outcome} "
                f"(exit {o.code}): {self.case.describe(o.path)}\n    -> {seen}")


# ---------------------------------------------------------------------------- seams


class ReachedWork(BaseException):  # noqa: N818 - a signal, not an error
    """Raised by a seam: validation passed and the expensive part began.

    A BaseException, so that no ``except Exception`` in the code under test (the
    CLI's last-resort handler, a worker pool's error capture) can swallow it.
    """


class Hang(BaseException):  # noqa: N818
    """Raised by the alarm when a case runs longer than its timeout."""


# (module, attribute path, what begins there). Each is replaced by a function that
# raises ReachedWork; the CLI's validation must have finished before any of them.
SEAMS: tuple[tuple[str, str, str], ...] = (
    ("taskcentric.toc.search", "TocSearch.run", "a CMA-ES run"),
    ("taskcentric.toc.scoring", "TocScorer.score_configs", "scoring configurations"),
    ("taskcentric.toc.robust", "RobustToc.run", "the robust refinement"),
    ("taskcentric.toc.sweep", "run_jobs", "the sweep's or study's jobs"),
    ("taskcentric.evaluation.capability_map", "cached", "building a capability map"),
)


class FakeRenderer:
    """Stands in for ``mujoco.Renderer``: a blank image at once, no GL context.

    Rendering is not what is fuzzed; what happens before it (the arguments, the
    scene) and after it (writing the PNG) is.
    """

    def __init__(self, model: Any, height: int = 240, width: int = 320, **_: Any) -> None:
        import mujoco
        import numpy as np

        self._shape = (int(height), int(width), 3)
        self._np = np
        self.scene = mujoco.MjvScene(model, maxgeom=2000)

    def update_scene(self, *args: Any, **kwargs: Any) -> None:
        pass

    def render(self) -> Any:
        return self._np.zeros(self._shape, dtype=self._np.uint8)

    def close(self) -> None:
        pass

    def __enter__(self) -> FakeRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _resolve(module: str, attr: str) -> tuple[Any, str]:
    obj: Any = importlib.import_module(module)
    parts = attr.split(".")
    for p in parts[:-1]:
        obj = getattr(obj, p)
    if not hasattr(obj, parts[-1]):
        raise AttributeError(f"fuzz seam {module}.{attr} no longer exists; update SEAMS")
    return obj, parts[-1]


@contextlib.contextmanager
def work_seams() -> Iterator[list[str]]:
    """Install the seams and the fake renderer; yields the list of seams reached."""
    import mujoco

    reached: list[str] = []
    saved: list[tuple[Any, str, Any]] = []

    def make(what: str, qualname: str) -> Callable[..., Any]:
        def seam(*args: Any, **kwargs: Any) -> Any:
            reached.append(qualname)
            raise ReachedWork(f"{what} ({qualname})")

        return seam

    try:
        for module, attr, what in SEAMS:
            owner, name = _resolve(module, attr)
            saved.append((owner, name, owner.__dict__[name] if isinstance(owner, type)
                          else getattr(owner, name)))
            setattr(owner, name, make(what, f"{module}.{attr}"))
        saved.append((mujoco, "Renderer", mujoco.Renderer))
        mujoco.Renderer = FakeRenderer  # type: ignore[misc]
        yield reached
    finally:
        for owner, name, value in reversed(saved):
            setattr(owner, name, value)


# ---------------------------------------------------------------------------- running


@contextlib.contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def on_alarm(signum: int, frame: Any) -> None:
        raise Hang(f"no answer within {seconds:g} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


_counter = itertools.count()


class Workspace:
    """A folder the cases run in (their cwd) and write their files to, one fresh path each."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.files = self.root / "cases"
        self.files.mkdir(exist_ok=True)

    def write(self, content: bytes, suffix: str) -> str:
        # a fresh path per case: the loaders cache by path (functools.cache)
        path = self.files / f"c{next(_counter):07d}{suffix}"
        path.write_bytes(content)
        return str(path)

    @contextlib.contextmanager
    def cwd(self) -> Iterator[None]:
        old = os.getcwd()
        os.chdir(self.root)
        try:
            yield
        finally:
            os.chdir(old)


def _exc_text(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
    msg = str(e)
    msg = msg if len(msg) <= 300 else msg[:297] + "..."
    return f"{type(e).__name__}: {msg}{where}"


def _one_line_naming(text: str, names: Sequence[str], prefix: str | None) -> bool:
    lines = [ln for ln in text.strip().splitlines()]
    if len(lines) != 1:
        return False
    line = lines[0]
    if prefix is not None and not line.startswith(prefix):
        return False
    return not names or any(n and n in line for n in names)


def _names(case: Case, path: str | None) -> list[str]:
    names = list(case.names)
    if path is not None:
        names += [path, Path(path).name]
    return names


def run_cli(case: Case, ws: Workspace, timeout: float = TIMEOUT_S) -> Outcome:
    """Run ``taskcentric.cli.main(argv)`` with captured output and classify it."""
    from taskcentric.cli import main

    path = ws.write(case.content, case.suffix) if case.content is not None else None
    assert case.argv is not None
    argv = [a.replace(FILE, path) if path else a for a in case.argv]
    out, err = io.StringIO(), io.StringIO()
    code: int | None = None
    kind, detail = "exit", ""
    t0 = time.perf_counter()
    with ws.cwd(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            with _alarm(timeout):
                try:
                    code = main(argv)
                except SystemExit as e:
                    code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
                    if not isinstance(e.code, int | None):
                        err.write(str(e.code) + "\n")
        except ReachedWork as e:
            kind, detail = "reached", str(e)
        except Hang as e:
            kind, detail = "hang", str(e)
        except BaseException as e:  # noqa: BLE001 - anything escaping main is the finding
            kind, detail = "exception", _exc_text(e)
    seconds = time.perf_counter() - t0
    stdout, stderr = out.getvalue(), err.getvalue()
    if kind == "reached":
        outcome = "reached_work"
    elif kind == "hang":
        outcome = "hang"
    elif kind == "exception" or "Traceback (most recent call last)" in stderr or code == 3:
        outcome = "traceback"
    elif code == 0:
        outcome = "accepted"
    elif code == 2:
        outcome = ("clean_error" if _one_line_naming(stderr, _names(case, path), "taskcentric")
                   else "messy_error")
    else:
        outcome = "other_exit"
    return Outcome(outcome, code, stdout, stderr, detail, seconds, path)


def _loaders() -> dict[str, Callable[[str], Any]]:
    from taskcentric.models.human import load_person
    from taskcentric.models.robot import load_robot
    from taskcentric.models.room import load_room
    from taskcentric.tasks import load_task
    from taskcentric.toc.lookup import ConfigLookup
    from taskcentric.toc.result import read_result

    return {
        "task": load_task,
        "person": load_person,
        "room": load_room,
        "robot": load_robot,
        "result": read_result,
        "lookup": ConfigLookup.load,
    }


def run_loader(case: Case, ws: Workspace, timeout: float = TIMEOUT_S) -> Outcome:
    """Call the format's loader on the case's file and classify what it did."""
    from taskcentric.errors import TaskcentricError

    assert case.loader is not None and case.content is not None
    path = ws.write(case.content, case.suffix)
    fn = _loaders()[case.loader]
    t0 = time.perf_counter()
    detail, outcome = "", "accepted"
    try:
        with ws.cwd(), _alarm(timeout):
            fn(path)
    except Hang as e:
        outcome, detail = "hang", str(e)
    except TaskcentricError as e:
        detail = str(e)
        outcome = ("clean_error" if _one_line_naming(detail, _names(case, path), None)
                   else "messy_error")
    except BaseException as e:  # noqa: BLE001
        outcome, detail = "traceback", _exc_text(e)
    return Outcome(outcome, 2 if "error" in outcome else 0, "", "", detail,
                   time.perf_counter() - t0, path)


def run_case(case: Case, ws: Workspace, timeout: float = TIMEOUT_S) -> Outcome:
    return run_cli(case, ws, timeout) if case.argv is not None else run_loader(case, ws, timeout)


def verdict(case: Case, outcome: Outcome) -> Verdict:
    o = outcome.outcome
    failure: str | None
    if o in ("traceback", "hang", "messy_error", "other_exit"):
        failure = o
    elif o in ("accepted", "reached_work"):
        failure = "silent_accept" if case.expect == "invalid" else None
    else:  # clean_error
        failure = "false_reject" if case.expect == "valid" else None
    return Verdict(failure is None, failure, outcome, case)


def check(case: Case, ws: Workspace) -> Verdict:
    """Run and judge one case."""
    return verdict(case, run_case(case, ws))


# ---------------------------------------------------------------------------- tallies


@dataclass
class Tally:
    """Counts per suite and outcome, and the first reproducers of each failure class."""

    keep: int = 5
    counts: dict[str, dict[str, int]] = field(default_factory=dict)
    failures: dict[str, list[Verdict]] = field(default_factory=dict)
    failure_counts: dict[str, dict[str, int]] = field(default_factory=dict)
    seconds: float = 0.0

    def add(self, v: Verdict) -> None:
        suite = v.case.suite
        key = v.failure or ("accepted_valid" if v.outcome.outcome in ("accepted", "reached_work")
                            else "clean_error")
        row = self.counts.setdefault(suite, {})
        row[key] = row.get(key, 0) + 1
        row["total"] = row.get("total", 0) + 1
        self.seconds += v.outcome.seconds
        if v.failure:
            fc = self.failure_counts.setdefault(v.failure, {})
            fc[suite] = fc.get(suite, 0) + 1
            kept = self.failures.setdefault(v.failure, [])
            if sum(1 for k in kept if k.case.suite == suite) < self.keep:
                kept.append(v)

    @property
    def total(self) -> int:
        return sum(r["total"] for r in self.counts.values())

    def by_outcome(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for row in self.counts.values():
            for k, n in row.items():
                if k != "total":
                    out[k] = out.get(k, 0) + n
        return out

    def n_failures(self) -> int:
        return sum(n for k, n in self.by_outcome().items() if k in FAILURES)


def summarize(verdicts: Sequence[Verdict]) -> Mapping[str, int]:
    t = Tally()
    for v in verdicts:
        t.add(v)
    return t.by_outcome()


if __name__ == "__main__":  # pragma: no cover - a quick manual check
    ws = Workspace(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("/tmp/fuzz_ws"))
    with work_seams():
        for argv in (["fk", "--q", "0,0,0,-1,0,-1,0"], ["fk", "--q", "nan"]):
            print(check(Case("cli:fk", "any", tuple(argv)), ws).report())
