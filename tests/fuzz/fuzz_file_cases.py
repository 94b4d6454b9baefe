"""Hypothesis strategies of mutated files: task, person, room, robot, result, lookup.

A case starts from a valid file (a built-in, or a fixture result/lookup),
parses it, walks to one node (a field path such as ``goals[1].position[2]``) and
applies one mutation; :data:`RULES` say, per format and field path, what the
field is (a length, a coordinate, an angle, a name of a set, free text, a
required key...) and therefore whether the mutation makes the file invalid,
keeps it valid, or is of no claim (``any``). Whole-file mutations come on top:
duplicated keys, YAML alias bombs, nesting 10,000 deep, 50 MB files, non-UTF-8
bytes, a BOM, an empty file, a list or a scalar at the top, a truncated file.

Every case is run twice: through the format's loader (``load:<format>``) and
through a cheap command that reads the file (``via_cli:<format>``, see
:data:`COMMANDS`).
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import yaml
from fuzz_fixtures import PEOPLE, ROBOTS, ROOMS, TASKS, Fixtures, builtin_text
from fuzz_harness import FILE, Case
from hypothesis import strategies as st

S = st.SearchStrategy
Path_ = tuple[str | int, ...]

# ---------------------------------------------------------------------------- field rules


@dataclass(frozen=True)
class Rule:
    """What one field is, and so what its mutations mean.

    kind: ``num``, ``enum``, ``name``, ``text``, ``map``, ``vec`` (a list of fixed
    length), ``list`` (variable length), ``pair`` (``[lo, hi]``), ``free`` (no claim).
    """

    kind: str
    required: bool = False  # removing it makes the file invalid
    removable: bool = False  # removing it keeps the file valid (a documented default)
    null: str = "invalid"  # what ``null`` in its place means
    # num
    lo: float = -math.inf  # the documented domain (outside it -> invalid when absurd)
    hi: float = math.inf
    absurd: float | None = 1e6  # |v| at or beyond this is nonsense (None: no claim)
    bad: tuple[float, ...] = ()  # values that are invalid (0 and negatives for a length)
    delta: float | None = None  # v +- delta stays valid
    # enum
    choices: tuple[str, ...] = ()
    # map
    keys: tuple[str, ...] | None = None  # allowed keys; None = named entries (see names)
    free_keys: bool = False  # any key name is fine (postures, meta)
    names: tuple[str, ...] = ()  # valid entry names of a named map
    additions: tuple[tuple[str, Any, str], ...] = ()  # (key, value, expect) to add
    # list / vec
    n: int | None = None
    empty: str = "invalid"
    drop: str = "any"
    # a value outside the domain is refused by the command (which knows the room), not
    # by the loader alone (read_result checks types and finiteness only)
    room_checked: bool = False


ANY = Rule("free")


def _num(lo: float = -math.inf, hi: float = math.inf, **kw: Any) -> Rule:
    return Rule("num", lo=lo, hi=hi, **kw)


def _match(pattern: Path_, path: Path_) -> bool:
    if len(pattern) != len(path):
        return False
    for p, q in zip(pattern, path):
        if p == "#":
            if not isinstance(q, int):
                return False
        elif p == "*":
            if not isinstance(q, str):
                return False
        elif p != q:
            return False
    return True


def _table(rows: Sequence[tuple[str, Rule]]) -> list[tuple[Path_, Rule]]:
    out = []
    for text, rule in rows:
        parts: list[str | int] = []
        for seg in text.replace("[#]", ".#").split("."):
            if seg:
                parts.append(seg)
        out.append((tuple(parts), rule))
    return out


@cache
def _frames() -> tuple[str, ...]:
    from taskcentric.models.human import FRAMES

    return tuple(FRAMES)


@cache
def _joints() -> tuple[str, ...]:
    from taskcentric.models.human import BODY_JOINTS

    return tuple(BODY_JOINTS)


@cache
def _segments() -> tuple[str, ...]:
    import dataclasses

    from taskcentric.models.human import BodyDimensions

    return tuple(f.name for f in dataclasses.fields(BodyDimensions)
                 if f.name not in ("stature", "mass"))


CONVENTIONS = ("taskcentric", "original_journal", "original_mannequin")
GOAL_FAR = 30.0  # [m] a goal this far from its body frame is nonsense


def task_rules() -> list[tuple[Path_, Rule]]:
    return _table([
        ("", Rule("map", keys=("name", "title", "arm", "description", "source", "goals",
                               "weights", "constraints"),
                  additions=(("weights_deg", [1], "invalid"), ("quaternion", [0, 0, 0, 1],
                                                                "invalid")))),
        ("name", Rule("name", required=True)),
        ("title", Rule("text", removable=True, null="any")),
        ("arm", Rule("enum", choices=("left", "right"), removable=True, null="any")),
        ("description", Rule("text", removable=True, null="any")),
        ("source", Rule("text", removable=True, null="any")),
        ("goals", Rule("list", required=True, empty="invalid", drop="any")),
        ("goals[#]", Rule("map", keys=("frame", "position", "quaternion_xyzw", "convention"),
                          additions=(("quaternion", [0, 0, 1, 0], "invalid"),
                                     ("orientation", [0, 0, 0, 1], "invalid"),
                                     ("weight", 1.0, "invalid")))),
        ("goals[#].frame", Rule("enum", required=True, choices=_frames())),
        ("goals[#].position", Rule("vec", n=3, required=True)),
        ("goals[#].position[#]", _num(-2.0, 2.0, absurd=GOAL_FAR, delta=0.01)),
        ("goals[#].quaternion_xyzw", Rule("vec", n=4, null="any")),
        ("goals[#].quaternion_xyzw[#]", _num(-1e3, 1e3, absurd=1e6, delta=0.01)),
        ("goals[#].convention", Rule("enum", choices=CONVENTIONS, removable=True, null="any")),
        ("weights", Rule("list", removable=True, null="any", empty="invalid", drop="invalid")),
        ("weights[#]", _num(0.0, 1e6, absurd=None, bad=(-1.0, -1e-3), delta=None)),
        ("constraints", Rule("map", keys=None, removable=True, null="any",
                             names=("bed/head_rest", "bed/height", "bed/leg_rest"),
                             additions=(("bed/head_rst", {"bounds_deg": [55, 75]}, "invalid"),
                                        ("bed/zzz", {"bounds": [0, 1]}, "invalid"),
                                        ("head_rest", {"bounds_deg": [55, 75]}, "invalid"),
                                        ("bed/height", {"bounds": [0.0, 0.2]}, "valid")))),
        ("constraints.*", Rule("map", keys=("bounds", "bounds_deg"), removable=True,
                               additions=(("bounds", [0.0, 1.0], "invalid"),))),
        ("constraints.*.bounds_deg", Rule("pair", required=True)),
        ("constraints.*.bounds_deg[#]", _num(-360, 360, absurd=1e4, delta=1.0)),
        ("constraints.*.bounds", Rule("pair", required=True)),
        ("constraints.*.bounds[#]", _num(absurd=1e4)),
    ])


def person_rules() -> list[tuple[Path_, Rule]]:
    seg_add: list[tuple[str, Any, str]] = [
        ("segments", {"upper_arm_length": 0.30}, "valid"),
        ("segments", {"upper_arm_length": 0.0}, "invalid"),
        ("segments", {"upper_arm_length": -0.3}, "invalid"),
        ("segments", {"upper_arm_length": 30.0}, "invalid"),
        ("segments", {"upper_arm_length": float("nan")}, "invalid"),
        ("segments", {"upper_arm_length": "0.3"}, "invalid"),
        ("segments", {"upper_arm_lenght": 0.30}, "invalid"),
        ("segments", {"stature": 1.7}, "any"),  # a field of BodyDimensions, beside stature_m
        ("segments", {"head_radius": 0.09}, "valid"),
        ("segments", {"forearm_length": 1e300}, "invalid"),
        ("segments", [0.3], "invalid"),
        ("range_of_motion_deg", {"elbow_left": [0, 120]}, "valid"),
        ("range_of_motion_deg", {"elbow_left": [120, 0]}, "invalid"),
        ("range_of_motion_deg", {"elbow_left": [0, 1000]}, "invalid"),
        ("range_of_motion_deg", {"elbow_left": [0]}, "invalid"),
        ("range_of_motion_deg", {"elbow_left": [0, float("nan")]}, "invalid"),
        ("range_of_motion_deg", {"elbow_lft": [0, 120]}, "invalid"),
        ("range_of_motion_deg", {"elbow_left": "0..120"}, "invalid"),
        ("range_of_motion_deg", {"neck_rotation": [-60, 60]}, "valid"),
        ("height_m", 1.7, "invalid"),
        ("stature", 1.7, "invalid"),
        ("weight_kg", 70, "invalid"),
    ]
    return _table([
        ("", Rule("map", keys=("name", "sex", "stature_m", "mass_kg", "segments",
                               "range_of_motion_deg"), additions=tuple(seg_add))),
        ("name", Rule("name", required=True)),
        ("sex", Rule("enum", required=True, choices=("male", "female"))),
        ("stature_m", _num(0.5, 2.6, required=True, absurd=10.0, bad=(0.0, -1.7), delta=0.01)),
        ("mass_kg", _num(10, 400, required=True, absurd=1e4, bad=(0.0, -70.0), delta=1.0)),
    ])


@cache
def _room_joint_names() -> tuple[str, ...]:
    from taskcentric.models.room import OBJECT_TYPES

    return tuple(sorted(OBJECT_TYPES))


def room_rules() -> list[tuple[Path_, Rule]]:
    from taskcentric.models.room import OBJECT_TYPES

    person_param = {"role": "uncontrollable", "sigma": 0.01}
    return _table([
        ("", Rule("map", keys=("name", "description", "objects", "person", "parameters",
                               "robot"),
                  additions=(("params", {}, "invalid"), ("furniture", [], "invalid")))),
        ("name", Rule("name", required=True)),
        ("description", Rule("text", removable=True, null="any")),
        ("objects", Rule("list", required=True, empty="invalid", drop="any")),
        ("objects[#]", Rule("map", keys=("type", "name", "pose", "spec", "placed_on"),
                            additions=(("position", {"x": 0}, "invalid"),
                                       ("yaw_deg", 0, "invalid")))),
        ("objects[#].type", Rule("enum", required=True, choices=tuple(OBJECT_TYPES))),
        ("objects[#].name", Rule("name", null="any")),
        ("objects[#].pose", Rule("map", keys=("x", "y", "z", "yaw", "yaw_deg"), removable=True,
                                 null="any", additions=(("roll_deg", 0, "invalid"),
                                                        ("theta", 0, "invalid")))),
        ("objects[#].pose.x", _num(absurd=1e6, delta=0.01)),
        ("objects[#].pose.y", _num(absurd=1e6, delta=0.01)),
        ("objects[#].pose.z", _num(absurd=1e6, delta=0.01)),
        ("objects[#].pose.yaw_deg", _num(absurd=1e7, delta=1.0)),
        ("objects[#].pose.yaw", _num(absurd=1e6, delta=0.01)),
        ("objects[#].spec", Rule("map", keys=None, removable=True, null="any",
                                 additions=(("zzz_unknown", 1.0, "invalid"),
                                            ("lenght", 2.0, "invalid")))),
        ("objects[#].placed_on", Rule("name")),
        ("person", Rule("map", keys=("support",), required=True)),
        ("person.support", Rule("name", required=True)),
        ("parameters", Rule("map", keys=None, removable=True, null="any",
                            additions=(("person/zzz", person_param, "invalid"),
                                       ("bed/head_rst", {"role": "fixed", "value": 0},
                                        "invalid"),
                                       ("zzz/height", {"role": "fixed", "value": 0}, "invalid"),
                                       ("person/offset_z", person_param, "invalid"),
                                       ("", {"role": "fixed", "value": 0}, "invalid")))),
        ("parameters.*", Rule("map", keys=None, removable=True, null="invalid",
                              additions=(("rol", "fixed", "invalid"),
                                         ("bound", [0, 1], "invalid"),
                                         ("sigma_rad", 0.1, "invalid")))),
        ("parameters.*.role", Rule("enum", required=True,
                                   choices=("fixed", "controllable", "uncontrollable", "free"))),
        ("parameters.*.value", _num(required=True, absurd=1e3)),
        ("parameters.*.value_deg", _num(required=True, absurd=1e5)),
        ("parameters.*.bounds", Rule("pair")),
        ("parameters.*.bounds[#]", _num(absurd=1e3)),
        ("parameters.*.bounds_deg", Rule("pair")),
        ("parameters.*.bounds_deg[#]", _num(absurd=1e5)),
        ("parameters.*.default", _num(absurd=1e3)),
        ("parameters.*.default_deg", _num(absurd=1e5)),
        ("parameters.*.sigma", _num(0, math.inf, required=True, absurd=1e3, bad=(-0.01,))),
        ("parameters.*.sigma_deg", _num(0, math.inf, required=True, absurd=1e5,
                                        bad=(-1.0,))),
        ("parameters.*.values", Rule("list", required=True, empty="invalid", drop="any")),
        ("parameters.*.values[#]", _num(absurd=1e3)),
        ("parameters.*.values_deg", Rule("list", required=True, empty="invalid", drop="any")),
        ("parameters.*.values_deg[#]", _num(absurd=1e5)),
        ("robot", Rule("map", keys=("bounds", "initial", "error"), required=True,
                       additions=(("errors", {}, "invalid"), ("init", [], "invalid")))),
        ("robot.bounds", Rule("map", keys=("x", "y", "theta", "torso", "x_deg", "y_deg",
                                           "theta_deg", "torso_deg"), required=True,
                              additions=(("z", [0, 1], "invalid"), ("yaw", [0, 1], "invalid")))),
        ("robot.bounds.x", Rule("pair", required=True)),
        ("robot.bounds.y", Rule("pair", required=True)),
        ("robot.bounds.theta_deg", Rule("pair", required=True)),
        ("robot.bounds.theta", Rule("pair", required=True)),
        ("robot.bounds.torso", Rule("pair", required=True)),
        ("robot.bounds.x[#]", _num(absurd=1e3)),
        ("robot.bounds.y[#]", _num(absurd=1e3)),
        ("robot.bounds.theta_deg[#]", _num(absurd=1e6)),
        ("robot.bounds.theta[#]", _num(absurd=1e4)),
        ("robot.bounds.torso[#]", _num(absurd=10.0)),
        ("robot.initial", Rule("list", removable=True, null="any", empty="any", drop="valid")),
        ("robot.initial[#]", Rule("map", keys=("x", "y", "theta", "torso", "x_deg", "y_deg",
                                               "theta_deg", "torso_deg"),
                                  additions=(("z", 0.0, "invalid"),))),
        ("robot.initial[#].*", _num(absurd=1e6)),
        ("robot.error", Rule("map", keys=("x", "y", "theta", "x_deg", "y_deg", "theta_deg"),
                             removable=True, null="any",
                             additions=(("torso", 0.01, "invalid"), ("z", 0.01, "invalid")))),
        ("robot.error.x", _num(0, 1.0, absurd=1e3, bad=(-0.01,), delta=0.001)),
        ("robot.error.y", _num(0, 1.0, absurd=1e3, bad=(-0.01,), delta=0.001)),
        ("robot.error.theta_deg", _num(0, 90, absurd=1e5, bad=(-1.0,), delta=0.5)),
    ])


def robot_rules() -> list[tuple[Path_, Rule]]:
    joint = Rule("map", keys=("name", "origin", "axis", "hard", "soft"),
                 additions=(("limits", [0, 1], "invalid"), ("rpy", [0, 0, 0], "invalid"),
                            ("orign", [0, 0, 0], "invalid")))
    shape_keys = ("name", "link", "type", "center", "size", "from", "to", "radius")
    shape = Rule("map", keys=shape_keys, additions=(("centre", [0, 0, 0], "invalid"),
                                                    ("radius_m", 0.1, "invalid")))
    rows: list[tuple[str, Rule]] = [
        ("", Rule("map", keys=("name", "ik_backend", "base", "torso", "head", "arms"),
                  additions=(("legs", {}, "invalid"), ("arm", {}, "invalid")))),
        ("name", Rule("name", null="any")),
        ("ik_backend", Rule("enum", choices=("pr2_analytic", "ikfast"), null="any")),
        ("base", Rule("map", keys=("footprint_to_base_link", "collision"), required=True)),
        ("base.footprint_to_base_link", Rule("vec", n=3, null="any")),
        # the analytic IK assumes the PR2's geometry: a changed chain is no claim
        ("base.footprint_to_base_link[#]", _num(absurd=1e3)),
        ("torso", Rule("map", keys=("joint", "collision"), required=True)),
        ("torso.joint", Rule("map", keys=("name", "origin", "axis", "hard", "soft"),
                             required=True)),
        ("head", Rule("map", keys=("joints", "camera", "collision"), null="any")),
        ("head.camera", Rule("map", keys=("position", "fovy_deg"), null="any")),
        ("head.camera.position", Rule("vec", n=3)),
        ("head.camera.position[#]", _num(absurd=1e3, delta=0.001)),
        ("head.camera.fovy_deg", _num(0, 180, absurd=1e4, bad=(0.0, -55.0, 400.0), delta=1.0)),
        ("head.joints", Rule("list", empty="any", drop="any")),
        ("arms", Rule("map", keys=None, required=True, names=("left", "right"),
                      additions=(("middle", {"joints": []}, "invalid"),
                                 ("Left", {"joints": []}, "invalid")))),
        ("arms.*", Rule("map", keys=("tool_offset", "joints", "collision", "postures"),
                        additions=(("tool", [0, 0, 0], "invalid"),))),
        ("arms.*.tool_offset", Rule("vec", n=3, null="any")),
        ("arms.*.tool_offset[#]", _num(absurd=1e3)),
        ("arms.*.joints", Rule("list", required=True, empty="invalid", drop="any")),
        ("arms.*.postures", Rule("map", keys=None, free_keys=True, null="any",
                                 additions=(("bad_nan", [float("nan")] * 7, "invalid"),
                                            ("bad_short", [0.0] * 3, "invalid"),
                                            ("bad_text", "up", "invalid")))),
        ("arms.*.postures.*", Rule("vec", n=7)),
        ("arms.*.postures.*[#]", _num(absurd=1e4)),
    ]
    for prefix in ("torso.joint", "head.joints[#]", "arms.*.joints[#]"):
        if prefix != "torso.joint":
            rows.append((prefix, joint))
        rows += [
            (f"{prefix}.name", Rule("name", required=True)),
            (f"{prefix}.origin", Rule("vec", n=3, required=True)),
            (f"{prefix}.origin[#]", _num(absurd=1e3)),
            (f"{prefix}.axis", Rule("vec", n=3, required=True)),
            (f"{prefix}.axis[#]", _num(absurd=1e6)),
            (f"{prefix}.hard", Rule("pair", null="any")),
            (f"{prefix}.hard[#]", _num(absurd=1e4)),
            (f"{prefix}.soft", Rule("pair", null="any")),
            (f"{prefix}.soft[#]", _num(absurd=1e4)),
        ]
    for prefix in ("base.collision[#]", "torso.collision[#]", "head.collision[#]",
                   "arms.*.collision[#]"):
        rows += [
            (prefix, shape),
            (f"{prefix}.name", Rule("name", null="any")),
            (f"{prefix}.type", Rule("enum", required=True, choices=("box", "capsule",
                                                                    "sphere"))),
            (f"{prefix}.center", Rule("vec", n=3)),
            (f"{prefix}.center[#]", _num(absurd=1e3, delta=0.001)),
            (f"{prefix}.size", Rule("vec", n=3, required=True)),
            (f"{prefix}.size[#]", _num(0, 20, absurd=1e3, bad=(0.0, -0.1), delta=0.001)),
            (f"{prefix}.from", Rule("vec", n=3, required=True)),
            (f"{prefix}.from[#]", _num(absurd=1e3, delta=0.001)),
            (f"{prefix}.to", Rule("vec", n=3, required=True)),
            (f"{prefix}.to[#]", _num(absurd=1e3, delta=0.001)),
            (f"{prefix}.radius", _num(0, 20, required=True, absurd=1e3, bad=(0.0, -0.1),
                                      delta=0.001)),
        ]
    # every moving link needs a shape (its mass): dropping one is no claim
    rows += [("base.collision", Rule("list", empty="any", drop="any")),
             ("torso.collision", Rule("list", empty="any", drop="any")),
             ("head.collision", Rule("list", empty="any", drop="any")),
             ("arms.*.collision", Rule("list", empty="any", drop="any"))]
    return _table(rows)


def _config_rows(prefix: str) -> list[tuple[str, Rule]]:
    return [
        (f"{prefix}", Rule("list", required=True, empty="invalid", drop="any")),
        (f"{prefix}[#]", Rule("map", keys=("base", "torso", "bed", "furniture"),
                              additions=(("arm", "left", "invalid"),
                                         ("base_x", 1.0, "invalid")))),
        (f"{prefix}[#].base", Rule("map", keys=("x", "y", "theta"), required=True,
                                   additions=(("z", 0.0, "invalid"),))),
        (f"{prefix}[#].base.x", _num(0.3, 3.0, required=True, absurd=50.0, delta=0.01,
                                     room_checked=True)),
        (f"{prefix}[#].base.y", _num(-1.7, 1.7, required=True, absurd=50.0, delta=0.01,
                                     room_checked=True)),
        (f"{prefix}[#].base.theta", _num(-6.3, 6.3, required=True, absurd=1e3, delta=0.01,
                                         room_checked=True)),
        (f"{prefix}[#].torso", _num(0.0115, 0.3, required=True, absurd=5.0, bad=(-1.0,),
                                    delta=0.01, room_checked=True)),
        (f"{prefix}[#].bed", Rule("map", keys=("height", "head_rest_deg"), null="any")),
        (f"{prefix}[#].bed.height", _num(0.0, 0.25, required=True, absurd=5.0, bad=(-1.0,),
                                         delta=0.01, room_checked=True)),
        (f"{prefix}[#].bed.head_rest_deg", _num(0.0, 75.0, required=True, absurd=500.0,
                                                bad=(-90.0,), delta=1.0, room_checked=True)),
    ]


def _result_rows(prefix: str) -> list[tuple[str, Rule]]:
    p = f"{prefix}." if prefix else ""
    return [
        (f"{p}task", Rule("enum", required=True, choices=TASKS)),
        (f"{p}env", Rule("enum", required=True, choices=ROOMS)),
        (f"{p}task_source", Rule("enum", choices=TASKS, null="any")),
        (f"{p}env_source", Rule("enum", choices=ROOMS, null="any")),
        (f"{p}person", Rule("enum", choices=PEOPLE, null="any")),
        (f"{p}uncontrollable", Rule("map", keys=None, null="any",
                                    additions=(("person/zzz", 0.0, "invalid"),
                                               ("person/offset_x", float("nan"), "invalid"),
                                               ("person/offset_x", 50.0, "invalid")))),
        *_config_rows(f"{p}configs"),
    ]


def result_rules() -> list[tuple[Path_, Rule]]:
    return _table([
        # a file taskcentric writes, with many record-keeping fields: an extra one at the
        # top is no claim; inside a configuration it is corruption
        ("", Rule("map", keys=None, free_keys=True)),
        ("checksum", Rule("map", keys=("algorithm", "fields"), removable=True)),
        ("checksum.algorithm", Rule("enum", required=True, choices=("sha256",))),
        ("checksum.fields", Rule("map", keys=None, required=True)),
        ("checksum.fields.*", Rule("enum", choices=())),
        *_result_rows(""),
    ])


def _fv() -> float:
    from taskcentric.toc.lookup import FORMAT_VERSION

    return float(FORMAT_VERSION)


def lookup_rules() -> list[tuple[Path_, Rule]]:
    return _table([
        ("", Rule("map", keys=("format", "format_version", "version", "n_neighbors",
                               "feature_names", "meta", "problem", "bounds", "X", "results",
                               "checksum"),
                  additions=(("x", [], "invalid"), ("zzz_unknown", 1, "invalid")))),
        ("format", Rule("enum", required=True, choices=("taskcentric.config_lookup",))),
        ("format_version", _num(_fv(), _fv(), required=True, absurd=1e3,
                                bad=(_fv() + 1.0, _fv() - 1.0, 0.0, -1.0))),
        ("problem", ANY),
        ("bounds", Rule("map", keys=None, null="any")),
        ("bounds.*", Rule("pair")),
        ("bounds.*[#]", _num(absurd=1e3)),
        ("checksum", Rule("enum", choices=())),
        ("version", Rule("text", null="any")),
        ("n_neighbors", _num(1, 9, required=True, absurd=1e6, bad=(0.0, -1.0, 10.0, 1.5))),
        ("feature_names", Rule("list", required=True, empty="invalid", drop="invalid")),
        ("feature_names[#]", Rule("enum", choices=("person/offset_x", "person/offset_y",
                                                   "person/yaw"))),
        ("meta", ANY),
        ("X", Rule("list", required=True, empty="invalid", drop="invalid")),
        ("X[#]", Rule("vec", n=None)),
        ("X[#][#]", _num(-0.3, 0.3, absurd=1e3, delta=0.005)),
        ("results", Rule("list", required=True, empty="invalid", drop="invalid")),
        # each sample's result: the query answers with its configurations (checked); its
        # record-keeping fields (task, person...) are no claim
        ("results[#]", Rule("map", keys=None, free_keys=True)),
        *_config_rows("results[#].configs"),
    ])


RULES: dict[str, Callable[[], list[tuple[Path_, Rule]]]] = {
    "task": task_rules, "person": person_rules, "room": room_rules, "robot": robot_rules,
    "result": result_rules, "lookup": lookup_rules,
}


@cache
def rules(fmt: str) -> tuple[tuple[Path_, Rule], ...]:
    return tuple(RULES[fmt]())


def rule_at(fmt: str, path: Path_) -> Rule:
    for pattern, rule in rules(fmt):
        if _match(pattern, path):
            return rule
    return ANY


# ---------------------------------------------------------------------------- documents


@dataclass(frozen=True)
class Base:
    """A valid file to mutate: its format, a label, the parsed document and its syntax."""

    fmt: str
    label: str
    doc: Any = field(repr=False)
    syntax: str = "yaml"  # yaml | json
    text: str = field(default="", repr=False)
    # "recompute": a lookup whose checksum is recomputed after the change (its fields are
    # what is tested); "stale": left as it was (any change is refused); "signed": a result
    # written by write_result (a changed checked field is refused)
    checksum: str | None = None


@cache
def bases(fx: Fixtures) -> dict[str, list[Base]]:
    out: dict[str, list[Base]] = {}
    for fmt, names in (("task", TASKS), ("person", PEOPLE), ("room", ROOMS),
                       ("robot", ROBOTS)):
        out[fmt] = []
        for name in names:
            text = builtin_text(fmt, name)
            out[fmt].append(Base(fmt, name, yaml.safe_load(text), "yaml", text))
    signed = fx.signed_result.read_text()
    out["result"] = [Base("result", "result", json.loads(fx.result_text), "json",
                          fx.result_text),
                     Base("result", "chair_result", json.loads(fx.chair_result.read_text()),
                          "json", fx.chair_result.read_text()),
                     Base("result", "signed_result", json.loads(signed), "json", signed,
                          "signed")]
    out["lookup"] = [Base("lookup", "bed_lookup", json.loads(fx.lookup_text), "json",
                          fx.lookup_text, "recompute"),
                     Base("lookup", "chair_lookup", json.loads(fx.chair_lookup_text), "json",
                          fx.chair_lookup_text, "recompute"),
                     Base("lookup", "bed_lookup(stale checksum)", json.loads(fx.lookup_text),
                          "json", fx.lookup_text, "stale")]
    return out


def walk(doc: Any, path: Path_ = ()) -> list[tuple[Path_, Any]]:
    """Every node of a parsed document with its path (the root first)."""
    out = [(path, doc)]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += walk(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += walk(v, (*path, i))
    return out


def show_path(path: Path_) -> str:
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else str(p))
    return text or "<top level>"


def _set(doc: Any, path: Path_, value: Any) -> Any:
    doc = copy.deepcopy(doc)
    if not path:
        return value
    node = doc
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return doc


def _delete(doc: Any, path: Path_) -> Any:
    doc = copy.deepcopy(doc)
    node = doc
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]
    return doc


def _get(doc: Any, path: Path_) -> Any:
    node = doc
    for p in path:
        node = node[p]
    return node


def dump(doc: Any, syntax: str) -> bytes:
    if syntax == "json":
        return json.dumps(doc, indent=1).encode()
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=1000).encode()


# ---------------------------------------------------------------------------- mutations


@dataclass(frozen=True)
class Mutation:
    doc: Any
    expect: str
    note: str
    content: bytes | None = None  # raw bytes instead of dumping doc
    names: tuple[str, ...] = ()
    expect_loader: str | None = None  # when the loader alone may judge otherwise


HUGE_INT = int("9" * 401)
UNICODE = ("Füttern 🍲", "日本語の説明", "Ωμέγα", "emoji 🤖🦾", "tab\there")
TYPO_KEYS = ("zzz_unknown", "Name", "descripton", "quaternion", "goal", "bed/head_rst")


def _misspell(name: str, k: int) -> str:
    variants = [name[:-1], name + "x", name.upper(), name[1:], name.replace("_", "-"),
                name[0] + name[2:] if len(name) > 2 else name + "y"]
    return variants[k % len(variants)]


def _num_mutations(v: float, rule: Rule, draw: Any) -> tuple[Any, str, str]:
    """(new value, expect, note) for a number field."""
    options = ["nonfinite", "string", "numeric_string", "bool", "list", "dict", "null",
               "huge", "huge_int"]
    if rule.bad:
        options += ["bad", "bad"]
    if rule.delta is not None:
        options += ["delta", "delta", "delta"]
    if rule.absurd is not None:
        options.append("absurd")
    op = draw(st.sampled_from(options))
    if op == "nonfinite":
        x = draw(st.sampled_from([float("nan"), float("inf"), float("-inf")]))
        return x, "invalid", f"{x}"
    if op == "string":
        return draw(st.sampled_from(["abc", "", "🤖", "1..2"])), "invalid", "a string"
    if op == "numeric_string":
        return str(v), "invalid", "a number written as a string"
    if op == "bool":
        return True, "invalid", "a boolean"
    if op == "list":
        return [v], "invalid", "a list"
    if op == "dict":
        return {"value": v}, "invalid", "a mapping"
    if op == "null":  # an optional field left empty may mean "the default": no claim
        return None, "invalid" if rule.required else "any", "null"
    if op in ("huge", "absurd") and rule.absurd is not None:
        sign = draw(st.sampled_from([1.0, -1.0]))
        if op == "huge":
            x = sign * draw(st.sampled_from([1e300, 1.7e308, 1e30]))
        else:
            x = sign * rule.absurd * draw(st.floats(1.0, 1e3))
        return x, "invalid", f"absurd {x:g}"
    if op in ("huge", "absurd"):
        return 1e300, "any", "1e300"
    if op == "huge_int":
        return (HUGE_INT, "invalid" if rule.absurd is not None else "any",
                "a 401-digit integer")
    if op == "bad":
        x = draw(st.sampled_from(list(rule.bad)))
        return x, "invalid", f"{x:g} (outside the domain)"
    d = draw(st.floats(-rule.delta, rule.delta))  # type: ignore[arg-type]
    x = v + d
    ok = rule.lo <= x <= rule.hi
    return x, ("valid" if ok else "any"), f"{v!r} -> {x!r} (small change)"


def _claimed_nodes(base: Base) -> tuple[list, list]:
    nodes = walk(base.doc)
    claimed = [(p, n) for p, n in nodes if rule_at(base.fmt, p) is not ANY
               and not any(rule_at(base.fmt, p[:i]) is ANY for i in range(1, len(p)))]
    return nodes, claimed


@st.composite
def mutations(draw: Any, base: Base) -> Mutation:
    mu = draw(_mutations(base))
    return _after(base, mu)


def _after(base: Base, mu: Mutation) -> Mutation:
    """Apply the base's checksum mode to a field mutation."""
    if mu.content is not None or base.checksum is None or not isinstance(mu.doc, dict):
        return mu
    if base.checksum == "recompute":
        from taskcentric.toc import lookup

        if mu.doc.get("checksum") == base.doc.get("checksum"):
            doc = dict(mu.doc)
            doc["checksum"] = lookup._checksum(doc)
            return Mutation(doc, mu.expect, mu.note, expect_loader=mu.expect_loader)
        return Mutation(mu.doc, "invalid", mu.note + " (checksum changed)")
    if base.checksum == "stale":
        if mu.doc != base.doc:
            return Mutation(mu.doc, "invalid", mu.note + " (checksum not updated)")
        return mu
    # signed result: a change of a checked field (the checksum still there) is refused
    from taskcentric.toc.result import CHECKED_FIELDS

    if "checksum" in mu.doc and mu.doc.get("checksum") == base.doc.get("checksum"):
        changed = [f for f in CHECKED_FIELDS if mu.doc.get(f, _GONE) != base.doc.get(f, _GONE)]
        if changed:
            return Mutation(mu.doc, "invalid", mu.note + f" (checked field {changed[0]} "
                            "changed)")
    elif "checksum" in mu.doc:  # the checksum itself damaged
        return Mutation(mu.doc, "invalid" if mu.expect != "any" else "any", mu.note)
    return mu


