"""``taskcentric dressing plan``: the three-level optimization for one participant -> plan.json.

    taskcentric dressing plan --participant participant1 --out out/dress
    taskcentric dressing plan --participant-file me.yaml --workers 2 --budget quick --out out/me

Writes ``DIR/plan.json`` (format ``taskcentric-dressing-plan/1``, the subtasks in
execution order and ``made_for``, the digests of the participant, the feasibility
model and the code that made it; see :func:`plan_record`), then, when
:mod:`taskcentric.dressing.plan_views` and :mod:`taskcentric.dressing.instructions`
are installed, the pictures and ``instructions.html``. Progress goes to stderr;
Ctrl-C stops the workers and leaves no plan.json. A range of motion that leaves a
sleeve no feasible pose is refused before anything runs (exit 2, naming the rules;
:func:`taskcentric.dressing.optimize.require_feasible_poses`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from taskcentric import cli_args as ca

FORMAT = "taskcentric-dressing-plan/1"


def add_plan_parser(sub: Any) -> None:
    """Add ``plan`` to the ``dressing`` subcommands."""
    from taskcentric.dressing.optimize import BUDGETS

    p = sub.add_parser("plan", help="choose the subtasks, arm poses and robot configurations "
                       "(three-level optimization) and write plan.json")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--participant", default=None, help="built-in participant; see "
                     "`taskcentric dressing participants`")
    who.add_argument("--participant-file", type=ca.path_arg, help="a participant file")
    p.add_argument("--workers", type=ca.workers_arg, default=1,
                   help="local worker processes (1..256), one subtask optimization each")
    p.add_argument("--budget", choices=sorted(BUDGETS), default="paper",
                   help="search sizes: paper (the plan to use) or quick (tests, < 60 s)")
    p.add_argument("--seed", type=ca.seed_arg, default=0)
    p.add_argument("--feasibility", type=ca.path_arg, default=None,
                   help="a feasibility label file instead of the shipped one")
    p.add_argument("--feasibility-margin-deg", type=ca.float_in(0.0, 15.0, "a number of degrees"),
                   default=0.0, metavar="DEG",
                   help="call an arm pose feasible only if the poses DEG away along each "
                        "angle are too (0..15; default 0: the pose alone)")
    p.add_argument("--validation-trials", type=ca.int_in(0, 200, "a trial count"), default=None,
                   metavar="N", help="cloth-simulation trials per candidate pose before the "
                   "plan is written (the first without arm motion; 0: no validation; default: "
                   "the budget's, 12 for paper, 1 for quick)")
    p.add_argument("--validation-candidates", type=ca.int_in(1, 50, "a candidate count"),
                   default=None, metavar="M", help="poses tried per subtask (default: the "
                   "budget's, 6 for paper)")
    p.add_argument("--validation-motion-deg", type=ca.float_in(0.0, 45.0, "a number of degrees"),
                   default=None, metavar="S", help="involuntary arm motion of the validation "
                   "trials after the first (default 5)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--out", required=True, type=ca.path_arg, help="directory for plan.json")
    p.set_defaults(func=cmd_plan)


def validation_settings(budget: str, trials: int | None = None, candidates: int | None = None,
                        motion_deg: float | None = None):
    """The budget's validation settings with the given ones replaced (None: keep)."""
    from dataclasses import replace

    from taskcentric.dressing.validate import VALIDATION

    v = VALIDATION[budget]
    changes = {k: x for k, x in (("trials", trials), ("candidates", candidates),
                                 ("arm_motion_deg", motion_deg)) if x is not None}
    return replace(v, **changes) if changes else v


def plan_record(plan, participant, *, file: str | None, feasibility: dict, command: str,
                pictures: dict | None = None, model: Any = None,
                model_file: str | None = None) -> dict:
    """The plan.json document of an :class:`taskcentric.dressing.optimize.Plan`, bound to
    what it was made for (``made_for``: :func:`taskcentric.dressing.plan_file.bind`):
    ``participant`` read from ``file`` (None: built in), the feasibility ``model`` (with
    ``feasibility``, its summary) read from ``model_file`` (None: the shipped one)."""
    from taskcentric import __version__
    from taskcentric.dressing.optimize import subtask_record
    from taskcentric.dressing.plan_file import bind
    from taskcentric.dressing.robot_scene import ROBOT_ARM

    doc = {
        "format": FORMAT,
        "participant": {"name": participant.name, "file": file},
        "robot_arm": ROBOT_ARM,
        "subtasks": [{**subtask_record(r), **({"validation": v} if v else {})}
                     for r, v in zip(plan.subtasks, (plan.validation or {}).get(
                         "subtasks", [None] * len(plan.subtasks)), strict=True)],
        "sequence": plan.sequence,
        "total_score": round(plan.total, 6),
        "sequences": plan.candidates,
        "feasible": all(r.feasible for r in plan.subtasks),
        "validation": plan.validation,
        "plan_seconds": round(plan.seconds, 2),
        "budget": plan.budget,
        "seed": plan.seed,
        "version": __version__,
        "command": command,
        "pictures": pictures or {},
        "feasibility": feasibility,
    }
    return bind(doc, participant, participant_file=file, feasibility=model,
                feasibility_file=model_file)


