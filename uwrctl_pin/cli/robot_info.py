"""``uwrctl info crab-robot [--water PRESET] [--terrain SPEC]``: a whole robot's legs, bodies.

A bundled robot name (``crab-robot``, the top-level ``urdf/crab_robot.urdf``) given to
``uwrctl info`` prints the floating-base robot instead of a leg: its legs (joints, foot
frames, indices in q and v), every body's mass and displaced volume (from its collision
geometry, as the water model computes it), the dry weight and, with ``--water``, the
buoyancy and the submerged weight; then the joint torques that hold it standing on all
its feet against their effort limits; with ``--terrain`` the terrain and the robot's rest
pose on it, in the water if given (:mod:`.terrain`: height, attitude, feet touching, whether
it stands, foot forces and the friction they need), one fact per line.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..effects.water import DENSITY_PRESETS, hydrodynamics_from_geometry
from ..exceptions import URDFError
from ..legs.urdf import read_urdf
from ..robot import Robot, bundled_robot_urdf, bundled_robots, crab_robot, load_robot
from . import terrain as terrain_cli
from .usage import UsageError

__all__ = ["names_a_robot", "robot_info_command", "resolve_robot", "ROBOT_NAMES"]


def _robot_names() -> list[str]:
    try:
        stems = bundled_robots()
    except URDFError:  # an install without the top-level urdf/
        return []
    return [name for stem in stems for name in (stem, stem.replace("_", "-"))]


#: Names ``uwrctl info`` takes as whole robots (``crab-robot`` and ``crab_robot``).
ROBOT_NAMES = tuple(_robot_names())


def names_a_robot(args: argparse.Namespace) -> bool:
    """Whether ``info``'s LEG argument names a bundled robot."""
    return getattr(args, "leg", None) in ROBOT_NAMES


def resolve_robot(args: argparse.Namespace) -> Robot:
    """The bundled robot of ``info``'s argument (leg options refused by name)."""
    for flag, key in (("--joints", "joints"), ("--urdf", "urdf"), ("--robot", "robot")):
        if getattr(args, key, None) is not None:
            raise UsageError(f"{flag} applies to a leg, not to the whole robot {args.leg!r}")
    if getattr(args, "lock", None) or getattr(args, "package_dir", None):
        raise UsageError(f"--lock and --package-dir apply to a leg, not to the whole robot "
                         f"{args.leg!r}")
    geometry = not getattr(args, "no_geometry", False)
    if geometry is False and getattr(args, "water", None) is not None:
        raise UsageError("--water needs the collision geometry: not with --no-geometry")
    stem = args.leg.replace("-", "_")
    if stem == "crab_robot":
        return crab_robot(gravity=args.gravity, geometry=geometry)
    return load_robot(bundled_robot_urdf(stem), gravity=args.gravity, geometry=geometry)


def robot_info_command(args: argparse.Namespace) -> int:
    """Print the robot's legs, bodies, volumes, dry and submerged weight, stance torques."""
    ground = terrain_cli.terrain_from_args(args)  # a bad spec fails before anything prints
    robot = resolve_robot(args)
    print(robot.summary())
    g = float(np.linalg.norm(robot.gravity))
    preset = getattr(args, "water", None)
    rho = DENSITY_PRESETS[preset] if preset is not None else 0.0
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
    return 0
