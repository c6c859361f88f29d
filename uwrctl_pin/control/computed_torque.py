"""Computed-torque PD: the model-based baseline a robotics engineer compares first.

``tau = M(q) (qdd_d + K_d (qd_d - qd) + K_p (q_d - q)) + C(q, qd) qd + g(q)``, with
diagonal gains per joint: on the controller's own model the error obeys
``e_dd + K_d e_d + K_p e = 0`` exactly; anything the model misses (faults, the 5 %
disturbance, water) shows up as a steady error of about ``M^-1 (missing torque) / K_p``.
It has no switching term, no adaptation and no envelope (a(t) is only monitored).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import as_vector
from .._kernels import BAD_INPUT, BAD_OUTPUT, BAD_TIME, OK, jit, param_layout
from ..exceptions import ParameterError
from .base import Controller, Gains
from .law_kernels import Row, inputs_finite

__all__ = ["ComputedTorqueGains", "ComputedTorquePD", "ComputedTorqueSlots",
           "computed_torque_tick"]

#: The packed parameters: the shared head and tail of every controller's layout (the
#: switching slots are unused: the law has no switching term).
ComputedTorqueSlots = param_layout("ComputedTorqueSlots", (
    "dt", "t", "own_bound", "mode", "width", "freeze", "ticks", "estimate"))
CT = ComputedTorqueSlots


@dataclasses.dataclass(frozen=True)
class ComputedTorqueGains(Gains):
    """Gains of the computed-torque PD, the same on every joint unless given per joint.

    Attributes:
        kp: Proportional gain K_p [1/s^2] (natural frequency squared).
        kd: Derivative gain K_d [1/s]; default 2 sqrt(kp): critically damped.
    """

    kp: float = 100.0
    kd: float = 20.0

    positive: ClassVar[tuple[str, ...]] = ("kp", "kd")


@jit
def computed_torque_tick(q, v, q_d, v_d, a_d, M, bias, params, kp, kd, buffers):
    """Torque ``M (a_d - kd (v - v_d) - kp (q - q_d)) + bias``, M from its upper triangle."""
    dt = params[CT.dt]
    if not (dt > 0.0 and math.isfinite(dt) and math.isfinite(params[CT.t])):
        return BAD_TIME
    if not inputs_finite(q, v, q_d, v_d, a_d):
        return BAD_INPUT
    p = q.shape[0]
    work = buffers[:, :p]
    for i in range(p):
        work[Row.E, i] = q[i] - q_d[i]
        work[Row.DE, i] = v[i] - v_d[i]
        work[Row.ACC_N, i] = a_d[i] - kd[i] * work[Row.DE, i] - kp[i] * work[Row.E, i]
    for i in range(p):
        total = bias[i]
        for j in range(p):
            mij = M[i, j] if j >= i else M[j, i]
            total += mij * work[Row.ACC_N, j]
        if not math.isfinite(total):
            return BAD_OUTPUT
        work[Row.TAU_N, i] = total
        work[Row.TAU_D, i] = 0.0
        work[Row.TAU, i] = total
        work[Row.S, i] = work[Row.DE, i] + work[Row.E, i]
    params[CT.ticks] += 1.0
    return OK


class ComputedTorquePD(Controller):
    """Computed-torque PD on the controller's model (see the module docstring).

    Args:
        leg: The nominal leg.
        kp_per_joint, kd_per_joint: Gains per joint (length p), replacing ``kp``/``kd``.
        **kwargs: See :class:`~uwrctl_pin.control.base.Controller` (``kp=``, ``kd=``
            override the scalar gains; ``switching`` is accepted and unused).
    """

    name: ClassVar[str] = "ctpd"
    #: The tick the simulator's compiled engine runs (see Controller.kernel_form).
    kernel_law: ClassVar[str] = "ctpd"
    Gains: ClassVar[type[ComputedTorqueGains]] = ComputedTorqueGains
    gains: ComputedTorqueGains
    PARAMS: ClassVar[Any] = ComputedTorqueSlots

    _kernel = staticmethod(computed_torque_tick)

    def __init__(self, leg, *, kp_per_joint=None, kd_per_joint=None, **kwargs):
        self._kp_joint = kp_per_joint
        self._kd_joint = kd_per_joint
        super().__init__(leg, **kwargs)

    def _per_joint(self, name: str, value: ArrayLike | None, default: float) -> np.ndarray:
        if value is None:
            return np.full(self.p, default)
        gains = as_vector(value, name, self.p)
        if not np.all(np.isfinite(gains)) or np.any(gains <= 0):
            raise ParameterError(f"{name} must be {self.p} finite gains > 0, got {value!r}")
        return gains.copy()

    def _reset_states(self) -> None:
        self._params[CT.estimate] = 0.0

    def _state_items(self) -> dict[str, Any]:
        return {}

    def _kernel_arguments(self) -> tuple:
        self.kp = self._per_joint("kp_per_joint", self._kp_joint, self.gains.kp)
        self.kd = self._per_joint("kd_per_joint", self._kd_joint, self.gains.kd)
        return (self._params, self.kp, self.kd, self._work)

    def describe(self) -> dict[str, Any]:
        """As the base's, plus the per-joint gains."""
        out = super().describe()
        out["kp"], out["kd"] = self.kp.tolist(), self.kd.tolist()
        return out
