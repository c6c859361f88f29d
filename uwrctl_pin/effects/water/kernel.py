"""The compiled stage of the water effect (numba): kinematics of the bodies, then forces.

One call per integration stage computes, for every body carrying water properties, its
world placement (from the joint placements and the configuration, the same composition as
Pinocchio's ``forwardKinematics``, checked against Pinocchio when the effect is attached),
its spatial velocity and bias acceleration from the world-frame joint Jacobian columns
``data.J`` that the plant already computed (``V_i = V_parent + S_i v_i``,
``a_i = a_parent + V_i x S_i v_i``), and then in the body's joint frame:

* buoyancy ``-rho V g`` at the centre of buoyancy;
* added mass (Fossen's ``M_A nu_r_dot + C_A(nu_r) nu_r`` with the Kirchhoff form
  ``C_A(nu) nu = nu x* (M_A nu)``): its joint-space inertia ``sum J_i^T M_A,i J_i`` and
  the velocity terms ``-J_i^T (M_A,i (a_i + (omega x u_c, 0)) + nu_r x* M_A,i nu_r)``;
* drag at each element (Gauss point) ``-1/2 rho (c_n |u_n| u_n + c_a |u_a| u_a +
  c_s |u| u) - c_lin u`` on the velocity ``u`` of the point relative to the current,
  split along the element's axis;
* lift at a plate element (a flat box's centre, :mod:`.bodies`): the potential-flow
  normal force of a flat plate, ``-1/2 rho S K (u.n) |u_t|^2 / |u| n`` (n the plate's
  normal, u_t the flow's part in its plane: ``1/2 rho S K U^2 sin(alpha) cos^2(alpha)``
  at the angle of attack alpha, Polhamus' potential term), its slope K from the aspect
  ratio AR = span^2 / S across the in-plane flow by Helmbold's formula ``K = 2 pi AR /
  (2 + sqrt(AR^2 + 4))`` (or the element's own K); its cross-flow part (Polhamus'
  ``sin^2`` term) is the box's own strip drag above.

The sums over bodies run on the tree the way Pinocchio's world-convention CRBA does, so a
stage costs O(bodies), not O(bodies x depth): each body's force and added inertia are moved
to the world frame at the origin (``X^-T f`` and ``X^-T M_A X^-1``), summed over each
joint's subtree in one backward pass, and projected on that joint's world Jacobian columns:
``tau_c = S_c^T F_subtree`` and ``M_A[a, c] = S_a^T I_subtree(c) S_c`` for every column a
of c's joint and its ancestors.
"""

from __future__ import annotations

import math

import numpy as np

from ..._kernels import jit
from ...plants.kernels import RK_ACC, RK_EXTRA, RK_TORQUE, RK_V, RK_VS, rk4_stage

__all__ = ["JOINT_REVOLUTE", "JOINT_REVOLUTE_UNBOUNDED", "JOINT_PRISMATIC", "JOINT_FREEFLYER",
           "LINK_WIDTH", "ELEMENT_WIDTH", "PLATE_AREA", "PLATE_X", "PLATE_Y", "PLATE_A",
           "PLATE_B", "PLATE_SLOPE", "JOINT_WIDTH", "TABLE_WIDTH", "WORK_WIDTH",
           "ENV_WIDTH", "MODEL_S", "MODEL_V", "MODEL_A", "MODEL_F", "MODEL_IC", "MODEL_H",
           "MODEL_WIDTH", "pack", "placements", "water_stage", "water_aba_rk4_stage",
           "water_aba_rk4_finish", "aba_forward", "aba_forward_terms", "aba_solve",
           "aba_water_parts", "point_motion", "point_jacobian", "add_point_force",
           "world_point", "body_point"]

JOINT_REVOLUTE = 0
JOINT_REVOLUTE_UNBOUNDED = 1
JOINT_PRISMATIC = 2
JOINT_FREEFLYER = 3

#: Per-link floats: volume, centre (3), added mass 6x6 (row-major), all in the joint frame.
LINK_WIDTH = 40
#: Per-element floats: point (3), axis (3), c_n, c_a, c_s [m^2], c_lin [N s/m]; then a
#: plate's lift: area S [m^2] (0: no plate; the axis is then its normal), its in-plane
#: axes x_p (3) and y_p (3), its sides along them a, b [m], and its lift slope K [1/rad]
#: (negative: Helmbold's from the aspect ratio across the flow).
ELEMENT_WIDTH = 20
PLATE_AREA, PLATE_X, PLATE_Y, PLATE_A, PLATE_B, PLATE_SLOPE = 10, 11, 14, 17, 18, 19
#: Per-joint floats: joint placement rotation (9, row-major), translation (3), axis (3),
#: then the rigid body's mass, centre of mass (3) and rotational inertia about it (9, row-
#: major), all in the joint frame, and the joint's armature.
JOINT_WIDTH = 29
_MASS, _LEVER, _ICOM, _ARMATURE = 15, 16, 19, 28
#: Columns of the packed int table: joints (parent, kind, idx_q, idx_v, nv), then links
#: (joint, their row in the float table, first and end row of their drag elements, 0).
TABLE_WIDTH = 5

# Per-joint work row: world rotation (9, row-major), translation (3), spatial velocity (6)
# and bias acceleration (6) at the world origin, subtree forces (buoyancy, drag, added: 3 x 6)
# and subtree added inertia (36), all in the world frame at the origin.
_ROT, _POS, _VEL, _ACC, _FORCE, _INERTIA = 0, 9, 12, 18, 24, 42
# Then, for the articulated-body stage only: the joint's world motion subspace S (6), the
# velocity-product acceleration c (6), the articulated bias force (6), U = I^A S (6), D and
# u (2), the spatial acceleration (6).
_S, _C, _PA, _U, _D, _UU, _A = 78, 84, 90, 96, 102, 103, 104
WORK_WIDTH = 110
#: Per-joint row of a controller's model terms (``mass_and_bias`` of
#: :mod:`uwrctl_pin.sim.engine_kernels`): world rotation (9) and translation (3), as
#: :func:`placements` writes them, then the motion subspace S, the velocity V, the bias
#: acceleration A (gravity in it), the force F (6 each), the composite inertia IC (36, row-
#: major) and scratch (6). :func:`aba_forward_terms` fills S, V, A, F and IC.
MODEL_S, MODEL_V, MODEL_A, MODEL_F, MODEL_IC, MODEL_H = 12, 18, 24, 30, 36, 72
MODEL_WIDTH = 78
# env: rho, gravity (3), current (3), want_inertia, then scratch: the body's velocity nu,
# bias acceleration, current, gravity, the three forces and M_A nu (6 each, 3 for current
# and gravity), 54 for the world inertia's blocks, then the added-mass force without its
# bias-acceleration part (6). Indexed, never sliced: a slice in a compiled loop costs a
# reference count.
_NU, _AL, _UC, _GL, _FB, _FD, _FA, _H, _TMP, _FV = 8, 14, 20, 23, 26, 32, 38, 44, 50, 104
ENV_WIDTH = _FV + 6

