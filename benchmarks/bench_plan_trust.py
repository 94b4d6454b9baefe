"""Edited plans and impossible ranges of motion through the real CLI (issue 21: 100 % refused
with exit 2, the field named).

    python benchmarks/bench_plan_trust.py [--json docs/benchmarks/plan_trust.json]

1. controls, each must exit 0: ``taskcentric dressing plan --participant participant3
   --budget quick`` (a fresh plan, with its ``made_for`` record) and ``dressing
   simulate`` of it (one trial); ``dressing simulate`` of the base plan as written;
2. every edited copy of the base plan (the issue's probes and their neighbours:
   another participant's name, a changed participant file, poses outside the range
   of motion, plans marked infeasible, the base on the person, the torso at -5 m,
   waypoints 1e12 m away, a subtask repeated 50 times, 401-digit integers,
   overflowing quaternions, a plan without ``made_for``...) through
   ``dressing simulate``: each must end with exit 2 and name its field;
3. every participant file whose range of motion leaves no feasible pose
   (``min: 60, max: -60`` on the upper arm's elevation, an elbow minimum of
   170 deg, ...) through ``dressing plan`` (the paper budget's grid): each must end
   with exit 2 naming the rules, and leave no folder.

The base plan is participant0's committed Chapter 4 plan (paper budget, feasible: the
quick budget's plan for participant0 is marked infeasible, and is refused as such), bound
as ``dressing plan`` binds the plans it writes (:func:`taskcentric.dressing.plan_file.bind`;
the committed plans predate the record): both sleeves and the original's range-of-motion
rules (the right elbow in [30, 135] deg, the upper arm not above horizontal). Every command
is a child process (``python -m taskcentric.cli``), as a user runs it. Prints one line
per case and the share refused; writes the JSON. Exit 1 if a case is not refused with
exit 2 naming its field, or a control fails.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import collections  # noqa: E402
import copy  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from importlib import resources  # noqa: E402
from pathlib import Path  # noqa: E402

from _common import load_line, machine, write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.dressing.feasibility import load_feasibility  # noqa: E402
from taskcentric.dressing.participant import load_participant  # noqa: E402
from taskcentric.dressing.plan_file import bind  # noqa: E402
from taskcentric.provenance import source_commit  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BASE = "participant0"
FRESH = "participant3"
PLANS = ROOT / "docs" / "chapter4" / "plans"
TIMEOUT_S = 900
Edit = Callable[[dict], None]


def cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "taskcentric.cli", *args]


def run(argv: list[str]) -> tuple[int, str, str, float]:
    t0 = time.perf_counter()
    p = subprocess.run(argv, capture_output=True, text=True, timeout=TIMEOUT_S)
    return p.returncode, p.stdout, p.stderr, time.perf_counter() - t0


# ------------------------------------------------------------------------ the edits


def first(plan: dict, arm: str) -> int:
    """The index of the plan's first subtask of ``arm``."""
    return next(i for i, s in enumerate(plan["subtasks"]) if s["arm"] == arm)


def pose(plan: dict, i: int, q: tuple[float, float, float, float]) -> None:
    plan["subtasks"][i]["arm_angles_deg"] = dict(zip(
        ("shoulder_x", "shoulder_y", "shoulder_z", "elbow"), q, strict=True))


def move_waypoint(plan: dict, i: int, k: int, xyz) -> None:
    plan["subtasks"][i]["waypoints"][k]["position"] = [float(v) for v in xyz]


