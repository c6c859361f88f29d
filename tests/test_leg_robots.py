"""Structural properties of the dynamics (1) on real robots and generated chains.

For legs of example-robot-data robots, the bundled 3-link leg and generated serial chains:
M(q) is symmetric positive definite, C(q, v) v + g(q) is the bias torque, dM/dt - 2C is
skew-symmetric, ABA inverts RNEA, and ``Leg.copy`` gives an independent Data.
"""

from __future__ import annotations

import numpy as np
import pytest

import uwrctl_pin

N_STATES = 20
FD_STEP = 1e-6


def _example_leg(robot: str) -> uwrctl_pin.Leg:
    try:
        return uwrctl_pin.example_robot_leg(robot)
    except uwrctl_pin.OptionalDependencyError as exc:  # pragma: no cover - dependency missing
        pytest.skip(str(exc))


@pytest.fixture(scope="module", params=["solo12", "hyq", "ur5"])
def robot_leg(request) -> uwrctl_pin.Leg:
    """Load a leg of an example-robot-data robot."""
    return _example_leg(request.param)


SERIAL_SIZES = [1, 2, 6, 12, 24]


@pytest.fixture(
    scope="module",
    params=["uwr_leg_3link", *(f"serial_{n}" for n in SERIAL_SIZES)],
)
def any_leg(request) -> tuple[uwrctl_pin.Leg, int]:
    """(leg, expected p) for the bundled 3-link leg and the generated chains."""
    if request.param == "uwr_leg_3link":
        return uwrctl_pin.bundled_leg("uwr_leg_3link"), 3
    n = int(request.param.split("_")[1])
    return uwrctl_pin.legs.serial_leg(n), n


def assert_spd(M: np.ndarray) -> None:
    """M is symmetric and positive definite (Cholesky succeeds, eigenvalues > 0)."""
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14 * np.max(np.abs(M)))
    np.linalg.cholesky(M)  # raises LinAlgError if not positive definite
    assert np.linalg.eigvalsh(M)[0] > 0.0


# ---------------------------------------------------------------------- example robots
def test_robot_leg_selection():
    """The default legs are the documented joints."""
    expected = {
        "solo12": ("FL_HAA", "FL_HFE", "FL_KFE"),
        "hyq": ("lf_haa_joint", "lf_hfe_joint", "lf_kfe_joint"),
    }
    for robot, joints in expected.items():
        leg = _example_leg(robot)
        assert leg.joint_names == joints
        assert leg.p == 3
    ur5 = _example_leg("ur5")
    assert ur5.p == 6
    assert ur5.joint_names[0] == "shoulder_pan_joint"


def test_robot_mass_matrix_spd(robot_leg, rng, random_state):
    """M(q) is SPD on random states."""
    for _ in range(N_STATES):
        q, _ = random_state(robot_leg, rng)
        assert_spd(robot_leg.mass_matrix(q))


def test_robot_coriolis_plus_gravity_is_bias(robot_leg, rng, random_state):
    """C(q, v) v + g(q) = nonLinearEffects."""
    for _ in range(N_STATES):
        q, v = random_state(robot_leg, rng)
        bias = robot_leg.bias_torque(q, v)
        split = robot_leg.coriolis_matrix(q, v) @ v + robot_leg.gravity_torque(q)
        np.testing.assert_allclose(split, bias, rtol=1e-10, atol=1e-10 * np.max(np.abs(bias)))


def test_robot_mdot_minus_2c_is_skew(robot_leg, rng, random_state):
    """dM/dt - 2C is skew-symmetric (dM/dt by central difference along v)."""
    for _ in range(N_STATES):
        q, v = random_state(robot_leg, rng)
        h = FD_STEP
        Mdot = (robot_leg.mass_matrix(q + h * v) - robot_leg.mass_matrix(q - h * v)) / (2 * h)
        C = robot_leg.coriolis_matrix(q, v)
        N = Mdot - 2 * C
        scale = max(np.max(np.abs(Mdot)), np.max(np.abs(C)))
        # not vacuous: M really changes along v (C v itself is pinned by the bias test)
        assert np.max(np.abs(Mdot)) > 1e-3 * np.max(np.abs(robot_leg.mass_matrix(q)))
        assert np.max(np.abs(N + N.T)) <= 1e-6 * scale


