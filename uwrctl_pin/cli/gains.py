"""``uwrctl run --gains FILE``: run with the gains a tuning study wrote (no Optuna needed)."""

from __future__ import annotations

import argparse

from ..scenario.spec import Scenario

__all__ = ["add_gains_options", "apply_gains_options"]


def add_gains_options(parser: argparse.ArgumentParser) -> None:
    """The ``--gains FILE`` option of ``uwrctl run``."""
    parser.add_argument("--gains", metavar="FILE",
                        help="run with the controller and gains of a gains.toml written by "
                        "'uwrctl tune' (b2 of the performance function too, if tuned)")


def apply_gains_options(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """The scenario with the ``--gains`` file's controller, gains and b2 (if given)."""
    if getattr(args, "gains", None) is None:
        return scenario
    from ..exceptions import ParameterError
    from ..tune.gains import load_tuned

    tuned = load_tuned(args.gains)
    if args.controller is not None and args.controller != tuned.controller:
        raise ParameterError(f"--gains {args.gains} holds gains of controller "
                             f"'{tuned.controller}', not --controller {args.controller}")
    return tuned.apply(scenario)
