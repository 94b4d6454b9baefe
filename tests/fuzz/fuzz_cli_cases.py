"""Hypothesis strategies of command lines: every subcommand, every flag, good and bad values.

A command is a :class:`Command`: a base command line that is valid, and its
flags (:class:`Flag`), each with strategies of values that are valid, invalid
or of no claim (``any``) in the room the case is drawn for. :func:`command_cases`
draws one :class:`~fuzz_harness.Case`:

* ``valid``: every required flag and some optional ones with valid values;
* ``invalid``: one flag given a value outside its domain (a wrong type, a
  non-finite or absurd number, an empty or unicode string, a misspelt name, a
  path that is a folder or cannot be written...), the others valid;
* ``any``: one flag given a value this suite makes no claim about;
* structural: a required flag left out, an unknown flag, two options that
  exclude each other given together (``--env`` with ``--env-file``), a switch
  given a value, a flag given twice (``any``).

The domains follow the commands' help and the loaders' docstrings; where a
value is only a little outside a documented range the case is ``any``, so that
an ``invalid`` is always nonsense (30 rad of base heading, a query 50 m from the
sampled person, a torso of 5 m).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from fuzz_fixtures import PEOPLE, ROOMS, TASKS, Fixtures
from fuzz_harness import FILE, Case
from hypothesis import strategies as st

S = st.SearchStrategy
Ctx = Mapping[str, Any]
ValueFn = Callable[[Ctx], S] | None

_uniq = itertools.count()

# ---------------------------------------------------------------------------- value pools

NONFINITE = ("nan", "NaN", "inf", "-inf", "Infinity", "1e400", "-1e999", "9" * 401)
NOT_A_NUMBER = ("", " ", "abc", "1..2", "0x1p", "½", "🤖", "1,2,", "one", "--", "None",
                "true", "1e", "\u00a0", "1 2")
NOT_AN_INT = ("", "abc", "1.5", "1e3", "2.0", "🤖", "0x10", "None", " ", "½", "9" * 5000)
# (no NUL: a command line cannot hold one; "\udcff" is how Python shows a non-UTF-8 byte)
BAD_NAMES = ("", " ", "🤖", "bed;rm -rf", "..", "é", "\u200b", "a" * 300, "\udcff", "--",
             "-x", "/", "null", "None")


def fmt(x: float) -> str:
    return repr(float(x))


def floats(lo: float, hi: float) -> S:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False).map(fmt)


def ints(lo: int, hi: int) -> S:
    return st.integers(lo, hi).map(str)


def pick(*values: str) -> S:
    return st.sampled_from(values)


def misspell(names: Sequence[str]) -> S:
    """A name close to a valid one but not one of them (a typo)."""

    def typo(pair: tuple[str, int, str]) -> str:
        name, i, how = pair
        i = i % max(len(name), 1)
        if how == "drop":
            out = name[:i] + name[i + 1:]
        elif how == "swap" and len(name) > 1:
            j = min(i + 1, len(name) - 1)
            out = name[:i] + name[j] + name[i] + name[j + 1:] if i != j else name + "x"
        elif how == "upper":
            out = name.upper()
        else:
            out = name + "x"
        return out

    valid = set(names)
    return st.tuples(st.sampled_from(list(names)), st.integers(0, 30),
                     st.sampled_from(["drop", "swap", "upper", "add"])).map(typo).filter(
        lambda s: s not in valid and s.strip() != "")


def vector(parts: Sequence[S]) -> S:
    return st.tuples(*parts).map(lambda t: ",".join(t))


def bad_vector(n: int, good: S) -> S:
    """``n`` comma-separated numbers gone wrong: too few, too many, a NaN, a word."""
    few = st.lists(good, min_size=0, max_size=max(n - 1, 0)).map(",".join)
    many = st.lists(good, min_size=n + 1, max_size=n + 4).map(",".join)
    nonfinite = st.tuples(st.lists(good, min_size=n - 1, max_size=n - 1),
                          st.sampled_from(NONFINITE[:7]), st.integers(0, n - 1)).map(
        lambda t: ",".join(t[0][: t[2]] + [t[1]] + t[0][t[2]:]))
    word = st.tuples(st.lists(good, min_size=n - 1, max_size=n - 1),
                     st.sampled_from(("abc", "🤖", "1..2", "½", "x"))).map(
        lambda t: ",".join([t[1], *t[0]]))
    return st.one_of(few, many, nonfinite, word, pick(",", ",,,", "", " ", ";".join("1" * n)))


# ---------------------------------------------------------------------------- domain facts


@cache
def arm_limits(side: str) -> tuple[list[tuple[float, float]], list[tuple[float, float]] | None]:
    """Soft and hard limits of the PR2 arm's joints ([rad]; continuous -> None in hard)."""
    from taskcentric.models.robot import load_robot

    arm = load_robot("pr2").arm(side)
    soft = [(j.soft or (-math.pi, math.pi)) for j in arm.joints]
    hard = [j.hard for j in arm.joints]
    return soft, hard  # type: ignore[return-value]


