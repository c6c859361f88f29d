"""A robustness map of a walking robot on Dask: success per (current, roughness, law).

Every cell of the grid (current speed x seabed roughness x controller) is run on several
seeded rough seabeds; a run succeeds when it meets its scenario's targets without the
clearance term (:func:`~uwrctl_pin.scenario.robot_walk.judge`, issue 24 item 8). A cell
reports its success rate with a Wilson interval and, for the runs that fail, the reasons
(envelope, tip-over, slip, fall-behind, height).

The runs go to a Dask cluster (a ``LocalCluster`` of one-thread workers by default,
:func:`~.runner.connect`). Each finished run is one JSON file in ``<out>/runs/``, written
atomically, so an interrupted map loses nothing finished and a rerun runs only what is
missing. ``<out>/summary.json`` and ``summary.md`` are rewritten at the end.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..exceptions import SweepSpecError
from ..files import atomic_write_text
from ..scenario.robot_walk import RobotWalkScenario, judge, run_robot_walk
from .summary import wilson_interval

__all__ = ["RobotMap", "run_map_cell", "robot_map", "summarize_map", "map_markdown"]


@dataclass(frozen=True)
class RobotMap:
    """The grid of a robustness map.

    Attributes:
        base: The scenario every run starts from (its terrain's seed and roughness, its
            current and its controller are replaced per run).
        currents: Current speeds [m/s], across the walking direction (world x).
        roughness: Seabed RMS heights [m] (0: flat).
        controllers: The laws (every leg the same).
        seeds: Seeds of the rough seabed per cell.
        correlation_length: Of the rough seabed [m].
    """

    base: RobotWalkScenario
    currents: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5)
    roughness: tuple[float, ...] = (0.0, 0.02, 0.04, 0.06)
    controllers: tuple[str, ...] = ("nonsingular", "integral", "asmc", "aftsmc", "ctpd")
    seeds: tuple[int, ...] = (1, 2, 3)
    correlation_length: float = 0.3

    def __post_init__(self) -> None:
        for name in ("currents", "roughness"):
            values = getattr(self, name)
            if not values or not all(math.isfinite(v) and v >= 0 for v in values):
                raise SweepSpecError(f"robot map: {name} must be numbers >= 0, got "
                                     f"{list(values)}")
        if not self.seeds or not self.controllers:
            raise SweepSpecError("robot map: give at least one seed and one controller")

    def runs(self) -> list[dict[str, Any]]:
        """Every run of the map: its key and its parameters."""
        out = []
        for current, rms, law, seed in itertools.product(self.currents, self.roughness,
                                                          self.controllers, self.seeds):
            if rms == 0 and seed != self.seeds[0]:
                continue  # a flat seabed has no seed: one run per cell
            key = f"{law}-c{current:g}-r{rms:g}-s{seed}"
            out.append({"key": key, "controller": law, "current": current, "rms": rms,
                        "seed": seed})
        return out

    def scenario(self, run: dict[str, Any]) -> RobotWalkScenario:
        """The scenario of one run of the map."""
        terrain = ("flat" if run["rms"] == 0 else
                   f"rough:rms={run['rms']:g},length={self.correlation_length:g},"
                   f"seed={run['seed']}")
        targets = dataclasses.replace(self.base.targets, clearance=False)
        return self.base.replace(name=f"{self.base.name}-map-{run['key']}",
                                 controller=run["controller"], terrain=terrain,
                                 current=(float(run["current"]), 0.0, 0.0), targets=targets)


#: The plans this process has built for a map's runs, by seabed (robot_walk.plan_key): a
#: map's runs of one seabed differ by their current and law, which do not enter the plan's
#: geometry (the current's drag is tabulated again per run, WalkPlan.with_water), and
#: building it (each leg's IK at every grid node) costs about half the 30 s walk.
_PLANS: dict[str, Any] = {}
#: At most this many plans kept (the oldest dropped first): a map of 7 seabeds x 3 seeds
#: needs 19; a plan of a 30 s crab walk holds about 1.5 MB of tables.
PLAN_CACHE_SIZE = 32


def run_map_cell(grid: RobotMap, run: dict[str, Any]) -> dict[str, Any]:
    """One run of the map, as a JSON-ready row (the failure reasons included)."""
    scenario = grid.scenario(run)
    try:
        outcome = run_robot_walk(scenario, clearance_every=0, plans=_PLANS)
        while len(_PLANS) > PLAN_CACHE_SIZE:
            _PLANS.pop(next(iter(_PLANS)))
    except Exception as exc:  # a run that cannot start is a row, not a lost map
        return {**run, "status": "error", "success": False, "reasons": ["error"],
                "message": f"{type(exc).__name__}: {exc}"}
    reasons = judge(scenario, outcome.run, outcome.metrics)
    m = outcome.metrics
    return {**run, "status": "ok", "success": not reasons,
            "reasons": [str(r) for r in reasons],
            "distance_ratio": m["distance_ratio"], "max_roll_deg": m["max_roll_deg"],
            "max_pitch_deg": m["max_pitch_deg"], "height_error_max": m["height_error_max"],
            "slip_mean": m["slip_mean"], "kept": m["kept"], "ended_at": m["ended_at"],
            "min_margin": min(m["margin"].values())}


def _runs_folder(out: Path) -> Path:
    return out / "runs"


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """A digest of the package's Python sources: a run made by other code is not reused.

    A map's run is keyed by its cell; without this, a rerun after a fix of the physics (0.2:
    the plant's buoyancy) or with another base scenario (another duration) reused the old
    rows and published them as new.
    """
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def run_fingerprint(grid: RobotMap, run: dict[str, Any]) -> str:
    """What makes a run's row reusable: its scenario (all its fields) and the code."""
    text = repr(grid.scenario(run)) + code_digest()
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def done_keys(out: str | os.PathLike, grid: RobotMap | None = None) -> set[str]:
    """Keys of the runs already written under ``out``.

    With ``grid``, only those whose fingerprint (:func:`run_fingerprint`) is this grid's
    scenario's and this code's: a row without one (an older version) or with another runs
    again.
    """
    paths = sorted(_runs_folder(Path(out)).glob("*.json"))
    if grid is None:
        return {p.stem for p in paths}
    expected = {run["key"]: run_fingerprint(grid, run) for run in grid.runs()}
    done = set()
    for path in paths:
        try:
            row = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue  # unreadable: run again
        if isinstance(row, dict) and row.get("fingerprint") == expected.get(path.stem):
            done.add(path.stem)
    return done


