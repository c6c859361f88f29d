"""``uwrctl view ROBOT [--terrain SPEC] [--water PRESET] [--current X,Y,Z] [--html FILE]``.

``uwrctl view``'s SOURCE names a whole robot, not a run of a leg, when it is

* a bundled robot's name (``crab-robot`` or ``crab_robot``: the ``*_robot.urdf`` files of
  the top-level ``urdf/`` folder, :func:`uwrctl_pin.robot.bundled_robots`), or
* a legged example-robot-data robot's name (``solo12``, ``go1``, ``a1``, ``anymal``,
  ``anymal_c``, ``hyq``, ...: :func:`uwrctl_pin.robot.robot_names`), or
* a URDF file whose name ends in ``_robot.urdf``, or in which the robot loader finds two
  legs or more (loaded with a free-flyer root, :func:`uwrctl_pin.robot.load_robot`; its
  legs found from the tree).

The robot stands in its standing posture (its own, or the one derived from it,
docs/robots.md), with ``--standing JOINT=ANGLE,...`` on top.

Anything else is a result folder or a scenario, as before, and the leg options pick the
leg. The robot is shown at rest on the terrain (:func:`~uwrctl_pin.effects.terrain_stance.
stand_on_terrain`, default flat ground at z = 0), in the water if given, with the ground's
force on each foot that touches as an arrow (:meth:`Robot.stance_torques` at that pose). As
for a leg, the live view is a private meshcat server on 127.0.0.1 whose URL is printed
(``meshcat: URL``; no browser is opened) and which runs until Ctrl-C (exit 130); ``--html
FILE`` writes a self-contained page instead (one frame) and exits.
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import io
import time
from pathlib import Path

import numpy as np

from .. import limits
from ..effects.terrain import FlatTerrain
from ..effects.water import DENSITY_PRESETS
from ..legs.robots import ROBOT_SUFFIX
from ..robot import Robot, load_robot, robot_names
from . import robot_info
from .terrain import stance_lines, terrain_from_args
from .usage import UsageError
from .water import parse_current

__all__ = ["add_robot_view_options", "names_a_robot", "resolve_view_robot",
           "robot_view_command", "leg_view_refusals"]

#: The options only a whole robot's view takes (flag, attribute).
_ROBOT_ONLY = (("--terrain", "terrain"), ("--water", "water"), ("--current", "current"),
               ("--standing", "standing"))


def add_robot_view_options(parser: argparse.ArgumentParser) -> None:
    """``--terrain``, ``--water`` and ``--current`` of ``uwrctl view ROBOT``."""
    from .terrain import add_terrain_option

    group = parser.add_argument_group(
        "whole robot (SOURCE a bundled robot such as crab-robot, or a *_robot.urdf file)")
    add_terrain_option(group)
    group.add_argument("--water", choices=[p for p in DENSITY_PRESETS if p != "none"],
                       help="the robot stands in this water (its submerged weight on the "
                       "feet) and the water is drawn")
    group.add_argument("--standing", metavar="JOINT=ANGLE[,JOINT=ANGLE...]",
                       help="standing angles [rad] on top of the robot's standing posture")
    group.add_argument("--current", metavar="X,Y,Z",
                       help="the water's current [m/s], drawn as an arrow (implies --water "
                       "seawater)")


def names_a_robot(source: str | None) -> bool:
    """Whether ``uwrctl view``'s SOURCE names a whole robot (see the module docstring)."""
    if source is None:
        return False
    return source in robot_names() or Path(source).name.lower().endswith(
        f"{ROBOT_SUFFIX}.urdf") or robot_info.is_floating_robot_urdf(source)


