"""Offline sweep (store, samples, resume, pools) and online lookup (fit/predict/save/load)."""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from taskcentric.digest import ProblemMismatchError, sweep_problem
from taskcentric.errors import (
    InvalidInputError,
    MissingDependencyError,
    ModelFileError,
    TaskcentricError,
)
from taskcentric.models.scene import Scene
from taskcentric.toc import sweep as sweep_mod
from taskcentric.toc.cli_sweep import add_build_parser, add_query_parser
from taskcentric.toc.lookup import ConfigLookup
from taskcentric.toc.store import ResultStore
from taskcentric.toc.sweep import run_sweep, sample_key, sample_uncontrollable

TASK, ENV, BUDGET, SEED = "wiping_mouth", "bed", "quick", 3
META = dict(task=TASK, env=ENV, person="male_50th", budget=BUDGET, seed=SEED,
            method="toc_robust", max_configs=1)
COMPARED = ("configs", "score", "reachability", "manipulability", "evaluations", "seed")


def _problem(**changes):
    kw = {**META, **changes}
    return sweep_problem(kw.pop("task"), kw.pop("env"), **kw)


def _store(path: Path) -> ResultStore:
    return ResultStore(path, _problem())


def _sweep(store: ResultStore, samples, **kw):
    kw.setdefault("progress", False)
    return run_sweep(
        TASK,
        ENV,
        person="male_50th",
        samples=samples,
        store=store,
        budget=BUDGET,
        seed=SEED,
        max_configs=1,
        **kw,
    )


@pytest.fixture
def count_jobs(monkeypatch):
    """Counts the optimizations run in this process (the in-process path)."""
    calls: list[str] = []
    real = sweep_mod._optimize_job

    def counted(job):
        calls.append(sweep_mod.sample_key(job["uncontrollable"]))
        return real(job)

    monkeypatch.setattr(sweep_mod, "_optimize_job", counted)
    return calls


@pytest.fixture(scope="module")
def three_samples():
    return sample_uncontrollable(Scene(ENV), 3, SEED)


@pytest.fixture(scope="module")
def swept(tmp_path_factory, three_samples):
    """A finished in-process sweep of three samples (about 10 s), shared read-only."""
    path = tmp_path_factory.mktemp("sweep") / "wm.sqlite"
    with _store(path) as store:
        report = _sweep(store, three_samples)
    return path, report


# ---------------------------------------------------------------------------- store


def test_store_round_trip(tmp_path):
    params = {"person/offset_x": 0.05, "person/offset_y": -0.1}
    result = {"score": 1.25, "configs": [{"base": {"x": 1.0, "y": -0.8, "theta": 0.1}}]}
    with _store(tmp_path / "s.sqlite") as s:
        s.put("k1", params, result, seconds=4.5)
        s.put("k2", params, {"score": 0.5})
        assert len(s) == 2 and s.keys() == ["k1", "k2"] and "k1" in s
        assert s.missing(["k3", "k1", "k0"]) == ["k3", "k0"]
    with ResultStore(tmp_path / "s.sqlite") as s:  # reopened for reading only
        got = s.get("k1")
        assert got.params == params and got.result == result and got.seconds == 4.5
        assert s.get("nope") is None
        assert dict(s.items())["k2"].result == {"score": 0.5}
        assert s.meta["label.task"] == TASK and s.meta["component.seed"] == str(SEED)
        assert s.meta["digest"] == _problem().digest and "component.version" in s.meta
        with pytest.raises(TaskcentricError, match="opened for reading"):
            s.delete("k1")
    with _store(tmp_path / "s.sqlite") as s:
        assert s.delete("k1") and not s.delete("k1") and s.keys() == ["k2"]


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [
        ("task", "shaving", "the task"),
        ("env", "wheelchair", "the room"),
        ("person", "female_50th", "the person"),
        ("budget", "paper", "the budget"),
        ("seed", 4, "the seed"),
        ("method", "toc", "the method"),
        ("max_configs", 2, r"the maximum number of configurations \(--max-configs\)"),
    ],
)
def test_store_refuses_another_run(tmp_path, field, value, words):
    path = tmp_path / "s.sqlite"
    _store(path).close()
    with pytest.raises(ProblemMismatchError,
                       match=rf"s\.sqlite: {words} differs from what this store was built for "
                             r"\(.*\); use another --store"):
        ResultStore(path, _problem(**{field: value}))
    with _store(path) as s:  # the same problem still opens it
        assert s.problem.digest == _problem().digest


def test_store_errors(tmp_path):
    with pytest.raises(ModelFileError, match="no such result store"):
        ResultStore(tmp_path / "absent.sqlite")
    bad = tmp_path / "bad.sqlite"
    bad.write_text("this is not sqlite" * 100)
    with pytest.raises(ModelFileError, match=r"bad\.sqlite: is damaged or not a taskcentric "
                                             "result store"):
        ResultStore(bad, _problem())


