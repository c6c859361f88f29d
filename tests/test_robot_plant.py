"""The whole-robot plant (plants/robot_plant.py, plants/robot_kernel.py), each property
against its closed form or a reference: Pinocchio's aba and its CRBA path, pin.integrate,
conservation of momentum, neutral buoyancy, the seabed's statics and Coulomb on a slope."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.contact import contact_sized_for_load
from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed, SlopeTerrain
from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.effects.water.effect import joint_tables, link_tables
from uwrctl_pin.effects.water.kernel import ENV_WIDTH, WORK_WIDTH, pack, water_stage
from uwrctl_pin.effects.water.medium import Water
from uwrctl_pin.exceptions import (
    FootFrameError,
    JointSelectionError,
    ParameterError,
    ShapeError,
)
from uwrctl_pin.legs.robots import example_robot_data_share, example_robot_urdf
from uwrctl_pin.plants import robot_kernel as rk
from uwrctl_pin.plants.robot_plant import (
    ReferenceRobotPlant,
    RobotPlant,
    free_flyer_model,
    merged_by_joint,
)
from uwrctl_pin.robot.bundled import crab_robot

SOLO_FEET = [f"{leg}_FOOT" for leg in ("FL", "FR", "HL", "HR")]


@pytest.fixture(scope="module")
def solo12():
    path, _ = example_robot_urdf("solo12")
    model, geometry = free_flyer_model(path, [example_robot_data_share()])
    return model, geometry, SOLO_FEET, np.zeros(4)


@pytest.fixture(scope="module")
def crab():
    robot = crab_robot()
    feet = [robot.legs[n].foot for n in robot.legs]
    radii = np.array([robot.foot_radius(n) for n in robot.legs])
    return robot.model, robot.collision_model, feet, radii, robot


@pytest.fixture(params=["solo12", "crab"])
def robot(request, solo12, crab):
    return (solo12 if request.param == "solo12" else crab[:4])


def _random_state(model, rng, scale=1.0):
    # from the test's own generator (pin.randomConfiguration draws from Pinocchio's global
    # one, which other tests in the same process move: the run would depend on them)
    q = pin.neutral(model)
    q[:3] = rng.uniform(-1.0, 1.0, size=3)
    q[7:] = rng.uniform(-1.0, 1.0, size=model.nq - 7)
    q[3:7] = rng.normal(size=4)
    q[3:7] /= np.linalg.norm(q[3:7])
    return q, scale * rng.normal(size=model.nv)


def _relative(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_stage_without_water_is_pinocchios_aba(robot):
    """Free-flyer ABA: accelerations equal pin.aba's (base wrench included), 1e-10."""
    model, _, feet, radii = robot
    plant = RobotPlant(model, feet, terrain=FlatTerrain(height=-50.0), foot_radius=radii)
    data = model.createData()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, v = _random_state(model, rng, 2.0)
        tau = rng.normal(size=model.nv) * 5.0
        assert _relative(plant.acceleration(q, v, tau), pin.aba(model, data, q, v, tau)) < 1e-10


def _coupled_added_mass(records, rng):
    """Every link's added mass replaced by a random symmetric positive 6 x 6 (per rho)."""
    for record in records:
        A = rng.normal(size=(6, 6)) * 1e-4
        record.added_mass = A @ A.T + 1e-5 * np.eye(6)
    return records


