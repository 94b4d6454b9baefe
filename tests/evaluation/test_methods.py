"""The Chapter 2 baselines: IK solver, capability map with and without collisions."""

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError
from taskcentric.evaluation.capability_map import CapabilityMap
from taskcentric.evaluation.methods import METHODS, select
from taskcentric.kinematics.solvers import make_solver
from taskcentric.models.robot import ArmKinematics, load_robot
from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task
from taskcentric.toc.scoring import TocScorer

GOOD_WIPE = {"base_x": 0.882, "base_y": -0.887, "base_theta": 0.0, "torso": 0.273,
             "bed/height": 0.004, "bed/head_rest": 1.001}


@pytest.fixture(scope="module")
def cmap():
    kin = ArmKinematics(load_robot("pr2"), "left")
    return CapabilityMap.build(kin, make_solver("pr2_analytic", kin, 0.1), resolution=0.15,
                               n_orientations=16)


def test_ik_baseline_stops_at_the_first_full_reach():
    r = select("ik", "wiping_mouth", "bed", budget="quick", seed=0)
    assert r["method"] == "ik" and r["n_configs"] == 1 and r["reachability"] == 1.0
    assert r["score"] == pytest.approx(1.0)  # reach only: no manipulability term
    assert any("ftarget" in run["stop"] for run in r["runs"])
    toc = select("toc", "wiping_mouth", "bed", budget="quick", seed=0, max_configs=1)
    assert r["evaluations"] < toc["evaluations"]


def test_capability_objectives(cmap):
    scene = Scene("bed")
    task = load_task("wiping_mouth")
    plain = TocScorer(scene, task, objective="capability_map", capability_map=cmap)
    coll = TocScorer(scene, task, objective="capability_map_collision", capability_map=cmap)
    a, b = plain.score_set([GOOD_WIPE]), coll.score_set([GOOD_WIPE])
    assert 0 < b.score <= a.score <= 1.0  # collisions can only remove capability
    far = plain.score_set([{**GOOD_WIPE, "base_x": 3.0, "base_y": 1.7}])
    assert far.score < 0  # same distance heuristic as TOC
    with pytest.raises(InvalidInputError, match="capability map"):
        TocScorer(scene, task, objective="capability_map")
    with pytest.raises(InvalidInputError, match="capability_map_collision"):
        TocScorer(scene, task, objective="cmap")


@pytest.mark.parametrize("method", ["capability_map", "capability_map_collision"])
def test_capability_baselines_choose_one_configuration(cmap, method):
    r = select(method, "wiping_mouth", "bed", budget="quick", seed=0, capability_map=cmap)
    assert r["method"] == method and r["n_configs"] == 1 and 0 < r["score"] <= 1.0
    assert np.isfinite(r["configs"][0]["base"]["x"])


def test_unknown_method():
    assert METHODS == ("toc", "ik", "capability_map", "capability_map_collision", "toc_robust")
    with pytest.raises(InvalidInputError, match="capability_map_collision"):
        select("random", "wiping_mouth", "bed")
    with pytest.raises(InvalidInputError, match="capability map"):
        select("capability_map", "wiping_mouth", "bed")
