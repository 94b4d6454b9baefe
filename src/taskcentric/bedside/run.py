"""One autonomous setup of the bedside system in simulation, and whether it succeeded.

:func:`build_bedside` builds the simulated world (room, person lying where the
``shift`` puts them, robot about 1 m from the bed on the side of its first
configuration, facing the bed and looking at the tag, as in the mannequin
study of dissertation §3.5.2), the devices and the system, which chooses its
configurations by :func:`system_selector`; ``bedside run`` and the web page
(:mod:`taskcentric.bedside.web.runner`) both build through it, so the page is
the system the command runs. :func:`run_setup` adds a simulated user and runs
the system until the task is done or the system stops safely.

Success is the dissertation's (§3.5.2): after the autonomous setup, every goal
of the task is reachable collision-free (5-DoF: free about the tool axis, as
the PR2's infinite-roll wrist makes them) from the configuration(s) actually
reached, in the exact model of the real, shifted person, without the user
moving the bed or the base; feeding also needs the head rest >= 55 deg. Where
the room lets the person turn the head, a goal counts as reached at any of the
room's head angles (the dissertation's rule for Henry).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from taskcentric.bedside import lookups
from taskcentric.bedside import planning as pl
from taskcentric.bedside.devices import Devices, Robot
from taskcentric.bedside.safety import SafetyMonitor
from taskcentric.bedside.sim.bed import SimBed
from taskcentric.bedside.sim.head import SimHead, SimTagDetector, SimTorso, tag_world_pose
from taskcentric.bedside.sim.world import DT, SimWorld, Truth
from taskcentric.bedside.system import CONDITIONS, BedsideSystem, Selection
from taskcentric.bedside.user import SimulatedUser
from taskcentric.errors import InvalidInputError, UnknownNameError

FAULTS = ("tag_lost", "bed_stuck", "mat_unplugged", "person_leaves", "planner_failure",
          "arm_blocked", "run_stop")
FEEDING_MIN_HEAD_REST_DEG = 55.0
# what a run writes; result.json, the record that the run finished, is written last
OUTPUT_FILES = ("result.json", "trace.jsonl", "pressure.png", "final.png")
MAX_SIM_S = 1800.0
LOOKUP_SEED = 0  # TOC's offline sweep is the system's, not the run's: one per budget
START_DISTANCE_M = 1.0  # from the bed's side (§3.5.2: "~1 m away and facing Autobed")
# when a fault starts if no time is given [s of simulated time]: during the step it hits
DEFAULT_FAULT_TIME = {"tag_lost": 45.0, "bed_stuck": 20.0, "mat_unplugged": 0.0,
                      "person_leaves": 8.0, "planner_failure": 0.0, "arm_blocked": 0.0,
                      "run_stop": 30.0}


@dataclass(frozen=True)
class RunSpec:
    """What one run does. Shifts [m] move the person from the bed's centre line."""

    task: str
    room: str = "bed"
    person: str = "mannequin"
    shift_x: float = 0.0
    shift_y: float = 0.0
    condition: str = "full"
    faults: Mapping[str, float] = field(default_factory=dict)
    seed: int = 0


def parse_fault(text: str) -> tuple[str, float]:
    """``NAME`` or ``NAME@SECONDS`` -> (name, start time [s])."""
    name, _, at = text.partition("@")
    if name not in FAULTS:
        raise UnknownNameError("--fault", name, FAULTS)
    if not at:
        return name, DEFAULT_FAULT_TIME[name]
    try:
        t = float(at)
    except ValueError:
        raise InvalidInputError("--fault", text,
                                "NAME or NAME@SECONDS, e.g. bed_stuck@20") from None
    if not (math.isfinite(t) and 0.0 <= t <= MAX_SIM_S):
        raise InvalidInputError("--fault", text, f"a start time in [0, {MAX_SIM_S:g}] s")
    return name, t


