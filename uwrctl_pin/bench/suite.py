"""Benchmarks measured in one process, as medians over repetitions (``uwrctl bench``).

For each leg (p = 2 paper leg, solo12's FL leg, generated chains p = 3, 6, 12, 24):

* ``terms_us``: the Pinocchio terms a tick needs, crba + nonLinearEffects +
  computeGeneralizedGravity, called bare;
* ``update_us[controller]``: one ``update`` of each controller;
* ``step_us[controller]``: one closed-loop step of :func:`uwrctl_pin.simulate` (controller
  tick, faults, disturbance, logging, RK4 plant), from a run's wall time / steps;
* ``floor_us``: a bare loop of the same Pinocchio calls with no controller: the terms, four
  ``aba`` calls and the RK4 arithmetic in plain numpy;
* ratios ``step_over_floor`` (c/d) and ``update_over_terms`` (b/a);
* ``latency`` (p = 2, 3, 12): each controller's ``reset`` (which warms it up), its first
  ``update`` after that, and the median, p99 and max of single ``update`` calls timed one
  by one into a caller's buffer (``out=``), as a real-time loop calls it;
* ``realtime``: the 1 kHz wall-clock loop hosting one leg and the crab's six
  (:mod:`.realtime`, docs/realtime.md).

Keys are documented in ``docs/performance.md``.
"""

from __future__ import annotations

import functools
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ..control import CONTROLLERS, make_controller
from ..legs.leg import Leg, example_robot_leg, paper_leg, serial_leg
from ..scenario.spec import generic_scenario, run_scenario
from .engine import bench_engine, format_engine_table
from .realtime import bench_realtime, format_realtime_table
from .water import bench_water_plants, format_water_table

__all__ = ["bench_legs", "latency_legs", "tick_latency", "run_benchmarks", "format_table"]


def bench_legs() -> dict[str, Leg]:
    """The benchmarked legs by label."""
    return {
        "paper (p=2)": paper_leg(),
        "solo12 FL (p=3)": example_robot_leg("solo12", geometry=False),
        "chain p=3": serial_leg(3),
        "chain p=6": serial_leg(6),
        "chain p=12": serial_leg(12),
        "chain p=24": serial_leg(24),
    }


def latency_legs() -> dict[str, Leg]:
    """The legs of the tick-latency benchmark by label (p = 2, 3, 12)."""
    return {"paper (p=2)": paper_leg(), "solo12 FL (p=3)": example_robot_leg("solo12",
                                                                             geometry=False),
            "chain p=12": serial_leg(12)}


def tick_latency(leg: Leg, name: str, ticks: int = 20000, fresh: int = 7
                 ) -> dict[str, float]:
    """Time a controller's reset, its first update and ``ticks`` single updates [us].

    ``fresh`` new controllers are each reset and updated once (reset and first update:
    medians over them, and the largest first update); the last one then runs ``ticks``
    updates, each timed alone with ``perf_counter_ns``. The state follows the scenario's
    reference with a small offset, so the estimates move as in a run.
    """
    scenario = generic_scenario(leg, duration=1.0)
    reference = scenario.reference
    offset = 0.01 * np.ones(leg.p)
    clock = time.perf_counter_ns
    out = np.empty(leg.p)
    dt = 1e-3
    resets, firsts = [], []
    for _ in range(fresh):
        q_d, v_d, a_d = reference.evaluate(0.0)
        q = q_d + offset
        controller = make_controller(name, leg, performance=scenario.performance)
        start = clock()
        controller.reset(0.0, q, v_d, q_d, v_d)
        resets.append(clock() - start)
        start = clock()
        controller.update(0.0, q, v_d, q_d, v_d, a_d, dt, out=out)
        firsts.append(clock() - start)
    samples = np.empty(ticks)
    for n in range(ticks):
        t = (n + 1) * dt
        reference.evaluate_into(t, q_d, v_d, a_d)
        np.add(q_d, offset, out=q)
        start = clock()
        controller.update(t, q, v_d, q_d, v_d, a_d, dt, out=out)
        samples[n] = clock() - start
    steady = samples / 1e3
    median = float(np.median(steady))
    first = statistics.median(firsts) / 1e3
    return {"reset_us": statistics.median(resets) / 1e3, "first_us": first,
            "first_max_us": max(firsts) / 1e3, "median_us": median,
            "p99_us": float(np.percentile(steady, 99)), "max_us": float(np.max(steady)),
            "first_over_median": first / median}


