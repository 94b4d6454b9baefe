"""Stores, lookups and results that cannot lie: bound to their problem, one writer at a time,
damage and hand edits found, configurations checked against the room."""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap

import pytest

from taskcentric.digest import Problem, ProblemMismatchError, sweep_problem
from taskcentric.errors import InvalidInputError, ModelFileError, TaskcentricError
from taskcentric.toc.lookup import ConfigLookup, _checksum
from taskcentric.toc.result import config_to_json, read_result, write_result
from taskcentric.toc.store import ResultStore, StoreBusyError

# a problem without models, for the store's mechanics (no MuJoCo in the subprocesses)
SYNTH = Problem("test", {"x": "1", "y": "a"})
OTHER = Problem("test", {"x": "2", "y": "a"})
BED_CONFIG = {"base_x": 1.0, "base_y": -0.8, "base_theta": 0.1, "torso": 0.2,
              "bed/height": 0.1, "bed/head_rest": math.radians(30)}
NOSE = """name: touch_nose
goals:
- {frame: head, position: [0.17, 0, 0.0], quaternion_xyzw: [0, 0, 1, 0]}
"""


def _filled(path, problem=SYNTH, n=3) -> None:
    with ResultStore(path, problem) as s:
        for i in range(n):
            s.put(f"k{i}", {"person/offset_x": 0.01 * i}, {"score": float(i)}, 1.0)


def _sql(path, *statements) -> None:
    db = sqlite3.connect(path)
    for st in statements:
        db.execute(st)
    db.commit()
    db.close()


# ---------------------------------------------------------------------------- meta


@pytest.mark.parametrize(("statement", "problem"), [
    ("DELETE FROM meta WHERE key = 'component.x'", "do not add up to its recorded digest"),
    ("UPDATE meta SET value = '2' WHERE key = 'component.x'", "do not add up"),
    ("DELETE FROM meta WHERE key = 'digest'", r"incomplete \(missing: digest\)"),
    ("DELETE FROM meta WHERE key LIKE 'component.%'", r"incomplete \(missing: component rows"),
    ("DELETE FROM meta", "no record of what they are for"),
])
def test_a_store_whose_meta_rows_were_lost_is_refused(tmp_path, statement, problem):
    path = tmp_path / "s.sqlite"
    _filled(path)
    _sql(path, statement)
    for opener in (lambda: ResultStore(path), lambda: ResultStore(path, SYNTH)):
        with pytest.raises(ModelFileError, match=rf"s\.sqlite: .*{problem}.*rerun to rebuild"):
            opener()


def test_an_empty_store_with_partial_meta_is_bound_again(tmp_path):
    path = tmp_path / "s.sqlite"
    _filled(path, n=0)
    _sql(path, "DELETE FROM meta WHERE key = 'digest'")
    with ResultStore(path, OTHER) as s:  # nothing stored: nothing to lie about
        assert s.problem.digest == OTHER.digest and s.meta["digest"] == OTHER.digest


def test_a_store_from_before_digests_is_refused_but_readable_on_purpose(tmp_path):
    path = tmp_path / "old.sqlite"
    _sql(path,
         "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
         "CREATE TABLE samples (key TEXT PRIMARY KEY, params JSON NOT NULL, "
         "result JSON NOT NULL, seconds REAL, finished TEXT NOT NULL)",
         "INSERT INTO meta VALUES ('task', 'chapter2')",
         "INSERT INTO samples VALUES ('bed|shaving|toc|200', '{}', '{\"score\": 1}', 1, 'then')")
    for opener in (lambda: ResultStore(path), lambda: ResultStore(path, SYNTH)):
        with pytest.raises(ModelFileError, match="older taskcentric that did not record a digest"):
            opener()
    with ResultStore(path, legacy_ok=True) as s:
        assert s.problem is None and [k for k, _ in s.items()] == ["bed|shaving|toc|200"]


def test_another_problem_is_refused_saying_what_differs(tmp_path):
    from taskcentric.tasks.spec import _load_task_cached

    task = tmp_path / "nose.yaml"
    task.write_text(NOSE)
    kw = dict(budget="quick", method="toc", max_configs=1, seed=0)
    path = tmp_path / "s.sqlite"
    ResultStore(path, sweep_problem(str(task), "bed", **kw)).close()
    moved = tmp_path / "moved.yaml"
    moved.write_text(NOSE.replace("[0.17, 0, 0.0]", "[0.17, 0, 0.01]"))
    with pytest.raises(ProblemMismatchError, match=r"s\.sqlite: the task differs from what this "
                       r"store was built for \(goals\[0\]\.position\[2\]: 0 stored, 0\.01 now\); "
                       "use another --store"):
        ResultStore(path, sweep_problem(str(moved), "bed", **kw))
    moved.write_text(NOSE)  # the same content elsewhere: the same problem
    _load_task_cached.cache_clear()  # the loader caches by path
    ResultStore(path, sweep_problem(str(moved), "bed", **kw)).close()


