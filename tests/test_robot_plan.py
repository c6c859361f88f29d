"""The walking plan of a legged robot (uwrctl_pin.locomotion.plan): real properties.

Each plan is a few seconds of walking (a few hundred nodes, a second of precompute).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed
from uwrctl_pin.exceptions import GaitError, ParameterError, WorkspaceError
from uwrctl_pin.locomotion.gait import GaitPattern, RobotGait
from uwrctl_pin.locomotion.plan import BodyCommand, WalkPlan, plan_walk
from uwrctl_pin.robot import Robot, crab_robot, example_robot
from uwrctl_pin.sim.references import Reference

DURATION = 3.0


@pytest.fixture(scope="module")
def crab() -> Robot:
    return crab_robot()


@pytest.fixture(scope="module")
def rough() -> RoughSeabed:
    return RoughSeabed(rms=0.03, correlation_length=0.5, seed=3, extent=8.0)


@pytest.fixture(scope="module")
def crab_flat(crab) -> WalkPlan:
    return plan_walk(crab, RobotGait(GaitPattern.TRIPOD), BodyCommand(), FlatTerrain(),
                     DURATION)


@pytest.fixture(scope="module")
def crab_rough(crab, rough) -> WalkPlan:
    """Sideways and turning on the rough seabed."""
    return plan_walk(crab, RobotGait(GaitPattern.TRIPOD), BodyCommand(yaw_rate=0.15), rough,
                     DURATION, start=(0.3, -0.2, 0.4))


@pytest.fixture(scope="module")
def solo_flat() -> WalkPlan:
    return plan_walk(example_robot("solo12"), RobotGait(GaitPattern.TRIPOD),
                     BodyCommand(speed=0.05), FlatTerrain(), DURATION)


PLANS = ["crab_flat", "crab_rough", "solo_flat"]


def _foot_points(plan: WalkPlan, times: np.ndarray) -> np.ndarray:
    """(n, legs, 3) world foot frames: FK of q_d on the fixed-base legs, then the body pose."""
    out = np.zeros((times.size, len(plan.legs), 3))
    poses = plan.body_poses(times)
    for i, name in enumerate(plan.legs):
        leg = plan.robot.leg(name)
        data, fid = leg.model.createData(), leg.model.getFrameId(plan.robot.legs[name].foot)
        for k, t in enumerate(times):
            q = plan.references[name].evaluate(float(t))[0]
            pin.framesForwardKinematics(leg.model, data, leg.configuration(q))
            out[k, i] = pin.XYZQUATToSE3(poses[k]) * data.oMf[fid].translation
    return out


@pytest.mark.parametrize("name", PLANS)
def test_reference_puts_the_foot_on_the_planned_target(name, request):
    plan = request.getfixturevalue(name)
    times = np.random.default_rng(7).uniform(0.0, DURATION, 40)
    err = np.abs(_foot_points(plan, times) - plan.foot_targets(times)).max()
    assert err < 1e-6
    assert all(isinstance(r, Reference) for r in plan.references.values())
    assert plan.stance_table(times).shape == (times.size, len(plan.legs))


@pytest.mark.parametrize("name", PLANS)
def test_rates_are_the_derivatives_of_the_reference(name, request):
    plan = request.getfixturevalue(name)
    # solo12's tripod is a trot (a 0.21 s period, swings of 84 ms): its jerk is large, so
    # the central difference's h^2 error needs a small h
    h = 1e-6
    for t in np.random.default_rng(8).uniform(0.1, DURATION - 0.1, 25):
        for ref in plan.references.values():
            q0, v0, a0 = ref.evaluate(t)
            qm, vm, _ = ref.evaluate(t - h)
            qp, vp, _ = ref.evaluate(t + h)
            assert np.allclose((qp - qm) / (2 * h), v0, atol=1e-6 * (1 + np.abs(v0).max()))
            assert np.allclose((vp - vm) / (2 * h), a0, atol=1e-4 * (1 + np.abs(a0).max()))
            q, v, a = np.empty(ref.p), np.empty(ref.p), np.empty(ref.p)
            ref.evaluate_into(t, q, v, a)
            assert np.array_equal(q, q0) and np.array_equal(a, a0)


def _foot_rotations(plan: WalkPlan, name: str, times: np.ndarray) -> np.ndarray:
    """(n, 3, 3) world orientation of the leg's foot frame: FK of q_d, then the body pose."""
    leg = plan.robot.leg(name)
    data, fid = leg.model.createData(), leg.model.getFrameId(plan.robot.legs[name].foot)
    poses = plan.body_poses(times)
    out = np.zeros((times.size, 3, 3))
    for k, t in enumerate(times):
        q = plan.references[name].evaluate(float(t))[0]
        pin.framesForwardKinematics(leg.model, data, leg.configuration(q))
        out[k] = pin.XYZQUATToSE3(poses[k]).rotation @ data.oMf[fid].rotation
    return out