def _median_us(function: Callable[[], object], number: int, repeat: int) -> float:
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        samples.append((time.perf_counter() - start) / number)
    return statistics.median(samples) * 1e6


def _floor_loop(leg: Leg, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                h: float) -> Callable[[], object]:
    model, data = leg.model, leg.data
    config = leg.configuration(q)
    crba_convention, aba_convention = leg.crba_convention, leg.aba_convention

    def aba(config, v, tau):
        return pin.aba(model, data, config, v, tau, aba_convention)

    def step():
        pin.crba(model, data, config, crba_convention)
        pin.nonLinearEffects(model, data, config, v)
        pin.computeGeneralizedGravity(model, data, config)
        a1 = aba(config, v, tau).copy()
        q2 = q + 0.5 * h * v
        v2 = v + 0.5 * h * a1
        a2 = aba(config, v2, tau).copy()
        q3 = q + 0.5 * h * v2
        v3 = v + 0.5 * h * a2
        a3 = aba(config, v3, tau).copy()
        q4 = q + h * v3
        v4 = v + h * a3
        a4 = aba(config, v4, tau)
        return (q + h / 6 * (v + 2 * (v2 + v3) + v4), v + h / 6 * (a1 + 2 * (a2 + a3) + a4),
                q2, q3, q4)

    return step