def test_stage_with_water_and_contact_is_the_crba_reference(robot):
    """Water (coupled added mass, drag, current) and feet in the terrain: the compiled stage
    equals crba + nonLinearEffects + water_stage + J^T f, and so do the contact forces."""
    model, geometry, feet, radii = robot
    rng = np.random.default_rng(1)
    records = _coupled_added_mass(hydrodynamics_from_geometry(model, geometry), rng)
    water = Water(1025.0, current=(0.4, -0.3, 0.1))
    terrain = RoughSeabed(0.03, 0.3, seed=4, extent=4.0)
    options = dict(terrain=terrain, water=water, records=records, foot_radius=radii)
    ours, ref = RobotPlant(model, feet, **options), ReferenceRobotPlant(model, feet, **options)
    data = model.createData()
    touching = 0
    for _ in range(5):
        q, v = _random_state(model, rng, 0.2)  # slow enough for the feet to press
        # Lower the body until half its feet are in the seabed below them.
        pin.framesForwardKinematics(model, data, q)
        gaps = [data.oMf[model.getFrameId(f)].translation[2] - r
                - terrain.height(*data.oMf[model.getFrameId(f)].translation[:2])
                for f, r in zip(feet, radii, strict=True)]
        q[2] -= float(np.median(gaps)) + 0.01
        tau = rng.normal(size=model.nv)
        a, b = ours.acceleration(q, v, tau), ref.acceleration(q, v, tau)
        assert _relative(a, b) < 1e-10
        fo, fr = ours.signals()["contact_force"], ref.signals()["contact_force"]
        assert np.allclose(fo, fr, rtol=1e-10, atol=1e-9 * np.max(np.abs(fr)))
        touching += int(np.sum(ours.signals()["contact_normal_force"] > 0))
    assert touching >= 5  # the contacts were exercised


def test_links_merged_per_joint_are_the_same_water(crab):
    """The plant's one water row per joint gives the per-link rows' forces and inertia."""
    model, geometry, _, _, _ = crab
    rng = np.random.default_rng(6)
    records = _coupled_added_mass(hydrodynamics_from_geometry(model, geometry), rng)
    merged = merged_by_joint(records)
    assert len(merged) < len(records)
    jinfo, jconst = joint_tables(model)
    q, v = _random_state(model, rng)
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    results = []
    for rows in (records, merged):
        tables, consts = pack(jinfo, jconst, *link_tables(rows, 1025.0))
        env = np.zeros(ENV_WIDTH)
        env[0], env[1:4], env[4:7], env[7] = 1025.0, model.gravity.linear, (0.3, 0.2, 0), 1
        parts, added = np.zeros((4, model.nv)), np.zeros((model.nv, model.nv))
        water_stage(q, v, data.J.reshape(6, -1), tables, consts, env,
                    np.zeros((model.njoints, WORK_WIDTH)), parts, added)
        results.append((parts, added))
    assert np.allclose(results[0][0], results[1][0], rtol=1e-12, atol=1e-12)
    assert np.allclose(results[0][1], results[1][1], rtol=1e-12, atol=1e-12)


def test_integration_is_pinocchios_on_the_manifold(solo12):
    """``integrate`` equals pin.integrate (small and large rotations); the compiled RKMK4
    tick equals the reference plant's (written with pin.integrate); the quaternion stays
    unit."""
    model, geometry, feet, _ = solo12
    plant = RobotPlant(model, feet)
    rng = np.random.default_rng(2)
    out = np.zeros(model.nq)
    for scale in (1e-7, 1e-3, 0.5, 3.0):
        q, _ = _random_state(model, rng)
        dv = scale * rng.normal(size=model.nv)
        rk.integrate(q, dv, plant.kernel_tables, model.njoints, out)
        expected = pin.integrate(model, q, dv)
        if out[3:7] @ expected[3:7] < 0:  # q and -q: the same orientation
            expected[3:7] *= -1.0
        assert np.allclose(out, expected, rtol=0, atol=1e-14)
    water = Water(1025.0, current=(0.2, 0.0, 0.0))
    terrain = RoughSeabed(0.02, 0.3, seed=1, extent=4.0)
    options = dict(terrain=terrain, water=water, collision_model=geometry, substeps=2)
    ours, ref = RobotPlant(model, feet, **options), ReferenceRobotPlant(model, feet, **options)
    q, v = _random_state(model, rng, 0.05)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    feet_at = [data.oMf[model.getFrameId(f)].translation for f in feet]
    q[2] -= min(p[2] - terrain.height(p[0], p[1]) for p in feet_at) + 5e-4
    ours.reset(0.0, q, v)
    ref.reset(0.0, q, v)
    tau = rng.normal(size=ours.p)
    touched = 0
    for k in range(10):
        assert ours.step(k * 1e-3, tau, 1e-3) and ref.step(k * 1e-3, tau, 1e-3)
        # The logged water terms (the free-flyer's as a base-frame wrench) and contact
        # forces of the last stage are the CRBA path's.
        so, sr = ours.signals(), ref.signals()
        for key in ("water_buoyancy", "water_drag", "water_added", "contact_force"):
            assert np.allclose(so[key], sr[key], rtol=1e-8,
                               atol=1e-9 * max(np.max(np.abs(sr[key])), 1.0))
        touched += int(np.sum(so["contact_normal_force"] > 0))
    assert touched > 0
    assert np.allclose(ours.q, ref.q, rtol=0, atol=1e-11)
    assert np.allclose(ours.v, ref.v, rtol=0, atol=1e-9)
    assert abs(np.linalg.norm(ours.q[3:7]) - 1.0) < 1e-15


