"""The controllers' seams: the performance function's kernel_form hook (a subclass is never
bypassed), parameter layouts by name, update(out=), warmup at reset, no allocation in a
steady-state tick."""

import math
import tracemalloc

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control import law_kernels
from uwrctl_pin.control.performance import ExponentialPerformance, PerformanceFunction
from uwrctl_pin.control.surfaces import ppt_surface
from uwrctl_pin.exceptions import ParameterError

PPT = (u.NonsingularPPTSMC, u.IntegralPPTSMC)
ALL = PPT + (u.ASMC, u.AFTSMC)


class Wider(ExponentialPerformance):
    """A subclass whose evaluate_into says a = 100 (its evaluate is the parent's)."""

    def evaluate_into(self, t, a, da):
        a[:] = 100.0
        da[:] = 0.0


class NumpyExponential(ExponentialPerformance):
    """(46) again, through an overridden evaluate written in numpy."""

    def evaluate(self, t, p):
        decay = 3.0 * np.exp(-1.0 * t) * np.ones(p)
        return decay + 0.01, -decay

    def evaluate_into(self, t, a, da):
        a[:], da[:] = self.evaluate(t, a.shape[0])


class ScratchExponential(PerformanceFunction):
    """(46) with b1 = 3, b2 = 1, b3 = 0.01, written from scratch on the abstract base."""

    def evaluate(self, t, p):
        decay = np.full(p, 3.0 * math.exp(-t))
        return decay + 0.01, -decay


def test_kernel_form_only_for_the_exact_built_in():
    form = ExponentialPerformance(b1=[2.0, 3.0], b2=1.5, b3=0.02).kernel_form(2)
    np.testing.assert_array_equal(form["b1"], [2.0, 3.0])
    np.testing.assert_array_equal(form["b2"], [1.5, 1.5])
    np.testing.assert_array_equal(form["b3"], [0.02, 0.02])
    assert Wider().kernel_form(2) is None
    assert NumpyExponential().kernel_form(2) is None
    assert ScratchExponential().kernel_form(2) is None

    class Renamed(ExponentialPerformance):
        """Same behaviour, nothing overridden: the compiled form still applies."""

    assert Renamed().kernel_form(2) is not None


@pytest.mark.parametrize("cls", PPT)
def test_subclass_overriding_evaluate_into_is_seen_at_update(paper_leg, cls):
    ctrl = cls(paper_leg, performance=Wider())
    q, v = np.array([0.5, -0.4]), np.array([0.2, 0.1])
    zeros = np.zeros(2)
    ctrl.reset(0.0, q, v, zeros, zeros)
    ctrl.update(0.01, q, v, zeros, zeros, zeros, 1e-3)
    d = ctrl.diagnostics
    np.testing.assert_array_equal(d["bound"], [100.0, 100.0])
    gains = ctrl.gains
    s, _ = ppt_surface(q, v, np.full(2, 100.0), zeros, gains.k1, gains.k2, gains.alpha)
    np.testing.assert_allclose(d["s"], s, rtol=1e-13)
    # The built-in at t = 0.01 would say a = 3 exp(-0.01) + 0.01 and give another s.
    builtin = cls(paper_leg)
    builtin.reset(0.0, q, v, zeros, zeros)
    builtin.update(0.01, q, v, zeros, zeros, zeros, 1e-3)
    assert builtin.diagnostics["bound"][0] == pytest.approx(3.0 * math.exp(-0.01) + 0.01)
    assert abs(builtin.diagnostics["s"][0] - s[0]) > 1e-3


