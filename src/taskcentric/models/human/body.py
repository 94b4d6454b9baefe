"""The person's MuJoCo body: the capsule tree, its frames (sites) and kinematics."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from taskcentric.errors import UnknownNameError
from taskcentric.models.human.dimensions import _MALE_50TH, BodyDimensions
from taskcentric.models.human.joints import _ROOT_RANGE, ROOT_JOINTS, SIDES
from taskcentric.models.human.person_file import PersonProfile

FRAMES: dict[str, str] = {
    "head": "head centre; x out of the face, y person's left, z toward the top of the head",
    "mouth": "mouth, on the face surface; axes as head",
    "forehead": "forehead, on the face surface; axes as head",
    "eye_left": "left eye, on the face surface; x = gaze direction, axes as head",
    "eye_right": "right eye, on the face surface; x = gaze direction, axes as head",
    "chest": "sternum, on the chest surface; axes as head",
    **{
        f"{seg}_{side}": text
        for side in SIDES
        for seg, text in (
            ("upper_arm", "shoulder joint centre; x toward the elbow, y anterior, z = x cross y"),
            ("forearm", "elbow joint centre; x toward the wrist, y anterior, z = x cross y"),
            ("hand", "wrist joint centre; x toward the fingertips, y anterior (palm side "
             "in the anatomical posture), z = x cross y"),
            ("thigh", "hip joint centre; x toward the knee, y anterior, z = x cross y"),
            ("knee", "knee joint centre; x toward the hip, y anterior, z = x cross y"),
            ("shin", "knee joint centre; x toward the ankle, y anterior, z = x cross y"),
            ("foot", "ankle joint centre; x toward the toes, y person's left, z up the shin "
             "(axes as head; when supine x is world +z)"),
        )
    },
}  # fmt: skip
"""Frame (site) names without the prefix -> what the frame is."""

SKIN_RGBA = (0.87, 0.70, 0.58, 1.0)
INFLATE_RADIUS = 1.3  # cross-section +30 %, original_system.md §2.1
EXACT_SUFFIX = "~exact"  # the uninflated twin of an inflated geom (optimisation model)
INFLATE_FOOT = (1.2, 1.5, 1.5)  # foot (length, breadth, height); original (1.5, 1.2, 1.5)
# was given on mesh axes (breadth, length, height)
_SITE_SIZE = 0.01
_MAX_TRUNK_BEND = math.radians(80.0)  # largest head-rest angle the trunk capsules clear

# Mass fractions (de Leva 1996, male), per geom.
_MASS_FRACTION = {
    "pelvis": 0.1117, "abdomen": 0.1633, "chest": 0.1000, "shoulders": 0.0596,
    "neck": 0.0100, "head": 0.0594, "upper_arm": 0.0271, "forearm": 0.0162,
    "hand": 0.0061, "thigh": 0.1416, "shin": 0.0433, "foot": 0.0137,
}  # fmt: skip

# Site orientations in their body's frame (qpos = 0, standing), as rotation
# matrices whose columns are the frame's x, y, z axes.
_R_HEADLIKE = np.eye(3)
_R_LIMB = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])  # x=-z, y=+x, z=-y
_R_KNEE = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # x=+z, y=+x, z=+y


def _quat_wxyz(R: NDArray[np.float64]) -> list[float]:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return [float(w), float(x), float(y), float(z)]


class _Builder:
    def __init__(self, spec: mujoco.MjSpec, profile: PersonProfile, inflate: bool, prefix: str):
        self.spec = spec
        self.b = profile.body
        self.rom = profile.range_of_motion
        self.inflate = inflate
        self.prefix = prefix
        self.degree = bool(spec.compiler.degree)

    def _angle(self, rad: float) -> float:
        return math.degrees(rad) if self.degree else rad

    def body(self, parent: mujoco.MjsBody, name: str, pos) -> mujoco.MjsBody:
        return parent.add_body(name=self.prefix + name, pos=[float(v) for v in pos])

    def hinge(self, body: mujoco.MjsBody, name: str, axis) -> None:
        lo, hi = self.rom[name] if name in self.rom else _ROOT_RANGE["hinge"]
        body.add_joint(
            name=self.prefix + name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            range=[self._angle(lo), self._angle(hi)],
        )  # fmt: skip

    def slide(self, body: mujoco.MjsBody, name: str, axis) -> None:
        body.add_joint(
            name=self.prefix + name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE, range=list(_ROOT_RANGE["slide"]),
        )  # fmt: skip

    def capsule(self, body, name: str, kind: str, p0, p1, radius: float) -> None:
        fromto = [float(v) for v in (*p0, *p1)]
        for r, suffix, mass in self._variants(radius, kind):
            body.add_geom(
                name=self.prefix + name + suffix, type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=fromto, size=[float(r), 0.0, 0.0], mass=mass, **self._visual(suffix),
            )  # fmt: skip

    def box(self, body, name: str, kind: str, centre, half) -> None:
        for scale, suffix, mass in self._variants(1.0, kind, INFLATE_FOOT):
            body.add_geom(
                name=self.prefix + name + suffix, type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[float(v) for v in centre],
                size=[float(h * s) for h, s in zip(half, np.broadcast_to(scale, 3), strict=True)],
                mass=mass, **self._visual(suffix),
            )  # fmt: skip

    def _variants(self, size, kind: str, grow=INFLATE_RADIUS):
        """(size, name suffix, mass) of the geoms of one segment: the exact geom, or
        in the optimisation model the inflated one plus its massless exact twin
        (which the scene checks the robot's end effector against)."""
        mass = _MASS_FRACTION[kind] * self.b.mass
        if not self.inflate:
            return [(size, "", mass)]
        return [(np.asarray(grow) * size, "", mass), (size, EXACT_SUFFIX, 0.0)]

    @staticmethod
    def _visual(suffix: str = "") -> dict[str, Any]:
        rgba = list(SKIN_RGBA) if not suffix else [*SKIN_RGBA[:3], 0.0]
        return {"group": 1, "contype": 0, "conaffinity": 0, "rgba": rgba}

    def site(self, body, name: str, pos, R) -> None:
        body.add_site(
            name=self.prefix + name, pos=[float(v) for v in pos], quat=_quat_wxyz(R),
            size=[_SITE_SIZE, 0.0, 0.0], group=3, rgba=[0.9, 0.1, 0.1, 1.0],
        )  # fmt: skip


def trunk_layout(body: BodyDimensions) -> dict[str, tuple[float, float, float]]:
    """Where the trunk capsules sit: name -> (x of axis, z of axis, radius) [m].

    ``x`` is forward of the hip/shoulder joint line and ``z`` is up from the hip
    line (pelvis, abdomen) or from the lumbar joint (chest, shoulders), in the
    standing reference posture. Every capsule's back is flush with the plane
    ``x = -back_depth``. The abdomen ends low enough and the chest starts high
    enough that neither crosses the other section's support plane when the
    trunk bends up to 80 deg at the lumbar joint (circle tangent to both
    planes of a crease of angle a sits ``(r - back_depth) tan(a / 2)`` from it).
    """
    b = body
    t = math.tan(_MAX_TRUNK_BEND / 2.0)
    lay = {
        "pelvis": (b.pelvis_radius - b.back_depth, b.pelvis_radius - b.hip_to_seat,
                   b.pelvis_radius),
        "abdomen": (b.abdomen_radius - b.back_depth,
                    b.lumbar_height - max(b.abdomen_radius - b.back_depth, 0.0) * t - 0.005,
                    b.abdomen_radius),
        "chest": (b.chest_radius - b.back_depth,
                  max(b.chest_radius - b.back_depth, 0.0) * t + 0.005, b.chest_radius),
        "shoulders": (b.shoulder_radius - b.back_depth, b.trunk_length - b.lumbar_height,
                      b.shoulder_radius),
    }  # fmt: skip
    return lay


# The head's weight presses the back of the head into the mattress by this much [m]
# (as the arms, posture.SUPINE_ARM_SINK): the neck sits that much less far forward
# than a head resting on the back plane would need. With the head radius calibrated
# to the original's head (0.0965 m) it keeps the head centre where the ANSUR-breadth
# head (0.085 m) resting on the back plane put it, 2 cm above the original model's
# head frame; the original head, 0.196 m deep about a centre 0.065 m above the
# mattress, pressed 3.3 cm into it.
HEAD_SINK = 0.0115


def _head_forward(b: BodyDimensions) -> float:
    # The neck axis runs through the head centre, which sits far enough forward
    # for the back of the head to lie HEAD_SINK behind the back plane.
    return b.head_radius - b.back_depth - HEAD_SINK


def add_person(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    profile: PersonProfile,
    *,
    inflate: bool,
    prefix: str = "person/",
) -> None:
    """Add the person's capsule tree under ``parent`` (usually ``spec.worldbody``).

    Every body, joint, geom and site is named ``prefix + ...``: joints as in
    :data:`JOINT_NAMES`, sites as in :data:`FRAMES`, bodies ``<segment>_link``,
    geoms ``<segment>`` (e.g. ``person/upper_arm_left``). Geoms are in group 1
    with ``contype = conaffinity = 0`` (the scene sets collision bits); sites
    are in group 3. Joint limits come from ``profile.range_of_motion``.

    Args:
        spec: the spec to add to; its ``compiler.degree`` setting is honoured.
        parent: the body to attach the person's root to.
        profile: the person.
        inflate: True for the optimisation model (every capsule radius x1.3,
            foot boxes x(1.2, 1.5, 1.5) in length, breadth, height, about their
            centre; lengths unchanged), each inflated geom with an exact, massless,
            invisible twin named ``<geom>~exact``; False for the exact model.
        prefix: name prefix.
    """
    bld = _Builder(spec, profile, inflate, prefix)
    b = profile.body
    lay = trunk_layout(b)

    pelvis = bld.body(parent, "pelvis_link", (0.0, 0.0, 0.0))
    for name, axis in zip(ROOT_JOINTS[:3], np.eye(3), strict=True):
        bld.slide(pelvis, name, axis)
    bld.hinge(pelvis, "root_yaw", (0, 0, 1))
    bld.hinge(pelvis, "root_pitch", (0, 1, 0))
    bld.hinge(pelvis, "root_roll", (1, 0, 0))
    x, z, r = lay["pelvis"]
    hw = max(b.pelvis_breadth / 2.0 - r, 1e-3)
    bld.capsule(pelvis, "pelvis", "pelvis", (x, -hw, z), (x, hw, z), r)
    x, z, r = lay["abdomen"]
    hw = max(b.abdomen_breadth / 2.0 - r, 1e-3)
    bld.capsule(pelvis, "abdomen", "abdomen", (x, -hw, z), (x, hw, z), r)

    torso = bld.body(pelvis, "torso_link", (0.0, 0.0, b.lumbar_height))
    bld.hinge(torso, "lumbar", (0, 1, 0))
    x, z, r = lay["chest"]
    hw = max(b.chest_breadth / 2.0 - r, 1e-3)
    bld.capsule(torso, "chest", "chest", (x, -hw, z), (x, hw, z), r)
    bld.site(torso, "chest", (x + r, 0.0, z), _R_HEADLIKE)
    x, z, r = lay["shoulders"]
    hw = max(b.shoulder_half_width - r / 2.0, 1e-3)
    bld.capsule(torso, "shoulders", "shoulders", (x, -hw, z), (x, hw, z), r)

    shoulder_z = b.trunk_length - b.lumbar_height
    neck = bld.body(torso, "head_link", (_head_forward(b), 0.0, shoulder_z + b.neck_base_height))
    bld.hinge(neck, "neck_rotation", (0, 0, 1))
    bld.hinge(neck, "neck_tilt", (0, 1, 0))
    bld.capsule(neck, "neck", "neck", (0, 0, -0.5 * b.neck_base_height),
                (0, 0, 0.5 * b.neck_length), b.neck_radius)  # fmt: skip
    rh = b.head_radius
    half = max(b.head_height / 2.0 - rh, 1e-3)
    zc = b.neck_length
    bld.capsule(neck, "head", "head", (0, 0, zc - half), (0, 0, zc + half), rh)
    bld.site(neck, "head", (0, 0, zc), _R_HEADLIKE)
    k = b.stature / _MALE_50TH.stature

    def face(dz: float, dy: float = 0.0) -> tuple[float, float, float]:
        # a point on the front of the head capsule at height dz above its centre
        off = max(abs(dz) - half, 0.0)
        depth = math.sqrt(max(rh**2 - off**2, 0.0))
        return (math.sqrt(max(depth**2 - dy**2, 0.0)), dy, zc + dz)

    bld.site(neck, "mouth", face(-0.065 * k), _R_HEADLIKE)  # original mouth goal z
    bld.site(neck, "forehead", face(0.070 * k), _R_HEADLIKE)
    for side, sign in zip(SIDES, (1.0, -1.0), strict=True):
        bld.site(neck, f"eye_{side}", face(0.020 * k, sign * 0.032 * k), _R_HEADLIKE)

    for side, sign in zip(SIDES, (1.0, -1.0), strict=True):
        shoulder = (0.0, sign * b.shoulder_half_width, shoulder_z)
        ua = bld.body(torso, f"upper_arm_{side}_link", shoulder)
        bld.hinge(ua, f"shoulder_{side}_flexion", (0, -1, 0))
        bld.hinge(ua, f"shoulder_{side}_abduction", (sign, 0, 0))
        bld.hinge(ua, f"shoulder_{side}_rotation", (0, 0, -sign))
        bld.capsule(ua, f"upper_arm_{side}", "upper_arm", (0, 0, 0), (0, 0, -b.upper_arm_length),
                    b.upper_arm_radius)  # fmt: skip
        bld.site(ua, f"upper_arm_{side}", (0, 0, 0), _R_LIMB)
        fa = bld.body(ua, f"forearm_{side}_link", (0, 0, -b.upper_arm_length))
        bld.hinge(fa, f"elbow_{side}", (0, -1, 0))
        bld.capsule(fa, f"forearm_{side}", "forearm", (0, 0, 0), (0, 0, -b.forearm_length),
                    b.forearm_radius)  # fmt: skip
        bld.site(fa, f"forearm_{side}", (0, 0, 0), _R_LIMB)
        hand = bld.body(fa, f"hand_{side}_link", (0, 0, -b.forearm_length))
        tip = max(b.hand_length - b.hand_radius, 1e-3)
        bld.capsule(hand, f"hand_{side}", "hand", (0, 0, 0), (0, 0, -tip), b.hand_radius)
        bld.site(hand, f"hand_{side}", (0, 0, 0), _R_LIMB)

        th = bld.body(pelvis, f"thigh_{side}_link", (0.0, sign * b.hip_half_width, 0.0))
        bld.hinge(th, f"hip_{side}_flexion", (0, -1, 0))
        bld.hinge(th, f"hip_{side}_abduction", (sign, 0, 0))
        # leg capsules sit forward of the joint line so their backs are
        # leg_back_depth behind it
        xt = max(b.thigh_radius - b.leg_back_depth, 0.0)
        bld.capsule(th, f"thigh_{side}", "thigh", (xt, 0, 0), (xt, 0, -b.thigh_length),
                    b.thigh_radius)  # fmt: skip
        bld.site(th, f"thigh_{side}", (0, 0, 0), _R_LIMB)
        sh = bld.body(th, f"shin_{side}_link", (0, 0, -b.thigh_length))
        bld.hinge(sh, f"knee_{side}", (0, 1, 0))
        xs = max(b.shin_radius - b.leg_back_depth, 0.0)
        bld.capsule(sh, f"shin_{side}", "shin", (xs, 0, 0), (xs, 0, -b.shin_length), b.shin_radius)
        bld.site(sh, f"knee_{side}", (0, 0, 0), _R_KNEE)
        bld.site(sh, f"shin_{side}", (0, 0, 0), _R_LIMB)
        ft = bld.body(sh, f"foot_{side}_link", (0, 0, -b.shin_length))
        heel = min(0.2 * b.foot_length, b.leg_back_depth)
        top = 0.01
        bld.box(
            ft, f"foot_{side}", "foot",
            (b.foot_length / 2.0 - heel, 0.0, (top - b.ankle_height) / 2.0),
            (b.foot_length / 2.0, b.foot_breadth / 2.0, (top + b.ankle_height) / 2.0),
        )  # fmt: skip
        bld.site(ft, f"foot_{side}", (0, 0, 0), _R_HEADLIKE)


def frame_world_poses(
    model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "person/"
) -> dict[str, NDArray[np.float64]]:
    """``world_T_frame`` (4, 4) of every site named ``prefix + frame``.

    Keys are the frame names without the prefix (see :data:`FRAMES`). Call
    ``mujoco.mj_kinematics`` (or ``mj_forward``) on ``data`` first.
    """
    out: dict[str, NDArray[np.float64]] = {}
    for i in range(model.nsite):
        name = model.site(i).name
        if name.startswith(prefix):
            T = np.eye(4)
            T[:3, :3] = data.site_xmat[i].reshape(3, 3)
            T[:3, 3] = data.site_xpos[i]
            out[name[len(prefix) :]] = T
    return out


def apply_posture(model: mujoco.MjModel, data: mujoco.MjData, posture: Mapping[str, float]) -> None:
    """Write a posture (full joint name, e.g. ``"person/lumbar"`` -> value) into qpos."""
    for name, value in posture.items():
        try:
            jnt = model.joint(name)
        except KeyError:
            names = [model.joint(i).name for i in range(model.njnt)]
            raise UnknownNameError("joint", name, names) from None
        data.qpos[jnt.qposadr[0]] = value


# --------------------------------------------------------------------------
# Forward kinematics of the bare person (the posture solvers' probe)
# --------------------------------------------------------------------------


@lru_cache(maxsize=16)
def _fk_model(body: BodyDimensions) -> mujoco.MjModel:
    # Exact model with unlimited joints for the posture solvers' forward kinematics.
    spec = mujoco.MjSpec()
    add_person(spec, spec.worldbody, PersonProfile("fk", "male", body), inflate=False)
    return spec.compile()


class SiteHeights:
    """Forward kinematics of the exact person alone, with unlimited joints.

    Load a posture, change single joints, read site heights; the posture
    solvers use it to put limbs on a surface.
    """

    def __init__(self, body: BodyDimensions) -> None:
        self.model = _fk_model(body)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._adr = {
            m.joint(i).name[len("person/") :]: int(m.jnt_qposadr[i]) for i in range(m.njnt)
        }
        self._site = {m.site(i).name[len("person/") :]: i for i in range(m.nsite)}

    def load(self, q: Mapping[str, float]) -> None:
        """Set a whole posture (then :meth:`set` joints and read :meth:`heights`)."""
        qpos = self.data.qpos
        qpos[:] = 0.0
        for k, v in q.items():
            qpos[self._adr[k]] = v

    def set(self, joint: str, value: float) -> None:
        self.data.qpos[self._adr[joint]] = value

    def heights(self, names: Sequence[str]) -> list[float]:
        """Heights [m] of sites after forward kinematics of the loaded posture."""
        mujoco.mj_kinematics(self.model, self.data)
        xpos = self.data.site_xpos
        return [float(xpos[self._site[n], 2]) for n in names]


@lru_cache(maxsize=16)
def site_heights(body: BodyDimensions) -> SiteHeights:
    """The (cached) :class:`SiteHeights` probe of ``body``."""
    return SiteHeights(body)
