"""``--water`` and ``--current`` for ``uwrctl run`` and ``uwrctl info``."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from ..effects.water import DENSITY_PRESETS, ConstantCurrent, Water, hydrodynamics_from_geometry
from ..effects.water.bodies import hydrodynamics_table
from ..exceptions import ScenarioError
from ..legs.leg import Leg
from ..scenario.sections.water import WaterSpec
from ..scenario.spec import Scenario

__all__ = ["add_water_options", "apply_water_options", "add_water_info_options",
           "print_water_info", "parse_current", "current_vector"]


def current_vector(text: str) -> tuple[float, float, float]:
    """'VX[,VY[,VZ]]' [m/s] (one number: along x), else a UsageError naming the text."""
    from .usage import UsageError

    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"--current: cannot read {text!r}; give VX or VX,VY,VZ in m/s") \
            from None
    if not 1 <= len(values) <= 3 or not all(np.isfinite(values)):
        raise UsageError(f"--current: give one to three finite numbers [m/s], got {text!r}")
    values += [0.0] * (3 - len(values))
    return (values[0], values[1], values[2])


def parse_current(text: str) -> list[float]:
    """'X,Y,Z' [m/s] as three floats, else a ScenarioError naming the text."""
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ScenarioError(f"--current must be X,Y,Z in m/s, got {text!r}") from None
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ScenarioError(f"--current needs 3 finite components X,Y,Z [m/s], got "
                            f"{len(values)} ({text!r})")
    return values


def add_water_options(parser: argparse.ArgumentParser) -> None:
    """``--water PRESET`` and ``--current X,Y,Z`` of ``uwrctl run``."""
    group = parser.add_argument_group("water (docs/underwater.md)")
    group.add_argument("--water", choices=list(DENSITY_PRESETS),
                       help="put the plant in water (seawater 1025, fresh 998 kg/m^3) or "
                       "take it out (none); the controller keeps its dry model")
    group.add_argument("--current", metavar="X,Y,Z",
                       help="constant water current [m/s], world frame (implies --water "
                       "seawater unless the scenario or --water says otherwise)")


def apply_water_options(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """The scenario with its ``[water]`` section replaced as the options say."""
    preset, current = getattr(args, "water", None), getattr(args, "current", None)
    if preset is None and current is None:
        return scenario
    world = dict(scenario.world)
    old = world.get("water")
    if preset == "none":
        if current is not None:
            raise ScenarioError("--current needs water: not with --water none")
        world.pop("water", None)
        return dataclasses.replace(scenario, world=world)
    if preset is not None:
        density = DENSITY_PRESETS[preset]
    else:
        density = old.water.density if isinstance(old, WaterSpec) else DENSITY_PRESETS[
            "seawater"]
        preset = old.preset if isinstance(old, WaterSpec) else "seawater"
    flow = ConstantCurrent(parse_current(current)) if current is not None else (
        old.water.current if isinstance(old, WaterSpec) else ConstantCurrent())
    spec = WaterSpec(water=Water(density, flow), preset=preset,
                     nominal=old.nominal if isinstance(old, WaterSpec) else "dry",
                     links=old.links if isinstance(old, WaterSpec) else {},
                     source=old.source if isinstance(old, WaterSpec) else "--water")
    world["water"] = spec
    return dataclasses.replace(scenario, world=world)


def add_water_info_options(parser: argparse.ArgumentParser) -> None:
    """``--water PRESET`` of ``uwrctl info``."""
    parser.add_argument("--water", choices=[p for p in DENSITY_PRESETS if p != "none"],
                        help="also list each link's volume, buoyancy, added mass and drag "
                        "in this water, and where each value came from")


def print_water_info(args: argparse.Namespace, leg: Leg) -> None:
    """Print the leg's water table when ``--water`` was given."""
    preset = getattr(args, "water", None)
    if preset is None:
        return
    records = hydrodynamics_from_geometry(leg.model, leg.collision_model)
    print(hydrodynamics_table(records, DENSITY_PRESETS[preset],
                              float(np.linalg.norm(leg.gravity))))
