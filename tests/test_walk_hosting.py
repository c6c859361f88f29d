"""A walk's six controllers hosted in a robot stack's loop (uwrctl_pin.adapters.walk).

The crab's walk, its legs' laws each behind a JointEffortController with the plan's
reference and feed-forward, run by a RealtimeLoop whose host reads the plant's joints and
clips the efforts to the URDF's limits: the tick of simulate_robot's Python loop, so the
hosted walk is the simulator's run bit for bit (the same arithmetic in the same order).
"""

from __future__ import annotations

import numpy as np
import pytest

from uwrctl_pin.adapters import RealtimeLoop, walk_controllers
from uwrctl_pin.adapters.walk import PlanFeedforward
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.scenario.body import BodySpec
from uwrctl_pin.scenario.robot_walk import load_robot_scenario, prepare_walk, run_robot_walk

DURATION = 1.6  # the settle and the first steps of every leg


@pytest.fixture(scope="module")
def walk():
    return load_robot_scenario("crab-robot-walk").replace(duration=DURATION, landing=False,
                                                          log_every=1)


@pytest.mark.parametrize("law", ["nonsingular", "integral"])
def test_the_hosted_walk_is_the_simulators_run_bit_for_bit(walk, law):
    """The integral law too: its s_I held on the same ticks (adapters.walk.StanceSchedule)."""
    walk = walk.replace(controller=law)
    run = run_robot_walk(walk, clearance_every=0, engine="python").run
    assert (law == "integral") == ("integral_hold" in run.info)
    assert run.kept and run.t[-1] == pytest.approx(DURATION)
    setup = prepare_walk(walk, clearance_every=0)
    robot, plant, plan, dt = setup.robot, setup.plant, setup.plan, setup.scenario.dt
    hosted = walk_controllers(setup)
    assert set(hosted) == set(robot.legs) and len(hosted) == 6
    plant.reset(0.0, plan.initial_configuration(), np.zeros(robot.nv))
    limits = robot.effort_limits()
    command = np.zeros(len(robot.joint_names))
    now = [0]  # a clock that moves only when the loop sleeps: every deadline met exactly

    def read_state(t, position, velocity):
        np.take(plant.q, plant.actuated_q, out=position)
        np.take(plant.v, plant.actuated_v, out=velocity)

    def write_command(t, effort):
        np.clip(effort, -limits, limits, out=command)
        assert plant.step(t, command, dt)

    loop = RealtimeLoop(list(hosted.values()), robot.joint_names, dt, read_state=read_state,
                        write_command=write_command, clock=lambda: now[0], spin=0.0,
                        sleep=lambda s: now.__setitem__(0, now[0] + round(s * 1e9)))
    steps = int(round(DURATION / dt))
    assert loop.run(steps) == steps and loop.overruns == 0
    # the state after the last tick is the run's last row, every coordinate the same bits
    assert np.array_equal(plant.q, run.q[-1]) and np.array_equal(plant.v, run.v[-1])
    # and the body did walk: every leg swung, the body moved along the command
    assert not run.stance.all(axis=0).any()
    assert np.linalg.norm(plant.q[:2] - run.q[0, :2]) > 0.005  # 9.8-10 mm in its ramp


def test_a_legs_feedforward_is_its_part_of_the_plans(walk):
    setup = prepare_walk(walk, clearance_every=0)
    plan, robot = setup.plan, setup.robot
    whole = np.zeros(len(robot.joint_names))
    for name in robot.legs:
        part = np.zeros(len(robot.robot_leg(name).joints))
        feed = PlanFeedforward(plan, robot, name)
        for t in (0.0, 0.37, 1.2345, 99.0):
            plan.feedforward_into(t, whole)
            feed(t, part)
            assert np.array_equal(part, whole[robot.robot_leg(name).joint_slice])
    with pytest.raises(ParameterError, match="no leg 'L9'"):
        PlanFeedforward(plan, robot, "L9")


def test_the_body_layer_is_refused_by_name(walk):
    setup = prepare_walk(walk.replace(body=BodySpec(controller="qp"), duration=0.1),
                         clearance_every=0)
    with pytest.raises(ParameterError, match="body layer"):
        walk_controllers(setup)


def test_a_stance_that_is_not_a_callable_is_refused(walk):
    from uwrctl_pin.adapters import JointEffortController

    setup = prepare_walk(walk.replace(duration=0.1), clearance_every=0)
    leg = setup.robot.leg("L1")
    with pytest.raises(ParameterError, match="stance.*callable"):
        JointEffortController().configure(leg, {"reference": setup.plan.references["L1"],
                                                "stance": True})
