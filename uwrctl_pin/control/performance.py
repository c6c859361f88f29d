"""Performance functions a(t): the prescribed envelope |e_i(t)| < a_i(t) of the errors.

Definition 1 of the paper: a smooth, positive, decreasing function with a positive limit.
A controller evaluates ``a(t)`` and ``da/dt`` once per tick for all p joints.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from .performance_kernels import exponential_bound

__all__ = ["PerformanceFunction", "ExponentialPerformance", "ConstantPerformance"]


def _per_joint(name: str, value: ArrayLike, p: int) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return np.full(p, float(array))
    if array.shape != (p,):
        raise ParameterError(
            f"performance parameter {name} must be a scalar or have shape ({p},), "
            f"got shape {array.shape}"
        )
    return array.copy()


class PerformanceFunction(ABC):
    """A per-joint envelope a(t) [rad or m] with its time derivative.

    Subclass it and implement :meth:`evaluate` for a user-defined envelope; a(t) must stay
    positive (the controllers check it every tick) and should decrease (Definition 1).
    """

    @abstractmethod
    def evaluate(self, t: float, p: int) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(a(t), da/dt(t))``, each of shape (p,) [rad, rad/s]."""

    def evaluate_into(self, t: float, a: np.ndarray, da: np.ndarray) -> None:
        """Write a(t) and da/dt into preallocated arrays (override for speed).

        Raises:
            ParameterError: :meth:`evaluate` did not return two real arrays of shape (p,)
                (a scalar stands for the same value on every joint).
        """
        p = a.shape[0]
        result = self.evaluate(t, p)
        if not (isinstance(result, tuple | list) and len(result) == 2):
            raise ParameterError(
                f"performance function {type(self).__name__}: evaluate(t, p) must return "
                f"(a, da/dt), got "
                f"{type(result).__name__} {result!r:.60}"
            )
        for name, value, target in (("a(t)", result[0], a), ("da/dt", result[1], da)):
            try:
                array = None if np.iscomplexobj(value) else np.asarray(value, dtype=float)
            except (TypeError, ValueError, OverflowError):
                array = None
            if array is None or array.shape not in ((), (p,)):
                raise ParameterError(
                    f"performance function {type(self).__name__}: evaluate(t, p = {p}) must "
                    f"return {name} as real "
                    f"numbers of shape ({p},), got {type(value).__name__} {value!r:.60}"
                )
            target[:] = array

    def __call__(self, t: float, p: int) -> np.ndarray:
        """a(t), shape (p,)."""
        return self.evaluate(t, p)[0]

    def kernel_form(self, p: int) -> dict[str, np.ndarray] | None:
        """Parameters of a built-in compiled form for p joints, or None (the default).

        A controller whose tick kernel can evaluate the envelope itself (the exponential
        bound (46), one call less per tick) asks for this at construction. A class returns
        its parameters only while its behaviour is exactly the built-in one; None means
        the controller calls :meth:`evaluate_into` every tick, so a user's class or a
        subclass that overrides :meth:`evaluate` / :meth:`evaluate_into` always runs its
        own methods.
        """
        return None


class ExponentialPerformance(PerformanceFunction):
    """(46): ``a_i(t) = b1 exp(-b2 t) + b3``, so a(0) = b1 + b3 and a(inf) = b3.

    Args:
        b1: Initial width above the floor [rad], >= 0 (scalar or one per joint).
        b2: Decay rate [1/s], > 0.
        b3: Final width [rad], > 0.
    """

    def __init__(self, b1=3.0, b2=1.0, b3=0.01):
        arrays = {}
        for name, value in (("b1", b1), ("b2", b2), ("b3", b3)):
            try:
                array = None if np.iscomplexobj(value) else np.asarray(value, dtype=float)
            except (TypeError, ValueError, OverflowError):
                array = None
            if array is None or array.ndim > 1:
                raise ParameterError(f"performance parameter {name} must be a number or one "
                                     f"per joint, got {value!r:.60}")
            if not np.all(np.isfinite(array)):
                raise ParameterError(
                    f"performance parameter {name} must be finite, got {value!r:.60}")
            arrays[name] = array
        if np.any(arrays["b1"] < 0):
            raise ParameterError(f"performance parameter b1 must be >= 0, got {b1!r}")
        if np.any(arrays["b2"] <= 0):
            raise ParameterError(f"performance parameter b2 must be > 0, got {b2!r}")
        if np.any(arrays["b3"] <= 0):
            raise ParameterError(f"performance parameter b3 must be > 0, got {b3!r}")
        self.b1, self.b2, self.b3 = b1, b2, b3
        self._p = -1

    def _bind(self, p: int) -> None:
        if p != self._p:
            self._b1 = _per_joint("b1", self.b1, p)
            self._b2 = _per_joint("b2", self.b2, p)
            self._b3 = _per_joint("b3", self.b3, p)
            self._p = p

    def per_joint(self, p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(b1, b2, b3) as arrays of shape (p,)."""
        self._bind(p)
        return self._b1.copy(), self._b2.copy(), self._b3.copy()

    def kernel_form(self, p: int) -> dict[str, np.ndarray] | None:
        """``{"b1", "b2", "b3"}`` per joint, shape (p,) each; None for a subclass.

        None when a subclass overrides :meth:`evaluate` or :meth:`evaluate_into`: then its
        methods run.
        """
        cls = type(self)
        if (cls.evaluate is not ExponentialPerformance.evaluate
                or cls.evaluate_into is not ExponentialPerformance.evaluate_into):
            return None
        b1, b2, b3 = self.per_joint(p)
        return {"b1": b1, "b2": b2, "b3": b3}

    def evaluate(self, t: float, p: int) -> tuple[np.ndarray, np.ndarray]:
        """a(t) and da/dt, shape (p,)."""
        a, da = np.empty(p), np.empty(p)
        self.evaluate_into(t, a, da)
        return a, da

    def evaluate_into(self, t: float, a: np.ndarray, da: np.ndarray) -> None:
        """Write a(t) and da/dt into a and da."""
        self._bind(a.shape[0])
        exponential_bound(float(t), self._b1, self._b2, self._b3, a, da)

    def __repr__(self) -> str:
        # Plain numbers (what a user writes): numpy's array repr costs about 0.2 ms per
        # array, and a sweep describes every run's envelope.
        def plain(value: Any) -> Any:
            return value.tolist() if isinstance(value, np.ndarray) else value

        return (f"ExponentialPerformance(b1={plain(self.b1)!r}, b2={plain(self.b2)!r}, "
                f"b3={plain(self.b3)!r})")


class ConstantPerformance(PerformanceFunction):
    """A constant envelope a_i(t) = width [rad] (> 0), da/dt = 0."""

    def __init__(self, width=0.1):
        try:
            array = np.asarray(width, dtype=float)
        except (TypeError, ValueError, OverflowError):
            array = np.array(np.nan)
        if array.ndim > 1 or not np.all(np.isfinite(array)) or np.any(array <= 0):
            raise ParameterError(
                f"constant performance width must be finite numbers > 0 (a scalar or one per "
                f"joint), got {width!r}")
        self.width = width

    def evaluate(self, t: float, p: int) -> tuple[np.ndarray, np.ndarray]:
        """a(t) = width and da/dt = 0, shape (p,)."""
        return _per_joint("width", self.width, p), np.zeros(p)

    def __repr__(self) -> str:
        return f"ConstantPerformance(width={self.width!r})"
