"""Water in a meshcat scene: a seabed plane, a translucent surface and the current.

:func:`add_water_scene` draws into any ``meshcat.Visualizer`` (e.g. ``LegViewer.viewer``)
under ``/water``: a sand-coloured seabed box, a translucent blue surface slab and, when the
current is not zero, an arrow (a cylinder) along it whose length is proportional to its
speed. The lead wires it into the viewer; nothing else here touches the viewer's files.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError

__all__ = ["add_water_scene", "WATER_PATH"]

#: Scene path of everything this module draws.
WATER_PATH = "water"


def _rotation_z_to(direction: np.ndarray) -> np.ndarray:
    """A 3x3 rotation taking the y axis (meshcat cylinders' axis) to ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    d = direction / np.linalg.norm(direction)
    axis = np.cross(y, d)
    s, c = np.linalg.norm(axis), float(y @ d)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def add_water_scene(viewer: Any, seabed_z: float = -1.2, surface_z: float = 1.5,
                    size: float = 4.0, current: ArrayLike = (0.0, 0.0, 0.0),
                    arrow_origin: ArrayLike = (-1.5, 0.0, 1.0), arrow_scale: float = 2.0,
                    opacity: float = 0.18) -> None:
    """Draw the seabed, the water surface and the current into a meshcat scene.

    Args:
        viewer: A ``meshcat.Visualizer`` (or a LegViewer: its ``viewer`` is used).
        seabed_z, surface_z: Heights of the seabed and of the surface [m], seabed below.
        size: Side of both square slabs [m], > 0.
        current: World current [m/s]; an arrow is drawn when it is not zero.
        arrow_origin: Where the arrow starts [m].
        arrow_scale: Arrow length per m/s [m].
        opacity: Surface opacity in (0, 1].

    Raises:
        ParameterError: The seabed is not below the surface, or a size/opacity is invalid.
    """
    import meshcat.geometry as g
    import meshcat.transformations as tf

    vis = getattr(viewer, "viewer", viewer)
    if not seabed_z < surface_z:
        raise ParameterError(f"seabed_z ({seabed_z}) must be below surface_z ({surface_z})")
    if not size > 0 or not 0 < opacity <= 1:
        raise ParameterError(f"size must be > 0 and opacity in (0, 1], got {size}, {opacity}")
    root = vis[WATER_PATH]
    root["seabed"].set_object(g.Box([size, size, 0.02]),
                              g.MeshLambertMaterial(color=0xC2B280))
    root["seabed"].set_transform(tf.translation_matrix([0.0, 0.0, seabed_z - 0.01]))
    root["surface"].set_object(g.Box([size, size, 0.01]),
                               g.MeshPhongMaterial(color=0x2E6FBF, transparent=True,
                                                   opacity=float(opacity)))
    root["surface"].set_transform(tf.translation_matrix([0.0, 0.0, surface_z]))
    current = np.asarray(current, dtype=float).reshape(3)
    speed = float(np.linalg.norm(current))
    if speed > 0:
        length = arrow_scale * speed
        T = np.eye(4)
        T[:3, :3] = _rotation_z_to(current)
        T[:3, 3] = np.asarray(arrow_origin, dtype=float) + 0.5 * length * current / speed
        root["current"].set_object(g.Cylinder(length, 0.015),
                                   g.MeshLambertMaterial(color=0x1A3A8A))
        root["current"].set_transform(T)
    else:
        root["current"].delete()
