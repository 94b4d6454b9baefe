"""The bedside lookup cache cannot lie (issue 21, deliverable 4): a cached lookup is used
only for the problem it records, and its checksums are keyed, so neither a lookup copied
under another task's name nor an entry edited with a recomputed checksum is used: each
is rebuilt, saying so.

The sweeps are real (:func:`~taskcentric.toc.sweep.run_sweep` with its store, resume
and lookup), their optimizations faked: one sample per lookup, each result naming the
task it was made for, in well under a second.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from taskcentric.bedside import lookups
from taskcentric.cache_key import installation_key
from taskcentric.digest import ProblemMismatchError, sweep_problem, text_digest
from taskcentric.errors import ModelFileError
from taskcentric.toc import sweep as sweep_mod
from taskcentric.toc.lookup import ConfigLookup
from taskcentric.toc.store import ResultStore

# a configuration inside the bed room's bounds (from tests/bedside/test_lookups.py)
CONFIG = {"base": {"x": 1.6950008920600779, "y": -0.9272443025019182,
                   "theta": 0.11444697261973101},
          "torso": 0.22754762467802453,
          "bed": {"height": 0.045804419970318797, "head_rest_deg": 53.93914887604026}}
EDITED_X = 1.5  # where an edit moves the base [m]: inside the room, so only trust refuses it


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder, and the optimizations run (task names, in order)."""
    monkeypatch.setenv("TASKCENTRIC_CACHE", str(tmp_path / "cache"))
    ran: list[str] = []

    def fake_optimize(job):
        ran.append(job["task"])
        return {"task": job["task"], "configs": [CONFIG], "score": 0.5}

    monkeypatch.setattr(sweep_mod, "_optimize_job", fake_optimize)
    return ran


def build(task: str):
    return lookups.build_lookup(task, "bed", "mannequin", budget="quick", progress=False)


def problem(task: str):
    b = "quick"
    return sweep_problem(task, "bed", person="mannequin", budget=lookups.SEARCH[b],
                         method=lookups.METHOD[b], max_configs=2, seed=0,
                         pair_start=lookups.PAIR_START[b])


def entry(task: str, suffix: str = ".json") -> Path:
    digest = problem(task).digest
    return lookups.cache_dir() / f"{task}_bed_mannequin_quick_{digest[:12]}{suffix}"


def test_a_fresh_cache_entry_is_used_as_it_is(cache):
    first = build("feeding")
    again = build("feeding")
    assert cache == ["feeding"]  # built once, then read
    assert again.problem_.digest == first.problem_.digest == problem("feeding").digest
    doc = json.loads(entry("feeding").read_text())
    assert doc["checksum"].startswith("hmac-sha256:")


def test_a_lookup_copied_under_another_task_s_name_is_rebuilt(cache, capsys):
    build("feeding")
    shutil.copy(entry("feeding"), entry("shaving"))
    got = build("shaving")
    assert cache == ["feeding", "shaving"]  # shaving's was optimized, not feeding's used
    assert got.problem_.digest == problem("shaving").digest
    assert [r["task"] for r in got.results_] == ["shaving"]
    err = capsys.readouterr().err
    assert f"not using the cached lookup {entry('shaving')}" in err
    assert "the task differs from what this lookup was built for" in err and "rebuilding" in err
    # and the rebuilt entry is shaving's
    assert ConfigLookup.load(entry("shaving"), problem=problem("shaving"),
                             key=installation_key(lookups.cache_dir())).results_[0]["task"] \
        == "shaving"


def _body(doc: dict) -> bytes:
    """What a lookup's checksum covers, as an editor would recompute it."""
    body = {k: v for k, v in doc.items() if k != "checksum"}
    return json.dumps(body, sort_keys=True, separators=(",", ":")).encode()


def _edit_lookup(path: Path, checksum) -> None:
    doc = json.loads(path.read_text())
    doc["results"][0]["configs"][0]["base"]["x"] = EDITED_X
    doc["checksum"] = checksum(doc)
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize("checksum", [
    pytest.param(lambda doc: "sha256:" + hashlib.sha256(_body(doc)).hexdigest(),
                 id="plain-sha256-recomputed"),
    pytest.param(lambda doc: "hmac-sha256:" + hmac.new(b"\0" * 32, _body(doc),
                                                       hashlib.sha256).hexdigest(),
                 id="hmac-under-a-guessed-key"),
])
def test_a_lookup_edited_with_a_recomputed_checksum_is_rebuilt(cache, capsys, checksum):
    build("feeding")
    _edit_lookup(entry("feeding"), checksum)
    got = build("feeding")
    assert got.results_[0]["configs"][0]["base"]["x"] == CONFIG["base"]["x"]
    err = capsys.readouterr().err
    assert "not using the cached lookup" in err and "rebuilding it" in err


