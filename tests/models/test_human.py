"""The person model: dimensions, person files, MuJoCo tree, frames and postures."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models import human
from taskcentric.models.human import (
    BODY_JOINTS,
    EXACT_SUFFIX,
    FRAMES,
    HEAD_SINK,
    JOINT_NAMES,
    LENGTH_FIELDS,
    SUPINE_ARM_SINK,
    PersonProfile,
    add_person,
    apply_posture,
    body_with_overrides,
    calibration,
    default_body,
    default_profile,
    frame_world_poses,
    load_person,
    posture_seated_in_wheelchair,
    posture_supine_on_bed,
    scaled_body,
)

SURFACE = 0.58
FLAT_BED = SimpleNamespace(hinge_x=0.755, hinge_z=SURFACE, surface_z=SURFACE, head_rest=0.0)
WHEELCHAIR = SimpleNamespace(seat_z=0.45, seat_back_x=0.40, seat_y=0.0, table_z=0.91)

# Original model, flat bed at its lowest height (original_system.md §1.1).
SUPINE_TARGETS = {
    "head": (0.345, 0.0, SURFACE + 0.065),
    "upper_arm_left": (0.592, 0.175, SURFACE + 0.05),
    "upper_arm_right": (0.592, -0.175, SURFACE + 0.05),
    "forearm_left": (0.869, 0.225, SURFACE - 0.003),
    "forearm_right": (0.869, -0.225, SURFACE - 0.003),
    "thigh_left": (1.049, 0.086, SURFACE + 0.05),
    "thigh_right": (1.049, -0.086, SURFACE + 0.05),
    "knee_left": (1.476, 0.086, SURFACE + 0.034),
    "knee_right": (1.476, -0.086, SURFACE + 0.034),
}
ANKLE_TARGETS_XY = {"foot_left": (1.886, 0.086), "foot_right": (1.886, -0.086)}


def build(profile: PersonProfile | None = None, *, inflate: bool = False):
    spec = mujoco.MjSpec()
    add_person(spec, spec.worldbody, profile or default_profile(), inflate=inflate)
    model = spec.compile()
    return model, mujoco.MjData(model)


def posed(q, profile=None):
    model, data = build(profile)
    apply_posture(model, data, q)
    mujoco.mj_kinematics(model, data)
    return model, data


def capsules_world(model, data):
    """name -> (endpoint a, endpoint b, radius) of every person capsule, in world."""
    out = {}
    for i in range(model.ngeom):
        if model.geom_type[i] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            continue
        axis = data.geom_xmat[i].reshape(3, 3)[:, 2]
        h = model.geom_size[i, 1]
        c = data.geom_xpos[i]
        out[model.geom(i).name] = (c - h * axis, c + h * axis, model.geom_size[i, 0])
    return out


def box_corners_world(model, data):
    out = {}
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for i in range(model.ngeom):
        if model.geom_type[i] == mujoco.mjtGeom.mjGEOM_BOX:
            R = data.geom_xmat[i].reshape(3, 3)
            out[model.geom(i).name] = data.geom_xpos[i] + (signs * model.geom_size[i]) @ R.T
    return out


def bed_planes(support):
    """(point, unit normal toward the person) of the flat section and the head rest."""
    t = support.head_rest
    flat = (np.array([0.0, 0.0, support.surface_z]), np.array([0.0, 0.0, 1.0]))
    rest = (
        np.array([support.hinge_x, 0.0, support.hinge_z]),
        np.array([math.sin(t), 0.0, math.cos(t)]),
    )
    return flat, rest


# --- model building -----------------------------------------------------------


@pytest.mark.parametrize("inflate", [False, True])
def test_person_compiles_with_prefixed_names(inflate):
    model, data = build(inflate=inflate)
    for name in JOINT_NAMES:
        model.joint("person/" + name)
    for name in FRAMES:
        model.site("person/" + name)
    objects = ((mujoco.mjtObj.mjOBJ_BODY, model.nbody), (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom))
    for kind, n in objects:
        for i in range(n):
            name = mujoco.mj_id2name(model, kind, i)
            assert name == "world" or name.startswith("person/")
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    assert np.all(model.geom_group == 1) and np.all(model.site_group == 3)
    assert model.njnt == len(JOINT_NAMES)


def test_inflated_radii_are_1_3_times_exact_and_lengths_equal():
    exact, _ = build(inflate=False)
    fat, _ = build(inflate=True)
    names = [exact.geom(i).name for i in range(exact.ngeom)]
    ids = np.array([fat.geom(n).id for n in names])  # the inflated geoms, by name
    caps = exact.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE
    assert caps.sum() >= 15
    np.testing.assert_allclose(fat.geom_size[ids[caps], 0], 1.3 * exact.geom_size[caps, 0])
    np.testing.assert_allclose(fat.geom_size[ids[caps], 1], exact.geom_size[caps, 1])
    boxes = exact.geom_type == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(fat.geom_size[ids[boxes]], exact.geom_size[boxes] * [1.2, 1.5, 1.5])


def test_inflated_model_keeps_an_exact_invisible_massless_twin_of_every_geom():
    exact, _ = build(inflate=False)
    fat, _ = build(inflate=True)
    assert fat.ngeom == 2 * exact.ngeom
    for i in range(exact.ngeom):
        twin = fat.geom(exact.geom(i).name + EXACT_SUFFIX)
        np.testing.assert_allclose(twin.size, exact.geom_size[i])
        np.testing.assert_allclose(twin.pos, exact.geom_pos[i])
        assert twin.rgba[3] == 0.0
    assert fat.body_mass.sum() == pytest.approx(exact.body_mass.sum())


def test_joint_limits_come_from_range_of_motion():
    model, _ = build()
    lo, hi = model.joint("person/elbow_left").range
    assert lo == pytest.approx(0.0) and hi == pytest.approx(math.radians(150.0))
    lo, hi = model.joint("person/neck_rotation").range
    assert hi == pytest.approx(-lo) and math.radians(55) <= hi <= math.radians(80)
    assert all(model.jnt_limited)


# --- dimensions -----------------------------------------------------------------


def test_overriding_a_segment_changes_the_compiled_model():
    body = body_with_overrides(default_body(), upper_arm_length=0.33, thigh_radius=0.1)
    model, _ = build(PersonProfile("long arms", "male", body))
    np.testing.assert_allclose(model.body("person/forearm_left_link").pos, [0, 0, -0.33])
    np.testing.assert_allclose(model.body("person/forearm_right_link").pos, [0, 0, -0.33])
    assert model.geom("person/upper_arm_left").size[1] == pytest.approx(0.33 / 2)
    assert model.geom("person/thigh_left").size[0] == pytest.approx(0.1)
    default_model, _ = build()
    np.testing.assert_allclose(default_model.body("person/forearm_left_link").pos, [0, 0, -0.282])


def test_unknown_segment_name_lists_the_valid_names():
    with pytest.raises(UnknownNameError, match=r"upper_arm_lenght.*upper_arm_length"):
        body_with_overrides(default_body(), upper_arm_lenght=0.3)


@pytest.mark.parametrize("value", [0.0, -0.2, 30.0, float("nan"), "long"])
def test_absurd_segment_values_are_rejected(value):
    with pytest.raises(InvalidInputError, match="forearm_length"):
        body_with_overrides(default_body(), forearm_length=value)


def test_default_male_is_the_50th_percentile():
    body = default_body()
    assert body.stature == pytest.approx(1.755)
    assert 75.0 <= body.mass <= 86.0
    assert 0.17 <= body.shoulder_half_width <= 0.18
    assert 0.085 <= body.hip_half_width <= 0.09
    female = default_body("female")
    assert female.stature < body.stature and female.mass < body.mass
    with pytest.raises(InvalidInputError, match="female"):
        default_body("other")


def test_scaled_body_is_longer_in_every_length():
    tall, ref = scaled_body(1.9), default_body()
    for name in LENGTH_FIELDS:
        assert getattr(tall, name) > getattr(ref, name), name
    assert tall.upper_arm_length == pytest.approx(ref.upper_arm_length * 1.9 / 1.755)
    assert scaled_body(1.755) == ref


def test_heavier_person_has_thicker_segments_same_lengths():
    ref, heavy = default_body(), scaled_body(1.755, 110.0)
    assert heavy.thigh_radius == pytest.approx(ref.thigh_radius * math.sqrt(110.0 / ref.mass))
    assert heavy.thigh_length == pytest.approx(ref.thigh_length)


# --- supine on a bed --------------------------------------------------------------


def supine_frames(support=FLAT_BED, **kw):
    model, data = posed(posture_supine_on_bed(default_profile(), support, **kw))
    return model, data, frame_world_poses(model, data)


def test_supine_posture_sets_every_joint_within_limits():
    q = posture_supine_on_bed(default_profile(), FLAT_BED)
    assert set(q) == {"person/" + n for n in JOINT_NAMES}
    rom = default_profile().range_of_motion
    for name in BODY_JOINTS:
        lo, hi = rom[name]
        assert lo - 1e-9 <= q["person/" + name] <= hi + 1e-9, name


def test_supine_flat_frames_land_on_the_original_model():
    *_, frames = supine_frames()
    for name, target in SUPINE_TARGETS.items():
        p = frames[name][:3, 3]
        assert np.linalg.norm(p - target) < 0.03, (name, p, target)
    for name, (x, y) in ANKLE_TARGETS_XY.items():
        assert np.linalg.norm(frames[name][:3, 3][:2] - (x, y)) < 0.03, name


def test_supine_flat_frame_axes():
    *_, f = supine_frames()
    ex, ey, ez = np.eye(3)
    assert f["head"][:3, 0] @ ez > 0.99  # out of the face: up
    assert f["head"][:3, 2] @ -ex > 0.99  # top of the head: toward the headboard
    assert f["head"][:3, 1] @ ey > 0.99
    for side in ("left", "right"):
        ua = f[f"upper_arm_{side}"]
        assert ua[:3, 2] @ -ey > 0.97, side  # not mirrored
        assert ua[:3, 1] @ ez > 0.97, side  # anterior = up
        assert ua[:3, 0] @ ex > 0.95, (
            side
        )  # toward the elbow = toward the feet (sloping ~10 deg down, as the original)
        assert f[f"knee_{side}"][:3, 0] @ -ex > 0.99, side  # toward the hip
        assert f[f"knee_{side}"][:3, 2] @ ey > 0.99, side
        assert f[f"thigh_{side}"][:3, 0] @ ex > 0.99, side
        assert f[f"forearm_{side}"][:3, 0] @ ex > 0.95, side
        for name in (f"eye_{side}", "mouth", "forehead", "chest", f"foot_{side}"):
            np.testing.assert_allclose(f[name][:3, :3], f["head"][:3, :3], atol=1e-9)
    for T in f.values():
        R = T[:3, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_neck_rotation_turns_the_head_about_its_long_axis():
    *_, f0 = supine_frames()
    *_, f1 = supine_frames(neck_rotation=math.radians(45))
    np.testing.assert_allclose(f1["head"][:3, 3], f0["head"][:3, 3], atol=1e-9)
    cos = f1["head"][:3, 0] @ f0["head"][:3, 0]
    assert cos == pytest.approx(math.cos(math.radians(45)))
    assert f1["head"][:3, 0][1] > 0.5  # face turned toward the person's left (+y)


def test_offsets_shift_the_person_on_a_flat_bed():
    *_, f0 = supine_frames()
    *_, f1 = supine_frames(offset_x=0.1, offset_y=-0.05)
    for name in ("head", "knee_left", "upper_arm_right"):
        np.testing.assert_allclose(f1[name][:3, 3] - f0[name][:3, 3], [0.1, -0.05, 0], atol=1e-6)


ARM_GEOMS = ("upper_arm", "forearm", "hand")


def allowed_sink(name):
    """The arms press into the soft mattress by SUPINE_ARM_SINK, the head by HEAD_SINK;
    nothing else may sink."""
    if name == "person/head":
        return HEAD_SINK
    return SUPINE_ARM_SINK if any(g in name for g in ARM_GEOMS) else 0.0


def penetrations(model, data, support):
    """name -> deepest penetration [m] of each person geom into the bed valley, less the
    sink allowed for that geom."""
    out = {}
    for name, (a, b, r) in capsules_world(model, data).items():
        depth = max(r - min(n @ (a - p), n @ (b - p)) for p, n in bed_planes(support))
        out[name] = depth - allowed_sink(name)
    for name, corners in box_corners_world(model, data).items():
        out[name] = max(float((-(corners - p) @ n).max()) for p, n in bed_planes(support)) - (
            allowed_sink(name)
        )
    return out


@pytest.mark.parametrize(
    "offset_x, neck", [(0.0, 0.0), (0.05, 0.0), (-0.05, 0.0), (0.0, math.radians(60))]
)
def test_raised_head_rest_lifts_the_head_and_nothing_sinks_into_the_bed(offset_x, neck):
    raised = SimpleNamespace(**{**vars(FLAT_BED), "head_rest": math.radians(60.0)})
    model, data, f60 = supine_frames(raised, offset_x=offset_x, neck_rotation=neck)
    *_, f0 = supine_frames()
    assert f60["head"][2, 3] > f0["head"][2, 3] + 0.3
    pen = penetrations(model, data, raised)
    worst = max(pen, key=pen.get)
    assert pen[worst] < 0.01, (worst, pen[worst])


def test_chest_rests_on_the_raised_head_rest():
    raised = SimpleNamespace(**{**vars(FLAT_BED), "head_rest": math.radians(60.0)})
    model, data, _ = supine_frames(raised)
    _, (p, n) = bed_planes(raised)
    a, b, r = capsules_world(model, data)["person/chest"]
    gap = min(n @ (a - p), n @ (b - p)) - r
    assert abs(gap) < 0.02
    # and the pelvis still lies on the flat section
    (pf, nf), _ = bed_planes(raised)
    a, b, r = capsules_world(model, data)["person/pelvis"]
    assert abs(min(nf @ (a - pf), nf @ (b - pf)) - r) < 0.02


def test_flat_bed_person_touches_the_mattress_without_sinking():
    model, data, _ = supine_frames()
    pen = penetrations(model, data, FLAT_BED)
    assert max(pen.values()) < 0.005
    for name in ("person/pelvis", "person/chest", "person/head", "person/thigh_left"):
        assert pen[name] > -0.01, name  # resting, not floating


# --- seated in a wheelchair ---------------------------------------------------


def test_seated_posture():
    q = posture_seated_in_wheelchair(default_profile(), WHEELCHAIR)
    assert set(q) == {"person/" + n for n in JOINT_NAMES}
    model, data = posed(q)
    f = frame_world_poses(model, data)
    head = f["head"][:3, 3]
    assert 0.65 < head[2] - WHEELCHAIR.seat_z < 0.95
    assert f["head"][:3, 0] @ np.array([0.955, 0, -0.296]) > 0.99  # looks down ~17 deg
    for side in ("left", "right"):
        a, b, r = capsules_world(model, data)[f"person/forearm_{side}"]
        lowest = min(a[2], b[2]) - r
        assert WHEELCHAIR.table_z - 1e-3 <= lowest <= WHEELCHAIR.table_z + 0.02, side
        knee, hip = f[f"knee_{side}"][:3, 3], f[f"thigh_{side}"][:3, 3]
        assert knee[0] > hip[0] + 0.3, side
        ankle = f[f"foot_{side}"][:3, 3]
        assert ankle[2] < knee[2] - 0.35, side  # shins hang down
        assert box_corners_world(model, data)[f"person/foot_{side}"][:, 2].min() >= 0.0
    # the back is against the backrest, not through it
    for name, (a, b, r) in capsules_world(model, data).items():
        if name in ("person/pelvis", "person/abdomen", "person/chest", "person/shoulders"):
            assert min(a[0], b[0]) - r >= WHEELCHAIR.seat_back_x - 1e-6, name


def test_seated_yaw_turns_the_person():
    q = posture_seated_in_wheelchair(default_profile(), WHEELCHAIR, yaw=math.radians(30))
    model, data = posed(q)
    f = frame_world_poses(model, data)
    fwd = f["knee_left"][:3, 3] - f["thigh_left"][:3, 3]
    assert math.atan2(fwd[1], fwd[0]) == pytest.approx(math.radians(30), abs=0.05)


def test_support_without_needed_attribute_is_rejected():
    with pytest.raises(InvalidInputError, match="head_rest"):
        posture_supine_on_bed(
            default_profile(), SimpleNamespace(hinge_x=0.7, hinge_z=0.5, surface_z=0.5)
        )


# --- person files ---------------------------------------------------------------


def test_builtin_people_load():
    male = load_person("male_50th")
    assert male.body == default_body("male") and male.sex == "male"
    female = load_person("female_50th")
    assert female.body == default_body("female")
    assert set(human.builtin_people()) >= {"male_50th", "female_50th"}


def test_person_file_with_segments_and_rom(tmp_path):
    path = tmp_path / "henry.yaml"
    path.write_text(
        "name: henry\nsex: male\nstature_m: 1.9\nmass_kg: 80\n"
        "segments: {upper_arm_length: 0.32}\n"
        "range_of_motion_deg: {elbow_left: [5, 120], neck_rotation: [-30, 30]}\n"
    )
    person = load_person(path)
    assert person.name == "henry"
    assert person.body.upper_arm_length == pytest.approx(0.32)
    assert person.body.thigh_length == pytest.approx(0.427 * 1.9 / 1.755)
    model, _ = build(person)
    np.testing.assert_allclose(
        model.joint("person/elbow_left").range, np.radians([5, 120]), atol=1e-9
    )
    np.testing.assert_allclose(
        model.joint("person/elbow_right").range, np.radians([0, 150]), atol=1e-9
    )
    np.testing.assert_allclose(model.joint("person/neck_rotation").range, np.radians([-30, 30]))
    # the postures respect the narrower limits
    q = posture_supine_on_bed(person, FLAT_BED)
    assert q["person/elbow_left"] >= math.radians(5) - 1e-9


@pytest.mark.parametrize(
    "text, match",
    [
        ("name: x\nsex: male\nstature_m: -1.7\nmass_kg: 80\n", r"bad\.yaml.*stature_m.*-1\.7"),
        ("name: x\nsex: robot\nstature_m: 1.7\nmass_kg: 80\n", r"bad\.yaml.*sex.*robot.*female"),
        ("name: x\nsex: male\nstature_m: 1.7\nmass_kg: 80\nsegments: {arm: 0.3}\n",
         r"bad\.yaml.*segment.*arm.*upper_arm_length"),
        ("name: x\nsex: male\nstature_m: 1.7\nmass_kg: 80\nsegments: {shin_length: 0}\n",
         r"bad\.yaml.*segments\.shin_length.*0"),
        ("name: x\nsex: male\nstature_m: 1.7\nmass_kg: 80\n"
         "range_of_motion_deg: {elbow_left: [90, 10]}\n", r"bad\.yaml.*elbow_left"),
        ("name: x\nsex: male\nstature_m: 1.7\nmass_kg: 80\n"
         "range_of_motion_deg: {wrist: [0, 10]}\n", r"bad\.yaml.*wrist.*elbow_left"),
        ("name: x\nsex: male\nstature_m: 1.7\nweight: 80\n", r"bad\.yaml.*weight.*mass_kg"),
        ("name: x\nsex: male\nstature_m: 1.7\n", r"bad\.yaml.*mass_kg"),
    ],
)  # fmt: skip
def test_bad_person_file_names_file_field_and_value(tmp_path, text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=match):
        load_person(path)


def test_unreadable_person_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(ModelFileError, match="broken.yaml"):
        load_person(path)
    with pytest.raises(UnknownNameError, match="male_50th"):
        load_person("nobody_99th")


def test_reclined_backrest_and_rotated_chair():
    chair = SimpleNamespace(
        **{**vars(WHEELCHAIR), "backrest_recline": math.radians(15), "yaw": math.radians(90)}
    )
    model, data = posed(posture_seated_in_wheelchair(default_profile(), chair))
    f = frame_world_poses(model, data)
    fwd = f["knee_left"][:3, 3] - f["thigh_left"][:3, 3]
    assert fwd[1] > 0.4 and abs(fwd[2]) < 1e-6  # faces world +y, thighs horizontal
    # the chest's back touches the reclined backrest plane (rotated with the chair)
    n = np.array([0.0, math.cos(chair.backrest_recline), math.sin(chair.backrest_recline)])
    # (seat_back_x, seat_y) is the world point mid seat-back line; chair x is world +y
    p = np.array([chair.seat_back_x, chair.seat_y, chair.seat_z])
    a, b, r = capsules_world(model, data)["person/chest"]
    assert abs(min(n @ (a - p), n @ (b - p)) - r) < 0.02


def test_bed_centre_line_and_prefix():
    bed = SimpleNamespace(**{**vars(FLAT_BED), "hinge_y": 0.3})
    q = posture_supine_on_bed(default_profile(), bed, prefix="p2/")
    assert q["p2/root_y"] == pytest.approx(0.3)
    spec = mujoco.MjSpec()
    add_person(spec, spec.worldbody, default_profile(), inflate=False, prefix="p2/")
    model = spec.compile()
    data = mujoco.MjData(model)
    apply_posture(model, data, q)
    mujoco.mj_kinematics(model, data)
    head = frame_world_poses(model, data, prefix="p2/")["head"][:3, 3]
    np.testing.assert_allclose(head[:2], [0.345, 0.3], atol=1e-6)
    with pytest.raises(UnknownNameError, match="p2/lumbar"):
        apply_posture(model, data, {"person/lumbar": 0.1})


# --- calibration against the original mesh person ---------------------------------


@pytest.fixture(scope="module")
def clearances():
    return calibration.goal_clearances()


def test_every_chapter2_goal_has_a_clearance(clearances):
    counts = {t: sum(c.task == t for c in clearances) for t in calibration.CHAPTER2_TASKS}
    assert counts["cleaning_legs"] == 8 and counts["shaving"] == 8
    assert all(n > 0 for n in counts.values()), counts


def test_every_chapter2_goal_lies_as_far_from_the_skin_as_in_the_original(clearances):
    worst = max(clearances, key=lambda c: abs(c.error))
    assert abs(worst.error) < 0.015, worst


def test_goals_lie_outside_the_inflated_person(clearances):
    # the robot's arm links are kept out of the x1.3 person; a goal inside it would
    # leave no room for the gripper's approach
    worst = min(clearances, key=lambda c: c.inflated)
    assert worst.inflated > 0.005, worst
    assert all(c.nearest_exact > 0.03 for c in clearances)


def test_the_pre_calibration_person_misses_the_thigh_goals():
    # the table's "before" column: the thigh goals 2.1 cm from the skin, not 5.0
    before = body_with_overrides(default_body(), **calibration.PRE_CALIBRATION)
    cs = calibration.goal_clearances(("cleaning_legs",), PersonProfile("b", "male", before))
    thigh = [c for c in cs if c.frame.startswith("thigh")]
    assert [round(c.exact, 3) for c in thigh] == [0.021, 0.021]
    assert all(c.error < -0.02 for c in thigh)


def test_original_thigh_goal_distance_by_hand():
    # (0.24, 0.20) in quad_link, 0.131 from the hip-knee line (0.41218, 0.11044),
    # less the 0.081 radius
    (cap,) = calibration.ORIGINAL_CAPSULES["thigh_left"]
    u = np.array([0.41218, 0.11044]) / np.hypot(0.41218, 0.11044)
    perp = abs(0.24 * u[1] - 0.20 * u[0])
    assert cap.signed_distance(np.array([0.24, 0.20, 0.0])) == pytest.approx(perp - 0.081)
    assert cap.signed_distance(np.zeros(3)) == pytest.approx(-0.081)


def test_other_people_scale_from_the_calibrated_reference():
    ref, female = default_body("male"), default_body("female")
    assert female.chest_radius == pytest.approx(ref.chest_radius * 245 / 253)
    assert female.head_radius == pytest.approx(ref.head_radius * 147 / 154)
    k = 1.626 / 1.755
    g = math.sqrt((62.5 / ref.mass) / k)
    assert female.thigh_radius == pytest.approx(ref.thigh_radius * g)
    tall = scaled_body(1.9)
    assert tall.upper_arm_radius == pytest.approx(ref.upper_arm_radius * math.sqrt(1.9 / 1.755))
    assert load_person("male_50th").body == ref


def _same_but_last_digit(doc: str, now: str) -> list[tuple[str, str]]:
    """The tokens of ``doc`` and ``now`` that differ, numbers allowed one unit of their
    last printed digit (a value on a rounding edge moved between two fresh installs of
    the dependencies: +0.2 cm one day, +0.1 the next)."""
    import re

    a, b = re.split(r"(\s+|\|)", doc), re.split(r"(\s+|\|)", now)
    if len(a) != len(b):
        return [(doc[:80], now[:80])]
    out = []
    for x, y in zip(a, b, strict=True):
        if x == y:
            continue
        try:
            fx, fy = float(x), float(y)
        except ValueError:
            out.append((x, y))
            continue
        digits = len(x.split(".")[1]) if "." in x else 0
        if abs(fx - fy) > 10.0 ** -digits + 1e-9:
            out.append((x, y))
    return out


def test_calibration_doc_is_up_to_date():
    doc = Path(__file__).resolve().parents[2] / "docs" / "person_calibration.md"
    diff = _same_but_last_digit(doc.read_text(), calibration.calibration_report())
    assert not diff, f"run .venv/bin/python scripts/person_calibration.py: {diff[:5]}"


def test_the_calibration_doc_check_can_fail():
    assert _same_but_last_digit("| +8.4 | +0.1 |", "| +8.4 | +0.2 |") == []
    assert _same_but_last_digit("| +8.4 | +0.1 |", "| +8.4 | +0.3 |") == [("+0.1", "+0.3")]
    assert _same_but_last_digit("| head |", "| knee |") == [("head", "knee")]