# ---------------------------------------------------------------------------- damage


def test_truncated_empty_and_garbage_files_are_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    _filled(path, n=40)
    size = path.stat().st_size
    assert size > 8192
    with open(path, "r+b") as f:
        f.truncate(size // 2)
    for opener in (lambda: ResultStore(path), lambda: ResultStore(path, SYNTH)):
        with pytest.raises(ModelFileError, match=r"s\.sqlite: is damaged"):
            opener()
    path.write_bytes(b"")
    with pytest.raises(ModelFileError, match=r"s\.sqlite: is empty \(0 bytes\): truncated"):
        ResultStore(path, SYNTH)
    path.write_bytes(b"SQLite format 3\x00" + os.urandom(5000))
    with pytest.raises(ModelFileError, match=r"s\.sqlite: is damaged or not a taskcentric"):
        ResultStore(path)


def test_a_failing_query_after_opening_names_the_file(tmp_path):
    path = tmp_path / "s.sqlite"
    _filled(path)
    garbage = tmp_path / "garbage"
    garbage.write_bytes(b"x" * 4096)
    with ResultStore(path) as s:
        s._db.close()
        s._db = sqlite3.connect(garbage)  # what a disk error under an open store looks like
        with pytest.raises(ModelFileError, match=r"s\.sqlite: is damaged .*file is not a database"):
            s.keys()


def test_an_edited_row_is_refused_naming_its_key_and_how_to_drop_it(tmp_path):
    path = tmp_path / "s.sqlite"
    _filled(path)
    _sql(path, "UPDATE samples SET result = '{\"score\": 9.0}' WHERE key = 'k1'")
    with pytest.raises(ModelFileError, match=r"sample 'k1' does not match its checksum: edited "
                       r"by hand.*rerun the same command to recompute it: sqlite3 .*s\.sqlite "
                       "\"DELETE FROM samples WHERE key = 'k1'\""):
        ResultStore(path)
    _sql(path, "DELETE FROM samples WHERE key = 'k1'")  # the fix the message gives
    with ResultStore(path, SYNTH) as s:
        assert s.keys() == ["k0", "k2"] and s.damaged() == []


def test_a_row_copied_from_another_store_is_refused(tmp_path):
    a, b = tmp_path / "a.sqlite", tmp_path / "b.sqlite"
    _filled(a)
    _filled(b, OTHER, n=0)
    _sql(b, f"ATTACH '{a}' AS a", "INSERT INTO samples SELECT * FROM a.samples WHERE key = 'k0'")
    with pytest.raises(ModelFileError, match="sample 'k0' does not match its checksum"):
        ResultStore(b, OTHER)


# ---------------------------------------------------------------------------- writers

_OPEN = textwrap.dedent("""
    import sys, time
    from taskcentric.digest import Problem
    from taskcentric.toc.store import ResultStore
    wait = {{"wait": True, "refuse": False}}.get(sys.argv[2], 0.0)
    with ResultStore(sys.argv[1], Problem("test", {{"x": "1", "y": "a"}}), wait=wait) as s:
        print("opened", len(s), flush=True)
        s.put(sys.argv[3], {{}}, {{"score": 1.0}}, 1.0)
        time.sleep(float(sys.argv[4]))
""")


def _open_in_subprocess(path, wait: str, key: str, hold_s: float = 0.0) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", _OPEN.format(), str(path), wait, key,
                             str(hold_s)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_a_second_writer_waits_for_the_first_or_is_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    first = ResultStore(path, SYNTH)
    with pytest.raises(TaskcentricError, match="already open for writing in this process"):
        ResultStore(path, SYNTH)
    refused = _open_in_subprocess(path, "refuse", "r")
    _, err = refused.communicate(timeout=60)
    assert refused.returncode == 1 and "StoreBusyError" in err
    assert f"being written by pid {os.getpid()} (" in err
    waiting = _open_in_subprocess(path, "wait", "w")
    said = waiting.stderr.readline()  # once it has found the store locked
    assert f"is being written by pid {os.getpid()}" in said and "waiting for it" in said
    assert waiting.poll() is None
    first.put("k", {}, {"score": 0.5}, 1.0)
    first.close()
    out, err = waiting.communicate(timeout=60)
    assert waiting.returncode == 0, err
    assert out.split() == ["opened", "1"]  # it saw what the first writer finished
    with ResultStore(path) as s:
        assert s.keys() == ["k", "w"]


def test_the_lock_dies_with_its_holder(tmp_path):
    path = tmp_path / "s.sqlite"
    holder = _open_in_subprocess(path, "refuse", "h", hold_s=60)
    assert holder.stdout.readline().strip() == "opened 0"
    with pytest.raises(StoreBusyError, match=rf"being written by pid {holder.pid}"):
        ResultStore(path, SYNTH, wait=0.3)
    os.kill(holder.pid, signal.SIGKILL)
    holder.wait(timeout=30)
    with ResultStore(path, SYNTH, wait=False) as s:
        assert s.keys() == ["h"]


def test_writers_racing_on_a_fresh_store_never_crash(tmp_path):
    path = tmp_path / "fresh.sqlite"
    procs = [_open_in_subprocess(path, "wait", f"p{i}") for i in range(4)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0, 0], [e for _, e in outs]
    assert sorted(int(o.split()[1]) for o, _ in outs) == [0, 1, 2, 3]  # one after the other
    assert not any("IntegrityError" in e or "Traceback" in e for _, e in outs)
    with ResultStore(path) as s:
        assert s.keys() == ["p0", "p1", "p2", "p3"] and s.damaged() == []


# ---------------------------------------------------------------------------- lookups


def _result(**config_changes) -> dict:
    from taskcentric import __version__

    config = config_to_json(BED_CONFIG)
    for path, v in config_changes.items():
        *head, last = path.split(".")
        d = config
        for h in head:
            d = d[h]
        d[last] = v
    return {"task": "wiping_mouth", "env": "bed", "configs": [config], "score": 0.9,
            "reachability": 1.0, "manipulability": 0.1, "n_configs": 1, "seed": 0,
            "version": __version__, "budget": "quick", "method": "toc",
            "task_source": "wiping_mouth", "env_source": "bed", "person": "male_50th",
            "uncontrollable": {}}


@pytest.fixture
def lookup_file(tmp_path):
    task = tmp_path / "nose.yaml"
    task.write_text(NOSE)
    problem = sweep_problem(str(task), "bed", budget="quick", method="toc", max_configs=1,
                            seed=0)
    with ResultStore(tmp_path / "s.sqlite", problem) as s:
        for i, x in enumerate((-0.1, 0.0, 0.1)):
            params = {"person/offset_x": x, "person/offset_y": 0.0}
            s.put(f"k{i}", params, {**_result(), "uncontrollable": params}, 1.0)
        lk = ConfigLookup.from_store(s)
    lk.save(tmp_path / "lk.json")
    return tmp_path / "lk.json"


def _edit(path, fn, *, fresh_checksum: bool) -> None:
    doc = json.loads(path.read_text())
    fn(doc)
    if fresh_checksum:
        doc["checksum"] = _checksum(doc)
    path.write_text(json.dumps(doc))


def test_a_built_lookup_records_its_problem_and_bounds(lookup_file):
    lk = ConfigLookup.load(lookup_file)
    assert lk.problem_.kind == "toc_sweep" and lk.meta_["budget"] == "quick"
    assert lk.bounds_["torso"] == (0.0115, 0.3) and lk.bounds_["bed/head_rest"][0] == 0.0
    doc = json.loads(lookup_file.read_text())
    assert doc["checksum"].startswith("sha256:") and doc["problem"]["digest"] == lk.problem_.digest


def test_a_hand_edited_lookup_is_refused(lookup_file, capsys):
    from taskcentric.cli import main

    _edit(lookup_file, lambda d: d["results"][0]["configs"][0].update(torso=0.25),
          fresh_checksum=False)
    with pytest.raises(ModelFileError, match=r"lk\.json: does not match its checksum: edited by "
                       r"hand or damaged; rebuild it with the same 'taskcentric toc build' "
                       "command"):
        ConfigLookup.load(lookup_file)
    code = main(["toc", "query", "--lookup", str(lookup_file), "--person-x", "0",
                 "--person-y", "0"])
    err = capsys.readouterr().err
    assert code == 2 and "does not match its checksum" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize(("field", "value", "problem"), [
    ("torso", 5.0, r"results\[1\]\.configs\[0\]\.torso = 5\.0 is not valid; expected a value "
                   r"within the room's bounds \[0\.0115, 0\.3\] m"),
    # JSON has no NaN: refused as the file is read, by field
    ("base.x", float("nan"), r"results\[1\]\.configs\[0\]\.base\.x = NaN .*a finite number"),
    ("bed.head_rest_deg", 80.0, r"bed\.head_rest_deg = 80\.0 .*\[0, 75\] deg"),
])
def test_a_lookup_with_configs_outside_the_room_is_refused_even_with_a_fresh_checksum(
        lookup_file, field, value, problem):
    def edit(doc):
        d = doc["results"][1]["configs"][0]
        *head, last = field.split(".")
        for h in head:
            d = d[h]
        d[last] = value

    _edit(lookup_file, edit, fresh_checksum=True)
    with pytest.raises((ModelFileError, InvalidInputError), match=problem):
        ConfigLookup.load(lookup_file)


def test_a_lookup_is_refused_when_its_inputs_changed(lookup_file, monkeypatch):
    from taskcentric.tasks.spec import _load_task_cached

    task = lookup_file.parent / "nose.yaml"
    task.write_text(NOSE.replace("quaternion_xyzw: [0, 0, 1, 0]", "quaternion_xyzw: [0, 0, 0, 1]"))
    _load_task_cached.cache_clear()
    with pytest.raises(ProblemMismatchError, match=r"lk\.json: the task differs from what this "
                       r"lookup was built for \(goals\[0\]\.quaternion_xyzw\[2\]: 1 stored, 0 "
                       r"now\); rebuild it"):
        ConfigLookup.load(lookup_file)
    ConfigLookup.load(lookup_file, check_inputs=False)  # on purpose
    task.unlink()  # gone: not compared, the lookup carries its own content and checksum
    _load_task_cached.cache_clear()
    ConfigLookup.load(lookup_file)
    monkeypatch.setattr("taskcentric.digest.__version__", "99.0")
    with pytest.raises(ProblemMismatchError, match="the taskcentric version differs .*'99.0' now"):
        ConfigLookup.load(lookup_file)


# ---------------------------------------------------------------------------- results


def test_a_result_edited_after_it_was_written_is_refused(tmp_path):
    p = tmp_path / "result.json"
    write_result(p, _result())
    assert read_result(p)["configs"] == _result()["configs"]
    doc = json.loads(p.read_text())
    doc["configs"][0]["torso"] = 0.25
    doc["score"] = 0.99
    p.write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match=r"result\.json: configs, score changed after "
                       r"taskcentric wrote this result .*to evaluate hand-chosen configurations "
                       r"on purpose, delete its \"checksum\" field"):
        read_result(p)
    del doc["checksum"]
    p.write_text(json.dumps(doc))
    assert read_result(p)["configs"][0]["torso"] == 0.25  # hand-made, on purpose