# ---------------------------------------------------------------------------- samples


def test_samples_grid_and_nominal():
    scene = Scene(ENV)
    grid = sample_uncontrollable(scene, 9, 0)
    assert grid[0] == {"person/offset_x": 0.0, "person/offset_y": 0.0}
    xs = sorted({s["person/offset_x"] for s in grid})
    assert xs == [-0.15, 0.0, 0.15] and len({sample_key(s) for s in grid}) == 9
    for n in (3, 5, 10):
        s1, s2 = sample_uncontrollable(scene, n, 7), sample_uncontrollable(scene, n, 7)
        assert s1 == s2 and len(s1) == n and s1[0] == grid[0]
        assert all(-0.15 <= v <= 0.15 for s in s1 for v in s.values())
    assert sample_uncontrollable(scene, 5, 7) != sample_uncontrollable(scene, 5, 8)
    wheel = sample_uncontrollable(Scene("wheelchair"), 27, 0)
    assert set(wheel[0]) == {"person/offset_x", "person/offset_y", "person/yaw"}
    assert len({sample_key(s) for s in wheel}) == 27
    with pytest.raises(InvalidInputError, match="--samples"):
        sample_uncontrollable(scene, 0, 0)


def test_sample_key_is_stable():
    assert sample_key({"b": 0.1, "a": -0.0}) == sample_key({"a": 0.0, "b": 0.10000001})
    assert sample_key({"a": 0.0}) != sample_key({"a": 0.001})


# ---------------------------------------------------------------------------- sweeps


def test_resume_recomputes_only_what_is_missing(swept, three_samples, count_jobs, tmp_path):
    path, first = swept
    assert (first.computed, first.skipped, first.failed) == (3, 0, ())
    copy = tmp_path / "wm.sqlite"
    shutil.copy(path, copy)
    with _store(copy) as store:
        again = _sweep(store, three_samples)
        assert (again.computed, again.skipped) == (0, 3) and count_jobs == []
        gone = sample_key(three_samples[1])
        kept = store.get(sample_key(three_samples[0])).result
        assert store.delete(gone)
        third = _sweep(store, three_samples)
        assert (third.computed, third.skipped) == (1, 2) and count_jobs == [gone]
        assert len(store) == 3 and store.get(sample_key(three_samples[0])).result == kept


def test_interrupt_keeps_finished_samples(tmp_path, three_samples, count_jobs):
    seen = []

    def stop_after_first(done, note):
        seen.append(done)
        raise KeyboardInterrupt

    with _store(tmp_path / "k.sqlite") as store:
        with pytest.raises(KeyboardInterrupt):
            _sweep(store, three_samples[:2], progress=stop_after_first)
        assert seen == [1] and len(count_jobs) == 1
        assert store.keys() == [count_jobs[0]]
    with _store(tmp_path / "k.sqlite") as store:  # the resumed run does the rest
        report = _sweep(store, three_samples[:2])
        assert (report.computed, report.skipped) == (1, 1) and len(store) == 2


def test_failed_sample_is_reported_not_fatal(tmp_path, monkeypatch, three_samples):
    bad = sample_key(three_samples[1])

    def fake(job):
        if sample_key(job["uncontrollable"]) == bad:
            raise RuntimeError("IK blew up")
        return {"score": 1.0, "configs": []}

    monkeypatch.setattr(sweep_mod, "_optimize_job", fake)
    with _store(tmp_path / "f.sqlite") as store:
        report = _sweep(store, three_samples)
        assert report.computed == 2 and not report.ok
        assert [(f.key, f.message) for f in report.failed] == [(bad, "RuntimeError: IK blew up")]
        assert bad not in store and len(store) == 2


def test_sweep_validates_inputs(tmp_path):
    with _store(tmp_path / "v.sqlite") as store:
        with pytest.raises(InvalidInputError, match="--workers"):
            _sweep(store, [{}], workers=0)
        with pytest.raises(InvalidInputError, match="--workers"):
            _sweep(store, [{}], workers=2, scheduler="tcp://localhost:8786")
        with pytest.raises(InvalidInputError, match="person/yaw"):
            _sweep(store, [{"person/yaw": 0.1}])
        with pytest.raises(ProblemMismatchError, match="the seed differs .*'3' stored, '9' now"):
            run_sweep(TASK, ENV, samples=[{}], store=store, budget=BUDGET, seed=9, max_configs=1)
    with ResultStore(tmp_path / "v.sqlite") as reader, pytest.raises(InvalidInputError,
                                                                      match="opened for writing"):
        _sweep(reader, [{}])


