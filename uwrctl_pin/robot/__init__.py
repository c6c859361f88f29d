"""Robots: legged robots on a floating base (Pinocchio free flyer) and their legs.

Above ``legs/`` (each leg of a robot is offered as a fixed-base :class:`~uwrctl_pin.legs.
Leg`), below ``control/`` and ``sim/``. See ``docs/crab-robot.md``.
"""

from .bundled import (
    CRAB_STANDING_ANGLES,
    bundled_robot_urdf,
    bundled_robots,
    crab_robot,
    legged_example_robots,
    robot_by_name,
    robot_names,
    robot_urdf_dir,
)
from .robot import FOOT_PATTERN, Robot, RobotLeg, example_robot, load_robot

__all__ = [
    "CRAB_STANDING_ANGLES",
    "FOOT_PATTERN",
    "Robot",
    "RobotLeg",
    "bundled_robot_urdf",
    "bundled_robots",
    "crab_robot",
    "example_robot",
    "legged_example_robots",
    "load_robot",
    "robot_by_name",
    "robot_names",
    "robot_urdf_dir",
]
