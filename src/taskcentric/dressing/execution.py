"""Validation of a dressing plan: its execution in cloth simulation, with the §9 controller.

A plan (``plan.json`` of ``taskcentric dressing plan``, format
:data:`PLAN_FORMAT`) is run on its participant's model, with the body and the
wheelchair in the scene and the default cloth (:class:`ClothParams`). One
*trial*:

* for each arm of the plan, in the plan's order, one continuous cloth
  simulation of that arm's sleeve through its subtasks in order (the two
  sleeves are simulated separately; the garment's shoulder-to-shoulder stretch
  between them is not simulated: it is the planner's geometric constraint,
  :func:`taskcentric.dressing.garment.stretch_excess`);
* the person holds the subtask's arm pose; for a second subtask the arm moves
  from where it is to the new pose over :data:`ARM_TRANSITION_S` while the tool
  holds its place (waypoint tracking paused; the distance loop below still keeps
  it off the arm, along its Z: an arm rising into a still tool would hit it);
* involuntary arm motion of ``S`` degrees (:class:`ArmDrift`): during each
  subtask each of the four arm angles drifts smoothly (a random ramp plus a slow
  sway, seeded per trial) within +-S deg of the planned value; the arm's capsules
  are mocap bodies that follow (``build_scene(..., movable_arm=True)``);
* the robot's tool follows the plan's tool waypoints (person frame) with the
  execution controller of ``toorad_dressing_pr2.py`` (original_system.md §9,
  dissertation §4.4.3; :class:`ControllerParams`): a PD-type update on the
  waypoint error in the tool frame, the next waypoint when within 2 cm, the
  speed limited to ``ClothParams.speed``; a distance sensor (capacitive in the
  original; here the distance from the tool's box to the nearest arm capsule's
  surface, with Gaussian noise) replaces the error along the tool's Z (the
  link's Z, away from the arm) by ``target - distance`` capped at +-5 cm
  (:func:`distance_correction`), so the tool keeps about 5 cm from the arm; it
  acts while the reading is within the sensor's 10 cm range and the tool is
  over the limb (between the fingertip and the shoulder joint: not on the lift
  over the shoulder); a force stop ends the trial when the net contact force of
  the cloth on the arm reaches ``ClothParams.force_stop`` (10 N). The original's
  "start when <= 0.0545 m" was the task's start trigger (the person brought the
  hand within about 5 cm of the sensor, dissertation §4.4.4); a trial here simply
  starts. Holding the loop back until a reading of 5.45 cm
  (``ControllerParams(engage_distance=0.0545)``) engages it late when the arm has
  sagged below the plan, and the sleeve can ride over the fist (seen at 5 deg).

The tool is driven directly, as a mocap body: the PR2's base, torso and joint
path of the plan are not used (the PR2's arm tracking is not simulated; the
planner checked that the arm can reach the waypoints). The tool's box hitting
the arm ends the run as ``caught`` (``tool_collision``). Each subtask's outcome
follows :mod:`taskcentric.dressing.outcome` on the arm where it is at the end of
the subtask (the armhole around the arm up to the subtask's target); a trial
succeeds when every subtask of every arm succeeds. A failed subtask ends the
trial (the rest are ``not_run``).

Trials run in parallel processes (one BLAS thread each); trial ``i`` draws its
randomness from ``SeedSequence([seed, i])``, so the same seed gives the same
results whatever the number of workers.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.arm import DOF_BOUNDS_DEG, DOF_NAMES, SIDES, ArmGeometry
from taskcentric.dressing.cloth import (
    ClothParams,
    PullScene,
    arm_contact_force,
    build_scene,
    frame_now,
    rings_now,
    set_arm_pose,
)
from taskcentric.dressing.garment import GownSpec
from taskcentric.dressing.outcome import classify, dressed_length, ring_placement
from taskcentric.dressing.participant import Participant, load_participant
from taskcentric.dressing.policy import SUBTASKS, Trajectory, Waypoint, target_arc_length
from taskcentric.errors import InvalidInputError, UnknownNameError

PLAN_FORMAT = "taskcentric-dressing-plan/1"
ARM_TRANSITION_S = 1.5
"""The arm moves from one subtask's pose to the next over this long [s] (tool still)."""
MAX_ARM_MOTION_DEG = 45.0
MAX_TRIALS = 10000


# ------------------------------------------------------------------------------ the plan


@dataclass(frozen=True)
class PlannedSubtask:
    """One subtask of a plan as execution uses it.

    Attributes:
        arm: "left" or "right"; subtask: "forearm", "upper_arm" or "whole_arm".
        q_deg: the arm angles the person holds (:data:`DOF_NAMES`) [deg].
        waypoints: the tool's poses in the person frame (position [m], ``person_R_tool``).
    """

    arm: str
    subtask: str
    q_deg: tuple[float, float, float, float]
    waypoints: tuple[Waypoint, ...]


@dataclass(frozen=True)
class ExecutionPlan:
    """A parsed plan: the participant and the subtasks in execution order."""

    participant: Participant
    subtasks: tuple[PlannedSubtask, ...]
    source: str = "plan"

    def arms(self) -> list[tuple[str, list[PlannedSubtask]]]:
        """Each arm in the plan's order (of first appearance) with its subtasks in order."""
        order: list[str] = []
        for s in self.subtasks:
            if s.arm not in order:
                order.append(s.arm)
        return [(a, [s for s in self.subtasks if s.arm == a]) for a in order]


