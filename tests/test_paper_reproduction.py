"""The paper's Sect. 4 from the shipped scenarios: what must hold (issue 4) and Table 2."""

import math

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.results.folders import PAPER_TABLE2


@pytest.fixture(scope="module")
def table2():
    return {name: u.run_scenario("paper-4.3", controller=name) for name in PAPER_TABLE2}


def test_shipped_scenarios_hold_the_papers_values():
    s41, s42, s43 = (u.load_scenario(n) for n in ("paper-4.1", "paper-4.2", "paper-4.3"))
    assert {"paper-4.1", "paper-4.2", "paper-4.3"} <= set(u.scenario_names())
    np.testing.assert_allclose(s41.q0, [4 * math.pi / 5, -2 * math.pi / 3])
    np.testing.assert_allclose(s43.q0, [math.pi / 15, math.pi / 10])
    q_d, _, _ = s41.reference.evaluate(0.5)
    np.testing.assert_allclose(q_d, [math.pi / 20 + math.pi / 10, math.pi / 15])
    q_d, _, _ = s43.reference.evaluate(1.0)
    np.testing.assert_allclose(q_d, [math.pi / 10 + math.pi / 20,
                                     math.pi / 15 * math.sin(math.pi + math.pi / 5)
                                     + math.pi / 10])
    (f41,), (f43,) = s41.faults, s43.faults
    assert (f41.onset, f41.effectiveness, tuple(f41.bias)) == (10.0, 0.6, (15.0, 5.0))
    assert (f43.onset, f43.effectiveness, tuple(f43.bias)) == (10.0, 0.7, (5.0, 0.0))
    assert s41.controller == "nonsingular" and s42.controller == "integral"
    a0, _ = s41.performance.evaluate(0.0, 2)
    np.testing.assert_allclose(a0, 3.01)
    assert s41.settings.duration == 20.0 and s41.settings.dt == 1e-3
    assert s41.disturbance.fraction == 0.05
    assert s43.gains["aftsmc"]["mu_T"] == 1.8 and s43.gains["asmc"]["lambda_L"] == 1.0


@pytest.mark.parametrize("scenario", ["paper-4.1", "paper-4.2"])
@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
def test_sect_41_42_bound_kept_and_converged(scenario, controller):
    result = u.run_scenario(scenario, controller=controller)
    assert result.metrics["completed"]
    assert np.all(np.abs(result.e) < result.bound)
    norm = np.abs(result.e).sum(axis=1)
    assert norm[result.t >= 3.0].max() < 0.01
    # Bounded after the faults at 10 s: no growth over the last 5 s.
    late, mid = norm[result.t >= 15.0].max(), norm[(result.t >= 10.0) & (result.t < 15.0)].max()
    assert late <= 1.5 * mid


@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
def test_table2_pptsmc_rows(table2, controller):
    ours, paper = table2[controller].metrics, PAPER_TABLE2[controller]
    assert abs(ours["E1"] / paper["E1"] - 1) <= 0.25
    assert abs(ours["T0"] / paper["T0"] - 1) <= 0.25
    assert 1 / 3 <= ours["E2"] / paper["E2"] <= 3


def test_table2_e1_order(table2):
    e1 = [table2[name].metrics["E1"] for name in ("asmc", "aftsmc", "nonsingular", "integral")]
    assert e1 == sorted(e1, reverse=True)


def test_table2_window_is_recorded(table2):
    for result in table2.values():
        window = result.metrics["window"]
        assert window["start"] == 2.0 and window["end"] is None
        assert "E2 = max E" in window["definition"]
