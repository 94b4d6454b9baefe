"""A plan's execution in cloth simulation: the controller's laws, the movable arm, a nominal
trial, reproducibility across workers, the force stop, ``dressing simulate`` and bad input.

The cloth trials here use a coarser sleeve (16 points a ring, 3 cm rings, 5 ms steps) and a
forearm-only plan, so the file runs in well under a minute; the full 20-trial run of a
two-subtask plan at the default resolution is marked slow.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re

import mujoco
import numpy as np
import pytest

from taskcentric.cli import main
from taskcentric.dressing import execution as ex
from taskcentric.dressing.cloth import ClothParams, build_scene, set_arm_pose
from taskcentric.dressing.participant import load_participant
from taskcentric.dressing.policy import sleeve_trajectory
from taskcentric.errors import InvalidInputError

FAST = ClothParams(n_around=16, spacing=0.03, timestep=0.005, settle_time=0.5)
GOOD_POSE = (90.0, 50.0, 0.0, 30.0)


@pytest.fixture(scope="module")
def forearm_plan() -> dict:
    return ex.hand_made_plan(steps=[("forearm", GOOD_POSE)])


@pytest.fixture(scope="module")
def trial_s5(forearm_plan):
    """Trial 0 of the forearm plan with 5 deg of arm motion, seed 7."""
    return ex.run_trial(ex.parse_plan(forearm_plan), 0, arm_motion_deg=5.0, seed=7,
                        params=FAST)[0]


def _no_wall(rec: ex.TrialRecord) -> dict:
    d = rec.as_dict()
    d.pop("wall_seconds")
    return d


# ------------------------------------------------------------------------ the control laws


def test_distance_correction_keeps_5cm_and_is_capped():
    assert ex.distance_correction(0.05) == 0.0
    assert ex.distance_correction(0.07) == pytest.approx(-0.02)  # too far: toward the arm
    assert ex.distance_correction(0.03) == pytest.approx(0.02)  # too close: away from it
    assert ex.distance_correction(0.20) == pytest.approx(-0.05)  # capped at +-5 cm
    assert ex.distance_correction(-0.10) == pytest.approx(0.05)
    assert ex.distance_correction(None) == 0.0
    assert ex.distance_correction(math.nan) == 0.0


def test_distance_loop_converges_to_the_target_over_a_moving_arm():
    # 1-D closed loop along the tool's Z: the arm's surface rises 2 cm during the run; the
    # PD update on the corrected error brings the tool back to 5 cm from it
    c = ex.ControllerParams()
    rng = np.random.default_rng(0)
    z, prev = 0.09, None
    for k in range(400):
        surface = 0.0 if k < 100 else 0.02
        meas = z - surface + rng.normal(0.0, c.sensor_noise)
        e = np.array([0.0, 0.0, ex.distance_correction(meas)])
        v = ex.tool_velocity(e, prev, c, 0.15)
        assert np.linalg.norm(v) <= 0.15 + 1e-12
        prev = e
        z += v[2] * c.period
    assert z - 0.02 == pytest.approx(0.05, abs=0.004)


def test_tool_velocity_is_speed_limited_and_points_at_the_error():
    c = ex.ControllerParams()
    v = ex.tool_velocity(np.array([0.3, 0.0, 0.0]), None, c, 0.15)
    np.testing.assert_allclose(v, [0.15, 0.0, 0.0])
    v = ex.tool_velocity(np.array([0.01, 0.0, 0.0]), None, c, 0.15)
    np.testing.assert_allclose(v, [c.kp * 0.01, 0.0, 0.0])


def test_drift_stays_within_the_bound_and_is_seeded():
    a = ex.ArmDrift.draw(5.0, np.random.default_rng(3))
    b = ex.ArmDrift.draw(5.0, np.random.default_rng(3))
    ts = np.linspace(0.0, 20.0, 2001)
    da = np.array([a.delta(t) for t in ts])
    assert np.abs(da).max() <= 5.0 + 1e-12
    assert np.abs(da).max() > 1.0  # it moves
    np.testing.assert_array_equal(da, [b.delta(t) for t in ts])
    assert np.abs(np.diff(da, axis=0)).max() < 0.1  # smooth: < 0.1 deg per 10 ms
    assert not ex.ArmDrift.draw(0.0, np.random.default_rng(3)).delta(4.0).any()


def test_movable_arm_follows_a_new_pose():
    person = load_participant("male_50th")
    arm = person.pose("right", GOOD_POSE)
    scene = build_scene(arm, sleeve_trajectory(arm, "forearm"), params=FAST, movable_arm=True)
    d = mujoco.MjData(scene.model)
    arm2 = person.pose("right", (80.0, 60.0, 10.0, 45.0))
    set_arm_pose(scene, d, arm2)
    mujoco.mj_kinematics(scene.model, d)
    ref = build_scene(arm2, sleeve_trajectory(arm2, "forearm"), params=FAST)
    dr = mujoco.MjData(ref.model)
    mujoco.mj_kinematics(ref.model, dr)
    np.testing.assert_allclose(d.geom_xpos[scene.arm_geoms], dr.geom_xpos[ref.arm_geoms],
                               atol=1e-12)
    caps = scene.arm_geoms[:-1]  # the fist is a sphere: its axis does not matter
    za = d.geom_xmat[caps].reshape(-1, 3, 3)[:, :, 2]
    zb = dr.geom_xmat[ref.arm_geoms[:-1]].reshape(-1, 3, 3)[:, :, 2]
    np.testing.assert_allclose(np.abs((za * zb).sum(axis=1)), 1.0, atol=1e-12)
    with pytest.raises(ValueError, match="movable_arm=True"):
        set_arm_pose(ref, dr, arm2)


# ------------------------------------------------------------------------------ the trials


def test_nominal_trial_on_a_known_good_pose_succeeds(forearm_plan):
    rec, runs = ex.run_trial(ex.parse_plan(forearm_plan), 0, arm_motion_deg=0.0, seed=0,
                             params=FAST, record_every=0.5)
    (s,) = rec.subtasks
    assert rec.success and (s.outcome, s.reason) == ("success", "dressed")
    assert not rec.stopped and s.waypoints_reached == s.waypoints
    assert s.max_drift_deg == 0.0
    assert 0.0 < rec.max_force_n < 10.0
    # the distance loop kept the tool off the arm, near its 5 cm
    assert 0.01 < s.min_distance_m < 0.06
    assert len(runs) == 1
    assert abs(len(runs[0].frames) - sum(x.sim_seconds for x in rec.subtasks) / 0.5) <= 1


def test_same_seed_same_trial_whatever_the_workers(forearm_plan, trial_s5):
    assert trial_s5.success  # 5 deg of motion on a good pose
    assert 0.5 < trial_s5.subtasks[0].max_drift_deg <= 5.0
    rep = ex.simulate_plan(forearm_plan, trials=2, arm_motion_deg=5.0, seed=7, workers=2,
                           params=FAST)
    assert _no_wall(rep.records[0]) == _no_wall(trial_s5)
    assert rep.records[1].subtasks[0].max_drift_deg != trial_s5.subtasks[0].max_drift_deg
    assert rep.trials == 2 and rep.success_rate == sum(r.success for r in rep.records) / 2
    assert rep.max_force_n == max(r.max_force_n for r in rep.records)


def test_force_stop_ends_the_trial(forearm_plan):
    # a jam: the force reading jumps to 12 N one second into the pull
    t_jam = FAST.settle_time + 1.0
    rep = ex.simulate_plan(forearm_plan, trials=1, arm_motion_deg=0.0, seed=0, params=FAST)
    assert rep.stops == 0
    plan = ex.parse_plan(forearm_plan)
    rec, _ = ex.run_trial(plan, 0, arm_motion_deg=0.0, seed=0, params=FAST,
                          force_hook=lambda t, f: 12.0 if t >= t_jam else f)
    (s,) = rec.subtasks
    assert rec.stopped and not rec.success
    assert (s.outcome, s.reason) == ("caught", "force") and s.force_stopped
    assert s.peak_force_n == pytest.approx(12.0)
    assert s.sim_seconds == pytest.approx(t_jam, abs=0.05)
    assert s.waypoints_reached < s.waypoints


# --------------------------------------------------------------------------------- the CLI


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_json_has_the_report_keys(capsys, tmp_path, monkeypatch):
    from importlib import resources

    from taskcentric.dressing.plan_file import bind

    monkeypatch.setattr(ex, "ClothParams", lambda: FAST)  # the CLI's default cloth, coarser
    # `dressing simulate` runs a plan bound to its participant that dresses every sleeve
    # the person needs: male_50th's right sleeve only, in one whole-arm pull
    male = resources.files("taskcentric").joinpath("data", "participants", "male_50th.yaml")
    who = tmp_path / "right_only.yaml"
    who.write_text(male.read_text().replace("[left, right]", "[right]"))
    plan = ex.hand_made_plan(str(who), steps=[("whole_arm", GOOD_POSE)])
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(bind(plan, load_participant(str(who)), participant_file=str(who))))
    code, out, err = run(capsys, "dressing", "simulate", "--plan", str(tmp_path), "--trials",
                         "1", "--arm-motion-deg", "0", "--json", "--quiet")
    assert code == 0, err
    rec = json.loads(out)
    assert {"success_rate", "trials", "max_force_n", "stops"} <= set(rec)
    assert rec["trials"] == 1 and rec["success_rate"] == 1.0 and rec["stops"] == 0
    assert rec["records"][0]["subtasks"][0]["outcome"] == "success"


def _plan_with(forearm_plan: dict, **changes) -> dict:
    p = json.loads(json.dumps(forearm_plan))
    sub = changes.pop("sub", None)
    p.update(changes)
    if sub:
        p["subtasks"][0].update(sub)
    return p


@pytest.mark.parametrize(
    ("change", "args", "pattern"),
    [
        (None, ("--plan", "{d}/none.json"), r"none\.json: no such plan file"),
        ({"format": "plan/0"}, (), r"format = 'plan/0' is not valid; expected "
                                  r"'taskcentric-dressing-plan/1'"),
        ({"participant": {"name": "nobody", "file": None}}, (),
         r"participant\.name = 'nobody' is not valid; expected one of: male_50th"),
        ({"sub": {"arm": "middle"}}, (), r"subtasks\[0\]\.arm = 'middle' is not valid; "
                                         r"expected one of: left, right"),
        ({"sub": {"subtask": "sleeve"}}, (), r"subtasks\[0\]\.subtask = 'sleeve' .*forearm"),
        ({"sub": {"arm_angles_deg": {"shoulder_x": 90}}}, (),
         r"subtasks\[0\]\.arm_angles_deg\.shoulder_y = <missing> is not valid"),
        ({"sub": {"waypoints": []}}, (), r"subtasks\[0\]\.waypoints .* at least 2"),
        ({}, ("--trials", "0"), r"argument --trials: '0' is not valid; expected a number of "
                                r"trials in \[1, 10000\]"),
        ({}, ("--arm-motion-deg", "-2"), r"argument --arm-motion-deg: '-2' is not valid; "
                                         r"expected an angle \[deg\] in \[0, 45\]"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, forearm_plan, change, args, pattern):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(_plan_with(forearm_plan, **change)) if change is not None
                    else "")
    args = tuple(a.format(d=tmp_path) for a in args)
    if "--plan" not in args:
        args = ("--plan", str(path), *args)
    code, out, err = run(capsys, "dressing", "simulate", *args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert re.search(pattern, err), err


def test_library_refuses_bad_run_inputs(forearm_plan):
    for kw, name in (({"trials": 0}, "trials"), ({"arm_motion_deg": -1.0}, "arm_motion_deg"),
                     ({"workers": 0}, "workers"), ({"seed": -3}, "seed")):
        with pytest.raises(InvalidInputError, match=name):
            ex.simulate_plan(forearm_plan, **{"trials": 1, **kw})


@pytest.mark.slow
def test_twenty_trials_of_a_two_subtask_plan_at_5_deg():
    plan = ex.hand_made_plan(steps=[("forearm", GOOD_POSE), ("upper_arm", (80.0, 60.0, 0.0, 40.0))])
    rep = ex.simulate_plan(plan, trials=20, arm_motion_deg=5.0, seed=0, workers=2)
    assert rep.trials == 20 and rep.success_rate >= 0.9
    assert rep.max_force_n < ClothParams().force_stop and rep.stops == 0
    assert all(len(r.subtasks) == 2 for r in rep.records)
    assert dataclasses.is_dataclass(rep)
