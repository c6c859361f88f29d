"""The study of docs/underwater.md: the controllers in air and in water with a current.

``python tools/underwater.py [--duration S]`` prints the tables of
docs/underwater.md (Sect. 4.3's scenario, 10 s by default to fit a shared machine):

1. every controller (four + computed-torque PD) in air (``paper-4.3``) and in seawater with
   a 0.3 m/s current (``paper-4.3-water``): E1, max |e| after 3 s, chattering, max |tau|,
   the bound margin;
2. the PPTSMC's approximator on (the paper's rules (45)), off (adaptation disabled,
   gamma1 = 1e-12: W stays 0), type-1 (lower = upper membership) and with the
   working-range rule base of :mod:`uwrctl_pin.control.rule_bases`, with the paper's
   learning law and with a faster one;
   and (``learning``) the nonsingular PPTSMC with learning laws up to 1000 times faster;
3. whether a rule base can represent the hydrodynamic acceleration at all: the
   least-squares fit of W^T phi(q, qd) to ``d = M^-1 (f_water - M_A qdd)`` along the
   water run (relative RMS residual; 1 means no better than zero).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from uwrctl_pin.control import Controller
from uwrctl_pin.control.fuzzy import IT2FNN
from uwrctl_pin.control.rule_bases import working_range_rules
from uwrctl_pin.scenario.spec import load_scenario, run_scenario
from uwrctl_pin.scenario.world import build_plant, world_reference
from uwrctl_pin.sim.metrics import SteadyStateWindow
from uwrctl_pin.sim.references import SinusoidReference
from uwrctl_pin.sim.result import SimulationResult
from uwrctl_pin.sim.simulator import simulate

__all__ = ["CONTROLLER_ORDER", "run_row", "run_with_controller", "controllers_table",
           "variants_table", "learning_table", "hydrodynamic_acceleration", "representation_table",
           "paper_rules_type1", "study_rule_base", "main"]

CONTROLLER_ORDER = ("nonsingular", "integral", "asmc", "aftsmc", "ctpd")


def study_rule_base(p: int = 2) -> IT2FNN:
    """The working-range rule base for Sect. 4.3's leg (3 levels: 81 rules for p = 2).

    Ranges: the reference's q_d range widened by 0.2 rad, speeds up to 1.2 rad/s.
    """
    scenario = load_scenario("paper-4.3")
    ref = cast(SinusoidReference, scenario.reference)  # paper-4.3 tracks sinusoids
    lower = np.asarray(ref.offset) - np.abs(ref.amplitude) - 0.2
    upper = np.asarray(ref.offset) + np.abs(ref.amplitude) + 0.2
    speed = np.abs(ref.amplitude) * np.abs(ref.frequency) + 0.5
    return working_range_rules(lower[:p], upper[:p], speed[:p])


def paper_rules_type1(p: int = 2) -> IT2FNN:
    """The paper's four rules (45) as a type-1 network: lower = upper membership (sigma 2)."""
    return IT2FNN(IT2FNN.paper(p).centres, 2.0, 2.0)


def run_row(result: SimulationResult, after: float = 3.0) -> dict[str, Any]:
    """E1, max |e| after ``after`` s, chattering, max |tau|, bound margin of one run."""
    m = result.metrics
    late = result.t >= after
    return {"E1": m["E1"], "max_e_late": float(np.max(np.abs(result.e[late]))),
            "chattering": m["chattering"], "max_tau": m["max_abs_tau"],
            "margin": m["min_margin"], "completed": m["completed"]}


def _fmt(row: dict[str, Any]) -> str:
    lost = "" if row["completed"] else " (lost)"
    return (f"{row['E1']:.4g} | {row['max_e_late']:.3g} | {row['chattering']:.4g} "
            f"| {row['max_tau']:.4g} | {row['margin']:.3f}{lost}")


