"""Rooms as data files: the built-ins load and compile; bad files fail with useful messages."""

from __future__ import annotations

import math
import textwrap

import mujoco
import numpy as np
import pytest

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models import furniture as fu
from taskcentric.models.room import add_room, list_rooms, load_room, support_for

BUILT_INS = ["bed", "bed_fixed", "bed_no_wall", "bedroom_home", "wheelchair"]


def _build(room, inflate_m):
    spec = mujoco.MjSpec()
    add_room(spec, room, inflate_m=inflate_m)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return model, data


def test_list_rooms_names_the_built_ins():
    assert list_rooms() == BUILT_INS


@pytest.mark.parametrize("name", BUILT_INS)
@pytest.mark.parametrize("inflate_m", [0.0, 0.03])
def test_built_in_room_loads_and_compiles(name, inflate_m):
    room = load_room(name)
    assert room.name == name
    model, _ = _build(room, inflate_m)
    floor = model.geom("floor")
    assert model.geom_type[floor.id] == mujoco.mjtGeom.mjGEOM_PLANE
    assert model.geom_group[floor.id] == 1
    for obj in room.objects:
        model.body(f"{obj.name}/base")
    for pname, p in room.parameters.items():
        if not pname.startswith("person/"):
            j = model.joint(pname)
            assert j.range[0] - 1e-9 <= p.bounds[0] <= p.bounds[1] <= j.range[1] + 1e-9


@pytest.mark.parametrize("name", BUILT_INS)
def test_inflated_box_half_sizes_are_exact_plus_margin(name):
    room = load_room(name)
    exact, _ = _build(room, 0.0)
    grown, _ = _build(room, 0.03)
    boxes = exact.geom_type == mujoco.mjtGeom.mjGEOM_BOX
    assert boxes.sum() >= 2
    np.testing.assert_allclose(grown.geom_size[boxes], exact.geom_size[boxes] + 0.03)
    floor = exact.geom("floor").id
    np.testing.assert_allclose(grown.geom_size[floor], exact.geom_size[floor])


def _wall_face_x(name: str) -> float:
    model, data = _build(load_room(name), 0.0)
    g = model.geom("wall/panel").id
    return float(data.geom_xpos[g, 0] + model.geom_size[g, 0])


def test_wall_face_is_behind_the_headboard_in_bed_and_far_back_without_wall():
    assert _wall_face_x("bed") == pytest.approx(-0.09, abs=1e-9)
    assert _wall_face_x("bed_no_wall") <= -0.09 - 2.9
    assert load_room("bed_no_wall").robot.bounds["x"][0] == pytest.approx(-1.5)


def test_bed_room_numbers_follow_the_reference():
    room = load_room("bed")
    p = room.parameters
    assert p["bed/height"].role == "controllable" and p["bed/height"].bounds == (0.0, 0.25)
    np.testing.assert_allclose(p["bed/head_rest"].bounds, [0.0, math.radians(75)])
    assert p["bed/head_rest"].default == pytest.approx(math.radians(37.5))
    assert p["bed/leg_rest"].role == "fixed" and p["bed/leg_rest"].default == 0.0
    assert p["person/offset_x"].sigma == pytest.approx(0.025)
    assert p["person/offset_y"].sigma == pytest.approx(0.05)
    b = room.robot.bounds
    assert b["x"] == (0.3, 3.0) and b["y"] == (-1.7, 1.7) and b["torso"] == (0.0, 0.3)
    np.testing.assert_allclose(b["theta"], [-2 * math.pi, 2 * math.pi])
    ys = sorted(c["y"] for c in room.robot.initial)
    assert ys == [-0.85, 0.85]
    assert all(c["x"] == pytest.approx(1.65) for c in room.robot.initial)  # midpoint
    assert room.robot.error["theta"] == pytest.approx(math.radians(5))


def test_wheelchair_room_numbers_follow_the_reference():
    room = load_room("wheelchair")
    assert room.person_support == "wheelchair"
    assert room.support_object == "wheelchair"
    assert room.robot.bounds["x"] == (0.0, 2.5)
    p = room.parameters
    assert p["person/yaw"].role == "uncontrollable"
    assert p["person/yaw"].sigma == pytest.approx(math.radians(5))
    np.testing.assert_allclose(p["person/neck_rotation"].values, np.radians([-45, 0, 45]))
    assert p["person/neck_rotation"].default == 0.0
    assert len(room.robot.initial) == 2


