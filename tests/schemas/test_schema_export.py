"""`taskcentric schema export`: JSON Schemas that accept the built-in files and catch typos."""

from __future__ import annotations

import json
from importlib import resources

import jsonschema
import pytest

from taskcentric.cli import main
from taskcentric.fileio import read_yaml

DATA = resources.files("taskcentric") / "data"
FOLDERS = {"task": "tasks", "person": "people", "room": "rooms", "robot": "robots",
           "participant": "participants"}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("schemas")
    assert main(["schema", "export", "--out", str(out)]) == 0
    return {p.name.removesuffix(".schema.json"): json.loads(p.read_text())
            for p in out.glob("*.schema.json")}


def test_every_format_is_exported(exported):
    assert set(exported) == {"task", "person", "room", "robot", "result", "lookup",
                             "participant", "plan"}
    for schema in exported.values():
        jsonschema.Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize("fmt", sorted(FOLDERS))
def test_builtin_files_validate_against_the_exported_schema(exported, fmt):
    validator = jsonschema.Draft202012Validator(exported[fmt])
    files = [p for p in (DATA / FOLDERS[fmt]).iterdir() if p.name.endswith(".yaml")]
    assert files
    for p in files:
        errors = list(validator.iter_errors(read_yaml(str(p))))
        assert not errors, (p.name, errors[0].message)


def test_the_exported_schema_catches_a_typo(exported):
    task = read_yaml(str(DATA / "tasks" / "wiping_mouth.yaml"))
    task["goals"][0]["quaternion"] = task["goals"][0].pop("quaternion_xyzw")
    validator = jsonschema.Draft202012Validator(exported["task"])
    assert any("quaternion" in e.message for e in validator.iter_errors(task))
    task["goals"][0]["quaternion_xyzw"] = task["goals"][0].pop("quaternion")
    task["goals"][0]["frame"] = "hed"
    assert any("hed" in e.message for e in validator.iter_errors(task))
