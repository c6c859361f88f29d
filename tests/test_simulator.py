"""The closed loop: one update per tick, RK4's order, fault timing, the disturbance's
closed form, saturation, and the result's bookkeeping."""

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin._kernels import param_layout
from uwrctl_pin.control.baseline import BaselineController
from uwrctl_pin.control.law_kernels import Row
from uwrctl_pin.plants.pinocchio import PinocchioPlant

ConstantSlots = param_layout("ConstantSlots", ("dt", "t", "own_bound", "level", "mode", "width",
                                                "ticks", "estimate"))


def _constant_torque_kernel(q, v, q_d, v_d, a_d, M, bias, params, buffers):
    p = q.shape[0]
    buffers[Row.TAU, :p] = params[ConstantSlots.level]
    buffers[Row.E, :p] = q - q_d
    params[ConstantSlots.ticks] += 1.0
    return 0


class ConstantTorque(BaselineController):
    """A test controller: tau = level on every joint (level = 0: the uncontrolled leg)."""

    name = "constant"
    PARAMS = ConstantSlots
    _kernel = staticmethod(_constant_torque_kernel)

    def __init__(self, leg, level=0.0, **kwargs):
        self.level = level
        super().__init__(leg, **kwargs)

    def _param_values(self):
        return {"dt": 0.0, "t": 0.0, "own_bound": 0.0, "level": self.level, "mode": 0.0,
                "width": 1.0, "ticks": 0.0, "estimate": 0.0}


def _hold(p):
    return u.sim.ConstantReference(np.zeros(p))


def test_exactly_one_update_per_tick_at_tick_times():
    leg = u.paper_leg()
    ctrl = u.NonsingularPPTSMC(leg)
    calls = []
    original = ctrl.update

    def counting(t, *args):
        calls.append(t)
        return original(t, *args)

    ctrl.update = counting
    reference = u.SinusoidReference([0.1, 0.1], [1.0, 2.0])
    settings = u.SimulationSettings(duration=0.2, dt=1e-3, substeps=4)
    result = u.simulate(ctrl, reference, [0.05, -0.05], settings=settings, t0=0.3)
    assert len(calls) == 200 == len(result.t)
    np.testing.assert_allclose(calls, 0.3 + 1e-3 * np.arange(200), atol=1e-12)
    assert ctrl.ticks == 200


def _pendulum_error(dt, duration=1.0):
    leg = u.legs.serial_leg(2, joint_type="revolute")
    q0, v0 = np.array([1.0, -0.5]), np.array([0.0, 0.3])

    def run(h):
        plant = PinocchioPlant(leg)
        plant.reset(0.0, q0, v0)
        for n in range(int(round(duration / h))):
            plant.step(n * h, np.zeros(2), h)
        return np.concatenate([plant.q, plant.v])

    return np.max(np.abs(run(dt) - run(dt / 64)))


def test_rk4_is_fourth_order():
    """Halving dt cuts the error of an uncontrolled double pendulum about 16x."""
    e1, e2, e3 = _pendulum_error(0.02), _pendulum_error(0.01), _pendulum_error(0.005)
    assert 12 < e1 / e2 < 20
    assert 12 < e2 / e3 < 20


def test_simulate_with_substeps_matches_a_finer_plant():
    """The controller still runs at dt; the plant error shrinks with sub-steps."""
    leg = u.legs.serial_leg(2)
    results = {}
    for substeps in (1, 2, 8):
        settings = u.SimulationSettings(duration=0.5, dt=0.02, substeps=substeps)
        results[substeps] = u.simulate(ConstantTorque(leg), _hold(2), [1.0, -0.5],
                                       settings=settings)
    err1 = np.abs(results[1].q - results[8].q).max()
    err2 = np.abs(results[2].q - results[8].q).max()
    assert err1 / err2 > 10


@pytest.mark.parametrize("onset, first_tick", [(0.010, 10), (0.0105, 11), (0.0, 0)])
def test_fault_starts_on_the_tick(onset, first_tick):
    leg = u.paper_leg()
    fault = u.ActuatorFault(onset=onset, effectiveness=0.5, bias=(3.0, -2.0))
    result = u.simulate(ConstantTorque(leg, level=4.0), _hold(2), [0.0, 0.0],
                        settings=u.SimulationSettings(duration=0.03, dt=1e-3), faults=[fault])
    healthy = np.tile([4.0, 4.0], (first_tick, 1))
    faulty = np.tile([0.5 * 4.0 + 3.0, 0.5 * 4.0 - 2.0], (30 - first_tick, 1))
    np.testing.assert_array_equal(result.tau_applied, np.vstack([healthy, faulty]))
    assert result.fault_onsets == [onset]


