"""``taskcentric dressing ...``: participants, one sleeve pull, Fig. 4.4.

    taskcentric dressing participants
    taskcentric dressing pull --participant participant1 --arm left --pose 90,70,0,20 --json
    taskcentric dressing fig44 --workers 2 --out out/fig44

``fig44`` writes ``fig_4_4.csv`` (one row per simulation), ``fig_4_4.png`` and
``fig_4_4.json`` (outcome counts, success centroids, timing, inputs).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from taskcentric import cli_args as ca


def add_parser(subparsers: Any) -> None:
    """Add ``dressing`` and its subcommands to the main command's subparsers."""
    from taskcentric.cli import _Parser
    from taskcentric.dressing.policy import SUBTASKS

    p = subparsers.add_parser("dressing", help="robot-assisted dressing (TOORAD, Chapter 4)")
    sub = p.add_subparsers(dest="dressing_command", required=True, parser_class=_Parser)

    lp = sub.add_parser("participants", help="the built-in participants, one name a line")
    lp.set_defaults(func=cmd_participants)

    pl = sub.add_parser("pull", help="one cloth simulation of the sleeve-pulling policy")
    who = pl.add_mutually_exclusive_group()
    who.add_argument("--participant", default=None, help="built-in participant (default "
                     "male_50th); see `taskcentric dressing participants`")
    who.add_argument("--participant-file", type=ca.path_arg, help="a participant file instead")
    pl.add_argument("--arm", choices=("left", "right"), default=None,
                    help="the arm to dress (default: the first sleeve the person needs help with)")
    pl.add_argument("--pose", required=True, metavar="X,Y,Z,ELBOW",
                    help="the arm's shoulder_x, shoulder_y, shoulder_z, elbow [deg]; checked "
                         "against the person's range of motion")
    pl.add_argument("--subtask", choices=SUBTASKS, default="forearm")
    pl.add_argument("--offset", default="0,0.10", metavar="Y,Z",
                    help="the tool's offset from the limb's axis [m] (default 0,0.10)")
    pl.add_argument("--json", action="store_true", help="print the result as JSON")
    pl.add_argument("--out", type=ca.path_arg, default=None,
                    help="a directory for result.json and pull.png (frames of the pull)")
    pl.set_defaults(func=cmd_pull)

    f = sub.add_parser("fig44", help="Fig. 4.4: outcomes over forearm angle x tool offset")
    f.add_argument("--angles", default=None, metavar="DEG,...",
                   help="forearm angles from horizontal [deg] (default -60..60 step 15)")
    f.add_argument("--z-offsets", default=None, metavar="M,...",
                   help="tool offsets above the forearm's axis [m] (default 0.02..0.26 step 0.02)")
    f.add_argument("--y-offsets", default="0", metavar="M,...",
                   help="tool offsets across the forearm [m] (default 0)")
    f.add_argument("--workers", type=ca.workers_arg, default=1,
                   help="local worker processes (1..256), one simulation each")
    f.add_argument("--quiet", action="store_true", help="no progress line")
    f.add_argument("--out", required=True, type=ca.path_arg, help="directory for the figure")
    f.set_defaults(func=cmd_fig44)

    g = sub.add_parser("model-gap", help="Chapter 4's confirmation: the study's plans executed "
                       "with cloth, gown, arms and arm motion the validation never saw")
    g.add_argument("--plans", type=ca.path_arg, default="docs/chapter4/plans",
                   help="the study's plans folder, <participant>/plan.json "
                        "(default docs/chapter4/plans)")
    g.add_argument("--participants", default=None, metavar="NAME,...",
                   help="only these participants (default: every built-in one with a plan)")
    g.add_argument("--kinds", default=None, metavar="KIND,...",
                   help="the kinds of trial (default: every one, friction, stretch, bending, "
                        "gown_size, arm_dimensions, arm_motion_10deg, all, and matched: the "
                        "model itself)")
    g.add_argument("--trials-each", type=ca.int_in(1, 1000, "a number of trials"), default=10,
                   help="trials per single perturbation (default 10)")
    g.add_argument("--trials-all", type=ca.int_in(1, 1000, "a number of trials"), default=20,
                   help="trials with every perturbation at once, and of the matched model "
                        "(default 20)")
    g.add_argument("--seed", type=ca.int_in(0, 2**32 - 1, "a seed"), default=None,
                   help="seed of the draws and trials (default: the protocol's model-gap "
                        "seed, taskcentric.protocol.MODEL_GAP_SEED)")
    g.add_argument("--workers", type=ca.workers_arg, default=1,
                   help="local worker processes (1..256), one trial each")
    g.add_argument("--quiet", action="store_true", help="no progress lines")
    g.add_argument("--out", required=True, type=ca.path_arg,
                   help="directory for model_gap.csv, model_gap_trials.csv and model_gap.json "
                        "(a killed run resumes from its model_gap_trials.jsonl)")
    g.set_defaults(func=cmd_model_gap)

    from taskcentric.dressing.plan_cli import add_plan_parser

    add_plan_parser(sub)

    from taskcentric.dressing.execution_cli import add_parser as _simulate

    _simulate(sub)

    from taskcentric.dressing.feasibility_cli import add_parser as _feas

    _feas(sub)


