"""Plans bound to what they were made for (issue 21, deliverables 3, 6 and 8).

Every edited plan of the issue's probe goes through ``dressing simulate`` and must end
with exit 2 and one line naming the field of plan.json; every range of motion that
leaves no feasible pose goes through ``dressing plan`` and must end with exit 2 naming
the rules, before any folder or plan is written. The plans edited are the committed
Chapter 4 plans (real planner output), bound here as ``dressing plan`` binds a plan;
nothing is optimized, and a refused plan never reaches the cloth simulation.
"""

from __future__ import annotations

import copy
import json
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from taskcentric.cli import main
from taskcentric.dressing import execution as ex
from taskcentric.dressing.cloth import ClothParams
from taskcentric.dressing.feasibility import load_feasibility
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.plan_file import bind, participant_digest, read_plan
from taskcentric.errors import InvalidInputError

PLANS = Path(__file__).resolve().parents[2] / "docs" / "chapter4" / "plans"
FAST = ClothParams(n_around=16, spacing=0.03, timestep=0.005, settle_time=0.5)


def committed(name: str) -> dict:
    return json.loads((PLANS / name / "plan.json").read_text())


def bound(name: str, **kw) -> dict:
    """A committed plan bound to its built-in participant and the shipped model, as
    ``dressing plan`` binds the plans it writes."""
    return bind(committed(name), load_participant(name), feasibility=load_feasibility(), **kw)


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def simulate(capsys, tmp_path: Path, plan: dict | str) -> tuple[int, str, str]:
    path = tmp_path / "plan.json"
    path.write_text(plan if isinstance(plan, str) else json.dumps(plan))
    return run(capsys, "dressing", "simulate", "--plan", str(path), "--trials", "1",
               "--quiet", "--json")


@pytest.fixture(scope="module")
def p0() -> dict:
    return bound("participant0")


# --------------------------------------------------------------------- what is accepted


def test_a_bound_plan_is_read_and_its_participant_loaded(p0, tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(p0))
    raw, plan = read_plan(tmp_path)  # the folder, as `--plan DIR` gives it
    assert raw["made_for"]["participant"]["digest"] == participant_digest(plan.participant)
    assert [(s.arm, s.subtask) for s in plan.subtasks] == [
        ("left", "whole_arm"), ("right", "forearm"), ("right", "upper_arm")]


def test_the_cli_runs_a_bound_plan(capsys, tmp_path, monkeypatch):
    """The refusals below are not a blanket refusal: the unedited plan runs."""
    monkeypatch.setattr(ex, "ClothParams", lambda: FAST)
    code, out, err = simulate(capsys, tmp_path, bound("participant3"))
    assert code == 0, err
    assert json.loads(out)["trials"] == 1


def test_the_planner_writes_what_the_reader_checks(p0):
    mf = p0["made_for"]
    assert mf["participant"]["name"] == "participant0" and len(mf["participant"]["digest"]) == 64
    assert mf["feasibility_model"]["digest"] == load_feasibility().digest()
    assert mf["feasibility_model"]["file"] is None and mf["feasibility_model"]["rule"] == "learned"
    assert mf["code"]["package"] == "taskcentric" and mf["code"]["version"]
    assert len(mf["subtasks"]) == len(p0["subtasks"])


# ---------------------------------------------------------------- edited plans: exit 2


def _set(path: str, value):
    """An edit: the field at ``path`` (``subtasks.0.base.x``) set to ``value``."""
    def edit(d: dict) -> None:
        *parents, last = path.split(".")
        node = d
        for k in parents:
            node = node[int(k)] if isinstance(node, list) else node[k]
        node[int(last) if isinstance(node, list) else last] = value
    return edit


def _all(*edits):
    def edit(d: dict) -> None:
        for e in edits:
            e(d)
    return edit


def _repeat_first(n: int):
    def edit(d: dict) -> None:
        d["subtasks"] = [copy.deepcopy(d["subtasks"][0]) for _ in range(n)]
    return edit


def _nudge_waypoint(d: dict) -> None:  # 1 cm along x: every rule still holds
    d["subtasks"][0]["waypoints"][3]["position"][0] += 0.01


def _waypoint(xyz):
    return _set("subtasks.0.waypoints.3.position", list(xyz))


