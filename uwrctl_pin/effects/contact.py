"""Seabed contact: unilateral compliant contact of foot points on a plane, as a PlantEffect.

For each contact point (a frame of the plant's model: a foot) at position p with velocity
pdot, against the seabed plane ``{x : n . x = h}`` moving tangentially at velocity w (a
treadmill under a rig's hip; zero for a still seabed):

* penetration ``delta = h - n . p`` and its rate ``deltadot = -n . (pdot - w)``;
* normal force, Hunt-Crossley: ``f_n = max(0, k delta^e (1 + d deltadot))`` for
  ``delta > 0``, else 0. It is continuous at touchdown (no jump at delta = 0, unlike a
  spring-dashpot), dissipates on impact and never pulls (the clip at 0 catches the
  rebound);
* friction (:class:`Friction`), with the slip velocity ``v_t`` (the tangential part of
  ``pdot - w``), always inside the friction cone ``|f_t| <= mu f_n``:

  - ``anchor`` (the default): an anchored tangential spring-damper, so that a loaded point
    inside its cone sticks. The anchor a is a point of the seabed (it moves with it at w),
    set where the point touches down; ``f_t = clip(-k_t (p - a)_t - d_t v_t, mu f_n)``
    (``(.)_t`` the part in the tangent plane, the clip scales the vector back onto the
    cone). The anchor is state, held fixed over an integration step's stages and updated
    once per step at its start: released where the point carries no normal force, set at
    the point where it first does, and, when the force leaves the cone while the spring
    alone exceeds it, dragged along the spring towards the point until the spring alone
    gives ``mu f_n``: a sliding point feels ``mu f_n`` (Coulomb's kinetic friction), a
    sticking one does not creep;
  - ``regularised`` (the law before 0.2, kept for comparison): ``f_t = -mu f_n v_t /
    sqrt(|v_t|^2 + eps^2)``, Coulomb's ``mu f_n`` when slipping faster than eps, but every
    loaded point creeps at a speed proportional to its tangential load below it;
* the force ``f = f_n n + f_t`` enters the plant as the generalized force ``J_p^T f``,
  J_p the point's translational Jacobian (``getFrameJacobian`` in ``LOCAL_WORLD_ALIGNED``).

Default sizing from the load W [N] the contact carries (:func:`contact_sized_for_load`):
the static penetration is ``delta_0`` (1 mm), ``k = W / delta_0^e``, and d gives the
linearised contact (stiffness ``e W / delta_0``, the load's mass ``W / g``) the damping
ratio zeta (0.2 by default: the foot, far lighter than the load, then still sees a
contact an explicit RK4 step of 0.5 ms integrates stably; docs/walking.md).

The anchor's spring-damper (:meth:`ContactModel.tangential_law`, docs/contact.md): the
stiffness is the normal law's linearisation at the nominal penetration,
``k_t = d f_n / d delta = e k delta_0^(e-1)`` (``e W / delta_0`` for the sized contact:
the tangential and normal stiffness alike under the nominal load), and the damping makes
the lightest foot point critically damped on it, ``d_t = 2 sqrt(k_t m_f)``, m_f the
smallest translational effective mass of the contact points (:func:`foot_effective_mass`,
``1 / lambda_max(J M^-1 J^T)``: the direction the foot is pushed most easily, the last link
turning about its joint). Its mode ``-sqrt(k_t / m_f)`` (double) then needs
``h sqrt(k_t / m_f) <= 2.785`` of an explicit RK4 step h, and the heavier modes (the body on
its feet) are slower and under-damped.

Logged per tick (``contact_<name>``, one row per point): ``force`` (k, 3) [N] in the world
frame, ``normal_force`` (k,), ``penetration`` (k,) [m], ``slip_speed`` (k,) [m/s] (the
tangential speed of the point relative to the seabed), ``slip`` (k,) [m] the slip distance
so far, ``position`` (k, 3) [m]. They are the values at the tick's last integration stage.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._kernels import jit
from ..exceptions import FootFrameError, ParameterError
from ..plants.effect import EffectHost, Kinematics, PlantEffect

__all__ = ["Seabed", "Friction", "ContactModel", "SeabedContact", "contact_sized_for_load",
           "foot_effective_mass", "contact_modes", "tangential_mode_rate", "friction_of",
           "point_force",
           "contact_force", "accumulate_point", "advance_slip", "stage_offset",
           "CONTACT_STATE_WIDTH", "STATE_FORCE",
           "STATE_NORMAL_FORCE", "STATE_DEPTH", "STATE_SLIP_SPEED", "STATE_SLIP",
           "STATE_POSITION", "STATE_ANCHOR", "LAW_WIDTH", "LAW_FRICTION",
           "LAW_TANGENTIAL_STIFFNESS", "LAW_TANGENTIAL_DAMPING", "FRICTION_ANCHOR",
           "FRICTION_REGULARISED", "ANCHOR_POINT", "ANCHOR_SET", "ANCHOR_LAG",
           "ANCHOR_WIDTH"]

#: Slots of a contact law's array (``law``: :meth:`ContactModel.law`): the Hunt-Crossley
#: stiffness, damping and exponent, mu, the regularisation's slip velocity, the friction
#: model's code and the anchor's tangential stiffness [N/m] and damping [N s/m].
LAW_FRICTION, LAW_TANGENTIAL_STIFFNESS, LAW_TANGENTIAL_DAMPING = 5, 6, 7
LAW_WIDTH = 8
#: The friction models' codes in ``law[LAW_FRICTION]``.
FRICTION_ANCHOR, FRICTION_REGULARISED = 0.0, 1.0
#: A point's anchor (``anchor`` of :func:`contact_force`, ANCHOR_WIDTH values): the anchor
#: [m, world] where the seabed was at the last update, whether it is set (1.0) or released
#: (0.0), and the time [s] the seabed moves it on at the next update (the step it was set
#: for).
ANCHOR_POINT, ANCHOR_SET, ANCHOR_LAG = 0, 3, 4
ANCHOR_WIDTH = 5

#: Columns of a contact point's state row (:meth:`SeabedContact.kernel_form` ``state``):
#: force (3) [N, world], normal force [N], depth [m] (negative above the seabed), slip speed
#: [m/s], slip distance [m], the point's position (3) [m, world], then its anchor
#: (ANCHOR_WIDTH columns from STATE_ANCHOR).
STATE_FORCE, STATE_NORMAL_FORCE, STATE_DEPTH, STATE_SLIP_SPEED, STATE_SLIP = 0, 3, 4, 5, 6
STATE_POSITION = 7
STATE_ANCHOR = 10
CONTACT_STATE_WIDTH = STATE_ANCHOR + ANCHOR_WIDTH


class Friction(enum.StrEnum):
    """The tangential law of the contact (module docstring).

    Attributes:
        ANCHOR: Anchored tangential spring-damper, clipped to the cone: sticks inside it,
            slides at ``mu f_n`` outside (the default).
        REGULARISED: Regularised Coulomb ``-mu f_n v_t / sqrt(|v_t|^2 + eps^2)``: creeps
            under any tangential load (the law before 0.2).
    """

    ANCHOR = "anchor"
    REGULARISED = "regularised"


_FRICTION_CODE = {Friction.ANCHOR: FRICTION_ANCHOR, Friction.REGULARISED: FRICTION_REGULARISED}


@jit
def point_force(p, velocity, height, normal, ground_velocity, stiffness, damping, exponent,
                mu, eps, force):  # pragma: no cover - numba
    """Contact force (3,) [N] of one point into ``force``; returns (depth, f_n, slip speed).

    Hunt-Crossley normal force and the regularised Coulomb friction (no state), on the
    plane ``normal . x = height`` moving at ``ground_velocity``.
    """
    depth = height - (normal[0] * p[0] + normal[1] * p[1] + normal[2] * p[2])
    r0 = velocity[0] - ground_velocity[0]
    r1 = velocity[1] - ground_velocity[1]
    r2 = velocity[2] - ground_velocity[2]
    rate = -(normal[0] * r0 + normal[1] * r1 + normal[2] * r2)
    force[0] = force[1] = force[2] = 0.0
    if depth <= 0.0:
        return depth, 0.0, 0.0
    fn = stiffness * depth ** exponent * (1.0 + damping * rate)
    if fn <= 0.0:
        return depth, 0.0, 0.0
    s0, s1, s2 = r0 + rate * normal[0], r1 + rate * normal[1], r2 + rate * normal[2]
    speed = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    scale = -mu * fn / math.sqrt(speed * speed + eps * eps)
    force[0] = fn * normal[0] + scale * s0
    force[1] = fn * normal[1] + scale * s1
    force[2] = fn * normal[2] + scale * s2
    return depth, fn, speed


@jit
def stage_offset(i, h):  # pragma: no cover - numba
    """The time [s] of RK4 stage i after its step's start: 0, h/2, h/2, h."""
    if i == 0:
        return 0.0
    if i == 3:
        return h
    return 0.5 * h


