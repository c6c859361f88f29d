"""A fixed-base plant's compiled RK4 stage (numba): ABA with water, seabed contact, a rig slider.

The stage of :class:`~uwrctl_pin.plants.pinocchio.PinocchioPlant` on a tree of one-degree-
of-freedom joints (a leg, or a leg hanging from the passive vertical slider of a stance rig,
:func:`~uwrctl_pin.effects.rig.stance_rig_leg`), with the Python plant's arithmetic:

1. :func:`~uwrctl_pin.effects.water.kernel.aba_forward`: placements, motion subspaces,
   velocities, each body's rigid inertia plus added mass and its bias force with gravity
   and the water's terms (no links: the rigid bodies alone, Featherstone's ABA);
2. the other effects' generalized force into the stage's RK_EXTRA row, as the Python plant
   sums it: each seabed contact point's ``J_p^T f`` (:mod:`uwrctl_pin.effects.contact`: the
   Hunt-Crossley normal force with the friction law (anchored, its anchors updated at each
   step's first stage, or regularised Coulomb) against the moving plane,
   :func:`~uwrctl_pin.effects.contact.accumulate_point` on the point's position from
   :func:`~uwrctl_pin.effects.water.kernel.point_motion` and its ``LOCAL_WORLD_ALIGNED``
   Jacobian from :func:`~uwrctl_pin.effects.water.kernel.point_jacobian`, which are
   Pinocchio's ``oMf`` and ``getFrameJacobian`` to the bit on the bundled rig with the pinned
   Pinocchio build, to round-off with another (C++ that may fuse multiply-adds)), then the rig
   slider's, the load's buoyancy plus the stop's push
   (:func:`~uwrctl_pin.effects.rig.stop_support`);
3. :func:`~uwrctl_pin.effects.water.kernel.aba_solve` under RK_TORQUE + RK_EXTRA, the water's
   logged terms at stage 3, and the classical RK4 update
   (:func:`~uwrctl_pin.plants.kernels.rk4_stage`).

With water this is what the Python plant computes (its fused water stage with the contact
and the slider in RK_EXTRA); dry, the Python plant solves with Pinocchio's ``aba`` instead,
equal to round-off. With no contact point and no slider it is
:func:`~uwrctl_pin.effects.water.kernel.water_aba_rk4_stage`, operation for operation. The
whole robot composes the same building blocks on a free-flyer
(:func:`~uwrctl_pin.plants.robot_kernel.robot_dynamics`).
"""

from __future__ import annotations

import numpy as np

from .._kernels import jit
from ..effects.contact import (
    ANCHOR_WIDTH,
    STATE_ANCHOR,
    STATE_DEPTH,
    STATE_FORCE,
    STATE_NORMAL_FORCE,
    STATE_POSITION,
    STATE_SLIP_SPEED,
    accumulate_point,
    stage_offset,
)
from ..effects.rig import stop_support
from ..effects.water.kernel import (
    aba_forward,
    aba_solve,
    aba_water_parts,
    point_jacobian,
    point_motion,
)
from .kernels import RK_ACC, RK_EXTRA, RK_TORQUE, RK_V, RK_VS, rk4_stage

__all__ = ["leg_rk4_stage", "contact_forces"]

_F, _P, _A = STATE_FORCE, STATE_POSITION, STATE_ANCHOR


@jit
def contact_forces(v, tables, work, joints, points, law, plane, state, out, update, step,
                   tau):  # pragma: no cover - numba
    """Add every contact point's ``J_p^T f`` to ``out`` (nv), after the forward pass.

    ``joints`` (k,), ``points`` (k, 3), ``law``, ``plane`` and ``state`` (k,
    CONTACT_STATE_WIDTH) as :meth:`~uwrctl_pin.effects.contact.SeabedContact.kernel_form`
    gives them; the stage's force, normal force, depth, slip speed and position go to the
    point's state row. ``update``: the anchors are updated first (an RK4 step's first
    stage, the step ``step`` [s] long); ``tau`` [s]: the stage's time into its step.
    """
    normal, ground = plane[1:4], plane[4:7]
    motion = np.empty(6)
    J = np.empty((6, v.shape[0]))
    for c in range(joints.shape[0]):
        j = joints[c]
        row = state[c]
        point_motion(work, j, points[c, 0], points[c, 1], points[c, 2], motion)
        for r in range(3):
            row[_P + r] = motion[r]
        point_jacobian(work, tables, j, motion[0], motion[1], motion[2], J)
        depth, fn, speed = accumulate_point(J, row[_P:_P + 3], v, plane[0], normal, ground,
                                            law, row[_A:_A + ANCHOR_WIDTH], update, step,
                                            tau, row[_F:_F + 3], out)
        row[STATE_DEPTH] = depth
        row[STATE_NORMAL_FORCE] = fn
        row[STATE_SLIP_SPEED] = speed


@jit
def leg_rk4_stage(i, h, rk, config, tables, consts, env, work, parts, joints, points, law,
                  plane, state, slider, support):  # pragma: no cover - numba
    """RK4 stage i of the plant: the module docstring's steps 1-3; False on a non-finite state.

    ``rk``: the plant's packed array (rows of :mod:`uwrctl_pin.plants.kernels`), ``config``
    its stage configuration; ``tables`` ... ``parts``: the articulated-body arrays of
    :func:`~uwrctl_pin.effects.water.kernel.water_aba_rk4_stage`; ``joints`` ... ``state``:
    the contact (k = 0: none); ``slider`` (SLIDER_WIDTH,) of
    :meth:`~uwrctl_pin.effects.rig.RigSlider.kernel_form` (empty: none) and ``support``
    (1,) its logged push. With neither, RK_EXTRA is left as it is (zero in the engine).
    """
    v = rk[RK_V] if i == 0 else rk[RK_VS]
    qdd = rk[RK_ACC]
    aba_forward(v, config, tables, consts, env, work)
    extra = rk[RK_EXTRA]
    if joints.shape[0] or slider.shape[0]:
        for c in range(extra.shape[0]):
            extra[c] = 0.0
    if joints.shape[0]:
        contact_forces(v, tables, work, joints, points, law, plane, state, extra, i == 0, h,
                       stage_offset(i, h))
    if slider.shape[0]:
        iv = int(slider[1])
        push = stop_support(config[int(slider[0])], v[iv], slider[2], slider[3], slider[4])
        support[0] = push
        extra[iv] += slider[5] + push
    for c in range(qdd.shape[0]):
        qdd[c] = rk[RK_TORQUE, c] + extra[c]
    aba_solve(qdd, tables, consts, work, qdd)
    if i == 3:
        aba_water_parts(tables, work, parts)
    return rk4_stage(i, qdd, rk, h)
