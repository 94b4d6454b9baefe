"""Reading users' files and writing results safely.

Every file taskcentric reads from a user goes through :func:`open_regular`
(through :func:`read_bytes` and :func:`read_text`): only a regular file is
opened (a FIFO, a device such as ``/dev/zero``, a socket or a folder is refused
before it is opened, and opening never blocks), and at most ``max_bytes + 1``
bytes are ever read, whatever the file claims its size is. Text is strict
UTF-8. YAML goes through :func:`load_yaml`: a safe loader that refuses anchors
and aliases (a 1 KB "billion laughs" file would otherwise expand into gigabytes
once printed or validated), duplicate keys (YAML keeps the last one silently),
nesting deeper than :data:`MAX_DEPTH`, and numbers too large for a float. JSON
goes through :func:`read_json`, which refuses the same, and ``NaN`` and
``Infinity``, naming the field and its line. Every problem is a
:class:`~taskcentric.errors.ModelFileError` naming the file, where, and what
would be valid.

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
import math
import os
import re
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import yaml

from taskcentric.errors import ModelFileError, OutputError

MAX_FILE_BYTES = 4 * 1024 * 1024  # the largest built-in file is ~20 KB
# a person, participant, task or room file: the built-in ones are 0.3-6 KB, and parsing YAML
# takes ~6 s a MB here, so a larger one is refused before it is parsed
SMALL_FILE_BYTES = 256 * 1024
MAX_DEPTH = 32  # nesting of mappings and lists
MAX_NUMBER_DIGITS = 30  # longer integer literals are refused (a float holds ~17)


def is_file(path: str | os.PathLike[str]) -> bool:
    """``Path(path).is_file()``, False instead of an error for a name the system cannot
    even look up (too long, a NUL byte)."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def _kind_of(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


