"""The Chapter 4 report's text (issue 22): the confirmation run leads, every figure and
ordering is computed from the report's own tables, explanations print only when their
outcome is there, the history table names real commits, and the feasibility figures
(the radius rule as the original ran it, the classifier's headline on ``test2``)."""

from __future__ import annotations

import csv
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from taskcentric.dressing import feasibility as F
from taskcentric.dressing import study
from taskcentric.dressing.study import HISTORY, StudyResult, feasibility_report, report
from taskcentric.protocol import MODEL_GAP_SEED

PERTS = ("friction", "stretch", "bending", "gown_size", "arm_dimensions", "arm_motion_10deg",
         "all")


# ---------------------------------------------------------------------- fakes
def _head(acc: float, n: int, share: float, **extra) -> dict:
    return {"accuracy": acc, "correct": round(acc * n), "balanced_accuracy": acc, "n": n,
            "feasible_share": share, "precision": acc, **extra}


def _rule(test2: tuple[float, float], test: tuple[float, float], share: float = 0.8,
          **extra) -> dict:
    sets = {"test": {"forearm": _head(test[0], 150, share, **extra),
                     "whole": _head(test[1], 150, share, **extra)},
            "test2": {"forearm": _head(test2[0], 300, share, **extra),
                      "whole": _head(test2[1], 300, share, **extra)}}
    pooled = {h: _head(round((test[i] * 150 + test2[i] * 300) / 450, 4), 450, share, **extra)
              for i, h in enumerate(("forearm", "whole"))}
    return {"headline_set": "test2", "held_out_sets": sets, "held_out_pooled": pooled,
            "accuracy": {"forearm": test2[0], "whole": test2[1]},
            "accuracy_pooled": {h: v["accuracy"] for h, v in pooled.items()}}


def _feasibility(learned=((0.99, 0.97), (0.98, 0.947)), radius=((0.83, 0.80), (0.85, 0.82)),
                 no_neighbour: float = 0.89, flip: dict | None = None) -> dict:
    with_n = {"n": 32, "accuracy": 0.8}
    return {"simulations": 1420, "classifier": {"forearm": "mlp", "whole": "mlp"},
            **_rule(*learned),
            "radius_rule": _rule(*radius, share=0.8, no_neighbour_share=no_neighbour,
                                 with_neighbour=with_n),
            "radius_rule_strict": _rule((0.24, 0.27), (0.25, 0.25), share=0.8,
                                        no_neighbour_share=no_neighbour,
                                        with_neighbour=with_n),
            "flip": flip or {}}


def _row(name: str, k: int, trials: int = 20, plan_s: float = 300.0,
         sequence: str = "left whole_arm") -> dict:
    return {"participant": name, "sleeves": "left", "sequence": sequence,
            "plan_seconds": plan_s, "cloth_success": True,
            "execution_success_rate": round(k / trials, 4), "trials": trials,
            "max_force_n": 2.0, "stops": 0, "failures": {}, "commit": "abc123"}


def _write_model_gap(out: Path, wins: dict[str, dict[str, int]], arm: float = 1.0,
                     failure: str = "left whole_arm: caught (tool_collision)",
                     summary_off: int = 0, kinds: tuple[str, ...] = PERTS) -> None:
    """A small fake pair ``model_gap.csv`` / ``model_gap_trials.csv`` (10 trials per
    perturbation, 20 for ``all`` and ``matched``): ``wins[name][perturbation]`` trials
    succeed; ``summary_off`` adds that many successes to the summary's first row (files
    disagree); ``kinds``: the perturbations written (``matched`` among them or not)."""
    trials = []
    for name, per in wins.items():
        for p in kinds:
            n = 20 if p in ("all", "matched") else 10
            for t in range(n):
                ok = t < per.get(p, n)
                trials.append({"participant": name, "perturbation": p, "trial": t,
                               "success": ok, "arm_fraction": arm if ok else 0.25,
                               "failure": "" if ok else failure, "friction": 1.1,
                               "gown_scale": 0.9})
    with (out / "model_gap_trials.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(trials[0]))
        w.writeheader()
        w.writerows(trials)
    with (out / "model_gap.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["participant", "perturbation", "trials",
                                           "success_rate", "arm_fraction_mean"])
        w.writeheader()
        first = True
        for name in wins:
            for p in (*kinds, "pooled"):
                rs = [t for t in trials if t["participant"] == name and (
                      t["perturbation"] == p or (p == "pooled" and t["perturbation"] != "matched"))]
                k = sum(t["success"] for t in rs) + (summary_off if first else 0)
                first = False
                w.writerow({"participant": name, "perturbation": p, "trials": len(rs),
                            "success_rate": round(k / len(rs), 4),
                            "arm_fraction_mean": round(float(np.mean(
                                [t["arm_fraction"] for t in rs])), 4)})


