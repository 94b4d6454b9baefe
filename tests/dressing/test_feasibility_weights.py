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