_jit = jit  # the shared compile settings (uwrctl_pin._kernels)


@_jit
def _rodrigues(ax, ay, az, c, s, R):
    t = 1.0 - c
    R[0, 0] = c + ax * ax * t
    R[0, 1] = ax * ay * t - az * s
    R[0, 2] = ax * az * t + ay * s
    R[1, 0] = ay * ax * t + az * s
    R[1, 1] = c + ay * ay * t
    R[1, 2] = ay * az * t - ax * s
    R[2, 0] = az * ax * t - ay * s
    R[2, 1] = az * ay * t + ax * s
    R[2, 2] = c + az * az * t


@_jit
def _quaternion(x, y, z, w, R):
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - z * w)
    R[0, 2] = 2 * (x * z + y * w)
    R[1, 0] = 2 * (x * y + z * w)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - x * w)
    R[2, 0] = 2 * (x * z - y * w)
    R[2, 1] = 2 * (y * z + x * w)
    R[2, 2] = 1 - 2 * (x * x + y * y)


def pack(jinfo: np.ndarray, jconst: np.ndarray, links: np.ndarray, link_data: np.ndarray,
         elem_data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's two tables: ints (joints, then links) and floats (joints, links, elements).

    Args:
        jinfo: (nj, 5) per joint: parent, kind, idx_q, idx_v, nv.
        jconst: (nj, JOINT_WIDTH) per joint: placement rotation, translation, axis.
        links: (nl, 3) per link: joint, first and end index of its elements.
        link_data: (nl, LINK_WIDTH) per link: volume, centre, M_A.
        elem_data: (ne, ELEMENT_WIDTH) the drag elements, link by link.
    """
    nj, nl, ne = jinfo.shape[0], links.shape[0], elem_data.shape[0]
    tables = np.zeros((nj + nl, TABLE_WIDTH), dtype=np.int64)
    tables[:nj] = jinfo
    consts = np.zeros((nj + nl + ne, max(LINK_WIDTH, JOINT_WIDTH, ELEMENT_WIDTH)))
    consts[:nj, :JOINT_WIDTH] = jconst
    consts[nj:nj + nl, :LINK_WIDTH] = link_data
    consts[nj + nl:, :ELEMENT_WIDTH] = elem_data
    for li in range(nl):
        tables[nj + li, :4] = (links[li, 0], nj + li, nj + nl + links[li, 1],
                               nj + nl + links[li, 2])
    return tables, consts


@_jit
def placements(q, tables, consts, work):
    """World rotation and translation of every joint frame into ``work`` (see WORK_WIDTH).

    The joints are the first ``work.shape[0]`` rows of the tables (see :func:`pack`).
    """
    Rm = np.empty((3, 3))
    P = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            work[0, _ROT + 3 * a + b] = 1.0 if a == b else 0.0
        work[0, _POS + a] = 0.0
    for j in range(1, work.shape[0]):
        par, kind, iq = tables[j, 0], tables[j, 1], tables[j, 2]
        ax, ay, az = consts[j, 12], consts[j, 13], consts[j, 14]
        t0 = t1 = t2 = 0.0
        if kind == JOINT_REVOLUTE:
            _rodrigues(ax, ay, az, math.cos(q[iq]), math.sin(q[iq]), Rm)
        elif kind == JOINT_REVOLUTE_UNBOUNDED:
            _rodrigues(ax, ay, az, q[iq], q[iq + 1], Rm)
        elif kind == JOINT_PRISMATIC:
            for a in range(3):
                for b in range(3):
                    Rm[a, b] = 1.0 if a == b else 0.0
            t0, t1, t2 = ax * q[iq], ay * q[iq], az * q[iq]
        else:
            _quaternion(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6], Rm)
            t0, t1, t2 = q[iq], q[iq + 1], q[iq + 2]
        # oMj = oMparent * jointPlacement * jointMotion
        for a in range(3):
            r0 = work[par, _ROT + 3 * a]
            r1 = work[par, _ROT + 3 * a + 1]
            r2 = work[par, _ROT + 3 * a + 2]
            for b in range(3):
                P[a, b] = r0 * consts[j, b] + r1 * consts[j, 3 + b] + r2 * consts[j, 6 + b]
            work[j, _POS + a] = (work[par, _POS + a] + r0 * consts[j, 9] + r1 * consts[j, 10]
                                 + r2 * consts[j, 11] + P[a, 0] * t0 + P[a, 1] * t1
                                 + P[a, 2] * t2)
        for a in range(3):
            for b in range(3):
                work[j, _ROT + 3 * a + b] = (P[a, 0] * Rm[0, b] + P[a, 1] * Rm[1, b]
                                             + P[a, 2] * Rm[2, b])


@_jit
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_jit
def _propagate_motion(work, j, par, m0, m1, m2, m3, m4, m5):
    """Joint j's velocity and velocity-product acceleration from its parent's (world frame).

    With m = S_j qd_j the joint's own motion: V_j = V_par + m, c_j = V_j x m (motion cross
    (v, w) x (u, n) = (w x u + v x n, w x n)) into work[j, _C:], a_j = a_par + c_j.
    Returns c_j's three cross products (w x u, v x n, w x n).
    """
    vx, vy, vz = work[par, _VEL] + m0, work[par, _VEL + 1] + m1, work[par, _VEL + 2] + m2
    wx, wy, wz = work[par, _VEL + 3] + m3, work[par, _VEL + 4] + m4, work[par, _VEL + 5] + m5
    work[j, _VEL], work[j, _VEL + 1], work[j, _VEL + 2] = vx, vy, vz
    work[j, _VEL + 3], work[j, _VEL + 4], work[j, _VEL + 5] = wx, wy, wz
    c1 = _cross(wx, wy, wz, m0, m1, m2)
    c2 = _cross(vx, vy, vz, m3, m4, m5)
    c3 = _cross(wx, wy, wz, m3, m4, m5)
    for r in range(3):
        work[j, _C + r] = c1[r] + c2[r]
        work[j, _C + 3 + r] = c3[r]
        work[j, _ACC + r] = work[par, _ACC + r] + c1[r] + c2[r]
        work[j, _ACC + 3 + r] = work[par, _ACC + 3 + r] + c3[r]
    return c1, c2, c3


@_jit
def _to_local(work, j, src, env, dst):
    """env[dst:dst+6] = X_j^-1 work[j, src:src+6]: a world motion in joint j's frame."""
    ax, ay, az = work[j, src + 3], work[j, src + 4], work[j, src + 5]
    cx, cy, cz = _cross(ax, ay, az, work[j, _POS], work[j, _POS + 1], work[j, _POS + 2])
    lx, ly, lz = work[j, src] + cx, work[j, src + 1] + cy, work[j, src + 2] + cz
    for r in range(3):
        R0, R1, R2 = work[j, _ROT + r], work[j, _ROT + 3 + r], work[j, _ROT + 6 + r]
        env[dst + r] = R0 * lx + R1 * ly + R2 * lz
        env[dst + 3 + r] = R0 * ax + R1 * ay + R2 * az


