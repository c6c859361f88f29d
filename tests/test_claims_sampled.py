"""Issue 26, item 5: SampledController holds, quantises, adds noise and delays."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control.sampled import SampledController, encoder_step
from uwrctl_pin.exceptions import ParameterError

REFERENCE = u.SinusoidReference(amplitude=[np.pi / 10, np.pi / 15],
                                frequency=[np.pi / 2, np.pi], phase=[0.0, np.pi / 5],
                                offset=[np.pi / 20, np.pi / 10])
Q0 = np.array([np.pi / 15, np.pi / 10])
DT = 1e-3


def run(ctrl, duration=0.5):
    # the Python loop: a wrapper has no compiled form, so both runs take the same path
    return u.simulate(ctrl, REFERENCE, Q0, settings=u.SimulationSettings(duration=duration),
                      engine="python")


def states(n, rng):
    """A fixed sequence of (t, q, v) near the reference, for open-loop comparisons."""
    out = []
    for k in range(n):
        t = k * DT
        q_d, v_d, _ = REFERENCE.evaluate(t)
        out.append((t, q_d + rng.normal(0, 0.01, 2), v_d + rng.normal(0, 0.05, 2)))
    return out


def drive(ctrl, sequence):
    """The torques of ``ctrl`` fed the given states (reset at the first)."""
    t0, q0, v0 = sequence[0]
    q_d, v_d, _ = REFERENCE.evaluate(t0)
    ctrl.reset(t0, q0, v0, q_d, v_d)
    torques = []
    for t, q, v in sequence:
        q_d, v_d, a_d = REFERENCE.evaluate(t)
        torques.append(ctrl.update(t, q, v, q_d, v_d, a_d, DT).copy())
    return np.array(torques)


def test_period_equal_to_the_loop_is_the_inner_controller(paper_leg):
    """period = dt, no quantisation, noise or delay: the same run to the last bit."""
    plain = run(u.IntegralPPTSMC(paper_leg))
    wrapped = run(SampledController(u.IntegralPPTSMC(paper_leg), DT))
    # exact: the wrapper hands the inner controller copies of its inputs, dt = its period
    np.testing.assert_array_equal(plain.tau, wrapped.tau)


def test_the_torque_is_held_between_samples(paper_leg):
    """5 ms on a 1 ms loop: the torque changes only at every fifth tick; 100 samples in 0.5 s."""
    ctrl = SampledController(u.NonsingularPPTSMC(paper_leg), 5e-3)
    result = run(ctrl)
    changes = np.flatnonzero(np.any(np.diff(result.tau, axis=0) != 0, axis=1)) + 1
    assert changes.size > 50 and np.all(changes % 5 == 0)
    assert ctrl.ticks == 100 and ctrl.inner.ticks == 100


def test_delay_shifts_the_torques_by_one_sample(paper_leg, rng):
    """delay_ticks = 1: the same torques one sample later, zero before the first."""
    sequence = states(40, rng)
    now = drive(SampledController(u.NonsingularPPTSMC(paper_leg), 2e-3), sequence)
    late = drive(SampledController(u.NonsingularPPTSMC(paper_leg), 2e-3, delay_ticks=1),
                 sequence)
    np.testing.assert_array_equal(late[:2], 0.0)
    np.testing.assert_array_equal(late[2:], now[:-2])


def test_quantisation_rounds_to_the_encoder_step(paper_leg, rng):
    """Positions are multiples of 2 pi / 2^16 within half a step of the truth."""
    step = encoder_step(16)
    assert step == pytest.approx(2 * math.pi / 65536)
    ctrl = SampledController(u.NonsingularPPTSMC(paper_leg), DT, quantization=step)
    q = rng.uniform(-3, 3, (200, 2))
    for row in q:
        measured, v = ctrl.measure(row, np.zeros(2))
        np.testing.assert_allclose(measured / step, np.round(measured / step), atol=1e-9)
        assert np.all(np.abs(measured - row) <= step / 2 + 1e-15)
        np.testing.assert_array_equal(v, 0.0)


def test_velocity_noise_has_its_deviation_and_its_seed(paper_leg):
    """Gaussian noise of the given deviation; the same seed gives the same run."""
    ctrl = SampledController(u.NonsingularPPTSMC(paper_leg), DT, velocity_noise=0.02, seed=3)
    noise = np.array([ctrl.measure(np.zeros(2), np.zeros(2))[1] for _ in range(4000)])
    assert np.std(noise) == pytest.approx(0.02, rel=0.05)
    assert abs(np.mean(noise)) < 0.002
    a = run(SampledController(u.NonsingularPPTSMC(paper_leg), DT, velocity_noise=0.02, seed=3))
    b = run(SampledController(u.NonsingularPPTSMC(paper_leg), DT, velocity_noise=0.02, seed=3))
    c = run(SampledController(u.NonsingularPPTSMC(paper_leg), DT, velocity_noise=0.02, seed=4))
    np.testing.assert_array_equal(a.tau, b.tau)
    assert np.any(a.tau != c.tau)


@pytest.mark.parametrize("kwargs, message", [
    ({"period": 0.0}, "period"), ({"period": -1e-3}, "period"),
    ({"period": 1e-3, "quantization": -1.0}, "quantization"),
    ({"period": 1e-3, "velocity_noise": float("nan")}, "velocity_noise"),
    ({"period": 1e-3, "delay_ticks": 1.5}, "delay_ticks"),
    ({"period": 1e-3, "seed": -2}, "seed"),
])
def test_bad_options_are_named(paper_leg, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        SampledController(u.NonsingularPPTSMC(paper_leg), **kwargs)
    with pytest.raises(ParameterError, match="inner"):
        SampledController("nonsingular", 1e-3)
