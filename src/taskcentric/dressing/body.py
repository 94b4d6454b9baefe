"""The seated person's body around the dressed arms, and the wheelchair, as primitives.

The DART capsule model of the original (original_system.md §2.3), seated upright
in its wheelchair with the hips at 90 deg and the knees at 100 deg (the dressing
world of ``dart_setup.py``), in the participant frame of
:meth:`taskcentric.dressing.participant.Participant.shoulder` (x forward, y to
the person's left, z up from the floor, the shoulders' midpoint over the
origin). The trunk is the skel's chain of tapered capsules (pelvis across the
hips, abdomen and spine up the midline, a scapula out to each shoulder joint,
the head above); its vertical extent is fitted between the seat and the
participant's shoulder height, so a participant file's ``shoulder_height``
moves the whole trunk. The wheelchair is the skel's: seat, backrest, armrests
and rear wheels, the backrest behind the pelvis.

Everything that needs the body uses these primitives: the cloth scene (the sleeve
can touch the trunk, the thigh and the armrest), the arm's self-collision rule
(:func:`arm_self_collision`), the robot's collision scene and the pictures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.arm import ArmGeometry, Capsule

PELVIS_RADII = (0.1335, 0.127)
PELVIS_HALF_WIDTH = 0.128
ABDOMEN_RADII = (0.127, 0.07667)
SPINE_RADII = (0.07667, 0.0585)
ABDOMEN_SHARE = 0.159 / (0.159 + 0.130)
SCAPULA_RADII = (0.07667, 0.053)
HEAD_RADII = (0.0585, 0.0775)
HEAD_LENGTH = 0.1075
NECK_LENGTH = 0.05
THIGH_RADII = (0.089, 0.053)
THIGH_LENGTH = 0.434
THIGH_HALF_SPACING = 0.09
SHIN_RADII = (0.053, 0.048)
SHIN_LENGTH = 0.422
KNEE_DEG = 100.0
BACKREST_THICKNESS = 0.02
SEAT_THICKNESS = 0.02
ARMREST_WIDTH = 0.05
WHEEL_WIDTH = 0.06
DEFAULT_SEAT_HEIGHT = 0.45
SELF_COLLISION_MARGIN = 0.0
"""The arm may touch the body (a forearm resting on the thigh is no collision); it may
not pass into it."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: centre (3,) and half sizes (3,) [m]."""

    centre: tuple[float, float, float]
    half: tuple[float, float, float]
    name: str


@dataclass(frozen=True)
class Cylinder:
    """A cylinder along the y axis: centre (3,), radius and half width [m]."""

    centre: tuple[float, float, float]
    radius: float
    half_width: float
    name: str


def _cap(p0, p1, r: float, name: str) -> Capsule:
    return Capsule(tuple(float(v) for v in p0), tuple(float(v) for v in p1), float(r), name)


def _tapered(p0, p1, radii: tuple[float, float], name: str, pieces: int = 2) -> list[Capsule]:
    a, b = np.asarray(p0, float), np.asarray(p1, float)
    out = []
    for k in range(pieces):
        u0, u1 = k / pieces, (k + 1) / pieces
        r = radii[0] + (radii[1] - radii[0]) * (k + 0.5) / pieces
        out.append(_cap(a + (b - a) * u0, a + (b - a) * u1, r, name))
    return out


def seat_height(participant) -> float:
    """The seat's top above the floor [m]."""
    wc = participant.wheelchair
    return wc.seat_height if wc is not None else DEFAULT_SEAT_HEIGHT


