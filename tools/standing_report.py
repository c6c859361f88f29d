"""The standing table of docs/robots.md: each robot's standing posture by the rule.

Run: ``python tools/standing_report.py`` (the robots loaded without geometry: body z is the
foot frames' height, without a foot sphere's radius).
"""

import time

import numpy as np

from uwrctl_pin.locomotion.standing import standing_angles, stands
from uwrctl_pin.robot import load_robot, robot_by_name
from uwrctl_pin.walking.foot import leg_with_foot
from uwrctl_pin.walking.ik import FootIK
from uwrctl_pin.walking.stance import leg_length

ROBOTS = ["crab-robot", "solo12", "go1", "a1", "anymal", "anymal_c", "hyq",
          "tests/data/hexa.urdf"]


def row(name: str) -> str:
    """One robot's row: its zero pose, outward share, depth, body z, conditioning, time."""
    robot = load_robot(name, geometry=False) if name.endswith(".urdf") else \
        robot_by_name(name, geometry=False)
    zero = stands(robot, robot.standing_angles)
    began = time.perf_counter()
    angles = standing_angles(robot)
    seconds = time.perf_counter() - began
    q = robot.standing_configuration(angles.tolist())
    feet = robot.foot_positions(q)
    outs, depths, conditioning = [], [], []
    for leg, record in robot.legs.items():
        fixed, foot = leg_with_foot(robot.leg(leg), record.foot)
        length = leg_length(fixed, foot)
        hip = q[:3] + robot.hip_placement(leg).translation
        out = (hip - q[:3])[:2] / np.linalg.norm((hip - q[:3])[:2])
        offset = feet[leg] - hip
        outs.append(offset[:2] @ out / length)
        depths.append(-offset[2] / length)
        conditioning.append(FootIK(fixed, foot, np.eye(3)).conditioning(
            robot.leg_coordinates(leg, q)))
    label = "stands (kept)" if zero.ok else "no: " + zero.reason.split("(")[0].strip()
    return (f"| {name} | {label} | {min(outs):.3g}-{max(outs):.3g} | {max(depths):.3g} | "
            f"{q[2]:.4g} | {min(conditioning):.3g} | {seconds:.2f} |")


if __name__ == "__main__":
    print("| robot | zero pose | out s | depth f (binding leg) | body z [m] | worst "
          "conditioning | time [s] |")
    print("|---|---|---|---|---|---|---|")
    for robot_name in ROBOTS:
        print(row(robot_name))