def _load_feasibility(path: str | None):
    from taskcentric.errors import TaskcentricError

    try:
        from taskcentric.dressing.feasibility import load_feasibility
    except ImportError as e:
        raise TaskcentricError(f"the feasibility model cannot be loaded "
                               f"(taskcentric.dressing.feasibility: {e})") from None
    try:
        return load_feasibility(path)
    except TaskcentricError as e:
        raise TaskcentricError(f"the feasibility model cannot be loaded: {e}") from None
    except (OSError, ValueError, KeyError) as e:
        raise TaskcentricError(f"the feasibility model cannot be loaded "
                               f"({type(e).__name__}: {e})") from None


def _pictures(plan_doc: dict, participant, out) -> tuple[dict, list[str]]:
    """Pictures and instructions when their modules exist (a missing module is a note)."""
    notes: list[str] = []
    pictures: dict = {}
    try:
        from taskcentric.dressing.plan_views import render_plan_views
    except ImportError as e:
        notes.append(f"no pictures (taskcentric.dressing.plan_views: {e})")
        return pictures, notes
    pictures = render_plan_views(plan_doc, participant, out)
    try:
        from taskcentric.dressing.instructions import write_instructions
    except ImportError as e:
        notes.append(f"no instructions.html (taskcentric.dressing.instructions: {e})")
        return pictures, notes
    path = write_instructions(plan_doc, participant, pictures, out)
    notes.append(f"wrote {path}")
    return pictures, notes


def _require_rom(result, person, source: str | None) -> None:
    """No plan (nor instructions) tells the person to take a pose outside their range of
    motion: a chosen pose that breaks a rule is refused, naming it (the optimizer keeps
    one only when nothing else was left, which :func:`require_feasible_poses` rules out)."""
    from taskcentric.dressing.plan_file import POSE_TOLERANCE_DEG
    from taskcentric.dressing.rom import violations
    from taskcentric.errors import InvalidInputError

    for r in result.subtasks:
        bad = violations(person.rom[r.side], r.side, r.q_deg, tol=POSE_TOLERANCE_DEG)
        if bad:
            v = bad[0]
            raise InvalidInputError(
                f"range_of_motion.{r.side}", v.limit,
                f"a range of motion the planner finds a pose within: its best {r.side} "
                f"{r.subtask} pose has {v.what} = {v.value:.4g} (the rules leave few poses; "
                "widen them); no plan written",
                source=source)


def cmd_plan(args: argparse.Namespace) -> int:
    from taskcentric.dressing.optimize import plan, require_feasible_poses
    from taskcentric.dressing.participant import load_participant
    from taskcentric.errors import InvalidInputError
    from taskcentric.fileio import atomic_write_text, output_dir

    person = load_participant(args.participant_file or args.participant)
    if not person.sleeves:
        raise InvalidInputError("sleeves_needing_help", [], "at least one of: left, right",
                                source=args.participant_file)
    feas = _load_feasibility(args.feasibility)
    if args.feasibility_margin_deg > 0:
        from taskcentric.dressing.feasibility import MarginFeasibility

        feas = MarginFeasibility(feas, args.feasibility_margin_deg)
    # before the folder is made: a range of motion that leaves a sleeve no pose is refused
    # in a second, not after the optimization (which checks it too)
    require_feasible_poses(person, feas, args.budget, source=args.participant_file)
    out = output_dir(args.out)
    t0 = time.perf_counter()

    def progress(msg: str) -> None:
        if not args.quiet:
            print(f"[{time.perf_counter() - t0:6.0f} s] {msg}", file=sys.stderr, flush=True)

    vset = validation_settings(args.budget, args.validation_trials, args.validation_candidates,
                               args.validation_motion_deg)
    result = plan(person, feas, budget=args.budget, seed=args.seed, workers=args.workers,
                  progress=progress, validation=vset)
    command = "taskcentric " + " ".join(sys.argv[1:]) if sys.argv else ""
    _require_rom(result, person, args.participant_file)
    summary = feas.summary() if hasattr(feas, "summary") else {}
    doc = plan_record(result, person, file=args.participant_file, feasibility=summary,
                      command=command, model=feas, model_file=args.feasibility)
    if doc["feasible"]:
        pictures, notes = _pictures(doc, person, out)
    else:  # no sheet tells a person to take the poses of a plan that is not feasible
        (out / "instructions.html").unlink(missing_ok=True)  # nor a stale one from before
        pictures, notes = [], ["no instructions.html or pictures: the plan is NOT feasible "
                               "(see plan.json's subtasks); try --budget paper or more "
                               "--validation-candidates"]
    doc["pictures"] = pictures
    doc["plan_seconds"] = round(time.perf_counter() - t0, 2)
    atomic_write_text(out / "plan.json", json.dumps(doc, indent=1) + "\n")
    print(f"{person.name}: {result.sequence} (score {result.total:.3f}, "
          f"{'feasible' if doc['feasible'] else 'NOT feasible'}) in {doc['plan_seconds']:.0f} s")
    for s in doc["subtasks"]:
        a = s["arm_angles_deg"]
        print(f"  {s['arm']} {s['subtask']}: arm ({a['shoulder_x']:.0f}, {a['shoulder_y']:.0f}, "
              f"{a['shoulder_z']:.0f}, {a['elbow']:.0f}) deg, base ({s['base']['x']:.2f}, "
              f"{s['base']['y']:.2f}) m {s['base']['theta']:.2f} rad, torso {s['torso']:.3f} m, "
              f"reach {s['reach']:.2f}, manipulability {s['manipulability']:.3f}")
    from taskcentric.dressing.validate import summary

    print(summary(result.validation))
    for n in notes:
        print(n)
    print(f"wrote {out / 'plan.json'}")
    return 0 if doc["feasible"] else 1
