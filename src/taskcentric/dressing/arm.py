"""The person's arm for dressing: the 4-DoF pose of the original, its kinematics, capsules.

TOORAD (dissertation Ch. 4, original_system.md §9) moves each arm with four
angles ``q = (shoulder_x, shoulder_y, shoulder_z, elbow)`` [deg] of the DART
capsule model (§2.3), bounded by ``[-5, -10, -10, 0]`` .. ``[100, 100, 100, 135]``.
Their zero pose is the DART model's T-pose. We keep the bounds and the meaning
the original's range-of-motion rules give the angles, in the person frame
(``x`` forward, ``y`` to the person's left, ``z`` up):

* ``q = 0``: the arm straight out to the side, horizontal;
* ``shoulder_x`` lowers it about the forward axis (90 = hanging down, when
  ``shoulder_y`` = 0);
* ``shoulder_y`` swings it forward about the vertical axis (90 = straight ahead)
  - applied first, so with ``shoulder_x`` = 90 it raises the hanging arm
  forward in the sagittal plane (``(90, 90, 0, 0)`` points straight ahead);
* ``shoulder_z`` turns the upper arm about its own axis (internal rotation: with
  the arm hanging and the elbow bent, the forearm swings toward the midline);
* ``elbow`` flexes the forearm (0 = straight; with ``(0, 0, 0, 90)`` the forearm
  points forward).

Upper arm: ``R = Rx(-shoulder_x) Rz(-shoulder_y) Ry(shoulder_z)`` applied to the
left arm's zero direction ``+y``; the right arm is the mirror image through
the sagittal plane (the same angles give mirrored poses). The hand continues
the forearm (wrist neutral).

The capsules are the tapered multi-sphere capsules of the DART model (r1 at the
proximal end, r2 at the distal end); MuJoCo capsules have one radius, so each
tapered segment is drawn as :data:`TAPER_PIECES` capsules whose radii step
linearly from r1 to r2 (the largest deviation from the cone is ``|r1 - r2| / (2 n)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Side = Literal["left", "right"]
SIDES: tuple[str, ...] = ("left", "right")
DOF_NAMES: tuple[str, ...] = ("shoulder_x", "shoulder_y", "shoulder_z", "elbow")
"""The four arm angles [deg], in the order of the original's arm parameters."""
DOF_BOUNDS_DEG: dict[str, tuple[float, float]] = {
    "shoulder_x": (-5.0, 100.0),
    "shoulder_y": (-10.0, 100.0),
    "shoulder_z": (-10.0, 100.0),
    "elbow": (0.0, 135.0),
}
"""The optimizer's bounds of the arm angles [deg] (original_system.md §9)."""
TAPER_PIECES = 3
_MIRROR = np.diag([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class ArmDimensions:
    """Lengths and radii of one arm [m] (DART capsule model, original_system.md §2.3).

    Attributes:
        upper_arm_length: shoulder joint to elbow joint.
        forearm_length: elbow to wrist.
        hand_length: wrist to the centre of the fist sphere.
        upper_arm_radii: (at the shoulder, at the elbow).
        forearm_radii: (at the elbow, at the wrist).
        fist_radius: the sphere at the end of the hand; the hand capsule tapers
            from the forearm's wrist radius to it.
    """

    upper_arm_length: float = 0.279
    forearm_length: float = 0.257
    hand_length: float = 0.074
    upper_arm_radii: tuple[float, float] = (0.053, 0.033)
    forearm_radii: tuple[float, float] = (0.033, 0.0215)
    fist_radius: float = 0.042

    @property
    def length(self) -> float:
        """Shoulder joint to fingertip [m] (the fist sphere's far surface)."""
        return self.upper_arm_length + self.forearm_length + self.hand_length + self.fist_radius


@dataclass(frozen=True)
class Capsule:
    """One capsule: end points [m] (3,) in the person frame and radius [m]."""

    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    radius: float
    segment: str


@dataclass(frozen=True)
class ArmGeometry:
    """One posed arm in the person frame [m].

    Attributes:
        side: "left" or "right".
        q_deg: the four angles (:data:`DOF_NAMES`) [deg].
        shoulder, elbow, wrist, fist, fingertip: points (3,).
        upper_arm_axis, forearm_axis: unit vectors toward the distal end (3,).
        capsules: the collision capsules, proximal to distal.
    """

    side: str
    q_deg: tuple[float, float, float, float]
    shoulder: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    fist: NDArray[np.float64]
    fingertip: NDArray[np.float64]
    upper_arm_axis: NDArray[np.float64]
    forearm_axis: NDArray[np.float64]
    capsules: tuple[Capsule, ...]
    dims: ArmDimensions

    def polyline(self) -> NDArray[np.float64]:
        """The arm's axis from the fingertip to the shoulder, (4, 3): fingertip, wrist,
        elbow, shoulder (the fist centre lies on the first segment)."""
        return np.stack([self.fingertip, self.wrist, self.elbow, self.shoulder])

    def radius_at(self, s: float) -> float:
        """The arm's radius [m] at arc length ``s`` [m] from the fingertip (the cone
        radii of the DART model; the fist sphere's radius over the hand)."""
        d = self.dims
        hand = d.hand_length + d.fist_radius
        if s <= hand:
            return d.fist_radius
        s -= hand
        if s <= d.forearm_length:
            t = s / d.forearm_length
            return d.forearm_radii[1] + t * (d.forearm_radii[0] - d.forearm_radii[1])
        s -= d.forearm_length
        t = min(s / d.upper_arm_length, 1.0)
        return d.upper_arm_radii[1] + t * (d.upper_arm_radii[0] - d.upper_arm_radii[1])


def _rx(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def upper_arm_rotation(q_deg: tuple[float, ...] | NDArray[np.float64], side: Side
                       ) -> NDArray[np.float64]:
    """``person_R_upperarm`` (3, 3) of the left arm's construction (its column 1 is the
    upper arm's direction), mirrored for the right arm."""
    q0, q1, q2 = (math.radians(float(v)) for v in q_deg[:3])
    R = _rx(-q0) @ _rz(-q1) @ _ry(q2)
    return R if side == "left" else _MIRROR @ R @ _MIRROR


def arm_directions(q_deg: tuple[float, ...] | NDArray[np.float64], side: Side
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit directions (3,) of the upper arm and the forearm for the angles ``q_deg`` [deg]."""
    q3 = math.radians(float(q_deg[3]))
    fa_local = np.array([math.sin(q3), math.cos(q3), 0.0])
    ua_local = np.array([0.0, 1.0, 0.0])
    R = upper_arm_rotation(q_deg, side)
    if side == "right":  # R is mirrored; mirror the local directions too
        fa_local = _MIRROR @ fa_local
        ua_local = _MIRROR @ ua_local
    return R @ ua_local, R @ fa_local


def _tapered(p0: NDArray, p1: NDArray, r0: float, r1: float, segment: str) -> list[Capsule]:
    out = []
    n = TAPER_PIECES
    for k in range(n):
        a = p0 + (p1 - p0) * (k / n)
        b = p0 + (p1 - p0) * ((k + 1) / n)
        r = r0 + (r1 - r0) * ((k + 0.5) / n)
        out.append(Capsule(tuple(map(float, a)), tuple(map(float, b)), float(r), segment))
    return out


def pose_arm(dims: ArmDimensions, side: Side, q_deg: tuple[float, ...] | NDArray[np.float64],
             shoulder: tuple[float, float, float] | NDArray[np.float64] = (0.0, 0.0, 0.0),
             ) -> ArmGeometry:
    """The arm posed by ``q_deg`` [deg] with its shoulder joint at ``shoulder`` [m]."""
    if side not in SIDES:
        from taskcentric.errors import UnknownNameError

        raise UnknownNameError("arm side", str(side), SIDES)
    ua, fa = arm_directions(q_deg, side)
    sh = np.asarray(shoulder, dtype=float)
    elbow = sh + dims.upper_arm_length * ua
    wrist = elbow + dims.forearm_length * fa
    fist = wrist + dims.hand_length * fa
    tip = fist + dims.fist_radius * fa
    caps = [
        *_tapered(sh, elbow, *dims.upper_arm_radii, "upper_arm"),
        *_tapered(elbow, wrist, *dims.forearm_radii, "forearm"),
        *_tapered(wrist, fist, dims.forearm_radii[1], dims.fist_radius, "hand"),
        Capsule(tuple(map(float, fist)), tuple(map(float, fist)), float(dims.fist_radius), "fist"),
    ]
    return ArmGeometry(side=side, q_deg=tuple(float(v) for v in q_deg),  # type: ignore[arg-type]
                       shoulder=sh, elbow=elbow, wrist=wrist, fist=fist, fingertip=tip,
                       upper_arm_axis=ua, forearm_axis=fa, capsules=tuple(caps), dims=dims)


def elevation_deg(direction: NDArray[np.float64]) -> float:
    """Angle of a direction above the horizontal plane [deg] (negative: below)."""
    return math.degrees(math.asin(max(-1.0, min(1.0, float(direction[2])))))


def azimuth_deg(direction: NDArray[np.float64]) -> float:
    """Horizontal angle of a direction from straight ahead [deg], positive toward the
    person's left; ``nan`` when the direction is within 1 deg of vertical."""
    if math.hypot(direction[0], direction[1]) < math.sin(math.radians(1.0)):
        return math.nan
    return math.degrees(math.atan2(float(direction[1]), float(direction[0])))


def link_frame(axis: NDArray[np.float64], forward: NDArray[np.float64] | None = None
               ) -> NDArray[np.float64]:
    """``person_R_link`` (3, 3) of the trajectory policy's frame of a link (dissertation
    §4.3.4): X along the link (distal), Y parallel to the ground, Z = X x Y (the side
    away from the ground). A vertical link takes Y from ``forward`` x X."""
    x = np.asarray(axis, float) / np.linalg.norm(axis)
    y = np.cross([0.0, 0.0, 1.0], x)
    if np.linalg.norm(y) < 1e-6:
        f = np.array([1.0, 0.0, 0.0]) if forward is None else np.asarray(forward, float)
        y = np.cross(x, np.cross(f, x))
        y = np.cross([0.0, 0.0, 1.0], f) if np.linalg.norm(y) < 1e-6 else y
    y = y / np.linalg.norm(y)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])
