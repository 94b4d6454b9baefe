"""Cloth simulation of one sleeve pull in MuJoCo (flex), and its outcome.

The scene, built with ``mujoco.MjSpec``: the posed arm as static capsules (the
tapered DART capsules, :mod:`taskcentric.dressing.arm`), the tool as a mocap
body carrying a 0.08 x 0.12 x 0.015 m box (the original's ``gown_holder_tool``;
visual only, its collisions with the arm are checked geometrically), and the
sleeve as a 2-D flex tube (:func:`taskcentric.dressing.garment.sleeve_mesh`)
whose shape is kept by edge-length equality constraints (no elasticity, no
self-collision: the settings mujoco_cloth_notes.md measured stable at 2-5 ms
steps with ``implicitfast``).

The grasp is the PR2's: the tool holds the *top edge* of the armhole, a patch of
the sleeve's top under the tool (``grasp_length`` along the arm, ``grasp_width``
across it), each held vertex tied to the tool by a ``connect`` equality. The
rest of the armhole hangs from that edge under gravity, as a U-shaped
opening; the whole ring is not held open, so the opening can catch on the fist.

A pull: the sleeve settles for ``settle_time`` with the tool still, then the tool
moves along the policy's path at ``speed``. Every ``check_every`` steps the net
contact force of the cloth on the arm is summed (elliptic cones, so a contact's
normal and friction forces are read from ``efc_force`` directly); reaching
the force stop ends the pull as the robot would. The outcome follows
:mod:`taskcentric.dressing.outcome`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.arm import ArmGeometry
from taskcentric.dressing.garment import GownSpec, SleeveMesh, sleeve_mesh
from taskcentric.dressing.outcome import (
    FORCE_STOP_N,
    SNAG_FORCE_N,
    RingPlacement,
    Verdict,
    classify,
    dressed_length,
    ring_placement,
)
from taskcentric.dressing.policy import Subtask, Trajectory, target_arc_length
from taskcentric.models.human.body import SKIN_RGBA

TOOL_RGBA = (0.1, 0.8, 0.2, 1.0)
CLOTH_RGBA = (0.45, 0.6, 0.9, 1.0)
CHAIR_RGBA = (0.3, 0.3, 0.33, 1.0)
TOOL_THICKNESS = 0.015


@dataclass(frozen=True)
class ClothParams:
    """Simulation and grasp settings of a pull.

    Attributes:
        timestep: [s]; 2-5 ms are stable with edge equality (cloth notes).
        friction: sliding friction of cloth on skin.
        vertex_radius: the cloth's collision thickness [m].
        speed: the tool's speed along the path [m/s].
        settle_time: the sleeve hangs still this long before the pull [s].
        n_around: points per ring of the tube.
        spacing: ring spacing [m] (about the spacing around the ring).
        grasp_length: the held patch's extent along the arm [m] (the tool's length).
        grasp_width: the held patch's chord across the arm [m] (the tool's width).
        force_stop: net force on the arm that stops the pull [N].
        snag_force: below this peak force a pull that misses is ``missed`` [N].
        check_every: steps between force readings.
        terminal_speed: the speed a flat piece of the cloth falls at in air [m/s]; each
            vertex's motion is damped by ``mass * g / terminal_speed`` (air drag), so a
            hanging sleeve stops swinging within a few tenths of a second.
        connect_timeconst: stiffness of the grasp constraints (solref time constant) [s];
            0 = two time steps, the stiffest MuJoCo integrates stably.
        edge_timeconst: the same for the flex's edge-length equality. MuJoCo's default
            (0.02 s, impedance 0.9) lets the edges under the grasp, which carry the
            hanging sleeve's weight on 60 mg vertices, stretch by 20-38 %; two steps
            and impedance 0.99 keep every edge within 2 % at the same speed.
        constraint_solimp: the impedance (solimp) of both.
        skip_on_tool_collision: when the tool's box hits the arm on its path the outcome
            is ``caught`` whatever the cloth does; skip simulating it (``steps`` = 0).
        bending_stiffness: the fabric's bending rigidity [N m] (plate D = E t^3 / (12 (1 -
            nu^2)) over ``bending_thickness``, Poisson 0.3). The model has none (0): the
            sleeve's shape is kept by its edge-length equality alone. > 0 adds MuJoCo's
            2-D flex bending elasticity, which needs the discrete integrator (the model
            gap of :mod:`taskcentric.dressing.model_gap`; validation never uses it).
        bending_thickness: the fabric's thickness for ``bending_stiffness`` [m].
    """

    timestep: float = 0.004
    friction: float = 0.5
    vertex_radius: float = 0.003
    speed: float = 0.15
    settle_time: float = 0.8
    n_around: int = 24
    spacing: float = 0.022
    grasp_length: float = 0.08
    grasp_width: float = 0.12
    force_stop: float = FORCE_STOP_N
    snag_force: float = SNAG_FORCE_N
    check_every: int = 5
    terminal_speed: float = 1.0
    connect_timeconst: float = 0.0
    edge_timeconst: float = 0.0
    constraint_solimp: tuple[float, float, float, float, float] = (0.99, 0.995, 0.001, 0.5, 2.0)
    skip_on_tool_collision: bool = True
    bending_stiffness: float = 0.0
    bending_thickness: float = 0.0005


BENDING_POISSON = 0.3


@dataclass
class PullResult:
    """The outcome of one pull and what was measured.

    Attributes:
        outcome: "success", "caught" or "missed"; ``reason`` says which rule decided.
        dressed_length: fingertip to the farthest ring around the arm [m].
        dressed_fraction: ``dressed_length`` over the arm's length (fingertip to shoulder).
        target_fraction: ``dressed_length`` over the subtask's target length (1 = done).
        armhole_s: where the armhole ring ended, as arc length from the fingertip [m].
        armhole_winding: its winding number about the arm.
        peak_force: the largest net contact force of the cloth on the arm [N].
        final_force: the net force at the end [N].
        tool_collision: the tool's box hits the arm on its path.
        force_stopped: the force stop ended the pull; ``path_done`` the share of the
            path the tool travelled.
        stable: no NaN and no vertex flung away (an unstable pull is reported as
            ``caught`` with reason ``unstable``; studies should drop it, not learn from it).
        sim_seconds: simulated time [s]; ``wall_seconds`` its wall time; ``steps``.
        forearm_outcome, forearm_reason: for a whole-arm pull, the outcome of its
            forearm stage, judged when the tool passes the elbow waypoint as a forearm
            pull's would be at its end ("" for other subtasks). One whole-arm simulation
            so labels a pose for both policies (the feasibility study's unit).
    """

    outcome: str
    reason: str
    dressed_length: float
    dressed_fraction: float
    target_fraction: float
    armhole_s: float
    armhole_winding: float
    peak_force: float
    final_force: float
    tool_collision: bool
    force_stopped: bool
    path_done: float
    stable: bool
    sim_seconds: float
    wall_seconds: float
    steps: int
    forearm_outcome: str = ""
    forearm_reason: str = ""
    force_trace: list[tuple[float, float]] = field(default_factory=list, repr=False)

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("force_trace")
        return d


@dataclass
class PullScene:
    """A compiled pull: the model, the sleeve mesh and the ids the simulation reads."""

    model: mujoco.MjModel
    mesh: SleeveMesh
    arm_geoms: NDArray[np.int64]
    tool_mocap: int
    tool_geom: int
    flex_vert0: int
    held: NDArray[np.int64]
    arm: ArmGeometry
    trajectory: Trajectory
    params: ClothParams
    arm_mocaps: tuple[int, ...] = ()
    """With ``build_scene(..., movable_arm=True)``: the mocap ids of the upper arm (its
    origin at the shoulder joint) and of the forearm with the hand and fist (origin at
    the elbow); both hold ``arm``'s capsules at the identity rotation, so
    :func:`set_arm_pose` moves them. Empty for the static arm."""


def _tool_T_vertices(mesh: SleeveMesh, p: ClothParams) -> NDArray[np.float64]:
    """Sleeve vertices in the tool frame: the tube trails along +X (away from the travel
    direction, which is -X), its armhole ring under the tool's leading edge, the top of
    every ring just under the tool's bottom face."""
    v = mesh.vertices.copy()
    top = TOOL_THICKNESS / 2 + p.vertex_radius + 0.002
    out = np.empty_like(v)
    out[:, 0] = v[:, 0] - p.grasp_length / 2
    out[:, 1] = v[:, 1]
    out[:, 2] = v[:, 2] - mesh.radii[0] - top
    return out


def _held_vertices(mesh: SleeveMesh, p: ClothParams) -> NDArray[np.int64]:
    """The vertices under the tool: rings within ``grasp_length`` of the armhole, points
    of each within half the grasp width of the top."""
    held = []
    half = p.grasp_width / 2
    for j in range(mesh.n_along):
        x = mesh.vertices[j * mesh.n_around, 0]
        if x > p.grasp_length + 1e-9:
            break
        r = mesh.radii[j]
        for i, a in enumerate(mesh.angles):
            if math.cos(a) > 0 and abs(r * math.sin(a)) <= half + 1e-9:
                held.append(j * mesh.n_around + i)
    return np.asarray(held, dtype=np.int64)


def build_scene(arm: ArmGeometry, trajectory: Trajectory, gown: GownSpec | None = None,
                params: ClothParams | None = None, participant=None, *,
                movable_arm: bool = False) -> PullScene:
    """The MuJoCo model of one pull of ``gown``'s sleeve along ``trajectory`` on ``arm``.

    With ``participant`` the rest of the seated body (trunk, head, thighs, shins) and
    the wheelchair (:mod:`taskcentric.dressing.body`) are in the scene too, as static
    geoms the sleeve collides with; the force on the arm counts the arm only. Without
    it the arm is alone (Fig. 4.4's isolated arm, as the original's PhysX study).

    With ``movable_arm`` the arm's capsules sit on two mocap bodies (``arm_upper`` at the
    shoulder joint, ``arm_lower`` at the elbow: forearm, hand and fist), so the arm can be
    posed at run time (:func:`set_arm_pose`; the execution study's involuntary motion).
    Their initial pose is ``arm``'s: left still, the capsules are the static arm's.
    """
    gown = gown or GownSpec()
    p = params or ClothParams()
    spec = mujoco.MjSpec()
    spec.modelname = "sleeve_pull"
    opt = spec.option
    opt.timestep = p.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[1.0, 1.0, 1.0],
                     rgb2=[0.82, 0.86, 0.92], width=64, height=64)

    parents = {}
    if movable_arm:
        up = spec.worldbody.add_body(name="arm_upper", mocap=True, pos=list(arm.shoulder))
        low = spec.worldbody.add_body(name="arm_lower", mocap=True, pos=list(arm.elbow))
        parents = {"upper_arm": (up, arm.shoulder), "forearm": (low, arm.elbow),
                   "hand": (low, arm.elbow), "fist": (low, arm.elbow)}
    for k, c in enumerate(arm.capsules):
        if movable_arm:  # the same capsule, in its mocap body's frame (identity rotation)
            parent, origin = parents[c.segment]
            c = dataclasses.replace(c, p0=tuple(map(float, np.subtract(c.p0, origin))),
                                    p1=tuple(map(float, np.subtract(c.p1, origin))))
        (parent if movable_arm else spec.worldbody).add_geom(
            name=f"arm/{c.segment}_{k}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE if c.p0 == c.p1 else mujoco.mjtGeom.mjGEOM_CAPSULE,
            **({"pos": list(c.p0)} if c.p0 == c.p1 else {"fromto": [*c.p0, *c.p1]}),
            size=[c.radius, 0.0, 0.0], rgba=list(SKIN_RGBA), friction=[p.friction, 0.005, 0.0001],
            contype=1, conaffinity=1, group=1,
        )  # fmt: skip
    if participant is not None:
        _add_body(spec, participant, p)
    pos0, quat0 = trajectory.at(np.array([0.0]))
    tool = spec.worldbody.add_body(name="tool", mocap=True, pos=pos0[0].tolist(),
                                   quat=quat0[0].tolist())
    tool.add_geom(name="tool_box", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[p.grasp_length / 2, p.grasp_width / 2, TOOL_THICKNESS / 2],
                  rgba=list(TOOL_RGBA), contype=0, conaffinity=0, group=2)

    mesh = sleeve_mesh(gown, n_around=p.n_around, spacing=p.spacing)
    R0 = np.asarray(trajectory.waypoints[0].rotation)
    world_v = pos0[0] + _tool_T_vertices(mesh, p) @ R0.T
    m = spec.add_mesh(name="sleeve_mesh")
    m.uservert = world_v.ravel().tolist()
    m.userface = mesh.faces.ravel().tolist()
    flex = spec.worldbody.make_flex(name="sleeve", type="mesh", dim=2, dof="full",
                                    mesh="sleeve_mesh", radius=p.vertex_radius,
                                    mass=gown.sleeve_mass(), equality=1)
    flex.friction = [p.friction, 0.005, 0.0001]
    flex.condim = 3
    flex.selfcollide = mujoco.mjtFlexSelf.mjFLEXSELF_NONE
    flex.contype = 1
    flex.conaffinity = 1
    flex.rgba = list(CLOTH_RGBA)
    if p.bending_stiffness > 0:
        t, nu = p.bending_thickness, BENDING_POISSON
        opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
        flex.elastic2d = 1  # bending only: stretch stays the edge equality's
        flex.thickness = t
        flex.poisson = nu
        flex.young = 12.0 * p.bending_stiffness * (1.0 - nu * nu) / t**3
    held = _held_vertices(mesh, p)
    for i in held:
        eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_BODY,
                               name1=f"sleeve_{i}", name2="tool")
        eq.data[:3] = [0.0, 0.0, 0.0]
        eq.solref = [p.connect_timeconst or 2 * p.timestep, 1.0]
        eq.solimp = list(p.constraint_solimp)
    for eq in spec.equalities:  # the flex's edge-length equality, made by make_flex
        if eq.type == mujoco.mjtEq.mjEQ_FLEX:
            eq.solref = [p.edge_timeconst or 2 * p.timestep, 1.0]
            eq.solimp = list(p.constraint_solimp)
    model = spec.compile()
    # the flex's vertex joints exist only in the compiled model: damp them there
    vbody = model.flex_vertbodyid[model.flex_vertadr[0]:model.flex_vertadr[0]
                                  + model.flex_vertnum[0]]
    for b in vbody:
        adr, n = model.body_dofadr[b], model.body_dofnum[b]
        model.dof_damping[adr:adr + n] = model.body_mass[b] * 9.81 / p.terminal_speed
    arm_geoms = np.array([i for i in range(model.ngeom) if model.geom(i).name.startswith("arm/")])
    vert0 = int(model.flex_vertadr[0])
    # the flex keeps the mesh's vertex order (checked: the ring indices below rely on it)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    if not np.allclose(data.flexvert_xpos[vert0:vert0 + len(world_v)], world_v, atol=1e-6):
        raise RuntimeError("the compiled flex reordered the sleeve's vertices")
    return PullScene(model=model, mesh=mesh, arm_geoms=arm_geoms,
                     tool_mocap=int(model.body("tool").mocapid[0]),
                     tool_geom=int(model.geom("tool_box").id), flex_vert0=vert0, held=held,
                     arm=arm, trajectory=trajectory, params=p,
                     arm_mocaps=(int(model.body("arm_upper").mocapid[0]),
                                 int(model.body("arm_lower").mocapid[0])) if movable_arm else ())


