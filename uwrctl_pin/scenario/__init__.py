"""Scenarios: a run as data (a frozen object, TOML one serialization of it) and its world.

* :mod:`.spec`: :class:`Scenario`, loading, TOML, :func:`run_scenario`;
* :mod:`.world`: the world-section contract (:class:`WorldSpec`) and its one registry;
* :mod:`.sections`: the sections (water, walking, plant, plant mismatch);
* :mod:`.generic`: the default run for any leg;
* :mod:`.robot_walk`: a whole robot's walk (:class:`RobotWalkScenario`,
  :func:`run_robot_walk`, :func:`prepare_walk` for a robot stack);
* ``bundled/``: the bundled scenario files.

Imports legs, control, plants, effects, sim and walking; never results, sweep, tune, viewer
or cli. See ``docs/design.md``.
"""

from .generic import posture_of
from .registry import register_section, section_names
from .robot_walk import RobotWalkScenario, load_robot_scenario, prepare_walk, run_robot_walk
from .sections.mismatch import PerturbedInertia, perturbed_scenario
from .sections.plant import PlantSpec
from .sections.walking import ContactSpec, GaitSpec, RigSpec
from .sections.water import WaterSpec
from .spec import (
    Scenario,
    generic_scenario,
    leg_from_spec,
    load_scenario,
    parse_scenario,
    run_scenario,
    scenario_names,
)
from .world import WorldSpec

__all__ = [
    "ContactSpec",
    "GaitSpec",
    "PerturbedInertia",
    "PlantSpec",
    "RigSpec",
    "WaterSpec",
    "perturbed_scenario",
    "Scenario",
    "WorldSpec",
    "generic_scenario",
    "leg_from_spec",
    "load_scenario",
    "parse_scenario",
    "posture_of",
    "register_section",
    "RobotWalkScenario",
    "load_robot_scenario",
    "prepare_walk",
    "run_robot_walk",
    "run_scenario",
    "scenario_names",
    "section_names",
]