def _report(out: Path, rows: list[dict], fe: dict, fig: dict | None = None) -> str:
    fig = fig if fig is not None else {"cells": 6, "counts": {"success": 2, "caught": 2,
                                                              "missed": 2},
                                       "success_centroid_z_m_within_30deg": 0.086}
    return report(StudyResult(out, rows, fe, fig, 1.0, 0), budget="paper", seed=0,
                  command="taskcentric reproduce chapter4 --out X", trials=20)


# ---------------------------------------------------------------------- the model gap
def test_the_report_leads_with_the_model_gap_confirmation(tmp_path):
    _write_model_gap(tmp_path, {"participant3": {"friction": 9, "all": 18},
                                "participant6": {}})
    text = _report(tmp_path, [_row("participant3", 20), _row("participant6", 19)],
                   _feasibility())
    sec = text.index("## Execution under a model gap (confirmation)")
    assert sec < text.index("## Fig. 4.4") < text.index("## The feasibility space")
    lead = text[sec:text.index("## Fig. 4.4")]
    assert f"execution seed {MODEL_GAP_SEED}" in lead and "**Confirmation run**" in lead
    # pooled per participant over all its model-gap trials (8 x 10 + 20 = 80)
    assert "| participant3 | 9/10 | 10/10 | 10/10 | 10/10 | 10/10 | 10/10 | 18/20 | 77/80 " in lead
    assert "| participant6 | 10/10 | 10/10 | 10/10 | 10/10 | 10/10 | 10/10 | 20/20 | 80/80 " in lead
    # the matched model's figure beside it (participants.csv's execution_success_rate)
    assert re.search(r"\| 77/80 \([^)]*\) \| 20/20 \([^)]*\) \| met \|", lead)
    assert re.search(r"\| 80/80 \([^)]*\) \| 19/20 \([^)]*\) \| met \|", lead)
    assert "pooled execution success under the model gap 96.2 %-100.0 % across the 2 " \
           "participants run; the matched model (development, seed 0) gave 95.0 %-100.0 %" \
           in lead
    # only two of the six built-in participants ran: the target is not met
    assert "every built-in participant: **not met** (2 of 6 at or above; not run: " in lead
    # arm fraction: mean and distribution over the 160 trials (3 failed at 0.25)
    mean = (157 * 1.0 + 3 * 0.25) / 160
    assert f"| all | 160 | {mean:.3f} | 0.250 | 1.000 | 1.000 |" in lead
    assert f"Mean arm fraction dressed >= 0.9: **met** ({mean:.3f})" in lead
    assert ("Failing trials (3 of 160): participant3: left whole_arm: caught (tool_collision) "
            "x3 (friction 1, all 2).") in lead
    assert "disagree" not in lead


def test_matched_trials_stay_out_of_the_gaps_figures(tmp_path):
    _write_model_gap(tmp_path, {"participant3": {"friction": 9, "all": 18, "matched": 0}},
                     kinds=(*PERTS, "matched"))
    text = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    lead = text[text.index("## Execution under a model gap"):text.index("## Fig. 4.4")]
    assert "| participant3 | 9/10 | 10/10 | 10/10 | 10/10 | 10/10 | 10/10 | 18/20 | 77/80 " in lead
    assert "| matched |" not in lead and "| 0/20 |" not in lead
    assert "The matched model in the same run (its seed and controller, no departure): " \
           "participant3 0/20 (not part of the gap's figures)." in lead
    assert "Failing trials (3 of 80)" in lead


def test_without_the_model_gap_files_the_report_says_it_is_not_run(tmp_path):
    text = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    lead = text[text.index("## Execution under a model gap"):text.index("## Fig. 4.4")]
    assert "Not run yet" in lead and str(MODEL_GAP_SEED) in lead
    assert "Headline (confirmation)" not in text and "**met**" not in text


