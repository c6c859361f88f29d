"""Compiled form of the exponential performance function (46) (see :mod:`uwrctl_pin._kernels`)."""

from __future__ import annotations

import math

from .._kernels import jit

__all__ = ["exponential_bound"]


@jit
def exponential_bound(t, b1, b2, b3, a, da):
    """(46): a = b1 exp(-b2 t) + b3 and its time derivative, per joint."""
    for i in range(a.shape[0]):
        decay = b1[i] * math.exp(-b2[i] * t)
        a[i] = decay + b3[i]
        da[i] = -b2[i] * decay
