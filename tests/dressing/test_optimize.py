"""The TOORAD optimization: costs, the gripper/tool mapping, the robot level, the plan CLI."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from taskcentric.dressing import costs
from taskcentric.dressing.arm import arm_directions
from taskcentric.dressing.body import arm_self_collision
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.rom import rom_penalty


class StandIn:
    """A feasibility model for tests: feasible iff the forearm is within 30 deg of
    horizontal and the elbow is under 100 deg."""

    def feasible(self, subtask, q_deg):
        q = np.atleast_2d(np.asarray(q_deg, float))
        return (np.abs(costs.forearm_elevation_deg(q, "right")) <= 30.0) & (q[:, 3] < 100.0)

    def probability(self, subtask, q_deg):
        return self.feasible(subtask, q_deg).astype(float)

    def summary(self):
        return {"rule": "stand-in: forearm within 30 deg, elbow < 100 deg"}


@pytest.fixture(scope="module")
def male():
    return load_participant("male_50th")


@pytest.fixture(scope="module")
def scene(male):
    from taskcentric.dressing.robot_scene import DressingScene

    return DressingScene(male)


# ---------------------------------------------------------------------- costs
def test_torque_cost_is_one_extended_horizontal_and_zero_hanging(male):
    d = male.arms["left"]
    q = np.array([[0, 0, 0, 0], [90, 90, 0, 0], [0, 45, 30, 0], [90, 0, 0, 0], [90, 0, 50, 0]])
    for side in ("left", "right"):
        c = costs.shoulder_torque_cost(d, q, side)
        np.testing.assert_allclose(c, [1, 1, 1, 0, 0], atol=1e-12)


def test_torque_cost_of_a_bent_arm_by_hand(male):
    d = male.arms["left"]
    # the upper arm hanging, the forearm forward, horizontal: only the forearm and hand
    # have lever arms, L_fa / 2 and L_fa + L_h
    c = costs.shoulder_torque_cost(d, np.array([[90, 0, 0, 90]]), "left")[0]
    m = costs.SEGMENT_MASSES_KG
    num = m["forearm"] * d.forearm_length / 2 + m["hand"] * (d.forearm_length + d.hand_length)
    den = (m["upper_arm"] * d.upper_arm_length / 2
           + m["forearm"] * (d.upper_arm_length + d.forearm_length / 2)
           + m["hand"] * (d.upper_arm_length + d.forearm_length + d.hand_length))
    assert c == pytest.approx(num / den)
    assert 0 < c < 1


def test_stretch_cost():
    fixed = np.array([0.0, 0.179, 1.2])
    near = fixed + np.array([[0.3, 0, 0], [0.46, 0, 0]])
    s = costs.stretch(near, fixed)
    assert s.excess_m == 0 and s.cost == 0 and not s.infeasible
    assert s.distance_m == pytest.approx(0.46)
    s = costs.stretch(fixed + np.array([[0.0, -0.48, 0.0]]), fixed)
    assert s.excess_m == pytest.approx(0.02) and s.cost == pytest.approx(0.1)
    assert not s.infeasible
    s = costs.stretch(fixed + np.array([[0.0, 0.0, -0.52]]), fixed)
    assert s.infeasible and s.infeasible_score == pytest.approx(21.6)
    assert costs.stretch(near, None).distance_m is None


def test_forearm_rule(male):
    q = np.array([[90, 0, 0, 90], [90, 0, 0, 45], [0, 0, 0, 0], [90, 0, 0, 0]])
    np.testing.assert_allclose(costs.forearm_elevation_deg(q, "left"), [0, -45, 0, -90],
                               atol=1e-9)
    np.testing.assert_allclose(costs.forearm_rule_excess(q, "right"), [0, 15, 0, 60], atol=1e-9)


@pytest.mark.parametrize("side", ["left", "right"])
def test_batched_rules_match_the_scalar_ones(side):
    p = load_participant("participant0")  # has pose rules
    rng = np.random.default_rng(7)
    q = rng.uniform([-5, -10, -10, 0], [100, 100, 100, 135], size=(60, 4))
    ua, fa = costs.arm_directions(q, side)
    ref = np.array([np.concatenate(arm_directions(x, side)) for x in q])
    np.testing.assert_allclose(np.hstack([ua, fa]), ref, atol=1e-12)
    pen = costs.rom_penalty_batch(p.rom[side], side, q)
    np.testing.assert_allclose(pen, [rom_penalty(p.rom[side], side, x) for x in q], atol=1e-9)
    hits = costs.self_collision(p, side, q)
    ref_hits = np.array([bool(arm_self_collision(p, p.pose(side, x))) for x in q])
    assert hits.any() and (~hits).any()
    np.testing.assert_array_equal(hits, ref_hits)


# ---------------------------------------------------------------------- gripper and tool
@pytest.mark.parametrize("side", ["left", "right"])
def test_gripper_holds_the_tool_from_above_by_fk(scene, male, side):
    from taskcentric.dressing.optimize import RobotProblem, interpolate, optimize_robot
    from taskcentric.dressing.policy import sleeve_trajectory
    from taskcentric.dressing.robot_scene import (
        GRIPPER_T_TOOL_ORIGINAL,
        TOOL_T_GRIPPER,
        person_T_gripper,
        person_T_tool,
    )
    from taskcentric.spatial import invert_transform

    q = (90.0, 70.0, 0.0, 20.0)
    scene.set_person_arm(side, q)
    T, _ = interpolate(sleeve_trajectory(male.pose(side, q), "forearm"), 2)
    G = person_T_gripper(T, side)
    np.testing.assert_allclose(person_T_tool(G, side), T, atol=1e-12)
    s = 1.0 if side == "right" else -1.0
    for t, g in zip(T, G, strict=True):
        np.testing.assert_allclose(g[:3, 2], t[:3, 2], atol=1e-12)  # gripper Z = tool Z
        assert g[2, 2] > 0.9  # level, from above
        np.testing.assert_allclose(g[:3, 0], s * t[:3, 1], atol=1e-12)  # fingers across
        assert s * g[1, 0] > 0.9 * abs(g[1, 0]) and abs(g[2, 0]) < 1e-9
        # the tool point: 3.03 cm along the fingers, 3.875 cm below the gripper frame
        np.testing.assert_allclose(invert_transform(g)[:3, :3] @ (t[:3, 3] - g[:3, 3]),
                                   [0.0303, 0.0, -0.03875], atol=1e-12)
    # the right arm's mapping is the original's: its frames are ours turned 180 deg about Z
    Rz = np.diag([-1.0, -1.0, 1.0, 1.0])
    np.testing.assert_allclose(TOOL_T_GRIPPER["right"],
                               Rz @ np.linalg.inv(GRIPPER_T_TOOL_ORIGINAL), atol=1e-12)
    # a robot configuration's FK lands the gripper frame on the waypoint
    prob = RobotProblem(scene, T, side)
    rr = optimize_robot(prob, popsize=6, iters=3, seed=1)
    g = rr.best.graph
    assert g is not None and g.furthest >= 0
    scene.set_robot(*rr.best.base, rr.best.torso)
    fk = scene.person_T_base() @ scene.kin.fk(rr.best.torso, g.joint_path)
    np.testing.assert_allclose(fk, G[: g.furthest + 1], atol=1e-6)


def test_rest_pose_is_free_of_the_body(male):
    from taskcentric.dressing.robot_scene import rest_pose

    for name in ("male_50th", "participant0", "participant1"):
        p = load_participant(name)
        for side in ("left", "right"):
            q = rest_pose(p, side)
            assert not arm_self_collision(p, p.pose(side, q))
            assert q[0] >= 60  # hanging down


def test_collision_scene_sees_the_person(scene):
    scene.set_robot(0.0, 0.0, 0.0, 0.1)
    assert scene.base_in_collision()  # the base inside the person's legs
    scene.set_robot(1.2, -1.2, 0.0, 0.1)
    assert not scene.base_in_collision()


# ---------------------------------------------------------------------- robot level
def test_inner_optimization_reaches_an_easy_pose(scene, male):
    from taskcentric.dressing.optimize import BUDGETS, RobotProblem, interpolate, optimize_robot
    from taskcentric.dressing.policy import sleeve_trajectory

    side, q = "left", (90.0, 70.0, 0.0, 20.0)  # the left arm held straight ahead
    scene.set_person_arm(side, q)
    scene.set_person_arm("right", scene.rest_q["right"])
    T, _ = interpolate(sleeve_trajectory(male.pose(side, q), "whole_arm"), 2)
    b = BUDGETS["quick"]
    prob = RobotProblem(scene, T, side)
    rr = optimize_robot(prob, popsize=8, iters=max(b.inner_iters, 4), seed=0)
    assert rr.best.graph is not None and rr.best.graph.reach == 1.0
    assert rr.best.score < 10 - 10  # b - beta reach - gamma manip < 0
    x, y, _ = rr.best.base
    assert math.hypot(x, y) > 0.334 and 0.0 <= rr.best.torso <= 0.3
    # a base far away scores "too far"; the person's lap "base at the person"
    assert prob.evaluate(1.5, -1.5, 0.0, 0.1).why == "too far"
    assert prob.evaluate(0.1, 0.1, 0.0, 0.1).why == "base at the person"


def test_sequences():
    from taskcentric.dressing.optimize import label, sequences

    one = [label(s) for s in sequences(("left",))]
    assert one == ["left whole_arm", "left forearm -> left upper_arm"]
    two = sequences(("left", "right"))
    assert len(two) == 8 and len({label(s) for s in two}) == 8
    assert all(s[0][0] != s[-1][0] for s in two)


# ---------------------------------------------------------------------- the CLI
def _run(capsys, *args):
    from taskcentric.cli import main

    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def stand_in(monkeypatch):
    from taskcentric.dressing import plan_cli

    monkeypatch.setattr(plan_cli, "_load_feasibility", lambda path: StandIn())
    seen = {}

    def pictures(doc, person, out):
        seen["doc"] = doc
        return {"subtask_1": ["a.png"]}, ["(pictures stubbed)"]

    monkeypatch.setattr(plan_cli, "_pictures", pictures)
    return seen


def test_plan_cli_quick_writes_a_valid_plan(capsys, tmp_path, stand_in):
    out = tmp_path / "plan"
    code, text, err = _run(capsys, "dressing", "plan", "--participant", "participant3",
                           "--budget", "quick", "--seed", "3", "--out", str(out))
    assert code == 0, err
    doc = json.loads((out / "plan.json").read_text())
    assert doc["format"] == "taskcentric-dressing-plan/1"
    assert doc["participant"] == {"name": "participant3", "file": None}
    assert doc["robot_arm"] == "right" and doc["seed"] == 3
    assert doc["pictures"] == {"subtask_1": ["a.png"]}
    assert doc["sequence"] in doc["sequences"]
    subs = doc["subtasks"]
    assert [s["arm"] for s in subs] == ["left"] * len(subs)  # participant3: the left sleeve
    assert [s["subtask"] for s in subs] in (["whole_arm"], ["forearm", "upper_arm"])
    for s in subs:
        assert set(s["arm_angles_deg"]) == {"shoulder_x", "shoulder_y", "shoulder_z", "elbow"}
        assert set(s["base"]) == {"x", "y", "theta"} and 0 <= s["torso"] <= 0.3
        assert len(s["waypoints"]) == len(s["gripper_waypoints"]) >= 2
        assert len(s["joint_path"]) <= len(s["waypoints"])
        assert all(len(j) == 7 for j in s["joint_path"])
        for w in s["waypoints"] + s["gripper_waypoints"]:
            assert abs(np.linalg.norm(w["quaternion_wxyz"]) - 1) < 1e-5
        assert 0 <= s["reach"] <= 1 and 0 <= s["torque_cost"] <= 1
        assert s["feasible"] == (s["reach"] == 1.0 and s["score"] < 20)
        assert s["stretch_m"] is None  # one sleeve: no stretch
    assert "wrote" in text and str(out / "plan.json") in text
    # checked in cloth simulation (quick: one trial per candidate pose), and said so
    assert doc["validation"]["settings"]["trials"] == 1
    assert [s["validation"]["arm"] for s in subs] == [s["arm"] for s in subs]
    assert "in cloth simulation" in text
    # bound to what it was made for, and read back as `dressing simulate` reads it
    from taskcentric.dressing.plan_file import participant_digest, read_plan

    mf = doc["made_for"]
    assert mf["participant"]["digest"] == participant_digest(load_participant("participant3"))
    assert mf["feasibility_model"]["digest"] is None  # the stand-in has none
    assert mf["feasibility_model"]["rule"].startswith("stand-in")
    assert mf["code"]["version"] and len(mf["subtasks"]) == len(subs)
    if doc["feasible"]:
        assert len(read_plan(out)[1].subtasks) == len(subs)


def test_no_validation_when_asked(capsys, tmp_path, stand_in, monkeypatch):
    from taskcentric.dressing import validate

    def never(*a, **k):
        raise AssertionError("validation ran")

    monkeypatch.setattr(validate, "validate", never)
    out = tmp_path / "plan"
    code, text, err = _run(capsys, "dressing", "plan", "--participant", "participant3",
                           "--budget", "quick", "--validation-trials", "0", "--out", str(out))
    assert code == 0, err
    doc = json.loads((out / "plan.json").read_text())
    assert doc["validation"] == {} and "validation" not in doc["subtasks"][0]
    assert "not validated in cloth simulation" in text


def test_interrupted_plan_leaves_no_plan_json(capsys, tmp_path, stand_in, monkeypatch):
    from taskcentric.dressing import optimize

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(optimize, "plan", boom)
    code, _, err = _run(capsys, "dressing", "plan", "--participant", "participant3",
                        "--budget", "quick", "--out", str(tmp_path / "p"))
    assert code == 130 and "interrupted" in err
    assert not (tmp_path / "p" / "plan.json").exists()


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        (("--participant", "nobody"), r"participant = 'nobody' is not valid; expected one of: "
                                      r"male_50th, participant0"),
        (("--participant", "participant1", "--workers", "0"),
         r"argument --workers: '0' is not valid; expected a number of processes in \[1, 256\]"),
        (("--participant", "participant1", "--budget", "huge"), r"invalid choice: 'huge'"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, stand_in, args, pattern):
    code, _, err = _run(capsys, "dressing", "plan", *args, "--out", str(tmp_path / "x"))
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and re.search(pattern, err), err


def test_impossible_participant_file_exits_2(capsys, tmp_path, stand_in):
    f = tmp_path / "p.yaml"
    f.write_text("name: thin\nsleeves_needing_help: [left]\n"
                 "arm: {upper_arm_length: 0.05, upper_arm_radii: [0.06, 0.05]}\n")
    code, _, err = _run(capsys, "dressing", "plan", "--participant-file", str(f), "--out",
                        str(tmp_path / "x"))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "upper_arm_radii" in err and str(f) in err


def test_missing_feasibility_data_exits_2(capsys, tmp_path, monkeypatch):
    from taskcentric.dressing import plan_cli
    from taskcentric.errors import ModelFileError

    def fail(path=None, rule="learned"):
        raise ModelFileError(str(path), "no such feasibility file")

    import taskcentric.dressing.feasibility as feas

    monkeypatch.setattr(feas, "load_feasibility", fail)
    code, _, err = _run(capsys, "dressing", "plan", "--participant", "participant3",
                        "--feasibility", str(tmp_path / "none.csv"), "--out", str(tmp_path / "x"))
    assert code == 2 and "feasibility model cannot be loaded" in err
    assert len(err.strip().splitlines()) == 1
    assert plan_cli.FORMAT == "taskcentric-dressing-plan/1"


def test_alternatives_fill_with_the_best_poses_neighbours(scene):
    from taskcentric.dressing.garment import GownSpec
    from taskcentric.dressing.optimize import (
        RobotEval,
        RobotResult,
        _PoseScorer,
        get_budget,
    )

    ps = _PoseScorer(scene, "right", "whole_arm", StandIn(), None, get_budget("quick"), 0,
                     GownSpec())
    best = np.array([60.0, 40.0, 20.0, 40.0])
    rr = RobotResult(RobotEval(-0.3, (0.8, -0.2, 3.0), 0.1, None, "reached"), 1, 0.0)
    ps.best = (0.5, best, rr)
    # one reached pose too near the best to count, one far enough
    ps.reached = [(0.6, (62.0, 40.0, 20.0, 40.0), (0.8, -0.2, 3.0, 0.1)),
                  (0.7, (60.0, 40.0, 20.0, 55.0), (0.7, -0.2, 3.0, 0.1))]
    alts = ps.alternatives(4, 8.0)
    assert alts[0] == (0.7, (60.0, 40.0, 20.0, 55.0), (0.7, -0.2, 3.0, 0.1))
    assert len(alts) == 4
    for score, q, start in alts[1:]:  # neighbours: 8 deg along one angle, every rule kept
        d = np.abs(np.asarray(q) - best)
        assert sorted(d.round(6)) == [0.0, 0.0, 0.0, 8.0]
        assert ps.rules(np.asarray(q)[None])[0] == 0
        assert start == (0.8, -0.2, 3.0, 0.1) and score > 0.7
    qs = [np.asarray(a[1]) for a in alts] + [best]
    assert all(np.abs(a - b).max() >= 8.0 - 1e-9 for i, a in enumerate(qs) for b in qs[i + 1:])
