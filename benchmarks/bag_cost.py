"""What a ROS 2 bag costs: the size and write time of a walk's bag (``uwrctl walk --bag``).

Run: python benchmarks/bag_cost.py [--scenario crab-robot-walk] [--duration 30]
         [--repeat 3]

Walks the scenario once (not timed), then writes its bag (``results/bag.write_bag``) into a
temporary folder ``--repeat`` times and prints the rows, messages, file size, and the
wall-clock and process-CPU time of the write (the median), beside the size of the same
walk's ``trajectory.npz`` (compressed).
"""

from __future__ import annotations

import argparse
import io
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from uwrctl_pin.results.bag import bag_content, write_bag
from uwrctl_pin.results.robot_walk import walk_arrays
from uwrctl_pin.scenario.robot_walk import load_robot_scenario, run_robot_walk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="crab-robot-walk")
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenario = load_robot_scenario(args.scenario).replace(duration=args.duration)
    outcome = run_robot_walk(scenario)
    content = bag_content(outcome)
    rows = len(content.t)
    messages = rows * (3 + (content.base is not None) + len(content.contacts))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **walk_arrays(outcome))
    walls, cpus, size = [], [], 0
    with tempfile.TemporaryDirectory() as folder:
        for i in range(args.repeat):
            path = Path(folder) / f"walk{i}.mcap"
            wall, cpu = time.perf_counter(), time.process_time()
            write_bag(outcome, path)
            walls.append(time.perf_counter() - wall)
            cpus.append(time.process_time() - cpu)
            size = path.stat().st_size
    print(f"{args.scenario}, {outcome.run.ended_at:g} s walked ({outcome.run.stop}): {rows} "
          f"rows, {messages} messages on {3 + (content.base is not None) + len(content.contacts)}"
          f" topics")
    print(f"  bag {size / 1e6:.2f} MB ({size / messages:.0f} B per message); "
          f"trajectory.npz {buffer.tell() / 1e6:.2f} MB")
    print(f"  write {statistics.median(walls):.2f} s wall, {statistics.median(cpus):.2f} s "
          f"CPU (median of {args.repeat}; {1e6 * statistics.median(walls) / messages:.1f} us "
          f"per message)")


if __name__ == "__main__":
    main()
