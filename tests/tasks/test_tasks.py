"""The task library: files load, goals convert into our frames, land where the original put them."""

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models.scene import Scene
from taskcentric.tasks import list_tasks, load_task
from taskcentric.tasks.spec import SUPINE_AXES

EXPECTED_COUNTS = {
    "wiping_mouth": 3,
    "feeding": 3,
    "shaving": 8,
    "wiping_forehead": 1,
    "scratching_upper_arm_left": 2,
    "scratching_upper_arm_right": 2,
    "scratching_knee_left": 4,
    "scratching_knee_right": 4,
    "cleaning_arms": 6,
    "cleaning_legs": 8,
    "adjusting_blanket": 4,
    "arm_hygiene": 6,
    "bathing_legs": 8,
}

# World goal positions for the flat bed at its lowest height, read from the
# original model by forward kinematics (original_system.md §1.2). (x, y, z) [m].
ORIGINAL_WORLD = {
    "wiping_mouth": [(0.41, 0.0, 0.795), (0.41, 0.03, 0.795), (0.41, -0.03, 0.795)],
    "feeding": [(0.41, 0.0, 0.775), (0.41, 0.0, 0.875), (0.41, 0.0, 0.975)],
    "wiping_forehead": [(0.265, 0.0, 0.795)],
    "scratching_upper_arm_left": [(0.628, 0.225, 0.736), (0.747, 0.225, 0.718)],
    "scratching_upper_arm_right": [(0.628, -0.225, 0.736), (0.747, -0.225, 0.718)],
    "scratching_knee_left": [
        (1.465, 0.086, 0.76),
        (1.505, 0.086, 0.76),
        (1.485, 0.116, 0.76),
        (1.485, 0.056, 0.76),
    ],
}


def test_every_task_loads_with_its_goal_count():
    assert set(list_tasks()) == set(EXPECTED_COUNTS)
    for name, n in EXPECTED_COUNTS.items():
        t = load_task(name)
        assert t.n_goals == n
        assert np.isclose(sum(t.weights), 1.0)
        for g in t.goals:
            assert np.isclose(np.linalg.norm(g.quaternion_xyzw), 1.0)


def test_feeding_constrains_the_head_rest():
    lo, hi = load_task("feeding").constraints["bed/head_rest"]["bounds"]
    assert lo == pytest.approx(np.radians(55)) and hi == pytest.approx(np.radians(75))


@pytest.fixture(scope="module")
def flat_bed():
    scene = Scene("bed", variant="exact")
    scene.configure(
        {
            "bed/height": 0.0,
            "bed/head_rest": 0.0,
            "person/offset_x": 0.0,
            "person/offset_y": 0.0,
            "base_x": 3.0,
            "base_y": 1.5,
        }
    )
    return scene


@pytest.mark.parametrize("task", sorted(ORIGINAL_WORLD))
def test_goals_land_where_the_original_put_them(flat_bed, task):
    G = flat_bed.goals_world(load_task(task))
    expected = np.array(ORIGINAL_WORLD[task])
    err = np.linalg.norm(G[:, :3, 3] - expected, axis=1)
    assert err.max() < 0.03, f"{task}: {np.round(err, 3)}"


def test_limb_goals_of_cleaning_tasks(flat_bed):
    G = flat_bed.goals_world(load_task("cleaning_arms"))[:, :3, 3]
    # forearm goals at (1.10, +-0.225, 0.68)
    assert np.linalg.norm(G[4] - (1.10, 0.225, 0.68)) < 0.03
    assert np.linalg.norm(G[5] - (1.10, -0.225, 0.68)) < 0.03
    L = flat_bed.goals_world(load_task("cleaning_legs"))[:, :3, 3]
    assert np.linalg.norm(L[0] - (1.338, 0.086, 0.75)) < 0.03  # thigh
    assert np.linalg.norm(L[1] - (1.338, -0.086, 0.75)) < 0.03
    # knee and shin points x = 1.515 / 1.652 / 1.822 "at z = 0.70-0.76": within 3 cm of that
    np.testing.assert_allclose(L[2:5, 0], [1.515, 1.652, 1.822], atol=0.03)
    np.testing.assert_allclose(L[5:8, 0], [1.515, 1.652, 1.822], atol=0.03)
    assert np.all((L[2:, 2] > 0.70 - 0.03) & (L[2:, 2] < 0.76 + 0.03))


