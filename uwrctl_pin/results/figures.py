"""Figures of one run in the manner of the paper's Figs. 7-12, drawn with matplotlib's Agg.

:func:`plot_errors` draws, for each joint, the tracking error inside its prescribed
performance envelope ``+-a_i(t)`` with a zoom on the steady state (Figs. 7, 8, 10, 11);
:func:`plot_torques` draws the commanded and the applied torque of each joint (Figs. 9, 12);
:func:`plot_run` writes both. Fault onsets are marked with vertical lines.

The figures are built on :class:`matplotlib.figure.Figure` with a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`, without pyplot, so importing or
calling this module never changes the user's matplotlib backend and needs no display. Files
are written atomically: to a temporary file in the target directory, then ``os.replace``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..exceptions import InputError, ParameterError, ShapeError
from .figure_file import DPI, image_format, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..sim.result import SimulationResult

__all__ = [
    "DEFAULT_ZOOM_START",
    "errors_figure",
    "plot_errors",
    "plot_run",
    "plot_torque_rate",
    "plot_torques",
    "torque_rate_figure",
    "torques_figure",
]

DEFAULT_ZOOM_START = 3.0
"""Default start of the steady-state zoom [s]; the zoom runs to the end of the run."""

_WIDTH = 11.0  # in
_ERROR_COLOR = "C3"
_ENVELOPE_COLOR = "C0"
_FAULT_COLOR = "0.35"


# --------------------------------------------------------------------------- helpers


def _checked(result: SimulationResult) -> tuple[np.ndarray, int]:
    """Check the arrays the figures draw; return the times and the number of joints."""
    t = np.asarray(result.t, dtype=float)
    if t.ndim != 1 or t.shape[0] < 2:
        raise ShapeError(f"result.t must have shape (N,) with N >= 2, got {t.shape}")
    if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0.0):
        raise InputError("result.t must be finite and strictly increasing")
    p = len(result.joint_names)
    if p == 0:
        raise ShapeError("result.joint_names is empty: the figures need at least one joint")
    for name in ("e", "bound", "tau", "tau_applied"):
        shape = np.shape(getattr(result, name))
        if shape != (t.shape[0], p):
            raise ShapeError(
                f"result.{name} must have shape {(t.shape[0], p)} (N samples, p joints), "
                f"got {shape}"
            )
    return t, p


def _units(result: SimulationResult, p: int) -> tuple[list[str], list[str]]:
    """Error and torque units of each joint: rad and N m, or m and N for prismatic joints."""
    types = getattr(getattr(result, "leg", None), "joint_types", None)
    if types is None or len(types) != p:
        types = ["revolute"] * p
    prismatic = [kind == "prismatic" for kind in types]
    return (
        ["m" if flag else "rad" for flag in prismatic],
        ["N" if flag else "N m" for flag in prismatic],
    )


def _text(s: Any) -> str:
    """Plain text for a label: a literal ``$`` must not start mathtext."""
    return str(s).replace("$", r"\$")


def _title(result: SimulationResult, what: str) -> str:
    parts = []
    for key in ("controller", "scenario", "leg"):
        value = result.info.get(key)
        if isinstance(value, dict):  # a controller's describe()
            value = value.get("controller")
        if value:
            parts.append(str(value))
    return what + (" - " + ", ".join(parts) if parts else "")


def _onsets(result: SimulationResult, t: np.ndarray) -> list[float]:
    return [float(tf) for tf in result.fault_onsets if t[0] <= tf <= t[-1]]


def _mark_faults(ax: Axes, onsets: list[float], label: bool) -> None:
    """Vertical line at each fault onset, with its time written at the top of the axes."""
    for tf in onsets:
        ax.axvline(tf, color=_FAULT_COLOR, linestyle=":", linewidth=1.3, zorder=1)
        if label:
            ax.text(
                tf, 0.98, f" fault {tf:g} s", transform=ax.get_xaxis_transform(),
                ha="left", va="top", fontsize=7, color=_FAULT_COLOR,
            )


def _draw_envelope(ax: Axes, t: np.ndarray, a: np.ndarray) -> bool:
    """Shade -a..a and dash its edges; non-finite bounds (no constraint) are left out."""
    a = np.where(np.isfinite(a), a, np.nan)
    if np.all(np.isnan(a)):
        return False
    ax.fill_between(t, -a, a, color=_ENVELOPE_COLOR, alpha=0.12, linewidth=0)
    ax.plot(t, a, color=_ENVELOPE_COLOR, linestyle="--", linewidth=0.9)
    ax.plot(t, -a, color=_ENVELOPE_COLOR, linestyle="--", linewidth=0.9)
    return True


def _zoom(t: np.ndarray, zoom: tuple[float, float] | None) -> tuple[float, float]:
    if zoom is None:
        if t[-1] > DEFAULT_ZOOM_START:
            return max(DEFAULT_ZOOM_START, float(t[0])), float(t[-1])
        return float(t[0] + 0.5 * (t[-1] - t[0])), float(t[-1])  # short run: its 2nd half
    try:
        z0, z1 = (float(z) for z in zoom)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"zoom must be (t_start, t_end) in s or None, got {zoom!r}") from exc
    if not (math.isfinite(z0) and math.isfinite(z1) and z0 < z1):
        raise ParameterError(f"zoom must be finite with t_start < t_end, got {zoom!r}")
    if not np.any((t >= z0) & (t <= z1)):
        raise ParameterError(
            f"zoom {zoom!r} holds no samples: the run covers t in [{t[0]:g}, {t[-1]:g}] s"
        )
    return z0, z1


def _fit_ylim(ax: Axes, values: np.ndarray) -> None:
    """Fit the y-limits to the finite values with a 10 % margin (a small band if flat)."""
    values = values[np.isfinite(values)]
    if values.size == 0:
        return
    lo, hi = float(values.min()), float(values.max())
    pad = 0.1 * (hi - lo)
    if pad == 0.0:
        pad = max(0.1 * abs(hi), 1e-9)
    ax.set_ylim(lo - pad, hi + pad)


def _figure(rows: int, row_height: float) -> Figure:
    fig = Figure(figsize=(_WIDTH, 0.9 + row_height * rows), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _row_height(p: int) -> float:
    return 2.4 if p <= 4 else 1.9


# --------------------------------------------------------------------------- figures


def plot_errors(
    result: SimulationResult,
    path: str | os.PathLike[str],
    zoom: tuple[float, float] | None = None,
) -> Path:
    """Write the figure of :func:`errors_figure` to ``path`` (Figs. 7, 8, 10, 11).

    Args:
        result: The run to draw.
        path: Output file; its suffix gives the format (``.png``, ``.pdf``, ``.svg``...).
            Parent directories are created.
        zoom: ``(t_start, t_end)`` of the zoom [s]; None means from
            :data:`DEFAULT_ZOOM_START` (3 s) to the end of the run (or the second half of a
            run shorter than that).

    Returns:
        The written path.

    Raises:
        ShapeError: the result's arrays do not match its ``t`` and ``joint_names``.
        InputError: ``result.t`` is not finite and strictly increasing.
        ParameterError: ``zoom`` is invalid or holds no samples, or the suffix is unknown.

    """
    image_format(path)
    return save_figure(errors_figure(result, zoom), path)


def errors_figure(result: SimulationResult, zoom: tuple[float, float] | None = None) -> Figure:
    """Draw each joint's tracking error inside its performance envelope (Figs. 7, 8, 10, 11).

    One row per joint, titled with the joint's name. Left: ``e_i(t)`` over the whole run
    inside the shaded envelope ``+-a_i(t)`` (dashed edges). Right: the same zoomed on the
    steady state, with the y-limits fitted to the error there. Fault onsets
    (``result.fault_onsets``) are dotted vertical lines labelled with their time. Bounds
    that are not finite (a controller without a performance bound) are not drawn.

    Args:
        result: The run to draw.
        zoom: ``(t_start, t_end)`` of the zoom [s]; None means from
            :data:`DEFAULT_ZOOM_START` (3 s) to the end of the run (or the second half of a
            run shorter than that).

    Returns:
        A :class:`~matplotlib.figure.Figure` on an Agg canvas; ``fig.axes`` holds, row by
        row, each joint's full-run axes then its zoom axes.

    Raises:
        ShapeError: the result's arrays do not match its ``t`` and ``joint_names``.
        InputError: ``result.t`` is not finite and strictly increasing.
        ParameterError: ``zoom`` is invalid or holds no samples.

    """
    t, p = _checked(result)
    z0, z1 = _zoom(t, zoom)
    e = np.asarray(result.e, dtype=float)
    bound = np.asarray(result.bound, dtype=float)
    unit, _ = _units(result, p)
    onsets = _onsets(result, t)
    in_zoom = (t >= z0) & (t <= z1)

    fig = _figure(p, _row_height(p))
    axes = fig.subplots(p, 2, squeeze=False, width_ratios=[3, 2], sharex="col")
    enveloped = False
    for i, name in enumerate(result.joint_names):
        full, detail = axes[i]
        for ax in (full, detail):
            enveloped |= _draw_envelope(ax, t, bound[:, i])
            ax.plot(t, e[:, i], color=_ERROR_COLOR, linewidth=1.0)
            ax.axhline(0.0, color="0.6", linewidth=0.5, zorder=0)
            ax.grid(True, linewidth=0.3, alpha=0.6)
            ax.set_ylabel(f"$e_{{{i + 1}}}$ [{unit[i]}]")
        _mark_faults(full, onsets, label=True)
        _mark_faults(detail, [tf for tf in onsets if z0 <= tf <= z1], label=True)
        full.set_title(_text(name), fontsize=10, loc="left")
        detail.set_title(f"{_text(name)}: zoom, t in [{z0:g}, {z1:g}] s", fontsize=9, loc="left")
        detail.set_xlim(z0, z1)
        _fit_ylim(detail, e[in_zoom, i])
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    full0 = axes[0, 0]
    full0.set_xlim(t[0], t[-1])

    handles: list[Any] = [Line2D([], [], color=_ERROR_COLOR, label="error $e_i(t)$")]
    if enveloped:
        handles.append(
            Patch(facecolor=_ENVELOPE_COLOR, alpha=0.25, edgecolor=_ENVELOPE_COLOR,
                  linestyle="--", label=r"bound $\pm a_i(t)$")
        )
    if onsets:
        handles.append(Line2D([], [], color=_FAULT_COLOR, linestyle=":", label="fault onset"))
    full0.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
    fig.suptitle(_text(_title(result, "Tracking errors")))
    return fig


def plot_torques(result: SimulationResult, path: str | os.PathLike[str]) -> Path:
    """Write the figure of :func:`torques_figure` to ``path`` (Figs. 9, 12).

    Args:
        result: The run to draw.
        path: Output file; its suffix gives the format. Parent directories are created.

    Returns:
        The written path.

    Raises:
        ShapeError: the result's arrays do not match its ``t`` and ``joint_names``.
        InputError: ``result.t`` is not finite and strictly increasing.
        ParameterError: the suffix is unknown.

    """
    image_format(path)
    return save_figure(torques_figure(result), path)


def torques_figure(result: SimulationResult) -> Figure:
    """Draw each joint's commanded torque and, dashed, the applied one (Figs. 9, 12).

    One row per joint, titled with the joint's name; the applied torque is the commanded
    one after the actuator faults and saturation. Fault onsets are dotted vertical lines.

    Args:
        result: The run to draw.

    Returns:
        A :class:`~matplotlib.figure.Figure` on an Agg canvas; ``fig.axes`` holds one axes
        per joint.

    Raises:
        ShapeError: the result's arrays do not match its ``t`` and ``joint_names``.
        InputError: ``result.t`` is not finite and strictly increasing.

    """
    t, p = _checked(result)
    tau = np.asarray(result.tau, dtype=float)
    applied = np.asarray(result.tau_applied, dtype=float)
    _, unit = _units(result, p)
    onsets = _onsets(result, t)

    fig = _figure(p, 0.85 * _row_height(p))
    axes = fig.subplots(p, 1, squeeze=False, sharex="col")[:, 0]
    for i, (ax, name) in enumerate(zip(axes, result.joint_names, strict=True)):
        ax.plot(t, tau[:, i], color="C0", linewidth=1.0)
        ax.plot(t, applied[:, i], color="C1", linestyle="--", linewidth=1.0)
        ax.grid(True, linewidth=0.3, alpha=0.6)
        _mark_faults(ax, onsets, label=True)
        ax.set_title(_text(name), fontsize=10, loc="left")
        ax.set_ylabel(rf"$\tau_{{{i + 1}}}$ [{unit[i]}]")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_xlim(t[0], t[-1])
    handles = [
        Line2D([], [], color="C0", label=r"commanded $\tau$"),
        Line2D([], [], color="C1", linestyle="--", label="applied (after faults)"),
    ]
    if onsets:
        handles.append(Line2D([], [], color=_FAULT_COLOR, linestyle=":", label="fault onset"))
    axes[0].legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
    fig.suptitle(_text(_title(result, "Joint torques")))
    return fig


def plot_torque_rate(result: SimulationResult, path: str | os.PathLike[str]) -> Path:
    """Write the figure of :func:`torque_rate_figure` to ``path``.

    Raises:
        ShapeError, InputError, ParameterError: as :func:`plot_torques`.

    """
    image_format(path)
    return save_figure(torque_rate_figure(result), path)


def torque_rate_figure(result: SimulationResult) -> Figure:
    """Draw each joint's commanded torque rate (tau_{k+1} - tau_k) / dt [N m/s].

    What an actuator has to follow: a chattering law shows a dense band here (symmetric
    log scale, linear within +-1 per second). The title
    gives the run's largest rate and chattering index (:mod:`uwrctl_pin.sim.metrics`).

    Args:
        result: The run to draw (at least two samples for a rate).

    Returns:
        A :class:`~matplotlib.figure.Figure` on an Agg canvas, one axes per joint.

    Raises:
        ShapeError: the result's arrays do not match its ``t`` and ``joint_names``.
        InputError: ``result.t`` is not finite and strictly increasing.

    """
    t, p = _checked(result)
    tau = np.asarray(result.tau, dtype=float)
    rate = np.diff(tau, axis=0) / result.dt if t.shape[0] > 1 else np.zeros((1, p))
    t_rate = t[1:] if t.shape[0] > 1 else t
    _, unit = _units(result, p)
    onsets = _onsets(result, t)
    fig = _figure(p, 0.85 * _row_height(p))
    axes = fig.subplots(p, 1, squeeze=False, sharex="col")[:, 0]
    for i, (ax, name) in enumerate(zip(axes, result.joint_names, strict=True)):
        ax.plot(t_rate, rate[:, i], color="C2", linewidth=0.6)
        # symlog: the start-up transient and the steady band are both readable.
        ax.set_yscale("symlog", linthresh=1.0)
        ax.grid(True, linewidth=0.3, alpha=0.6)
        _mark_faults(ax, onsets, label=True)
        ax.set_title(_text(name), fontsize=10, loc="left")
        ax.set_ylabel(rf"$\dot\tau_{{{i + 1}}}$ [{unit[i]}/s]")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_xlim(t[0], t[-1])
    metrics = result.metrics or {}
    what = "Torque rate"
    if "max_torque_rate" in metrics and "chattering" in metrics:
        what += (f" (max {metrics['max_torque_rate']:.4g}, chattering "
                 f"{metrics['chattering']:.4g} per s)")
    fig.suptitle(_text(_title(result, what)))
    return fig


def plot_run(result: SimulationResult, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
    """Write ``errors.png`` (:func:`plot_errors`) and ``torques.png`` (:func:`plot_torques`).

    Args:
        result: The run to draw.
        out_dir: Directory to write into; created if missing.

    Returns:
        ``{"errors": path, "torques": path}``.

    Raises:
        ShapeError, InputError, ParameterError: as :func:`plot_errors`.

    """
    out = Path(out_dir)
    return {
        "errors": plot_errors(result, out / "errors.png"),
        "torques": plot_torques(result, out / "torques.png"),
    }
