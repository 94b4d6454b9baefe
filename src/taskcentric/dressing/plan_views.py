"""Pictures of a dressing plan: each subtask's person and robot configuration, three views.

For every subtask of a plan (the ``plan.json`` dictionary of ``taskcentric dressing
plan``) one MuJoCo scene holds, in the person frame (x forward, y to the person's
left, z up from the floor; the MuJoCo world frame here):

* the seated participant (:func:`taskcentric.dressing.body.body_capsules`) in skin
  colour, the subtask's arm posed by its ``arm_angles_deg`` and highlighted, the
  other arm at its last pose planned before this subtask (or a resting pose);
* the wheelchair (:func:`taskcentric.dressing.body.wheelchair_parts`);
* the PR2 in greys, its base at the plan's ``base`` {x, y, theta}, the torso lift at
  ``torso`` and the right arm at the first entry of ``joint_path`` (the pose where the
  pull starts), the left arm tucked;
* the tool's path (a line through the ``waypoints``, a small sphere at each) and the
  sleeve holder (the original's 0.08 x 0.12 x 0.015 m ``gown_holder_tool``) at the
  first waypoint.

Each subtask is rendered offscreen from three viewpoints (``front``: a
three-quarter view from in front of the person on the side away from the robot;
``side``: in profile from the side away from the robot (from the dressed arm's side
when the robot stands straight ahead); ``top``: from above, the person's front
toward the top of the image) and the three views are also put side by side in one
labelled figure ("Step 1: right forearm"). Rendering needs an offscreen OpenGL
context: EGL by default, OSMesa with ``MUJOCO_GL=osmesa`` (see
:mod:`taskcentric.models.render`).

:func:`example_plan` builds a plan by hand (the policy's waypoints, one IK solution
per waypoint, no optimization) for tests and examples.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from taskcentric.dressing.arm import DOF_NAMES, SIDES  # noqa: E402
from taskcentric.dressing.participant import Participant  # noqa: E402
from taskcentric.errors import InvalidInputError, TaskcentricError  # noqa: E402

FloatArray = NDArray[np.float64]

VIEWS: tuple[str, ...] = ("front", "side", "top")
"""The three viewpoints, in the order of the returned paths."""
REST_POSE_DEG = (75.0, 40.0, 15.0, 75.0)
"""A resting arm for the arm not being dressed: the upper arm a little forward of
hanging, the forearm toward the lap (free of the body and the armrests of every
built-in participant; a hanging arm touches the armrest's inner face)."""

SKIN_RGBA = (0.91, 0.76, 0.65, 1.0)
DRESSED_RGBA = (0.93, 0.50, 0.16, 1.0)
"""The arm being dressed: orange, to stand out from the skin and the greys."""
CHAIR_RGBA = (0.22, 0.24, 0.30, 1.0)
WHEEL_RGBA = (0.12, 0.12, 0.14, 1.0)
FLOOR_RGBA = (0.93, 0.93, 0.93, 1.0)
ROBOT_GREYS = {"base": (0.42, 0.43, 0.46, 1.0), "torso": (0.70, 0.71, 0.73, 1.0),
               "head": (0.48, 0.49, 0.52, 1.0), "right": (0.60, 0.61, 0.64, 1.0),
               "left": (0.74, 0.75, 0.77, 1.0)}
PATH_RGBA = (0.05, 0.45, 0.85, 1.0)
HOLDER_RGBA = (0.10, 0.65, 0.25, 1.0)
HOLDER_SIZE = (0.08, 0.12, 0.015)
"""The sleeve holder's full extents [m] along the tool's x, y, z (``gown_holder_tool``)."""
MAX_SIDE_PX = 4096
FOVY_DEG = 30.0
"""The cameras' vertical field of view [deg]: narrower than MuJoCo's 45 (less
perspective distortion of the wheel nearest the camera)."""
LEFT_ARM_REST = (0.25, 1.25, 0.0, -2.0, 0.0, -0.5, 0.0)
"""The PR2's idle left arm [rad]: lowered beside the torso, elbow folded (clear of the
person and out of the way of the right arm in the pictures)."""


@dataclass(frozen=True)
class _Cam:
    lookat: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float


# ---------------------------------------------------------------------- plan access
def _angles(sub: Mapping) -> tuple[float, float, float, float]:
    a = sub.get("arm_angles_deg")
    if isinstance(a, Mapping):
        try:
            return tuple(float(a[n]) for n in DOF_NAMES)  # type: ignore[return-value]
        except KeyError as e:
            raise InvalidInputError("arm_angles_deg", dict(a), f"the keys {', '.join(DOF_NAMES)}"
                                    ) from e
    if a is not None and len(a) == 4:
        return tuple(float(v) for v in a)  # type: ignore[return-value]
    raise InvalidInputError("arm_angles_deg", a, f"a mapping with {', '.join(DOF_NAMES)}")


def _side(sub: Mapping) -> str:
    side = sub.get("arm")
    if side not in SIDES:
        raise InvalidInputError("subtask arm", side, choices=SIDES)
    return str(side)


def _subtasks(plan: Mapping) -> list[Mapping]:
    subs = plan.get("subtasks") if isinstance(plan, Mapping) else None
    if not isinstance(subs, Sequence) or isinstance(subs, str):
        raise InvalidInputError("plan.subtasks", subs, "a list of subtasks")
    return list(subs)


def other_arm_angles(plan: Mapping, index: int,
                     rest: Mapping[str, Sequence[float]] | None = None
                     ) -> tuple[float, float, float, float]:
    """The pose [deg] of the arm not dressed in subtask ``index``: its last pose planned
    in an earlier subtask, else its rest pose (``rest[side]``, default
    :data:`REST_POSE_DEG`)."""
    subs = _subtasks(plan)
    other = "left" if _side(subs[index]) == "right" else "right"
    for sub in reversed(subs[:index]):
        if _side(sub) == other:
            return _angles(sub)
    if rest is not None and other in rest:
        return tuple(float(v) for v in rest[other])  # type: ignore[return-value]
    return REST_POSE_DEG


def _other_arm_rests(subs: Sequence[Mapping], index: int) -> bool:
    """True when the arm not dressed in subtask ``index`` has no earlier planned pose."""
    other = "left" if _side(subs[index]) == "right" else "right"
    return not any(_side(s) == other for s in subs[:index])


def rest_poses(participant: Participant) -> dict[str, tuple[float, float, float, float]]:
    """Each arm's rest pose [deg]: the planner's
    (:func:`taskcentric.dressing.robot_scene.rest_pose`, the collision-free pose nearest
    a hanging arm with the forearm forward) when that module is there, else
    :data:`REST_POSE_DEG`. Takes a few seconds (a grid of self-collision checks)."""
    try:
        from taskcentric.dressing.robot_scene import rest_pose
    except ImportError:  # pragma: no cover - the planner's module is optional here
        return {s: REST_POSE_DEG for s in SIDES}
    return {s: rest_pose(participant, s) for s in SIDES}


def _quat_matrix(q_wxyz: Sequence[float]) -> FloatArray:
    R = np.zeros(9)
    q = np.asarray(q_wxyz, float)
    mujoco.mju_quat2Mat(R, q / np.linalg.norm(q))
    return R.reshape(3, 3)


# ---------------------------------------------------------------------- the scene
def _add_capsule(body, c, rgba, name: str) -> None:
    if c.p0 == c.p1:
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=list(c.p0),
                      size=[c.radius, 0, 0], rgba=list(rgba), contype=0, conaffinity=0)
    else:
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*c.p0, *c.p1],
                      size=[c.radius, 0, 0], rgba=list(rgba), contype=0, conaffinity=0)


