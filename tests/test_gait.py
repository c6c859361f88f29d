"""The foot path (C2 at liftoff/touchdown, stance on the ground, apex) and its IK reference."""

from __future__ import annotations

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.exceptions import FootFrameError, GaitError, WorkspaceError
from uwrctl_pin.walking import (
    FootIK,
    GaitParameters,
    GaitReference,
    StepGait,
    foot_task_basis,
    leg_with_foot,
)

PARAMS = GaitParameters(step=0.1, height=0.05, period=1.0, duty=0.6, phase=0.15)
CRAB_CENTER = (0.40, 0.0, -0.22)


@pytest.fixture(scope="module")
def crab():
    return u.bundled_leg("uwr_leg_3link")


@pytest.fixture(scope="module")
def crab_reference(crab):
    return GaitReference(crab, StepGait(PARAMS, center=CRAB_CENTER))


def _fd(f, t, h):
    return (np.asarray(f(t + h)) - np.asarray(f(t - h))) / (2 * h)


# ---------------------------------------------------------------------- the path
def test_path_is_c2_across_touchdown_and_liftoff():
    path = StepGait(PARAMS, center=(0.3, 0.0, -0.2))
    touchdown, liftoff = path.knots()
    for knot in (touchdown, liftoff, touchdown + PARAMS.period):
        for eps in (1e-4, 1e-6):
            before, after = path.evaluate(knot - eps), path.evaluate(knot + eps)
            for k in range(3):  # p, pdot, pddot continuous: the jump vanishes with eps
                assert np.max(np.abs(after[k] - before[k])) < 2000 * eps  # jerk-bounded
    # pdot and pddot are the derivatives of p (central differences away from the knots).
    h = 1e-6
    for t in np.linspace(0.01, 1.99, 157):
        if np.min(np.abs(np.mod(t, 1.0) - np.mod(np.array([touchdown, liftoff]), 1.0))) < 1e-3:
            continue
        p, v, a = path.evaluate(t)
        assert np.allclose(_fd(lambda s: path.evaluate(s)[0], t, h), v, atol=1e-6)
        assert np.allclose(_fd(lambda s: path.evaluate(s)[1], t, h), a, atol=1e-4)


def test_stance_on_the_ground_and_zero_velocity_relative_to_it():
    path = StepGait(PARAMS, center=(0.3, 0.0, -0.2))
    ground_velocity = -PARAMS.speed * path.direction
    times = np.linspace(0, 2, 801)
    stance = path.in_stance(times)
    assert 0.55 < stance.mean() < 0.65
    for t in times[stance]:
        p, v, a = path.evaluate(t)
        assert abs(p[2] - (-0.2)) < 1e-15
        assert np.allclose(v, ground_velocity, atol=1e-12)
        assert np.allclose(a, 0.0, atol=1e-12)
    touchdown, liftoff = path.knots()
    for knot in (touchdown, liftoff):
        p, v, a = path.evaluate(knot)
        assert np.allclose(v, ground_velocity, atol=1e-9)   # zero relative velocity
        assert np.allclose(a, 0.0, atol=1e-9)              # and acceleration


def test_swing_apex_at_the_step_height_and_stroke_length():
    path = StepGait(PARAMS, center=(0.3, 0.0, -0.2))
    times = np.linspace(0, 1, 20001)
    z = path.sample(times)[:, 2] + 0.2
    assert np.max(z) == pytest.approx(PARAMS.height, abs=1e-9)
    assert np.min(z) >= -1e-15  # never below the ground
    stance = path.in_stance(times)
    x = path.sample(times[stance])[:, 0] - 0.3
    assert np.max(x) == pytest.approx(PARAMS.step / 2, abs=1e-4)
    assert np.min(x) == pytest.approx(-PARAMS.step / 2, abs=1e-4)


@pytest.mark.parametrize("kwargs, word", [
    ({"duty": 0.0}, "duty"), ({"duty": 1.0}, "duty"), ({"duty": 1.3}, "duty"),
    ({"period": -1.0}, "period"), ({"period": 0.0}, "period"),
    ({"height": -0.01}, "height"), ({"step": -0.1}, "step"), ({"phase": float("nan")}, "phase"),
])
def test_bad_gait_parameters_are_named(kwargs, word):
    with pytest.raises(GaitError, match=word):
        GaitParameters(**kwargs)


# ---------------------------------------------------------------------- IK
def test_fk_of_q_d_reproduces_the_path(crab_reference):
    ref = crab_reference
    for t in np.linspace(0, 2, 1201):
        q, _, _ = ref.evaluate(t)
        assert np.linalg.norm(ref.foot_point(q) - ref.path.evaluate(t)[0]) < 1e-6


def test_v_d_and_a_d_are_the_derivatives_of_q_d(crab_reference):
    ref = crab_reference
    h = 1e-6
    scale_v = np.max(np.abs(ref.v_nodes))
    scale_a = np.max(np.abs(ref.a_nodes))
    for t in np.linspace(0.003, 1.997, 211):
        _, v, a = ref.evaluate(t)
        assert np.allclose(_fd(lambda s: ref.evaluate(s)[0], t, h), v, atol=1e-6 * scale_v)
        assert np.allclose(_fd(lambda s: ref.evaluate(s)[1], t, h), a, atol=1e-4 * scale_a)


