"""The Chapter 2 report's sentences come from its own tables (issue 22, deliverables 5-6).

A small fake result set contradicts every outcome-specific explanation of today's
report (the dissertation's TOC beats the default method, the baselines in another
order, a pair below 85 %, TOC at the dissertation's figures): none of them may
be printed, the computed sentences must say what the fake shows, and the
confirmation folders beside it lead the report with a missed target as not met.
Re-rendering a copy of the committed development run prints today's
explanations again and leaves its tables as they were.
"""

import csv
import json
import shutil
from pathlib import Path

import pytest

from taskcentric.evaluation.methods import METHODS
from taskcentric.evaluation.study import render_report, study_problem
from taskcentric.evaluation.study_report import DESIGN_HISTORY
from taskcentric.toc.store import ResultStore

DOCS = Path(__file__).resolve().parents[2] / "docs" / "chapter2_paper"
TRIALS = 40
PAIRS = (("bed", "cleaning_arms"), ("bed", "shaving"), ("wheelchair", "feeding"))
# successes of 40 per pair and method: TOC reaches the dissertation's stated 100 % on
# both bed tasks and 91.7 % pooled (its 90.6 % inside our interval); toc_robust stays
# below it (85.0 %) with bed cleaning arms at 80 %; the baselines run
# capability_map_collision > capability_map > ik, each inside our interval of the
# dissertation's figure; the original code's error model changes nothing
SUCCESSES = {
    "toc": (40, 40, 30),
    "toc_robust": (32, 36, 34),
    "ik": (18, 18, 18),
    "capability_map": (20, 20, 20),
    "capability_map_collision": (22, 22, 22),
}
TODAYS_EXPLANATIONS = ("Why we think they differ", "The error model.", "The models.",
                       "The search.", "narrows for", "widens for", "heading",
                       "capsule model", "CMA-ES")


def fake_row(env, task, method, k):
    success = [i < k for i in range(TRIALS)]
    return {"env": env, "task": task, "method": method, "n_configs": 1,
            "success_rate": k / TRIALS, "accuracy_mean": (k + 0.5 * (TRIALS - k)) / TRIALS,
            "accuracy_std": 0.1, "seconds": 1.0, "score": 1.0, "configs": [],
            "success": success, "accuracy": [1.0 if s else 0.5 for s in success],
            "success_original_code": success, "evaluations": 1}


def fake_study(folder: Path, seed: int) -> Path:
    """A study folder holding only a store of fake rows, bound to today's problem."""
    folder.mkdir()
    problem = study_problem(["bed", "wheelchair"], ["cleaning_arms", "shaving", "feeding"],
                            METHODS, budget="quick", trials=TRIALS, seed=seed)
    with ResultStore(folder / "study.sqlite", problem) as store:
        for method, ks in SUCCESSES.items():
            for (env, task), k in zip(PAIRS, ks, strict=True):
                store.put(f"{env}|{task}|{method}|{TRIALS}", {},
                          fake_row(env, task, method, k), 1.0)
    return folder


def fake_confirmation(folder: Path, pooled: float, pairs: dict) -> None:
    """A confirmation folder as a finished study leaves it (pooled.json, results.csv)."""
    folder.mkdir()
    (folder / "pooled.json").write_text(json.dumps({
        "toc_robust": {"success_rate": pooled, "success_original_code": pooled + 0.01},
        "toc": {"success_rate": 0.8, "success_original_code": 0.85}}))
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=("env", "task", "method", "success_rate"))
        w.writeheader()
        for (env, task), v in pairs.items():
            w.writerow({"env": env, "task": task, "method": "toc_robust", "success_rate": v})
            w.writerow({"env": env, "task": task, "method": "toc", "success_rate": v - 0.1})


