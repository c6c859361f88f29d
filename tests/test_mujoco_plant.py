"""MuJoCo as a second plant: the same URDF, the same dynamics, to roundoff (docs/plants.md)."""

import sys

import numpy as np
import pinocchio as pin
import pytest

import uwrctl_pin as u
from uwrctl_pin.effects.damping import JointDamping
from uwrctl_pin.exceptions import OptionalDependencyError, ParameterError, URDFError
from uwrctl_pin.plants.effect import PlantEffect
from uwrctl_pin.plants.mujoco import FootContact, MujocoPlant, require_mujoco
from uwrctl_pin.plants.pinocchio import PinocchioPlant


def _torques(leg, hold, duration, seed=1):
    """A tame, fixed torque sequence: PD + gravity around a sinusoid, recorded once."""
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-0.5, 0.5, leg.p)
    plant = PinocchioPlant(leg)
    plant.reset(0.0, q0, np.zeros(leg.p))
    diag = np.diag(leg.mass_matrix(q0))
    out = np.empty((int(round(duration / hold)), leg.p))
    for k in range(out.shape[0]):
        t = k * hold
        target = q0 + 0.3 * np.sin(2.0 * t + np.arange(leg.p))
        out[k] = leg.gravity_torque(plant.q) + 100 * diag * (target - plant.q) - 20 * diag * plant.v
        plant.step(t, out[k], hold)
    return q0, out


def _replay(plant, q0, torques, hold, dt):
    per = int(round(hold / dt))
    plant.reset(0.0, q0, np.zeros(len(q0)))
    q = np.empty((len(torques), len(q0)))
    for k, tau in enumerate(torques):
        for i in range(per):
            assert plant.step(k * hold + i * dt, tau, dt)
        q[k] = plant.q
    return q


def _pinocchio(leg):
    # The default Pinocchio plant applies the URDF's damping, as MuJoCo does (#22).
    return PinocchioPlant(leg)


LEGS = {
    "paper": lambda: u.paper_leg(),
    "crab": lambda: u.bundled_leg("uwr_leg_3link"),
    "ur5": lambda: u.example_robot_leg("ur5", geometry=False),
    "panda": lambda: u.example_robot_leg("panda", geometry=False),
    # continuous joints ((cos, sin) in Pinocchio, a hinge angle in MuJoCo) and URDF damping
    "double_pendulum_continuous": lambda: u.example_robot_leg("double_pendulum_continuous",
                                                              geometry=False),
}


@pytest.mark.parametrize("name", list(LEGS))
def test_open_loop_replay_agrees_to_1e6_rad_over_2_s(name):
    leg = LEGS[name]()
    q0, torques = _torques(leg, 1e-3, 2.0)
    q_pin = _replay(_pinocchio(leg), q0, torques, 1e-3, 1e-3)
    q_mj = _replay(MujocoPlant(leg, integrator="rk4"), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_mj - q_pin)) < 1e-6
    # The motion is not trivial: the joints move by tenths of a radian.
    assert np.ptp(q_pin, axis=0).max() > 0.1


def test_rk4_converges_at_fourth_order_on_both_engines_and_euler_at_first():
    # Truth: Pinocchio RK4 at dt/16; torques held 8 ms so every dt sees the same input.
    leg = u.paper_leg()
    hold, duration = 8e-3, 1.0
    q0, torques = _torques(leg, hold, duration)
    errors = {}
    for dt in (8e-3, 4e-3):
        truth = _replay(_pinocchio(leg), q0, torques, hold, dt / 16)
        for label, plant in (("pin", _pinocchio(leg)), ("mj", MujocoPlant(leg)),
                             ("euler", MujocoPlant(leg, integrator="euler"))):
            errors[label, dt] = np.max(np.abs(_replay(plant, q0, torques, hold, dt) - truth))
    for label in ("pin", "mj"):
        assert 12.0 < errors[label, 8e-3] / errors[label, 4e-3] < 20.0  # 2^4 = 16
    assert 1.6 < errors["euler", 8e-3] / errors["euler", 4e-3] < 2.4  # 2^1
    # Both RK4s make the same truncation error: they integrate the same ODE the same way.
    assert abs(errors["mj", 4e-3] - errors["pin", 4e-3]) < 1e-3 * errors["pin", 4e-3]


