"""The composed scene: variants, parameter map, collision modes."""

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError, UnknownNameError
from taskcentric.models.scene import Scene
from taskcentric.spatial import invert_transform, make_transform
from taskcentric.tasks import load_task


@pytest.fixture(scope="module")
def exact():
    return Scene("bed", variant="exact")


@pytest.fixture(scope="module")
def inflated():
    return Scene("bed", variant="optimization")


def _geom_size(scene, name):
    return scene.model.geom_size[scene.model.geom(name).id].copy()


def test_variants_differ_by_the_safety_margins(exact, inflated):
    head_exact = _geom_size(exact, "person/head")[0]
    head_opt = _geom_size(inflated, "person/head")[0]
    assert head_opt == pytest.approx(1.3 * head_exact)
    bed = [
        exact.geom_names[i]
        for i in range(exact.model.ngeom)
        if exact.geom_names[i].startswith("bed/") and exact.model.geom_type[i] == 6
    ]
    name = bed[0]
    np.testing.assert_allclose(_geom_size(inflated, name), _geom_size(exact, name) + 0.03)
    # the robot's arms are not inflated; its base grows horizontally by 1 sigma of the
    # room's base error (1 cm, 5 deg on a 0.334 m half width: 3.1 cm)
    np.testing.assert_allclose(_geom_size(inflated, "robot/left_forearm"),
                               _geom_size(exact, "robot/left_forearm"))
    grow = _geom_size(inflated, "robot/base") - _geom_size(exact, "robot/base")
    expected = np.hypot(0.01, 0.334 * np.radians(5))
    np.testing.assert_allclose(grow, [expected, expected, 0.0], atol=1e-3)
    assert Scene("bed", variant="optimization", base_margin_m=0.0).base_margin_m == 0.0


def test_parameter_map(exact):
    p = exact.parameters
    assert p["base_x"].role == "controllable" and p["base_x"].bounds == (0.3, 3.0)
    assert p["torso"].bounds == (0.0115, 0.3)  # room bound clipped to the soft limit
    assert p["bed/head_rest"].role == "controllable"
    assert p["bed/head_rest"].bounds[1] == pytest.approx(np.radians(75))
    assert p["person/offset_y"].role == "uncontrollable" and p["person/offset_y"].sigma == 0.05
    assert p["person/neck_rotation"].role == "free"
    with pytest.raises(UnknownNameError, match="bed/head_rest"):
        exact.configure({"bed/headrest": 0.3})
    with pytest.raises(InvalidInputError, match="variant"):
        Scene("bed", variant="fast")


def test_wheelchair_has_free_neck_rotation():
    s = Scene("wheelchair", variant="exact")
    vals = s.parameters["person/neck_rotation"].values
    np.testing.assert_allclose(vals, np.radians([-45, 0, 45]))
    yaws = []
    for deg in (45, 0, -45):
        s.configure({"person/neck_rotation": np.radians(deg)})
        x = s.world_T_frame("head")[:3, 0]  # gaze direction
        yaws.append(np.degrees(np.arctan2(x[1], x[0])))
    # the face turns left, then right, by about the neck rotation (the neck axis is
    # not quite vertical, so the gaze's heading turns by a little more or less)
    assert yaws[0] > yaws[1] + 35 and yaws[2] < yaws[1] - 35


def test_goals_follow_the_head_rest(exact):
    task = load_task("wiping_mouth")
    exact.configure({"bed/head_rest": 0.0, "bed/height": 0.0})
    flat = exact.goals_world(task)[:, 2, 3].mean()
    exact.configure({"bed/head_rest": np.radians(60)})
    raised = exact.goals_world(task)[:, 2, 3].mean()
    exact.configure({"bed/head_rest": np.radians(60), "bed/height": 0.2})
    higher = exact.goals_world(task)[:, 2, 3].mean()
    assert raised > flat + 0.15
    assert higher == pytest.approx(raised + 0.2, abs=1e-6)


def _ik_to_world(scene, T_world):
    from taskcentric.reach import ReachEvaluator

    ev = ReachEvaluator(scene, "left", check_collisions=False)
    base_T = invert_transform(scene.world_T_base()) @ T_world
    return ev.solver.solve(base_T[None], scene.values["torso"]).q


def test_arm_collision_is_detected_and_only_arm_pairs_count(exact):
    exact.configure(
        {
            "base_x": 0.9,
            "base_y": -0.85,
            "base_theta": np.pi / 2,
            "torso": 0.2,
            "bed/head_rest": 0.0,
            "bed/height": 0.0,
        }
    )
    assert not exact.robot_in_collision()
    chest = exact.world_T_frame("chest")[:3, 3]
    down = np.array([[0, 1, 0], [0, 0, -1], [-1, 0, 0]], float)  # tool x pointing down
    inside = make_transform(chest + [0, -0.1, -0.03], down)  # into the chest
    above = make_transform(chest + [0, -0.25, 0.2], down)  # beside and above the body
    q_in = _ik_to_world(exact, inside)
    q_up = _ik_to_world(exact, above)
    assert len(q_in) and len(q_up)
    assert exact.arm_collides(q_in).all()
    assert not exact.arm_collides(q_up).any()
    # the person's arms press into the mattress: that contact is never reported
    exact.arm_collides(q_up[:1])
    assert all(
        a.startswith("robot/left_") or b.startswith("robot/left_") for a, b, _ in exact.contacts()
    )


