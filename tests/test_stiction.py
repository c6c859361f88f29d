"""The anchored friction (issue 34, item 1: stiction) against closed forms.

The seabed contact's default friction is an anchored tangential spring-damper clipped to
the friction cone (uwrctl_pin/effects/contact.py, docs/contact.md). Held here to:

* its rule: k_t is the normal law's slope at the nominal penetration (a finite
  difference of f_n), d_t critical for the foot's effective mass, whose closed forms on a
  point mass and on a rigid sphere are checked; a stuck point's motion is that critically
  damped oscillator's, ``x(t) = v0 t exp(-omega t)``;
* its update: released off the ground, set at the touching point, dragged to the cone,
  carried by a moving seabed;
* the physics: a body on a slope with tan(theta) < mu stays (1e-6 m over 10 s), beyond the
  cone it slides at ``g (sin(theta) - mu cos(theta))``, on the whole robot's plant (a
  puck, a box on four corners) and on the leg's (a point mass on three prismatic joints,
  also on a moving belt); the regularised law kept for comparison still creeps at its
  closed form ``eps tan(theta) / sqrt(mu^2 - tan^2(theta))`` (so the first can fail);
* the stepping crab on a 10 deg slope stays put (it slid 45.7 mm in 8 s before);
* MuJoCo's robot plant, its own friction: standing still on the slope (with its noslip
  pass), sliding at the same rate beyond the cone.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.contact import (
    ANCHOR_LAG,
    ANCHOR_SET,
    ANCHOR_WIDTH,
    LAW_WIDTH,
    ContactModel,
    Friction,
    Seabed,
    SeabedContact,
    contact_force,
    contact_sized_for_load,
    foot_effective_mass,
    tangential_mode_rate,
)
from uwrctl_pin.effects.terrain import FlatTerrain, SlopeTerrain
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.legs.leg import Leg
from uwrctl_pin.plants import robot_kernel as rk
from uwrctl_pin.plants.pinocchio import PinocchioPlant
from uwrctl_pin.plants.robot_plant import ReferenceRobotPlant, RobotPlant

G = 9.81
MASS = 2.0
MU = 0.5
DT = 1e-3


def _puck(mass: float = MASS, radius: float = 0.05) -> pin.Model:
    """A free sphere whose contact point ("foot") is its centre: no torque, a point mass."""
    model = pin.Model()
    model.name = "puck"
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(joint, pin.Inertia.FromSphere(mass, radius), pin.SE3.Identity())
    model.addFrame(pin.Frame("foot", joint, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return model


def _box(mass: float = MASS, size=(0.4, 0.3, 0.1)) -> tuple[pin.Model, list[str]]:
    """A free box on its four bottom corners."""
    model = pin.Model()
    model.name = "box"
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(joint, pin.Inertia.FromBox(mass, *size), pin.SE3.Identity())
    names = []
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        corner = np.array([sx * size[0] / 2, sy * size[1] / 2, -size[2] / 2])
        names.append(f"corner{i}")
        model.addFrame(pin.Frame(names[-1], joint, 0, pin.SE3(np.eye(3), corner),
                                 pin.FrameType.OP_FRAME))
    return model, names


def _point_leg(mass: float = MASS) -> Leg:
    """A point mass on three prismatic joints (x, y, z): a leg whose foot is a free point."""
    model = pin.Model()
    model.name = "point"
    parent = 0
    for axis, joint_model in (("x", pin.JointModelPX()), ("y", pin.JointModelPY()),
                              ("z", pin.JointModelPZ())):
        parent = model.addJoint(parent, joint_model, pin.SE3.Identity(), f"slide_{axis}")
    model.appendBodyToJoint(parent, pin.Inertia.FromSphere(mass, 0.05), pin.SE3.Identity())
    model.addFrame(pin.Frame("foot", parent, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return Leg.from_model(model, name="point")


def _slope_normal(theta: float) -> np.ndarray:
    return np.array([-math.sin(theta), 0.0, math.cos(theta)])  # SlopeTerrain(theta, 0)'s


def _uphill(theta: float) -> np.ndarray:
    return np.array([math.cos(theta), 0.0, math.sin(theta)])


def _law(friction: str = "anchor", mu: float = MU, mass: float = MASS, points: int = 1,
         eps: float = 0.01) -> ContactModel:
    return contact_sized_for_load(mass * G / points, mu=mu, slip_velocity=eps,
                                  friction=friction)


def _on_slope(model, feet, theta, law):
    """The robot plant of ``model`` on a dry slope, its feet at their static depth."""
    terrain = SlopeTerrain(theta, 0.0, extent=60.0)
    plant = RobotPlant(model, feet, terrain=terrain, contact=law)
    normal = _slope_normal(theta)
    q = pin.neutral(model)
    q[3:7] = pin.Quaternion(pin.utils.rotate("y", -theta)).coeffs()  # parallel to the plane
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    lowest = min(float(normal @ data.oMf[model.getFrameId(f)].translation) for f in feet)
    load = sum(i.mass for i in model.inertias[1:]) * G * math.cos(theta) / len(feet)
    depth = (load / law.stiffness) ** (1.0 / law.exponent)
    q[:3] -= (lowest + depth) * normal
    plant.reset(0.0, q, np.zeros(model.nv))
    return plant


def _run(plant, seconds, every=1):
    """Positions of the body (rows) after each tick, every ``every`` ticks."""
    out = []
    for k in range(int(round(seconds / DT))):
        assert plant.step(k * DT, np.zeros(plant.p), DT)
        if (k + 1) % every == 0:
            out.append(plant.q[:3].copy())
    return np.array(out)


# ---------------------------------------------------------------------- the rule
def test_tangential_stiffness_is_the_normal_laws_slope_and_the_damping_critical():
    """k_t = d f_n / d delta at delta_0 (a central difference of the normal force), e W /
    delta_0 for the sized contact; d_t = 2 sqrt(k_t m_f); given values win."""
    W, d0 = 40.0, 1e-3
    law = contact_sized_for_load(W, penetration=d0)
    assert law.friction is Friction.ANCHOR
    kt, dt = law.tangential_law(foot_mass=0.4)
    assert kt == pytest.approx(1.5 * W / d0, rel=1e-12)
    assert dt == pytest.approx(2.0 * math.sqrt(kt * 0.4), rel=1e-12)
    seabed = Seabed()
    step = 1e-7

    def fn(depth):
        return law.force([0.0, 0.0, -depth], [0.0, 0.0, 0.0], seabed, foot_mass=0.4)[2]

    assert fn(d0) == pytest.approx(W, rel=1e-12)  # the sizing's static load
    assert (fn(d0 + step) - fn(d0 - step)) / (2 * step) == pytest.approx(kt, rel=1e-8)
    linear = ContactModel(stiffness=3e4, damping=0.0, exponent=1.0, nominal_penetration=5e-3)
    assert linear.tangential_law(1.0)[0] == 3e4  # a linear law: its own stiffness
    given = ContactModel(stiffness=3e4, damping=0.0, tangential_stiffness=1e3,
                         tangential_damping=7.0)
    assert given.tangential_law() == (1e3, 7.0)
    with pytest.raises(ParameterError, match="effective mass"):
        law.tangential_law()
    with pytest.raises(ParameterError, match="friction must be one of anchor, regularised"):
        ContactModel(stiffness=1.0, damping=0.0, friction="sticky")
    resolved = law.for_foot(0.4)
    assert resolved.tangential_damping == pytest.approx(dt) and resolved.law().shape == (
        LAW_WIDTH,)
    # The rule's fastest mode: critically damped, the double root -sqrt(k_t / m_f).
    assert tangential_mode_rate(kt, dt, 0.4) == pytest.approx(math.sqrt(kt / 0.4), rel=1e-6)
    assert tangential_mode_rate(kt, 4 * dt, 0.4) > 7 * math.sqrt(kt / 0.4)  # over-damped


def test_foot_effective_mass_closed_forms():
    """A point at a free body's centre shows its mass; a point at r from the centre of a
    sphere (inertia I = 2/5 m R^2) shows 1 / (1/m + r^2 / I) (the least, across r); a point
    mass on three prismatic joints, its mass."""
    m, R = 2.0, 0.05
    model = _puck(m, R)
    assert foot_effective_mass(model, [model.getFrameId("foot")]) == pytest.approx(m, 1e-12)
    r = 0.03
    assert foot_effective_mass(model, [model.getFrameId("foot")], [[0.0, 0.0, -r]]) \
        == pytest.approx(1.0 / (1.0 / m + r * r / (0.4 * m * R * R)), rel=1e-12)
    leg = _point_leg(m)
    assert foot_effective_mass(leg.model, [leg.model.getFrameId("foot")]) \
        == pytest.approx(m, rel=1e-12)
    plant = RobotPlant(model, ["foot"], contact=_law())
    assert plant.foot_mass == pytest.approx(m, rel=1e-12)
    kt = 1.5 * m * G / 1e-3
    assert plant.contact.tangential_damping == pytest.approx(2 * math.sqrt(kt * m), rel=1e-12)
    assert plant.describe()["contact"]["friction"] == "anchor"


def test_a_stuck_point_is_the_critically_damped_oscillator():
    """On flat ground at its static depth, pushed tangentially at v0 (inside the cone): the
    anchor is set where it stands, and x(t) = v0 t exp(-omega t), omega = sqrt(k_t / m)
    (RK4 at 1 ms: omega h = 0.12, within 1e-3 of the peak v0 / (e omega))."""
    model = _puck()
    law = _law()
    plant = RobotPlant(model, ["foot"], terrain=FlatTerrain(), contact=law)
    kt, dt = plant.contact.tangential_law()
    omega = math.sqrt(kt / MASS)
    assert dt == pytest.approx(2 * MASS * omega)  # critical: the double root
    v0 = 5e-3
    assert dt * v0 < MU * MASS * G  # inside the cone all along
    q = pin.neutral(model)
    q[2] = -(MASS * G / law.stiffness) ** (1 / law.exponent)
    v = np.zeros(6)
    v[0] = v0
    plant.reset(0.0, q, v)
    x = _run(plant, 0.2)[:, 0]
    t = DT * np.arange(1, x.size + 1)
    expected = v0 * t * np.exp(-omega * t)
    peak = v0 / (math.e * omega)
    assert np.max(np.abs(x - expected)) < 1e-3 * peak
    assert x.max() == pytest.approx(peak, rel=1e-3)


# ---------------------------------------------------------------------- the update
def test_the_anchor_is_released_set_dragged_and_carried():
    """One contact_force call per case (a step's first stage): off the ground the anchor is
    released; a point touching sets it at itself; a stretch beyond the cone is shortened
    along itself to mu f_n / k_t (the anchor dragged); a moving seabed carries it by w lag."""
    law = contact_sized_for_load(20.0).for_foot(1.0).law()
    kt = law[6]
    normal, still = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    force = np.zeros(3)
    anchor = np.zeros(ANCHOR_WIDTH)
    anchor[ANCHOR_SET] = 1.0
    above, zero = np.array([0.1, 0.2, 0.01]), np.zeros(3)
    _, fn, _ = contact_force(above, above, zero, 0.0, normal, still, law, anchor, True, 1e-3,
                             0.0, force)
    assert fn == 0.0 and anchor[ANCHOR_SET] == 0.0 and not force.any()  # released
    p = np.array([0.1, 0.2, -1e-3])
    _, fn, _ = contact_force(p, p, zero, 0.0, normal, still, law, anchor, True, 1e-3, 0.0,
                             force)
    assert fn == pytest.approx(20.0) and anchor[ANCHOR_SET] == 1.0
    assert np.array_equal(anchor[:3], p) and anchor[ANCHOR_LAG] == 1e-3
    assert force[:2].tolist() == [0.0, 0.0]  # set where it stands: no stretch yet
    # Stretched by 3 mm along (3, 4)/5 with a normal offset (ignored): beyond the cone.
    stretch = 3e-3 * np.array([0.6, 0.8, 0.0])
    anchor[:3] = p - stretch - np.array([0.0, 0.0, 5e-4])
    contact_force(p, p, zero, 0.0, normal, still, law, anchor, False, 1e-3, 0.0, force)
    assert np.hypot(*force[:2]) == pytest.approx(MU * 20.0, rel=1e-12)  # clipped
    assert force[:2] / np.hypot(*force[:2]) == pytest.approx([-0.6, -0.8], rel=1e-12)
    contact_force(p, p, zero, 0.0, normal, still, law, anchor, True, 1e-3, 0.0, force)
    e = p - anchor[:3]
    assert e[2] == 0.0  # the anchor in the tangent plane through the point
    assert kt * np.linalg.norm(e) == pytest.approx(MU * 20.0, rel=1e-12)  # spring = mu f_n
    assert e[:2] / np.linalg.norm(e) == pytest.approx([0.6, 0.8], rel=1e-12)
    # Inside the cone the update keeps the stretch; a belt at w moved the anchor by w lag.
    belt = np.array([0.2, 0.0, 0.0])
    anchor[:3] = p - np.array([1e-5, 0.0, 0.0])
    before = anchor[:3].copy()
    contact_force(p + belt * 1e-3, p + belt * 1e-3, belt, 0.0, normal, belt, law, anchor,
                  True, 2e-3, 0.0, force)
    assert anchor[:3] == pytest.approx(before + belt * 1e-3, abs=1e-15)
    assert anchor[ANCHOR_LAG] == 2e-3
    assert force[0] == pytest.approx(-kt * 1e-5, rel=1e-9)


# ---------------------------------------------------------------------- the robot plant
def test_a_point_on_a_slope_inside_its_cone_stays():
    """tan(10 deg) = 0.18 < mu = 0.5: after a second's settling the puck moves less than
    1e-6 m in 10 s (seen: 0); the spring holds the slope's pull, stretched by
    m g sin(theta) / k_t, and the contact force is the weight."""
    theta = math.radians(10.0)
    plant = _on_slope(_puck(), ["foot"], theta, _law())
    _run(plant, 1.0)
    x = _run(plant, 10.0, every=100)
    assert np.max(np.linalg.norm(x - x[0], axis=1)) < 1e-6
    force = plant.contact_forces()[0]
    assert force == pytest.approx([0.0, 0.0, MASS * G], abs=1e-9)
    kt = plant.contact.tangential_law()[0]
    row = plant.kernel_form()["scratch"][0]
    anchor = row[rk.SCRATCH_ANCHOR:rk.SCRATCH_ANCHOR + 3]
    stretch = row[rk.SCRATCH_MATERIAL:rk.SCRATCH_MATERIAL + 3] - anchor
    assert stretch @ _uphill(theta) == pytest.approx(-MASS * G * math.sin(theta) / kt,
                                                     rel=1e-6)


def test_the_regularised_law_creeps_there():
    """The same slope with the regularised law (kept for comparison): it creeps downhill
    at eps tan(theta) / sqrt(mu^2 - tan^2(theta)) (3.77 mm/s at eps = 1 cm/s; 1 %)."""
    theta, eps = math.radians(10.0), 0.01
    plant = _on_slope(_puck(), ["foot"], theta, _law("regularised", eps=eps))
    _run(plant, 1.0)
    x = _run(plant, 2.0, every=100)
    speed = -(x[-1] - x[0]) @ _uphill(theta) / (DT * 100 * (len(x) - 1))
    t = math.tan(theta)
    assert speed == pytest.approx(eps * t / math.sqrt(MU ** 2 - t ** 2), rel=0.01)
    assert speed * 10.0 > 0.03  # 10 s of it: centimetres, where the anchored law stays


@pytest.mark.parametrize("friction", ["anchor", "regularised"])
def test_beyond_the_cone_it_slides_at_coulombs_rate(friction):
    """tan(30 deg) = 0.58 > mu = 0.5: the puck accelerates downhill at
    g (sin(theta) - mu cos(theta)) = 0.657 m/s^2 (anchored: 1e-9 relative, seen 1e-13;
    regularised: 1e-3, its eps against a speed of metres per second)."""
    theta = math.radians(30.0)
    plant = _on_slope(_puck(), ["foot"], theta, _law(friction))
    _run(plant, 1.0)
    x = _run(plant, 2.0)
    s = x @ _uphill(theta)
    t = 1.0 + DT * np.arange(1, s.size + 1)
    acceleration = 2.0 * np.polyfit(t, s, 2)[0]
    expected = -G * (math.sin(theta) - MU * math.cos(theta))
    assert acceleration == pytest.approx(expected, rel=1e-9 if friction == "anchor" else 1e-3)


def test_a_box_on_four_corners_stays_and_the_reference_plant_agrees():
    """A box on its four bottom corners, 10 deg: still within 1e-6 m (and 1e-6 rad) over
    10 s after settling; the reference (CRBA) plant with the same anchors steps it the same
    over its first 0.2 s (to 1e-10 m)."""
    theta = math.radians(10.0)
    model, corners = _box()
    law = _law(points=4)
    plant = _on_slope(model, corners, theta, law)
    reference = ReferenceRobotPlant(model, corners, terrain=plant.terrain, contact=law)
    reference.reset(0.0, plant.q.copy(), np.zeros(6))
    ours = _run(plant, 0.2)
    ref = _run(reference, 0.2)
    assert np.max(np.abs(ours - ref)) < 1e-10
    _run(plant, 0.8)
    q0 = plant.q.copy()
    _run(plant, 10.0, every=1000)
    assert np.linalg.norm(plant.q[:3] - q0[:3]) < 1e-6
    assert np.linalg.norm(pin.difference(model, q0, plant.q)[3:6]) < 1e-6


# ---------------------------------------------------------------------- the leg's plant
def _leg_on(seabed: Seabed, law: ContactModel, q0: np.ndarray, v0=None):
    leg = _point_leg()
    plant = PinocchioPlant(leg, effects=[SeabedContact("foot", seabed, law)])
    plant.reset(0.0, q0, np.zeros(3) if v0 is None else v0)
    return plant


def _leg_run(plant, seconds, every=1):
    out = []
    for k in range(int(round(seconds / DT))):
        assert plant.step(k * DT, np.zeros(3), DT)
        if (k + 1) % every == 0:
            out.append(plant.q.copy())
    return np.array(out)


def _static_depth(law, theta):
    return (MASS * G * math.cos(theta) / law.stiffness) ** (1.0 / law.exponent)


@pytest.mark.parametrize("degrees", [10.0, 30.0])
def test_the_legs_contact_sticks_and_slides_the_same(degrees):
    """The leg plant's SeabedContact (a point mass on three prismatic joints, a tilted
    seabed): inside the cone still within 1e-6 m over 5 s, its foot mass the point's;
    beyond it sliding at g (sin(theta) - mu cos(theta)) (1e-9 relative)."""
    theta = math.radians(degrees)
    normal = _slope_normal(theta)
    law = _law()
    plant = _leg_on(Seabed(normal=tuple(normal)), law, -_static_depth(law, theta) * normal)
    effect = plant.effects[0]
    assert effect.foot_mass == pytest.approx(MASS, rel=1e-12)
    _leg_run(plant, 1.0)
    x = _leg_run(plant, 5.0 if degrees < 20 else 2.0)
    if degrees < 20:
        assert np.max(np.linalg.norm(x - x[0], axis=1)) < 1e-6
        return
    t = 1.0 + DT * np.arange(1, len(x) + 1)
    acceleration = 2.0 * np.polyfit(t, x @ _uphill(theta), 2)[0]
    assert acceleration == pytest.approx(-G * (math.sin(theta) - MU * math.cos(theta)),
                                         rel=1e-9)


@pytest.mark.parametrize("friction", ["anchor", "regularised"])
def test_a_belt_carries_the_stuck_point(friction):
    """A belt up a 10 deg slope at 0.1 m/s (a treadmill seabed): the anchored point rides
    it (its motion relative to the belt below 1e-6 m over 4 s, its velocity the belt's);
    the regularised one creeps down the belt at its closed form (1 %)."""
    theta, eps = math.radians(10.0), 0.01
    normal, up = _slope_normal(theta), _uphill(theta)
    w = 0.1 * up
    law = _law(friction, eps=eps)
    seabed = Seabed(normal=tuple(normal), velocity=tuple(w))
    plant = _leg_on(seabed, law, -_static_depth(law, theta) * normal, v0=w)
    _leg_run(plant, 1.0)
    x = _leg_run(plant, 4.0, every=10)
    t = 10 * DT * np.arange(len(x))
    relative = (x - x[0] - np.outer(t, w)) @ up
    if friction == "anchor":
        assert np.max(np.abs(relative)) < 1e-6
        assert plant.v == pytest.approx(w, abs=1e-9)
    else:
        tt = math.tan(theta)
        speed = -relative[-1] / t[-1]
        assert speed == pytest.approx(eps * tt / math.sqrt(MU ** 2 - tt ** 2), rel=0.01)


# ---------------------------------------------------------------------- the walking crab
def test_the_stepping_crab_stays_on_a_10_degree_slope():
    """``uwrctl walk crab-robot-walk --speed 0 --terrain slope:angle=10 --duration 10``:
    stepping in place (tripod, seawater) far inside mu = 0.5 (tan 10 deg = 0.18), the body
    moves less than 2 mm between 2 s and 10 s (seen 0.88 mm; 45.7 mm downhill with the
    regularised friction, eps = 1 cm/s)."""
    from uwrctl_pin.scenario.robot_walk import load_robot_scenario, run_robot_walk

    scenario = load_robot_scenario("crab-robot-walk").replace(
        speed=0.0, terrain="slope:angle=10", duration=10.0)
    assert scenario.friction == "anchor"
    run = run_robot_walk(scenario, clearance_every=0).run
    assert run.ended_at == pytest.approx(10.0)
    i2 = int(np.searchsorted(run.t, 2.0))
    drift = np.linalg.norm(run.q[-1, :3] - run.q[i2, :3])
    assert drift < 2e-3


@pytest.mark.parametrize("degrees", [10.0, 20.0])
def test_a_ball_rolls_down_a_slope_at_five_sevenths_of_g_sin_theta(degrees):
    """A solid sphere held by its contact point rolls: from rest on a slope well inside its
    cone (tan(theta) < 7/2 mu) its centre moves 1/2 (5/7) g sin(theta) t^2, spinning at
    v / r. The anchor follows the sphere's material point, so the roll is free (what
    plan.rolling_footholds plans for a stance foot); a sphere held at its centre would stay.
    Seen: 2e-6 (10 deg) and 4e-5 (20 deg) of the closed form over 1 s."""
    theta, r = math.radians(degrees), 0.05
    model = _puck(radius=r)
    law = _law()
    plant = RobotPlant(model, ["foot"], terrain=SlopeTerrain(theta, 0.0, extent=60.0),
                       contact=law, foot_radius=r)
    depth = (MASS * G * math.cos(theta) / law.stiffness) ** (1.0 / law.exponent)
    q = pin.neutral(model)
    q[:3] = (r - depth) * _slope_normal(theta)  # resting on the plane, at its static depth
    plant.reset(0.0, q, np.zeros(model.nv))
    for k in range(1000):
        assert plant.step(k * DT, np.zeros(plant.p), DT)
    t = 1000 * DT
    expected = 0.5 * 5.0 / 7.0 * G * math.sin(theta) * t ** 2
    moved = -(plant.q[:3] - q[:3]) @ _uphill(theta)
    assert moved == pytest.approx(expected, rel=1e-4)
    assert abs(plant.v[4]) == pytest.approx(5.0 / 7.0 * G * math.sin(theta) * t / r, rel=1e-3)


# ---------------------------------------------------------------------- MuJoCo
def test_mujocos_ball_rolls_alike_with_the_plants_contact_settings():
    """The same closed form in MuJoCo with the MuJoCo robot plant's contact settings
    (``plants/mujoco_robot.py``: condim 3, friction [mu, 0.005, 0.0001]: no rolling or
    torsional friction at condim 3): 1/2 (5/7) g sin(theta) t^2 within 0.5 % (seen 0.08 %)."""
    mujoco = pytest.importorskip("mujoco")
    theta = math.radians(10.0)
    xml = f"""<mujoco><option timestep="0.001" integrator="implicitfast"/>
      <worldbody><geom type="plane" size="50 50 0.1" euler="0 -10 0" condim="3"
          friction="{MU} 0.005 0.0001"/>
        <body pos="0 0 0.05"><freejoint/><geom type="sphere" size="0.05" mass="{MASS}"
          condim="3" friction="{MU} 0.005 0.0001"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = data.qpos[:3].copy()
    while data.time < 1.0 - 1e-9:
        mujoco.mj_step(model, data)
    moved = float(np.linalg.norm(data.qpos[:3] - start))
    assert moved == pytest.approx(0.5 * 5.0 / 7.0 * G * math.sin(theta), rel=5e-3)


