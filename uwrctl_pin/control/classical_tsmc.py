"""Classical terminal sliding-mode control, the finite-time comparison laws of docs/claims.md.

Two textbook forms, on the controller's own model, with a linear and a tanh-smoothed
switching reaching term (``ds/dt = -k s - eta tanh(s / w)`` where the model is right):

* ``TSMCForm.NONSINGULAR`` (Feng, Yu and Man, Automatica 2002):
  ``s = e + (1/beta) sig^g(de)``, 1 < g < 2, and
  ``tau = C qd + g(q) + M (qdd_d - (beta/g) sig^(2-g)(de) - k s - eta tanh(s/w))``.
  On s = 0, ``de = -beta^(1/g) sig^(1/g)(e)``: e reaches 0 in the finite time
  ``|e(0)|^(1-1/g) / (beta^(1/g) (1 - 1/g))``, which grows with the initial error (finite,
  not fixed, time). No term is singular: sig^(2-g) has a positive power.
* ``TSMCForm.SINGULAR`` (the original TSMC, e.g. Man, Paplinski and Wu 1994):
  ``s = de + beta sig^r(e)``, 0 < r < 1, and
  ``tau = C qd + g(q) + M (qdd_d - beta r |e|^(r-1) de - k s - eta tanh(s/w))``. On s = 0, e
  reaches 0 in ``|e(0)|^(1-r) / (beta (1 - r))``, but the equivalent-control term
  ``beta r |e|^(r-1) de`` (:func:`singular_term`) is unbounded as e -> 0 with de != 0: the
  singularity the paper's nonsingular law is named for avoiding. At e = 0 exactly with
  de != 0 the torque is infinite and ``update`` raises SimulationError.

The exponent g (nonsingular) or r (singular) is the gain ``power``; its default 5/3 or 3/5.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .._kernels import BAD_INPUT, BAD_OUTPUT, BAD_TIME, OK, jit, param_layout
from ..exceptions import ParameterError
from .base import Controller, Gains
from .law_kernels import Row, inputs_finite, model_torque
from .surface_kernels import sig

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["ClassicalTerminalSMC", "ClassicalTSMCGains", "ClassicalTSMCSlots", "TSMCForm",
           "classical_tsmc_tick", "singular_term"]


class TSMCForm(enum.StrEnum):
    """Which classical terminal surface (see the module docstring)."""

    NONSINGULAR = "nonsingular"
    SINGULAR = "singular"


_FORM_CODE = {TSMCForm.NONSINGULAR: 0.0, TSMCForm.SINGULAR: 1.0}

ClassicalTSMCSlots = param_layout("ClassicalTSMCSlots", (
    "dt", "t", "own_bound", "beta", "power", "k", "eta", "form",
    "mode", "width", "freeze", "ticks", "estimate"))
CS = ClassicalTSMCSlots


@dataclasses.dataclass(frozen=True)
class ClassicalTSMCGains(Gains):
    """Gains of the classical TSMC.

    Attributes:
        beta: Surface gain (nonsingular: s = e + sig^g(de) / beta; singular: s = de +
            beta sig^r(e)).
        power: g in (1, 2) for the nonsingular form, r in (0, 1) for the singular one;
            0 means the form's default (5/3 or 3/5).
        k: Linear reaching gain [1/s].
        eta: Switching gain (tanh of width ``boundary_width``).
    """

    beta: float = 3.0
    power: float = 0.0
    k: float = 20.0
    eta: float = 0.5

    positive: ClassVar[tuple[str, ...]] = ("beta", "k", "eta")


@jit
def singular_term(e, de, beta, r):
    """``beta r |e|^(r-1) de``: the singular TSMC's equivalent-control term (inf at e = 0)."""
    mag = abs(e)
    if mag == 0.0:
        if de == 0.0:
            return 0.0
        return math.inf if de > 0.0 else -math.inf
    return beta * r * mag ** (r - 1.0) * de


