"""The paper's leg on Pinocchio equals the closed-form model of the paper's Sect. 4.

M(q), C(q, qd) qd and G(q) of the two-link leg, written out by hand from the paper's
parameters, are compared with ``crba``, ``nonLinearEffects`` - ``computeGeneralizedGravity``
and ``computeGeneralizedGravity`` on random states, and the forward dynamics with a linear
solve of the closed-form model.
"""

from __future__ import annotations

import numpy as np
import pytest

import uwrctl_pin

N_STATES = 250
RTOL = 1e-9

# Sect. 4 of the paper.
J1, J2 = 0.21, 0.42
M1, M2 = 1.02, 1.12
L1, L2 = 1.0, 1.0
G_ACC = 9.8
TH1 = J1 + M2 * L1**2
TH2 = 0.25 * M2 * L2**2 + J2
TH3 = 0.5 * M2 * L1 * L2
TH4 = (0.5 * M1 + M2) * L1
TH5 = 0.5 * M2 * L2


def closed_form_M(q: np.ndarray) -> np.ndarray:
    """Inertia matrix of the paper."""
    c2 = np.cos(q[1])
    return np.array(
        [
            [TH1 + TH2 + 2 * TH3 * c2, TH2 + TH3 * c2],
            [TH2 + TH3 * c2, TH2],
        ]
    )


def closed_form_C(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Coriolis and centrifugal matrix of the paper."""
    s2 = np.sin(q[1])
    return np.array(
        [
            [-TH3 * s2 * qd[1], -TH3 * s2 * (qd[0] + qd[1])],
            [TH3 * s2 * qd[0], 0.0],
        ]
    )


def closed_form_G(q: np.ndarray) -> np.ndarray:
    """Gravity torque of the paper."""
    return np.array(
        [
            TH4 * G_ACC * np.cos(q[0]) + TH5 * G_ACC * np.cos(q[0] + q[1]),
            TH5 * G_ACC * np.cos(q[0] + q[1]),
        ]
    )


def rel_err(actual: np.ndarray, expected: np.ndarray) -> float:
    """Norm-wise relative error ``max|actual - expected| / max|expected|``."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape
    scale = np.max(np.abs(expected))
    assert scale > 0.0, "degenerate reference value; pick another state"
    return float(np.max(np.abs(actual - expected)) / scale)


@pytest.fixture
def states(rng) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random states, q in [-pi, pi]^2 and qd in [-5, 5]^2."""
    qs = rng.uniform(-np.pi, np.pi, (N_STATES, 2))
    qds = rng.uniform(-5.0, 5.0, (N_STATES, 2))
    return list(zip(qs, qds, strict=True))


def test_paper_leg_layout(paper_leg):
    """The bundled paper leg has the paper's two joints and g = 9.8."""
    assert paper_leg.p == 2
    assert paper_leg.model.nq == 2
    assert paper_leg.joint_names == ("J1", "J2")
    np.testing.assert_array_equal(paper_leg.gravity, [0.0, 0.0, -G_ACC])
    assert uwrctl_pin.legs.PAPER_GRAVITY == G_ACC


def test_mass_matrix_equals_closed_form(paper_leg, states):
    """M(q) equals the paper's closed form."""
    worst = max(rel_err(paper_leg.mass_matrix(q), closed_form_M(q)) for q, _ in states)
    assert worst <= RTOL


def test_mass_matrix_is_symmetric(paper_leg, states):
    """M(q) is exactly symmetric."""
    for q, _ in states:
        M = paper_leg.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)


def test_gravity_equals_closed_form(paper_leg, states):
    """G(q) equals the paper's closed form."""
    worst = max(rel_err(paper_leg.gravity_torque(q), closed_form_G(q)) for q, _ in states)
    assert worst <= RTOL


def test_coriolis_vector_equals_closed_form(paper_leg, states):
    """The bias minus the gravity torque is C(q, qd) qd of the paper."""
    worst = 0.0
    for q, qd in states:
        cqd = paper_leg.bias_torque(q, qd) - paper_leg.gravity_torque(q)
        worst = max(worst, rel_err(cqd, closed_form_C(q, qd) @ qd))
    assert worst <= RTOL


def test_coriolis_matrix_times_velocity_equals_closed_form(paper_leg, states):
    """coriolis_matrix(q, qd) @ qd = C(q, qd) qd of the paper."""
    worst = 0.0
    for q, qd in states:
        worst = max(
            worst, rel_err(paper_leg.coriolis_matrix(q, qd) @ qd, closed_form_C(q, qd) @ qd)
        )
    assert worst <= RTOL


def test_coriolis_matrix_equals_closed_form_matrix(paper_leg, states):
    """Pinocchio's C(q, qd) is the paper's matrix itself."""
    # C is not unique; Pinocchio's choice (Christoffel symbols, dM/dt - 2C skew) happens to be
    # the paper's one for this leg, which is why this stronger check holds.
    worst = max(
        rel_err(paper_leg.coriolis_matrix(q, qd), closed_form_C(q, qd)) for q, qd in states
    )
    assert worst <= RTOL


def test_forward_dynamics_equals_closed_form_solve(paper_leg, states, rng):
    """ABA equals solve(M, tau - C qd - G) of the closed form."""
    worst = 0.0
    for q, qd in states:
        tau = rng.uniform(-20.0, 20.0, 2)
        expected = np.linalg.solve(
            closed_form_M(q), tau - closed_form_C(q, qd) @ qd - closed_form_G(q)
        )
        worst = max(worst, rel_err(paper_leg.forward_dynamics(q, qd, tau), expected))
    assert worst <= RTOL


def test_inverse_dynamics_equals_closed_form(paper_leg, states, rng):
    """RNEA equals M qdd + C qd + G of the closed form."""
    worst = 0.0
    for q, qd in states:
        qdd = rng.uniform(-10.0, 10.0, 2)
        expected = closed_form_M(q) @ qdd + closed_form_C(q, qd) @ qd + closed_form_G(q)
        worst = max(worst, rel_err(paper_leg.inverse_dynamics(q, qd, qdd), expected))
    assert worst <= RTOL


def test_closed_form_check_is_sensitive(paper_leg, states):
    """A 0.1 % change of one parameter is detected: the tolerance is not vacuous."""
    q, qd = states[0]
    wrong = closed_form_M(q) + np.diag([0.0, 1e-3 * TH2])
    assert rel_err(paper_leg.mass_matrix(q), wrong) > 1e3 * RTOL


def test_link_masses_and_total(paper_leg):
    """The summary's link masses are the URDF's, 3.16 kg in all."""
    masses = {link.name: link.mass for link in paper_leg.link_masses}
    # link 1 is the equivalent link of the URDF's comment: m' c' = 0.5 m1 l1 and
    # m' c'^2 + Iyy = J1 (m' = 2.04 kg at c' = 0.25 m); link 2 is the paper's.
    assert masses == pytest.approx({"link1": 2.04, "link2": M2})
    assert paper_leg.total_mass == pytest.approx(3.16)