@cache
def room_facts(env: str) -> dict[str, Any]:
    from taskcentric.models.room import load_room

    room = load_room(env)
    return {
        "robot": dict(room.robot.bounds),
        "params": {k: (p.role, p.bounds) for k, p in room.parameters.items()},
        "controllable": [k for k, p in room.parameters.items() if p.role == "controllable"],
        "uncontrollable": [k for k, p in room.parameters.items()
                           if p.role == "uncontrollable"],
        "fixed": [k for k, p in room.parameters.items() if p.role == "fixed"],
    }


def q_valid(side: str) -> S:
    soft, _ = arm_limits(side)
    return vector([floats(lo + 1e-3, hi - 1e-3) for lo, hi in soft])


def q_out_of_limits(side: str) -> S:
    """Seven joint values, one of a limited joint 0.2 rad or more beyond its hard limit."""
    soft, hard = arm_limits(side)
    limited = [i for i, h in enumerate(hard) if h is not None]

    def build(t: tuple[list[str], int, float, bool]) -> str:
        vals, k, beyond, above = t
        i = limited[k % len(limited)]
        lo, hi = hard[i]  # type: ignore[misc]
        vals = list(vals)
        vals[i] = fmt(hi + beyond if above else lo - beyond)
        return ",".join(vals)

    return st.tuples(st.tuples(*[floats(lo + 1e-3, hi - 1e-3) for lo, hi in soft]).map(list),
                     st.integers(0, 10), st.floats(0.2, 50.0), st.booleans()).map(build)


def subinterval(lo: float, hi: float, scale: float = 1.0) -> S:
    """``LO,HI`` inside ``[lo, hi]`` (times ``scale``, e.g. to degrees)."""
    return st.tuples(st.floats(0.0, 0.45), st.floats(0.55, 1.0)).map(
        lambda t: f"{fmt((lo + t[0] * (hi - lo)) * scale)},{fmt((lo + t[1] * (hi - lo)) * scale)}")


ANGULAR = ("base_theta", "bed/head_rest", "person/yaw", "person/neck_rotation")


def _controllable_bounds(env: str) -> dict[str, tuple[float, float]]:
    f = room_facts(env)
    out = {"base_x": f["robot"]["x"], "base_y": f["robot"]["y"],
           "base_theta": f["robot"]["theta"], "torso": f["robot"]["torso"]}
    for k in f["controllable"]:
        out[k] = f["params"][k][1]
    return out


def bound_valid(env: str, degrees: bool) -> S:
    b = _controllable_bounds(env)
    names = [k for k in b if (k in ANGULAR) == degrees]
    scale = 180.0 / math.pi if degrees else 1.0
    return st.sampled_from(names).flatmap(
        lambda k: subinterval(*b[k], scale=scale).map(lambda v: f"{k}={v}"))


def bound_invalid(env: str, degrees: bool) -> S:
    b = _controllable_bounds(env)
    f = room_facts(env)
    lin = [k for k in b if k not in ANGULAR]
    ang = [k for k in b if k in ANGULAR]
    not_controllable = [*f["uncontrollable"], *f["fixed"], "person/zzz", "bed/head_rst",
                        "base_z", "zzz", "torso_lift_joint", "wheelchair/height"]
    not_controllable = [k for k in not_controllable if k not in b]
    good = subinterval(0.0, 1.0)
    cases = [
        st.sampled_from(not_controllable).map(lambda k: f"{k}=0,0.1"),
        misspell(list(b)).map(lambda k: f"{k}=0,0.1"),
        st.sampled_from(list(b)).map(lambda k: f"{k}=0.2,0.1"),  # lo > hi
        st.sampled_from(list(b)).flatmap(
            lambda k: bad_vector(2, pick("0", "0.1")).map(lambda v: f"{k}={v}")),
        st.sampled_from(list(b)).map(lambda k: k),  # no '='
        st.sampled_from(list(b)).map(lambda k: f"{k}="),
        pick("=0,1", "", "=", ",", "  =1,2"),
        good.map(lambda v: f"={v}"),
    ]
    if degrees:
        # degrees on a linear parameter (the issue's --bound-deg base_x=30,100)
        cases.append(st.sampled_from(lin).map(lambda k: f"{k}=30,100"))
        # an angle far outside its room bounds (in degrees)
        cases.append(st.sampled_from(ang).flatmap(
            lambda k: st.floats(1000, 1e6).map(lambda hi: f"{k}=0,{fmt(hi)}")))
    else:
        # an angle given in degrees by mistake (taken as radians: 90 rad), a length far out
        cases.append(st.sampled_from(ang).map(lambda k: f"{k}=0,90"))
        cases.append(st.sampled_from(lin).flatmap(
            lambda k: st.floats(50, 1e300).map(lambda hi: f"{k}=-{fmt(hi)},{fmt(hi)}")))
    return st.one_of(*cases)


# ---------------------------------------------------------------------------- flags


