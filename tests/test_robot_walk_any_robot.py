"""Every legged robot of example-robot-data (and the crab) stands and steps in the loop.

The whole-robot loop (plan, one controller per leg, RobotPlant) on robots no other walking
test names. While every foot stands (the plan's settle) the feet's vertical impulse less
the weight's is the robot's change of vertical momentum (Newton, in closed form): each
tick's logged contact force is the RK4-weighted mean of the tick, the force whose impulse
the step applied (a stiff contact's last stage alone read up to 1.4 W on anymal). Then
the first steps run without a non-finite state, whatever the law makes of a trot.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.control import NonsingularPPTSMC
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import FlatTerrain
from uwrctl_pin.exceptions import OptionalDependencyError
from uwrctl_pin.locomotion.gait import RobotGait
from uwrctl_pin.locomotion.loop import StopReason, simulate_robot
from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot import crab_robot, example_robot
from uwrctl_pin.scenario.robot_walk import ROBOT_GAINS

ROBOTS = ["crab_robot", "solo12", "go1", "a1", "anymal", "anymal_c"]


def _robot(name):
    if name == "crab_robot":
        return crab_robot(geometry=False)
    try:
        return example_robot(name, geometry=False)
    except OptionalDependencyError as exc:  # pragma: no cover - dependency missing
        pytest.skip(str(exc))


@pytest.mark.parametrize("name", ROBOTS)
def test_the_feet_carry_the_weight_then_the_robot_steps(name):
    robot = _robot(name)
    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(robot, terrain=terrain)
    plan = plan_walk(robot, RobotGait(), BodyCommand(speed=0.05, direction=0.0), terrain,
                     1.4, grid=0.02, settle=1.0)
    controllers = {leg: NonsingularPPTSMC(robot.leg(leg),
                                          performance=ExponentialPerformance(0.3, 1.0, 0.03),
                                          **ROBOT_GAINS["nonsingular"]) for leg in robot.legs}
    run = simulate_robot(robot, plan, controllers, plant, 1.4, log_every=1)
    assert run.stop in (StopReason.END, StopReason.ENVELOPE)  # never a blown-up state
    assert np.all(np.isfinite(run.q)) and np.all(np.isfinite(run.foot_force))
    k1, k2 = np.searchsorted(run.t, [0.3, 0.95])
    weight = robot.total_mass * float(np.linalg.norm(robot.gravity))
    impulse = run.foot_force[k1:k2, :, 2].sum() * run.dt - weight * (run.t[k2] - run.t[k1])
    data = robot.model.createData()
    momentum = [pin.computeCentroidalMomentum(robot.model, data, run.q[k], run.v[k]).linear[2]
                for k in (k1, k2)]
    assert abs(impulse - (momentum[1] - momentum[0])) < 1e-3 * weight * (run.t[k2] - run.t[k1])
    assert abs(run.foot_force[k1:k2, :, 2].sum(axis=1).mean() / weight - 1.0) < 0.03
    assert np.all(run.foot_force[:, :, 2] >= 0.0)  # the ground never pulls
