"""Contradictions and raw exceptions of the issue-32 probe of the walking robot: each named.

The robot scenario's contradictions (legs inside each other, faults on the wrong leg,
targets out of range, a current without water, terrains smaller than the walk or too
coarse for their features, unbounded heights, a foot on the body) and the Python API's
bare ValueError / TypeError / AttributeError / Boost ArgumentError, NaN and silent
nonsense (a robot with no foot down, a run longer than its plan). One table per class.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from uwrctl_pin.control import NonsingularPPTSMC
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import FlatTerrain
from uwrctl_pin.effects.terrain_spec import parse_terrain
from uwrctl_pin.exceptions import (
    LegOverlapError,
    MissingFootError,
    ParameterError,
    ScenarioError,
    TerrainSpecError,
    UwrctlError,
)
from uwrctl_pin.locomotion.clearance import LegClearance
from uwrctl_pin.locomotion.gait import RobotGait
from uwrctl_pin.locomotion.hold import standing_on_terrain
from uwrctl_pin.locomotion.loop import LockedJoint, leg_fault, simulate_robot
from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot.bundled import bundled_robot_urdf, crab_robot
from uwrctl_pin.robot.robot import load_robot
from uwrctl_pin.scenario.robot_walk import parse_robot_scenario, run_robot_walk


@pytest.fixture(scope="module")
def robot():
    return crab_robot()


@pytest.fixture(scope="module")
def walk(robot):
    """A 1.2 s plan on flat ground, its plant and one controller per leg (nothing run)."""
    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(robot, terrain=terrain)
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 1.2, grid=0.05)
    controllers = {n: NonsingularPPTSMC(robot.leg(n),
                                        performance=ExponentialPerformance(0.3, 1.0, 0.03))
                   for n in robot.legs}
    return plan, plant, controllers


def _sim(robot_, walk, **changes):
    plan, plant, controllers = walk
    args = {"robot": robot_, "plan": plan, "controllers": controllers, "plant": plant,
            "duration": 0.1} | changes
    return simulate_robot(args.pop("robot"), args.pop("plan"), args.pop("controllers"),
                          args.pop("plant"), args.pop("duration"), **args)


# ------------------------------------------------------------------ item 8: the Python API
API_CASES = {
    "gravity text": (lambda r, w: crab_robot(gravity="down"), "gravity"),
    "angle text in a mapping": (lambda r, w: r.standing_configuration({"L1_femur_pitch": "a"}),
                                "L1_femur_pitch"),
    "angles text": (lambda r, w: r.configuration(["a"] * 18), "angles"),
    "fault bias text": (lambda r, w: leg_fault(r, "R2", 1.0, bias="x"), "bias"),
    "fault bias None": (lambda r, w: leg_fault(r, "R2", 1.0, bias=None), "bias"),
    "fault leg a list": (lambda r, w: leg_fault(r, ["R2"], 1.0), "no leg"),
    "package_dirs a number": (lambda r, w: load_robot(bundled_robot_urdf("crab_robot"),
                                                      package_dirs=123), "package_dirs"),
    "leg a list": (lambda r, w: r.leg(["L1"]), "L1, L2"),
    "base text": (lambda r, w: r.configuration(np.zeros(18), base="x"), "base"),
    "ground NaN": (lambda r, w: r.standing_configuration(ground=math.nan), "ground"),
    "no foot down": (lambda r, w: r.stance_torques(r.standing_configuration(), stance=[]),
                     "no leg"),
    "stance a leg name": (lambda r, w: r.stance_torques(r.standing_configuration(),
                                                        stance="L1"), "list of leg names"),
    "controllers text": (lambda r, w: _sim(r, w, controllers="nonsingular"), "controllers"),
    "controllers None": (lambda r, w: _sim(r, w, controllers=None), "controllers"),
    "controllers a list": (lambda r, w: _sim(r, w, controllers=[1, 2]), "controllers"),
    "a controller text": (lambda r, w: _sim(r, w, controllers={n: "x" for n in r.legs}),
                          "controller of leg"),
    "robot text": (lambda r, w: _sim(r, w, robot="crab"), "robot must"),
    "plan text": (lambda r, w: _sim(r, w, plan="plan"), "plan must"),
    "plant text": (lambda r, w: _sim(r, w, plant="plant"), "plant must"),
    "faults of leg names": (lambda r, w: _sim(r, w, faults=["R2"]), r"faults\[0\]"),
    "faults text": (lambda r, w: _sim(r, w, faults="R2"), "faults must"),
    "locks of joint names": (lambda r, w: _sim(r, w, locks=["L1_femur_pitch"]),
                             r"locks\[0\]"),
    "feedforward maybe": (lambda r, w: _sim(r, w, feedforward="maybe"), "none, planned"),
    "landing text": (lambda r, w: _sim(r, w, landing="x"), "landing"),
    "fault on a robot text": (lambda r, w: leg_fault("crab", "R2", 1.0), "robot must"),
    "brake limit text": (lambda r, w: LockedJoint("L1_femur_pitch", 1.0, torque_limit="x"),
                         "torque_limit"),
    "lock of a list": (lambda r, w: LockedJoint(["L1_femur_pitch"], 1.0), "string"),
    "longer than the plan": (lambda r, w: _sim(r, w, duration=50.0), "50 s .* 1.2 s"),
}


@pytest.mark.parametrize("case", list(API_CASES))
def test_a_wrong_argument_of_the_robot_api_is_a_named_error(robot, walk, case):
    call, match = API_CASES[case]
    with pytest.raises(UwrctlError, match=match) as info:
        call(robot, walk)
    assert isinstance(info.value, ValueError)  # bad input: also a ValueError
    assert "\n" not in str(info.value)


# ------------------------------------------------------------------ item 5: the terrain
TERRAIN_CASES = {
    # The resolution against the feature it must carry, for every gridded kind.
    "steps:rise=0.05,run=0.3,resolution=10": "half the step run",
    "steps:rise=0.05,run=0.3,resolution=0.16": "half the step run",
    "rough:rms=0.03,length=0.3,resolution=10": "half the correlation length",
    # Heights bounded (limits.MAX_TERRAIN_HEIGHT), before any arithmetic overflows.
    "flat:height=1e308": "MAX_TERRAIN_HEIGHT",
    "flat:height=-2e4": "MAX_TERRAIN_HEIGHT",
    "slope:angle=5,height=1e308": "MAX_TERRAIN_HEIGHT",
    "slope:angle=89.9999,extent=10": "MAX_TERRAIN_HEIGHT",  # tan(angle) x 5 m
    "steps:rise=1e308,run=0.3": "MAX_TERRAIN_HEIGHT",
    "steps:rise=100,run=0.3,count=1000": "rise x count",
    "rough:rms=1e308,length=0.3": "MAX_TERRAIN_HEIGHT",
    "rough:rms=0.03,length=0.3,height=1e5": "MAX_TERRAIN_HEIGHT",
}


@pytest.mark.parametrize("spec", list(TERRAIN_CASES))
def test_a_terrain_its_grid_cannot_carry_or_beyond_the_height_range_is_refused(spec):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow on the way to the refusal
        with pytest.raises(TerrainSpecError, match=TERRAIN_CASES[spec]) as info:
            parse_terrain(spec)
    assert spec in str(info.value)


@pytest.mark.parametrize("spec, covered", [("flat:extent=0.01", False),
                                           ("flat:extent=3", False),  # the walk leaves it
                                           ("flat:extent=1.2x8", True)])
def test_a_terrain_smaller_than_the_robot_and_its_walk_is_refused(robot, spec, covered):
    def plan():
        return plan_walk(robot, RobotGait(), BodyCommand(speed=0.5), parse_terrain(spec), 3.0,
                         grid=0.1)
    if covered:
        assert plan().duration == 3.0
        return
    with pytest.raises(ParameterError, match=r"does not cover the footholds.*y in \[") as info:
        plan()
    assert "extent of at least" in str(info.value)


# ------------------------------------------------------------------ item 5: the scenario
SCENARIO_CASES = {
    "ratio below zero": ({"targets": {"distance_ratio": -5}}, r"distance_ratio .*\(0, 1\]"),
    "ratio zero": ({"targets": {"distance_ratio": 0}}, "distance_ratio"),
    "ratio above one": ({"targets": {"distance_ratio": 1.5}}, "distance_ratio"),
    "ratio a boolean": ({"targets": {"distance_ratio": True}}, "distance_ratio"),
    "tilt negative": ({"targets": {"max_tilt_deg": -1}}, r"max_tilt_deg .*\(0, 90\]"),
    "tilt beyond 90": ({"targets": {"max_tilt_deg": 91}}, "max_tilt_deg"),
    "height error zero": ({"targets": {"height_error": 0}}, "height_error"),
    "slip negative": ({"targets": {"max_slip": -0.1}}, "max_slip"),
    "envelopes 0": ({"targets": {"envelopes": 0}}, "envelopes must be true or false"),
    "clearance text": ({"targets": {"clearance": "yes"}}, "clearance must be true or false"),
    "a current in no water": ({"density": 0.0, "current": [0.3, 0.0, 0.0]},
                              r"current .* needs water.*density = 0"),
    "a lock with a loss of effectiveness": (
        {"faults": [{"leg": "L1", "onset": 1.0, "lock": "L1_femur_pitch",
                     "effectiveness": 0.5}]}, "takes only leg, onset and lock"),
    "two faults on one leg": (
        {"faults": [{"leg": "L1", "onset": 1.0, "effectiveness": 0.5},
                    {"leg": "L1", "onset": 1.5, "bias": 1.0}]},
        r"faults\[0\] and faults\[1\] .* leg 'L1'"),
    "one joint locked twice": (
        {"faults": [{"leg": "L1", "onset": 1.0, "lock": "L1_femur_pitch"},
                    {"leg": "L1", "onset": 1.5, "lock": "L1_femur_pitch"}]},
        r"faults\[0\] and faults\[1\] both lock joint 'L1_femur_pitch'"),
}


@pytest.mark.parametrize("case", list(SCENARIO_CASES))
def test_a_scenario_that_contradicts_itself_is_refused_at_parse(case):
    data, match = SCENARIO_CASES[case]
    with pytest.raises(ScenarioError, match=match) as info:
        parse_robot_scenario({"duration": 2.0} | data, "x.toml")
    assert str(info.value).startswith("x.toml: ")


@pytest.mark.parametrize("fault, match", [
    ({"leg": "R2", "onset": 1.0, "lock": "L1_femur_pitch"},
     "'L1_femur_pitch' is not a joint of leg 'R2'; its joints: R2_coxa_yaw"),
    ({"leg": "Z9", "onset": 1.0, "lock": "L1_femur_pitch"}, "'Z9' is no leg .* L1, L2, L3"),
    ({"leg": "Z9", "onset": 1.0, "effectiveness": 0.5}, "'Z9' is no leg"),
])
def test_a_fault_on_no_leg_or_a_lock_off_its_leg_is_refused_before_the_walk(fault, match):
    scenario = parse_robot_scenario({"duration": 2.0, "faults": [fault]}, "x.toml")
    with pytest.raises(ScenarioError, match=match):
        run_robot_walk(scenario)  # refused before the plan: no work done


# ------------------------------------------------------------------ item 5: the robot's legs
@pytest.mark.parametrize("spacing, overlap", [(1e-6, True), (0.3, True), (0.7, False)])
def test_legs_inside_each_other_at_standing_are_refused_not_dropped(spacing, overlap):
    robot = crab_robot(hip_spacing=spacing)
    if not overlap:
        clearance = LegClearance(robot)
        assert clearance.excluded == ()  # nothing hidden from the clearance
        return
    with pytest.raises(LegOverlapError, match=r"inside each other .* deepest") as info:
        LegClearance(robot)
    assert all(depth < 0 for _, depth in info.value.pairs)
    # ... and a walk of that robot is refused before any work.
    scenario = parse_robot_scenario({"duration": 2.0, "hip_spacing": spacing}, "x.toml")
    with pytest.raises(LegOverlapError):
        run_robot_walk(scenario, clearance_every=0)


def test_a_foot_frame_fixed_to_the_body_is_a_missing_foot_not_a_missing_leg():
    path = bundled_robot_urdf("crab_robot")
    text = path.read_text()
    start = text.index('<joint name="R3_foot_fixed"')
    body = text[:start] + text[start:].replace('<parent link="R3_tibia"/>',
                                               '<parent link="carapace"/>', 1)
    with pytest.raises(MissingFootError, match="R3_foot .* fixed to the body"):
        load_robot(body, package_dirs=[str(path.parent)])


def test_a_robot_standing_off_its_terrain_is_refused(robot):
    with pytest.raises(ParameterError, match="does not cover the feet of robot 'crab_robot'"):
        standing_on_terrain(robot, parse_terrain("flat:extent=0.01"))
