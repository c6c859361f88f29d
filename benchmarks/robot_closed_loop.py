"""The crab robot standing in seawater under six leg controllers: how fast a 10 s run goes.

Run: python benchmarks/robot_closed_loop.py [--duration 10] [--controller nonsingular]
     [--current 0.3] [--rms 0.03]

The whole-robot plant (:class:`uwrctl_pin.plants.robot_plant.RobotPlant`: free flyer,
seawater with a current, six feet on a seeded rough seabed, RK4) under one controller per
leg (:func:`uwrctl_pin.walking.robot_loop.simulate_robot`), each on its own fixed-base
:class:`~uwrctl_pin.legs.leg.Leg` (``robot.leg(name)``, the model (1) of the paper's
controllers) with its own envelope a(t) = 0.3 e^-t + 0.03 and the crab robot's gains
(:data:`uwrctl_pin.scenario.robot_walk.ROBOT_GAINS`), holding the standing posture
(:class:`~uwrctl_pin.walking.hold.HoldPlan`, with the stance feed-forward): exactly one
``update`` per leg per 1 ms tick.

Prints the CPU time of the run, the real-time factor (simulated / CPU time, on one core)
and whether every leg kept its envelope (each leg's smallest margin 1 - |e|/a).
This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse

from uwrctl_pin.control import CONTROLLERS
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import RoughSeabed
from uwrctl_pin.effects.water.medium import ConstantCurrent, Water
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot.bundled import crab_robot
from uwrctl_pin.scenario.robot_walk import ROBOT_GAINS
from uwrctl_pin.walking.hold import HoldPlan, standing_on_terrain
from uwrctl_pin.walking.robot_loop import Feedforward, simulate_robot


def main() -> int:
    parser = argparse.ArgumentParser(prog="python benchmarks/robot_closed_loop.py")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--controller", default="nonsingular", choices=list(CONTROLLERS))
    parser.add_argument("--current", type=float, default=0.3, help="cross-current [m/s]")
    parser.add_argument("--rms", type=float, default=0.03, help="seabed RMS height [m]")
    parser.add_argument("--no-feedforward", action="store_true",
                        help="the laws alone (no stance torques of the plan)")
    args = parser.parse_args()

    robot = crab_robot()
    terrain = RoughSeabed(rms=args.rms, correlation_length=0.3, seed=1, extent=4.0,
                          resolution=0.05)
    water = Water(density=1025.0, current=ConstantCurrent((0.0, args.current, 0.0)))
    plant = RobotPlant.from_robot(robot, terrain=terrain, water=water)
    q0 = standing_on_terrain(robot, terrain)
    plan = HoldPlan(robot, q0, buoyancy=plant.buoyancy(q0))
    law = CONTROLLERS[args.controller]
    controllers = {name: law(robot.leg(name), performance=ExponentialPerformance(0.3, 1.0, 0.03),
                             **ROBOT_GAINS[args.controller]) for name in robot.legs}
    simulate_robot(robot, plan, controllers, plant, 0.05, dt=args.dt)  # numba's first calls
    run = simulate_robot(robot, plan, controllers, plant, args.duration, dt=args.dt,
                         feedforward=Feedforward.NONE if args.no_feedforward
                         else Feedforward.PLANNED)
    cpu = run.info["cpu_seconds"]
    print(f"crab robot, six {args.controller} controllers, seawater with a "
          f"{args.current:g} m/s current, rough seabed RMS {args.rms:g} m, dt {args.dt:g} s")
    print(f"simulated {run.ended_at:.3g} s in {cpu:.3g} s of CPU: "
          f"{run.ended_at / cpu:.2f}x real time on one core ({run.stop})")
    print(f"every envelope kept: {run.kept}; smallest margins "
          + ", ".join(f"{k} {v:.3f}" for k, v in run.margin.items()))
    return 0 if run.kept else 1


if __name__ == "__main__":
    raise SystemExit(main())
