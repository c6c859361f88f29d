"""The whole robot's compiled step (numba): free-flyer ABA with water and terrain contact.

One call advances the robot by a control tick (``substeps`` RK4 steps of four stages).
Each stage is:

1. :func:`~uwrctl_pin.effects.water.kernel.aba_forward`: placements, velocities, each body's
   rigid inertia plus added mass ``I_i + M_A,i`` and its bias force with gravity,
   buoyancy, drag and the added mass's velocity terms relative to the current, on a tree
   whose root is a free-flyer (Pinocchio's ``q = (x, y, z, qx, qy, qz, qw, joints)``,
   ``v = (v_base, omega_base, joints)``, base velocities in the base frame);
2. the contact of every foot point with the terrain: the point's world position and
   velocity, the terrain's height and normal below it
   (:func:`~uwrctl_pin.effects.terrain.heightfield_lookup`), the Hunt-Crossley force and
   the friction law of :func:`~uwrctl_pin.effects.contact.contact_force` against the local
   tangent plane (anchored: each foot's anchor, in the per-contact scratch, is updated at
   the first stage of every RK4 step and held over its other stages; its material point,
   a point of the foot body, follows the body so that a rolling foot sphere does not pull
   on it), subtracted from the foot body's bias force;
3. :func:`~uwrctl_pin.effects.water.kernel.aba_solve`: the articulated-body backward pass and
   the accelerations (the free-flyer's from its 6 x 6 articulated inertia).

The configuration integrates on the manifold: RK4 in the Munthe-Kaas form (RKMK4) on
SE(3) x R^n, ``q_s = q (+) xi_s`` with Pinocchio's ``integrate`` (the free-flyer's
``M exp6(xi)``, the joints' sums), the stage slopes ``k_s = dexp^-1_{-xi_s}(v_s) =
v_s + 1/2 ad_xi v_s + 1/12 ad_xi^2 v_s`` on the free-flyer's six coordinates (plain ``v_s``
on the others), and ``q <- q (+) h/6 (k_1 + 2 k_2 + 2 k_3 + k_4)``: fourth order on the
group, the quaternion renormalised by construction.
"""

from __future__ import annotations

import math

import numpy as np

from .._kernels import jit
from ..effects.contact import ANCHOR_SET, ANCHOR_WIDTH, contact_force
from ..effects.terrain import heightfield_lookup
from ..effects.water.kernel import (
    JOINT_FREEFLYER,
    JOINT_REVOLUTE_UNBOUNDED,
    aba_forward,
    aba_solve,
    aba_water_parts,
    add_point_force,
    body_point,
    point_motion,
    world_point,
)

__all__ = ["CONTACT_OUT_WIDTH", "CONTACT_SCRATCH_WIDTH", "SCRATCH_ANCHOR",
           "SCRATCH_BODY_POINT", "SCRATCH_MATERIAL", "STEP_ROWS", "integrate",
           "dexp_inverse", "robot_dynamics", "stage_dynamics", "robot_step", "step_scratch",
           "DIVERGED_SPEED"]

#: Per-contact output row: force (3) [N, world], normal force, penetration [m], slip speed
#: [m/s], position (3) [m], normal (3).
CONTACT_OUT_WIDTH = 12
#: Per-contact scratch: position, velocity, normal, ground velocity (0), force (3 each),
#: then the contact's state: its anchor (ANCHOR_WIDTH: :func:`~uwrctl_pin.effects.contact.
#: contact_force`), the anchor's material point in the foot joint's frame (3) and that
#: point in the world at the stage (3). Zero at a reset: every anchor released.
CONTACT_SCRATCH_WIDTH = 15 + ANCHOR_WIDTH + 6
SCRATCH_ANCHOR = 15
SCRATCH_BODY_POINT = SCRATCH_ANCHOR + ANCHOR_WIDTH
SCRATCH_MATERIAL = SCRATCH_BODY_POINT + 3
#: Rows of the step's scratch (STEP_ROWS, nq): stage q, stage v, xi, the sums of the
#: slopes k and of the accelerations, the acceleration, the slope.
STEP_ROWS = 7
_QS, _VS, _XI, _KSUM, _ASUM, _ACC, _K = 0, 1, 2, 3, 4, 5, 6

_jit = jit  # the shared compile settings (uwrctl_pin._kernels)

