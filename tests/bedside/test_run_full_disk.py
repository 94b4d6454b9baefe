"""Nothing partial looks finished (issue 21, deliverable 5): ``bedside run`` on a full
disk leaves no truncated picture and no ``result.json`` that passes for a finished run,
and its lookup cache (the only store it uses) recovers on the next run.

The full disk is a file-size limit (``RLIMIT_FSIZE``, ``SIGXFSZ`` ignored) in a child
process; the lookup's optimization is faked (one sample, well under a second), the rest
of the run is real (about 3 s).
"""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from taskcentric.errors import OutputError

posix_only = pytest.mark.skipif(os.name != "posix", reason="RLIMIT_FSIZE is POSIX")
FILES = ("result.json", "trace.jsonl", "pressure.png", "final.png")
CHILD = textwrap.dedent("""
    import resource, signal, sys
    from taskcentric.toc import sweep as sweep_mod
    CONFIG = {"base": {"x": 1.6950008920600779, "y": -0.9272443025019182,
                       "theta": 0.11444697261973101},
              "torso": 0.22754762467802453,
              "bed": {"height": 0.045804419970318797, "head_rest_deg": 53.93914887604026}}
    sweep_mod._optimize_job = lambda job: {"task": job["task"], "configs": [CONFIG],
                                           "score": 0.5}
    from taskcentric.cli import main
    if sys.argv[1] != "none":
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        n = int(sys.argv[1])
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))
    sys.exit(main(sys.argv[2:]))
""")


def _run(limit: int | None, out: Path, cache: Path) -> subprocess.CompletedProcess:
    argv = ["bedside", "run", "--task", "shaving", "--budget", "quick", "--out", str(out)]
    env = {**os.environ, "TASKCENTRIC_CACHE": str(cache), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-c", CHILD, str(limit or "none"), *argv],
                          capture_output=True, text=True, timeout=600, env=env)


def _complete_png(path: Path) -> bool:
    data = path.read_bytes()
    return data[:8] == b"\x89PNG\r\n\x1a\n" and data[-12:-4] == b"\0\0\0\0IEND"


def _check_folder(out: Path) -> None:
    """No temporary file; every picture whole; a result.json only beside all the rest."""
    names = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    assert not [n for n in names if n.startswith(".")], names
    for n in names:
        if n.endswith(".png"):
            assert _complete_png(out / n), f"{n} is truncated"
    if "result.json" in names:
        assert set(FILES) <= set(names), names
        json.loads((out / "result.json").read_text())


@posix_only
@pytest.mark.parametrize(("limit", "written"), [
    (20_000, ["trace.jsonl"]),  # pressure.png (about 50 KB) does not fit
    (60_000, ["pressure.png", "trace.jsonl"]),  # final.png (about 150 KB) does not
])
def test_a_run_on_a_full_disk_leaves_nothing_that_looks_finished(tmp_path, limit, written):
    cache, out = tmp_path / "cache", tmp_path / "run"
    first = _run(None, out, cache)  # the lookup cached, and a finished run in out
    assert first.returncode == 0, first.stderr
    full = _run(limit, out, cache)
    assert full.returncode == 2, full.stderr
    assert not (out / "result.json").exists()  # the previous run's would describe a mix
    _check_folder(out)
    assert sorted(p.name for p in out.iterdir()) == written  # none of the previous run's
    last = full.stderr.strip().splitlines()[-1]
    assert last.startswith(f"taskcentric: error: cannot write {out}/"), last
    assert "file-size limit" in last and "Traceback" not in full.stderr
    again = _run(None, out, cache)
    assert again.returncode == 0, again.stderr
    _check_folder(out)
    assert all((out / n).is_file() for n in FILES)


@posix_only
def test_a_full_disk_while_building_the_lookup_is_reported_and_recovers(tmp_path):
    cache, out = tmp_path / "cache", tmp_path / "run"
    full = _run(24_576, out, cache)  # the new sweep store does not fit
    assert full.returncode == 2, full.stderr
    assert not list((cache / "lookups").glob("*.sqlite")) + list(
        (cache / "lookups").glob(".*.new-*"))
    assert not (out / "result.json").exists()
    again = _run(None, out, cache)
    assert again.returncode == 0, again.stderr
    assert "not trusting" not in again.stderr  # nothing was left to doubt
    last = full.stderr.strip().splitlines()[-1]
    assert last.startswith(f"taskcentric: error: cannot write {cache}/lookups/shaving_bed_"), last
    assert ".sqlite: a file-size limit" in last
    _check_folder(out)


def test_a_picture_that_fails_half_written_leaves_no_file(tmp_path, monkeypatch):
    """The pressure picture is written whole or not at all (it was written in place)."""
    import matplotlib.figure
    import numpy as np

    from taskcentric.bedside.devices import PressureImage
    from taskcentric.bedside.figures import plot_pressure_image

    def half_then_full(self, fname, *a, **k):
        with open(fname, "wb") as f:
            f.write(b"\x89PNG\r\n\x1a\n half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", half_then_full)
    image = PressureImage(np.ones((64, 27)), 0.0, 0.0286, (0.0, 0.0))
    target = tmp_path / "pressure.png"
    with pytest.raises(OSError) as raised:
        plot_pressure_image(image, target)
    assert list(tmp_path.iterdir()) == []
    assert isinstance(raised.value, OutputError)
    assert str(raised.value) == f"cannot write {target}: the disk is full"


def test_the_chapter2_study_writes_no_partial_figure_or_report(tmp_path, monkeypatch):
    import matplotlib.figure

    from taskcentric.evaluation.study import write_outputs

    def half_then_full(self, fname, *a, **k):
        with open(fname, "wb") as f:
            f.write(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", half_then_full)
    rows = [{"env": "bed", "task": "feeding", "method": "toc", "success": [1, 0, 1],
             "success_rate": 2 / 3, "n_configs": 1}]
    with pytest.raises(OSError) as raised:
        write_outputs(tmp_path, rows, {}, budget="quick", trials=3, seed=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pooled.json", "results.csv"]
    assert json.loads((tmp_path / "pooled.json").read_text()) == {}
    assert isinstance(raised.value, OutputError)
    assert str(raised.value).endswith("success_bed.png: the disk is full")
