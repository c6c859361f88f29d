"""What a leg-clearance query costs: coal distances of every pair of a robot, per configuration.

Run: python benchmarks/clearance_cost.py [--robot crab|solo12] [--queries 2000]
         [--meshes exact|convex]

Prints the pairs (:class:`uwrctl_pin.locomotion.clearance.LegClearance` with its default
rules), the standing clearance and its pair, and the CPU time of the thread
(``time.thread_time``) of one ``distances(q)`` (every pair, ``pin.computeDistances``) on
random joint angles near standing, against one ``pin.forwardKinematics`` of the same model
in the same process (the ratio is what to read on a shared machine): blocks of 100 queries
of each in turn, the median of the block means. Then the cost of the envelope's bound
(:func:`~uwrctl_pin.locomotion.clearance.envelope_clearance`) per reference sample.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from uwrctl_pin.locomotion.clearance import LegClearance, MeshShape, envelope_clearance
from uwrctl_pin.robot import crab_robot, example_robot


def _block(fn, args: list) -> float:
    start = time.thread_time()
    for a in args:
        fn(a)
    return (time.thread_time() - start) / len(args)


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", choices=("crab", "solo12"), default="crab")
    parser.add_argument("--queries", type=int, default=2000)
    parser.add_argument("--meshes", choices=[m.value for m in MeshShape], default="exact")
    args = parser.parse_args()
    robot = crab_robot() if args.robot == "crab" else example_robot("solo12")
    clearance = LegClearance(robot, meshes=args.meshes)
    standing = robot.standing_configuration()
    d, pair = clearance.closest(standing)
    print(f"robot {robot.name} (meshes {clearance.meshes.value}): {clearance.n_pairs} pairs "
          f"({len(clearance.excluded)} excluded as touching at standing)")
    print(f"standing clearance {d * 1000:.1f} mm at {pair.label()}")
    rng = np.random.default_rng(0)
    angles = standing[7:] + rng.uniform(-0.2, 0.2, size=(args.queries, robot.nq - 7))
    qs = [np.concatenate([standing[:7], a]) for a in angles]
    data = robot.model.createData()

    def kinematics(q):
        pin.forwardKinematics(robot.model, data, q)

    ours, fk = [], []
    for k in range(0, len(qs), 100):
        block = qs[k:k + 100]
        ours.append(_block(clearance.distances, block))
        fk.append(_block(kinematics, block))
    t_ours, t_fk = float(np.median(ours)), float(np.median(fk))
    print(f"distances(q): {t_ours * 1e6:.1f} us per query ({t_ours / clearance.n_pairs * 1e6:.2f}"
          f" us per pair), {t_ours / t_fk:.0f} x one forwardKinematics ({t_fk * 1e6:.2f} us)")
    reference = angles[:200]
    start = time.thread_time()
    env = envelope_clearance(clearance, reference, 0.02)
    per = (time.thread_time() - start) / len(reference)
    print(f"envelope_clearance: {per * 1e6:.0f} us per reference sample (distances and "
          f"reach); a* on these samples {env.width_star:.4f} rad")


if __name__ == "__main__":
    main()