@dataclass(frozen=True)
class Flag:
    """One option of a command and its value domains (functions of the case context).

    ``name`` None is a positional argument; ``switch`` a store_true flag.
    """

    name: str | None
    valid: ValueFn = None
    invalid: ValueFn = None
    any: ValueFn = None
    required: bool = False
    switch: bool = False
    names: tuple[str, ...] = ()  # what an error must mention (default: the flag)
    include: Callable[[Ctx], bool] | None = None  # given (valid) whenever this says so
    path: bool = False  # the value is a file or folder: an error may name it instead

    def mention(self) -> tuple[str, ...]:
        """What an error about this flag must say: the flag, or its name as a field
        (``--error-model`` -> ``error_model =``, as ``InvalidInputError`` prints it)."""
        names = self.names or ((self.name,) if self.name else ())
        fields = tuple(f"{n.lstrip('-')} =" for n in names if n.startswith("--"))
        fields += tuple(f"{n.lstrip('-').replace('-', '_')} =" for n in names
                        if n.startswith("--") and "-" in n[2:])
        return names + fields


@dataclass(frozen=True)
class Command:
    """A subcommand: its words, its flags, and context draws (the room, the arm...)."""

    suite: str
    words: tuple[str, ...]
    flags: tuple[Flag, ...]
    context: Callable[[], S] = lambda: st.just({})
    conflicts: tuple[tuple[str, str], ...] = ()  # options that exclude each other
    files: Mapping[str, bytes] = field(default_factory=dict)


def _argv_pair(flag: Flag, value: str, eq: bool) -> list[str]:
    if flag.switch:
        return [flag.name] if value == "" else [f"{flag.name}={value}"]  # type: ignore[list-item]
    if flag.name is None:
        return ["--", value] if value.startswith("-") else [value]
    if eq or value.startswith("-"):
        return [f"{flag.name}={value}"]
    return [flag.name, value]


@st.composite
def command_cases(draw: Any, cmd: Command) -> Case:
    ctx = draw(cmd.context())
    mode = draw(st.sampled_from(
        ["valid", "valid", "invalid", "invalid", "invalid", "invalid", "any", "structural"]))
    chosen: dict[int, tuple[str, str]] = {}  # flag index -> (value, kind)
    expect = "valid"
    names: tuple[str, ...] = ()
    note = ""
    extra: list[str] = []
    flags = list(cmd.flags)

    def valid_value(f: Flag) -> str:
        assert f.valid is not None
        return draw(f.valid(ctx))

    if mode == "invalid" and not any(f.invalid is not None for f in flags):
        mode = "structural"
    if mode == "invalid":
        idx = [i for i, f in enumerate(flags) if f.invalid is not None]
        i = draw(st.sampled_from(idx))
        chosen[i] = (draw(flags[i].invalid(ctx)), "invalid")  # type: ignore[misc]
        expect, names = "invalid", flags[i].mention()
        if flags[i].path and chosen[i][0].strip():
            names += (chosen[i][0],)
        note = f"{flags[i].name or 'positional'}: invalid value"
    elif mode == "any":
        idx = [i for i, f in enumerate(flags) if f.any is not None]
        if idx:
            i = draw(st.sampled_from(idx))
            chosen[i] = (draw(flags[i].any(ctx)), "any")  # type: ignore[misc]
            expect, names = "any", flags[i].mention()
            note = f"{flags[i].name}: value of no claim"
    skip: set[int] = set()
    by_name = {f.name: i for i, f in enumerate(flags)}
    if mode == "structural":
        kinds = ["unknown_flag"]
        if any(f.name and not f.switch and f.valid is not None for f in flags):
            kinds.append("twice")
        if any(f.required for f in flags):
            kinds.append("drop_required")
        if cmd.conflicts:
            kinds += ["conflict", "conflict"]
        if any(f.switch for f in flags):
            kinds.append("switch_value")
        kind = draw(st.sampled_from(kinds))
        note = kind
        if kind == "drop_required":
            req = [i for i, f in enumerate(flags) if f.required]
            i = draw(st.sampled_from(req))
            skip.add(i)
            partner = [by_name[b if a == flags[i].name else a] for a, b in cmd.conflicts
                       if flags[i].name in (a, b)]
            skip.update(partner)  # --task left out: and no --task-file instead
            expect, names = "invalid", flags[i].mention() or ("required",)
        elif kind == "unknown_flag":
            extra = [draw(pick("--bogus", "--Torso", "--jsn", "--öut", "--=", "-z", "--q-x"))]
            expect, names = "invalid", (extra[0].split("=")[0], "unrecognized")
        elif kind == "conflict":
            a, b = draw(st.sampled_from(list(cmd.conflicts)))
            fa = next(i for i, f in enumerate(flags) if f.name == a)
            fb = next(i for i, f in enumerate(flags) if f.name == b)
            chosen[fa] = (valid_value(flags[fa]), "valid")
            chosen[fb] = (valid_value(flags[fb]), "valid")
            expect, names = "invalid", (a, b)
            note = f"conflict: {a} with {b}"
        elif kind == "switch_value":
            sw = [i for i, f in enumerate(flags) if f.switch]
            i = draw(st.sampled_from(sw))
            chosen[i] = (draw(pick("1", "yes", "false", "")), "invalid")
            if chosen[i][0] == "":
                chosen[i] = ("1", "invalid")
            expect, names = "invalid", flags[i].mention()
        else:  # a flag given twice with valid values: argparse keeps the last (no claim)
            twice = [i for i, f in enumerate(flags)
                     if f.name and not f.switch and f.valid is not None]
            i = draw(st.sampled_from(twice))
            extra = _argv_pair(flags[i], valid_value(flags[i]), eq=True)
            expect, names = "any", flags[i].mention()
            note = f"{flags[i].name} given twice"
    # of a pair of options that exclude each other (and say nothing of when to be
    # given), at most one is given in a case that is not about the conflict
    excluded: set[int] = set()
    for a, b in cmd.conflicts:
        ia, ib = by_name[a], by_name[b]
        if ia in chosen or ib in chosen:
            continue
        if ia in skip or ib in skip:
            continue
        if flags[ia].include is None and flags[ib].include is None:
            # one of a pair with a required member is always given (--task or --task-file)
            options = [ia, ib] if flags[ia].required or flags[ib].required else [None, ia, ib]
            keep = draw(st.sampled_from(options))
            excluded |= {ia, ib} - {keep}
            if keep is not None:
                chosen[keep] = (valid_value(flags[keep]), "valid")
    argv = list(cmd.words)
    for i, f in enumerate(flags):
        if i in skip or i in excluded:
            continue
        if i in chosen:
            value = chosen[i][0]
        elif (f.required and by_name.get(_other(cmd, f.name)) not in chosen) or (
                f.include is not None and f.include(ctx)):
            value = valid_value(f)
        elif f.include is None and f.valid is not None and draw(st.integers(0, 9)) < 3:
            value = valid_value(f)
        else:
            continue
        argv += _argv_pair(f, value, eq=draw(st.booleans()))
    argv += extra
    return Case(suite=cmd.suite, expect=expect, argv=tuple(argv), names=names, note=note)


