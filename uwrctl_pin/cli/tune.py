r"""``uwrctl tune``: tune a controller's gains on a scenario; and ``uwrctl run --gains FILE``.

Usage::

    uwrctl tune paper-4.1 --controller nonsingular --trials 40 --duration 4 --out tuned/
    uwrctl tune --robot solo12 --controller nonsingular --trials 30 --workers 2 --out solo/
    uwrctl tune --urdf my_leg.urdf --controller integral --trials 30 --ranges ranges.toml \\
        --pareto --robust 4 --storage journal:tuned/journal.log --out tuned/
    uwrctl run paper-4.1 --duration 4 --gains tuned/gains.toml

The same ``uwrctl tune`` command resumes a stopped study (docs/tuning.md).
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable

import numpy as np

__all__ = ["HELP", "add_tune_arguments", "tune_command"]

HELP = ("tune a controller's gains on a scenario with Optuna (persistent, resumable study); "
        "write gains.toml for 'uwrctl run --gains'")


def _integer_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= minimum, else a one-line error."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value
    return parse


_positive_int, _count = _integer_at_least(1), _integer_at_least(0)


def add_tune_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl tune``."""
    from . import commands

    commands.add_scenario_source(parser)
    parser.add_argument("--trials", type=_positive_int, required=True, metavar="N",
                        help="trials the study holds when done (complete or pruned); a "
                        "resumed study adds the missing ones")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="output folder: gains.toml, summary.md, history.png, trials.csv "
                        "(and study.db by default)")
    parser.add_argument("--storage", metavar="URL",
                        help="Optuna storage: an RDB URL (sqlite:///f.db, postgresql://...) or "
                        "journal:FILE (default sqlite:///DIR/study.db)")
    parser.add_argument("--study", metavar="NAME", default="tune",
                        help="study name in the storage (default 'tune')")
    parser.add_argument("--workers", type=_positive_int, default=1, metavar="N",
                        help="parallel worker processes on this machine (default 1)")
    parser.add_argument("--ranges", metavar="FILE.toml",
                        help="ranges, fixed gains and cost weights (docs/tuning.md)")
    parser.add_argument("--tune-b2", action="store_true",
                        help="also tune b2, the decay rate of the performance function (46)")
    parser.add_argument("--pareto", action="store_true",
                        help="minimise (E1, chattering) with NSGA-II and save the Pareto front")
    parser.add_argument("--robust", type=_count, default=0, metavar="K",
                        help="evaluate every trial on K perturbed plants (link mass and inertia "
                        "within 20 %%; the same K plants in every trial)")
    parser.add_argument("--seed", type=_count, default=0, help="sampler seed (default 0)")
    parser.add_argument("--quiet", action="store_true", help="no line per finished trial")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")


def tune_command(args: argparse.Namespace) -> int:
    """Run (or resume) the study; write its outputs; print the best against the defaults."""
    from ..extras import Extra, require

    require(Extra.TUNE)
    from ..tune.space import load_tuning_space
    from ..tune.study import open_storage, tune
    from . import commands

    scenario = commands.apply_run_settings(commands.scenario_from_args(args), args)
    controller = args.controller or scenario.controller
    scenario = dataclasses.replace(scenario, controller=controller)
    b2 = getattr(scenario.performance, "b2", None)
    b2 = None if b2 is None else float(np.mean(b2))
    space = load_tuning_space(args.ranges, controller, b2=b2, tune_b2=args.tune_b2)
    if args.storage is not None:
        open_storage(args.storage)
    result = tune(scenario, controller, args.trials, out=args.out, space=space,
                  storage=args.storage, study_name=args.study, workers=args.workers,
                  pareto=args.pareto, robust=args.robust, seed=args.seed, echo=not args.quiet,
                  figures=not args.no_figures)
    d, t = result.defaults, result.tuned
    print(f"best: trial {result.best_trial.number} of {len(result.study.trials)}; "
          f"cost {d.cost:.4g} -> {t.cost:.4g}, E1 {d.metrics['E1']:.4g} -> {t.metrics['E1']:.4g}, "
          f"chattering {d.metrics['chattering']:.4g} -> {t.metrics['chattering']:.4g}, "
          f"max |tau| {d.metrics['max_abs_tau']:.4g} -> {t.metrics['max_abs_tau']:.4g}"
          + (f" (mean over {args.robust} perturbed plants)" if args.robust else ""))
    print(f"  wrote {', '.join(str(p) for p in result.paths.values())}")
    return 0