_GONE = object()


@st.composite
def _mutations(draw: Any, base: Base) -> Mutation:
    nodes, claimed = _claimed_nodes(base)
    # mostly fields the rules say something about (a lookup's 'problem' is hundreds of nodes)
    pool = claimed if claimed and draw(st.integers(0, 9)) else nodes
    path, node = draw(st.sampled_from(pool))
    rule = rule_at(base.fmt, path)
    where = show_path(path)
    doc = base.doc

    def m(new_doc: Any, expect: str, note: str) -> Mutation:
        return Mutation(new_doc, expect, f"{base.label}: {where}: {note}")

    if isinstance(node, bool) or node is None:
        v = draw(st.sampled_from(["abc", 5, [1, 2]]))
        return m(_set(doc, path, v), "any" if rule.kind == "free" else "any",
                 f"{node!r} -> {v!r}")
    if rule.kind == "free":
        # no claim about what this field may hold; a wrong value must still not crash
        v = draw(st.sampled_from([None, "abc", float("nan"), [], {}, HUGE_INT, "🤖" * 50]))
        if path:
            return m(_set(doc, path, v), "any", f"-> {v!r}")
    if isinstance(node, int | float):
        if path and isinstance(path[-1], int):
            parent_rule = rule_at(base.fmt, path[:-1])
            if parent_rule.kind == "pair" and draw(st.integers(0, 3)) == 0:
                pair = _get(doc, path[:-1])
                if isinstance(pair, list) and len(pair) == 2 and pair[0] != pair[1]:
                    return Mutation(_set(doc, path[:-1], [pair[1], pair[0]]), "invalid",
                                    f"{base.label}: {show_path(path[:-1])}: lo > hi "
                                    f"{[pair[1], pair[0]]}")
        if rule.kind != "num":
            rule = Rule("num", absurd=None)
        v, expect, note = _num_mutations(float(node), rule, draw)
        loader_expect = None
        if rule.room_checked and expect == "invalid" and (
                note.startswith("absurd") or "outside the domain" in note):
            loader_expect = "any"  # read_result alone does not know the room's bounds
        if expect == "valid" and path and isinstance(path[-1], int):
            parent = _get(doc, path[:-1])
            parent_rule = rule_at(base.fmt, path[:-1])
            if parent_rule.kind == "pair":
                new = list(parent)
                new[path[-1]] = v
                expect = "valid" if new[0] < new[1] else "any"
        if isinstance(node, int) and not isinstance(node, bool) and expect == "valid":
            expect = "any"  # an int field given a float
        return Mutation(_set(doc, path, v), expect, f"{base.label}: {where}: {note}",
                        expect_loader=loader_expect)
    if isinstance(node, str):
        options = ["empty", "unicode", "number", "list", "dict", "null", "long"]
        if rule.kind == "enum":
            options += ["misspell", "misspell", "misspell"] + (
                ["other_choice"] if rule.choices else [])
        op = draw(st.sampled_from(options))
        kind = rule.kind
        if op == "empty":
            v, expect = "", {"enum": "invalid", "name": "invalid", "text": "any"}.get(kind, "any")
        elif op == "unicode":
            v = draw(st.sampled_from(UNICODE))
            expect = {"enum": "invalid", "name": "any", "text": "valid"}.get(kind, "any")
            if kind == "text" and "\t" in v:
                expect = "any"
        elif op == "number":
            v = draw(st.sampled_from([5, 0.5, -1]))
            expect = {"enum": "invalid"}.get(kind, "any")
        elif op in ("list", "dict"):
            v = [node] if op == "list" else {"name": node}
            expect = "invalid" if kind in ("enum", "name", "text") else "any"
        elif op == "null":
            v = None
            expect = "invalid" if rule.required else rule.null
        elif op == "long":
            v = node + "x" * draw(st.sampled_from([300, 20_000]))
            expect = "invalid" if kind == "enum" else "any"
        elif op == "misspell":
            v = _misspell(node, draw(st.integers(0, 10)))
            expect = "invalid" if v not in rule.choices else "any"
            if not rule.choices and v.lower() == node.lower():
                expect = "any"  # a hex digest in capitals is the same digest
        else:
            v = draw(st.sampled_from(rule.choices))
            expect = "valid" if v == node else "any"
        return m(_set(doc, path, v), expect, f"{node!r} -> {v!r}")
    if isinstance(node, dict):
        options = ["unknown_key", "remove", "scalar", "list", "null"]
        if rule.additions:
            options += ["add", "add", "add"]
        if rule.keys is None and not rule.free_keys and node:
            options += ["rename_entry"]
        op = draw(st.sampled_from(options))
        if op == "unknown_key" or (op == "remove" and not node):
            key = draw(st.sampled_from(TYPO_KEYS))
            if key in node:
                key = key + "_x"
            expect = "any" if rule.free_keys or rule.kind == "free" else "invalid"
            return m(_set(doc, path, {**node, key: 1.0}), expect, f"unknown key {key!r}")
        if op == "remove":
            key = draw(st.sampled_from(list(node)))
            sub = rule_at(base.fmt, (*path, key))
            expect = "invalid" if sub.required else ("valid" if sub.removable else "any")
            return Mutation(_delete(doc, (*path, key)), expect,
                            f"{base.label}: {show_path((*path, key))}: removed")
        if op == "scalar":
            v = draw(st.sampled_from([5, "abc", True]))
            return m(_set(doc, path, v), "any" if rule.kind == "free" else "invalid",
                     f"mapping -> {v!r}")
        if op == "list":
            return m(_set(doc, path, [node]), "any" if rule.kind == "free" else "invalid",
                     "mapping -> a list")
        if op == "null":
            if not path:
                return m(None, "invalid", "the whole document -> null")
            expect = "invalid" if rule.required else rule.null
            return m(_set(doc, path, None), expect if rule.kind != "free" else "any",
                     "mapping -> null")
        if op == "rename_entry":
            key = draw(st.sampled_from(list(node)))
            new = _misspell(str(key), draw(st.integers(0, 10)))
            if new in node or new in rule.names:
                return m(doc, "valid", "unchanged")
            renamed = {(new if k == key else k): v for k, v in node.items()}
            return m(_set(doc, path, renamed), "invalid", f"entry {key!r} renamed {new!r}")
        key, value, expect = draw(st.sampled_from(list(rule.additions)))
        if key in node and expect == "valid":
            if isinstance(node[key], dict) and isinstance(value, dict):
                value = {**node[key], **value}
            else:
                expect = "any"
        if key in node and expect == "invalid" and not isinstance(value, dict):
            expect = "any"
        if key in node and isinstance(node[key], dict) and isinstance(value, dict):
            value = {**node[key], **value}
        return m(_set(doc, path, {**node, key: value}), expect, f"added {key}: {value!r}")
    if isinstance(node, list):
        options = ["drop", "append", "empty", "scalar", "dict", "null", "duplicate"]
        op = draw(st.sampled_from(options))
        fixed = rule.kind in ("vec", "pair")
        if op == "drop" and node:
            i = draw(st.integers(0, len(node) - 1))
            new = node[:i] + node[i + 1:]
            expect = "invalid" if fixed else rule.drop
            if not new:
                expect = rule.empty if not fixed else "invalid"
            return m(_set(doc, path, new), expect, f"element {i} removed")
        if op in ("append", "duplicate") and node:
            new = node + [copy.deepcopy(node[-1])]
            expect = "invalid" if fixed else "any"
            return m(_set(doc, path, new), expect, "last element repeated")
        if op in ("empty", "drop", "append", "duplicate"):
            expect = "invalid" if fixed else rule.empty
            return m(_set(doc, path, []), expect if rule.kind != "free" else "any", "-> []")
        if op == "scalar":
            v = draw(st.sampled_from([5, "abc"]))
            return m(_set(doc, path, v), "invalid" if rule.kind != "free" else "any",
                     f"list -> {v!r}")
        if op == "dict":
            return m(_set(doc, path, {"a": node}), "invalid" if rule.kind != "free" else "any",
                     "list -> a mapping")
        expect = "invalid" if rule.required else rule.null
        return m(_set(doc, path, None), expect if rule.kind != "free" else "any", "list -> null")
    return m(doc, "valid", "unchanged")


