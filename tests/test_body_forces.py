"""The contact-force QP (locomotion/body_forces.py) against closed forms, and the body layer.

Each case is a problem whose answer is known exactly: the weight on a symmetric stance,
the lever rule on three feet, the projection onto the friction pyramid's facet, a moment
one foot cannot make, the least-norm distribution of Robot.stance_torques; then the body
layer wired into the loop: its torques are -J^T f of the QP's forces, it refuses the
compiled engine by name, and its effect (the QP's forces) reaches the plant's feet.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.exceptions import GaitError, ParameterError
from uwrctl_pin.locomotion.body_forces import distribute_forces, wrench_matrix

MU = 0.5
K = 8
INNER = MU * math.cos(math.pi / K)


def _square(h=0.3, a=0.25, b=0.2):
    return np.array([[a, b, -h], [a, -b, -h], [-a, b, -h], [-a, -b, -h]])


def test_wrench_matrix_is_the_total_force_and_moment():
    rng = np.random.default_rng(0)
    P, f, c = rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), rng.normal(size=3)
    made = wrench_matrix(P, c) @ f.ravel()
    assert np.allclose(made, np.r_[f.sum(0), np.cross(P - c, f).sum(0)], atol=1e-14)


def test_a_symmetric_stance_carries_the_weight_in_equal_shares():
    weight = 153.7
    d = distribute_forces(_square(), np.zeros(3), [0, 0, weight, 0, 0, 0], MU)
    assert d.forces[:, 2].sum() == pytest.approx(weight, rel=1e-5)
    assert np.allclose(d.forces[:, 2], weight / 4, rtol=1e-5)
    assert np.abs(d.forces[:, :2]).max() < 1e-6 * weight
    assert np.abs(d.residual[:3]).max() < 1e-4 and np.abs(d.residual[3:]).max() < 1e-4


def test_three_feet_take_the_unique_statics_solution():
    # Non-collinear feet, the weight at the CoM: vertical forces by the lever rule (the
    # CoM's barycentric coordinates), the least-norm solution and the statics' only
    # vertical one.
    P = np.array([[0.3, 0.1, -0.25], [-0.2, 0.25, -0.25], [-0.1, -0.3, -0.25]])
    com = np.array([0.02, 0.01, 0.0])
    weight = 100.0
    B = np.vstack([P[:, :2].T, np.ones(3)])
    lam = np.linalg.solve(B, np.r_[com[:2], 1.0])
    assert np.all(lam > 0)
    d = distribute_forces(P, com, [0, 0, weight, 0, 0, 0], MU)
    assert np.allclose(d.forces[:, 2], weight * lam, rtol=1e-5)
    assert np.abs(d.forces[:, :2]).max() < 1e-5 * weight


def test_a_tangential_force_beyond_the_cone_is_projected_onto_the_facet():
    weight, push = 100.0, 80.0  # 80 N > mu' x 100 N = 46.2 N
    P = _square(h=0.0)  # feet at the CoM's height: tangential forces make no tilt moment
    d = distribute_forces(P, np.zeros(3), [push, 0, weight, 0, 0, 0], MU, facets=K)
    total = d.forces.sum(axis=0)
    # The Euclidean projection of (F_t, F_n) onto f_t = mu' f_n (W = I on forces).
    scale = (push * INNER + weight) / (1 + INNER ** 2)
    assert total[0] == pytest.approx(INNER * scale, rel=1e-4)
    assert total[2] == pytest.approx(scale, rel=1e-4)
    assert np.all(d.forces[:, 0] <= INNER * d.forces[:, 2] + 1e-6)  # on the facet
    assert d.residual[0] == pytest.approx(INNER * scale - push, rel=1e-4)  # reported
    assert np.all(d.active)
    # Inside the cone it is not clipped.
    d = distribute_forces(P, np.zeros(3), [30.0, 0, weight, 0, 0, 0], MU, facets=K)
    assert d.forces.sum(axis=0)[0] == pytest.approx(30.0, rel=1e-5)


def test_one_foot_cannot_make_a_yaw_moment_and_the_residual_says_so():
    P = np.array([[0.0, 0.0, -0.3]])  # one foot below the CoM
    d = distribute_forces(P, np.zeros(3), [0, 0, 50.0, 0, 0, 4.0], MU)
    assert d.forces[0, 2] == pytest.approx(50.0, rel=1e-5)
    assert d.residual[5] == pytest.approx(-4.0, rel=1e-6)
    assert np.abs(d.residual[:5]).max() < 1e-3


def test_the_feet_never_pull_and_keep_f_min():
    # A floating robot (buoyancy above its weight) asks the feet to pull: they give f_min.
    d = distribute_forces(_square(), np.zeros(3), [0, 0, -40.0, 0, 0, 0], MU, f_min=2.0)
    assert np.allclose(d.forces[:, 2], 2.0, rtol=1e-6)
    assert d.residual[2] == pytest.approx(8.0 + 40.0, rel=1e-6)
    # A foot of load 0 is left out; a load scales f_min.
    d = distribute_forces(_square(), np.zeros(3), [0, 0, 100.0, 0, 0, 0], MU, f_min=4.0,
                          loads=[1.0, 1.0, 1.0, 0.0])
    assert np.all(d.forces[3] == 0.0)


def test_bad_inputs_are_named():
    with pytest.raises(ParameterError, match="mu"):
        distribute_forces(_square(), np.zeros(3), np.zeros(6), 0.0)
    with pytest.raises(ParameterError, match="facets"):
        distribute_forces(_square(), np.zeros(3), np.zeros(6), MU, facets=2)
    with pytest.raises(ParameterError, match="loads"):
        distribute_forces(_square(), np.zeros(3), np.zeros(6), MU, loads=[1, 1])
    with pytest.raises(ParameterError, match="loads"):
        distribute_forces(_square(), np.zeros(3), np.zeros(6), MU, loads=[1, 1, 1, 1.01])
    # a weight one rounding above 1 (a quintic ramp's end) is 1, the same solution
    w = np.array([0.0, 0.0, 40.0, 0.0, 0.0, 0.0])
    exact = distribute_forces(_square(), np.zeros(3), w, MU, loads=[1.0, 1.0, 1.0, 1.0])
    rounded = distribute_forces(_square(), np.zeros(3), w, MU,
                                loads=[1.0, np.nextafter(1.0, 2.0), 1.0, 1.0])
    assert np.array_equal(exact.forces, rounded.forces)
    with pytest.raises(ParameterError, match="points"):
        distribute_forces(np.zeros((4, 2)), np.zeros(3), np.zeros(6), MU)


# ---------------------------------------------------------------------- on a robot
@pytest.fixture(scope="module")
def crab():
    from uwrctl_pin.robot import crab_robot

    return crab_robot()


def test_a_standing_robot_carries_its_weight_less_buoyancy_as_stance_torques(crab):
    from uwrctl_pin.effects.water.medium import Water
    from uwrctl_pin.plants.robot_plant import RobotPlant

    plant = RobotPlant.from_robot(crab, water=Water(1025.0))
    q = crab.standing_configuration()
    buoyancy = plant.buoyancy(q)
    submerged = crab.total_mass * 9.81 - buoyancy[2]
    assert 0.25 * crab.total_mass * 9.81 < submerged < 0.5 * crab.total_mass * 9.81
    tau, forces = crab.stance_torques(q, generalized_force=buoyancy)
    com = pin.centerOfMass(crab.model, crab.model.createData(), q)
    feet = crab.foot_positions(q)
    points = np.array([feet[n] for n in crab.leg_names])
    # The wrench the feet make: the weight less the buoyancy, its moment about the CoM.
    M_b = buoyancy[3:6] + np.cross(q[:3] - com, buoyancy[:3])
    w = np.r_[-crab.total_mass * crab.model.gravity.linear - buoyancy[:3], -M_b]
    d = distribute_forces(points, com, w, MU, eps=1e-9)
    assert d.forces[:, 2].sum() == pytest.approx(submerged, rel=1e-6)
    least_norm = np.array([forces[n] for n in crab.leg_names])
    assert np.allclose(d.forces, least_norm, atol=1e-4 * submerged)


def test_the_body_layer_torques_are_minus_j_transpose_f(crab):
    from uwrctl_pin.control import NonsingularPPTSMC
    from uwrctl_pin.control.performance import ExponentialPerformance
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.effects.water.medium import Water
    from uwrctl_pin.locomotion.body_control import BodyController
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.loop import simulate_robot
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.plants.robot_plant import RobotPlant
    from uwrctl_pin.scenario.robot_walk import ROBOT_GAINS

    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(crab, terrain=terrain, water=Water(1025.0))
    plan = plan_walk(crab, RobotGait(), BodyCommand(speed=0.0), terrain, 0.3, grid=0.02,
                     settle=0.3, buoyancy=plant.buoyancy)
    body = BodyController(crab, plan, MU, buoyancy=plant.buoyancy)
    q = plan.initial_configuration()
    out = np.zeros(len(crab.joint_names))
    body.feedforward_into(0.0, q, np.zeros(crab.nv), out)
    # Standing still as planned (no error): the QP's forces are the plan's least-norm ones,
    # so the torques are the plan's feed-forward (both: -J^T f - buoyancy on the joints).
    planned = np.zeros_like(out)
    plan.feedforward_into(0.0, planned)
    assert np.allclose(out, planned, atol=2e-3 * np.abs(planned).max())
    assert np.allclose(body.last.forces[:, 2].sum(), body.last_wrench[2], rtol=1e-4)
    controllers = {leg: NonsingularPPTSMC(crab.leg(leg),
                                          performance=ExponentialPerformance(0.3, 1.0, 0.03),
                                          **ROBOT_GAINS["nonsingular"]) for leg in crab.legs}
    with pytest.raises(ParameterError, match="feed-forward"):
        simulate_robot(crab, plan, controllers, plant, 0.3, body=body, feedforward="none")
    run = simulate_robot(crab, plan, controllers, plant, 0.3, body=body, log_every=1,
                         engine="python")
    assert run.info["engine"] == "python"
    assert run.info["body"]["solves"] == 1 + 300  # the call above, then one per 1 ms tick
    assert run.kept
    # Its effect reaches the plant: the feet carry the submerged weight the QP asked.
    late = run.foot_force[-50:, :, 2].sum(axis=1).mean()
    assert late == pytest.approx(body.last.forces[:, 2].sum(), rel=0.05)


def test_sway_keeps_a_margin_in_each_swing_and_is_refused_on_a_trot():
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.locomotion.gait import GaitPattern, RobotGait
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.robot import example_robot

    robot = example_robot("solo12", geometry=False)
    kwargs = dict(grid=0.02, settle=0.5)
    wave = RobotGait(pattern=GaitPattern.WAVE)
    command = BodyCommand(speed=0.05, direction=0.0)
    flat = plan_walk(robot, wave, command, FlatTerrain(), 2.5, **kwargs)
    sway = plan_walk(robot, wave, command, FlatTerrain(), 2.5, sway=0.5, **kwargs)
    T, duty = sway.gait.period, sway.gait.duty
    # The middle of each swing: the CoM inside the support triangle by a margin.
    mids = np.concatenate([f.liftoff for f in sway.footholds.values()]) + 0.5 * (1 - duty) * T
    mids = mids[(mids > 0.6) & (mids < 2.4)]
    without, with_sway = flat.stability_margins(mids), sway.stability_margins(mids)
    assert without.max() < 0.005  # the crawl's CoM sits on a diagonal: no margin
    assert with_sway.min() > 0.01  # cm inside every triangle
    # The footholds stay where the unshifted body puts them; the body moves smoothly.
    for name in robot.leg_names:
        assert np.allclose(sway.footholds[name].frames, flat.footholds[name].frames)
    t = np.linspace(0.0, 2.5, 2001)
    o, do, ddo = sway.body.sway.evaluate(t)
    assert np.abs(np.diff(o, axis=0)).max() <= np.abs(do).max() * (t[1] - t[0]) * 1.01
    with pytest.raises(GaitError, match="one leg swinging at a time"):
        plan_walk(robot, RobotGait(pattern=GaitPattern.TRIPOD), command, FlatTerrain(), 2.5,
                  sway=0.5, **kwargs)


def test_the_weight_centre_is_the_com_dry_and_moves_against_the_buoyancy_wet():
    from uwrctl_pin.locomotion.plan import weight_centre
    from uwrctl_pin.robot import example_robot

    robot = example_robot("solo12", geometry=False)
    q = robot.standing_configuration()
    com = pin.centerOfMass(robot.model, robot.model.createData(), q)
    assert np.allclose(weight_centre(robot, q), com)
    assert np.allclose(weight_centre(robot, q, lambda q: np.zeros(robot.nv)), com)
    # a buoyancy B (up) acting at a point b beside the CoM: the net weight W - B acts at
    # (W c - B b) / (W - B), horizontally (the body level: its frame is the world's)
    W = robot.total_mass * 9.81
    for B, b in ((0.4 * W, com + [0.03, -0.02, 0.05]), (0.9 * W, com + [-0.01, 0.0, 0.0])):
        arm = b - q[:3]
        force = np.array([0.0, 0.0, B])

        def buoyancy(q, force=force, arm=arm):
            out = np.zeros(robot.nv)
            out[:3], out[3:6] = force, np.cross(arm, force)
            return out

        expected = (W * com[:2] - B * b[:2]) / (W - B)
        centre = weight_centre(robot, q, buoyancy)
        assert np.allclose(centre[:2], expected, atol=1e-12) and centre[2] == com[2]
    # a robot its buoyancy lifts has no weight to place: the CoM
    lift = np.r_[0.0, 0.0, 2 * W, np.zeros(robot.nv - 3)]
    assert np.allclose(weight_centre(robot, q, lambda q: lift), com)


def test_the_body_table_parses_and_names_a_bad_key():
    from uwrctl_pin.exceptions import ScenarioError
    from uwrctl_pin.scenario.robot_walk import parse_robot_scenario

    scenario = parse_robot_scenario({"gait": "wave", "body": {"controller": "qp",
                                                              "sway": 0.5}})
    assert scenario.body.controller == "qp" and scenario.body.sway == 0.5
    assert parse_robot_scenario({}).body.controller is None  # derived from the walk
    with pytest.raises(ScenarioError, match="swya"):
        parse_robot_scenario({"body": {"swya": 0.5}})
    with pytest.raises(ScenarioError, match="body.controller"):
        parse_robot_scenario({"body": {"controller": "mpc"}})


def test_the_body_layer_and_sway_are_derived_where_not_given():
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.locomotion.gait import GaitPattern, RobotGait
    from uwrctl_pin.locomotion.plan import BodyCommand
    from uwrctl_pin.scenario.robot_walk import (
        RobotWalkScenario,
        run_robot_walk,
        scenario_robot,
        walk_plan,
    )

    # the crab's tripod: no sway, no layer (its walks as before), and the outcome says so
    crab = run_robot_walk(RobotWalkScenario(name="c", duration=0.05), clearance_every=0)
    assert crab.scenario.body.controller == "none" and crab.scenario.body.sway == 0.0
    assert "body" not in crab.run.info
    # go1's crawl in seawater: its CoM on a diagonal, so it sways, and its period is
    # lengthened until the sway's peak acceleration is within half of what the feet's
    # friction gives the body and the water it moves (mu W_sub / (m + m_A))
    walk = RobotWalkScenario(name="g", robot="go1", gait="wave", speed=0.05, duration=6.0,
                             direction_deg=0.0)
    robot = scenario_robot(walk)
    plan, sway = walk_plan(walk, robot, RobotGait(pattern=GaitPattern.WAVE),
                           BodyCommand(speed=0.05, direction=0.0), FlatTerrain())
    assert sway == 0.5 and plan.body.sway is not None
    pendulum = RobotGait(pattern=GaitPattern.WAVE).resolve(robot).period
    assert plan.gait.period > pendulum
    from uwrctl_pin.effects.current_limit import current_limit

    still = current_limit(robot, 0.0, density=walk.density)
    assert 5.0 < still.added_mass[1] < 6.0  # sideways, 41 % of go1's 13.1 kg
    limit = 0.5 * walk.mu * still.submerged_weight / (robot.total_mass
                                                     + max(still.added_mass[:2]))
    assert plan.body.sway.peak_acceleration(until=walk.duration) <= limit * 1.02
    # the sway's hold after the last swing comes to rest over a knot interval, not at
    # twice the walk's peak (which lengthened a 30 s walk's period over an 8 s one's)
    times = plan.body.sway.times
    assert times[-1] - times[-2] >= 0.99 * (times[-2] - times[-3])
    assert plan.body.sway.peak_acceleration() <= limit * 1.02
    # the trot: no support polygon while a diagonal swings, so the body layer by default
    trot = run_robot_walk(RobotWalkScenario(name="t", robot="go1", gait="tripod", speed=0.1,
                                            duration=0.05, direction_deg=0.0),
                          clearance_every=0)
    assert trot.scenario.body.controller == "qp" and trot.scenario.body.sway == 0.0


def test_the_body_layer_rate_is_derived_from_the_tick():
    from uwrctl_pin.exceptions import ScenarioError
    from uwrctl_pin.scenario.body import BODY_RATE, BodySpec, body_every

    assert BODY_RATE == 50.0
    assert body_every(None, 1e-3) == 20 and body_every(None, 2e-3) == 10
    assert body_every(None, 0.05) == 1  # a tick longer than the rate's period: every tick
    assert body_every(3, 1e-3) == 3  # given: kept
    assert BodySpec().every is None
    with pytest.raises(ScenarioError, match="body.every"):
        BodySpec(every=0)


def test_the_default_body_layer_follows_the_gait():
    # qp where the body is moved by the feet's forces (robot_walk.body_layer_for): a sway,
    # a dynamic gait, swings at 3 times the body's speed or faster; none for the six-legged
    # tripod and ripple, every bundled crab scenario
    from uwrctl_pin.locomotion.gait import GaitPattern, RobotGait
    from uwrctl_pin.robot import crab_robot, example_robot
    from uwrctl_pin.scenario.robot_walk import body_layer_for

    crab, go1 = crab_robot(), example_robot("go1")
    for pattern, sway, robot, layer in [
            (GaitPattern.TRIPOD, 0.0, crab, "none"), (GaitPattern.RIPPLE, 0.0, crab, "none"),
            (GaitPattern.WAVE, 0.0, crab, "qp"),  # beta 5/6: feet at 5 times the body
            (GaitPattern.TRIPOD, 0.0, go1, "qp"),  # the trot: two feet down
            (GaitPattern.WAVE, 0.5, go1, "qp"), (GaitPattern.TRIPOD, 0.5, crab, "qp")]:
        assert body_layer_for(RobotGait(pattern).resolve(robot), sway) == layer, pattern
    # the ratio's edge: duty 0.75 swings at exactly 3 times, 0.74 under it
    assert body_layer_for(RobotGait(GaitPattern.TRIPOD, duty=0.75).resolve(crab), 0.0) == "qp"
    assert body_layer_for(RobotGait(GaitPattern.TRIPOD, duty=0.74).resolve(crab), 0.0) == "none"


def test_in_a_current_the_plan_and_the_body_layer_hold_its_drag(crab):
    """Standing still in a 0.45 m/s current: the plan's feed-forward (water_force at the
    planned state) and the body layer's torques (water_force at the measured state, the
    same one here) agree, the feet's forces hold the drag current_limit gives (the same
    water model), and without the drag the plan's feed-forward is the still-water one."""
    from uwrctl_pin.effects.current_limit import current_limit
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.effects.water.medium import ConstantCurrent, Water
    from uwrctl_pin.locomotion.body_control import BodyController
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.plants.robot_plant import RobotPlant

    U = 0.45
    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(crab, terrain=terrain, water=Water(
        1025.0, current=ConstantCurrent((U, 0.0, 0.0))))
    kwargs = dict(grid=0.02, settle=0.3, buoyancy=plant.buoyancy)
    plan = plan_walk(crab, RobotGait(), BodyCommand(speed=0.0), terrain, 0.3,
                     water_force=plant.water_force, **kwargs)
    body = BodyController(crab, plan, MU, buoyancy=plant.buoyancy,
                          water_force=plant.water_force)
    q = plan.initial_configuration()
    out, planned = np.zeros(len(crab.joint_names)), np.zeros(len(crab.joint_names))
    body.feedforward_into(0.0, q, np.zeros(crab.nv), out)
    plan.feedforward_into(0.0, planned)
    # Up to the tangential forces' moment r x F_t: the plan's balance puts the feet's forces
    # at the spheres' centres (robot.stance_torques), the layer at their contact points,
    # r = 2 cm below (5 N a foot here: 0.1 N m); still water has no tangential force and
    # agrees to 2e-3 (test_the_body_layer_torques_are_minus_j_transpose_f).
    radius = max(crab.foot_radius(n) for n in crab.legs)
    assert np.abs(out - planned).max() < 2.0 * radius * 0.5 * np.abs(planned).max()
    assert np.abs(out - planned).max() > 1e-3  # the moment is there: the check could fail
    drag = current_limit(crab, U, direction=(1.0, 0.0, 0.0), density=1025.0).drag
    assert drag > 20.0
    np.testing.assert_allclose(body.last.forces[:, 0].sum(), -drag, rtol=1e-4)
    # the water's force ignoring v and the current is the buoyancy: the still-water plan
    static = plan_walk(crab, RobotGait(), BodyCommand(speed=0.0), terrain, 0.3, **kwargs)
    same = plan_walk(crab, RobotGait(), BodyCommand(speed=0.0), terrain, 0.3,
                     water_force=lambda q, v: plant.buoyancy(q), **kwargs)
    np.testing.assert_array_equal(same.feedforward_table, static.feedforward_table)
    assert not np.allclose(plan.feedforward_table, static.feedforward_table)
    with pytest.raises(ParameterError, match="water_force"):
        plan_walk(crab, RobotGait(), BodyCommand(speed=0.0), terrain, 0.3, water_force=1.0)
    with pytest.raises(ParameterError, match="water_force"):
        BodyController(crab, plan, MU, water_force="drag")