def plan_edits(plan: dict) -> list[tuple[str, Edit, str]]:
    """(case, edit, the field the refusal must name) for the plan ``plan``."""
    L, R = first(plan, "left"), first(plan, "right")
    n = len(plan["subtasks"])
    b = plan["subtasks"][L]["base"]
    wp = plan["subtasks"][L]["waypoints"][3]["position"]
    # a corner of the room diagonally across from the left subtask's base: > 1.25 m from it
    far = (-1.4 if b["x"] > 0 else 1.4, -1.4 if b["y"] > 0 else 1.4, wp[2])
    s = f"subtasks[{L}]"
    return [
        ("made_for removed (a plan of unknown origin)", lambda d: d.pop("made_for"), "made_for"),
        ("relabelled as participant1", lambda d: d["participant"].update(name="participant1"),
         "participant.name"),
        ("relabelled with its record", lambda d: (
            d["participant"].update(name="participant1"),
            d["made_for"]["participant"].update(name="participant1")),
         "made_for.participant.digest"),
        ("right elbow 20 deg (bound [30, 135])",
         lambda d: d["subtasks"][R]["arm_angles_deg"].update(elbow=20.0),
         f"subtasks[{R}].arm_angles_deg.elbow"),
        ("left upper arm above horizontal", lambda d: pose(d, L, (-5.0, 24.0, 4.0, 33.0)),
         f"{s}.arm_angles_deg"),
        ("forearm 62 deg from horizontal", lambda d: pose(d, L, (32.0, 24.0, 100.0, 33.0)),
         f"{s}.arm_angles_deg"),
        ("arm in the body", lambda d: pose(d, L, (64.0, 24.0, 4.0, 33.0)),
         f"{s}.arm_angles_deg"),
        ("elbow 1e6 deg", lambda d: d["subtasks"][L]["arm_angles_deg"].update(elbow=1e6),
         f"{s}.arm_angles_deg.elbow"),
        ("plan marked NOT feasible", lambda d: d.update(feasible=False), "feasible"),
        ("subtask marked infeasible", lambda d: d["subtasks"][n - 1].update(feasible=False),
         f"subtasks[{n - 1}].feasible"),
        ("base at the origin, torso -5 m", lambda d: d["subtasks"][L].update(
            base={"x": 0.0, "y": 0.0, "theta": 0.0}, torso=-5.0), f"{s}.base"),
        ("torso -5 m", lambda d: d["subtasks"][L].update(torso=-5.0), f"{s}.torso"),
        ("torso 0.4 m (the PR2's: [0, 0.33])", lambda d: d["subtasks"][L].update(torso=0.4),
         f"{s}.torso"),
        ("base x 2 m (room [-1.5, 1.5])", lambda d: d["subtasks"][L]["base"].update(x=2.0),
         f"{s}.base.x"),
        ("base heading 10 rad", lambda d: d["subtasks"][L]["base"].update(theta=10.0),
         f"{s}.base.theta"),
        ("waypoint 1e12 m away", lambda d: move_waypoint(d, L, 3, (1e12, wp[1], wp[2])),
         f"{s}.waypoints[3].position[0]"),
        ("waypoint 3 m up (room z [0, 2.5])", lambda d: move_waypoint(d, L, 3, (
            wp[0], wp[1], 3.0)), f"{s}.waypoints[3].position"),
        ("waypoint out of the PR2's reach", lambda d: move_waypoint(d, L, 3, far),
         f"{s}.waypoints[3].position"),
        ("waypoint 0.5 m above the arm", lambda d: move_waypoint(d, L, 3, (
            wp[0], wp[1], wp[2] + 0.5)), f"{s}.waypoints[3].position"),
        ("one subtask repeated 50 times", lambda d: d.update(
            subtasks=[copy.deepcopy(d["subtasks"][0]) for _ in range(50)]), "subtasks"),
        ("one subtask repeated 3 times", lambda d: d.update(
            subtasks=[copy.deepcopy(d["subtasks"][0]) for _ in range(3)]), "subtasks"),
        ("a sleeve left out", lambda d: d.update(
            subtasks=[x for x in d["subtasks"] if x["arm"] == "left"]), "subtasks"),
        ("subtasks reversed", lambda d: d["subtasks"].reverse(), "subtasks"),
        ("quaternion [1e308, 1e308, 0, 0]", lambda d: d["subtasks"][L]["waypoints"][2].update(
            quaternion_wxyz=[1e308, 1e308, 0.0, 0.0]), f"{s}.waypoints[2].quaternion_wxyz"),
        ("quaternion [0, 0, 0, 0]", lambda d: d["subtasks"][L]["waypoints"][2].update(
            quaternion_wxyz=[0, 0, 0, 0]), f"{s}.waypoints[2].quaternion_wxyz"),
        ("quaternion of norm 0.5", lambda d: d["subtasks"][L]["waypoints"][2].update(
            quaternion_wxyz=[0.5, 0.0, 0.0, 0.0]), f"{s}.waypoints[2].quaternion_wxyz"),
        ("seed 10**24", lambda d: d.update(seed=10**24), "seed"),
        ("a waypoint moved 1 cm (every rule kept)", lambda d: move_waypoint(d, L, 3, (
            wp[0] + 0.01, wp[1], wp[2])), s),
    ]


