"""A store created on a full disk is not left under its final name, and SQLite's full
disk is reported as one (issue 21, deliverable 5).

The full disk is a file-size limit (``RLIMIT_FSIZE``, with ``SIGXFSZ`` ignored so that
writes fail with ``EFBIG``) set in a child process: it works everywhere, without a
mount. The limits span the sizes at which a new store's first write, its commit and its
checkpoint fail (before, 32-35 KB left a damaged store under its name that every later
run refused).
"""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import textwrap

import pytest

from taskcentric.digest import sweep_problem
from taskcentric.errors import OutputError
from taskcentric.toc.store import ResultStore

pytestmark = pytest.mark.skipif(os.name != "posix", reason="RLIMIT_FSIZE is POSIX")

LIMITS = (4096, 12288, 20480, 24576, 28672, 32768, 34816, 36864, 40960)
CONFIG = {"base": {"x": 1.69, "y": -0.93, "theta": 0.11}, "torso": 0.23,
          "bed": {"height": 0.05, "head_rest_deg": 54.0}}
PRELUDE = textwrap.dedent("""
    import resource, signal, sys
    def limit(n):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))
    from taskcentric.toc import sweep as sweep_mod
    CONFIG = %r
    sweep_mod._optimize_job = lambda job: {"task": job["task"], "configs": [CONFIG],
                                           "score": 0.5, "pad": "x" * 20000}
""") % (CONFIG,)


def _problem():
    return sweep_problem("wiping_mouth", "bed", person="male_50th", budget="quick",
                         method="toc", max_configs=2, seed=0)


def _child(code: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    try:
        return subprocess.run([sys.executable, "-c", PRELUDE + textwrap.dedent(code), *args],
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"the child did not finish within {timeout:.0f} s")


@pytest.mark.parametrize("limit", LIMITS)
def test_a_store_made_on_a_full_disk_is_not_left_under_its_name(tmp_path, limit):
    path = tmp_path / "s.sqlite"
    done = _child("""
        from taskcentric.digest import sweep_problem
        from taskcentric.toc.store import ResultStore
        p = sweep_problem("wiping_mouth", "bed", person="male_50th", budget="quick",
                          method="toc", max_configs=2, seed=0)
        limit(int(sys.argv[2]))
        try:
            with ResultStore(sys.argv[1], p) as s:
                s.put("a", {"person/offset_x": 0.0}, {"configs": [CONFIG], "pad": "y" * 30000})
            print("stored")
        except Exception as e:
            print(type(e).__name__, e)
    """, str(path), str(limit))
    out = done.stdout.strip()
    assert done.returncode == 0, done.stderr
    leftovers = sorted(p.name for p in tmp_path.iterdir())
    assert not [n for n in leftovers if ".new-" in n], leftovers  # no temporary store
    # a later run is never refused: it opens the store (or makes it) and writes to it
    with ResultStore(path, _problem()) as s:
        before = len(s)
        s.put("b", {"person/offset_x": 0.1}, {"configs": [CONFIG]})
        assert len(s) == before + 1
    assert before == (1 if out == "stored" else 0)
    if out != "stored":  # and the failure said why, naming the store
        assert out.startswith(f"OutputError cannot write {path}: a file-size limit (ulimit -f) "
                              f"of {limit} bytes stops it growing"), out


def test_toc_build_on_a_full_disk_is_exit_2_naming_the_store_and_a_rerun_succeeds(tmp_path):
    store, out = tmp_path / "wm.sqlite", tmp_path / "wm.json"
    argv = ["toc", "build", "--task", "wiping_mouth", "--env", "bed", "--samples", "1",
            "--budget", "quick", "--method", "toc", "--store", str(store), "--out", str(out)]
    run = """
        from taskcentric.cli import main
        if sys.argv[1] != "none":
            limit(int(sys.argv[1]))
        sys.exit(main(sys.argv[2:]))
    """
    full = _child(run, "32768", *argv)
    assert full.returncode == 2, full.stderr
    err = full.stderr.strip().splitlines()
    assert err[-1].startswith(f"taskcentric: error: cannot write {store}: a file-size limit"), err
    assert "Traceback" not in full.stderr and not out.exists()
    again = _child(run, "none", *argv)
    assert again.returncode == 0, again.stderr
    assert out.is_file() and store.is_file()


def test_sqlite_full_is_reported_as_a_full_disk_naming_the_store(tmp_path):
    """SQLITE_FULL ("database or disk is full"), here from a page limit, is the disk."""
    path = tmp_path / "s.sqlite"
    with ResultStore(path, _problem()) as s:
        pages = s._db.execute("PRAGMA page_count").fetchone()[0]
        s._db.execute(f"PRAGMA max_page_count = {pages}")
        with pytest.raises(OutputError, match=rf"cannot write {path}: the disk is full \(SQLite: "
                                              r"database or disk is full\)"):
            s.put("a", {"person/offset_x": 0.0}, {"configs": [CONFIG], "pad": "z" * 100_000})
    with ResultStore(path, _problem()) as s:  # the store is intact
        assert len(s) == 0


def test_a_fifo_in_place_of_a_store_is_refused_without_hanging(tmp_path):
    path = tmp_path / "s.sqlite"
    os.mkfifo(path)
    done = _child("""
        from taskcentric.toc.store import ResultStore
        try:
            ResultStore(sys.argv[1])
        except Exception as e:
            print(type(e).__name__, e)
    """, str(path), timeout=30)
    assert "ModelFileError" in done.stdout and "is not a regular file" in done.stdout, done


def test_an_untrusted_user_store_is_refused_not_deleted(tmp_path):
    """Only a cache rebuilds: a user's --store that fails a check stays for them to decide."""
    path = tmp_path / "s.sqlite"
    with ResultStore(path, _problem()) as s:
        s.put("a", {"person/offset_x": 0.0}, {"configs": [CONFIG]})
    db = sqlite3.connect(path)
    db.execute("UPDATE samples SET result = '{}'")
    db.commit()
    db.close()
    from taskcentric.errors import ModelFileError

    with pytest.raises(ModelFileError, match="does not match its checksum"):
        ResultStore(path, _problem())
    assert path.is_file()