@jit
def _update_anchor(p, m, s0, s1, s2, limit, normal, ground_velocity, kt, dt, anchor,
                   step):  # pragma: no cover - numba
    """The anchor at a step's start (the point loaded, ``limit = mu f_n > 0``).

    Unset: set at the point p. Set: carried by the seabed over the last step, then the
    trial force ``-k_t e_t - d_t v_t`` of the stretch ``e = m - a`` (m the point's material
    position: p itself for a point contact); when it leaves the cone and the spring alone
    exceeds it, ``e_t`` is shortened along itself to ``mu f_n / k_t`` (the anchor dragged).
    The anchor is then put at ``p - e_t`` (the stretch kept, its material point now p), for
    a step of ``step`` [s].
    """
    if anchor[ANCHOR_SET] == 0.0:
        anchor[0] = p[0]
        anchor[1] = p[1]
        anchor[2] = p[2]
        anchor[ANCHOR_SET] = 1.0
        anchor[ANCHOR_LAG] = step
        return
    lag = anchor[ANCHOR_LAG]
    e0 = m[0] - (anchor[0] + ground_velocity[0] * lag)
    e1 = m[1] - (anchor[1] + ground_velocity[1] * lag)
    e2 = m[2] - (anchor[2] + ground_velocity[2] * lag)
    along = normal[0] * e0 + normal[1] * e1 + normal[2] * e2
    e0 -= along * normal[0]
    e1 -= along * normal[1]
    e2 -= along * normal[2]
    t0 = -kt * e0 - dt * s0
    t1 = -kt * e1 - dt * s1
    t2 = -kt * e2 - dt * s2
    if t0 * t0 + t1 * t1 + t2 * t2 > limit * limit:
        spring = kt * math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if spring > limit:
            scale = limit / spring
            e0 *= scale
            e1 *= scale
            e2 *= scale
    anchor[0] = p[0] - e0
    anchor[1] = p[1] - e1
    anchor[2] = p[2] - e2
    anchor[ANCHOR_LAG] = step