@_jit
def _add_to_world(env, src, work, j, dst):
    """work[j, dst:dst+6] += X_j^-T env[src:src+6]: a joint-j-frame force in the world."""
    f0, f1, f2 = env[src], env[src + 1], env[src + 2]
    n0, n1, n2 = env[src + 3], env[src + 4], env[src + 5]
    for a in range(3):
        R0, R1, R2 = work[j, _ROT + 3 * a], work[j, _ROT + 3 * a + 1], work[j, _ROT + 3 * a + 2]
        env[_H + a] = R0 * f0 + R1 * f1 + R2 * f2
        env[_H + 3 + a] = R0 * n0 + R1 * n1 + R2 * n2
    fx, fy, fz = env[_H], env[_H + 1], env[_H + 2]
    cx, cy, cz = _cross(work[j, _POS], work[j, _POS + 1], work[j, _POS + 2], fx, fy, fz)
    work[j, dst] += fx
    work[j, dst + 1] += fy
    work[j, dst + 2] += fz
    work[j, dst + 3] += env[_H + 3] + cx
    work[j, dst + 4] += env[_H + 4] + cy
    work[j, dst + 5] += env[_H + 5] + cz


@_jit
def _rotate_block(work, j, consts, row, r0, c0, env, o):
    """env[o:o+9] = R B R^T, B the 3x3 block at (r0, c0) of M_A (float row ``row``)."""
    base = 4 + 6 * r0 + c0
    for k in range(3):  # env[o + 3k + b] = (B R^T)[k, b] first, then rotated from the left
        for b in range(3):
            env[o + 3 * k + b] = (consts[row, base + 6 * k] * work[j, _ROT + 3 * b]
                                  + consts[row, base + 6 * k + 1] * work[j, _ROT + 3 * b + 1]
                                  + consts[row, base + 6 * k + 2] * work[j, _ROT + 3 * b + 2])
    for b in range(3):
        x0, x1, x2 = env[o + b], env[o + 3 + b], env[o + 6 + b]
        for a in range(3):
            env[o + 3 * a + b] = (work[j, _ROT + 3 * a] * x0 + work[j, _ROT + 3 * a + 1] * x1
                                  + work[j, _ROT + 3 * a + 2] * x2)


@_jit
def _add_world_inertia(consts, row, work, j, env):
    """work[j, _INERTIA:] += X_j^-T M_A X_j^-1 (row-major), M_A at float row ``row``.

    With A, B, D the blocks of M_A rotated to the world (R . R^T) and T = [t]x:
    ``[[A, B - A T], [(B - A T)^T, D - T A T + T B + (T B)^T]]``.
    """
    A, B, D, P, N, Q = _TMP, _TMP + 9, _TMP + 18, _TMP + 27, _TMP + 36, _TMP + 45
    _rotate_block(work, j, consts, row, 0, 0, env, A)
    _rotate_block(work, j, consts, row, 0, 3, env, B)
    _rotate_block(work, j, consts, row, 3, 3, env, D)
    tx, ty, tz = work[j, _POS], work[j, _POS + 1], work[j, _POS + 2]
    for a in range(3):  # P = A T: row a of A crossed with t
        a0, a1, a2 = env[A + 3 * a], env[A + 3 * a + 1], env[A + 3 * a + 2]
        env[P + 3 * a] = a1 * tz - a2 * ty
        env[P + 3 * a + 1] = a2 * tx - a0 * tz
        env[P + 3 * a + 2] = a0 * ty - a1 * tx
    for b in range(6):  # N = T B, Q = T P: t crossed with their columns
        src, out = (B, N) if b < 3 else (P, Q)
        col = b % 3
        c0, c1, c2 = env[src + col], env[src + 3 + col], env[src + 6 + col]
        env[out + col] = ty * c2 - tz * c1
        env[out + 3 + col] = tz * c0 - tx * c2
        env[out + 6 + col] = tx * c1 - ty * c0
    o = _INERTIA
    for a in range(3):
        for b in range(3):
            top = env[B + 3 * a + b] - env[P + 3 * a + b]
            work[j, o + 6 * a + b] += env[A + 3 * a + b]
            work[j, o + 6 * a + 3 + b] += top
            work[j, o + 6 * (3 + b) + a] += top
            work[j, o + 6 * (3 + a) + 3 + b] += (env[D + 3 * a + b] - env[Q + 3 * a + b]
                                                 + env[N + 3 * a + b] + env[N + 3 * b + a])


