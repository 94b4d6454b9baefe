"""Digests of what decides a result: the parsed task, room, person, robot and the settings.

A store of sweep results, a lookup fitted on one and a study's store are each
bound to a :class:`Problem`: the SHA-256 digest of every input that decides
their contents. A digest is taken of the *parsed* objects the loaders return
(:class:`~taskcentric.tasks.spec.TaskSpec`, :class:`~taskcentric.models.room.Room`,
:class:`~taskcentric.models.human.PersonProfile`,
:class:`~taskcentric.models.robot.RobotDesc`), not of file text, through
:func:`canonical`, a JSON form in which

* floats are written exactly (``repr`` round-trips), integral values as integers
  (so ``1`` and ``1.0`` in a file are one value) and ``-0.0`` as ``0``;
* dataclasses are their fields in declared order, with the class name; mappings
  keep their order (a room's parameter order decides the search's variable
  order); tuples and lists are lists; numpy arrays their nested lists;
* fields named in :data:`NOT_DECISIVE` (``source``: where the file was read from,
  ``description``: free text no computation reads) are left out, so moving or
  commenting a file does not invalidate what was computed from it.

Reformatting a YAML file (spacing, comments, flow or block style, quoting, key
order inside a goal) therefore keeps the digest; editing a goal, a weight, a
bound, a sigma or a body dimension changes it.

A problem is compared component by component (:func:`differences`), so a
refusal can say what changed ("the task differs ...: goals[0].position[2]
-0.065 stored, -0.07 now").
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import hmac
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import PurePath
from typing import Any

import numpy as np

from taskcentric import __version__
from taskcentric.errors import TaskcentricError

NOT_DECISIVE = frozenset({"source", "description"})
DIGEST_HEX = 64  # full SHA-256

# how a difference in each component is named in messages
COMPONENT_WORDS = {
    "task": "the task",
    "room": "the room",
    "person": "the person",
    "robot": "the robot",
    "budget": "the budget",
    "method": "the method",
    "max_configs": "the maximum number of configurations (--max-configs)",
    "seed": "the seed",
    "version": "the taskcentric version",
    "rooms": "the rooms",
    "tasks": "the tasks",
    "methods": "the methods",
    "trials": "the number of trials",
}


# ---------------------------------------------------------------------------- canonical form


def canonical(obj: Any) -> Any:
    """A JSON-able form of ``obj`` that is equal exactly when the content is equal.

    Raises ``TypeError`` for a value it does not know how to write (a function,
    an open file, a MuJoCo model): better refused than digested by identity.
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        if math.isfinite(obj) and obj == int(obj) and abs(obj) < 2**63:
            return int(obj)  # 1.0 and 1 are one value; -0.0 is 0
        return float(obj)
    if isinstance(obj, np.generic):
        return canonical(obj.item())
    if isinstance(obj, np.ndarray):
        return canonical(obj.tolist())
    if isinstance(obj, enum.Enum):
        return canonical(obj.value)
    if isinstance(obj, PurePath):
        return str(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {"__type__": type(obj).__name__}
        for f in dataclasses.fields(obj):
            if f.name not in NOT_DECISIVE:
                out[f.name] = canonical(getattr(obj, f.name))
        return out
    if hasattr(obj, "model_dump") and not isinstance(obj, type):  # a pydantic model
        dumped = {k: v for k, v in obj.model_dump().items() if k not in NOT_DECISIVE}
        return {"__type__": type(obj).__name__, **canonical(dumped)}
    if isinstance(obj, Mapping):
        return {_key(k): canonical(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [canonical(v) for v in obj]
    if isinstance(obj, set | frozenset):
        return sorted((canonical(v) for v in obj), key=_dumps)
    raise TypeError(f"cannot digest a {type(obj).__name__}: {obj!r:.80}")


def _key(k: Any) -> str:
    return k if isinstance(k, str) else _dumps(canonical(k))


def _dumps(tree: Any) -> str:
    return json.dumps(tree, separators=(",", ":"), ensure_ascii=True, allow_nan=True)


def canonical_json(obj: Any) -> str:
    """The canonical form of ``obj`` as compact JSON text (what is hashed)."""
    return _dumps(canonical(obj))


def digest(obj: Any) -> str:
    """SHA-256 (hex) of the canonical form of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()


def text_digest(text: str) -> str:
    """SHA-256 (hex) of a text, e.g. a stored row."""
    return hashlib.sha256(text.encode()).hexdigest()


def keyed_digest(key: bytes, text: str) -> str:
    """HMAC-SHA256 (hex) of a text under ``key``: only a holder of the key can make one
    (a cache's checksums: see :mod:`taskcentric.cache_key`)."""
    return hmac.new(key, text.encode(), hashlib.sha256).hexdigest()


# ---------------------------------------------------------------------------- problems


@dataclass(frozen=True)
class Problem:
    """What a store, a lookup or a study is for.

    Attributes:
        kind: ``toc_sweep`` or ``chapter2_study``.
        components: name -> value, in order; a content component (task, room,
            ...) holds the digest of its canonical form, a setting (budget,
            seed, ...) its value as text.
        contents: name -> canonical form, for the content components (recorded
            so that a mismatch can say which field changed).
        labels: what the user called the inputs (built-in names or file paths);
            not part of the digest (moving a file keeps it).
    """

    kind: str
    components: Mapping[str, str]
    contents: Mapping[str, Any] = field(default_factory=dict, compare=False)
    labels: Mapping[str, str] = field(default_factory=dict, compare=False)

    @property
    def digest(self) -> str:
        """The overall digest: of the kind and every component (by name)."""
        return digest({"kind": self.kind, "components": dict(sorted(self.components.items()))})

    def to_json(self, *, with_contents: bool = True) -> dict[str, Any]:
        out: dict[str, Any] = {
            "kind": self.kind,
            "digest": self.digest,
            "components": dict(self.components),
            "labels": dict(self.labels),
        }
        if with_contents:
            out["contents"] = dict(self.contents)
        return out

    @classmethod
    def from_json(cls, d: Any) -> Problem:
        """Back from :meth:`to_json`; ``ValueError`` if it is not one or its digest is wrong."""
        if not isinstance(d, Mapping) or not isinstance(d.get("components"), Mapping):
            raise ValueError("not a problem record (no 'components')")
        comps = d["components"]
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in comps.items()):
            raise ValueError("problem components must be text")
        p = cls(
            str(d.get("kind", "")),
            dict(comps),
            dict(d.get("contents") or {}),
            {str(k): str(v) for k, v in (d.get("labels") or {}).items()},
        )
        if d.get("digest") != p.digest:
            raise ValueError("the recorded digest does not match the recorded components")
        return p


def sweep_problem(
    task: str,
    env: str,
    *,
    person: str = "male_50th",
    robot: str = "pr2",
    budget: str,
    method: str,
    max_configs: int,
    seed: int,
    pair_start: str = "sides",
) -> Problem:
    """The problem of one TOC optimization per sample (``toc build`` / :func:`run_sweep`).

    ``task``, ``env``, ``person``, ``robot`` are built-in names or file paths; they
    are loaded (so an unknown name or a bad file fails here, naming it) and
    digested by content.
    """
    contents = {name: canonical(obj) for name, obj in load_inputs(task, env, person, robot).items()}
    components = {name: digest(tree) for name, tree in contents.items()}
    components |= {
        "budget": str(budget),
        "method": str(method),
        "max_configs": str(int(max_configs)),
        "seed": str(int(seed)),
        "version": __version__,
    }
    if pair_start != "sides":  # the default leaves older stores' digests as they were
        components["pair_start"] = str(pair_start)
    labels = {"task": _label(task), "env": _label(env), "person": _label(person),
              "robot": _label(robot)}
    return Problem("toc_sweep", components, contents, labels)


def _label(source: str) -> str:
    """A built-in name as given; a file as its absolute path (so that a lookup queried
    from another folder re-reads the same file)."""
    text = str(source)
    p = PurePath(text)
    if (text.endswith((".yaml", ".yml")) or "/" in text) and not p.is_absolute():
        from pathlib import Path

        if Path(text).is_file():
            return str(Path(text).resolve())
    return text


def load_inputs(task: str, env: str, person: str, robot: str) -> dict[str, Any]:
    """The parsed task, room, person and robot of a problem, by component name."""
    return {name: load_input(name, source)
            for name, source in (("task", task), ("room", env), ("person", person),
                                 ("robot", robot))}


def load_input(component: str, source: str) -> Any:
    """One parsed input (``task``, ``room``, ``person`` or ``robot``) from a name or path."""
    if component == "task":
        from taskcentric.tasks import load_task

        return load_task(source)
    if component == "room":
        from taskcentric.models.room import load_room

        return load_room(source)
    if component == "person":
        from taskcentric.models.human import load_person

        return load_person(source)
    if component == "robot":
        from taskcentric.models.robot import load_robot

        return load_robot(source)
    raise ValueError(f"no input component {component!r}")


# the label (what the user called it) of each input component
INPUT_LABELS = {"task": "task", "room": "env", "person": "person", "robot": "robot"}


def current_problem(recorded: Problem) -> Problem:
    """``recorded`` with each input component re-digested from its label as it reads now,
    and the version of this taskcentric.

    An input whose label no longer resolves (a file moved or deleted) keeps its
    recorded digest: it cannot be compared, and what was built from it carries its
    own checksum.
    """
    from taskcentric.errors import TaskcentricError

    components = dict(recorded.components)
    contents = dict(recorded.contents)
    for name, label in INPUT_LABELS.items():
        if name not in components or label not in recorded.labels:
            continue
        try:
            tree = canonical(load_input(name, recorded.labels[label]))
        except (TaskcentricError, OSError):
            continue
        components[name] = digest(tree)
        contents[name] = tree
    if "version" in components:
        components["version"] = __version__
    return Problem(recorded.kind, components, contents, recorded.labels)


# ---------------------------------------------------------------------------- differences


@dataclass(frozen=True)
class Difference:
    """One component that differs; ``detail`` says where and how, in words."""

    component: str
    detail: str

    def sentence(self, what: str) -> str:
        words = COMPONENT_WORDS.get(self.component, f"the {self.component}")
        return f"{words} differs from what {what} was built for ({self.detail})"


def differences(stored: Problem, wanted: Problem) -> list[Difference]:
    """The components in which ``wanted`` differs from ``stored``, in component order."""
    out: list[Difference] = []
    if stored.kind != wanted.kind:
        out.append(Difference("kind", f"{stored.kind!r} stored, {wanted.kind!r} now"))
    names = list(stored.components) + [n for n in wanted.components if n not in stored.components]
    for name in names:
        a, b = stored.components.get(name), wanted.components.get(name)
        if a == b:
            continue
        if a is None or b is None:
            out.append(Difference(name, "not recorded" if a is None else "no longer part of it"))
        elif name in stored.contents and name in wanted.contents:
            where = first_difference(stored.contents[name], wanted.contents[name])
            out.append(Difference(name, where or f"digest {a[:12]} stored, {b[:12]} now"))
        elif len(a) == DIGEST_HEX and len(b) == DIGEST_HEX:
            out.append(Difference(name, f"digest {a[:12]} stored, {b[:12]} now"))
        else:
            out.append(Difference(name, f"{a!r} stored, {b!r} now"))
    return out


def first_difference(a: Any, b: Any, path: str = "") -> str | None:
    """Where two canonical forms first differ, as ``path: A stored, B now``; None if equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            sub = f"{path}.{k}" if path else str(k)
            if k not in b:
                return f"{sub}: present before, missing now"
            if k not in a:
                return f"{sub}: missing before, {_short(b[k])} now"
            found = first_difference(a[k], b[k], sub)
            if found:
                return found
        if list(a) != list(b):
            return f"{path or 'keys'}: order {list(a)} stored, {list(b)} now"
        return None
    if isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b)):
            found = first_difference(x, y, f"{path}[{i}]")
            if found:
                return found
        if len(a) != len(b):
            return f"{path or 'list'}: {len(a)} entries stored, {len(b)} now"
        return None
    if _dumps(a) == _dumps(b):
        return None
    return f"{path or 'value'}: {_short(a)} stored, {_short(b)} now"


def _short(v: Any, n: int = 60) -> str:
    text = _dumps(v)
    return text if len(text) <= n else text[: n - 3] + "..."


class ProblemMismatchError(TaskcentricError):
    """A store or lookup was built for another problem; ``differences`` says how.

    Args:
        path: the store or lookup file.
        found: the differing components.
        what: "this store", "this lookup".
        fix: what to do, e.g. "use another --store".
    """

    def __init__(self, path: str, found: Sequence[Difference], what: str, fix: str) -> None:
        self.path = path
        self.differences = tuple(found)
        text = "; ".join(d.sentence(what) for d in found) or f"{what} was built for another problem"
        super().__init__(f"{path}: {text}; {fix}")