def check_spec(spec: RunSpec) -> None:
    """Refuse what cannot be run, naming the input and the valid choices."""
    if spec.task not in pl.MENU_TASKS.values():
        raise UnknownNameError("--task", spec.task, sorted(pl.MENU_TASKS.values()))
    if spec.condition not in CONDITIONS:
        raise UnknownNameError("--condition", spec.condition, CONDITIONS)
    for name in spec.faults:
        if name not in FAULTS:
            raise UnknownNameError("--fault", name, FAULTS)
    from taskcentric.models.room import load_room

    room = load_room(spec.room)
    if room.person_support != "bed":
        raise InvalidInputError("--room", spec.room, "a room whose person lies on a bed (the "
                                "bedside system needs the robotic bed)")
    for flag, v in (("--shift-x", spec.shift_x), ("--shift-y", spec.shift_y)):
        if not math.isfinite(v):
            raise InvalidInputError(flag, v, "a finite shift [m]")
    bed = room.object(room.support_object).spec
    half = bed.mattress_width / 2
    if abs(spec.shift_y) > half - 0.15:  # the trunk half-width must stay on the mattress
        raise InvalidInputError("--shift-y", spec.shift_y,
                                f"a shift within +-{half - 0.15:.2f} m (the person must stay "
                                "on the mattress)")
    if abs(spec.shift_x) > 0.30:
        raise InvalidInputError("--shift-x", spec.shift_x, "a shift within +-0.30 m along the "
                                "bed (the person must stay on the mattress)")


# ---------------------------------------------------------------------------- building


def _start_pose(world: SimWorld, side: float) -> tuple[float, float, float]:
    """About 1 m from the bed's side, midway along it, facing it (§3.5.2)."""
    room = world.scene.room
    bed = room.object(room.support_object)
    x_mid = bed.placement.x + 0.5 * (bed.spec.base_x_min + bed.spec.base_x_max)
    y = side * (bed.spec.base_width / 2 + START_DISTANCE_M + 0.35)
    return (x_mid, y, -side * math.pi / 2)


def build_devices(world: SimWorld) -> Devices:
    from taskcentric.bedside.pressure import SimPressureMat
    from taskcentric.bedside.sim.arm import SimArm
    from taskcentric.bedside.sim.base import SimBase

    det = SimTagDetector(world)
    head = SimHead(world, det)
    robot = Robot(base=SimBase(world, tag_detector=det), torso=SimTorso(world),
                  arms={s: SimArm(world, s) for s in world.scene.robot.arms}, head=head,
                  tag_detector=det)
    return Devices(bed=SimBed(world), mat=SimPressureMat(world), robot=robot)


def _bed_frame_head(scene) -> tuple[float, float]:
    """The true head centre in the bed frame (x along the bed, y across) [m]."""
    room = scene.room
    pl_ = room.object(room.support_object).placement
    p = scene.world_T_frame("head")[:3, 3]
    c, s = math.cos(pl_.yaw), math.sin(pl_.yaw)
    dx, dy = p[0] - pl_.x, p[1] - pl_.y
    return (c * dx + s * dy, -s * dx + c * dy)


def system_model(world: SimWorld, room_name: str, person: str
                 ) -> tuple[Callable[[str, Mapping[str, float]], np.ndarray],
                            Callable[[tuple[float, float]], dict[str, float]],
                            tuple[float, float, float]]:
    """Put the bed where a trial starts (lowest and flat, §3.5.2; the home room at its
    head-rest default) and give what the system believes: ``frame_world(frame,
    values)`` in its exact model of ``person`` (sensed values clipped into the model's
    ranges), ``head_to_offsets(head)`` from a head position in the bed frame, and the
    bed's footprint ``(x0, x1, half width)`` [m]."""
    from taskcentric.models.scene import Scene

    room = world.scene.room
    start_head = 0.0 if room_name != "bedroom_home" else math.radians(45.0)
    world.set("bed/height", 0.0)
    world.set("bed/head_rest", start_head)
    belief = Scene(room, person, world.robot, variant="exact")

    def frame_world(frame: str, values: Mapping[str, float]) -> np.ndarray:
        # sensed values carry noise (a height of -2 mm): clip them into the model's range
        clipped = {k: min(max(float(v), belief.parameters[k].bounds[0]),
                          belief.parameters[k].bounds[1])
                   for k, v in values.items() if k in belief.parameters
                   and belief.parameters[k].role != "fixed"}
        belief.configure(clipped)
        return belief.world_T_frame(frame)

    # the nominal model (person centred) the system believes before it estimates
    belief.configure({"bed/height": 0.0, "bed/head_rest": start_head})
    nominal_head = _bed_frame_head(belief)

    def head_to_offsets(est: tuple[float, float]) -> dict[str, float]:
        return {"person/offset_x": est[0] - nominal_head[0],
                "person/offset_y": est[1] - nominal_head[1]}

    bed = room.object(room.support_object)
    geometry = (bed.placement.x + bed.spec.base_x_min, bed.placement.x + bed.spec.base_x_max,
                bed.spec.base_width / 2)
    return frame_world, head_to_offsets, geometry