def test_another_seed_is_not_called_the_confirmation(tmp_path):
    _write_model_gap(tmp_path, {"participant3": {}})
    (tmp_path / "model_gap.json").write_text('{"seed": 7, "commit": "0123abcd"}')
    lead = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    assert "**Not the confirmation**" in lead and "execution seed 7" in lead
    assert "**Confirmation run**" not in lead and "computed at `0123abcd`" in lead


def test_files_that_disagree_and_files_that_are_malformed_are_said(tmp_path):
    _write_model_gap(tmp_path, {"participant3": {"friction": 8}}, summary_off=1)
    text = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    assert "**The two files disagree** for participant3 friction (9/10 in `model_gap.csv`, " \
           "8/10 in the trials)" in text
    (tmp_path / "model_gap.csv").write_text("participant,perturbation\nparticipant3,all\n")
    text = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    assert "The confirmation run's files cannot be read" in text and "model_gap.csv" in text


# ---------------------------------------------------------------------- deliverable 5
TODAYS_EXPLANATIONS = (
    "met by both heads",          # the classifier's headline meets the target
    "ahead of it",                # the classifier beats the radius rule
    "says little beyond that share",  # the radius rule without neighbours ~ feasible share
    "**met**",                    # a model-gap target met
    "target met",                 # a per-set target met
    "below the dissertation's",   # Fig. 4.4's centroid below 0.10 m
    "30 min: met",                # the plan time
    "No trial failed",
    "most poses have none",       # the old fixed radius sentence
    "one pose short",             # the old fixed second-set sentence (outside the history)
)


def test_no_explanation_is_printed_when_its_outcome_is_not_there(tmp_path):
    """A fake result set that contradicts every outcome today's report explains."""
    fe = _feasibility(learned=((0.90, 0.80), (0.91, 0.81)),     # below target, below radius
                      radius=((0.93, 0.92), (0.94, 0.93)), no_neighbour=0.0,
                      flip={"n": 60, "forearm_flip_rate": 0.0, "whole_flip_rate": 0.05,
                            "per_variant": {
                                "gown_-5%": {"n": 30, "forearm_flip_rate": 0.0,
                                             "whole_flip_rate": 0.1, "whole_flips": 3,
                                             "whole_to_infeasible": 0},
                                "friction_x0.8": {"n": 30, "forearm_flip_rate": 0.0,
                                                  "whole_flip_rate": 0.0}}})
    _write_model_gap(tmp_path, {"participant3": {p: 5 for p in PERTS}}, arm=0.5)
    rows = [_row("participant3", 10, plan_s=2400.0, sequence="left forearm -> left upper_arm")]
    fig = {"cells": 6, "counts": {"success": 1, "caught": 0, "missed": 5},
           "success_centroid_z_m_within_30deg": 0.14}
    text = _report(tmp_path, rows, fe, fig)
    history = text.index("## How this figure was reached")
    body = text[:history]
    for phrase in TODAYS_EXPLANATIONS:
        assert phrase not in body, phrase
    # what is printed instead, computed from the fakes
    assert "target >= 95.0 %: not met." in body
    assert "the learned classifier is behind it by 3.0 points (forearm), behind it by 12.0 " \
           "points (whole arm)" in body
    assert "0.0 % of these poses have no labelled pose within 7.5 deg" in body
    assert "4.0 cm above the dissertation's" in body
    assert "longest plan 40.0 min (target 30 min: not met)" in body
    assert "participants at >= 90.0 % execution success: 0 of 1" in body
    assert "Here 0 of 1 plans dress each sleeve with a single whole-arm subtask" in body
    assert "every built-in participant: **not met**" in body
    assert "below: participant3 43.8 %" in body  # 6 x 5 of 10 and 5 of 20: 35 of 80
    assert f"Mean arm fraction dressed >= 0.9: **not met** ({(35 * 0.5 + 45 * 0.25) / 80:.3f})" \
        in body
    assert "0 of its 3 whole-arm flips from feasible to infeasible" in body


def test_todays_explanations_are_printed_when_their_outcome_is_there(tmp_path):
    """The counterpart: the phrases the test above forbids do appear on today's outcomes
    (so that test cannot pass by the phrases being gone altogether)."""
    _write_model_gap(tmp_path, {"participant3": {}})
    text = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    for phrase in ("met by both heads", "ahead of it", "says little beyond that share",
                   "**met**", "target met", "below the dissertation's", "30 min: met",
                   "No trial failed"):
        assert phrase in text, phrase


