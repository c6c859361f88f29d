"""Defaults from the robot (issue 33, item 1): standing, robots by name, gains.

A hexapod whose zero pose has its legs horizontal (``tests/data/hexa.urdf``, written by
``tests/data/make_hexa.py``) and every legged example-robot-data robot stand by the rule
of ``uwrctl_pin.locomotion.standing``; the crab keeps its own standing angles (an override).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from uwrctl_pin import cli
from uwrctl_pin.effects.terrain import FlatTerrain
from uwrctl_pin.exceptions import (
    JointSelectionError,
    ScenarioError,
    ShapeError,
    URDFError,
    UwrctlError,
    WorkspaceError,
)
from uwrctl_pin.locomotion.gait import RobotGait
from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
from uwrctl_pin.locomotion.standing import stand_robot, standing_angles, stands
from uwrctl_pin.robot import CRAB_STANDING_ANGLES, crab_robot, example_robot, load_robot
from uwrctl_pin.robot.bundled import robot_by_name
from uwrctl_pin.scenario.robot_walk import (
    ROBOT_GAINS,
    load_robot_scenario,
    parse_robot_scenario,
    robot_gains,
    robot_scenario_names,
    scenario_robot,
)
from uwrctl_pin.walking.foot import leg_with_foot
from uwrctl_pin.walking.ik import FootIK
from uwrctl_pin.walking.stance import MIN_CONDITIONING

HEXA = Path(__file__).parent / "data" / "hexa.urdf"
EXAMPLES = ["solo12", "go1", "a1", "anymal", "anymal_c", "hyq"]


@pytest.fixture(scope="module")
def hexa():
    return load_robot(HEXA, geometry=False)


def _check_standing(robot, angles):
    """The rule's properties: limits, conditioning, feet below and out of hips, one level."""
    q = robot.standing_configuration(angles.tolist())
    feet = robot.foot_positions(q)
    contact = []
    for name, record in robot.legs.items():
        leg, foot = leg_with_foot(robot.leg(name), record.foot)
        qi = robot.leg_coordinates(name, q)
        assert np.all(qi >= leg.lower - 1e-9) and np.all(qi <= leg.upper + 1e-9), name
        assert FootIK(leg, foot, np.eye(3)).conditioning(qi) >= MIN_CONDITIONING, name
        hip = q[:3] + robot.hip_placement(name).translation
        below = hip[2] - feet[name][2]
        assert below > 0.1 * np.linalg.norm(feet[name] - hip), name
        contact.append(feet[name][2] - robot.foot_radius(name))
    assert max(contact) - min(contact) < 5e-3
    assert min(contact) == pytest.approx(0.0, abs=1e-9)
    return q, feet


def test_hexapod_with_horizontal_legs_stands_out_along_each_leg(hexa):
    assert not stands(hexa, np.zeros(18)).ok
    angles = standing_angles(hexa)
    q, feet = _check_standing(hexa, angles)
    for name in hexa.legs:
        hip = hexa.hip_placement(name).translation
        out = hip[:2] / np.linalg.norm(hip[:2])
        offset = (feet[name] - q[:3] - hip)[:2]
        # Out of the hip along the leg's own direction from the body centre, not sideways.
        assert offset @ out > 0.05
        assert abs(out[0] * offset[1] - out[1] * offset[0]) < 1e-6
    assert stands(hexa, angles).ok


def test_hexapod_plans_a_walk_its_zero_pose_refused(hexa):
    # Was: "leg 'hexa.leg2' has no stance with its foot 'leg2_foot' below the hip ...".
    plan = plan_walk(hexa, RobotGait(), BodyCommand(speed=0.1), FlatTerrain(), 1.5,
                     settle=0.5, grid=0.05)
    q0 = plan.initial_configuration()
    assert stands(hexa, q0[7:]).ok


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_legged_example_robot_stands_by_the_rule(name):
    robot = example_robot(name, geometry=False)
    _check_standing(robot, standing_angles(robot))


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_derived_standing_keeps_every_joint_off_its_limits(name):
    # Of the near-best conditioned candidates the one farthest from its limits stands:
    # before, anymal_c's hips stood adducted at -0.48 rad of [-0.72, 0.49] (0.20 of the
    # range from its limit) and a 2 cm seabed's landing asked LF_HAA for -0.725 rad.
    robot = example_robot(name, geometry=False)
    q = robot.configuration(standing_angles(robot))
    for leg_name in robot.legs:
        leg = robot.leg(leg_name)
        qi = robot.leg_coordinates(leg_name, q)
        share = np.minimum(qi - leg.lower, leg.upper - qi) / (leg.upper - leg.lower)
        assert share.min() >= 0.25, (leg_name, qi)


def test_anymal_c_plans_its_crawl_on_a_rough_seabed():
    # Was refused before the run: "leg 'LF' needs joint 'LF_HAA' at -0.7252, outside its
    # limits [-0.72, 0.49] at t = 1.44 s".
    from uwrctl_pin.scenario.robot_walk import RobotWalkScenario, prepare_walk

    walk = RobotWalkScenario(name="anymal_c-wave", robot="anymal_c", gait="wave", speed=0.05,
                             direction_deg=0.0, duration=4.0, density=0.0,
                             terrain="rough:rms=0.02,length=0.3,seed=1")
    setup = prepare_walk(walk, clearance_every=0)
    assert setup.plan.duration >= 4.0