def test_stance_foot_spheres_roll_on_their_contact_points(crab_rough):
    """A stance foot's contact point holds; its sphere's centre rolls with the shank.

    Closed form of rolling without slip: the centre moves at ``omega x (c - s)``, so over a
    stance by the integral of it. Checked here against an independent integral: the foot
    frame's orientation by forward kinematics of the references on 400 points, omega from
    the log of each step's relative rotation, against the plan's footholds (horizontally:
    the plan keeps the roll horizontal, see ``rolling_footholds``); and the centre lands on
    its hold.
    """
    plan = crab_rough
    checked, big = 0, 0.0
    for i, name in enumerate(plan.legs):
        f = plan.footholds[name]
        assert f.rolling is not None
        for k in range(f.liftoff.size - 1):  # the stance between two swings
            a, b = f.touchdown[k], min(f.liftoff[k + 1], DURATION)
            times = np.linspace(a, b, 401)
            centre = _foot_points(plan, times)[:, i]
            rot = _foot_rotations(plan, name, times)
            arm = f.frames[k + 1] - f.surface[k + 1]  # r n, contact point to centre
            rolled = np.zeros(3)
            for j in range(times.size - 1):
                omega = pin.log3(rot[j + 1] @ rot[j].T)  # world-frame turn of the step
                rolled += np.cross(omega, arm)
            moved = centre[-1] - centre[0]
            # horizontally (the plan keeps the roll horizontal; its centre's height holds)
            assert np.linalg.norm(moved[:2] - rolled[:2]) \
                < 0.02 * np.linalg.norm(rolled[:2]) + 1e-6
            assert abs(moved[2]) < 1e-6
            assert np.abs(centre[0] - f.frames[k + 1]).max() < 1e-6  # it lands on its hold
            assert plan.stance_table(times[1:-1])[:, i].all()
            checked += 1
            big = max(big, float(np.linalg.norm(rolled[:2])))
    assert checked >= 6
    assert big > 1e-3  # the crab's spheres roll millimetres per stance: a real check


def _surface_point(terrain, frame: np.ndarray, radius: float) -> np.ndarray:
    """The terrain point s with frame = s + radius n(s) horizontally (fixed point)."""
    s = frame.copy()
    for _ in range(20):
        s = frame - radius * terrain.normal(s[0], s[1])
    return s


def test_feet_touch_down_on_the_rough_terrain(crab_rough, rough):
    plan = crab_rough
    count = 0
    for i, name in enumerate(plan.legs):
        r = plan.robot.foot_radius(name)
        assert r > 0
        td = plan.footholds[name].touchdown
        td = td[td <= DURATION]
        feet = _foot_points(plan, td)[:, i]
        for p in feet:
            s = _surface_point(rough, p, r)
            assert abs(s[2] - float(rough.height(s[0], s[1]))) < 1e-6
            count += 1
    assert count >= 12
    heights = np.concatenate([f.surface[:, 2] for f in plan.footholds.values()])
    assert np.ptp(heights) > 0.01  # the steps do land at different heights


