"""How far each task goal lies from the skin, in the original model and in ours.

The goals of the original tasks are poses in the body frames of the original
OpenRAVE person (original_system.md §1), so where they sit relative to the
skin depends on that person's meshes. The meshes are not available, their
bounding boxes are (§2.1); each limb mesh is modelled here as the capsule
inscribed in its box around the line between the joint centres (the link's
joint offsets), the head as the capsule inscribed in its box, centred on the
head frame:

=============  ====================  =====================================
segment        mesh box [m]          capsule (in the original link frame)
=============  ====================  =====================================
head           0.196 x 0.196 x 0.221  r 0.098, axis along z, 0.221 long
upper arm      0.378 x 0.107 x 0.149  r 0.0495, shoulder to elbow
forearm        0.329 x 0.090 x 0.094  r 0.045, elbow to wrist
thigh (quad)   0.544 x 0.243 x 0.162  r 0.081 (the 0.162 m that the link's
                                      15 deg tilt leaves alone), hip to knee
calf           0.498 x 0.119 x 0.117  r 0.0585 (the 0.117 m across), knee
                                      to ankle
=============  ====================  =====================================

The radius is half the box's extent across the limb where the link's tilt
does not widen it (the thigh and calf links are tilted in their x-y plane,
the upper arm toward its z). The goals on the knee frame lie over the knee
and the shin, so their skin is the nearer of the thigh and the calf.

Ours is measured on the MuJoCo model itself: the signed distance from the goal
position (the tool frame's origin) to the nearest capsule of the segment, in
the exact and in the inflated (optimisation) person. ``scripts/person_calibration.py``
writes the table of both into ``docs/person_calibration.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

import mujoco
import numpy as np
import yaml
from numpy.typing import NDArray

from taskcentric.models.human.body import EXACT_SUFFIX
from taskcentric.models.human.person_file import PersonProfile

# The TOC journal tasks of Chapter 2 (Fig. 2.5-2.8).
CHAPTER2_TASKS: tuple[str, ...] = (
    "shaving", "feeding", "wiping_mouth", "cleaning_arms", "cleaning_legs",
    "scratching_upper_arm_left", "scratching_upper_arm_right",
    "scratching_knee_left", "scratching_knee_right",
)  # fmt: skip

MESH_EXTENTS: dict[str, tuple[float, float, float]] = {
    "head": (0.196, 0.196, 0.221),
    "upper_arm": (0.378, 0.107, 0.149),
    "forearm": (0.329, 0.090, 0.094),
    "thigh": (0.544, 0.243, 0.162),
    "calf": (0.498, 0.119, 0.117),
}
"""Bounding boxes [m] of the original person's meshes (original_system.md §2.1)."""


@dataclass(frozen=True)
class Capsule:
    """A capsule: the segment ``p0``-``p1`` [m] grown by ``radius`` [m]."""

    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    radius: float

    def signed_distance(self, point: NDArray[np.float64]) -> float:
        """Distance [m] from ``point`` (3,) to the surface; negative inside."""
        return _capsule_distance(np.asarray(point, float), np.array(self.p0), np.array(self.p1),
                                 self.radius)  # fmt: skip


_HEAD_HALF = MESH_EXTENTS["head"][2] / 2.0 - MESH_EXTENTS["head"][0] / 2.0
_R_UPPER_ARM = 0.0495  # §2.1; the 0.107 m box side less the link's 2 deg tilt over 0.378 m
_R_FOREARM = MESH_EXTENTS["forearm"][1] / 2.0
_R_THIGH = MESH_EXTENTS["thigh"][2] / 2.0
_R_CALF = MESH_EXTENTS["calf"][2] / 2.0
_ELBOW = (0.28174, -0.0106, -0.04953)  # shoulder -> elbow in arm_left_link (§2.1)
_WRIST = (0.25146, 0.0, 0.0)
_KNEE_IN_QUAD = (0.41218, 0.11044, 0.0)  # hip -> knee in quad_*_link
_ANKLE_IN_CALF = (-0.41279, -0.03188, 0.0)  # knee -> ankle in calf_*_link
# knee -> hip in calf_*_link: the world hip-knee vector of the flat-bed FK table
# (§1.1: hip (1.049, 0.630), knee (1.476, 0.614) in world x, z) in the calf axes, which
# that table's foot (1.886, 0.556) fixes: x 3.6 deg above world -x, y 3.6 deg footward
# of world +z
_HIP_IN_CALF = (0.427, -0.011, 0.0)
_ORIGIN = (0.0, 0.0, 0.0)


def _mirror_z(p: tuple[float, float, float]) -> tuple[float, float, float]:
    return (p[0], p[1], -p[2])


