"""The plan file: what binds ``plan.json`` to what it was made for, and the checks
``dressing simulate`` makes before it runs one.

``dressing plan`` writes, beside the plan, ``made_for`` (:func:`bind`):

* ``participant``: the name, the file as given, and the digest of the *parsed*
  participant (:func:`participant_digest`: :func:`taskcentric.digest.digest` of
  its canonical form, the rules' free-text notes left out) with that canonical
  form, so that a mismatch can say which field changed;
* ``feasibility_model``: the digest of the feasibility model the optimizer asked
  (:meth:`taskcentric.dressing.feasibility.FeasibilityModel.digest`: its rule,
  training labels, classifiers and weights; with the margin, if any), its label
  file (null: the shipped one) and rule;
* ``code``: the package, its version and the source's commit
  (:func:`taskcentric.provenance.source_commit`);
* ``subtasks``: the digest of each subtask as written.

:func:`read_plan` reads a plan through the safe reader
(:func:`taskcentric.fileio.read_json`), validates it against
:class:`taskcentric.schemas.plan.PlanFile` (finite numbers of sane size, unit
quaternions, at most four subtasks), loads its participant and refuses
(:func:`check_plan`, each an :class:`~taskcentric.errors.InvalidInputError`
naming the field of ``plan.json``, the value and what is valid, so exit 2 from
the CLI):

1. a plan without ``made_for`` (hand-made, or written before plans recorded it:
   of unknown origin; plan again);
2. a participant other than the one it was made for (relabelled), or whose
   file no longer reads as it did (its digest differs; the first differing field
   is named);
3. subtasks that are not one of the participant's subtask sequences (each sleeve
   the person needs help with exactly once, as ``whole_arm`` or ``forearm`` then
   ``upper_arm``; :func:`taskcentric.dressing.optimize.sequences`);
4. a plan or subtask marked infeasible (``dressing plan`` printed "NOT feasible");
5. a pose outside the participant's range of motion (bounds and pose rules, to
   the 0.001 deg the plan is rounded to), with the forearm beyond 30 deg from
   horizontal, or with the arm in the body or the wheelchair;
6. a base outside the planner's search area (x, y in [-1.5, 1.5] m), or within
   0.334 m of the seat's centre (on the person), a heading outside [-pi, pi], a
   torso lift outside [0, 0.3] m (the planner's range, within the PR2's joint limits);
7. a waypoint outside the room's volume (x, y in [-1.5, 1.5] m, z in [0, 2.5] m),
   beyond the PR2's reach of its base (1.25 m horizontally), or more than
   0.3 m from the arm it dresses (the policy's path keeps within 0.15 m of it);
8. a subtask whose digest differs from the one recorded (edited after planning,
   though every rule above holds).

The digests are unkeyed (a plan is a file to share, not a cache of this
machine): they tell a plan changed by accident or by hand from the one written,
not a forgery whose author recomputed them. That is why the checks 3-7 run
whatever the digests say.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from taskcentric.digest import canonical, digest, first_difference
from taskcentric.dressing.arm import DOF_NAMES
from taskcentric.dressing.body import segment_distances
from taskcentric.dressing.costs import (
    FOREARM_LIMIT_DEG,
    forearm_elevation_deg,
    self_collision_depth,
)
from taskcentric.dressing.execution import PLAN_FORMAT, ExecutionPlan, check_format, parse_plan
from taskcentric.dressing.optimize import (
    BASE_CLEARANCE_M,
    PR2_LOWER,
    PR2_UPPER,
    label,
    sequences,
)
from taskcentric.dressing.participant import Participant
from taskcentric.dressing.rom import violations
from taskcentric.errors import InvalidInputError
from taskcentric.schemas.common import validate
from taskcentric.schemas.plan import PlanFile

POSE_TOLERANCE_DEG = 1e-3
"""A plan's arm angles are rounded to 0.001 deg: a pose at a bound may lie this beyond."""
RULE_TOLERANCE_DEG = 0.01
"""The forearm's elevation of a rounded pose may move by this much [deg]."""
BODY_TOLERANCE_M = 1e-3
"""The arm may touch the body or the wheelchair this deep [m] after rounding."""
RANGE_TOLERANCE = 1e-6
"""Base and torso are rounded to 1e-6 (m, rad)."""
ROOM_HALF_M = PR2_UPPER[0]
"""The room: the planner's search area for the base, x and y in [-1.5, 1.5] m."""
ROOM_Z_M = (0.0, 2.5)
"""The room's height range for the tool [m] (the floor to above the PR2's reach)."""
REACH_M = 1.25
"""The PR2 reaches a tool at most this far [m] horizontally from its base's centre (its
right shoulder sits 0.19 m off the centre, the arm and tool are ~1 m long); the planner
rejects bases farther than this from the path too (``optimize.FAR_M``)."""
ARM_DISTANCE_M = 0.3
"""A tool waypoint lies at most this far [m] from the axis of the arm it dresses (the
policy's path, 0.1 m above the limb with its approach, keeps within 0.15 m)."""


