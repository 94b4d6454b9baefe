"""The robot's collision scene for dressing: the PR2 beside the seated participant.

One MuJoCo model (built once per participant, never recompiled) holds

* the PR2 (:func:`taskcentric.models.robot.add_robot`, planar base joints, the
  torso, the left arm tucked, the right arm, which holds the sleeve);
* the participant's body capsules and wheelchair (:mod:`taskcentric.dressing.body`),
  grown by ``margin_m``;
* both of the participant's arms as capsules (:class:`taskcentric.dressing.arm.ArmGeometry`)
  in the world body, moved without recompiling by writing ``model.geom_pos`` /
  ``geom_quat`` (:meth:`DressingScene.set_person_arm`): the dressed arm at the
  candidate pose, the other at :data:`REST_POSE_DEG` (hanging at the side with
  the forearm forward on the thigh) or at the plan's pose once dressed.

The world frame is the participant frame (x forward, y to the person's left, z up
from the floor); the PR2's base pose ``(x, y, theta)`` is its ``base_footprint``
in that frame.

Collision queries mirror :class:`taskcentric.models.scene.Scene` and
:class:`taskcentric.reach.ReachEvaluator`: collision bits choose the pairs
(the robot's right arm against everything else; or the rest of the robot against
the person and chair), the right arm's geoms are placed for every IK solution at
once by batched forward kinematics and checked with one ``mj_collision`` call each
(no kinematics per check). A numpy bounding-sphere test first skips the
solutions whose arm cannot touch anything (most of them), so MuJoCo sees only the
ones near an obstacle.

Tool and gripper (:func:`person_T_gripper`). The policy's waypoints are poses of
the tool that holds the sleeve (X along the limb toward the hand, the tool moves
along -X; Y parallel to the ground; Z away from the ground). The original planned
in frames turned 180 deg about Z (X in the direction of travel) and reached them
with ``gripper_B_tool`` = rotation ``[[0,-1,0],[1,0,0],[0,0,1]]``, translation
``(0.0303, 0, -0.03875)`` m, its gripper frame being the PR2's ``r_gripper_tool_frame``
(X along the fingers, Y the opening direction, Z = X x Y). Our PR2 tool frame is
the same frame (``tool_offset`` 0.18 m along the wrist-roll link's X: fingers
along X). Composing the two, in the tool frame:

* gripper Z = tool Z (up): the gripper is level, holding the sleeve from above,
  its frame 3.875 cm above the tool point;
* the fingers (gripper X) point horizontally across the limb toward the person's
  midline, the tool point 3.03 cm beyond the gripper frame along them: that is
  the original's mapping (+tool Y) for the person's right arm, and its mirror
  image (-tool Y) for the left arm, so that the robot's wrist and forearm stay
  on the outside of the dressed arm (with the original's +Y on the left arm the
  robot's forearm passes through the person's head at the shoulder waypoints).

So ``tool_T_gripper`` = ``[[0, -s, 0, 0], [s, 0, 0, -s 0.0303], [0, 0, 1, 0.03875]]``
with ``s = +1`` for the right arm and ``-1`` for the left (:data:`TOOL_T_GRIPPER`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from taskcentric.dressing.arm import SIDES
from taskcentric.dressing.body import body_capsules, wheelchair_parts
from taskcentric.models.robot import (
    ROBOT_PREFIX,
    ArmKinematics,
    RobotDesc,
    add_robot,
    link_body_name,
    load_robot,
)
from taskcentric.models.scene import TUCK

FloatArray = NDArray[np.float64]

ROBOT_ARM = "right"
"""The PR2 arm that holds the sleeve, for every subtask (original_system.md §9)."""
REST_POSE_DEG = (90.0, 0.0, 0.0, 80.0)
"""The undressed arm's preferred rest pose [deg]: hanging straight down at the side, the
elbow bent so the forearm points forward over the thigh. :func:`rest_pose` picks the
self-collision-free pose nearest to it (the armrests often forbid it exactly)."""
GRIPPER_T_TOOL_ORIGINAL = np.array([[0.0, -1.0, 0.0, 0.0303],
                                    [1.0, 0.0, 0.0, 0.0],
                                    [0.0, 0.0, 1.0, -0.03875],
                                    [0.0, 0.0, 0.0, 1.0]])
"""The original's ``gripper_B_tool`` (its tool frame's X is the direction of travel)."""


def _tool_T_gripper(s: float) -> FloatArray:
    return np.array([[0.0, -s, 0.0, 0.0],
                     [s, 0.0, 0.0, -s * 0.0303],
                     [0.0, 0.0, 1.0, 0.03875],
                     [0.0, 0.0, 0.0, 1.0]])


TOOL_T_GRIPPER: dict[str, FloatArray] = {"right": _tool_T_gripper(1.0),
                                         "left": _tool_T_gripper(-1.0)}
"""The PR2 gripper tool frame in the sleeve tool's frame, by the dressed arm's side."""


def person_T_gripper(person_T_tool: FloatArray, side: str) -> FloatArray:
    """The gripper poses ``(n, 4, 4)`` that hold the tool at ``person_T_tool`` ``(n, 4, 4)``
    (or ``(4, 4)``) when dressing the person's ``side`` arm (see the module docstring)."""
    return np.asarray(person_T_tool, float) @ TOOL_T_GRIPPER[side]