def test_a_strong_current_gets_the_body_layer():
    # robot_walk.body_layer_for: qp from BODY_LAYER_CURRENT_SHARE of the feet's friction;
    # the crab's tripod at 0.9 of its critical current has (0.9)^2 of it, up to the lift
    from uwrctl_pin.locomotion.gait import GaitPattern, RobotGait
    from uwrctl_pin.robot import crab_robot
    from uwrctl_pin.scenario.robot_walk import (
        BODY_LAYER_CURRENT_SHARE,
        body_layer_for,
        current_share,
        load_robot_scenario,
        scenario_robot,
    )

    walk = load_robot_scenario("crab-robot-walk")
    robot = scenario_robot(walk)
    tripod = RobotGait(GaitPattern.TRIPOD).resolve(crab_robot())
    assert current_share(walk, robot) == 0.0  # still water
    assert current_share(walk.replace(density=0.0, current=(1.0, 0.0, 0.0)), robot) == 0.0
    from uwrctl_pin.effects.current_limit import current_limit

    critical = current_limit(robot, 0.0, density=walk.density, mu=walk.mu).critical
    share = current_share(walk.replace(current=(0.9 * critical, 0.0, 0.0)), robot)
    assert share == pytest.approx(0.81, rel=0.03)
    assert body_layer_for(tripod, 0.0, share) == "qp"
    assert body_layer_for(tripod, 0.0, BODY_LAYER_CURRENT_SHARE) == "qp"
    assert body_layer_for(tripod, 0.0, 0.99 * BODY_LAYER_CURRENT_SHARE) == "none"
    # crab-robot-rough's 0.3 m/s current stays under it: its walk keeps the plan's torques
    rough = load_robot_scenario("crab-robot-rough")
    assert current_share(rough, scenario_robot(rough)) < BODY_LAYER_CURRENT_SHARE
