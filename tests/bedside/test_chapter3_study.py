"""`reproduce chapter3`: the study's jobs, outputs, figures' intervals and resume.

The small end-to-end study injects fixed configurations instead of TOC's lookups
(building them takes minutes); the quick budget through the CLI, with its real
lookups built on a fresh cache, is the slow test CI runs.
"""

from __future__ import annotations

import csv
import time

import pytest

from taskcentric.bedside import study
from taskcentric.bedside.study import (
    BUDGETS,
    FAULT_COLUMNS,
    HEAD_COLUMNS,
    HOME_COLUMNS,
    RANDOMIZED_COLUMNS,
    TABLE_3_1_COLUMNS,
    TABLE_3_2_COLUMNS,
    StudySize,
    figure_data_3_1,
    figure_data_randomized,
    lookup_jobs,
    randomized_draw,
    run_study,
    study_jobs,
)
from taskcentric.bedside.system import Selection
from taskcentric.digest import ProblemMismatchError
from taskcentric.evaluation.study import wilson_interval

# what `toc optimize --task feeding --env bed --budget quick` chose for the centred person
FEEDING = [{"base": {"x": 1.138816, "y": -0.906091, "theta": -6.281968}, "torso": 0.288522,
            "bed": {"height": 0.000271, "head_rest_deg": 63.305009}}]
# what the quick lookup chose for wiping the forehead in the home room
HOME = [{"base": {"x": 0.502101, "y": 0.956886, "theta": -3.187199}, "torso": 0.298456,
         "bed": {"height": 0.019745, "head_rest_deg": 40.337880}}]
TINY = StudySize(lookup_budget="quick", mannequin_tasks=("feeding",), shifts_cm=(0.0,),
                 randomized_trials=1, home_tasks=("wiping_forehead",), home_trials=1,
                 faults=("run_stop",), fault_seeds=1, fault_tasks="one", head_people=1,
                 head_images=3)
CSVS = {"head_estimation.csv": HEAD_COLUMNS, "table_3_1.csv": TABLE_3_1_COLUMNS,
        "table_3_2.csv": TABLE_3_2_COLUMNS, "randomized.csv": RANDOMIZED_COLUMNS,
        "home.csv": HOME_COLUMNS, "faults.csv": FAULT_COLUMNS}
FIGURES = ("table_3_1.png", "randomized.png", "head_estimation.png", "home_states.png")


def fixed_selector(task, room, person, condition, budget):
    """Fixed configurations in place of TOC's lookup (the bed left alone without bed
    movement, as TOC's choice on the fixed bed)."""
    configs = HOME if room == "bedroom_home" else FEEDING
    if condition == "no_bed_movement":
        configs = [{**c, "bed": None} for c in configs]
    return lambda offsets: Selection(configs, dict(offsets), 0.0)


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_paper_jobs_are_the_dissertations_and_the_issues(tmp_path):
    jobs = study_jobs(BUDGETS["paper"], 0, tmp_path)
    kinds = {}
    for j in jobs.values():
        kinds[j["kind"]] = kinds.get(j["kind"], 0) + 1
    # 3 tasks x 3 shifts x 3 conditions; >= 100 per (task, condition); 3 x 5 home
    # trials; every fault x 3 tasks x 5 seeds; one head-estimation table
    assert kinds == {"table": 27, "randomized": 900, "home": 15, "fault": 7 * 3 * 5,
                     "head": 1}
    assert {j["spec"]["person"] for j in jobs.values() if j["kind"] == "table"} == {"mannequin"}
    assert {j["spec"]["shift_y"] for j in jobs.values() if j["kind"] == "table"} == {
        -0.15, 0.0, 0.15}
    home = [j for j in jobs.values() if j["kind"] == "home"]
    assert {(j["spec"]["room"], j["spec"]["person"]) for j in home} == {("bedroom_home", "henry")}
    # no position estimation shares the full system's lookup: 3 x 2 mannequin + 3 home
    lk = lookup_jobs(jobs)
    assert len(lk) == 9
    assert sum(1 for k in lk if "_fixed_bed" in k) == 3
    assert next(iter(lk.values()))["task"] == "bathing_legs"  # costliest first


