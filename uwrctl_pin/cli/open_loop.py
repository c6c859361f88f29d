"""``uwrctl run --open-loop [--torque T1,T2,...]``: a run with no controller.

The plant gets the given constant torque (zero by default) for the whole run: for checking a
plant against another engine (``--plant mujoco``) or against a simulator of one's own. The
reference and the envelope are only logged (:class:`~uwrctl_pin.control.open_loop.OpenLoop`).
"""

from __future__ import annotations

import argparse
import math

from ..control import Controller
from ..control.open_loop import OpenLoop
from ..exceptions import ScenarioError
from ..scenario.spec import Scenario
from ..scenario.world import world_controller_leg

__all__ = ["add_open_loop_options", "open_loop_controller"]


def add_open_loop_options(parser: argparse.ArgumentParser) -> None:
    """``--open-loop`` and ``--torque`` of ``uwrctl run``."""
    group = parser.add_argument_group("open loop")
    group.add_argument("--open-loop", action="store_true",
                       help="no controller: apply --torque (default zero) for the whole run, "
                       "e.g. to compare plants (--plant mujoco)")
    group.add_argument("--torque", metavar="T1,T2,...",
                       help="the open-loop torque, one value per joint [N m or N]")


def _torque(text: str, p: int) -> list[float]:
    parts = [part.strip() for part in text.split(",")]
    try:
        values = [float(part) for part in parts]
    except ValueError:
        raise ScenarioError(f"--torque must be {p} numbers T1,...,T{p} [N m or N], got "
                            f"{text!r}") from None
    if len(values) != p or not all(math.isfinite(x) for x in values):
        raise ScenarioError(f"--torque needs {p} finite numbers (one per joint), got "
                            f"{len(values)} ({text!r})")
    return values


def open_loop_controller(args: argparse.Namespace, scenario: Scenario) -> Controller | None:
    """The OpenLoop controller that ``--open-loop`` asks for, else None.

    Raises:
        ScenarioError: ``--torque`` without ``--open-loop``, a torque that is not p finite
            numbers, or ``--open-loop`` with ``--controller`` or ``--gains``.
    """
    torque = getattr(args, "torque", None)
    if not getattr(args, "open_loop", False):
        if torque is not None:
            raise ScenarioError("--torque is the torque of an open-loop run: give --open-loop")
        return None
    for option, value in (("--controller", getattr(args, "controller", None)),
                          ("--gains", getattr(args, "gains", None))):
        if value is not None:
            raise ScenarioError(f"--open-loop runs no controller: not with {option}")
    leg = world_controller_leg(scenario.world, scenario.build_leg())
    values = None if torque is None else _torque(torque, leg.p)
    return OpenLoop(leg, torque=values, performance=scenario.performance)
