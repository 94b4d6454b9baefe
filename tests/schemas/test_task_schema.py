"""The task file schema: typos, units, ranges and names are refused with the field path."""

from __future__ import annotations

import time

import pytest

from taskcentric.errors import InvalidInputError, ModelFileError
from taskcentric.tasks import list_tasks, load_task
from taskcentric.tasks.spec import parse_task

GOAL = "{frame: head, position: [0.1, 0, 0]}"


def _load(tmp_path, text: str, name: str = "t.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return load_task(str(p))


@pytest.mark.parametrize(
    ("body", "pattern"),
    [
        # the typo that used to give the identity orientation silently
        ("goals:\n- {frame: head, position: [0, 0, 0], quaternion: [0, 0, 1, 0]}\n",
         r"goals\[0\]\.quaternion is not a field.*did you mean 'quaternion_xyzw'"),
        # the misspelt constraint that used to be dropped
        (f"goals:\n- {GOAL}\nconstraints:\n  bed/head_rst: {{bounds_deg: [55, 75]}}\n",
         r"constraints\.bed/head_rst = .*did you mean 'bed/head_rest'"),
        ("goals:\n- {frame: hed, position: [0, 0, 0]}\n",
         r"goals\[0\]\.frame = 'hed'.*did you mean 'head'"),
        ("goals:\n- {frame: head, position: [0, .nan, 0]}\n", r"goals\[0\]\.position\[1\].*finite"),
        ("goals:\n- {frame: head, position: [0, '1', 0]}\n", r"position\[1\] = '1'.*a number"),
        ("goals:\n- {frame: head, position: [0, true, 0]}\n", r"position\[1\] = True.*a number"),
        ("goals:\n- {frame: head, position: [0, 30, 0]}\n", r"position\[1\] = 30.*<= 2"),
        (f"goals:\n- {GOAL}\nweights: [1, 2]\n", r"weights.*one weight per goal"),
        (f"goals:\n- {GOAL}\nweights: [-1]\n", r"weights\[0\].*>= 0"),
        (f"goals:\n- {GOAL}\nweights: [0]\n", r"weights.*not all zero"),
        ("goals: []\n", r"goals.*at least 1"),
        (f"goals:\n- {GOAL}\nconstraints:\n  bed/height: {{bounds: [0, 1], bounds_deg: [0, 1]}}\n",
         r"constraints\.bed/height.*exactly one of"),
        (f"goals:\n- {GOAL}\narm: Left\n", r"arm = 'Left'.*did you mean 'left'"),
        (f"goals:\n- {GOAL}\nextra: 1\n", r"extra is not a field"),
        (f"goals:\n- {GOAL}\nname: other\n", r"duplicate key 'name'"),
        (f"goals:\n- {GOAL}\ndescription: &a x\ntitle: *a\n", r"anchors"),
    ],
)
def test_bad_task_fields_name_the_field(tmp_path, body, pattern):
    with pytest.raises((InvalidInputError, ModelFileError), match=pattern) as ei:
        _load(tmp_path, "name: t\n" + body)
    assert str(tmp_path / "t.yaml") in str(ei.value)
    assert "\n" not in str(ei.value)


def test_missing_name_and_non_mapping(tmp_path):
    with pytest.raises(InvalidInputError, match=r"name = <missing>.*required"):
        _load(tmp_path, f"goals:\n- {GOAL}\n")
    with pytest.raises(InvalidInputError, match=r"top level.*a mapping"):
        _load(tmp_path, "- 1\n- 2\n", "list.yaml")
    with pytest.raises(InvalidInputError, match=r"top level.*empty"):
        _load(tmp_path, "", "empty.yaml")


def test_non_utf8_and_huge_files(tmp_path):
    p = tmp_path / "latin1.yaml"
    p.write_bytes("name: caf\xe9\n".encode("latin-1"))
    with pytest.raises(ModelFileError, match="not UTF-8"):
        load_task(str(p))
    big = tmp_path / "big.yaml"
    big.write_bytes(b"name: t\ndescription: " + b"x" * (5 * 1024 * 1024) + b"\n")
    with pytest.raises(ModelFileError, match="MB"):
        load_task(str(big))


def test_billion_laughs_is_refused_fast(tmp_path):
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]
    t0 = time.perf_counter()
    with pytest.raises(ModelFileError, match="anchors"):
        _load(tmp_path, "name: t\n" + "\n".join(lines) + f"\ngoals:\n- {GOAL}\n")
    assert time.perf_counter() - t0 < 1.0


def test_valid_variants_are_accepted():
    t = parse_task({"name": "t", "goals": [{"frame": "head", "position": [0.1, 0, 0],
                                             "quaternion_xyzw": [0, 0, 2, 0]}]})
    assert t.goals[0].quaternion_xyzw == pytest.approx((0, 0, 1, 0))  # normalized
    t = parse_task({"name": "t", "goals": [{"frame": "head", "position": [0, 0, 0]}] * 2,
                    "constraints": {"chair/height": {"bounds": [0, 0.1]}}})
    assert t.constraints == {"chair/height": {"bounds": (0.0, 0.1)}}


def test_every_builtin_task_validates():
    for name in list_tasks():
        assert load_task(name).n_goals > 0
