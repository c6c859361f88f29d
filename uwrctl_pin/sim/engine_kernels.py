"""Compiled arithmetic of the engine (numba): the controllers' model terms and the run's ticks.

* :func:`mass_and_bias`: M(q) (the composite-rigid-body algorithm) and C(q, qd) qd + g(q)
  (the recursive Newton-Euler algorithm with qdd = 0) of a chain of one-degree-of-freedom
  joints, in the world convention at the origin, on the joint tables of
  :func:`uwrctl_pin.effects.water.effect.joint_tables` (what Pinocchio's ``crba`` and
  ``nonLinearEffects`` give; checked against them in ``tests/test_engine.py``);
* :func:`run_ticks`: ticks [start, stop) of the closed loop of
  :mod:`uwrctl_pin.sim.simulator`, the same stages in the same order: the reference (a
  sinusoid or a gait's periodic Hermite table), each controller's tick kernel on its slice
  of the plant's actuated joints, the actuators (2) and the log
  (:func:`~uwrctl_pin.sim.kernels.actuate_and_log`), and the plant's RK4 through the
  articulated-body stage (:func:`~uwrctl_pin.plants.leg_kernel.leg_rk4_stage`: with or
  without water, seabed contact and a rig's passive slider).

Controllers are given as tuples of arrays, one entry per controller, with
``segments[c] = (kind, first, end)``: controller c drives the plant's joints
[first, end). A single leg is one controller on [0, p); a robot is one per leg.
"""

from __future__ import annotations

from .._kernels import OK, jit
from ..control.computed_torque import computed_torque_tick
from ..control.estimator_kernels import estimate, model_input
from ..control.law_kernels import (
    Head,
    Row,
    aftsmc_tick,
    asmc_tick,
    integral_tick,
    nonsingular_tick,
)
from ..control.sensors import delay_push, sense
from ..effects.contact import STATE_POSITION, advance_slip
from ..effects.water.kernel import (
    MODEL_A,
    MODEL_F,
    MODEL_H,
    MODEL_IC,
    MODEL_S,
    MODEL_V,
    MODEL_WIDTH,
    aba_forward_terms,
    placements,
    water_aba_rk4_finish,
    water_aba_rk4_stage,
)
from ..plants.kernels import RK_Q, RK_QS, RK_TORQUE, RK_V
from ..plants.leg_kernel import leg_rk4_stage
from .actuators import actuate
from .kernels import CLIPPED, LEFT_ENVELOPE, LOG_TAU, actuate_and_log, hermite_table, sinusoid

__all__ = ["KIND_NONSINGULAR", "KIND_INTEGRAL", "KIND_ASMC", "KIND_AFTSMC", "KIND_CTPD",
           "MODEL_WIDTH", "STOP_NONE", "STOP_CONTROLLER", "STOP_PLANT", "OUT_COMPLETED",
           "OUT_STOP", "OUT_DETAIL", "OUT_SATURATED", "OUT_FLAGGED", "OUT_WIDTH",
           "REF_SINUSOID", "REF_HERMITE", "CONTACT_LOG_WIDTH", "mass_and_bias",
           "model_terms_backward",
           "controller_tick", "run_ticks"]

#: Controller kinds (which tick kernel a segment runs).
KIND_NONSINGULAR, KIND_INTEGRAL, KIND_ASMC, KIND_AFTSMC, KIND_CTPD = 0, 1, 2, 3, 4

# Per-joint work of mass_and_bias (water.kernel's MODEL_* layout, which its
# aba_forward_terms fills too): world rotation (9) and translation (3), as
# water.kernel.placements writes them, then the motion subspace S, the velocity V, the
# bias acceleration A, the force F (6 each), the composite inertia IC (36, row-major) and
# scratch (the momentum I V, then I^c S; 6). Indexed, never allocated per call.
_ROT, _POS = 0, 9
_S, _V, _A, _F, _IC, _H = MODEL_S, MODEL_V, MODEL_A, MODEL_F, MODEL_IC, MODEL_H
# Columns of joint_tables' float rows read here (see water.kernel.JOINT_WIDTH).
_AXIS, _MASS, _LEVER, _ICOM, _ARMATURE = 12, 15, 16, 19, 28
_PRISMATIC = 2