def test_locked_joints_are_welded_at_the_legs_locked_values():
    locked = {"wrist_1_joint": 0.7, "wrist_2_joint": -1.1, "wrist_3_joint": 0.4}
    leg = u.example_robot_leg("ur5", joints=["shoulder_pan_joint", "shoulder_lift_joint",
                                             "elbow_joint"], locked=locked, geometry=False)
    q0, torques = _torques(leg, 1e-3, 0.5)
    q_pin = _replay(_pinocchio(leg), q0, torques, 1e-3, 1e-3)
    q_mj = _replay(MujocoPlant(leg), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_mj - q_pin)) < 1e-9
    # Welding at zero instead would be a different robot.
    zero = u.example_robot_leg("ur5", joints=list(leg.joint_names), geometry=False)
    q_zero = _replay(MujocoPlant(zero), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_zero - q_pin)) > 1e-3


def test_armature_and_damping_reach_both_engines_identically():
    leg = u.example_robot_leg("ur5", joints=["shoulder_pan_joint", "shoulder_lift_joint",
                                             "elbow_joint"], geometry=False)
    model = leg.model.copy()
    model.armature = np.array([0.05, 0.1, 0.2])
    model.damping = np.array([0.5, 0.8, 0.3])
    heavy = leg.with_model(model)
    # Pinocchio's ABA honours the armature: qdd = (M + diag(A))^-1 (tau - C v - g).
    q, v, tau = np.array([0.2, -0.4, 0.9]), np.array([0.3, -0.2, 0.5]), np.array([1.0, -2, 3])
    M0, b = leg.mass_matrix(q), leg.bias_torque(q, v)
    expected = np.linalg.solve(M0 + np.diag(model.armature), tau - b)
    assert np.allclose(heavy.forward_dynamics(q, v, tau), expected, atol=1e-12)
    q0, torques = _torques(leg, 1e-3, 1.0)
    q_pin = _replay(_pinocchio(heavy), q0, torques, 1e-3, 1e-3)
    q_mj = _replay(MujocoPlant(heavy), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_mj - q_pin)) < 1e-9
    # Dropping the damping on the Pinocchio side is visible: the copy matters.
    q_bare = _replay(PinocchioPlant(heavy, joint_dynamics=False), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_bare - q_pin)) > 1e-4


def test_effects_act_at_every_rk4_stage_like_on_pinocchio():
    # JointDamping as an effect through MuJoCo's passive callback equals MuJoCo's own damper.
    leg = u.bundled_leg("uwr_leg_3link")
    d = np.array([0.4, 0.6, 0.2])
    q0, torques = _torques(leg, 1e-3, 1.0)
    q_pin = _replay(PinocchioPlant(leg, effects=[JointDamping(d)]), q0, torques, 1e-3, 1e-3)
    q_cb = _replay(MujocoPlant(leg, effects=[JointDamping(d)]), q0, torques, 1e-3, 1e-3)
    model = leg.model.copy()
    model.damping = d
    q_native = _replay(MujocoPlant(leg.with_model(model)), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_cb - q_pin)) < 1e-9
    assert np.max(np.abs(q_native - q_pin)) < 1e-9


class _AddedMass(PlantEffect):
    name = "water"

    def generalized_force(self, t, q, v, model, data):
        return np.zeros(model.nv)

    def added_inertia(self, q, model, data):
        return 0.1 * np.eye(model.nv)


def test_an_effect_with_added_inertia_is_refused_by_name():
    plant = MujocoPlant(u.paper_leg(), effects=[_AddedMass()])
    with pytest.raises(ParameterError, match="effect 'water' adds inertia"):
        plant.reset(0.0, np.zeros(2), np.zeros(2))


def test_a_raising_effect_surfaces_after_the_step():
    class Broken(PlantEffect):
        name = "broken"

        def generalized_force(self, t, q, v, model, data):
            raise ParameterError("broken effect")

    plant = MujocoPlant(u.paper_leg(), effects=[Broken()])
    plant.reset(0.0, np.zeros(2), np.zeros(2))
    with pytest.raises(ParameterError, match="broken effect"):
        plant.step(0.0, np.zeros(2), 1e-3)
    mujoco = require_mujoco()
    assert mujoco.get_mjcb_passive() is None  # the global callback is restored


