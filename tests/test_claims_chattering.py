"""Issue 26, item 4: the worst sliding 1 s chattering window, and the integral law's fix.

The metric against closed forms; the cause of the integral PPTSMC's pre-fault chattering
(zeta's infinite slope at s_I = 0) and its removal by ``zeta_rate="lipschitz"``, on a
short paper-4.3 run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control.law_kernels import lipschitz_zeta, sig_c1
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.sim.metrics import chattering_index, worst_window_chattering

DT = 1e-3


def test_sinusoid_window_is_four_amplitudes_per_period():
    """A sin(2 pi f t) with whole periods in every window: TV per second = 4 A f."""
    t = np.arange(0.0, 4.0, DT)
    amplitude, f = 2.5, 5.0  # 200 samples a period, extrema on samples
    tau = np.column_stack([amplitude * np.sin(2 * np.pi * f * t), np.zeros_like(t)])
    assert worst_window_chattering(tau, DT) == pytest.approx(4 * amplitude * f, rel=1e-12)


def test_a_burst_is_the_worst_window_and_the_average_hides_it():
    """A square wave of amplitude A flipping every sample during 0.5 s of a 10 s run."""
    t = np.arange(0.0, 10.0, DT)
    tau = np.ones((t.size, 2))
    burst = (t >= 3.0) & (t < 3.5)
    flips = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)
    amplitude = 0.7
    tau[burst, 0] = 1.0 + amplitude * flips[burst]
    steps = np.sum(np.abs(np.diff(tau[:, 0])))  # 2A per flip inside, A at both edges
    assert worst_window_chattering(tau, DT) == pytest.approx(steps / 1.0, rel=1e-12)
    assert chattering_index(tau, DT) == pytest.approx(steps / 10.0, rel=1e-12)


def test_the_first_second_is_skipped():
    """A reaching transient before 1 s does not count; skip=0 counts it."""
    t = np.arange(0.0, 5.0, DT)
    tau = np.column_stack([np.where(t < 0.5, 100.0 * t, 50.0), np.zeros_like(t)])
    assert worst_window_chattering(tau, DT) == 0.0
    assert worst_window_chattering(tau, DT, skip=0.0) == pytest.approx(50.0, rel=1e-9)


def test_short_runs_and_bad_windows():
    """Shorter than skip + width: the last window; shorter than width: all of it."""
    ramp = np.column_stack([np.linspace(0.0, 1.2, 1201), np.zeros(1201)])  # 1 N m/s
    assert worst_window_chattering(ramp, DT) == pytest.approx(1.0, rel=1e-9)
    short = ramp[:300]
    assert worst_window_chattering(short, DT) == pytest.approx(1.0, rel=1e-9)
    assert worst_window_chattering(ramp[:1], DT) == 0.0
    with pytest.raises(ParameterError, match="width"):
        worst_window_chattering(ramp, DT, width=1e-4)
    with pytest.raises(ParameterError, match="skip"):
        worst_window_chattering(ramp, DT, skip=-1.0)


def test_every_run_reports_it(paper_leg):
    """compute_metrics (so every run's metrics) holds the worst window beside the average."""
    result = u.run_scenario("paper-4.3", controller="nonsingular", duration=2.5)
    m = result.metrics
    assert m["chattering_worst_1s"] == pytest.approx(
        worst_window_chattering(result.tau, result.dt), rel=1e-12)
    assert m["chattering_worst_1s"] >= 0.0


@pytest.mark.parametrize("mu", [0.3, 0.6, 0.9])
@pytest.mark.parametrize("eps", [1e-5, 5e-5, 1e-3])
def test_sig_c1_is_c1_odd_increasing_and_its_slope_is_its_derivative(mu, eps):
    """Value and slope match sig^mu at eps; slope mu eps^(mu-1) at 0; slope = FD."""
    outside, inside = sig_c1(eps * (1 + 1e-12), mu, eps), sig_c1(eps * (1 - 1e-12), mu, eps)
    assert inside[0] == pytest.approx(outside[0], rel=1e-9)
    assert inside[1] == pytest.approx(outside[1], rel=1e-9)
    assert sig_c1(0.0, mu, eps) == (0.0, pytest.approx(mu * eps ** (mu - 1)))
    xs = np.linspace(-2 * eps, 2 * eps, 401)
    values = np.array([sig_c1(x, mu, eps)[0] for x in xs])
    assert np.all(np.diff(values) > 0)
    np.testing.assert_allclose([sig_c1(-x, mu, eps)[0] for x in xs], -values, rtol=1e-14)
    h = 1e-4 * eps
    for x in xs[1:-1]:
        if abs(abs(x) - eps) < 10 * h:  # the curvature jumps at the layer's edge
            continue
        fd = (sig_c1(x + h, mu, eps)[0] - sig_c1(x - h, mu, eps)[0]) / (2 * h)
        assert sig_c1(x, mu, eps)[1] == pytest.approx(fd, rel=1e-6)


def test_lipschitz_zeta_rate_is_the_derivative_along_s():
    """d zeta/dt = (d zeta / d s_I) s, by finite differences, inside and outside the layer."""
    kappa1, lambda1, mu, nu, eps = 8.0, 10.0, 0.6, 1.4, 5e-5
    for s_i in (-3e-4, -2e-5, 0.0, 1e-6, 4e-5, 2e-3):
        s = 0.37
        h = 1e-9 if abs(s_i) > 0 else 1e-10
        zeta_plus = lipschitz_zeta(s_i + h, s, kappa1, lambda1, mu, nu, eps)[0]
        zeta_minus = lipschitz_zeta(s_i - h, s, kappa1, lambda1, mu, nu, eps)[0]
        rate = lipschitz_zeta(s_i, s, kappa1, lambda1, mu, nu, eps)[1]
        assert rate == pytest.approx((zeta_plus - zeta_minus) / (2 * h) * s, rel=1e-5)
    # Outside the layer it is the paper's zeta.
    s_i = 3e-3
    paper = -kappa1 * s_i**mu - lambda1 * s_i**nu
    assert lipschitz_zeta(s_i, 0.0, kappa1, lambda1, mu, nu, eps)[0] == pytest.approx(paper)


def _integral_run(zeta_rate: str) -> u.SimulationResult:
    return u.run_scenario("paper-4.3", controller="integral", duration=3.0, zeta_rate=zeta_rate)


def test_the_paper_zeta_chatters_before_the_fault_and_the_lipschitz_one_does_not():
    """paper-4.3, 1-3 s: worst window > 2 000 N m/s with the paper's zeta, < 500 with the fix.

    Same E1 to 1 %: the fix removes the chattering, not the tracking.
    """
    old, new = _integral_run("smoothed"), _integral_run("lipschitz")
    assert old.metrics["chattering_worst_1s"] > 2000.0
    assert new.metrics["chattering_worst_1s"] < 500.0
    assert new.metrics["E1"] == pytest.approx(old.metrics["E1"], rel=0.01)
    assert u.IntegralPPTSMC(u.paper_leg()).zeta_rate == "lipschitz"


def test_the_cause_is_zeta_flipping_with_s_i(paper_leg):
    """In steady state s_I crosses 0 many times a second; the paper's zeta jumps there.

    A closed form: across s_I = +-x the paper's zeta changes by 2 kappa1 x^mu (+ ...); the
    Lipschitz zeta, for x << eps, by 2 kappa1 mu eps^(mu-1) x: the ratio (x/eps)^(mu-1)/mu
    grows without bound as x -> 0 (the paper's zeta has an infinite gain on s_I there).
    """
    kappa1, lambda1, mu, nu, eps = 8.0, 10.0, 0.6, 1.4, 5e-5
    for x in (2e-6, 2e-8, 2e-10):
        paper_jump = 2 * (kappa1 * x**mu + lambda1 * x**nu)
        fixed_jump = (lipschitz_zeta(-x, 0.0, kappa1, lambda1, mu, nu, eps)[0]
                      - lipschitz_zeta(x, 0.0, kappa1, lambda1, mu, nu, eps)[0])
        assert fixed_jump == pytest.approx(2 * kappa1 * mu * eps ** (mu - 1) * x, rel=0.01)
        assert paper_jump / fixed_jump == pytest.approx((x / eps) ** (mu - 1) / mu, rel=0.01)
    assert math.isfinite(fixed_jump)


def test_table2_notes_hold_the_worst_window():
    """Table 2's Markdown names each controller's average and worst-window chattering."""
    from types import SimpleNamespace

    from uwrctl_pin.results.folders import table2_markdown

    metrics = {"E1": 0.01, "E2": 1e-4, "T0": 1.0, "chattering": 1666.0,
               "chattering_worst_1s": 3681.0}
    table = table2_markdown({"integral": SimpleNamespace(metrics=metrics)})
    assert "worst 1 s window" in table
    assert "Integral PPTSMC 1666 / 3681" in table


@pytest.mark.parametrize("name", ["paper-4.1-water", "paper-4.3-water"])
def test_the_water_variants_as_bundled_meet_the_target(name):
    """Issue 26's target on the water variants as shipped: worst 1 s window <= 500 N m/s for
    both PPTSMC, E1 and E2 within 5 % of the paper's sgn form's, over the whole 20 s run.

    The files set tanh of width 0.05 (docs/claims.md item 4): in water Lambda_hat grows and
    the sgn term flips it every tick in bursts; on paper-4.3-water that form exceeds the
    target late in the run (after ~14 s), so the setting, not the scenario, is what meets it.
    """
    import dataclasses

    bundled = u.load_scenario(name)
    assert (bundled.switching, bundled.boundary_width) == ("tanh", 0.05)
    paper_law = dataclasses.replace(bundled, switching="sign")
    worst_sign = []
    for law in ("nonsingular", "integral"):
        mine = u.run_scenario(bundled, controller=law).metrics
        sign = u.run_scenario(paper_law, controller=law).metrics
        assert mine["completed"] and not mine["bound_violated"], law
        assert mine["chattering_worst_1s"] <= 500.0, law
        assert mine["E1"] == pytest.approx(sign["E1"], rel=0.05), law
        assert mine["E2"] == pytest.approx(sign["E2"], rel=0.05), law
        worst_sign.append(sign["chattering_worst_1s"])
    if name == "paper-4.3-water":
        assert min(worst_sign) > 500.0
