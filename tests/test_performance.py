"""Performance functions: the exponential envelope (46) and user-defined ones."""

from __future__ import annotations

import numpy as np
import pytest

from uwrctl_pin import BoundViolationError, ParameterError, UwrctlError
from uwrctl_pin.control import IntegralPPTSMC, NonsingularPPTSMC
from uwrctl_pin.control.performance import (
    ConstantPerformance,
    ExponentialPerformance,
    PerformanceFunction,
)
from uwrctl_pin.control.surfaces import ppt_surface

TIMES = np.array([0.0, 0.1, 0.5, 1.0, 2.0, 3.0, 7.5, 20.0, 100.0])


# ------------------------------------------------------------------------ (46)


def test_defaults_are_the_paper_values():
    """b1 = 3, b2 = 1, b3 = 0.01 (Sect. 4.1)."""
    perf = ExponentialPerformance()
    assert (perf.b1, perf.b2, perf.b3) == (3.0, 1.0, 0.01)
    a, da = perf.evaluate(0.0, 2)
    np.testing.assert_allclose(a, [3.01, 3.01], rtol=1e-15)
    np.testing.assert_allclose(da, [-3.0, -3.0], rtol=1e-15)


@pytest.mark.parametrize("b1, b2, b3", [(3.0, 1.0, 0.01), (0.5, 2.5, 0.2), (10.0, 0.1, 1e-4)])
def test_values_are_46(b1, b2, b3):
    """a(t) = b1 exp(-b2 t) + b3 and da/dt = -b1 b2 exp(-b2 t)."""
    perf = ExponentialPerformance(b1, b2, b3)
    for t in TIMES:
        a, da = perf.evaluate(t, 3)
        assert a.shape == (3,) and da.shape == (3,)
        np.testing.assert_allclose(a, b1 * np.exp(-b2 * t) + b3, rtol=1e-14)
        np.testing.assert_allclose(da, -b1 * b2 * np.exp(-b2 * t), rtol=1e-14, atol=1e-300)
        np.testing.assert_array_equal(perf(t, 3), a)
    # a(0) = b1 + b3, a(inf) = b3, decreasing and positive
    assert perf(0.0, 1)[0] == pytest.approx(b1 + b3, rel=1e-15)
    assert perf(1e4, 1)[0] == pytest.approx(b3, rel=1e-15)
    values = np.array([perf(t, 1)[0] for t in TIMES])
    assert np.all(np.diff(values) <= 0) and np.all(values >= b3)
    assert np.all(np.diff(values[:4]) < 0)


def test_derivative_matches_finite_difference():
    """da/dt equals the central finite difference of a(t)."""
    perf = ExponentialPerformance(b1=[3.0, 0.7], b2=[1.0, 4.0], b3=[0.01, 0.3])
    h = 1e-5
    for t in np.linspace(0.0, 5.0, 51):
        _, da = perf.evaluate(t, 2)
        fd = (perf(t + h, 2) - perf(t - h, 2)) / (2 * h)
        np.testing.assert_allclose(da, fd, rtol=1e-8, atol=1e-9)


def test_per_joint_arrays():
    """Each of b1, b2, b3 may be one value per joint, mixed with scalars."""
    b1 = np.array([3.0, 1.0, 0.5])
    b2 = 2.0
    b3 = np.array([0.01, 0.02, 0.05])
    perf = ExponentialPerformance(b1, b2, b3)
    for t in (0.0, 0.3, 4.0):
        a, da = perf.evaluate(t, 3)
        np.testing.assert_allclose(a, b1 * np.exp(-b2 * t) + b3, rtol=1e-15)
        np.testing.assert_allclose(da, -b1 * b2 * np.exp(-b2 * t), rtol=1e-15)
    b1[:] = 100.0  # the function keeps its own copy of the parameters
    np.testing.assert_allclose(perf(0.0, 3), [3.01, 1.02, 0.55], rtol=1e-15)


def test_evaluate_into_writes_the_arrays():
    """evaluate_into fills preallocated arrays with the same values as evaluate."""
    perf = ExponentialPerformance(b1=[1.0, 2.0], b2=0.5, b3=0.1)
    a, da = np.full(2, np.nan), np.full(2, np.nan)
    perf.evaluate_into(1.5, a, da)
    ref_a, ref_da = perf.evaluate(1.5, 2)
    np.testing.assert_array_equal(a, ref_a)
    np.testing.assert_array_equal(da, ref_da)