def place_robot(world: SimWorld, side: float, dt: float = DT) -> Devices:
    """The robot about 1 m from the bed on ``side`` (sign of y), facing it, its head on
    the tag and settled (3 s); the devices, with the world's clock back at 0."""
    sx, sy, sth = _start_pose(world, side)
    for k, v in (("base_x", sx), ("base_y", sy), ("base_theta", sth), ("torso", 0.05)):
        world.set(k, v)
    devices = build_devices(world)
    world.sync()
    devices.robot.head.look_at(tuple(tag_world_pose(world)[:3, 3]))
    for _ in range(30):  # settle the head on the tag before the trial starts
        world.step(dt)
    world.time = 0.0
    return devices


def system_selector(task: str, room: str, person: str, *, condition: str = "full",
                    budget: str = "paper", workers: int = 1,
                    progress: bool | Callable[..., None] = True) -> lookups.LibrarySelector:
    """How the system chooses its configurations for ``task``: ``select(offsets) ->
    Selection``.

    TOC's lookup for ``person`` in the room of ``condition`` (:func:`~taskcentric.
    bedside.lookups.toc_room`), built on first use with seed :data:`LOOKUP_SEED` and
    cached, chosen among online by :class:`~taskcentric.bedside.lookups.LibrarySelector`
    for the person as the system knows them (the body of their stature and mass,
    :func:`~taskcentric.bedside.estimation.known_model`), never the nearest sample's set
    as it stands.
    """
    from taskcentric.bedside.estimation import known_model
    from taskcentric.models.human import load_person

    room_toc = lookups.toc_room(room, condition)
    lookup = lookups.build_lookup(task, room_toc, person, budget=budget, seed=LOOKUP_SEED,
                                  workers=workers, progress=progress)
    return lookups.LibrarySelector(lookup, task, room_toc, known_model(load_person(person)))


@dataclass(frozen=True)
class Bedside:
    """A simulated bedside ready to run: the world, its devices, the system, and the
    person's true head centre in the bed frame ``(x, y)`` [m]."""

    world: SimWorld
    devices: Devices
    system: BedsideSystem
    head_true: tuple[float, float]


def build_bedside(
    spec: RunSpec,
    select: Callable[[Mapping[str, float]], Selection],
    *,
    side: float | None = None,
    estimator: Any | None = None,
    planner_call: Callable[[Callable[..., pl.Plan]], Callable[..., pl.Plan]] | None = None,
    dt: float = DT,
) -> Bedside:
    """The world of ``spec`` (the person shifted, its faults), the devices and the system.

    Args:
        spec: what is run (``spec.task`` is the system's first task).
        select: the system's selection (:func:`system_selector`'s, but for tests and
            studies that bring their own).
        side: where the robot starts (sign of y); None: the side of the first
            configuration selected for the person centred (§3.5.2).
        estimator: the head-position estimator; None: the default for ``spec.person``.
        planner_call: wraps the planner (which fails its first call under a
            ``planner_failure`` fault) as the system is to call it (the page: with its
            lock released).
        dt: the control period of the head's settling at the start [s].
    """
    check_spec(spec)
    from taskcentric.bedside.estimation import default_estimator
    from taskcentric.models.human import load_person

    truth = Truth(offset_x=spec.shift_x, offset_y=spec.shift_y)
    world = SimWorld(spec.room, spec.person, truth=truth, seed=spec.seed)
    world.faults = dict(spec.faults)
    frame_world, head_to_offsets, geometry = system_model(world, spec.room, spec.person)
    if side is None:  # the first configuration's side decides where the robot starts
        probe = select({"person/offset_x": 0.0, "person/offset_y": 0.0})
        side = math.copysign(1.0, probe.configs[0]["base"]["y"]) if probe.configs else -1.0
    devices = place_robot(world, side, dt)
    planner = _failing_first(world) if "planner_failure" in spec.faults else pl.plan
    system = BedsideSystem(
        devices, lambda: world.time, task=spec.task, select=select,
        estimator=estimator or default_estimator(load_person(spec.person)),
        head_to_offsets=head_to_offsets,
        frame_world=frame_world, bed_geometry=geometry, condition=spec.condition,
        planner=planner if planner_call is None else planner_call(planner),
    )
    return Bedside(world, devices, system, _bed_frame_head(world.scene))


