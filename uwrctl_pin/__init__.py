"""uwrctl_pin: prescribed-performance fault-tolerant sliding-mode control of robot legs.

Implements the paper "Adaptive Interval Type-2 Fuzzy Fixed-time Control for Underwater
Walking Robot with Error Constraints and Actuator Faults Using Prescribed Performance
Terminal Sliding-mode Surfaces" on any leg Pinocchio can load from a URDF.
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
from .control.computed_torque import ComputedTorquePD
from .control.fuzzy import IT2FNN, default_centres
from .control.performance import ConstantPerformance, ExponentialPerformance, PerformanceFunction
from .control.rule_bases import working_range_rules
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
from .sim.water import Water, WaterEffect, water_preset
from .study.generic import generic_scenario
from .study.scenario import Scenario, load_scenario, run_scenario, scenario_names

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
    "ComputedTorquePD",
    "Water",
    "WaterEffect",
    "water_preset",
    "working_range_rules",
]
