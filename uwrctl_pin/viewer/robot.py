"""The whole robot in MeshCat: a static pose, and replays of a trajectory of configurations.

:class:`RobotViewer` draws a :class:`~uwrctl_pin.robot.Robot` on its floating base with its
own visual geometry (Pinocchio's ``MeshcatVisualizer`` under the ``robot`` node), a ground
(a flat slab at z = ground, or a terrain's triangle mesh: any object with ``to_mesh()``),
and optionally the water (:func:`~uwrctl_pin.viewer.water.add_water_scene`). A replay is a
trajectory of floating configurations q(t) (Pinocchio's convention, ``q = [x, y, z, qx, qy,
qz, qw, joints...]``), sampled at ``fps`` frames per second of its own time; with foot forces
(N, feet, 3) [N] each foot carries an arrow of the ground's force on it.
:meth:`RobotViewer.export_html` writes the replay as one self-contained HTML file (no
server needed to open it), with a JSON manifest (``<script id="uwrctl-robot-replay">``:
robot, links, geometry names, legs and feet, fps, frames, duration).

The camera is placed as in :mod:`.scene` (the ``/Cameras/default/rotated/<object>`` node's
``position``, world (x, y, z) written as (x, z, -y)).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Self

import numpy as np
import pinocchio as pin

from ..exceptions import NonFiniteError, ParameterError, ShapeError, UwrctlError
from ..files import atomic_write_text
from .scene import DEFAULT_FPS
from .server import (
    REPLY_TIMEOUT_MS,
    MeshcatServer,
    meshcat_visualizer_class,
    require_meshcat,
    zmq_module,
)

if TYPE_CHECKING:  # pragma: no cover
    import meshcat

    from ..robot.robot import Robot

__all__ = ["ROBOT_NODE", "GROUND_NODE", "FORCES_NODE", "RobotViewer", "show_robot",
           "export_robot_replay"]

#: Scene node of the robot (its visuals under ``robot/visuals/<geometry name>``).
ROBOT_NODE = "robot"
#: Scene node of the ground or terrain.
GROUND_NODE = "ground"
#: Scene node of the foot-force arrows (``forces/<leg>``).
FORCES_NODE = "overlays/foot_forces"

_GROUND_COLOR = 0x8A7F6A
_FORCE_COLOR = 0x2266DD
_FORCE_SCALE = 1.0 / 400.0  # [m/N] arrow length per newton
_FORCE_RADIUS = 0.03  # [m], more than the crab's tibia (0.022)
_HIDDEN = 1e-6


def _frames(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times from 0 at fps over [t[0], t[-1]] and the nearest sample of each."""
    n = int(math.floor(float(t[-1] - t[0]) * fps + 1e-9)) + 1
    times = np.arange(n) / fps
    target = t[0] + times
    right = np.clip(np.searchsorted(t, target), 0, len(t) - 1)
    left = np.clip(right - 1, 0, len(t) - 1)
    rows = np.where(np.abs(t[left] - target) <= np.abs(t[right] - target), left, right)
    return times, rows


def _arrow_parts(origin: np.ndarray, force: np.ndarray
                 ) -> tuple[np.ndarray, pin.Quaternion, np.ndarray]:
    """Position, rotation and scale taking meshcat's unit cylinder (along y) to the arrow."""
    length = float(np.linalg.norm(force)) * _FORCE_SCALE
    if length < 1e-9:
        return np.asarray(origin, dtype=float), pin.Quaternion.Identity(), np.full(3, _HIDDEN)
    direction = force / np.linalg.norm(force)
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), direction)
    return origin + 0.5 * length * direction, rotation, np.array([1.0, length, 1.0])


def _arrow_transform(origin: np.ndarray, force: np.ndarray) -> np.ndarray:
    """A transform taking meshcat's unit cylinder (along y, centred) to the force's arrow."""
    position, rotation, scale = _arrow_parts(origin, force)
    T = np.eye(4)
    T[:3, :3] = rotation.matrix() @ np.diag(scale)
    T[:3, 3] = position
    return T


