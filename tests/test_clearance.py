"""Leg clearance (coal distances on the collision model) and the envelope's guarantee."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.exceptions import ParameterError, ShapeError
from uwrctl_pin.locomotion.clearance import (
    BODY,
    LegClearance,
    MeshShape,
    PairRules,
    envelope_clearance,
    guaranteed_width,
    leg_neighbours,
)
from uwrctl_pin.robot import crab_robot, load_robot

FOOT_R = 0.03  # the crab's foot sphere (urdf/crab_robot.urdf)


@pytest.fixture(scope="module")
def crab():
    return crab_robot()


@pytest.fixture(scope="module")
def clearance(crab):
    return LegClearance(crab)


def _angles(robot, **legs):
    """The standing angles with some legs' angles replaced (leg -> 3 angles)."""
    angles = np.array(robot.standing_angles, dtype=float)
    names = robot.joint_names
    for leg, values in legs.items():
        for joint, value in zip(robot.legs[leg].joints, values, strict=True):
            angles[names.index(joint)] = value
    return angles


def test_crab_pairs_are_neighbours_on_a_side_and_the_body(crab, clearance):
    neighbours = leg_neighbours(crab)
    assert neighbours == [("L1", "L2"), ("L2", "L3"), ("R1", "R2"), ("R2", "R3")]
    for leg in crab.leg_names:
        mine = [p for p in neighbours if leg in p]
        assert len(mine) <= 2
        for a, b in mine:  # the same side: the hips' y have one sign
            assert np.sign(crab.hip_placement(a).translation[1]) == \
                np.sign(crab.hip_placement(b).translation[1])
    # 4 neighbour pairs x 4 x 4 shapes (coxa, femur, tibia, foot) + 6 legs x 3 shapes x body
    # (the coxa is mounted on the carapace: adjacent, skipped); none touches at standing.
    assert clearance.n_pairs == 4 * 16 + 6 * 3
    assert clearance.excluded == ()
    body_pairs = [p for p in clearance.pairs if BODY in (p.leg_a, p.leg_b)]
    assert len(body_pairs) == 18
    assert not any("coxa" in p.link_a or "coxa" in p.link_b for p in body_pairs)
    across = leg_neighbours(crab, across=True)
    assert across[4:] == [("L1", "R1"), ("L3", "R3")]


def test_standing_crab_is_clear(crab, clearance):
    d = clearance.distances(crab.standing_configuration())
    assert d.shape == (clearance.n_pairs,)
    assert np.all(d > 0.01)


def test_foot_spheres_match_the_closed_form(crab):
    feet = LegClearance(crab, pairs=[("L1_foot", "L2_foot")])
    assert feet.n_pairs == 1
    rng = np.random.default_rng(3)
    for _ in range(20):
        angles = _angles(crab, L1=rng.uniform([-0.7, -0.5, -2.2], [0.7, 1.0, 0.0]),
                         L2=rng.uniform([-0.7, -0.5, -2.2], [0.7, 1.0, 0.0]))
        q = crab.configuration(angles)
        f = crab.foot_positions(q)
        expected = np.linalg.norm(f["L1"] - f["L2"]) - 2 * FOOT_R
        assert feet.distances(q)[0] == pytest.approx(expected, abs=1e-9)


def test_legs_posed_into_each_other_give_penetration(crab, clearance):
    # L1 (hip yawed 70 deg) swung back, L2 (90 deg) swung forward, both horizontal: crossed.
    q = crab.configuration(_angles(crab, L1=(0.7, 0.0, 0.0), L2=(-0.7, 0.0, 0.0)))
    d, pair = clearance.closest(q)
    assert d < 0.0
    assert {pair.leg_a, pair.leg_b} == {"L1", "L2"}
    # A foot pressed into the other foot: depth = r1 + r2 - |c1 - c2|.
    feet = LegClearance(crab, pairs=[("L1_foot", "L2_foot")])
    f = crab.foot_positions(q)
    assert feet.minimum(q) == pytest.approx(np.linalg.norm(f["L1"] - f["L2"]) - 2 * FOOT_R,
                                            abs=1e-9)


