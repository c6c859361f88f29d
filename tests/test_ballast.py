"""Ballast: the mass that sinks a robot that floats (Robot.with_ballast, robot_walk.ballast_for).

Each number against its closed form: a point mass adds its weight and no buoyancy, and
moves the centre of mass to the masses' mean; ``ballast = "auto"`` makes the weight less
buoyancy BALLAST_SHARE of the weight.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.current_limit import current_limit
from uwrctl_pin.exceptions import ParameterError, ScenarioError
from uwrctl_pin.robot import example_robot
from uwrctl_pin.scenario.robot_walk import (
    BALLAST_SHARE,
    RobotWalkScenario,
    ballast_for,
    check_scenario,
    parse_robot_scenario,
    run_robot_walk,
)


@pytest.fixture(scope="module")
def solo():
    return example_robot("solo12")


def test_a_ballast_adds_its_weight_and_no_buoyancy_at_the_bodys_mass_centre(solo):
    heavy = solo.with_ballast(2.0)
    assert heavy is not solo and solo.total_mass == pytest.approx(2.5, abs=1e-3)
    assert heavy.total_mass == pytest.approx(solo.total_mass + 2.0, abs=1e-12)
    before, after = current_limit(solo, 0.0), current_limit(heavy, 0.0)
    assert after.buoyancy == pytest.approx(before.buoyancy, rel=1e-12)
    assert after.submerged_weight - before.submerged_weight == pytest.approx(2.0 * 9.81,
                                                                              rel=1e-6)
    # the centre of mass: the masses' mean, the ballast at the root body's own centre
    q = solo.standing_configuration()
    c0 = pin.centerOfMass(solo.model, solo.model.createData(), q).copy()
    c1 = pin.centerOfMass(heavy.model, heavy.model.createData(), q).copy()
    body = solo.model.inertias[1]
    data = solo.model.createData()
    pin.forwardKinematics(solo.model, data, q)
    at = data.oMi[1].act(body.lever)
    m = solo.total_mass
    assert c1 == pytest.approx((m * c0 + 2.0 * at) / (m + 2.0), abs=1e-12)
    # the legs, feet and standing angles are the robot's
    assert heavy.leg_names == solo.leg_names
    assert np.array_equal(heavy.standing_angles, solo.standing_angles)
    assert solo.with_ballast(0.0) is solo
    for bad in (-1.0, float("nan"), float("inf"), True, "2"):
        with pytest.raises(ParameterError, match="ballast"):
            solo.with_ballast(bad)


def test_auto_ballast_presses_the_feet_with_the_share_of_the_weight(solo):
    still = current_limit(solo, 0.0)
    assert still.submerged_weight < 0  # solo12 floats in seawater
    mass = ballast_for(solo, 1025.0)
    heavy = current_limit(solo.with_ballast(mass), 0.0)
    assert heavy.submerged_weight / heavy.weight == pytest.approx(BALLAST_SHARE, abs=1e-9)
    # nothing dry, nothing for a robot already heavier than the share (go1: 45 %)
    assert ballast_for(solo, 0.0) == 0.0
    assert ballast_for(example_robot("go1"), 1025.0) == 0.0


def test_ballast_in_a_scenario_is_a_mass_or_auto():
    assert parse_robot_scenario({"ballast": "auto"}).ballast == "auto"
    assert parse_robot_scenario({"ballast": 2.5}).ballast == 2.5
    for bad in ("heavy", -1.0, [1.0]):
        with pytest.raises(ScenarioError, match="ballast"):
            check_scenario(parse_robot_scenario({"ballast": bad}))


def test_a_ballasted_robot_stands_in_seawater_on_the_share_it_was_given(tmp_path, cli):
    # solo12 floats in seawater (its feet would pull); ballasted, its feet carry 34 % of
    # its weight, and the outcome names the mass that was added
    walk = RobotWalkScenario(name="s", robot="solo12", gait="wave", speed=0.05,
                             duration=1.3, direction_deg=0.0, ballast="auto")
    outcome = run_robot_walk(walk, clearance_every=0)
    assert outcome.scenario.ballast == pytest.approx(3.37, abs=0.01)
    assert outcome.run.kept
    assert outcome.metrics["support_ratio"] == pytest.approx(BALLAST_SHARE, rel=0.05)
    # the CLI: a bad mass is one line, exit 2
    status, out, err = cli("walk", "--robot", "solo12", "--ballast", "lots")
    assert status == 2 and err.strip().splitlines() == [
        "uwrctl: error: --ballast: give a mass in kg or auto, got 'lots'"]
    status, out, err = cli("walk", "--robot", "solo12", "--ballast", "auto", "--gait", "wave",
                           "--speed", "0.05", "--direction", "0", "--duration", "0.2",
                           "--no-replay", "--out", tmp_path / "w")
    assert status in (0, 1), err
    scenario = json.loads((tmp_path / "w" / "manifest.json").read_text())["scenario"]
    assert scenario["ballast"] == pytest.approx(3.37, abs=0.01)
    assert "floats" not in err
    # without it, the walk says the robot floats (rho V - m = 3.88 kg - 2.50 kg)
    status, out, err = cli("walk", "--robot", "solo12", "--gait", "wave", "--duration", "0.2",
                           "--no-replay", "--out", tmp_path / "f")
    assert "uwrctl: warning: robot 'solo12' floats in this water (it displaces 1.38 kg " \
           "more than its mass)" in err
