"""The studies of docs/crab-robot.md: the crab robot walking (issue 24, items 6-8).

    python tools/crab_robot.py --only targets     # item 6: every scenario x every law
    python tools/crab_robot.py --only clearance   # item 7: the no-collision claim
    python tools/crab_robot.py --only map         # item 8: the robustness map on Dask
    python tools/crab_robot.py --only current     # issue 34: near the physical limit
    python tools/crab_robot.py --only posture     # issue 34, item 4: posture into the current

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
            "lateral_drift_max": m.get("lateral_drift_max"),
            "current_drift_max": m.get("current_drift_max"),
            "position_drift_max": m.get("position_drift_max"),
            "drift": m["drift"], "drift_limit": m["drift_limit"],
            "heading_drift_deg": m["heading_drift_deg"],
            "heading_drift_max_deg": m["heading_drift_max_deg"], "slip_mean": m["slip_mean"],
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
                  "| height error [mm] | lateral drift [m] | judged drift [m] (limit) "
                  "| max heading drift [deg] | slip per stance [mm] | "
                  "min clearance [mm] | min margin | envelopes kept | targets |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if r["scenario"] != scenario:
                continue
            share = r["distance_share"]
            lines.append(
                f"| {r['law']} | {r['ended_at']:.2f} | {_fmt(r['distance'])} "
                f"({_fmt(None if share is None else 100 * share)} %) | "
                f"{_fmt(r['max_roll_deg'], 2)} / {_fmt(r['max_pitch_deg'], 2)} | "
                f"{_fmt(1000 * (r['height_error_max'] or 0.0), 3)} | "
                f"{_fmt(r['lateral_drift'], 2)} | "
                f"{_fmt(r['drift'], 2)} ({_fmt(r['drift_limit'], 2)}) | "
                f"{_fmt(r['heading_drift_max_deg'], 2)} | "
                f"{_fmt(1000 * (r['slip_mean'] or 0.0), 2)} | "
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


def study_map(out: Path, workers: int, duration: float | None, seeds: int,
              currents: tuple[float, ...] | None = None,
              roughness: tuple[float, ...] | None = None,
              laws: tuple[str, ...] | None = None, folder: str = "map") -> None:
    """Item 8: success per (current, roughness, law) on Dask (the grid's defaults: RobotMap's)."""
    from uwrctl_pin.sweep.robot_map import RobotMap, robot_map

    base = load_robot_scenario("crab-robot-rough")
    if duration is not None:
        base = base.replace(duration=duration)
    grid_options: dict[str, Any] = {}
    if currents is not None:
        grid_options["currents"] = currents
    if roughness is not None:
        grid_options["roughness"] = roughness
    if laws is not None:
        grid_options["controllers"] = laws
    grid = RobotMap(base=base, seeds=tuple(range(1, seeds + 1)), **grid_options)
    total = len(grid.runs())
    where = out / folder

    def progress(done: int, of: int) -> None:
        print(f"map: {done}/{of} runs, {time.monotonic() - started:.0f} s", file=sys.stderr,
              flush=True)

    print(f"map: {total} runs of {base.duration:g} s on {workers} workers", file=sys.stderr)
    started = time.monotonic()
    summary = robot_map(grid, where, workers=workers, progress=progress)
    wall = time.monotonic() - started
    print(f"map: {wall:.0f} s wall on {workers} workers", file=sys.stderr)
    print((where / "summary.md").read_text(encoding="utf-8"))
    _plot_map(summary, where / "map.png")
    _plot_rate_vs_current(summary, where / "rate-vs-current.png")
    boundary = map_boundary(where, summary)
    atomic_write_text(where / "boundary.md", boundary)
    print(boundary)


def _plot_map(summary: dict[str, Any], path: Path) -> None:
    try:
        from matplotlib.figure import Figure
    except ImportError:
        return
    from uwrctl_pin.results.figure_file import save_figure

    laws = summary["controllers"]
    currents, roughness = summary["currents"], summary["roughness"]
    critical = (summary.get("critical_current") or {}).get("speed")
    figure = Figure(figsize=(2.6 * len(laws) + 1.0, 3.0 + 0.1 * max(len(currents) - 4, 0)),
                    layout="constrained")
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
        if critical is not None and len(currents) > 1 and currents[0] <= critical \
                <= currents[-1]:
            # the critical current on the cells' index axis (currents evenly or not)
            y = float(np.interp(critical, currents, np.arange(len(currents))))
            ax.axhline(y, color="k", linestyle="--", linewidth=1.0)
            if k == 0:
                ax.text(-0.4, y + 0.15, f"critical {critical:.3f} m/s", fontsize=7)
        ax.set(xlabel="seabed RMS [mm]", title=law)
        if k == 0:
            ax.set_ylabel("current [m/s]")
    figure.colorbar(image, ax=list(axes), label="success rate")
    save_figure(figure, path)


def _map_rows(where: Path, summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The map's runs (its grid's only) as written under ``runs/``."""
    keys = {(c["controller"], c["current"], c["rms"]) for c in summary["cells"]}
    rows = [json.loads(p.read_text(encoding="utf-8"))
            for p in sorted((where / "runs").glob("*.json"))]
    return [r for r in rows if (r["controller"], r["current"], r["rms"]) in keys]