def body_capsules(participant) -> list[Capsule]:
    """The trunk, head, thighs and shins (not the arms) as capsules, proximal first;
    ``segment`` names the part (``pelvis``, ``abdomen``, ``spine``, ``scapula_left``,
    ``head``, ``thigh_right``, ...)."""
    zs = seat_height(participant)
    z_pelvis = zs + PELVIS_RADII[0]
    z_sh = float(participant.shoulder("left")[2])
    hw = participant.shoulder_half_width
    z_top = max(z_pelvis + 0.1, z_sh)
    z_mid = z_pelvis + ABDOMEN_SHARE * (z_top - z_pelvis)
    r_p = 0.5 * sum(PELVIS_RADII)
    caps = [_cap((0.0, -PELVIS_HALF_WIDTH, z_pelvis), (0.0, PELVIS_HALF_WIDTH, z_pelvis), r_p,
                 "pelvis")]
    caps += _tapered((0.0, 0.0, z_pelvis), (0.0, 0.0, z_mid), ABDOMEN_RADII, "abdomen")
    caps += _tapered((0.0, 0.0, z_mid), (0.0, 0.0, z_top), SPINE_RADII, "spine")
    for side, sign in (("left", 1.0), ("right", -1.0)):
        caps += _tapered((0.0, 0.0, z_top), (0.0, sign * hw, z_sh), SCAPULA_RADII,
                         f"scapula_{side}")
    z_neck = z_top + NECK_LENGTH
    caps += _tapered((0.0, 0.0, z_neck), (0.0, 0.0, z_neck + HEAD_LENGTH), HEAD_RADII, "head",
                     pieces=1)
    z_hip = zs + THIGH_RADII[0]
    k = math.radians(KNEE_DEG)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        y = sign * THIGH_HALF_SPACING
        hip = np.array([0.0, y, z_hip])
        knee = hip + np.array([THIGH_LENGTH, 0.0, 0.0])
        ankle = knee + SHIN_LENGTH * np.array([math.cos(k), 0.0, -math.sin(k)])
        caps += _tapered(hip, knee, THIGH_RADII, f"thigh_{side}")
        caps += _tapered(knee, ankle, SHIN_RADII, f"shin_{side}", pieces=1)
    return caps


def wheelchair_parts(participant) -> tuple[list[Box], list[Cylinder]]:
    """The wheelchair's boxes (seat, backrest, armrests) and rear wheels; none for a
    plain seat (then only the seat box)."""
    zs = seat_height(participant)
    wc = participant.wheelchair
    x_back = -PELVIS_RADII[0] - 0.005 - BACKREST_THICKNESS / 2
    if wc is None:
        depth, width = 0.40, 0.46
    else:
        depth, width = wc.seat_depth, wc.seat_width
    x_seat = x_back + BACKREST_THICKNESS / 2 + depth / 2
    boxes = [Box((x_seat, 0.0, zs - SEAT_THICKNESS / 2), (depth / 2, width / 2,
                                                          SEAT_THICKNESS / 2), "seat")]
    wheels: list[Cylinder] = []
    if wc is None:
        return boxes, wheels
    boxes.append(Box((x_back, 0.0, zs + wc.backrest_height / 2),
                     (BACKREST_THICKNESS / 2, width / 2, wc.backrest_height / 2), "backrest"))
    if wc.armrest_height > 0:
        for side, sign in (("left", 1.0), ("right", -1.0)):
            boxes.append(Box((x_seat, sign * wc.armrest_half_spacing, zs + wc.armrest_height / 2),
                             (depth / 2, ARMREST_WIDTH / 2, wc.armrest_height / 2),
                             f"armrest_{side}"))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        wheels.append(Cylinder((x_back, sign * (wc.armrest_half_spacing + 0.005), wc.wheel_radius),
                               wc.wheel_radius, WHEEL_WIDTH / 2, f"wheel_{side}"))
    return boxes, wheels