def person_T_tool(person_T_gripper_: FloatArray, side: str) -> FloatArray:
    """The inverse of :func:`person_T_gripper`."""
    return np.asarray(person_T_gripper_, float) @ np.linalg.inv(TOOL_T_GRIPPER[side])


def rest_pose(participant, side: str) -> tuple[float, float, float, float]:
    """The undressed arm's rest pose [deg] for ``participant``: the pose nearest
    :data:`REST_POSE_DEG` (Euclidean in degrees) on a 5-10 deg grid around it whose arm
    is free of the body and the wheelchair (:func:`taskcentric.dressing.costs.self_collision`)."""
    import itertools

    from taskcentric.dressing.costs import self_collision

    grid = np.array(list(itertools.product(np.arange(60.0, 101.0, 5.0),
                                           np.arange(-10.0, 41.0, 5.0),
                                           np.arange(-10.0, 61.0, 10.0),
                                           np.arange(40.0, 121.0, 10.0))))
    d = np.linalg.norm(grid - np.array(REST_POSE_DEG), axis=1)
    ranked = grid[np.argsort(d, kind="stable")]
    pick = np.array(REST_POSE_DEG)
    for k in range(0, len(ranked), 256):  # nearest first; stop at the first free pose
        free = ~self_collision(participant, side, ranked[k:k + 256])
        if free.any():
            pick = ranked[k + int(np.argmax(free))]
            break
    return tuple(float(v) for v in pick)  # type: ignore[return-value]