#: The targets issue 34 added: a run missing only these walked within issue 24's targets.
_DRIFT_TARGETS = ("drift", "heading")


def _walked(row: dict[str, Any]) -> bool:
    return all(reason in _DRIFT_TARGETS for reason in row["reasons"])


def map_boundary(where: Path, summary: dict[str, Any]) -> str:
    """Per law and current, over every seabed: the runs that met every target, those that
    missed only drift or heading, kept every envelope, tipped or slipped."""
    rows = _map_rows(where, summary)
    limit = summary.get("critical_current") or {}
    seabeds = ", ".join(f"{1000 * r:g}" for r in summary["roughness"])
    lines = [f"Runs per current over every seabed RMS ({seabeds} mm); "
             f"critical current standing on every foot: "
             f"{_fmt(limit.get('speed'), 3)} m/s ({limit.get('limited_by')}).", ""]
    for law in summary["controllers"]:
        lines += [f"**{law}**", "",
                  "| current [m/s] | runs | every target met | all but drift / heading "
                  "(issue 24's targets) | envelopes kept | tip-over or slip |",
                  "|---|---|---|---|---|---|"]
        line = limit.get("speed")
        for current in summary["currents"]:
            if line is not None and current > line:
                lines.append(f"| **{line:.3f}: critical** | | | | | |")
                line = None
            group = [r for r in rows if r["controller"] == law and r["current"] == current]
            lost = sum(("tip-over" in r["reasons"]) or ("slip" in r["reasons"]) for r in group)
            lines.append(
                f"| {current:g} | {len(group)} | {sum(r['success'] for r in group)} | "
                f"{sum(_walked(r) for r in group)} | {sum(bool(r['kept']) for r in group)} "
                f"| {lost} |")
        lines.append("")
    return "\n".join(lines)


def _plot_rate_vs_current(summary: dict[str, Any], path: Path) -> None:
    """Success rate against the current, one line per seabed RMS, the critical current;
    below it the rate of runs that missed nothing but drift or heading."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        return
    from uwrctl_pin.results.figure_file import save_figure

    laws = summary["controllers"]
    currents, roughness = summary["currents"], summary["roughness"]
    limit = summary.get("critical_current") or {}
    rows = _map_rows(path.parent, summary)
    figure = Figure(figsize=(4.2 * len(laws), 6.2), layout="constrained")
    axes = figure.subplots(2, len(laws), squeeze=False, sharex=True, sharey=True)
    colors = [f"C{i}" for i in range(len(roughness))]
    panels = (("every target", lambda r: bool(r["success"])),
              ("all but drift / heading", _walked))
    for row_k, (what, passed) in enumerate(panels):
        for k, law in enumerate(laws):
            ax = axes[row_k][k]
            for rms, color in zip(roughness, colors, strict=True):
                rate = []
                for v in currents:
                    group = [r for r in rows if r["controller"] == law
                             and r["current"] == v and r["rms"] == rms]
                    rate.append(sum(passed(r) for r in group) / len(group) if group
                                else np.nan)
                ax.plot(currents, rate, marker="o", markersize=3, color=color,
                        label=f"RMS {1000 * rms:g} mm")
            if limit.get("speed") is not None:
                ax.axvline(limit["speed"], color="k", linestyle="--", linewidth=1.0,
                           label=f"critical current {limit['speed']:.3f} m/s "
                                 f"({limit['limited_by']})")
            ax.set(title=f"{law}: {what}", ylim=(-0.05, 1.05))
            if row_k == 1:
                ax.set_xlabel("current across the walk [m/s]")
            if k == 0:
                ax.set_ylabel("success rate")
    axes[0][-1].legend(fontsize=7, loc="upper right")
    save_figure(figure, path)


def _critical_current(direction: tuple[float, float, float]) -> dict[str, Any]:
    """The crab's critical current standing on every foot on flat ground, in seawater."""
    from uwrctl_pin.effects.current_limit import current_limit
    from uwrctl_pin.scenario.robot_walk import scenario_robot

    base = load_robot_scenario("crab-robot-walk")
    limit = current_limit(scenario_robot(base), 0.0, direction=direction,
                          density=base.density, mu=base.mu)
    return {"direction": list(direction), "critical": limit.critical,
            "limited_by": str(limit.limited_by), "sliding": limit.critical_sliding,
            "tipping": limit.critical_tipping}