def build_subtask_scene(plan: Mapping, participant: Participant, index: int, *,
                        width: int = 800, height: int = 600,
                        rest: Mapping[str, Sequence[float]] | None = None
                        ) -> tuple[mujoco.MjModel, mujoco.MjData, FloatArray]:
    """The MuJoCo model and data of subtask ``index`` (person frame = world frame), and
    the points (n, 3) [m] the views must show (person, robot base and arm, tool path).
    ``rest``: side -> the rest pose [deg] of an arm not yet dressed
    (:func:`other_arm_angles`)."""
    from taskcentric.dressing.body import body_capsules, wheelchair_parts
    from taskcentric.models.robot import ROBOT_PREFIX, add_robot, load_robot

    subs = _subtasks(plan)
    sub = subs[index]
    side = _side(sub)
    q_arm = _angles(sub)
    other = "left" if side == "right" else "right"
    spec = mujoco.MjSpec()
    spec.visual.global_.offwidth = max(width, 640)
    spec.visual.global_.offheight = max(height, 480)
    spec.visual.quality.shadowsize = 4096
    spec.visual.global_.fovy = FOVY_DEG
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.visual.headlight.specular = [0.05, 0.05, 0.05]
    spec.visual.rgba.haze = [1.0, 1.0, 1.0, 1.0]
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[1.0, 1.0, 1.0],
                     rgb2=[0.97, 0.97, 0.98], width=64, height=64)
    wb = spec.worldbody
    light = wb.add_light()
    light.pos = [0.6, -0.6, 3.0]
    light.dir = [-0.15, 0.15, -1.0]
    light.diffuse = [0.45, 0.45, 0.45]
    light.specular = [0.05, 0.05, 0.05]
    light.castshadow = True
    spec.add_material(name="floor", rgba=list(FLOOR_RGBA), emission=0.42, specular=0.0,
                      reflectance=0.0)
    wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.05],
                material="floor", contype=0, conaffinity=0)

    pts: list[FloatArray] = []
    for k, c in enumerate(body_capsules(participant)):
        _add_capsule(wb, c, SKIN_RGBA, f"body/{c.segment}_{k}")
        pts += [np.asarray(c.p0), np.asarray(c.p1)]
    for s, q, rgba in ((side, q_arm, DRESSED_RGBA),
                       (other, other_arm_angles(plan, index, rest), SKIN_RGBA)):
        arm = participant.pose(s, q)  # type: ignore[arg-type]
        for k, c in enumerate(arm.capsules):
            _add_capsule(wb, c, rgba, f"arm_{s}/{c.segment}_{k}")
        pts += [arm.fingertip, arm.elbow]
    boxes, wheels = wheelchair_parts(participant)
    for b in boxes:
        wb.add_geom(name=f"chair/{b.name}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(b.centre),
                    size=list(b.half), rgba=list(CHAIR_RGBA), contype=0, conaffinity=0)
    for w in wheels:
        wb.add_geom(name=f"chair/{w.name}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                    pos=list(w.centre), quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0],
                    size=[w.radius, w.half_width, 0], rgba=list(WHEEL_RGBA), contype=0,
                    conaffinity=0)

    wps = sub.get("waypoints") or []
    wp_pos = [np.asarray(w["position"], float) for w in wps]
    for k, p in enumerate(wp_pos):
        wb.add_geom(name=f"path/point_{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=p.tolist(),
                    size=[0.012, 0, 0], rgba=list(PATH_RGBA), contype=0, conaffinity=0)
        if k and np.linalg.norm(p - wp_pos[k - 1]) > 1e-6:
            wb.add_geom(name=f"path/segment_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                        fromto=[*wp_pos[k - 1], *p], size=[0.005, 0, 0], rgba=list(PATH_RGBA),
                        contype=0, conaffinity=0)
    pts += wp_pos
    if wps:
        holder = wb.add_body(name="holder", pos=list(wps[0]["position"]),
                             quat=list(map(float, wps[0]["quaternion_wxyz"])))
        holder.add_geom(name="holder/box", type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[s / 2 for s in HOLDER_SIZE], rgba=list(HOLDER_RGBA), contype=0,
                        conaffinity=0)

    robot = load_robot("pr2")
    add_robot(spec, wb, robot)
    for g in spec.geoms:
        if not g.name.startswith(ROBOT_PREFIX):
            continue
        rest = g.name[len(ROBOT_PREFIX):]
        part = ("right" if rest.startswith("right_") else "left" if rest.startswith("left_")
                else "head" if rest.startswith("head") else
                "torso" if rest.startswith("torso") else "base")
        g.rgba = list(ROBOT_GREYS[part])
        g.group = 0
    model = spec.compile()
    data = mujoco.MjData(model)
    base = sub.get("base") or {}
    try:
        qb = (float(base["x"]), float(base["y"]), float(base["theta"]))
    except (KeyError, TypeError) as e:
        raise InvalidInputError("subtask base", base, "a mapping with x, y [m] and theta [rad]"
                                ) from e
    for name, v in zip(("base_x", "base_y", "base_theta"), qb, strict=True):
        data.qpos[model.joint(ROBOT_PREFIX + name).qposadr[0]] = v
    data.qpos[model.joint(ROBOT_PREFIX + "torso").qposadr[0]] = float(sub.get("torso", 0.0))
    path = sub.get("joint_path") or []
    q_right = (np.asarray(path[0], float) if len(path) else
               robot.arm("right").posture("tucked"))
    for j, v in zip(robot.arm("right").joints, q_right, strict=True):
        data.qpos[model.joint(ROBOT_PREFIX + j.name).qposadr[0]] = v
    for j, v in zip(robot.arm("left").joints, LEFT_ARM_REST, strict=True):
        data.qpos[model.joint(ROBOT_PREFIX + j.name).qposadr[0]] = v
    if wp_pos:  # the head looks at the start of the pull
        _aim_head(model, data, robot, wp_pos[0])
    mujoco.mj_kinematics(model, data)
    for b in ("base_link", "torso_lift_link", "r_wrist_roll_link", "r_elbow_flex_link",
              "head_tilt_link"):
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_PREFIX + b)
        if bid >= 0:
            pts.append(data.xpos[bid].copy())
    # the base's footprint corners, so the whole robot stays in view
    bid = model.body(ROBOT_PREFIX + "base_link").id
    R, p0 = data.xmat[bid].reshape(3, 3), data.xpos[bid]
    pts += [p0 + R @ np.array([sx * 0.334, sy * 0.334, 0.0]) for sx in (-1, 1) for sy in (-1, 1)]
    # every geom's surface: its extreme points along the world axes
    for g in range(model.ngeom):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        pts += _geom_extremes(model, data, g)
    return model, data, np.stack(pts)


