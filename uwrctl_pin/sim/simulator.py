"""The closed loop: a sampled controller, faulty actuators, a disturbance and an RK4 plant.

Each control tick k at ``t_k = t0 + k dt``:

1. the reference gives (q_d, v_d, a_d) at t_k and the controller's ``update`` runs exactly
   once on the measured (q, v), returning tau_c (never at integrator sub-steps);
2. the optional saturation clips tau_c to the leg's effort limits, the faults (2) give the
   actual torque ``tau = rho(t_k) tau_c + tau_b(t_k)`` and the disturbance omega is added;
3. that input is held (zero-order hold) while RK4 integrates (1),
   ``qdd = ABA(q, qd, tau + omega)``, over [t_k, t_k + dt] in ``substeps`` steps.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .. import _kernels as k
from ..control.base import Controller
from ..exceptions import BoundViolationError, ParameterError, SimulationError
from .disturbances import Disturbance, NoDisturbance, ProportionalDisturbance
from .faults import ActuatorFault, FaultModel
from .metrics import SteadyStateWindow, metrics_of
from .references import Reference, SinusoidReference
from .result import Event, SimulationResult

__all__ = ["SimulationSettings", "simulate", "rk4_step"]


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
        if not (isinstance(self.duration, int | float) and math.isfinite(self.duration)
                and self.duration > 0):
            raise ParameterError(f"duration must be > 0 s, got {self.duration!r}")
        if not (isinstance(self.dt, int | float) and math.isfinite(self.dt) and self.dt > 0):
            raise ParameterError(f"dt must be > 0 s, got {self.dt!r}")
        if self.dt > self.duration:
            raise ParameterError(f"dt = {self.dt} s is longer than the duration {self.duration} s")
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ParameterError(f"substeps must be an integer >= 1, got {self.substeps!r}")

    @property
    def steps(self) -> int:
        """Number of control ticks."""
        return int(round(self.duration / self.dt))


class RK4:
    """Classical RK4 for ``qd = v, vd = ABA(q, v, u)`` with u held, on preallocated buffers.

    Args:
        plant: The leg integrated.
    """

    def __init__(self, plant):
        self.plant = plant
        self._stages = np.zeros((8, plant.p))
        self._q_stage = np.zeros(plant.p)
        self._convention = plant._aba_convention
        if plant._identity_config:
            # Straight to Pinocchio: q is the configuration (no continuous joints).
            self._aba = functools.partial(pin.aba, plant.model, plant.data)
        else:
            self._aba = lambda q, v, u, convention: plant._aba(q, v, u)

    def step(self, q: np.ndarray, v: np.ndarray, u: np.ndarray, h: float,
             first: np.ndarray | None = None) -> bool:
        """Advance (q, v) in place by h; return False if the result is non-finite.

        ``first``, when given, is the acceleration at (q, v) under u (the first stage).
        """
        aba, st, qs, convention = self._aba, self._stages, self._q_stage, self._convention
        st[0] = v
        if first is None:
            st[4] = aba(q, v, u, convention)
        else:
            st[4] = first
        k.rk4_stage(q, v, st[0], st[4], 0.5 * h, qs, st[1])
        st[5] = aba(qs, st[1], u, convention)
        k.rk4_stage(q, v, st[1], st[5], 0.5 * h, qs, st[2])
        st[6] = aba(qs, st[2], u, convention)
        k.rk4_stage(q, v, st[2], st[6], h, qs, st[3])
        st[7] = aba(qs, st[3], u, convention)
        return k.rk4_combine(q, v, st, h)


def rk4_step(plant, q: np.ndarray, v: np.ndarray, u: np.ndarray, h: float):
    """One classical RK4 step of ``qd = v, vd = ABA(q, v, u)`` with u held; returns (q, v)."""
    q, v = np.array(q, dtype=float), np.array(v, dtype=float)
    RK4(plant).step(q, v, np.asarray(u, dtype=float), h)
    return q, v


def simulate(
    controller: Controller,
    reference: Reference,
    q0,
    v0=None,
    *,
    settings: SimulationSettings | None = None,
    faults: list[ActuatorFault] | tuple[ActuatorFault, ...] = (),
    disturbance: Disturbance | None = None,
    plant=None,
    t0: float = 0.0,
    window: SteadyStateWindow | None = None,
    progress: Callable[[float], None] | None = None,
    info: dict | None = None,
) -> SimulationResult:
    """Run the closed loop and return the sampled result with its metrics.

    Args:
        controller: Any controller; it is reset at t0 from (q0, v0) and the reference.
        reference: q_d(t) and its derivatives.
        q0, v0: Initial joint positions [rad] and velocities [rad/s] (v0 default 0).
        settings: Duration, dt, sub-steps, saturation.
        faults: Actuator faults (2).
        disturbance: omega; default none.
        plant: The leg integrated as the plant; default a copy of the controller's leg
            (give another Leg to study model mismatch).
        t0: Start time [s].
        window: Steady-state window of the metrics; default [2 s, end).
        progress: Called with the completed fraction, about 100 times per run.
        info: Extra description stored in ``result.info``.

    Returns:
        The result. When a PPTSMC loses the envelope (a fault beyond what it can absorb),
        the run ends there, a ``bound_violation`` and a ``tracking_lost`` event say so, and
        ``result.metrics["completed"]`` is False.

    A run that diverges (a non-finite torque or plant state) also ends with a
    ``tracking_lost`` event instead of an exception.
    """
    settings = settings or SimulationSettings()
    plant = plant if plant is not None else controller.leg.copy()
    if plant.p != controller.p:
        raise ParameterError(f"plant has p = {plant.p} joints, controller p = {controller.p}")
    p = plant.p
    q = plant._vector(q0, "q0").copy()
    v = plant._vector(np.zeros(p) if v0 is None else v0, "v0").copy()
    if reference.p != p:
        raise ParameterError(f"reference has p = {reference.p} joints, leg has {p}")
    fault_model = FaultModel(faults, plant.joint_names)
    disturbance = disturbance or NoDisturbance()
    dt, steps, substeps = settings.dt, settings.steps, settings.substeps
    h = dt / substeps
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
    proportional = isinstance(disturbance, ProportionalDisturbance | NoDisturbance)
    gain = disturbance.gain if isinstance(disturbance, ProportionalDisturbance) else 0.0

    q_d, v_d, a_d = (np.array(x, dtype=float) for x in reference.evaluate(t0))
    controller.reset(t0, q, v, q_d, v_d)
    fast_reference = isinstance(reference, SinusoidReference)
    # The controller evaluates a(t) and e each tick; the log reads its buffers.
    error, bound = controller._e, controller._a
    monitor_bound = not controller.enforces_bound
    tau_actual, u = np.zeros(p), np.zeros(p)
    integrator = RK4(plant)
    # When the plant is the controller's own model, the first RK4 stage at (q, v) is
    # M^-1 (u - C v - g) with the M and C v + g the controller just computed: Pinocchio's
    # sparse Cholesky of that M instead of a fourth ABA pass.
    shared_terms = plant.model is controller.leg.model
    terms_model, terms = controller.leg.model, controller.leg.data
    rhs = np.zeros(p)
    saturated_ticks = 0
    violated = np.zeros(p, dtype=bool)
    completed = steps
    report_every = max(1, steps // 100)
    started = time.perf_counter()
    for n in range(steps):
        t = t_log[n]
        if n:
            if fast_reference:
                reference.evaluate_into(t, q_d, v_d, a_d)
            else:
                q_d, v_d, a_d = reference.evaluate(t)
        try:
            tau_c = controller.update(t, q, v, q_d, v_d, a_d, dt)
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
        if k.actuate(tau_c, effort, settings.saturate, rho_table[n], bias_table[n], gain,
                     tau_actual, u):
            saturated_ticks += 1
        if not proportional:
            u[:] = tau_actual + disturbance(t, q, v, tau_actual)
        if monitor_bound:
            # The baselines compute e but never a(t): the envelope is only monitored.
            controller.performance.evaluate_into(t, bound, controller._da)
        if k.log_tick(n, q, v, q_d, v_d, error, bound, tau_c, tau_actual, logs, violated):
            for i in np.flatnonzero(np.abs(error) >= bound):
                events.append(Event(t, "bound_violation", plant.joint_names[i],
                                    f"|e| = {abs(error[i]):.4g} >= a = {bound[i]:.4g}"))
        finite = True
        first_stage = None
        if shared_terms:
            pin.cholesky.decompose(terms_model, terms)
            np.subtract(u, terms.nle, out=rhs)
            first_stage = pin.cholesky.solve(terms_model, terms, rhs)
        for _ in range(substeps):
            finite = integrator.step(q, v, u, h, first_stage) and finite
            first_stage = None
        if not finite:
            events.append(Event(t + dt, "tracking_lost", None,
                                f"plant state diverged (non-finite) at t = {t + dt:.6g} s "
                                f"under |torque| up to {np.max(np.abs(u)):.3g}"))
            completed = n + 1
            break
        if progress is not None and n % report_every == 0:
            progress(n / steps)
    if progress is not None:
        progress(1.0)
    wall = time.perf_counter() - started

    if settings.saturate and saturated_ticks:
        events.append(Event(t0, "saturation", None,
                            f"torque clipped at the effort limits on {saturated_ticks} ticks"))
    events.sort(key=lambda event: event.time)
    keep = slice(0, completed)
    result = SimulationResult(
        t=t_log[keep],
        **{name: logs[row, keep].copy() for row, name in enumerate(
            ("q", "v", "q_d", "v_d", "e", "bound", "tau", "tau_applied"))},
        joint_names=plant.joint_names, dt=dt, events=events, leg=plant,
        info={
            "controller": controller.describe(),
            "leg": plant.name,
            "duration": settings.duration,
            "dt": dt,
            "substeps": substeps,
            "saturate": settings.saturate,
            "faults": [repr(f) for f in fault_model.faults],
            "disturbance": repr(disturbance),
            "reference": repr(reference),
            **(info or {}),
        },
    )
    window = window or SteadyStateWindow(start=min(2.0, 0.5 * settings.duration))
    try:
        metrics = metrics_of(result, window)
    except ParameterError:
        # The run ended before the steady-state window: report what exists.
        metrics = metrics_of(result, SteadyStateWindow(start=float(result.t[0])))
        metrics["window_note"] = "run ended before the steady-state window; window = whole run"
    metrics.update(
        completed=completed == steps,
        steps=completed,
        saturated_ticks=saturated_ticks,
        wall_time=wall,
        time_per_step=wall / max(1, completed),
    )
    result.metrics = metrics
    return result

