r"""``uwrctl walk``: a whole robot walks (the crab robot on the seabed, issue 24).

Usage::

    uwrctl walk crab-robot-rough --controller integral --out results/rough
    uwrctl walk crab-robot-walk --gait ripple --speed 0.15 --direction 90 --turn 2 \\
        --terrain rough:rms=0.02,length=0.3,seed=4 --current 0.5
    uwrctl walk --robot solo12 --duration 3 --standing FL_KFE=-1.6,FR_KFE=-1.6

A bundled robot scenario (``uwrctl walk --list``) or a TOML file; the options change it.
``--robot`` walks another robot (a name: ``uwrctl_pin.robot.robot_names()``, or a URDF
path), with the default scenario's fields when no scenario is given; ``--standing`` sets
standing angles on top of the robot's standing posture (docs/robots.md).
Prints one line per result (distance, tilt, height, clearance, margins, targets) and writes
the walk's folder (``results/robot_walk.py``: metrics, trajectory, figure, HTML replay;
with ``--bag`` a ROS 2 bag, ``walk.mcap``: ``results/bag.py``).
Exit status 0 when every target is met, 1 when one is missed, 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..scenario.robot_walk import load_robot_scenario, robot_scenario_names, run_robot_walk
from .usage import UsageError
from .water import current_vector

__all__ = ["add_walk_arguments", "walk_command"]


def add_walk_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``uwrctl walk``."""
    parser.add_argument("scenario", nargs="?", help="a robot scenario name or TOML file")
    parser.add_argument("--list", action="store_true", help="list the bundled scenarios")
    parser.add_argument("--robot", metavar="NAME|URDF", help="the robot: crab-robot, an "
                        "example-robot-data legged robot (solo12, go1, a1, anymal, anymal_c, "
                        "hyq, ...) or a URDF path")
    parser.add_argument("--standing", metavar="JOINT=ANGLE[,JOINT=ANGLE...]",
                        help="standing joint angles [rad] on top of the robot's standing "
                        "posture")
    parser.add_argument("--ballast", metavar="KG|auto",
                        help="mass added at the body's centre of mass [kg], or auto: the "
                        "least that presses the feet with 34 %% of the weight in the water "
                        "(a robot that floats; docs/robots.md)")
    parser.add_argument("--controller", help="the law on every leg: nonsingular, integral, "
                        "asmc, aftsmc, ctpd")
    parser.add_argument("--gait", help="tripod, ripple or wave")
    parser.add_argument("--speed", type=float, help="body speed [m/s]")
    parser.add_argument("--direction", type=float, metavar="DEG",
                        help="walking direction in the body plane [deg] (90: sideways)")
    parser.add_argument("--turn", type=float, metavar="DEG_S", help="yaw rate [deg/s]")
    parser.add_argument("--terrain", metavar="SPEC", help="flat | slope:angle=5 | "
                        "steps:rise=0.05,run=0.3 | rough:rms=0.03,length=0.3,seed=1")
    parser.add_argument("--current", metavar="VX[,VY[,VZ]]",
                        help="water current [m/s] in the world frame (one number: along x)")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    parser.add_argument("--feedforward", choices=("planned", "none"),
                        help="add the plan's stance torques to each leg's law (default "
                        "planned)")
    parser.add_argument("--body", choices=("none", "qp"),
                        help="the body layer (docs/body-layer.md): none (the plan's stance "
                        "torques) or qp (a body PD's wrench by the contact-force QP, solved "
                        "at 50 Hz); default derived: qp where the walk sways, its gait "
                        "is dynamic or its feet swing at 3 times the body's speed, else none")
    parser.add_argument("--sway", type=float, metavar="SHARE",
                        help="the CoM's margin in each swing's support polygon, a share "
                        "of its inradius in [0, 1] (wave gaits; default derived: 0.5 where "
                        "a swing's static margin is too small, as on four legs, else 0)")
    parser.add_argument("--out", metavar="DIR", help="the walk's folder (default "
                        "results/<scenario>-<controller>)")
    parser.add_argument("--no-replay", action="store_true", help="do not write replay.html")
    parser.add_argument("--bag", action="store_true",
                        help="also write walk.mcap, a ROS 2 bag (MCAP) of the joint states, "
                        "references, envelopes, the base's /tf and each foot's contact force "
                        "(docs/hardware.md; needs uwrctl_pin[bag])")
    parser.add_argument("--engine", choices=("auto", "compiled", "python"), default="auto",
                        help="the loop's engine (default auto: compiled when every part has a "
                        "compiled form, else Python)")
    from .hardware import add_hardware_options, add_imu_options

    add_hardware_options(parser)
    add_imu_options(parser)