def _geom_extremes(model, data, g: int) -> list[FloatArray]:
    """Points on (or just outside) geom ``g`` at its extremes along ±x, ±y, ±z [m]."""
    c = data.geom_xpos[g]
    R = data.geom_xmat[g].reshape(3, 3)
    size = model.geom_size[g]
    t = model.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        half = np.abs(R) @ size  # the box's half extents along the world axes
    elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        half = np.abs(R[:, 2]) * size[1] + size[0]
    elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
        axis = R[:, 2]
        half = np.abs(axis) * size[1] + size[0] * np.sqrt(np.clip(1 - axis ** 2, 0, 1))
    elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = np.full(3, size[0])
    else:
        half = np.full(3, model.geom_rbound[g])
    return [c + sign * half[k] * np.eye(3)[k] for k in range(3) for sign in (-1.0, 1.0)]


def _aim_head(model, data, robot, target: FloatArray) -> None:
    from taskcentric.models.robot import ROBOT_PREFIX

    if len(robot.head_joints) < 2:
        return
    mujoco.mj_kinematics(model, data)
    bid = model.body(ROBOT_PREFIX + "head_tilt_link").id
    p = data.xpos[bid]
    theta = data.qpos[model.joint(ROBOT_PREFIX + "base_theta").qposadr[0]]
    d = np.asarray(target) - p
    pan = math.atan2(d[1], d[0]) - theta
    pan = (pan + math.pi) % (2 * math.pi) - math.pi
    tilt = math.atan2(-d[2], math.hypot(d[0], d[1]))  # +y rotation tips the head down
    for jd, v in zip(robot.head_joints[:2], (pan, tilt), strict=True):
        lo, hi = jd.soft if jd.soft is not None else (-math.inf, math.inf)
        data.qpos[model.joint(ROBOT_PREFIX + jd.name).qposadr[0]] = min(max(v, lo), hi)


