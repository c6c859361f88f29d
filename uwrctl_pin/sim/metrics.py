"""Performance indexes of one closed-loop run: those of the paper's Sect. 4.3 and a few more.

The paper (Sect. 4.3, Table 2) defines four indexes:

1. reference error ``E(t) = ||e(t)||_1`` (:func:`reference_error`);
2. root mean square error ``E1 = sqrt(mean_k E(t_k)^2)`` over all N samples
   (:func:`rms_error`);
3. rough error ``E2``, "the maximum value of E when the leg realizes the tracking control"
   (:func:`rough_error`);
4. arrival time ``T0``, "the time when E converges to E2" (:func:`settled_arrival_time`).

The paper does not say over which interval "realizes the tracking control" is taken. Here
it is an explicit :class:`SteadyStateWindow` ``[start, end)``; its written definition
(:meth:`SteadyStateWindow.describe`) goes with every set of metrics, and the same window must
be used for every controller that is compared.

T0 is not read against E2 itself: E2 is the maximum of E over the window, so E <= E2 holds
from the window's start on and "the last time E exceeds E2" can never be later than the
start (an integral PPTSMC whose error is still falling at 2 s would get T0 = 2.000 exactly,
the window's start, not a property of the run). T0 is the time E's fall meets its settled
band instead: if E is still decreasing at the window's start, the band is the maximum of E
from the end of that decrease on, and T0 the earliest sample after which E stays in it;
T0 can then exceed the start. Where E is not decreasing at the start the two readings are
equal. The former reading is kept as ``T0_window`` (:func:`arrival_time`).

Further indexes: the smallest margin to the prescribed performance bound
(:func:`min_bound_margin`), the integral of absolute error (:func:`iae`), the torque energy
(:func:`torque_energy`), a chattering index (:func:`chattering_index`) and its worst sliding
1 s window after the first second (:func:`worst_window_chattering`: an actuator sees the
worst window, not the run's average), the torque rate
(:func:`torque_rate`: the largest and the RMS |d tau/dt| an actuator has to follow), the
largest torque (:func:`max_abs_torque`) and, per joint, the largest torque over the joint's
effort limit (:func:`limit_ratio`).

All functions take plain numpy arrays: sample times ``t`` of shape (N,), per-joint signals
(``e``, ``bound``, ``tau``) of shape (N, p) and per-sample scalars (``E``) of shape (N,).
Angles are in rad, torques in N m, times in s (m and N for prismatic joints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InputError, NonFiniteError, ParameterError, ShapeError

if TYPE_CHECKING:
    from ..sim.result import SimulationResult

__all__ = [
    "SteadyStateWindow",
    "arrival_time",
    "chattering_index",
    "compute_metrics",
    "iae",
    "limit_ratio",
    "max_abs_torque",
    "metrics_of",
    "min_bound_margin",
    "reference_error",
    "rms_error",
    "rough_error",
    "settled_arrival_time",
    "settling_start",
    "torque_energy",
    "torque_rate",
    "worst_window_chattering",
]


@dataclass(frozen=True)
class SteadyStateWindow:
    """The time interval ``[start, end)`` over which the steady-state indexes are taken.

    ``E2`` is the maximum of ``E`` over the samples with ``start <= t < end``; ``T0`` is the
    earliest sample time after which ``E`` stays in its settled band until the window's end
    (:func:`settled_arrival_time`).

    Attributes:
        start: Start of the window [s], included; ``>= 0``.
        end: End of the window [s], excluded; ``> start``. None means the end of the run
            (every sample with ``t >= start`` is inside).

    Raises:
        ParameterError: ``start`` is negative or not finite, or ``end`` is not finite or not
            greater than ``start``.

    """

    start: float
    end: float | None = None

    def __post_init__(self) -> None:
        start = _as_float(self.start, "window start")
        if not math.isfinite(start) or start < 0.0:
            raise ParameterError(
                f"window start must be a finite time >= 0 s, got {self.start!r}"
            )
        object.__setattr__(self, "start", start)
        if self.end is not None:
            end = _as_float(self.end, "window end")
            if not math.isfinite(end) or end <= start:
                raise ParameterError(
                    f"window end must be a finite time > start = {start:g} s "
                    f"(or None for the end of the run), got {self.end!r}"
                )
            object.__setattr__(self, "end", end)

    def contains(self, t: np.ndarray) -> np.ndarray:
        """Boolean mask of the sample times inside ``[start, end)``.

        Args:
            t: Sample times [s], any shape.

        Returns:
            Mask of the same shape as ``t``.

        """
        t = np.asarray(t, dtype=float)
        mask = t >= self.start
        if self.end is not None:
            mask &= t < self.end
        return mask

    def before_end(self, t: np.ndarray) -> np.ndarray:
        """Boolean mask of the sample times before the window's end (all of them if None).

        Args:
            t: Sample times [s], any shape.

        Returns:
            Mask of the same shape as ``t``.

        """
        t = np.asarray(t, dtype=float)
        if self.end is None:
            return np.ones(t.shape, dtype=bool)
        return t < self.end

    def describe(self) -> str:
        """Return the written definition of E2 and T0 under this window, for results.

        Returns:
            E.g. ``"E2 = max E over t in [5, 10) s; T0 = earliest sample time after which E
            stays <= max E from t_s on until the window's end (10 s), t_s = where E stops
            decreasing after 5 s (T0_window: the same with E2 as the band) (E = ||e||_1 per
            sample; E1 = RMS of E over all samples)"``.

        """
        if self.end is None:
            interval = f"t >= {self.start:g} s (to the end of the run)"
            until = "until the end of the run"
        else:
            interval = f"t in [{self.start:g}, {self.end:g}) s"
            until = f"until the window's end ({self.end:g} s)"
        return (
            f"E2 = max E over {interval}; "
            f"T0 = earliest sample time after which E stays <= max E from t_s on {until}, "
            f"t_s = where E stops decreasing at or after {self.start:g} s "
            "(T0_window: the same with E2 as the band) "
            "(E = ||e||_1 per sample; E1 = RMS of E over all samples)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping ``{"start": s, "end": s or None}``."""
        return {"start": float(self.start), "end": None if self.end is None else float(self.end)}


