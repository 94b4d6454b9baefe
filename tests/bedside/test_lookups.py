"""The online step: the library selector picks, among every configuration TOC stored,
the set that reaches the task for the person as sensed; the 1-NN step does not look."""

from __future__ import annotations

import pytest
from selection_stubs import PAIR, StubLookup

from taskcentric.bedside.lookups import LibrarySelector, lookup_selector
from taskcentric.models import human

# the same base pose far from the bed: reaches nothing
AWAY = {"base": {"x": 1.7, "y": -2.2, "theta": 0.0}, "torso": 0.2,
        "bed": {"height": 0.0, "head_rest_deg": 0.0}}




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