def test_clearance_depends_on_the_joints_only(crab, clearance):
    rng = np.random.default_rng(0)
    angles = _angles(crab, L2=(0.3, 0.4, -1.5), R1=(-0.5, 0.8, -1.0))
    base_a = pin.SE3(pin.rpy.rpyToMatrix(0.2, -0.3, 1.1), np.array([1.0, -2.0, 0.4]))
    base_b = pin.SE3(pin.rpy.rpyToMatrix(-0.4, 0.1, -2.0), rng.normal(size=3))
    qa, qb = crab.configuration(angles, base_a), crab.configuration(angles, base_b)
    da, db = clearance.distances(qa), clearance.distances(qb)
    np.testing.assert_allclose(da, db, atol=1e-8)
    # ... and equal to coal's distances of the shapes where the two bodies put them in the
    # world (the model's requests at coal's default GJK tolerance, 1e-6 m).
    for q in (qa, qb):
        data = pin.GeometryData(clearance.geometry_model)
        pin.computeDistances(crab.model, crab.model.createData(), clearance.geometry_model,
                             data, q)
        world = np.array([r.min_distance for r in data.distanceResults])
        np.testing.assert_allclose(world, da, atol=5e-6)
    # The joint angles alone are a configuration with the body at the origin.
    np.testing.assert_allclose(clearance.distances(angles), da, atol=1e-9)


def test_over_run_finds_the_minimum_its_time_and_pair(crab, clearance):
    start = _angles(crab)
    end = _angles(crab, L1=(0.7, 0.0, 0.0), L2=(-0.7, 0.0, 0.0))
    s = np.linspace(0.0, 1.0, 41)
    s = np.concatenate([s, s[::-1]])  # in and back out
    Q = start + s[:, None] * (end - start)
    t = 0.01 * np.arange(len(s))
    run = clearance.over_run(t, Q)
    table = np.array([clearance.distances(row) for row in Q])
    assert run.minimum == pytest.approx(table.min())
    assert run.time == pytest.approx(t[np.argmin(table.min(axis=1))])
    assert {run.pair.leg_a, run.pair.leg_b} == {"L1", "L2"}
    np.testing.assert_allclose(run.per_pair_minimum, table.min(axis=0))
    assert not run.kept
    strided = clearance.over_run(t, Q, every=7)
    rows = sorted({*range(0, len(t), 7), len(t) - 1})
    np.testing.assert_allclose(strided.times, t[rows])
    assert strided.minimum == pytest.approx(table[rows].min())
    d = run.as_dict()
    assert d["clearance_min"] == pytest.approx(run.minimum)
    assert len(d["per_pair"]) == clearance.n_pairs


def test_bad_input_names_what_is_wrong(crab, clearance):
    with pytest.raises(ShapeError, match="25"):
        clearance.distances(np.zeros(5))
    with pytest.raises(ShapeError, match="same non-zero"):
        clearance.over_run(np.zeros(3), np.tile(crab.standing_configuration(), (4, 1)))
    with pytest.raises(ParameterError, match="every"):
        clearance.over_run(np.zeros(2), np.tile(crab.standing_configuration(), (2, 1)), 0)
    with pytest.raises(ParameterError, match="no_such_link"):
        LegClearance(crab, pairs=[("L1_foot", "no_such_link")])
    with pytest.raises(ParameterError, match="collision geometry"):
        LegClearance(crab_robot(geometry=False))
    with pytest.raises(ParameterError, match="width"):
        envelope_clearance(clearance, np.tile(crab.standing_angles, (2, 1)), -0.1)


def test_solo12_pairs_and_distances():
    from uwrctl_pin.robot import example_robot

    try:
        solo = example_robot("solo12")
    except Exception as exc:  # example-robot-data not installed
        pytest.skip(f"solo12 not available: {exc}")
    assert leg_neighbours(solo) == [("FL", "HL"), ("FR", "HR")]
    assert leg_neighbours(solo, across=True)[2:] == [("FL", "FR"), ("HL", "HR")]
    c = LegClearance(solo, PairRules(across=True))
    # 4 leg pairs x 4 x 4 meshes (shoulder, upper, lower, foot) + 4 legs x 3 x the base.
    assert c.n_pairs + len(c.excluded) == 4 * 16 + 4 * 3
    q = solo.standing_configuration()
    d = c.distances(q)
    assert np.all(np.isfinite(d)) and np.all(d > 0.0)
    moved = q.copy()
    moved[:7] = pin.SE3ToXYZQUAT(pin.SE3(pin.rpy.rpyToMatrix(0.3, 0.2, -1.0),
                                         np.array([0.5, 0.1, 0.2])))
    np.testing.assert_allclose(c.distances(moved), d, atol=1e-8)
    data = pin.GeometryData(c.geometry_model)
    pin.computeDistances(solo.model, solo.model.createData(), c.geometry_model, data, moved)
    world = np.array([r.min_distance for r in data.distanceResults])
    np.testing.assert_allclose(world, d, atol=5e-6)
    # The left legs swung towards each other come closer; swung through each other, their
    # meshes intersect (coal reports 0 for meshes in contact, no depth).
    fl_hl = [k for k, p in enumerate(c.pairs) if {p.leg_a, p.leg_b} == {"FL", "HL"}]
    closer = c.distances(solo.configuration({"FL_HFE": 0.5, "HL_HFE": -0.5}))
    assert closer[fl_hl].min() < d[fl_hl].min()
    crossed = c.distances(solo.configuration({"FL_HFE": 1.0, "HL_HFE": -1.0}))
    assert crossed[fl_hl].min() <= 0.0
    # The meshes' convex hulls contain the meshes: their distances are never above.
    hulls = LegClearance(solo, PairRules(across=True, exclude_touching=False),
                         meshes=MeshShape.CONVEX)
    exact = LegClearance(solo, hulls.pair_names())
    for q_test in (q, solo.configuration({"FL_HFE": 0.5, "HL_HFE": -0.5, "FR_KFE": -1.0})):
        assert np.all(hulls.distances(q_test) <= exact.distances(q_test) + 1e-6)
    assert isinstance(solo.collision_model.geometryObjects[1].geometry, coal.BVHModelBase)


