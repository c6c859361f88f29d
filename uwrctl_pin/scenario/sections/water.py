"""The ``[water]`` section of a scenario: the medium around the plant (sim/water).

```toml
[water]
preset = "seawater"          # or density = 1025.0 [kg/m^3]; "fresh" 998, "none" 0
current = [0.3, 0.0, 0.0]    # m/s, world frame; or a Gauss-Markov table:
# current = { mean = [0.3, 0, 0], min = [0.1, 0, 0], max = [0.5, 0, 0], mu = 0.2,
#             noise = 0.01, seed = 0 }
nominal = "dry"              # the controller's model: "dry" (default) or "buoyancy"

[water.links.link1]          # overrides of the geometry's values (all optional)
volume = 7e-4                # m^3
centre = [0.5, 0.0, 0.0]     # m, link frame
added_mass = [0, 0.7, 0.7, 0, 0.06, 0.06]  # kg, kg m^2 about the centre, link axes
added_mass_coefficient = 1.0
drag_coefficient = 1.2
axial_drag_coefficient = 0.82
drag_area = 0.03             # m^2, an isotropic element at the centre
linear_damping = 0.0         # N s/m
lift_slope = 0.0             # 1/rad, a flat box's plate lift (0: none; default Helmbold's)
```

The section only parses and wires: physics is :mod:`uwrctl_pin.effects.water`.
"""

from __future__ import annotations

import dataclasses
import numbers
from enum import StrEnum
from typing import Any

from ...effects.water import (
    DENSITY_PRESETS,
    ConstantCurrent,
    Current,
    GaussMarkovCurrent,
    LinkOverride,
    Water,
    WaterEffect,
    buoyant_nominal_leg,
)
from ...exceptions import ParameterError, ScenarioError, UwrctlError
from ...legs.leg import Leg
from ...plants.effect import PlantEffect
from ..tables import check_keys
from ..world import WorldSpec

__all__ = ["WaterSpec", "parse_water", "NominalModel", "NOMINAL_MODELS"]

#: The controller's nominal model in water: the dry leg, or the leg knowing the buoyancy.
class NominalModel(StrEnum):
    """The controller's nominal model in water."""

    DRY = "dry"  # the dry leg: the IT2FNN learns the water
    BUOYANCY = "buoyancy"  # the leg knowing its buoyancy (gravity minus buoyancy)


NOMINAL_MODELS = tuple(NominalModel)
_KEYS = {"preset", "density", "current", "nominal", "links"}
_CURRENT_KEYS = {"mean", "min", "max", "mu", "noise", "seed"}
_LINK_KEYS = {f.name for f in dataclasses.fields(LinkOverride)}


@dataclasses.dataclass(frozen=True)
class WaterSpec(WorldSpec):
    """A validated ``[water]`` section."""

    water: Water = dataclasses.field(default_factory=Water)
    preset: str | None = None
    nominal: str = "dry"
    links: dict[str, LinkOverride] = dataclasses.field(default_factory=dict)
    source: str = ""
    section = "water"

    def effects(self, leg: Leg, nominal: Leg | None = None) -> list[PlantEffect]:
        """The water effect on the plant (none for density 0)."""
        if not self.water.wet:
            return []
        try:
            effect = WaterEffect(self.water, overrides=self.links)
            from ...effects.water import hydrodynamics_from_geometry

            effect.records = hydrodynamics_from_geometry(leg.model, leg.collision_model,
                                                         self.links)
        except ParameterError as exc:
            raise ScenarioError(f"{self.source}: [water]: {exc}") from None
        return [effect]

    def controller_leg(self, leg: Leg) -> Leg | None:
        """The controller's nominal leg: None (dry) or the buoyancy-aware one."""
        if self.nominal != "buoyancy" or not self.water.wet:
            return None
        try:
            return buoyant_nominal_leg(leg, self.water.density, overrides=self.links)
        except ParameterError as exc:
            raise ScenarioError(f"{self.source}: [water] nominal = \"buoyancy\": {exc}") \
                from None

    def to_table(self) -> dict[str, Any]:
        """The section as TOML (preset kept when one was given)."""
        table: dict[str, Any] = {}
        if self.preset is not None:
            table["preset"] = self.preset
        else:
            table["density"] = self.water.density
        table.update(self.water.current.to_table())
        table["nominal"] = self.nominal
        if self.links:
            table["links"] = {name: o.to_table() for name, o in self.links.items()}
        return table


def _current(value: Any, source: str) -> Current:
    if isinstance(value, dict):
        check_keys(value, _CURRENT_KEYS, "water.current", source, allowed_label="allowed")
        return GaussMarkovCurrent(mean=value.get("mean", (0.0, 0.0, 0.0)),
                                  minimum=value.get("min"), maximum=value.get("max"),
                                  mu=value.get("mu", 0.0), noise=value.get("noise", 0.0),
                                  seed=value.get("seed", 0))
    if not isinstance(value, list) or not all(
            isinstance(x, numbers.Real) and not isinstance(x, bool) for x in value):
        raise ScenarioError(f"{source}: 'water.current' must be 3 numbers [m/s] (x, y, z) or "
                            f"a Gauss-Markov table, got {value!r}")
    return ConstantCurrent(value)


def parse_water(table: dict[str, Any], source: str) -> WaterSpec:
    """Validate a ``[water]`` table (every bad key or value named)."""
    check_keys(table, _KEYS, "water", source)
    preset = table.get("preset")
    try:
        if preset is not None:
            if "density" in table:
                raise ScenarioError(f"{source}: give 'water.preset' or 'water.density', "
                                    f"not both")
            if preset not in DENSITY_PRESETS:
                raise ScenarioError(f"{source}: 'water.preset' must be one of "
                                    f"{', '.join(DENSITY_PRESETS)}, got {preset!r}")
            density = DENSITY_PRESETS[preset]
        else:
            density = table.get("density", DENSITY_PRESETS["seawater"])
            if isinstance(density, bool) or not isinstance(density, numbers.Real) \
                    or density < 0:
                raise ScenarioError(f"{source}: 'water.density' must be a number >= 0 "
                                    f"[kg/m^3], got {density!r}")
        current = _current(table.get("current", [0.0, 0.0, 0.0]), source)
        water = Water(float(density), current)
        nominal = table.get("nominal", "dry")
        if nominal not in NOMINAL_MODELS:
            raise ScenarioError(f"{source}: 'water.nominal' must be one of "
                                f"{', '.join(NOMINAL_MODELS)}, got {nominal!r}")
        links_table = table.get("links", {})
        if not isinstance(links_table, dict):
            raise ScenarioError(f"{source}: 'water.links' must hold [water.links.<link>] "
                                f"tables")
        links = {}
        for name, values in links_table.items():
            if not isinstance(values, dict):
                raise ScenarioError(f"{source}: [water.links.{name}] must be a table")
            check_keys(values, _LINK_KEYS, f"water.links.{name}", source,
                       allowed_label="allowed")
            links[name] = LinkOverride(**values).check(name)
    except ScenarioError:
        raise
    except UwrctlError as exc:
        raise ScenarioError(f"{source}: [water]: {exc}") from None
    return WaterSpec(water=water, preset=preset, nominal=nominal, links=links, source=source)
