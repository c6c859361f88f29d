"""``uwrctl info LEG [--water PRESET] [--gait K=V,... [--foot FRAME]] [--json]``.

A leg's joints, limits and masses; with ``--water`` each link's hydrodynamics; with
``--gait`` the foot path the gait would walk: the foot frame (and whether it was added at
the last link's tip), the hip frame, the plane or space the foot moves in, the centre of
the stance stroke (given, or the default) and the gait's numbers. ``--json`` prints the
same as one JSON object (``docs/info.md`` gives its shape): scripts read keys, not columns.

A bundled robot's name (``crab-robot``) prints the whole robot (:mod:`.robot_info`), and
with ``--terrain SPEC`` the terrain and the robot's rest pose on it (:mod:`.terrain`).
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np

from ..exceptions import WorkspaceError
from ..legs.leg import Leg
from . import robot_info, terrain, water
from .legs import add_leg_options, resolve_leg

__all__ = ["add_info_arguments", "info_command", "leg_info", "gait_info", "INFO_FORMAT"]

#: ``format`` of the JSON object (its shape changes only with a new version).
INFO_FORMAT = {"format": "uwrctl-info", "version": 1}


def add_info_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl info``: the leg grammar of :mod:`uwrctl_pin.cli.legs`."""
    add_leg_options(parser, positional=True)
    water.add_water_info_options(parser)
    parser.add_argument("--gait", metavar="K=V,...",
                        help="also show the foot path of this gait (as 'uwrctl run --gait'): "
                        "foot frame, hip frame, default centre; e.g. --gait step=0.05")
    parser.add_argument("--foot", metavar="FRAME", help="the foot frame of --gait")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object instead of the tables (docs/info.md)")
    terrain.add_terrain_option(parser)
    parser.add_argument("--whole", action="store_true",
                        help="the whole floating-base robot of LEG, --robot or --urdf (e.g. "
                        "'solo12 --whole'; a URDF with two legs or more is one anyway)")
    parser.add_argument("--standing", metavar="JOINT=ANGLE[,JOINT=ANGLE...]",
                        help="a whole robot's standing angles [rad] on top of its standing "
                        "posture (docs/robots.md)")
    parser.add_argument("--current", metavar="VX[,VY[,VZ]]",
                        help="a whole robot standing in this current [m/s] (one number: "
                        "along x; needs --water): the drag, the friction its feet hold, "
                        "the overturning and restoring moments and the critical current "
                        "(docs/crab-robot.md)")
    parser.add_argument("--posture", action="store_true",
                        help="with --current: also search the posture into the current "
                        "(lean, lower, widen) for the highest critical current "
                        "(docs/crab-robot.md, 'Posture into the current')")
    parser.add_argument("--mu", type=float, default=None,
                        help="the feet's friction coefficient of --current (default 0.5, "
                        "the walks' default)")
    if robot_info.ROBOT_NAMES:
        parser.epilog = (f"LEG may also name a bundled robot ({', '.join(robot_info.ROBOT_NAMES)}):"
                         f" its legs, bodies' volumes, dry and submerged weight; with "
                         f"--terrain its rest pose on the terrain")


def _number(x: float) -> float | None:
    """A JSON number: None for inf or NaN (strict JSON has neither)."""
    x = float(x) + 0.0  # no -0.0
    return x if math.isfinite(x) else None


def _vector(x: Any) -> list[float | None]:
    return [_number(v) for v in np.asarray(x, dtype=float).ravel()]


def leg_info(leg: Leg) -> dict[str, Any]:
    """The leg as JSON-ready data: what :meth:`Leg.summary` prints, by key.

    Infinite limits are ``null``.
    """
    return {
        "name": leg.name, "source": str(leg.source), "p": leg.p,
        "gravity": _vector(leg.gravity),
        "joints": [{"name": name, "type": leg.joint_types[k], "lower": _number(leg.lower[k]),
                    "upper": _number(leg.upper[k]),
                    "velocity_limit": _number(leg.velocity_limit[k]),
                    "effort_limit": _number(leg.effort_limit[k])}
                   for k, name in enumerate(leg.joint_names)],
        "links": [{"name": link.name, "mass": _number(link.mass)} for link in leg.link_masses],
        "total_mass": _number(leg.total_mass),
    }


def _water_info(leg: Leg, preset: str) -> dict[str, Any]:
    from ..effects.water import DENSITY_PRESETS, hydrodynamics_from_geometry

    density = DENSITY_PRESETS[preset]
    g = float(np.linalg.norm(leg.gravity))
    records = hydrodynamics_from_geometry(leg.model, leg.collision_model)
    return {"preset": preset, "density": density, "links": [{
        "link": rec.link, "volume": _number(rec.volume),
        "buoyancy": _number(density * rec.volume * g),
        "centre_of_buoyancy": _vector(rec.centre_in_link),
        "added_mass": [_vector(row) for row in density * rec.added_mass],
        "drag_area": dict(zip(("cross", "axial", "isotropic"),
                              (_number(x) for x in rec.drag_summary()), strict=True)),
        "sources": dict(rec.sources), "shapes": list(rec.shapes)} for rec in records]}


