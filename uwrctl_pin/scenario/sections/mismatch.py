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

from ...legs.leg import Leg
from ...legs.perturb import moving_links, perturbed_leg
from ..spec import Scenario
from ..world import WorldSpec

__all__ = ["PerturbedInertia", "perturbed_scenario", "random_inertia_errors",
           "seeded_errors", "moving_links"]

#: World-section key of the perturbation (not a TOML section: it is added in code).
SECTION = "perturbed_inertia"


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


@dataclasses.dataclass(frozen=True)
class PerturbedInertia(WorldSpec):
    """A world spec replacing the plant's model by the leg with perturbed link inertias.

    The one way a plant mismatch is built: the sweep (``plant.mass.<link>``,
    ``plant.com.<link>.<axis>``, ``plant.inertia.<link>``, ``plant.payload``) and the tuner
    (``--robust``) both describe it in this vocabulary, the keys of
    :func:`~uwrctl_pin.legs.perturb.perturbed_leg`.

    Attributes:
        errors: Link name -> ``{"mass": dm, "com": (dx, dy, dz), "inertia": dI}``
            (mass and inertia relative, com in metres).
        label: Name of the perturbed plant (e.g. ``"plant-3"``).
        payload: A point mass at the foot [kg] (``perturbed_leg``'s payload).
    """

    errors: Mapping[str, Mapping[str, Any]]
    label: str = "perturbed"
    payload: float = 0.0
    section = SECTION

    def plant_leg(self, leg: Leg) -> tuple[Leg, list[str] | None, dict[str, Any]] | None:
        """The perturbed copy of the plant's model (all joints actuated)."""
        return perturbed_leg(leg, self.errors, name=f"{leg.name}-{self.label}",
                             payload=self.payload), None, {}

    def to_table(self) -> dict[str, Any]:
        """The errors by link (and the payload)."""
        table: dict[str, Any] = {"label": self.label,
                                 "errors": {k: dict(v) for k, v in self.errors.items()}}
        if self.payload:
            table["payload"] = self.payload
        return table


def perturbed_scenario(scenario: Scenario, errors: Mapping[str, Mapping[str, Any]],
                       label: str = "perturbed", payload: float = 0.0) -> Scenario:
    """``scenario`` on a plant whose link inertias carry ``errors`` (the controller unchanged).

    The perturbation is the world's first section, so a rig, water or contact section
    then acts on the perturbed plant.
    """
    world = {SECTION: PerturbedInertia(errors, label, payload), **scenario.world}
    return dataclasses.replace(scenario, world=world)
