"""Issue 35, item 3: the PPTSMC laws' Lipschitz layer on the reaching term's sig^mu."""

from __future__ import annotations

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control.law_kernels import sig_c1, sig_layer
from uwrctl_pin.control.surface_kernels import sig
from uwrctl_pin.exceptions import ParameterError

REFERENCE = u.SinusoidReference(amplitude=[np.pi / 10, np.pi / 15],
                                frequency=[np.pi / 2, np.pi], phase=[0.0, np.pi / 5],
                                offset=[np.pi / 20, np.pi / 10])
Q0 = np.array([np.pi / 15, np.pi / 10])


def run(ctrl, duration=0.4):
    return u.simulate(ctrl, REFERENCE, Q0, settings=u.SimulationSettings(duration=duration),
                      engine="python")


@pytest.mark.parametrize("cls", [u.NonsingularPPTSMC, u.IntegralPPTSMC])
def test_zero_layer_is_the_paper_law(paper_leg, cls):
    """power_layer = 0 (the default) gives the same torques to the last bit."""
    plain = run(cls(paper_leg))
    zero = run(cls(paper_leg, power_layer=0.0))
    np.testing.assert_array_equal(plain.tau, zero.tau)


def test_layer_is_sig_mu_outside_and_lipschitz_inside():
    mu, eps = 0.6, 0.1
    for x in (-0.5, -0.1, 0.1, 0.2, 3.0):
        assert sig_layer(x, mu, eps) == pytest.approx(sig(x, mu), rel=1e-14)
    xs = np.linspace(-eps, eps, 2001)
    values = np.array([sig_layer(x, mu, eps) for x in xs])
    slopes = np.diff(values) / np.diff(xs)
    bound = (mu + 15.0 / 8.0 * (1.0 - mu)) * eps ** (mu - 1.0)
    assert np.max(slopes) <= bound * (1 + 1e-6)
    assert np.min(slopes) > 0.0  # monotone, odd
    assert sig_layer(0.0, mu, eps) == 0.0
    assert sig_layer(-0.03, mu, eps) == pytest.approx(-sig_layer(0.03, mu, eps))
    assert sig_layer(0.03, mu, eps) == sig_c1(0.03, mu, eps)[0]
    assert sig_layer(0.03, mu, 0.0) == sig(0.03, mu)


@pytest.mark.parametrize("cls", [u.NonsingularPPTSMC, u.IntegralPPTSMC])
def test_layer_is_recorded_and_keeps_the_envelope(paper_leg, cls):
    ctrl = cls(paper_leg, power_layer=0.05)
    assert ctrl.describe()["power_layer"] == 0.05
    result = run(ctrl)
    assert result.metrics["completed"] and not result.metrics["bound_violated"]
    assert "power_layer" not in cls(paper_leg).describe()


@pytest.mark.parametrize("value", [-1e-3, float("nan"), float("inf"), "0.1", None, True])
def test_bad_layer_is_named(paper_leg, value):
    with pytest.raises(ParameterError, match="power_layer"):
        u.NonsingularPPTSMC(paper_leg, power_layer=value)
