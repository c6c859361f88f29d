"""The crab robot on MuJoCo against Pinocchio, and standing on flat ground.

References: RK4 of Pinocchio's ``aba`` on the free-flyer model (integrated here, on the
configuration manifold with ``pin.integrate``); the water's generalized force evaluated by
the same effect on the Pinocchio side; the closed-form standing height (the kinematic
standing configuration) and the weight the feet must carry.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.exceptions import ParameterError, ShapeError
from uwrctl_pin.plants.effect import compute_kinematics
from uwrctl_pin.robot import crab_robot

pytest.importorskip("mujoco")

from uwrctl_pin.plants.mujoco_robot import MujocoRobotPlant  # noqa: E402

DT = 1e-3


def _pinocchio_rk4(robot, q0, v0, torque, seconds, force=None):
    """RK4 of ``pin.aba`` (plus an optional generalized force(t, q, v)) at DT, ZOH torque."""
    m, d = robot.model, robot.model.createData()

    def acc(t, q, v, tau):
        extra = np.zeros(m.nv) if force is None else force(t, q, v)
        return pin.aba(m, d, q, v, tau + extra).copy()

    q, v = q0.copy(), v0.copy()
    for k in range(int(round(seconds / DT))):
        t = k * DT
        tau = np.r_[np.zeros(6), torque(t)]
        k1 = acc(t, q, v, tau)
        v2 = v + k1 * DT / 2
        k2 = acc(t + DT / 2, pin.integrate(m, q, v * DT / 2), v2, tau)
        v3 = v + k2 * DT / 2
        k3 = acc(t + DT / 2, pin.integrate(m, q, v2 * DT / 2), v3, tau)
        v4 = v + k3 * DT
        k4 = acc(t + DT, pin.integrate(m, q, v3 * DT), v4, tau)
        q = pin.integrate(m, q, (v + 2 * v2 + 2 * v3 + v4) * DT / 6)
        v = v + (k1 + 2 * k2 + 2 * k3 + k4) * DT / 6
    return q, v


def _mujoco_run(plant, q0, v0, torque, seconds):
    plant.reset(0.0, q0, v0)
    for k in range(int(round(seconds / DT))):
        assert plant.step(k * DT, torque(k * DT), DT)
    return plant.q.copy(), plant.v.copy()


def _flailing(robot, seed=0):
    rng = np.random.default_rng(seed)
    q0 = robot.standing_configuration()
    v0 = np.r_[rng.normal(0.0, 0.3, 6), rng.normal(0.0, 1.0, robot.nv - 6)]
    amplitude = rng.uniform(0.2, 1.0, robot.nv - 6)
    omega = rng.uniform(2.0, 8.0, robot.nv - 6)
    return q0, v0, lambda t: amplitude * np.sin(omega * t)


def test_open_loop_in_free_space_matches_pinocchio():
    robot = crab_robot(gravity=0.0, geometry=False)
    q0, v0, torque = _flailing(robot)
    q_pin, v_pin = _pinocchio_rk4(robot, q0, v0, torque, 1.0)
    q_mj, v_mj = _mujoco_run(MujocoRobotPlant(robot, ground=None), q0, v0, torque, 1.0)
    assert np.abs(q_pin[7:] - q0[7:]).max() > 1.0  # the joints did move
    assert np.abs(q_mj[7:] - q_pin[7:]).max() < 1e-6  # seen 2e-14 rad
    assert np.abs(q_mj[:3] - q_pin[:3]).max() < 1e-6  # seen 1.6e-8 m (our RK4's Lie step)
    assert np.abs(q_mj[3:7] - q_pin[3:7]).max() < 1e-6
    assert np.abs(v_mj - v_pin).max() < 1e-5


def test_state_round_trips_through_mujocos_free_joint_convention():
    robot = crab_robot(geometry=False)
    base = pin.SE3(pin.rpy.rpyToMatrix(0.4, -0.3, 1.2), np.array([0.2, -0.1, 0.5]))
    rng = np.random.default_rng(4)
    q = robot.configuration(rng.uniform(-0.5, 0.5, 18), base=base)
    v = rng.normal(0.0, 1.0, robot.nv)
    plant = MujocoRobotPlant(robot, ground=None)
    plant.reset(0.0, q, v)
    assert np.allclose(plant.q, q, atol=1e-15) and np.allclose(plant.v, v, atol=1e-14)
    # MuJoCo's own velocity of the body origin, in the world, is R v_body
    world = plant.data.qvel[:3]
    assert np.allclose(world, base.rotation @ v[:3], atol=1e-14)


def _water_without_added_mass(robot, current=(0.0, 0.0, 0.0)):
    from uwrctl_pin.effects.water import Water, WaterEffect

    links = [f.name for f in robot.model.frames
             if f.type == pin.FrameType.BODY and f.parentJoint > 0]
    return WaterEffect(Water(1025.0, current),
                       overrides={name: {"added_mass": [0.0] * 6} for name in links})


def test_buoyancy_and_drag_through_the_passive_callback_match_pinocchio():
    robot = crab_robot()
    q0, v0, torque = _flailing(robot, seed=2)
    pin_effect = _water_without_added_mass(robot, current=(0.3, 0.1, 0.0))
    pin_effect.attach(robot)
    data = robot.model.createData()

    def force(t, q, v):
        compute_kinematics(robot.model, data, q, v, pin_effect.kinematics)
        return pin_effect.generalized_force(t, q, v, robot.model, data).copy()

    seconds = 0.5
    q_pin, v_pin = _pinocchio_rk4(robot, q0, v0, torque, seconds, force)
    plant = MujocoRobotPlant(robot, effects=[_water_without_added_mass(robot, (0.3, 0.1, 0.0))],
                             ground=None)
    q_mj, v_mj = _mujoco_run(plant, q0, v0, torque, seconds)
    # the water moved the robot: the body sank less than in vacuum and drifted with the current
    dry, _ = _pinocchio_rk4(robot, q0, v0, torque, seconds)
    assert q_pin[2] - dry[2] > 0.5 * 0.5 * 9.81 * seconds ** 2 * 0.5
    assert np.abs(q_mj[7:] - q_pin[7:]).max() < 1e-6
    assert np.abs(q_mj[:7] - q_pin[:7]).max() < 1e-6
    assert np.abs(v_mj - v_pin).max() < 1e-5


def test_added_mass_is_refused_by_name():
    from uwrctl_pin.effects.water import Water, WaterEffect

    robot = crab_robot()
    plant = MujocoRobotPlant(robot, effects=[WaterEffect(Water(1025.0))], ground=None)
    with pytest.raises(ParameterError, match="effect 'water' adds inertia"):
        plant.reset(0.0, robot.standing_configuration(), np.zeros(robot.nv))


def test_standing_on_flat_dry_ground_with_joints_held():
    robot = crab_robot()
    plant = MujocoRobotPlant(robot, integrator="implicitfast", ground=0.0)
    standing = robot.standing_configuration()
    q0 = standing.copy()
    q0[2] += 0.01  # dropped from 1 cm
    reference = standing[7:]
    feedforward, _ = robot.stance_torques(standing)
    plant.reset(0.0, q0, np.zeros(robot.nv))
    for k in range(3000):  # 3 s
        tau = feedforward + 400.0 * (reference - plant.joint_q) - 20.0 * plant.joint_v
        assert plant.step(k * DT, tau, DT)
    q = plant.q
    roll, pitch, _ = pin.rpy.matrixToRpy(pin.Quaternion(q[6], q[3], q[4], q[5]).matrix())
    # at rest: height of the kinematic standing pose less MuJoCo's soft-contact sink
    # (seen 0.2752 m against 0.2758 m: 0.54 mm), level (seen 0 deg: the crab is symmetric)
    assert np.abs(plant.v).max() < 5e-3
    assert abs(q[2] - standing[2]) < 2e-3
    assert abs(np.degrees(roll)) < 0.01 and abs(np.degrees(pitch)) < 0.01
    forces = plant.contact_forces()
    assert np.all(forces[:, 2] > 0)
    assert forces[:, 2].sum() == pytest.approx(robot.total_mass * 9.81, rel=5e-3)
    assert np.all(np.hypot(forces[:, 0], forces[:, 1]) <= plant.friction * forces[:, 2])


def test_bad_input_is_named():
    robot = crab_robot(geometry=False)
    with pytest.raises(ParameterError, match="integrator 'verlet'"):
        MujocoRobotPlant(robot, integrator="verlet")
    with pytest.raises(ParameterError, match="ground must be a height"):
        MujocoRobotPlant(robot, ground=float("nan"))
    with pytest.raises(ParameterError, match="friction"):
        MujocoRobotPlant(robot, friction=-1.0)
    plant = MujocoRobotPlant(robot, ground=None)
    plant.reset(0.0, robot.standing_configuration(), np.zeros(robot.nv))
    with pytest.raises(ShapeError, match=r"tau must have shape \(18,\)"):
        plant.step(0.0, np.zeros(12), DT)
    with pytest.raises(ParameterError, match="unit quaternion"):
        plant.reset(0.0, np.zeros(robot.nq), np.zeros(robot.nv))


# ---------------------------------------------------------------------- against our plant
def _hold(plant, robot, q0, reference, seconds=3.0):
    plant.reset(0.0, q0, np.zeros(robot.nv))
    for k in range(int(round(seconds / DT))):
        tau = 400.0 * (reference - plant.joint_q) - 20.0 * plant.joint_v
        assert plant.step(k * DT, tau, DT)
    q = plant.q.copy()
    rpy = pin.rpy.matrixToRpy(pin.Quaternion(q[6], q[3], q[4], q[5]).matrix())
    return q, np.degrees(rpy)


def test_standing_height_and_attitude_match_our_robot_plant():
    """Dry, flat ground, joints held by the same PD, a posture that tilts the body (~5 deg
    of pitch), dropped from 1 cm: at rest the body's height within 2 mm and its attitude
    within 0.2 deg of RobotPlant's (seen 1.0 mm and 0.04 deg: MuJoCo's soft contact against
    Hunt-Crossley), and the feet's tangential forces alike (within 15 % of the largest, seen
    4.2 N of 57 N).

    The feet stick where they land (RobotPlant's anchored friction; MuJoCo's with its noslip
    pass, 20 iterations): the legs' sag under the PD is held by friction, 57 N on a foot.
    (Before 0.2 both frictions crept, RobotPlant's regularised Coulomb and MuJoCo's soft
    one without noslip, until the feet carried no tangential force: 6 mm lower, the
    heights within 0.57 mm.)"""
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.plants.robot_plant import RobotPlant

    robot = crab_robot()
    angles = np.asarray(robot.standing_angles) + np.random.default_rng(1).uniform(-0.12, 0.12,
                                                                                  18)
    standing = robot.standing_configuration(angles)
    q0 = standing.copy()
    q0[2] += 0.01
    mujoco = MujocoRobotPlant(robot, integrator="implicitfast", ground=0.0)
    mujoco.model.opt.noslip_iterations = 20
    ours = RobotPlant.from_robot(robot, terrain=FlatTerrain())
    q_mj, att_mj = _hold(mujoco, robot, q0, standing[7:])
    q_us, att_us = _hold(ours, robot, q0, standing[7:])
    assert abs(att_mj[1]) > 2.0  # the posture does tilt the body
    assert abs(q_mj[2] - q_us[2]) < 2e-3
    assert np.abs(att_mj - att_us).max() < 0.2
    f_mj, f_us = mujoco.contact_forces()[:, :2], ours.contact_forces()[:, :2]
    assert np.abs(f_us).max() > 40.0  # friction holds the sagging legs
    assert np.abs(f_mj - f_us).max() < 0.15 * np.abs(f_us).max()


def test_the_terrain_heightfield_is_where_the_terrain_is():
    """A flat terrain raised by 5 cm as a MuJoCo hfield: the body rests 5 cm higher than on
    the plane; on a rough seabed every foot rests on the terrain's surface below it."""
    from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed

    robot = crab_robot()
    standing = robot.standing_configuration()
    q0 = standing.copy()
    q0[2] += 0.01
    plane, _ = _hold(MujocoRobotPlant(robot, integrator="implicitfast", ground=0.0), robot,
                     q0, standing[7:], 2.0)
    raised = q0.copy()
    raised[2] += 0.05
    hfield, _ = _hold(MujocoRobotPlant(robot, integrator="implicitfast",
                                       terrain=FlatTerrain(0.05, extent=3.0)), robot, raised,
                      standing[7:], 2.0)
    assert hfield[2] - plane[2] == pytest.approx(0.05, abs=1e-4)
    rough = RoughSeabed(0.02, 0.4, seed=3, extent=3.0, resolution=0.05)
    lift = max(float(rough.height(p[0], p[1])) for p in robot.foot_positions(standing).values())
    start = q0.copy()
    start[2] += lift
    plant = MujocoRobotPlant(robot, integrator="implicitfast", terrain=rough)
    q, attitude = _hold(plant, robot, start, standing[7:], 2.0)
    assert np.abs(attitude[:2]).max() > 0.3  # the seabed tilts the body
    for name, foot in robot.foot_positions(q).items():
        bottom = foot[2] - plant.foot_radii[name]
        # resting on the surface (seen sunk 0.05-0.76 mm: soft contact; the sphere touches
        # the triangulated cells near, not exactly at, the point below its centre)
        assert bottom - float(rough.height(foot[0], foot[1])) == pytest.approx(0.0, abs=1e-3)
    assert plant.contact_forces()[:, 2].sum() == pytest.approx(robot.total_mass * 9.81,
                                                              rel=5e-3)