def test_fault_ramp_and_recovery():
    fault = u.ActuatorFault(onset=1.0, effectiveness=0.0, bias=2.0, recovery=3.0, ramp=0.5)
    model = u.sim.faults.FaultModel([fault], ["a"])
    times = np.array([0.9, 1.0, 1.25, 1.5, 2.9, 3.0, 3.25, 3.5, 4.0])
    rho, bias = model.tabulate(times)
    np.testing.assert_allclose(rho[:, 0], [1, 1, 0.5, 0, 0, 0, 0.5, 1, 1])
    np.testing.assert_allclose(bias[:, 0], [0, 0, 1, 2, 2, 2, 1, 0, 0])


def test_faults_on_named_joints_only():
    leg = u.bundled_leg("uwr_leg_3link")
    fault = u.ActuatorFault(onset=0.0, effectiveness=0.0, joints=("tibia_pitch",))
    result = u.simulate(ConstantTorque(leg, level=1.0), _hold(3), np.zeros(3),
                        settings=u.SimulationSettings(duration=0.01, dt=1e-3), faults=[fault])
    np.testing.assert_array_equal(result.tau_applied[-1], [1.0, 1.0, 0.0])


def test_fault_naming_an_unknown_joint():
    with pytest.raises(u.ParameterError, match="knee"):
        u.sim.faults.FaultModel([u.ActuatorFault(onset=0.0, joints=("knee",))], ["J1", "J2"])


def test_proportional_disturbance_solves_its_implicit_definition():
    """omega = 5% (M qdd + C qd + G) where qdd is the response to tau + omega."""
    leg = u.paper_leg()
    disturbance = u.ProportionalDisturbance(0.05)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, v, tau = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-30, 30, 2)
        omega = disturbance(0.0, q, v, tau)
        qdd = leg.forward_dynamics(q, v, tau + omega)
        lhs = leg.mass_matrix(q) @ qdd + leg.bias_torque(q, v)
        np.testing.assert_allclose(omega, 0.05 * lhs, rtol=1e-10, atol=1e-10)


def test_simulator_applies_the_disturbance():
    leg = u.paper_leg()
    settings = u.SimulationSettings(duration=0.05, dt=1e-3)
    plain = u.simulate(ConstantTorque(leg, level=2.0), _hold(2), [0.0, 0.0], settings=settings)
    disturbed = u.simulate(ConstantTorque(leg, level=2.0 / 0.95), _hold(2), [0.0, 0.0],
                           settings=settings, disturbance=u.ProportionalDisturbance(0.05))
    # The plant sees tau / 0.95 either way only in the second run: compare with a plant
    # driven by 2 / 0.95 without disturbance.
    reference_run = u.simulate(ConstantTorque(leg, level=2.0 / 0.95 / 0.95), _hold(2),
                               [0.0, 0.0], settings=settings)
    np.testing.assert_allclose(disturbed.q, reference_run.q, atol=1e-12)
    assert np.abs(disturbed.q - plain.q).max() > 1e-6


def test_user_disturbance_is_called_and_checked():
    leg = u.paper_leg()
    seen = []

    def omega(t, q, v, tau):
        seen.append(t)
        return np.array([1.0, 0.0])

    settings = u.SimulationSettings(duration=0.01, dt=1e-3)
    u.simulate(ConstantTorque(leg), _hold(2), [0.0, 0.0], settings=settings,
               disturbance=u.sim.CallableDisturbance(omega))
    assert len(seen) == 10
    with pytest.raises(u.exceptions.ShapeError):
        u.simulate(ConstantTorque(leg), _hold(2), [0.0, 0.0], settings=settings,
                   disturbance=u.sim.CallableDisturbance(lambda t, q, v, tau: np.zeros(3)))
    with pytest.raises(u.exceptions.NonFiniteError):
        u.simulate(ConstantTorque(leg), _hold(2), [0.0, 0.0], settings=settings,
                   disturbance=u.sim.CallableDisturbance(lambda t, q, v, tau: np.full(2, np.nan)))


def test_saturation_clips_and_counts():
    leg = u.bundled_leg("uwr_leg_3link")  # effort limits 40, 40, 30 N m
    settings = u.SimulationSettings(duration=0.02, dt=1e-3, saturate=True)
    result = u.simulate(ConstantTorque(leg, level=100.0), _hold(3), np.zeros(3),
                        settings=settings)
    np.testing.assert_array_equal(result.tau_applied[0], [40.0, 40.0, 30.0])
    np.testing.assert_array_equal(result.tau[0], [100.0, 100.0, 100.0])
    assert result.metrics["saturated_ticks"] == 20
    assert result.events_of("saturation")
    unsaturated = u.simulate(ConstantTorque(leg, level=100.0), _hold(3), np.zeros(3),
                             settings=u.SimulationSettings(duration=0.02, dt=1e-3))
    assert unsaturated.metrics["saturated_ticks"] == 0