def _failing_first(world: SimWorld) -> Callable[..., pl.Plan]:
    """The planner, failing its first call if the ``planner_failure`` fault has begun."""
    calls = {"n": 0}

    def planner(state, task_name, model, *a, **kw):
        calls["n"] += 1
        if world.fault_active("planner_failure") and calls["n"] == 1:
            raise pl.PlanningError("the planner failed (simulated fault: planner_failure)")
        return pl.plan(state, task_name, model, *a, **kw)

    return planner


@dataclass
class RunResult:
    """The record of one run (``result.json``) and what to draw it from: the world, the
    system, and the scene's joint state at each hand-over to the user."""

    record: dict[str, Any]
    world: SimWorld
    system: BedsideSystem
    handovers: list[np.ndarray]


def run_setup(
    spec: RunSpec,
    select: Callable[[Mapping[str, float]], Selection] | None = None,
    *,
    budget: str = "paper",
    workers: int = 1,
    progress: bool | Callable[..., None] = True,
    estimator: Any | None = None,
    on_handover: Callable[[SimWorld, BedsideSystem], None] | None = None,
    max_sim_s: float = MAX_SIM_S,
) -> RunResult:
    """Run one autonomous setup (and the simulated user's part) in simulation, on the
    bedside of :func:`build_bedside`; ``select`` None: :func:`system_selector`'s for
    ``spec`` at ``budget`` (built with ``workers`` and ``progress``), as ``bedside run``
    and the web page choose."""
    check_spec(spec)  # before a lookup is built
    if select is None:
        select = system_selector(spec.task, spec.room, spec.person, condition=spec.condition,
                                 budget=budget, workers=workers, progress=progress)
    t_wall = time.perf_counter()  # the run, not the lookup's building
    from taskcentric.tasks import load_task

    bedside = build_bedside(spec, select, estimator=estimator)
    world, system, head_true = bedside.world, bedside.system, bedside.head_true
    task = load_task(spec.task)
    user = SimulatedUser(system, seed=spec.seed, run_stop_at=spec.faults.get("run_stop"),
                         tag_position=lambda: tuple(tag_world_pose(world)[:3, 3]))
    monitor = SafetyMonitor(world, goals_world=None)
    handovers: list[np.ndarray] = []
    achieved: list[dict[str, Any]] = []
    handed = 0
    obstacle_placed = False
    system.command("start", task=spec.task)
    while system.status not in ("done", "safe_stop") and world.time < max_sim_s:
        if world.fault_active("person_leaves") and world.truth.present:
            world.truth.present = False
            world.set("base_x", world.get("base_x"))  # mark the scene for a sync
        if world.fault_active("arm_blocked") and not obstacle_placed:
            obstacle_placed = _place_arm_obstacle(world, system)
        user.tick(world.time, DT)
        system.step(DT)
        world.step(DT)
        if monitor.goals_world is None and world.truth.present:
            monitor.goals_world = world.scene.goals_world(task)
        monitor.tick(system.latched, user_doing_task=system.handed_over)
        if len(system.achieved) > handed:  # control passes to the user: record the truth
            handed = len(system.achieved)
            achieved.append(_achieved(world, system))
            world.sync()
            handovers.append(world.data.qpos.copy())
            if on_handover is not None:
                on_handover(world, system)
    if system.status not in ("done", "safe_stop"):
        system._safe_stop(f"the run did not finish within {max_sim_s:g} s of simulated time")
    record = _record(spec, world, system, task, achieved, head_true, monitor,
                     time.perf_counter() - t_wall)
    return RunResult(record, world, system, handovers)


def _place_arm_obstacle(world: SimWorld, system: BedsideSystem) -> bool:
    """arm_blocked: put a box between the arm's tool and the person's knee once the arm
    starts moving to the task area; True once placed."""
    if system.current is None or system.current.name != "move_arm" or system.current.skip:
        return False
    arm = system.robot.arms[system.arm_side]
    tool = arm.state.world_T_tool[:3, 3]
    goal = system.task_area_goal()[:3, 3]
    world.move_obstacle(tuple(0.5 * (tool + goal)))
    system.trace.log("fault", name="arm_blocked", position=list(0.5 * (tool + goal)))
    return True