#: A step whose speed (any joint's or the body's, m/s or rad/s) passes this has diverged:
#: no robot moves at a thousand km/s, and a state there is on its way to infinity (a
#: 1e6 m/s current drives the crab's first step to 1e58 m while still finite).
DIVERGED_SPEED = 1.0e6


@_jit
def integrate(q, dv, tables, nj, out):  # pragma: no cover - numba
    """``out = q (+) dv``, Pinocchio's ``integrate`` (``out`` may not be ``q``).

    Revolute and prismatic: ``q + dv``; continuous: (cos, sin) rotated by dv; free-flyer:
    ``M exp6(dv)`` with the translation and quaternion (x, y, z, w) of M.
    """
    for j in range(1, nj):
        kind, iq, iv = tables[j, 1], tables[j, 2], tables[j, 3]
        if kind == JOINT_FREEFLYER:
            nu0, nu1, nu2 = dv[iv], dv[iv + 1], dv[iv + 2]
            w0, w1, w2 = dv[iv + 3], dv[iv + 4], dv[iv + 5]
            th2 = w0 * w0 + w1 * w1 + w2 * w2
            th = math.sqrt(th2)
            if th < 1e-4:  # Taylor series, exact to double precision here
                A = 0.5 - th2 / 24.0
                B = 1.0 / 6.0 - th2 / 120.0
                sh = 0.5 - th2 / 48.0
            else:
                A = (1.0 - math.cos(th)) / th2
                B = (th - math.sin(th)) / (th2 * th)
                sh = math.sin(0.5 * th) / th
            ch = math.cos(0.5 * th)
            # p = V(w) nu = nu + A w x nu + B w x (w x nu)
            c0, c1, c2 = w1 * nu2 - w2 * nu1, w2 * nu0 - w0 * nu2, w0 * nu1 - w1 * nu0
            d0, d1, d2 = w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0
            p0 = nu0 + A * c0 + B * d0
            p1 = nu1 + A * c1 + B * d1
            p2 = nu2 + A * c2 + B * d2
            x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
            # t + R(quat) p: R p = p + 2 w (u x p) + 2 u x (u x p), u = (x, y, z)
            e0, e1, e2 = y * p2 - z * p1, z * p0 - x * p2, x * p1 - y * p0
            f0, f1, f2 = y * e2 - z * e1, z * e0 - x * e2, x * e1 - y * e0
            out[iq] = q[iq] + p0 + 2.0 * (w * e0 + f0)
            out[iq + 1] = q[iq + 1] + p1 + 2.0 * (w * e1 + f1)
            out[iq + 2] = q[iq + 2] + p2 + 2.0 * (w * e2 + f2)
            # quat * (sh w, ch)
            b0, b1, b2, bw = sh * w0, sh * w1, sh * w2, ch
            r0 = w * b0 + bw * x + (y * b2 - z * b1)
            r1 = w * b1 + bw * y + (z * b0 - x * b2)
            r2 = w * b2 + bw * z + (x * b1 - y * b0)
            rw = w * bw - (x * b0 + y * b1 + z * b2)
            n = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + rw * rw)
            out[iq + 3], out[iq + 4], out[iq + 5], out[iq + 6] = r0 * n, r1 * n, r2 * n, rw * n
        elif kind == JOINT_REVOLUTE_UNBOUNDED:
            c, s = q[iq], q[iq + 1]
            ca, sa = math.cos(dv[iv]), math.sin(dv[iv])
            out[iq] = c * ca - s * sa
            out[iq + 1] = s * ca + c * sa
        else:
            out[iq] = q[iq] + dv[iv]