@_jit
def _link_forces(work, j, consts, row, e_begin, e_end, env):
    """Buoyancy, drag and added-mass forces on a link (float row ``row``, joint j) into env."""
    _to_local(work, j, _VEL, env, _NU)
    _to_local(work, j, _ACC, env, _AL)
    for r in range(3):
        R0, R1, R2 = work[j, _ROT + r], work[j, _ROT + 3 + r], work[j, _ROT + 6 + r]
        env[_UC + r] = R0 * env[4] + R1 * env[5] + R2 * env[6]
        env[_GL + r] = R0 * env[1] + R1 * env[2] + R2 * env[3]
    rho = env[0]
    # Buoyancy -rho V g at the centre.
    vol = consts[row, 0]
    fbx, fby, fbz = -rho * vol * env[_GL], -rho * vol * env[_GL + 1], -rho * vol * env[_GL + 2]
    nbx, nby, nbz = _cross(consts[row, 1], consts[row, 2], consts[row, 3], fbx, fby, fbz)
    env[_FB], env[_FB + 1], env[_FB + 2] = fbx, fby, fbz
    env[_FB + 3], env[_FB + 4], env[_FB + 5] = nbx, nby, nbz
    # Added mass: f = M_A (a + (w x u_c, 0)) + nu_r x* (M_A nu_r); the fluid gives -f.
    wx, wy, wz = env[_NU + 3], env[_NU + 4], env[_NU + 5]
    # env[_FV] is f without its M_A a part (a the velocity-product acceleration), which the
    # articulated-body stage carries in the inertia instead.
    wcx, wcy, wcz = _cross(wx, wy, wz, env[_UC], env[_UC + 1], env[_UC + 2])
    env[_NU] -= env[_UC]
    env[_NU + 1] -= env[_UC + 1]
    env[_NU + 2] -= env[_UC + 2]
    for r in range(6):
        s1 = 0.0
        s2 = 0.0
        for c in range(6):
            m = consts[row, 4 + 6 * r + c]
            s1 += m * env[_AL + c]
            s2 += m * env[_NU + c]
        current = (consts[row, 4 + 6 * r] * wcx + consts[row, 5 + 6 * r] * wcy
                   + consts[row, 6 + 6 * r] * wcz)
        env[_FV + r] = -current
        env[_FA + r] = -s1 - current
        env[_H + r] = s2
    # nu x* h = (w x h_lin, w x h_ang + v x h_lin)
    c1 = _cross(wx, wy, wz, env[_H], env[_H + 1], env[_H + 2])
    c2 = _cross(wx, wy, wz, env[_H + 3], env[_H + 4], env[_H + 5])
    c3 = _cross(env[_NU], env[_NU + 1], env[_NU + 2], env[_H], env[_H + 1], env[_H + 2])
    for r in range(3):
        env[_FA + r] -= c1[r]
        env[_FA + 3 + r] -= c2[r] + c3[r]
        env[_FV + r] -= c1[r]
        env[_FV + 3 + r] -= c2[r] + c3[r]
    # Drag at the link's elements (they are stored contiguously, link by link).
    vx, vy, vz = env[_NU], env[_NU + 1], env[_NU + 2]  # already relative to the current
    half = 0.5 * rho
    f0 = f1 = f2 = m0 = m1 = m2 = 0.0
    for e in range(e_begin, e_end):
        px, py, pz = consts[e, 0], consts[e, 1], consts[e, 2]
        ex, ey, ez = consts[e, 3], consts[e, 4], consts[e, 5]
        cx, cy, cz = _cross(wx, wy, wz, px, py, pz)
        ux, uy, uz = vx + cx, vy + cy, vz + cz
        ua = ux * ex + uy * ey + uz * ez
        ax, ay, az = ua * ex, ua * ey, ua * ez
        nx, ny, nz = ux - ax, uy - ay, uz - az
        un = math.sqrt(nx * nx + ny * ny + nz * nz)
        us = math.sqrt(ux * ux + uy * uy + uz * uz)
        cn = half * consts[e, 6] * un
        ca = half * consts[e, 7] * abs(ua)
        cs = half * consts[e, 8] * us + consts[e, 9]
        Fx = -(cn * nx + ca * ax + cs * ux)
        Fy = -(cn * ny + ca * ay + cs * uy)
        Fz = -(cn * nz + ca * az + cs * uz)
        area = consts[e, PLATE_AREA]
        if area > 0.0 and un > 0.0:  # a plate: its normal force, along its normal (axis)
            tx = (nx * consts[e, PLATE_X] + ny * consts[e, PLATE_X + 1]
                  + nz * consts[e, PLATE_X + 2])
            ty = (nx * consts[e, PLATE_Y] + ny * consts[e, PLATE_Y + 1]
                  + nz * consts[e, PLATE_Y + 2])
            slope = consts[e, PLATE_SLOPE]
            if slope < 0.0:  # Helmbold's, across the flow's direction in the plane
                span = (consts[e, PLATE_A] * abs(ty) + consts[e, PLATE_B] * abs(tx)) / un
                aspect = span * span / area
                slope = 2.0 * math.pi * aspect / (2.0 + math.sqrt(aspect * aspect + 4.0))
            cl = half * area * slope * ua * un * un / us
            Fx -= cl * ex
            Fy -= cl * ey
            Fz -= cl * ez
        mx, my, mz = _cross(px, py, pz, Fx, Fy, Fz)
        f0 += Fx
        f1 += Fy
        f2 += Fz
        m0 += mx
        m1 += my
        m2 += mz
    env[_FD], env[_FD + 1], env[_FD + 2] = f0, f1, f2
    env[_FD + 3], env[_FD + 4], env[_FD + 5] = m0, m1, m2


@_jit
def water_stage(q, v, J, tables, consts, env, work, parts, M_added):
    """One stage of the water forces and the added inertia.

    Outputs: ``parts`` (4, nv): rows buoyancy, drag, added-mass velocity terms [N m] and
    their sum; ``M_added`` (nv, nv) the added joint-space inertia (when env[7] != 0).

    ``tables``, ``consts``: see :func:`pack`; ``env`` (ENV_WIDTH,) = [rho, g_x, g_y, g_z,
    u_x, u_y, u_z, want_inertia, scratch...]; ``work`` (nj, WORK_WIDTH) receives every
    joint frame's placement, velocity and bias acceleration and the subtree sums (see the
    module docstring).
    """
    nj = work.shape[0]
    placements(q, tables, consts, work)
    for r in range(_VEL, WORK_WIDTH):
        work[0, r] = 0.0
    for j in range(1, nj):
        par, iv, nvj = tables[j, 0], tables[j, 3], tables[j, 4]
        s0 = s1 = s2 = s3 = s4 = s5 = 0.0
        for k in range(iv, iv + nvj):
            vk = v[k]
            s0 += J[0, k] * vk
            s1 += J[1, k] * vk
            s2 += J[2, k] * vk
            s3 += J[3, k] * vk
            s4 += J[4, k] * vk
            s5 += J[5, k] * vk
        _propagate_motion(work, j, par, s0, s1, s2, s3, s4, s5)
        for r in range(_FORCE, _S):  # the subtree sums
            work[j, r] = 0.0
    want_inertia = env[7] != 0.0
    for li in range(nj, tables.shape[0]):
        j, row = tables[li, 0], tables[li, 1]
        _link_forces(work, j, consts, row, tables[li, 2], tables[li, 3], env)
        _add_to_world(env, _FB, work, j, _FORCE)
        _add_to_world(env, _FD, work, j, _FORCE + 6)
        _add_to_world(env, _FA, work, j, _FORCE + 12)
        if want_inertia:
            _add_world_inertia(consts, row, work, j, env)
    # Backward pass: project each subtree's sums on its joint's columns, then hand them up.
    if want_inertia:
        M_added[:, :] = 0.0
    F = _NU  # scratch for I_subtree S_c
    for j in range(nj - 1, 0, -1):
        par, iv, nvj = tables[j, 0], tables[j, 3], tables[j, 4]
        for c in range(iv, iv + nvj):
            for part in range(3):
                o = _FORCE + 6 * part
                acc = 0.0
                for r in range(6):
                    acc += J[r, c] * work[j, o + r]
                parts[part, c] = acc
            if want_inertia:
                for r in range(6):
                    acc = 0.0
                    for m in range(6):
                        acc += work[j, _INERTIA + 6 * r + m] * J[m, c]
                    env[F + r] = acc
                k = j
                while k > 0:
                    for a in range(tables[k, 3], tables[k, 3] + tables[k, 4]):
                        acc = 0.0
                        for r in range(6):
                            acc += J[r, a] * env[F + r]
                        M_added[a, c] = acc
                        M_added[c, a] = acc
                    k = tables[k, 0]
        if par > 0:
            last = WORK_WIDTH if want_inertia else _INERTIA
            for r in range(_FORCE, last):
                work[par, r] += work[j, r]
    for c in range(v.shape[0]):
        parts[3, c] = parts[0, c] + parts[1, c] + parts[2, c]
    return 0


