"""Compiled arithmetic of one control tick (numba).

Each public building block (surfaces, IT2FNN) and each controller's ``update`` calls these
kernels, so there is one implementation of every equation. They work on preallocated
arrays, loop over joints and rules, and report problems through integer status codes that
the Python layer turns into named exceptions:

* ``OK``: all finite, every |e_i| < a_i;
* ``k + 1`` (k >= 0): joint k has |e_k| >= a_k (bound violation);
* ``BAD_BOUND``: some a_i(t) <= 0 or non-finite;
* ``BAD_OUTPUT``: the torque came out non-finite;
* ``BAD_INPUT``: a state or reference entry is NaN or inf;
* ``BAD_TIME``: t (params[1]) is not finite or dt (params[0]) is not a positive number.

The controller kernels take few, packed arguments because numba's dispatch costs about
0.1 us per argument, more than the arithmetic of a tick: ``params`` a float vector whose
layout is the controller's ``PARAMS`` tuple (dt first,
the scalar estimate last), ``fuzzy`` the (3, N, 2p) stack [centres, 1/(2 sigma_lower),
1/(2 sigma_upper)] and ``work`` the (WORK_ROWS, max(p, N)) buffers below.

Set ``NUMBA_DISABLE_JIT=1`` to run them as plain Python (for debugging).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

OK = 0
BAD_BOUND = -1
BAD_OUTPUT = -2
BAD_INPUT = -3
BAD_TIME = -4

SWITCH_SIGN = 0
SWITCH_TANH = 1
SWITCH_SAT = 2

_jit = njit(cache=True, fastmath=False, nogil=True)
# Helpers of the tick kernels, inlined in numba's IR (a call between compiled functions
# costs more than some of them do).
_inline = njit(cache=True, nogil=True, inline="always")


# --------------------------------------------------------------------- scalar helpers
@_inline
def sigma_terms(x, alpha):
    """(sigma(x), sigma'(x), sigma(x)/x) of (11) from one tanh; sigma/x -> alpha/2 at 0."""
    z = 0.5 * alpha * x
    th = math.tanh(z)
    if abs(z) < 1e-4:
        ratio = 0.5 * alpha * (1.0 - z * z / 3.0)
    else:
        ratio = th / x
    return th, 0.5 * alpha * (1.0 - th * th), ratio


@_jit
def sigma(x, alpha):
    """(11): (e^{alpha x} - 1)/(e^{alpha x} + 1) = tanh(alpha x / 2)."""
    return sigma_terms(x, alpha)[0]


@_jit
def sigma_prime(x, alpha):
    """D sigma / dx."""
    return sigma_terms(x, alpha)[1]


@_jit
def sigma_over_x(x, alpha):
    """sigma(x) / x, finite at x = 0 (limit alpha / 2)."""
    return sigma_terms(x, alpha)[2]


@_jit
def sig(x, k):
    """sig^k(x) = |x|^k sgn(x) (Table 1), 0 at x = 0."""
    if x > 0.0:
        return x**k
    if x < 0.0:
        return -((-x) ** k)
    return 0.0


@_jit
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


# --------------------------------------------------------------------- performance (46)
@_jit
def exponential_bound(t, b1, b2, b3, a, da):
    """(46): a = b1 exp(-b2 t) + b3 and its time derivative, per joint."""
    for i in range(a.shape[0]):
        decay = b1[i] * math.exp(-b2[i] * t)
        a[i] = decay + b3[i]
        da[i] = -b2[i] * decay


# --------------------------------------------------------------------- surface (10), Psi
@_jit
def ppt_surface(e, de, a, da, k1, k2, alpha, s, psi):
    """(10) s_i = -k1 sigma(e_i)/ln|e_i/a_i| + k2 de_i, and psi_i = d/dt of its first term.

    psi is the exact derivative (docs/paper-errata.md), not (14) as printed: with L = ln|e/a| and
    dL/dt = de/e - da/a, psi = -k1/L (sigma'(e) de - sigma(e) (dL/dt)/L), evaluated with
    sigma(e)/e so that it stays finite at e = 0, where the first term and psi are 0.

    Returns:
        OK, k + 1 when |e_k| >= a_k, or BAD_BOUND when some a_k <= 0.
    """
    for i in range(e.shape[0]):
        ai = a[i]
        if not (ai > 0.0) or not math.isfinite(ai) or not math.isfinite(da[i]):
            return BAD_BOUND
        ei = e[i]
        ae = abs(ei)
        if ae >= ai:
            return i + 1
        if ei == 0.0:
            s[i] = k2 * de[i]
            psi[i] = 0.0
            continue
        ratio = ae / ai
        # A ratio that underflows to 0 is e -> 0, where 1/ln -> 0.
        inv_log = 1.0 / math.log(ratio) if ratio > 0.0 else 0.0
        th, d_sigma, sigma_over_e = sigma_terms(ei, alpha)
        s[i] = -k1 * th * inv_log + k2 * de[i]
        sigma_dlog = sigma_over_e * de[i] - th * da[i] / ai
        psi[i] = -k1 * inv_log * (d_sigma * de[i] - sigma_dlog * inv_log)
    return OK


# --------------------------------------------------------------------- IT2FNN (4)-(8)
@_jit
def it2fnn_phi(x, centres, inv2s_lower, inv2s_upper, phi):
    """(5)-(7) activations phi_i = (f_lo_i + f_up_i) / sum_j (f_lo_j + f_up_j), log domain.

    Memberships exp(-(x_k - c_k)^2 / (2 sigma)) with product t-norm give
    log f = -sum_k (x_k - c_k)^2 / (2 sigma_k); phi is then a softmax of
    log(f_lo + f_up) = logaddexp(log f_lo, log f_up), which never under- or overflows.
    """
    _phi_of_inputs(x, x[:0], centres, inv2s_lower, inv2s_upper, phi)


@_inline
def _phi_of_inputs(first, second, centres, inv2s_lower, inv2s_upper, phi):
    """it2fnn_phi for the input x = [first, second], without building x."""
    n_rules = centres.shape[0]
    m1 = first.shape[0]
    largest = -np.inf
    for i in range(n_rules):
        lo = 0.0
        up = 0.0
        for k in range(centres.shape[1]):
            xk = first[k] if k < m1 else second[k - m1]
            d = xk - centres[i, k]
            d2 = d * d
            lo += d2 * inv2s_lower[i, k]
            up += d2 * inv2s_upper[i, k]
        # logaddexp(-lo, -up)
        small = lo if lo < up else up
        phi[i] = -small + math.log1p(math.exp(-abs(lo - up)))
        if phi[i] > largest:
            largest = phi[i]
    total = 0.0
    for i in range(n_rules):
        phi[i] = math.exp(phi[i] - largest)
        total += phi[i]
    for i in range(n_rules):
        phi[i] /= total


@_jit
def weight_output(W, phi, out):
    """Out = W^T phi (W is N x p)."""
    n_rules, p = W.shape
    for j in range(p):
        acc = 0.0
        for i in range(n_rules):
            acc += W[i, j] * phi[i]
        out[j] = acc


@_jit
def adapt(W, Lam, phi, r, dt, gamma1, gamma2, delta1, delta2):
    """One explicit-Euler step of (20)(21) / (38)(39) with r = s (or s - zeta).

    dW/dt = gamma1 (phi r^T - delta1 W), dLambda/dt = gamma2 (||r||_1 - delta2 Lambda).
    Returns the new Lambda.
    """
    n_rules, p = W.shape
    for i in range(n_rules):
        for j in range(p):
            W[i, j] += dt * gamma1 * (phi[i] * r[j] - delta1 * W[i, j])
    norm1 = 0.0
    for j in range(p):
        norm1 += abs(r[j])
    return Lam + dt * gamma2 * (norm1 - delta2 * Lam)


@_jit
def all_finite(x):
    """True when every entry of x is finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


# --------------------------------------------------------------------- controllers
# Rows of the per-joint work array.
# A, DA: the bound a(t) and its rate; B1..B3: the parameters of (46) when the kernel
# evaluates the exponential bound itself (params[1] = t, params[2] = 1).
# PHI: the IT2FNN activations (the work array is max(p, N) wide; per-joint rows use :p).
E, DE, S, PSI, ZETA, R, ACC_N, ACC_D, TAU_N, TAU_D, TAU, S_INT, A, DA, B1, B2, B3, PHI = range(18)
WORK_ROWS = 18

#: params layouts (dt first; mode and width of the switching function last).
_HEAD = ("dt", "t", "own_bound")
# The last two slots count the ticks and hold the scalar estimate (Lambda_hat or D_hat),
# both advanced in place.
_SWITCH = ("mode", "width", "ticks", "estimate")
NONSINGULAR_PARAMS = _HEAD + ("k1", "k2", "alpha", "mu", "nu", "kappa", "lam", "gamma1",
                              "gamma2", "delta1", "delta2") + _SWITCH
INTEGRAL_PARAMS = _HEAD + ("k1", "k2", "alpha", "mu", "nu", "kappa1", "kappa2", "lambda1",
                           "lambda2", "gamma1", "gamma2", "delta1", "delta2", "zeta_mode",
                           "zeta_epsilon") + _SWITCH
ASMC_PARAMS = _HEAD + ("k3", "k4", "gamma3", "gamma4", "lambda_L") + _SWITCH
AFTSMC_PARAMS = _HEAD + ("k5", "k6", "gamma5", "gamma6", "lambda_T", "mu_T", "nu_T",
                         "kappa_T") + _SWITCH


@_inline
def _bound(params, work):
    """Fill rows A, DA with (46) from rows B1..B3 when params[2] says so."""
    if params[2] != 0.0:
        exponential_bound(params[1], work[B1], work[B2], work[B3], work[A], work[DA])


@_jit
def inputs_finite(q, v, q_d, v_d, a_d):
    """True when the state and the reference are finite."""
    return (all_finite(q) and all_finite(v) and all_finite(q_d) and all_finite(v_d)
            and all_finite(a_d))


@_inline
def _errors(q, v, q_d, v_d, work):
    for i in range(q.shape[0]):
        work[E, i] = q[i] - q_d[i]
        work[DE, i] = v[i] - v_d[i]


@_inline
def _torque(M, bias, work):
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


@_inline
def _activations(q, v, fuzzy, phi):
    """Phi for the IT2FNN input x = [q, qd] (8)."""
    _phi_of_inputs(q, v, fuzzy[0], fuzzy[1], fuzzy[2], phi)


@_inline
def _checked(q, v, q_d, v_d, a_d, params):
    """OK, or BAD_TIME / BAD_INPUT for a bad t, dt or a non-finite state or reference."""
    if not (params[0] > 0.0 and math.isfinite(params[0]) and math.isfinite(params[1])):
        return BAD_TIME
    if not inputs_finite(q, v, q_d, v_d, a_d):
        return BAD_INPUT
    return OK


@_inline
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
    status = ppt_surface(work[E], work[DE], work[A], work[DA], params[3], params[4],
                         params[5], work[S], work[PSI])
    if status != OK:
        return status
    phi = buffers[PHI, : W.shape[0]]
    _activations(q, v, fuzzy, phi)
    weight_output(W, phi, work[ACC_D])
    return OK


@_jit
def nonsingular_tick(q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers):
    """Nonsingular PPTSMC (17)-(21); advances W and Lambda = params[-1] by dt."""
    status = _ppt_common(q, v, q_d, v_d, a_d, params, fuzzy, W, buffers)
    if status != OK:
        return status
    work, phi = buffers[:, : q.shape[0]], buffers[PHI, : W.shape[0]]
    dt, k2 = params[0], params[4]
    mu, nu, kappa, lam = params[6], params[7], params[8], params[9]
    mode, width = int(params[14]), params[15]
    p = q.shape[0]
    lam_hat = params[-1]
    for i in range(p):
        s = work[S, i]
        # (18): qdd_d - (Psi + kappa sig^mu(s) + lambda sig^nu(s)) / k2
        work[ACC_N, i] = a_d[i] - (work[PSI, i] + kappa * sig(s, mu) + lam * sig(s, nu)) / k2
        # (19): -(W^T phi + Lambda sgn(s))
        work[ACC_D, i] = -(work[ACC_D, i] + lam_hat * switch(s, mode, width))
    if not _torque(M, bias, work):
        return BAD_OUTPUT
    params[-1] = adapt(W, lam_hat, phi, work[S], dt, params[10], params[11], params[12],
                     params[13])
    params[-2] += 1.0
    return OK


@_jit
def zeta_of(s_i, kappa1, lambda1, mu, nu):
    """Zeta = -kappa1 sig^mu(s_I) - lambda1 sig^nu(s_I) (virtual control of (36))."""
    return -kappa1 * sig(s_i, mu) - lambda1 * sig(s_i, nu)


@_jit
def integral_tick(q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers):
    """Integral PPTSMC (35)-(39) with s_f = s_I; advances W, Lambda and s_I by dt.

    d(zeta)/dt contains |s_I|^(mu-1) s, unbounded at s_I = 0. zeta_mode 0 ("secant") uses
    the rate of zeta over this tick, (zeta(s_I + s dt) - zeta(s_I)) / dt, which is what the
    sampled controller actually realises and is finite; zeta_mode 1 ("smoothed") uses
    the analytic derivative with |s_I| replaced by max(|s_I|, zeta_epsilon).
    """
    status = _ppt_common(q, v, q_d, v_d, a_d, params, fuzzy, W, buffers)
    if status != OK:
        return status
    work, phi = buffers[:, : q.shape[0]], buffers[PHI, : W.shape[0]]
    dt, k2 = params[0], params[4]
    mu, nu, kappa1, kappa2 = params[6], params[7], params[8], params[9]
    lambda1, lambda2 = params[10], params[11]
    zeta_mode, zeta_epsilon = int(params[16]), params[17]
    mode, width = int(params[18]), params[19]
    p = q.shape[0]
    lam_hat = params[-1]
    for i in range(p):
        si = work[S_INT, i]
        s = work[S, i]
        zeta = zeta_of(si, kappa1, lambda1, mu, nu)
        if zeta_mode == 0:
            dzeta = (zeta_of(si + s * dt, kappa1, lambda1, mu, nu) - zeta) / dt
        else:
            mag = abs(si)
            if mag < zeta_epsilon:
                mag = zeta_epsilon
            dzeta = -(kappa1 * mu * mag ** (mu - 1.0) + lambda1 * nu * mag ** (nu - 1.0)) * s
        r = s - zeta
        work[ZETA, i] = zeta
        work[R, i] = r
        # (36): qdd_d + (dzeta - s_f - Psi - kappa2 sig^mu(r) - lambda2 sig^nu(r)) / k2
        work[ACC_N, i] = a_d[i] + (
            dzeta - si - work[PSI, i] - kappa2 * sig(r, mu) - lambda2 * sig(r, nu)
        ) / k2
        # (37): -(W^T phi + Lambda sgn(s - zeta))
        work[ACC_D, i] = -(work[ACC_D, i] + lam_hat * switch(r, mode, width))
    if not _torque(M, bias, work):
        return BAD_OUTPUT
    params[-1] = adapt(W, lam_hat, phi, work[R], dt, params[12], params[13], params[14],
                     params[15])
    for i in range(p):
        work[S_INT, i] += work[S, i] * dt
    params[-2] += 1.0
    return OK


@_jit
def asmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    """ASMC (47)(48): s_L = k3 e + k4 de; advances D = params[-1] by dt."""
    status = _checked(q, v, q_d, v_d, a_d, params)
    if status != OK:
        return status
    work = buffers[:, : q.shape[0]]
    dt, k3, k4, gamma3, gamma4, lambda_l = (params[0], params[3], params[4], params[5],
                                            params[6], params[7])
    mode, width = int(params[8]), params[9]
    d_hat = params[-1]
    _errors(q, v, q_d, v_d, work)
    norm1 = 0.0
    for i in range(q.shape[0]):
        s = k3 * work[E, i] + k4 * work[DE, i]
        work[S, i] = s
        norm1 += abs(s)
        work[ACC_N, i] = a_d[i] - k3 / k4 * work[DE, i] - lambda_l * s
        work[ACC_D, i] = -d_hat * switch(s, mode, width)
    if not _torque(M, bias, work):
        return BAD_OUTPUT
    # (48): dD/dt = gamma3 s^T sign(s) - gamma4 D = gamma3 ||s||_1 - gamma4 D
    params[-1] = d_hat + dt * (gamma3 * norm1 - gamma4 * d_hat)
    params[-2] += 1.0
    return OK


@_jit
def aftsmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    """AFTSMC (49)(50) with the consistent surface and equivalent control (docs/paper-errata.md).

    s_T = e + k6 sig^nuT(e) + k5 sig^muT(de); the equivalent control that makes
    ds_T/dt vanish is -(1/(k5 muT)) sig^(2-muT)(de) (1 + k6 nuT |e|^(nuT-1)).
    Advances D = params[-1] by dt.
    """
    status = _checked(q, v, q_d, v_d, a_d, params)
    if status != OK:
        return status
    work = buffers[:, : q.shape[0]]
    dt, k5, k6, gamma5, gamma6 = params[0], params[3], params[4], params[5], params[6]
    lambda_t, mu_t, nu_t, kappa_t = params[7], params[8], params[9], params[10]
    mode, width = int(params[11]), params[12]
    d_hat = params[-1]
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
    if not _torque(M, bias, work):
        return BAD_OUTPUT
    # (50): dD/dt = gamma5 ||s_T||_1 - gamma6 D
    params[-1] = d_hat + dt * (gamma5 * norm1 - gamma6 * d_hat)
    params[-2] += 1.0
    return OK


# --------------------------------------------------------------------- closed loop
@_jit
def sinusoid(t, amplitude, frequency, phase, offset, q_d, v_d, a_d):
    """q_d = A sin(w t + phi) + c with analytic v_d and a_d."""
    for i in range(q_d.shape[0]):
        angle = frequency[i] * t + phase[i]
        sn, cs = math.sin(angle), math.cos(angle)
        aw = amplitude[i] * frequency[i]
        q_d[i] = amplitude[i] * sn + offset[i]
        v_d[i] = aw * cs
        a_d[i] = -aw * frequency[i] * sn


@_jit
def actuate(tau_c, effort, saturate, rho, tau_b, gain, tau_actual, u):
    """(2) with optional saturation: tau_actual = rho sat(tau_c) + tau_b, u = (1 + gain) tau_actual.

    Returns True when the saturation clipped some joint.
    """
    clipped = False
    for i in range(tau_c.shape[0]):
        command = tau_c[i]
        if saturate:
            if command > effort[i]:
                command = effort[i]
                clipped = True
            elif command < -effort[i]:
                command = -effort[i]
                clipped = True
        tau_actual[i] = rho[i] * command + tau_b[i]
        u[i] = (1.0 + gain) * tau_actual[i]
    return clipped


@_jit
def log_tick(n, q, v, q_d, v_d, error, bound, tau_c, tau_actual, logs, violated):
    """Store tick n in logs (8, N, p); return how many joints newly left the envelope."""
    fresh = 0
    for i in range(q.shape[0]):
        logs[0, n, i] = q[i]
        logs[1, n, i] = v[i]
        logs[2, n, i] = q_d[i]
        logs[3, n, i] = v_d[i]
        logs[4, n, i] = error[i]
        logs[5, n, i] = bound[i]
        logs[6, n, i] = tau_c[i]
        logs[7, n, i] = tau_actual[i]
        if abs(error[i]) >= bound[i] and not violated[i]:
            violated[i] = True
            fresh += 1
    return fresh


@_jit
def rk4_stage(q, v, dq, dv, h, q_out, v_out):
    """q_out = q + h dq, v_out = v + h dv."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + h * dq[i]
        v_out[i] = v[i] + h * dv[i]


@_jit
def rk4_combine(q, v, stages, h):
    """Q += h/6 (v1 + 2 v2 + 2 v3 + v4), v += h/6 (a1 + 2 a2 + 2 a3 + a4), in place.

    stages is (8, p): rows v1..v4 then a1..a4. Returns False on a non-finite result.
    """
    sixth = h / 6.0
    ok = True
    for i in range(q.shape[0]):
        q[i] += sixth * (stages[0, i] + 2.0 * (stages[1, i] + stages[2, i]) + stages[3, i])
        v[i] += sixth * (stages[4, i] + 2.0 * (stages[5, i] + stages[6, i]) + stages[7, i])
        if not (math.isfinite(q[i]) and math.isfinite(v[i])):
            ok = False
    return ok



@_jit
def leg_configuration(q, idx_q, nq, config):
    """Pinocchio's configuration of leg coordinates: (cos, sin) for a continuous joint."""
    for k in range(q.shape[0]):
        i = idx_q[k]
        if nq[k] == 2:
            config[i] = math.cos(q[k])
            config[i + 1] = math.sin(q[k])
        else:
            config[i] = q[k]


@_jit
def solve_with_added_inertia(M_upper, added, rhs, out):
    """Solve ``(M + added) x = rhs`` by Cholesky; M given by its upper triangle (CRBA's).

    The plant's stage with effects that add inertia (water's added mass). Returns False
    when the matrix is not positive definite (``out`` then holds NaN).
    """
    n = rhs.shape[0]
    L = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = M_upper[j, i] + added[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if not s > 0.0:
                    out[:] = np.nan
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return True
