"""Kill -9 a sweep and a study at random moments, resume them, and count what was lost.

Each cycle starts the command on a fresh folder, sends its process SIGKILL at a
seeded random moment (uniform over an uninterrupted run's wall time, measured
first), waits 3 s and counts the worker processes of the killed run still alive
(strays), reads the store, then reruns the same command to completion and reads
the store again. Per cycle:

* lost: samples stored when the run was killed and missing after the resume;
* duplicated: samples stored when it was killed that the resume computed again
  (their row changed), plus, for ``toc build``, samples it reports computing beyond
  those missing;
* resumed: the rerun exited 0 with every sample stored, a store that passes its
  checks and outputs that load (the lookup; the study's report);
* same as uninterrupted: every sample's decisive fields (configurations, score or
  success) equal the uninterrupted run's.

Prints a summary and writes JSON::

    python benchmarks/bench_faults.py --json docs/benchmarks/faults.json
    python benchmarks/bench_faults.py --sweep-kills 3 --study-kills 0   # a quick look

Linux only (it reads /proc to find the workers).
"""

from __future__ import annotations

import argparse
import os
import random
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from _common import write_json
from taskcentric import __version__

STRAY_GRACE_S = 3.0  # how long a worker of a killed run may take to die
RUN_TIMEOUT_S = 900.0


@dataclass(frozen=True)
class Scenario:
    """A resumable command: how to run it in a folder, where its store is, what it outputs."""

    name: str
    argv: Callable[[Path], list[str]]
    store: str  # file name in the folder
    decisive: tuple[str, ...]  # result fields an uninterrupted run must agree on
    outputs_ok: Callable[[Path], bool]


def sweep_scenario(*, task: str = "wiping_mouth", samples: int = 4, workers: int = 2,
                   method: str = "toc") -> Scenario:
    """``toc build``, quick budget, one configuration per sample, local workers."""
    task_args = ["--task-file", task] if task.endswith((".yaml", ".yml")) else ["--task", task]

    def argv(d: Path) -> list[str]:
        return [sys.executable, "-m", "taskcentric.cli", "toc", "build", *task_args,
                "--env", "bed", "--samples", str(samples), "--store", str(d / "sweep.sqlite"),
                "--budget", "quick", "--max-configs", "1", "--seed", "3", "--method", method,
                "--workers", str(workers), "--out", str(d / "lookup.json")]

    def outputs_ok(d: Path) -> bool:
        from taskcentric.toc.lookup import ConfigLookup

        try:
            return len(ConfigLookup.load(d / "lookup.json").results_) == samples
        except Exception:  # noqa: BLE001 - any failure to load is a failed resume
            return False

    return Scenario(f"toc build ({samples} samples, --workers {workers})", argv,
                    "sweep.sqlite", ("configs", "score"), outputs_ok)


def study_scenario(*, tasks: str = "wiping_mouth", methods: str = "toc,ik", trials: int = 12,
                   workers: int = 2) -> Scenario:
    """``reproduce chapter2 --budget quick`` on a small subset, local workers."""
    n_rows = len(tasks.split(",")) * len(methods.split(","))

    def argv(d: Path) -> list[str]:
        return [sys.executable, "-m", "taskcentric.cli", "reproduce", "chapter2", "--budget",
                "quick", "--envs", "bed", "--tasks", tasks, "--methods", methods, "--trials",
                str(trials), "--workers", str(workers), "--out", str(d / "study")]

    def outputs_ok(d: Path) -> bool:
        csv = d / "study" / "results.csv"
        return (d / "study" / "report.md").is_file() and csv.is_file() and (
            len(csv.read_text().strip().splitlines()) == n_rows + 1)

    return Scenario(f"reproduce chapter2 (quick, {tasks}, {methods}, --workers {workers})",
                    argv, "study/study.sqlite", ("configs", "success_rate"), outputs_ok)


# ---------------------------------------------------------------------------- processes


def children(pid: int) -> dict[int, str]:
    """pid -> command line of the processes whose parent is ``pid`` (from /proc)."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            ppid = int(stat[stat.rindex(")") + 2:].split()[1])
            if ppid == pid:
                out[int(d.name)] = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, ValueError):
            continue
    return out


def alive(pid: int) -> bool:
    """The process exists and is not a zombie (a zombie holds no memory)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def stored_rows(path: Path, decisive: Sequence[str]) -> dict[str, dict[str, str]]:
    """key -> digests identifying each stored computation; checked by the store on open."""
    from taskcentric.digest import digest
    from taskcentric.toc.store import ResultStore

    if not path.exists():
        return {}
    with ResultStore(path) as s:  # refuses a damaged store or row
        return {k: {"computation": digest([smp.finished, smp.result]),
                    "decisive": digest({f: smp.result.get(f) for f in decisive})}
                for k, smp in s.items()}


