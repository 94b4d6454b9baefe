"""RUN-STOP against the races of issue 21, at a CI budget: the CI-sized run of
benchmarks/bench_runstop_race.py (a real server on loopback, real WebSocket pages).

Each of these failed before the fix: a reset waiting in the system's inbox cleared a
RUN-STOP pressed after it (4-8 of 8 trials lost at 0-90 ms), a page's RUN-STOP waited
behind its Start (0.3-0.6 s), and a Start waiting for its lookup ran with the page
closed, silent, released or stopped.
"""

from __future__ import annotations

import asyncio
import importlib.util
import random
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_runstop_race.py"


@pytest.fixture(scope="module")
def bench():
    if str(BENCH.parent) not in sys.path:
        sys.path.insert(0, str(BENCH.parent))
    spec = importlib.util.spec_from_file_location("bench_runstop_race", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_runstop_race"] = mod
    spec.loader.exec_module(mod)
    return mod


def _serve(bench, build_s: float = 0.0):
    from taskcentric.bedside.web.runner import BedsideRunner
    from taskcentric.bedside.web.server import BackgroundServer

    runner = BedsideRunner("bed", "mannequin", select_factory=bench.fixed_factory(build_s),
                           camera_fps=0)
    return runner, BackgroundServer(runner)


def test_a_reset_never_clears_a_run_stop_that_came_after_it(bench):
    runner, server = _serve(bench)

    async def go():
        async with bench.Page(srv.ws_url, srv.token) as ctrl, \
                bench.Page(srv.ws_url, srv.token, watch=True) as watch:
            await asyncio.sleep(0.3)
            return await bench.race(ctrl, watch, runner, 24, random.Random(3))

    with server as srv:
        res = asyncio.run(go())
    assert res["lost"] == 0, res
    assert res["ran_after_stop"] == 0, res
    assert res["by_stopper"]["other"]["trials"] == 12 and res["paused_trials"] >= 6
    assert res["latch"]["max_ms"] <= 100.0, res["latch"]


def test_run_stop_is_shown_latched_at_once_in_every_state(bench):
    runner, server = _serve(bench)

    async def go():
        async with bench.Page(srv.ws_url, srv.token) as ctrl:
            await asyncio.sleep(0.3)
            return await bench.latency(ctrl, runner, 4, random.Random(4))

    with server as srv:
        res = asyncio.run(go())
    assert res["during_planning"]["n"] >= 3, res  # the presses did come during planning
    for state, v in res.items():
        assert v["max_ms"] <= 100.0, (state, v)


def test_a_silent_controller_is_stopped_within_a_second_and_stays_stopped(bench):
    runner, server = _serve(bench)
    with server as srv:
        res = asyncio.run(bench.deadman(srv.ws_url, srv.token, runner, 4, random.Random(5)))
    assert res["not_stopped"] == 0, res
    assert res["stopped_after_last_message_s"]["max"] <= 1.0, res
    assert res["moved_or_started_while_silent_after"] == 0, res
    assert res["kinds"]["task"] == 1 and res["latched"] >= 1


def test_no_task_starts_without_a_live_controller(bench):
    runner, server = _serve(bench, build_s=2.0)
    with server as srv:
        res = asyncio.run(bench.orphans(srv.ws_url, srv.token, runner, 1, 2.0,
                                        random.Random(6)))
    by = res["by_kind"]
    assert res["orphaned"] == 0, by
    assert by["kept"]["started"] == 1, by  # the check sees a Start that does happen
    for kind in ("close", "silent", "release", "run_stop", "run_stop_reset"):
        assert by[kind]["told"] == 1, (kind, by)  # the page says it was cancelled