@jit
def classical_tsmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    """One tick of either form (``params[form]``: 0 nonsingular, 1 singular)."""
    dt = params[CS.dt]
    if not (dt > 0.0 and math.isfinite(dt) and math.isfinite(params[CS.t])):
        return BAD_TIME
    if not inputs_finite(q, v, q_d, v_d, a_d):
        return BAD_INPUT
    beta, power, k, eta = params[CS.beta], params[CS.power], params[CS.k], params[CS.eta]
    width, singular = params[CS.width], params[CS.form] != 0.0
    p = q.shape[0]
    work = buffers[:, :p]
    for i in range(p):
        e = q[i] - q_d[i]
        de = v[i] - v_d[i]
        if singular:
            s = de + beta * sig(e, power)
            equivalent = -singular_term(e, de, beta, power)
        else:
            s = e + sig(de, power) / beta
            equivalent = -(beta / power) * sig(de, 2.0 - power)
        work[Row.E, i] = e
        work[Row.DE, i] = de
        work[Row.S, i] = s
        work[Row.ACC_N, i] = a_d[i] + equivalent - k * s
        work[Row.ACC_D, i] = -eta * math.tanh(s / width)
    if not model_torque(M, bias, work):  # tau = bias + M (acc_n + acc_d), as every law
        return BAD_OUTPUT
    params[CS.ticks] += 1.0
    return OK


class ClassicalTerminalSMC(Controller):
    """Classical terminal SMC, nonsingular (default) or singular form (module docstring).

    Args:
        leg: The leg (its model is the controller's).
        form: :class:`TSMCForm` or its value.
        **kwargs: See :class:`~uwrctl_pin.control.base.Controller` (gains by name).

    Raises:
        ParameterError: an unknown form, or a power outside (1, 2) (nonsingular) or (0, 1)
            (singular).
    """

    name: ClassVar[str] = "classical_tsmc"
    Gains: ClassVar[type[ClassicalTSMCGains]] = ClassicalTSMCGains
    gains: ClassicalTSMCGains
    PARAMS: ClassVar[Any] = ClassicalTSMCSlots

    _kernel = staticmethod(classical_tsmc_tick)

    def __init__(self, leg: Leg, *, form: TSMCForm | str = TSMCForm.NONSINGULAR,
                 **kwargs: Any) -> None:
        try:
            self.form = TSMCForm(form)
        except ValueError:
            raise ParameterError(f"form must be one of {', '.join(TSMCForm)}, got {form!r}"
                                 ) from None
        super().__init__(leg, **kwargs)
        low, high = (1.0, 2.0) if self.form is TSMCForm.NONSINGULAR else (0.0, 1.0)
        if not low < self.power < high:
            raise ParameterError(f"ClassicalTSMCGains.power must lie in ({low:g}, {high:g}) "
                                 f"for the {self.form} form, got {self.gains.power}")

    @property
    def power(self) -> float:
        """The exponent in use: the gain, or the form's default (5/3 or 3/5) when it is 0."""
        if self.gains.power:
            return float(self.gains.power)
        return 5.0 / 3.0 if self.form is TSMCForm.NONSINGULAR else 3.0 / 5.0

    def _param_values(self) -> dict[str, float]:
        values = super()._param_values()
        values.update(form=_FORM_CODE[self.form], power=self.power)
        return values

    def _reset_states(self) -> None:
        self._params[CS.estimate] = 0.0

    def _state_items(self) -> dict[str, Any]:
        return {}

    def _kernel_arguments(self) -> tuple:
        return (self._params, self._work)

    def describe(self) -> dict[str, Any]:
        """As the base's, plus the form and the exponent in use."""
        out = super().describe()
        out["form"] = str(self.form)
        out["power"] = self.power
        return out

    def sliding_time(self, e0: np.ndarray | float) -> np.ndarray:
        """Closed-form time on s = 0 from e(0) = e0 to e = 0 [s] (module docstring)."""
        e0 = np.abs(np.asarray(e0, dtype=float))
        beta, power = self.gains.beta, self.power
        if self.form is TSMCForm.NONSINGULAR:
            return e0 ** (1.0 - 1.0 / power) / (beta ** (1.0 / power) * (1.0 - 1.0 / power))
        return e0 ** (1.0 - power) / (beta * (1.0 - power))
