"""The plan's validation in cloth simulation: which candidate it keeps, and what it reports."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from taskcentric.dressing import validate as V
from taskcentric.dressing.optimize import SubtaskResult
from taskcentric.errors import InvalidInputError


def result(side: str, subtask: str, q, alternatives=(), score: float = 0.0,
           fixed_point=None) -> SubtaskResult:
    T = np.tile(np.eye(4), (3, 1, 1))
    T[:, :3, 3] = [[0.3, 0.2, 1.0], [0.2, 0.2, 1.0], [0.0, 0.2, 1.2]]
    return SubtaskResult(
        side=side, subtask=subtask, q_deg=tuple(map(float, q)), other_q_deg=(90, 0, 0, 80),
        score=score, feasible=True, torque_cost=0.5, stretch_m=None, stretch_excess_m=0.0,
        fixed_point=fixed_point, base=(0.8, 0.0, 3.1), torso=0.1, reach=1.0,
        manipulability=0.3, robot_score=-0.3, person_T_tool=T, labels=("a", "b", "c"),
        person_T_gripper=T, joint_path=np.zeros((3, 7)),
        n_feasible_grid=10, alternatives=tuple(alternatives))


class FakeTrials:
    """Succeeds in every trial iff each subtask's elbow angle is below ``ok_below``."""

    def __init__(self, participant, settings, seed, workers, ok_below=100.0):
        self.s, self.ok_below, self.simulations, self.chains = settings, ok_below, 0, []

    def run(self, chain):
        self.chains.append([(r.side, r.subtask, r.q_deg) for r in chain])
        good = all(r.q_deg[3] < self.ok_below for r in chain)
        n = self.s.trials if good else 1
        self.simulations += n
        return (n if good else 0), n, []

    def close(self, cancel=False):
        pass


@pytest.fixture
def fake(monkeypatch):
    made = {}

    def trials(*a, **k):
        made["t"] = FakeTrials(*a, **k)
        return made["t"]

    def finish(scene, r, q, bt, feas, **kw):
        return replace(r, q_deg=tuple(map(float, q)), alternatives=(), score=r.score + 0.1)

    monkeypatch.setattr(V, "_Trials", trials)
    monkeypatch.setattr(V, "finish_candidate", finish)

    class Scene:
        def __init__(self, participant):
            pass

    import taskcentric.dressing.robot_scene as rs

    monkeypatch.setattr(rs, "DressingScene", Scene)
    return made


def run(ranked, settings=None):
    return V.validate("someone", ranked, None, budget=None, seed=0, workers=1,
                      settings=settings or V.ValidationSettings(trials=4, candidates=3))


def test_the_optimizers_pose_is_kept_when_it_succeeds(fake):
    r = result("left", "whole_arm", (10, 20, 30, 40), [(1.0, (0, 0, 0, 120), (0.8, 0, 3, 0.1))])
    label, subs, total, rep = run([("left whole_arm", 0.1, [r])])
    assert subs[0] is r and label == "left whole_arm" and rep["validated"]
    assert rep["subtasks"] == [{"arm": "left", "subtask": "whole_arm", "candidate": 0,
                                "candidates_tried": 1, "successes": 4, "trials": 4,
                                "validated": True}]
    assert rep["simulations"] == 4 and rep["trial_index_from"] == V.VALIDATION_INDEX


def test_a_failing_pose_is_replaced_by_the_next_candidate(fake):
    alts = [(1.0, (0, 0, 0, 110), (0.8, 0, 3, 0.1)), (2.0, (5, 5, 5, 60), (0.7, 0, 3, 0.1))]
    r = result("left", "forearm", (10, 20, 30, 105), alts)
    u = result("left", "upper_arm", (10, 20, 30, 50))
    label, subs, _, rep = run([("left forearm -> left upper_arm", 0.2, [r, u])])
    assert subs[0].q_deg == (5, 5, 5, 60) and rep["subtasks"][0]["candidate"] == 2
    assert rep["subtasks"][0]["candidates_tried"] == 3 and rep["validated"]
    # the upper arm is simulated after the chosen forearm pose, in one chain
    assert fake["t"].chains[-1] == [("left", "forearm", (5, 5, 5, 60)),
                                    ("left", "upper_arm", (10, 20, 30, 50))]


def test_the_next_sequence_is_tried_when_no_candidate_succeeds(fake):
    bad = result("left", "whole_arm", (10, 20, 30, 120), [(1.0, (0, 0, 0, 130), (0.8, 0, 3, 0))])
    f = result("left", "forearm", (10, 20, 30, 40))
    u = result("left", "upper_arm", (10, 20, 30, 50))
    label, subs, _, rep = run([("left whole_arm", 0.1, [bad]),
                               ("left forearm -> left upper_arm", 0.3, [f, u])])
    assert label == "left forearm -> left upper_arm" and rep["validated"]
    assert [s["sequence"] for s in rep["sequences_tried"]] == ["left whole_arm", label]
    assert not rep["sequences_tried"][0]["validated"]


def test_nothing_validates_then_the_most_successful_is_kept_and_said(fake):
    bad = result("left", "whole_arm", (10, 20, 30, 120))
    label, subs, _, rep = run([("left whole_arm", 0.1, [bad])],
                              V.ValidationSettings(trials=4, candidates=1, max_sequences=1))
    assert subs[0] is bad and not rep["validated"]
    assert "NOT validated" in V.summary(rep) and "left whole_arm 0/1" in V.summary(rep)


def test_a_second_arm_is_refined_again_when_the_first_arms_end_moved(fake):
    first = result("left", "whole_arm", (10, 20, 30, 120),
                   [(1.0, (0, 0, 0, 50), (0.8, 0, 3, 0))])
    second = result("right", "whole_arm", (10, 20, 30, 40), fixed_point=(9.0, 9.0, 9.0))
    label, subs, _, rep = run([("left whole_arm -> right whole_arm", 0.1, [first, second])])
    assert subs[0].q_deg == (0, 0, 0, 50)
    # the second arm's own pose, refined against the first arm's validated end
    assert subs[1].q_deg == (10, 20, 30, 40) and subs[1] is not second
    assert rep["subtasks"][1]["candidate"] == 0 and rep["validated"]


@pytest.mark.parametrize("bad", [{"trials": -1}, {"candidates": 0}, {"arm_motion_deg": 50.0},
                                 {"max_sequences": 9}, {"trials": 2.5}])
def test_bad_settings_are_refused_by_name(bad):
    with pytest.raises(InvalidInputError, match="validation"):
        V.ValidationSettings(**bad)


def test_planned_keeps_the_waypoints():
    r = result("right", "forearm", (1, 2, 3, 4))
    p = V.planned(r)
    assert p.arm == "right" and p.subtask == "forearm" and p.q_deg == (1, 2, 3, 4)
    np.testing.assert_allclose([w.position for w in p.waypoints], r.person_T_tool[:, :3, 3])
    assert [w.label for w in p.waypoints] == ["a", "b", "c"]
