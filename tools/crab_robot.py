"""The studies of docs/crab-robot.md: the crab robot walking (issue 24, items 6-8).

    python tools/crab_robot.py --only targets     # item 6: every scenario x every law
    python tools/crab_robot.py --only clearance   # item 7: the no-collision claim
    python tools/crab_robot.py --only map         # item 8: the robustness map on Dask

Each writes its tables (Markdown and JSON) under ``docs/crab-robot/`` (``--out``) and
prints them. Runs go to ``--workers`` processes (a Dask LocalCluster for the map; the map
resumes: a rerun runs only what is missing).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from uwrctl_pin.files import atomic_write_text
from uwrctl_pin.scenario.robot_walk import (
    RobotWalkScenario,
    load_robot_scenario,
    run_robot_walk,
)

LAWS = ("nonsingular", "integral", "asmc", "aftsmc", "ctpd")
SCENARIOS = ("crab-robot-walk", "crab-robot-rough", "crab-robot-fault", "crab-robot-turn")


def _row(scenario: str, law: str, changes: dict[str, Any] | None = None) -> dict[str, Any]:
    sc = load_robot_scenario(scenario).replace(controller=law, **(changes or {}))
    started = time.process_time()
    outcome = run_robot_walk(sc)
    m = outcome.metrics
    clearance = m.get("clearance") or {}
    return {"scenario": scenario, "law": law, "success": outcome.success,
            "reasons": [str(r) for r in outcome.reasons], "stop": m["stop"],
            "ended_at": m["ended_at"], "distance": m["distance"],
            "scenario_distance": m["scenario_distance"],
            "distance_share": (m["distance"] or 0.0) / m["scenario_distance"]
            if m["scenario_distance"] else None,
            "max_roll_deg": m["max_roll_deg"], "max_pitch_deg": m["max_pitch_deg"],
            "height_error_max": m["height_error_max"], "lateral_drift": m["lateral_drift"],
            "heading_drift_deg": m["heading_drift_deg"], "slip_mean": m["slip_mean"],
            "cost_of_transport": m["cost_of_transport"],
            "clearance_min": clearance.get("clearance_min"),
            "clearance_pair": clearance.get("clearance_pair"),
            "min_margin": min(m["margin"].values()), "kept": m["kept"],
            "rtf": m["real_time_factor"], "cpu": time.process_time() - started}


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def targets_table(rows: list[dict[str, Any]]) -> str:
    """Item 6 as Markdown: one table per scenario, one row per law."""
    lines = []
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        lines += [f"**{scenario}**", "",
                  "| law | ran [s] | distance [m] (share of command) | max roll / pitch [deg] "
                  "| height error [mm] | lateral drift [m] | slip per stance [mm] | "
                  "min clearance [mm] | min margin | envelopes kept | targets |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if r["scenario"] != scenario:
                continue
            share = r["distance_share"]
            lines.append(
                f"| {r['law']} | {r['ended_at']:.2f} | {_fmt(r['distance'])} "
                f"({_fmt(None if share is None else 100 * share)} %) | "
                f"{_fmt(r['max_roll_deg'], 2)} / {_fmt(r['max_pitch_deg'], 2)} | "
                f"{_fmt(1000 * (r['height_error_max'] or 0.0), 3)} | "
                f"{_fmt(r['lateral_drift'], 2)} | {_fmt(1000 * (r['slip_mean'] or 0.0), 2)} | "
                f"{_fmt(None if r['clearance_min'] is None else 1000 * r['clearance_min'])} "
                f"| {_fmt(r['min_margin'], 3)} | {_fmt(r['kept'])} | "
                f"{'met' if r['success'] else 'missed: ' + ', '.join(r['reasons'])} |")
        lines.append("")
    return "\n".join(lines)


def study_targets(out: Path, workers: int, duration: float | None) -> None:
    """Every bundled scenario with every law."""
    changes = {} if duration is None else {"duration": duration}
    jobs = [(s, law, changes) for s in SCENARIOS for law in LAWS]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(_row, *zip(*jobs, strict=True)))
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "targets.json", json.dumps(rows, indent=1, default=str))
    text = targets_table(rows)
    atomic_write_text(out / "targets.md", text)
    print(text)


def study_clearance(out: Path, workers: int, duration: float | None) -> None:
    """Item 7: legs passing close: is the clearance kept, and what does the envelope allow?"""
    base = load_robot_scenario("crab-robot-close")
    if duration is not None:
        base = base.replace(duration=duration)
    cases = [("nonsingular", {}), ("integral", {}), ("ctpd", {}), ("asmc", {}),
             ("aftsmc", {})]
    jobs = [(base, law, changes) for law, changes in cases]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(_clearance_case, *zip(*jobs, strict=True)))
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "clearance.json", json.dumps(results, indent=1, default=str))
    lines = ["| law | ran [s] | envelope kept | largest deviation / a (max over joints) "
             "| reference clearance [mm] | measured clearance [mm] | guaranteed by the "
             "envelope [mm] | a* [rad] | closest pair (measured) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['law']} | {r['ended_at']:.2f} | {_fmt(r['kept'])} | "
                     f"{_fmt(r['worst_ratio'], 3)} | {_fmt(1000 * r['reference_min'])} | "
                     f"{_fmt(1000 * r['measured_min'])} | {_fmt(1000 * r['guaranteed_min'])} "
                     f"| {_fmt(r['width_star'], 3)} | {r['measured_pair']} |")
    text = "\n".join(lines) + "\n"
    atomic_write_text(out / "clearance.md", text)
    print(text)


def _clearance_case(base: RobotWalkScenario, law: str, changes: dict[str, Any]
                    ) -> dict[str, Any]:
    from uwrctl_pin.locomotion.clearance import LegClearance, envelope_clearance

    scenario = base.replace(controller=law, **changes)
    outcome = run_robot_walk(scenario, clearance_every=1)
    run = outcome.run
    clearance = LegClearance(run.robot)
    # The walk after the envelope has narrowed to within 5 % of its floor (3 / b2 after
    # the settle): the guarantee is about the envelope a controller keeps while walking.
    walking = run.t >= scenario.settle + 3.0 / scenario.envelope[1]
    measured = clearance.over_run(run.t[walking], run.q[walking], every=1)
    q_ref = run.q.copy()
    q_ref[:, 7:] = run.q_d
    reference = clearance.over_run(run.t[walking], q_ref[walking], every=1)
    bound = envelope_clearance(clearance, run.q_d[walking], run.bound[walking],
                               t=run.t[walking])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(run.error[1:]) / run.bound[1:]
    return {"law": law, "ended_at": run.ended_at, "kept": run.kept,
            "worst_ratio": float(np.max(ratio)), "reference_min": reference.minimum,
            "measured_min": measured.minimum, "measured_time": measured.time,
            "measured_pair": measured.pair.label(), "guaranteed_min": bound.minimum,
            "width_star": bound.width_star, "success": outcome.success,
            "reasons": [str(r) for r in outcome.reasons]}


def study_map(out: Path, workers: int, duration: float | None, seeds: int) -> None:
    """Item 8: success per (current, roughness, law) on Dask."""
    from uwrctl_pin.sweep.robot_map import RobotMap, robot_map

    base = load_robot_scenario("crab-robot-rough")
    if duration is not None:
        base = base.replace(duration=duration)
    grid = RobotMap(base=base, seeds=tuple(range(1, seeds + 1)))
    total = len(grid.runs())

    def progress(done: int, of: int) -> None:
        print(f"map: {done}/{of} runs", file=sys.stderr, flush=True)

    print(f"map: {total} runs of {base.duration:g} s on {workers} workers", file=sys.stderr)
    summary = robot_map(grid, out / "map", workers=workers, progress=progress)
    print((out / "map" / "summary.md").read_text(encoding="utf-8"))
    _plot_map(summary, out / "map" / "map.png")


def _plot_map(summary: dict[str, Any], path: Path) -> None:
    try:
        from matplotlib.figure import Figure
    except ImportError:
        return
    from uwrctl_pin.results.figure_file import save_figure

    laws = summary["controllers"]
    currents, roughness = summary["currents"], summary["roughness"]
    figure = Figure(figsize=(2.6 * len(laws) + 1.0, 3.0), layout="constrained")
    axes = figure.subplots(1, len(laws), squeeze=False, sharey=True)[0]
    for k, (ax, law) in enumerate(zip(axes, laws, strict=True)):
        grid = np.full((len(currents), len(roughness)), np.nan)
        for cell in summary["cells"]:
            if cell["controller"] == law:
                grid[currents.index(cell["current"]), roughness.index(cell["rms"])] = \
                    cell["rate"]
        image = ax.imshow(grid, origin="lower", vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
        ax.set_xticks(range(len(roughness)), [f"{1000 * r:g}" for r in roughness])
        ax.set_yticks(range(len(currents)), [f"{c:g}" for c in currents])
        ax.set(xlabel="seabed RMS [mm]", title=law)
        if k == 0:
            ax.set_ylabel("current [m/s]")
    figure.colorbar(image, ax=list(axes), label="success rate")
    save_figure(figure, path)


def main() -> int:
    parser = argparse.ArgumentParser(prog="python tools/crab_robot.py")
    parser.add_argument("--only", choices=("targets", "clearance", "map"), required=True)
    parser.add_argument("--out", type=Path, default=Path("docs/crab-robot"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, help="override every run's duration [s]")
    parser.add_argument("--seeds", type=int, default=3, help="rough seabeds per map cell")
    args = parser.parse_args()
    if args.only == "targets":
        study_targets(args.out, args.workers, args.duration)
    elif args.only == "clearance":
        study_clearance(args.out, args.workers, args.duration)
    else:
        study_map(args.out, args.workers, args.duration, args.seeds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