def test_rkmk4_is_fourth_order(solo12):
    """Halving the step divides the error of a spinning, flailing free robot by ~16."""
    model, _, _, _ = solo12
    free = model.copy()
    free.gravity.linear = np.zeros(3)
    plant = RobotPlant(free, [])
    rng = np.random.default_rng(3)
    q0, v0 = _random_state(free, rng)
    v0[3:6] *= 3.0  # the body spinning at a few rad/s, the joints slower
    v0[6:] *= 0.3
    tau = 0.05 * rng.normal(size=plant.p)

    def run(h):
        plant.reset(0.0, q0, v0)
        for k in range(int(round(0.2 / h))):
            plant.step(k * h, tau, h)
        return plant.q.copy()

    exact = run(1e-4)
    errors = [np.linalg.norm(pin.difference(free, exact, run(h))) for h in (2e-3, 1e-3)]
    assert 14.0 < errors[0] / errors[1] < 18.0


def test_momentum_is_conserved_in_free_space(robot):
    """No gravity, water or contact, joints flailing for 1 s: the centroidal linear and
    angular momentum (pin.computeCentroidalMomentum) stay to 1e-9 relative."""
    model, _, _, _ = robot
    free = model.copy()
    free.gravity.linear = np.zeros(3)
    plant = RobotPlant(free, [])
    rng = np.random.default_rng(4)
    q0, v0 = _random_state(free, rng)
    plant.reset(0.0, q0, v0)
    data = free.createData()
    h0 = pin.computeCentroidalMomentum(free, data, q0, v0).copy()
    amplitude = 0.5 * rng.uniform(0.5, 1.0, plant.p) * np.max(
        np.abs(pin.crba(free, data, q0)[6:, 6:]))
    omega, phase = rng.uniform(3.0, 8.0, plant.p), rng.uniform(0, 2 * np.pi, plant.p)
    dt = 1e-3
    travel = 0.0
    for k in range(1000):
        tau = amplitude * np.sin(omega * k * dt + phase)
        assert plant.step(k * dt, tau, dt)
        travel = max(travel, float(np.max(np.abs(plant.joint_q - q0[7:]))))
    h1 = pin.computeCentroidalMomentum(free, data, plant.q, plant.v)
    assert travel > 0.3  # the joints did flail
    assert np.linalg.norm(h1.linear - h0.linear) <= 1e-9 * np.linalg.norm(h0.linear)
    assert np.linalg.norm(h1.angular - h0.angular) <= 1e-9 * np.linalg.norm(h0.angular)


