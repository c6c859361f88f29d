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
  split along the element's axis.

Generalized forces are ``J_i^T f_i`` with the body Jacobian in its joint frame.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["JOINT_REVOLUTE", "JOINT_REVOLUTE_UNBOUNDED", "JOINT_PRISMATIC", "JOINT_FREEFLYER",
           "LINK_WIDTH", "ELEMENT_WIDTH", "water_stage"]

JOINT_REVOLUTE = 0
JOINT_REVOLUTE_UNBOUNDED = 1
JOINT_PRISMATIC = 2
JOINT_FREEFLYER = 3

#: Per-link floats: volume, centre (3), added mass 6x6 (row-major), all in the joint frame.
LINK_WIDTH = 40
#: Per-element floats: point (3), axis (3), c_n, c_a, c_s [m^2], c_lin [N s/m].
ELEMENT_WIDTH = 10

_jit = njit(cache=True, nogil=True)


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


@_jit
def placements(q, jinfo, jconst, oR, ot):
    """World rotation oR (nj, 3, 3) and translation ot (nj, 3) of every joint frame."""
    Rm = np.empty((3, 3))
    P = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            oR[0, a, b] = 1.0 if a == b else 0.0
        ot[0, a] = 0.0
    for j in range(1, jinfo.shape[0]):
        par, kind, iq = jinfo[j, 0], jinfo[j, 1], jinfo[j, 2]
        c = jconst[j]
        ax, ay, az = c[12], c[13], c[14]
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
            for b in range(3):
                P[a, b] = (oR[par, a, 0] * c[b] + oR[par, a, 1] * c[3 + b]
                           + oR[par, a, 2] * c[6 + b])
            ot[j, a] = (ot[par, a] + oR[par, a, 0] * c[9] + oR[par, a, 1] * c[10]
                        + oR[par, a, 2] * c[11] + P[a, 0] * t0 + P[a, 1] * t1 + P[a, 2] * t2)
        for a in range(3):
            for b in range(3):
                oR[j, a, b] = P[a, 0] * Rm[0, b] + P[a, 1] * Rm[1, b] + P[a, 2] * Rm[2, b]


