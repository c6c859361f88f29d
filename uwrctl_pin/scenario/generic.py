"""The default run for any leg: what ``uwrctl run --urdf`` runs when given no scenario.

:func:`generic_fields` derives a scenario's fields from the leg;
:meth:`~uwrctl_pin.scenario.spec.Scenario.for_leg` (and ``generic_scenario``) make the
scenario of them.

Built from the leg itself (documented in ``docs/legs.md``):

* posture: the middle of each joint's range (0 where a limit is missing), clipped to 0
  when the range straddles it and |middle| is small;
* reference: ``posture + A_i sin(w t + phase_i)``, A_i = ``amplitude_fraction`` of the
  joint's half-range (0.3 rad where unbounded), capped at ``max_amplitude``, and **shrunk
  until the torque held over one control period dt asks at most
  ``max_sampling_acceleration`` of the leg** (:func:`sampling_acceleration`): the law's
  torque is constant over a tick while M(q) and C(q, qd) move, and on a long light chain
  that mismatch is hundreds of rad/s^2 at 1 ms (the paper leg's: 0.01 rad/s^2);
* initial state: the reference at t = 0 plus ``offset_fraction`` of A_i, alternating sign;
* performance (46): a(0) = ``bound_margin`` x the largest initial error (at least 0.2 rad),
  b2 = 1 /s, b3 = 0.01 rad;
* a mid-run fault on every joint: effectiveness 0.6 and, on each joint, a bias of
  ``bias_fraction`` of that joint's gravity torque at the posture (a joint's own scale:
  a bias sized by the largest torque of the leg would ask a wrist joint to fight its hip),
  **shrunk toward no fault when the leg cannot feel it as a bounded acceleration**
  (:func:`fault_acceleration`, :func:`fault_scale`): the laws act in acceleration units
  (M(q) multiplies every term of (18) and (36)), so what a fault asks of them is
  ``M(q)^-1 ((1 - rho) tau_ff + tau_b)`` along the reference, not the torque. On a leg whose
  M is ill-conditioned (a long chain with light distal links, cond(M) ~ 1e5) 20 % of the
  hip's gravity torque is thousands of rad/s^2 on a wrist, which a switching gain sampled
  every dt cannot cancel inside the envelope's floor b3 (its chatter in e is ~ Lambda dt^2).
  The fault (1 - rho and tau_b together) is scaled by ``min(1, A_max / A)`` with
  ``A_max = max_fault_acceleration`` (20 rad/s^2; the paper leg's fault is 9.6 rad/s^2 and
  is kept whole);
* the paper's 5 % disturbance.

The gains are the paper's (Sect. 4.1, 4.2) on every leg: they are in acceleration units, so
M(q) already carries the leg's inertia into the torque; what differs between legs is the
fault's acceleration, which the rule above bounds. :func:`effort_shortfalls` names the
joints whose effort limit is below the torque the reference needs under the fault.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from ..control.performance import ExponentialPerformance
from ..exceptions import ParameterError
from ..legs.leg import Leg
from ..sim.disturbances import ProportionalDisturbance
from ..sim.faults import ActuatorFault
from ..sim.metrics import SteadyStateWindow
from ..sim.references import Reference, SinusoidReference
from ..sim.simulator import SimulationSettings

__all__ = ["generic_fields", "posture_of", "fault_acceleration", "fault_scale",
           "sampling_acceleration", "effort_shortfalls", "MAX_FAULT_ACCELERATION",
           "MAX_SAMPLING_ACCELERATION"]

#: A_max, the largest fault acceleration the default run asks the laws to cancel [rad/s^2].
#: Measured on random serial chains (docs/legs.md) with the paper's gains, b3 = 0.01 rad and
#: dt = 1 ms: faults from ~190 rad/s^2 lost the envelope within ms; at 50 rad/s^2 3 of 44
#: runs (p = 11, 12, nonsingular) still lost it 1.2-1.5 s after the onset; 20 rad/s^2 (twice
#: the paper leg's 9.6) kept them. Not scaled with dt: 320 rad/s^2 at dt = 0.25 ms
#: (b3 / dt^2 scaling) lost 4 of 4 chains.
MAX_FAULT_ACCELERATION = 20.0
#: The largest sampling acceleration (:func:`sampling_acceleration`) of the default reference
#: [rad/s^2]. Measured (docs/legs.md): chains at 47 and 88 rad/s^2 kept their envelope, at
#: 221 and 261 lost it before any fault; halving dt halved it and they kept it.
MAX_SAMPLING_ACCELERATION = 50.0
_SAMPLES = 64  # reference samples per run for the fault's acceleration and the effort check


def _reference_samples(reference: Reference, duration: float) -> np.ndarray:
    # A sinusoid repeats: one period of it holds every state it visits.
    period = duration
    if isinstance(reference, SinusoidReference) and np.all(reference.frequency > 0):
        period = 2.0 * np.pi / float(np.min(reference.frequency))
    return np.linspace(0.0, min(duration, period), _SAMPLES)


def fault_acceleration(leg: Leg, reference: Reference, duration: float,
                       effectiveness: float, bias: np.ndarray) -> np.ndarray:
    """Per joint, the largest ``|M^-1 ((1 - rho) tau_ff + tau_b)|`` along the reference.

    tau_ff is the torque the reference needs (RNEA of q_d, qd_d, qdd_d); a fault (2) that
    delivers ``rho tau + tau_b`` leaves ``(1 - rho) tau_ff - tau_b`` uncancelled, which the
    leg feels as this acceleration [rad/s^2] until the adaptive terms take it up.
    """
    worst = np.zeros(leg.p)
    for t in _reference_samples(reference, duration):
        q, v, a = reference.evaluate(float(t))
        tau_ff = leg.inverse_dynamics(q, v, a)
        acc = np.linalg.solve(leg.mass_matrix(q), (1.0 - effectiveness) * tau_ff + bias)
        worst = np.maximum(worst, np.abs(acc))
    return worst


def fault_scale(acceleration: np.ndarray, limit: float = MAX_FAULT_ACCELERATION) -> float:
    """``min(1, A_max / max(acceleration))`` (see the module)."""
    worst = float(np.max(acceleration)) if acceleration.size else 0.0
    return 1.0 if worst <= limit else limit / worst


def sampling_acceleration(leg: Leg, reference: Reference, duration: float,
                          dt: float) -> float:
    """The largest acceleration error of the reference's own torque held for one period.

    ``max |FD(q_d(t + dt), qd_d(t + dt), ID(q_d(t), qd_d(t), qdd_d(t))) - qdd_d(t + dt)|``
    over the reference [rad/s^2]: what a zero-order hold of an exact model's torque leaves
    uncancelled by the end of a tick. It grows with dt and with the speed of M(q)^-1 along
    the motion.
    """
    worst = 0.0
    for t in _reference_samples(reference, duration):
        q, v, a = reference.evaluate(float(t))
        tau = leg.inverse_dynamics(q, v, a)
        q1, v1, a1 = reference.evaluate(float(t) + dt)
        worst = max(worst, float(np.max(np.abs(leg.forward_dynamics(q1, v1, tau) - a1))))
    return worst


def effort_shortfalls(leg: Leg, reference: Reference, duration: float,
                      effectiveness: float, bias: np.ndarray,
                      disturbance_fraction: float = 0.0) -> list[str]:
    """The joints whose effort limit is below what the reference needs under the fault.

    Under a fault (2) the command must be ``(tau_ff (1 + c/(1 - c)) - tau_b) / rho`` for the
    actuator to deliver the reference's torque tau_ff through the disturbance c; a joint
    whose limit is below the largest of it along the reference cannot keep any envelope
    there. One sentence per such joint, naming it, the torque and the limit.
    """
    need = np.zeros(leg.p)
    gain = 1.0 + disturbance_fraction / (1.0 - disturbance_fraction)
    for t in _reference_samples(reference, duration):
        q, v, a = reference.evaluate(float(t))
        command = (gain * leg.inverse_dynamics(q, v, a) - bias) / max(effectiveness, 1e-12)
        need = np.maximum(need, np.abs(command))
    return [f"joint '{name}' needs {need[i]:.4g} N m to follow the reference under the "
            f"fault, above its effort limit {leg.effort_limit[i]:.4g} N m"
            for i, name in enumerate(leg.joint_names) if need[i] > leg.effort_limit[i]]


def posture_of(leg: Leg) -> np.ndarray:
    """The middle of each joint's range [rad or m]; 0 for unbounded joints."""
    lower, upper = leg.lower, leg.upper
    bounded = np.isfinite(lower) & np.isfinite(upper)
    middle = 0.5 * (np.where(bounded, lower, 0.0) + np.where(bounded, upper, 0.0))
    return np.where(bounded, middle, 0.0)


