"""``taskcentric dressing``: participants, a pull, fig44; bad input exits 2 with one line."""

from __future__ import annotations

import csv
import json

import pytest

from taskcentric.cli import main
from taskcentric.dressing.participant import builtin_participants


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_participants_one_name_a_line(capsys):
    code, out, _ = run(capsys, "dressing", "participants")
    assert code == 0
    assert out.split() == list(builtin_participants())


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        (("--participant", "participant9", "--pose", "90,90,0,0"),
         r"participant = 'participant9' is not valid; expected one of: male_50th, participant0"),
        (("--participant", "participant0", "--arm", "right", "--pose", "90,0,0,10"),
         r"--pose = \[90\.0, 0\.0, 0\.0, 10\.0\] is not valid; expected a right-arm pose of "
         r"participant0 within its range of motion: elbow = 10 breaks \[30, 135\] deg"),
        (("--pose", "90,0,0"), r"--pose = '90,0,0' is not valid; expected 4 comma-separated"),
        (("--pose", "90,120,0,0"), r"shoulder_y = 120 breaks \[-10, 100\] deg"),
        (("--pose", "90,90,0,0", "--offset", "0,3"), r"--offset = '0,3' .*\[-0\.5, 0\.5\] m"),
    ],
)
def test_bad_pull_input_exits_2_with_one_line(capsys, args, pattern):
    import re

    code, out, err = run(capsys, "dressing", "pull", *args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert re.search(pattern, err), err


def test_bad_participant_file_exits_2(capsys, tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("name: x\nsleeves_needing_help: [left]\narm: {forearm_length: 0}\n")
    code, _, err = run(capsys, "dressing", "pull", "--participant-file", str(f), "--pose",
                       "90,90,0,0")
    assert code == 2
    assert "p.yaml: arm.forearm_length = 0 is not valid; expected a number > 0.02" in err


def test_fig44_writes_csv_png_json(capsys, tmp_path):
    code, out, _ = run(capsys, "dressing", "fig44", "--angles", "0", "--z-offsets", "0.03,0.10",
                       "--quiet", "--out", str(tmp_path))
    assert code == 0, out
    rows = list(csv.DictReader(open(tmp_path / "fig_4_4.csv")))
    assert [(r["z_m"], r["outcome"]) for r in rows] == [("0.03", "caught"), ("0.1", "success")]
    assert rows[0]["reason"] == "tool_collision"
    rec = json.loads((tmp_path / "fig_4_4.json").read_text())
    assert rec["counts"] == {"success": 1, "caught": 1, "missed": 0}
    assert (tmp_path / "fig_4_4.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