def _rough(rms: float, seed: int) -> str:
    return f"rough:rms={rms:g},length=0.3,seed={seed}"


def current_cases(critical_x: float) -> list[tuple[str, str, str, dict[str, Any]]]:
    """Issue 34's targets: (case, scenario, law, changes), every one 30 s as bundled."""
    laws = ("nonsingular", "integral")
    across = round(0.9 * critical_x, 4)
    stand = round(0.95 * critical_x, 4)
    cases = []
    for law in laws:
        for seed in (1, 2, 3):
            cases.append((f"across 0.9 x critical, RMS 2 cm, seed {seed}", "crab-robot-walk",
                          law, {"current": (across, 0.0, 0.0), "terrain": _rough(0.02, seed)}))
    for law in laws:
        # speed 0: the tripod stepping in place (a scenario has no standing gait)
        cases.append(("stand 0.95 x critical, flat", "crab-robot-walk", law,
                      {"current": (stand, 0.0, 0.0), "speed": 0.0}))
        for seed in (1, 2, 3):
            cases.append((f"stand 0.95 x critical, RMS 2 cm, seed {seed}", "crab-robot-walk",
                          law, {"current": (stand, 0.0, 0.0), "speed": 0.0,
                                "terrain": _rough(0.02, seed)}))
    for law in laws:
        cases.append(("forward (direction 0)", "crab-robot-walk", law, {"direction_deg": 0.0}))
        cases.append(("forward, legs close (crab-robot-close)", "crab-robot-close", law, {}))
    for law in laws:
        for seed in (1, 2, 3, 4, 5):
            cases.append((f"RMS 6 cm still water, seed {seed}", "crab-robot-walk", law,
                          {"terrain": _rough(0.06, seed)}))
    return cases


def _current_row(case: str, scenario: str, law: str, changes: dict[str, Any]
                 ) -> dict[str, Any]:
    sc = load_robot_scenario(scenario).replace(controller=law, **changes)
    started = time.process_time()
    outcome = run_robot_walk(sc)
    m = outcome.metrics
    row = {"case": case, "scenario": scenario, "law": law, "changes": changes,
           "current": list(sc.current), "terrain": sc.terrain, "speed": sc.speed,
           "direction_deg": sc.direction_deg, "success": outcome.success,
           "reasons": [str(r) for r in outcome.reasons], "stop": m["stop"],
           "ended_at": m["ended_at"], "kept": m["kept"],
           "min_margin": min(m["margin"].values()), "margin": m["margin"],
           "distance": m.get("distance"), "commanded_distance": m.get("commanded_distance"),
           "distance_ratio": m.get("distance_ratio"),
           "distance_judged": m.get("distance_judged"),
           "drift": m["drift"], "drift_limit": m["drift_limit"],
           "lateral_drift_max": m.get("lateral_drift_max"),
           "current_drift_max": m.get("current_drift_max"),
           "position_drift_max": m.get("position_drift_max"),
           "heading_drift_max_deg": m.get("heading_drift_max_deg"),
           "max_roll_deg": m["max_roll_deg"], "max_pitch_deg": m["max_pitch_deg"],
           "height_error_max": m["height_error_max"], "slip_mean": m["slip_mean"],
           "slip_max": m.get("slip_max"),
           "clearance_min": (m.get("clearance") or {}).get("clearance_min"),
           "current_limit": m.get("current_limit"), "cpu": time.process_time() - started}
    row["diagnosis"] = None if outcome.run.kept else _diagnose(outcome.run)
    return row


