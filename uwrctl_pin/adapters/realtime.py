"""A fixed-rate loop hosting lifecycle controllers against a wall clock (1 kHz by default).

:class:`RealtimeLoop` is what a robot stack's control thread does with the controllers of
:mod:`uwrctl_pin.adapters.lifecycle` (one per leg, each a :class:`LifecycleController` such as
:class:`~uwrctl_pin.adapters.ros2_control.JointEffortController`): every period it reads the
joint state, updates each controller once, writes the joint efforts, and sleeps until the
next deadline.

Interfaces. The loop owns (or is handed) three float64 arrays in the host's joint order,
``joint_names``: :attr:`~RealtimeLoop.position`, :attr:`~RealtimeLoop.velocity` (the state
interfaces ``"<joint>/position"``, ``"<joint>/velocity"``) and :attr:`~RealtimeLoop.effort`
(the command interfaces ``"<joint>/effort"``). Each controller's named interfaces are
resolved to places in these arrays once, when the loop is built: a controller whose joints
are consecutive in ``joint_names`` reads and writes views of them, any other gathers and
scatters through index arrays. A tick then calls
:meth:`~uwrctl_pin.adapters.lifecycle.LifecycleController.update_into` (the adapter's
``on_update``, the same call ``update`` makes, on arrays instead of name -> value mappings),
so a warm tick allocates nothing. The host fills the state through ``read_state(t,
position, velocity)`` and takes the efforts through ``write_command(t, effort)`` (callables
called every tick, outside the timed update), or writes and reads the arrays itself.

Schedule. Deadlines are absolute, on a grid of whole nanoseconds: ``deadline_k = origin + k
period`` on ``clock()`` (default :func:`time.perf_counter_ns`), never ``now + period``, so the
rate does not drift by the wake-up delays. Before each deadline the loop sleeps until
``spin`` before it, then polls the clock until it is reached (an OS sleep alone wakes
50-150 us late here). A tick that ends after the next deadline is an overrun: the deadlines
that already passed are skipped (counted as missed), the next tick runs at the first
deadline still ahead, on the same grid, as ros2_control's ``ros2_control_node`` does
(``next_iteration_time += overrun_count * period``). Controllers get the tick's deadline on
the grid as time, ``t0 + k period``, and the grid time since their previous tick as period
(``period``, or a multiple after missed deadlines): the times a simulator would give.

Records. Each tick writes into preallocated ring buffers of ``capacity`` ticks (the last
``capacity`` ticks are kept): :attr:`~RealtimeLoop.tick_index` (k on the grid),
:attr:`~RealtimeLoop.jitter_ns` (wake-up - deadline), :attr:`~RealtimeLoop.compute_ns` (the
controllers' updates, gather and scatter included: what the tick costs) and
:attr:`~RealtimeLoop.busy_ns` (wake-up to the end of ``write_command``).
:meth:`~RealtimeLoop.summary` gives their percentiles; :func:`allocations_per_tick`
measures with :mod:`tracemalloc` what a run of ticks keeps.

Why not ``loop-rate-limiters``: its ``RateLimiter.sleep`` schedules the next tick from the
wake-up (``perf_counter() + period``), so each tick's wake-up delay accumulates as drift;
it sleeps without a spin margin, logs a warning (allocating) in the loop, and its clock and
sleep cannot be replaced, so its schedule cannot be tested without a wall clock.
"""

from __future__ import annotations

import contextlib
import fnmatch
import math
import numbers
import os
import time as _time
import tracemalloc
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from ..exceptions import InterfaceError, LifecycleError, ParameterError, ShapeError
from .lifecycle import EFFORT, POSITION, VELOCITY, LifecycleController

__all__ = ["RealtimeLoop", "allocations_per_tick", "fifo_priority", "DEFAULT_PERIOD",
           "DEFAULT_SPIN"]

#: Default period [s]: 1 kHz.
DEFAULT_PERIOD = 1e-3
#: Default spin margin [s]: how long before a deadline the loop stops sleeping and polls
#: the clock. Above the OS sleep's usual lateness on this machine (p99 ~125 us idle).
DEFAULT_SPIN = 2e-4

