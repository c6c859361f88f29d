"""External disturbances omega of (1), added to the torque reaching the joints."""

from __future__ import annotations

import numbers
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import cast

import numpy as np

from ..exceptions import NonFiniteError, ParameterError, ShapeError

__all__ = ["Disturbance", "NoDisturbance", "ProportionalDisturbance", "CallableDisturbance"]


class Disturbance(ABC):
    """omega(t, q, qd, tau_actual) [N m], held over one control tick."""

    @abstractmethod
    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The disturbance for the actual torque tau = rho tau_c + tau_b."""

    def kernel_form(self) -> dict[str, float] | None:
        """``{"gain": c}`` when omega is exactly ``c tau`` (compiled into the tick), else None.

        Built-in classes return it only while ``__call__`` is their own: a subclass that
        overrides ``__call__`` gets None, and the simulator calls it every tick.
        """
        return None


class NoDisturbance(Disturbance):
    """omega = 0."""

    def __call__(self, t, q, v, tau):
        """Zero."""
        return np.zeros_like(tau)

    def kernel_form(self) -> dict[str, float] | None:
        """Gain 0 unless ``__call__`` is overridden."""
        return {"gain": 0.0} if type(self).__call__ is NoDisturbance.__call__ else None

    def __repr__(self) -> str:
        return "NoDisturbance()"


class ProportionalDisturbance(Disturbance):
    """The paper's Sect. 4 disturbance ``omega = c (M qdd + C qd + g)``, c = 5 %.

    omega depends on qdd, which depends on omega. Since ``M qdd + C qd + g = tau + omega``
    by (1), ``omega = c (tau + omega)`` solves to ``omega = c / (1 - c) tau`` with tau the
    actual torque ``rho tau_c + tau_b`` (2) (docs/paper-errata.md).

    Args:
        fraction: c, in [0, 1).
    """

    def __init__(self, fraction: float = 0.05):
        # typeshed's float is no numbers.Real; the check is for numpy scalars and bad input
        if not (isinstance(cast(object, fraction), numbers.Real) and 0.0 <= float(fraction) < 1.0):
            raise ParameterError(f"disturbance fraction must lie in [0, 1), got {fraction!r}")
        self.fraction = float(fraction)
        self.gain = self.fraction / (1.0 - self.fraction)

    def __call__(self, t, q, v, tau):
        """C / (1 - c) * tau."""
        return self.gain * tau

    def kernel_form(self) -> dict[str, float] | None:
        """C / (1 - c) unless ``__call__`` is overridden."""
        if type(self).__call__ is not ProportionalDisturbance.__call__:
            return None
        return {"gain": self.gain}

    def __repr__(self) -> str:
        return f"ProportionalDisturbance(fraction={self.fraction})"


class CallableDisturbance(Disturbance):
    """A user function ``omega(t, q, v, tau) -> array (p,)`` [N m]; checked every call."""

    def __init__(self, function: Callable[[float, np.ndarray, np.ndarray, np.ndarray], np.ndarray]):
        if not callable(function):
            raise ParameterError(f"disturbance must be callable, got {function!r}")
        self.function = function

    def __call__(self, t, q, v, tau):
        """The user's omega, validated."""
        omega = np.asarray(self.function(t, q, v, tau), dtype=float)
        if omega.shape != tau.shape:
            raise ShapeError(
                f"disturbance function must return shape {tau.shape}, got {omega.shape}"
            )
        if not np.all(np.isfinite(omega)):
            raise NonFiniteError(f"disturbance function returned NaN or inf at t = {t}: {omega}")
        return omega

    def __repr__(self) -> str:
        return f"CallableDisturbance({getattr(self.function, '__name__', self.function)!r})"