@_jit
def dexp_inverse(xi, v, o, out):  # pragma: no cover - numba
    """``out[o:o+6] = v + 1/2 ad_xi v + 1/12 ad_xi^2 v`` on the six coordinates at o.

    ``ad_(nu, w) (u, n) = (w x u + nu x n, w x n)``: the slope of ``xi`` in
    ``q(t) = q0 exp6(xi(t))`` for the body velocity v, to the order RKMK4 needs.
    """
    nu0, nu1, nu2, w0, w1, w2 = xi[o], xi[o + 1], xi[o + 2], xi[o + 3], xi[o + 4], xi[o + 5]
    u0, u1, u2, n0, n1, n2 = v[o], v[o + 1], v[o + 2], v[o + 3], v[o + 4], v[o + 5]
    # a = ad_xi v
    a0 = w1 * u2 - w2 * u1 + nu1 * n2 - nu2 * n1
    a1 = w2 * u0 - w0 * u2 + nu2 * n0 - nu0 * n2
    a2 = w0 * u1 - w1 * u0 + nu0 * n1 - nu1 * n0
    a3 = w1 * n2 - w2 * n1
    a4 = w2 * n0 - w0 * n2
    a5 = w0 * n1 - w1 * n0
    # b = ad_xi a
    b0 = w1 * a2 - w2 * a1 + nu1 * a5 - nu2 * a4
    b1 = w2 * a0 - w0 * a2 + nu2 * a3 - nu0 * a5
    b2 = w0 * a1 - w1 * a0 + nu0 * a4 - nu1 * a3
    b3 = w1 * a5 - w2 * a4
    b4 = w2 * a3 - w0 * a5
    b5 = w0 * a4 - w1 * a3
    out[o] = u0 + 0.5 * a0 + b0 / 12.0
    out[o + 1] = u1 + 0.5 * a1 + b1 / 12.0
    out[o + 2] = u2 + 0.5 * a2 + b2 / 12.0
    out[o + 3] = n0 + 0.5 * a3 + b3 / 12.0
    out[o + 4] = n1 + 0.5 * a4 + b4 / 12.0
    out[o + 5] = n2 + 0.5 * a5 + b5 / 12.0


@_jit
def robot_dynamics(q, v, tau, tables, consts, env, work, contacts, points, law, hf_meta,
                   heights, scratch, cout, qdd):  # pragma: no cover - numba
    """Accelerations ``qdd`` (nv) of the robot at (q, v) under the generalized force tau.

    ``contacts`` (k,) the joints carrying the contact points ``points`` (k, 4): the point
    in the joint frame and a foot sphere's radius (0: the point itself touches; r > 0: the
    sphere's point deepest along the normal, ``p - r n``, with the normal and tangent plane
    taken below its centre); ``law`` (LAW_WIDTH: :meth:`~uwrctl_pin.effects.contact.
    ContactModel.law`); the terrain as ``hf_meta`` (x0, y0, dx, dy) and ``heights``;
    ``scratch`` (k, CONTACT_SCRATCH_WIDTH) with the contacts' anchors, read, not updated
    (a stage inside a step, or a query); ``cout`` (k, CONTACT_OUT_WIDTH) receives each
    contact's force and state.
    """
    stage_dynamics(q, v, tau, tables, consts, env, work, contacts, points, law, hf_meta,
                   heights, scratch, cout, qdd, False)


@_jit
def stage_dynamics(q, v, tau, tables, consts, env, work, contacts, points, law, hf_meta,
                   heights, scratch, cout, qdd, update):  # pragma: no cover - numba
    """:func:`robot_dynamics`, the anchors updated first when ``update`` (a step's start)."""
    aba_forward(v, q, tables, consts, env, work)
    for c in range(contacts.shape[0]):
        j = contacts[c]
        row = scratch[c]
        wx, wy, wz = point_motion(work, j, points[c, 0], points[c, 1], points[c, 2], row)
        normal = row[6:9]
        h = heightfield_lookup(hf_meta, heights, row[0], row[1], normal)
        # The tangent plane n . x = n . (x, y, h(x, y)) below the point.
        offset = normal[0] * row[0] + normal[1] * row[1] + normal[2] * h
        radius = points[c, 3]
        if radius > 0.0:  # a foot sphere: its point deepest along -n, moving with the body
            n0, n1, n2 = normal[0], normal[1], normal[2]
            row[0] -= radius * n0
            row[1] -= radius * n1
            row[2] -= radius * n2
            row[3] -= radius * (wy * n2 - wz * n1)
            row[4] -= radius * (wz * n0 - wx * n2)
            row[5] -= radius * (wx * n1 - wy * n0)
        anchor = row[SCRATCH_ANCHOR:SCRATCH_ANCHOR + ANCHOR_WIDTH]
        material = row[SCRATCH_MATERIAL:SCRATCH_MATERIAL + 3]
        if anchor[ANCHOR_SET] != 0.0:  # where the anchor's point of the foot is now
            b = SCRATCH_BODY_POINT
            material[0], material[1], material[2] = world_point(work, j, row[b], row[b + 1],
                                                                row[b + 2])
        else:
            for r in range(3):
                material[r] = row[r]
        force = row[12:15]
        depth, fn, speed = contact_force(row[0:3], material, row[3:6], offset, normal,
                                         row[9:12], law, anchor, update, 0.0, 0.0, force)
        if update and anchor[ANCHOR_SET] != 0.0:  # re-anchored at the touching point
            body_point(work, j, row[0], row[1], row[2],
                       row[SCRATCH_BODY_POINT:SCRATCH_BODY_POINT + 3])
        if fn > 0.0:
            add_point_force(work, j, row[0], row[1], row[2], force[0], force[1], force[2])
        for r in range(3):
            cout[c, r] = force[r]
            cout[c, 6 + r] = row[r]
            cout[c, 9 + r] = normal[r]
        cout[c, 3] = fn
        cout[c, 4] = depth
        cout[c, 5] = speed
    for r in range(qdd.shape[0]):
        qdd[r] = tau[r]
    aba_solve(qdd, tables, consts, work, qdd)


