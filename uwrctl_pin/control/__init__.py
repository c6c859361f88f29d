"""The controllers: the paper's two PPTSMC laws and the two baselines of Sect. 4.3."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .aftsmc import AFTSMC, AFTSMCGains
from .asmc import ASMC, ASMCGains
from .base import ANTI_WINDUP, SWITCHING_MODES, Controller, Gains
from .computed_torque import ComputedTorqueGains, ComputedTorquePD
from .integral import ZETA_RATES, IntegralGains, IntegralPPTSMC
from .nonsingular import NonsingularGains, NonsingularPPTSMC
from .open_loop import OpenLoop, OpenLoopGains
from .ppt import PPTController, PPTGains

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = [
    "AFTSMC",
    "ANTI_WINDUP",
    "AFTSMCGains",
    "ASMC",
    "ASMCGains",
    "CONTROLLERS",
    "ComputedTorqueGains",
    "ComputedTorquePD",
    "Controller",
    "Gains",
    "IntegralGains",
    "IntegralPPTSMC",
    "NonsingularGains",
    "NonsingularPPTSMC",
    "OpenLoop",
    "OpenLoopGains",
    "PPTController",
    "PPTGains",
    "SWITCHING_MODES",
    "ZETA_RATES",
    "make_controller",
]

#: Controllers by short name.
CONTROLLERS: dict[str, type[Controller]] = {
    "nonsingular": NonsingularPPTSMC,
    "integral": IntegralPPTSMC,
    "asmc": ASMC,
    "aftsmc": AFTSMC,
    "ctpd": ComputedTorquePD,
}


def make_controller(name: str, leg: Leg, **kwargs: Any) -> Controller:
    """Build a controller by short name (nonsingular, integral, asmc, aftsmc)."""
    from ..exceptions import ParameterError

    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ParameterError(f"unknown controller '{name}'; choose from {', '.join(CONTROLLERS)}")
    return CONTROLLERS[name](leg, **kwargs)