def test_rates_are_the_pseudo_inverse_of_the_foot_rates(crab_reference):
    ref = crab_reference
    ik = ref.ik
    for k in range(0, ref.times.size, 37):
        t = ref.times[k]
        q, v, a = ref.evaluate(t)
        _, pdot, pddot = ref.path.evaluate(t)
        J = ik.jacobian(q)
        assert np.allclose(J @ v, ik.basis.T @ pdot, atol=1e-9)
        assert np.allclose(J @ a, ik.basis.T @ (pddot - ik.drift(q, v)), atol=1e-6)
        # Jdot v against a finite difference of J along v
        h = 1e-7
        Jdot = (ik.jacobian(q + h * v) - ik.jacobian(q - h * v)) / (2 * h)
        assert np.allclose(Jdot @ v, ik.basis.T @ ik.drift(q, v), atol=1e-5)


def test_reference_stays_within_the_joint_limits(crab, crab_reference):
    Q = np.array([crab_reference.evaluate(t)[0] for t in np.linspace(0, 1, 401)])
    assert np.all(Q >= crab.lower) and np.all(Q <= crab.upper)


def test_planar_paper_leg_is_handled_in_its_plane():
    leg = u.paper_leg()
    legf, foot = leg_with_foot(leg)
    assert foot == "tip"
    basis = foot_task_basis(legf, foot)
    assert basis.shape == (3, 2)
    assert np.allclose(basis[1], 0.0, atol=1e-12)  # the plane is x-z (joints about -y)
    ik = FootIK(legf, foot, basis)
    center = ik.foot(np.array([-0.6, 1.2]))
    ref = GaitReference(leg, StepGait(GaitParameters(step=0.3, height=0.15), center=center),
                        q_guess=[-0.6, 1.2])
    for t in np.linspace(0, 1, 301):
        q, _, _ = ref.evaluate(t)
        assert np.linalg.norm(ref.foot_point(q) - ref.path.evaluate(t)[0]) < 1e-6
    with pytest.raises(WorkspaceError, match="plane"):
        GaitReference(leg, StepGait(GaitParameters(), center=center + [0, 0.1, 0]))


def test_solo12_foot_frame_is_the_urdf_foot():
    leg = u.example_robot_leg("solo12", geometry=False)
    ref = GaitReference(leg, StepGait(GaitParameters(step=0.08, height=0.04, period=0.5),
                                      center=(0.0, 0.06, -0.2)))
    assert ref.foot == "FL_FOOT"
    for t in np.linspace(0, 0.5, 101):
        q, _, _ = ref.evaluate(t)
        assert np.linalg.norm(ref.foot_point(q) - ref.path.evaluate(t)[0]) < 1e-6


def test_unreachable_and_singular_paths_are_named_before_a_run(crab):
    with pytest.raises(WorkspaceError, match=r"t = [0-9.]+ s.*|cannot reach the point"):
        GaitReference(crab, StepGait(PARAMS, center=(0.9, 0.0, -0.2)))
    try:
        GaitReference(crab, StepGait(PARAMS, center=(0.9, 0.0, -0.2)))
    except WorkspaceError as exc:
        assert "cannot reach the point [" in str(exc) and "t = " in str(exc)
    # through full stretch (q = 0 points the leg straight along x at z = 0: reach 0.63 m)
    with pytest.raises(WorkspaceError, match="singularity|cannot reach"):
        GaitReference(crab, StepGait(GaitParameters(step=0.1, height=0.0), center=(0.6, 0, 0.0)))


def test_unknown_foot_frame_lists_the_frames(crab):
    with pytest.raises(FootFrameError, match="no frame 'hoof'.*tibia_pitch"):
        GaitReference(crab, StepGait(PARAMS, center=CRAB_CENTER), foot="hoof")


def test_evaluate_into_matches_evaluate(crab_reference):
    q, v, a = np.zeros(3), np.zeros(3), np.zeros(3)
    for t in (0.0, 0.37, 5.91, -0.2):
        crab_reference.evaluate_into(t, q, v, a)
        q2, v2, a2 = crab_reference.evaluate(t + 3 * crab_reference.period)
        assert np.allclose(q, q2) and np.allclose(v, v2) and np.allclose(a, a2)


def test_redundant_planar_leg_uses_pink_and_closes():
    """A planar 3-link leg moves its foot in 2D with 3 joints: pink's QP with a posture."""
    leg = u.load_leg(u.legs.serial_chain_urdf(3, axes="yyy"))
    legf, foot = leg_with_foot(leg)
    basis = foot_task_basis(legf, foot)
    assert basis.shape == (3, 2)
    q0 = np.array([0.5, -1.0, 0.6])
    center = FootIK(legf, foot, basis).foot(q0)
    ref = GaitReference(leg, StepGait(GaitParameters(step=0.1, height=0.05), center=center),
                        q_guess=q0, nodes=200)
    assert ref.ik.method == "pink"
    assert np.max(np.abs(ref.q_nodes[-1] - ref.q_nodes[0])) < 1e-9
    h = 1e-6
    for t in np.linspace(0.01, 0.99, 97):
        q, v, _ = ref.evaluate(t)
        assert np.linalg.norm(ref.foot_point(q) - ref.path.evaluate(t)[0]) < 1e-6
        assert np.allclose(_fd(lambda s: ref.evaluate(s)[0], t, h), v, atol=1e-5)
