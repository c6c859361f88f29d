"""``--terrain SPEC`` of ``uwrctl info`` and ``uwrctl view`` for a whole robot.

SPEC is a one-line terrain (:mod:`uwrctl_pin.effects.terrain_spec`): ``flat``,
``flat:height=0.1``, ``slope:angle=5,direction=0`` (degrees), ``steps:rise=0.05,run=0.3,
count=3``, ``rough:rms=0.03,length=0.3,seed=1`` (plus ``extent``, ``resolution``). The
robot's rest pose on it comes from :func:`uwrctl_pin.effects.terrain_stance.stand_on_terrain`.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..effects.terrain import Terrain
from ..effects.terrain_spec import parse_terrain, terrain_spec
from ..effects.terrain_stance import TerrainStance, stand_on_terrain

if TYPE_CHECKING:  # pragma: no cover
    from ..robot.robot import Robot

__all__ = ["add_terrain_option", "terrain_from_args", "terrain_text", "stance_lines",
           "TERRAIN_HELP"]

#: The help text of ``--terrain``.
TERRAIN_HELP = ("the seabed a whole robot stands on: flat[:height=H], slope:angle=DEG"
                "[,direction=DEG], steps:rise=M,run=M[,count=N], rough:rms=M,length=M"
                "[,seed=N] (each with extent=M or MxM, steps and rough with resolution=M; "
                "docs/viewer.md)")


def add_terrain_option(parser: Any) -> None:
    """Add ``--terrain SPEC`` to a parser or an argument group."""
    parser.add_argument("--terrain", metavar="SPEC", help=TERRAIN_HELP)


def terrain_from_args(args: argparse.Namespace) -> Terrain | None:
    """The terrain of ``--terrain`` (None without it).

    Raises:
        TerrainSpecError: A bad spec (the message names the key and its value).
    """
    text = getattr(args, "terrain", None)
    return None if text is None else parse_terrain(text)


def _clean(x: float) -> float:
    """A number for printing: 0 for rounding noise (and no -0)."""
    return 0.0 if abs(x) < 1e-9 else x


def terrain_text(terrain: Terrain) -> str:
    """One line: the terrain's spec and its grid."""
    hf = terrain.heightfield
    nx, ny = hf.shape
    lx, ly = hf.size
    low, high = float(hf.heights.min()), float(hf.heights.max())
    return (f"terrain {terrain_spec(terrain)}: {terrain.name}, {lx:.4g} x {ly:.4g} m, "
            f"{nx} x {ny} nodes at {hf.spacing[0]:.4g} m, heights {low:.4g} .. {high:.4g} m")


def stance_lines(robot: Robot, terrain: Terrain, density: float = 0.0,
                 water: str | None = None) -> tuple[TerrainStance, list[str]]:
    """The robot's rest pose on the terrain and the lines ``uwrctl info`` prints about it.

    One fact per line: the terrain, the body's height and attitude, the feet that touch (and
    the clearance of the others), whether it stands, and the foot forces with the friction
    they need.
    """
    stance = stand_on_terrain(robot, terrain, density=density)
    where = f" in {water}" if water else " dry"
    roll, pitch = (_clean(math.degrees(a)) for a in stance.roll_pitch)
    lines = [f"  {terrain_text(terrain)}",
             f"  at rest on it{where}: body at z = {stance.height:.4g} m, "
             f"{stance.height_above_terrain:.4g} m above the terrain below it, roll "
             f"{roll:.3g} deg, pitch {pitch:.3g} deg"]
    others = {leg: gap for leg, gap in stance.gaps.items() if leg not in stance.touching}
    lines.append(f"  feet touching: {', '.join(stance.touching) or 'none'}"
                 + (" (the others " + ", ".join(f"{leg} {1e3 * gap:.3g}" for leg, gap
                                                 in others.items()) + " mm above)"
                    if others else ""))
    if not stance.stands:
        lines.append(f"  stands: no, {stance.reason}")
        return stance, lines
    lines.append(f"  stands: yes, its weight {stance.support_margin:.3g} m inside the "
                 f"support polygon of {len(stance.touching)} feet")
    size = [float(np.linalg.norm(f)) for f in stance.forces.values()]
    worst = max(stance.friction, key=lambda leg: stance.friction[leg])
    up = float(np.sum([f[2] for f in stance.forces.values()]))
    lines.append(f"  foot forces (Robot.stance_torques): {min(size):.4g} .. {max(size):.4g} N "
                 f"per foot, {up:.4g} N up in all")
    if stance.pulling:
        lines.append(f"  these forces pull on {', '.join(stance.pulling)} (the least-norm "
                     f"balance; pushing forces exist, the weight being inside the polygon)")
    else:
        lines.append(f"  friction needed: |F_t|/F_n up to {_clean(stance.friction[worst]):.3g} "
                     f"(at {worst}); the feet slip on a seabed of lower friction coefficient")
    return stance, lines
