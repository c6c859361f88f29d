"""The closed loop: a sampled controller, faulty actuators, a disturbance and a plant.

Each control tick k at ``t_k = t0 + k dt``:

1. the reference gives (q_d, v_d, a_d) at t_k and the controller's ``update`` runs exactly
   once on the measured (q, v), returning tau_c (never at integrator sub-steps);
2. the optional saturation clips tau_c to the leg's effort limits, the faults (2) give the
   actual torque ``tau = rho(t_k) tau_c + tau_b(t_k)`` and the disturbance omega is added;
3. that input is held (zero-order hold) while the plant (:mod:`uwrctl_pin.sim.plant`)
   advances over [t_k, t_k + dt]: by default RK4 on (1), ``qdd = ABA(q, qd, tau + omega)``,
   in ``substeps`` steps, on a copy of the controller's leg.

With ``sensors``, ``estimator`` or ``actuators`` the controller is given the estimate of
the measured state and its torque goes through a delay line and the drives before the
faults (:mod:`uwrctl_pin.sim.hardware`, docs/hardware-legs.md).
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import limits
from ..control.base import Controller
from ..control.estimators import Estimator
from ..control.sensors import SensorModel
from ..exceptions import BoundViolationError, ParameterError, SimulationError
from ..legs.leg import Leg
from ..plants.base import Plant
from ..plants.pinocchio import PinocchioPlant, as_plant
from . import kernels as k
from .actuators import ActuatorModel
from .disturbances import Disturbance, NoDisturbance
from .engine import Engine, as_engine, choose_engine, run_compiled
from .faults import ActuatorFault, FaultModel
from .hardware import LoopHardware
from .kernels import LogRow
from .metrics import (
    SteadyStateWindow,
    limit_ratio,
    metrics_of,
    torque_rate,
    worst_window_chattering,
)
from .references import Reference
from .result import Event, SimulationResult

__all__ = ["SimulationSettings", "simulate", "rk4_step", "Engine"]


@dataclass(frozen=True)
class SimulationSettings:
    """How a run is integrated.

    Attributes:
        duration: Simulated time [s] (> 0).
        dt: Control period [s] (> 0); the controller runs once per dt.
        substeps: RK4 steps of the plant per control period (>= 1).
        saturate: Clip the commanded torque at the leg's effort limits.
        stop_on_violation: For controllers that need the envelope (PPTSMC), end the run at
            a bound violation (the surface (10) is undefined outside); others only log it.
    """

    duration: float = 20.0
    dt: float = 1e-3
    substeps: int = 1
    saturate: bool = False
    stop_on_violation: bool = True

    def __post_init__(self):
        # numpy scalars (np.float32 dt, np.int64 substeps) are numbers too; stored as Python's
        object.__setattr__(self, "duration", _real(self.duration, "duration"))
        object.__setattr__(self, "dt", _real(self.dt, "dt"))
        object.__setattr__(self, "substeps", _count(self.substeps, "substeps"))
        for name in ("saturate", "stop_on_violation"):
            value = getattr(self, name)
            if not isinstance(value, bool | np.bool_):
                raise ParameterError(f"{name} must be True or False, got {value!r}")
            object.__setattr__(self, name, bool(value))
        if self.dt > self.duration:
            raise ParameterError(f"dt = {self.dt} s is longer than the duration {self.duration} s")
        if self.substeps > limits.MAX_SUBSTEPS:
            raise ParameterError(f"substeps must be at most {limits.MAX_SUBSTEPS} per tick, "
                                 f"got {self.substeps}")
        ticks = self.duration / self.dt
        if not math.isfinite(ticks) or ticks > 2**62:
            need = limits.format_bytes(ticks * limits.RUN_BYTES_PER_TICK_AND_JOINT)
            raise ParameterError(f"a run of {self.duration:.4g} s at dt = {self.dt:.4g} s has "
                                 f"{ticks:.3g} ticks; its record would need {need} of memory "
                                 f"(more than any machine has)")

    @property
    def steps(self) -> int:
        """Number of control ticks."""
        return int(round(self.duration / self.dt))


def _real(value: object, name: str) -> float:
    """A finite positive float from a Python or numpy real number, else ParameterError."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} must be a number of seconds > 0, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be > 0 s, got {value!r}")
    return value


