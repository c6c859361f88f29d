"""The water plant's two dynamics paths agree, and the fast one is Pinocchio's ABA without water.

A plant whose only effect adding inertia is the water runs the water's articulated-body
stage (one compiled call per RK4 stage, ``I + M_A`` per body, the other effects' forces as
joint torques); every other plant with added inertia runs Pinocchio's CRBA +
nonLinearEffects and a Cholesky solve of ``M + sum J^T M_A J``. Both are
checked here on chains and a branched tree with revolute, continuous, prismatic and
unaligned joints, full (coupled) 6 x 6 added-mass matrices, drag elements and a current.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.damping import JointDamping
from uwrctl_pin.effects.water import LinkHydrodynamics, Water, WaterEffect, water_preset
from uwrctl_pin.effects.water.kernel import (
    ELEMENT_WIDTH,
    PLATE_A,
    PLATE_AREA,
    PLATE_B,
    PLATE_SLOPE,
    PLATE_X,
    PLATE_Y,
)
from uwrctl_pin.effects.water.medium import ConstantCurrent
from uwrctl_pin.legs.leg import Leg, bundled_leg, load_leg, paper_leg
from uwrctl_pin.plants import kernels as k
from uwrctl_pin.plants.effect import Kinematics, PlantEffect
from uwrctl_pin.plants.pinocchio import PinocchioPlant

_LINK = """<link name="{name}">
    <inertial><origin xyz="{com}" rpy="{rpy}"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0.001" ixz="-0.002" iyy="{iyy}" iyz="0.0015" izz="{izz}"/>
    </inertial></link>"""
_JOINT = """<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>"""


def _tree_urdf() -> str:
    """A base carrying a 4-joint branch (revolute, prismatic, continuous unaligned,
    revolute) and a 2-joint branch: every 1-DoF joint kind the water kernel covers."""
    limit = '<limit lower="-2" upper="2" effort="50" velocity="10"/>'
    joints = [  # name, kind, parent, child, xyz, rpy, axis
        ("a1", "revolute", "base", "l1", "0 0 0", "0 0 0", "0 0 1"),
        ("a2", "prismatic", "l1", "l2", "0.2 0 0", "0.1 0 0", "1 0 0"),
        ("a3", "continuous", "l2", "l3", "0.1 0.05 0", "0 0.3 0", "0.3 0.9 0.1"),
        ("a4", "revolute", "l3", "l4", "0 0 -0.3", "0.2 -0.1 0.4", "0 1 0"),
        ("b1", "revolute", "base", "m1", "-0.1 0 0", "0 0 1.2", "1 0 0"),
        ("b2", "revolute", "m1", "m2", "0 0.25 0", "0 0 0", "0.6 0 0.8"),
    ]
    links = ['<link name="base"/>']
    rng = np.random.default_rng(11)
    for _, _, _, child, *_ in joints:
        com = " ".join(f"{x:.3f}" for x in rng.uniform(-0.15, 0.15, 3))
        links.append(_LINK.format(name=child, com=com, rpy="0.1 0.2 0.3",
                                  mass=f"{rng.uniform(0.5, 2.0):.3f}", ixx="0.03",
                                  iyy="0.04", izz="0.05"))
    body = [_JOINT.format(name=n, kind=kd, parent=p, child=c, xyz=x, rpy=r, axis=a,
                          limit="" if kd == "continuous" else limit)
            for n, kd, p, c, x, r, a in joints]
    return '<robot name="water_tree">' + "".join(links) + "".join(body) + "</robot>"


def _random_records(leg: Leg, seed: int = 5) -> list[LinkHydrodynamics]:
    """Per moving body: a volume, a centre, a full SPD added mass (coupled linear and angular
    terms) and three drag elements with every coefficient set."""
    rng = np.random.default_rng(seed)
    model = leg.model
    records = []
    for joint in range(1, model.njoints):
        A = rng.standard_normal((6, 6)) * 0.05
        elements = np.zeros((3, ELEMENT_WIDTH))
        for e in range(3):
            axis = rng.standard_normal(3)
            elements[e, 0:3] = rng.uniform(-0.2, 0.2, 3)
            elements[e, 3:6] = axis / np.linalg.norm(axis)
            elements[e, 6:10] = (0.02, 0.005, 0.003, 0.4)
        # the last also a plate (its lift), normal along its axis
        x_p = np.cross(elements[2, 3:6], [0.0, 0.0, 1.0])
        x_p /= np.linalg.norm(x_p)
        elements[2, PLATE_X:PLATE_X + 3] = x_p
        elements[2, PLATE_Y:PLATE_Y + 3] = np.cross(elements[2, 3:6], x_p)
        elements[2, PLATE_A], elements[2, PLATE_B] = 0.3, 0.2
        elements[2, PLATE_AREA], elements[2, PLATE_SLOPE] = 0.06, -1.0
        records.append(LinkHydrodynamics(
            link=f"body{joint}", joint=joint, placement=pin.SE3.Identity(),
            volume=float(rng.uniform(2e-4, 1e-3)), centre=rng.uniform(-0.1, 0.1, 3),
            added_mass=(A @ A.T + 1e-3 * np.eye(6)) / 1025.0, elements=elements))
    return records


def _legs() -> dict[str, tuple[Leg, list[LinkHydrodynamics] | None]]:
    tree = load_leg(_tree_urdf())
    model = tree.model.copy()
    model.armature = np.linspace(0.01, 0.06, model.nv)  # aba and crba both count it
    armed = Leg.from_model(model, name="water_tree_armature")
    return {"paper": (paper_leg(), None), "crab": (bundled_leg("uwr_leg_3link"), None),
            "tree": (tree, _random_records(tree)), "tree+armature": (armed, _random_records(armed))}


LEGS = _legs()


def _water(records, density=1025.0, current=(0.3, -0.1, 0.05)):
    return WaterEffect(Water(density, ConstantCurrent(current)), records=records)


class _ZeroInertia(PlantEffect):
    """Adds a zero inertia: a second effect adding inertia, so the plant takes the CRBA path."""

    name = "zero"
    kinematics = Kinematics.NONE

    def attach(self, leg):
        self._zero, self._zeros = np.zeros(leg.model.nv), np.zeros((leg.model.nv,) * 2)

    def generalized_force(self, t, q, v, model, data):
        return self._zero

    def added_inertia(self, q, model, data):
        return self._zeros


def _fused_acceleration(effect: WaterEffect, leg: Leg, q, v, tau) -> np.ndarray:
    rk = np.zeros((k.RK_ROWS, leg.p))
    rk[k.RK_Q], rk[k.RK_V], rk[k.RK_TORQUE] = q, v, tau
    assert effect.fused_rk4_stage is not None
    effect.fused_rk4_stage(0, 0.0, 1e-3, rk, leg.configuration(q))
    return rk[k.RK_SLOPES + 4].copy()  # stage 0's acceleration slope


@pytest.mark.parametrize("name", list(LEGS))
def test_articulated_stage_equals_the_crba_solve(name):
    leg, records = LEGS[name]
    fast = PinocchioPlant(leg, effects=[_water(records)])
    general = PinocchioPlant(leg, effects=[_water(records), _ZeroInertia()])
    assert fast.effects[0].adds_inertia and fast.effects[0].fused_rk4_stage is not None
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, v = rng.uniform(-1.2, 1.2, leg.p), rng.uniform(-2.0, 2.0, leg.p)
        tau = rng.uniform(-5.0, 5.0, leg.p)
        expected = general.acceleration(0.0, q, v, tau)  # crba + nle + Cholesky
        got = _fused_acceleration(fast.effects[0], fast.leg, q, v, tau)
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    # A whole step, and the logged generalized water forces of its last stage.
    q0, v0, tau = rng.uniform(-1, 1, leg.p), rng.uniform(-1, 1, leg.p), rng.uniform(-3, 3, leg.p)
    for plant in (fast, general):
        plant.reset(0.0, q0, v0)
        assert plant.step(0.0, tau, 1e-3)
    np.testing.assert_allclose(fast.q, general.q, atol=1e-13)
    np.testing.assert_allclose(fast.v, general.v, atol=1e-11)
    for key in ("water_buoyancy", "water_drag", "water_added"):
        np.testing.assert_allclose(fast.signals()[key], general.signals()[key], atol=1e-10)


def test_other_effects_forces_enter_the_articulated_stage():
    """Water and joint damping (a joint-space force) step as the CRBA path steps them."""
    leg, records = LEGS["tree"]
    damping = np.linspace(0.5, 2.0, leg.p)
    fast = PinocchioPlant(leg, effects=[_water(records), JointDamping(damping)])
    general = PinocchioPlant(leg, effects=[_water(records), JointDamping(damping),
                                           _ZeroInertia()])
    rng = np.random.default_rng(8)
    q0, v0, tau = rng.uniform(-1, 1, leg.p), rng.uniform(-2, 2, leg.p), rng.uniform(-3, 3, leg.p)
    for plant in (fast, general):
        plant.reset(0.0, q0, v0)
        for n in range(20):
            assert plant.step(n * 1e-3, tau, 1e-3)
    np.testing.assert_allclose(fast.q, general.q, atol=1e-12)
    np.testing.assert_allclose(fast.v, general.v, atol=1e-10)
    undamped = PinocchioPlant(leg, effects=[_water(records)])
    undamped.reset(0.0, q0, v0)
    for n in range(20):
        undamped.step(n * 1e-3, tau, 1e-3)
    assert np.abs(undamped.v - fast.v).max() > 1e-3  # the damping did act


@pytest.mark.parametrize("name", list(LEGS))
def test_articulated_stage_without_water_is_pinocchio_aba(name):
    leg, records = LEGS[name]
    if records is not None:  # linear damping is not scaled by the density: remove it too
        keep = np.ones(ELEMENT_WIDTH)
        keep[9] = 0.0
        records = [dataclasses.replace(r, elements=r.elements * keep) for r in records]
    effect = _water(records, density=0.0, current=(0.0, 0.0, 0.0))
    effect.attach(leg)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, v = rng.uniform(-1.5, 1.5, leg.p), rng.uniform(-3.0, 3.0, leg.p)
        tau = rng.uniform(-10.0, 10.0, leg.p)
        expected = pin.aba(leg.model, leg.model.createData(), leg.configuration(q), v, tau)
        got = _fused_acceleration(effect, leg, q, v, tau)
        np.testing.assert_allclose(got, expected, rtol=1e-11, atol=1e-11 * np.abs(expected).max())


def test_a_floating_base_takes_the_crba_path():
    model = pin.buildModelFromXML(_tree_urdf(), pin.JointModelFreeFlyer())
    data = model.createData()
    records = [LinkHydrodynamics(link="b", joint=2, placement=pin.SE3.Identity(),
                                 volume=1e-3, added_mass=np.eye(6) * 1e-3)]
    effect = WaterEffect(Water(1025.0), records=records)
    # Leg refuses a floating base, so attach through a minimal stand-in of the plant's leg.
    stand_in = type("PlantLeg", (), {"model": model, "collision_model": None})()
    effect.attach(stand_in)  # type: ignore[arg-type]
    assert effect.adds_inertia and effect.fused_rk4_stage is None
    config = pin.integrate(model, pin.neutral(model), np.full(model.nv, 0.2))
    pin.computeJointJacobians(model, data, config)
    M_A = effect.added_inertia(config, model, data)
    J = pin.getJointJacobian(model, data, 2, pin.LOCAL)
    np.testing.assert_allclose(M_A, J.T @ (1025.0 * 1e-3 * np.eye(6)) @ J, atol=1e-12)


class _Probe(PlantEffect):
    """An effect written against the original contract (full kinematics): it records what
    it reads from ``data`` at each stage."""

    name = "probe"

    def attach(self, leg):
        self.frame = leg.model.getFrameId(leg.model.frames[-1].name)
        self.seen = []

    def generalized_force(self, t, q, v, model, data):
        self.seen.append((q.copy(), v.copy(), data.oMf[self.frame].homogeneous.copy(),
                          data.v[model.njoints - 1].vector.copy(), data.J.copy()))
        return np.zeros(model.nv)


def test_an_effect_reading_everything_gets_everything_beside_the_water():
    leg = paper_leg()
    probe = _Probe()
    assert probe.kinematics is Kinematics.FULL
    plant = PinocchioPlant(leg, effects=[WaterEffect(water_preset("seawater", (0.3, 0, 0))),
                                         probe])
    plant.reset(0.0, np.array([0.4, -0.7]), np.array([1.0, -2.0]))
    assert plant.step(0.0, np.array([1.0, 2.0]), 1e-3)
    assert len(probe.seen) == 4
    model, data = leg.model, leg.model.createData()
    for q, v, oMf, v_last, J in probe.seen:
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        np.testing.assert_allclose(oMf, data.oMf[probe.frame].homogeneous, atol=1e-14)
        np.testing.assert_allclose(v_last, data.v[model.njoints - 1].vector, atol=1e-14)
        np.testing.assert_allclose(J, data.J, atol=1e-14)


@pytest.mark.parametrize("effects", ["water", "water+damping"])
def test_a_pickled_water_plant_steps_as_the_original(effects):
    leg = bundled_leg("uwr_leg_3link")
    extra = [JointDamping(np.full(leg.p, 0.1))] if effects == "water+damping" else []
    plant = PinocchioPlant(leg, effects=[WaterEffect(water_preset("seawater", (0.2, 0, 0))),
                                         *extra])
    q0, v0, tau = np.array([0.3, -0.5, 0.8]), np.array([0.5, 1.0, -1.0]), np.ones(3)
    plant.reset(0.0, q0, v0)
    plant.step(0.0, tau, 1e-3)  # bind the views before pickling
    copy = pickle.loads(pickle.dumps(plant))
    for n in range(1, 50):
        plant.step(n * 1e-3, tau, 1e-3)
        copy.step(n * 1e-3, tau, 1e-3)
    np.testing.assert_array_equal(plant.q, copy.q)
    np.testing.assert_array_equal(plant.v, copy.v)
    assert np.abs(plant.q - q0).max() > 1e-3  # it moved