def _quat_wxyz_to_matrix(q: Sequence[float]) -> NDArray[np.float64]:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, float) / np.linalg.norm(q))
    return m.reshape(3, 3)


def _matrix_to_quat_wxyz(R: NDArray[np.float64]) -> NDArray[np.float64]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).ravel())
    return q


def _finite(x: Any) -> bool:
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:  # an integer too large for a float
        return False


def _finite_list(v: Any, n: int) -> bool:
    return isinstance(v, list) and len(v) == n and all(_finite(x) for x in v)


def _quaternion_ok(q: list[float]) -> bool:
    """A finite, non-zero quaternion whose norm does not overflow."""
    m = max(abs(float(x)) for x in q)
    return 0.0 < m < 1e150 and float(np.linalg.norm(np.asarray(q, float) / m)) * m > 1e-6


def check_format(plan: Any, source: str = "plan") -> None:
    """Refuse anything but a JSON object of format :data:`PLAN_FORMAT`."""
    if not isinstance(plan, dict):
        raise InvalidInputError("plan", type(plan).__name__,
                                f"a JSON object in the format {PLAN_FORMAT!r}", source=source)
    if plan.get("format") != PLAN_FORMAT:
        raise InvalidInputError("format", plan.get("format"), repr(PLAN_FORMAT)
                                + " (a plan written by `taskcentric dressing plan`)",
                                source=source)


def parse_plan(plan: dict, source: str = "plan", base_dir: Path | None = None) -> ExecutionPlan:
    """Check a plan dict (format :data:`PLAN_FORMAT`) and load its participant.

    Args:
        plan: the contents of ``plan.json``.
        source: where it came from, for messages.
        base_dir: a relative participant file is looked for here too (the plan's folder).

    Raises:
        InvalidInputError: a field missing or with a bad value (named, with what is valid).
        UnknownNameError, ModelFileError: the participant cannot be loaded.
    """
    check_format(plan, source)
    who = plan.get("participant")
    if not isinstance(who, dict) or not (isinstance(who.get("file"), str)
                                         or isinstance(who.get("name"), str)):
        raise InvalidInputError("participant", who, '{"name": str, "file": str or null}',
                                source=source)
    ref = who.get("file") or who["name"]
    if who.get("file") and base_dir is not None and not Path(ref).is_absolute() \
            and not Path(ref).exists() and (base_dir / ref).exists():
        ref = str(base_dir / ref)
    try:
        person = load_participant(ref)
    except UnknownNameError as e:
        raise UnknownNameError("participant.name", ref, e.choices or (), source=source) from None
    subs = plan.get("subtasks")
    if not isinstance(subs, list) or not subs:
        raise InvalidInputError("subtasks", subs, "a non-empty list of subtasks in execution "
                                "order", source=source)
    out: list[PlannedSubtask] = []
    for i, s in enumerate(subs):
        at = f"subtasks[{i}]"
        if not isinstance(s, dict):
            raise InvalidInputError(at, s, "an object with arm, subtask, arm_angles_deg, "
                                    "waypoints", source=source)
        if s.get("arm") not in SIDES:
            raise InvalidInputError(f"{at}.arm", s.get("arm"), source=source, choices=SIDES)
        if s.get("subtask") not in SUBTASKS:
            raise InvalidInputError(f"{at}.subtask", s.get("subtask"), source=source,
                                    choices=SUBTASKS)
        ang = s.get("arm_angles_deg")
        if not isinstance(ang, dict) or not all(_finite_list([ang.get(n)], 1) for n in DOF_NAMES):
            raise InvalidInputError(f"{at}.arm_angles_deg", ang, "an object with finite "
                                    + ", ".join(DOF_NAMES) + " [deg]", source=source)
        q = tuple(float(ang[n]) for n in DOF_NAMES)
        for n, v in zip(DOF_NAMES, q, strict=True):
            lo, hi = DOF_BOUNDS_DEG[n]
            if not lo <= v <= hi:
                raise InvalidInputError(f"{at}.arm_angles_deg.{n}", v,
                                        f"an angle in [{lo:g}, {hi:g}] deg", source=source)
        wps = s.get("waypoints")
        if not isinstance(wps, list) or len(wps) < 2:
            raise InvalidInputError(f"{at}.waypoints", wps if not isinstance(wps, list)
                                    else f"{len(wps)} waypoints", "at least 2 tool waypoints",
                                    source=source)
        parsed = []
        for k, w in enumerate(wps):
            if not isinstance(w, dict) or not _finite_list(w.get("position"), 3) \
                    or not _finite_list(w.get("quaternion_wxyz"), 4) \
                    or not _quaternion_ok(w["quaternion_wxyz"]):
                raise InvalidInputError(f"{at}.waypoints[{k}]", w, '{"position": [x, y, z] m, '
                                        '"quaternion_wxyz": [w, x, y, z] (non-zero)}',
                                        source=source)
            parsed.append(Waypoint(np.asarray(w["position"], float),
                                   _quat_wxyz_to_matrix(w["quaternion_wxyz"]),
                                   str(w.get("label", ""))))
        out.append(PlannedSubtask(s["arm"], s["subtask"], q, tuple(parsed)))  # type: ignore[arg-type]
    return ExecutionPlan(person, tuple(out), source)


