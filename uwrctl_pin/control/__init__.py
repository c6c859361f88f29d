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

from ..exceptions import UwrctlError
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
    "controller_class",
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


def controller_class(name: object, where: str = "",
                     error: type[UwrctlError] | None = None) -> type[Controller]:
    """The class a controller name stands for: the one place a name is resolved.

    Args:
        name: A key of :data:`CONTROLLERS`.
        where: Prefix of the message (a file, a key), e.g. ``"sweep.toml: "``.
        error: The error class to raise (default ParameterError).

    Raises:
        ParameterError (or ``error``): ``name`` is not a controller; the message gives the
            nearest name and every valid one.
    """
    import difflib

    from ..exceptions import ParameterError

    if isinstance(name, str) and name in CONTROLLERS:
        return CONTROLLERS[name]
    close = difflib.get_close_matches(str(name), list(CONTROLLERS), n=1, cutoff=0.6)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise (error or ParameterError)(f"{where}unknown controller {name!r}{hint}; choose from "
                                    f"{', '.join(CONTROLLERS)}")


def make_controller(name: str, leg: Leg, **kwargs: Any) -> Controller:
    """Build a controller by short name: a key of :data:`CONTROLLERS`.

    ``nonsingular``, ``integral``, ``asmc``, ``aftsmc`` or ``ctpd``; ``kwargs`` are the
    class's options and gains (an unknown one is named by the class).

    Raises:
        ParameterError: An unknown name (the message lists the valid ones).
    """
    return controller_class(name)(leg, **kwargs)
