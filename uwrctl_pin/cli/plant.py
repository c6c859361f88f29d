"""``uwrctl run ... --plant pinocchio|mujoco``: the engine that integrates the leg."""

from __future__ import annotations

import argparse
import dataclasses

from ..scenario.sections.plant import ENGINES, PlantSpec
from ..scenario.spec import Scenario

__all__ = ["add_plant_options", "apply_plant_options"]


def add_plant_options(parser: argparse.ArgumentParser) -> None:
    """Options choosing the plant's engine and integrator (docs/plants.md)."""
    group = parser.add_argument_group("plant (docs/plants.md)")
    group.add_argument("--plant", choices=sorted(ENGINES),
                       help="engine integrating the leg (default: the scenario's [plant], "
                       "else pinocchio)")
    group.add_argument("--integrator", choices=sorted({i for v in ENGINES.values() for i in v}),
                       help="the engine's integrator (default rk4)")
    group.add_argument("--plant-timestep", type=float, metavar="S",
                       help="engine step [s], dividing the control period")


def apply_plant_options(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """The scenario with its ``[plant]`` section set from --plant/--integrator/--plant-timestep.

    Raises:
        ParameterError: An integrator the engine lacks, or a timestep that does not divide dt.
    """
    engine = getattr(args, "plant", None)
    integrator = getattr(args, "integrator", None)
    timestep = getattr(args, "plant_timestep", None)
    if engine is None and integrator is None and timestep is None:
        return scenario
    current = scenario.world.get("plant")
    if not isinstance(current, PlantSpec):
        current = PlantSpec()
    engine = engine or current.engine
    same_engine = engine == current.engine
    spec = PlantSpec(
        engine=engine,
        integrator=integrator or (current.integrator if same_engine else None),
        timestep=timestep if timestep is not None else current.timestep,
        joint_dynamics=current.joint_dynamics,
        joint_limits=current.joint_limits if engine == "mujoco" else False,
        seabed=current.seabed if engine == "mujoco" else None,
        foot=current.foot if engine == "mujoco" else None,
        replace_effects=current.replace_effects)
    spec.substeps(scenario.settings)  # a timestep that does not divide dt fails here
    return dataclasses.replace(scenario, world={**scenario.world, "plant": spec})
