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
    IntegralGains,
    IntegralPPTSMC,
    NonsingularGains,
    NonsingularPPTSMC,
    make_controller,
)
from .control.fuzzy import IT2FNN, default_centres
from .control.performance import ConstantPerformance, ExponentialPerformance, PerformanceFunction
from .control.surfaces import integral_surface_step, ppt_surface, sig, sigma
from .exceptions import (
    BoundViolationError,
    InputError,
    JointSelectionError,
    NonFiniteError,
    OptionalDependencyError,
    ParameterError,
    ScenarioError,
    ShapeError,
    SimulationError,
    URDFError,
    UwrctlError,
)
from .legs.leg import (
    PAPER_GRAVITY,
    Leg,
    bundled_leg,
    example_robot_leg,
    load_leg,
    paper_leg,
    serial_leg,
)
from .legs.robots import EXAMPLE_ROBOTS, bundled_urdf, example_robot_data_share
from .legs.urdf import read_urdf, serial_chain_urdf
from .sim.disturbances import CallableDisturbance, NoDisturbance, ProportionalDisturbance
from .sim.faults import ActuatorFault
from .sim.metrics import SteadyStateWindow, compute_metrics
from .sim.references import CallableReference, ConstantReference, SinusoidReference
from .sim.result import Event, SimulationResult
from .sim.simulator import SimulationSettings, simulate
from .study.generic import generic_scenario
from .study.scenario import Scenario, load_scenario, run_scenario, scenario_names

