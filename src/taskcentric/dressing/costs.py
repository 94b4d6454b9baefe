"""The person-side costs and rules of the TOORAD optimization (Eq. 4.8-4.10, original_system.md §9).

All functions take batches of arm poses ``q_deg`` ``(n, 4)`` [deg]
(shoulder_x, shoulder_y, shoulder_z, elbow; :data:`taskcentric.dressing.arm.DOF_NAMES`)
and return ``(n,)`` arrays; they are the vectorised forms of the scalar rules in
:mod:`taskcentric.dressing.arm`, :mod:`.rom` and :mod:`.body` (the tests check they agree).

* :func:`shoulder_torque_cost`: the static gravity torque at the shoulder,
  ``|sum_i (-r_i) x m_i g|`` with ``r_i`` from the shoulder to the upper arm's
  midpoint, the forearm's midpoint and the hand (the fist centre), masses
  :data:`SEGMENT_MASSES_KG`, divided by the torque of the same arm held fully
  extended and horizontal: 1 for that pose, 0 for the arm hanging straight down.
* :func:`forearm_elevation_deg` and the forearm rule (within 30 deg of horizontal;
  infeasible score ``20 + 10 (|angle| - 30)``).
* :func:`stretch`: the gown's shoulder stretch once the first arm is dressed.
* :func:`self_collision_depth`: the arm passing into the body or the wheelchair.
* :func:`rom_penalty_batch`: the range of motion's bounds and pose rules.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.arm import DOF_NAMES, TAPER_PIECES, ArmDimensions
from taskcentric.dressing.body import body_capsules, segment_distances, wheelchair_parts
from taskcentric.dressing.garment import GownSpec

FloatArray = NDArray[np.float64]

SEGMENT_MASSES_KG = {"upper_arm": 2.5, "forearm": 1.45, "hand": 0.53}
"""The segment masses of the original's torque cost [kg] (original_system.md §9)."""
GRAVITY = 9.8
FOREARM_LIMIT_DEG = 30.0
"""The policy works with the forearm within this angle of horizontal (Fig. 4.4)."""
STRETCH_TOLERANCE_M = 0.04
"""Excess over the soft stretch limit tolerated at a cost (more is infeasible)."""
STRETCH_WEIGHT = 5.0
"""eta: the stretch excess's weight in the score."""
_MIRROR = np.array([1.0, -1.0, 1.0])