def _hold_row(case: str, law: str, current: float,
              posture: tuple[float, float, float] | None = None) -> dict[str, Any]:
    """A pure stand on every foot (``HoldPlan``: no scenario has a standing gait), flat
    seabed, 30 s, built as ``run_robot_walk`` builds crab-robot-walk's plant and laws and
    judged by the same targets with speed 0 (a command in place); ``posture``: (lean
    [rad], lower, widen [m]) into the current along x (locomotion/posture.py)."""
    import dataclasses

    from uwrctl_pin.locomotion.metrics import walk_metrics
    from uwrctl_pin.scenario.robot_walk import drift, judge, run_robot_stand

    sc = load_robot_scenario("crab-robot-walk").replace(
        controller=law, speed=0.0, current=(current, 0.0, 0.0))
    started = time.process_time()
    if posture is not None:
        from uwrctl_pin.locomotion.posture import Posture

        run = run_robot_stand(sc, Posture(*posture))
    else:
        run = run_robot_stand(sc)
    robot = run.robot
    m = walk_metrics(robot=robot, t=run.t, q=run.q, v=run.v, tau=run.tau,
                     joint_velocity=run.joint_velocity, foot_force=run.foot_force,
                     foot_position=run.foot_position, stance=run.stance,
                     body_plan=run.body_plan, commanded=run.commanded, error=run.error,
                     bound=run.bound, legs=run.legs, current=sc.current).as_dict()
    for key in ("max_roll", "max_pitch", "heading_drift_max"):
        m[f"{key}_deg"] = None if m.get(key) is None else math.degrees(m[key])
    m["distance_judged"] = False
    m["drift"] = drift(m)
    m["drift_limit"] = sc.targets.drift_limit(m.get("commanded_distance"))
    reasons = judge(dataclasses.replace(sc, targets=dataclasses.replace(
        sc.targets, clearance=False)), run, m)
    return {"case": case, "scenario": "HoldPlan (crab-robot-walk's plant and laws)",
            "law": law, "changes": {"current": (current, 0.0, 0.0), "plan": "hold",
                                    "posture": posture},
            "current": list(sc.current), "terrain": sc.terrain, "speed": 0.0,
            "direction_deg": None, "success": not reasons,
            "reasons": [str(r) for r in reasons], "stop": str(run.stop),
            "ended_at": run.ended_at, "kept": run.kept,
            "min_margin": min(run.margin.values()), "margin": dict(run.margin),
            "distance": None, "commanded_distance": m.get("commanded_distance"),
            "distance_ratio": None, "distance_judged": False,
            "drift": m["drift"], "drift_limit": m["drift_limit"],
            "lateral_drift_max": None, "current_drift_max": m.get("current_drift_max"),
            "position_drift_max": m.get("position_drift_max"),
            "heading_drift_max_deg": m.get("heading_drift_max_deg"),
            "max_roll_deg": m["max_roll_deg"], "max_pitch_deg": m["max_pitch_deg"],
            "height_error_max": m.get("height_error_max"), "slip_mean": m.get("slip_mean"),
            "slip_max": m.get("slip_max"), "clearance_min": None, "current_limit": None,
            "cpu": time.process_time() - started,
            "diagnosis": None if run.kept else _diagnose(run)}


