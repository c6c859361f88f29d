"""``uwrctl info LEG [--water PRESET]``: a leg's joints, limits, masses (and hydrodynamics).

A bundled robot's name (``crab-robot``) prints the whole robot (:mod:`.robot_info`).
"""

from __future__ import annotations

import argparse

from . import robot_info, water
from .legs import add_leg_options, resolve_leg

__all__ = ["add_info_arguments", "info_command"]


def add_info_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl info``: the leg grammar of :mod:`uwrctl_pin.cli.legs`."""
    add_leg_options(parser, positional=True)
    water.add_water_info_options(parser)
    if robot_info.ROBOT_NAMES:
        parser.epilog = (f"LEG may also name a bundled robot ({', '.join(robot_info.ROBOT_NAMES)}):"
                         f" its legs, bodies' volumes, dry and submerged weight")


def info_command(args: argparse.Namespace) -> int:
    """Print the leg's joints, types, limits, link masses and total mass (or the robot's)."""
    if robot_info.names_a_robot(args):
        return robot_info.robot_info_command(args)
    leg = resolve_leg(args)
    print(leg.summary())
    water.print_water_info(args, leg)
    return 0
