"""The settling-time bounds of Lemma 3, Theorem 1 and Theorem 2, computed from the gains.

Each function cites the equation it evaluates. Where the paper leaves a constant free, the
function takes it as an argument and :func:`bound_range` reports the bound over the
constant's whole range:

* theta_1, theta_2 in (0, 1) of (31) and (43) (from Lemma 1): the bound falls as theta
  grows, so over the range it is at least its value at theta -> 1 and unbounded as
  theta -> 0;
* xi_i in (0, a_i(0)) of (12), (32), (34), (44) ("a positive constant which relies on
  alpha"): sigma(xi) grows with xi, so the bound is at least its value at xi -> a_i(0) and
  unbounded as xi -> 0.

Lemma 3's (16) bounds the time on the surface s_i = 0 by pulling 1/sigma(e_i) out of the
integral at a mean value xi_i. But 1/sigma(e) is unbounded at e = 0 and the integrand
``k2 |ln(e/a)| / (k1 sigma(e))`` behaves like ``ln(e)/e`` there, so the time to reach e = 0
on the surface is infinite: :func:`surface_time` evaluates (15)'s integral exactly, to a
level eps > 0. It is bounded uniformly in the initial error (the integrand is positive, so
starting at a_i(0) is the worst case): the surface does give a fixed time to any
neighbourhood eps, growing like ``k2 ln(a/eps)^2 / (k1 alpha)`` as eps -> 0.

The Lyapunov constants: (30) gives sigma_2 and sigma_3 (the printed sigma_3 has the
exponent (mu+1)/2 where (27) and Lemma 2 give (nu+1)/2, and rho where the joint count p is
meant; both are read as p and (nu+1)/2 here, as (42) prints them for sigma_6), (42)
sigma_5 and sigma_6. The W, Lambda terms enter only through the adaptation rates
(delta_1 gamma_1, delta_2 gamma_2), so these bounds are the same for every leg with p
joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ParameterError
from .integral import IntegralGains
from .nonsingular import NonsingularGains

__all__ = [
    "BoundRange",
    "bound_range",
    "lemma3_bound",
    "surface_time",
    "theorem1_constants",
    "theorem1_reaching_bound",
    "theorem1_settling_bound",
    "theorem2_constants",
    "theorem2_reaching_bound",
    "theorem2_settling_bound",
]


def _open_unit(value: float, name: str) -> float:
    if not (isinstance(value, int | float) and 0.0 < value < 1.0):
        raise ParameterError(f"{name} must lie in (0, 1), got {value!r}")
    return float(value)


def _xi_inside(xi: float, a0: float) -> float:
    if not (isinstance(a0, int | float) and math.isfinite(a0) and a0 > 0.0):
        raise ParameterError(f"a0 (the envelope a_i(0)) must be a finite number > 0, got {a0!r}")
    if not (isinstance(xi, int | float) and 0.0 < xi < a0):
        raise ParameterError(f"xi must lie in (0, a0) = (0, {a0:g}), got {xi!r}")
    return float(xi)


def _joints(p: int) -> int:
    if not (isinstance(p, int) and not isinstance(p, bool) and p >= 1):
        raise ParameterError(f"p (the number of joints) must be an integer >= 1, got {p!r}")
    return p


def _sigma(x: float, alpha: float) -> float:
    """(11) with alpha inside, sigma(x) = tanh(alpha x / 2) (docs/paper-errata.md)."""
    return math.tanh(0.5 * alpha * x)


def lemma3_bound(k1: float, k2: float, alpha: float, a0: float, xi: float) -> float:
    """(12)/(34): ``T_s < k2 a_i(0) / (k1 sigma(xi_i))`` for xi_i in (0, a_i(0)) [s]."""
    xi = _xi_inside(xi, a0)
    return k2 * a0 / (k1 * _sigma(xi, alpha))


def surface_time(k1: float, k2: float, alpha: float, a: float, e0: float,
                 eps: float) -> float:
    """Time on the surface s_i = 0 from |e_i| = e0 to eps, with a frozen envelope a [s].

    On s_i = 0, (15) gives ``de/dt = k1 sigma(e) / (k2 ln|e/a|)``, so the time is the
    integral ``int_eps^e0 k2 |ln(e/a)| / (k1 sigma(e)) de`` of (16) without the mean-value
    step: finite for eps > 0, infinite for eps = 0 (the integrand is ~ ln(e)/e at 0). With a
    shrinking envelope a(t) <= a the motion is faster (|ln(e/a(t))| <= |ln(e/a)|), so the
    value with a = a_i(0) bounds the time for the paper's envelope too. e0 = a gives the
    worst case over every initial error: the fixed time the surface really guarantees.

    Raises:
        ParameterError: not 0 < eps <= e0 <= a.
    """
    if not (0.0 < eps <= e0 <= a and math.isfinite(a)):
        raise ParameterError(f"surface_time needs 0 < eps <= e0 <= a, got eps = {eps!r}, "
                             f"e0 = {e0!r}, a = {a!r}")
    if eps == e0:
        return 0.0

    # In x = ln e the integrand k2 ln(a/e) e / (k1 sigma(e)) is smooth on [ln eps, ln e0]
    # (linear in x where alpha e << 1, ~ e where alpha e >> 1): composite Gauss-Legendre,
    # 20 nodes on each of 64 panels, exact to ~1e-12 relative on the tests' closed forms.
    nodes, weights = np.polynomial.legendre.leggauss(20)
    edges = np.linspace(math.log(eps), math.log(e0), 65)
    half = 0.5 * np.diff(edges)
    x = (0.5 * (edges[:-1] + edges[1:]))[:, None] + half[:, None] * nodes[None, :]
    e = np.exp(x)
    integrand = k2 * np.log(a / e) * e / (k1 * np.tanh(0.5 * alpha * e))
    return float(np.sum(half[:, None] * weights[None, :] * integrand))


@dataclass(frozen=True)
class BoundRange:
    """A bound over the range of the free constants: at least ``lowest``, up to ``highest``.

    Attributes:
        lowest: The infimum over the free constants (theta -> 1, xi -> a_i(0)) [s].
        highest: The supremum (inf: theta -> 0 or xi -> 0 make the bound unbounded) [s].
        free: Which constants were left free, and their ranges.
    """

    lowest: float
    highest: float
    free: str


def theorem1_constants(gains: NonsingularGains, p: int) -> dict[str, float]:
    """sigma_2 and sigma_3 of (30) for the nonsingular PPTSMC on p joints."""
    p = _joints(p)
    g = gains
    e_mu, e_nu = 0.5 * (g.mu + 1.0), 0.5 * (g.nu + 1.0)
    sigma2 = min(2.0 ** e_mu * g.kappa, (g.delta1 * g.gamma1) ** e_mu,
                 (g.delta2 * g.gamma2) ** e_mu)
    sigma3 = 3.0 ** (0.5 * (1.0 - g.nu)) * min(
        2.0 ** e_nu * g.lam * p ** (0.5 * (1.0 - g.nu)), 1.0)
    return {"sigma2": sigma2, "sigma3": sigma3}


def theorem1_reaching_bound(gains: NonsingularGains, p: int, theta: float) -> float:
    """(31): ``T_v1 <= 2 / (sigma_2 theta_1 (1 - mu)) + 2 / (sigma_3 theta_1 (nu - 1))`` [s]."""
    theta = _open_unit(theta, "theta")
    c = theorem1_constants(gains, p)
    return (2.0 / (c["sigma2"] * theta * (1.0 - gains.mu))
            + 2.0 / (c["sigma3"] * theta * (gains.nu - 1.0)))


def theorem1_settling_bound(gains: NonsingularGains, p: int, a0: float, theta: float,
                            xi: float) -> float:
    """(32): T_1 < (31) + max_i k2 a_i(0) / (k1 sigma(xi_i)) [s] (one a0, xi for all joints)."""
    return (theorem1_reaching_bound(gains, p, theta)
            + lemma3_bound(gains.k1, gains.k2, gains.alpha, a0, xi))


def theorem2_constants(gains: IntegralGains, p: int) -> dict[str, float]:
    """sigma_5 and sigma_6 of (42) for the integral PPTSMC on p joints."""
    p = _joints(p)
    g = gains
    e_mu, e_nu = 0.5 * (g.mu + 1.0), 0.5 * (g.nu + 1.0)
    sigma5 = min(2.0 ** e_mu * g.kappa1, 2.0 ** e_mu * g.kappa2,
                 (g.delta1 * g.gamma1) ** e_mu, (g.delta2 * g.gamma2) ** e_mu)
    scale = p ** (0.5 * (1.0 - g.nu))
    sigma6 = 4.0 ** (0.5 * (1.0 - g.nu)) * min(2.0 ** e_nu * g.lambda1 * scale,
                                               2.0 ** e_nu * g.lambda2 * scale, 1.0)
    return {"sigma5": sigma5, "sigma6": sigma6}


def theorem2_reaching_bound(gains: IntegralGains, p: int, theta: float) -> float:
    """(43): ``T_v2 <= 2 / (sigma_5 theta_2 (1 - mu)) + 2 / (sigma_6 theta_2 (nu - 1))`` [s]."""
    theta = _open_unit(theta, "theta")
    c = theorem2_constants(gains, p)
    return (2.0 / (c["sigma5"] * theta * (1.0 - gains.mu))
            + 2.0 / (c["sigma6"] * theta * (gains.nu - 1.0)))


def theorem2_settling_bound(gains: IntegralGains, p: int, a0: float, theta: float,
                            xi: float) -> float:
    """(44): T_2 < (43) + max_i k2 a_i(0) / (k1 sigma(xi_i)) [s]."""
    return (theorem2_reaching_bound(gains, p, theta)
            + lemma3_bound(gains.k1, gains.k2, gains.alpha, a0, xi))


def bound_range(gains: NonsingularGains | IntegralGains, p: int, a0: float,
                part: str = "settling") -> BoundRange:
    """A bound of Theorem 1 (nonsingular gains) or 2 (integral gains) over theta and xi.

    Args:
        gains: The law's gains: NonsingularGains -> (31)/(32), IntegralGains -> (43)/(44).
        p: Number of joints.
        a0: a_i(0), the same for every joint.
        part: "reaching" ((31)/(43), theta free), "surface" ((12), xi free) or "settling"
            ((32)/(44), both free).

    Returns:
        The infimum (theta -> 1, xi -> a0) and the supremum (inf).
    """
    if part not in ("reaching", "surface", "settling"):
        raise ParameterError(f"part must be reaching, surface or settling, got {part!r}")
    if isinstance(gains, IntegralGains):
        constants = theorem2_constants(gains, p)
        slow, fast = constants["sigma5"], constants["sigma6"]
    elif isinstance(gains, NonsingularGains):
        constants = theorem1_constants(gains, p)
        slow, fast = constants["sigma2"], constants["sigma3"]
    else:
        raise ParameterError(f"gains must be NonsingularGains or IntegralGains, got "
                             f"{type(gains).__name__}")
    reaching = 2.0 / (slow * (1.0 - gains.mu)) + 2.0 / (fast * (gains.nu - 1.0))
    if not (math.isfinite(a0) and a0 > 0):
        raise ParameterError(f"a0 must be a finite number > 0, got {a0!r}")
    surface = gains.k2 * a0 / (gains.k1 * _sigma(a0, gains.alpha))
    lowest = {"reaching": reaching, "surface": surface, "settling": reaching + surface}[part]
    free = {"reaching": "theta in (0, 1)", "surface": f"xi in (0, {a0:g})",
            "settling": f"theta in (0, 1), xi in (0, {a0:g})"}[part]
    return BoundRange(lowest=lowest, highest=math.inf, free=free)
