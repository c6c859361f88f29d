"""A joint-effort controller for ros2_control-shaped hosts (``examples/ros2_node.py``).

:class:`JointEffortController` hosts one of the paper's controllers (or any
:class:`~uwrctl_pin.control.base.Controller`) behind the lifecycle of
:mod:`uwrctl_pin.adapters.lifecycle`: it reads ``"<joint>/position"`` and
``"<joint>/velocity"``, tracks a :class:`~uwrctl_pin.sim.references.Reference` and writes
``"<joint>/effort"``. Each ``update`` calls the controller exactly once with the period the
host measured, as the simulator does once per tick, so a run through this adapter equals a
:func:`~uwrctl_pin.sim.simulator.simulate` run bit for bit on the same plant (tested).

A :class:`~uwrctl_pin.exceptions.BoundViolationError` from a PPTSMC (the envelope (46) was
lost) propagates out of ``update``: the host decides how to stop safely.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..control import Controller, controller_class, make_controller
from ..control.performance import ExponentialPerformance, PerformanceFunction
from ..exceptions import ParameterError
from ..legs.leg import Leg
from ..sim.references import Reference
from .lifecycle import LifecycleController

__all__ = ["JointEffortController", "PARAMETERS"]

#: Keys accepted by :meth:`JointEffortController.configure`'s ``params``.
PARAMETERS = ("controller", "reference", "gains", "performance", "switching",
              "boundary_width", "feedforward", "stance")


class JointEffortController(LifecycleController):
    """One of the paper's controllers behind named joint interfaces.

    ``configure(leg, params)`` with ``params``:

    * ``reference`` (required): the :class:`Reference` q_d(t) to track;
    * ``controller``: a name (``nonsingular`` default, ``integral``, ``asmc``, ``aftsmc``)
      or a ready :class:`Controller` for ``leg``'s joints;
    * ``gains``: gain overrides by name; ``performance``: a PerformanceFunction or
      ``{"b1", "b2", "b3"}`` of (46); ``switching``, ``boundary_width``;
    * ``feedforward``: ``f(t, out)`` writing a torque known ahead (a walk's stance torques:
      :mod:`uwrctl_pin.adapters.walk`) into ``out`` (shape (p,)), added to the law's each
      tick, as a walk's loop adds the plan's feed-forward;
    * ``stance``: ``f(t) -> bool``, the leg's foot planned on the ground at t: an integral
      law's s_I is held then (``IntegralPPTSMC.hold_integral``, asked before each tick), as a
      walk's loop holds it (:class:`~uwrctl_pin.adapters.walk.StanceSchedule`); ignored by
      the other laws.

    Attributes:
        controller: The hosted controller (after configure).
        reference: The tracked reference.
    """

    def __init__(self) -> None:
        super().__init__()
        self.controller: Controller | None = None
        self.reference: Reference | None = None
        self.feedforward: Any = None
        self.stance: Any = None
        self._q_d = self._v_d = self._a_d = self._tau = self._feed = np.zeros(0)

    def on_configure(self, leg: Leg, params: dict[str, Any]) -> Sequence[str]:
        """Validate ``params`` and build the controller; the leg's joints are the interfaces."""
        if not isinstance(leg, Leg):
            raise ParameterError(f"configure needs a Leg, got {type(leg).__name__}")
        unknown = sorted(set(params) - set(PARAMETERS))
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; valid: "
                                 f"{', '.join(PARAMETERS)}")
        reference = params.get("reference")
        if not isinstance(reference, Reference):
            raise ParameterError(f"params['reference'] must be a Reference (q_d(t) to track), "
                                 f"got {type(reference).__name__}")
        if reference.p != leg.p:
            raise ParameterError(f"reference has p = {reference.p} joints, leg '{leg.name}' "
                                 f"has {leg.p}")
        controller = params.get("controller", "nonsingular")
        if isinstance(controller, Controller):
            if controller.joint_names != leg.joint_names:
                raise ParameterError(f"controller joints {list(controller.joint_names)} differ "
                                     f"from leg joints {list(leg.joint_names)}")
            extra = sorted(set(params) & {"gains", "performance", "switching",
                                          "boundary_width"})
            if extra:
                raise ParameterError(f"parameter(s) {', '.join(extra)} shape a controller "
                                     f"built by name; a ready Controller already has them")
        elif isinstance(controller, str):
            controller_class(controller)
            performance = params.get("performance")
            if isinstance(performance, dict):
                performance = ExponentialPerformance(**performance)
            elif performance is not None and not isinstance(performance, PerformanceFunction):
                raise ParameterError(f"params['performance'] must be a PerformanceFunction or "
                                     f"{{b1, b2, b3}}, got {type(performance).__name__}")
            gains = params.get("gains", {})
            if not isinstance(gains, dict):
                raise ParameterError(f"params['gains'] must be a mapping of gain name -> "
                                     f"value, got {type(gains).__name__}")
            controller = make_controller(
                controller, leg, performance=performance,
                switching=params.get("switching", "sign"),
                boundary_width=params.get("boundary_width", 0.05), **gains)
        else:
            raise ParameterError(f"params['controller'] must be a controller name or a "
                                 f"Controller, got {type(controller).__name__}")
        feedforward = params.get("feedforward")
        if feedforward is not None and not callable(feedforward):
            raise ParameterError(f"params['feedforward'] must be a callable f(t, out), got "
                                 f"{type(feedforward).__name__}")
        stance = params.get("stance")
        if stance is not None and not callable(stance):
            raise ParameterError(f"params['stance'] must be a callable f(t) -> bool, got "
                                 f"{type(stance).__name__}")
        self.controller, self.reference = controller, reference
        self.feedforward = feedforward
        self.stance = stance if callable(getattr(controller, "hold_integral", None)) else None
        self._q_d, self._v_d, self._a_d = np.zeros(leg.p), np.zeros(leg.p), np.zeros(leg.p)
        self._tau = np.zeros(leg.p)
        self._feed = np.zeros(leg.p)
        return leg.joint_names

    def on_activate(self, t0: float, q: np.ndarray, v: np.ndarray) -> None:
        """Reset the controller at t0 from the state and the reference (Assumption 5)."""
        assert self.controller is not None and self.reference is not None  # configured
        self.reference.evaluate_into(t0, self._q_d, self._v_d, self._a_d)
        self.controller.reset(t0, q, v, self._q_d, self._v_d)

    def on_update(self, time: float, period: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """One controller tick at ``time`` over ``period``: the torque [N m or N].

        Written into the adapter's own buffer (``update(..., out=)``): valid until the next
        tick, and no array is made per tick.
        """
        assert self.controller is not None and self.reference is not None  # configured
        self.reference.evaluate_into(time, self._q_d, self._v_d, self._a_d)
        if self.stance is not None:
            self.controller.hold_integral(self.stance(time))  # type: ignore[attr-defined]
        tau = self.controller.update(time, q, v, self._q_d, self._v_d, self._a_d, period,
                                     out=self._tau)
        if self.feedforward is not None:
            self.feedforward(time, self._feed)
            tau += self._feed
        return tau
