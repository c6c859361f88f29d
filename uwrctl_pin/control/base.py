"""The controller family's contract: one ``update`` per control tick.

Every controller takes a :class:`~uwrctl_pin.legs.leg.Leg` and reads M(q) and C(q, qd) qd + g(q)
from Pinocchio (``crba`` and ``nonLinearEffects``) each tick. ``update`` computes the torque
from the current state, then advances the controller's internal states (adaptive
estimates, integrals) once by dt with explicit Euler: a robot stack calls it once per
period, a simulator once per zero-order-hold interval.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from .. import _kernels as k
from .._arrays import as_vector, require_finite
from ..exceptions import (
    BoundViolationError,
    NonFiniteError,
    ParameterError,
    SimulationError,
)
from .performance import ExponentialPerformance, PerformanceFunction

__all__ = ["Controller", "Gains", "SWITCHING_MODES"]

#: Switching functions replacing the paper's sgn: name -> kernel code.
SWITCHING_MODES = {"sign": k.SWITCH_SIGN, "tanh": k.SWITCH_TANH, "sat": k.SWITCH_SAT}


@dataclasses.dataclass(frozen=True)
class Gains:
    """Base of the frozen, validated gain sets. Subclasses list their constraints."""

    #: Field names that must be > 0.
    positive: ClassVar[tuple[str, ...]] = ()
    #: Field name -> (low, high): must lie in the open interval.
    intervals: ClassVar[dict[str, tuple[float, float]]] = {}

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
                raise ParameterError(
                    f"{type(self).__name__}.{f.name} must be a number, got {value!r}"
                )
            if not math.isfinite(value):
                raise ParameterError(f"{type(self).__name__}.{f.name} must be finite, got {value}")
            object.__setattr__(self, f.name, float(value))
        for name in self.positive:
            value = getattr(self, name)
            if not value > 0:
                raise ParameterError(f"{type(self).__name__}.{name} must be > 0, got {value}")
        for name, (low, high) in self.intervals.items():
            value = getattr(self, name)
            if not low < value < high:
                raise ParameterError(
                    f"{type(self).__name__}.{name} must satisfy {low} < {name} < {high}, "
                    f"got {value}"
                )
        self.check()

    def check(self) -> None:
        """Constraints between gains (override)."""

    @classmethod
    def with_overrides(cls, base: Gains | None, overrides: dict[str, Any]) -> Gains:
        """A copy of ``base`` (default gains when None) with the named gains replaced."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise ParameterError(
                f"unknown gain(s) {', '.join(unknown)} for {cls.__name__}; "
                f"valid: {', '.join(sorted(names))}"
            )
        base = base if base is not None else cls()
        if not isinstance(base, cls):
            raise ParameterError(f"gains must be a {cls.__name__}, got {type(base).__name__}")
        return dataclasses.replace(base, **overrides)

    def to_dict(self) -> dict[str, float]:
        """The gains by name."""
        return dataclasses.asdict(self)


def choice(name: str, value, options) -> str:
    """``value`` if it is one of ``options``, else a ParameterError naming both."""
    if value not in options:
        raise ParameterError(f"{name} must be one of {', '.join(options)}, got {value!r}")
    return value