@pytest.mark.parametrize(("field", "value", "problem"), [
    ("base.x", float("nan"), r"configs\[0\]\.base\.x = NaN .*is not valid; expected a finite"),
    ("torso", 5.0, r"configs\[0\]\.torso = 5\.0 is not valid; expected a value within the "
                   r"room's bounds \[0\.0115, 0\.3\] m"),
    ("base.theta", 7.0, r"configs\[0\]\.base\.theta = 7\.0 .*\[-6\.28319, 6\.28319\] rad"),
    ("bed.height", -0.1, r"configs\[0\]\.bed\.height = -0\.1 .*\[0, 0\.25\] m"),
    ("bed.head_rest_deg", 76.0, r"configs\[0\]\.bed\.head_rest_deg = 76\.0 .*\[0, 75\] deg"),
    ("torso", "high", r"configs\[0\]\.torso = 'high' is not valid; expected a number"),
])
def test_toc_evaluate_refuses_configs_that_are_not_finite_or_outside_the_room(
        tmp_path, capsys, field, value, problem):
    import re

    from taskcentric.cli import main

    p = tmp_path / "result.json"
    p.write_text(json.dumps(_result(**{field: value})))  # no checksum: hand-made
    code = main(["toc", "evaluate", "--result", str(p), "--trials", "3"])
    err = capsys.readouterr().err
    assert code == 2 and re.search(problem, err), err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_evaluate_checks_the_bounds_of_the_room_it_scores_in():
    from taskcentric.toc.api import evaluate

    r = _result()
    r["env"] = r["env_source"] = "wheelchair"  # no bed there
    with pytest.raises(InvalidInputError, match=r"configs\[0\]\.bed\.height .*it has no "
                                                "bed/height"):
        evaluate(r, trials=2)
