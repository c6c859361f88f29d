"""The record of one closed-loop run: sampled signals, events and metrics."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from ..exceptions import ParameterError

__all__ = ["Event", "EventKind", "SimulationResult"]


class EventKind(StrEnum):
    """What an :class:`Event` records."""

    FAULT_ONSET = "fault_onset"
    FAULT_RECOVERY = "fault_recovery"
    BOUND_VIOLATION = "bound_violation"
    SATURATION = "saturation"
    TRACKING_LOST = "tracking_lost"


@dataclass(frozen=True)
class Event:
    """Something that happened during a run.

    Attributes:
        time: When [s].
        kind: An :class:`EventKind` (a string is accepted and checked).
        joint: Joint name, or None when it concerns the whole leg.
        detail: Human-readable detail.
    """

    time: float
    kind: EventKind | str
    joint: str | None = None
    detail: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.kind, EventKind):
            if self.kind not in [str(k) for k in EventKind]:
                raise ParameterError(f"event kind must be one of "
                                     f"{', '.join(EventKind)}, got {self.kind!r}")
            object.__setattr__(self, "kind", EventKind(self.kind))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {"time": self.time, "kind": str(self.kind), "joint": self.joint,
                "detail": self.detail}


@dataclass
class SimulationResult:
    """Signals sampled once per control tick, k = 0 .. N-1, at t[k] = t0 + k dt.

    Row k holds the state measured at t[k] and the torque the controller commanded from it
    (held over [t[k], t[k] + dt)). Arrays of joints have shape (N, p), in ``joint_names``
    order; angles in rad, torques in N m.

    Attributes:
        t: Sample times [s], shape (N,).
        q, v: Joint positions [rad] and velocities [rad/s].
        q_d, v_d: Reference positions and velocities.
        e: Tracking error q - q_d (9).
        bound: Performance bound a_i(t) at each sample.
        tau: Commanded torque.
        tau_applied: Torque reaching the joints after faults (2) and saturation.
        joint_names: The leg's joints.
        dt: Control period [s].
        events: What happened, in time order.
        metrics: Indexes of Sect. 4.3 and the others of :mod:`uwrctl_pin.sim.metrics`.
        info: Free-form description: controller, scenario, leg, window definition.
        leg: The plant's :class:`~uwrctl_pin.legs.leg.Leg` (not saved to disk).
        extras: Signals the plant logged per tick (contact forces, water forces, passive
            joints), by name, each of shape (N, ...); saved in ``trajectory.npz`` as
            ``extra/<name>``.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    e: np.ndarray
    bound: np.ndarray
    tau: np.ndarray
    tau_applied: np.ndarray
    joint_names: tuple[str, ...]
    dt: float
    events: list[Event] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    leg: Any = None
    extras: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def p(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    def events_of(self, kind: str) -> list[Event]:
        """Events of one kind."""
        return [event for event in self.events if event.kind == kind]

    @property
    def fault_onsets(self) -> list[float]:
        """Times [s] at which a fault started."""
        return sorted({event.time for event in self.events_of("fault_onset")})

    def arrays(self) -> dict[str, np.ndarray]:
        """The sampled signals by name (what ``trajectory.npz`` stores)."""
        return {
            "t": self.t,
            "q": self.q,
            "v": self.v,
            "q_d": self.q_d,
            "v_d": self.v_d,
            "e": self.e,
            "bound": self.bound,
            "tau": self.tau,
            "tau_applied": self.tau_applied,
            **{f"extra/{name}": value for name, value in self.extras.items()},
        }