def controllers_table(duration: float) -> tuple[str, dict[str, Any]]:
    """Table 1: each controller in air and in water with current."""
    rows: dict[str, Any] = {}
    lines = ["| controller | world | E1 | max abs(e), t >= 3 s [rad] | chattering [N m/s] "
             "| max abs(tau) [N m] | bound margin |", "|---|---|---|---|---|---|---|"]
    for name in CONTROLLER_ORDER:
        for world, scenario in (("air", "paper-4.3"), ("water", "paper-4.3-water")):
            row = run_row(run_scenario(scenario, controller=name, duration=duration))
            rows[f"{name}/{world}"] = row
            lines.append(f"| {name} | {world} | {_fmt(row)} |")
    return "\n".join(lines), rows


def _variants(p: int) -> dict[str, dict[str, Any]]:
    fast = {"gamma1": 50.0, "delta1": 0.01}
    return {
        "paper rules (45), on": {},
        "approximator off": {"gamma1": 1e-12},
        "type-1 (lower = upper)": {"fuzzy": paper_rules_type1(p)},
        "working-range rules": {"fuzzy": study_rule_base(p)},
        "paper rules, fast law": dict(fast),
        "working-range rules, fast law": {"fuzzy": study_rule_base(p), **fast},
    }


def variants_table(duration: float,
                   controllers: Sequence[str] = ("nonsingular", "integral")
                   ) -> tuple[str, dict[str, Any]]:
    """Table 2: the PPTSMC's approximator variants, in air and in water."""
    rows: dict[str, Any] = {}
    lines = ["| controller | IT2FNN | world | E1 | max abs(e), t >= 3 s [rad] "
             "| chattering [N m/s] | max abs(tau) [N m] | bound margin | max abs(W^T phi) "
             "[rad/s^2] |", "|---|---|---|---|---|---|---|---|---|"]
    for name in controllers:
        for label, options in _variants(2).items():
            for world, scenario in (("air", "paper-4.3"), ("water", "paper-4.3-water")):
                result, ctrl = run_with_controller(scenario, name, duration, **options)
                row = run_row(result)
                approx = _approximator_output(result, ctrl.state["W_hat"], options)
                row["max_approx"] = approx
                rows[f"{name}/{label}/{world}"] = row
                lines.append(f"| {name} | {label} | {world} | {_fmt(row)} | {approx:.3g} |")
    return "\n".join(lines), rows


def run_with_controller(name: str, controller: str, duration: float,
                        **options: Any) -> tuple[SimulationResult, Controller]:
    """(result, controller) of a shipped scenario: run_scenario, keeping the controller."""
    scenario = load_scenario(name)
    settings = scenario.settings
    import dataclasses

    settings = dataclasses.replace(settings, duration=duration)
    ctrl = scenario.make_controller(controller, **options)
    leg = scenario.build_leg()
    plant = build_plant(scenario.world, leg, settings)
    reference = world_reference(scenario.world, leg, scenario.reference)
    result = simulate(ctrl, reference, scenario.q0, scenario.v0, settings=settings,
                      faults=scenario.faults, disturbance=scenario.disturbance,
                      window=SteadyStateWindow(start=min(scenario.window.start,
                                                         0.5 * duration)), plant=plant)
    return result, ctrl


def _approximator_output(result: SimulationResult, W: np.ndarray,
                         options: dict[str, Any]) -> float:
    """Largest |W^T phi| over the run's last second with the final W [rad/s^2]."""
    fuzzy = options.get("fuzzy") or IT2FNN.paper(result.p)
    last = result.t >= result.t[-1] - 1.0
    phi = np.array([fuzzy.phi(np.concatenate([q, v]))
                    for q, v in zip(result.q[last][::20], result.v[last][::20], strict=True)])
    return float(np.max(np.abs(phi @ np.asarray(W))))