@_jit
def _rigid_world_inertia(consts, j, work):
    """work[j, _INERTIA:] = joint j's rigid body inertia in the world frame at the origin.

    ``[[m 1, -m [c]x], [m [c]x, R I_c R^T - m [c]x [c]x]]`` with c the world centre of mass.
    """
    m = consts[j, _MASS]
    lx, ly, lz = consts[j, _LEVER], consts[j, _LEVER + 1], consts[j, _LEVER + 2]
    c = (work[j, _POS] + work[j, _ROT] * lx + work[j, _ROT + 1] * ly + work[j, _ROT + 2] * lz,
         work[j, _POS + 1] + work[j, _ROT + 3] * lx + work[j, _ROT + 4] * ly
         + work[j, _ROT + 5] * lz,
         work[j, _POS + 2] + work[j, _ROT + 6] * lx + work[j, _ROT + 7] * ly
         + work[j, _ROT + 8] * lz)
    o = _INERTIA
    for a in range(3):
        for b in range(3):
            # (R I_c R^T)[a, b]
            s = 0.0
            for k in range(3):
                rk = (consts[j, _ICOM + 3 * k] * work[j, _ROT + 3 * b]
                      + consts[j, _ICOM + 3 * k + 1] * work[j, _ROT + 3 * b + 1]
                      + consts[j, _ICOM + 3 * k + 2] * work[j, _ROT + 3 * b + 2])
                s += work[j, _ROT + 3 * a + k] * rk
            # -m [c]x [c]x = m (|c|^2 1 - c c^T)
            cc = m * ((c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) * (1.0 if a == b else 0.0)
                      - c[a] * c[b])
            work[j, o + 6 * (3 + a) + 3 + b] = s + cc
            work[j, o + 6 * a + b] = m if a == b else 0.0
    # m [c]x in the lower-left block, its transpose -m [c]x upper-right.
    for a in range(3):
        work[j, o + 6 * (3 + a) + a] = 0.0
        work[j, o + 6 * a + 3 + a] = 0.0
    work[j, o + 6 * 4 + 0], work[j, o + 6 * 5 + 0] = m * c[2], -m * c[1]
    work[j, o + 6 * 3 + 1], work[j, o + 6 * 5 + 1] = -m * c[2], m * c[0]
    work[j, o + 6 * 3 + 2], work[j, o + 6 * 4 + 2] = m * c[1], -m * c[0]
    for a in range(3):
        for b in range(3):
            work[j, o + 6 * a + 3 + b] = work[j, o + 6 * (3 + b) + a]
    # Gravity on the body: f = m g at c, as a world wrench at the origin (into _PA, negated
    # later with the other external forces).
    return c


@_jit
def aba_forward(v, config, tables, consts, env, work):
    """The articulated-body forward pass with the water (:func:`aba_forward_terms`, no terms)."""
    aba_forward_terms(v, config, tables, consts, env, work, work[:0])


