"""The ``uwrctl`` command line.

Usage::

    uwrctl info paper
    uwrctl info path/to/leg.urdf --joints hip,knee --package-dir path/to/share
    uwrctl info --robot solo12 --joints FL_HFE,FL_KFE --lock FL_HAA=0.1
    uwrctl run --urdf path/to/leg.urdf --joints hip,knee
    uwrctl scenario --leg uwr_leg_3link --out generic.toml
    uwrctl view crab-robot --terrain rough:rms=0.03,length=0.3,seed=1 --water seawater

Every command that works on a leg picks it with the same options, resolved in one place
(:mod:`uwrctl_pin.cli.legs`): ``LEG`` (``info``) or ``--leg LEG``, ``--urdf PATH``,
``--robot NAME``, ``--joints``, ``--lock``, ``--package-dir``, ``--gravity``,
``--no-geometry``.

Every subcommand is a :class:`Command`: a function adding its arguments to its subparser
and a handler ``run(args) -> int``, registered by name in :data:`COMMANDS`. A new
subcommand (run, compare, view, bench, demo) is one more entry there.

Errors: a :class:`uwrctl_pin.UwrctlError`, an argparse usage error or a missing file prints
exactly one line ``uwrctl: error: <message>`` on stderr and gives exit status 2, never a
traceback; Ctrl-C (SIGINT) or SIGTERM at any moment prints one line ``uwrctl: interrupted
(SIGINT)`` and gives 130 (143 for SIGTERM), leaving no temporary file (cli/signals.py).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

import uwrctl_pin
from uwrctl_pin import interrupts
from uwrctl_pin.cli import signals
from uwrctl_pin.cli.usage import UsageError

# The subcommands' modules import Pinocchio, numba and trimesh: imported when a command runs,
# after main installed the signal handling (cli/signals.py).
commands = signals.lazy_module("uwrctl_pin.cli.commands")
info = signals.lazy_module("uwrctl_pin.cli.info")
tune = signals.lazy_module("uwrctl_pin.cli.tune")
sweep_cli = signals.lazy_module("uwrctl_pin.cli.sweep")
robot_walk = signals.lazy_module("uwrctl_pin.cli.robot_walk")

__all__ = ["main", "Command", "COMMANDS", "PROG", "EXIT_ERROR", "EXIT_INTERRUPTED"]

PROG = "uwrctl"
#: Exit status of every reported error (argparse's convention for usage errors).
EXIT_ERROR = 2
#: Exit status after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130


class _ArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise :class:`UsageError` so main prints one line."""

    def error(self, message: str) -> NoReturn:  # noqa: D102 - argparse API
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


#: The subcommands, by name, in ``--help`` order.
COMMANDS: dict[str, Command] = {
    "info": Command(
        help="print a leg's joints, types, limits, link masses and total mass",
        add_arguments=info.add_info_arguments,
        run=info.info_command,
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
        help="replay a run in meshcat (browser) or write a self-contained HTML replay; "
        "or show a whole robot (crab-robot) at rest on a --terrain with its foot forces",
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
    "tune": Command(
        help="tune a controller's gains on a scenario with Optuna (persistent, resumable "
        "study); write gains.toml for 'uwrctl run --gains'",
        add_arguments=tune.add_tune_arguments,
        run=tune.tune_command,
    ),
    "walk": Command(
        help="a whole robot walks (the crab robot on the seabed): gait, terrain, current, "
        "one controller per leg; metrics, targets, HTML replay",
        add_arguments=robot_walk.add_walk_arguments,
        run=robot_walk.walk_command,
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
        sub.set_defaults(command_handler=command.run)
    return parser


def _one_line(message: object) -> str:
    text = " ".join(str(message).split())
    return text or type(message).__name__


def _fail(message: object, status: int = EXIT_ERROR) -> int:
    print(f"{PROG}: error: {_one_line(message)}", file=sys.stderr)
    return status


def _interrupted(exc: KeyboardInterrupt) -> int:
    """One line for SIGINT/SIGTERM; status 128 + signal (a second signal is ignored now)."""
    for signum in signals.HANDLED_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
    status = signals.exit_status(exc)
    print(f"{PROG}: interrupted ({signals.signal_name(status - 128)})", file=sys.stderr,
          flush=True)
    return status


def main(argv: list[str] | None = None) -> int:
    """Run ``uwrctl`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    try:
        signals.install()  # inside the try: a signal right after it is reported too
        # a signal held while the command imported this package (uwrctl_pin/__init__.py)
        if interrupts.EARLY_SIGNALS:
            raise signals.Interrupted(interrupts.EARLY_SIGNALS[0])
        parser = _build_parser()
        args = parser.parse_args(argv)
        return int(args.command_handler(args) or 0)
    except KeyboardInterrupt as exc:
        status = _interrupted(exc)
        if argv is None and interrupts.is_the_command():
            signals.exit_interrupted(status)  # the command: no finalisation (threads)
        return status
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
