"""Building blocks of the file schemas, and one way to report a validation error.

Every schema is a :class:`FileModel`: unknown keys are refused (a typo such as
``quaternion:`` for ``quaternion_xyzw`` must not fall back to a default),
numbers are real numbers (not strings, not booleans, finite), and units and
sane ranges are part of the field types below. :func:`validate` turns the
first problem pydantic finds into an :class:`~taskcentric.errors.InvalidInputError`
whose message names the file, the field path (``goals[3].quaternion_xyzw``),
the value (shortened) and what would be valid, with the closest valid name
when a name was misspelt.
"""

from __future__ import annotations

import difflib
import math
import types
import typing
from collections.abc import Iterable
from typing import Annotated, Any, TypeVar

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
)

from taskcentric.errors import InvalidInputError

# ---------------------------------------------------------------------------- field types

MAX_LENGTH_M = 20.0  # no room, robot or person dimension is longer
MAX_TEXT = 10_000

Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
"""A finite number (an int or a float; not a string, not a boolean)."""


def bounded(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
            unit: str = "") -> Any:
    """A finite number in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``); ``unit`` for docs."""
    kw: dict[str, float] = {}
    if lo is not None:
        kw["gt" if lo_open else "ge"] = lo
    if hi is not None:
        kw["le"] = hi
    desc = f"[{unit}]" if unit else None
    return Annotated[float, Strict(), Field(allow_inf_nan=False, description=desc, **kw)]


Length = bounded(0.0, MAX_LENGTH_M, lo_open=True, unit="m")
"""A length > 0 and at most 20 m."""
Coordinate = bounded(-MAX_LENGTH_M, MAX_LENGTH_M, unit="m")
"""A position coordinate within 20 m of the origin."""
Sigma = bounded(0.0, None, unit="m or rad")
"""A standard deviation >= 0."""
Count = Annotated[int, Strict(), Field(ge=0)]


def _exactly(n: int, what: str) -> Any:
    def check(v: object) -> object:
        if not isinstance(v, list | tuple) or len(v) != n:
            raise ValueError(f"a list of {n} {what}")
        return v

    return BeforeValidator(check)


def vec(n: int, item: Any = Finite, what: str = "numbers") -> Any:
    """A list of exactly ``n`` items (numbers by default)."""
    return Annotated[list[item], Field(min_length=n, max_length=n), _exactly(n, what)]


Vec3 = vec(3, Coordinate)
"""``[x, y, z]`` [m], each within 20 m."""


def _ordered(v: list[float]) -> list[float]:
    if v[0] > v[1]:
        raise ValueError(f"[lo, hi] with lo <= hi (got lo {v[0]:g} > hi {v[1]:g})")
    return v


Pair = Annotated[list[Finite], Field(min_length=2, max_length=2), _exactly(2, "numbers [lo, hi]"),
                 AfterValidator(_ordered)]
"""``[lo, hi]`` with ``lo <= hi``."""


def _nonzero_quat(v: list[float]) -> list[float]:
    norm = math.sqrt(sum(x * x for x in v))
    if not norm > 1e-6:
        raise ValueError("a quaternion [x, y, z, w] of non-zero norm (it is normalized)")
    return v


Quaternion = Annotated[
    list[bounded(-1e3, 1e3)], Field(min_length=4, max_length=4),
    _exactly(4, "numbers [x, y, z, w]"), AfterValidator(_nonzero_quat)
]
"""``[x, y, z, w]``, any non-zero norm (normalized when read)."""


def _printable(v: str) -> str:
    if any(ord(c) < 32 and c not in "\t\n" for c in v):
        raise ValueError("text without control characters")
    return v


Name = Annotated[str, Strict(), Field(min_length=1, max_length=100), AfterValidator(_printable)]
"""A non-empty name of at most 100 characters."""
Text = Annotated[str, Strict(), Field(max_length=MAX_TEXT), AfterValidator(_printable)]
"""Free text of at most 10,000 characters."""


def one_of(value: str, choices: Iterable[str], what: str = "") -> str:
    """``value`` if it is one of ``choices``; else a ValueError suggesting the closest."""
    choices = list(choices)
    if value in choices:
        return value
    raise ValueError(expected_name(value, choices, what))