# ------------------------------------------------------------------------- the controller


@dataclass(frozen=True)
class ControllerParams:
    """The execution controller (original_system.md §9, ``toorad_dressing_pr2.py``).

    Attributes:
        period: control period [s] (the original ran at 20 Hz).
        kp: proportional gain on the tool-frame error [1/s] (commanded velocity per metre).
        kd: derivative gain [-] (velocity per metre per second of error change).
        waypoint_tolerance: next waypoint when within this [m] (the original: 2 cm).
        distance_target: the tool's distance from the arm the sensor keeps [m] (5 cm).
        distance_cap: the distance error is capped at +- this [m] (5 cm).
        sensor_range: readings beyond this are out of range: no correction [m] (10 cm).
        engage_distance: the distance loop starts once a reading is at most this [m]
            (default: the sensor's range, i.e. at once; see the module docstring).
        sensor_noise: standard deviation of the reading's Gaussian noise [m].
        max_turn_rate: the tool's orientation turns toward the waypoint's at most this
            fast [deg/s].
        time_slack: a subtask ends unfinished after ``2 * path / speed + time_slack`` [s].
        lateral_tracking: also follow the arm across the tool (the tool's Y): while the
            distance loop acts, the waypoint's Y error gets the limb's shift across the tool
            from where the plan put it, read (with ``lateral_noise``) as an electrode
            array's estimate of the limb's position would give it (capacitive arm tracking
            for dressing, Erickson et al., ICRA 2018). A design under test for the model
            gap; off in the plans' validation and the study.
        lateral_noise: the lateral reading's Gaussian noise [m].
    """

    period: float = 0.02
    kp: float = 5.0
    kd: float = 0.05
    waypoint_tolerance: float = 0.02
    distance_target: float = 0.05
    distance_cap: float = 0.05
    sensor_range: float = 0.10
    engage_distance: float = 0.10
    sensor_noise: float = 0.002
    max_turn_rate: float = 90.0
    time_slack: float = 5.0
    lateral_tracking: bool = False
    lateral_noise: float = 0.01


def distance_correction(measured: float | None, target: float = 0.05, cap: float = 0.05
                        ) -> float:
    """The controller's error along the tool's Z axis (away from the arm) [m] for a
    distance reading ``measured`` [m]: ``target - measured`` capped at +-``cap``; 0 for no
    reading (out of range). Positive moves the tool away from the arm."""
    if measured is None or not math.isfinite(measured):
        return 0.0
    return float(min(cap, max(-cap, target - measured)))


def tool_velocity(error_tool: NDArray[np.float64], previous: NDArray[np.float64] | None,
                  c: ControllerParams, speed: float) -> NDArray[np.float64]:
    """The PD-type update: commanded tool velocity (3,) [m/s] in the tool frame from the
    tool-frame error (3,) [m] and the previous control tick's error (None after a
    waypoint switch), its norm limited to ``speed`` [m/s]."""
    v = c.kp * error_tool
    if previous is not None:
        v = v + c.kd * (error_tool - previous) / c.period
    n = float(np.linalg.norm(v))
    return v * (speed / n) if n > speed else v


def _axis_projection(p: NDArray[np.float64], arm: ArmGeometry
                     ) -> tuple[NDArray[np.float64], float, float]:
    """The point of the arm's axis (fingertip to shoulder) nearest ``p``, its arc length
    from the fingertip [m] and the axis's whole length [m]."""
    poly = arm.polyline()
    best, q_best, s_best, s0 = math.inf, poly[0], 0.0, 0.0
    for a, b in zip(poly[:-1], poly[1:], strict=True):
        ab = b - a
        L = float(np.linalg.norm(ab))
        t = min(max(float(np.dot(p - a, ab)) / (L * L), 0.0), 1.0) if L > 0 else 0.0
        q = a + t * ab
        d = float(np.linalg.norm(p - q))
        if d < best:
            best, q_best, s_best = d, q, s0 + t * L
        s0 += L
    return q_best, s_best, s0


def _nearest_on_axis(p: NDArray[np.float64], arm: ArmGeometry) -> NDArray[np.float64]:
    """The point of the arm's axis (fingertip to shoulder) nearest ``p``."""
    return _axis_projection(p, arm)[0]


def _over_limb(p: NDArray[np.float64], arm: ArmGeometry, margin: float = 0.01) -> bool:
    """The point ``p`` projects onto the arm's axis strictly between the fingertip and the
    shoulder joint (more than ``margin`` [m] from either end)."""
    _, s, length = _axis_projection(p, arm)
    return margin < s < length - margin


def _turn_toward(R: NDArray[np.float64], R_goal: NDArray[np.float64], max_angle: float
                 ) -> NDArray[np.float64]:
    """``R`` turned toward ``R_goal`` by at most ``max_angle`` [rad]."""
    from scipy.spatial.transform import Rotation

    rel = Rotation.from_matrix(R.T @ R_goal).as_rotvec()
    a = float(np.linalg.norm(rel))
    if a <= max_angle:
        return R_goal
    return R @ Rotation.from_rotvec(rel * (max_angle / a)).as_matrix()