# ---------------------------------------------------------------------------- the commands


def _fresh(prefix: str, suffix: str = "") -> S:
    """A new path in the case's cwd (the workspace), unique per draw."""
    return st.builds(lambda: f"{prefix}{next(_uniq)}{suffix}")


def _unwritable_dirs(fx: Fixtures) -> S:
    return pick("/proc/taskcentric_fuzz/out", str(fx.plain_file), str(fx.plain_file) + "/sub",
                "/proc/self/taskcentric")


def _unwritable_files(fx: Fixtures, suffix: str) -> S:
    return pick(f"/proc/taskcentric_fuzz/x{suffix}", str(fx.folder),
                str(fx.plain_file) + f"/x{suffix}", f"/proc/self/x{suffix}", "", " ")


def file_flag(name: str, valid_paths: Sequence[str], fx: Fixtures, *,
              builtin: Sequence[str] = (), wrong: Sequence[str] = (), required: bool = False,
              unknown_names: bool = True) -> Flag:
    """A flag naming a built-in or a file; invalid: missing files, folders, wrong files."""
    bad = [str(fx.folder), str(fx.root / "no_such_file.yaml"), "", " ", *wrong,
           str(fx.root / "no_such_dir") + "/x.yaml"]
    invalid = st.one_of(pick(*bad), *([misspell(builtin)] if builtin and unknown_names else []),
                        *([pick(*BAD_NAMES)] if unknown_names else []))
    return Flag(name, valid=lambda c: pick(*valid_paths, *builtin), invalid=lambda c: invalid,
                required=required, path=True)


