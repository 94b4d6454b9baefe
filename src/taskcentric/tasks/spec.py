"""Task files: goal poses of the gripper tool frame relative to the person's body frames.

A task file (YAML)::

    name: wiping_mouth
    title: Wiping Mouth
    arm: left                       # left | right
    goals:
      - frame: head                 # a body frame of taskcentric.models.human.FRAMES
        position: [0.15, 0.0, -0.065]          # [m] in that frame
        quaternion_xyzw: [0, 0, 1, 0]          # orientation of the tool frame
        convention: taskcentric     # or original_journal / original_mannequin
    weights: [1, 1, 1]              # optional, default equal (1/N each)
    constraints:                    # optional bounds a task imposes on parameters
      bed/head_rest: {bounds_deg: [55, 75]}

The tool frame is the gripper tool frame: x is the approach axis (out of the
gripper), y the axis the fingers open along. The original goal tables
(hrl-assistive) put the approach on the goal's x axis too, so goal rotations
copy over unchanged (the original's ``goal_B_gripper`` rotation maps onto
OpenRAVE's end-effector frame, whose z is the tool frame's x).

Frame conventions and the conversion (``convention:``):

* ``taskcentric``: the numbers are in this project's body frames.
* ``original_journal``: the TOC journal human model (original_system.md §1.1).
  Its head, arm and forearm frames have the same axes as ours, and its
  thigh (``quad``) and knee (``calf``) links are tilted about their z axis
  relative to the limb axes our frames follow: by atan2(0.11044, 0.41218)
  = 15.0 deg (the thigh link's offset to the knee) and atan2(0.03188, 0.41279)
  = 4.4 deg (the calf link's offset to the foot). Those two are rotated.
* ``original_mannequin``: the box/cylinder models of the bedside system
  (§1.4), where every frame has x out of the body (up, when lying flat) and z
  toward the head. Converted by the fixed rotation between those axes and ours.

In both cases the frame origins are the same anatomical points (head centre,
shoulder, elbow, hip, knee, ankle). ``SUPINE_AXES`` gives every frame's axes in
the world when the person lies on a flat bed; a test checks the model against it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache, cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import UnknownNameError
from taskcentric.fileio import SMALL_FILE_BYTES, load_yaml, read_yaml
from taskcentric.schemas.common import validate
from taskcentric.schemas.task import CONVENTIONS, TaskFile
from taskcentric.spatial import make_transform, matrix_to_quat_xyzw, quat_xyzw_to_matrix, rot_z

# Columns are the frame's x, y, z axes in the world for a person lying supine on a
# flat bed (head toward -x, face up +z, left side +y).
_HEADLIKE = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=float)  # x=+z, y=+y, z=-x
_LIMB = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)  # x=+x, y=+z, z=-y
_KNEE = np.array([[-1, 0, 0], [0, 0, 1], [0, 1, 0]], dtype=float)  # x=-x, y=+z, z=+y
_FOOT = _HEADLIKE  # x toward the toes (+z), y=+y (left), z=-x (toward the head)

SUPINE_AXES: dict[str, NDArray[np.float64]] = {
    "head": _HEADLIKE,
    "mouth": _HEADLIKE,
    "forehead": _HEADLIKE,
    "chest": _HEADLIKE,
    "eye_left": _HEADLIKE,
    "eye_right": _HEADLIKE,
    **{
        f"{seg}_{side}": _LIMB
        for seg in ("upper_arm", "forearm", "hand", "thigh", "shin")
        for side in ("left", "right")
    },
    "knee_left": _KNEE,
    "knee_right": _KNEE,
    "foot_left": _FOOT,
    "foot_right": _FOOT,
}

THIGH_TILT = float(np.arctan2(0.11044, 0.41218))
CALF_TILT = float(np.arctan2(0.03188, 0.41279))
_MANNEQUIN = _HEADLIKE  # x out of the body, z toward the head, for every frame
# The mannequin's leg box is 0.16 m thick at 1.755 m (original_system.md §2.2), so
# its top is 0.08 m above the ankle's axis, and the goal 0.04 m above that. Our
# foot's top (the toes, supine) lies foot_length - heel above the ankle: 0.221 m for
# the 50th-percentile male, 0.251 m at 1.95 m stature (foot length scales with it).
# The rise keeps the original's 4 cm (0.12 - 0.08) above the toes up to 1.95 m (7 cm
# at 1.75 m): 0.251 - 0.080. (With 0.221 - 0.080, Henry's 1.90 m feet kept 1.7 cm, less than the
# optimization model's 1.2x longer feet: TOC reached neither foot.)
MANNEQUIN_FOOT_RISE = 0.251 - 0.080


def ours_R_original(frame: str, convention: str) -> NDArray[np.float64]:
    """Rotation taking coordinates in the original frame into ours, ``(3, 3)``."""
    if convention == "taskcentric":
        return np.eye(3)
    if convention == "original_journal":
        if frame.startswith("thigh_"):
            return rot_z(-THIGH_TILT)
        if frame.startswith("knee_"):
            return rot_z(-CALF_TILT)
        return np.eye(3)
    if convention == "original_mannequin":
        return SUPINE_AXES[frame].T @ _MANNEQUIN
    raise UnknownNameError("goal convention", convention, CONVENTIONS)


def ours_offset_original(frame: str, convention: str) -> NDArray[np.float64]:
    """Translation [m], in our frame, added to a converted goal's position (see above)."""
    if convention == "original_mannequin" and frame.startswith("foot_"):
        return np.array([MANNEQUIN_FOOT_RISE, 0.0, 0.0])
    return np.zeros(3)


