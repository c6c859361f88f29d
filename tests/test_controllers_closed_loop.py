"""The controllers in closed loop with the Pinocchio plant.

The loop is written out here, independent of the library's simulator: ``controller.update``
once per tick at dt = 1e-3, the torque held over the tick (zero-order hold), and one
classical RK4 step of ``leg.forward_dynamics`` with the applied torque. The actuators
deliver ``tau_actual = rho tau + tau_b`` (2); the Sect. 4 disturbance
``omega = 5% (M qdd + C qd + g)`` solves to ``omega = 0.05/0.95 tau_actual`` (docs/paper-errata.md),
so the plant receives ``tau_actual + omega = tau_actual / 0.95``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import uwrctl_pin
from uwrctl_pin.control import AFTSMC, ASMC, IntegralPPTSMC, NonsingularPPTSMC
from uwrctl_pin.control.performance import ExponentialPerformance

DT = 1e-3
DISTURBANCE = 0.05
PI = np.pi


@dataclasses.dataclass
class Run:
    """Samples at t_k = k dt, k = 0..n (torques for k = 0..n-1)."""

    t: np.ndarray
    e: np.ndarray
    bound: np.ndarray
    tau: np.ndarray
    margin_seen: np.ndarray  # the controller's own |e|/a at each tick

    @property
    def margin(self) -> np.ndarray:
        return np.abs(self.e) / self.bound


def plant_torque(tau, t, fault_time, rho, tau_b, disturbance):
    """(2) with the fault switched on at fault_time, plus omega = d/(1-d) tau_actual."""
    if fault_time is not None and t >= fault_time:
        tau = rho * tau + tau_b
    omega = disturbance / (1.0 - disturbance) * tau
    return tau + omega


def closed_loop(leg, ctrl, reference, q0, v0, duration, dt=DT, fault_time=None, rho=1.0,
                tau_b=0.0, disturbance=DISTURBANCE) -> Run:
    """Fixed-step loop: update, hold, RK4 on forward_dynamics."""
    n = int(round(duration / dt))
    p = leg.p
    q, v = np.array(q0, dtype=float), np.array(v0, dtype=float)
    t_all = np.arange(n + 1) * dt
    e = np.empty((n + 1, p))
    a = np.empty((n + 1, p))
    taus = np.empty((n, p))
    seen = np.empty(n)
    q_d, v_d, _ = reference(0.0)
    ctrl.reset(0.0, q, v, q_d, v_d)
    e[0], a[0] = q - q_d, ctrl.performance(0.0, p)
    f = leg.forward_dynamics
    for k in range(n):
        t = t_all[k]
        q_d, v_d, a_d = reference(t)
        tau = ctrl.update(t, q, v, q_d, v_d, a_d, dt)
        taus[k] = tau
        seen[k] = ctrl.diagnostics["error_ratio"].max()
        applied = plant_torque(tau, t, fault_time, rho, tau_b, disturbance)
        k1q, k1v = v, f(q, v, applied)
        k2q, k2v = v + 0.5 * dt * k1v, f(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v, applied)
        k3q, k3v = v + 0.5 * dt * k2v, f(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v, applied)
        k4q, k4v = v + dt * k3v, f(q + dt * k3q, v + dt * k3v, applied)
        q = q + dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        e[k + 1] = q - reference(t_all[k + 1])[0]
        a[k + 1] = ctrl.performance(t_all[k + 1], p)
    return Run(t_all, e, a, taus, seen)


# ------------------------------------------------------------------------ Sect. 4.1 / 4.2


def paper_reference(t):
    """q_d1 = pi/20 sin(pi t) + pi/10, q_d2 = pi/15 sin(pi t), with analytic v_d, a_d."""
    s, c = np.sin(PI * t), np.cos(PI * t)
    q_d = np.array([PI / 20 * s + PI / 10, PI / 15 * s])
    v_d = np.array([PI**2 / 20 * c, PI**2 / 15 * c])
    a_d = np.array([-(PI**3) / 20 * s, -(PI**3) / 15 * s])
    return q_d, v_d, a_d


def test_reference_rates_are_derivatives():
    """v_d and a_d of the test reference are the time derivatives of q_d and v_d."""
    h = 1e-6
    for t in np.linspace(0.0, 3.0, 13):
        q_p, v_p, _ = paper_reference(t + h)
        q_m, v_m, _ = paper_reference(t - h)
        _, v_d, a_d = paper_reference(t)
        np.testing.assert_allclose((q_p - q_m) / (2 * h), v_d, rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose((v_p - v_m) / (2 * h), a_d, rtol=1e-8, atol=1e-8)


def test_disturbance_model_solves_the_printed_one(paper_leg, rng):
    """With tau + omega applied, omega = 5% (M qdd + C qd + g) holds for the resulting qdd."""
    for _ in range(20):
        q, v = rng.uniform(-PI, PI, 2), rng.uniform(-3, 3, 2)
        tau = rng.uniform(-30, 30, 2)
        rho, tau_b = np.array([0.6, 0.6]), np.array([15.0, 5.0])
        applied = plant_torque(tau, 12.0, 10.0, rho, tau_b, DISTURBANCE)
        qdd = paper_leg.forward_dynamics(q, v, applied)
        lhs = paper_leg.inverse_dynamics(q, v, qdd)  # M qdd + C qd + g
        tau_actual = rho * tau + tau_b
        omega = DISTURBANCE * lhs
        np.testing.assert_allclose(lhs, tau_actual + omega, rtol=1e-10)


@pytest.fixture(scope="module")
def paper_runs():
    """20 s of Sect. 4.1's case (faults at t >= 10 s) for both PPTSMC controllers."""
    runs = {}
    for cls in (NonsingularPPTSMC, IntegralPPTSMC):
        leg = uwrctl_pin.paper_leg()
        runs[cls.__name__] = closed_loop(
            leg, cls(leg), paper_reference,
            q0=[4 * PI / 5, -2 * PI / 3], v0=[0.0, 0.0], duration=20.0,
            fault_time=10.0, rho=np.array([0.6, 0.6]), tau_b=np.array([15.0, 5.0]),
        )
    return runs