def test_foot_on_the_seabed_is_in_static_equilibrium_with_a_pushing_force():
    leg = u.bundled_leg("uwr_leg_3link")
    foot = FootContact("tibia", offset=(0.3, 0.0, 0.0), radius=0.02, friction=0.5)
    plant = MujocoPlant(leg, integrator="implicitfast", seabed=-0.15, foot=foot)
    target = np.array([0.1, 0.05, -0.75])  # puts the foot below the seabed: it must push
    plant.reset(0.0, np.array([0.1, 0.05, -0.3]), np.zeros(3))
    kp, kd = np.array([40.0, 40.0, 20.0]), np.array([4.0, 4.0, 2.0])
    forces = []
    for k in range(3000):
        q, v = plant.q.copy(), plant.v.copy()
        tau = leg.gravity_torque(q) + kp * (target - q) - kd * v
        plant.step(k * 1e-3, tau, 1e-3)
        forces.append(plant.signals()["mujoco_contact_force"])
    forces = np.array(forces)
    force = forces[-1]
    assert np.all(forces[:, 2] >= 0.0)  # the seabed never pulls
    tangential = np.hypot(forces[:, 0], forces[:, 1])
    assert np.all(tangential <= 0.5 * forces[:, 2] * (1 + 1e-6) + 1e-9)  # inside the cone
    assert force[2] > 1.0
    assert np.max(np.abs(plant.v)) < 1e-3
    # Statics: g(q) = tau + J_foot^T f, with J the foot centre's world-aligned Jacobian.
    q = plant.q.copy()
    tau = leg.gravity_torque(q) + kp * (target - q)
    model, data = leg.model, leg.data
    frame = model.getFrameId("tibia")
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    r = data.oMf[frame].rotation @ np.array([0.3, 0.0, 0.0])
    J_point = J[:3] - pin.skew(r) @ J[3:]
    residual = leg.gravity_torque(q) - tau - J_point.T @ force
    assert np.max(np.abs(residual)) < 1e-2 * np.max(np.abs(J_point.T @ force))
    # The sphere rests on the plane: centre height = seabed + radius - penetration.
    centre = data.oMf[frame].act(np.array([0.3, 0.0, 0.0]))
    penetration = float(plant.signals()["mujoco_penetration"])
    assert 0.0 < penetration < 0.01
    assert centre[2] == pytest.approx(-0.15 + 0.02 - penetration, abs=1e-4)


def test_describe_names_the_engine_and_integrator():
    info = MujocoPlant(u.paper_leg(), integrator="euler").describe()
    assert info["plant"] == "mujoco-euler" and info["engine"] == "mujoco"
    assert info["mujoco_version"] == require_mujoco().__version__


def test_bad_options_are_named_errors():
    leg = u.paper_leg()
    with pytest.raises(ParameterError, match="unknown MuJoCo integrator 'rk45'.*rk4"):
        MujocoPlant(leg, integrator="rk45")
    with pytest.raises(ParameterError, match="substeps"):
        MujocoPlant(leg, substeps=0)
    with pytest.raises(ParameterError, match="seabed needs a foot"):
        MujocoPlant(leg, seabed=-1.0)
    with pytest.raises(ParameterError, match="no frame 'toe'.*link2"):
        MujocoPlant(leg, seabed=-1.0, foot=FootContact("toe"))
    with pytest.raises(ParameterError, match="radius"):
        FootContact("link2", radius=-1.0)
    text = u.legs.bundled_urdf("uwr_leg_2link").read_text()
    with pytest.raises(URDFError, match="no URDF file"):
        MujocoPlant(u.load_leg(text), model_source="urdf")
    with pytest.raises(ParameterError, match="unknown model_source 'sdf'"):
        MujocoPlant(leg, model_source="sdf")
    with pytest.raises(u.exceptions.JointSelectionError, match="no joint"):
        MujocoPlant(leg, actuated=["J3"])


def test_the_import_guard_names_the_package(monkeypatch):

    monkeypatch.setitem(sys.modules, "mujoco", None)  # what an uninstalled module imports as
    with pytest.raises(OptionalDependencyError, match=r"uwrctl_pin\[mujoco\]"):
        require_mujoco()