def expected_name(value: object, choices: Iterable[str], what: str = "") -> str:
    """'one of: a, b, c' with '(did you mean x?)' when ``value`` is close to a choice."""
    choices = sorted(choices)
    text = f"{what + ' ' if what else ''}one of: {', '.join(choices)}"
    if isinstance(value, str):
        close = difflib.get_close_matches(value, choices, n=1, cutoff=0.6)
        if close:
            text += f" (did you mean {close[0]!r}?)"
    return text


class FileModel(BaseModel):
    """A mapping in a user's file: unknown keys refused, values checked as typed."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False,
                              use_attribute_docstrings=True)


M = TypeVar("M", bound=BaseModel)

UNION_TAGS: set[str] = set()
"""Tags of the discriminated unions (room object types, parameter roles, shape types):
pydantic puts the tag into an error's location; field paths leave it out."""


# ---------------------------------------------------------------------------- errors


class _Shown:
    """A value shown in an error message: its repr, shortened (never a huge string)."""

    def __init__(self, value: object, limit: int = 60) -> None:
        if isinstance(value, dict | list) and len(value) > 8:
            text = f"<{type(value).__name__} of {len(value)} items>"
        else:
            try:
                text = repr(value)
            except Exception:  # noqa: BLE001 - a value whose repr fails is still shown
                text = f"<{type(value).__name__}>"
        self.text = text if len(text) <= limit else text[: limit - 3] + "..."

    def __repr__(self) -> str:
        return self.text


def field_path(loc: Iterable[int | str]) -> str:
    """``('goals', 3, 'quaternion_xyzw')`` -> ``goals[3].quaternion_xyzw``."""
    out = ""
    for i, part in enumerate(loc):
        # pydantic's markers, not fields: a union's tag follows the field or index that
        # holds the union, never comes first (a participant's top-level `wheelchair`
        # field is a field, though `wheelchair` also tags a room's object)
        if part == "[key]" or (i > 0 and part in UNION_TAGS):
            continue
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "<top level>"


def _unwrap(tp: Any) -> list[Any]:
    """The model classes a field annotation can hold (through list, dict, Optional...)."""
    origin = typing.get_origin(tp)
    if origin is Annotated:
        return _unwrap(typing.get_args(tp)[0])
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    if origin in (list, tuple, dict, typing.Union, types.UnionType) or origin is not None:
        args = typing.get_args(tp)
        if origin is dict:
            args = args[1:]
        return [m for a in args for m in _unwrap(a)]
    return []


def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    current: list[type[BaseModel]] = [model]
    for part in loc:
        if isinstance(part, int):
            continue
        if part in UNION_TAGS and len(current) > 1:  # the member of a union the tag names
            tagged = [m for m in current
                      if any(typing.get_args(f.annotation) == (part,)
                             for f in m.model_fields.values())]
            current = tagged or current
            continue
        nxt: list[type[BaseModel]] = []
        for m in current:
            f = m.model_fields.get(str(part))
            if f is not None:
                nxt += _unwrap(f.annotation)
        if not nxt:  # a dict key (a parameter name, a joint name): stay with its value types
            continue
        current = nxt
    return current[0] if len(current) == 1 else None