def arm_directions(q_deg: FloatArray, side: str) -> tuple[FloatArray, FloatArray]:
    """Unit directions ``(n, 3)`` of the upper arm and forearm in the person frame
    (batched :func:`taskcentric.dressing.arm.arm_directions`)."""
    q = np.radians(np.atleast_2d(np.asarray(q_deg, float)))
    a, b, c, e = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    # R = Rx(-a) Rz(-b) Ry(c); the upper arm is R e_y, the forearm R (sin e, cos e, 0)
    Rz = np.zeros((len(q), 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = cb, sb, -sb, cb, 1.0
    Rx = np.zeros_like(Rz)
    Rx[:, 0, 0], Rx[:, 1, 1], Rx[:, 1, 2], Rx[:, 2, 1], Rx[:, 2, 2] = 1.0, ca, sa, -sa, ca
    Ry = np.zeros_like(Rz)
    Ry[:, 0, 0], Ry[:, 0, 2], Ry[:, 1, 1], Ry[:, 2, 0], Ry[:, 2, 2] = cc, sc, 1.0, -sc, cc
    R = Rx @ Rz @ Ry
    ua = R[:, :, 1]
    fa = np.einsum("nij,nj->ni", R, np.column_stack([np.sin(e), np.cos(e), np.zeros_like(e)]))
    if side == "right":  # the mirror image through the sagittal plane
        ua, fa = ua * _MIRROR, fa * _MIRROR
    return ua, fa


def _elevation(d: FloatArray) -> FloatArray:
    return np.degrees(np.arcsin(np.clip(d[:, 2], -1.0, 1.0)))


def forearm_elevation_deg(q_deg: FloatArray, side: str) -> FloatArray:
    """The forearm's angle above the horizontal [deg] ``(n,)`` (negative: pointing down)."""
    return _elevation(arm_directions(q_deg, side)[1])


def forearm_rule_excess(q_deg: FloatArray, side: str,
                        limit_deg: float = FOREARM_LIMIT_DEG) -> FloatArray:
    """How far [deg] the forearm is beyond ``limit_deg`` from horizontal (0 within)."""
    return np.maximum(np.abs(forearm_elevation_deg(q_deg, side)) - limit_deg, 0.0)


def arm_points(dims: ArmDimensions, q_deg: FloatArray, side: str,
               shoulder: FloatArray) -> dict[str, FloatArray]:
    """Shoulder, elbow, wrist and fist centre ``(n, 3)`` [m] of the posed arms."""
    ua, fa = arm_directions(q_deg, side)
    sh = np.broadcast_to(np.asarray(shoulder, float), ua.shape)
    elbow = sh + dims.upper_arm_length * ua
    wrist = elbow + dims.forearm_length * fa
    fist = wrist + dims.hand_length * fa
    return {"shoulder": sh, "elbow": elbow, "wrist": wrist, "fist": fist}


def shoulder_torque_cost(dims: ArmDimensions, q_deg: FloatArray, side: str) -> FloatArray:
    """The shoulder's static gravity torque, normalised to [0, 1] (Eq. 4.9, §9) ``(n,)``.

    ``|sum_i (-r_i) x m_i g|`` over the upper arm (``r`` to its midpoint), the forearm
    (to its midpoint) and the hand (to the fist centre), divided by the same sum for
    the arm fully extended and horizontal."""
    pts = arm_points(dims, q_deg, side, np.zeros(3))
    g = np.array([0.0, 0.0, -GRAVITY])
    m = SEGMENT_MASSES_KG
    r_ua = 0.5 * pts["elbow"]
    r_fa = 0.5 * (pts["elbow"] + pts["wrist"])
    r_h = pts["fist"]
    tau = (np.cross(r_ua, m["upper_arm"] * g) + np.cross(r_fa, m["forearm"] * g)
           + np.cross(r_h, m["hand"] * g))
    L_ua, L_fa, L_h = dims.upper_arm_length, dims.forearm_length, dims.hand_length
    full = GRAVITY * (m["upper_arm"] * L_ua / 2 + m["forearm"] * (L_ua + L_fa / 2)
                      + m["hand"] * (L_ua + L_fa + L_h))
    return np.linalg.norm(tau, axis=1) / full


@dataclass(frozen=True)
class Stretch:
    """The gown's stretch for one trajectory: the largest distance [m] of a waypoint from
    the fixed point, its excess over the soft limit [m], the cost ``eta * excess``
    (:data:`STRETCH_WEIGHT`), and whether the excess exceeds the tolerance (then the
    pose scores ``21 + 10 excess``)."""

    distance_m: float | None
    excess_m: float
    cost: float
    infeasible: bool

    @property
    def infeasible_score(self) -> float:
        return 21.0 + 10.0 * self.excess_m


def stretch(positions: FloatArray, fixed_point: FloatArray | None,
            gown: GownSpec | None = None) -> Stretch:
    """The stretch of the gown between the dressed shoulder's fixed point (the first
    dressed arm's last waypoint) and every waypoint ``positions`` ``(n, 3)`` [m]; no
    fixed point (the first arm): no stretch."""
    if fixed_point is None:
        return Stretch(None, 0.0, 0.0, False)
    gown = gown or GownSpec()
    d = float(np.linalg.norm(np.asarray(positions, float) - np.asarray(fixed_point, float),
                             axis=1).max())
    excess = max(0.0, d - gown.shoulder_stretch_soft)
    return Stretch(d, excess, STRETCH_WEIGHT * excess, excess > STRETCH_TOLERANCE_M)


# ---------------------------------------------------------------------- range of motion
def _azimuth(d: FloatArray) -> FloatArray:
    out = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    return np.where(np.hypot(d[:, 0], d[:, 1]) < np.sin(np.radians(1.0)), np.nan, out)


def rom_penalty_batch(rom, side: str, q_deg: FloatArray, tol: float = 1e-9) -> FloatArray:
    """Total excess [deg] over the bounds and pose rules of ``rom`` ``(n,)`` (0 inside the
    range of motion): batched :func:`taskcentric.dressing.rom.rom_penalty`."""
    q = np.atleast_2d(np.asarray(q_deg, float))
    pen = np.zeros(len(q))
    for k, name in enumerate(DOF_NAMES):
        lo, hi = rom.bounds_deg[name]
        ex = np.maximum(lo - q[:, k], q[:, k] - hi)
        pen += np.where(ex > tol, ex, 0.0)
    if rom.rules:
        ua, fa = arm_directions(q, side)
        qty = {"upper_arm_elevation_deg": _elevation(ua), "upper_arm_azimuth_deg": _azimuth(ua),
               "forearm_elevation_deg": _elevation(fa), "elbow_deg": q[:, 3]}
        for r in rom.rules:
            v = qty[r.quantity]
            lo = -np.inf if r.lo is None else r.lo - v
            hi = -np.inf if r.hi is None else v - r.hi
            ex = np.maximum(lo, hi)
            pen += np.where(np.isfinite(v) & (ex > tol), ex, 0.0)
    return pen


# ---------------------------------------------------------------------- self-collision
def arm_capsules(dims: ArmDimensions, q_deg: FloatArray, side: str, shoulder: FloatArray
                 ) -> tuple[FloatArray, FloatArray, FloatArray, list[str]]:
    """The arm's capsules as in :func:`taskcentric.dressing.arm.pose_arm`: ends ``(n, c, 3)``
    twice, radii ``(c,)`` and segment names."""
    p = arm_points(dims, q_deg, side, shoulder)
    n = TAPER_PIECES
    p0s, p1s, rs, segs = [], [], [], []
    for a, b, r0, r1, seg in (("shoulder", "elbow", *dims.upper_arm_radii, "upper_arm"),
                              ("elbow", "wrist", *dims.forearm_radii, "forearm"),
                              ("wrist", "fist", dims.forearm_radii[1], dims.fist_radius, "hand")):
        for k in range(n):
            p0s.append(p[a] + (p[b] - p[a]) * (k / n))
            p1s.append(p[a] + (p[b] - p[a]) * ((k + 1) / n))
            rs.append(r0 + (r1 - r0) * ((k + 0.5) / n))
            segs.append(seg)
    p0s.append(p["fist"])
    p1s.append(p["fist"])
    rs.append(dims.fist_radius)
    segs.append("fist")
    return np.stack(p0s, 1), np.stack(p1s, 1), np.array(rs), segs


def self_collision_depth(participant, side: str, q_deg: FloatArray, *,
                         include_wheelchair: bool = True, samples: int = 9) -> FloatArray:
    """The deepest penetration [m] of the posed arm into the body or the wheelchair
    ``(n,)`` (0 when free): batched :func:`taskcentric.dressing.body.arm_self_collision`
    (same parts, same skipped pairs, the same sampled capsule-box distance)."""
    q = np.atleast_2d(np.asarray(q_deg, float))
    a0, a1, ar, segs = arm_capsules(participant.arms[side], q, side,
                                    participant.shoulder(side))
    parts = body_capsules(participant)
    b0 = np.array([p.p0 for p in parts])
    b1 = np.array([p.p1 for p in parts])
    br = np.array([p.radius for p in parts])
    allowed = np.ones((len(segs), len(parts)), dtype=bool)
    allowed[0, :] = segs[0] != "upper_arm"  # the first piece sits in its scapula
    for i, s in enumerate(segs):
        for j, p in enumerate(parts):
            if s == "upper_arm" and p.segment in (f"scapula_{side}", "spine"):
                allowed[i, j] = False
    d = segment_distances(a0[:, :, None], a1[:, :, None], b0[None, None], b1[None, None])
    pen = -(d - ar[None, :, None] - br[None, None, :])
    depth = np.where(allowed[None], pen, -np.inf).max(axis=(1, 2))
    if include_wheelchair:
        boxes, _ = wheelchair_parts(participant)
        if boxes:
            t = np.linspace(0.0, 1.0, samples)
            pts = a0[:, :, None] + (a1 - a0)[:, :, None] * t[None, None, :, None]  # (n,c,s,3)
            for bx in boxes:
                qq = np.abs(pts - np.asarray(bx.centre)) - np.asarray(bx.half)
                dist = (np.linalg.norm(np.maximum(qq, 0.0), axis=-1)
                        + np.minimum(qq.max(axis=-1), 0.0)).min(axis=-1) - ar[None, :]
                pen_b = -dist
                pen_b[:, 0] = np.where(segs[0] == "upper_arm", -np.inf, pen_b[:, 0])
                depth = np.maximum(depth, pen_b.max(axis=1))
    return np.maximum(depth, 0.0)


def self_collision(participant, side: str, q_deg: FloatArray, **kw) -> NDArray[np.bool_]:
    """Whether each pose's arm passes into the body or the wheelchair ``(n,)``."""
    return self_collision_depth(participant, side, q_deg, **kw) > 0.0
