"""Kill -9 of a real `toc build --workers 2` at random moments, and two builds on one store.

The CI-sized run of benchmarks/bench_faults.py (which does 20 kills of a sweep and of
a study): every kill is followed by a resume to completion, and no finished sample
may be lost or computed twice, no worker of the killed run may outlive it.
"""

from __future__ import annotations

import importlib.util
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="reads /proc to find the workers (Linux)")
BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_faults.py"
NOSE = """name: touch_nose
goals:
- {frame: head, position: [0.17, 0, 0.0], quaternion_xyzw: [0, 0, 1, 0]}
"""


@pytest.fixture(scope="module")
def bench():
    # as `python benchmarks/bench_faults.py` runs it: its folder (benchmarks/_common.py) on
    # the import path
    if str(BENCH.parent) not in sys.path:
        sys.path.insert(0, str(BENCH.parent))
    spec = importlib.util.spec_from_file_location("bench_faults", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_faults"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def nose(tmp_path):
    p = tmp_path / "nose.yaml"  # one goal: the cheapest real task (about 2 s a sample)
    p.write_text(NOSE)
    return str(p)


def test_kill_9_of_a_sweep_at_random_moments_loses_and_duplicates_nothing(bench, nose, tmp_path):
    scn = bench.sweep_scenario(task=nose, samples=2, workers=2)
    # one kill during start-up, one while the workers compute, one just after a sample
    # was stored (so there is something to lose)
    moments = [("start", 0.2, 2.0), ("workers", 0.0, 1.5), ("stored", 0.0, 0.3)]
    rep = bench.run_scenario(scn, tmp_path / "runs", kills=3, rng=random.Random(1),
                             moments=moments, reference=False)
    cycles = rep.cycles
    assert all(c.resumed and c.resume_exit == 0 for c in cycles), [c.note for c in cycles]
    assert [c.lost for c in cycles] == [0, 0, 0]
    assert [c.duplicated for c in cycles] == [0, 0, 0]
    assert [c.strays for c in cycles] == [0, 0, 0]
    # the kills hit what they were meant to: workers alive, finished samples stored
    assert sum(c.killed for c in cycles) >= 2
    assert any(c.workers_at_kill >= 1 for c in cycles)
    assert any(c.stored_at_kill >= 1 for c in cycles)


def test_two_identical_builds_on_a_fresh_store_compute_each_sample_once(bench, nose, tmp_path):
    scn = bench.sweep_scenario(task=nose, samples=2, workers=1)
    argv = scn.argv(tmp_path)
    procs = [subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env={**os.environ, "TASKCENTRIC_NO_PROGRESS": "1"})
             for _ in range(2)]
    outs = [p.communicate(timeout=600) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [e[-2000:] for _, e in outs]
    for _, err in outs:
        assert "Traceback" not in err and "IntegrityError" not in err
    said = [(p.pid, out, err) for p, (out, err) in zip(procs, outs)]
    computed = sorted(int(out.split(" optimized now")[0].rsplit(" ", 1)[1]) for _, out, _ in said)
    assert computed == [0, 2]  # the second found both samples the first finished
    waited = [(pid, err) for pid, out, err in said if "waiting for it to finish" in err]
    assert len(waited) == 1
    other = next(pid for pid, _, _ in said if pid != waited[0][0])
    assert f"being written by pid {other} (" in waited[0][1]
    assert scn.outputs_ok(tmp_path)
