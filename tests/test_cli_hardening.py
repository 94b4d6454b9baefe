"""Issue 12, the command line: every command ends in exit 2 with one line naming the
input, or success on an input that is truly valid; never a traceback, a hang, or
exit 0 on nonsense. One test per reported bug; in-process where possible."""

from __future__ import annotations

import errno
import itertools
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from taskcentric import cli
from taskcentric.cli import build_parser, main

SEED_MAX = 2**32 - 1
# a command's cheapest valid form per command that takes --seed (parsing only)
SEEDED = [
    ["toc", "optimize", "--out", "o"],
    ["toc", "evaluate", "--result", "r.json"],
    ["toc", "compare", "--out", "o"],
    ["toc", "build", "--task", "shaving", "--samples", "1", "--store", "s", "--out", "l"],
    ["reproduce", "chapter2", "--out", "o"],
]


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def refused(capsys, *args: str, match: str) -> str:
    """The command exits 2 with one line matching ``match`` and no traceback."""
    code, _, err = run(capsys, *args)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert re.search(match, err), err
    return err


def no_search(monkeypatch):
    """Fail the test if a TOC search starts (arguments must be checked before it)."""
    def boom(*a, **k):
        raise AssertionError("the search started before the arguments were checked")

    monkeypatch.setattr("taskcentric.toc.api.optimize", boom)


@pytest.fixture(autouse=True)
def _no_long_runs(monkeypatch):
    """No test here runs a search, a sweep or a study: each would mean a flag was let
    through (and would take minutes)."""
    no_search(monkeypatch)
    for target in ("taskcentric.toc.sweep.run_sweep", "taskcentric.evaluation.study.run_study"):
        monkeypatch.setattr(target, lambda *a, **k: pytest.fail("a sweep or study started"))


# ---------------------------------------------------------------------------- main()


@pytest.mark.parametrize("err,match", [
    (PermissionError(errno.EACCES, "Permission denied", "/data/out/result.json"),
     r"/data/out/result\.json: Permission denied"),
    (OSError(errno.ENOSPC, "No space left on device", "/data/out/x.png"),
     r"/data/out/x\.png: No space left on device"),
    (IsADirectoryError(errno.EISDIR, "Is a directory", "/data/out"), r"/data/out: Is a directory"),
    (FileNotFoundError(errno.ENOENT, "No such file or directory", "/nope/x"),
     r"/nope/x: No such file or directory"),
])
def test_os_errors_are_one_line_naming_the_path(capsys, monkeypatch, err, match):
    def fail(args):
        raise err

    monkeypatch.setattr(cli, "cmd_rooms_list", fail)
    refused(capsys, "rooms", "list", match=r"^taskcentric: error: " + match)


def test_an_unexpected_error_is_exit_3_and_says_it_is_a_bug(capsys, monkeypatch):
    def fail(args):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(cli, "cmd_rooms_list", fail)
    monkeypatch.delenv("TASKCENTRIC_DEBUG", raising=False)
    code, _, err = run(capsys, "rooms", "list")
    assert code == 3 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("taskcentric: internal error: ZeroDivisionError: division by zero")
    assert "this is a bug, please report it" in err and "TASKCENTRIC_DEBUG=1" in err
    monkeypatch.setenv("TASKCENTRIC_DEBUG", "1")  # the traceback, for the bug report
    with pytest.raises(ZeroDivisionError):
        main(["rooms", "list"])


@pytest.mark.parametrize("exc,code,match", [
    (RecursionError("maximum recursion depth exceeded"), 2, "nested too deeply"),
    (MemoryError("Unable to allocate 32.8 GiB"), 2, r"out of memory \(Unable to allocate"),
    (KeyboardInterrupt(), 130, "interrupted"),
])
def test_recursion_memory_and_interrupt_are_clean(capsys, monkeypatch, exc, code, match):
    def fail(args):
        raise exc

    monkeypatch.setattr(cli, "cmd_rooms_list", fail)
    got, _, err = run(capsys, "rooms", "list")
    assert got == code and re.search(match, err) and "Traceback" not in err, err