def test_base_on_the_bed_collides(exact):
    exact.configure({"base_x": 1.0, "base_y": 0.0, "base_theta": 0.0})
    assert exact.robot_in_collision()
    exact.configure({"base_x": 1.0, "base_y": -1.2, "base_theta": 0.0})
    assert not exact.robot_in_collision()
    # bed half width 0.4915, base half width 0.334: touching below |y| = 0.8255
    exact.configure({"base_x": 1.0, "base_y": -0.80, "base_theta": 0.0})
    assert exact.robot_in_collision()
    exact.configure({"base_x": 1.0, "base_y": -0.85, "base_theta": 0.0})
    assert not exact.robot_in_collision()


def test_wall_blocks_a_base_behind_the_bed(exact):
    # behind the headboard, 0.2 m from the wall face: the 0.334 m half-width base hits it
    exact.configure({"base_x": 0.11, "base_y": 1.2, "base_theta": 0.0})
    hit = exact.robot_in_collision()
    names = {n for c in exact.contacts() for n in c[:2]}
    assert hit and any(n.startswith("wall/") for n in names)
    no_wall = Scene("bed_no_wall", variant="exact")
    no_wall.configure({"base_x": 0.11, "base_y": 1.2, "base_theta": 0.0})
    assert not no_wall.robot_in_collision()


def test_posed_collision_checks_equal_kinematic_ones(inflated):
    """The batched evaluator places the arm's geoms by its own forward kinematics and
    skips MuJoCo's; the verdicts must be the same, contact for contact."""
    from taskcentric.models.robot import ArmKinematics

    scene = inflated
    scene.configure({"base_x": 0.8, "base_y": -0.85, "base_theta": 0.3, "torso": 0.15,
                     "bed/head_rest": 0.6, "bed/height": 0.1})
    kin = ArmKinematics(scene.robot, "left")
    lo, hi = kin.arm.limits("soft")
    rng = np.random.default_rng(8)
    Q = rng.uniform(np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi),
                    (400, 7))
    ref = scene.arm_collides(Q)
    ids, link, local = scene.arm_geom_layout("left")
    G = scene.world_T_base()[None, None] @ kin.link_poses(scene.values["torso"], Q)[:, link] @ local
    scene.begin_arm_checks("left")
    posed = np.array([scene.arm_hits_posed(ids, g[:, :3, 3], g[:, :3, :3].reshape(-1, 9))
                      for g in G])
    assert ref.any() and (~ref).any()
    np.testing.assert_array_equal(posed, ref)


def test_end_effector_meets_the_exact_person_the_arm_the_inflated_one(exact, inflated):
    """In the optimization variant the gripper may come within the person's margin (a
    goal lies on the skin) but the rest of the arm may not."""
    values = {"base_x": 0.9, "base_y": -0.85, "base_theta": np.pi / 2, "torso": 0.2,
              "bed/head_rest": 0.0, "bed/height": 0.0}
    down = np.array([[0, 1, 0], [0, 0, -1], [-1, 0, 0]], float)  # tool x pointing down
    verdicts = {}
    for name, scene in (("exact", exact), ("inflated", inflated)):
        scene.configure(values)
        g = scene.model.geom("person/chest").id
        r, half = _geom_size(exact, "person/chest")[:2]  # exact radius; the capsule runs along y
        y = -0.1  # within the arm's reach: on the chest's rounded end
        skin = np.sqrt(r**2 - (abs(y) - half) ** 2)
        # fingertips (2 cm past the tool frame) 1.5 cm above the exact skin: inside the
        # inflated chest (+30 % of its radius, 3.7 cm), outside the exact one
        tool = scene.data.geom_xpos[g] + [0.0, y, skin + 0.035]
        q = _ik_to_world(scene, make_transform(tool, down))
        assert len(q)
        verdicts[name] = scene.arm_collides(q)
    assert not verdicts["exact"].any() and not verdicts["inflated"].any()
    # which geoms meet which: the inflated person (bit 4) only the arm links but the
    # end effector; its exact twins (bit 2) only the end effector
    m = inflated.model
    inflated.begin_arm_checks("left")
    fingers, forearm = m.geom("robot/left_fingers").id, m.geom("robot/left_forearm").id
    chest, twin = m.geom("person/chest").id, m.geom("person/chest~exact").id
    meets = lambda a, b: bool(m.geom_contype[a] & m.geom_conaffinity[b])  # noqa: E731
    assert meets(forearm, chest) and not meets(forearm, twin)
    assert meets(fingers, twin) and not meets(fingers, chest)
    assert "person/chest~exact" not in {a for a, _, _ in exact.contacts()}
    assert exact.model.ngeom < m.ngeom  # the exact variant has no twins