_HEAD = Capsule((0.0, 0.0, -_HEAD_HALF), (0.0, 0.0, _HEAD_HALF), MESH_EXTENTS["head"][0] / 2)
_KNEE = (Capsule(_ORIGIN, _ANKLE_IN_CALF, _R_CALF), Capsule(_ORIGIN, _HIP_IN_CALF, _R_THIGH))

ORIGINAL_CAPSULES: dict[str, tuple[Capsule, ...]] = {
    "head": (_HEAD,),
    "upper_arm_left": (Capsule(_ORIGIN, _ELBOW, _R_UPPER_ARM),),
    "upper_arm_right": (Capsule(_ORIGIN, _mirror_z(_ELBOW), _R_UPPER_ARM),),
    "forearm_left": (Capsule(_ORIGIN, _WRIST, _R_FOREARM),),
    "forearm_right": (Capsule(_ORIGIN, _WRIST, _R_FOREARM),),
    "thigh_left": (Capsule(_ORIGIN, _KNEE_IN_QUAD, _R_THIGH),),
    "thigh_right": (Capsule(_ORIGIN, _KNEE_IN_QUAD, _R_THIGH),),
    "knee_left": _KNEE,
    "knee_right": _KNEE,
}
"""Original person segments as capsules in the original body frames (the right
side mirrors the left; the right arm's elbow offset flips in z, as its goals do)."""

SEGMENT_GEOMS: dict[str, tuple[str, ...]] = {
    "head": ("head",),
    **{f"{seg}_{side}": (f"{seg}_{side}",) for seg in ("upper_arm", "forearm", "thigh")
       for side in ("left", "right")},
    "knee_left": ("thigh_left", "shin_left"),
    "knee_right": ("thigh_right", "shin_right"),
}  # fmt: skip
"""Goal frame -> our geoms (without the prefix) that make up its segment's skin."""


def _capsule_distance(
    p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], r: float
) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 == 0.0 else min(max(float((p - a) @ ab) / L2, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * ab)) - r)


@dataclass(frozen=True)
class GoalClearance:
    """One goal's distance from the skin [m] (positive outside the body).

    Attributes:
        task, index, frame: which goal (``index`` from 0 in the task file).
        original: in the original model (capsules of :data:`ORIGINAL_CAPSULES`).
        exact: in our exact person, to the segment's geoms.
        inflated: in our optimisation person (cross-sections x1.3), same geoms.
        nearest_exact: in our exact person, to any person geom.
        nearest_geom: that geom's name (without the prefix).
    """

    task: str
    index: int
    frame: str
    original: float
    exact: float
    inflated: float
    nearest_exact: float
    nearest_geom: str

    @property
    def error(self) -> float:
        """``exact - original`` [m]."""
        return self.exact - self.original


def original_goal_positions(task: str) -> list[tuple[str, NDArray[np.float64]]]:
    """``(frame, position (3,))`` of each goal of a built-in task as its file gives it
    (the original's frames for ``convention: original_journal``)."""
    text = (resources.files("taskcentric") / "data" / "tasks" / f"{task}.yaml").read_text()
    goals = yaml.safe_load(text)["goals"]
    return [(g["frame"], np.asarray(g["position"], float)) for g in goals]


def _geom_distance(model: mujoco.MjModel, data: mujoco.MjData, g: int, p) -> float:
    if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
        # boxes (feet): distance to the box, negative inside
        R = data.geom_xmat[g].reshape(3, 3)
        local = np.abs(R.T @ (p - data.geom_xpos[g])) - model.geom_size[g]
        outside = np.linalg.norm(np.maximum(local, 0.0))
        return float(outside + min(float(local.max()), 0.0))
    r, half = float(model.geom_size[g, 0]), float(model.geom_size[g, 1])
    axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
    c = data.geom_xpos[g]
    return _capsule_distance(p, c - half * axis, c + half * axis, r)