# ---------------------------------------------------------------------------- binding


def participant_content(participant: Participant) -> dict:
    """The canonical form of a parsed participant (:func:`taskcentric.digest.canonical`),
    the pose rules' notes (free text) left out: what a plan's participant digest is of."""
    tree = canonical(participant)

    def strip(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: strip(v) for k, v in node.items()
                    if not (k == "note" and node.get("__type__") == "PoseRule")}
        if isinstance(node, list):
            return [strip(v) for v in node]
        return node

    return strip(tree)


def participant_digest(participant: Participant) -> str:
    """SHA-256 of :func:`participant_content`."""
    return digest(participant_content(participant))


def model_digest(feasibility: Any) -> str | None:
    """The feasibility model's digest (its ``digest()``; None for a model without one,
    such as a test's stand-in)."""
    fn = getattr(feasibility, "digest", None)
    return fn() if callable(fn) else None


def code_record() -> dict:
    """The package, its version and the source's commit."""
    from taskcentric import __version__
    from taskcentric.provenance import source_commit

    return {"package": "taskcentric", "version": __version__, "commit": source_commit()}


def made_for(doc: Mapping[str, Any], participant: Participant, *,
             participant_file: str | None = None, feasibility: Any = None,
             feasibility_file: str | None = None) -> dict:
    """The ``made_for`` record of a plan document (see the module docstring)."""
    summary = feasibility.summary() if hasattr(feasibility, "summary") else {}
    return {
        "participant": {"name": participant.name, "file": participant_file,
                        "digest": participant_digest(participant),
                        "content": participant_content(participant)},
        "feasibility_model": {"digest": model_digest(feasibility), "file": feasibility_file,
                              "rule": str(summary.get("rule", "none" if feasibility is None
                                                      else type(feasibility).__name__)),
                              "margin_deg": float(summary.get("margin_deg", 0.0))},
        "code": code_record(),
        "subtasks": [digest(s) for s in doc["subtasks"]],
    }


def bind(doc: Mapping[str, Any], participant: Participant, *,
         participant_file: str | None = None, feasibility: Any = None,
         feasibility_file: str | None = None) -> dict:
    """``doc`` with its ``made_for`` record (:func:`made_for`); a copy."""
    return {**doc, "made_for": made_for(doc, participant, participant_file=participant_file,
                                        feasibility=feasibility,
                                        feasibility_file=feasibility_file)}


# ---------------------------------------------------------------------------- reading


def read_plan(path: str | os.PathLike[str]) -> tuple[dict, ExecutionPlan]:
    """``plan.json`` (or a folder holding it) read, validated, its participant loaded and
    every check of :func:`check_plan` made: the plan ``dressing simulate`` runs.

    A relative participant file is looked for beside the plan too.

    Raises:
        ModelFileError: the file cannot be read (missing, not a regular file, too large,
            not JSON, a number JSON cannot hold).
        InvalidInputError: a field with a bad value, or a plan that is not what it says
            it is (see the module docstring); the field is named.
    """
    from taskcentric.fileio import read_json

    p = Path(path)
    if p.is_dir() and (p / "plan.json").is_file():  # the plan's folder given
        p = p / "plan.json"
    source = str(p)
    raw = read_json(p, kind="plan file")
    check_format(raw, source)
    doc = validate(PlanFile, raw, source)
    plan = parse_plan(raw, source, p.parent)
    check_plan(raw, doc, plan.participant, source)
    return raw, plan


def check_plan(raw: Mapping[str, Any], doc: PlanFile, participant: Participant,
               source: str = "plan") -> None:
    """Refuse a plan that is not what it was made for, or that breaks the participant's,
    the room's or the robot's ranges (the module docstring lists the checks, in order).

    Args:
        raw: the plan as read (for the subtasks' digests).
        doc: the same, validated.
        participant: the participant the plan names, as it reads now.
        source: the plan file, for messages.
    """
    _check_binding(doc, participant, source)
    _check_sequence(doc, participant, source)
    _check_feasible(doc, source)
    for i, s in enumerate(doc.subtasks):
        _check_pose(i, s, participant, source)
        _check_robot(i, s, source)
        _check_waypoints(i, s, participant, source)
    _check_digests(raw, doc, source)


