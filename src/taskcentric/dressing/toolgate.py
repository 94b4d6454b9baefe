"""Does the policy's tool hit the arm? The cloth-free part of a pull's outcome, batched.

A pull whose gripper (the tool's box, :data:`taskcentric.dressing.cloth.TOOL_THICKNESS`
thick, the grasp's length and width) touches an arm capsule anywhere on its path ends
``caught`` (``tool_collision``) before any cloth moves (:func:`taskcentric.dressing.
outcome.judge`'s first clause). That is geometry, so the feasibility classifier need not
learn it: :class:`ToolGate` decides it exactly, the same samples as
:func:`taskcentric.dressing.cloth.tool_first_hit` (every 1 cm of the path), without a
MuJoCo scene, and the learned heads are trained on the poses it lets through.

The box-capsule test: the distance from the capsule's segment to the box, in the box's
frame, is a convex function of the position along the segment (the distance to a convex
set), minimised by golden-section search, vectorised over every (sample, capsule) pair.
A sample hits when that distance is below the capsule's radius.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.cloth import TOOL_THICKNESS, ClothParams
from taskcentric.spatial import quat_wxyz_to_xyzw, quat_xyzw_to_matrix

SPACING_M = 0.01
"""The path's sampling [m] (as :func:`taskcentric.dressing.cloth.tool_first_hit`)."""

_GOLDEN_ITERS = 40
_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0


def segment_box_distances(a: NDArray[np.float64], b: NDArray[np.float64],
                          half: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distances (n,) from segments ``a``-``b`` (n, 3), in a box's frame, to the box of
    half extents ``half`` (3,) centred at the origin (0 where they meet)."""
    d = b - a

    def dist(t: NDArray[np.float64]) -> NDArray[np.float64]:
        p = a + t[:, None] * d
        return np.linalg.norm(p - np.clip(p, -half, half), axis=1)

    lo, hi = np.zeros(len(a)), np.ones(len(a))
    x1, x2 = hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo)
    f1, f2 = dist(x1), dist(x2)
    for _ in range(_GOLDEN_ITERS):
        left = f1 <= f2  # the minimum is in [lo, x2]: drop (x2, hi]; else drop [lo, x1)
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
        xn = np.where(left, hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo))
        fn = dist(xn)
        x1, x2 = np.where(left, xn, x2), np.where(left, x1, xn)
        f1, f2 = np.where(left, fn, f2), np.where(left, f1, fn)
    return np.minimum.reduce([dist(lo), dist(hi), dist(0.5 * (lo + hi)),
                              dist(np.zeros(len(a))), dist(np.ones(len(a)))])


def first_hit(arm, trajectory, params: ClothParams | None = None,
               spacing: float = SPACING_M) -> float:
    """The arc length [m] along ``trajectory`` where the tool's box first touches one of
    ``arm``'s capsules (``inf`` when it never does)."""
    p = params or ClothParams()
    half = np.array([p.grasp_length / 2, p.grasp_width / 2, TOOL_THICKNESS / 2])
    pos, quat = trajectory.sample(spacing)
    R = quat_xyzw_to_matrix(quat_wxyz_to_xyzw(quat))  # columns: the box's axes
    caps = arm.capsules
    c0 = np.array([c.p0 for c in caps], float)
    c1 = np.array([c.p1 for c in caps], float)
    rad = np.array([c.radius for c in caps], float)
    m, k = len(pos), len(caps)
    # each capsule's end points in each sample's box frame: R^T (p - centre)
    a = np.einsum("mji,mkj->mki", R, c0[None, :, :] - pos[:, None, :]).reshape(-1, 3)
    b = np.einsum("mji,mkj->mki", R, c1[None, :, :] - pos[:, None, :]).reshape(-1, 3)
    rad_pairs = np.tile(rad, m)
    # a bounding-sphere prefilter: most pairs are far apart
    reach = np.linalg.norm(half) + rad_pairs
    mid, hl = 0.5 * (a + b), 0.5 * np.linalg.norm(b - a, axis=1)
    near = np.linalg.norm(mid, axis=1) - hl < reach
    hit = np.zeros(m * k, bool)
    if near.any():
        hit[near] = segment_box_distances(a[near], b[near], half) < rad_pairs[near]
    hit = hit.reshape(m, k).any(axis=1)
    if not hit.any():
        return math.inf
    return trajectory.length * int(np.argmax(hit)) / max(1, m - 1)
