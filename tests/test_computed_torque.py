"""ComputedTorquePD: the closed form of its law and its exact error dynamics on its model."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uwrctl_pin.control import CONTROLLERS, ComputedTorquePD
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.legs.leg import paper_leg
from uwrctl_pin.scenario.spec import load_scenario, run_scenario
from uwrctl_pin.sim.disturbances import NoDisturbance


def test_torque_is_the_computed_torque_law():
    leg = paper_leg()
    ctrl = ComputedTorquePD(leg, kp_per_joint=[50.0, 80.0], kd_per_joint=[12.0, 18.0])
    q, v = np.array([0.3, -0.4]), np.array([0.2, 0.5])
    q_d, v_d, a_d = np.array([0.35, -0.5]), np.array([0.1, 0.4]), np.array([1.0, -2.0])
    ctrl.reset(0.0, q, v, q_d, v_d)
    tau = ctrl.update(0.0, q, v, q_d, v_d, a_d, 1e-3)
    M, C = leg.mass_matrix(q), leg.coriolis_matrix(q, v)
    expected = M @ (a_d + np.array([12.0, 18.0]) * (v_d - v)
                    + np.array([50.0, 80.0]) * (q_d - q)) + C @ v + leg.gravity_torque(q)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    assert CONTROLLERS["ctpd"] is ComputedTorquePD


def test_error_decays_like_the_linear_closed_form_on_its_own_model():
    """Without faults or disturbance, e(t) = (e0 + (de0 + w e0) t) exp(-w t) for kd = 2 w,
    kp = w^2 (critical damping)."""
    scenario = dataclasses.replace(load_scenario("paper-4.3"), faults=(),
                                   disturbance=NoDisturbance())
    w = 8.0
    result = run_scenario(scenario, controller="ctpd", duration=1.0, dt=5e-4, kp=w * w,
                          kd=2 * w)
    t = result.t
    e0 = result.e[0]
    de0 = scenario.v0 - scenario.reference.evaluate(0.0)[1]
    expected = (e0 + np.outer(t, de0 + w * e0)) * np.exp(-w * t)[:, None]
    assert np.max(np.abs(result.e - expected)) < 2e-3 * np.max(np.abs(e0))


def test_bad_per_joint_gains_are_named():
    with pytest.raises(ParameterError, match="kp_per_joint"):
        ComputedTorquePD(paper_leg(), kp_per_joint=[1.0, -2.0])