def _edit_store_row(path: Path, checksum) -> None:
    db = sqlite3.connect(path)
    digest = dict(db.execute("SELECT key, value FROM meta"))["digest"]
    key, params, result = db.execute("SELECT key, params, result FROM samples").fetchone()
    doc = json.loads(result)
    doc["configs"][0]["base"]["x"] = EDITED_X
    result = json.dumps(doc)
    db.execute("UPDATE samples SET result = ?, checksum = ? WHERE key = ?",
               (result, checksum(f"{digest}\n{key}\n{params}\n{result}"), key))
    db.commit()
    db.close()


@pytest.mark.parametrize("checksum", [
    pytest.param(text_digest, id="plain-sha256-recomputed"),
    pytest.param(lambda text: "hmac-sha256:" + text_digest(text), id="keyed-prefix-forged"),
])
def test_a_store_row_edited_with_a_recomputed_checksum_is_not_used(cache, capsys, checksum):
    """With the lookup gone, the lookup is refitted from the store's rows: an edited row
    must not get in (the store is rebuilt)."""
    build("feeding")
    entry("feeding").unlink()
    _edit_store_row(entry("feeding", ".sqlite"), checksum)
    got = build("feeding")
    assert got.results_[0]["configs"][0]["base"]["x"] == CONFIG["base"]["x"]
    assert cache == ["feeding", "feeding"]  # recomputed
    err = capsys.readouterr().err
    assert f"not trusting {entry('feeding', '.sqlite')}" in err and "does not match" in err


def test_a_store_copied_under_another_task_s_name_is_rebuilt(cache, capsys):
    build("feeding")
    shutil.copy(entry("feeding", ".sqlite"), entry("shaving", ".sqlite"))
    got = build("shaving")
    assert [r["task"] for r in got.results_] == ["shaving"]
    assert "the task differs from what this store was built for" in capsys.readouterr().err


def test_a_damaged_store_in_the_cache_is_rebuilt_not_refused(cache, capsys):
    build("feeding")
    entry("feeding").unlink()
    entry("feeding", ".sqlite").write_bytes(b"not a database at all" * 100)
    got = build("feeding")
    assert got.results_[0]["task"] == "feeding"
    assert "not trusting" in capsys.readouterr().err


def test_a_lookup_refuses_another_problem_than_asked_for(cache):
    build("feeding")
    key = installation_key(lookups.cache_dir())
    with pytest.raises(ProblemMismatchError, match="the task differs from what this lookup "
                                                   "was built for"):
        ConfigLookup.load(entry("feeding"), problem=problem("shaving"), key=key)


def test_shared_lookup_files_keep_their_plain_checksum(cache, tmp_path):
    """``toc build --out`` files are shared: plain SHA-256, read without a key; a cache
    entry cannot pass for one, nor one for a cache entry."""
    key = installation_key(lookups.cache_dir())
    cached = ConfigLookup.load(entry("feeding"), key=key) if entry("feeding").exists() else (
        build("feeding"))
    shared = tmp_path / "lookup.json"
    cached.save(shared)
    assert json.loads(shared.read_text())["checksum"].startswith("sha256:")
    assert ConfigLookup.load(shared).results_ == cached.results_
    assert ConfigLookup.load(shared, problem=problem("feeding")).results_ == cached.results_
    with pytest.raises(ModelFileError, match="has a plain checksum, not this installation's"):
        ConfigLookup.load(shared, key=key)
    with pytest.raises(ModelFileError, match="is a cache entry signed with its installation's "
                                             "key, which cannot be checked here"):
        ConfigLookup.load(entry("feeding"))


def test_a_cache_store_needs_its_key_and_a_user_store_cannot_pass_for_one(cache, tmp_path):
    build("feeding")
    with pytest.raises(ModelFileError, match="is a cache's store: its rows are signed"):
        ResultStore(entry("feeding", ".sqlite"))
    user = tmp_path / "user.sqlite"
    with ResultStore(user, problem("feeding")) as s:
        s.put("a", {"person/offset_x": 0.0}, {"configs": [CONFIG]})
    with pytest.raises(ModelFileError, match="its rows are not signed with this installation"):
        ResultStore(user, problem("feeding"), key=installation_key(lookups.cache_dir()))