@dataclass(frozen=True)
class TaskGoal:
    """One goal: ``frame_T_tool`` in body frame ``frame``; position [m], quaternion xyzw."""

    frame: str
    position: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]

    def matrix(self) -> NDArray[np.float64]:
        """``frame_T_goal`` ``(4, 4)`` (computed once)."""
        return self._matrix

    @cached_property
    def _matrix(self) -> NDArray[np.float64]:
        T = make_transform(self.position, quat_xyzw_to_matrix(self.quaternion_xyzw))
        T.setflags(write=False)
        return T


@dataclass(frozen=True)
class TaskSpec:
    name: str
    title: str
    goals: tuple[TaskGoal, ...]
    weights: tuple[float, ...]
    arm: str = "left"
    description: str = ""
    constraints: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)
    source: str = ""

    @property
    def n_goals(self) -> int:
        return len(self.goals)

    @property
    def frames(self) -> tuple[str, ...]:
        return tuple(g.frame for g in self.goals)


def _tasks_dir():
    return resources.files("taskcentric") / "data" / "tasks"


def list_tasks() -> list[str]:
    """Names of the built-in tasks."""
    return sorted(p.name[:-5] for p in _tasks_dir().iterdir() if p.name.endswith(".yaml"))


def load_task(name_or_path: str) -> TaskSpec:
    """A built-in task by name, or a user's task file by path (validated)."""
    return _load_task_cached(str(name_or_path))


@cache
def _load_task_cached(name_or_path: str) -> TaskSpec:
    if name_or_path.endswith((".yaml", ".yml")) or "/" in name_or_path:
        path = Path(name_or_path)
        src = str(path)
        d = read_yaml(path, kind="task file", max_bytes=SMALL_FILE_BYTES)
    else:
        if name_or_path not in list_tasks():
            raise UnknownNameError("task", name_or_path, list_tasks())
        src = f"<built-in task {name_or_path}>"
        d = load_yaml((_tasks_dir() / f"{name_or_path}.yaml").read_text(), src)
    return parse_task(d, src)


def parse_task(d: object, src: str = "<task>") -> TaskSpec:
    """Validate a task mapping (as read from YAML) into a :class:`TaskSpec`.

    Raises:
        InvalidInputError: the first problem, naming ``src``, the field path
            (``goals[3].quaternion_xyzw``), the value and what would be valid.
    """
    f = validate(TaskFile, d, src)
    goals = []
    for g in f.goals:
        quat = np.array(g.quaternion_xyzw, dtype=float)
        R = ours_R_original(g.frame, g.convention)
        pos = R @ np.array(g.position, dtype=float) + ours_offset_original(g.frame, g.convention)
        rot = R @ quat_xyzw_to_matrix(quat / np.linalg.norm(quat))
        goals.append(
            TaskGoal(
                g.frame,
                tuple(float(x) for x in pos),
                tuple(float(x) for x in matrix_to_quat_xyzw(rot)),
            )
        )
    if f.weights is None:
        w = tuple(1.0 / len(goals) for _ in goals)
    else:
        total = float(sum(f.weights))
        w = tuple(float(x) / total for x in f.weights)
    constraints: dict[str, dict[str, tuple[float, float]]] = {}
    for pname, c in f.constraints.items():
        lo, hi = np.radians(c.bounds_deg) if c.bounds is None else c.bounds
        constraints[pname] = {"bounds": (float(lo), float(hi))}
    return TaskSpec(
        name=f.name,
        title=f.title or f.name,
        goals=tuple(goals),
        weights=w,
        arm=f.arm,
        description=f.description,
        constraints=constraints,
        source=f.source or src,
    )