def test_mujoco_agrees_standing_and_sliding_on_a_slope():
    """The crab's joints held by a PD at its stance on a 10 deg slope, dry. mu = 0.5: our
    plant keeps the body within 1e-6 m from 1 s to 3 s (seen 1.3e-7 m), MuJoCo with its
    noslip pass (20 iterations) within 2e-5 m (seen 4e-6 m; without it, its soft friction
    creeps, 19 mm here). mu = 0.1: both slide at g (sin(theta) - mu cos(theta)) =
    0.737 m/s^2 (ours within 1e-3, seen 1e-5; MuJoCo within 3 %, seen 1.1 %)."""
    pytest.importorskip("mujoco")
    from uwrctl_pin.effects.terrain_stance import stand_on_terrain
    from uwrctl_pin.plants.mujoco_robot import MujocoRobotPlant
    from uwrctl_pin.robot import crab_robot

    robot = crab_robot()
    theta = math.radians(10.0)
    terrain = SlopeTerrain(theta, 0.0, extent=8.0)
    stance = stand_on_terrain(robot, terrain)
    assert stance.stands
    q0 = stance.q.copy()
    q0[2] += 0.002
    data = robot.model.createData()

    def com_along_slope(plant, seconds):
        plant.reset(0.0, q0, np.zeros(robot.nv))
        out = []
        for k in range(int(round(seconds / DT))):
            tau = stance.tau + 400.0 * (q0[7:] - plant.joint_q) - 20.0 * plant.joint_v
            assert plant.step(k * DT, tau, DT)
            out.append(pin.centerOfMass(robot.model, data, plant.q) @ _uphill(theta))
        return DT * np.arange(1, len(out) + 1), np.array(out)

    def plants(mu):
        law = contact_sized_for_load(robot.total_mass * G / len(robot.legs), mu=mu)
        mujoco = MujocoRobotPlant(robot, integrator="implicitfast", terrain=terrain,
                                  friction=mu)
        mujoco.model.opt.noslip_iterations = 20
        return RobotPlant.from_robot(robot, terrain=terrain, contact=law), mujoco

    for plant, bound in zip(plants(0.5), (1e-6, 2e-5), strict=True):
        t, s = com_along_slope(plant, 3.0)
        assert abs(s[-1] - s[int(1.0 / DT) - 1]) < bound, type(plant).__name__
    expected = -G * (math.sin(theta) - 0.1 * math.cos(theta))
    for plant, rel in zip(plants(0.1), (1e-3, 0.03), strict=True):
        t, s = com_along_slope(plant, 2.0)
        late = t >= 1.0
        acceleration = 2.0 * np.polyfit(t[late], s[late], 2)[0]
        assert acceleration == pytest.approx(expected, rel=rel), type(plant).__name__


