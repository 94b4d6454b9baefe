"""The online step: the library selector picks, among every configuration TOC stored,
the set that reaches the task for the person as sensed; the 1-NN step does not look."""

from __future__ import annotations

import numpy as np
import pytest

from taskcentric.bedside.lookups import LibrarySelector, lookup_selector
from taskcentric.models import human

# taskcentric toc optimize --task bathing_legs --env bed --person mannequin --budget quick
# --method toc --seed 1: a pair, one configuration on each side of the bed (reach 1)
PAIR = [
    {"base": {"x": 1.6950008920600779, "y": -0.9272443025019182, "theta": 0.11444697261973101},
     "torso": 0.22754762467802453,
     "bed": {"height": 0.045804419970318797, "head_rest_deg": 53.93914887604026}},
    {"base": {"x": 1.6143465453968633, "y": 0.9331900773263238, "theta": 3.2796963744365826},
     "torso": 0.22608638227362854,
     "bed": {"height": 0.07652067995476519, "head_rest_deg": 26.27226503086441}},
]  # fmt: skip
# the same base pose far from the bed: reaches nothing
AWAY = {"base": {"x": 1.7, "y": -2.2, "theta": 0.0}, "torso": 0.2,
        "bed": {"height": 0.0, "head_rest_deg": 0.0}}


class StubLookup:
    """Two samples of the person's offset across the bed, each with its stored set."""

    feature_names_ = ["person/offset_x", "person/offset_y"]

    def __init__(self, sets):
        self.results_ = [{"configs": s, "score": 1.0} for s in sets]
        self.X_ = np.array([[0.0, 0.0], [0.0, 0.15]])

    def predict_index(self, rows):
        d = np.linalg.norm(self.X_[None, :, :] - np.asarray(rows)[:, None, :], axis=2)
        return d.argmin(axis=1)


@pytest.fixture(scope="module")
def mannequin():
    return human.load_person("mannequin")


def test_the_library_finds_the_set_the_nearest_sample_lacks(mannequin):
    lookup = StubLookup([[AWAY], PAIR])
    near = lookup_selector(lookup)({"person/offset_x": 0.0, "person/offset_y": 0.01})
    assert near.configs == [AWAY]  # 1-NN: the centre sample, whatever it holds
    sel = LibrarySelector(lookup, "bathing_legs", "bed", mannequin)(
        {"person/offset_x": 0.0, "person/offset_y": 0.01})
    assert sel.configs == PAIR
    assert sel.score >= 0.6  # every goal at 3 or more of the five positions (AWAY: none)
    assert "of 5 positions" in sel.how and "own set" not in sel.how


def test_the_nearest_sample_s_set_is_kept_when_it_is_as_good(mannequin):
    lookup = StubLookup([PAIR, [AWAY]])
    sel = LibrarySelector(lookup, "bathing_legs", "bed", mannequin)(
        {"person/offset_x": 0.0, "person/offset_y": 0.0})
    assert sel.configs == PAIR
    assert "the nearest sample's own set" in sel.how
