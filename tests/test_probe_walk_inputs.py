"""Contradictions and raw exceptions of the issue-32 probe of the walking robot: each named.

The robot scenario's contradictions (legs inside each other, faults on the wrong leg,
targets out of range, a current without water, terrains smaller than the walk or too
coarse for their features, unbounded heights, a foot on the body) and the Python API's
bare ValueError / TypeError / AttributeError / Boost ArgumentError, NaN and silent
nonsense (a robot with no foot down, a run longer than its plan). One table per class.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwrctl_pin.control import NonsingularPPTSMC
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import FlatTerrain
from uwrctl_pin.exceptions import UwrctlError
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot.bundled import bundled_robot_urdf, crab_robot
from uwrctl_pin.robot.robot import load_robot
from uwrctl_pin.walking.robot_gait import RobotGait
from uwrctl_pin.walking.robot_loop import leg_fault, simulate_robot
from uwrctl_pin.walking.robot_plan import BodyCommand, plan_walk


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
    "longer than the plan": (lambda r, w: _sim(r, w, duration=50.0), "50 s .* 1.2 s"),
}


@pytest.mark.parametrize("case", list(API_CASES))
def test_a_wrong_argument_of_the_robot_api_is_a_named_error(robot, walk, case):
    call, match = API_CASES[case]
    with pytest.raises(UwrctlError, match=match) as info:
        call(robot, walk)
    assert isinstance(info.value, ValueError)  # bad input: also a ValueError
    assert "\n" not in str(info.value)
