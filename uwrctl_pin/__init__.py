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

# First of all: the ``uwrctl`` command's signals while it imports (uwrctl_pin.interrupts).
from . import interrupts as _interrupts

_interrupts.hold_early_signals()

import importlib  # noqa: E402 - after the early handlers, which must come first
from typing import TYPE_CHECKING, Any  # noqa: E402

from . import exceptions as _exceptions  # noqa: E402

if TYPE_CHECKING:
    from ._api import *  # noqa: F403 - the names of __all__, for type checkers

    __version__: str


def _version() -> str:
    """The installed version: the one version source is pyproject.toml's metadata.

    Read on first use (``importlib.metadata`` costs a tenth of a second to import, and
    ``uwrctl`` installs its signal handling only once this package is imported).
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("uwrctl_pin")
    except PackageNotFoundError:  # a source tree that was never installed
        return "0+unknown"

__all__ = [
    # legs and robots
    "Leg",
    "load_leg",
    "paper_leg",
    "bundled_leg",
    "example_robot_leg",
    "Robot",
    "load_robot",
    "crab_robot",
    # control
    "Controller",
    "NonsingularPPTSMC",
    "IntegralPPTSMC",
    "ASMC",
    "AFTSMC",
    "ComputedTorquePD",
    "OpenLoop",
    "make_controller",
    "PerformanceFunction",
    "ExponentialPerformance",
    "IT2FNN",
    # plants and the world
    "Plant",
    "PinocchioPlant",
    "MujocoPlant",
    "PlantEffect",
    "Water",
    "WaterEffect",
    # simulation
    "simulate",
    "Engine",
    "SimulationSettings",
    "SimulationResult",
    "Reference",
    "SinusoidReference",
    "ActuatorFault",
    "Disturbance",
    "ProportionalDisturbance",
    "compute_metrics",
    # scenarios
    "Scenario",
    "load_scenario",
    "run_scenario",
    "scenario_names",
    # errors (all of them: uwrctl_pin.exceptions)
    "UwrctlError",
    "ParameterError",
    "URDFError",
    "ScenarioError",
    "SimulationError",
    "OptionalDependencyError",
]


#: Names that left the top level in 0.2 (still reachable, with a DeprecationWarning, for one
#: release; each lives in its room: ``uwrctl_pin.<room>.<name>``).
_DEPRECATED = frozenset({
    "FootFrameError",
    "GaitError",
    "GaitParameters",
    "GaitReference",
    "StepGait",
    "WorkspaceError",
    "EXAMPLE_ROBOTS",
    "InertiaPerturbation",
    "PAPER_GRAVITY",
    "bundled_urdf",
    "perturbed_leg",
    "read_urdf",
    "serial_chain_urdf",
    "serial_leg",
    "AFTSMCGains",
    "ASMCGains",
    "CONTROLLERS",
    "ConstantPerformance",
    "Gains",
    "IntegralGains",
    "NonsingularGains",
    "CallableDisturbance",
    "CallableReference",
    "ConstantReference",
    "Event",
    "JointDamping",
    "NoDisturbance",
    "SteadyStateWindow",
    "generic_scenario",
    "posture_of",
    "BoundViolationError",
    "InputError",
    "InterfaceError",
    "JointSelectionError",
    "LifecycleError",
    "FootContact",
    "NonFiniteError",
    "ShapeError",
    "TunedGains",
    "load_gains",
    "load_tuned",
    "water_preset",
    "working_range_rules",
})

#: Subpackages and modules reachable as attributes before they are imported.
_SUBMODULES = frozenset({"legs", "robot", "control", "plants", "effects", "sim", "walking",
                         "locomotion", "scenario", "results", "sweep", "tune", "bench",
                         "study", "gait", "adapters", "viewer", "cli", "extras", "exceptions",
                         "files", "interrupts", "limits"})


def __getattr__(name: str) -> Any:
    """Import a public name on first use (PEP 562); errors come from the light module."""
    if name == "__version__":
        globals()[name] = value = _version()
        return value
    if name in _exceptions.__all__:
        return getattr(_exceptions, name)
    if name in __all__:
        from . import _api

        value = getattr(_api, name)
        globals()[name] = value
        return value
    if name in _DEPRECATED:
        import warnings

        from . import _api

        value = getattr(_api, name)
        warnings.warn(f"uwrctl_pin.{name} left the top-level namespace in 0.2; import it from "
                      f"{value.__module__ if hasattr(value, '__module__') else 'its room'}",
                      DeprecationWarning, stacklevel=2)
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
