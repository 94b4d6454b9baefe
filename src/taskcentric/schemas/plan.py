"""The ``plan.json`` schema of ``dressing plan`` (see :mod:`taskcentric.dressing.plan_file`).

Only the fields ``dressing simulate`` reads are typed: the participant, each
subtask's arm, pose, base, torso, tool waypoints and feasibility, and
``made_for`` (what the plan was made for: the digests of the participant, the
feasibility model and the code). The many fields a plan records for
reproduction and for its pictures (scores, joint paths, the validation report)
are kept as written (``extra="allow"``). Whether the poses keep the
participant's range of motion and the base, torso and waypoints the room's and
the robot's ranges is checked against the participant when the plan is read
(:func:`taskcentric.dressing.plan_file.check_plan`): here only what holds for
every plan (finite numbers of sane size, unit quaternions, at most two sleeves'
subtasks).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, ConfigDict, Field, Strict

from taskcentric.schemas.common import FileModel, Finite, Name, Text, Vec3, bounded, vec

MAX_SUBTASKS = 4
"""Two sleeves, each as forearm then upper arm: the longest sequence a plan has."""
MAX_WAYPOINTS = 2000
QUATERNION_TOLERANCE = 1e-3
"""A waypoint's quaternion is written normalized (rounded to 6 digits)."""

Source = Annotated[str, Strict(), Field(min_length=1, max_length=4096)]
"""A built-in name or a file path."""
Angle = bounded(-180.0, 180.0, unit="deg")


def _hex64(v: str) -> str:
    if len(v) != 64 or any(c not in "0123456789abcdef" for c in v):
        raise ValueError("a SHA-256 digest: 64 lower-case hexadecimal digits")
    return v


Digest = Annotated[str, Strict(), AfterValidator(_hex64)]


def _unit(v: list[float]) -> list[float]:
    norm = math.sqrt(sum(x * x for x in v))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise ValueError(f"a unit quaternion [w, x, y, z] (norm 1 within "
                         f"{QUATERNION_TOLERANCE:g}; this one's is {norm:.6g})")
    return v


UnitQuaternionWxyz = Annotated[vec(4, bounded(-1.0 - QUATERNION_TOLERANCE,
                                               1.0 + QUATERNION_TOLERANCE),
                                   "numbers [w, x, y, z]"), AfterValidator(_unit)]
"""``[w, x, y, z]`` of norm 1 (each component in [-1, 1]: no overflow, no zero norm)."""


class PlanParticipant(FileModel):
    """Who the plan is for: a built-in name, or a participant file (its path as given)."""

    name: Name
    file: Source | None = None


class ArmAngles(FileModel):
    """The four arm angles [deg] the person holds."""

    shoulder_x: Angle
    shoulder_y: Angle
    shoulder_z: Angle
    elbow: Angle


class PlanBase(FileModel):
    """The PR2's base: x, y [m], theta [rad] in the person frame."""

    x: bounded(-20.0, 20.0, unit="m")
    y: bounded(-20.0, 20.0, unit="m")
    theta: bounded(-100.0, 100.0, unit="rad")


class PlanWaypoint(FileModel):
    """One tool pose in the person frame."""

    label: Text = ""
    position: Vec3
    quaternion_wxyz: UnitQuaternionWxyz


class PlanSubtask(FileModel):
    """One subtask: the arm, its pose, the robot's configuration and the tool's path."""

    model_config = ConfigDict(extra="allow", frozen=True)

    arm: Literal["left", "right"]
    subtask: Literal["forearm", "upper_arm", "whole_arm"]
    arm_angles_deg: ArmAngles
    base: PlanBase
    torso: bounded(-20.0, 20.0, unit="m")
    waypoints: Annotated[list[PlanWaypoint], Field(min_length=2, max_length=MAX_WAYPOINTS)]
    feasible: Annotated[bool, Strict()]


class ParticipantDigest(FileModel):
    """The participant the plan was made for: name, digest of the parsed file
    (:func:`taskcentric.digest.digest`), and its canonical form (to say what changed)."""

    name: Name
    file: Source | None = None
    digest: Digest
    content: dict[str, Any] | None = None


class ModelDigest(FileModel):
    """The feasibility model the optimizer asked (None digest: none, a hand-made plan)."""

    digest: Digest | None
    file: Source | None = Field(None, description="the label file; null: the shipped one")
    rule: Text = ""
    margin_deg: bounded(0.0, 180.0, unit="deg") = 0.0


class CodeRecord(FileModel):
    """The code that made the plan."""

    package: Name = "taskcentric"
    version: Name
    commit: Text = ""


class MadeFor(FileModel):
    """What a plan was made for, and the digest of each subtask as written."""

    participant: ParticipantDigest
    feasibility_model: ModelDigest
    code: CodeRecord
    subtasks: Annotated[list[Digest], Field(min_length=1, max_length=MAX_SUBTASKS)]


class PlanFile(FileModel):
    """A dressing plan: the subtasks in execution order, and what it was made for."""

    model_config = ConfigDict(extra="allow", frozen=True)

    format: Literal["taskcentric-dressing-plan/1"]
    participant: PlanParticipant
    subtasks: Annotated[list[PlanSubtask], Field(min_length=1, max_length=MAX_SUBTASKS)]
    feasible: Annotated[bool, Strict()] | None = None
    made_for: MadeFor | None = Field(
        None, description="written by `dressing plan`; `dressing simulate` refuses a plan "
        "without it")
    seed: Annotated[int, Strict(), Field(ge=0, lt=2**32)] | None = None
    total_score: Finite | None = None