def standing_option(text: str, flag: str = "--standing") -> dict[str, float]:
    """``JOINT=ANGLE[,JOINT=ANGLE...]`` as ``{joint: angle}`` (a bad item named)."""
    out: dict[str, float] = {}
    for item in (part.strip() for part in text.split(",")):
        joint, sep, value = item.partition("=")
        joint = joint.strip()
        if not sep or not joint:
            raise UsageError(f"{flag}: {item!r} is not JOINT=ANGLE")
        try:
            angle = float(value)
        except ValueError:
            raise UsageError(f"{flag}: the angle of joint {joint!r} must be a number [rad], "
                             f"got {value.strip()!r}") from None
        if not math.isfinite(angle):
            raise UsageError(f"{flag}: the angle of joint {joint!r} must be finite, got "
                             f"{value.strip()!r}")
        if joint in out:
            raise UsageError(f"{flag}: joint {joint!r} given twice")
        out[joint] = angle
    return out


def ballast_option(text: str) -> float | str:
    """``--ballast KG|auto``: a mass >= 0 kg or ``auto``."""
    if text.strip() == "auto":
        return "auto"
    try:
        mass = float(text)
    except ValueError:
        raise UsageError(f"--ballast: give a mass in kg or auto, got {text!r}") from None
    if not (math.isfinite(mass) and mass >= 0):
        raise UsageError(f"--ballast: the mass must be a finite number >= 0 kg, got {text!r}")
    return mass


