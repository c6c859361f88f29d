"""The cost of water: a water plant step against the dry plant step (``uwrctl bench``).

For the paper leg (its collision cylinders) and generated chains p = 3 and 12 (their
visual cylinders taken as the hull), seawater with a 0.3 m/s current: median over
repetitions of ``PinocchioPlant.step`` (RK4, 1 ms) dry; in water alone (the water's
articulated-body stage, one compiled call per RK4 stage); in water beside a joint-space
effect (zero joint damping: its force computed in Python each stage and handed to that
stage, as crab-walk's seabed contact is); on the CRBA path (water beside an effect adding a
zero inertia: Pinocchio's CRBA and nonLinearEffects, the water kernel and a Cholesky solve
per stage, the reference the water's stage is tested against); and with the damping alone
(the plant's Python effect path: the effects' forces, then Pinocchio's ABA), measured
alternately so a loaded machine slows all alike.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from ..effects.damping import JointDamping
from ..effects.water import WaterEffect, hydrodynamics_from_geometry, water_preset
from ..legs.leg import Leg, paper_leg, serial_leg
from ..plants.effect import EffectHost, Kinematics, PlantEffect
from ..plants.pinocchio import PinocchioPlant

__all__ = ["water_bench_legs", "bench_water_plants", "format_water_table"]


def water_bench_legs() -> dict[str, Leg]:
    """The legs of the water benchmark by label."""
    return {"paper (p=2)": paper_leg(), "chain p=3": serial_leg(3), "chain p=12": serial_leg(12)}


class _ZeroAddedInertia(PlantEffect):
    """A second effect adding (zero) inertia: the plant then takes the CRBA path."""

    name = "zero"
    kinematics = Kinematics.NONE

    def attach(self, leg: EffectHost) -> None:
        nv = leg.model.nv
        self._force, self._inertia = np.zeros(nv), np.zeros((nv, nv))

    def generalized_force(self, t: float, q: np.ndarray, v: np.ndarray, model: Any,
                          data: Any) -> np.ndarray:
        return self._force

    def added_inertia(self, q: np.ndarray, model: Any, data: Any) -> np.ndarray:
        return self._inertia


def _water_plant(leg: Leg, *others: PlantEffect) -> PinocchioPlant:
    hull = leg.collision_model if leg.collision_model is not None and \
        leg.collision_model.ngeoms else leg.visual_model
    records = hydrodynamics_from_geometry(leg.model, hull)
    effect = WaterEffect(water_preset("seawater", (0.3, 0.0, 0.0)), records=records)
    return PinocchioPlant(leg, effects=[effect, *others])


def bench_water_plants(repeat: int = 7, quick: bool = False) -> dict[str, Any]:
    """Dry and water plant step [us] and their ratio, per leg."""
    number = 300 if quick else 2000
    out: dict[str, Any] = {}
    for label, leg in water_bench_legs().items():
        rng = np.random.default_rng(0)
        q0 = 0.3 * rng.standard_normal(leg.p)
        v0 = 0.5 * rng.standard_normal(leg.p)
        tau = leg.gravity_torque(q0)
        plants = {"dry": PinocchioPlant(leg), "water": _water_plant(leg),
                  "with_damping": _water_plant(leg, JointDamping(np.zeros(leg.p))),
                  "crba": _water_plant(leg, _ZeroAddedInertia()),
                  "damping": PinocchioPlant(leg, effects=[JointDamping(np.zeros(leg.p))])}
        samples: dict[str, list[float]] = {name: [] for name in plants}
        for plant in plants.values():
            plant.reset(0.0, q0, v0)
            plant.step(0.0, tau, 1e-3)  # compile / warm up
        for _ in range(repeat):
            for name, plant in plants.items():
                plant.reset(0.0, q0, v0)
                start = time.perf_counter()
                for _ in range(number):
                    plant.step(0.0, tau, 1e-3)
                samples[name].append((time.perf_counter() - start) / number * 1e6)
        dry, wet = statistics.median(samples["dry"]), statistics.median(samples["water"])
        damping = statistics.median(samples["damping"])
        with_damping = statistics.median(samples["with_damping"])
        crba = statistics.median(samples["crba"])
        out[label] = {"p": leg.p, "dry_step_us": dry, "water_step_us": wet,
                      "ratio": wet / dry, "with_damping_step_us": with_damping,
                      "with_damping_ratio": with_damping / dry, "crba_step_us": crba,
                      "crba_ratio": crba / dry, "damping_step_us": damping,
                      "damping_ratio": damping / dry}
    return out


def format_water_table(report: dict[str, Any]) -> str:
    """The water benchmark as a Markdown table."""
    lines = ["| leg | p | dry plant step [us] | water plant step [us] | water/dry "
             "| water + damping [us] | ratio | CRBA path [us] | ratio | damping alone [us] "
             "| ratio |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, row in report.items():
        lines.append(f"| {label} | {row['p']} | {row['dry_step_us']:.1f} "
                     f"| {row['water_step_us']:.1f} | {row['ratio']:.2f} "
                     f"| {row['with_damping_step_us']:.1f} | {row['with_damping_ratio']:.2f} "
                     f"| {row['crba_step_us']:.1f} | {row['crba_ratio']:.2f} "
                     f"| {row['damping_step_us']:.1f} | {row['damping_ratio']:.2f} |")
    return "\n".join(lines)
