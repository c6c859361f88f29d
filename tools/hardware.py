"""The legs on hardware (issue 35): docs/hardware/legs.{json,md} and docs/hardware-legs.md's table.

Usage::

    PYTHONPATH=. python tools/hardware.py --out docs/hardware

runs, on paper-4.3 and paper-4.3-water with both PPTSMC laws (the compiled engine, about a
minute on a shared 2-core machine):

1. the targets: the ideal-sensor run (the bundled scenario) beside the realistic one
   (``<scenario>-hardware``: a 16-bit encoder, 0.01 rad/s velocity noise, one tick of
   delay, 50 Hz drives saturating at the URDF's effort, the Kalman estimate, the PPTSMC
   layers), on five noise seeds;
2. what each remedy buys, one at a time, on the same hardware;
3. the Kalman filter's jerk density and the layers' widths, swept;

and writes every number to ``<out>/legs.json``, the tables to ``<out>/legs.md`` and the
targets' table into docs/hardware-legs.md between its markers. ``--quick`` runs 6 s and
one seed (a check of the tool, not the published numbers). ``--only robot`` runs the
walking robot's study instead (tools/hardware_robot.py: docs/hardware/robot.{json,md}).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from uwrctl_pin.control.estimators import KalmanVelocity, lipschitz_bound
from uwrctl_pin.scenario.sections.hardware import EstimatorSpec, SensorsSpec
from uwrctl_pin.scenario.spec import Scenario, load_scenario, run_scenario
from uwrctl_pin.scenario.world import bind_world

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("paper-4.3", "paper-4.3-water")
LAWS = ("nonsingular", "integral")
HARDWARE = ("sensors", "estimator", "actuators")
SEEDS = (0, 1, 2, 3, 4)
#: The targets of issue 35, item 5.
TARGET_WORST, TARGET_E1 = 500.0, 0.20
MARKER = ("<!-- tools/hardware.py: targets -->", "<!-- /tools/hardware.py: targets -->")


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _f(x: Any, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{digits}g}"


# ----------------------------------------------------------------------------- variants
def with_world(sc: Scenario, **sections: Any) -> Scenario:
    """``sc`` with hardware sections replaced (a value None removes the section)."""
    world = dict(sc.world)
    for name, spec in sections.items():
        if spec is None:
            world.pop(name, None)
        else:
            world[name] = spec
    return dataclasses.replace(sc, world=bind_world(world))


def estimator(kind: str, **options: Any) -> EstimatorSpec:
    """An ``[estimator]`` section in code."""
    return EstimatorSpec(kind=kind, options=tuple(options.items()), source="tools/hardware.py")


def paper_law(sc: Scenario) -> Scenario:
    """No layers: the paper's sig^mu and the library's default zeta layer."""
    return dataclasses.replace(sc, power_layer=0.0, zeta_epsilon=None)


def seeded(sc: Scenario, seed: int) -> Scenario:
    """The hardware scenario with another noise seed."""
    model = dataclasses.replace(sc.world["sensors"].model, seed=seed)  # type: ignore[attr-defined]
    return with_world(sc, sensors=SensorsSpec(model=model, source="tools/hardware.py"))


def reference_jerk(sc: Scenario) -> np.ndarray:
    """max |q_d'''| per joint of the scenario's sinusoid: A w^3."""
    ref = sc.reference
    return np.abs(np.asarray(ref.amplitude)) * np.abs(np.asarray(ref.frequency)) ** 3  # type: ignore[attr-defined]


def remedies(name: str, hw: Scenario) -> list[tuple[str, Scenario]]:
    """What each remedy buys: (label, scenario) on the same sensors and drives."""
    raw = with_world(paper_law(hw), estimator=None)
    leg = hw.build_leg()
    drives = hw.world["actuators"].model  # type: ignore[attr-defined]
    derived = lipschitz_bound(leg, drives.torque_rate(leg.effort_limit))
    tuned = 10.0 * reference_jerk(hw)
    rows = [
        ("the measurement itself, the paper's law", raw),
        ("+ tanh switching, width 3 sigma_s = 0.03", dataclasses.replace(
            raw, switching="tanh", boundary_width=0.03)),
        ("+ the layers (power 0.1, zeta 0.01), no estimator", dataclasses.replace(
            raw, power_layer=hw.power_layer, zeta_epsilon=hw.zeta_epsilon)),
        ("Kalman, constant acceleration (model none), the paper's law",
         with_world(paper_law(hw), estimator=estimator("kalman", jerk=0.5, model="none"))),
        ("Kalman, constant acceleration + the layers",
         with_world(hw, estimator=estimator("kalman", jerk=0.5, model="none"))),
        ("Kalman with the torque model, the paper's law", paper_law(hw)),
        ("Kalman with the torque model + the layers (the -hardware scenario)", hw),
        (f"Levant, L from the leg and drives ({_f(derived[0])}, {_f(derived[1])}) + layers",
         with_world(hw, estimator=estimator("levant", lipschitz=tuple(derived)))),
        (f"Levant, L = 10 max |q_d'''| ({_f(tuned[0])}, {_f(tuned[1])}) + layers",
         with_world(hw, estimator=estimator("levant", lipschitz=tuple(tuned)))),
        ("velocity from finite differences, Kalman (torque) + layers", with_world(
            hw, sensors=SensorsSpec(model=dataclasses.replace(
                hw.world["sensors"].model, velocity_noise=0.0,  # type: ignore[attr-defined]
                velocity="difference"), source="tools/hardware.py"))),
        ("the layers alone, on ideal sensors and drives (their own cost)",
         with_world(hw, sensors=None, estimator=None, actuators=None)),
    ]
    return rows


