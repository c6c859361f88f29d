"""Actuator faults (2): ``tau + Delta tau = rho(t) tau + tau_b(t)``, per joint."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError

__all__ = ["ActuatorFault", "FaultModel", "ONSET_TOLERANCE"]

#: A fault is active at tick time t when t >= onset - ONSET_TOLERANCE [s]: tick times
#: t0 + n dt carry round-off, and a fault at 10 s must start on the tick of 10 s.
ONSET_TOLERANCE = 1e-9


@dataclass(frozen=True)
class ActuatorFault:
    """One fault on some joints: loss of effectiveness and/or a bias torque.

    Before ``onset`` the actuator is healthy (rho = 1, tau_b = 0). From ``onset`` the fault
    ramps linearly over ``ramp`` seconds (0: a step) to its full effect; at ``recovery``
    (if given) it ramps back the same way.

    Attributes:
        joints: Joint indices or names it affects; None means every joint.
        onset: Start time [s].
        effectiveness: rho_i once fully developed, in [0, 1] (0 is a dead actuator).
        bias: tau_b,i once fully developed [N m or N]; a scalar or one value per selected
            joint.
        recovery: End time [s], or None for a permanent fault.
        ramp: Duration of the onset and recovery ramps [s], >= 0.
    """

    onset: float
    effectiveness: float = 1.0
    bias: float | tuple[float, ...] = 0.0
    joints: tuple[int | str, ...] | None = None
    recovery: float | None = None
    ramp: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "onset", _time(self.onset, "onset"))
        if not (_is_real(self.effectiveness) and 0.0 <= self.effectiveness <= 1.0):
            raise ParameterError(
                f"fault effectiveness rho must lie in [0, 1], got {self.effectiveness!r}"
            )
        object.__setattr__(self, "effectiveness", float(self.effectiveness))
        object.__setattr__(self, "bias", _bias(self.bias))
        if self.recovery is not None:
            recovery = _time(self.recovery, "recovery")
            if not recovery > self.onset:
                raise ParameterError(f"fault recovery must come after its onset {self.onset} s, "
                                     f"got {self.recovery!r}")
            object.__setattr__(self, "recovery", recovery)
        object.__setattr__(self, "ramp", _time(self.ramp, "ramp"))
        if self.joints is not None:
            joints = self.joints
            if isinstance(joints, str | int | np.integer):
                joints = (joints,)
            try:
                joints = tuple(joints)
            except TypeError:
                raise ParameterError(f"fault joints must be joint names or indices, got "
                                     f"{self.joints!r}") from None
            if not joints or not all(isinstance(j, str | int | np.integer)
                                     and not isinstance(j, bool) for j in joints):
                raise ParameterError(f"fault joints must be a non-empty list of joint names or "
                                     f"indices, got {self.joints!r}")
            twice = sorted({str(j) for j in joints if joints.count(j) > 1})
            if twice:
                raise ParameterError(f"fault names joint(s) {', '.join(twice)} twice; give "
                                     f"each faulty joint once")
            object.__setattr__(self, "joints", joints)

    def level(self, t: float) -> float:
        """How developed the fault is at t: 0 healthy .. 1 full."""
        level = _ramp(t - self.onset, self.ramp)
        if self.recovery is not None:
            level *= 1.0 - _ramp(t - self.recovery, self.ramp)
        return level

    def levels(self, times: np.ndarray) -> np.ndarray:
        """:meth:`level` at each of ``times`` (the same arithmetic, vectorised)."""
        times = np.asarray(times, dtype=float)
        level = _ramps(times - self.onset, self.ramp)
        if self.recovery is not None:
            level *= 1.0 - _ramps(times - self.recovery, self.ramp)
        return level


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _time(value: Any, name: str) -> float:
    """A finite time >= 0 [s] from a Python or numpy real, else ParameterError."""
    if not (_is_real(value) and math.isfinite(value) and value >= 0):
        raise ParameterError(f"fault {name} must be a finite time >= 0 s, got {value!r}")
    return float(value)


def _bias(value: ArrayLike) -> float | tuple[float, ...]:
    """A finite scalar or 1-D tuple of bias torques, else ParameterError."""
    try:
        array = np.asarray(value)
        if array.dtype.kind not in "iuf" or array.ndim > 1:
            raise TypeError
        array = array.astype(float)
    except (TypeError, ValueError):
        raise ParameterError(f"fault bias must be a number or a list of numbers [N m], got "
                             f"{value!r}") from None
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"fault bias must be finite, got {value!r}")
    return float(array) if array.ndim == 0 else tuple(array.tolist())


def _ramps(elapsed: np.ndarray, duration: float) -> np.ndarray:
    """:func:`_ramp` of each entry of ``elapsed``."""
    if duration == 0.0:
        out = np.ones_like(elapsed)
    else:
        out = np.minimum(1.0, np.fmax(0.0, elapsed / duration))  # max(0, nan) = 0, as _ramp
    out[elapsed < -ONSET_TOLERANCE] = 0.0
    return out


def _ramp(elapsed: float, duration: float) -> float:
    """0 before the event, rising linearly to 1 over duration (a step when 0)."""
    if elapsed < -ONSET_TOLERANCE:
        return 0.0
    if duration == 0.0:
        return 1.0
    return min(1.0, max(0.0, elapsed / duration))


class FaultModel:
    """The faults of a run, resolved to joint indices of a leg with p joints.

    Overlapping faults on one joint multiply their effectiveness and add their biases.

    Args:
        faults: The faults.
        joint_names: The leg's joints, to resolve names and check indices.
    """

    def __init__(self, faults: list[ActuatorFault] | tuple[ActuatorFault, ...],
                 joint_names: Sequence[str]):
        self.faults = tuple(faults)
        self.joint_names = tuple(joint_names)
        p = len(self.joint_names)
        self._masks = []
        self._bias = []
        for fault in self.faults:
            indices = self._indices(fault, p)
            bias = np.asarray(fault.bias, dtype=float)
            if bias.ndim == 0:
                bias = np.full(len(indices), float(bias))
            if bias.shape != (len(indices),):
                raise ParameterError(
                    f"fault at {fault.onset} s: bias needs one value per faulty joint "
                    f"({len(indices)}), got {list(np.atleast_1d(bias))}"
                )
            full = np.zeros(p)
            full[indices] = bias
            mask = np.zeros(p, dtype=bool)
            mask[indices] = True
            self._masks.append(mask)
            self._bias.append(full)

    def _indices(self, fault: ActuatorFault, p: int) -> list[int]:
        if fault.joints is None:
            return list(range(p))
        indices = []
        for joint in fault.joints:
            if isinstance(joint, str):
                if joint not in self.joint_names:
                    raise ParameterError(
                        f"fault names unknown joint '{joint}'; "
                        f"joints: {', '.join(self.joint_names)}"
                    )
                indices.append(self.joint_names.index(joint))
            elif isinstance(joint, int | np.integer) and 0 <= joint < p:
                indices.append(int(joint))
            else:
                raise ParameterError(f"fault joint index {joint!r} outside 0..{p - 1}")
        twice = sorted({self.joint_names[i] for i in indices if indices.count(i) > 1})
        if twice:
            raise ParameterError(f"fault at {fault.onset} s names joint(s) {', '.join(twice)} "
                                 f"twice (by name and by index)")
        return indices

    @property
    def onsets(self) -> list[float]:
        """Onset times [s], sorted."""
        return sorted({fault.onset for fault in self.faults})

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """rho(t) (diagonal of (2)) and tau_b(t), shape (p,)."""
        rho, tau_b = self.tabulate(np.array([t]))
        return rho[0], tau_b[0]

    def tabulate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rho and tau_b at each of the given times, shape (len(times), p) each."""
        p = len(self.joint_names)
        rho = np.ones((len(times), p))
        tau_b = np.zeros((len(times), p))
        for fault, mask, bias in zip(self.faults, self._masks, self._bias, strict=True):
            # Vectorised: a run's table is built once per run, 6 000 ticks for a 6 s run.
            level = fault.levels(times)
            rho[:, mask] *= 1.0 - level[:, None] * (1.0 - fault.effectiveness)
            tau_b += level[:, None] * bias
        return rho, tau_b

