"""The real-time loop benchmark behind ``uwrctl bench --only realtime`` (docs/realtime.md).

A :class:`~uwrctl_pin.adapters.realtime.RealtimeLoop` runs hosted
:class:`~uwrctl_pin.adapters.ros2_control.JointEffortController` s at 1 kHz against the wall
clock, for

* one leg: the paper's two-link leg with paper-4.1's reference, envelope and gains;
* six legs: the bundled crab robot, one controller per leg, each on that leg's fixed-base
  model (``robot.leg(name)``) with the crab's gains (:data:`ROBOT_GAINS`), the envelope
  a(t) = 0.3 e^-t + 0.05 rad and a sinusoid about the standing posture (0.1 rad at
  2 rad/s, each leg a sixth of a turn behind the last); the loop's joints
  are the robot's 18 (``robot.joint_names``), each leg a view of its three.

Plant stand-in: a :class:`~uwrctl_pin.plants.pinocchio.PinocchioPlant` per leg (the leg's
own fixed-base model, RK4, dt = the period): the loop's ``write_command`` holds the tick's
efforts, its next ``read_state`` steps the plants with them up to the new tick's time and
reads their state back: outside the timed part (``compute``: the controllers' updates only)
but inside the period (``busy``). So the controllers see a real
closed-loop state, the adaptive estimates and the errors move as in a run and the envelope
is kept over the whole measurement, while what is timed is what a robot stack's control
thread would run. A cheaper stand-in (the state replayed from the reference) was not used:
the estimates would see no plant and the loop's read/write path would not be exercised.

Each case is timed for ``seconds`` of ticks (after ``warmup`` ticks), then the allocations
of ``alloc_ticks`` further ticks are measured with tracemalloc (a separate, traced run: a
traced tick is slower). ``busy`` processes (``python -c "while True: pass"``) run beside the
loop when asked, started before the cases and killed after.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..adapters.realtime import RealtimeLoop, allocations_per_tick, fifo_priority
from ..adapters.ros2_control import JointEffortController
from ..control import make_controller
from ..control.performance import ExponentialPerformance
from ..exceptions import UwrctlError
from ..plants.pinocchio import PinocchioPlant
from ..robot.bundled import CRAB_STANDING_ANGLES, crab_robot
from ..scenario.robot_walk import ROBOT_GAINS
from ..scenario.spec import load_scenario
from ..sim.references import SinusoidReference

__all__ = ["LAWS", "paper_loop", "crab_loop", "bench_realtime", "format_realtime_table",
           "busy_processes"]

#: The laws measured: the two PPTSMC of the paper.
LAWS = ("nonsingular", "integral")


class _LegPlants:
    """Per-leg plants behind the loop's state and effort arrays (the robot stand-in).

    ``write`` holds the tick's efforts; the next ``read`` steps each plant with them, in
    steps of the period, up to the new tick's time (a zero-order hold over skipped
    deadlines too), then copies the state into the loop's arrays.
    """

    def __init__(self, plants: list[PinocchioPlant], parts: list[slice], period: float,
                 starts: list[tuple[np.ndarray, np.ndarray]]):
        self.plants, self.parts, self.period = plants, parts, period
        self.held = np.zeros(parts[-1].stop)
        for plant, part, (q0, v0) in zip(plants, parts, starts, strict=True):
            plant.step(0.0, self.held[part], period)  # load the compiled step once
            plant.reset(0.0, q0, v0)
        self.time = 0.0

    def read(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        period, held = self.period, self.held
        while self.time < t - 0.5 * period:
            for plant, part in zip(self.plants, self.parts, strict=True):
                plant.step(self.time, held[part], period)
            self.time += period
        for plant, part in zip(self.plants, self.parts, strict=True):
            position[part] = plant.q
            velocity[part] = plant.v

    def write(self, t: float, effort: np.ndarray) -> None:
        self.held[:] = effort


def paper_loop(law: str, period: float = 1e-3, capacity: int = 10_000,
               **options: Any) -> RealtimeLoop:
    """One leg: the paper's leg under ``law`` with paper-4.1's reference, envelope, gains.

    ``options`` go to :class:`RealtimeLoop` (``spin``, ``clock``, ``sleep``).
    """
    scenario = load_scenario("paper-4.1")
    leg = scenario.build_leg()
    adapter = JointEffortController()
    adapter.configure(leg, {"controller": law, "reference": scenario.reference,
                            "performance": scenario.performance,
                            "gains": scenario.gains.get(law, {})})
    plants = _LegPlants([PinocchioPlant(leg)], [slice(0, leg.p)], period,
                        [(scenario.q0, scenario.v0)])
    return _loop([adapter], leg.joint_names, plants, period, capacity, options)


def crab_loop(law: str, period: float = 1e-3, capacity: int = 10_000,
              **options: Any) -> RealtimeLoop:
    """Six legs: the crab robot, one ``law`` controller per leg on ``robot.leg(name)``.

    ``options`` go to :class:`RealtimeLoop` (``spin``, ``clock``, ``sleep``).
    """
    robot = crab_robot(geometry=False)
    performance = ExponentialPerformance(b1=0.3, b2=1.0, b3=0.05)
    adapters, plants, parts, starts = [], [], [], []
    index = {name: i for i, name in enumerate(robot.joint_names)}
    for n, name in enumerate(robot.leg_names):
        leg = robot.leg(name)
        reference = SinusoidReference(amplitude=0.1, frequency=2.0, phase=n * np.pi / 3,
                                      offset=CRAB_STANDING_ANGLES, p=leg.p)
        controller = make_controller(law, leg, performance=performance, **ROBOT_GAINS[law])
        adapter = JointEffortController()
        adapter.configure(leg, {"controller": controller, "reference": reference})
        adapters.append(adapter)
        plants.append(PinocchioPlant(leg))
        starts.append(reference.evaluate(0.0)[:2])
        start = index[leg.joint_names[0]]
        parts.append(slice(start, start + leg.p))
    return _loop(adapters, robot.joint_names, _LegPlants(plants, parts, period, starts),
                 period, capacity, options)


def _loop(adapters: list[JointEffortController], joint_names: tuple[str, ...],
          plants: _LegPlants, period: float, capacity: int, options: dict[str, Any]
          ) -> RealtimeLoop:
    loop = RealtimeLoop(adapters, joint_names, period, read_state=plants.read,
                        write_command=plants.write, capacity=capacity, **options)
    loop.activate(0.0)
    return loop


def measure(loop: RealtimeLoop, ticks: int, warmup: int = 200, alloc_ticks: int = 1000
            ) -> dict[str, Any]:
    """Time ``ticks`` ticks of ``loop`` after ``warmup``; then trace 2 x ``alloc_ticks``.

    A controller that loses its envelope (a run of missed deadlines on a loaded machine
    can do it) ends the case: the row has what ran and ``stopped`` names the error.
    """
    row: dict[str, Any] = {"stopped": None}
    try:
        loop.run(warmup)
        loop.clear_records()
        loop.run(ticks)
    except UwrctlError as exc:
        row["stopped"] = f"{type(exc).__name__} after {loop.ticks} ticks: {exc}"
    row.update(loop.summary())
    row["allocations"] = None
    if row["stopped"] is None:
        try:
            row["allocations"] = allocations_per_tick(loop, alloc_ticks, warmup=0)
        except UwrctlError as exc:
            row["stopped"] = f"{type(exc).__name__} while tracing allocations: {exc}"
    return row


@contextlib.contextmanager
def busy_processes(count: int) -> Iterator[list[subprocess.Popen]]:
    """``count`` processes spinning ``while True: pass`` beside the caller, killed after."""
    processes = [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                                  stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL) for _ in range(count)]
    try:
        time.sleep(0.5)  # let them reach the spin before anything is timed
        yield processes
    finally:
        for process in processes:
            process.kill()
        for process in processes:
            process.wait()


def bench_realtime(seconds: float = 5.0, busy: int = 0, fifo: int | None = None,
                   quick: bool = False, alloc_ticks: int = 1000) -> dict[str, Any]:
    """Each case (paper leg and crab, both laws) for ``seconds`` at 1 kHz.

    Args:
        seconds: Timed ticks per case [s of 1 kHz].
        busy: Spinning processes beside the loop (killed after).
        fifo: Run the loop under SCHED_FIFO at this priority (None: the default policy).
        quick: At most 0.5 s and 200 traced ticks per case.
        alloc_ticks: Ticks per traced run of the allocation measurement.

    Returns:
        ``{"seconds", "busy", "fifo", "fifo_granted", "load_before", "cpus", "cases":
        {label: {law: row}}}``, each row the loop's :meth:`~RealtimeLoop.summary` with its
        ``allocations`` (:func:`allocations_per_tick`) and ``stopped`` (None, or why the
        case ended early).
    """
    if quick:
        seconds, alloc_ticks = min(seconds, 0.5), min(alloc_ticks, 200)
    ticks = max(1, round(seconds * 1000))
    builders = {"paper leg (1 x p=2)": paper_loop, "crab (6 x p=3)": crab_loop}
    loops = {label: {law: build(law, capacity=ticks) for law in LAWS}
             for label, build in builders.items()}
    report: dict[str, Any] = {"seconds": ticks / 1000, "busy": busy, "fifo": fifo,
                              "load_before": os.getloadavg()[0], "cpus": os.cpu_count(),
                              "cases": {}}
    with busy_processes(busy), fifo_priority(fifo) as granted:
        report["fifo_granted"] = granted
        for label, by_law in loops.items():
            report["cases"][label] = {law: measure(loop, ticks, alloc_ticks=alloc_ticks)
                                      for law, loop in by_law.items()}
    return report


def format_realtime_table(report: dict[str, Any]) -> str:
    """The report as the Markdown table of docs/realtime.md."""
    policy = ("SCHED_FIFO " + str(report["fifo"]) if report.get("fifo_granted")
              else "default scheduling" + (" (SCHED_FIFO refused)" if report.get("fifo")
                                           else ""))
    lines = [f"{report['seconds']:g} s of 1 kHz ticks per row, {report['busy']} busy "
             f"process(es) beside, {policy}, load average {report['load_before']:.2f} "
             f"before ({report['cpus']} CPUs)", "",
             "| case | law | tick p50 / p99 / max [us] | wake-up late p50 / p99 / max [us] "
             "| busy p99 [us] | overruns (missed) | kept B/tick | peak B | CPU |",
             "|---|---|---|---|---|---|---|---|---|"]
    stopped = []
    for label, by_law in report["cases"].items():
        for law, row in by_law.items():
            c, j, b, a = row["compute"], row["jitter"], row["busy"], row["allocations"]
            kept = "-" if a is None else f"{a['bytes_per_tick']:.2f}"
            peak = "-" if a is None else f"{a['peak_bytes']:.0f}"
            lines.append(
                f"| {label} | {law} | {c['p50_us']:.1f} / {c['p99_us']:.1f} / "
                f"{c['max_us']:.0f} | {j['p50_us']:.1f} / {j['p99_us']:.1f} / "
                f"{j['max_us']:.0f} | {b['p99_us']:.0f} | {row['overruns']} "
                f"({row['missed']}) | {kept} | {peak} | {row['cpu_share']:.0%} |")
            if row["stopped"]:
                stopped.append(f"{label}, {law}: stopped: {row['stopped']}")
    return "\n".join(lines + ([""] + stopped if stopped else []))
