"""The simulated arms: a Cartesian controller over collision-checked joint paths.

:meth:`SimArm.move_to` stands in for the original's haptic MPC (a low-stiffness
controller taking the gripper to a pose, dissertation §3.3.2; done within
5 cm and 10 deg, 15 s timeout, original_system.md §8 MoveArmState):

1. **Solutions.** The analytic IK of the robot file (the PR2's sweeps the
   redundant upper-arm roll) gives every in-limit solution for the goal; when
   none of them is free of collision, goals within a quarter of the
   tolerances around it (one sigma) are tried too. Solutions are ranked by
   clearance (nothing but the robot itself within 3 cm first) and then by how
   far the arm sweeps to reach them (joint motions weighted by lever arms).
2. **Path.** The straight joint path to the best solution, checked in the
   exact model at steps between which no point of the arm moves more than
   1 cm (thinner than anything in the room: the headboard is 3 cm); when it
   collides, the path through the home posture, then through the tucked one;
   the next candidates after that. BLOCKED when none has a free path.
3. **Motion.** One control cycle per :meth:`SimWorld.step` along the path, no
   joint centre nor the tool faster than 0.25 m/s (the reduced speed of
   ISO 10218-1, 250 mm/s, the usual speed of a robot working beside people;
   the PR2's own joint limits, 2.1-3.6 rad/s in its URDF, are far above it).
   Each cycle re-checks the next two cycles' motion against the scene as it is
   then: an obstacle that appears on the path (the ``arm_blocked`` fault's box)
   stops the arm short of it, BLOCKED, with the contact in the message.
4. **Done** when the tool is within the tolerances (REACHED; planned again,
   twice at most, when the base or torso moved it off), or TIMEOUT after
   ``timeout_s`` of simulated time.

What counts as a collision: anything the arm touches, but two kinds of
contact. The tool may touch the person where a touch is meant (in
:meth:`move_to` within the position tolerance of the goal, in teleoperation
anywhere: the user is doing the task), no deeper than ``touch_depth``
(5 mm). And the arm may overlap the rest of the robot (the other arm, the
body) as deep as it does where its motion starts or ends, and no deeper: the
capsule model's arms overlap where the real ones fold closely (both tucked:
4.5 cm), so leaving or entering the tuck would otherwise be impossible.

Two arms commanded together (the executor sends both home at once) wait for
each other: when only the other arm is in the way, the arm holds (MOVING,
"waiting for the other arm") and plans again every 0.5 s. Out of the PR2's
tuck the right arm, folded over the left, unfolds first; the left follows.

Postures: :attr:`SimArm.home` (original_system.md §8, see :data:`HOME`) and
:attr:`SimArm.tuck` (the PR2's tuck, the scene's resting posture), both clipped
into the soft limits. :meth:`step` takes one teleoperation step along a
straight Cartesian line (damped least squares on the arm's Jacobian, 1 cm
substeps), refused with BLOCKED at a joint limit, without a solution, or on
collision. :meth:`stop` halts at once; nothing moves until a new command.
:attr:`SimArm.tool_velocity` is the tool's velocity over the last cycle (room
frame) and :meth:`SimArm.remaining_tool_path` the tool's way ahead, for the
safety monitor and the fault runner.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from taskcentric.bedside.devices import ArmState, Motion
from taskcentric.bedside.sim.world import DT, SimWorld
from taskcentric.kinematics.solvers import make_solver
from taskcentric.models.robot import ROBOT_PREFIX, ArmKinematics, link_body_name
from taskcentric.models.scene import TUCK
from taskcentric.spatial import invert_transform, make_transform, rot_z, rotation_angle

FloatArray = NDArray[np.float64]

# original_system.md §8, ConfigureModelRobotState: the arms' home trajectories
# (clipped into the soft limits by SimArm.home)
ORIGINAL_HOME = {
    "right": (-1.8, 2.45, -1.9, -2.0, 3.5, -1.5, 0.0),
    "left": (3 * math.pi / 4, -0.6, math.radians(20), math.radians(-150), math.radians(150),
             math.radians(-110), 0.0),
}
# The left one is used as it is (clipped: elbow -150 deg to the soft limit -121.6 deg,
# shoulder pan 135 to 122 deg). The right one's shoulder lift (2.45 rad) is 1.05 rad
# beyond the PR2's hard limit (1.3963), and clipped there it puts the right forearm
# through the tucked left gripper (3.7 cm deep in our model): the right arm's home is
# the mirror image of the left's instead (the pan and the three roll joints negated).
HOME = {
    "left": ORIGINAL_HOME["left"],
    "right": tuple(-v if i in (0, 2, 4, 6) else v for i, v in enumerate(ORIGINAL_HOME["left"])),
}
# the PR2 URDF's velocity limits [rad/s] (reference/pr2/pr2.urdf), pan to wrist roll
PR2_JOINT_SPEED = (2.088, 2.082, 3.27, 3.3, 3.6, 3.078, 3.6)
POINT_SPEED = 0.25  # [m/s] no joint centre nor the tool faster (ISO 10218-1 reduced speed)
CHECK_STEP = 0.01  # [m] the most any point of the arm moves between two checks
CLEARANCE = 0.03  # [m] preferred clearance of a goal solution
TOUCH_DEPTH = 0.005  # [m] the deepest the tool may press into the person where allowed
LOOKAHEAD = 2  # control cycles of motion re-checked every cycle
_CANDIDATES = 40  # goal solutions checked for collision, nearest first
_PATH_TRIES = 4  # candidates whose paths are tried
RETRY_S = 0.5  # [s] between plans while the other arm is in the way
_REPLANS = 2  # new plans when the tool ends outside the tolerances (the base moved...)

Contact = tuple[str, str, float]


def _contact_text(contacts: list[Contact]) -> str:
    pairs = sorted({(a, b) if a.startswith(ROBOT_PREFIX) else (b, a) for a, b, _ in contacts})
    return ", ".join(f"{a} touches {b}" for a, b in pairs[:3]) + (
        f" (+{len(pairs) - 3} more)" if len(pairs) > 3 else "")


class SimArm:
    """One arm of the robot in a :class:`SimWorld` (the :class:`Arm` protocol).

    Registers itself as the world's ``arm_<side>`` ticker; its joint values are the
    world's (``robot/l_shoulder_pan_joint`` ...).

    Args:
        world: the simulated world.
        side: ``left`` or ``right``.
        point_speed: the fastest a joint centre or the tool moves [m/s].
        ik_step: the IK's sweep of the redundant joint [rad].
        touch_depth: how deep the tool may press into the person where it may touch [m].
    """

    def __init__(self, world: SimWorld, side: str, *, point_speed: float = POINT_SPEED,
                 ik_step: float = 0.1, touch_depth: float = TOUCH_DEPTH) -> None:
        self.world = world
        robot = world.scene.robot
        self.side = side
        self.desc = robot.arm(side)
        self.kin = ArmKinematics(robot, side)
        self.solver = make_solver(robot.ik_backend, self.kin, ik_step)
        self.lower, self.upper = self.desc.limits("soft")
        self.continuous = np.array(self.desc.continuous)
        self.point_speed = point_speed
        self.touch_depth = touch_depth
        self.joint_speed = np.array(PR2_JOINT_SPEED if robot.name == "pr2"
                                    else (1.0,) * self.desc.n_joints)
        # a bound on how far any point of the arm beyond joint i is from its axis [m]
        lengths = [float(np.linalg.norm(j.origin)) for j in self.desc.joints]
        tool = float(np.linalg.norm(self.desc.tool_offset)) + 0.05
        self.lever = np.array([sum(lengths[i + 1:]) + tool for i in range(len(lengths))])
        # the thickest shape around the links' axes (boxes lie along their link's x) [m]
        self._radius = max((sh.radius if sh.type != "box" else 0.5 * max(sh.size[1:])
                            for sh in self.desc.collision), default=0.1)
        m = world.model
        gnames = [m.geom(i).name for i in range(m.ngeom)]
        tool_body = m.body(link_body_name(self.desc.joints[-1].name)).id
        self._tool_geoms = {i for i in range(m.ngeom) if int(m.geom_bodyid[i]) == tool_body
                            and gnames[i].startswith(ROBOT_PREFIX)}
        self._person_geoms = {i for i, n in enumerate(gnames) if n.startswith("person/")}
        self._arm_geoms = np.array([i for i, n in enumerate(gnames)
                                    if n.startswith(f"{ROBOT_PREFIX}{side}_")])
        self._gnames = gnames
        self._robot_geom = np.array([n.startswith(ROBOT_PREFIX) for n in gnames])
        self._tolerated = 0.0  # [m] self-contact depth the current motion may reach
        self._plan: Callable[[], None] | None = None  # plans the current command again
        self._retry_at = 0.0  # [s] when a plan waiting for the other arm is tried again
        self.motion = Motion.IDLE
        self.message = ""
        self.goal: FloatArray | None = None  # world_T_goal of move_to
        self.trajectory: FloatArray | None = None  # (n, 7) one configuration per cycle
        self.moved = False
        self.tool_velocity = np.zeros(3)  # [m/s] room frame, over the last cycle
        self._k = 0
        self._t0 = 0.0
        self._timeout = math.inf
        self._tol = (0.05, math.radians(10.0))
        self._touch_goal: FloatArray | None = None
        self._touch_anywhere = False
        self._replans = 0
        world.add_ticker(f"arm_{side}", self.tick)

    # -------------------------------------------------------------- postures
    @property
    def home(self) -> tuple[float, ...]:
        """The home posture (original_system.md §8) clipped into the soft limits."""
        return tuple(float(v) for v in self._clip(np.array(HOME[self.side], dtype=float)))

    @property
    def tuck(self) -> tuple[float, ...]:
        """The PR2's tuck (the scene's resting posture), clipped into the soft limits."""
        q = TUCK[self.side] if self.world.scene.robot.name == "pr2" else \
            self.desc.posture("tucked")
        return tuple(float(v) for v in self._clip(np.array(q, dtype=float)))

    def _clip(self, q: FloatArray) -> FloatArray:
        return np.where(self.continuous, q, np.clip(q, self.lower, self.upper))

    # -------------------------------------------------------------- frames
    def world_T_base(self) -> FloatArray:
        """The robot's ``base_link`` in the room ``(4, 4)``, from the base's values."""
        w = self.world
        T = make_transform([w.get("base_x"), w.get("base_y"), 0.0], rot_z(w.get("base_theta")))
        return T @ make_transform(self.world.scene.robot.footprint_to_base_link)

    def tool_pose(self, q: FloatArray | None = None) -> FloatArray:
        """``world_T_tool`` ``(4, 4)`` at joint values ``q`` (now if ``None``)."""
        q = self.q if q is None else q
        return self.world_T_base() @ self.kin.fk(self.world.get("torso"), q)[0]

    @property
    def q(self) -> FloatArray:
        return self.world.arm_q(self.side)

    # -------------------------------------------------------------- protocol
    @property
    def state(self) -> ArmState:
        q = self.q
        return ArmState(tuple(float(v) for v in q), self.tool_pose(q), self.motion,
                        self.message)

    def move_to(self, world_T_goal: FloatArray, *, position_tol: float = 0.05,
                angle_tol: float = math.radians(10.0), timeout_s: float = 15.0) -> None:
        """Move the tool to ``world_T_goal`` ``(4, 4)`` without collision (see the module)."""
        self._begin(timeout_s)
        self.goal = np.array(world_T_goal, dtype=float)
        self._tol = (float(position_tol), float(angle_tol))
        self._touch_goal = self.goal[:3, 3].copy()
        self._replans = 0
        self._plan = self._plan_to_goal
        self._plan()

    def move_joints(self, q: tuple[float, ...], *, timeout_s: float = 15.0) -> None:
        """Move to joint values ``q`` (clipped into the soft limits) without collision."""
        self._begin(timeout_s)
        self.goal = None
        self._touch_goal = None
        target = self._clip(np.array(q, dtype=float))
        self._tolerated = max(self._tolerated, self._self_depth(target[None]))  # the tuck
        self._plan = lambda: self._plan_to_joints(target)
        self._plan()

    def _plan_to_joints(self, target: FloatArray) -> None:
        self.world.sync()
        hit, contacts = self._first_hit(target[None])
        if hit >= 0:
            self._blocked_or_wait(contacts, "that posture is in collision")
            return
        path, contacts = self._path(self.q, target)
        if path is None:
            self._blocked_or_wait(contacts, "no collision-free way to that posture")
            return
        self._start(path, "moving to a posture")

    def step(self, translation: tuple[float, float, float] = (0.0, 0.0, 0.0),
             rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Teleoperation: move the tool by ``translation`` [m] and ``rotation`` (a rotation
        vector [rad]), both in the tool frame, along a straight line."""
        self._begin(math.inf)
        self.goal = None
        self._touch_goal = None
        self._touch_anywhere = True
        t = np.array(translation, dtype=float)
        r = np.array(rotation, dtype=float)
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(r))):
            self._end(Motion.BLOCKED, "the step is not a number")
            return
        self.world.sync()
        q0 = self.q
        T0 = self.kin.fk(self.world.get("torso"), q0)[0]  # base_T_tool
        n = max(1, int(math.ceil(max(np.linalg.norm(t) / 0.01, np.linalg.norm(r) / 0.02))))
        qs = [q0]
        q = q0.copy()
        for k in range(1, n + 1):
            f = k / n
            target = T0 @ make_transform(f * t, Rotation.from_rotvec(f * r).as_matrix())
            q, why = self._dls(q, target)
            if q is None:
                self._end(Motion.BLOCKED, why)
                return
            qs.append(q)
        path = np.array(qs)
        hit, contacts = self._first_hit(self._densify(path))
        if hit >= 0:
            self._end(Motion.BLOCKED, f"the step would touch: {_contact_text(contacts)}")
            return
        self._plan = None
        self._start(path, "teleoperation step")

    def stop(self) -> None:
        """Halt now; nothing moves until a new command."""
        self.trajectory = None
        self._plan = None
        self.moved = False
        self.tool_velocity = np.zeros(3)
        self.motion = Motion.STOPPED
        self.message = "stopped"

    def remaining_tool_path(self) -> FloatArray:
        """World positions ``(n, 3)`` of the tool over the rest of the current motion."""
        if self.trajectory is None or self._k >= len(self.trajectory):
            return np.zeros((0, 3))
        T = self.world_T_base() @ self.kin.fk(self.world.get("torso"),
                                              self.trajectory[self._k:])
        return T[:, :3, 3]

    # -------------------------------------------------------------- collision
    def _self_depth(self, Q: FloatArray) -> float:
        """The deepest contact of the arm with the rest of the robot (the other arm, the
        body) at configurations ``Q`` [m]: the capsule model's arms overlap where the real
        ones fold closely (both tucked: 4.5 cm), so a motion may start or end in such an
        overlap, and pass through others, as long as it presses no deeper."""
        scene = self.world.scene
        m, d = scene.model, scene.data
        saved = d.qpos.copy()
        depth = 0.0
        try:
            scene.begin_arm_checks(self.side)
            for q in np.atleast_2d(Q):
                if scene.arm_hits(q):
                    for c in range(d.ncon):
                        if self._robot_geom[d.contact[c].geom1] and \
                                self._robot_geom[d.contact[c].geom2]:
                            depth = max(depth, -float(d.contact[c].dist))
            return depth
        finally:
            d.qpos[:] = saved
            mujoco.mj_kinematics(m, d)

    def _allowed(self, g1: int, g2: int, dist: float, q: FloatArray) -> bool:
        """Whether a contact is tolerated: of the robot with itself no deeper than where
        the motion starts or ends, or a light touch of the tool on the person where the
        current command allows one."""
        if self._robot_geom[g1] and self._robot_geom[g2]:
            return -dist <= self._tolerated + 0.002
        if not (self._touch_anywhere or self._touch_goal is not None):
            return False
        tool = g1 if g1 in self._tool_geoms else g2
        other = g2 if tool == g1 else g1
        if tool not in self._tool_geoms or other not in self._person_geoms:
            return False
        if -dist > self.touch_depth:
            return False
        if self._touch_anywhere:
            return True
        p = self.tool_pose(q)[:3, 3]
        return bool(np.linalg.norm(p - self._touch_goal) <= self._tol[0])

    def _first_hit(self, Q: FloatArray, margin: float = 0.0) -> tuple[int, list[Contact]]:
        """The first configuration of ``Q`` ``(n, 7)`` where the arm touches anything it
        may not (with ``margin`` [m]: comes that close to anything but the robot), with
        its contacts, or ``-1``. The scene must be synced; it is left as it was."""
        scene = self.world.scene
        m, d = scene.model, scene.data
        saved = d.qpos.copy()
        saved_margin = m.geom_margin[self._arm_geoms].copy()
        try:
            if margin > 0:
                m.geom_margin[self._arm_geoms] = margin
            scene.begin_arm_checks(self.side)
            for i, q in enumerate(np.atleast_2d(Q)):
                if not scene.arm_hits(q):
                    continue
                raw = [(int(d.contact[c].geom1), int(d.contact[c].geom2),
                        float(d.contact[c].dist)) for c in range(d.ncon)]
                if margin > 0:
                    bad = [c for c in raw if not (self._robot_geom[c[0]]
                                                  and self._robot_geom[c[1]])]
                else:
                    bad = [c for c in raw if not self._allowed(*c, q)]
                if bad:
                    return i, [(self._gnames[a], self._gnames[b], dist) for a, b, dist in bad]
            return -1, []
        finally:
            m.geom_margin[self._arm_geoms] = saved_margin
            d.qpos[:] = saved
            mujoco.mj_kinematics(m, d)

    def _by_other_arm(self, contacts: list[Contact]) -> bool:
        """Whether every contact is with the other arm (which may move out of the way)."""
        mine = f"{ROBOT_PREFIX}{self.side}_"
        others = tuple(f"{ROBOT_PREFIX}{s}_" for s in self.world.scene.robot.arms
                       if s != self.side)
        return bool(contacts and others) and all(
            (b if a.startswith(mine) else a).startswith(others) for a, b, _ in contacts)

    def _sweep(self, a: FloatArray, b: FloatArray) -> float:
        """A rough measure of how far the arm sweeps from ``a`` to ``b`` [m] (joint
        motions weighted by their lever arms), to rank solutions."""
        return float(np.sum(self.lever * np.abs(b - a)))

    def _arc(self, a: FloatArray, b: FloatArray, thick: bool = True
             ) -> tuple[FloatArray, FloatArray]:
        """How far the arm's points move along the straight joint path from ``a`` to
        ``b``: path parameters ``u`` ``(m,)`` in [0, 1] and the distance [m] covered by
        then, ``s`` ``(m,)``. Per small step: the largest displacement of the joint
        centres and the tool (the links are straight between them), plus, when
        ``thick``, the links' turn times the thickest shape's radius (a bound for the
        points of the surface; the collision checks use it, the speed limit does not)."""
        dq = np.abs(b - a)
        m = max(1, int(math.ceil(float(dq.max()) / 0.02)))
        u = np.linspace(0.0, 1.0, m + 1)
        P = self.kin.joint_positions(self.world.get("torso"), a + u[:, None] * (b - a))
        step = np.linalg.norm(np.diff(P, axis=0), axis=2).max(axis=1)
        if thick:
            step = step + self._radius * (float(dq.sum()) / m)
        return u, np.concatenate([[0.0], np.cumsum(step)])

    def _densify(self, path: FloatArray, step: float = CHECK_STEP) -> FloatArray:
        """The path ``(n, 7)`` resampled so that no point of the arm moves more than
        ``step`` [m] between two samples (the start kept)."""
        out = [path[:1]]
        for a, b in zip(path[:-1], path[1:]):
            u, s = self._arc(a, b)
            n = max(1, int(math.ceil(s[-1] / step)))
            f = np.interp(np.linspace(0.0, s[-1], n + 1)[1:], s, u)
            out.append(a + f[:, None] * (b - a))
        return np.vstack(out)

    # -------------------------------------------------------------- planning
    def _toward(self, q0: FloatArray, q: FloatArray) -> FloatArray:
        """``q`` with its continuous joints moved to the turn nearest ``q0``."""
        d = np.where(self.continuous, (q - q0 + np.pi) % (2 * np.pi) - np.pi, q - q0)
        return q0 + d

    def _path(self, q0: FloatArray, target: FloatArray, cache: dict | None = None
              ) -> tuple[FloatArray | None, list[Contact]]:
        """A collision-free joint path ``(n, 7)`` from ``q0`` to ``target``: straight, else
        through home, else through the tucked posture; or ``None`` and the first path's
        contacts."""
        cache = {} if cache is None else cache
        target = self._toward(q0, target)
        first: list[Contact] = []
        vias: list[FloatArray | None] = [None]
        for p in (self.home, self.tuck):
            pq = self._toward(q0, np.array(p))
            if self._sweep(pq, target) > 1e-6 and self._sweep(q0, pq) > 1e-6:
                vias.append(pq)
        for via in vias:
            way = [q0, target] if via is None else [q0, via, self._toward(via, target)]
            ok = True
            for a, b in zip(way[:-1], way[1:]):
                key = (tuple(np.round(a, 6)), tuple(np.round(b, 6)))
                if key not in cache:
                    cache[key] = self._first_hit(self._densify(np.array([a, b])))
                hit, contacts = cache[key]
                if hit >= 0:
                    ok = False
                    first = first or contacts
                    break
            if ok:
                return np.array(way), []
        return None, first

    def _plan_to_goal(self) -> None:
        w = self.world
        w.sync()
        q0 = self.q
        torso = w.get("torso")
        base_T_goal = invert_transform(self.world_T_base()) @ self.goal
        pos_tol, ang_tol = self._tol
        rng = np.random.default_rng(0)  # the nearby goals are the same every time
        near = np.repeat(base_T_goal[None], 24, axis=0)
        near[:, :3, 3] += rng.normal(size=(24, 3)) * (0.25 * pos_tol)
        near[:, :3, :3] = Rotation.from_rotvec(
            rng.normal(size=(24, 3)) * (0.25 * ang_tol)).as_matrix() @ base_T_goal[:3, :3]
        cache: dict = {}
        why, contacts = "no IK solution: the goal is out of the arm's reach from here", []
        for G in (base_T_goal[None], near):
            sol = self.solver.solve(G, torso)
            if len(sol.q) == 0:
                continue
            Q = np.array([self._toward(q0, q) for q in sol.q])
            order = np.argsort([self._sweep(q0, q) for q in Q])[:_CANDIDATES]
            hits = [self._first_hit(Q[i][None]) for i in order]
            free = [i for i, (h, _) in zip(order, hits) if h < 0]
            if not free:
                why, contacts = "every IK solution collides", hits[0][1]
                continue
            clear = [i for i in free if self._first_hit(Q[i][None], CLEARANCE)[0] < 0]
            ranked = clear + [i for i in free if i not in clear]
            for i in ranked[:_PATH_TRIES]:
                path, c = self._path(q0, Q[i], cache)
                if path is not None:
                    self._start(path, "moving to the goal")
                    return
                if not contacts:
                    why, contacts = "every path to the goal collides", c
        self._blocked_or_wait(contacts, why)

    def _blocked_or_wait(self, contacts: list[Contact], why: str) -> None:
        """BLOCKED, unless only the other arm is in the way: then wait for it to move
        and plan again (the executor moves both arms at once; the PR2's tucked arms
        fold over each other and must unfold in turn)."""
        if self._by_other_arm(contacts):
            self.trajectory = None
            self.motion = Motion.MOVING
            self.message = f"waiting for the other arm to clear the way ({why})"
            self._retry_at = self.world.time + RETRY_S
            return
        self._end(Motion.BLOCKED, f"{why}: {_contact_text(contacts)}" if contacts else why)

    def _dls(self, q: FloatArray, base_T_target: FloatArray, iters: int = 20
             ) -> tuple[FloatArray | None, str]:
        """Damped least squares from ``q`` to a nearby tool pose; ``(q, "")`` or
        ``(None, why)``."""
        torso = self.world.get("torso")
        lam2 = 1e-4
        for _ in range(iters):
            T = self.kin.fk(torso, q)[0]
            e = np.concatenate([base_T_target[:3, 3] - T[:3, 3],
                                Rotation.from_matrix(base_T_target[:3, :3] @ T[:3, :3].T)
                                .as_rotvec()])
            if np.linalg.norm(e[:3]) < 1e-4 and np.linalg.norm(e[3:]) < 1e-3:
                break
            J = self.kin.jacobian(torso, q)[0]
            q = q + J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
        else:
            return None, "no IK solution for that step (at a singularity or out of reach)"
        out = ~self.continuous & ((q < self.lower - 1e-9) | (q > self.upper + 1e-9))
        if np.any(out):
            names = ", ".join(j.name for j, o in zip(self.desc.joints, out) if o)
            return None, f"joint limit: {names}"
        return q, ""

    # -------------------------------------------------------------- motion
    def _begin(self, timeout_s: float) -> None:
        self.trajectory = None
        self._k = 0
        self._t0 = self.world.time
        self._timeout = float(timeout_s)
        self._touch_anywhere = False
        self.world.sync()
        self._tolerated = self._self_depth(self.q[None])
        self._plan = None

    def _start(self, path: FloatArray, message: str) -> None:
        self.trajectory = self._timed(path)
        self._k = 0
        if len(self.trajectory) == 0:
            self._finish()
            return
        self.motion = Motion.MOVING
        self.message = message

    def _timed(self, path: FloatArray) -> FloatArray:
        """Configurations ``(n, 7)`` at each control cycle along the straight joint segments
        of ``path``, no point of the arm faster than the point speed and no joint faster
        than its limit (the start excluded, the end included)."""
        out = []
        for a, b in zip(path[:-1], path[1:]):
            u, s = self._arc(a, b, thick=False)
            dur = max(s[-1] / self.point_speed, float(np.max(np.abs(b - a) / self.joint_speed)))
            n = int(math.ceil(dur / DT - 1e-9))
            if n:
                f = np.interp(np.linspace(0.0, s[-1], n + 1)[1:], s, u)
                out.append(a + f[:, None] * (b - a))
        return np.vstack(out) if out else np.zeros((0, len(path[0])))

    def _end(self, motion: Motion, message: str) -> None:
        self.motion = motion
        self.message = message
        self.trajectory = None

    def _finish(self) -> None:
        if self.goal is None:
            self._end(Motion.REACHED, "")
            return
        T = self.tool_pose()
        d = float(np.linalg.norm(T[:3, 3] - self.goal[:3, 3]))
        a = float(rotation_angle(T[:3, :3], self.goal[:3, :3]))
        if d <= self._tol[0] and a <= self._tol[1]:
            self._end(Motion.REACHED, f"within {d * 100:.1f} cm and {math.degrees(a):.1f} deg "
                                      "of the goal")
        elif self._replans < _REPLANS:  # the base or torso moved under the arm: again
            self._replans += 1
            self._plan_to_goal()
        else:
            self._end(Motion.BLOCKED, f"ended {d * 100:.1f} cm and {math.degrees(a):.1f} deg "
                                      "from the goal")

    def tick(self, dt: float) -> None:
        """One control cycle."""
        self.moved = False
        self.tool_velocity = np.zeros(3)
        if self.motion != Motion.MOVING:
            return
        if self.world.time - self._t0 >= self._timeout - 1e-9:
            self._end(Motion.TIMEOUT, f"gave up after {self._timeout:g} s"
                      + (f" ({self.message})" if self.trajectory is None else ""))
            return
        if self.trajectory is None:  # waiting for the other arm
            if self._plan is not None and self.world.time >= self._retry_at - 1e-9:
                self._plan()
            return
        self.world.sync()
        q0 = self.q
        ahead = self.trajectory[self._k:self._k + LOOKAHEAD]
        hit, contacts = self._first_hit(self._densify(np.vstack([q0, ahead]))[1:])
        if hit >= 0:
            if self._plan is not None and self._by_other_arm(contacts):
                self._blocked_or_wait(contacts, "the other arm is in the way")
                return  # hold still, then plan again from here
            self._end(Motion.BLOCKED, "an obstacle is on the path; stopped short of it: "
                                      f"{_contact_text(contacts)}")
            return
        p0 = self.tool_pose(q0)[:3, 3]
        q1 = self.trajectory[self._k]
        self.world.set_arm_q(self.side, q1)
        self._k += 1
        self.moved = True
        self.tool_velocity = (self.tool_pose(q1)[:3, 3] - p0) / dt
        if self._k >= len(self.trajectory):
            self._finish()