def robot_map(grid: RobotMap, out: str | os.PathLike, *, client: Any = None,
              workers: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Run every missing run of the map on Dask and write the summary.

    Args:
        grid: The map.
        out: Its folder (``runs/`` one JSON per run, ``summary.json``, ``summary.md``).
        client: A ``dask.distributed.Client`` (default a LocalCluster of ``workers``).
        workers: Processes of the default cluster.
        progress: Called with (finished, total) after each run.

    Returns:
        The summary (:func:`summarize_map`).
    """
    from .runner import connect

    folder = _runs_folder(Path(out))
    folder.mkdir(parents=True, exist_ok=True)
    runs = grid.runs()
    done = done_keys(out, grid)  # a row of other code or another scenario is run again
    todo = [run for run in runs if run["key"] not in done]
    fingerprints = {run["key"]: run_fingerprint(grid, run) for run in todo}
    finished = len(runs) - len(todo)
    if todo:
        from dask.distributed import as_completed

        client, cluster = connect(client, workers)
        try:
            futures = [client.submit(run_map_cell, grid, run, key=f"robot-map-{run['key']}",
                                     pure=False) for run in todo]
            for future in as_completed(futures):
                row = {**future.result()}
                row["fingerprint"] = fingerprints[row["key"]]
                atomic_write_text(folder / f"{row['key']}.json", json.dumps(row, indent=1))
                finished += 1
                if progress is not None:
                    progress(finished, len(runs))
        finally:
            if cluster is not None:
                client.close()
                cluster.close()
    summary = summarize_map(grid, out)
    atomic_write_text(Path(out) / "summary.json", json.dumps(summary, indent=1))
    atomic_write_text(Path(out) / "summary.md", map_markdown(summary))
    return summary


def summarize_map(grid: RobotMap, out: str | os.PathLike) -> dict[str, Any]:
    """Success rate per cell (Wilson 95 % interval) and the reasons of the failures."""
    keys = {run["key"] for run in grid.runs()}  # a folder may hold rows of a larger grid
    rows = [json.loads(p.read_text(encoding="utf-8"))
            for p in sorted(_runs_folder(Path(out)).glob("*.json")) if p.stem in keys]
    cells: dict[tuple[str, float, float], list[dict[str, Any]]] = {}
    for row in rows:
        cells.setdefault((row["controller"], row["current"], row["rms"]), []).append(row)
    table = []
    for (law, current, rms), group in sorted(cells.items()):
        n = len(group)
        ok = sum(1 for r in group if r["success"])
        low, high = wilson_interval(ok, n)
        reasons: dict[str, int] = {}
        for r in group:
            for reason in r["reasons"]:  # every target a run missed
                reasons[reason] = reasons.get(reason, 0) + 1
        table.append({"controller": law, "current": current, "rms": rms, "runs": n,
                      "success": ok, "rate": ok / n, "wilson_low": low, "wilson_high": high,
                      "reasons": reasons})
    return {"base": grid.base.name, "duration": grid.base.duration,
            "critical_current": critical_current(grid),
            "currents": list(grid.currents), "roughness": list(grid.roughness),
            "controllers": list(grid.controllers), "seeds": list(grid.seeds),
            "cells": table, "runs": len(rows)}


def critical_current(grid: RobotMap) -> dict[str, Any] | None:
    """The line the map draws: the base robot's critical current standing on flat ground.

    :func:`~uwrctl_pin.effects.current_limit.current_limit` on every foot, the current along
    world x as the map's.
    """
    base = grid.base
    if base.density <= 0:
        return None
    from ..effects.current_limit import current_limit
    from ..scenario.robot_walk import scenario_robot

    robot = scenario_robot(base)
    if robot.collision_model is None or robot.collision_model.ngeoms == 0:
        return None
    limit = current_limit(robot, 0.0, direction=(1.0, 0.0, 0.0), density=base.density,
                          mu=base.mu)
    return {"speed": limit.critical if math.isfinite(limit.critical) else None,
            "limited_by": str(limit.limited_by), "sliding": limit.critical_sliding
            if math.isfinite(limit.critical_sliding) else None,
            "tipping": limit.critical_tipping if math.isfinite(limit.critical_tipping)
            else None}


def map_markdown(summary: dict[str, Any]) -> str:
    """The map as Markdown: one table per controller, current down, roughness across."""
    lines = []
    by_law: dict[str, dict[tuple[float, float], dict[str, Any]]] = {}
    for cell in summary["cells"]:
        by_law.setdefault(cell["controller"], {})[(cell["current"], cell["rms"])] = cell
    roughness: Sequence[float] = summary["roughness"]
    for law in summary["controllers"]:
        cells = by_law.get(law, {})
        lines.append(f"**{law}** (success / runs [Wilson 95 %]; the targets missed, by how "
                     f"many runs)")
        lines.append("")
        lines.append("| current [m/s] | " + " | ".join(f"RMS {1000 * r:g} mm"
                                                      for r in roughness) + " |")
        lines.append("|---|" + "---|" * len(roughness))
        limit = summary.get("critical_current") or {}
        line = limit.get("speed")
        for current in summary["currents"]:
            if line is not None and current > line:
                # the physical limit, drawn once between the currents below and above it
                lines.append(f"| **{line:.2f} m/s: critical current** | "
                             + " | ".join([f"standing on every foot, {limit['limited_by']} "
                                           f"beyond (docs/crab-robot.md)"]
                                          + [""] * (len(roughness) - 1)) + " |")
                line = None
            row = []
            for rms in roughness:
                cell = cells.get((current, rms))
                if cell is None:
                    row.append("-")
                    continue
                why = ", ".join(f"{k} {v}" for k, v in sorted(cell["reasons"].items()))
                row.append(f"{cell['success']}/{cell['runs']} "
                           f"[{cell['wilson_low']:.2f}, {cell['wilson_high']:.2f}]"
                           + (f" ({why})" if why else ""))
            lines.append(f"| {current:g} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)
