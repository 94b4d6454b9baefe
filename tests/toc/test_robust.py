"""toc_robust: TOC's candidates screened, refined and chosen for success under error."""

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task
from taskcentric.toc.montecarlo import monte_carlo
from taskcentric.toc.robust import (
    SEARCH_STREAM,
    VALIDATION_STREAM,
    ErrorDraws,
    SuccessEstimator,
)
from taskcentric.toc.scoring import TocScorer

GOOD_WIPE = {"base_x": 0.882, "base_y": -0.887, "base_theta": 0.0, "torso": 0.273,
             "bed/height": 0.004, "bed/head_rest": 1.001}


@pytest.fixture(scope="module")
def exact():
    return Scene("bed", variant="exact")


def test_draws_follow_the_error_model_and_depend_on_seed_and_stream_only(exact):
    a = ErrorDraws.sample(exact, 400, seed=1, stream=SEARCH_STREAM)
    b = ErrorDraws.sample(exact, 400, seed=1, stream=SEARCH_STREAM)
    c = ErrorDraws.sample(exact, 400, seed=1, stream=VALIDATION_STREAM)
    d = ErrorDraws.sample(exact, 400, seed=-1, stream=SEARCH_STREAM)
    assert np.array_equal(a.person, b.person) and np.array_equal(a.base, b.base)
    assert not np.allclose(a.person, c.person) and not np.allclose(a.person, d.person)
    i = a.person_names.index("person/offset_y")
    assert np.std(a.person[:, i]) == pytest.approx(exact.parameters["person/offset_y"].sigma,
                                                   rel=0.15)
    err = exact.room.robot.error
    assert np.std(a.base[:, :, 2]) == pytest.approx(err["theta"], rel=0.15)
    assert a.base.shape == (400, 2, 3)
    # the original code's model draws no base error
    o = ErrorDraws.sample(exact, 10, seed=1, stream=SEARCH_STREAM, error_model="original_code")
    assert not o.base.any() and o.person.any()
    with pytest.raises(InvalidInputError, match="error model"):
        ErrorDraws.sample(exact, 10, seed=1, stream=1, error_model="nope")


def test_the_estimate_is_the_per_draw_success_of_the_perturbed_set(exact):
    task = load_task("wiping_mouth")
    draws = ErrorDraws.sample(exact, 6, seed=3, stream=SEARCH_STREAM)
    est = SuccessEstimator(exact, task, draws)
    other = {**GOOD_WIPE, "base_y": 0.887, "base_theta": np.pi}
    got = est.score_sets([[GOOD_WIPE, other], [GOOD_WIPE]])
    plain = TocScorer(exact, task)
    for s, cs in zip(got, ([GOOD_WIPE, other], [GOOD_WIPE])):
        ok = []
        for t in range(draws.k):
            reached = np.zeros(task.n_goals, dtype=bool)
            for j, c in enumerate(cs):
                p = {**c, **dict(zip(draws.person_names,
                                     (exact.parameters[n].default + draws.person[t, i]
                                      for i, n in enumerate(draws.person_names))))}
                for i, k in enumerate(("base_x", "base_y", "base_theta")):
                    p[k] = c[k] + draws.base[t, j, i]
                reached |= plain.score_config(p).reached
            ok.append(reached.all())
        assert list(s.per_draw) == ok
        assert s.success == pytest.approx(np.mean(ok))
    # a second configuration can only add reached goals
    assert got[0].success >= got[1].success
    far = {**GOOD_WIPE, "base_x": 2.9, "base_y": 1.6}
    assert est.score_sets([[far]])[0].success == 0.0
    with pytest.raises(InvalidInputError, match="configurations"):
        est.score_sets([[GOOD_WIPE, GOOD_WIPE, GOOD_WIPE]])


def test_a_prior_skips_what_other_configurations_reach(exact):
    task = load_task("wiping_mouth")
    draws = ErrorDraws.sample(exact, 5, seed=3, stream=SEARCH_STREAM)
    est = SuccessEstimator(exact, task, draws)
    full = (np.ones((5, task.n_goals), dtype=bool), np.full((5, task.n_goals), 0.3))
    far = {**GOOD_WIPE, "base_x": 2.9, "base_y": 1.6}
    n = est.n_evaluations
    got = est.score_sets([[far]], full, first_slot=1)[0]
    assert got.success == 1.0 and est.n_evaluations == n  # nothing left to evaluate
    # the moving configuration takes the base errors of its slot
    a = est.reach([[GOOD_WIPE]], None, first_slot=0)[0]
    b = est.reach([[GOOD_WIPE]], None, first_slot=1)[0]
    pair = est.reach([[far, GOOD_WIPE]])[0]
    assert np.array_equal(b, pair)
    assert a.shape == b.shape == (1, 5, task.n_goals)
    with pytest.raises(InvalidInputError, match="configurations"):
        est.score_sets([[GOOD_WIPE, GOOD_WIPE]], first_slot=1)


def test_the_estimate_agrees_with_monte_carlo(exact):
    """Many draws estimate what the Monte Carlo evaluation measures (another stream)."""
    task = load_task("wiping_mouth")
    est = SuccessEstimator(exact, task, ErrorDraws.sample(exact, 150, seed=0, stream=5))
    mc = monte_carlo(exact, task, [GOOD_WIPE], trials=150, seed=11)
    got = est.score_sets([[GOOD_WIPE]])[0].success
    assert abs(got - mc.success_rate) < 0.12


def test_optimize_defaults_to_toc_robust_and_beats_toc_under_error():
    from taskcentric.toc.api import evaluate, optimize

    robust = optimize("wiping_mouth", "bed", budget="quick", seed=0)
    plain = optimize("wiping_mouth", "bed", budget="quick", seed=0, method="toc")
    assert robust["method"] == "toc_robust" and plain["method"] == "toc"
    assert robust["validation"]["validation_samples"] == 128
    assert plain["validation"] is None
    r = evaluate(robust, trials=100, seed=7).success_rate
    p = evaluate(plain, trials=100, seed=7).success_rate
    assert r >= 0.9 and r > p
    with pytest.raises(InvalidInputError, match="--method"):
        optimize("wiping_mouth", "bed", budget="quick", method="nope")
    with pytest.raises(InvalidInputError, match="robust-samples"):
        optimize("wiping_mouth", "bed", budget="quick", robust_samples=1)


def test_bad_method_effort_and_error_model_fail_before_any_search():
    from taskcentric.toc.api import optimize
    from taskcentric.toc.robust import EFFORTS

    assert set(EFFORTS) == {"standard", "thorough"}
    for kw, name in ((dict(method="nope"), "--method"), (dict(effort="max"), "--effort"),
                     (dict(error_model="x"), "--error-model")):
        with pytest.raises(InvalidInputError, match=name):
            optimize("wiping_mouth", "bed", budget="quick", **kw)