def positive(name: str, value) -> float:
    """``value`` as a float if it is a finite number > 0, else a ParameterError."""
    if not (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


_crba = pin.crba
_nle = pin.nonLinearEffects
_ARRAY = np.ndarray
_F64 = np.dtype(np.float64)


def _as_vector(x, name: str, p: int) -> np.ndarray:
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (p,):
        return x
    return as_vector(x, name, p)


class Controller(ABC):
    """A joint-space tracking controller for a leg with p joints.

    Args:
        leg: The leg whose model the controller uses (its own copy of the Data is made).
        gains: A gain set of the controller's ``Gains`` class; default the paper's Sect. 4.
        performance: The envelope a(t); default (46) with b1 = 3, b2 = 1, b3 = 0.01.
        switching: "sign" (the paper's sgn, default), "tanh" or "sat" boundary layer.
        boundary_width: Width of the tanh/sat layer [units of the switched surface].
        **overrides: Individual gains by name, e.g. ``kappa=20``.

    Attributes:
        name: Short name ("nonsingular", "integral", "asmc", "aftsmc").
        gains: The validated gains.
    """

    name: ClassVar[str] = "controller"
    Gains: ClassVar[type[Gains]] = Gains
    #: Whether the control law needs |e_i| < a_i(t) (the PPT surface is undefined outside).
    enforces_bound: ClassVar[bool] = False

    def __init__(
        self,
        leg,
        gains: Gains | None = None,
        performance: PerformanceFunction | None = None,
        switching: str = "sign",
        boundary_width: float = 0.05,
        **overrides,
    ):
        self.leg = leg.copy()
        self.p = leg.p
        self.joint_names = leg.joint_names
        self.gains = self.Gains.with_overrides(gains, overrides)
        if performance is None:
            performance = ExponentialPerformance()
        if not hasattr(performance, "evaluate_into"):
            raise ParameterError(
                f"performance must be a PerformanceFunction, got {type(performance).__name__}"
            )
        self.performance = performance
        self.switching = choice("switching", switching, SWITCHING_MODES)
        self.boundary_width = positive("boundary_width", boundary_width)
        self._mode = SWITCHING_MODES[switching]
        p = self.p
        # Per-joint buffers of the kernels; the named arrays are views of their rows.
        self._work = np.zeros((k.WORK_ROWS, self._work_width()))
        self._bind_views()
        self._params = self._pack_params()
        # The exponential bound (46) is evaluated inside the kernel: one call less per tick.
        self._own_bound = self.enforces_bound and isinstance(performance, ExponentialPerformance)
        if self._own_bound:
            self._work[k.B1:k.B3 + 1, :p] = performance.per_joint(p)
            self._params[2] = 1.0
        self._shape = (p,)
        self._model, self._data = self.leg.model, self.leg.data
        self._identity_config = self.leg.identity_configuration
        self._crba_convention = self.leg.crba_convention
        self._reset_states()
        self._kernel_args = self._kernel_arguments()

    #: Attribute name -> row of the work array it views.
    _VIEWS: ClassVar[dict[str, int]] = {
        "_a": k.A, "_da": k.DA, "_e": k.E, "_de": k.DE, "_s": k.S, "_psi": k.PSI,
        "_zeta": k.ZETA, "_r": k.R, "_tau_n": k.TAU_N, "_tau_d": k.TAU_D, "_tau": k.TAU,
    }

    def _work_width(self) -> int:
        return self.p

    def _bind_views(self) -> None:
        for name, row in self._VIEWS.items():
            setattr(self, name, self._work[row, : self.p])

    def __getstate__(self) -> dict[str, Any]:
        # Views would be copied as independent arrays: rebuild them from the work array.
        skip = set(self._VIEWS) | {"_kernel_args", "_model", "_data"}
        return {key: value for key, value in self.__dict__.items() if key not in skip}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._model, self._data = self.leg.model, self.leg.data
        self._bind_views()
        self._kernel_args = self._kernel_arguments()

    # ------------------------------------------------------------------ contract
    def reset(self, t0: float, q0, v0, q_d0, v_d0) -> None:
        """Start a run at t0 from the measured state and the reference.

        Resets the adaptive estimates (and integrals) to zero and checks Assumption 5,
        |e_i(t0)| < a_i(t0), for the controllers that need it.

        Raises:
            BoundViolationError: The initial error is outside the envelope.
            NonFiniteError, ShapeError: Bad state.
        """
        t0 = self._check_time(t0)
        q0, v0 = self._checked(q0, "q0"), self._checked(v0, "v0")
        q_d0, v_d0 = self._checked(q_d0, "q_d0"), self._checked(v_d0, "v_d0")
        self._reset_states()
        self._params[-2] = 0.0
        self.performance.evaluate_into(t0, self._a, self._da)
        self._check_bound_values(t0)
        error = q0 - q_d0
        if self.enforces_bound:
            outside = np.flatnonzero(np.abs(error) >= self._a)
            if outside.size:
                i = outside[0]
                raise BoundViolationError(
                    self.joint_names[i], t0, abs(error[i]), self._a[i],
                    hint="Assumption 5 needs |e_i(0)| < a_i(0): widen the performance "
                    "function (b1) or start closer to the reference",
                )
        self._e[:] = error
        self._de[:] = v0 - v_d0

    def update(self, t: float, q, v, q_d, v_d, a_d, dt: float) -> np.ndarray:
        """One control tick: the torque for the state at t, then the states advance by dt.

        Args:
            t: Time [s].
            q, v: Measured joint positions [rad] and velocities [rad/s], shape (p,).
            q_d, v_d, a_d: Reference position, velocity, acceleration, shape (p,).
            dt: Control period [s] over which the estimates advance.

        Returns:
            The commanded torque tau [N m], shape (p,) (a new array).

        Raises:
            BoundViolationError: |e_i| >= a_i(t) for a controller that needs the envelope.
            NonFiniteError, ShapeError: Bad input.
            SimulationError: The torque came out non-finite.
        """
        shape = self._shape
        if not (type(q) is _ARRAY and type(v) is _ARRAY and type(q_d) is _ARRAY
                and type(v_d) is _ARRAY and type(a_d) is _ARRAY
                and q.shape == shape and v.shape == shape and q_d.shape == shape
                and v_d.shape == shape and a_d.shape == shape
                and q.dtype is _F64 and v.dtype is _F64 and q_d.dtype is _F64
                and v_d.dtype is _F64 and a_d.dtype is _F64):
            p = self.p
            q, v = _as_vector(q, "q", p), _as_vector(v, "v", p)
            q_d, v_d, a_d = _as_vector(q_d, "q_d", p), _as_vector(v_d, "v_d", p), _as_vector(
                a_d, "a_d", p)
        params = self._params
        try:
            params[0] = dt
            params[1] = t
        except (TypeError, ValueError):
            self._check_time(t)
            raise ParameterError(f"dt must be a positive finite time step, got {dt!r}") from None
        if self.enforces_bound and not self._own_bound:
            self.performance.evaluate_into(t, self._a, self._da)
        if self._identity_config:
            M = _crba(self._model, self._data, q, self._crba_convention)
            bias = _nle(self._model, self._data, q, v)
        else:
            M, bias = self.leg.mass_and_bias(q, v)
        status = self._kernel(q, v, q_d, v_d, a_d, M, bias, *self._kernel_args)
        if status != k.OK:
            if status == k.BAD_TIME:
                self._check_time(t)
                raise ParameterError(f"dt must be a positive finite time step, got {dt!r}")
            if status == k.BAD_INPUT:
                self._raise_non_finite(t, q=q, v=v, q_d=q_d, v_d=v_d, a_d=a_d)
            self._raise_status(status, t)
        return self._tau.copy()

    # ------------------------------------------------------------------ introspection
    @property
    def ticks(self) -> int:
        """Number of successful ``update`` calls since construction or ``reset``."""
        return int(self._params[-2])

    @property
    def state(self) -> dict[str, Any]:
        """Copies of the internal states (adaptive estimates, integrals)."""
        return {name: np.copy(value) if isinstance(value, np.ndarray) else value
                for name, value in self._state_items().items()}

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """Last tick's surface s, error ratios |e|/a(t), tau_n, tau_d and torque (copies)."""
        if not self.enforces_bound and self.ticks:
            self.performance.evaluate_into(float(self._params[1]), self._a, self._da)
        return {
            "s": self._s.copy(),
            "e": self._e.copy(),
            "bound": self._a.copy(),
            "error_ratio": np.abs(self._e) / self._a,
            "tau_n": self._tau_n.copy(),
            "tau_d": self._tau_d.copy(),
            "tau": self._tau.copy(),
        }

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: name, gains, switching, performance."""
        return {
            "controller": self.name,
            "gains": self.gains.to_dict(),
            "switching": self.switching,
            "boundary_width": self.boundary_width,
            "performance": repr(self.performance),
        }

    def __repr__(self) -> str:
        return f"{type(self).__name__}(leg={self.leg.name!r}, p={self.p})"

    # ------------------------------------------------------------------ subclass hooks
    @abstractmethod
    def _reset_states(self) -> None:
        """Set the internal states to their initial values."""

    @abstractmethod
    def _state_items(self) -> dict[str, Any]:
        """The internal states by name (not copied)."""

    #: Layout of the kernel's params vector (see :mod:`uwrctl_pin._kernels`).
    PARAMS: ClassVar[tuple[str, ...]] = ()

    def _param_values(self) -> dict[str, float]:
        values = self.gains.to_dict()
        values.update(dt=0.0, t=0.0, own_bound=0.0, mode=float(self._mode),
                      width=self.boundary_width, ticks=0.0, estimate=0.0)
        return values

    def _pack_params(self) -> np.ndarray:
        values = self._param_values()
        return np.array([values[name] for name in self.PARAMS], dtype=float)

    #: The kernel of the control law (see :mod:`uwrctl_pin._kernels`).
    _kernel: ClassVar[Any]

    @abstractmethod
    def _kernel_arguments(self) -> tuple:
        """The kernel's arguments after (q, v, q_d, v_d, a_d, M, bias)."""

    # ------------------------------------------------------------------ errors
    def _check_time(self, t) -> float:
        if not isinstance(t, int | float | np.floating) or not math.isfinite(t):
            raise NonFiniteError(f"time must be finite, got {t!r}")
        return float(t)

    def _checked(self, x, name: str) -> np.ndarray:
        return require_finite(_as_vector(x, name, self.p), name, self.joint_names)

    def _raise_non_finite(self, t, **arrays) -> None:
        if not math.isfinite(t):
            raise NonFiniteError(f"time must be finite, got {t!r}")
        for name, x in arrays.items():
            self._checked(x, name)

    def _check_bound_values(self, t: float) -> None:
        if not (np.all(np.isfinite(self._a)) and np.all(self._a > 0)
                and np.all(np.isfinite(self._da))):
            raise ParameterError(
                f"performance function {self.performance!r} gave a(t) = {self._a}, "
                f"da/dt = {self._da} at t = {t}: a(t) must be positive and finite"
            )

    def _raise_status(self, status: int, t: float) -> None:
        if status > 0:
            i = status - 1
            raise BoundViolationError(self.joint_names[i], t, abs(self._e[i]), self._a[i])
        if status == k.BAD_BOUND:
            self._check_bound_values(t)
        raise SimulationError(
            f"{self.name} controller produced a non-finite torque at t = {t:.6g} s "
            f"(tau = {self._tau}, s = {self._s}); the state is too far outside the model's range"
        )
