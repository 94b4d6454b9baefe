"""The reach evaluator against a plain reference path and its own invariants."""

import numpy as np
import pytest

from taskcentric.kinematics.dexterity import jlwki
from taskcentric.kinematics.solvers import make_solver
from taskcentric.models.scene import Scene
from taskcentric.reach import ReachEvaluator
from taskcentric.tasks import load_task

CONFIGS = [
    ("wiping_mouth", {"base_x": 0.31, "base_y": -0.9, "base_theta": 0.0, "torso": 0.1,
                      "bed/head_rest": 0.0, "bed/height": 0.0}),
    ("shaving", {"base_x": 0.45, "base_y": -0.9, "base_theta": 0.3, "torso": 0.25,
                 "bed/head_rest": 0.5, "bed/height": 0.1}),
    ("scratching_knee_left", {"base_x": 1.36, "base_y": -0.9, "base_theta": 0.0,
                              "torso": 0.1, "bed/head_rest": 0.0, "bed/height": 0.0}),
    ("cleaning_arms", {"base_x": 0.8, "base_y": 0.95, "base_theta": np.pi, "torso": 0.2,
                       "bed/head_rest": 0.3, "bed/height": 0.05}),
]


@pytest.fixture(scope="module")
def scene():
    return Scene("bed", variant="optimization")


def reference(scene, ev, task):
    """Every ikfast solution, every one collision-checked, best JLWKI of the free ones."""
    solver = make_solver("ikfast", ev.kin, 0.1)
    lo, hi = ev.kin.arm.limits("soft")
    G = scene.goals_base(task)
    torso = scene.values["torso"]
    reached, best = [], []
    for T in G:
        q = solver.solve(T[None], torso).q
        if len(q) == 0:
            reached.append(False)
            best.append(0.0)
            continue
        free = ~scene.arm_collides(q)
        s = jlwki(ev.kin.jacobian(torso, q), q, lo, hi)
        reached.append(bool(free.any()))
        best.append(float(s[free].max()) if free.any() else 0.0)
    return np.array(reached), np.array(best)


@pytest.mark.parametrize("task_name,config", CONFIGS)
def test_matches_the_reference_path(scene, task_name, config):
    task = load_task(task_name)
    scene.configure(config)
    ev = ReachEvaluator(scene, "left")
    res = ev.evaluate_task(task)
    ref_reached, ref_best = reference(scene, ev, task)
    np.testing.assert_array_equal(res.reached, ref_reached)
    np.testing.assert_allclose(res.jlwki, ref_best, atol=1e-9)


@pytest.mark.parametrize("task_name,config", CONFIGS)
def test_chosen_solutions_are_valid(scene, task_name, config):
    task = load_task(task_name)
    scene.configure(config)
    ev = ReachEvaluator(scene, "left")
    res = ev.evaluate_task(task)
    G = scene.goals_base(task)
    lo, hi = ev.kin.arm.limits("soft")
    for i in np.flatnonzero(res.reached):
        q = res.q[i]
        T = ev.kin.fk(scene.values["torso"], q[None])[0]
        assert np.abs(T - G[i]).max() < 1e-6
        assert np.all((q >= lo - 1e-9) & (q <= hi + 1e-9))
        assert not scene.arm_collides(q[None])[0]
    assert np.all(res.jlwki[~res.reached] == 0)
    # the scene's state is untouched by an evaluation
    before = scene.data.qpos.copy()
    ev.evaluate_task(task)
    np.testing.assert_array_equal(before, scene.data.qpos)


def test_collisions_only_remove_reach(scene):
    task = load_task("cleaning_arms")
    scene.configure(CONFIGS[3][1])
    with_c = ReachEvaluator(scene, "left").evaluate_task(task)
    without = ReachEvaluator(scene, "left", check_collisions=False).evaluate_task(task)
    assert np.all(with_c.reached <= without.reached)
    assert np.all(with_c.jlwki <= without.jlwki + 1e-12)


def test_many_configurations_at_once_equal_one_at_a_time(scene):
    ev = ReachEvaluator(scene, "left")
    cases, singles = [], []
    for name, config in CONFIGS:
        scene.configure(config)
        task = load_task(name)
        cases.append(ev.case(scene.goals_world(task)))
        singles.append(ev.evaluate_task(task))
    for many, one in zip(ev.evaluate_many(cases), singles, strict=True):
        np.testing.assert_array_equal(many.reached, one.reached)
        np.testing.assert_allclose(many.jlwki, one.jlwki)
        assert many.n_collision_checks == one.n_collision_checks
    assert ev.evaluate_many([]) == []
