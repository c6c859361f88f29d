"""The controller family's contract: one ``update`` per control tick.

Every controller takes a :class:`~uwrctl_pin.legs.leg.Leg` and reads M(q) and C(q, qd) qd + g(q)
from Pinocchio (``crba`` and ``nonLinearEffects``) each tick. ``update`` computes the torque
from the current state, then advances the controller's internal states (adaptive
estimates, integrals) once by dt with explicit Euler: a robot stack calls it once per
period, a simulator once per zero-order-hold interval.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Collection
from enum import StrEnum
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._arrays import as_float, as_vector, is_real, require_finite
from .._kernels import BAD_BOUND, BAD_INPUT, BAD_TIME, OK
from ..exceptions import (
    BoundViolationError,
    InputError,
    NonFiniteError,
    ParameterError,
    SimulationError,
    UwrctlError,
)
from . import law_kernels as k
from .performance import ExponentialPerformance, PerformanceFunction

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["Controller", "Gains", "Switching", "AntiWindup", "SWITCHING_MODES", "ANTI_WINDUP",
           "choice"]

#: Switching functions replacing the paper's sgn: name -> kernel code.
class Switching(StrEnum):
    """The switching function of a law: the paper's sgn, or a boundary layer of width phi."""

    SIGN = "sign"
    TANH = "tanh"
    SAT = "sat"


class AntiWindup(StrEnum):
    """What the adaptive estimates do while the torque exceeds the leg's effort limits."""

    NONE = "none"  # they keep adapting (the paper's laws)
    FREEZE = "freeze"  # they hold on any tick whose torque exceeds a joint's limit


SWITCHING_MODES: dict[str, int] = {Switching.SIGN: k.SWITCH_SIGN,
                                   Switching.TANH: k.SWITCH_TANH, Switching.SAT: k.SWITCH_SAT}

#: What the adaptive estimates do while the torque exceeds the leg's effort limits:
#: "none" (they keep adapting, the paper's laws) or "freeze" (they hold their value on any
#: tick whose torque exceeds the limit of some joint: conditional integration).
ANTI_WINDUP: dict[str, float] = {AntiWindup.NONE: 0.0, AntiWindup.FREEZE: 1.0}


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
            if not is_real(value):
                raise ParameterError(
                    f"{type(self).__name__}.{f.name} must be a number, got {value!r}"
                )
            number = as_float(value)
            if not math.isfinite(number):
                raise ParameterError(f"{type(self).__name__}.{f.name} must be finite, got {value}")
            object.__setattr__(self, f.name, number)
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
        if base is not None and not isinstance(base, cls):
            raise ParameterError(f"gains must be a {cls.__name__}, got {type(base).__name__}")
        try:
            # A sweep builds the same few gain sets in every run: frozen, so shared. The
            # key holds each value's type's name: True == 1, but True is refused and 1 is not.
            key = tuple(sorted((k, _type_key(v), v) for k, v in overrides.items()))
            return _gains_with(cast(Any, cls), base, key)
        except TypeError:  # an unhashable value: validated (and refused) uncached
            return dataclasses.replace(base if base is not None else cls(), **overrides)

    def to_dict(self) -> dict[str, float]:
        """The gains by name."""
        return dataclasses.asdict(self)


def _type_key(value: Any) -> str:
    # The type by its full name (a string: mypy 2.5 no longer takes type[Any] as Hashable).
    kind = type(value)
    return f"{kind.__module__}.{kind.__qualname__}"


@functools.lru_cache(maxsize=256)
def _gains_with(cls: type[Gains], base: Gains | None,
                overrides: tuple[tuple[str, str, Any], ...]) -> Gains:
    return dataclasses.replace(base if base is not None else cls(),
                               **{k: v for k, _, v in overrides})


def choice(name: str, value: object, options: Collection[str] | type[StrEnum]) -> str:
    """``value`` if it is one of the names ``options``, else a ParameterError naming both.

    ``options`` may be a :class:`~enum.StrEnum` (the value then comes back as its member,
    which equals its string) or any collection of names. Anything but a string (a list,
    None, a number) is refused the same way, never with the TypeError a dictionary
    look-up of an unhashable value would give.
    """
    if not isinstance(value, str) or value not in [str(o) for o in options]:
        names = ", ".join(str(o) for o in options)
        raise ParameterError(f"{name} must be one of {names}, got {value!r}")
    if isinstance(options, type) and issubclass(options, StrEnum):
        return options(value)
    for option in options:  # a dict keyed by enum members gives the member back
        if option == value:
            return option
    return str(value)


