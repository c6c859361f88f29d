"""Compiled ticks of the state estimators (:mod:`uwrctl_pin.control.estimators`).

One tick per call on all joints: :func:`estimate` turns this tick's measurement (the
encoder's q and the velocity sensor's or the finite difference's v) into the state the
controller is given; :func:`model_input` sets the acceleration the Kalman filter's next
prediction assumes, from the nominal model and the torque the actuators deliver. The
Python classes and the simulator's compiled engine call the same kernels.

``params`` is laid out by :data:`EstimatorSlots`, ``state`` (len(EstimatorRow), p) by
:data:`EstimatorRow`.
"""

from __future__ import annotations

import math

from .._kernels import jit, param_layout

__all__ = ["EstimatorSlots", "EstimatorRow", "KIND_NONE", "KIND_LEVANT", "KIND_KALMAN",
           "estimate", "model_input", "solve_spd", "levant_step"]

KIND_NONE, KIND_LEVANT, KIND_KALMAN = 0, 1, 2

#: kind, ticks done, dt, whether a velocity is measured, whether the model input is used,
#: the Kalman gain K (3 x 2, row-major: q, v, d by the q and v innovations), Levant's
#: lambda_0..2.
EstimatorSlots = param_layout("EstimatorSlots", (
    "kind", "ticks", "dt", "measures_velocity", "model", "k00", "k01", "k10", "k11", "k20",
    "k21", "lam0", "lam1", "lam2"))
#: Per-joint rows: the state (q, v and the third: d for the Kalman filter, q'' for
#: Levant's z2), Levant's L per joint, and the model acceleration held over the coming tick.
EstimatorRow = param_layout("EstimatorRow", ("X0", "X1", "X2", "LIP", "INPUT"))

_S = EstimatorSlots
_X0, _X1, _X2, _LIP, _INPUT = (int(r) for r in EstimatorRow)


@jit
def _power_sign(x, k):
    """|x|^k sgn(x)."""
    if x > 0.0:
        return x ** k
    if x < 0.0:
        return -((-x) ** k)
    return 0.0


@jit
def levant_step(z, f, L, dt, lam0, lam1, lam2):
    """One explicit step of Levant's second-order differentiator (recursive form, 2003).

    ``z`` = (z0, z1, z2) estimates f, f', f'' with |f'''| <= L::

        v0 = -lam2 L^(1/3) |z0 - f|^(2/3) sgn(z0 - f) + z1
        v1 = -lam1 L^(1/2) |z1 - v0|^(1/2) sgn(z1 - v0) + z2
        z2' = -lam0 L sgn(z2 - v1)

    advanced by dt from the sample f (z0 with its Taylor term dt^2/2 z2).
    """
    z0, z1, z2 = z[0], z[1], z[2]
    v0 = -lam2 * L ** (1.0 / 3.0) * _power_sign(z0 - f, 2.0 / 3.0) + z1
    v1 = -lam1 * math.sqrt(L) * _power_sign(z1 - v0, 0.5) + z2
    d = z2 - v1
    v2 = -lam0 * L * (1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0))
    z[0] = z0 + dt * v0 + 0.5 * dt * dt * z2
    z[1] = z1 + dt * v1
    z[2] = z2 + dt * v2


@jit
def estimate(params, state, q_m, v_m, q_out, v_out):
    """This tick's estimate (q_out, v_out) from the measurement (q_m, v_m); advances by one.

    The first tick (``ticks`` = 0) starts the state at the measurement (zero velocity
    when none is measured, zero third state). Then per kind:

    * KIND_NONE: the measurement itself;
    * KIND_LEVANT: the differentiator's (z0, z1) at this tick, then its step on q_m;
    * KIND_KALMAN: predict with q'' = (model input) + d over dt, correct with (q_m, v_m)
      (or q_m alone) by the steady-state gain; (q, v) of the posterior.
    """
    kind = int(params[_S.kind])
    dt = params[_S.dt]
    first = params[_S.ticks] == 0.0
    velocity = params[_S.measures_velocity] != 0.0
    p = q_m.shape[0]
    if kind == KIND_NONE:
        for i in range(p):
            q_out[i] = q_m[i]
            v_out[i] = v_m[i]
        params[_S.ticks] += 1.0
        return
    if first:
        for i in range(p):
            state[_X0, i] = q_m[i]
            state[_X1, i] = v_m[i] if velocity else 0.0
            state[_X2, i] = 0.0
            state[_INPUT, i] = 0.0
    if kind == KIND_LEVANT:
        for i in range(p):
            q_out[i] = state[_X0, i]
            v_out[i] = state[_X1, i]
            z = state[_X0:_X2 + 1, i]
            levant_step(z, q_m[i], state[_LIP, i], dt, params[_S.lam0], params[_S.lam1],
                        params[_S.lam2])
        params[_S.ticks] += 1.0
        return
    # Kalman: x = (q, v, d), q'' = u + d with u the model input held over the tick.
    h = 0.5 * dt * dt
    for i in range(p):
        x0, x1, x2 = state[_X0, i], state[_X1, i], state[_X2, i]
        if not first:
            u = state[_INPUT, i] if params[_S.model] != 0.0 else 0.0
            x0 = x0 + dt * x1 + h * (x2 + u)
            x1 = x1 + dt * (x2 + u)
            r0 = q_m[i] - x0
            r1 = v_m[i] - x1 if velocity else 0.0
            x0 += params[_S.k00] * r0 + params[_S.k01] * r1
            x1 += params[_S.k10] * r0 + params[_S.k11] * r1
            x2 += params[_S.k20] * r0 + params[_S.k21] * r1
        state[_X0, i], state[_X1, i], state[_X2, i] = x0, x1, x2
        q_out[i] = x0
        v_out[i] = x1
    params[_S.ticks] += 1.0


@jit
def solve_spd(M, r, scratch, out):
    """Solve M out = r for a symmetric positive-definite M (Cholesky in ``scratch``).

    Returns False (``out`` unset) when M is not positive definite.
    """
    n = M.shape[0]
    for j in range(n):
        acc = M[j, j]
        for k in range(j):
            acc -= scratch[j, k] * scratch[j, k]
        if not acc > 0.0:
            return False
        d = math.sqrt(acc)
        scratch[j, j] = d
        for i in range(j + 1, n):
            acc = M[i, j]
            for k in range(j):
                acc -= scratch[i, k] * scratch[j, k]
            scratch[i, j] = acc / d
    for i in range(n):  # L y = r
        acc = r[i]
        for k in range(i):
            acc -= scratch[i, k] * out[k]
        out[i] = acc / scratch[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        acc = out[i]
        for k in range(i + 1, n):
            acc -= scratch[k, i] * out[k]
        out[i] = acc / scratch[i, i]
    return True


@jit
def model_input(params, state, first, M, bias, tau, scratch, rhs):
    """The Kalman filter's next input on joints [first, first + p): M^-1 (tau - bias).

    ``M`` and ``bias`` are the nominal model at this tick's estimate, ``tau`` the torque
    the actuators deliver over the coming tick (before any fault, which the estimator does
    not know); ``scratch`` (p, p), ``rhs`` (2, p). A non-positive-definite M leaves the
    input at zero (the filter then runs as a constant-acceleration one for that tick).
    """
    if params[_S.model] == 0.0:
        return
    p = M.shape[0]
    for i in range(p):
        rhs[0, i] = tau[i] - bias[i]
    if not solve_spd(M, rhs[0], scratch, rhs[1]):
        for i in range(p):
            rhs[1, i] = 0.0
    for i in range(p):
        state[_INPUT, first + i] = rhs[1, i]
