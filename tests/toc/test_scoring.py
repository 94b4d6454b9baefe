"""TOC objective (Eq. 2.3-2.11), subset rule and heuristics."""

import numpy as np
import pytest

from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task
from taskcentric.toc.scoring import ConfigScore, TocScorer, beta, combine

GOOD_WIPE = {"base_x": 0.882, "base_y": -0.887, "base_theta": 0.0, "torso": 0.273,
             "bed/height": 0.004, "bed/head_rest": 1.001}


def cs(reached, manip, h=-0.5):
    r = np.array(reached, dtype=bool)
    return ConfigScore(r, np.array(manip, dtype=float), h, "ok" if r.any() else "unreached")


def test_beta_discounts_sets():
    assert beta(1) == pytest.approx(0.1)
    assert beta(2) == pytest.approx(0.095)


def test_score_is_reach_plus_weighted_manipulability():
    w = np.full(4, 0.25)
    s = combine([cs([1, 1, 0, 0], [0.4, 0.2, 0, 0])], w)
    assert s.reachability == 0.5
    assert s.manipulability == pytest.approx(0.15)
    assert s.score == pytest.approx(0.5 + 0.1 * 0.15)


def test_a_pair_is_used_only_when_it_beats_its_members():
    w = np.full(4, 0.25)
    left = cs([1, 1, 0, 0], [0.5, 0.5, 0, 0])
    right = cs([0, 0, 1, 1], [0, 0, 0.5, 0.5])
    both = combine([left, right], w)
    assert both.used == (0, 1) and both.reachability == 1.0
    assert both.score == pytest.approx(1.0 + 0.095 * 0.5)
    # a second configuration that adds nothing: the single one is reported
    same = combine([left, cs([1, 1, 0, 0], [0.5, 0.5, 0, 0])], w)
    assert same.used == (0,)
    assert same.subset_scores[(0, 1)] < same.subset_scores[(0,)]


def test_heuristic_when_nothing_is_reached():
    w = np.full(2, 0.5)
    s = combine([cs([0, 0], [0, 0], h=-0.8), cs([0, 0], [0, 0], h=-0.3)], w)
    assert s.score == -0.3 and s.reachability == 0.0


@pytest.fixture(scope="module")
def scorer():
    return TocScorer(Scene("bed"), load_task("wiping_mouth"))


def test_known_good_configuration_reaches_everything(scorer):
    s = scorer.score_set([GOOD_WIPE])
    assert s.reachability == 1.0 and 1.0 < s.score < 1.1
    assert 0.2 < s.manipulability < 1.0


def test_heuristics_order_far_below_collision_below_near(scorer):
    far = scorer.score_config({**GOOD_WIPE, "base_x": 3.0, "base_y": 1.7})
    on_bed = scorer.score_config({**GOOD_WIPE, "base_y": -0.3})
    near = scorer.score_config({**GOOD_WIPE, "base_theta": np.pi})  # arm on the far side
    assert far.status == "far" and on_bed.status == "base_collision"
    assert near.status in ("unreached", "ok")
    assert far.heuristic < on_bed.heuristic < 0
    if near.status == "unreached":
        assert on_bed.heuristic < near.heuristic < 0
    # farther is worse: the heuristic pulls the search toward the goals
    farther = scorer.score_config({**GOOD_WIPE, "base_x": 3.0, "base_y": -1.7, "base_theta": 2})
    assert scorer.score_config({**GOOD_WIPE, "base_x": 2.5, "base_y": 1.7}).heuristic > (
        farther.heuristic - 1e-9) or farther.status != "far"


def test_free_parameters_are_maximized_over():
    """Wheelchair: neck rotation -45/0/45 deg; a goal counts if any head angle reaches it."""
    from taskcentric.reach import ReachEvaluator
    from taskcentric.toc.api import optimize
    from taskcentric.toc.result import config_from_json

    scene = Scene("wheelchair")
    task = load_task("wiping_mouth")
    scorer = TocScorer(scene, task)
    assert len(scorer.free_grid) == 3
    result = optimize("wiping_mouth", "wheelchair", budget="quick", max_configs=1, seed=0,
                      scene=scene, method="toc")
    config = config_from_json(result["configs"][0])
    got = scorer.score_config(config)
    assert got.reached.any()
    ev = ReachEvaluator(scene, "left")
    per_angle = []
    for (angle,) in scorer.free_grid:
        scene.configure({**config, "person/neck_rotation": angle})
        per_angle.append(ev.evaluate_task(task))
    np.testing.assert_array_equal(got.reached, np.logical_or.reduce([r.reached for r in per_angle]))
    np.testing.assert_allclose(got.manip, np.max([r.jlwki for r in per_angle], axis=0))
    # the head angles really move the goals
    goals = []
    for angle in (-0.7, 0.7):
        scene.configure({**config, "person/neck_rotation": angle})
        goals.append(scene.goals_world(task)[:, :3, 3])
    assert np.linalg.norm(goals[0] - goals[1], axis=1).min() > 0.05


def test_batched_scoring_equals_one_at_a_time(scorer):
    configs = [GOOD_WIPE, {**GOOD_WIPE, "base_x": 0.6}, {**GOOD_WIPE, "torso": 0.05}]
    batch = scorer.score_configs(configs)
    for c, b in zip(configs, batch, strict=True):
        one = scorer.score_config(c)
        np.testing.assert_array_equal(one.reached, b.reached)
        np.testing.assert_allclose(one.manip, b.manip)


def test_both_arms_mirror_each_other():
    """The bed scene is left-right symmetric for face tasks: with the right arm the
    best configuration is the mirror image (the bed on the robot's right instead of
    its left), with the same score."""
    from taskcentric.toc.api import optimize

    left = optimize("wiping_mouth", "bed", budget="quick", max_configs=1, arm="left", seed=0,
                    method="toc")
    right = optimize("wiping_mouth", "bed", budget="quick", max_configs=1, arm="right", seed=0,
                     method="toc")
    assert left["reachability"] == right["reachability"] == 1.0
    assert right["score"] == pytest.approx(left["score"], abs=2e-3)
    def bed_on_robots_left(result):
        b = result["configs"][0]["base"]
        robot_left = np.array([-np.sin(b["theta"]), np.cos(b["theta"])])
        return float(robot_left @ np.array([0.0, -np.sign(b["y"])])) > 0.9

    assert bed_on_robots_left(left) and not bed_on_robots_left(right)
    assert right["arm"] == "right"
