"""The ``uwrctl`` subcommands that run simulations: run, compare, view, bench, demo.

They only call the public API (scenarios, simulator, outputs, viewer, bench).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..control import CONTROLLERS
from ..exceptions import ScenarioError
from ..legs.leg import Leg
from ..results import folders as outputs
from ..scenario.spec import Scenario, load_scenario, run_scenario
from ..sim.result import SimulationResult
from ..sim.simulator import SimulationSettings
from . import guards, robot_view
from .gains import add_gains_options, apply_gains_options
from .hardware import add_hardware_options, apply_hardware_options
from .legs import add_leg_options, leg_given, resolve_leg
from .open_loop import add_open_loop_options, open_loop_controller
from .plant import add_plant_options, apply_plant_options
from .progress import Phases, ProgressBar, add_progress_option
from .usage import UsageError
from .walking import add_gait_options, apply_gait_options
from .water import add_water_options, apply_water_options

__all__ = [
    "add_bench_arguments", "add_compare_arguments", "add_demo_arguments", "add_run_arguments",
    "add_scenario_arguments", "add_view_arguments", "bench_command", "compare_command",
    "demo_command", "run_command", "scenario_command", "view_command",
    "add_scenario_source", "scenario_from_args", "apply_run_settings",
]


# ---------------------------------------------------------------------- scenario selection
def _add_scenario_source(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", nargs="?", metavar="SCENARIO",
                        help="paper-4.1, paper-4.2, paper-4.3 or a scenario TOML file "
                        "(default with a leg, --leg/--urdf/--robot: the generic scenario)")
    add_leg_options(parser)
    parser.add_argument("--controller", choices=sorted(CONTROLLERS),
                        help="controller (default: the scenario's)")
    parser.add_argument("--duration", type=float, metavar="S", help="simulated time [s]")
    parser.add_argument("--dt", type=float, metavar="S", help="control period [s]")
    parser.add_argument("--switching", choices=["sign", "tanh", "sat"],
                        help="switching function (default: the scenario's)")
    parser.add_argument("--boundary-width", type=float, metavar="W",
                        help="width of the tanh/sat boundary layer")
    generic = parser.add_argument_group(
        "generic scenario (with a leg and no SCENARIO; docs/legs.md)")
    generic.add_argument("--fault-time", type=float, metavar="S",
                         help="fault onset [s] (default: half the duration)")
    generic.add_argument("--effectiveness", type=float, metavar="RHO",
                         help="actuator effectiveness after the fault (default 0.6)")
    generic.add_argument("--bias-fraction", type=float, metavar="F",
                         help="fault bias as a fraction of each joint's gravity torque "
                         "(default 0.2)")
    generic.add_argument("--disturbance", type=float, metavar="F",
                         help="the paper's proportional disturbance fraction (default 0.05)")


def _scenario_from(args: argparse.Namespace) -> Scenario:
    leg = resolve_leg(args) if leg_given(args) else None
    if leg is None:
        if args.scenario is None:
            raise ScenarioError("give a SCENARIO (paper-4.1, paper-4.2, paper-4.3 or a TOML "
                                "file), or a leg: --leg LEG, --urdf PATH or --robot NAME")
        _no_generic_flags(args)
        return load_scenario(args.scenario)
    from ..scenario.spec import generic_scenario

    overrides = {key: value for key, value in (
        ("fault_time", args.fault_time), ("effectiveness", args.effectiveness),
        ("bias_fraction", args.bias_fraction), ("disturbance_fraction", args.disturbance),
        ("duration", args.duration), ("dt", args.dt)) if value is not None}
    if args.scenario is None:
        scenario = generic_scenario(leg, **overrides)
        _say_generic_limits(scenario, leg)
        return scenario
    _no_generic_flags(args)
    # A user scenario file on a user leg: the file's settings, this leg.
    scenario = load_scenario(args.scenario)
    return dataclasses.replace(scenario, leg=leg)


def _say_generic_limits(scenario: Scenario, leg: Leg) -> None:
    """Before the run: a shrunk default fault, and joints whose effort cannot follow."""
    from ..scenario.generic import effort_shortfalls

    for note in scenario.description.split("; ")[1:]:
        print(f"uwrctl: note: {note}", file=sys.stderr)
    fault = scenario.faults[0]
    fraction = getattr(scenario.disturbance, "fraction", 0.0)
    for line in effort_shortfalls(leg, scenario.reference, scenario.settings.duration,
                                  fault.effectiveness, np.asarray(fault.bias, dtype=float),
                                  fraction):
        print(f"uwrctl: warning: {line}", file=sys.stderr)


def _with_generic_defaults(args: argparse.Namespace, **values: Any) -> argparse.Namespace:
    """``args`` with the generic-scenario options a command does not offer left unset."""
    merged = {key: None for key in ("fault_time", "effectiveness", "bias_fraction",
                                    "disturbance", "duration", "dt")}
    return argparse.Namespace(**(merged | vars(args) | values))


def _no_generic_flags(args: argparse.Namespace) -> None:
    given = [flag for flag, value in (
        ("--fault-time", args.fault_time), ("--effectiveness", args.effectiveness),
        ("--bias-fraction", args.bias_fraction), ("--disturbance", args.disturbance))
        if value is not None]
    if given:
        raise ScenarioError(f"{', '.join(given)} shape the generic scenario (a leg without "
                            f"SCENARIO); edit the scenario file instead (uwrctl "
                            f"scenario ... writes one)")


def _settings(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    if args.switching is not None or args.boundary_width is not None:
        scenario = dataclasses.replace(
            scenario, switching=args.switching or scenario.switching,
            boundary_width=scenario.boundary_width if args.boundary_width is None
            else args.boundary_width)
    if args.duration is None and args.dt is None:
        return scenario
    settings = SimulationSettings(
        duration=scenario.settings.duration if args.duration is None else args.duration,
        dt=scenario.settings.dt if args.dt is None else args.dt,
        substeps=scenario.settings.substeps, saturate=scenario.settings.saturate,
    )
    return dataclasses.replace(scenario, settings=settings)


# ---------------------------------------------------------------------- run
#: Exit status of ``uwrctl run`` when the run ended early: the controller lost the envelope
#: (``tracking_lost``) or the plant diverged. Its outputs are still written.
EXIT_TRACKING_LOST = 1


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl run``."""
    _add_scenario_source(parser)
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder (default results/<scenario>-<controller>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--view", action="store_true",
                        help="replay the run live in meshcat (browser) when done")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument("--bag", action="store_true",
                        help="also write run.mcap, a ROS 2 bag (MCAP) of the joint states, "
                        "references, envelopes and contact forces (docs/hardware.md; needs "
                        "uwrctl_pin[bag])")
    add_plant_options(parser)
    add_gait_options(parser)
    add_gains_options(parser)
    add_water_options(parser)
    add_hardware_options(parser)
    add_open_loop_options(parser)
    add_progress_option(parser)