def _expected(err: dict, model: type[BaseModel]) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    loc = tuple(err["loc"])
    if kind == "missing":
        return "a value (the field is required)"
    if kind == "extra_forbidden":
        parent = _model_at(model, loc[:-1])
        if parent is None:
            return "no such field"
        names = list(parent.model_fields)
        text = expected_name(str(loc[-1]), names, "valid fields:")
        return "no such field; " + text.replace("valid fields: one of:", "valid fields:")
    if kind in ("float_type", "float_parsing", "int_from_float"):
        return "a number"
    if kind in ("int_type", "int_parsing"):
        return "a whole number"
    if kind == "finite_number":
        return "a finite number"
    if kind in ("string_type", "str_type"):
        return "text"
    if kind == "bool_type":
        return "true or false"
    if kind in ("list_type", "tuple_type"):
        return "a list"
    if kind in ("dict_type", "model_type", "model_attributes_type"):
        return "a mapping of fields"
    if kind == "greater_than":
        return f"a number > {ctx.get('gt')}"
    if kind == "greater_than_equal":
        return f"a number >= {ctx.get('ge')}"
    if kind == "less_than":
        return f"a number < {ctx.get('lt')}"
    if kind == "less_than_equal":
        return f"a number <= {ctx.get('le')}"
    if kind == "string_too_short":
        return "non-empty text" if ctx.get("min_length") == 1 else (
            f"text of at least {ctx.get('min_length')} characters")
    if kind == "string_too_long":
        return f"text of at most {ctx.get('max_length')} characters"
    if kind in ("too_short", "too_long"):
        lo, hi = ctx.get("min_length"), ctx.get("max_length")
        field = ctx.get("field_type", "List").lower()
        if kind == "too_short" and field == "string":
            return "non-empty text"
        if kind == "too_long" and field == "string":
            return f"text of at most {hi} characters"
        n = lo if kind == "too_short" else hi
        if lo is not None and lo == hi:
            return f"a list of exactly {lo} items"
        return f"a list of at {'least' if kind == 'too_short' else 'most'} {n} items"
    if kind == "union_tag_invalid":
        tags = [t.strip().strip("'") for t in str(ctx.get("expected_tags", "")).split(",")]
        return expected_name(ctx.get("tag"), [t for t in tags if t])
    if kind == "literal_error":
        expected = str(ctx.get("expected", ""))
        choices = [c.strip().strip("'") for c in expected.replace(" or ", ",").split(",")]
        return expected_name(err.get("input"), [c for c in choices if c])
    if kind in ("value_error", "assertion_error"):
        msg = str(ctx.get("error", err["msg"]))
        return msg.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    return err["msg"][0].lower() + err["msg"][1:]


def validation_error(exc: ValidationError, source: str, model: type[BaseModel],
                     prefix: str = "") -> InvalidInputError:
    """The first problem of ``exc`` as one line: file, field path, value, what is valid."""
    errors = exc.errors(include_url=False)
    # a misspelt key shows up twice: as an unknown field and as a missing one; the
    # unknown field (with its closest valid name) is the one to report
    errors.sort(key=lambda e: e["type"] != "extra_forbidden")
    err = errors[0]
    loc = tuple(err["loc"])
    if err["type"] == "union_tag_not_found":  # the key that says which kind is missing
        err = {**err, "type": "missing",
               "loc": (*loc, str((err.get("ctx") or {}).get("discriminator", "type")).strip("'"))}
        loc = tuple(err["loc"])
    elif err["type"] == "union_tag_invalid":  # name the key and its value, not the mapping
        ctx = err.get("ctx") or {}
        err = {**err, "input": ctx.get("tag"),
               "loc": (*loc, str(ctx.get("discriminator", "type")).strip("'"))}
        loc = tuple(err["loc"])
    value = "<missing>" if err["type"] == "missing" else err.get("input")
    if err["type"] == "extra_forbidden" or (loc and loc[-1] == "[key]"):
        value = loc[-2 if loc[-1] == "[key]" else -1] if loc else value
    shown: Any = value if value == "<missing>" else _Shown(value)
    expected = _expected(err, model)
    if len(errors) > 1:
        expected += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    path = field_path(loc)
    name = f"{prefix}{path}" if prefix and path != "<top level>" else (prefix.rstrip(".") or path)
    out = InvalidInputError(name, shown, expected, source=source)
    if err["type"] == "extra_forbidden":  # say it plainly: the key is not one of the fields
        fields = expected.removeprefix("no such field; ")
        out.args = (f"{source}: {name} is not a field here; {fields}",)
    elif shown == "<missing>":
        out.args = (out.args[0].replace("'<missing>'", "<missing>"),)
    return out


def validate(model: type[M], data: object, source: str) -> M:
    """``model.model_validate(data)``; a problem raises :func:`validation_error`'s error."""
    if not isinstance(data, dict):
        kind = "empty" if data is None else f"a {type(data).__name__}"
        raise InvalidInputError("<top level>", _Shown(data), f"a mapping of fields (the file is "
                                f"{kind})", source=source)
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise validation_error(e, source, model) from None
    except RecursionError:
        raise InvalidInputError("<top level>", _Shown(data), "a file nested less deeply",
                                source=source) from None
