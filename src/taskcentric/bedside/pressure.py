"""The Autobed's pressure-sensing mat, simulated: a 64 x 27 pressure image of the person at 5 Hz.

The real mat (dissertation §3.3.1; original_system.md §8) is a BodiTrak BT3510
with 64 x 27 taxels at a 0.0286 m pitch, lying on the mattress under the sheet,
read at 5 Hz. :class:`SimulatedPressureMat` synthesizes its images from the
person's capsule body (:mod:`taskcentric.models.human`) resting on the bed.

Frames and conventions
----------------------
* **Bed frame** (as :mod:`taskcentric.models.furniture`): origin on the floor
  at the head end, ``x`` along the bed toward the feet, ``y`` to the left of a
  supine person, ``z`` up [m]. With the built-in rooms it is the world frame.
* **Mat coordinates** ``(u, v)`` [m]: ``u`` along the mat surface from its top
  (head-end) edge toward the feet, ``v`` across from its centre line, ``+``
  toward bed ``+y``. Taxel ``(i, j)`` (row ``i`` from the head end, column
  ``j`` toward ``+y``) is centred at ``u = (i + 1/2) pitch``,
  ``v = (j - (cols - 1)/2) pitch``. Arrays are ``(rows, cols)`` = ``(64, 27)``.
* **Placement**: the mat's top edge lies on the mattress's head end (bed
  ``x = 0.075`` for the built-in Autobed: head-rest hinge 0.755 less its 0.68 m
  length), centred across the bed. It covers 1.83 x 0.77 m of the 2.02 x
  0.875 m mattress, so the 0.19 m at the foot end is not sensed: a tall
  person's heels rest off the mat (measured, noiseless: the 1.87 m / 95 kg
  study person puts 3.6 % of the body weight there, the 50th-percentile male
  2.0 %). The original located its mat in the head-rest frame and assumed the
  head ~25 cm from the mat's top; with this placement our supine people's head
  centres lie 0.25-0.31 m from it, which agrees.
* The mat bends with the mattress at the head-rest hinge: taxels with
  ``u < hinge_x - top_x`` lie on the head-rest plane, rising toward the head at
  the head-rest angle; their normal is ``(sin a, 0, cos a)``.
* **Units**: taxel values are pressures in **kPa** (1 mmHg = 0.1333 kPa); a
  taxel's force is its pressure times the taxel area ``pitch**2`` (8.18 cm^2).

The physical model
------------------
Each body segment (one capsule, or the foot's box) rests on a soft mattress
modelled as a spring per point (a Winkler foundation, the "spring per taxel"
of bedside_notes.md, as the lab's synthetic training images dropped capsule
bodies onto a soft simulated mattress): pressure ``k * penetration`` along the
surface normal, with penetration measured from the segment's lowest surface
above each point (an exact ray cast against the capsule or box). Each segment
in contact settles as a rigid body: it sinks and tilts until the springs
carry its weight and its pressure is centred under its centre of mass along
the surface normal (force and two moment balances, solved by Newton's
method; a segment hanging over the mattress's edge cannot centre its support
and is left where the iterations stop). On the head rest only the normal part
of the support is sensed: a segment resting there presses ``m g cos a`` into
the mat, friction carrying the rest (hence at
high head-rest angles the trunk and head fade from the image, as the
dissertation observed for the head). Segments that do not touch the mattress
(the neck, a raised limb: lowest point more than :attr:`Mattress.contact_gap_m`
above it) hand their weight to their neighbours in the body tree, applied at
their own centre of mass. On a flat bed the summed load therefore equals the
body weight and the centre of pressure lies under the body's centre of mass,
up to the load outside the mat and the sensor's errors.

The sensor (:class:`SensorModel`) then blurs the image slightly (the sheet and
the mat's cross-talk), applies a fixed per-taxel gain error, per-read gain and
additive noise, a dead band and saturation.

Parameters and sources: stiffness ``k = 2e5 Pa/m`` (assumed; for the 78 kg
50th-percentile male it gives sinks of 1-3 cm and peaks of 35-45 mmHg under the
head, chest and abdomen, 56 mmHg where pelvis and thighs overlap, within the
range of interface pressures usually reported for supine people on foam
mattresses; the flat-heeled foot boxes read ~14 mmHg where real heels peak;
the lab's capsule simulation used a per-contact spring of 1196.5 in unstated
units, bedside_notes.md); saturation 200 mmHg (top of the BodiTrak display
scale, "5-200 mmHg", BodiTrak LT manual); dead band 1 mmHg, gain error 5 %,
read noise 2 % + 0.05 kPa, blur sigma 0.35 taxel (assumed; with them the noisy
image's total is within 2 % of the noiseless one). Occupancy: the summed load
above 20 kg (dissertation §3.3.1; the original server's raw-unit rule was
sum >= 800).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d

from taskcentric.bedside import devices
from taskcentric.errors import InvalidInputError
from taskcentric.models import human
from taskcentric.models.furniture import BedSpec, bed_support

FloatArray = NDArray[np.float64]

ROWS = 64
COLS = 27
PITCH_M = 0.0286
RATE_HZ = 5.0
KPA_PER_MMHG = 0.133322
GRAVITY = 9.81
OCCUPANCY_THRESHOLD_KG = 20.0
"""Occupied when the summed load exceeds this (dissertation §3.3.1: ~20 kg)."""
DEFAULT_BED = BedSpec()
"""The built-in Autobed's geometry."""


# ---------------------------------------------------------------------------
# geometry and images


