"""The installation's cache key: the secret that signs what taskcentric caches.

A cache (the bedside lookups and their sweep stores) is trusted only for what
this installation wrote into it. A plain SHA-256 checksum cannot promise that:
anyone who edits a cached file can recompute it. So the cache's checksums are
HMAC-SHA256 (:func:`~taskcentric.digest.keyed_digest`) under a random 32-byte
key kept in the cache folder as ``cache.key``, readable by its owner only
(``0600``): a file copied in from elsewhere, or edited with a recomputed
checksum, fails its check and is rebuilt.

The key is made once. Two processes that start at once each write a complete
candidate key to a temporary file and hard-link it to ``cache.key``; linking
never replaces an existing file, so exactly one candidate becomes the key and
both processes read that one (:func:`installation_key`). A key file that is
not what this module writes (another size, readable by others, owned by
another user, not a regular file) is doubted: it is replaced by a new key, and
everything signed with the old one is rebuilt on its next use.
"""

from __future__ import annotations

import errno
import os
import stat
import sys
import tempfile
from pathlib import Path

from taskcentric.errors import OutputError

KEY_NAME = "cache.key"
KEY_BYTES = 32


def installation_key(folder: str | os.PathLike[str]) -> bytes:
    """The key in ``folder/cache.key``, made now if there is none (or a doubtful one).

    Raises :class:`~taskcentric.errors.OutputError` (naming the path) when the key
    cannot be written: no permission, a full disk.
    """
    from taskcentric.fileio import output_error

    folder = Path(folder)
    path = folder / KEY_NAME
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for _ in range(5):
            key, doubt = _read(path)
            if key is not None:
                return key
            if doubt is None:  # no key yet: make one, unless another process is faster
                _publish(path, replace=False)
            else:
                print(f"taskcentric: the cache key {path} {doubt}; making a new one (what "
                      "the cache holds is rebuilt on its next use)", file=sys.stderr, flush=True)
                _publish(path, replace=True)
    except OSError as e:
        raise output_error(path, e) from None
    raise OutputError(str(path), "the cache key keeps changing under this process (another "
                                 "process replacing it?)")


def _read(path: Path) -> tuple[bytes | None, str | None]:
    """``(key, None)``; ``(None, None)`` if there is no key; ``(None, why)`` if doubted."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        return None, None
    except OSError as e:
        if e.errno == errno.ELOOP:
            return None, "is a symbolic link"
        if e.errno in (errno.EACCES, errno.EPERM):
            return None, "cannot be read by this user"
        raise
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            return None, "is not a regular file"
        if os.name == "posix":
            if st.st_uid != os.getuid():
                return None, "belongs to another user"
            if st.st_mode & 0o077:
                return None, f"can be read by others (mode {stat.S_IMODE(st.st_mode):o})"
        data = os.read(fd, KEY_BYTES + 1)
    finally:
        os.close(fd)
    if len(data) != KEY_BYTES:
        return None, f"holds {len(data)} bytes, not a {KEY_BYTES}-byte key"
    return data, None


def _publish(path: Path, *, replace: bool) -> None:
    """A new random key written whole to a temporary file (``0600``), then linked to
    ``path`` (never over another process's key) or, with ``replace``, renamed over it."""
    fd, tmp = tempfile.mkstemp(prefix=f".{KEY_NAME}.", suffix=".tmp", dir=path.parent)
    try:
        try:
            os.write(fd, os.urandom(KEY_BYTES))
            os.fsync(fd)
        finally:
            os.close(fd)
        if replace:
            os.replace(tmp, path)
            return
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass  # another process made the key first: its key is the key
        except OSError as e:
            if e.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV,
                               errno.EMLINK):
                raise
            # a file system without hard links: rename, if there is still no key; two
            # processes racing here may each sign with their own key, and what the loser
            # signed is rebuilt on its next use (a doubt, never a lie)
            if not path.exists():
                os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)