def _fit(pts: FloatArray, azimuth: float, elevation: float, aspect: float,
         margin: float = 1.08) -> _Cam:
    """A free camera looking from ``azimuth``/``elevation`` [deg] whose picture holds every
    point of ``pts`` (n, 3) [m], the points' extent centred (perspective projection with
    the vertical field of view :data:`FOVY_DEG` and ``aspect`` = width / height)."""
    a, e = math.radians(azimuth), math.radians(elevation)
    fwd = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    ty = math.tan(math.radians(FOVY_DEG) / 2) / margin
    tx = ty * aspect
    look = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    dist = 1.0
    for _ in range(4):  # re-centre on the projected extent, then fit the distance
        r = pts - look
        u, v, w = r @ right, r @ up, r @ fwd
        dist = float(max(np.max(np.abs(u) / tx - w), np.max(np.abs(v) / ty - w), 0.3))
        depth = dist + w
        uc = 0.5 * (np.min(u / depth) + np.max(u / depth))
        vc = 0.5 * (np.min(v / depth) + np.max(v / depth))
        look = look + dist * (uc * right + vc * up)
    r = pts - look
    u, v, w = r @ right, r @ up, r @ fwd
    dist = float(max(np.max(np.abs(u) / tx - w), np.max(np.abs(v) / ty - w), 0.3))
    return _Cam(tuple(float(x) for x in look), dist, azimuth, elevation)


