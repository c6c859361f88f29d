"""Issue 26, item 1: the bounds of Lemma 3 and Theorems 1-2 computed from the gains.

Each against its printed formula evaluated by hand, and the exact surface time of (15)
against closed forms in the two limits of sigma (11).
"""

from __future__ import annotations

import math

import pytest

from uwrctl_pin.control import IntegralGains, NonsingularGains, bounds
from uwrctl_pin.exceptions import ParameterError


def test_theorem1_constants_and_bound_by_hand():
    """(30): sigma_2 = min(2^0.8 30, 0.25^0.8, 0.25^0.8), sigma_3 = 3^-0.2 min(2^1.2 5, 1)."""
    g = NonsingularGains()
    c = bounds.theorem1_constants(g, 2)
    assert c["sigma2"] == pytest.approx(0.25**0.8)
    assert c["sigma3"] == pytest.approx(3 ** -0.2 * min(2**1.2 * 5 * 2**-0.2, 1.0))
    reach = 2 / (c["sigma2"] * 0.5 * 0.4) + 2 / (c["sigma3"] * 0.5 * 0.4)
    assert bounds.theorem1_reaching_bound(g, 2, 0.5) == pytest.approx(reach)
    surface = 1.0 * 3.01 / (1.0 * math.tanh(50.0 * 1.5))
    assert bounds.theorem1_settling_bound(g, 2, 3.01, 0.5, 1.5) == pytest.approx(reach + surface)


def test_theorem2_constants_by_hand():
    """(42): sigma_5 = min(2^0.8 8, 2^0.8 40, 0.25^0.8, 0.25^0.8); sigma_6 = 4^-0.2 min(.., 1)."""
    g = IntegralGains()
    c = bounds.theorem2_constants(g, 2)
    assert c["sigma5"] == pytest.approx(0.25**0.8)
    assert c["sigma6"] == pytest.approx(4 ** -0.2)
    reach = 2 / (c["sigma5"] * 0.9 * 0.4) + 2 / (c["sigma6"] * 0.9 * 0.4)
    assert bounds.theorem2_reaching_bound(g, 2, 0.9) == pytest.approx(reach)


def test_the_range_is_the_value_at_theta_one_and_xi_a0():
    """The bounds fall as theta and xi grow: the range's floor is their limit, its top inf."""
    g = NonsingularGains()
    values = [bounds.theorem1_settling_bound(g, 2, 3.0, th, xi)
              for th, xi in ((0.1, 0.001), (0.5, 0.1), (0.9, 1.0), (0.999999, 2.999999))]
    assert values == sorted(values, reverse=True)
    span = bounds.bound_range(g, 2, 3.0)
    assert span.lowest == pytest.approx(values[-1], rel=1e-5)
    assert span.highest == math.inf
    assert "theta" in span.free and "xi" in span.free
    assert bounds.bound_range(g, 2, 3.0, "surface").lowest == pytest.approx(
        3.0 / math.tanh(150.0))


@pytest.mark.parametrize("call, message", [
    (lambda: bounds.lemma3_bound(1, 1, 100, 3.0, 3.0), "xi must lie in"),
    (lambda: bounds.lemma3_bound(1, 1, 100, -1.0, 0.5), "a0"),
    (lambda: bounds.theorem1_reaching_bound(NonsingularGains(), 2, 1.0), "theta"),
    (lambda: bounds.theorem1_constants(NonsingularGains(), 0), "p "),
    (lambda: bounds.surface_time(1, 1, 100, 1.0, 2.0, 1e-3), "e0"),
    (lambda: bounds.bound_range(NonsingularGains(), 2, 3.0, "all"), "part"),
])
def test_bad_arguments_are_named(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_surface_time_where_sigma_is_a_sign():
    """alpha e >> 1 on [eps, a]: the integral is (k2/k1)(a - eps + eps ln(eps/a))."""
    k1, k2, a, eps = 2.0, 0.5, 3.0, 0.3
    exact = k2 / k1 * (a - eps + eps * math.log(eps / a))
    assert bounds.surface_time(k1, k2, 1e6, a, a, eps) == pytest.approx(exact, rel=1e-9)


def test_surface_time_where_sigma_is_linear():
    """alpha a << 1: sigma(e) = alpha e / 2, the integral is (k2/(k1 alpha)) (ln(a/eps)^2 -
    ln(a/e0)^2): finite for eps > 0, unbounded as eps -> 0 (no finite time to e = 0)."""
    k1, k2, alpha, a, e0 = 1.0, 1.0, 1e-4, 1.0, 0.5
    for eps in (1e-3, 1e-6, 1e-12):
        exact = k2 / (k1 * alpha) * (math.log(a / eps) ** 2 - math.log(a / e0) ** 2)
        assert bounds.surface_time(k1, k2, alpha, a, e0, eps) == pytest.approx(exact, rel=1e-6)


def test_surface_time_is_uniform_in_the_initial_error():
    """It grows with e0 and is largest from e0 = a: the fixed time the surface gives."""
    times = [bounds.surface_time(1, 1, 100, 3.0, e0, 1e-3) for e0 in (0.01, 0.1, 1.0, 3.0)]
    assert times == sorted(times)
    assert times[-1] == pytest.approx(3.301, abs=0.002)
