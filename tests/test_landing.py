"""The online landing correction (locomotion/landing.py) against the terrain map it reads."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed
from uwrctl_pin.locomotion.gait import RobotGait
from uwrctl_pin.locomotion.landing import REACH, LandingCorrection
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


def _rows(n, touching=(), force=50.0):
    """Contact rows (legs, CONTACT_OUT_WIDTH) with a vertical force on the legs touching."""
    from uwrctl_pin.plants.robot_kernel import CONTACT_OUT_WIDTH
    rows = np.zeros((n, CONTACT_OUT_WIDTH))
    for i in touching:
        rows[i, 2] = force
    return rows


def test_a_foot_down_early_in_its_swing_stays_where_it_touched(robot):
    """Early touchdown: the swing's remaining descent is cancelled, the reference continuous."""
    from uwrctl_pin.sim import robot_engine_kernels as rek
    terrain = RoughSeabed(rms=0.03, correlation_length=0.3, seed=3, extent=4.0,
                          resolution=0.05)
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    i, leg = 0, plan.legs[0]
    footholds = plan.footholds[leg]
    lo, td = float(footholds.liftoff[0]), float(footholds.touchdown[0])
    touch = lo + 0.7 * (td - lo)
    dt = 1e-3
    heights, offsets = [], []
    for t in np.arange(0.0, td + 0.1, dt):
        t = float(t)
        landing.update(t, _drifted(plan, t, np.zeros(2)),
                       _rows(len(plan.legs), (i,) if t >= touch else ()))
        offsets.append(landing.offset[i])
        if touch <= t < td:
            assert landing.mode[i] == rek.TOUCH_EARLY
            # the plan's foot height plus the offset: the reference's height, held
            heights.append(float(footholds.evaluate(np.array([t]))[0][0, 2]) + landing.offset[i])
    assert np.ptp(heights) < 1e-9
    # continuous: no jump between ticks beyond what the plan's descent moves in one
    assert np.max(np.abs(np.diff(offsets))) < 2e-3
    # the stance holds the touched height: above the planned landing by the descent left
    planned = footholds.frames[1, 2]
    assert landing.target[i] == pytest.approx(heights[0] - planned, abs=1e-12)
    assert landing.target[i] - landing.aim[i] > 5e-3
    assert landing.offset[i] == landing.target[i]
    # the body follows the drifted landings, not the touchdown
    assert landing.body_offset == pytest.approx(np.mean(landing.aim), abs=1e-15)


def test_a_swing_ending_in_the_water_reaches_down_until_it_touches(robot):
    from uwrctl_pin.sim import robot_engine_kernels as rek
    terrain = FlatTerrain()
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    i, leg = 0, plan.legs[0]
    td = float(plan.footholds[leg].touchdown[0])
    found = td + 0.08
    previous = 0.0
    for t in np.arange(0.0, td + 0.2, 1e-3):
        t = float(t)
        stance = plan.stance(t)
        touching = [c for c in range(len(plan.legs)) if stance[c] and (c != i or t >= found)]
        landing.update(t, _drifted(plan, t, np.zeros(2)), _rows(len(plan.legs), touching))
        assert abs(landing.offset[i] - previous) < 1e-3  # continuous
        previous = landing.offset[i]
        if td <= t < found:
            assert landing.mode[i] == rek.TOUCH_REACH
    assert landing.mode[i] == rek.TOUCH_PLANNED
    assert -REACH < landing.target[i] < -1e-4  # it went down, and stopped where it touched
    assert landing.offset[i] == landing.target[i]
    assert landing.body_offset == 0.0