def _cameras(pts: FloatArray, side: str, robot_y: float, aspect: float
             ) -> dict[str, _Cam]:
    # front: in front of the person, on the side away from the robot
    away = -1.0 if robot_y > 0 else 1.0
    front_az = 180.0 + away * 35.0
    # side: in profile, from the side away from the robot (the robot stays behind the
    # person instead of hiding the arm), or from the dressed arm's side when the robot
    # stands straight in front
    if abs(robot_y) > 0.15:
        side_az = -90.0 if robot_y < 0 else 90.0
    else:
        side_az = 90.0 if side == "right" else -90.0
    return {"front": _fit(pts, front_az, -20.0, aspect),
            "side": _fit(pts, side_az, -12.0, aspect),
            "top": _fit(pts, 0.0, -89.0, aspect)}


def render_subtask(plan: Mapping, participant: Participant, index: int, *,
                   width: int = 800, height: int = 600,
                   rest: Mapping[str, Sequence[float]] | None = None
                   ) -> dict[str, NDArray[np.uint8]]:
    """RGB images (height, width, 3) of subtask ``index`` from each of :data:`VIEWS`."""
    if not (16 <= width <= MAX_SIDE_PX and 16 <= height <= MAX_SIDE_PX):
        raise InvalidInputError("image size", (width, height), f"16..{MAX_SIDE_PX} pixels")
    model, data, pts = build_subtask_scene(plan, participant, index, width=width,
                                           height=height, rest=rest)
    sub = _subtasks(plan)[index]
    cams = _cameras(pts, _side(sub), float(sub["base"]["y"]), width / height)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as e:  # noqa: BLE001 - no GL context on this machine
        raise TaskcentricError(
            f"cannot open an offscreen OpenGL context ({type(e).__name__}: {e}); install "
            "EGL (apt-get install libegl1 libgl1-mesa-dri) or set MUJOCO_GL=osmesa with "
            "libosmesa6 and PyOpenGL installed") from None
    out: dict[str, NDArray[np.uint8]] = {}
    try:
        opt = mujoco.MjvOption()
        opt.sitegroup[:] = 0
        for name in VIEWS:
            c = cams[name]
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = c.lookat
            cam.distance = c.distance
            cam.azimuth = c.azimuth
            cam.elevation = c.elevation
            renderer.update_scene(data, camera=cam, scene_option=opt)
            out[name] = renderer.render().copy()
    finally:
        renderer.close()
    return out


def step_title(index: int, sub: Mapping) -> str:
    """"Step 1: right forearm" for the subtask at ``index`` (0-based)."""
    what = {"forearm": "forearm", "upper_arm": "upper arm", "whole_arm": "whole arm"}.get(
        str(sub.get("subtask")), str(sub.get("subtask")))
    return f"Step {index + 1}: {_side(sub)} {what}"


VIEW_LABELS = {"front": "front view", "side": "side view", "top": "view from above"}