def goal_clearances(
    tasks: tuple[str, ...] = CHAPTER2_TASKS,
    person: str | PersonProfile = "male_50th",
    room: str = "bed",
) -> list[GoalClearance]:
    """Every goal of ``tasks`` whose frame has a segment (:data:`SEGMENT_GEOMS`) and
    whose file is in the original journal's frames, measured on the person lying in
    ``room`` at the room's default parameters, in the original model and in ours."""
    from taskcentric.models.scene import Scene  # scene imports this package
    from taskcentric.tasks.spec import load_task

    scenes = {v: Scene(room, person, variant=v) for v in ("exact", "optimization")}
    out: list[GoalClearance] = []
    for name in tasks:
        task = load_task(name)
        raw = original_goal_positions(name)
        text = (resources.files("taskcentric") / "data" / "tasks" / f"{name}.yaml").read_text()
        conventions = [g.get("convention", "taskcentric") for g in yaml.safe_load(text)["goals"]]
        per_variant = {}
        for v, sc in scenes.items():
            per_variant[v] = sc.goals_world(task)[:, :3, 3]
        for i, ((frame, p_orig), conv) in enumerate(zip(raw, conventions, strict=True)):
            if conv != "original_journal" or frame not in SEGMENT_GEOMS:
                continue
            original = min(c.signed_distance(p_orig) for c in ORIGINAL_CAPSULES[frame])
            # the optimisation model's geom of that name is the inflated one
            dist: dict[str, float] = {}
            for v, sc in scenes.items():
                ids = [sc.model.geom(f"person/{geom}").id for geom in SEGMENT_GEOMS[frame]]
                dist[v] = min(_geom_distance(sc.model, sc.data, g, per_variant[v][i]) for g in ids)
            sc = scenes["exact"]
            person_geoms = [
                g for g in range(sc.model.ngeom)
                if sc.model.geom(g).name.startswith("person/")
                and not sc.model.geom(g).name.endswith(EXACT_SUFFIX)
            ]  # fmt: skip
            near = {g: _geom_distance(sc.model, sc.data, g, per_variant["exact"][i])
                    for g in person_geoms}  # fmt: skip
            g_near = min(near, key=near.__getitem__)
            out.append(
                GoalClearance(
                    task=name, index=i, frame=frame, original=original,
                    exact=dist["exact"], inflated=dist["optimization"],
                    nearest_exact=near[g_near],
                    nearest_geom=sc.model.geom(g_near).name.removeprefix("person/"),
                )
            )  # fmt: skip
    return out


PRE_CALIBRATION: dict[str, float] = {
    "head_radius": 0.085, "upper_arm_radius": 0.045, "forearm_radius": 0.040,
    "thigh_radius": 0.080, "shin_radius": 0.050, "pelvis_radius": 0.120,
    "abdomen_radius": 0.117, "chest_radius": 0.125,
}  # fmt: skip
"""The 50th-percentile male's cross-sections [m] before the calibration (ANSUR:
0.8 x circumference / 2 pi for the limbs, half the chest / waist depth for the trunk,
head breadth / 2)."""

_ORIGINAL_SECTION = {
    "head_radius": "0.098 (head 0.196 deep and wide)",
    "upper_arm_radius": "0.0495",
    "forearm_radius": "0.045 (0.090 x 0.094)",
    "thigh_radius": "0.081 (0.162 across)",
    "shin_radius": "0.0585 (calf 0.117 across)",
    "pelvis_radius": "0.095 (lower body 0.190 deep)",
    "abdomen_radius": "0.1005 (mid body 0.201 deep)",
    "chest_radius": "0.1145 (upper body 0.229 deep)",
}


