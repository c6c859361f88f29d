"""The online landing correction (locomotion/landing.py) against the terrain map it reads."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed
from uwrctl_pin.exceptions import ParameterError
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


def _rows(n, touching=(), force=50.0, stands=None):
    """Contact rows (legs, CONTACT_OUT_WIDTH) with a vertical force on the legs touching.

    ``stands``: per touching leg, the height [m] of its touching point (the sphere's
    lowest, on a level seabed, no penetration).
    """
    from uwrctl_pin.plants.robot_kernel import CONTACT_OUT_WIDTH
    rows = np.zeros((n, CONTACT_OUT_WIDTH))
    for i in touching:
        rows[i, 2] = force
        rows[i, 11] = 1.0  # the normal: up
        rows[i, 8] = 0.0 if stands is None else stands[i]
    return rows


def _rough_walk(robot):
    terrain = RoughSeabed(rms=0.03, correlation_length=0.3, seed=3, extent=4.0,
                          resolution=0.05)
    return terrain, plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02,
                              settle=0.5)


def test_a_foot_down_early_in_its_swing_stops_there_then_settles_where_it_stands(robot):
    """Early touchdown: the swing's remaining descent is cancelled, the reference continuous,
    then the offset settles to the foot's measured height (not the reference's at the touch,
    which also carries the body's own sag); the body follows the drifted landings."""
    from uwrctl_pin.sim import robot_engine_kernels as rek
    terrain, plan = _rough_walk(robot)
    landing = LandingCorrection(robot, plan, terrain)
    blind = LandingCorrection(robot, plan, terrain, touchdown=False)
    i, leg = 0, plan.legs[0]
    footholds = plan.footholds[leg]
    lo, td = float(footholds.liftoff[0]), float(footholds.touchdown[0])
    touch = lo + 0.7 * (td - lo)
    planned = footholds.frames[1, 2]
    measured = 0.012  # the foot stands 12 mm above the planned landing
    stands = {i: planned + measured - robot.foot_radius(leg)}
    dt = 1e-3
    offsets, modes, first = [], [], True
    # settled over the stance that follows: the gait's duty x period
    assert landing.settle_time == pytest.approx(plan.schedule.duty * plan.schedule.period)
    for t in np.arange(0.0, touch + landing.settle_time + 0.02, dt):
        t = float(t)
        landing.update(t, _drifted(plan, t, np.zeros(2)),
                       _rows(len(plan.legs), (i,) if t >= touch else (), stands=stands))
        blind.update(t, _drifted(plan, t, np.zeros(2)))
        assert landing.body_offset == blind.body_offset
        offsets.append(landing.offset[i])
        modes.append(int(landing.mode[i]))
        if touch <= t < td:
            assert landing.mode[i] == rek.TOUCH_EARLY
            if first:  # at the touch: the reference's height where it was (continuous)
                height = float(footholds.evaluate(np.array([t]))[0][0, 2]) + landing.offset[i]
                assert landing.target[i] == pytest.approx(height - planned, abs=1e-12)
                assert landing.shift[i] == pytest.approx(measured - landing.target[i],
                                                         abs=1e-12)
                assert abs(landing.shift[i]) > 1e-3
                first = False
    assert not first
    # continuous: no jump between ticks beyond what the plan's descent moves in one
    assert np.max(np.abs(np.diff(offsets))) < 2e-3
    assert rek.TOUCH_SETTLE in modes  # the settle went on into the stance
    # settled: the stance holds the height the foot stands at
    assert landing.mode[i] == rek.TOUCH_PLANNED
    assert landing.target[i] == pytest.approx(measured, abs=1e-12)
    assert landing.offset[i] == landing.target[i]
    assert landing.target[i] - landing.aim[i] > 5e-3


def test_a_contact_in_the_last_tenth_of_a_swing_is_the_planned_landing(robot):
    """After TOUCH_UNTIL of a swing the descent left is millimetres: nothing changes."""
    from uwrctl_pin.locomotion.landing import TOUCH_UNTIL
    from uwrctl_pin.sim import robot_engine_kernels as rek
    terrain, plan = _rough_walk(robot)
    sensed = LandingCorrection(robot, plan, terrain)
    blind = LandingCorrection(robot, plan, terrain, touchdown=False)
    i, leg = 0, plan.legs[0]
    lo, td = float(plan.footholds[leg].liftoff[0]), float(plan.footholds[leg].touchdown[0])
    touch = lo + (TOUCH_UNTIL + 0.02) * (td - lo)
    for t in np.arange(0.0, td + 0.1, 1e-3):
        t = float(t)
        q = _drifted(plan, t, np.array([0.03, 0.01]))
        stance = plan.stance(t)
        touching = [c for c in range(len(plan.legs)) if stance[c] or (c == i and t >= touch)]
        rows = _rows(len(plan.legs), touching)
        sensed.update(t, q, rows)
        blind.update(t, q, rows)
        assert sensed.mode[i] == rek.TOUCH_PLANNED
        assert np.array_equal(sensed.offset, blind.offset)
        assert sensed.body_offset == blind.body_offset
    assert sensed.offset[i] != 0.0


