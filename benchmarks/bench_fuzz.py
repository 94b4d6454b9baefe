"""The full fuzz run: >= 10,000 generated inputs over every command and file format.

Uses the generators and the classifier of ``tests/fuzz`` (see
``tests/fuzz/fuzz_harness.py``): every input is invalid, valid or of no claim
by construction, and is run in-process through ``taskcentric.cli.main`` or a
file loader with the expensive parts stopped at their first step. Prints the
counts per suite and outcome, the first reproducers of each failure class, and
writes ``docs/benchmarks/fuzz.json``. Exit 1 if any input ended in a traceback,
a hang, a silent accept, a refused valid input, an unclear error message or an
unexpected exit code.

    python benchmarks/bench_fuzz.py                      # the full run (seeded)
    python benchmarks/bench_fuzz.py --cli 20 --files 20  # a quick look

The child-process checks (``| head``, unwritable outputs) are pytest tests
(``tests/fuzz/test_fuzz_outputs.py``); ``--with-outputs`` runs them too and
counts each command line they try.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "fuzz"))
os.environ.setdefault("MUJOCO_GL", "egl")

from fuzz_cli_cases import cli_strategies  # noqa: E402
from fuzz_file_cases import FORMATS, field_cases, whole_file_case, whole_file_ids  # noqa: E402
from fuzz_fixtures import make_fixtures  # noqa: E402
from fuzz_harness import FAILURES, Tally, Workspace, check, work_seams  # noqa: E402
from fuzz_settings import fuzz_settings  # noqa: E402
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from _common import write_json  # noqa: E402

# examples per suite in the full run: 14 command suites, 12 file suites, + fixed cases
FULL_CLI = 420
FULL_FILES = 420


def run_strategy(strategy: st.SearchStrategy, n: int, ws: Workspace, tally: Tally) -> None:
    @fuzz_settings(n, shrink=False)
    @given(case=strategy)
    def run(case):
        tally.add(check(case, ws))

    run()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", type=int, default=FULL_CLI, help="examples per command suite")
    ap.add_argument("--files", type=int, default=FULL_FILES,
                    help="examples per file format and route (loader, command)")
    ap.add_argument("--keep", type=int, default=3, help="reproducers kept per class and suite")
    ap.add_argument("--json", default=str(ROOT / "docs" / "benchmarks" / "fuzz.json"))
    ap.add_argument("--only", help="comma-separated suite prefixes, e.g. cli:fk,load:task")
    ap.add_argument("--failures", help="also write the failures, grouped, as Markdown here")
    ap.add_argument("--with-outputs", action="store_true",
                    help="also run tests/fuzz/test_fuzz_outputs.py (child processes)")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    ws = Workspace(tempfile.mkdtemp(prefix="taskcentric_fuzz_"))
    fx = make_fixtures(ws)
    tally = Tally(keep=args.keep)
    wall: dict[str, float] = {}

    def wanted(suite: str) -> bool:
        return not args.only or any(suite.startswith(p) for p in args.only.split(","))

    with work_seams():
        for suite, strategy in cli_strategies(fx).items():
            if wanted(suite):
                t = time.perf_counter()
                run_strategy(strategy, args.cli, ws, tally)
                wall[suite] = time.perf_counter() - t
                _line(suite, tally, wall[suite])
        for fmt in FORMATS:
            for via in (False, True):
                suite = f"{'via_cli' if via else 'load'}:{fmt}"
                if wanted(suite):
                    t = time.perf_counter()
                    run_strategy(field_cases(fmt, fx, via_cli=via), args.files, ws, tally)
                    wall[suite] = time.perf_counter() - t
                    _line(suite, tally, wall[suite])
        t = time.perf_counter()
        for fmt, note in whole_file_ids(fx):
            for via in (False, True):
                case = whole_file_case(fx, fmt, note, via_cli=via)
                case = type(case)(**{**case.__dict__, "suite": f"whole_file:{fmt}"})
                if wanted(case.suite):
                    tally.add(check(case, ws))
        wall["whole_file"] = time.perf_counter() - t
        print(f"whole-file mutations: {time.perf_counter() - t:.1f} s", flush=True)

    outputs = None
    if args.with_outputs:
        outputs = _outputs()
    seconds = time.perf_counter() - t0
    report = _report(tally, wall, seconds, outputs)
    _print(tally, report)
    write_json(args.json, report)
    if args.failures:
        Path(args.failures).parent.mkdir(parents=True, exist_ok=True)
        Path(args.failures).write_text(_markdown(tally, report))
        print(f"wrote {args.failures}")
    failed = tally.n_failures() + (0 if outputs is None or outputs["passed"] else 1)
    return 1 if failed else 0


def _line(suite: str, tally: Tally, seconds: float) -> None:
    row = tally.counts.get(suite, {})
    parts = ", ".join(f"{k} {v}" for k, v in sorted(row.items()) if k != "total")
    print(f"{suite:<26} {row.get('total', 0):>5} inputs in {seconds:6.1f} s: {parts}",
          flush=True)


def _outputs() -> dict:
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        str(ROOT / "tests" / "fuzz" / "test_fuzz_outputs.py")],
                       capture_output=True, text=True, cwd=ROOT)
    return {"passed": p.returncode == 0, "seconds": time.perf_counter() - t,
            "summary": (p.stdout.strip().splitlines() or [""])[-1],
            "failures": p.stdout[-4000:] if p.returncode else ""}


def _report(tally: Tally, wall: dict[str, float], seconds: float, outputs: dict | None) -> dict:
    from taskcentric import __version__

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=ROOT).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "src"], capture_output=True,
                                text=True, cwd=ROOT).stdout.strip())
    totals = tally.by_outcome()
    return {
        "benchmark": "bench_fuzz",
        "version": __version__,
        "commit": commit + ("+uncommitted src changes" if dirty else ""),
        "python": platform.python_version(),
        "seconds": round(seconds, 1),
        "inputs": tally.total,
        "outcomes": {k: totals.get(k, 0) for k in ("clean_error", "accepted_valid", *FAILURES)},
        "failures": tally.n_failures(),
        "per_suite": {s: dict(sorted(r.items())) for s, r in sorted(tally.counts.items())},
        "suite_seconds": {k: round(v, 1) for k, v in wall.items()},
        "reproducers": {f: [v.report(300) for v in vs] for f, vs in tally.failures.items()},
        "outputs_tests": outputs,
    }


# who owns the code a suite's failures are in (issue 12's split of the work)
OWNERS = {
    "cli": "src/taskcentric/cli.py, toc/cli_sweep.py (CLI arguments and main)",
    "task": "src/taskcentric/tasks/spec.py, schemas/task.py",
    "person": "src/taskcentric/models/human/person_file.py, schemas/person.py",
    "room": "src/taskcentric/models/room.py, schemas/room.py",
    "robot": "src/taskcentric/models/robot.py, schemas/robot.py",
    "result": "src/taskcentric/toc/result.py, toc/api.py",
    "lookup": "src/taskcentric/toc/lookup.py, toc/store.py",
}


def owner(suite: str) -> str:
    kind, _, what = suite.partition(":")
    return OWNERS["cli"] if kind == "cli" else OWNERS.get(what, "?")


def _markdown(tally: Tally, report: dict) -> str:
    o = report["outcomes"]
    lines = [f"# Fuzz failures ({report['commit']}, {report['inputs']} inputs, "
             f"{report['seconds']:.0f} s)", "",
             "Outcomes: " + ", ".join(f"{k} {v}" for k, v in o.items()), ""]
    for failure, vs in tally.failures.items():
        per = tally.failure_counts[failure]
        lines += [f"## {failure}: {sum(per.values())}", "",
                  ", ".join(f"`{s}` {n}" for s, n in sorted(per.items())), ""]
        by_suite: dict[str, list] = {}
        for v in vs:
            by_suite.setdefault(v.case.suite, []).append(v)
        for suite, items in sorted(by_suite.items()):
            lines.append(f"### {suite} ({per[suite]}; in {owner(suite)})")
            lines.append("")
            for v in items:
                lines += ["```", v.report(600), "```"]
            lines.append("")
    return "\n".join(lines) + "\n"


def _print(tally: Tally, report: dict) -> None:
    o = report["outcomes"]
    print(f"\n{report['inputs']} inputs in {report['seconds']:.0f} s: " + ", ".join(
        f"{k} {v}" for k, v in o.items()))
    for failure, vs in tally.failures.items():
        per = tally.failure_counts[failure]
        where = ", ".join(f"{s} {n}" for s, n in per.items())
        print(f"\n== {failure}: {sum(per.values())} ({where})")
        for v in vs[:12]:
            print("  " + v.report(300).replace("\n", "\n  "))
    if report["outputs_tests"] is not None:
        print(f"\noutput tests: {report['outputs_tests']['summary']}")


if __name__ == "__main__":
    sys.exit(main())
