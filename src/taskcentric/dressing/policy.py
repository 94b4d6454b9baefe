"""The sleeve-pulling trajectory policy (dissertation §4.3.4, original_system.md §9).

The tool moves along straight segments through waypoints given in frames at the
base of each link (X along the link toward its distal end, Y parallel to the
ground, Z = X x Y, away from the ground): ``(0.1, 0, 0.1)`` from the hand,
``(-0.03, 0, 0.1)`` from the forearm (3 cm past the elbow), ``(-0.05, 0, 0.1)``
from the upper arm (5 cm past the shoulder) and ``(0, 0, 0.1)`` from the
shoulder (above it, X made horizontal). The offset ``(y, z)`` = (0, 0.10) m is
the tool's offset from the limb's axis (the original's ``get_best_traj_offset``);
Fig. 4.4 varies it.

Our start point is measured from the fingertip (the fist sphere's far side),
not the wrist: the original's "(0.1, 0, 0.1) from the hand" sits 4.2 cm beyond
its hand-tip frame, and a tool that starts over the fist would start with the
sleeve already on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from taskcentric.dressing.arm import ArmGeometry, link_frame

Subtask = Literal["forearm", "upper_arm", "whole_arm"]
SUBTASKS: tuple[str, ...] = ("forearm", "upper_arm", "whole_arm")
DEFAULT_OFFSET = (0.0, 0.10)
"""The tool's (y, z) offset from the limb's axis [m] (the original's best offset)."""
START_BEYOND_FINGERTIP = 0.10
PAST_ELBOW = 0.03
PAST_SHOULDER = 0.05
ABOVE_SHOULDER = 0.10


@dataclass(frozen=True)
class Waypoint:
    """A tool pose: position (3,) [m] and ``person_R_tool`` (3, 3) in the person frame;
    ``label`` says where it is (start, elbow, shoulder, above_shoulder)."""

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    label: str


@dataclass(frozen=True)
class Trajectory:
    """The tool's waypoints for one subtask; the tool moves in straight lines between them."""

    waypoints: tuple[Waypoint, ...]
    subtask: str
    offset: tuple[float, float]

    @property
    def length(self) -> float:
        """Path length [m]."""
        p = np.stack([w.position for w in self.waypoints])
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    def sample(self, spacing: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Positions (n, 3) [m] and quaternions (n, 4) ``wxyz`` every ``spacing`` [m]
        along the path (first and last waypoints included)."""
        pts = np.stack([w.position for w in self.waypoints])
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s_knots = np.concatenate([[0.0], np.cumsum(seg)])
        n = max(2, int(np.ceil(s_knots[-1] / spacing)) + 1)
        s = np.linspace(0.0, s_knots[-1], n)
        return self.at(s, s_knots)

    def at(self, s: NDArray[np.float64], s_knots: NDArray[np.float64] | None = None
           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Positions (n, 3) and quaternions ``wxyz`` (n, 4) at arc lengths ``s`` [m]."""
        pts = np.stack([w.position for w in self.waypoints])
        if s_knots is None:
            seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            s_knots = np.concatenate([[0.0], np.cumsum(seg)])
        s = np.clip(np.asarray(s, float), 0.0, s_knots[-1])
        # repeated knots (a zero-length segment) would break interpolation
        keep = np.concatenate([[True], np.diff(s_knots) > 1e-9])
        k, p = s_knots[keep], pts[keep]
        rots = Rotation.from_matrix(np.stack([w.rotation for w in self.waypoints])[keep])
        if len(k) == 1:
            pos = np.repeat(p, len(s), axis=0)
            q = np.repeat(rots.as_quat()[None], len(s), axis=0)
        else:
            pos = np.column_stack([np.interp(s, k, p[:, i]) for i in range(3)])
            q = Slerp(k, rots)(s).as_quat()
        return pos, q[:, [3, 0, 1, 2]]


def _offset_point(origin: NDArray, R: NDArray, x: float, offset: tuple[float, float]
                  ) -> NDArray[np.float64]:
    return origin + R @ np.array([x, offset[0], offset[1]])


def sleeve_trajectory(arm: ArmGeometry, subtask: Subtask = "forearm",
                      offset: tuple[float, float] = DEFAULT_OFFSET,
                      start_beyond_fingertip: float = START_BEYOND_FINGERTIP) -> Trajectory:
    """The policy's tool waypoints for ``subtask`` on the posed ``arm``.

    Args:
        arm: the posed arm (person frame).
        subtask: "forearm" (start -> 3 cm past the elbow), "upper_arm" (3 cm past the
            elbow -> 5 cm past the shoulder -> above the shoulder) or "whole_arm"
            (all four waypoints).
        offset: the tool's (y, z) offset from the limb's axis [m], in each link's frame.
        start_beyond_fingertip: where the pull starts beyond the fingertip [m].
    """
    from taskcentric.errors import UnknownNameError

    if subtask not in SUBTASKS:
        raise UnknownNameError("subtask", str(subtask), SUBTASKS)
    R_fa = link_frame(arm.forearm_axis)
    R_ua = link_frame(arm.upper_arm_axis, forward=arm.forearm_axis)
    horiz = arm.upper_arm_axis * np.array([1.0, 1.0, 0.0])
    if np.linalg.norm(horiz) < 1e-6:
        horiz = arm.forearm_axis * np.array([1.0, 1.0, 0.0])
    R_sh = link_frame(horiz if np.linalg.norm(horiz) > 1e-6 else np.array([1.0, 0.0, 0.0]))
    off = (float(offset[0]), float(offset[1]))
    start = Waypoint(_offset_point(arm.fingertip, R_fa, start_beyond_fingertip, off), R_fa,
                     "start")
    elbow = Waypoint(_offset_point(arm.elbow, R_fa, -PAST_ELBOW, off), R_fa, "elbow")
    shoulder = Waypoint(_offset_point(arm.shoulder, R_ua, -PAST_SHOULDER, off), R_ua, "shoulder")
    above = Waypoint(arm.shoulder + R_sh @ np.array([0.0, off[0], ABOVE_SHOULDER]), R_sh,
                     "above_shoulder")
    wps = {"forearm": (start, elbow), "upper_arm": (elbow, shoulder, above),
           "whole_arm": (start, elbow, shoulder, above)}[subtask]
    return Trajectory(wps, subtask, off)


def target_arc_length(arm: ArmGeometry, subtask: Subtask) -> float:
    """How far from the fingertip [m] the sleeve's armhole must reach for ``subtask``:
    the elbow (forearm) or the shoulder (upper arm, whole arm)."""
    d = arm.dims
    to_elbow = d.hand_length + d.fist_radius + d.forearm_length
    return to_elbow if subtask == "forearm" else to_elbow + d.upper_arm_length
