"""The crab robot standing in seawater under six leg controllers: how fast a 10 s run goes.

Run: python benchmarks/robot_closed_loop.py [--duration 10] [--controller nonsingular]
     [--current 0.3] [--rms 0.02]

The whole-robot plant (:class:`uwrctl_pin.plants.robot_plant.RobotPlant`: free flyer,
seawater with a current, six feet on a seeded rough seabed, RK4) under one controller per
leg, each on its own fixed-base :class:`~uwrctl_pin.legs.leg.Leg` (``robot.leg(name)``, the
model of (1) the paper's controllers use) with its own envelope, holding the standing
posture: exactly one ``update`` per leg per 1 ms tick. The IT2FNN of each leg is what
learns what its fixed-base model misses (the body's motion, the water, the ground).

Prints the CPU time of the run, the real-time factor (simulated / CPU time, on one core),
the share of the plant and of the controllers, and whether every leg kept its envelope.
This is a benchmark, not a test; issue 24 builds the walking loop (``simulate_robot``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uwrctl_pin.control import make_controller
from uwrctl_pin.effects.terrain import RoughSeabed
from uwrctl_pin.effects.water.medium import ConstantCurrent, Water
from uwrctl_pin.exceptions import BoundViolationError
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot.bundled import crab_robot


def main() -> int:
    parser = argparse.ArgumentParser(prog="python benchmarks/robot_closed_loop.py")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--controller", default="nonsingular")
    parser.add_argument("--current", type=float, default=0.3, help="cross-current [m/s]")
    parser.add_argument("--rms", type=float, default=0.02, help="seabed RMS height [m]")
    parser.add_argument("--feedforward", action="store_true",
                        help="add each leg's static stance torque (robot.stance_torques, with "
                        "the water's buoyancy) to its controller's output")
    args = parser.parse_args()

    robot = crab_robot()
    terrain = RoughSeabed(rms=args.rms, correlation_length=0.3, seed=1, extent=4.0,
                          resolution=0.05)
    water = Water(density=1025.0, current=ConstantCurrent((0.0, args.current, 0.0)))
    plant = RobotPlant.from_robot(robot, terrain=terrain, water=water)
    q0 = robot.standing_configuration()
    feet = [robot.legs[n].foot for n in robot.legs]
    data = robot.model.createData()
    import pinocchio as pin

    pin.framesForwardKinematics(robot.model, data, q0)
    lift = max(float(terrain.height(*data.oMf[robot.model.getFrameId(f)].translation[:2]))
               - data.oMf[robot.model.getFrameId(f)].translation[2] + robot.foot_radius(n)
               for n, f in zip(robot.legs, feet, strict=True))
    q0[2] += lift + 1e-3  # every foot just above the seabed below it
    plant.reset(0.0, q0, np.zeros(robot.model.nv))

    legs = {name: robot.legs[name] for name in robot.legs}
    controllers = {name: make_controller(args.controller, robot.leg(name)) for name in legs}
    index = {name: leg.joint_index for name, leg in legs.items()}
    q_ref = {name: plant.joint_q[index[name]].copy() for name in legs}
    zero = {name: np.zeros(len(index[name])) for name in legs}
    for name, ctrl in controllers.items():
        ctrl.reset(0.0, q_ref[name], zero[name], q_ref[name], zero[name])
    steps = int(round(args.duration / args.dt))
    tau = np.zeros(len(plant.joint_q))
    feedforward = np.zeros(len(plant.joint_q))
    if args.feedforward:
        probe = RobotPlant.from_robot(robot, terrain=terrain, water=water)  # buoyancy at q0
        probe.reset(0.0, q0, np.zeros(robot.model.nv))
        probe.step(0.0, np.zeros(len(plant.joint_q)), 1e-9)
        buoyancy = probe.signals()["water_buoyancy"]
        stance, _ = robot.stance_torques(q0, generalized_force=buoyancy)
        feedforward[:] = stance
    plant_cpu = control_cpu = 0.0
    kept, ended = True, steps
    started = time.process_time()
    for n in range(steps):
        t = n * args.dt
        qj, vj = plant.joint_q, plant.joint_v
        c0 = time.process_time()
        try:
            for name, ctrl in controllers.items():
                i = index[name]
                tau[i] = ctrl.update(t, qj[i], vj[i], q_ref[name], zero[name], zero[name],
                                     args.dt) + feedforward[i]
        except BoundViolationError as exc:
            kept, ended = False, n
            print(f"leg {name} left its envelope at t = {t:.3f} s: {exc}")
            break
        c1 = time.process_time()
        if not plant.step(t, tau, args.dt):
            kept, ended = False, n
            print(f"the plant diverged at t = {t:.3f} s")
            break
        plant_cpu += time.process_time() - c1
        control_cpu += c1 - c0
    total = time.process_time() - started
    simulated = ended * args.dt
    print(f"crab robot, six {args.controller} controllers, seawater with a "
          f"{args.current:g} m/s current, rough seabed RMS {args.rms:g} m, dt {args.dt:g} s")
    print(f"simulated {simulated:.3g} s in {total:.3g} s of CPU: "
          f"{simulated / total:.2f}x real time on one core")
    print(f"  plant {1e6 * plant_cpu / max(ended, 1):.1f} us/tick, six controllers "
          f"{1e6 * control_cpu / max(ended, 1):.1f} us/tick, the rest "
          f"{1e6 * (total - plant_cpu - control_cpu) / max(ended, 1):.1f} us/tick")
    margins = {name: float(np.min(1.0 - np.abs(plant.joint_q[index[name]] - q_ref[name])
                                  / ctrl.performance.evaluate(simulated, len(q_ref[name]))))
               for name, ctrl in controllers.items()}
    body = plant.q[:3]
    print(f"every envelope kept: {kept}; margins at the end "
          + ", ".join(f"{k} {v:.3f}" for k, v in margins.items())
          + f"; body at {np.round(body, 4).tolist()} m")
    return 0 if kept else 1


if __name__ == "__main__":
    raise SystemExit(main())
