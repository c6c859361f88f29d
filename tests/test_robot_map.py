"""The robustness map of a walking robot (sweep/robot_map.py) on a real Dask LocalCluster."""

from __future__ import annotations

import json

import pytest

from uwrctl_pin.exceptions import SweepSpecError
from uwrctl_pin.scenario.robot_walk import load_robot_scenario
from uwrctl_pin.sweep.robot_map import RobotMap, done_keys, map_markdown, robot_map

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def grid():
    base = load_robot_scenario("crab-robot-rough").replace(duration=1.6, settle=0.5)
    return RobotMap(base=base, currents=(0.0, 0.4), roughness=(0.0, 0.02),
                    controllers=("nonsingular",), seeds=(1,))


def test_the_runs_of_a_map(grid):
    runs = grid.runs()
    assert len(runs) == 4  # 2 currents x (flat + one seeded rough seabed) x 1 law
    rough = grid.scenario(next(r for r in runs if r["rms"] > 0 and r["current"] > 0))
    assert rough.terrain.startswith("rough:rms=0.02") and rough.current == (0.4, 0.0, 0.0)
    assert rough.targets.clearance is False  # item 8: the targets without clearance
    flat_seeds = [r for r in RobotMap(base=grid.base, seeds=(1, 2, 3)).runs() if r["rms"] == 0]
    assert len({(r["controller"], r["current"]) for r in flat_seeds}) == len(flat_seeds)


def test_a_run_on_a_cached_plan_is_the_run_on_its_own(grid):
    """Runs of one seabed share a plan (robot_walk.plan_key): current and law do not enter
    its geometry, its feed-forward is tabulated again for the run's current
    (WalkPlan.with_water) and a run only reads it, so the cached plan gives the same run, bit
    for bit, in another current than the one it was built in."""
    import numpy as np

    from uwrctl_pin.scenario.robot_walk import plan_key, run_robot_walk

    runs = [r for r in grid.runs() if r["rms"] > 0]
    first, second = (grid.scenario(r) for r in runs)
    second = second.replace(controller="integral")
    assert first.current != second.current and plan_key(first) == plan_key(second)
    assert plan_key(first) != plan_key(first.replace(terrain="flat"))
    plans: dict = {}
    run_robot_walk(first, clearance_every=0, plans=plans)
    assert len(plans) == 1
    cached = run_robot_walk(second, clearance_every=0, plans=plans)
    alone = run_robot_walk(second, clearance_every=0)
    assert len(plans) == 1
    for name in ("q", "v", "tau", "foot_force"):
        np.testing.assert_array_equal(getattr(cached.run, name), getattr(alone.run, name))
    assert cached.metrics["distance"] == alone.metrics["distance"]


def test_bad_grids_are_named(grid):
    with pytest.raises(SweepSpecError, match="currents"):
        RobotMap(base=grid.base, currents=(-1.0,))
    with pytest.raises(SweepSpecError, match="seed"):
        RobotMap(base=grid.base, seeds=())


def test_a_map_on_a_local_cluster_resumes_and_summarises(grid, tmp_path):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        seen = []
        summary = robot_map(grid, tmp_path, client=client,
                            progress=lambda done, total: seen.append((done, total)))
        assert seen[-1] == (4, 4)
        assert len(done_keys(tmp_path)) == 4
        # a rerun finds every run written and runs none
        again = []
        robot_map(grid, tmp_path, client=client, progress=lambda d, t: again.append(d))
        assert again == []
        # a row made by other code (or another scenario) is not reused: it runs again
        stale = sorted((tmp_path / "runs").glob("*.json"))[0]
        row = json.loads(stale.read_text())
        stale.write_text(json.dumps({**row, "fingerprint": "other code"}))
        assert len(done_keys(tmp_path, grid)) == 3
        rerun = []
        robot_map(grid, tmp_path, client=client, progress=lambda d, t: rerun.append((d, t)))
        assert rerun == [(4, 4)] and len(done_keys(tmp_path, grid)) == 4
        longer = RobotMap(base=grid.base.replace(duration=1.7), currents=grid.currents,
                          roughness=grid.roughness, controllers=grid.controllers,
                          seeds=grid.seeds)
        assert done_keys(tmp_path, longer) == set()  # another base: nothing reused
    cells = summary["cells"]
    assert len(cells) == 4 and all(c["runs"] == 1 for c in cells)
    for cell in cells:
        assert 0.0 <= cell["wilson_low"] <= cell["rate"] <= cell["wilson_high"] <= 1.0
    rows = [json.loads(p.read_text()) for p in (tmp_path / "runs").glob("*.json")]
    assert all(r["status"] == "ok" for r in rows)
    text = map_markdown(summary)
    assert "**nonsingular**" in text and "RMS 20 mm" in text
    assert (tmp_path / "summary.md").read_text() == text


def test_the_map_draws_the_physical_limit(grid):
    """The critical current standing on every foot, as a row between the currents."""
    from uwrctl_pin.sweep.robot_map import critical_current

    limit = critical_current(grid)
    assert limit["limited_by"] == "sliding" and limit["speed"] == pytest.approx(0.7016,
                                                                                abs=2e-4)
    cell = {"controller": "nonsingular", "runs": 1, "success": 1, "wilson_low": 0.2,
            "wilson_high": 1.0, "reasons": {}}
    summary = {"controllers": ["nonsingular"], "currents": [0.5, 0.6, 0.8, 1.0],
               "roughness": [0.0], "critical_current": limit,
               "cells": [dict(cell, current=c, rms=0.0) for c in (0.5, 0.6, 0.8, 1.0)]}
    lines = map_markdown(summary).splitlines()
    rows = [line.split(" |")[0] for line in lines if line.startswith("| ")]
    assert rows[1:] == ["| 0.5", "| 0.6", "| **0.70 m/s: critical current**", "| 0.8", "| 1"]
    assert "sliding beyond" in lines[lines.index(next(x for x in lines if "critical" in x))]