# --------------------------------------------------------------------- involuntary motion


@dataclass(frozen=True)
class ArmDrift:
    """Involuntary motion of the four arm angles during one subtask.

    ``delta(t) = S * (0.6 * u * smoothstep(t / T) + 0.4 * sin(2 pi f t + phi))`` per
    angle [deg]: a random ramp to ``0.6 S u`` (``u`` in [-1, 1]) over ``T`` in [2, 6] s and a
    slow sway (``f`` in [0.05, 0.3] Hz), so ``|delta| <= S`` always.
    """

    amplitude_deg: float
    u: NDArray[np.float64]
    ramp_s: NDArray[np.float64]
    freq_hz: NDArray[np.float64]
    phase: NDArray[np.float64]

    @classmethod
    def draw(cls, amplitude_deg: float, rng: np.random.Generator) -> ArmDrift:
        return cls(float(amplitude_deg), rng.uniform(-1.0, 1.0, 4), rng.uniform(2.0, 6.0, 4),
                   rng.uniform(0.05, 0.3, 4), rng.uniform(0.0, 2 * math.pi, 4))

    def delta(self, t: float) -> NDArray[np.float64]:
        """The four angles' offsets [deg] at ``t`` [s] into the subtask."""
        if self.amplitude_deg == 0.0:
            return np.zeros(4)
        x = np.clip(t / self.ramp_s, 0.0, 1.0)
        ramp = x * x * (3.0 - 2.0 * x)
        sway = np.sin(2 * math.pi * self.freq_hz * t + self.phase)
        return self.amplitude_deg * (0.6 * self.u * ramp + 0.4 * sway)


_LO = np.array([DOF_BOUNDS_DEG[n][0] for n in DOF_NAMES])
_HI = np.array([DOF_BOUNDS_DEG[n][1] for n in DOF_NAMES])


def _clip_q(q: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.clip(q, _LO, _HI)


# -------------------------------------------------------------------------------- results


@dataclass(frozen=True)
class SubtaskRecord:
    """One subtask of one trial.

    Attributes:
        arm, subtask: which.
        outcome: "success", "caught", "missed" or "not_run" (an earlier subtask failed);
            ``reason`` the rule that decided (:mod:`taskcentric.dressing.outcome`).
        dressed_fraction: the arm's share dressed at the subtask's end; ``target_fraction``
            the subtask's share (1 = done).
        peak_force_n: the largest net force of the cloth on the arm during it [N].
        force_stopped, tool_collision: what ended it early, if anything.
        waypoints_reached: of ``waypoints``.
        max_drift_deg: the largest deviation of an arm angle from the plan during it [deg].
        min_distance_m: the smallest true tool-to-arm distance [m].
        sim_seconds: simulated time of the subtask (with the arm's transition) [s].
    """

    arm: str
    subtask: str
    outcome: str
    reason: str
    dressed_fraction: float = 0.0
    target_fraction: float = 0.0
    peak_force_n: float = 0.0
    force_stopped: bool = False
    tool_collision: bool = False
    waypoints_reached: int = 0
    waypoints: int = 0
    max_drift_deg: float = 0.0
    min_distance_m: float = math.inf
    sim_seconds: float = 0.0


@dataclass(frozen=True)
class TrialRecord:
    """One trial: its index and seed, the subtasks, whether it succeeded or was stopped."""

    index: int
    success: bool
    stopped: bool
    max_force_n: float
    subtasks: tuple[SubtaskRecord, ...]
    wall_seconds: float

    def as_dict(self) -> dict:
        d = asdict(self)
        for s in d["subtasks"]:
            s["min_distance_m"] = (round(s["min_distance_m"], 4)
                                   if math.isfinite(s["min_distance_m"]) else None)
        return d


@dataclass(frozen=True)
class ExecutionReport:
    """The result of :func:`simulate_plan`.

    Attributes:
        success_rate: share of trials in which every subtask succeeded.
        trials: how many were run; ``stops`` how many the force stop ended.
        max_force_n: the largest net force of the cloth on the arm over all trials [N].
        records: per trial, in index order.
        seconds: wall time of the run [s].
        arm_motion_deg, seed, workers: the inputs; participant: the plan's participant.
    """

    success_rate: float
    trials: int
    max_force_n: float
    stops: int
    records: tuple[TrialRecord, ...]
    seconds: float
    arm_motion_deg: float
    seed: int
    workers: int
    participant: str = ""
    cloth_params: dict = field(default_factory=dict)
    controller: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"success_rate": self.success_rate, "trials": self.trials,
                "max_force_n": round(self.max_force_n, 4), "stops": self.stops,
                "seconds": round(self.seconds, 2), "arm_motion_deg": self.arm_motion_deg,
                "seed": self.seed, "workers": self.workers, "participant": self.participant,
                "cloth_params": self.cloth_params, "controller": self.controller,
                "records": [r.as_dict() for r in self.records]}


