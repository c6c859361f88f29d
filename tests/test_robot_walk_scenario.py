"""Robot walking scenarios (scenario/robot_walk.py) and ``uwrctl walk``.

A short walk of every bundled scenario's kind: the walk, the water, the terrain and the
fault each still do what they do in the combination; bad keys and values are named.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from uwrctl_pin.cli import main
from uwrctl_pin.exceptions import ScenarioError, UwrctlError
from uwrctl_pin.scenario.robot_walk import (
    FailureReason,
    load_robot_scenario,
    parse_robot_scenario,
    robot_scenario_names,
    run_robot_walk,
)


def test_the_bundled_scenarios_load():
    names = robot_scenario_names()
    for name in ("crab-robot-walk", "crab-robot-rough", "crab-robot-fault", "crab-robot-turn"):
        assert name in names
        scenario = load_robot_scenario(name)
        assert scenario.name == name and scenario.duration == 30.0
    rough = load_robot_scenario("crab-robot-rough")
    assert rough.terrain.startswith("rough:rms=0.03") and rough.current[0] == 0.3
    fault = load_robot_scenario("crab-robot-fault")
    assert fault.faults[0].effectiveness == pytest.approx(0.4)


@pytest.mark.parametrize("data, match", [
    ({"speeed": 0.1}, "did you mean 'speed'"),
    ({"controller": "nonsingularr"}, "did you mean 'nonsingular'"),
    ({"gait": "gallop"}, "gait must be one of"),
    ({"speed": -1.0}, "speed must be >= 0"),
    ({"envelope": [1.0, 0.0, 0.01]}, "envelope"),
    ({"terrain": "rough:rms=-1,length=0.3"}, "rms"),
    ({"faults": [{"leg": "L1"}]}, "needs 'leg' and 'onset'"),
    ({"faults": [{"leg": "L1", "onset": 1.0, "effectivenes": 0.5}]}, "effectiveness"),
    ({"current": [0.3, 0.0]}, "three numbers"),
    ({"feedforward": "some"}, "feedforward must be one of"),
    ({"stance_integral": "keep"}, "stance_integral must be one of"),
])
def test_bad_keys_and_values_are_named(data, match):
    with pytest.raises(UwrctlError, match=match):
        parse_robot_scenario(data, "bad.toml")


def test_replace_refuses_unknown_fields():
    with pytest.raises(ScenarioError, match="did you mean 'duration'"):
        load_robot_scenario("crab-robot-walk").replace(durationn=3.0)


def test_an_unknown_scenario_lists_the_bundled_ones():
    with pytest.raises(ScenarioError, match="crab-robot-walk"):
        load_robot_scenario("crab-robot-wlak")


@pytest.fixture(scope="module")
def short_walk():
    scenario = load_robot_scenario("crab-robot-walk").replace(duration=4.0)
    return run_robot_walk(scenario)


def test_a_short_walk_walks_sideways_and_keeps_its_envelopes(short_walk):
    m, run = short_walk.metrics, short_walk.run
    assert run.kept, run.events
    # sideways: the body moved along its +y, as commanded, and by about the command
    moved = run.q[-1, :2] - run.q[0, :2]
    assert moved[1] > 5 * abs(moved[0])
    # the command, neither short nor long: the plan follows the feet's spheres rolling on
    # their contact points (plan.rolling_footholds); holding the centres fixed walked 110 %
    assert 0.95 < m["distance_ratio"] < 1.05
    # and the feet stick: their contact points move below a millimetre per stance (3.3 mm
    # when the roll, planned as none, was counted as slip)
    assert m["slip_mean"] < 1e-3
    assert m["max_roll_deg"] < 10 and m["max_pitch_deg"] < 10
    # the water is there: the stance feet carry the submerged weight, not the dry one
    weight = run.robot.total_mass * 9.81
    normal = run.foot_force[run.t > 1.0, :, 2].sum(axis=1).mean()
    assert 0.2 * weight < normal < 0.6 * weight
    # the swing feet are off the ground most of their swing
    swing = ~run.stance[run.t > 1.0]
    lifted = run.foot_force[run.t > 1.0, :, 2][swing] == 0
    assert lifted.mean() > 0.7


def test_the_integral_law_held_in_stance_walks_the_command_and_its_feet_stick():
    """Integrating in stance, the legs' integrators wind up against each other through the
    ground: the feet slide, 0.9 mm per stance on average and up to 3.9 mm, and the body
    turns 0.76 deg (6 s forward; it walked 103 % of its command before the swings cruised,
    plan.swing_progress, and 112 % before the body balanced the legs' momentum). Held (the
    default, ``stance_integral = "hold"``), the walk is the command and the feet stick:
    0.2 mm and 0.3 mm, 0.04 deg.
    """
    walk = load_robot_scenario("crab-robot-walk").replace(controller="integral",
                                                          direction_deg=0.0, duration=6.0)
    outcome = run_robot_walk(walk, clearance_every=0)
    assert outcome.scenario.hold_path is False  # still water, a tripod: no path hold
    held = outcome.metrics
    free = run_robot_walk(walk.replace(stance_integral="integrate"), clearance_every=0).metrics
    assert 0.98 < held["distance_ratio"] < 1.02 and held["slip_mean"] < 0.5e-3
    assert free["slip_mean"] > 3.0 * held["slip_mean"]
    assert free["slip_max"] > 5.0 * held["slip_max"]
    assert free["heading_drift_max"] > 5.0 * held["heading_drift_max"]


def test_a_fault_in_the_walk_reaches_its_leg():
    scenario = load_robot_scenario("crab-robot-fault").replace(duration=3.0)
    scenario = scenario.replace(faults=(scenario.faults[0].__class__(
        leg="R2", onset=1.5, effectiveness=0.4, bias=2.0),))
    outcome = run_robot_walk(scenario, clearance_every=0)
    run = outcome.run
    index = run.robot.robot_leg("R2").joint_index
    after = run.t >= 1.5 + 1e-9
    np.testing.assert_allclose(run.tau[after][:, index],
                               0.4 * run.tau_command[after][:, index] + 2.0, atol=1e-9)


def test_cli_walk_bad_input_is_one_line(capsys):
    assert main(["walk", "crab-robot-walk", "--terrain", "rough:rms=abc"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("uwrctl: error:")
    assert main(["walk", "nope-robot"]) == 2
    assert main(["walk", "crab-robot-walk", "--current", "1,2,3,4"]) == 2
    assert main(["walk", "crab-robot-walk", "--gait", "gallop"]) == 2


def test_cli_walk_writes_its_folder(tmp_path, capsys):
    out = tmp_path / "walk"
    status = main(["walk", "crab-robot-walk", "--duration", "2", "--out", str(out),
                   "--no-replay"])
    assert status in (0, 1)
    text = capsys.readouterr().out
    assert "distance" in text and "clearance" in text and "margins" in text
    metrics = json.loads((out / "metrics.json").read_text())
    assert "success" in metrics and "clearance" in metrics
    arrays = np.load(out / "trajectory.npz")
    assert arrays["q"].shape[1] == 25 and arrays["foot_force"].shape[1:] == (6, 3)
    assert set(metrics["reasons"]) <= {str(r) for r in FailureReason}


def test_legs_mounted_closer_move_only_the_hips_fore_and_aft():
    from uwrctl_pin.exceptions import ParameterError
    from uwrctl_pin.robot.bundled import crab_robot

    robot, closer = crab_robot(), crab_robot(hip_spacing=0.7)
    for name in robot.legs:
        a = robot.hip_placement(name).translation
        b = closer.hip_placement(name).translation
        assert b[0] == pytest.approx(0.7 * a[0], abs=1e-12)
        assert b[1:] == pytest.approx(a[1:], abs=1e-12)
    assert closer.total_mass == pytest.approx(robot.total_mass)
    with pytest.raises(ParameterError, match="hip_spacing"):
        crab_robot(hip_spacing=0.0)


def test_a_walk_that_ends_within_its_settle_time_is_a_stand(tmp_path, capsys):
    """No step is commanded before the settle time ends: nothing to fall behind, no crash."""
    out = tmp_path / "short"
    assert main(["walk", "crab-robot-walk", "--duration", "0.3", "--out", str(out),
                 "--no-replay"]) == 0
    printed = capsys.readouterr().out
    assert ("distance n/a m of 0.000 m commanded (share not judged: commanded distance 0 m "
            "below 0.05 m)") in printed
    assert "targets met" in printed
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["commanded_distance"] == 0.0 and metrics["distance_ratio"] is None


def test_across_a_strong_current_the_walk_holds_its_path(monkeypatch):
    """The crab's tripod across 0.9 x its critical current on a 2 cm rough seabed (seed 2),
    10 s: where the seabed under its feet holds less than the drag they slip, and the
    body, without the path hold, stays where it was carried (8.0 cm downstream); holding
    its path it walks back between the slips (2.9 cm). In still water the hold is off."""
    import uwrctl_pin.scenario.robot_walk as robot_walk

    walk = load_robot_scenario("crab-robot-walk").replace(
        duration=10.0, terrain="rough:rms=0.02,length=0.3,seed=2", current=(0.6315, 0.0, 0.0))
    robot = robot_walk.scenario_robot(walk)
    assert robot_walk.holds_path(walk, robot)
    assert not robot_walk.holds_path(walk.replace(current=(0.0, 0.0, 0.0)), robot)
    # a scenario's own hold_path overrides the rule, both ways
    assert not robot_walk.holds_path(walk.replace(hold_path=False), robot)
    assert robot_walk.holds_path(walk.replace(current=(0.0, 0.0, 0.0), hold_path=True), robot)
    assert robot_walk.plan_key(walk) == robot_walk.plan_key(walk.replace(hold_path=False))
    outcome = run_robot_walk(walk, clearance_every=0)
    assert outcome.scenario.hold_path is True  # what was derived is what ran
    held = outcome.metrics
    monkeypatch.setattr(robot_walk, "holds_path", lambda *args: False)
    free = run_robot_walk(walk, clearance_every=0).metrics
    assert free["current_drift_max"] > 0.06
    assert held["current_drift_max"] < 0.5 * free["current_drift_max"]


def test_a_hold_path_that_is_not_a_bool_is_refused():
    from uwrctl_pin.exceptions import ScenarioError
    from uwrctl_pin.scenario.robot_walk import parse_robot_scenario

    base = {"name": "x", "robot": "crab-robot"}
    assert parse_robot_scenario({**base, "hold_path": True}).hold_path is True
    assert parse_robot_scenario(base).hold_path is None
    with pytest.raises(ScenarioError, match="hold_path"):
        parse_robot_scenario({**base, "hold_path": "yes"})


def test_the_path_hold_is_not_derived_for_a_sway_or_a_trot():
    """A crawl's sway and a trot's dynamic balance: tried there, the hold turned the walk
    (robot_walk.holds_path); a scenario's hold_path = true still asks for it."""
    import uwrctl_pin.scenario.robot_walk as robot_walk
    from uwrctl_pin.locomotion.gait import GaitPattern, RobotGait

    walk = robot_walk.RobotWalkScenario(name="go1-trot", robot="go1", gait="tripod",
                                        current=(2.0, 0.0, 0.0))
    robot = robot_walk.scenario_robot(walk)
    assert robot_walk.current_share(walk, robot) >= robot_walk.BODY_LAYER_CURRENT_SHARE
    trot = RobotGait(pattern=GaitPattern.TRIPOD).resolve(robot, robot.standing_configuration())
    crawl = RobotGait(pattern=GaitPattern.WAVE).resolve(robot, robot.standing_configuration())
    assert robot_walk.holds_path(walk, robot)  # the current's rule alone
    assert not robot_walk.holds_path(walk, robot, trot)
    assert not robot_walk.holds_path(walk, robot, crawl, sway=0.5)
    assert robot_walk.holds_path(walk, robot, crawl, sway=0.0)
    assert robot_walk.holds_path(walk.replace(hold_path=True), robot, trot, sway=0.5)
    # in still water: a gait whose feet swing at 3 x the body's speed or faster (a crawl's
    # duty 0.75) with the body layer on, unswayed; not without the layer, not a trot
    still = walk.replace(current=(0.0, 0.0, 0.0))
    assert robot_walk.holds_path(still, robot, crawl, sway=0.0, layer="qp")
    assert not robot_walk.holds_path(still, robot, crawl, sway=0.0, layer="none")
    assert not robot_walk.holds_path(still, robot, crawl, sway=0.5, layer="qp")
    assert not robot_walk.holds_path(still, robot, trot, layer="qp")
