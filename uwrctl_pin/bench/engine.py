"""The compiled engine against the Python loop: one closed-loop step (``uwrctl bench``).

For the paper leg (p = 2) and the generated chain p = 12, dry and in seawater with a
0.3 m/s constant current, every controller on the generic scenario of the leg
(:func:`~uwrctl_pin.scenario.generic.generic_scenario`: sinusoid, fault, 5 % disturbance):
the median over repetitions of a run's loop time per step (``metrics["time_per_step"]``,
set-up and metrics excluded) with ``engine="python"`` and ``engine="compiled"``, measured
alternately in one process so a loaded machine slows both alike, and their ratio.
"""

from __future__ import annotations

import statistics
from typing import Any

from ..control import CONTROLLERS
from ..effects.water import WaterEffect, hydrodynamics_from_geometry, water_preset
from ..legs.leg import Leg, paper_leg, serial_leg
from ..plants.pinocchio import PinocchioPlant
from ..scenario.spec import generic_scenario
from ..sim.simulator import simulate

__all__ = ["engine_bench_legs", "bench_engine", "format_engine_table"]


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
    return report


def format_engine_table(report: dict[str, Any]) -> str:
    """The engine benchmark as a Markdown table."""
    lines = ["| leg, medium | controller | python step [us] | compiled step [us] "
             "| compiled/python |", "|---|---|---|---|---|"]
    for label, rows in report.items():
        for name, row in rows.items():
            lines.append(f"| {label} | {name} | {row['python_us']:.2f} "
                         f"| {row['compiled_us']:.2f} | {row['ratio']:.3f} |")
    return "\n".join(lines)
