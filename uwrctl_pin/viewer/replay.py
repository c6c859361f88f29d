"""Replays of a run: the live animation, MeshCat recordings and the self-contained HTML.

A replay is a MeshCat animation sampled at ``fps`` frames per second of simulation time
(never one frame per control tick: a 20 s run at dt = 1 ms would be 20 000 frames).
:meth:`LegViewer.export_html` writes it as one self-contained HTML file that opens from
``file://`` with no server, through the package's atomic writer.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import NonFiniteError, ParameterError, ShapeError
from ..files import atomic_write_text
from .scene import DEFAULT_FPS, FAULT_NODE, LEG_NODE, REFERENCE_NODE, TRACE_NODE, LegScene

if TYPE_CHECKING:  # pragma: no cover
    import meshcat
    import meshcat.animation

    from ..legs.leg import Leg
    from ..sim.result import SimulationResult

__all__ = ["LegViewer", "export_replay", "show_leg"]

_FAULT_PULSE = 0.5  # [s] the marker shrinks from 2x to 1x over this time after the onset
_HIDDEN_SCALE = 1e-6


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


# --------------------------------------------------------------------------- viewer
class LegViewer(LegScene):
    """A MeshCat view of one leg: the live scene of :class:`LegScene` plus replays of runs.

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

    # ------------------------------------------------------------------ replays
    def _replay_rows(self, result: SimulationResult, fps: float) -> tuple[
            float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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
        water = result.info.get("world", {}).get("water")
        if isinstance(water, dict) and water.get("preset", "") != "none" \
                and water.get("density", 1.0) > 0:
            # Under water: a seabed below the leg's reach, a translucent surface, the current.
            from .water import add_water_scene

            reach = max((float(np.linalg.norm(x)) for x in
                         self.leg.frame_positions(self.leg.neutral()).values()), default=1.0)
            current = water.get("current", (0.0, 0.0, 0.0))
            current = current if isinstance(current, list | tuple) and len(current) == 3 \
                else water.get("mean", (0.0, 0.0, 0.0))
            walking = any(name.endswith("foot_position") for name in result.extras)
            add_water_scene(self.viewer, seabed_z=-1.2 * reach - (10.0 if walking else 0.0),
                            surface_z=1.2 * reach + 0.2, size=4.0 * reach + 1.0,
                            current=current, arrow_origin=(-1.5 * reach, 0.0, reach),
                            arrow_scale=reach)
        if any(name.endswith("foot_position") for name in result.extras):
            # A walking run: the seabed, the foot path and the contact force.
            from ..walking import hip_origin, leg_with_foot
            from .walking import add_walking_scene

            add_walking_scene(self.viewer, result, origin=hip_origin(leg_with_foot(self.leg)[0]),
                              animation=anim, fps=fps)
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
        atomic_write_text(path, html)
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