def _add_body(spec: mujoco.MjSpec, participant, p: ClothParams) -> None:
    """The participant's body (less the arms) and wheelchair as static geoms."""
    from taskcentric.dressing.body import body_capsules, wheelchair_parts

    fr = [p.friction, 0.005, 0.0001]
    for k, c in enumerate(body_capsules(participant)):
        spec.worldbody.add_geom(name=f"body/{c.segment}_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                                fromto=[*c.p0, *c.p1], size=[c.radius, 0.0, 0.0],
                                rgba=list(SKIN_RGBA), friction=fr, contype=1, conaffinity=1,
                                group=1)
    boxes, wheels = wheelchair_parts(participant)
    for b in boxes:
        spec.worldbody.add_geom(name=f"chair/{b.name}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                pos=list(b.centre), size=list(b.half), rgba=list(CHAIR_RGBA),
                                friction=fr, contype=1, conaffinity=1, group=1)
    for w in wheels:
        spec.worldbody.add_geom(name=f"chair/{w.name}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                pos=list(w.centre), quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0],
                                size=[w.radius, w.half_width, 0.0], rgba=list(CHAIR_RGBA),
                                friction=fr, contype=1, conaffinity=1, group=1)


def tool_first_hit(scene: PullScene, spacing: float = 0.01) -> float:
    """The arc length [m] along the path where the tool's box first touches an arm
    capsule (``inf`` when it never does)."""
    m = scene.model
    d = mujoco.MjData(m)
    pos, quat = scene.trajectory.sample(spacing)
    L = scene.trajectory.length
    fromto = np.zeros(6)
    for i, (x, q) in enumerate(zip(pos, quat, strict=True)):
        d.mocap_pos[scene.tool_mocap] = x
        d.mocap_quat[scene.tool_mocap] = q
        mujoco.mj_kinematics(m, d)
        for g in scene.arm_geoms:
            if mujoco.mj_geomDistance(m, d, scene.tool_geom, int(g), 0.01, fromto) < 0.0:
                return L * i / max(1, len(pos) - 1)
    return math.inf


