"""Writing runs to disk (atomically) and the Table 2 comparison of Sect. 4.3."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..files import atomic_path
from ..sim.result import SimulationResult

__all__ = [
    "PAPER_TABLE2",
    "atomic_path",
    "write_json",
    "write_run",
    "load_run",
    "compare_controllers",
    "table2_markdown",
]

#: Table 2 of the paper: E1, E2, T0 [s] of the four controllers in Sect. 4.3.
PAPER_TABLE2: dict[str, dict[str, float]] = {
    "asmc": {"E1": 0.1076, "E2": 0.1026, "T0": 1.820},
    "aftsmc": {"E1": 0.09460, "E2": 0.05569, "T0": 0.3950},
    "nonsingular": {"E1": 0.01394, "E2": 0.005406, "T0": 0.6100},
    "integral": {"E1": 0.01240, "E2": 0.0001272, "T0": 1.095},
}

_LABELS = {"asmc": "ASMC", "aftsmc": "AFTSMC", "nonsingular": "Nonsingular PPTSMC",
           "integral": "Integral PPTSMC", "ctpd": "Computed-torque PD"}


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.floating | np.integer | np.bool_):
        return value.item()
    return value


def write_json(data: dict[str, Any], path: str | os.PathLike) -> Path:
    """Write JSON atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(data), indent=2) + "\n", encoding="utf-8")
    return Path(path)


def write_run(result: SimulationResult, out_dir: str | os.PathLike, figures: bool = True
              ) -> dict[str, Path]:
    """Write ``metrics.json``, ``trajectory.npz`` and (optionally) the figures of a run.

    ``metrics.json`` holds E1, E2, T0, bound_violated, min_margin, max_abs_tau, chattering,
    the torque rate (max and RMS), a ``window_note`` when the window was moved, the other
    metrics, dt, duration, the steady-state window and its definition, the
    controller (name and gains), scenario, leg and events.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    info = result.info
    controller = info.get("controller", {})
    summary = {
        **result.metrics,
        "dt": result.dt,
        "duration": info.get("duration"),
        "controller": controller.get("controller") if isinstance(controller, dict)
        else controller,
        "controller_settings": controller,
        "scenario": info.get("scenario"),
        "leg": info.get("leg"),
        "joints": list(result.joint_names),
        "events": [event.to_dict() for event in result.events],
        "info": {k: v for k, v in info.items() if k not in ("controller",)},
    }
    paths = {"metrics": write_json(summary, out / "metrics.json")}
    with atomic_path(out / "trajectory.npz") as tmp:
        with open(tmp, "wb") as handle:
            arrays: dict[str, Any] = result.arrays()
            np.savez_compressed(handle, joint_names=np.array(result.joint_names), **arrays)
    paths["trajectory"] = out / "trajectory.npz"
    if figures:
        from .figures import plot_run, plot_torque_rate

        paths.update(plot_run(result, out))
        paths["torque_rate"] = plot_torque_rate(result, out / "torque_rate.png")
        from .walking_figures import plot_walking

        paths.update(plot_walking(result, out))

        from .water_figures import plot_water  # water.png when the plant was under water
        paths.update(plot_water(result, out))
    return paths


def load_run(run_dir: str | os.PathLike) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read back ``metrics.json`` and ``trajectory.npz`` written by :func:`write_run`."""
    from ..exceptions import InputError

    run_dir = Path(run_dir)
    metrics_path, npz_path = run_dir / "metrics.json", run_dir / "trajectory.npz"
    for path in (metrics_path, npz_path):
        if not path.is_file():
            raise InputError(f"{run_dir} is not a run directory: {path.name} is missing")
    try:
        metrics = json.loads(metrics_path.read_text(encoding="utf-8"))
        with np.load(npz_path) as data:
            arrays = {name: data[name] for name in data.files}
    except (ValueError, OSError) as exc:
        raise InputError(f"cannot read run directory {run_dir}: {exc}") from None
    return metrics, arrays


def compare_controllers(scenario, controllers=tuple(_LABELS), progress=None
                        ) -> dict[str, SimulationResult]:
    """Run one scenario with each controller (Table 2 of Sect. 4.3), in Table 2's order.

    Args:
        scenario: A Scenario, a shipped scenario name or a TOML path.
        controllers: Controller names.
        progress: ``progress(name)`` returns the progress callback of that controller's run.
    """
    from .scenario import load_scenario, run_scenario

    if isinstance(scenario, str | os.PathLike):
        scenario = load_scenario(scenario)
    return {name: run_scenario(scenario, controller=name,
                               progress=None if progress is None else progress(name))
            for name in controllers}


def table2_markdown(results: dict[str, SimulationResult], window_definition: str = "") -> str:
    """Table 2 with the paper's values beside ours, as Markdown."""
    lines = [
        "| Algorithm | E1 (paper) | E1 (ours) | E2 (paper) | E2 (ours) | T0 [s] (paper) "
        "| T0 [s] (ours) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in _LABELS:
        if name not in results:
            continue
        ours = results[name].metrics
        paper = {key: f"{value:.4g}" for key, value in PAPER_TABLE2.get(name, {}).items()}
        lines.append(
            f"| {_LABELS[name]} | {paper.get('E1', '-')} | {ours['E1']:.4g} "
            f"| {paper.get('E2', '-')} | {ours['E2']:.4g} | {paper.get('T0', '-')} "
            f"| {ours['T0']:.4g} |"
        )
    notes = [f"{_LABELS.get(name, name)}: {r.metrics['window_note']}"
             for name, r in results.items() if r.metrics.get("window_note")]
    if window_definition:
        lines += ["", f"Window: {window_definition}"]
    if notes:
        lines += ["", "Note: " + "; ".join(notes)]
    return "\n".join(lines) + "\n"
