"""`taskcentric toc optimize` and `evaluate`: the result contract, pictures, reproducibility."""

import json

import pytest

from taskcentric.cli import main

KEYS = {"task", "env", "configs", "score", "reachability", "manipulability", "evaluations",
        "seconds", "seed", "version"}


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def quick_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("wm")
    assert main(["toc", "optimize", "--task", "wiping_mouth", "--env", "bed", "--budget", "quick",
                 "--max-configs", "1", "--seed", "3", "--quiet", "--out", str(out)]) == 0
    return out


def test_result_contract_and_pictures(quick_result):
    d = json.loads((quick_result / "result.json").read_text())
    assert KEYS <= set(d)
    assert d["task"] == "wiping_mouth" and d["env"] == "bed" and d["seed"] == 3
    c = d["configs"][0]
    assert set(c["base"]) == {"x", "y", "theta"} and "torso" in c
    assert set(c["bed"]) == {"height", "head_rest_deg"}
    assert 0 <= c["bed"]["head_rest_deg"] <= 75 and 0 <= c["bed"]["height"] <= 0.25
    assert d["reachability"] == 1.0  # the quick budget finds full reach for this task
    for png in ("configs.png", "score_map.png"):
        assert (quick_result / png).stat().st_size > 20_000


def test_evaluate_json(capsys, quick_result):
    code, out, _ = run(capsys, "toc", "evaluate", "--result", str(quick_result / "result.json"),
                       "--trials", "20", "--seed", "1", "--json")
    d = json.loads(out)
    assert code == 0 and set(d) == {"success_rate", "accuracy_mean", "accuracy_std", "trials"}
    assert d["trials"] == 20 and 0 <= d["success_rate"] <= d["accuracy_mean"] <= 1


def test_evaluate_says_what_the_rate_means(capsys, quick_result):
    code, out, _ = run(capsys, "toc", "evaluate", "--result", str(quick_result / "result.json"),
                       "--trials", "10", "--seed", "1")
    line = out.strip().splitlines()[-1]
    assert code == 0 and "% of 10 trials reach every goal of wiping_mouth" in line
    assert "x 2.5 cm, y 5.0 cm" in line and "1 cm / 5 deg" in line
    code, out, _ = run(capsys, "toc", "evaluate", "--result", str(quick_result / "result.json"),
                       "--trials", "10", "--error-model", "original_code")
    assert "no base error" in out.strip().splitlines()[-1]


def test_same_seed_same_result(tmp_path, quick_result):
    assert main(["toc", "optimize", "--task", "wiping_mouth", "--budget", "quick",
                 "--max-configs", "1", "--seed", "3", "--quiet", "--no-figures",
                 "--out", str(tmp_path)]) == 0
    a = json.loads((quick_result / "result.json").read_text())
    b = json.loads((tmp_path / "result.json").read_text())
    assert a["configs"] == b["configs"] and a["score"] == b["score"]


def test_user_task_and_person_files(tmp_path, capsys):
    task = tmp_path / "nose.yaml"
    task.write_text("name: touch_nose\ngoals:\n"
                    "- {frame: head, position: [0.17, 0, 0.0], quaternion_xyzw: [0, 0, 1, 0]}\n")
    person = tmp_path / "tall.yaml"
    person.write_text("name: tall\nsex: male\nstature_m: 1.9\nmass_kg: 90\n")
    out = tmp_path / "r"
    code, stdout, _ = run(capsys, "toc", "optimize", "--task-file", str(task), "--person-file",
                          str(person), "--budget", "quick", "--max-configs", "1", "--quiet",
                          "--no-figures", "--out", str(out))
    assert code == 0, stdout
    d = json.loads((out / "result.json").read_text())
    assert d["task"] == "touch_nose" and d["person"] == str(person)
    code, stdout, _ = run(capsys, "toc", "evaluate", "--result", str(out / "result.json"),
                          "--trials", "5", "--json")
    assert code == 0


@pytest.mark.parametrize("args,pattern", [
    (["toc", "optimize", "--task", "shave", "--out", "x"], "shaving"),
    (["toc", "optimize", "--env", "garage", "--out", "x"], "wheelchair"),
    (["toc", "optimize", "--bound", "bed/tilt=0,1", "--out", "x"], "bed/head_rest"),
    (["toc", "optimize", "--bound", "base_y=1,0", "--out", "x"], "LO <= HI"),
    (["toc", "optimize", "--max-configs", "3", "--out", "x"], "1 or 2"),
    (["toc", "optimize", "--robust-samples", "1", "--out", "x"], "draws >= 2"),
    (["toc", "evaluate", "--result", "missing.json"], "no such result file"),
    (["toc", "evaluate", "--result", "README.md"], "not valid JSON"),
])
def test_bad_toc_input(capsys, tmp_path, monkeypatch, args, pattern):
    import re

    monkeypatch.chdir(tmp_path)
    (tmp_path / "README.md").write_text("# not json")
    code, _, err = run(capsys, *args)
    assert code == 2 and re.search(pattern, err), err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