def test_swing_clears_the_terrain_at_its_middle(crab_rough, rough):
    plan = crab_rough
    for i, name in enumerate(plan.legs):
        f = plan.footholds[name]
        r = plan.robot.foot_radius(name)
        mids = 0.5 * (f.liftoff + f.touchdown)
        mids = mids[mids <= DURATION]
        feet = _foot_points(plan, mids)[:, i]
        clearance = feet[:, 2] - r - rough.height(feet[:, 0], feet[:, 1])
        assert np.all(clearance >= 0.5 * plan.gait.step_height), (name, clearance)
        assert not plan.stance_table(mids)[:, i].any()


def test_body_walks_sideways_the_commanded_distance(crab_flat):
    plan = crab_flat
    cmd = plan.command
    assert cmd.direction == pytest.approx(math.pi / 2)
    travelled = cmd.speed * (DURATION - 0.5 * cmd.ramp)
    end = plan.body_pose(DURATION)
    assert end[:2] == pytest.approx([0.0, travelled], abs=1e-12)
    assert plan.commanded_displacement(DURATION) == pytest.approx([0, travelled, 0], abs=1e-12)
    # Level, at the standing height above the flat seabed.
    assert end[3:] == pytest.approx([0, 0, 0, 1])
    assert end[2] == pytest.approx(plan.standing[2], abs=1e-12)


def test_body_turns_on_the_closed_form_arc(crab_rough):
    plan = crab_rough
    v, d, w, R = (plan.command.speed, plan.command.direction, plan.command.yaw_rate,
                  plan.command.ramp)
    x0, y0, psi0 = 0.3, -0.2, 0.4
    for t in (0.4, 1.7, DURATION):
        S = t - 0.5 * R if t >= R else R * ((t / R) ** 4 * 2.5 - 3 * (t / R) ** 5
                                            + (t / R) ** 6)
        psi = psi0 + w * S
        x = x0 + v / w * (math.sin(psi + d) - math.sin(psi0 + d))
        y = y0 - v / w * (math.cos(psi + d) - math.cos(psi0 + d))
        pose = plan.body_pose(t)
        assert pose[:2] == pytest.approx([x, y], abs=1e-12)
        assert 2 * math.atan2(pose[5], pose[6]) == pytest.approx(psi, abs=1e-12)
        assert plan.commanded_displacement(t) == pytest.approx([x - x0, y - y0, psi - psi0],
                                                               abs=1e-12)
    # The body's velocity is the command in its own frame (sideways), and the body's
    # rates are the derivatives of its pose.
    position, velocity, acceleration, yaw, rate, _ = plan.body.state(np.array([2.0]))
    c, s = math.cos(yaw[0]), math.sin(yaw[0])
    local = np.array([c * velocity[0, 0] + s * velocity[0, 1],
                      -s * velocity[0, 0] + c * velocity[0, 1]])
    assert local == pytest.approx([0.0, v], abs=1e-12)
    assert rate[0] == pytest.approx(w)
    h = 1e-5
    p = plan.body.state(np.array([2.0 - h, 2.0 + h]))
    assert (p[0][1] - p[0][0]) / (2 * h) == pytest.approx(velocity[0], abs=1e-8)
    assert (p[1][1] - p[1][0]) / (2 * h) == pytest.approx(acceleration[0], abs=1e-6)


def test_body_follows_the_terrain_height(crab_rough, rough):
    plan = crab_rough
    times = np.linspace(0, DURATION, 31)
    z = plan.body_poses(times)[:, 2]
    feet = plan.foot_targets(times)
    under = rough.height(feet[..., 0], feet[..., 1]).mean(axis=1)
    # Within the terrain's roughness of the mean under the feet plus the height.
    assert np.abs(z - plan.command.height - under).max() < 3 * rough.rms


def test_feedforward_is_the_stance_torques_when_every_foot_stands(crab):
    """Liftoffs at 0.5 T and later: every foot stands, fully loaded, before 0.45 T."""
    offsets = {n: 0.5 + 0.08 * k for k, n in enumerate(crab.leg_names)}
    # the period given: these swings overlap (a gait with no foot down at 0.9 T would be
    # dynamic, its period derived from its pendulum time)
    plan = plan_walk(crab, RobotGait(offsets=offsets, duty=0.6, period=1.0), BodyCommand(),
                     FlatTerrain(), 1.0)
    T = plan.gait.period
    nodes = plan.times[(plan.times > 0.05 * T) & (plan.times < 0.4 * T)]
    assert nodes.size > 10
    assert np.all(plan.load_weights(nodes) == 1.0)
    out = np.zeros(len(crab.joint_names))
    data = crab.model.createData()
    for t in nodes[::5]:
        plan.feedforward_into(float(t), out)
        q = plan.configuration(float(t))
        tau, _ = crab.stance_torques(q)
        # less the legs' own gravity, which every law's model torque holds already
        gravity = pin.computeGeneralizedGravity(crab.model, data, q)[6:]
        assert out == pytest.approx(tau - gravity, abs=1e-9)


