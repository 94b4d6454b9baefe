"""The command-line contract (used by checks outside the test suite)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from taskcentric.cli import main
from taskcentric.kinematics.ikfast_backend import ikfast_fk
from taskcentric.spatial import quat_xyzw_to_matrix


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_fk_json_matches_ikfast(capsys):
    q = [0.3, 0.2, 1.0, -1.2, 0.5, -0.8, 2.0]
    code, out, _ = run(capsys, "fk", "--arm", "left", "--torso", "0.15", "--q",
                       ",".join(map(str, q)), "--json")
    assert code == 0
    d = json.loads(out)
    assert d["frame"] == "base_link" and set(d) == {"frame", "position", "quaternion_xyzw"}
    ref = ikfast_fk("left", 0.15, np.array(q))
    np.testing.assert_allclose(d["position"], ref[:3, 3], atol=1e-9)
    np.testing.assert_allclose(quat_xyzw_to_matrix(d["quaternion_xyzw"]), ref[:3, :3], atol=1e-9)


@pytest.mark.parametrize("arm", ["left", "right"])
def test_ik_json_round_trip(capsys, arm):
    q = np.array([0.2, 0.3, 0.5, -1.0, 0.4, -0.6, 0.1])
    if arm == "right":
        q[[0, 2]] *= -1
    T = ikfast_fk(arm, 0.1, q)
    from taskcentric.spatial import matrix_to_quat_xyzw

    quat = matrix_to_quat_xyzw(T[:3, :3])
    code, out, _ = run(capsys, "ik", "--arm", arm, "--torso", "0.1", "--position",
                       ",".join(map(str, T[:3, 3])), "--quaternion", ",".join(map(str, quat)),
                       "--json")
    assert code == 0
    sols = np.array(json.loads(out)["solutions"])
    assert sols.shape[1] == 7 and len(sols) >= 1
    for s in sols:
        Tq = ikfast_fk(arm, 0.1, s)
        assert np.abs(Tq[:3, 3] - T[:3, 3]).max() < 1e-6
    from taskcentric.kinematics.pr2_limits import PR2_SOFT_LIMITS

    lo, hi = PR2_SOFT_LIMITS[arm]
    cont = np.array([False, False, False, False, True, False, True])
    assert np.all((sols[:, ~cont] >= lo[~cont] - 1e-9) & (sols[:, ~cont] <= hi[~cont] + 1e-9))


def test_unreachable_ik_gives_no_solutions(capsys):
    code, out, _ = run(capsys, "ik", "--position", "3,0,0", "--quaternion", "0,0,0,1", "--json")
    assert code == 0 and json.loads(out) == {"solutions": []}


def test_tasks_list(capsys):
    code, out, _ = run(capsys, "tasks", "list", "--json")
    rows = json.loads(out)
    assert code == 0 and {r["name"] for r in rows} >= {"shaving", "wiping_mouth", "feeding"}


@pytest.mark.parametrize(
    "args,pattern",
    [
        (["fk", "--arm", "middle", "--q", "0,0,0,0,0,0,0"], "left"),
        (["fk", "--q", "1,2"], "7 comma-separated"),
        (["fk", "--q", "0,0,0,0,0,0,0", "--torso", "0.5"], r"\[0.0, 0.33\]"),
        (["ik", "--position", "1,0", "--quaternion", "0,0,0,1"], "3 comma-separated"),
        (["ik", "--position", "1,0,0", "--quaternion", "0,0,0,0"], "non-zero quaternion"),
        (["tasks", "show", "wiping_nose"], "wiping_mouth"),
        (["scene", "render", "--env", "kitchen", "--out", "x.png"], "bed_no_wall"),
        (["fk", "--q", "0,0,0,0,0,0,0", "--robot", "pr3"], "pr2"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, args, pattern):
    import re

    with pytest.raises(SystemExit) as ei:
        code = main(args)
        raise SystemExit(code)
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert re.search(pattern, err), err
    assert "Traceback" not in err


def test_no_traceback_from_the_installed_command(tmp_path):
    p = subprocess.run([sys.executable, "-m", "taskcentric.cli", "tasks", "show",
                        str(tmp_path / "nope.yaml")], capture_output=True, text=True)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and "no such task file" in p.stderr


def test_scene_render_writes_a_png_with_goals(tmp_path, capsys):
    out = tmp_path / "scene.png"
    code, _, _ = run(capsys, "scene", "render", "--env", "bed", "--task", "shaving",
                     "--width", "320", "--height", "240", "--out", str(out))
    assert code == 0 and out.stat().st_size > 10_000
    import matplotlib.image as mpimg

    img = mpimg.imread(out)
    # goal arrows are pure green-ish; the render has some of them
    green = (img[..., 1] > 0.6) & (img[..., 0] < 0.3) & (img[..., 2] < 0.35)
    assert green.sum() > 20


@pytest.mark.parametrize("chapter", ["chapter2", "chapter3"])
def test_report_only_names_a_folder_that_is_not_a_study(tmp_path, capsys, chapter):
    (tmp_path / "empty").mkdir()
    assert main(["reproduce", chapter, "--report-only", "--out", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "empty" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_report_only_rewrites_a_chapter3_report_without_a_store(tmp_path, capsys):
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "docs" / "chapter3_quick"
    dst = tmp_path / "chapter3_quick"
    shutil.copytree(src, dst)
    (dst / "report.md").write_text("stale\n")
    assert main(["reproduce", "chapter3", "--report-only", "--out", str(dst)]) == 0
    text = (dst / "report.md").read_text()
    assert text.startswith("# Chapter 3 study") and "How this figure was reached" in text
    assert "nothing recomputed" in capsys.readouterr().out
