"""Issue 26, item 1: what the settling time does as the initial error grows.

paper-4.1's leg and reference without faults or disturbance. Measured (tools/claims.py,
docs/claims.md): for both PPTSMC the settling time to ||e||_1 <= 1e-3 grows with e(0) but
stays below the exact time on the surface s = 0 from a(0) to that level (a ceiling set by
the envelope, not a plateau); a classical terminal SMC's grows like its closed form
|e0|^(1 - 1/g), a linear SMC's like ln(e0), neither with a ceiling.
"""

from __future__ import annotations

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control import bounds
from uwrctl_pin.control.classical_tsmc import ClassicalTerminalSMC
from uwrctl_pin.control.linear_smc import LinearSMC

REFERENCE = u.SinusoidReference(amplitude=[np.pi / 20, np.pi / 15], frequency=[np.pi, np.pi],
                                offset=[np.pi / 10, 0.0])
LEVEL = 1e-3


def settle(ctrl, x, duration):
    """Time after which ||e||_1 <= LEVEL, from e(0) = (x, -x), zero velocity error."""
    q_d, v_d, _ = REFERENCE.evaluate(0.0)
    result = u.simulate(ctrl, REFERENCE, q_d + np.array([x, -x]), v_d,
                        settings=u.SimulationSettings(duration=duration))
    assert result.metrics["completed"]
    E = np.sum(np.abs(result.e), axis=1)
    above = np.flatnonzero(E > LEVEL)
    assert above.size == 0 or above[-1] + 1 < E.size, "did not settle"
    return 0.0 if above.size == 0 else float(result.t[above[-1] + 1])


@pytest.mark.parametrize("cls", [u.NonsingularPPTSMC, u.IntegralPPTSMC])
def test_ppt_settling_grows_with_e0_below_the_surface_ceiling(paper_leg, cls):
    """Paper envelope a(0) = 3.01: settling rises with e(0) up to 0.99 a(0), below 3.31 s."""
    ceiling = bounds.surface_time(1.0, 1.0, 100.0, 3.01, 3.01, LEVEL)
    times = [settle(cls(paper_leg), x, 3.5) for x in (1e-3, 0.1, 0.99 * 3.01)]
    assert times == sorted(times)
    assert times[-1] > 5 * times[0]  # no plateau: it grows 17-fold over the range
    assert times[-1] < ceiling


def test_classical_tsmc_settling_follows_its_finite_time_law(paper_leg):
    """On s = 0: t = |e0|^(1-1/g) / (beta^(1/g) (1 - 1/g)); grows with e0, no ceiling."""
    times, predicted = [], []
    for x in (0.1, 1.0, 4.0):
        ctrl = ClassicalTerminalSMC(paper_leg, eta=2.0, boundary_width=1e-3)
        times.append(settle(ctrl, x, 4.0))
        predicted.append(float(ctrl.sliding_time(x)))
    assert times == sorted(times)
    # Reaching is short and the level is not 0: within 0.15 s of the closed form.
    np.testing.assert_allclose(times, predicted, atol=0.15)


def test_linear_smc_settling_grows_like_the_log_of_e0(paper_leg):
    """On s = 0, e = e0 exp(-c t): settling rises by ln(ratio)/c between two e0."""
    t_small = settle(LinearSMC(paper_leg), 0.01, 4.0)
    t_large = settle(LinearSMC(paper_leg), 1.0, 4.0)
    c = LinearSMC(paper_leg).gains.c
    assert t_large - t_small == pytest.approx(np.log(100.0) / c, abs=0.15)
