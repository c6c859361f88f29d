"""Open loop: no feedback, a given joint torque (zero by default).

For checking a plant against another engine (Pinocchio against MuJoCo, this package
against a simulator of one's own): with the same torque history, two plants of the same
leg must give the same motion, whatever a controller would have done. ``OpenLoop`` follows
the :class:`~uwrctl_pin.control.base.Controller` contract (``reset`` / ``update`` /
``describe``), so :func:`~uwrctl_pin.sim.simulator.simulate`, ``run_scenario`` and the
outputs take it unchanged; it reads the state only to log the tracking error, and neither
needs nor enforces the envelope a(t) (it is monitored, as for the baselines).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import as_vector
from .._kernels import param_layout
from ..exceptions import ParameterError, SimulationError, UwrctlError
from .base import Controller, Gains

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["OpenLoop", "OpenLoopGains", "OpenLoopSlots"]

#: The packed parameters: the shared head and tail of every controller's layout (none is
#: read by a kernel: the torque needs none).
OpenLoopSlots = param_layout("OpenLoopSlots", (
    "dt", "t", "own_bound", "mode", "width", "freeze", "ticks", "estimate"))

Torque = ArrayLike | Callable[[float], ArrayLike] | None


@dataclasses.dataclass(frozen=True)
class OpenLoopGains(Gains):
    """No gains: the torque is given."""


class OpenLoop(Controller):
    """The torque ``tau(t)`` as given, whatever the state (the module docstring).

    Args:
        leg: The leg (its joints set the torque's length p).
        torque: None (zero torque: the leg moves under gravity and its plant's effects), a
            constant torque of length p [N m or N], or a function ``torque(t)`` returning
            one (called once per tick).
        **kwargs: See :class:`~uwrctl_pin.control.base.Controller` (``performance`` sets
            the monitored envelope; switching and gains have no meaning here).

    Raises:
        ParameterError: A torque that is not p finite numbers, nor a callable.
    """

    name: ClassVar[str] = "open-loop"
    Gains: ClassVar[type[OpenLoopGains]] = OpenLoopGains
    PARAMS: ClassVar[Any] = OpenLoopSlots

    def __init__(self, leg: Leg, torque: Torque = None, **kwargs: Any) -> None:
        self._torque_given = torque
        super().__init__(leg, **kwargs)

    # ------------------------------------------------------------------ contract
    def update(self, t: float, q: np.ndarray, v: np.ndarray, q_d: np.ndarray, v_d: np.ndarray,
               a_d: np.ndarray, dt: float, out: np.ndarray | None = None) -> np.ndarray:
        """The given torque at t (the state is only logged: e = q - q_d, de = v - v_d).

        Raises:
            InputError, NonFiniteError, ShapeError: Bad time or state (as every controller).
            ParameterError: dt not a positive finite step; a bad ``out``.
            SimulationError: ``torque(t)`` failed or gave anything but p finite numbers.
        """
        t, dt = self._check_time(t, "t"), self._check_step(dt)
        q, v = self._checked(q, "q"), self._checked(v, "v")
        q_d, v_d = self._checked(q_d, "q_d"), self._checked(v_d, "v_d")
        if out is not None and not (type(out) is np.ndarray and out.shape == self._shape
                                    and out.dtype == np.float64):
            self._raise_bad_out(out)
        tau = self._constant if self._function is None else self._call(t)
        self._tau[:] = tau
        self._tau_n[:] = tau
        self._tau_d[:] = 0.0
        self._e[:] = q - q_d
        self._de[:] = v - v_d
        self._s[:] = self._de + self._e
        self._params[OpenLoopSlots.dt] = dt
        self._params[OpenLoopSlots.t] = t
        self._params[OpenLoopSlots.ticks] += 1.0
        if out is None:
            return self._tau.copy()
        try:
            out[:] = self._tau
        except ValueError:  # read-only
            self._raise_bad_out(out)
        return out

    def describe(self) -> dict[str, Any]:
        """Name, the torque (a list, or the function's name) and the monitored envelope."""
        torque: Any = (self._constant.tolist() if self._function is None
                       else getattr(self._function, "__name__", repr(self._function)))
        return {"controller": self.name, "gains": {}, "torque": torque,
                "performance": repr(self.performance)}

    # ------------------------------------------------------------------ helpers
    def _call(self, t: float) -> np.ndarray:
        function = self._function
        assert function is not None  # update calls it only then
        try:
            tau = as_vector(function(t), "torque(t)", self.p)
        except UwrctlError as exc:
            raise SimulationError(f"open-loop torque(t) at t = {t:.6g} s: {exc}") from None
        except Exception as exc:  # a user's function: name it
            raise SimulationError(f"open-loop torque(t) failed at t = {t:.6g} s: "
                                  f"{type(exc).__name__}: {exc}") from exc
        if not np.all(np.isfinite(tau)):
            raise SimulationError(f"open-loop torque(t) at t = {t:.6g} s is not finite: "
                                  f"{tau.tolist()}")
        return tau

    def _reset_states(self) -> None:
        self._params[OpenLoopSlots.estimate] = 0.0

    def _state_items(self) -> dict[str, Any]:
        return {}

    def _kernel_arguments(self) -> tuple:
        given = self._torque_given
        self._function: Callable[[float], ArrayLike] | None = None
        self._constant = np.zeros(self.p)
        if callable(given):
            self._function = given
        elif given is not None:
            try:
                tau = as_vector(given, "torque", self.p)
            except UwrctlError as exc:
                raise ParameterError(f"open-loop torque: {exc}") from None
            if not all(math.isfinite(x) for x in tau):
                raise ParameterError(f"open-loop torque must be {self.p} finite numbers "
                                     f"[N m or N], got {tau.tolist()}")
            self._constant = tau.copy()
        return ()