def test_a_swing_ending_in_the_water_reaches_down_until_it_touches(robot):
    from uwrctl_pin.sim import robot_engine_kernels as rek
    terrain = FlatTerrain()
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    i, leg = 0, plan.legs[0]
    td = float(plan.footholds[leg].touchdown[0])
    found = td + 0.08
    ground = plan.footholds[leg].frames[1, 2]
    r = robot.foot_radius(leg)
    stands = dict.fromkeys(range(len(plan.legs)), ground - r)
    stands[i] = ground - r - 0.006  # its ground is 6 mm lower than planned
    previous = 0.0
    modes = []
    # the settle (over the stance, duty x period, from the late touch) is cut to end by the
    # next liftoff
    next_liftoff = float(plan.footholds[leg].liftoff[1])
    assert found + landing.settle_time > next_liftoff
    for t in np.arange(0.0, next_liftoff - 2e-3, 1e-3):
        t = float(t)
        stance = plan.stance(t)
        touching = [c for c in range(len(plan.legs)) if stance[c] and (c != i or t >= found)]
        landing.update(t, _drifted(plan, t, np.zeros(2)),
                       _rows(len(plan.legs), touching, stands=stands))
        assert abs(landing.offset[i] - previous) < 1e-3  # continuous
        previous = landing.offset[i]
        modes.append(int(landing.mode[i]))
        if td <= t < found:
            assert landing.mode[i] == rek.TOUCH_REACH
    assert rek.TOUCH_SETTLE in modes
    # it went down, and settled where the foot stands, 2 ms before the next liftoff
    assert landing.target[i] + landing.shift[i] == pytest.approx(-0.006, abs=1e-12)
    assert landing.offset[i] == pytest.approx(-0.006, abs=1e-7)
    assert abs(landing.offset_rate[i]) < 1e-4
    assert landing.body_offset == 0.0


def test_a_flat_walk_is_the_walk_without_touchdowns_bit_for_bit():
    """On flat ground the feet touch in the last tenth of their swings: the touchdowns
    change nothing (the compiled engine, 2 s of crab-robot-walk)."""
    import uwrctl_pin.scenario.robot_walk as rw
    from uwrctl_pin.scenario.robot_walk import load_robot_scenario, run_robot_walk
    scenario = load_robot_scenario("crab-robot-walk").replace(duration=2.0)
    runs = []
    for touchdown in (False, True):
        made = []

        def landing(*args, touchdown=touchdown, made=made, **kwargs):
            made.append(LandingCorrection(*args, touchdown=touchdown, **kwargs))
            return made[-1]

        original = rw.LandingCorrection
        rw.LandingCorrection = landing
        try:
            runs.append(run_robot_walk(scenario, clearance_every=0).run)
        finally:
            rw.LandingCorrection = original
        assert made and made[0].touchdown is touchdown
    plain, touched = runs
    assert plain.info["engine"] == touched.info["engine"]
    for name in ("q", "v", "tau", "q_d", "v_d", "foot_force", "body_plan"):
        assert np.array_equal(getattr(plain, name), getattr(touched, name)), name
    assert np.any(touched.foot_force[:, :, 2] > 0.0)


def test_a_settle_time_that_is_not_a_positive_number_is_refused(robot):
    from uwrctl_pin.exceptions import ParameterError
    terrain, plan = _rough_walk(robot)
    for bad in (0.0, -0.1, float("nan")):
        with pytest.raises(ParameterError, match="settle_time"):
            LandingCorrection(robot, plan, terrain, settle_time=bad)
    assert LandingCorrection(robot, plan, terrain, settle_time=0.2).settle_time == 0.2


