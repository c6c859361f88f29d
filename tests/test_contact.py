"""Seabed contact (Hunt-Crossley + its friction laws) and the stance rig; the anchored
friction's closed forms are tests/test_stiction.py's."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import uwrctl_pin as u
from uwrctl_pin.effects.contact import ContactModel, Seabed, SeabedContact, contact_sized_for_load
from uwrctl_pin.effects.rig import SLIDER_JOINT, RigSlider, stance_rig_leg
from uwrctl_pin.exceptions import FootFrameError, ParameterError
from uwrctl_pin.plants.pinocchio import PinocchioPlant
from uwrctl_pin.walking import FootIK, foot_task_basis, leg_with_foot

LOAD = 3.0  # kg on the slider
Q_STANCE = np.array([0.0, 0.3, -1.6])


@pytest.fixture(scope="module")
def crab_foot():
    leg = u.bundled_leg("uwr_leg_3link")
    legf, foot = leg_with_foot(leg)
    return leg, legf, foot


def test_contact_law_closed_form():
    """The regularised law (kept for comparison; the anchored one is the default)."""
    model = ContactModel(stiffness=2.0e6, damping=3.0, exponent=1.5, mu=0.4, slip_velocity=0.01,
                         friction="regularised")
    seabed = Seabed(height=0.1)
    # above the seabed: nothing
    f, depth, fn, _ = model.force([0, 0, 0.2], [0, 0, -1], seabed)
    assert fn == 0.0 and np.all(f == 0.0) and depth < 0
    # 2 mm in, sinking at 0.05 m/s, slipping at 0.03 m/s along x
    f, depth, fn, speed = model.force([0.0, 0.0, 0.098], [0.03, 0.0, -0.05], seabed)
    expected_fn = 2.0e6 * 0.002 ** 1.5 * (1 + 3.0 * 0.05)
    assert depth == pytest.approx(0.002) and fn == pytest.approx(expected_fn, rel=1e-12)
    assert speed == pytest.approx(0.03)
    assert f[2] == pytest.approx(expected_fn)
    assert f[0] == pytest.approx(-0.4 * expected_fn * 0.03 / math.hypot(0.03, 0.01))
    # rebounding fast: Hunt-Crossley would pull, the contact does not
    f, _, fn, _ = model.force([0.0, 0.0, 0.098], [0.0, 0.0, 1.0], seabed)
    assert fn == 0.0 and np.all(f == 0.0)
    # a treadmill: the slip is relative to the moving seabed
    belt = Seabed(height=0.1, velocity=(-0.2, 0.0, 0.0))
    _, _, _, speed = model.force([0.0, 0.0, 0.099], [-0.2, 0.0, 0.0], belt)
    assert speed == pytest.approx(0.0, abs=1e-15)


def test_sizing_from_the_load():
    model = contact_sized_for_load(45.0, penetration=1e-3, exponent=1.5)
    assert model.stiffness * 1e-3 ** 1.5 == pytest.approx(45.0)
    with pytest.raises(ParameterError, match="load"):
        contact_sized_for_load(-1.0)
    with pytest.raises(ParameterError, match="tangential"):
        Seabed(velocity=(0.0, 0.0, 0.1))


def test_generalized_force_equals_pinocchio_external_force(crab_foot):
    """J^T f on the joints = the same force as a Pinocchio external force on the tibia."""
    leg, legf, foot = crab_foot
    model = contact_sized_for_load(40.0)
    ik = FootIK(legf, foot, foot_task_basis(legf, foot))
    q, v = Q_STANCE, np.array([0.0, 0.2, -0.3])
    p = ik.foot(q)
    effect = SeabedContact(foot, Seabed(height=p[2] + 0.0015), model)
    effect.attach(legf)
    m, d = legf.model, legf.data
    pin.forwardKinematics(m, d, q, v)
    pin.updateFramePlacements(m, d)
    pin.computeJointJacobians(m, d, q)
    tau_contact = effect.generalized_force(0.0, q, v, m, d).copy()
    f = effect.signals()["force"][0]
    assert f[2] > 0
    # the force at the foot point as a spatial force on the last joint, in its local frame
    joint = m.frames[m.getFrameId(foot)].parentJoint
    oMi = d.oMi[joint]
    fext = [pin.Force.Zero() for _ in range(m.njoints)]
    lever = p - oMi.translation
    fext[joint] = pin.Force(oMi.rotation.T @ f, oMi.rotation.T @ np.cross(lever, f))
    tau = np.array([0.3, -1.0, 0.5])
    a_ext = pin.aba(m, m.createData(), q, v, tau, fext)
    a_gen = pin.aba(m, m.createData(), q, v, tau + tau_contact)
    assert np.allclose(a_ext, a_gen, atol=1e-9)


def _pressed_rig(crab_foot, stop=-1.0, seconds=3.0):
    leg, legf, foot = crab_foot
    ik = FootIK(legf, foot, foot_task_basis(legf, foot))
    ground = ik.foot(Q_STANCE)[2]
    weight = (LOAD + leg.total_mass) * 9.81
    contact = SeabedContact(foot, Seabed(height=ground), contact_sized_for_load(weight))
    plant = PinocchioPlant(stance_rig_leg(legf, LOAD),
                           effects=[contact, RigSlider(LOAD, stop=stop)],
                           substeps=2, actuated=leg.joint_names, q_passive=[0.02])
    plant.reset(0.0, Q_STANCE, np.zeros(3))
    dt, omega = 1e-3, 60.0
    log = []
    for n in range(int(seconds / dt)):
        q, v = plant.q.copy(), plant.v.copy()
        # a stiff joint PD holding the posture (what holds the leg does not matter at rest)
        tau = leg.mass_matrix(q) @ (omega ** 2 * (Q_STANCE - q) - 2 * omega * v) \
            + leg.gravity_torque(q)
        assert plant.step(n * dt, tau, dt)
        log.append(plant.signals())
    return plant, weight, log


def test_static_equilibrium_normal_force_equals_the_load(crab_foot):
    plant, weight, log = _pressed_rig(crab_foot)
    fn = np.array([s["contact_normal_force"][0] for s in log])
    force = np.array([s["contact_force"][0] for s in log])
    # dropped from 2 cm: never a pull, friction always inside the cone
    assert np.all(fn >= 0.0)
    ft = np.linalg.norm(force[:, :2], axis=1)
    assert np.all(ft <= 0.5 * fn * (1 + 1e-12) + 1e-12)
    assert np.all(force[:, 2] >= 0.0)
    # at rest the normal force carries the whole weight on the slider and the leg
    assert abs(np.mean(fn[-200:]) - weight) < 0.01 * weight
    assert abs(plant.full_state[1][0]) < 1e-3
    assert log[-1]["rig_support_force"] == 0.0


def test_rig_leg_keeps_the_leg_dynamics(crab_foot):
    leg, legf, foot = crab_foot
    rig = stance_rig_leg(legf, LOAD)
    assert rig.joint_names == (SLIDER_JOINT, *leg.joint_names)
    assert pin.computeTotalMass(rig.model) == pytest.approx(LOAD + leg.total_mass)
    q = np.array([0.1, -0.2, 0.4])
    M = rig.mass_matrix(np.concatenate([[0.03], q]))
    assert np.allclose(M[1:, 1:], leg.mass_matrix(q), atol=1e-12)
    assert M[0, 0] == pytest.approx(LOAD + leg.total_mass)
    g = rig.gravity_torque(np.concatenate([[0.0], q]))
    assert g[0] == pytest.approx((LOAD + leg.total_mass) * 9.81)
    assert np.allclose(g[1:], leg.gravity_torque(q))
    # a robot's trunk welded to the base is the body, not extra load
    solo = u.example_robot_leg("solo12", geometry=False)
    assert pin.computeTotalMass(stance_rig_leg(solo, 0.5).model) == pytest.approx(
        0.5 + solo.total_mass)


def test_unknown_contact_frame_lists_frames(crab_foot):
    leg, _, _ = crab_foot
    effect = SeabedContact("paw", Seabed(), contact_sized_for_load(10.0))
    with pytest.raises(FootFrameError, match="no contact frame.*'paw'.*tibia"):
        PinocchioPlant(leg, effects=[effect])
