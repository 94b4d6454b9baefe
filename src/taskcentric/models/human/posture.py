"""Postures: joint values that lay the person on a bed or seat them in a wheelchair."""

from __future__ import annotations

import math
from collections.abc import Sequence

from taskcentric.errors import InvalidInputError
from taskcentric.models.human.body import site_heights
from taskcentric.models.human.joints import JOINT_NAMES, SIDES
from taskcentric.models.human.person_file import PersonProfile


def _fit_sinusoid(xs: Sequence[float], fs: Sequence[float]) -> tuple[float, float, float]:
    """``(c0, c1, c2)`` with ``c0 + c1 cos x + c2 sin x = f`` at three samples (Cramer)."""
    rows = [(1.0, math.cos(x), math.sin(x)) for x in xs]

    def det(m: Sequence[Sequence[float]]) -> float:
        return (
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        )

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
    peaks = [lo, hi] + [
        phi + 2 * math.pi * k for k in range(-3, 4) if lo <= phi + 2 * math.pi * k <= hi
    ]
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
    kinematics of the two arms at once (see :func:`_first_root_fitted`).
    """
    b = profile.body
    fk = site_heights(b)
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