def _achieved(world: SimWorld, system: BedsideSystem) -> dict[str, Any]:
    keys = ("base_x", "base_y", "base_theta", "torso", "bed/height", "bed/head_rest")
    return {"config_index": system.config_index, "time_s": world.time,
            **{k: world.get(k) for k in keys}}


def evaluate_success(world: SimWorld, task, achieved: list[dict[str, Any]], arm: str = "left"
                     ) -> tuple[np.ndarray, bool]:
    """Which goals are reachable from the achieved configurations in the true scene, and
    whether the feeding posture holds; ``(reached (n_goals,), posture_ok)``.

    Where the room lets the person turn the head (a ``free`` ``person/neck_rotation``,
    as Henry's room), a goal counts as reached if one of the room's head angles
    reaches it: the dissertation's rule (original_system.md §2.1), since the user
    turns toward the tool once control passes to him.
    """
    from taskcentric.reach import ReachEvaluator

    reached = np.zeros(task.n_goals, dtype=bool)
    posture_ok = True
    saved_arm = world.arm_q(arm)
    saved_truth = world.truth
    neck = world.scene.parameters.get("person/neck_rotation")
    necks = (neck.values or (neck.default,)) if neck is not None and neck.role == "free" else (
        saved_truth.neck_rotation,)
    for a in achieved:
        for k in ("base_x", "base_y", "base_theta", "torso", "bed/height", "bed/head_rest"):
            world.set(k, a[k])
        for v in necks:
            world.truth = replace(saved_truth, neck_rotation=float(v))
            world.set("base_x", a["base_x"])  # marks the scene for re-sync
            world.sync()
            ev = ReachEvaluator(world.scene, arm=arm)
            reached |= ev.evaluate_task(task).reached
        if task.name == "feeding" and math.degrees(a["bed/head_rest"]) < (
                FEEDING_MIN_HEAD_REST_DEG - 1e-6):
            posture_ok = False
    world.truth = saved_truth
    world.set_arm_q(arm, saved_arm)
    world.sync()
    return reached, posture_ok


def _record(spec: RunSpec, world: SimWorld, system: BedsideSystem, task, achieved,
            head_true, monitor: SafetyMonitor, wall_s: float) -> dict[str, Any]:
    if achieved and world.truth.present:
        reached, posture_ok = evaluate_success(world, task, achieved, system.arm_side)
    else:
        reached, posture_ok = np.zeros(task.n_goals, dtype=bool), task.name != "feeding"
    done = system.status == "done"
    all_goals = bool(reached.all())
    if system.status == "safe_stop":
        outcome = "safe_stop"
    elif done and all_goals and posture_ok:
        outcome = "success"
    else:
        outcome = "failure"
    if outcome == "success":
        message = "every goal is reachable from the configuration(s) reached"
    elif outcome == "failure":
        missing = int((~reached).sum())
        parts = []
        if missing:
            parts.append(f"{missing} of {task.n_goals} goals are out of reach from where the "
                         "robot and the bed ended up")
        if not posture_ok:
            parts.append(f"the head rest is below {FEEDING_MIN_HEAD_REST_DEG:g} deg for feeding")
        message = "; ".join(parts) or system.outcome_message
    else:
        message = system.outcome_message
    he = system.head_estimate
    return {
        "task": spec.task, "room": spec.room, "person": spec.person,
        "condition": spec.condition, "shift": {"x": spec.shift_x, "y": spec.shift_y},
        "faults": dict(spec.faults), "seed": spec.seed,
        "outcome": outcome, "success": outcome == "success",
        "goals_reached": int(reached.sum()), "goals_total": int(task.n_goals),
        "message": message,
        "sim_seconds": round(world.time, 2), "wall_seconds": round(wall_s, 3),
        "replans": system.replans,
        "safety_violations": len(monitor.violations),
        "violations": monitor.violations[:20],
        "states": [{k: (round(v, 2) if isinstance(v, float) else v) for k, v in s.items()}
                   for s in system.states],
        "head_estimate": None if he is None else {"x": he[0], "y": he[1]},
        "head_true": {"x": head_true[0], "y": head_true[1]},
        "offsets_used": system.offsets_used,
        "configs": [] if system.selection is None else system.selection.configs,
        "achieved": achieved,
    }


