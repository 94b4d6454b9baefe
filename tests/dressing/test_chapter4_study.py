"""`reproduce chapter4` on the quick budget: every output, the report's rows, resume, refusals."""

from __future__ import annotations

import csv
import json
import time

import pytest

from taskcentric.cli import main
from taskcentric.dressing.study import PARTICIPANT_COLUMNS


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("chapter4")
    t0 = time.perf_counter()
    assert main(["reproduce", "chapter4", "--budget", "quick", "--workers", "2",
                 "--out", str(out)]) == 0
    return out, time.perf_counter() - t0


@pytest.mark.slow
def test_the_quick_study_writes_every_output(study):
    out, _ = study
    for name in ("fig_4_4.png", "fig_4_4.csv", "feasibility.json", "participants.csv",
                 "report.md", "plans/participant3/plan.json",
                 "plans/participant3/instructions.html", "plans/participant3/result.json"):
        assert (out / name).is_file(), name
    feas = json.loads((out / "feasibility.json").read_text())
    for key in ("simulations", "classifier", "accuracy"):
        assert key in feas
    assert feas["simulations"] > 1000  # the shipped campaign, not a toy
    rows = list(csv.DictReader((out / "participants.csv").open()))
    assert [r["participant"] for r in rows] == ["participant3"]
    assert list(rows[0]) == list(PARTICIPANT_COLUMNS)
    r = rows[0]
    assert r["sleeves"] == "left"  # participant 3 was helped with the left sleeve only
    assert 0.0 <= float(r["execution_success_rate"]) <= 1.0 and r["trials"] == "2"
    plan = json.loads((out / "plans/participant3/plan.json").read_text())
    assert {s["arm"] for s in plan["subtasks"]} == {"left"}
    # the plan was checked in cloth simulation (the quick budget: one trial per candidate)
    val = plan["validation"]
    assert val["settings"]["trials"] == 1 and val["simulations"] >= 1
    assert all(s["validation"]["trials"] <= 1 for s in plan["subtasks"])
    assert r["validated"] == str(val["validated"])
    report = (out / "report.md").read_text()
    assert "participant3" in report and "Fig. 4.4" in report and "commit" in report
    assert "checked in cloth simulation" in report
    # which code computed each participant
    assert json.loads((out / "plans/participant3/result.json").read_text())["commit"]
    assert "Computed at: participant3: `" in report
    assert "Partial study" not in report
    # both held-out sets of the shipped campaign, each measured by the study
    assert set(feas["held_out_sets"]) == {"test", "test2"}
    assert "two sets" in report


@pytest.mark.slow
def test_a_report_with_participants_left_says_it_is_partial(study):
    from taskcentric.dressing.study import StudyResult, report

    out, _ = study
    feas = json.loads((out / "feasibility.json").read_text())
    row = json.loads((out / "plans/participant3/result.json").read_text())
    res = StudyResult(out, [row], feas, {}, 1.0, 1, ("participant5", "participant6"))
    text = report(res, budget="quick", seed=0, command="", trials=2)
    assert "Partial study: 1 of 3 participants" in text and "participant5, participant6" in text
    full = report(StudyResult(out, [row], feas, {}, 1.0, 1), budget="quick", seed=0,
                  command="", trials=2)
    assert "Partial study" not in full


@pytest.mark.slow
def test_a_rerun_reuses_the_folder_and_other_settings_are_refused(study, capsys):
    out, first = study
    t0 = time.perf_counter()
    assert main(["reproduce", "chapter4", "--budget", "quick", "--workers", "2",
                 "--out", str(out)]) == 0
    assert time.perf_counter() - t0 < max(20.0, first / 3)
    assert "every participant's result is reused" in (out / "report.md").read_text()
    capsys.readouterr()
    assert main(["reproduce", "chapter4", "--budget", "quick", "--seed", "7",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "seed" in err and len(err.strip().splitlines()) == 1