@jit
def contact_force(p, m, velocity, height, normal, ground_velocity, law, anchor, update, step,
                  tau, force):  # pragma: no cover - numba
    """Contact force (3,) [N] of one point into ``force``; returns (depth, f_n, slip speed).

    The module docstring's arithmetic on the plane ``normal . x = height`` moving at
    ``ground_velocity``: ``p`` the point touching (its depth), ``m`` its material point (p
    for a point contact; a rolling sphere's: the material point the anchor was set on,
    where it is now), ``velocity`` the material point's velocity, ``law`` (LAW_WIDTH) the
    law, ``anchor`` (ANCHOR_WIDTH) the point's anchor, updated first when ``update`` (a
    step's first stage; ``step`` [s] the step's length), ``tau`` [s] the stage's time
    after the step's start (the seabed's motion since the update). The regularised law's
    arithmetic is :func:`point_force`'s.
    """
    depth = height - (normal[0] * p[0] + normal[1] * p[1] + normal[2] * p[2])
    r0 = velocity[0] - ground_velocity[0]
    r1 = velocity[1] - ground_velocity[1]
    r2 = velocity[2] - ground_velocity[2]
    rate = -(normal[0] * r0 + normal[1] * r1 + normal[2] * r2)
    force[0] = force[1] = force[2] = 0.0
    fn = 0.0
    if depth > 0.0:
        fn = law[0] * depth ** law[2] * (1.0 + law[1] * rate)
    if fn <= 0.0:
        if update:
            anchor[ANCHOR_SET] = 0.0  # off the ground (or rebounding): released
        return depth, 0.0, 0.0
    s0, s1, s2 = r0 + rate * normal[0], r1 + rate * normal[1], r2 + rate * normal[2]
    speed = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    mu = law[3]
    if law[LAW_FRICTION] == FRICTION_REGULARISED:
        scale = -mu * fn / math.sqrt(speed * speed + law[4] * law[4])
        force[0] = fn * normal[0] + scale * s0
        force[1] = fn * normal[1] + scale * s1
        force[2] = fn * normal[2] + scale * s2
        return depth, fn, speed
    kt, dt = law[LAW_TANGENTIAL_STIFFNESS], law[LAW_TANGENTIAL_DAMPING]
    limit = mu * fn
    m0, m1, m2 = m[0], m[1], m[2]
    if update:
        _update_anchor(p, m, s0, s1, s2, limit, normal, ground_velocity, kt, dt, anchor, step)
        m0, m1, m2 = p[0], p[1], p[2]  # the anchor's material point is p from now on
    f0, f1, f2 = -dt * s0, -dt * s1, -dt * s2
    if anchor[ANCHOR_SET] != 0.0:
        e0 = m0 - (anchor[0] + ground_velocity[0] * tau)
        e1 = m1 - (anchor[1] + ground_velocity[1] * tau)
        e2 = m2 - (anchor[2] + ground_velocity[2] * tau)
        along = normal[0] * e0 + normal[1] * e1 + normal[2] * e2
        f0 -= kt * (e0 - along * normal[0])
        f1 -= kt * (e1 - along * normal[1])
        f2 -= kt * (e2 - along * normal[2])
    size = f0 * f0 + f1 * f1 + f2 * f2
    if size > limit * limit:
        scale = limit / math.sqrt(size)
        f0 *= scale
        f1 *= scale
        f2 *= scale
    force[0] = fn * normal[0] + f0
    force[1] = fn * normal[1] + f1
    force[2] = fn * normal[2] + f2
    return depth, fn, speed


@jit
def accumulate_point(J, p, v, height, normal, ground_velocity, law, anchor, update, step, tau,
                     force, out):  # pragma: no cover - numba
    """Add ``J_p^T f`` of one contact point to ``out``; J (6, nv) in LOCAL_WORLD_ALIGNED.

    A point contact (:func:`contact_force` with m = p). Returns (depth, f_n, slip speed);
    the force goes into ``force``.
    """
    nv = v.shape[0]
    velocity = np.zeros(3)
    for r in range(3):
        acc = 0.0
        for c in range(nv):
            acc += J[r, c] * v[c]
        velocity[r] = acc
    depth, fn, speed = contact_force(p, p, velocity, height, normal, ground_velocity, law,
                                     anchor, update, step, tau, force)
    if fn > 0.0:
        for c in range(nv):
            out[c] += J[0, c] * force[0] + J[1, c] * force[1] + J[2, c] * force[2]
    return depth, fn, speed