def test_randomized_draws_are_seeded_paired_and_in_range(tmp_path):
    draws = [randomized_draw(0, i) for i in range(200)]
    assert draws[:3] == [randomized_draw(0, i) for i in range(3)]
    assert randomized_draw(1, 0) != draws[0]
    assert all(abs(d["shift_y"]) <= 0.15 and abs(d["shift_x"]) <= 0.05 for d in draws)
    assert all(1.70 <= d["stature_m"] <= 1.80 and 48 <= d["mass_kg"] <= 80 for d in draws)
    # the shifts cover the range, not a corner of it
    ys = sorted(d["shift_y"] for d in draws)
    assert ys[0] < -0.13 and ys[-1] > 0.13
    # trial i is the same situation for every task and condition
    jobs = study_jobs(StudySize(randomized_trials=2, faults=(), home_trials=0), 0, tmp_path)
    trial0 = [j["spec"] for k, j in jobs.items() if k.startswith("randomized|")
              and k.endswith("|0000")]
    assert len(trial0) == 9
    assert len({(s["shift_x"], s["shift_y"], s["seed"], s["person"]) for s in trial0}) == 1


def test_figures_draw_wilson_intervals():
    rows = [{"condition": "full", "successes": 9, "trials": 9},
            {"condition": "no_bed_movement", "successes": 3, "trials": 9},
            {"condition": "no_position_estimation", "successes": 0, "trials": 9}]
    data = figure_data_3_1(rows)
    for d, r in zip(data, rows):
        lo, hi = wilson_interval(r["successes"], r["trials"])
        rate, minus, plus = d["ours"]
        assert rate == pytest.approx(100 * r["successes"] / 9)
        assert rate - minus == pytest.approx(100 * lo) and rate + plus == pytest.approx(100 * hi)
        # an interval at 0 or 1 is not empty (a Wilson interval, not +- sd)
        assert minus + plus > 10
    # the dissertation's bars too: 3/9 -> Wilson [12.1 %, 64.6 %]
    _, m, p = data[1]["dissertation"]
    assert 100 / 3 - m == pytest.approx(12.06, abs=0.05)
    assert 100 / 3 + p == pytest.approx(64.58, abs=0.05)
    rand = figure_data_randomized([{"task": "feeding", "condition": "full", "trials": 100,
                                    "successes": 97}])
    lo, hi = wilson_interval(97, 100)
    rate, minus, plus = rand[0]["bar"]
    assert (rate - minus, rate + plus) == (pytest.approx(100 * lo), pytest.approx(100 * hi))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("chapter3")
    t0 = time.perf_counter()
    res = run_study(out, budget="quick", size=TINY, select_factory=fixed_selector)
    return out, res, time.perf_counter() - t0


def test_tiny_study_writes_every_table_with_its_columns(tiny):
    out, res, seconds = tiny
    assert not res.errors and res.computed == 9  # 3 + 3 randomized + home + fault + head
    for name, columns in CSVS.items():
        rows = read(out / name)
        assert tuple(rows[0]) == columns, name
    t31 = read(out / "table_3_1.csv")
    assert [r["condition"] for r in t31] == ["full", "no_bed_movement",
                                             "no_position_estimation"]
    assert all(r["trials"] == "1" for r in t31)
    # the bed never moves without bed movement: feeding's posture fails there
    t32 = {r["condition"]: r for r in read(out / "table_3_2.csv")}
    assert t32["no_bed_movement"]["success"] == "False"
    assert t32["full"]["goals_total"] == "3"
    rand = read(out / "randomized.csv")
    assert all(float(r["ci_low"]) <= float(r["success_rate"]) <= float(r["ci_high"])
               for r in rand)
    home = read(out / "home.csv")
    assert len(home) == 1 and float(home[0]["sim_seconds"]) > 60  # the user's part included
    # the home room's head is free to turn: the run's check takes any of its head angles
    assert "one of the room's head angles" in (out / "report.md").read_text()
    faults = read(out / "faults.csv")
    assert faults[0]["fault"] == "run_stop" and faults[0]["safety_violations"] == "0"
    head = read(out / "head_estimation.csv")
    assert {r["estimator"] for r in head} == {"cop", "body_fit"}
    assert {r["person"] for r in head} >= {"all"}


def test_tiny_study_report_and_figures(tiny):
    out, _, _ = tiny
    report = (out / "report.md").read_text()
    for text in ("## §3.4 Head position estimation", "### Table 3.1", "### Table 3.2",
                 "## Randomized trials", "## §3.6 Home study (Table 3.3)", "## Fault matrix",
                 "## Differences from the dissertation", "100 % (9/9)", "33 % (3/9)",
                 "78 % (7/9)", "5.00 +- 2.54", "3 min 33 s", "Wilson", "commit", "Wall time"):
        assert text in report, text
    for name in FIGURES:
        assert (out / name).stat().st_size > 10_000, name
        assert f"]({name})" in report


