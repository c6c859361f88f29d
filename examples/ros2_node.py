"""A ROS 2 node hosting a controller through the same adapter (documented, not run here).

Run (in a sourced ROS 2 workspace, with a robot or simulator publishing /joint_states and a
``forward_command_controller`` of type effort listening on /effort_controller/commands):

    python examples/ros2_node.py --urdf my_leg.urdf --joints hip,knee

JointState in (``sensor_msgs/msg/JointState``: names, positions, velocities), effort
commands out (``std_msgs/msg/Float64MultiArray`` in the controller's joint order, the
message ros2_controllers' forward_command_controller takes). The node only calls
:class:`uwrctl_pin.adapters.JointEffortController`: configure when built, activate on the
first JointState, update on each timer tick with the period measured from the node's clock,
deactivate (and zero efforts) on shutdown or when the envelope is lost; a lost envelope
ends the node with exit status 1 (0 after Ctrl-C).

ROS 2 cannot be installed in this project's environment; ``examples/mujoco_loop.py`` runs
the same adapter from a MuJoCo loop and is tested.
"""

import argparse
import sys

import uwrctl_pin as u
from uwrctl_pin.adapters import JointEffortController


def main(argv: list[str]) -> int:
    """Spin the node until Ctrl-C (return 0) or until the envelope is lost (return 1)."""
    import rclpy  # ROS 2 only: imported here so the module can be read without it
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", help="leg URDF (default: the paper's leg)")
    parser.add_argument("--joints", help="joints of the leg, comma-separated")
    parser.add_argument("--controller", default="integral", choices=sorted(u.control.CONTROLLERS))
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz]")
    args, ros_args = parser.parse_known_args(argv)

    leg = u.load_leg(args.urdf, joints=args.joints) if args.urdf else u.paper_leg()
    posture = u.scenario.posture_of(leg)
    reference = u.SinusoidReference(amplitude=0.1, frequency=1.0, phase=0.0,
                                    offset=posture, p=leg.p)

    class EffortNode(Node):
        def __init__(self):
            super().__init__("uwrctl_effort_controller")
            self.adapter = JointEffortController()
            self.adapter.configure(leg, {
                "controller": args.controller, "reference": reference,
                "performance": u.ExponentialPerformance(b1=0.5, b2=2.0, b3=0.01),
                "switching": "tanh", "boundary_width": 0.05})
            self.state = None
            self.last_time = None
            self.failed = False
            self.publisher = self.create_publisher(
                Float64MultiArray, "/effort_controller/commands", 10)
            self.create_subscription(JointState, "/joint_states", self.on_joint_state, 10)
            self.create_timer(1.0 / args.rate, self.on_tick)

        def now(self) -> float:
            return self.get_clock().now().nanoseconds * 1e-9

        def on_joint_state(self, msg: JointState) -> None:
            self.state = self.adapter.state_from_arrays(msg.name, msg.position, msg.velocity)
            if self.adapter.lifecycle_state == "inactive":
                self.last_time = self.now()
                self.adapter.activate(self.last_time, self.state)

        def on_tick(self) -> None:
            if self.adapter.lifecycle_state != "active":
                return
            time = self.now()
            period, self.last_time = time - self.last_time, time
            if period <= 0.0:  # two ticks on one clock reading: nothing to integrate
                return
            try:
                commands = self.adapter.update(time, period, self.state)
            except u.exceptions.BoundViolationError as exc:
                self.get_logger().error(f"envelope lost, stopping: {exc}")
                self.stop()
                self.failed = True
                raise SystemExit(1) from None  # out of rclpy.spin: the node's run failed
            self.publisher.publish(Float64MultiArray(
                data=[commands[name] for name in self.adapter.command_interfaces]))

        def stop(self) -> None:
            if self.adapter.lifecycle_state == "active":
                self.adapter.deactivate()
            self.publisher.publish(Float64MultiArray(data=[0.0] * leg.p))

    rclpy.init(args=ros_args)
    node = EffortNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, SystemExit):
        pass
    finally:
        node.stop()
        node.destroy_node()
        rclpy.shutdown()
    return 1 if node.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
