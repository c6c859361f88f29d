"""The joints' actuators between the commanded and the delivered torque (``[actuators]``).

Without a model the commanded torque reaches the joint in the same instant, at any rate.
:class:`ActuatorModel` gives each joint's drive, in this order:

1. a first-order lag of bandwidth f (``bandwidth_hz``), tau' = 2 pi f (tau_cmd - tau),
   discretised exactly for a command held over the tick:
   tau_(k+1) = tau_cmd + (tau_k - tau_cmd) exp(-2 pi f dt);
2. a rate limit R (``rate_limit`` [N m/s]): |tau_(k+1) - tau_k| <= R dt;
3. the effort saturation of the URDF (``saturate``, default on): |tau| <= effort limit.

The torque delivered over tick k is tau_(k+1), the lag's value at the tick's end (so a
step's delivered torque is 1 - exp(-(k + 1) dt / T) after k + 1 ticks, T = 1/(2 pi f)); the
actuator faults (2) then act on it. :func:`actuate` is the kernel both engines run.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._arrays import is_real
from .._kernels import jit
from ..exceptions import ParameterError

__all__ = ["ActuatorModel", "actuate"]


@jit
def actuate(command, state, alpha, rate_step, effort, saturate):
    """One tick of the drives: ``state`` (the delivered torque) moves toward ``command``.

    The lag (``alpha`` = exp(-2 pi f dt); 0: none), the rate limit (``rate_step`` = R dt; 0:
    none) and the clip at +-``effort`` (when ``saturate``), in that order. Returns whether
    some joint was clipped.
    """
    clipped = False
    for i in range(command.shape[0]):
        x = state[i]
        target = command[i] + (x - command[i]) * alpha
        if rate_step > 0.0:
            change = target - x
            if change > rate_step:
                target = x + rate_step
            elif change < -rate_step:
                target = x - rate_step
        if saturate:
            if target > effort[i]:
                target = effort[i]
                clipped = True
            elif target < -effort[i]:
                target = -effort[i]
                clipped = True
        state[i] = target
    return clipped


def _optional_positive(name: str, value: object, unit: str) -> float | None:
    if value is None:
        return None
    number = float(value) if is_real(value) else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(number) and number > 0.0):
        raise ParameterError(f"{name} must be a finite number > 0 [{unit}] (or absent: "
                             f"none), got {value!r}")
    return number


@dataclasses.dataclass(frozen=True)
class ActuatorModel:
    """The joints' drives (the ``[actuators]`` section).

    Attributes:
        bandwidth_hz: Bandwidth f of the first-order torque lag [Hz] (> 0); None: no lag.
        rate_limit: Largest |d tau/dt| [N m/s] (> 0); None: none.
        saturate: Clip the delivered torque at the URDF's effort limits.

    Raises:
        ParameterError: A bad value, named with it.
    """

    bandwidth_hz: float | None = None
    rate_limit: float | None = None
    saturate: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "bandwidth_hz",
                           _optional_positive("bandwidth_hz", self.bandwidth_hz, "Hz"))
        object.__setattr__(self, "rate_limit",
                           _optional_positive("rate_limit", self.rate_limit, "N m/s"))
        if not isinstance(self.saturate, bool | np.bool_):
            raise ParameterError(f"saturate must be True or False, got {self.saturate!r}")
        object.__setattr__(self, "saturate", bool(self.saturate))

    @property
    def time_constant(self) -> float:
        """T = 1 / (2 pi f) [s] (0 without a lag)."""
        return 0.0 if self.bandwidth_hz is None else 1.0 / (2.0 * math.pi * self.bandwidth_hz)

    def alpha(self, dt: float) -> float:
        """exp(-2 pi f dt), the lag's factor per tick (0 without a lag)."""
        return 0.0 if self.bandwidth_hz is None \
            else math.exp(-2.0 * math.pi * self.bandwidth_hz * dt)

    def rate_step(self, dt: float) -> float:
        """R dt [N m] (0 without a rate limit)."""
        return 0.0 if self.rate_limit is None else self.rate_limit * dt

    def torque_rate(self, effort: np.ndarray) -> np.ndarray | None:
        """The largest |tau'| these drives can produce per joint [N m/s], or None (unbounded).

        The rate limit, else the lag's 2 pi f times the widest step (2 x the effort limit,
        when saturated and finite).
        """
        effort = np.asarray(effort, dtype=float)
        if self.rate_limit is not None:
            return np.full(effort.shape, self.rate_limit)
        if self.bandwidth_hz is not None and self.saturate and np.all(np.isfinite(effort)):
            return 2.0 * math.pi * self.bandwidth_hz * 2.0 * effort
        return None

    def to_table(self) -> dict[str, Any]:
        """The ``[actuators]`` table (round trip)."""
        table: dict[str, Any] = {}
        if self.bandwidth_hz is not None:
            table["bandwidth_hz"] = self.bandwidth_hz
        if self.rate_limit is not None:
            table["rate_limit"] = self.rate_limit
        table["saturate"] = self.saturate
        return table

    def describe(self) -> dict[str, Any]:
        """JSON-ready description."""
        return self.to_table()
