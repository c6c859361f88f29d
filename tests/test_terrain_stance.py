"""The crab robot at rest on a terrain (effects/terrain_stance.py), against closed forms:
flat ground is Robot.standing_configuration, a plane tilts the body by its angle with
friction tan(theta), the feet carry the (submerged) weight, and the rest pose is a minimum."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.terrain_spec import parse_terrain
from uwrctl_pin.effects.terrain_stance import stand_on_terrain
from uwrctl_pin.effects.water import DENSITY_PRESETS, hydrodynamics_from_geometry
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.robot import crab_robot


@pytest.fixture(scope="module")
def robot():
    return crab_robot()


def _weight(robot, density=0.0):
    g = float(np.linalg.norm(robot.gravity))
    volume = sum(r.volume for r in hydrodynamics_from_geometry(robot.model,
                                                               robot.collision_model))
    return (robot.total_mass - density * volume) * g


def test_flat_is_the_standing_configuration(robot):
    """On flat ground at h the rest pose is standing_configuration(ground=h), all six down."""
    stance = stand_on_terrain(robot, parse_terrain("flat:height=0.1"))
    expected = robot.standing_configuration(ground=0.1)
    np.testing.assert_allclose(stance.q[2:], expected[2:], atol=1e-9)
    com = pin.centerOfMass(robot.model, robot.model.createData(), stance.q)
    np.testing.assert_allclose(com[:2], 0.0, atol=1e-12)  # the weight above (0, 0)
    assert stance.stands and stance.reason == ""
    assert set(stance.touching) == set(robot.legs)
    total = sum(stance.forces.values())
    np.testing.assert_allclose(total, [0.0, 0.0, _weight(robot)], rtol=1e-10, atol=1e-9)
    assert stance.height_above_terrain == pytest.approx(expected[2] - 0.1, abs=1e-9)


def test_slope_tilts_the_body_and_needs_tan_theta(robot):
    """On a plane the body lies parallel to it and the feet need friction tan(theta)."""
    theta, psi = 5.0, 30.0
    terrain = parse_terrain(f"slope:angle={theta},direction={psi}")
    stance = stand_on_terrain(robot, terrain)
    assert stance.stands and set(stance.touching) == set(robot.legs)
    R = pin.Quaternion(stance.q[6], *stance.q[3:6]).matrix()
    normal = terrain.normal(0.0, 0.0)
    np.testing.assert_allclose(R[:, 2], normal, atol=1e-6)
    assert max(stance.gaps.values()) < 1e-6 and min(stance.gaps.values()) >= 0.0
    total = sum(stance.forces.values())
    np.testing.assert_allclose(total, [0.0, 0.0, _weight(robot)], rtol=1e-10, atol=1e-9)
    fn = total @ normal
    ft = np.linalg.norm(total - fn * normal)
    assert ft / fn == pytest.approx(math.tan(math.radians(theta)), rel=1e-9)


def test_in_water_the_feet_carry_the_submerged_weight(robot):
    rho = DENSITY_PRESETS["seawater"]
    stance = stand_on_terrain(robot, parse_terrain("flat"), density=rho)
    assert stance.stands
    total = sum(stance.forces.values())
    np.testing.assert_allclose(total, [0.0, 0.0, _weight(robot, rho)], rtol=1e-9, atol=1e-9)
    assert 0.25 < total[2] / _weight(robot) < 0.5  # issue 23: 25-50 % of the dry weight


UNEVEN = ["rough:rms=0.03,length=0.3,seed=1", "rough:rms=0.05,length=0.2,seed=3",
          "rough:rms=0.03,length=0.3,seed=2,extent=3,resolution=0.05",
          "steps:rise=0.02,run=0.2,direction=90", "steps:rise=0.05,run=0.3"]


@pytest.mark.parametrize("spec", UNEVEN)
def test_rest_pose_on_uneven_ground_is_stable(robot, spec):
    """Three feet or more touch, none is in the ground, the weight is inside their polygon,
    and tipping the body about any foot that touches, lifting the other touching feet
    (they stick: no slip), lifts the weight: it rests as a stool does."""
    terrain = parse_terrain(spec)
    stance = stand_on_terrain(robot, terrain)
    assert stance.stands, stance.reason
    assert len(stance.touching) >= 3 and stance.support_margin > 0
    assert min(stance.gaps.values()) >= 0.0
    total = sum(stance.forces.values())
    np.testing.assert_allclose(total, [0.0, 0.0, _weight(robot)], rtol=1e-9, atol=1e-8)

    q0 = robot.configuration(robot.standing_angles)
    body_feet = np.array(list(robot.foot_positions(q0).values()))
    radius = np.array([robot.foot_radius(leg) for leg in robot.legs])
    p_w = np.array(pin.centerOfMass(robot.model, robot.model.createData(), q0))
    R = pin.Quaternion(stance.q[6], *stance.q[3:6]).matrix()
    t = stance.q[:3]
    np.testing.assert_allclose(R @ p_w + t, stance.weight_point, atol=1e-12)
    centres = body_feet @ R.T + t

    def clearances(Q, A):
        C = (centres - A) @ Q.T + A
        n = terrain.normal(C[:, 0], C[:, 1])
        return (C[:, 2] - terrain.height(C[:, 0], C[:, 1])) * n[:, 2] - radius

    rng = np.random.default_rng(0)
    legs = list(robot.legs)
    tipped = 0
    for leg in stance.touching:
        A = centres[legs.index(leg)]
        for heading in rng.uniform(0.0, 2 * np.pi, 24):
            Q = pin.AngleAxis(np.radians(0.1), np.array([np.cos(heading), np.sin(heading),
                                                         0.0])).matrix()
            moved = (centres - A) @ Q.T + A
            # A tip on the feet as they stick: every other touching foot rises (or stays),
            # no foot enters the ground; then the weight must not go down.
            rise = np.array([moved[k, 2] - centres[k, 2] for k, name in enumerate(legs)
                             if name in stance.touching and name != leg])
            if np.min(rise) >= 0.0 and np.min(clearances(Q, A)) >= -1e-9:
                tipped += 1
                assert (Q @ (stance.weight_point - A) + A)[2] >= stance.weight_point[2] - 1e-9
    assert tipped > 0


def test_a_steep_slope_needs_friction_tan_theta_or_tips_over(robot):
    stance = stand_on_terrain(robot, parse_terrain("slope:angle=40"))
    assert stance.stands
    total = sum(stance.forces.values())
    normal = parse_terrain("slope:angle=40").normal(0.0, 0.0)
    fn = total @ normal
    assert np.linalg.norm(total - fn * normal) / fn == pytest.approx(np.tan(np.radians(40)))
    steep = stand_on_terrain(robot, parse_terrain("slope:angle=60"))
    assert not steep.stands and "tips over" in steep.reason
    assert steep.forces == {}


def test_a_floating_robot_does_not_stand(robot):
    stance = stand_on_terrain(robot, parse_terrain("flat"), density=5000.0)
    assert not stance.stands and "floats" in stance.reason


@pytest.mark.parametrize("kwargs, match", [
    ({"density": -1.0}, "density"), ({"density": float("nan")}, "density"),
    ({"position": (float("inf"), 0.0)}, "finite"), ({"max_tilt": 2.0}, "max_tilt")])
def test_bad_arguments_are_named(robot, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        stand_on_terrain(robot, parse_terrain("flat"), **kwargs)
    with pytest.raises(ParameterError, match="Terrain"):
        stand_on_terrain(robot, "flat")  # type: ignore[arg-type]