def tool_hits_arm(scene: PullScene, spacing: float = 0.01) -> bool:
    """True when the tool's box touches an arm capsule anywhere on its path."""
    return math.isfinite(tool_first_hit(scene, spacing))


def arm_contact_force(model: mujoco.MjModel, data: mujoco.MjData, arm_geoms: NDArray[np.int64]
                      ) -> NDArray[np.float64]:
    """The net force (3,) [N] the cloth exerts on the arm (world frame)."""
    n = data.ncon
    if n == 0:
        return np.zeros(3)
    con = data.contact
    g = con.geom[:n]
    adr = con.efc_address[:n]
    is_arm = np.isin(g, arm_geoms)
    use = (is_arm[:, 0] ^ is_arm[:, 1]) & (adr >= 0)
    if not use.any():
        return np.zeros(3)
    adr = adr[use]
    f_local = np.stack([data.efc_force[adr], data.efc_force[adr + 1], data.efc_force[adr + 2]],
                       axis=1)
    frame = con.frame[:n][use].reshape(-1, 3, 3)  # rows: normal, tangent 1, tangent 2
    f_world = np.einsum("ki,kij->kj", f_local, frame)  # force on the second object
    sign = np.where(is_arm[use][:, 1], 1.0, -1.0)
    return (sign[:, None] * f_world).sum(axis=0)


