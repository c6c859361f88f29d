"""Compiled sigma (11), sig^k (Table 1) and the PPT surface (10) with Psi.

See :mod:`uwrctl_pin._kernels` for the status codes.
"""

from __future__ import annotations

import math

from .._kernels import BAD_BOUND, OK, inline, jit

__all__ = ["sigma_terms", "sigma", "sigma_prime", "sigma_over_x", "sig", "ppt_surface"]


@inline
def sigma_terms(x, alpha):
    """(sigma(x), sigma'(x), sigma(x)/x) of (11) from one tanh; sigma/x -> alpha/2 at 0."""
    z = 0.5 * alpha * x
    th = math.tanh(z)
    if abs(z) < 1e-4:
        ratio = 0.5 * alpha * (1.0 - z * z / 3.0)
    else:
        ratio = th / x
    return th, 0.5 * alpha * (1.0 - th * th), ratio


@jit
def sigma(x, alpha):
    """(11): (e^{alpha x} - 1)/(e^{alpha x} + 1) = tanh(alpha x / 2)."""
    return sigma_terms(x, alpha)[0]


@jit
def sigma_prime(x, alpha):
    """D sigma / dx."""
    return sigma_terms(x, alpha)[1]


@jit
def sigma_over_x(x, alpha):
    """sigma(x) / x, finite at x = 0 (limit alpha / 2)."""
    return sigma_terms(x, alpha)[2]


@jit
def sig(x, k):
    """sig^k(x) = |x|^k sgn(x) (Table 1), 0 at x = 0."""
    if x > 0.0:
        return x**k
    if x < 0.0:
        return -((-x) ** k)
    return 0.0


@jit
def ppt_surface(e, de, a, da, k1, k2, alpha, s, psi):
    """(10) s_i = -k1 sigma(e_i)/ln|e_i/a_i| + k2 de_i, and psi_i = d/dt of its first term.

    psi is the exact derivative (docs/paper-errata.md), not (14) as printed: with
    L = ln|e/a| and dL/dt = de/e - da/a, psi = -k1/L (sigma'(e) de - sigma(e) (dL/dt)/L),
    evaluated with sigma(e)/e so that it stays finite at e = 0, where the first term and
    psi are 0.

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