def _shifted(plan, t, shift, turn=0.0):
    """The planned configuration at t with the body moved by shift (x, y) and turned."""
    q = _drifted(plan, t, shift)
    if turn:
        yaw = math.atan2(2.0 * (q[6] * q[5] + q[3] * q[4]), 1.0 - 2.0 * (q[4] ** 2 + q[5] ** 2))
        q[3:7] = (0.0, 0.0, math.sin(0.5 * (yaw + turn)), math.cos(0.5 * (yaw + turn)))
    return q


def test_the_path_hold_carries_a_drifted_body_back_at_its_capped_speed(robot):
    """A body 5 cm downstream of its plan (x) and turned 0.05 rad: the correction's rate is
    -e / tau capped at path_speed (turn rate at path_speed over the farthest nominal foot),
    integrated; a stance leg's offset is the correction's change since its touchdown (plus
    the turn's, z x r of its nominal foot), so every stance leg moves alike; a swing blends
    its offset to 0 by its touchdown, where it lands as the corrected path puts it."""
    from uwrctl_pin.sim import robot_engine_kernels as rek
    terrain = FlatTerrain()
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 3.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain, hold_path=True, path_time_constant=1.0,
                                path_speed=0.02)
    assert landing.hold_path and landing.path[rek.PATH_ON] == 1.0
    reach = max(math.hypot(*plan.nominal[i, :2]) for i in range(len(plan.legs)))
    assert landing.path[rek.PATH_WMAX] == pytest.approx(0.02 / reach)
    shift, turn, dt = np.array([0.05, 0.0]), 0.05, 1e-3
    leg = plan.legs[0]
    f = plan.footholds[leg]
    lo, td = float(f.liftoff[0]), float(f.touchdown[0])
    offsets, times = [], np.arange(0.0, td + 0.1, dt)
    for t in times:
        landing.update(float(t), _shifted(plan, float(t), shift, turn))
        offsets.append(landing.holds[0, rek.HOLD_OX:rek.HOLD_OY + 1].copy())
        if t < lo:  # every foot stands: all stance offsets equal -c plus the turn's part
            c = landing.path[rek.PATH_CX:rek.PATH_CY + 1]
            psi = landing.path[rek.PATH_CPSI]
            for i in range(len(plan.legs)):
                nx, ny = plan.nominal[i, :2]
                expected = -c + (-psi) * np.array([-ny, nx])  # the plan's yaw is 0 here
                np.testing.assert_allclose(landing.holds[i, rek.HOLD_OX:rek.HOLD_OY + 1],
                                           expected, atol=1e-12)
    # the rate capped: -0.02 m/s along x (|e| / tau = 0.05 > 0.02), the turn at its cap
    assert landing.path[rek.PATH_RX] == pytest.approx(-0.02, abs=1e-12)
    assert landing.path[rek.PATH_RY] == pytest.approx(0.0, abs=1e-12)
    assert landing.path[rek.PATH_RPSI] == pytest.approx(-0.02 / reach, abs=1e-12)
    assert landing.path[rek.PATH_CX] == pytest.approx(-0.02 * times[-1], abs=1e-9)
    # the swing's offset went to 0 by its touchdown, continuously
    offsets = np.array(offsets)
    at_td = int(np.searchsorted(times, td))
    assert np.max(np.abs(np.diff(offsets[:at_td], axis=0))) < 1e-4
    assert np.all(np.abs(offsets[at_td - 1]) < 1e-6)
    # after the touchdown: c_td is the correction at the touch, the offset its change since
    assert landing.holds[0, rek.HOLD_SWING] == 0.0
    moved = landing.holds[0, rek.HOLD_TDX] - landing.path[rek.PATH_CX]
    assert moved == pytest.approx(0.02 * (times[-1] - times[at_td]), abs=1e-9)


def test_without_the_hold_nothing_moves_horizontally(robot):
    terrain = FlatTerrain()
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 2.0, grid=0.02, settle=0.5)
    landing = LandingCorrection(robot, plan, terrain)
    assert not landing.hold_path
    q_d, v_d, a_d = (np.zeros(18) for _ in range(3))
    for t in np.arange(0.0, 2.0, 0.01):
        landing.update(float(t), _shifted(plan, float(t), np.array([0.05, 0.03]), 0.1))
        landing.apply(q_d, v_d, a_d, float(t))
    assert not np.any(landing.holds) and not np.any(q_d) and not np.any(v_d)
    with pytest.raises(ParameterError, match="path_speed"):
        LandingCorrection(robot, plan, terrain, hold_path=True, path_speed=0.0)
