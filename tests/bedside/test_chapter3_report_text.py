"""The Chapter 3 report states only what its tables hold (issue 22).

A fake result set that contradicts every outcome today's committed report explains
(no bed movement below the dissertation's count, the centre of pressure far from the
dissertation's 5.00 cm and no better than ours, home 15/15, randomized 80 %, a safety
violation) is written as a study folder's CSVs and study.json and re-rendered: none of
today's outcome-specific explanations or fixed numbers may appear, the computed figures
must, and a confirmation folder beside it is read into the leading table. No run is
simulated.
"""

from __future__ import annotations

import csv
import json
import shutil
from dataclasses import asdict
from pathlib import Path

import pytest

from taskcentric.bedside import study
from taskcentric.bedside.study import (
    CONDITIONS,
    DISSERTATION_3_1,
    FAULT_COLUMNS,
    HEAD_COLUMNS,
    HISTORY,
    HOME_COLUMNS,
    MANNEQUIN_TASKS,
    RANDOMIZED_COLUMNS,
    SHIFTS_CM,
    TABLE_3_1_COLUMNS,
    TABLE_3_2_COLUMNS,
    RunFacts,
    StudySize,
    read_tables,
    rerender,
    study_tables,
)
from taskcentric.evaluation.study import wilson_interval

DOCS = Path(__file__).resolve().parents[2] / "docs"

# what today's development report says whatever its tables hold (issue 22's list)
FIXED_SENTENCES = (
    "6/9 against 3/9", "ties no-position-estimation's 6/9", "the 9 samples stored",
    "within about 2 cm of its real 5.00 cm", "Nothing was tuned to match",
    "**Without bed movement**", "mattress creep", "agree with the model that fits them",
    "1.00 on all their samples", "its time is the setup's simulated time plus",
)


def write_csv(path: Path, columns, rows) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore",
                           lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in columns})