# ----------------------------------------------------------------------------- simulation


class _ArmRun:
    """One arm's continuous cloth simulation through its subtasks."""

    def __init__(self, person: Participant, side: str, subtasks: list[PlannedSubtask],
                 p: ClothParams, c: ControllerParams, drift_rng: np.random.Generator,
                 noise_rng: np.random.Generator, arm_motion_deg: float, record_every: float,
                 force_hook: Callable[[float, float], float] | None = None,
                 gown: GownSpec | None = None) -> None:
        self.person, self.side, self.subtasks, self.p, self.c = person, side, subtasks, p, c
        self.noise_rng = noise_rng
        self.drifts = [ArmDrift.draw(arm_motion_deg, drift_rng) for _ in subtasks]
        first = subtasks[0]
        arm0 = person.pose(side, first.q_deg)  # type: ignore[arg-type]
        traj = Trajectory(first.waypoints, first.subtask, (0.0, 0.10))
        self.scene: PullScene = build_scene(arm0, traj, gown, params=p, participant=person,
                                            movable_arm=True)
        self.m = self.scene.model
        self.d = mujoco.MjData(self.m)
        self.tool_pos = first.waypoints[0].position.copy()
        self.tool_R = first.waypoints[0].rotation.copy()
        self.q = np.asarray(first.q_deg, float)
        self.planned = self.q.copy()
        self.planned_arm = arm0
        self.arm = arm0
        self.q_of_t: Callable[[float], NDArray[np.float64]] = lambda t: self.q
        self.record_k = int(round(record_every / p.timestep)) if record_every > 0 else 0
        self.frames: list[NDArray[np.float64]] = []
        self.frame_times: list[float] = []
        self.k = 0
        self.force_hook = force_hook
        self.engaged = False
        self.fromto = np.zeros(6)
        self._apply_tool()
        mujoco.mj_forward(self.m, self.d)

    def _apply_tool(self) -> None:
        self.d.mocap_pos[self.scene.tool_mocap] = self.tool_pos
        self.d.mocap_quat[self.scene.tool_mocap] = _matrix_to_quat_wxyz(self.tool_R)

    def _distance(self) -> float:
        """The true distance [m] from the tool's box to the nearest arm capsule's surface
        (negative: they overlap), at most 0.2."""
        best = 0.2
        for g in self.scene.arm_geoms:
            best = min(best, mujoco.mj_geomDistance(self.m, self.d, self.scene.tool_geom, int(g),
                                                    0.2, self.fromto))
        return float(best)

    def _step(self, count_force: bool, stat: dict) -> bool:
        """One physics step (the arm re-posed every ``check_every`` steps); False when the
        force stop fires or the cloth goes unstable."""
        p = self.p
        if self.k % p.check_every == 0:
            self.q = _clip_q(self.q_of_t(self.d.time))
            self.arm = self.person.pose(self.side, self.q)  # type: ignore[arg-type]
            set_arm_pose(self.scene, self.d, self.arm)
            if "max_drift" in stat:  # during a pull: how far the person is from the plan
                stat["max_drift"] = max(stat["max_drift"],
                                        float(np.abs(self.q - self.planned).max()))
        mujoco.mj_step(self.m, self.d)
        self.k += 1
        if self.record_k and self.k % self.record_k == 0:
            self.frames.append(frame_now(self.scene, self.d))
            self.frame_times.append(float(self.d.time))
        if self.k % p.check_every == 0:
            if not np.isfinite(self.d.qpos).all():
                stat["unstable"] = True
                return False
            f = float(np.linalg.norm(arm_contact_force(self.m, self.d, self.scene.arm_geoms)))
            if self.force_hook is not None:
                f = self.force_hook(float(self.d.time), f)
            if count_force:
                stat["peak"] = max(stat["peak"], f)
                if f >= p.force_stop:
                    stat["stopped"] = True
                    return False
        return True

    def _hold(self, seconds: float, count_force: bool, stat: dict) -> bool:
        for _ in range(int(round(seconds / self.p.timestep))):
            if not self._step(count_force, stat):
                return False
        return True

    def _track(self, wps: Sequence[Waypoint] | None, stat: dict, hold_s: float = 0.0) -> bool:
        """The controller: track the waypoints ``wps`` or, with ``wps`` None, hold the tool's
        place for ``hold_s`` [s] (the arm's transition: only the distance loop moves the
        tool, along its Z). False when the run must end (stop, collision, unstable)."""
        p, c = self.p, self.c
        if wps is not None:
            pts = np.stack([w.position for w in wps])
            path = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
            path += float(np.linalg.norm(pts[0] - self.tool_pos))
            t_end = self.d.time + 2.0 * path / p.speed + c.time_slack
        else:
            t_end = self.d.time + hold_s - 0.5 * p.timestep
        ctrl_k = max(1, int(round(c.period / p.timestep)))
        i, prev, v_world = 0, None, np.zeros(3)
        n_steps = 0
        while True:
            if n_steps % ctrl_k == 0:
                true_d = self._distance()
                stat["min_distance"] = min(stat["min_distance"], true_d)
                if true_d < 0.0:
                    stat["collision"] = True
                    return False
                meas = true_d + float(self.noise_rng.normal(0.0, c.sensor_noise))
                lateral_reading = (float(self.noise_rng.normal(0.0, c.lateral_noise))
                                   if c.lateral_tracking else 0.0)
                if not self.engaged and meas <= c.engage_distance:
                    self.engaged = True
                use_d = (self.engaged and meas <= c.sensor_range
                         and _over_limb(self.tool_pos, self.arm))
                while True:
                    e = (np.zeros(3) if wps is None
                         else self.tool_R.T @ (wps[i].position - self.tool_pos))
                    if use_d:
                        e[2] = distance_correction(meas, c.distance_target, c.distance_cap)
                        if c.lateral_tracking:  # the arm's shift across the tool from the plan
                            moved = (_nearest_on_axis(self.tool_pos, self.arm)
                                     - _nearest_on_axis(self.tool_pos, self.planned_arm))
                            across = float((self.tool_R.T @ moved)[1]) + lateral_reading
                            e[1] += float(np.clip(across, -c.distance_cap, c.distance_cap))
                    if wps is None:
                        break
                    reach = float(np.linalg.norm(e[:2] if use_d else e))
                    if reach >= c.waypoint_tolerance:
                        break
                    stat["reached"] = max(stat["reached"], i + 1)
                    if i == len(wps) - 1:
                        return True
                    i, prev = i + 1, None
                v_world = self.tool_R @ tool_velocity(e, prev, c, p.speed)
                prev = e
                if wps is not None:
                    self.tool_R = _turn_toward(self.tool_R, wps[i].rotation,
                                               math.radians(c.max_turn_rate) * c.period)
            self.tool_pos = self.tool_pos + v_world * p.timestep
            self._apply_tool()
            if not self._step(True, stat):
                return False
            n_steps += 1
            if self.d.time > t_end:
                stat["timeout"] = wps is not None
                return True

    def _judge(self, sub: PlannedSubtask, stat: dict) -> tuple[str, str, float, float]:
        x = self.d.flexvert_xpos[self.scene.flex_vert0:
                                 self.scene.flex_vert0 + len(self.scene.mesh.vertices)]
        if stat.get("unstable") or not np.isfinite(x).all() \
                or np.linalg.norm(x - self.arm.shoulder, axis=1).max() > 3.0:
            return "caught", "unstable", 0.0, 0.0
        rings = rings_now(self.scene, self.d)
        poly = self.arm.polyline()
        target = target_arc_length(self.arm, sub.subtask)  # type: ignore[arg-type]
        dressed = dressed_length(rings, poly)
        v = classify(armhole=ring_placement(rings[0], poly), target_s=target, dressed=dressed,
                     peak_force=stat["peak"], tool_collision=stat["collision"],
                     force_stopped=stat["stopped"], snag_force=self.p.snag_force)
        return (v.outcome, v.reason, dressed / self.arm.dims.length, min(1.0, dressed / target))

    def run(self) -> list[SubtaskRecord]:
        out: list[SubtaskRecord] = []
        for j, sub in enumerate(self.subtasks):
            stat = {"peak": 0.0, "stopped": False, "collision": False, "reached": 0,
                    "min_distance": math.inf, "timeout": False}
            t0 = float(self.d.time)
            planned = np.asarray(sub.q_deg, float)
            drift = self.drifts[j]
            ok = True
            if j == 0:
                q_hold = _clip_q(planned + drift.delta(0.0))
                self.q_of_t = lambda t, q=q_hold: q
                ok = self._hold(self.p.settle_time, False, stat)
            else:
                q_from, q_to = self.q.copy(), _clip_q(planned + drift.delta(0.0))
                t_a = float(self.d.time)

                def move(t: float, a=q_from, b=q_to, ta=t_a) -> NDArray[np.float64]:
                    x = min(1.0, max(0.0, (t - ta) / ARM_TRANSITION_S))
                    return a + (b - a) * (x * x * (3.0 - 2.0 * x))

                self.q_of_t = move
                ok = self._track(None, stat, ARM_TRANSITION_S)
            t_pull = float(self.d.time)
            self.q_of_t = lambda t, q=planned, dr=drift, tp=t_pull: q + dr.delta(t - tp)
            self.planned = planned
            self.planned_arm = self.person.pose(self.side, planned)  # type: ignore[arg-type]
            if ok:
                stat["max_drift"] = 0.0
                ok = self._track(sub.waypoints, stat)
            max_drift = stat.get("max_drift", 0.0)
            outcome, reason, frac, tfrac = self._judge(sub, stat)
            out.append(SubtaskRecord(
                arm=self.side, subtask=sub.subtask, outcome=outcome, reason=reason,
                dressed_fraction=round(frac, 4), target_fraction=round(tfrac, 4),
                peak_force_n=round(stat["peak"], 4), force_stopped=stat["stopped"],
                tool_collision=stat["collision"], waypoints_reached=stat["reached"],
                waypoints=len(sub.waypoints), max_drift_deg=round(max_drift, 3),
                min_distance_m=stat["min_distance"],
                sim_seconds=round(float(self.d.time) - t0, 3)))  # fmt: skip
            if outcome != "success":
                for rest in self.subtasks[j + 1:]:
                    out.append(SubtaskRecord(self.side, rest.subtask, "not_run",
                                             "earlier_failure", waypoints=len(rest.waypoints)))
                break
        return out


