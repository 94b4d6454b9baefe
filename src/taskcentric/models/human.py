"""The person: body dimensions, person files, a capsule MuJoCo model and postures.

The person is a tree of capsules (feet are boxes) built into a caller's
``mujoco.MjSpec`` by :func:`add_person`. At ``qpos = 0`` the body stands in the
anatomical reference posture in its own frame: ``x`` forward (anterior), ``y``
to the person's left, ``z`` up; the root body (the pelvis) has its origin at
the midpoint between the hip joint centres. Six root joints (three slides along
world axes, then yaw about ``z``, pitch about ``y``, roll about ``x``) place the
body; the posture functions (:func:`posture_supine_on_bed`,
:func:`posture_seated_in_wheelchair`) return joint values that make it lie on a
bed or sit in a wheelchair, following the furniture's current geometry.

Named frames (MuJoCo sites, listed in :data:`FRAMES`) follow the axis
conventions of the original OpenRAVE human model (Kapusta 2018 code,
``autobed_simulation_normal.URDF``), so task goal poses written in those
frames copy over unchanged:

* head-like frames (head, mouth, forehead, eyes, chest, feet) have, in the
  standing reference posture, ``x`` forward, ``y`` left, ``z`` up; lying
  supine on a flat bed that is ``x`` = world ``+z`` (out of the face),
  ``y`` = world ``+y``, ``z`` = world ``-x`` (toward the head end);
* limb frames (upper arm, forearm, hand, thigh, shin) have ``x`` along the
  segment toward its distal end, ``y`` anterior and ``z = x cross y``; the
  right-side frames are *not* mirrored;
* knee frames have ``x`` from the knee toward the hip, ``y`` anterior and
  ``z = x cross y`` (world ``+y`` when supine).

Dimensions default to a 50th-percentile adult (ANSUR II medians, Assistive Gym
and the original models as cross-checks; see the field notes of
:class:`BodyDimensions`). Units are SI: metres, kilograms, radians (names
ending in ``_deg`` are degrees).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import mujoco
import numpy as np
import yaml
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from taskcentric.errors import InvalidInputError, ModelFileError, UnknownNameError

Sex = Literal["male", "female"]
SEXES: tuple[str, ...] = ("male", "female")
SIDES: tuple[str, ...] = ("left", "right")

# --------------------------------------------------------------------------
# 1. Body dimensions
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class BodyDimensions:
    """Joint-centre segment lengths, capsule radii [m] and mass [kg] of a person.

    Lengths are between joint centres, measured in the standing reference
    posture. Defaults are the 50th-percentile adult male (stature 1.755 m):

    * trunk: hip-joint line to shoulder-joint line 0.457 m (original model
      shoulder-to-hip distance; ANSUR trochanterion 0.899 / acromial height
      1.439 m give ~0.49 between the surface landmarks);
    * ``lumbar_height`` 0.294 m puts the single trunk-flexion joint at the
      thoracolumbar junction, which is where a 1.755 m person lying with hips
      at the original model's place bends over the head-rest hinge;
    * upper arm 0.282 (original 0.2817, Assistive Gym 0.279), forearm 0.260
      (AG 0.257, ANSUR radiale-stylion 0.267), hand 0.19 (ANSUR 0.193),
      thigh 0.427 (original, AG 0.424), shin 0.415 (ANSUR 0.418, AG 0.403), foot
      0.271, ankle height 0.073 (ANSUR);
    * shoulder joints 0.177 m and hip joints 0.087 m from the midline (original
      0.1753 / 0.0864, AG 0.179 / 0.089);
    * limb radii = 0.8 x ANSUR circumference / 2 pi (circumferences are taken at
      the largest girth; the capsule stands for the mean girth): upper arm 0.045,
      forearm 0.040, thigh 0.080, shin 0.050; head 0.085 (head breadth 0.154,
      length 0.200); trunk radii from chest / waist depth, breadths from ANSUR;
    * ``back_depth`` 0.05 m: the back surface lies this far behind the
      hip/shoulder joint line (the original model's joints sit 0.05 m above the
      mattress when supine); ``leg_back_depth`` is the same for the knee
      and ankle (0.05 m; the original knee sits 0.034 m above the mattress,
      but a smaller value needs a hyperextended knee to keep the shin flat);
    * mass 78.4 kg (the Assistive Gym 50th-percentile male; the ANSUR II Army
      median is 84.6 kg).
    """

    stature: float = 1.755
    mass: float = 78.4
    # lengths [m]
    trunk_length: float = 0.457
    lumbar_height: float = 0.294
    neck_base_height: float = 0.090
    neck_length: float = 0.157
    head_height: float = 0.230
    shoulder_half_width: float = 0.177
    hip_half_width: float = 0.087
    hip_to_seat: float = 0.090
    upper_arm_length: float = 0.282
    forearm_length: float = 0.260
    hand_length: float = 0.190
    thigh_length: float = 0.427
    shin_length: float = 0.415
    foot_length: float = 0.271
    foot_breadth: float = 0.102
    ankle_height: float = 0.073
    head_radius: float = 0.085
    # girths [m]
    back_depth: float = 0.050
    leg_back_depth: float = 0.050
    neck_radius: float = 0.050
    pelvis_radius: float = 0.120
    pelvis_breadth: float = 0.344
    abdomen_radius: float = 0.117
    abdomen_breadth: float = 0.325
    chest_radius: float = 0.125
    chest_breadth: float = 0.289
    shoulder_radius: float = 0.060
    upper_arm_radius: float = 0.045
    forearm_radius: float = 0.040
    hand_radius: float = 0.028
    thigh_radius: float = 0.080
    shin_radius: float = 0.050


# What each field is (for error messages and docs); lengths scale with stature,
# girths with sqrt(mass / stature) (see scaled_body).
LENGTH_FIELDS: tuple[str, ...] = (
    "trunk_length", "lumbar_height", "neck_base_height", "neck_length", "head_height",
    "shoulder_half_width", "hip_half_width", "hip_to_seat", "upper_arm_length",
    "forearm_length", "hand_length", "thigh_length", "shin_length", "foot_length",
    "foot_breadth", "ankle_height", "head_radius",
)  # fmt: skip
GIRTH_FIELDS: tuple[str, ...] = (
    "back_depth", "leg_back_depth", "neck_radius", "pelvis_radius", "pelvis_breadth",
    "abdomen_radius", "abdomen_breadth", "chest_radius", "chest_breadth", "shoulder_radius",
    "upper_arm_radius", "forearm_radius", "hand_radius", "thigh_radius", "shin_radius",
)  # fmt: skip
SEGMENT_FIELDS: tuple[str, ...] = ("stature", "mass") + LENGTH_FIELDS + GIRTH_FIELDS

# Plausible bounds for one value (a check against typos and unit mistakes, not
# anthropometry): (low, high), exclusive of low.
_BOUNDS: dict[str, tuple[float, float]] = {
    "stature": (0.5, 2.6),
    "mass": (10.0, 400.0),
    **{name: (0.0, 1.5) for name in LENGTH_FIELDS},
    **{name: (0.0, 0.6) for name in GIRTH_FIELDS},
}

_MALE_50TH = BodyDimensions()


def _female_50th() -> BodyDimensions:
    # ANSUR II female medians (stature 1.626 m) with Assistive Gym female values
    # where ANSUR has no joint-centre measure; mass is the AG female 62.5 kg.
    scaled = _scale(_MALE_50TH, 1.626, 62.5)
    return dataclasses.replace(
        scaled,
        shoulder_half_width=0.159,  # AG female
        upper_arm_length=0.264,  # AG female
        forearm_length=0.234,  # AG female
        hand_length=0.180,  # ANSUR hand length
        foot_length=0.246,  # ANSUR
        pelvis_breadth=0.353,  # ANSUR hip breadth
        chest_radius=0.1225,  # ANSUR chest depth / 2
        head_radius=0.081,  # head breadth 0.147 / 0.154 of the male value
    )


def _scale(ref: BodyDimensions, stature_m: float, mass_kg: float) -> BodyDimensions:
    k = stature_m / ref.stature
    # volume ~ length * radius^2 ~ mass, hence radius ~ sqrt(mass / length)
    g = math.sqrt((mass_kg / ref.mass) / k)
    values: dict[str, float] = {"stature": stature_m, "mass": mass_kg}
    values.update({n: getattr(ref, n) * k for n in LENGTH_FIELDS})
    values.update({n: getattr(ref, n) * g for n in GIRTH_FIELDS})
    return BodyDimensions(**values)


_REFERENCE: dict[str, BodyDimensions] = {"male": _MALE_50TH, "female": _female_50th()}


def _check_sex(sex: str, source: str | None = None) -> str:
    if sex not in SEXES:
        raise InvalidInputError("sex", sex, source=source, choices=SEXES)
    return sex


def default_body(sex: Sex = "male") -> BodyDimensions:
    """The 50th-percentile adult body of ``sex`` ("male" or "female")."""
    return _REFERENCE[_check_sex(sex)]


def scaled_body(
    stature_m: float, mass_kg: float | None = None, sex: Sex = "male"
) -> BodyDimensions:
    """A body scaled from the 50th-percentile reference of ``sex``.

    Every length scales by ``k = stature_m / reference stature``. Girths
    (radii, breadths, back depth) scale by ``sqrt((mass / reference mass) / k)``,
    which keeps segment volume proportional to mass. Without ``mass_kg`` the
    body keeps the reference body-mass index: ``mass = reference mass * k**2``
    (so girths grow as ``sqrt(k)``).

    Args:
        stature_m: standing height [m].
        mass_kg: body mass [kg], or None for the reference BMI.
        sex: "male" or "female", choosing the reference body.
    """
    ref = _REFERENCE[_check_sex(sex)]
    _check_value("stature", stature_m)
    k = float(stature_m) / ref.stature
    mass = ref.mass * k**2 if mass_kg is None else float(mass_kg)
    _check_value("mass", mass)
    return _scale(ref, float(stature_m), mass)


def _check_value(
    name: str, value: object, source: str | None = None, label: str | None = None
) -> float:
    lo, hi = _BOUNDS[name]
    label = label or name
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(label, value, "a number", source=source)
    v = float(value)
    if not (math.isfinite(v) and lo < v <= hi):
        unit = "kg" if name == "mass" else "m"
        raise InvalidInputError(label, value, f"a value in ({lo:g}, {hi:g}] {unit}", source=source)
    return v


def body_with_overrides(body: BodyDimensions, **segment_values: float) -> BodyDimensions:
    """``body`` with some fields replaced, e.g. ``upper_arm_length=0.30``.

    Raises:
        UnknownNameError: a name that is not a field (the message lists them).
        InvalidInputError: a non-positive, non-finite or absurd value, or a
            lumbar joint not below the shoulders.
    """
    return _override(body, segment_values, source=None)


def _override(
    body: BodyDimensions, values: Mapping[str, object], source: str | None, label: str = ""
) -> BodyDimensions:
    checked: dict[str, float] = {}
    for name, value in values.items():
        if name not in SEGMENT_FIELDS:
            raise UnknownNameError(f"{label}segment", str(name), SEGMENT_FIELDS, source=source)
        checked[name] = _check_value(name, value, source, label=label + name)
    new = dataclasses.replace(body, **checked)
    if new.lumbar_height >= new.trunk_length:
        raise InvalidInputError(
            "lumbar_height", new.lumbar_height,
            f"less than trunk_length = {new.trunk_length:g} m", source=source,
        )  # fmt: skip
    return new


# --------------------------------------------------------------------------
# Joints and ranges of motion
# --------------------------------------------------------------------------

ROOT_JOINTS: tuple[str, ...] = (
    "root_x", "root_y", "root_z", "root_yaw", "root_pitch", "root_roll",
)  # fmt: skip

BODY_JOINTS: tuple[str, ...] = (
    "lumbar", "neck_rotation", "neck_tilt",
    *(f"shoulder_{s}_{a}" for s in SIDES for a in ("flexion", "abduction", "rotation")),
    "elbow_left", "elbow_right",
    *(f"hip_{s}_{a}" for s in SIDES for a in ("flexion", "abduction")),
    "knee_left", "knee_right",
)  # fmt: skip

JOINT_NAMES: tuple[str, ...] = ROOT_JOINTS + BODY_JOINTS
"""Every person joint, without the prefix, in tree order."""

# Positive directions: flexion, abduction, internal rotation, lumbar forward
# bending, neck tilt = chin down, neck rotation = face turns to the person's left.
_ROM_DEG: dict[str, tuple[float, float]] = {
    # trunk flexion/extension at the thoracolumbar joint: covers head-rest angles
    # up to 80 deg (Assistive Gym waist allows 75 deg flexion, 30 extension)
    "lumbar": (-30.0, 90.0),
    # axial rotation: clinical 60-80 deg each side (ExRx), Ferrario 2002 ~77.5
    "neck_rotation": (-70.0, 70.0),
    # flexion + extension total arc 130 deg (Ferrario 2002), split evenly
    "neck_tilt": (-65.0, 65.0),
    "elbow_left": (0.0, 150.0),  # AAOS
    "elbow_right": (0.0, 150.0),
    "knee_left": (0.0, 130.0),  # Merck manual
    "knee_right": (0.0, 130.0),
}
for _s in SIDES:
    _ROM_DEG[f"shoulder_{_s}_flexion"] = (-60.0, 180.0)  # AAOS: extension 60, flexion 180
    _ROM_DEG[f"shoulder_{_s}_abduction"] = (0.0, 180.0)  # AAOS abduction; adduction 0
    _ROM_DEG[f"shoulder_{_s}_rotation"] = (-90.0, 70.0)  # AAOS external 90, internal 70
    _ROM_DEG[f"hip_{_s}_flexion"] = (-15.0, 125.0)  # Merck: hyperextension 15, flexion 125
    _ROM_DEG[f"hip_{_s}_abduction"] = (-45.0, 45.0)  # Merck: adduction 45, abduction 45
del _s

DEFAULT_RANGE_OF_MOTION_DEG: Mapping[str, tuple[float, float]] = dict(
    (name, _ROM_DEG[name]) for name in BODY_JOINTS
)
"""Default joint limits [deg] of every non-root joint (anthropometrics.yaml)."""

_ROOT_RANGE = {"slide": (-10.0, 10.0), "hinge": (-2.0 * math.pi, 2.0 * math.pi)}


@dataclass(frozen=True)
class PersonProfile:
    """A person: a name, a body and joint limits.

    Attributes:
        name: a label, e.g. "male_50th".
        sex: "male" or "female".
        body: the dimensions.
        range_of_motion: limits ``(low, high)`` [rad] of every non-root joint.
    """

    name: str
    sex: str
    body: BodyDimensions
    range_of_motion: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: _rom_rad({}), compare=False, hash=False
    )


def _rom_rad(overrides_deg: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    merged = {**DEFAULT_RANGE_OF_MOTION_DEG, **overrides_deg}
    return {n: (math.radians(lo), math.radians(hi)) for n, (lo, hi) in merged.items()}


def default_profile(sex: Sex = "male") -> PersonProfile:
    """The 50th-percentile person of ``sex`` with default joint limits."""
    return PersonProfile(name=f"{_check_sex(sex)}_50th", sex=sex, body=default_body(sex))


# --------------------------------------------------------------------------
# Person files
# --------------------------------------------------------------------------

_PERSON_KEYS = ("name", "sex", "stature_m", "mass_kg", "segments", "range_of_motion_deg")


def builtin_people() -> tuple[str, ...]:
    """Names of the person files shipped in ``taskcentric/data/people``."""
    folder = resources.files("taskcentric") / "data" / "people"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")))


def load_person(path_or_name: str | Path) -> PersonProfile:
    """Read a person file, or a built-in person by name (e.g. "male_50th").

    The YAML file holds ``name``, ``sex`` ("male"/"female"), ``stature_m``,
    ``mass_kg``, optionally ``segments: {field: value [m or kg]}`` (fields of
    :class:`BodyDimensions`) and ``range_of_motion_deg: {joint: [low, high]}``.
    The body is :func:`scaled_body` of stature and mass, then the segment
    overrides.

    Raises:
        UnknownNameError: neither a file nor a built-in name; an unknown segment
            or joint name in the file.
        ModelFileError: the file cannot be read or is not a YAML mapping.
        InvalidInputError: a field with a bad value (the message names the file,
            the field, the value and what would be valid).
    """
    path = Path(path_or_name)
    if not path.is_file():
        name = str(path_or_name)
        builtins = builtin_people()
        if name not in builtins:
            raise UnknownNameError("person file or built-in person", name, builtins)
        path = Path(str(resources.files("taskcentric") / "data" / "people" / f"{name}.yaml"))
    src = str(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ModelFileError(src, f"cannot read person file: {exc}") from exc
    if not isinstance(raw, dict):
        raise ModelFileError(src, "a person file must be a YAML mapping of fields")
    for key in raw:
        if key not in _PERSON_KEYS:
            raise UnknownNameError("field", str(key), _PERSON_KEYS, source=src)
    for key in ("name", "sex", "stature_m", "mass_kg"):
        if key not in raw:
            raise InvalidInputError(key, None, "a value (the field is required)", source=src)
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise InvalidInputError("name", name, "a non-empty string", source=src)
    sex = _check_sex(raw["sex"], src) if isinstance(raw["sex"], str) else None
    if sex is None:
        raise InvalidInputError("sex", raw["sex"], source=src, choices=SEXES)
    stature = _check_value("stature", raw["stature_m"], src, label="stature_m")
    mass = _check_value("mass", raw["mass_kg"], src, label="mass_kg")
    body = scaled_body(stature, mass, sex)
    segments = raw.get("segments") or {}
    if not isinstance(segments, dict):
        raise InvalidInputError("segments", segments, "a mapping {field: value}", source=src)
    body = _override(body, segments, src, label="segments.")
    rom_raw = raw.get("range_of_motion_deg") or {}
    if not isinstance(rom_raw, dict):
        raise InvalidInputError(
            "range_of_motion_deg", rom_raw, "a mapping {joint: [low, high]}", source=src
        )
    rom: dict[str, tuple[float, float]] = {}
    for joint, limits in rom_raw.items():
        if joint not in BODY_JOINTS:
            raise UnknownNameError("joint", str(joint), BODY_JOINTS, source=src)
        ok = (
            isinstance(limits, (list, tuple))
            and len(limits) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in limits)
            and -360.0 <= limits[0] < limits[1] <= 360.0
        )
        if not ok:
            raise InvalidInputError(
                f"range_of_motion_deg.{joint}", limits,
                "[low, high] in degrees with -360 <= low < high <= 360", source=src,
            )  # fmt: skip
        rom[joint] = (float(limits[0]), float(limits[1]))
    return PersonProfile(name=name, sex=sex, body=body, range_of_motion=_rom_rad(rom))


# --------------------------------------------------------------------------
# 2. MuJoCo model
# --------------------------------------------------------------------------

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


def _head_forward(b: BodyDimensions) -> float:
    # The neck axis runs through the head centre, which sits far enough forward
    # for the back of the head to be flush with the back plane.
    return b.head_radius - b.back_depth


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
# 3. Postures
# --------------------------------------------------------------------------


@lru_cache(maxsize=16)
def _fk_model(body: BodyDimensions) -> mujoco.MjModel:
    # Exact model with unlimited joints for the posture solvers' forward kinematics.
    spec = mujoco.MjSpec()
    add_person(spec, spec.worldbody, PersonProfile("fk", "male", body), inflate=False)
    return spec.compile()


class _FK:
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
def _fk_for(body: BodyDimensions) -> _FK:
    return _FK(body)


def _fit_sinusoid(xs: Sequence[float], fs: Sequence[float]) -> tuple[float, float, float]:
    """``(c0, c1, c2)`` with ``c0 + c1 cos x + c2 sin x = f`` at three samples (Cramer)."""
    rows = [(1.0, math.cos(x), math.sin(x)) for x in xs]

    def det(m: Sequence[Sequence[float]]) -> float:
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))

    D = det(rows)
    out = []
    for col in range(3):
        m = [list(r) for r in rows]
        for i in range(3):
            m[i][col] = fs[i]
        out.append(det(m) / D)
    return out[0], out[1], out[2]


def _first_root_fitted(xs: Sequence[float], fs: Sequence[float]) -> float:
    """Smallest x in [xs[0], xs[2]] where the sinusoid ``c0 + c1 cos x + c2 sin x``
    through the three samples ``(xs, fs)`` rises through 0; ``xs[0]`` if it starts
    at or above 0. Any coordinate of a point moved by one hinge angle is such a
    sinusoid, so three evaluations determine it and the roots follow in closed
    form. With no crossing the x of the largest value in the interval is returned.
    """
    lo, hi = float(xs[0]), float(xs[2])
    if hi - lo < 1e-9 or fs[0] >= 0.0:
        return lo
    c0, c1, c2 = _fit_sinusoid(xs, fs)
    R = math.hypot(c1, c2)
    phi = math.atan2(c2, c1)
    cands: list[float] = []
    if R > 1e-12 and abs(c0) <= R:
        d = math.acos(-c0 / R)
        for base in (phi + d, phi - d):
            x = base + 2 * math.pi * math.ceil((lo - base) / (2 * math.pi))
            while x <= hi + 1e-12:
                cands.append(x)
                x += 2 * math.pi
    cands = sorted(x for x in cands if lo <= x <= hi)
    if cands:
        return float(cands[0])
    peaks = [lo, hi] + [phi + 2 * math.pi * k for k in range(-3, 4)
                        if lo <= phi + 2 * math.pi * k <= hi]
    return float(max(peaks, key=lambda x: c0 + c1 * math.cos(x) + c2 * math.sin(x)))


def _attr(support: object, name: str, required: tuple[str, ...]) -> float:
    try:
        return float(getattr(support, name))
    except (AttributeError, TypeError, ValueError):
        raise InvalidInputError(
            f"support.{name}", getattr(support, name, None),
            "a number; support needs attributes " + ", ".join(required),
        ) from None  # fmt: skip


def _zero_posture() -> dict[str, float]:
    return dict.fromkeys(JOINT_NAMES, 0.0)


def _rest_arms(
    profile: PersonProfile,
    q: dict[str, float],
    surface_z: float,
    abduction: float,
    flexion_bracket: tuple[float, float],
    sink: float = 0.0,
) -> None:
    """Arms: elbow resting on the plane z = surface_z, forearm resting at the wrist.

    Flexion lowers/raises the elbow onto the surface (``upper_arm_radius``
    above it, less ``sink`` where a soft mattress gives under the arm), then the
    elbow flexes as little as needed for the wrist to clear it by
    ``forearm_radius`` (less ``sink``). Both arms are solved together: each
    height is a sinusoid of its one hinge angle, fitted from three forward
    kinematics of the two arms at once (see :func:`_first_root`).
    """
    b = profile.body
    fk = _fk_for(b)
    rom = profile.range_of_motion
    for side in SIDES:
        q[f"shoulder_{side}_abduction"] = abduction
        q[f"shoulder_{side}_rotation"] = 0.0
        q[f"elbow_{side}"] = 0.0
    steps = (
        ("shoulder_{}_flexion", "forearm_{}", b.upper_arm_radius, flexion_bracket),
        ("elbow_{}", "hand_{}", b.forearm_radius, (-math.inf, math.inf)),
    )
    for joint_fmt, site_fmt, radius, bracket in steps:
        target = surface_z + radius - sink
        joints = [joint_fmt.format(side) for side in SIDES]
        sites = [site_fmt.format(side) for side in SIDES]
        brackets = []
        for j in joints:
            lo, hi = rom[j]
            brackets.append((max(lo, bracket[0]), min(hi, bracket[1])))
        xs = [(lo, 0.5 * (lo + hi), hi) for lo, hi in brackets]
        fs: list[list[float]] = [[], []]
        fk.load(q)
        for k in range(3):
            for i, j in enumerate(joints):
                fk.set(j, xs[i][k])
            for i, z in enumerate(fk.heights(sites)):
                fs[i].append(z - target)
        for i, j in enumerate(joints):
            q[j] = _first_root_fitted(xs[i], fs[i])


_SUPINE_ATTRS = ("hinge_x", "hinge_z", "surface_z", "head_rest")
# 6 deg puts both the upper-arm and the forearm goals of the original tasks
# within 3 cm of where the original model put them (its upper-arm frame points
# along the body axis, its elbow sits 5 cm out from the shoulder and its forearm
# runs parallel to the body: a compromise for a straight capsule arm).
SUPINE_ELBOW_ABDUCTION = math.radians(6.0)
# The arms' weight presses them into a soft mattress: the original mesh model's
# elbow centre lies 3 mm below the mattress surface (original_system.md §1.1), a
# capsule arm resting on top would put it one arm radius (4.5 cm) above. Person
# geometry is never collided with the furniture, so the sink only places the arm.
SUPINE_ARM_SINK = 0.045


def posture_supine_on_bed(
    profile: PersonProfile,
    support: object,
    *,
    offset_x: float = 0.0,
    offset_y: float = 0.0,
    neck_rotation: float = 0.0,
    prefix: str = "person/",
) -> dict[str, float]:
    """Joint values [m, rad] for the person lying on their back on a bed.

    Head toward world ``-x``, back on the mattress. The pelvis and legs lie on
    the flat section (``z = surface_z``); the trunk bends at the lumbar joint by
    the head-rest angle and rests on the head-rest plane (through
    ``(hinge_x, hinge_z)``, rising toward ``-x``). With ``offset_x = 0`` the
    lumbar joint sits in the crease, ``back_depth`` from both planes, so the
    whole back touches both sections; at a flat bed that puts the 50th-
    percentile male's frames where the original model had them. Arms lie along
    the sides, elbows abducted 6 deg and resting on the mattress, forearms
    resting at the wrist; legs nearly straight (thigh sloping ~2 deg down to
    the knee, knee flexed as much, shin flat on the mattress).

    Args:
        profile: the person.
        support: any object with ``hinge_x``, ``hinge_z`` [m] (head-rest hinge
            line at mattress-surface level, axis parallel to world y),
            ``surface_z`` [m] (flat mattress surface) and ``head_rest`` [rad]
            (0 = flat). Optional ``hinge_y`` (bed centre line [m], default 0)
            and ``yaw`` (bed yaw about world z [rad], default 0) are honoured:
            the description above is then in the bed's axes.
        offset_x: where the person lies along the bed [m], + toward the feet.
            With a raised head rest, a person lying toward the feet keeps the
            pelvis on the flat section and the trunk floats parallel to the
            head rest by ``offset_x * sin(head_rest)``; one lying toward the head
            keeps the trunk on the head rest and the pelvis floats likewise, so
            nothing sinks into the bed.
        offset_y: sideways shift [m], + toward the person's left (world +y).
        neck_rotation: head turn about the neck [rad], + to the person's left.
        prefix: the prefix the person was added with.

    Returns:
        full joint name (``prefix + name``) -> qpos value, for every joint in
        :data:`JOINT_NAMES`; write it with :func:`apply_posture`.
    """
    hx, hz, s, theta = (_attr(support, a, _SUPINE_ATTRS) for a in _SUPINE_ATTRS)
    b = profile.body
    d = b.back_depth
    # lumbar joint: back_depth above the flat section and off the head-rest plane
    # (normal (sin t, cos t) in the x-z plane, pointing at the person)
    if abs(theta) < 1e-9:
        lx, lz = hx, s + d
    else:
        lx = hx + (d - (s + d - hz) * math.cos(theta)) / math.sin(theta)
        lz = s + d
    if offset_x >= 0.0 or abs(theta) < 1e-9:
        lx += offset_x
    else:  # slide up along the head-rest plane
        lx += offset_x * math.cos(theta)
        lz -= offset_x * math.sin(theta)
    q = _zero_posture()
    # pitch -90 deg: body z (head) -> world -x, body x (front) -> world +z
    q["root_pitch"] = -math.pi / 2.0
    q["root_z"] = lz
    q["lumbar"] = theta
    q["neck_rotation"] = float(neck_rotation)
    # legs: the thigh slopes down until the knee is leg_back_depth above the
    # mattress, the knee flexes as much so the shin lies flat
    drop = (lz - s - b.leg_back_depth) / b.thigh_length
    ext = math.asin(min(max(drop, -1.0), 1.0))
    # a sloping-down thigh needs as much knee hyperextension to keep the shin flat
    ext = min(ext, -max(profile.range_of_motion[f"knee_{s_}"][0] for s_ in SIDES))
    for side in SIDES:
        lo, hi = profile.range_of_motion[f"hip_{side}_flexion"]
        q[f"hip_{side}_flexion"] = min(max(-ext, lo), hi)
        lo, hi = profile.range_of_motion[f"knee_{side}"]
        q[f"knee_{side}"] = min(max(-q[f"hip_{side}_flexion"], lo), hi)
    # the elbow height rises with flexion over +-90 deg about the trunk direction;
    # heights do not depend on the root's x, y or yaw
    _rest_arms(
        profile,
        q,
        s,
        SUPINE_ELBOW_ABDUCTION,
        (theta - math.pi / 2.0, theta + math.pi / 2.0),
        sink=SUPINE_ARM_SINK,
    )
    # place in the bed's axes: along the bed from the hinge, across from its centre line
    hy = float(getattr(support, "hinge_y", 0.0))
    bed_yaw = float(getattr(support, "yaw", 0.0))
    c, sn = math.cos(bed_yaw), math.sin(bed_yaw)
    along, across = lx + b.lumbar_height - hx, float(offset_y)
    q["root_x"] = hx + c * along - sn * across
    q["root_y"] = hy + sn * along + c * across
    q["root_yaw"] = bed_yaw
    return {prefix + k: v for k, v in q.items()}


_SEATED_ATTRS = ("seat_z", "seat_back_x", "seat_y", "table_z")
SEATED_HEAD_TILT = math.radians(17.0)  # original wheelchair head x-axis (0.955, 0, -0.296)


def posture_seated_in_wheelchair(
    profile: PersonProfile,
    support: object,
    *,
    offset_x: float = 0.0,
    offset_y: float = 0.0,
    yaw: float = 0.0,
    neck_rotation: float = 0.0,
    prefix: str = "person/",
) -> dict[str, float]:
    """Joint values [m, rad] for the person sitting upright in a wheelchair, facing +x.

    The ischia rest on the seat (hip joints ``hip_to_seat`` above it), the back
    lies against the backrest (pelvis and trunk recline with it), thighs
    horizontal, shins vertical, head tilted 17 deg down from the horizontal as in
    the original model. The arms reach forward so the
    forearms rest on the over-lap table: elbows on the table top, forearms
    resting at the wrist.

    Args:
        profile: the person.
        support: any object with ``seat_z`` (seat surface height [m]),
            ``seat_back_x`` (x of the backrest front face [m]), ``seat_y``
            (seat centre y [m]) and ``table_z`` (table top height [m]); optional
            ``backrest_recline`` (tilt back from vertical [rad], default 0) and
            ``yaw`` (the chair's yaw [rad], default 0; offsets are in its axes).
        offset_x: shift forward from the backrest [m].
        offset_y: sideways shift [m].
        yaw: turn of the whole person about the vertical through the hips [rad].
        neck_rotation: head turn about the neck [rad], + to the person's left.
        prefix: the prefix the person was added with.

    Returns:
        full joint name -> qpos value for every joint (see :func:`apply_posture`).
    """
    seat_z, back_x, seat_y, table_z = (_attr(support, a, _SEATED_ATTRS) for a in _SEATED_ATTRS)
    b = profile.body
    recline = float(getattr(support, "backrest_recline", 0.0))
    chair_yaw = float(getattr(support, "yaw", 0.0))
    q = _zero_posture()
    q["root_z"] = seat_z + b.hip_to_seat
    # the back plane (back_depth behind the hips) lies on the backrest plane,
    # which passes through the seat-back line and tilts back by `recline`
    ahead = (b.back_depth - b.hip_to_seat * math.sin(recline)) / math.cos(recline)
    q["root_pitch"] = -recline
    q["neck_tilt"] = SEATED_HEAD_TILT + recline
    q["neck_rotation"] = float(neck_rotation)
    for side in SIDES:
        q[f"hip_{side}_flexion"] = math.pi / 2.0 - recline  # thighs horizontal
        q[f"knee_{side}"] = math.pi / 2.0
    _rest_arms(profile, q, table_z, SUPINE_ELBOW_ABDUCTION, (0.0, math.pi))
    c, sn = math.cos(chair_yaw), math.sin(chair_yaw)
    fwd, side_shift = ahead + float(offset_x), float(offset_y)
    q["root_x"] = back_x + c * fwd - sn * side_shift
    q["root_y"] = seat_y + sn * fwd + c * side_shift
    q["root_yaw"] = chair_yaw + float(yaw)
    return {prefix + k: v for k, v in q.items()}


__all__ = [
    "BODY_JOINTS",
    "DEFAULT_RANGE_OF_MOTION_DEG",
    "FRAMES",
    "JOINT_NAMES",
    "ROOT_JOINTS",
    "SEGMENT_FIELDS",
    "BodyDimensions",
    "PersonProfile",
    "add_person",
    "apply_posture",
    "body_with_overrides",
    "builtin_people",
    "default_body",
    "default_profile",
    "frame_world_poses",
    "load_person",
    "posture_seated_in_wheelchair",
    "posture_supine_on_bed",
    "scaled_body",
    "trunk_layout",
]