def walk_command(args: argparse.Namespace) -> int:
    """Run ``uwrctl walk``."""
    if args.list:
        for name in robot_scenario_names():
            scenario = load_robot_scenario(name)
            print(f"{name:20s} {scenario.description}")
        return 0
    if getattr(args, "bag", False):  # before any work: a missing extra is one line
        from ..extras import Extra, require

        require(Extra.BAG)
    if not args.scenario and not args.robot:
        raise UsageError("walk: give a robot scenario (uwrctl walk --list), a TOML file or "
                         "--robot NAME|URDF")
    if args.scenario:
        scenario = load_robot_scenario(args.scenario)
    else:
        from ..results.folders import safe_name
        from ..scenario.robot_walk import RobotWalkScenario

        scenario = RobotWalkScenario(name=safe_name(f"walk-{Path(args.robot).stem}"))
    changes: dict = {}
    if args.robot is not None:
        changes["robot"] = args.robot
    if args.standing is not None:
        changes["standing"] = {**scenario.standing, **standing_option(args.standing)}
    for option, key in (("controller", "controller"), ("gait", "gait"), ("speed", "speed"),
                        ("direction", "direction_deg"), ("turn", "turn_deg_s"),
                        ("terrain", "terrain"), ("duration", "duration"),
                        ("feedforward", "feedforward")):
        value = getattr(args, option)
        if value is not None:
            changes[key] = value
    if args.current is not None:
        changes["current"] = current_vector(args.current)
    if getattr(args, "ballast", None) is not None:
        changes["ballast"] = ballast_option(args.ballast)
    body = getattr(args, "body", None), getattr(args, "sway", None)
    if body != (None, None):
        import dataclasses

        from ..exceptions import UwrctlError

        spec = scenario.body
        try:
            changes["body"] = dataclasses.replace(
                spec, **{k: v for k, v in (("controller", body[0]), ("sway", body[1]))
                         if v is not None})
        except UwrctlError as exc:
            raise UsageError(f"walk: {exc}") from None
    if changes:
        from ..scenario.robot_walk import check_scenario

        scenario = scenario.replace(**changes)
        check_scenario(scenario, "uwrctl walk")
    from .hardware import apply_walk_hardware_options

    scenario = apply_walk_hardware_options(args, scenario)
    from ..results.folders import check_output_folder, safe_name

    out = Path(args.out) if args.out else Path("results") / safe_name(
        f"{scenario.name}-{scenario.controller}")
    check_output_folder(out)  # before the walk: never replaced with the user's files
    from .progress import ProgressBar

    bar = ProgressBar(scenario.name)
    duration = scenario.duration
    outcome = run_robot_walk(scenario, progress=lambda t: bar(t / duration),
                             engine=args.engine)
    bar(1.0)
    from ..results.robot_walk import write_walk

    def replay(stage: Path) -> dict[str, str]:
        from ..effects.terrain_spec import parse_terrain
        from ..viewer.robot import export_robot_replay

        run = outcome.run
        export_robot_replay(run.robot, run.t, run.q, stage / "replay.html", fps=25.0,
                            foot_forces=run.foot_force, ground=None,
                            terrain=parse_terrain(scenario.terrain),
                            water=tuple(scenario.current) if scenario.density > 0 else None)
        return {"replay": "replay.html"}

    def extra_files(stage: Path) -> dict[str, str]:
        written = {} if args.no_replay else replay(stage)
        if getattr(args, "bag", False):
            from ..results.bag import BAG_WALK, write_bag

            write_bag(outcome.run, stage / BAG_WALK)
            written["bag"] = BAG_WALK
        return written

    files = write_walk(outcome, out, also=extra_files)
    m = outcome.metrics
    limit = m.get("current_limit")
    if limit is not None and limit["beyond"]:
        critical = limit["critical"]
        print(f"uwrctl: warning: the current {limit['speed']:.3g} m/s is beyond the robot's "
              f"critical current {'0' if critical is None else format(critical, '.3g')} m/s "
              f"standing on every foot ({limit['limited_by']}: drag "
              f"{limit['drag']:.1f} N against the {limit['friction']:.1f} N its feet hold;"
              f" uwrctl info ROBOT --water seawater --current V)", file=sys.stderr)
    if scenario.density > 0:
        from ..scenario.robot_walk import ballast_for

        missing = ballast_for(outcome.run.robot, scenario.density, share=0.0)
        if missing > 0:  # its collision shapes displace more water than its mass
            print(f"uwrctl: warning: robot '{scenario.robot}' floats in this water (it "
                  f"displaces {missing:.3g} kg more than its mass): its feet cannot carry it; "
                  f"give --ballast auto (docs/robots.md)", file=sys.stderr)
    clearance = m.get("clearance")
    from ..results.robot_walk import laws_summary

    print(f"{scenario.name}: {laws_summary(scenario, outcome.run.legs)}, {scenario.gait} gait, "
          f"{scenario.speed:g} m/s at {scenario.direction_deg:g} deg, {scenario.terrain}, "
          f"current {list(scenario.current)} m/s")
    print(f"  ran {outcome.run.ended_at:.2f} of {scenario.duration:g} s ({outcome.run.stop}),"
          f" {m['real_time_factor']:.1f}x real time ({m['engine']} engine)")
    print(f"  distance {_number(m['distance'], '.3f')} m of "
          f"{_number(m['commanded_distance'], '.3f')} m commanded "
          f"({_share(m)}), lateral drift "
          f"{_number(m['lateral_drift'], '.3f')} m, heading drift "
          f"{_number(m['heading_drift_deg'], '.2f')} deg, slip per stance "
          f"{1000 * (m['slip_mean'] or 0):.1f} mm mean")
    downstream = m.get("current_drift_max")
    print(f"  drift {_number(m.get('drift'), '.3f')} m at most (limit "
          f"{_number(m.get('drift_limit'), '.3f')} m)"
          + ("" if downstream is None else f", downstream {downstream:.3f} m at most")
          + f", heading drift {_number(m.get('heading_drift_max_deg'), '.2f')} deg at most")
    acts = m.get("actuators") or {}
    if acts.get("legs"):
        print(f"  torque at every {1000 * acts['dt']:g} ms tick: worst 1 s window "
              f"{acts['worst_window_max']:.0f} N m/s (leg {acts['worst_window_leg']}), "
              f"largest rate {acts['max_rate_max']:.3g} N m/s ({acts['max_rate_joint']}), "
              f"max |tau|/limit {acts['limit_ratio_max']:.2f} ({acts['limit_ratio_joint']})")
    delivered = m.get("delivered") or {}
    if delivered.get("legs"):
        print(f"  delivered by the drives: worst 1 s window {delivered['worst_window_max']:.0f} "
              f"N m/s (leg {delivered['worst_window_leg']}), largest rate "
              f"{delivered['max_rate_max']:.3g} N m/s ({delivered['max_rate_joint']})")
    print(f"  max roll {_number(m['max_roll_deg'], '.2f')} deg, max pitch "
          f"{_number(m['max_pitch_deg'], '.2f')} deg, body height error "
          f"{_number(m['height_error_max'], '.1f', 1000)} mm")
    if clearance is not None:
        pair = clearance["clearance_pair"]
        print(f"  leg clearance min {1000 * clearance['clearance_min']:.1f} mm at "
              f"{clearance['clearance_time']:.2f} s ({pair['link_a']} ({pair['leg_a']}) - "
              f"{pair['link_b']} ({pair['leg_b']}))")
    print("  margins " + ", ".join(f"{k} {v:.3f}" for k, v in m["margin"].items()))
    verdict = "met" if outcome.success else "missed: " + ", ".join(map(str, outcome.reasons))
    print(f"  targets {verdict}")
    print(f"  wrote {files['manifest'].parent}")
    return 0 if outcome.success else 1


def _share(m: dict) -> str:
    """The distance's share of the command, or why it is not judged (a ~0 m command)."""
    if m.get("distance_judged", True):
        return f"{_number(m['distance_ratio'], '.1f', 100)} %"
    return f"share {m['distance_note']}"


def _number(value: float | None, spec: str, scale: float = 1.0) -> str:
    """A metric for the summary line; "n/a" where the walk did not define it (no step)."""
    return "n/a" if value is None else format(scale * value, spec)
