"""The shipped learned heads load from stored weights and predict as the refitted ones."""

from __future__ import annotations

import numpy as np

from taskcentric.dressing.feasibility import (
    FeasibilityModel,
    LabelledSet,
    LearnedClassifier,
    MLPWeights,
    from_weights,
    load_feasibility,
    training_digest,
)


def _synthetic(n: int = 300, seed: int = 0) -> LabelledSet:
    rng = np.random.default_rng(seed)
    q = rng.uniform([-5, -10, -10, 0], [100, 100, 100, 135], (n, 4))
    return LabelledSet(q, q[:, 3] < 70, (q[:, 1] > 40) & (q[:, 3] < 90))


def test_weights_reproduce_the_fitted_mlp_and_refuse_other_training_rows():
    train = _synthetic()
    fitted = LearnedClassifier(model="mlp").fit(train.q, train.whole)
    w = {**MLPWeights.from_estimator(fitted.estimator_).as_dict(),
         "training_digest": training_digest(train.q, train.whole)}
    q = _synthetic(2000, seed=1).q
    np.testing.assert_allclose(from_weights(w).predict_proba(q), fitted.predict_proba(q),
                               atol=1e-12)
    meta = {"weights": {"whole": w, "forearm": w}}
    m = FeasibilityModel(train, "learned", models={"forearm": "mlp", "whole": "mlp"}, meta=meta)
    assert isinstance(m.heads["whole"].estimator_, MLPWeights)
    # the forearm head's rows differ from the weights' digest: it is refitted, not reused
    assert not isinstance(m.heads["forearm"].estimator_, MLPWeights)


def test_the_shipped_model_loads_from_its_weights():
    m = load_feasibility()
    assert all(isinstance(h.estimator_, MLPWeights) for h in m.heads.values()
               if getattr(h, "model_", "") == "mlp")


class _Elbow:
    """A stand-in model: feasible iff the elbow is below 70 deg."""

    def feasible(self, subtask, q):
        return np.atleast_2d(q)[:, 3] < 70.0

    def probability(self, subtask, q):
        return np.clip((80.0 - np.atleast_2d(q)[:, 3]) / 20.0, 0.0, 1.0)

    def summary(self):
        return {"rule": "stand-in"}


def test_the_margin_rule_requires_the_neighbours_too():
    from taskcentric.dressing.feasibility import MarginFeasibility

    m = MarginFeasibility(_Elbow(), margin_deg=5.0)
    q = np.array([[90, 50, 0, e] for e in (60.0, 64.9, 65.1, 69.0, 75.0)])
    np.testing.assert_array_equal(m.feasible("whole_arm", q), [True, True, False, False, False])
    np.testing.assert_array_equal(_Elbow().feasible("whole_arm", q), [True] * 4 + [False])
    np.testing.assert_allclose(m.probability("whole_arm", q)[0], (80.0 - 65.0) / 20.0)
    assert m.summary()["margin_deg"] == 5.0
