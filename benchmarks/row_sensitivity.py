"""How far a sweep's rows move under round-off alone (docs/performance.md, the compiled engine).

Run: python benchmarks/row_sensitivity.py [--runs N]

Runs 0 .. N-1 of ``docs/sweeps/robustness-paper.toml`` three ways:

* ``python``: today's Python loop, Pinocchio's ``aba`` in the world convention (as shipped);
* ``python-local``: the same loop with Pinocchio's ``aba`` in its local convention, the
  same equations in another order of floating-point operations (results equal to
  round-off, ~1e-16 per call);
* ``compiled``: the compiled engine.

For each pair it prints how many rows agree in every value within 1e-12 (relative), and
the largest difference and its column, by controller. The rows of the Python loop under
two conventions of Pinocchio itself bound what any engine that does not repeat Pinocchio's
operations bit for bit can reach.
"""

from __future__ import annotations

import argparse
import functools
import math
from collections import defaultdict

import pinocchio as pin

import uwrctl_pin.scenario.spec as scenario_module
from uwrctl_pin.sim.simulator import simulate
from uwrctl_pin.sweep import runner
from uwrctl_pin.sweep.spec import load_sweep_spec

SPEC = "docs/sweeps/robustness-paper.toml"
TIMES = ("wall_time", "sim_time", "time_per_step")


def _rows(spec, runs: int, engine: str, convention=None) -> list[dict]:
    scenario_module.simulate = functools.partial(simulate, engine=engine)
    aba = pin.aba
    if convention is not None:
        pin.aba = lambda model, data, q, v, tau, _=None: aba(model, data, q, v, tau, convention)
    try:
        return [runner.run_one(spec, i) for i in range(runs)]
    finally:
        pin.aba = aba
        scenario_module.simulate = simulate


def _gap(a: dict, b: dict) -> tuple[str, float]:
    gaps = {k: abs(v - b[k]) / max(abs(v), 1e-300) for k, v in a.items()
            if isinstance(v, float) and k not in TIMES and not math.isnan(v)}
    worst = max(gaps, key=gaps.__getitem__)
    return worst, gaps[worst]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    args = parser.parse_args()
    spec = load_sweep_spec(SPEC)
    rows = {"python": _rows(spec, args.runs, "python"),
            "python-local": _rows(spec, args.runs, "python", pin.Convention.LOCAL),
            "compiled": _rows(spec, args.runs, "compiled")}
    print(f"{args.runs} rows of {SPEC}")
    print("| pair | controller | rows within 1e-12 | same status | largest difference |")
    print("|---|---|---|---|---|")
    for other in ("python-local", "compiled"):
        by: dict[str, list[tuple[str, float, bool]]] = defaultdict(list)
        for a, b in zip(rows["python"], rows[other], strict=True):
            key, gap = _gap(a, b)
            by[a["controller"]].append((key, gap, a["status"] == b["status"]))
        for controller, gaps in by.items():
            close = sum(gap <= 1e-12 for _, gap, _ in gaps)
            same = sum(s for _, _, s in gaps)
            key, gap, _ = max(gaps, key=lambda g: g[1])
            print(f"| python vs {other} | {controller} | {close} / {len(gaps)} | "
                  f"{same} / {len(gaps)} | {gap:.1e} ({key}) |")


if __name__ == "__main__":
    main()
