"""Every controller on any leg: generated chains p = 1..24 and example-robot-data legs.

Each controller must give finite torques; both PPTSMC must keep the bound of the generic
scenario (:func:`uwrctl_pin.scenario.spec.generic_scenario`).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from uwrctl_pin import bundled_leg, example_robot_leg
from uwrctl_pin.legs import serial_leg
from uwrctl_pin.scenario.spec import generic_scenario, run_scenario

CONTROLLERS = ("nonsingular", "integral", "asmc", "aftsmc")
PPTSMC = ("nonsingular", "integral")
ROBOTS = ("solo12", "hyq", "anymal", "ur5", "panda", "double_pendulum_continuous")


@functools.cache
def _chain(p: int):
    return serial_leg(p)


@functools.cache
def _robot(name: str):
    if name == "uwr_leg_3link":
        return bundled_leg(name)
    return example_robot_leg(name, geometry=False)


def _check(leg, duration: float) -> None:
    scenario = generic_scenario(leg, duration=duration)
    for name in CONTROLLERS:
        result = run_scenario(scenario, controller=name)
        assert np.isfinite(result.tau).all(), f"{leg.name} / {name}: non-finite torque"
        assert np.isfinite(result.q).all(), f"{leg.name} / {name}: non-finite state"
        if name in PPTSMC:
            m = result.metrics
            assert m["completed"], (leg.name, name, [e.to_dict() for e in result.events])
            assert not m["bound_violated"], (leg.name, name, m["min_margin"])


@pytest.mark.parametrize("p", range(1, 25))
def test_generated_chain(p):
    """A p-link generated chain, 1 s: finite torques, both PPTSMC keep the bound."""
    leg = _chain(p)
    assert leg.p == p
    _check(leg, duration=1.0)


@pytest.mark.parametrize("name", [*ROBOTS, "uwr_leg_3link"])
def test_example_robot_leg(name):
    """An example-robot-data leg (and the bundled 3-link leg), 2 s."""
    leg = _robot(name)
    expected = {"ur5": 6, "panda": 7, "double_pendulum_continuous": 2}.get(name, 3)
    assert leg.p == expected
    _check(leg, duration=2.0)
