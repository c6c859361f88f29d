"""What every compiled kernel of the package shares: numba settings, status codes, layouts.

The kernels themselves live next to the code they serve (one implementation of every
equation, used by the public building blocks and the tick alike):

* :mod:`uwrctl_pin.legs.kernels`: Pinocchio's configuration of leg coordinates;
* :mod:`uwrctl_pin.control.performance_kernels`: the exponential bound (46);
* :mod:`uwrctl_pin.control.surface_kernels`: sigma (11), sig^k, the PPT surface (10) and Psi;
* :mod:`uwrctl_pin.control.fuzzy_kernels`: the IT2FNN (4)-(8) and the adaptive laws;
* :mod:`uwrctl_pin.control.law_kernels`: the switching function and the four control ticks;
* :mod:`uwrctl_pin.sim.kernels`: the sinusoid reference, the actuator model (2), the log
  and the RK4 arithmetic.

They work on preallocated arrays and report problems through integer status codes that
the Python layer turns into named exceptions:

* ``OK``: all finite, every |e_i| < a_i;
* ``k + 1`` (k >= 0): joint k has |e_k| >= a_k (bound violation);
* ``BAD_BOUND``: some a_i(t) <= 0 or non-finite;
* ``BAD_OUTPUT``: the torque came out non-finite;
* ``BAD_INPUT``: a state or reference entry is NaN or inf;
* ``BAD_TIME``: t is not finite or dt is not a positive number.

Packed parameter vectors are indexed by name through :func:`param_layout` (an ``IntEnum``
that numba freezes to constants), never by literal positions.

Set ``NUMBA_DISABLE_JIT=1`` to run every kernel as plain Python (for debugging).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import IntEnum
from typing import Any

from numba import njit

__all__ = [
    "OK", "BAD_BOUND", "BAD_OUTPUT", "BAD_INPUT", "BAD_TIME",
    "jit", "inline", "all_finite", "param_layout",
]

OK = 0
BAD_BOUND = -1
BAD_OUTPUT = -2
BAD_INPUT = -3
BAD_TIME = -4

#: A compiled kernel, cached on disk so that later processes load it instead of compiling.
jit = njit(cache=True, fastmath=False, nogil=True)
#: A helper of the tick kernels, inlined in numba's IR (a call between compiled functions
#: costs more than some of them do).
inline = njit(cache=True, nogil=True, inline="always")


@jit
def all_finite(x):
    """True when every entry of x is finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


def param_layout(name: str, fields: Sequence[str]) -> Any:
    """The slots of a packed float vector, by name: ``Layout.k1`` is k1's index.

    Written once per kernel family; the Python side packs by the same names
    (``[values[slot.name] for slot in Layout]``) and ``len(Layout)`` is the vector's size.
    The return is an ``IntEnum`` class, typed ``Any`` because its members are made at run
    time (a type checker cannot see ``Layout.k1``).

    Raises:
        ValueError: a field name repeats.
    """
    if len(set(fields)) != len(fields):
        raise ValueError(f"layout {name} repeats a field: {fields}")
    return IntEnum(name, [(field, i) for i, field in enumerate(fields)])
