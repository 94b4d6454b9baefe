"""The installation's cache key: made once, owner-only, the same for processes that race
to make it, replaced when in doubt (issue 21, deliverable 4)."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from taskcentric import cache_key
from taskcentric.cache_key import KEY_BYTES, KEY_NAME, installation_key
from taskcentric.errors import OutputError

posix_only = pytest.mark.skipif(os.name != "posix", reason="POSIX modes and owners")


@posix_only
def test_the_key_is_made_once_owner_only(tmp_path):
    key = installation_key(tmp_path / "cache")
    path = tmp_path / "cache" / KEY_NAME
    assert len(key) == KEY_BYTES and path.read_bytes() == key
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert installation_key(tmp_path / "cache") == key
    assert [p.name for p in (tmp_path / "cache").iterdir()] == [KEY_NAME]  # no temporaries


def test_a_process_that_loses_the_race_uses_the_winner_s_key(tmp_path, monkeypatch):
    """Another process links its key between this one's check and its own link."""
    winner = b"w" * KEY_BYTES
    real_link = os.link

    def link_after_the_other(src, dst, *a, **k):
        with open(dst, "xb") as f:  # the other process, first
            f.write(winner)
        os.chmod(dst, 0o600)
        return real_link(src, dst, *a, **k)

    monkeypatch.setattr(cache_key.os, "link", link_after_the_other)
    assert installation_key(tmp_path) == winner
    assert (tmp_path / KEY_NAME).read_bytes() == winner


def test_processes_starting_at_once_agree_on_one_key(tmp_path):
    code = ("import sys; from taskcentric.cache_key import installation_key; "
            "print(installation_key(sys.argv[1]).hex())")
    procs = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True) for _ in range(6)]
    keys = {p.communicate(timeout=60)[0].strip() for p in procs}
    assert keys == {(tmp_path / KEY_NAME).read_bytes().hex()}


@posix_only
@pytest.mark.parametrize(("spoil", "doubt"), [
    (lambda p: os.chmod(p, 0o644), "can be read by others (mode 644)"),
    (lambda p: p.write_bytes(b"short"), "holds 5 bytes, not a 32-byte key"),
    (lambda p: (p.unlink(), os.mkfifo(p)), "is not a regular file"),
    (lambda p: (p.unlink(), p.symlink_to(p.with_name("elsewhere"))), "is a symbolic link"),
])
def test_a_doubtful_key_is_replaced_saying_so(tmp_path, capsys, spoil, doubt):
    old = installation_key(tmp_path)
    spoil(tmp_path / KEY_NAME)
    new = installation_key(tmp_path)
    assert new != old and len(new) == KEY_BYTES
    assert stat.S_IMODE((tmp_path / KEY_NAME).lstat().st_mode) == 0o600
    err = capsys.readouterr().err
    assert f"{KEY_NAME} {doubt}; making a new one" in err


@posix_only
def test_an_unwritable_cache_folder_is_an_output_error(tmp_path):
    if os.geteuid() == 0:
        target = tmp_path / "file"
        target.write_text("")
        folder = target / "cache"  # a part of the path is a file: fails for root too
        match = "a part of the path is a file"
    else:
        folder = tmp_path / "ro"
        folder.mkdir(mode=0o500)
        match = "no permission"
    with pytest.raises(OutputError, match=match):
        installation_key(folder)
