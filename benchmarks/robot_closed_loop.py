"""The crab robot under six leg controllers: how fast a run goes, compiled and in Python.

Run: python benchmarks/robot_closed_loop.py [--duration 10] [--controller nonsingular]
     [--current 0.3] [--rms 0.03] [--walk crab-robot-rough] [--engine both]

Standing: the whole-robot plant (:class:`uwrctl_pin.plants.robot_plant.RobotPlant`: free
flyer, seawater with a current, six feet on a seeded rough seabed, RK4) under one
controller per leg (:func:`uwrctl_pin.locomotion.loop.simulate_robot`), each on its own
fixed-base :class:`~uwrctl_pin.legs.leg.Leg` (``robot.leg(name)``, the model (1) of the
paper's controllers) with its own envelope a(t) = 0.3 e^-t + 0.03 and the crab robot's gains
(:data:`uwrctl_pin.scenario.robot_walk.ROBOT_GAINS`), holding the standing posture
(:class:`~uwrctl_pin.locomotion.hold.HoldPlan`, with the stance feed-forward): exactly one
``update`` per leg per 1 ms tick.

Walking: a bundled walk (default ``crab-robot-rough``: tripod, sideways at 0.1 m/s, rough
seabed, 0.3 m/s cross-current, the online landing correction) of the same duration through
``run_robot_walk``.

Each case runs on both engines (``engine="python"``, the reference loop, and
``engine="compiled"``, :mod:`uwrctl_pin.sim.robot_engine`) in this one process after a
short warm-up (numba's first calls); printed: the loop's CPU time, the real-time factor
(simulated / CPU time, one core), the compiled engine's speed-up, the largest relative
difference of the logs (q, v, torques, foot forces; round-off of the controllers' model
terms amplified by the loop, see tests/test_robot_engine.py) and whether every leg kept
its envelope. This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse

import numpy as np

from uwrctl_pin.control import CONTROLLERS
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import RoughSeabed
from uwrctl_pin.effects.water.medium import ConstantCurrent, Water
from uwrctl_pin.locomotion.hold import HoldPlan, standing_on_terrain
from uwrctl_pin.locomotion.loop import Feedforward, RobotRun, simulate_robot
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot.bundled import crab_robot
from uwrctl_pin.scenario.robot_walk import ROBOT_GAINS, load_robot_scenario, run_robot_walk

ENGINES = ("python", "compiled")
LOGS = ("q", "v", "tau_command", "tau", "foot_force")


def _gap(a: RobotRun, b: RobotRun) -> float:
    """The largest relative difference of the logs (each against its largest magnitude)."""
    worst = 0.0
    for name in LOGS:
        x, y = getattr(a, name), getattr(b, name)
        if x.shape != y.shape:
            return float("inf")
        scale = float(np.max(np.abs(x)))
        if scale > 0:
            worst = max(worst, float(np.max(np.abs(x - y))) / scale)
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(prog="python benchmarks/robot_closed_loop.py")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--controller", default="nonsingular", choices=list(CONTROLLERS))
    parser.add_argument("--current", type=float, default=0.3, help="cross-current [m/s]")
    parser.add_argument("--rms", type=float, default=0.03, help="seabed RMS height [m]")
    parser.add_argument("--no-feedforward", action="store_true",
                        help="the laws alone (no stance torques of the plan)")
    parser.add_argument("--walk", default="crab-robot-rough",
                        help="the bundled walk of the walking case ('none': skip it)")
    parser.add_argument("--engine", default="both", choices=("both",) + ENGINES)
    args = parser.parse_args()
    engines = ENGINES if args.engine == "both" else (args.engine,)

    robot = crab_robot()
    terrain = RoughSeabed(rms=args.rms, correlation_length=0.3, seed=1, extent=4.0,
                          resolution=0.05)
    water = Water(density=1025.0, current=ConstantCurrent((0.0, args.current, 0.0)))
    law = CONTROLLERS[args.controller]

    def stand(duration: float, engine: str) -> RobotRun:
        plant = RobotPlant.from_robot(robot, terrain=terrain, water=water)
        q0 = standing_on_terrain(robot, terrain)
        plan = HoldPlan(robot, q0, buoyancy=plant.buoyancy(q0))
        controllers = {name: law(robot.leg(name),
                                 performance=ExponentialPerformance(0.3, 1.0, 0.03),
                                 **ROBOT_GAINS[args.controller]) for name in robot.legs}
        return simulate_robot(robot, plan, controllers, plant, duration, dt=args.dt,
                              feedforward=Feedforward.NONE if args.no_feedforward
                              else Feedforward.PLANNED, engine=engine)

    # (case, its warm-up's duration: a walk's plan needs more than its settling time)
    cases = {"standing": (stand, min(0.05, args.duration))}
    if args.walk != "none":
        scenario = load_robot_scenario(args.walk).replace(
            controller=args.controller, dt=args.dt,
            feedforward="none" if args.no_feedforward else "planned")

        def walk(duration: float, engine: str) -> RobotRun:
            return run_robot_walk(scenario.replace(duration=duration), clearance_every=0,
                                  engine=engine).run

        cases[f"walking ({args.walk})"] = (walk, min(args.duration, scenario.settle + 0.2))

    print(f"crab robot, six {args.controller} controllers, dt {args.dt:g} s, "
          f"{args.duration:g} s runs; standing: seawater with a {args.current:g} m/s current, "
          f"rough seabed RMS {args.rms:g} m")
    print(f"{'case':34s} {'engine':9s} {'CPU [s]':>8s} {'real time':>10s} {'speed-up':>9s} "
          f"{'max rel. diff':>14s}  envelopes kept")
    kept = True
    for label, (run_case, warm_up) in cases.items():
        runs: dict[str, RobotRun] = {}
        for engine in engines:
            run_case(warm_up, engine)  # numba's first calls
            runs[engine] = run_case(args.duration, engine)
        for engine, run in runs.items():
            cpu = run.info["cpu_seconds"]
            speed = (runs["python"].info["cpu_seconds"] / cpu
                     if engine == "compiled" and "python" in runs else None)
            gap = _gap(runs["python"], run) if speed is not None else None
            print(f"{label:34s} {run.info['engine']:9s} {cpu:8.3f} "
                  f"{run.ended_at / cpu:9.2f}x "
                  + (f"{speed:8.2f}x {gap:14.3g}" if speed is not None else f"{'':9s} {'':14s}")
                  + f"  {run.kept} ({run.stop}; smallest margin "
                  f"{min(run.margin.values()):.3f})")
            kept = kept and run.kept
    return 0 if kept else 1


if __name__ == "__main__":
    raise SystemExit(main())
