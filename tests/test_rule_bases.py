"""Rule bases: what the paper's (45) can and cannot tell apart; the working-range grid."""

from __future__ import annotations

import numpy as np
import pytest

from uwrctl_pin.control.fuzzy import IT2FNN
from uwrctl_pin.control.rule_bases import working_range_rules
from uwrctl_pin.exceptions import ParameterError


def test_paper_rules_see_only_the_block_sums():
    """(45)'s phi depends on q1 + q2 and qd1 + qd2 only (-(x-c)^2 + (x+c)^2 = 4 c x): exactly
    for one membership type, to the lower memberships' tiny share for the interval pair."""
    x, y = [0.3, -0.1, 0.5, 0.2], [-0.4, 0.6, 0.1, 0.6]  # the same sums 0.2 and 0.7
    type1 = IT2FNN(IT2FNN.paper(2).centres, 2.0, 2.0)
    np.testing.assert_allclose(type1.phi(x), type1.phi(y), rtol=1e-12)
    fuzzy = IT2FNN.paper(2)
    np.testing.assert_allclose(fuzzy.phi(x), fuzzy.phi(y), rtol=1e-7)
    assert not np.allclose(fuzzy.phi(x), fuzzy.phi([0.3, 0.1, 0.5, 0.2]))


def test_working_range_rules_grid_and_partition():
    fuzzy = working_range_rules([-0.5, 0.0], [0.5, 0.8], [1.0, 1.5], levels=3)
    assert fuzzy.n_rules == 81 and fuzzy.n_inputs == 4
    np.testing.assert_allclose(np.unique(fuzzy.centres[:, 1]), [0.0, 0.4, 0.8])
    np.testing.assert_allclose(fuzzy.sigma_upper[0], [0.25, 0.16, 1.0, 2.25])
    np.testing.assert_allclose(fuzzy.sigma_lower, 0.36 * fuzzy.sigma_upper)
    phi = fuzzy.phi([0.5, 0.8, 1.0, -1.5])  # a corner: its rule fires most
    assert abs(phi.sum() - 1.0) < 1e-12
    corner = np.flatnonzero(np.all(fuzzy.centres == [0.5, 0.8, 1.0, -1.5], axis=1))[0]
    assert np.argmax(phi) == corner


@pytest.mark.parametrize("args, match", [
    (([0.5], [0.0], [1.0]), "lower < upper"),
    (([0.0], [1.0], [0.0]), "max_speed"),
    (([0.0], [1.0], [1.0], 1), "levels"),
    (([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], 5), "too many"),
])
def test_bad_rule_base_input_is_named(args, match):
    with pytest.raises(ParameterError, match=match):
        working_range_rules(*args)