def _numbers(text: str, flag: str, lo: float, hi: float, unit: str) -> list[float]:
    from taskcentric.errors import InvalidInputError

    parts = [t.strip() for t in text.split(",")]
    try:
        vals = [float(t) for t in parts]
    except ValueError:
        raise InvalidInputError(flag, text, f"comma-separated numbers [{unit}]") from None
    bad = [v for v in vals if not lo <= v <= hi]
    if not vals or bad or len(set(vals)) != len(vals):
        raise InvalidInputError(flag, text, f"distinct comma-separated numbers in "
                                f"[{lo:g}, {hi:g}] {unit}")
    return vals


def cmd_participants(args: argparse.Namespace) -> int:
    from taskcentric.dressing.participant import builtin_participants

    for name in builtin_participants():
        print(name)
    return 0


def cmd_pull(args: argparse.Namespace) -> int:
    import numpy as np

    from taskcentric.dressing.cloth import build_scene, simulate_pull
    from taskcentric.dressing.participant import load_participant
    from taskcentric.dressing.policy import sleeve_trajectory
    from taskcentric.dressing.rom import require_pose

    person = load_participant(args.participant_file or args.participant or "male_50th")
    side = args.arm or person.sleeves[0]
    q = ca.floats(args.pose, 4, "--pose")
    require_pose(person.rom[side], side, q, name="--pose", who=person.name)
    off = ca.floats(args.offset, 2, "--offset")
    _numbers(args.offset, "--offset", -0.5, 0.5, "m")
    out = None
    wrote: list[str] = []
    if args.out is not None:
        from taskcentric.fileio import output_dir

        out = output_dir(args.out)
    arm = person.pose(side, q)
    traj = sleeve_trajectory(arm, args.subtask, (off[0], off[1]))
    scene = build_scene(arm, traj)
    result, frames = simulate_pull(scene, args.subtask, record_every=0.1 if out else 0.0)
    rec = {"participant": person.name, "arm": side, "pose_deg": q, "subtask": args.subtask,
           "offset_m": off, **result.as_dict()}
    if out is not None:
        from taskcentric.dressing.render import render_frames, save_strip
        from taskcentric.fileio import atomic_write_text

        atomic_write_text(out / "result.json", json.dumps(rec, indent=2) + "\n")
        wrote.append(str(out / "result.json"))
        if frames:
            first = min(len(frames) - 1, int(round(scene.params.settle_time / 0.1)))
            idx = sorted(set(np.linspace(first, len(frames) - 1, 5).round().astype(int)))
            save_strip(render_frames(scene, [frames[i] for i in idx]), [0.1 * i for i in idx],
                       out / "pull.png", f"{person.name}, {side} arm {q} deg, {args.subtask}: "
                       f"{result.outcome} ({result.reason})")
            wrote.append(str(out / "pull.png"))
    if args.json:
        print(json.dumps(rec))
    else:
        print(f"{person.name}, {side} arm at {q} deg, {args.subtask}: {result.outcome.upper()} "
              f"({result.reason}); dressed {100 * result.target_fraction:.0f} % of the subtask, "
              f"{100 * result.dressed_fraction:.0f} % of the arm; peak force on the arm "
              f"{result.peak_force:.2f} N; {result.sim_seconds:.2f} s simulated in "
              f"{result.wall_seconds:.2f} s")
        if wrote:
            print("wrote " + ", ".join(wrote))
    return 0


