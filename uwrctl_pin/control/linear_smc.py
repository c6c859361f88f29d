"""Linear sliding-mode control: the asymptotic comparison law of docs/claims.md.

``s = de + c e`` (a linear surface: on it ``e(t) = e(0) exp(-c t)``, so the time to reach
any |e| <= eps grows like ``ln(|e(0)| / eps) / c`` without bound in the initial error: the
asymptotic convergence the paper's introduction contrasts with fixed time) and

``tau = C qd + g + M (qdd_d - c de - k s - eta tanh(s / w))``

on the controller's own model: ``ds/dt = -k s - eta tanh(s / w)`` exactly when the model is
right. No adaptation, no envelope (a(t) is only monitored). w is ``boundary_width``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

from .._kernels import BAD_INPUT, BAD_OUTPUT, BAD_TIME, OK, jit, param_layout
from .base import Controller, Gains
from .law_kernels import Row, inputs_finite, model_torque

__all__ = ["LinearSMC", "LinearSMCGains", "LinearSMCSlots", "linear_smc_tick"]

#: Packed parameters: the shared head and tail of every layout, and the gains.
LinearSMCSlots = param_layout("LinearSMCSlots", (
    "dt", "t", "own_bound", "c", "k", "eta", "mode", "width", "freeze", "ticks", "estimate"))
LS = LinearSMCSlots


@dataclasses.dataclass(frozen=True)
class LinearSMCGains(Gains):
    """Gains of the linear SMC.

    Attributes:
        c: Slope of the surface s = de + c e [1/s] (the error's rate on the surface).
        k: Linear reaching gain [1/s].
        eta: Switching gain [rad/s^2] (smoothed by tanh of width ``boundary_width``).
    """

    c: float = 3.0
    k: float = 20.0
    eta: float = 0.5

    positive: ClassVar[tuple[str, ...]] = ("c", "k", "eta")


@jit
def linear_smc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    """Torque ``bias + M (a_d - c de - k s - eta tanh(s / w))``, s = de + c e."""
    dt = params[LS.dt]
    if not (dt > 0.0 and math.isfinite(dt) and math.isfinite(params[LS.t])):
        return BAD_TIME
    if not inputs_finite(q, v, q_d, v_d, a_d):
        return BAD_INPUT
    c, k, eta, width = params[LS.c], params[LS.k], params[LS.eta], params[LS.width]
    p = q.shape[0]
    work = buffers[:, :p]
    for i in range(p):
        e = q[i] - q_d[i]
        de = v[i] - v_d[i]
        s = de + c * e
        work[Row.E, i] = e
        work[Row.DE, i] = de
        work[Row.S, i] = s
        work[Row.ACC_N, i] = a_d[i] - c * de - k * s
        work[Row.ACC_D, i] = -eta * math.tanh(s / width)
    if not model_torque(M, bias, work):  # tau = bias + M (acc_n + acc_d), as every law
        return BAD_OUTPUT
    params[LS.ticks] += 1.0
    return OK


class LinearSMC(Controller):
    """Linear SMC on the controller's model (see the module docstring).

    Example:
        >>> ctrl = LinearSMC(paper_leg(), c=3.0, k=20.0)
    """

    name: ClassVar[str] = "linear_smc"
    Gains: ClassVar[type[LinearSMCGains]] = LinearSMCGains
    gains: LinearSMCGains
    PARAMS: ClassVar[Any] = LinearSMCSlots

    _kernel = staticmethod(linear_smc_tick)

    def _reset_states(self) -> None:
        self._params[LS.estimate] = 0.0

    def _state_items(self) -> dict[str, Any]:
        return {}

    def _kernel_arguments(self) -> tuple:
        return (self._params, self._work)
