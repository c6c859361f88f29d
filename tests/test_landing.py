"""The online landing correction (locomotion/landing.py) against the terrain map it reads."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed
from uwrctl_pin.locomotion.gait import RobotGait
from uwrctl_pin.locomotion.landing import LandingCorrection
from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
from uwrctl_pin.robot.bundled import crab_robot


@pytest.fixture(scope="module")
def robot():
    return crab_robot()


def _drifted(plan, t, shift):
    q = plan.initial_configuration()
    q[:7] = plan.body_pose(t)
    q[:2] += shift
    return q


def test_on_flat_ground_nothing_moves(robot):
    terrain = FlatTerrain()
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    q_d, v_d, a_d = (np.zeros(18) for _ in range(3))
    for t in np.arange(0.0, 3.0, 0.01):
        landing.update(float(t), _drifted(plan, t, np.array([0.07, -0.05])))
        landing.apply(q_d, v_d, a_d, float(t))
    assert np.all(q_d == 0) and landing.body_offset == 0.0


def test_a_drifted_landing_reads_the_terrain_where_the_foot_now_lands(robot):
    terrain = RoughSeabed(rms=0.03, correlation_length=0.3, seed=3, extent=4.0,
                          resolution=0.05)
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    shift = np.array([0.08, 0.03])
    leg = plan.legs[0]
    i = 0
    footholds = plan.footholds[leg]
    lo, td = float(footholds.liftoff[0]), float(footholds.touchdown[0])
    for t in np.arange(0.0, td + 0.05, 0.002):
        landing.update(float(t), _drifted(plan, t, shift))
    # the closed form: the landing frame at surface + r n where the shifted foot lands
    planned = footholds.frames[1]
    x, y = planned[:2] + shift  # the body did not turn: a pure shift
    r = robot.foot_radius(leg)
    expected = float(terrain.height(x, y)) + r * float(np.asarray(terrain.normal(x, y))[2]) \
        - planned[2]
    assert abs(expected) > 1e-3  # the seabed there is not at the planned height
    assert landing.offset[i] == pytest.approx(expected, abs=1e-12)
    assert lo < td


def test_the_corrected_reference_moves_the_foot_vertically_by_the_offset(robot):
    terrain = RoughSeabed(rms=0.03, correlation_length=0.3, seed=3, extent=4.0,
                          resolution=0.05)
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    shift = np.array([0.08, 0.03])
    t_end = float(max(f.touchdown[0] for f in plan.footholds.values())) + 0.05
    for t in np.arange(0.0, t_end, 0.002):
        landing.update(float(t), _drifted(plan, t, shift))
    q_d, v_d, a_d = plan.joint_references(t_end)
    q_new, v_new, a_new = q_d.copy(), v_d.copy(), a_d.copy()
    landing.apply(q_new, v_new, a_new, t_end)
    for i, name in enumerate(plan.legs):
        fixed = robot.leg(name)
        s = robot.robot_leg(name).joint_index
        frame = fixed.model.getFrameId(robot.legs[name].foot)
        feet = []
        for q in (q_d[s], q_new[s]):
            pin.framesForwardKinematics(fixed.model, fixed.data, q)
            feet.append(fixed.data.oMf[frame].translation.copy())
        step = feet[1] - feet[0]
        wanted = landing.offset[i] - landing.body_offset
        # first order in the offset (centimetres): the rest is second order, < 1 mm
        assert step[2] == pytest.approx(wanted, abs=1e-3)
        assert np.hypot(step[0], step[1]) < 1e-3
    assert np.any(np.abs(landing.offset) > 1e-3)