def generic_fields(
    leg: Leg,
    *,
    duration: float = 10.0,
    dt: float = 1e-3,
    frequency: float = np.pi / 2,
    amplitude_fraction: float = 0.25,
    max_amplitude: float = 0.5,
    offset_fraction: float = 0.5,
    bound_margin: float = 3.0,
    fault_time: float | None = None,
    effectiveness: float | None = None,
    bias_fraction: float | None = None,
    disturbance_fraction: float = 0.05,
    max_fault_acceleration: float = MAX_FAULT_ACCELERATION,
    max_sampling_acceleration: float = MAX_SAMPLING_ACCELERATION,
    controller: str = "nonsingular",
    name: str | None = None,
) -> dict[str, Any]:
    """A scenario for an arbitrary leg (see the module docstring for each choice).

    Args:
        leg: The leg.
        duration: Run length [s].
        dt: Control period [s].
        frequency: Reference frequency [rad/s].
        amplitude_fraction: Reference amplitude as a fraction of each joint's half-range.
        max_amplitude: Cap on the amplitude [rad or m].
        offset_fraction: Initial offset from the reference, as a fraction of the amplitude.
        bound_margin: a(0) over the largest initial error (> 1, Assumption 5).
        fault_time: Fault onset [s]; default half the duration.
        effectiveness: rho of the fault, in [0, 1]; default 0.6.
        bias_fraction: Each joint's fault bias as a fraction of its gravity torque at the
            posture; default 0.2. A fault given here (either value) is kept whole: only the
            default fault is shrunk by ``max_fault_acceleration``.
        disturbance_fraction: The paper's proportional disturbance, fraction c.
        max_fault_acceleration: A_max [rad/s^2]: the fault is shrunk until its acceleration
            along the reference is at most this (module docstring); ``inf`` keeps it whole.
        max_sampling_acceleration: The reference's amplitude is shrunk until its sampling
            acceleration is at most this [rad/s^2]; ``inf`` keeps it whole.
        controller: Default controller name.
        name: Scenario name; default ``generic-<leg name>``.
    """
    if not bound_margin > 1.0:
        raise ParameterError(f"bound_margin must be > 1 (Assumption 5), got {bound_margin!r}")
    if not 0 < amplitude_fraction <= 1:
        raise ParameterError(f"amplitude_fraction must lie in (0, 1], got {amplitude_fraction!r}")
    p = leg.p
    posture = posture_of(leg)
    half_range = 0.5 * (leg.upper - leg.lower)
    amplitude = np.where(np.isfinite(half_range), amplitude_fraction * half_range, 0.3)
    amplitude = np.minimum(amplitude, max_amplitude)
    phase = np.linspace(0.0, np.pi / 2, p)
    for limit, key in ((max_fault_acceleration, "max_fault_acceleration"),
                       (max_sampling_acceleration, "max_sampling_acceleration")):
        if not limit > 0:
            raise ParameterError(f"{key} must be > 0 [rad/s^2], got {limit!r}")
    notes: list[str] = []
    still = [leg.joint_names[i] for i in np.flatnonzero(amplitude == 0.0)]
    if still:  # e.g. a URDF's lower = upper = 0: a verdict on them is on no motion at all
        notes.append(f"joint(s) {', '.join(repr(n) for n in still)} have no range in the "
                     f"model (lower = upper): the default run holds them still")
    reference = SinusoidReference(amplitude, np.full(p, frequency), phase, posture, p=p)
    asked = sampling_acceleration(leg, reference, duration, dt)
    first, shrink = asked, 1.0
    for _ in range(8):  # about linear in the amplitude: a few rounds settle it
        if asked <= max_sampling_acceleration:
            break
        shrink *= 0.9 * max_sampling_acceleration / asked
        reference = SinusoidReference(shrink * amplitude, np.full(p, frequency), phase,
                                      posture, p=p)
        asked = sampling_acceleration(leg, reference, duration, dt)
    if shrink < 1.0:
        amplitude = shrink * amplitude
        notes.append(f"the reference's amplitude is {shrink:.3g} of the default: whole, its "
                     f"torque held for dt = {dt:g} s would leave {first:.4g} rad/s^2 "
                     f"uncancelled, above {max_sampling_acceleration:.4g} rad/s^2")
    q_d0, _, _ = reference.evaluate(0.0)
    signs = np.where(np.arange(p) % 2 == 0, 1.0, -1.0)
    q0 = q_d0 + offset_fraction * amplitude * signs
    q0 = np.clip(q0, leg.lower, leg.upper)
    initial_error = float(np.max(np.abs(q0 - q_d0)))
    a0 = max(bound_margin * initial_error, 0.2)
    b3 = 0.01
    performance = ExponentialPerformance(b1=a0 - b3, b2=1.0, b3=b3)
    default_fault = effectiveness is None and bias_fraction is None
    effectiveness = 0.6 if effectiveness is None else effectiveness
    bias = (0.2 if bias_fraction is None else bias_fraction) * np.abs(
        leg.gravity_torque(posture))
    acceleration = fault_acceleration(leg, reference, duration, effectiveness, bias)
    scale = fault_scale(acceleration, max_fault_acceleration if default_fault else np.inf)
    if scale < 1.0:
        notes.append(f"the fault is {scale:.3g} of the default: whole, it would ask "
                     f"{float(np.max(acceleration)):.4g} rad/s^2 of joint "
                     f"'{leg.joint_names[int(np.argmax(acceleration))]}', above "
                     f"{max_fault_acceleration:.4g} rad/s^2")
    shrunk = "".join(f"; {note}" for note in notes)
    fault = ActuatorFault(
        onset=0.5 * duration if fault_time is None else fault_time,
        # a fault kept whole is the given numbers, not 1 - (1 - rho) (one rounding apart)
        effectiveness=effectiveness if scale == 1.0 else 1.0 - scale * (1.0 - effectiveness),
        bias=tuple(bias if scale == 1.0 else scale * bias),
    )
    start = min(2.0, 0.25 * duration)
    return dict(
        # a name that can name a folder (scenario.tables.name), whatever the leg is called
        name=name or re.sub(r"[^A-Za-z0-9._-]+", "_", f"generic-{leg.name}")[:100],
        leg=leg,
        q0=q0,
        v0=np.zeros(p),
        reference=reference,
        performance=performance,
        faults=(fault,),
        disturbance=ProportionalDisturbance(disturbance_fraction),
        controller=controller,
        settings=SimulationSettings(duration=duration, dt=dt),
        window=SteadyStateWindow(start=start),
        description=f"generic scenario for {leg.name} (p = {p}){shrunk}",
        source="<generic>",
    )
