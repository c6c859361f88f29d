"""Measure the torque-quality choices of docs/reproduction.md on the paper's scenarios.

Usage: python benchmarks/torque_quality.py [zeta|switching|saturation|all]

* ``zeta``: the integral PPTSMC's d(zeta)/dt treatments on paper-4.3 and paper-4.2 (E1, E2,
  T0, chattering, largest torque, the first torque as dt shrinks);
* ``switching``: sign / tanh / sat (width 0.05) for the four controllers on paper-4.3;
* ``saturation``: paper-4.3 with saturate = true at effort limits 60 and 40 N m, adaptation
  free ("none") or frozen while saturated ("freeze"): the adaptive estimate's peak, its value
  at the fault (10 s) and at the end, against the unsaturated run.

Each 20 s run takes about a second; ``all`` about two minutes on a quiet machine.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

import uwrctl_pin as u
from uwrctl_pin.control import CONTROLLERS
from uwrctl_pin.scenario.spec import load_scenario

NAMES = ("asmc", "aftsmc", "nonsingular", "integral")


def controller(scenario, name, leg=None, **options):
    """The scenario's controller ``name`` with its gains and the given options."""
    options.setdefault("switching", scenario.switching)
    options.setdefault("boundary_width", scenario.boundary_width)
    return CONTROLLERS[name](leg or scenario.build_leg(), performance=scenario.performance,
                             **scenario.gains.get(name, {}), **options)


def run(scenario, ctrl, plant=None, **settings):
    """Simulate ``ctrl`` on the scenario (settings overridden by keyword)."""
    return u.simulate(ctrl, scenario.reference, scenario.q0, scenario.v0,
                      settings=dataclasses.replace(scenario.settings, **settings),
                      faults=scenario.faults, disturbance=scenario.disturbance,
                      window=scenario.window, plant=plant)


def line(label, result) -> None:
    """One row of E1, E2, T0, chattering (average, worst 1 s), torque rate, largest torque."""
    m = result.metrics
    print(f"| {label} | {m['E1']:.5g} | {m['E2']:.4g} | {m['T0']:.4g} | {m['chattering']:.5g} "
          f"| {m['chattering_worst_1s']:.5g} | {m['max_torque_rate']:.4g} "
          f"| {m['max_abs_tau']:.4g} |", flush=True)


def header() -> None:
    """Columns of :func:`line`."""
    print("| case | E1 | E2 | T0 [s] | chattering [N m/s] | worst 1 s window [N m/s] "
          "| max rate [N m/s] | max tau [N m] |")
    print("|---|---|---|---|---|---|---|---|")


def zeta() -> None:
    """d(zeta)/dt treatments of the integral PPTSMC."""
    cases = [("lipschitz, eps 5e-5 (default)", {}),
             ("lipschitz, eps 3e-5", {"zeta_epsilon": 3e-5}),
             ("lipschitz, eps 1e-4", {"zeta_epsilon": 1e-4}),
             ("smoothed, eps 1e-4 (former default)", {"zeta_rate": "smoothed"}),
             ("smoothed, eps 3e-4", {"zeta_rate": "smoothed", "zeta_epsilon": 3e-4}),
             ("smoothed, eps 1e-3", {"zeta_rate": "smoothed", "zeta_epsilon": 1e-3}),
             ("smoothed, eps 1e-2", {"zeta_rate": "smoothed", "zeta_epsilon": 1e-2}),
             ("secant", {"zeta_rate": "secant"})]
    for name in ("paper-4.3", "paper-4.2"):
        scenario = load_scenario(name)
        print(f"\n{name}, integral PPTSMC\n")
        header()
        for label, options in cases:
            line(label, run(scenario, controller(scenario, "integral", **options)))
        line("secant, dt = 0.5 ms", run(scenario, controller(scenario, "integral",
                                                               zeta_rate="secant"), dt=5e-4))
        line("default, dt = 0.5 ms", run(scenario, controller(scenario, "integral"), dt=5e-4))
    scenario = load_scenario("paper-4.3")
    q_d, v_d, a_d = scenario.reference.evaluate(0.0)
    print("\npaper-4.3, first torque tau(0) [N m] as dt shrinks\n")
    print("| dt [s] | lipschitz 5e-5 (default) | smoothed 1e-4 | smoothed 1e-3 | secant |")
    print("|---|---|---|---|---|")
    for dt in (1e-3, 1e-4, 1e-5, 1e-6):
        cells = []
        for options in ({}, {"zeta_rate": "smoothed"},
                        {"zeta_rate": "smoothed", "zeta_epsilon": 1e-3},
                        {"zeta_rate": "secant"}):
            ctrl = controller(scenario, "integral", **options)
            ctrl.reset(0.0, scenario.q0, scenario.v0, q_d, v_d)
            tau = ctrl.update(0.0, scenario.q0, scenario.v0, q_d, v_d, a_d, dt)
            cells.append(f"[{tau[0]:.0f}, {tau[1]:.0f}]")
        print(f"| {dt:g} | " + " | ".join(cells) + " |")


def switching() -> None:
    """The switching function of every controller."""
    scenario = load_scenario("paper-4.3")
    print("\npaper-4.3, switching function (width 0.05)\n")
    header()
    for name in NAMES:
        for mode in ("sign", "tanh", "sat"):
            line(f"{name} {mode}", run(scenario, controller(scenario, name, switching=mode,
                                                              boundary_width=0.05)))


def saturation() -> None:
    """Wind-up of the adaptive estimates under saturation, with and without freezing."""
    scenario = load_scenario("paper-4.3")
    print("\npaper-4.3 with saturate = true: the adaptive estimate (Lambda_hat or D_hat)\n")
    print("| controller | effort [N m] | anti_windup | clipped ticks | E1 | chattering "
          "| estimate peak | at 10 s | at 20 s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in NAMES:
        for effort, saturate, anti in ((None, False, "none"), (60.0, True, "none"),
                                       (60.0, True, "freeze"), (40.0, True, "none"),
                                       (40.0, True, "freeze")):
            leg = scenario.build_leg().copy()
            if effort is not None:
                leg.effort_limit[:] = effort
            ctrl = controller(scenario, name, leg, anti_windup=anti)
            trace = []
            update = ctrl.update

            def recording(*args, update=update, ctrl=ctrl, trace=trace, **kwargs):
                tau = update(*args, **kwargs)
                state = ctrl.state
                trace.append(state.get("Lambda_hat", state.get("D_hat")))
                return tau

            ctrl.update = recording
            result = run(scenario, ctrl, plant=leg, saturate=saturate)
            trace = np.asarray(trace)
            m = result.metrics
            print(f"| {name} | {effort or 'none'} | {anti if saturate else '-'} "
                  f"| {m['saturated_ticks']} | {m['E1']:.5g} | {m['chattering']:.5g} "
                  f"| {trace.max():.4g} | {trace[9999]:.4g} | {trace[-1]:.4g} |", flush=True)


if __name__ == "__main__":
    part = sys.argv[1] if len(sys.argv) > 1 else "all"
    for name, function in (("zeta", zeta), ("switching", switching),
                           ("saturation", saturation)):
        if part in (name, "all"):
            function()
