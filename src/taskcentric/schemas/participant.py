"""The participant file schema for dressing (see :func:`taskcentric.dressing.load_participant`).

A participant is the seated person TOORAD dresses (dissertation Ch. 4): the
capsule arm of the DART model (original_system.md §2.3) with per-person lengths
and radii, which sleeves the robot helps with, the range of motion of each
arm (bounds of the four arm angles and pose rules such as "upper arm not
above horizontal", §9) and the wheelchair. Lengths in metres, angles in degrees.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, model_validator

from taskcentric.schemas.common import FileModel, Finite, Name, Pair, Text, bounded

SegmentLength = bounded(0.02, 0.8, lo_open=True, unit="m")
Radius = bounded(0.005, 0.2, lo_open=True, unit="m")


def _radii(v: list[float]) -> list[float]:
    if len(v) != 2 or not all(0.005 < r <= 0.2 for r in v):
        raise ValueError("[proximal, distal] radii, each in (0.005, 0.2] m")
    return v


RadiusPair = Annotated[list[Finite], Field(min_length=2, max_length=2), AfterValidator(_radii)]


class ArmFile(FileModel):
    """One arm's dimensions [m]; a missing field keeps the 50th-percentile male's
    (DART capsule model: upper arm 0.279, r 0.053/0.033; forearm 0.257, r 0.033/0.0215;
    hand 0.074 to the fist sphere of r 0.042)."""

    upper_arm_length: SegmentLength | None = Field(None, description="shoulder to elbow [m]")
    forearm_length: SegmentLength | None = Field(None, description="elbow to wrist [m]")
    hand_length: SegmentLength | None = Field(
        None, description="wrist to the centre of the fist sphere [m]")
    upper_arm_radii: RadiusPair | None = Field(
        None, description="[at the shoulder, at the elbow] [m]")
    forearm_radii: RadiusPair | None = Field(None, description="[at the elbow, at the wrist] [m]")
    fist_radius: Radius | None = Field(None, description="the fist sphere's radius [m]")


class BodyFile(FileModel):
    """Where the shoulders are, seated [m]."""

    shoulder_half_width: bounded(0.05, 0.4, lo_open=True, unit="m") = Field(
        0.179, description="shoulder joint from the midline [m] (DART model 0.179)")
    shoulder_height: bounded(0.2, 1.0, lo_open=True, unit="m") = Field(
        0.55, description="shoulder joint above the seat [m]")


def _deg_range(v: list[float]) -> list[float]:
    if not (-180.0 <= v[0] < v[1] <= 180.0):
        raise ValueError("[low, high] in degrees with -180 <= low < high <= 180")
    return v


DegPair = Annotated[Pair, AfterValidator(_deg_range)]


class JointBoundsFile(FileModel):
    """Bounds [deg] of the four arm angles; each is intersected with the optimizer's
    (shoulder_x [-5, 100], shoulder_y [-10, 100], shoulder_z [-10, 100], elbow [0, 135])."""

    shoulder_x: DegPair | None = None
    shoulder_y: DegPair | None = None
    shoulder_z: DegPair | None = None
    elbow: DegPair | None = None


Quantity = Literal["upper_arm_elevation_deg", "upper_arm_azimuth_deg",
                   "forearm_elevation_deg", "elbow_deg"]


class PoseRuleFile(FileModel):
    """A pose rule: ``min <= quantity <= max`` [deg]. Elevations are above the horizontal
    (negative below); the azimuth is the upper arm's horizontal angle from straight
    ahead, positive toward the person's left (undefined, so not checked, within 1 deg
    of vertical)."""

    quantity: Quantity
    min: bounded(-180.0, 180.0, unit="deg") | None = None
    max: bounded(-180.0, 180.0, unit="deg") | None = None
    note: Text = ""

    @model_validator(mode="after")
    def _limits(self) -> PoseRuleFile:
        if self.min is None and self.max is None:
            raise ValueError("a rule needs min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min <= max (got min {self.min:g} > max {self.max:g})")
        return self


def _compatible(rules: list[PoseRuleFile]) -> list[PoseRuleFile]:
    """Rules on one quantity must leave it a value: the largest min <= the smallest max."""
    for q in dict.fromkeys(r.quantity for r in rules):
        mins = [(r.min, i) for i, r in enumerate(rules) if r.quantity == q and r.min is not None]
        maxs = [(r.max, i) for i, r in enumerate(rules) if r.quantity == q and r.max is not None]
        if mins and maxs and max(mins)[0] > min(maxs)[0]:
            (lo, i), (hi, j) = max(mins), min(maxs)
            raise ValueError(f"rules that leave {q} a value (rules[{i}]: >= {lo:g} and "
                             f"rules[{j}]: <= {hi:g} together allow none)")
    return rules


class ArmRangeFile(FileModel):
    """One arm's range of motion."""

    joint_bounds_deg: JointBoundsFile | None = None
    rules: Annotated[list[PoseRuleFile], AfterValidator(_compatible)] = Field(
        default_factory=list, max_length=32)


class RangeOfMotionFile(FileModel):
    """Range of motion per arm; a missing arm has the optimizer's bounds and no rules."""

    left: ArmRangeFile | None = None
    right: ArmRangeFile | None = None


class WheelchairFile(FileModel):
    """The wheelchair [m] (defaults: the DART skel's, original_system.md §2.3)."""

    seat_height: bounded(0.2, 1.0, lo_open=True, unit="m") = 0.45
    seat_width: bounded(0.2, 1.0, lo_open=True, unit="m") = 0.46
    seat_depth: bounded(0.2, 1.0, lo_open=True, unit="m") = 0.40
    backrest_height: bounded(0.0, 1.2, unit="m") = 0.44
    armrest_height: bounded(0.0, 0.6, unit="m") = Field(
        0.285, description="armrest top above the seat [m]")
    armrest_half_spacing: bounded(0.1, 0.6, lo_open=True, unit="m") = 0.255
    wheel_radius: bounded(0.05, 0.5, lo_open=True, unit="m") = 0.305


Side = Literal["left", "right"]


def _unique_sides(v: list[str]) -> list[str]:
    if len(set(v)) != len(v):
        raise ValueError("each of left, right at most once")
    return v


class ParticipantFile(FileModel):
    """A seated person to dress: arms, shoulders, range of motion, sleeves, wheelchair."""

    name: Name = Field(description="a label, e.g. participant1")
    description: Text = ""
    source: Text = Field("", description="where the numbers come from")
    arm: ArmFile | None = Field(None, description="both arms' dimensions")
    left_arm: ArmFile | None = Field(None, description="left-arm values replacing arm's")
    right_arm: ArmFile | None = Field(None, description="right-arm values replacing arm's")
    body: BodyFile | None = None
    sleeves_needing_help: Annotated[
        list[Side], Field(min_length=1, max_length=2), AfterValidator(_unique_sides)
    ] = Field(description="the sleeves the robot pulls on: left, right or both")
    range_of_motion: RangeOfMotionFile | None = None
    wheelchair: WheelchairFile | None = Field(
        default_factory=WheelchairFile,
        description="the wheelchair; null for a plain seat of the same height")
