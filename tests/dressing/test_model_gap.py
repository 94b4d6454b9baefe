"""The Chapter 4 model gap: draws within their bounds, only the named departure, the arm
fraction, resuming without losing or repeating a trial, and the CLI's errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from taskcentric.dressing import model_gap as mg
from taskcentric.dressing.cloth import ClothParams, build_scene
from taskcentric.dressing.execution import SubtaskRecord, TrialRecord, parse_plan
from taskcentric.dressing.garment import GownSpec
from taskcentric.dressing.policy import Trajectory

PLANS = Path(__file__).resolve().parents[2] / "docs" / "chapter4" / "plans"


def _plan(name: str = "participant6"):
    f = PLANS / name / "plan.json"
    return parse_plan(json.loads(f.read_text()), source=str(f), base_dir=f.parent)


@pytest.mark.parametrize("pert", mg.PERTURBATIONS)
def test_each_draw_departs_only_where_it_says_and_within_its_bounds(pert):
    for i in range(30):
        d = mg.draw(pert, np.random.default_rng(i), ["left", "right"])
        every = pert == "all"
        lo, hi = 1 - mg.SCALE_GAP, 1 + mg.SCALE_GAP
        assert (lo <= d.friction_scale <= hi) if every or pert == "friction" \
            else d.friction_scale == 1.0
        assert (lo <= d.stretch_scale <= hi) if every or pert == "stretch" \
            else d.stretch_scale == 1.0
        assert (lo * mg.FABRIC_BENDING_NM <= d.bending_stiffness <= hi * mg.FABRIC_BENDING_NM) \
            if every or pert == "bending" else d.bending_stiffness == 0.0
        assert (lo <= d.gown_scale <= hi) if every or pert == "gown_size" else d.gown_scale == 1.0
        if every or pert == "arm_dimensions":
            assert set(d.arm_deltas) == {"left", "right"}
            assert all(abs(x) <= mg.ARM_GAP_M for v in d.arm_deltas.values() for x in v)
        else:
            assert not d.arm_deltas
        assert d.arm_motion_deg == (mg.GAP_ARM_MOTION_DEG if every or pert == "arm_motion_10deg"
                                    else mg.MODEL_ARM_MOTION_DEG)


def test_the_unperturbed_draw_is_the_model():
    d = mg.Draw()
    assert d.cloth() == ClothParams()
    assert d.gown() == GownSpec()
    p = _plan().participant
    assert d.person(p) is p


def test_the_draws_reach_the_simulation():
    d = mg.Draw(friction_scale=1.2, stretch_scale=0.7, bending_stiffness=5e-6, gown_scale=0.8,
                arm_deltas={"left": (0.01, -0.01, 0.0, 0.005, 0.0, 0.0, -0.02, 0.0)})
    c = d.cloth()
    assert c.friction == pytest.approx(0.6)
    assert c.edge_timeconst == pytest.approx(2 * c.timestep / math.sqrt(0.7))
    g = d.gown()
    assert g.armhole_circumference == pytest.approx(0.8 * GownSpec().armhole_circumference)
    assert g.sleeve_length == pytest.approx(0.8 * GownSpec().sleeve_length)
    plan = _plan()
    person = d.person(plan.participant)
    a0, a1 = plan.participant.arms["left"], person.arms["left"]
    assert a1.upper_arm_length == pytest.approx(a0.upper_arm_length + 0.01)
    assert a1.forearm_length == pytest.approx(a0.forearm_length - 0.01)
    assert a1.forearm_radii[1] == max(mg.MIN_RADIUS_M, a0.forearm_radii[1] - 0.02)
    assert person.arms["right"] == plan.participant.arms["right"]
    sub = plan.subtasks[0]
    arm = person.pose(sub.arm, sub.q_deg)
    scene = build_scene(arm, Trajectory(sub.waypoints, sub.subtask, (0.0, 0.1)), g, params=c,
                        participant=person)
    m = scene.model
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert m.flex_bending.size > 0 and np.abs(m.flex_bending).max() > 0
    assert m.geom_friction[scene.arm_geoms[0], 0] == pytest.approx(0.6)
    plain = build_scene(plan.participant.pose(sub.arm, sub.q_deg),
                        Trajectory(sub.waypoints, sub.subtask, (0.0, 0.1)),
                        participant=plan.participant)
    assert plain.model.flex_bending.size == 0
    assert plain.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def _rec(*subs: SubtaskRecord) -> TrialRecord:
    return TrialRecord(index=0, success=all(s.outcome == "success" for s in subs),
                       stopped=False, max_force_n=0.0, subtasks=subs, wall_seconds=0.0)


def test_the_arm_fraction_is_the_mean_over_the_plans_arms():
    plan = _plan("male_50th")  # left whole arm, then right forearm and upper arm
    rec = _rec(SubtaskRecord("left", "whole_arm", "success", "dressed", dressed_fraction=1.0),
               SubtaskRecord("right", "forearm", "caught", "x", dressed_fraction=0.3),
               SubtaskRecord("right", "upper_arm", "not_run", "earlier_failure"))
    assert mg.arm_fraction(plan, rec) == pytest.approx(0.65)
    rec = _rec(SubtaskRecord("left", "whole_arm", "missed", "x", dressed_fraction=0.2),
               SubtaskRecord("right", "forearm", "not_run", "earlier_failure"),
               SubtaskRecord("right", "upper_arm", "not_run", "earlier_failure"))
    assert mg.arm_fraction(plan, rec) == pytest.approx(0.1)
    assert mg._failure(rec) == "left whole_arm: missed (x)"


def test_a_killed_run_resumes_without_losing_or_repeating_a_trial(tmp_path, monkeypatch):
    calls = []

    def fake(args):
        plan, job, _controller = args
        calls.append(mg._key(job))
        return {"participant": job["participant"], "perturbation": job["perturbation"],
                "trial": job["trial"], "success": job["trial"] != 1,
                "arm_fraction": 0.5 if job["trial"] == 1 else 1.0, "failure": "",
                "friction": 0.5, "stretch_scale": 1.0, "bending_stiffness_nm": 0.0,
                "gown_scale": 1.0, "arm_motion_deg": 5.0, "arm_deltas_cm": "",
                "wall_seconds": 0.0}

    monkeypatch.setattr(mg, "_trial", fake)
    plans = {"participant6": _plan()}
    all_jobs = mg.jobs(plans, 7, 2, 3)
    assert len(all_jobs) == 6 * 2 + 3
    # a first run that finished 4 trials, then tore its last line
    log = tmp_path / "model_gap_trials.jsonl"
    with log.open("w") as f:
        for j in all_jobs[:4]:
            f.write(json.dumps(fake((None, j, None))) + "\n")
        f.write('{"participant": "partic')
    calls.clear()
    info = mg.run_model_gap(plans, tmp_path, seed=7, trials_each=2, trials_all=3)
    assert len(calls) == len(all_jobs) - 4
    assert info["computed_this_run"] == len(all_jobs) - 4
    rows = (tmp_path / "model_gap.csv").read_text().splitlines()
    assert rows[0] == ",".join(mg.SUMMARY_COLUMNS)
    pooled = [r for r in rows if ",pooled," in r][0].split(",")
    assert pooled[2] == str(len(all_jobs))
    # 7 groups, one failing trial (#1) in each
    assert float(pooled[3]) == pytest.approx(1 - 7 / len(all_jobs), abs=1e-4)
    calls.clear()
    mg.run_model_gap(plans, tmp_path, seed=7, trials_each=2, trials_all=3)
    assert calls == []


def test_the_draws_depend_on_the_seed_and_the_participant_only():
    plans = {"participant6": _plan()}
    a = mg.jobs(plans, 303, 2, 2)
    b = mg.jobs(plans, 303, 2, 2)
    c = mg.jobs(plans, 304, 2, 2)
    assert [j["draw"] for j in a] == [j["draw"] for j in b]
    assert [j["draw"] for j in a] != [j["draw"] for j in c]
    assert len({j["run_seed"] for j in a}) == len(mg.PERTURBATIONS)


def test_a_missing_participant_or_plans_folder_is_named(tmp_path, capsys):
    from taskcentric.cli import main

    assert main(["dressing", "model-gap", "--plans", str(tmp_path), "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "plans" in err and "plan.json" in err
    assert main(["dressing", "model-gap", "--plans", str(PLANS), "--participants", "nobody",
                 "--out", str(tmp_path / "o")]) == 2
    assert "nobody" in capsys.readouterr().err


def test_matched_trials_are_the_model_and_stay_out_of_the_pooled_gap():
    assert mg.draw("matched", np.random.default_rng(0), ["left"]) == mg.Draw()
    plans = {"participant6": _plan()}
    gap = mg.jobs(plans, 303, 2, 3)
    every = mg.jobs(plans, 303, 2, 3, mg.KINDS)
    assert [j for j in every if j["perturbation"] != "matched"] == gap  # the same draws
    rows = [{"participant": "p", "perturbation": j["perturbation"], "trial": j["trial"],
             "success": j["perturbation"] == "matched", "arm_fraction": 0.0} for j in every]
    pooled = [r for r in mg.summarize(rows) if r["perturbation"] == "pooled"][0]
    assert pooled["trials"] == len(gap) and pooled["success_rate"] == 0.0


def test_lateral_tracking_reads_the_arms_shift_from_the_plan():
    from taskcentric.dressing.execution import ControllerParams, _nearest_on_axis

    assert ControllerParams().lateral_tracking is False  # the plans' own controller
    plan = _plan()
    sub = plan.subtasks[0]
    arm = plan.participant.pose(sub.arm, sub.q_deg)
    moved = plan.participant.pose(sub.arm, (sub.q_deg[0], sub.q_deg[1] + 8.0, *sub.q_deg[2:]))
    p = arm.wrist + np.array([0.0, 0.0, 0.10])
    q = _nearest_on_axis(p, arm)
    poly = arm.polyline()
    # on the axis, and nearer p than any polyline vertex
    assert min(np.linalg.norm(q - v) for v in poly) >= 0 and \
        np.linalg.norm(p - q) <= min(np.linalg.norm(p - v) for v in poly) + 1e-12
    shift = _nearest_on_axis(p, moved) - q
    assert np.linalg.norm(shift) > 0.01  # an 8 deg turn moves the wrist's axis point
    assert np.allclose(_nearest_on_axis(p, arm), q)


def test_a_broken_plan_file_is_named_not_a_traceback(tmp_path, capsys):
    from taskcentric.cli import main

    (tmp_path / "participant6").mkdir()
    (tmp_path / "participant6" / "plan.json").write_text('{"format": ')
    assert main(["dressing", "model-gap", "--plans", str(tmp_path), "--participants",
                 "participant6", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "plan.json" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