def _save_png(img: NDArray[np.uint8], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taskcentric.fileio import atomic_output

    with atomic_output(path) as tmp:
        plt.imsave(tmp, img, format="png")


def _save_combined(images: Mapping[str, NDArray[np.uint8]], title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taskcentric.fileio import atomic_output

    h, w = next(iter(images.values())).shape[:2]
    fig, axes = plt.subplots(1, len(images), figsize=(3.6 * len(images), 3.6 * h / w + 0.7),
                             dpi=150)
    try:
        for ax, (name, img) in zip(np.atleast_1d(axes), images.items(), strict=True):
            ax.imshow(img)
            ax.set_axis_off()
            ax.set_title(VIEW_LABELS.get(name, name), fontsize=10)
        fig.suptitle(title, fontsize=13, fontweight="bold")
        fig.tight_layout()
        with atomic_output(path) as tmp:
            fig.savefig(tmp, format="png", facecolor="white")
    finally:
        plt.close(fig)


def render_plan_views(plan: dict, participant: Participant, out_dir: Path, *,
                      width: int = 800, height: int = 600, combined: bool = True,
                      rest: Mapping[str, Sequence[float]] | None = None
                      ) -> dict[str, list[str]]:
    """Write, for each subtask ``i`` of ``plan["subtasks"]``, the PNGs
    ``subtask{i+1}_{arm}_{subtask}_{view}.png`` for each of :data:`VIEWS` (``width`` x
    ``height`` pixels) and, when ``combined``, ``subtask{i+1}_{arm}_{subtask}_views.png``
    (the three side by side under the title "Step i+1: arm subtask"). An arm not yet
    dressed is drawn at ``rest[side]`` (default :func:`rest_poses`, the planner's rest
    pose), an arm dressed earlier at its last planned pose.

    Returns:
        ``{"subtask1": [front, side, top(, combined)], ...}``: paths relative to
        ``out_dir``, the three views first.

    Raises:
        InvalidInputError: a subtask without arm, angles or base.
        TaskcentricError: no offscreen OpenGL context.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    subs = _subtasks(plan)
    if rest is None and any(_other_arm_rests(subs, i) for i in range(len(subs))):
        rest = rest_poses(participant)
    result: dict[str, list[str]] = {}
    for i, sub in enumerate(subs):
        stem = f"subtask{i + 1}_{_side(sub)}_{sub.get('subtask')}"
        images = render_subtask(plan, participant, i, width=width, height=height, rest=rest)
        names = []
        for view in VIEWS:
            name = f"{stem}_{view}.png"
            _save_png(images[view], out_dir / name)
            names.append(name)
        if combined:
            name = f"{stem}_views.png"
            title = step_title(i, sub)
            if not sub.get("joint_path"):
                title += " (no robot arm path: the arm is drawn tucked)"
            _save_combined(images, title, out_dir / name)
            names.append(name)
        result[f"subtask{i + 1}"] = names
    return result


# ---------------------------------------------------------------------- a hand-made plan
GRIPPER_CANDIDATES_DEG = tuple(range(0, 360, 30))
EXAMPLE_BASE = {"x": 0.3, "y": -1.0, "theta": 2.4}
"""A base pose [m, m, rad] from which the PR2's right arm, with the planner's grip,
reaches every waypoint of both default subtasks of :func:`example_plan` on
``male_50th`` at torso 0.2 m (found by a grid search; from {0.8, -0.3, 2.4} the arm
reaches neither the forearm's start nor the shoulder)."""


def _grip_candidates(side: str) -> list[FloatArray]:
    """Candidate ``tool_T_gripper`` (4, 4): the planner's grip
    (:data:`taskcentric.dressing.robot_scene.TOOL_T_GRIPPER`) when that module is there,
    then the gripper's approach axis (x) along the tool's travel direction (-x) or down
    onto the holder (-z), rolled about it in 30 deg steps, the gripper frame on the tool
    point."""
    out = []
    try:
        from taskcentric.dressing.robot_scene import TOOL_T_GRIPPER

        out.append(np.asarray(TOOL_T_GRIPPER[side], float))
    except ImportError:  # pragma: no cover - the planner's module is optional here
        pass
    bases = [np.array([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]]),  # x_g = -x_t
             np.array([[0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]])]  # x_g = -z_t
    for B in bases:
        for deg in GRIPPER_CANDIDATES_DEG:
            a = math.radians(deg)
            roll = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)],
                             [0, math.sin(a), math.cos(a)]])
            T = np.eye(4)
            T[:3, :3] = B @ roll
            out.append(T)
    return out


def _base_T(base: Mapping, footprint_to_base_link: Sequence[float]) -> FloatArray:
    c, s = math.cos(base["theta"]), math.sin(base["theta"])
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = [base["x"], base["y"], 0.0]
    T[:3, 3] += T[:3, :3] @ np.asarray(footprint_to_base_link, float)
    return T