#: Why a run stopped: it did not; a controller's status was not OK; the plant diverged.
STOP_NONE, STOP_CONTROLLER, STOP_PLANT = 0, 1, 2
#: Slots of the int64 ``out`` vector of run_ticks: ticks done, stop reason, its detail (the
#: controller's index), saturated ticks, the number of ticks that flagged a joint leaving the
#: envelope (their indices follow from OUT_WIDTH on).
OUT_COMPLETED, OUT_STOP, OUT_DETAIL, OUT_SATURATED, OUT_FLAGGED = 0, 1, 2, 3, 4
OUT_WIDTH = 5
#: Reference kinds: the sinusoid (its (4, p) table), a periodic quintic Hermite table.
REF_SINUSOID, REF_HERMITE = 0, 1
#: Columns a contact point takes in the tick log: the first STATE_POSITION + 3 of its state
#: row (force, normal force, depth, slip speed, slip, position).
CONTACT_LOG_WIDTH = STATE_POSITION + 3


@jit
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@jit
def _body(consts, j, work):
    """Joint j's body in the world: mass, centre of mass c and R I_c R^T (into work[j, _IC])."""
    m = consts[j, _MASS]
    lx, ly, lz = consts[j, _LEVER], consts[j, _LEVER + 1], consts[j, _LEVER + 2]
    cx = work[j, _POS] + work[j, _ROT] * lx + work[j, _ROT + 1] * ly + work[j, _ROT + 2] * lz
    cy = (work[j, _POS + 1] + work[j, _ROT + 3] * lx + work[j, _ROT + 4] * ly
          + work[j, _ROT + 5] * lz)
    cz = (work[j, _POS + 2] + work[j, _ROT + 6] * lx + work[j, _ROT + 7] * ly
          + work[j, _ROT + 8] * lz)
    return m, cx, cy, cz


@jit
def _rotated_inertia(consts, j, work, a, b):
    """(R I_c R^T)[a, b] of joint j's body."""
    s = 0.0
    for k in range(3):
        rk = (consts[j, _ICOM + 3 * k] * work[j, _ROT + 3 * b]
              + consts[j, _ICOM + 3 * k + 1] * work[j, _ROT + 3 * b + 1]
              + consts[j, _ICOM + 3 * k + 2] * work[j, _ROT + 3 * b + 2])
        s += work[j, _ROT + 3 * a + k] * rk
    return s


@jit
def _spatial_inertia(consts, j, work):
    """Work[j, _IC:] = joint j's body's spatial inertia in the world frame at the origin.

    ``[[m 1, -m [c]x], [m [c]x, R I_c R^T - m [c]x [c]x]]`` (linear, angular order).
    """
    m, cx, cy, cz = _body(consts, j, work)
    c = (cx, cy, cz)
    o = _IC
    for a in range(3):
        for b in range(3):
            cc = m * ((cx * cx + cy * cy + cz * cz) * (1.0 if a == b else 0.0) - c[a] * c[b])
            work[j, o + 6 * (3 + a) + 3 + b] = _rotated_inertia(consts, j, work, a, b) + cc
            work[j, o + 6 * a + b] = m if a == b else 0.0
            work[j, o + 6 * (3 + a) + b] = 0.0
    work[j, o + 6 * 4 + 0], work[j, o + 6 * 5 + 0] = m * cz, -m * cy
    work[j, o + 6 * 3 + 1], work[j, o + 6 * 5 + 1] = -m * cz, m * cx
    work[j, o + 6 * 3 + 2], work[j, o + 6 * 4 + 2] = m * cy, -m * cx
    for a in range(3):
        for b in range(3):
            work[j, o + 6 * a + 3 + b] = work[j, o + 6 * (3 + b) + a]


