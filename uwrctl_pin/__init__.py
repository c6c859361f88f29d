# ruff: noqa: F405 - __all__ lists names resolved by __getattr__ from ._api
"""uwrctl_pin: prescribed-performance fault-tolerant sliding-mode control of robot legs.

Implements the paper "Adaptive Interval Type-2 Fuzzy Fixed-time Control for Underwater
Walking Robot with Error Constraints and Actuator Faults Using Prescribed Performance
Terminal Sliding-mode Surfaces" on any leg Pinocchio can load from a URDF or a model.

This namespace holds what a user of the library needs: legs and their loaders, the
controllers with their gains, performance functions, the IT2FNN, references, faults,
disturbances, plants, the simulator, scenarios, metrics and the errors. Everything else
lives in the rooms (``uwrctl_pin.legs``, ``.control``, ``.sim``, ``.study``, ``.viewer``,
``.cli``), each with its own ``__all__``; see ``docs/design.md``.
"""

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

from . import exceptions as _exceptions

if TYPE_CHECKING:
    from ._api import *  # noqa: F403 - the names of __all__, for type checkers

try:  # the one version source is pyproject.toml, read from the installed metadata
    __version__ = version("uwrctl_pin")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "FootFrameError",
    "GaitError",
    "GaitParameters",
    "GaitReference",
    "StepGait",
    "WorkspaceError",
    # legs
    "EXAMPLE_ROBOTS",
    "InertiaPerturbation",
    "Leg",
    "PAPER_GRAVITY",
    "bundled_leg",
    "bundled_urdf",
    "example_robot_leg",
    "load_leg",
    "paper_leg",
    "perturbed_leg",
    "read_urdf",
    "serial_chain_urdf",
    "serial_leg",
    # control
    "AFTSMC",
    "AFTSMCGains",
    "ASMC",
    "ASMCGains",
    "CONTROLLERS",
    "ConstantPerformance",
    "Controller",
    "ExponentialPerformance",
    "Gains",
    "IT2FNN",
    "IntegralGains",
    "IntegralPPTSMC",
    "NonsingularGains",
    "NonsingularPPTSMC",
    "PerformanceFunction",
    "make_controller",
    # sim
    "ActuatorFault",
    "CallableDisturbance",
    "CallableReference",
    "ConstantReference",
    "Disturbance",
    "Event",
    "JointDamping",
    "NoDisturbance",
    "PinocchioPlant",
    "Plant",
    "PlantEffect",
    "ProportionalDisturbance",
    "Reference",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "SteadyStateWindow",
    "compute_metrics",
    "simulate",
    # study
    "Scenario",
    "generic_scenario",
    "load_scenario",
    "posture_of",
    "run_scenario",
    "scenario_names",
    # errors
    "BoundViolationError",
    "InputError",
    "InterfaceError",
    "JointSelectionError",
    "LifecycleError",
    "FootContact",
    "MujocoPlant",
    "NonFiniteError",
    "OptionalDependencyError",
    "ParameterError",
    "ScenarioError",
    "ShapeError",
    "SimulationError",
    "Engine",
    "EngineUnavailableError",
    "URDFError",
    "UwrctlError",
    "TunedGains",
    "load_gains",
    "load_tuned",
    "ComputedTorquePD",
    "Water",
    "WaterEffect",
    "water_preset",
    "working_range_rules",
]


#: Subpackages and modules reachable as attributes before they are imported.
_SUBMODULES = frozenset({"legs", "control", "sim", "study", "gait", "adapters", "viewer", "cli",
                         "exceptions", "files", "interrupts", "limits"})


def __getattr__(name: str) -> Any:
    """Import a public name on first use (PEP 562); errors come from the light module."""
    if name in _exceptions.__all__:
        return getattr(_exceptions, name)
    if name in __all__:
        from . import _api

        value = getattr(_api, name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
