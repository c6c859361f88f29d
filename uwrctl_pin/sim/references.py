"""Reference trajectories q_d(t) with their velocity and acceleration."""

from __future__ import annotations

import numbers
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import NonFiniteError, ParameterError, ShapeError
from . import kernels as _kernels

__all__ = ["Reference", "SinusoidReference", "CallableReference", "ConstantReference"]


class Reference(ABC):
    """q_d(t), v_d(t), a_d(t) for p joints."""

    p: int

    @abstractmethod
    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, v_d, a_d), each of shape (p,) [rad, rad/s, rad/s^2]."""

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Same as :meth:`evaluate`."""
        return self.evaluate(t)

    def evaluate_into(self, t: float, q_d: np.ndarray, v_d: np.ndarray,
                      a_d: np.ndarray) -> None:
        """Write :meth:`evaluate` at t into preallocated arrays (the simulator's call)."""
        q, v, a = self.evaluate(t)
        q_d[:], v_d[:], a_d[:] = q, v, a

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """Parameters of a built-in compiled form, or None (the default: use evaluate).

        A built-in class returns its parameters only while its behaviour is exactly the
        built-in one: a subclass that overrides :meth:`evaluate` gets None, so its own
        method is what runs.
        """
        return None


def _per_joint(name: str, value: ArrayLike, p: int | None) -> np.ndarray:
    try:
        array = np.atleast_1d(np.asarray(value))
        if array.dtype.kind not in "iuf":
            raise TypeError
        array = array.astype(float)
    except (TypeError, ValueError):
        raise ParameterError(f"reference {name} must be a number or a list of numbers, "
                             f"got {value!r}") from None
    if p is not None and array.shape == (1,):
        array = np.full(p, array[0])
    if array.ndim != 1 or (p is not None and array.shape != (p,)):
        raise ShapeError(f"reference {name} must be a scalar or have shape ({p},), "
                         f"got {array.shape}")
    if array.shape[0] == 0:
        raise ShapeError(f"reference {name} is empty; a reference needs one value per joint")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"reference {name} must be finite, got {value!r}")
    return array


def _joint_count(p: Any) -> int:
    """The joint count p >= 1 from a Python or numpy integer, else ParameterError."""
    if isinstance(p, bool | np.bool_) or not isinstance(p, numbers.Integral) or p < 1:
        raise ParameterError(f"a reference needs p >= 1 joints, got p = {p!r}")
    return int(p)


class SinusoidReference(Reference):
    """Per-joint sinusoids ``q_d,i = A_i sin(w_i t + phi_i) + c_i`` (Sect. 4), analytic rates.

    Args:
        amplitude: A [rad].
        frequency: w [rad/s].
        phase: phi [rad].
        offset: c [rad].
        p: Number of joints (inferred from the longest argument when None).
    """

    def __init__(self, amplitude: ArrayLike, frequency: ArrayLike, phase: ArrayLike = 0.0,
                 offset: ArrayLike = 0.0, p: int | None = None):
        if p is None:
            p = max(_per_joint(name, x, None).shape[0] for name, x in (
                ("amplitude", amplitude), ("frequency", frequency), ("phase", phase),
                ("offset", offset)))
        self.p = p = _joint_count(p)
        self.amplitude = _per_joint("amplitude", amplitude, p)
        self.frequency = _per_joint("frequency", frequency, p)
        self.phase = _per_joint("phase", phase, p)
        self.offset = _per_joint("offset", offset, p)

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """The sinusoid's parameters, unless a subclass overrides ``evaluate``."""
        if type(self).evaluate is not SinusoidReference.evaluate:
            return None
        return {"amplitude": self.amplitude, "frequency": self.frequency,
                "phase": self.phase, "offset": self.offset}

    def evaluate_into(self, t: float, q_d: np.ndarray, v_d: np.ndarray,
                      a_d: np.ndarray) -> None:
        """Write (q_d, v_d, a_d) at t into preallocated arrays (compiled when built-in)."""
        if type(self).evaluate is not SinusoidReference.evaluate:
            super().evaluate_into(t, q_d, v_d, a_d)
            return
        _kernels.sinusoid(float(t), self.amplitude, self.frequency, self.phase, self.offset,
                          q_d, v_d, a_d)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Analytic (q_d, v_d, a_d)."""
        angle = self.frequency * t + self.phase
        sin, cos = np.sin(angle), np.cos(angle)
        w, amp = self.frequency, self.amplitude
        return amp * sin + self.offset, amp * w * cos, -amp * w * w * sin

    def __repr__(self) -> str:
        return (f"SinusoidReference(amplitude={self.amplitude.tolist()}, "
                f"frequency={self.frequency.tolist()}, phase={self.phase.tolist()}, "
                f"offset={self.offset.tolist()})")


class ConstantReference(Reference):
    """A set point q_d = c, v_d = a_d = 0."""

    def __init__(self, position):
        self.position = _per_joint("position", position, None)
        self.p = self.position.shape[0]

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """``{"position": c}``, unless a subclass overrides ``evaluate`` or ``evaluate_into``."""
        cls = type(self)
        if (cls.evaluate is not ConstantReference.evaluate
                or cls.evaluate_into is not Reference.evaluate_into):
            return None
        return {"position": self.position}

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(c, 0, 0)."""
        zeros = np.zeros(self.p)
        return self.position.copy(), zeros, zeros.copy()


class CallableReference(Reference):
    """A user function ``t -> (q_d, v_d, a_d)``; its outputs are checked every call."""

    def __init__(self, function: Callable[[float], tuple], p: int):
        if not callable(function):
            raise ParameterError(f"reference must be callable, got {function!r}")
        self.function = function
        self.p = _joint_count(p)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The user's (q_d, v_d, a_d), validated."""
        try:
            q_d, v_d, a_d = self.function(t)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"reference function must return (q_d, v_d, a_d): {exc}") from None
        out = []
        for name, x in (("q_d", q_d), ("v_d", v_d), ("a_d", a_d)):
            x = np.asarray(x, dtype=float)
            if x.shape != (self.p,):
                raise ShapeError(f"reference {name} must have shape ({self.p},), got {x.shape}")
            if not np.all(np.isfinite(x)):
                raise NonFiniteError(f"reference {name} holds NaN or inf at t = {t}: {x}")
            out.append(x)
        return out[0], out[1], out[2]