@jit
def mass_and_bias(q, v, tables, consts, gravity, work, M, bias):
    """M(q) (full, symmetric) and b = C(q, qd) qd + g(q) of a chain of 1-DoF joints.

    World convention at the origin: S_j = (t_j x a_j, a_j) for a revolute joint through
    t_j about a_j, (a_j, 0) for a prismatic one. CRBA: I^c_j = I_j + sum of its children's,
    M[k, j] = S_k^T I^c_j S_j for j and every ancestor k; the armature adds to the
    diagonal. RNEA with qdd = 0 and a_0 = (-g, 0): V_j = V_parent + S_j qd_j,
    A_j = A_parent + V_j x S_j qd_j, F_j = I_j A_j + V_j x* I_j V_j, b_j = S_j^T (F_j + its
    children's). ``tables``, ``consts``: joint_tables packed without links
    (:func:`uwrctl_pin.effects.water.kernel.pack`); ``work`` (njoints, MODEL_WIDTH).
    """
    nj = work.shape[0]
    placements(q, tables, consts, work)
    for r in range(_S, MODEL_WIDTH):
        work[0, r] = 0.0
    work[0, _A], work[0, _A + 1], work[0, _A + 2] = -gravity[0], -gravity[1], -gravity[2]
    for j in range(1, nj):
        par, kind, iv = tables[j, 0], tables[j, 1], tables[j, 3]
        ax = (work[j, _ROT] * consts[j, _AXIS] + work[j, _ROT + 1] * consts[j, _AXIS + 1]
              + work[j, _ROT + 2] * consts[j, _AXIS + 2])
        ay = (work[j, _ROT + 3] * consts[j, _AXIS] + work[j, _ROT + 4] * consts[j, _AXIS + 1]
              + work[j, _ROT + 5] * consts[j, _AXIS + 2])
        az = (work[j, _ROT + 6] * consts[j, _AXIS] + work[j, _ROT + 7] * consts[j, _AXIS + 1]
              + work[j, _ROT + 8] * consts[j, _AXIS + 2])
        if kind == _PRISMATIC:
            s = (ax, ay, az, 0.0, 0.0, 0.0)
        else:
            l0, l1, l2 = _cross(work[j, _POS], work[j, _POS + 1], work[j, _POS + 2], ax, ay, az)
            s = (l0, l1, l2, ax, ay, az)
        qd = v[iv]
        for r in range(6):
            work[j, _S + r] = s[r]
            work[j, _V + r] = work[par, _V + r] + s[r] * qd
        vx, vy, vz = work[j, _V], work[j, _V + 1], work[j, _V + 2]
        wx, wy, wz = work[j, _V + 3], work[j, _V + 4], work[j, _V + 5]
        m0, m1, m2, m3, m4, m5 = s[0] * qd, s[1] * qd, s[2] * qd, s[3] * qd, s[4] * qd, s[5] * qd
        c1 = _cross(wx, wy, wz, m0, m1, m2)
        c2 = _cross(vx, vy, vz, m3, m4, m5)
        c3 = _cross(wx, wy, wz, m3, m4, m5)
        for r in range(3):
            work[j, _A + r] = work[par, _A + r] + c1[r] + c2[r]
            work[j, _A + 3 + r] = work[par, _A + 3 + r] + c3[r]
        _spatial_inertia(consts, j, work)
        for r in range(6):
            fa = 0.0
            hv = 0.0
            for k in range(6):
                fa += work[j, _IC + 6 * r + k] * work[j, _A + k]
                hv += work[j, _IC + 6 * r + k] * work[j, _V + k]
            work[j, _F + r] = fa
            work[j, _H + r] = hv
        # V x* h = (w x h_lin, w x h_ang + v x h_lin)
        d1 = _cross(wx, wy, wz, work[j, _H], work[j, _H + 1], work[j, _H + 2])
        d2 = _cross(wx, wy, wz, work[j, _H + 3], work[j, _H + 4], work[j, _H + 5])
        d3 = _cross(vx, vy, vz, work[j, _H], work[j, _H + 1], work[j, _H + 2])
        for r in range(3):
            work[j, _F + r] += d1[r]
            work[j, _F + 3 + r] += d2[r] + d3[r]
    model_terms_backward(tables, consts, work, M, bias)


