"""Output that cannot be written, and output read by a pipe that closes early.

* ``taskcentric ... | head``: the reader goes away; no traceback on stderr.
* A full disk (a file-size limit on the child process, ``RLIMIT_FSIZE``), a path
  under a regular file and a folder that cannot be created: exit 2 with one line
  naming the path, and no output file left behind as if complete (neither the
  target nor a temporary beside it).

These run in child processes (a pipe and a resource limit are process-wide).
The writers run with their expensive parts replaced by canned results
(``fuzz_stubbed_cli.py``), so each command writes what it would after real work.
/dev/full is not used: the suite may run as root, and an atomic writer's
rename would then replace the device node.
"""

from __future__ import annotations

import json
import os
import resource
import shlex
import signal
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
EXE = Path(sys.executable).parent / "taskcentric"
CLI = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "taskcentric.cli"]
STUBBED = [sys.executable, str(HERE / "fuzz_stubbed_cli.py")]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONWARNINGS": ""}
BROKEN = ("Traceback", "BrokenPipeError", "Exception ignored")


def _start(cmd: list[str] | str, *, shell: bool = False, fsize: int | None = None,
           cwd: Path | None = None) -> subprocess.Popen:
    def limit() -> None:
        if fsize is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit: EFBIG
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.Popen(cmd, shell=shell, executable="/bin/bash" if shell else None,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            cwd=cwd, preexec_fn=limit)


def _finish(procs: list[subprocess.Popen], timeout: float = 120) -> list[tuple[int, str, str]]:
    out = []
    for p in procs:
        so, se = p.communicate(timeout=timeout)
        out.append((p.returncode, so, se))
    return out


# ---------------------------------------------------------------------------- | head


def pipe_commands(lookup: Path) -> list[list[str]]:
    return [
        ["tasks", "list"],
        ["tasks", "list", "--json"],
        ["tasks", "show", "feeding"],
        ["rooms", "list"],
        ["scene", "info", "--json"],
        ["toc", "query", "--lookup", str(lookup), "--person-x", "0", "--person-y", "0"],
        ["--help"],
    ]


def test_output_into_a_closed_pipe(fx):
    """``| head -n 0`` (the reader leaves at once) and ``| head -1``: no traceback."""
    runs = []
    for args in pipe_commands(fx.lookup):
        line = " ".join(shlex.quote(a) for a in [*CLI, *args])
        readers = ("head -n 0", "head -1") if args == ["tasks", "list"] else ("head -n 0",)
        for reader in readers:
            runs.append((f"{line} | {reader}", _start(f"{line} | {reader}", shell=True)))
    results = _finish([p for _, p in runs])
    bad = [f"{cmd}\n    stderr: {err.strip()[-500:]}" for (cmd, _), (_, _, err) in
           zip(runs, results) if any(b in err for b in BROKEN)]
    assert not bad, "a closed pipe gave a traceback:\n" + "\n".join(bad)
    first = results[1][1].splitlines()  # tasks list | head -1
    assert len(first) == 1 and first[0].strip(), "head -1 should still see the first line"


# ---------------------------------------------------------------------------- unwritable


def writers(base: Path) -> dict[str, tuple[list[str], list[str]]]:
    """Command -> (arguments with {OUT}, the files it writes relative to {OUT})."""
    return {
        "scene render": (["scene", "render", "--width", "64", "--height", "48", "--out", "{OUT}"],
                         [""]),
        "toc optimize": (["toc", "optimize", "--task", "wiping_mouth", "--budget", "quick",
                          "--no-figures", "--quiet", "--method", "toc", "--out", "{OUT}"],
                         ["result.json"]),
        "toc compare": (["toc", "compare", "--task", "wiping_mouth", "--budget", "quick",
                         "--envs", "bed,bed_no_wall", "--trials", "3", "--method", "toc",
                         "--out", "{OUT}"],
                        ["compare.md", "compare.json", "bed/result.json",
                         "bed_no_wall/result.json"]),
        "toc build": (["toc", "build", "--task", "wiping_mouth", "--samples", "3", "--budget",
                       "quick", "--method", "toc", "--store", str(base / "store.sqlite"),
                       "--out", "{OUT}"], [""]),
    }