def _solve_path(base: Mapping, torso: float, tool_pos: FloatArray, tool_quat: FloatArray,
                side: str = "right") -> tuple[int, FloatArray | None, FloatArray | None]:
    """The candidate grip with the most waypoints solved: (reached, joint path (n, 7) or
    None, person_T_gripper (n, 4, 4))."""
    from taskcentric.kinematics.solvers import make_solver
    from taskcentric.models.robot import ArmKinematics, load_robot

    robot = load_robot("pr2")
    kin = ArmKinematics(robot, "right")
    ik = make_solver(robot.ik_backend, kin, 0.1)
    person_T_base = _base_T(base, robot.footprint_to_base_link)
    base_T_person = np.linalg.inv(person_T_base)
    n = len(tool_pos)
    best: tuple[int, FloatArray | None, FloatArray | None] = (0, None, None)
    tools = np.tile(np.eye(4), (n, 1, 1))
    for k in range(n):
        tools[k, :3, :3] = _quat_matrix(tool_quat[k])
        tools[k, :3, 3] = tool_pos[k]
    for T_tg in _grip_candidates(side):
        goals = tools @ T_tg
        res = ik.solve(base_T_person @ goals, torso)
        sols = [res.for_goal(k) for k in range(n)]
        reached = 0
        while reached < n and len(sols[reached]):
            reached += 1
        if reached <= best[0]:
            continue
        if reached < n:
            best = (reached, None, None)
            continue
        # the solution of the first waypoint farthest from the limits' middle... keep it
        # simple: greedily the nearest solution to the previous waypoint's
        path = [sols[0][0]]
        ok = True
        for k in range(1, n):
            d = np.abs(sols[k] - path[-1]).max(axis=1)
            j = int(np.argmin(d))
            if d[j] > math.radians(40.0):
                ok = False
                break
            path.append(sols[k][j])
        if not ok:
            continue
        q = np.stack(path)
        T = person_T_base @ kin.fk(torso, q)
        best = (n, q, T)
        break
    return best


def example_plan(participant: Participant, subtasks: Sequence[tuple[str, str, Sequence[float]]]
                 = (("right", "forearm", (90.0, 60.0, 0.0, 20.0)),
                    ("right", "upper_arm", (80.0, 50.0, 0.0, 10.0))),
                 *, base: Mapping[str, float] | None = None, torso: float = 0.2,
                 spacing: float = 0.05) -> dict:
    """A plan dictionary in the ``plan.json`` format built by hand, not optimized: for
    each ``(arm, subtask, arm angles [deg])`` the policy's waypoints every ``spacing``
    [m], the PR2 base at ``base`` (default :data:`EXAMPLE_BASE`, mirrored in y for a left
    arm) and torso ``torso`` [m], and one IK solution per waypoint (the grip
    that reaches the most waypoints with no joint moving 40 deg or more between
    them). Subtasks the robot cannot reach from there get an empty ``joint_path`` and
    ``feasible: false``. For pictures and tests."""
    from taskcentric.dressing.policy import sleeve_trajectory

    subs = []
    for side, subtask, q in subtasks:
        b = dict(base or EXAMPLE_BASE)
        if base is None and side == "left":
            b = {"x": b["x"], "y": -b["y"], "theta": -b["theta"]}
        arm = participant.pose(side, q)  # type: ignore[arg-type]
        pos, quat = sleeve_trajectory(arm, subtask).sample(spacing)  # type: ignore[arg-type]
        labels = ["start" if k == 0 else "end" if k == len(pos) - 1 else "via"
                  for k in range(len(pos))]
        reached, path, T = _solve_path(b, torso, pos, quat, side)
        sub = {
            "arm": side, "subtask": subtask,
            "arm_angles_deg": dict(zip(DOF_NAMES, map(float, q), strict=True)),
            "base": b, "torso": float(torso),
            "waypoints": [{"label": lab, "position": p.tolist(), "quaternion_wxyz": qq.tolist()}
                          for lab, p, qq in zip(labels, pos, quat, strict=True)],
            "gripper_waypoints": [] if T is None else [
                {"position": t[:3, 3].tolist(), "quaternion_wxyz": _mat_quat(t[:3, :3])}
                for t in T],
            "joint_path": [] if path is None else path.tolist(),
            "reach": reached / len(pos), "manipulability": None, "torque_cost": None,
            "stretch_m": None, "feasible": path is not None, "score": None,
        }  # fmt: skip
        subs.append(sub)
    return {"format": "taskcentric-dressing-plan/1",
            "participant": {"name": participant.name, "file": None},
            "robot_arm": "right", "subtasks": subs,
            "sequence": " then ".join(f"{s['arm']} {s['subtask']}" for s in subs),
            "plan_seconds": 0.0, "seed": 0, "version": "", "command": "example_plan",
            "pictures": {}, "feasibility": {}}


def _mat_quat(R: FloatArray) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q.tolist()