def base_transform(x: float, y: float, theta: float) -> FloatArray:
    """``person_T_footprint`` (4, 4) of a planar base pose [m, m, rad]."""
    c, s = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def _quat_z_to(d: FloatArray) -> FloatArray:
    """A quaternion wxyz turning +z onto the unit vector ``d``."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(np.dot(z, d))
    if c < -1 + 1e-12:
        return np.array([0.0, 1.0, 0.0, 0.0])
    axis = np.cross(z, d)
    q = np.array([1.0 + c, *axis])
    return q / np.linalg.norm(q)


@dataclass(frozen=True)
class ArmCheck:
    """Which of ``n`` arm configurations are collision-free, and how many needed MuJoCo."""

    free: NDArray[np.bool_]
    n_mujoco_checks: int


class DressingScene:
    """The PR2, the seated participant (body, both arms, wheelchair) in one MuJoCo model.

    Args:
        participant: a :class:`taskcentric.dressing.participant.Participant`.
        robot: a robot name or :class:`RobotDesc` (the PR2).
        margin_m: growth of the person's and the chair's shapes [m] (a safety margin of
            the optimization model; the robot's shapes are the robot file's).
    """

    def __init__(self, participant, robot: str | RobotDesc = "pr2", *,
                 margin_m: float = 0.01) -> None:
        self.participant = participant
        self.robot = robot if isinstance(robot, RobotDesc) else load_robot(robot)
        self.margin_m = float(margin_m)
        self.kin = ArmKinematics(self.robot, ROBOT_ARM)
        spec = mujoco.MjSpec()
        spec.modelname = f"dressing_{participant.name}"
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY) | int(
            mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
        add_robot(spec, spec.worldbody, self.robot)
        for side in self.robot.arms:
            for joint in self.robot.arm(side).joints[:2]:
                ex = spec.add_exclude()
                ex.bodyname1 = f"{ROBOT_PREFIX}torso_lift_link"
                ex.bodyname2 = link_body_name(joint.name)
        m = self.margin_m
        wb = spec.worldbody
        for k, c in enumerate(body_capsules(participant)):
            self._capsule(wb, f"person/{c.segment}/{k}", np.asarray(c.p0), np.asarray(c.p1),
                          c.radius + m, (0.9, 0.75, 0.65, 1.0))
        boxes, wheels = wheelchair_parts(participant)
        for bx in boxes:
            g = wb.add_geom()
            g.name = f"chair/{bx.name}"
            g.type = mujoco.mjtGeom.mjGEOM_BOX
            g.pos = bx.centre
            g.size = [h + m for h in bx.half]
            g.rgba = (0.3, 0.3, 0.3, 1.0)
        for w in wheels:
            g = wb.add_geom()
            g.name = f"chair/{w.name}"
            g.type = mujoco.mjtGeom.mjGEOM_CYLINDER
            g.pos = w.centre
            g.quat = [np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0]  # the cylinder's axis along y
            g.size = [w.radius + m, w.half_width + m, 0.0]
            g.rgba = (0.2, 0.2, 0.2, 1.0)
        self._arm_caps: dict[str, list] = {}
        self.rest_q = {side: rest_pose(participant, side) for side in SIDES}
        for side in SIDES:
            arm = participant.pose(side, self.rest_q[side])
            self._arm_caps[side] = list(arm.capsules)
            for k, c in enumerate(arm.capsules):
                self._capsule(wb, f"arm_{side}/{c.segment}/{k}", np.asarray(c.p0),
                              np.asarray(c.p1), c.radius + m, (0.95, 0.8, 0.7, 1.0))
        self.spec = spec
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        mdl = self.model
        names = [mdl.geom(i).name for i in range(mdl.ngeom)]
        self.geom_names = names
        is_robot = np.array([n.startswith(ROBOT_PREFIX) for n in names])
        self._is_robot_arm = np.array([n.startswith(f"{ROBOT_PREFIX}{ROBOT_ARM}_")
                                       for n in names])
        self._is_person = np.array([n.startswith(("person/", "arm_")) for n in names])
        self._is_chair = np.array([n.startswith("chair/") for n in names])
        self._is_robot_rest = is_robot & ~self._is_robot_arm
        self._arm_geoms = {s: np.array([i for i, n in enumerate(names)
                                        if n.startswith(f"arm_{s}/")]) for s in SIDES}
        self._qadr = {mdl.joint(j).name: int(mdl.jnt_qposadr[j]) for j in range(mdl.njnt)}
        self._arm_adr = {side: np.array([self._qadr[f"{ROBOT_PREFIX}{j.name}"]
                                         for j in self.robot.arm(side).joints])
                         for side in self.robot.arms}
        # the right arm's geoms: ids, the arm link each rides on, link_T_geom
        links = {link_body_name(j.name): i for i, j in enumerate(self.kin.arm.joints)}
        ids, owner, local = [], [], []
        for g in np.flatnonzero(self._is_robot_arm):
            body = mdl.body(int(mdl.geom_bodyid[g])).name
            T = np.eye(4)
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, mdl.geom_quat[g])
            T[:3, :3] = R.reshape(3, 3)
            T[:3, 3] = mdl.geom_pos[g]
            ids.append(int(g))
            owner.append(links[body])
            local.append(T)
        self._rarm_ids = np.array(ids)
        self._rarm_link = np.array(owner)
        self._rarm_local = np.array(local)
        self._rarm_slice = (slice(int(ids[0]), int(ids[0]) + len(ids))
                            if np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids)))
                            else self._rarm_ids)
        self._mode = ""
        self.person_arm_q: dict[str, tuple[float, ...]] = dict(self.rest_q)
        self.set_robot(0.0, 0.0, 0.0, 0.0)

    @staticmethod
    def _capsule(body, name: str, p0: FloatArray, p1: FloatArray, r: float, rgba) -> None:
        g = body.add_geom()
        g.name = name
        g.rgba = rgba
        L = float(np.linalg.norm(p1 - p0))
        if L < 1e-9:
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [r, 0.0, 0.0]
            g.pos = p0
        else:
            g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            g.size = [r, L / 2, 0.0]
            g.pos = 0.5 * (p0 + p1)
            g.quat = _quat_z_to((p1 - p0) / L)

    # ------------------------------------------------------------------ state
    def set_person_arm(self, side: str, q_deg) -> None:
        """Pose the participant's ``side`` arm at ``q_deg`` [deg] (no recompiling)."""
        arm = self.participant.pose(side, q_deg)
        mdl = self.model
        for gid, c in zip(self._arm_geoms[side], arm.capsules, strict=True):
            p0, p1 = np.asarray(c.p0), np.asarray(c.p1)
            L = float(np.linalg.norm(p1 - p0))
            mdl.geom_pos[gid] = 0.5 * (p0 + p1)
            if L > 1e-9:
                mdl.geom_quat[gid] = _quat_z_to((p1 - p0) / L)
        self.person_arm_q[side] = tuple(float(v) for v in q_deg)
        mujoco.mj_kinematics(mdl, self.data)

    def set_robot(self, x: float, y: float, theta: float, torso: float) -> None:
        """Place the PR2's base ``(x, y, theta)`` [m, m, rad] in the person frame and its
        torso lift [m]; the left arm tucked, the right arm's joints at zero (its geoms
        are placed per check)."""
        q = self.data.qpos
        q[:] = self.model.qpos0
        q[self._qadr[f"{ROBOT_PREFIX}base_x"]] = x
        q[self._qadr[f"{ROBOT_PREFIX}base_y"]] = y
        q[self._qadr[f"{ROBOT_PREFIX}base_theta"]] = theta
        q[self._qadr[f"{ROBOT_PREFIX}torso"]] = torso
        if "left" in self._arm_adr:
            q[self._arm_adr["left"]] = np.clip(TUCK["left"], *self.robot.arm("left").limits("soft"))
        self.torso = float(torso)
        mujoco.mj_kinematics(self.model, self.data)

    def person_T_base(self) -> FloatArray:
        """The robot's ``base_link`` in the person frame (4, 4)."""
        b = self.model.body(f"{ROBOT_PREFIX}base_link").id
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[b].reshape(3, 3)
        T[:3, 3] = self.data.xpos[b]
        return T

    # ------------------------------------------------------------------ collision
    def _set_mode(self, mode: str) -> None:
        if mode == self._mode:
            return
        mdl = self.model
        ct = np.zeros(mdl.ngeom, dtype=np.int32)
        ca = np.zeros(mdl.ngeom, dtype=np.int32)
        env = self._is_person | self._is_chair
        if mode == "arm":
            ct[self._is_robot_arm] = 1
            ca[env | self._is_robot_rest] = 1
        else:  # "base": the robot but its right arm, against the person and the chair
            ct[self._is_robot_rest] = 1
            ca[env] = 1
        mdl.geom_contype[:] = ct
        mdl.geom_conaffinity[:] = ca
        bct = np.zeros(mdl.nbody, dtype=np.int32)
        bca = np.zeros(mdl.nbody, dtype=np.int32)
        np.bitwise_or.at(bct, mdl.geom_bodyid, ct)
        np.bitwise_or.at(bca, mdl.geom_bodyid, ca)
        mdl.body_contype[:] = bct
        mdl.body_conaffinity[:] = bca
        self._mode = mode

    def base_in_collision(self) -> bool:
        """Whether the robot's base, torso, head or tucked left arm touches the person
        (body or arms) or the wheelchair, as placed by :meth:`set_robot`."""
        self._set_mode("base")
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        return bool(self.data.ncon > 0)

    def arm_free(self, q: FloatArray, torso: float | None = None) -> ArmCheck:
        """For right-arm configurations ``q`` ``(n, 7)`` [rad] at the current base and
        torso: is the arm free of the person, both of their arms, the chair and the
        rest of the robot? ``(n,)``."""
        q = np.atleast_2d(np.asarray(q, float))
        n = q.shape[0]
        if n == 0:
            return ArmCheck(np.zeros(0, dtype=bool), 0)
        self._set_mode("arm")
        mujoco.mj_kinematics(self.model, self.data)
        t = self.torso if torso is None else float(torso)
        W = self.person_T_base()
        links = self.kin.link_poses(t, q)[:, self._rarm_link]
        G = W @ links @ self._rarm_local  # (n, k, 4, 4)
        gpos = G[:, :, :3, 3]
        gmat = G[:, :, :3, :3].reshape(n, -1, 9)
        mdl, d = self.model, self.data
        obst, pair_ok = self._obstacles()
        opos = d.geom_xpos[obst]
        reach = (self.model.geom_rbound[self._rarm_ids][:, None]
                 + self.model.geom_rbound[obst][None, :])  # (k, m)
        # bounding spheres of the arm's geoms against the obstacles': (n, k, m) overlaps
        dist = np.linalg.norm(gpos[:, :, None, :] - opos[None, None], axis=-1)
        near = ((dist < reach[None]) & pair_ok[None]).any(axis=(1, 2))
        free = np.ones(n, dtype=bool)
        ids = self._rarm_slice
        gx, gm = d.geom_xpos, d.geom_xmat
        todo = np.flatnonzero(near)
        for i in todo:
            gx[ids] = gpos[i]
            gm[ids] = gmat[i]
            mujoco.mj_collision(mdl, d)
            free[i] = d.ncon == 0
        return ArmCheck(free, int(todo.size))

    def _obstacles(self) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """The arm mode's obstacle geoms ``(m,)`` and which (arm geom, obstacle) pairs
        MuJoCo can report ``(k, m)`` (not those of excluded body pairs)."""
        if getattr(self, "_obst_cache", None) is None:
            mdl = self.model
            obst = np.flatnonzero(mdl.geom_conaffinity > 0)
            excluded = set()
            for a, b in ((int(mdl.exclude_signature[i]) >> 16, int(mdl.exclude_signature[i])
                          & 0xFFFF) for i in range(mdl.nexclude)):
                excluded |= {(a, b), (b, a)}
            ab = mdl.geom_bodyid[self._rarm_ids]
            ob = mdl.geom_bodyid[obst]
            ok = np.array([[(int(x), int(y)) not in excluded for y in ob] for x in ab])
            self._obst_cache = (obst, ok)
        return self._obst_cache

    def contacts(self) -> list[tuple[str, str, float]]:
        """Geom pairs in contact after the last collision call, with distances [m]."""
        d = self.data
        return [(self.geom_names[d.contact[i].geom1], self.geom_names[d.contact[i].geom2],
                 float(d.contact[i].dist)) for i in range(d.ncon)]
