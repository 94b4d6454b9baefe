"""Outcome classification on synthetic geometry: rings around, beside and beyond an arm."""

from __future__ import annotations

import numpy as np
import pytest

from taskcentric.dressing.outcome import (
    RingPlacement,
    classify,
    dressed_length,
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
