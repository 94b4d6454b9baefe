"""Where the sleeve is on the arm, and the outcome of a pull: success, caught or missed.

Pure geometry on arrays, so it can be checked on synthetic rings. A ring of
the sleeve is *around* the arm when either test holds:

* its points wind once about the arm's axis: they are projected on the plane
  normal to the axis at the point of the axis nearest the ring's centroid, and
  the angle they sweep about that point is summed (the winding number,
  rounded); a ring whose centroid lies beyond the fingertip is not around the
  arm however it winds (a sleeve hanging in front of the fist);
* the arm's axis (the polyline from the fingertip to the shoulder, continued
  :data:`PIERCE_EXTENSION_M` past the shoulder) pierces the ring: the signed
  count of its crossings through the fan of triangles from the ring's centroid
  is non-zero (:func:`pierce_count`). This is the test for a ring around a
  bent elbow, which lies oblique to both segments: projected on the plane normal
  to either one it need not enclose the axis point, so the winding test alone
  called a sleeve pulled over the elbow "not around" there.

The sleeve has dressed the arm up to the farthest ring around it, measured as
arc length along the axis from the fingertip; the dressed fraction is that
length over the arm's length (fingertip to shoulder), the measure of Wang et
al. (RSS 2023).

Outcomes (``classify``), in this order:

* ``caught``, reason ``tool_collision``: the tool's box hits the arm somewhere on
  its path (Fig. 4.4: "for Z <= 0.05 m the tool collides with the person's arm");
* ``caught``, reason ``force``: the net contact force of the cloth on the arm
  reached the force stop (the robot would stop: 10 N, §9);
* ``success``: the armhole ring is around the arm at least up to the subtask's
  target (the elbow for the forearm) less a tolerance;
* ``caught``, reason ``stuck``: the armhole ring is around the arm but short of
  the target;
* ``caught``, reason ``wrapped``: the armhole ring is not around the arm, but other
  rings of the sleeve are (the opening rode over or under the fist and the sleeve's
  body bunched around the hand: "caught on the fist", Fig. 4.4);
* ``caught``, reason ``snagged``: no ring is around the arm, but the cloth pressed
  on the arm with at least ``snag_force``;
* ``missed``: no ring is around the arm and the cloth barely touched it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Outcome = Literal["success", "caught", "missed"]
OUTCOMES: tuple[str, ...] = ("success", "caught", "missed")
FORCE_STOP_N = 10.0
"""The robot's force stop [N] (original_system.md §9: >= 10 N logged and stops)."""
SNAG_FORCE_N = 2.0
TARGET_TOLERANCE_M = 0.02
PIERCE_EXTENSION_M = 0.05
"""The arm's axis is continued this far past the shoulder joint for :func:`pierce_count` [m]."""


@dataclass(frozen=True)
class RingPlacement:
    """One ring relative to the arm: arc length [m] from the fingertip of the axis point
    nearest its centroid, distance [m] of the centroid from the axis, and the winding
    number of its points about the axis there; ``beyond_tip`` when the centroid lies
    past the fingertip; ``pierced`` the signed count of the axis's crossings through
    the ring (:func:`pierce_count`)."""

    s: float
    distance: float
    winding: float
    beyond_tip: bool
    pierced: int = 0

    @property
    def around(self) -> bool:
        return (abs(self.winding) >= 0.5 and not self.beyond_tip) or self.pierced != 0


def _nearest_on_polyline(p: NDArray[np.float64], poly: NDArray[np.float64]
                         ) -> tuple[float, NDArray[np.float64], NDArray[np.float64], float]:
    """(arc length, nearest point, unit direction of its segment, unclamped parameter on
    the first segment) of point ``p`` on the polyline ``poly`` (k, 3)."""
    best = (math.inf, 0.0, poly[0], poly[1] - poly[0])
    s0 = 0.0
    t_first = 0.0
    for k in range(len(poly) - 1):
        a, b = poly[k], poly[k + 1]
        ab = b - a
        L = float(np.linalg.norm(ab))
        if L < 1e-12:
            continue
        u = ab / L
        t_raw = float(np.dot(p - a, u))
        if k == 0:
            t_first = t_raw
        t = min(max(t_raw, 0.0), L)
        q = a + t * u
        d = float(np.linalg.norm(p - q))
        if d < best[0] - 1e-12:
            best = (d, s0 + t, q, u)
        s0 += L
    return best[1], best[2], best[3], t_first


