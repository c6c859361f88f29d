"""Compiled arithmetic of the closed loop: references, tables, actuators (2), log.

See :mod:`uwrctl_pin._kernels`.
"""

from __future__ import annotations

import math
from enum import IntEnum

from .._kernels import jit

__all__ = ["sinusoid", "hermite_table", "lerp_table", "actuate_and_log", "exponential_table",
           "LOG_ROWS", "LogRow", "CLIPPED", "LEFT_ENVELOPE", "LOG_TAU"]

#: Rows of the simulator's log (LOG_ROWS, N, p), in this order.
LOG_ROWS = ("q", "v", "q_d", "v_d", "e", "bound", "tau", "tau_applied")


class LogRow(IntEnum):
    """The rows of the simulator's log, by name (a kernel reads the ``LOG_*`` constants)."""

    Q = 0
    V = 1
    Q_D = 2
    V_D = 3
    E = 4
    BOUND = 5
    TAU = 6
    TAU_APPLIED = 7


# Plain ints for the compiled kernels (numba folds module-level ints into constants).
LOG_Q, LOG_V, LOG_Q_D, LOG_V_D, LOG_E, LOG_BOUND, LOG_TAU, LOG_TAU_APPLIED = (
    int(row) for row in LogRow)
assert tuple(row.name.lower() for row in LogRow) == LOG_ROWS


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
def hermite_table(t, start, period, times, coeffs, q, v, a):  # pragma: no cover - numba
    """Evaluate a periodic table of quintic Hermite pieces at t into (q, v, a).

    The gait reference's look-up (:class:`~uwrctl_pin.walking.reference.GaitReference`),
    here so that the compiled engine's ticks run it too.

    ``coeffs[k, j, i]``: coefficient of tau^j of joint i on node interval k, tau in [0, 1].
    """
    s = start + (t - start) % period
    n = times.shape[0] - 1
    lo, hi = 0, n - 1
    while lo < hi:  # the interval [times[k], times[k+1]) holding s
        mid = (lo + hi + 1) // 2
        if times[mid] <= s:
            lo = mid
        else:
            hi = mid - 1
    k = lo
    h = times[k + 1] - times[k]
    tau = (s - times[k]) / h
    for i in range(q.shape[0]):
        c0, c1, c2 = coeffs[k, 0, i], coeffs[k, 1, i], coeffs[k, 2, i]
        c3, c4, c5 = coeffs[k, 3, i], coeffs[k, 4, i], coeffs[k, 5, i]
        q[i] = ((((c5 * tau + c4) * tau + c3) * tau + c2) * tau + c1) * tau + c0
        v[i] = ((((5 * c5 * tau + 4 * c4) * tau + 3 * c3) * tau + 2 * c2) * tau + c1) / h
        a[i] = (((20 * c5 * tau + 12 * c4) * tau + 6 * c3) * tau + 2 * c2) / (h * h)


@jit
def lerp_table(t, times, values, out):  # pragma: no cover - numba
    """Linear interpolation of the rows ``values`` (n, m) at t, clamped to the table.

    The walk plan's feed-forward look-up (:class:`~uwrctl_pin.locomotion.plan.WalkPlan`),
    here so that the robot engine's ticks run it too.
    """
    n = times.shape[0]
    if t <= times[0]:
        out[:] = values[0]
        return
    if t >= times[n - 1]:
        out[:] = values[n - 1]
        return
    lo, hi = 0, n - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if times[mid] <= t:
            lo = mid
        else:
            hi = mid - 1
    s = (t - times[lo]) / (times[lo + 1] - times[lo])
    for i in range(out.shape[0]):
        out[i] = (1.0 - s) * values[lo, i] + s * values[lo + 1, i]


#: Flags returned by :func:`actuate_and_log`.
CLIPPED = 1
LEFT_ENVELOPE = 2


@jit
def actuate_and_log(n, q, v, q_d, v_d, tau_c, effort, saturate, rho, tau_b, gain,
                    tau_actual, u, bound, bound_logged, logs, violated):
    """(2) with optional saturation, then the log of tick n, in one call.

    tau_actual = rho_n sat(tau_c) + tau_b,n with rho, tau_b the fault tables (N, p) and
    sat the clip at +-effort when ``saturate``; u = (1 + gain) tau_actual. Then row n of
    ``logs`` (LOG_ROWS, N, p) gets q, v, q_d, v_d, e = q - q_d, a, tau_c, tau_actual.
    ``bound`` is a(t_n) unless ``bound_logged`` (the log's
    bound row was filled for the whole run beforehand). Returns CLIPPED | LEFT_ENVELOPE
    flags: some joint was clipped; some joint newly left the envelope.
    """
    flags = 0
    for i in range(q.shape[0]):
        command = tau_c[i]
        if saturate:
            if command > effort[i]:
                command = effort[i]
                flags |= CLIPPED
            elif command < -effort[i]:
                command = -effort[i]
                flags |= CLIPPED
        tau_actual[i] = rho[n, i] * command + tau_b[n, i]
        u[i] = (1.0 + gain) * tau_actual[i]
        error = q[i] - q_d[i]
        logs[LOG_Q, n, i] = q[i]
        logs[LOG_V, n, i] = v[i]
        logs[LOG_Q_D, n, i] = q_d[i]
        logs[LOG_V_D, n, i] = v_d[i]
        logs[LOG_E, n, i] = error
        if not bound_logged:
            logs[LOG_BOUND, n, i] = bound[i]
        logs[LOG_TAU, n, i] = tau_c[i]
        logs[LOG_TAU_APPLIED, n, i] = tau_actual[i]
        if abs(error) >= logs[LOG_BOUND, n, i] and not violated[i]:
            violated[i] = True
            flags |= LEFT_ENVELOPE
    return flags


@jit
def exponential_table(t, b1, b2, b3, out):
    """out[k, i] = b1_i exp(-b2_i t_k) + b3_i: the bound (46) at every tick of a run."""
    for k in range(t.shape[0]):
        for i in range(out.shape[1]):
            out[k, i] = b1[i] * math.exp(-b2[i] * t[k]) + b3[i]