def text_edits(plan: dict) -> list[tuple[str, Callable[[str], str], str]]:
    """Edits of the JSON text: numbers the parser sees before any schema."""
    L = first(plan, "left")
    torso = json.dumps({"torso": plan["subtasks"][L]["torso"]})[1:-1]
    assert torso.startswith('"torso": ')

    def torso_to(v: str) -> Callable[[str], str]:
        def edit(text: str) -> str:
            i = text.index("[", text.index('"subtasks"'))
            j = text.index(torso, i)  # the left subtask's torso (a unique value)
            return text[:j] + f'"torso": {v}' + text[j + len(torso):]
        return edit

    field = f"subtasks[{L}].torso"
    return [("torso a 401-digit integer", torso_to("9" * 401), field),
            ("torso NaN", torso_to("NaN"), field),
            ("torso -Infinity", torso_to("-Infinity"), field),
            ("torso 1e400", torso_to("1e400"), field)]


# ------------------------------------------------------------------ ranges of motion

ROMS = [
    ("min 60 > max -60 on the upper arm's elevation (one rule)",
     "- {quantity: upper_arm_elevation_deg, min: 60, max: -60}", "range_of_motion.right.rules[0]"),
    ("min 60 and max -60 on the upper arm's elevation (two rules)",
     "- {quantity: upper_arm_elevation_deg, min: 60}\n"
     "      - {quantity: upper_arm_elevation_deg, max: -60}", "range_of_motion.right.rules"),
    ("an elbow minimum of 170 deg (rule)", "- {quantity: elbow_deg, min: 170}",
     "range_of_motion.right.rules[0]"),
    ("upper arm raised >= 85 deg", "- {quantity: upper_arm_elevation_deg, min: 85}",
     "range_of_motion.right.rules[0]"),
    ("forearm raised >= 45 deg", "- {quantity: forearm_elevation_deg, min: 45}",
     "range_of_motion.right"),
    ("forearm raised >= 60 deg with the elbow <= 20 deg (each alone leaves poses)",
     "- {quantity: forearm_elevation_deg, min: 60}\n"
     "      - {quantity: elbow_deg, max: 20}", "range_of_motion.right.rules"),
]
BOUNDS = [("an elbow minimum of 170 deg (joint bounds)", "joint_bounds_deg: {elbow: [170, 180]}",
           "range_of_motion.right.joint_bounds_deg.elbow")]


def participant_file(d: Path, name: str, right: str) -> Path:
    f = d / f"{name}.yaml"
    f.write_text(f"name: {name}\nsleeves_needing_help: [left, right]\nrange_of_motion:\n"
                 f"  right:\n    {right}\n")
    return f


