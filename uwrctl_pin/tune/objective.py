"""How a tuning trial is scored: one gain set run on the scenario (or on K perturbed plants).

The cost of a run is the weighted sum of :mod:`~uwrctl_pin.tune.space`'s module
docstring, each term scaled by the default gains' value on the same scenario (the
:class:`Reference`). The constraints are ``bound_excess = max |e_i| / a_i(t) - 1 < 0``
(the envelope is kept) and ``torque_excess = max |tau_i| / effort_i - 1 <= 0`` (the
commanded torque stays inside the effort limits). While a run goes, :class:`RunningCost`
turns the simulator's ``monitor`` views into the same cost over the ticks so far (every
term is a rate or an RMS, so it is comparable at any time), which a pruner compares across
trials at the same tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..exceptions import ParameterError
from ..scenario.sections.mismatch import perturbed_scenario
from ..scenario.spec import Scenario, run_scenario
from ..sim.result import SimulationResult
from .gains import TunedGains

__all__ = ["Evaluation", "Reference", "RunScore", "RunningCost", "TERMS", "constrain",
           "constraints_of", "evaluate", "score_run"]

#: Cost terms and the metric each one scales.
TERMS: dict[str, str] = {"E1": "E1", "chattering": "chattering", "energy": "torque_energy"}


def constrain(trial: Any, bound: float, torque: float) -> None:
    """Give an Optuna trial its constraints (feasible when <= 0): bound and torque excess."""
    trial.set_constraint("bound", bound)
    trial.set_constraint("torque", torque)


def constraints_of(trial: Any) -> tuple[float, float]:
    """(bound excess, torque excess) of a finished Optuna trial (1, 1 when it set none)."""
    values = trial.constraints
    return float(values.get("bound", 1.0)), float(values.get("torque", 1.0))


@dataclass(frozen=True)
class Reference:
    """The default gains' scales of the cost terms on one scenario.

    Attributes:
        E1: RMS of ||e||_1 [rad].
        chattering: Torque total variation per second [N m/s].
        torque_energy: Integral of ||tau||^2 [N^2 m^2 s].
        duration: Length of the run these come from [s].
    """

    E1: float
    chattering: float
    torque_energy: float
    duration: float

    @classmethod
    def of(cls, result: SimulationResult) -> Reference:
        """The scales of a finished run."""
        m = result.metrics
        return cls(float(m["E1"]), float(m["chattering"]), float(m["torque_energy"]),
                   float(result.dt * max(1, len(result.t))))

    def scale(self, term: str) -> float:
        """The divisor of a cost term (1 where the default's value is 0)."""
        value = {"E1": self.E1, "chattering": self.chattering,
                 "energy": self.torque_energy / self.duration}[term]
        return value if value > 0 and math.isfinite(value) else 1.0

    def to_dict(self) -> dict[str, float]:
        """JSON-ready mapping."""
        return {"E1": self.E1, "chattering": self.chattering,
                "torque_energy": self.torque_energy, "duration": self.duration}


@dataclass(frozen=True)
class RunScore:
    """One run's metrics, cost and constraints.

    Attributes:
        metrics: E1, E2, T0, chattering, torque_energy, max_abs_tau, min_margin,
            saturation (fraction of ticks above an effort limit), completed.
        cost: The weighted cost (dimensionless).
        constraints: (bound_excess, torque_excess); feasible when both are <= 0 and the
            bound excess < 0.
        lost: Why the run lost tracking (its ``tracking_lost`` event), or "".
    """

    metrics: dict[str, Any]
    cost: float
    constraints: tuple[float, float]
    lost: str = ""

    @property
    def feasible(self) -> bool:
        """Bound kept, torque inside the limits, run completed."""
        bound, torque = self.constraints
        return not self.lost and bound < 0 and torque <= 0


def _weighted(weights: dict[str, float], reference: Reference, E1: float, chattering: float,
              power: float, saturation: float) -> float:
    return (weights["E1"] * E1 / reference.scale("E1")
            + weights["chattering"] * chattering / reference.scale("chattering")
            + weights["energy"] * power / reference.scale("energy")
            + weights["saturation"] * saturation)


def score_run(result: SimulationResult, reference: Reference, weights: dict[str, float],
              effort: np.ndarray) -> RunScore:
    """Score a finished run against the reference scales."""
    m = result.metrics
    tau = result.tau
    ratio = np.abs(tau) / np.asarray(effort, dtype=float)
    saturation = float(np.mean(np.any(ratio > 1.0, axis=1))) if len(tau) else 0.0
    duration = result.dt * max(1, len(result.t))
    metrics = {key: float(m[key]) for key in ("E1", "E2", "T0", "chattering", "torque_energy",
                                              "max_abs_tau", "min_margin")}
    metrics.update(saturation=saturation, completed=bool(m["completed"]))
    cost = _weighted(weights, reference, metrics["E1"], metrics["chattering"],
                     metrics["torque_energy"] / duration, saturation)
    lost = "" if m["completed"] else next(
        (e.detail for e in result.events_of("tracking_lost")), "run ended early")
    torque_excess = float(np.max(ratio)) - 1.0 if len(tau) else 0.0
    return RunScore(metrics, float(cost), (-metrics["min_margin"], torque_excess), lost)


class RunningCost:
    """The cost over the ticks logged so far, updated incrementally from ``monitor`` views.

    Args:
        reference: The default gains' scales.
        weights: Cost weights.
        effort: Effort limit per joint [N m].
        dt: Control period [s].
    """

    def __init__(self, reference: Reference, weights: dict[str, float], effort: np.ndarray,
                 dt: float) -> None:
        self.reference, self.weights, self.dt = reference, weights, float(dt)
        self.effort = np.asarray(effort, dtype=float)
        self.ticks = 0
        self._sum_E2 = self._variation = self._energy = 0.0
        self._saturated = 0
        self._last_tau: np.ndarray | None = None

    def update(self, ticks: int, e: np.ndarray, tau: np.ndarray) -> float:
        """Fold in the rows logged since the last call; return the running cost."""
        new_e, new_tau = e[self.ticks:ticks], tau[self.ticks:ticks]
        if len(new_e):
            E = np.abs(new_e).sum(axis=1)
            self._sum_E2 += float(E @ E)
            chain = new_tau if self._last_tau is None else np.vstack([self._last_tau, new_tau])
            self._variation += float(np.abs(np.diff(chain, axis=0)).sum())
            self._energy += self.dt * float(np.einsum("ij,ij->", new_tau, new_tau))
            self._saturated += int(np.count_nonzero(np.any(np.abs(new_tau) > self.effort, axis=1)))
            self._last_tau = new_tau[-1].copy()
            self.ticks = ticks
        n = max(1, self.ticks)
        span = n * self.dt
        return _weighted(self.weights, self.reference, math.sqrt(self._sum_E2 / n),
                         self._variation / span, self._energy / span, self._saturated / n)


@dataclass
class Evaluation:
    """A gain set scored on every plant of a trial.

    Attributes:
        scores: One :class:`RunScore` per plant (the nominal one first when not robust).
        cost: Mean cost over the plants.
        metrics: Means over the plants (max for max_abs_tau and saturation, min for
            min_margin, all for completed).
        constraints: Worst over the plants.
    """

    scores: list[RunScore]
    cost: float = field(init=False)
    metrics: dict[str, Any] = field(init=False)
    constraints: tuple[float, float] = field(init=False)

    def __post_init__(self) -> None:
        scores = self.scores
        self.cost = float(np.mean([s.cost for s in scores]))
        metrics: dict[str, Any] = {}
        for key in scores[0].metrics:
            values = [s.metrics[key] for s in scores]
            if key == "completed":
                metrics[key] = all(values)
            elif key in ("max_abs_tau", "saturation"):
                metrics[key] = float(max(values))
            elif key == "min_margin":
                metrics[key] = float(min(values))
            else:
                metrics[key] = float(np.mean(values))
        self.metrics = metrics
        self.constraints = (max(s.constraints[0] for s in scores),
                            max(s.constraints[1] for s in scores))

    @property
    def feasible(self) -> bool:
        """Feasible on every plant."""
        return all(s.feasible for s in self.scores)

    @property
    def lost(self) -> str:
        """The first plant's tracking-loss message, or ""."""
        return next((f"plant {i}: {s.lost}" if len(self.scores) > 1 else s.lost
                     for i, s in enumerate(self.scores) if s.lost), "")


#: ``watch(plant_index, running_cost, ticks, steps)``: may raise to stop the run.
Watch = Callable[[int, float, int, int], None]


def evaluate(scenario: Scenario, tuned: TunedGains, reference: Reference,
             weights: dict[str, float], plants: Sequence[dict] | None = None,
             watch: Watch | None = None, stop_on_loss: bool = True) -> Evaluation:
    """Run ``tuned`` on the scenario (or on each perturbed plant) and score it.

    Args:
        scenario: The nominal scenario.
        tuned: The gain set (its controller is the one run).
        reference: The default gains' scales.
        weights: Cost weights.
        plants: Link-inertia errors of perturbed plants (robust evaluation); None or empty:
            the scenario's own plant.
        watch: Called with the running cost about 100 times per run.
        stop_on_loss: Skip the remaining plants once one loses tracking.
    """
    run = tuned.apply(scenario)
    leg = scenario.build_leg()
    effort = leg.effort_limit
    if len(effort) != leg.p:
        raise ParameterError(f"leg '{leg.name}' has {len(effort)} effort limits for p = {leg.p}")
    variants = [run] if not plants else [
        perturbed_scenario(run, errors, label=f"plant-{i}") for i, errors in enumerate(plants)]
    scores: list[RunScore] = []
    for index, variant in enumerate(variants):
        monitor = None
        if watch is not None:
            running = RunningCost(reference, weights, effort, scenario.settings.dt)
            steps = scenario.settings.steps

            def monitor(ticks, e, tau, index=index, running=running, steps=steps):
                watch(index, running.update(ticks, e, tau), ticks, steps)

        result = run_scenario(variant, controller=tuned.controller, monitor=monitor)
        scores.append(score_run(result, reference, weights, effort))
        if stop_on_loss and scores[-1].lost:
            break
    return Evaluation(scores)
