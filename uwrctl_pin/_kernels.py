"""Compiled arithmetic of one control tick (numba).

Each public building block (surfaces, IT2FNN) and each controller's ``update`` calls these
kernels, so there is one implementation of every equation. They work on preallocated
arrays, loop over joints and rules, and report problems through integer status codes that
the Python layer turns into named exceptions:

* ``OK``: all finite, every |e_i| < a_i;
* ``k + 1`` (k >= 0): joint k has |e_k| >= a_k (bound violation);
* ``BAD_BOUND``: some a_i(t) <= 0 or non-finite;
* ``BAD_OUTPUT``: the torque came out non-finite.

Set ``NUMBA_DISABLE_JIT=1`` to run them as plain Python (for debugging).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

OK = 0
BAD_BOUND = -1
BAD_OUTPUT = -2

SWITCH_SIGN = 0
SWITCH_TANH = 1
SWITCH_SAT = 2

_jit = njit(cache=True, fastmath=False, nogil=True)


# --------------------------------------------------------------------- scalar helpers
@_jit
def sigma(x, alpha):
    """(11): (e^{alpha x} - 1)/(e^{alpha x} + 1) = tanh(alpha x / 2)."""
    return math.tanh(0.5 * alpha * x)


@_jit
def sigma_prime(x, alpha):
    """d sigma / dx."""
    th = math.tanh(0.5 * alpha * x)
    return 0.5 * alpha * (1.0 - th * th)


@_jit
def sigma_over_x(x, alpha):
    """sigma(x) / x, finite at x = 0 (limit alpha / 2)."""
    z = 0.5 * alpha * x
    if abs(z) < 1e-4:
        return 0.5 * alpha * (1.0 - z * z / 3.0)
    return math.tanh(z) / x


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

    psi is the exact derivative (NOTES.md), not (14) as printed: with L = ln|e/a| and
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
        inv_log = 1.0 / (math.log(ae) - math.log(ai))
        sg = sigma(ei, alpha)
        s[i] = -k1 * sg * inv_log + k2 * de[i]
        sigma_dlog = sigma_over_x(ei, alpha) * de[i] - sg * da[i] / ai
        psi[i] = -k1 * inv_log * (sigma_prime(ei, alpha) * de[i] - sigma_dlog * inv_log)
    return OK


# --------------------------------------------------------------------- IT2FNN (4)-(8)
@_jit
def it2fnn_phi(x, centres, inv2s_lower, inv2s_upper, phi):
    """(5)-(7) activations phi_i = (f_lo_i + f_up_i) / sum_j (f_lo_j + f_up_j), log domain.

    Memberships exp(-(x_k - c_k)^2 / (2 sigma)) with product t-norm give
    log f = -sum_k (x_k - c_k)^2 / (2 sigma_k); phi is then a softmax of
    log(f_lo + f_up) = logaddexp(log f_lo, log f_up), which never under- or overflows.
    """
    n_rules, m = centres.shape
    largest = -np.inf
    for i in range(n_rules):
        lo = 0.0
        up = 0.0
        for k in range(m):
            d = x[k] - centres[i, k]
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
def fuzzy_input(q, v, x):
    """IT2FNN input x = [q, qd] (m = 2p)."""
    p = q.shape[0]
    for i in range(p):
        x[i] = q[i]
        x[p + i] = v[i]


@_jit
def weight_output(W, phi, out):
    """out = W^T phi (W is N x p)."""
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
def apply_mass(M, acc, bias, out):
    """out = bias + M acc (M may hold only its upper triangle: it is read as symmetric)."""
    p = acc.shape[0]
    for i in range(p):
        total = bias[i]
        for j in range(p):
            mij = M[i, j] if j >= i else M[j, i]
            total += mij * acc[j]
        out[i] = total


@_jit
def mass_times(M, acc, out):
    """out = M acc (M read as symmetric from its upper triangle)."""
    p = acc.shape[0]
    for i in range(p):
        total = 0.0
        for j in range(p):
            mij = M[i, j] if j >= i else M[j, i]
            total += mij * acc[j]
        out[i] = total


@_jit
def all_finite(x):
    """True when every entry of x is finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