def _actuator_line(m: dict[str, Any]) -> str:
    """The actuator-facing metrics of a run, one line (docs/hardware-legs.md)."""
    ratios = ", ".join(f"{x:.3g}" for x in m["tau_limit_ratio"])
    line = (f"  actuators: worst 1 s window = {m['chattering_worst_1s']:.4g} N m/s, max rate "
            f"= {m['max_torque_rate']:.4g} N m/s, max |tau| / limit = [{ratios}]")
    if "delivered_chattering_worst_1s" in m:
        line += (f"; delivered: worst 1 s window = {m['delivered_chattering_worst_1s']:.4g} "
                 f"N m/s, max rate = {m['delivered_max_torque_rate']:.4g} N m/s")
    return line


def run_command(args: argparse.Namespace) -> int:
    """Run one scenario; write manifest.json, metrics.json, trajectory.npz and figures."""
    phase = Phases(args.progress)
    if args.bag:  # before any work: a missing extra is one line, nothing run or written
        from ..extras import Extra, require

        require(Extra.BAG)
    phase("load")
    scenario = _settings(_scenario_from(args), args)
    scenario = apply_plant_options(args, scenario)
    scenario = apply_gait_options(args, scenario)
    scenario = apply_gains_options(args, scenario)
    scenario = apply_water_options(args, scenario)
    scenario = apply_hardware_options(args, scenario)
    open_loop = open_loop_controller(args, scenario)
    controller = open_loop.name if open_loop else (args.controller or scenario.controller)
    out = Path(args.out or Path("results") / outputs.safe_name(f"{scenario.name}-{controller}"))
    outputs.check_output_folder(out)  # before the run: never replaced with the user's files
    progress = ProgressBar(f"{scenario.name} {controller}", args.quiet)
    phase(f"simulate {controller}")
    result = run_scenario(scenario, controller=open_loop or controller,
                          progress=phase.fractions(progress))
    paths = outputs.write_run(result, out, figures=not args.no_figures, phase=phase,
                              also=_bag_writer(result, phase) if args.bag else None)
    m = result.metrics
    status = "completed" if m["completed"] else "TRACKING LOST"
    print(f"{scenario.name} / {controller} on {result.info['leg']} (p = {result.p}): {status}; "
          f"E1 = {m['E1']:.4g}, E2 = {m['E2']:.4g}, T0 = {m['T0']:.4g} s, "
          f"min margin = {m['min_margin']:.3g}, max |tau| = {m['max_abs_tau']:.4g} N m, "
          f"{m['time_per_step'] * 1e6:.1f} us/step")
    print(_actuator_line(m))
    if m.get("window_note"):
        print(f"  note: {m['window_note']}")
    print(f"  wrote {', '.join(str(p) for p in paths.values())}")
    if not args.no_figures and not outputs.plots_available():
        print(f"  note: figures {outputs.FIGURES_SKIPPED}")
    phase("done")
    if args.view:
        _serve(result)
    # Scripts and CI read the status (docs/errors.md): the outputs are written either way.
    return 0 if m["completed"] else EXIT_TRACKING_LOST


