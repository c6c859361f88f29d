"""Compiled control ticks of the four laws (see :mod:`uwrctl_pin._kernels` for status codes).

Nonsingular PPTSMC (17)-(21), integral PPTSMC (35)-(39), ASMC (47)(48), AFTSMC (49)(50).

The tick kernels take few, packed arguments because numba's dispatch costs about 0.1 us
per argument, more than the arithmetic of a tick: ``params`` a float vector laid out by the
controller's layout below (indexed by name), ``fuzzy`` the (3, N, 2p) stack [centres,
1/(2 sigma_lower), 1/(2 sigma_upper)] and ``work`` the (len(Row), max(p, N)) buffers whose
rows are named by :class:`Row`.

Adaptation while saturated: with ``params[freeze] = 1`` the adaptive estimates (W and
Lambda, or D) do not advance on a tick whose torque exceeds the effort limit of some joint
(row ``LIMIT``), the standard conditional-integration remedy for wind-up.
"""

from __future__ import annotations

import math

from .._kernels import BAD_INPUT, BAD_OUTPUT, BAD_TIME, OK, all_finite, inline, jit, param_layout
from .fuzzy_kernels import adapt, phi_of_inputs, weight_output
from .performance_kernels import exponential_bound
from .surface_kernels import ppt_surface, sig

__all__ = [
    "model_torque",
    "SWITCH_SIGN", "SWITCH_TANH", "SWITCH_SAT", "ZETA_SECANT", "ZETA_SMOOTHED", "ZETA_LIPSCHITZ",
    "Row", "Head", "PptSlots", "NonsingularSlots", "IntegralSlots", "ASMCSlots",
    "AFTSMCSlots", "switch", "zeta_of", "zeta_rate", "sig_c1", "sig_layer", "lipschitz_zeta",
    "inputs_finite",
    "nonsingular_tick", "integral_tick", "asmc_tick", "aftsmc_tick",
]

SWITCH_SIGN = 0
SWITCH_TANH = 1
SWITCH_SAT = 2

ZETA_SECANT = 0
ZETA_SMOOTHED = 1
ZETA_LIPSCHITZ = 2

#: Rows of the per-joint work array. A, DA: the bound a(t) and its rate; B1..B3: the
#: parameters of (46) when the kernel evaluates the exponential bound itself
#: (``params[own_bound] = 1``); LIMIT: the effort limits (for ``freeze``); PHI: the IT2FNN
#: activations (the work array is max(p, N) wide; per-joint rows use :p).
Row = param_layout("Row", (
    "E", "DE", "S", "PSI", "ZETA", "R", "ACC_N", "ACC_D", "TAU_N", "TAU_D", "TAU", "S_INT",
    "A", "DA", "B1", "B2", "B3", "LIMIT", "PHI"))

_HEAD = ("dt", "t", "own_bound")
_PPT = _HEAD + ("k1", "k2", "alpha", "mu", "nu")
# The last slots count the ticks and hold the scalar estimate (Lambda_hat or D_hat), both
# advanced in place.
_TAIL = ("mode", "width", "freeze", "ticks", "estimate")

#: Slots every layout starts with.
Head = param_layout("Head", _HEAD)
#: Slots both PPTSMC layouts start with (the surface (10) and the exponents).
PptSlots = param_layout("PptSlots", _PPT)
NonsingularSlots = param_layout("NonsingularSlots", _PPT + (
    "kappa", "lam", "gamma1", "gamma2", "delta1", "delta2", "power_layer") + _TAIL)
IntegralSlots = param_layout("IntegralSlots", _PPT + (
    "kappa1", "kappa2", "lambda1", "lambda2", "gamma1", "gamma2", "delta1", "delta2",
    "zeta_mode", "zeta_epsilon", "power_layer", "integrating") + _TAIL)
ASMCSlots = param_layout("ASMCSlots", _HEAD + (
    "k3", "k4", "gamma3", "gamma4", "lambda_L") + _TAIL)
AFTSMCSlots = param_layout("AFTSMCSlots", _HEAD + (
    "k5", "k6", "gamma5", "gamma6", "lambda_T", "mu_T", "nu_T", "kappa_T") + _TAIL)

