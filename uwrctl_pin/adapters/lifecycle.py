"""The lifecycle of a hosted controller, in the manner of ros2_control.

A robot stack (a ROS 2 ``controller_manager``, a MuJoCo loop, a real-time thread) hosts a
controller through four calls and named interfaces, never through the controller's
internals:

``unconfigured --configure(leg, params)--> inactive --activate(t0, state)--> active``
``active --update(time, period, state) -> commands--> active``
(or ``update_into(time, period, q, v, out)`` on arrays, for a real-time host)
``active --deactivate()--> inactive`` (activate again to restart)

State interfaces are ``"<joint>/position"`` and ``"<joint>/velocity"``; command interfaces
``"<joint>/effort"`` (the names ros2_control gives ``hardware_interface`` handles). Any other
name, a missing interface, a period <= 0 or a call out of order is a named error
(:class:`~uwrctl_pin.exceptions.InterfaceError`,
:class:`~uwrctl_pin.exceptions.ParameterError`,
:class:`~uwrctl_pin.exceptions.LifecycleError`).
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InputError, InterfaceError, LifecycleError, ParameterError

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["LifecycleController", "STATES", "POSITION", "VELOCITY", "EFFORT"]

#: Lifecycle states, in the order a controller normally passes them.
STATES = ("unconfigured", "inactive", "active")
#: Interface suffixes.
POSITION, VELOCITY, EFFORT = "position", "velocity", "effort"
_ARRAY = np.ndarray
_F64 = np.dtype(np.float64)


def _real(state: Mapping[str, Any], name: str) -> float:
    """A state interface's value as a float; a string, complex or other non-real is named."""
    value = state[name]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"state interface {name} must be a real number, got {value!r}")
    return float(value)


