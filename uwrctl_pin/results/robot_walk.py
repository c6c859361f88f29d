"""A robot walk's folder: manifest, metrics, trajectory, figures and an HTML replay.

``write_walk`` writes ``manifest.json`` (the scenario, how the loop ran, the events),
``metrics.json`` (the walk's metrics and whether its targets were met), ``trajectory.npz``
(every logged array of the :class:`~uwrctl_pin.locomotion.loop.RobotRun`), a figure of
the body's path, tilt and the legs' margins (``walk.png``, with the ``[plots]`` extra) and
what the caller adds (``uwrctl walk``: ``replay.html``, the whole robot on its terrain with
its foot forces), as a whole
(:func:`~.folders.staged_folder`: an interrupted write leaves the old folder as it was).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..files import atomic_path, json_ready
from ..scenario.robot_walk import WalkOutcome
from .folders import MANIFEST, METRICS, TRAJECTORY, plots_available, staged_folder, write_json

__all__ = ["write_walk", "plot_walk", "walk_arrays", "laws_summary"]


def laws_summary(scenario: Any, legs: Any) -> str:
    """Which law runs on which leg, for summaries: ``integral on L1, nonsingular on L2, ...``.

    ``nonsingular on every leg`` only when no leg has a law of its own (``controllers``).
    """
    by_law: dict[str, list[str]] = {}
    for leg in legs:
        by_law.setdefault(scenario.controllers.get(leg, scenario.controller), []).append(leg)
    if len(by_law) <= 1:
        return f"{next(iter(by_law), scenario.controller)} on every leg"
    return ", ".join(f"{law} on {', '.join(names)}" for law, names in by_law.items())


def walk_arrays(outcome: WalkOutcome) -> dict[str, np.ndarray]:
    """The run's logged arrays by name (those of ``trajectory.npz``)."""
    run = outcome.run
    return {"t": run.t, "q": run.q, "v": run.v, "tau": run.tau,
            "tau_command": run.tau_command, "q_d": run.q_d, "v_d": run.v_d,
            "error": run.error, "bound": run.bound, "foot_force": run.foot_force,
            "foot_position": run.foot_position, "stance": run.stance,
            "body_plan": run.body_plan, "commanded": run.commanded,
            "joint_names": np.array(run.robot.joint_names), "legs": np.array(run.legs)}


def plot_walk(outcome: WalkOutcome, path: str | os.PathLike) -> Path:
    """The body's path against the plan, its roll and pitch, each leg's margin 1 - |e|/a."""
    from matplotlib.figure import Figure

    from .figure_file import save_figure

    run = outcome.run
    figure = Figure(figsize=(11, 3.6))
    ax_path, ax_tilt, ax_margin = figure.subplots(1, 3)
    ax_path.plot(run.body_plan[:, 0], run.body_plan[:, 1], "--", color="0.5", label="plan")
    ax_path.plot(run.q[:, 0], run.q[:, 1], label="body")
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title="body path (top view)")
    ax_path.axis("equal")
    ax_path.legend(fontsize=8)
    import pinocchio as pin

    rpy = np.degrees([pin.rpy.matrixToRpy(pin.Quaternion(np.asarray(q[3:7])).matrix())
                      for q in run.q])
    ax_tilt.plot(run.t, rpy[:, 0], label="roll")
    ax_tilt.plot(run.t, rpy[:, 1], label="pitch")
    ax_tilt.set(xlabel="t [s]", ylabel="deg", title="body attitude")
    ax_tilt.legend(fontsize=8)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = 1.0 - np.abs(run.error) / run.bound
    for name in run.legs:
        index = run.robot.robot_leg(name).joint_index
        ax_margin.plot(run.t[1:], ratio[1:, index].min(axis=1), label=name, lw=0.8)
    ax_margin.axhline(0.0, color="k", lw=0.8)
    ax_margin.set(xlabel="t [s]", ylabel="1 - |e|/a", title="each leg's envelope margin")
    ax_margin.legend(fontsize=7, ncol=3)
    figure.suptitle(f"{outcome.scenario.name}: {laws_summary(outcome.scenario, run.legs)}")
    figure.tight_layout()
    return save_figure(figure, path)


def write_walk(outcome: WalkOutcome, out_dir: str | os.PathLike, *, figures: bool = True,
               also: Callable[[Path], dict[str, str]] | None = None) -> dict[str, Path]:
    """Write a walk's folder (see the module docstring); returns the files by kind.

    ``also`` writes more files into the folder being staged and returns their names by
    kind (the CLI's HTML replay: the viewer sits above this room).
    """
    out = Path(out_dir)
    run = outcome.run
    manifest: dict[str, Any] = {
        "format": "uwrctl-robot-walk", "version": 1,
        "scenario": outcome.scenario.to_dict(), "robot": run.robot.name,
        "legs": list(run.legs), "joints": list(run.robot.joint_names),
        "events": list(run.events), "info": json_ready(run.info),
        "success": outcome.success, "reasons": [str(r) for r in outcome.reasons]}
    names = {"manifest": MANIFEST, "metrics": METRICS, "trajectory": TRAJECTORY}
    with staged_folder(out) as stage:
        write_json(outcome.metrics | {"success": outcome.success,
                                      "reasons": [str(r) for r in outcome.reasons]},
                   stage / METRICS)
        with atomic_path(stage / TRAJECTORY) as tmp:
            with open(tmp, "wb") as handle:
                np.savez_compressed(handle, **walk_arrays(outcome))  # type: ignore[arg-type]
        if figures and plots_available():
            from .figure_file import drawing

            with drawing():  # an interrupt waits for matplotlib, then the stage goes
                plot_walk(outcome, stage / "walk.png")
            names["walk"] = "walk.png"
        if also is not None:
            names.update(also(stage))
        write_json({**manifest, "files": names}, stage / MANIFEST)
    return {kind: out / name for kind, name in names.items()}
