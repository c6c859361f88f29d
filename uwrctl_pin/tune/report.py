"""The files of a tuning study: ``summary.md``, ``trials.csv``, the Pareto front, the figures.

The figures are Optuna's own (:mod:`optuna.visualization.matplotlib`): the optimisation
history of the cost and, for a Pareto study, the front of (E1, chattering) with the
infeasible trials greyed.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from optuna.trial import FrozenTrial, TrialState

from ..files import atomic_write_text
from ..scenario.spec import Scenario
from .gains import TunedGains, write_gains
from .objective import Evaluation, constraints_of
from .space import TuningSpace

if TYPE_CHECKING:
    from .result import TuningResult

__all__ = ["write_outputs", "summary_markdown", "trials_csv"]

_ROWS = (("cost", "cost", "{:.4g}"), ("E1", "E1 [rad]", "{:.4g}"), ("E2", "E2 [rad]", "{:.4g}"),
         ("T0", "T0 [s]", "{:.3g}"), ("chattering", "chattering [N m/s]", "{:.4g}"),
         ("torque_energy", "torque energy [N^2 m^2 s]", "{:.4g}"),
         ("max_abs_tau", "max abs(tau) [N m]", "{:.4g}"), ("min_margin", "min margin", "{:.3g}"),
         ("saturation", "ticks above effort limit", "{:.1%}"), ("completed", "completed", "{}"))


def _cell(evaluation: Evaluation, key: str, fmt: str) -> str:
    value = evaluation.cost if key == "cost" else evaluation.metrics[key]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return fmt.format(value)


def _table(columns: dict[str, Evaluation]) -> list[str]:
    lines = ["| | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for key, label, fmt in _ROWS:
        lines.append(f"| {label} | " + " | ".join(_cell(e, key, fmt) for e in columns.values())
                     + " |")
    return lines


def _counts(trials: list[FrozenTrial]) -> str:
    counts: dict[str, int] = {}
    for trial in trials:
        counts[trial.state.name.lower()] = counts.get(trial.state.name.lower(), 0) + 1
    return ", ".join(f"{n} {state}" for state, n in sorted(counts.items()))


def summary_markdown(result: TuningResult, scenario: Scenario, space: TuningSpace, storage: str,
                     pareto: bool, robust: int) -> str:
    """The study's summary: best trial against the defaults on the same scenario."""
    study, best = result.study, result.best
    trials = study.get_trials(deepcopy=False)
    objective = ("Pareto front of (E1, chattering), NSGA-II; gains.toml holds the front's "
                 "member of lowest weighted cost" if pareto else "weighted cost, TPE")
    lines = [f"# Tuning {best.controller} on {scenario.name}", "",
             f"- study `{study.study_name}` in `{storage}`: {len(trials)} trials "
             f"({_counts(trials)})",
             f"- objective: {objective}; weights " + ", ".join(
                 f"{k} {v:g}" for k, v in space.weights.items())
             + " (each term scaled by the defaults' value)",
             f"- run: {scenario.settings.duration:g} s at dt = {scenario.settings.dt:g} s; "
             f"constraints: bound kept, torque inside the effort limits",
             f"- best: trial {result.best_trial.number}"
             + (f", over {robust} perturbed plants (link mass and inertia within 20 %)"
                if robust else ""), ""]
    if robust and result.defaults_nominal is not None and result.tuned_nominal is not None:
        lines += ["## On the perturbed plants (mean; worst for max abs(tau) and margin)", ""]
        lines += _table({"defaults": result.defaults, "tuned": result.tuned}) + [""]
        lines += ["## On the nominal plant", ""]
        lines += _table({"defaults": result.defaults_nominal,
                         "tuned": result.tuned_nominal}) + [""]
    else:
        lines += _table({"defaults": result.defaults, "tuned": result.tuned}) + [""]
    defaults = result.base
    lines += ["## Gains", "", "| gain | range | default | tuned |", "|---|---|---|---|"]
    for name, value in best.gains.to_dict().items():
        r = space.ranges.get(name)
        span = f"{r.low:.4g} .. {r.high:.4g}{' (log)' if r.log else ''}" if r else "fixed"
        lines.append(f"| {name} | {span} | {defaults.get(name, math.nan):.4g} | {value:.6g} |")
    if best.b2 is not None:
        r = space.ranges["b2"]
        lines.append(f"| b2 | {r.low:.4g} .. {r.high:.4g} (log) | scenario's | {best.b2:.6g} |")
    if pareto and result.front:
        lines += ["", "## Pareto front (feasible)", "", "| trial | E1 [rad] | chattering [N m/s]"
                  " | cost |", "|---|---|---|---|"]
        lines += [f"| {t.number} | {t.values[0]:.4g} | {t.values[1]:.4g} | "
                  f"{t.user_attrs.get('cost', math.nan):.4g} |" for t in result.front]
    lines += ["", "Run it again: `uwrctl run <same scenario options> --gains gains.toml`; from "
              "Python: `load_gains('gains.toml')` (uwrctl_pin.tune.gains).", ""]
    return "\n".join(lines)


