"""Legs: the Pinocchio model of a robot leg, loaded from a URDF, a model or example-robot-data.

The lowest room above the package's utilities: it imports nothing from control, sim or
study. See ``docs/design.md``.
"""

from .leg import (
    PAPER_GRAVITY,
    Leg,
    LinkMass,
    bundled_leg,
    example_robot_leg,
    load_leg,
    paper_leg,
    serial_leg,
)
from .perturb import InertiaPerturbation, is_physical_inertia, perturbed_leg
from .robots import (
    EXAMPLE_ROBOTS,
    ExampleRobot,
    bundled_urdf,
    bundled_urdfs,
    example_robot_data_share,
    example_robot_urdf,
)
from .urdf import URDFDescription, read_urdf, serial_chain_urdf

__all__ = [
    "EXAMPLE_ROBOTS",
    "ExampleRobot",
    "InertiaPerturbation",
    "Leg",
    "LinkMass",
    "PAPER_GRAVITY",
    "URDFDescription",
    "bundled_leg",
    "bundled_urdf",
    "bundled_urdfs",
    "example_robot_data_share",
    "example_robot_leg",
    "example_robot_urdf",
    "is_physical_inertia",
    "load_leg",
    "paper_leg",
    "perturbed_leg",
    "read_urdf",
    "serial_chain_urdf",
    "serial_leg",
]
