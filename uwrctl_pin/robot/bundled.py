"""The robots bundled with the package: the top-level ``urdf/`` folder and the crab robot.

The bundled whole-robot URDFs live in the repository's top-level ``urdf/`` folder beside the
legs, named ``*_robot.urdf`` (found like the legs: :func:`uwrctl_pin.legs.robots.urdf_folder`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError, URDFError
from ..legs.robots import EXAMPLE_ROBOTS, ROBOT_SUFFIX, urdf_folder
from .robot import Robot, example_robot, load_robot

__all__ = ["CRAB_STANDING_ANGLES", "robot_urdf_dir", "bundled_robot_urdf", "bundled_robots",
           "crab_robot", "legged_example_robots", "robot_names", "robot_by_name"]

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


def crab_robot(gravity: float | ArrayLike | None = None, geometry: bool = True,
               hip_spacing: float = 1.0) -> Robot:
    """The bundled crab robot (``urdf/crab_robot.urdf``), standing on its six feet by default.

    Args:
        gravity: Gravity magnitude along -z [m/s^2] or a 3-vector; None keeps 9.81.
        geometry: Load the visual and collision geometry (the water model needs it).
        hip_spacing: Scale of the hips' fore-aft positions on the carapace (1: the bundled
            robot; < 1 mounts the legs closer together, e.g. the no-collision study of
            docs/crab-robot.md). The robot is then named ``crab_robot_hips<scale>``.

    Raises:
        ParameterError: ``hip_spacing`` not in (0, 2].
    """
    path = bundled_robot_urdf("crab_robot")
    if hip_spacing == 1.0:
        return load_robot(path, gravity=gravity, geometry=geometry, name="crab_robot",
                          standing_angles=CRAB_STANDING_ANGLES)
    if not (isinstance(hip_spacing, int | float) and 0.0 < hip_spacing <= 2.0):
        raise ParameterError(f"hip_spacing must be a scale in (0, 2], got {hip_spacing!r}")
    import re
    import xml.etree.ElementTree as ElementTree

    tree = ElementTree.parse(path)
    for joint in tree.getroot().iter("joint"):
        if joint.get("name", "").endswith("_coxa_yaw"):
            origin = joint.find("origin")
            if origin is not None:
                x, y, z = (float(v) for v in re.split(r"\s+", origin.get("xyz", "0 0 0").strip()))
                origin.set("xyz", f"{x * hip_spacing!r} {y!r} {z!r}")
    text = ElementTree.tostring(tree.getroot(), encoding="unicode")
    return load_robot(text, gravity=gravity, geometry=geometry,
                      name=f"crab_robot_hips{hip_spacing:g}",
                      standing_angles=CRAB_STANDING_ANGLES,
                      package_dirs=[str(path.parent)])


def legged_example_robots() -> list[str]:
    """example-robot-data's legged robots by short name: the entries that list legs."""
    return sorted(name for name, entry in EXAMPLE_ROBOTS.items() if entry.legs)


def robot_names() -> list[str]:
    """Every whole robot known by name: the bundled ones and example-robot-data's legged."""
    try:
        stems = bundled_robots()
    except URDFError:  # an install without the top-level urdf/
        stems = []
    return [*(n for stem in stems for n in (stem.replace("_", "-"), stem)),
            *legged_example_robots()]


def robot_by_name(name: str, gravity: float | ArrayLike | None = None,
                  geometry: bool = True) -> Robot:
    """A whole robot by name: the crab, another bundled robot or an example-robot-data one.

    ``crab-robot`` (its standing angles set), another bundled robot (``urdf/*_robot.urdf``)
    or a legged example-robot-data robot (``solo12``, ``go1``, ...).

    Raises:
        URDFError: No robot of that name (the names listed).
    """
    stem = name.removesuffix(".urdf").replace("-", "_")
    if stem == "crab_robot":
        return crab_robot(gravity=gravity, geometry=geometry)
    if name in legged_example_robots():
        return example_robot(name, gravity=gravity, geometry=geometry)
    try:
        path = bundled_robot_urdf(name)
    except URDFError:
        raise URDFError(f"no robot '{name}'; robots by name: {', '.join(robot_names())} (or a "
                        f"URDF path)") from None
    return load_robot(path, gravity=gravity, geometry=geometry)
