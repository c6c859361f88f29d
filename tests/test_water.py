"""The water model against closed forms (buoyancy, added mass, strip drag, energy)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.water import (
    GaussMarkovCurrent,
    LinkOverride,
    Water,
    WaterEffect,
    hydrodynamics_from_geometry,
    water_preset,
)
from uwrctl_pin.effects.water.effect import joint_tables
from uwrctl_pin.exceptions import ParameterError, ShapeError, UwrctlError
from uwrctl_pin.legs.leg import load_leg, paper_leg
from uwrctl_pin.plants.pinocchio import PinocchioPlant

RHO = 1025.0


def _pendulum_urdf(mass, length, radius, inertia):
    """A sphere of radius r hanging at distance L below a joint about y (massless rod)."""
    return f"""<robot name="sphere_pendulum">
  <link name="base"/>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="bob"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
  <link name="bob">
    <inertial><origin xyz="0 0 {-length}"/><mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
    <collision><origin xyz="0 0 {-length}"/><geometry><sphere radius="{radius}"/></geometry>
    </collision>
  </link>
</robot>"""


def _rotor_urdf(diameter, length):
    """A cylinder rotating about a vertical joint at one end, in the horizontal plane."""
    return f"""<robot name="rotor">
  <link name="base"/>
  <joint name="yaw" type="continuous"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/></joint>
  <link name="arm">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="0.2"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
    <collision><origin xyz="{length / 2} 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="{diameter / 2}" length="{length}"/></geometry></collision>
  </link>
</robot>"""


def _period(times, q):
    """Mean period from the upward zero crossings (linear interpolation)."""
    idx = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0))
    crossings = times[idx] - q[idx] * (times[idx + 1] - times[idx]) / (q[idx + 1] - q[idx])
    return float(np.mean(np.diff(crossings)))


def _simulate(plant, q0, v0, tau, duration, dt=1e-3):
    plant.reset(0.0, np.asarray(q0, float), np.asarray(v0, float))
    n = int(round(duration / dt))
    qs, vs = np.zeros((n + 1, plant.p)), np.zeros((n + 1, plant.p))
    qs[0], vs[0] = plant.q, plant.v
    for k in range(n):
        assert plant.step(k * dt, np.asarray(tau, float), dt)
        qs[k + 1], vs[k + 1] = plant.q, plant.v
    return np.arange(n + 1) * dt, qs, vs


def _neutral_overrides(leg):
    """Each link's rho V = m with the centre of buoyancy at its centre of mass."""
    out = {}
    for name, frame_id, joint in [(f.name, i, f.parentJoint) for i, f in
                                  enumerate(leg.model.frames)
                                  if f.type == pin.FrameType.BODY and f.parentJoint > 0]:
        inertia = leg.model.inertias[joint]
        frame = leg.model.frames[frame_id]
        out[name] = LinkOverride(volume=inertia.mass / RHO,
                                 centre=tuple(frame.placement.actInv(inertia.lever)))
    return out


def test_neutral_buoyancy_cancels_gravity_and_a_released_leg_stays_at_rest():
    leg = paper_leg()
    effect = WaterEffect(Water(RHO), overrides=_neutral_overrides(leg))
    plant = PinocchioPlant(leg, effects=[effect])
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 2)
        # gravity + buoyancy = 0 (g(q) is on the left of (1)): no acceleration at rest
        np.testing.assert_allclose(plant.acceleration(0.0, q, np.zeros(2), np.zeros(2)), 0.0,
                                   atol=1e-12)
        np.testing.assert_allclose(effect.signals()["buoyancy"], leg.gravity_torque(q),
                                   rtol=1e-12, atol=1e-12)
    q0 = np.array([0.7, -1.1])
    _, qs, vs = _simulate(plant, q0, [0.0, 0.0], [0.0, 0.0], 0.5)
    assert np.max(np.abs(qs - q0)) < 1e-12 and np.max(np.abs(vs)) < 1e-12