def test_scheduler_needs_distributed(tmp_path, monkeypatch, three_samples):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with _store(tmp_path / "d.sqlite") as store:
        with pytest.raises(MissingDependencyError, match=r"pip install 'taskcentric\[cluster\]'"):
            _sweep(store, three_samples[:1], scheduler="tcp://127.0.0.1:1")


@pytest.mark.slow
def test_process_pool_matches_in_process(swept, three_samples, tmp_path):
    path, _ = swept
    with _store(tmp_path / "p.sqlite") as pooled, ResultStore(path) as inline:
        report = _sweep(pooled, three_samples, workers=2)
        assert (report.computed, report.failed) == (3, ())
        for key, s in inline.items():
            got = pooled.get(key).result
            assert {k: got[k] for k in COMPARED} == {k: s.result[k] for k in COMPARED}


@pytest.mark.slow
def test_dask_scheduler(tmp_path, three_samples, swept):
    distributed = pytest.importorskip("distributed")
    path, _ = swept
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with _store(tmp_path / "c.sqlite") as store, ResultStore(path) as inline:
            report = _sweep(store, three_samples[:1], scheduler=cluster.scheduler_address)
            assert (report.computed, report.failed) == (1, ())
            key = sample_key(three_samples[0])
            got, ref = store.get(key).result, inline.get(key).result
            assert {k: got[k] for k in COMPARED} == {k: ref[k] for k in COMPARED}


# ---------------------------------------------------------------------------- lookup


def _synthetic(n: int, d: int = 2, seed: int = 0):
    X = np.random.default_rng(seed).uniform(-0.15, 0.15, (n, d))
    # configurations in the result format (a lookup file's schema types them); "i" names
    # the sample in the robot's torso height so that the tests can tell them apart
    y = [{"score": float(i), "reachability": 1.0,
          "configs": [{"base": {"x": 1.0, "y": -0.9, "theta": 0.0}, "torso": 0.001 * i,
                       "bed": None}]} for i in range(n)]
    return X, y


def test_lookup_fit_predict_is_exact_nearest():
    X, y = _synthetic(50)
    lk = ConfigLookup().fit(X, y, feature_names=["person/offset_x", "person/offset_y"])
    assert lk.feature_names_ == ["person/offset_x", "person/offset_y"] and lk.X_.shape == (50, 2)
    Q = np.random.default_rng(1).uniform(-0.2, 0.2, (200, 2))
    brute = np.argmin(np.linalg.norm(Q[:, None] - X[None], axis=2), axis=1)
    assert [round(r["configs"][0]["torso"] * 1000) for r in lk.predict(Q)] == brute.tolist()
    assert lk.predict(X[7:8])[0] is y[7] or lk.predict(X[7:8])[0] == y[7]
    # K > 1: the best score among the K nearest
    lk3 = ConfigLookup(n_neighbors=3).fit(X, y)
    near3 = np.argsort(np.linalg.norm(Q[:, None] - X[None], axis=2), axis=1)[:, :3]
    assert [r["score"] for r in lk3.predict(Q)] == near3.max(axis=1).astype(float).tolist()
    assert lk3.get_params() == {"n_neighbors": 3}


def test_lookup_refuses_unfitted_and_bad_input():
    with pytest.raises(NotFittedError, match="not fitted"):
        ConfigLookup().predict([[0.0, 0.0]])
    X, y = _synthetic(5)
    with pytest.raises(InvalidInputError, match="y"):
        ConfigLookup().fit(X, y[:4])
    with pytest.raises(InvalidInputError, match="n_neighbors"):
        ConfigLookup(n_neighbors=6).fit(X, y)
    with pytest.raises(InvalidInputError, match=r"\(n_queries, 2\)"):
        ConfigLookup().fit(X, y).predict([[0.0, 0.0, 0.0]])


def test_lookup_save_load_round_trip(tmp_path):
    X, y = _synthetic(30)
    names = ["person/offset_x", "person/offset_y"]
    lk = ConfigLookup().fit(X, y, feature_names=names, meta={"task": TASK})
    lk.save(tmp_path / "lk.json")
    doc = json.loads((tmp_path / "lk.json").read_text())
    assert doc["format"] == "taskcentric.config_lookup" and doc["version"]
    back = ConfigLookup.load(tmp_path / "lk.json")
    assert back.feature_names_ == names and back.meta_ == {"task": TASK}
    np.testing.assert_array_equal(back.X_, X)  # JSON floats round-trip exactly
    Q = np.random.default_rng(2).uniform(-0.2, 0.2, (100, 2))
    assert back.predict(Q) == lk.predict(Q)