def test_bad_arguments_return_2_and_help_returns_0(capsys):
    assert main(["fk"]) == 2  # argparse's own errors come back as codes, not SystemExit
    assert main(["--version"]) == 0
    assert "taskcentric" in capsys.readouterr().out


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "taskcentric.cli", *args]


def test_output_piped_into_head_prints_no_traceback():
    # head -1 reads a line and exits; head -n 0 exits before the command first writes
    cmd = " ".join(_cli("tasks", "list"))
    for pipe, lines in (("head -1", 1), ("head -n 0", 0)):
        p = subprocess.run(["sh", "-c", f"{cmd} | {pipe}"], capture_output=True, text=True,
                           timeout=60)
        assert p.stderr == "" and len(p.stdout.splitlines()) == lines, p.stderr


@pytest.mark.parametrize("unbuffered", [True, False])
def test_a_json_command_whose_reader_has_gone_exits_quietly(unbuffered):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONUNBUFFERED",
                                                             "TASKCENTRIC_DEBUG")}
    if unbuffered:  # print() then fails at once; buffered, at the final flush
        env["PYTHONUNBUFFERED"] = "1"
    proc = subprocess.Popen(_cli("tasks", "list", "--json"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and err == "", err


# ---------------------------------------------------------------------------- user files


@pytest.mark.parametrize("content,match", [
    (b"name: x\n\xff\xfe\n", "not UTF-8"),
    (b"a: " + b"[" * 200 + b"]" * 200 + b"\n", "nesting deeper"),
    (b"name: tall\nsex: male\nstature_m: 1" + b"0" * 400 + b"\nmass_kg: 90\n", "401 digits"),
])
@pytest.mark.parametrize("flag", ["--task-file", "--env-file", "--person-file"])
def test_malformed_files_name_the_file(capsys, tmp_path, content, match, flag):
    f = tmp_path / "bad.yaml"
    f.write_bytes(content)
    if flag == "--task-file":
        refused(capsys, "tasks", "show", str(f), match=rf"bad\.yaml.*{match}")
    else:
        refused(capsys, "scene", "info", flag, str(f), match=rf"bad\.yaml.*{match}")


def test_mujoco_compile_errors_name_the_files(capsys, tmp_path):
    import taskcentric

    bed = Path(taskcentric.__file__).parent / "data" / "rooms" / "bed.yaml"
    room = bed.read_text().replace("spec: {}", "spec: {base_width: -1.0}")
    assert "base_width" in room
    (tmp_path / "neg.yaml").write_text(room)
    refused(capsys, "scene", "info", "--env-file", str(tmp_path / "neg.yaml"), match=r"neg\.yaml")


def test_mujoco_errors_raised_by_the_scene_are_caught(capsys, monkeypatch):
    import mujoco

    def compile_fails(*a, **k):
        raise mujoco.FatalError("mj_stackAlloc: out of memory")

    monkeypatch.setattr("taskcentric.models.scene.Scene", compile_fails)
    refused(capsys, "scene", "info", match=r"bed \+ male_50th \+ pr2: MuJoCo cannot build")


# ---------------------------------------------------------------------------- fk / ik


def test_ik_step_far_too_small_is_refused_not_run(capsys):
    refused(capsys, "ik", "--position", "0.6,0.2,0.8", "--quaternion", "0,0,0,1",
            "--step", "1e-9", match=r"--step: '1e-9' is not valid; expected .*\[0\.001, 1\]")


@pytest.mark.parametrize("q,match", [
    ("10,0.2,1,-1,0,-0.5,0", r"--q q1 \(l_shoulder_pan_joint\) = 10\.0 .*\[-0\.7146, 2\.285\] "
                             r"rad; values are radians"),
    ("0.3,0.2,1,-90,0,-0.5,0", r"q4 \(l_elbow_flex_joint\) = -90\.0 .*\[-2\.321, 0\] rad"),
    ("0.3,0.2,1,0.5,0,-0.5,0", r"q4 \(l_elbow_flex_joint\) = 0\.5"),
    ("0.3,0.2,1,-1,0,-0.5,nan", "7 comma-separated finite numbers"),
])
def test_fk_refuses_joint_angles_outside_their_limits(capsys, q, match):
    refused(capsys, "fk", "--q", q, match=match)


def test_fk_takes_any_angle_of_a_continuous_joint(capsys):
    code, out, _ = run(capsys, "fk", "--q", "0.3,0.2,1,-1,100,-0.5,-250", "--json")
    assert code == 0 and json.loads(out)["frame"] == "base_link"


def test_torso_outside_the_robots_range(capsys):
    refused(capsys, "scene", "render", "--torso", "5", "--out", "x.png",
            match=r"--torso = 5\.0 .*\[0\.0, 0\.33\] m")


# ---------------------------------------------------------------------------- toc optimize


@pytest.mark.parametrize("args,match", [
    (["--bound", "base_theta=0,90"],
     r"--bound base_theta = '0,90' .*radians within the room's \[-6\.283, 6\.283\] rad "
     r"\(for degrees use --bound-deg base_theta=0,90\)"),
    (["--bound", "bed/head_rest=55,75"], r"for degrees use --bound-deg bed/head_rest=55,75"),
    (["--bound-deg", "base_x=30,100"], r"--bound-deg .*base_x is a length: use --bound base_x"),
    (["--bound-deg", "torso=0,10"], r"torso is a length"),
    (["--bound", "bed/tilt=0,1"], r"--bound = 'bed/tilt' .*did you mean 'bed/height'\?\), one of: "
                                  r"base_theta, base_x, base_y, bed/head_rest, bed/height, torso"),
    (["--bound", "person/offset_x=0,0.1"], r"person/offset_x is uncontrollable there"),
    (["--bound", "base_x=5,9"], r"--bound base_x = '5,9' .*overlapping the room's \[0\.3, 3\] m"),
    (["--bound-deg", "bed/head_rest=80,90"], r"overlapping the room's \[0, 75\] deg"),
    (["--task", "feeding", "--bound-deg", "bed/head_rest=0,30"],
     r"overlapping the task's \[55, 75\] deg"),
    (["--bound", "base_y=-1,0", "--bound", "base_y=-1.5,0"], r"base_y is bounded twice"),
    (["--bound", "base_y=-inf,0"], r"--bound base_y = '-inf,0' .*finite numbers"),
    (["--bound", "base_y"], r"NAME=LO,HI"),
])
def test_bounds_are_checked_against_the_room_before_the_search(capsys, monkeypatch, tmp_path,
                                                                  args, match):
    refused(capsys, "toc", "optimize", *args, "--out", str(tmp_path / "r"), match=match)
    assert not (tmp_path / "r").exists()  # nothing written either


def test_bounds_in_range_are_converted_and_clipped():
    from taskcentric.cli_args import parse_bounds
    from taskcentric.models.scene import Scene

    scene = Scene("bed")
    b = parse_bounds(scene, ["base_y=-5,0", "base_theta=-7,0"], ["bed/head_rest=55,90"])
    assert b["base_y"] == (-1.7, 0.0)  # a length range reaching out of the room: clipped
    assert b["base_theta"] == pytest.approx((-2 * np.pi, 0.0))  # within 10 % of the span
    assert b["bed/head_rest"] == pytest.approx((np.radians(55), np.radians(75)))


@pytest.mark.parametrize("args,match", [
    (["toc", "optimize", "--env", "wheelchair", "--env-file", "r.yaml", "--out", "o"],
     "argument --env-file: not allowed with argument --env"),
    (["toc", "optimize", "--task", "shaving", "--task-file", "t.yaml", "--out", "o"],
     "argument --task-file: not allowed with argument --task"),
    (["toc", "compare", "--person", "female_50th", "--person-file", "p.yaml", "--out", "o"],
     "argument --person-file: not allowed with argument --person"),
    (["scene", "render", "--task", "shaving", "--task-file", "t.yaml", "--out", "x.png"],
     "--task-file: not allowed"),
    (["scene", "info", "--env", "wheelchair", "--env-file", "r.yaml"], "--env-file: not allowed"),
    (["toc", "build", "--task", "shaving", "--task-file", "t.yaml", "--samples", "1",
      "--store", "s", "--out", "l"], "--task-file: not allowed"),
    (["toc", "build", "--task", "shaving", "--person", "p", "--person-file", "p.yaml",
      "--samples", "1", "--store", "s", "--out", "l"], "--person-file: not allowed"),
    (["reproduce", "chapter2", "--workers", "2", "--scheduler", "tcp://h:1", "--out", "o"],
     "--scheduler: not allowed with argument --workers"),
    (["scene", "render", "--base", "1,0,0", "--set", "base_x=1", "--out", "x.png"],
     r"--set = 'base_x=1' .*base_x given once \(it is also set by --base\)"),
])
def test_conflicting_options(capsys, args, match):
    refused(capsys, *args, match=match)


def test_the_seed_range_is_the_same_for_every_command(capsys):
    parser = build_parser()
    for argv in SEEDED:
        assert parser.parse_args([*argv, "--seed", str(SEED_MAX)]).seed == SEED_MAX
        for bad in ("-1", str(SEED_MAX + 1), "1.5", "9" * 401):
            refused(capsys, *argv, "--seed", bad,
                    match=r"argument --seed: .* is not valid; expected a whole number in "
                          rf"\[0, {SEED_MAX}\]")


def test_evaluate_takes_the_seeds_optimize_takes(capsys, tmp_path, monkeypatch):
    """--seed -1 used to crash evaluate (NumPy) and work in optimize; now both refuse it
    the same way, and both run with the largest seed."""
    for argv in (["toc", "evaluate", "--result", "r.json"], ["toc", "optimize", "--out", "o"]):
        refused(capsys, *argv, "--seed", "-1", match=r"--seed: '-1' is not valid")
    from taskcentric.toc.montecarlo import monte_carlo

    seen = {}

    def mc(*a, seed, **k):
        seen["seed"] = seed
        return monte_carlo(*a, seed=seed, **k)

    result = {"task": "wiping_mouth", "env": "bed", "configs": [
        {"base": {"x": 0.6, "y": -0.8, "theta": 1.57}, "torso": 0.2,
         "bed": {"height": 0.1, "head_rest_deg": 30.0}}]}
    (tmp_path / "r.json").write_text(json.dumps(result))
    monkeypatch.setattr("taskcentric.toc.api.monte_carlo", mc)
    code, out, err = run(capsys, "toc", "evaluate", "--result", str(tmp_path / "r.json"),
                         "--trials", "2", "--seed", str(SEED_MAX), "--json")
    assert code == 0 and seen["seed"] == SEED_MAX and json.loads(out)["trials"] == 2, err


@pytest.mark.parametrize("args,match", [
    (["toc", "evaluate", "--result", "r.json", "--trials", "0"], r"--trials: '0'.*\[1, 1000000\]"),
    (["toc", "evaluate", "--result", "r.json", "--trials", "10000001"], r"--trials"),
    (["toc", "compare", "--trials", "-5", "--out", "o"], r"--trials"),
    (["reproduce", "chapter2", "--workers", "0", "--out", "o"], r"--workers: '0'.*\[1, 256\]"),
    (["reproduce", "chapter2", "--workers", "257", "--out", "o"], r"--workers"),
    (["toc", "build", "--task", "shaving", "--samples", "0", "--store", "s", "--out", "l"],
     r"--samples: '0'"),
    (["toc", "build", "--task", "shaving", "--samples", "1", "--workers", "1000", "--store", "s",
      "--out", "l"], r"--workers"),
    (["toc", "optimize", "--robust-samples", "100000", "--out", "o"], r"--robust-samples"),
    (["toc", "optimize", "--max-configs", "0", "--out", "o"], r"--max-configs: '0'.*1 or 2"),
    (["scene", "render", "--width", "0", "--out", "x.png"], r"--width: '0'.*\[16, 4096\]"),
    (["scene", "render", "--height", "100000", "--out", "x.png"], r"--height"),
    (["scene", "render", "--torso", "nan", "--out", "x.png"], r"--torso: 'nan'.*finite"),
    (["ik", "--position", "1,0,0", "--quaternion", "0,0,0,1", "--torso", "inf"], r"--torso"),
    (["scene", "render", "--base", "1e400,0,0", "--out", "x.png"], r"--base .*finite"),
])
def test_numbers_are_finite_and_in_range(capsys, args, match):
    refused(capsys, *args, match=match)


def test_base_and_set_values_are_in_the_rooms_units(capsys, tmp_path):
    out = str(tmp_path / "x.png")
    refused(capsys, "scene", "render", "--base", "1,0,90", "--out", out,
            match=r"--base theta = 90\.0 .*\[-6\.283, 6\.283\] rad \(theta is in radians\)")
    refused(capsys, "scene", "render", "--set", "bed/head_rest=60", "--out", out,
            match=r"--set bed/head_rest = '60' .*\[0, 1\.309\] rad; values are radians "
                  r"\(60 deg = 1\.047 rad\)")
    refused(capsys, "scene", "render", "--set", "bed/leg_rest=0.2", "--out", out,
            match=r"bed/leg_rest is fixed at 0")
    refused(capsys, "scene", "render", "--set", "bed/tilt=0.2", "--out", out,
            match=r"did you mean 'bed/height'")
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------------------- comma lists


@pytest.mark.parametrize("args,match", [
    (["reproduce", "chapter2", "--tasks", ","], r"--tasks = ',' .*without empty items"),
    (["reproduce", "chapter2", "--tasks", ""], r"--tasks = '' .*without empty items"),
    (["reproduce", "chapter2", "--tasks", "shaving,,feeding"], r"without empty items"),
    (["reproduce", "chapter2", "--tasks", "shaving,shaving"], r"'shaving' is given twice"),
    (["reproduce", "chapter2", "--tasks", "shavin"], r"did you mean 'shaving'\?\), one of: "
                                                     r"adjusting_blanket"),
    (["reproduce", "chapter2", "--envs", ""], r"--envs = '' .*without empty items"),
    (["reproduce", "chapter2", "--envs", "bed,kitchen"],
     r"--envs = 'kitchen' .*one of: bed, bed_fixed"),
    (["reproduce", "chapter2", "--methods", "toc,ikk"], r"did you mean 'ik'"),
    (["reproduce", "chapter2", "--methods", "ik"], r"includes toc"),
    (["reproduce", "chapter2", "--envs", "wheelchair", "--tasks", "cleaning_legs"],
     r"not a wheelchair task"),
    (["toc", "compare", "--envs", "bed"], r"--envs = 'bed' .*2 or more"),
    (["toc", "compare", "--envs", "bed,bed"], r"'bed' is given twice"),
    (["toc", "compare", "--envs", ",bed"], r"without empty items, e\.g\. bed,bed_no_wall"),
])
def test_comma_lists(capsys, monkeypatch, tmp_path, args, match):
    refused(capsys, *args, "--out", str(tmp_path / "o"), match=match)
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------- --out


@pytest.mark.parametrize("argv", [
    ["toc", "optimize"], ["toc", "compare"], ["reproduce", "chapter2"], ["scene", "render"],
    ["toc", "build", "--task", "shaving", "--samples", "1", "--store", "s.sqlite"],
])
def test_out_empty_or_a_file(capsys, monkeypatch, tmp_path, argv):
    monkeypatch.chdir(tmp_path)
    refused(capsys, *argv, "--out", "", match=r"--out.*'' is not valid; expected a .*empty")
    assert list(tmp_path.iterdir()) == []
    if argv[:2] in (["toc", "build"], ["scene", "render"]):
        return  # these write files: a file is what --out names
    (tmp_path / "taken").write_text("x")
    refused(capsys, *argv, "--out", "taken", match=r"--out = 'taken' .*a folder \(it exists as a "
                                                   r"file\)")


def test_build_out_and_store(capsys, tmp_path):
    common = ["toc", "build", "--task", "shaving", "--samples", "1"]
    (tmp_path / "d").mkdir()
    refused(capsys, *common, "--store", str(tmp_path / "s"), "--out", str(tmp_path / "s"),
            match=r"--out .*a file other than --store")
    refused(capsys, *common, "--store", str(tmp_path / "d"), "--out", str(tmp_path / "l.json"),
            match=r"--store .*names a folder")
    refused(capsys, *common, "--store", str(tmp_path / "s"), "--out", str(tmp_path / "no/l.json"),
            match=r"--out .*existing folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


@pytest.mark.parametrize("out,match", [
    ("shot", r"--out = '.*shot' .*ending in \.png, e\.g\. shot\.png"),
    ("folder", r"--out = '.*folder' .*names a folder"),
    ("folder/", r"names a folder"),
    ("missing/x.png", r"an existing folder"),
])
def test_scene_render_out_must_be_a_png_path(capsys, tmp_path, out, match):
    (tmp_path / "folder").mkdir()
    refused(capsys, "scene", "render", "--out", str(tmp_path / out), match=match)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder"]


def test_scene_render_writes_exactly_the_path_it_prints(capsys, tmp_path):
    out = tmp_path / "Shot.PNG"
    code, stdout, _ = run(capsys, "scene", "render", "--width", "64", "--height", "48",
                          "--out", str(out))
    assert code == 0 and stdout.strip() == f"wrote {out}"
    assert [p.name for p in tmp_path.iterdir()] == ["Shot.PNG"]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _disk_full(monkeypatch):
    def fsync(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", fsync)


def test_full_disk_leaves_no_partial_png(capsys, monkeypatch, tmp_path):
    out = tmp_path / "x.png"
    out.write_bytes(b"the old picture")
    _disk_full(monkeypatch)
    refused(capsys, "scene", "render", "--width", "64", "--height", "48", "--out", str(out),
            match=rf"cannot write {re.escape(str(out))}: the disk is full")
    assert [p.name for p in tmp_path.iterdir()] == ["x.png"]  # no temporary file left
    assert out.read_bytes() == b"the old picture"  # and the old file untouched


def _fake_optimize(task, env, **kw):
    return {"task": "wiping_mouth", "env": env, "n_configs": 1, "score": 0.5,
            "reachability": 1.0, "manipulability": 0.2, "seconds": 0.1, "evaluations": 10,
            "reason": "fake", "configs": [{"base": {"x": 0.6, "y": -0.8, "theta": 1.57},
                                           "torso": 0.2, "bed": None}]}


class _FakeMc:
    success_rate, accuracy_mean, accuracy_std, trials = 0.5, 0.75, 0.1, 2

    def summary(self):
        return {"success_rate": 0.5, "accuracy_mean": 0.75, "accuracy_std": 0.1, "trials": 2}


@pytest.mark.parametrize("fail_at", ["result.json", "compare.md", "compare.json"])
def test_full_disk_in_compare_leaves_no_partial_files(capsys, monkeypatch, tmp_path, fail_at):
    monkeypatch.setattr("taskcentric.toc.api.optimize", _fake_optimize)
    monkeypatch.setattr("taskcentric.toc.api.evaluate", lambda *a, **k: _FakeMc())
    import taskcentric.fileio as fileio

    real = fileio.atomic_write_bytes

    def write(path, data):
        if Path(path).name == fail_at:
            _disk_full(monkeypatch)
        return real(path, data)

    monkeypatch.setattr(fileio, "atomic_write_bytes", write)
    out = tmp_path / "cmp"
    refused(capsys, "toc", "compare", "--envs", "bed,bed_no_wall", "--out", str(out),
            match=r"cannot write .*" + re.escape(fail_at) + ": the disk is full")
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert not any(f.endswith(".tmp") or ".tmp." in f or fail_at in f for f in files), files


def test_compare_writes_its_tables_with_the_task_name(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr("taskcentric.toc.api.optimize", _fake_optimize)
    monkeypatch.setattr("taskcentric.toc.api.evaluate", lambda *a, **k: _FakeMc())
    task = tmp_path / "mine.yaml"
    task.write_text("name: touch_nose\ngoals:\n"
                    "- {frame: head, position: [0.17, 0, 0.0], quaternion_xyzw: [0, 0, 1, 0]}\n")
    code, _, err = run(capsys, "toc", "compare", "--task-file", str(task), "--envs",
                       "bed,bed_no_wall", "--out", str(tmp_path / "c"))
    assert code == 0, err
    assert (tmp_path / "c" / "compare.md").read_text().startswith("# touch_nose: rooms compared")
    assert len(json.loads((tmp_path / "c" / "compare.json").read_text())) == 2


def test_unwritable_out_is_one_line(capsys, monkeypatch, tmp_path):
    refused(capsys, "toc", "optimize", "--out", "/proc/taskcentric/r",
            match=r"cannot write /proc/taskcentric/r: ")
    refused(capsys, "toc", "optimize", "--out", "/dev/null/r",
            match=r"cannot write /dev/null/r: a part of the path is a file")
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        refused(capsys, "toc", "optimize", "--out", str(ro / "r"), match="no permission")


# ---------------------------------------------------------------------------- toc query


@pytest.fixture()
def grid_lookup(tmp_path) -> Path:
    """A 3 x 3 grid lookup over person offsets of +-0.15 m (sample spacing 0.15 m)."""
    from taskcentric.toc.lookup import ConfigLookup

    g = [-0.15, 0.0, 0.15]
    X = np.array(list(itertools.product(g, g)))
    res = [{"configs": [{"base": {"x": 1.0, "y": -0.8, "theta": 0.0}, "torso": 0.2,
                         "bed": None}], "score": float(i), "reachability": 1.0}
           for i in range(len(X))]
    path = tmp_path / "grid.json"
    ConfigLookup().fit(X, res, feature_names=["person/offset_x", "person/offset_y"]).save(path)
    return path


@pytest.mark.parametrize("x,y,match", [
    ("50", "0", r"--person-x = 50\.0 .*sampled over, \[-0\.15, 0\.15\] m, or at most 0\.075 m"),
    ("0", "-0.23", r"--person-y = -0\.23 .*\[-0\.15, 0\.15\] m"),
    ("nan", "0", r"--person-x: 'nan' is not valid; expected a finite number"),
    ("0", "1e401", r"--person-y: '1e401'"),
])
def test_query_far_outside_the_sampled_region(capsys, grid_lookup, x, y, match):
    refused(capsys, "toc", "query", "--lookup", str(grid_lookup), "--person-x", x,
            "--person-y", y, match=match)


def test_query_just_outside_the_grid_is_answered(capsys, grid_lookup):
    # half the sample spacing outside: no farther from a sample than a query inside
    code, out, _ = run(capsys, "toc", "query", "--lookup", str(grid_lookup), "--person-x",
                       "0.22", "--person-y", "-0.2", "--json")
    ans = json.loads(out)
    assert code == 0 and ans["sample"] == {"person/offset_x": 0.15, "person/offset_y": -0.15}
