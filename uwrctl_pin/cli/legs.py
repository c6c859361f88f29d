"""One leg grammar for every ``uwrctl`` command, through one resolver.

Every command that works on a leg takes the same options and resolves them here:

* the leg itself, exactly one of
  ``LEG`` (``info``'s positional argument, ``--leg LEG`` elsewhere): ``paper``, a bundled
  leg (``uwr_leg_2link``, ``uwr_leg_3link``), an example-robot-data robot (``solo12``) or a
  URDF path; ``--urdf PATH``: a URDF file; ``--robot NAME``: an example-robot-data robot;
* ``--joints A,B,C``: the joints forming the leg (the others are locked);
* ``--lock JOINT=VALUE`` (repeatable): the position [rad or m] of a locked joint;
* ``--package-dir DIR`` (repeatable): folders for ``package://`` URIs of a URDF file;
* ``--gravity G``: gravity magnitude along -z [m/s^2];
* ``--no-geometry``: skip the visual meshes (they need not exist then).

``add_leg_options`` adds them to a subcommand's parser; ``resolve_leg`` builds the Leg.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..legs.leg import Leg, example_robot_leg, load_leg, paper_leg
from ..legs.robots import EXAMPLE_ROBOTS, bundled_urdf, bundled_urdfs
from .usage import UsageError

__all__ = ["add_leg_options", "leg_given", "resolve_leg", "LEG_CHOICES"]

#: What LEG may be, for help texts and errors.
LEG_CHOICES = (
    "'paper' (the paper's two-link leg), a URDF file, a bundled leg "
    f"({', '.join(bundled_urdfs())}) or an example-robot-data robot "
    f"({', '.join(sorted(EXAMPLE_ROBOTS))})"
)


def add_leg_options(parser: argparse.ArgumentParser, positional: bool = False) -> None:
    """Add the leg options to a subcommand's parser.

    Args:
        parser: The subcommand's parser.
        positional: Take LEG as the first positional argument (``uwrctl info LEG``) instead
            of ``--leg LEG`` (commands whose positional argument is a scenario).
    """
    if positional:
        parser.add_argument("leg", nargs="?", metavar="LEG", help=LEG_CHOICES)
    group = parser.add_argument_group("leg (one of LEG, --urdf, --robot)" if positional
                                      else "leg (one of --leg, --urdf, --robot)")
    if not positional:
        group.add_argument("--leg", metavar="LEG", help=LEG_CHOICES)
    group.add_argument("--urdf", metavar="PATH", help="a URDF file")
    group.add_argument("--robot", metavar="NAME",
                       help="an example-robot-data robot, e.g. solo12")
    group.add_argument("--joints", metavar="A,B,C",
                       help="comma-separated joints forming the leg; the others are locked "
                       "(default: the robot's default leg, or every movable joint)")
    group.add_argument("--lock", metavar="JOINT=VALUE", action="append", default=[],
                       help="position [rad or m] of a locked joint (repeatable; default: "
                       "Pinocchio's neutral position)")
    group.add_argument("--package-dir", metavar="DIR", action="append", default=[],
                       help="folder for package:// mesh URIs of a URDF file (repeatable)")
    group.add_argument("--gravity", type=float, metavar="G",
                       help="gravity magnitude along -z [m/s^2] (default 9.81; the paper's "
                       "leg keeps 9.8)")
    group.add_argument("--no-geometry", action="store_true",
                       help="do not load the visual meshes (they need not exist then)")


def leg_given(args: argparse.Namespace) -> bool:
    """Whether the command line names a leg (LEG, --urdf or --robot)."""
    return any(getattr(args, key, None) is not None for key in ("leg", "urdf", "robot"))


def _looks_like_path(text: str) -> bool:
    # a suffix in any case (.URDF too)
    return text.lower().endswith((".urdf", ".xml")) or os.sep in text or "/" in text


def _locked(entries: list[str]) -> dict[str, float] | None:
    locked: dict[str, float] = {}
    for entry in entries:
        joint, sep, value = entry.partition("=")
        try:
            position = float(value)
        except ValueError:
            position = math.nan
        if not sep or not joint.strip() or not math.isfinite(position):
            raise UsageError(f"--lock takes JOINT=VALUE with a finite value [rad or m], "
                             f"got {entry!r}")
        locked[joint.strip()] = position
    return locked or None


def _chosen(args: argparse.Namespace) -> tuple[str, str]:
    given = [(flag, value) for flag, value in (
        ("LEG", getattr(args, "leg", None)), ("--urdf", getattr(args, "urdf", None)),
        ("--robot", getattr(args, "robot", None))) if value is not None]
    if len(given) > 1:
        listed = " and ".join(f"{flag} ({value!r})" for flag, value in given)
        raise UsageError(f"give one leg, not both: {listed}")
    if not given:
        raise UsageError(f"a leg is required: {LEG_CHOICES}")
    return given[0]


def resolve_leg(args: argparse.Namespace) -> Leg:
    """The leg the command line names, with its joints, locks, package dirs and gravity.

    Raises:
        UsageError: No leg, two legs, or options that do not apply to the leg given.
        URDFError, JointSelectionError: From loading (named file, joint, link).
        FileNotFoundError: A URDF path that does not exist.
    """
    flag, target = _chosen(args)
    joints = args.joints
    locked = _locked(args.lock)
    package_dirs = list(args.package_dir)
    gravity = args.gravity
    geometry = not args.no_geometry
    if flag == "--robot" or (flag == "LEG" and target in EXAMPLE_ROBOTS):
        if package_dirs:
            raise UsageError("--package-dir applies to URDF files; example robots find theirs")
        return example_robot_leg(target, joints=joints, locked=locked, gravity=gravity,
                                 geometry=geometry)
    if flag == "LEG" and target == "paper":
        if joints is not None or package_dirs or locked or gravity is not None:
            raise UsageError("'paper' is the fixed two-link leg: --joints, --lock, "
                             "--package-dir and --gravity do not apply")
        return paper_leg()
    if flag == "LEG" and not _looks_like_path(target) and not Path(target).exists():
        if target in bundled_urdfs():
            return load_leg(bundled_urdf(target), joints=joints, package_dirs=package_dirs,
                            gravity=gravity, locked=locked, name=target, geometry=geometry)
        raise UsageError(f"unknown leg {target!r}: give {LEG_CHOICES}")
    path = Path(target)
    if not path.is_file():
        raise FileNotFoundError(f"URDF file not found: {path}")
    return load_leg(path, joints=joints, package_dirs=package_dirs, gravity=gravity,
                    locked=locked, geometry=geometry)
