"""The nonsingular PPTSMC of Sect. 3.2, (17)-(21)."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

from . import law_kernels as k
from .ppt import PPTController, PPTGains

__all__ = ["NonsingularGains", "NonsingularPPTSMC"]


@dataclasses.dataclass(frozen=True)
class NonsingularGains(PPTGains):
    """Gains of (17)-(21); defaults are the paper's Sect. 4.1.

    Attributes:
        kappa: Gain of sig^mu(s) in (18) [rad/s^2 per unit s^mu].
        lam: Gain of sig^nu(s) in (18) (the paper's lambda).
    """

    kappa: float = 30.0
    lam: float = 5.0

    positive: ClassVar[tuple[str, ...]] = PPTGains.positive + ("kappa", "lam")


class NonsingularPPTSMC(PPTController):
    """Nonsingular prescribed-performance terminal sliding-mode control, (17)-(21).

    ``tau = tau_n + tau_d`` with
    ``tau_n = C qd + g + M (qdd_d - (Psi + kappa sig^mu(s) + lambda sig^nu(s)) / k2)`` (18),
    ``tau_d = -M (W^T phi + Lambda sgn(s))`` (19), and the adaptive laws
    ``dW/dt = gamma1 (phi s^T - delta1 W)`` (20), ``dLambda/dt = gamma2 (||s||_1 -
    delta2 Lambda)`` (21). s is the PPT surface (10); Psi the exact derivative of its first
    term (not (14) as printed, see docs/paper-errata.md). W^T phi and Lambda are in
    acceleration units [rad/s^2], as d in (3) is.

    Example:
        >>> ctrl = NonsingularPPTSMC(paper_leg(), kappa=20.0, switching="tanh")
    """

    name: ClassVar[str] = "nonsingular"
    #: The tick the simulator's compiled engine runs (see Controller.kernel_form).
    kernel_law: ClassVar[str] = "nonsingular"
    Gains: ClassVar[type[NonsingularGains]] = NonsingularGains

    PARAMS: ClassVar[Any] = k.NonsingularSlots

    _kernel = staticmethod(k.nonsingular_tick)
