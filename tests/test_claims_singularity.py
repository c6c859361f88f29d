"""Issue 26, item 2: the nonsingular law is bounded as e, de, s -> 0; a classical TSMC is not.

One tick of a fresh controller at q = q_d + e, v = v_d + de with |e|/a down to 1e-12 (both
signs, de = 0 and de = e / 1 s), at t = 0 (a = 3.01) and on the envelope's floor.
"""

from __future__ import annotations

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control.classical_tsmc import ClassicalTerminalSMC, TSMCForm, singular_term
from uwrctl_pin.exceptions import ParameterError

REFERENCE = u.SinusoidReference(amplitude=[np.pi / 20, np.pi / 15], frequency=[np.pi, np.pi],
                                offset=[np.pi / 10, 0.0])


def tick(ctrl, t, e, de):
    """The first torque of ``ctrl`` reset at q = q_d(t) + e, v = v_d(t) + de."""
    q_d, v_d, a_d = REFERENCE.evaluate(t)
    q, v = q_d + np.asarray(e, float), v_d + np.asarray(de, float)
    ctrl.reset(t, q, v, q_d, v_d)
    return ctrl.update(t, q, v, q_d, v_d, a_d, 1e-3)


@pytest.mark.parametrize("cls", [u.NonsingularPPTSMC, u.IntegralPPTSMC])
@pytest.mark.parametrize("t", [0.0, 50.0])
def test_ppt_torque_is_bounded_and_continuous_as_e_goes_to_zero(paper_leg, cls, t):
    """|tau(e) - tau(0)| falls with |e| (like |s|^mu) and is < 1e-4 N m at |e|/a = 1e-12."""
    ctrl = cls(paper_leg)
    a = float(ctrl.performance(t, 2)[0])
    zero = tick(ctrl, t, [0.0, 0.0], [0.0, 0.0])
    assert np.all(np.isfinite(zero))
    for sign in (1.0, -1.0):
        for de_scale in (0.0, 1.0):
            deviations = []
            for size in (1e-3, 1e-6, 1e-9, 1e-12):
                e = np.array([sign * size * a, -sign * size * a])
                tau = tick(ctrl, t, e, de_scale * e)
                assert np.all(np.isfinite(tau))
                deviations.append(float(np.max(np.abs(tau - zero))))
            assert all(b < a_ for a_, b in zip(deviations, deviations[1:], strict=False))
            assert deviations[-1] < 1e-4


def test_ppt_torque_is_unbounded_at_the_envelope_edge(paper_leg):
    """The barrier: the torque grows without bound as |e| -> a (by design, not at e = 0)."""
    ctrl = u.NonsingularPPTSMC(paper_leg)
    a = float(ctrl.performance(0.0, 2)[0])
    peaks = [float(np.max(np.abs(tick(ctrl, 0.0, [(1 - gap) * a, 0.0], [0.0, 0.0]))))
             for gap in (1e-2, 1e-4, 1e-6)]
    assert peaks[0] < peaks[1] < peaks[2]
    assert peaks[2] > 1e3 * peaks[0]


def test_the_singular_term_of_a_classical_tsmc_blows_up():
    """beta r |e|^(r-1) de grows like |e|^(r-1) and is infinite at e = 0 with de != 0."""
    beta, r, de = 3.0, 0.6, 1e-2
    values = [singular_term(e, de, beta, r) for e in (1e-6, 1e-9, 1e-12)]
    assert values[0] == pytest.approx(beta * r * 1e-6 ** (r - 1) * de)
    assert values[1] / values[0] == pytest.approx(1e3 ** (1 - r), rel=1e-12)
    assert values[2] / values[1] == pytest.approx(1e3 ** (1 - r), rel=1e-12)
    assert singular_term(0.0, de, beta, r) == np.inf
    assert singular_term(0.0, -de, beta, r) == -np.inf
    assert singular_term(0.0, 0.0, beta, r) == 0.0


def test_the_singular_tsmc_torque_blows_up_and_fails_at_zero(paper_leg):
    """Its torque at e = 1e-12 is > 100x that at e = 1e-3; at e = 0 it is infinite."""
    ctrl = ClassicalTerminalSMC(paper_leg, form=TSMCForm.SINGULAR)
    small = np.max(np.abs(tick(ctrl, 0.0, [1e-12, 1e-12], [1e-2, 1e-2])))
    moderate = np.max(np.abs(tick(ctrl, 0.0, [1e-3, 1e-3], [1e-2, 1e-2])))
    assert small > 100 * moderate
    with pytest.raises(u.SimulationError, match="non-finite torque"):
        tick(ctrl, 0.0, [0.0, 0.0], [1e-2, 1e-2])
    # The nonsingular form is finite there.
    fine = ClassicalTerminalSMC(paper_leg, form=TSMCForm.NONSINGULAR)
    assert np.all(np.isfinite(tick(fine, 0.0, [0.0, 0.0], [1e-2, 1e-2])))


def test_classical_tsmc_torque_is_its_law(paper_leg, rng):
    """tau = M (qdd_d - equivalent - k s - eta tanh(s/w)) + C qd + g, both forms."""
    for form in TSMCForm:
        ctrl = ClassicalTerminalSMC(paper_leg, form=form)
        g, power, w = ctrl.gains, ctrl.power, ctrl.boundary_width
        for _ in range(5):
            e, de = rng.uniform(-0.5, 0.5, 2), rng.uniform(-1, 1, 2)
            tau = tick(ctrl, 0.3, e, de)
            q_d, v_d, a_d = REFERENCE.evaluate(0.3)
            M, bias = paper_leg.mass_and_bias(q_d + e, v_d + de)
            if form is TSMCForm.NONSINGULAR:
                s = e + np.abs(de) ** power * np.sign(de) / g.beta
                eq = g.beta / power * np.abs(de) ** (2 - power) * np.sign(de)
            else:
                s = de + g.beta * np.abs(e) ** power * np.sign(e)
                eq = g.beta * power * np.abs(e) ** (power - 1) * de
            acc = a_d - eq - g.k * s - g.eta * np.tanh(s / w)
            np.testing.assert_allclose(tau, M @ acc + bias, rtol=1e-10, atol=1e-10)


def test_classical_tsmc_refuses_a_power_outside_its_form(paper_leg):
    """Nonsingular needs 1 < power < 2, singular 0 < power < 1; the message names both."""
    with pytest.raises(ParameterError, match=r"power must lie in \(1, 2\).*0.5"):
        ClassicalTerminalSMC(paper_leg, power=0.5)
    with pytest.raises(ParameterError, match=r"power must lie in \(0, 1\).*1.5"):
        ClassicalTerminalSMC(paper_leg, form="singular", power=1.5)
    with pytest.raises(ParameterError, match="form must be one of"):
        ClassicalTerminalSMC(paper_leg, form="fast")