EDITS = {
    # what the plan was made for
    "relabelled as another participant": (
        _set("participant.name", "participant1"),
        r"participant\.name = 'participant1' is not valid; expected 'participant0', the "
        r"participant this plan was made for"),
    "relabelled with its record": (
        _all(_set("participant.name", "participant1"),
             _set("made_for.participant.name", "participant1")),
        r"made_for\.participant\.digest = .* the participant differs .*name: \"participant0\" "
        r"stored, \"participant1\" now"),
    # the participant's range of motion (participant0: right elbow in [30, 135] deg; the
    # upper arm not above horizontal; the policy: the forearm within 30 deg of horizontal)
    "elbow below the participant's bound": (
        _set("subtasks.1.arm_angles_deg.elbow", 20.0),
        r"subtasks\[1\]\.arm_angles_deg\.elbow = 20\.0 is not valid; expected a right-arm pose "
        r"within participant0's range of motion: elbow = 20 breaks \[30, 135\] deg"),
    "upper arm above horizontal": (
        _set("subtasks.0.arm_angles_deg.shoulder_x", -5.0),
        r"subtasks\[0\]\.arm_angles_deg = .* upper_arm_elevation_deg = .* breaks upper arm "
        r"elevation <= 0 deg"),
    "forearm 62 deg from horizontal": (
        _set("subtasks.0.arm_angles_deg.shoulder_z", 100.0),
        r"subtasks\[0\]\.arm_angles_deg = .* the forearm within 30 deg of horizontal"),
    "arm in the body": (
        _set("subtasks.0.arm_angles_deg.shoulder_x", 64.0),
        r"subtasks\[0\]\.arm_angles_deg = .* the arm clear of participant0's body"),
    "angle beyond any arm": (
        _set("subtasks.0.arm_angles_deg.elbow", 1e6),
        r"subtasks\[0\]\.arm_angles_deg\.elbow = 1000000\.0 .* <= 180"),
    # marked infeasible
    "plan marked NOT feasible": (_set("feasible", False), r": feasible = False is not valid"),
    "subtask marked infeasible": (
        _set("subtasks.2.feasible", False), r"subtasks\[2\]\.feasible = False is not valid"),
    # the room's and the robot's ranges
    "base at the origin, torso at -5 m": (
        _all(_set("subtasks.0.base", {"x": 0.0, "y": 0.0, "theta": 0.0}),
             _set("subtasks.0.torso", -5.0)),
        r"subtasks\[0\]\.base = \{'x': 0\.0, 'y': 0\.0\} is not valid; expected a base at "
        r"least 0\.334 m from the seat's centre"),
    "torso at -5 m": (
        _set("subtasks.0.torso", -5.0),
        r"subtasks\[0\]\.torso = -5\.0 is not valid; expected a torso lift in \[0, 0\.3\] m"),
    "torso above the PR2's": (_set("subtasks.1.torso", 0.4), r"subtasks\[1\]\.torso = 0\.4"),
    "base outside the room": (
        _set("subtasks.0.base.x", 2.0), r"subtasks\[0\]\.base\.x = 2\.0 .* \[-1\.5, 1\.5\] m"),
    "base heading of 10 rad": (
        _set("subtasks.0.base.theta", 10.0), r"subtasks\[0\]\.base\.theta = 10\.0"),
    "waypoint 1e12 m away": (
        _waypoint((1e12, 0.0, 1.0)),
        r"subtasks\[0\]\.waypoints\[3\]\.position\[0\] = 1000000000000\.0 is not valid; "
        r"expected a number <= 20"),
    "waypoint outside the room": (
        _waypoint((0.3, 0.5, 3.0)),
        r"subtasks\[0\]\.waypoints\[3\]\.position = .* in the room"),
    "waypoint out of the PR2's reach": (
        _waypoint((0.3, -1.2, 1.0)),
        r"subtasks\[0\]\.waypoints\[3\]\.position = .* the PR2 reaches from subtasks\[0\]\.base"),
    "waypoint off the arm": (
        _waypoint((0.6, 0.8, 1.0)),
        r"subtasks\[0\]\.waypoints\[3\]\.position = .* along the left arm it dresses"),
    # the participant's sleeves
    "one subtask repeated 50 times": (
        _repeat_first(50), r"subtasks = <list of 50 items> is not valid; expected a list of "
                           r"at most 4 items"),
    "one subtask repeated 3 times": (
        _repeat_first(3),
        r"subtasks = \['left whole_arm', 'left whole_arm', 'left whole_arm'\] is not valid; "
        r"expected one of the subtask sequences of participant0"),
    "a sleeve left out": (
        lambda d: d.update(subtasks=d["subtasks"][:1]),
        r"subtasks = \['left whole_arm'\] is not valid; expected one of the subtask sequences"),
    "subtasks out of order": (
        lambda d: d.update(subtasks=[d["subtasks"][0], d["subtasks"][2], d["subtasks"][1]]),
        r"subtasks = \['left whole_arm', 'right upper_arm', 'right forearm'\] is not valid"),
    # numbers
    "overflowing quaternion": (
        _set("subtasks.0.waypoints.2.quaternion_wxyz", [1e308, 1e308, 0.0, 0.0]),
        r"subtasks\[0\]\.waypoints\[2\]\.quaternion_wxyz\[0\] = 1e\+308 is not valid"),
    "zero quaternion": (
        _set("subtasks.0.waypoints.2.quaternion_wxyz", [0, 0, 0, 0]),
        r"subtasks\[0\]\.waypoints\[2\]\.quaternion_wxyz = \[0, 0, 0, 0\] is not valid; "
        r"expected a unit quaternion"),
    "unnormalized quaternion": (
        _set("subtasks.0.waypoints.2.quaternion_wxyz", [0.5, 0.0, 0.0, 0.0]),
        r"subtasks\[0\]\.waypoints\[2\]\.quaternion_wxyz = .* unit quaternion"),
    "a 25-digit seed": (_set("seed", 10**24), r"seed = 1000000000000000000000000 is not valid"),
    # edited within every rule
    "a waypoint moved 1 cm": (
        _nudge_waypoint,
        r"subtasks\[0\] = 'left whole_arm' is not valid; expected the subtask as `dressing "
        r"plan` wrote it \(its digest, made_for\.subtasks\[0\], no longer matches"),
}