def _target(base: Path, command: str, how: str) -> Path:
    name = {"scene render": "x.png", "toc optimize": "run", "toc compare": "cmp",
            "toc build": "lookup.json"}[command]
    if how == "under_a_file":
        (base / "a_file").write_text("x")
        return base / "a_file" / name
    if how == "no_such_root":
        return Path("/proc/taskcentric_fuzz") / name
    return base / how / name


def _leftovers(folder: Path, expected: list[Path]) -> list[str]:
    found = [str(p) for p in expected if p.exists()]
    if folder.is_dir():
        found += [str(p) for p in folder.rglob("*") if ".tmp" in p.name]
    return found


HOWS = ["disk_full", "under_a_file", "no_such_root"] + (
    ["read_only"] if os.geteuid() != 0 else [])


def _batch(tmp_path: Path, name: str, argvs: list[list[str]], fsize: int | None = None
           ) -> subprocess.Popen:
    spec = tmp_path / f"{name}.json"
    spec.write_text(json.dumps(argvs))
    return _start([*STUBBED, "--batch", str(spec)], fsize=fsize, cwd=tmp_path)


def _results(p: subprocess.Popen) -> list[dict]:
    so, se = p.communicate(timeout=300)
    assert p.returncode == 0 and so.strip(), f"the stubbed runner failed: {se[-2000:]}"
    return json.loads(so.strip().splitlines()[-1])


def _plan(tmp_path: Path, how: str) -> list[tuple[str, Path, Path, list[str], list[Path]]]:
    """(command, base folder, target, argv, files it would write) per writer."""
    plan = []
    for command, (args, files) in writers(tmp_path).items():
        base = tmp_path / how / command.replace(" ", "_")
        base.mkdir(parents=True)
        target = _target(base, command, "out" if how in ("ok", "disk_full", "read_only")
                         else how)
        if how in ("ok", "disk_full", "read_only"):
            target.parent.mkdir()
        if how == "read_only":
            target.parent.chmod(0o555)
        argv = [a.replace("{OUT}", str(target)).replace(str(tmp_path / "store.sqlite"),
                                                         str(base / "store.sqlite"))
                for a in args]
        plan.append((command, base, target, argv, [target / f if f else target
                                                   for f in files]))
    return plan


def test_unwritable_outputs(tmp_path):
    """Each writer: writes when it can; when it cannot (full disk, a path under a file, a
    folder that cannot be made, a read-only folder when not root), exit 2 with one line
    naming the path and nothing left that looks like a finished file."""
    plans = {how: _plan(tmp_path, how) for how in ["ok", *HOWS]}
    procs = {how: _batch(tmp_path, how, [p[3] for p in plan],
                         fsize=200 if how == "disk_full" else None)
             for how, plan in plans.items()}
    problems = []
    for how, plan in plans.items():
        for (_command, base, target, argv, files), r in zip(plan, _results(procs[how])):
            shown = f"[{how}] taskcentric " + " ".join(shlex.quote(a) for a in argv)
            code, err = r["code"], r["stderr"]
            if how == "ok":
                missing = [str(f) for f in files if not f.is_file()]
                if code != 0 or missing:
                    problems.append(f"{shown}\n    exit {code}, missing {missing}: "
                                    f"{err.strip()[-600:]!r}")
                continue
            lines = err.strip().splitlines()
            left = _leftovers(target if target.is_dir() else target.parent, files)
            if code != 2 or len(lines) != 1 or not lines[0].startswith("taskcentric"):
                problems.append(f"{shown}\n    exit {code}, stderr: {err.strip()[-600:]!r}")
            elif not any(p in lines[0] for p in (str(base), "/proc/taskcentric_fuzz")):
                problems.append(f"{shown}\n    the message does not name the path: {lines[0]}")
            if left:
                problems.append(f"{shown}\n    left behind: {left}")
    assert not problems, "\n".join(problems)