@dataclass
class TrialFrames:
    """The recorded frames of one arm's run of a trial (for pictures)."""

    scene: PullScene
    frames: list[NDArray[np.float64]]
    times: list[float]


def failure_counts(records: Sequence[TrialRecord]) -> dict[str, int]:
    """How the failed subtasks of ``records`` failed, in order of first appearance:
    ``"arm subtask: outcome (reason)"`` -> count."""
    out: dict[str, int] = {}
    for rec in records:
        for st in rec.subtasks:
            if st.outcome not in ("success", "not_run"):
                k = f"{st.arm} {st.subtask}: {st.outcome} ({st.reason})"
                out[k] = out.get(k, 0) + 1
    return out


def run_trial(plan: ExecutionPlan, index: int, *, arm_motion_deg: float, seed: int,
              params: ClothParams | None = None, controller: ControllerParams | None = None,
              record_every: float = 0.0,
              force_hook: Callable[[float, float], float] | None = None,
              gown: GownSpec | None = None,
              ) -> tuple[TrialRecord, list[TrialFrames]]:
    """Trial ``index`` of ``plan`` (randomness from ``SeedSequence([seed, index])``).

    Args:
        arm_motion_deg: the involuntary motion's bound S [deg].
        params: cloth settings (default :class:`ClothParams`); controller: the controller's.
        gown: the gown whose sleeve is pulled (default :class:`GownSpec`, the planner's).
        record_every: > 0: record frames at this interval [s] (:class:`TrialFrames`).
        force_hook: a test's hook ``(time [s], force [N]) -> force`` applied to each reading.
    """
    t0 = time.perf_counter()
    p = params or ClothParams()
    c = controller or ControllerParams()
    drift_ss, noise_ss = np.random.SeedSequence([int(seed), int(index)]).spawn(2)
    drift_rng, noise_rng = np.random.default_rng(drift_ss), np.random.default_rng(noise_ss)
    subs: list[SubtaskRecord] = []
    frames: list[TrialFrames] = []
    failed = False
    for side, tasks in plan.arms():
        if failed:
            subs += [SubtaskRecord(side, t.subtask, "not_run", "earlier_failure",
                                   waypoints=len(t.waypoints)) for t in tasks]
            continue
        run = _ArmRun(plan.participant, side, tasks, p, c, drift_rng, noise_rng,
                      arm_motion_deg, record_every, force_hook, gown)
        recs = run.run()
        subs += recs
        if record_every > 0:
            frames.append(TrialFrames(run.scene, run.frames, run.frame_times))
        failed = any(r.outcome != "success" for r in recs)
    rec = TrialRecord(index=index, success=all(s.outcome == "success" for s in subs),
                      stopped=any(s.force_stopped for s in subs),
                      max_force_n=max((s.peak_force_n for s in subs), default=0.0),
                      subtasks=tuple(subs), wall_seconds=round(time.perf_counter() - t0, 3))
    return rec, frames


