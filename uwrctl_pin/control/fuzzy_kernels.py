"""Compiled IT2FNN (4)-(8) and the adaptive laws (20)(21) / (38)(39).

See :mod:`uwrctl_pin._kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from .._kernels import inline, jit

__all__ = ["it2fnn_phi", "phi_of_inputs", "weight_output", "adapt"]


@jit
def it2fnn_phi(x, centres, inv2s_lower, inv2s_upper, phi):
    """(5)-(7) activations phi_i = (f_lo_i + f_up_i) / sum_j (f_lo_j + f_up_j), log domain.

    Memberships exp(-(x_k - c_k)^2 / (2 sigma)) with product t-norm give
    log f = -sum_k (x_k - c_k)^2 / (2 sigma_k); phi is then a softmax of
    log(f_lo + f_up) = logaddexp(log f_lo, log f_up), which never under- or overflows.
    """
    phi_of_inputs(x, x[:0], centres, inv2s_lower, inv2s_upper, phi)


@inline
def phi_of_inputs(first, second, centres, inv2s_lower, inv2s_upper, phi):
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


@jit
def weight_output(W, phi, out):
    """Out = W^T phi (W is N x p)."""
    n_rules, p = W.shape
    for j in range(p):
        acc = 0.0
        for i in range(n_rules):
            acc += W[i, j] * phi[i]
        out[j] = acc


@jit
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