def cmd_fig44(args: argparse.Namespace) -> int:
    import mujoco

    from taskcentric import __version__
    from taskcentric.dressing import fig44
    from taskcentric.dressing.cloth import ClothParams
    from taskcentric.dressing.garment import GownSpec
    from taskcentric.fileio import atomic_write_text, output_dir

    angles = (_numbers(args.angles, "--angles", -90, 90, "deg") if args.angles
              else list(fig44.ANGLES_DEG))
    zs = (_numbers(args.z_offsets, "--z-offsets", -0.5, 0.5, "m") if args.z_offsets
          else list(fig44.Z_OFFSETS_M))
    ys = _numbers(args.y_offsets, "--y-offsets", -0.5, 0.5, "m")
    out = output_dir(args.out)
    t0 = time.perf_counter()

    def progress(k: int, n: int, row: dict) -> None:
        if not args.quiet:
            print(f"\r{k}/{n} simulations ({time.perf_counter() - t0:.0f} s)", end="",
                  file=sys.stderr, flush=True)

    rows = fig44.run_grid(angles, zs, ys, workers=args.workers, progress=progress)
    if not args.quiet:
        print(file=sys.stderr)
    fig44.write_csv(rows, out / "fig_4_4.csv")
    fig44.plot(rows, out / "fig_4_4.png")
    summ = fig44.summary(rows)
    rec = {"command": "taskcentric " + " ".join(sys.argv[1:]) if sys.argv else "",
           "version": __version__, "mujoco": mujoco.__version__, "workers": args.workers,
           "elapsed_seconds": round(time.perf_counter() - t0, 1),
           "cloth_params": ClothParams().__dict__, "gown": GownSpec().__dict__,
           "caption": fig44.caption(rows), **summ}
    atomic_write_text(out / "fig_4_4.json", json.dumps(rec, indent=2) + "\n")
    c = summ["counts"]
    print(f"{summ['cells']} simulations: {c['success']} success, {c['caught']} caught, "
          f"{c['missed']} missed; success centroid within +-30 deg "
          f"{summ['success_centroid_z_m_within_30deg']} m; median "
          f"{summ['wall_seconds_median']} s per simulation")
    print(f"wrote {out / 'fig_4_4.csv'}, {out / 'fig_4_4.png'}, {out / 'fig_4_4.json'}")
    return 0


def cmd_model_gap(args: argparse.Namespace) -> int:
    from taskcentric.dressing import model_gap as mg
    from taskcentric.fileio import output_dir
    from taskcentric.protocol import MODEL_GAP_SEED

    names = [n.strip() for n in args.participants.split(",")] if args.participants else None
    kinds = (ca.name_list(args.kinds, "--kinds", choices=mg.KINDS, what="a kind of trial")
             if args.kinds else list(mg.KINDS))
    plans = mg.load_study_plans(args.plans, names)
    out = output_dir(args.out)
    seed = MODEL_GAP_SEED if args.seed is None else args.seed
    info = mg.run_model_gap(plans, out, seed=seed, trials_each=args.trials_each,
                            trials_all=args.trials_all, workers=args.workers,
                            perturbations=kinds,
                            progress=None if args.quiet else mg.print_progress)
    for row in info["summary"]:
        if row["perturbation"] == "pooled":
            print(f"{row['participant']}: {100 * row['success_rate']:.1f} % of "
                  f"{row['trials']} trials under the model gap, arm fraction "
                  f"{row['arm_fraction_mean']:.3f}")
    print(f"wrote {out / 'model_gap.csv'} ({info['wall_seconds_this_run']:.0f} s)")
    return 0