def test_tiny_study_resumes_without_recomputing(tiny):
    out, first, seconds = tiny
    t0 = time.perf_counter()
    again = run_study(out, budget="quick", size=TINY, select_factory=fixed_selector)
    assert again.computed == 0 and not again.errors
    assert time.perf_counter() - t0 < seconds / 2
    assert again.tables["table_3_2"] == first.tables["table_3_2"]
    # a run lost from the store (a killed study) is the only one recomputed
    from taskcentric.toc.store import ResultStore

    with ResultStore(out / "study.sqlite", study.study_problem(TINY, budget="quick",
                                                               seed=0)) as store:
        assert store.delete("table|feeding|+0|full")
    third = run_study(out, budget="quick", size=TINY, select_factory=fixed_selector)
    assert third.computed == 1
    assert third.tables["table_3_1"] == first.tables["table_3_1"]


def test_another_study_in_the_same_folder_is_refused(tiny):
    out, _, _ = tiny
    with pytest.raises(ProblemMismatchError, match="seed"):
        run_study(out, budget="quick", size=TINY, seed=1, select_factory=fixed_selector)


def test_interrupted_study_keeps_the_finished_runs(tmp_path):
    size = StudySize(lookup_budget="quick", mannequin_tasks=("feeding",), shifts_cm=(0.0,),
                     conditions=("full", "no_bed_movement"), randomized_trials=0,
                     home_tasks=(), faults=(), head_people=0)
    calls = []

    def stop(done, total, note):
        calls.append(note)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(tmp_path, budget="quick", size=size, select_factory=fixed_selector,
                  progress=stop)
    res = run_study(tmp_path, budget="quick", size=size, select_factory=fixed_selector)
    assert res.computed == 1  # the run finished before Ctrl-C was kept


@pytest.mark.parametrize("args,pattern", [
    (["--budget", "huge"], "quick"),
    (["--workers", "0"], "1, 256"),
    (["--seed", "-1"], "4294967295"),
    (["--out", ""], "empty|not valid"),
])
def test_bad_study_input_writes_nothing(tmp_path, capsys, args, pattern):
    import re

    from taskcentric.cli import main

    out = tmp_path / "study"
    argv = ["reproduce", "chapter3", *args]
    if "--out" not in args:
        argv += ["--out", str(out)]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and re.search(pattern, err), err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_ctrl_c_exits_130(tmp_path, monkeypatch, capsys):
    from taskcentric.cli import main

    def interrupted(*a, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(study, "run_study", interrupted)
    assert main(["reproduce", "chapter3", "--budget", "quick", "--out", str(tmp_path)]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_bad_sizes_are_refused():
    with pytest.raises(Exception, match="wiping_mouth|mannequin_tasks"):
        StudySize(mannequin_tasks=("wiping_nose",)).check()
    with pytest.raises(Exception, match="tag_lost"):
        StudySize(faults=("meteor",)).check()
    with pytest.raises(Exception, match="15 cm"):
        StudySize(shifts_cm=(30.0,)).check()


@pytest.mark.slow
def test_quick_budget_cli_on_a_fresh_cache(tmp_path, monkeypatch, capsys):
    """What CI runs: the whole quick budget, its lookups built from nothing."""
    from taskcentric.cli import main

    monkeypatch.setenv("TASKCENTRIC_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "study"
    t0 = time.perf_counter()
    code = main(["reproduce", "chapter3", "--budget", "quick", "--workers", "2", "--out",
                 str(out)])
    seconds = time.perf_counter() - t0
    printed = capsys.readouterr()
    assert code == 0, printed.err[-2000:]
    for name, columns in CSVS.items():
        assert tuple(read(out / name)[0]) == columns
    assert len(read(out / "table_3_2.csv")) == 27
    assert len(read(out / "head_estimation.csv")) == 2 * 8 + 2  # per person and pooled
    assert len(read(out / "home.csv")) == 3
    assert len(read(out / "faults.csv")) == 7
    assert all(r["safety_violations"] == "0" for r in read(out / "faults.csv"))
    for name in FIGURES:
        assert (out / name).is_file()
    print(f"quick budget on a fresh cache: {seconds:.0f} s")
