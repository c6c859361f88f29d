"""Issue 35, item 1: sensors, estimator and drives in the closed loop, on both engines."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control.estimators import KalmanVelocity, LevantDifferentiator, PassThrough
from uwrctl_pin.control.sensors import SensorModel
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.scenario.spec import load_scenario
from uwrctl_pin.scenario.world import build_plant
from uwrctl_pin.sim.actuators import ActuatorModel

REALISTIC = {"sensors": SensorModel(encoder_bits=16, velocity_noise=0.01, delay_ticks=1,
                                    seed=3),
             "actuators": ActuatorModel(bandwidth_hz=50.0)}


def run(name="paper-4.3", law="nonsingular", duration=0.6, engine="auto", **hardware):
    sc = load_scenario(name)
    settings = dataclasses.replace(sc.settings, duration=duration)
    plant = build_plant(sc.world, sc.build_leg(), settings)
    return u.simulate(sc.make_controller(law), sc.reference, sc.q0, sc.v0, settings=settings,
                      faults=sc.faults, disturbance=sc.disturbance, plant=plant,
                      engine=engine, **hardware)


def test_ideal_hardware_is_the_plain_run():
    """Exact sensors, the measurement itself, drives that neither lag nor clip: the same run."""
    plain = run(engine="python")
    ideal = run(engine="python", sensors=SensorModel(), estimator=PassThrough(),
                actuators=ActuatorModel(saturate=False))
    np.testing.assert_array_equal(plain.tau, ideal.tau)
    np.testing.assert_array_equal(plain.q, ideal.q)
    assert "hardware" not in plain.info and "hardware" in ideal.info
    assert "tau_delivered" not in plain.extras
    np.testing.assert_array_equal(ideal.extras["tau_delivered"], ideal.tau)


@pytest.mark.parametrize("name, law, estimator", [
    ("paper-4.3", "nonsingular", KalmanVelocity()),
    ("paper-4.3", "integral", KalmanVelocity(model="none")),
    ("paper-4.3-water", "nonsingular", LevantDifferentiator(lipschitz=2e3)),
    ("paper-4.3-water", "integral", PassThrough())])
def test_both_engines_run_the_same_hardware(name, law, estimator):
    results = {}
    for engine in ("python", "compiled"):
        results[engine] = run(name, law, engine=engine, estimator=estimator, **REALISTIC)
    python, compiled = results["python"], results["compiled"]
    assert python.info["engine"] == "python" and compiled.info["engine"] == "compiled"
    for signal in ("q", "v", "e", "tau", "tau_applied"):
        a, b = getattr(python, signal), getattr(compiled, signal)
        assert np.max(np.abs(a - b)) <= 1e-7 * max(1.0, np.max(np.abs(a))), signal
    np.testing.assert_allclose(python.extras["tau_delivered"],
                               compiled.extras["tau_delivered"], rtol=0, atol=1e-6)
    assert python.info["hardware"] == compiled.info["hardware"]


def test_delay_and_lag_in_the_loop():
    """Delivered torque = the lag's recursion on the command of one tick before."""
    drives = ActuatorModel(bandwidth_hz=50.0, saturate=False)
    result = run(sensors=SensorModel(delay_ticks=1), actuators=drives)
    tau, delivered = result.tau, result.extras["tau_delivered"]
    alpha = drives.alpha(result.dt)
    expected = np.zeros_like(tau)
    state = np.zeros(tau.shape[1])
    for k in range(tau.shape[0]):
        command = tau[k - 1] if k else np.zeros(tau.shape[1])
        state = command + (state - command) * alpha
        expected[k] = state
    np.testing.assert_allclose(delivered, expected, rtol=0, atol=1e-12)
    # the faults act on the delivered torque: tau_applied is it before the fault at 10 s
    np.testing.assert_allclose(result.tau_applied, delivered, atol=1e-12)


def test_noise_is_seeded():
    a = run(sensors=SensorModel(velocity_noise=0.01, seed=1))
    b = run(sensors=SensorModel(velocity_noise=0.01, seed=1))
    c = run(sensors=SensorModel(velocity_noise=0.01, seed=2))
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, c.tau)


def test_the_envelope_is_judged_on_the_true_state():
    """The log's q and e are the plant's; the controller saw the quantised, noisy ones."""
    result = run(sensors=SensorModel(encoder_bits=8, velocity_noise=0.05))
    step = 2 * np.pi / 256
    off_grid = np.abs(result.q / step - np.round(result.q / step))
    assert np.max(off_grid) > 0.1  # not the encoder's counts
    np.testing.assert_allclose(result.e, result.q - result.q_d)


def test_saturating_drives_count_their_ticks():
    drives = ActuatorModel(saturate=True)
    result = run("paper-4.3", "integral", actuators=drives)  # 591 N m at the start > 500
    assert result.metrics["saturated_ticks"] > 0
    assert np.max(np.abs(result.extras["tau_delivered"])) <= 500.0
    assert any(e.kind == "saturation" for e in result.events)
    assert result.metrics["delivered_limit_ratio"][0] == pytest.approx(1.0)
    assert result.metrics["tau_limit_ratio"][0] > 1.0


def test_actuator_metrics_in_every_run():
    plain = run()
    ratio = plain.metrics["tau_limit_ratio"]
    assert len(ratio) == 2
    assert ratio[0] == pytest.approx(np.max(np.abs(plain.tau[:, 0])) / 500.0)
    hw = run(**REALISTIC)
    for key in ("delivered_chattering_worst_1s", "delivered_max_torque_rate",
                "delivered_limit_ratio"):
        assert key in hw.metrics and key not in plain.metrics


@pytest.mark.parametrize("kwargs, name", [
    ({"sensors": {"encoder_bits": 16}}, "sensors"),
    ({"estimator": "kalman"}, "estimator"),
    ({"actuators": 50.0}, "actuators")])
def test_wrong_types_are_named(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        run(**kwargs)


def test_mujoco_plant_runs_the_same_hardware():
    pytest.importorskip("mujoco")
    from uwrctl_pin.plants.mujoco import MujocoPlant

    sc = load_scenario("paper-4.3")
    settings = dataclasses.replace(sc.settings, duration=0.4)
    result = u.simulate(sc.make_controller("nonsingular"), sc.reference, sc.q0, sc.v0,
                        settings=settings, plant=MujocoPlant(sc.build_leg()),
                        estimator=KalmanVelocity(), **REALISTIC)
    assert result.info["engine"] == "python" and result.metrics["completed"]
    assert result.info["hardware"]["sensors"]["encoder_bits"] == 16
    assert np.max(np.abs(result.extras["tau_delivered"][0])) == 0.0  # the delay's first tick