def _count_stored(path: Path) -> int:
    """Samples in a store being written (a cheap look, for the "stored" anchor)."""
    if not path.exists():
        return 0
    try:
        db = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=1.0)
        try:
            return int(db.execute("SELECT COUNT(*) FROM samples").fetchone()[0])
        finally:
            db.close()
    except sqlite3.Error:
        return 0


# ---------------------------------------------------------------------------- cycles


@dataclass
class Cycle:
    kill_at_s: float  # seconds after the anchor
    anchor: str  # "start", "workers" (the first worker exists), "stored" (a sample is)
    killed: bool = False  # False: the run ended before the moment
    t_kill_s: float = 0.0  # seconds after start
    run_seconds: float = 0.0  # how long the run took when it ended before its moment
    workers_at_kill: int = 0
    strays: int = 0
    stored_at_kill: int = 0
    lost: int = 0
    duplicated: int = 0
    resume_exit: int | None = None
    resumed: bool = False
    same_as_uninterrupted: bool | None = None
    resume_seconds: float = 0.0
    note: str = ""


def _run(argv: list[str], d: Path, log: str) -> tuple[int, float, str]:
    t0 = time.monotonic()
    with open(d / f"{log}.out", "w") as out, open(d / f"{log}.err", "w") as err:
        rc = subprocess.run(argv, stdout=out, stderr=err, timeout=RUN_TIMEOUT_S).returncode
    return rc, time.monotonic() - t0, (d / f"{log}.out").read_text()


def uninterrupted(scn: Scenario, root: Path) -> tuple[float, dict[str, dict[str, str]]]:
    """Wall time [s] and stored rows of one run from scratch."""
    d = root / "uninterrupted"
    d.mkdir(parents=True)
    rc, seconds, _ = _run(scn.argv(d), d, "run")
    if rc != 0 or not scn.outputs_ok(d):
        err = (d / "run.err").read_text()
        raise RuntimeError(f"the uninterrupted run failed (exit {rc}): {err}")
    return seconds, stored_rows(d / scn.store, scn.decisive)


def kill_cycle(scn: Scenario, d: Path, kill_at_s: float, anchor: str = "start",
               reference: dict[str, dict[str, str]] | None = None) -> Cycle:
    """Run, kill -9 at the moment, count strays, resume to completion, compare."""
    c = Cycle(kill_at_s, anchor)
    d.mkdir(parents=True)
    argv = scn.argv(d)
    store = d / scn.store
    with open(d / "killed.out", "w") as out, open(d / "killed.err", "w") as err:
        p = subprocess.Popen(argv, stdout=out, stderr=err)
        t0 = time.monotonic()
        t_anchor = t0 if anchor == "start" else None
        kids: dict[int, str] = {}
        while p.poll() is None:
            now = time.monotonic()
            if t_anchor is None:
                if anchor == "workers" and any("spawn_main" in v for v in children(p.pid).values()):
                    t_anchor = now
                elif anchor == "stored" and _count_stored(store) > 0:
                    t_anchor = now
            if t_anchor is not None and now - t_anchor >= kill_at_s:
                kids = children(p.pid)
                os.kill(p.pid, signal.SIGKILL)
                c.killed, c.t_kill_s = True, now - t0
                break
            time.sleep(0.02)
        p.wait()
        if not c.killed:
            c.run_seconds = time.monotonic() - t0
    c.workers_at_kill = sum("spawn_main" in v for v in kids.values())
    deadline = time.monotonic() + STRAY_GRACE_S
    while any(alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.05)
    strays = [k for k in kids if alive(k)]
    c.strays = len(strays)
    for k in strays:  # leave the machine clean for the next cycle
        try:
            os.kill(k, signal.SIGKILL)
        except OSError:
            pass
    try:
        before = stored_rows(store, scn.decisive)
    except Exception as e:  # noqa: BLE001 - a store the kill damaged is a finding
        c.note = f"store unreadable after the kill: {e}"
        before = {}
    c.stored_at_kill = len(before)
    rc, c.resume_seconds, out = _run(argv, d, "resume")
    c.resume_exit = rc
    try:
        after = stored_rows(store, scn.decisive)
    except Exception as e:  # noqa: BLE001
        c.note += f" store unreadable after the resume: {e}"
        after = {}
    c.lost = sum(k not in after for k in before)
    c.duplicated = sum(k in after and after[k]["computation"] != v["computation"]
                       for k, v in before.items())
    m = re.search(r"(\d+) optimized now", out)
    if m:  # toc build says what it computed: beyond the missing samples is duplication
        c.duplicated = max(c.duplicated, int(m.group(1)) - (len(after) - len(before)))
    complete = reference is None or set(after) == set(reference)
    c.resumed = rc == 0 and complete and scn.outputs_ok(d)
    if reference is not None:
        c.same_as_uninterrupted = all(after.get(k, {}).get("decisive") == v["decisive"]
                                      for k, v in reference.items())
    return c