# ---------------------------------------------------------------------- deliverable 6
def test_the_history_table_lists_every_change_with_its_commit(tmp_path):
    text = _report(tmp_path, [_row("participant3", 20)], _feasibility())
    sec = text[text.index("## How this figure was reached"):]
    assert sec.count("\n| ") == 1 + len(HISTORY)  # header + one row per change
    for h in HISTORY:
        assert h.before in sec and h.after in sec
        if h.commit:
            assert f"`{h.commit}`" in sec
    figures = " ".join(h.before + " " + h.after for h in HISTORY)
    for pair in ("8 trials", "12 cloth-simulation trials"):
        assert pair in " ".join(h.change for h in HISTORY)
    assert "94.7 %" in figures and "96.0 % pooled" in figures and "96.7 %" in figures


def test_the_history_commits_exist():
    root = Path(study.__file__).resolve().parents[3]
    if not (root / ".git").exists():
        pytest.skip("not a git checkout")
    hashes = {h.commit for h in HISTORY if h.commit}
    for h in HISTORY:
        hashes |= set(re.findall(r"\b[0-9a-f]{7}\b", " ".join((h.prompted_by, h.before,
                                                               h.after))))
    for c in sorted(hashes):
        r = subprocess.run(["git", "-C", str(root), "cat-file", "-e", f"{c}^{{commit}}"],
                           capture_output=True)
        assert r.returncode == 0, f"{c} is not a commit of this repository"


# ---------------------------------------------------------------------- deliverable 7
@pytest.fixture(scope="module")
def shipped() -> dict:
    return feasibility_report()


def test_the_classifier_headline_is_the_second_held_out_set(shipped):
    s = shipped
    assert s["headline_set"] == "test2"
    assert s["accuracy"] == {h: v["accuracy"] for h, v in s["held_out_sets"]["test2"].items()}
    assert s["accuracy_pooled"] == {h: v["accuracy"] for h, v in s["held_out_pooled"].items()}
    assert s["held_out_sets"]["test2"]["whole"]["n"] == 300
    assert s["held_out_sets"]["test"]["whole"]["n"] == 150
    for key in ("radius_rule", "radius_rule_strict"):
        assert set(s[key]["held_out_sets"]) == {"test", "test2"}
        assert s[key]["accuracy"] == {h: v["accuracy"]
                                      for h, v in s[key]["held_out_sets"]["test2"].items()}
    text = "\n".join(study._feasibility_lines(s))
    a = s["accuracy"]
    assert ("**Headline: the learned classifier on the held-out set `test2` alone** (300 "
            "poses") in text
    assert f"forearm {100 * a['forearm']:.1f} %, whole arm {100 * a['whole']:.1f} %" in text
    assert text.index("`test2` alone") < text.index("Pooled with `test`")


def test_the_radius_rule_is_the_originals_reading_on_the_shipped_data(shipped):
    """An independent brute-force reference: a held-out pose is infeasible iff a training
    pose within 7.5 deg has a bad label (none within 7.5 deg: feasible)."""
    rows = F.read_labels(F.shipped_path())
    train = F.labelled_set(rows, "train")
    for split in ("test", "test2"):
        t = F.labelled_set(rows, split)
        d = np.linalg.norm(t.q[:, None, :] - train.q[None, :, :], axis=2)
        near = d <= F.RADIUS_DEG
        for head in ("forearm", "whole"):
            y_tr, y = train.labels(head), t.labels(head)
            bad_near = (near & ~y_tr[None, :]).any(axis=1)
            original = ~bad_near & F.in_domain(t.q)
            strict = original & near.any(axis=1)
            got = shipped["radius_rule"]["held_out_sets"][split][head]
            assert got["accuracy"] == round(float((original == y).mean()), 4)
            assert got["no_neighbour_share"] == round(float((~near.any(axis=1)).mean()), 4)
            ours = shipped["radius_rule_strict"]["held_out_sets"][split][head]
            assert ours["accuracy"] == round(float((strict == y).mean()), 4)
    assert shipped["radius_rule"]["reading"] != shipped["radius_rule_strict"]["reading"]
    assert "original" in shipped["radius_rule"]["reading"]
    assert "not the original's" in shipped["radius_rule_strict"]["reading"]