# ----------------------------------------------------------------------------- runs
def measure(sc: Scenario, law: str, duration: float | None) -> dict[str, Any]:
    """One run's numbers."""
    result = run_scenario(sc, law, duration=duration)
    m = result.metrics
    return {"E1": m["E1"], "E2": m["E2"], "T0": m["T0"], "worst_1s": m["chattering_worst_1s"],
            "max_rate": m["max_torque_rate"], "min_margin": m["min_margin"],
            "kept": bool(m["completed"] and not m["bound_violated"]),
            "limit_ratio": m["tau_limit_ratio"],
            "delivered_worst_1s": m.get("delivered_chattering_worst_1s"),
            "delivered_max_rate": m.get("delivered_max_torque_rate"),
            "saturated_ticks": m["saturated_ticks"], "engine": result.info["engine"]}


def targets(duration: float | None, seeds: tuple[int, ...]) -> list[dict[str, Any]]:
    """Ideal beside realistic, each law and scenario, over the seeds."""
    rows = []
    for name in SCENARIOS:
        ideal, hw = load_scenario(name), load_scenario(f"{name}-hardware")
        for law in LAWS:
            base = measure(ideal, law, duration)
            runs = [measure(seeded(hw, s), law, duration) for s in seeds]
            real = runs[0]
            ratio = real["E1"] / base["E1"] - 1.0
            worst = [r["worst_1s"] for r in runs]
            met = (all(r["kept"] for r in runs) and max(worst) <= TARGET_WORST
                   and all(abs(r["E1"] / base["E1"] - 1.0) <= TARGET_E1 for r in runs))
            rows.append({"scenario": name, "law": law, "ideal": base, "realistic": real,
                         "seeds": list(seeds), "worst_by_seed": worst,
                         "kept_by_seed": [r["kept"] for r in runs],
                         "E1_change_by_seed": [r["E1"] / base["E1"] - 1.0 for r in runs],
                         "E1_change": ratio, "met": met})
            _log(f"targets {name} {law}: worst {real['worst_1s']:.4g} (seeds {min(worst):.4g}"
                 f"-{max(worst):.4g}), E1 {base['E1']:.4g} -> {real['E1']:.4g}, met {met}")
    return rows


