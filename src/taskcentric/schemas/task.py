"""The task file schema (see :mod:`taskcentric.tasks.spec` for the format and frames)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, Strict, ValidationInfo, field_validator, model_validator

from taskcentric.schemas.common import (
    FileModel,
    Name,
    Pair,
    Quaternion,
    Text,
    bounded,
    expected_name,
    one_of,
    vec,
)

CONVENTIONS = ("taskcentric", "original_journal", "original_mannequin")
MAX_GOAL_DISTANCE_M = 2.0  # a goal is near the body part it is given in
MAX_GOALS = 10_000

GoalCoordinate = bounded(-MAX_GOAL_DISTANCE_M, MAX_GOAL_DISTANCE_M, unit="m")


def body_frames() -> tuple[str, ...]:
    from taskcentric.models.human import FRAMES

    return tuple(FRAMES)


def parameter_joints() -> tuple[str, ...]:
    """Joint names a task constraint ``<object>/<joint>`` may name (any furniture type)."""
    from taskcentric.models.room import OBJECT_TYPES

    return tuple(sorted({j for t in OBJECT_TYPES.values() for j in t.joints}))


def _constraint_name(name: str) -> str:
    joints = parameter_joints()
    obj, _, joint = name.partition("/")
    if not obj or joint not in joints:
        valid = [f"{obj or 'bed'}/{j}" for j in joints]
        raise ValueError("a parameter <object>/<joint>, " + expected_name(name, valid))
    return name


ConstraintName = Annotated[str, Strict(), AfterValidator(_constraint_name)]


class Goal(FileModel):
    """One goal pose of the gripper tool frame, in a body frame of the person."""

    frame: str = Field(description="the body frame the goal is given in",
                       json_schema_extra={"enum": list(body_frames())})
    position: vec(3, GoalCoordinate) = Field(description="[x, y, z] in that frame [m]")
    quaternion_xyzw: Quaternion = Field(
        default=[0.0, 0.0, 0.0, 1.0],
        description="orientation of the tool frame (x = approach axis), [x, y, z, w]")
    convention: Literal["taskcentric", "original_journal", "original_mannequin"] = Field(
        default="taskcentric", description="the frame convention the numbers are written in")

    @field_validator("frame")
    @classmethod
    def _frame(cls, v: str) -> str:
        return one_of(v, body_frames(), "a body frame:")


class Constraint(FileModel):
    """Bounds a task imposes on one parameter, in [m or rad] or in degrees."""

    bounds: Pair | None = Field(default=None, description="[lo, hi] [m or rad]")
    bounds_deg: Pair | None = Field(default=None, description="[lo, hi] [deg]")

    @model_validator(mode="after")
    def _one(self) -> Constraint:
        if (self.bounds is None) == (self.bounds_deg is None):
            raise ValueError("exactly one of 'bounds' [lo, hi] or 'bounds_deg' [lo, hi]")
        return self


class TaskFile(FileModel):
    """A task: goal poses of the gripper around the person's body."""

    name: Name = Field(description="the task's name, e.g. wiping_mouth")
    title: Name | None = Field(default=None, description="a title for figures")
    arm: Literal["left", "right"] = Field(default="left", description="the arm doing the task")
    description: Text = ""
    source: Text | None = Field(default=None, description="where the goals come from")
    goals: list[Goal] = Field(min_length=1, max_length=MAX_GOALS)
    weights: list[bounded(0.0, 1e6)] | None = Field(
        default=None, description="one weight >= 0 per goal (default equal); normalized")
    constraints: dict[ConstraintName, Constraint] = Field(
        default_factory=dict,
        description="parameter bounds the task needs, e.g. bed/head_rest: {bounds_deg: [55, 75]}")

    @field_validator("weights")
    @classmethod
    def _weights(cls, v: list[float] | None, info: ValidationInfo) -> list[float] | None:
        goals = info.data.get("goals")
        if v is not None:
            if goals is not None and len(v) != len(goals):
                raise ValueError(f"one weight per goal ({len(goals)} numbers, got {len(v)})")
            if sum(v) <= 0:
                raise ValueError("numbers >= 0, not all zero")
        return v