class LifecycleController(ABC):
    """Base of the controllers a foreign loop hosts: lifecycle checks and interface names.

    Subclasses implement :meth:`on_configure`, :meth:`on_activate`, :meth:`on_update` and
    (optionally) :meth:`on_deactivate`; the public methods check the order and the names.

    Attributes:
        lifecycle_state: "unconfigured", "inactive" or "active".
        joint_names: The joints, in the order of the arrays handed to the ``on_*`` hooks.
    """

    def __init__(self):
        self.lifecycle_state = "unconfigured"
        self.joint_names: tuple[str, ...] = ()
        self._q = np.zeros(0)
        self._v = np.zeros(0)

    # ------------------------------------------------------------------ interfaces
    @property
    def state_interfaces(self) -> list[str]:
        """The state interface names read each update: each joint's position and velocity."""
        return [f"{j}/{kind}" for j in self.joint_names for kind in (POSITION, VELOCITY)]

    @property
    def command_interfaces(self) -> list[str]:
        """The command interface names written each update: each joint's effort."""
        return [f"{j}/{EFFORT}" for j in self.joint_names]

    def read_state(self, state: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in joint order from a mapping of state interface name -> value.

        Raises:
            InterfaceError: A name is not a state interface, or one is missing.
        """
        if not isinstance(state, Mapping):
            raise InterfaceError(f"state must be a mapping of interface name -> value, got "
                                 f"{type(state).__name__}; interfaces: "
                                 f"{', '.join(self.state_interfaces)}")
        valid = self.state_interfaces
        if len(state) != len(valid) or any(name not in self._valid_state for name in state):
            unknown = [name for name in state if name not in self._valid_state]
            if unknown:
                raise InterfaceError(
                    f"unknown state interface(s) {', '.join(map(repr, unknown))}; valid: "
                    f"{', '.join(valid)}")
            missing = [name for name in valid if name not in state]
            raise InterfaceError(f"missing state interface(s) {', '.join(missing)}; valid: "
                                 f"{', '.join(valid)}")
        q, v = self._q, self._v
        for i, joint in enumerate(self.joint_names):
            q[i] = _real(state, f"{joint}/{POSITION}")
            v[i] = _real(state, f"{joint}/{VELOCITY}")
        return q, v

    def state_from_arrays(self, names: Sequence[str], position: Sequence[float],
                          velocity: Sequence[float]) -> dict[str, float]:
        """State interfaces from parallel arrays (a ROS ``sensor_msgs/JointState``).

        Extra joints in ``names`` are ignored (a JointState often carries the whole robot).

        Raises:
            InterfaceError: A joint of this controller is absent, or the arrays differ in length.
        """
        names = list(names)
        if not (len(names) == len(position) == len(velocity)):
            raise InterfaceError(f"joint state arrays differ in length: {len(names)} names, "
                                 f"{len(position)} positions, {len(velocity)} velocities")
        index = {name: i for i, name in enumerate(names)}
        missing = [j for j in self.joint_names if j not in index]
        if missing:
            raise InterfaceError(f"joint state has no joint(s) {', '.join(missing)}; the "
                                 f"controller's joints: {', '.join(self.joint_names)}")
        out: dict[str, float] = {}
        for joint in self.joint_names:
            out[f"{joint}/{POSITION}"] = float(position[index[joint]])
            out[f"{joint}/{VELOCITY}"] = float(velocity[index[joint]])
        return out

    # ------------------------------------------------------------------ lifecycle
    def configure(self, leg: Leg, params: Mapping[str, Any] | None = None) -> None:
        """Configure (unconfigured or inactive -> inactive): build the controller for ``leg``."""
        self._require("configure", ("unconfigured", "inactive"))
        joint_names = self.on_configure(leg, dict(params or {}))
        self.joint_names = tuple(joint_names)
        self._valid_state = frozenset(self.state_interfaces)
        self._q = np.zeros(len(self.joint_names))
        self._v = np.zeros(len(self.joint_names))
        self.lifecycle_state = "inactive"

    def activate(self, t0: float, state: Mapping[str, float]) -> None:
        """Activate (inactive -> active): start at time t0 [s] from the measured state."""
        self._require("activate", ("inactive",))
        t0 = self._time(t0, "t0")
        q, v = self.read_state(state)
        self.on_activate(t0, q, v)
        self.lifecycle_state = "active"

    def update(self, time: float, period: float, state: Mapping[str, float]) -> dict[str, float]:
        """One control period (active): effort command interface name -> value [N m or N].

        Args:
            time: Time of this update [s].
            period: Time since the last update [s] (> 0): what the controller integrates over.
            state: Each state interface's value.

        Raises:
            LifecycleError: Not active.
            ParameterError: period <= 0 or not finite, time not finite.
            InterfaceError: Unknown or missing state interfaces.
        """
        if self.lifecycle_state != "active":
            self._require("update", ("active",))
        if not (isinstance(period, numbers.Real) and not isinstance(period, bool)
                and math.isfinite(period) and period > 0):
            raise ParameterError(f"update period must be a finite time > 0 s, got {period!r}")
        time = self._time(time, "time")
        q, v = self.read_state(state)
        effort = self.on_update(time, float(period), q, v)
        return {f"{joint}/{EFFORT}": float(effort[i]) for i, joint in enumerate(self.joint_names)}

    def update_into(self, time: float, period: float, q: np.ndarray, v: np.ndarray,
                    out: np.ndarray) -> np.ndarray:
        """One control period (active) on arrays: the efforts into ``out``, in joint order.

        The same tick as :meth:`update` (the same ``on_update`` call, the same checks of the
        lifecycle and the period) for a host that keeps the interfaces as preallocated arrays
        (:class:`~uwrctl_pin.adapters.realtime.RealtimeLoop`): ``q``, ``v`` and ``out`` are
        float64 arrays of shape (p,) in :attr:`joint_names` order, no mapping is read and no
        dictionary is built, so a warm tick allocates nothing.

        Returns:
            ``out``.

        Raises:
            LifecycleError: Not active.
            ParameterError: period <= 0 or not finite, time not finite; ``out`` is not a
                writeable float64 array of shape (p,).
        """
        if self.lifecycle_state != "active":
            self._require("update_into", ("active",))
        if not (type(period) is float and 0.0 < period < math.inf):
            if not (isinstance(period, numbers.Real) and not isinstance(period, bool)
                    and math.isfinite(period) and period > 0):
                raise ParameterError(f"update period must be a finite time > 0 s, got "
                                     f"{period!r}")
            period = float(period)
        if not (type(time) is float and -math.inf < time < math.inf):
            time = self._time(time, "time")
        if not (type(out) is _ARRAY and out.shape == self._q.shape and out.dtype is _F64):
            self._raise_bad_out(out)  # before the tick: a refused call advances nothing
        effort = self.on_update(time, period, q, v)
        if effort is not out:
            try:
                out[...] = effort
            except ValueError:  # read-only, or an effort of another shape
                self._raise_bad_out(out, effort)
        return out

    def deactivate(self) -> None:
        """Deactivate (active -> inactive): stop; the host holds or zeroes its efforts."""
        self._require("deactivate", ("active",))
        self.on_deactivate()
        self.lifecycle_state = "inactive"

    # ------------------------------------------------------------------ hooks
    @abstractmethod
    def on_configure(self, leg: Leg, params: dict[str, Any]) -> Sequence[str]:
        """Build what the controller needs; return its joint names in order."""

    @abstractmethod
    def on_activate(self, t0: float, q: np.ndarray, v: np.ndarray) -> None:
        """Reset the controller's states at t0 from the measured (q, v)."""

    @abstractmethod
    def on_update(self, time: float, period: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The effort of each joint for the measured (q, v) at ``time``."""

    def on_deactivate(self) -> None:  # noqa: B027 - optional hook
        """Release what :meth:`on_activate` took."""

    # ------------------------------------------------------------------ checks
    def _require(self, call: str, allowed: tuple[str, ...]) -> None:
        if self.lifecycle_state not in allowed:
            raise LifecycleError(
                f"{call}() called in lifecycle state '{self.lifecycle_state}'; it needs "
                f"{' or '.join(map(repr, allowed))} (order: configure -> activate -> update "
                f"... -> deactivate)")

    def _raise_bad_out(self, out: Any, effort: Any = None) -> None:
        given = (f"a {'read-only ' if not out.flags.writeable else ''}{out.dtype} array of "
                 f"shape {out.shape}" if type(out) is _ARRAY else type(out).__name__)
        also = "" if effort is None else f" (on_update gave shape {np.shape(effort)})"
        raise ParameterError(f"out must be a writeable float64 array of shape "
                             f"{self._q.shape}, one effort per joint of "
                             f"{', '.join(self.joint_names) or '(none)'}, got {given}{also}")

    @staticmethod
    def _time(value: object, name: str) -> float:
        if not (isinstance(value, numbers.Real) and not isinstance(value, bool)
                and math.isfinite(value)):
            raise ParameterError(f"{name} must be a finite time [s], got {value!r}")
        return float(value)