def ablation(duration: float | None) -> list[dict[str, Any]]:
    """Each remedy alone, seed 0."""
    rows = []
    for name in SCENARIOS:
        hw = load_scenario(f"{name}-hardware")
        for label, sc in remedies(name, hw):
            for law in LAWS:
                row = {"scenario": name, "law": law, "remedy": label,
                       **measure(sc, law, duration)}
                rows.append(row)
                _log(f"remedy {name} {law} {label}: worst {row['worst_1s']:.4g} "
                     f"kept {row['kept']}")
    return rows


def sweeps(duration: float | None) -> dict[str, list[dict[str, Any]]]:
    """The Kalman filter's jerk density and the layers' widths."""
    out: dict[str, list[dict[str, Any]]] = {"jerk": [], "power_layer": [], "zeta_epsilon": [],
                                            "lipschitz": []}
    for name in SCENARIOS:
        hw = load_scenario(f"{name}-hardware")
        for jerk in (0.2, 0.3, 0.5, 0.7, 1.0, 2.0):
            sc = with_world(hw, estimator=estimator("kalman", jerk=jerk, model="torque"))
            for law in LAWS:
                out["jerk"].append({"scenario": name, "law": law, "jerk": jerk,
                                    **measure(sc, law, duration)})
        for layer in (0.0, 0.01, 0.03, 0.1, 0.3):
            sc = dataclasses.replace(hw, power_layer=layer)
            for law in LAWS:
                out["power_layer"].append({"scenario": name, "law": law, "power_layer": layer,
                                           **measure(sc, law, duration)})
        for zeta in (None, 1e-3, 0.01, 0.03):
            sc = dataclasses.replace(hw, zeta_epsilon=zeta)
            out["zeta_epsilon"].append({"scenario": name, "law": "integral",
                                        "zeta_epsilon": zeta,
                                        **measure(sc, "integral", duration)})
        for lipschitz in (1e2, 1e3, 1e4, 1e5, 1e6):
            sc = with_world(hw, estimator=estimator("levant", lipschitz=lipschitz))
            for law in LAWS:
                out["lipschitz"].append({"scenario": name, "law": law, "lipschitz": lipschitz,
                                         **measure(sc, law, duration)})
        _log(f"sweeps {name} done")
    return out


def filter_facts() -> dict[str, Any]:
    """The hardware scenario's models and the Kalman filter's steady state."""
    hw = load_scenario("paper-4.3-hardware")
    sensors = hw.world["sensors"].model  # type: ignore[attr-defined]
    kf = KalmanVelocity(jerk=0.5)
    kf.start(sensors, hw.settings.dt, [0.0], [0.0])
    assert kf.covariance is not None
    std = np.sqrt(np.diag(kf.covariance))
    leg = hw.build_leg()
    drives = hw.world["actuators"].model  # type: ignore[attr-defined]
    return {"encoder_step": sensors.quantization, "quantisation_std": sensors.position_std,
            "velocity_noise": sensors.velocity_noise, "delay_ticks": sensors.delay_ticks,
            "bandwidth_hz": drives.bandwidth_hz, "time_constant": drives.time_constant,
            "effort": leg.effort_limit.tolist(),
            "kalman_posterior_std": {"q": std[0], "v": std[1], "d": std[2]},
            "levant_lipschitz_from_leg": lipschitz_bound(
                leg, drives.torque_rate(leg.effort_limit)).tolist(),
            "reference_jerk": reference_jerk(hw).tolist()}