def positive(name: str, value: object) -> float:
    """``value`` as a float if it is a finite number > 0, else a ParameterError."""
    number = as_float(value) if is_real(value) else math.nan
    if not (math.isfinite(number) and number > 0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def require_leg(leg: object, owner: str) -> Leg:
    """``leg`` if it is a :class:`~uwrctl_pin.legs.leg.Leg`, else a ParameterError.

    Args:
        leg: What the caller passed as the leg.
        owner: The class that needs it, for the message.
    """
    # Imported here, not at the top: importing control must not load the URDF stack.
    from ..legs.leg import Leg as LegClass

    if not isinstance(leg, LegClass):
        raise ParameterError(
            f"{owner}: leg must be a Leg (e.g. uwrctl_pin.paper_leg() or load_leg(urdf)), "
            f"got {type(leg).__name__} {leg!r:.60}"
        )
    return leg


def require_instance(value: object, kind: type | tuple[type, ...], name: str,
                     hint: str = "") -> Any:
    """``value`` if it is an instance of ``kind``, else a ParameterError naming both.

    The one type check of the public functions that take built objects (a robot, a plan, a
    plant, a controller, a fault): a wrong object is named here, never the AttributeError
    its first use would raise.

    Args:
        value: What the caller passed.
        kind: The class (or classes) it must be.
        name: The argument, for the message.
        hint: How to build one (``"RobotPlant.from_robot(robot)"``), for the message.
    """
    if not isinstance(value, kind):
        kinds = kind if isinstance(kind, tuple) else (kind,)
        what = " or ".join(k.__name__ for k in kinds)
        how = f" ({hint})" if hint else ""
        raise ParameterError(f"{name} must be a {what}{how}, got {type(value).__name__} "
                             f"{value!r:.60}")
    return value


def require_performance(performance: object) -> PerformanceFunction:
    """``performance`` if it is a PerformanceFunction instance, else a ParameterError."""
    if isinstance(performance, type) and issubclass(performance, PerformanceFunction):
        raise ParameterError(
            f"performance must be a PerformanceFunction instance, got the class "
            f"{performance.__name__}: call it, e.g. {performance.__name__}()"
        )
    if not isinstance(performance, PerformanceFunction):
        raise ParameterError(
            f"performance must be a PerformanceFunction (e.g. ExponentialPerformance()), "
            f"got {type(performance).__name__} {performance!r:.60}"
        )
    return performance


_DT, _T = k.Head.dt, k.Head.t
#: The gain-set base under another name: inside Controller, ``Gains`` is the class's own set.
_GainSet = Gains
_crba = pin.crba
_nle = pin.nonLinearEffects
_ARRAY = np.ndarray
_F64 = np.dtype(np.float64)


def _as_vector(x: ArrayLike, name: str, p: int) -> np.ndarray:
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (p,):
        return x
    return as_vector(x, name, p)


class Controller(ABC):
    """A joint-space tracking controller for a leg with p joints.

    Args:
        leg: The leg whose model the controller uses (its own copy of the Data is made);
            anything but a :class:`~uwrctl_pin.legs.leg.Leg` is a ParameterError.
        gains: A gain set of the controller's ``Gains`` class; default the paper's Sect. 4.
        performance: The envelope a(t); default (46) with b1 = 3, b2 = 1, b3 = 0.01.
        switching: "sign" (the paper's sgn), "tanh" or "sat" boundary layer; default the
            class's ``default_switching``, chosen by measurement on paper-4.3
            (docs/reproduction.md): "tanh" for ASMC, whose sgn term makes its torque chatter,
            "sign" for the others, where a boundary layer changes nothing measurable.
        boundary_width: Width of the tanh/sat layer [units of the switched surface].
        anti_windup: "none" (default) or "freeze": hold the adaptive estimates on ticks
            whose torque exceeds the leg's effort limit (see :data:`ANTI_WINDUP`).
        **overrides: Individual gains by name, e.g. ``kappa=20``.

    Attributes:
        name: Short name ("nonsingular", "integral", "asmc", "aftsmc").
        gains: The validated gains.
    """

    name: ClassVar[str] = "controller"
    Gains: ClassVar[type[Gains]] = Gains
    #: Whether the control law needs |e_i| < a_i(t) (the PPT surface is undefined outside).
    enforces_bound: ClassVar[bool] = False
    #: The switching function when none is given (see ``switching``).
    default_switching: ClassVar[str] = "sign"

    # Views of the work array's rows (see _VIEWS), bound by _bind_views.
    _a: np.ndarray
    _da: np.ndarray
    _e: np.ndarray
    _de: np.ndarray
    _s: np.ndarray
    _psi: np.ndarray
    _zeta: np.ndarray
    _r: np.ndarray
    _tau_n: np.ndarray
    _tau_d: np.ndarray
    _tau: np.ndarray

    def __init__(
        self,
        leg: Leg,
        gains: _GainSet | None = None,
        performance: PerformanceFunction | None = None,
        switching: str | None = None,
        boundary_width: float = 0.05,
        anti_windup: str = "none",
        **overrides: Any,
    ) -> None:
        require_leg(leg, type(self).__name__)
        self.leg = leg.copy()
        self.p = leg.p
        self.joint_names = leg.joint_names
        self.gains = self.Gains.with_overrides(gains, overrides)
        if performance is None:
            performance = ExponentialPerformance()
        self.performance = require_performance(performance)
        if switching is None:
            switching = self.default_switching
        self.switching = choice("switching", switching, Switching)
        self.boundary_width = positive("boundary_width", boundary_width)
        self._mode = SWITCHING_MODES[self.switching]
        self.anti_windup = choice("anti_windup", anti_windup, AntiWindup)
        p = self.p
        # Per-joint buffers of the kernels; the named arrays are views of their rows.
        self._work = np.zeros((len(k.Row), self._work_width()))
        self._bind_views()
        self._params = self._pack_params()
        self._work[k.Row.LIMIT, :p] = leg.effort_limit
        # A built-in envelope in compiled form (the exponential bound (46)) is evaluated
        # inside the kernel: one call less per tick. Any other, or a subclass that
        # overrides its methods, is called through evaluate_into every tick.
        form = self._kernel_form(performance, p) if self.enforces_bound else None
        self._own_bound = form is not None
        if form is not None:
            for row, name in ((k.Row.B1, "b1"), (k.Row.B2, "b2"), (k.Row.B3, "b3")):
                self._work[row, :p] = form[name]
            self._params[k.Head.own_bound] = 1.0
        self._shape = (p,)
        self._ready = False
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
        self._ready = False  # a new process loads the kernels again: warm up at reset
        self._model, self._data = self.leg.model, self.leg.data
        self._bind_views()
        self._kernel_args = self._kernel_arguments()

    # ------------------------------------------------------------------ contract
    def reset(self, t0: float, q0: ArrayLike, v0: ArrayLike, q_d0: ArrayLike,
              v_d0: ArrayLike) -> None:
        """Start a run at t0 from the measured state and the reference.

        Resets the adaptive estimates (and integrals) to zero and checks Assumption 5,
        |e_i(t0)| < a_i(t0), for the controllers that need it.

        Raises:
            BoundViolationError: The initial error is outside the envelope.
            NonFiniteError, ShapeError: Bad state.
            InputError: t0 is not a real number.
            ParameterError: The performance function fails, returns the wrong shape, leaves
                a(t) unwritten, or gives a(t) <= 0 or non-finite.
        """
        t0 = self._check_time(t0, "t0")
        q0, v0 = self._checked(q0, "q0"), self._checked(v0, "v0")
        q_d0, v_d0 = self._checked(q_d0, "q_d0"), self._checked(v_d0, "v_d0")
        if not self._ready:
            # Before the states are set: whatever the throw-away tick touches is reset below.
            self.warmup(t0, q0, v0, q_d0, v_d0)
        self._reset_states()
        self._params[self.PARAMS["ticks"]] = 0.0
        # NaN first: an evaluate_into that leaves a or da unwritten is caught below.
        self._a.fill(math.nan)
        self._da.fill(math.nan)
        self._evaluate_bound(t0)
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

    def warmup(self, t0: float = 0.0, q0: ArrayLike | None = None, v0: ArrayLike | None = None,
               q_d0: ArrayLike | None = None, v_d0: ArrayLike | None = None) -> None:
        """Load (or compile) everything a tick runs, so that the first ``update`` is on time.

        Runs one throw-away ``update`` at (t0, q0, v0) with the reference (q_d0, v_d0) and
        zero a_d (default: the leg's neutral state tracking itself), then restores every
        internal state: estimates, integrals, tick count and last diagnostics are as
        before. ``reset`` calls it once per controller (before it sets the states); call it
        yourself to move the cost elsewhere. A first ``update`` then costs about as much as
        any other.
        """
        p = self.p
        t0 = self._check_time(t0, "t0")
        q0 = np.zeros(p) if q0 is None else _as_vector(q0, "q0", p).copy()
        v0 = np.zeros(p) if v0 is None else _as_vector(v0, "v0", p).copy()
        q_d0 = q0.copy() if q_d0 is None else _as_vector(q_d0, "q_d0", p).copy()
        v_d0 = v0.copy() if v_d0 is None else _as_vector(v_d0, "v_d0", p).copy()
        saved = [(x, x.copy()) for x in self._kernel_args if isinstance(x, np.ndarray)]
        buffer = np.empty(p)
        try:
            for out in (None, buffer):
                type(self).update(self, t0, q0, v0, q_d0, v_d0, np.zeros(p), 1e-3,
                                  out=out)
        except (SimulationError, BoundViolationError, NonFiniteError, ParameterError):
            pass  # reset reports a bad state itself; warming up only loads code
        finally:
            for target, value in saved:
                target[...] = value
        self._ready = True

    def update(self, t: float, q: np.ndarray, v: np.ndarray, q_d: np.ndarray, v_d: np.ndarray,
               a_d: np.ndarray, dt: float,
               out: np.ndarray | None = None) -> np.ndarray:
        """One control tick: the torque for the state at t, then the states advance by dt.

        Args:
            t: Time [s].
            q, v: Measured joint positions [rad] and velocities [rad/s], shape (p,).
            q_d, v_d, a_d: Reference position, velocity, acceleration, shape (p,).
            dt: Control period [s] over which the estimates advance.
            out: A float64 array of shape (p,) to write the torque into (a robot stack's
                own buffer; then ``update`` allocates nothing once warm), or None.

        Returns:
            The commanded torque tau [N m], shape (p,): ``out`` when given, else a new array.

        Raises:
            BoundViolationError: |e_i| >= a_i(t) for a controller that needs the envelope.
            NonFiniteError, ShapeError: Bad input.
            InputError: t is not a real number (a string, None, an array, a bool).
            ParameterError: dt is not a positive finite number; ``out`` is not a writeable
                float64 array of shape (p,) (checked before the tick, so nothing advances);
                the performance function failed or gave a(t) <= 0 or non-finite.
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
        if not (isinstance(t, float) and isinstance(dt, float)):
            # Slow path: numpy scalars and ints become floats; strings, None, arrays are named.
            t, dt = self._check_time(t, "t"), self._check_step(dt)
        if out is not None and not (type(out) is _ARRAY and out.shape == shape
                                    and out.dtype is _F64):
            self._raise_bad_out(out)  # before the tick: a refused call advances nothing
        params = self._params
        params[_DT] = dt
        params[_T] = t
        if self.enforces_bound and not self._own_bound:
            self._evaluate_bound(t)
        if self._identity_config:
            M = _crba(self._model, self._data, q, self._crba_convention)
            bias = _nle(self._model, self._data, q, v)
        else:
            M, bias = self.leg.mass_and_bias(q, v)
        status = self._kernel(q, v, q_d, v_d, a_d, M, bias, *self._kernel_args)
        if status != OK:
            if status == BAD_TIME:
                self._check_time(t)
                raise ParameterError(f"dt must be a positive finite time step, got {dt!r}")
            if status == BAD_INPUT:
                self._raise_non_finite(t, q=q, v=v, q_d=q_d, v_d=v_d, a_d=a_d)
            self._raise_status(status, t)
        if out is None:
            return self._tau.copy()
        try:
            out[:] = self._tau
        except ValueError:  # read-only: the tick has run, its torque is in diagnostics
            self._raise_bad_out(out)
        return out

    def model_terms(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M(q) and C(q, qd) qd + g(q) of the nominal model, as ``update`` computes them.

        Views into the leg's data, valid until its next model call.
        """
        if self._identity_config:
            return (_crba(self._model, self._data, q, self._crba_convention),
                    _nle(self._model, self._data, q, v))
        return self.leg.mass_and_bias(q, v)

    # ------------------------------------------------------------------ introspection
    @property
    def ticks(self) -> int:
        """Number of successful ``update`` calls since construction or ``reset``."""
        return int(self._params[self.PARAMS["ticks"]])

    def packed_params(self) -> dict[str, float]:
        """The kernel's packed parameter vector by slot name (a copy), in layout order."""
        return {slot.name: float(self._params[slot]) for slot in self.PARAMS}

    @property
    def state(self) -> dict[str, Any]:
        """Copies of the internal states (adaptive estimates, integrals)."""
        return {name: np.copy(value) if isinstance(value, np.ndarray) else value
                for name, value in self._state_items().items()}

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """Last tick's surface s, error ratios |e|/a(t), tau_n, tau_d and torque (copies).

        Raises:
            ParameterError: The performance function gave no valid a(t) at the last tick's
                time (the baselines only evaluate it here).
        """
        if not self.enforces_bound and self.ticks:
            t = float(self._params[_T])
            self._evaluate_bound(t)
            self._check_bound_values(t)
        return {
            "s": self._s.copy(),
            "e": self._e.copy(),
            "bound": self._a.copy(),
            "error_ratio": np.abs(self._e) / self._a,
            "tau_n": self._tau_n.copy(),
            "tau_d": self._tau_d.copy(),
            "tau": self._tau.copy(),
        }

    def kernel_form(self) -> dict[str, Any] | None:
        """The compiled tick of a built-in controller, or None (then ``update`` is called).

        ``{"law": name, "arguments": (params, ...)}``: the law's tick kernel (see
        :mod:`uwrctl_pin.control.law_kernels`) and the live arrays it takes after
        ``(q, v, q_d, v_d, a_d, M, bias)``, which the simulator's compiled engine advances in
        place exactly as ``update`` would. Only the built-in classes themselves give it
        (their own ``kernel_law``): a subclass, whatever it overrides, or an instance whose
        ``update`` or ``reset`` was replaced gets None, so its Python methods always run.
        """
        law = type(self).__dict__.get("kernel_law")
        # An instance's own update or reset (a wrapper set on the object) runs too.
        if law is None or "update" in vars(self) or "reset" in vars(self):
            return None
        return {"law": law, "arguments": self._kernel_args}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: name, gains, switching, performance."""
        return {
            "controller": self.name,
            "gains": self.gains.to_dict(),
            "switching": self.switching,
            "boundary_width": self.boundary_width,
            "anti_windup": self.anti_windup,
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

    #: Layout of the kernel's params vector, by name (:func:`uwrctl_pin._kernels.param_layout`;
    #: see :mod:`uwrctl_pin.control.law_kernels`). It starts with ``Head`` (dt, t,
    #: own_bound) and has the slots ``ticks`` and ``estimate``.
    PARAMS: ClassVar[Any]

    def _param_values(self) -> dict[str, float]:
        values = self.gains.to_dict()
        values.update(dt=0.0, t=0.0, own_bound=0.0, mode=float(self._mode),
                      width=self.boundary_width, freeze=ANTI_WINDUP[self.anti_windup],
                      ticks=0.0, estimate=0.0)
        return values

    def _pack_params(self) -> np.ndarray:
        values = self._param_values()
        return np.array([values[slot.name] for slot in self.PARAMS], dtype=float)

    #: The kernel of the control law (see :mod:`uwrctl_pin.control.law_kernels`).
    _kernel: ClassVar[Any]

    @abstractmethod
    def _kernel_arguments(self) -> tuple:
        """The kernel's arguments after (q, v, q_d, v_d, a_d, M, bias)."""

    # ------------------------------------------------------------------ errors
    def _check_time(self, t: object, name: str = "t") -> float:
        if not is_real(t):
            raise InputError(f"{name} (the time [s]) must be a real number, got "
                             f"{type(t).__name__} {t!r:.60}")
        number = as_float(t)
        if not math.isfinite(number):
            raise NonFiniteError(f"{name}: time must be finite, got {t!r}")
        return number

    def _check_step(self, dt: object) -> float:
        number = as_float(dt) if is_real(dt) else math.nan
        if not (math.isfinite(number) and number > 0):
            raise ParameterError(f"dt must be a positive finite time step [s], got {dt!r:.60}")
        return number

    def _raise_bad_out(self, out: object) -> None:
        if type(out) is _ARRAY:
            given = (f"a {'read-only ' if not out.flags.writeable else ''}{out.dtype} array "
                     f"of shape {out.shape}")
        else:
            given = f"{type(out).__name__} {out!r:.60}"
        raise ParameterError(
            f"out must be a writeable float64 numpy array of shape {self._shape} (or None), "
            f"got {given}"
        )

    @staticmethod
    def _kernel_form(performance: PerformanceFunction, p: int) -> dict[str, np.ndarray] | None:
        """The performance's compiled form, checked: None, or b1 >= 0, b2, b3 > 0 of shape (p,)."""
        try:
            form = performance.kernel_form(p)
        except UwrctlError:
            raise
        except Exception as exc:
            raise ParameterError(f"performance {performance!r:.80}: kernel_form({p}) failed: "
                                 f"{type(exc).__name__}: {exc}") from exc
        if form is None:
            return None
        try:
            values = {name: np.asarray(form[name], dtype=float) for name in ("b1", "b2", "b3")}
        except (TypeError, ValueError, KeyError, IndexError, OverflowError):
            values = {}
        if (len(values) != 3 or any(x.shape != (p,) or not np.all(np.isfinite(x))
                                    for x in values.values())
                or np.any(values["b1"] < 0) or np.any(values["b2"] <= 0)
                or np.any(values["b3"] <= 0)):
            raise ParameterError(
                f"performance {performance!r:.80}: kernel_form({p}) must be None or give "
                f"finite b1 >= 0, b2 > 0, b3 > 0 of shape ({p},), got {form!r:.120}"
            )
        return values

    def _evaluate_bound(self, t: float) -> None:
        """a(t) and da/dt into their rows; a failing performance function is a ParameterError."""
        try:
            self.performance.evaluate_into(t, self._a, self._da)
        except UwrctlError:
            raise
        except Exception as exc:  # a user's function: name it, keep its error as the cause
            raise ParameterError(
                f"performance {self.performance!r:.80} failed to evaluate a(t) for p = "
                f"{self.p} joints at t = {t}: {type(exc).__name__}: {exc}"
            ) from exc

    def _checked(self, x: ArrayLike, name: str) -> np.ndarray:
        return require_finite(_as_vector(x, name, self.p), name, self.joint_names)

    def _raise_non_finite(self, t: float, **arrays: ArrayLike) -> None:
        if not math.isfinite(t):
            raise NonFiniteError(f"time must be finite, got {t!r}")
        for name, x in arrays.items():
            self._checked(x, name)

    def _check_bound_values(self, t: float) -> None:
        if not (np.all(np.isfinite(self._a)) and np.all(self._a > 0)
                and np.all(np.isfinite(self._da))):
            raise ParameterError(
                f"performance function {self.performance!r} gave a(t) = {self._a}, "
                f"da/dt = {self._da} at t = {t}: a(t) must be positive and finite "
                "(and written into every entry)"
            )

    def _raise_status(self, status: int, t: float) -> None:
        if status > 0:
            i = status - 1
            raise BoundViolationError(self.joint_names[i], t, abs(self._e[i]), self._a[i])
        if status == BAD_BOUND:
            self._check_bound_values(t)
        raise SimulationError(
            f"{self.name} controller produced a non-finite torque at t = {t:.6g} s "
            f"(tau = {self._tau}, s = {self._s}); the state is too far outside the model's range"
        )