# ---------------------------------------------------------------------------- whole files


def _bomb(levels: int = 9, width: int = 9) -> str:
    lines = ['a0: &a0 "lol"']
    for i in range(1, levels + 1):
        refs = ", ".join(f"*a{i - 1}" for _ in range(width))
        lines.append(f"a{i}: &a{i} [{refs}]")
    return "\n".join(lines) + "\n"


def whole_file_mutations(base: Base) -> list[tuple[str, bytes, str]]:
    """(note, bytes, expect) mutations of the file as text."""
    text = base.text
    raw = text.encode()
    out: list[tuple[str, bytes, str]] = []
    if base.syntax == "yaml":
        first = next(ln for ln in text.splitlines() if ln and not ln.startswith(("#", " ", "-")))
        key = first.split(":")[0]
        out += [
            (f"duplicated key {key!r}", (text + f"\n{first}\n").encode(), "invalid"),
            ("billion laughs in name",
             (_bomb() + text.replace(first, f"{key}: *a9", 1)).encode(), "invalid"),
            ("billion laughs, unused", (_bomb() + text).encode(), "invalid"),
            ("an anchor and an alias (benign)",
             ("x_anchor: &v 1\n" + text).encode(), "invalid"),
            ("nesting 10,000 deep", (text + "\nzzz_deep: " + "[" * 10_000 + "]" * 10_000
                                     + "\n").encode(), "invalid"),
            ("nesting 10,000 deep (maps)",
             (text + "\nzzz_deep: " + "{a: " * 10_000 + "1" + "}" * 10_000 + "\n").encode(),
             "invalid"),
            ("tabs for indentation", text.replace("  ", "\t").encode(),
             "any" if "  " in text else "valid"),
            ("a YAML !!python tag", (text + "\nzzz: !!python/object/apply:os.system [ls]\n"
                                     ).encode(), "invalid"),
            ("a 401-digit number", (text + "\nzzz_number: " + "9" * 401 + "\n").encode(),
             "invalid"),
            ("two documents", (text + "\n---\n" + text).encode(), "invalid"),
        ]
    else:
        key = next(iter(base.doc))
        out += [
            (f"duplicated key {key!r}",
             ("{" + json.dumps(key) + ": " + json.dumps(base.doc[key]) + ", " + text.lstrip()[1:]
              ).encode(), "invalid"),
            ("nesting 10,000 deep", (text.rstrip()[:-1] + ', "zzz_deep": ' + "[" * 10_000
                                     + "]" * 10_000 + "}").encode(), "invalid"),
            ("trailing garbage", (text + "\n}{]").encode(), "invalid"),
            ("JSON lines (two objects)", (text + "\n" + text).encode(), "invalid"),
        ]
    out += [
        ("empty file", b"", "invalid"),
        ("only whitespace", b"  \n\n\t\n", "invalid"),
        ("a list at the top", b"[1, 2, 3]\n", "invalid"),
        ("a scalar at the top", b"42\n", "invalid"),
        ("a string at the top", b'"hello"\n', "invalid"),
        ("null", b"null\n", "invalid"),
        ("non-UTF-8 bytes", raw.replace(b"e", b"\xe9", 1) if b"e" in raw else raw + b"\xff",
         "invalid"),
        ("latin-1 text at the end", raw + b"\n# caf\xe9\n" if base.syntax == "yaml"
         else raw + b"\xe9", "invalid"),
        ("UTF-16 encoded (with its BOM)", text.encode("utf-16"), "any"),
        ("binary garbage", bytes(range(256)) * 4, "invalid"),
        ("a NUL byte", raw[: len(raw) // 2] + b"\x00" + raw[len(raw) // 2:], "invalid"),
        ("truncated at half", raw[: len(raw) // 2], "invalid" if base.syntax == "json"
         else "any"),
        ("a UTF-8 BOM", b"\xef\xbb\xbf" + raw, "any"),
        ("CRLF line ends", text.replace("\n", "\r\n").encode(), "valid"),
        ("unchanged", raw, "valid"),
    ]
    return out


def fifty_mb(base: Base) -> bytes:
    """The file padded to 50 MB (a comment in YAML, a string field in JSON)."""
    raw = base.text.encode()
    if base.syntax == "yaml":
        return raw + (b"\n#" + b"x" * 1000) * 50_000
    return raw.rstrip()[:-1] + b', "zzz_pad": "' + b"x" * 50_000_000 + b'"}'


# ---------------------------------------------------------------------------- cases

# a cheap command that reads each format (valid -> exit 0 or the work seam)
COMMANDS: dict[str, tuple[str, ...]] = {
    "task": ("tasks", "show", FILE),
    "person": ("scene", "info", "--person-file", FILE, "--json"),
    "room": ("scene", "info", "--env-file", FILE, "--json"),
    "robot": ("fk", "--robot", FILE, "--q", "0.5,0.4,1.0,-1.0,0.0,-1.0,0.0", "--json"),
    "result": ("toc", "evaluate", "--result", FILE, "--trials", "3", "--json"),
    "lookup": ("toc", "query", "--lookup", FILE, "--person-x", "0.01", "--person-y", "-0.02",
               "--json"),
}
SUFFIX = {"task": ".yaml", "person": ".yaml", "room": ".yaml", "robot": ".yaml",
          "result": ".json", "lookup": ".json"}


def _case(fmt: str, mut: Mutation, via_cli: bool, syntax: str) -> Case:
    content = mut.content if mut.content is not None else dump(mut.doc, syntax)
    if len(mut.note) > 300:  # a 20,000-character value in the note helps no one
        mut = Mutation(mut.doc, mut.expect, mut.note[:297] + "...", mut.content, mut.names,
                       mut.expect_loader)
    if via_cli:
        return Case(f"via_cli:{fmt}", mut.expect, argv=COMMANDS[fmt], content=content,  # type: ignore[arg-type]
                    suffix=SUFFIX[fmt], names=mut.names, note=mut.note)
    return Case(f"load:{fmt}", mut.expect_loader or mut.expect, loader=fmt, content=content,
                suffix=SUFFIX[fmt], names=mut.names, note=mut.note)


def field_cases(fmt: str, fx: Fixtures, *, via_cli: bool) -> S:
    """Strategy of one-field mutations of the format's valid files."""
    bs = bases(fx)[fmt]
    return st.sampled_from(bs).flatmap(
        lambda b: mutations(b).map(lambda mu: _case(fmt, mu, via_cli, b.syntax)))


def whole_file_ids(fx: Fixtures) -> list[tuple[str, str]]:
    """(format, note) of every whole-file mutation, 50 MB ones included."""
    out = []
    for fmt, bs in bases(fx).items():
        out += [(fmt, note) for note, _, _ in whole_file_mutations(bs[0])]
        out.append((fmt, "50 MB"))
    return out


def whole_file_case(fx: Fixtures, fmt: str, note: str, *, via_cli: bool) -> Case:
    """One whole-file mutation (made when asked for: the 50 MB ones are large)."""
    b = bases(fx)[fmt][0]
    if note == "50 MB":
        content, expect = fifty_mb(b), "invalid"
    else:
        content, expect = next((c, e) for n, c, e in whole_file_mutations(b) if n == note)
    return _case(fmt, Mutation(None, expect, f"{b.label}: {note}", content=content), via_cli,
                 b.syntax)


FORMATS = tuple(RULES)


def case_suffix(fmt: str) -> str:
    return SUFFIX[fmt]


__all__ = ["FORMATS", "COMMANDS", "field_cases", "whole_file_ids", "whole_file_case",
           "rule_at", "walk", "bases", "Rule"]
