"""Calling a controller from your own robot stack: one update per control period.

Run: python examples/robot_stack_loop.py [path/to/leg.urdf joint1,joint2,...]
(exit status 0 when the envelope held, 1 when it did not)

The "robot" here is a PinocchioPlant (RK4 on a copy of the leg); on hardware, replace
`read_state` and `send_torque` with your drivers. Only top-level names of uwrctl_pin are used.
"""

import sys

import numpy as np

import uwrctl_pin as u


def main(argv: list[str]) -> float:
    """Run 2 s of the loop; return the largest |e|/a(t) seen."""
    if len(argv) >= 2:
        leg = u.load_leg(argv[0], joints=argv[1])
    else:
        leg = u.example_robot_leg("solo12")  # solo12's front-left leg, p = 3
    period = 1e-3  # s, your control period
    controller = u.IntegralPPTSMC(
        leg,
        performance=u.ExponentialPerformance(b1=0.5, b2=2.0, b3=0.01),  # envelope a(t) [rad]
        switching="tanh", boundary_width=0.05,  # a boundary layer against chattering
        kappa2=30.0,  # any gain by name; validated
    )
    reference = u.SinusoidReference(amplitude=0.2, frequency=2.0, phase=0.0,
                                    offset=u.scenario.posture_of(leg), p=leg.p)

    robot = u.PinocchioPlant(leg.copy())  # stands in for the hardware
    robot.reset(0.0, reference.evaluate(0.0)[0] + 0.05, np.zeros(leg.p))

    def read_state():
        return robot.q.copy(), robot.v.copy()

    def send_torque(t, tau):
        robot.step(t, tau, period)

    q0, v0 = read_state()
    q_d, v_d, _ = reference.evaluate(0.0)
    controller.reset(0.0, q0, v0, q_d, v_d)  # checks |e(0)| < a(0) (Assumption 5)
    worst = 0.0
    for tick in range(2000):
        t = tick * period
        q_meas, v_meas = read_state()
        q_d, v_d, a_d = reference.evaluate(t)
        try:
            tau = controller.update(t, q_meas, v_meas, q_d, v_d, a_d, period)
        except u.exceptions.BoundViolationError as exc:  # the envelope was lost: stop safely
            print(f"stopping: {exc}")
            worst = max(worst, 1.0)
            break
        send_torque(t, tau)
        worst = max(worst, float(np.max(controller.diagnostics["error_ratio"])))
    print(f"{leg.name}: 2 s at 1 kHz, largest |e|/a(t) = {worst:.3f}, "
          f"Lambda_hat = {controller.state['Lambda_hat']:.3g}")
    return worst


if __name__ == "__main__":
    # The example checks its own result: a lost envelope is a failure for the shell and CI.
    sys.exit(0 if main(sys.argv[1:]) < 1.0 else 1)