def _with_checksum(doc: dict) -> str:
    from taskcentric.toc.lookup import _checksum

    return json.dumps({**doc, "checksum": _checksum(doc)})


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("{not json", "not valid JSON"),
        ('{"format": "sklearn-pickle"}', "format is 'sklearn-pickle'"),
        (
            '{"format": "taskcentric.config_lookup", "format_version": 0, "version": "0.0.1"}',
            "format_version 0 .*rebuild",
        ),
        (
            '{"format": "taskcentric.config_lookup", "format_version": 1, "n_neighbors": 1,'
            ' "feature_names": ["a", "b"], "X": [[1.0]], "results": [{}]}',
            "format_version 1 .*rebuild",
        ),
        (
            '{"format": "taskcentric.config_lookup", "format_version": 2, "n_neighbors": 1,'
            ' "feature_names": ["a", "b"], "X": [[1.0, 2.0]], "results": [{}]}',
            "has no checksum: edited by hand",
        ),
        (
            _with_checksum({"format": "taskcentric.config_lookup", "format_version": 2,
                            "version": "0.1.0", "meta": {},
                            "n_neighbors": 1, "feature_names": ["bed/a", "bed/b"],
                            "X": [[1.0]],
                            "results": [{"configs": [{"base": {"x": 1, "y": 0, "theta": 0},
                                                      "torso": 0.1}]}]}),
            "field 'X'",
        ),
    ],
)
def test_lookup_load_rejects_bad_files(tmp_path, text, problem):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    with pytest.raises(ModelFileError, match=rf"bad\.json: {problem}"):
        ConfigLookup.load(bad)
    with pytest.raises(ModelFileError, match="no such lookup file"):
        ConfigLookup.load(tmp_path / "absent.json")


def test_lookup_query_latency():
    lk = ConfigLookup().fit(*_synthetic(100, d=3))
    Q = np.random.default_rng(3).uniform(-0.15, 0.15, (1000, 1, 3))
    times = []
    for q in Q:
        t0 = time.perf_counter()
        lk.predict(q)
        times.append(time.perf_counter() - t0)
    assert np.median(times) < 1e-3, f"median {np.median(times) * 1e3:.3f} ms"


def test_lookup_from_store(swept, three_samples):
    path, _ = swept
    with ResultStore(path) as store:
        lk = ConfigLookup.from_store(store)
    assert lk.feature_names_ == ["person/offset_x", "person/offset_y"] and len(lk.results_) == 3
    assert lk.meta_["task"] == TASK and lk.meta_["budget"] == BUDGET
    for s in three_samples:  # each sample looks up its own result
        got = lk.predict([[s["person/offset_x"], s["person/offset_y"]]])[0]
        assert got["uncontrollable"] == pytest.approx(s)


# ---------------------------------------------------------------------------- CLI


def _toc_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="taskcentric")
    toc = p.add_subparsers(dest="command").add_parser("toc").add_subparsers(dest="toc_command")
    add_build_parser(toc)
    add_query_parser(toc)
    return p


def _run(argv: list[str]) -> int:
    args = _toc_parser().parse_args(argv)
    return args.func(args)


def test_cli_build_and_query(swept, tmp_path, capsys, count_jobs):
    path, _ = swept
    store = tmp_path / "wm.sqlite"
    shutil.copy(path, store)
    lookup = tmp_path / "wm.json"
    # the nominal sample is already stored: nothing is optimized
    rc = _run(
        [
            "toc",
            "build",
            "--task",
            TASK,
            "--env",
            ENV,
            "--samples",
            "1",
            "--store",
            str(store),
            "--budget",
            BUDGET,
            "--max-configs",
            "1",
            "--seed",
            str(SEED),
            "--out",
            str(lookup),
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0 and count_jobs == [] and "0 optimized now" in out and "1 already in" in out
    rc = _run(
        [
            "toc",
            "query",
            "--lookup",
            str(lookup),
            "--person-x",
            "0.01",
            "--person-y",
            "-0.02",
            "--json",
        ]
    )
    ans = json.loads(capsys.readouterr().out)
    assert rc == 0 and set(ans) == {
        "configs",
        "score",
        "reachability",
        "sample",
        "distance",
        "query_ms",
    }
    assert ans["sample"] == {"person/offset_x": 0.0, "person/offset_y": 0.0}
    assert ans["distance"] == pytest.approx(np.hypot(0.01, 0.02))
    assert len(ans["configs"]) == 1 and 0.0 < ans["query_ms"] < 50.0
    with pytest.raises(InvalidInputError, match="--person-yaw-deg"):
        _run(
            [
                "toc",
                "query",
                "--lookup",
                str(lookup),
                "--person-x",
                "0",
                "--person-y",
                "0",
                "--person-yaw-deg",
                "5",
            ]
        )
    with pytest.raises(ProblemMismatchError, match=r"wm\.sqlite: the budget differs"):
        _run(
            [
                "toc",
                "build",
                "--task",
                TASK,
                "--samples",
                "1",
                "--store",
                str(store),
                "--budget",
                "paper",
                "--seed",
                str(SEED),
                "--out",
                str(lookup),
            ]
        )
