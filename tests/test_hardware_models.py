"""Issue 35, items 1-2: the sensor, actuator and estimator models against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwrctl_pin.control.estimators import (
    KalmanVelocity,
    LevantDifferentiator,
    PassThrough,
    constant_acceleration_model,
    lipschitz_bound,
    make_estimator,
    steady_state_kalman,
)
from uwrctl_pin.control.sensors import SensorModel, delay_push, encoder_step, quantize, sense
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.sim.actuators import ActuatorModel, actuate

DT = 1e-3


# ----------------------------------------------------------------------------- actuators
def drive(model: ActuatorModel, commands: np.ndarray, effort=(np.inf,)) -> np.ndarray:
    state = np.zeros(commands.shape[1])
    out = []
    for command in commands:
        actuate(command, state, model.alpha(DT), model.rate_step(DT), np.array(effort),
                model.saturate)
        out.append(state.copy())
    return np.array(out)


def test_lag_step_response_is_one_minus_exp():
    """tau_(k+1) = 1 - exp(-(k + 1) dt / T) for a unit step, T = 1 / (2 pi f)."""
    model = ActuatorModel(bandwidth_hz=50.0)
    response = drive(model, np.ones((200, 1)))[:, 0]
    t = DT * np.arange(1, 201)
    np.testing.assert_allclose(response, 1.0 - np.exp(-t / model.time_constant),
                               rtol=0, atol=1e-13)
    assert model.time_constant == pytest.approx(1 / (2 * math.pi * 50))


def test_rate_limit_ramps_at_the_limit():
    """A step of 10 N m under 2 000 N m/s: k R dt until it arrives, then the step."""
    model = ActuatorModel(rate_limit=2000.0)
    response = drive(model, np.full((10, 1), 10.0))[:, 0]
    np.testing.assert_allclose(response, np.minimum(2.0 * np.arange(1, 11), 10.0), atol=1e-12)


def test_lag_then_rate_limit_then_saturation():
    model = ActuatorModel(bandwidth_hz=50.0, rate_limit=1e4)
    response = drive(model, np.full((400, 1), 100.0), effort=(60.0,))[:, 0]
    steps = np.diff(np.concatenate(([0.0], response)))
    assert np.max(steps) <= 1e4 * DT + 1e-12  # the lag would move 27 N m in the first tick
    assert steps[0] == pytest.approx(10.0)
    assert np.max(response) == 60.0  # saturated at the effort
    state = np.zeros(1)
    assert actuate(np.array([100.0]), state, 0.0, 0.0, np.array([60.0]), True)
    assert state[0] == 60.0
    assert not actuate(np.array([-10.0]), state, 0.0, 0.0, np.array([60.0]), True)


def test_no_model_delivers_the_command():
    response = drive(ActuatorModel(saturate=False), np.array([[3.0], [-2.0], [5.0]]))
    np.testing.assert_array_equal(response[:, 0], [3.0, -2.0, 5.0])


def test_torque_rate_bound():
    effort = np.array([500.0, 100.0])
    assert ActuatorModel(rate_limit=300.0).torque_rate(effort).tolist() == [300.0, 300.0]
    np.testing.assert_allclose(ActuatorModel(bandwidth_hz=10.0).torque_rate(effort),
                               2 * math.pi * 10 * 2 * effort)
    assert ActuatorModel(bandwidth_hz=10.0, saturate=False).torque_rate(effort) is None
    assert ActuatorModel().torque_rate(effort) is None


@pytest.mark.parametrize("options, name", [
    ({"bandwidth_hz": 0.0}, "bandwidth_hz"), ({"bandwidth_hz": -5}, "bandwidth_hz"),
    ({"bandwidth_hz": float("nan")}, "bandwidth_hz"), ({"rate_limit": "fast"}, "rate_limit"),
    ({"rate_limit": float("inf")}, "rate_limit"), ({"saturate": 1}, "saturate")])
def test_bad_actuator_values_are_named(options, name):
    with pytest.raises(ParameterError, match=name):
        ActuatorModel(**options)


def test_actuator_keywords_are_checked():
    with pytest.raises(TypeError, match="bandwith_hz"):
        ActuatorModel(bandwith_hz=50.0)  # type: ignore[call-arg]


# ----------------------------------------------------------------------------- sensors
def test_quantisation_error_is_at_most_half_a_step(rng):
    step = encoder_step(16)
    assert step == pytest.approx(2 * math.pi / 65536)
    for q in rng.uniform(-4.0, 4.0, 5000):
        measured = quantize(q, step)
        assert abs(measured - q) <= 0.5 * step * (1 + 1e-9)
        assert abs(measured / step - round(measured / step)) < 1e-6  # a whole count
    assert quantize(0.123, 0.0) == 0.123


def test_sense_noise_and_finite_differences(rng):
    step, p = encoder_step(12), 2
    q_prev, q_out, v_out = np.zeros(p), np.zeros(p), np.zeros(p)
    q, v, noise = np.array([0.1, -0.2]), np.array([1.0, 2.0]), np.array([0.01, -0.02])
    sense(q, v, noise, step, 0, DT, q_prev, q_out, v_out)
    np.testing.assert_allclose(v_out, v + noise)
    np.testing.assert_array_equal(q_prev, q_out)
    old = q_out.copy()
    sense(q + 0.003, v, noise, step, 1, DT, q_prev, q_out, v_out)  # "difference"
    np.testing.assert_allclose(v_out, (q_out - old) / DT)


def test_noise_table_is_seeded_and_has_its_std():
    model = SensorModel(velocity_noise=0.01, seed=3)
    table = model.noise_table(20000, 2)
    np.testing.assert_array_equal(table, SensorModel(velocity_noise=0.01, seed=3)
                                  .noise_table(20000, 2))
    assert not np.array_equal(table, SensorModel(velocity_noise=0.01, seed=4)
                              .noise_table(20000, 2))
    assert np.std(table) == pytest.approx(0.01, rel=0.02)
    assert not SensorModel(velocity="difference").noise_table(5, 2).any()


def test_delay_line():
    buffer, head, out = np.zeros((2, 1)), np.zeros(1, dtype=np.int64), np.zeros(1)
    seen = []
    for k in range(1, 6):
        delay_push(buffer, head, np.array([float(k)]), out)
        seen.append(out[0])
    assert seen == [0.0, 0.0, 1.0, 2.0, 3.0]
    none = np.zeros((0, 1))
    delay_push(none, head, np.array([7.0]), out)
    assert out[0] == 7.0


@pytest.mark.parametrize("options, name", [
    ({"encoder_bits": 0}, "encoder_bits"), ({"encoder_bits": 65}, "encoder_bits"),
    ({"encoder_bits": 16.0}, "encoder_bits"), ({"encoder_bits": True}, "encoder_bits"),
    ({"velocity_noise": -0.1}, "velocity_noise"), ({"velocity_noise": "x"}, "velocity_noise"),
    ({"velocity": "tachometer"}, "velocity"),
    ({"velocity": "difference", "velocity_noise": 0.01}, "velocity_noise"),
    ({"delay_ticks": -1}, "delay_ticks"), ({"delay_ticks": 1.5}, "delay_ticks"),
    ({"seed": -1}, "seed")])
def test_bad_sensor_values_are_named(options, name):
    with pytest.raises(ParameterError, match=name):
        SensorModel(**options)


def test_sensor_table_round_trip():
    model = SensorModel(encoder_bits=16, velocity_noise=0.01, delay_ticks=1, seed=5)
    assert SensorModel(**model.to_table()) == model
    assert model.quantization == encoder_step(16) and not model.ideal
    assert SensorModel().ideal


# ----------------------------------------------------------------------------- Levant
A, W = 1.0, 2.0
#: a bound on the sinusoid's third derivative A W^3, with margin
LIPSCHITZ = 1.5 * A * W**3


def levant_error(dt: float, eps: float, duration: float = 8.0, seed: int = 0) -> float:
    """max |z1 - f'| over the second half of a run on f = A sin(W t) + uniform noise."""
    est = LevantDifferentiator(lipschitz=LIPSCHITZ)
    n = int(round(duration / dt))
    t = dt * np.arange(n)
    noise = np.random.default_rng(seed).uniform(-eps, eps, n) if eps else np.zeros(n)
    measured = A * np.sin(W * t) + noise
    est.start(SensorModel(), dt, measured[:1], [0.0])
    errors = np.empty(n)
    zero = np.zeros(1)
    for k in range(1, n):
        _, v = est.update(measured[k:k + 1], zero)
        errors[k] = v[0] - A * W * math.cos(W * t[k])
    return float(np.max(np.abs(errors[n // 2:])))


def test_levant_is_exact_to_the_order_of_its_sampling():
    """No noise: the velocity error is O(L tau^2) (Levant 2003): 4 x smaller at tau / 2."""
    errors = [levant_error(dt, 0.0) for dt in (4e-3, 2e-3, 1e-3)]
    slopes = np.diff(np.log(errors)) / np.diff(np.log([4e-3, 2e-3, 1e-3]))
    assert np.all((slopes > 1.7) & (slopes < 2.3)), (errors, slopes)
    assert errors[-1] < 10.0 * LIPSCHITZ * 1e-3**2  # measured 6.5 L tau^2


def test_levant_noise_error_is_of_order_eps_to_two_thirds():
    """Noise of magnitude eps: the velocity error grows like L^(1/3) eps^(2/3)."""
    levels = [8e-6, 6.4e-5, 5.12e-4]
    errors = [levant_error(1e-4, eps, duration=4.0) for eps in levels]
    slopes = np.diff(np.log(errors)) / np.diff(np.log(levels))
    assert np.all((slopes > 0.5) & (slopes < 0.8)), (errors, slopes)
    for eps, error in zip(levels, errors, strict=True):
        assert error < 5.0 * LIPSCHITZ ** (1 / 3) * eps ** (2 / 3)


def test_levant_bound_from_the_leg(paper_leg):
    """L = max |M^-1| times the drives' rate: the paper leg's largest inverse inertia."""
    rate = ActuatorModel(bandwidth_hz=50.0).torque_rate(paper_leg.effort_limit)
    bound = lipschitz_bound(paper_leg, rate)
    assert bound.shape == (2,) and np.all(bound > 1e5)
    minv = np.abs(np.linalg.inv(paper_leg.mass_matrix(np.zeros(2))))
    assert np.all(bound >= 0.99 * minv @ rate)  # q2 = 0, outstretched, the largest (sampled)
    with pytest.raises(ParameterError, match="torque_rate"):
        lipschitz_bound(paper_leg, 0.0)


# ----------------------------------------------------------------------------- Kalman
def test_riccati_solution_solves_the_riccati_equation():
    sensors = SensorModel(encoder_bits=16, velocity_noise=0.01)
    F, H, Q, R = KalmanVelocity(jerk=0.5).matrices(sensors, DT)
    K, P, post = steady_state_kalman(F, H, Q, R)
    S = H @ P @ H.T + R
    residual = F @ P @ F.T - F @ P @ H.T @ np.linalg.solve(S, H @ P @ F.T) + Q - P
    assert np.max(np.abs(residual)) <= 1e-10 * np.max(np.abs(P))
    scipy = pytest.importorskip("scipy.linalg")
    np.testing.assert_allclose(P, scipy.solve_discrete_are(F.T, H.T, Q, R), rtol=1e-8)


@pytest.mark.parametrize("velocity", ["sensor", "difference"])
def test_kalman_steady_state_variance_is_the_riccati_one(velocity):
    """On the model itself (white jerk, Gaussian measurement noise), the filter's error
    variance is the posterior covariance of the Riccati solution."""
    sensors = SensorModel(encoder_bits=14, velocity_noise=0.01 if velocity == "sensor" else 0,
                          velocity=velocity)
    kf = KalmanVelocity(jerk=3.0, model="none")
    F, H, Q, R = kf.matrices(sensors, DT)
    rng = np.random.default_rng(11)
    n = 60000
    x = np.zeros(3)
    chol = np.linalg.cholesky(Q)
    truth = np.empty((n, 3))
    for k in range(n):
        x = F @ x + chol @ rng.standard_normal(3)
        truth[k] = x
    sq = math.sqrt(R[0, 0])
    sv = math.sqrt(R[1, 1]) if H.shape[0] == 2 else 0.0
    q_m = truth[:, 0] + rng.normal(0.0, sq, n)
    v_m = truth[:, 1] + (rng.normal(0.0, sv, n) if sv else 0.0)
    kf.start(sensors, DT, q_m[:1], v_m[:1])
    estimates = np.empty((n, 2))
    for k in range(1, n):
        q_hat, v_hat = kf.update(q_m[k:k + 1], v_m[k:k + 1])
        estimates[k] = q_hat[0], v_hat[0]
    errors = estimates[5000:] - truth[5000:, :2]
    _, _, post = steady_state_kalman(F, H, Q, R)
    assert kf.covariance is not None
    np.testing.assert_allclose(kf.covariance, post)
    assert np.var(errors[:, 0]) == pytest.approx(post[0, 0], rel=0.1)
    assert np.var(errors[:, 1]) == pytest.approx(post[1, 1], rel=0.1)


def test_constant_acceleration_model():
    F, Q = constant_acceleration_model(0.01, 2.0)
    assert F[0, 2] == pytest.approx(5e-5) and Q[2, 2] == pytest.approx(4.0 * 0.01)
    assert np.all(np.linalg.eigvalsh(Q) > -1e-18)


def test_kalman_with_the_torque_model_predicts_the_commanded_motion():
    """q'' = M^-1 (tau - b) exactly known: the filter's d stays 0 and v follows a ramp."""
    sensors = SensorModel(encoder_bits=16, velocity_noise=0.01)
    kf = KalmanVelocity(jerk=0.5)
    kf.start(sensors, DT, [0.0], [0.0])
    M, bias, tau = np.array([[2.0]]), np.array([1.0]), np.array([9.0])  # q'' = 4
    for k in range(1, 2001):
        kf.feed(M, bias, tau)
        t = k * DT
        kf.update(np.array([2.0 * t * t]), np.array([4.0 * t]))
    assert kf.state[1, 0] == pytest.approx(8.0, abs=1e-6)
    assert abs(kf.state[2, 0]) < 1e-6


@pytest.mark.parametrize("kind, options, name", [
    ("kalman", {"jerk": 0.0}, "jerk"), ("kalman", {"jerk": -1}, "jerk"),
    ("kalman", {"model": "physics"}, "model"), ("kalman", {"jerkk": 1.0}, "jerkk"),
    ("levant", {"lipschitz": 0.0}, "lipschitz"), ("levant", {}, "lipschitz"),
    ("levant", {"lipschitz": [1.0, float("nan")]}, "lipschitz"),
    ("luenberger", {}, "kind")])
def test_bad_estimator_options_are_named(kind, options, name):
    with pytest.raises(ParameterError, match=name):
        make_estimator(kind, **options)


def test_pass_through_and_per_joint_lipschitz():
    sensors = SensorModel()
    est = PassThrough()
    q, v = est.start(sensors, DT, [0.1, 0.2], [0.3, 0.4])
    np.testing.assert_array_equal(q, [0.1, 0.2])
    np.testing.assert_array_equal(est.update(np.array([1.0, 2.0]), np.array([3.0, 4.0]))[1],
                                  [3.0, 4.0])
    with pytest.raises(ParameterError, match="3 values for 2 joints"):
        LevantDifferentiator(lipschitz=[1.0, 2.0, 3.0]).start(sensors, DT, [0, 0], [0, 0])