NS, IN, AS, AF = NonsingularSlots, IntegralSlots, ASMCSlots, AFTSMCSlots
(E, DE, S, PSI, ZETA, R, ACC_N, ACC_D, TAU_N, TAU_D, TAU, S_INT, A, DA, B1, B2, B3, LIMIT,
 PHI) = tuple(Row)


@jit
def switch(x, mode, width):
    """The switching function: sgn (the paper's), tanh(x/width) or sat(x/width)."""
    if mode == SWITCH_SIGN:
        if x > 0.0:
            return 1.0
        if x < 0.0:
            return -1.0
        return 0.0
    if mode == SWITCH_TANH:
        return math.tanh(x / width)
    z = x / width
    if z > 1.0:
        return 1.0
    if z < -1.0:
        return -1.0
    return z


@jit
def inputs_finite(q, v, q_d, v_d, a_d):
    """True when the state and the reference are finite."""
    return (all_finite(q) and all_finite(v) and all_finite(q_d) and all_finite(v_d)
            and all_finite(a_d))


@inline
def _bound(params, work):
    """Fill rows A, DA with (46) from rows B1..B3 when params[own_bound] says so."""
    if params[Head.own_bound] != 0.0:
        exponential_bound(params[Head.t], work[B1], work[B2], work[B3], work[A], work[DA])


@inline
def _errors(q, v, q_d, v_d, work):
    for i in range(q.shape[0]):
        work[E, i] = q[i] - q_d[i]
        work[DE, i] = v[i] - v_d[i]


@inline
def model_torque(M, bias, work):
    """tau_n = bias + M acc_n, tau_d = M acc_d, tau = tau_n + tau_d (work is p wide).

    One pass over M (read as symmetric from its upper triangle) for both products.
    """
    p = work.shape[1]
    for i in range(p):
        total_n = bias[i]
        total_d = 0.0
        for j in range(p):
            mij = M[i, j] if j >= i else M[j, i]
            total_n += mij * work[ACC_N, j]
            total_d += mij * work[ACC_D, j]
        work[TAU_N, i] = total_n
        work[TAU_D, i] = total_d
        work[TAU, i] = total_n + total_d
    return all_finite(work[TAU])


@inline
def _adapting(freeze, work):
    """False when adaptation is frozen while saturated and some |tau_i| exceeds its limit."""
    if freeze == 0.0:
        return True
    for i in range(work.shape[1]):
        if abs(work[TAU, i]) > work[LIMIT, i]:
            return False
    return True


@inline
def _checked(q, v, q_d, v_d, a_d, params):
    """OK, or BAD_TIME / BAD_INPUT for a bad t, dt or a non-finite state or reference."""
    dt = params[Head.dt]
    if not (dt > 0.0 and math.isfinite(dt) and math.isfinite(params[Head.t])):
        return BAD_TIME
    if not inputs_finite(q, v, q_d, v_d, a_d):
        return BAD_INPUT
    return OK


@inline
def _ppt_common(q, v, q_d, v_d, a_d, params, fuzzy, W, buffers):
    """The start of both PPTSMC ticks; returns a status code.

    Checks, e, a(t), the surface (10) and Psi, phi and W^T phi (into the ACC_D row).
    """
    status = _checked(q, v, q_d, v_d, a_d, params)
    if status != OK:
        return status
    work = buffers[:, : q.shape[0]]
    _errors(q, v, q_d, v_d, work)
    _bound(params, work)
    status = ppt_surface(work[E], work[DE], work[A], work[DA], params[PptSlots.k1],
                         params[PptSlots.k2], params[PptSlots.alpha], work[S], work[PSI])
    if status != OK:
        return status
    phi = buffers[PHI, : W.shape[0]]
    phi_of_inputs(q, v, fuzzy[0], fuzzy[1], fuzzy[2], phi)
    weight_output(W, phi, work[ACC_D])
    return OK


