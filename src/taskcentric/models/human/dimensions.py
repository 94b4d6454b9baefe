"""Body dimensions: the 50th-percentile reference bodies, scaling and overrides.

Lengths [m] scale with stature, girths (radii, breadths, back depths) [m] with
``sqrt(mass / stature)``; see :func:`scaled_body`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from taskcentric.errors import InvalidInputError, UnknownNameError

Sex = Literal["male", "female"]
SEXES: tuple[str, ...] = ("male", "female")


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
    * cross-sections calibrated against the original mesh person
      (original_system.md §2.1; docs/person_calibration.md) so that every
      goal of the original tasks lies as far from our skin as from the
      original's: head radius 0.0965 (original head box 0.196 deep and wide;
      ANSUR head breadth 0.154, length 0.200), upper arm 0.051 (original
      0.0495), forearm 0.045 (0.045), thigh 0.0655 and shin 0.054 (original
      0.081 and 0.0585 about the joint axis; ours rest on the mattress,
      ``leg_back_depth`` behind the joint line, so the same top surface
      needs a thinner capsule); trunk radii half the original's upper, mid
      and lower body depths (0.229, 0.201, 0.190; ANSUR chest and waist
      depths 0.253 and 0.234), trunk breadths from ANSUR;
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
    head_radius: float = 0.0965
    # girths [m]
    back_depth: float = 0.050
    leg_back_depth: float = 0.050
    neck_radius: float = 0.050
    pelvis_radius: float = 0.095
    pelvis_breadth: float = 0.344
    abdomen_radius: float = 0.1005
    abdomen_breadth: float = 0.325
    chest_radius: float = 0.1145
    chest_breadth: float = 0.289
    shoulder_radius: float = 0.060
    upper_arm_radius: float = 0.051
    forearm_radius: float = 0.045
    hand_radius: float = 0.028
    thigh_radius: float = 0.0655
    shin_radius: float = 0.054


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
        # the calibrated male cross-sections in ANSUR's female / male proportion
        chest_radius=_MALE_50TH.chest_radius * 245.0 / 253.0,  # chest depth
        head_radius=_MALE_50TH.head_radius * 147.0 / 154.0,  # head breadth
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
