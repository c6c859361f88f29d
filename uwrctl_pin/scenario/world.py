"""A scenario's world: the TOML sections that shape the plant and the reference.

The controller always gets the nominal leg; the world is what it does not know. Each world
section of a scenario file (``[water]``, ``[contact]``, ``[rig]``, ``[gait]``, ``[plant]``,
...) has one parser, listed in :data:`uwrctl_pin.scenario.registry.SECTIONS`, that
validates its table (naming the bad key) and returns a :class:`WorldSpec`. When a scenario
runs, :func:`build_plant` asks every spec for its part:

1. ``plant_leg(leg)``: a spec may replace the plant's model (a rig adds a passive slider);
2. ``effects(plant_leg)``: forces of the world (water, seabed contact);
3. ``make_plant(plant_leg, effects, settings, actuated)``: one spec may build the plant
   itself (another engine, e.g. MuJoCo); otherwise Pinocchio RK4 integrates it;
4. ``reference(leg, reference)``: a spec may replace the joint reference (a gait);
5. ``hardware(leg)``: what stands between the controller and the plant (``[sensors]``,
   ``[estimator]``, ``[actuators]``): keyword arguments of
   :func:`~uwrctl_pin.sim.simulator.simulate` (:func:`world_hardware`).

A later whole robot reuses the same sections on its own plant.
"""

from __future__ import annotations

from typing import Any

from ..legs.leg import Leg
from ..plants.base import Plant
from ..plants.effect import PlantEffect
from ..plants.pinocchio import PinocchioPlant
from ..sim.references import Reference

__all__ = ["WorldSpec", "bind_world", "build_plant", "world_reference", "world_to_toml",
           "world_metrics", "world_controller_leg", "world_hardware"]


class WorldSpec:
    """One validated world section. Override the hooks the section needs.

    A section is a frozen dataclass: what it builds for a leg (a gait's IK reference, a
    rig's derived load) is computed from the leg when asked, or kept in a bounded cache of
    its module keyed by the (hashable) section and the leg, never on the section itself.
    """

    #: TOML section name.
    section: str = ""

    def plant_leg(self, leg: Leg) -> tuple[Leg, list[str] | None, dict[str, Any]] | None:
        """(plant leg, actuated joint names, PinocchioPlant keyword args) or None (no change)."""
        return None

    def effects(self, leg: Leg, nominal: Leg | None = None) -> list[PlantEffect]:
        """Effects this section adds to the plant whose model is ``leg``.

        ``nominal``: the scenario's own leg (before any section replaced the plant's model,
        e.g. with a rig's slider), for sections that size their effect from it.
        """
        return []

    def make_plant(self, leg: Leg, effects: list[PlantEffect], settings: Any,
                   actuated: list[str] | None, plant_options: dict[str, Any]) -> Plant | None:
        """Build the plant itself (another engine), or None to leave it to Pinocchio RK4."""
        return None

    def reference(self, leg: Leg, reference: Reference) -> Reference | None:
        """A joint reference replacing the scenario's, or None."""
        return None

    def controller_leg(self, leg: Leg) -> Leg | None:
        """The controller's nominal leg replacing the dry one (e.g. knowing buoyancy), or None."""
        return None

    def hardware(self, leg: Leg) -> dict[str, Any]:
        """``sensors``, ``estimator`` or ``actuators`` of the run on ``leg`` (default none)."""
        return {}

    def to_table(self) -> dict[str, Any]:
        """The section as a TOML table (round trip)."""
        return {}

    def bind(self, world: dict[str, WorldSpec]) -> WorldSpec:
        """This section having seen the others once all are parsed (a contact reads the gait).

        Returns the section itself, or a new one (``dataclasses.replace``): sections are
        frozen.
        """
        return self

    def metrics(self, result: Any) -> dict[str, Any]:
        """Metrics this section adds to a finished run's ``result.metrics``."""
        return {}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description, stored in the result's info."""
        return {"section": self.section, **self.to_table()}


def bind_world(world: dict[str, WorldSpec]) -> dict[str, WorldSpec]:
    """The sections after each has seen the others (:meth:`WorldSpec.bind`), in order.

    One pass per section: a section bound in one pass sees the others as the previous pass
    bound them, so a chain (the contact reads the rig, which reads the gait) ends bound.
    """
    for _ in range(max(1, len(world))):
        world = {name: spec.bind(world) for name, spec in world.items()}
    return world


def build_plant(world: dict[str, WorldSpec], leg: Leg, settings: Any) -> Plant | None:
    """The plant of a scenario's world, or None when the world is empty (RK4 on the leg)."""
    if not world:
        return None
    plant_leg, actuated, options = leg, None, {}
    for spec in world.values():
        replaced = spec.plant_leg(plant_leg)
        if replaced is not None:
            plant_leg, actuated, extra = replaced
            options.update(extra)
    effects: list[PlantEffect] = []
    for spec in world.values():
        effects.extend(spec.effects(plant_leg, leg))
    for spec in world.values():
        plant = spec.make_plant(plant_leg, effects, settings, actuated, options)
        if plant is not None:
            return plant
    return PinocchioPlant(plant_leg, effects=effects, substeps=settings.substeps,
                          actuated=actuated, **options)


def world_reference(world: dict[str, WorldSpec], leg: Leg,
                    reference: Reference) -> Reference:
    """The joint reference after the world's sections (a gait) had their say."""
    for spec in world.values():
        replaced = spec.reference(leg, reference)
        if replaced is not None:
            reference = replaced
    return reference


def world_metrics(world: dict[str, WorldSpec], result: Any) -> dict[str, Any]:
    """The metrics the world's sections add to a finished run (walking: foot tracking)."""
    out: dict[str, Any] = {}
    for spec in world.values():
        out.update(spec.metrics(result))
    return out


def world_hardware(world: dict[str, WorldSpec], leg: Leg) -> dict[str, Any]:
    """The run's sensors, estimator and actuators from the world's sections (none: {})."""
    out: dict[str, Any] = {}
    for spec in world.values():
        out.update(spec.hardware(leg))
    return out


def world_controller_leg(world: dict[str, WorldSpec], leg: Leg) -> Leg:
    """The controller's nominal leg after the world's sections had their say (default: leg)."""
    for spec in world.values():
        replaced = spec.controller_leg(leg)
        if replaced is not None:
            leg = replaced
    return leg


def world_to_toml(world: dict[str, WorldSpec]) -> dict[str, dict[str, Any]]:
    """Section name -> TOML table, for ``Scenario.to_toml`` (a nested table: "name.key")."""
    out: dict[str, dict[str, Any]] = {}
    for name, spec in world.items():
        _flatten(name, spec.to_table(), out)
    return out


def _flatten(name: str, table: dict[str, Any], out: dict[str, dict[str, Any]]) -> None:
    out[name] = {key: value for key, value in table.items() if not isinstance(value, dict)}
    for key, value in table.items():
        if isinstance(value, dict):
            _flatten(f"{name}.{key}", value, out)
