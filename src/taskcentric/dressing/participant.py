"""Participants: the seated people TOORAD dresses, and their files.

A participant file (YAML; schema :class:`taskcentric.schemas.participant.ParticipantFile`)
holds the arm's capsule dimensions (DART model, original_system.md §2.3), the
shoulders' position when seated, which sleeves the robot helps with, each
arm's range of motion (bounds of the four arm angles and pose rules, §9) and
the wheelchair. Built-in participants live in ``taskcentric/data/participants``:
``male_50th`` (the generic model the feasibility space is computed on,
dissertation §4.3.4) and the per-participant models ``participant0``, 1, 3, 5, 6
of the original.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from taskcentric.dressing.arm import (
    DOF_BOUNDS_DEG,
    DOF_NAMES,
    SIDES,
    ArmDimensions,
    ArmGeometry,
    Side,
    pose_arm,
)
from taskcentric.dressing.rom import ArmRangeOfMotion, PoseRule
from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.fileio import SMALL_FILE_BYTES, is_file, read_yaml
from taskcentric.schemas.common import validate


@dataclass(frozen=True)
class Wheelchair:
    """Wheelchair dimensions [m] (see :class:`taskcentric.schemas.participant.WheelchairFile`)."""

    seat_height: float = 0.45
    seat_width: float = 0.46
    seat_depth: float = 0.40
    backrest_height: float = 0.44
    armrest_height: float = 0.285
    armrest_half_spacing: float = 0.255
    wheel_radius: float = 0.305


@dataclass(frozen=True)
class Participant:
    """A seated person to dress.

    Attributes:
        name, description, source: labels.
        arms: side -> the arm's dimensions.
        shoulder_half_width: shoulder joint from the midline [m].
        shoulder_height: shoulder joint above the seat [m].
        sleeves: the sleeves the robot pulls on ("left", "right").
        rom: side -> range of motion.
        wheelchair: the wheelchair, or None for a plain seat.
    """

    name: str
    arms: dict[str, ArmDimensions]
    shoulder_half_width: float
    shoulder_height: float
    sleeves: tuple[str, ...]
    rom: dict[str, ArmRangeOfMotion]
    wheelchair: Wheelchair | None
    description: str = ""
    source: str = ""

    def shoulder(self, side: Side) -> np.ndarray:
        """The shoulder joint in the person frame [m] (origin on the seat, under the
        midpoint of the shoulders; x forward, y left, z up)."""
        sign = 1.0 if side == "left" else -1.0
        seat = self.wheelchair.seat_height if self.wheelchair is not None else 0.45
        return np.array([0.0, sign * self.shoulder_half_width, seat + self.shoulder_height])

    def pose(self, side: Side, q_deg) -> ArmGeometry:
        """The ``side`` arm posed by ``q_deg`` [deg] (no range-of-motion check)."""
        if side not in SIDES:
            raise UnknownNameError("arm side", str(side), SIDES)
        return pose_arm(self.arms[side], side, q_deg, self.shoulder(side))


_FOLDER = ("data", "participants")


def builtin_participants() -> tuple[str, ...]:
    """Names of the participant files shipped in ``taskcentric/data/participants``."""
    folder = resources.files("taskcentric").joinpath(*_FOLDER)
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")))


def _arm(base: ArmDimensions, f, src: str, label: str) -> ArmDimensions:
    if f is None:
        return base
    vals = f.model_dump(exclude_none=True)
    for k in ("upper_arm_radii", "forearm_radii"):
        if k in vals:
            vals[k] = tuple(float(x) for x in vals[k])
    arm = dataclasses.replace(base, **vals)
    for seg, length, radii in (("upper_arm", arm.upper_arm_length, arm.upper_arm_radii),
                               ("forearm", arm.forearm_length, arm.forearm_radii)):
        if max(radii) >= length:
            raise InvalidInputError(f"{label}.{seg}_radii", list(radii),
                                    f"radii smaller than {seg}_length = {length:g} m "
                                    "(a capsule fatter than it is long is not an arm)",
                                    source=src)
    if arm.fist_radius > arm.hand_length + arm.forearm_length:
        raise InvalidInputError(f"{label}.fist_radius", arm.fist_radius,
                                "a fist smaller than the hand and forearm together", source=src)
    return arm


def _rom(f, src: str, side: str) -> ArmRangeOfMotion:
    if f is None:
        return ArmRangeOfMotion()
    bounds = dict(DOF_BOUNDS_DEG)
    if f.joint_bounds_deg is not None:
        for name, pair in f.joint_bounds_deg.model_dump(exclude_none=True).items():
            lo0, hi0 = DOF_BOUNDS_DEG[name]
            lo, hi = max(lo0, float(pair[0])), min(hi0, float(pair[1]))
            if lo > hi:
                raise InvalidInputError(
                    f"range_of_motion.{side}.joint_bounds_deg.{name}", list(pair),
                    f"a range overlapping the optimizer's [{lo0:g}, {hi0:g}] deg", source=src)
            bounds[name] = (lo, hi)
    rules = tuple(PoseRule(r.quantity, r.min, r.max, r.note) for r in f.rules)
    lo, hi = bounds["elbow"]
    for i, r in enumerate(rules):  # the elbow angle is a bound too: a rule must meet it
        if r.quantity == "elbow_deg" and ((r.lo is not None and r.lo > hi)
                                          or (r.hi is not None and r.hi < lo)):
            raise InvalidInputError(
                f"range_of_motion.{side}.rules[{i}]", r.describe(),
                f"a rule that leaves the elbow an angle within its bounds [{lo:g}, {hi:g}] deg",
                source=src)
    return ArmRangeOfMotion(bounds_deg={n: bounds[n] for n in DOF_NAMES}, rules=rules)


def load_participant(path_or_name: str | Path) -> Participant:
    """Read a participant file, or a built-in participant by name (e.g. "participant1").

    Raises:
        UnknownNameError: neither a file nor a built-in name.
        ModelFileError: the file cannot be read or is not YAML.
        InvalidInputError: a field with a bad value (the message names the file, the
            field, the value and what would be valid), or impossible dimensions.
    """
    from taskcentric.schemas.participant import ParticipantFile

    path = Path(path_or_name)
    if not is_file(path):
        name = str(path_or_name)
        names = builtin_participants()
        if name not in names:
            if path.suffix in (".yaml", ".yml") or "/" in name:
                raise ModelFileError(name, "no such participant file")
            raise UnknownNameError("participant", name, names)
        path = Path(str(resources.files("taskcentric").joinpath(*_FOLDER, f"{name}.yaml")))
    src = str(path)
    data = read_yaml(path, kind="participant file", max_bytes=SMALL_FILE_BYTES)
    f = validate(ParticipantFile, data, src)
    both = _arm(ArmDimensions(), f.arm, src, "arm")
    arms = {"left": _arm(both, f.left_arm, src, "left_arm"),
            "right": _arm(both, f.right_arm, src, "right_arm")}
    body = f.body
    rom_f = f.range_of_motion
    rom = {s: _rom(getattr(rom_f, s) if rom_f is not None else None, src, s) for s in SIDES}
    wc = None if f.wheelchair is None else Wheelchair(**f.wheelchair.model_dump())
    return Participant(
        name=f.name, description=f.description, source=f.source, arms=arms,
        shoulder_half_width=body.shoulder_half_width if body else 0.179,
        shoulder_height=body.shoulder_height if body else 0.55,
        sleeves=tuple(s for s in SIDES if s in f.sleeves_needing_help), rom=rom, wheelchair=wc,
    )  # fmt: skip