def _rig_leg(leg, load=3.0):
    """A plant leg with a passive vertical slider above the leg, built in Pinocchio."""
    from uwrctl_pin.legs.leg import Leg, LinkMass

    rig = pin.Model()
    joint = rig.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "rig_slider")
    rig.appendBodyToJoint(joint, pin.Inertia(load, np.zeros(3), np.zeros((3, 3))),
                          pin.SE3.Identity())
    frame = rig.addBodyFrame("rig_body", joint, pin.SE3.Identity(), 0)
    model = pin.appendModel(rig, leg.model, frame, pin.SE3.Identity())
    model.gravity = leg.model.gravity
    return Leg(model=model, visual_model=None, joint_types=("prismatic", *leg.joint_types),
               lower=np.r_[-1.0, leg.lower], upper=np.r_[1.0, leg.upper],
               velocity_limit=np.r_[np.inf, leg.velocity_limit],
               effort_limit=np.r_[0.0, leg.effort_limit],
               link_masses=(LinkMass("rig_body", load), *leg.link_masses), name="rig",
               source=leg.source)


def test_a_leg_without_its_urdf_joints_is_built_from_the_pinocchio_model():
    # A rig's passive slider exists only in Pinocchio: MuJoCo gets the model joint by joint.
    leg = u.bundled_leg("uwr_leg_3link")
    rig = _rig_leg(leg)
    pin_plant = PinocchioPlant(rig, actuated=leg.joint_names, q_passive=[0.05])
    mj_plant = MujocoPlant(rig, actuated=leg.joint_names, q_passive=[0.05])
    assert mj_plant.describe()["model_source"] == "pinocchio"
    q0, torques = _torques(leg, 1e-3, 1.0)
    for plant in (pin_plant, mj_plant):
        plant.reset(0.0, q0, np.zeros(3))
        for k, tau in enumerate(torques):
            plant.step(k * 1e-3, tau, 1e-3)
    assert np.max(np.abs(mj_plant.full_state[0] - pin_plant.full_state[0])) < 1e-9
    assert abs(mj_plant.full_state[0][0] - 0.05) > 0.1  # the slider fell: it is passive
    # A leg given as URDF text has no file: the model path again, same dynamics as the file.
    text_leg = u.load_leg(u.legs.bundled_urdf("uwr_leg_3link").read_text())
    q_text = _replay(MujocoPlant(text_leg), q0, torques, 1e-3, 1e-3)
    q_file = _replay(MujocoPlant(leg, model_source="urdf"), q0, torques, 1e-3, 1e-3)
    assert np.max(np.abs(q_text - q_file)) < 1e-9


def test_a_treadmill_seabed_drags_the_held_foot_at_the_friction_limit():
    leg = u.bundled_leg("uwr_leg_3link")
    foot = FootContact("tibia", offset=(0.3, 0.0, 0.0), radius=0.02, friction=0.5)
    plant = MujocoPlant(leg, integrator="implicitfast", seabed=-0.15, foot=foot,
                        seabed_velocity=(0.0, 0.1, 0.0))
    target = np.array([0.1, 0.05, -0.75])
    plant.reset(0.0, np.array([0.1, 0.05, -0.3]), np.zeros(3))
    kp, kd = np.array([400.0, 40.0, 20.0]), np.array([4.0, 4.0, 2.0])
    for k in range(2000):
        q, v = plant.q.copy(), plant.v.copy()
        plant.step(k * 1e-3, leg.gravity_torque(q) + kp * (target - q) - kd * v, 1e-3)
    force = plant.signals()["mujoco_contact_force"]
    assert force[2] > 1.0
    assert force[1] > 0.0  # dragged along the belt's motion
    # Slipping under a belt the leg holds: Coulomb's limit |f_t| = mu f_n (pyramidal cone).
    assert np.hypot(force[0], force[1]) == pytest.approx(0.5 * force[2], rel=0.05)