@jit
def advance_slip(state, dt):  # pragma: no cover - numba
    """The slip distance after a tick of dt [s]: each point's slip speed times dt added.

    ``state`` (k, CONTACT_STATE_WIDTH): the points' rows (:meth:`SeabedContact.kernel_form`).
    """
    for c in range(state.shape[0]):
        state[c, STATE_SLIP] += state[c, STATE_SLIP_SPEED] * dt


def _real_array(value: Any) -> np.ndarray | None:
    """``value`` as a float array; None when it is not real numbers (strings, complex)."""
    if isinstance(value, str | bytes):
        return None
    try:
        array = np.asarray(value)
        if array.dtype.kind not in "biuf":
            return None
        return array.astype(float)
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True)
class Seabed:
    """The seabed plane ``n . x = height`` in the plant's world frame.

    Attributes:
        height: Plane offset along the normal [m].
        normal: Unit normal (up), default +z.
        velocity: Tangential velocity of the seabed [m/s] (a treadmill), default still.
    """

    height: float = 0.0
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        n = _real_array(self.normal)
        if n is None or n.shape != (3,) or not np.all(np.isfinite(n)) \
                or np.linalg.norm(n) < 1e-12:
            raise ParameterError(f"seabed normal must be a non-zero 3-vector, got {self.normal!r}")
        if isinstance(self.height, bool) or not isinstance(self.height, numbers.Real) \
                or not math.isfinite(self.height):
            raise ParameterError(f"seabed height must be a finite number [m], got "
                                 f"{self.height!r}")
        n = n / np.linalg.norm(n)
        w = _real_array(self.velocity)
        if w is None or w.shape != (3,) or not np.all(np.isfinite(w)):
            raise ParameterError(f"seabed velocity must be a finite 3-vector, got "
                                 f"{self.velocity}")
        if abs(float(w @ n)) > 1e-12:
            raise ParameterError(f"seabed velocity {self.velocity} must be tangential "
                                 f"(orthogonal to the normal {tuple(n)})")
        object.__setattr__(self, "normal", tuple(n.tolist()))


