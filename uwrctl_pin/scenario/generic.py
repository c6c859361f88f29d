"""The default run for any leg: what ``uwrctl run --urdf`` runs when given no scenario.

:func:`generic_fields` derives a scenario's fields from the leg;
:meth:`~uwrctl_pin.scenario.spec.Scenario.for_leg` (and ``generic_scenario``) make the
scenario of them.

Built from the leg itself (documented in ``docs/legs.md``):

* posture: the middle of each joint's range (0 where a limit is missing), clipped to 0
  when the range straddles it and |middle| is small;
* reference: ``posture + A_i sin(w t + phase_i)``, A_i = ``amplitude_fraction`` of the
  joint's half-range (0.3 rad where unbounded), capped at ``max_amplitude``;
* initial state: the reference at t = 0 plus ``offset_fraction`` of A_i, alternating sign;
* performance (46): a(0) = ``bound_margin`` x the largest initial error (at least 0.2 rad),
  b2 = 1 /s, b3 = 0.01 rad;
* a mid-run fault on every joint: effectiveness 0.6 and, on each joint, a bias of
  ``bias_fraction`` of that joint's gravity torque at the posture (a joint's own scale:
  a bias sized by the largest torque of the leg would ask a wrist joint to fight its hip);
* the paper's 5 % disturbance.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control.performance import ExponentialPerformance
from ..exceptions import ParameterError
from ..legs.leg import Leg
from ..sim.disturbances import ProportionalDisturbance
from ..sim.faults import ActuatorFault
from ..sim.metrics import SteadyStateWindow
from ..sim.references import SinusoidReference
from ..sim.simulator import SimulationSettings

__all__ = ["generic_fields", "posture_of"]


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
    effectiveness: float = 0.6,
    bias_fraction: float = 0.2,
    disturbance_fraction: float = 0.05,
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
        effectiveness: rho of the fault, in [0, 1].
        bias_fraction: Each joint's fault bias as a fraction of its gravity torque at the
            posture.
        disturbance_fraction: The paper's proportional disturbance, fraction c.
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
    reference = SinusoidReference(amplitude, np.full(p, frequency), phase, posture, p=p)
    q_d0, _, _ = reference.evaluate(0.0)
    signs = np.where(np.arange(p) % 2 == 0, 1.0, -1.0)
    q0 = q_d0 + offset_fraction * amplitude * signs
    q0 = np.clip(q0, leg.lower, leg.upper)
    initial_error = float(np.max(np.abs(q0 - q_d0)))
    a0 = max(bound_margin * initial_error, 0.2)
    performance = ExponentialPerformance(b1=a0 - 0.01, b2=1.0, b3=0.01)
    bias = tuple(bias_fraction * np.abs(leg.gravity_torque(posture)))
    fault = ActuatorFault(
        onset=0.5 * duration if fault_time is None else fault_time,
        effectiveness=effectiveness,
        bias=bias,
    )
    start = min(2.0, 0.25 * duration)
    return dict(
        name=name or f"generic-{leg.name}",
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
        description=f"generic scenario for {leg.name} (p = {p})",
        source="<generic>",
    )