@pytest.mark.parametrize("case", list(EDITS))
def test_an_edited_plan_is_refused_naming_the_field(capsys, tmp_path, p0, case):
    edit, pattern = EDITS[case]
    plan = copy.deepcopy(p0)
    edit(plan)
    code, out, err = simulate(capsys, tmp_path, plan)
    assert code == 2 and out == "", err
    assert len(err.strip().splitlines()) == 1, err
    assert re.search(pattern, err), err


def test_a_plan_without_a_record_of_what_it_was_made_for_is_refused(capsys, tmp_path):
    """The committed Chapter 4 plans predate ``made_for``: of unknown origin."""
    code, out, err = simulate(capsys, tmp_path, committed("participant0"))
    assert code == 2 and out == ""
    assert re.search(r"made_for = <missing> is not valid; expected the digests of the "
                     r"participant, feasibility model and code", err), err


# the text edits: numbers the JSON parser itself sees (the file reader refuses them by field,
# or the schema does; never a traceback, never exit 3)
TEXT_EDITS = {
    "a 401-digit integer": ('"elbow": 33.486', '"elbow": ' + "9" * 401,
                            r"subtasks\[0\]\.arm_angles_deg\.elbow"),
    "NaN": ('"torso": 0.118194', '"torso": NaN', r"subtasks\[0\]\.torso"),
    "Infinity": ('"torso": 0.118194', '"torso": -Infinity', r"subtasks\[0\]\.torso"),
    "1e400": ('"torso": 0.118194', '"torso": 1e400', r"subtasks\[0\]\.torso"),
}


@pytest.mark.parametrize("case", list(TEXT_EDITS))
def test_out_of_range_numbers_are_refused_by_field(capsys, tmp_path, p0, case):
    old, new, pattern = TEXT_EDITS[case]
    text = json.dumps(p0)
    assert old in text
    code, out, err = simulate(capsys, tmp_path, text.replace(old, new, 1))
    assert code == 2 and out == "", err
    assert len(err.strip().splitlines()) == 1 and re.search(pattern, err), err


def test_a_participant_file_changed_since_planning_is_refused(capsys, tmp_path):
    src = resources.files("taskcentric").joinpath("data", "participants", "participant3.yaml")
    who = tmp_path / "p3.yaml"
    who.write_text(src.read_text())
    doc = committed("participant3")
    doc["participant"] = {"name": "participant3", "file": "p3.yaml"}  # beside the plan
    plan = bind(doc, load_participant(who), participant_file="p3.yaml",
                feasibility=load_feasibility())
    (tmp_path / "plan.json").write_text(json.dumps(plan))
    # reformatted and commented, a note and the description reworded: the same content
    text = src.read_text()
    who.write_text("# a comment\n" + text.replace("description:", "description: (edited)"))
    read_plan(tmp_path)
    # the arm lengthened: another participant
    assert "upper_arm_length:" in text
    who.write_text(re.sub(r"upper_arm_length: *[0-9.]+", "upper_arm_length: 0.35", text))
    code, out, err = run(capsys, "dressing", "simulate", "--plan", str(tmp_path), "--quiet")
    assert code == 2 and out == ""
    assert re.search(r"made_for\.participant\.digest = .* the participant differs from the one "
                     r"this plan was made for \(arms\.left\.upper_arm_length: 0\.\d+ stored, "
                     r"0\.35 now\); plan again", err), err


