"""The integral PPTSMC of Sect. 3.3, (33)-(39)."""

from __future__ import annotations

import dataclasses
from enum import StrEnum
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from . import law_kernels as k
from .base import choice, positive
from .ppt import PPTController, PPTGains

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = ["ZetaRate", "IntegralGains", "IntegralPPTSMC", "ZETA_EPSILON", "ZETA_RATES"]


class ZetaRate(StrEnum):
    """How the integral law keeps zeta's rate finite at s_I = 0 (see IntegralPPTSMC)."""

    LIPSCHITZ = "lipschitz"  # sig^mu replaced by an odd quintic inside |s_I| < eps (default)
    SMOOTHED = "smoothed"  # |s_I| floored at zeta_epsilon in the rate only
    SECANT = "secant"  # (zeta(s_I + s dt) - zeta(s_I)) / dt


#: Ways to keep d(zeta)/dt finite at s_I = 0 (see IntegralPPTSMC).
ZETA_RATES: dict[str, int] = {ZetaRate.LIPSCHITZ: k.ZETA_LIPSCHITZ,
                              ZetaRate.SMOOTHED: k.ZETA_SMOOTHED, ZetaRate.SECANT: k.ZETA_SECANT}
#: Default zeta_epsilon of each form, chosen by measurement (docs/reproduction.md): 5e-5 keeps
#: paper-4.3's E1 and E2 within 1 % of the former default's; 1e-4 gave E2 +5.7 %.
ZETA_EPSILON: dict[str, float] = {ZetaRate.LIPSCHITZ: 5e-5, ZetaRate.SMOOTHED: 1e-4,
                                  ZetaRate.SECANT: 1e-4}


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

    The paper's zeta has an infinite slope at s_I = 0: d(zeta)/dt = -(kappa1 mu
    |s_I|^(mu-1) + lambda1 nu |s_I|^(nu-1)) s is unbounded there, where every run starts,
    and zeta itself jumps by 2 kappa1 |s_I|^mu whenever the sampled s_I crosses 0, which it
    does hundreds of times a second before a fault (|s_I| ~ 2e-6 on paper-4.3: zeta flips by
    +-3e-3 and the kappa2 sig^mu(s - zeta) and d(zeta)/dt terms of (36) carry the flips into
    the torque, 3 300 N m/s in every second; docs/claims.md, item 4). Three realisable forms:

    * ``zeta_rate="lipschitz"`` (default): sig^mu(s_I) in zeta replaced for |s_I| <
      ``zeta_epsilon`` (default 5e-5 rad s) by the odd quintic with sig^mu's value and slope
      at eps and the slope mu eps^(mu-1) at 0 (:func:`~uwrctl_pin.control.law_kernels.sig_c1`);
      d(zeta)/dt is the exact rate of that zeta along d s_I/dt = s, so (36)-(40) hold as
      printed with it. paper-4.3: worst 1 s chattering window 29 N m/s (was 3 700), E1 and
      E2 within 1 % of the "smoothed" form;
    * ``zeta_rate="smoothed"`` (the former default): the paper's zeta, and its rate with
      |s_I| floored at ``zeta_epsilon`` (default 1e-4): finite as dt -> 0, but zeta still
      flips with s_I;
    * ``zeta_rate="secant"``: the paper's zeta and its rate over the coming tick,
      (zeta(s_I + s dt) - zeta(s_I)) / dt. Its gain near s_I = 0 grows like dt^(mu-1): the
      initial torque grows without limit as dt -> 0 and the steady-state torque chatters
      (15 800 N m/s on paper-4.3 at 1 ms).

    docs/reproduction.md and docs/claims.md hold the measurements behind the default.

    Args:
        leg: The leg.
        zeta_rate: "lipschitz", "smoothed" or "secant".
        zeta_epsilon: Half-width of the "lipschitz" layer, or floor of |s_I| for "smoothed"
            [rad s] (> 0); default :data:`ZETA_EPSILON` of the chosen form.
        **kwargs: See :class:`~uwrctl_pin.control.ppt.PPTController`.
    """

    name: ClassVar[str] = "integral"
    #: The tick the simulator's compiled engine runs (see Controller.kernel_form).
    kernel_law: ClassVar[str] = "integral"
    Gains: ClassVar[type[IntegralGains]] = IntegralGains

    def __init__(self, leg: Leg, *, zeta_rate: str = ZetaRate.LIPSCHITZ,
                 zeta_epsilon: float | None = None, **kwargs: Any) -> None:
        self.zeta_rate = choice("zeta_rate", zeta_rate, ZetaRate)
        if zeta_epsilon is None:
            zeta_epsilon = ZETA_EPSILON[self.zeta_rate]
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
        values.update(zeta_mode=float(ZETA_RATES[self.zeta_rate]), zeta_epsilon=self.zeta_epsilon,
                      integrating=1.0)
        return values

    def hold_integral(self, held: bool) -> None:
        """Hold s_I (33), and so zeta, from the next tick on (True), or integrate (False).

        A departure from (33) for a leg in a closed chain (docs/paper-errata.md, "The
        integral law on a walking leg"): while its foot is held by the ground with two or
        more others, the legs' joint errors cannot all vanish (the body is not exactly
        where the plan put it), each leg's integrator winds its torque up against the
        others', and the feet slide at the friction cone's edge (63 % of the crab's loaded
        samples walking forward, the body 115 % of its command). Held, s_I and zeta are
        constants and (36) keeps the transformed error bounded (the envelope kept); the
        walking loop holds it while the leg's foot is planned on the ground
        (``simulate_robot(..., integral_hold=...)``).
        """
        self._params[self.PARAMS["integrating"]] = 0.0 if held else 1.0

    @property
    def integral_held(self) -> bool:
        """Whether s_I is held (:meth:`hold_integral`)."""
        return self._params[self.PARAMS["integrating"]] == 0.0

    _kernel = staticmethod(k.integral_tick)