def trials_csv(trials: list[FrozenTrial], names: list[str]) -> str:
    """One row per trial: number, state, cost, metrics, constraints, reason, parameters."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    metrics = ["E1", "chattering", "torque_energy", "max_abs_tau", "min_margin", "saturation"]
    writer.writerow(["number", "state", "cost", *metrics, "bound_excess", "torque_excess",
                     "feasible", "reason", *names])
    for t in trials:
        attrs = t.user_attrs
        m = attrs.get("metrics", {})
        constraints = constraints_of(t) if t.constraints else ("", "")
        writer.writerow([t.number, t.state.name.lower(), attrs.get("cost", ""),
                         *(m.get(k, "") for k in metrics), *constraints,
                         attrs.get("feasible", ""), attrs.get("reason", ""),
                         *(t.params.get(n, "") for n in names)])
    return buffer.getvalue()


def _figures(result: TuningResult, out: Path, pareto: bool) -> dict[str, Path]:
    """history.png (cost per trial, best so far) and, for pareto, pareto.png.

    pareto.png is E1 against chattering with the front marked. Both are ``Figure``
    objects, never pyplot's global state.
    """
    from matplotlib.figure import Figure

    from ..results.figure_file import save_figure

    trials = [t for t in result.study.get_trials(deepcopy=False)
              if t.state == TrialState.COMPLETE]
    paths: dict[str, Path] = {}
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.subplots()
    numbers = [t.number for t in trials]
    costs = np.array([t.user_attrs.get("cost", math.nan) for t in trials], dtype=float)
    ax.plot(numbers, costs, "o", ms=4, label="cost of the trial")
    if costs.size:
        best = np.fmin.accumulate(np.where(np.isfinite(costs), costs, np.inf))
        ax.step(numbers, np.where(np.isfinite(best), best, np.nan), where="post",
                label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel("cost")
    ax.set_title("optimization history")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    paths["history"] = save_figure(fig, out / "history.png")
    if pareto:
        fig = Figure(figsize=(8, 5), layout="constrained")
        ax = fig.subplots()
        points = np.array([t.values[:2] for t in trials if t.values is not None
                           and len(t.values) >= 2], dtype=float).reshape(-1, 2)
        front = {t.number for t in result.front}
        on_front = np.array([t.number in front for t in trials if t.values is not None
                             and len(t.values) >= 2], dtype=bool)
        if points.size:
            ax.plot(points[~on_front, 0], points[~on_front, 1], "o", ms=4, color="0.6",
                    label="trials")
            ax.plot(points[on_front, 0], points[on_front, 1], "o", ms=6, color="C3",
                    label="Pareto front (feasible)")
            if np.any(points[:, 1] > 0):
                ax.set_yscale("log")  # chattering spans decades between trials
        ax.set_xlabel("E1 [rad]")
        ax.set_ylabel("chattering [N m/s]")
        ax.set_title("Pareto front")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        paths["pareto_png"] = save_figure(fig, out / "pareto.png")
    return paths


def write_outputs(result: TuningResult, out: Path, *, scenario: Scenario, space: TuningSpace,
                  storage: str, pareto: bool, robust: int, figures: bool = True
                  ) -> dict[str, Path]:
    """Write summary.md, trials.csv and (with figures) history.png; the front for pareto."""
    trials = result.study.get_trials(deepcopy=False)
    names = list(space.ranges)
    paths = {
        "summary": atomic_write_text(out / "summary.md", summary_markdown(
            result, scenario, space, storage, pareto, robust)),
        "trials": atomic_write_text(out / "trials.csv", trials_csv(trials, names)),
    }
    if pareto:
        front = [t for t in result.front if t.state == TrialState.COMPLETE]
        paths["pareto"] = atomic_write_text(out / "pareto.csv", trials_csv(front, names))
        for t in front:
            tuned = TunedGains.from_values(result.best.controller, t.params,
                                           base=result.best.gains.to_dict(),
                                           provenance={"trial": t.number})
            write_gains(tuned, out / "pareto" / f"trial-{t.number}.toml")
    if figures:
        paths.update(_figures(result, out, pareto))
    return paths