@pytest.mark.parametrize("density", [RHO, 0.0])
def test_sphere_pendulum_period_with_added_mass(density):
    m, L, r, Ic, g = 2.0, 0.8, 0.06, 1e-3, 9.81
    leg = load_leg(_pendulum_urdf(m, L, r, Ic), gravity=g)
    effect = WaterEffect(Water(density), overrides={"bob": LinkOverride(drag_coefficient=0.0)})
    plant = PinocchioPlant(leg, effects=[effect])
    V = 4.0 / 3.0 * math.pi * r ** 3
    m_a = density * V / 2.0
    expected = 2 * math.pi * math.sqrt(((m + m_a) * L ** 2 + Ic) / ((m - density * V) * g * L))
    times, qs, _ = _simulate(plant, [0.01], [0.0], [0.0], 3.0 * expected, dt=2e-3)
    assert abs(_period(times, qs[:, 0]) / expected - 1.0) < 0.005
    if density == 0.0:  # the plain compound pendulum
        assert abs(expected - 2 * math.pi * math.sqrt((m * L ** 2 + Ic) / (m * g * L))) < 1e-15


def test_cylinder_terminal_speed_is_the_strip_integral():
    D, L, tau, cd = 0.05, 0.5, 1.0, 1.2
    leg = load_leg(_rotor_urdf(D, L), gravity=9.81)
    effect = WaterEffect(Water(RHO), overrides={"arm": LinkOverride(drag_coefficient=cd)})
    plant = PinocchioPlant(leg, effects=[effect])
    _, _, vs = _simulate(plant, [0.0], [0.0], [tau], 4.0, dt=2e-3)
    omega = math.sqrt(8 * tau / (RHO * cd * D * L ** 4))
    assert abs(vs[-1, 0] / omega - 1.0) < 0.01
    assert abs(vs[-1, 0] - vs[-250, 0]) < 1e-4 * omega  # it is terminal


def test_leg_at_rest_in_a_current_feels_the_strip_drag():
    leg = paper_leg()
    cd, D, length = 1.2, 0.03, 1.0
    u = np.array([0.3, 0.0, -0.2])
    overrides = {n: LinkOverride(drag_coefficient=cd, axial_drag_coefficient=0.0)
                 for n in ("link1", "link2")}
    effect = WaterEffect(Water(RHO, u), overrides=overrides)
    plant = PinocchioPlant(leg, effects=[effect])
    q = np.array([0.4, 1.2])
    plant.acceleration(0.0, q, np.zeros(2), np.zeros(2))
    # Closed form: each link (angle theta from the horizontal, joints about -y, x-z plane)
    # at rest sees the uniform normal current u_n; its strip integral is the force
    # 1/2 rho Cd D L |u_n| u_n at the link's middle.
    th1, th2 = q[0], q[0] + q[1]
    a1 = np.array([math.cos(th1), 0.0, math.sin(th1)])
    a2 = np.array([math.cos(th2), 0.0, math.sin(th2)])
    o2 = length * a1
    axis = np.array([0.0, -1.0, 0.0])
    torque = np.zeros(2)
    for a, o, joints in ((a1, np.zeros(3), (0,)), (a2, o2, (0, 1))):
        un = u - (u @ a) * a
        F = 0.5 * RHO * cd * D * length * np.linalg.norm(un) * un
        mid = o + 0.5 * length * a
        for i in joints:
            origin = np.zeros(3) if i == 0 else o2
            torque[i] += np.cross(mid - origin, F) @ axis
    np.testing.assert_allclose(effect.signals()["drag"], torque, rtol=1e-10, atol=1e-12)
    assert np.all(np.abs(torque) > 0.05)


