# ruff: noqa: F405 - __all__ lists names resolved by __getattr__ from ._api
"""uwrctl_pin: prescribed-performance fault-tolerant sliding-mode control of robot legs.

Implements the paper "Adaptive Interval Type-2 Fuzzy Fixed-time Control for Underwater
Walking Robot with Error Constraints and Actuator Faults Using Prescribed Performance
Terminal Sliding-mode Surfaces" on any leg Pinocchio can load from a URDF.
"""

import importlib
from typing import TYPE_CHECKING

from . import exceptions as _exceptions

if TYPE_CHECKING:
    from ._api import *  # noqa: F403 - the names of __all__, for type checkers

__version__ = "0.1.0"

__all__ = [
    "AFTSMC",
    "AFTSMCGains",
    "ASMC",
    "ASMCGains",
    "ActuatorFault",
    "CONTROLLERS",
    "CallableDisturbance",
    "CallableReference",
    "ConstantPerformance",
    "ConstantReference",
    "Controller",
    "Event",
    "ExponentialPerformance",
    "IT2FNN",
    "IntegralGains",
    "IntegralPPTSMC",
    "NoDisturbance",
    "NonsingularGains",
    "NonsingularPPTSMC",
    "PerformanceFunction",
    "ProportionalDisturbance",
    "Scenario",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "SteadyStateWindow",
    "compute_metrics",
    "default_centres",
    "generic_scenario",
    "integral_surface_step",
    "load_scenario",
    "make_controller",
    "ppt_surface",
    "run_scenario",
    "scenario_names",
    "sig",
    "sigma",
    "simulate",
    "BoundViolationError",
    "EXAMPLE_ROBOTS",
    "InputError",
    "JointSelectionError",
    "Leg",
    "NonFiniteError",
    "OptionalDependencyError",
    "PAPER_GRAVITY",
    "ParameterError",
    "ScenarioError",
    "ShapeError",
    "SimulationError",
    "URDFError",
    "UwrctlError",
    "bundled_leg",
    "bundled_urdf",
    "example_robot_data_share",
    "example_robot_leg",
    "load_leg",
    "paper_leg",
    "read_urdf",
    "serial_chain_urdf",
    "serial_leg",
]


#: Subpackages and modules reachable as attributes before they are imported.
_SUBMODULES = frozenset({"legs", "control", "sim", "study", "viewer", "cli", "exceptions",
                         "files", "interrupts"})


def __getattr__(name: str):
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
