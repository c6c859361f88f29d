"""The walking robot on hardware (issue 35): docs/hardware/robot.{json,md}.

Usage::

    PYTHONPATH=. python tools/hardware.py --only robot --out docs/hardware

(or ``python tools/hardware_robot.py --out docs/hardware``) runs ``crab-robot-rough``
(30 s) with both PPTSMC laws, ideal (the bundled scenario: the plant's exact joints, the
torque at once) beside the bundled ``crab-robot-rough-hardware``'s sensors and drives
(a 16-bit encoder, 0.01 rad/s velocity noise, one tick of delay, 50 Hz drives) under each
remedy (the measurement itself; the model-aided Kalman estimate; the layers; both), on
the compiled engine, two processes (about 6 min on the shared machine), and writes every
number to ``<out>/robot.json``, the table to ``<out>/robot.md`` and into
docs/hardware.md between its markers. ``--quick`` runs 6 s walks (a check of the tool).

Measured per walk: the targets (every envelope kept on the true error, the walk's other
targets), the worst 1 s window of the commanded torque per leg (the actuator metrics of
``uwrctl walk``), that of the delivered torque, the mean |e| over the joints after the
first second (an E1-like error [rad]), the smallest margin, the distance covered.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from uwrctl_pin.scenario.robot_walk import load_robot_scenario, run_robot_walk
from uwrctl_pin.sim.metrics import worst_window_chattering

ROOT = Path(__file__).resolve().parent.parent
SCENARIO, HARDWARE = "crab-robot-rough", "crab-robot-rough-hardware"
LAWS = ("nonsingular", "integral")
TARGET_WORST = 500.0
MARKER = ("<!-- tools/hardware_robot.py: table -->", "<!-- /tools/hardware_robot.py: table -->")
#: The drives and sensors of the target (issue 35, item 3), without an estimator or layer.
SENSORS = {"encoder_bits": 16, "velocity_noise": 0.01, "delay_ticks": 1, "seed": 0}
ACTUATORS = {"bandwidth_hz": 50.0}
KALMAN = {"kind": "kalman", "jerk": 0.5}
LAYERS = {"power_layer": 0.1, "zeta_epsilon": 0.01}
#: The robot's first Kalman filter (chosen on 10 s walks); the bundled
#: crab-robot-rough-hardware runs jerk 100 (this table, 30 s walks; 200 until the body
#: balanced its legs).
ROBOT_KALMAN = {"kind": "kalman", "jerk": 1000.0}
#: The robot's layers, as the bundled crab-robot-rough-hardware has them.
ROBOT_LAYERS = {"power_layer": 5.0, "zeta_epsilon": 1.0}
_WIDTHS = f"({ROBOT_LAYERS['power_layer']:g}, {ROBOT_LAYERS['zeta_epsilon']:g})"
#: The sensors' other seeds the bundled walk is run on (seed 0 is its own).
OTHER_SEEDS = (1, 2)


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def remedies() -> list[tuple[str, dict[str, Any]]]:
    """(label, scenario changes) of the realistic variants, the hardware's sensors each."""
    hw = {"sensors": SENSORS, "actuators": ACTUATORS}
    return [
        (f"ideal sensors and drives + the robot's layers {_WIDTHS}", ROBOT_LAYERS),
        ("the measurement itself, the laws as shipped", hw),
        ("the measurement + the legs' layers (0.1, 0.01)", hw | LAYERS),
        ("the legs' remedy: Kalman (jerk 0.5) + their layers", hw | {"estimator": KALMAN}
         | LAYERS),
        (f"the measurement + the robot's layers {_WIDTHS}", hw | ROBOT_LAYERS),
        ("Kalman (jerk 1000) + the legs' layers", hw | {"estimator": ROBOT_KALMAN} | LAYERS),
        (f"Kalman (jerk 1000) + the robot's layers {_WIDTHS}",
         hw | {"estimator": ROBOT_KALMAN} | ROBOT_LAYERS),
    ]


def measure(job: tuple[str, str, dict[str, Any], float | None]) -> dict[str, Any]:
    """One walk's numbers (see the module docstring)."""
    name, law, changes, duration = job
    sc = load_robot_scenario(name).replace(controller=law, **changes)
    if duration is not None:
        sc = sc.replace(duration=duration)
    began = time.perf_counter()
    out = run_robot_walk(sc, clearance_every=0)
    run, m = out.run, out.metrics
    acts = m.get("actuators") or {}
    keep = run.t >= 1.0
    e1 = float(np.mean(np.abs(run.error[keep]))) if keep.any() else None
    delivered = None
    if run.delivered_torque is not None and run.delivered_torque.shape[0] > 2000:
        delivered = {leg: worst_window_chattering(
            run.delivered_torque[:, run.robot.legs[leg].joint_index], run.dt, 1.0, 1.0)
            for leg in run.legs}
    return {
        "scenario": name, "law": law, "changes": changes, "duration": sc.duration,
        "success": out.success, "reasons": [str(r) for r in out.reasons],
        "kept": run.kept, "stop": str(run.stop), "ended_at": run.ended_at,
        "margin_min": min(run.margin.values()), "margin": dict(run.margin),
        "worst_window": {leg: v["worst_window"] for leg, v in acts.get("legs", {}).items()},
        "worst_window_max": acts.get("worst_window_max"),
        "delivered_worst_window": delivered,
        "delivered_worst_window_max": None if delivered is None else max(delivered.values()),
        "e1": e1, "distance": m.get("distance"), "distance_ratio": m.get("distance_ratio"),
        "drift": m.get("drift"), "max_tilt_deg": max(m.get("max_roll_deg") or 0.0,
                                                      m.get("max_pitch_deg") or 0.0),
        "limit_ratio_max": acts.get("limit_ratio_max"), "engine": m.get("engine"),
        "seconds": time.perf_counter() - began}


