"""Robustness maps: goals reached over the person's position offsets."""

import numpy as np
import pytest

from taskcentric.errors import InvalidInputError
from taskcentric.evaluation.robustness import robustness_map, robustness_map_png
from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task

GOOD_WIPE = {"base_x": 0.882, "base_y": -0.887, "base_theta": 0.0, "torso": 0.273,
             "bed/height": 0.004, "bed/head_rest": 1.001}


def test_map_is_full_at_the_nominal_position_and_empty_far_away(tmp_path):
    scene = Scene("bed", variant="exact")
    task = load_task("wiping_mouth")
    far = {**GOOD_WIPE, "base_x": 2.5}
    r = robustness_map(scene, task, [GOOD_WIPE, far], half_range=0.3, step=0.1)
    centre = (len(r.ys) // 2, len(r.xs) // 2)
    assert r.per_config.shape == (2, len(r.ys), len(r.xs))
    assert r.per_config[0][centre] == pytest.approx(1.0)
    assert r.per_config[1].max() == 0.0
    np.testing.assert_allclose(r.combined, np.maximum(r.per_config[0], r.per_config[1]))
    assert 0 < r.full_reach_area() < 0.6 ** 2
    # moving the person 0.3 m away from the robot's side loses the mouth
    assert r.per_config[0][-1, centre[1]] < 1.0
    png = robustness_map_png(r, tmp_path / "m.png", title="t")
    assert png.stat().st_size > 10_000
    with pytest.raises(InvalidInputError, match="step"):
        robustness_map(scene, task, [GOOD_WIPE], step=0.0)
