"""A flat box's lift in a current (effects/water: the plate element), against closed forms.

The crab's carapace (a 0.50 x 0.36 x 0.10 m box) is a flat plate: in a current U at an
angle of attack alpha it feels, beside its strip drag, the potential-flow normal force
``1/2 rho S K U^2 sin(alpha) cos^2(alpha)`` along its normal, K by Helmbold's formula
``2 pi AR / (2 + sqrt(AR^2 + 4))`` from the aspect ratio across the flow. Measured as the
difference of the water's force on the robot at rest with the plate's lift and with its
lift slope overridden to 0 (everything else the same arithmetic).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.water import LinkOverride, Water, WaterEffect
from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.effects.water.medium import ConstantCurrent
from uwrctl_pin.robot import crab_robot

RHO = 1025.0
A, B = 0.50, 0.36  # the carapace's planform (x, y) [m]


@pytest.fixture(scope="module")
def crab():
    return crab_robot()


def _base_link(crab):
    """The body's link (the one the free flyer moves)."""
    records = hydrodynamics_from_geometry(crab.model, crab.collision_model)
    return next(r.link for r in records if r.joint == 1)


def _force(crab, q, current, overrides=None):
    """The water's force on the robot at rest (world) [N] and its moment about the base."""
    effect = WaterEffect(Water(density=RHO, current=ConstantCurrent(tuple(current))),
                         overrides=overrides)
    effect.attach(crab)
    data = crab.model.createData()
    pin.computeJointJacobians(crab.model, data, q)
    tau = np.asarray(effect.generalized_force(0.0, q, np.zeros(crab.model.nv), crab.model,
                                              data))
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    return R @ tau[:3], R @ tau[3:6]


def _pitched(crab, pitch, yaw=0.0):
    q = crab.standing_configuration()
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.0, pitch, yaw)).coeffs()
    return q


def _helmbold(aspect):
    return 2.0 * math.pi * aspect / (2.0 + math.sqrt(aspect * aspect + 4.0))


def _lift(crab, q, current):
    off = {_base_link(crab): LinkOverride(lift_slope=0.0)}
    f_on, n_on = _force(crab, q, current)
    f_off, n_off = _force(crab, q, current, off)
    return f_on - f_off, n_on - n_off


def test_the_carapace_is_a_plate_and_the_legs_are_not(crab):
    records = hydrodynamics_from_geometry(crab.model, crab.collision_model)
    plates = {r.link for r in records if np.any(r.elements[:, 10] > 0.0)}
    assert plates == {_base_link(crab)}
    assert any("a plate: lift" in s for r in records for s in r.shapes)


@pytest.mark.parametrize("alpha_deg", [-20.0, -10.0, -3.0, 3.0, 10.0, 20.0])
@pytest.mark.parametrize("speed", [0.3, 0.7])
def test_the_lift_is_the_plates_potential_normal_force(crab, alpha_deg, speed):
    # Current along +x, the body pitched by alpha about y (its +x edge down): the upstream
    # (-x) edge up by alpha, the plate's angle of attack alpha (positive: lift up).
    alpha = math.radians(alpha_deg)
    q = _pitched(crab, alpha)
    force, _ = _lift(crab, q, (speed, 0.0, 0.0))
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    normal = R[:, 2]  # the carapace's thinnest side is its z
    K = _helmbold(B * B / (A * B))  # flow along the long side: span B
    magnitude = 0.5 * RHO * A * B * K * speed ** 2 * math.sin(alpha) * math.cos(alpha) ** 2
    np.testing.assert_allclose(force, magnitude * normal, rtol=1e-9, atol=1e-12)
    assert np.sign(force[2]) == np.sign(alpha)  # leading edge up: lift up


def test_the_aspect_ratio_is_taken_across_the_flow(crab):
    # A current along y meets the 0.50 m side as its span: AR = 0.5^2 / 0.18 = 1.39.
    alpha = math.radians(8.0)
    q = crab.standing_configuration()
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(alpha, 0.0, 0.0)).coeffs()  # roll
    force, _ = _lift(crab, q, (0.0, 0.5, 0.0))
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    K = _helmbold(A * A / (A * B))
    magnitude = 0.5 * RHO * A * B * K * 0.25 * math.sin(alpha) * math.cos(alpha) ** 2
    np.testing.assert_allclose(np.abs(force @ R[:, 2]), magnitude, rtol=1e-9)
    assert K / _helmbold(B * B / (A * B)) > 1.7  # the wider span lifts more


def test_no_lift_level_or_without_current_and_it_never_does_work(crab):
    level = crab.standing_configuration()
    for current in ((0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (0.3, 0.3, 0.0)):
        force, moment = _lift(crab, level, current)
        assert np.abs(force).max() < 1e-12 and np.abs(moment).max() < 1e-12
    force, _ = _lift(crab, _pitched(crab, 0.2), (0.0, 0.0, 0.0))
    assert np.abs(force).max() < 1e-12
    # The force is along the normal, against the normal part of the relative flow: on a
    # body at rest in the current u, F . u >= 0 (it never drives the plate along -u).
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = crab.standing_configuration()
        q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.uniform(-0.5, 0.5, 3))).coeffs()
        u = np.r_[rng.uniform(-1.0, 1.0, 2), 0.0]
        force, _ = _lift(crab, q, u)
        assert force @ u >= -1e-12


def test_a_given_lift_slope_replaces_helmbolds(crab):
    alpha = math.radians(10.0)
    q = _pitched(crab, alpha)
    link = _base_link(crab)
    f_given, _ = _force(crab, q, (0.5, 0.0, 0.0), {link: LinkOverride(lift_slope=2.0)})
    f_off, _ = _force(crab, q, (0.5, 0.0, 0.0), {link: LinkOverride(lift_slope=0.0)})
    magnitude = 0.5 * RHO * A * B * 2.0 * 0.25 * math.sin(alpha) * math.cos(alpha) ** 2
    assert np.linalg.norm(f_given - f_off) == pytest.approx(magnitude, rel=1e-9)
