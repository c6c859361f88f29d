"""Sweep benchmark: speed-up of 2 Dask workers over 1, and the machinery's per-run overhead.

Usage::

    python benchmarks/sweep_bench.py [--runs 200] [--duration 20] [--workers 1,2] [--json FILE]

Each configuration runs the same sweep of ``--runs`` paper-4.3 runs of ``--duration`` s
(Nonsingular PPTSMC, fault effectiveness drawn in [0.6, 0.8] so every run is its own) on a
LocalCluster of that many worker processes (one thread each), started and warmed up (the
numba cache loaded in every worker) before the clock starts. Reported:

* elapsed wall time of the sweep and the speed-up over the first configuration;
* overhead per run = (elapsed x workers - sum of the simulations' own wall time) / runs, as a
  fraction of the mean simulation: everything the sweep adds (scheduling, seeding, scenario
  building, metrics, Parquet writes, idle workers at the end);
* the task-side part of it (mean ``wall_time - sim_time`` of the rows).
"""

from __future__ import annotations

import argparse
import logging
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _spec(runs: int, duration: float):
    from uwrctl_pin.sweep.spec import parse_sweep_spec

    return parse_sweep_spec({
        "sweep": {"name": f"bench-{runs}x{duration:g}s", "scenario": "paper-4.3",
                  "controllers": ["nonsingular"], "samples": runs, "seed": 1},
        "set": {"simulation.duration": duration},
        "parameters": {"faults.0.effectiveness": {"dist": "uniform", "low": 0.6, "high": 0.8}},
    })


def measure(workers: int, runs: int, duration: float) -> dict:
    """One configuration: elapsed, overhead; the cluster's start-up is not timed."""
    from dask.distributed import Client, LocalCluster

    from uwrctl_pin.sweep.runner import sweep

    with tempfile.TemporaryDirectory() as tmp, \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                         dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        sweep(_spec(2 * workers, 0.05), Path(tmp) / "warm", client, progress=False,
              summary=False)
        started = time.perf_counter()
        outcome = sweep(_spec(runs, duration), Path(tmp) / "run", client, progress=False,
                        summary=False)
        elapsed = time.perf_counter() - started
    sim = np.array(outcome.table.column("sim_time").to_pylist(), dtype=float)
    wall = np.array(outcome.table.column("wall_time").to_pylist(), dtype=float)
    overhead = (elapsed * workers - sim.sum()) / runs
    return {"workers": workers, "runs": runs, "duration": duration, "elapsed": elapsed,
            "mean_sim": float(sim.mean()), "overhead_per_run": float(overhead),
            "overhead_fraction": float(overhead / sim.mean()),
            "task_overhead": float((wall - sim).mean()),
            "task_overhead_fraction": float((wall - sim).mean() / sim.mean())}


def main(argv: list[str] | None = None) -> int:
    """Run the configurations and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)
    results = [measure(int(w), args.runs, args.duration) for w in args.workers.split(",")]
    base = results[0]["elapsed"]
    print(f"{args.runs} paper-4.3 runs of {args.duration:g} s (nonsingular)")
    print(f"{'workers':>7} {'elapsed [s]':>12} {'speed-up':>9} {'mean run [s]':>13} "
          f"{'overhead/run':>13} {'task part':>10}")
    for r in results:
        r["speedup"] = base / r["elapsed"]
        print(f"{r['workers']:>7} {r['elapsed']:>12.1f} {r['speedup']:>9.2f} "
              f"{r['mean_sim']:>13.3f} {100 * r['overhead_fraction']:>12.1f}% "
              f"{100 * r['task_overhead_fraction']:>9.1f}%")
    if args.json:
        from uwrctl_pin.results.folders import write_json

        write_json({"results": results}, args.json)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