@dataclass(frozen=True)
class ContactModel:
    """Hunt-Crossley normal force and the friction law (anchored by default).

    Attributes:
        stiffness: k [N/m^e].
        damping: d [s/m] (Hunt-Crossley's ``f_n = k delta^e (1 + d deltadot)``).
        exponent: e (1.5: Hertz's sphere on a plane; 1: linear).
        mu: Coulomb friction coefficient.
        slip_velocity: eps [m/s] of the regularised law (unused by the anchored one).
        friction: The tangential law (:class:`Friction`; a string is read as one).
        tangential_stiffness: k_t [N/m] of the anchored law; None: the normal law's
            linearisation at ``nominal_penetration``, ``e k delta_0^(e-1)``.
        tangential_damping: d_t [N s/m] of the anchored law; None: critical for the
            foot's effective mass the plant gives (``2 sqrt(k_t m_f)``,
            :meth:`tangential_law`).
        nominal_penetration: delta_0 [m], where k_t linearises the normal law (the sized
            contact's static penetration under its load).
    """

    stiffness: float
    damping: float
    exponent: float = 1.5
    mu: float = 0.5
    slip_velocity: float = 0.05
    friction: Friction = Friction.ANCHOR
    tangential_stiffness: float | None = None
    tangential_damping: float | None = None
    nominal_penetration: float = 1e-3

    def __post_init__(self):
        for name in ("stiffness", "exponent", "slip_velocity", "nominal_penetration"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and float(value) > 0):
                raise ParameterError(f"contact {name} must be > 0, got {value!r}")
        for name in ("damping", "mu"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value)
                    and float(value) >= 0):
                raise ParameterError(f"contact {name} must be >= 0, got {value!r}")
        for name in ("tangential_stiffness", "tangential_damping"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, numbers.Real)
                                          and not isinstance(value, bool)
                                          and math.isfinite(value) and float(value) >= 0):
                raise ParameterError(f"contact {name} must be >= 0 (or None: derived), got "
                                     f"{value!r}")
        object.__setattr__(self, "friction", friction_of(self.friction))

    def tangential_law(self, foot_mass: float | None = None) -> tuple[float, float]:
        """(k_t [N/m], d_t [N s/m]) of the anchored law.

        ``k_t = e k delta_0^(e-1)``: the slope ``d f_n / d delta`` of the normal law at the
        nominal penetration delta_0 (``e W / delta_0`` for a contact sized for the load W,
        :func:`contact_sized_for_load`). ``d_t = 2 sqrt(k_t m_f)``: the lightest foot point
        (``foot_mass`` m_f [kg], :func:`foot_effective_mass`) critically damped on k_t, the
        fastest tangential mode then the double root ``-sqrt(k_t / m_f)`` (an explicit RK4
        step h holds it while ``h sqrt(k_t / m_f) <= 2.785``). Given values win.

        Raises:
            ParameterError: d_t is to be derived and no (positive) foot mass is given.
        """
        e, d0 = self.exponent, self.nominal_penetration
        kt = (self.tangential_stiffness if self.tangential_stiffness is not None
              else e * self.stiffness * d0 ** (e - 1.0))
        if self.tangential_damping is not None:
            return float(kt), float(self.tangential_damping)
        if foot_mass is None or not (math.isfinite(foot_mass) and foot_mass > 0):
            raise ParameterError(f"the anchored friction's damping is critical for the "
                                 f"foot's effective mass, which must be > 0 kg, got "
                                 f"{foot_mass!r} (or give tangential_damping)")
        return float(kt), 2.0 * math.sqrt(kt * foot_mass)

    def for_foot(self, foot_mass: float | None) -> ContactModel:
        """This law with k_t and d_t resolved for the foot's effective mass (a copy).

        The regularised law keeps what it was given (it uses neither) when there is no foot
        mass; an infinite one (no point can move, or there is none) gets d_t = 0 (its
        friction moves nothing).
        """
        if foot_mass == math.inf and self.tangential_damping is None:
            # no point moves (or none is given): its friction moves nothing, undamped
            kt, _ = self.tangential_law(1.0)
            return dataclasses.replace(self, tangential_stiffness=kt, tangential_damping=0.0)
        usable = foot_mass is not None and math.isfinite(foot_mass) and foot_mass > 0
        if self.friction is not Friction.ANCHOR and self.tangential_damping is None \
                and not usable:
            return self
        kt, dt = self.tangential_law(foot_mass)
        return dataclasses.replace(self, tangential_stiffness=kt, tangential_damping=dt)

    def law(self) -> np.ndarray:
        """The law's array (LAW_WIDTH) for the kernels (:func:`contact_force`).

        Raises:
            ParameterError: The anchored law's d_t is not resolved (:meth:`for_foot`).
        """
        if self.friction is Friction.ANCHOR:
            kt, dt = self.tangential_law()
        else:  # unused by the regularised law
            kt = self.tangential_stiffness or 0.0
            dt = self.tangential_damping or 0.0
        return np.array([self.stiffness, self.damping, self.exponent, self.mu,
                         self.slip_velocity, _FRICTION_CODE[self.friction], kt, dt],
                        dtype=float)

    def describe(self) -> dict[str, Any]:
        """JSON-ready parameters."""
        return {"stiffness": self.stiffness, "damping": self.damping,
                "exponent": self.exponent, "mu": self.mu, "slip_velocity": self.slip_velocity,
                "friction": str(self.friction),
                "tangential_stiffness": self.tangential_stiffness,
                "tangential_damping": self.tangential_damping,
                "nominal_penetration": self.nominal_penetration}

    def force(self, point: ArrayLike, velocity: ArrayLike, seabed: Seabed,
              anchor: ArrayLike | None = None, foot_mass: float | None = None
              ) -> tuple[np.ndarray, float, float, float]:
        """(force (3,) [N], penetration [m], normal force [N], slip speed [m/s]) of a point.

        Args:
            point, velocity: The point's position [m] and velocity [m/s], world frame.
            seabed: The plane (its motion carries no anchor here: a single evaluation).
            anchor: The anchored law's anchor [m, world]; None: none yet (the point just
                touches: the damper alone).
            foot_mass: The foot's effective mass [kg] d_t is derived from (see
                :meth:`tangential_law`), unless this law gives d_t.
        """
        law = self.for_foot(foot_mass).law()
        state = np.zeros(ANCHOR_WIDTH)
        if anchor is not None:
            state[:3] = np.asarray(anchor, dtype=float)
            state[ANCHOR_SET] = 1.0
        force = np.zeros(3)
        p = np.asarray(point, dtype=float)
        depth, fn, speed = contact_force(
            p, p, np.asarray(velocity, dtype=float), float(seabed.height),
            np.array(seabed.normal), np.array(seabed.velocity), law, state, False, 0.0, 0.0,
            force)
        return force, depth, fn, speed


def friction_of(value: Any) -> Friction:
    """``value`` as a :class:`Friction` (its name or value, any case).

    Raises:
        ParameterError: Not one (the choices named).
    """
    if isinstance(value, Friction):
        return value
    if isinstance(value, str):
        try:
            return Friction(value.strip().lower())
        except ValueError:
            pass
    raise ParameterError(f"contact friction must be one of "
                         f"{', '.join(f.value for f in Friction)}, got {value!r}")