def _count(value: object, name: str) -> int:
    """An int >= 1 from a Python or numpy integer, else ParameterError."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    if int(value) < 1:
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def rk4_step(leg: Leg, q: np.ndarray, v: np.ndarray, u: np.ndarray,
             h: float) -> tuple[np.ndarray, np.ndarray]:
    """One classical RK4 step of ``qd = v, vd = ABA(q, v, u)`` with u held; returns (q, v).

    For a robot stack's own loop (``examples/robot_stack_loop.py``); the simulator steps a
    :class:`~uwrctl_pin.plants.base.Plant`.
    """
    plant = PinocchioPlant(leg)
    plant.reset(0.0, q, v)
    plant.step(0.0, np.asarray(u, dtype=float), h)
    return plant.q.copy(), plant.v.copy()


def _actuator_metrics(result: SimulationResult, effort: np.ndarray,
                      hardware: LoopHardware | None, keep: slice) -> dict[str, Any]:
    """What the drives see: each joint's max |tau| over its limit.

    With hardware also the delivered torque's worst 1 s window, largest rate and limit
    ratios, and its log (``result.extras["tau_delivered"]``).
    """
    effort = _known_limits(effort)
    out: dict[str, Any] = {"tau_limit_ratio": limit_ratio(result.tau, effort)}
    if hardware is None:
        return out
    delivered = np.nan_to_num(hardware.log[keep], nan=0.0)  # ticks never run: no torque
    result.extras["tau_delivered"] = delivered.copy()
    out.update(delivered_chattering_worst_1s=worst_window_chattering(delivered, result.dt),
               delivered_max_torque_rate=torque_rate(delivered, result.dt)["max"],
               delivered_limit_ratio=limit_ratio(delivered, effort))
    return out


def _known_limits(effort: np.ndarray) -> np.ndarray:
    """The effort limits with a non-positive one (a URDF's effort="0") read as none (inf)."""
    effort = np.asarray(effort, dtype=float)
    return np.where(effort > 0.0, effort, np.inf)


def _read_only(view: np.ndarray) -> np.ndarray:
    view = view.view()
    view.flags.writeable = False
    return view


def simulate(
    controller: Controller,
    reference: Reference,
    q0: ArrayLike,
    v0: ArrayLike | None = None,
    *,
    settings: SimulationSettings | None = None,
    faults: list[ActuatorFault] | tuple[ActuatorFault, ...] = (),
    disturbance: Disturbance | None = None,
    plant: Plant | Leg | None = None,
    t0: float = 0.0,
    window: SteadyStateWindow | None = None,
    progress: Callable[[float], None] | None = None,
    info: dict | None = None,
    monitor: Callable[[int, np.ndarray, np.ndarray], None] | None = None,
    engine: Engine | str = Engine.AUTO,
    sensors: SensorModel | None = None,
    estimator: Estimator | None = None,
    actuators: ActuatorModel | None = None,
) -> SimulationResult:
    """Run the closed loop and return the sampled result with its metrics.

    Args:
        controller: Any controller; it is reset at t0 from (q0, v0) and the reference.
        reference: q_d(t) and its derivatives.
        q0, v0: Initial joint positions [rad] and velocities [rad/s] (v0 default 0).
        settings: Duration, dt, sub-steps, saturation.
        faults: Actuator faults (2).
        disturbance: omega; default none.
        plant: What is integrated: a :class:`~uwrctl_pin.plants.base.Plant` (Pinocchio RK4
            with water or contact effects, MuJoCo, ...), or a Leg (RK4 on it with
            ``settings.substeps``; give another Leg to study model mismatch); default RK4
            on a copy of the controller's leg.
        t0: Start time [s].
        window: Steady-state window of the metrics; default [2 s, end).
        progress: Called with the completed fraction, about 100 times per run.
        info: Extra description stored in ``result.info``.
        monitor: Called at the cadence of ``progress`` as ``monitor(ticks, e, tau)`` with the
            number of ticks logged so far and read-only views of the logged tracking error
            [rad] and commanded torque [N m], each of shape (ticks, p), to watch a run while
            it goes (a tuner stops hopeless trials by raising from it; the exception
            propagates out of ``simulate``).
        engine: Which engine runs the ticks (:class:`~uwrctl_pin.sim.engine.Engine` or its
            name): "auto" (default) the compiled one when every part has a compiled form,
            else the Python loop; "compiled" (an ``EngineUnavailableError`` naming the
            part that has none); "python". Recorded in ``result.info["engine"]``.
        sensors: What the controller measures (:class:`~uwrctl_pin.control.sensors.
            SensorModel`: encoder, velocity noise or finite differences, delay, seed);
            default the plant's exact state, no delay.
        estimator: What turns the measurement into the controller's state
            (:mod:`uwrctl_pin.control.estimators`); default the measurement itself.
        actuators: The drives between the command and the joint
            (:class:`~uwrctl_pin.sim.actuators.ActuatorModel`: lag, rate limit, the URDF
            effort saturation); default the command delivered as is. Any of the three
            makes the run's log keep the controller's command as ``tau`` and the torque
            that reaches the joint as ``tau_applied``; ``result.info["hardware"]`` holds
            them. Both engines run them.

    Returns:
        The result. When a PPTSMC loses the envelope (a fault beyond what it can absorb),
        the run ends there, a ``bound_violation`` and a ``tracking_lost`` event say so, and
        ``result.metrics["completed"]`` is False.

    A run that diverges (a non-finite torque or plant state) also ends with a
    ``tracking_lost`` event instead of an exception.
    """
    engine = as_engine(engine)
    if settings is None:
        settings = SimulationSettings()
    if not isinstance(settings, SimulationSettings):
        raise ParameterError(f"settings must be a SimulationSettings, got "
                             f"{type(settings).__name__} {settings!r:.60}")
    if not isinstance(controller, Controller):
        raise ParameterError(f"controller must be a Controller, got {type(controller).__name__}")
    plant = as_plant(plant, controller.leg, settings.substeps)
    if plant.p != controller.p:
        raise ParameterError(f"plant has p = {plant.p} joints, controller p = {controller.p}")
    p = plant.p
    leg = controller.leg
    q0 = leg.check_vector(q0, "q0").copy()
    v0 = leg.check_vector(np.zeros(p) if v0 is None else v0, "v0").copy()
    if not isinstance(reference, Reference):
        raise ParameterError(f"reference must be a Reference (e.g. SinusoidReference), got "
                             f"{type(reference).__name__}")
    if reference.p != p:
        raise ParameterError(f"reference has p = {reference.p} joints, leg has {p}")
    fault_model = FaultModel(faults, plant.joint_names)
    disturbance = disturbance or NoDisturbance()
    dt, steps = settings.dt, settings.steps
    # Refuse before allocating: the logs below hold every tick.
    limits.check_run_size(steps, p, getattr(plant, "substeps", settings.substeps))
    effort = plant.effort_limit

    t_log = t0 + dt * np.arange(steps)
    logs = np.empty((8, steps, p))
    events: list[Event] = []
    for fault in fault_model.faults:
        if fault.onset < t0 + settings.duration:
            events.append(Event(fault.onset, "fault_onset", None,
                                f"rho = {fault.effectiveness}, bias = {fault.bias}"))
        if fault.recovery is not None and fault.recovery < t0 + settings.duration:
            events.append(Event(fault.recovery, "fault_recovery"))
    # Faults are schedules in time only: tabulate rho(t_k) and tau_b(t_k) once.
    rho_table, bias_table = fault_model.tabulate(t_log)
    # omega = c tau is compiled into the actuation; any other disturbance (a user's
    # subclass included) is called every tick.
    form = disturbance.kernel_form()
    compiled_disturbance = form is not None
    gain = float(form["gain"]) if form is not None else 0.0

    q_d, v_d, a_d = np.zeros(p), np.zeros(p), np.zeros(p)
    reference.evaluate_into(t0, q_d, v_d, a_d)
    plant.reset(t0, q0, v0)
    hardware = None
    if sensors is not None or estimator is not None or actuators is not None:
        hardware = LoopHardware(sensors, estimator, actuators, p=p, dt=dt, steps=steps,
                                effort=_known_limits(effort))
        q_seen, v_seen = hardware.reset(q0, v0)  # tick 0's measurement and estimate
        controller.reset(t0, q_seen.copy(), v_seen.copy(), q_d, v_d)
    else:
        controller.reset(t0, q0, v0, q_d, v_d)
    performance = controller.performance
    # The envelope is a function of time only: a built-in one in compiled form is logged
    # for the whole run at once; any other is evaluated every tick.
    bound_form = performance.kernel_form(p)
    bound_logged = bound_form is not None
    if bound_form is not None:
        k.exponential_table(t_log, bound_form["b1"], bound_form["b2"], bound_form["b3"],
                            logs[LogRow.BOUND])
    bound, bound_rate = np.zeros(p), np.zeros(p)
    tau_actual, u = np.zeros(p), np.zeros(p)
    extras: dict[str, np.ndarray] = {}
    initial_signals = plant.signals()  # before any step: what a run that never stepped holds
    logs_signals = bool(initial_signals)
    saturated_ticks = 0
    saturate = bool(settings.saturate)
    violated = np.zeros(p, dtype=bool)
    completed = steps
    report_every = max(1, steps // 100)
    # Row 0 holds the initial state until the first tick logs over it: a run whose first
    # update already fails still has one sample (no torque applied) and its metrics.
    performance.evaluate_into(t0, bound, bound_rate)
    for row, value in enumerate((q0, v0, q_d, v_d, q0 - q_d, bound, tau_actual, tau_actual)):
        logs[row, 0] = value
    # One flag per tick whether or not anyone watches: the loop costs the same without them.
    watched = progress is not None or monitor is not None
    # The compiled engine when every part has a compiled form (see sim/engine.py).
    compiled = choose_engine(engine, controller, reference, disturbance, plant, hardware)
    error_log, torque_log = logs[LogRow.E], logs[LogRow.TAU]
    started = time.perf_counter()
    plant_diverged = False
    if compiled is not None:
        held = np.stack([q_d, v_d, a_d, np.zeros(p), tau_actual, u, bound])
        outcome = run_compiled(compiled, plant, t_log=t_log, dt=dt, logs=logs, signals=held,
                               joint_names=plant.joint_names, effort=effort, saturate=saturate,
                               rho_table=rho_table, bias_table=bias_table, violated=violated,
                               progress=progress, monitor=monitor, read_only=_read_only)
        completed, saturated_ticks = outcome.completed, outcome.saturated_ticks
        events += outcome.events
        extras = outcome.extras
        plant_diverged = outcome.plant_diverged
    else:
        for n in range(steps):
            t = t_log[n]
            if n:
                reference.evaluate_into(t, q_d, v_d, a_d)
            q, v = plant.q, plant.v
            q_seen, v_seen = q, v
            if hardware is not None:
                q_seen, v_seen = hardware.sense(n, q, v) if n else hardware.sensed
            try:
                tau_c = controller.update(t, q_seen, v_seen, q_d, v_d, a_d, dt)
            except BoundViolationError as exc:
                events.append(Event(exc.time, "bound_violation", exc.joint, str(exc)))
                events.append(Event(exc.time, "tracking_lost", exc.joint,
                                    f"{controller.name} cannot keep joint '{exc.joint}' inside its "
                                    f"envelope; run ended at t = {exc.time:.4g} s"))
                completed = n
                break
            except SimulationError as exc:
                events.append(Event(t, "tracking_lost", None, str(exc)))
                completed = n
                break
            if not bound_logged:
                performance.evaluate_into(t, bound, bound_rate)
            drives_clipped = False
            tau_delivered = tau_c
            if hardware is not None:
                tau_delivered, drives_clipped = hardware.deliver(n, tau_c)
                if hardware.uses_model:
                    hardware.feed(*leg.mass_and_bias(q_seen, v_seen))
            flags = k.actuate_and_log(n, q, v, q_d, v_d, tau_delivered, effort, saturate,
                                      rho_table, bias_table, gain, tau_actual, u, bound,
                                      bound_logged, logs, violated)
            if hardware is not None:
                logs[LogRow.TAU, n] = tau_c  # the log keeps the controller's command
            if drives_clipped and not flags & k.CLIPPED:
                saturated_ticks += 1
            if flags:
                if flags & k.CLIPPED:
                    saturated_ticks += 1
                if flags & k.LEFT_ENVELOPE:
                    error_n, bound_n = logs[LogRow.E, n], logs[LogRow.BOUND, n]
                    for i in np.flatnonzero(np.abs(error_n) >= bound_n):
                        events.append(Event(t, "bound_violation", plant.joint_names[i],
                                            f"|e| = {abs(error_n[i]):.4g} >= a = {bound_n[i]:.4g}"))
            if not compiled_disturbance:
                u[:] = tau_actual + disturbance(t, q, v, tau_actual)
            finite = plant.step(t, u, dt)
            if logs_signals:
                for name, value in plant.signals().items():
                    if name not in extras:
                        extras[name] = np.full((steps, *np.shape(value)), np.nan)
                    extras[name][n] = value
            if not finite:
                said = plant.divergence_detail()
                events.append(Event(t + dt, "tracking_lost", None,
                                    f"plant state diverged (non-finite) at t = {t + dt:.6g} s "
                                    f"under |torque| up to {np.max(np.abs(u)):.3g}"
                                    + (f" ({said})" if said else "")))
                completed = n + 1
                plant_diverged = True
                break
            if watched and n % report_every == 0:
                if progress is not None:
                    progress(n / steps)
                if monitor is not None:
                    monitor(n + 1, _read_only(error_log[: n + 1]), _read_only(torque_log[: n + 1]))
    if plant_diverged and completed == 1:
        # docs/errors.md: a run that failed on its first tick holds one sample, the initial
        # state with zero torque (the torque that diverged it is in the event), and the
        # plant's signals from before the step, not its NaN ones (both engines alike).
        logs[LogRow.TAU, 0] = logs[LogRow.TAU_APPLIED, 0] = 0.0
        for name, value in initial_signals.items():
            if name in extras:
                extras[name][0] = value
    if progress is not None:
        progress(1.0)
    wall = time.perf_counter() - started

    if saturated_ticks:
        events.append(Event(t0, "saturation", None,
                            f"torque clipped at the effort limits on {saturated_ticks} ticks"))
    events.sort(key=lambda event: event.time)
    keep = slice(0, max(completed, 1))
    # The result's leg is the plant's when its joints are the logged ones (a perturbed
    # plant), else the controller's (a rig's plant has a passive slider the arrays lack).
    plant_leg = getattr(plant, "leg", None)
    shown_leg = plant_leg if isinstance(plant_leg, Leg) \
        and plant_leg.joint_names == plant.joint_names else leg
    signals: dict[str, Any] = {name: logs[row, keep].copy() for row, name in enumerate(
        ("q", "v", "q_d", "v_d", "e", "bound", "tau", "tau_applied"))}
    result = SimulationResult(
        t=t_log[keep],
        **signals,
        joint_names=plant.joint_names, dt=dt, events=events,
        leg=shown_leg,
        extras={name: value[keep].copy() for name, value in extras.items()},
        info={
            "controller": controller.describe(),
            "leg": shown_leg.name,
            "plant": plant.describe(),
            "duration": settings.duration,
            "dt": dt,
            "substeps": getattr(plant, "substeps", settings.substeps),
            "saturate": settings.saturate,
            "faults": [repr(f) for f in fault_model.faults],
            "disturbance": repr(disturbance),
            "reference": repr(reference),
            "engine": str(Engine.PYTHON if compiled is None else Engine.COMPILED),
            **({} if hardware is None else {"hardware": hardware.describe()}),
            **(info or {}),
        },
    )
    moved = window is None and settings.duration < 4.0
    window = window or SteadyStateWindow(start=min(2.0, 0.5 * settings.duration))
    try:
        metrics = metrics_of(result, window)
        if moved:
            metrics["window_note"] = (f"window moved from 2 s to {window.start:g} s (half the "
                                      f"{settings.duration:g} s run)")
    except ParameterError:
        # The run ended before the steady-state window: report what exists.
        metrics = metrics_of(result, SteadyStateWindow(start=float(result.t[0])))
        metrics["window_note"] = "run ended before the steady-state window; window = whole run"
    # The logs stop before the tick whose error left the envelope (the controller raised
    # on it), so the samples alone can miss it: a run that ended on a violation or a lost
    # tracking violated its bound (#22: it was reported as kept).
    ended_lost = any(event.kind in ("bound_violation", "tracking_lost") for event in events)
    metrics["bound_violated"] = bool(metrics["bound_violated"] or ended_lost)
    metrics.update(
        completed=completed == steps,
        steps=completed,
        saturated_ticks=saturated_ticks,
        wall_time=wall,
        time_per_step=wall / max(1, completed),
    )
    metrics.update(_actuator_metrics(result, effort, hardware, keep))
    result.metrics = metrics
    return result

