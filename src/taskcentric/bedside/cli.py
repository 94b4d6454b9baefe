"""``taskcentric bedside run``: one autonomous setup of the bedside system, in simulation.

    taskcentric bedside run --task feeding --room bed --shift-y 0.15 --out out/feed

writes ``result.json`` (outcome, goals reached, states with their simulated
times, head estimate and truth, configurations), ``trace.jsonl`` (every state
change and device command), ``pressure.png`` (the pressure image with the true
and the estimated head, as Fig. 3.5) and ``final.png`` (the scene when control
passes to the user). TOC's lookup for the task, room and person is built on
first use and cached (see :mod:`taskcentric.bedside.lookups`).
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from taskcentric import cli_args as ca

SEED_HELP = "seed of the sensors' noise and the simulated user [0, 2**32-1]"


def add_parser(subparsers: Any) -> None:
    """Add ``bedside`` with ``run`` and ``serve`` to the main command's subparsers."""
    from taskcentric.bedside.planning import MENU_TASKS
    from taskcentric.bedside.run import FAULTS
    from taskcentric.bedside.system import CONDITIONS
    from taskcentric.cli import _Parser

    p = subparsers.add_parser("bedside", help="the bedside system (robotic bed + PR2), simulated")
    sub = p.add_subparsers(dest="bedside_command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="one autonomous setup for a task, then the user's part")
    r.add_argument("--task", required=True,
                   help=f"one of {', '.join(sorted(set(MENU_TASKS.values())))}")
    r.add_argument("--room", default="bed", help="a room with the robotic bed (bed, "
                   "bedroom_home, or a room file)")
    who = r.add_mutually_exclusive_group()
    who.add_argument("--person", default=None, help="built-in person (default: mannequin)")
    who.add_argument("--person-file", type=ca.path_arg, help="a person file instead")
    r.add_argument("--shift-x", type=ca.float_in(-0.3, 0.3, "a shift [m]"), default=0.0,
                   help="the person's shift along the bed from where they are assumed [m]")
    r.add_argument("--shift-y", type=ca.float_in(-0.5, 0.5, "a shift [m]"), default=0.0,
                   help="the person's shift across the bed [m] (the study: -0.15, 0, 0.15)")
    r.add_argument("--condition", choices=CONDITIONS, default="full",
                   help="full; no_bed_movement (TOC on the fixed bed); no_position_estimation "
                        "(the person assumed at the centre)")
    r.add_argument("--fault", action="append", default=[], metavar="NAME[@SECONDS]",
                   help=f"inject a fault: {', '.join(FAULTS)}")
    r.add_argument("--budget", choices=("quick", "paper"), default="paper",
                   help="the budget of the lookup built on first use: paper (default; 9 "
                        "optimizations over where the person may lie, about 2-13 min on one "
                        "core) or quick (one, the person centred: a smoke test, blind to "
                        "where the person is)")
    r.add_argument("--workers", type=ca.workers_arg, default=1,
                   help="processes for building a lookup (default 1)")
    r.add_argument("--seed", type=ca.seed_arg, default=0, help=SEED_HELP)
    r.add_argument("--json", action="store_true", help="print result.json")
    r.add_argument("--out", required=True, type=ca.path_arg, help="directory for the run")
    r.set_defaults(func=cmd_run)
    from taskcentric.bedside.web.cli import add_serve_parser  # the page: bedside/web/

    add_serve_parser(sub)


def cmd_run(args: argparse.Namespace) -> int:
    from taskcentric.bedside.run import RunSpec, check_spec, parse_fault, run_setup, write_outputs
    from taskcentric.fileio import output_dir
    from taskcentric.tasks import load_task

    faults = dict(parse_fault(f) for f in args.fault)
    person = args.person_file or args.person or "mannequin"
    spec = RunSpec(task=args.task, room=args.room, person=person, shift_x=args.shift_x,
                   shift_y=args.shift_y, condition=args.condition, faults=faults,
                   seed=args.seed)
    check_spec(spec)  # before the folder is made
    out = output_dir(args.out)
    # the system's selection (run.system_selector), as the web page's
    result = run_setup(spec, budget=args.budget, workers=args.workers, progress=True)
    write_outputs(result, out, load_task(spec.task))
    rec = result.record
    if args.json:
        print(json.dumps(rec, default=float))
        return 0
    print(_summary(rec))
    print(f"wrote {out / 'result.json'}, {out / 'trace.jsonl'}, {out / 'pressure.png'}, "
          f"{out / 'final.png'}")
    return 0


def _summary(rec: dict) -> str:
    lines = [f"{rec['task']} in {rec['room']} ({rec['condition']}, person shifted "
             f"{100 * rec['shift']['y']:+.0f} cm across): {rec['outcome'].upper()}: "
             f"{rec['goals_reached']}/{rec['goals_total']} goals reachable; {rec['message']}"]
    he, ht = rec["head_estimate"], rec["head_true"]
    if he:
        err = math.hypot(he["x"] - ht["x"], he["y"] - ht["y"])
        lines.append(f"head estimated at x {he['x']:.3f} m, y {he['y']:+.3f} m (true "
                     f"{ht['x']:.3f}, {ht['y']:+.3f}; off by {100 * err:.1f} cm)")
    for s in rec["states"]:
        end = s["end_s"] if s["end_s"] is not None else float("nan")
        lines.append(f"  {s['name']:<22} {s['start_s']:7.1f} -> {end:7.1f} s  {s['outcome']}")
    lines.append(f"simulated {rec['sim_seconds']:.1f} s in {rec['wall_seconds']:.2f} s of wall "
                 f"time; {rec['replans']} replans; {rec['safety_violations']} safety violations")
    return "\n".join(lines)

