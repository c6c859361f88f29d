"""The controllers: the paper's two PPTSMC laws, its two baselines, and a computed-torque PD.

* :mod:`.performance` (+ ``_kernels``): a(t) (46); :mod:`.surfaces` (+ ``_kernels``): sigma
  (11), sig^k, the surfaces (10) and (33); :mod:`.fuzzy` (+ ``_kernels``), :mod:`.rule_bases`:
  the IT2FNN (4)-(8) and its rules (45);
* :mod:`.base`: the :class:`Controller` ABC, :class:`Gains`, the typed options
  (:class:`Switching`, :class:`AntiWindup`); :mod:`.ppt`: what both PPTSMC laws share;
* the laws: :mod:`.nonsingular` (17)-(21), :mod:`.integral` (35)-(39), :mod:`.asmc`
  (47)-(48), :mod:`.aftsmc` (49)-(50), :mod:`.computed_torque` (a PD on the nominal model);
  each law's tick is one numba kernel in :mod:`.law_kernels`.

:data:`CONTROLLERS` names them; :func:`make_controller` is the one place a name becomes a
controller. Imports legs only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .aftsmc import AFTSMC, AFTSMCGains
from .asmc import ASMC, ASMCGains
from .base import ANTI_WINDUP, SWITCHING_MODES, AntiWindup, Controller, Gains, Switching
from .computed_torque import ComputedTorqueGains, ComputedTorquePD
from .integral import ZETA_RATES, IntegralGains, IntegralPPTSMC, ZetaRate
from .nonsingular import NonsingularGains, NonsingularPPTSMC
from .open_loop import OpenLoop, OpenLoopGains
from .ppt import PPTController, PPTGains

if TYPE_CHECKING:
    from ..legs.leg import Leg

__all__ = [
    "AntiWindup",
    "Switching",
    "ZetaRate",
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
    """Build a controller by short name: a key of :data:`CONTROLLERS`.

    ``nonsingular``, ``integral``, ``asmc``, ``aftsmc`` or ``ctpd``; ``kwargs`` are the
    class's options and gains (an unknown one is named by the class).

    Raises:
        ParameterError: An unknown name (the message lists the valid ones).
    """
    from ..exceptions import ParameterError

    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ParameterError(f"unknown controller '{name}'; choose from {', '.join(CONTROLLERS)}")
    return CONTROLLERS[name](leg, **kwargs)
