"""``taskcentric dressing feasibility``: the feasibility campaign and its report.

    taskcentric dressing feasibility --budget quick --workers 2 --out out/feas
    taskcentric dressing feasibility --budget paper --workers 2 --out docs/dressing/feasibility \
        --ship
    taskcentric dressing feasibility --budget paper --scheduler tcp://10.0.0.5:8786 --out DIR

Writes ``DIR/simulations.jsonl`` (the resumable store: re-run the same command to
continue), ``DIR/feasibility.json`` and ``DIR/feasibility.png``; ``--ship`` copies
the labelled rows to ``taskcentric/data/dressing/`` (CSV + JSON metadata).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from taskcentric import cli_args as ca


def add_parser(sub: Any) -> None:
    """Add ``feasibility`` to the ``dressing`` subcommands."""
    from taskcentric.dressing.feasibility_store import BUDGETS

    f = sub.add_parser("feasibility", help="cloth simulations over arm poses: the policy's "
                       "feasibility space, its classifiers and label-flip study")
    f.add_argument("--budget", required=True, choices=tuple(BUDGETS),
                   help="quick (CI, ~18 simulations) or paper (~1,400)")
    where = f.add_mutually_exclusive_group()
    where.add_argument("--workers", type=ca.int_in(1, 256, "a worker count"), default=1,
                       help="local worker processes (1..256)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="a Dask distributed scheduler, e.g. tcp://host:8786")
    f.add_argument("--rounds", type=ca.int_in(0, 1000, "a round count"), default=None,
                   help="uncertainty-sampling rounds (default: the budget's); raise it and "
                   "re-run to extend a finished campaign")
    f.add_argument("--seed", type=ca.int_in(0, 2**31 - 1, "a seed"), default=0)
    f.add_argument("--time-limit", type=ca.float_in(0.0, 1e6, "minutes"), default=None,
                   metavar="MIN", help="stop simulating after MIN minutes (phases in order: "
                   "initial, held-out, flip study, uncertainty rounds; the rest is cancelled, "
                   "every output is still written; re-run to continue)")
    f.add_argument("--out", required=True, type=ca.path_arg, help="directory for the store, "
                   "feasibility.json and feasibility.png")
    f.add_argument("--ship", action="store_true",
                   help="copy the labelled rows to taskcentric/data/dressing/")
    f.add_argument("--quiet", action="store_true", help="no progress line")
    f.set_defaults(func=cmd_feasibility)


def cmd_feasibility(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from taskcentric.dressing import feasibility_store as fs
    from taskcentric.fileio import output_dir

    budget = fs.BUDGETS[args.budget]
    if args.rounds is not None:
        budget = replace(budget, rounds=args.rounds)
    if args.scheduler is not None:
        runner = fs.DaskRunner(args.scheduler)
        where = f"scheduler {args.scheduler}"
    else:
        runner = fs.LocalRunner(args.workers)
        where = f"{args.workers} local worker(s)"
    out = output_dir(args.out)
    store = fs.Store(out / "simulations.jsonl")
    t0 = time.perf_counter()
    last = [0.0]

    def progress(p: fs.Progress) -> None:
        if args.quiet:
            return
        now = time.perf_counter()
        if p.done < p.total and now - last[0] < 1.0 and p.done:
            return
        last[0] = now
        eta = "?" if p.eta_s != p.eta_s else f"{p.eta_s / 60:.1f} min"
        print(f"\r[{p.phase}] {p.done}/{p.total} simulations, {p.rate:.2f} sims/s, "
              f"ETA {eta}, elapsed {(now - t0) / 60:.1f} min   ", end="", file=sys.stderr,
              flush=True)
        if p.done >= p.total:
            print(file=sys.stderr, flush=True)

    import signal

    def _term(signum: int, frame: Any) -> None:  # SIGTERM (and nohup's ignored SIGINT)
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, _term)
    try:
        with runner:
            result = fs.run_campaign(store, runner, budget, seed=args.seed, progress=progress,
                                     time_limit_s=None if args.time_limit is None
                                     else 60.0 * args.time_limit)
    except KeyboardInterrupt:
        print(f"\ninterrupted: {len(store.sims)} finished simulations are in "
              f"{store.path}; run the same command again to continue", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    command = "taskcentric " + " ".join(sys.argv[1:]) if sys.argv else ""
    rep = fs.campaign_report(store, result, budget, seed=args.seed, command=command,
                             executor=where, elapsed_s=time.perf_counter() - t0)
    fs.write_report(rep, store, result, out)
    wrote = [str(out / "simulations.jsonl"), str(out / "feasibility.json"),
             str(out / "feasibility.png")]
    if args.ship:
        wrote += [str(p) for p in fs.ship(store, result, rep)]
    lr = rep["rules"]
    print(f"{rep['simulations']} simulations ({rep['counts']['new_this_run']} new); learned "
          f"classifier {rep['classifier']}: held-out accuracy ({rep['counts']['test']} poses) "
          f"forearm {_pct(lr['learned']['forearm']['test_accuracy'])}, whole "
          f"{_pct(lr['learned']['whole']['test_accuracy'])}; radius rule (the original's "
          f"reading: no labelled neighbour is feasible) forearm "
          f"{_pct(lr['radius']['forearm']['test_accuracy'])}, whole "
          f"{_pct(lr['radius']['whole']['test_accuracy'])}; label flips "
          f"{_pct(rep['flip']['overall']['forearm_flip_rate'])} forearm, "
          f"{_pct(rep['flip']['overall']['whole_flip_rate'])} whole")
    print("wrote " + ", ".join(wrote))
    return 0


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"
