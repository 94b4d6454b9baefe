"""The simulated PR2 torso, pan-tilt head with its camera, and the bed's AR tag detector.

Numbers and where they come from:

* torso speed 0.013 m/s: the PR2 URDF's torso_lift_joint velocity limit
  (reference/pr2/pr2_kinematics.yaml);
* head pan/tilt speed 1.0 rad/s: below the URDF limits (6 and 5 rad/s), as the
  PR2's head controllers move when tracking; assumed;
* the camera: the robot file's head camera (55 deg vertical field of view);
* the AR tag: 15 cm marker (original_system.md §8, ar_track_alvar), here on a
  post 0.45 m above the bed's headboard, tilted 45 deg up toward the foot of the bed
  so that it faces a robot beside the bed or at its foot; seen only inside the
  camera's field of view, within 5 m (base selection refused tags farther
  than 5 m), facing the camera within 70 deg, and with a free line of sight
  (a ray cast in the scene); its pose comes with noise growing with distance
  (5 mm and 0.5 deg per metre, assumed).

Faults: ``tag_lost`` hides the tag (something comes between camera and tag).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from taskcentric.bedside.devices import CameraImage, JointState, Motion, TagDetection
from taskcentric.bedside.sim.world import TAG_SITE, SimWorld
from taskcentric.models.robot import ROBOT_PREFIX
from taskcentric.spatial import make_transform

TORSO_SPEED = 0.013  # [m/s]
HEAD_SPEED = 1.0  # [rad/s]
TORSO_TOL = 0.002  # [m]
HEAD_TOL = math.radians(0.5)
TAG_SIZE = 0.15  # [m]
TAG_RANGE = 5.0  # [m]
TAG_MAX_VIEW_ANGLE = math.radians(70.0)
TAG_NOISE_POS_PER_M = 0.005  # [m per m of distance]
TAG_NOISE_ANG_PER_M = math.radians(0.5)
CAMERA = f"{ROBOT_PREFIX}head_camera"


class SimTorso:
    """The prismatic torso of the robot in a :class:`SimWorld`."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        lo, hi = world.scene.robot.torso.soft or world.scene.robot.torso.hard or (0.0, 0.3)
        self.range = (lo, hi)
        self.target: float | None = None
        self.motion = Motion.IDLE
        self.moving = False
        world.add_ticker("torso", self.tick)

    def command(self, height: float) -> None:
        self.target = min(max(float(height), self.range[0]), self.range[1])
        self.motion = Motion.MOVING

    def stop(self) -> None:
        self.target = None
        self.motion = Motion.STOPPED
        self.moving = False

    @property
    def state(self) -> JointState:
        t = () if self.target is None else (self.target,)
        return JointState((self.world.get("torso"),), self.motion, t or None)

    def tick(self, dt: float) -> None:
        self.moving = False
        if self.motion != Motion.MOVING or self.target is None:
            return
        err = self.target - self.world.get("torso")
        if abs(err) <= TORSO_TOL:
            self.motion = Motion.REACHED
            return
        self.world.set("torso", self.world.get("torso")
                       + math.copysign(min(TORSO_SPEED * dt, abs(err)), err))
        self.moving = True


def tag_world_pose(world: SimWorld) -> np.ndarray:
    """``world_T_tag`` ``(4, 4)``: the tag's centre and axes (z = its normal)."""
    world.sync()
    sid = world.model.site(f"{world.bed_name}/{TAG_SITE}").id
    return make_transform(world.data.site_xpos[sid], world.data.site_xmat[sid].reshape(3, 3))


class SimHead:
    """Pan and tilt of the robot's head, tag tracking, and the camera's images."""

    def __init__(self, world: SimWorld, detector: SimTagDetector | None = None) -> None:
        self.world = world
        self.joints = [f"{ROBOT_PREFIX}{j.name}" for j in world.scene.robot.head_joints]
        self.limits = [j.soft or j.hard for j in world.scene.robot.head_joints]
        self.target: tuple[float, float] | None = None
        self.motion = Motion.IDLE
        self.tracking = False
        self.tag_world: np.ndarray | None = None
        self.detector = detector
        self._renderer: mujoco.Renderer | None = None
        world.add_ticker("head", self.tick)

    # -------------------------------------------------------------- protocol
    def set_pan_tilt(self, pan: float, tilt: float) -> None:
        (plo, phi), (tlo, thi) = self.limits
        self.target = (min(max(pan, plo), phi), min(max(tilt, tlo), thi))
        self.motion = Motion.MOVING

    def look_at(self, world_point: tuple[float, float, float]) -> None:
        self.set_pan_tilt(*self.pan_tilt_for(np.asarray(world_point, dtype=float)))

    def track_tag(self, on: bool) -> None:
        self.tracking = bool(on)

    def stop(self) -> None:
        self.target = None
        self.tracking = False
        self.motion = Motion.STOPPED

    @property
    def state(self) -> JointState:
        return JointState(tuple(self.world.get(j) for j in self.joints), self.motion,
                          self.target)

    def capture(self, width: int = 640, height: int = 480) -> CameraImage:
        self.world.sync()
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (
                width, height):
            self._renderer = mujoco.Renderer(self.world.model, height=height, width=width)
        self._renderer.update_scene(self.world.data, camera=CAMERA)
        pixels = self._renderer.render().copy()
        fovy = float(self.world.model.cam_fovy[self.world.model.camera(CAMERA).id])
        return CameraImage(pixels, self.world.time, fovy)

    # -------------------------------------------------------------- simulation
    def pan_tilt_for(self, point: np.ndarray) -> tuple[float, float]:
        """Pan and tilt that put ``point`` in the middle of the view (approximately:
        from the pan joint's axis, ignoring the small offsets of tilt and camera)."""
        self.world.sync()
        m, d = self.world.model, self.world.data
        pan_body = m.body(self.joints[0].replace("_joint", "_link")).id
        origin = d.xpos[pan_body]
        R_parent = d.xmat[m.body_parentid[pan_body]].reshape(3, 3)
        v = R_parent.T @ (point - origin)
        pan = math.atan2(v[1], v[0])
        tilt = math.atan2(-v[2], math.hypot(v[0], v[1]))  # PR2 tilt: positive looks down
        return pan, tilt

    def tick(self, dt: float) -> None:
        if self.tracking:
            # aim at the last place the tag was seen: it is fixed to the bed, so while the
            # base turns the head keeps it in view from odometry, as the PR2's tracker does
            det = self.detector.detect() if self.detector is not None else None
            if det is not None:
                self.tag_world = det.world_T_tag[:3, 3].copy()
            if self.tag_world is not None:
                self.target = self._clip(self.pan_tilt_for(self.tag_world))
                self.motion = Motion.MOVING
        if self.target is None or self.motion not in (Motion.MOVING,):
            return
        done = True
        for j, goal in zip(self.joints, self.target):
            err = goal - self.world.get(j)
            if abs(err) > HEAD_TOL:
                done = False
                self.world.set(j, self.world.get(j)
                               + math.copysign(min(HEAD_SPEED * dt, abs(err)), err))
        if done and not self.tracking:
            self.motion = Motion.REACHED

    def _clip(self, pt: tuple[float, float]) -> tuple[float, float]:
        (plo, phi), (tlo, thi) = self.limits
        return (min(max(pt[0], plo), phi), min(max(pt[1], tlo), thi))


