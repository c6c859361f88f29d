"""Water in the run figures: a tint and label on any axes, and the water forces figure."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sim.result import SimulationResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["has_water", "water_label", "mark_water", "plot_water", "WATER_COLOR"]

#: The tint of figures of runs in water.
WATER_COLOR = "#2E6FBF"


def has_water(result: SimulationResult) -> bool:
    """Whether the run's plant had a water effect (its signals were logged)."""
    return "water_buoyancy" in result.extras


def water_label(result: SimulationResult) -> str:
    """'in water: rho = 1025 kg/m^3, current |u| = 0.3 m/s' (or '' for a dry run)."""
    if not has_water(result):
        return ""
    effects = result.info.get("plant", {}).get("effects", [])
    water: dict[str, Any] = next((e for e in effects if e.get("effect") == "water"), {})
    current = result.extras["water_current"]
    speed = float(np.max(np.linalg.norm(current, axis=1))) if current.size else 0.0
    density = water.get("density", float("nan"))
    return f"in water: rho = {density:g} kg/m^3, current up to {speed:.2g} m/s"


def mark_water(fig: Figure, result: SimulationResult) -> None:
    """Tint every axes of ``fig`` light blue and add the water label to its title."""
    if not has_water(result):
        return
    for ax in fig.axes:
        ax.set_facecolor((0.90, 0.95, 1.0))
    label = water_label(result)
    title = fig.get_suptitle()
    fig.suptitle(f"{title}\n{label}" if title else label, color=WATER_COLOR)


def plot_water(result: SimulationResult, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
    """Write ``water.png``: buoyancy, drag and added-mass torques per joint, and the current."""
    if not has_water(result):
        return {}
    from matplotlib.figure import Figure

    from .figure_file import save_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = result.p
    fig = Figure(figsize=(8, 2.2 * (p + 1)))
    axes = fig.subplots(p + 1, 1, sharex=True)
    names = list(result.leg.joint_names) if result.leg is not None else list(result.joint_names)
    for i in range(p):
        ax = axes[i]
        k = names.index(result.joint_names[i])  # water signals are in the plant's coordinates
        for key, label in (("water_buoyancy", "buoyancy"), ("water_drag", "drag"),
                           ("water_added", "added-mass velocity terms")):
            ax.plot(result.t, result.extras[key][:, k], label=label, lw=1)
        ax.set_ylabel(f"{result.joint_names[i]} [N m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    current = result.extras["water_current"]
    for c, axis in enumerate("xyz"):
        axes[-1].plot(result.t, current[:, c], label=f"current {axis}")
    axes[-1].set_ylabel("current [m/s]")
    axes[-1].set_xlabel("t [s]")
    axes[-1].legend(loc="upper right", fontsize=8)
    fig.suptitle("Water forces on the plant (generalized, joint space)")
    mark_water(fig, result)
    fig.tight_layout()
    return {"water": save_figure(fig, out / "water.png")}