def test_result_rows_are_state_and_torque_of_each_tick():
    leg = u.paper_leg()
    ctrl = u.IntegralPPTSMC(leg)
    reference = u.SinusoidReference([0.2, 0.1], [1.0, 1.5], [0.0, 0.3], [0.1, 0.0])
    result = u.simulate(ctrl, reference, [0.3, -0.1], [0.1, 0.0],
                        settings=u.SimulationSettings(duration=0.1, dt=1e-3))
    np.testing.assert_array_equal(result.q[0], [0.3, -0.1])
    np.testing.assert_array_equal(result.v[0], [0.1, 0.0])
    q_d, v_d, _ = reference.evaluate(result.t[37])
    np.testing.assert_allclose(result.q_d[37], q_d, rtol=1e-14)
    np.testing.assert_allclose(result.e, result.q - result.q_d, atol=1e-15)
    a, _ = ctrl.performance.evaluate(result.t[50], 2)
    np.testing.assert_allclose(result.bound[50], a)
    # Row k's torque is the controller's output for row k's state.
    check = u.IntegralPPTSMC(leg)
    check.reset(0.0, result.q[0], result.v[0], result.q_d[0], result.v_d[0])
    _, _, a_d = reference.evaluate(0.0)
    np.testing.assert_allclose(
        check.update(0.0, result.q[0], result.v[0], result.q_d[0], result.v_d[0], a_d, 1e-3),
        result.tau[0])
    assert result.metrics["completed"] and result.metrics["steps"] == 100


def test_model_mismatch_plant_is_integrated_with_its_own_model():
    controller_leg = u.paper_leg()
    heavier = u.load_leg(u.legs.bundled_urdf("uwr_leg_2link").read_text().replace(
        '<mass value="1.12"/>', '<mass value="1.5"/>'), gravity=9.8)
    settings = u.SimulationSettings(duration=0.05, dt=1e-3)
    same = u.simulate(ConstantTorque(controller_leg, level=1.0), _hold(2), [0.0, 0.0],
                      settings=settings)
    mismatch = u.simulate(ConstantTorque(controller_leg, level=1.0), _hold(2), [0.0, 0.0],
                          settings=settings, plant=heavier)
    assert np.abs(same.q - mismatch.q).max() > 1e-5


def test_settings_validation():
    for kwargs, name in [({"duration": 0}, "duration"), ({"dt": -1e-3}, "dt"),
                         ({"substeps": 0}, "substeps"), ({"dt": 2.0, "duration": 1.0}, "dt")]:
        with pytest.raises(u.ParameterError, match=name):
            u.SimulationSettings(**kwargs)


def test_a_pickled_plant_steps_like_the_original():
    """The plant's q, v are views of its packed state; a copy must keep them so."""
    import pickle

    plant = PinocchioPlant(u.paper_leg())
    plant.reset(0.0, [0.1, 0.2], [0.0, 0.3])
    copy = pickle.loads(pickle.dumps(plant))
    for _ in range(5):
        for each in (plant, copy):
            each.step(0.0, np.array([1.0, -2.0]), 1e-3)
    np.testing.assert_array_equal(copy.q, plant.q)
    np.testing.assert_array_equal(copy.v, plant.v)
    assert not np.array_equal(plant.q, [0.1, 0.2])


@pytest.mark.parametrize("case", ["plain", "damped", "passive", "continuous"])
def test_plant_step_is_classical_rk4_on_its_acceleration(case):
    """One step equals RK4 written out on Plant.acceleration (every path of the plant)."""
    from uwrctl_pin.effects.damping import JointDamping

    leg = (u.legs.serial_leg(3, joint_type="continuous") if case == "continuous"
           else u.legs.serial_leg(3))
    options = {"damped": {"effects": [JointDamping([0.5, 0.2, 0.1])]},
               "passive": {"actuated": ["joint2", "joint3"] if "joint2" in leg.joint_names
                           else list(leg.joint_names[1:])}}.get(case, {})
    plant = PinocchioPlant(leg, **options)
    rng = np.random.default_rng(3)
    q0, v0 = rng.uniform(-1, 1, plant.p), rng.uniform(-1, 1, plant.p)
    tau = rng.uniform(-2, 2, plant.p)
    plant.reset(0.0, q0, v0)
    q, v = plant.full_state
    u_full = np.zeros(leg.p)
    u_full[plant.actuated_index] = tau
    h = 1e-2

    def f(q, v):
        return v, plant.acceleration(0.0, q, v, u_full)

    k1 = f(q, v)
    k2 = f(q + h / 2 * k1[0], v + h / 2 * k1[1])
    k3 = f(q + h / 2 * k2[0], v + h / 2 * k2[1])
    k4 = f(q + h * k3[0], v + h * k3[1])
    want_q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    want_v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    assert plant.step(0.0, tau, h)
    got_q, got_v = plant.full_state
    np.testing.assert_allclose(got_q, want_q, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(got_v, want_v, rtol=1e-13, atol=1e-13)
