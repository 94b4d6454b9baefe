"""The layered IK graph: the best path, the 40 deg edge rule, reach and manipulability."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taskcentric.dressing.graph import best_path

D = math.radians


def q(*joints_deg):
    """A 7-joint configuration with joints 0..len-1 set [deg], the rest 0."""
    out = np.zeros(7)
    out[: len(joints_deg)] = np.radians(joints_deg)
    return out


def test_known_best_path_and_its_value():
    # three layers; the best-valued chain is a1 -> b0 -> c1 (0.9 + 0.8 + 0.7)
    layers = [np.stack([q(0), q(10)]), np.stack([q(20), q(-30)]), np.stack([q(90), q(45)])]
    values = [np.array([0.5, 0.9]), np.array([0.8, 0.95]), np.array([1.0, 0.7])]
    g = best_path(layers, values)
    # b1 (-30) is 40 deg from a1 (10): blocked; b1 from a0 (0) is 30 deg: allowed
    # c0 (90) is 70 deg from b0: blocked; c1 (45) is 25 from b0, 75 from b1
    assert g.complete and g.reach == 1.0
    assert g.path == (1, 0, 1)
    assert g.manipulability == pytest.approx((0.9 + 0.8 + 0.7) / 3)
    np.testing.assert_allclose(g.joint_path[:, 0], np.radians([10, 20, 45]))


def test_an_edge_of_40_deg_or_more_blocks():
    layers = [np.stack([q(0)]), np.stack([q(40)])]
    g = best_path(layers, [np.ones(1), np.ones(1)])
    assert not g.complete and g.furthest == 0 and g.reach == 0.5
    g = best_path([np.stack([q(0)]), np.stack([q(39.9)])], [np.ones(1), np.ones(1)])
    assert g.complete


@pytest.mark.parametrize("joint", [0, 1, 2, 3, 5])
def test_every_edge_joint_counts(joint):
    a = np.zeros(7)
    b = np.zeros(7)
    b[joint] = D(45)
    assert not best_path([a[None], b[None]], [np.ones(1), np.ones(1)]).complete


@pytest.mark.parametrize("joint", [4, 6])
def test_the_continuous_rolls_do_not_count_and_are_unwrapped(joint):
    a = np.zeros(7)
    a[joint] = D(175)
    b = np.zeros(7)
    b[joint] = D(-175)  # 10 deg on across the wrap
    c = np.zeros(7)
    c[joint] = D(100)  # a 75 deg turn of a roll: allowed
    g = best_path([a[None], b[None], c[None]], [np.ones(1)] * 3)
    assert g.complete
    np.testing.assert_allclose(np.degrees(g.joint_path[:, joint]), [175, 185, 100])


def test_partial_reach_is_the_path_length_over_n():
    layers = [np.stack([q(0)]), np.stack([q(20)]), np.stack([q(30)]), np.stack([q(100)]),
              np.stack([q(100)])]
    vals = [np.full(1, 0.5)] * 5
    g = best_path(layers, vals)
    assert g.furthest == 2 and g.reach == pytest.approx(3 / 5)  # Eq. 4.21: N_p / N
    assert g.manipulability == pytest.approx(1.5 / 5)
    assert g.joint_path.shape == (3, 7)


def test_empty_layers():
    g = best_path([np.empty((0, 7)), np.stack([q(0)])], [np.empty(0), np.ones(1)])
    assert g.reach == 0.0 and g.furthest == -1 and g.joint_path.shape == (0, 7)
    g = best_path([np.stack([q(0)]), np.empty((0, 7)), np.stack([q(0)])],
                  [np.ones(1), np.empty(0), np.ones(1)])
    assert g.furthest == 0 and list(g.nodes_per_layer) == [1, 0, 1]


def test_dynamic_programming_matches_brute_force():
    rng = np.random.default_rng(3)
    import itertools

    for _ in range(20):
        layers = [np.radians(rng.uniform(-60, 60, size=(int(rng.integers(1, 5)), 7)))
                  for _ in range(4)]
        vals = [rng.uniform(0, 1, len(L)) for L in layers]
        best = -math.inf
        for combo in itertools.product(*[range(len(L)) for L in layers]):
            ok = all(np.abs(layers[i + 1][combo[i + 1]][[0, 1, 2, 3, 5]]
                            - layers[i][combo[i]][[0, 1, 2, 3, 5]]).max() < D(40)
                     for i in range(3))
            if ok:
                best = max(best, sum(vals[i][k] for i, k in enumerate(combo)))
        g = best_path(layers, vals)
        if math.isfinite(best):
            assert g.complete and g.manipulability == pytest.approx(best / 4)
        else:
            assert not g.complete