# ---------------------------------------------------------------------- the envelope's bound
def test_envelope_bound_is_never_above_the_true_distance(crab, clearance):
    rng = np.random.default_rng(7)
    phase = np.linspace(0.0, 2 * np.pi, 6, endpoint=False)
    ref = np.array([_angles(crab, L1=(0.3 * np.sin(p), 0.25 + 0.3 * np.cos(p), -1.8),
                            L2=(-0.3 * np.sin(p), 0.25 - 0.3 * np.cos(p), -1.8),
                            R2=(0.5 * np.cos(p), 0.5, -1.2)) for p in phase])
    width = np.array([0.08, 0.05, 0.03] * 6)
    env = envelope_clearance(clearance, ref, width)
    assert env.reference_minimum > 0.0 > env.minimum  # a clear reference, a wide envelope
    assert env.lower.shape == (len(ref), clearance.n_pairs)
    np.testing.assert_array_less(env.lower, env.reference_distance + 1e-12)
    worst = np.inf
    for k, angles in enumerate(ref):
        for _ in range(150):
            # Uniform inside the box, and its corners (the largest deviations) half the time.
            e = rng.uniform(-1, 1, size=width.size)
            if rng.random() < 0.5:
                e = np.sign(e)
            d = clearance.distances(angles + e * width)
            assert np.all(d >= env.lower[k] - 1e-9)
            worst = min(worst, float(np.min(d - env.lower[k])))
    assert worst >= -1e-9
    # A uniform width below a* keeps the bound positive, above it does not.
    a_star = guaranteed_width(clearance, ref)
    assert a_star == pytest.approx(env.width_star)
    assert envelope_clearance(clearance, ref, 0.99 * a_star).minimum > 0.0
    assert envelope_clearance(clearance, ref, 1.01 * a_star).minimum < 0.0


TWO_ARMS = """<robot name="two_arms">
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  {legs}
</robot>"""

ARM = """
  <joint name="{n}_yaw" type="revolute"><parent link="base"/><child link="{n}_link"/>
    <origin xyz="{x} 0.2 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="{n}_link"><inertial><mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="{n}_foot_fixed" type="fixed"><parent link="{n}_link"/><child link="{n}_foot"/>
    <origin xyz="0 {L} 0"/></joint>
  <link name="{n}_foot"><inertial><mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><geometry><sphere radius="{r}"/></geometry></collision></link>"""


def test_guaranteed_width_by_hand():
    """Two arms yawing about z at x = +-0.1, spheres r at L out: a* = (0.2 - 2r) / 2(L + r)."""
    L, r = 0.3, 0.03
    xml = TWO_ARMS.format(legs="".join(ARM.format(n=n, x=x, L=L, r=r)
                                       for n, x in (("A", 0.1), ("B", -0.1))))
    robot = load_robot(xml)
    c = LegClearance(robot)
    assert c.n_pairs == 1
    ref = np.zeros((3, 2))
    a_star = guaranteed_width(c, ref)
    assert a_star == pytest.approx((0.2 - 2 * r) / (2 * (L + r)), rel=1e-9)
    env = envelope_clearance(c, ref, a_star)
    assert env.minimum == pytest.approx(0.0, abs=1e-12)
    # Each arm's sphere moves at most (L + r) a*: the half of the gap each may take.
    for leg in ("A", "B"):
        np.testing.assert_allclose(env.leg_deviation[leg], (L + r) * a_star, rtol=1e-9)
    # The arms really touch when both turn towards each other by asin((0.2 - 2r) / 2L):
    # a* is below it by the radius' share of the reach (chord <= arc, r counted in rho).
    a_touch = np.arcsin((0.2 - 2 * r) / (2 * L))
    assert a_star < a_touch < 1.15 * a_star
    assert c.minimum(np.array([a_touch, -a_touch])) == pytest.approx(0.0, abs=1e-9)
    assert c.minimum(np.array([a_star, -a_star])) > 0.0