def test_the_crab_keeps_its_own_standing_angles():
    crab = crab_robot(geometry=False)
    before = crab.standing_configuration()
    assert np.array_equal(standing_angles(crab), np.tile(CRAB_STANDING_ANGLES, 6))
    assert np.array_equal(stand_robot(crab).standing_configuration(), before)


def test_standing_overrides_are_checked(hexa):
    with pytest.raises(JointSelectionError, match="unknown joint 'leg1_knee'.*leg1_coxa_yaw"):
        standing_angles(hexa, {"leg1_knee": 0.1})
    with pytest.raises(ShapeError, match="leg1_femur_pitch"):
        standing_angles(hexa, {"leg1_femur_pitch": "up"})
    with pytest.raises(WorkspaceError, match="leg 'leg1'.*singular"):
        standing_angles(hexa, {"leg1_femur_pitch": 0.0, "leg1_tibia_pitch": 0.0})
    moved = standing_angles(hexa, {"leg2_coxa_yaw": 0.1})
    assert moved[hexa.joint_names.index("leg2_coxa_yaw")] == 0.1


def test_scenario_standing_and_robot_by_name(tmp_path):
    with pytest.raises(ScenarioError, match="standing.L1_femur_pitch"):
        parse_robot_scenario({"standing": {"L1_femur_pitch": "x"}}, "s.toml")
    with pytest.raises(ScenarioError, match="standing must be a table"):
        parse_robot_scenario({"standing": 0.3}, "s.toml")
    bad = parse_robot_scenario({"standing": {"L1_femur": 0.3}}, "s.toml")
    with pytest.raises(ScenarioError, match="unknown joint 'L1_femur'"):
        scenario_robot(bad)
    crab = scenario_robot(parse_robot_scenario({"standing": {"L1_femur_pitch": 0.3}}))
    assert crab.standing_angles[crab.joint_names.index("L1_femur_pitch")] == 0.3
    solo = scenario_robot(parse_robot_scenario({"robot": "solo12"}))
    assert stands(solo, solo.standing_angles).ok
    with pytest.raises(URDFError, match="no robot 'solo13'.*solo12"):
        robot_by_name("solo13")


def test_every_walking_robot_gets_the_walking_gains():
    for name in robot_scenario_names():
        scenario = load_robot_scenario(name)
        assert robot_gains(scenario, "nonsingular") == ROBOT_GAINS["nonsingular"]
    for robot in ("solo12", "hyq", str(Path(__file__).parent / "data" / "hexa.urdf")):
        other = parse_robot_scenario({"robot": robot})
        assert all(robot_gains(other, law) == ROBOT_GAINS[law] for law in ROBOT_GAINS)
    # a law the table does not name keeps its own defaults, and a copy is handed out
    assert robot_gains(parse_robot_scenario({}), "linear") == {}
    robot_gains(parse_robot_scenario({}), "nonsingular")["kappa"] = -1.0
    assert ROBOT_GAINS["nonsingular"]["kappa"] == 100.0


def test_info_prints_a_floating_base_robot_and_json(capsys):
    assert cli.main(["info", str(HEXA), "--no-geometry"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("robot 'hexa'") and "leg6" in out and "standing dry on all 6" in out
    assert cli.main(["info", "crab-robot", "--json", "--no-geometry"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["robot"]["robot"] == "crab_robot"
    assert data["standing"]["angles"]["L1_femur_pitch"] == pytest.approx(0.25)
    assert sum(f[2] for f in data["standing"]["foot_forces"].values()) == pytest.approx(
        data["weight"]["dry_weight"])
    # A name alone stays the leg it was (solo12's FL); --whole asks for the robot.
    assert cli.main(["info", "solo12", "--no-geometry"]) == 0
    assert capsys.readouterr().out.startswith("leg ")
    assert cli.main(["info", "solo12", "--whole", "--no-geometry"]) == 0
    assert capsys.readouterr().out.startswith("robot 'solo12'")


@pytest.mark.parametrize("argv, words", [
    (["info", "crab-robot", "--standing", "L1_femur_pitch"], ["--standing", "JOINT=ANGLE"]),
    (["info", "crab-robot", "--standing", "L1_femur_pitch=x"], ["L1_femur_pitch", "number"]),
    (["info", "crab-robot", "--standing", "L9=0.1"], ["unknown joint 'L9'"]),
    (["info", "paper", "--standing", "a=0.1"], ["--standing applies to a whole robot"]),
    (["walk", "--robot", "crab-robot", "--standing", "L1_femur_pitch=inf"], ["finite"]),
])
def test_bad_standing_options_are_one_line(capsys, argv, words):
    assert cli.main([*argv, "--no-geometry"] if argv[0] == "info" else argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uwrctl: error:") and "\n" not in err
    for word in words:
        assert word in err


def test_errors_are_uwrctl_errors():
    assert issubclass(WorkspaceError, UwrctlError) and issubclass(URDFError, UwrctlError)
