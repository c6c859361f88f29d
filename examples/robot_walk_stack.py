"""A walk's six controllers in your robot stack's loop, at 1 kHz against the wall clock.

Run: python examples/robot_walk_stack.py [--duration S] [--scenario NAME]
(exit status 0 when every leg kept its envelope, 1 when one did not)

The crab's walk (a bundled scenario, every default derived: docs/robots.md) is prepared
as the simulator would run it; each leg's law, tracking the plan's joint reference with
the plan's feed-forward, sits behind a JointEffortController (uwrctl_pin.adapters.walk),
and a RealtimeLoop calls the six once a millisecond. The "robot" is the whole-robot
RobotPlant; on hardware, replace `read_state` and `write_command` with your drivers (and
clip to your actuators' limits as here). A tick the loop could not start on time is
skipped, as a real loop must: the plant then integrates the late command over the tick
(tests/test_walk_hosting.py runs the same host on a simulated clock, bit for bit the
simulator's run).
"""

import argparse
import sys

import numpy as np

import uwrctl_pin as u
from uwrctl_pin.adapters import RealtimeLoop, walk_controllers


def main(argv: list[str]) -> float:
    """Walk for --duration s of wall clock; return the largest |e|/a(t) seen."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--scenario", default="crab-robot-walk")
    args = parser.parse_args(argv)
    # landing = false: the online footholds need the body's measured pose (an estimator)
    walk = u.scenario.load_robot_scenario(args.scenario).replace(duration=args.duration,
                                                                 landing=False)
    setup = u.scenario.prepare_walk(walk, clearance_every=0)
    robot, plant, plan, dt = setup.robot, setup.plant, setup.plan, setup.scenario.dt
    hosted = walk_controllers(setup)
    plant.reset(0.0, plan.initial_configuration(), np.zeros(robot.nv))
    limits = robot.effort_limits()
    command = np.zeros(len(robot.joint_names))
    worst = [0.0]
    now = [0.0]  # the time of the plant's state: after the last tick's step

    def read_state(t, position, velocity):  # your encoders
        np.take(plant.q, plant.actuated_q, out=position)
        np.take(plant.v, plant.actuated_v, out=velocity)

    def write_command(t, effort):  # your drives
        np.clip(effort, -limits, limits, out=command)
        plant.step(t, command, dt)
        now[0] = t + dt

    loop = RealtimeLoop(list(hosted.values()), robot.joint_names, dt,
                        read_state=read_state, write_command=write_command)
    ticks = int(round(args.duration / dt))
    try:
        for _ in range(ticks // 100):  # in blocks, to watch the envelopes between them
            loop.run(100)
            for name, host in hosted.items():
                law = host.controller
                q = plant.q[plant.actuated_q][robot.robot_leg(name).joint_slice]
                q_d = plan.references[name].evaluate(now[0])[0]
                a = law.performance.evaluate(now[0], len(q))[0]
                worst[0] = max(worst[0], float(np.max(np.abs(q - q_d) / a)))
    except u.exceptions.BoundViolationError as exc:
        print(f"stopping: {exc}")
        sys.exit(1)
    summary = loop.summary()
    print(f"{len(hosted)} legs, {summary['joints']} joints, {summary['ticks']} ticks at "
          f"{1e3 * dt:g} ms; compute p50 {summary['compute']['p50_us']:.0f} us, "
          f"p99 {summary['compute']['p99_us']:.0f} us; overruns {summary['overruns']}, "
          f"missed {summary['missed']}")
    print(f"body moved {np.linalg.norm(plant.q[:2]):.3f} m; largest |e|/a(t) {worst[0]:.3f}")
    return worst[0]


if __name__ == "__main__":
    sys.exit(0 if main(sys.argv[1:]) < 1.0 else 1)