def _f(x: Any, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{digits}g}"


def _legs(r: dict[str, Any]) -> str:
    return ", ".join(f"{leg} {v:.0f}" for leg, v in r["worst_window"].items()) or "-"


def table(rows: list[dict[str, Any]], ideal: dict[str, dict[str, Any]]) -> list[str]:
    """The markdown table, one row per walk."""
    lines = ["| law | variant | targets met | envelopes kept (min margin) | worst 1 s window, "
             "max over legs [N m/s] | per leg [N m/s] | delivered [N m/s] | mean abs(e) "
             "[rad] | distance [m] (share) | <= 500 N m/s on every leg |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        met = "**yes**" if r["success"] else "no: " + ", ".join(r["reasons"])
        ok = r["worst_window_max"] is not None and r["worst_window_max"] <= TARGET_WORST
        share = r["distance_ratio"]
        lines.append(
            f"| {r['law']} | {r['variant']} | {met} | {'yes' if r['kept'] else 'no'} "
            f"({_f(r['margin_min'], 2)}) | {_f(r['worst_window_max'], 4)} | {_legs(r)} | "
            f"{_f(r['delivered_worst_window_max'], 3)} | {_f(r['e1'], 3)} | "
            f"{_f(r['distance'], 3)} ({'-' if share is None else f'{100 * share:.0f} %'}) | "
            f"{'**yes**' if ok and r['success'] else 'no'} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Run the walks, write robot.json and robot.md."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="6 s walks")
    parser.add_argument("--out", default="docs/hardware", help="folder of robot.json, robot.md")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--doc", default=str(ROOT / "docs" / "hardware.md"),
                        help="the page whose table block is replaced")
    args = parser.parse_args(argv)
    duration = 6.0 if args.quick else None
    jobs: list[tuple[str, str, str, dict[str, Any]]] = []
    for law in LAWS:
        jobs.append((law, "ideal (the bundled crab-robot-rough)", SCENARIO, {}))
        for label, changes in remedies():
            jobs.append((law, label, SCENARIO, changes))
        jobs.append((law, "the bundled crab-robot-rough-hardware", HARDWARE, {}))
        bundled = load_robot_scenario(HARDWARE)
        for seed in OTHER_SEEDS:
            jobs.append((law, f"the bundled crab-robot-rough-hardware, sensors' seed {seed}",
                         HARDWARE, {"sensors": {**dict(bundled.sensors), "seed": seed}}))
    began = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(measure, [(name, law, changes, duration)
                                          for law, _, name, changes in jobs]))
    rows = []
    for (law, label, _name, _changes), r in zip(jobs, results, strict=True):
        r["variant"] = label
        rows.append(r)
        _log(f"{law:12s} {label:55s} met={r['success']} worst={_f(r['worst_window_max'], 4)} "
             f"margin={_f(r['margin_min'], 2)} {r['seconds']:.0f} s")
    elapsed = time.perf_counter() - began
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = "PYTHONPATH=. python tools/hardware.py --only robot --out docs/hardware" + (
        " --quick" if args.quick else "")
    (out / "robot.json").write_text(json.dumps({"command": command, "seconds": elapsed,
                                                "rows": rows}, indent=1) + "\n")
    ideal = {r["law"]: r for r in rows if r["variant"].startswith("ideal")}
    lines = [f"# The walking robot on hardware: {SCENARIO}, {rows[0]['duration']:g} s", "",
             f"Generated by `{command}` ({elapsed / 60:.1f} min on the shared 2-core "
             f"machine; every number in `robot.json`). Sensors and drives of every realistic "
             f"row: a 16-bit encoder, 0.01 rad/s velocity noise, one tick of delay, 50 Hz "
             f"drives saturating at the URDF's effort; the estimator and the layers as the "
             f"variant says (Kalman: the torque model, the jerk given; the legs' layers: "
             f"power_layer = 0.1, zeta_epsilon = 0.01; the robot's: "
             f"{ROBOT_LAYERS['power_layer']:g} and {ROBOT_LAYERS['zeta_epsilon']:g}). Worst 1 s "
             f"window: the commanded torque's total "
             f"variation over 1 s, after the first second, per leg (`uwrctl walk`'s); "
             f"delivered: the drives' output. Mean abs(e): over the joints and the logged "
             f"rows after the first second, the true error. Target (issue 35, item 3): "
             f"every envelope kept, the walk's targets met and <= {TARGET_WORST:g} N m/s on "
             f"every leg.", ""]
    lines += table(rows, ideal)
    (out / "robot.md").write_text("\n".join(lines) + "\n")
    if not args.quick:
        doc = Path(args.doc)
        text = doc.read_text()
        start, end = text.index(MARKER[0]), text.index(MARKER[1])
        block = [MARKER[0], "", *lines[2:], "", MARKER[1]]
        doc.write_text(text[:start] + "\n".join(block) + text[end + len(MARKER[1]):])
    _log(f"wrote {out / 'robot.json'}, {out / 'robot.md'} ({elapsed:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
