"""Reading users' files and writing results safely.

Every file taskcentric reads from a user goes through :func:`read_text` (a size
limit, strict UTF-8) and, for YAML, :func:`load_yaml`: a safe loader that
refuses anchors and aliases (a 1 KB "billion laughs" file would otherwise
expand into gigabytes once printed or validated), duplicate keys (YAML keeps
the last one silently), nesting deeper than :data:`MAX_DEPTH`, and numbers
too large for a float. Every problem is a :class:`~taskcentric.errors.ModelFileError`
naming the file, the line and what would be valid.

Every file taskcentric writes goes through :func:`atomic_write_bytes` /
:func:`atomic_write_text` or :func:`atomic_output`: the data go to a temporary
file in the same folder, are flushed to disk and then renamed over the target,
so a crash, a kill or a full disk leaves either the old file or the new one,
never a partial file that looks complete. An ``OSError`` (no such folder, no
permission, disk full) becomes a :class:`~taskcentric.errors.OutputError`
naming the path.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from taskcentric.errors import ModelFileError, OutputError

MAX_FILE_BYTES = 4 * 1024 * 1024  # the largest built-in file is ~20 KB
MAX_DEPTH = 32  # nesting of mappings and lists
MAX_NUMBER_DIGITS = 30  # longer integer literals are refused (a float holds ~17)


def is_file(path: str | os.PathLike[str]) -> bool:
    """``Path(path).is_file()``, False instead of an error for a name the system cannot
    even look up (too long, a NUL byte)."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def read_text(path: str | os.PathLike[str], *, kind: str = "file",
              max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of ``path``; a missing, unreadable, huge or non-UTF-8 file is refused.

    ``kind`` names the file in messages ("task file", "room file", ...).
    """
    p = Path(path)
    try:
        size = p.stat().st_size
        if p.is_dir():
            raise ModelFileError(str(p), f"is a folder; expected a {kind}")
        if size > max_bytes:
            raise ModelFileError(
                str(p), f"is {size / 1e6:.1f} MB; a {kind} is at most {max_bytes / 1e6:.0f} MB"
            )
        data = p.read_bytes()
    except FileNotFoundError:
        raise ModelFileError(str(p), f"no such {kind}") from None
    except OSError as e:
        raise ModelFileError(str(p), f"cannot read this {kind}: {e.strerror or e}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise ModelFileError(
            str(p), f"is not UTF-8 text (byte {e.start}, line {line}); save it as UTF-8"
        ) from None


class _Loader(yaml.SafeLoader):
    """SafeLoader without aliases and duplicate keys, with a depth limit."""

    def compose_node(self, parent: Any, index: Any) -> Any:  # type: ignore[override]
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.MarkedYAMLError(
                None, None,
                "anchors and aliases (&name / *name) are not supported in taskcentric files; "
                "write the values out", event.start_mark,
            )  # fmt: skip
        event = self.peek_event()
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            raise yaml.MarkedYAMLError(
                None, None,
                f"anchors (&{anchor}) are not supported in taskcentric files; write the values out",
                event.start_mark,
            )  # fmt: skip
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.MarkedYAMLError(
                    None, None, f"nesting deeper than {MAX_DEPTH} levels", event.start_mark
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    out: dict = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.MarkedYAMLError(
                None, None, "a mapping key must be a plain value", key_node.start_mark
            ) from None
        if key in out:
            raise yaml.MarkedYAMLError(
                None, None, f"duplicate key {_short(key)}", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


def _construct_int(loader: _Loader, node: yaml.ScalarNode) -> int:
    text = str(node.value).replace("_", "").lstrip("+-")
    if len(text) > MAX_NUMBER_DIGITS:
        raise yaml.MarkedYAMLError(
            None, None, f"a number with {len(text)} digits is not a sane value", node.start_mark
        )
    return yaml.SafeLoader.construct_yaml_int(loader, node)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
# YAML 1.1 (PyYAML) reads 1e-3 as a string; YAML 1.2 and every user read it as a number
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def load_yaml(text: str, source: str) -> Any:
    """Parse YAML ``text`` read from ``source`` with the restrictions of this module."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        what = e.problem or e.context or "a syntax error"
        raise ModelFileError(source, f"not valid YAML{where}: {what}") from None
    except yaml.YAMLError as e:
        raise ModelFileError(source, f"not valid YAML: {_short(str(e), 200)}") from None
    except RecursionError:
        raise ModelFileError(source, f"nesting deeper than {MAX_DEPTH} levels") from None


def read_json(path: str | os.PathLike[str], *, kind: str = "file",
              max_bytes: int = 256 * 1024 * 1024) -> Any:
    """:func:`read_text` then a JSON parse; a syntax error or absurd nesting is refused."""
    import json

    text = read_text(path, kind=kind, max_bytes=max_bytes)

    def no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in pairs:
            if k in out:
                raise ModelFileError(str(path), f"duplicate key {_short(k)} in a JSON object")
            out[k] = v
        return out

    try:
        return json.loads(text, object_pairs_hook=no_duplicates)
    except json.JSONDecodeError as e:
        raise ModelFileError(str(path), f"not valid JSON (line {e.lineno}, column {e.colno}): "
                                        f"{e.msg}") from None
    except RecursionError:
        raise ModelFileError(str(path), "JSON nested too deeply") from None


def read_yaml(path: str | os.PathLike[str], *, kind: str = "file") -> Any:
    """:func:`read_text` then :func:`load_yaml`."""
    return load_yaml(read_text(path, kind=kind), str(path))


def _short(value: object, n: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= n else text[: n - 3] + "..."


# ---------------------------------------------------------------------------- writing


def _output_error(path: Path, e: OSError) -> OutputError:
    if e.errno == errno.ENOSPC:
        why = "the disk is full"
    elif e.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        why = "no permission to write there"
    elif e.errno == errno.ENOENT:
        why = "its folder does not exist"
    elif e.errno == errno.ENOTDIR:
        why = "a part of the path is a file, not a folder"
    elif e.errno == errno.EISDIR:
        why = "it is a folder; give a file name"
    else:
        why = e.strerror or str(e)
    return OutputError(str(path), why)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed over ``path``.

    Write the whole file to the yielded path (``savefig(tmp)``, ``tmp.write_bytes``);
    if the block raises, the temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    if target.is_dir():
        raise OutputError(str(target), "it is a folder; give a file name")
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=".tmp" + target.suffix, dir=target.parent or "."
        )
        os.close(fd)
    except OSError as e:
        raise _output_error(target, e) from None
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise _output_error(target, e) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` all at once (see :func:`atomic_output`)."""
    with atomic_output(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` all at once (see :func:`atomic_output`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def output_dir(path: str, flag: str = "--out") -> Path:
    """A folder to write results into, created if needed; ``flag`` names it in errors."""
    from taskcentric.errors import InvalidInputError

    if not path or not path.strip():
        raise InvalidInputError(flag, path, "a folder path (it is empty)")
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(flag, path, "a folder (it exists as a file)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _output_error(out, e) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutputError(str(out), "no permission to write there")
    return out
