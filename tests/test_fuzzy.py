"""The IT2FNN activations (5)-(7) with the paper's rule base (45).

The reference activations are written out in the plain form of the paper: Gaussian lower
and upper memberships ``exp(-(x_k - c_k)^2 / (2 sigma))`` (sigma unsquared, 1 and 2), the
product t-norm over the m = 2p inputs x = [q, qd], and
``phi_i = (f_lo_i + f_up_i) / sum_j (f_lo_j + f_up_j)``; no log domain.
"""

from __future__ import annotations

import numpy as np
import pytest

from uwrctl_pin import NonFiniteError, ParameterError, ShapeError, UwrctlError
from uwrctl_pin.control.fuzzy import IT2FNN, default_centres

# (45): c_1^1 = c_2^1 = c_3^1 = c_4^1 = c_1^2 = c_2^2 = c_3^3 = c_4^3 = 4, the others -4.
# Rows are rules i = 1..4, columns inputs k = 1..4 (x = [q1, q2, qd1, qd2]).
PAPER_CENTRES = np.array([
    [4.0, 4.0, 4.0, 4.0],
    [4.0, 4.0, -4.0, -4.0],
    [-4.0, -4.0, 4.0, 4.0],
    [-4.0, -4.0, -4.0, -4.0],
])


def naive_phi(x, centres, sigma_lower, sigma_upper):
    """(5)-(7) exactly as printed: products of Gaussian memberships, then normalise."""
    x = np.asarray(x, dtype=float)
    centres = np.asarray(centres, dtype=float)
    n_rules, m = centres.shape
    sl = np.broadcast_to(np.asarray(sigma_lower, dtype=float), centres.shape)
    su = np.broadcast_to(np.asarray(sigma_upper, dtype=float), centres.shape)
    f_lo = np.ones(n_rules)
    f_up = np.ones(n_rules)
    for i in range(n_rules):
        for k in range(m):
            f_lo[i] *= np.exp(-((x[k] - centres[i, k]) ** 2) / (2.0 * sl[i, k]))
            f_up[i] *= np.exp(-((x[k] - centres[i, k]) ** 2) / (2.0 * su[i, k]))
    return (f_lo + f_up) / np.sum(f_lo + f_up)


# ------------------------------------------------------------------------ the paper's rules


def test_default_centres_are_those_of_45():
    """default_centres(2) is the centre table of (45)."""
    np.testing.assert_array_equal(default_centres(2), PAPER_CENTRES)
    np.testing.assert_array_equal(IT2FNN.paper(2).centres, PAPER_CENTRES)


