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

from importlib.metadata import PackageNotFoundError, version

from .control import (
    AFTSMC,
    ASMC,
    CONTROLLERS,
    AFTSMCGains,
    ASMCGains,
    Controller,
    Gains,
    IntegralGains,
    IntegralPPTSMC,
    NonsingularGains,
    NonsingularPPTSMC,
    make_controller,
)
from .control.computed_torque import ComputedTorquePD
from .control.fuzzy import IT2FNN
from .control.performance import ConstantPerformance, ExponentialPerformance, PerformanceFunction
from .control.rule_bases import working_range_rules
from .exceptions import (
    BoundViolationError,
    FootFrameError,
    GaitError,
    InputError,
    InterfaceError,
    JointSelectionError,
    LifecycleError,
    NonFiniteError,
    OptionalDependencyError,
    ParameterError,
    ScenarioError,
    ShapeError,
    SimulationError,
    URDFError,
    UwrctlError,
    WorkspaceError,
)
from .gait import GaitParameters, GaitReference, StepGait
from .legs import (
    EXAMPLE_ROBOTS,
    PAPER_GRAVITY,
    InertiaPerturbation,
    Leg,
    bundled_leg,
    bundled_urdf,
    example_robot_leg,
    load_leg,
    paper_leg,
    perturbed_leg,
    read_urdf,
    serial_chain_urdf,
    serial_leg,
)
from .sim import (
    ActuatorFault,
    CallableDisturbance,
    CallableReference,
    ConstantReference,
    Disturbance,
    Event,
    JointDamping,
    NoDisturbance,
    PinocchioPlant,
    Plant,
    PlantEffect,
    ProportionalDisturbance,
    Reference,
    SimulationResult,
    SimulationSettings,
    SinusoidReference,
    SteadyStateWindow,
    compute_metrics,
    simulate,
)
from .sim.mujoco_plant import FootContact, MujocoPlant
from .sim.water import Water, WaterEffect, water_preset
from .study import (
    Scenario,
    generic_scenario,
    load_scenario,
    posture_of,
    run_scenario,
    scenario_names,
)
from .study.tuned_gains import TunedGains, load_gains, load_tuned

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