def _bag_writer(result: SimulationResult, phase: Callable[[str], None]
                ) -> Callable[[Path], dict[str, str]]:
    """``write_run``'s hook writing the run's ROS 2 bag into the folder being staged."""
    def bag(stage: Path) -> dict[str, str]:
        from ..results.bag import BAG_RUN, write_bag

        phase("bag")
        write_bag(result, stage / BAG_RUN)
        return {"bag": BAG_RUN}

    return bag


def _serve(result: SimulationResult, fps: float = 30.0) -> None:
    """Replay a run in a live meshcat view, over and over, until Ctrl-C (exit 130)."""
    from ..viewer import LegViewer

    guards.check_replay(result, fps)
    viewer = LegViewer(result.leg)
    print(f"meshcat: {viewer.url} (the run replays in sim time; Ctrl-C to stop)", flush=True)
    try:
        while True:
            viewer.animate(result, fps=fps)
            time.sleep(1.0)
    finally:  # Ctrl-C ends the replay like any command: one line, exit 130
        viewer.close()


# ---------------------------------------------------------------------- scenario
def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl scenario``."""
    _add_scenario_source(parser)
    parser.add_argument("--out", metavar="FILE", help="write the TOML here (default stdout)")


def scenario_command(args: argparse.Namespace) -> int:
    """Write a scenario (e.g. the generic one for a URDF) as TOML, to edit and run."""
    if args.lock:
        raise UsageError("--lock does not apply to 'uwrctl scenario': a scenario's [leg] "
                         "table has no locked positions (the written file would lock at "
                         "neutral); use it with run, view or info")
    scenario = _settings(_scenario_from(args), args)
    if args.controller:
        scenario = dataclasses.replace(scenario, controller=args.controller)
    text = scenario.to_toml()
    if args.out:
        with outputs.atomic_path(args.out) as tmp:
            tmp.write_text(text, encoding="utf-8")
        print(f"wrote {args.out}; run it with: uwrctl run {args.out}")
    else:
        print(text, end="")
    return 0


# ---------------------------------------------------------------------- compare
def add_compare_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl compare``."""
    parser.add_argument("scenario", metavar="SCENARIO", help="e.g. paper-4.3")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder (default results/<scenario>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    add_plant_options(parser)
    add_progress_option(parser)


def compare_command(args: argparse.Namespace) -> int:
    """Run all four controllers; print Table 2 beside the paper's; write table2.json/.md."""
    phase = Phases(getattr(args, "progress", False))
    phase("load")
    scenario = apply_plant_options(args, load_scenario(args.scenario))
    out = Path(args.out or Path("results") / outputs.safe_name(scenario.name))
    outputs.check_output_folder(out, markers=("table2.json",))  # before the runs

    def progress(name: str) -> Callable[[float], None]:
        phase(f"simulate {name}")
        return phase.fractions(ProgressBar(f"{scenario.name} {name}", args.quiet))

    results = outputs.compare_controllers(scenario, progress=progress)
    definition = results["nonsingular"].metrics["window"]["definition"]
    table = outputs.table2_markdown(results, definition)
    # The comparison folder is written as a whole too (its four run folders and the table).
    with outputs.staged_folder(out, markers=("table2.json",)) as stage:
        for name, result in results.items():
            outputs.write_run(result, stage / name, figures=not args.no_figures, phase=phase)
        outputs.write_json(
            {name: {key: r.metrics[key] for key in ("E1", "E2", "T0")}
             for name, r in results.items()}
            | {"window": results["nonsingular"].metrics["window"],
               "paper": outputs.PAPER_TABLE2},
            stage / "table2.json",
        )
        with outputs.atomic_path(stage / "table2.md") as tmp:
            tmp.write_text(f"# Table 2 — {scenario.name}\n\n{table}", encoding="utf-8")
        phase("replace")
    print(table, end="")
    print(f"wrote {out / 'table2.json'}, {out / 'table2.md'} and one folder per controller")
    phase("done")
    return 0


# ---------------------------------------------------------------------- view
def add_view_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl view``."""
    parser.add_argument("source", nargs="?", metavar="RESULT_DIR|SCENARIO|ROBOT",
                        help="a folder written by 'uwrctl run', or a scenario to run first "
                        "(default with a leg: the generic scenario on it); or a whole robot "
                        "(a bundled one such as crab-robot, or a *_robot.urdf file) to show "
                        "at rest on --terrain with its foot forces")
    parser.add_argument("--html", metavar="FILE", help="write a self-contained HTML replay")
    parser.add_argument("--fps", type=float, default=30.0, help="replay frame rate")
    parser.add_argument("--controller", choices=sorted(CONTROLLERS))
    add_leg_options(parser)
    robot_view.add_robot_view_options(parser)


def _result_from_dir(run_dir: Path, leg: Leg | None = None) -> SimulationResult:
    return outputs.read_result(run_dir, leg=leg)


def view_command(args: argparse.Namespace) -> int:
    """Show a run live in meshcat, or write its HTML replay (a whole robot: robot_view)."""
    from ..viewer import export_replay

    if robot_view.names_a_robot(args.source):
        return robot_view.robot_view_command(args)
    robot_view.leg_view_refusals(args)
    if args.source is not None and Path(args.source).is_dir():
        leg = resolve_leg(args) if leg_given(args) else None
        result = _result_from_dir(Path(args.source), leg)
    else:
        scenario = _scenario_from(_with_generic_defaults(args, scenario=args.source))
        result = run_scenario(scenario, controller=args.controller)
    guards.check_replay(result, args.fps)
    if args.html:
        path = export_replay(result, args.html, fps=args.fps, leg=result.leg)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        return 0
    _serve(result, fps=args.fps)
    return 0


# ---------------------------------------------------------------------- bench
def add_bench_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl bench``."""
    parser.add_argument("--json", metavar="FILE", help="write the measurements as JSON")
    parser.add_argument("--repeat", type=int, default=7, help="repetitions (median)")
    parser.add_argument("--quick", action="store_true", help="fewer iterations")
    parser.add_argument("--only", choices=("all", "legs", "latency", "paper", "water",
                                           "engine", "realtime"),
                        default="all", help="measure one part: per-leg table, tick latency, "
                        "paper-4.1 run, water plant step, compiled engine against Python, "
                        "the 1 kHz real-time loop (docs/realtime.md)")
    parser.add_argument("--seconds", type=float, default=5.0,
                        help="real-time loop: seconds of 1 kHz ticks per case (default 5)")
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="real-time loop: N processes spinning beside it, killed after")
    parser.add_argument("--fifo", type=int, default=None, metavar="PRIORITY",
                        help="real-time loop: run it under SCHED_FIFO at this priority "
                        "(needs the privilege; refused: measured under the default policy)")