def test_feedforward_with_buoyancy_of_a_share_of_gravity_scales_by_the_rest(crab_flat, crab):
    """Water lifting 40 % of the weight (a generalized force 0.4 g(q)) leaves 60 % of every
    torque, loaded feet and swinging legs alike (the balance is linear in the load)."""
    data = crab.model.createData()
    wet = plan_walk(crab, crab_flat.gait, crab_flat.command, FlatTerrain(), 1.5,
                    buoyancy=lambda q: 0.4 * pin.computeGeneralizedGravity(crab.model, data, q))
    n = wet.times.size
    assert np.array_equal(wet.times, crab_flat.times[:n])
    # the last two nodes left out: the shorter plan ends its stances there, and a stance's
    # roll rate is a one-sided difference at its end (plan.rolling_footholds)
    m = n - 2
    assert wet.static_table[:m] == pytest.approx(0.6 * crab_flat.static_table[:m], abs=1e-8)
    # the feed-forward is the static torques less the legs' gravity, dry or wet
    gravity = crab_flat.static_table[:m] - crab_flat.feedforward_table[:m]
    assert wet.feedforward_table[:m] == pytest.approx(wet.static_table[:m] - gravity, abs=1e-8)


def test_feedforward_of_a_swing_leg_is_nothing_beyond_its_own_model(crab_flat):
    """A swinging leg holds only its own weight, which its law's model torque holds: the
    static torques are its gravity, the feed-forward zero."""
    plan = crab_flat
    robot = plan.robot
    data = robot.model.createData()
    out = np.zeros(len(robot.joint_names))
    checked = 0
    for k in np.flatnonzero((plan.times > 0.2) & (plan.times < DURATION))[::17]:
        t = float(plan.times[k])
        plan.feedforward_into(t, out)
        g = pin.computeGeneralizedGravity(robot.model, data, plan.configuration(t))
        for i, name in enumerate(plan.legs):
            if not plan.stance(t)[i]:
                index = robot.legs[name].joint_index
                assert out[index] == pytest.approx(0.0, abs=1e-9)
                assert plan.static_table[k][index] == pytest.approx(g[6:][index], abs=1e-9)
                checked += 1
    assert checked > 10


def test_feedforward_is_continuous_across_touchdown_and_liftoff(crab_flat):
    plan = crab_flat
    out_a, out_b = np.zeros(18), np.zeros(18)
    events = plan.schedule.events()
    events = events[(events > 0) & (events < DURATION)]
    assert events.size >= 6
    step = np.abs(np.diff(plan.feedforward_table, axis=0)).max()
    for t in events:
        plan.feedforward_into(t - 1e-7, out_a)
        plan.feedforward_into(t + 1e-7, out_b)
        assert np.abs(out_a - out_b).max() < 1e-3 * max(step, 1.0)
    # The weight of a foot is 0 at touchdown and liftoff.
    w = plan.load_weights(events)
    stance = plan.stance_table(events)
    for k, t in enumerate(events):
        for i, name in enumerate(plan.legs):
            f = plan.footholds[name]
            if np.any(np.isclose(f.touchdown, t)) or np.any(np.isclose(f.liftoff, t)):
                assert w[k, i] == pytest.approx(0.0, abs=1e-12)
            elif not stance[k, i]:
                assert w[k, i] == 0.0