def _mechanical_energy(leg, effect, q, v):
    model, data = leg.model, leg.data
    config = leg.configuration(q)
    pin.computeJointJacobians(model, data, config)
    M = leg.mass_matrix(q) + effect.added_inertia(config, model, data)
    pin.forwardKinematics(model, data, config)
    g = -leg.gravity[2]
    potential = 0.0
    for joint in range(1, model.njoints):
        potential += model.inertias[joint].mass * g * data.oMi[joint].act(
            model.inertias[joint].lever)[2]
    for rec in effect.records:
        potential -= RHO * rec.volume * g * data.oMi[rec.joint].act(rec.centre)[2]
    return 0.5 * v @ M @ v + potential


@pytest.mark.parametrize("drag", [True, False])
def test_energy_never_increases_with_drag_and_is_kept_without(drag):
    leg = paper_leg()
    overrides = {} if drag else {n: LinkOverride(drag_coefficient=0.0,
                                                 axial_drag_coefficient=0.0)
                                 for n in ("link1", "link2")}
    effect = WaterEffect(Water(RHO), overrides=overrides)
    plant = PinocchioPlant(leg, effects=[effect])
    _, qs, vs = _simulate(plant, [0.5, -0.3], [2.0, -3.0], [0.0, 0.0], 2.0)
    energy = np.array([_mechanical_energy(leg, effect, q, v) for q, v in zip(qs, vs, strict=True)])
    if drag:
        assert np.all(np.diff(energy) <= 1e-9)
        assert energy[-1] < energy[0] - 1.0
    else:
        assert np.max(np.abs(energy - energy[0])) < 1e-6 * abs(energy[0]) + 1e-6


def test_added_inertia_is_the_derivative_of_the_added_momentum():
    """M_A(q) v is the generalized momentum; its q-derivative along v checks the velocity
    terms: d/dt (M_A v) - dT_A/dq = -(added-mass velocity force) at zero acceleration."""
    leg = paper_leg()
    effect = WaterEffect(Water(RHO))
    effect.attach(leg)
    model, data = leg.model, leg.data
    q, v = np.array([0.3, -0.8]), np.array([1.1, -0.7])

    def m_added(x):
        config = leg.configuration(x)
        pin.computeJointJacobians(model, data, config)
        return effect.added_inertia(config, model, data).copy()

    h = 1e-6
    dM = (m_added(q + h * v) - m_added(q - h * v)) / (2 * h)  # dM_A/dt along v
    grad_T = np.array([0.5 * v @ ((m_added(q + h * e) - m_added(q - h * e)) / (2 * h)) @ v
                       for e in np.eye(2)])
    lagrange = dM @ v - grad_T  # the Coriolis-like force of the added kinetic energy
    config = leg.configuration(q)
    pin.forwardKinematics(model, data, config, v)
    pin.computeJointJacobians(model, data, config)
    effect.generalized_force(0.0, config, v, model, data)
    np.testing.assert_allclose(-effect.signals()["added"], lagrange, rtol=1e-6, atol=1e-8)


def test_added_mass_acts_as_inertia():
    """A cylinder's transverse added mass rho pi r^2 L appears in the joint inertia."""
    D, L = 0.05, 0.5
    leg = load_leg(_rotor_urdf(D, L))
    effect = WaterEffect(Water(RHO))
    effect.attach(leg)
    config = leg.configuration(np.array([0.4]))
    pin.computeJointJacobians(leg.model, leg.data, config)
    ma = RHO * math.pi * (D / 2) ** 2 * L
    expected = ma * L ** 2 / 3.0  # strip integral of ma/L r^2 dr over [0, L]
    np.testing.assert_allclose(effect.added_inertia(config, leg.model, leg.data)[0, 0],
                               expected, rtol=1e-12)


def test_kinematics_cover_a_floating_base():
    model = pin.buildModelFromXML(_rotor_urdf(0.05, 0.5), pin.JointModelFreeFlyer())
    jinfo, _ = joint_tables(model)  # checked against Pinocchio inside
    assert jinfo.shape == (3, 5) and jinfo[1, 4] == 6


