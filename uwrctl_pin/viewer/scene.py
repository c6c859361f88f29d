"""The live scene of a leg in MeshCat: the leg, the reference ghost, the foot trace, faults.

The leg is drawn with its own visual geometry (the boxes, cylinders and spheres of the
bundled URDFs, the STL/DAE meshes of example-robot-data) through Pinocchio's
``pinocchio.visualize.MeshcatVisualizer``. On top of it:

* a translucent ghost of the leg at the reference ``q_d`` (a second MeshcatVisualizer on
  the same scene, under the ``reference`` node, opacity 0.3; it holds only the geometry the
  leg's joints move, since the rest coincides with the leg);
* the foot trace of the reference, a line through the foot's world positions;
* a red sphere at the foot where each fault starts.

Camera: Pinocchio 4.1's ``setCameraPosition`` and ``captureImage`` fail with meshcat 0.3.2
(the methods they call do not exist there), so the camera is placed by setting the
``position`` property of the ``/Cameras/default/rotated/<object>`` node, in that node's
frame: world (x, y, z) is (x, z, -y) there. The camera looks at the world origin (the
leg's base).

Replays of a run are added by :class:`uwrctl_pin.viewer.replay.LegViewer`.
"""

from __future__ import annotations

import contextlib
import math
from typing import TYPE_CHECKING, Any, Self

import numpy as np
import pinocchio as pin

from ..exceptions import NonFiniteError, ParameterError, ShapeError, UwrctlError
from .server import (
    REPLY_TIMEOUT_MS,
    MeshcatServer,
    meshcat_visualizer_class,
    require_meshcat,
    zmq_module,
)

if TYPE_CHECKING:  # pragma: no cover
    import meshcat

    from ..legs.leg import Leg
    from ..sim.result import SimulationResult

__all__ = [
    "DEFAULT_FPS",
    "FAULT_NODE",
    "GHOST_OPACITY",
    "LEG_NODE",
    "LegScene",
    "REFERENCE_NODE",
    "TRACE_NODE",
]

#: Default frame rate of replays [frames per second of simulation time].
DEFAULT_FPS = 30
#: Scene node of the leg (its visuals are under ``leg/visuals/<geometry name>``).
LEG_NODE = "leg"
#: Scene node of the reference ghost (``reference/visuals/<geometry name>``).
REFERENCE_NODE = "reference"
#: Scene node of the reference's foot trace.
TRACE_NODE = "overlays/foot_trace"
#: Scene node holding one ``fault_<k>`` marker per fault onset.
FAULT_NODE = "overlays/faults"
#: Opacity of the reference ghost.
GHOST_OPACITY = 0.3

_GHOST_RGBA = (0.15, 0.75, 0.35, GHOST_OPACITY)
_TRACE_COLOR = 0x22AA44
_FAULT_COLOR = 0xE02020
_MAX_TRACE_POINTS = 2000
_FAULT_PULSE = 0.5  # [s] the marker shrinks from 2x to 1x over this time after the onset
_HIDDEN_SCALE = 1e-6
_SERVER_TIMEOUT = 30.0  # [s] to start the server
_REPLY_TIMEOUT_MS = 120_000  # a reply from the server (get_scene of a mesh-heavy scene)
_MARKER_OPACITY = 0.85


def _moving_geometry(visuals: pin.GeometryModel) -> pin.GeometryModel:
    """Copy of the visuals the leg's joints move (parent joint > 0), all translucent."""
    ghost = pin.GeometryModel()
    for obj in visuals.geometryObjects:
        if obj.parentJoint > 0:
            copy = obj.copy()
            copy.overrideMaterial = True  # DAE meshes take the ghost material only then
            ghost.addGeometryObject(copy)
    return ghost


def _foot_point(leg: Leg) -> tuple[int, np.ndarray]:
    """(joint id, point in that joint's frame) of the leg's foot.

    The foot is the point the last joint carries farthest from its axis origin, among the
    origins of the last joint's body frames (``leg.frame_positions`` reports these) and of
    its visuals: the foot frame of example-robot-data legs, the tip sphere of the bundled
    legs (whose last body frame sits on the knee axis).
    """
    model = leg.model
    joint = model.njoints - 1
    candidates = [np.zeros(3)]
    for frame in model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY:
            candidates.append(np.array(frame.placement.translation))
    if leg.visual_model is not None:
        for obj in leg.visual_model.geometryObjects:
            if obj.parentJoint == joint:
                candidates.append(np.array(obj.placement.translation))
    best = max(candidates, key=lambda p: float(np.linalg.norm(p)))
    return joint, best


