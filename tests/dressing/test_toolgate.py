"""The batched tool-arm check against MuJoCo's own (the pull's first clause)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.dressing import feasibility as F
from taskcentric.dressing.cloth import build_scene, tool_first_hit
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.policy import sleeve_trajectory
from taskcentric.dressing.toolgate import first_hit, segment_box_distances


def _brute(a, b, half, n=20001):
    t = np.linspace(0.0, 1.0, n)[:, None]
    out = []
    for p0, p1 in zip(a, b, strict=True):
        p = p0 + t * (p1 - p0)
        out.append(np.linalg.norm(p - np.clip(p, -half, half), axis=1).min())
    return np.array(out)


def test_segment_box_distance_matches_a_dense_search():
    rng = np.random.default_rng(3)
    half = np.array([0.04, 0.06, 0.0075])
    a = rng.uniform(-0.2, 0.2, (300, 3))
    b = rng.uniform(-0.2, 0.2, (300, 3))
    b[:20] = a[:20]  # point segments (the fist's sphere)
    a[20:40] = [0.3, 0.0, 0.0]  # segments that pass through the box
    b[20:40] = [-0.3, 0.01, 0.0]
    got = segment_box_distances(a, b, half)
    assert np.allclose(got, _brute(a, b, half), atol=2e-5)
    assert np.all(got[20:40] == 0.0)
    # a wrong box (swapped axes) gives other distances: the test can fail
    assert not np.allclose(segment_box_distances(a, b, half[::-1]), got, atol=1e-3)


@pytest.mark.parametrize("seed", [0, 1])
def test_first_hit_agrees_with_mujoco(seed):
    person = load_participant("male_50th")
    qs = F.sample_domain(6, np.random.default_rng(seed))
    for q in qs:
        arm = person.pose("right", q)
        tr = sleeve_trajectory(arm, "whole_arm")
        want = tool_first_hit(build_scene(arm, tr))
        got = first_hit(arm, tr)
        assert math.isfinite(got) == math.isfinite(want)
        if math.isfinite(want):
            assert got == pytest.approx(want, abs=1e-9)
    # the tool passes low along a bent elbow: a pose that hits, to check both answers
    arm = person.pose("right", (0.0, 0.0, 0.0, 120.0))
    tr = sleeve_trajectory(arm, "whole_arm", (0.0, 0.02))
    got = first_hit(arm, tr)
    assert math.isfinite(got)
    assert got == pytest.approx(tool_first_hit(build_scene(arm, tr)), abs=1e-9)