@pytest.mark.parametrize("pattern", [GaitPattern.WAVE, GaitPattern.RIPPLE])
def test_wave_and_ripple_keep_the_com_inside_the_support(crab, pattern):
    plan = plan_walk(crab, RobotGait(pattern), BodyCommand(), FlatTerrain(), 2.5, grid=0.01)
    T = plan.gait.period
    times = np.linspace(2.5 - T, 2.5, 60)  # a whole cycle at full speed
    margins = plan.stability_margins(times)
    assert margins.min() > 0.05, margins.min()


def test_initial_configuration_stands_on_the_terrain(crab_rough, rough):
    plan = crab_rough
    q0 = plan.initial_configuration()
    robot = plan.robot
    assert q0[:2] == pytest.approx([0.3, -0.2])
    feet = robot.foot_positions(q0)
    gaps = []
    for name in plan.legs:
        s = _surface_point(rough, feet[name], robot.foot_radius(name))
        gaps.append(s[2] - float(rough.height(s[0], s[1])))
    assert min(gaps) == pytest.approx(0.0, abs=1e-12)
    assert max(gaps) < 1e-3
    q, _, _ = plan.joint_references(0.0)
    assert q == pytest.approx(q0[7:])


def test_solo12_walks_with_a_trot(solo_flat):
    plan = solo_flat
    assert plan.gait.offsets["FL"] == plan.gait.offsets["HR"]
    assert plan.body_pose(DURATION)[1] == pytest.approx(0.05 * (DURATION - 0.5), abs=1e-12)
    json.dumps(plan.describe())
    assert plan.describe()["nodes"] == plan.times.size


@pytest.mark.parametrize("kwargs", [{"speed": -0.1}, {"height": -0.2}, {"height": 0.0},
                                    {"ramp": -1.0}, {"yaw_rate": float("inf")}])
def test_bad_commands_are_named_errors(kwargs):
    with pytest.raises(ParameterError):
        BodyCommand(**kwargs)


def test_bad_plans_are_named_errors(crab):
    gait, cmd, flat = RobotGait(), BodyCommand(), FlatTerrain()
    with pytest.raises(ParameterError, match="duration"):
        plan_walk(crab, gait, cmd, flat, -1.0)
    with pytest.raises(ParameterError, match="grid"):
        plan_walk(crab, gait, cmd, flat, 1.0, grid=0.0)
    with pytest.raises(ParameterError, match="limit"):
        plan_walk(crab, gait, cmd, flat, 1e4, grid=1e-3)
    with pytest.raises(GaitError, match="unknown leg"):
        plan_walk(crab, RobotGait(offsets={"L1": 0.0, "Z": 0.5}), cmd, flat, 1.0)
    with pytest.raises(ParameterError, match="Terrain"):
        plan_walk(crab, gait, cmd, "flat", 1.0)
    # The body 0.6 m above the seabed: no leg reaches down.
    with pytest.raises(WorkspaceError, match=r"leg '\w+'.*t = 0 s.*foot target"):
        plan_walk(crab, gait, BodyCommand(height=0.6), flat, 1.0)


def test_a_joint_limit_on_the_path_is_a_named_error(crab):
    """A coxa held within +-0.02 rad cannot swing the foot through a 6 cm sideways stroke."""
    model = crab.model.copy()
    i = model.joints[model.getJointId("L1_coxa_yaw")].idx_q
    model.lowerPositionLimit[i], model.upperPositionLimit[i] = -0.02, 0.02
    tight = Robot.from_model(model, crab.visual_model, crab.collision_model,
                             standing_angles=crab.standing_angles)
    with pytest.raises(WorkspaceError,
                       match=r"leg 'L1' needs joint 'L1_coxa_yaw' at .* outside its limits "
                             r".*at t = .* s, foot target \["):
        plan_walk(tight, RobotGait(), BodyCommand(), FlatTerrain(), 2.0)


def test_a_singular_standing_posture_given_is_refused():
    solo = example_robot("solo12")
    with pytest.raises(WorkspaceError, match="leg 'FL'.*singular"):
        plan_walk(solo, RobotGait(), BodyCommand(), FlatTerrain(), 0.5, standing=[0.0] * 12)


