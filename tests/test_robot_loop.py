"""The whole robot's closed loop (locomotion/loop.py): one controller per leg, one plant.

Each test asserts a property of the combination: the water and the ground are still there
under the controllers (the feet carry the submerged weight), each leg's controller runs
exactly once per tick, faults reach the joints as (2) says, a locked joint stays put while
its reference moves, and bad input is named.
"""

from __future__ import annotations

import numpy as np
import pytest

from uwrctl_pin.control import NonsingularPPTSMC, make_controller
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import FlatTerrain
from uwrctl_pin.effects.water.medium import Water
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.locomotion.hold import HoldPlan, standing_on_terrain
from uwrctl_pin.locomotion.loop import (
    Feedforward,
    LockedJoint,
    StopReason,
    leg_fault,
    simulate_robot,
)
from uwrctl_pin.plants.robot_plant import RobotPlant
from uwrctl_pin.robot.bundled import crab_robot
from uwrctl_pin.sim.references import SinusoidReference

GAINS = {"kappa": 100.0, "lam": 20.0, "k1": 3.0}


@pytest.fixture(scope="module")
def robot():
    return crab_robot()


def _controllers(robot, cls=NonsingularPPTSMC):
    return {name: cls(robot.leg(name), performance=ExponentialPerformance(0.3, 1.0, 0.03),
                      **GAINS) for name in robot.legs}


def _world(robot, water=True):
    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(robot, terrain=terrain,
                                  water=Water(density=1025.0) if water else None)
    q0 = standing_on_terrain(robot, terrain)
    return plant, HoldPlan(robot, q0, buoyancy=plant.buoyancy(q0))


def test_standing_in_water_the_feet_carry_the_submerged_weight(robot):
    plant, plan = _world(robot)
    run = simulate_robot(robot, plan, _controllers(robot), plant, 2.0)
    assert run.stop == StopReason.END and run.kept
    weight = robot.total_mass * 9.81
    buoyancy = plant.buoyancy(run.q[-1])[:3]  # body-frame linear part; the body is level
    submerged = weight - float(np.linalg.norm(buoyancy))
    normal = run.foot_force[-20:, :, 2].sum(axis=1).mean()  # the last 0.2 s, at rest
    assert submerged < 0.5 * weight  # the water is there: a third of the dry weight
    assert normal == pytest.approx(submerged, rel=0.01)
    assert np.all(run.foot_force[:, :, 2] >= 0.0)  # the seabed never pulls


def test_each_leg_controller_updates_exactly_once_per_tick(robot):
    calls = {}

    class Counting(NonsingularPPTSMC):
        def update(self, t, *args, **kwargs):
            calls[self.leg.name] = calls.get(self.leg.name, 0) + 1
            return super().update(t, *args, **kwargs)

        def reset(self, *args, **kwargs):
            super().reset(*args, **kwargs)
            calls[self.leg.name] = 0  # count the run's calls, not the construction's

    plant, plan = _world(robot, water=False)
    run = simulate_robot(robot, plan, _controllers(robot, Counting), plant, 0.25, dt=1e-3)
    assert run.stop == StopReason.END
    assert sorted(calls.values()) == [250] * 6
    assert len(calls) == 6  # one controller object per leg


def test_faults_reach_the_joints_as_equation_2(robot):
    plant, plan = _world(robot, water=False)
    fault = leg_fault(robot, "L2", 0.1, effectiveness=0.4, bias=2.0)
    run = simulate_robot(robot, plan, _controllers(robot), plant, 0.3, faults=[fault],
                         log_every=1)
    index = robot.robot_leg("L2").joint_index
    after = run.t >= 0.1 - 1e-9
    np.testing.assert_allclose(run.tau[after][:, index],
                               0.4 * run.tau_command[after][:, index] + 2.0, atol=1e-12)
    np.testing.assert_allclose(run.tau[~after], run.tau_command[~after], atol=0)
    others = np.setdiff1d(np.arange(len(robot.joint_names)), index)
    np.testing.assert_allclose(run.tau[:, others], run.tau_command[:, others], atol=0)


