"""A subclass of a built-in reference or disturbance is never bypassed by a compiled path.

Each test runs the same behaviour twice: once as a subclass of the built-in class that
overrides its method, once written from scratch on the abstract base. The runs must be
identical, and different from the built-in class's own run (so the override is seen).
"""

import numpy as np

import uwrctl_pin as u
from uwrctl_pin.sim.disturbances import Disturbance
from uwrctl_pin.sim.references import Reference

SETTINGS = u.SimulationSettings(duration=0.3, dt=1e-3)
Q0 = np.array([0.05, -0.05])


def _run(reference, disturbance=None):
    leg = u.paper_leg()
    return u.simulate(u.NonsingularPPTSMC(leg), reference, Q0, settings=SETTINGS,
                      disturbance=disturbance)


def _chirp(t):
    """q_d = 0.1 sin(t + t^2), a reference no SinusoidReference kernel can produce."""
    phase = t + t * t
    rate = 1.0 + 2.0 * t
    q = 0.1 * np.sin(phase)
    v = 0.1 * np.cos(phase) * rate
    a = -0.1 * np.sin(phase) * rate**2 + 0.2 * np.cos(phase)
    return np.full(2, q), np.full(2, v), np.full(2, a)


class ChirpFromSinusoid(u.SinusoidReference):
    def __init__(self):
        super().__init__([0.1, 0.1], [1.0, 1.0])

    def evaluate(self, t):
        return _chirp(t)


class ChirpFromScratch(Reference):
    p = 2

    def evaluate(self, t):
        return _chirp(t)


def test_sinusoid_subclass_runs_its_own_evaluate():
    assert ChirpFromSinusoid().kernel_form() is None
    sub, scratch = _run(ChirpFromSinusoid()), _run(ChirpFromScratch())
    builtin = _run(u.SinusoidReference([0.1, 0.1], [1.0, 1.0]))
    # exact: both run _chirp's numpy in the Python loop (neither has a compiled form)
    np.testing.assert_array_equal(sub.q_d, scratch.q_d)
    np.testing.assert_array_equal(sub.q, scratch.q)
    np.testing.assert_array_equal(sub.tau, scratch.tau)
    # The log holds the chirp itself, not the base class's sinusoid.
    np.testing.assert_allclose(sub.q_d[:, 0], 0.1 * np.sin(sub.t + sub.t**2), atol=1e-15)
    assert np.max(np.abs(sub.q_d - builtin.q_d)) > 1e-3


def _quadratic(t, q, v, tau):
    """omega = 0.1 tau + 0.5 v (not a gain times tau)."""
    return 0.1 * tau + 0.5 * v


class QuadraticFromProportional(u.ProportionalDisturbance):
    def __call__(self, t, q, v, tau):
        return _quadratic(t, q, v, tau)


class QuadraticFromScratch(Disturbance):
    def __call__(self, t, q, v, tau):
        return _quadratic(t, q, v, tau)


def test_proportional_subclass_runs_its_own_call():
    assert QuadraticFromProportional().kernel_form() is None
    reference = u.SinusoidReference([0.1, 0.1], [1.0, 2.0])
    sub = _run(reference, QuadraticFromProportional())
    scratch = _run(reference, QuadraticFromScratch())
    builtin = _run(reference, u.ProportionalDisturbance())
    # exact: both run _quadratic in the Python loop on the same reference kernel
    np.testing.assert_array_equal(sub.q, scratch.q)
    np.testing.assert_array_equal(sub.v, scratch.v)
    np.testing.assert_array_equal(sub.tau, scratch.tau)
    assert np.max(np.abs(sub.q - builtin.q)) > 1e-6


def test_builtins_keep_their_kernel_form():
    """The hook still offers the compiled path to the unmodified classes."""
    assert u.ProportionalDisturbance(0.05).kernel_form() == {"gain": 0.05 / 0.95}
    assert u.sim.NoDisturbance().kernel_form() == {"gain": 0.0}
    form = u.SinusoidReference([0.1, 0.2], [1.0, 2.0]).kernel_form()
    np.testing.assert_array_equal(form["amplitude"], [0.1, 0.2])
