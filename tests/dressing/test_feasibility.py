"""The feasibility study: store, keys, domain, classifiers, model API, CLI, Dask path."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import time

import numpy as np
import pytest

from taskcentric.dressing import feasibility as F
from taskcentric.dressing import feasibility_store as fs
from taskcentric.errors import InvalidInputError, UnknownNameError

# poses whose tool box hits the arm on its path: the unit decides them without stepping
TOOL_HIT = [(80.0, 90.0, 10.0, 45.0), (41.41, 43.777, 59.963, 124.775)]


def fake_unit(task):
    """A deterministic stand-in for the cloth simulation: forearm ok below 70 deg of
    elbow, whole arm ok when also shoulder_x > 30."""
    q = task["q"]
    fo = q[3] < 70
    wo = fo and q[0] > 30
    return {"key": task["key"], "q": list(q), "variant": task["variant"],
            "participant": task.get("participant", F.PARTICIPANT),
            "outcome": "success" if wo else "caught", "reason": "dressed" if wo else "snagged",
            "forearm_outcome": "success" if fo else "caught", "forearm_reason": "",
            "forearm_ok": fo, "whole_ok": wo, "dressed_fraction": 1.0 if wo else 0.3,
            "peak_force": 1.0, "tool_collision": False, "stable": True, "steps": 10,
            "sim_seconds": 1.0, "wall_seconds": 0.001, "cpu_seconds": 0.001}


# ---------------------------------------------------------------------- store, keys
def test_store_resume_and_truncated_last_line(tmp_path):
    path = tmp_path / "s.jsonl"
    st = fs.Store(path)
    tasks = [fs.make_task((10.0 * k, 20.0, 30.0, 40.0)) for k in range(3)]
    st.add_plan("initial", tasks)
    for t in tasks[:2]:
        st.add_sim(fake_unit(t))
    with open(path, "a") as fh:  # a crash in the middle of a line
        fh.write('{"kind": "sim", "key": "abc", "q": [1, 2')
    st2 = fs.Store(path)
    assert set(st2.sims) == {tasks[0]["key"], tasks[1]["key"]}
    assert st2.ignored_lines == 1
    assert st2.plans["initial"][2]["key"] == tasks[2]["key"]
    st2.add_sim(fake_unit(tasks[2]))  # the torn tail was cut: the new line parses
    st3 = fs.Store(path)
    assert len(st3.sims) == 3 and st3.ignored_lines == 0
    # a re-run simulates only what is missing
    calls = []

    def counting(task):
        calls.append(task["key"])
        return fake_unit(task)

    more = tasks + [fs.make_task((5.0, 5.0, 5.0, 5.0))]
    fs._simulate(st3, fs.LocalRunner(1, counting), more, "x", None)
    assert calls == [more[3]["key"]]


def test_pose_key_is_stable_and_discriminating():
    q = (12.3456, 45.0, -3.0, 90.0)
    k = F.pose_key(q)
    assert k == F.pose_key(list(q)) == F.pose_key(np.array(q))
    assert F.pose_key((12.34561, 45.0, -3.0, 90.0)) == k  # rounded to 1e-3 deg
    assert F.pose_key((12.3456, 45.0, -3.0, 90.1)) != k
    assert len({F.pose_key(q, v) for v in F.variants()}) == len(F.variants())
    assert F.pose_key(q, participant="participant1") != k
    code = ("from taskcentric.dressing.feasibility import pose_key; "
            "print(pose_key((12.3456, 45.0, -3.0, 90.0)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={"PYTHONHASHSEED": "123", "PATH": ""})
    assert out.stdout.strip() == k


# ---------------------------------------------------------------------- domain
def test_domain_filter():
    from taskcentric.dressing.body import arm_self_collision
    from taskcentric.dressing.participant import load_participant
    from taskcentric.dressing.rom import pose_quantities

    rng = np.random.default_rng(3)
    q = rng.uniform(F.LOWER - 5, F.UPPER + 5, size=(150, 4))
    ok = F.in_domain(q)
    person = load_participant("male_50th")
    for x, o in zip(q, ok):
        inb = all(lo <= v <= hi for v, (lo, hi) in zip(x, zip(F.LOWER, F.UPPER)))
        fe = pose_quantities(x, "right")["forearm_elevation_deg"]
        free = not arm_self_collision(person, person.pose("right", x))
        assert o == (inb and abs(fe) <= 30 and free), x
    assert ok.any() and not ok.all()
    s = F.sample_domain(50, np.random.default_rng(0))
    assert s.shape == (50, 4) and F.in_domain(s).all()
    sob = F.sobol_domain(20, seed=1)
    assert sob.shape == (20, 4) and F.in_domain(sob).all()
    np.testing.assert_array_equal(sob, F.sobol_domain(20, seed=1))


def test_unit_on_a_tool_collision_pose():
    rec = F.simulate_pose(TOOL_HIT[0])
    assert rec["outcome"] == "caught" and rec["reason"] == "tool_collision"
    assert rec["whole_ok"] is False and rec["key"] == F.pose_key(TOOL_HIT[0])
    assert {"forearm_outcome", "dressed_fraction", "peak_force", "wall_seconds",
            "cpu_seconds"} <= set(rec)


# ---------------------------------------------------------------------- classifiers
def _grid(n: int = 6) -> np.ndarray:
    g = np.linspace(0, 50, n)
    return np.array(np.meshgrid(g, g, g, g)).reshape(4, -1).T


def test_radius_rule_on_synthetic_labels():
    X = _grid()  # spacing 10 deg
    y = X[:, 0] < 25  # good where shoulder_x is small
    q = np.array([[5.0, 20.0, 20.0, 20.0],   # good neighbours only -> feasible
                  [45.0, 20.0, 20.0, 20.0],  # bad neighbours only -> infeasible
                  [25.0, 20.0, 20.0, 20.0],  # neighbours on both sides -> infeasible
                  [200.0, 0.0, 0.0, 0.0]])   # no neighbour: feasible (the original's rule)
    r = F.RadiusRule().fit(X, y)
    np.testing.assert_array_equal(r.predict(q), [True, False, False, True])
    assert r.no_neighbour_fraction_ == pytest.approx(0.25)
    p = r.predict_proba(q)[:, 1]
    assert p[0] == 1.0 and p[1] == 0.0 and 0 < p[2] < 1 and p[3] == 1.0
    assert r.get_params() == {"radius_deg": 7.5, "no_neighbour": "feasible"}
    good, every = r.neighbour_counts(q)
    np.testing.assert_array_equal(every == 0, [False, False, False, True])
    assert (good <= every).all() and good[0] == every[0] and good[1] == 0
    # our strict reading: no neighbour -> infeasible (make_rule's "radius_strict")
    s = F.make_rule("radius_strict").fit(X, y)
    np.testing.assert_array_equal(s.predict(q), [True, False, False, False])
    assert s.predict_proba(q)[3, 1] == 0.0 and s.no_neighbour == "infeasible"
    with pytest.raises(InvalidInputError, match="no_neighbour"):
        F.RadiusRule(no_neighbour="maybe").fit(X, y)


def test_learned_classifier_on_a_separable_problem():
    rng = np.random.default_rng(0)
    q = F.sample_domain(400, rng)
    y = q[:, 3] + 0.5 * q[:, 0] > 80
    c = F.LearnedClassifier(seed=0, cv=3, candidates=("svc_rbf", "gradient_boosting")
                            ).fit(q[:300], y[:300])
    assert c.model_ in F.CANDIDATES and set(c.cv_scores_) == {"svc_rbf", "gradient_boosting"}
    assert c.score(q[300:], y[300:]) >= 0.9
    p = c.predict_proba(q[300:])
    assert p.shape == (100, 2) and np.allclose(p.sum(axis=1), 1.0)
    const = F.LearnedClassifier().fit(q[:10], np.ones(10, bool))
    assert const.model_ == "constant" and const.predict(q[:3]).all()


def test_choose_uncertain_spacing():
    rng = np.random.default_rng(1)
    pool = rng.uniform(0, 100, size=(500, 4))
    prob = rng.uniform(0, 1, 500)
    idx = fs.choose_uncertain(prob, pool, 20, min_dist_deg=8.0)
    assert len(idx) == 20 and len(set(idx)) == 20
    d = np.linalg.norm(pool[idx][:, None] - pool[idx][None], axis=-1)
    assert d[~np.eye(20, dtype=bool)].min() >= 8.0
    assert np.abs(prob[idx] - 0.5).mean() < np.abs(prob - 0.5).mean()


# ---------------------------------------------------------------------- the model API
def _write_labels(path, n_train=300, n_test=60, seed=0):
    rng = np.random.default_rng(seed)
    q = F.sample_domain(n_train + n_test, rng)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(F.CSV_COLUMNS)
        for k, x in enumerate(q):
            r = fake_unit({"key": "", "q": list(x), "variant": "label"})
            w.writerow([*(f"{v:.3f}" for v in x), int(r["forearm_ok"]), int(r["whole_ok"]),
                        r["outcome"], r["reason"], "train" if k < n_train else "test", "label"])
    return q


def test_feasibility_model_api(tmp_path):
    path = tmp_path / "labels.csv"
    _write_labels(path)
    path.with_suffix(".json").write_text(json.dumps(
        {"models": {"forearm": "gradient_boosting", "whole": "svc_rbf"}, "simulations": 360}))
    m = F.load_feasibility(path)
    assert m.heads["forearm"].model_ == "gradient_boosting"
    rng = np.random.default_rng(5)
    q = rng.uniform(F.LOWER, F.UPPER, size=(20000, 4))
    m.feasible("forearm", q[:10])
    from threadpoolctl import threadpool_limits

    # CPU time on one thread: a loaded machine's waiting does not count, and no OpenMP
    # thread spins on a busy core (which counted 2.4 s of CPU for 0.2 s of work in CI)
    with threadpool_limits(1):
        t = time.process_time()
        f = m.feasible("forearm", q)
        dt = time.process_time() - t
    assert f.shape == (20000,) and f.dtype == bool
    assert dt < 2.0  # the benchmark holds the 0.5 s target (wall, idle machine)
    dom = F.in_domain(q)
    assert not f[~dom].any()  # outside the domain: never feasible
    truth = q[:, 3] < 70
    assert (f[dom] == truth[dom]).mean() > 0.85
    p = m.probability("whole_arm", q[:100])
    assert p.shape == (100,) and ((0 <= p) & (p <= 1)).all() and (p[~dom[:100]] == 0).all()
    np.testing.assert_array_equal(m.feasible("upper_arm", q[:50]), m.feasible("whole_arm", q[:50]))
    with pytest.raises(UnknownNameError):
        m.feasible("elbow", q[:2])
    s = m.summary()
    assert {"simulations", "classifier", "accuracy", "rule"} <= set(s)
    r = F.load_feasibility(path, rule="radius")
    assert r.feasible("forearm", q[:500]).shape == (500,)
    strict = F.load_feasibility(path, rule="radius_strict")
    assert not (strict.feasible("forearm", q[:500]) & ~r.feasible("forearm", q[:500])).any()
    assert strict.summary()["classifier"]["whole"] == "radius_7.5deg_strict"
    with pytest.raises(UnknownNameError):
        F.load_feasibility(path, rule="nearest")


def test_flip_rates_and_sample():
    rows = [fake_unit(fs.make_task((10.0 * k, 20.0, 30.0, 10.0 * k))) for k in range(12)]
    pick = fs.flip_sample(rows, 4, np.random.default_rng(0))
    assert len(pick) == 4
    assert len({(r["forearm_ok"], r["whole_ok"]) for r in pick}) == \
        len({(r["forearm_ok"], r["whole_ok"]) for r in rows})


# ---------------------------------------------------------------------- CLI
def _run(argv, capsys):
    from taskcentric.cli import main

    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_quick_with_a_fake_unit(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(fs, "run_task", fake_unit)
    monkeypatch.setattr(fs, "SHIP_DIR", tmp_path / "ship")
    monkeypatch.setattr(F, "CANDIDATES", ("logistic",))  # test time: a cheap estimator
    real = F._make_estimator

    def cheap(name, seed=0):
        if name != "logistic":
            return real(name, seed)
        from sklearn.linear_model import LogisticRegression

        return LogisticRegression()

    monkeypatch.setattr(F, "_make_estimator", cheap)
    monkeypatch.setattr(fs, "PLOT_POOL", 2000)
    out = tmp_path / "feas"
    code, so, se = _run(["dressing", "feasibility", "--budget", "quick", "--out", str(out),
                         "--ship"], capsys)
    assert code == 0, se
    rep = json.loads((out / "feasibility.json").read_text())
    assert rep["simulations"] >= 14 and rep["counts"]["new_this_run"] == rep["simulations"]
    assert {"classifier", "accuracy", "rules", "flip", "counts", "seconds", "command",
            "version", "class_balance"} <= set(rep)
    assert (out / "feasibility.png").stat().st_size > 1000
    rows = list(csv.DictReader(open(tmp_path / "ship" / F.DATA_CSV)))
    assert {r["split"] for r in rows} == {"train", "test", "test2", "flip"}
    assert set(rep["rules"]["learned"]["whole"]["test_sets"]) == {"test", "test2"}
    assert tuple(rows[0]) == F.CSV_COLUMNS
    meta = json.loads((tmp_path / "ship" / F.DATA_META).read_text())
    model = F.load_feasibility(tmp_path / "ship" / F.DATA_CSV)
    assert model.summary()["simulations"] == meta["simulations"]
    # resume: nothing new
    code, so, se = _run(["dressing", "feasibility", "--budget", "quick", "--out", str(out),
                         "--quiet"], capsys)
    assert code == 0
    rep2 = json.loads((out / "feasibility.json").read_text())
    assert rep2["counts"]["new_this_run"] == 0 and rep2["simulations"] == rep["simulations"]


@pytest.mark.parametrize("argv", [
    ["--budget", "huge"],
    ["--budget", "quick", "--workers", "0"],
    ["--budget", "quick", "--workers", "1000"],
    ["--budget", "quick", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
    ["--budget", "quick", "--seed", "-1"],
])
def test_cli_bad_input_exit_2(argv, tmp_path, capsys):
    code, so, se = _run(["dressing", "feasibility", *argv, "--out", str(tmp_path / "o")],
                        capsys)
    assert code == 2
    assert len(se.strip().splitlines()) == 1


def test_cli_unreachable_scheduler(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(fs, "SCHEDULER_TIMEOUT_S", 1.0)
    code, so, se = _run(["dressing", "feasibility", "--budget", "quick", "--scheduler",
                         "tcp://127.0.0.1:9", "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "--scheduler" in se
    assert len(se.strip().splitlines()) == 1


# ---------------------------------------------------------------------- Dask
def test_dask_path_matches_local():
    distributed = pytest.importorskip("distributed")
    tasks = [fs.make_task(q) for q in TOOL_HIT]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client, fs.DaskRunner(client=client) as runner:
        got = {r["key"]: r for r in runner.imap(tasks)}
    assert set(got) == {t["key"] for t in tasks}
    local = {r["key"]: r for r in fs.LocalRunner(1).imap(tasks)}
    for k in got:
        assert got[k]["outcome"] == local[k]["outcome"] == "caught"
        assert got[k]["whole_ok"] == local[k]["whole_ok"]


def test_the_model_digest_changes_with_what_decides_the_answers():
    """The digest a plan records (``made_for.feasibility_model``)."""
    m = F.load_feasibility()
    d = m.digest()
    assert len(d) == 64 and d == F.load_feasibility().digest()
    assert F.MarginFeasibility(m, 5.0).digest() != d
    assert F.MarginFeasibility(m, 5.0).digest() != F.MarginFeasibility(m, 2.0).digest()
    t = m.train
    flipped = t.whole.copy()
    flipped[0] = not flipped[0]
    a = F.FeasibilityModel(F.LabelledSet(t.q, t.forearm, t.whole), rule="radius")
    b = F.FeasibilityModel(F.LabelledSet(t.q, t.forearm, flipped), rule="radius")
    assert a.digest() != b.digest() and a.digest() != d  # one label; the rule