def test_every_approach_points_down_onto_the_body(flat_bed):
    for name in list_tasks():
        if name == "shaving":
            continue  # recorded poses point into the face, partly sideways
        G = flat_bed.goals_world(load_task(name))
        approach = G[:, :3, 0]
        assert np.all(approach[:, 2] < -0.85), name  # within ~30 deg of straight down


def test_shaving_goals_point_into_the_face(flat_bed):
    G = flat_bed.goals_world(load_task("shaving"))
    head = flat_bed.world_T_frame("head")[:3, 3]
    to_head = head - G[:, :3, 3]
    to_head /= np.linalg.norm(to_head, axis=1, keepdims=True)
    assert np.all(np.einsum("ij,ij->i", G[:, :3, 0], to_head) > 0.5)
    d = np.linalg.norm(G[:, :3, 3] - head, axis=1)
    assert np.all((d > 0.05) & (d < 0.2))


def test_model_frames_follow_the_documented_axes(flat_bed):
    for frame, A in SUPINE_AXES.items():
        R = flat_bed.world_T_frame(frame)[:3, :3]
        cosines = np.einsum("ij,ij->j", R, A)
        assert np.all(cosines > np.cos(np.radians(25))), (frame, np.round(cosines, 2))


def test_user_task_file_errors(tmp_path):
    with pytest.raises(UnknownNameError, match="wiping_mouth"):
        load_task("wiping_nose")
    with pytest.raises(ModelFileError, match="no such task file"):
        load_task(str(tmp_path / "missing.yaml"))
    cases = {
        "frame": ("goals:\n- {frame: elbow, position: [0, 0, 0]}\n", r"goals\[0\]\.frame.*head"),
        "pos": ("goals:\n- {frame: head, position: [0, 0]}\n", r"goals\[0\]\.position.*3 numbers"),
        "quat": (
            "goals:\n- {frame: head, position: [0, 0, 0], quaternion_xyzw: [0, 0, 0, 0]}\n",
            "non-zero norm",
        ),
        "arm": ("arm: middle\ngoals:\n- {frame: head, position: [0, 0, 0]}\n", "left, right"),
        "conv": (
            "goals:\n- {frame: head, position: [0, 0, 0], convention: mine}\n",
            "original_journal",
        ),
        "bounds": (
            "goals:\n- {frame: head, position: [0, 0, 0]}\nconstraints:\n"
            "  bed/head_rest: {bounds_deg: [70, 20]}\n",
            "lo <= hi",
        ),
    }
    for key, (body, pattern) in cases.items():
        p = tmp_path / f"{key}.yaml"
        p.write_text("name: t\n" + body)
        with pytest.raises(InvalidInputError, match=pattern) as ei:
            load_task(str(p))
        assert str(p) in str(ei.value)


def test_user_task_file_round_trip(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text(
        "name: mine\narm: right\ngoals:\n"
        "- {frame: knee_left, position: [0, 0.15, 0], quaternion_xyzw: [0.5, -0.5, -0.5, 0.5]}\n"
        "- {frame: head, position: [0.15, 0, 0], quaternion_xyzw: [0, 0, 1, 0]}\n"
        "weights: [3, 1]\n"
    )
    t = load_task(str(p))
    assert t.arm == "right" and t.weights == (0.75, 0.25)


@pytest.mark.parametrize("person", ["male_50th", "henry"])
@pytest.mark.parametrize("name", ["bathing_legs", "adjusting_blanket"])
def test_mannequin_foot_goals_lie_above_the_foot(name, person):
    # the original's mannequin had no feet (one box over both legs); read as they are,
    # its foot goals would lie inside our upright feet
    import mujoco

    flat_bed = Scene("bed", person, variant="exact")
    flat_bed.configure({"bed/height": 0.0, "bed/head_rest": 0.0, "base_x": 3.0})
    m, d = flat_bed.model, flat_bed.data
    task = load_task(name)
    G = flat_bed.goals_world(task)
    for side in ("left", "right"):
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"person/foot_{side}")
        R = d.geom_xmat[gid].reshape(3, 3)
        top = d.geom_xpos[gid][2] + np.abs(R[2]) @ m.geom_size[gid]  # the box's highest point
        for g, T in zip(task.goals, G):
            if g.frame == f"foot_{side}":
                clearance = T[2, 3] - top
                assert 0.035 < clearance < 0.08, (name, person, side, clearance)
