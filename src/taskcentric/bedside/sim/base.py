"""The simulated mobile base: a planned, collision-checked drive and an AR-tag servo.

``drive_to`` plans once, when it is called, and the base then follows the plan
one control cycle per :meth:`SimWorld.step`:

1. **Planning** on a 2-D grid of the room (2.5 cm cells). The furniture, the
   wall and the person (the geoms :meth:`Scene.robot_in_collision` checks the
   robot against) are projected onto the floor in height bands of 25 cm, and
   so is the robot (base, spine, torso, head and the arms as they are posed:
   tucked, or at home with the left arm held out above the bed beside it);
   correlating the two images band by band gives the configuration-space
   obstacles for one heading (by FFT). A holonomic base needs no more than two
   headings and a turn: it drives at the start heading to a place where it can
   turn on the spot (the union of its footprints over the turn is free),
   turns, and drives at the goal heading.
   Two Dijkstra searches (from the start, from the goal) pick the turning
   place that makes the whole drive shortest, then each leg is shortened to
   straight lines (line-of-sight over the grid). The grid is conservative
   (both images grown by three quarters of a cell), so a start or goal close
   to the bed can fall on an occupied cell; it is joined to the nearest free
   cell by a straight leg checked in the exact model.
2. **Verification** in the exact MuJoCo model: every pose the base will take,
   and one between each two, is checked with :meth:`Scene.robot_in_collision`
   before the base moves (about 2 ms per metre). Nothing is checked while
   driving: the plan holds while the room and the robot's posture stand still
   (the executor does not move the bed or the arms while it drives).
3. **Driving** at 0.3 m/s and 0.5 rad/s, then the **servo** over the last
   0.3 m at 0.1 m/s and 0.2 rad/s (see below for the numbers), ending at the
   goal plus a residual error drawn from the room's base error model
   (``robot.error``: sigma x, y, theta, room frame) with ``world.rng``: the
   placement error of the Monte Carlo evaluation of Chapter 2.

The servo (as hrl_pr2_ar_servo in the original, a straight approach on the
bed's AR tag) moves only on cycles with a fresh tag detection once it has
seen the tag. Until then it approaches along the path at the servo's speed
(from the foot of the bed a raised head rest hides the tag until about 0.15 m
before the goal; measured on a study trial whose servo, waiting at 0.3 m,
never started); it never ends at the goal without a detection. Without one
it holds still; after ``tag_patience_s`` (1 s) without a detection it gives up:
motion BLOCKED, message ``tag lost: ...``. The detection's pose is not fed
back into the servo, which steers on the true pose: the servo's accuracy is
what the room's error model stands for, and adding the detector's noise on
top would count that error twice. Without a tag detector
(``tag_detector=None``) the servo runs on the true pose without waiting for
detections.

Speeds and where they come from:

* autonomous 0.3 m/s and 0.5 rad/s: the PR2's base reaches about 1 m/s and
  1 rad/s (Willow Garage PR2 specifications; not in the reference files); the
  original web interface clamped the user's driving to 0.2 m/s
  (original_system.md §8). Beside a bed with a person in it we drive at a
  third of the maximum: stopping distance at the 10 Hz cycle is then 3 cm;
* servo 0.1 m/s and 0.2 rad/s: a third again, for the last 0.3 m beside the
  bed (the original servo's speeds are not in the reference; assumed);
* teleoperation (:meth:`SimBase.velocity`): clamped to 0.2 m/s (the original's
  clamp) and 0.5 rad/s (assumed).

Faults: ``tag_lost`` (seen through the tag detector, and also honoured here
when no detector is given) ends a servo in BLOCKED with ``tag lost`` in the
message. :meth:`SimBase.stop` halts at once; nothing moves until a new command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull, QhullError

from taskcentric.bedside.devices import BaseState, Motion, TagDetector
from taskcentric.bedside.sim.world import DT, SimWorld
from taskcentric.models.robot import ROBOT_PREFIX
from taskcentric.models.scene import Scene
from taskcentric.spatial import wrap_angle

FloatArray = NDArray[np.float64]

SPEED = 0.3  # [m/s] autonomous driving
TURN_SPEED = 0.5  # [rad/s]
SERVO_SPEED = 0.1  # [m/s] the AR-tag servo beside the bed
SERVO_TURN_SPEED = 0.2  # [rad/s]
SERVO_DISTANCE = 0.3  # [m] of path driven by the servo
TELEOP_SPEED = 0.2  # [m/s] the original web interface's clamp (original_system.md §8)
TELEOP_TURN_SPEED = 0.5  # [rad/s]
TAG_PATIENCE = 1.0  # [s] without a tag detection before the servo gives up
RESOLUTION = 0.025  # [m] planning grid
BAND = 0.25  # [m] height bands of the floor images
_HEADING_STEP = math.radians(5.0)  # footprints of a turn are rasterized this often
_GEOM_PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)
_ROUND = (int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_ELLIPSOID))
_LONG = (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER))


# ---------------------------------------------------------------------------- geometry



def _convolve_same(a: FloatArray, k: FloatArray) -> FloatArray:
    """``scipy.signal.fftconvolve(a, k, mode="same")`` with scipy.fft (importing
    scipy.signal costs over a second, more than the whole drive's planning)."""
    from scipy import fft

    shape = [a.shape[i] + k.shape[i] - 1 for i in range(2)]
    fshape = [fft.next_fast_len(n, real=True) for n in shape]
    full = fft.irfft2(fft.rfft2(a, fshape) * fft.rfft2(k, fshape), fshape)
    full = full[: shape[0], : shape[1]]
    r0 = (k.shape[0] - 1) // 2
    c0 = (k.shape[1] - 1) // 2
    return full[r0: r0 + a.shape[0], c0: c0 + a.shape[1]]


@dataclass(frozen=True)

class Shape2D:
    """A geom's projection on the floor: a convex polygon ``points`` ``(k, 2)`` [m], or a
    capsule (``points`` its segment ``(2, 2)``, ``radius`` > 0; a disc when both ends
    coincide)."""

    points: FloatArray
    radius: float = 0.0

    def transformed(self, R: FloatArray, t: FloatArray) -> Shape2D:
        return Shape2D(self.points @ R.T + t, self.radius)

    def bounds(self, grow: float) -> tuple[FloatArray, FloatArray]:
        g = self.radius + grow
        return self.points.min(axis=0) - g, self.points.max(axis=0) + g


def _geom_shapes(model: mujoco.MjModel, data: mujoco.MjData, ids: NDArray[np.int64]
                 ) -> list[tuple[Shape2D, float, float]]:
    """Floor projections of geoms ``ids`` with their height range ``(shape, z_lo, z_hi)``.

    Spheres and ellipsoids become discs (the largest semi-axis), capsules and cylinders
    capsules (a cylinder's flat ends overestimated), everything else the convex hull of
    its bounding box's corners.
    """
    out = []
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for g in ids:
        t = int(model.geom_type[g])
        if t == _GEOM_PLANE:
            continue
        p = data.geom_xpos[g]
        R = data.geom_xmat[g].reshape(3, 3)
        size = model.geom_size[g]
        if t in _ROUND:
            r = float(size.max() if t == _ROUND[1] else size[0])
            out.append((Shape2D(np.array([p[:2], p[:2]]), r), p[2] - r, p[2] + r))
        elif t in _LONG:
            a, b = p - R[:, 2] * size[1], p + R[:, 2] * size[1]
            r = float(size[0])
            out.append((Shape2D(np.array([a[:2], b[:2]]), r),
                        min(a[2], b[2]) - r, max(a[2], b[2]) + r))
        else:
            c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            corners = p + (c + signs * h) @ R.T
            xy = corners[:, :2]
            try:
                hull = xy[ConvexHull(xy).vertices]
            except QhullError:  # a projection with no area (a vertical sheet seen edge on)
                hull = np.array([xy.min(axis=0), [xy[:, 0].max(), xy[:, 1].min()],
                                 xy.max(axis=0), [xy[:, 0].min(), xy[:, 1].max()]])
            out.append((Shape2D(hull), corners[:, 2].min(), corners[:, 2].max()))
    return out


def _inside(points: FloatArray, shape: Shape2D, grow: float) -> NDArray[np.bool_]:
    """Which ``points`` ``(n, 2)`` lie in ``shape`` grown by ``grow`` [m]."""
    if shape.radius > 0.0 or len(shape.points) == 2:
        a, b = shape.points[0], shape.points[-1]
        ab = b - a
        L2 = float(ab @ ab)
        s = np.zeros(len(points)) if L2 == 0.0 else np.clip((points - a) @ ab / L2, 0.0, 1.0)
        d = np.linalg.norm(points - (a + s[:, None] * ab), axis=1)
        return d <= shape.radius + grow
    P = shape.points
    edges = np.roll(P, -1, axis=0) - P
    area2 = float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))
    sign = 1.0 if area2 >= 0 else -1.0  # counter-clockwise: the inside is on the left
    normals = sign * np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward
    normals /= np.linalg.norm(normals, axis=1, keepdims=True) + 1e-15
    off = np.einsum("ij,ij->i", normals, P)
    return np.all(points @ normals.T - off <= grow, axis=1)