@_jit
def aba_forward_terms(v, config, tables, consts, env, work, terms):
    """The articulated-body algorithm's forward pass with the water (world convention).

    Into ``work``: every joint's placement, motion subspace S (1-DoF joints), velocity V,
    velocity-product acceleration c = V x S qd, rigid-plus-added inertia ``I_i + M_A,i``
    (world frame at the origin) and bias force

    ``p_i = V_i x* I_i V_i - f_gravity + M_A,i (V_i x U) + V_r x* M_A,i V_r - f_buoyancy
    - f_drag`` (see :func:`water_aba_rk4_stage`).

    A free-flyer joint is allowed as the root (its parent the universe): its velocity is
    ``V = X v`` with X the joint's placement acting on motions (Pinocchio's free-flyer
    velocity is in the joint frame) and its c is 0. External forces on a body (contact)
    may then be subtracted from its bias force (:func:`add_point_force`) before
    :func:`aba_solve`.

    ``terms`` (njoints or 0 rows, MODEL_WIDTH): when it has rows, the pass also fills the
    S, V, A, F and IC of a controller whose model is this plant's rigid model (1-DoF joints,
    the same joint tables and gravity) at this state, with the arithmetic of
    ``mass_and_bias``'s own forward pass (the same bits), for its backward pass
    (:func:`uwrctl_pin.sim.engine_kernels.model_terms_backward`): the controller's
    kinematics are the plant's at the tick's first stage.
    """
    nj = work.shape[0]
    placements(config, tables, consts, work)
    for r in range(_VEL, WORK_WIDTH):
        work[0, r] = 0.0
    gx, gy, gz = env[1], env[2], env[3]
    with_terms = terms.shape[0] > 0
    wet = tables.shape[0] > nj  # some link carries water (else the force rows stay unused)
    if with_terms:
        for r in range(MODEL_S, MODEL_WIDTH):
            terms[0, r] = 0.0
        terms[0, MODEL_A], terms[0, MODEL_A + 1], terms[0, MODEL_A + 2] = -gx, -gy, -gz
    # Forward: motion subspace, velocity, c = V x S qd, rigid inertia and bias force.
    for j in range(1, nj):
        par, kind, iv = tables[j, 0], tables[j, 1], tables[j, 3]
        if kind == JOINT_FREEFLYER:
            # m = X v: (R u + t x R w, R w) with v = (u, w) in the joint frame.
            for r in range(3):
                env[_H + r] = (work[j, _ROT + 3 * r] * v[iv]
                               + work[j, _ROT + 3 * r + 1] * v[iv + 1]
                               + work[j, _ROT + 3 * r + 2] * v[iv + 2])
                env[_H + 3 + r] = (work[j, _ROT + 3 * r] * v[iv + 3]
                                   + work[j, _ROT + 3 * r + 1] * v[iv + 4]
                                   + work[j, _ROT + 3 * r + 2] * v[iv + 5])
            m3, m4, m5 = env[_H + 3], env[_H + 4], env[_H + 5]
            l0, l1, l2 = _cross(work[j, _POS], work[j, _POS + 1], work[j, _POS + 2],
                                m3, m4, m5)
            m0, m1, m2 = env[_H] + l0, env[_H + 1] + l1, env[_H + 2] + l2
        else:
            ax = (work[j, _ROT] * consts[j, 12] + work[j, _ROT + 1] * consts[j, 13]
                  + work[j, _ROT + 2] * consts[j, 14])
            ay = (work[j, _ROT + 3] * consts[j, 12] + work[j, _ROT + 4] * consts[j, 13]
                  + work[j, _ROT + 5] * consts[j, 14])
            az = (work[j, _ROT + 6] * consts[j, 12] + work[j, _ROT + 7] * consts[j, 13]
                  + work[j, _ROT + 8] * consts[j, 14])
            if kind == JOINT_PRISMATIC:
                s0, s1, s2, s3, s4, s5 = ax, ay, az, 0.0, 0.0, 0.0
            else:
                tx, ty, tz = work[j, _POS], work[j, _POS + 1], work[j, _POS + 2]
                l0, l1, l2 = _cross(tx, ty, tz, ax, ay, az)
                s0, s1, s2, s3, s4, s5 = l0, l1, l2, ax, ay, az
            work[j, _S], work[j, _S + 1], work[j, _S + 2] = s0, s1, s2
            work[j, _S + 3], work[j, _S + 4], work[j, _S + 5] = s3, s4, s5
            qd = v[iv]
            m0, m1, m2, m3, m4, m5 = s0 * qd, s1 * qd, s2 * qd, s3 * qd, s4 * qd, s5 * qd
        c1, c2, c3 = _propagate_motion(work, j, par, m0, m1, m2, m3, m4, m5)
        vx, vy, vz = work[j, _VEL], work[j, _VEL + 1], work[j, _VEL + 2]
        wx, wy, wz = work[j, _VEL + 3], work[j, _VEL + 4], work[j, _VEL + 5]
        if wet:
            for r in range(_FORCE, _INERTIA):
                work[j, r] = 0.0
        c = _rigid_world_inertia(consts, j, work)
        if with_terms:
            for r in range(6):
                terms[j, MODEL_S + r] = work[j, _S + r]
                terms[j, MODEL_V + r] = work[j, _VEL + r]
            for r in range(3):
                terms[j, MODEL_A + r] = terms[par, MODEL_A + r] + c1[r] + c2[r]
                terms[j, MODEL_A + 3 + r] = terms[par, MODEL_A + 3 + r] + c3[r]
            for r in range(36):
                terms[j, MODEL_IC + r] = work[j, _INERTIA + r]
        # p = V x* (I V) - (m g, c x m g)
        for r in range(6):
            acc = 0.0
            for k in range(6):
                acc += work[j, _INERTIA + 6 * r + k] * work[j, _VEL + k]
            env[_H + r] = acc
        h0, h1, h2, h3, h4, h5 = (env[_H], env[_H + 1], env[_H + 2], env[_H + 3],
                                  env[_H + 4], env[_H + 5])
        d1 = _cross(wx, wy, wz, h0, h1, h2)
        d2 = _cross(wx, wy, wz, h3, h4, h5)
        d3 = _cross(vx, vy, vz, h0, h1, h2)
        if with_terms:  # F = I A + V x* I V
            for r in range(6):
                fa = 0.0
                for k in range(6):
                    fa += terms[j, MODEL_IC + 6 * r + k] * terms[j, MODEL_A + k]
                terms[j, MODEL_F + r] = fa
            for r in range(3):
                terms[j, MODEL_F + r] += d1[r]
                terms[j, MODEL_F + 3 + r] += d2[r] + d3[r]
        m = consts[j, _MASS]
        fg0, fg1, fg2 = m * gx, m * gy, m * gz
        n0, n1, n2 = _cross(c[0], c[1], c[2], fg0, fg1, fg2)
        work[j, _PA] = d1[0] - fg0
        work[j, _PA + 1] = d1[1] - fg1
        work[j, _PA + 2] = d1[2] - fg2
        work[j, _PA + 3] = d2[0] + d3[0] - n0
        work[j, _PA + 4] = d2[1] + d3[1] - n1
        work[j, _PA + 5] = d2[2] + d3[2] - n2
    # The water on each link: buoyancy, drag and the added mass's velocity terms as
    # external forces (subtracted from the bias force), its inertia into the body's.
    for li in range(nj, tables.shape[0]):
        j, row = tables[li, 0], tables[li, 1]
        if j == 0:
            continue
        _link_forces(work, j, consts, row, tables[li, 2], tables[li, 3], env)
        for part, src in ((0, _FB), (1, _FD), (2, _FA)):
            _add_to_world(env, src, work, j, _FORCE + 6 * part)
        for r in range(6):
            env[_FV + r] = -env[_FV + r]
        _add_to_world(env, _FV, work, j, _PA)
        _add_world_inertia(consts, row, work, j, env)
    if not wet:
        return
    for j in range(1, nj):
        for r in range(6):
            work[j, _PA + r] -= work[j, _FORCE + r] + work[j, _FORCE + 6 + r]


