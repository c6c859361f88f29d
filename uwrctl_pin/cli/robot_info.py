"""``uwrctl info crab-robot [--water PRESET] [--terrain SPEC] [--json]``: a whole robot.

``uwrctl info`` prints a floating-base robot instead of a leg (:func:`names_a_robot`) when
its LEG is a bundled robot's name (``crab-robot``, the top-level ``urdf/crab_robot.urdf``);
when ``--whole`` is given (LEG or ``--robot`` an example-robot-data legged robot such as
``solo12``, whose name alone stays its default leg, or a URDF); or when LEG (or ``--urdf``)
is a URDF file, with no ``--joints`` or ``--lock``, in which the robot loader finds two legs
or more (feet by name or as leaves, each a chain of joints from the root link:
:func:`uwrctl_pin.robot.load_robot`). It prints its legs (joints, foot
frames, indices in q and v), every body's mass and displaced volume (from its collision
geometry, as the water model computes it), the dry weight and, with ``--water``, the
buoyancy and the submerged weight; then the joint torques that hold it standing on all
its feet against their effort limits; with ``--terrain`` the terrain and the robot's rest
pose on it, in the water if given (:mod:`.terrain`: height, attitude, feet touching, whether
it stands, foot forces and the friction they need), one fact per line.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..effects.water import DENSITY_PRESETS, hydrodynamics_from_geometry
from ..exceptions import URDFError, UwrctlError
from ..legs.urdf import read_urdf
from ..robot import Robot, bundled_robots, load_robot, robot_by_name, robot_names
from . import terrain as terrain_cli
from .usage import UsageError
from .water import current_vector

__all__ = ["names_a_robot", "robot_info_command", "resolve_robot", "ROBOT_NAMES",
           "is_floating_robot_urdf", "stand", "robot_json"]


def _robot_names() -> list[str]:
    try:
        stems = bundled_robots()
    except URDFError:  # an install without the top-level urdf/
        return []
    return [name for stem in stems for name in (stem, stem.replace("_", "-"))]


#: Names ``uwrctl info`` takes as whole robots (``crab-robot`` and ``crab_robot``).
ROBOT_NAMES = tuple(_robot_names())


def is_floating_robot_urdf(path: str, package_dirs: list[str] | None = None) -> bool:
    """Whether a URDF file is a whole robot: the robot loader finds two legs or more in it."""
    if not path.lower().endswith(".urdf") or not Path(path).is_file():
        return False
    try:
        return len(load_robot(path, package_dirs=package_dirs or None,
                              geometry=False).legs) >= 2
    except UwrctlError:
        return False


def _source(args: argparse.Namespace) -> tuple[str, str] | None:
    """(flag, value) of the one robot source given (LEG, --robot, --urdf), or None."""
    given = [(flag, str(getattr(args, key))) for flag, key in
             (("LEG", "leg"), ("--robot", "robot"), ("--urdf", "urdf"))
             if getattr(args, key, None) is not None]
    return given[0] if len(given) == 1 else None


def names_a_robot(args: argparse.Namespace) -> bool:
    """Whether ``info`` shows a whole robot (the module docstring's rule)."""
    if getattr(args, "leg", None) in ROBOT_NAMES or getattr(args, "whole", False):
        return True
    source = _source(args)
    if source is None or source[0] == "--robot" or getattr(args, "joints", None) is not None \
            or getattr(args, "lock", None):
        return False
    return is_floating_robot_urdf(source[1], list(getattr(args, "package_dir", None) or []))


def resolve_robot(args: argparse.Namespace) -> Robot:
    """The whole robot of ``info``'s arguments (leg options refused by name), standing."""
    source = _source(args)
    if source is None:
        raise UsageError("--whole: give one robot, as LEG, --robot NAME or --urdf PATH")
    flag, name = source
    for option, key in (("--joints", "joints"), ("--lock", "lock")):
        if getattr(args, key, None):
            raise UsageError(f"{option} applies to a leg, not to the whole robot {name!r}")
    dirs = list(getattr(args, "package_dir", None) or [])
    geometry = not getattr(args, "no_geometry", False)
    if geometry is False and getattr(args, "water", None) is not None:
        raise UsageError("--water needs the collision geometry: not with --no-geometry")
    if flag != "--urdf" and name in robot_names():
        if dirs:
            raise UsageError(f"--package-dir applies to a URDF file, not to the robot "
                             f"{name!r}")
        robot = robot_by_name(name, gravity=args.gravity, geometry=geometry)
    else:
        if not Path(name).is_file():
            raise URDFError(f"no robot {name!r}: no such URDF file, and no robot of that "
                            f"name ({', '.join(robot_names())})")
        robot = load_robot(name, package_dirs=dirs or None, gravity=args.gravity,
                           geometry=geometry)
    return stand(robot, getattr(args, "standing", None))


def stand(robot: Robot, standing: str | None) -> Robot:
    """The robot in its standing posture (docs/robots.md), ``--standing`` on top."""
    from ..locomotion.standing import stand_robot
    from .robot_walk import standing_option

    return stand_robot(robot, None if standing is None else standing_option(standing))


def robot_json(robot: Robot, masses: dict[str, float], volumes: dict[str, float],
               rho: float, preset: str | None, q: np.ndarray, tau: np.ndarray,
               forces: dict[str, np.ndarray]) -> dict:
    """``uwrctl info ROBOT --json``: the robot, its bodies and its standing (docs/info.md)."""
    g = float(np.linalg.norm(robot.gravity))
    limits = robot.effort_limits()
    volume = sum(volumes.values())

    def number(x: float) -> float | None:
        return float(x) if np.isfinite(x) else None

    out = {"format": "uwrctl-info", "version": 1, "robot": robot.describe()}
    out["bodies"] = {name: {"mass": number(mass), "volume": number(volumes.get(name, np.nan))}
                     for name, mass in masses.items()}
    out["weight"] = {"mass": robot.total_mass, "volume": volume,
                     "dry_weight": robot.total_mass * g, "gravity": g}
    if preset:
        out["water"] = {"preset": preset, "density": rho, "buoyancy": rho * volume * g,
                        "submerged_weight": (robot.total_mass - rho * volume) * g}
    out["standing"] = {
        "angles": dict(zip(robot.joint_names, map(float, robot.standing_angles),
                           strict=True)),
        "body_height": float(q[2]),
        "torques": dict(zip(robot.joint_names, map(float, tau), strict=True)),
        "effort_limits": dict(zip(robot.joint_names, map(number, limits), strict=True)),
        "foot_forces": {leg: f.tolist() for leg, f in forces.items()},
    }
    return out


def robot_info_command(args: argparse.Namespace) -> int:
    """Print the robot's legs, bodies, volumes, dry and submerged weight, stance torques."""
    ground = terrain_cli.terrain_from_args(args)  # a bad spec fails before anything prints
    if getattr(args, "gait", None) is not None or getattr(args, "foot", None) is not None:
        raise UsageError("--gait and --foot apply to a leg, not to a whole robot")
    preset = getattr(args, "water", None)
    rho = DENSITY_PRESETS[preset] if preset is not None else 0.0
    flow = None if getattr(args, "current", None) is None else current_vector(args.current)
    mu = 0.5 if getattr(args, "mu", None) is None else args.mu
    if flow is not None and rho <= 0.0:
        raise UsageError("--current needs water: give --water seawater (or fresh)")
    if getattr(args, "mu", None) is not None and flow is None:
        raise UsageError("--mu is the friction of --current: give --current too")
    if getattr(args, "posture", False) and flow is None:
        raise UsageError("--posture adapts the posture to --current: give --current too")
    if not (math.isfinite(mu) and mu > 0.0):
        raise UsageError(f"--mu must be a positive friction coefficient, got {mu!r}")
    robot = resolve_robot(args)
    if flow is not None and (robot.collision_model is None
                             or robot.collision_model.ngeoms == 0):
        raise UsageError("--current needs the collision geometry: not with --no-geometry")
    limit = None if flow is None else _current_limit(robot, flow, rho, mu, ground)
    posture = None
    if getattr(args, "posture", False) and limit is not None:
        from ..locomotion.posture import posture_into_current

        posture = posture_into_current(robot, limit.direction, density=rho, mu=mu,
                                       terrain=ground)
    as_json = getattr(args, "json", False)
    if not as_json:
        print(robot.summary())
    g = float(np.linalg.norm(robot.gravity))
    volumes: dict[str, float] = {}
    shapes: dict[str, str] = {}
    if robot.collision_model is not None:
        for record in hydrodynamics_from_geometry(robot.model, robot.collision_model):
            volumes[record.link] = record.volume
            shapes[record.link] = "; ".join(record.shapes) or "no collision geometry"
    # Per-link masses as the file declares them (Pinocchio merges fixed links' inertias).
    links = read_urdf(robot.source, check_meshes=False).link_map
    masses = {f.name: links[f.name].mass if f.name in links else float("nan")
              for f in robot.model.frames if f.type.name == "BODY" and f.parentJoint > 0}
    if as_json:
        import json

        q = robot.standing_configuration()
        tau, forces = robot.stance_torques(q)
        data = robot_json(robot, masses, volumes, rho, preset, q, tau, forces)
        if ground is not None:
            stance, _ = terrain_cli.stance_lines(robot, ground, density=rho, water=preset)
            data["terrain"] = {"stands": bool(stance.stands), "reason": stance.reason,
                               "touching": list(stance.touching),
                               "height": float(stance.height)}
        if limit is not None:
            data["current_limit"] = limit.as_dict()
        if posture is not None:
            data["posture"] = posture.as_dict()
        print(json.dumps(data, indent=2, allow_nan=False))
        return 0
    water = f", buoyancy in {preset} (rho {rho:g} kg/m^3)" if preset else ""
    print(f"  bodies: mass, displaced volume (collision geometry){water}")
    print(f"  {'body':<18}{'mass [kg]':>11}{'V [m^3]':>12}{'rho_b [kg/m^3]':>16}"
          + (f"{'buoy. [N]':>11}" if preset else "") + "  shapes")
    for name, mass in masses.items():
        volume = volumes.get(name, float("nan"))
        density = mass / volume if volume > 0 else float("nan")
        row = f"  {name:<18}{mass:>11.4g}{volume:>12.4g}{density:>16.5g}"
        if preset:
            row += f"{rho * volume * g:>11.4g}"
        print(row + f"  {shapes.get(name, '')}")
    mass, volume = robot.total_mass, sum(volumes.values())
    print(f"  total: mass {mass:.4g} kg, volume {volume:.5g} m^3, dry weight "
          f"{mass * g:.4g} N (g = {g:.4g} m/s^2)")
    if preset:
        submerged = (mass - rho * volume) * g
        print(f"  in {preset}: buoyancy {rho * volume * g:.4g} N, submerged weight "
              f"{submerged:.4g} N = {100 * submerged / (mass * g):.3g} % of the dry weight")
    q = robot.standing_configuration()
    tau, forces = robot.stance_torques(q)
    limits = robot.effort_limits()
    worst = int(np.argmax(np.abs(tau) / limits))
    print(f"  standing dry on all {len(forces)} feet (body at z = {q[2]:.4g} m): largest "
          f"|tau|/effort limit {abs(tau[worst]) / limits[worst]:.3g} at "
          f"{robot.joint_names[worst]} ({abs(tau[worst]):.4g} of {limits[worst]:.4g} N m)")
    if ground is not None:
        if robot.collision_model is None and preset:
            raise UsageError("--water needs the collision geometry: not with --no-geometry")
        _, lines = terrain_cli.stance_lines(robot, ground, density=rho, water=preset)
        print("\n".join(lines))
    if limit is not None:
        print("  standing in the current (docs/crab-robot.md, 'The physical limit'):")
        print("\n".join("  " + line for line in limit.summary().splitlines()))
    if posture is not None:
        print("\n".join("  " + line for line in posture.summary().splitlines()))
    return 0


def _current_limit(robot: Robot, flow: tuple[float, float, float], rho: float, mu: float,
                   ground: Any) -> Any:
    """The statics of the robot standing in ``flow`` (effects.current_limit)."""
    from ..effects.current_limit import current_limit

    speed = math.hypot(flow[0], flow[1])
    direction = flow if speed > 0 else (1.0, 0.0, 0.0)
    return current_limit(robot, speed, direction=direction, density=rho, mu=mu,
                         terrain=ground)