@dataclass(frozen=True)
class Grid:
    """A floor grid: cell ``(i, j)`` has its centre at ``origin + (i, j) * resolution``."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    def centres(self) -> FloatArray:
        i, j = np.meshgrid(np.arange(self.shape[0]), np.arange(self.shape[1]), indexing="ij")
        return np.stack([i, j], axis=-1) * self.resolution + np.array(self.origin)

    def cell(self, xy: FloatArray) -> NDArray[np.int64]:
        """The nearest cells ``(..., 2)`` of points ``(..., 2)``, clipped into the grid."""
        ij = np.rint((np.asarray(xy) - np.array(self.origin)) / self.resolution).astype(int)
        return np.clip(ij, 0, np.array(self.shape) - 1)

    def inside(self, xy: FloatArray) -> NDArray[np.bool_]:
        ij = np.rint((np.asarray(xy) - np.array(self.origin)) / self.resolution)
        return np.all((ij >= 0) & (ij < np.array(self.shape)), axis=-1)

    def rasterize(self, shapes: list[Shape2D], grow: float) -> NDArray[np.bool_]:
        occ = np.zeros(self.shape, dtype=bool)
        for sh in shapes:
            lo, hi = sh.bounds(grow)
            i0, j0 = np.maximum(np.floor((lo - self.origin) / self.resolution).astype(int), 0)
            i1, j1 = np.minimum(np.ceil((hi - self.origin) / self.resolution).astype(int) + 1,
                                self.shape)
            if i0 >= i1 or j0 >= j1:
                continue
            ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
            pts = np.stack([ii.ravel(), jj.ravel()], axis=1) * self.resolution + self.origin
            occ[ii.ravel(), jj.ravel()] |= _inside(pts, sh, grow)
        return occ


# ---------------------------------------------------------------------------- checks


class PoseChecker:
    """Exact collision checks of base poses in the scene, leaving the scene as it was.

    The robot (base, torso, head, arms as posed) against the environment, as
    :meth:`Scene.robot_in_collision`.
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        m = scene.model
        self._adr = np.array([int(m.joint(f"{ROBOT_PREFIX}{n}").qposadr[0])
                              for n in ("base_x", "base_y", "base_theta")])

    def first_collision(self, poses: FloatArray) -> tuple[int, list[tuple[str, str, float]]]:
        """Index of the first pose ``(n, 3)`` in collision and its contacts, or ``-1``."""
        m, d = self.scene.model, self.scene.data
        saved = d.qpos.copy()
        try:
            for i, p in enumerate(np.atleast_2d(poses)):
                d.qpos[self._adr] = p
                mujoco.mj_kinematics(m, d)
                if self.scene.robot_in_collision():
                    return i, self.scene.contacts()
            return -1, []
        finally:
            d.qpos[:] = saved
            mujoco.mj_kinematics(m, d)