@_jit
def point_motion(work, j, r0, r1, r2, out):
    """World position and velocity of the point r (joint j's frame) after :func:`aba_forward`.

    ``out[0:3]`` = p = R_j r + t_j, ``out[3:6]`` = v_o + omega x p, (v_o, omega) the body's
    world velocity at the origin. Returns omega.
    """
    for a in range(3):
        out[a] = (work[j, _POS + a] + work[j, _ROT + 3 * a] * r0
                  + work[j, _ROT + 3 * a + 1] * r1 + work[j, _ROT + 3 * a + 2] * r2)
    cx, cy, cz = _cross(work[j, _VEL + 3], work[j, _VEL + 4], work[j, _VEL + 5],
                        out[0], out[1], out[2])
    out[3] = work[j, _VEL] + cx
    out[4] = work[j, _VEL + 1] + cy
    out[5] = work[j, _VEL + 2] + cz
    return work[j, _VEL + 3], work[j, _VEL + 4], work[j, _VEL + 5]


@_jit
def world_point(work, j, r0, r1, r2):
    """The world position of the point r of joint j's frame: :func:`point_motion`'s p."""
    x = (work[j, _POS] + work[j, _ROT] * r0 + work[j, _ROT + 1] * r1
         + work[j, _ROT + 2] * r2)
    y = (work[j, _POS + 1] + work[j, _ROT + 3] * r0 + work[j, _ROT + 4] * r1
         + work[j, _ROT + 5] * r2)
    z = (work[j, _POS + 2] + work[j, _ROT + 6] * r0 + work[j, _ROT + 7] * r1
         + work[j, _ROT + 8] * r2)
    return x, y, z


@_jit
def body_point(work, j, p0, p1, p2, out):
    """``out[0:3]`` = the world point p in joint j's frame, ``R_j^T (p - t_j)``."""
    d0, d1, d2 = p0 - work[j, _POS], p1 - work[j, _POS + 1], p2 - work[j, _POS + 2]
    for a in range(3):
        out[a] = work[j, _ROT + a] * d0 + work[j, _ROT + 3 + a] * d1 + work[j, _ROT + 6 + a] * d2


@_jit
def point_jacobian(work, tables, j, p0, p1, p2, J):
    """J (6, nv) of the world point p on joint j's body after :func:`aba_forward`.

    Pinocchio's ``getFrameJacobian`` in ``LOCAL_WORLD_ALIGNED`` from the world-frame joint
    Jacobian: for j and each of its ancestors k, the column ``(S_lin - p x S_ang, S_ang)``
    of its motion subspace S_k (world frame at the origin); zero elsewhere. Joints of one
    degree of freedom (a fixed-base tree).
    """
    for r in range(6):
        for c in range(J.shape[1]):
            J[r, c] = 0.0
    k = j
    while k > 0:
        iv = tables[k, 3]
        a0, a1, a2 = work[k, _S + 3], work[k, _S + 4], work[k, _S + 5]
        c0, c1, c2 = _cross(p0, p1, p2, a0, a1, a2)
        J[0, iv] = work[k, _S] - c0
        J[1, iv] = work[k, _S + 1] - c1
        J[2, iv] = work[k, _S + 2] - c2
        J[3, iv], J[4, iv], J[5, iv] = a0, a1, a2
        k = tables[k, 0]


@_jit
def add_point_force(work, j, p0, p1, p2, f0, f1, f2):
    """An external world force f at the world point p on joint j's body (after the forward pass).

    The bias force loses the wrench ``(f, p x f)`` at the world origin.
    """
    n0, n1, n2 = _cross(p0, p1, p2, f0, f1, f2)
    work[j, _PA] -= f0
    work[j, _PA + 1] -= f1
    work[j, _PA + 2] -= f2
    work[j, _PA + 3] -= n0
    work[j, _PA + 4] -= n1
    work[j, _PA + 5] -= n2


@_jit
def _root_acceleration(work, j, tau, iv, consts):
    """A free-flyer root's world acceleration a = (I^A)^-1 (X^-T tau - p^A), into work[j, _A].

    Cholesky of the 6 x 6 articulated inertia in place (not needed after this), the right-
    hand side in the joint's unused U row.
    """
    # X^-T tau: the joint-frame wrench (f, n) to the world at the origin.
    for a in range(3):
        f = 0.0
        n = 0.0
        for b in range(3):
            f += work[j, _ROT + 3 * a + b] * tau[iv + b]
            n += work[j, _ROT + 3 * a + b] * tau[iv + 3 + b]
        work[j, _U + a] = f
        work[j, _U + 3 + a] = n
    cx, cy, cz = _cross(work[j, _POS], work[j, _POS + 1], work[j, _POS + 2],
                        work[j, _U], work[j, _U + 1], work[j, _U + 2])
    work[j, _U + 3] += cx
    work[j, _U + 4] += cy
    work[j, _U + 5] += cz
    for r in range(6):
        work[j, _U + r] -= work[j, _PA + r]
    o = _INERTIA
    for a in range(6):
        for b in range(a + 1):
            s = work[j, o + 6 * a + b]
            for k in range(b):
                s -= work[j, o + 6 * a + k] * work[j, o + 6 * b + k]
            if a == b:
                if not s > 0.0:
                    for r in range(6):
                        work[j, _A + r] = math.nan
                    return
                work[j, o + 6 * a + a] = math.sqrt(s)
            else:
                work[j, o + 6 * a + b] = s / work[j, o + 6 * b + b]
    for a in range(6):
        s = work[j, _U + a]
        for k in range(a):
            s -= work[j, o + 6 * a + k] * work[j, _A + k]
        work[j, _A + a] = s / work[j, o + 6 * a + a]
    for a in range(5, -1, -1):
        s = work[j, _A + a]
        for k in range(a + 1, 6):
            s -= work[j, o + 6 * k + a] * work[j, _A + k]
        work[j, _A + a] = s / work[j, o + 6 * a + a]


