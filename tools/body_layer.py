"""Measure the body layer (docs/body-layer.md): robots with and without it, one table.

    python tools/body_layer.py                 # every row: docs/body-layer/results.{json,md}
    python tools/body_layer.py --only go1      # the rows of one robot

Each row is a ``RobotWalkScenario`` (seawater, flat seabed, the nonsingular law, 12 s,
walking along the body's +x) run twice, on the compiled engine: ``[body] controller =
"none"`` (the plan's static stance torques) and ``controller = "qp"`` (the body PD's
wrench by the contact-force QP, solved at 50 Hz; with ``sway = 0.5`` on the wave gait). The table
once had a third row per walk, ``none-buoyant``, to separate a buoyancy defect of the
plan's feed-forward from the QP; the defect is fixed (0.2, RobotPlant.buoyancy), so
``none`` is that row now.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from uwrctl_pin.files import json_ready
from uwrctl_pin.scenario.body import BodySpec
from uwrctl_pin.scenario.robot_walk import RobotWalkScenario, run_robot_walk

WAVE = ["solo12", "go1", "a1", "anymal", "anymal_c", "hyq"]
TROT = ["solo12", "go1", "a1", "anymal"]
DURATION = 12.0
SWAY = 0.5
OUT = Path(__file__).resolve().parents[1] / "docs" / "body-layer"


def rows(only: str | None) -> list[tuple[str, str, float]]:
    out = [(r, "wave", 0.05) for r in WAVE] + [(r, "tripod", 0.1) for r in TROT]
    return [row for row in out if only is None or row[0] == only]


LAYERS = ("none", "qp")


def run(robot: str, gait: str, speed: float, layer: str) -> dict:
    """One walk: ``none`` the plan's static stance torques, ``qp`` the body layer."""
    sway = SWAY if layer == "qp" and gait == "wave" else 0.0
    scenario = RobotWalkScenario(name=f"{robot}-{gait}-{layer}", robot=robot, gait=gait,
                                 speed=speed, duration=DURATION, density=1025.0,
                                 controller="nonsingular", direction_deg=0.0,
                                 body=BodySpec(controller="qp" if layer == "qp" else "none",
                                               sway=sway))
    began = time.time()
    outcome = run_robot_walk(scenario, clearance_every=0)
    m = outcome.metrics
    run_ = outcome.run
    envelope = next((e for e in run_.events if "left its envelope" in e), None)
    body = m.get("body") or {}
    return {"robot": robot, "gait": gait, "speed": speed, "layer": layer, "sway": sway,
            "stop": m["stop"], "ended_at": m["ended_at"],
            "envelope_lost_at": run_.ended_at if run_.stop == "envelope" else None,
            "envelope_event": envelope, "stopped_leg": run_.stopped_leg,
            "distance_ratio": m.get("distance_ratio"),
            "distance": m.get("distance"),
            "scenario_distance": m.get("scenario_distance"),
            # the distance walked over the whole 12 s command (also when the run stopped)
            "command_share": (m["distance"] / m["scenario_distance"]
                              if m.get("distance") is not None and m.get("scenario_distance")
                              else None),
            "max_roll_deg": m.get("max_roll_deg"), "max_pitch_deg": m.get("max_pitch_deg"),
            "height_error_max": m.get("height_error_max"), "engine": m["engine"],
            "qp_seconds_per_tick": body.get("seconds_per_solve"),
            "qp_residual_force_max": body.get("residual_force_max"),
            "wall_seconds": time.time() - began,
            "command": (f"python tools/body_layer.py --only {robot}")}


def fmt(x: object, spec: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec) if isinstance(x, int | float) else str(x)


def lost(r: dict) -> str:
    if r["envelope_lost_at"] is not None:
        return fmt(r["envelope_lost_at"], ".3f")
    return f"kept ({DURATION:g} s)" if r["stop"] == "end" else f"{r['stop']} {r['ended_at']:.3f}"


def table(results: list[dict]) -> str:
    lines = ["| robot | gait | speed [m/s] | body layer | envelope lost at [s] | distance [% of "
             "the 12 s command] | max roll [deg] | max pitch [deg] | body height error max [m] | "
             "QP per solve [ms] | largest force residual [N] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        ratio = r["command_share"]
        qp = r["qp_seconds_per_tick"]
        qp_ms = None if qp is None else 1e3 * qp
        lines.append(
            f"| {r['robot']} | {'wave' if r['gait'] == 'wave' else 'trot'} | {r['speed']:g} | "
            f"{r['layer'] + (' + sway ' + format(r['sway'], 'g') if r['sway'] else '')} | "
            f"{lost(r)} | "
            f"{fmt(None if ratio is None else 100 * ratio, '.0f')} | "
            f"{fmt(r['max_roll_deg'], '.2f')} | "
            f"{fmt(r['max_pitch_deg'], '.2f')} | {fmt(r['height_error_max'], '.3g')}"
            f"{' (floated off)' if (r['height_error_max'] or 0) > 1.0 else ''} | "
            f"{fmt(qp_ms, '.2f')} | "
            f"{fmt(r['qp_residual_force_max'], '.3g')} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="one robot's rows")
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--table", action="store_true", help="only rewrite results.md")
    args = parser.parse_args()
    if args.table:
        (args.out / "results.md").write_text(
            table(json.loads((args.out / "results.json").read_text())))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.json"
    results = json.loads(path.read_text()) if path.is_file() else []
    for robot, gait, speed in rows(args.only):
        for layer in LAYERS:
            r = run(robot, gait, speed, layer)
            print(json.dumps(json_ready(r)), flush=True)
            results = [x for x in results if (x["robot"], x["gait"], x["layer"])
                       != (robot, gait, layer)] + [json_ready(r)]
            order = {(a, b): k for k, (a, b, _) in enumerate(rows(None))}
            results.sort(key=lambda x: (order.get((x["robot"], x["gait"]), 99), x["layer"]))
            path.write_text(json.dumps(results, indent=1) + "\n")
            (args.out / "results.md").write_text(table(results))


if __name__ == "__main__":
    main()
