"""Walking overlays for a meshcat scene: the seabed, the foot paths and the contact force.

:func:`add_walking_scene` draws into any ``meshcat.Visualizer`` (e.g. a
:class:`~uwrctl_pin.viewer.LegViewer`'s ``viewer``) what a walking run logged:

* the seabed: a thin slab at the contact's seabed height, seen from the hip (the scene is
  the fixed-base leg; on the rig the hip rides a slider, so the seabed moves by minus the
  slider's travel: animated when an animation is given);
* the desired foot path (one gait cycle) and the measured foot trace, as lines;
* the contact force: an arrow (a cylinder along the force, ``force_scale`` m per N) at the
  foot, keyframed per replay frame into ``animation`` (a ``meshcat.animation.Animation``),
  else shown at the last sample.

Everything goes under ``/walking`` (:data:`WALKING_NODE`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import InputError

if TYPE_CHECKING:
    from ..sim.result import SimulationResult

__all__ = ["WALKING_NODE", "add_walking_scene", "force_arrow_transform"]

WALKING_NODE = "walking"
_SEABED_COLOR = 0x8A7B5C
_DESIRED_COLOR = 0x888888
_FOOT_COLOR = 0x2266CC
_FORCE_COLOR = 0xCC2222


def force_arrow_transform(point: ArrayLike, force: ArrayLike,
                          scale: float) -> tuple[np.ndarray, float]:
    """(4x4 transform, length [m]) of a unit cylinder (meshcat: along y) showing ``force``.

    The cylinder's axis points along the force, its base at ``point``; its length is
    ``scale |force|`` (applied as a y scale by the caller).
    """
    point, force = np.asarray(point, float), np.asarray(force, float)
    magnitude = float(np.linalg.norm(force))
    T = np.eye(4)
    length = scale * magnitude
    if magnitude < 1e-12:
        T[:3, 3] = point
        return T, 0.0
    y = force / magnitude
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    T[:3, 3] = point + 0.5 * length * y  # the cylinder is centred on its origin
    return T, length


def _seabed_height(result: SimulationResult) -> float | None:
    for effect in result.info.get("plant", {}).get("effects", []):
        if effect.get("effect") == "contact":
            return float(effect["seabed"]["height"])
    return None


def add_walking_scene(vis: Any, result: SimulationResult, origin: ArrayLike = (0.0, 0.0, 0.0),
                      animation: Any = None,
                      fps: float = 30.0, force_scale: float | None = None,
                      seabed_size: float = 1.0) -> dict[str, Any]:
    """Draw the seabed, the foot paths and the contact force of a walking run into ``vis``.

    Args:
        vis: A ``meshcat.Visualizer`` (or anything with its ``[]``/``set_object``/
            ``set_transform``/``set_property`` and ``path``).
        result: A walking run (its ``extras`` hold ``foot_position``/``foot_desired``).
        origin: The hip's origin in the scene [m] (:func:`uwrctl_pin.walking.hip_origin`).
        animation: A ``meshcat.animation.Animation`` to keyframe the force and the seabed
            into, one frame per ``1/fps`` s from ``result.t[0]``; None draws the last sample.
        fps: Frame rate of ``animation``.
        force_scale: Arrow length per newton [m/N]; default 0.15 m for the peak force.
        seabed_size: Side of the seabed slab [m].

    Returns:
        What was drawn: node names and the number of animation frames.
    """
    import meshcat.geometry as mg
    import meshcat.transformations as mt

    extras = result.extras
    if "foot_position" not in extras or "foot_desired" not in extras:
        raise InputError("the run has no foot path to draw (run a scenario with [gait])")
    origin = np.asarray(origin, dtype=float).reshape(3)
    root = vis[WALKING_NODE]
    t = np.asarray(result.t, dtype=float)
    foot = extras["foot_position"] + origin
    desired = extras["foot_desired"] + origin
    drawn: dict[str, Any] = {"nodes": []}
    period = float(result.info.get("world", {}).get("gait", {}).get("period", t[-1] - t[0]))
    one_cycle = desired[t <= t[0] + period]
    root["desired_path"].set_object(mg.Line(
        mg.PointsGeometry(one_cycle.T.astype(np.float32)),
        mg.LineBasicMaterial(color=_DESIRED_COLOR, linewidth=3)))
    step = max(1, len(foot) // 4000)
    root["foot_trace"].set_object(mg.Line(
        mg.PointsGeometry(foot[::step].T.astype(np.float32)),
        mg.LineBasicMaterial(color=_FOOT_COLOR, linewidth=2)))
    drawn["nodes"] += ["desired_path", "foot_trace"]

    slider = extras.get("passive_q")
    slider = np.zeros(len(t)) if slider is None else np.asarray(slider).reshape(len(t), -1)[:, 0]
    height = _seabed_height(result)
    centre = np.array([np.mean(desired[:, 0]), np.mean(desired[:, 1])])
    if height is not None:
        thickness = 0.01
        root["seabed"].set_object(
            mg.Box([seabed_size, seabed_size, thickness]),
            mg.MeshLambertMaterial(color=_SEABED_COLOR, opacity=0.7, transparent=True))
        drawn["nodes"].append("seabed")

    def seabed_transform(k: int) -> np.ndarray:
        return mt.translation_matrix([centre[0], centre[1],
                                      height - slider[k] - 0.5 * thickness])

    forces = extras.get("contact_force")
    if forces is not None:
        forces = np.asarray(forces).reshape(len(t), -1, 3).sum(axis=1)
        peak = float(np.max(np.linalg.norm(forces, axis=1), initial=0.0))
        scale = force_scale if force_scale is not None else (0.15 / peak if peak > 0 else 0.0)
        root["force"].set_object(mg.Cylinder(1.0, 0.006),
                                 mg.MeshLambertMaterial(color=_FORCE_COLOR))
        drawn["nodes"].append("force")
        drawn["force_scale"] = scale

    def draw(target: Any, k: int, keyframe: bool) -> None:
        if height is not None:
            target["seabed"].set_transform(seabed_transform(k))
        if forces is not None:
            T, length = force_arrow_transform(foot[k], forces[k], scale)
            target["force"].set_transform(T)
            size = [1.0, max(length, 1e-6), 1.0]
            if keyframe:  # an animation frame's property takes its three.js type
                target["force"].set_property("scale", "vector3", size)
            else:
                target["force"].set_property("scale", size)

    if animation is None:
        draw(root, len(t) - 1, False)
        drawn["frames"] = 0
        return drawn
    frame_times = np.arange(t[0], t[-1] + 1e-12, 1.0 / fps)
    rows = np.clip(np.searchsorted(t, frame_times), 0, len(t) - 1)
    draw(root, int(rows[0]), False)
    for k, row in enumerate(rows):
        draw(animation.at_frame(vis, k)[WALKING_NODE], int(row), True)
    drawn["frames"] = len(rows)
    return drawn