def _diagnose(run: Any) -> dict[str, Any]:
    """Where and when a leg left its envelope, and what its foot and joints were doing."""
    robot = run.robot
    names = list(robot.joint_names)
    leg = run.stopped_leg
    if leg is None:  # kept to the end but a margin <= 0: the leg of the smallest margin
        leg = min(run.margin, key=run.margin.get)
    columns = [names.index(j) for j in robot.legs[leg].joints]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(run.error[:, columns]) / run.bound[:, columns]
    ratio = np.nan_to_num(ratio, nan=0.0, posinf=0.0)
    last = len(run.t) - 1
    worst = columns[int(np.argmax(ratio[last]))]
    li = run.legs.index(leg)
    stance = np.asarray(run.stance[:, li], dtype=bool)
    changes = np.flatnonzero(stance[1:] != stance[:-1])
    since = float(run.t[changes[-1] + 1]) if changes.size else float(run.t[0])
    # the first row this leg's worst joint passed 0.9 of its envelope
    over = np.flatnonzero(ratio[:, columns.index(worst)] > 0.9)
    out = np.flatnonzero(ratio.max(axis=1) >= 1.0)
    window = run.t >= run.t[last] - 0.5
    effort = np.asarray(robot.effort_limits(), dtype=float)
    saturation = {names[j]: float(np.max(np.abs(run.tau_command[window, j])) / effort[j])
                  for j in columns}
    # since when (the last unbroken stretch to the end) a joint of the leg rides its limit
    riding = np.any(np.abs(run.tau_command[:, columns]) >= 0.999 * effort[columns], axis=1)
    breaks = np.flatnonzero(~riding[:last + 1])
    at_limit_from = (None if not riding[last] else
                     float(run.t[breaks[-1] + 1]) if breaks.size else float(run.t[0]))
    force = run.foot_force[:, li, :]
    position = run.foot_position[:, li, :]
    k0 = max(last - 5, 0)
    span = float(run.t[last] - run.t[k0]) or 1.0
    foot_speed = float(np.linalg.norm(position[last, :2] - position[k0, :2]) / span)
    touching = np.linalg.norm(force, axis=1) > 1e-6
    flips = np.flatnonzero(touching[:last + 1] != touching[last])
    contact_since = float(run.t[flips[-1] + 1]) if flips.size else float(run.t[0])
    return {"leg": leg, "joint": names[worst], "at": float(run.t[last]),
            "ended_at": run.ended_at, "ratio_last_row": float(ratio[last].max()),
            "above_0.9_from": float(run.t[over[0]]) if over.size else None,
            "out_from": float(run.t[out[0]]) if out.size else run.ended_at,
            "planned": "stance" if stance[last] else "swing",
            "phase_since": since,
            "in_contact": bool(touching[last]),
            "contact_since": contact_since,
            "normal_force": float(force[last, 2]),
            "tangential_force": float(np.linalg.norm(force[last, :2])),
            "foot_speed_last_50ms": foot_speed,
            "foot_height": float(position[last, 2]),
            "effort_share_last_0.5s": saturation,
            "at_effort_limit_from": at_limit_from,
            "events": list(run.events)}


def study_posture(out: Path, workers: int) -> None:
    """Issue 34, item 4: the posture into the current (lean, lower, widen) that raises the
    crab's critical current, along x and y, each tripod's limit binding too; then the
    robot plant's stands (HoldPlan, 30 s) level and leaned, between the two lines and just
    above the leaned one."""
    from uwrctl_pin.locomotion.posture import posture_into_current
    from uwrctl_pin.robot import crab_robot

    crab = crab_robot()
    tripods = [("L1", "R2", "L3"), ("R1", "L2", "R3")]
    studies = {axis: posture_into_current(crab, d, stances=tripods)
               for axis, d in (("x", (1.0, 0.0, 0.0)), ("y", (0.0, 1.0, 0.0)))}
    level, best = studies["x"].level.critical, studies["x"].best.critical
    p = studies["x"].best.posture
    leaned = (p.lean, p.lower, p.widen)
    between = round(0.5 * (level + best), 4)
    above = round(1.01 * best, 4)
    below = round(0.99 * best, 4)
    holds = []
    for law in ("nonsingular", "integral"):
        holds += [(f"level, between the lines ({between} m/s)", law, between, None),
                  (f"leaned, between the lines ({between} m/s)", law, between, leaned),
                  (f"leaned, 0.99 x its line ({below} m/s)", law, below, leaned),
                  (f"leaned, 1.01 x its line ({above} m/s)", law, above, leaned)]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(_hold_row, *zip(*holds, strict=True)))
    data = {"postures": {k: v.as_dict() for k, v in studies.items()}, "rows": rows}
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "posture.json", json.dumps(data, indent=1, default=str))
    text = posture_table(data)
    atomic_write_text(out / "posture.md", text)
    print(text)