def bench_command(args: argparse.Namespace) -> int:
    """Benchmark the Pinocchio terms, the controllers and the closed-loop step."""
    from ..bench.suite import format_table, run_benchmarks

    guards.check_bench_repeat(args.repeat)
    guards.check_bench_realtime(args.seconds, args.busy, args.fifo)
    report = run_benchmarks(repeat=args.repeat, quick=args.quick, only=args.only,
                            realtime={"seconds": args.seconds, "busy": args.busy,
                                      "fifo": args.fifo})
    print(format_table(report))
    if args.json:
        outputs.write_json(report, args.json)
        print(f"wrote {args.json}")
    return 0


# ---------------------------------------------------------------------- demo
def add_demo_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``uwrctl demo``."""
    parser.add_argument("--out", metavar="DIR", default="results")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--no-html", action="store_true", help="skip the HTML replay")


def demo_command(args: argparse.Namespace) -> int:
    """The paper's runs: Sect. 4.1 with both PPTSMC, Table 2, and an HTML replay."""
    out = Path(args.out)
    scenario = load_scenario("paper-4.1")
    print(scenario.build_leg().summary())
    replay_source: SimulationResult | None = None
    for controller in ("nonsingular", "integral"):
        result = run_scenario(scenario, controller=controller,
                              progress=ProgressBar(f"paper-4.1 {controller}", args.quiet))
        outputs.write_run(result, out / f"paper-4.1-{controller}")
        m = result.metrics
        print(f"paper-4.1 {controller}: bound kept = {not m['bound_violated']}, "
              f"E1 = {m['E1']:.4g}, max ||e|| after 3 s = "
              f"{np.max(np.abs(result.e[result.t >= 3.0]).sum(axis=1)):.3g} rad, "
              f"figures in {out / f'paper-4.1-{controller}'}")
        replay_source = replay_source or result
    compare_command(argparse.Namespace(scenario="paper-4.3", out=str(out / "paper-4.3"),
                                       quiet=args.quiet, no_figures=False))
    walk = run_scenario("crab-walk", progress=ProgressBar("crab-walk integral", args.quiet))
    outputs.write_run(walk, out / "crab-walk-integral")
    outputs.write_run(run_scenario("paper-4.3-water", progress=ProgressBar(  # docs/underwater.md
        "paper-4.3-water nonsingular", args.quiet)), out / "paper-4.3-water-nonsingular")
    from .robot_walk import add_walk_arguments, walk_command  # docs/crab-robot.md

    # `uwrctl walk crab-robot-rough --duration 10 ...`, through its own parser (its defaults)
    walk_parser = argparse.ArgumentParser(prog="uwrctl walk")
    add_walk_arguments(walk_parser)
    walk_command(walk_parser.parse_args(
        ["crab-robot-rough", "--duration", "10", "--out", str(out / "crab-robot-rough")]
        + (["--no-replay"] if args.no_html else [])))
    if not args.no_html and replay_source is not None:
        from ..viewer import export_replay

        path = export_replay(replay_source, out / "paper-4.1.html")
        print(f"HTML replay: {path} ({path.stat().st_size / 1e6:.2f} MB); open it in a browser")
    print(f"figures: {out}/paper-4.1-*/errors.png, torques.png; {out}/paper-4.3/table2.md; "
          f"{out}/crab-walk-integral/foot_path.png, contact_force.png; "
          f"{out}/crab-robot-rough/replay.html, walk.png")
    return 0


# ---------------------------------------------------------------------- seams for other commands
#: Adds SCENARIO | --urdf | --robot and the run settings to a parser (as ``uwrctl run``).
add_scenario_source = _add_scenario_source
#: The scenario those options describe, with --duration/--dt/--switching applied.
scenario_from_args = _scenario_from
#: --duration, --dt, --switching and --boundary-width applied to a scenario.
apply_run_settings = _settings
