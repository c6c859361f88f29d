"""What a tuning study found: :class:`TuningResult` (shared by the study and its report)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from optuna import Study
from optuna.trial import FrozenTrial

from .gains import TunedGains
from .objective import Evaluation

__all__ = ["TuningResult"]


@dataclass
class TuningResult:
    """What :func:`tune` found and wrote.

    Attributes:
        study: The Optuna study (loaded from its storage).
        best: The chosen gains (for ``pareto``, the front's member of lowest cost).
        best_trial: Its trial.
        defaults: The default gains' evaluation on the scenario (and the plants if robust).
        tuned: The chosen gains' evaluation on the same.
        front: The feasible Pareto front (``pareto``), by trial.
        paths: Files written, by kind.
        defaults_nominal, tuned_nominal: With ``robust``, the same two on the nominal plant
            (``defaults`` and ``tuned`` are then over the perturbed plants).
        base: The default gains (the scenario's, with the space's fixed values).
    """

    study: Study
    best: TunedGains
    best_trial: FrozenTrial
    defaults: Evaluation
    tuned: Evaluation
    front: list[FrozenTrial] = field(default_factory=list)
    paths: dict[str, Path] = field(default_factory=dict)
    defaults_nominal: Evaluation | None = None
    tuned_nominal: Evaluation | None = None
    base: dict[str, float] = field(default_factory=dict)