def test_robot_forward_inverse_dynamics_roundtrip(robot_leg, rng, random_state):
    """RNEA inverts ABA, and M qdd + bias = tau."""
    for _ in range(N_STATES):
        q, v = random_state(robot_leg, rng)
        tau = rng.uniform(-5.0, 5.0, robot_leg.p)
        qdd = robot_leg.forward_dynamics(q, v, tau)
        np.testing.assert_allclose(robot_leg.inverse_dynamics(q, v, qdd), tau, atol=1e-8)
        M = robot_leg.mass_matrix(q)
        np.testing.assert_allclose(
            M @ qdd + robot_leg.bias_torque(q, v), tau, atol=1e-8
        )


# ---------------------------------------------------------------------- double pendulum
def _inertials(urdf_text: str) -> dict[str, tuple]:
    desc = uwrctl_pin.legs.read_urdf(urdf_text, check_meshes=False)
    return {
        link.name: (link.mass, None if link.inertia is None else tuple(link.inertia.ravel()))
        for link in desc.links
    }


def test_double_pendulum_urdfs_differ_only_in_joint_type():
    """The two double-pendulum URDFs have identical inertials."""
    from uwrctl_pin.legs.robots import example_robot_urdf

    try:
        rev_path, _ = example_robot_urdf("double_pendulum")
        cont_path, _ = example_robot_urdf("double_pendulum_continuous")
    except uwrctl_pin.OptionalDependencyError as exc:  # pragma: no cover
        pytest.skip(str(exc))
    rev, cont = rev_path.read_text(), cont_path.read_text()
    assert _inertials(rev) == _inertials(cont)
    assert rev.replace('type="revolute"', 'type="continuous"') == cont


def test_double_pendulum_continuous_matches_revolute(rng):
    """Continuous joints give the revolute pendulum's dynamics at equal angles."""
    rev = _example_leg("double_pendulum")
    cont = _example_leg("double_pendulum_continuous")
    assert rev.p == cont.p == 2
    assert rev.model.nq == 2
    assert cont.model.nq == 4  # (cos, sin) per continuous joint
    assert cont.joint_types == ("continuous", "continuous")
    assert rev.joint_types == ("revolute", "revolute")
    assert rev.total_mass == cont.total_mass
    # The revolute file declares lower = upper = 0, so sample the angles directly.
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 2)
        v = rng.uniform(-5.0, 5.0, 2)
        tau = rng.uniform(-1.0, 1.0, 2)
        np.testing.assert_allclose(cont.coordinates(cont.configuration(q)), q, atol=1e-15)
        np.testing.assert_allclose(cont.mass_matrix(q), rev.mass_matrix(q), rtol=1e-13,
                                   atol=1e-16)
        np.testing.assert_allclose(cont.bias_torque(q, v), rev.bias_torque(q, v),
                                   rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cont.gravity_torque(q), rev.gravity_torque(q),
                                   rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cont.coriolis_matrix(q, v), rev.coriolis_matrix(q, v),
                                   rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cont.forward_dynamics(q, v, tau),
                                   rev.forward_dynamics(q, v, tau), rtol=1e-11, atol=1e-12)


def test_continuous_angle_wraps(rng):
    """A continuous joint's dynamics are 2 pi periodic."""
    cont = _example_leg("double_pendulum_continuous")
    q = rng.uniform(-np.pi, np.pi, 2)
    shifted = q + np.array([2 * np.pi, -4 * np.pi])
    np.testing.assert_allclose(cont.mass_matrix(shifted), cont.mass_matrix(q), atol=1e-13)
    np.testing.assert_allclose(cont.gravity_torque(shifted), cont.gravity_torque(q),
                               atol=1e-13)


# ---------------------------------------------------------------------- bundled and generated
def test_leg_has_expected_p(any_leg):
    """The leg has one coordinate per link of the chain."""
    leg, p = any_leg
    assert leg.p == p
    assert leg.model.nv == p
    assert len(leg.joint_names) == p


def test_leg_mass_matrix_spd(any_leg, rng, random_state):
    """M(q) is SPD on random states."""
    leg, _ = any_leg
    for _ in range(N_STATES):
        q, _ = random_state(leg, rng)
        assert_spd(leg.mass_matrix(q))


