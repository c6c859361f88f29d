"""The whole robot's closed loop compiled (numba): ticks [start, stop) in one call.

:func:`robot_ticks` runs the ticks of :func:`~uwrctl_pin.locomotion.loop.simulate_robot`
with the same stages in the same order and the same arithmetic, for one controller per leg
on the leg's slice of the robot's joints (``segments[c] = (kind, first, end)``, the leg
engine's construction, :mod:`uwrctl_pin.sim.engine_kernels`):

1. each leg's reference at t: a walk's quintic Hermite table
   (:func:`~uwrctl_pin.sim.kernels.hermite_table`, t clamped to the plan) or a set
   point;
   then the landing correction (:class:`~uwrctl_pin.locomotion.landing.LandingCorrection`'s
   ``update`` and ``apply``: each swing's offset blended in by a quintic smoothstep, the
   body's share, the references moved by J^+ e_z; the touchdowns the feet's contact forces
   of the last step tell: an early one ends the swing's descent where the foot touched, a
   swing that ends without contact reaches down until it touches), whose two Python parts
   (the drifted landing at a liftoff, a leg's column J^+ e_z when due) end the call before
   the tick changes anything, for the caller to do them and run the tick again;
2. with hardware (:class:`Hardware`, from tick 1 on): the sensors' measurement of the
   plant's joints and the estimate (:func:`~uwrctl_pin.control.sensors.sense`,
   :func:`~uwrctl_pin.control.estimator_kernels.estimate`), which the laws then read;
   per leg, in the plan's order: its envelope a(t) (46)
   (:func:`~uwrctl_pin.control.performance_kernels.exponential_bound`), its model terms
   M(q) and C qd + g of its own fixed-base leg (:func:`~uwrctl_pin.sim.engine_kernels.
   mass_and_bias`) and its law's tick (:func:`~uwrctl_pin.sim.engine_kernels.
   controller_tick`); a tick that fails stops here, its status left for the caller;
3. each leg's margin min_i (1 - |e_i| / a_i(t));
4. the plan's feed-forward (:func:`~uwrctl_pin.sim.kernels.lerp_table`), the
   effort limits; with hardware the delay line and the drives
   (:func:`~uwrctl_pin.sim.actuators.actuate`), whose delivered torque feeds a model-based
   estimator (each leg's M^-1 (tau_delivered - feed - (C qd + g)) at the estimate,
   :func:`~uwrctl_pin.control.estimator_kernels.model_input`); the actuator faults (2)
   ``rho(t) tau + tau_b(t)`` from their tables on the delivered torque, and the locked
   joints' brakes;
5. a log row every ``log_every`` ticks (the state before the step, the contact forces of
   the step before);
6. the plant's step (:func:`~uwrctl_pin.plants.robot_kernel.robot_step`: RKMK4 of the
   free-flyer ABA with the water and the terrain's contacts) and the feet's slip.

The robot's joints sit at ``q[7:]`` and ``v[6:]`` of the free-flyer state (one coordinate
per joint; the Python side refuses any other layout).

Its arguments come in records (named tuples, which numba passes as structs of their fields:
the same arrays, unpacked at the top of the call, so the arithmetic is the one of the long
argument list it replaced): :class:`ControllerArrays`, :class:`References`,
:class:`Actuation`, :class:`Landing`, :class:`PlantArrays`, :class:`Signals`,
:class:`Logs` and :class:`Hardware`, each with the fields of the stage that reads it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._kernels import OK, inline, jit
from ..control.estimator_kernels import estimate, model_input
from ..control.law_kernels import Head, IntegralSlots, Row
from ..control.performance_kernels import exponential_bound
from ..control.sensors import delay_push, sense
from ..plants.robot_kernel import robot_step
from .actuators import actuate
from .engine_kernels import controller_tick, mass_and_bias
from .kernels import hermite_table, lerp_table

__all__ = ["REF_CONSTANT", "REF_HERMITE", "STOP_NONE", "STOP_CONTROLLER", "STOP_PLANT",
           "STOP_LIFTOFF", "STOP_COLUMN", "OUT_ROW", "OUT_STOP", "OUT_LEG", "OUT_STATUS",
           "OUT_WIDTH", "BRAKE_WIDTH", "LANDING_BODY", "LANDING_RATE", "LANDING_ACC",
           "LANDING_ACTIVE", "LANDING_TWO", "LANDING_WIDTH", "TOUCH_PLANNED", "TOUCH_EARLY",
           "TOUCH_REACH", "TOUCH_SETTLE", "TOUCH_ON", "TOUCH_FORCE", "TOUCH_DEPTH",
           "TOUCH_TIME", "TOUCH_FROM", "TOUCH_UNTIL", "TOUCH_SETTLE_TIME", "TOUCH_WIDTH",
           "PATH_WIDTH", "HOLD_WIDTH", "PATH_ON", "PATH_TAU", "PATH_VMAX", "path_update",
           "DUE_VERTICAL", "DUE_HORIZONTAL", "PATH_RECOMPUTE", "HOLD_CTIME",
           "ControllerArrays", "References", "Actuation", "Landing", "PlantArrays", "Signals",
           "Logs", "Hardware", "landing_liftoffs", "landing_update", "landing_columns_due",
           "landing_apply", "robot_ticks"]

#: The integral law's slot that holds its s_I (0) or integrates it (1).
_INTEGRATING = int(IntegralSlots.integrating)
#: A leg's reference: a set point (``coeffs[0, 0]`` holds it) or a Hermite table.
REF_CONSTANT, REF_HERMITE = 0, 1
#: Why the ticks stopped: they did not; a leg's controller tick failed; the plant diverged;
#: a leg lifts off (its landing target is the caller's); a leg's column J^+ e_z is due.
STOP_NONE, STOP_CONTROLLER, STOP_PLANT, STOP_LIFTOFF, STOP_COLUMN = 0, 1, 2, 3, 4
#: Slots of the int64 ``out``: the next log row, the stop, the failed leg and its status.
OUT_ROW, OUT_STOP, OUT_LEG, OUT_STATUS = 0, 1, 2, 3
OUT_WIDTH = 4
#: A brake's row: joint index, stiffness, damping, torque cap, locked position.
BRAKE_WIDTH = 5
#: The landing correction's scalars: the body's offset, its rate and acceleration, whether
#: any offset is active, and 2.0, the exponent of the rate's (1 - u)^2 passed at run time
#: so that it is libm's pow as in Python (a constant 2 would be compiled to a product).
LANDING_BODY, LANDING_RATE, LANDING_ACC, LANDING_ACTIVE, LANDING_TWO = 0, 1, 2, 3, 4
LANDING_WIDTH = 5
#: A leg's touchdown mode: as planned; touched down early in its swing (the rest of the
#: swing's descent cancelled: the foot held where it touched); reaching down after a swing
#: that ended without contact; in stance, its offset settling to where the foot stands.
TOUCH_PLANNED, TOUCH_EARLY, TOUCH_REACH, TOUCH_SETTLE = 0, 1, 2, 3
#: The touchdown's parameters: whether it runs, the vertical contact force [N] that counts
#: as ground, the deepest reach [m] and its duration [s], the share of the swing from which
#: and the share until which a contact is an early touchdown, how long [s] a touched leg's
#: offset takes to settle to the foot's measured height.
TOUCH_ON, TOUCH_FORCE, TOUCH_DEPTH, TOUCH_TIME, TOUCH_FROM, TOUCH_UNTIL, TOUCH_SETTLE_TIME = (
    0, 1, 2, 3, 4, 5, 6)
TOUCH_WIDTH = 7
#: The path hold's state (LandingCorrection(hold_path=True)): its correction c (world x,
#: y, and yaw) and their rates, its time constant, speed cap and turn-rate cap, the last
#: tick's time, whether it runs and has started, and the planned body's x, y and yaw at the
#: last tick.
(PATH_CX, PATH_CY, PATH_CPSI, PATH_RX, PATH_RY, PATH_RPSI, PATH_TAU, PATH_VMAX, PATH_WMAX,
 PATH_TPREV, PATH_ON, PATH_STARTED, PATH_PX, PATH_PY, PATH_PPSI, PATH_RECOMPUTE) = range(16)
PATH_WIDTH = 16
#: A leg's row of the path hold: c at its last touchdown (x, y, yaw), its offset at liftoff
#: (x, y), its offset now (x, y), rate (x, y), acceleration (x, y), whether it swings, its
#: nominal foot in the body frame (x, y), and when its columns were computed.
(HOLD_TDX, HOLD_TDY, HOLD_TDPSI, HOLD_LOX, HOLD_LOY, HOLD_OX, HOLD_OY, HOLD_VX, HOLD_VY,
 HOLD_AX, HOLD_AY, HOLD_SWING, HOLD_NX, HOLD_NY, HOLD_CTIME) = range(15)
HOLD_WIDTH = 15
#: A STOP_COLUMN request's bits: the leg's vertical column is due, its horizontal ones.
DUE_VERTICAL, DUE_HORIZONTAL = 1, 2


class ControllerArrays(NamedTuple):
    """Each leg's controller: its segment and its arrays.

    ``segments`` (legs, 3) int64: kind, first and end joint; then per leg (tuples indexed by
    leg) the arrays of :func:`~uwrctl_pin.sim.engine.controller_segment`, in its order;
    then the integral laws' holds: ``hold_on`` (legs,) int64 (1: the leg's s_I is held
    while it is not in a swing ``[liftoff, touchdown)``), ``hold_next`` (legs,) int64 (its
    next swing, advanced in place) and each leg's swings' times.
    """

    segments: np.ndarray
    params: tuple[np.ndarray, ...]
    fuzzy: tuple[np.ndarray, ...]
    W: tuple[np.ndarray, ...]
    work: tuple[np.ndarray, ...]
    kp: tuple[np.ndarray, ...]
    kd: tuple[np.ndarray, ...]
    tables: tuple[np.ndarray, ...]
    consts: tuple[np.ndarray, ...]
    gravity: tuple[np.ndarray, ...]
    model: tuple[np.ndarray, ...]
    M: tuple[np.ndarray, ...]
    bias: tuple[np.ndarray, ...]
    hold_on: np.ndarray
    hold_next: np.ndarray
    hold_liftoff: tuple[np.ndarray, ...]
    hold_touchdown: tuple[np.ndarray, ...]


class References(NamedTuple):
    """Each leg's reference and envelope.

    ``kind`` (legs,) REF_*; ``scalars`` (legs, 3): start, end and the non-wrapping period of
    a Hermite table; ``times``, ``coeffs``: its nodes and pieces (per-leg tuples; a set
    point is ``coeffs[c][0, 0]``); ``bounds``: per leg (3, p) b1, b2, b3 of (46).
    """

    kind: np.ndarray
    scalars: np.ndarray
    times: tuple[np.ndarray, ...]
    coeffs: tuple[np.ndarray, ...]
    bounds: tuple[np.ndarray, ...]


class Actuation(NamedTuple):
    """From the laws' torques to the applied ones.

    The plan's feed-forward table (read when ``feed_on``; with ``feed_held`` instead, the
    ``feed`` signal as the caller left it: a body layer's torques, solved in Python at the
    ticks the call ends on and held in between), the effort limits (joints,), the
    faults (2) of ticks ``table_start ...`` (``rho_table``, ``bias_table``) and the locked
    joints' brakes (k, BRAKE_WIDTH), applied in order.
    """

    feed_on: bool
    feed_held: bool
    feed_times: np.ndarray
    feed_values: np.ndarray
    limits: np.ndarray
    rho_table: np.ndarray
    bias_table: np.ndarray
    table_start: int
    brakes: np.ndarray


class Landing(NamedTuple):
    """The landing correction: whether it runs (``on``) and its state.

    The arrays of :meth:`~uwrctl_pin.locomotion.landing.LandingCorrection.kernel_form` by
    their names; ``request`` (legs,) int64 says which legs a STOP_LIFTOFF or STOP_COLUMN is
    for; ``feet`` (legs, CONTACT_OUT_WIDTH) scratch: each foot's contact row of the last
    step (the plant's ``cout``).
    """

    on: bool
    liftoff: tuple[np.ndarray, ...]
    touchdown: tuple[np.ndarray, ...]
    held: np.ndarray
    target: np.ndarray
    offset: np.ndarray
    offset_rate: np.ndarray
    offset_acc: np.ndarray
    swing: np.ndarray
    next: np.ndarray
    scalars: np.ndarray
    columns: np.ndarray
    column_time: np.ndarray
    recompute: float
    request: np.ndarray
    apex: tuple[np.ndarray, ...]
    ground: tuple[np.ndarray, ...]
    mode: np.ndarray
    since: np.ndarray
    aim: np.ndarray
    before: np.ndarray
    gap: np.ndarray
    touch: np.ndarray
    feet: np.ndarray
    radius: np.ndarray
    shift: np.ndarray
    path_times: np.ndarray
    path_table: np.ndarray
    path: np.ndarray
    holds: np.ndarray
    h_columns: np.ndarray


class PlantArrays(NamedTuple):
    """The plant's arrays, stepped in place.

    :meth:`~uwrctl_pin.plants.robot_plant.RobotPlant.kernel_form`'s, by its names, in
    :func:`~uwrctl_pin.plants.robot_kernel.robot_step`'s order, then its feet's slip.
    """

    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    substeps: int
    tables: np.ndarray
    consts: np.ndarray
    env: np.ndarray
    work: np.ndarray
    contacts: np.ndarray
    points: np.ndarray
    law: np.ndarray
    hf_meta: np.ndarray
    heights: np.ndarray
    scratch: np.ndarray
    cout: np.ndarray
    parts: np.ndarray
    st: np.ndarray
    cmean: np.ndarray
    slip: np.ndarray


class Signals(NamedTuple):
    """The loop's joint vectors, advanced in place each tick, and the legs' margins.

    ``gap`` is scratch; ``margin`` (legs,) is lowered in place.
    """

    q_d: np.ndarray
    v_d: np.ndarray
    a_d: np.ndarray
    a_now: np.ndarray
    da_now: np.ndarray
    command: np.ndarray
    feed: np.ndarray
    applied: np.ndarray
    gap: np.ndarray
    margin: np.ndarray


class Logs(NamedTuple):
    """The log arrays, written from row ``out[OUT_ROW]`` on.

    ``foot_rows``: the plant's contact rows of the logged feet (``force``'s second axis);
    ``control`` (ticks, nj): the command of every tick, row ``n`` (not thinned: the
    actuator metrics' control rate).
    """

    foot_rows: np.ndarray
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    command: np.ndarray
    tau: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    bound: np.ndarray
    force: np.ndarray
    body: np.ndarray
    control: np.ndarray


class Hardware(NamedTuple):
    """The sensors, estimator, delay line and drives on all the robot's joints.

    ``on``: whether there are any; then :meth:`~uwrctl_pin.sim.hardware.LoopHardware.
    kernel_arrays`, in its order, and ``known`` (joints,): scratch of the torque the
    estimator's model is given (the delivered less the feed-forward).
    """

    on: bool
    params: np.ndarray
    noise: np.ndarray
    q_prev: np.ndarray
    raw: np.ndarray
    sensed: np.ndarray
    est_params: np.ndarray
    est_state: np.ndarray
    delay: np.ndarray
    head: np.ndarray
    command: np.ndarray
    delivered: np.ndarray
    effort: np.ndarray
    scratch: np.ndarray
    rhs: np.ndarray
    log: np.ndarray
    known: np.ndarray


@jit
def landing_liftoffs(t, lo, td, swing, nxt, request):  # pragma: no cover - numba
    """request[i] = the swing a leg lifts off for at t (its target still unset), else -1.

    Changes no state (LandingCorrection.update's walk over the swings, without storing).
    Returns whether any leg lifts off.
    """
    any_leg = False
    for i in range(swing.shape[0]):
        times_lo, times_td = lo[i], td[i]
        k = nxt[i]
        while k < times_lo.shape[0] and t >= times_td[k]:
            k += 1
        request[i] = -1
        if k < times_lo.shape[0] and times_lo[k] <= t and t < times_td[k] and swing[i] != k:
            request[i] = k
            any_leg = True
    return any_leg


@inline
def _smooth(w):  # pragma: no cover - numba
    """The quintic smoothstep s(w) = 10 w^3 - 15 w^4 + 6 w^5 and its two derivatives."""
    w2 = w * w
    return (w2 * w * (10.0 + w * (-15.0 + 6.0 * w)), 30.0 * w2 * (1.0 - w) * (1.0 - w),
            60.0 * w * (1.0 - w) * (1.0 - 2.0 * w))


@inline
def _next_swing(t, lo, td, k):  # pragma: no cover - numba
    """The first swing at or after k that has not ended by t (swings sorted, disjoint)."""
    while k < lo.shape[0] and t >= td[k]:
        k += 1
    return k


@inline
def _swinging(t, lo, td, k):  # pragma: no cover - numba
    """Whether swing k holds t: ``lo[k] <= t < td[k]``."""
    return k < lo.shape[0] and lo[k] <= t and t < td[k]


@inline
def _descent(u, T, apex, ground):  # pragma: no cover - numba
    """The planned swing's foot height above its landing at phase u >= 1/2, and its rates.

    Footholds.evaluate's second half: ``apex + (ground - apex) s(2 u - 1)``, s the quintic
    smoothstep, less ``ground`` (the landing's foot frame height).
    """
    fall = apex - ground
    s, ds, dds = _smooth(2.0 * u - 1.0)
    return fall - fall * s, -fall * ds * 2.0 / T, -fall * dds * 4.0 / (T * T)


@inline
def _stands(feet, i, radius, ground):  # pragma: no cover - numba
    """Leg i's foot frame height where its contact touches, less the landing's ``ground``.

    ``feet[i]``'s touching point (the sphere's deepest along -n) and penetration carried
    back along the normal: the height the foot frame has on that ground with no
    penetration, as the map's landings are (surface + radius x n_z).
    """
    return feet[i, 8] + (radius + feet[i, 4]) * feet[i, 11] - ground


@inline
def _settling(t, since, span, lo, k):  # pragma: no cover - numba
    """The settle's smoothstep at t and its rates.

    Started at ``since``, over ``span`` but done by the next liftoff ``lo[k]``, so that a
    late touch's settle ends in its stance.
    """
    if k < lo.shape[0] and lo[k] - since < span:
        span = lo[k] - since
    w = (t - since) / span
    if w >= 1.0:
        return 1.0, 0.0, 0.0
    sw, dsw, ddsw = _smooth(w)
    return sw, dsw / span, ddsw / (span * span)


@jit
def landing_update(t, lo, td, held, target, offset, rate, acc, swing, nxt,
                   scalars, apex, ground, mode, since, aim, before, gap, feet,
                   touch, radius, shift):  # pragma: no cover - numba
    """LandingCorrection.update at t, every liftoff's target (and ``aim``) already set.

    Each swing's offset blended in (a quintic smoothstep) and held through the stance, and
    with ``touch[TOUCH_ON]`` the touchdowns the feet's contacts tell (``feet``: each foot's
    row of the plant's contact output over the last step; column 2 its vertical force). A
    foot in contact (vertical force at least ``TOUCH_FORCE``) between ``TOUCH_FROM`` and
    ``TOUCH_UNTIL`` of its swing has touched down early: the rest of its swing's planned
    descent z(t) is cancelled, ``offset = target - z(t)`` with ``target = offset + z`` at
    the touch, so the reference's position is continuous; then, over ``TOUCH_SETTLE_TIME``
    (a quintic smoothstep from rest, into the stance, done by the next liftoff), the offset
    moves by ``shift`` to
    the height the foot measures it stands at (the contact's point, :func:`_stands`): the
    reference at the touch also carries the body's own height error (its sag, its tilt),
    which held as a landing would stay in the body's height, step after step. A contact
    later than ``TOUCH_UNTIL`` is the planned landing (the descent left is a few mm). A
    swing that ends without contact reaches down until the foot touches: by
    ``TOUCH_DEPTH`` (and as far again as an early touch had lifted its target above
    ``aim``, the drifted landing) over ``TOUCH_TIME``, a quintic smoothstep from rest (the
    depth in ``gap``); where it touches the offset settles likewise to the foot's measured
    height. The body's offset is the mean of the legs' drifted landings, blended over each
    swing from the last (``before``) to this one (``aim``). The same function runs in the
    Python loop (LandingCorrection.update).
    """
    n = swing.shape[0]
    two = scalars[LANDING_TWO]
    sensing = touch[TOUCH_ON] != 0.0
    threshold = touch[TOUCH_FORCE]
    span = touch[TOUCH_SETTLE_TIME]
    changed = False
    for i in range(n):
        times_lo, times_td = lo[i], td[i]
        k = _next_swing(t, times_lo, times_td, nxt[i])
        nxt[i] = k
        swinging = _swinging(t, times_lo, times_td, k)
        if swinging:
            T = times_td[k] - times_lo[k]
            u = (t - times_lo[k]) / T
            if mode[i] == TOUCH_EARLY:  # on the ground: the descent cancelled, settling
                z, dz, ddz = _descent(u, T, apex[i][k], ground[i][k + 1])
                sw, dsw, ddsw = _settling(t, since[i], span, times_lo, k + 1)
                offset[i] = target[i] - z + shift[i] * sw
                rate[i] = shift[i] * dsw - dz
                acc[i] = shift[i] * ddsw - ddz
                changed = True
                continue
            jump = target[i] - held[i]
            if jump != 0.0:
                u2 = u * u
                offset[i] = held[i] + jump * u2 * u * (10.0 + u * (-15.0 + 6.0 * u))
                rate[i] = jump * 30.0 * u2 * (1.0 - u) ** two / T
                acc[i] = jump * 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (T * T)
                changed = True
            elif rate[i] != 0.0 or acc[i] != 0.0:
                rate[i] = 0.0
                acc[i] = 0.0
                changed = True
            if (sensing and u >= touch[TOUCH_FROM] and u < touch[TOUCH_UNTIL]
                    and feet[i, 2] >= threshold):
                # touched down early: the descent ends here, the offset settles to the
                # foot's own height
                z, dz, ddz = _descent(u, T, apex[i][k], ground[i][k + 1])
                target[i] = offset[i] + z
                shift[i] = _stands(feet, i, radius[i], ground[i][k + 1]) - target[i]
                rate[i] = -dz
                acc[i] = -ddz
                mode[i] = TOUCH_EARLY
                since[i] = t
                changed = True
        elif swing[i] >= 0:
            swing[i] = -1
            rate[i] = 0.0
            acc[i] = 0.0
            changed = True
            if mode[i] == TOUCH_EARLY:
                sw, dsw, ddsw = _settling(t, since[i], span, times_lo, k)
                if sw < 1.0 and sensing and feet[i, 2] >= threshold:  # settling on
                    offset[i] = target[i] + shift[i] * sw
                    rate[i] = shift[i] * dsw
                    acc[i] = shift[i] * ddsw
                    mode[i] = TOUCH_SETTLE
                    continue
                target[i] = target[i] + shift[i] * sw  # settled, or slid off: from here
                shift[i] = 0.0
            offset[i] = target[i]
            if sensing and feet[i, 2] < threshold:  # the swing ended in the water: reach
                lifted = target[i] - aim[i] if mode[i] == TOUCH_EARLY else 0.0
                gap[i] = touch[TOUCH_DEPTH] + (lifted if lifted > 0.0 else 0.0)
                mode[i] = TOUCH_REACH
                since[i] = t
            else:
                mode[i] = TOUCH_PLANNED
        elif mode[i] == TOUCH_SETTLE:
            sw, dsw, ddsw = _settling(t, since[i], span, times_lo, k)
            if sw >= 1.0:
                target[i] = target[i] + shift[i]
                shift[i] = 0.0
                offset[i] = target[i]
                rate[i] = 0.0
                acc[i] = 0.0
                mode[i] = TOUCH_PLANNED
            else:
                offset[i] = target[i] + shift[i] * sw
                rate[i] = shift[i] * dsw
                acc[i] = shift[i] * ddsw
            changed = True
        elif mode[i] == TOUCH_REACH:
            if not sensing:
                target[i] = offset[i]
                rate[i] = 0.0
                acc[i] = 0.0
                mode[i] = TOUCH_PLANNED
            elif feet[i, 2] >= threshold:  # found the ground: settle to where it stands
                target[i] = offset[i]
                shift[i] = _stands(feet, i, radius[i], ground[i][k]) - target[i]
                rate[i] = 0.0
                acc[i] = 0.0
                mode[i] = TOUCH_SETTLE
                since[i] = t
            else:
                span_reach = touch[TOUCH_TIME]
                w = (t - since[i]) / span_reach
                if w >= 1.0:  # as deep as it reaches: land there
                    target[i] = target[i] - gap[i]
                    offset[i] = target[i]
                    rate[i] = 0.0
                    acc[i] = 0.0
                    mode[i] = TOUCH_PLANNED
                else:
                    sw, dsw, ddsw = _smooth(w)
                    offset[i] = target[i] - gap[i] * sw
                    rate[i] = -gap[i] * dsw / span_reach
                    acc[i] = -gap[i] * ddsw / (span_reach * span_reach)
            changed = True
    if changed or n > 0:  # the body's shares move with the swings' phases
        # numpy's sum of fewer than 8 entries: in order from 0.0
        total, total_rate, total_acc = 0.0, 0.0, 0.0
        active = False
        for i in range(n):
            # the body follows the drifted landings (aim), not what the touchdowns moved
            times_lo, times_td = lo[i], td[i]
            k = nxt[i]
            if k < times_lo.shape[0] and times_lo[k] <= t and t < times_td[k]:
                T = times_td[k] - times_lo[k]
                sw, dsw, ddsw = _smooth((t - times_lo[k]) / T)
                jump = aim[i] - before[i]
                total += before[i] + jump * sw
                total_rate += jump * dsw / T
                total_acc += jump * ddsw / (T * T)
            else:
                total += aim[i]
            active = active or offset[i] != 0.0 or rate[i] != 0.0
        scalars[LANDING_BODY] = total / n
        scalars[LANDING_RATE] = total_rate / n
        scalars[LANDING_ACC] = total_acc / n
        scalars[LANDING_ACTIVE] = 1.0 if active else 0.0


@inline
def _leg_step(i, offset, rate, acc, scalars):  # pragma: no cover - numba
    """Leg i's vertical foot step in the body and its rates: its offset less the body's."""
    return (offset[i] - scalars[LANDING_BODY], rate[i] - scalars[LANDING_RATE],
            acc[i] - scalars[LANDING_ACC])


@jit
def path_update(t, q, lo, td, nxt, path_times, path_table, path,
                holds):  # pragma: no cover - numba
    """The path hold at t (LandingCorrection(hold_path=True)).

    The walk's integral action on its planar drift, through the feet (after
    :func:`landing_update`, whose ``nxt`` it reads).

    The drift ``e`` is the body's measured x, y and yaw less the plan's (``path_table`` at
    t); the correction ``c`` integrates ``-e / tau``, its speed capped at ``vmax`` and its
    turn rate at ``wmax``: the corrected body path is the plan's plus ``c``. A stance leg's
    horizontal foot offset (world) is ``(c_td - c) + (psi_td - psi) z x r``, c_td and psi_td
    the correction at its touchdown and r its nominal foot in the body carried by the
    planned yaw: its foot stays where it landed while the legs carry the body by the
    correction's change, all stance legs alike (no leg fights another); a swing blends the
    offset it lifted off with to 0 (a quintic smoothstep in its phase), so that it lands
    where the corrected path puts it. Repeated at the same t it changes nothing.
    """
    if path[PATH_ON] == 0.0:
        return
    lerp_table(t, path_times, path_table, path[PATH_PX:PATH_PPSI + 1])
    rx = -(q[0] - path[PATH_PX]) / path[PATH_TAU]
    ry = -(q[1] - path[PATH_PY]) / path[PATH_TAU]
    speed = np.sqrt(rx * rx + ry * ry)
    if speed > path[PATH_VMAX]:
        rx = rx * (path[PATH_VMAX] / speed)
        ry = ry * (path[PATH_VMAX] / speed)
    yaw = np.arctan2(2.0 * (q[6] * q[5] + q[3] * q[4]), 1.0 - 2.0 * (q[4] * q[4] + q[5] * q[5]))
    turn = yaw - path[PATH_PPSI]
    turn = turn - 2.0 * np.pi * np.floor((turn + np.pi) / (2.0 * np.pi))  # to [-pi, pi)
    rpsi = -turn / path[PATH_TAU]
    if rpsi > path[PATH_WMAX]:
        rpsi = path[PATH_WMAX]
    elif rpsi < -path[PATH_WMAX]:
        rpsi = -path[PATH_WMAX]
    if path[PATH_STARTED] == 0.0:
        path[PATH_TPREV] = t
        path[PATH_STARTED] = 1.0
    h = t - path[PATH_TPREV]
    path[PATH_CX] += rx * h
    path[PATH_CY] += ry * h
    path[PATH_CPSI] += rpsi * h
    path[PATH_RX] = rx
    path[PATH_RY] = ry
    path[PATH_RPSI] = rpsi
    path[PATH_TPREV] = t
    cx, cy, cpsi = path[PATH_CX], path[PATH_CY], path[PATH_CPSI]
    c, s = np.cos(path[PATH_PPSI]), np.sin(path[PATH_PPSI])
    for i in range(holds.shape[0]):
        times_lo, times_td = lo[i], td[i]
        k = nxt[i]
        row = holds[i]
        # the nominal foot in the world's axes, about the body, turned a quarter (z x r)
        wx = -(s * row[HOLD_NX] + c * row[HOLD_NY])
        wy = c * row[HOLD_NX] - s * row[HOLD_NY]
        if _swinging(t, times_lo, times_td, k):
            if row[HOLD_SWING] == 0.0:  # liftoff: the offset it leaves with
                row[HOLD_LOX] = row[HOLD_TDX] - cx + (row[HOLD_TDPSI] - cpsi) * wx
                row[HOLD_LOY] = row[HOLD_TDY] - cy + (row[HOLD_TDPSI] - cpsi) * wy
                row[HOLD_SWING] = 1.0
            T = times_td[k] - times_lo[k]
            sw, dsw, ddsw = _smooth((t - times_lo[k]) / T)
            row[HOLD_OX] = row[HOLD_LOX] * (1.0 - sw)
            row[HOLD_OY] = row[HOLD_LOY] * (1.0 - sw)
            row[HOLD_VX] = -row[HOLD_LOX] * dsw / T
            row[HOLD_VY] = -row[HOLD_LOY] * dsw / T
            row[HOLD_AX] = -row[HOLD_LOX] * ddsw / (T * T)
            row[HOLD_AY] = -row[HOLD_LOY] * ddsw / (T * T)
        else:
            if row[HOLD_SWING] != 0.0:  # touchdown: where the corrected path is now
                row[HOLD_TDX] = cx
                row[HOLD_TDY] = cy
                row[HOLD_TDPSI] = cpsi
                row[HOLD_SWING] = 0.0
            row[HOLD_OX] = row[HOLD_TDX] - cx + (row[HOLD_TDPSI] - cpsi) * wx
            row[HOLD_OY] = row[HOLD_TDY] - cy + (row[HOLD_TDPSI] - cpsi) * wy
            row[HOLD_VX] = -rx - rpsi * wx
            row[HOLD_VY] = -ry - rpsi * wy
            row[HOLD_AX] = 0.0
            row[HOLD_AY] = 0.0


@inline
def _held(i, path, holds):  # pragma: no cover - numba
    """Whether leg i has a horizontal offset of the path hold (or a rate of one)."""
    if path[PATH_ON] == 0.0:
        return False
    row = holds[i]
    return not (row[HOLD_OX] == 0.0 and row[HOLD_OY] == 0.0 and row[HOLD_VX] == 0.0
                and row[HOLD_VY] == 0.0 and row[HOLD_AX] == 0.0 and row[HOLD_AY] == 0.0)


@jit
def landing_columns_due(t, offset, rate, acc, scalars, column_time, recompute,
                        request, path, holds):  # pragma: no cover - numba
    """request[i]: which of leg i's columns LandingCorrection.apply would compute at t.

    DUE_VERTICAL: J^+ e_z, every ``recompute`` while its vertical step is not 0;
    DUE_HORIZONTAL: the path hold's, every ``path[PATH_RECOMPUTE]`` while it holds.
    """
    any_leg = False
    for i in range(offset.shape[0]):
        request[i] = 0
    vertical = scalars[LANDING_ACTIVE] != 0.0
    if not vertical and path[PATH_ON] == 0.0:
        return False
    for i in range(offset.shape[0]):
        if vertical:
            dz, dzd, dzdd = _leg_step(i, offset, rate, acc, scalars)
            if not (dz == 0.0 and dzd == 0.0 and dzdd == 0.0) \
                    and abs(t - column_time[i]) >= recompute:
                request[i] += DUE_VERTICAL
        if _held(i, path, holds) and abs(t - holds[i, HOLD_CTIME]) >= path[PATH_RECOMPUTE]:
            request[i] += DUE_HORIZONTAL
        if request[i] != 0:
            any_leg = True
    return any_leg


@jit
def landing_apply(segments, offset, rate, acc, scalars, columns, q_d, v_d,
                  a_d, path, holds, h_columns):  # pragma: no cover - numba
    """LandingCorrection.apply: each leg's references moved by its offsets.

    Its vertical offset times J^+ e_z, and the path hold's horizontal offsets times
    J^+ e_x, J^+ e_y (world axes in the planned body frame, ``h_columns``).
    """
    vertical = scalars[LANDING_ACTIVE] != 0.0
    if not vertical and path[PATH_ON] == 0.0:
        return
    for i in range(offset.shape[0]):
        first, end = segments[i, 1], segments[i, 2]
        if vertical:
            dz, dzd, dzdd = _leg_step(i, offset, rate, acc, scalars)
            if not (dz == 0.0 and dzd == 0.0 and dzdd == 0.0):
                for j in range(end - first):
                    q_d[first + j] += dz * columns[i, j]
                    v_d[first + j] += dzd * columns[i, j]
                    a_d[first + j] += dzdd * columns[i, j]
        if _held(i, path, holds):
            row = holds[i]
            for j in range(end - first):
                q_d[first + j] += row[HOLD_OX] * h_columns[i, 0, j] \
                    + row[HOLD_OY] * h_columns[i, 1, j]
                v_d[first + j] += row[HOLD_VX] * h_columns[i, 0, j] \
                    + row[HOLD_VY] * h_columns[i, 1, j]
                a_d[first + j] += row[HOLD_AX] * h_columns[i, 0, j] \
                    + row[HOLD_AY] * h_columns[i, 1, j]


@jit
def robot_ticks(start, stop, dt, log_every, controllers, references, actuation, landing,
                plant, signals, logs, hardware, out):  # pragma: no cover - numba
    """Ticks [start, stop) of the robot's loop; returns the tick it stopped at (or ``stop``).

    The records (:class:`ControllerArrays`, :class:`References`, :class:`Actuation`,
    :class:`Landing`, :class:`PlantArrays`, :class:`Signals`, :class:`Logs`,
    :class:`Hardware`) are unpacked
    here, in their fields' order. ``signals.margin`` is lowered in place; the log arrays
    get rows from ``out[OUT_ROW]`` on. A controller's failure leaves
    ``out[OUT_STOP] = STOP_CONTROLLER`` with the leg and its status (the legs before it have
    run their tick, as in the Python loop); a non-finite plant state ``STOP_PLANT``, after
    the tick's log.
    """
    (segments, c_params, c_fuzzy, c_W, c_work, c_kp, c_kd, c_tables, c_consts, c_gravity,
     c_model, c_M, c_bias, hold_on, hold_next, hold_lo, hold_td) = controllers
    r_kind, r_scalars, r_times, r_coeffs, e_bounds = references
    (feed_on, feed_held, ff_times, ff_values, limits, rho_table, bias_table, table_start,
     brakes) = actuation
    (landing_on, l_lo, l_td, l_held, l_target, l_offset, l_rate, l_acc, l_swing, l_next,
     l_scalars, l_columns, l_column_time, l_recompute, l_request, l_apex, l_ground, l_mode,
     l_since, l_aim, l_before, l_gap, l_touch, l_feet, l_radius, l_shift, l_path_times,
     l_path_table, l_path, l_holds, l_h_columns) = landing
    (q, v, tau, substeps, tables, consts, env, work, contacts, points, law, hf_meta, heights,
     scratch, cout, parts, st, cmean, slip) = plant
    q_d, v_d, a_d, a_now, da_now, command, feed, applied, gap, margin = signals
    (foot_rows, log_t, log_q, log_v, log_command, log_tau, log_q_d, log_v_d, log_bound,
     log_force, log_body, control) = logs
    (hw_on, hw_params, hw_noise, hw_q_prev, hw_raw, hw_sensed, est_params, est_state,
     hw_delay, hw_head, hw_command, hw_delivered, hw_effort, hw_scratch, hw_rhs, hw_log,
     hw_known) = hardware
    nj = q_d.shape[0]
    nq = q.shape[0]
    nv = v.shape[0]
    n_legs = segments.shape[0]
    h = dt / substeps
    row = out[OUT_ROW]
    step, source = hw_params[0], int(hw_params[1])
    alpha, rate_step = hw_params[2], hw_params[3]
    hw_saturate, drives, fed = hw_params[4] != 0.0, hw_params[5] != 0.0, hw_params[6] != 0.0
    # what the laws read: the estimate (at 0) with hardware, the plant's joints (at 7, 6)
    q_src, v_src = q, v
    q_at, v_at = 7, 6
    if hw_on:
        q_src, v_src = hw_sensed[0], hw_sensed[1]
        q_at, v_at = 0, 0
    for n in range(start, stop):
        t = n * dt
        # 1. references
        for c in range(n_legs):
            first, end = segments[c, 1], segments[c, 2]
            if r_kind[c] == REF_CONSTANT:
                position = r_coeffs[c][0, 0]
                for i in range(end - first):
                    q_d[first + i] = position[i]
                    v_d[first + i] = 0.0
                    a_d[first + i] = 0.0
            else:
                low, high = r_scalars[c, 0], r_scalars[c, 1]
                s = low if low > t else t  # Python's min(max(t, start), end)
                s = high if high < s else s
                hermite_table(s, low, r_scalars[c, 2], r_times[c], r_coeffs[c],
                              q_d[first:end], v_d[first:end], a_d[first:end])
        if landing_on:
            # Python's parts first, before anything of this tick changes: the caller does
            # them and runs the tick again (the references are functions of t).
            if landing_liftoffs(t, l_lo, l_td, l_swing, l_next, l_request):
                out[OUT_ROW] = row
                out[OUT_STOP] = STOP_LIFTOFF
                return n
            for c in range(n_legs):  # the feet's contacts over the last step
                for r in range(l_feet.shape[1]):
                    l_feet[c, r] = cout[foot_rows[c], r]
            landing_update(t, l_lo, l_td, l_held, l_target, l_offset, l_rate, l_acc, l_swing,
                           l_next, l_scalars, l_apex, l_ground, l_mode, l_since, l_aim,
                           l_before, l_gap, l_feet, l_touch, l_radius, l_shift)
            path_update(t, q, l_lo, l_td, l_next, l_path_times, l_path_table, l_path, l_holds)
            if landing_columns_due(t, l_offset, l_rate, l_acc, l_scalars, l_column_time,
                                   l_recompute, l_request, l_path, l_holds):
                # update has run: run again at t it changes nothing (its swings are set)
                out[OUT_ROW] = row
                out[OUT_STOP] = STOP_COLUMN
                return n
            landing_apply(segments, l_offset, l_rate, l_acc, l_scalars, l_columns, q_d, v_d,
                          a_d, l_path, l_holds, l_h_columns)
        # 2. the measurement and the estimate; the envelopes and the laws, leg by leg
        if hw_on and n:
            sense(q[7:7 + nj], v[6:6 + nj], hw_noise[n], step, source, dt, hw_q_prev,
                  hw_raw[0], hw_raw[1])
            estimate(est_params, est_state, hw_raw[0], hw_raw[1], hw_sensed[0], hw_sensed[1])
        for c in range(n_legs):
            kind, first, end = segments[c, 0], segments[c, 1], segments[c, 2]
            bounds = e_bounds[c]
            exponential_bound(t, bounds[0], bounds[1], bounds[2], a_now[first:end],
                              da_now[first:end])
            params, buffers = c_params[c], c_work[c]
            params[Head.dt] = dt
            params[Head.t] = t
            if hold_on[c]:  # the Python loop's integral_holds, the same test
                k = _next_swing(t, hold_lo[c], hold_td[c], hold_next[c])
                hold_next[c] = k
                params[_INTEGRATING] = 1.0 if _swinging(t, hold_lo[c], hold_td[c], k) else 0.0
            qc, vc = q_src[q_at + first:q_at + end], v_src[v_at + first:v_at + end]
            M, b = c_M[c], c_bias[c]
            mass_and_bias(qc, vc, c_tables[c], c_consts[c], c_gravity[c], c_model[c], M, b)
            status = controller_tick(kind, qc, vc, q_d[first:end], v_d[first:end],
                                     a_d[first:end], M, b, params, c_fuzzy[c], c_W[c],
                                     buffers, c_kp[c], c_kd[c])
            if status != OK:
                out[OUT_ROW] = row
                out[OUT_STOP] = STOP_CONTROLLER
                out[OUT_LEG] = c
                out[OUT_STATUS] = status
                return n
            for i in range(end - first):
                command[first + i] = buffers[Row.TAU, i]
        # 3. margins (np.maximum's NaN rule: a NaN wins)
        for i in range(nj):
            gap[i] = abs(q[7 + i] - q_d[i]) / a_now[i]
        for c in range(n_legs):
            first, end = segments[c, 1], segments[c, 2]
            worst = gap[first]
            for i in range(first + 1, end):
                g = gap[i]
                if g > worst or g != g:
                    worst = g
            if 1.0 - worst < margin[c]:
                margin[c] = 1.0 - worst
        # 4. feed-forward, effort limits, faults (2), brakes
        if feed_on:
            lerp_table(t, ff_times, ff_values, feed)
            for i in range(nj):
                command[i] += feed[i]
        elif feed_held:
            for i in range(nj):
                command[i] += feed[i]
        for i in range(nj):
            x = command[i]
            if x < -limits[i]:
                x = -limits[i]
            if x > limits[i]:
                x = limits[i]
            command[i] = x
            control[n, i] = x
        k = n - table_start
        if hw_on:
            delay_push(hw_delay, hw_head, command, hw_command)
            if drives:
                actuate(hw_command, hw_delivered, alpha, rate_step, hw_effort, hw_saturate)
            else:
                for i in range(nj):
                    hw_delivered[i] = hw_command[i]
            if fed:
                for i in range(nj):
                    hw_known[i] = hw_delivered[i] - feed[i]
                for c in range(n_legs):
                    first, end = segments[c, 1], segments[c, 2]
                    width = end - first
                    model_input(est_params, est_state, first, c_M[c], c_bias[c],
                                hw_known[first:end], hw_scratch[:width, :width],
                                hw_rhs[:, :width])
            for i in range(nj):
                hw_log[n, i] = hw_delivered[i]
                applied[i] = rho_table[k, i] * hw_delivered[i]
                applied[i] += bias_table[k, i]
        else:
            for i in range(nj):
                applied[i] = rho_table[k, i] * command[i]
                applied[i] += bias_table[k, i]
        for r in range(brakes.shape[0]):
            j = int(brakes[r, 0])
            cap = brakes[r, 3]
            x = -brakes[r, 1] * (q[7 + j] - brakes[r, 4]) - brakes[r, 2] * v[6 + j]
            x = x if x > -cap else -cap  # Python's min(cap, max(-cap, x))
            applied[j] = x if x < cap else cap
        # 5. the log
        if n % log_every == 0:
            log_t[row] = t
            for r in range(nq):
                log_q[row, r] = q[r]
            for r in range(nv):
                log_v[row, r] = v[r]
            for i in range(nj):
                log_command[row, i] = command[i]
                log_tau[row, i] = applied[i]
                log_q_d[row, i] = q_d[i]
                log_v_d[row, i] = v_d[i]
                log_bound[row, i] = a_now[i]
            for c in range(foot_rows.shape[0]):
                for r in range(3):
                    log_force[row, c, r] = cout[foot_rows[c], r]
            log_body[row, 2] = l_scalars[LANDING_BODY] if landing_on else 0.0
            row += 1
        # 6. the plant
        for i in range(nj):
            tau[6 + i] = applied[i]
        finite = robot_step(h, substeps, q, v, tau, tables, consts, env, work, contacts,
                            points, law, hf_meta, heights, scratch, cout, parts, st, cmean)
        for c in range(slip.shape[0]):
            slip[c] += cout[c, 5] * dt
        if not finite:
            out[OUT_ROW] = row
            out[OUT_STOP] = STOP_PLANT
            return n
    out[OUT_ROW] = row
    return stop