def posture_table(data: dict[str, Any]) -> str:
    """The posture study as Markdown."""
    lines = ["| current along | level: critical (limited by) | best posture: lean, lower, "
             "wider feet | its critical (limited by) | gain | lift at 0.5 m/s | feet press "
             "(level) |", "|---|---|---|---|---|---|---|"]
    for axis, st in data["postures"].items():
        lv, bs = st["level"], st["best"]
        lines.append(
            f"| {axis} | {lv['critical']:.3f} m/s ({lv['every_foot']['limited_by']}) | "
            f"{bs['lean_deg']:.1f} deg, {1000 * bs['lower']:.0f} mm, "
            f"{1000 * bs['widen']:.0f} mm | {bs['critical']:.3f} m/s "
            f"({bs['every_foot']['limited_by']}) | +{100 * st['gain']:.1f} % | "
            f"{bs['every_foot']['lift']:.1f} N | {bs['every_foot']['normal_load']:.1f} N "
            f"({lv['every_foot']['normal_load']:.1f} N) |")
    lines += ["", "| stand (HoldPlan, 30 s, flat) | law | current [m/s] | envelopes kept "
              "(min margin) | moved [mm] | targets |", "|---|---|---|---|---|---|"]
    for r in data["rows"]:
        moved = r.get("position_drift_max")
        lines.append(f"| {r['case']} | {r['law']} | {r['current'][0]:.4g} | "
                     f"{'yes' if r['kept'] else 'no'} ({r['min_margin']:.3g}) | "
                     f"{'-' if moved is None else f'{1000 * moved:.1f}'} | "
                     f"{'met' if r['success'] else 'missed: ' + ', '.join(r['reasons'])} |")
    return "\n".join(lines) + "\n"


def study_current(out: Path, workers: int, duration: float | None) -> None:
    """Issue 34's targets: across and standing in a current near the physical limit,
    walking forward, the 6 cm seabed."""
    critical_x = _critical_current((1.0, 0.0, 0.0))
    critical_y = _critical_current((0.0, 1.0, 0.0))
    cases = current_cases(critical_x["critical"])
    if duration is not None:
        cases = [(c, s, law, {**ch, "duration": duration}) for c, s, law, ch in cases]
    stand = round(0.95 * critical_x["critical"], 4)
    holds = [("pure stand 0.95 x critical, flat (HoldPlan)", law, stand)
             for law in ("nonsingular", "integral")]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(_current_row, *zip(*cases, strict=True)))
        rows += list(pool.map(_hold_row, *zip(*holds, strict=True)))
    out.mkdir(parents=True, exist_ok=True)
    data = {"critical_current": {"x": critical_x, "y": critical_y}, "rows": rows}
    atomic_write_text(out / "current.json", json.dumps(data, indent=1, default=str))
    text = current_table(data)
    atomic_write_text(out / "current.md", text)
    print(text)