@pytest.mark.slow
@pytest.mark.parametrize("name", ["NonsingularPPTSMC", "IntegralPPTSMC"])
def test_paper_case_keeps_the_bound_every_step(paper_runs, name):
    """|e_i(t)| < a_i(t) at every one of the 20001 samples, faults and disturbance on."""
    run = paper_runs[name]
    assert run.t[-1] == pytest.approx(20.0)
    assert run.e.shape == (20001, 2)
    assert np.all(np.isfinite(run.e)) and np.all(np.isfinite(run.tau))
    assert run.margin.max() < 1.0, f"max |e|/a = {run.margin.max():.4f}"
    assert run.margin_seen.max() < 1.0
    # the start is far inside the bound's scale: e(0) = [0.7 pi, -2 pi/3], a(0) = 3.01
    np.testing.assert_allclose(run.e[0], [0.7 * PI, -2 * PI / 3], rtol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["NonsingularPPTSMC", "IntegralPPTSMC"])
def test_paper_case_converges_and_stays_within_0_01(paper_runs, name):
    """||e||_1 < 0.01 for every t >= 3 s, through the faults at 10 s."""
    run = paper_runs[name]
    E = np.abs(run.e).sum(axis=1)
    late = run.t >= 3.0
    assert E[late].max() < 0.01, f"max ||e||_1 after 3 s = {E[late].max():.4g}"
    assert E[0] > 4.0


@pytest.mark.slow
def test_paper_case_controllers_compensate_the_faults(paper_runs):
    """Over whole periods of the reference (2 s), the torque the faulty actuators deliver
    after 10 s, 0.6 tau + tau_b, equals on average what the healthy ones delivered before;
    the command itself has changed by the fault."""
    for name, run in paper_runs.items():
        t = run.t[:-1]
        before = run.tau[(t >= 8.0) & (t < 10.0)].mean(axis=0)
        command = run.tau[(t >= 12.0) & (t < 14.0)].mean(axis=0)
        delivered = 0.6 * command + np.array([15.0, 5.0])
        np.testing.assert_allclose(delivered, before, rtol=0.01, atol=0.05, err_msg=name)
        assert np.all(np.abs(command - before) > 4.0), name