def test_gauss_markov_current_is_seeded_and_bounded():
    a = GaussMarkovCurrent(mean=[0.3, 0, 0], minimum=[0.0, -0.1, 0], maximum=[0.5, 0.1, 0],
                           mu=0.5, noise=0.05, seed=7)
    b = GaussMarkovCurrent(mean=[0.3, 0, 0], minimum=[0.0, -0.1, 0], maximum=[0.5, 0.1, 0],
                           mu=0.5, noise=0.05, seed=7)
    xs = []
    for k in range(500):
        a.advance(k * 0.01, 0.01)
        b.advance(k * 0.01, 0.01)
        xs.append(a.velocity().copy())
        np.testing.assert_array_equal(a.velocity(), b.velocity())
    xs = np.array(xs)
    assert np.all(xs >= [0.0, -0.1, 0]) and np.all(xs <= [0.5, 0.1, 0])
    assert np.std(xs[:, 0]) > 0


@pytest.mark.parametrize("make, match", [
    (lambda: Water(-1.0), "density"),
    (lambda: water_preset("brine"), "seawater"),
    (lambda: Water(RHO, [0.1, 0.2]), "3 components"),
    (lambda: hydrodynamics_from_geometry(paper_leg().model, None,
                                         {"link3": LinkOverride(volume=1e-3)}), "link1, link2"),
    (lambda: hydrodynamics_from_geometry(paper_leg().model, None,
                                         {"link1": LinkOverride(volume=-1e-3)}), "volume"),
    (lambda: hydrodynamics_from_geometry(paper_leg().model, None,
                                         {"link1": {"drag_coefficient": -0.1}}),
     "drag_coefficient"),
])
def test_bad_water_input_is_named(make, match):
    with pytest.raises(UwrctlError, match=match) as info:
        make()
    assert isinstance(info.value, ParameterError | ShapeError)


def test_buoyancy_aware_nominal_has_gravity_minus_buoyancy():
    from uwrctl_pin.effects.water import buoyancy_torque, buoyant_nominal_leg

    leg = paper_leg()
    nominal = buoyant_nominal_leg(leg, RHO)
    rng = np.random.default_rng(5)
    for q in rng.uniform(-3, 3, (10, 2)):
        np.testing.assert_allclose(nominal.gravity_torque(q),
                                   leg.gravity_torque(q) - buoyancy_torque(leg, q, RHO),
                                   rtol=1e-12, atol=1e-12)
    # a link displacing more than its mass cannot be a rigid nominal: named
    with pytest.raises(ParameterError, match="link1"):
        buoyant_nominal_leg(leg, RHO, overrides={"link1": LinkOverride(volume=3e-3)})


def test_a_plant_mismatch_in_water_keeps_the_water():
    """The mismatch section replaces the plant's model; the water still acts on it (the
    buoyancy of the same volumes), and the mismatch is felt (another motion)."""
    import uwrctl_pin as u
    from uwrctl_pin.scenario import perturbed_scenario

    scenario = u.load_scenario("paper-4.3-water")
    nominal = u.run_scenario(scenario, duration=0.3)
    perturbed = u.run_scenario(perturbed_scenario(
        scenario, {"link1": {"mass": 0.3}, "link2": {"inertia": -0.2}}), duration=0.3)
    for result in (nominal, perturbed):
        assert np.abs(result.extras["water_buoyancy"]).max() > 1.0
        assert np.abs(result.extras["water_drag"]).max() > 1.0
    # buoyancy depends on the geometry and the posture only: the same after the first tick
    # (logged after its step, the two states 1 ms apart from the same start)
    np.testing.assert_allclose(perturbed.extras["water_buoyancy"][0],
                               nominal.extras["water_buoyancy"][0], rtol=1e-5)
    assert np.abs(perturbed.q - nominal.q).max() > 1e-3