@jit
def model_terms_backward(tables, consts, work, M, bias):
    """The backward pass of :func:`mass_and_bias` on its forward pass's S, F and IC in ``work``.

    (Also after :func:`~uwrctl_pin.effects.water.kernel.aba_forward_terms`, which fills them
    from the plant's forward pass when the controller's model is the plant's.)
    """
    nj = work.shape[0]
    for j in range(nj - 1, 0, -1):
        par, iv = tables[j, 0], tables[j, 3]
        b = 0.0
        for r in range(6):
            b += work[j, _S + r] * work[j, _F + r]
            acc = 0.0
            for k in range(6):
                acc += work[j, _IC + 6 * r + k] * work[j, _S + k]
            work[j, _H + r] = acc
        bias[iv] = b
        k = j
        while k > 0:
            ik = tables[k, 3]
            acc = 0.0
            for r in range(6):
                acc += work[k, _S + r] * work[j, _H + r]
            M[ik, iv] = acc
            M[iv, ik] = acc
            k = tables[k, 0]
        M[iv, iv] += consts[j, _ARMATURE]
        if par > 0:
            for r in range(6):
                work[par, _F + r] += work[j, _F + r]
            for r in range(36):
                work[par, _IC + r] += work[j, _IC + r]


@jit
def controller_tick(kind, q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers, kp, kd):
    """One tick of the controller of kind ``kind`` (KIND_*) on its model terms; its status."""
    if kind == KIND_NONSINGULAR:
        return nonsingular_tick(q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers)
    if kind == KIND_INTEGRAL:
        return integral_tick(q, v, q_d, v_d, a_d, M, bias, params, fuzzy, W, buffers)
    if kind == KIND_ASMC:
        return asmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers)
    if kind == KIND_AFTSMC:
        return aftsmc_tick(q, v, q_d, v_d, a_d, M, bias, params, buffers)
    return computed_torque_tick(q, v, q_d, v_d, a_d, M, bias, params, kp, kd, buffers)


