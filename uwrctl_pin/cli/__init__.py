"""The ``uwrctl`` command line.

Usage::

    uwrctl info paper
    uwrctl info path/to/leg.urdf --joints hip,knee --package-dir path/to/share
    uwrctl info --robot solo12 --joints FL_HFE,FL_KFE
    uwrctl info uwr_leg_3link

Every subcommand is a :class:`Command`: a function adding its arguments to its subparser
and a handler ``run(args) -> int``, registered by name in :data:`COMMANDS`. A new
subcommand (run, compare, view, bench, demo) is one more entry there.

Errors: a :class:`uwrctl_pin.UwrctlError`, an argparse usage error or a missing file prints
exactly one line ``uwrctl: error: <message>`` on stderr and gives exit status 2, never a
traceback; Ctrl-C prints one line and gives 130.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import uwrctl_pin
from uwrctl_pin.cli import commands
from uwrctl_pin.cli import sweep as sweep_cli

__all__ = ["main", "Command", "COMMANDS", "PROG", "EXIT_ERROR", "EXIT_INTERRUPTED"]

PROG = "uwrctl"
#: Exit status of every reported error (argparse's convention for usage errors).
EXIT_ERROR = 2
#: Exit status after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """A command-line usage error (raised instead of argparse's print-and-exit)."""


class _ArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise :class:`UsageError` so main prints one line."""

    def error(self, message: str):  # noqa: D102 - argparse API
        raise UsageError(message)


@dataclass(frozen=True)
class Command:
    """A subcommand: its one-line help, its arguments and its handler.

    Attributes:
        help: One-line description shown by ``uwrctl --help``.
        add_arguments: Adds the subcommand's options to its subparser.
        run: Does the work; returns the exit status.

    """

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# ---------------------------------------------------------------------- choosing a leg
def _add_leg_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options that pick a leg (shared by the commands working on one leg)."""
    parser.add_argument(
        "leg",
        nargs="?",
        metavar="paper|URDF_PATH|ROBOT",
        help="'paper' (the paper's two-link leg), a URDF file, a bundled leg "
        f"({', '.join(uwrctl_pin.legs.robots.bundled_urdfs())}) or an example-robot-data robot "
        f"({', '.join(sorted(uwrctl_pin.EXAMPLE_ROBOTS))})",
    )
    parser.add_argument(
        "--robot", metavar="NAME", help="example-robot-data robot, e.g. solo12 (instead of LEG)"
    )
    parser.add_argument(
        "--joints",
        metavar="A,B,C",
        help="comma-separated joints forming the leg; the others are locked "
        "(default: the robot's default leg, or every movable joint)",
    )
    parser.add_argument(
        "--package-dir",
        metavar="DIR",
        action="append",
        default=[],
        help="folder for package:// mesh URIs of a URDF file (repeatable)",
    )
    parser.add_argument(
        "--no-geometry",
        action="store_true",
        help="do not load the visual meshes (they need not exist then)",
    )


def _looks_like_path(text: str) -> bool:
    return text.endswith((".urdf", ".xml")) or os.sep in text or "/" in text


def _load_leg(args: argparse.Namespace) -> uwrctl_pin.Leg:
    """Load the leg named by ``args.leg`` or ``args.robot`` with ``args.joints``."""
    geometry = not args.no_geometry
    if args.robot is not None and args.leg is not None:
        raise UsageError(f"give either LEG ({args.leg!r}) or --robot ({args.robot!r}), not both")
    if args.robot is None and args.leg is None:
        raise UsageError("a leg is required: 'paper', a URDF path or a robot name")
    if args.robot is not None or args.leg in uwrctl_pin.EXAMPLE_ROBOTS:
        if args.package_dir:
            raise UsageError("--package-dir applies to URDF files; example robots find theirs")
        return uwrctl_pin.example_robot_leg(
            args.robot or args.leg, joints=args.joints, geometry=geometry
        )
    target: str = args.leg
    if target == "paper" and args.joints is None and not args.package_dir:
        return uwrctl_pin.paper_leg()
    if target == "paper":
        raise UsageError("'paper' is the fixed two-link leg: --joints and --package-dir "
                         "do not apply")
    if not _looks_like_path(target) and not Path(target).exists():
        if target in uwrctl_pin.legs.robots.bundled_urdfs():
            return uwrctl_pin.load_leg(
                uwrctl_pin.bundled_urdf(target), joints=args.joints,
                package_dirs=args.package_dir, name=target, geometry=geometry,
            )
        raise UsageError(
            f"unknown leg {target!r}: give 'paper', a URDF file, a bundled leg "
            f"({', '.join(uwrctl_pin.legs.robots.bundled_urdfs())}) or an example-robot-data robot "
            f"({', '.join(sorted(uwrctl_pin.EXAMPLE_ROBOTS))})"
        )
    path = Path(target)
    if not path.is_file():
        raise FileNotFoundError(f"URDF file not found: {path}")
    return uwrctl_pin.load_leg(
        path, joints=args.joints, package_dirs=args.package_dir, geometry=geometry
    )


# ---------------------------------------------------------------------- info
def _add_info_arguments(parser: argparse.ArgumentParser) -> None:
    _add_leg_arguments(parser)


def _run_info(args: argparse.Namespace) -> int:
    """Print the leg's joints, types, limits, link masses and total mass."""
    leg = _load_leg(args)
    print(leg.summary())
    return 0


#: The subcommands, by name, in ``--help`` order.
COMMANDS: dict[str, Command] = {
    "info": Command(
        help="print a leg's joints, types, limits, link masses and total mass",
        add_arguments=_add_info_arguments,
        run=_run_info,
    ),
    "run": Command(
        help="run a scenario (or a generic one on --urdf/--robot); write metrics, "
        "trajectory and figures",
        add_arguments=commands.add_run_arguments,
        run=commands.run_command,
    ),
    "scenario": Command(
        help="write a scenario as TOML (e.g. the generic one for --urdf/--robot) to edit",
        add_arguments=commands.add_scenario_arguments,
        run=commands.scenario_command,
    ),
    "compare": Command(
        help="run the four controllers on a scenario and print Table 2 beside the paper's",
        add_arguments=commands.add_compare_arguments,
        run=commands.compare_command,
    ),
    "view": Command(
        help="replay a run in meshcat (browser) or write a self-contained HTML replay",
        add_arguments=commands.add_view_arguments,
        run=commands.view_command,
    ),
    "bench": Command(
        help="benchmark the Pinocchio terms, controller updates and closed-loop steps",
        add_arguments=commands.add_bench_arguments,
        run=commands.bench_command,
    ),
    "demo": Command(
        help="the paper's runs: Sect. 4.1 with both PPTSMC, Table 2, an HTML replay",
        add_arguments=commands.add_demo_arguments,
        run=commands.demo_command,
    ),
    "sweep": Command(
        help="a Monte Carlo sweep of a scenario on Dask: Parquet table, summary (resumable)",
        add_arguments=sweep_cli.add_sweep_arguments,
        run=sweep_cli.sweep_command,
    ),
}


# ---------------------------------------------------------------------- entry point
def _build_parser() -> argparse.ArgumentParser:
    """Build the ``uwrctl`` parser: one subparser per entry of :data:`COMMANDS`."""
    parser = _ArgumentParser(
        prog=PROG,
        description="Prescribed-performance fault-tolerant sliding-mode control of robot "
        "legs on Pinocchio.",
    )
    parser.add_argument("--version", action="version",
                        version=f"{PROG} {uwrctl_pin.__version__}")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=_ArgumentParser
    )
    subparsers.required = True
    for name, command in COMMANDS.items():
        sub = subparsers.add_parser(name, help=command.help, description=command.help)
        command.add_arguments(sub)
        sub.set_defaults(_run=command.run)
    return parser


def _one_line(message: object) -> str:
    text = " ".join(str(message).split())
    return text or type(message).__name__


def _fail(message: object, status: int = EXIT_ERROR) -> int:
    print(f"{PROG}: error: {_one_line(message)}", file=sys.stderr)
    return status


def main(argv: list[str] | None = None) -> int:
    """Run ``uwrctl`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    try:
        parser = _build_parser()
        args = parser.parse_args(argv)
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (UsageError, uwrctl_pin.UwrctlError) as exc:
        return _fail(exc)
    except FileNotFoundError as exc:
        return _fail(exc if exc.filename is None else f"file not found: {exc.filename}")
    except BrokenPipeError:
        # the reader of stdout went away (uwrctl info ... | head): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except OSError as exc:  # an output folder that cannot be written, a full disk, ...
        where = f": {exc.filename}" if exc.filename else ""
        return _fail(f"{exc.strerror or type(exc).__name__}{where}")
    except SystemExit as exc:  # --help and --version
        return exc.code if isinstance(exc.code, int) else 0


if __name__ == "__main__":
    raise SystemExit(main())