# ------------------------------------------------------------------------ any p

ALL = [NonsingularPPTSMC, IntegralPPTSMC, ASMC, AFTSMC]
TIGHT = dict(b1=0.5, b2=1.5, b3=0.02)  # a(0) = 0.52, a(4) = 0.021


def _alternating(p, magnitude):
    return magnitude * np.where(np.arange(p) % 2 == 0, 1.0, -1.0)


LEGS = {
    "serial_1": (lambda: uwrctl_pin.legs.serial_leg(1), None, 4.0),
    "serial_3": (lambda: uwrctl_pin.legs.serial_leg(3), None, 4.0),
    "serial_6": (lambda: uwrctl_pin.legs.serial_leg(6), None, 3.0),
    "serial_12": (lambda: uwrctl_pin.legs.serial_leg(12), None, 3.0),
    "solo12": (lambda: uwrctl_pin.example_robot_leg("solo12", geometry=False),
               np.array([0.0, 0.7, -1.4]), 4.0),
    "ur5": (lambda: uwrctl_pin.example_robot_leg("ur5", geometry=False),
            np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0]), 3.0),
}
EXPECTED_P = {"serial_1": 1, "serial_3": 3, "serial_6": 6, "serial_12": 12, "solo12": 3,
              "ur5": 6}


@pytest.fixture(scope="module")
def any_p_runs():
    """Every leg with every controller: sinusoid around a posture, 0.35 rad initial offset."""
    runs = {}
    for leg_name, (make, posture, duration) in LEGS.items():
        leg = make()
        assert leg.p == EXPECTED_P[leg_name]
        p = leg.p
        centre = _alternating(p, 0.3) if posture is None else posture
        phase = 0.7 * np.arange(p)
        amp, w = 0.1, PI

        def reference(t, centre=centre, phase=phase, amp=amp, w=w):
            s, c = np.sin(w * t + phase), np.cos(w * t + phase)
            return centre + amp * s, amp * w * c, -amp * w * w * s

        q_d0, v_d0, _ = reference(0.0)
        for cls in ALL:
            ctrl = cls(leg, performance=ExponentialPerformance(**TIGHT))
            runs[leg_name, cls.__name__] = closed_loop(
                leg, ctrl, reference, q_d0 + _alternating(p, 0.35), v_d0, duration)
    return runs


CASES = [(leg, cls.__name__) for leg in LEGS for cls in ALL]


@pytest.mark.parametrize("leg_name, controller", CASES)
def test_any_leg_finite_torques(any_p_runs, leg_name, controller):
    """All four controllers give finite torques on every leg, and the error shrinks."""
    run = any_p_runs[leg_name, controller]
    assert np.all(np.isfinite(run.tau)) and np.all(np.isfinite(run.e))
    assert run.tau.shape[1] == EXPECTED_P[leg_name]
    E = np.abs(run.e).sum(axis=1)
    assert E[-1] < 0.5 * E[0]


@pytest.mark.parametrize("leg_name", list(LEGS))
@pytest.mark.parametrize("controller", ["NonsingularPPTSMC", "IntegralPPTSMC"])
def test_any_leg_ppt_keeps_the_bound(any_p_runs, leg_name, controller):
    """Both PPTSMC keep |e_i| < a_i(t) at every step, on a tight envelope."""
    run = any_p_runs[leg_name, controller]
    assert run.margin[0].max() == pytest.approx(0.35 / 0.52, rel=1e-9)
    assert run.margin.max() < 1.0, f"max |e|/a = {run.margin.max():.4f}"
    E = np.abs(run.e).sum(axis=1)
    assert E[-1] < 0.02 * E[0]


@pytest.mark.parametrize("leg_name", list(LEGS))
def test_any_leg_bound_check_is_discriminating(any_p_runs, leg_name):
    """ASMC does not use a(t) (it only monitors it) and leaves this envelope: the check
    above can fail."""
    assert any_p_runs[leg_name, "ASMC"].margin.max() > 1.0