#: Slots of RealtimeLoop._counts.
_COUNTS = _TICKS, _RECORDED, _OVERRUNS, _MISSED, _NEXT_K, _LAST_K = range(6)

StateReader = Callable[[float, np.ndarray, np.ndarray], object]
CommandWriter = Callable[[float, np.ndarray], object]


def _positive_time(value: object, name: str) -> float:
    if not (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value) and float(value) > 0):
        raise ParameterError(f"{name} must be a finite time > 0 s, got {value!r}")
    return float(value)


def _count(value: object, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < low:
        raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


class RealtimeLoop:
    """Host lifecycle controllers at a fixed period against a wall clock.

    Args:
        controllers: The hosted controllers (one per leg), configured (inactive or active);
            their joints must be among ``joint_names``, each joint in one controller only.
        joint_names: The host's joints, in the order of the state and effort arrays (e.g.
            ``robot.joint_names``). A joint no controller claims keeps effort 0.
        period: The loop's period [s] (> 0; kept as whole nanoseconds).
        read_state: ``read_state(t, position, velocity)`` fills the state arrays in place
            before each tick (and once before activation); None: the host fills them.
        write_command: ``write_command(t, effort)`` takes the efforts after each tick (the
            array is the loop's: copy what must outlive the next tick); None: nothing.
        position, velocity, effort: Arrays the host owns (float64, shape (n,), writeable);
            default: the loop allocates them, zeroed.
        capacity: Ticks kept in the records (a ring: the last ``capacity``).
        spin: The spin margin before each deadline [s] (>= 0; 0: sleep only).
        clock: Monotonic clock in integer nanoseconds (default :func:`time.perf_counter_ns`).
        sleep: Sleep for a time in seconds (default :func:`time.sleep`).

    Raises:
        ParameterError: A bad period, spin, capacity, callable or controller; a duplicate
            joint name.
        LifecycleError: A controller is not configured.
        InterfaceError: A controller's joint is not in ``joint_names`` or is claimed by two.
        ShapeError: A given array does not hold one entry per joint of ``joint_names``.

    Attributes:
        position, velocity, effort: The interface arrays, in ``joint_names`` order.
        tick_index, jitter_ns, compute_ns, busy_ns: The records (rings of ``capacity``).
        unclaimed: Joints of ``joint_names`` no controller claims.
    """

    joint_names: tuple[str, ...]
    controllers: tuple[LifecycleController, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    unclaimed: tuple[str, ...]
    capacity: int
    _counts: np.ndarray
    _times: np.ndarray
    tick_index: np.ndarray
    jitter_ns: np.ndarray
    compute_ns: np.ndarray
    busy_ns: np.ndarray
    _slots: tuple[tuple[Any, ...], ...]
    _clock: Callable[[], int]
    _sleep: Callable[[float], object]
    read_state: StateReader | None
    write_command: CommandWriter | None
    period_ns: int
    spin_ns: int
    period: float
    t0: float | None
    _stop: bool

    def __init__(self, controllers: Sequence[LifecycleController], joint_names: Sequence[str],
                 period: float = DEFAULT_PERIOD, *, read_state: StateReader | None = None,
                 write_command: CommandWriter | None = None,
                 position: np.ndarray | None = None, velocity: np.ndarray | None = None,
                 effort: np.ndarray | None = None, capacity: int = 10_000,
                 spin: float = DEFAULT_SPIN,
                 clock: Callable[[], int] = _time.perf_counter_ns,
                 sleep: Callable[[float], object] = _time.sleep) -> None:
        period = _positive_time(period, "period")
        self.period_ns = round(period * 1e9)
        if self.period_ns < 1:
            raise ParameterError(f"period must be at least 1 ns, got {period!r}")
        #: The period [s] the controllers get: the whole nanoseconds of the grid.
        self.period = self.period_ns / 1e9
        if not (isinstance(spin, numbers.Real) and not isinstance(spin, bool)
                and math.isfinite(spin) and spin >= 0):
            raise ParameterError(f"spin must be a finite time >= 0 s, got {spin!r}")
        self.spin_ns = round(float(spin) * 1e9)
        capacity = _count(capacity, "capacity", 1)
        for name, function in (("read_state", read_state), ("write_command", write_command)):
            if function is not None and not callable(function):
                raise ParameterError(f"{name} must be a callable or None, got "
                                     f"{type(function).__name__}")
        for name, function in (("clock", clock), ("sleep", sleep)):
            if not callable(function):
                raise ParameterError(f"{name} must be a callable, got {type(function).__name__}")
        self.joint_names = self._joint_names(joint_names)
        n = len(self.joint_names)
        self.position = self._array(position, "position", n)
        self.velocity = self._array(velocity, "velocity", n)
        self.effort = self._array(effort, "effort", n)
        self.controllers = self._controllers(controllers)
        self._slots = self._bind()
        self.read_state, self.write_command = read_state, write_command
        self._clock, self._sleep = clock, sleep
        self.capacity = capacity
        self.tick_index = np.zeros(capacity, dtype=np.int64)
        self.jitter_ns = np.zeros(capacity, dtype=np.int64)
        self.compute_ns = np.zeros(capacity, dtype=np.int64)
        self.busy_ns = np.zeros(capacity, dtype=np.int64)
        # The counts and times in arrays, not Python numbers: a run replaces no object
        # (an int above 256 is one), so tracing it finds nothing kept.
        self._counts = np.zeros(len(_COUNTS), dtype=np.int64)
        self._counts[_LAST_K] = -1  # grid index of the last tick run (none yet)
        self._times = np.zeros(2)  # CPU and wall time of the runs since clear_records [s]
        self.t0 = None
        self._stop = False

    # ------------------------------------------------------------------ building
    @staticmethod
    def _joint_names(joint_names: Sequence[str]) -> tuple[str, ...]:
        if isinstance(joint_names, str) or not isinstance(joint_names, Sequence):
            raise ParameterError(f"joint_names must be a sequence of joint names, got "
                                 f"{type(joint_names).__name__} {joint_names!r:.60}")
        names = tuple(joint_names)
        bad = [name for name in names if not isinstance(name, str) or not name]
        if bad or not names:
            raise ParameterError(f"joint_names must be non-empty joint names, got "
                                 f"{list(names)!r:.120}")
        twice = sorted({name for name in names if names.count(name) > 1})
        if twice:
            raise ParameterError(f"joint_names repeat {', '.join(twice)}")
        return names

    def _array(self, given: np.ndarray | None, name: str, n: int) -> np.ndarray:
        if given is None:
            return np.zeros(n)
        if not (type(given) is np.ndarray and given.dtype == np.float64):
            raise ParameterError(f"{name} must be a float64 numpy array, got "
                                 f"{type(given).__name__} {getattr(given, 'dtype', '')}")
        if given.shape != (n,):
            raise ShapeError(f"{name} has shape {given.shape}: the loop has {n} joints "
                             f"({', '.join(self.joint_names)}), so it needs shape ({n},)")
        if not given.flags.writeable:
            raise ParameterError(f"{name} must be writeable (the loop writes it)")
        return given

    def _controllers(self, controllers: Sequence[LifecycleController]
                     ) -> tuple[LifecycleController, ...]:
        if not isinstance(controllers, Sequence) or not controllers:
            raise ParameterError(f"controllers must be a non-empty sequence of "
                                 f"LifecycleController, got {controllers!r:.60}")
        for i, controller in enumerate(controllers):
            if not isinstance(controller, LifecycleController):
                raise ParameterError(f"controllers[{i}] must be a LifecycleController (e.g. "
                                     f"adapters.JointEffortController), got "
                                     f"{type(controller).__name__}")
            if controller.lifecycle_state == "unconfigured":
                raise LifecycleError(f"controllers[{i}] is unconfigured: configure(leg, "
                                     f"params) it before the loop hosts it")
        if len({id(c) for c in controllers}) != len(controllers):
            raise ParameterError("controllers holds the same controller twice")
        return tuple(controllers)

    def _bind(self) -> tuple[tuple[Any, ...], ...]:
        """Each controller's interfaces resolved to views or index arrays of the loop's."""
        index = {name: i for i, name in enumerate(self.joint_names)}
        owner: dict[str, int] = {}
        slots: list[tuple[Any, ...]] = []
        for c, controller in enumerate(self.controllers):
            for interface in (*controller.state_interfaces, *controller.command_interfaces):
                joint, _, kind = interface.rpartition("/")
                if kind not in (POSITION, VELOCITY, EFFORT) or joint not in index:
                    raise InterfaceError(
                        f"controllers[{c}] needs interface {interface!r}, which the loop "
                        f"does not have; its joints: {', '.join(self.joint_names)}")
            joints = controller.joint_names
            for joint in joints:
                if joint in owner and owner[joint] != c:
                    raise InterfaceError(f"joint {joint} is claimed by controllers"
                                         f"[{owner[joint]}] and controllers[{c}]")
                owner[joint] = c
            where = np.array([index[joint] for joint in joints], dtype=np.intp)
            start = int(where[0]) if len(where) else 0
            if np.array_equal(where, np.arange(start, start + len(where))):
                part = slice(start, start + len(where))
                q, v, tau = self.position[part], self.velocity[part], self.effort[part]
                slots.append((controller.update_into, q, v, tau, None))
            else:
                p = len(where)
                slots.append((controller.update_into, np.zeros(p), np.zeros(p), np.zeros(p),
                              where))
        self.unclaimed = tuple(j for j in self.joint_names if j not in owner)
        return tuple(slots)

    # ------------------------------------------------------------------ lifecycle
    def activate(self, t0: float = 0.0) -> None:
        """Start the controllers' time at t0 [s]: read the state, activate the inactive ones.

        Controllers already active are left as they are. Called by the first :meth:`run`
        when not called before.
        """
        if not (isinstance(t0, numbers.Real) and not isinstance(t0, bool)
                and math.isfinite(t0)):
            raise ParameterError(f"t0 must be a finite time [s], got {t0!r}")
        t0 = float(t0)
        if self.read_state is not None:
            self.read_state(t0, self.position, self.velocity)
        for controller in self.controllers:
            if controller.lifecycle_state == "inactive":
                controller.activate(t0, controller.state_from_arrays(
                    self.joint_names, self.position, self.velocity))
        self.t0 = t0
        self._counts[_NEXT_K], self._counts[_LAST_K] = 0, -1

    def deactivate(self) -> None:
        """Deactivate the active controllers and zero the efforts (the host holds them)."""
        for controller in self.controllers:
            if controller.lifecycle_state == "active":
                controller.deactivate()
        self.effort[:] = 0.0
        self.t0 = None

    def stop(self) -> None:
        """End :meth:`run` after the current tick (from ``read_state``, ``write_command``)."""
        self._stop = True

    # ------------------------------------------------------------------ the loop
    def run(self, ticks: int) -> int:
        """Run ``ticks`` ticks on the grid (fewer after :meth:`stop`); the ticks run.

        The grid's origin is the clock at the call: the first tick runs at once, the k-th
        ``k`` periods later (missed deadlines skipped). A later ``run`` continues the
        controllers' time where this one ended (the pause between runs is not theirs).
        A controller's error (a lost envelope) ends the run and propagates, with the
        ticks before it recorded. :meth:`summary` reads the records.
        """
        ticks = _count(ticks, "ticks", 0)
        if self.t0 is None:
            self.activate(0.0)
        assert self.t0 is not None  # activated
        t0, period_s, period_ns, spin_ns = self.t0, self.period, self.period_ns, self.spin_ns
        clock, sleep = self._clock, self._sleep
        read, write = self.read_state, self.write_command
        position, velocity, effort = self.position, self.velocity, self.effort
        slots = self._slots
        capacity = self.capacity
        tick_index, jitter, compute, busy = (self.tick_index, self.jitter_ns, self.compute_ns,
                                             self.busy_ns)
        take = np.take
        self._stop = False
        counts = self._counts
        k, last_k = int(counts[_NEXT_K]), int(counts[_LAST_K])
        n, r = int(counts[_TICKS]), int(counts[_RECORDED])
        overruns, missed = int(counts[_OVERRUNS]), int(counts[_MISSED])
        end_n = n + ticks
        cpu_start = _time.process_time()
        origin = clock()  # the next tick is due now
        base = k
        try:
            while n < end_n and not self._stop:
                deadline = origin + (k - base) * period_ns
                now = clock()
                if now < deadline:
                    rest = deadline - now - spin_ns
                    if rest > 0:
                        sleep(rest * 1e-9)
                        now = clock()
                    while now < deadline:
                        now = clock()
                wake = now
                t = t0 + k * period_s
                dt = period_s if k - last_k == 1 else (k - last_k) * period_s
                if read is not None:
                    read(t, position, velocity)
                start = clock()
                for update_into, q, v, tau, where in slots:
                    if where is None:
                        update_into(t, dt, q, v, tau)
                    else:
                        take(position, where, out=q)
                        take(velocity, where, out=v)
                        update_into(t, dt, q, v, tau)
                        effort[where] = tau
                done = clock()
                if write is not None:
                    write(t, effort)
                end = clock()
                i = r % capacity
                tick_index[i] = k
                jitter[i] = wake - deadline
                compute[i] = done - start
                busy[i] = end - wake
                n += 1
                r += 1
                last_k = k
                k += 1
                late = end - (deadline + period_ns)
                if late > 0:  # ended after the next deadline: skip the ones passed
                    overruns += 1
                    skip = -(-late // period_ns)
                    missed += skip
                    k += skip
        finally:
            counts[_TICKS], counts[_RECORDED] = n, r
            counts[_OVERRUNS], counts[_MISSED] = overruns, missed
            counts[_NEXT_K], counts[_LAST_K] = k, last_k
            self._times[0] += _time.process_time() - cpu_start
            self._times[1] += (clock() - origin) * 1e-9
        return n - (end_n - ticks)

    @property
    def ticks(self) -> int:
        """Ticks run since the loop was built (updated when a :meth:`run` returns)."""
        return int(self._counts[_TICKS])

    @property
    def overruns(self) -> int:
        """Ticks that ended after the next deadline, since :meth:`clear_records`."""
        return int(self._counts[_OVERRUNS])

    @property
    def missed(self) -> int:
        """Deadlines skipped after overruns, since :meth:`clear_records`."""
        return int(self._counts[_MISSED])

    # ------------------------------------------------------------------ records
    def clear_records(self) -> None:
        """Forget the records and counts so far (e.g. after warm-up ticks); ``ticks`` stays."""
        self._counts[[_RECORDED, _OVERRUNS, _MISSED]] = 0
        self._times[:] = 0.0

    def recorded(self) -> dict[str, np.ndarray]:
        """Copies of the kept records in tick order: tick, jitter_ns, compute_ns, busy_ns."""
        recorded = int(self._counts[_RECORDED])
        count = min(recorded, self.capacity)
        first = recorded - count
        order = (first + np.arange(count)) % self.capacity
        return {"tick": self.tick_index[order], "jitter_ns": self.jitter_ns[order],
                "compute_ns": self.compute_ns[order], "busy_ns": self.busy_ns[order]}

    def summary(self) -> dict[str, Any]:
        """Counts and the p50/p99/max [us] of the kept compute, jitter and busy records.

        ``ticks``, ``overruns``, ``missed`` since :meth:`clear_records`; ``cpu_share``: the
        process's CPU time over the wall time of the runs (the spin and the host's calls
        included).
        """
        records = self.recorded()
        out: dict[str, Any] = {
            "ticks": int(self._counts[_RECORDED]), "recorded": int(len(records["tick"])),
            "period_us": self.period_ns / 1e3, "overruns": self.overruns,
            "missed": self.missed, "legs": len(self.controllers),
            "joints": sum(len(c.joint_names) for c in self.controllers),
            "cpu_share": (float(self._times[0] / self._times[1]) if self._times[1] > 0
                          else math.nan),
        }
        for key in ("compute", "jitter", "busy"):
            values = records[f"{key}_ns"] / 1e3
            if len(values):
                p50, p99 = np.percentile(values, [50, 99])
                out[key] = {"p50_us": float(p50), "p99_us": float(p99),
                            "max_us": float(values.max())}
            else:
                out[key] = {"p50_us": math.nan, "p99_us": math.nan, "max_us": math.nan}
        return out


def allocations_per_tick(loop: RealtimeLoop, ticks: int = 1000, warmup: int = 100
                         ) -> dict[str, float]:
    """What the ticks of ``loop`` allocate and keep, measured with :mod:`tracemalloc`.

    Runs ``warmup`` ticks untraced, then two traced runs of ``ticks`` ticks each (the loop's
    own clock and sleep: the path a timed run takes, the controllers, the state reader and
    the command writer included). Python makes and frees small objects inside any call
    (the clock's integers, Pinocchio's array wrappers, numba's argument tuples); what a
    tick must not do is keep any:

    * ``bytes_per_tick``, ``blocks_per_tick``: the traced memory and live blocks the second
      run added, per tick (0 when nothing accumulates);
    * ``first_run_bytes``: what the first traced run left: a constant, not per tick (the
      snapshot taken after it, objects first traced there; it does not grow with
      ``ticks``);
    * ``peak_bytes``: the most extra memory held at any moment of the second run (one
      tick's transient objects; it does not grow with ``ticks``).

    Starts and stops tracing itself (refused if tracing is already on).
    """
    ticks = _count(ticks, "ticks", 1)
    warmup = _count(warmup, "warmup", 0)
    if tracemalloc.is_tracing():
        raise ParameterError("allocations_per_tick starts tracemalloc itself; it is "
                             "already tracing")
    loop.run(warmup)
    own = (tracemalloc.Filter(False, tracemalloc.__file__),)
    fnmatch.fnmatch("", own[0].filename_pattern)  # the filter's compiled pattern, untraced
    # The readings go into an array: a reading held in Python ints would itself be
    # traced memory (32 bytes each) at the next one.
    size = np.zeros(4, dtype=np.int64)  # start, middle, end, peak
    tracemalloc.start()
    try:
        size[0] = tracemalloc.get_traced_memory()[0]
        loop.run(ticks)
        middle = tracemalloc.take_snapshot().filter_traces(own)
        size[1] = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        loop.run(ticks)
        size[2:4] = tracemalloc.get_traced_memory()
        end = tracemalloc.take_snapshot().filter_traces(own)
    finally:
        tracemalloc.stop()
    blocks = sum(stat.count_diff for stat in end.compare_to(middle, "filename"))
    return {"ticks": ticks, "bytes_per_tick": float(size[2] - size[1]) / ticks,
            "blocks_per_tick": blocks / ticks,
            "first_run_bytes": float(size[1] - size[0]),
            "peak_bytes": float(size[3] - size[1])}


@contextlib.contextmanager
def fifo_priority(priority: int | None) -> Iterator[bool]:
    """Run the calling thread under Linux's ``SCHED_FIFO`` at ``priority`` inside the block.

    What a robot stack's control thread asks for (ros2_control's node does, when allowed):
    a FIFO thread is not preempted by ordinary (``SCHED_OTHER``) processes. Yields whether
    it was granted (False without the privilege or off Linux; None asks for nothing and
    yields False); the previous policy is restored after the block. A FIFO thread that never
    sleeps can starve a core: the loop sleeps all but ``spin`` of each period.

    Raises:
        ParameterError: ``priority`` not an integer in 1..99.
    """
    if priority is None:
        yield False
        return
    if isinstance(priority, bool) or not isinstance(priority, numbers.Integral) \
            or not 1 <= priority <= 99:
        raise ParameterError(f"priority must be an integer in 1..99 (SCHED_FIFO), got "
                             f"{priority!r}")
    setter = getattr(os, "sched_setscheduler", None)
    if setter is None:
        yield False
        return
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        setter(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except OSError:
        yield False
        return
    try:
        yield True
    finally:
        setter(0, policy, param)