@dataclass
class ScenarioReport:
    name: str
    kills: int
    uninterrupted_seconds: float | None
    samples: int | None
    cycles: list[Cycle] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        cs = self.cycles
        return {
            "scenario": self.name,
            "kills": sum(c.killed for c in cs),
            "runs_that_ended_before_their_moment": sum(not c.killed for c in cs),
            "kill_moments_s": [round(c.t_kill_s, 2) for c in cs if c.killed],
            "kills_with_workers_running": sum(c.workers_at_kill > 0 for c in cs),
            "finished_results_at_kills": sum(c.stored_at_kill for c in cs),
            "lost": sum(c.lost for c in cs),
            "duplicated": sum(c.duplicated for c in cs),
            "resumes_completed": sum(c.resumed for c in cs if c.killed),
            "resumes": sum(c.killed for c in cs),
            "same_as_uninterrupted": sum(bool(c.same_as_uninterrupted) for c in cs if c.killed),
            "stray_workers": sum(c.strays for c in cs),
            "uninterrupted_seconds": self.uninterrupted_seconds,
            "samples": self.samples,
        }


def run_scenario(scn: Scenario, root: Path, *, kills: int, rng: random.Random,
                 moments: Sequence[tuple[str, float, float]] | None = None,
                 reference: bool = True) -> ScenarioReport:
    """``kills`` cycles that each kill the run. ``moments``: (anchor, lo, hi) drawn in turn,
    the delay uniform in [lo, hi] s after the anchor; default uniform over the
    uninterrupted run's time. A run that ends before its moment (the machine got
    faster) is kept in the report and the cycle is drawn again over that run's time."""
    seconds, ref = uninterrupted(scn, root) if reference else (None, None)
    rep = ScenarioReport(scn.name, kills, seconds, len(ref) if ref is not None else None)
    i = n = 0
    span = float(seconds) if seconds is not None else 0.0
    while i < kills:
        if moments:
            anchor, lo, hi = moments[i % len(moments)]
        else:
            anchor, lo, hi = "start", 0.0, span
        c = kill_cycle(scn, root / f"cycle{n:02d}", rng.uniform(lo, hi), anchor, ref)
        n += 1
        rep.cycles.append(c)
        if not c.killed:
            span = min(span, c.run_seconds) if span else c.run_seconds
            print(f"      the run ended before its moment ({c.kill_at_s:.1f} s after {anchor}); "
                  "drawn again", flush=True)
            if moments or n > 3 * kills:
                i += 1  # anchored moments are the caller's choice: no second draw
            continue
        i += 1
        print(f"  {i:2d}/{kills} kill at {c.t_kill_s:5.1f} s ({c.workers_at_kill} workers, "
              f"{c.stored_at_kill} stored): lost {c.lost}, duplicated {c.duplicated}, strays "
              f"{c.strays}, resume {'completed' if c.resumed else 'FAILED'} in "
              f"{c.resume_seconds:.1f} s" + (f"; {c.note}" if c.note else ""), flush=True)
    return rep


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep-kills", type=int, default=20)
    ap.add_argument("--study-kills", type=int, default=20)
    ap.add_argument("--samples", type=int, default=4, help="samples of the sweep")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--keep", help="keep the runs' folders here (default: a temporary folder)")
    ap.add_argument("--json", help="write the figures here (e.g. docs/benchmarks/faults.json)")
    a = ap.parse_args(argv)
    if not Path("/proc/self/stat").exists():
        print("bench_faults needs Linux (/proc)", file=sys.stderr)
        return 2
    rng = random.Random(a.seed)
    root = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_faults."))
    reports = []
    try:
        for scn, kills in ((sweep_scenario(samples=a.samples, workers=a.workers), a.sweep_kills),
                           (study_scenario(workers=a.workers), a.study_kills)):
            if kills <= 0:
                continue
            print(f"{scn.name}: {kills} kills", flush=True)
            reports.append(run_scenario(scn, root / scn.store.split("/")[0].split(".")[0],
                                        kills=kills, rng=rng))
    finally:
        if not a.keep:
            shutil.rmtree(root, ignore_errors=True)
    out = {"version": __version__, "python": sys.version.split()[0], "seed": a.seed,
           "command": " ".join(["python", "benchmarks/bench_faults.py", *(argv or sys.argv[1:])]),
           "scenarios": [{**r.summary(), "cycles": [asdict(c) for c in r.cycles]}
                         for r in reports]}
    print()
    for r in reports:
        s = r.summary()
        print(f"{s['scenario']}: {s['kills']} kills ({s['kills_with_workers_running']} with "
              f"workers running, {s['finished_results_at_kills']} finished results at the "
              f"kills): {s['lost']} lost, {s['duplicated']} duplicated, "
              f"{s['resumes_completed']}/{s['resumes']} resumes completed, "
              f"{s['same_as_uninterrupted']}/{s['resumes']} equal to the uninterrupted run, "
              f"{s['stray_workers']} stray workers (uninterrupted run "
              f"{s['uninterrupted_seconds']:.1f} s)")
    if a.json:
        write_json(a.json, out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
