"""Fig. 2.13: TOC score against Monte Carlo accuracy over full-reach configurations."""

import numpy as np

from taskcentric.evaluation.correlation import correlation_png, score_accuracy_correlation
from taskcentric.tasks import load_task


def test_samples_reach_every_goal_and_are_scored(tmp_path):
    c = score_accuracy_correlation(load_task("wiping_mouth"), "bed", n=4, trials=10, seed=1,
                                   max_samples=20_000)
    assert 1 <= len(c.scores) <= 4 and c.sampled >= len(c.scores)
    assert np.all(c.scores >= 1.0)  # full reach: reach 1 plus the manipulability term
    assert np.all((c.accuracy >= 0) & (c.accuracy <= 1))
    assert np.all(c.success <= c.accuracy + 1e-12)
    png = correlation_png(c, tmp_path / "c.png")
    assert png.stat().st_size > 5_000
