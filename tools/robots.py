"""Walk every legged robot (docs/robots.md, "Every robot walks"): one table of 30 s walks.

    python tools/robots.py                   # every row: docs/robots/matrix.{json,md}
    python tools/robots.py --only go1        # the rows of one robot
    python tools/robots.py --gait tripod --again   # rerun the trots (and hexa's tripod)
    python tools/robots.py --only solo12 --wet --again   # one robot's seawater rows
    python tools/robots.py --table           # rewrite matrix.md from matrix.json

Rows: the six example-robot-data quadrupeds crawling (``gait = "wave"``, 0.05 m/s) with
both PPTSMC laws, in air and in seawater, on flat ground and on a 2 cm rough seabed
(``rough:rms=0.02,length=0.3,seed=1``); solo12, go1, a1 and anymal trotting (``gait =
"tripod"`` on four legs, 0.1 m/s) on flat ground with both laws, in air and in
seawater; the hexapod of tests/data (its legs
horizontal at zero) from its defaults only (robot, gait, speed, terrain). Each a
``RobotWalkScenario`` of 30 s along the body's +x (the hexapod: the default direction) with
the body layer (``[body] controller = "qp"``) and every other value its default: the
derived standing, substeps, sway and period, the walking gains. A robot whose collision
geometry displaces more seawater than its mass floats there: its wet rows are run with
``ballast = "auto"`` (the least mass at its body's centre that presses its feet with 34 %
of its weight, the crab's share: ``robot_walk.ballast_for``), named in the row.

Each row is written when it ends (a rerun resumes: rows already in matrix.json are kept
unless ``--again``). The verdict is the walk's own (``run_robot_walk``'s targets: every
envelope, tilt 10 deg, distance 90 %, drift, heading, height, slip).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from uwrctl_pin.effects.current_limit import current_limit
from uwrctl_pin.exceptions import UwrctlError
from uwrctl_pin.files import json_ready
from uwrctl_pin.scenario.body import BodySpec
from uwrctl_pin.scenario.robot_walk import RobotWalkScenario, run_robot_walk, scenario_robot

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "robots"
HEXA = "tests/data/hexa.urdf"
QUADRUPEDS = ["solo12", "go1", "a1", "anymal", "anymal_c", "hyq"]
TROT = ["solo12", "go1", "a1", "anymal"]
LAWS = ["nonsingular", "integral"]
ROUGH = "rough:rms=0.02,length=0.3,seed=1"
DURATION = 30.0


def rows() -> list[dict]:
    out = []
    for robot in QUADRUPEDS:
        for law in LAWS:
            for density in (0.0, 1025.0):
                for terrain in ("flat", ROUGH):
                    out.append(dict(robot=robot, gait="wave", speed=0.05, law=law,
                                    density=density, terrain=terrain))
    for robot in TROT:
        for law in LAWS:
            for density in (0.0, 1025.0):
                out.append(dict(robot=robot, gait="tripod", speed=0.1, law=law,
                                density=density, terrain="flat"))
    for gait in ("wave", "tripod"):
        for law in LAWS:
            out.append(dict(robot=HEXA, gait=gait, speed=0.1, law=law, density=1025.0,
                            terrain="flat", defaults=True))
    return out


def key(row: dict) -> tuple:
    return (row["robot"], row["gait"], row["law"], row["density"], row["terrain"])


def scenario(row: dict) -> RobotWalkScenario:
    robot = str(ROOT / row["robot"]) if row["robot"] == HEXA else row["robot"]
    if row.get("defaults"):  # the file names the robot, the gait, the speed, the terrain
        return RobotWalkScenario(name=f"hexa-{row['gait']}", robot=robot, gait=row["gait"],
                                 speed=row["speed"], terrain=row["terrain"],
                                 controller=row["law"], duration=DURATION)
    return RobotWalkScenario(name=f"{row['robot']}-{row['gait']}", robot=robot,
                             gait=row["gait"], speed=row["speed"], duration=DURATION,
                             density=row["density"], terrain=row["terrain"],
                             controller=row["law"], direction_deg=0.0,
                             body=BodySpec(controller="qp"))


def run(row: dict) -> dict:
    walk = scenario(row)
    out = dict(row)
    out["floats"] = False
    if walk.density > 0:
        still = current_limit(scenario_robot(walk), 0.0, density=walk.density)
        if still.submerged_weight <= 0:  # it floats: ballasted (robot_walk.ballast_for)
            walk = walk.replace(ballast="auto")
            out.update(floats=True, submerged_weight=still.submerged_weight)
    began = time.time()
    try:
        outcome = run_robot_walk(walk, clearance_every=0)
    except UwrctlError as exc:  # refused before the run (a plan beyond a joint's limits)
        out.update(refused=str(exc))
        return out
    m, r = outcome.metrics, outcome.run
    out.update(
        ballast=outcome.scenario.ballast, stop=str(r.stop), ran=r.ended_at, kept=r.kept,
        margin=min(r.margin.values()) if r.margin else None,
        substeps=outcome.scenario.substeps, period=outcome.scenario.period,
        sway=outcome.scenario.body.sway,
        distance=m.get("distance"), commanded=m.get("commanded_distance"),
        distance_ratio=m.get("distance_ratio"), drift=m.get("drift"),
        drift_limit=m.get("drift_limit"), heading=m.get("heading_drift_max_deg"),
        roll=m.get("max_roll_deg"), pitch=m.get("max_pitch_deg"),
        height_error=m.get("height_error_max"), slip=m.get("slip_mean"),
        real_time=m.get("real_time_factor"), success=outcome.success,
        reasons=[str(x) for x in outcome.reasons], wall_seconds=time.time() - began)
    return out


def fmt(x: object, spec: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec) if isinstance(x, int | float) else str(x)


def table(results: list[dict]) -> str:
    lines = ["| robot | gait | law | water | terrain | substeps / period [s] | ran [s] | "
             "envelopes (min margin) | distance (share) | drift [m] (limit) | heading [deg] "
             "| roll / pitch [deg] | real time | targets |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        name = "hexa (defaults only)" if r.get("defaults") else r["robot"]
        gait = {"wave": "crawl" if not r.get("defaults") else "wave",
                "tripod": "trot" if not r.get("defaults") else "tripod"}[r["gait"]]
        water = "seawater" if r["density"] > 0 else "air"
        terrain = "flat" if r["terrain"] == "flat" else "rough 2 cm"
        head = f"| {name} | {gait} | {r['law']} | {water} | {terrain} |"
        if r.get("refused"):
            lines.append(f"{head} - | - | refused before the run: {r['refused'][:120]} | - | - "
                         f"| - | - | - | missed |")
            continue
        if r.get("floats") and "ran" not in r:  # measured before floaters were ballasted
            lines.append(f"{head} - | - | floats (weight less buoyancy "
                         f"{r['submerged_weight']:.0f} N) | - | - | - | - | - | not run |")
            continue
        if r.get("floats"):
            head = (f"| {name} + {r['ballast']:.1f} kg ballast | {gait} | {r['law']} | {water} "
                    f"| {terrain} |")
        share = r["distance_ratio"]
        lines.append(
            f"{head} {r['substeps']} / {fmt(r['period'], '.2f')} | {r['ran']:.2f} | "
            f"{'kept' if r['kept'] else 'lost'} ({fmt(r['margin'], '.2f')}) | "
            f"{fmt(r['distance'], '.2f')} m ({fmt(None if share is None else 100 * share, '.0f')}"
            f" %) | {fmt(r['drift'], '.3f')} ({fmt(r['drift_limit'], '.2f')}) | "
            f"{fmt(r['heading'], '.1f')} | {fmt(r['roll'], '.1f')} / {fmt(r['pitch'], '.1f')} | "
            f"{fmt(r['real_time'], '.1f')}x | "
            f"{'met' if r['success'] else 'missed: ' + ', '.join(r['reasons'])} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="one robot's rows (its name, or hexa)")
    parser.add_argument("--gait", choices=["wave", "tripod"], help="one gait's rows")
    parser.add_argument("--wet", action="store_true", help="only the seawater rows")
    parser.add_argument("--again", action="store_true", help="rerun rows already measured")
    parser.add_argument("--table", action="store_true", help="only rewrite matrix.md")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    path = args.out / "matrix.json"
    results = json.loads(path.read_text()) if path.is_file() else []
    if not args.table:
        args.out.mkdir(parents=True, exist_ok=True)
        done = {key(r) for r in results}
        for row in rows():
            name = "hexa" if row["robot"] == HEXA else row["robot"]
            if (args.only and name != args.only) or (args.gait and row["gait"] != args.gait) \
                    or (args.wet and row["density"] == 0) \
                    or (key(row) in done and not args.again):
                continue
            result = json_ready(run(row))
            print(json.dumps(result), flush=True)
            results = [r for r in results if key(r) != key(row)] + [result]
            order = {key(x): k for k, x in enumerate(rows())}
            results.sort(key=lambda r: order.get(key(r), 1 << 30))
            tmp = path.with_suffix(".json.tmp")
            tmp.write_text(json.dumps(results, indent=1) + "\n")
            tmp.replace(path)  # nothing half-written: a rerun resumes from the last row
    (args.out / "matrix.md").write_text(table(results))


if __name__ == "__main__":
    main()
