"""Compiled arithmetic of the plants: the packed RK4 state and its stages.

See :mod:`uwrctl_pin._kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from .._kernels import jit

__all__ = ["rk4_stage", "rk4_combine", "solve_with_added_inertia", "added_inertia_rk4_stage",
           "RK_ROWS", "RK_Q", "RK_V", "RK_QS", "RK_VS", "RK_SLOPES", "RK_ACC", "RK_TORQUE",
           "RK_EXTRA"]

#: Rows of a plant's packed RK4 array ``rk`` (RK_ROWS, n): the state (q, v), the stage
#: state (q_s, v_s), the stage slopes v_1..v_4 and a_1..a_4, the acceleration, the torque,
#: and the stage's generalized force of the effects a fused stage does not compute itself.
RK_Q, RK_V, RK_QS, RK_VS, RK_SLOPES, RK_ACC, RK_TORQUE, RK_EXTRA = 0, 1, 2, 3, 4, 12, 13, 14
RK_ROWS = 15


@jit
def rk4_stage(i, acc, rk, h):
    """Stage i (0..3) of classical RK4 on the state in ``rk``, given that stage's acceleration.

    Stores the stage's slopes (v_i, acc) in rows RK_SLOPES + i and RK_SLOPES + 4 + i, where
    v_i is v (stage 0) or the stage state's v_s; then writes the next stage's state
    (x + h/2 k_1, x + h/2 k_2, x + h k_3) into the stage rows or, at stage 3, advances the
    state in place by :func:`rk4_combine`. Returns False when the advanced state is
    non-finite (stage 3 only).
    """
    n = rk.shape[1]
    velocity = RK_VS if i > 0 else RK_V
    for j in range(n):
        rk[RK_SLOPES + i, j] = rk[velocity, j]
        rk[RK_SLOPES + 4 + i, j] = acc[j]
    if i < 3:
        c = 0.5 * h if i < 2 else h
        for j in range(n):
            rk[RK_QS, j] = rk[RK_Q, j] + c * rk[RK_SLOPES + i, j]
            rk[RK_VS, j] = rk[RK_V, j] + c * rk[RK_SLOPES + 4 + i, j]
        return True
    return rk4_combine(rk, h)


@jit
def rk4_combine(rk, h):
    """Q += h/6 (v1 + 2 v2 + 2 v3 + v4), v += h/6 (a1 + 2 a2 + 2 a3 + a4), in place in ``rk``.

    Returns False on a non-finite result.
    """
    sixth = h / 6.0
    ok = True
    s = RK_SLOPES
    for i in range(rk.shape[1]):
        q = rk[RK_Q, i] + sixth * (rk[s, i] + 2.0 * (rk[s + 1, i] + rk[s + 2, i]) + rk[s + 3, i])
        v = rk[RK_V, i] + sixth * (rk[s + 4, i] + 2.0 * (rk[s + 5, i] + rk[s + 6, i])
                                   + rk[s + 7, i])
        rk[RK_Q, i] = q
        rk[RK_V, i] = v
        if not (math.isfinite(q) and math.isfinite(v)):
            ok = False
    return ok


@jit
def solve_with_added_inertia(M_upper, added, rhs, out):
    """Solve ``(M + added) x = rhs`` by Cholesky; M given by its upper triangle (CRBA's).

    The plant's stage with effects that add inertia (water's added mass). Returns False
    when the matrix is not positive definite (``out`` then holds NaN).
    """
    n = rhs.shape[0]
    L = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = M_upper[j, i] + added[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if not s > 0.0:
                    out[:] = np.nan
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return True


@jit
def added_inertia_rk4_stage(i, h, rk, M_upper, added, bias, force):
    """RK4 stage i (see :func:`rk4_stage`) with ``(M + added) qdd = tau + force - bias``.

    One compiled call per stage of a plant whose effects add inertia: the right-hand side
    (the torque in row RK_TORQUE of ``rk``), the Cholesky solve
    (:func:`solve_with_added_inertia`) and the stage update. A matrix that is not positive
    definite gives NaN accelerations, so the step reports a non-finite state.
    """
    qdd = rk[RK_ACC]
    for j in range(qdd.shape[0]):
        qdd[j] = rk[RK_TORQUE, j] + force[j] - bias[j]
    solve_with_added_inertia(M_upper, added, qdd, qdd)
    return rk4_stage(i, qdd, rk, h)