def set_state(scene: PullScene, data: mujoco.MjData, frame: NDArray[np.float64]) -> None:
    """Load a recorded frame of :func:`simulate_pull` into ``data`` (then ``mj_forward``).

    A frame of :func:`frame_now` on a movable arm carries the arm's mocap poses too
    (position (3), quaternion wxyz (4) per mocap body, after the tool's)."""
    nq = scene.model.nq
    data.qpos[:] = frame[:nq]
    data.mocap_pos[scene.tool_mocap] = frame[nq:nq + 3]
    data.mocap_quat[scene.tool_mocap] = frame[nq + 3:nq + 7]
    if scene.arm_mocaps and len(frame) >= nq + 7 + 7 * len(scene.arm_mocaps):
        for k, mid in enumerate(scene.arm_mocaps):
            a = nq + 7 + 7 * k
            data.mocap_pos[mid] = frame[a:a + 3]
            data.mocap_quat[mid] = frame[a + 3:a + 7]
    mujoco.mj_forward(scene.model, data)


def frame_now(scene: PullScene, data: mujoco.MjData) -> NDArray[np.float64]:
    """The state of ``data`` as a frame for :func:`set_state`: ``[qpos, tool position (3),
    tool quaternion wxyz (4)]`` and, on a movable arm, each arm mocap body's position and
    quaternion."""
    parts = [data.qpos, data.mocap_pos[scene.tool_mocap], data.mocap_quat[scene.tool_mocap]]
    for mid in scene.arm_mocaps:
        parts += [data.mocap_pos[mid], data.mocap_quat[mid]]
    return np.concatenate(parts)