_LIMITS: Any = None


def _init_worker() -> None:
    """One BLAS thread per process: the trials are the parallel part."""
    global _LIMITS
    for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[v] = "1"
    try:
        from threadpoolctl import threadpool_limits

        _LIMITS = threadpool_limits(1)
    except ImportError:  # pragma: no cover - threadpoolctl comes with scikit-learn
        pass


def _trial_job(args: tuple) -> TrialRecord:
    plan, index, s, seed, params, controller = args
    return run_trial(plan, index, arm_motion_deg=s, seed=seed, params=params,
                     controller=controller)[0]


def check_run_inputs(trials: int, arm_motion_deg: float, workers: int, seed: int) -> None:
    """Refuse a bad trial count, motion bound, worker count or seed (InvalidInputError)."""
    if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= MAX_TRIALS:
        raise InvalidInputError("trials", trials, f"a whole number in [1, {MAX_TRIALS}]")
    if not isinstance(arm_motion_deg, int | float) or not math.isfinite(arm_motion_deg) \
            or not 0.0 <= arm_motion_deg <= MAX_ARM_MOTION_DEG:
        raise InvalidInputError("arm_motion_deg", arm_motion_deg,
                                f"an angle in [0, {MAX_ARM_MOTION_DEG:g}] deg")
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise InvalidInputError("workers", workers, "a number of processes in [1, 256]")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidInputError("seed", seed, "a whole number >= 0")