def test_one_instance_serves_several_leg_sizes():
    """A scalar-parameter function evaluates for any p, in any order."""
    perf = ExponentialPerformance()
    assert perf(1.0, 2).shape == (2,)
    assert perf(1.0, 7).shape == (7,)
    np.testing.assert_allclose(perf(1.0, 2), 3 * np.exp(-1.0) + 0.01, rtol=1e-15)


def test_b1_zero_is_a_constant_envelope():
    """b1 = 0 (allowed, >= 0) gives a(t) = b3, da/dt = 0."""
    a, da = ExponentialPerformance(b1=0.0, b2=1.0, b3=0.2).evaluate(3.0, 2)
    np.testing.assert_array_equal(a, 0.2)
    np.testing.assert_array_equal(da, 0.0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"b1": -0.1}, "b1"),
        ({"b1": [1.0, -1.0]}, "b1"),
        ({"b2": 0.0}, "b2"),
        ({"b2": -1.0}, "b2"),
        ({"b2": [1.0, 0.0]}, "b2"),
        ({"b3": 0.0}, "b3"),
        ({"b3": -0.01}, "b3"),
        ({"b1": np.nan}, "b1"),
        ({"b2": np.inf}, "b2"),
        ({"b3": None}, "b3"),
        ({"b3": [0.1, np.nan]}, "b3"),
    ],
)
def test_invalid_parameters(kwargs, name):
    """Invalid b1, b2, b3: ParameterError whose message names the parameter."""
    with pytest.raises(ParameterError) as info:
        ExponentialPerformance(**kwargs)
    assert name in str(info.value)
    assert isinstance(info.value, UwrctlError)


@pytest.mark.parametrize("name", ["b1", "b2", "b3"])
def test_non_numeric_parameters(name):
    """A non-numeric parameter is a ParameterError naming it (not a bare numpy ValueError)."""
    with pytest.raises(ParameterError) as info:
        ExponentialPerformance(**{name: "fast"})
    assert name in str(info.value) and "fast" in str(info.value)


def test_per_joint_shape_mismatch_names_the_parameter():
    """A per-joint array of the wrong length fails when evaluated for p joints."""
    perf = ExponentialPerformance(b1=[1.0, 2.0, 3.0])
    with pytest.raises(ParameterError) as info:
        perf.evaluate(0.0, 2)
    message = str(info.value)
    assert "b1" in message and "(2,)" in message and "(3,)" in message


def test_constant_performance():
    """ConstantPerformance: a = width, da/dt = 0; width must be positive."""
    a, da = ConstantPerformance([0.1, 0.2]).evaluate(5.0, 2)
    np.testing.assert_array_equal(a, [0.1, 0.2])
    np.testing.assert_array_equal(da, [0.0, 0.0])
    for width in (0.0, -1.0, np.nan):
        with pytest.raises(ParameterError, match="width"):
            ConstantPerformance(width)


# ------------------------------------------------------------------------ user-defined


class InverseSquare(PerformanceFunction):
    """a(t) = w0 / (1 + t)^2 + floor: a user envelope implementing only ``evaluate``."""

    def __init__(self, w0, floor):
        self.w0 = np.asarray(w0, dtype=float)
        self.floor = float(floor)
        self.calls = 0

    def evaluate(self, t, p):
        self.calls += 1
        a = np.broadcast_to(self.w0 / (1.0 + t) ** 2 + self.floor, (p,)).copy()
        da = np.broadcast_to(-2.0 * self.w0 / (1.0 + t) ** 3, (p,)).copy()
        return a, da


class Broken(PerformanceFunction):
    """An envelope that reaches zero at t = 1."""

    def evaluate(self, t, p):
        return np.full(p, 1.0 - t), np.full(p, -1.0)


def _reference(t):
    pi = np.pi
    q_d = np.array([pi / 20 * np.sin(pi * t) + pi / 10, pi / 15 * np.sin(pi * t)])
    v_d = np.array([pi**2 / 20 * np.cos(pi * t), pi**2 / 15 * np.cos(pi * t)])
    a_d = np.array([-(pi**3) / 20 * np.sin(pi * t), -(pi**3) / 15 * np.sin(pi * t)])
    return q_d, v_d, a_d