def commands(fx: Fixtures) -> list[Command]:
    """Every subcommand with its flags (the paths of ``fx`` as the valid files)."""
    torso = Flag("--torso", valid=lambda c: floats(0.0, 0.3),
                 invalid=lambda c: st.one_of(pick(*NONFINITE, *NOT_A_NUMBER),
                                             floats(0.5, 1e300), floats(-1e300, -0.05)),
                 any=lambda c: floats(0.3, 0.34))
    arm = Flag("--arm", names=("--arm", "arm"), valid=lambda c: st.just(c["arm"]),
               invalid=lambda c: st.one_of(misspell(["left", "right"]), pick(*BAD_NAMES)))
    robot = dataclasses.replace(
        file_flag("--robot", [str(fx.robot_file)], fx, builtin=["pr2"],
                  wrong=[str(fx.result), str(fx.task_file), str(fx.plain_file)]),
        names=("--robot", "robot"))
    json_flag = Flag("--json", valid=lambda c: st.just(""), switch=True)

    def arm_ctx() -> S:
        return st.sampled_from(["left", "right"]).map(lambda a: {"arm": a})

    # --q is drawn for the context's arm, so --arm is always given
    fk_arm = dataclasses.replace(arm, include=lambda c: True)
    fk = Command("cli:fk", ("fk",), (
        Flag("--q", valid=lambda c: q_valid(c["arm"]), required=True,
             invalid=lambda c: st.one_of(q_out_of_limits(c["arm"]),
                                         bad_vector(7, floats(-0.3, -0.2)))),
        torso, robot, json_flag, fk_arm), context=arm_ctx)

    num = floats(-1.5, 1.5)
    ik = Command("cli:ik", ("ik",), (
        Flag("--position", valid=lambda c: vector([num, num, num]), required=True,
             invalid=lambda c: bad_vector(3, num),
             any=lambda c: vector([floats(-1e300, 1e300)] * 3)),
        Flag("--quaternion", required=True,
             valid=lambda c: vector([floats(-1, 1)] * 4).filter(
                 lambda s: sum(float(v) ** 2 for v in s.split(",")) > 0.01),
             invalid=lambda c: st.one_of(pick("0,0,0,0", "0.0,0,-0,0", "1e-300,0,0,0"),
                                         bad_vector(4, floats(-1, 1)))),
        Flag("--step", valid=lambda c: floats(0.05, 1.0),
             invalid=lambda c: st.one_of(pick(*NONFINITE, *NOT_A_NUMBER, "0", "-0.1", "0.0"),
                                         floats(1.5, 1e300), floats(-1e300, -1e-9)),
             any=lambda c: floats(1e-9, 1e-4)),
        Flag("--backend", valid=lambda c: pick("analytic", "ikfast"),
             invalid=lambda c: st.one_of(misspell(["analytic", "ikfast"]), pick(*BAD_NAMES))),
        torso, robot, json_flag, arm), context=arm_ctx)

    task_names = st.sampled_from(TASKS)
    tasks_show = Command("cli:tasks_show", ("tasks", "show"), (
        Flag(None, path=True, valid=lambda c: st.one_of(task_names, st.just(str(fx.task_file))),
             invalid=lambda c: st.one_of(
                 misspell(TASKS), pick(*[b for b in BAD_NAMES if b not in ("..",)]),
                 pick(str(fx.folder), str(fx.root / "nope.yaml"), str(fx.plain_file),
                      str(fx.result), str(fx.person_file), str(fx.room_file))),
             required=True, names=("task",)),))
    tasks_list = Command("cli:tasks_list", ("tasks", "list"), (json_flag,))
    rooms_list = Command("cli:rooms_list", ("rooms", "list"), ())

    def env_ctx(envs: Sequence[str] = ROOMS) -> Callable[[], S]:
        """The room (by name, or bed by --env-file) and the person (by name or file)."""
        return lambda: st.tuples(st.sampled_from([*envs, "file"]), st.booleans()).map(
            lambda t: {"env": "bed" if t[0] == "file" else t[0], "env_file": t[0] == "file",
                       "person_file": t[1]})

    env = Flag("--env", valid=lambda c: st.just(c["env"]),
               invalid=lambda c: st.one_of(misspell(ROOMS), pick(*BAD_NAMES),
                                           pick(str(fx.folder), str(fx.root / "nope.yaml"))),
               include=lambda c: not c.get("env_file"), names=("--env", "--env-file", "room"))
    env_file = dataclasses.replace(
        file_flag("--env-file", [str(fx.room_file)], fx,
                  wrong=[str(fx.task_file), str(fx.person_file), str(fx.plain_file),
                         str(fx.result)], unknown_names=False),
        include=lambda c: bool(c.get("env_file")), names=("--env-file", "--env"))
    person = Flag("--person", valid=lambda c: st.sampled_from(PEOPLE),
                  invalid=lambda c: st.one_of(misspell(PEOPLE), pick(*BAD_NAMES)),
                  include=lambda c: not c.get("person_file"),
                  names=("--person", "--person-file", "person"))
    person_file = dataclasses.replace(
        file_flag("--person-file", [str(fx.person_file)], fx,
                  wrong=[str(fx.task_file), str(fx.room_file), str(fx.plain_file)],
                  unknown_names=False),
        include=lambda c: bool(c.get("person_file")), names=("--person-file", "--person"))
    variant = Flag("--variant", valid=lambda c: pick("optimization", "exact"),
                   invalid=lambda c: st.one_of(misspell(["optimization", "exact"]),
                                               pick(*BAD_NAMES)))
    room_person = (env, env_file, person, person_file, robot, variant)
    room_conflicts = (("--env", "--env-file"), ("--person", "--person-file"))
    scene_info = Command("cli:scene_info", ("scene", "info"), (*room_person, json_flag),
                         context=env_ctx(), conflicts=room_conflicts)

    def base_valid(c: Ctx) -> S:
        r = room_facts(c["env"])["robot"]
        lo, hi = r["theta"]
        return vector([floats(*r["x"]), floats(*r["y"]),
                       floats(max(lo, -math.pi), min(hi, math.pi))])

    def set_valid(c: Ctx) -> S:
        f = room_facts(c["env"])
        names = [k for k in f["controllable"] if "/" in k]  # a fixed one stays fixed
        if not names:
            return st.nothing()
        return st.sampled_from(names).flatmap(
            lambda k: floats(*f["params"][k][1]).map(lambda v: f"{k}={v}"))

    def set_invalid(c: Ctx) -> S:
        f = room_facts(c["env"])
        joints = [k for k in f["params"] if "/" in k and not k.startswith("person/")]
        return st.one_of(
            pick("bed/head_rst=0.6", "bed/zzz=0.1", "zzz=1", "person/zzz=0.1", "=0.1", "",
                 "bed/head_rest", "bed/head_rest=", "wall/height=0.1"),
            *([st.sampled_from(joints).flatmap(lambda k: st.one_of(
                pick(*NONFINITE[:7], "abc", "🤖", "0,1").map(lambda v: f"{k}={v}"),
                floats(5.0, 1e300).map(lambda v: f"{k}={v}"))) ] if joints else []),
            *([] if "bed/height" in f["params"] else [pick("bed/height=0.1",
                                                           "bed/head_rest=0.5")]),
        )

    task = Flag("--task", names=("--task", "task"), valid=lambda c: task_names,
                invalid=lambda c: st.one_of(misspell(TASKS), pick(*BAD_NAMES)))
    task_file = file_flag("--task-file", [str(fx.task_file)], fx,
                          wrong=[str(fx.person_file), str(fx.room_file), str(fx.plain_file),
                                 str(fx.result)], unknown_names=False)
    size = lambda c: ints(16, 96)  # noqa: E731 - small images: the fake renderer still saves
    bad_size = lambda c: st.one_of(pick(*NOT_AN_INT, "0", "-1", "8", "15"),  # noqa: E731
                                   ints(5000, 10**12), ints(-10**12, 0))
    render = Command("cli:scene_render", ("scene", "render"), (
        *room_person, task, task_file,
        Flag("--base", valid=base_valid,
             invalid=lambda c: st.one_of(
                 bad_vector(3, floats(0.5, 1.0)),
                 vector([floats(100, 1e300), floats(-1, 1), floats(-1, 1)]),
                 vector([floats(0.5, 1.0), floats(-1e300, -100), floats(-1, 1)]))),
        torso,
        Flag("--set", valid=set_valid, invalid=set_invalid),
        Flag("--width", valid=size, invalid=bad_size, include=lambda c: True),
        Flag("--height", valid=size, invalid=bad_size, include=lambda c: True),
        Flag("--out", path=True,
             valid=lambda c: st.one_of(_fresh("img_", ".png"), _fresh("bild_ü_", ".png")),
             invalid=lambda c: _unwritable_files(fx, ".png"),
             any=lambda c: _fresh("no_such_dir_", "/x.png"), required=True),
    ), context=env_ctx(), conflicts=(*room_conflicts, ("--task", "--task-file")))

    toc_ctx = env_ctx(["bed", "bed_no_wall", "wheelchair", "bedroom_home"])

    seed = Flag("--seed", valid=lambda c: ints(0, 10**6 - 1),
                invalid=lambda c: st.one_of(pick(*NOT_AN_INT), ints(-10**20, -1)),
                any=lambda c: ints(10**6, 10**30))
    max_configs = Flag("--max-configs", valid=lambda c: pick("1", "2"),
                       invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "0", "3", "-1"),
                                                   ints(3, 10**9)))
    method = Flag("--method", valid=lambda c: pick("toc", "toc_robust"),
                  invalid=lambda c: st.one_of(misspell(["toc", "toc_robust"]), pick(*BAD_NAMES),
                                              pick("ik", "capability_map")))
    budget = Flag("--budget", valid=lambda c: pick("quick", "paper"),
                  invalid=lambda c: st.one_of(misspell(["quick", "paper"]), pick(*BAD_NAMES)))
    out_dir = Flag("--out", path=True,
                   valid=lambda c: st.one_of(_fresh("run_"), st.just(str(fx.folder)),
                                             _fresh("ergebnis_ü_")),
                   invalid=lambda c: st.one_of(_unwritable_dirs(fx), pick("", " ")),
                   required=True)
    task_args = (task, task_file, env, env_file, person, person_file, budget, max_configs,
                 seed, method)
    task_conflicts = (("--task", "--task-file"), *room_conflicts)
    optimize = Command("cli:toc_optimize", ("toc", "optimize", "--quiet", "--no-figures"), (
        *task_args,
        Flag("--arm", valid=lambda c: pick("left", "right"),
             invalid=lambda c: st.one_of(misspell(["left", "right"]), pick(*BAD_NAMES))),
        Flag("--bound", valid=lambda c: bound_valid(c["env"], False),
             invalid=lambda c: bound_invalid(c["env"], False)),
        Flag("--bound-deg", valid=lambda c: bound_valid(c["env"], True),
             invalid=lambda c: bound_invalid(c["env"], True)),
        Flag("--robust-samples", valid=lambda c: ints(2, 64),
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "1", "0"), ints(-10**9, 1)),
             any=lambda c: ints(10**4, 10**12)),
        Flag("--error-model", valid=lambda c: pick("dissertation", "original_code"),
             invalid=lambda c: st.one_of(misspell(["dissertation", "original_code"]),
                                         pick(*BAD_NAMES))),
        Flag("--effort", valid=lambda c: pick("standard", "thorough"),
             invalid=lambda c: st.one_of(misspell(["standard", "thorough"]), pick(*BAD_NAMES))),
        out_dir,
    ), context=toc_ctx, conflicts=task_conflicts)

    trials = Flag("--trials", valid=lambda c: ints(1, 500),
                  invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "0"), ints(-10**12, 0)),
                  any=lambda c: ints(10**6, 10**15))
    result_flag = file_flag("--result", [str(fx.result), str(fx.chair_result)], fx,
                            wrong=[str(fx.lookup), str(fx.task_file), str(fx.plain_file),
                                   str(fx.store)], required=True, unknown_names=False)
    evaluate = Command("cli:toc_evaluate", ("toc", "evaluate"), (
        result_flag, trials,
        Flag("--seed", valid=lambda c: ints(0, 2**31 - 1),
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT), ints(-10**20, -1)),
             any=lambda c: ints(2**32, 10**40)),
        Flag("--error-model", valid=lambda c: pick("dissertation", "original_code"),
             invalid=lambda c: st.one_of(misspell(["dissertation", "original_code"]),
                                         pick(*BAD_NAMES))),
        json_flag))

    env_pairs = [f"{a},{b}" for a, b in itertools.permutations(
        ["bed", "bed_no_wall", "wheelchair", "bed_fixed"], 2)]
    compare_task_args = tuple(f for f in task_args if f.name not in ("--env", "--env-file"))
    compare = Command("cli:toc_compare", ("toc", "compare"), (
        *compare_task_args,
        Flag("--envs", valid=lambda c: st.sampled_from(env_pairs),
             invalid=lambda c: st.one_of(
                 pick("", ",", ",,", "bed", "bed,", ",bed", " , ", "🤖,bed"),
                 misspell(ROOMS).map(lambda r: f"bed,{r}"),
                 misspell(ROOMS).map(lambda r: f"{r},bed_no_wall")),
             any=lambda c: pick("bed,bed", "bed, bed_no_wall", "bed,bed_no_wall,wheelchair")),
        trials, out_dir,
    ), conflicts=(("--task", "--task-file"), ("--person", "--person-file")))

    def store_valid(c: Ctx) -> S:
        return _fresh("store_", ".sqlite")

    build = Command("cli:toc_build", ("toc", "build"), (
        Flag("--task", names=("--task", "task"), valid=lambda c: task_names, required=True,
             invalid=lambda c: st.one_of(misspell(TASKS), pick(*BAD_NAMES))),
        task_file,
        Flag("--env", names=("--env", "room"), path=True,
             valid=lambda c: st.one_of(st.sampled_from(["bed", "wheelchair",
                                                                 "bed_no_wall"]),
                                                st.just(str(fx.room_file))),
             invalid=lambda c: st.one_of(misspell(ROOMS), pick(*BAD_NAMES),
                                         pick(str(fx.folder), str(fx.task_file)))),
        person, person_file,
        Flag("--samples", valid=lambda c: ints(1, 50), required=True,
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "0"), ints(-10**12, 0),
                                         ints(10**9, 10**30)),
             any=lambda c: ints(10**4, 10**9 - 1)),
        Flag("--store", valid=store_valid, required=True, path=True,
             invalid=lambda c: st.one_of(
                 pick(str(fx.folder), str(fx.plain_file), str(fx.lookup), str(fx.result),
                      "", " ", "/proc/taskcentric_fuzz/s.sqlite",
                      str(fx.plain_file) + "/s.sqlite"))),
        budget,
        Flag("--max-configs", valid=lambda c: pick("1", "2"),
             invalid=lambda c: pick(*NOT_AN_INT, "0", "3", "-1")),
        seed, method,
        Flag("--workers", valid=lambda c: ints(1, 4),
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "0"), ints(-10**9, 0))),
        Flag("--scheduler", invalid=lambda c: pick("", "nonsense", "localhost", "🤖", " "),
             any=lambda c: pick("tcp://127.0.0.1:1")),
        Flag("--out", path=True, valid=lambda c: _fresh("lookup_", ".json"), required=True,
             invalid=lambda c: _unwritable_files(fx, ".json")),
    ), conflicts=(("--task", "--task-file"), ("--person", "--person-file"),
                  ("--workers", "--scheduler")))
    # --workers with --scheduler is argparse's mutually exclusive group: give --scheduler a
    # valid-looking value only inside that conflict
    build = _with_valid(build, "--scheduler", lambda c: pick("tcp://127.0.0.1:8786"))

    def lookup_ctx() -> S:
        return st.sampled_from([("bed", str(fx.lookup)), ("wheelchair", str(fx.chair_lookup))]
                               ).map(lambda t: {"env": t[0], "lookup": t[1]})

    inside = floats(-0.15, 0.15)
    far = st.one_of(floats(1.0, 1e300), floats(-1e300, -1.0))
    person_xy = lambda name: Flag(  # noqa: E731
        name, valid=lambda c: inside, required=True,
        invalid=lambda c: st.one_of(pick(*NONFINITE, *NOT_A_NUMBER), far, pick("50", "-50")),
        any=lambda c: st.one_of(floats(0.15, 1.0), floats(-1.0, -0.15)))

    def yaw_valid(c: Ctx) -> S:
        return floats(-15, 15) if c["env"] == "wheelchair" else st.nothing()

    def yaw_invalid(c: Ctx) -> S:
        if c["env"] == "wheelchair":
            return st.one_of(pick(*NONFINITE, *NOT_A_NUMBER), floats(200, 1e300),
                             floats(-1e300, -200))
        return st.one_of(floats(-15, 15), pick(*NONFINITE))  # a bed lookup has no yaw

    query = Command("cli:toc_query", ("toc", "query"), (
        Flag("--lookup", valid=lambda c: st.just(c["lookup"]), required=True, path=True,
             invalid=lambda c: pick(str(fx.folder), str(fx.result), str(fx.task_file),
                                    str(fx.plain_file), str(fx.store), "", " ",
                                    str(fx.root / "nope.json"))),
        person_xy("--person-x"), person_xy("--person-y"),
        Flag("--person-yaw-deg", valid=yaw_valid, invalid=yaw_invalid,
             any=lambda c: floats(16, 90) if c["env"] == "wheelchair" else st.nothing()),
        json_flag), context=lookup_ctx)

    study_tasks = ["wiping_mouth", "feeding", "shaving", "scratching_knee_left"]
    from taskcentric.evaluation.methods import METHODS

    reproduce = Command("cli:reproduce_chapter2", ("reproduce", "chapter2"), (
        Flag("--budget", valid=lambda c: pick("quick", "paper"),
             invalid=lambda c: st.one_of(misspell(["quick", "paper"]), pick(*BAD_NAMES))),
        Flag("--tasks", valid=lambda c: st.lists(st.sampled_from(study_tasks), min_size=1,
                                                 max_size=3, unique=True).map(",".join),
             invalid=lambda c: st.one_of(pick("", ",", ",,", " "), misspell(TASKS),
                                         misspell(TASKS).map(lambda t: f"shaving,{t}"))),
        Flag("--envs", valid=lambda c: pick("bed", "wheelchair", "bed,wheelchair"),
             invalid=lambda c: st.one_of(pick("", ",", " ", ",,"), misspell(ROOMS),
                                         misspell(ROOMS).map(lambda r: f"bed,{r}"))),
        Flag("--methods", valid=lambda c: st.lists(
            st.sampled_from([m for m in METHODS if m != "toc"]), max_size=3, unique=True
        ).map(lambda ms: ",".join(["toc", *ms])),
             invalid=lambda c: st.one_of(pick("", ",", " ", "ik", "ik,capability_map"),
                                         misspell(METHODS).map(lambda m: f"toc,{m}"))),
        Flag("--trials", valid=lambda c: ints(1, 500),
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "0"), ints(-10**12, 0))),
        Flag("--seed", valid=lambda c: ints(0, 10**6 - 1),
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT), ints(-10**20, -1))),
        Flag("--workers", valid=lambda c: ints(1, 4),
             invalid=lambda c: st.one_of(pick(*NOT_AN_INT, "0"), ints(-10**9, 0))),
        Flag("--scheduler", invalid=lambda c: pick("", "nonsense", "🤖", " ")),
        Flag("--out", path=True, valid=lambda c: _fresh("study_"), required=True,
             invalid=lambda c: st.one_of(_unwritable_dirs(fx), pick("", " "))),
    ))
    return [fk, ik, tasks_show, tasks_list, rooms_list, scene_info, render, optimize,
            evaluate, compare, build, query, reproduce]


