"""A URDF's joint damping and friction: one meaning on every plant, stable at 1 ms.

Issue #22: the default plant ignored a URDF's ``<dynamics>`` while ``--plant pinocchio``
added ``f tanh(v / 1e-3)``, so stiff that RK4 at 1 ms diverged in 8 ms.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

import uwrctl_pin as u
from uwrctl_pin.exceptions import UwrctlError
from uwrctl_pin.legs.robots import example_robot_data_share
from uwrctl_pin.plants.joint_dissipation import dissipation_step
from uwrctl_pin.plants.mujoco import MujocoPlant
from uwrctl_pin.plants.pinocchio import PinocchioPlant
from uwrctl_pin.scenario.spec import parse_scenario, run_scenario


# ---------------------------------------------------------------------- the step's closed forms
def test_coulomb_friction_decelerates_at_f_over_i_and_sticks_exactly():
    inertia, f, h, v = 0.02, 0.5, 1e-3, np.array([1.0])
    speeds = []
    for _ in range(60):
        v = dissipation_step(np.array([[inertia]]), v, h, np.zeros(1), np.array([f]))
        speeds.append(v[0])
    # f / I = 25 rad/s^2: 1 rad/s is gone after 40 steps of 1 ms, then the joint stays put.
    np.testing.assert_allclose(speeds[:39], 1.0 - 25e-3 * np.arange(1, 40), atol=1e-9)
    assert all(s == 0.0 or abs(s) < 1e-12 for s in speeds[40:])


def test_damping_is_backward_euler():
    inertia, d, h = 0.01, 30.0, 1e-3  # h d / I = 3: explicit RK4 would diverge
    v = np.array([2.0])
    for k in range(1, 20):
        v = dissipation_step(np.array([[inertia]]), v, h, np.array([d]), np.zeros(1))
        assert v[0] == pytest.approx(2.0 / (1.0 + h * d / inertia) ** k, rel=1e-12)


def test_the_coupled_step_meets_its_optimality_conditions(rng):
    for _ in range(50):
        B = rng.normal(size=(4, 4))
        M = B @ B.T + 0.1 * np.eye(4)
        v_star = rng.normal(size=4)
        d = rng.uniform(0, 2, 4)
        f = np.array([0.0, 0.5, 3.0, 0.2]) * rng.uniform(0.5, 2)
        h = 1e-2
        v = dissipation_step(M, v_star, h, d, f)
        # (M + h D) v - M v* + h f s = 0, s_i = sign(v_i) where sliding, |s_i| <= 1 stuck.
        s = -((M + h * np.diag(d)) @ v - M @ v_star) / h
        for i in range(4):
            if f[i] == 0:
                assert abs(s[i]) < 1e-8
            elif abs(v[i]) > 1e-9:
                assert s[i] == pytest.approx(f[i] * np.sign(v[i]), abs=1e-7)
            else:
                assert abs(s[i]) <= f[i] + 1e-7
        # It dissipates: the kinetic energy never grows.
        assert v @ M @ v <= v_star @ M @ v_star + 1e-12


# ---------------------------------------------------------------------- one meaning, one name
def _hyq_scenario(plant: dict | None) -> dict:
    data = {
        "name": "hyq-damped", "leg": {"robot": "hyq"},
        "initial": {"q": [0.0, 0.6, -1.2]},
        "reference": {"amplitude": 0.2, "frequency": 2.0, "offset": [0.0, 0.6, -1.2]},
        "disturbance": {"type": "none"},
        "simulation": {"duration": 0.3, "dt": 0.001},
        "controller": {"name": "nonsingular", "switching": "tanh"},
    }
    if plant is not None:
        data["plant"] = plant
    return data


def test_the_default_plant_is_pinocchio_with_the_urdfs_damping():
    leg = u.example_robot_leg("hyq", geometry=False)
    assert np.all(leg.model.damping == 0.1)
    default = run_scenario(parse_scenario(_hyq_scenario(None), "<default>"))
    named = run_scenario(parse_scenario(_hyq_scenario({"engine": "pinocchio"}), "<named>"))
    bare = run_scenario(parse_scenario(_hyq_scenario({"engine": "pinocchio",
                                                      "joint_dynamics": False}), "<bare>"))
    np.testing.assert_array_equal(default.q, named.q)
    np.testing.assert_array_equal(default.tau, named.tau)
    assert np.max(np.abs(default.q - bare.q)) > 1e-7  # the damping is really applied
    dynamics = default.info["plant"]["joint_dynamics"]
    assert dynamics["damping"] == [0.1, 0.1, 0.1]
    assert dynamics["damping_integration"] == "in every RK4 stage"


# ---------------------------------------------------------------------- every robot declaring them
@functools.cache
def _declaring_robots() -> list[tuple[str, tuple[str, ...]]]:
    """Every example-robot-data URDF with a non-zero <dynamics>, and its one-DoF joints.

    Mimic joints cannot be a Leg's coordinates: the leg is every other one-DoF joint.
    """
    robots = example_robot_data_share() / "example-robot-data" / "robots"
    found = []
    for path in sorted(robots.rglob("*.urdf")):
        tree = etree.parse(str(path))
        joints, declares = [], False
        for joint in tree.iter("joint"):
            dynamics = joint.find("dynamics")
            if dynamics is not None and any(float(dynamics.get(k, "0") or 0) > 0
                                            for k in ("damping", "friction")):
                declares = True
            if joint.get("type") in ("revolute", "continuous", "prismatic") \
                    and joint.find("mimic") is None:
                joints.append(joint.get("name"))
        if declares:
            found.append((str(path.relative_to(robots)), tuple(joints)))
    return found


def _leg(entry):
    urdf, joints = entry
    root = example_robot_data_share() / "example-robot-data" / "robots"
    try:
        return u.load_leg(root / urdf, joints=list(joints), geometry=False, gravity=0.0,
                          package_dirs=[example_robot_data_share()])
    except UwrctlError as exc:  # a file no Leg can be made of (said why)
        pytest.skip(f"{urdf}: {exc}")


def test_the_enumeration_finds_the_robots_the_issue_names():
    names = {Path(urdf).name for urdf, _ in _declaring_robots()}
    assert {"hyq_no_sensors.urdf", "go1.urdf", "z1.urdf", "allegro_right_hand.urdf",
            "xarm7.urdf", "talos_reduced.urdf", "panda.urdf"} <= names
    assert len(names) >= 25


def _kinetic(leg, q, v):
    return 0.5 * v @ leg.mass_matrix(q) @ v


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("entry", _declaring_robots(), ids=lambda e: Path(e[0]).stem)
def test_urdf_friction_and_damping_are_stable_at_1_ms(entry, engine):
    leg = _leg(entry)
    damping, friction = np.array(leg.model.damping), np.array(leg.model.friction)
    if engine == "pinocchio":
        plant = PinocchioPlant(leg)
    else:
        try:
            plant = MujocoPlant(leg, integrator="rk4")
        except UwrctlError:
            try:  # MuJoCo refuses some files' inertias: build it from the Leg's model
                plant = MujocoPlant(leg, integrator="rk4", model_source="pinocchio")
            except UwrctlError as exc:
                pytest.skip(f"MuJoCo cannot take {entry[0]}: {exc}")
    # No gravity, no torque, every joint at 1 rad/s (m/s): only dissipation and the
    # (energy-conserving) Coriolis terms act, so the kinetic energy can only fall.
    q0 = np.clip(np.zeros(leg.p), leg.lower, leg.upper)
    plant.reset(0.0, q0, np.ones(leg.p))
    energy = [_kinetic(leg, q0, np.ones(leg.p))]
    for k in range(100):
        assert plant.step(k * 1e-3, np.zeros(leg.p), 1e-3), (entry[0], k)
        energy.append(_kinetic(leg, plant.q, plant.v))
    energy = np.array(energy)
    assert np.all(np.isfinite(energy))
    assert np.all(np.diff(energy) <= 1e-6 * energy[0] + 1e-12), (entry[0], np.diff(energy).max())
    assert energy[-1] < energy[0]
    if engine == "pinocchio":
        dynamics = plant.describe()["joint_dynamics"]
        assert dynamics["damping"] == damping.tolist()
        assert dynamics["friction"] == friction.tolist()
