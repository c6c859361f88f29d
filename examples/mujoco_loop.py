"""A controller hosted by a plain MuJoCo stepping loop, through the adapter only.

Run: python examples/mujoco_loop.py [--duration S] [--controller NAME]
(exit status 0 when the envelope held, 1 when it did not)

MuJoCo loads the paper leg's URDF itself; the loop reads joint positions and velocities
from ``mjData``, hands them to :class:`uwrctl_pin.adapters.JointEffortController` by
interface name ("J1/position", ...), and writes the returned "J1/effort", ... into
``qfrc_applied`` before each ``mj_step``. Nothing else of uwrctl_pin is called in the loop.
"""

import argparse

import mujoco
import numpy as np

import uwrctl_pin as u
from uwrctl_pin.adapters import JointEffortController


def main(argv: list[str]) -> float:
    """Run the loop; return the largest |e|/a(t) seen (< 1: the envelope held)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time [s]")
    parser.add_argument("--controller", default="nonsingular",
                        choices=sorted(u.control.CONTROLLERS))
    args = parser.parse_args(argv)

    # The robot: MuJoCo's own reading of the URDF (inertias from <inertial>, visuals dropped).
    leg = u.paper_leg()
    model = mujoco.MjModel.from_xml_path(str(leg.source))
    model.opt.gravity[:] = leg.gravity  # the paper's g = 9.8
    period = 1e-3  # s: one controller update per MuJoCo step
    model.opt.timestep = period
    data = mujoco.MjData(model)
    joints = [model.joint(name) for name in leg.joint_names]

    # The controller, configured with the paper's Sect. 4.1 reference, envelope and gains.
    scenario = u.load_scenario("paper-4.1")
    controller = JointEffortController()
    controller.configure(leg, {
        "controller": args.controller, "reference": scenario.reference,
        "performance": scenario.performance, "gains": scenario.gains.get(args.controller, {}),
    })

    def read_state() -> dict[str, float]:
        state = {}
        for joint in joints:
            state[f"{joint.name}/position"] = float(data.qpos[joint.qposadr[0]])
            state[f"{joint.name}/velocity"] = float(data.qvel[joint.dofadr[0]])
        return state

    for joint, q in zip(joints, scenario.q0, strict=True):
        data.qpos[joint.qposadr[0]] = q
    mujoco.mj_forward(model, data)
    controller.activate(data.time, read_state())
    worst = 0.0
    for tick in range(int(round(args.duration / period))):
        time = tick * period
        try:
            commands = controller.update(time, period, read_state())
        except u.exceptions.BoundViolationError as exc:  # the envelope was lost: stop commanding
            print(f"stopping: {exc}")
            worst = max(worst, 1.0)
            break
        for joint in joints:
            data.qfrc_applied[joint.dofadr[0]] = commands[f"{joint.name}/effort"]
        mujoco.mj_step(model, data)
        # The run's own check, outside the controller: |e_i| / a_i(t) of (46).
        q_d, _, _ = scenario.reference.evaluate(data.time)
        q = np.array([data.qpos[joint.qposadr[0]] for joint in joints])
        worst = max(worst, float(np.max(np.abs(q - q_d) / scenario.performance(
            data.time, leg.p))))
    controller.deactivate()
    print(f"{args.controller} on MuJoCo ({leg.name}, {args.duration:g} s at 1 kHz): "
          f"largest |e|/a(t) = {worst:.3f}")
    return worst


if __name__ == "__main__":
    import sys

    # The example checks its own result: a lost envelope is a failure for the shell and CI.
    sys.exit(0 if main(sys.argv[1:]) < 1.0 else 1)