def contact_sized_for_load(load: float, penetration: float = 1e-3, exponent: float = 1.5,
                           damping_ratio: float = 0.2, gravity: float = 9.81,
                           mu: float = 0.5, slip_velocity: float = 0.05,
                           friction: Friction | str = Friction.ANCHOR) -> ContactModel:
    """A contact whose static penetration under ``load`` [N] is ``penetration`` [m].

    k = W / delta_0^e; the linearised stiffness ``e W / delta_0`` with the load's mass
    ``W / g`` gets the damping ratio zeta: ``c = 2 zeta sqrt(e W / delta_0 * W / g)`` and
    Hunt-Crossley's d = c / (k delta_0^e) = c / W. The anchored friction's k_t is the same
    linearised stiffness ``e W / delta_0`` (nominal penetration delta_0), its d_t critical for
    the foot the plant has (:meth:`ContactModel.tangential_law`).
    """
    if not (math.isfinite(load) and load > 0):
        raise ParameterError(f"contact load must be > 0 N, got {load!r}")
    if not (math.isfinite(penetration) and penetration > 0):
        raise ParameterError(f"contact penetration must be > 0 m, got {penetration!r}")
    # The inputs are named here, by the name the caller gave (a derived value's message,
    # "contact damping must be >= 0, got -12.37", named neither the key nor its value).
    for key, value, low, unit in (("damping_ratio", damping_ratio, 0.0, ""),
                                  ("exponent", exponent, None, ""),
                                  ("gravity", gravity, None, " m/s^2")):
        if not (isinstance(value, numbers.Real) and not isinstance(value, bool)
                and math.isfinite(value)
                and (value > 0 if low is None else value >= low)):
            raise ParameterError(f"contact {key} must be {'> 0' if low is None else '>= 0'}"
                                 f"{unit}, got {value!r}")
    stiffness = load / penetration ** exponent
    linear = exponent * load / penetration
    damping = 2.0 * damping_ratio * math.sqrt(linear * load / gravity) / load
    return ContactModel(stiffness=stiffness, damping=damping, exponent=exponent, mu=mu,
                        slip_velocity=slip_velocity, friction=friction_of(friction),
                        nominal_penetration=penetration)


def tangential_mode_rate(stiffness: float, damping: float, mass: float) -> float:
    """The largest |s| [1/s] of ``mass s^2 + damping s + stiffness = 0`` (a foot on the anchor).

    ``sqrt(k / m)`` when the roots are complex or double (the rule's critical damping),
    ``(d + sqrt(d^2 - 4 m k)) / (2 m)`` when over-damped; an explicit RK4 step h holds the
    mode while ``|s| h <= 2.785`` (``limits.RK4_STABILITY``).
    """
    disc = damping * damping - 4.0 * mass * stiffness
    if disc <= 0.0:
        return math.sqrt(stiffness / mass)
    return (damping + math.sqrt(disc)) / (2.0 * mass)


def foot_effective_mass(model: pin.Model, frames: Sequence[int],
                        offsets: ArrayLike | None = None,
                        q: ArrayLike | None = None) -> float:
    """The smallest translational effective mass [kg] of the contact points (the feet).

    Per point, ``m = 1 / lambda_max(J M(q)^-1 J^T)`` with J the point's translational
    Jacobian (world-aligned) and M the joint-space inertia (rigid bodies and armature; no
    added mass, so a wet foot is heavier than this): the least mass the point shows to a
    force in any direction (a direction it cannot move in shows none). The minimum over
    the points (inf for none, or none that moves). On a leg it is nearly the same in any
    posture (the last link turning about its joint: the crab's foot 0.366 kg at the neutral
    posture, 0.383 kg standing).

    Args:
        model: The plant's model.
        frames: The points' frame ids.
        offsets: Per point, a world-frame offset (k, 3) of the touching point from the
            frame (a foot sphere's ``-r n``); default none.
        q: The configuration; default the model's neutral one.
    """
    data = model.createData()
    q = pin.neutral(model) if q is None else np.asarray(q, dtype=float)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    d = np.zeros((len(frames), 3)) if offsets is None else np.asarray(offsets, dtype=float)
    smallest = math.inf
    for fid, offset in zip(frames, d.reshape(len(frames), 3), strict=True):
        J6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        # v_p = v + omega x d = v - [d]x omega
        J = J6[:3] - pin.skew(offset) @ J6[3:]
        try:
            G = J @ np.linalg.solve(M, J.T)
        except np.linalg.LinAlgError:
            G = J @ np.linalg.pinv(M) @ J.T
        largest = float(np.linalg.eigvalsh(0.5 * (G + G.T))[-1])
        if largest > 0:
            smallest = min(smallest, 1.0 / largest)
    return smallest


