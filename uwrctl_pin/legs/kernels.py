"""Compiled helper of :class:`~uwrctl_pin.legs.leg.Leg` (numba; see :mod:`uwrctl_pin._kernels`)."""

from __future__ import annotations

import math

from .._kernels import jit

__all__ = ["leg_configuration"]


@jit
def leg_configuration(q, idx_q, nq, config):
    """Pinocchio's configuration of leg coordinates: (cos, sin) for a continuous joint."""
    for k in range(q.shape[0]):
        i = idx_q[k]
        if nq[k] == 2:
            config[i] = math.cos(q[k])
            config[i + 1] = math.sin(q[k])
        else:
            config[i] = q[k]
