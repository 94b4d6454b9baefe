"""The bedside system end to end in simulation: plan, execute, faults, RUN-STOP, safety.

The runs use a fixed selection instead of a TOC lookup (building one takes minutes):
the configurations below are what ``taskcentric toc optimize --task feeding --env bed
--budget quick`` chose (toc_robust, seed 0) for the person centred on the bed.
"""

from __future__ import annotations

import math

import pytest

from taskcentric.bedside.run import RunSpec, check_spec, parse_fault, run_setup
from taskcentric.bedside.system import Selection
from taskcentric.errors import InvalidInputError

FEEDING = [
    {"base": {"x": 1.138816, "y": -0.906091, "theta": -6.281968}, "torso": 0.288522,
     "bed": {"height": 0.000271, "head_rest_deg": 63.305009}},
    {"base": {"x": 1.055187, "y": -0.870193, "theta": -6.279927}, "torso": 0.299937,
     "bed": {"height": 0.000131, "head_rest_deg": 61.873773}},
]


def fixed(configs):
    return lambda offsets: Selection(configs, dict(offsets), 0.0)


@pytest.fixture(scope="module")
def feeding_run():
    return run_setup(RunSpec(task="feeding", person="mannequin"), fixed(FEEDING))


def test_feeding_setup_succeeds_safely(feeding_run):
    rec = feeding_run.record
    assert rec["outcome"] == "success", rec["message"]
    assert rec["goals_reached"] == rec["goals_total"] == 3
    assert rec["safety_violations"] == 0 and rec["replans"] == 0
    names = [s["name"] for s in rec["states"]]
    # the plan of Fig. 3.6, once per configuration
    assert names[:7] == ["track_tag", "register_head", "call_base_selection",
                         "configure_model_robot", "move_robot", "stop_tracking", "move_arm"]
    assert names.count("do_task") == 2
    assert all(s["outcome"] == "succeeded" for s in rec["states"])
    # the bed really moved: feeding needs the head rest >= 55 deg
    assert math.degrees(rec["achieved"][0]["bed/head_rest"]) >= 55.0
    # times are simulated and increase
    starts = [s["start_s"] for s in rec["states"]]
    assert starts == sorted(starts) and rec["sim_seconds"] > 60


def test_head_is_estimated_near_the_truth(feeding_run):
    rec = feeding_run.record
    he, ht = rec["head_estimate"], rec["head_true"]
    assert abs(he["y"] - ht["y"]) < 0.03 and abs(he["x"] - ht["x"]) < 0.05


def test_trace_logs_every_state_with_both_clocks(feeding_run):
    events = feeding_run.system.trace.events
    starts = [e for e in events if e["kind"] == "state" and e["event"] == "start"]
    assert len(starts) == len(feeding_run.record["states"])
    assert all("sim_s" in e and "wall_s" in e for e in events)
    assert any(e["kind"] == "plan" and e["ok"] for e in events)


def test_no_bed_movement_fails_feeding_posture():
    # TOC's choice for a bed that cannot move: the same base, the bed left flat
    flat = [{**c, "bed": None} for c in FEEDING[:1]]
    rec = run_setup(RunSpec(task="feeding", condition="no_bed_movement"), fixed(flat)).record
    assert rec["outcome"] == "failure"
    assert "55 deg" in rec["message"]


@pytest.mark.parametrize(("fault", "outcomes"), [
    ("run_stop@30", {"success"}),
    ("planner_failure@0", {"success"}),
    ("bed_stuck@15", {"safe_stop"}),
    ("mat_unplugged@0", {"safe_stop"}),
    ("person_leaves@20", {"safe_stop"}),
    ("tag_lost@40", {"safe_stop"}),
])
def test_faults_end_in_a_replan_or_a_safe_stop_without_violations(fault, outcomes):
    name, t = parse_fault(fault)
    rec = run_setup(RunSpec(task="feeding", faults={name: t}), fixed(FEEDING)).record
    assert rec["outcome"] in outcomes, rec["message"]
    assert rec["safety_violations"] == 0, rec["violations"]
    if rec["outcome"] == "safe_stop":
        assert rec["message"]  # says what happened and what the user can do
    if name in ("run_stop", "planner_failure"):
        assert rec["replans"] <= 1


def test_run_stop_latches_until_reset():
    name, t = parse_fault("run_stop@30")
    res = run_setup(RunSpec(task="feeding", faults={name: t}), fixed(FEEDING))
    safety = [e for e in res.system.trace.events if e["kind"] == "safety"]
    assert [e["event"] for e in safety] == ["run_stop", "reset"]
    assert safety[1]["sim_s"] >= safety[0]["sim_s"] + 4.9  # the user reset it 5 s later
    stopped = [s for s in res.record["states"] if s["outcome"] == "stopped"]
    assert stopped and stopped[0]["end_s"] == pytest.approx(30.0, abs=0.11)


@pytest.mark.parametrize(("spec", "pattern"), [
    (RunSpec(task="flying"), r"--task = 'flying'.*feeding"),
    (RunSpec(task="feeding", condition="half"), r"--condition = 'half'"),
    (RunSpec(task="feeding", room="wheelchair"), r"--room = 'wheelchair'.*bed"),
    (RunSpec(task="feeding", shift_y=0.4), r"--shift-y = 0.4 .*mattress"),
    (RunSpec(task="feeding", faults={"gremlins": 1.0}), r"--fault = 'gremlins'"),
])
def test_bad_runs_are_refused_naming_the_input(spec, pattern):
    with pytest.raises(InvalidInputError, match=pattern):
        check_spec(spec)


def test_fault_syntax():
    assert parse_fault("bed_stuck@20") == ("bed_stuck", 20.0)
    with pytest.raises(InvalidInputError, match="NAME@SECONDS"):
        parse_fault("bed_stuck@soon")
    with pytest.raises(InvalidInputError, match="start time"):
        parse_fault("bed_stuck@-5")


@pytest.fixture(scope="module")
def ended():
    """A system after a whole run (its devices still there, no step running)."""
    return run_setup(RunSpec(task="feeding"), fixed(FEEDING)).system


def test_a_reset_clears_only_the_run_stops_received_before_it(ended):
    s = ended
    s.run_stop("a")
    assert s.latched
    assert s.reset() and not s.latched
    s.latch("b")  # received after the reset, before any control cycle
    s.step(0.1)
    assert s.latched  # the reset did not apply to it
    assert s.reset() and not s.latched  # a reset after it does
    s.latch("c")
    s.latch("d")  # two presses, one reset: both cleared by a reset after them
    assert s.reset() and not s.latched and s.run_stops >= 4


def test_a_reset_resumes_a_paused_task_only_if_no_run_stop_came_after_it(ended):
    s = ended
    s.run_stop("a")
    s.status = "paused"
    s.reset()
    s.latch("b")  # before the cycle that would resume the task
    s.step(0.1)
    assert s.latched and s.status == "paused"
    plans = [e for e in s.trace.events if e["kind"] == "message"
             and "RUN-STOP was reset" in e.get("text", "")]
    assert not plans  # nothing was replanned for the reset that b overrode
