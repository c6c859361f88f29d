"""What both PPTSMC controllers share: the surface (10), the IT2FNN and its adaptive laws."""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .._arrays import is_real
from ..exceptions import ParameterError
from . import law_kernels as k
from .base import Controller, Gains, require_leg
from .fuzzy import IT2FNN

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["PPTGains", "PPTController"]


@dataclasses.dataclass(frozen=True)
class PPTGains(Gains):
    """Gains of the PPT surface (10) and the adaptive laws (20)(21) / (38)(39).

    Attributes:
        alpha: Slope of sigma (11) [1/rad].
        k1: Weight of the barrier term of (10) [rad/s].
        k2: Weight of de in (10) [-].
        mu: Fast-reaching exponent, 0 < mu < 1.
        nu: Fixed-time exponent, nu > 1.
        gamma1, delta1: Rate and leakage of the IT2FNN weights W (20)/(38).
        gamma2, delta2: Rate and leakage of the bound estimate Lambda (21)/(39).
    """

    alpha: float = 100.0
    k1: float = 1.0
    k2: float = 1.0
    mu: float = 0.6
    nu: float = 1.4
    gamma1: float = 0.5
    gamma2: float = 0.5
    delta1: float = 0.5
    delta2: float = 0.5

    positive: ClassVar[tuple[str, ...]] = ("alpha", "k1", "k2", "gamma1", "gamma2", "delta1",
                                           "delta2")
    intervals: ClassVar[dict[str, tuple[float, float]]] = {"mu": (0.0, 1.0)}

    def check(self) -> None:
        """Nu > 1."""
        if not self.nu > 1.0:
            raise ParameterError(f"{type(self).__name__}.nu must be > 1, got {self.nu}")


class PPTController(Controller):
    """Base of the prescribed-performance terminal sliding-mode controllers.

    Args:
        leg: The leg.
        fuzzy: The IT2FNN; default the paper's four rules (45) for p joints.
        power_layer: Half-width eps of a Lipschitz layer on the reaching term's sig^mu
            (kappa sig^mu(s) of (18), kappa2 sig^mu(s - zeta) of (36)) [units of the
            switched surface]; 0 (default) is the paper's law. Inside |x| < eps, sig^mu is
            the odd quintic of :func:`~uwrctl_pin.control.law_kernels.sig_c1` (its slope
            at most (mu + 15/8 (1 - mu)) eps^(mu-1), where sig^mu's is infinite at 0): a
            measured surface carrying sensor noise then moves the torque in proportion to
            the noise, not to its mu-th power. Size it from the surface's noise
            (docs/hardware-legs.md). What it trades: inside the layer the reaching law is
            no longer terminal (s converges to the layer in fixed time as before, then
            exponentially inside it); the envelope, which the surface's barrier keeps while
            s is bounded, is unaffected.
        **kwargs: See :class:`~uwrctl_pin.control.base.Controller`.
    """

    enforces_bound: ClassVar[bool] = True

    def __init__(self, leg: Leg, *, fuzzy: IT2FNN | None = None, power_layer: float = 0.0,
                 **kwargs: Any) -> None:
        require_leg(leg, type(self).__name__)
        number = float(power_layer) if is_real(power_layer) else math.nan
        if not (math.isfinite(number) and number >= 0.0):
            raise ParameterError(f"power_layer must be a finite number >= 0 (0: the paper's "
                                 f"sig^mu), got {power_layer!r}")
        self.power_layer = number
        if fuzzy is not None and not isinstance(fuzzy, IT2FNN):
            raise ParameterError(f"fuzzy must be an IT2FNN (e.g. IT2FNN.paper({leg.p})), got "
                                 f"{type(fuzzy).__name__} {fuzzy!r:.60}")
        self.fuzzy = fuzzy if fuzzy is not None else IT2FNN.paper(leg.p)
        if self.fuzzy.n_inputs != 2 * leg.p:
            raise ParameterError(
                f"fuzzy: the IT2FNN has {self.fuzzy.n_inputs} inputs; a leg with p = {leg.p} needs "
                f"2p = {2 * leg.p} (x = [q, qd])"
            )
        self._fuzzy_stack = self.fuzzy.kernel_stack()
        self._W = np.zeros((self.fuzzy.n_rules, leg.p))
        super().__init__(leg, **kwargs)
        self._phi = self._work[k.PHI, : self.fuzzy.n_rules]

    def _work_width(self) -> int:
        return max(self.p, self.fuzzy.n_rules)

    def _bind_views(self) -> None:
        super()._bind_views()
        self._phi = self._work[k.PHI, : self.fuzzy.n_rules]

    def _reset_states(self) -> None:
        self._W.fill(0.0)
        self._params[self.PARAMS["estimate"]] = 0.0
        self._work[k.S_INT] = 0.0

    def _kernel_arguments(self) -> tuple:
        return (self._params, self._fuzzy_stack, self._W, self._work)

    def _state_items(self) -> dict[str, Any]:
        return {"W_hat": self._W, "Lambda_hat": float(self._params[self.PARAMS["estimate"]])}

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """As the base's, plus Psi and the IT2FNN activations phi."""
        out = super().diagnostics
        out["psi"] = self._psi.copy()
        out["phi"] = self._phi.copy()
        return out

    def describe(self) -> dict[str, Any]:
        """As the base's, plus the IT2FNN's size (and the power layer when there is one)."""
        out = super().describe()
        out["it2fnn"] = {"rules": self.fuzzy.n_rules, "inputs": self.fuzzy.n_inputs}
        if self.power_layer:
            out["power_layer"] = self.power_layer
        return out

    def _param_values(self) -> dict[str, float]:
        values = super()._param_values()
        values["power_layer"] = self.power_layer
        return values