# ---------------------------------------------------------------------- the options
def test_the_friction_is_a_named_option_and_a_too_long_step_is_refused():
    """``friction`` in a robot walk and a leg's [contact]: either law by name, anything
    else a ScenarioError naming the choices; a walk whose RK4 step the anchored friction's
    fastest mode cannot take (8 ms on the crab: its lightest foot, 0.362 kg at its sphere's
    touching point, on the critically damped anchor, 555 rad/s, needs h <= 5.0 ms) is
    refused before it runs."""
    from uwrctl_pin.exceptions import ScenarioError
    from uwrctl_pin.scenario.robot_walk import (
        check_scenario,
        load_robot_scenario,
        run_robot_walk,
    )
    from uwrctl_pin.scenario.sections.walking import parse_contact

    walk = load_robot_scenario("crab-robot-walk")
    check_scenario(walk.replace(friction="regularised"), "walk")
    with pytest.raises(ScenarioError, match="friction must be one of anchor, regularised"):
        check_scenario(walk.replace(friction="sticky"), "walk")
    assert parse_contact({"friction": "Regularised"}, "<t>").friction == "regularised"
    assert parse_contact({}, "<t>").friction == "anchor"
    with pytest.raises(ScenarioError, match="contact.friction' must be one of"):
        parse_contact({"friction": 3}, "<t>")
    with pytest.raises(ScenarioError, match=r"RK4 step of 0.008 s, beyond the 0.00502 s"):
        run_robot_walk(walk.replace(dt=0.008, duration=0.1, grid=0.04, substeps=1))
    # not given, the steps are derived from the contact's modes: the same tick, integrable
    derived = run_robot_walk(walk.replace(dt=0.008, duration=0.1, grid=0.04),
                             clearance_every=0)
    assert derived.scenario.substeps >= 2 and derived.run.stop != "diverged"
    # the regularised law has no such mode: the step is the normal contact's to take
    assert run_robot_walk(walk.replace(dt=0.008, duration=0.1, grid=0.04,
                                       friction="regularised"),
                          clearance_every=0).run.t.size > 0
