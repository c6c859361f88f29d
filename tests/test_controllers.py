"""One control tick of each controller against the paper's equations, written out by hand.

Every reference here is computed with numpy from ``leg.mass_matrix``, ``leg.bias_torque``,
the surface (10) with its exact Psi, the memberships (45) and the previous controller state:
(17)-(21) for the nonsingular PPTSMC, (35)-(39) with s_f = s_I for the integral PPTSMC,
(47)(48) for ASMC and (49)(50) with the docs/paper-errata.md surface and equivalent control
for AFTSMC.
Gains are set away from the paper's values, and from each other, so that a swapped gain
cannot go unnoticed.
"""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

import uwrctl_pin
from uwrctl_pin import (
    BoundViolationError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    UwrctlError,
)
from uwrctl_pin.control import (
    AFTSMC,
    ASMC,
    CONTROLLERS,
    AFTSMCGains,
    ASMCGains,
    IntegralGains,
    IntegralPPTSMC,
    NonsingularGains,
    NonsingularPPTSMC,
    make_controller,
)
from uwrctl_pin.control.fuzzy import IT2FNN

ALL = [NonsingularPPTSMC, IntegralPPTSMC, ASMC, AFTSMC]
PPT = [NonsingularPPTSMC, IntegralPPTSMC]

# Distinct, non-default gains.
NS_GAINS = dict(alpha=60.0, k1=1.3, k2=0.8, mu=0.55, nu=1.35, kappa=25.0, lam=4.0,
                gamma1=0.7, gamma2=0.3, delta1=0.2, delta2=0.9)
INT_GAINS = dict(alpha=60.0, k1=1.3, k2=0.8, mu=0.55, nu=1.35, kappa1=7.0, kappa2=35.0,
                 lambda1=9.0, lambda2=11.0, gamma1=0.7, gamma2=0.3, delta1=0.2, delta2=0.9)
ASMC_GAINS = dict(k3=8.0, k4=12.0, gamma3=1.7, gamma4=0.3, lambda_L=2.5)
AFT_GAINS = dict(k5=11.0, k6=30.0, gamma5=1.6, gamma6=0.25, lambda_T=20.0, mu_T=1.7,
                 nu_T=1.85, kappa_T=0.7)
GAINS = {NonsingularPPTSMC: NS_GAINS, IntegralPPTSMC: INT_GAINS, ASMC: ASMC_GAINS,
         AFTSMC: AFT_GAINS}

DT = 0.01  # large, so that one tick of the adaptive laws is clearly visible


# ------------------------------------------------------------------------ by-hand helpers


def sig(x, k):
    """sig^k(x) = |x|^k sgn(x)."""
    return np.abs(x) ** k * np.sign(x)


def bound(t):
    """(46) with b1 = 3, b2 = 1, b3 = 0.01: a(t), da/dt."""
    return np.full(2, 3.0 * np.exp(-t) + 0.01), np.full(2, -3.0 * np.exp(-t))


def surface(e, de, a, da, k1, k2, alpha):
    """(10) and the exact Psi (docs/paper-errata.md), for e != 0."""
    L = np.log(np.abs(e) / a)
    sg = np.tanh(0.5 * alpha * e)
    dsg = 0.5 * alpha * (1.0 - sg**2)
    s = -k1 * sg / L + k2 * de
    psi = -k1 / L * (dsg * de - sg * (de / e - da / a) / L)
    return s, psi


def phi_45(q, v):
    """(5)-(7) with the rules (45), plain products of Gaussians (p = 2)."""
    x = np.concatenate([q, v])
    c = np.array([[4, 4, 4, 4], [4, 4, -4, -4], [-4, -4, 4, 4], [-4, -4, -4, -4]], float)
    f_lo = np.prod(np.exp(-((x - c) ** 2) / 2.0), axis=1)
    f_up = np.prod(np.exp(-((x - c) ** 2) / 4.0), axis=1)
    return (f_lo + f_up) / np.sum(f_lo + f_up)


def reference(t):
    """Sect. 4.1's reference with analytic rates."""
    pi = np.pi
    q_d = np.array([pi / 20 * np.sin(pi * t) + pi / 10, pi / 15 * np.sin(pi * t)])
    v_d = np.array([pi**2 / 20 * np.cos(pi * t), pi**2 / 15 * np.cos(pi * t)])
    a_d = np.array([-(pi**3) / 20 * np.sin(pi * t), -(pi**3) / 15 * np.sin(pi * t)])
    return q_d, v_d, a_d


# A fixed sequence of measured states (open loop): tick k is at t = k DT.
OFFSETS = [
    (np.array([0.45, -0.30]), np.array([0.20, -0.50])),
    (np.array([0.40, -0.25]), np.array([-0.30, 0.60])),
    (np.array([-0.35, 0.20]), np.array([0.70, 0.10])),
    (np.array([0.15, 0.33]), np.array([-0.40, -0.90])),
]


def tick_inputs(k):
    """(t, q, v, q_d, v_d, a_d) of tick k."""
    t = k * DT
    q_d, v_d, a_d = reference(t)
    e, de = OFFSETS[k % len(OFFSETS)]
    return t, q_d + e, v_d + de, q_d, v_d, a_d


def started(cls, leg, ticks=0, dt=DT, **kwargs):
    """A controller reset at t = 0 and advanced by ``ticks`` ticks of the fixed sequence."""
    options = dict(GAINS[cls])
    options.update(kwargs)
    ctrl = cls(leg, **options)
    _, q, v, q_d, v_d, _ = tick_inputs(0)
    ctrl.reset(0.0, q, v, q_d, v_d)
    for k in range(ticks):
        t, q, v, q_d, v_d, a_d = tick_inputs(k)
        ctrl.update(t, q, v, q_d, v_d, a_d, dt)
    return ctrl


# ------------------------------------------------------------------------ adaptive laws


def test_nonsingular_adaptive_laws_20_21(paper_leg):
    """W1 = W0 + dt g1 (phi s^T - d1 W0), Lambda1 = Lambda0 + dt g2 (||s||_1 - d2 Lambda0)."""
    g = NS_GAINS
    ctrl = started(NonsingularPPTSMC, paper_leg, ticks=2)
    before = ctrl.state
    assert np.all(before["W_hat"] != 0) and before["Lambda_hat"] > 0
    t, q, v, q_d, v_d, a_d = tick_inputs(2)
    ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    diag, after = ctrl.diagnostics, ctrl.state
    # the diagnostics are the tick's own phi and s, checked by hand
    a, da = bound(t)
    s, _ = surface(q - q_d, v - v_d, a, da, g["k1"], g["k2"], g["alpha"])
    np.testing.assert_allclose(diag["s"], s, rtol=1e-12)
    np.testing.assert_allclose(diag["phi"], phi_45(q, v), rtol=1e-12)
    W0, L0 = before["W_hat"], before["Lambda_hat"]
    W1 = W0 + DT * g["gamma1"] * (np.outer(diag["phi"], diag["s"]) - g["delta1"] * W0)
    L1 = L0 + DT * g["gamma2"] * (np.sum(np.abs(diag["s"])) - g["delta2"] * L0)
    np.testing.assert_allclose(after["W_hat"], W1, rtol=1e-13)
    assert after["Lambda_hat"] == pytest.approx(L1, rel=1e-13)
    assert after["W_hat"].shape == (4, 2)


