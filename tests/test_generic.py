"""The generic scenario built for an arbitrary leg (docs/legs.md)."""

import numpy as np
import pytest

import uwrctl_pin as u

LEGS = {
    "paper": u.paper_leg,
    "3link": lambda: u.bundled_leg("uwr_leg_3link"),
    "panda": lambda: u.example_robot_leg("panda", geometry=False),
    "dp_continuous": lambda: u.example_robot_leg("double_pendulum_continuous", geometry=False),
    "chain7": lambda: u.legs.serial_leg(7),
}


@pytest.mark.parametrize("name", list(LEGS))
def test_generic_scenario_is_admissible(name):
    leg = LEGS[name]()
    scenario = u.scenario.generic_scenario(leg, duration=4.0)
    times = np.linspace(0, 4.0, 401)
    q_d = np.array([scenario.reference.evaluate(t)[0] for t in times])
    # The reference stays inside the joint limits.
    assert np.all(q_d >= leg.lower - 1e-12) and np.all(q_d <= leg.upper + 1e-12)
    # Assumption 5 with margin: a(0) is bound_margin (3) x the initial error.
    e0 = np.abs(scenario.q0 - scenario.reference.evaluate(0.0)[0])
    a0, _ = scenario.performance.evaluate(0.0, leg.p)
    assert np.all(e0 < a0) and np.all(a0 >= 2.9 * e0.max())
    assert np.all(scenario.q0 >= leg.lower) and np.all(scenario.q0 <= leg.upper)
    # The mid-run fault: rho 0.6 and per-joint bias = 20 % of that joint's gravity torque,
    # both scaled by the documented factor where the leg would feel them as more than
    # MAX_FAULT_ACCELERATION (docs/legs.md).
    (fault,) = scenario.faults
    generic = u.scenario.generic
    gravity = np.abs(leg.gravity_torque(generic.posture_of(leg)))
    scale = generic.fault_scale(generic.fault_acceleration(
        leg, scenario.reference, 4.0, 0.6, 0.2 * gravity))
    assert 0 < scale <= 1 and (scale == 1.0) == ("the fault is" not in scenario.description)
    assert fault.onset == 2.0
    assert fault.effectiveness == pytest.approx(1.0 - 0.4 * scale, rel=1e-15)
    np.testing.assert_allclose(fault.bias, scale * 0.2 * gravity, rtol=1e-15)
    if name == "paper":
        assert scale == 1.0 and fault.effectiveness == 0.6
    assert scenario.disturbance.fraction == 0.05


def test_generic_overrides_and_validation():
    leg = u.paper_leg()
    scenario = u.scenario.generic_scenario(leg, duration=6.0, fault_time=1.0, effectiveness=0.3,
                                  bias_fraction=0.5, controller="integral")
    assert scenario.faults[0].onset == 1.0 and scenario.faults[0].effectiveness == 0.3
    assert scenario.controller == "integral"
    with pytest.raises(u.ParameterError, match="bound_margin"):
        u.scenario.generic_scenario(leg, bound_margin=1.0)
    with pytest.raises(u.ParameterError, match="amplitude_fraction"):
        u.scenario.generic_scenario(leg, amplitude_fraction=0.0)


def test_generic_run_on_a_prismatic_and_continuous_leg(tmp_path):
    urdf = """<robot name="slider">
      <link name="base"/>
      <link name="cart"><inertial><mass value="2"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="pole"><inertial><origin xyz="0 0 0.5"/><mass value="0.5"/>
        <inertia ixx="0.04" iyy="0.04" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="slide" type="prismatic"><parent link="base"/><child link="cart"/>
        <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="100" velocity="2"/></joint>
      <joint name="hinge" type="continuous"><parent link="cart"/><child link="pole"/>
        <axis xyz="0 1 0"/></joint>
    </robot>"""
    leg = u.load_leg(urdf)
    assert leg.joint_types == ("prismatic", "continuous") and leg.model.nq == 3
    for controller in ("nonsingular", "integral"):
        result = u.run_scenario(u.scenario.generic_scenario(leg, duration=3.0),
                                controller=controller)
        assert result.metrics["completed"] and not result.metrics["bound_violated"]