@contextlib.contextmanager
def open_regular(path: str | os.PathLike[str], *, kind: str = "file",
                 max_bytes: int | None = MAX_FILE_BYTES) -> Iterator[BinaryIO]:
    """``path`` opened for reading in binary, if it is a regular file of at most
    ``max_bytes`` (None: any size) as it stands now.

    A FIFO, a device, a socket or a folder is refused from ``os.stat`` before it is
    opened, and the file is opened non-blocking and checked again on its descriptor
    (it may have been swapped in between), so a FIFO never hangs the reader. The
    recorded size is only a first check: a reader of the whole file still reads at
    most ``max_bytes + 1`` bytes (:func:`read_bytes`).
    """
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
        if not stat.S_ISREG(mode):
            raise ModelFileError(str(p), f"is {_kind_of(mode)}; expected a {kind}")
        flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
        flags |= getattr(os, "O_BINARY", 0)
        fd = os.open(p, flags)
    except FileNotFoundError:
        raise ModelFileError(str(p), f"no such {kind}") from None
    except ValueError:  # a NUL byte in the name
        raise ModelFileError(str(p), f"no such {kind} (the name is not a valid path)") from None
    except OSError as e:
        raise ModelFileError(str(p), f"cannot read this {kind}: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ModelFileError(str(p), f"is {_kind_of(st.st_mode)}; expected a {kind}")
        if max_bytes is not None and st.st_size > max_bytes:
            raise ModelFileError(str(p), _too_big(st.st_size, kind, max_bytes))
        f = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with f:
        yield f


def _too_big(size: int | None, kind: str, max_bytes: int) -> str:
    what = "larger than that" if size is None else f"{size / 1e6:.1f} MB"
    if max_bytes >= 1e6:
        limit = f"{max_bytes / 1e6:.0f} MB"
    elif max_bytes >= 1024:
        limit = f"{max_bytes / 1024:.0f} KB"
    else:
        limit = f"{max_bytes} bytes"
    return f"is {what}; a {kind} is at most {limit}"


def read_bytes(path: str | os.PathLike[str], *, kind: str = "file",
               max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of ``path``, a regular file of at most ``max_bytes`` (see
    :func:`open_regular`); never more than ``max_bytes + 1`` bytes are read."""
    with open_regular(path, kind=kind, max_bytes=max_bytes) as f:
        try:
            data = f.read(max_bytes + 1)
        except OSError as e:
            raise ModelFileError(str(path), f"cannot read this {kind}: {e.strerror or e}"
                                 ) from None
    if len(data) > max_bytes:  # grew since it was opened
        raise ModelFileError(str(path), _too_big(None, kind, max_bytes))
    return data


def read_text(path: str | os.PathLike[str], *, kind: str = "file",
              max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of ``path``; a missing, unreadable, huge, non-regular (a FIFO, a
    device, a folder) or non-UTF-8 file is refused.

    ``kind`` names the file in messages ("task file", "room file", ...).
    """
    p = Path(path)
    data = read_bytes(p, kind=kind, max_bytes=max_bytes)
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


def _construct_float(loader: _Loader, node: yaml.ScalarNode) -> float:
    value = yaml.SafeLoader.construct_yaml_float(loader, node)
    text = str(node.value).lower()
    if math.isinf(value) and "inf" not in text:  # 1e400: written as a number, read as inf
        raise yaml.MarkedYAMLError(
            None, None, f"the number {_short(node.value, 40)} is too large for a float",
            node.start_mark)
    return value


_Loader.add_constructor("tag:yaml.org,2002:float", _construct_float)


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


class _NumberRefused(ValueError):
    """Raised by read_json's number hooks: ``literal`` as written, ``shown`` as printed,
    ``expected`` what would be valid."""

    def __init__(self, literal: str, shown: str, expected: str) -> None:
        super().__init__(expected)
        self.literal = literal
        self.shown = shown
        self.expected = expected


def _json_int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > MAX_NUMBER_DIGITS:
        raise _NumberRefused(text, f"{text[:12]}... ({digits} digits)",
                             f"a number of at most {MAX_NUMBER_DIGITS} digits")
    return int(text)


def _json_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _NumberRefused(text, _short(text, 40).strip("'"),
                             "a finite number (this one is too large for a float)")
    return value


def _json_constant(text: str) -> Any:
    raise _NumberRefused(text, text, "a finite number (JSON has no NaN or Infinity)")


# what read_json's error path scans: strings (skipped), punctuation, numbers and constants
_JSON_TOKEN = re.compile(
    r'"(?:[^"\\]|\\.)*"|[{}\[\]:,]|-?Infinity|NaN|-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?')


def _json_where(text: str, literal: str) -> tuple[str, str]:
    """``(FIELD, "line L, column C")`` of the first ``literal`` outside a string: FIELD
    is the path of keys and indices (``results[0].score``), ``value`` at the top."""
    stack: list[list[Any]] = []  # per open container: [kind, key or index, expecting key]
    for m in _JSON_TOKEN.finditer(text):
        tok = m.group()
        top = stack[-1] if stack else None
        if tok in "{[":
            stack.append(["{", None, True] if tok == "{" else ["[", 0, False])
        elif tok in "}]":
            if stack:
                stack.pop()
        elif tok == ",":
            if top is not None:
                if top[0] == "[":
                    top[1] += 1
                else:
                    top[2] = True
        elif tok == ":":
            if top is not None:
                top[2] = False
        elif tok.startswith('"'):
            if top is not None and top[0] == "{" and top[2]:
                try:
                    import json

                    top[1] = json.loads(tok)
                except ValueError:
                    top[1] = tok[1:-1]
        elif tok == literal:
            path = ""
            for kind, at, _ in stack:
                path += f"[{at}]" if kind == "[" else (f".{at}" if path else str(at))
            line = text.count("\n", 0, m.start()) + 1
            col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
            if len(path) > 100:
                path = path[:60] + "..." + path[-37:]
            return path or "value", f"line {line}, column {col}"
    return "a number", "somewhere"


def read_json(path: str | os.PathLike[str], *, kind: str = "file",
              max_bytes: int = 256 * 1024 * 1024) -> Any:
    """:func:`read_text` then a JSON parse; a syntax error, a duplicate key, absurd
    nesting, an integer longer than :data:`MAX_NUMBER_DIGITS` digits, a number too
    large for a float, ``NaN`` or ``Infinity`` is refused, naming the field and line."""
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
        return json.loads(text, object_pairs_hook=no_duplicates, parse_int=_json_int,
                          parse_float=_json_float, parse_constant=_json_constant)
    except _NumberRefused as e:
        field, where = _json_where(text, e.literal)
        raise ModelFileError(str(path), f"{field} = {e.shown} ({where}) is not valid; "
                                        f"expected {e.expected}") from None
    except json.JSONDecodeError as e:
        raise ModelFileError(str(path), f"not valid JSON (line {e.lineno}, column {e.colno}): "
                                        f"{e.msg}") from None
    except RecursionError:
        raise ModelFileError(str(path), "JSON nested too deeply") from None


def read_yaml(path: str | os.PathLike[str], *, kind: str = "file",
              max_bytes: int = MAX_FILE_BYTES) -> Any:
    """:func:`read_text` then :func:`load_yaml`."""
    return load_yaml(read_text(path, kind=kind, max_bytes=max_bytes), str(path))


def _short(value: object, n: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= n else text[: n - 3] + "..."


# ---------------------------------------------------------------------------- writing


def output_error(path: str | os.PathLike[str], e: OSError) -> OutputError:
    """The :class:`~taskcentric.errors.OutputError` for ``e``, raised writing ``path``:
    why, in words (the disk is full, no permission, no such folder...)."""
    if e.errno == errno.ENOSPC:
        why = "the disk is full"
    elif e.errno == getattr(errno, "EDQUOT", None):
        why = "the disk quota is used up"
    elif e.errno == errno.EFBIG:
        why = "the file would exceed the file-size limit (ulimit -f) or the file system's"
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


def _read_umask() -> int:
    """The process's umask (read by setting it back at once; done once, at import, before
    any thread of ours writes files)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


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
        raise output_error(target, e) from None
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
            os.fchmod(f.fileno(), 0o666 & ~_UMASK)  # as open() would make it, not 0600
        os.replace(tmp, target)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise output_error(target, e) from None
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
        raise output_error(out, e) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutputError(str(out), "no permission to write there")
    return out