def bench_leg(leg: Leg, repeat: int = 7, quick: bool = False) -> dict[str, Any]:
    """Measure one leg."""
    number = 500 if quick else 3000
    scenario = generic_scenario(leg, duration=0.5 if quick else 2.0)
    rng = np.random.default_rng(0)
    q = scenario.q0.copy()
    v = 0.1 * rng.standard_normal(leg.p)
    tau = leg.gravity_torque(q)
    config = leg.configuration(q)
    model, data = leg.model, leg.data

    def terms():
        pin.crba(model, data, config, leg.crba_convention)
        pin.nonLinearEffects(model, data, config, v)
        pin.computeGeneralizedGravity(model, data, config)

    out: dict[str, Any] = {"p": leg.p, "leg": leg.name}
    out["terms_us"] = _median_us(terms, number, repeat)
    out["floor_us"] = _median_us(_floor_loop(leg, q, v, tau, 1e-3), number, repeat)
    q_d, v_d, a_d = scenario.reference.evaluate(0.0)
    out["update_us"], out["step_us"] = {}, {}
    for name in CONTROLLERS:
        controller = make_controller(name, leg, performance=scenario.performance)
        controller.reset(0.0, q, np.zeros(leg.p), q_d, v_d)
        controller.update(0.0, q, v, q_d, v_d, a_d, 1e-3)  # compile outside the timing
        out["update_us"][name] = _median_us(
            functools.partial(controller.update, 0.001, q, v, q_d, v_d, a_d, 1e-3), number,
            repeat)
        run_scenario(scenario, controller=name, duration=0.05)  # load/compile the kernels
        steps = []
        for _ in range(max(3, repeat // 2)):
            result = run_scenario(scenario, controller=name)
            steps.append(result.metrics["time_per_step"] * 1e6)
        out["step_us"][name] = statistics.median(steps)
    out["update_over_terms"] = {n: u / out["terms_us"] for n, u in out["update_us"].items()}
    out["step_over_floor"] = {n: s / out["floor_us"] for n, s in out["step_us"].items()}
    return out


def run_benchmarks(repeat: int = 7, quick: bool = False, only: str = "all",
                   realtime: dict[str, Any] | None = None) -> dict[str, Any]:
    """Measure every benchmarked leg, the tick latency and the paper-4.1 20 s run.

    Args:
        repeat: Repetitions per median.
        quick: Fewer iterations.
        only: "all", or one part: "legs", "latency", "paper", "water", "engine",
            "realtime".
        realtime: Options of :func:`~uwrctl_pin.bench.realtime.bench_realtime`
            (``seconds``, ``busy``, ``fifo``).
    """
    report: dict[str, Any] = {
        "machine": {"python": platform.python_version(), "processor": platform.machine(),
                    "pinocchio": pin.__version__},
        "repeat": repeat,
    }
    if only in ("all", "legs"):
        legs = {label: bench_leg(leg, repeat, quick) for label, leg in bench_legs().items()}
        report["legs"] = legs
        p2 = legs["paper (p=2)"]["step_us"]["nonsingular"]
        p24 = legs["chain p=24"]["step_us"]["nonsingular"]
        report["step_p24_over_p2"] = p24 / p2
    if only in ("all", "latency"):
        ticks = 2000 if quick else 20000
        report["latency"] = {label: {name: tick_latency(leg, name, ticks) for name in CONTROLLERS}
                             for label, leg in latency_legs().items()}
    if only in ("all", "paper"):
        run_scenario("paper-4.1", duration=0.05)  # load the kernels outside the timing
        runs, loops, cpu = [], [], []
        for _ in range(1 if quick else max(3, repeat // 2)):
            start, start_cpu = time.perf_counter(), time.process_time()
            result = run_scenario("paper-4.1")
            cpu.append(time.process_time() - start_cpu)
            runs.append(time.perf_counter() - start)
            loops.append(result.metrics["wall_time"])
        report["paper_4_1_run_s"] = statistics.median(runs)
        report["paper_4_1_loop_s"] = statistics.median(loops)
        # CPU time of this process: what the run costs on a machine shared with others.
        report["paper_4_1_cpu_s"] = statistics.median(cpu)
    if only in ("all", "water"):
        report["water"] = bench_water_plants(repeat, quick)
    if only in ("all", "engine"):
        report["engine"] = bench_engine(repeat, quick)
    if only in ("all", "realtime"):
        report["realtime"] = bench_realtime(quick=quick, **(realtime or {}))
    return report


def format_table(report: dict[str, Any]) -> str:
    """The report as a Markdown table (the one in docs/performance.md)."""
    lines = []
    if "legs" in report:
        lines += _legs_table(report)
    if "latency" in report:
        lines += ["", "| leg | controller | reset [us] | first update [us] (max) "
                  "| median [us] | p99 [us] | max [us] | first/median |",
                  "|---|---|---|---|---|---|---|---|"]
        for label, by_name in report["latency"].items():
            for name, row in by_name.items():
                lines.append(
                    f"| {label} | {name} | {row['reset_us']:.0f} | {row['first_us']:.2f} "
                    f"({row['first_max_us']:.1f}) | {row['median_us']:.2f} "
                    f"| {row['p99_us']:.2f} | {row['max_us']:.1f} "
                    f"| {row['first_over_median']:.2f} |")
    if "paper_4_1_run_s" in report:
        lines += ["", f"paper-4.1, 20 s at 1 kHz (median of runs): "
                  f"{report['paper_4_1_loop_s']:.3f} s in the loop, "
                  f"{report['paper_4_1_run_s']:.3f} s with set-up and metrics, "
                  f"{report['paper_4_1_cpu_s']:.3f} s of CPU time"]
    if "water" in report:
        lines += ["", "Plant step dry and in seawater with a 0.3 m/s current "
                  "(docs/underwater.md):", "", format_water_table(report["water"])]
    if "engine" in report:
        lines += ["", "Closed-loop step, compiled engine against the Python loop "
                  "(docs/performance.md):", "", format_engine_table(report["engine"])]
    if "realtime" in report:
        lines += ["", "Real-time loop at 1 kHz (docs/realtime.md):", "",
                  format_realtime_table(report["realtime"])]
    return "\n".join(lines).lstrip("\n")


def _legs_table(report: dict[str, Any]) -> list[str]:
    lines = ["| leg | p | terms [us] | floor [us] | update NS/INT/ASMC/AFT [us] "
             "| step NS/INT/ASMC/AFT [us] | update/terms (NS) | step/floor (NS) |",
             "|---|---|---|---|---|---|---|---|"]
    for label, row in report["legs"].items():
        upd = "/".join(f"{row['update_us'][n]:.2f}" for n in CONTROLLERS)
        stp = "/".join(f"{row['step_us'][n]:.1f}" for n in CONTROLLERS)
        lines.append(
            f"| {label} | {row['p']} | {row['terms_us']:.2f} | {row['floor_us']:.1f} | {upd} "
            f"| {stp} | {row['update_over_terms']['nonsingular']:.2f} "
            f"| {row['step_over_floor']['nonsingular']:.2f} |")
    lines.append(f"\nstep(p=24)/step(p=2) = {report['step_p24_over_p2']:.2f}")
    return lines
