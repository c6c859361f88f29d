"""3-D view of a leg and replays of a run, in MeshCat (optional dependency ``meshcat``).

The leg is drawn with its own visual geometry (the boxes, cylinders and spheres of the
bundled URDFs, the STL/DAE meshes of example-robot-data) through Pinocchio's
``pinocchio.visualize.MeshcatVisualizer``. On top of it:

* a translucent ghost of the leg at the reference ``q_d`` (a second MeshcatVisualizer on
  the same scene, under the ``reference`` node, opacity 0.3; it holds only the geometry the
  leg's joints move, since the rest coincides with the leg);
* the foot trace of the reference, a line through the foot's world positions;
* a red sphere at the foot where each fault starts, which pops up at the fault onset.

A replay is a MeshCat animation sampled at ``fps`` frames per second of simulation time
(never one frame per control tick: a 20 s run at dt = 1 ms would be 20 000 frames).
:meth:`LegViewer.export_html` writes it as one self-contained HTML file that opens from
``file://`` with no server.

Server: :class:`LegViewer` starts its own meshcat server in a subprocess bound to
127.0.0.1 only. meshcat 0.3.2's own ``meshcat.Visualizer()`` binds its ZeroMQ socket to
127.0.0.1 but its HTTP/websocket server to every interface (0.0.0.0 and ::), which would
expose the viewer to the network; the subprocess here runs meshcat's
``ZMQWebSocketBridge`` with the tornado ``listen`` address set to 127.0.0.1.

Camera: Pinocchio 4.1's ``setCameraPosition`` and ``captureImage`` fail with meshcat 0.3.2
(the methods they call do not exist there), so the camera is placed by setting the
``position`` property of the ``/Cameras/default/rotated/<object>`` node, in that node's
frame: world (x, y, z) is (x, z, -y) there. The camera looks at the world origin (the
leg's base).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import select
import subprocess
import sys
import tempfile
import time
import warnings
import weakref
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import (
    NonFiniteError,
    OptionalDependencyError,
    ParameterError,
    ShapeError,
    UwrctlError,
)
from ..files import atomic_write_text

if TYPE_CHECKING:  # pragma: no cover
    import meshcat
    import meshcat.animation

    from ..legs.leg import Leg
    from ..sim.result import SimulationResult

__all__ = [
    "DEFAULT_FPS",
    "FAULT_NODE",
    "GHOST_OPACITY",
    "LEG_NODE",
    "LegViewer",
    "REFERENCE_NODE",
    "TRACE_NODE",
    "export_replay",
    "show_leg",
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

_INSTALL_HINT = "the 3-D viewer needs meshcat: pip install meshcat"

# Run in a subprocess by _MeshcatServer: meshcat's server with its HTTP/websocket side on
# 127.0.0.1 only (meshcat's tornado ``app.listen(port)`` binds every interface), and an
# empty /favicon.ico instead of a 404.
_SERVER_SCRIPT = r"""
import os
import threading
import time

import tornado.web
from meshcat.servers.zmqserver import ZMQWebSocketBridge


def exit_with_parent(parent):
    # The server must not outlive the Python process that started it (even on SIGKILL).
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(0)


threading.Thread(target=exit_with_parent, args=(os.getppid(),), daemon=True).start()


class NoFavicon(tornado.web.RequestHandler):
    def get(self):
        self.set_status(204)  # not 404: Chromium would log it as a console error


class LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        app.add_handlers(r".*", [(r"/favicon\.ico", NoFavicon)])
        listen = app.listen

        def listen_loopback(port, **kwargs):
            kwargs.setdefault("address", "127.0.0.1")
            return listen(port, **kwargs)

        app.listen = listen_loopback
        return app


bridge = LoopbackBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
bridge.run()
"""


def _require_meshcat() -> Any:
    """Import meshcat (and the parts used here), or raise OptionalDependencyError."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        from pinocchio.visualize import MeshcatVisualizer  # noqa: F401
    except ImportError as exc:
        raise OptionalDependencyError(f"{_INSTALL_HINT} ({exc})") from exc
    return meshcat


