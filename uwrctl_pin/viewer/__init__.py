"""3-D view of a leg and replays of a run, in MeshCat (optional dependency ``meshcat``).

The room's modules:

* :mod:`~uwrctl_pin.viewer.server`: the meshcat server subprocess, bound to 127.0.0.1 only;
* :mod:`~uwrctl_pin.viewer.scene`: :class:`~uwrctl_pin.viewer.scene.LegScene`, the live
  scene (the leg in its own visual geometry, the reference ghost, the foot trace, fault
  markers, the camera);
* :mod:`~uwrctl_pin.viewer.replay`: :class:`LegViewer` (a LegScene that also plays,
  records and exports runs), :func:`show_leg` and :func:`export_replay`; a replay is a
  MeshCat animation sampled at ``fps`` frames per second of simulation time, and its HTML
  opens from ``file://`` with no server;
* :mod:`~uwrctl_pin.viewer.walking` and :mod:`~uwrctl_pin.viewer.water`: the seabed, foot
  paths and contact force, and the water of a replay;
* :mod:`~uwrctl_pin.viewer.robot`: a whole robot (``RobotViewer``, ``show_robot``,
  ``export_robot_replay``) with its terrain, water and foot forces.

The viewer is the top room with the CLI: it reads legs and results and nothing imports it
but the CLI. See ``docs/viewer.md``.
"""

from .replay import LegViewer, export_replay, show_leg
from .scene import (
    DEFAULT_FPS,
    FAULT_NODE,
    GHOST_OPACITY,
    LEG_NODE,
    REFERENCE_NODE,
    TRACE_NODE,
    LegScene,
)

__all__ = [
    "DEFAULT_FPS",
    "FAULT_NODE",
    "GHOST_OPACITY",
    "LEG_NODE",
    "LegScene",
    "LegViewer",
    "REFERENCE_NODE",
    "TRACE_NODE",
    "export_replay",
    "show_leg",
]