def fake_tables(*, full=7, nbm=2, npe=5, randomized=(240, 300), home_ok=15, violations=1,
                cop_cm=9.80, fit_cm=11.20):
    """Tables with the given figures: Table 3.2's successes fill the shifts in order."""
    counts = {"full": full, "no_bed_movement": nbm, "no_position_estimation": npe}
    t32 = []
    for cond in CONDITIONS:
        cells = [(t, s) for t in ("arm_hygiene", "bathing_legs", "feeding") for s in SHIFTS_CM]
        for i, (task, shift) in enumerate(cells):
            ok = i < counts[cond]
            n = {"feeding": 3, "arm_hygiene": 6, "bathing_legs": 8}[task]
            t32.append({"task": task, "shift_cm": shift, "condition": cond, "success": ok,
                        "goals_reached": n if ok else n - 2, "goals_total": n,
                        "outcome": "success" if ok else "failure",
                        "message": "every goal is reachable" if ok else
                        f"2 of {n} goals are out of reach from where the robot and the bed "
                        "ended up"})
    t31 = [{"condition": c, "successes": counts[c], "trials": 9} for c in CONDITIONS]
    k, n = randomized
    rand = []
    for task in (*MANNEQUIN_TASKS, "all"):
        for cond in CONDITIONS:
            kk, nn = (k, n) if task == "all" else (k // 3, n // 3)
            lo, hi = wilson_interval(kk, nn)
            rand.append({"task": task, "condition": cond, "trials": nn,
                         "success_rate": kk / nn, "ci_low": lo, "ci_high": hi,
                         "successes": kk})
    home = [{"task": t, "trial": i, "success": 5 * j + i < home_ok, "sim_seconds": 160.0,
             "wall_seconds": 2.0, "setup_seconds": 60.0, "user_seconds": 100.0,
             "outcome": "success" if 5 * j + i < home_ok else "failure",
             "message": "every goal is reachable"}
            for j, t in enumerate(("wiping_mouth", "wiping_forehead", "adjusting_blanket"))
            for i in range(5)]
    faults = [{"fault": f, "task": t, "seed": 0, "outcome": "safe_stop",
               "safety_violations": int(f == "run_stop" and t == "feeding") * violations,
               "replans": 0}
              for f in ("run_stop", "tag_lost") for t in MANNEQUIN_TASKS]
    head = [{"person": p, "estimator": e, "images": 10 if p != "all" else 20,
             "error_y_mean_cm": cop_cm if e == "cop" else fit_cm, "error_y_std_cm": 1.0,
             "error_x_mean_cm": 2.0, "ms_per_image": 0.5}
            for p in ("m1_male", "f1_female", "all") for e in ("cop", "body_fit")]
    return {"table_3_1": t31, "table_3_2": t32, "randomized": rand, "home": home,
            "faults": faults, "head_estimation": head}


# TOC's lookups reaching every goal without bed movement: only the count stops the
# no-bed-movement explanation
LOOKUPS = [{"lookup": f"{t}|bed{'_fixed_bed' if c == 'no_bed_movement' else ''}|mannequin|"
            "paper", "task": t, "condition": c, "room": "bed", "samples": 4,
            "reach_min": 1.0, "reach_max": 1.0, "seconds": 100.0, "missed": []}
           for t in MANNEQUIN_TASKS for c in ("full", "no_bed_movement")]


def write_folder(folder: Path, tables, *, seed=0, budget="paper", commit="abc1234def56",
                 study_json=True, lookups=LOOKUPS) -> Path:
    folder.mkdir(parents=True)
    files = {"table_3_1": ("table_3_1.csv", TABLE_3_1_COLUMNS),
             "table_3_2": ("table_3_2.csv", TABLE_3_2_COLUMNS),
             "randomized": ("randomized.csv", RANDOMIZED_COLUMNS),
             "home": ("home.csv", HOME_COLUMNS), "faults": ("faults.csv", FAULT_COLUMNS),
             "head_estimation": ("head_estimation.csv", HEAD_COLUMNS)}
    for name, (file, columns) in files.items():
        write_csv(folder / file, columns, tables[name])
    facts = RunFacts(invocations=({"command": f"taskcentric reproduce chapter3 --seed {seed}",
                                   "commit": commit, "wall_seconds": 100.0, "computed": 10,
                                   "workers": 2},), version="0.1.0", runs=10,
                     run_seconds=50.0, median_run_seconds=2.0, lookups=6, optimizations=24,
                     optimization_seconds=600.0)
    if study_json:
        size = StudySize(randomized_trials=100, fault_seeds=1)
        (folder / "study.json").write_text(json.dumps({
            "schema": 1, "study": "chapter3", "budget": budget, "seed": seed,
            "size": asdict(size), "errors": {}, "facts": asdict(facts),
            "lookups": lookups, "source": "a test's fake"}))
    else:  # an old folder: CSVs and a report.md
        (folder / "report.md").write_text(
            f"# Chapter 3 study in simulation ({budget} budget)\n\nProduced by `taskcentric "
            f"reproduce chapter3` at commit `{commit}` (taskcentric 0.1.0), seed {seed}.\n")
    return folder


@pytest.fixture
def contradicting(tmp_path):
    """The development folder (seed 0) with the contradicting figures, and a confirmation
    run (seed 101) beside it that misses the randomized target; seed 202 not run."""
    dev = write_folder(tmp_path / "chapter3_paper", fake_tables())
    write_folder(tmp_path / "chapter3_confirm_seed101",
                 fake_tables(full=9, randomized=(270, 300), violations=0), seed=101,
                 commit="07c15f1aaaaa", study_json=False)
    return dev


def test_no_fixed_sentence_survives_contradicting_tables(contradicting):
    res = rerender(contradicting)
    text = res.report.read_text()
    for sentence in FIXED_SENTENCES:
        assert sentence not in text, sentence
    # the computed figures instead
    assert "7/9, no position estimation 5/9, no bed movement 2/9" in text
    assert "Randomized full system: 80.0 % of 300 runs" in text
    assert "the target >= 95 %: **not met**" in text
    assert "1 safety violation, 0 raised: **not met**" in text
    assert "**not reproduced** (full 7/9, not 9/9)." in text
    assert "errs by 9.80 cm across the bed on our 2 simulated people, 4.80 cm above" in text
    assert "Ours (body fit) errs by 11.20 cm, no less than the centre of pressure" in text
    assert "15/15 trials against the dissertation's 15/15" in text
    assert "the 4 samples stored" in text
    # the home study's time split into the system's setup and the user's assumed part
    assert "2 min 40 s of simulated time over 15 trials: 1 min 00 s the system's setup, " \
           "1 min 40 s the user's assumed part" in text
    assert "| 2 min 40 s | 1 min 00 s | 1 min 40 s |" in text
    # the ordering is the tables', here the dissertation's own
    assert "Ordering: full > no position estimation > no bed movement (as the " in text


def test_explanations_appear_only_with_their_outcome(tmp_path):
    # no bed movement above the dissertation's 3/9, every task but feeding won at every
    # shift, and fixed-bed lookups reaching every goal: the explanation, computed
    dev = write_folder(tmp_path / "dev", fake_tables(nbm=6, npe=4, cop_cm=3.0, fit_cm=1.5))
    text = rerender(dev).report.read_text()
    assert ("**Without bed movement** our fixed-bed lookups reach arm hygiene and bathing "
            "legs from a flat, lowest bed (TOC's own reach 1.00 on every one of the 4 samples "
            "of each") in text
    assert "feeding, which needs the head rest at >= 55 deg" in text
    assert "count is then 6/9 against the dissertation's 3/9, and exceeds " \
           "no-position-estimation's 4/9" in text
    assert "2.00 cm below its 5.00 cm" in text and "mattress creep" in text
    assert "errs by 1.50 cm, 2.0 times less" in text
    # the same count but a fixed-bed lookup short of every goal: no explanation
    other = [dict(r, reach_min=0.75) if r["condition"] == "no_bed_movement" else r
             for r in LOOKUPS]
    dev2 = write_folder(tmp_path / "dev2", fake_tables(nbm=6), lookups=other)
    assert "**Without bed movement**" not in rerender(dev2).report.read_text()


def test_development_report_leads_with_the_confirmation_runs(contradicting):
    text = rerender(contradicting).report.read_text()
    assert text.index("**Development run** (seed 0)") < text.index("## Confirmation runs") \
        < text.index("Produced by")
    table = text[text.index("## Confirmation runs"):text.index("Produced by")]
    rows = {line.split(" | ")[1]: line for line in table.splitlines()
            if line.startswith("| confirmation") or line.startswith("| this run")}
    # seed 101: read from its CSVs (no study.json: an old folder), its commit from its report
    assert "| 9/9 | 90.0 % (270/300; " in rows["101"]
    assert "**not met**: randomized full 90.0 % < 95 %" in rows["101"]
    assert "`07c15f1aaaaa`: the frozen commit" in rows["101"]
    assert "| 15/15 | 0 in 6 runs |" in rows["101"]
    assert "not run yet" in rows["202"]
    assert "| ran at `abc1234def56` |" in rows["0"]
    assert "not met: Table 3.1 full 7/9, not 9/9; randomized full 80.0 % < 95 %; 1 safety " \
           "violation (not a test: tuned on it)" in rows["0"]
    assert "Every target met on 0 of the 1 confirmation seed(s) run so far (2 registered)" \
        in table


def test_a_confirmation_meeting_every_target_is_met(tmp_path):
    dev = write_folder(tmp_path / "chapter3_paper", fake_tables())
    write_folder(tmp_path / "chapter3_confirm_seed202",
                 fake_tables(full=DISSERTATION_3_1["full"][0], randomized=(290, 300),
                             violations=0), seed=202, commit="0123456789ab")
    text = rerender(dev).report.read_text()
    row = next(line for line in text.splitlines() if line.startswith("| confirmation")
               and " | 202 | " in line)
    assert row.endswith("| **met** |")
    assert "**not the frozen commit**" in row  # 0123456789ab is not 07c15f1


def test_a_confirmation_run_says_so_and_a_quick_run_does_not_lead_with_them(tmp_path):
    conf = write_folder(tmp_path / "chapter3_confirm_seed101", fake_tables(), seed=101,
                        commit="07c15f1bbbbb+dirty")
    text = rerender(conf).report.read_text()
    assert "**Confirmation run** (seed 101, first confirmation)" in text
    assert "the frozen commit, with uncommitted changes under src/" in text
    assert "## Confirmation runs" not in text
    assert "a confirmation run with the method frozen at 07c15f1" in text
    quick = write_folder(tmp_path / "chapter3_quick", fake_tables(), budget="quick")
    text = rerender(quick).report.read_text()
    assert "## Confirmation runs" not in text
    assert "they lead the paper budget's development report" in text


def test_the_history_table_is_the_data(contradicting):
    text = rerender(contradicting).report.read_text()
    body = text[text.index("## How this figure was reached"):]
    for h in HISTORY:
        assert f"| {h.commit} |" in body and h.before in body and h.after in body
    changes = sum(h.kind == "change" for h in HISTORY)
    assert f"{changes} design changes" in body
    assert f"**Tuned on seed 0.** {changes} design changes" in text
    assert HISTORY[0].after.startswith("Table 3.1 full 5/9; randomized full 48.0 %")
    assert HISTORY[-1].after.startswith("Table 3.1 full 9/9; randomized full 96.0 %")


def test_home_split_comes_from_the_runs_states():
    states = [{"name": "configure_model_robot", "start_s": 0.3, "end_s": 31.2},
              {"name": "do_task", "start_s": 40.5, "end_s": 112.1}]
    rec = {"success": True, "sim_seconds": 112.3, "wall_seconds": 2.0, "states": states,
           "outcome": "success", "message": "ok"}
    size = StudySize(mannequin_tasks=(), home_tasks=("wiping_forehead",), home_trials=1,
                     randomized_trials=0, faults=(), head_people=0)
    row = study_tables({"home|wiping_forehead|00": {"record": rec}}, size)["home"][0]
    assert row["user_seconds"] == pytest.approx(71.6)
    assert row["setup_seconds"] == pytest.approx(112.3 - 71.6)
    # a run that never handed over has no user's part
    rec0 = dict(rec, states=states[:1])
    row0 = study_tables({"home|wiping_forehead|00": {"record": rec0}}, size)["home"][0]
    assert row0["user_seconds"] == 0.0


def test_the_committed_folder_rerenders_with_its_own_tables(tmp_path):
    """docs/chapter3_paper has no store: its report comes back from its CSVs (and a
    study.json reconstructed from its report) with every table line as it was."""
    src = DOCS / "chapter3_paper"
    if not (src / "table_3_1.csv").is_file():
        pytest.skip("no committed Chapter 3 folder")
    folder = tmp_path / "chapter3_paper"
    shutil.copytree(src, folder)
    old = (folder / "report.md").read_text()
    res = rerender(folder)
    new = res.report.read_text()
    assert res.unknown == () or (folder / "study.json").is_file()
    for section in ("### Table 3.1", "### Table 3.2", "## Randomized trials",
                    "## Fault matrix", "## TOC's lookups"):
        table = [line for line in study._section(old, section) if line.startswith("| ")]
        assert table, section
        for line in table:
            if "mean simulated time" in line or line.startswith("|---"):
                continue
            assert line in new, line
    assert read_tables(folder)["table_3_1"] == read_tables(src)["table_3_1"]
    # a second re-render reads the study.json the first one wrote: the same report
    assert rerender(folder).report.read_text() == new


def test_a_running_confirmation_and_a_resume_at_another_commit(tmp_path):
    dev = write_folder(tmp_path / "chapter3_paper", fake_tables())
    (tmp_path / "chapter3_confirm_seed101").mkdir()  # being computed: no CSVs yet
    conf = write_folder(tmp_path / "chapter3_confirm_seed202", fake_tables(), seed=202,
                        commit="07c15f1ccccc")
    meta = json.loads((conf / "study.json").read_text())
    # resumed later at another commit, computing nothing: the method still ran at 07c15f1
    meta["facts"]["invocations"].append({"command": "resume", "commit": "fffffffffff1",
                                         "wall_seconds": 1.0, "computed": 0, "workers": 1})
    (conf / "study.json").write_text(json.dumps(meta))
    text = rerender(dev).report.read_text()
    row101 = next(line for line in text.splitlines() if " | 101 | " in line)
    row202 = next(line for line in text.splitlines() if " | 202 | " in line)
    assert row101.endswith("| not finished: no CSVs yet |")
    assert "ran at `07c15f1ccccc`: the frozen commit" in row202
    # a study.json that is not one is refused, naming the file
    (conf / "study.json").write_text("{}")
    with pytest.raises(Exception, match="study.json.*not a chapter3 study.json"):
        rerender(conf)