def _meshcat_visualizer_class() -> type:
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


# --------------------------------------------------------------------------- server
class _MeshcatServer:
    """A meshcat server subprocess listening on 127.0.0.1 (ZeroMQ and HTTP)."""

    def __init__(self) -> None:
        self._log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_SCRIPT],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._log,
            bufsize=0,  # unbuffered, so that select() sees every line not yet read
            start_new_session=True,
        )
        self._finalizer = weakref.finalize(self, _MeshcatServer._stop, self.proc, self._log)
        try:
            self.zmq_url = self._read_value("zmq_url")
            self.web_url = self._read_value("web_url")
        except BaseException:
            self.stop()
            raise

    def _read_value(self, key: str) -> str:
        deadline = time.monotonic() + _SERVER_TIMEOUT
        stdout = self.proc.stdout
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise UwrctlError(f"the meshcat server did not start in {_SERVER_TIMEOUT:g} s"
                                  f"{self._stderr_tail()}")
            ready, _, _ = select.select([stdout], [], [], remaining)
            if not ready:
                continue
            line = stdout.readline().decode("utf-8", "replace").strip()
            if not line and self.proc.poll() is not None:
                raise UwrctlError(f"the meshcat server exited with code {self.proc.returncode}"
                                  f"{self._stderr_tail()}")
            if line.startswith(key + "="):
                return line[len(key) + 1:]

    def _stderr_tail(self) -> str:
        try:
            self._log.seek(0)
            text = self._log.read().decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return ":\n" + "\n".join(text.splitlines()[-10:]) if text else ""

    @staticmethod
    def _stop(proc: subprocess.Popen, log) -> None:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()
        log.close()

    def stop(self) -> None:
        """Stop the server (idempotent)."""
        self._finalizer()


# --------------------------------------------------------------------------- helpers
def _moving_geometry(leg: Leg) -> pin.GeometryModel:
    """Copy of the leg's visuals the leg's joints move (parent joint > 0), all translucent."""
    ghost = pin.GeometryModel()
    for obj in leg.visual_model.geometryObjects:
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