@pytest.mark.parametrize("cls", PPT)
def test_subclass_and_scratch_class_give_the_same_run(cls):
    reference = u.SinusoidReference([0.5, 0.5], [1.0, 1.0])
    settings = u.SimulationSettings(duration=0.5, dt=1e-3)
    runs = {}
    for label, performance in (("subclass", NumpyExponential()),
                               ("scratch", ScratchExponential()),
                               ("builtin", ExponentialPerformance())):
        ctrl = cls(u.paper_leg(), performance=performance)
        runs[label] = u.simulate(ctrl, reference, [0.3, -0.2], settings=settings)
    # np.exp (numpy's own SIMD exp) against math.exp (the C libm): the envelopes differ by an
    # ulp (4.4e-16 seen), the torques (|tau| up to 430 N m) by up to 6.3e-13 N m.
    np.testing.assert_allclose(runs["subclass"].tau, runs["scratch"].tau, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(runs["subclass"].bound, runs["scratch"].bound, rtol=1e-14,
                               atol=0)
    # The compiled (46) is the same function, to rounding.
    np.testing.assert_allclose(runs["builtin"].tau, runs["scratch"].tau, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("cls", ALL)
def test_params_are_packed_by_name(paper_leg, cls):
    ctrl = cls(paper_leg, switching="tanh", boundary_width=0.2)
    slots = ctrl.PARAMS
    assert [slot.name for slot in slots][:3] == ["dt", "t", "own_bound"]
    params = ctrl.packed_params()
    assert list(params) == [slot.name for slot in slots]
    for name, value in ctrl.gains.to_dict().items():
        assert params[name] == value
    assert params["mode"] == law_kernels.SWITCH_TANH
    assert params["width"] == 0.2


@pytest.mark.parametrize("cls", ALL)
def test_update_into_a_buffer(paper_leg, cls):
    q, v = np.array([0.3, -0.2]), np.array([0.1, 0.0])
    zeros = np.zeros(2)
    a, b = cls(paper_leg), cls(paper_leg)
    for ctrl in (a, b):
        ctrl.reset(0.0, q, v, zeros, zeros)
    out = np.full(2, np.nan)
    for n in range(5):
        t = n * 1e-3
        fresh = a.update(t, q, v, zeros, zeros, zeros, 1e-3)
        same = b.update(t, q, v, zeros, zeros, zeros, 1e-3, out=out)
        assert same is out
        np.testing.assert_array_equal(fresh, out)
    for bad in (np.zeros(3), np.zeros(2, dtype=np.float32), [0.0, 0.0]):
        with pytest.raises(ParameterError, match="out must be"):
            b.update(0.01, q, v, zeros, zeros, zeros, 1e-3, out=bad)


@pytest.mark.parametrize("cls", ALL)
def test_warmup_at_reset_leaves_no_trace(paper_leg, cls):
    """reset warms the controller up; its states are those of a fresh start."""
    q, v = np.array([0.3, -0.2]), np.array([0.1, 0.0])
    zeros = np.zeros(2)
    warm = cls(paper_leg)
    warm.reset(0.0, q, v, zeros, zeros)
    assert warm.ticks == 0
    for value in warm.state.values():
        assert np.all(np.asarray(value) == 0.0)
    warm.warmup(0.0, q, v, zeros, zeros)  # explicit: also no trace
    assert warm.ticks == 0
    cold = cls(paper_leg)
    cold.reset(0.0, q, v, zeros, zeros)
    for n in range(3):
        np.testing.assert_array_equal(
            warm.update(n * 1e-3, q, v, zeros, zeros, zeros, 1e-3),
            cold.update(n * 1e-3, q, v, zeros, zeros, zeros, 1e-3))


def test_steady_state_update_does_not_allocate(paper_leg):
    """10^5 ticks into a caller's buffer: no memory kept, no tick-sized peak."""
    ctrl = u.IntegralPPTSMC(paper_leg)
    q, v, zeros, out = np.array([0.1, -0.1]), np.zeros(2), np.zeros(2), np.empty(2)
    ctrl.reset(0.0, q, v, zeros, zeros)
    for n in range(100):
        ctrl.update(n * 1e-5, q, v, zeros, zeros, zeros, 1e-5, out=out)
    times = [1.0 + n * 1e-5 for n in range(100_000)]
    tracemalloc.start()
    try:
        before, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        for t in times:
            ctrl.update(t, q, v, zeros, zeros, zeros, 1e-5, out=out)
        after, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert ctrl.ticks == 100_100
    assert after - before < 512      # a byte per tick kept would be 100 kB
    assert peak - before < 4096      # only the transient wrappers of a single tick


def test_default_initial_torque_has_a_limit_as_dt_shrinks(paper_leg):
    """At s_I = 0 the default d(zeta)/dt does not depend on dt; the secant one grows."""
    q, v = np.array([0.2, 0.3]), np.zeros(2)
    zeros = np.zeros(2)

    def first_torque(dt, **options):
        ctrl = u.IntegralPPTSMC(paper_leg, **options)
        ctrl.reset(0.0, q, v, zeros, zeros)
        return ctrl.update(0.0, q, v, zeros, zeros, zeros, dt)

    limit = first_torque(1e-3)
    for dt in (1e-5, 1e-7, 1e-9):
        np.testing.assert_allclose(first_torque(dt), limit, rtol=1e-12)
    coarse = np.abs(first_torque(1e-3, zeta_rate="secant")).max()
    fine = np.abs(first_torque(1e-9, zeta_rate="secant")).max()
    assert fine > 10 * coarse  # ~ dt^(mu - 1): 1e6^0.4 = 250x over six decades


@pytest.mark.parametrize("cls", ALL)
def test_freeze_holds_the_estimates_while_saturated(cls):
    """With an effort limit far below the torque, "freeze" keeps every estimate at 0."""
    leg = u.paper_leg()
    leg.effort_limit[:] = 1e-3
    q, v = np.array([0.3, -0.2]), np.array([0.4, 0.1])
    zeros = np.zeros(2)
    held, free = cls(leg, anti_windup="freeze"), cls(leg)
    for ctrl in (held, free):
        ctrl.reset(0.0, q, v, zeros, zeros)
        for n in range(20):
            ctrl.update(n * 1e-3, q, v, zeros, zeros, zeros, 1e-3)
    for name, value in held.state.items():
        if name != "s_I":
            assert np.all(np.asarray(value) == 0.0), name
    assert any(np.any(np.asarray(value) != 0.0) for value in free.state.values())
    with pytest.raises(ParameterError, match="anti_windup"):
        cls(leg, anti_windup="clamp")
