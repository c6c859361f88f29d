"""IT2FNN rule bases beyond the paper's four rules (45).

The paper's rules put every centre at +-4 rad (and rad/s) with sigma_lower = 1 and
sigma_upper = 2. Over a leg's working range (|q|, |qd| below ~1) their log firing strengths
differ by linear functions of the block sums ``q_1 + ... + q_p`` and
``qd_1 + ... + qd_p`` only (``-(x - c)^2 + (x + c)^2 = 4 c x``; exactly for each membership
type, and to about 1e-8 for the interval pair, whose lower memberships weigh e^-16 less),
so W^T phi can only represent functions of those two sums: not buoyancy (``cos q_1``,
``cos(q_1 + q_2)``, ...) nor a drag that depends on each joint's speed.
:func:`working_range_rules` spreads the centres over each joint's range and speed instead
(docs/underwater.md measures both).
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from .fuzzy import IT2FNN

__all__ = ["working_range_rules"]


def working_range_rules(lower: ArrayLike, upper: ArrayLike, max_speed: ArrayLike, levels: int = 3,
                        width_ratio: float = 0.6) -> IT2FNN:
    """A grid rule base over the joints' working ranges and speeds.

    Centres: ``levels`` values evenly spaced over [lower_i, upper_i] for each q_i and over
    [-max_speed_i, max_speed_i] for each qd_i; one rule per combination (levels^(2p) rules,
    81 for p = 2 and 3 levels). Widths (sigma of (45), a variance): sigma_upper = h^2 and
    sigma_lower = (width_ratio h)^2 with h the spacing of that input, so neighbouring rules
    overlap and the footprint of uncertainty is the band between the two.

    Args:
        lower, upper: Working range of each joint [rad], shape (p,), lower < upper.
        max_speed: Largest speed of each joint [rad/s], shape (p,), > 0.
        levels: Centres per input (>= 2).
        width_ratio: Lower-membership width relative to the upper one, in (0, 1].

    Raises:
        ParameterError: Inconsistent ranges, levels < 2 or more than 4096 rules.
    """
    lower = np.atleast_1d(np.asarray(lower, dtype=float))
    upper = np.atleast_1d(np.asarray(upper, dtype=float))
    speed = np.atleast_1d(np.asarray(max_speed, dtype=float))
    p = lower.size
    if upper.shape != (p,) or speed.shape != (p,):
        raise ParameterError(f"lower, upper and max_speed need {p} values each")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
        raise ParameterError(f"working range needs finite lower < upper, got {lower}, {upper}")
    if not (np.all(np.isfinite(speed)) and np.all(speed > 0)):
        raise ParameterError(f"max_speed must be finite and > 0, got {speed}")
    if isinstance(levels, bool) or not isinstance(levels, int) or levels < 2:
        raise ParameterError(f"levels must be an integer >= 2, got {levels!r}")
    if not 0 < width_ratio <= 1:
        raise ParameterError(f"width_ratio must be in (0, 1], got {width_ratio!r}")
    if levels ** (2 * p) > 4096:
        raise ParameterError(f"{levels}^{2 * p} rules is too many; lower levels")
    grids = [np.linspace(lo, hi, levels) for lo, hi in zip(lower, upper, strict=True)]
    grids += [np.linspace(-s, s, levels) for s in speed]
    spacing = np.array([g[1] - g[0] for g in grids])
    centres = np.array(list(itertools.product(*grids)))
    upper_sigma = np.broadcast_to(spacing ** 2, centres.shape)
    lower_sigma = (width_ratio ** 2) * upper_sigma
    return IT2FNN(centres, lower_sigma, upper_sigma)