# --------------------------------------------------------------------------- scene
class LegScene:
    """A live MeshCat view of one leg: display, reference ghost, foot trace, fault marks.

    The base of :class:`~uwrctl_pin.viewer.replay.LegViewer`, which adds replays of runs.

    Attributes:
        leg: The leg shown.
        viewer: The ``meshcat.Visualizer`` (scene root ``/meshcat``).
        url: Address of the live view (``http://127.0.0.1:<port>/static/``).
        ghost: Whether the reference ghost is drawn.
    """

    def __init__(
        self,
        leg: Leg,
        viewer: meshcat.Visualizer | None = None,
        open_browser: bool = False,
        ghost: bool = True,
    ):
        """Start a meshcat server on 127.0.0.1 (unless ``viewer`` is given) and load the leg.

        Args:
            leg: The leg to show; it must have its visual geometry (``geometry=True``).
            viewer: An existing ``meshcat.Visualizer`` to draw into; None starts a private
                server that :meth:`close` stops.
            open_browser: Open the live view in the default web browser.
            ghost: Load the translucent reference ghost (shown by :meth:`show_reference`,
                :meth:`animate`, :meth:`record`).

        Raises:
            OptionalDependencyError: meshcat is not installed.
            ParameterError: The leg has no visual geometry.
            UwrctlError: The meshcat server cannot be started.

        """
        meshcat = require_meshcat()
        if leg.visual_model is None:
            raise ParameterError(f"leg '{leg.name}' has no visual geometry; load it with "
                                 f"geometry=True to view it")
        self.leg = leg
        self._visuals: pin.GeometryModel = leg.visual_model
        self.ghost = bool(ghost)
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
        self.url = ""
        try:
            self._load(viewer, open_browser)
        except BaseException:
            self.close()
            raise

    def _load(self, viewer: Any, open_browser: bool) -> None:
        self.url = viewer.url()

        leg = self.leg
        visualizer = meshcat_visualizer_class()
        self._data = leg.model.createData()
        self._foot_joint, self._foot_local = _foot_point(leg)
        self._viz = visualizer(leg.model, None, leg.visual_model)
        self._viz.initViewer(viewer=viewer)
        self._viz.loadViewerModel(rootNodeName=LEG_NODE)
        self._ghost = None
        if self.ghost:
            moving = _moving_geometry(self._visuals)
            if moving.ngeoms:
                self._ghost = visualizer(leg.model, None, moving)
                self._ghost.initViewer(viewer=viewer)
                self._ghost.loadViewerModel(rootNodeName=REFERENCE_NODE,
                                            visual_color=list(_GHOST_RGBA))
                viewer[REFERENCE_NODE].set_property("visible", False)
        self._q = leg.neutral()
        self._n_markers = 0
        self._fault_times: list[float] = []
        self._last_replay: dict[str, Any] = {}
        self._last_result: SimulationResult | None = None
        self.set_camera()
        self.display(self._q)
        if open_browser:
            viewer.open()

    # ------------------------------------------------------------------ basics
    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.leg.name!r}, url={self.url!r})"

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """Names of the leg's visual geometry objects (scene nodes ``leg/visuals/<name>``)."""
        return tuple(obj.name for obj in self._visuals.geometryObjects)

    @property
    def moving_geometry_names(self) -> tuple[str, ...]:
        """Visual geometry objects the leg's joints move (the others are fixed to the base)."""
        return tuple(obj.name for obj in self._visuals.geometryObjects
                     if obj.parentJoint > 0)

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
            raise UwrctlError("this LegViewer is closed")

    # ------------------------------------------------------------------ camera
    def set_camera(self, position: np.ndarray | list[float] | None = None) -> None:
        """Place the camera, looking at the world origin (the leg's base).

        Args:
            position: World position [m]; None picks one from the leg's reach, on the side
                of the leg (the +y side for a leg on the robot's left, else -y).

        """
        self._check_open()
        if position is None:
            reach = self._reach()
            chain = self._chain_points()
            side = 1.0 if float(np.mean(chain[:, 1])) > 1e-3 else -1.0
            direction = np.array([0.3, side, 0.4])
            position = 1.6 * reach * direction / np.linalg.norm(direction)
        x, y, z = (float(c) for c in np.asarray(position, dtype=float).reshape(3))
        # The camera node's frame is the world turned +90 deg about x: (x, y, z) -> (x, z, -y).
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    # ------------------------------------------------------------------ live display
    def _foot(self, configuration: np.ndarray) -> np.ndarray:
        pin.forwardKinematics(self.leg.model, self._data, configuration)
        return np.array(self._data.oMi[self._foot_joint].act(self._foot_local))

    def foot_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions [m] of the foot, shape (N, 3).

        The foot is the point of the last link farthest from the last joint's origin among
        that link's body frames and visual origins: the foot frame of example-robot-data
        legs, the tip sphere of the bundled legs (whose last body frame is the knee).

        Args:
            q: Leg coordinates, shape (p,) or (N, p).

        """
        rows = np.atleast_2d(np.asarray(q, dtype=float))
        return np.array([self._foot(self.leg.configuration(row)) for row in rows])

    def display(self, q: np.ndarray | list[float]) -> None:
        """Show the leg at leg coordinates q (size p).

        Raises:
            ShapeError: q is not of size p.
            NonFiniteError: q holds NaN or inf.

        """
        self._check_open()
        config = self.leg.configuration(q)
        self._q = np.asarray(q, dtype=float).copy()
        self._viz.display(config)

    def show_reference(self, q_d: np.ndarray | list[float], trace: bool = True) -> None:
        """Show the reference: the translucent ghost and, for a trajectory, its foot trace.

        Args:
            q_d: Reference leg coordinates, one pose (p,) or a trajectory (N, p); the ghost
                takes the pose (the trajectory's first row) and the trace goes through the
                foot's positions along the trajectory (at most 2000 points).
            trace: Draw the foot trace of a trajectory.

        """
        self._check_open()
        rows = self._rows(q_d, "q_d")
        if self._ghost is not None:
            self._ghost.display(self.leg.configuration(rows[0]))
            self.viewer[REFERENCE_NODE].set_property("visible", True)
        if trace and len(rows) > 1:
            self._set_trace(rows)

    def hide_reference(self) -> None:
        """Hide the ghost and delete the foot trace."""
        self._check_open()
        if self._ghost is not None:
            self.viewer[REFERENCE_NODE].set_property("visible", False)
        self.viewer[TRACE_NODE].delete()

    def _rows(self, q: np.ndarray | list[float], name: str) -> np.ndarray:
        rows = np.asarray(q, dtype=float)
        if rows.ndim == 1:
            rows = rows[None, :]
        if rows.ndim != 2 or rows.shape[1] != self.leg.p or rows.shape[0] == 0:
            raise ShapeError(f"{name} must have shape ({self.leg.p},) or (N, {self.leg.p}) for "
                             f"leg '{self.leg.name}', got {np.shape(q)}")
        if not np.all(np.isfinite(rows)):
            raise NonFiniteError(f"{name} holds NaN or inf")
        return rows

    def _set_trace(self, rows: np.ndarray) -> None:
        import meshcat.geometry as mg

        step = max(1, math.ceil(len(rows) / _MAX_TRACE_POINTS))
        picked = rows[::step]
        if len(rows) and (len(rows) - 1) % step:
            picked = np.vstack([picked, rows[-1]])
        points = self.foot_positions(picked).T.astype(np.float32)
        self.viewer[TRACE_NODE].set_object(
            mg.Line(mg.PointsGeometry(points), mg.LineBasicMaterial(color=_TRACE_COLOR,
                                                                    linewidth=2))
        )

    def mark_fault(self, time: float) -> None:
        """Mark a fault onset at ``time`` [s] with a red sphere at the foot.

        In the live view the marker appears now, at the foot's place at ``time`` in the last
        animated or recorded result, else at the foot's current place. Replays built after
        this call (:meth:`record`, :meth:`export_html`) also show it, popping up at ``time``,
        besides the result's own fault onsets.

        Args:
            time: Fault onset [s], in the result's time.

        """
        self._check_open()
        time = float(time)
        if not math.isfinite(time):
            raise ParameterError(f"fault time must be finite, got {time!r}")
        if time not in self._fault_times:
            self._fault_times.append(time)
        result = self._last_result
        if result is not None and len(result.t):
            row = int(np.clip(np.searchsorted(result.t, time), 0, len(result.t) - 1))
            q = result.q[row]
            if not np.all(np.isfinite(q)):
                q = self._q
        else:
            q = self._q
        self._fault_marker(self._n_markers, self.foot_positions(q)[0], scale=1.0)
        self._n_markers += 1

    def clear_faults(self) -> None:
        """Delete the fault markers and forget the times given to :meth:`mark_fault`."""
        self._check_open()
        self._fault_times.clear()
        self._clear_faults()

    def _chain_points(self) -> np.ndarray:
        """World positions [m] of the leg's moving body frames and foot, at neutral."""
        neutral = self.leg.configuration(self.leg.neutral())
        pin.framesForwardKinematics(self.leg.model, self._data, neutral)
        pts = [np.array(self._data.oMf[i].translation)
               for i, frame in enumerate(self.leg.model.frames)
               if frame.type == pin.FrameType.BODY and frame.parentJoint > 0]
        pts.append(self._foot(neutral))
        return np.array(pts)

    def _reach(self) -> float:
        """Distance [m] from the base of the farthest body frame or foot, at least 0.2."""
        pts = list(self.leg.frame_positions(self.leg.neutral()).values())
        pts += list(self._chain_points())
        return max(float(np.max(np.linalg.norm(np.array(pts), axis=1))), 0.2)

    def _marker_radius(self) -> float:
        return 0.06 * self._reach()

    def _fault_marker(self, k: int, position: np.ndarray, scale: float) -> str:
        import meshcat.geometry as mg

        node = f"{FAULT_NODE}/fault_{k}"
        self.viewer[node].set_object(
            mg.Sphere(self._marker_radius()),
            mg.MeshPhongMaterial(color=_FAULT_COLOR, transparent=True, opacity=_MARKER_OPACITY),
        )
        transform = np.diag([scale, scale, scale, 1.0])
        transform[:3, 3] = position
        self.viewer[node].set_transform(transform)
        return node

    def _clear_faults(self) -> None:
        self.viewer[FAULT_NODE].delete()
        self._n_markers = 0