def _times_and_rows(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times (from 0) and the nearest sample of each, at fps over [t[0], t[-1]]."""
    duration = float(t[-1] - t[0])
    n_frames = int(math.floor(duration * fps + 1e-9)) + 1
    frame_times = np.arange(n_frames) / fps
    target = t[0] + frame_times
    right = np.clip(np.searchsorted(t, target), 0, len(t) - 1)
    left = np.clip(right - 1, 0, len(t) - 1)
    rows = np.where(np.abs(t[left] - target) <= np.abs(t[right] - target), left, right)
    return frame_times, rows


def _check_fps(fps: float) -> float:
    fps = float(fps)
    if not math.isfinite(fps) or fps <= 0:
        raise ParameterError(f"fps must be a positive number, got {fps!r}")
    return fps


def _atomic_write(path: Path, text: str) -> None:
    atomic_write_text(path, text)


# --------------------------------------------------------------------------- viewer
class LegViewer:
    """A MeshCat view of one leg: live display, reference ghost, fault marks, replays.

    Attributes:
        leg: The leg shown.
        viewer: The ``meshcat.Visualizer`` (scene root ``/meshcat``).
        url: Address of the live view (``http://127.0.0.1:<port>/static/``).
        ghost: Whether the reference ghost is drawn.

    Example:
        >>> viewer = LegViewer(paper_leg())          # doctest: +SKIP
        >>> viewer.display([0.3, -0.2])              # doctest: +SKIP
        >>> viewer.export_html(result, "run.html")   # doctest: +SKIP
        >>> viewer.close()                           # doctest: +SKIP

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
        meshcat = _require_meshcat()
        if leg.visual_model is None:
            raise ParameterError(f"leg '{leg.name}' has no visual geometry; load it with "
                                 f"geometry=True to view it")
        self.leg = leg
        self.ghost = bool(ghost)
        self._server: _MeshcatServer | None = None
        self._closed = False
        if viewer is None:
            self._server = _MeshcatServer()
            try:
                viewer = meshcat.Visualizer(zmq_url=self._server.zmq_url)
                viewer.window.zmq_socket.setsockopt(_zmq().RCVTIMEO, _REPLY_TIMEOUT_MS)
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
        visualizer = _meshcat_visualizer_class()
        self._data = leg.model.createData()
        self._foot_joint, self._foot_local = _foot_point(leg)
        self._viz = visualizer(leg.model, None, leg.visual_model)
        self._viz.initViewer(viewer=viewer)
        self._viz.loadViewerModel(rootNodeName=LEG_NODE)
        self._ghost = None
        if self.ghost:
            moving = _moving_geometry(leg)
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
    def __enter__(self) -> LegViewer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"LegViewer({self.leg.name!r}, url={self.url!r})"

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """Names of the leg's visual geometry objects (scene nodes ``leg/visuals/<name>``)."""
        return tuple(obj.name for obj in self.leg.visual_model.geometryObjects)

    @property
    def moving_geometry_names(self) -> tuple[str, ...]:
        """Visual geometry objects the leg's joints move (the others are fixed to the base)."""
        return tuple(obj.name for obj in self.leg.visual_model.geometryObjects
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
            mg.MeshPhongMaterial(color=_FAULT_COLOR, transparent=True, opacity=0.85),
        )
        transform = np.diag([scale, scale, scale, 1.0])
        transform[:3, 3] = position
        self.viewer[node].set_transform(transform)
        return node

    def _clear_faults(self) -> None:
        self.viewer[FAULT_NODE].delete()
        self._n_markers = 0

    # ------------------------------------------------------------------ replays
    def _replay_rows(self, result: SimulationResult, fps: float):
        fps = _check_fps(fps)
        t = np.asarray(result.t, dtype=float)
        q = np.asarray(result.q, dtype=float)
        q_d = np.asarray(result.q_d, dtype=float)
        p = self.leg.p
        if t.ndim != 1 or len(t) == 0:
            raise ShapeError(f"result.t must have shape (N,) with N >= 1, got {t.shape}")
        for name, x in (("q", q), ("q_d", q_d)):
            if x.shape != (len(t), p):
                raise ShapeError(f"result.{name} must have shape ({len(t)}, {p}) for leg "
                                 f"'{self.leg.name}', got {x.shape}")
        finite = np.all(np.isfinite(q), axis=1) & np.isfinite(t)
        if not finite[0]:
            raise NonFiniteError("result.q holds NaN or inf from its first sample on")
        if not np.all(finite):
            stop = int(np.argmin(finite))
            warnings.warn(f"result.q is not finite from t = {t[stop]:.6g} s on; the replay "
                          f"stops there", stacklevel=3)
            t, q, q_d = t[:stop], q[:stop], q_d[:stop]
        frame_times, rows = _times_and_rows(t, fps)
        return fps, t, q, q_d, frame_times, rows

    def _fault_schedule(self, result: SimulationResult, t: np.ndarray) -> list[float]:
        onsets = [float(x) for x in result.fault_onsets] + self._fault_times
        seen: list[float] = []
        for onset in sorted(onsets):
            if t[0] - 1e-12 <= onset <= t[-1] + 1e-12 and all(abs(onset - s) > 1e-9
                                                              for s in seen):
                seen.append(onset)
        return seen

    def animate(self, result: SimulationResult, fps: float = DEFAULT_FPS,
                realtime: bool = True) -> None:
        """Play a run in the live view, in simulation time.

        The leg follows ``result.q`` and the ghost ``result.q_d``, sampled at ``fps``; the
        reference's foot trace is drawn and each fault onset pops up a red marker.

        Args:
            result: The run; ``result.q`` must be in this leg's coordinates.
            fps: Frames per second of simulation time.
            realtime: Pace the frames at the run's own speed (else as fast as possible).

        """
        self._check_open()
        fps, t, q, q_d, frame_times, rows = self._replay_rows(result, fps)
        self._last_result = result
        self._prepare_overlays(q_d)
        faults = self._fault_schedule(result, t)
        self._clear_faults()
        shown = 0
        start = time.perf_counter()
        for frame_time, row in zip(frame_times, rows, strict=True):
            self.display(q[row])
            if self._ghost is not None and np.all(np.isfinite(q_d[row])):
                self._ghost.display(self.leg.configuration(q_d[row]))
            while shown < len(faults) and faults[shown] <= t[row] + 0.5 / fps:
                self._fault_marker(shown, self._foot_at(t, q, faults[shown]), scale=1.0)
                shown += 1
                self._n_markers = shown
            if realtime:
                delay = start + frame_time - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)

    def _foot_at(self, t: np.ndarray, q: np.ndarray, when: float) -> np.ndarray:
        row = int(np.clip(np.searchsorted(t, when), 0, len(t) - 1))
        return self.foot_positions(q[row])[0]

    def _prepare_overlays(self, q_d: np.ndarray) -> None:
        finite = np.all(np.isfinite(q_d), axis=1)
        self.viewer[TRACE_NODE].delete()
        if np.any(finite):
            self.show_reference(q_d[finite], trace=True)

    def record(self, result: SimulationResult, fps: float = DEFAULT_FPS,
               play: bool = True) -> meshcat.animation.Animation:
        """Record a run as a MeshCat animation, downsampled to ``fps``, and load it.

        Frame k is the sample nearest to ``t[0] + k / fps``; a run of duration D gives
        ``floor(D * fps) + 1`` frames. Geometry that does not move in the run (the base)
        gets no animation track. The live view shows the animation (its "Animations" menu
        plays, pauses and scrubs it) and :meth:`export_html` embeds it.

        Args:
            result: The run; ``result.q`` must be in this leg's coordinates.
            fps: Frames per second of simulation time (the animation plays in sim time).
            play: Start playing once loaded.

        Returns:
            The ``meshcat.animation.Animation`` (also sent with ``set_animation``).

        """
        self._check_open()
        import meshcat.animation as ma

        fps, t, q, q_d, frame_times, rows = self._replay_rows(result, fps)
        self._last_result = result
        self.display(q[rows[0]])
        self._prepare_overlays(q_d)
        if self._ghost is not None and np.all(np.isfinite(q_d[rows[0]])):
            self._ghost.display(self.leg.configuration(q_d[rows[0]]))

        anim = ma.Animation(default_framerate=fps)
        pairs = [(self._viz, q)]
        if self._ghost is not None:
            pairs.append((self._ghost, q_d))
        for viz, signal in pairs:
            real = viz.viewer
            try:
                last = None
                for k, row in enumerate(rows):
                    if np.all(np.isfinite(signal[row])):
                        last = signal[row]
                    if last is None:
                        continue
                    viz.viewer = anim.at_frame(real, k)
                    viz.display(self.leg.configuration(last))
            finally:
                viz.viewer = real

        self._clear_faults()
        n_frames = len(rows)
        pulse = max(1, round(_FAULT_PULSE * fps))
        for j, onset in enumerate(self._fault_schedule(result, t)):
            node = self._fault_marker(j, self._foot_at(t, q, onset), scale=_HIDDEN_SCALE)
            k_on = int(np.clip(round((onset - t[0]) * fps), 0, n_frames - 1))
            frame = anim.at_frame(self.viewer, 0)[node]
            keys = [(0, _HIDDEN_SCALE)]
            if k_on > 0:
                keys += [(k_on - 1, _HIDDEN_SCALE)]
            keys += [(k_on, 2.0), (min(k_on + pulse, n_frames - 1), 1.0), (n_frames - 1, 1.0)]
            used: set[int] = set()
            for k, s in keys:
                if k in used:
                    continue
                used.add(k)
                frame.current_frame = k
                frame.set_property("scale", "vector3", [s, s, s])
        self._n_markers = len(self._fault_schedule(result, t))
        _drop_still_clips(anim)
        self.viewer.set_animation(anim, play=play, repetitions=1)
        self._last_replay = {
            "leg": self.leg.name,
            "joints": list(self.leg.joint_names),
            "geometry": list(self.geometry_names),
            "fps": fps,
            "frames": int(n_frames),
            "t0": float(t[0]),
            "duration": float(frame_times[-1]),
            "fault_onsets": self._fault_schedule(result, t),
            "nodes": {"leg": LEG_NODE, "reference": REFERENCE_NODE, "trace": TRACE_NODE,
                      "faults": FAULT_NODE},
        }
        return anim

    def export_html(self, result: SimulationResult, path: str | os.PathLike,
                    fps: float = DEFAULT_FPS) -> Path:
        """Write a self-contained HTML replay of a run (opens from file://, no server).

        The file embeds MeshCat's viewer (about 0.85 MB of JavaScript), the leg's geometry
        (meshes included) and the animation of :meth:`record` at ``fps``, plus a JSON
        manifest (``<script id="uwrctl-replay">``: leg, joints, geometry names, fps, frames,
        duration, fault onsets, scene nodes). It is written to a temporary file next to
        ``path`` and renamed over it, so a reader never sees half a file.

        Args:
            result: The run.
            path: Output file (its folder is created if missing).
            fps: Frames per second of simulation time.

        Returns:
            The path written.

        """
        self._check_open()
        self.record(result, fps=fps, play=True)
        html = self.viewer.static_html()
        title = f"<title>{_html_escape(self.leg.name)} replay (uwrctl_pin)</title>"
        html = html.replace("<title>MeshCat</title>", title, 1)
        manifest = json.dumps(self._last_replay).replace("</", "<\\/")
        head, body_end, tail = html.rpartition("</body>")  # the last one: the JS holds others
        if body_end:
            html = (f'{head}<script type="application/json" id="uwrctl-replay">{manifest}'
                    f"</script>\n{body_end}{tail}")
        path = Path(path)
        _atomic_write(path, html)
        return path


def _html_escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _drop_still_clips(anim: meshcat.animation.Animation) -> None:
    """Remove the clips whose every track holds one value (geometry that does not move)."""
    for path in list(anim.clips):
        clip = anim.clips[path]
        still = True
        for track in clip.tracks.values():
            values = np.asarray(track.values, dtype=float)
            if len(values) > 1 and np.ptp(values, axis=0).max() > 1e-12:
                still = False
                break
        if still:
            del anim.clips[path]


def _zmq() -> Any:
    import zmq

    return zmq


# --------------------------------------------------------------------------- functions
def show_leg(leg: Leg, q: np.ndarray | list[float] | None = None) -> LegViewer:
    """Open a live view of a leg (on 127.0.0.1) at q, default its neutral configuration.

    Args:
        leg: The leg, with its visual geometry.
        q: Leg coordinates (size p); None for ``leg.neutral()``.

    Returns:
        The viewer; its ``url`` is the page to open. Call ``close()`` when done.

    """
    viewer = LegViewer(leg, ghost=False)
    try:
        if q is not None:
            viewer.display(q)
    except BaseException:
        viewer.close()
        raise
    return viewer


def export_replay(result: SimulationResult, path: str | os.PathLike,
                  fps: float = DEFAULT_FPS, leg: Leg | None = None) -> Path:
    """Write a self-contained HTML replay of a run (a private server runs meanwhile).

    Args:
        result: The run.
        path: Output HTML file.
        fps: Frames per second of simulation time (30 keeps a 20 s run of the paper's leg
            at about 1.5 MB).
        leg: The leg of the run; default ``result.leg`` (a result loaded from disk has
            none: rebuild the leg and pass it).

    Returns:
        The path written.

    Raises:
        ParameterError: Neither ``leg`` nor ``result.leg`` is given.
        OptionalDependencyError: meshcat is not installed.

    """
    leg = leg if leg is not None else result.leg
    if leg is None:
        raise ParameterError("export_replay needs the run's leg: result.leg is None (results "
                             "loaded from disk do not keep it); pass leg=...")
    # The private server's URL is of no use to the caller: keep meshcat from printing it.
    with contextlib.redirect_stdout(io.StringIO()):
        viewer = LegViewer(leg, ghost=True)
    with viewer:
        return viewer.export_html(result, path, fps=fps)
