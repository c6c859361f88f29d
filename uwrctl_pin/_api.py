# ruff: noqa: F401 - this module exists to import the public names (uwrctl_pin.__all__)
"""The public namespace of :mod:`uwrctl_pin`, imported on first use of a top-level name.

``import uwrctl_pin`` itself stays light (no Pinocchio, numba or trimesh), so the command
line can install its signal handling before any heavy import (docs/errors.md).
"""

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
from .control.open_loop import OpenLoop
from .control.performance import ConstantPerformance, ExponentialPerformance, PerformanceFunction
from .control.rule_bases import working_range_rules
from .effects import JointDamping
from .effects.water import Water, WaterEffect, water_preset
from .exceptions import (
    BoundViolationError,
    EngineUnavailableError,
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
from .plants import PinocchioPlant, Plant, PlantEffect
from .plants.mujoco import FootContact, MujocoPlant
from .robot import Robot, crab_robot, load_robot
from .scenario import (
    Scenario,
    generic_scenario,
    load_scenario,
    posture_of,
    run_scenario,
    scenario_names,
)
from .sim import (
    ActuatorFault,
    CallableDisturbance,
    CallableReference,
    ConstantReference,
    Disturbance,
    Engine,
    Event,
    NoDisturbance,
    ProportionalDisturbance,
    Reference,
    SimulationResult,
    SimulationSettings,
    SinusoidReference,
    SteadyStateWindow,
    compute_metrics,
    simulate,
)
from .tune.gains import TunedGains, load_gains, load_tuned
from .walking import GaitParameters, GaitReference, StepGait

