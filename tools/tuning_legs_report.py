"""Regenerate the measured tables of ``docs/tuning.md``: tuned against default gains on 3 legs.

Usage::

    python tools/tuning_legs_report.py [--trials 30] [--duration 4] [--robust 3]
        [--held-out 10] [--out results/tuning-legs]

For each leg (the bundled crab leg ``uwr_leg_3link``, solo12's front-left leg, the UR5 arm)
on its generic scenario (:func:`~uwrctl_pin.scenario.spec.generic_scenario`, fault at half
the run): one study on the nominal plant and one with ``robust`` perturbed plants, each of
``trials`` trials of the nonsingular PPTSMC; then the default and both tuned gain sets on
``held_out`` perturbed plants none of the studies saw (another seed). Every study's folder
(gains.toml, summary.md, history.png, study.db) is kept under ``--out``; the tables go to
stdout and ``<out>/tables.md``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from uwrctl_pin.files import atomic_write_text
from uwrctl_pin.legs.leg import Leg, bundled_leg, example_robot_leg
from uwrctl_pin.scenario.sections.mismatch import seeded_errors
from uwrctl_pin.scenario.spec import generic_scenario, run_scenario
from uwrctl_pin.tune.gains import TunedGains
from uwrctl_pin.tune.objective import Evaluation, Reference, evaluate
from uwrctl_pin.tune.space import tuning_space
from uwrctl_pin.tune.study import ROBUST_SPREAD, TuningResult, tune

__all__ = ["HELD_OUT_SEED", "LEGS", "main"]

#: Seed of the held-out plants (the studies' robust plants use ``tuning.ROBUST_SEED``).
HELD_OUT_SEED = 777

#: (label, loader) of each leg.
LEGS: tuple[tuple[str, Callable[[], Leg]], ...] = (
    ("crab leg (uwr_leg_3link)", lambda: bundled_leg("uwr_leg_3link")),
    ("solo12 FL", lambda: example_robot_leg("solo12", geometry=False)),
    ("ur5", lambda: example_robot_leg("ur5", geometry=False)),
)


def _row(label: str, nominal: Evaluation, held: Evaluation) -> str:
    n, h = nominal.metrics, held.metrics
    worst_E1 = max(s.metrics["E1"] for s in held.scores)
    kept = sum(s.feasible for s in held.scores)
    return (f"| {label} | {nominal.cost:.3f} | {n['E1']:.4g} | {n['chattering']:.4g} | "
            f"{n['max_abs_tau']:.4g} | {h['E1']:.4g} / {worst_E1:.4g} | {h['chattering']:.4g} | "
            f"{h['max_abs_tau']:.4g} | {kept}/{len(held.scores)} |")


def _gains_rows(tuned: dict[str, TunedGains], defaults: dict[str, float]) -> list[str]:
    names = list(defaults)
    lines = ["| gains | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|",
             "| defaults | " + " | ".join(f"{defaults[n]:.4g}" for n in names) + " |"]
    for label, gains in tuned.items():
        values = gains.gains.to_dict()
        lines.append(f"| {label} | " + " | ".join(f"{values[n]:.4g}" for n in names) + " |")
    return lines


def build_report(trials: int, duration: float, robust: int, held_out: int, out: Path,
                 controller: str = "nonsingular",
                 log: Callable[[str], object] = print) -> str:
    """Run the studies and checks; return the markdown tables."""
    header = ("| gains | cost | E1 [rad] | chattering [N m/s] | max abs(tau) [N m] | "
              "held-out E1 mean / worst | held-out chattering | held-out max abs(tau) | "
              "held-out feasible |\n|---|---|---|---|---|---|---|---|---|")
    parts = []
    for label, loader in LEGS:
        started = time.perf_counter()
        leg = loader()
        scenario = generic_scenario(leg, duration=duration, controller=controller)
        slug = leg.name.replace(" ", "_")
        space = tuning_space(controller)
        nominal = tune(scenario, controller, trials, out=out / slug / "nominal", space=space)
        robust_result = tune(scenario, controller, trials, out=out / slug / f"robust-{robust}",
                             space=space, robust=robust)
        reference = Reference.of(run_scenario(scenario, controller=controller))
        plants = seeded_errors(leg, held_out, HELD_OUT_SEED, ROBUST_SPREAD)
        defaults = TunedGains.from_values(controller, {}, base=nominal.base)
        sets = {"defaults": defaults, "tuned (nominal)": nominal.best,
                f"tuned (robust, K = {robust})": robust_result.best}
        rows = []
        for name, gains in sets.items():
            on_nominal = evaluate(scenario, gains, reference, space.weights)
            on_held = evaluate(scenario, gains, reference, space.weights, plants=plants,
                               stop_on_loss=False)
            rows.append(_row(name, on_nominal, on_held))
        states = {name: _states(result) for name, result in (("nominal", nominal),
                                                              ("robust", robust_result))}
        elapsed = time.perf_counter() - started
        parts.append("\n".join([
            f"### {label}: p = {leg.p}, effort limits {leg.effort_limit.tolist()} N m", "",
            f"Studies: nominal {states['nominal']}; robust {states['robust']}; "
            f"{elapsed:.0f} s wall for the leg.", "", header, *rows, "",
            *_gains_rows({k: v for k, v in sets.items() if k != "defaults"}, nominal.base), ""]))
        log(parts[-1])
    text = "\n".join(parts)
    atomic_write_text(out / "tables.md", text)
    return text


def _states(result: TuningResult) -> str:
    counts: dict[str, int] = {}
    for trial in result.study.trials:
        counts[trial.state.name.lower()] = counts.get(trial.state.name.lower(), 0) + 1
    return (", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
            + f", best trial {result.best_trial.number}")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--duration", type=float, default=4.0)
    parser.add_argument("--robust", type=int, default=3)
    parser.add_argument("--held-out", type=int, default=10)
    parser.add_argument("--out", default="results/tuning-legs")
    args = parser.parse_args(argv)
    build_report(args.trials, args.duration, args.robust, args.held_out, Path(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