def simulate_plan(plan: dict | ExecutionPlan, *, trials: int = 20, arm_motion_deg: float = 5.0,
                  seed: int = 0, workers: int = 1,
                  progress: Callable[[int, int, TrialRecord], None] | None = None,
                  params: ClothParams | None = None,
                  controller: ControllerParams | None = None) -> ExecutionReport:
    """Run ``trials`` executions of ``plan`` (a ``plan.json`` dict or a parsed plan) in
    cloth simulation with involuntary arm motion of ``arm_motion_deg`` [deg].

    Trial ``i`` is seeded by ``SeedSequence([seed, i])``: the same ``seed`` gives the same
    report whatever ``workers`` (local processes). ``progress(done, total, record)`` is
    called as trials finish (in index order).
    """
    check_run_inputs(trials, arm_motion_deg, workers, seed)
    ep = plan if isinstance(plan, ExecutionPlan) else parse_plan(plan)
    p = params or ClothParams()
    c = controller or ControllerParams()
    t0 = time.perf_counter()
    jobs = [(ep, i, float(arm_motion_deg), seed, p, c) for i in range(trials)]
    records: list[TrialRecord] = []
    if workers <= 1 or trials == 1:
        for k, j in enumerate(jobs):
            records.append(_trial_job(j))
            if progress:
                progress(k + 1, trials, records[-1])
    else:
        with ProcessPoolExecutor(max_workers=min(workers, trials),
                                 initializer=_init_worker) as ex:
            for k, r in enumerate(ex.map(_trial_job, jobs)):
                records.append(r)
                if progress:
                    progress(k + 1, trials, r)
    ok = sum(r.success for r in records)
    return ExecutionReport(
        success_rate=ok / trials, trials=trials,
        max_force_n=max(r.max_force_n for r in records),
        stops=sum(r.stopped for r in records), records=tuple(records),
        seconds=time.perf_counter() - t0, arm_motion_deg=float(arm_motion_deg), seed=seed,
        workers=workers, participant=ep.participant.name,
        cloth_params=asdict(p), controller=asdict(c))  # fmt: skip


def nominal_picture(plan: dict | ExecutionPlan, path: Path, *, params: ClothParams | None = None,
                    per_arm: int = 4, record_every: float = 0.1) -> TrialRecord:
    """Run one nominal trial (no arm motion) recording frames, and save a strip of
    ``per_arm`` frames of each arm's run as a PNG at ``path``."""
    from taskcentric.dressing.render import render_frames, save_strip

    ep = plan if isinstance(plan, ExecutionPlan) else parse_plan(plan)
    rec, runs = run_trial(ep, 0, arm_motion_deg=0.0, seed=0, params=params,
                          record_every=record_every)
    images, times = [], []
    for r in runs:
        if not r.frames:
            continue
        idx = sorted(set(np.linspace(0, len(r.frames) - 1, per_arm).round().astype(int)))
        images += render_frames(r.scene, [r.frames[i] for i in idx])
        times += [r.times[i] for i in idx]
    arms = ", ".join(f"{s.arm} {s.subtask}: {s.outcome}" for s in rec.subtasks)
    save_strip(images, times, path, f"{ep.participant.name}, nominal execution ({arms})")
    return rec


def hand_made_plan(participant: str = "male_50th", side: str = "right",
                   steps: Sequence[tuple[str, tuple[float, float, float, float]]] = (
                       ("whole_arm", (90.0, 50.0, 0.0, 30.0)),),
                   spacing: float = 0.05) -> dict:
    """A plan dict written by hand (for tests and benchmarks before real plans exist): the
    policy's waypoints (:func:`taskcentric.dressing.policy.sleeve_trajectory`) sampled every
    ``spacing`` [m], dummy base and joint path (execution does not use them).

    ``participant`` is a built-in name or a participant file. The plan has no
    ``made_for``: ``dressing simulate`` runs it only once bound
    (:func:`taskcentric.dressing.plan_file.bind`)."""
    from taskcentric.dressing.policy import sleeve_trajectory
    from taskcentric.fileio import is_file

    person = load_participant(participant)
    who = ({"name": person.name, "file": str(participant)} if is_file(participant)
           else {"name": participant, "file": None})
    subs = []
    for subtask, q in steps:
        traj = sleeve_trajectory(person.pose(side, q), subtask)  # type: ignore[arg-type]
        pos, quat = traj.sample(spacing)
        wps = [{"label": f"{subtask}_{k}", "position": [float(v) for v in x],
                "quaternion_wxyz": [float(v) for v in qq]}
               for k, (x, qq) in enumerate(zip(pos, quat, strict=True))]
        subs.append({"arm": side, "subtask": subtask,
                     "arm_angles_deg": dict(zip(DOF_NAMES, map(float, q), strict=True)),
                     "base": {"x": 0.8, "y": 0.0, "theta": math.pi}, "torso": 0.2,
                     "waypoints": wps, "gripper_waypoints": wps,
                     "joint_path": [[0.0] * 7 for _ in wps], "reach": 1.0,
                     "manipulability": 0.0, "torque_cost": 0.0, "stretch_m": None,
                     "feasible": True, "score": 0.0})
    return {"format": PLAN_FORMAT, "participant": who,
            "robot_arm": "right", "subtasks": subs, "sequence": "hand-made",
            "plan_seconds": 0.0, "seed": 0, "version": "", "command": "hand_made_plan",
            "pictures": {}, "feasibility": {}}


__all__ = [
    "ARM_TRANSITION_S", "PLAN_FORMAT", "ArmDrift", "ControllerParams", "ExecutionPlan",
    "ExecutionReport", "PlannedSubtask", "SubtaskRecord", "TrialFrames", "TrialRecord",
    "check_format", "distance_correction", "failure_counts", "hand_made_plan", "nominal_picture",
    "parse_plan", "run_trial", "simulate_plan", "tool_velocity",
]
