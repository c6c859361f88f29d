"""Each control law imposes its designed surface dynamics on the real plant.

With the adaptive terms still at zero (the first tick after reset), no disturbance and no
fault, each law makes its sliding variable obey a closed-form ODE:

* nonsingular (18): ds/dt = -kappa sig^mu(s) - lambda sig^nu(s);
* integral (36): ds/dt = dzeta/dt - s_I - kappa2 sig^mu(s - zeta) - lambda2 sig^nu(s - zeta),
  with the default d(zeta)/dt (|s_I| floored at zeta_epsilon; s_I = 0 at the first tick)
  and with the secant rate;
* ASMC (47): ds_L/dt = -k4 lambda_L s_L;
* AFTSMC (49): ds_T/dt = -k5 muT |de|^(muT-1) lambda_T sig^kappaT(s_T).

The test applies the controller's torque to the Pinocchio plant over a short interval h
and compares the finite-difference rate of the surface, computed from the states alone,
with the ODE. This checks Psi, the torque assembly, M and C qd + g and the plant together.
"""

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.control.surfaces import ppt_surface
from uwrctl_pin.sim.simulator import rk4_step

H = 1e-6


def sig(x, k):
    return np.abs(x) ** k * np.sign(x)


def surface(name, ctrl, e, de, t):
    g = ctrl.gains
    if name in ("nonsingular", "integral"):
        a, da = ctrl.performance.evaluate(t, ctrl.p)
        s, _ = ppt_surface(e, de, a, da, g.k1, g.k2, g.alpha)
        return s
    if name == "asmc":
        return g.k3 * e + g.k4 * de
    return e + g.k6 * sig(e, g.nu_T) + g.k5 * sig(de, g.mu_T)


def expected_rate(name, ctrl, s, de, dt):
    g = ctrl.gains
    if name == "nonsingular":
        return -g.kappa * sig(s, g.mu) - g.lam * sig(s, g.nu)
    if name == "integral":
        s_int = np.zeros_like(s)  # s_I at the first tick

        def zeta(x):
            return -g.kappa1 * sig(x, g.mu) - g.lambda1 * sig(x, g.nu)

        if ctrl.zeta_rate == "secant":
            dzeta = (zeta(s_int + s * dt) - zeta(s_int)) / dt
        else:
            floor = np.maximum(np.abs(s_int), ctrl.zeta_epsilon)
            dzeta = -(g.kappa1 * g.mu * floor ** (g.mu - 1)
                      + g.lambda1 * g.nu * floor ** (g.nu - 1)) * s
        r = s - zeta(s_int)
        return dzeta - s_int - g.kappa2 * sig(r, g.mu) - g.lambda2 * sig(r, g.nu)
    if name == "asmc":
        return -g.k4 * g.lambda_L * s
    return -g.k5 * g.mu_T * np.abs(de) ** (g.mu_T - 1) * g.lambda_T * sig(s, g.kappa_T)


LEGS = {"paper": u.paper_leg, "solo12": lambda: u.example_robot_leg("solo12", geometry=False),
        "chain5": lambda: u.legs.serial_leg(5)}


@pytest.mark.parametrize("leg_name", list(LEGS))
@pytest.mark.parametrize("name", ["nonsingular", "integral", "integral-secant", "asmc",
                                  "aftsmc"])
def test_law_imposes_its_surface_dynamics(leg_name, name):
    options = {"zeta_rate": "secant"} if name == "integral-secant" else {}
    name = name.split("-")[0]
    leg = LEGS[leg_name]()
    rng = np.random.default_rng(7)
    p = leg.p
    reference = u.SinusoidReference(0.2 * rng.uniform(0.5, 1, p), rng.uniform(1, 3, p),
                                     rng.uniform(0, 3, p), 0.1 * rng.standard_normal(p))
    dt = 1e-3
    for trial in range(5):
        t = rng.uniform(0.0, 2.0)
        ctrl = u.make_controller(name, leg, **options)
        q_d, v_d, a_d = reference.evaluate(t)
        a_t, _ = ctrl.performance.evaluate(t, p)
        # Errors well inside the bound and away from 0 (where sig^(mu-1) is singular).
        e = a_t * rng.uniform(0.1, 0.6, p) * rng.choice([-1, 1], p)
        de = rng.uniform(0.05, 0.5, p) * rng.choice([-1, 1], p)
        q, v = q_d + e, v_d + de
        ctrl.reset(t, q, v, q_d, v_d)
        tau = ctrl.update(t, q, v, q_d, v_d, a_d, dt)
        s0 = surface(name, ctrl, e, de, t)
        q1, v1 = rk4_step(leg, q, v, tau, H)
        q_d1, v_d1, _ = reference.evaluate(t + H)
        s1 = surface(name, ctrl, q1 - q_d1, v1 - v_d1, t + H)
        rate = (s1 - s0) / H
        want = expected_rate(name, ctrl, s0, de, dt)
        scale = np.maximum(np.abs(want), 1.0)
        np.testing.assert_allclose(rate, want, atol=2e-3 * scale.max(), rtol=2e-3,
                                   err_msg=f"{name} on {leg_name}, trial {trial}")


def test_a_wrong_psi_breaks_the_surface_dynamics():
    """The check can fail: dropping Psi from (18) leaves ds/dt off the designed ODE."""
    leg = u.paper_leg()
    ctrl = u.NonsingularPPTSMC(leg)
    t, dt = 0.5, 1e-3
    q_d, v_d, a_d = np.array([0.1, 0.2]), np.array([0.3, -0.1]), np.zeros(2)
    e, de = np.array([0.4, -0.3]), np.array([0.2, 0.1])
    q, v = q_d + e, v_d + de
    ctrl.reset(t, q, v, q_d, v_d)
    tau = ctrl.update(t, q, v, q_d, v_d, a_d, dt)
    psi = ctrl.diagnostics["psi"]
    M = leg.mass_matrix(q)
    tau_without_psi = tau + M @ psi / ctrl.gains.k2
    s0 = surface("nonsingular", ctrl, e, de, t)
    rates = []
    for torque in (tau, tau_without_psi):
        q1, v1 = rk4_step(leg, q, v, torque, H)
        s1 = surface("nonsingular", ctrl, q1 - q_d - v_d * H, v1 - v_d, t + H)
        rates.append((s1 - s0) / H)
    want = expected_rate("nonsingular", ctrl, s0, de, dt)
    assert np.max(np.abs(rates[0] - want)) < 1e-2 * np.max(np.abs(want))
    assert np.max(np.abs(rates[1] - want)) > 0.1 * np.max(np.abs(psi))
