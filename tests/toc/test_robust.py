"""toc_robust: TOC's score in expectation over fixed draws of the error model."""

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task
from taskcentric.toc.robust import RobustTocScorer
from taskcentric.toc.scoring import TocScorer, combine

GOOD_WIPE = {"base_x": 0.882, "base_y": -0.887, "base_theta": 0.0, "torso": 0.273,
             "bed/height": 0.004, "bed/head_rest": 1.001}


@pytest.fixture(scope="module")
def scene():
    return Scene("bed")


def test_the_score_is_the_mean_of_toc_scores_over_the_draws(scene):
    task = load_task("wiping_mouth")
    rob = RobustTocScorer(scene, task, samples=5, seed=3)
    plain = TocScorer(scene, task)
    other = {**GOOD_WIPE, "base_y": 0.887, "base_theta": np.pi}
    got = rob.score_set([GOOD_WIPE, other])
    by_hand = []
    for d in range(5):
        per = plain.score_configs([rob._perturbed(c, d, j) for j, c in enumerate([GOOD_WIPE,
                                                                                  other])])
        by_hand.append(combine(per, plain.weights).subset_scores)
    mean = {s: np.mean([max(b[s], 0.0) for b in by_hand]) for s in by_hand[0]}
    assert got.score == pytest.approx(max(mean.values()), abs=1e-12)
    assert got.used == max(mean, key=mean.get)
    # draw 0 is the error-free case, the others move the person and each base
    assert rob._perturbed(GOOD_WIPE, 0, 0) == GOOD_WIPE
    moved = rob._perturbed(GOOD_WIPE, 1, 0)
    assert moved["base_x"] != GOOD_WIPE["base_x"] and "person/offset_y" in moved
    assert rob._perturbed(GOOD_WIPE, 1, 1)["base_x"] != moved["base_x"]


def test_draws_depend_on_the_seed_only(scene):
    task = load_task("wiping_mouth")
    a = RobustTocScorer(scene, task, samples=4, seed=1)
    b = RobustTocScorer(scene, task, samples=4, seed=1)
    c = RobustTocScorer(scene, task, samples=4, seed=2)
    assert a.person_draws == b.person_draws and a.base_draws == b.base_draws
    assert a.person_draws != c.person_draws
    sig = np.std([d["person/offset_y"] for d in
                  RobustTocScorer(scene, task, samples=400, seed=0).person_draws[1:]])
    assert sig == pytest.approx(scene.parameters["person/offset_y"].sigma, rel=0.15)


def test_bad_sample_counts_and_sets(scene):
    task = load_task("wiping_mouth")
    with pytest.raises(InvalidInputError, match="robust samples"):
        RobustTocScorer(scene, task, samples=1)
    rob = RobustTocScorer(scene, task, samples=2, max_configs=1)
    with pytest.raises(InvalidInputError, match="at most 1"):
        rob.score_set([GOOD_WIPE, GOOD_WIPE])


def test_validation_keeps_the_candidate_with_the_best_held_out_expected_score(scene):
    from taskcentric.toc.robust import select_by_validation

    task = load_task("wiping_mouth")
    far = {**GOOD_WIPE, "base_x": 2.9, "base_y": 1.6}
    cands = [("far", [far]), ("good", [GOOD_WIPE]), ("good_again", [GOOD_WIPE])]
    idx, sc, scores = select_by_validation(scene, task, cands, seed=0, samples=6)
    assert idx == 1 and list(scores) == ["far", "good", "good_again"]  # ties: the earlier
    assert scores["far"] < 0 < scores["good"] == sc.score
    # held-out draws: another stream than the search's
    search = RobustTocScorer(scene, task, samples=7, seed=0)
    assert search.score_set([GOOD_WIPE]).score != pytest.approx(sc.score, abs=1e-9)
    with pytest.raises(InvalidInputError, match="candidate"):
        select_by_validation(scene, task, [], seed=0)