def test_integral_adaptive_laws_38_39(paper_leg):
    """(38)(39) on s - zeta, and s_I advances by s dt (33) (the paper's zeta: "smoothed")."""
    g = INT_GAINS
    ctrl = started(IntegralPPTSMC, paper_leg, ticks=2, zeta_rate="smoothed")
    before = ctrl.state
    assert np.all(before["W_hat"] != 0) and before["Lambda_hat"] > 0
    assert np.all(before["s_I"] != 0)
    t, q, v, q_d, v_d, a_d = tick_inputs(2)
    ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    diag, after = ctrl.diagnostics, ctrl.state
    s_I0 = before["s_I"]
    zeta = -g["kappa1"] * sig(s_I0, g["mu"]) - g["lambda1"] * sig(s_I0, g["nu"])
    np.testing.assert_allclose(diag["zeta"], zeta, rtol=1e-13)
    np.testing.assert_allclose(diag["s_minus_zeta"], diag["s"] - zeta, rtol=1e-13)
    np.testing.assert_allclose(diag["phi"], phi_45(q, v), rtol=1e-12)
    r = diag["s"] - diag["zeta"]
    W0, L0 = before["W_hat"], before["Lambda_hat"]
    W1 = W0 + DT * g["gamma1"] * (np.outer(diag["phi"], r) - g["delta1"] * W0)
    L1 = L0 + DT * g["gamma2"] * (np.sum(np.abs(r)) - g["delta2"] * L0)
    np.testing.assert_allclose(after["W_hat"], W1, rtol=1e-13)
    assert after["Lambda_hat"] == pytest.approx(L1, rel=1e-13)
    np.testing.assert_allclose(after["s_I"], s_I0 + DT * diag["s"], rtol=1e-14)


def test_integral_held_keeps_s_I_and_zeta_and_drops_zeta_rate(paper_leg):
    """hold_integral: s_I (33) and zeta stand still; (36) loses only its d(zeta)/dt term.

    Two controllers in the same state, one held: the held one's s_I is unchanged by the
    tick, its zeta is zeta(s_I), and its torque is the other's less M d(zeta)/dt / k2
    (d(zeta)/dt the exact rate of the Lipschitz zeta along d s_I/dt = s), to 1e-9.
    """
    from uwrctl_pin.control.law_kernels import lipschitz_zeta

    g = INT_GAINS
    held, free = (started(IntegralPPTSMC, paper_leg, ticks=2) for _ in range(2))
    held.hold_integral(True)
    assert held.integral_held and not free.integral_held
    before = held.state
    np.testing.assert_array_equal(before["s_I"], free.state["s_I"])
    t, q, v, q_d, v_d, a_d = tick_inputs(2)
    tau_held = held.update(t, q, v, q_d, v_d, a_d, DT).copy()
    tau_free = free.update(t, q, v, q_d, v_d, a_d, DT).copy()
    np.testing.assert_array_equal(held.state["s_I"], before["s_I"])
    np.testing.assert_allclose(free.state["s_I"], before["s_I"] + DT * free.diagnostics["s"],
                               rtol=1e-14)
    s = held.diagnostics["s"]
    rates = np.array([lipschitz_zeta(si, x, g["kappa1"], g["lambda1"], g["mu"], g["nu"],
                                     held.zeta_epsilon)[1] for si, x in zip(before["s_I"], s,
                                                                             strict=True)])
    zetas = np.array([lipschitz_zeta(si, x, g["kappa1"], g["lambda1"], g["mu"], g["nu"],
                                     held.zeta_epsilon)[0] for si, x in zip(before["s_I"], s,
                                                                            strict=True)])
    np.testing.assert_allclose(held.diagnostics["zeta"], zetas, rtol=1e-13)
    assert np.all(rates != 0)
    M = paper_leg.mass_matrix(q)
    np.testing.assert_allclose(tau_free - tau_held, M @ rates / g["k2"], rtol=1e-9, atol=1e-9)
    held.hold_integral(False)
    assert not held.integral_held


def test_asmc_adaptive_law_48(paper_leg):
    """D1 = D0 + dt (g3 s_L^T sign(s_L) - g4 D0), s_L = k3 e + k4 de."""
    g = ASMC_GAINS
    ctrl = started(ASMC, paper_leg, ticks=2)
    D0 = ctrl.state["D_hat"]
    assert D0 > 0
    t, q, v, q_d, v_d, a_d = tick_inputs(2)
    ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    s_L = g["k3"] * (q - q_d) + g["k4"] * (v - v_d)
    np.testing.assert_allclose(ctrl.diagnostics["s"], s_L, rtol=1e-13)
    D1 = D0 + DT * (g["gamma3"] * s_L @ np.sign(s_L) - g["gamma4"] * D0)
    assert ctrl.state["D_hat"] == pytest.approx(D1, rel=1e-13)


def test_aftsmc_adaptive_law_50(paper_leg):
    """D1 = D0 + dt (g5 s_T^T sign(s_T) - g6 D0), s_T = e + k6 sig^nuT(e) + k5 sig^muT(de)."""
    g = AFT_GAINS
    ctrl = started(AFTSMC, paper_leg, ticks=2)
    D0 = ctrl.state["D_hat"]
    assert D0 > 0
    t, q, v, q_d, v_d, a_d = tick_inputs(2)
    ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    e, de = q - q_d, v - v_d
    s_T = e + g["k6"] * sig(e, g["nu_T"]) + g["k5"] * sig(de, g["mu_T"])
    np.testing.assert_allclose(ctrl.diagnostics["s"], s_T, rtol=1e-13)
    D1 = D0 + DT * (g["gamma5"] * s_T @ np.sign(s_T) - g["gamma6"] * D0)
    assert ctrl.state["D_hat"] == pytest.approx(D1, rel=1e-13)


# ------------------------------------------------------------------------ torques by hand


