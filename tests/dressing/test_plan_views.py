"""Pictures of a plan's subtasks: the hand-made plan, the scene, three views per subtask."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from taskcentric.dressing import plan_views as pv  # noqa: E402
from taskcentric.dressing.participant import load_participant  # noqa: E402
from taskcentric.errors import InvalidInputError  # noqa: E402


@pytest.fixture(scope="module")
def participant():
    return load_participant("male_50th")


@pytest.fixture(scope="module")
def plan(participant):
    return pv.example_plan(participant)


def _gl_ok() -> str | None:
    import mujoco

    try:
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody>"
                                           "</mujoco>")
        r = mujoco.Renderer(m, 16, 16)
        r.close()
    except Exception as e:  # noqa: BLE001
        return f"no offscreen OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {e}"
    return None


def test_example_plan_reaches_every_waypoint(plan):
    from taskcentric.models.robot import ArmKinematics, load_robot

    kin = ArmKinematics(load_robot("pr2"), "right")
    assert plan["format"] == "taskcentric-dressing-plan/1"
    assert [(s["arm"], s["subtask"]) for s in plan["subtasks"]] == [
        ("right", "forearm"), ("right", "upper_arm")]
    for s in plan["subtasks"]:
        n = len(s["waypoints"])
        assert n >= 3 and s["feasible"] and s["reach"] == 1.0
        assert len(s["joint_path"]) == n and all(len(q) == 7 for q in s["joint_path"])
        # gripper_waypoints are the FK of the joint path, in the person frame ...
        b = s["base"]
        c, si = np.cos(b["theta"]), np.sin(b["theta"])
        fk = kin.fk(s["torso"], np.array(s["joint_path"]))[:, :3, 3] + [0.0, 0.0, 0.051]
        fk = fk @ np.array([[c, si, 0], [-si, c, 0], [0, 0, 1]]) + [b["x"], b["y"], 0.0]
        g = np.array([w["position"] for w in s["gripper_waypoints"]])
        np.testing.assert_allclose(fk, g, atol=1e-6)
        # ... and hold the tool: the gripper frame within 6 cm of the tool point
        t = np.array([w["position"] for w in s["waypoints"]])
        assert np.linalg.norm(g - t, axis=1).max() < 0.06
        steps = np.abs(np.diff(np.array(s["joint_path"]), axis=0)).max()
        assert steps < np.radians(40.0)


def test_other_arm_rests_or_keeps_its_last_pose(plan):
    assert pv.other_arm_angles(plan, 0) == pv.REST_POSE_DEG
    assert pv.other_arm_angles(plan, 0, {"left": (90, 15, 0, 80)}) == (90.0, 15.0, 0.0, 80.0)
    two = {"subtasks": [dict(plan["subtasks"][0]),
                        dict(plan["subtasks"][0], arm="left")]}
    assert pv.other_arm_angles(two, 1) == (90.0, 60.0, 0.0, 20.0)


def test_rest_pose_is_free_of_the_body():
    from taskcentric.dressing.body import arm_self_collision
    from taskcentric.dressing.participant import builtin_participants

    for name in builtin_participants():
        p = load_participant(name)
        for side in ("left", "right"):
            assert arm_self_collision(p, p.pose(side, pv.REST_POSE_DEG)) == [], (name, side)


def test_scene_places_robot_at_the_plan_base(plan, participant):
    import mujoco

    model, data, pts = pv.build_subtask_scene(plan, participant, 0, width=64, height=48)
    sub = plan["subtasks"][0]
    fp = data.xpos[model.body("robot/base_footprint").id]
    np.testing.assert_allclose(fp[:2], [sub["base"]["x"], sub["base"]["y"]], atol=1e-9)
    site = data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "robot/tool_right")]
    np.testing.assert_allclose(site, sub["gripper_waypoints"][0]["position"], atol=1e-6)
    assert pts.shape[1] == 3 and len(pts) > 20


def test_bad_subtask_is_invalid_input(plan, participant, tmp_path):
    bad = {"subtasks": [dict(plan["subtasks"][0], arm="middle")]}
    with pytest.raises(InvalidInputError):
        pv.render_plan_views(bad, participant, tmp_path)
    bad = {"subtasks": [dict(plan["subtasks"][0], base={"x": 1.0})]}
    with pytest.raises(InvalidInputError):
        pv.render_plan_views(bad, participant, tmp_path)


def test_render_plan_views_writes_three_views_per_subtask(plan, participant, tmp_path):
    reason = _gl_ok()
    if reason:
        pytest.skip(reason)
    import matplotlib.image as mpimg

    out = pv.render_plan_views(plan, participant, tmp_path, width=160, height=120)  # rest:
    # the planner's rest pose (a few seconds)
    assert list(out) == ["subtask1", "subtask2"]
    for i, names in enumerate(out.values()):
        assert len(names) == 4
        views = names[:3]
        assert [n.rsplit("_", 1)[1] for n in views] == ["front.png", "side.png", "top.png"]
        assert all(n.startswith(f"subtask{i + 1}_right_") for n in names)
        for n in views:
            img = mpimg.imread(tmp_path / n)
            assert img.shape[:2] == (120, 160)
            # a light picture with something in it: mostly bright, not one colour
            assert img[..., :3].mean() > 0.6
            assert img[..., :3].std() > 0.05
        assert (tmp_path / names[3]).is_file()


def test_left_arm_subtask_renders(participant, tmp_path):
    reason = _gl_ok()
    if reason:
        pytest.skip(reason)
    plan = pv.example_plan(participant, (("left", "forearm", (90.0, 60.0, 0.0, 20.0)),))
    assert plan["subtasks"][0]["base"]["y"] > 0  # mirrored to the person's left
    out = pv.render_plan_views(plan, participant, tmp_path, width=96, height=72,
                               combined=False, rest={"right": pv.REST_POSE_DEG})
    assert out == {"subtask1": [f"subtask1_left_forearm_{v}.png" for v in pv.VIEWS]}
