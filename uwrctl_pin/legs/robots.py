"""Where the bundled URDFs and example-robot-data's robots live on disk.

example-robot-data 6 on PyPI ships only data, under its distribution's
``cmeel.prefix/share/example-robot-data/robots``; its URDFs use
``package://example-robot-data/...`` URIs, so the package folder is that ``share/``.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from ..exceptions import OptionalDependencyError, URDFError

__all__ = [
    "ROBOT_SUFFIX",
    "urdf_folder",
    "ExampleRobot",
    "EXAMPLE_ROBOTS",
    "bundled_urdf",
    "bundled_urdfs",
    "example_robot_data_share",
    "example_robot_urdf",
]


@dataclass(frozen=True)
class ExampleRobot:
    """An example-robot-data robot: its URDF below ``robots/``, a default leg, its legs.

    ``legs``: the joints of each of a legged robot's legs (empty for an arm), the default
    leg first.
    """

    urdf: str
    default_joints: tuple[str, ...] | None
    legs: tuple[tuple[str, ...], ...] = ()


def _legs(prefixes: str, joints: str, form: str = "{p}_{j}") -> tuple[tuple[str, ...], ...]:
    """One joint tuple per leg: ``form`` filled with each prefix and joint name."""
    return tuple(tuple(form.format(p=p, j=j) for j in joints.split()) for p in prefixes.split())


_SOLO12 = _legs("FL FR HL HR", "HAA HFE KFE")
_ANYMAL = _legs("LF RF LH RH", "HAA HFE KFE")
_UNITREE = _legs("FL FR RL RR", "hip thigh calf", "{p}_{j}_joint")


#: Robots known by short name. ``default_joints`` is the leg picked when none is given;
#: ``legs`` lists a legged robot's legs (the walking tests walk each).
EXAMPLE_ROBOTS: dict[str, ExampleRobot] = {
    "solo12": ExampleRobot("solo_description/robots/solo12.urdf", _SOLO12[0], _SOLO12),
    "solo": ExampleRobot("solo_description/robots/solo.urdf", ("FL_HFE", "FL_KFE"),
                         _legs("FL FR HL HR", "HFE KFE")),
    "hyq": ExampleRobot(
        "hyq_description/robots/hyq_no_sensors.urdf",
        ("lf_haa_joint", "lf_hfe_joint", "lf_kfe_joint"),
        _legs("lf rf lh rh", "haa hfe kfe", "{p}_{j}_joint"),
    ),
    "anymal": ExampleRobot(
        "anymal_b_simple_description/robots/anymal.urdf", _ANYMAL[0], _ANYMAL
    ),
    "anymal_c": ExampleRobot(
        "anymal_c_simple_description/urdf/anymal.urdf", _ANYMAL[0], _ANYMAL
    ),
    "go1": ExampleRobot("go1_description/urdf/go1.urdf", _UNITREE[0], _UNITREE),
    "go2": ExampleRobot("go2_description/urdf/go2.urdf", _UNITREE[0], _UNITREE),
    "a1": ExampleRobot("a1_description/urdf/a1.urdf", _UNITREE[0], _UNITREE),
    "b1": ExampleRobot("b1_description/urdf/b1.urdf", _UNITREE[0], _UNITREE),
    "laikago": ExampleRobot("laikago_description/urdf/laikago.urdf", _UNITREE[0], _UNITREE),
    "bolt": ExampleRobot("bolt_description/robots/bolt.urdf", _SOLO12[0], _SOLO12[:2]),
    "quadruped": ExampleRobot("quadruped_description/urdf/quadruped.urdf", ("FL_HFE", "FL_KFE"),
                              _legs("FL FR BL BR", "HFE KFE")),
    "ur5": ExampleRobot("ur_description/urdf/ur5_robot.urdf", None),
    "ur3": ExampleRobot("ur_description/urdf/ur3_robot.urdf", None),
    "ur10": ExampleRobot("ur_description/urdf/ur10_robot.urdf", None),
    "panda": ExampleRobot(
        "panda_description/urdf/panda.urdf", tuple(f"panda_joint{i}" for i in range(1, 8))
    ),
    "double_pendulum": ExampleRobot("double_pendulum_description/urdf/double_pendulum.urdf", None),
    "double_pendulum_continuous": ExampleRobot(
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf", None
    ),
}


@cache
def example_robot_data_share() -> Path:
    """The ``share/`` folder holding ``example-robot-data/robots``.

    Raises:
        OptionalDependencyError: example-robot-data is not installed.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise OptionalDependencyError(
            "example-robot-data is not installed: pip install example-robot-data"
        ) from None
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / "example-robot-data" / "robots").is_dir():
        raise OptionalDependencyError(
            f"example-robot-data is installed but has no robots folder under {share}"
        )
    return share


def example_robot_urdf(robot: str) -> tuple[Path, ExampleRobot]:
    """Path of an example-robot-data URDF from a short name or a path below ``robots/``.

    Raises:
        URDFError: The name is unknown; the message lists the known names.
    """
    robots = example_robot_data_share() / "example-robot-data" / "robots"
    if robot in EXAMPLE_ROBOTS:
        entry = EXAMPLE_ROBOTS[robot]
        return robots / entry.urdf, entry
    candidate = robots / robot
    if robot.lower().endswith(".urdf") and candidate.is_file():
        return candidate, ExampleRobot(robot, None)
    raise URDFError(
        f"unknown example-robot-data robot '{robot}'; known: {', '.join(sorted(EXAMPLE_ROBOTS))} "
        f"(or a path below {robots})"
    )


#: A bundled URDF named ``<name>_robot.urdf`` is a whole robot (``uwrctl_pin.robot``), not a leg.
ROBOT_SUFFIX = "_robot"


def urdf_folder() -> Path:
    """The folder of the bundled URDFs: the repository's top-level ``urdf/``.

    From a checkout or an editable install it is ``urdf/`` beside the package; an installed
    wheel carries the same files inside the package (``uwrctl_pin/urdf``, copied there at
    build time by ``setup.py``). The first of the two that exists is the one.
    """
    package = Path(__file__).resolve().parents[1]
    for folder in (package.parent / "urdf", package / "urdf"):
        if folder.is_dir() and any(folder.glob("*.urdf")):
            return folder
    raise URDFError(f"the bundled URDF folder is missing (looked in {package.parent / 'urdf'} "
                    f"and {package / 'urdf'}); reinstall uwrctl_pin")


def bundled_urdf(name: str) -> Path:
    """Path of a URDF shipped with the package (top-level ``urdf/``), e.g. ``uwr_leg_2link``."""
    filename = name if name.endswith(".urdf") else f"{name}.urdf"
    path = urdf_folder() / filename
    if not path.is_file():
        raise URDFError(f"no bundled URDF '{name}'; bundled: {', '.join(bundled_urdfs())}")
    return path


def bundled_urdfs() -> list[str]:
    """Names of the leg URDFs shipped with the package (whole robots, ``*_robot``, apart)."""
    return sorted(p.stem for p in urdf_folder().glob("*.urdf")
                  if not p.stem.endswith(ROBOT_SUFFIX))