def leg_view_refusals(args: argparse.Namespace) -> None:
    """Refuse a misspelt robot and the whole-robot options on a leg's view (one line, exit 2).

    A SOURCE that is no file or folder and close to a robot's name (difflib) is taken as a
    misspelt robot; with a whole-robot option any such near name counts.
    """
    source = args.source
    robot_options = [flag for flag, key in _ROBOT_ONLY if getattr(args, key, None) is not None]
    if source is not None and not Path(source).exists():
        close = difflib.get_close_matches(source, robot_info.ROBOT_NAMES, n=1,
                                          cutoff=0.6 if robot_options else 0.8)
        if close:
            raise UsageError(f"no robot or scenario {source!r} (did you mean the robot "
                             f"'{close[0]}'?); robots: "
                             f"{', '.join(robot_info.ROBOT_NAMES)}, or a *_robot.urdf file")
    for flag, key in _ROBOT_ONLY:
        if getattr(args, key, None) is not None:
            raise UsageError(f"{flag} applies to a whole robot's view (uwrctl view "
                             f"crab-robot {flag} ...), not to a run of a leg")


def resolve_view_robot(args: argparse.Namespace) -> Robot:
    """The robot SOURCE names, the leg options refused by name."""
    source = args.source
    for flag, key in (("--leg", "leg"), ("--controller", "controller")):
        if getattr(args, key, None) is not None:
            raise UsageError(f"{flag} applies to a leg's run, not to the whole robot "
                             f"{source!r}")
    if source in robot_names():
        return robot_info.resolve_robot(argparse.Namespace(**{**vars(args), "leg": source,
                                                              "urdf": None, "robot": None}))
    for flag, key in (("--joints", "joints"), ("--urdf", "urdf"), ("--robot", "robot")):
        if getattr(args, key, None) is not None:
            raise UsageError(f"{flag} applies to a leg, not to the whole robot {source!r}")
    if getattr(args, "lock", None):
        raise UsageError(f"--lock applies to a leg, not to the whole robot {source!r}")
    return robot_info.stand(load_robot(source,
                                       package_dirs=getattr(args, "package_dir", None) or None,
                                       gravity=args.gravity, geometry=not args.no_geometry),
                            getattr(args, "standing", None))


def robot_view_command(args: argparse.Namespace) -> int:
    """Show the robot at rest on the terrain with its foot forces, live or as HTML."""
    from ..viewer.robot import RobotViewer, export_robot_replay

    terrain = terrain_from_args(args)  # bad specs and options fail before any work
    limits.check_replay_frames(0.0, args.fps)
    current = None if args.current is None else parse_current(args.current)
    preset = args.water or ("seawater" if current is not None else None)
    robot = resolve_view_robot(args)
    density = 0.0 if preset is None else DENSITY_PRESETS[preset]
    stance, lines = stance_lines(robot, FlatTerrain() if terrain is None else terrain,
                                 density=density, water=preset)
    print(f"robot '{robot.name}': {len(robot.legs)} legs, {robot.nv - 6} joints, mass "
          f"{robot.total_mass:.4g} kg")
    print("\n".join(lines))
    forces = None
    if stance.stands:
        forces = np.array([stance.forces.get(leg, np.zeros(3)) for leg in robot.legs])
    flow = None if preset is None else (0.0, 0.0, 0.0) if current is None else (
        current[0], current[1], current[2])
    ground = 0.0 if terrain is None else None  # the flat slab, or the terrain's mesh
    options = {"terrain": terrain, "ground": ground, "water": flow}
    if args.html:
        path = export_robot_replay(robot, [0.0], stance.q[None], args.html, fps=args.fps,
                                   foot_forces=None if forces is None else forces[None],
                                   **options)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        return 0
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat's own line: ours follows
        viewer = RobotViewer(robot, terrain=terrain, ground=ground, water=flow)
    try:
        viewer.display(stance.q)
        if forces is not None:
            viewer.show_foot_forces(forces)
        print(f"meshcat: {viewer.url} (the robot at rest; Ctrl-C to stop)", flush=True)
        while True:
            time.sleep(1.0)
    finally:  # Ctrl-C ends the view like any command: one line, exit 130
        viewer.close()