def gait_info(leg: Leg, gait: str, foot: str | None = None) -> dict[str, Any]:
    """Where a ``--gait`` would put the foot path on ``leg``, as JSON-ready data.

    Keys: ``foot`` (frame name), ``foot_added`` (True when the frame is the last link's
    tip, added to the model), ``foot_joint`` (the joint that carries it), ``hip_origin``
    (the hip frame's origin in the base frame [m]; the hip frame has the base's axes),
    ``motion_basis`` (unit vectors, hip frame, of the plane or space the joints move the
    foot in), ``center`` (mid-stance foot point, hip frame [m]), ``center_default``
    (True when the gait did not give one), ``direction`` and ``up`` (hip frame), the gait's
    ``step``, ``height``, ``period``, ``duty``, ``phase``, ``speed`` and ``nodes``; and
    ``refused``: None, or the reason the path cannot be walked (the same as ``uwrctl run``
    would give, with the default centre when none was given), when its IK fails; then
    ``center``, ``direction`` and ``up`` are absent.

    Raises:
        ScenarioError, GaitError, FootFrameError: A bad ``--gait`` text or foot frame.
    """
    from ..scenario.sections.walking import parse_gait
    from ..walking import StepGait
    from ..walking.foot import foot_task_basis, hip_origin, leg_with_foot, resolve_foot
    from .walking import parse_gait_option

    table = parse_gait_option(gait)
    if foot is not None:
        table["foot"] = foot
    spec = parse_gait(table, "--gait")
    name, added = resolve_foot(leg, spec.foot)
    par = spec.parameters
    out: dict[str, Any] = {"foot": name, "foot_added": added is not None,
                           "step": par.step, "height": par.height, "period": par.period,
                           "duty": par.duty, "phase": par.phase, "speed": par.speed,
                           "nodes": spec.nodes, "center_default": spec.center is None,
                           "refused": None}
    # The frame, the hip and the foot's motion do not depend on the path: known even when
    # the path cannot be walked.
    foot_leg, _ = leg_with_foot(leg, spec.foot)
    model = foot_leg.model
    out.update(foot_joint=model.names[model.frames[model.getFrameId(name)].parentJoint],
               hip_origin=_vector(hip_origin(foot_leg)),
               motion_basis=[_vector(c) for c in foot_task_basis(foot_leg, name).T])
    try:
        reference = spec.gait_reference(leg)
    except WorkspaceError as exc:
        out["refused"] = str(exc)
        return out
    path = reference.path
    assert isinstance(path, StepGait)  # a GaitSpec walks a StepGait
    out.update(center=_vector(path.center), direction=_vector(path.direction),
               up=_vector(path.up))
    return out


def _gait_text(info: dict[str, Any]) -> str:
    def fmt(v: list) -> str:
        return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"

    how = "the last link's tip, added to the model" if info["foot_added"] else "of the model"
    lines = [f"  gait: foot frame '{info['foot']}' ({how}) on joint '{info['foot_joint']}'"]
    lines.append(f"    step {info['step']:.4g} m, height {info['height']:.4g} m, period "
                 f"{info['period']:.4g} s, duty {info['duty']:.4g}, phase {info['phase']:.4g}, "
                 f"speed {info['speed']:.4g} m/s, {info['nodes']} IK nodes per period")
    dims = len(info["motion_basis"])
    lines.append(f"    hip frame: origin {fmt(info['hip_origin'])} m in the base frame, "
                 f"the base's axes; the foot moves in {dims} dimensions"
                 + (", spanned by " + ", ".join(fmt(b) for b in info["motion_basis"])
                    if dims < 3 else ""))
    if "center" in info:
        source = ("default: the leg's own stance, the foot below the hip within its joint "
                  "limits" if info["center_default"] else "given")
        lines.append(f"    centre of the stance stroke {fmt(info['center'])} m in the hip frame "
                     f"({source}); walking direction {fmt(info['direction'])}, up "
                     f"{fmt(info['up'])}")
    if info["refused"]:
        lines.append(f"    cannot walk it: {info['refused']}")
    return "\n".join(lines)


def info_command(args: argparse.Namespace) -> int:
    """Print the leg's joints, types, limits, link masses and total mass (or the robot's)."""
    if robot_info.names_a_robot(args):
        return robot_info.robot_info_command(args)
    if getattr(args, "standing", None) is not None:
        from .usage import UsageError

        raise UsageError("--standing applies to a whole robot (crab-robot, solo12 --whole, a "
                         "robot's URDF), not to a leg")
    for option in ("current", "mu", "posture"):
        if getattr(args, option, None) not in (None, False):
            from .usage import UsageError

            raise UsageError(f"--{option} applies to a whole robot (crab-robot, solo12 "
                             f"--whole, a robot's URDF), not to a leg")
    if getattr(args, "terrain", None) is not None:
        from .usage import UsageError

        raise UsageError(f"--terrain applies to a whole robot "
                         f"({', '.join(robot_info.ROBOT_NAMES) or 'none bundled'}), not to "
                         f"the leg {args.leg or args.urdf or args.robot!r}")
    if args.foot is not None and args.gait is None:
        from ..exceptions import ScenarioError

        raise ScenarioError("--foot names the foot of a gait: give --gait too")
    leg = resolve_leg(args)
    gait = None if args.gait is None else gait_info(leg, args.gait, args.foot)
    if args.json:
        data = {**INFO_FORMAT, "leg": leg_info(leg)}
        if args.water is not None:
            data["water"] = _water_info(leg, args.water)
        if gait is not None:
            data["gait"] = gait
        print(json.dumps(data, indent=2, allow_nan=False))
        return 0
    print(leg.summary())
    water.print_water_info(args, leg)
    if gait is not None:
        print(_gait_text(gait))
    return 0