def winding_number(points: NDArray[np.float64], centre: NDArray[np.float64],
                   axis: NDArray[np.float64]) -> float:
    """How many times the closed loop ``points`` (n, 3) winds about the line through
    ``centre`` along ``axis`` (signed, in turns)."""
    u = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, ref)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    rel = points - centre
    ang = np.arctan2(rel @ e2, rel @ e1)
    d = np.diff(np.concatenate([ang, ang[:1]]))
    d = (d + np.pi) % (2 * np.pi) - np.pi
    return float(d.sum() / (2 * np.pi))


def pierce_count(ring: NDArray[np.float64], polyline: NDArray[np.float64],
                 extension: float = PIERCE_EXTENSION_M) -> int:
    """The signed number of times the polyline (fingertip first, continued ``extension``
    [m] along its last segment) passes through the closed loop ``ring`` (n, 3): its
    crossings of the triangles (centroid, ring[i], ring[i+1]) by the Moller-Trumbore
    test, each counted with the sign of the triangle's orientation along the segment.
    Non-zero when the loop encircles the polyline (for a loop that a disc spanned from
    its centroid describes; a crumpled loop may count a crossing twice with opposite
    signs, which cancel)."""
    poly = np.asarray(polyline, float)
    d = poly[-1] - poly[-2]
    n = float(np.linalg.norm(d))
    if n > 1e-12 and extension > 0:
        poly = np.vstack([poly, poly[-1] + extension * d / n])
    c = ring.mean(axis=0)
    e1 = ring - c
    e2 = np.roll(ring, -1, axis=0) - c
    total = 0
    for o, b in zip(poly[:-1], poly[1:], strict=True):
        e = b - o
        h = np.cross(e, e2)
        det = np.einsum("ij,ij->i", e1, h)
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        sv = o - c
        u = (h @ sv) * inv
        qv = np.cross(sv, e1)
        v = (qv @ e) * inv
        t = np.einsum("ij,ij->i", e2, qv) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t < 1)
        total += int(np.sign(det[hit]).sum())
    return total


def ring_placement(ring: NDArray[np.float64], polyline: NDArray[np.float64]) -> RingPlacement:
    """Where one ring (n, 3) sits on the arm's axis ``polyline`` (fingertip first)."""
    c = ring.mean(axis=0)
    s, q, u, t_first = _nearest_on_polyline(c, polyline)
    w = winding_number(ring, q, u)
    return RingPlacement(s=float(s), distance=float(np.linalg.norm(c - q)), winding=w,
                         beyond_tip=t_first < 0.0 and s <= 1e-9,
                         pierced=pierce_count(ring, polyline))


def dressed_length(rings: list[NDArray[np.float64]], polyline: NDArray[np.float64]) -> float:
    """Arc length [m] from the fingertip of the farthest ring that is around the arm
    (0 if none is)."""
    best = 0.0
    for r in rings:
        p = ring_placement(r, polyline)
        if p.around:
            best = max(best, p.s)
    return best


@dataclass(frozen=True)
class Verdict:
    """An outcome and why."""

    outcome: str
    reason: str


def classify(*, armhole: RingPlacement, target_s: float, dressed: float, peak_force: float,
             tool_collision: bool, force_stopped: bool, snag_force: float = SNAG_FORCE_N,
             tolerance: float = TARGET_TOLERANCE_M) -> Verdict:
    """The outcome of a pull (see the module docstring for the rules and their order).

    Args:
        armhole: the armhole ring's final placement.
        target_s: the arc length from the fingertip the armhole must reach [m].
        dressed: :func:`dressed_length` of the final sleeve [m].
        peak_force: the largest net force of the cloth on the arm [N].
        tool_collision: the tool's box hit the arm on its path.
        force_stopped: the force stop ended the pull.
        snag_force: [N]; tolerance: [m].
    """
    if tool_collision:
        return Verdict("caught", "tool_collision")
    if force_stopped:
        return Verdict("caught", "force")
    if armhole.around:
        if armhole.s >= target_s - tolerance:
            return Verdict("success", "dressed")
        return Verdict("caught", "stuck")
    if dressed > 0.0:
        return Verdict("caught", "wrapped")
    if peak_force >= snag_force:
        return Verdict("caught", "snagged")
    return Verdict("missed", "missed")
