"""Compiled arithmetic of the closed loop: reference, actuators (2), log, RK4.

See :mod:`uwrctl_pin._kernels`.
"""

from __future__ import annotations

import math

from .._kernels import jit

__all__ = ["sinusoid", "actuate", "log_tick", "rk4_stage", "rk4_combine", "LOG_ROWS"]

#: Rows of the simulator's log (LOG_ROWS, N, p), in this order.
LOG_ROWS = ("q", "v", "q_d", "v_d", "e", "bound", "tau", "tau_applied")


@jit
def sinusoid(t, amplitude, frequency, phase, offset, q_d, v_d, a_d):
    """q_d = A sin(w t + phi) + c with analytic v_d and a_d."""
    for i in range(q_d.shape[0]):
        angle = frequency[i] * t + phase[i]
        sn, cs = math.sin(angle), math.cos(angle)
        aw = amplitude[i] * frequency[i]
        q_d[i] = amplitude[i] * sn + offset[i]
        v_d[i] = aw * cs
        a_d[i] = -aw * frequency[i] * sn


@jit
def actuate(tau_c, effort, saturate, rho, tau_b, gain, tau_actual, u):
    """(2) with optional saturation: tau_actual = rho sat(tau_c) + tau_b, u = (1 + gain) tau_actual.

    Returns True when the saturation clipped some joint.
    """
    clipped = False
    for i in range(tau_c.shape[0]):
        command = tau_c[i]
        if saturate:
            if command > effort[i]:
                command = effort[i]
                clipped = True
            elif command < -effort[i]:
                command = -effort[i]
                clipped = True
        tau_actual[i] = rho[i] * command + tau_b[i]
        u[i] = (1.0 + gain) * tau_actual[i]
    return clipped


@jit
def log_tick(n, q, v, q_d, v_d, error, bound, tau_c, tau_actual, logs, violated):
    """Store tick n in logs (LOG_ROWS, N, p); return how many joints newly left the envelope."""
    fresh = 0
    for i in range(q.shape[0]):
        logs[0, n, i] = q[i]
        logs[1, n, i] = v[i]
        logs[2, n, i] = q_d[i]
        logs[3, n, i] = v_d[i]
        logs[4, n, i] = error[i]
        logs[5, n, i] = bound[i]
        logs[6, n, i] = tau_c[i]
        logs[7, n, i] = tau_actual[i]
        if abs(error[i]) >= bound[i] and not violated[i]:
            violated[i] = True
            fresh += 1
    return fresh


@jit
def rk4_stage(q, v, dq, dv, h, q_out, v_out):
    """q_out = q + h dq, v_out = v + h dv."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + h * dq[i]
        v_out[i] = v[i] + h * dv[i]


@jit
def rk4_combine(q, v, stages, h):
    """Q += h/6 (v1 + 2 v2 + 2 v3 + v4), v += h/6 (a1 + 2 a2 + 2 a3 + a4), in place.

    stages is (8, p): rows v1..v4 then a1..a4. Returns False on a non-finite result.
    """
    sixth = h / 6.0
    ok = True
    for i in range(q.shape[0]):
        q[i] += sixth * (stages[0, i] + 2.0 * (stages[1, i] + stages[2, i]) + stages[3, i])
        v[i] += sixth * (stages[4, i] + 2.0 * (stages[5, i] + stages[6, i]) + stages[7, i])
        if not (math.isfinite(q[i]) and math.isfinite(v[i])):
            ok = False
    return ok
