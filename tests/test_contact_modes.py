"""The contact's linearised modes and the walk plant's substeps derived from them.

contact_modes against the closed form of a free rigid body on one point at its centre of
mass; plant_substeps' rule (every mode inside RK4's stability interval, the oscillating
ones within its accuracy bound) on the bundled crab (one step, as every published crab
table was computed) and on go1 in air, whose one-step plant gave velocities that disagreed
with its positions (docs/body-layer.md).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.contact import ContactModel, contact_modes, contact_sized_for_load
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.limits import RK4_ACCURACY, RK4_STABILITY
from uwrctl_pin.scenario.robot_walk import (
    RobotWalkScenario,
    plant_substeps,
    run_robot_walk,
    scenario_robot,
)


def _block(mass: float) -> tuple[pin.Model, int]:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(joint, pin.Inertia(mass, np.zeros(3), np.diag([0.3, 0.4, 0.5])),
                            pin.SE3.Identity())
    frame = model.addFrame(pin.Frame("foot", joint, 0, pin.SE3.Identity(),
                                     pin.FrameType.OP_FRAME))
    return model, frame


def test_a_free_body_on_one_point_has_the_closed_form_roots():
    m, load = 3.0, 40.0
    model, frame = _block(m)
    contact = ContactModel(stiffness=2e5, damping=0.8, exponent=1.5, mu=0.5,
                           tangential_stiffness=1.2e4, tangential_damping=90.0)
    modes = contact_modes(model, [frame], contact, [load])
    delta = (load / contact.stiffness) ** (1 / 1.5)
    kn = 1.5 * contact.stiffness * delta ** 0.5
    cn = load * contact.damping
    expected = list(np.roots([m, cn, kn])) + 2 * list(np.roots([m, 90.0, 1.2e4]))
    moving = sorted(modes[np.abs(modes) > 1e-6], key=lambda s: (s.real, s.imag))
    assert len(moving) == 6  # three translations, two roots each; rotation is free
    assert np.allclose(moving, sorted(expected, key=lambda s: (s.real, s.imag)), rtol=1e-9)


def test_an_unloaded_point_adds_no_mode_and_bad_loads_are_named():
    model, frame = _block(2.0)
    contact = ContactModel(stiffness=2e5, damping=0.8, exponent=1.5, mu=0.5,
                           tangential_stiffness=1e4, tangential_damping=50.0)
    assert np.allclose(contact_modes(model, [frame], contact, [0.0]), 0.0)
    with pytest.raises(ParameterError, match="load"):
        contact_modes(model, [frame], contact, [-1.0])
    with pytest.raises(ParameterError, match="load"):
        contact_modes(model, [frame], contact, [1.0, 2.0])


def _substeps(name: str, density: float) -> int:
    robot = scenario_robot(RobotWalkScenario(name="x", robot=name, duration=1.0))
    contact = contact_sized_for_load(robot.total_mass * 9.81 / len(robot.legs),
                                     damping_ratio=RobotWalkScenario.damping_ratio)
    return plant_substeps(robot, contact, 1e-3, density=density)


def test_the_rule_keeps_the_crab_in_one_step_and_gives_go1_in_air_two():
    assert _substeps("crab-robot", 1025.0) == 1
    assert _substeps("go1", 0.0) == 2
    # a finer tick needs fewer steps, never more (the rule is on h = dt / n)
    robot = scenario_robot(RobotWalkScenario(name="x", robot="go1", duration=1.0))
    contact = contact_sized_for_load(robot.total_mass * 9.81 / 4, damping_ratio=0.5)
    assert plant_substeps(robot, contact, 0.5e-3) == 1
    assert RK4_ACCURACY < RK4_STABILITY


def test_a_walk_takes_the_derived_substeps():
    # (a given count wins: test_stiction's refusal of substeps = 1 at dt = 8 ms)
    short = RobotWalkScenario(name="go1-air", robot="go1", gait="wave", speed=0.05,
                              duration=0.05, density=0.0, direction_deg=0.0)
    derived = run_robot_walk(short, clearance_every=0)
    assert derived.scenario.substeps == 2
    assert derived.run.info["plant"]["substeps"] == 2  # the plant that ran