def calibration_report(person: str = "male_50th", room: str = "bed") -> str:
    """docs/person_calibration.md: the goal table before and after, the method and the
    mesh extents (written by ``scripts/person_calibration.py``)."""
    from taskcentric.models.human.dimensions import body_with_overrides, default_body
    from taskcentric.models.human.person_file import load_person

    now = load_person(person)
    before_body = body_with_overrides(default_body(now.sex), **PRE_CALIBRATION)
    before_profile = PersonProfile(f"{now.name}_before", now.sex, before_body)
    after = goal_clearances(person=now, room=room)
    before = {(c.task, c.index): c for c in goal_clearances(person=before_profile, room=room)}

    def cm(x: float) -> str:
        return f"{100.0 * x:+.1f}"

    worst_b = max(before.values(), key=lambda c: abs(c.error))
    worst_a = max(after, key=lambda c: abs(c.error))
    min_infl = min(after, key=lambda c: c.inflated)
    lines = [
        "# Person calibration: goals as far from the skin as in the original",
        "",
        "Generated by `.venv/bin/python scripts/person_calibration.py` (from",
        "`taskcentric.models.human.calibration`); do not edit by hand.",
        "",
        "The original tasks' goals are poses in the body frames of the original mesh",
        "person, so how far a goal lies from the skin depends on that person's meshes.",
        f"This table measures it for every goal of the Chapter 2 tasks, for `{person}` in",
        f"the `{room}` room at its default parameters. Distances in cm, signed (negative",
        "is inside the body), from the goal position (the tool frame's origin) to the",
        "skin of the segment the goal's frame belongs to (knee frames: the nearer of",
        "thigh and shin).",
        "",
        f"Worst goal before: {worst_b.task} #{worst_b.index} ({worst_b.frame}), "
        f"{cm(worst_b.exact)} cm against {cm(worst_b.original)} in the original. "
        f"Worst after: {worst_a.task} #{worst_a.index} ({worst_a.frame}), {cm(worst_a.exact)} "
        f"against {cm(worst_a.original)}. Nearest any goal comes to the inflated "
        f"(optimisation) person's segment: {cm(min_infl.inflated)} cm "
        f"({min_infl.task} #{min_infl.index}).",
        "",
        "| task | goal | frame | original | ours before | ours after | after - original "
        "| after, inflated x1.3 | nearest geom after (distance) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in after:
        b = before[(c.task, c.index)]
        lines.append(
            f"| {c.task} | {c.index} | {c.frame} | {cm(c.original)} | {cm(b.exact)} | "
            f"{cm(c.exact)} | {cm(c.error)} | {cm(c.inflated)} | {c.nearest_geom} "
            f"({cm(c.nearest_exact)}) |"
        )
    lines += [
        "",
        "## Cross-sections of the 50th-percentile male [m]",
        "",
        "| field | before | after | original mesh |",
        "|---|---|---|---|",
    ]
    ref = default_body("male")
    for name, old in PRE_CALIBRATION.items():
        lines.append(f"| `{name}` | {old:g} | {getattr(ref, name):g} | {_ORIGINAL_SECTION[name]} |")
    lines += [
        "",
        "Other people scale from this reference as before (`scaled_body`: girths by",
        "`sqrt((mass / 78.4 kg) / k)`, `k = stature / 1.755 m`; `female_50th` keeps",
        "ANSUR's female / male proportions of chest depth and head breadth). The",
        "person file format is unchanged; `segments:` overrides any of these.",
        "",
        "## Method",
        "",
        "* **Original.** The meshes are not available; their bounding boxes are",
        "  (original_system.md §2.1). Each limb mesh is modelled as the capsule",
        "  inscribed in its box around the line between the joint centres, taken from",
        "  the link's joint offsets: upper arm shoulder -> elbow (0.28174, -0.0106,",
        "  -0.04953) in `arm_left_link` (z mirrored on the right, as the goals are),",
        "  forearm elbow -> wrist (0.25146, 0, 0), thigh hip -> knee (0.41218, 0.11044, 0)",
        "  in `quad_*_link`, calf knee -> ankle (-0.41279, -0.03188, 0) in `calf_*_link`,",
        "  and, for the goals over the knee, the thigh from the knee to the hip at",
        "  (0.427, -0.011, 0) in the calf link (the flat-bed FK table of §1.1). The",
        "  radius is half the box's side across the limb that the link's tilt leaves",
        "  alone (thigh and calf links tilt in their x-y plane, so their z side); the",
        "  upper arm's 0.0495 is §2.1's figure. The head is the capsule inscribed in its",
        "  0.196 x 0.196 x 0.221 box, centred on the head frame. The goal positions are",
        "  the task files' numbers in the original frames (`convention: original_journal`).",
        "  Centring each section on the joint axis puts the original's legs and head",
        "  2.5-3.3 cm into the mattress (hip joints 5 cm above it, knee 3.4, head",
        "  centre 6.5): its person lay pressed into the mattress.",
        "* **Ours.** The MuJoCo model of the person in the scene, posed by",
        "  `posture_supine_on_bed` at the room's defaults: signed distance from the",
        "  goal's world position to the segment's capsules (their axis segment less",
        "  the radius), in the exact model and in the optimisation model, whose",
        "  cross-sections are x1.3 (the robot's arm links are checked against those;",
        "  its end effector against the exact twins). 'nearest geom' is over every",
        "  geom of the exact person.",
        "* **Calibration.** Each radius was set (rounded) so that the mean difference",
        "  over its segment's goals is zero. The limb frames stay where they were: the arm",
        "  capsules are centred on the joint axis; the leg capsules' backs lie",
        "  `leg_back_depth` (0.05 m) behind the joint line, on the mattress, so their top",
        "  is `2 r - leg_back_depth` above it and a thigh with the original's top",
        "  surface is 0.0655 m in radius where the original's, centred on the joint",
        "  axis, was 0.081. The head grows about its old centre and presses",
        "  `HEAD_SINK` (1.15 cm) into the mattress, so the head frame does not move.",
        "  The trunk carries no goal; its depths are the original's.",
        "",
        "## Mesh extents used (original_system.md §2.1), length x cross-section [m]",
        "",
        "| segment | extent |",
        "|---|---|",
    ]
    for seg, ext in MESH_EXTENTS.items():
        lines.append(f"| {seg} | {' x '.join(f'{v:g}' for v in ext)} |")
    lines += [
        "| upper body | 0.366 x 0.229 x 0.336 |",
        "| mid body | 0.210 x 0.201 x 0.305 |",
        "| lower body | 0.152 x 0.190 x 0.291 |",
        "",
    ]
    return "\n".join(lines)
