"""Checks of the command line's arguments, made before any work starts.

Two kinds. Values that need nothing but themselves (a seed, a number of
trials, an output path) are argparse ``type=`` functions: a bad one ends
parsing with exit 2 and one line, ``argument --seed: -1 is not valid; expected
...``. Values that need a model (a joint angle against its limits, a bound
against the room's range) are checked by the functions below, which raise
:class:`~taskcentric.errors.InvalidInputError` naming the flag, the value and
what would be valid; the commands call them before their search or sweep.

Rules (the same for every command that takes the flag):

* ``--seed``: a whole number in ``[0, 2**32 - 1]`` (NumPy's and pycma's seed range).
* counts: ``--trials`` 1..1e6, ``--samples`` 1..1e5, ``--workers`` 1..256,
  ``--robust-samples`` 2..4096, ``--width``/``--height`` 16..4096 pixels.
* every number finite; every output path non-empty.
* comma lists (``--tasks``, ``--envs``, ``--methods``): no empty item, no
  duplicate, every name known.
* bounds (``--bound`` [m, rad], ``--bound-deg`` [deg]): a controllable parameter
  of the room; degrees only for angles; the range must overlap the room's and
  is clipped to it; a radian range reaching beyond the room's by more than 10 %
  of the room's span is refused as degrees given to ``--bound`` (``base_theta=0,90``).
"""

from __future__ import annotations

import argparse
import difflib
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from taskcentric.errors import InvalidInputError

SEED_MAX = 2**32 - 1
# how far (as a share of the room's span) a radian --bound may reach beyond the
# room's range before it is taken for degrees given to the wrong flag
RADIAN_SLACK = 0.1
# a length --bound may reach this many room spans beyond the room's range (it is clipped to
# the room's range; farther than that it is a mistake, not a narrowing)
LENGTH_SLACK = 1.0
FLAG_NOUNS = {"--env": "room", "--envs": "room", "--person": "person", "--robot": "robot",
              "--task": "task"}
ANGULAR_ROBOT = {"base_theta": True, "base_x": False, "base_y": False, "torso": False}
ANGULAR_WORDS = ("yaw", "rotation", "roll", "pitch", "angle", "_deg", "head_rest", "leg_rest")


# ---------------------------------------------------------------------------- argparse types


def _fail(text: str, expected: str) -> argparse.ArgumentTypeError:
    shown = text if len(text) <= 40 else f"{text[:20]}...{text[-8:]} ({len(text)} characters)"
    return argparse.ArgumentTypeError(f"{shown!r} is not valid; expected {expected}")


def int_in(lo: int, hi: int, what: str = "a whole number",
           expected: str | None = None) -> Callable[[str], int]:
    """An argparse type: a whole number in ``[lo, hi]``."""
    expected = expected or f"{what} in [{lo}, {hi}]"

    def parse(text: str) -> int:
        t = text.strip().replace("_", "")
        digits = t.lstrip("+-")
        if not digits.isdigit() or len(digits) > 30:  # int() would take '1_0' and 4300 digits
            raise _fail(text, expected)
        value = int(t)
        if not lo <= value <= hi:
            raise _fail(text, expected)
        return value

    parse.__name__ = "whole number"
    return parse


def float_in(lo: float = -math.inf, hi: float = math.inf,
             what: str = "a finite number") -> Callable[[str], float]:
    """An argparse type: a finite number in ``[lo, hi]``."""
    expected = what if (lo, hi) == (-math.inf, math.inf) else f"{what} in [{lo:g}, {hi:g}]"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise _fail(text, expected) from None
        if not math.isfinite(value) or not lo <= value <= hi:
            raise _fail(text, expected)
        return value

    parse.__name__ = "number"
    return parse


def path_arg(text: str) -> str:
    """An argparse type: a path that is not empty."""
    if not text.strip():
        raise _fail(text, "a path (it is empty)")
    if "\0" in text:
        raise _fail(text, "a path without NUL characters")
    return text


seed_arg = int_in(0, SEED_MAX, "a whole number")
trials_arg = int_in(1, 1_000_000, "a number of trials")
samples_arg = int_in(1, 100_000, "a number of samples")
workers_arg = int_in(1, 256, "a number of processes")
robust_samples_arg = int_in(2, 4096, expected="a number of draws >= 2 and <= 4096")
pixels_arg = int_in(16, 4096, "a size in pixels")
max_configs_arg = int_in(1, 2, expected="1 or 2 configurations")
finite_arg = float_in()


