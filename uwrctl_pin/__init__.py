"""uwrctl_pin: prescribed-performance fault-tolerant sliding-mode control of robot legs.

Implements the paper "Adaptive Interval Type-2 Fuzzy Fixed-time Control for Underwater
Walking Robot with Error Constraints and Actuator Faults Using Prescribed Performance
Terminal Sliding-mode Surfaces" on any leg Pinocchio can load from a URDF.
"""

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
from .leg import PAPER_GRAVITY, Leg, bundled_leg, example_robot_leg, load_leg, paper_leg, serial_leg
from .robots import EXAMPLE_ROBOTS, bundled_urdf, example_robot_data_share
from .urdf_tools import read_urdf, serial_chain_urdf

__version__ = "0.1.0"

__all__ = [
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