def _contact_text(contacts: list[tuple[str, str, float]]) -> str:
    pairs = sorted({(a, b) if a.startswith(ROBOT_PREFIX) else (b, a) for a, b, _ in contacts})
    shown = ", ".join(f"{a} touches {b}" for a, b in pairs[:3])
    return shown + (f" (+{len(pairs) - 3} more)" if len(pairs) > 3 else "")


# ---------------------------------------------------------------------------- planning


@dataclass(frozen=True)
class BasePlan:
    """A planned drive: ``waypoints`` ``(n, 3)`` ``(x, y, theta)`` in the room frame
    [m, rad], straight between them (theta continuous, not wrapped); ``message`` says
    why there is none when ``waypoints`` is ``None``."""

    waypoints: FloatArray | None
    message: str = ""
    seconds: float = 0.0  # wall time spent planning

    @property
    def length(self) -> float:
        if self.waypoints is None:
            return math.inf
        return float(np.sum(np.linalg.norm(np.diff(self.waypoints[:, :2], axis=0), axis=1)))


class FootprintPlanner:
    """Collision-free drives of the robot's footprint on a floor grid (see the module).

    Args:
        scene: the scene, configured as the robot is now (arms as they will be driven).
        resolution: the grid's cell size [m].
        margin: how far beyond the start, the goal and every obstacle the grid reaches [m].
    """

    def __init__(self, scene: Scene, resolution: float = RESOLUTION, margin: float = 1.0):
        self.scene = scene
        self.resolution = resolution
        self.margin = margin
        self.checker = PoseChecker(scene)
        self._grow = 0.75 * resolution  # each image, so that a grid pose never undercounts
        self.grid_: Grid | None = None  # the last plan's grid and free cells per heading
        self.free_: dict[str, NDArray[np.bool_]] = {}

    # -------------------------------------------------------------- images
    def _robot_shapes(self, pose: FloatArray) -> list[tuple[Shape2D, float, float]]:
        """The robot's shapes in its base frame with their height ranges, from the scene."""
        m = self.scene.model
        names = [m.geom(i).name for i in range(m.ngeom)]
        ids = np.array([i for i, n in enumerate(names)
                        if n.startswith(ROBOT_PREFIX) and m.geom_group[i] == 1])
        c, s = math.cos(pose[2]), math.sin(pose[2])
        R_inv = np.array([[c, s], [-s, c]])
        return [(sh.transformed(R_inv, -R_inv @ pose[:2]), lo, hi)
                for sh, lo, hi in _geom_shapes(m, self.scene.data, ids)]

    def _obstacle_shapes(self) -> list[tuple[Shape2D, float, float]]:
        # the geoms robot_in_collision checks the robot against (the scene's own mask)
        ids = np.flatnonzero(self.scene._env)
        return _geom_shapes(self.scene.model, self.scene.data, ids)

    def _bands(self, robot: list[tuple[Shape2D, float, float]],
               obstacles: list[tuple[Shape2D, float, float]]
               ) -> list[tuple[list[Shape2D], list[Shape2D]]]:
        """Height bands of ``BAND`` [m] over the robot's height: the robot's and the
        obstacles' shapes that meet each, bands with the same robot shapes merged (the
        robot meets an obstacle in one of them or the other: the same image), bands
        where either has none left out. An arm held out above the bed does not block
        the floor beside it."""
        z_lo = min(lo for _, lo, _ in robot)
        z_hi = max(hi for _, _, hi in robot)
        merged: dict[tuple[int, ...], set[int]] = {}
        for b0 in np.arange(z_lo, z_hi, BAND):
            b1 = b0 + BAND
            r = tuple(i for i, (_, lo, hi) in enumerate(robot) if hi >= b0 and lo <= b1)
            o = {i for i, (_, lo, hi) in enumerate(obstacles) if hi >= b0 and lo <= b1}
            if r and o:
                merged.setdefault(r, set()).update(o)
        return [([robot[i][0] for i in r], [obstacles[i][0] for i in sorted(o)])
                for r, o in merged.items()]

    def _samples(self, shapes: list[Shape2D], h: int) -> FloatArray:
        """Points ``(n, 2)`` every half cell inside the shapes (grown), within ``h`` cells."""
        reach = h * self.resolution
        fine = Grid((-reach, -reach), 0.5 * self.resolution, (4 * h + 1,) * 2)
        return fine.centres()[fine.rasterize(shapes, self._grow)]

    def _kernel(self, pts: FloatArray, headings: FloatArray, h: int) -> NDArray[np.bool_]:
        """The robot's floor image ``(2h + 1, 2h + 1)`` from its samples ``pts`` (union
        over ``headings``), centred on the base origin."""
        K = np.zeros((2 * h + 1, 2 * h + 1), dtype=bool)
        for th in headings:
            c, s = math.cos(th), math.sin(th)
            ij = np.rint(pts @ np.array([[c, s], [-s, c]]) / self.resolution).astype(int) + h
            ij = np.clip(ij, 0, 2 * h)
            K[ij[:, 0], ij[:, 1]] = True
        return K

    def _free(self, grid: Grid, samples: list[FloatArray], images: list[NDArray[np.bool_]],
              headings: FloatArray, h: int) -> NDArray[np.bool_]:
        """Cells where the robot, turned through ``headings``, touches nothing."""
        hit = np.zeros(grid.shape, dtype=bool)
        for pts, occ in zip(samples, images):
            hit |= self._cspace(occ, self._kernel(pts, headings, h))
        return ~hit

    @staticmethod
    def _cspace(occ: NDArray[np.bool_], K: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Cells where the robot, centred there with image ``K`` (odd sides), meets an
        obstacle: the correlation of the two images, by FFT."""
        return _convolve_same(occ.astype(float), K[::-1, ::-1].astype(float)) > 0.5

    # -------------------------------------------------------------- search
    @staticmethod
    def _graph(free: NDArray[np.bool_], res: float) -> csr_matrix:
        nx, ny = free.shape
        idx = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, w = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            j0, j1 = max(0, -dy), ny - max(0, dy)
            a = idx[0:nx - dx, j0:j1]
            b = idx[dx:nx, j0 + dy:j1 + dy]
            ok = free.ravel()[a] & free.ravel()[b]
            rows.append(a[ok])
            cols.append(b[ok])
            w.append(np.full(int(ok.sum()), res * math.hypot(dx, dy)))
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
        return csr_matrix((v, (r, c)), shape=(nx * ny, nx * ny))

    def _line_free(self, grid: Grid, free: NDArray[np.bool_], a: FloatArray,
                   b: FloatArray) -> bool:
        n = max(2, int(math.ceil(np.linalg.norm(b - a) / (0.5 * self.resolution))) + 1)
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        if not np.all(grid.inside(pts)):
            return False
        ij = grid.cell(pts)
        return bool(np.all(free[ij[:, 0], ij[:, 1]]))

    def _shorten(self, grid: Grid, free: NDArray[np.bool_], pts: FloatArray) -> FloatArray:
        """Greedy line-of-sight shortcuts of a grid path ``(n, 2)``."""
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            j = len(pts) - 1
            while j > i + 1 and not self._line_free(grid, free, pts[i], pts[j]):
                j -= 1
            out.append(pts[j])
            i = j
        return np.array(out)

    def _straight(self, a: FloatArray, b: FloatArray, step: float = 0.01) -> FloatArray:
        """Poses from ``a`` to ``b`` ``(3,)`` at ``step`` [m] (and 1 deg), ends included."""
        n = int(math.ceil(max(np.linalg.norm(b[:2] - a[:2]) / step,
                              abs(b[2] - a[2]) / math.radians(1.0)))) + 1
        return a + np.linspace(0.0, 1.0, max(n, 2))[:, None] * (b - a)

    def _join(self, grid: Grid, free: NDArray[np.bool_], pose: FloatArray,
              max_tries: int = 25) -> FloatArray | None:
        """A free cell's centre joined to ``pose`` by a straight leg free in the exact
        model (the pose's own cell if it is free)."""
        ij = grid.cell(pose[:2])
        if free[ij[0], ij[1]] and grid.inside(pose[:2]):
            return pose[:2].copy()
        cand = np.argwhere(free)
        if len(cand) == 0:
            return None
        xy = cand * self.resolution + np.array(grid.origin)
        d = np.linalg.norm(xy - pose[:2], axis=1)
        for k in np.argsort(d)[:max_tries]:
            if d[k] > 0.75:
                break
            target = np.array([*xy[k], pose[2]])
            if self.checker.first_collision(self._straight(pose, target))[0] < 0:
                return xy[k]
        return None

    def plan(self, start: tuple[float, float, float], goal: tuple[float, float, float]
             ) -> BasePlan:
        """A drive from ``start`` to ``goal`` ``(x, y, theta)``, or why there is none.

        The scene must be synced (the robot at ``start``, arms as they will be driven).
        """
        import time

        t0 = time.perf_counter()
        s = np.array(start, dtype=float)
        g = np.array(goal, dtype=float)
        dth = float(wrap_angle(g[2] - s[2]))
        g_cont = np.array([g[0], g[1], s[2] + dth])  # the goal heading, reached the short way

        hit, contacts = self.checker.first_collision(np.array([g_cont]))
        if hit >= 0:
            return BasePlan(None, f"the goal ({g[0]:.2f}, {g[1]:.2f}, "
                                  f"{math.degrees(g[2]):.0f} deg) is in collision: "
                                  f"{_contact_text(contacts)}", time.perf_counter() - t0)
        hit, contacts = self.checker.first_collision(np.array([s]))
        if hit >= 0:
            return BasePlan(None, "the robot is in collision where it starts: "
                                  f"{_contact_text(contacts)}; drive it clear first",
                            time.perf_counter() - t0)

        robot = self._robot_shapes(s)
        obstacles = self._obstacle_shapes()
        bands = self._bands(robot, obstacles)
        pts = np.concatenate([np.array([s[:2], g[:2]])]
                             + [np.array(sh.bounds(0.0)) for sh, _, _ in obstacles])
        lo = pts.min(axis=0) - self.margin
        hi = pts.max(axis=0) + self.margin
        shape = tuple(int(v) for v in np.ceil((hi - lo) / self.resolution).astype(int) + 1)
        grid = Grid((float(lo[0]), float(lo[1])), self.resolution, shape)
        images = [grid.rasterize(o, self._grow) for _, o in bands]
        reach = max(float(np.max(np.linalg.norm(sh.points, axis=1))) + sh.radius
                    for sh, _, _ in robot) + self._grow
        h = int(math.ceil(reach / self.resolution))
        samples = [self._samples(r, h) for r, _ in bands]
        free_s = self._free(grid, samples, images, np.array([s[2]]), h)
        free_g = self._free(grid, samples, images, np.array([g_cont[2]]), h)
        n_turn = max(2, int(math.ceil(abs(dth) / _HEADING_STEP)) + 1)
        free_turn = self._free(grid, samples, images, np.linspace(s[2], g_cont[2], n_turn), h)

        self.grid_ = grid  # kept for inspection (tests, pictures)
        self.free_ = {"start": free_s, "goal": free_g, "turn": free_turn}
        a = self._join(grid, free_s, s)
        b = self._join(grid, free_g, g_cont)
        if a is None or b is None:
            where = "start" if a is None else "goal"
            return BasePlan(None, f"no collision-free way out of the {where}: it is enclosed",
                            time.perf_counter() - t0)
        ia, ib = grid.cell(a), grid.cell(b)
        flat = lambda ij: int(ij[0] * shape[1] + ij[1])  # noqa: E731
        d1, p1 = dijkstra(self._graph(free_s, self.resolution), directed=False,
                          indices=flat(ia), return_predecessors=True)
        d2, p2 = dijkstra(self._graph(free_g, self.resolution), directed=False,
                          indices=flat(ib), return_predecessors=True)
        # turning costs its time at the driving speed, so that distance and time compare
        cost = d1 + d2 + abs(dth) * SPEED / TURN_SPEED
        cost[~free_turn.ravel()] = np.inf
        r = int(np.argmin(cost))
        if not np.isfinite(cost[r]):
            return BasePlan(None, f"no collision-free path from ({s[0]:.2f}, {s[1]:.2f}) to "
                                  f"({g[0]:.2f}, {g[1]:.2f}): the goal is enclosed or out of "
                                  "reach", time.perf_counter() - t0)

        def chain(pred: NDArray[np.int32], end: int) -> FloatArray:
            cells = [end]
            while pred[cells[-1]] >= 0:
                cells.append(int(pred[cells[-1]]))
            ij = np.array([(c // shape[1], c % shape[1]) for c in cells[::-1]])
            return ij * self.resolution + np.array(grid.origin)

        leg1 = chain(p1, r)  # a .. turning place
        leg2 = chain(p2, r)[::-1]  # turning place .. b
        leg1[0], leg2[-1] = a, b
        leg1 = self._shorten(grid, free_s, leg1)
        leg2 = self._shorten(grid, free_g, leg2)
        way = [s]
        way += [np.array([x, y, s[2]]) for x, y in leg1]
        way += [np.array([x, y, g_cont[2]]) for x, y in leg2]
        way.append(g_cont)
        W = np.array(way)
        keep = np.ones(len(W), dtype=bool)  # drop repeated poses
        keep[1:] = np.any(np.abs(np.diff(W, axis=0)) > 1e-9, axis=1)
        W = W[keep] if keep.sum() >= 2 else np.array([s, g_cont])
        return BasePlan(W, "", time.perf_counter() - t0)


# ---------------------------------------------------------------------------- timing


def _timed(waypoints: FloatArray, speed: float, turn_speed: float, dt: float) -> FloatArray:
    """Poses ``(n, 3)`` at every control cycle along straight segments at the speeds,
    the last one the final waypoint (the start itself excluded)."""
    if len(waypoints) < 2:
        return np.zeros((0, 3))
    seg = np.diff(waypoints, axis=0)
    dur = np.maximum(np.linalg.norm(seg[:, :2], axis=1) / speed, np.abs(seg[:, 2]) / turn_speed)
    t = np.concatenate([[0.0], np.cumsum(dur)])
    n = int(math.ceil(t[-1] / dt - 1e-9))
    if n == 0:
        return waypoints[-1:].copy()
    tk = np.minimum(np.arange(1, n + 1) * dt, t[-1])
    return np.stack([np.interp(tk, t, waypoints[:, i]) for i in range(3)], axis=1)


def _split(waypoints: FloatArray, tail: float) -> tuple[FloatArray, FloatArray]:
    """The polyline cut where ``tail`` [m] of its length is left: ``(head, tail)``, the cut
    pose ending the first and starting the second."""
    seg = np.linalg.norm(np.diff(waypoints[:, :2], axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    cut = max(s[-1] - tail, 0.0)
    k = int(np.searchsorted(s, cut, side="right")) - 1
    k = min(k, len(seg) - 1)
    f = 0.0 if seg[k] == 0 else (cut - s[k]) / seg[k]
    p = waypoints[k] + f * (waypoints[k + 1] - waypoints[k])
    if cut == 0.0:
        return waypoints[:1].copy(), waypoints.copy()
    return (np.vstack([waypoints[:k + 1], p]), np.vstack([p, waypoints[k + 1:]]))


# ---------------------------------------------------------------------------- device


class SimBase:
    """The robot's omnidirectional base in a :class:`SimWorld` (the :class:`Base` protocol).

    Registers itself as the world's ``base`` ticker. Its pose is the world's
    ``base_x``, ``base_y``, ``base_theta`` (the truth; :attr:`state` reports it).

    Args:
        world: the simulated world.
        tag_detector: the bed's AR-tag detector the servo needs; ``None`` servos on the
            true pose.
        speed, turn_speed: autonomous driving [m/s, rad/s].
        servo_speed, servo_turn_speed: the servo's [m/s, rad/s].
        servo_distance: the length of path the servo drives [m].
        teleop_speed, teleop_turn_speed: the clamps of :meth:`velocity`.
        tag_patience_s: how long the servo waits for a detection before it gives up [s].
        residual: draw the final placement error from the room's error model.
        resolution: the planning grid [m].
    """

    def __init__(self, world: SimWorld, tag_detector: TagDetector | None = None, *,
                 speed: float = SPEED, turn_speed: float = TURN_SPEED,
                 servo_speed: float = SERVO_SPEED, servo_turn_speed: float = SERVO_TURN_SPEED,
                 servo_distance: float = SERVO_DISTANCE, teleop_speed: float = TELEOP_SPEED,
                 teleop_turn_speed: float = TELEOP_TURN_SPEED,
                 tag_patience_s: float = TAG_PATIENCE, residual: bool = True,
                 resolution: float = RESOLUTION) -> None:
        self.world = world
        self.tag_detector = tag_detector
        self.speed, self.turn_speed = speed, turn_speed
        self.servo_speed, self.servo_turn_speed = servo_speed, servo_turn_speed
        self.servo_distance = servo_distance
        self.teleop_speed, self.teleop_turn_speed = teleop_speed, teleop_turn_speed
        self.tag_patience_s = tag_patience_s
        self.residual = residual
        self.resolution = resolution
        err = world.scene.room.robot.error
        self.sigma = np.array([err.get("x", 0.0), err.get("y", 0.0), err.get("theta", 0.0)])
        self.checker = PoseChecker(world.scene)
        self.motion = Motion.IDLE
        self.message = ""
        self.goal: tuple[float, float, float] | None = None
        self.plan: BasePlan | None = None
        self.planner: FootprintPlanner | None = None
        self.trajectory: FloatArray | None = None  # (n, 3) one pose per control cycle
        self.servo_from: int = 0  # index of the trajectory's first servo pose
        self.offset = np.zeros(3)  # the residual error drawn for the current drive
        self.moved = False  # whether the last cycle moved the base
        self.velocity_world = np.zeros(3)  # the last cycle's (vx, vy, wz) in the room frame
        self._k = 0
        self._t0 = 0.0
        self._timeout = math.inf
        self._servo = True
        self.open_loop = False
        self._waited = 0.0
        self._acquired = False  # the servo has seen the tag
        self._teleop: tuple[float, float, float] | None = None
        world.add_ticker("base", self.tick)

    # -------------------------------------------------------------- protocol
    @property
    def pose(self) -> tuple[float, float, float]:
        w = self.world
        return (w.get("base_x"), w.get("base_y"), w.get("base_theta"))

    @property
    def state(self) -> BaseState:
        return BaseState(self.pose, self.motion, self.goal, self.message)

    @property
    def phase(self) -> str:
        """``drive``, ``servo`` or ``idle``: what the current motion is doing."""
        if self.motion != Motion.MOVING or self.trajectory is None:
            return "idle"
        return "servo" if self._servo and self._k >= self.servo_from else "drive"

    def drive_to(self, goal: tuple[float, float, float], *, servo_on_tag: bool = True,
                 timeout_s: float = 120.0) -> None:
        """Plan a collision-free drive to ``goal`` and start it (see the module)."""
        self._teleop = None
        self.goal = tuple(float(v) for v in goal)  # type: ignore[assignment]
        self._servo = bool(servo_on_tag)
        self.open_loop = False
        self._t0 = self.world.time
        self._timeout = float(timeout_s)
        self._k = 0
        self._waited = 0.0
        self._acquired = False
        self.trajectory = None
        w = self.world
        w.sync()
        self.planner = FootprintPlanner(w.scene, self.resolution)
        plan = self.planner.plan(self.pose, self.goal)
        self.plan = plan
        if plan.waypoints is None:
            self._end(Motion.BLOCKED, plan.message)
            return
        offset = (w.rng.normal(0.0, 1.0, 3) * self.sigma) if self.residual else np.zeros(3)
        for _ in range(4):  # a residual that would touch the bed is halved
            traj, servo_from, hit = self._trajectory(plan.waypoints, offset)
            if hit is None or hit[0] < servo_from or not offset.any():
                break
            offset = 0.5 * offset if np.abs(offset).max() > 1e-3 else np.zeros(3)
        if hit is not None:
            k, contacts = hit
            x, y, th = traj[k]
            self._end(Motion.BLOCKED, f"the planned path touches the room at ({x:.2f}, "
                                      f"{y:.2f}, {math.degrees(th):.0f} deg): "
                                      f"{_contact_text(contacts)}")
            return
        self.offset = offset
        self.trajectory, self.servo_from = traj, servo_from
        self.motion = Motion.MOVING
        self.message = (f"driving {plan.length:.2f} m to ({self.goal[0]:.2f}, "
                        f"{self.goal[1]:.2f}, {math.degrees(self.goal[2]):.0f} deg)")

    def velocity(self, vx: float, vy: float, wz: float) -> None:
        """Teleoperation: ``(vx, vy)`` [m/s] in the base frame and ``wz`` [rad/s], clamped
        to the teleoperation speeds, held for the next control cycle."""
        v = np.array([vx, vy], dtype=float)
        n = float(np.linalg.norm(v))
        if n > self.teleop_speed:
            v *= self.teleop_speed / n
        wz = float(np.clip(wz, -self.teleop_turn_speed, self.teleop_turn_speed))
        self.trajectory = None
        self._teleop = (float(v[0]), float(v[1]), wz)
        self.motion = Motion.MOVING
        self.message = "teleoperation"

    def stop(self) -> None:
        """Halt now; nothing moves until a new command."""
        self.trajectory = None
        self._teleop = None
        self.moved = False
        self.velocity_world = np.zeros(3)
        self.motion = Motion.STOPPED
        self.message = "stopped"

    # -------------------------------------------------------------- simulation
    def _trajectory(self, waypoints: FloatArray, offset: FloatArray
                    ) -> tuple[FloatArray, int, tuple[int, list] | None]:
        """Per-cycle poses (the servo's blended toward ``goal + offset``), the index where
        the servo starts, and the first pose the exact check finds in collision."""
        dt = DT
        if self._servo or offset.any():
            head, tail = _split(waypoints, self.servo_distance)
        else:
            head, tail = waypoints, waypoints[-1:]
        drive = _timed(head, self.speed, self.turn_speed, dt)
        sv, st = ((self.servo_speed, self.servo_turn_speed) if self._servo
                  else (self.speed, self.turn_speed))
        servo = _timed(tail, sv, st, dt)
        if len(servo) == 0 and offset.any():
            servo = tail[-1:].copy()
        # the residual grows in over the servo: at least as many cycles as its speeds need
        need = int(math.ceil(max(np.linalg.norm(offset[:2]) / sv, abs(offset[2]) / st) / dt))
        if len(servo) < need:
            servo = np.vstack([servo, np.repeat(tail[-1:], need - len(servo), axis=0)])
        if len(servo):
            f = np.arange(1, len(servo) + 1) / len(servo)
            servo = servo + f[:, None] * offset
        traj = np.vstack([drive, servo]) if len(servo) else drive
        # every cycle's pose and one between each two, so that nothing thin is skipped
        prev = np.vstack([np.array([self.pose]), traj[:-1]])
        mid = 0.5 * (prev + traj)
        check = np.empty((2 * len(traj), 3))
        check[0::2], check[1::2] = mid, traj
        k, contacts = self.checker.first_collision(check)
        return traj, len(drive), (None if k < 0 else (k // 2, contacts))

    def _end(self, motion: Motion, message: str) -> None:
        self.motion = motion
        self.message = message
        self.trajectory = None
        self._teleop = None

    def _set_pose(self, p: FloatArray) -> None:
        old = np.array(self.pose)
        w = self.world
        w.set("base_x", p[0])
        w.set("base_y", p[1])
        w.set("base_theta", p[2])
        self.moved = bool(np.any(np.abs(p - old) > 1e-12))
        self.velocity_world = (p - old) / DT

    def _tag_seen(self) -> bool:
        if self.tag_detector is None:
            return not self.world.fault_active("tag_lost")  # the servo runs on the true pose
        det = None if self.world.fault_active("tag_lost") else self.tag_detector.detect()
        if det is not None and det.time >= self.world.time - 1e-9:
            return True
        # no detection: lost (it should be in view and is not) or out of view from here
        # (the goal faces away from the tag): then the last stretch is open-loop, on
        # odometry, as the original's servo_open_loop
        predict = getattr(self.tag_detector, "predict_visible", None)
        if predict is not None and predict() is False:
            if not self.open_loop:
                self.open_loop = True
                self.message = "the tag is out of view from the goal: open-loop approach"
            return True
        return False

    def tick(self, dt: float) -> None:
        """One control cycle."""
        self.moved = False
        self.velocity_world = np.zeros(3)
        if self._teleop is not None:
            self._tick_teleop(dt)
            return
        if self.motion == Motion.MOVING and self.trajectory is None:
            self.motion, self.message = Motion.IDLE, ""  # a teleoperation command ran out
        if self.motion != Motion.MOVING or self.trajectory is None:
            return
        if self.world.time - self._t0 >= self._timeout - 1e-9:
            self._end(Motion.TIMEOUT, f"gave up after {self._timeout:g} s "
                                      f"{self._distance_text()}")
            return
        if self._servo and self._k >= self.servo_from:
            seen = self._tag_seen()
            self._acquired = self._acquired or seen
            if not seen and not self._acquired and self._k < len(self.trajectory) - 1:
                pass  # not seen yet: approach along the path until it comes into view
            elif not seen:
                self._waited += dt
                if self._waited >= self.tag_patience_s - 1e-9:
                    self._end(Motion.BLOCKED, "tag lost: no detection of the bed's AR tag for "
                                              f"{self._waited:.1f} s during the servo; "
                                              f"stopped {self._distance_text()}")
                return  # hold still: once the tag was seen, never servo blind
            self._waited = 0.0
        self._set_pose(self.trajectory[self._k])
        self._k += 1
        if self._k >= len(self.trajectory):
            e = np.array(self.pose) - np.array(self.goal)
            self._end(Motion.REACHED, f"reached the goal within ({e[0] * 100:+.1f}, "
                                      f"{e[1] * 100:+.1f}) cm, "
                                      f"{math.degrees(float(wrap_angle(e[2]))):+.1f} deg")

    def _distance_text(self) -> str:
        if self.goal is None:
            return ""
        p = np.array(self.pose)
        d = math.hypot(p[0] - self.goal[0], p[1] - self.goal[1])
        a = abs(math.degrees(float(wrap_angle(p[2] - self.goal[2]))))
        return f"{d:.2f} m and {a:.0f} deg from the goal"

    def _tick_teleop(self, dt: float) -> None:
        vx, vy, wz = self._teleop  # type: ignore[misc]
        self._teleop = None
        if vx == vy == wz == 0.0:
            self.motion, self.message = Motion.IDLE, ""
            return
        p = np.array(self.pose)
        c, s = math.cos(p[2]), math.sin(p[2])
        new = p + np.array([c * vx - s * vy, s * vx + c * vy, wz]) * dt
        self.world.sync()
        k, contacts = self.checker.first_collision(np.array([0.5 * (p + new), new]))
        if k >= 0:
            self.motion = Motion.BLOCKED
            self.message = f"blocked: the robot would touch the room ({_contact_text(contacts)})"
            return
        self._set_pose(new)
        self.motion, self.message = Motion.MOVING, "teleoperation"