def learning_table(duration: float) -> tuple[str, dict[str, Any]]:
    """Table 2b: the nonsingular PPTSMC in water with faster learning laws."""
    cases: dict[str, dict[str, Any]] = {
        "paper rules (45), on": {},
        "approximator off": {"gamma1": 1e-12},
        "paper rules, fast law": {"gamma1": 50.0, "delta1": 0.01},
        "paper rules, gamma1 500, delta1 0.001": {"gamma1": 500.0, "delta1": 0.001},
        "working-range rules, gamma1 2000, delta1 0.001": {
            "fuzzy": study_rule_base(2), "gamma1": 2000.0, "delta1": 0.001},
    }
    rows: dict[str, Any] = {}
    lines = ["| IT2FNN (nonsingular, water) | E1 | max abs(e), t >= 3 s | chattering "
             "| max abs(tau) | margin | final Lambda_hat [rad/s^2] | max abs(W^T phi) |",
             "|---|---|---|---|---|---|---|---|"]
    for label, options in cases.items():
        result, ctrl = run_with_controller("paper-4.3-water", "nonsingular", duration,
                                           **options)
        row = run_row(result)
        row["Lambda_hat"] = ctrl.state["Lambda_hat"]
        row["max_approx"] = _approximator_output(result, ctrl.state["W_hat"], options)
        rows[label] = row
        lines.append(f"| {label} | {_fmt(row)} | {row['Lambda_hat']:.3g} "
                     f"| {row['max_approx']:.3g} |")
    return "\n".join(lines), rows


def hydrodynamic_acceleration(result: SimulationResult) -> np.ndarray:
    """``d = M^-1 (f_water - M_A qdd)`` per sample [rad/s^2] of a water run, shape (N, p)."""
    from uwrctl_pin.effects.water import WaterEffect, water_preset

    leg = result.leg
    effect = WaterEffect(water_preset("seawater"))
    effect.attach(leg)
    f_water = (result.extras["water_buoyancy"] + result.extras["water_drag"]
               + result.extras["water_added"])
    qdd = np.gradient(result.v, result.dt, axis=0)
    import pinocchio as pin

    model, data = leg.model, leg.data
    d = np.zeros_like(result.v)
    for k in range(result.t.size):
        config = leg.configuration(result.q[k])
        pin.computeJointJacobians(model, data, config)
        M_A = effect.added_inertia(config, model, data)
        d[k] = np.linalg.solve(leg.mass_matrix(result.q[k]), f_water[k] - M_A @ qdd[k])
    return d


def representation_table(duration: float) -> tuple[str, dict[str, float]]:
    """Table 3: how well each rule base can represent d (least squares, t >= 3 s)."""
    result = run_scenario("paper-4.3-water", controller="nonsingular", duration=duration)
    d = hydrodynamic_acceleration(result)
    keep = result.t >= 3.0
    X = np.hstack([result.q, result.v])[keep][::5]
    D = d[keep][::5]
    rows: dict[str, float] = {}
    lines = ["| rule base | rules | relative RMS residual of the best W | d RMS [rad/s^2] |",
             "|---|---|---|---|"]
    bases = {"constant (one weight per joint)": None, "paper (45)": IT2FNN.paper(2),
             "paper (45), type-1": paper_rules_type1(2), "working range": study_rule_base(2)}
    scale = float(np.sqrt(np.mean(D ** 2)))
    for label, fuzzy in bases.items():
        Phi = np.ones((X.shape[0], 1)) if fuzzy is None else np.array([fuzzy.phi(x) for x in X])
        W, *_ = np.linalg.lstsq(Phi, D, rcond=None)
        residual = float(np.linalg.norm(Phi @ W - D) / np.linalg.norm(D))
        rows[label] = residual
        n = 1 if fuzzy is None else fuzzy.n_rules
        lines.append(f"| {label} | {n} | {residual:.3g} | {scale:.3g} |")
    return "\n".join(lines), rows


def main(argv: list[str] | None = None) -> int:
    """Print the three tables (Markdown)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--only", choices=["controllers", "variants", "learning",
                                           "representation"])
    args = parser.parse_args(argv)
    for name, fn in (("representation", representation_table),
                     ("controllers", controllers_table), ("variants", variants_table),
                     ("learning", learning_table)):
        if args.only in (None, name):
            text, _ = fn(args.duration)
            print(f"## {name} ({args.duration:g} s runs)\n\n{text}\n", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