@pytest.mark.parametrize("source", ["urdf", "pinocchio"])
def test_joint_limits_when_asked_stop_at_the_urdf_range(source):
    leg = u.bundled_leg("uwr_leg_3link")
    plant = MujocoPlant(leg, model_source=source, joint_limits=True, integrator="euler")
    plant.reset(0.0, np.zeros(3), np.zeros(3))
    for k in range(1500):
        plant.step(k * 1e-3, np.array([0.0, 0.0, -20.0]), 1e-3)
    # MuJoCo's limits are soft: the tibia rests a little past -2.4 rad, not far beyond.
    assert -2.6 < plant.q[2] < -2.3
    free = MujocoPlant(leg, model_source=source, integrator="euler")
    free.reset(0.0, np.zeros(3), np.zeros(3))
    for k in range(1500):
        free.step(k * 1e-3, np.array([0.0, 0.0, -20.0]), 1e-3)
    assert free.q[2] < -3.0  # without limits it swings through


def test_a_pickled_plant_continues_bit_for_bit():
    import pickle

    leg = u.bundled_leg("uwr_leg_3link")
    q0, torques = _torques(leg, 1e-3, 0.4)
    plant = MujocoPlant(leg, effects=[JointDamping(np.full(3, 0.2))])
    plant.reset(0.0, q0, np.zeros(3))
    for k, tau in enumerate(torques[:200]):
        plant.step(k * 1e-3, tau, 1e-3)
    copy = pickle.loads(pickle.dumps(plant))
    for k, tau in enumerate(torques[200:], start=200):
        plant.step(k * 1e-3, tau, 1e-3)
        copy.step(k * 1e-3, tau, 1e-3)
    assert np.array_equal(plant.q, copy.q) and np.array_equal(plant.v, copy.v)


def test_a_diverging_mujoco_plant_reports_and_writes_no_file(tmp_path, monkeypatch, caplog):
    """MuJoCo's warnings reach the run's events and logging, never MUJOCO_LOG.TXT in the cwd."""
    require_mujoco()
    monkeypatch.chdir(tmp_path)
    leg = u.paper_leg()
    plant = MujocoPlant(leg)
    plant.reset(0.0, np.zeros(2), np.zeros(2))
    with caplog.at_level("WARNING", logger="uwrctl_pin.mujoco"):
        finite = plant.step(0.0, np.array([1e300, -1e300]), 1e-3)
    assert finite is False
    assert plant.warning_log and "MuJoCo" in plant.divergence_detail()
    assert any("MuJoCo" in r.getMessage() for r in caplog.records)
    assert list(tmp_path.iterdir()) == []
    import mujoco
    assert mujoco.get_mju_user_warning() is None  # the caller's handler is back


def test_a_diverging_run_on_mujoco_ends_with_the_engine_s_words(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    leg = u.paper_leg()
    ctrl = u.NonsingularPPTSMC(leg)
    ref = u.sim.ConstantReference([0.0, 0.0])
    result = u.simulate(ctrl, ref, np.zeros(2), settings=u.SimulationSettings(duration=0.01),
                        plant=MujocoPlant(leg),
                        disturbance=u.sim.CallableDisturbance(
                            lambda t, q, v, tau: 1e300 * np.ones(2)))
    lost = [e for e in result.events if e.kind == "tracking_lost"]
    assert lost and "MuJoCo" in lost[0].detail
    assert list(tmp_path.iterdir()) == []


def test_mujoco_s_parser_warnings_are_routed_too(tmp_path, monkeypatch, caplog):
    """A URDF MuJoCo warns about while compiling (a joint with equal limits): the warning
    is in the plant's log and on the logger, and no MUJOCO_LOG.TXT appears in the cwd."""
    require_mujoco()
    from uwrctl_pin.legs.urdf import serial_chain_urdf

    text = serial_chain_urdf(2).replace('lower="-3.141592653589793" upper="3.141592653589793"',
                                        'lower="0.0" upper="0.0"', 1)
    path = tmp_path / "equal_limits.urdf"
    path.write_text(text)
    monkeypatch.chdir(tmp_path)
    leg = u.load_leg(path)
    with caplog.at_level("WARNING", logger="uwrctl_pin.mujoco"):
        plant = MujocoPlant(leg, model_source="urdf")
    assert any("equal lower and upper limits" in w for w in plant.warning_log)
    assert any("equal lower and upper limits" in r.getMessage() for r in caplog.records)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["equal_limits.urdf"]
