"""Sensors, estimator, drives and the body's IMU on the walking robot (docs/hardware-robot.md).

The compiled robot engine runs the Python loop's ticks with the same hardware kernels
(:mod:`uwrctl_pin.sim.hardware`): bit for bit where the controllers' model terms are the
same (tests/test_robot_engine.py's ``same_terms``); a walk without the sections is the walk
of before (the ideal hardware, exact and without delay, gives the plain run bit for bit).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_robot_engine import assert_same_run, same_terms  # noqa: F401

from uwrctl_pin.exceptions import ParameterError, ScenarioError
from uwrctl_pin.scenario.body import BodySpec
from uwrctl_pin.scenario.robot_walk import load_robot_scenario, parse_robot_scenario, run_robot_walk
from uwrctl_pin.sim.imu import BodyReading, ImuModel

REALISTIC = {"sensors": {"encoder_bits": 16, "velocity_noise": 0.01, "delay_ticks": 1},
             "estimator": {"kind": "kalman", "jerk": 0.5},
             "actuators": {"bandwidth_hz": 50.0}}
IMU = {"imu_gyro_noise": 0.005, "imu_gyro_bias": 0.002, "imu_orientation_noise": 0.005,
       "imu_velocity_noise": 0.01}


def _walk(name="crab-robot-walk", duration=0.35, **changes):
    return load_robot_scenario(name).replace(duration=duration, settle=0.1, **changes)


@pytest.mark.parametrize("law, body", [("nonsingular", None), ("integral", "qp")])
def test_both_engines_run_the_same_hardware(same_terms, law, body):  # noqa: F811
    changes = dict(REALISTIC, controller=law)
    if body is not None:  # the IMU and the joints' estimate read by the body layer
        changes.update(body=BodySpec(controller=body, every=7),
                       sensors=REALISTIC["sensors"] | IMU)
    scenario = _walk(**changes)
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0, engine="compiled")
    assert_same_run(python.run, compiled.run)
    np.testing.assert_array_equal(python.run.delivered_torque, compiled.run.delivered_torque)
    assert python.run.info["hardware"] == compiled.run.info["hardware"]
    # the hardware acts: the command is not the ideal walk's, what reaches the joint lags it
    ideal = run_robot_walk(_walk(controller=law, body=changes.get("body", BodySpec())),
                           clearance_every=0, engine="compiled")
    assert not np.array_equal(ideal.run.tau_command, compiled.run.tau_command)
    assert not np.array_equal(compiled.run.delivered_torque, compiled.run.control_torque)


def test_ideal_hardware_is_the_plain_walk():
    """Exact sensors, no delay, the measurement itself, no drives: the walk of before."""
    plain = run_robot_walk(_walk(), clearance_every=0)
    ideal = run_robot_walk(_walk(sensors={}, estimator={"kind": "none"}), clearance_every=0)
    assert "hardware" not in plain.run.info and "hardware" in ideal.run.info
    assert plain.run.delivered_torque is None
    for name in ("q", "v", "tau_command", "tau", "error", "foot_force", "control_torque"):
        np.testing.assert_array_equal(getattr(plain.run, name), getattr(ideal.run, name))
    np.testing.assert_array_equal(ideal.run.delivered_torque, ideal.run.control_torque)


def test_the_imu_reading():
    """The IMU turns the base by its orientation noise and adds the gyro's bias and noise;
    the joints come from the estimate; seeded."""
    imu = ImuModel(gyro_noise=0.01, gyro_bias=0.02, orientation_noise=0.01, seed=3)
    joints = np.array([[0.1, 0.2], [0.3, 0.4]])
    reading = BodyReading(imu, 10, joints)
    q = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 9.0, 9.0])
    v = np.zeros(8)
    qo, vo = reading.read(4, q, v)
    assert np.array_equal(qo[:3], q[:3]) and np.array_equal(qo[7:], joints[0])
    assert np.array_equal(vo[6:], joints[1]) and np.array_equal(vo[:3], np.zeros(3))
    assert abs(np.linalg.norm(qo[3:7]) - 1.0) < 1e-12 and 0 < np.linalg.norm(qo[3:6]) < 0.05
    np.testing.assert_array_equal(vo[3:6], reading.bias + reading.noise[4, 3:6])
    again = BodyReading(imu, 10, joints)
    np.testing.assert_array_equal(again.read(4, q, v)[1], vo)
    with pytest.raises(ParameterError, match="gyro_noise"):
        ImuModel(gyro_noise=-1.0)


@pytest.mark.parametrize("table, match", [
    ({"sensors": {"encoder_bit": 16}}, "unknown key 'sensors.encoder_bit'"),
    ({"sensors": {"imu_gyro_nois": 0.1}, "body": {"controller": "qp"}},
     "unknown key 'sensors.imu_gyro_nois'"),
    ({"sensors": {"imu_gyro_noise": 0.1}, "body": {"controller": "none"}},
     "read by the body layer"),
    ({"sensors": {"imu_gyro_noise": -0.1}, "body": {"controller": "qp"}}, "gyro_noise"),
    ({"sensors": {"velocity_noise": -1.0}}, "velocity_noise"),
    ({"estimator": {"kind": "kalman", "lipschitz": 3.0}}, "applies to kind"),
    ({"estimator": {"kind": "magic"}}, "estimator.kind"),
    ({"actuators": {"bandwidth": 50.0}}, "unknown key 'actuators.bandwidth'"),
    ({"actuators": 50.0}, "must be a table"),
    ({"power_layer": -0.1}, "power_layer"),
])
def test_bad_tables_are_named(table, match):
    with pytest.raises(ScenarioError, match=match):
        parse_robot_scenario({"name": "bad", **table}, "bad.toml")


def test_an_imu_on_a_walk_whose_derived_body_layer_is_none_is_refused():
    # no [body]: the crab's tripod does not sway, so its derived layer is none, and an IMU
    # nobody reads is refused once that is known (before the run)
    from uwrctl_pin.scenario.robot_walk import run_robot_walk

    scenario = parse_robot_scenario({"name": "imu", "duration": 0.05,
                                     "sensors": {"imu_gyro_noise": 0.1}}, "imu.toml")
    with pytest.raises(ScenarioError, match="read by the body layer"):
        run_robot_walk(scenario, clearance_every=0)


def test_walk_takes_the_hardware_options(cli):
    status, out, err = cli("walk", "crab-robot-walk", "--duration", "0.4", "--no-replay",
                           "--encoder-bits", "16", "--velocity-noise", "0.01",
                           "--delay-ticks", "1", "--bandwidth", "50", "--estimator", "kalman",
                           "--jerk", "1000", "--power-layer", "1", "--zeta-epsilon", "0.1",
                           "--body", "qp", "--imu-gyro-noise", "0.005", "--out", "w")
    assert "delivered by the drives: worst 1 s window" in out, out + err
    import json
    from pathlib import Path

    metrics = json.loads(Path("w/metrics.json").read_text())
    assert metrics["hardware"]["sensors"]["encoder_bits"] == 16
    assert metrics["hardware"]["estimator"]["jerk"] == 1000.0
    assert metrics["imu"]["gyro_noise"] == 0.005
    status, out, err = cli("walk", "crab-robot-walk", "--duration", "0.4", "--no-replay",
                           "--imu-gyro-noise", "0.005", "--out", "w2")
    assert status == 2 and "read by the body layer" in err


def test_the_bundled_hardware_walk_parses():
    scenario = load_robot_scenario("crab-robot-rough-hardware")
    assert scenario.sensors["encoder_bits"] == 16 and scenario.actuators["bandwidth_hz"] == 50
    assert scenario.estimator["kind"] == "kalman" and scenario.power_layer > 0


@pytest.mark.slow
@pytest.mark.parametrize("law", ["nonsingular", "integral"])
def test_issue_35_robot_target(law):
    """Issue 35, item 5: crab-robot-rough-hardware (16-bit encoders, 0.01 rad/s velocity
    noise, one tick of delay, 50 Hz drives), 30 s: every envelope kept, the walk's other
    targets met, the worst 1 s window of the command at most 500 N m/s on every leg
    (docs/hardware/robot.md: 466 / 439 on seed 0)."""
    outcome = run_robot_walk(load_robot_scenario("crab-robot-rough-hardware").replace(
        controller=law), clearance_every=0)
    assert outcome.run.kept and outcome.success, outcome.reasons
    legs = outcome.metrics["actuators"]["legs"]
    assert max(v["worst_window"] for v in legs.values()) <= 500.0
