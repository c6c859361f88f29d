"""The adaptive sliding-mode baseline of Sect. 4.3, (47)(48)."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

from . import law_kernels as k
from .base import Gains
from .baseline import BaselineController

__all__ = ["ASMCGains", "ASMC"]


@dataclasses.dataclass(frozen=True)
class ASMCGains(Gains):
    """Gains of (47)(48); defaults are the paper's Sect. 4.3.

    The paper's list names ``lambda_T = 1`` for ASMC; it is lambda_L of (47) (docs/paper-errata.md).
    """

    k3: float = 10.0
    k4: float = 15.0
    gamma3: float = 1.0
    gamma4: float = 0.1
    lambda_L: float = 1.0

    positive: ClassVar[tuple[str, ...]] = ("k3", "k4", "gamma3", "gamma4", "lambda_L")


class ASMC(BaselineController):
    """Adaptive sliding-mode control (47)(48), asymptotically stable.

    ``s_L = k3 e + k4 de``;
    ``tau = C qd + g + M (qdd_d - (k3/k4) de - D sign(s_L) - lambda_L s_L)`` (47);
    ``dD/dt = gamma3 s_L^T sign(s_L) - gamma4 D`` (48). It does not use a(t): the envelope
    is only monitored. The default switching function is tanh (``switching="sign"`` is
    the paper's form).
    """

    name: ClassVar[str] = "asmc"
    #: The tick the simulator's compiled engine runs (see Controller.kernel_form).
    kernel_law: ClassVar[str] = "asmc"
    Gains: ClassVar[type[ASMCGains]] = ASMCGains
    #: sgn(s_L) makes the torque chatter (19 000 N m/s on paper-4.3); tanh of width 0.05
    #: brings it to 14 N m/s with E1 0.6 % lower (docs/reproduction.md).
    default_switching: ClassVar[str] = "tanh"

    PARAMS: ClassVar[Any] = k.ASMCSlots

    _kernel = staticmethod(k.asmc_tick)