# ---------------------------------------------------------------------------- names


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or ``''``."""
    best = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.5)
    return f" (did you mean {best[0]!r}?)" if best else ""


def unknown(flag: str, name: str, what: str, choices: Iterable[str]) -> InvalidInputError:
    """An unknown name: the flag, the name, the closest valid one and all of them."""
    choices = sorted(choices)
    return InvalidInputError(
        flag, name, f"{what}{did_you_mean(name, choices)}, one of: {', '.join(choices) or 'none'}"
    )


def relabel(e: Exception, given: Mapping[str, str]) -> Exception:
    """An unknown built-in name from a loader, re-raised naming the flag it came from.

    ``given`` maps each flag to the name it gave; ``e`` is returned unchanged when it
    is not about one of them.
    """
    from taskcentric.errors import UnknownNameError

    if isinstance(e, UnknownNameError) and e.source is None and e.choices is not None:
        for flag, name in given.items():
            if e.value == name:
                noun = FLAG_NOUNS.get(flag, "name")
                return unknown(flag, name, f"a built-in {noun} or a {noun} file", e.choices)
    return e


def name_list(text: str, flag: str, *, choices: Sequence[str] | None = None,
              what: str = "a name", at_least: int = 1, example: str = "") -> list[str]:
    """A comma-separated list: no empty item, no duplicate, at least ``at_least``
    items, each in ``choices`` when given."""
    items = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not t for t in items):
        example = example or ",".join((choices or ["a", "b"])[:2])
        raise InvalidInputError(
            flag, text, f"comma-separated names without empty items, e.g. {example}"
        )
    seen: set[str] = set()
    for t in items:
        if t in seen:
            raise InvalidInputError(flag, text, f"each name once ({t!r} is given twice)")
        seen.add(t)
        if choices is not None and t not in choices:
            raise unknown(flag, t, what, choices)
    if len(items) < at_least:
        raise InvalidInputError(flag, text, f"{at_least} or more names, comma separated")
    return items


# ---------------------------------------------------------------------------- numbers


def floats(text: str, n: int, name: str) -> list[float]:
    """``n`` comma-separated finite numbers."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise InvalidInputError(name, text, f"{n} comma-separated numbers") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise InvalidInputError(name, text, f"{n} comma-separated finite numbers")
    return vals


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def check_joints(q: Sequence[float], joints: Sequence, flag: str = "--q") -> None:
    """Each value within its joint's hard limits; continuous joints take any value.

    ``joints`` are :class:`~taskcentric.models.robot.JointDesc` (``hard`` is ``None``
    for a continuous joint).
    """
    for i, (v, j) in enumerate(zip(map(float, q), joints)):
        if j.hard is None:
            continue
        lo, hi = j.hard
        if not lo - 1e-9 <= v <= hi + 1e-9:
            hint = ""
            if abs(v) > 2 * math.pi and lo - 1e-9 <= math.radians(v) <= hi + 1e-9:
                hint = f"; values are radians ({_fmt(v)} deg = {_fmt(math.radians(v))} rad)"
            raise InvalidInputError(
                f"{flag} q{i + 1} ({j.name})", v,
                f"a value within the joint's limits [{_fmt(lo)}, {_fmt(hi)}] rad{hint}",
            )


# ---------------------------------------------------------------------------- parameters


def is_angular(scene, name: str) -> bool:
    """Whether a scene parameter is an angle [rad] (else a length [m])."""
    if name in ANGULAR_ROBOT:
        return ANGULAR_ROBOT[name]
    import mujoco

    try:
        jtype = scene.model.joint(name).type
    except (KeyError, ValueError):
        jtype = None
    if jtype is not None:
        return int(np.ravel(jtype)[0]) != int(mujoco.mjtJoint.mjJNT_SLIDE)
    spec = getattr(scene.room, "parameters", {}).get(name)
    if getattr(spec, "angular", False):
        return True
    tail = name.rsplit("/", 1)[-1]
    return any(w in tail for w in ANGULAR_WORDS)


def _range_text(lo: float, hi: float, angular: bool, degrees: bool) -> str:
    if degrees:
        return f"[{_fmt(math.degrees(lo))}, {_fmt(math.degrees(hi))}] deg"
    return f"[{_fmt(lo)}, {_fmt(hi)}] {'rad' if angular else 'm'}"