def contact_modes(model: pin.Model, frames: Sequence[int], contact: ContactModel,
                  loads: ArrayLike, offsets: ArrayLike | None = None,
                  q: ArrayLike | None = None) -> np.ndarray:
    """The modes s [1/s] (complex, 2 nv) of a robot standing on its contact points, linearised.

    Each point i carries ``loads[i]`` [N] along the world's vertical (a flat seabed): the
    normal law linearised there, stiffness ``k_n = e k delta_i^(e-1)`` and damping
    ``c_n = k delta_i^e d`` (``delta_i = (W_i / k)^(1/e)``: Hunt-Crossley's damping grows
    with the load), the anchored friction's ``k_t, d_t`` along the two horizontal axes
    (:meth:`ContactModel.tangential_law` for ``contact``'s resolved law). With J_i the
    point's translational Jacobian (world-aligned, the touching point ``-r n`` from the
    frame) and M the joint-space inertia of the whole model (the free flyer included), the
    linearised motion ``M x'' + D x' + K x = 0``, ``K = sum J_i^T diag(k_t, k_t, k_n) J_i``
    and likewise D, has the rates ``s``, the eigenvalues of ``[[0, I], [-M^-1 K, -M^-1 D]]``
    (returned). They are the modes an explicit integrator has to follow: the foot's
    effective mass alone (:func:`foot_effective_mass`) misses the light links coupled
    through the loaded, heavily damped normal contacts (go1 standing in air: an
    over-damped mode at 5,550 rad/s, where its lightest foot on the anchor shows 680).

    Closed form (tests): a free rigid body of mass m on one point at its centre of mass has
    the roots of ``m s^2 + c_n s + k_n`` and ``m s^2 + d_t s + k_t`` (and s = 0: its
    rotation is free).

    Args:
        model: A floating-base model (or any model: its M and Jacobians are used as given).
        frames: The points' frame ids.
        contact: The contact law (its tangential law resolved: ``for_foot``).
        loads: Per point, its normal load [N] (> 0; a point at 0 N is left out).
        offsets: Per point, the world offset of the touching point from its frame.
        q: The configuration; default the model's neutral one.
    """
    loads = np.asarray(loads, dtype=float).reshape(-1)
    if loads.size != len(frames) or not np.all(np.isfinite(loads)) or np.any(loads < 0):
        raise ParameterError(f"contact_mode_rate: one finite load >= 0 N per point "
                             f"({len(frames)}), got {loads.tolist()}")
    kt, dt = contact.tangential_law() if contact.friction is Friction.ANCHOR else (0.0, 0.0)
    data = model.createData()
    q = pin.neutral(model) if q is None else np.asarray(q, dtype=float)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    n = model.nv
    K, D = np.zeros((n, n)), np.zeros((n, n))
    d = np.zeros((len(frames), 3)) if offsets is None else np.asarray(offsets, dtype=float)
    e, k = contact.exponent, contact.stiffness
    for fid, offset, load in zip(frames, d.reshape(len(frames), 3), loads, strict=True):
        if load <= 0:
            continue
        delta = (load / k) ** (1.0 / e)
        kn = e * k * delta ** (e - 1.0)
        cn = load * contact.damping
        J6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        J = J6[:3] - pin.skew(offset) @ J6[3:]
        K += J.T @ np.diag([kt, kt, kn]) @ J
        D += J.T @ np.diag([dt, dt, cn]) @ J
    system = np.block([[np.zeros((n, n)), np.eye(n)],
                       [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    return np.linalg.eigvals(system)


class SeabedContact(PlantEffect):
    """Contact of the plant's foot points (frames) with the seabed.

    Args:
        points: Frame names of the contact points (feet), one or more.
        seabed: The plane (and its treadmill velocity).
        model: Contact law and its parameters; the anchored law's k_t and d_t, where not
            given, are resolved at :meth:`attach` for the lightest point's effective mass
            on the plant's model (:func:`foot_effective_mass` at its neutral
            configuration): :attr:`model` is then the resolved law.

    The anchors (:func:`contact_force`) are updated at the first stage of every RK4 step
    the plant announces (:meth:`begin_step`, the Pinocchio plant's); a plant that does not
    announce its steps (MuJoCo's passive callback) has them updated at its first call after
    each tick (:meth:`advance`), carried by the seabed over the time since.
    """

    name = "contact"
    kinematics = Kinematics.JACOBIANS  # frame Jacobians and placements on demand

    def __init__(self, points: Sequence[str] | str, seabed: Seabed, model: ContactModel):
        self.points = (points,) if isinstance(points, str) else tuple(points)
        if not self.points:
            raise ParameterError("seabed contact needs at least one contact point (frame)")
        if not isinstance(model, ContactModel):
            raise ParameterError(f"seabed contact model must be a ContactModel, got "
                                 f"{type(model).__name__}")
        self.seabed = seabed
        self.given_model = model
        self.model = model
        self.foot_mass: float | None = None
        self.normal = np.array(seabed.normal)
        self.ground_velocity = np.array(seabed.velocity)
        self._height = float(seabed.height)
        # One row per point (STATE_* columns): what is logged and the anchors, in one array
        # a compiled engine advances in place (kernel_form).
        self._state = np.zeros((len(self.points), CONTACT_STATE_WIDTH))
        self._ids: list[int] = []
        self._joints = np.zeros(0, dtype=np.int64)
        self._points = np.zeros((0, 3))
        self._generalized = np.zeros(0)
        self._law = np.zeros(LAW_WIDTH)
        # The stage of the announced step (None: no step announced), its length, and for a
        # plant announcing none: whether the next call updates and when the last did.
        self._stage: int | None = None
        self._h = 0.0
        self._announced = False
        self._pending = True
        self._anchored_at = 0.0

    def attach(self, leg: EffectHost) -> None:
        """Resolve the contact frames on the plant's model (and the law for its feet)."""
        model = leg.model
        missing = [p for p in self.points if not model.existFrame(p)]
        if missing:
            names = [f.name for f in model.frames][1:]
            raise FootFrameError(f"plant '{leg.name}' has no contact frame(s) "
                                 f"{', '.join(map(repr, missing))}; its frames: "
                                 f"{', '.join(names)}")
        self._ids = [model.getFrameId(p) for p in self.points]
        self._joints = np.array([model.frames[i].parentJoint for i in self._ids],
                                dtype=np.int64)
        self._points = np.array([model.frames[i].placement.translation for i in self._ids],
                                dtype=float).reshape(-1, 3)
        self._generalized = np.zeros(model.nv)
        given = self.given_model
        needs_mass = given.friction is Friction.ANCHOR and given.tangential_damping is None
        self.foot_mass = foot_effective_mass(model, self._ids) if needs_mass else None
        self.model = given.for_foot(self.foot_mass)
        self._law = self.model.law()
        self._announced = False

    def reset(self, t0: float) -> None:
        """Zero the slip distance and the logged values; release the anchors."""
        self._state[...] = 0.0
        self._stage = None
        self._pending = True
        self._anchored_at = float(t0)

    def begin_step(self, t: float, h: float) -> None:
        """The plant's next four calls are the stages of an RK4 step of h from t."""
        self._stage = 0
        self._h = float(h)
        self._announced = True

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """The contact's arrays for a compiled engine, or None.

        ``{"joints": (k,) the joint carrying each point, "points": (k, 3) the point in that
        joint's frame [m], "law": (LAW_WIDTH,) the law (:meth:`ContactModel.law`),
        "plane": (height, normal (3), seabed velocity (3)), "state": (k,
        CONTACT_STATE_WIDTH) the live logged values and anchors}``. An engine steps it as
        the Pinocchio plant does: the anchors updated at each RK4 step's first stage
        (:func:`~uwrctl_pin.plants.leg_kernel.contact_forces`). None before :meth:`attach`
        or for a subclass overriding any of the effect's methods (its own methods then run).
        """
        cls = type(self)
        if not self._ids or any(getattr(cls, name) is not getattr(SeabedContact, name)
                                for name in ("attach", "reset", "begin_step",
                                             "generalized_force", "added_inertia",
                                             "advance", "signals")):
            return None
        return {"joints": self._joints, "points": self._points, "law": self._law,
                "plane": np.array([self._height, *self.normal, *self.ground_velocity],
                                  dtype=float),
                "state": self._state}

    def _schedule(self, t: float) -> tuple[bool, float, float]:
        """(update, step, tau) of this call (see the class docstring)."""
        stage = self._stage
        if stage is not None:
            h = self._h
            self._stage = stage + 1 if stage < 3 else None
            return stage == 0, h, stage_offset(stage, h)
        if self._announced:  # a call between the plant's steps (a query): no update
            return False, 0.0, 0.0
        since = float(t) - self._anchored_at
        if self._pending:
            self._pending = False
            self._anchored_at = float(t)
            self._state[:, STATE_ANCHOR + ANCHOR_LAG] = since
            return True, 0.0, 0.0
        return False, 0.0, since

    def generalized_force(self, t, q, v, model, data):
        """Sum of ``J_p^T f`` over the contact points at the stage's kinematics."""
        out = self._generalized
        out[:] = 0.0
        law = self._law
        state = self._state
        update, step, tau = self._schedule(t)
        for i, fid in enumerate(self._ids):
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            p = pin.updateFramePlacement(model, data, fid).translation
            row = state[i]
            row[STATE_POSITION:STATE_POSITION + 3] = p
            depth, fn, speed = accumulate_point(
                J, p, v, self._height, self.normal, self.ground_velocity, law,
                row[STATE_ANCHOR:STATE_ANCHOR + ANCHOR_WIDTH], update, step, tau,
                row[STATE_FORCE:STATE_FORCE + 3], out)
            row[STATE_DEPTH], row[STATE_NORMAL_FORCE], row[STATE_SLIP_SPEED] = depth, fn, speed
        return out

    def advance(self, t: float, dt: float) -> None:
        """Accumulate the slip distance of the points in contact (:func:`advance_slip`)."""
        advance_slip(self._state, dt)
        self._pending = True

    def signals(self) -> dict[str, np.ndarray]:
        """Contact force, normal force, penetration, slip speed and distance, position."""
        state = self._state
        return {"force": state[:, STATE_FORCE:STATE_FORCE + 3].copy(),
                "normal_force": state[:, STATE_NORMAL_FORCE].copy(),
                "penetration": np.maximum(state[:, STATE_DEPTH], 0.0),
                "slip_speed": state[:, STATE_SLIP_SPEED].copy(),
                "slip": state[:, STATE_SLIP].copy(),
                "position": state[:, STATE_POSITION:STATE_POSITION + 3].copy()}

    def describe(self) -> dict:
        """Points, seabed and the contact law."""
        return {"effect": self.name, "points": list(self.points),
                "seabed": {"height": self.seabed.height, "normal": list(self.seabed.normal),
                           "velocity": list(self.seabed.velocity)},
                **self.model.describe(), "foot_mass": self.foot_mass}