# ------------------------------------------------------------------------------ main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "benchmarks" / "plan_trust.json")
    ap.add_argument("--keep", action="store_true", help="keep the working folder")
    args = ap.parse_args()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix="plan_trust_"))
    out: dict = {"benchmark": "plan_trust", "version": __version__, "commit": source_commit(),
                 "python": platform.python_version(), "base_participant": BASE,
                 "controls": [], "cases": []}
    failures: list[str] = []

    # 1. the controls: a fresh plan and its simulation; the base plan as written
    fresh = work / "fresh"
    rc, _, err, sec = run(cli("dressing", "plan", "--participant", FRESH, "--budget", "quick",
                              "--seed", "0", "--quiet", "--out", str(fresh)))
    bound_ok = rc == 0 and "made_for" in json.loads((fresh / "plan.json").read_text())
    out["controls"].append({"case": f"dressing plan --participant {FRESH} --budget quick",
                            "exit_code": rc, "made_for": bound_ok, "seconds": round(sec, 1)})
    print(f"control: dressing plan {FRESH} --budget quick: exit {rc}, made_for "
          f"{'written' if bound_ok else 'MISSING'} ({sec:.0f} s)")
    if not bound_ok:
        failures.append(f"dressing plan {FRESH}: {err.strip()}")
    base = bind(json.loads((PLANS / BASE / "plan.json").read_text()), load_participant(BASE),
                feasibility=load_feasibility())
    base_path = work / "base" / "plan.json"
    base_path.parent.mkdir()
    base_path.write_text(json.dumps(base, indent=1))
    for what, path in ((f"the fresh plan of {FRESH}", fresh), (f"the base plan of {BASE}",
                                                                  base_path)):
        rc, _, err, sec = run(cli("dressing", "simulate", "--plan", str(path), "--trials", "1",
                                  "--arm-motion-deg", "0", "--quiet", "--json"))
        out["controls"].append({"case": f"dressing simulate of {what} as written (1 trial)",
                                "exit_code": rc, "seconds": round(sec, 1)})
        print(f"control: dressing simulate of {what} as written: exit {rc} ({sec:.0f} s)")
        if rc != 0:
            failures.append(f"{what} was refused: {err.strip()}")

    def record(kind: str, case: str, argv: list[str], field: str, no_folder: Path | None = None
               ) -> None:
        rc, stdout, err, sec = run(argv)
        line = err.strip().splitlines()[-1] if err.strip() else ""
        named = re.search(r"(: |field ')" + re.escape(field) + r"(\[\d+\])*( = | is not|')",
                          line) is not None
        one_line = len(err.strip().splitlines()) == 1
        left = no_folder is not None and no_folder.exists()
        ok = rc == 2 and named and one_line and stdout == "" and not left
        out["cases"].append({"command": kind, "case": case, "field": field, "exit_code": rc,
                             "refused": rc == 2, "field_named": named, "one_line": one_line,
                             "message": line[:400], "seconds": round(sec, 2)})
        print(f"{'ok  ' if ok else 'FAIL'} exit {rc} {kind}: {case} -> {field}"
              + ("" if ok else f"\n     {line[:300]}"))
        if not ok:
            failures.append(f"{kind}: {case}")

    # 3. edited plans
    cases = work / "cases"
    cases.mkdir()
    for k, (case, edit, field) in enumerate(plan_edits(base)):
        plan = copy.deepcopy(base)
        edit(plan)
        path = cases / f"plan{k:02d}.json"
        path.write_text(json.dumps(plan, indent=1))
        record("simulate", case, cli("dressing", "simulate", "--plan", str(path), "--trials", "1",
                                     "--quiet"), field)
    text = json.dumps(base, indent=1)
    for k, (case, edit, field) in enumerate(text_edits(base)):
        path = cases / f"text{k:02d}.json"
        path.write_text(edit(text))
        record("simulate", case, cli("dressing", "simulate", "--plan", str(path), "--trials", "1",
                                     "--quiet"), field)
    # the participant file changed since planning: the plan bound to a copy of the file (as
    # `dressing plan --participant-file` binds it), then the file edited
    src = resources.files("taskcentric").joinpath("data", "participants", f"{BASE}.yaml")
    folder = cases / "changed"
    folder.mkdir()
    who = folder / f"{BASE}.yaml"
    who.write_text(src.read_text())
    doc = {**base, "participant": {"name": BASE, "file": who.name}}
    doc.pop("made_for")
    (folder / "plan.json").write_text(json.dumps(bind(
        doc, load_participant(who), participant_file=who.name, feasibility=load_feasibility())))
    text = who.read_text()
    who.write_text(text.replace("elbow: [30, 135]", "elbow: [40, 135]", 1))
    assert who.read_text() != text
    record("simulate", "participant file changed since planning (right elbow bound)",
           cli("dressing", "simulate", "--plan", str(folder), "--trials", "1", "--quiet"),
           "made_for.participant.digest")

    # 4. ranges of motion with no feasible pose
    roms = work / "roms"
    roms.mkdir()
    for k, (case, rules, field) in enumerate(ROMS + BOUNDS):
        right = f"rules:\n      {rules}" if (case, rules, field) in ROMS else rules
        f = participant_file(roms, f"rom{k}", right)
        dest = roms / f"out{k}"
        record("plan", case, cli("dressing", "plan", "--participant-file", str(f), "--quiet",
                                 "--out", str(dest)), field, no_folder=dest)

    n = len(out["cases"])
    refused = sum(c["refused"] for c in out["cases"])
    named = sum(c["refused"] and c["field_named"] for c in out["cases"])
    codes = collections.Counter(str(c["exit_code"]) for c in out["cases"])
    out["summary"] = {
        "cases": n, "refused": refused, "refused_share": round(refused / n, 4),
        "refused_naming_the_field": named, "exit_codes": dict(sorted(codes.items())),
        "controls_accepted": all(c["exit_code"] == 0 for c in out["controls"]),
        "target": "100 % refused with exit 2, the field named"}
    out["seconds"] = round(time.perf_counter() - t0, 1)
    out["machine"] = machine(load0)
    print(f"{refused}/{n} refused with exit 2 ({100 * refused / n:.0f} %), {named} naming the "
          f"field; exit codes {dict(codes)}; controls "
          f"{'accepted' if out['summary']['controls_accepted'] else 'NOT accepted'}; "
          f"{out['seconds']:.0f} s; {load_line(load0)}")
    if args.json is not None:
        write_json(args.json, out)
    if args.keep:
        print(f"kept {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
