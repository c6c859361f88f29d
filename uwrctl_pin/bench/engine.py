"""The compiled engine against the Python loop: one closed-loop step (``uwrctl bench``).

For the paper leg (p = 2) and the generated chain p = 12, dry and in seawater with a
0.3 m/s constant current, every controller on the generic scenario of the leg
(:func:`~uwrctl_pin.scenario.generic.generic_scenario`: sinusoid, fault, 5 % disturbance):
the median over repetitions of a run's loop time per step (``metrics["time_per_step"]``,
set-up and metrics excluded) with ``engine="python"`` and ``engine="compiled"``, measured
alternately in one process so a loaded machine slows both alike, and their ratio.

With them, per leg: the cost of one tick's four articulated-body stages of the compiled
plant, dry and in the water (:func:`stage_costs`, the kernel both engines call in water),
and from it the bound the water puts on the ratio: with W the water stages, K the rest of
the compiled step and O the rest of the Python step, compiled/python = (K + W) / (O + W),
so a ratio r needs W <= (r O - K) / (1 - r) (``water_stages_for_035_us``, r = 0.35).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

from .._kernels import jit
from ..control import CONTROLLERS
from ..effects.water import WaterEffect, hydrodynamics_from_geometry, water_preset
from ..effects.water.kernel import water_aba_rk4_stage
from ..legs.leg import Leg, paper_leg, serial_leg
from ..plants.kernels import RK_EXTRA, RK_Q, RK_QS, RK_TORQUE
from ..plants.pinocchio import PinocchioPlant
from ..scenario.spec import generic_scenario
from ..sim.engine import compiled_run
from ..sim.simulator import simulate

__all__ = ["engine_bench_legs", "bench_engine", "stage_costs", "format_engine_table"]


def engine_bench_legs() -> dict[str, Leg]:
    """The legs of the engine benchmark by label."""
    return {"paper (p=2)": paper_leg(), "chain p=12": serial_leg(12)}


def _plant(leg: Leg, medium: str) -> PinocchioPlant:
    if medium == "air":
        return PinocchioPlant(leg)
    hull = leg.collision_model if leg.collision_model is not None and \
        leg.collision_model.ngeoms else leg.visual_model
    records = hydrodynamics_from_geometry(leg.model, hull)
    return PinocchioPlant(leg, effects=[WaterEffect(water_preset("seawater", (0.3, 0.0, 0.0)),
                                                    records=records)])


def _step_us(leg: Leg, medium: str, name: str, engine: str, duration: float) -> float:
    scenario = generic_scenario(leg, duration=duration, fault_time=0.5 * duration)
    result = simulate(scenario.make_controller(name), scenario.reference, scenario.q0,
                      scenario.v0, settings=scenario.settings, faults=scenario.faults,
                      disturbance=scenario.disturbance, plant=_plant(leg, medium),
                      engine=engine)
    if result.info["engine"] != engine:
        raise AssertionError(f"asked for engine {engine}, ran {result.info['engine']}")
    return 1e6 * float(result.metrics["time_per_step"])


@jit
def _ticks_of_stages(ticks, h, rk, tables, consts, env, work, parts):
    """``ticks`` RK4 steps of the articulated-body stage alone (what a tick's plant costs)."""
    for _ in range(ticks):
        for i in range(4):
            water_aba_rk4_stage(i, h, rk, rk[RK_Q] if i == 0 else rk[RK_QS], tables, consts,
                                env, work, parts)


def stage_costs(leg: Leg, repeat: int = 5, ticks: int = 2000) -> dict[str, float]:
    """One tick's four compiled articulated-body stages [us], dry and in the water.

    The engine's own plant arrays for the benchmark's plants, under zero torque from the
    scenario's start (the state is restored before each repetition); the best of
    ``repeat`` timings of ``ticks`` steps.
    """
    out = {}
    for medium in ("air", "water"):
        scenario = generic_scenario(leg, duration=0.01)
        plant = _plant(leg, medium)
        plant.reset(0.0, scenario.q0, scenario.v0)
        run = compiled_run(scenario.make_controller("ctpd"), scenario.reference,
                           scenario.disturbance, plant)
        if isinstance(run, Exception):
            raise run
        start = run.rk.copy()
        start[RK_TORQUE] = start[RK_EXTRA] = 0.0
        best = float("inf")
        for _ in range(repeat + 1):  # the first loads the kernel
            rk = start.copy()
            began = time.perf_counter()
            _ticks_of_stages(ticks, 1e-3, rk, *run.plant_arrays)
            best = min(best, (time.perf_counter() - began) / ticks)
        out[f"{'dry' if medium == 'air' else 'water'}_stages_us"] = 1e6 * best
    return out


def bench_engine(repeat: int = 7, quick: bool = False) -> dict[str, Any]:
    """Steps [us] of both engines and compiled/python, by leg, medium and controller."""
    duration = 0.2 if quick else 1.0
    report: dict[str, Any] = {}
    for label, leg in engine_bench_legs().items():
        for medium in ("air", "water"):
            rows = {}
            for name in CONTROLLERS:
                for engine in ("python", "compiled"):  # load the kernels outside the timing
                    _step_us(leg, medium, name, engine, 0.02)
                times: dict[str, list[float]] = {"python": [], "compiled": []}
                for _ in range(max(3, repeat)):
                    for engine in ("python", "compiled"):
                        times[engine].append(_step_us(leg, medium, name, engine, duration))
                python = statistics.median(times["python"])
                compiled = statistics.median(times["compiled"])
                rows[name] = {"python_us": python, "compiled_us": compiled,
                              "ratio": compiled / python}
            report[f"{label}, {medium}"] = rows
        stages = stage_costs(leg, repeat=3 if quick else 5, ticks=200 if quick else 2000)
        water = report[f"{label}, water"]["nonsingular"]
        w = stages["water_stages_us"]
        rest_compiled, rest_python = water["compiled_us"] - w, water["python_us"] - w
        stages["water_stages_for_035_us"] = (0.35 * rest_python - rest_compiled) / 0.65
        report.setdefault("stages", {})[label] = stages
    return report


def format_engine_table(report: dict[str, Any]) -> str:
    """The engine benchmark as a Markdown table."""
    lines = ["| leg, medium | controller | python step [us] | compiled step [us] "
             "| compiled/python |", "|---|---|---|---|---|"]
    for label, rows in report.items():
        if label == "stages":
            continue
        for name, row in rows.items():
            lines.append(f"| {label} | {name} | {row['python_us']:.2f} "
                         f"| {row['compiled_us']:.2f} | {row['ratio']:.3f} |")
    if "stages" in report:
        lines += ["", "| leg | four dry stages [us] | four water stages [us] "
                      "| water stages a 0.35x ratio allows [us] |", "|---|---|---|---|"]
        for label, row in report["stages"].items():
            lines.append(f"| {label} | {row['dry_stages_us']:.2f} "
                         f"| {row['water_stages_us']:.2f} "
                         f"| {row['water_stages_for_035_us']:.2f} |")
    return "\n".join(lines)
