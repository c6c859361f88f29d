"""The integral PPTSMC of Sect. 3.3, (33)-(39)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from . import law_kernels as k
from .base import choice, positive
from .ppt import PPTController, PPTGains

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["IntegralGains", "IntegralPPTSMC", "ZETA_RATES"]

#: Ways to keep d(zeta)/dt finite at s_I = 0 (see IntegralPPTSMC).
ZETA_RATES = {"secant": k.ZETA_SECANT, "smoothed": k.ZETA_SMOOTHED}


@dataclasses.dataclass(frozen=True)
class IntegralGains(PPTGains):
    """Gains of (35)-(39); defaults are the paper's Sect. 4.2.

    Attributes:
        kappa1, lambda1: Gains of the virtual control zeta on s_I.
        kappa2, lambda2: Gains of sig^mu(s - zeta) and sig^nu(s - zeta) in (36).
    """

    kappa1: float = 8.0
    kappa2: float = 40.0
    lambda1: float = 10.0
    lambda2: float = 10.0

    positive: ClassVar[tuple[str, ...]] = PPTGains.positive + (
        "kappa1", "kappa2", "lambda1", "lambda2"
    )


class IntegralPPTSMC(PPTController):
    """Integral prescribed-performance terminal sliding-mode control, (33)-(39).

    ``s_I = integral of s dt`` (33) with s from (10); the paper's undefined s_f is s_I (the
    cross term of V2 in (40) cancels only then, docs/paper-errata.md);
    ``zeta = -kappa1 sig^mu(s_I) - lambda1 sig^nu(s_I)``;
    ``tau_n = C qd + g + M (qdd_d + (dzeta/dt - s_I - Psi - kappa2 sig^mu(s - zeta)
    - lambda2 sig^nu(s - zeta)) / k2)`` (36); ``tau_d = -M (W^T phi + Lambda sgn(s - zeta))``
    (37); adaptive laws (38)(39) on s - zeta.

    The paper's d(zeta)/dt = -(kappa1 mu |s_I|^(mu-1) + lambda1 nu |s_I|^(nu-1)) s is
    unbounded at s_I = 0, where every run starts, and steep near it, where s_I sits in steady
    state (|s_I| ~ 1e-6, crossing 0 hundreds of times a second). Two realisable forms:

    * ``zeta_rate="smoothed"`` (default): that rate with |s_I| floored at ``zeta_epsilon``
      (default 1e-4 rad s): a gain on s of at most kappa1 mu eps^(mu-1) + ..., so the torque
      has a limit as dt -> 0 (481 N m at t = 0 on paper-4.3 for every dt) and does not
      chatter (paper-4.3 chattering index 1 666 N m/s, E1 unchanged);
    * ``zeta_rate="secant"`` (the former default): the rate of zeta over the coming tick,
      (zeta(s_I + s dt) - zeta(s_I)) / dt, the change the sampled controller applies. Its
      gain near s_I = 0 grows like dt^(mu-1): the initial torque grows without limit as
      dt -> 0 and the steady-state torque chatters (15 800 N m/s on paper-4.3 at 1 ms).

    docs/reproduction.md holds the measurements behind the default.

    Args:
        leg: The leg.
        zeta_rate: "smoothed" or "secant".
        zeta_epsilon: Floor of |s_I| for "smoothed" [rad s] (> 0).
        **kwargs: See :class:`~uwrctl_pin.control.ppt.PPTController`.
    """

    name: ClassVar[str] = "integral"
    #: The tick the simulator's compiled engine runs (see Controller.kernel_form).
    kernel_law: ClassVar[str] = "integral"
    Gains: ClassVar[type[IntegralGains]] = IntegralGains

    def __init__(self, leg: Leg, *, zeta_rate: str = "smoothed", zeta_epsilon: float = 1e-4,
                 **kwargs: Any) -> None:
        self.zeta_rate = choice("zeta_rate", zeta_rate, ZETA_RATES)
        self.zeta_epsilon = positive("zeta_epsilon", zeta_epsilon)
        super().__init__(leg, **kwargs)

    def _state_items(self) -> dict[str, Any]:
        items = super()._state_items()
        items["s_I"] = self._work[k.S_INT, : self.p]
        return items

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """As the base's, plus zeta and s - zeta."""
        out = super().diagnostics
        out["zeta"] = self._zeta.copy()
        out["s_minus_zeta"] = self._r.copy()
        return out

    def describe(self) -> dict[str, Any]:
        """As the base's, plus the d(zeta)/dt treatment."""
        out = super().describe()
        out["zeta_rate"] = self.zeta_rate
        out["zeta_epsilon"] = self.zeta_epsilon
        return out

    PARAMS: ClassVar[Any] = k.IntegralSlots

    def _param_values(self) -> dict[str, float]:
        values = super()._param_values()
        values.update(zeta_mode=float(ZETA_RATES[self.zeta_rate]), zeta_epsilon=self.zeta_epsilon)
        return values

    _kernel = staticmethod(k.integral_tick)
