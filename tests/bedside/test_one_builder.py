"""The web page is the system ``bedside run`` runs: for the same person, position and
seed, the page's runner and the command choose the same configurations.

TOC's lookup is a stub of two samples of the person's offset across the bed (its
building takes minutes), holding sets where the nearest sample's (1-NN) and the
library selector's choices differ: a page that chose by the nearest sample, as it
once did, fails here.
"""

from __future__ import annotations

import time

import pytest

pytest.importorskip("unified_planning", reason="the planner: pip install -e '.[planning]'")
pytest.importorskip("up_fast_downward", reason="the planner: pip install -e '.[planning]'")

from selection_stubs import PAIR, StubLookup  # noqa: E402

from taskcentric.bedside import lookups  # noqa: E402
from taskcentric.bedside.run import LOOKUP_SEED, RunSpec, run_setup  # noqa: E402
from taskcentric.bedside.web.protocol import Start  # noqa: E402
from taskcentric.bedside.web.runner import BedsideRunner  # noqa: E402

# taskcentric toc optimize --task feeding --env bed --budget quick (tests/web/conftest.py)
FEEDING = [
    {"base": {"x": 1.138816, "y": -0.906091, "theta": -6.281968}, "torso": 0.288522,
     "bed": {"height": 0.000271, "head_rest_deg": 63.305009}},
]
# a base pose far from the bed: reaches nothing
AWAY = [{"base": {"x": 1.7, "y": -2.2, "theta": 0.0}, "torso": 0.2,
         "bed": {"height": 0.0, "head_rest_deg": 0.0}}]
SEED = 3
# task, shift across the bed [m], the stored sets at the samples y = 0 and y = 0.15 m:
# the nearest sample holds AWAY, the other the set that reaches the task
CASES = [
    ("BATHING", "bathing_legs", 0.03, [AWAY, PAIR]),  # nearest: the centre
    ("FEEDING", "feeding", 0.12, [FEEDING, AWAY]),  # nearest: 15 cm across
]




@pytest.fixture
def stub_lookup(monkeypatch, tmp_path):
    """``lookups.build_lookup`` answering with the case's stub; the calls it got."""
    monkeypatch.setenv("TASKCENTRIC_CACHE", str(tmp_path / "cache"))
    calls: list[tuple] = []

    def install(sets):
        lookup = StubLookup(sets)

        def build_lookup(task, room, person, *, budget="quick", seed=0, workers=1,
                         progress=True):
            calls.append((task, room, person, budget, seed))
            return lookup

        monkeypatch.setattr(lookups, "build_lookup", build_lookup)
        return lookup

    install.calls = calls
    return install


def page_selection(task_key: str, shift_y: float):
    """What the page's runner selects when its Start is pressed (the control cycle run
    by hand, no threads but the lookup's)."""
    runner = BedsideRunner("bed", "mannequin", budget="quick", seed=SEED, shift_y=shift_y,
                           camera_fps=0)
    future = runner.submit(Start(type="start", task=task_key))
    runner._handle_commands()
    future.result(timeout=5)
    deadline = time.monotonic() + 60
    while runner.lookup.get("state") != "ready":  # built in a thread of its own
        assert runner.lookup.get("state") == "building", runner.lookup
        assert time.monotonic() < deadline, runner.lookup
        time.sleep(0.01)
    for _ in range(30):  # the system selects within its first cycles (0.2 s)
        runner._cycle()
        if runner.system.selection is not None:
            break
    assert runner.system.selection is not None, runner.system.snapshot()
    return runner.system


@pytest.mark.parametrize(("task_key", "task", "shift_y", "sets"), CASES,
                         ids=[c[1] for c in CASES])
def test_the_page_chooses_the_configurations_bedside_run_chooses(stub_lookup, task_key, task,
                                                                 shift_y, sets):
    lookup = stub_lookup(sets)
    # bedside run: run_setup with no selection of its own, as cmd_run calls it
    spec = RunSpec(task=task, shift_y=shift_y, seed=SEED)
    cli = run_setup(spec, budget="quick", progress=False, max_sim_s=1.0).system
    page = page_selection(task_key, shift_y)

    assert cli.selection is not None
    assert page.offsets_used == pytest.approx(cli.offsets_used, abs=1e-9)
    assert page.selection.configs == cli.selection.configs  # base pose, torso, bed
    assert page.selection.how == cli.selection.how
    # the same lookup was asked for (TOC's seed is the system's, not the run's)
    assert set(stub_lookup.calls) == {(task, "bed", "mannequin", "quick", LOOKUP_SEED)}
    # and the case tells the selectors apart: the nearest sample's set is another
    nearest = lookups.lookup_selector(lookup)(cli.offsets_used)
    assert nearest.configs == AWAY != cli.selection.configs