@jit
def nonsingular_tick(q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers):
    """Nonsingular PPTSMC (17)-(21); advances W and Lambda (slot estimate) by dt."""
    status = _ppt_common(q, v, q_d, v_d, a_d, params, fuzzy, W, buffers)
    if status != OK:
        return status
    work, phi = buffers[:, : q.shape[0]], buffers[PHI, : W.shape[0]]
    dt, k2 = params[NS.dt], params[NS.k2]
    mu, nu, kappa, lam = params[NS.mu], params[NS.nu], params[NS.kappa], params[NS.lam]
    mode, width = int(params[NS.mode]), params[NS.width]
    layer = params[NS.power_layer]
    p = q.shape[0]
    lam_hat = params[NS.estimate]
    for i in range(p):
        s = work[S, i]
        # (18): qdd_d - (Psi + kappa sig^mu(s) + lambda sig^nu(s)) / k2
        work[ACC_N, i] = a_d[i] - (work[PSI, i] + kappa * sig_layer(s, mu, layer)
                                   + lam * sig(s, nu)) / k2
        # (19): -(W^T phi + Lambda sgn(s))
        work[ACC_D, i] = -(work[ACC_D, i] + lam_hat * switch(s, mode, width))
    if not model_torque(M, bias, work):
        return BAD_OUTPUT
    if _adapting(params[NS.freeze], work):
        params[NS.estimate] = adapt(W, lam_hat, phi, work[S], dt, params[NS.gamma1],
                                    params[NS.gamma2], params[NS.delta1], params[NS.delta2])
    params[NS.ticks] += 1.0
    return OK


@jit
def zeta_of(s_i, kappa1, lambda1, mu, nu):
    """Zeta = -kappa1 sig^mu(s_I) - lambda1 sig^nu(s_I) (virtual control of (36))."""
    return -kappa1 * sig(s_i, mu) - lambda1 * sig(s_i, nu)


@jit
def zeta_rate(s_i, s, dt, kappa1, lambda1, mu, nu, zeta_mode, zeta_epsilon):
    """d(zeta)/dt as the tick uses it.

    The exact form -(kappa1 mu |s_I|^(mu-1) + lambda1 nu |s_I|^(nu-1)) s is unbounded at
    s_I = 0.

    ZETA_SECANT: the rate of zeta over this tick, (zeta(s_I + s dt) - zeta(s_I)) / dt;
    ZETA_SMOOTHED: the exact form with |s_I| replaced by max(|s_I|, zeta_epsilon).
    (ZETA_LIPSCHITZ changes zeta itself: :func:`lipschitz_zeta`.)
    """
    if zeta_mode == ZETA_SECANT:
        return (zeta_of(s_i + s * dt, kappa1, lambda1, mu, nu)
                - zeta_of(s_i, kappa1, lambda1, mu, nu)) / dt
    mag = abs(s_i)
    if mag < zeta_epsilon:
        mag = zeta_epsilon
    return -(kappa1 * mu * mag ** (mu - 1.0) + lambda1 * nu * mag ** (nu - 1.0)) * s


@jit
def sig_c1(x, mu, eps):
    """sig^mu(x) (0 < mu < 1) made C1 and Lipschitz at 0: an odd quintic for |x| < eps.

    Returns (value, slope). For |x| >= eps it is |x|^mu sgn(x) with slope mu |x|^(mu-1);
    inside, with u = x / eps, ``eps^mu (mu u + 5/2 (1 - mu) u^3 - 3/2 (1 - mu) u^5)``: the
    odd quintic with sig^mu's value and slope at |x| = eps and the slope mu eps^(mu-1) at 0
    (the gain of the floored "smoothed" rate at the same eps, so a run's first torque is
    the same as with it). Its slope ``eps^(mu-1) (mu + 15/2 (1 - mu) u^2 (1 - u^2))`` lies
    between mu eps^(mu-1) and (mu + 15/8 (1 - mu)) eps^(mu-1): increasing, Lipschitz.
    """
    mag = abs(x)
    if mag >= eps:
        power = mag ** mu
        return (power if x > 0.0 else -power), mu * power / mag
    u = x / eps
    u2 = u * u
    c5 = -1.5 * (1.0 - mu)
    c3 = 1.0 - mu - c5
    scale = eps ** mu
    value = scale * u * (mu + u2 * (c3 + c5 * u2))
    slope = scale / eps * (mu + u2 * (3.0 * c3 + 5.0 * c5 * u2))
    return value, slope