def test_leg_inverse_of_forward_dynamics(any_leg, rng, random_state):
    """inverse_dynamics(q, v, forward_dynamics(q, v, tau)) = tau."""
    leg, _ = any_leg
    for _ in range(N_STATES):
        q, v = random_state(leg, rng, speed=2.0)
        tau = rng.uniform(-10.0, 10.0, leg.p)
        qdd = leg.forward_dynamics(q, v, tau)
        np.testing.assert_allclose(leg.inverse_dynamics(q, v, qdd), tau, rtol=0, atol=1e-8)


def test_leg_mdot_minus_2c_is_skew(any_leg, rng, random_state):
    """dM/dt - 2C is skew-symmetric."""
    leg, _ = any_leg
    q, v = random_state(leg, rng)
    h = FD_STEP
    Mdot = (leg.mass_matrix(q + h * v) - leg.mass_matrix(q - h * v)) / (2 * h)
    N = Mdot - 2 * leg.coriolis_matrix(q, v)
    assert np.max(np.abs(N + N.T)) <= 1e-6 * max(1e-3, np.max(np.abs(Mdot)))


def test_copy_is_independent(any_leg, rng, random_state):
    """copy() shares the model and owns a Data that gives the same results."""
    leg, _ = any_leg
    other = leg.copy()
    assert other.model is leg.model
    assert other.data is not leg.data
    q1, v1 = random_state(leg, rng)
    q2, v2 = random_state(leg, rng)
    expected = leg.mass_matrix(q1).copy()
    expected_b = leg.bias_torque(q1, v1).copy()
    # interleave: computing on the copy must not disturb the original's Data
    np.testing.assert_array_equal(other.mass_matrix(q1), expected)
    np.testing.assert_array_equal(other.bias_torque(q1, v1), expected_b)
    other.mass_matrix(q2)
    other.forward_dynamics(q2, v2, np.ones(leg.p))
    np.testing.assert_array_equal(np.triu(leg.data.M), np.triu(expected))
    # the results are independent arrays, not views into a shared Data
    M_orig = leg.mass_matrix(q1)
    M_copy = other.mass_matrix(q2)
    assert not np.shares_memory(M_orig, M_copy)
    np.testing.assert_array_equal(M_orig, expected)


# ---------------------------------------------------------------------- regressions
def test_locked_continuous_joint_takes_its_angle(rng):
    """Regression: ``locked`` accepts a continuous joint (nq = 2) and sets its angle."""
    cont = uwrctl_pin.example_robot_leg(
        "double_pendulum_continuous", joints=["joint2"], locked={"joint1": 0.7}, geometry=False
    )
    rev = uwrctl_pin.example_robot_leg(
        "double_pendulum", joints=["joint2"], locked={"joint1": 0.7}, geometry=False
    )
    upright = uwrctl_pin.example_robot_leg(
        "double_pendulum_continuous", joints=["joint2"], geometry=False
    )
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 1)
        np.testing.assert_allclose(cont.gravity_torque(q), rev.gravity_torque(q), atol=1e-14)
    # the lock really moved joint 1: gravity on joint 2 differs from joint 1 at 0
    q = np.array([0.3])
    assert abs(cont.gravity_torque(q)[0] - upright.gravity_torque(q)[0]) > 1e-3


def test_anymal_c_link_and_joint_share_names():
    """Regression: anymal_c's link ``LF_HAA`` and joint ``LF_HAA`` no longer break reduction."""
    leg = _example_leg("anymal_c")
    assert leg.joint_names == ("LF_HAA", "LF_HFE", "LF_KFE")
    names = {link.name for link in leg.link_masses}
    assert {"LF_HFE", "LF_KFE", "LF_FOOT"} <= names  # the file's link names are kept
    q = np.array([0.1, 0.4, -0.8])
    assert_spd(leg.mass_matrix(q))
    frames = leg.frame_positions(q)
    assert "LF_HFE_link" in frames  # the renamed body frame
    np.testing.assert_allclose(
        leg.inverse_dynamics(q, np.zeros(3), leg.forward_dynamics(q, np.zeros(3), np.ones(3))),
        np.ones(3), atol=1e-9,
    )


@pytest.mark.parametrize("robot", sorted(uwrctl_pin.legs.EXAMPLE_ROBOTS))
def test_every_listed_example_robot_loads(robot):
    """Every robot of EXAMPLE_ROBOTS loads with an SPD M."""
    leg = _example_leg(robot)
    assert leg.p >= 1
    assert leg.total_mass > 0.0
    assert_spd(leg.mass_matrix(np.clip(np.zeros(leg.p), leg.lower, leg.upper)))
