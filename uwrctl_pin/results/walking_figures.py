"""Figures of a walking run: the foot path against the desired one, and the contact force.

They read what a walking run logs in ``result.extras`` (the ``[gait]`` section adds
``foot_position``, ``foot_desired`` and ``foot_stance`` after the run; the seabed contact
logs ``contact_*``), so a run read back from ``trajectory.npz`` draws the same.

* ``foot_path.png``: x-z (walking direction and height, hip frame) of the measured foot
  over the last gait cycles against the desired path, stance and swing marked;
* ``contact_force.png``: normal and tangential contact force over time, with the friction
  cone ``mu f_n`` and the rig's support force (the other legs) when logged.

Agg canvas, no pyplot; files written atomically.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..exceptions import InputError
from .figure_file import save_figure

if TYPE_CHECKING:
    from ..sim.result import SimulationResult

__all__ = ["foot_path_figure", "contact_force_figure", "plot_walking", "has_walking_signals"]


def has_walking_signals(result: SimulationResult) -> bool:
    """Whether the run logged a foot path (a ``[gait]`` run)."""
    return "foot_desired" in result.extras and "foot_position" in result.extras


def foot_path_figure(result: SimulationResult, cycles: float = 3.0,
                     period: float | None = None) -> Figure:
    """The foot's x-z path (hip frame) against the desired path, over the last cycles."""
    if not has_walking_signals(result):
        raise InputError("the run has no foot path (run a scenario with [gait])")
    foot, desired = result.extras["foot_position"], result.extras["foot_desired"]
    stance = result.extras.get("foot_stance", np.zeros(len(result.t))).astype(bool)
    t = np.asarray(result.t)
    period = period or float(result.info.get("world", {}).get("gait", {}).get("period", 1.0))
    keep = t >= t[-1] - cycles * period
    fig = Figure(figsize=(9.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(desired[keep, 0], desired[keep, 2], color="0.3", lw=2.5, alpha=0.5,
            label="desired foot path")
    ax.plot(np.where(stance & keep, foot[:, 0], np.nan), np.where(stance & keep, foot[:, 2],
            np.nan), color="C3", lw=1.2, label="foot, stance")
    ax.plot(np.where(~stance & keep, foot[:, 0], np.nan), np.where(~stance & keep, foot[:, 2],
            np.nan), color="C0", lw=1.2, label="foot, swing")
    m = result.metrics
    if "foot_stance_rms" in m:
        ax.set_title(f"foot path, last {cycles:g} cycles: RMS error stance "
                     f"{m['foot_stance_rms'] * 1e3:.2f} mm, swing "
                     f"{m['foot_swing_rms'] * 1e3:.2f} mm")
    ax.set_xlabel("x (walking direction, hip frame) [m]")
    ax.set_ylabel("z (up, hip frame) [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def contact_force_figure(result: SimulationResult, mu: float | None = None) -> Figure:
    """Normal and tangential contact force [N] over time (and the rig's support)."""
    extras = result.extras
    if "contact_normal_force" not in extras:
        raise InputError("the run has no contact signals (run a scenario with [contact])")
    t = np.asarray(result.t)
    fn = extras["contact_normal_force"].sum(axis=-1)
    force = extras["contact_force"]
    normal = np.array([0.0, 0.0, 1.0])
    ft = np.linalg.norm(force - (force @ normal)[..., None] * normal, axis=-1).sum(axis=-1)
    fig = Figure(figsize=(11.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(t, fn, color="C3", lw=1.0, label="normal force f_n")
    ax.plot(t, ft, color="C2", lw=1.0, label="friction |f_t|")
    if mu is None:
        effects = result.info.get("plant", {}).get("effects", [])
        mu = next((e.get("mu") for e in effects if e.get("effect") == "contact"), None)
    if mu is not None:
        ax.plot(t, mu * fn, color="C2", lw=0.6, ls="--", label=f"friction cone mu f_n (mu={mu:g})")
    if "rig_support_force" in extras:
        ax.plot(t, extras["rig_support_force"], color="0.5", lw=0.8,
                label="support of the other legs (rig stop)")
    if "stance" in result.metrics or "foot_stance" in extras:
        stance = extras.get("foot_stance")
        if stance is not None:
            ax.fill_between(t, 0, np.max(fn) * 1.05, where=stance.astype(bool), color="C3",
                            alpha=0.06, step="mid", label="stance (planned)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force [N]")
    m = result.metrics
    if "peak_normal_force" in m:
        ax.set_title(f"seabed contact: peak f_n {m['peak_normal_force']:.3g} N, mean in stance "
                     f"{m.get('mean_stance_normal_force', float('nan')):.3g} N, slip "
                     f"{m.get('slip_distance', float('nan')) * 1e3:.1f} mm")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_walking(result: SimulationResult, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``foot_path.png`` and (with contact) ``contact_force.png``; return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    if has_walking_signals(result):
        paths["foot_path"] = save_figure(foot_path_figure(result), out / "foot_path.png")
    if "contact_normal_force" in result.extras:
        paths["contact_force"] = save_figure(contact_force_figure(result),
                                             out / "contact_force.png")
    return paths