class SimTagDetector:
    """Sees the bed's AR tag when the head camera can."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.last: TagDetection | None = None

    def _geometry(self, tag: np.ndarray) -> tuple[str, float]:
        """Why the tag at ``tag`` cannot be seen from the camera as posed ('' if it can be),
        from the view's geometry alone (range, field of view, facing), and its distance."""
        w = self.world
        m, d = w.model, w.data
        cam = m.camera(CAMERA).id
        to_tag = tag[:3, 3] - d.cam_xpos[cam]
        dist = float(np.linalg.norm(to_tag))
        if dist > TAG_RANGE:
            return f"the tag is {dist:.1f} m away (beyond {TAG_RANGE:g} m)", dist
        local = d.cam_xmat[cam].reshape(3, 3).T @ to_tag  # camera: looks along -z, y up
        if local[2] >= 0:
            return "the tag is behind the camera", dist
        fovy = math.radians(float(m.cam_fovy[cam]))
        fovx = 2 * math.atan(math.tan(fovy / 2) * 4 / 3)
        if abs(math.atan2(local[0], -local[2])) > fovx / 2 or abs(
                math.atan2(local[1], -local[2])) > fovy / 2:
            return "the tag is outside the camera's view", dist
        if float(np.dot(tag[:3, 2], -to_tag / dist)) < math.cos(TAG_MAX_VIEW_ANGLE):
            return "the tag is seen too obliquely", dist
        return "", dist

    def visible(self) -> tuple[bool, str, np.ndarray, float]:
        """``(seen, why not, world_T_tag, distance)`` from the true scene."""
        w = self.world
        w.sync()
        m, d = w.model, w.data
        tag = tag_world_pose(w)
        why, dist = self._geometry(tag)
        if w.fault_active("tag_lost"):
            return False, "the tag is hidden (something is in the way)", tag, dist
        if why:
            return False, why, tag, dist
        # line of sight: a ray from just ahead of the camera (outside the head's own
        # collision box) to the tag, against everything in collision group 1
        cam_pos = d.cam_xpos[m.camera(CAMERA).id]
        direction = (tag[:3, 3] - cam_pos) / dist
        start = cam_pos + 0.15 * direction
        geomid = np.array([-1], dtype=np.int32)
        groups = np.array([0, 1, 0, 0, 0, 0], dtype=np.uint8)
        hit = mujoco.mj_ray(m, d, start, direction, groups, 1, -1, geomid)
        if geomid[0] >= 0 and hit < dist - 0.15 - 0.03:
            return False, f"the tag is occluded by {m.geom(int(geomid[0])).name}", tag, dist
        return True, "", tag, dist

    def predict_visible(self) -> bool | None:
        """Whether the tag should be in view now, from where it was last seen and the
        camera's pose (the robot's own kinematics): the geometry only, not occlusions.
        ``None`` if it was never seen. A servo tells "lost" (should be seen, is not)
        from "out of view" (cannot be seen from here) by this."""
        if self.last is None:
            return None
        self.world.sync()
        return self._geometry(self.last.world_T_tag)[0] == ""

    def detect(self) -> TagDetection | None:
        seen, _, tag, dist = self.visible()
        if not seen:
            return None
        rng = self.world.rng
        noisy = tag.copy()
        noisy[:3, 3] += rng.normal(0.0, TAG_NOISE_POS_PER_M * dist, 3)
        angle = rng.normal(0.0, TAG_NOISE_ANG_PER_M * dist, 3)
        from scipy.spatial.transform import Rotation

        noisy[:3, :3] = Rotation.from_rotvec(angle).as_matrix() @ tag[:3, :3]
        self.last = TagDetection(noisy, dist, self.world.time)
        return self.last