# --------------------------------------------------------------------------- validation


def _as_float(value: Any, name: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be a number, got {value!r}") from exc


def _dt(dt: Any) -> float:
    value = _as_float(dt, "dt")
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(f"dt must be a finite period > 0 s, got {dt!r}")
    return value


def _array(x: Any, name: str) -> np.ndarray:
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array: {exc}") from exc


def _finite(x: np.ndarray, name: str) -> None:
    if not np.all(np.isfinite(x)):
        bad = np.argwhere(~np.isfinite(x))[0]
        where = tuple(int(i) for i in bad)
        raise NonFiniteError(f"{name} holds NaN or inf (first at index {where})")


def _series(x: Any, name: str, n: int | None = None) -> np.ndarray:
    """Check ``x`` is a finite 1-D array of shape (N,), N >= 1 (N == n if given)."""
    x = _array(x, name)
    if x.ndim != 1 or x.shape[0] == 0 or (n is not None and x.shape[0] != n):
        expected = "(N,) with N >= 1" if n is None else f"({n},)"
        raise ShapeError(f"{name} must have shape {expected}, got {x.shape}")
    _finite(x, name)
    return x


def _joint_signal(x: Any, name: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Check ``x`` is 2-D of shape (N, p), N, p >= 1 (== shape if given); not finiteness."""
    x = _array(x, name)
    if x.ndim != 2 or x.shape[0] == 0 or x.shape[1] == 0 or (
        shape is not None and x.shape != shape
    ):
        expected = "(N, p) with N, p >= 1" if shape is None else str(shape)
        raise ShapeError(f"{name} must have shape {expected}, got {x.shape}")
    return x


def _times(t: Any) -> np.ndarray:
    t = _series(t, "t")
    if t.shape[0] > 1 and not np.all(np.diff(t) > 0.0):
        raise InputError("t must be strictly increasing")
    return t


def _window(window: Any) -> SteadyStateWindow:
    if not isinstance(window, SteadyStateWindow):
        raise ParameterError(
            f"window must be a SteadyStateWindow, got {type(window).__name__}"
        )
    return window


def _window_mask(t: np.ndarray, window: SteadyStateWindow) -> np.ndarray:
    mask = window.contains(t)
    if not np.any(mask):
        end = "end of run" if window.end is None else f"{window.end:g} s"
        raise ParameterError(
            f"steady-state window [{window.start:g} s, {end}) holds no samples: "
            f"the run covers t in [{t[0]:g}, {t[-1]:g}] s"
        )
    return mask


# --------------------------------------------------------------------------- indexes


def reference_error(e: np.ndarray) -> np.ndarray:
    """Compute the reference error ``E(t_k) = ||e(t_k)||_1`` (paper's index 1).

    Args:
        e: Tracking errors [rad], shape (N, p); finite.

    Returns:
        E [rad], shape (N,).

    Raises:
        ShapeError: ``e`` is not (N, p).
        NonFiniteError: ``e`` holds NaN or inf.

    """
    e = _joint_signal(e, "e")
    _finite(e, "e")
    return np.sum(np.abs(e), axis=1)


def rms_error(E: np.ndarray) -> float:
    """Root mean square error ``E1 = sqrt(1/N sum_k E(t_k)^2)`` over all samples (index 2).

    Args:
        E: Reference error [rad], shape (N,); finite.

    Returns:
        E1 [rad].

    Raises:
        ShapeError: ``E`` is not (N,) with N >= 1.
        NonFiniteError: ``E`` holds NaN or inf.

    """
    E = _series(E, "E")
    return float(np.sqrt(np.mean(E**2)))


def rough_error(t: np.ndarray, E: np.ndarray, window: SteadyStateWindow) -> float:
    """Rough error ``E2 = max E(t_k)`` over the samples ``t_k`` in the window (index 3).

    Args:
        t: Sample times [s], shape (N,), strictly increasing.
        E: Reference error [rad], shape (N,).
        window: The steady-state window ``[start, end)``.

    Returns:
        E2 [rad].

    Raises:
        ShapeError: ``t`` or ``E`` has the wrong shape.
        NonFiniteError: ``t`` or ``E`` holds NaN or inf.
        ParameterError: the window holds no samples.

    """
    window = _window(window)
    t = _times(t)
    E = _series(E, "E", t.shape[0])
    return float(np.max(E[_window_mask(t, window)]))


def arrival_time(t: np.ndarray, E: np.ndarray, E2: float, window: SteadyStateWindow) -> float:
    """Arrival time ``T0``: when E converges to E2 (paper's index 4).

    ``T0`` is the earliest sample time ``t_k`` such that ``E(t_j) <= E2`` for every sample
    ``t_j`` in ``[t_k, window end)``; it is ``t[0]`` if E never exceeds E2 before the
    window's end. With ``E2`` from :func:`rough_error` on the same window, ``T0 <= start``
    (or the first sample at or after it), and a late excursion above E2 before the window
    starts moves T0 to the sample after that excursion.

    Args:
        t: Sample times [s], shape (N,), strictly increasing.
        E: Reference error [rad], shape (N,).
        E2: Threshold [rad], finite.
        window: The steady-state window; only its end matters here.

    Returns:
        T0 [s], a sample time.

    Raises:
        ShapeError: ``t`` or ``E`` has the wrong shape.
        NonFiniteError: ``t`` or ``E`` holds NaN or inf.
        ParameterError: ``E2`` is not finite, the window holds no samples, or E exceeds E2
            at the last sample before the window's end (E never converges to E2).

    """
    window = _window(window)
    t = _times(t)
    E = _series(E, "E", t.shape[0])
    threshold = _as_float(E2, "E2")
    if not math.isfinite(threshold):
        raise ParameterError(f"E2 must be finite, got {E2!r}")
    _window_mask(t, window)
    considered = window.before_end(t)  # a prefix of the samples, since t increases
    above = np.flatnonzero((E > threshold) & considered)
    if above.size == 0:
        return float(t[0])
    k = int(above[-1]) + 1
    if k >= t.shape[0] or not considered[k]:
        raise ParameterError(
            f"E = {E[k - 1]:.6g} exceeds E2 = {threshold:.6g} at t = {t[k - 1]:g} s, the last "
            "sample before the window's end: E never converges to E2"
        )
    return float(t[k])


def settling_start(t: np.ndarray, E: np.ndarray, window: SteadyStateWindow) -> float:
    """Where E stops decreasing: the first window sample t_k with E(t_{k+1}) >= E(t_k).

    The window's start if E is not decreasing there; the last sample before the window's
    end if E decreases all the way.

    Args:
        t: Sample times [s], shape (N,), strictly increasing.
        E: Reference error [rad], shape (N,).
        window: The steady-state window.

    Returns:
        t_s [s], a sample time inside the window.

    Raises:
        ShapeError, NonFiniteError: bad ``t`` or ``E``.
        ParameterError: the window holds no samples.

    """
    window = _window(window)
    t = _times(t)
    E = _series(E, "E", t.shape[0])
    inside = np.flatnonzero(_window_mask(t, window))
    first, last = int(inside[0]), int(inside[-1])
    rising = np.flatnonzero(np.diff(E[first:last + 1]) >= 0.0)
    k = first + int(rising[0]) if rising.size else last
    return float(t[k])


def settled_arrival_time(t: np.ndarray, E: np.ndarray, window: SteadyStateWindow) -> float:
    """Arrival time ``T0``: when E's fall meets its settled band (paper's index 4).

    With ``t_s`` from :func:`settling_start` and the band ``E_s = max E(t_j)`` over the
    window samples ``t_j >= t_s``, T0 is the earliest sample time after which ``E <= E_s``
    until the window's end (``t[0]`` if E never exceeds E_s). T0 can exceed the window's
    start when E is still falling there; otherwise E_s = E2 and T0 equals
    :func:`arrival_time` (``T0_window``).

    Args:
        t: Sample times [s], shape (N,), strictly increasing.
        E: Reference error [rad], shape (N,).
        window: The steady-state window.

    Returns:
        T0 [s], a sample time no later than t_s.

    Raises:
        ShapeError, NonFiniteError: bad ``t`` or ``E``.
        ParameterError: the window holds no samples.

    """
    window = _window(window)
    t = _times(t)
    E = _series(E, "E", t.shape[0])
    start = settling_start(t, E, window)
    band = float(np.max(E[window.contains(t) & (t >= start)]))
    return arrival_time(t, E, band, window)


def min_bound_margin(e: np.ndarray, bound: np.ndarray) -> float:
    """Smallest relative margin to the performance bound, ``min_{k,i} 1 - |e_i|/a_i``.

    1 means zero error, 0 means the error touches its bound, negative means a violation
    (``|e_i| > a_i``). A bound of ``+inf`` (no constraint) gives a margin of 1.

    Args:
        e: Tracking errors [rad], shape (N, p); finite.
        bound: Performance bounds ``a_i(t_k)`` [rad], shape (N, p); > 0, may be ``+inf``.

    Returns:
        The margin (dimensionless).

    Raises:
        ShapeError: ``e`` or ``bound`` has the wrong shape.
        NonFiniteError: ``e`` holds NaN or inf, or ``bound`` holds NaN.
        InputError: a bound is <= 0.

    """
    e, bound = _error_and_bound(e, bound)
    return float(np.min(1.0 - np.abs(e) / bound))


def _error_and_bound(e: Any, bound: Any) -> tuple[np.ndarray, np.ndarray]:
    e = _joint_signal(e, "e")
    _finite(e, "e")
    bound = _joint_signal(bound, "bound", e.shape)
    if np.any(np.isnan(bound)):
        raise NonFiniteError("bound holds NaN")
    if np.any(bound <= 0.0):
        k, i = np.argwhere(bound <= 0.0)[0]
        raise InputError(
            f"bound must be > 0, got {bound[k, i]:g} at sample {int(k)}, joint {int(i)}"
        )
    return e, bound


def iae(t: np.ndarray, E: np.ndarray, dt: float) -> float:
    """Integral of the reference error, ``IAE = dt * sum_k E(t_k)`` (rectangle rule).

    Each sample is held over ``[t_k, t_k + dt)``, as the controller's torque is.

    Args:
        t: Sample times [s], shape (N,) (checked against ``E``).
        E: Reference error [rad], shape (N,).
        dt: Sample period [s], > 0.

    Returns:
        IAE [rad s].

    Raises:
        ShapeError: ``t`` or ``E`` has the wrong shape.
        NonFiniteError: ``t`` or ``E`` holds NaN or inf.
        ParameterError: ``dt`` is not a finite positive number.

    """
    t = _times(t)
    E = _series(E, "E", t.shape[0])
    return float(_dt(dt) * np.sum(E))


def _torque(tau: Any) -> np.ndarray:
    tau = _joint_signal(tau, "tau")
    _finite(tau, "tau")
    return tau


def torque_energy(tau: np.ndarray, dt: float) -> float:
    """Torque energy ``dt * sum_k ||tau(t_k)||_2^2`` (integral of ||tau||^2 dt).

    Args:
        tau: Torques [N m], shape (N, p); finite.
        dt: Sample period [s], > 0.

    Returns:
        The integral [N^2 m^2 s].

    Raises:
        ShapeError: ``tau`` is not (N, p).
        NonFiniteError: ``tau`` holds NaN or inf.
        ParameterError: ``dt`` is not a finite positive number.

    """
    tau = _torque(tau)
    return float(_dt(dt) * np.sum(tau**2))


def chattering_index(tau: np.ndarray, dt: float) -> float:
    """Total variation of the torque per second, ``sum_k ||tau_{k+1} - tau_k||_1 / (N dt)``.

    ``N dt`` is the duration the N samples cover. A constant torque gives 0; a square wave
    of amplitude A on one joint switching every sample gives about ``2 A / dt``.

    Args:
        tau: Torques [N m], shape (N, p); finite.
        dt: Sample period [s], > 0.

    Returns:
        The index [N m / s].

    Raises:
        ShapeError: ``tau`` is not (N, p).
        NonFiniteError: ``tau`` holds NaN or inf.
        ParameterError: ``dt`` is not a finite positive number.

    """
    tau = _torque(tau)
    step = _dt(dt)
    variation = np.sum(np.abs(np.diff(tau, axis=0)))
    return float(variation / (tau.shape[0] * step))


def worst_window_chattering(tau: np.ndarray, dt: float, width: float = 1.0,
                            skip: float = 1.0) -> float:
    """Chattering of the worst sliding window: max over k of TV(tau on [t_k, t_k + width)) / width.

    ``TV`` is the total variation ``sum ||tau_{j+1} - tau_j||_1`` over the ``n = round(width
    / dt)`` sample steps of a window; windows start at every sample from ``skip`` seconds
    after the first sample on (the first second holds the reaching transient, which every
    law has). A run shorter than ``skip + width`` is scored on its last ``width`` seconds,
    one shorter than ``width`` on all of it (as :func:`chattering_index`, per step). The
    average :func:`chattering_index` of a run hides a burst: 3 300 N m/s over 9 s and
    14 N m/s over 10 s average to 1 666.

    Args:
        tau: Torques [N m], shape (N, p); finite.
        dt: Sample period [s], > 0.
        width: Window length [s], >= dt.
        skip: Time after the first sample before the first window starts [s], >= 0.

    Returns:
        The index [N m / s]; 0 for a single sample.

    Raises:
        ShapeError: ``tau`` is not (N, p).
        NonFiniteError: ``tau`` holds NaN or inf.
        ParameterError: ``dt`` is not a finite positive number, ``width`` is shorter than
            ``dt`` or not finite, or ``skip`` is negative or not finite.

    """
    tau = _torque(tau)
    step = _dt(dt)
    span = _as_float(width, "width")
    if not (math.isfinite(span) and span >= step):
        raise ParameterError(f"width must be a finite window of at least dt = {step:g} s, "
                             f"got {width!r}")
    lead = _as_float(skip, "skip")
    if not (math.isfinite(lead) and lead >= 0.0):
        raise ParameterError(f"skip must be a finite time >= 0 s, got {skip!r}")
    steps = np.sum(np.abs(np.diff(tau, axis=0)), axis=1)  # variation of each sample step
    if steps.size == 0:
        return 0.0
    n = max(1, int(round(span / step)))
    if steps.size <= n:
        return float(np.sum(steps) / (steps.size * step))
    first = min(int(math.ceil(lead / step - 1e-9)), steps.size - n)
    total = np.concatenate(([0.0], np.cumsum(steps)))
    windows = total[first + n:] - total[first:steps.size - n + 1]
    return float(np.max(windows) / (n * step))


def torque_rate(tau: np.ndarray, dt: float) -> dict[str, float]:
    """How fast the torque moves: ``|tau_{k+1,i} - tau_{k,i}| / dt`` over samples and joints.

    The rate an actuator must follow; a torque that switches sign every sample at amplitude
    A has a rate ``2 A / dt``.

    Args:
        tau: Torques [N m], shape (N, p); finite.
        dt: Sample period [s], > 0.

    Returns:
        ``{"max": largest rate, "rms": RMS over samples and joints}`` [N m / s]; zeros for
        a single sample.

    Raises:
        ShapeError: ``tau`` is not (N, p).
        NonFiniteError: ``tau`` holds NaN or inf.
        ParameterError: ``dt`` is not a finite positive number.

    """
    tau = _torque(tau)
    step = _dt(dt)
    if tau.shape[0] < 2:
        return {"max": 0.0, "rms": 0.0}
    rate = np.abs(np.diff(tau, axis=0)) / step
    return {"max": float(np.max(rate)), "rms": float(np.sqrt(np.mean(rate**2)))}


def max_abs_torque(tau: np.ndarray) -> float:
    """Largest torque magnitude ``max_{k,i} |tau_i(t_k)|``.

    Args:
        tau: Torques [N m], shape (N, p); finite.

    Returns:
        The maximum [N m].

    Raises:
        ShapeError: ``tau`` is not (N, p).
        NonFiniteError: ``tau`` holds NaN or inf.

    """
    return float(np.max(np.abs(_torque(tau))))


def limit_ratio(tau: np.ndarray, effort: np.ndarray) -> list[float]:
    """Per joint, ``max_k |tau_i(t_k)| / effort_i``: above 1 the joint was asked for more.

    Args:
        tau: Torques [N m], shape (N, p); finite.
        effort: The joints' effort limits [N m], shape (p,), > 0 (``inf``: no limit, ratio 0).

    Returns:
        p ratios.

    Raises:
        ShapeError: ``tau`` is not (N, p) or ``effort`` not (p,).
        NonFiniteError: ``tau`` holds NaN or inf.
        InputError: an effort limit is not > 0.

    """
    tau = _torque(tau)
    limits = np.asarray(effort, dtype=float)
    if limits.shape != (tau.shape[1],):
        raise ShapeError(f"effort must have shape ({tau.shape[1]},), got {limits.shape}")
    if not np.all(limits > 0.0):
        raise InputError(f"effort limits must be > 0, got {limits.tolist()}")
    return [float(x) for x in np.max(np.abs(tau), axis=0) / limits]


# --------------------------------------------------------------------------- all at once


def compute_metrics(
    t: np.ndarray,
    e: np.ndarray,
    bound: np.ndarray,
    tau: np.ndarray,
    dt: float,
    window: SteadyStateWindow,
) -> dict[str, Any]:
    """Every index of one run, as plain Python floats and bools (JSON-serialisable).

    Args:
        t: Sample times [s], shape (N,), strictly increasing.
        e: Tracking errors [rad], shape (N, p).
        bound: Performance bounds [rad], shape (N, p); > 0, ``+inf`` for no constraint.
        tau: Torques [N m], shape (N, p).
        dt: Sample period [s], > 0.
        window: Steady-state window for E2 and T0.

    Returns:
        ``{"E1", "E2", "T0", "T0_window", "min_margin", "bound_violated", "IAE",
        "torque_energy", "chattering", "chattering_worst_1s", "max_torque_rate",
        "rms_torque_rate", "max_abs_tau", "window"}``; ``chattering_worst_1s`` from
        :func:`worst_window_chattering` (1 s windows after the first second); ``T0`` from
        :func:`settled_arrival_time`, ``T0_window`` from :func:`arrival_time` with E2 (the
        former reading); ``bound_violated`` is True when some ``|e_i| >= a_i``; ``window``
        is :meth:`SteadyStateWindow.to_dict` plus ``"definition"``:
        :meth:`SteadyStateWindow.describe`.

    Raises:
        ShapeError: an array has the wrong shape (the message names expected and given).
        NonFiniteError: a signal holds NaN or inf.
        InputError: ``t`` is not strictly increasing, or a bound is <= 0.
        ParameterError: invalid ``dt`` or window, or the window holds no samples.

    """
    window = _window(window)
    t = _times(t)
    e, bound = _error_and_bound(e, bound)
    if e.shape[0] != t.shape[0]:
        raise ShapeError(f"e must have shape ({t.shape[0]}, p) like t, got {e.shape}")
    tau = _joint_signal(tau, "tau", e.shape)
    step = _dt(dt)
    E = reference_error(e)
    E2 = rough_error(t, E, window)
    rate = torque_rate(tau, step)
    return {
        "E1": rms_error(E),
        "E2": E2,
        "T0": settled_arrival_time(t, E, window),
        "T0_window": arrival_time(t, E, E2, window),
        "min_margin": min_bound_margin(e, bound),
        "bound_violated": bool(np.any(np.abs(e) >= bound)),
        "IAE": iae(t, E, step),
        "torque_energy": torque_energy(tau, step),
        "chattering": chattering_index(tau, step),
        "chattering_worst_1s": worst_window_chattering(tau, step),
        "max_torque_rate": rate["max"],
        "rms_torque_rate": rate["rms"],
        "max_abs_tau": max_abs_torque(tau),
        "window": {**window.to_dict(), "definition": window.describe()},
    }


def metrics_of(result: SimulationResult, window: SteadyStateWindow) -> dict[str, Any]:
    """:func:`compute_metrics` of a :class:`~uwrctl_pin.sim.result.SimulationResult`.

    Uses ``result.t``, ``result.e``, ``result.bound``, the commanded torque ``result.tau``
    and ``result.dt``. Does not modify ``result`` (store the return in ``result.metrics``).

    Args:
        result: A finished run.
        window: Steady-state window for E2 and T0.

    Returns:
        The mapping of :func:`compute_metrics`.

    """
    return compute_metrics(result.t, result.e, result.bound, result.tau, result.dt, window)
