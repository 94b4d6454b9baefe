"""Digests of parsed content: every decisive edit changes them, reformatting does not."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from taskcentric.digest import (
    Problem,
    canonical,
    canonical_json,
    current_problem,
    differences,
    digest,
    first_difference,
    sweep_problem,
)

TASK = """name: touch_nose
title: Touch nose
description: one goal at the tip of the nose
source: made up for the digest tests
arm: left
goals:
  - frame: head
    position: [0.17, 0.0, 0.0]
    quaternion_xyzw: [0, 0, 1, 0]
  - frame: head
    position: [0.15, 0.03, -0.065]
    quaternion_xyzw: [0, 0, 1, 0]
weights: [1, 1]
constraints:
  bed/head_rest: {bounds_deg: [0, 60]}
"""
# the same task: flow style, other spacing and comments, 1 -> 1.0, key order in a goal,
# other free text
REFORMATTED = """# the nose task, reformatted
name: "touch_nose"
title: Touch nose
description: free text that no computation reads
goals: [{quaternion_xyzw: [0.0, 0.0, 1.0, 0.0], frame: head, position: [0.170, 0, 0.0]},
        {frame: head, position: [0.15, 0.030, -0.0650], quaternion_xyzw: [0, 0, 1, 0]}]
arm:   left
weights: [1.0, 1.0]
constraints: {bed/head_rest: {bounds_deg: [0.0, 60.0]}}
"""
EDITS = [
    ("position: [0.17, 0.0, 0.0]", "position: [0.17, 0.0, 0.001]", "goals[0].position[2]"),
    ("frame: head\n    position: [0.15", "frame: mouth\n    position: [0.15", "goals[1].frame"),
    ("weights: [1, 1]", "weights: [1, 2]", "weights[0]"),
    ("bounds_deg: [0, 60]", "bounds_deg: [0, 61]", "constraints.bed/head_rest.bounds[1]"),
    ("arm: left", "arm: right", "arm"),
]


def _task(tmp_path, text, name="task.yaml"):
    from taskcentric.tasks import load_task

    p = tmp_path / name
    p.write_text(text)
    return load_task(str(p))


def test_reformatting_or_moving_a_task_file_keeps_its_digest(tmp_path):
    a = _task(tmp_path, TASK)
    (tmp_path / "elsewhere").mkdir()
    b = _task(tmp_path, REFORMATTED, "elsewhere/moved.yaml")
    assert a.source != b.source and a.description != b.description
    assert digest(a) == digest(b)


@pytest.mark.parametrize(("old", "new", "where"), EDITS)
def test_every_decisive_edit_changes_the_digest(tmp_path, old, new, where):
    assert old in TASK
    a, b = _task(tmp_path, TASK), _task(tmp_path, TASK.replace(old, new), "edited.yaml")
    assert digest(a) != digest(b)
    assert first_difference(canonical(a), canonical(b)).startswith(where)


def test_canonical_numbers_are_exact():
    assert canonical_json([1, 1.0, -0.0, 0.1, 1e300, math.inf]) == "[1,1,0,0.1,1e+300,Infinity]"
    assert digest(0.1) != digest(math.nextafter(0.1, 1.0))  # the next float differs
    assert canonical(np.array([[1.5, 2.0]])) == [[1.5, 2]]
    assert canonical(np.float32(0.5)) == 0.5 and canonical(np.int64(3)) == 3
    assert digest({"a": 1, "b": 2}) != digest({"b": 2, "a": 1})  # order kept (rooms' params)
    assert canonical({2, 1}) == [1, 2]
    with pytest.raises(TypeError, match="cannot digest a function"):
        canonical(lambda: 0)


def test_dataclasses_leave_out_source_and_description():
    @dataclass(frozen=True)
    class Thing:
        size: float
        source: str
        description: str = ""

    assert digest(Thing(1.0, "/a.yaml", "x")) == digest(Thing(1.0, "/b/c.yaml", "y"))
    assert digest(Thing(1.0, "/a.yaml")) != digest(Thing(1.5, "/a.yaml"))


def test_room_person_and_robot_content_decides(tmp_path):
    from importlib import resources

    from taskcentric.digest import load_input

    data = resources.files("taskcentric") / "data"
    room_text = (data / "rooms" / "bed.yaml").read_text()
    person_text = (data / "people" / "male_50th.yaml").read_text()
    (tmp_path / "bed.yaml").write_text(room_text)
    (tmp_path / "p.yaml").write_text(person_text)
    assert digest(load_input("room", str(tmp_path / "bed.yaml"))) == digest(
        load_input("room", "bed"))
    assert digest(load_input("person", str(tmp_path / "p.yaml"))) == digest(
        load_input("person", "male_50th"))
    assert "sigma: 0.025" in room_text
    (tmp_path / "bed2.yaml").write_text(room_text.replace("sigma: 0.025", "sigma: 0.03", 1))
    assert digest(load_input("room", str(tmp_path / "bed2.yaml"))) != digest(
        load_input("room", "bed"))
    assert "stature_m:" in person_text
    taller = person_text.replace("stature_m:", "stature_m: 1.9 #", 1)
    (tmp_path / "p2.yaml").write_text(taller)
    assert digest(load_input("person", str(tmp_path / "p2.yaml"))) != digest(
        load_input("person", "male_50th"))
    assert digest(load_input("robot", "pr2")) == digest(load_input("robot", "pr2"))


def test_problem_components_and_differences(tmp_path):
    p = tmp_path / "task.yaml"
    p.write_text(TASK)
    kw = dict(budget="quick", method="toc", max_configs=1, seed=3)
    a = sweep_problem(str(p), "bed", **kw)
    assert list(a.components) == ["task", "room", "person", "robot", "budget", "method",
                                  "max_configs", "seed", "version"]
    assert a.labels == {"task": str(p), "env": "bed", "person": "male_50th", "robot": "pr2"}
    assert Problem.from_json(a.to_json()).digest == a.digest
    assert sweep_problem(str(p), "bed", **kw).digest == a.digest
    b = sweep_problem(str(p), "bed", **{**kw, "max_configs": 2, "seed": 4})
    assert [d.component for d in differences(a, b)] == ["max_configs", "seed"]
    assert differences(a, b)[1].detail == "'3' stored, '4' now"
    # the task file edited in place: current_problem re-reads it from its label
    from taskcentric.tasks.spec import _load_task_cached

    p.write_text(TASK.replace("[0.17, 0.0, 0.0]", "[0.18, 0.0, 0.0]"))
    _load_task_cached.cache_clear()  # the loader caches by path
    now = current_problem(a)
    (d,) = differences(a, now)
    assert d.component == "task" and d.detail == "goals[0].position[0]: 0.17 stored, 0.18 now"
    assert "the task differs from what this lookup was built for" in d.sentence("this lookup")
    bad = a.to_json()
    bad["components"]["seed"] = "5"
    with pytest.raises(ValueError, match="digest does not match"):
        Problem.from_json(bad)