def parse_bounds(scene, radians: Sequence[str] | None, degrees: Sequence[str] | None,
                 task_constraints: Mapping[str, Mapping] | None = None
                 ) -> dict[str, tuple[float, float]]:
    """``--bound NAME=LO,HI`` [m, rad] and ``--bound-deg NAME=LO,HI`` [deg] checked
    against ``scene``'s controllable parameters; returns ``name -> (lo, hi)`` [m, rad]
    clipped to the room's range (and to the task's constraint where it has one)."""
    out: dict[str, tuple[float, float]] = {}
    controllable = scene.parameter_names("controllable")
    for flag, items in (("--bound", radians or []), ("--bound-deg", degrees or [])):
        deg = flag == "--bound-deg"
        example = "bed/head_rest=55,75" if deg else "base_y=-1.7,0"
        for item in items:
            if "=" not in item:
                raise InvalidInputError(flag, item, f"NAME=LO,HI, e.g. {example}")
            name, rng = (s.strip() for s in item.split("=", 1))
            if name not in controllable:
                role = scene.parameters[name].role if name in scene.parameters else None
                what = (f"a controllable parameter of room {scene.room.name!r} ({name} is "
                        f"{role} there)" if role else
                        f"a controllable parameter of room {scene.room.name!r}")
                raise unknown(flag, name, what, controllable)
            if name in out:
                raise InvalidInputError(flag, item, f"one bound per parameter ({name} is "
                                                    "bounded twice)")
            angular = is_angular(scene, name)
            if deg and not angular:
                raise InvalidInputError(
                    flag, item, f"an angle; {name} is a length: use --bound {name}=LO,HI [m]"
                )
            lo, hi = floats(rng, 2, f"{flag} {name}")
            if lo > hi:
                raise InvalidInputError(f"{flag} {name}", rng, "LO <= HI")
            if deg:
                lo, hi = math.radians(lo), math.radians(hi)
            rlo, rhi = scene.parameters[name].bounds
            room = _range_text(rlo, rhi, angular, deg)
            slack = RADIAN_SLACK * (rhi - rlo)
            if angular and not deg and (lo < rlo - slack or hi > rhi + slack):
                raise InvalidInputError(
                    f"{flag} {name}", rng,
                    f"radians within the room's {room} (for degrees use --bound-deg {name}={rng})"
                )
            if hi < rlo or lo > rhi:
                raise InvalidInputError(f"{flag} {name}", rng,
                                        f"a range overlapping the room's {room}")
            far = LENGTH_SLACK * (rhi - rlo)  # a length range far beyond the room's: a typo
            if not angular and (lo < rlo - far or hi > rhi + far):
                raise InvalidInputError(f"{flag} {name}", rng,
                                        f"a range within (or near) the room's {room}")
            lo, hi = max(lo, rlo), min(hi, rhi)
            c = (task_constraints or {}).get(name)
            if c is not None:
                clo, chi = c["bounds"]
                if hi < clo or lo > chi:
                    raise InvalidInputError(
                        f"{flag} {name}", rng,
                        f"a range overlapping the task's {_range_text(clo, chi, angular, deg)}"
                    )
            out[name] = (lo, hi)
    return out


def parameter_value(scene, name: str, text: str, flag: str = "--set") -> float:
    """A value for scene parameter ``name`` [m, rad]: finite, within its bounds."""
    if name not in scene.parameters:
        raise unknown(flag, name, f"a parameter of room {scene.room.name!r}", scene.parameters)
    p = scene.parameters[name]
    if p.role == "fixed":
        raise InvalidInputError(flag, name, f"a parameter that is not fixed ({name} is fixed at "
                                            f"{_fmt(p.default)} in room {scene.room.name!r})")
    try:
        v = float(text)
    except ValueError:
        raise InvalidInputError(f"{flag} {name}", text, "a number") from None
    angular = is_angular(scene, name)
    lo, hi = p.bounds
    if not math.isfinite(v) or not lo - 1e-9 <= v <= hi + 1e-9:
        hint = ""
        if angular and math.isfinite(v) and lo <= math.radians(v) <= hi:
            hint = f"; values are radians ({_fmt(v)} deg = {_fmt(math.radians(v))} rad)"
        raise InvalidInputError(f"{flag} {name}", text,
                                f"a value within {_range_text(lo, hi, angular, False)}{hint}")
    return v


# ---------------------------------------------------------------------------- paths


def png_path(text: str, flag: str = "--out") -> Path:
    """A PNG file to write: ends in .png, is not a folder, its folder exists."""
    if not text.strip():
        raise InvalidInputError(flag, text, "a .png file path (it is empty)")
    p = Path(text)
    if p.is_dir() or text.endswith(("/", "\\")):
        raise InvalidInputError(flag, text, "a .png file path (it names a folder)")
    if p.suffix.lower() != ".png":
        raise InvalidInputError(flag, text, f"a file name ending in .png, e.g. {p.name or 'x'}.png")
    folder = p.parent
    if not folder.is_dir():
        raise InvalidInputError(flag, text, f"a path in an existing folder ({folder} is not one)")
    return p


def file_path(text: str, flag: str, kind: str) -> Path:
    """A file to write (or update): not empty, not a folder, in an existing folder."""
    if not text.strip():
        raise InvalidInputError(flag, text, f"a {kind} path (it is empty)")
    p = Path(text)
    if p.is_dir() or text.endswith(("/", "\\")):
        raise InvalidInputError(flag, text, f"a {kind} path (it names a folder)")
    if not p.parent.is_dir():
        raise InvalidInputError(flag, text, f"a path in an existing folder ({p.parent} is not one)")
    return p
