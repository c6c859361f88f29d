"""Compile the package's numba kernels before the tests, in two processes at once.

``make test`` runs this first. numba caches each compiled kernel on disk (``cache=True``);
on a fresh checkout nothing is cached, and each of pytest's two workers would compile the
large kernels (the engine's ticks, the robot's ticks and step) itself, the same work twice.
Here the leg engine and the robot engine are compiled once each, side by side, by short
runs through the public API; the workers then load them from the cache.
"""

from __future__ import annotations

import subprocess
import sys
import time

LEG = """
import dataclasses
from uwrctl_pin.scenario.spec import load_scenario, run_scenario
for name in ("paper-4.3", "crab-walk"):
    scenario = load_scenario(name)
    scenario = dataclasses.replace(scenario, settings=dataclasses.replace(scenario.settings,
                                                                          duration=0.01))
    run_scenario(scenario)
"""

ROBOT = """
from uwrctl_pin.scenario.robot_walk import load_robot_scenario, run_robot_walk
walk = load_robot_scenario("crab-robot-rough").replace(duration=0.05, settle=0.02)
run_robot_walk(walk)
# the Python loop calls the same kernels from Python (its own specialisations), with the
# landing correction's path hold (a strong current)
run_robot_walk(walk.replace(current=(0.6, 0.0, 0.0)), engine="python")
"""


def main() -> int:
    """Run both compilations at once; the exit status is the first failure's, else 0."""
    started = time.perf_counter()
    jobs = {name: subprocess.Popen([sys.executable, "-c", code])
            for name, code in (("leg engine", LEG), ("robot engine", ROBOT))}
    status = 0
    for name, job in jobs.items():
        if job.wait() != 0 and status == 0:
            print(f"warm_kernels: compiling the {name} failed", file=sys.stderr)
            status = job.returncode
    print(f"warm_kernels: kernels compiled in {time.perf_counter() - started:.0f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
