"""The seated body and wheelchair around the dressed arm, and the arm's self-collision rule."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from taskcentric.dressing.arm import Capsule
from taskcentric.dressing.body import (
    Box,
    arm_self_collision,
    body_capsules,
    capsule_box_distance,
    segment_distance,
    segment_distances,
    wheelchair_parts,
)
from taskcentric.dressing.cloth import ClothParams, build_scene, simulate_pull
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.policy import sleeve_trajectory


@pytest.fixture(scope="module")
def person():
    return load_participant("male_50th")


def test_segment_distance_against_hand_computed_cases():
    o = np.zeros(3)
    x = np.array([1.0, 0.0, 0.0])
    assert segment_distance(o, x, np.array([0.5, 1, 0]), np.array([0.5, 2, 0])) == pytest.approx(1)
    # skew segments crossing at a distance of 0.3
    assert segment_distance(o, x, np.array([0.5, -1, 0.3]),
                            np.array([0.5, 1, 0.3])) == pytest.approx(0.3)
    # end to end
    assert segment_distance(o, x, np.array([2.0, 0, 0]), np.array([3.0, 0, 0])) == pytest.approx(1)
    # parallel, overlapping
    assert segment_distance(o, x, np.array([0.2, 0.1, 0]),
                            np.array([0.8, 0.1, 0])) == pytest.approx(0.1)


def test_batched_segment_distances_match_the_scalar_ones_with_point_segments():
    rng = np.random.default_rng(3)
    a0, a1, b0, b1 = (rng.normal(size=(400, 3)) for _ in range(4))
    a1[:50] = a0[:50]  # a point and a segment
    b1[50:100] = b0[50:100]  # a segment and a point
    a1[100:120], b1[100:120] = a0[100:120], b0[100:120]  # two points
    b1[120:140] = b0[120:140] + 2.0 * (a1[120:140] - a0[120:140])  # parallel
    got = segment_distances(a0, a1, b0, b1)
    want = [segment_distance(*v) for v in zip(a0, a1, b0, b1, strict=True)]
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_capsule_box_distance_sign():
    box = Box((0.0, 0.0, 0.0), (0.1, 0.1, 0.1), "b")
    clear = Capsule((0.0, 0.0, 0.3), (0.2, 0.0, 0.3), 0.05, "x")
    into = Capsule((0.0, 0.0, 0.12), (0.2, 0.0, 0.12), 0.05, "x")
    assert capsule_box_distance(clear, box) == pytest.approx(0.15)
    assert capsule_box_distance(into, box) == pytest.approx(-0.03)


def test_the_trunk_reaches_the_shoulders_and_sits_on_the_seat(person):
    caps = {c.segment: c for c in body_capsules(person)}
    for side in ("left", "right"):
        sc = [c for c in body_capsules(person) if c.segment == f"scapula_{side}"][-1]
        np.testing.assert_allclose(sc.p1, person.shoulder(side), atol=1e-9)
    pelvis = caps["pelvis"]
    seat = next(b for b in wheelchair_parts(person)[0] if b.name == "seat")
    seat_top = seat.centre[2] + seat.half[2]
    assert pelvis.p0[2] - pelvis.radius == pytest.approx(seat_top, abs=0.01)
    # a taller seated trunk moves the whole trunk, not just the shoulders
    taller = dataclasses.replace(person, shoulder_height=person.shoulder_height + 0.05)
    assert max(c.p1[2] for c in body_capsules(taller) if c.segment == "head") == pytest.approx(
        max(c.p1[2] for c in body_capsules(person) if c.segment == "head") + 0.05)


def test_self_collision_flags_an_arm_into_the_body_and_not_a_free_pose(person):
    assert arm_self_collision(person, person.pose("right", (90, 90, 0, 0))) == []
    assert arm_self_collision(person, person.pose("right", (90, 50, 0, 30))) == []
    # hanging straight down beside the seat: the hand goes through the seat and thigh
    hits = arm_self_collision(person, person.pose("right", (90, 0, 0, 0)))
    assert {h[1] for h in hits} & {"seat", "thigh_right", "pelvis"}
    # the forearm folded across the chest (upper arm forward, turned in, elbow bent
    # fully) puts the hand through the trunk; turned out, the forearm rises beside the head
    assert arm_self_collision(person, person.pose("right", (90, 90, 0, 135))) == []
    hits = arm_self_collision(person, person.pose("right", (90, 90, 90, 135)))
    assert any(h[1] in ("spine", "abdomen", "scapula_left", "head") for h in hits)
    # the same pose without a wheelchair still hits the body, not a chair part
    plain = dataclasses.replace(person, wheelchair=None)
    hits = arm_self_collision(plain, plain.pose("right", (90, 0, 0, 0)))
    assert not {h[1] for h in hits} & {"armrest_right", "backrest"}


def test_a_whole_arm_pull_in_the_seated_scene_labels_its_forearm_stage(person):
    arm = person.pose("right", (90, 50, 0, 30))
    traj = sleeve_trajectory(arm, "whole_arm")
    p = ClothParams(n_around=16, spacing=0.03)
    scene = build_scene(arm, traj, params=p, participant=person)
    names = [scene.model.geom(i).name for i in range(scene.model.ngeom)]
    assert any(n.startswith("body/") for n in names) and "chair/seat" in names
    r, _ = simulate_pull(scene, "whole_arm")
    assert r.stable
    assert (r.outcome, r.forearm_outcome) == ("success", "success")
    # a forearm pull has no stage label
    fore = build_scene(arm, sleeve_trajectory(arm, "forearm"), params=p, participant=person)
    r2, _ = simulate_pull(fore, "forearm")
    assert r2.forearm_outcome == ""