# ---------------------------------------------------------------------- distances
def segment_distance(a0: NDArray, a1: NDArray, b0: NDArray, b1: NDArray) -> float:
    """The shortest distance [m] between segments a0-a1 and b0-b1."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a, e, f = float(d1 @ d1), float(d2 @ d2), float(d2 @ r)
    if a < 1e-12 and e < 1e-12:
        return float(np.linalg.norm(r))
    if a < 1e-12:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = float(d1 @ r)
        if e < 1e-12:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = float(d1 @ d2)
            den = a * e - b * b
            s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 1e-12 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    return float(np.linalg.norm(a0 + d1 * s - (b0 + d2 * t)))


def segment_distances(a0: NDArray, a1: NDArray, b0: NDArray, b1: NDArray
                      ) -> NDArray[np.float64]:
    """Shortest distances [m] between segments a0-a1 and b0-b1, broadcast over leading
    axes (..., 3): the batched :func:`segment_distance` (a segment may be a point)."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    f = np.einsum("...i,...i", d2, r)
    c = np.einsum("...i,...i", d1, r)
    b = np.einsum("...i,...i", d1, d2)
    a_s = np.maximum(a, 1e-12)
    e_s = np.maximum(e, 1e-12)
    den = a * e - b * b
    s = np.where(den > 1e-12, np.clip((b * f - c * e) / np.where(den > 1e-12, den, 1.0), 0, 1),
                 0.0)
    t = (b * s + f) / e_s
    lo, hi = t < 0.0, t > 1.0
    s = np.where(lo, np.clip(-c / a_s, 0, 1), np.where(hi, np.clip((b - c) / a_s, 0, 1), s))
    t = np.clip(t, 0.0, 1.0)
    # degenerate segments (points)
    pa, pb = a < 1e-12, e < 1e-12
    s = np.where(pa, 0.0, s)
    t = np.where(pa & ~pb, np.clip(f / e_s, 0, 1), t)
    s = np.where(pb & ~pa, np.clip(-c / a_s, 0, 1), s)
    t = np.where(pb, 0.0, t)
    return np.linalg.norm(a0 + d1 * s[..., None] - (b0 + d2 * t[..., None]), axis=-1)


def _point_box_distance(p: NDArray, box: Box) -> float:
    q = np.abs(p - np.asarray(box.centre)) - np.asarray(box.half)
    outside = np.linalg.norm(np.maximum(q, 0.0))
    return float(outside + min(q.max(), 0.0))


def capsule_box_distance(c: Capsule, box: Box, samples: int = 9) -> float:
    """Distance [m] between a capsule's surface and a box (negative: they overlap),
    from points along the capsule's axis (exact for axis-parallel approaches; the
    sampling error is below ``length / (2 samples)``)."""
    a, b = np.asarray(c.p0), np.asarray(c.p1)
    return min(_point_box_distance(a + (b - a) * t, box)
               for t in np.linspace(0.0, 1.0, samples)) - c.radius


def _adjacent(arm_seg: str, part: str, side: str) -> bool:
    """Parts an arm segment is attached to (never a self-collision)."""
    return arm_seg == "upper_arm" and part in (f"scapula_{side}", "spine")


def arm_self_collision(participant, arm: ArmGeometry, *, include_wheelchair: bool = True,
                       margin: float = SELF_COLLISION_MARGIN) -> list[tuple[str, str, float]]:
    """The arm's capsules that pass into the body or the wheelchair:
    ``(arm segment, part, penetration [m])`` for each overlapping pair (empty when the
    pose is free). The upper arm's first piece sits in its scapula and is skipped."""
    hits: list[tuple[str, str, float]] = []
    parts = body_capsules(participant)
    for k, c in enumerate(arm.capsules):
        if k == 0 and c.segment == "upper_arm":
            continue
        a0, a1 = np.asarray(c.p0), np.asarray(c.p1)
        for p in parts:
            if _adjacent(c.segment, p.segment, arm.side):
                continue
            d = segment_distance(a0, a1, np.asarray(p.p0), np.asarray(p.p1)) - c.radius - p.radius
            if d < -margin:
                hits.append((c.segment, p.segment, -d))
        if include_wheelchair:
            boxes, _ = wheelchair_parts(participant)
            for bx in boxes:
                d = capsule_box_distance(c, bx)
                if d < -margin:
                    hits.append((c.segment, bx.name, -d))
    return hits
