"""Reading any file: only regular files, never more than the cap, and numbers a float can
hold, refused by field with exit 2 (issue 21, deliverable 6).

The FIFO and ``/dev/zero`` cases run in a subprocess with a timeout and a memory limit,
so that a reader that hangs or reads without bound fails the test instead of the run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from taskcentric import fileio
from taskcentric.errors import ModelFileError

CLI = "import sys; from taskcentric.cli import main; sys.exit(main(sys.argv[1:]))"
posix_only = pytest.mark.skipif(os.name != "posix", reason="FIFOs and rlimits are POSIX")


def _read_in_child(path: str, reader: str = "read_text", seconds: float = 20.0):
    """Run ``fileio.<reader>(path)`` in a child with 1 GB of address space; its output."""
    code = textwrap.dedent(f"""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        from taskcentric import fileio
        try:
            fileio.{reader}({path!r})
            print("READ")
        except Exception as e:
            print(type(e).__name__, e)
    """)
    try:
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=seconds)
    except subprocess.TimeoutExpired:
        pytest.fail(f"reading {path} did not return within {seconds:.0f} s")
    return done.stdout.strip() + done.stderr.strip()


@posix_only
@pytest.mark.parametrize("reader", ["read_text", "read_json", "read_yaml"])
def test_a_fifo_is_refused_without_hanging(tmp_path, reader):
    fifo = tmp_path / "plan.json"
    os.mkfifo(fifo)
    out = _read_in_child(str(fifo), reader)
    assert out.startswith("ModelFileError") and "is a FIFO (named pipe)" in out, out


@posix_only
def test_dev_zero_is_refused_not_read_without_bound():
    out = _read_in_child("/dev/zero", "read_json")
    assert out.startswith("ModelFileError") and "/dev/zero: is a device" in out, out


def test_a_folder_is_refused(tmp_path):
    with pytest.raises(ModelFileError, match=r"is a folder; expected a plan file"):
        fileio.read_json(tmp_path, kind="plan file")


def test_a_file_that_lies_about_its_size_is_read_only_up_to_the_cap(tmp_path, monkeypatch):
    """Files in /proc, or one growing while read, report too small a size: the reader
    stops at the cap + 1 bytes whatever the size says."""
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (3 * 1024 * 1024))
    real_stat, real_fstat = os.stat, os.fstat

    def small(st):
        fields = list(st)
        fields[6] = 10  # st_size
        return os.stat_result(fields)

    monkeypatch.setattr(os, "stat", lambda p, *a, **k: small(real_stat(p, *a, **k))
                        if str(p) == str(big) else real_stat(p, *a, **k))
    monkeypatch.setattr(os, "fstat", lambda fd: small(real_fstat(fd)))
    reads: list[int] = []
    real_open = fileio.open_regular

    import contextlib

    @contextlib.contextmanager
    def counting(*a, **k):
        with real_open(*a, **k) as f:
            real_read = f.read

            class Counted:
                def read(self, n=-1):
                    data = real_read(n)
                    reads.append(len(data))
                    return data

            yield Counted()

    monkeypatch.setattr(fileio, "open_regular", counting)
    with pytest.raises(ModelFileError, match=r"big\.json: is larger than that; a plan file is "
                                             r"at most 1 MB"):
        fileio.read_text(big, kind="plan file", max_bytes=1024 * 1024)
    assert sum(reads) == 1024 * 1024 + 1


def test_a_file_larger_than_the_cap_is_refused_before_reading(tmp_path):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:
        f.truncate(64 * 1024 * 1024)  # sparse: no disk used
    with pytest.raises(ModelFileError, match=r"is 67\.1 MB; a room file is at most 4 MB"):
        fileio.read_yaml(big, kind="room file")


@pytest.mark.parametrize(("text", "problem"), [
    ('{"results": [{"score": 1' + "0" * 400 + "}]}",
     r"results\[0\]\.score = 100000000000\.\.\. \(401 digits\) \(line 1, column 24\) is not "
     r"valid; expected a number of at most 30 digits"),
    # more than Python's 4300-digit limit for int(): a ValueError (exit 3) before the hook
    ('{"seed": ' + "7" * 5000 + "}", r"seed = 777777777777\.\.\. \(5000 digits\)"),
    ('{"a": [1, {"b": "1e400", "c": 1e400}]}',
     r"a\[1\]\.c = 1e400 \(line 1, column 31\) is not valid; expected a finite number \(this "
     r"one is too large for a float\)"),
    ('{"x": {"y": [0, NaN]}}', r"x\.y\[1\] = NaN \(line 1, column 17\) is not valid; expected "
                                r"a finite number \(JSON has no NaN or Infinity\)"),
    ('{"q": [1, 0, 0,\n  -Infinity]}', r"q\[3\] = -Infinity \(line 2, column 3\)"),
    ("Infinity", r"value = Infinity \(line 1, column 1\)"),
])
def test_json_numbers_out_of_range_are_refused_by_field(tmp_path, text, problem):
    p = tmp_path / "plan.json"
    p.write_text(text)
    with pytest.raises(ModelFileError, match=problem):
        fileio.read_json(p, kind="plan file")


def test_json_numbers_within_range_still_read(tmp_path):
    p = tmp_path / "ok.json"
    doc = {"seed": 4294967295, "big": 123456789012345678901234567890, "x": -1.5e300,
           "s": "NaN Infinity 1e400"}
    p.write_text(json.dumps(doc))
    assert fileio.read_json(p) == doc


def test_yaml_numbers_too_large_for_a_float_are_refused():
    with pytest.raises(ModelFileError, match=r"room\.yaml: not valid YAML \(line 1, column 8\): "
                                             r"the number '1e400' is too large for a float"):
        fileio.load_yaml("torso: 1e400\n", "room.yaml")
    assert fileio.load_yaml("torso: 1e300\n", "room.yaml") == {"torso": 1e300}


def test_a_huge_integer_in_a_result_file_is_exit_2_with_the_field(tmp_path, capsys):
    """Before: json.loads raised ValueError (exceeds the 4300-digit limit): exit 3."""
    from taskcentric.cli import main

    p = tmp_path / "result.json"
    p.write_text('{"task": "feeding", "seed": ' + "9" * 5000 + "}")
    code = main(["toc", "evaluate", "--result", str(p), "--trials", "3"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "seed = 999999999999... (5000 digits)" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@posix_only
def test_a_fifo_given_as_a_lookup_is_exit_2(tmp_path):
    fifo = tmp_path / "lookup.json"
    os.mkfifo(fifo)
    try:
        done = subprocess.run(
            [sys.executable, "-c", CLI, "toc", "query", "--lookup", str(fifo), "--person-x", "0",
             "--person-y", "0"], capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("toc query hung on a FIFO")
    assert done.returncode == 2, done.stderr
    assert "is a FIFO" in done.stderr and "Traceback" not in done.stderr


def test_an_atomic_output_gets_the_mode_open_would_give_it(tmp_path):
    import os

    from taskcentric.fileio import _UMASK, atomic_write_text

    target = tmp_path / "report.md"
    atomic_write_text(target, "hello\n")
    assert target.read_text() == "hello\n"
    assert os.stat(target).st_mode & 0o777 == 0o666 & ~_UMASK  # not mkstemp's 0600


def test_a_large_participant_file_is_refused_before_it_is_parsed(tmp_path):
    """A 3 MB participant file took 18 s to refuse (parsed first); now it is refused by
    size before parsing."""
    import time

    from taskcentric.dressing.participant import load_participant

    big = tmp_path / "big.yaml"
    big.write_text("name: big\nnotes: [" + ", ".join(["1.0"] * 600_000) + "]\n")
    t0 = time.perf_counter()
    with pytest.raises(ModelFileError, match=r"is 3\.0 MB; a participant file is at most "
                                             r"256 KB"):
        load_participant(str(big))
    assert time.perf_counter() - t0 < 1.0