# --------------------------------------------------------------------- controllers
@_jit
def nonsingular_tick(
    q, v, q_d, v_d, a_d, a, da, M, bias, dt,
    k1, k2, alpha, mu, nu, kappa, lam, gamma1, gamma2, delta1, delta2,
    mode, width, centres, inv2s_lower, inv2s_upper,
    W, lam_hat, x, phi, e, de, s, psi, acc_n, acc_d, tau_n, tau_d, tau,
):  # fmt: skip
    """Nonsingular PPTSMC (17)-(21); advances W and Lambda by dt. Returns (status, Lambda)."""
    p = q.shape[0]
    for i in range(p):
        e[i] = q[i] - q_d[i]
        de[i] = v[i] - v_d[i]
    status = ppt_surface(e, de, a, da, k1, k2, alpha, s, psi)
    if status != OK:
        return status, lam_hat
    fuzzy_input(q, v, x)
    it2fnn_phi(x, centres, inv2s_lower, inv2s_upper, phi)
    weight_output(W, phi, acc_d)
    for i in range(p):
        # (18): qdd_d - (Psi + kappa sig^mu(s) + lambda sig^nu(s)) / k2
        acc_n[i] = a_d[i] - (psi[i] + kappa * sig(s[i], mu) + lam * sig(s[i], nu)) / k2
        # (19): -(W^T phi + Lambda sgn(s))
        acc_d[i] = -(acc_d[i] + lam_hat * switch(s[i], mode, width))
    apply_mass(M, acc_n, bias, tau_n)
    mass_times(M, acc_d, tau_d)
    for i in range(p):
        tau[i] = tau_n[i] + tau_d[i]
    if not all_finite(tau):
        return BAD_OUTPUT, lam_hat
    lam_hat = adapt(W, lam_hat, phi, s, dt, gamma1, gamma2, delta1, delta2)
    return OK, lam_hat


@_jit
def zeta_of(s_i, kappa1, lambda1, mu, nu):
    """zeta = -kappa1 sig^mu(s_I) - lambda1 sig^nu(s_I) (virtual control of (36))."""
    return -kappa1 * sig(s_i, mu) - lambda1 * sig(s_i, nu)


@_jit
def integral_tick(
    q, v, q_d, v_d, a_d, a, da, M, bias, dt,
    k1, k2, alpha, mu, nu, kappa1, kappa2, lambda1, lambda2,
    gamma1, gamma2, delta1, delta2, zeta_mode, zeta_epsilon,
    mode, width, centres, inv2s_lower, inv2s_upper,
    W, lam_hat, s_int, x, phi, e, de, s, psi, zeta, r, acc_n, acc_d, tau_n, tau_d, tau,
):  # fmt: skip
    """Integral PPTSMC (35)-(39) with s_f = s_I; advances W, Lambda and s_I by dt.

    d(zeta)/dt contains |s_I|^(mu-1) s, unbounded at s_I = 0. zeta_mode 0 ("secant") uses
    the rate of zeta over this tick, (zeta(s_I + s dt) - zeta(s_I)) / dt, which is what the
    sampled controller actually realises and is finite; zeta_mode 1 ("smoothed") uses
    the analytic derivative with |s_I| replaced by max(|s_I|, zeta_epsilon).

    Returns (status, Lambda).
    """
    p = q.shape[0]
    for i in range(p):
        e[i] = q[i] - q_d[i]
        de[i] = v[i] - v_d[i]
    status = ppt_surface(e, de, a, da, k1, k2, alpha, s, psi)
    if status != OK:
        return status, lam_hat
    fuzzy_input(q, v, x)
    it2fnn_phi(x, centres, inv2s_lower, inv2s_upper, phi)
    weight_output(W, phi, acc_d)
    for i in range(p):
        si = s_int[i]
        zeta[i] = zeta_of(si, kappa1, lambda1, mu, nu)
        if zeta_mode == 0:
            dzeta = (zeta_of(si + s[i] * dt, kappa1, lambda1, mu, nu) - zeta[i]) / dt
        else:
            mag = abs(si)
            if mag < zeta_epsilon:
                mag = zeta_epsilon
            dzeta = -(kappa1 * mu * mag ** (mu - 1.0) + lambda1 * nu * mag ** (nu - 1.0)) * s[i]
        r[i] = s[i] - zeta[i]
        # (36): qdd_d + (dzeta - s_f - Psi - kappa2 sig^mu(r) - lambda2 sig^nu(r)) / k2
        acc_n[i] = a_d[i] + (
            dzeta - si - psi[i] - kappa2 * sig(r[i], mu) - lambda2 * sig(r[i], nu)
        ) / k2
        # (37): -(W^T phi + Lambda sgn(s - zeta))
        acc_d[i] = -(acc_d[i] + lam_hat * switch(r[i], mode, width))
    apply_mass(M, acc_n, bias, tau_n)
    mass_times(M, acc_d, tau_d)
    for i in range(p):
        tau[i] = tau_n[i] + tau_d[i]
    if not all_finite(tau):
        return BAD_OUTPUT, lam_hat
    lam_hat = adapt(W, lam_hat, phi, r, dt, gamma1, gamma2, delta1, delta2)
    for i in range(p):
        s_int[i] += s[i] * dt
    return OK, lam_hat