def _neutral_records(model, geometry, density):
    """Geometry's records with each joint's volume rho V = m at its centre of mass."""
    records = hydrodynamics_from_geometry(model, geometry)
    first: dict[int, object] = {}
    for record in records:
        record.volume = 0.0
        first.setdefault(record.joint, record)
    for joint, record in first.items():
        inertia = model.inertias[joint]
        record.volume = inertia.mass / density
        record.centre = inertia.lever.copy()
    return records


def test_neutrally_buoyant_robot_stays_at_rest(robot):
    """rho V = m and the centre of buoyancy at the centre of mass on every body: at rest in
    any posture it stays (with added mass and drag on); dry, the same robot falls at g."""
    model, geometry, feet, radii = robot
    water = Water(1025.0)
    records = _neutral_records(model, geometry, water.density)
    far = FlatTerrain(height=-50.0)
    plant = RobotPlant(model, feet, terrain=far, water=water, records=records,
                       foot_radius=radii)
    q0, _ = _random_state(model, np.random.default_rng(5))
    plant.reset(0.0, q0, np.zeros(model.nv))
    for k in range(1000):
        assert plant.step(k * 1e-3, np.zeros(plant.p), 1e-3)
    assert np.max(np.abs(plant.v)) < 1e-12
    assert np.max(np.abs(pin.difference(model, q0, plant.q))) < 1e-12
    dry = RobotPlant(model, feet, terrain=far, foot_radius=radii)
    a = dry.acceleration(q0, np.zeros(model.nv), np.zeros(model.nv))
    data = model.createData()
    pin.centerOfMass(model, data, q0, np.zeros(model.nv), a)
    assert np.allclose(data.acom[0], model.gravity.linear, atol=1e-9)


def test_dropped_robot_settles_on_its_submerged_weight(crab):
    """Dropped 2 cm onto flat seabed in seawater, joints held by a PD: the feet's normal
    forces sum to the submerged weight (0.1 %), never pull, friction inside the cone."""
    model, geometry, feet, radii, robot = crab
    water = Water(1025.0)
    plant = RobotPlant.from_robot(robot, water=water, terrain=FlatTerrain())
    volume = sum(r.volume for r in plant.records)
    g = float(np.linalg.norm(model.gravity.linear))
    submerged = (plant.mass - water.density * volume) * g
    assert 0.25 < submerged / (plant.mass * g) < 0.5
    q0 = robot.standing_configuration()
    q0[2] += 0.02
    plant.reset(0.0, q0, np.zeros(model.nv))
    target = q0[7:].copy()
    kp, kd = 400.0, 8.0
    dt, mu = 1e-3, plant.contact.mu
    worst_cone, lowest_normal = -np.inf, np.inf
    for k in range(3000):
        tau = kp * (target - plant.joint_q) - kd * plant.joint_v
        assert plant.step(k * dt, tau, dt)
        f = plant.signals()["contact_force"]
        tangential = np.linalg.norm(f[:, :2], axis=1)
        worst_cone = max(worst_cone, float(np.max(tangential - mu * f[:, 2])))
        lowest_normal = min(lowest_normal, float(np.min(f[:, 2])))
    s = plant.signals()
    assert np.all(s["contact_normal_force"] > 0)  # standing on all six
    assert abs(np.sum(s["contact_normal_force"]) / submerged - 1.0) < 1e-3
    assert lowest_normal >= 0.0
    assert worst_cone <= 1e-9
    assert np.max(np.abs(plant.v)) < 1e-3  # settled


