"""Range of motion of an arm: bounds of the four angles and pose rules (original_system.md §9).

A pose rule bounds a quantity of the posed arm: the upper arm's or forearm's
elevation above the horizontal, the upper arm's azimuth from straight ahead
(positive toward the person's left), or the elbow angle. The original coded
such rules for participant 0 only ("upper arm not above horizontal", the upper
arm between 30 and 93 deg from straight ahead for the left arm, ...); our
participant files hold them as data for anyone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from taskcentric.dressing.arm import (
    DOF_BOUNDS_DEG,
    DOF_NAMES,
    Side,
    arm_directions,
    azimuth_deg,
    elevation_deg,
)
from taskcentric.errors import InvalidInputError

QUANTITIES: tuple[str, ...] = ("upper_arm_elevation_deg", "upper_arm_azimuth_deg",
                               "forearm_elevation_deg", "elbow_deg")


@dataclass(frozen=True)
class PoseRule:
    """``lo <= quantity <= hi`` [deg] (either bound may be None)."""

    quantity: str
    lo: float | None = None
    hi: float | None = None
    note: str = ""

    def describe(self) -> str:
        what = self.quantity.removesuffix("_deg").replace("_", " ")
        if self.lo is not None and self.hi is not None:
            return f"{what} in [{self.lo:g}, {self.hi:g}] deg"
        if self.lo is not None:
            return f"{what} >= {self.lo:g} deg"
        return f"{what} <= {self.hi:g} deg"


@dataclass(frozen=True)
class Violation:
    """A broken limit: what, the pose's value [deg], and the limit in words."""

    what: str
    value: float
    limit: str
    excess_deg: float


@dataclass(frozen=True)
class ArmRangeOfMotion:
    """One arm's bounds of the four angles [deg] and pose rules."""

    bounds_deg: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: dict(DOF_BOUNDS_DEG))
    rules: tuple[PoseRule, ...] = ()

    def lower(self) -> np.ndarray:
        return np.array([self.bounds_deg[n][0] for n in DOF_NAMES])

    def upper(self) -> np.ndarray:
        return np.array([self.bounds_deg[n][1] for n in DOF_NAMES])


def pose_quantities(q_deg: Sequence[float], side: Side) -> dict[str, float]:
    """The quantities the pose rules bound, for the angles ``q_deg`` [deg]."""
    ua, fa = arm_directions(q_deg, side)
    return {"upper_arm_elevation_deg": elevation_deg(ua),
            "upper_arm_azimuth_deg": azimuth_deg(ua),
            "forearm_elevation_deg": elevation_deg(fa),
            "elbow_deg": float(q_deg[3])}


def violations(rom: ArmRangeOfMotion, side: Side, q_deg: Sequence[float],
               tol: float = 1e-9) -> list[Violation]:
    """Every bound and rule of ``rom`` that the pose ``q_deg`` [deg] breaks."""
    out: list[Violation] = []
    for name, v in zip(DOF_NAMES, q_deg, strict=True):
        lo, hi = rom.bounds_deg[name]
        if not lo - tol <= v <= hi + tol:
            out.append(Violation(name, float(v), f"[{lo:g}, {hi:g}] deg",
                                 float(max(lo - v, v - hi))))
    qty = pose_quantities(q_deg, side)
    for r in rom.rules:
        v = qty[r.quantity]
        if math.isnan(v):  # an azimuth of a vertical upper arm: no direction to bound
            continue
        excess = max((r.lo - v) if r.lo is not None else -math.inf,
                     (v - r.hi) if r.hi is not None else -math.inf)
        if excess > tol:
            out.append(Violation(r.quantity, v, r.describe(), float(excess)))
    return out


def rom_penalty(rom: ArmRangeOfMotion, side: Side, q_deg: Sequence[float]) -> float:
    """Total excess [deg] over every broken bound and rule (0 inside the range of motion):
    the original's participant-specific ROM cost is ``21 + penalty`` when positive."""
    return float(sum(v.excess_deg for v in violations(rom, side, q_deg)))


def require_pose(rom: ArmRangeOfMotion, side: Side, q_deg: Sequence[float],
                 name: str = "arm pose", who: str = "") -> None:
    """Raise :class:`InvalidInputError` when ``q_deg`` is outside the range of motion,
    naming the first broken limit and the valid range."""
    bad = violations(rom, side, q_deg)
    if bad:
        v = bad[0]
        whose = f" of {who}" if who else ""
        raise InvalidInputError(
            name, [round(float(x), 3) for x in q_deg],
            f"a {side}-arm pose{whose} within its range of motion: {v.what} = {v.value:.4g} "
            f"breaks {v.limit}", source=None,
        )  # fmt: skip