def current_table(data: dict[str, Any]) -> str:
    """Issue 34's targets as Markdown."""
    cx, cy = data["critical_current"]["x"], data["critical_current"]["y"]
    lines = [f"Critical current standing on every foot, flat seabed, seawater: "
             f"{cx['critical']:.3f} m/s along x ({cx['limited_by']}), "
             f"{cy['critical']:.3f} m/s along y ({cy['limited_by']}).", "",
             "| case | law | current [m/s] | ran [s] | envelopes kept (min margin) | "
             "distance (share) | judged drift [m] (limit) | max heading drift [deg] | "
             "max roll / pitch [deg] | height error [mm] | slip per stance [mm] | targets |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["rows"]:
        share = r["distance_ratio"]
        distance = ("-" if r["distance"] is None else
                    f"{_fmt(r['distance'])} m ({_fmt(None if share is None else 100 * share)}"
                    f" %)" + ("" if r["distance_judged"] else ", not judged"))
        if r["speed"] == 0:
            distance = "in place"
        lines.append(
            f"| {r['case']} | {r['law']} | {_fmt(r['current'][0], 4)} | {r['ended_at']:.2f} | "
            f"{_fmt(r['kept'])} ({_fmt(r['min_margin'], 3)}) | {distance} | "
            f"{_fmt(r['drift'], 3)} ({_fmt(r['drift_limit'], 2)}) | "
            f"{_fmt(r['heading_drift_max_deg'], 2)} | "
            f"{_fmt(r['max_roll_deg'], 2)} / {_fmt(r['max_pitch_deg'], 2)} | "
            f"{_fmt(1000 * (r['height_error_max'] or 0.0), 3)} | "
            f"{_fmt(1000 * (r['slip_mean'] or 0.0), 2)} | "
            f"{'met' if r['success'] else 'missed: ' + ', '.join(r['reasons'])} |")
    lost = [r for r in data["rows"] if r["diagnosis"] is not None]
    if lost:
        lines += ["", "Envelopes lost (the leg, its joint farthest out on the last logged row, "
                  "what the foot was doing, the leg's largest |tau| / effort limit over the "
                  "last 0.5 s):", "",
                  "| case | law | leg / joint | out at [s] | passed 0.9 a at [s] | planned phase "
                  "(since [s]) | foot in contact (since [s]) | foot normal / tangential force [N] "
                  "| foot speed [m/s] | effort share | at the effort limit from [s] |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in lost:
            d = r["diagnosis"]
            effort = ", ".join(f"{j.split('_', 1)[1]} {v:.2f}"
                               for j, v in d["effort_share_last_0.5s"].items())
            lines.append(
                f"| {r['case']} | {r['law']} | {d['leg']} / {d['joint']} | {d['out_from']:.2f} | "
                f"{_fmt(d['above_0.9_from'])} | {d['planned']} ({d['phase_since']:.2f}) | "
                f"{_fmt(d['in_contact'])} ({d['contact_since']:.2f}) | "
                f"{d['normal_force']:.1f} / {d['tangential_force']:.1f} | "
                f"{d['foot_speed_last_50ms']:.3g} | {effort} | "
                f"{_fmt(d['at_effort_limit_from'])} |")
    return "\n".join(lines) + "\n"


def _values(text: str) -> tuple[float, ...]:
    """``a:b:step`` (both ends included) or ``a,b,c``, as numbers rounded to 10 digits."""
    if ":" in text:
        start, stop, step = (float(v) for v in text.split(":"))
        if not step > 0 or stop < start:
            raise argparse.ArgumentTypeError(f"bad range {text!r}: start:stop:step, step > 0")
        n = int(round((stop - start) / step)) + 1
        return tuple(round(start + i * step, 10) for i in range(n))
    return tuple(round(float(v), 10) for v in text.split(","))


def main() -> int:
    parser = argparse.ArgumentParser(prog="python tools/crab_robot.py")
    parser.add_argument("--only", choices=("targets", "clearance", "map", "current",
                                           "posture"),
                        required=True)
    parser.add_argument("--out", type=Path, default=Path("docs/crab-robot"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, help="override every run's duration [s]")
    parser.add_argument("--seeds", type=int, default=3, help="rough seabeds per map cell")
    parser.add_argument("--currents", type=_values,
                        help="the map's currents [m/s]: start:stop:step or a,b,c "
                             "(default RobotMap's 0,0.5,1,1.5)")
    parser.add_argument("--roughness", type=_values,
                        help="the map's seabed RMS heights [m]: start:stop:step or a,b,c "
                             "(default 0,0.02,0.04,0.06)")
    parser.add_argument("--laws", type=lambda text: tuple(text.split(",")),
                        help="the map's laws, comma-separated (default all five)")
    parser.add_argument("--map-folder", default="map",
                        help="the map's folder under --out (default map)")
    args = parser.parse_args()
    if args.only == "targets":
        study_targets(args.out, args.workers, args.duration)
    elif args.only == "clearance":
        study_clearance(args.out, args.workers, args.duration)
    elif args.only == "current":
        study_current(args.out, args.workers, args.duration)
    elif args.only == "posture":
        study_posture(args.out, args.workers)
    else:
        study_map(args.out, args.workers, args.duration, args.seeds, args.currents,
                  args.roughness, args.laws, args.map_folder)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