def _check_binding(doc: PlanFile, participant: Participant, source: str) -> None:
    mf = doc.made_for
    if mf is None:
        err = InvalidInputError(
            "made_for", "<missing>", "the digests of the participant, feasibility model and "
            "code the plan was made for, which `taskcentric dressing plan` writes; a plan "
            "without them (written by hand, or before plans recorded them) is of unknown "
            "origin: plan again", source=source)
        err.args = (err.args[0].replace("'<missing>'", "<missing>"),)
        raise err
    if doc.participant.name != mf.participant.name:
        raise InvalidInputError(
            "participant.name", doc.participant.name,
            f"{mf.participant.name!r}, the participant this plan was made for "
            "(made_for.participant.name); plan again for another participant", source=source)
    now = participant_digest(participant)
    if now != mf.participant.digest:
        where = (first_difference(mf.participant.content, participant_content(participant))
                 if mf.participant.content is not None else None)
        who = doc.participant.file or doc.participant.name
        raise InvalidInputError(
            "made_for.participant.digest", mf.participant.digest[:12] + "...",
            f"the digest of participant {who!r} as it reads now ({now[:12]}...): the "
            f"participant differs from the one this plan was made for"
            + (f" ({where})" if where else "") + "; plan again", source=source)


def _check_sequence(doc: PlanFile, participant: Participant, source: str) -> None:
    seq = tuple((s.arm, s.subtask) for s in doc.subtasks)
    valid = sequences(participant.sleeves)
    if seq not in valid:
        sleeves = " and ".join(participant.sleeves)
        plural = "s" if len(participant.sleeves) > 1 else ""
        raise InvalidInputError(
            "subtasks", [f"{a} {t}" for a, t in seq],
            f"one of the subtask sequences of {participant.name}, who needs help with the "
            f"{sleeves} sleeve{plural} (each once): " + "; ".join(label(v) for v in valid),
            source=source)


def _check_feasible(doc: PlanFile, source: str) -> None:
    if doc.feasible is False:
        raise InvalidInputError(
            "feasible", False, "true: `dressing plan` found no feasible plan (it said "
            "'NOT feasible'); an infeasible plan is not run", source=source)
    for i, s in enumerate(doc.subtasks):
        if not s.feasible:
            raise InvalidInputError(
                f"subtasks[{i}].feasible", False,
                f"true: the planner found no feasible pose for {s.arm} {s.subtask}; an "
                "infeasible plan is not run", source=source)


def _q(s) -> tuple[float, float, float, float]:
    a = s.arm_angles_deg
    return (a.shoulder_x, a.shoulder_y, a.shoulder_z, a.elbow)


def _check_pose(i: int, s, participant: Participant, source: str) -> None:
    q = _q(s)
    at = f"subtasks[{i}].arm_angles_deg"
    bad = violations(participant.rom[s.arm], s.arm, q, tol=POSE_TOLERANCE_DEG)
    if bad:
        v = bad[0]
        name = f"{at}.{v.what}" if v.what in DOF_NAMES else at
        shown = getattr(s.arm_angles_deg, v.what) if v.what in DOF_NAMES else list(q)
        raise InvalidInputError(
            name, shown, f"a {s.arm}-arm pose within {participant.name}'s range of motion: "
            f"{v.what} = {v.value:.4g} breaks {v.limit}", source=source)
    qa = np.array([q], float)
    fa = float(forearm_elevation_deg(qa, s.arm)[0])
    if abs(fa) > FOREARM_LIMIT_DEG + RULE_TOLERANCE_DEG:
        raise InvalidInputError(
            at, list(q), f"a pose with the forearm within {FOREARM_LIMIT_DEG:g} deg of "
            f"horizontal (the policy's rule); this one's is {fa:.1f} deg", source=source)
    depth = float(self_collision_depth(participant, s.arm, qa)[0])
    if depth > BODY_TOLERANCE_M:
        raise InvalidInputError(
            at, list(q), f"a pose with the arm clear of {participant.name}'s body and "
            f"wheelchair; this one is {100 * depth:.1f} cm inside them", source=source)


