"""The adaptive fast terminal sliding-mode baseline of Sect. 4.3, (49)(50)."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

from ..exceptions import ParameterError
from . import law_kernels as k
from .base import Gains
from .baseline import BaselineController

__all__ = ["AFTSMCGains", "AFTSMC"]


@dataclasses.dataclass(frozen=True)
class AFTSMCGains(Gains):
    """Gains of (49)(50); defaults are the paper's Sect. 4.3.

    Constraints: k5, k6, gamma5, gamma6, lambda_T > 0, 1 < mu_T < nu_T < 2, 0 < kappa_T < 1.
    """

    k5: float = 15.0
    k6: float = 35.0
    gamma5: float = 1.0
    gamma6: float = 0.1
    lambda_T: float = 35.0
    mu_T: float = 1.8
    nu_T: float = 1.9
    kappa_T: float = 0.8

    positive: ClassVar[tuple[str, ...]] = ("k5", "k6", "gamma5", "gamma6", "lambda_T")
    intervals: ClassVar[dict[str, tuple[float, float]]] = {
        "mu_T": (1.0, 2.0), "nu_T": (1.0, 2.0), "kappa_T": (0.0, 1.0)
    }

    def check(self) -> None:
        """mu_T < nu_T."""
        if not self.mu_T < self.nu_T:
            raise ParameterError(
                f"AFTSMCGains needs mu_T < nu_T, got mu_T = {self.mu_T}, nu_T = {self.nu_T}"
            )


class AFTSMC(BaselineController):
    """Adaptive fast terminal sliding-mode control (49)(50), finite-time stable.

    Departs from the print where it is inconsistent (docs/paper-errata.md): the surface is
    ``s_T = e + k6 sig^nuT(e) + k5 sig^muT(de)`` (the print pairs k2 with sig^nuT(e) in the
    surface but k6 with it in (49)), and the equivalent control is the one that makes
    ds_T/dt vanish, ``-(1/(k5 muT)) sig^(2-muT)(de) (1 + k6 nuT |e|^(nuT-1))``. Then
    ``tau = C qd + g + M (qdd_d + equivalent) - M (D sign(s_T) + lambda_T sig^kappaT(s_T))``
    and ``dD/dt = gamma5 s_T^T sign(s_T) - gamma6 D`` (50).
    """

    name: ClassVar[str] = "aftsmc"
    #: The tick the simulator's compiled engine runs (see Controller.kernel_form).
    kernel_law: ClassVar[str] = "aftsmc"
    Gains: ClassVar[type[AFTSMCGains]] = AFTSMCGains

    PARAMS: ClassVar[Any] = k.AFTSMCSlots

    _kernel = staticmethod(k.aftsmc_tick)