class RobotViewer:
    """A MeshCat view of a whole robot: pose, replays, ground or terrain, foot forces.

    Args:
        robot: The robot (loaded with its visual geometry).
        viewer: An existing ``meshcat.Visualizer``; None starts a private server on
            127.0.0.1 that :meth:`close` stops.
        open_browser: Open the live view in the default browser.
        ground: Height [m] of a flat ground slab; None for none (ignored with ``terrain``).
        terrain: An object with ``to_mesh()`` (vertices (n, 3), faces (m, 3)): drawn as the
            ground (:class:`~uwrctl_pin.effects.terrain.Terrain`).
        water: Draw the water (seabed, surface; see :func:`.water.add_water_scene`) with
            this current [m/s], or None for a dry scene.

    Raises:
        OptionalDependencyError: meshcat is not installed.
        ParameterError: The robot has no visual geometry.
    """

    def __init__(self, robot: Robot, viewer: meshcat.Visualizer | None = None,
                 open_browser: bool = False, ground: float | None = 0.0, terrain: Any = None,
                 water: tuple[float, float, float] | None = None) -> None:
        meshcat = require_meshcat()
        visual_model = robot.visual_model
        if visual_model is None:
            raise ParameterError(f"robot '{robot.name}' has no visual geometry; load it with "
                                 f"geometry=True to view it")
        if terrain is not None and not callable(getattr(terrain, "to_mesh", None)):
            raise ParameterError(f"terrain must offer to_mesh() (a Terrain), got "
                                 f"{type(terrain).__name__}")
        self.robot = robot
        #: The visual geometry drawn (checked above: never None).
        self._visual_model: pin.GeometryModel = visual_model
        self._server: MeshcatServer | None = None
        self._closed = False
        if viewer is None:
            self._server = MeshcatServer()
            try:
                viewer = meshcat.Visualizer(zmq_url=self._server.zmq_url)
                viewer.window.zmq_socket.setsockopt(zmq_module().RCVTIMEO, REPLY_TIMEOUT_MS)
            except BaseException:
                self._server.stop()
                raise
        self.viewer = viewer
        try:
            self.url = viewer.url()
            self._viz = meshcat_visualizer_class()(robot.model, None, visual_model)
            self._viz.initViewer(viewer=viewer)
            self._viz.loadViewerModel(rootNodeName=ROBOT_NODE)
            self._q = robot.standing_configuration()
            self._add_ground(ground, terrain)
            if water is not None:
                from .water import add_water_scene

                span = self._span()
                seabed = -0.002 if ground is None else ground - 0.002
                surface = self._q[2] + span
                if terrain is not None:  # the water's seabed slab below the terrain's mesh
                    heights = np.asarray(terrain.to_mesh().vertices)[:, 2]
                    seabed = float(heights.min()) - 0.002
                    surface = max(surface, float(heights.max()) + span)
                add_water_scene(viewer, seabed_z=seabed, surface_z=surface, size=4.0 * span,
                                current=tuple(water), arrow_origin=(-span, 0.0, span),
                                arrow_scale=0.5 * span)
            self._last_replay: dict[str, Any] = {}
            self.set_camera()
            self.display(self._q)
            if open_browser:
                viewer.open()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ basics
    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"RobotViewer({self.robot.name!r}, url={self.url!r})"

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """Names of the visual geometry objects (nodes ``robot/visuals/<name>``)."""
        return tuple(obj.name for obj in self._visual_model.geometryObjects)

    @property
    def link_names(self) -> tuple[str, ...]:
        """The robot's links (body frames) that carry visual geometry."""
        frames = self.robot.model.frames
        seen: list[str] = []
        for obj in self._visual_model.geometryObjects:
            name = frames[obj.parentFrame].name
            if name not in seen:
                seen.append(name)
        return tuple(seen)

    def close(self) -> None:
        """Disconnect and stop the private server, if any (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._server is not None:
            with contextlib.suppress(Exception):
                self.viewer.window.zmq_socket.close(linger=0)
            self._server.stop()

    def _check_open(self) -> None:
        if self._closed:
            raise UwrctlError("this RobotViewer is closed")

    def _span(self) -> float:
        feet = np.array(list(self.robot.foot_positions(self._q).values()))
        return max(float(np.max(np.linalg.norm(feet[:, :2] - self._q[:2], axis=1))), 0.3)

    # ------------------------------------------------------------------ scene
    def _add_ground(self, ground: float | None, terrain: Any) -> None:
        import meshcat.geometry as mg

        material = mg.MeshLambertMaterial(color=_GROUND_COLOR, opacity=1.0)
        if terrain is not None:
            mesh = terrain.to_mesh()
            vertices = np.asarray(mesh.vertices, dtype=np.float32)
            faces = np.asarray(mesh.faces, dtype=np.uint32)
            self.viewer[GROUND_NODE].set_object(mg.TriangularMeshGeometry(vertices, faces),
                                                material)
        elif ground is not None:
            if not math.isfinite(float(ground)):
                raise ParameterError(f"ground must be a finite height [m], got {ground!r}")
            side = 8.0 * self._span()
            self.viewer[GROUND_NODE].set_object(mg.Box([side, side, 0.01]), material)
            T = np.eye(4)
            T[2, 3] = float(ground) - 0.005
            self.viewer[GROUND_NODE].set_transform(T)

    def set_camera(self, position: np.ndarray | list[float] | None = None) -> None:
        """Place the camera (looking at the world origin); default from the robot's span."""
        self._check_open()
        if position is None:
            span = self._span()
            position = np.array([1.6 * span, -2.4 * span, 1.6 * span])
        x, y, z = (float(c) for c in np.asarray(position, dtype=float).reshape(3))
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    # ------------------------------------------------------------------ display
    def display(self, q: np.ndarray | list[float]) -> None:
        """Show the robot at the floating configuration q (nq,).

        Raises:
            ShapeError, NonFiniteError, ParameterError: q of the wrong size, not finite, or
                without a unit quaternion.
        """
        self._check_open()
        q = self.robot.check_configuration(q)
        self._q = q.copy()
        self._viz.display(q)

    def show_foot_forces(self, forces: np.ndarray | list[list[float]],
                         q: np.ndarray | None = None) -> None:
        """Draw the ground's force on each foot [N] (rows in the legs' order) as arrows."""
        self._check_open()
        forces = self._force_rows(np.asarray(forces, dtype=float)[None])[0]
        feet = self.robot.foot_positions(self._q if q is None else q)
        for (leg, origin), force in zip(feet.items(), forces, strict=True):
            self._arrow(leg).set_transform(_arrow_transform(origin, force))

    def _arrow(self, leg: str) -> Any:
        import meshcat.geometry as mg

        node = self.viewer[f"{FORCES_NODE}/{leg}"]
        # Wider than a leg: the force of a vertical leg's foot runs up along the leg.
        node.set_object(mg.Cylinder(1.0, _FORCE_RADIUS),
                        mg.MeshPhongMaterial(color=_FORCE_COLOR, opacity=0.9))
        return node

    def _force_rows(self, forces: np.ndarray) -> np.ndarray:
        n = len(self.robot.legs)
        if forces.ndim != 3 or forces.shape[1:] != (n, 3):
            raise ShapeError(f"foot forces must have shape (N, {n}, 3) (one row per leg: "
                             f"{', '.join(self.robot.legs)}), got {forces.shape[1:]} per sample")
        if not np.all(np.isfinite(forces)):
            raise NonFiniteError("foot forces hold NaN or inf")
        return forces

    # ------------------------------------------------------------------ replays
    def _trajectory(self, t: np.ndarray | list[float], q: np.ndarray | list[list[float]]
                    ) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        q = np.asarray(q, dtype=float)
        if t.ndim != 1 or len(t) == 0:
            raise ShapeError(f"t must have shape (N,) with N >= 1, got {t.shape}")
        if q.shape != (len(t), self.robot.nq):
            raise ShapeError(f"q must have shape ({len(t)}, {self.robot.nq}) for robot "
                             f"'{self.robot.name}', got {q.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
            raise NonFiniteError("a replay's t and q must be finite")
        if np.any(np.diff(t) <= 0):
            raise ParameterError("a replay's times must increase")
        norms = np.linalg.norm(q[:, 3:7], axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-6):
            k = int(np.argmax(np.abs(norms - 1.0)))
            raise ParameterError(f"q[{k}, 3:7] is not a unit quaternion (norm {norms[k]:.6g})")
        return t, q

    def record(self, t: np.ndarray | list[float], q: np.ndarray | list[list[float]],
               fps: float = DEFAULT_FPS, foot_forces: np.ndarray | None = None,
               play: bool = True) -> meshcat.animation.Animation:
        """Record a trajectory of configurations as a MeshCat animation and load it.

        Args:
            t: Sample times [s], increasing, shape (N,).
            q: Floating configurations, shape (N, nq) (Pinocchio's convention).
            fps: Frames per second of the trajectory's time; frame k is the sample nearest
                to ``t[0] + k / fps``.
            foot_forces: Ground force on each foot [N], shape (N, legs, 3), or None.
            play: Start playing once loaded.
        """
        self._check_open()
        import meshcat.animation as ma

        fps = float(fps)
        if not math.isfinite(fps) or fps <= 0:
            raise ParameterError(f"fps must be a positive number, got {fps!r}")
        t, q = self._trajectory(t, q)
        forces = None if foot_forces is None else \
            self._force_rows(np.asarray(foot_forces, dtype=float))
        if forces is not None and len(forces) != len(t):
            raise ShapeError(f"foot forces must have {len(t)} samples, got {len(forces)}")
        times, rows = _frames(t, fps)
        anim = ma.Animation(default_framerate=fps)
        real = self._viz.viewer
        try:
            for k, row in enumerate(rows):
                self._viz.viewer = anim.at_frame(real, k)
                self._viz.display(q[row])
        finally:
            self._viz.viewer = real
        if forces is not None:
            nodes = {leg: self._arrow(leg) for leg in self.robot.legs}
            for k, row in enumerate(rows):
                feet = self.robot.foot_positions(q[row])
                for j, leg in enumerate(self.robot.legs):
                    # An animation's set_transform keeps only position and quaternion (the
                    # arrow's length is its scale): the three tracks one by one.
                    position, rotation, scale = _arrow_parts(feet[leg], forces[row, j])
                    frame = anim.at_frame(nodes[leg], k)
                    frame.set_property("position", "vector3", position.tolist())
                    frame.set_property("quaternion", "quaternion",
                                       rotation.coeffs().tolist())  # (x, y, z, w)
                    frame.set_property("scale", "vector3", scale.tolist())
        self.display(q[rows[-1]])
        self.viewer.set_animation(anim, play=play, repetitions=1)
        self._last_replay = {
            "robot": self.robot.name,
            "links": list(self.link_names),
            "geometry": list(self.geometry_names),
            "legs": {name: {"joints": list(leg.joints), "foot": leg.foot}
                     for name, leg in self.robot.legs.items()},
            "fps": fps,
            "frames": int(len(rows)),
            "t0": float(t[0]),
            "duration": float(times[-1]),
            "foot_forces": forces is not None,
            "nodes": {"robot": ROBOT_NODE, "ground": GROUND_NODE, "forces": FORCES_NODE},
        }
        return anim

    def export_html(self, t: np.ndarray | list[float], q: np.ndarray | list[list[float]],
                    path: str | os.PathLike, fps: float = DEFAULT_FPS,
                    foot_forces: np.ndarray | None = None) -> Path:
        """Write a self-contained HTML replay of a trajectory (opens from file://).

        The page embeds MeshCat's viewer, the robot's geometry, the ground and the
        animation of :meth:`record`, plus the JSON manifest; written atomically.
        """
        self._check_open()
        self.record(t, q, fps=fps, foot_forces=foot_forces, play=True)
        html = self.viewer.static_html()
        name = self.robot.name.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
        html = html.replace("<title>MeshCat</title>",
                            f"<title>{name} replay (uwrctl_pin)</title>", 1)
        manifest = json.dumps(self._last_replay).replace("</", "<\\/")
        head, body_end, tail = html.rpartition("</body>")
        if body_end:
            html = (f'{head}<script type="application/json" id="uwrctl-robot-replay">'
                    f"{manifest}</script>\n{body_end}{tail}")
        path = Path(path)
        atomic_write_text(path, html)
        return path


def show_robot(robot: Robot, q: np.ndarray | None = None, **options: Any) -> RobotViewer:
    """Open a live view of the robot (127.0.0.1) at q, default standing; options of the viewer."""
    viewer = RobotViewer(robot, **options)
    try:
        if q is not None:
            viewer.display(q)
    except BaseException:
        viewer.close()
        raise
    return viewer


def export_robot_replay(robot: Robot, t: np.ndarray | list[float],
                        q: np.ndarray | list[list[float]], path: str | os.PathLike,
                        fps: float = DEFAULT_FPS, foot_forces: np.ndarray | None = None,
                        **options: Any) -> Path:
    """Write a self-contained HTML replay of a robot's trajectory (a private server meanwhile).

    Args:
        robot: The robot, with its visual geometry.
        t, q: Times [s] (N,) and floating configurations (N, nq).
        path: Output HTML file.
        fps: Frames per second of the trajectory's time.
        foot_forces: Ground force on each foot [N], (N, legs, 3), or None.
        options: Of :class:`RobotViewer` (ground, terrain, water).
    """
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the private URL
        viewer = RobotViewer(robot, **options)
    with viewer:
        return viewer.export_html(t, q, path, fps=fps, foot_forces=foot_forces)