@inline
def sig_layer(x, mu, eps):
    """sig^mu(x) (eps = 0, the paper's), or :func:`sig_c1`'s value: Lipschitz inside |x| < eps.

    The reaching terms kappa sig^mu(s) of (18) and kappa2 sig^mu(s - zeta) of (36) have an
    infinite slope at 0, where noise on the measured surface sits: their gain on a noise of
    std sigma_s is ~ kappa mu sigma_s^(mu-1). A layer eps sized from that noise
    (``power_layer``) caps the slope at (mu + 15/8 (1 - mu)) eps^(mu-1); outside it the
    law is the paper's.
    """
    if eps > 0.0:
        return sig_c1(x, mu, eps)[0]
    return sig(x, mu)


@jit
def lipschitz_zeta(s_i, s, kappa1, lambda1, mu, nu, eps):
    """(zeta, d zeta/dt) with sig^mu(s_I) replaced by :func:`sig_c1` (ZETA_LIPSCHITZ).

    ``zeta = -kappa1 sig_c1(s_I) - lambda1 sig^nu(s_I)`` and its exact rate along
    ``d s_I/dt = s``: ``-(kappa1 sig_c1'(s_I) + lambda1 nu |s_I|^(nu-1)) s``. The paper's
    zeta (36) has an infinite slope at s_I = 0: the sampled s_I, which sits near 0 before a
    fault, flips sign hundreds of times a second and each flip moves zeta by 2 kappa1
    |s_I|^mu (docs/claims.md, item 4); here zeta is continuous with a finite slope there.
    """
    value, slope = sig_c1(s_i, mu, eps)
    zeta = -kappa1 * value - lambda1 * sig(s_i, nu)
    rate = -(kappa1 * slope + lambda1 * nu * abs(s_i) ** (nu - 1.0)) * s
    return zeta, rate


@jit
def integral_tick(q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers):
    """Integral PPTSMC (35)-(39) with s_f = s_I; advances W, Lambda and s_I by dt.

    ``params[integrating] = 0`` holds s_I (and so zeta, whose rate is then 0): a walking
    leg's integrator while its foot is planned on the ground
    (:meth:`~uwrctl_pin.control.integral.IntegralPPTSMC.hold_integral`).
    """
    status = _ppt_common(q, v, q_d, v_d, a_d, params, fuzzy, W, buffers)
    if status != OK:
        return status
    work, phi = buffers[:, : q.shape[0]], buffers[PHI, : W.shape[0]]
    dt, k2 = params[IN.dt], params[IN.k2]
    mu, nu = params[IN.mu], params[IN.nu]
    kappa1, kappa2 = params[IN.kappa1], params[IN.kappa2]
    lambda1, lambda2 = params[IN.lambda1], params[IN.lambda2]
    zeta_mode, zeta_epsilon = int(params[IN.zeta_mode]), params[IN.zeta_epsilon]
    mode, width = int(params[IN.mode]), params[IN.width]
    layer = params[IN.power_layer]
    integrating = params[IN.integrating] != 0.0
    p = q.shape[0]
    lam_hat = params[IN.estimate]
    for i in range(p):
        si = work[S_INT, i]
        s = work[S, i]
        if zeta_mode == ZETA_LIPSCHITZ:
            zeta, dzeta = lipschitz_zeta(si, s, kappa1, lambda1, mu, nu, zeta_epsilon)
        else:
            zeta = zeta_of(si, kappa1, lambda1, mu, nu)
            dzeta = zeta_rate(si, s, dt, kappa1, lambda1, mu, nu, zeta_mode, zeta_epsilon)
        if not integrating:  # s_I held: zeta(s_I) too
            dzeta = 0.0
        r = s - zeta
        work[ZETA, i] = zeta
        work[R, i] = r
        # (36): qdd_d + (dzeta - s_f - Psi - kappa2 sig^mu(r) - lambda2 sig^nu(r)) / k2
        work[ACC_N, i] = a_d[i] + (
            dzeta - si - work[PSI, i] - kappa2 * sig_layer(r, mu, layer)
            - lambda2 * sig(r, nu)
        ) / k2
        # (37): -(W^T phi + Lambda sgn(s - zeta))
        work[ACC_D, i] = -(work[ACC_D, i] + lam_hat * switch(r, mode, width))
    if not model_torque(M, bias, work):
        return BAD_OUTPUT
    if _adapting(params[IN.freeze], work):
        params[IN.estimate] = adapt(W, lam_hat, phi, work[R], dt, params[IN.gamma1],
                                    params[IN.gamma2], params[IN.delta1], params[IN.delta2])
    if integrating:
        for i in range(p):
            work[S_INT, i] += work[S, i] * dt
    params[IN.ticks] += 1.0
    return OK