@pytest.mark.parametrize("name", ["crab_rough", "solo_flat"])
def test_joint_rates_move_the_foot_as_the_planned_target_moves_in_the_body(name, request):
    """J v_d and J a_d + Jdot v_d (Pinocchio) equal the finite-difference velocity and
    acceleration of the target in the body frame (pose(t)^-1 * world target(t)): the body's
    motion and turn enter the legs' rates."""
    plan = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    times = rng.uniform(0.2, DURATION - 0.2, 200)
    # Away from the nodes, where the path's jerk may jump (the difference would see it).
    gap = np.abs(times[:, None] - plan.times[None, :]).min(axis=1)
    times = times[gap > 1e-3][:25]
    h = 1e-5  # the trot's fast swings (solo_flat): the differences' h^2 error

    def body_target(t: float) -> np.ndarray:
        poses = plan.body_poses(np.array([t]))
        world = plan.foot_targets(np.array([t]))[0]
        inverse = pin.XYZQUATToSE3(poses[0]).inverse()
        return np.array([inverse * p for p in world])

    moving = 0
    for t in times:
        m, c, p = body_target(t - h), body_target(t), body_target(t + h)
        velocity, acceleration = (p - m) / (2 * h), (p - 2 * c + m) / h ** 2
        for i, leg_name in enumerate(plan.legs):
            leg = plan.robot.leg(leg_name)
            data = leg.model.createData()
            fid = leg.model.getFrameId(plan.robot.legs[leg_name].foot)
            q, v, a = plan.references[leg_name].evaluate(float(t))
            pin.forwardKinematics(leg.model, data, leg.configuration(q), v, a)
            frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            # to the grid's interpolation, relative to a fast swing's (a trot's foot at
            # 0.2 m/s, 37 m/s^2)
            assert pin.getFrameVelocity(leg.model, data, fid, frame).linear \
                == pytest.approx(velocity[i], abs=1e-6 + 1e-5 * np.abs(velocity[i]).max())
            scale = 1.0 + float(np.abs(acceleration[i]).max())
            assert pin.getFrameClassicalAcceleration(leg.model, data, fid, frame).linear \
                == pytest.approx(acceleration[i], abs=2e-4 * scale)
            moving += np.linalg.norm(velocity[i]) > 0.01
    assert moving > 10


def test_settle_stands_on_every_foot_before_the_first_step():
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.robot.bundled import crab_robot

    robot = crab_robot()
    plan = plan_walk(robot, RobotGait(), BodyCommand(), FlatTerrain(), 3.0, grid=0.02,
                     settle=1.0)
    before = np.linspace(0.0, 0.999, 50)
    assert plan.stance_table(before).all()  # every foot down until the settle ends
    poses = plan.body_poses(before)
    np.testing.assert_allclose(poses, np.broadcast_to(poses[0], poses.shape), atol=1e-12)
    assert not plan.stance_table(np.linspace(1.0, 2.0, 200)).all()  # then it steps
    moved = plan.commanded_displacement(3.0)
    assert moved[1] > 0.1  # and walks sideways


def test_vectorised_plan_signals_equal_the_scalar_ones(crab_flat):
    times = np.linspace(0.0, DURATION, 17)
    np.testing.assert_allclose(crab_flat.commanded_displacements(times),
                               [crab_flat.commanded_displacement(t) for t in times], atol=1e-14)
    np.testing.assert_allclose(crab_flat.body_poses(times),
                               [crab_flat.body_pose(t) for t in times], atol=1e-14)
    assert np.array_equal(crab_flat.stance_table(times), [crab_flat.stance(t) for t in times])


def test_a_robot_with_planar_legs_plans_and_its_rates_move_the_foot():
    """solo's two-joint legs under the three-row foot task (J is 3 x 2): the plan's
    pseudo-inverse takes the thin SVD (it raised numpy's matmul error), and its joint rates
    move the foot at the target's velocity (the legs' plane holds it)."""
    from uwrctl_pin.scenario.robot_walk import RobotWalkScenario, prepare_walk

    plan = prepare_walk(RobotWalkScenario(name="solo-trot", robot="solo", gait="tripod",
                                          speed=0.1, duration=1.5, density=0.0,
                                          direction_deg=0.0), clearance_every=0).plan
    times = np.random.default_rng(3).uniform(0.1, 1.4, 20)
    # between the nodes the references are quintic Hermites: a few microns off the targets
    # since the body's balance (plan_balance) moves it at the gait's harmonics
    assert np.abs(_foot_points(plan, times) - plan.foot_targets(times)).max() < 1e-5
    h = 1e-6
    for ref in plan.references.values():
        assert ref.p == 2
        for t in times[:5]:
            qm, qp = ref.evaluate(t - h)[0], ref.evaluate(t + h)[0]
            np.testing.assert_allclose((qp - qm) / (2 * h), ref.evaluate(t)[1], atol=1e-5)