def _quat_between(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest rotation (quaternion wxyz) taking unit vector ``a`` to unit vector ``b``."""
    c = float(np.dot(a, b))
    if c < -1.0 + 1e-9:  # opposite: a half turn about any axis normal to a
        n = np.cross(a, [1.0, 0.0, 0.0])
        n = n if np.linalg.norm(n) > 1e-6 else np.cross(a, [0.0, 1.0, 0.0])
        return np.concatenate([[0.0], n / np.linalg.norm(n)])
    q = np.concatenate([[1.0 + c], np.cross(a, b)])
    return q / np.linalg.norm(q)


def set_arm_pose(scene: PullScene, data: mujoco.MjData, arm: ArmGeometry) -> None:
    """Move a movable arm's capsules (``build_scene(..., movable_arm=True)``) to the posed
    ``arm`` (the same participant's arm: its segment lengths and radii are the scene's).

    The capsules are round about their axes, so each mocap body takes the smallest
    rotation from the scene's arm's axis to ``arm``'s: the upper arm about the shoulder
    joint, the forearm with the hand and fist placed at the new elbow. Takes effect at
    the next ``mj_step`` (or ``mj_kinematics``)."""
    if not scene.arm_mocaps:
        raise ValueError("the scene's arm is static; build it with movable_arm=True")
    up, low = scene.arm_mocaps
    data.mocap_pos[up] = arm.shoulder
    data.mocap_quat[up] = _quat_between(scene.arm.upper_arm_axis, arm.upper_arm_axis)
    data.mocap_pos[low] = arm.elbow
    data.mocap_quat[low] = _quat_between(scene.arm.forearm_axis, arm.forearm_axis)


def rings_now(scene: PullScene, data: mujoco.MjData) -> list[NDArray[np.float64]]:
    """Every ring's current points, (n_around, 3) each, armhole first."""
    x = data.flexvert_xpos[scene.flex_vert0:scene.flex_vert0 + len(scene.mesh.vertices)]
    return [x[scene.mesh.ring(j)] for j in range(scene.mesh.n_along)]


def _judge(scene: PullScene, d: mujoco.MjData, target: float, peak: float, collision: bool,
           stopped: bool, p: ClothParams) -> Verdict:
    """The outcome if the pull ended now with ``target`` [m] to reach."""
    x = d.flexvert_xpos[scene.flex_vert0:scene.flex_vert0 + len(scene.mesh.vertices)]
    if not np.isfinite(x).all():
        return Verdict("caught", "unstable")
    rings = rings_now(scene, d)
    poly = scene.arm.polyline()
    return classify(armhole=ring_placement(rings[0], poly), target_s=target,
                    dressed=dressed_length(rings, poly), peak_force=peak,
                    tool_collision=collision, force_stopped=stopped, snag_force=p.snag_force)


def simulate_pull(scene: PullScene, subtask: Subtask = "forearm", *, record_every: float = 0.0,
                  ) -> tuple[PullResult, list[NDArray[np.float64]]]:
    """Run the pull of ``scene``; returns its result and, with ``record_every`` > 0 [s],
    the state at that interval (for pictures: :func:`set_state`), each
    ``[qpos, tool position (3), tool quaternion wxyz (4)]``."""
    t_wall = time.perf_counter()
    m, p = scene.model, scene.params
    d = mujoco.MjData(m)
    first_hit = tool_first_hit(scene)
    collision = math.isfinite(first_hit)
    target = target_arc_length(scene.arm, subtask)
    frames: list[NDArray[np.float64]] = []
    pos, quat = scene.trajectory.at(np.array([0.0]))
    d.mocap_pos[scene.tool_mocap] = pos[0]
    d.mocap_quat[scene.tool_mocap] = quat[0]
    mujoco.mj_forward(m, d)
    L = scene.trajectory.length
    n_settle = int(round(p.settle_time / p.timestep))
    n_move = int(math.ceil(L / p.speed / p.timestep))
    peak, force_now, stopped, stable = 0.0, 0.0, False, True
    trace: list[tuple[float, float]] = []
    rec_k = int(round(record_every / p.timestep)) if record_every > 0 else 0
    steps = 0
    s_done = 0.0
    n_vert = len(scene.mesh.vertices)
    poly = scene.arm.polyline()
    labels = [w.label for w in scene.trajectory.waypoints]
    s_elbow = math.inf
    if subtask == "whole_arm" and labels[:2] == ["start", "elbow"]:
        s_elbow = float(np.linalg.norm(scene.trajectory.waypoints[1].position
                                       - scene.trajectory.waypoints[0].position))
    n_total = n_settle + n_move
    if collision and p.skip_on_tool_collision:
        # the outcome is decided; a whole-arm pull whose tool hits the arm only after the
        # elbow still runs its forearm stage, for the forearm's label
        n_total = (n_settle + int(math.ceil(s_elbow / p.speed / p.timestep)) + 1
                   if first_hit > s_elbow else 0)
    stage: Verdict | None = None
    fore_target = target_arc_length(scene.arm, "forearm")
    for k in range(n_total):
        if k >= n_settle:
            s_done = min(L, (k - n_settle + 1) * p.timestep * p.speed)
            pos, quat = scene.trajectory.at(np.array([s_done]))
            d.mocap_pos[scene.tool_mocap] = pos[0]
            d.mocap_quat[scene.tool_mocap] = quat[0]
        mujoco.mj_step(m, d)
        steps += 1
        if k % p.check_every == 0:
            if not np.isfinite(d.qpos).all():
                stable = False
                break
            f = float(np.linalg.norm(arm_contact_force(m, d, scene.arm_geoms)))
            force_now = f
            peak = max(peak, f) if k >= n_settle else peak
            trace.append((d.time, f))
            if k >= n_settle and f >= p.force_stop:
                stopped = True
                break
        if stage is None and s_done >= s_elbow:
            stage = _judge(scene, d, fore_target, peak, first_hit <= s_elbow, False, p)
        if rec_k and k % rec_k == 0:
            frames.append(np.concatenate([d.qpos, d.mocap_pos[scene.tool_mocap],
                                          d.mocap_quat[scene.tool_mocap]]))
    x = d.flexvert_xpos[scene.flex_vert0:scene.flex_vert0 + n_vert]
    if not np.isfinite(x).all() or np.linalg.norm(x - scene.arm.shoulder, axis=1).max() > 3.0:
        stable = False
    rings = rings_now(scene, d) if stable else []
    if stable:
        arm_place = ring_placement(rings[0], poly)
        dressed = dressed_length(rings, poly)
    else:
        arm_place = RingPlacement(0.0, math.inf, 0.0, True)
        dressed = 0.0
    verdict = classify(armhole=arm_place, target_s=target, dressed=dressed, peak_force=peak,
                       tool_collision=collision, force_stopped=stopped, snag_force=p.snag_force)
    if not stable:
        verdict = Verdict("caught", "unstable")
    if math.isfinite(s_elbow) and stage is None:  # stopped (or skipped) before the elbow
        stage = verdict
    if stage is not None and not stable:
        stage = Verdict("caught", "unstable")
    result = PullResult(
        outcome=verdict.outcome, reason=verdict.reason, dressed_length=dressed,
        dressed_fraction=dressed / scene.arm.dims.length,
        target_fraction=min(1.0, dressed / target), armhole_s=arm_place.s,
        armhole_winding=arm_place.winding, peak_force=peak, final_force=force_now,
        tool_collision=collision, force_stopped=stopped, path_done=s_done / L if L else 1.0,
        stable=stable, sim_seconds=float(d.time), wall_seconds=time.perf_counter() - t_wall,
        steps=steps, forearm_outcome=stage.outcome if stage else "",
        forearm_reason=stage.reason if stage else "", force_trace=trace,
    )  # fmt: skip
    return result, frames