@pytest.mark.parametrize("ticks", [0, 3])
def test_nonsingular_torque_18_19(paper_leg, ticks):
    """tau = C qd + g + M (qdd_d - (Psi + kappa sig^mu(s) + lam sig^nu(s))/k2)
    - M (W^T phi + Lambda sgn(s))."""
    g = NS_GAINS
    ctrl = started(NonsingularPPTSMC, paper_leg, ticks=ticks)
    W0, L0 = ctrl.state["W_hat"], ctrl.state["Lambda_hat"]
    t, q, v, q_d, v_d, a_d = tick_inputs(ticks)
    tau = ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    M, b = paper_leg.mass_matrix(q), paper_leg.bias_torque(q, v)
    a, da = bound(t)
    s, psi = surface(q - q_d, v - v_d, a, da, g["k1"], g["k2"], g["alpha"])
    tau_n = b + M @ (a_d - (psi + g["kappa"] * sig(s, g["mu"]) + g["lam"] * sig(s, g["nu"]))
                     / g["k2"])
    tau_d = -M @ (W0.T @ phi_45(q, v) + L0 * np.sign(s))
    diag = ctrl.diagnostics
    np.testing.assert_allclose(diag["psi"], psi, rtol=1e-11)
    np.testing.assert_allclose(diag["tau_n"], tau_n, rtol=1e-11)
    np.testing.assert_allclose(diag["tau_d"], tau_d, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(tau, tau_n + tau_d, rtol=1e-11)
    if ticks:
        assert np.linalg.norm(tau_d) > 1e-3  # the adaptive part is really in there


def _integral_reference(leg, ctrl_state, inputs, dzeta_of, g):
    t, q, v, q_d, v_d, a_d = inputs
    M, b = leg.mass_matrix(q), leg.bias_torque(q, v)
    a, da = bound(t)
    s, psi = surface(q - q_d, v - v_d, a, da, g["k1"], g["k2"], g["alpha"])
    s_I = ctrl_state["s_I"]

    def zeta_of(x):
        return -g["kappa1"] * sig(x, g["mu"]) - g["lambda1"] * sig(x, g["nu"])

    zeta = zeta_of(s_I)
    dzeta = dzeta_of(zeta_of, s_I, s)
    r = s - zeta
    tau_n = b + M @ (a_d + (dzeta - s_I - psi - g["kappa2"] * sig(r, g["mu"])
                            - g["lambda2"] * sig(r, g["nu"])) / g["k2"])
    tau_d = -M @ (ctrl_state["W_hat"].T @ phi_45(q, v) + ctrl_state["Lambda_hat"] * np.sign(r))
    return tau_n, tau_d


@pytest.mark.parametrize("ticks", [0, 3])
def test_integral_torque_36_37_secant(paper_leg, ticks):
    """(36)(37) with s_f = s_I and d(zeta)/dt = (zeta(s_I + s dt) - zeta(s_I)) / dt."""
    ctrl = started(IntegralPPTSMC, paper_leg, ticks=ticks, zeta_rate="secant")
    assert ctrl.zeta_rate == "secant"
    state = ctrl.state
    inputs = tick_inputs(ticks)
    tau = ctrl.update(*inputs, DT)
    tau_n, tau_d = _integral_reference(
        paper_leg, state, inputs, lambda z, s_I, s: (z(s_I + s * DT) - z(s_I)) / DT, INT_GAINS)
    diag = ctrl.diagnostics
    np.testing.assert_allclose(diag["tau_n"], tau_n, rtol=1e-11)
    np.testing.assert_allclose(diag["tau_d"], tau_d, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(tau, tau_n + tau_d, rtol=1e-11)


@pytest.mark.parametrize("ticks", [0, 3])
def test_integral_torque_36_37_smoothed(paper_leg, ticks):
    """'smoothed': d(zeta)/dt = -(k1 mu m^(mu-1) + l1 nu m^(nu-1)) s, m = max(|s_I|, eps)."""
    eps = 1e-3
    g = INT_GAINS
    ctrl = started(IntegralPPTSMC, paper_leg, ticks=ticks, zeta_rate="smoothed",
                   zeta_epsilon=eps)
    state = ctrl.state
    inputs = tick_inputs(ticks)
    tau = ctrl.update(*inputs, DT)

    def dzeta(_, s_I, s):
        m = np.maximum(np.abs(s_I), eps)
        return -(g["kappa1"] * g["mu"] * m ** (g["mu"] - 1)
                 + g["lambda1"] * g["nu"] * m ** (g["nu"] - 1)) * s

    tau_n, tau_d = _integral_reference(paper_leg, state, inputs, dzeta, g)
    np.testing.assert_allclose(ctrl.diagnostics["tau_n"], tau_n, rtol=1e-11)
    np.testing.assert_allclose(tau, tau_n + tau_d, rtol=1e-11)


@pytest.mark.parametrize("ticks", [0, 3])
def test_asmc_torque_47(paper_leg, ticks):
    """tau = C qd + g + M (qdd_d - (k3/k4) de - D sign(s_L) - lambda_L s_L)."""
    g = ASMC_GAINS
    ctrl = started(ASMC, paper_leg, ticks=ticks)
    D0 = ctrl.state["D_hat"]
    t, q, v, q_d, v_d, a_d = tick_inputs(ticks)
    tau = ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    M, b = paper_leg.mass_matrix(q), paper_leg.bias_torque(q, v)
    e, de = q - q_d, v - v_d
    s_L = g["k3"] * e + g["k4"] * de
    expected = b + M @ (a_d - g["k3"] / g["k4"] * de - D0 * np.sign(s_L) - g["lambda_L"] * s_L)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    diag = ctrl.diagnostics
    np.testing.assert_allclose(diag["tau_d"], -M @ (D0 * np.sign(s_L)), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(diag["tau_n"] + diag["tau_d"], tau, rtol=1e-14)


@pytest.mark.parametrize("ticks", [0, 3])
def test_aftsmc_torque_49(paper_leg, ticks):
    """(49) with s_T = e + k6 sig^nuT(e) + k5 sig^muT(de) and the equivalent control
    -(1/(k5 muT)) sig^(2-muT)(de) (1 + k6 nuT |e|^(nuT-1)) (docs/paper-errata.md)."""
    g = AFT_GAINS
    ctrl = started(AFTSMC, paper_leg, ticks=ticks)
    D0 = ctrl.state["D_hat"]
    t, q, v, q_d, v_d, a_d = tick_inputs(ticks)
    tau = ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    M, b = paper_leg.mass_matrix(q), paper_leg.bias_torque(q, v)
    e, de = q - q_d, v - v_d
    s_T = e + g["k6"] * sig(e, g["nu_T"]) + g["k5"] * sig(de, g["mu_T"])
    equivalent = -(1.0 / (g["k5"] * g["mu_T"])) * sig(de, 2.0 - g["mu_T"]) * (
        1.0 + g["k6"] * g["nu_T"] * np.abs(e) ** (g["nu_T"] - 1.0))
    expected = (b + M @ (a_d + equivalent)
                - M @ (D0 * np.sign(s_T) + g["lambda_T"] * sig(s_T, g["kappa_T"])))
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    np.testing.assert_allclose(ctrl.diagnostics["tau_n"] + ctrl.diagnostics["tau_d"], tau,
                               rtol=1e-14)


# ------------------------------------------------------------------------ the designs


def _accel(leg, q, v, tau, a_d):
    """The tracking-error acceleration of the nominal plant under tau."""
    return leg.forward_dynamics(q, v, tau) - a_d


def test_nonsingular_nominal_part_gives_the_reaching_law(paper_leg):
    """Under tau_n alone, ds/dt = Psi + k2 edd = -(kappa sig^mu(s) + lam sig^nu(s))."""
    g = NS_GAINS
    for k in range(4):
        ctrl = started(NonsingularPPTSMC, paper_leg, ticks=k)
        t, q, v, q_d, v_d, a_d = tick_inputs(k)
        ctrl.update(t, q, v, q_d, v_d, a_d, DT)
        d = ctrl.diagnostics
        ds = d["psi"] + g["k2"] * _accel(paper_leg, q, v, d["tau_n"], a_d)
        target = -(g["kappa"] * sig(d["s"], g["mu"]) + g["lam"] * sig(d["s"], g["nu"]))
        np.testing.assert_allclose(ds, target, rtol=1e-9, atol=1e-9)


def test_aftsmc_equivalent_control_makes_the_surface_stationary(paper_leg):
    """Under M (qdd_d + equivalent) + C qd + g, ds_T/dt = 0 (docs/paper-errata.md's correction)."""
    g = AFT_GAINS
    ctrl = started(AFTSMC, paper_leg)
    for k in range(4):
        t, q, v, q_d, v_d, a_d = tick_inputs(k)
        ctrl.update(t, q, v, q_d, v_d, a_d, DT)
        e, de = q - q_d, v - v_d
        edd = _accel(paper_leg, q, v, ctrl.diagnostics["tau_n"], a_d)
        ds_T = (de + g["k6"] * g["nu_T"] * np.abs(e) ** (g["nu_T"] - 1) * de
                + g["k5"] * g["mu_T"] * np.abs(de) ** (g["mu_T"] - 1) * edd)
        np.testing.assert_allclose(ds_T, 0.0, atol=1e-9)


def test_asmc_nominal_part_gives_a_linear_reaching_law(paper_leg):
    """Under tau_n, ds_L/dt = k3 de + k4 edd = -k4 lambda_L s_L."""
    g = ASMC_GAINS
    ctrl = started(ASMC, paper_leg)
    for k in range(4):
        t, q, v, q_d, v_d, a_d = tick_inputs(k)
        ctrl.update(t, q, v, q_d, v_d, a_d, DT)
        d = ctrl.diagnostics
        ds = g["k3"] * (v - v_d) + g["k4"] * _accel(paper_leg, q, v, d["tau_n"], a_d)
        np.testing.assert_allclose(ds, -g["k4"] * g["lambda_L"] * d["s"], rtol=1e-9, atol=1e-9)


def _dzeta_used(leg, ctrl, inputs, state, g):
    """d(zeta)/dt that the controller used, recovered from its tau_n and (36)."""
    t, q, v, q_d, v_d, a_d = inputs
    d = ctrl.diagnostics
    M, b = leg.mass_matrix(q), leg.bias_torque(q, v)
    acc = np.linalg.solve(M, d["tau_n"] - b)
    r = d["s_minus_zeta"]
    return (g["k2"] * (acc - a_d) + state["s_I"] + d["psi"] + g["kappa2"] * sig(r, g["mu"])
            + g["lambda2"] * sig(r, g["nu"]))


def test_integral_nominal_part_gives_the_virtual_reaching_law(paper_leg):
    """Under tau_n, d(s - zeta)/dt = -s_I - kappa2 sig^mu(r) - lambda2 sig^nu(r)."""
    g = INT_GAINS
    for zeta_rate in ("secant", "smoothed"):
        for k in (0, 3):
            ctrl = started(IntegralPPTSMC, paper_leg, ticks=k, zeta_rate=zeta_rate)
            state = ctrl.state
            inputs = tick_inputs(k)
            t, q, v, q_d, v_d, a_d = inputs
            ctrl.update(*inputs, DT)
            d = ctrl.diagnostics
            ds = d["psi"] + g["k2"] * _accel(paper_leg, q, v, d["tau_n"], a_d)
            dzeta = _dzeta_used(paper_leg, ctrl, inputs, state, g)
            r = d["s_minus_zeta"]
            target = -state["s_I"] - g["kappa2"] * sig(r, g["mu"]) - g["lambda2"] * sig(r, g["nu"])
            np.testing.assert_allclose(ds - dzeta, target, rtol=1e-8, atol=1e-8)


# ------------------------------------------------------------------------ d(zeta)/dt


@pytest.mark.parametrize("dt", [1e-2, 1e-3, 1e-6, 1e-9])
def test_secant_zeta_rate_is_finite_at_zero(paper_leg, dt):
    """At s_I = 0 (every run's start) the secant rate is finite, = zeta(s dt)/dt."""
    g = INT_GAINS
    ctrl = started(IntegralPPTSMC, paper_leg, zeta_rate="secant")
    state = ctrl.state
    np.testing.assert_array_equal(state["s_I"], 0.0)
    inputs = tick_inputs(0)
    tau = ctrl.update(*inputs, dt)
    assert np.all(np.isfinite(tau))
    s = ctrl.diagnostics["s"]
    expected = (-g["kappa1"] * sig(s * dt, g["mu"]) - g["lambda1"] * sig(s * dt, g["nu"])) / dt
    np.testing.assert_allclose(_dzeta_used(paper_leg, ctrl, inputs, state, g), expected,
                               rtol=1e-7)


def test_secant_zeta_rate_approaches_the_analytic_rate(paper_leg):
    """Away from s_I = 0 the secant rate -> -(k1 mu |s_I|^(mu-1) + l1 nu |s_I|^(nu-1)) s
    as dt -> 0, at first order in dt."""
    g = INT_GAINS
    warm = 12
    errors = []
    for dt in (1e-2, 1e-3, 1e-4, 1e-5):
        ctrl = started(IntegralPPTSMC, paper_leg, ticks=warm,  # warm-up at DT: same s_I
                       zeta_rate="secant")
        state = ctrl.state
        assert np.all(np.abs(state["s_I"]) > 0.01)
        inputs = tick_inputs(warm)
        ctrl.update(*inputs, dt)
        s, s_I = ctrl.diagnostics["s"], state["s_I"]
        analytic = -(g["kappa1"] * g["mu"] * np.abs(s_I) ** (g["mu"] - 1)
                     + g["lambda1"] * g["nu"] * np.abs(s_I) ** (g["nu"] - 1)) * s
        used = _dzeta_used(paper_leg, ctrl, inputs, state, g)
        errors.append(np.max(np.abs(used - analytic) / np.abs(analytic)))
    errors = np.array(errors)
    assert errors[-1] < 1e-3
    ratios = errors[1:] / errors[:-1]
    assert np.all((ratios > 0.05) & (ratios < 0.2)), ratios  # ~ 10x per decade: first order


def test_smoothed_differs_from_analytic_only_near_zero(paper_leg):
    """'smoothed' is the analytic rate where |s_I| >= eps and is floored below it."""
    g = INT_GAINS
    eps = 1e-3

    def analytic(s_I, s, floor=0.0):
        m = np.maximum(np.abs(s_I), floor)
        return -(g["kappa1"] * g["mu"] * m ** (g["mu"] - 1)
                 + g["lambda1"] * g["nu"] * m ** (g["nu"] - 1)) * s

    # away from 0
    ctrl = started(IntegralPPTSMC, paper_leg, ticks=12, zeta_rate="smoothed", zeta_epsilon=eps)
    state = ctrl.state
    assert np.all(np.abs(state["s_I"]) > eps)
    inputs = tick_inputs(12)
    ctrl.update(*inputs, DT)
    used = _dzeta_used(paper_leg, ctrl, inputs, state, g)
    np.testing.assert_allclose(used, analytic(state["s_I"], ctrl.diagnostics["s"]), rtol=1e-9)
    # at 0: the floor, and there it differs from the secant rate
    smoothed = started(IntegralPPTSMC, paper_leg, zeta_rate="smoothed", zeta_epsilon=eps)
    secant = started(IntegralPPTSMC, paper_leg)
    inputs = tick_inputs(0)
    tau_smoothed = smoothed.update(*inputs, DT)
    tau_secant = secant.update(*inputs, DT)
    zero = {"s_I": np.zeros(2)}
    used = _dzeta_used(paper_leg, smoothed, inputs, zero, g)
    np.testing.assert_allclose(used, analytic(0.0, smoothed.diagnostics["s"], eps), rtol=1e-9)
    assert np.all(np.isfinite(tau_smoothed))
    assert np.max(np.abs(tau_smoothed - tau_secant)) > 1.0


def test_smoothed_and_secant_agree_away_from_zero_for_small_dt(paper_leg):
    """With |s_I| >> eps and dt -> 0 the two d(zeta)/dt treatments give the same torque."""
    kw = dict(ticks=12)
    secant = started(IntegralPPTSMC, paper_leg, **kw)
    smoothed = started(IntegralPPTSMC, paper_leg, zeta_rate="smoothed", zeta_epsilon=1e-6, **kw)
    inputs = tick_inputs(12)
    a = secant.update(*inputs, 1e-7)
    b = smoothed.update(*inputs, 1e-7)
    np.testing.assert_allclose(a, b, rtol=1e-5)


# ------------------------------------------------------------------------ switching


def _state_with_switched_value(cls, ctrl, target):
    """(t, q, v, q_d, v_d, a_d) of tick 3 with joint 0's switched variable set to target."""
    t, q, v, q_d, v_d, a_d = tick_inputs(3)
    e, de = q - q_d, (v - v_d).copy()
    g = GAINS[cls]
    if cls is ASMC:
        de[0] = (target - g["k3"] * e[0]) / g["k4"]
    elif cls is AFTSMC:
        rest = (target - e[0] - g["k6"] * sig(e[0], g["nu_T"])) / g["k5"]
        de[0] = sig(rest, 1.0 / g["mu_T"])
    else:
        a, da = bound(t)
        s, _ = surface(e, de, a, da, g["k1"], g["k2"], g["alpha"])
        first = s[0] - g["k2"] * de[0]
        offset = 0.0
        if cls is IntegralPPTSMC:
            s_I = ctrl.state["s_I"][0]
            offset = -g["kappa1"] * sig(s_I, g["mu"]) - g["lambda1"] * sig(s_I, g["nu"])
        de[0] = (target + offset - first) / g["k2"]
    return t, q, v_d + de, q_d, v_d, a_d


def _jump(cls, leg, switching, delta):
    taus = []
    for target in (delta, -delta):
        ctrl = started(cls, leg, ticks=3, switching=switching, boundary_width=0.05)
        estimate = ctrl.state.get("Lambda_hat", ctrl.state.get("D_hat"))
        inputs = _state_with_switched_value(cls, ctrl, target)
        taus.append(ctrl.update(*inputs, DT))
        switched = ctrl.diagnostics.get("s_minus_zeta", ctrl.diagnostics["s"])[0]
        assert switched == pytest.approx(target, abs=1e-13 + 1e-3 * delta)
    M = leg.mass_matrix(inputs[1])
    return np.linalg.norm(taus[0] - taus[1]), 2 * estimate * np.linalg.norm(M[:, 0])


@pytest.mark.parametrize("cls", ALL)
def test_switching_sign_jumps_tanh_and_sat_do_not(paper_leg, cls):
    """Across a zero of the switched variable, sgn makes tau jump by 2 Lambda M e_i;
    the tanh and sat boundary layers make the change vanish with the change in s."""
    delta = 1e-12
    jump_sign, expected = _jump(cls, paper_leg, "sign", delta)
    assert expected > 1e-3
    assert jump_sign == pytest.approx(expected, rel=1e-3)
    for switching in ("tanh", "sat"):
        jump, _ = _jump(cls, paper_leg, switching, delta)
        assert jump < 1e-2 * jump_sign, (switching, jump, jump_sign)
        wider, _ = _jump(cls, paper_leg, switching, 1e-6)
        assert jump < wider  # the change shrinks with the change in s


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("switching", ["tanh", "sat"])
def test_boundary_layer_values(paper_leg, cls, switching):
    """tanh(s/w) and sat(s/w) replace sgn(s) in the switching term."""
    width = 0.2
    ctrl = started(cls, paper_leg, ticks=3, switching=switching, boundary_width=width)
    sgn_ctrl = started(cls, paper_leg, ticks=3)
    est = ctrl.state.get("Lambda_hat", ctrl.state.get("D_hat"))
    inputs = tick_inputs(3)
    ctrl.update(*inputs, DT)
    sgn_ctrl.update(*inputs, DT)
    d, d_sgn = ctrl.diagnostics, sgn_ctrl.diagnostics
    x = d.get("s_minus_zeta", d["s"])
    layer = np.tanh(x / width) if switching == "tanh" else np.clip(x / width, -1, 1)
    M = paper_leg.mass_matrix(inputs[1])
    np.testing.assert_allclose(d["tau"] - d_sgn["tau"], -M @ (est * (layer - np.sign(x))),
                               rtol=1e-9, atol=1e-11)


# ------------------------------------------------------------------------ reset, Assumption 5


@pytest.mark.parametrize("cls", PPT)
@pytest.mark.parametrize("joint, error", [(0, 3.01), (1, -3.01), (0, 3.5), (1, 10.0)])
def test_reset_checks_assumption_5(paper_leg, cls, joint, error):
    """|e_i(0)| >= a_i(0) = 3.01: BoundViolationError naming the joint."""
    ctrl = cls(paper_leg)
    q_d, v_d, _ = reference(0.0)
    q = q_d.copy()
    q[joint] += error
    with pytest.raises(BoundViolationError) as info:
        ctrl.reset(0.0, q, v_d, q_d, v_d)
    name = paper_leg.joint_names[joint]
    assert info.value.joint == name
    assert info.value.bound == pytest.approx(3.01)
    assert info.value.error == pytest.approx(abs(error), rel=1e-12)
    assert f"'{name}'" in str(info.value) and "Assumption 5" in str(info.value)
    ok = q_d.copy()
    ok[joint] += np.sign(error) * 3.0
    ctrl.reset(0.0, ok, v_d, q_d, v_d)  # just inside: accepted


@pytest.mark.parametrize("cls", [ASMC, AFTSMC])
def test_baselines_do_not_need_the_envelope(paper_leg, cls):
    """ASMC and AFTSMC only monitor a(t): a start outside it is allowed."""
    ctrl = cls(paper_leg)
    q_d, v_d, a_d = reference(0.0)
    ctrl.reset(0.0, q_d + 5.0, v_d, q_d, v_d)
    tau = ctrl.update(0.0, q_d + 5.0, v_d, q_d, v_d, a_d, 1e-3)
    assert np.all(np.isfinite(tau))
    assert ctrl.diagnostics["error_ratio"].max() > 1.0


@pytest.mark.parametrize("cls", PPT)
def test_update_outside_the_bound_raises_and_keeps_the_state(paper_leg, cls):
    """|e_i(t)| >= a_i(t) in update: BoundViolationError; no estimate advances."""
    ctrl = started(cls, paper_leg, ticks=2)
    before, ticks = ctrl.state, ctrl.ticks
    t = 5.0
    q_d, v_d, a_d = reference(t)
    a = 3.0 * np.exp(-t) + 0.01
    with pytest.raises(BoundViolationError) as info:
        ctrl.update(t, q_d + np.array([0.0, -1.01 * a]), v_d, q_d, v_d, a_d, DT)
    assert info.value.joint == "J2" and info.value.time == t
    assert info.value.bound == pytest.approx(a, rel=1e-12)
    after = ctrl.state
    assert ctrl.ticks == ticks
    for name, value in before.items():
        np.testing.assert_array_equal(after[name], value)


@pytest.mark.parametrize("cls", ALL)
def test_reset_clears_the_estimates(paper_leg, cls):
    """reset zeroes W, Lambda, s_I, D and the tick count."""
    ctrl = started(cls, paper_leg, ticks=3)
    assert ctrl.ticks == 3
    assert any(np.any(np.asarray(v) != 0) for v in ctrl.state.values())
    _, q, v, q_d, v_d, _ = tick_inputs(0)
    ctrl.reset(0.0, q, v, q_d, v_d)
    assert ctrl.ticks == 0
    for value in ctrl.state.values():
        np.testing.assert_array_equal(value, 0.0)
    # and the next tick is the first tick again
    fresh = started(cls, paper_leg)
    inputs = tick_inputs(0)
    np.testing.assert_array_equal(ctrl.update(*inputs, DT), fresh.update(*inputs, DT))


# ------------------------------------------------------------------------ input errors

UPDATE_ARGS = ["q", "v", "q_d", "v_d", "a_d"]


def _update_args():
    t, q, v, q_d, v_d, a_d = tick_inputs(1)
    return t, {"q": q, "v": v, "q_d": q_d, "v_d": v_d, "a_d": a_d}


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("name", UPDATE_ARGS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_update_input(paper_leg, cls, name, bad):
    """NaN/inf in any update array: NonFiniteError naming the array and the joint."""
    ctrl = started(cls, paper_leg, ticks=1)
    before = ctrl.state
    t, args = _update_args()
    args[name] = args[name].copy()
    args[name][1] = bad
    with pytest.raises(NonFiniteError) as info:
        ctrl.update(t, dt=DT, **args)
    message = str(info.value)
    assert message.startswith(f"{name} ") and "J2" in message
    assert isinstance(info.value, UwrctlError)
    for key, value in before.items():  # nothing advanced
        np.testing.assert_array_equal(ctrl.state[key], value)


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("t", [np.nan, np.inf])
def test_non_finite_time(paper_leg, cls, t):
    """A non-finite time is a NonFiniteError naming the time, in update and reset."""
    ctrl = started(cls, paper_leg)
    _, args = _update_args()
    with pytest.raises(NonFiniteError, match="time"):
        ctrl.update(t, dt=DT, **args)
    with pytest.raises(NonFiniteError, match="time"):
        ctrl.reset(t, args["q"], args["v"], args["q_d"], args["v_d"])


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("name", ["q0", "v0", "q_d0", "v_d0"])
def test_non_finite_reset_input(paper_leg, cls, name):
    """NaN in a reset array: NonFiniteError naming it."""
    _, args = _update_args()
    values = {"q0": args["q"], "v0": args["v"], "q_d0": args["q_d"], "v_d0": args["v_d"]}
    values[name] = np.array([np.nan, 0.0])
    with pytest.raises(NonFiniteError) as info:
        cls(paper_leg).reset(0.0, **values)
    assert str(info.value).startswith(f"{name} ") and "J1" in str(info.value)


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("name", UPDATE_ARGS)
@pytest.mark.parametrize("shape", [(3,), (1,), (2, 1), (1, 2), (0,)])
def test_update_shape_errors(paper_leg, cls, name, shape):
    """A wrong shape: ShapeError naming the array, the expected and the given shape."""
    ctrl = started(cls, paper_leg)
    t, args = _update_args()
    args[name] = np.zeros(shape)
    with pytest.raises(ShapeError) as info:
        ctrl.update(t, dt=DT, **args)
    assert str(info.value) == f"{name} must have shape (2,), got {shape}"


def test_scalar_input_shape_error_reports_the_given_shape(paper_leg):
    """A scalar q for a 2-joint leg: the message gives the shape passed, ()."""
    ctrl = started(NonsingularPPTSMC, paper_leg)
    t, args = _update_args()
    args["q"] = 0.5
    with pytest.raises(ShapeError) as info:
        ctrl.update(t, dt=DT, **args)
    assert str(info.value) == "q must have shape (2,), got ()"


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("name", ["q0", "v0", "q_d0", "v_d0"])
def test_reset_shape_errors(paper_leg, cls, name):
    """reset validates shapes too."""
    _, args = _update_args()
    values = {"q0": args["q"], "v0": args["v"], "q_d0": args["q_d"], "v_d0": args["v_d"]}
    values[name] = np.zeros(3)
    with pytest.raises(ShapeError, match=rf"{name} must have shape \(2,\), got \(3,\)"):
        cls(paper_leg).reset(0.0, **values)


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("dt", [0.0, -1e-3, np.nan, np.inf])
def test_bad_time_step(paper_leg, cls, dt):
    """dt must be positive and finite: ParameterError naming dt."""
    ctrl = started(cls, paper_leg)
    t, args = _update_args()
    with pytest.raises(ParameterError, match="dt"):
        ctrl.update(t, dt=dt, **args)


# ------------------------------------------------------------------------ gain validation

POSITIVE = {
    NonsingularPPTSMC: ["alpha", "k1", "k2", "gamma1", "gamma2", "delta1", "delta2", "kappa",
                        "lam"],
    IntegralPPTSMC: ["alpha", "k1", "k2", "gamma1", "gamma2", "delta1", "delta2", "kappa1",
                     "kappa2", "lambda1", "lambda2"],
    ASMC: ["k3", "k4", "gamma3", "gamma4", "lambda_L"],
    AFTSMC: ["k5", "k6", "gamma5", "gamma6", "lambda_T"],
}
POSITIVE_CASES = [(cls, name, value) for cls, names in POSITIVE.items() for name in names
                  for value in (0.0, -1.5)]


def _assert_names(info, *items):
    message = str(info.value)
    for item in items:
        assert str(item) in message, (item, message)
    assert isinstance(info.value, UwrctlError)


@pytest.mark.parametrize("cls, name, value", POSITIVE_CASES,
                         ids=[f"{c.__name__}-{n}-{v}" for c, n, v in POSITIVE_CASES])
def test_positive_gains(paper_leg, cls, name, value):
    """Every gain that must be > 0: ParameterError naming it and its value."""
    with pytest.raises(ParameterError) as info:
        cls(paper_leg, **{name: value})
    _assert_names(info, name, value)
    with pytest.raises(ParameterError) as info:
        cls.Gains(**{name: value})
    _assert_names(info, name, value)


@pytest.mark.parametrize("cls", PPT)
@pytest.mark.parametrize("name, value", [("mu", 0.0), ("mu", 1.0), ("mu", -0.2), ("mu", 1.5),
                                         ("nu", 1.0), ("nu", 0.5), ("nu", -2.0)])
def test_exponent_ranges_of_ppt(paper_leg, cls, name, value):
    """0 < mu < 1 and nu > 1."""
    with pytest.raises(ParameterError) as info:
        cls(paper_leg, **{name: value})
    _assert_names(info, name, value)


@pytest.mark.parametrize("overrides, named", [
    ({"mu_T": 1.0}, ["mu_T", 1.0]),
    ({"mu_T": 2.0}, ["mu_T", 2.0]),
    ({"mu_T": 0.5}, ["mu_T", 0.5]),
    ({"nu_T": 2.0}, ["nu_T", 2.0]),
    ({"nu_T": 2.5}, ["nu_T", 2.5]),
    ({"mu_T": 1.9, "nu_T": 1.8}, ["mu_T", "nu_T", 1.9, 1.8]),
    ({"mu_T": 1.85, "nu_T": 1.85}, ["mu_T", "nu_T", 1.85]),
    ({"kappa_T": 0.0}, ["kappa_T", 0.0]),
    ({"kappa_T": 1.0}, ["kappa_T", 1.0]),
    ({"kappa_T": 1.3}, ["kappa_T", 1.3]),
])
def test_exponent_ranges_of_aftsmc(paper_leg, overrides, named):
    """1 < mu_T < nu_T < 2 and 0 < kappa_T < 1."""
    with pytest.raises(ParameterError) as info:
        AFTSMC(paper_leg, **overrides)
    _assert_names(info, *named)


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("value", ["fast", None, True, [1.0], 1 + 2j])
def test_non_numeric_gain(paper_leg, cls, value):
    """A gain that is not a real number (bool included): ParameterError naming it and value."""
    name = POSITIVE[cls][0]
    with pytest.raises(ParameterError) as info:
        cls(paper_leg, **{name: value})
    _assert_names(info, name, repr(value))


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_gain(paper_leg, cls, value):
    """NaN or inf gains: ParameterError naming the gain and the value."""
    name = POSITIVE[cls][1]
    with pytest.raises(ParameterError) as info:
        cls(paper_leg, **{name: value})
    _assert_names(info, name, value)


@pytest.mark.parametrize("kind", [np.float64, np.float32, np.int64])
def test_numpy_scalar_gains_are_numbers(paper_leg, kind):
    """numpy scalars are numbers: np.float64, np.float32 and np.int64 gains are accepted."""
    for cls in ALL:
        name = POSITIVE[cls][0]
        value = kind(round(getattr(cls.Gains(), name)) or 1)
        ctrl = cls(paper_leg, **{name: value})
        assert getattr(ctrl.gains, name) == float(value)
        assert type(getattr(ctrl.gains, name)) is float


@pytest.mark.parametrize("cls", ALL)
def test_unknown_gain_name(paper_leg, cls):
    """An unknown gain: ParameterError naming it and listing the valid ones."""
    with pytest.raises(ParameterError) as info:
        cls(paper_leg, kapa=3.0)
    message = str(info.value)
    assert "kapa" in message
    for valid in POSITIVE[cls]:
        assert valid in message


def test_gain_sets_of_the_wrong_class(paper_leg):
    """gains= must be the controller's own gain class."""
    with pytest.raises(ParameterError, match="NonsingularGains"):
        NonsingularPPTSMC(paper_leg, gains=ASMCGains())


def test_gain_objects_and_overrides(paper_leg):
    """A gain set plus overrides: the overrides win, the rest comes from the set."""
    base = IntegralGains(kappa1=5.0, lambda2=7.0)
    ctrl = IntegralPPTSMC(paper_leg, gains=base, lambda2=3.0)
    assert ctrl.gains.kappa1 == 5.0 and ctrl.gains.lambda2 == 3.0
    assert base.lambda2 == 7.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctrl.gains.kappa1 = 1.0


def test_paper_default_gains():
    """Defaults are those of Sects. 4.1-4.3."""
    assert NonsingularGains().to_dict() == dict(
        alpha=100.0, k1=1.0, k2=1.0, mu=0.6, nu=1.4, gamma1=0.5, gamma2=0.5, delta1=0.5,
        delta2=0.5, kappa=30.0, lam=5.0)
    i = IntegralGains()
    assert (i.kappa1, i.kappa2, i.lambda1, i.lambda2) == (8.0, 40.0, 10.0, 10.0)
    assert ASMCGains().to_dict() == dict(k3=10.0, k4=15.0, gamma3=1.0, gamma4=0.1,
                                         lambda_L=1.0)
    assert AFTSMCGains().to_dict() == dict(k5=15.0, k6=35.0, gamma5=1.0, gamma6=0.1,
                                           lambda_T=35.0, mu_T=1.8, nu_T=1.9, kappa_T=0.8)


# ------------------------------------------------------------------------ other options


@pytest.mark.parametrize("cls", ALL)
def test_unknown_switching(paper_leg, cls):
    """switching must be sign, tanh or sat."""
    with pytest.raises(ParameterError) as info:
        cls(paper_leg, switching="signum")
    _assert_names(info, "switching", "'signum'", "sign", "tanh", "sat")


@pytest.mark.parametrize("width", [0.0, -0.05, np.nan, np.inf, "wide", None])
def test_bad_boundary_width(paper_leg, width):
    """The boundary layer needs a positive finite width: ParameterError naming it.

    (An infinite width would silently turn the switching term off: tanh(s/inf) = 0.)
    """
    for cls in ALL:
        for switching in ("tanh", "sat"):
            with pytest.raises(ParameterError) as info:
                cls(paper_leg, switching=switching, boundary_width=width)
            _assert_names(info, "boundary_width", repr(width))


@pytest.mark.parametrize("rate", ["exact", "", None])
def test_bad_zeta_rate(paper_leg, rate):
    """zeta_rate must be lipschitz, smoothed or secant."""
    with pytest.raises(ParameterError) as info:
        IntegralPPTSMC(paper_leg, zeta_rate=rate)
    _assert_names(info, "zeta_rate", repr(rate), "lipschitz", "secant", "smoothed")


@pytest.mark.parametrize("epsilon", [0.0, -1e-3, np.nan, np.inf, "small"])
def test_bad_zeta_epsilon(paper_leg, epsilon):
    """zeta_epsilon must be positive and finite.

    (With inf, the first 'smoothed' tick computes inf**(nu - 1) * s: a non-finite torque.)
    """
    with pytest.raises(ParameterError) as info:
        IntegralPPTSMC(paper_leg, zeta_rate="smoothed", zeta_epsilon=epsilon)
    _assert_names(info, "zeta_epsilon", repr(epsilon))


@pytest.mark.parametrize("epsilon", [np.float64(1e-3), np.float32(1e-3), np.int64(1)])
def test_numpy_scalar_zeta_epsilon(paper_leg, epsilon):
    """zeta_epsilon accepts numpy real scalars, as the gains and boundary_width do."""
    ctrl = IntegralPPTSMC(paper_leg, zeta_rate="smoothed", zeta_epsilon=epsilon)
    assert ctrl.zeta_epsilon == float(epsilon) and type(ctrl.zeta_epsilon) is float


def test_fuzzy_of_the_wrong_size(paper_leg):
    """An IT2FNN whose inputs are not 2p: ParameterError naming both sizes."""
    with pytest.raises(ParameterError, match=r"6 inputs.*2p = 4"):
        NonsingularPPTSMC(paper_leg, fuzzy=IT2FNN.paper(3))
    with pytest.raises(ParameterError, match="IT2FNN"):
        IntegralPPTSMC(paper_leg, fuzzy="rules")


def test_custom_fuzzy_rule_base(paper_leg):
    """A user IT2FNN with N = 6 rules: W is (6, p) and phi has 6 entries."""
    rng = np.random.default_rng(3)
    fuzzy = IT2FNN(rng.normal(0.0, 2.0, (6, 4)), 0.8, 1.6)
    ctrl = started(NonsingularPPTSMC, paper_leg, ticks=2, fuzzy=fuzzy)
    assert ctrl.state["W_hat"].shape == (6, 2)
    x = np.concatenate(tick_inputs(1)[1:3])
    np.testing.assert_allclose(ctrl.diagnostics["phi"], fuzzy.phi(x), rtol=1e-14)


def test_make_controller(paper_leg):
    """make_controller by short name; an unknown name is a ParameterError listing them."""
    for name, cls in CONTROLLERS.items():
        ctrl = make_controller(name, paper_leg, **GAINS.get(cls, {}))
        assert type(ctrl) is cls and ctrl.name == name
    with pytest.raises(ParameterError) as info:
        make_controller("pid", paper_leg)
    _assert_names(info, "pid", *CONTROLLERS)


# ------------------------------------------------------------------------ state, diagnostics


@pytest.mark.parametrize("cls", ALL)
def test_state_returns_copies(paper_leg, cls):
    """Mutating what state returns does not change the controller."""
    ctrl = started(cls, paper_leg, ticks=2)
    first = ctrl.state
    snapshot = {k: np.copy(v) for k, v in first.items()}
    for key, value in first.items():
        if isinstance(value, np.ndarray):
            value[...] = 123.0
        first[key] = -1.0
    again = ctrl.state
    for key, value in snapshot.items():
        np.testing.assert_array_equal(again[key], value)
    # and the next tick uses the untouched states
    reference_ctrl = started(cls, paper_leg, ticks=2)
    inputs = tick_inputs(2)
    np.testing.assert_array_equal(ctrl.update(*inputs, DT), reference_ctrl.update(*inputs, DT))


@pytest.mark.parametrize("cls", ALL)
def test_state_is_a_snapshot(paper_leg, cls):
    """A state taken earlier does not follow the controller's later ticks."""
    ctrl = started(cls, paper_leg, ticks=1)
    earlier = ctrl.state
    frozen = {k: np.copy(v) for k, v in earlier.items()}
    ctrl.update(*tick_inputs(1), DT)
    for key, value in frozen.items():
        np.testing.assert_array_equal(earlier[key], value)
    assert any(np.any(np.asarray(ctrl.state[k]) != v) for k, v in frozen.items())


@pytest.mark.parametrize("clone", ["deepcopy", "pickle"])
def test_copied_controller_continues_like_the_original(paper_leg, clone):
    """A deep copy (or a pickle round trip, e.g. to a worker process) of a running
    controller returns the same torque and diagnostics as the original on the same input."""
    for cls in ALL:
        ctrl = started(cls, paper_leg, ticks=2)
        other = copy.deepcopy(ctrl) if clone == "deepcopy" else pickle.loads(pickle.dumps(ctrl))
        inputs = tick_inputs(2)
        expected = ctrl.update(*inputs, DT)
        got = other.update(*inputs, DT)
        np.testing.assert_array_equal(got, expected, err_msg=cls.__name__)
        for key, value in ctrl.diagnostics.items():
            np.testing.assert_array_equal(other.diagnostics[key], value,
                                          err_msg=f"{cls.__name__} {key}")
        for key, value in ctrl.state.items():
            np.testing.assert_array_equal(other.state[key], value)


@pytest.mark.parametrize("cls", ALL)
def test_diagnostics(paper_leg, cls):
    """s, error_ratio = |e|/a, tau_n, tau_d with tau = tau_n + tau_d; copies."""
    ctrl = started(cls, paper_leg, ticks=2)
    t, q, v, q_d, v_d, a_d = tick_inputs(2)
    tau = ctrl.update(t, q, v, q_d, v_d, a_d, DT)
    d = ctrl.diagnostics
    for key in ("s", "error_ratio", "tau_n", "tau_d", "tau", "e", "bound"):
        assert d[key].shape == (2,), key
    np.testing.assert_array_equal(d["tau"], tau)
    np.testing.assert_allclose(d["tau_n"] + d["tau_d"], tau, rtol=1e-15, atol=1e-15)
    np.testing.assert_array_equal(d["e"], q - q_d)  # one IEEE subtraction, as in the kernel
    # the kernel's exp (numba, the C libm) against np.exp (numpy's SIMD exp): an ulp or two
    np.testing.assert_allclose(d["bound"], bound(t)[0], rtol=1e-14, atol=0)
    np.testing.assert_allclose(d["error_ratio"], np.abs(q - q_d) / bound(t)[0],
                               rtol=1e-14)  # np.exp's bound again
    d["s"][:] = 99.0
    d["tau"][:] = 99.0
    assert not np.any(ctrl.diagnostics["s"] == 99.0)
    assert not np.any(ctrl.diagnostics["tau"] == 99.0)
    tau[:] = 0.0  # the returned torque is a new array too
    # exact: the kernel's tau is this one addition of its stored tau_n and tau_d
    np.testing.assert_array_equal(ctrl.diagnostics["tau"], d["tau_n"] + d["tau_d"])


# ------------------------------------------------------------------------ exception family


def test_every_exception_derives_from_uwrctl_error():
    """One base class for everything the library raises on purpose."""
    names = [n for n in uwrctl_pin.exceptions.__all__ if n != "UwrctlError"]
    assert names
    for name in names:
        assert issubclass(getattr(uwrctl_pin, name), UwrctlError), name
    for cls in (ShapeError, NonFiniteError, ParameterError):
        assert issubclass(cls, ValueError)