@jit
def asmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    """ASMC (47)(48): s_L = k3 e + k4 de; advances D (slot estimate) by dt."""
    status = _checked(q, v, q_d, v_d, a_d, params)
    if status != OK:
        return status
    work = buffers[:, : q.shape[0]]
    dt, k3, k4 = params[AS.dt], params[AS.k3], params[AS.k4]
    gamma3, gamma4, lambda_l = params[AS.gamma3], params[AS.gamma4], params[AS.lambda_L]
    mode, width = int(params[AS.mode]), params[AS.width]
    d_hat = params[AS.estimate]
    _errors(q, v, q_d, v_d, work)
    norm1 = 0.0
    for i in range(q.shape[0]):
        s = k3 * work[E, i] + k4 * work[DE, i]
        work[S, i] = s
        norm1 += abs(s)
        work[ACC_N, i] = a_d[i] - k3 / k4 * work[DE, i] - lambda_l * s
        work[ACC_D, i] = -d_hat * switch(s, mode, width)
    if not model_torque(M, bias, work):
        return BAD_OUTPUT
    # (48): dD/dt = gamma3 s^T sign(s) - gamma4 D = gamma3 ||s||_1 - gamma4 D
    if _adapting(params[AS.freeze], work):
        params[AS.estimate] = d_hat + dt * (gamma3 * norm1 - gamma4 * d_hat)
    params[AS.ticks] += 1.0
    return OK


@jit
def aftsmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    """AFTSMC (49)(50) with the consistent surface and equivalent control (docs/paper-errata.md).

    s_T = e + k6 sig^nuT(e) + k5 sig^muT(de); the equivalent control that makes
    ds_T/dt vanish is -(1/(k5 muT)) sig^(2-muT)(de) (1 + k6 nuT |e|^(nuT-1)).
    Advances D (slot estimate) by dt.
    """
    status = _checked(q, v, q_d, v_d, a_d, params)
    if status != OK:
        return status
    work = buffers[:, : q.shape[0]]
    dt, k5, k6 = params[AF.dt], params[AF.k5], params[AF.k6]
    gamma5, gamma6 = params[AF.gamma5], params[AF.gamma6]
    lambda_t, mu_t = params[AF.lambda_T], params[AF.mu_T]
    nu_t, kappa_t = params[AF.nu_T], params[AF.kappa_T]
    mode, width = int(params[AF.mode]), params[AF.width]
    d_hat = params[AF.estimate]
    _errors(q, v, q_d, v_d, work)
    norm1 = 0.0
    for i in range(q.shape[0]):
        e, de = work[E, i], work[DE, i]
        s = e + k6 * sig(e, nu_t) + k5 * sig(de, mu_t)
        work[S, i] = s
        norm1 += abs(s)
        equivalent = -sig(de, 2.0 - mu_t) * (1.0 + k6 * nu_t * abs(e) ** (nu_t - 1.0))
        work[ACC_N, i] = a_d[i] + equivalent / (k5 * mu_t)
        work[ACC_D, i] = -(d_hat * switch(s, mode, width) + lambda_t * sig(s, kappa_t))
    if not model_torque(M, bias, work):
        return BAD_OUTPUT
    # (50): dD/dt = gamma5 ||s_T||_1 - gamma6 D
    if _adapting(params[AF.freeze], work):
        params[AF.estimate] = d_hat + dt * (gamma5 * norm1 - gamma6 * d_hat)
    params[AF.ticks] += 1.0
    return OK


def _check_prefixes() -> None:
    """Every layout starts with Head; both PPTSMC layouts with PptSlots.

    The shared inline helpers read those slots.
    """
    for layout, prefix in ((NS, PptSlots), (IN, PptSlots), (AS, Head), (AF, Head)):
        names = [slot.name for slot in layout]
        if names[: len(prefix)] != [slot.name for slot in prefix]:
            raise AssertionError(f"{layout.__name__} does not start with {prefix.__name__}")


_check_prefixes()