def test_support_for_bed_follows_the_joint_values():
    room = load_room("bed")
    s = support_for(room, {"bed/height": 0.1, "bed/head_rest": math.radians(30)})
    assert isinstance(s, fu.BedSupport)
    assert s.surface_z == pytest.approx(0.68) and s.hinge_x == pytest.approx(0.755)
    assert s.head_rest == pytest.approx(math.radians(30))
    default = support_for(room, {})
    assert default.surface_z == pytest.approx(0.58 + 0.125)


def test_support_for_bed_matches_the_compiled_room():
    room = load_room("bed")
    model, data = _build(room, 0.0)
    values = {"bed/height": 0.2, "bed/head_rest": math.radians(45)}
    for name, v in values.items():
        data.qpos[model.joint(name).qposadr[0]] = v
    mujoco.mj_kinematics(model, data)
    s = support_for(room, values)
    site = data.site_xpos[model.site("bed/head_rest_hinge").id]
    np.testing.assert_allclose(site, [s.hinge_x, 0.0, s.hinge_z], atol=1e-9)


def test_support_for_wheelchair():
    s = support_for(load_room("wheelchair"), {})
    assert isinstance(s, fu.WheelchairSupport)
    assert s.seat_z == pytest.approx(0.45) and s.table_z == pytest.approx(0.91)


def test_bedroom_laptop_stands_on_the_overbed_table_facing_the_head():
    room = load_room("bedroom_home")
    model, data = _build(room, 0.0)
    table_top = _top_z(model, data, "overbed_table/top")
    laptop = model.geom("laptop/keyboard").id
    bottom = data.geom_xpos[laptop, 2] - model.geom_size[laptop, 2]
    assert bottom == pytest.approx(table_top)
    corners = np.array(
        [data.site_xpos[model.site(f"laptop/screen_corner_{i}").id] for i in range(4)]
    )
    assert corners[:, 2].min() > table_top
    # the screen leans away from the person at the head end (-x): top edge at larger x
    assert corners[2:, 0].min() > corners[:2, 0].max()
    assert room.parameters["bed/height"].bounds == (0.0, 0.08)


def _top_z(model, data, geom: str) -> float:
    g = model.geom(geom).id
    return float(data.geom_xpos[g, 2] + model.geom_size[g, 2])


# --- bad files ------------------------------------------------------------------

GOOD = """
name: custom
objects:
  - {type: bed, name: bed}
  - {type: wall, name: wall, pose: {x: -0.09}}
person: {support: bed}
parameters:
  bed/height: {role: controllable, bounds: [0.0, 0.25], default: 0.0}
robot:
  bounds: {x: [0.3, 3.0], y: [-1.7, 1.7], theta_deg: [-360, 360], torso: [0.0, 0.3]}
"""