@dataclass(frozen=True)
class MatGeometry:
    """Where the mat's taxels are in the bed frame.

    Attributes:
        top_x: bed-frame x of the mat's top (head-end) edge with the bed flat [m];
            with the head rest raised the mat keeps its length along the surface.
        surface_z: bed-frame z of the flat mattress surface [m].
        hinge_x: bed-frame x of the head-rest hinge line, at surface level [m].
        head_rest: head-rest angle [rad] (0 = flat).
        center_y: bed-frame y of the mat's centre line [m].
        rows, cols, pitch: the taxel grid; ``pitch`` [m].
    """

    top_x: float
    surface_z: float
    hinge_x: float
    head_rest: float = 0.0
    center_y: float = 0.0
    rows: int = ROWS
    cols: int = COLS
    pitch: float = PITCH_M

    @classmethod
    def on_bed(
        cls, bed: BedSpec = DEFAULT_BED, height: float = 0.0, head_rest: float = 0.0, **kw: float
    ) -> MatGeometry:
        """The mat on the Autobed at ``height`` [m] and ``head_rest`` [rad]: its top edge on
        the mattress's head end, centred across (see the module docstring)."""
        lo, hi = bed.joint_ranges()["head_rest"]
        if not lo - 1e-9 <= head_rest <= hi + 1e-9:
            raise InvalidInputError("bed/head_rest", head_rest, f"a value in [{lo:g}, {hi:g}] rad")
        kw.setdefault("top_x", bed.head_rest_hinge_x - bed.head_rest_length)
        return cls(
            surface_z=bed.mattress_top_z + height,
            hinge_x=bed.head_rest_hinge_x,
            head_rest=float(head_rest),
            **kw,
        )

    @property
    def length(self) -> float:
        """Sensed length along the surface [m]."""
        return self.rows * self.pitch

    @property
    def width(self) -> float:
        """Sensed width [m]."""
        return self.cols * self.pitch

    @property
    def taxel_area(self) -> float:
        """Area of one taxel [m^2]."""
        return self.pitch**2

    @property
    def hinge_u(self) -> float:
        """Mat coordinate ``u`` of the hinge line [m]."""
        return self.hinge_x - self.top_x

    def u_centers(self) -> FloatArray:
        """``u`` of the row centres ``(rows,)`` [m]."""
        return (np.arange(self.rows) + 0.5) * self.pitch

    def v_centers(self) -> FloatArray:
        """``v`` of the column centres ``(cols,)`` [m]."""
        return (np.arange(self.cols) - (self.cols - 1) / 2) * self.pitch

    def uv_to_bed(self, u: FloatArray | float, v: FloatArray | float,
                  height: FloatArray | float = 0.0) -> FloatArray:
        """Bed-frame points ``(..., 3)`` at mat coordinates ``(u, v)`` [m], ``height`` [m]
        above the mat along its normal."""
        u, v, height = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (u, v, height)))
        d = np.maximum(self.hinge_u - u, 0.0)  # distance up the head rest
        c, s = math.cos(self.head_rest), math.sin(self.head_rest)
        x = np.where(d > 0, self.hinge_x - d * c, self.hinge_x + (u - self.hinge_u))
        z = self.surface_z + d * s
        incl = d > 0
        x = x + height * np.where(incl, s, 0.0)
        z = z + height * np.where(incl, c, 1.0)
        return np.stack([x, self.center_y + v, z], axis=-1)

    def bed_to_uv(self, points: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Mat coordinates ``(u, v)`` [m] of bed-frame points ``(..., 3)`` projected along
        the surface normal of the section they are over, and their height above it [m]."""
        p = np.asarray(points, dtype=float)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        c, s = math.cos(self.head_rest), math.sin(self.head_rest)
        h_flat = z - self.surface_z
        h_incl = (x - self.hinge_x) * s + (z - self.surface_z) * c
        u_flat = self.hinge_u + (x - self.hinge_x)
        u_incl = self.hinge_u - ((self.hinge_x - x) * c + (z - self.surface_z) * s)
        on_incl = (h_incl < h_flat) & (u_incl < self.hinge_u)
        return (np.where(on_incl, u_incl, u_flat), y - self.center_y,
                np.where(on_incl, h_incl, h_flat))

    def surface_height(self, points: FloatArray) -> FloatArray:
        """Height [m] of bed-frame points ``(..., 3)`` above the (bent) mattress surface.

        The raised head rest and the flat section form a valley; a point is above
        the surface by the smaller of its heights above the two planes.
        """
        p = np.asarray(points, dtype=float)
        c, s = math.cos(self.head_rest), math.sin(self.head_rest)
        h_flat = p[..., 2] - self.surface_z
        h_incl = (p[..., 0] - self.hinge_x) * s + (p[..., 2] - self.surface_z) * c
        return np.minimum(h_flat, h_incl)

    def taxel_centers(self) -> FloatArray:
        """Bed-frame centres of the taxels ``(rows, cols, 3)`` [m]."""
        u, v = np.meshgrid(self.u_centers(), self.v_centers(), indexing="ij")
        return self.uv_to_bed(u, v)


@dataclass(frozen=True, eq=False)
class PressureImage(devices.PressureImage):
    """One frame of the mat: the device image (:class:`taskcentric.bedside.devices.
    PressureImage`: ``taxels`` ``(rows, cols)`` [kPa], row 0 at the head end, column 0
    at bed ``-y``, the supine person's right; ``time`` [s]; ``pitch`` [m]; ``origin``
    the bed-frame ``(x, y)`` of taxel (0, 0)'s centre) with the mat's full geometry
    (``geometry``: the bend at the head-rest hinge, the surface height). Make one
    with :meth:`of`.
    """

    geometry: MatGeometry | None = None

    @classmethod
    def of(cls, taxels: FloatArray, time: float, geometry: MatGeometry) -> PressureImage:
        """The image of ``taxels`` [kPa] at ``time`` [s] on a mat at ``geometry``."""
        o = geometry.uv_to_bed(0.5 * geometry.pitch, geometry.v_centers()[0])
        return cls(taxels, float(time), geometry.pitch, (float(o[0]), float(o[1])), geometry)

    @property
    def force_n(self) -> float:
        """Summed normal force on the mat [N]."""
        return self.total_force

    @property
    def load_kg(self) -> float:
        """Summed load expressed as a mass [kg] (``force_n / g``)."""
        return self.force_n / GRAVITY

    @property
    def occupied(self) -> bool:
        """Whether the summed load exceeds :data:`OCCUPANCY_THRESHOLD_KG`."""
        return is_occupied(self)


def geometry_of(image: devices.PressureImage) -> MatGeometry:
    """The mat geometry of any device image: its own when it has one, else a flat mat
    at the lowest bed height placed by the image's ``pitch`` and ``origin``."""
    g = getattr(image, "geometry", None)
    if isinstance(g, MatGeometry):
        return g
    rows, cols = np.shape(image.taxels)
    bed = BedSpec()
    return MatGeometry(
        top_x=image.origin[0] - 0.5 * image.pitch,
        center_y=image.origin[1] + 0.5 * (cols - 1) * image.pitch,
        surface_z=bed.mattress_top_z, hinge_x=bed.head_rest_hinge_x, rows=rows, cols=cols,
        pitch=image.pitch,
    )  # fmt: skip


def center_of_pressure(image: devices.PressureImage) -> tuple[float, float]:
    """Centre of pressure ``(u, v)`` in mat coordinates [m] (NaN on an empty image)."""
    p = np.asarray(image.taxels)
    total = float(p.sum())
    if total <= 0.0:
        return math.nan, math.nan
    g = geometry_of(image)
    return (float(p.sum(axis=1) @ g.u_centers()) / total,
            float(p.sum(axis=0) @ g.v_centers()) / total)


def is_occupied(image: devices.PressureImage,
                threshold_kg: float = OCCUPANCY_THRESHOLD_KG) -> bool:
    """Bed occupancy from the summed load (dissertation §3.3.1: above ~20 kg)."""
    return image.total_force / GRAVITY > threshold_kg


# ---------------------------------------------------------------------------
# the person's pose on the bed


@dataclass(frozen=True)
class BedPose:
    """How the person lies on the bed, on top of the supine posture
    (:func:`taskcentric.models.human.posture_supine_on_bed`). Lengths [m], angles [rad].

    Attributes:
        offset_x: along the bed, + toward the feet (the scene's ``person/offset_x``).
        offset_y: across, + toward bed ``+y`` (``person/offset_y``).
        yaw: turn of the whole body about the vertical through the hip midpoint,
            + counter-clockwise seen from above (exact on a flat bed; on a raised head
            rest the trunk then leaves the head-rest plane a little).
        neck_rotation: head turn, + to the person's left (``person/neck_rotation``).
        neck_tilt: chin down (+) or up (-).
        shoulder_abduction: (left, right) arm abduction added to the posture's
            (+ away from the body, in the mattress plane).
        hip_abduction: (left, right) leg abduction added to the posture's.
        head_contact: where the skull rests on the mattress relative to the head
            centre, ``(along, across)`` the bed [m], on top of what the head's turn
            does (see :func:`skull_contact_offset`): a person's own skull shape
            and hair. The body model's head is a sphere, whose support is always
            straight under its centre; a real head's is not.
    """

    offset_x: float = 0.0
    offset_y: float = 0.0
    yaw: float = 0.0
    neck_rotation: float = 0.0
    neck_tilt: float = 0.0
    shoulder_abduction: tuple[float, float] = (0.0, 0.0)
    hip_abduction: tuple[float, float] = (0.0, 0.0)
    head_contact: tuple[float, float] = (0.0, 0.0)


# The skull seen from above the face as an ellipse: half its length (glabella to
# the back of the head) and half its breadth, ANSUR II men's means 199.5 and
# 154.3 mm (reference human/anthropometrics.yaml).
SKULL_HALF_LENGTH = 0.0998
SKULL_HALF_BREADTH = 0.0772


def skull_contact_offset(neck_rotation: float, half_length: float = SKULL_HALF_LENGTH,
                         half_breadth: float = SKULL_HALF_BREADTH) -> float:
    """How far the skull's lowest point lies across the bed from the head centre [m]
    when the face turns by ``neck_rotation`` [rad] (+ to the person's left, bed +y).

    The lowest point of an ellipse turned by ``t`` lies ``(a^2 - b^2) sin t cos t /
    sqrt(a^2 cos^2 t + b^2 sin^2 t)`` beside its centre, away from the face: 1.8 cm
    for a 30 deg turn, 3 mm for 5 deg.
    """
    a, b, t = half_length, half_breadth, neck_rotation
    c, s = math.cos(t), math.sin(t)
    return -(a * a - b * b) * s * c / math.sqrt(a * a * c * c + b * b * s * s)


@dataclass(frozen=True)
class PoseVariation:
    """The seeded pose generator: how a person lies down (a session) and how the pose
    drifts between images. Standard deviations [m, rad]; ``*_range`` are uniform.

    Session (:meth:`session_pose`): where on the bed (``offset_y`` uniform in
    ``+-offset_y_range``, ``offset_x`` normal with ``offset_x_sigma``), a slight
    skew (``yaw_sigma``), arms and legs apart (abduction uniform in
    ``*_abduction_range``, each side drawn separately), a head turn
    (``neck_rotation_sigma``), where the skull rests (``head_contact_sigma``,
    along and across). Per image (:meth:`image_pose`): small shifts of
    the whole body (``shift_sigma``, breathing and fidgeting), skew, head turn
    and tilt, and limb angles (``limb_sigma``).
    The defaults describe people asked to lie comfortably, looking straight up,
    as in the dissertation's §3.4 study (assumed values; the skull's resting
    point: 1.5 cm along and 1 cm across, for the asymmetry of real skulls and
    hair, assumed).
    """

    offset_y_range: float = 0.10
    offset_x_sigma: float = 0.025
    yaw_sigma: float = math.radians(3.0)
    shoulder_abduction_range: tuple[float, float] = (0.0, math.radians(20.0))
    hip_abduction_range: tuple[float, float] = (0.0, math.radians(8.0))
    neck_rotation_sigma: float = math.radians(5.0)
    shift_sigma: float = 0.005
    image_yaw_sigma: float = math.radians(0.5)
    image_neck_rotation_sigma: float = math.radians(3.0)
    image_neck_tilt_sigma: float = math.radians(3.0)
    limb_sigma: float = math.radians(2.0)
    head_contact_sigma: tuple[float, float] = (0.015, 0.010)

    def session_pose(self, rng: np.random.Generator, base: BedPose = BedPose()) -> BedPose:
        """A pose a person might settle into, around ``base``."""
        sa = rng.uniform(*self.shoulder_abduction_range, size=2)
        ha = rng.uniform(*self.hip_abduction_range, size=2)
        hc = rng.normal(0.0, 1.0, size=2) * np.asarray(self.head_contact_sigma)
        return replace(
            base,
            offset_x=base.offset_x + rng.normal(0.0, self.offset_x_sigma),
            offset_y=base.offset_y + rng.uniform(-self.offset_y_range, self.offset_y_range),
            yaw=base.yaw + rng.normal(0.0, self.yaw_sigma),
            neck_rotation=base.neck_rotation + rng.normal(0.0, self.neck_rotation_sigma),
            shoulder_abduction=(base.shoulder_abduction[0] + sa[0],
                                base.shoulder_abduction[1] + sa[1]),
            hip_abduction=(base.hip_abduction[0] + ha[0], base.hip_abduction[1] + ha[1]),
            head_contact=(base.head_contact[0] + hc[0], base.head_contact[1] + hc[1]),
        )

    def image_pose(self, rng: np.random.Generator, base: BedPose) -> BedPose:
        """``base`` with the small between-image changes."""
        d = rng.normal(0.0, self.shift_sigma, size=2)
        limbs = rng.normal(0.0, self.limb_sigma, size=4)
        return replace(
            base,
            offset_x=base.offset_x + d[0],
            offset_y=base.offset_y + d[1],
            yaw=base.yaw + rng.normal(0.0, self.image_yaw_sigma),
            neck_rotation=base.neck_rotation + rng.normal(0.0, self.image_neck_rotation_sigma),
            neck_tilt=base.neck_tilt + rng.normal(0.0, self.image_neck_tilt_sigma),
            shoulder_abduction=(max(base.shoulder_abduction[0] + limbs[0], 0.0),
                                max(base.shoulder_abduction[1] + limbs[1], 0.0)),
            hip_abduction=(max(base.hip_abduction[0] + limbs[2], 0.0),
                           max(base.hip_abduction[1] + limbs[3], 0.0)),
        )


STILL = PoseVariation(
    offset_y_range=0.0, offset_x_sigma=0.0, yaw_sigma=0.0, shoulder_abduction_range=(0.0, 0.0),
    hip_abduction_range=(0.0, 0.0), neck_rotation_sigma=0.0, shift_sigma=0.0,
    image_yaw_sigma=0.0, image_neck_rotation_sigma=0.0, image_neck_tilt_sigma=0.0,
    limb_sigma=0.0, head_contact_sigma=(0.0, 0.0),
)  # fmt: skip
"""No pose variation: every image of the base pose."""


@dataclass(frozen=True, eq=False)
class PosedBody:
    """The person's segments posed on the bed, in the bed frame.

    Capsules ``a``, ``b`` ``(n, 3)`` (axis end points [m]), ``radius`` ``(n,)``;
    boxes ``box_center`` ``(m, 3)``, ``box_R`` ``(m, 3, 3)`` (columns = box axes),
    ``box_half`` ``(m, 3)``. ``mass`` [kg] and ``com`` [m] ``(n + m,)``/``(n + m, 3)``
    list the capsules first, then the boxes; ``names`` likewise; ``neighbours``
    the segments adjacent in the body tree. ``head`` is the head frame's origin
    (the head centre) [m] and ``frames`` every body frame's origin [m].
    """

    names: tuple[str, ...]
    a: FloatArray
    b: FloatArray
    radius: FloatArray
    box_center: FloatArray
    box_R: FloatArray
    box_half: FloatArray
    mass: FloatArray
    com: FloatArray
    neighbours: tuple[tuple[int, ...], ...]
    head: FloatArray
    frames: dict[str, FloatArray]
    pose: BedPose

    @property
    def n_capsules(self) -> int:
        return len(self.radius)

    @property
    def total_mass(self) -> float:
        return float(self.mass.sum())

    @property
    def center_of_mass(self) -> FloatArray:
        """Whole-body centre of mass ``(3,)`` [m]."""
        return self.mass @ self.com / self.mass.sum()

    def lowest_heights(self, geometry: MatGeometry) -> FloatArray:
        """Each segment's lowest point above the mattress surface [m] ``(n + m,)``."""
        h_cap = np.minimum(geometry.surface_height(self.a), geometry.surface_height(self.b))
        h_cap = h_cap - self.radius
        signs = np.array(np.meshgrid(*([[-1.0, 1.0]] * 3), indexing="ij")).reshape(3, -1).T
        corners = self.box_center[:, None, :] + np.einsum(
            "mij,mkj->mki", self.box_R, signs * self.box_half[:, None, :]
        )
        h_box = geometry.surface_height(corners).min(axis=1)
        return np.concatenate([h_cap, h_box])


class PersonOnBed:
    """A person's exact capsule body, lying supine on the Autobed, posed in the bed frame.

    Args:
        profile: the person.
        bed: the bed's geometry.
    """

    def __init__(self, profile: human.PersonProfile, bed: BedSpec = DEFAULT_BED) -> None:
        self.profile = profile
        self.bed = bed
        spec = mujoco.MjSpec()
        human.add_person(spec, spec.worldbody, profile, inflate=False)
        masses = {g.name: float(g.mass) for g in spec.geoms}
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        names = [m.geom(i).name for i in range(m.ngeom)]
        caps = [i for i in range(m.ngeom) if m.geom_type[i] == mujoco.mjtGeom.mjGEOM_CAPSULE]
        boxes = [i for i in range(m.ngeom) if m.geom_type[i] == mujoco.mjtGeom.mjGEOM_BOX]
        if len(caps) + len(boxes) != m.ngeom:
            raise InvalidInputError("person geoms", names, "capsules and boxes only")
        self._caps, self._boxes = np.array(caps), np.array(boxes)
        order = caps + boxes
        self.names = tuple(names[i].removeprefix("person/") for i in order)
        self.mass = np.array([masses[names[i]] for i in order])
        # segments are neighbours when on one body or on a parent and its child
        body = m.geom_bodyid[order]
        parent = m.body_parentid
        self.neighbours = tuple(
            tuple(j for j in range(len(order)) if j != i and (
                body[j] == body[i] or parent[body[j]] == body[i] or parent[body[i]] == body[j]))
            for i in range(len(order))
        )  # fmt: skip
        self._head = self.names.index("head")
        self._qadr = {m.joint(j).name: int(m.jnt_qposadr[j]) for j in range(m.njnt)}
        self._sites = {m.site(i).name.removeprefix("person/"): i for i in range(m.nsite)}

    def posture(self, pose: BedPose, height: float = 0.0,
                head_rest: float = 0.0) -> dict[str, float]:
        """Joint values (full names) of ``pose`` on the bed at ``height`` [m] and
        ``head_rest`` [rad]."""
        support = bed_support(self.bed, height, head_rest)
        q = human.posture_supine_on_bed(
            self.profile, support, offset_x=pose.offset_x, offset_y=pose.offset_y,
            neck_rotation=pose.neck_rotation,
        )  # fmt: skip
        # yaw about the vertical through the hip midpoint (the root's origin)
        q["person/root_yaw"] += pose.yaw
        q["person/neck_tilt"] += pose.neck_tilt
        for k, side in enumerate(human.SIDES):
            q[f"person/shoulder_{side}_abduction"] += pose.shoulder_abduction[k]
            q[f"person/hip_{side}_abduction"] += pose.hip_abduction[k]
        return q

    def pose(self, pose: BedPose = BedPose(), height: float = 0.0,
             head_rest: float = 0.0) -> PosedBody:
        """The segments in ``pose`` on the bed at ``height`` [m] and ``head_rest`` [rad]."""
        d = self.data
        d.qpos[:] = 0.0
        for name, v in self.posture(pose, height, head_rest).items():
            d.qpos[self._qadr[name]] = v
        mujoco.mj_kinematics(self.model, d)
        m = self.model
        c = self._caps
        pos = d.geom_xpos[c]
        axis = d.geom_xmat[c].reshape(-1, 3, 3)[:, :, 2]
        half = m.geom_size[c, 1][:, None]
        b = self._boxes
        pos = pos.copy()
        # the skull rests where its shape puts it, not under the sphere's centre: move
        # the head's sphere by that much (its load; the head frame stays the truth)
        shift = np.array([pose.head_contact[0],
                          pose.head_contact[1] + skull_contact_offset(pose.neck_rotation), 0.0])
        pos[self._head] += _yawed(shift, pose.yaw)
        com = np.concatenate([pos, d.geom_xpos[b]])
        frames = {n: d.site_xpos[i].copy() for n, i in self._sites.items()}
        return PosedBody(
            names=self.names, a=pos - half * axis, b=pos + half * axis,
            radius=m.geom_size[c, 0].copy(), box_center=d.geom_xpos[b].copy(),
            box_R=d.geom_xmat[b].reshape(-1, 3, 3).copy(), box_half=m.geom_size[b].copy(),
            mass=self.mass, com=com, neighbours=self.neighbours, head=frames["head"],
            frames=frames, pose=pose,
        )  # fmt: skip


def _yawed(v: FloatArray, yaw: float) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


# ---------------------------------------------------------------------------
# the mattress and the sensor


RESTING_SEGMENTS = frozenset({"pelvis", "thigh", "shin", "foot"})


@dataclass(frozen=True)
class Mattress:
    """The soft mattress under the mat (a Winkler foundation).

    Attributes:
        stiffness: spring per unit area, pressure per penetration [Pa/m].
        contact_gap_m: a segment whose lowest point lies more than this above the
            undeformed surface does not touch it [m].
        resting_gap_m: the same for the segments that rest on the seat section by
            gravity (:data:`RESTING_SEGMENTS`: pelvis and legs) [m]. The posture
            (:func:`taskcentric.models.human.posture_supine_on_bed`) keeps a person
            who lies toward the head on a raised head rest with the pelvis and legs
            floating, by up to 4.8 cm (5 cm toward the head, head rest 75 deg); with
            2 cm they left the image in some frames and the summed load flickered
            between 35 and 18 kg. A real pelvis sits on the seat.
        supersample: points per taxel side where the springs are evaluated (the taxel
            integrates the pressure over its area).
    """

    stiffness: float = 2.0e5
    contact_gap_m: float = 0.02
    resting_gap_m: float = 0.06
    supersample: int = 2

    def __post_init__(self) -> None:
        if not (self.stiffness > 0 and math.isfinite(self.stiffness)):
            raise InvalidInputError("stiffness", self.stiffness, "a stiffness > 0 [Pa/m]")
        if self.supersample < 1:
            raise InvalidInputError("supersample", self.supersample, "an integer >= 1")


@dataclass(frozen=True)
class SensorModel:
    """The mat's errors. Pressures [kPa].

    Attributes:
        blur_sigma: Gaussian blur [taxels] (sheet and cross-talk), before the errors.
        gain_sigma: fixed per-taxel gain error (one draw per mat), relative.
        read_sigma: per-read multiplicative noise, relative.
        noise_kpa: per-read additive noise [kPa].
        dead_band_kpa: readings below this are 0 [kPa].
        saturation_kpa: readings are clipped here [kPa].
    """

    blur_sigma: float = 0.35
    gain_sigma: float = 0.05
    read_sigma: float = 0.02
    noise_kpa: float = 0.05
    dead_band_kpa: float = 1.0 * KPA_PER_MMHG
    saturation_kpa: float = 200.0 * KPA_PER_MMHG

    @classmethod
    def ideal(cls) -> SensorModel:
        """No blur, noise, dead band or saturation: the mattress's pressure itself."""
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, math.inf)


# ---------------------------------------------------------------------------
# the load image


class _Grid:
    """The spring points: the mat's taxels supersampled and extended over the mattress
    (load off the mat still carries the body), in the bed frame."""

    def __init__(self, g: MatGeometry, bed: BedSpec, ss: int) -> None:
        self.g, self.ss = g, ss
        p = g.pitch
        mattress_top = bed.head_rest_hinge_x - bed.head_rest_length
        mattress_end = bed.leg_rest_hinge_x + bed.leg_rest_upper_length + bed.leg_rest_lower_length
        self.pre = max(int(math.ceil((g.top_x - mattress_top) / p - 1e-9)), 0)
        post = max(int(math.ceil((mattress_end - g.top_x) / p - 1e-9)) - g.rows, 0)
        side = max(int(math.ceil((bed.mattress_width / 2 - g.width / 2) / p - 1e-9)), 0)
        self.side = side
        self.nr, self.nc = (self.pre + g.rows + post) * ss, (2 * side + g.cols) * ss
        self.du = p / ss
        self.u0 = -self.pre * p + 0.5 * self.du  # u of point row 0
        self.v0 = -(side + g.cols / 2) * p + 0.5 * self.du
        u = self.u0 + self.du * np.arange(self.nr)
        v = self.v0 + self.du * np.arange(self.nc)
        self.u, self.v = u, v
        uu, vv = np.meshgrid(u, v, indexing="ij")
        self.pos = g.uv_to_bed(uu, vv).reshape(-1, 3)
        incl = (uu < g.hinge_u).reshape(-1)
        c, s = math.cos(g.head_rest), math.sin(g.head_rest)
        self.normal = np.where(incl[:, None], [s, 0.0, c], [0.0, 0.0, 1.0])
        self.cos = np.where(incl, c, 1.0)
        self.cos = np.maximum(self.cos, 1e-3)
        self.area = self.du**2

    def window(self, u_lo: FloatArray, u_hi: FloatArray, v_lo: FloatArray,
               v_hi: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Flat point indices inside each rectangle, and the rectangle each belongs to."""
        i0 = np.clip(np.floor((u_lo - self.u0) / self.du), 0, self.nr).astype(int)
        i1 = np.clip(np.ceil((u_hi - self.u0) / self.du) + 1, 0, self.nr).astype(int)
        j0 = np.clip(np.floor((v_lo - self.v0) / self.du), 0, self.nc).astype(int)
        j1 = np.clip(np.ceil((v_hi - self.v0) / self.du) + 1, 0, self.nc).astype(int)
        idx, owner = [], []
        for k in range(len(i0)):
            if i1[k] <= i0[k] or j1[k] <= j0[k]:
                continue
            flat = np.add.outer(np.arange(i0[k], i1[k]) * self.nc,
                                np.arange(j0[k], j1[k])).ravel()
            idx.append(flat)
            owner.append(np.full(flat.size, k))
        if not idx:
            return np.zeros(0, int), np.zeros(0, int)
        return np.concatenate(idx), np.concatenate(owner)

    def to_taxels(self, point_pressure: FloatArray) -> FloatArray:
        """Average the supersampled grid ``(nr * nc,)`` over each taxel: ``(R, C)``."""
        ss = self.ss
        grid = point_pressure.reshape(self.nr // ss, ss, self.nc // ss, ss).mean(axis=(1, 3))
        return grid


def _ray_capsule(o: FloatArray, n: FloatArray, a: FloatArray, b: FloatArray,
                 r: FloatArray) -> FloatArray:
    """Where the lines ``o + t n`` (unit ``n``) enter the capsules ``(a, b, r)``: ``t``
    ``(N,)``, ``inf`` for a miss. The capsule is the union of a cylinder and two balls,
    so the line enters it at the first of their entry points."""
    ba = b - a
    oa = o - a
    baba = np.einsum("ij,ij->i", ba, ba)
    bard = np.einsum("ij,ij->i", ba, n)
    baoa = np.einsum("ij,ij->i", ba, oa)
    rdoa = np.einsum("ij,ij->i", n, oa)
    oaoa = np.einsum("ij,ij->i", oa, oa)
    A = baba - bard * bard
    B = baba * rdoa - baoa * bard
    C = baba * oaoa - baoa * baoa - r * r * baba
    H = B * B - A * C
    ok = (H >= 0) & (A > 1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(ok, (-B - np.sqrt(np.where(ok, H, 0.0))) / np.where(ok, A, 1.0), np.inf)
        y = baoa + t * bard
        t = np.where(ok & (y > 0) & (y < baba), t, np.inf)
    for oc in (oa, o - b):  # the two balls
        bb = np.einsum("ij,ij->i", n, oc)
        cc = np.einsum("ij,ij->i", oc, oc) - r * r
        h = bb * bb - cc
        ts = np.where(h >= 0, -bb - np.sqrt(np.maximum(h, 0.0)), np.inf)
        t = np.minimum(t, ts)
    return t


def _ray_box(o: FloatArray, n: FloatArray, c: FloatArray, R: FloatArray,
             half: FloatArray) -> FloatArray:
    """Where the lines ``o + t n`` enter the boxes (centre ``c``, axes ``R`` columns,
    half sizes ``half``): ``t`` ``(N,)``, ``inf`` for a miss (slab method)."""
    ol = np.einsum("nji,nj->ni", R, o - c)
    dl = np.einsum("nji,nj->ni", R, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(np.abs(dl) > 1e-12, 1.0 / dl, np.inf)
        t1 = (-half - ol) * inv
        t2 = (half - ol) * inv
    parallel = np.abs(dl) <= 1e-12
    inside = np.abs(ol) <= half
    lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    tn, tf = lo.max(axis=1), hi.min(axis=1)
    return np.where(tn <= tf, tn, np.inf)


@dataclass(frozen=True, eq=False)
class LoadResult:
    """The mattress's pressure under a posed body, before the sensor.

    Attributes:
        grid_kpa: pressure over the whole mattress grid (taxel resolution, the mat's
            taxels plus the unsensed border) ``(R, C)`` [kPa].
        taxels_kpa: the mat's part of it ``(rows, cols)`` [kPa].
        support_n: vertical support of every segment [N] (equals its effective
            weight when the solve converged) ``(n_segments,)``.
        in_contact: which segments touch the mattress ``(n_segments,)``.
        effective_mass: each segment's own mass plus the mass handed to it [kg].
        target: where each segment's pressure is to be centred: the centre of mass it
            carries, projected onto the mat along the surface normal, ``(u, v)`` [m]
            ``(n_segments, 2)``.
        cop: where it is centred after the solve, ``(u, v)`` [m] ``(n_segments, 2)``.
    """

    grid_kpa: FloatArray
    taxels_kpa: FloatArray
    support_n: FloatArray
    in_contact: NDArray[np.bool_]
    effective_mass: FloatArray
    target: FloatArray
    cop: FloatArray


def _hand_over(body: PosedBody, contact: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """Effective mass of each segment and the centre of mass it carries: segments not in
    contact hand their weight to the nearest segments in contact through the body tree
    (split by those segments' masses)."""
    mass = np.where(contact, body.mass, 0.0)
    moment = body.com * mass[:, None]
    for i in np.flatnonzero(~contact):
        seen, frontier = {i}, [i]
        recipients: list[int] = []
        while frontier and not recipients:
            nxt = []
            for f in frontier:
                for j in body.neighbours[f]:
                    if j not in seen:
                        seen.add(j)
                        nxt.append(j)
            recipients = [j for j in nxt if contact[j]]
            frontier = nxt
        if not recipients:
            continue
        share = body.mass[recipients] / body.mass[recipients].sum() * body.mass[i]
        mass[recipients] += share
        moment[recipients] += share[:, None] * body.com[i]
    with np.errstate(invalid="ignore"):
        target = np.where(mass[:, None] > 0, moment / np.maximum(mass, 1e-300)[:, None], 0.0)
    return mass, target


def load_image(body: PosedBody, geometry: MatGeometry, mattress: Mattress = Mattress(),
               bed: BedSpec = DEFAULT_BED) -> LoadResult:
    """The mattress's pressure under ``body`` (see the module docstring).

    Each segment in contact settles as a rigid body on the springs: unknowns its
    sink ``d`` and tilts ``(ax, ay)``; penetration ``d + ax du + ay dv - h`` at each
    point (``h``: the segment's lowest surface above the point along the normal,
    ``du, dv``: the point's offset on the mat from the centre of mass the segment
    carries, projected along the normal). On the head rest a point's spring
    carries ``1 / cos(a)`` of its normal force as weight (friction the rest). The
    springs' energy less the work of its weight is convex in ``(d, ax, ay)``; its
    minimum balances the weight and both moments (Newton's method, after a
    one-dimensional solve for the sink alone).
    """
    grid = _grid(geometry, bed, mattress.supersample)
    resting = np.array([n.rsplit("_", 1)[0] in RESTING_SEGMENTS for n in body.names])
    gap = np.where(resting, mattress.resting_gap_m, mattress.contact_gap_m)
    contact = body.lowest_heights(geometry) <= gap
    eff_mass, carried = _hand_over(body, contact)
    tu, tv, _ = geometry.bed_to_uv(carried)
    target = np.stack([tu, tv], axis=1)
    active = np.flatnonzero(contact & (eff_mass > 0))
    nseg = len(body.mass)
    ncap = body.n_capsules
    # footprint windows in mat coordinates: where the normals of the flat section and
    # of the head rest can meet the segment
    pts = _segment_points(body)  # (nseg, 8, 3)
    ext = np.concatenate([body.radius, np.zeros(len(body.box_half))])
    g = geometry
    c, s = math.cos(g.head_rest), math.sin(g.head_rest)
    rel_x, rel_z = pts[..., 0] - g.hinge_x, pts[..., 2] - g.surface_z
    u_flat = g.hinge_u + rel_x
    u_incl = g.hinge_u + rel_x * c - rel_z * s
    lo_f, hi_f = u_flat.min(axis=1) - ext, u_flat.max(axis=1) + ext
    lo_i, hi_i = u_incl.min(axis=1) - ext, u_incl.max(axis=1) + ext
    flat_ok = hi_f >= g.hinge_u
    incl_ok = (lo_i < g.hinge_u) & (g.head_rest > 0)
    u_lo = np.minimum(np.where(flat_ok, np.maximum(lo_f, g.hinge_u), np.inf),
                      np.where(incl_ok, lo_i, np.inf))
    u_hi = np.maximum(np.where(flat_ok, hi_f, -np.inf),
                      np.where(incl_ok, np.minimum(hi_i, g.hinge_u), -np.inf))
    if g.head_rest == 0:
        u_lo, u_hi = lo_f, hi_f
    yv = pts[..., 1] - g.center_y
    v_lo, v_hi = yv.min(axis=1) - ext, yv.max(axis=1) + ext
    idx, owner = grid.window(u_lo[active], u_hi[active], v_lo[active], v_hi[active])
    seg = active[owner]
    o = grid.pos[idx]
    nrm = grid.normal[idx]
    h = np.full(idx.size, np.inf)
    is_cap = seg < ncap
    if is_cap.any():
        sc = seg[is_cap]
        h[is_cap] = _ray_capsule(o[is_cap], nrm[is_cap], body.a[sc], body.b[sc], body.radius[sc])
    if (~is_cap).any():
        sb = seg[~is_cap] - ncap
        h[~is_cap] = _ray_box(o[~is_cap], nrm[~is_cap], body.box_center[sb], body.box_R[sb],
                              body.box_half[sb])
    hit = np.isfinite(h)
    idx, seg, h = idx[hit], seg[hit], h[hit]
    w = mattress.stiffness * grid.area / grid.cos[idx]  # weight carried per metre [N/m]
    weight = eff_mass * GRAVITY
    pu, pv = grid.u[idx // grid.nc], grid.v[idx % grid.nc]
    dx = pu - target[seg, 0]
    dy = pv - target[seg, 1]
    d, ax, ay = _settle(seg, h, w, dx, dy, weight, nseg)
    pen = np.maximum(d[seg] + ax[seg] * dx + ay[seg] * dy - h, 0.0)
    f_normal = mattress.stiffness * grid.area * pen  # [N] along the normal
    support = np.bincount(seg, weights=w * pen, minlength=nseg)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.stack([np.bincount(seg, weights=w * pen * q, minlength=nseg)
                        for q in (pu, pv)], axis=1) / support[:, None]
    point_p = np.bincount(idx, weights=f_normal, minlength=grid.nr * grid.nc) / grid.area
    full = grid.to_taxels(point_p) * 1e-3  # [kPa]
    taxels = full[grid.pre:grid.pre + g.rows, grid.side:grid.side + g.cols]
    return LoadResult(full, taxels, support, contact, eff_mass, target, cop)


def _segment_points(body: PosedBody) -> FloatArray:
    """Points spanning each segment ``(nseg, 8, 3)``: capsule axis ends (the radius
    extends beyond them), box corners."""
    signs = np.array(np.meshgrid(*([[-1.0, 1.0]] * 3), indexing="ij")).reshape(3, -1).T
    corners = body.box_center[:, None, :] + np.einsum(
        "mij,mkj->mki", body.box_R, signs * body.box_half[:, None, :])
    caps = np.concatenate([np.repeat(body.a[:, None], 4, axis=1),
                           np.repeat(body.b[:, None], 4, axis=1)], axis=1)
    return np.concatenate([caps, corners])


def _settle(seg: NDArray[np.int64], h: FloatArray, w: FloatArray, dx: FloatArray,
            dy: FloatArray, weight: FloatArray, nseg: int, iterations: int = 12
            ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Sink ``d`` and tilts ``(ax, ay)`` of every segment (see :func:`load_image`);
    ``seg`` is sorted (each segment's points are contiguous)."""
    d = np.zeros(nseg)
    ax = np.zeros(nseg)
    ay = np.zeros(nseg)
    n = seg.size
    if n == 0:
        return d, ax, ay
    present = np.unique(seg)  # segments with points, and where their points start
    start = np.searchsorted(seg, present)
    # 1. sink alone, exactly: F(d) = sum w (d - h)+ is piecewise linear and increasing;
    # with each segment's points sorted by h, F at the k-th breakpoint is
    # h_k W_k - WH_k (sums over the points below it), so the root lies after the
    # last breakpoint where F <= weight
    order = np.lexsort((h, seg))
    hs, ws = h[order], w[order]
    cw = np.cumsum(ws)
    cwh = np.cumsum(ws * hs)
    base_w = np.repeat(np.where(start > 0, cw[start - 1], 0.0), np.diff(np.append(start, n)))
    base_wh = np.repeat(np.where(start > 0, cwh[start - 1], 0.0), np.diff(np.append(start, n)))
    F_k = hs * (cw - ws - base_w) - (cwh - ws * hs - base_wh)
    wt = weight[present]
    count = np.add.reduceat((F_k <= np.repeat(wt, np.diff(np.append(start, n)))).astype(int),
                            start)
    last = start + count - 1
    d[present] = (wt + cwh[last] - np.where(start > 0, cwh[start - 1], 0.0)) / np.maximum(
        cw[last] - np.where(start > 0, cw[start - 1], 0.0), 1e-300)
    # 2. sink and tilts together: semismooth Newton on the convex energy, from the
    # level solution (the tilts are small); per-segment sums by one reduceat
    scale = np.maximum(wt, 1e-9)
    dxx, dxy, dyy = dx * dx, dx * dy, dy * dy
    terms = np.empty((9, n))
    for _ in range(iterations):
        pen = d[seg] + ax[seg] * dx + ay[seg] * dy - h
        wa = w * (pen > 0)
        wp = wa * pen
        terms[0], terms[1], terms[2] = wp, wp * dx, wp * dy
        terms[3], terms[4], terms[5] = wa, wa * dx, wa * dy
        terms[6], terms[7], terms[8] = wa * dxx, wa * dxy, wa * dyy
        sums = np.add.reduceat(terms, start, axis=1)
        g = sums[:3].T.copy()
        g[:, 0] -= wt
        s0 = sums[3]
        ok = s0 > 0
        if not ok.any() or np.all(np.abs(g[ok]) <= 1e-5 * scale[ok, None]):
            break
        Hm = sums[[3, 4, 5, 4, 6, 7, 5, 7, 8]].T.reshape(-1, 3, 3)
        # a weak spring on the tilts keeps a footprint that is one line of points
        # (no lever across it) solvable
        Hm[:, 1, 1] += 1e-10 * s0
        Hm[:, 2, 2] += 1e-10 * s0
        step = np.zeros((len(present), 3))
        step[ok] = np.linalg.solve(Hm[ok], g[ok][..., None])[..., 0]
        d[present] -= step[:, 0]
        ax[present] -= step[:, 1]
        ay[present] -= step[:, 2]
    return d, ax, ay


_GRIDS: dict[tuple[MatGeometry, BedSpec, int], _Grid] = {}


def _grid(g: MatGeometry, bed: BedSpec, ss: int) -> _Grid:
    key = (g, bed, ss)
    if key not in _GRIDS:
        if len(_GRIDS) > 32:
            _GRIDS.clear()
        _GRIDS[key] = _Grid(g, bed, ss)
    return _GRIDS[key]


def sense(pressure_kpa: FloatArray, sensor: SensorModel, rng: np.random.Generator | None,
          gain: FloatArray | None = None) -> FloatArray:
    """The mat's reading of a pressure image ``(R, C)`` [kPa]: blur, gain error, noise,
    dead band, saturation. ``rng`` None reads without random noise."""
    p = pressure_kpa
    if sensor.blur_sigma > 0:
        p = gaussian_filter1d(p, sensor.blur_sigma, axis=0, mode="constant", truncate=2.0)
        p = gaussian_filter1d(p, sensor.blur_sigma, axis=1, mode="constant", truncate=2.0)
    if gain is not None:
        p = p * gain
    if rng is not None:
        if sensor.read_sigma > 0:
            p = p * (1.0 + rng.normal(0.0, sensor.read_sigma, p.shape))
        if sensor.noise_kpa > 0:
            p = p + rng.normal(0.0, sensor.noise_kpa, p.shape)
    p = np.where(p < sensor.dead_band_kpa, 0.0, p)
    return np.minimum(np.maximum(p, 0.0), sensor.saturation_kpa)


# ---------------------------------------------------------------------------
# the simulated mat


@dataclass(frozen=True, eq=False)
class ImageTruth:
    """What the simulation knows about one image.

    Attributes:
        pose: the person's pose.
        head: head centre (the ``head`` frame's origin) in the bed frame ``(3,)`` [m].
        head_uv: its projection onto the mat along the surface normal, ``(u, v)`` [m].
        center_of_mass: the body's centre of mass, bed frame ``(3,)`` [m].
        body: the posed segments.
    """

    pose: BedPose
    head: FloatArray
    head_uv: tuple[float, float]
    center_of_mass: FloatArray
    body: PosedBody


@dataclass(frozen=True, eq=False)
class MatReading:
    """One frame, its truth (None on an empty bed) and the mattress's load under it."""

    image: PressureImage
    truth: ImageTruth | None
    load: LoadResult | None = field(default=None, repr=False)


class SimulatedPressureMat:
    """The pressure mat on a simulated Autobed with a person (or nobody) on it.

    Frames come at :attr:`rate_hz`; ``read(t)`` returns frame ``floor(t * rate_hz)``.
    Frame ``k``'s pose (``variation.image_pose`` of the base pose) and its noise are
    drawn from a generator seeded by ``(seed, k)``: any frame is reproducible, in
    any order. The per-taxel gain errors are drawn once, from ``seed``.

    Args:
        person: the person lying on the bed, or None for an empty bed.
        bed: the bed's geometry; ``height`` [m] and ``head_rest`` [rad] its state.
        pose: the base pose (where the person lies; see :class:`BedPose`).
        variation: the between-image changes (``image_pose``); :data:`STILL` for none.
        mattress, sensor: the physical model and the sensor's errors.
        seed: seeds the gain errors and every frame.
        top_x: bed-frame x of the mat's top edge [m] (default: the mattress's head end).
    """

    rate_hz: float = RATE_HZ

    def __init__(
        self,
        person: human.PersonProfile | None,
        *,
        bed: BedSpec = DEFAULT_BED,
        height: float = 0.0,
        head_rest: float = 0.0,
        pose: BedPose = BedPose(),
        variation: PoseVariation = PoseVariation(),
        mattress: Mattress = Mattress(),
        sensor: SensorModel = SensorModel(),
        seed: int = 0,
        top_x: float | None = None,
    ) -> None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InvalidInputError("seed", seed, "an integer >= 0")
        self.bed, self.mattress, self.sensor = bed, mattress, sensor
        self.person = person
        self.body_model = None if person is None else PersonOnBed(person, bed)
        self.pose = pose
        self.variation = variation
        self.seed = int(seed)
        self._top_x = top_x
        rng = np.random.default_rng([self.seed, 0x6A17])
        self.gain = np.maximum(1.0 + rng.normal(0.0, sensor.gain_sigma, (ROWS, COLS)), 0.0)
        self._cache: tuple[int, MatReading] | None = None
        self.set_bed(height, head_rest)

    @classmethod
    def from_scene(cls, scene, **kwargs) -> SimulatedPressureMat:
        """A mat on ``scene``'s bed (its spec, height and head rest) under its person
        (profile and ``person/offset_x``, ``offset_y``, ``neck_rotation``)."""
        room = scene.room
        obj = room.object(room.support_object)
        if not isinstance(obj.spec, BedSpec):
            raise InvalidInputError("room", room.name, "a room whose person lies on a bed")
        vals = scene.values
        kwargs.setdefault("pose", BedPose(
            offset_x=vals.get("person/offset_x", 0.0), offset_y=vals.get("person/offset_y", 0.0),
            neck_rotation=vals.get("person/neck_rotation", 0.0)))  # fmt: skip
        return cls(scene.person, bed=obj.spec, height=vals.get("bed/height", 0.0),
                   head_rest=vals.get("bed/head_rest", 0.0), **kwargs)

    def set_bed(self, height: float, head_rest: float) -> None:
        """Move the bed [m, rad]; later frames see it."""
        kw = {} if self._top_x is None else {"top_x": self._top_x}
        self.geometry = MatGeometry.on_bed(self.bed, height, head_rest, **kw)
        self.height, self.head_rest = float(height), float(head_rest)
        self._cache = None

    def set_pose(self, pose: BedPose | None) -> None:
        """Move the person (the base pose), or take them off the bed (None, when built
        with a person); later frames see it."""
        self.pose = pose
        self._cache = None

    def frame(self, t: float) -> int:
        """The frame index at time ``t`` [s]."""
        if not (math.isfinite(t) and t >= 0.0):
            raise InvalidInputError("t", t, "a time >= 0 [s]")
        return int(math.floor(t * self.rate_hz + 1e-9))

    def reading(self, t: float) -> MatReading:
        """The frame at ``t`` [s] with its truth."""
        k = self.frame(t)
        if self._cache is not None and self._cache[0] == k:
            return self._cache[1]
        rng = np.random.default_rng([self.seed, k])
        g = self.geometry
        if self.body_model is None or self.pose is None:
            pressure = np.zeros((g.rows, g.cols))
            truth, load = None, None
        else:
            pose = self.variation.image_pose(rng, self.pose)
            body = self.body_model.pose(pose, self.height, self.head_rest)
            load = load_image(body, g, self.mattress, self.bed)
            pressure = load.taxels_kpa
            truth = _truth(body, g)
        taxels = sense(pressure, self.sensor, rng, self.gain)
        out = MatReading(PressureImage.of(taxels, k / self.rate_hz, g), truth, load)
        self._cache = (k, out)
        return out

    def read(self, t: float) -> PressureImage:
        """The frame at ``t`` [s]."""
        return self.reading(t).image

    def readings(self, n: int, start: int = 0) -> list[MatReading]:
        """Frames ``start .. start + n - 1`` with their truth."""
        return [self.reading((start + k) / self.rate_hz) for k in range(n)]


def _truth(body: PosedBody, g: MatGeometry) -> ImageTruth:
    hu, hv, _ = g.bed_to_uv(body.head)
    return ImageTruth(body.pose, body.head, (float(hu), float(hv)), body.center_of_mass, body)


class SimPressureMat:
    """The mat as a device of the simulated bedside (:class:`taskcentric.bedside.devices.
    PressureMat` over a :class:`~taskcentric.bedside.sim.world.SimWorld`).

    ``read()`` returns the frame at the world's current time, with the bed where the
    world's bed is and the person where the world's truth puts them (offsets and
    neck rotation; ``present`` False empties the bed); ``None`` while the
    ``mat_unplugged`` fault is active. The person's yaw is not applied: the scene
    does not turn a person lying on a bed, and the mat shows the scene's person.

    Args:
        world: the simulated bedside.
        threshold_kg: the occupancy threshold [kg].
        **kwargs: passed to :class:`SimulatedPressureMat` (``variation``, ``sensor``,
            ``mattress``); the seed is the world's.
    """

    rate_hz: float = RATE_HZ

    def __init__(self, world, *, threshold_kg: float = OCCUPANCY_THRESHOLD_KG, **kwargs) -> None:
        scene = world.scene
        room = scene.room
        obj = room.object(room.support_object)
        if not isinstance(obj.spec, BedSpec):
            raise InvalidInputError("room", room.name, "a room whose person lies on a bed")
        self.world = world
        self.threshold_kg = threshold_kg
        self._bed_prefix = obj.prefix
        kwargs.setdefault("variation", PoseVariation())
        self.sim = SimulatedPressureMat(scene.person, bed=obj.spec, seed=world.seed, **kwargs)
        self._state: tuple | None = None

    def _follow(self) -> None:
        w, t = self.world, self.world.truth
        state = (w.get(f"{self._bed_prefix}height"), w.get(f"{self._bed_prefix}head_rest"),
                 t.offset_x, t.offset_y, t.neck_rotation, t.present)
        if state == self._state:
            return
        height, head_rest, ox, oy, neck, present = state
        lo, hi = self.sim.bed.joint_ranges()["head_rest"]
        self.sim.set_bed(min(max(height, self.sim.bed.height_range[0]),
                             self.sim.bed.height_range[1]), min(max(head_rest, lo), hi))
        self.sim.set_pose(BedPose(offset_x=ox, offset_y=oy, neck_rotation=neck)
                          if present else None)
        self._state = state

    def reading(self) -> MatReading | None:
        """The current frame with its truth, or None when unplugged."""
        if self.world.fault_active("mat_unplugged"):
            return None
        self._follow()
        return self.sim.reading(self.world.time)

    def read(self) -> PressureImage | None:
        """The latest image, or None while the mat is unplugged."""
        r = self.reading()
        return None if r is None else r.image

    def occupied(self) -> bool | None:
        """Whether the summed load exceeds the threshold; None while unplugged."""
        img = self.read()
        return None if img is None else is_occupied(img, self.threshold_kg)


def reading_of(person: human.PersonProfile, pose: BedPose = BedPose(), *,
               bed: BedSpec = DEFAULT_BED, height: float = 0.0, head_rest: float = 0.0,
               mattress: Mattress = Mattress(), sensor: SensorModel | None = None,
               rng: np.random.Generator | None = None,
               model: PersonOnBed | None = None) -> MatReading:
    """One frame of ``person`` in ``pose`` at time 0: noiseless with ``sensor`` None
    (:meth:`SensorModel.ideal`), else read through ``sensor`` with ``rng``'s noise.
    ``model`` reuses a built :class:`PersonOnBed` of the person."""
    model = PersonOnBed(person, bed) if model is None else model
    g = MatGeometry.on_bed(bed, height, head_rest)
    body = model.pose(pose, height, head_rest)
    load = load_image(body, g, mattress, bed)
    sensor = SensorModel.ideal() if sensor is None else sensor
    taxels = sense(load.taxels_kpa, sensor, rng)
    return MatReading(PressureImage.of(taxels, 0.0, g), _truth(body, g), load)


__all__: Sequence[str] = (
    "COLS", "GRAVITY", "KPA_PER_MMHG", "OCCUPANCY_THRESHOLD_KG", "PITCH_M", "RATE_HZ", "ROWS",
    "STILL", "BedPose", "ImageTruth", "LoadResult", "MatGeometry", "MatReading", "Mattress",
    "PersonOnBed", "PosedBody", "PoseVariation", "PressureImage", "SensorModel",
    "SimPressureMat", "SimulatedPressureMat", "center_of_pressure", "geometry_of",
    "is_occupied", "load_image", "reading_of", "sense",
)  # fmt: skip