def _check_robot(i: int, s, source: str) -> None:
    at = f"subtasks[{i}]"
    b = s.base
    lo, hi = PR2_LOWER[0] - RANGE_TOLERANCE, PR2_UPPER[0] + RANGE_TOLERANCE
    for name, v in (("x", b.x), ("y", b.y)):
        if not lo <= v <= hi:
            raise InvalidInputError(
                f"{at}.base.{name}", v, f"a base position in [{PR2_LOWER[0]:g}, "
                f"{PR2_UPPER[0]:g}] m (the room the planner searches)", source=source)
    d = math.hypot(b.x, b.y)
    if d < BASE_CLEARANCE_M - RANGE_TOLERANCE:
        raise InvalidInputError(
            f"{at}.base", {"x": b.x, "y": b.y},
            f"a base at least {BASE_CLEARANCE_M:g} m from the seat's centre (the person "
            f"sits there); this one is {d:.3g} m from it", source=source)
    if not -math.pi - RANGE_TOLERANCE <= b.theta <= math.pi + RANGE_TOLERANCE:
        raise InvalidInputError(f"{at}.base.theta", b.theta,
                                "a heading in [-pi, pi] rad (as `dressing plan` writes it)",
                                source=source)
    tlo, thi = PR2_LOWER[3], PR2_UPPER[3]
    if not tlo - RANGE_TOLERANCE <= s.torso <= thi + RANGE_TOLERANCE:
        raise InvalidInputError(
            f"{at}.torso", s.torso, f"a torso lift in [{tlo:g}, {thi:g}] m (the range the "
            "planner searches, within the robot's joint limits)", source=source)


def _check_waypoints(i: int, s, participant: Participant, source: str) -> None:
    at = f"subtasks[{i}].waypoints"
    pos = np.array([w.position for w in s.waypoints], float)
    zlo, zhi = ROOM_Z_M
    inside = ((np.abs(pos[:, :2]) <= ROOM_HALF_M).all(axis=1)
              & (pos[:, 2] >= zlo) & (pos[:, 2] <= zhi))
    if not inside.all():
        k = int(np.argmin(inside))
        raise InvalidInputError(
            f"{at}[{k}].position", s.waypoints[k].position,
            f"a tool position in the room: x and y in [{-ROOM_HALF_M:g}, {ROOM_HALF_M:g}] m, "
            f"z in [{zlo:g}, {zhi:g}] m (the person frame)", source=source)
    reach = np.hypot(pos[:, 0] - s.base.x, pos[:, 1] - s.base.y)
    if (reach > REACH_M).any():
        k = int(np.argmax(reach))
        raise InvalidInputError(
            f"{at}[{k}].position", s.waypoints[k].position,
            f"a tool position the PR2 reaches from subtasks[{i}].base: at most {REACH_M:g} m "
            f"from it horizontally; this one is {reach[k]:.2f} m", source=source)
    line = participant.pose(s.arm, _q(s)).polyline()
    d = segment_distances(pos[:, None, :], pos[:, None, :], line[None, :-1], line[None, 1:])
    far = d.min(axis=1)
    if (far > ARM_DISTANCE_M).any():
        k = int(np.argmax(far))
        raise InvalidInputError(
            f"{at}[{k}].position", s.waypoints[k].position,
            f"a tool position along the {s.arm} arm it dresses: at most {ARM_DISTANCE_M:g} m "
            f"from the arm's axis in the planned pose; this one is {far[k]:.2f} m",
            source=source)


def _check_digests(raw: Mapping[str, Any], doc: PlanFile, source: str) -> None:
    assert doc.made_for is not None  # _check_binding ran
    want = doc.made_for.subtasks
    subs = raw["subtasks"]
    if len(want) != len(subs):
        raise InvalidInputError(
            "made_for.subtasks", f"{len(want)} digests",
            f"one digest per subtask ({len(subs)}): the plan's subtasks were added or "
            "removed after it was written; plan again", source=source)
    for i, (s, d) in enumerate(zip(subs, want, strict=True)):
        if digest(s) != d:
            raise InvalidInputError(
                f"subtasks[{i}]", f"{s.get('arm')} {s.get('subtask')}",
                f"the subtask as `dressing plan` wrote it (its digest, made_for.subtasks[{i}], "
                "no longer matches: the plan was edited); plan again rather than edit a plan",
                source=source)


__all__ = ["PLAN_FORMAT", "bind", "check_plan", "made_for", "model_digest",
           "participant_content", "participant_digest", "read_plan"]