def _write(tmp_path, text: str, name: str = "room.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_good_custom_file_loads(tmp_path):
    room = load_room(_write(tmp_path, GOOD))
    assert room.name == "custom" and room.support_object == "bed"
    assert room.person_support == "bed" and room.robot_bounds["x"] == (0.3, 3.0)
    assert room.parameters["bed/head_rest"].role == "fixed"  # unmentioned joints are fixed at 0
    assert room.robot.initial[0]["y"] == pytest.approx(0.0)


@pytest.mark.parametrize(
    ("old", "new", "error", "pattern"),
    [
        (
            "{type: wall,",
            "{type: sofa,",
            InvalidInputError,
            r"room\.yaml: objects\[1\]\.type = 'sofa' .*one of: bed, laptop, nightstand, "
            r"overbed_table, wall, wheelchair",
        ),
        (
            "role: controllable",
            "role: adjustable",
            InvalidInputError,
            r"room\.yaml: parameters\.bed/height\.role = 'adjustable' .*one of: controllable, "
            r"fixed, free, uncontrollable",
        ),
        (
            "bounds: [0.0, 0.25]",
            "bounds: [0.25, 0.0]",
            InvalidInputError,
            r"room\.yaml: parameters\.bed/height\.bounds = \[0\.25, 0\.0\] .*lo <= hi",
        ),
        (
            "default: 0.0}",
            "default: 0.4}",
            InvalidInputError,
            r"room\.yaml: parameters\.bed/height\.default = 0\.4 .*within bounds \[0, 0\.25\]",
        ),
        (
            "person: {support: bed}\n",
            "",
            InvalidInputError,
            r"room\.yaml: person = <missing> .*required",
        ),
        (
            "{type: bed, name: bed}",
            "{name: bed}",
            InvalidInputError,
            r"room\.yaml: objects\[0\]\.type = <missing> .*required",
        ),
        (
            "torso: [0.0, 0.3]",
            "theta: [0.0, 0.3], torso: [0, 1]",
            InvalidInputError,
            r"room\.yaml: robot\.bounds .*only one of 'theta' and 'theta_deg'",
        ),
        (
            "theta_deg: [-360, 360], ",
            "",
            InvalidInputError,
            r"room\.yaml: robot\.bounds = .*missing: theta",
        ),
        (
            "support: bed",
            "support: wall",
            UnknownNameError,
            r"room\.yaml: person\.support = 'wall' .*one of: bed",
        ),
        (
            "bed/height:",
            "bed/tilt:",
            UnknownNameError,
            r"room\.yaml: parameters = 'bed/tilt' .*bed/head_rest, bed/height, bed/leg_rest",
        ),
        (
            "bounds: [0.0, 0.25]",
            "bounds: [0.0, 0.5]",
            InvalidInputError,
            r"parameters\.bed/height\.bounds = \[0\.0, 0\.5\] .*joint range \[0, 0\.25\]",
        ),
        (
            "{type: bed, name: bed}",
            "{type: bed, name: bed, spec: {head_rest_lenght: 1}}",
            InvalidInputError,
            r"objects\[0\]\.spec\.head_rest_lenght is not a field.*'head_rest_length'",
        ),
        (
            "pose: {x: -0.09}",
            "pose: {x: far}",
            InvalidInputError,
            r"objects\[1\]\.pose\.x = 'far' .*a number",
        ),
    ],
)
def test_bad_room_file_names_file_field_and_valid_choices(tmp_path, old, new, error, pattern):
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(error, match=pattern):
        load_room(path)


def test_default_outside_bounds_in_degrees_is_reported_in_degrees(tmp_path):
    text = GOOD.replace(
        "parameters:\n",
        "parameters:\n  bed/head_rest: {role: controllable, bounds_deg: [0, 75], "
        "default_deg: 80}\n",
    )
    with pytest.raises(
        InvalidInputError, match=r"parameters\.bed/head_rest\.default_deg = 80\.0 .*\[0, 75\]"
    ):
        load_room(_write(tmp_path, text))


def test_free_and_uncontrollable_need_their_numbers(tmp_path):
    text = GOOD.replace("parameters:\n", "parameters:\n  person/neck_rotation: {role: free}\n")
    with pytest.raises(InvalidInputError,
                       match=r"person/neck_rotation = .*'values' or 'values_deg'"):
        load_room(_write(tmp_path, text))
    text = GOOD.replace(
        "parameters:\n", "parameters:\n  person/offset_x: {role: uncontrollable, sigma: -1}\n"
    )
    with pytest.raises(InvalidInputError, match=r"person/offset_x\.sigma = -1 .*>= 0"):
        load_room(_write(tmp_path, text))


def test_placed_on_must_name_an_earlier_table(tmp_path):
    text = GOOD.replace("  - {type: wall,", "  - {type: laptop, placed_on: desk}\n  - {type: wall,")
    with pytest.raises(UnknownNameError, match=r"objects\[1\]\.placed_on = 'desk'"):
        load_room(_write(tmp_path, text))


def test_unknown_room_name_lists_the_built_ins():
    with pytest.raises(UnknownNameError, match=r"room = .kitchen. .*bed, bed_fixed, bed_no_wall"):
        load_room("kitchen")


def test_unreadable_files_raise_model_file_error(tmp_path):
    with pytest.raises(ModelFileError, match="no such room file"):
        load_room(tmp_path / "absent.yaml")
    with pytest.raises(ModelFileError, match="not valid YAML"):
        load_room(_write(tmp_path, "name: [unclosed\n"))
    with pytest.raises(InvalidInputError, match=r"<top level> = \[1, 2\] .*a mapping"):
        load_room(_write(tmp_path, "[1, 2]\n"))


def test_uncontrollable_bounds_default_to_three_sigma(tmp_path):
    text = GOOD.replace(
        "parameters:\n", "parameters:\n  person/yaw: {role: uncontrollable, sigma_deg: 5}\n"
    )
    p = load_room(_write(tmp_path, text)).parameters["person/yaw"]
    np.testing.assert_allclose(p.bounds, np.radians([-15, 15]))
    assert p.angular and p.default == 0.0
