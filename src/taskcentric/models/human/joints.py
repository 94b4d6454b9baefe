"""Person joints: names in tree order and default ranges of motion."""

from __future__ import annotations

import math
from collections.abc import Mapping

SIDES: tuple[str, ...] = ("left", "right")

ROOT_JOINTS: tuple[str, ...] = (
    "root_x", "root_y", "root_z", "root_yaw", "root_pitch", "root_roll",
)  # fmt: skip

BODY_JOINTS: tuple[str, ...] = (
    "lumbar", "neck_rotation", "neck_tilt",
    *(f"shoulder_{s}_{a}" for s in SIDES for a in ("flexion", "abduction", "rotation")),
    "elbow_left", "elbow_right",
    *(f"hip_{s}_{a}" for s in SIDES for a in ("flexion", "abduction")),
    "knee_left", "knee_right",
)  # fmt: skip

JOINT_NAMES: tuple[str, ...] = ROOT_JOINTS + BODY_JOINTS
"""Every person joint, without the prefix, in tree order."""

# Positive directions: flexion, abduction, internal rotation, lumbar forward
# bending, neck tilt = chin down, neck rotation = face turns to the person's left.
_ROM_DEG: dict[str, tuple[float, float]] = {
    # trunk flexion/extension at the thoracolumbar joint: covers head-rest angles
    # up to 80 deg (Assistive Gym waist allows 75 deg flexion, 30 extension)
    "lumbar": (-30.0, 90.0),
    # axial rotation: clinical 60-80 deg each side (ExRx), Ferrario 2002 ~77.5
    "neck_rotation": (-70.0, 70.0),
    # flexion + extension total arc 130 deg (Ferrario 2002), split evenly
    "neck_tilt": (-65.0, 65.0),
    "elbow_left": (0.0, 150.0),  # AAOS
    "elbow_right": (0.0, 150.0),
    "knee_left": (0.0, 130.0),  # Merck manual
    "knee_right": (0.0, 130.0),
}
for _s in SIDES:
    _ROM_DEG[f"shoulder_{_s}_flexion"] = (-60.0, 180.0)  # AAOS: extension 60, flexion 180
    _ROM_DEG[f"shoulder_{_s}_abduction"] = (0.0, 180.0)  # AAOS abduction; adduction 0
    _ROM_DEG[f"shoulder_{_s}_rotation"] = (-90.0, 70.0)  # AAOS external 90, internal 70
    _ROM_DEG[f"hip_{_s}_flexion"] = (-15.0, 125.0)  # Merck: hyperextension 15, flexion 125
    _ROM_DEG[f"hip_{_s}_abduction"] = (-45.0, 45.0)  # Merck: adduction 45, abduction 45
del _s

DEFAULT_RANGE_OF_MOTION_DEG: Mapping[str, tuple[float, float]] = dict(
    (name, _ROM_DEG[name]) for name in BODY_JOINTS
)
"""Default joint limits [deg] of every non-root joint (anthropometrics.yaml)."""

_ROOT_RANGE = {"slide": (-10.0, 10.0), "hinge": (-2.0 * math.pi, 2.0 * math.pi)}


def _rom_rad(overrides_deg: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    merged = {**DEFAULT_RANGE_OF_MOTION_DEG, **overrides_deg}
    return {n: (math.radians(lo), math.radians(hi)) for n, (lo, hi) in merged.items()}