@pytest.mark.parametrize("p", [1, 3, 6])
def test_default_centres_pattern_for_any_p(p):
    """For p joints: (q-part, qd-part) = (+,+), (+,-), (-,+), (-,-) times 4, shape (4, 2p)."""
    c = default_centres(p)
    assert c.shape == (4, 2 * p)
    pattern = [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    for i, (q_sign, v_sign) in enumerate(pattern):
        np.testing.assert_array_equal(c[i, :p], 4.0 * q_sign)
        np.testing.assert_array_equal(c[i, p:], 4.0 * v_sign)
    np.testing.assert_array_equal(default_centres(p, magnitude=2.5), 2.5 / 4.0 * c)


def test_default_centres_rejects_no_joints():
    """p < 1 is a ParameterError naming p."""
    with pytest.raises(ParameterError, match="p must be >= 1, got 0"):
        default_centres(0)


def test_paper_widths():
    """sigma_lower = 1, sigma_upper = 2 for every rule and input, as in (45)."""
    fnn = IT2FNN.paper(2)
    np.testing.assert_array_equal(fnn.sigma_lower, np.ones((4, 4)))
    np.testing.assert_array_equal(fnn.sigma_upper, np.full((4, 4), 2.0))
    assert fnn.n_rules == 4 and fnn.n_inputs == 4


@pytest.mark.parametrize("x", [[0.3, -0.2, 1.0, 0.5], [2.0, 2.0, -1.0, 3.0]])
def test_phi_by_hand_for_the_paper_rules(x):
    """phi of the library equals (5)-(7) evaluated by hand with (45)'s rules and widths."""
    x = np.array(x)
    f_lo = np.empty(4)
    f_up = np.empty(4)
    for i in range(4):
        f_lo[i] = np.prod(np.exp(-((x - PAPER_CENTRES[i]) ** 2) / (2.0 * 1.0)))
        f_up[i] = np.prod(np.exp(-((x - PAPER_CENTRES[i]) ** 2) / (2.0 * 2.0)))
    expected = (f_lo + f_up) / np.sum(f_lo + f_up)
    phi = IT2FNN.paper(2).phi(x)
    np.testing.assert_allclose(phi, expected, rtol=1e-12, atol=0)
    assert phi.sum() == pytest.approx(1.0, abs=1e-15)
    assert np.all(phi > 0)


def test_phi_known_values():
    """Two values worked out independently of the code (exact exponent sums)."""
    fnn = IT2FNN.paper(2)
    # At x = 0 every input is 4 from every centre: all rules fire equally.
    np.testing.assert_allclose(fnn.phi(np.zeros(4)), np.full(4, 0.25), rtol=1e-15)
    # x = [4, 4, 0, 0]: rules 1 and 2 have squared distance 32, rules 3 and 4 have 160.
    lo_near, up_near = np.exp(-32 / 2), np.exp(-32 / 4)
    lo_far, up_far = np.exp(-160 / 2), np.exp(-160 / 4)
    near = lo_near + up_near
    far = lo_far + up_far
    expected = np.array([near, near, far, far]) / (2 * near + 2 * far)
    np.testing.assert_allclose(fnn.phi([4.0, 4.0, 0.0, 0.0]), expected, rtol=1e-12)


def test_phi_sums_to_one_on_random_inputs(rng):
    """phi is a partition of unity with nonnegative entries, and equals the naive form."""
    fnn = IT2FNN.paper(2)
    for _ in range(200):
        x = rng.normal(0.0, 3.0, 4)
        phi = fnn.phi(x)
        assert phi.sum() == pytest.approx(1.0, abs=1e-14)
        assert np.all(phi >= 0)
        np.testing.assert_allclose(phi, naive_phi(x, PAPER_CENTRES, 1.0, 2.0), rtol=1e-10)


def test_output_is_w_transpose_phi(rng):
    """output(W, x) = W^T phi(x), shape (p,)."""
    fnn = IT2FNN.paper(2)
    W = rng.normal(size=(4, 2))
    x = np.array([0.3, -0.2, 1.0, 0.5])
    out = fnn.output(W, x)
    assert out.shape == (2,)
    np.testing.assert_allclose(out, W.T @ naive_phi(x, PAPER_CENTRES, 1.0, 2.0), rtol=1e-12)


# ------------------------------------------------------------------------ extreme inputs


def test_naive_formula_underflows_where_the_library_does_not():
    """p = 24 (m = 48), |x| = 1e3: every membership underflows, the naive ratio is 0/0."""
    p = 24
    fnn = IT2FNN.paper(p)
    x = np.concatenate([np.full(p, 1e3), np.full(p, -1e3)])
    with np.errstate(all="ignore"):
        naive = naive_phi(x, fnn.centres, 1.0, 2.0)
    assert np.all(np.isnan(naive))  # 0/0: the printed form cannot be evaluated here
    phi = fnn.phi(x)
    assert np.all(np.isfinite(phi))
    assert phi.sum() == pytest.approx(1.0, abs=1e-15)
    # Rule 2 (q-part +4, qd-part -4) is nearest to x by far.
    np.testing.assert_allclose(phi, [0.0, 1.0, 0.0, 0.0], atol=1e-300)


@pytest.mark.parametrize("q_sign, v_sign, winner", [(1, 1, 0), (1, -1, 1), (-1, 1, 2),
                                                    (-1, -1, 3)])
def test_huge_inputs_select_the_nearest_rule(q_sign, v_sign, winner):
    """At |x| = 1e3 the activation concentrates on the rule whose centre signs match x."""
    p = 24
    x = np.concatenate([np.full(p, q_sign * 1e3), np.full(p, v_sign * 1e3)])
    phi = IT2FNN.paper(p).phi(x)
    assert np.all(np.isfinite(phi)) and phi.sum() == pytest.approx(1.0, abs=1e-15)
    assert phi[winner] == 1.0  # exact: exp(0) over 1 + the others' underflowed zeros


def test_huge_inputs_tied_rules_share_equally():
    """Rules 1 and 2 are equidistant from x = [1e3 (q), 0 (qd)]: phi = [1/2, 1/2, 0, 0]."""
    p = 24
    x = np.concatenate([np.full(p, 1e3), np.zeros(p)])
    with np.errstate(all="ignore"):
        assert np.all(np.isnan(naive_phi(x, default_centres(p), 1.0, 2.0)))
    phi = IT2FNN.paper(p).phi(x)
    np.testing.assert_allclose(phi, [0.5, 0.5, 0.0, 0.0], rtol=1e-15, atol=1e-300)


def test_large_but_representable_inputs_match_the_naive_formula(rng):
    """Where the naive form still works (squared distances ~ 600), both agree."""
    p = 24
    fnn = IT2FNN.paper(p)
    for _ in range(20):
        x = rng.normal(0.0, 2.0, 2 * p)
        naive = naive_phi(x, fnn.centres, 1.0, 2.0)
        assert np.all(np.isfinite(naive))
        phi = fnn.phi(x)
        np.testing.assert_allclose(phi, naive, rtol=1e-9, atol=1e-300)
        assert phi.sum() == pytest.approx(1.0, abs=1e-14)


# ------------------------------------------------------------------------ user rule bases


def test_user_centres_and_widths(rng):
    """N x 2p centres with per-rule, per-input widths: phi equals the by-hand form."""
    centres = np.array([[0.0, 1.0], [-1.0, 0.5], [2.0, -2.0]])  # N = 3, p = 1
    sigma_lower = np.array([[0.5, 1.0], [1.5, 0.25], [1.0, 1.0]])
    sigma_upper = np.array([[1.0, 2.0], [3.0, 0.5], [4.0, 2.0]])
    fnn = IT2FNN(centres, sigma_lower, sigma_upper)
    assert fnn.n_rules == 3 and fnn.n_inputs == 2
    for x in ([0.2, 0.4], [-1.5, 3.0], [5.0, -5.0]):
        x = np.array(x)
        f_lo = np.array([np.prod(np.exp(-((x - centres[i]) ** 2) / (2 * sigma_lower[i])))
                         for i in range(3)])
        f_up = np.array([np.prod(np.exp(-((x - centres[i]) ** 2) / (2 * sigma_upper[i])))
                         for i in range(3)])
        np.testing.assert_allclose(fnn.phi(x), (f_lo + f_up) / np.sum(f_lo + f_up), rtol=1e-12)


def test_scalar_and_per_input_widths_broadcast(rng):
    """A scalar width or one width per input (shape (m,)) applies to every rule."""
    centres = rng.normal(size=(5, 4))
    x = rng.normal(size=4)
    widths = np.array([0.5, 1.0, 1.5, 2.0])
    a = IT2FNN(centres, 0.7, 1.9).phi(x)
    np.testing.assert_allclose(a, naive_phi(x, centres, 0.7, 1.9), rtol=1e-12)
    b = IT2FNN(centres, widths, 2 * widths).phi(x)
    np.testing.assert_allclose(b, naive_phi(x, centres, widths, 2 * widths), rtol=1e-12)


def test_widths_are_copies():
    """Mutating the arrays passed in does not change the network."""
    centres = np.zeros((2, 2))
    lower = np.ones((2, 2))
    fnn = IT2FNN(centres, lower, 2.0)
    centres[:] = 9.0
    lower[:] = 9.0
    np.testing.assert_array_equal(fnn.centres, 0.0)
    np.testing.assert_array_equal(fnn.sigma_lower, 1.0)


# ------------------------------------------------------------------------ validation


@pytest.mark.parametrize("centres", [np.zeros(4), np.zeros((0, 4)), np.zeros((4, 0)),
                                     np.zeros((2, 2, 2))])
def test_bad_centre_shapes(centres):
    """Centres must be a non-empty (N, m) array: ShapeError naming the shape given."""
    with pytest.raises(ShapeError, match=r"\(N, m\).*" + r"\(" + r"[0-9, ]*" + r"\)"):
        IT2FNN(centres)


def test_non_finite_centres():
    """NaN or inf centres are a ParameterError."""
    with pytest.raises(ParameterError, match="centres"):
        IT2FNN([[0.0, np.nan]])
    with pytest.raises(ParameterError, match="centres"):
        IT2FNN([[0.0, np.inf]])


@pytest.mark.parametrize("name", ["sigma_lower", "sigma_upper"])
def test_bad_width_shape(name):
    """Widths that do not broadcast to (N, m): ShapeError naming the width and both shapes."""
    kwargs = {name: np.ones((3, 4))}
    with pytest.raises(ShapeError) as info:
        IT2FNN(default_centres(2), **kwargs)
    message = str(info.value)
    assert name in message and "(4, 4)" in message and "(3, 4)" in message


@pytest.mark.parametrize("name", ["sigma_lower", "sigma_upper"])
@pytest.mark.parametrize("value", [0.0, -1.0, np.nan, np.inf])
def test_bad_width_values(name, value):
    """Widths must be positive and finite: ParameterError naming the width and the value."""
    with pytest.raises(ParameterError) as info:
        IT2FNN(default_centres(2), **{name: value})
    assert name in str(info.value) and repr(value) in str(info.value)
    widths = np.ones((4, 4))
    widths[2, 1] = value
    with pytest.raises(ParameterError, match=name):
        IT2FNN(default_centres(2), **{name: widths})


@pytest.mark.parametrize("name", ["sigma_lower", "sigma_upper"])
def test_non_numeric_widths(name):
    """A width that is not a number: ParameterError naming it (not a bare numpy ValueError)."""
    with pytest.raises(ParameterError) as info:
        IT2FNN(default_centres(2), **{name: "wide"})
    assert name in str(info.value) and "wide" in str(info.value)


def test_non_numeric_centres():
    """Centres that are not numbers: ParameterError naming the centres."""
    with pytest.raises(ParameterError, match="centres"):
        IT2FNN([["a", 1.0]])


@pytest.mark.parametrize("x", [np.zeros(3), np.zeros(5), np.zeros((4, 1)), np.zeros(())])
def test_bad_input_shape(x):
    """phi(x) needs x of shape (m,): ShapeError naming expected and given shapes."""
    with pytest.raises(ShapeError) as info:
        IT2FNN.paper(2).phi(x)
    assert "(4,)" in str(info.value) and str(np.shape(x)) in str(info.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input(bad):
    """NaN or inf in x: NonFiniteError (also an UwrctlError)."""
    x = np.array([0.0, bad, 0.0, 0.0])
    with pytest.raises(NonFiniteError) as info:
        IT2FNN.paper(2).phi(x)
    assert isinstance(info.value, UwrctlError)


def test_bad_weight_shape():
    """output needs W of shape (N, p)."""
    with pytest.raises(ShapeError, match=r"W must have shape \(4, p\), got \(3, 2\)"):
        IT2FNN.paper(2).output(np.zeros((3, 2)), np.zeros(4))
