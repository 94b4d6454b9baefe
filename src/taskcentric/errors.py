"""One error base for everything a user can get wrong, with the data to fix it."""

from __future__ import annotations

import functools
from collections.abc import Iterable


def _rebuild(cls: type, args: tuple, kwargs: dict) -> TaskcentricError:
    return cls(*args, **kwargs)


class TaskcentricError(Exception):
    """Base of every error taskcentric raises for a user's input or environment.

    Picklable with the arguments it was made from (a subclass's ``__init__`` may take
    others than the message), so an error raised in a worker process (local processes,
    a Dask cluster) reaches the caller as itself, its message whole."""

    def __init_subclass__(cls, **kw: object) -> None:
        # record the outermost __init__'s arguments (not by __new__: OSError's __new__
        # would take them as errno and strerror and then ignore __init__'s message)
        super().__init_subclass__(**kw)
        init = cls.__dict__.get("__init__")
        if init is None:
            return

        @functools.wraps(init)
        def recording_init(self, *args: object, **kwargs: object) -> None:
            if "_made_from" not in self.__dict__:
                self._made_from = (args, kwargs)
            init(self, *args, **kwargs)

        cls.__init__ = recording_init  # type: ignore[method-assign]

    def __reduce__(self):  # type: ignore[override]
        args, kwargs = getattr(self, "_made_from", (self.args, {}))
        return (_rebuild, (type(self), args, kwargs), self.__dict__)


class InvalidInputError(TaskcentricError, ValueError):
    """A named input has a value that is not valid.

    Args:
        name: what the input is (a CLI flag, a file field, a parameter name).
        value: the value given.
        expected: what would be valid, in words.
        source: the file the value came from, if any.
        choices: the valid names, if the input is one of a set.
    """

    def __init__(
        self,
        name: str,
        value: object,
        expected: str | None = None,
        *,
        source: str | None = None,
        choices: Iterable[str] | None = None,
    ) -> None:
        self.name = name
        self.value = value
        self.source = source
        self.choices = sorted(choices) if choices is not None else None
        where = f"{source}: " if source else ""
        if self.choices is not None:
            expected = "one of: " + ", ".join(self.choices)
        shown = repr(value)
        if len(shown) > 120:  # never print a huge value (a file, an expanded YAML alias)
            shown = f"{shown[:80]}...{shown[-20:]} ({len(shown)} characters)"
        msg = f"{where}{name} = {shown} is not valid"
        if expected:
            msg += f"; expected {expected}"
        self.expected = expected
        super().__init__(msg)


class UnknownNameError(InvalidInputError, KeyError):
    """A name (task, room, arm, frame, joint...) that does not exist."""

    def __init__(
        self, kind: str, value: str, choices: Iterable[str], *, source: str | None = None
    ) -> None:
        super().__init__(kind, value, source=source, choices=choices)

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return self.args[0]


class ModelFileError(TaskcentricError):
    """A model, room, task or person file cannot be read or is malformed."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{path}: {problem}")


class MissingDependencyError(TaskcentricError, ImportError):
    """An optional dependency is not installed; the message has the pip line."""

    def __init__(self, module: str, extra: str) -> None:
        super().__init__(f"{module} is needed for this feature: pip install 'taskcentric[{extra}]'")


class OutputError(TaskcentricError, OSError):
    """A result cannot be written: the path, and why (no folder, no permission, disk full)."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        TaskcentricError.__init__(self, f"cannot write {path}: {problem}")

    def __str__(self) -> str:
        return self.args[0]


class PlanningError(TaskcentricError):
    """The task planner found no valid plan: no plan exists, it timed out, or a plan is invalid."""
