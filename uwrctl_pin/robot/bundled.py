"""The robots bundled with the package: the top-level ``urdf/`` folder and the crab robot.

The bundled whole-robot URDFs live in the repository's top-level ``urdf/`` folder beside the
legs, named ``*_robot.urdf`` (found like the legs: :func:`uwrctl_pin.legs.robots.urdf_folder`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import URDFError
from ..legs.robots import ROBOT_SUFFIX, urdf_folder
from .robot import Robot, load_robot

__all__ = ["CRAB_STANDING_ANGLES", "robot_urdf_dir", "bundled_robot_urdf", "bundled_robots",
           "crab_robot"]

#: The crab's standing posture per leg (coxa yaw, femur pitch, tibia pitch) [rad]: the
#: femur 0.25 rad up, the tibia vertical (0.25 + pi/2 down from the femur), so every foot
#: is 0.371 m out from its hip and 0.246 m below it (docs/crab-robot.md).
CRAB_STANDING_ANGLES: tuple[float, float, float] = (0.0, 0.25, -(0.25 + np.pi / 2))


def robot_urdf_dir() -> Path:
    """The top-level ``urdf/`` folder (:func:`uwrctl_pin.legs.robots.urdf_folder`).

    Raises:
        URDFError: The folder is not there.
    """
    return urdf_folder()


def bundled_robots() -> list[str]:
    """Names of the bundled robot URDFs (``crab_robot``): the files named ``*_robot.urdf``."""
    return sorted(p.stem for p in robot_urdf_dir().glob(f"*{ROBOT_SUFFIX}.urdf"))


def bundled_robot_urdf(name: str) -> Path:
    """Path of a bundled robot URDF by name; ``crab-robot`` and ``crab_robot`` are the same.

    Raises:
        URDFError: No such bundled robot; the message lists them.
    """
    stem = name.removesuffix(".urdf").replace("-", "_")
    path = robot_urdf_dir() / f"{stem}.urdf"
    if not path.is_file():
        raise URDFError(f"no bundled robot '{name}'; bundled: {', '.join(bundled_robots())}")
    return path


def crab_robot(gravity: float | ArrayLike | None = None, geometry: bool = True) -> Robot:
    """The bundled crab robot (``urdf/crab_robot.urdf``), standing on its six feet by default.

    Args:
        gravity: Gravity magnitude along -z [m/s^2] or a 3-vector; None keeps 9.81.
        geometry: Load the visual and collision geometry (the water model needs it).
    """
    return load_robot(bundled_robot_urdf("crab_robot"), gravity=gravity, geometry=geometry,
                      name="crab_robot", standing_angles=CRAB_STANDING_ANGLES)