def _other(cmd: Command, name: str | None) -> str | None:
    """The option ``name`` excludes, if any."""
    for a, b in cmd.conflicts:
        if name in (a, b):
            return b if name == a else a
    return None


def _with_valid(cmd: Command, name: str, valid: ValueFn) -> Command:
    flags = tuple(dataclasses.replace(f, valid=valid) if f.name == name else f
                  for f in cmd.flags)
    return Command(cmd.suite, cmd.words, flags, cmd.context, cmd.conflicts, cmd.files)


# ---------------------------------------------------------------------------- global


def global_cases() -> S:
    """The top level: no command, unknown commands, --help, --version."""
    valid = [("--version",), ("--help",), ("toc", "--help"), ("fk", "--help"),
             ("scene", "render", "--help"), ("reproduce", "chapter2", "--help")]
    invalid = [(), ("bogus",), ("toc",), ("scene",), ("tasks",), ("rooms",), ("reproduce",),
               ("fk",), ("ik",), ("toc", "bogus"), ("--bogus",), ("",), ("🤖",), ("-",),
               ("tasks", "show"), ("toc", "query"), ("toc", "evaluate"), ("scene", "render"),
               ("tasks", "list", "extra"), ("rooms", "list", "--json")]
    return st.one_of(
        st.sampled_from(valid).map(lambda a: Case("cli:global", "valid", a, note="top level")),
        st.sampled_from(invalid).map(lambda a: Case("cli:global", "invalid", a,
                                                    note="top level")),
    )


def cli_strategies(fx: Fixtures) -> dict[str, S]:
    """Suite name -> strategy of cases, for every subcommand and the top level."""
    out = {c.suite: command_cases(c) for c in commands(fx)}
    out["cli:global"] = global_cases()
    return out


FILE_PLACEHOLDER = FILE
