"""Outcome classification on synthetic geometry: rings around, beside and beyond an arm."""

from __future__ import annotations

import numpy as np
import pytest

from taskcentric.dressing.outcome import (
    RingPlacement,
    classify,
    dressed_length,
    pierce_count,
    ring_placement,
    winding_number,
)

# a straight arm along -x: fingertip at x = 0, shoulder at x = -0.6 (polyline fingertip first)
POLY = np.array([[0.0, 0, 0], [-0.12, 0, 0], [-0.38, 0, 0], [-0.6, 0, 0]])


def ring(x: float, r: float = 0.08, dy: float = 0.0, dz: float = 0.0, n: int = 24,
         ry: float | None = None) -> np.ndarray:
    a = 2 * np.pi * np.arange(n) / n
    y = dy + (r if ry is None else ry) * np.sin(a)
    z = dz + r * np.cos(a)
    return np.column_stack([np.full(n, x), y, z])


def test_winding_number_of_loops():
    c, u = np.zeros(3), np.array([1.0, 0, 0])
    w = winding_number(ring(0.0), c, u)
    assert abs(w) == pytest.approx(1.0)
    assert winding_number(ring(0.0)[::-1], c, u) == pytest.approx(-w)  # the sign is the sense
    assert winding_number(ring(0.0, dy=0.2), c, u) == pytest.approx(0.0, abs=1e-12)
    # a narrow opening hanging from a held top edge around the axis still winds once
    assert abs(winding_number(ring(0.0, r=0.09, dz=-0.03, ry=0.05), c, u)) == pytest.approx(1.0)
    # ... and not when it hangs above the axis
    assert winding_number(ring(0.0, r=0.09, dz=0.12, ry=0.05), c, u) == pytest.approx(0.0)


def test_ring_placement_around_beside_and_beyond_the_fingertip():
    on = ring_placement(ring(-0.3), POLY)
    assert on.around and on.s == pytest.approx(0.3)
    beside = ring_placement(ring(-0.3, dy=0.15), POLY)
    assert not beside.around and beside.distance == pytest.approx(0.15)
    # a ring hanging in front of the fist is not on the arm, however it winds
    ahead = ring_placement(ring(0.05), POLY)
    assert abs(ahead.winding) == pytest.approx(1.0) and ahead.beyond_tip and not ahead.around


def test_dressed_length_is_the_farthest_ring_around():
    rings = [ring(-0.35), ring(-0.2), ring(-0.45, dy=0.3), ring(0.1)]
    assert dressed_length(rings, POLY) == pytest.approx(0.35)
    assert dressed_length([ring(-0.2, dz=0.3)], POLY) == 0.0


AROUND = RingPlacement(s=0.40, distance=0.01, winding=1.0, beyond_tip=False)
SHORT = RingPlacement(s=0.20, distance=0.01, winding=1.0, beyond_tip=False)
OFF = RingPlacement(s=0.30, distance=0.20, winding=0.0, beyond_tip=False)


@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        ({"armhole": AROUND}, ("success", "dressed")),
        ({"armhole": AROUND, "tool_collision": True}, ("caught", "tool_collision")),
        ({"armhole": AROUND, "force_stopped": True}, ("caught", "force")),
        ({"armhole": SHORT, "dressed": 0.2}, ("caught", "stuck")),
        ({"armhole": OFF, "dressed": 0.15}, ("caught", "wrapped")),
        ({"armhole": OFF, "peak_force": 3.0}, ("caught", "snagged")),
        ({"armhole": OFF, "peak_force": 0.5}, ("missed", "missed")),
    ],
)
def test_classify_rules_and_their_order(kw, expected):
    args = {"target_s": 0.38, "dressed": 0.4, "peak_force": 0.1, "tool_collision": False,
            "force_stopped": False, **kw}
    if kw["armhole"] is OFF and "dressed" not in kw:
        args["dressed"] = 0.0
    v = classify(**args)
    assert (v.outcome, v.reason) == expected


# The armhole ring at the end of a forearm pull on participant3's left arm bent 108 deg at
# the elbow (execution of docs/chapter4's plan): the sleeve is over the forearm, its opening
# around the elbow, oblique to both segments; the winding test alone missed it there.
ELBOW_RING = np.array([
    [0.1402, 0.4304, 1.0007], [0.1594, 0.4418, 0.9978], [0.1779, 0.4513, 0.9893],
    [0.1872, 0.4308, 0.9874], [0.1926, 0.4118, 0.9758], [0.2011, 0.3945, 0.9637],
    [0.2135, 0.382, 0.9496], [0.2221, 0.3676, 0.9345], [0.2275, 0.3549, 0.9166],
    [0.2357, 0.3435, 0.8991], [0.2253, 0.3328, 0.8823], [0.2195, 0.3464, 0.8654],
    [0.2022, 0.3338, 0.8584], [0.1895, 0.3167, 0.851], [0.1789, 0.3221, 0.8702],
    [0.1815, 0.3255, 0.8922], [0.1817, 0.3273, 0.915], [0.1743, 0.3427, 0.9312],
    [0.1625, 0.3624, 0.938], [0.1436, 0.3767, 0.9428], [0.1267, 0.3865, 0.9561],
    [0.108, 0.396, 0.9662], [0.1053, 0.4053, 0.9881], [0.1216, 0.418, 0.9978]])
ELBOW_POLY = np.array([[0.3664, 0.07, 0.9655], [0.3183, 0.1466, 0.9489],
                       [0.1771, 0.3716, 0.9003], [0.0, 0.179, 1.0]])


def test_a_ring_around_a_bent_elbow_is_around():
    p = ring_placement(ELBOW_RING, ELBOW_POLY)
    assert abs(p.winding) < 0.5  # the winding test alone says no ...
    assert p.pierced != 0 and p.around  # ... the axis passes through the ring
    # the same ring moved 15 cm off the arm is not around it
    off = ring_placement(ELBOW_RING + np.array([0.0, 0.0, 0.15]), ELBOW_POLY)
    assert off.pierced == 0 and not off.around


def test_pierce_count_of_straight_arm_rings():
    assert abs(pierce_count(ring(-0.3), POLY)) == 1
    assert pierce_count(ring(-0.3)[::-1], POLY) == -pierce_count(ring(-0.3), POLY)
    assert pierce_count(ring(-0.3, dy=0.15), POLY) == 0  # beside the arm
    assert pierce_count(ring(0.05), POLY) == 0  # in front of the fist
    # past the shoulder: pierced only within the axis's continuation
    assert abs(pierce_count(ring(-0.63), POLY)) == 1
    assert pierce_count(ring(-0.7), POLY) == 0
