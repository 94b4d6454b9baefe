"""``taskcentric dressing simulate``: a plan's execution in cloth simulation.

    taskcentric dressing simulate --plan out/dress/plan.json --trials 20 --arm-motion-deg 5 \\
        --seed 0 --workers 2 --json
    taskcentric dressing simulate --plan out/dress/plan.json --trials 1 --arm-motion-deg 0 \\
        --out out/dress/execution

Prints ``success_rate``, ``trials``, ``max_force_n``, ``stops`` and each trial's
outcome (``--json``: one JSON object with those keys and the per-trial records).
With ``--out DIR`` it writes ``DIR/execution.json`` (the report, inputs, version)
and ``DIR/execution.png``: one nominal trial (no arm motion) as a strip of frames.
See :mod:`taskcentric.dressing.execution` for what a trial is.

Only a plan that is what it says it is runs (:func:`taskcentric.dressing.plan_file.read_plan`):
one written by ``dressing plan`` for the participant as its file reads now, marked
feasible, its poses within the participant's range of motion, its base, torso and
waypoints within the room's and the robot's ranges, its subtasks the participant's
sleeves, unedited. Anything else ends with exit 2 and one line naming the field.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from taskcentric import cli_args as ca


def add_parser(sub: Any) -> None:
    """Add ``simulate`` to the ``dressing`` subcommands."""
    from taskcentric.dressing.execution import MAX_ARM_MOTION_DEG, MAX_TRIALS

    s = sub.add_parser("simulate", help="run a plan in cloth simulation with the execution "
                       "controller and involuntary arm motion")
    s.add_argument("--plan", required=True, type=ca.path_arg, metavar="DIR/plan.json",
                   help="a plan written by `taskcentric dressing plan`")
    s.add_argument("--trials", type=ca.int_in(1, MAX_TRIALS, "a number of trials"), default=20,
                   help=f"trials to run (1..{MAX_TRIALS}, default 20)")
    s.add_argument("--arm-motion-deg", type=ca.float_in(0.0, MAX_ARM_MOTION_DEG, "an angle [deg]"),
                   default=5.0, metavar="S",
                   help="involuntary motion: each arm angle drifts within +-S deg of the plan "
                        f"(0..{MAX_ARM_MOTION_DEG:g}, default 5)")
    s.add_argument("--seed", type=ca.int_in(0, 2**32 - 1, "a seed"), default=0,
                   help="seed of the trials' motion and sensor noise (default 0)")
    s.add_argument("--workers", type=ca.workers_arg, default=1,
                   help="local worker processes (1..256), one trial each")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--quiet", action="store_true", help="no progress line")
    s.add_argument("--out", type=ca.path_arg, default=None,
                   help="a directory for execution.json and execution.png (a nominal trial)")
    s.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    from taskcentric.dressing.execution import nominal_picture, simulate_plan
    from taskcentric.dressing.plan_file import read_plan

    raw, plan = read_plan(args.plan)
    out = None
    if args.out is not None:
        from taskcentric.fileio import output_dir

        out = output_dir(args.out)
    t0 = time.perf_counter()

    def progress(k: int, n: int, rec: Any) -> None:
        if not args.quiet:
            print(f"\r{k}/{n} trials ({time.perf_counter() - t0:.0f} s)", end="",
                  file=sys.stderr, flush=True)

    report = simulate_plan(plan, trials=args.trials, arm_motion_deg=args.arm_motion_deg,
                           seed=args.seed, workers=args.workers, progress=progress)
    if not args.quiet:
        print(file=sys.stderr)
    rec = report.as_dict()
    wrote: list[str] = []
    if out is not None:
        import mujoco

        from taskcentric import __version__
        from taskcentric.fileio import atomic_write_text

        nominal = nominal_picture(plan, out / "execution.png")
        wrote.append(str(out / "execution.png"))
        full = {"command": "taskcentric " + " ".join(sys.argv[1:]) if sys.argv else "",
                "version": __version__, "mujoco": mujoco.__version__,
                "plan": str(args.plan), "plan_seed": raw.get("seed"), **rec,
                "nominal_picture_trial": nominal.as_dict()}
        atomic_write_text(out / "execution.json", json.dumps(full, indent=2) + "\n")
        wrote.append(str(out / "execution.json"))
    if args.json:
        print(json.dumps(rec))
        return 0
    print(f"{report.participant}: {args.trials} trials with involuntary arm motion of "
          f"{args.arm_motion_deg:g} deg (seed {args.seed}): success_rate "
          f"{report.success_rate:.2f}, trials {report.trials}, max_force_n "
          f"{report.max_force_n:.2f}, stops {report.stops}; {report.seconds:.1f} s")
    for r in report.records:
        parts = ", ".join(f"{s.arm} {s.subtask} {s.outcome}"
                          + (f" ({s.reason})" if s.outcome != "success" else "")
                          for s in r.subtasks)
        print(f"  trial {r.index}: {'SUCCESS' if r.success else 'FAILED'}; {parts}; peak force "
              f"{r.max_force_n:.2f} N{'; force stop' if r.stopped else ''}")
    if wrote:
        print("wrote " + ", ".join(wrote))
    return 0