@_jit
def asmc_tick(
    q, v, q_d, v_d, a_d, M, bias, dt, k3, k4, gamma3, gamma4, lambda_l,
    mode, width, d_hat, e, de, s, acc_n, acc_d, tau_n, tau_d, tau,
):  # fmt: skip
    """ASMC (47)(48): s_L = k3 e + k4 de. Returns (status, D_hat advanced by dt)."""
    p = q.shape[0]
    norm1 = 0.0
    for i in range(p):
        e[i] = q[i] - q_d[i]
        de[i] = v[i] - v_d[i]
        s[i] = k3 * e[i] + k4 * de[i]
        norm1 += abs(s[i])
        acc_n[i] = a_d[i] - k3 / k4 * de[i] - lambda_l * s[i]
        acc_d[i] = -d_hat * switch(s[i], mode, width)
    apply_mass(M, acc_n, bias, tau_n)
    mass_times(M, acc_d, tau_d)
    for i in range(p):
        tau[i] = tau_n[i] + tau_d[i]
    if not all_finite(tau):
        return BAD_OUTPUT, d_hat
    # (48): dD/dt = gamma3 s^T sign(s) - gamma4 D = gamma3 ||s||_1 - gamma4 D
    return OK, d_hat + dt * (gamma3 * norm1 - gamma4 * d_hat)


@_jit
def aftsmc_tick(
    q, v, q_d, v_d, a_d, M, bias, dt, k5, k6, gamma5, gamma6, lambda_t, mu_t, nu_t, kappa_t,
    mode, width, d_hat, e, de, s, acc_n, acc_d, tau_n, tau_d, tau,
):  # fmt: skip
    """AFTSMC (49)(50) with the consistent surface and equivalent control (NOTES.md).

    s_T = e + k6 sig^nuT(e) + k5 sig^muT(de); the equivalent control that makes
    ds_T/dt vanish is -(1/(k5 muT)) sig^(2-muT)(de) (1 + k6 nuT |e|^(nuT-1)).
    Returns (status, D_hat advanced by dt).
    """
    p = q.shape[0]
    norm1 = 0.0
    for i in range(p):
        e[i] = q[i] - q_d[i]
        de[i] = v[i] - v_d[i]
        s[i] = e[i] + k6 * sig(e[i], nu_t) + k5 * sig(de[i], mu_t)
        norm1 += abs(s[i])
        equivalent = -sig(de[i], 2.0 - mu_t) * (1.0 + k6 * nu_t * abs(e[i]) ** (nu_t - 1.0))
        acc_n[i] = a_d[i] + equivalent / (k5 * mu_t)
        acc_d[i] = -(d_hat * switch(s[i], mode, width) + lambda_t * sig(s[i], kappa_t))
    apply_mass(M, acc_n, bias, tau_n)
    mass_times(M, acc_d, tau_d)
    for i in range(p):
        tau[i] = tau_n[i] + tau_d[i]
    if not all_finite(tau):
        return BAD_OUTPUT, d_hat
    # (50): dD/dt = gamma5 ||s_T||_1 - gamma6 D
    return OK, d_hat + dt * (gamma5 * norm1 - gamma6 * d_hat)
