"""Per-run cost of the robustness sweep: compiled ticks against the rest (docs/performance.md).

Run: python benchmarks/engine_run_cost.py [--runs N]

CPU time (``time.process_time``, so a loaded machine inflates it less than wall time) of
``run_one`` on ``docs/sweeps/robustness-paper.toml``: with ``engine="compiled"`` split into
the compiled ticks (``engine_kernels.run_ticks``) and the rest (scenario, plant leg,
controller, tables, metrics, row), then with ``engine="python"``; medians over the runs;
the estimate of the 4 000-run sweep on two workers from the compiled per-run cost. It also
prints the largest relative difference of each run's row between the engines.
"""

import argparse
import functools
import math
import time
from pathlib import Path

import numpy as np

import uwrctl_pin.scenario.spec as scenario_module
import uwrctl_pin.sim.engine as engine_module
from uwrctl_pin.sim.simulator import simulate
from uwrctl_pin.sweep import runner as sweep
from uwrctl_pin.sweep.spec import load_sweep_spec

SPEC = Path(__file__).parents[1] / "docs/sweeps/robustness-paper.toml"
TIMES = ("wall_time", "sim_time", "time_per_step")


class _TimedKernels:
    """engine_kernels with run_ticks timed (CPU)."""

    def __init__(self, kernels):
        self._kernels = kernels
        self.spent = 0.0

    def __getattr__(self, name):
        return getattr(self._kernels, name)

    def run_ticks(self, *args):
        start = time.process_time()
        try:
            return self._kernels.run_ticks(*args)
        finally:
            self.spent += time.process_time() - start


def _rows_gap(spec, run_id):
    rows = {}
    for engine in ("python", "compiled"):
        scenario_module.simulate = functools.partial(simulate, engine=engine)
        rows[engine] = sweep.run_one(spec, run_id)
    gaps = {key: abs(a - rows["compiled"][key]) / max(abs(a), 1e-300)
            for key, a in rows["python"].items()
            if isinstance(a, float) and key not in TIMES and not math.isnan(a)}
    worst = max(gaps, key=gaps.get)
    return rows["python"]["controller"], worst, gaps[worst]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=80)
    args = parser.parse_args()
    spec = load_sweep_spec(SPEC)
    timed = _TimedKernels(engine_module.ek)
    engine_module.ek = timed
    for engine in ("compiled", "python"):
        scenario_module.simulate = functools.partial(simulate, engine=engine)
        for run_id in range(4):  # load the kernels outside the timing
            sweep.run_one(spec, run_id)
        cpu, ticks = [], []
        for run_id in range(8, 8 + (args.runs if engine == "compiled" else args.runs // 2)):
            timed.spent = 0.0
            start = time.process_time()
            sweep.run_one(spec, run_id)
            cpu.append(time.process_time() - start)
            ticks.append(timed.spent)
        cpu_ms, ticks_ms = 1e3 * np.median(cpu), 1e3 * np.median(ticks)
        if engine == "compiled":
            rest = 1e3 * np.median(np.array(cpu) - np.array(ticks))
            print(f"compiled: run_one {cpu_ms:.1f} ms CPU, ticks {ticks_ms:.1f} ms, rest "
                  f"{rest:.1f} ms = {100 * rest / cpu_ms:.0f} % of the run")
            estimate = spec.n_runs * np.median(cpu) / 2
            print(f"estimate: {spec.n_runs} runs on 2 workers = {estimate:.0f} s of compute "
                  f"(plus the cluster's start and summary)")
        else:
            print(f"python: run_one {cpu_ms:.1f} ms CPU")
    for run_id in range(12):
        controller, key, gap = _rows_gap(spec, run_id)
        print(f"row {run_id} ({controller}): largest relative difference {gap:.2e} ({key})")


if __name__ == "__main__":
    main()