def test_a_result_set_that_contradicts_todays_explanations_prints_none_of_them(tmp_path):
    dev = fake_study(tmp_path / "chapter2_paper", seed=0)
    # seed 101 misses the every-pair target, seed 202 the pooled one
    fake_confirmation(tmp_path / "chapter2_confirm_seed101", 0.95,
                      {("bed", "shaving"): 0.99, ("bed", "cleaning_legs"): 0.80})
    fake_confirmation(tmp_path / "chapter2_confirm_seed202", 0.90,
                      {("bed", "shaving"): 0.90, ("wheelchair", "feeding"): 0.88})
    render_report(dev)
    text = (dev / "report.md").read_text()

    for sentence in TODAYS_EXPLANATIONS:
        assert sentence not in text
    assert "**Development run** (seed 0)" in text
    # the leading table: the confirmation folders beside, then this run
    assert text.index("## Confirmation runs") < text.index("## How this figure") < text.index(
        "## Pooled")
    assert ("| confirmation | 101 | chapter2_confirm_seed101 | 95.0 % | 96.0 % | "
            "cleaning_legs in the bed 80.0 % | 80.0 % | met | **not met** |") in text
    assert ("| confirmation | 202 | chapter2_confirm_seed202 | 90.0 % | 91.0 % | "
            "feeding in the wheelchair 88.0 % | 80.0 % | **not met** | met |") in text
    assert ("| development | 0 | this run | 85.0 % | 85.0 % | cleaning_arms in the bed 80.0 % "
            "| 91.7 % | - | - |") in text
    assert ("reaches 95.0 %, 90.0 % pooled (seed 101, 202), against 85.0 % on the development "
            "seed (+7.5 points on average); the pooled target is met on 1 of 2, every pair "
            ">= 85.0 % on 1 of 2.") in text
    for h in DESIGN_HISTORY:
        assert f"| {h.change} | {h.commit} | {h.before} | {h.after} | {h.source} |" in text
    assert "This run (seed 0, development): toc_robust 85.0 % pooled." in text
    # orderings and comparisons as the fake has them
    assert ("Ordered by pooled success: toc 91.7 % > toc_robust 85.0 % > "
            "capability_map_collision 55.0 % > capability_map 50.0 % > ik 45.0 %.") in text
    assert ("here toc > capability_map_collision > capability_map > ik (not the "
            "dissertation's order)") in text
    assert ("The default method, toc_robust, is below TOC by 6.7 points pooled (p = 0.37, not "
            "significant at 0.05)") in text
    assert ("it is below TOC on 2 of 3 pairs: cleaning_arms in the bed 80.0 % against 100.0 %, "
            "shaving in the bed 90.0 % against 100.0 % (p < 0.05 on 0 of them).") in text
    assert "- TOC's pairs below 85.0 % here, lowest first: 1 of 3 (feeding in the" in text
    assert ("toc_robust's lowest pair: cleaning_arms in the bed, 80.0 %; pairs below 85.0 %: "
            "1 of 3 (cleaning_arms in the bed 80.0 %).") in text
    assert "- toc: 91.7 % against 90.6 % (+1.1 points, the dissertation's figure within" in text
    assert ("- shaving in the bed (toc): the text states 100 %; ours 100.0 % (100.0 % under "
            "the original code's error model), the stated figure within our 95 % interval."
            ) in text
    assert "Shaving with and without the wall" not in text  # no such row in the fake


def test_a_confirmation_runs_report_is_labelled_and_has_the_development_figure_beside(tmp_path):
    fake_study(tmp_path / "chapter2_paper", seed=0)
    render_report(tmp_path / "chapter2_paper")
    conf = fake_study(tmp_path / "chapter2_confirm_seed101", seed=101)
    render_report(conf)
    text = (conf / "report.md").read_text()
    assert ("**Confirmation run** (seed 101, first confirmation): the method frozen at commit "
            "07c15f1") in text
    assert ("| confirmation | 101 | this run | 85.0 % | 85.0 % | cleaning_arms in the bed "
            "80.0 % | 91.7 % | **not met** | **not met** |") in text
    assert ("| confirmation | 202 | chapter2_confirm_seed202 | not found beside this folder |"
            in text)
    assert "| development | 0 | chapter2_paper | 85.0 % |" in text
    assert "the pooled target is met on 0 of 1, every pair >= 85.0 % on 0 of 1." in text


def test_rerendering_the_development_run_keeps_its_tables_and_todays_explanations(tmp_path):
    if not (DOCS / "study.sqlite").is_file():
        pytest.skip("docs/chapter2_paper/study.sqlite is not in this checkout")
    copy = tmp_path / "chapter2_paper"
    shutil.copytree(DOCS, copy)
    pngs = {p.name: p.read_bytes() for p in copy.glob("*.png")}
    render_report(copy)  # nothing recomputed: no capability map, job or robustness map
    assert (copy / "results.csv").read_text() == (DOCS / "results.csv").read_text()
    before, after = (json.loads((d / "pooled.json").read_text()) for d in (DOCS, copy))
    assert after.keys() == before.keys()
    for m in before:
        assert after[m].keys() == before[m].keys()
        for k, v in before[m].items():
            assert after[m][k] == (None if v is None else pytest.approx(v, rel=1e-9)), (m, k)
    assert {p.name: p.read_bytes() for p in copy.glob("*.png")} == pngs
    assert not (copy / "cache").exists()
    text = (copy / "report.md").read_text()
    assert "not checked against today's" in text  # its store predates recorded problems
    assert ("narrows for toc (-7.6 -> -0.2 points), ik (-9.6 -> -6.8 points); it widens for "
            "capability_map (+4.0 -> +7.2 points)") in text
    assert "moves a goal 0.8 m from the base by 7 cm" in text
    assert "The models." in text and "ik -6.8 points" in text
    assert ("The search." in text and "missed here: shaving in the bed 66.5 %, cleaning_arms "
            "in the bed 70.0 %") in text
    assert "The default method, toc_robust, is above TOC by 14.9 points pooled" in text
    assert "pairs below 85.0 %: none." in text
    assert ("TOC's pairs below 85.0 % here, lowest first: 7 of 17 (cleaning_legs in the bed "
            "32.0 %, shaving in the bed 66.5 %") in text
    assert ("| development | 0 | this run | 97.9 % | 99.0 % | cleaning_legs in the bed 87.5 %"
            in text)
    assert "No confirmation run of the default method is here yet" in text


def test_a_store_computed_for_other_inputs_is_refused_saying_what_differs(tmp_path, monkeypatch):
    from taskcentric.digest import ProblemMismatchError
    from taskcentric.evaluation import study

    monkeypatch.setattr(study, "__version__", "0.0.1")
    folder = fake_study(tmp_path / "chapter2_paper", seed=0)
    monkeypatch.undo()
    with pytest.raises(ProblemMismatchError, match=r"version.*re-run the study"):
        render_report(folder)
    assert not (folder / "report.md").exists()
