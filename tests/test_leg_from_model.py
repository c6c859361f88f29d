"""Leg.from_model: a Pinocchio model handed in works like a URDF leg."""

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.exceptions import JointSelectionError
from uwrctl_pin.legs.leg import PAPER_GRAVITY, Leg, load_leg
from uwrctl_pin.legs.robots import bundled_urdf

URDF = str(bundled_urdf("uwr_leg_2link"))
RNG = np.random.default_rng(7)
STATES = [(RNG.uniform(-2, 2, 2), RNG.uniform(-3, 3, 2)) for _ in range(4)]


def paper_model_in_code() -> pin.Model:
    """The bundled two-link leg written with Pinocchio calls, no URDF (values of the file)."""
    model = pin.Model()
    model.name = "coded"
    axis = np.array([0.0, -1.0, 0.0])
    j1 = model.addJoint(0, pin.JointModelRevoluteUnaligned(axis), pin.SE3.Identity(), "J1")
    model.appendBodyToJoint(
        j1, pin.Inertia(2.04, np.array([0.25, 0, 0]), np.diag([0.002, 0.0825, 0.0825])),
        pin.SE3.Identity())
    model.addBodyFrame("link1", j1, pin.SE3.Identity(), 0)
    j2 = model.addJoint(j1, pin.JointModelRevoluteUnaligned(axis),
                        pin.SE3(np.eye(3), np.array([1.0, 0, 0])), "J2")
    model.appendBodyToJoint(
        j2, pin.Inertia(1.12, np.array([0.5, 0, 0]), np.diag([0.002, 0.42, 0.42])),
        pin.SE3.Identity())
    return model


def assert_same_dynamics(leg: Leg, ref: Leg) -> None:
    assert leg.p == ref.p
    for q, v in STATES:
        np.testing.assert_allclose(leg.mass_matrix(q), ref.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(leg.coriolis_matrix(q, v), ref.coriolis_matrix(q, v),
                                   atol=1e-12)
        np.testing.assert_allclose(leg.gravity_torque(q), ref.gravity_torque(q), atol=1e-12)


def test_model_built_in_code_matches_load_leg():
    ref = load_leg(URDF, gravity=PAPER_GRAVITY)
    leg = Leg.from_model(paper_model_in_code(), gravity=PAPER_GRAVITY)
    assert leg.joint_names == ("J1", "J2")
    assert leg.name == "coded"
    assert_same_dynamics(leg, ref)
    # M(q) of the paper's (1) at q = 0, written out: M11 = J1' + m2 (l1^2 + c2^2) + J2 + ...
    m2, l1, c2, J2 = 1.12, 1.0, 0.5, 0.42
    M12 = J2 + m2 * (c2**2 + l1 * c2)
    M11 = 0.21 + J2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2)
    np.testing.assert_allclose(leg.mass_matrix(np.zeros(2)),
                               [[M11, M12], [M12, J2 + m2 * c2**2]], atol=1e-12)
    # No limits in a coded model: inf, not Pinocchio's DBL_MAX.
    assert np.all(np.isinf(leg.upper)) and np.all(np.isinf(leg.effort_limit))
    assert leg.total_mass == pytest.approx(2.04 + 1.12)
    assert leg.link_masses[0].name == "link1"


def test_model_from_pinocchio_urdf_loader_matches_load_leg():
    model = pin.buildModelFromUrdf(URDF)
    collision = pin.buildGeomFromUrdf(model, URDF, pin.GeometryType.COLLISION)
    visual = pin.buildGeomFromUrdf(model, URDF, pin.GeometryType.VISUAL)
    ref = load_leg(URDF, gravity=PAPER_GRAVITY)
    leg = Leg.from_model(model, visual_model=visual, collision_model=collision,
                         gravity=PAPER_GRAVITY)
    assert_same_dynamics(leg, ref)
    np.testing.assert_allclose(leg.lower, ref.lower)
    np.testing.assert_allclose(leg.upper, ref.upper)
    np.testing.assert_allclose(leg.velocity_limit, ref.velocity_limit)
    np.testing.assert_allclose(leg.effort_limit, ref.effort_limit)
    assert leg.joint_types == ref.joint_types
    assert leg.visual_model.ngeoms == ref.visual_model.ngeoms
    assert leg.collision_model is not None
    # The caller's model is left as it was.
    assert model.gravity.linear[2] == pytest.approx(-9.81)


def test_locking_matches_load_leg():
    model = pin.buildModelFromUrdf(URDF)
    ref = load_leg(URDF, joints=["J2"], locked={"J1": 0.4}, gravity=PAPER_GRAVITY)
    leg = Leg.from_model(model, joints="J2", locked={"J1": 0.4}, gravity=PAPER_GRAVITY)
    assert leg.joint_names == ("J2",)
    for q, v in STATES:
        np.testing.assert_allclose(leg.mass_matrix(q[:1]), ref.mass_matrix(q[:1]), atol=1e-12)
        np.testing.assert_allclose(leg.bias_torque(q[:1], v[:1]),
                                   ref.bias_torque(q[:1], v[:1]), atol=1e-12)
    # Locking J1 at 0.4 rad tilts link 2: its gravity torque at q2 = 0 is m2 g c2 cos(0.4).
    np.testing.assert_allclose(leg.gravity_torque([0.0]),
                               [1.12 * PAPER_GRAVITY * 0.5 * np.cos(0.4)], rtol=1e-12)


@pytest.mark.parametrize("root", [pin.JointModelFreeFlyer(), pin.JointModelPlanar()],
                         ids=["free-flyer", "planar"])
def test_floating_root_rejected(root):
    model = pin.buildModelFromUrdf(URDF, root)
    with pytest.raises(JointSelectionError, match="root joint 'root_joint'.*fixed base"):
        Leg.from_model(model)
    with pytest.raises(JointSelectionError, match="root joint"):
        Leg.from_model(model, joints=["J1", "J2"])


def test_bad_selection_named():
    model = pin.buildModelFromUrdf(URDF)
    with pytest.raises(JointSelectionError, match="unknown joint 'J9'.*J1, J2"):
        Leg.from_model(model, joints=["J9"])
    with pytest.raises(JointSelectionError, match="twice"):
        Leg.from_model(model, joints=["J1", "J1"])
    with pytest.raises(JointSelectionError, match="locked joint 'J7'"):
        Leg.from_model(model, joints=["J1"], locked={"J7": 0.0})
    spherical = pin.Model()
    spherical.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(JointSelectionError, match="joint 'ball'.*JointModelSpherical"):
        Leg.from_model(spherical)