def write_outputs(result: RunResult, out: Path, task) -> None:
    """``result.json``, ``trace.jsonl``, ``pressure.png`` and ``final.png`` in ``out``.

    Each file is written whole or not at all (:mod:`taskcentric.fileio`), and
    ``result.json`` comes last, after a previous run's four files are removed: a
    folder with a ``result.json`` holds this run's every file, and one whose writing
    failed (a full disk) holds no ``result.json`` that would pass for a finished run,
    nor another run's pictures beside this one's trace.
    """
    import json

    from taskcentric.fileio import atomic_write_text, output_error

    text = json.dumps(result.record, indent=2, default=float)  # before anything is removed
    for name in OUTPUT_FILES:
        try:
            (out / name).unlink(missing_ok=True)
        except OSError as e:
            raise output_error(out / name, e) from None
    result.system.trace.write_jsonl(out / "trace.jsonl")
    pressure_png(result, out / "pressure.png")
    final_png(result, out / "final.png", task)
    atomic_write_text(out / "result.json", text)


def pressure_png(result: RunResult, path: Path) -> None:
    """The pressure image the head was registered from, with the true head and the
    estimates of the system's estimator and the dissertation's (Fig. 3.5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taskcentric.bedside.estimation import CenterOfPressureEstimator, HeadEstimate
    from taskcentric.bedside.figures import plot_pressure_image
    from taskcentric.bedside.pressure import geometry_of
    from taskcentric.models.render import save_figure

    sys_ = result.system
    img = sys_.last_mat_image or sys_.devices.mat.read()
    if img is None:  # unplugged from the start: a picture that says so
        fig, ax = plt.subplots(figsize=(4, 6))
        ax.text(0.5, 0.5, "no pressure image:\nthe mat sent nothing", ha="center",
                va="center")
        ax.set_axis_off()
        save_figure(fig, path)
        plt.close(fig)
        return
    rec = result.record
    est = []
    if rec["head_estimate"] is not None:
        g = geometry_of(img)
        x, y = rec["head_estimate"]["x"], rec["head_estimate"]["y"]
        u, v, _ = g.bed_to_uv(np.array([[x, y, 0.0]]))
        est.append(HeadEstimate(x, y, math.nan, float(np.ravel(u)[0]), float(np.ravel(v)[0]),
                                estimator=getattr(sys_.estimator, "name", "system")))
    cop = CenterOfPressureEstimator().estimate(img)
    if cop is not None:
        est.append(cop)
    ht = rec["head_true"]
    title = (f"{rec['task']}: pressure at t = {img.time:.1f} s, person shifted "
             f"{100 * rec['shift']['y']:+.0f} cm across")
    plot_pressure_image(img, path, true_head=(ht["x"], ht["y"]), estimates=est, title=title)


def final_png(result: RunResult, path: Path, task) -> None:
    """The scene when control passed to the user (the first hand-over; the last state if
    there was none), with the task's goals on the real person."""
    import mujoco

    from taskcentric.models.render import View, render_scene

    w = result.world
    saved = w.data.qpos.copy()
    if result.handovers:
        w.data.qpos[:] = result.handovers[0]
    mujoco.mj_kinematics(w.model, w.data)
    rec = result.record
    goals = w.scene.goals_world(task) if w.truth.present else None
    title = (f"{rec['task']} ({rec['condition']}): {rec['outcome']}, "
             f"{rec['goals_reached']}/{rec['goals_total']} goals reachable")
    # from across the bed, looking at the robot over the person
    base = w.scene.world_T_base()[:3, 3]
    target = goals[:, :3, 3].mean(axis=0) if goals is not None else w.scene.world_T_frame(
        "chest")[:3, 3]
    look = (0.5 * (base[0] + target[0]), 0.5 * (base[1] + target[1]), 0.7)
    view = View(look, 3.0, 90.0 if base[1] > target[1] else 270.0, -40.0)
    render_scene(w.scene, path, goals_world=goals, width=1000, height=750, title=title,
                 view=view)
    w.data.qpos[:] = saved
    mujoco.mj_kinematics(w.model, w.data)