def test_a_plan_for_a_sleeve_the_person_does_not_need_is_refused(capsys, tmp_path):
    plan = bound("participant3")  # participant3: the left sleeve only
    plan["subtasks"][0]["arm"] = "right"
    code, _, err = simulate(capsys, tmp_path, plan)
    assert code == 2
    assert re.search(r"subtasks = \['right whole_arm'\] is not valid; expected one of the "
                     r"subtask sequences of participant3, who needs help with the left sleeve",
                     err), err


# ------------------------------------------------- a range of motion with no feasible pose

ROMS = {
    "min 60 > max -60 in one rule": (
        "- {quantity: upper_arm_elevation_deg, min: 60, max: -60}",
        r"range_of_motion\.right\.rules\[0\] = .* expected min <= max"),
    "min 60 and max -60 in two rules": (
        "- {quantity: upper_arm_elevation_deg, min: 60}\n"
        "      - {quantity: upper_arm_elevation_deg, max: -60}",
        r"range_of_motion\.right\.rules = .* \(rules\[0\]: >= 60 and rules\[1\]: <= -60 "
        r"together allow none\)"),
    "an elbow minimum of 170 deg": (
        "- {quantity: elbow_deg, min: 170}",
        r"range_of_motion\.right\.rules\[0\] = 'elbow >= 170 deg' is not valid; expected a rule "
        r"that leaves the elbow an angle within its bounds \[0, 135\] deg"),
    "an upper arm raised 85 deg": (
        "- {quantity: upper_arm_elevation_deg, min: 85}",
        r"range_of_motion\.right\.rules\[0\] = 'upper arm elevation >= 85 deg' is not valid; "
        r"expected a rule that leaves the right arm a pose to dress it in: alone it keeps none "
        r"of the [\d,]+ poses of the planner's 15 deg grid"),
    "a raised forearm with a straight elbow": (
        "- {quantity: forearm_elevation_deg, min: 60}\n      - {quantity: elbow_deg, max: 20}",
        r"range_of_motion\.right\.rules = \['forearm elevation >= 60 deg', 'elbow <= 20 deg'\] "
        r"is not valid; expected rules that leave the right arm a pose to dress it in: together "
        r"they keep none of the [\d,]+ poses"),
    "a forearm raised 45 deg": (
        "- {quantity: forearm_elevation_deg, min: 45}",
        r"range_of_motion\.right = \['forearm elevation >= 45 deg'\] is not valid; expected a "
        r"range of motion that leaves the right arm a pose the policy can dress: .*, 0 of them "
        r"the forearm within 30 deg of horizontal"),
}


def _participant(tmp_path: Path, rules: str) -> Path:
    f = tmp_path / "me.yaml"
    f.write_text("name: me\nsleeves_needing_help: [left, right]\nrange_of_motion:\n"
                 f"  right:\n    rules:\n      {rules}\n")
    return f


@pytest.mark.parametrize("case", list(ROMS))
def test_a_range_of_motion_with_no_feasible_pose_is_refused(capsys, tmp_path, case):
    rules, pattern = ROMS[case]
    f = _participant(tmp_path, rules)
    out = tmp_path / "plan"
    code, text, err = run(capsys, "dressing", "plan", "--participant-file", str(f),
                          "--budget", "quick", "--out", str(out))
    assert code == 2 and text == "", err
    assert len(err.strip().splitlines()) == 1 and str(f) in err
    assert re.search(pattern, err), err
    assert not out.exists()  # no folder, no plan.json, no instructions.html


def test_the_library_planner_refuses_it_too(tmp_path):
    from taskcentric.dressing.optimize import plan

    person = load_participant(_participant(tmp_path, "- {quantity: forearm_elevation_deg, "
                                                      "min: 45}"))
    with pytest.raises(InvalidInputError, match=r"range_of_motion\.right = "):
        plan(person, load_feasibility(), budget="quick", validation=None)


def test_the_census_counts_what_the_middle_level_starts_from():
    """The up-front check counts the grid poses the middle level's rules keep."""
    from taskcentric.dressing.optimize import (
        BUDGETS,
        _grid,
        _PoseScorer,
        grid_census,
    )
    from taskcentric.dressing.robot_scene import DressingScene

    person = load_participant("participant0")
    feas = load_feasibility()
    scene = DressingScene(person)
    b = BUDGETS["quick"]
    for side in ("left", "right"):
        cs = grid_census(person, side, feas, b.grid_step_deg)
        grid = _grid(person.rom[side], b.grid_step_deg)
        for t, c in cs.items():
            ps = _PoseScorer(scene, side, t, feas, None, b, 0, None)
            assert c.feasible == int(np.count_nonzero(ps.rules(grid) == 0)), (side, t)
            assert c.grid == len(grid) > c.range_of_motion > c.forearm >= c.body >= c.feasible > 0
