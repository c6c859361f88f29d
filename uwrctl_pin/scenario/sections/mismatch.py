"""Perturbed plants for robustness checks: the controller keeps the nominal leg.

:func:`random_inertia_errors` draws, from one seed, a relative mass and rotational-inertia
error for every moving link (uniform in ``[-spread, spread]``; the centre of mass is kept);
:func:`perturbed_scenario` runs a scenario on the plant
:func:`~uwrctl_pin.legs.perturb.perturbed_leg` makes of them, by adding a
:class:`PerturbedInertia` world spec (it replaces the plant's
model, before any water or contact section adds its forces). Seeds come from
``numpy.random.SeedSequence(seed).spawn(count)``, so the same (seed, count) gives the same
plants in every process and every trial.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from ...legs.leg import Leg
from ...legs.perturb import perturbed_leg
from ..spec import Scenario
from ..world import WorldSpec

__all__ = ["PerturbedInertia", "moving_links", "perturbed_scenario", "random_inertia_errors",
           "seeded_errors"]

#: World-section key of the perturbation (not a TOML section: it is added in code).
SECTION = "perturbed_inertia"


def moving_links(leg: Leg) -> list[str]:
    """Names of the links that move with some joint of the leg (the perturbable bodies)."""
    model = leg.model
    return [frame.name for frame in model.frames
            if frame.type == pin.FrameType.BODY and frame.parentJoint > 0]


def random_inertia_errors(leg: Leg, rng: np.random.Generator, spread: float = 0.2
                          ) -> dict[str, dict[str, float]]:
    """Relative mass and inertia errors, uniform in [-spread, spread], for every moving link."""
    return {link: {"mass": float(rng.uniform(-spread, spread)),
                   "inertia": float(rng.uniform(-spread, spread))}
            for link in moving_links(leg)}


def seeded_errors(leg: Leg, count: int, seed: int, spread: float = 0.2
                  ) -> list[dict[str, dict[str, float]]]:
    """``count`` perturbations from ``SeedSequence(seed).spawn(count)`` (same in every process)."""
    children = np.random.SeedSequence(seed).spawn(count)
    return [random_inertia_errors(leg, np.random.default_rng(child), spread)
            for child in children]


@dataclasses.dataclass
class PerturbedInertia(WorldSpec):
    """A world spec replacing the plant's model by the leg with perturbed link inertias.

    Attributes:
        errors: Link name -> ``{"mass": dm, "inertia": dI}`` (relative), as
            :func:`~uwrctl_pin.legs.perturb.perturbed_leg` takes.
        label: Name of the perturbed plant (e.g. ``"plant-3"``).
    """

    errors: Mapping[str, Mapping[str, Any]]
    label: str = "perturbed"
    section = SECTION

    def plant_leg(self, leg: Leg) -> tuple[Leg, list[str] | None, dict[str, Any]] | None:
        """The perturbed copy of the plant's model (all joints actuated)."""
        return perturbed_leg(leg, self.errors, name=f"{leg.name}-{self.label}"), None, {}

    def to_table(self) -> dict[str, Any]:
        """The errors by link."""
        return {"label": self.label, "errors": {k: dict(v) for k, v in self.errors.items()}}


def perturbed_scenario(scenario: Scenario, errors: Mapping[str, Mapping[str, Any]],
                       label: str = "perturbed") -> Scenario:
    """``scenario`` on a plant whose link inertias carry ``errors`` (the controller unchanged)."""
    world = {SECTION: PerturbedInertia(errors, label), **scenario.world}
    return dataclasses.replace(scenario, world=world)