@jit
def run_ticks(start, stop, dt, t_log, reference, signals, segments, c_params, c_fuzzy, c_W,
              c_work, c_kp, c_kd, c_tables, c_consts, c_gravity, c_model, c_M, c_bias,
              effort, saturate, rho_table, bias_table, gain, logs, violated,
              rk, substeps, p_tables, p_consts, p_env, p_work, p_parts, water, extras, out,
              ref_kind, ref_times, ref_coeffs, ref_span, actuated, measured, contact_joints,
              contact_points, contact_law, contact_plane, contact_state, slider, support,
              passive, tick_log, shared_terms, hw_on, hw_params, hw_noise, hw_q_prev, hw_raw,
              hw_sensed, est_params, est_state, hw_delay, hw_head, hw_command, hw_delivered,
              hw_effort, hw_scratch, hw_rhs, hw_log):
    """Ticks [start, stop) of the closed loop; returns the next tick (``stop`` unless stopped).

    Per tick n at t = t_log[n], as :func:`uwrctl_pin.sim.simulator.simulate` does: the
    reference (rows 0-2 of ``signals``: q_d, v_d, a_d; tick 0's is given), the actuated
    joints' state (``measured`` (2, p): q and v of the plant's joints ``actuated``), every
    controller's tick on its joints (its model terms from :func:`mass_and_bias`) into row 3
    (tau_c), the actuators (2) and the log into rows 4 (tau_actual) and 5 (u) with the
    envelope row of ``logs`` tabulated beforehand, then ``substeps`` RK4 steps of the plant
    (``rk``: its packed state, rows of :mod:`uwrctl_pin.sim.kernels`) under u held on the
    actuated joints (the passive ones get none), and the contact's slip distance. With
    ``water``, the last stage's buoyancy, drag and added-mass terms go to
    ``extras[0:3, n]``; ``tick_log[n]`` gets the passive joints' q and v, each contact
    point's first CONTACT_LOG_WIDTH state columns and the slider's push, in that order.

    ``ref_kind`` REF_SINUSOID: ``reference`` (4, p) is the amplitude, frequency, phase and
    offset; REF_HERMITE: ``ref_times``, ``ref_coeffs`` and ``ref_span`` (start, period) are
    the table of :func:`~uwrctl_pin.sim.kernels.hermite_table`. The contact and slider
    arrays are those of :func:`~uwrctl_pin.plants.leg_kernel.leg_rk4_stage` (empty when
    absent). ``out`` (OUT_WIDTH + p,) int64: see OUT_*; a controller's failure leaves its
    status for the caller to raise (the tick is not logged), a non-finite plant state ends
    the run after the tick's log.

    ``shared_terms`` (a lone controller on the plant's own rigid model, no rig): the
    controller's model terms come from the plant's forward pass at the tick's state
    (:func:`~uwrctl_pin.effects.water.kernel.aba_forward_terms`, the same bits as
    :func:`mass_and_bias`), which is then the first RK4 stage's.

    ``hw_on`` (a run with sensors, an estimator or drives, :mod:`uwrctl_pin.sim.hardware`):
    from tick 1 on the measurement (:func:`~uwrctl_pin.control.sensors.sense`) and the
    estimate (:func:`~uwrctl_pin.control.estimator_kernels.estimate`) go to ``hw_sensed``,
    which the controllers read (tick 0's is given); tau_c goes through the delay line
    and the drives (:func:`~uwrctl_pin.sim.actuators.actuate`) to ``hw_delivered``, which
    feeds a model-based estimator (on each controller's model terms) and the faults; the
    log's tau row keeps tau_c and ``hw_log[n]`` the delivered torque. ``hw_params``:
    LoopHardware.params (HardwareSlots).
    """
    q_d, v_d, a_d = signals[0], signals[1], signals[2]
    tau_c, tau_actual, u = signals[3], signals[4], signals[5]
    bound = signals[6]
    amp, freq, phase, offset = reference[0], reference[1], reference[2], reference[3]
    q_full, v_full = rk[RK_Q], rk[RK_V]
    q, v = measured[0], measured[1]
    p = actuated.shape[0]
    rigged = contact_joints.shape[0] > 0 or slider.shape[0] > 0
    step, source = hw_params[0], int(hw_params[1])
    alpha, rate_step = hw_params[2], hw_params[3]
    hw_saturate, drives, fed = hw_params[4] != 0.0, hw_params[5] != 0.0, hw_params[6] != 0.0
    qs, vs = q, v
    if hw_on:
        qs, vs = hw_sensed[0], hw_sensed[1]
    for n in range(start, stop):
        t = t_log[n]
        if n:
            if ref_kind == REF_SINUSOID:
                sinusoid(t, amp, freq, phase, offset, q_d, v_d, a_d)
            else:
                hermite_table(t, ref_span[0], ref_span[1], ref_times, ref_coeffs, q_d, v_d,
                              a_d)
        for i in range(p):
            q[i] = q_full[actuated[i]]
            v[i] = v_full[actuated[i]]
        if hw_on and n:
            sense(q, v, hw_noise[n], step, source, dt, hw_q_prev, hw_raw[0], hw_raw[1])
            estimate(est_params, est_state, hw_raw[0], hw_raw[1], hw_sensed[0], hw_sensed[1])
        for c in range(segments.shape[0]):
            kind, first, end = segments[c, 0], segments[c, 1], segments[c, 2]
            params, work = c_params[c], c_work[c]
            params[Head.dt] = dt
            params[Head.t] = t
            qc, vc = qs[first:end], vs[first:end]
            M, b = c_M[c], c_bias[c]
            if shared_terms:  # the plant's first forward pass gives them (see run_ticks)
                aba_forward_terms(v_full, q_full, p_tables, p_consts, p_env, p_work,
                                  c_model[c])
                model_terms_backward(c_tables[c], c_consts[c], c_model[c], M, b)
            else:
                mass_and_bias(qc, vc, c_tables[c], c_consts[c], c_gravity[c], c_model[c], M,
                              b)
            status = controller_tick(kind, qc, vc, q_d[first:end], v_d[first:end],
                                      a_d[first:end], M, b, params, c_fuzzy[c], c_W[c], work,
                                      c_kp[c], c_kd[c])
            if status != OK:
                out[OUT_COMPLETED] = n
                out[OUT_STOP] = STOP_CONTROLLER
                out[OUT_DETAIL] = c
                return n
            for i in range(end - first):
                tau_c[first + i] = work[Row.TAU, i]
        if hw_on:
            delay_push(hw_delay, hw_head, tau_c, hw_command)
            clipped = False
            if drives:
                clipped = actuate(hw_command, hw_delivered, alpha, rate_step, hw_effort,
                                  hw_saturate)
            else:
                for i in range(p):
                    hw_delivered[i] = hw_command[i]
            if fed:
                for c in range(segments.shape[0]):
                    first, end = segments[c, 1], segments[c, 2]
                    width = end - first
                    model_input(est_params, est_state, first, c_M[c], c_bias[c],
                                hw_delivered[first:end], hw_scratch[:width, :width],
                                hw_rhs[:, :width])
            flags = actuate_and_log(n, q, v, q_d, v_d, hw_delivered, effort, saturate,
                                    rho_table, bias_table, gain, tau_actual, u, bound, True,
                                    logs, violated)
            for i in range(p):
                logs[LOG_TAU, n, i] = tau_c[i]
                hw_log[n, i] = hw_delivered[i]
            if clipped and not flags & CLIPPED:
                out[OUT_SATURATED] += 1
        else:
            flags = actuate_and_log(n, q, v, q_d, v_d, tau_c, effort, saturate, rho_table,
                                    bias_table, gain, tau_actual, u, bound, True, logs,
                                    violated)
        if flags & CLIPPED:
            out[OUT_SATURATED] += 1
        if flags & LEFT_ENVELOPE:
            out[OUT_WIDTH + out[OUT_FLAGGED]] = n
            out[OUT_FLAGGED] += 1
        torque = rk[RK_TORQUE]
        for i in range(p):
            torque[actuated[i]] = u[i]
        h = dt / substeps
        finite = True
        for sub in range(substeps):
            step_ok = True
            for i in range(4):
                config = rk[RK_Q] if i == 0 else rk[RK_QS]
                if rigged:
                    step_ok = leg_rk4_stage(i, h, rk, config, p_tables, p_consts, p_env,
                                            p_work, p_parts, contact_joints, contact_points,
                                            contact_law, contact_plane, contact_state, slider,
                                            support)
                elif shared_terms and sub == 0 and i == 0:  # forward pass done at the tick
                    step_ok = water_aba_rk4_finish(i, h, rk, p_tables, p_consts, p_work,
                                                   p_parts)
                else:  # the same stage without contact or slider, without their branches
                    step_ok = water_aba_rk4_stage(i, h, rk, config, p_tables, p_consts,
                                                  p_env, p_work, p_parts)
            finite = step_ok and finite
        if rigged:
            advance_slip(contact_state, dt)
        if water:
            for r in range(3):
                for i in range(p_parts.shape[1]):
                    extras[r, n, i] = p_parts[r, i]
        col = 0
        for i in range(passive.shape[0]):
            tick_log[n, col] = q_full[passive[i]]
            tick_log[n, passive.shape[0] + col] = v_full[passive[i]]
            col += 1
        col += passive.shape[0]
        for c in range(contact_state.shape[0]):
            for r in range(CONTACT_LOG_WIDTH):
                tick_log[n, col] = contact_state[c, r]
                col += 1
        if slider.shape[0]:
            tick_log[n, col] = support[0]
        if not finite:
            out[OUT_COMPLETED] = n + 1
            out[OUT_STOP] = STOP_PLANT
            return n + 1
    out[OUT_COMPLETED] = stop
    return stop