# ----------------------------------------------------------------------------- tables
def targets_table(rows: list[dict[str, Any]]) -> list[str]:
    """The targets' Markdown table."""
    out = ["| scenario | law | worst 1 s window, ideal -> realistic [N m/s] (seeds) | "
           "delivered [N m/s] | E1 ideal -> realistic (change) | E2 ideal -> realistic | "
           "min margin ideal -> realistic | envelope kept (seeds) | max abs(tau) / limit | "
           "target met |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        i, x = r["ideal"], r["realistic"]
        out.append(
            f"| {r['scenario']} | {r['law']} | {_f(i['worst_1s'])} -> **{_f(x['worst_1s'])}** "
            f"({_f(min(r['worst_by_seed']))}-{_f(max(r['worst_by_seed']))}) | "
            f"{_f(x['delivered_worst_1s'])} | {_f(i['E1'], 4)} -> {_f(x['E1'], 4)} "
            f"({100 * r['E1_change']:+.1f} %) | {_f(i['E2'])} -> {_f(x['E2'])} | "
            f"{_f(i['min_margin'], 2)} -> {_f(x['min_margin'], 2)} | "
            f"{'yes' if all(r['kept_by_seed']) else 'NO'} ({sum(r['kept_by_seed'])}/"
            f"{len(r['kept_by_seed'])}) | "
            f"{', '.join(_f(v, 2) for v in x['limit_ratio'])} | "
            f"{'**yes**' if r['met'] else '**no**'} |")
    return out


def ablation_table(rows: list[dict[str, Any]]) -> list[str]:
    """What each remedy buys."""
    out = ["| scenario | remedy | nonsingular: worst [N m/s], E1, E2, margin | "
           "integral: worst [N m/s], E1, E2, margin |", "|---|---|---|---|"]
    seen: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for r in rows:
        seen.setdefault((r["scenario"], r["remedy"]), {})[r["law"]] = r

    def cell(r: dict[str, Any]) -> str:
        lost = "" if r["kept"] else " LOST"
        return (f"{_f(r['worst_1s'])}, {_f(r['E1'], 4)}, {_f(r['E2'])}, "
                f"{_f(r['min_margin'], 2)}{lost}")

    for (name, label), laws in seen.items():
        out.append(f"| {name} | {label} | {cell(laws['nonsingular'])} | "
                   f"{cell(laws['integral'])} |")
    return out


def sweep_table(rows: list[dict[str, Any]], key: str) -> list[str]:
    """One sweep: worst window, E1, E2, margin per value."""
    out = [f"| scenario | law | {key} | worst 1 s window [N m/s] | E1 | E2 | min margin | "
           "kept |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        value = "default (5e-05)" if r[key] is None else _f(r[key])
        out.append(f"| {r['scenario']} | {r['law']} | {value} | {_f(r['worst_1s'])} | "
                   f"{_f(r['E1'], 4)} | {_f(r['E2'])} | {_f(r['min_margin'], 2)} | "
                   f"{'yes' if r['kept'] else 'NO'} |")
    return out


def write_markdown(data: dict[str, Any], path: Path, command: str) -> list[str]:
    """legs.md; returns the targets' block for docs/hardware-legs.md."""
    facts = data["facts"]
    block = [f"Generated by `{command}` ({data['elapsed']:.0f} s; raw numbers "
             f"`docs/hardware/legs.json`). Realistic: the bundled `<scenario>-hardware`, "
             f"seed 0 in bold, the range over seeds {data['seeds']} in brackets; ideal: the "
             "bundled scenario (the plant's exact state, no delay, no drives). Targets (issue "
             f"35): every envelope kept, worst 1 s window <= {TARGET_WORST:g} N m/s and E1 "
             f"within {100 * TARGET_E1:g} % on every seed.", "",
             *targets_table(data["targets"])]
    lines = ["# The legs on hardware: the numbers", "",
             "See docs/hardware-legs.md for the models and what the numbers mean.", "",
             "## 1. Targets", "", *block, "",
             "## 2. What each remedy buys (seed 0)", "",
             "Each row changes one thing on the same 16-bit encoder, 0.01 rad/s noise, one "
             "tick of delay and 50 Hz drives (the last row: the layers without any of "
             "them). 'worst': the commanded torque's worst 1 s window; 'margin': the "
             "smallest 1 - |e|/a; LOST: the envelope was left.", "",
             *ablation_table(data["ablation"]), "",
             "## 3. The Kalman filter's jerk density", "",
             *sweep_table(data["sweeps"]["jerk"], "jerk"), "",
             "## 4. The power layer (zeta layer 0.01 for the integral law)", "",
             *sweep_table(data["sweeps"]["power_layer"], "power_layer"), "",
             "## 5. The integral law's zeta layer (power layer 0.1)", "",
             *sweep_table(data["sweeps"]["zeta_epsilon"], "zeta_epsilon"), "",
             "## 6. Levant's differentiator: its L (both joints; the layers on)", "",
             *sweep_table(data["sweeps"]["lipschitz"], "lipschitz"), "",
             "## 7. The models' numbers", "",
             f"- encoder step 2 pi / 2^16 = {_f(facts['encoder_step'])} rad, quantisation "
             f"error std step / sqrt(12) = {_f(facts['quantisation_std'])} rad;",
             f"- velocity noise {_f(facts['velocity_noise'])} rad/s; delay "
             f"{facts['delay_ticks']} tick; drives {_f(facts['bandwidth_hz'])} Hz (T = "
             f"{_f(1e3 * facts['time_constant'])} ms), effort {facts['effort']} N m;",
             "- Kalman filter (jerk 0.5, torque model) posterior std: q "
             f"{_f(facts['kalman_posterior_std']['q'])} rad, qd "
             f"{_f(facts['kalman_posterior_std']['v'])} rad/s, d "
             f"{_f(facts['kalman_posterior_std']['d'])} rad/s^2;",
             "- Levant's L from the leg and the 50 Hz drives (max |M^-1| x 2 pi f x 2 x "
             f"effort): {', '.join(_f(x) for x in facts['levant_lipschitz_from_leg'])} "
             "rad/s^3; the reference's own max |q_d'''|: "
             f"{', '.join(_f(x) for x in facts['reference_jerk'])} rad/s^3.", ""]
    path.write_text("\n".join(lines), encoding="utf-8")
    return block


def splice(doc: Path, block: list[str]) -> None:
    """Replace the block between the markers of docs/hardware-legs.md."""
    if not doc.exists():
        return
    text = doc.read_text(encoding="utf-8")
    start, end = text.find(MARKER[0]), text.find(MARKER[1])
    if start < 0 or end < start:
        return
    text = text[:start + len(MARKER[0])] + "\n" + "\n".join(block) + "\n" + text[end:]
    doc.write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    """Run the study; write legs.json, legs.md and the targets' table of the page."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="6 s runs, one seed")
    parser.add_argument("--out", default="docs/hardware", help="folder of legs.json, legs.md")
    parser.add_argument("--doc", default=str(ROOT / "docs" / "hardware-legs.md"),
                        help="the page whose targets' block is replaced")
    parser.add_argument("--only", choices=("legs", "robot"), default="legs",
                        help="legs (this study, the default) or robot: the walking robot's "
                        "(tools/hardware_robot.py: docs/hardware/robot.{json,md})")
    args, rest = parser.parse_known_args(argv)
    if args.only == "robot":
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from hardware_robot import main as robot_main

        return robot_main([*rest, "--out", args.out] + (["--quick"] if args.quick else []))
    if rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    duration = 6.0 if args.quick else None
    seeds = (0,) if args.quick else SEEDS
    started = time.time()
    data: dict[str, Any] = {"quick": args.quick, "seeds": list(seeds),
                            "facts": filter_facts(),
                            "targets": targets(duration, seeds),
                            "ablation": ablation(duration), "sweeps": sweeps(duration)}
    data["elapsed"] = time.time() - started
    (out / "legs.json").write_text(json.dumps(data, indent=1, allow_nan=True) + "\n",
                                   encoding="utf-8")
    command = "python tools/hardware.py" + (" --quick" if args.quick else "") + \
        f" --out {args.out}"
    block = write_markdown(data, out / "legs.md", command)
    if not args.quick:
        splice(Path(args.doc), block)
    print(f"wrote {out / 'legs.json'}, {out / 'legs.md'}"
          + ("" if args.quick else f" and the targets of {args.doc}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