def _momentum(plan, inertia, times):
    """(n, 3) the legs' momentum in the body (world frame) and the body's balance rate."""
    robot = plan.robot
    P = np.zeros((times.size, 3))
    for k, t in enumerate(times):
        q = plan.configuration(float(t))
        pose, velocity, omega = plan.body_motion(float(t))[:3]
        R = pin.Quaternion(pose[6], pose[3], pose[4], pose[5]).toRotationMatrix()
        v = np.zeros(robot.nv)
        v[:3], v[3:6] = R.T @ velocity, R.T @ omega
        for name, ref in plan.references.items():
            v[robot.legs[name].v_index] = ref.evaluate(float(t))[1]
        M = inertia(q)
        P[k] = R @ (M[:3, 6:] @ v[6:])
        if plan.body.balance is not None:  # the body's own balancing momentum
            P[k] += R @ M[:3, :3] @ R.T @ plan.body.balance.evaluate(float(t))[1][0]
    return P


def test_the_body_balances_the_legs_momentum(crab):
    """plan_balance: along the plan, the legs' momentum in the body (with the water's added
    mass: the plant's inertia) plus the body's balancing shift is far smoother than the legs'
    alone. Tripod in seawater: the swings' rhythm left at a fifth or less, vertically (the
    feet's normal load) and along the walk; the shift is centimetres and oscillates about 0;
    dry, the plant's inertia is Pinocchio's crba."""
    from uwrctl_pin.effects.water.medium import Water
    from uwrctl_pin.plants.robot_plant import RobotPlant

    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(crab, terrain=terrain, water=Water(1025.0))
    gait = RobotGait(GaitPattern.TRIPOD)
    kwargs = dict(settle=0.5, buoyancy=plant.buoyancy)
    balanced = plan_walk(crab, gait, BodyCommand(), terrain, 4.0, inertia=plant.inertia,
                         **kwargs)
    plain = plan_walk(crab, gait, BodyCommand(), terrain, 4.0, **kwargs)
    assert plain.body.balance is None and balanced.body.balance is not None
    times = np.linspace(2.0, 3.5, 301)  # walking, away from the ends
    before, after = (_momentum(p, plant.inertia, times) for p in (plain, balanced))
    swing = before - before.mean(axis=0)
    left = after - after.mean(axis=0)
    for axis in (1, 2):  # along the walk (sideways, y) and up
        assert swing[:, axis].std() > 0.3  # kg m/s: a real rhythm (0.53 and 2.1 measured)
        assert left[:, axis].std() < 0.2 * swing[:, axis].std(), axis
    shift = balanced.body.balance.offsets
    assert 1e-3 < np.abs(shift).max() < 0.03 and np.abs(shift.mean(axis=0)).max() < 2e-3
    # before the first liftoff nothing swings: under a millimetre (the shift's own
    # smoothing, a Gaussian of half a period, reaches a little into the stand)
    still = balanced.body.balance.evaluate(np.linspace(0.0, 0.2, 5))[0]
    assert np.abs(still).max() < 1e-3
    dry = RobotPlant.from_robot(crab, terrain=terrain)
    q = balanced.configuration(2.0)
    M = dry.inertia(q)
    data = crab.model.createData()
    pin.crba(crab.model, data, q)
    np.testing.assert_allclose(M, np.triu(data.M) + np.triu(data.M, 1).T, atol=1e-12)
    with pytest.raises(ParameterError, match="inertia"):
        plan_walk(crab, gait, BodyCommand(), terrain, 1.0, inertia="M")