@_jit
def robot_step(h, substeps, q, v, tau, tables, consts, env, work, contacts, points, law,
               hf_meta, heights, scratch, cout, parts, st, cmean):  # pragma: no cover
    """``substeps`` RKMK4 steps of length h of the robot (see the module docstring).

    ``q`` (nq), ``v`` (nv) advanced in place; ``tau`` (nv) held; the contacts' anchors
    (in ``scratch``) updated at each step's first stage; ``parts`` (4, nv) gets
    the water's generalized buoyancy, drag and added-mass terms and ``cout`` the contacts
    at the last stage, except its force and normal force (columns 0-3): those are the
    step's RK4-weighted mean over its stages and substeps, ``(f1 + 2 f2 + 2 f3 + f4) / 6``,
    the force whose impulse over the tick the integration applied (a stiff contact's last
    stage alone can be far from it); ``st`` (STEP_ROWS, nq) and ``cmean`` (k, 4) scratch.
    Returns False on a non-finite state or a speed beyond DIVERGED_SPEED.
    """
    nj = work.shape[0]
    nv = v.shape[0]
    nq = q.shape[0]
    ff = tables[1, 3] if nj > 1 and tables[1, 1] == JOINT_FREEFLYER else -1
    qs, vs, xi, ksum, asum = st[_QS], st[_VS, :nv], st[_XI, :nv], st[_KSUM, :nv], \
        st[_ASUM, :nv]
    acc, kk = st[_ACC, :nv], st[_K, :nv]
    nc = cmean.shape[0]
    share = 1.0 / (6.0 * substeps)
    for c in range(nc):
        for r in range(4):
            cmean[c, r] = 0.0
    for _ in range(substeps):
        # the step's first stage updates the anchors; its others hold them
        stage_dynamics(q, v, tau, tables, consts, env, work, contacts, points, law, hf_meta,
                       heights, scratch, cout, acc, True)
        for c in range(nc):
            for r in range(4):
                cmean[c, r] += share * cout[c, r]
        for r in range(nv):
            ksum[r] = v[r]
            asum[r] = acc[r]
        for s in range(1, 4):
            c = h if s == 3 else 0.5 * h
            w = 1.0 if s == 3 else 2.0
            # xi_s = c k_{s-1} (k_1 = v), v_s = v + c a_{s-1}
            for r in range(nv):
                slope = v[r] if s == 1 else kk[r]
                xi[r] = c * slope
                vs[r] = v[r] + c * acc[r]
            integrate(q, xi, tables, nj, qs)
            robot_dynamics(qs, vs, tau, tables, consts, env, work, contacts, points, law,
                           hf_meta, heights, scratch, cout, acc)
            for c in range(nc):
                for r in range(4):
                    cmean[c, r] += w * share * cout[c, r]
            for r in range(nv):
                kk[r] = vs[r]
            if ff >= 0:
                dexp_inverse(xi, vs, ff, kk)
            for r in range(nv):
                ksum[r] += w * kk[r]
                asum[r] += w * acc[r]
        sixth = h / 6.0
        for r in range(nv):
            xi[r] = sixth * ksum[r]
            v[r] += sixth * asum[r]
        integrate(q, xi, tables, nj, qs)
        for r in range(nq):
            q[r] = qs[r]
    aba_water_parts(tables, work, parts)
    for c in range(nc):
        for r in range(4):
            cout[c, r] = cmean[c, r]
    for r in range(nq):
        if not math.isfinite(q[r]):
            return False
    for r in range(nv):
        if not abs(v[r]) <= DIVERGED_SPEED:  # also NaN
            return False
    return True


def step_scratch(nq: int) -> np.ndarray:
    """The scratch :func:`robot_step` needs."""
    return np.zeros((STEP_ROWS, nq))
