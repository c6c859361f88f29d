"""The sliding surface (10) and its Psi, sigma (11) and sig^k (Table 1).

Psi must be the exact time derivative of the first term of (10),
``f(t) = -k1 sigma(e(t)) / ln|e(t) / a(t)|`` with ``sigma(x) = tanh(alpha x / 2)``
(docs/paper-errata.md): it is checked against a Richardson-extrapolated central finite
difference of f
along random smooth error trajectories e(t) = a(t) r(t) that stay inside
a(t) = ExponentialPerformance (46), at generic points, near e = 0 and near the bound. The
step is a fixed fraction of the local time scale of f (the shortest of 1/omega, the time
ln|e/a| takes to change by min(1, |ln|e/a||) and 2/(alpha |de|)), so that truncation and
round-off both stay far below the 1e-6 tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwrctl_pin import BoundViolationError, ParameterError, ShapeError, UwrctlError
from uwrctl_pin.control import surface_kernels as kern
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.control.surfaces import integral_surface_step, ppt_surface, sig, sigma

RTOL = 1e-6
PERF = ExponentialPerformance()  # (46) with b1 = 3, b2 = 1, b3 = 0.01
B1, B2, B3 = 3.0, 1.0, 0.01


def a_of(t):
    """a(t) of (46), written out."""
    return B1 * np.exp(-B2 * t) + B3


def da_of(t):
    """da/dt of (46)."""
    return -B1 * B2 * np.exp(-B2 * t)


def first_term(e, a, k1, alpha):
    """The first term of (10), -k1 sigma(e) / ln|e/a|, written out with numpy."""
    return -k1 * np.tanh(0.5 * alpha * e) / np.log(np.abs(e) / a)


def richardson_derivative(f, t, h):
    """Central difference of f at t with step h, Richardson-extrapolated to O(h^4).

    It divides by the represented distance (t + h) - (t - h), not 2h: with t ~ 5 and
    h ~ 1e-9 the two differ by ~1e-6 relative.
    """

    def central(step):
        forward, backward = t + step, t - step
        return (f(forward) - f(backward)) / (forward - backward)

    return (4.0 * central(0.5 * h) - central(h)) / 3.0


class Trajectories:
    """n smooth error trajectories e_j(t) = a(t) r_j(t) with |r_j| < 1, evaluated at once.

    ``r_j(t) = r0_j + R_j * sum_k A_jk sin(w_jk (t - t0_j) + p_jk) / sum_k A_jk`` so that
    |r_j| <= |r0_j| + R_j < 1 and |e_j| < a(t) at every t.
    """

    def __init__(self, rng, n, t0, r0, radius, wmax=5.0):
        self.t0 = np.asarray(t0, dtype=float)
        self.r0 = np.asarray(r0, dtype=float)
        self.radius = np.asarray(radius, dtype=float)
        assert np.all(np.abs(self.r0) + self.radius < 1.0)
        self.amp = rng.uniform(0.2, 1.0, (n, 3))
        self.omega = rng.uniform(0.5, wmax, (n, 3))
        self.phase = rng.uniform(0.0, 2.0 * np.pi, (n, 3))

    def r(self, t):
        arg = self.omega * (t - self.t0)[:, None] + self.phase
        return self.r0 + self.radius * np.sum(self.amp * np.sin(arg), 1) / self.amp.sum(1)

    def dr(self, t):
        arg = self.omega * (t - self.t0)[:, None] + self.phase
        wave = np.sum(self.amp * self.omega * np.cos(arg), 1) / self.amp.sum(1)
        return self.radius * wave

    def e(self, t):
        return a_of(t) * self.r(t)

    def de(self, t):
        return da_of(t) * self.r(t) + a_of(t) * self.dr(t)


def check_psi_against_fd(traj, alpha, k1=1.3, k2=0.7, fraction=1e-3):
    """Return the relative errors of Psi against the finite difference of the first term."""
    t0 = traj.t0
    e, de, a, da = traj.e(t0), traj.de(t0), a_of(t0), da_of(t0)
    assert np.all(np.abs(e) < a)
    s, psi = ppt_surface(e, de, a, da, k1, k2, alpha)
    # Local time scale of f: the oscillation, the time L = ln|e/a| takes to change by
    # min(1, |L|) (|e|/|de| near e = 0, ~1/omega near the bound), and sigma's slope.
    L = np.log(np.abs(e) / a)
    dL = np.abs(de / e - da / a) + 1e-300
    scale = np.minimum.reduce([
        1.0 / traj.omega.max(1),
        np.minimum(1.0, np.abs(L)) / dL,
        2.0 / (alpha * np.abs(de) + 1e-300),
        np.ones_like(e),
    ])
    fd = richardson_derivative(lambda t: first_term(traj.e(t), a_of(t), k1, alpha), t0,
                               fraction * scale)
    np.testing.assert_allclose(s, first_term(e, a, k1, alpha) + k2 * de, rtol=1e-12, atol=0)
    return np.abs(psi - fd) / np.abs(fd), psi, fd


# ------------------------------------------------------------------------ Psi = d/dt f


@pytest.mark.parametrize("alpha", [1.0, 5.0, 20.0, 100.0])
def test_psi_is_the_time_derivative_of_the_first_term(rng, alpha):
    """Generic points of random trajectories, |e|/a anywhere in (0, 0.95), t in [0, 8]."""
    n = 300
    traj = Trajectories(rng, n, t0=rng.uniform(0.0, 8.0, n), r0=np.zeros(n),
                        radius=rng.uniform(0.05, 0.95, n))
    rel, _, _ = check_psi_against_fd(traj, alpha)
    assert rel.max() <= RTOL, f"worst relative error {rel.max():.3g} at alpha = {alpha}"


@pytest.mark.parametrize("alpha", [1.0, 100.0])
@pytest.mark.parametrize("magnitude", [1e-3, 1e-4, 1e-5, 1e-6])
def test_psi_near_zero_error(rng, alpha, magnitude):
    """|e| ~ 1e-3 .. 1e-6, both signs, with O(a) rates: Psi still equals d f / dt."""
    n = 60
    t0 = rng.uniform(0.0, 6.0, n)
    sign = rng.choice([-1.0, 1.0], n)
    r0 = sign * magnitude * rng.uniform(0.5, 1.5, n) / a_of(t0)
    traj = Trajectories(rng, n, t0=t0, r0=r0, radius=np.full(n, 0.5))
    # Put the oscillation's zero at t0 so that e(t0) = a(t0) r0 exactly.
    traj.phase[:] = 0.0
    e = traj.e(t0)
    assert np.all((np.abs(e) > 0.4 * magnitude) & (np.abs(e) < 1.6 * magnitude))
    rel, psi, _ = check_psi_against_fd(traj, alpha)
    assert np.all(np.isfinite(psi))
    assert rel.max() <= RTOL, f"worst relative error {rel.max():.3g} at |e| ~ {magnitude}"


@pytest.mark.parametrize("alpha", [5.0, 100.0])
def test_psi_near_the_bound(rng, alpha):
    """|e|/a ~ 0.99 (L = ln|e/a| ~ -0.01, the first term ~ 100 k1): Psi equals d f / dt."""
    n = 100
    sign = rng.choice([-1.0, 1.0], n)
    traj = Trajectories(rng, n, t0=rng.uniform(0.0, 8.0, n), r0=0.99 * sign,
                        radius=np.full(n, 0.005))
    margin = np.abs(traj.e(traj.t0)) / a_of(traj.t0)
    assert np.all((margin > 0.984) & (margin < 0.996))
    rel, _, _ = check_psi_against_fd(traj, alpha)
    assert rel.max() <= RTOL, f"worst relative error {rel.max():.3g} near the bound"


def test_printed_psi_14_fails_the_same_check(rng):
    """(14) as printed is not d f / dt (docs/paper-errata.md): the check above tells them apart."""
    n, k1, alpha = 200, 1.3, 5.0
    traj = Trajectories(rng, n, t0=rng.uniform(0.0, 5.0, n), r0=np.zeros(n),
                        radius=rng.uniform(0.2, 0.9, n))
    rel, psi, fd = check_psi_against_fd(traj, alpha, k1=k1)
    assert rel.max() <= RTOL
    t0 = traj.t0
    e, de, a, da = traj.e(t0), traj.de(t0), a_of(t0), da_of(t0)
    L = np.log(np.abs(e) / a)
    x = np.exp(alpha * e)
    printed = -k1 / (L * (x + 1.0)) * (2 * alpha * x * de / (x + 1.0) - (de * a - e * da) / (L * a))
    assert np.median(np.abs(printed - fd) / np.abs(fd)) > 1e-2


def test_psi_matches_closed_form(rng):
    """Psi = -k1/L (sigma'(e) de - sigma(e) (de/e - da/a) / L), written out in numpy."""
    n, k1, k2, alpha = 500, 0.8, 1.7, 30.0
    t = rng.uniform(0.0, 6.0, n)
    a, da = a_of(t), da_of(t)
    e = a * rng.uniform(-0.98, 0.98, n)
    de = rng.normal(0.0, 2.0, n)
    s, psi = ppt_surface(e, de, a, da, k1, k2, alpha)
    L = np.log(np.abs(e) / a)
    sg = np.tanh(0.5 * alpha * e)
    dsg = 0.5 * alpha * (1.0 - sg**2)
    expected = -k1 / L * (dsg * de - sg * (de / e - da / a) / L)
    np.testing.assert_allclose(psi, expected, rtol=1e-10, atol=0)
    np.testing.assert_allclose(s, -k1 * sg / L + k2 * de, rtol=1e-12, atol=0)
    # The first term has the sign of e inside the bound (ln|e/a| < 0).
    assert np.all(np.sign(s - k2 * de) == np.sign(e))


# ------------------------------------------------------------------------ e = 0 exactly


@pytest.mark.parametrize("alpha", [1.0, 100.0])
def test_surface_at_zero_error_is_finite(alpha):
    """At e = 0 the log is -inf; s = k2 de and Psi = 0 (the limits), with no NaN."""
    e = np.array([0.0, -0.0, 0.0])
    de = np.array([1.5, -2.0, 0.0])
    a, da = PERF.evaluate(0.7, 3)
    with np.errstate(all="raise"):
        s, psi = ppt_surface(e, de, a, da, k1=2.0, k2=0.5, alpha=alpha)
    assert np.all(np.isfinite(s)) and np.all(np.isfinite(psi))
    np.testing.assert_array_equal(s, 0.5 * de)
    np.testing.assert_array_equal(psi, 0.0)


def test_surface_is_continuous_at_zero_error():
    """The first term and Psi tend to their values at e = 0 (0) as e -> 0."""
    a, da = PERF.evaluate(1.0, 1)
    previous_term, previous_psi = np.inf, np.inf
    for magnitude in [1e-2, 1e-4, 1e-8, 1e-16, 1e-300]:
        for sign in (-1.0, 1.0):
            s, psi = ppt_surface([sign * magnitude], [1.0], a, da, k1=1.0, k2=1.0, alpha=100.0)
            term = abs(s[0] - 1.0)
            assert np.isfinite(psi[0])
            assert term <= previous_term and abs(psi[0]) <= previous_psi
        previous_term, previous_psi = term, abs(psi[0])
    assert previous_term < 1e-297 and previous_psi < 0.1


# ------------------------------------------------------------------------ bound violations


@pytest.mark.parametrize("ratio", [1.0, 1.0001, 5.0])
@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_bound_violation_names_joint_time_error_and_bound(ratio, sign):
    """|e| >= a raises BoundViolationError with the joint, t, |e| and a."""
    t = 2.5
    a, da = PERF.evaluate(t, 3)
    e = np.array([0.0, 0.5 * a[1], sign * ratio * a[2]])
    with pytest.raises(BoundViolationError) as info:
        ppt_surface(e, np.zeros(3), a, da, t=t, joint_names=["hip", "knee", "ankle"])
    err = info.value
    assert isinstance(err, UwrctlError)
    assert err.joint == "ankle"
    assert err.time == t
    assert err.error == pytest.approx(ratio * a[2], rel=1e-15)
    assert err.bound == pytest.approx(a[2], rel=1e-15)
    message = str(err)
    assert "ankle" in message and "2.5" in message
    assert f"{ratio * a[2]:.6g}" in message and f"{a[2]:.6g}" in message


def test_bound_violation_reports_the_first_joint_outside():
    """With several joints outside, the first one in coordinate order is named."""
    a, da = PERF.evaluate(0.0, 3)
    with pytest.raises(BoundViolationError) as info:
        ppt_surface(np.array([0.1, -4.0, 5.0]), np.zeros(3), a, da, t=0.0,
                    joint_names=("a", "b", "c"))
    assert info.value.joint == "b"


def test_nonpositive_bound_is_a_parameter_error():
    """a(t) <= 0 or non-finite: ParameterError (a defines the envelope, it is not a state)."""
    for a in ([0.1, 0.0], [0.1, -1.0], [0.1, np.nan], [np.inf, 0.1]):
        with pytest.raises(ParameterError):
            ppt_surface([0.0, 0.0], [0.0, 0.0], a, [0.0, 0.0])
    with pytest.raises(ParameterError):
        ppt_surface([0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, np.nan])


def test_surface_shape_errors():
    """Mismatched shapes raise ShapeError naming the array and both shapes."""
    with pytest.raises(ShapeError, match=r"de must have shape \(2,\), got \(3,\)"):
        ppt_surface([0.1, 0.2], [0.0, 0.0, 0.0], [1.0, 1.0], [0.0, 0.0])
    with pytest.raises(ShapeError, match=r"e must have shape"):
        ppt_surface(np.zeros((2, 2)), np.zeros(2), np.ones(2), np.zeros(2))


# ------------------------------------------------------------------------ sigma, sig


def test_sigma_is_the_printed_logistic_form():
    """(11): sigma(x) = (e^{alpha x} - 1)/(e^{alpha x} + 1) = tanh(alpha x / 2)."""
    x = np.linspace(-3.0, 3.0, 601)
    for alpha in (0.5, 1.0, 7.0, 100.0):
        z = np.clip(alpha * x, -700.0, 700.0)  # e^z stays finite; the ratio is +-1 beyond
        printed = (np.exp(z) - 1.0) / (np.exp(z) + 1.0)
        np.testing.assert_allclose(sigma(x, alpha), printed, rtol=1e-12, atol=1e-15)
        kernel = np.array([kern.sigma(v, alpha) for v in x])
        np.testing.assert_allclose(kernel, printed, rtol=1e-12, atol=1e-15)
        # its slope and sigma(x)/x, which Psi uses
        h = 1e-6 / alpha
        slope = np.array([kern.sigma_prime(v, alpha) for v in x])
        fd = (sigma(x + h, alpha) - sigma(x - h, alpha)) / (2 * h)
        np.testing.assert_allclose(slope, fd, rtol=1e-6, atol=1e-9 * alpha)
    for alpha in (1.0, 100.0):
        for v in (1e-12, 1e-6, 1e-5, 1e-3, 0.3, -2e-6, -0.7):
            z = math.expm1(alpha * v)  # e^{alpha v} - 1 without cancellation
            assert kern.sigma_over_x(v, alpha) == pytest.approx(z / (z + 2.0) / v, rel=1e-12)
        assert kern.sigma_over_x(0.0, alpha) == alpha / 2.0


def test_sig_power():
    """sig^k(x) = |x|^k sgn(x), with sig^k(0) = 0."""
    x = np.array([-2.5, -1.0, -0.3, -1e-9, 0.0, 1e-9, 0.3, 1.0, 2.5])
    for k in (0.6, 1.0, 1.4, 1.8, 2.0 - 1.8, 0.8):
        expected = np.array([abs(v) ** k * (1.0 if v > 0 else -1.0 if v < 0 else 0.0)
                             for v in x])
        np.testing.assert_allclose(sig(x, k), expected, rtol=1e-15, atol=0)
        np.testing.assert_allclose([kern.sig(v, k) for v in x], expected, rtol=1e-15, atol=0)
    assert sig(0.0, 0.6) == 0.0
    assert sig(-4.0, 0.5) == -2.0 and sig(4.0, 0.5) == 2.0
    # odd: sig^k(-x) = -sig^k(x)
    np.testing.assert_array_equal(sig(-x, 1.4), -sig(x, 1.4))


def test_integral_surface_step():
    """(33): s_I advances by s dt; dt must be positive."""
    np.testing.assert_allclose(integral_surface_step([0.1, -0.2], [2.0, 4.0], 0.01),
                               [0.12, -0.16], rtol=1e-15)
    for dt in (0.0, -1e-3, np.nan):
        with pytest.raises(ParameterError):
            integral_surface_step([0.0], [1.0], dt)