@_jit
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_jit
def water_stage(q, v, J, jinfo, jconst, ltab, link_data, elem_data, env, oR, ot, V, A, Jl,
                parts, M_added):
    """One stage of the water forces and the added inertia.

    Outputs: ``parts`` (5, nv): rows buoyancy, drag, added-mass velocity terms [N m], their
    sum, and a scratch row; ``M_added`` (nv, nv) the added joint-space inertia (when
    env[7] != 0).

    ``env`` = [rho, g_x, g_y, g_z, u_x, u_y, u_z, want_inertia]; ``ltab`` (nl, 4 + nv) per
    link: joint, first element, end of its elements, number of velocity columns moving
    it, then those columns. ``V`` and ``A`` (nj, 6) receive the
    world-frame spatial velocity and bias acceleration of every joint frame.
    """
    nj = jinfo.shape[0]
    nv = v.shape[0]
    placements(q, jinfo, jconst, oR, ot)
    V[0] = 0.0
    A[0] = 0.0
    for j in range(1, nj):
        par, iv, nvj = jinfo[j, 0], jinfo[j, 3], jinfo[j, 4]
        sv = parts[4]
        sv[:6] = 0.0
        for k in range(nvj):
            for r in range(6):
                sv[r] += J[r, iv + k] * v[iv + k]
        for r in range(6):
            V[j, r] = V[par, r] + sv[r]
        # a_j = a_par + V_j x (S_j v_j), motion cross (v, w) x (u, n) = (w x u + v x n, w x n)
        vx, vy, vz, wx, wy, wz = V[j, 0], V[j, 1], V[j, 2], V[j, 3], V[j, 4], V[j, 5]
        c1 = _cross(wx, wy, wz, sv[0], sv[1], sv[2])
        c2 = _cross(vx, vy, vz, sv[3], sv[4], sv[5])
        c3 = _cross(wx, wy, wz, sv[3], sv[4], sv[5])
        A[j, 0] = A[par, 0] + c1[0] + c2[0]
        A[j, 1] = A[par, 1] + c1[1] + c2[1]
        A[j, 2] = A[par, 2] + c1[2] + c2[2]
        A[j, 3] = A[par, 3] + c3[0]
        A[j, 4] = A[par, 4] + c3[1]
        A[j, 5] = A[par, 5] + c3[2]
    want_inertia = env[7] != 0.0
    parts[:4] = 0.0
    if want_inertia:
        M_added[:] = 0.0
    rho = env[0]
    gw = env[1:4]
    uw = env[4:7]
    nl = ltab.shape[0]
    scratch = env[8:]
    nu = scratch[0:6]
    al = scratch[6:12]
    ucl = scratch[12:15]
    gl = scratch[15:18]
    f_b = scratch[18:24]
    f_d = scratch[24:30]
    f_a = scratch[30:36]
    h = scratch[36:42]
    for li in range(nl):
        j = ltab[li, 0]
        R = oR[j]
        t = ot[j]
        # Local (joint-frame) Jacobian columns of every supporting joint: X J_world.
        Jl[:, :] = 0.0
        k = j
        while k > 0:
            iv, nvk = jinfo[k, 3], jinfo[k, 4]
            for c in range(iv, iv + nvk):
                lx, ly, lz = J[0, c], J[1, c], J[2, c]
                ax, ay, az = J[3, c], J[4, c], J[5, c]
                cx, cy, cz = _cross(ax, ay, az, t[0], t[1], t[2])
                lx, ly, lz = lx + cx, ly + cy, lz + cz
                for r in range(3):
                    Jl[r, c] = R[0, r] * lx + R[1, r] * ly + R[2, r] * lz
                    Jl[3 + r, c] = R[0, r] * ax + R[1, r] * ay + R[2, r] * az
            k = jinfo[k, 0]
        # Local velocity, bias acceleration, current and gravity.
        for src, dst in ((V, nu), (A, al)):
            lx, ly, lz = src[j, 0], src[j, 1], src[j, 2]
            ax, ay, az = src[j, 3], src[j, 4], src[j, 5]
            cx, cy, cz = _cross(ax, ay, az, t[0], t[1], t[2])
            lx, ly, lz = lx + cx, ly + cy, lz + cz
            for r in range(3):
                dst[r] = R[0, r] * lx + R[1, r] * ly + R[2, r] * lz
                dst[3 + r] = R[0, r] * ax + R[1, r] * ay + R[2, r] * az
        for r in range(3):
            ucl[r] = R[0, r] * uw[0] + R[1, r] * uw[1] + R[2, r] * uw[2]
            gl[r] = R[0, r] * gw[0] + R[1, r] * gw[1] + R[2, r] * gw[2]
        d = link_data[li]
        # Buoyancy -rho V g at the centre d[1:4].
        fbx, fby, fbz = -rho * d[0] * gl[0], -rho * d[0] * gl[1], -rho * d[0] * gl[2]
        nbx, nby, nbz = _cross(d[1], d[2], d[3], fbx, fby, fbz)
        f_b[0], f_b[1], f_b[2], f_b[3], f_b[4], f_b[5] = fbx, fby, fbz, nbx, nby, nbz
        # Added mass: f = M_A (a + (w x u_c, 0)) + nu_r x* (M_A nu_r); the fluid gives -f.
        wcx, wcy, wcz = _cross(nu[3], nu[4], nu[5], ucl[0], ucl[1], ucl[2])
        al[0] += wcx
        al[1] += wcy
        al[2] += wcz
        nu[0] -= ucl[0]
        nu[1] -= ucl[1]
        nu[2] -= ucl[2]
        for r in range(6):
            s1 = 0.0
            s2 = 0.0
            for c in range(6):
                m = d[4 + 6 * r + c]
                s1 += m * al[c]
                s2 += m * nu[c]
            f_a[r] = -s1
            h[r] = s2
        # nu x* h = (w x h_lin, w x h_ang + v x h_lin)
        c1 = _cross(nu[3], nu[4], nu[5], h[0], h[1], h[2])
        c2 = _cross(nu[3], nu[4], nu[5], h[3], h[4], h[5])
        c3 = _cross(nu[0], nu[1], nu[2], h[0], h[1], h[2])
        f_a[0] -= c1[0]
        f_a[1] -= c1[1]
        f_a[2] -= c1[2]
        f_a[3] -= c2[0] + c3[0]
        f_a[4] -= c2[1] + c3[1]
        f_a[5] -= c2[2] + c3[2]
        # Drag at the link's elements (they are stored contiguously, link by link).
        f_d[:] = 0.0
        for e0 in range(ltab[li, 1], ltab[li, 2]):
            ed = elem_data[e0]
            px, py, pz = ed[0], ed[1], ed[2]
            wx, wy, wz = _cross(nu[3], nu[4], nu[5], px, py, pz)
            ux, uy, uz = nu[0] + wx, nu[1] + wy, nu[2] + wz  # nu[0:3] is already relative
            ua = ux * ed[3] + uy * ed[4] + uz * ed[5]
            ax, ay, az = ua * ed[3], ua * ed[4], ua * ed[5]
            nx, ny, nz = ux - ax, uy - ay, uz - az
            un = math.sqrt(nx * nx + ny * ny + nz * nz)
            us = math.sqrt(ux * ux + uy * uy + uz * uz)
            half = 0.5 * rho
            cn = half * ed[6] * un
            ca = half * ed[7] * abs(ua)
            cs = half * ed[8] * us + ed[9]
            Fx = -(cn * nx + ca * ax + cs * ux)
            Fy = -(cn * ny + ca * ay + cs * uy)
            Fz = -(cn * nz + ca * az + cs * uz)
            mx, my, mz = _cross(px, py, pz, Fx, Fy, Fz)
            f_d[0] += Fx
            f_d[1] += Fy
            f_d[2] += Fz
            f_d[3] += mx
            f_d[4] += my
            f_d[5] += mz
        # Generalized forces J^T f and the added inertia J^T M_A J.
        k = j
        while k > 0:
            iv, nvk = jinfo[k, 3], jinfo[k, 4]
            for c in range(iv, iv + nvk):
                sb = 0.0
                sd = 0.0
                sa = 0.0
                for r in range(6):
                    sb += Jl[r, c] * f_b[r]
                    sd += Jl[r, c] * f_d[r]
                    sa += Jl[r, c] * f_a[r]
                parts[0, c] += sb
                parts[1, c] += sd
                parts[2, c] += sa
            k = jinfo[k, 0]
        if want_inertia:
            ns = ltab[li, 3]
            for ci in range(ns):
                c = ltab[li, 4 + ci]
                for r in range(6):
                    s = 0.0
                    for m in range(6):
                        s += d[4 + 6 * r + m] * Jl[m, c]
                    if s != 0.0:  # lower triangle only; mirrored below
                        for ci2 in range(ci, ns):
                            c2_ = ltab[li, 4 + ci2]
                            M_added[c2_, c] += Jl[r, c2_] * s
    if want_inertia:
        for c in range(nv):
            for c2_ in range(c + 1, nv):
                M_added[c, c2_] = M_added[c2_, c]
    for c in range(nv):
        parts[3, c] = parts[0, c] + parts[1, c] + parts[2, c]
    return 0