def _on_slope(crab, theta, mu, eps, friction="anchor"):
    """The crab with its joints locked at standing, on a dry slope, feet just touching."""
    model, _, feet, radii, robot = crab
    q_stand = robot.standing_configuration()
    locked = list(range(2, model.njoints))
    rigid = pin.buildReducedModel(model, locked, q_stand)
    mass = sum(i.mass for i in rigid.inertias[1:])
    g = float(np.linalg.norm(rigid.gravity.linear))
    law = contact_sized_for_load(mass * g / len(feet), mu=mu, slip_velocity=eps,
                                 friction=friction)
    terrain = SlopeTerrain(theta, 0.0, extent=20.0)
    plant = RobotPlant(rigid, feet, terrain=terrain, contact=law, foot_radius=radii)
    # Tilt the standing body with the slope (about y by -theta), feet on the plane.
    q = pin.neutral(rigid)
    q[2] = q_stand[2]
    q[3:7] = pin.Quaternion(pin.utils.rotate("y", -theta)).coeffs()
    data = rigid.createData()
    pin.framesForwardKinematics(rigid, data, q)
    normal = terrain.normal(0.0, 0.0)
    distance = min(float(normal @ data.oMf[rigid.getFrameId(f)].translation) - r
                   for f, r in zip(feet, radii, strict=True))
    q[:3] -= distance * normal
    plant.reset(0.0, q, np.zeros(rigid.nv))
    return plant, rigid, data


def _downhill_speed(plant, rigid, data, theta):
    pin.centerOfMass(rigid, data, plant.q, plant.v)
    return float(-data.vcom[0] @ np.array([math.cos(theta), 0.0, math.sin(theta)]))


def test_slope_holds_above_the_friction_angle_and_slides_below(crab):
    """Dry, joints held: mu > tan(theta) holds, still with the anchored friction (the
    rigid body's closed form), creeping at eps tan(theta) / sqrt(mu^2 - tan^2(theta)) with
    the regularised law (its closed form); mu < tan(theta) slides with
    g (sin(theta) - mu cos(theta)) under either (2 %).

    (Before 0.2 the default law was the regularised one and the first check asserted its
    creep; tests/test_stiction.py holds the anchored law to its closed forms.)"""
    theta, eps, dt = 0.2, 5e-3, 1e-3
    g = 9.81
    t = math.tan(theta)
    creep = eps * t / math.sqrt(0.4 ** 2 - t ** 2)
    assert creep < 0.6 * eps
    for friction in ("anchor", "regularised"):
        plant, rigid, data = _on_slope(crab, theta, mu=0.4, eps=eps, friction=friction)
        for k in range(1500):
            assert plant.step(k * dt, np.zeros(0), dt)
        speed = _downhill_speed(plant, rigid, data, theta)
        if friction == "anchor":
            assert abs(speed) < 1e-9
        else:
            assert abs(speed / creep - 1.0) < 0.02
        plant, rigid, data = _on_slope(crab, theta, mu=0.1, eps=eps, friction=friction)
        speeds = {}
        for k in range(1000):
            assert plant.step(k * dt, np.zeros(0), dt)
            if k + 1 in (500, 1000):
                speeds[k + 1] = _downhill_speed(plant, rigid, data, theta)
        measured = (speeds[1000] - speeds[500]) / (500 * dt)
        expected = g * (math.sin(theta) - 0.1 * math.cos(theta))
        assert abs(measured / expected - 1.0) < 0.02, friction


def test_bad_robot_plants_are_named(solo12):
    model, _, feet, _ = solo12
    path, _ = example_robot_urdf("solo12")
    fixed = pin.buildModelFromUrdf(str(path))
    with pytest.raises(ParameterError, match="free-flyer"):
        RobotPlant(fixed, feet)
    with pytest.raises(FootFrameError, match="'nofoot'"):
        RobotPlant(model, ["nofoot"])
    with pytest.raises(JointSelectionError, match="'root_joint'"):
        RobotPlant(model, feet, actuated=["root_joint"])
    with pytest.raises(ParameterError, match="foot radii"):
        RobotPlant(model, feet, foot_radius=-0.01)
    with pytest.raises(ParameterError, match="substeps"):
        RobotPlant(model, feet, substeps=0)
    plant = RobotPlant(model, feet)
    with pytest.raises(ShapeError, match="q of 19"):
        plant.reset(0.0, np.zeros(18), np.zeros(18))
    with pytest.raises(ParameterError, match="quaternion"):
        plant.reset(0.0, np.zeros(19), np.zeros(18))
    with pytest.raises(ShapeError, match="12 values"):
        plant.step(0.0, np.zeros(18), 1e-3)


