"""``uwrctl info LEG``: a leg's joints, types, limits, link masses and total mass."""

from __future__ import annotations

import argparse

from .legs import add_leg_options, resolve_leg

__all__ = ["add_info_arguments", "info_command"]


def add_info_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl info``: the leg grammar of :mod:`uwrctl_pin.cli.legs`."""
    add_leg_options(parser, positional=True)


def info_command(args: argparse.Namespace) -> int:
    """Print the leg's joints, types, limits, link masses and total mass."""
    print(resolve_leg(args).summary())
    return 0