@_jit
def aba_solve(tau, tables, consts, work, qdd):
    """The articulated-body algorithm's backward and acceleration passes after the forward one.

    ``tau`` (nv) the generalized force (a free-flyer root's six entries a wrench in its
    joint frame, as Pinocchio's); ``qdd`` (nv) receives the accelerations (Pinocchio's:
    a free-flyer's is the derivative of its joint-frame velocity, ``X^-1 a``). ``qdd`` may
    be ``tau`` itself: every torque is read before any acceleration is written.
    """
    nj = work.shape[0]
    # Backward: articulated inertias and bias forces, handed to the parent (world frame).
    for j in range(nj - 1, 0, -1):
        par, iv = tables[j, 0], tables[j, 3]
        if tables[j, 1] == JOINT_FREEFLYER:  # the root: solved in the forward pass
            continue
        for r in range(6):
            acc = 0.0
            for k in range(6):
                acc += work[j, _INERTIA + 6 * r + k] * work[j, _S + k]
            work[j, _U + r] = acc
        D = consts[j, _ARMATURE]
        sp = 0.0
        for r in range(6):
            D += work[j, _S + r] * work[j, _U + r]
            sp += work[j, _S + r] * work[j, _PA + r]
        u = tau[iv] - sp
        work[j, _D] = D
        work[j, _UU] = u
        if par > 0:
            ud = u / D
            for r in range(6):
                Ur = work[j, _U + r] / D
                acc = 0.0
                for k in range(6):
                    ia = work[j, _INERTIA + 6 * r + k] - Ur * work[j, _U + k]
                    work[par, _INERTIA + 6 * r + k] += ia
                    acc += ia * work[j, _C + k]
                work[par, _PA + r] += work[j, _PA + r] + acc + work[j, _U + r] * ud
    # Forward: accelerations.
    for j in range(1, nj):
        par, iv = tables[j, 0], tables[j, 3]
        if tables[j, 1] == JOINT_FREEFLYER:
            _root_acceleration(work, j, tau, iv, consts)
            # qdd = X^-1 a (c = 0 at the root)
            ax, ay, az = work[j, _A + 3], work[j, _A + 4], work[j, _A + 5]
            cx, cy, cz = _cross(ax, ay, az, work[j, _POS], work[j, _POS + 1],
                                work[j, _POS + 2])
            lx, ly, lz = work[j, _A] + cx, work[j, _A + 1] + cy, work[j, _A + 2] + cz
            for r in range(3):
                R0, R1, R2 = work[j, _ROT + r], work[j, _ROT + 3 + r], work[j, _ROT + 6 + r]
                qdd[iv + r] = R0 * lx + R1 * ly + R2 * lz
                qdd[iv + 3 + r] = R0 * ax + R1 * ay + R2 * az
            continue
        ua = 0.0
        for r in range(6):
            a = work[par, _A + r] + work[j, _C + r]
            work[j, _A + r] = a
            ua += work[j, _U + r] * a
        x = (work[j, _UU] - ua) / work[j, _D]
        qdd[iv] = x
        for r in range(6):
            work[j, _A + r] += work[j, _S + r] * x


@_jit
def aba_water_parts(tables, work, parts):
    """Generalized buoyancy, drag and added-mass velocity terms (as :func:`water_stage`).

    From the per-body world forces :func:`aba_forward` left in ``work``: each joint's
    subtree sum projected on its motion subspace (a free-flyer's ``X^T F``: the wrench in
    its joint frame). Consumes the subtree sums. Without water on any link they are all 0.
    """
    nj = work.shape[0]
    if tables.shape[0] == nj:  # no link carries water: the forward pass left no sums
        for part in range(4):
            for c in range(parts.shape[1]):
                parts[part, c] = 0.0
        return
    for j in range(nj - 1, 0, -1):
        par, iv = tables[j, 0], tables[j, 3]
        for part in range(3):
            o = _FORCE + 6 * part
            if tables[j, 1] == JOINT_FREEFLYER:
                fx, fy, fz = work[j, o], work[j, o + 1], work[j, o + 2]
                cx, cy, cz = _cross(work[j, _POS], work[j, _POS + 1], work[j, _POS + 2],
                                    fx, fy, fz)
                nx, ny, nz = work[j, o + 3] - cx, work[j, o + 4] - cy, work[j, o + 5] - cz
                for r in range(3):
                    R0, R1, R2 = (work[j, _ROT + r], work[j, _ROT + 3 + r],
                                  work[j, _ROT + 6 + r])
                    parts[part, iv + r] = R0 * fx + R1 * fy + R2 * fz
                    parts[part, iv + 3 + r] = R0 * nx + R1 * ny + R2 * nz
            else:
                acc = 0.0
                for r in range(6):
                    acc += work[j, _S + r] * work[j, o + r]
                parts[part, iv] = acc
        if par > 0:
            for r in range(_FORCE, _INERTIA):
                work[par, r] += work[j, r]
    for c in range(parts.shape[1]):
        parts[3, c] = parts[0, c] + parts[1, c] + parts[2, c]


@_jit
def water_aba_rk4_stage(i, h, rk, config, tables, consts, env, work, parts):
    """RK4 stage i of a plant whose only effect is the water: the articulated-body algorithm.

    Pinocchio's ABA takes rigid-body inertias only (10 parameters); added mass is a general
    symmetric 6 x 6 (a cylinder's has no axial term), so this stage runs the same recursion
    in the world convention (Featherstone; Pinocchio's ``aba`` with ``Convention.WORLD``)
    with each body's inertia ``I_i + M_A,i`` in the world frame at the origin and the
    water's other terms in the bias force:

    ``p_i = V_i x* I_i V_i - f_gravity + M_A,i (V_i x U) + V_r x* M_A,i V_r - f_buoyancy
    - f_drag`` with ``U = (u_c, 0)`` the current and ``V_r = V_i - U``,

    which is Fossen's ``M_A nu_r_dot + C_A(nu_r) nu_r`` written with spatial vectors. One
    degree of freedom per joint (revolute, continuous, prismatic); the rows of ``rk`` are
    those of :mod:`uwrctl_pin.plants.kernels`, the joint torque their RK_TORQUE plus RK_EXTRA
    (the plant's other effects). At stage 3 it also writes the generalized
    buoyancy, drag and added-mass velocity terms into ``parts`` (as :func:`water_stage`).
    Checked against Pinocchio's ``aba`` without water and its ``crba`` and
    ``nonLinearEffects`` plus :func:`water_stage` with water (``tests/test_water_speed.py``).
    The passes are :func:`aba_forward` and :func:`aba_solve` (which the whole-robot plant
    runs with a free-flyer root and contact forces in between).
    """
    v = rk[RK_V] if i == 0 else rk[RK_VS]
    aba_forward(v, config, tables, consts, env, work)
    return water_aba_rk4_finish(i, h, rk, tables, consts, work, parts)


@_jit
def water_aba_rk4_finish(i, h, rk, tables, consts, work, parts):
    """:func:`water_aba_rk4_stage` after its forward pass (done by the caller, e.g. with terms)."""
    qdd = rk[RK_ACC]
    for c in range(qdd.shape[0]):
        qdd[c] = rk[RK_TORQUE, c] + rk[RK_EXTRA, c]  # the other effects' force in EXTRA
    aba_solve(qdd, tables, consts, work, qdd)
    if i == 3:
        aba_water_parts(tables, work, parts)
    return rk4_stage(i, qdd, rk, h)