@pytest.mark.parametrize("cls", [NonsingularPPTSMC, IntegralPPTSMC])
def test_user_performance_function_in_a_controller(paper_leg, cls):
    """The controller evaluates the user's a(t), da/dt each tick and uses them in (10), Psi."""
    perf = InverseSquare(w0=[0.8, 0.6], floor=0.02)
    ctrl = cls(paper_leg, performance=perf)
    q_d, v_d, a_d = _reference(0.0)
    q = q_d + np.array([0.3, -0.2])
    v = v_d + np.array([0.5, 0.1])
    ctrl.reset(0.0, q, v, q_d, v_d)
    for t in (0.0, 0.01, 0.25):
        q_d, v_d, a_d = _reference(t)
        q = q_d + np.array([0.3, -0.2]) / (1.0 + t) ** 2
        calls = perf.calls
        tau = ctrl.update(t, q, v, q_d, v_d, a_d, 1e-3)
        assert perf.calls == calls + 1
        assert np.all(np.isfinite(tau))
        a, da = perf.evaluate(t, 2)
        diag = ctrl.diagnostics
        np.testing.assert_array_equal(diag["bound"], a)
        np.testing.assert_allclose(diag["error_ratio"], np.abs(q - q_d) / a, rtol=1e-15)
        g = ctrl.gains
        s, psi = ppt_surface(q - q_d, v - v_d, a, da, g.k1, g.k2, g.alpha)
        np.testing.assert_allclose(diag["s"], s, rtol=1e-13)
        np.testing.assert_allclose(diag["psi"], psi, rtol=1e-13)


@pytest.mark.parametrize("cls", [NonsingularPPTSMC, IntegralPPTSMC])
def test_user_performance_function_bounds_are_enforced(paper_leg, cls):
    """Assumption 5 and the running check use the user's a(t)."""
    perf = InverseSquare(w0=0.5, floor=0.01)  # a(0) = 0.51, a(1) = 0.135
    ctrl = cls(paper_leg, performance=perf)
    q_d, v_d, a_d = _reference(0.0)
    with pytest.raises(BoundViolationError) as info:
        ctrl.reset(0.0, q_d + np.array([0.0, 0.52]), v_d, q_d, v_d)
    assert info.value.joint == "J2" and info.value.bound == pytest.approx(0.51)
    ctrl.reset(0.0, q_d + np.array([0.0, 0.5]), v_d, q_d, v_d)
    q_d, v_d, a_d = _reference(1.0)
    with pytest.raises(BoundViolationError) as info:
        ctrl.update(1.0, q_d + np.array([0.2, 0.0]), v_d, q_d, v_d, a_d, 1e-3)
    assert info.value.joint == "J1"
    assert info.value.bound == pytest.approx(0.135, rel=1e-12)
    assert info.value.time == 1.0


@pytest.mark.parametrize("cls", [NonsingularPPTSMC, IntegralPPTSMC])
def test_user_performance_function_that_reaches_zero(paper_leg, cls):
    """A user envelope with a(t) <= 0 is a ParameterError naming the function's output."""
    ctrl = cls(paper_leg, performance=Broken())
    q_d, v_d, a_d = _reference(0.0)
    ctrl.reset(0.0, q_d, v_d, q_d, v_d)
    ctrl.update(0.5, q_d, v_d, q_d, v_d, a_d, 1e-3)
    with pytest.raises(ParameterError, match=r"a\(t\)"):
        ctrl.update(1.0, q_d, v_d, q_d, v_d, a_d, 1e-3)
    with pytest.raises(ParameterError, match=r"a\(t\)"):
        ctrl.reset(2.0, q_d, v_d, q_d, v_d)


def test_user_performance_closed_loop(paper_leg):
    """One second of the nominal closed loop inside a user envelope: the bound holds."""
    perf = InverseSquare(w0=0.5, floor=0.02)
    ctrl = NonsingularPPTSMC(paper_leg, performance=perf)
    dt = 1e-3
    q_d, v_d, _ = _reference(0.0)
    q, v = q_d + np.array([0.3, -0.3]), v_d.copy()
    ctrl.reset(0.0, q, v, q_d, v_d)
    worst = 0.0
    for k in range(1000):
        t = k * dt
        q_d, v_d, a_d = _reference(t)
        tau = ctrl.update(t, q, v, q_d, v_d, a_d, dt)
        # semi-implicit Euler on the nominal plant (RK4 is in the closed-loop tests)
        v = v + dt * paper_leg.forward_dynamics(q, v, tau)
        q = q + dt * v
        margin = np.max(np.abs(q - _reference(t + dt)[0]) / perf(t + dt, 2))
        worst = max(worst, margin)
    assert worst < 1.0
    assert ctrl.diagnostics["error_ratio"].max() < 0.2


def test_performance_must_be_a_performance_function(paper_leg):
    """Anything without evaluate_into is a ParameterError."""
    with pytest.raises(ParameterError, match="PerformanceFunction"):
        NonsingularPPTSMC(paper_leg, performance=lambda t: 1.0)


def test_abstract_base_cannot_be_instantiated():
    """PerformanceFunction needs evaluate."""
    with pytest.raises(TypeError):
        PerformanceFunction()
