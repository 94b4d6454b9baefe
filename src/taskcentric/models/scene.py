"""The scene every question is asked of: robot + person + furniture in one MuJoCo model.

A :class:`Scene` composes a room file, a person profile and a robot file into
one ``MjSpec``-built model with a typed parameter map::

    base_x, base_y, base_theta, torso          the robot configuration
    bed/height, bed/head_rest, ...             furniture DoF (roles from the room file)
    person/offset_x, person/offset_y, ...      where the person is (uncontrollable)
    person/neck_rotation                       free parameters (maximized over)

Two variants: ``optimization`` grows furniture by a safety margin (default
3 cm) and the person's cross-sections by 30 % (original_system.md §2.1);
``exact`` is the test geometry. Collision queries check only the pairs that
matter, by collision bits: the moving arm against everything else, or the
whole robot against the environment.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError
from taskcentric.models import human
from taskcentric.models import room as room_mod
from taskcentric.models.furniture import RAY_COLLISION_GROUP
from taskcentric.models.robot import (
    ROBOT_PREFIX,
    RobotDesc,
    add_robot,
    arm_joint_names,
    link_body_name,
    load_robot,
)
from taskcentric.spatial import invert_transform, make_transform

FloatArray = NDArray[np.float64]
Variant = Literal["optimization", "exact"]
VARIANTS: tuple[Variant, ...] = ("optimization", "exact")
Role = Literal["controllable", "uncontrollable", "fixed", "free"]

ROBOT_PARAMETERS = ("base_x", "base_y", "base_theta", "torso")
# room parameter name -> keyword of the person posture functions
PERSON_KEYWORDS = {
    "person/offset_x": "offset_x",
    "person/offset_y": "offset_y",
    "person/yaw": "yaw",
    "person/neck_rotation": "neck_rotation",
}

# The arm not in use is held tucked in front of the torso (the PR2's standard
# tuck), inside the base footprint.
TUCK = {
    "left": (0.06024, 1.248526, 1.789070, -1.683386, -1.7343417, -0.0962141, -0.0864407),
    "right": (-0.023593, 1.1072800, -1.5566882, -2.124408, -1.4175, -1.8417, 0.21436),
}


@dataclass(frozen=True)
class Parameter:
    """One scene parameter. Lengths [m], angles [rad].

    ``role``: ``controllable`` (part of a configuration, optimized),
    ``uncontrollable`` (sampled: ``sigma`` is its Monte Carlo error, ``bounds``
    its offline sweep range), ``fixed`` (``default`` always), ``free``
    (maximized over when scoring, over ``values``).
    """

    name: str
    role: Role
    bounds: tuple[float, float]
    default: float
    sigma: float = 0.0
    values: tuple[float, ...] = ()


class Scene:
    """Robot, person and furniture composed into one MuJoCo model.

    Args:
        room: a room name (``bed``, ``bed_no_wall``, ``wheelchair``) or room file.
        person: a person name (``male_50th``) or person file.
        robot: a robot name (``pr2``) or robot file.
        variant: ``optimization`` (inflated geometry) or ``exact``.
        margin_m: furniture safety margin of the optimization variant [m].
        base_margin_m: horizontal margin around the robot's base in the optimization
            variant [m]; ``None`` derives it from the room's base error model: one
            standard deviation of the displacement of the base's side, ``sqrt(
            sigma_xy^2 + (w sigma_theta)^2)`` with ``w`` the base's half width (3.1 cm
            for 1 cm and 5 deg). The 3 cm furniture margin alone lets a base parked
            3 cm from the bed touch it under a 5 deg heading error; measured on
            wiping the mouth (paper budget, 200 trials): no base margin 69 %
            success, one sigma 93 %, two sigma 87 % (the base is then kept too far
            from the bed to reach the mouth robustly).
        vision_rays_block: the laptop's eye-to-screen rays are obstacles.
        extend: called with the MjSpec before it is compiled, to add bodies (a
            simulator's obstacles); geoms in collision group 1 without the robot
            prefix count as environment.
    """

    def __init__(
        self,
        room: str | room_mod.Room = "bed",
        person: str | human.PersonProfile = "male_50th",
        robot: str | RobotDesc = "pr2",
        *,
        variant: Variant = "optimization",
        margin_m: float = 0.03,
        base_margin_m: float | None = None,
        vision_rays_block: bool = True,
        extend: Callable[[mujoco.MjSpec], None] | None = None,
    ) -> None:
        if variant not in VARIANTS:
            raise InvalidInputError("variant", variant, choices=VARIANTS)
        if not 0.0 <= margin_m <= 0.3:
            raise InvalidInputError("margin_m", margin_m, "a safety margin in [0, 0.3] m")
        self.room = room if isinstance(room, room_mod.Room) else room_mod.load_room(room)
        self.person = (
            person if isinstance(person, human.PersonProfile) else human.load_person(person)
        )
        self.robot = robot if isinstance(robot, RobotDesc) else load_robot(robot)
        self.variant = variant
        self.margin_m = margin_m if variant == "optimization" else 0.0
        if base_margin_m is None:
            err = self.room.robot.error
            half_w = max((max(sh.size[:2]) / 2 for sh in self.robot.base_collision
                          if sh.type == "box"), default=0.0)
            base_margin_m = float(np.hypot(max(err.get("x", 0.0), err.get("y", 0.0)),
                                           half_w * err.get("theta", 0.0)))
        if not 0.0 <= base_margin_m <= 0.5:
            raise InvalidInputError("base_margin_m", base_margin_m, "a margin in [0, 0.5] m")
        self.base_margin_m = base_margin_m if variant == "optimization" else 0.0

        spec = mujoco.MjSpec()
        spec.modelname = f"taskcentric_{self.room.name}_{variant}"
        # Kinematics only; and the parent filter off: every robot body hangs from the
        # world body through its base joints, which would otherwise hide its contacts
        # with everything welded to the world (bed frame, wall). Which pairs count is
        # decided by the collision bits instead (see _set_mode).
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY) | int(
            mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
        )
        _add_lights(spec)
        room_mod.add_room(spec, self.room, inflate_m=self.margin_m)
        human.add_person(spec, spec.worldbody, self.person, inflate=variant == "optimization")
        add_robot(spec, spec.worldbody, self.robot, base_inflate_m=self.base_margin_m)
        # The shoulder housing (pan and lift links) sits in the torso shell on the
        # real robot: those pairs are never contacts.
        for side in self.robot.arms:
            for joint in self.robot.arm(side).joints[:2]:
                ex = spec.add_exclude()
                ex.bodyname1 = f"{ROBOT_PREFIX}torso_lift_link"
                ex.bodyname2 = link_body_name(joint.name)
        if extend is not None:  # extra bodies (a simulator's obstacles), before compiling
            extend(spec)
        self.spec = spec
        try:
            self.model = spec.compile()
        except (ValueError, mujoco.FatalError) as e:  # MuJoCo refuses what the files describe
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ModelFileError(
                f"{self.room.source} + {self.robot.source}",
                f"MuJoCo cannot build this room, person and robot together: {first}",
            ) from None
        self.data = mujoco.MjData(self.model)
        self._classify_geoms(vision_rays_block)
        self._qadr = {
            self.model.joint(j).name: int(self.model.jnt_qposadr[j]) for j in range(self.model.njnt)
        }
        self.arm_qpos_adr = {
            side: np.array([self._qadr[n] for n in arm_joint_names(self.robot, side)])
            for side in self.robot.arms
        }
        self.parameters = self._build_parameters()
        # the arms' rest posture: the PR2 tuck when known, else the file's 'tucked'
        self._rest = {
            side: np.clip(TUCK[side], *self.robot.arm(side).limits("soft"))
            if (self.robot.name == "pr2" and side in TUCK)
            else self.robot.arm(side).posture("tucked")
            for side in self.robot.arms
        }
        self._values: dict[str, float] = {}
        self.active_arm = "left" if "left" in self.robot.arms else next(iter(self.robot.arms))
        self.configure({})

    # ------------------------------------------------------------------ parameters
    def _build_parameters(self) -> dict[str, Parameter]:
        rb = self.room.robot_bounds
        params: dict[str, Parameter] = {}
        torso_soft = self.robot.torso.soft or (0.0, 0.0)
        for name, key in zip(ROBOT_PARAMETERS, ("x", "y", "theta", "torso")):
            lo, hi = rb[key]
            if name == "torso":
                lo, hi = max(lo, torso_soft[0]), min(hi, torso_soft[1])
                if lo > hi:
                    raise InvalidInputError(
                        "robot.bounds.torso", list(rb[key]),
                        f"torso bounds overlapping the robot's torso range "
                        f"[{torso_soft[0]:g}, {torso_soft[1]:g}] m", source=self.room.source)
            params[name] = Parameter(name, "controllable", (lo, hi), 0.5 * (lo + hi))
        for name, ps in self.room.parameters.items():
            params[name] = Parameter(
                name,
                ps.role,
                tuple(ps.bounds),
                float(ps.default),
                float(ps.sigma or 0.0),
                tuple(ps.values or ()),
            )
        return params

    def parameter_names(self, role: Role | None = None) -> list[str]:
        return [n for n, p in self.parameters.items() if role is None or p.role == role]

    def _param(self, name: str) -> Parameter:
        if name not in self.parameters:
            raise UnknownNameError("scene parameter", name, self.parameters)
        return self.parameters[name]

    @property
    def values(self) -> dict[str, float]:
        """The current value of every parameter."""
        return dict(self._values)

    # ------------------------------------------------------------------ configure
    def configure(self, values: Mapping[str, float], *, arm: str | None = None) -> None:
        """Set parameters (others keep their current or default values) and run kinematics."""
        for k in values:
            self._param(k)
        if arm is not None:
            self.robot.arm(arm)
            self.active_arm = arm
        merged = {n: p.default for n, p in self.parameters.items()}
        merged.update(self._values)
        merged.update({k: float(v) for k, v in values.items()})
        for n, p in self.parameters.items():
            if p.role == "fixed":
                merged[n] = p.default
        self._values = merged
        qpos = self.data.qpos
        qpos[:] = self.model.qpos0
        qpos[self._qadr[f"{ROBOT_PREFIX}base_x"]] = merged["base_x"]
        qpos[self._qadr[f"{ROBOT_PREFIX}base_y"]] = merged["base_y"]
        qpos[self._qadr[f"{ROBOT_PREFIX}base_theta"]] = merged["base_theta"]
        qpos[self._qadr[f"{ROBOT_PREFIX}torso"]] = merged["torso"]
        for side, adr in self.arm_qpos_adr.items():
            qpos[adr] = self._rest[side]
        for name, v in merged.items():
            if name in self._qadr:  # furniture joints named as parameters
                qpos[self._qadr[name]] = v
        support = room_mod.support_for(self.room, merged)
        kw = {PERSON_KEYWORDS[k]: v for k, v in merged.items() if k in PERSON_KEYWORDS}
        if self.room.person_support == "wheelchair":
            posture = human.posture_seated_in_wheelchair(self.person, support, **kw)
        else:
            kw.pop("yaw", None)
            posture = human.posture_supine_on_bed(self.person, support, **kw)
        for jn, v in posture.items():
            qpos[self._qadr[jn]] = v
        mujoco.mj_kinematics(self.model, self.data)

    # ------------------------------------------------------------------ frames
    def world_T_base(self) -> FloatArray:
        """World pose of the robot's ``base_link``, ``(4, 4)``."""
        b = self.model.body(f"{ROBOT_PREFIX}base_link").id
        return make_transform(self.data.xpos[b], self.data.xmat[b].reshape(3, 3))

    def world_T_frame(self, frame: str) -> FloatArray:
        """World pose of a person frame (``head``, ``knee_left``...), ``(4, 4)``."""
        if frame not in human.FRAMES:
            raise UnknownNameError("body frame", frame, human.FRAMES)
        s = self.model.site(f"person/{frame}").id
        return make_transform(self.data.site_xpos[s], self.data.site_xmat[s].reshape(3, 3))

    def goals_world(self, task) -> FloatArray:
        """World poses ``(n_goals, 4, 4)`` of a task's goals in the current configuration."""
        frames = {f: self.world_T_frame(f) for f in set(task.frames)}
        F = np.stack([frames[g.frame] for g in task.goals])
        return F @ np.stack([g.matrix() for g in task.goals])

    def goals_base(self, task) -> FloatArray:
        """Goal poses in the robot's ``base_link``, ``(n_goals, 4, 4)``."""
        return invert_transform(self.world_T_base()) @ self.goals_world(task)

    def shoulder_world(self, side: str | None = None) -> FloatArray:
        """World position [m] of the arm's shoulder (the lift joint), ``(3,)``."""
        lift = self.robot.arm(side or self.active_arm).joints[1].name
        return self.data.xpos[self.model.body(link_body_name(lift)).id].copy()

    def tool_world(self, side: str | None = None) -> FloatArray:
        s = self.model.site(f"{ROBOT_PREFIX}tool_{side or self.active_arm}").id
        return make_transform(self.data.site_xpos[s], self.data.site_xmat[s].reshape(3, 3))

    # ------------------------------------------------------------------ collision
    def _classify_geoms(self, rays_block: bool) -> None:
        m = self.model
        names = [m.geom(i).name for i in range(m.ngeom)]
        self.geom_names = names
        self._is_robot = np.array([n.startswith(ROBOT_PREFIX) for n in names])
        self._is_person = np.array([n.startswith("person/") for n in names])
        self._arm_of = np.array(
            [
                next((s for s in ("left", "right") if n.startswith(f"{ROBOT_PREFIX}{s}_")), "")
                for n in names
            ]
        )
        collidable = m.geom_group == 1
        is_ray = m.geom_group == RAY_COLLISION_GROUP
        # The optimization variant's inflated person keeps the arm away from the body;
        # the end effector, which must touch the body at a goal, is checked against the
        # exact twins instead (a goal on the skin is inside the inflated limb).
        self._is_twin = np.array([n.endswith(human.EXACT_SUFFIX) for n in names])
        twinned = {n.removesuffix(human.EXACT_SUFFIX) for n in np.array(names)[self._is_twin]}
        self._is_inflated = np.array([n in twinned for n in names])
        tool_bodies = [m.body(link_body_name(self.robot.arm(side).joints[-1].name)).id
                       for side in self.robot.arms]
        self._is_tool = np.isin(m.geom_bodyid, tool_bodies) & self._is_robot
        collidable = collidable & ~self._is_twin
        self._env = (collidable & ~self._is_robot) | (is_ray if rays_block else False)
        self._env_and_body = self._env | (collidable & self._is_robot & (self._arm_of == ""))
        self._collidable = collidable
        self._mode: str | None = None
        self._pruned = False
        self._gx: FloatArray | None = None
        self._gm: FloatArray | None = None
        # The farthest any point of an arm's collision shapes gets from its pan axis
        # origin [m]: obstacles whose bounding sphere stays beyond it cannot be touched.
        self._arm_reach = {}
        for side in self.robot.arms:
            arm = self.robot.arm(side)
            chain = sum(float(np.linalg.norm(j.origin)) for j in arm.joints[1:])
            extent = max(
                (
                    float(np.linalg.norm(sh.end)) + sh.radius
                    if sh.type == "capsule"
                    else float(np.linalg.norm(sh.center)) + sh.radius
                    if sh.type == "sphere"
                    else float(np.linalg.norm(np.abs(sh.center) + np.array(sh.size) / 2))
                )
                for sh in arm.collision
            )
            self._arm_reach[side] = chain + extent + 0.01
        self._geom_rbound = m.geom_rbound.copy()

    def _set_mode(self, mode: str, keep: NDArray[np.bool_] | None = None) -> None:
        """Collision bits for a query: ``robot`` (whole robot vs environment),
        ``robot_person`` (whole robot vs the person) or an arm name (that arm vs
        everything else). ``keep`` masks out obstacles (False) that
        the query cannot touch."""
        if self._mode == mode and keep is None and not self._pruned:
            return
        m = self.model
        ct = np.zeros(m.ngeom, dtype=np.int32)
        ca = np.zeros(m.ngeom, dtype=np.int32)
        if mode == "robot":  # the whole robot (arms as posed) against the environment
            ct[self._collidable & self._is_robot] = 1
            ca[self._env] = 1
        elif mode == "robot_person":  # the whole robot against the person only
            ct[self._collidable & self._is_robot] = 1
            ca[self._collidable & self._is_person] = 1
        else:  # one arm against everything else, the robot's own body and other arm included
            # bits: 1 obstacles, 4 inflated person (arm links but the end effector),
            # 2 the person's exact twins (the end effector)
            moving = self._collidable & (self._arm_of == mode)
            tool = moving & self._is_tool
            ct[moving & ~tool] = 1 | 4
            ct[tool] = 1 | 2
            ca[(self._env_and_body | (self._collidable & self._is_robot)) & ~moving] = 1
            ca[self._is_inflated] = 4
            ca[self._is_twin] = 2
        if keep is not None:
            ca[~keep] = 0
        self._pruned = keep is not None
        m.geom_contype[:] = ct
        m.geom_conaffinity[:] = ca
        # MuJoCo filters bodies by the OR of their geoms' bits before any geom pair
        bct = np.zeros(m.nbody, dtype=np.int32)
        bca = np.zeros(m.nbody, dtype=np.int32)
        np.bitwise_or.at(bct, m.geom_bodyid, ct)
        np.bitwise_or.at(bca, m.geom_bodyid, ca)
        m.body_contype[:] = bct
        m.body_conaffinity[:] = bca
        self._mode = mode

    def robot_person_contacts(self) -> list[mujoco.MjContact]:
        """The contacts between the robot (as posed) and the person, now."""
        self._set_mode("robot_person")
        mujoco.mj_collision(self.model, self.data)
        return [self.data.contact[i] for i in range(self.data.ncon)]

    def robot_in_collision(self) -> bool:
        """Whether the robot (base, torso, head, arms as posed) touches the environment."""
        self._set_mode("robot")
        mujoco.mj_collision(self.model, self.data)
        return bool(self.data.ncon > 0)

    def _reachable_obstacles(self, side: str) -> NDArray[np.bool_]:
        """Geoms whose bounding sphere comes within the arm's reach of its pan axis
        origin in the current state (planes, with no bounding sphere, always)."""
        first = self.robot.arm(side).joints[0].name
        centre = self.data.xpos[self.model.body(link_body_name(first)).id]
        d = np.linalg.norm(self.data.geom_xpos - centre, axis=1)
        rb = self._geom_rbound
        return (rb <= 0) | (d - rb <= self._arm_reach[side])

    def begin_arm_checks(self, side: str | None = None, qpos: FloatArray | None = None) -> None:
        """Prepare :meth:`arm_hits` for one arm in the current state (or in ``qpos``, a
        snapshot of a configured scene, which becomes the current state): the arm
        against everything else, less the obstacles beyond its reach."""
        side = side or self.active_arm
        if qpos is not None:
            self.data.qpos[:] = qpos
            mujoco.mj_kinematics(self.model, self.data)
        self._set_mode(side, self._reachable_obstacles(side))
        self._check_adr = self.arm_qpos_adr[side]

    def arm_geom_layout(self, side: str) -> tuple[NDArray[np.int64], NDArray[np.int64],
                                                   FloatArray]:
        """The arm's collision geoms: ids ``(k,)``, the arm link (joint index) each rides
        on ``(k,)``, and their poses in that link ``link_T_geom`` ``(k, 4, 4)``."""
        m = self.model
        links = {link_body_name(j.name): i for i, j in enumerate(self.robot.arm(side).joints)}
        ids, owner, local = [], [], []
        for g in np.flatnonzero(self._collidable & (self._arm_of == side)):
            body = m.body(int(m.geom_bodyid[g])).name
            T = np.eye(4)
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, m.geom_quat[g])
            T[:3, :3] = R.reshape(3, 3)
            T[:3, 3] = m.geom_pos[g]
            ids.append(int(g))
            owner.append(links[body])
            local.append(T)
        return np.array(ids), np.array(owner), np.array(local)

    def arm_hits_posed(self, geom_ids: NDArray[np.int64] | slice, xpos: FloatArray,
                       xmat: FloatArray) -> bool:
        """Like :meth:`arm_hits`, with the arm's collision geoms already placed: world
        positions ``xpos`` ``(k, 3)`` and rotations ``xmat`` ``(k, 9)`` of ``geom_ids``
        (from batched forward kinematics), so no per-check kinematics is run. The rest
        of the scene is as :meth:`begin_arm_checks` left it. A ``slice`` of geom ids
        (an arm's geoms are consecutive) is the fast path of the hot loop."""
        d = self.data
        if self._gx is None:
            self._gx, self._gm = d.geom_xpos, d.geom_xmat  # fixed views into MjData
        self._gx[geom_ids] = xpos
        self._gm[geom_ids] = xmat
        mujoco.mj_collision(self.model, d)
        return d.ncon > 0

    def arm_hits(self, q: FloatArray) -> bool:
        """Whether the prepared arm at joint values ``q`` ``(7,)`` touches anything."""
        d = self.data
        d.qpos[self._check_adr] = q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_collision(self.model, d)
        return bool(d.ncon > 0)

    def arm_collides(self, q: FloatArray, side: str | None = None) -> NDArray[np.bool_]:
        """For arm configurations ``q`` ``(n, 7)``: does the arm touch anything? ``(n,)``.

        The rest of the scene stays as configured. One collision call per row.
        """
        side = side or self.active_arm
        q = np.atleast_2d(np.asarray(q, dtype=float))
        adr = self.arm_qpos_adr[side]
        saved = self.data.qpos[adr].copy()
        self.begin_arm_checks(side)
        out = np.array([self.arm_hits(row) for row in q], dtype=bool)
        self.data.qpos[adr] = saved
        mujoco.mj_kinematics(self.model, self.data)
        return out

    def contacts(self) -> list[tuple[str, str, float]]:
        """Geom pairs in contact after the last collision call, with distances [m]."""
        d = self.data
        return [
            (
                self.geom_names[d.contact[i].geom1],
                self.geom_names[d.contact[i].geom2],
                float(d.contact[i].dist),
            )
            for i in range(d.ncon)
        ]


def _add_lights(spec: mujoco.MjSpec) -> None:
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.visual.global_.offwidth = 1600
    spec.visual.global_.offheight = 1200
    light = spec.worldbody.add_light()
    light.pos = [1.0, 0.0, 3.5]
    light.dir = [0.0, 0.0, -1.0]
    light.diffuse = [0.6, 0.6, 0.6]

