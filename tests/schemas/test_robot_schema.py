"""The robot file schema: the built-in PR2 unchanged, every class of bad input refused.

Each bad file is the built-in PR2 with one edit; the error must name the file and
the field path, say what would be valid, and fit on one line.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml

from taskcentric import cli
from taskcentric.errors import InvalidInputError, ModelFileError
from taskcentric.fileio import read_yaml
from taskcentric.models.robot import load_robot
from taskcentric.schemas.robot import RobotFile

PR2_PATH = Path(str(resources.files("taskcentric") / "data" / "robots" / "pr2.yaml"))
PR2 = read_yaml(PR2_PATH)

# sha256 of repr(asdict(load_robot("pr2")) without "source"), from the hand-written
# loader this schema replaced (commit b9e2798), and a few of its numbers in the clear
OLD_LOADER_DIGEST = "15d2a769160b26277c4f8a17c84b3bfc182f1dc29b1316d06291a617703cdf52"


def _write(tmp_path: Path, d: object, name: str = "bot.yaml") -> str:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return str(p)


def _edited(edit) -> dict:
    d = copy.deepcopy(PR2)
    edit(d)
    return d


def _set(path: str, value: object):
    """An edit setting ``a.b[2].c`` (``...=DEL`` deletes it)."""
    parts = path.replace("[", ".").replace("]", "").split(".")
    keys = [int(k) if k.isdigit() else k for k in parts]

    def edit(d):
        for k in keys[:-1]:
            d = d[k]
        if value is DEL:
            del d[keys[-1]]
        else:
            d[keys[-1]] = value

    return edit


DEL = object()
L = "arms.left"


def _six_joint_arm(d):
    arm = d["arms"]["left"]
    del arm["joints"][6]
    arm["collision"] = [s for s in arm["collision"] if s["link"] != "l_wrist_roll_joint"]
    arm["postures"] = {k: v[:6] for k, v in arm["postures"].items()}


def _unnamed_twins(d):
    for s in d["base"]["collision"]:
        del s["name"]


BAD = [
    # numbers: NaN, inf, strings, booleans, huge values, wrong lengths
    ("nan_origin", _set(f"{L}.joints[0].origin[1]", math.nan),
     r"arms\.left\.joints\[0\]\.origin\[1\] = nan .*a finite number"),
    ("inf_origin", _set(f"{L}.joints[3].origin[0]", math.inf),
     r"arms\.left\.joints\[3\]\.origin\[0\] = inf .*finite"),
    ("string_number", _set("base.footprint_to_base_link[2]", "0.051"),
     r"base\.footprint_to_base_link\[2\] = '0\.051' .*a number"),
    ("bool_number", _set("head.camera.position[0]", True),
     r"head\.camera\.position\[0\] = True .*a number"),
    ("huge_number", _set("base.footprint_to_base_link[0]", 1e300),
     r"base\.footprint_to_base_link\[0\] = 1e\+300 .*<= 20"),
    ("two_numbers", _set("torso.joint.origin", [0.0, 0.0]),
     r"torso\.joint\.origin = \[0\.0, 0\.0\] .*a list of 3"),
    ("axis_text", _set(f"{L}.joints[0].axis", "z"), r"arms\.left\.joints\[0\]\.axis = 'z'"),
    ("zero_axis", _set(f"{L}.joints[1].axis", [0, 0, 0]),
     r"arms\.left\.joints\[1\]\.axis = \[0, 0, 0\] .*non-zero"),
    # shapes: sizes, radii, degenerate capsules, types, fields, links, names
    ("zero_box_size", _set("base.collision[0].size[0]", 0),
     r"base\.collision\[0\]\.size\[0\] = 0 .*>= 0\.001"),
    ("negative_box_size", _set("torso.collision[1].size[2]", -0.1),
     r"torso\.collision\[1\]\.size\[2\] = -0\.1 .*>= 0\.001"),
    ("tiny_box_size", _set("base.collision[1].size[1]", 1e-300),
     r"base\.collision\[1\]\.size\[1\] = 1e-300 .*>= 0\.001"),
    ("zero_radius", _set(f"{L}.collision[1].radius", 0.0),
     r"arms\.left\.collision\[1\]\.radius = 0\.0 .*>= 0\.001"),
    ("negative_radius", _set(f"{L}.collision[0].radius", -1),
     r"arms\.left\.collision\[0\]\.radius = -1 .*>= 0\.001"),
    ("base_without_shapes", _set("base.collision", []),
     r"base\.collision = \[\] .*at least one shape on the base_link"),
    ("torso_without_shapes", _set("torso.collision", DEL),
     r"torso\.collision = \[\] .*at least one shape on the torso"),
    ("head_link_without_shape", lambda d: d["head"]["collision"].pop(0),
     r"head\.collision = .*at least one shape on the link of head_pan_joint"),
    ("arm_shape_without_link", _set(f"{L}.collision[2].link", DEL),
     r"arms\.left\.collision\[2\]\.link = <missing> .*required"),
    ("null_shape_name", _set(f"{L}.collision[2].name", None),
     r"arms\.left\.collision\[2\]\.name = None .*text"),
    ("capsule_from_eq_to", _set(f"{L}.collision[2].to", [0.08, 0.0, 0.0]),
     r"arms\.left\.collision\[2\]\.to = .*apart from 'from'.*type: sphere"),
    ("shape_type_typo", _set("base.collision[1].type", "Box"),
     r"base\.collision\[1\]\.type = 'Box' .*did you mean 'box'"),
    ("shape_type_missing", _set("base.collision[1].type", DEL),
     r"base\.collision\[1\]\.type = <missing>"),
    ("shape_not_mapping", _set("base.collision[1]", 5), r"base\.collision\[1\] = 5 .*mapping"),
    ("shape_field_typo", _set(f"{L}.collision[0].raduis", 0.1),
     r"arms\.left\.collision\[0\]\.raduis = 0\.1 .*in a capsule.*did you mean 'radius'"),
    ("shape_field_of_other_type", _set(f"{L}.collision[1].size", [1, 1, 1]),
     r"arms\.left\.collision\[1\]\.size = .*no field 'size' in a sphere"),
    ("link_of_other_arm", _set(f"{L}.collision[3].link", "r_forearm_roll_joint"),
     r"arms\.left\.collision\[3\]\.link = 'r_forearm_roll_joint' .*a joint of this arm.*"
     r"did you mean 'l_forearm_roll_joint'"),
    ("link_typo", _set(f"{L}.collision[0].link", "l_shoulder_pan"),
     r"arms\.left\.collision\[0\]\.link = 'l_shoulder_pan' .*did you mean 'l_shoulder_pan_joint'"),
    ("base_shape_on_torso", _set("base.collision[0].link", "torso"),
     r"base\.collision\[0\]\.link = 'torso' .*'base_link'"),
    ("head_shape_unknown_link", _set("head.collision[1].link", "head_tilt"),
     r"head\.collision\[1\]\.link = 'head_tilt' .*did you mean 'head_tilt_joint'"),
    ("duplicate_shape_name", _set(f"{L}.collision[5].name", "palm"),
     r"arms\.left\.collision\[5\]\.name = 'palm' .*arms\.left\.collision\[4\]\.name has it too"),
    ("duplicate_default_shape_name", _unnamed_twins,
     r"base\.collision\[1\]\.name = 'base_link_box' .*default name"),
    # joints: limits, names
    ("soft_outside_hard", _set(f"{L}.joints[1].soft", [-0.6, 1.2963]),
     r"arms\.left\.joints\[1\]\.soft = \[-0\.6, 1\.2963\] .*within hard \[-0\.5236, 1\.3963\]"),
    ("soft_on_continuous", _set(f"{L}.joints[4].soft", [0, 1]),
     r"arms\.left\.joints\[4\]\.soft = .*continuous"),
    ("soft_null_on_limited", _set(f"{L}.joints[3].soft", None),
     r"arms\.left\.joints\[3\]\.soft = None .*only a continuous joint"),
    ("hard_missing", _set(f"{L}.joints[5].hard", DEL),
     r"arms\.left\.joints\[5\]\.hard = <missing> .*required"),
    ("hard_reversed", _set(f"{L}.joints[5].hard", [0.0, -2.18]),
     r"arms\.left\.joints\[5\]\.hard = \[0\.0, -2\.18\] .*lo <= hi"),
    ("hard_beyond_a_turn", _set(f"{L}.joints[5].hard", [-10.0, 0.0]),
     r"arms\.left\.joints\[5\]\.hard = .*within \[-6\.283, 6\.283\]"),
    ("duplicate_joint_in_arm", _set(f"{L}.joints[1].name", "l_shoulder_pan_joint"),
     r"arms\.left\.joints\[1\]\.name = 'l_shoulder_pan_joint' .*arms\.left\.joints\[0\]\.name "
     r"has it too"),
    ("duplicate_joint_across_arms", _set("arms.right.joints[2].name", "l_upper_arm_roll_joint"),
     r"arms\.right\.joints\[2\]\.name = 'l_upper_arm_roll_joint' .*arms\.left\.joints\[2\]"),
    ("joint_named_like_head", _set(f"{L}.joints[0].name", "head_pan_joint"),
     r"arms\.left\.joints\[0\]\.name = 'head_pan_joint' .*head\.joints\[0\]\.name has it too"),
    ("reserved_joint_name", _set("head.joints[0].name", "torso"),
     r"head\.joints\[0\]\.name = 'torso' .*base_x, base_y, base_theta, torso"),
    ("same_link_name", _set(f"{L}.joints[0].name", "l_elbow_flex"),
     r"arms\.left\.joints\[3\]\.name = 'l_elbow_flex_joint' .*link, 'l_elbow_flex_link'"),
    ("reserved_link_name", _set(f"{L}.joints[0].name", "base"),
     r"arms\.left\.joints\[0\]\.name = 'base' .*link, 'base_link'"),
    ("empty_name", _set(f"{L}.joints[2].name", ""),
     r"arms\.left\.joints\[2\]\.name = '' .*non-empty"),
    ("name_not_text", _set("name", 5), r"name = 5 .*text"),
    # postures: length, range, the rest posture
    ("posture_too_short", _set(f"{L}.postures.up", [0.0] * 6),
     r"arms\.left\.postures\.up = .*7 numbers, got 6"),
    ("posture_out_of_range", _set(f"{L}.postures.tucked[0]", 100),
     r"arms\.left\.postures\.tucked\[0\] = 100 .*<= 6\.28"),
    ("posture_nan", _set(f"{L}.postures.tucked[2]", math.nan),
     r"arms\.left\.postures\.tucked\[2\] = nan .*finite"),
    ("no_rest_posture", _set(f"{L}.postures.tucked", DEL),
     r"arms\.left\.postures = \['up'\] .*a 'tucked' posture"),
    # arms
    ("arm_without_joints", _set(f"{L}.joints", []), r"arms\.left\.joints = \[\] .*at least 1"),
    ("no_arms", _set("arms", {}), r"arms = \{\} .*at least one arm"),
    ("null_arm", _set("arms.left", None), r"arms\.left = None .*mapping"),
    ("unknown_arm", _set("arms.middle", PR2["arms"]["left"]),
     r"arms\.middle is not a field here.*left, right"),
    # torso: prismatic along a unit axis, with limits
    ("torso_axis_not_unit", _set("torso.joint.axis", [0, 0, 2]),
     r"torso\.joint\.axis = .*a unit vector.*norm is 2"),
    ("torso_without_limits", _set("torso.joint.hard", None), r"torso\.joint\.hard = None"),
    ("torso_soft_outside", _set("torso.joint.soft", [0.0, 0.5]),
     r"torso\.joint\.soft = \[0\.0, 0\.5\] .*within hard \[0, 0\.33\]"),
    # head and camera
    ("fovy_zero", _set("head.camera.fovy_deg", 0), r"head\.camera\.fovy_deg = 0 .*> 0"),
    ("fovy_180", _set("head.camera.fovy_deg", 180), r"head\.camera\.fovy_deg = 180 .*< 180"),
    ("fovy_text", _set("head.camera.fovy_deg", "wide"), r"head\.camera\.fovy_deg = 'wide'"),
    ("camera_without_head", _set("head.joints", []),
     r"head\.camera = .*no camera without head joints"),
    ("head_shapes_without_head", lambda d: d["head"].update(joints=[], camera=None) or
     d["head"].pop("camera"), r"head\.collision = .*no head shapes without head joints"),
    # IK backend: a known one, and an arm it can solve
    ("unknown_backend", _set("ik_backend", "ikfst"),
     r"ik_backend = 'ikfst' .*did you mean 'ikfast'"),
    ("null_backend", _set("ik_backend", None), r"ik_backend = None .*pr2_analytic"),
    ("six_joint_arm", _six_joint_arm, r"arms\.left\.joints = '<6 joints>' .*7 joints.*PR2"),
    ("longer_upper_arm", _set(f"{L}.joints[3].origin", [0.45, 0.0, 0.0]),
     r"arms\.left\.joints\[3\]\.origin = \[0\.45, 0\.0, 0\.0\] .*\[0\.4, 0, 0\] \(elbow flex\)"),
    ("other_axis", _set("arms.right.joints[5].axis", [0, 0, 1]),
     r"arms\.right\.joints\[5\]\.axis = .*\[0, 1, 0\] \(wrist flex\)"),
    ("other_tool", _set(f"{L}.tool_offset", [0.2, 0, 0]),
     r"arms\.left\.tool_offset = .*\[0\.18, 0, 0\]"),
    ("moved_torso", _set("torso.joint.origin", [0.0, 0.0, 0.739675]),
     r"torso\.joint\.origin = \[0\.0, 0\.0, 0\.739675\] .*\[-0\.05, 0, 0\.739675\]"),
    ("moved_shoulder", _set("arms.right.joints[0].origin", [0.0, 0.188, 0.0]),
     r"arms\.right\.joints\[0\]\.origin = .*\[0, -0\.188, 0\].*right shoulder"),
    ("tilted_torso", _set("torso.joint.axis", [0, 1, 0]), r"torso\.joint\.axis = .*\[0, 0, 1\]"),
    ("continuous_roll", lambda d: d["arms"]["left"]["joints"][2].update(hard=None, soft=None),
     r"arms\.left\.joints\[2\]\.hard = None .*sweeps the upper-arm roll"),
    # unknown and missing keys
    ("unknown_top_key", _set("extra", 1), r"extra is not a field here"),
    ("field_typo", _set("base.collison", []), r"base\.collison is not a field.*'collision'"),
    ("joint_field_typo", _set(f"{L}.joints[0].orgin", [0, 0, 0]),
     r"arms\.left\.joints\[0\]\.orgin is not a field.*'origin'"),
    ("missing_base", _set("base", DEL), r"base = <missing> .*required"),
    ("missing_torso_joint", _set("torso.joint", DEL), r"torso\.joint = <missing>"),
]


@pytest.mark.parametrize(("edit", "pattern"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_robot_field_is_refused_with_its_path(tmp_path, edit, pattern):
    path = _write(tmp_path, _edited(edit))
    with pytest.raises(InvalidInputError, match=pattern) as ei:
        load_robot(path)
    assert str(ei.value).startswith(path + ": ")
    assert "\n" not in str(ei.value)


def test_builtin_pr2_loads_as_the_old_loader_did():
    robot = load_robot("pr2")
    d = dataclasses.asdict(robot)
    assert d.pop("source") == str(PR2_PATH)
    assert hashlib.sha256(repr(d).encode()).hexdigest() == OLD_LOADER_DIGEST
    # the same figures in the clear
    assert robot.name == "pr2" and robot.ik_backend == "pr2_analytic"
    assert robot.footprint_to_base_link == (0.0, 0.0, 0.051)
    assert robot.torso.origin == (-0.05, 0.0, 0.739675) and robot.torso.prismatic
    assert robot.torso.hard == (0.0, 0.33) and robot.torso.soft == (0.0115, 0.325)
    assert [j.name for j in robot.head_joints] == ["head_pan_joint", "head_tilt_joint"]
    assert robot.camera_position == (0.0682, 0.03, 0.1146) and robot.camera_fovy_deg == 55.0
    left = robot.arm("left")
    assert left.n_joints == 7 and left.tool_offset == (0.18, 0.0, 0.0)
    assert left.joints[0].origin == (0.0, 0.188, 0.0) and left.joints[0].axis == (0.0, 0.0, 1.0)
    assert left.joints[4].hard is None and left.joints[4].soft is None
    assert left.joints[3].soft == (-2.1213, -0.15)
    assert [s.name for s in left.collision] == [
        "shoulder_pan", "shoulder_lift", "upper_arm", "forearm", "palm", "fingers"]
    cap = left.collision[0]
    assert (cap.type, cap.start, cap.end, cap.radius) == (
        "capsule", (0.0, 0.0, -0.38), (0.0, 0.0, 0.03), 0.115)
    assert left.postures["tucked"] == (1.5708, -0.52, 0.0, -2.0944, 0.0, 0.0, 0.0)
    assert list(robot.arms) == ["left", "right"]


def test_a_copy_of_the_pr2_file_loads_to_the_same_robot(tmp_path):
    """A valid user file is accepted: the built-in written back by yaml.safe_dump."""
    robot = load_robot(_write(tmp_path, PR2, "copy.yaml"))
    builtin = load_robot("pr2")
    assert dataclasses.replace(robot, source="") == dataclasses.replace(builtin, source="")


def test_defaults_and_normalized_axes(tmp_path):
    d = copy.deepcopy(PR2)
    del d["name"]
    d["head"]["joints"][0]["axis"] = [0, 0, 3]  # any non-zero revolute axis, normalized
    del d["head"]["camera"]  # default camera
    for s in d["base"]["collision"]:
        s.pop("name")
    d["base"]["collision"].pop()  # one unnamed box: default name base_link_box
    del d["arms"]["right"]
    del d["arms"]["left"]["joints"][1]["soft"]  # soft defaults to hard
    robot = load_robot(_write(tmp_path, d, "mybot.yaml"))
    assert robot.name == "mybot"
    assert robot.head_joints[0].axis == (0.0, 0.0, 1.0)
    assert (robot.camera_position, robot.camera_fovy_deg) == ((0.0, 0.0, 0.0), 55.0)
    assert [s.name for s in robot.base_collision] == ["base_link_box"]
    assert list(robot.arms) == ["left"]
    assert robot.arm("left").joints[1].soft == robot.arm("left").joints[1].hard == (-0.5236, 1.3963)


def test_postures_outside_the_soft_limits_are_clipped_when_used():
    arm = load_robot("pr2").arm("left")
    raw = np.array(arm.postures["up"])
    lo, hi = arm.limits("soft")
    assert not np.all((raw >= lo) & (raw <= hi))  # the file's 'up' leaves the limits...
    q = arm.posture("up")
    assert np.all((q >= lo) & (q <= hi))  # ...and is clipped into them
    assert q[1] == pytest.approx(1.2963) and q[4] == raw[4]  # continuous joints untouched


def test_yaml_level_problems_name_the_file(tmp_path):
    text = PR2_PATH.read_text()
    dup = tmp_path / "dup.yaml"
    dup.write_text(text + "name: other\n")
    with pytest.raises(ModelFileError, match=r"dup\.yaml: .*duplicate key 'name'"):
        load_robot(str(dup))
    alias = tmp_path / "alias.yaml"
    alias.write_text(text.replace("tool_offset: [0.18", "tool_offset: &t [0.18", 1))
    with pytest.raises(ModelFileError, match="anchors"):
        load_robot(str(alias))
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n")
    with pytest.raises(InvalidInputError, match=r"list\.yaml: <top level> .*a mapping"):
        load_robot(str(lst))
    with pytest.raises(ModelFileError, match="no such robot file"):
        load_robot(str(tmp_path / "absent.yaml"))


def test_fk_on_a_bad_robot_file_exits_2_with_one_line(tmp_path, capsys):
    path = _write(tmp_path, _edited(_set(f"{L}.joints[0].origin[1]", math.nan)))
    code = cli.main(["fk", "--robot", path, "--q", "0,0,0,0,0,0,0"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and path in err
    assert "arms.left.joints[0].origin[1] = nan" in err and "finite" in err
    good = _write(tmp_path, PR2, "good.yaml")
    assert cli.main(["fk", "--robot", good, "--q", "0,0,0,0,0,0,0", "--json"]) == 0
    assert cli.main(["fk", "--q", "0,0,0,0,0,0,0", "--json"]) == 0  # the built-in
    mine, builtin = capsys.readouterr().out.splitlines()
    assert mine == builtin and '"position": [0.951' in mine


def test_json_schema_describes_every_field():
    schema = RobotFile.model_json_schema()
    defs = schema["$defs"]
    assert {"BoxFile", "CapsuleFile", "SphereFile", "RevoluteJointFile"} <= set(defs)
    assert set(defs["CapsuleFile"]["required"]) == {"type", "from", "to", "radius"}
    for name, d in [("RobotFile", schema), *defs.items()]:
        for field, prop in d.get("properties", {}).items():
            if field == "type":
                continue
            ref = prop.get("$ref", "").rsplit("/", 1)[-1]
            assert prop.get("description") or defs.get(ref, {}).get("description"), (name, field)