def test_buoyancy_is_computed_at_q_before_any_step(crab):
    """plant.buoyancy(q) on a plant never stepped: rho g V up, the linear part in the body
    frame of a level body, at any q (it read the last step's parts: zeros before the first,
    so a wet plan's feed-forward carried the dry weight)."""
    model, geometry, feet, radii, robot = crab
    water = Water(1025.0)
    plant = RobotPlant.from_robot(robot, water=water, terrain=FlatTerrain())
    g = float(np.linalg.norm(model.gravity.linear))
    lift = water.density * sum(r.volume for r in plant.records) * g
    q = robot.standing_configuration()
    b = plant.buoyancy(q)
    np.testing.assert_allclose(b[:3], [0.0, 0.0, lift], rtol=1e-12, atol=1e-9 * lift)
    # The same at another posture, and the same again after steps elsewhere.
    q2 = q.copy()
    q2[7:] += 0.1
    np.testing.assert_allclose(plant.buoyancy(q2)[:3], [0.0, 0.0, lift], rtol=1e-12,
                               atol=1e-9 * lift)
    plant.reset(0.0, q2, np.zeros(model.nv))
    for k in range(5):
        plant.step(k * 1e-3, np.zeros(plant.p), 1e-3)
    np.testing.assert_array_equal(plant.buoyancy(q), b)  # same kernel, same inputs


def test_water_force_is_the_drag_of_the_current_limit_and_galilean(crab):
    """plant.water_force(q, v): at rest in still water the buoyancy (the same kernel: bit for
    bit); at rest in a current the drag current_limit computes from the same water model
    (the plan's feed-forward holds it); and a body moving at -U through still water feels
    the drag of a body at rest in a current U (only the relative velocity enters the drag,
    and a translation without rotation has no added-mass velocity terms)."""
    from uwrctl_pin.effects.current_limit import current_limit
    from uwrctl_pin.effects.water.medium import ConstantCurrent

    model, geometry, feet, radii, robot = crab
    q = robot.standing_configuration()
    still = RobotPlant.from_robot(robot, water=Water(1025.0), terrain=FlatTerrain())
    np.testing.assert_array_equal(still.water_force(q, np.zeros(model.nv)), still.buoyancy(q))
    U = 0.5
    flowing = RobotPlant.from_robot(
        robot, water=Water(1025.0, current=ConstantCurrent((U, 0.0, 0.0))),
        terrain=FlatTerrain())
    at_rest = flowing.water_force(q, np.zeros(model.nv))
    drag = at_rest - flowing.buoyancy(q)
    limit = current_limit(robot, U, direction=(1.0, 0.0, 0.0), density=1025.0)
    assert limit.drag > 10.0  # a real drag to compare (39 N at 0.5 m/s)
    np.testing.assert_allclose(drag[0], limit.drag, rtol=1e-9)
    v = np.zeros(model.nv)
    v[0] = -U  # the level body's frame is the world's
    moving = still.water_force(q, v) - still.buoyancy(q)
    np.testing.assert_allclose(moving, drag, rtol=1e-9, atol=1e-9 * limit.drag)
    # and the plant's state is not touched: a step after it is the step without it
    fresh = RobotPlant.from_robot(robot, water=Water(1025.0), terrain=FlatTerrain())
    for plant in (still, fresh):
        plant.reset(0.0, q, np.zeros(model.nv))
    still.water_force(q, v)
    for plant in (still, fresh):
        plant.step(0.0, np.zeros(plant.p), 1e-3)
    np.testing.assert_array_equal(still.q, fresh.q)