def test_a_locked_joint_stays_where_it_locked_while_its_reference_moves(robot):
    plant, plan = _world(robot, water=False)
    leg = robot.robot_leg("R2")
    standing = robot.leg_coordinates("R2", plan.q0)
    moving = dict(plan.references)
    moving["R2"] = SinusoidReference(amplitude=[0.15, 0.0, 0.0], frequency=[1.0, 0.0, 0.0],
                                     phase=0.0, offset=standing)
    plan.references = moving
    joint = leg.joints[0]
    j = robot.joint_names.index(joint)
    free = simulate_robot(robot, plan, _controllers(robot), plant, 0.6, log_every=1)
    plant.reset(0.0, plan.q0, np.zeros(robot.nv))
    locked = simulate_robot(robot, plan, _controllers(robot), plant, 0.6, log_every=1,
                            locks=[LockedJoint(joint, 0.1)])
    q_free, q_locked = free.q[:, 7 + j], locked.q[:, 7 + j]
    later = locked.t >= 0.15
    at_lock = q_locked[np.searchsorted(locked.t, 0.1)]
    assert np.ptp(q_free[later]) > 0.05  # the reference moves the free joint
    assert np.max(np.abs(q_locked[later] - at_lock)) < 2e-3  # the locked one stays


def test_planned_feedforward_is_added_to_every_leg(robot):
    plant, plan = _world(robot, water=False)
    ctrls = _controllers(robot)
    run = simulate_robot(robot, plan, ctrls, plant, 0.05, log_every=1)
    plant.reset(0.0, plan.q0, np.zeros(robot.nv))
    ctrls_bare = _controllers(robot)
    bare = simulate_robot(robot, plan, ctrls_bare, plant, 0.05, log_every=1,
                          feedforward=Feedforward.NONE)
    feed = np.zeros(len(robot.joint_names))
    plan.feedforward_into(0.0, feed)
    # the first tick sees the same state, so the laws give the same torque: the difference
    # is the feed-forward (within the effort limits)
    np.testing.assert_allclose(run.tau_command[0] - bare.tau_command[0], feed, atol=1e-9)


def test_bad_input_is_named(robot):
    plant, plan = _world(robot, water=False)
    ctrls = _controllers(robot)
    del ctrls["L1"]
    with pytest.raises(ParameterError, match="one controller per leg"):
        simulate_robot(robot, plan, ctrls, plant, 0.1)
    ctrls = _controllers(robot)
    with pytest.raises(ParameterError, match="duration"):
        simulate_robot(robot, plan, ctrls, plant, -1.0)
    with pytest.raises(ParameterError, match="log_every"):
        simulate_robot(robot, plan, ctrls, plant, 0.1, log_every=0)
    with pytest.raises(ParameterError, match="no joint"):
        leg_fault(robot, "L1", 1.0, joints=["R1_coxa_yaw"])
    with pytest.raises(ParameterError, match="onset"):
        LockedJoint("L1_coxa_yaw", float("nan"))
    with pytest.raises(ParameterError, match="not a joint"):
        simulate_robot(robot, plan, ctrls, plant, 0.1, locks=[LockedJoint("nope", 0.0)])


def test_a_baseline_runs_on_and_its_envelope_is_measured(robot):
    plant, plan = _world(robot, water=False)
    ctrls = {name: make_controller("asmc", robot.leg(name),
                                   performance=ExponentialPerformance(0.0, 1.0, 1e-4))
             for name in robot.legs}
    run = simulate_robot(robot, plan, ctrls, plant, 0.2)
    assert run.stop == StopReason.END  # a baseline does not stop at its envelope
    assert not run.kept and min(run.margin.values()) < 0  # a 0.1 mrad envelope is left


def test_a_diverging_plant_stops_the_run_and_logs_only_finite_states(robot):
    plant, plan = _world(robot, water=False)
    real_step = plant.step

    def step(t, tau, dt):
        ok = real_step(t, tau, dt)
        if t >= 0.05:
            plant.v[0] = np.nan  # what a blown-up integration leaves behind
            return False
        return ok

    plant.step = step
    run = simulate_robot(robot, plan, _controllers(robot), plant, 0.2, log_every=1)
    assert run.stop == StopReason.DIVERGED and run.ended_at == pytest.approx(0.05)
    assert np.all(np.isfinite(run.v)) and np.all(np.isfinite(run.q))
