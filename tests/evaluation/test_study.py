"""`reproduce chapter2`: the study's outputs, statistics and resume (quick budget)."""

import csv
import time

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError
from taskcentric.evaluation.methods import METHODS
from taskcentric.evaluation.study import CSV_COLUMNS, run_study, study_pairs


def test_pairs_follow_the_dissertation():
    pairs = study_pairs(["bed", "wheelchair"], None)
    assert len(pairs) == 17  # 9 bed tasks, 8 wheelchair tasks (no cleaning legs)
    assert ("wheelchair", "cleaning_legs") not in pairs
    with pytest.raises(InvalidInputError, match="wiping_mouth"):
        study_pairs(["bed"], ["wiping_nose"])


@pytest.mark.slow
def test_quick_study_of_two_tasks_with_every_method_writes_outputs_and_resumes(tmp_path):
    kw = dict(envs=("bed",), tasks=("wiping_mouth", "cleaning_arms"), budget="quick",
              trials=12, seed=0)
    t0 = time.perf_counter()
    res = run_study(tmp_path, **kw)
    first = time.perf_counter() - t0
    rows = list(csv.DictReader(open(tmp_path / "results.csv")))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert {r["method"] for r in rows} == set(METHODS) and len(rows) == 2 * len(METHODS)
    for r in rows:
        assert 0.0 <= float(r["success_rate"]) <= 1.0
        assert (r["p_value_vs_toc"] == "") == (r["method"] == "toc")
        if r["method"] != "toc":
            assert 0.0 <= float(r["p_value_vs_toc"]) <= 1.0
        # baselines choose one configuration, TOC and toc_robust one or two
        assert int(r["n_configs"]) == 1 or r["method"] in ("toc", "toc_robust")
    report = (tmp_path / "report.md").read_text()
    for section in ("## Pooled", "## Differences from the dissertation", "Fig. 2.13",
                    "robustness_bed_cleaning_arms.png", "robustness_bed_cleaning_arms_robust.png"):
        assert section in report
    assert (tmp_path / "success_bed.png").stat().st_size > 10_000
    pooled = res.pooled
    assert pooled["toc"]["p_value_vs_toc"] is None
    assert pooled["ik"]["p_value_vs_toc_robust"] is not None
    assert 0.0 <= pooled["toc"]["success_original_code"] <= 1.0
    # the same trials for every method of a pair: paired comparisons
    assert {len(r["success"]) for r in res.rows} == {12}
    t0 = time.perf_counter()
    again = run_study(tmp_path, **kw)  # everything is in the store: nothing recomputed
    assert time.perf_counter() - t0 < first / 3
    assert [r["success_rate"] for r in again.rows] == [r["success_rate"] for r in res.rows]
    with pytest.raises(InvalidInputError, match="toc"):
        run_study(tmp_path / "x", envs=("bed",), methods=("ik",), budget="quick")


@pytest.mark.parametrize("args,pattern", [
    (["--envs", "kitchen"], "bed_no_wall"),
    (["--tasks", "nose"], "wiping_mouth"),
    (["--methods", "toc,magic"], "capability_map"),
    (["--trials", "0"], r"--trials.*\[1, 1000000\]"),
    (["--budget", "huge"], "quick"),
])
def test_bad_study_input_writes_nothing(tmp_path, capsys, args, pattern):
    import re

    from taskcentric.cli import main

    out = tmp_path / "study"
    try:
        code = main(["reproduce", "chapter2", *args, "--out", str(out)])
    except SystemExit as e:  # argparse choices
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and re.search(pattern, err), err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_wilson_interval():
    from taskcentric.evaluation.study import wilson_interval

    lo, hi = wilson_interval(0, 200)
    assert lo == 0.0 and hi == pytest.approx(0.01884, abs=1e-4)
    lo, hi = wilson_interval(100, 200)
    assert (lo, hi) == (pytest.approx(0.4314, abs=1e-3), pytest.approx(0.5686, abs=1e-3))
    lo, hi = wilson_interval(200, 200)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.9812, abs=1e-3)
    assert all(np.isnan(wilson_interval(0, 0)))


def test_study_rows_skip_the_stored_correlation_figure(tmp_path):
    """A resumed study reads its rows back from a store that also holds Fig. 2.13's
    data, which has no method (it crashed on it once)."""
    from taskcentric.evaluation.study import study_problem, study_rows
    from taskcentric.toc.store import ResultStore

    problem = study_problem(["bed"], ["shaving"], ["toc", "ik"], budget="quick", trials=12, seed=0)
    with ResultStore(tmp_path / "s.sqlite", problem) as store:
        row = {"env": "bed", "task": "shaving", "method": "toc", "success_rate": 0.5}
        store.put("bed|shaving|toc|12", {}, row, 1.0)
        store.put("bed|shaving|ik|12", {}, {**row, "method": "ik"}, 1.0)
        store.put("correlation|wiping_mouth|bed|50|12", {}, {"scores": [1.0]}, 1.0)
        store.put("bed|feeding|toc|12", {}, {**row, "task": "feeding"}, 1.0)
        got = study_rows(store, 12, ["toc"], {("bed", "shaving")})
    assert got == [row]
