"""Seabed contact: unilateral compliant contact of foot points on a plane, as a PlantEffect.

For each contact point (a frame of the plant's model: a foot) at position p with velocity
pdot, against the seabed plane ``{x : n . x = h}`` moving tangentially at velocity w (a
treadmill under a rig's hip; zero for a still seabed):

* penetration ``delta = h - n . p`` and its rate ``deltadot = -n . (pdot - w)``;
* normal force, Hunt-Crossley: ``f_n = max(0, k delta^e (1 + d deltadot))`` for
  ``delta > 0``, else 0. It is continuous at touchdown (no jump at delta = 0, unlike a
  spring-dashpot), dissipates on impact and never pulls (the clip at 0 catches the
  rebound);
* friction, regularised Coulomb: ``f_t = -mu f_n v_t / sqrt(|v_t|^2 + eps^2)`` with the
  slip velocity ``v_t`` (the tangential part of ``pdot - w``): always inside the friction
  cone ``|f_t| <= mu f_n``, equal to Coulomb's ``mu f_n`` when slipping faster than eps;
* the force ``f = f_n n + f_t`` enters the plant as the generalized force ``J_p^T f``,
  J_p the point's translational Jacobian (``getFrameJacobian`` in ``LOCAL_WORLD_ALIGNED``).

Default sizing from the load W [N] the contact carries (:func:`contact_sized_for_load`):
the static penetration is ``delta_0`` (1 mm), ``k = W / delta_0^e``, and d gives the
linearised contact (stiffness ``e W / delta_0``, the load's mass ``W / g``) the damping
ratio zeta (0.2 by default: the foot, far lighter than the load, then still sees a
contact an explicit RK4 step of 0.5 ms integrates stably; docs/walking.md).

Logged per tick (``contact_<name>``, one row per point): ``force`` (k, 3) [N] in the world
frame, ``normal_force`` (k,), ``penetration`` (k,) [m], ``slip_speed`` (k,) [m/s],
``slip`` (k,) [m] the slip distance so far, ``position`` (k, 3) [m]. They are the values
at the tick's last integration stage.
"""

from __future__ import annotations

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

__all__ = ["Seabed", "ContactModel", "SeabedContact", "contact_sized_for_load", "point_force",
           "accumulate_point", "advance_slip", "CONTACT_STATE_WIDTH", "STATE_FORCE",
           "STATE_NORMAL_FORCE", "STATE_DEPTH", "STATE_SLIP_SPEED", "STATE_SLIP", "STATE_POSITION"]

#: Columns of a contact point's state row (:meth:`SeabedContact.kernel_form` ``state``):
#: force (3) [N, world], normal force [N], depth [m] (negative above the seabed), slip speed
#: [m/s], slip distance [m] and the point's position (3) [m, world].
STATE_FORCE, STATE_NORMAL_FORCE, STATE_DEPTH, STATE_SLIP_SPEED, STATE_SLIP = 0, 3, 4, 5, 6
STATE_POSITION = 7
CONTACT_STATE_WIDTH = 10


@jit
def point_force(p, velocity, height, normal, ground_velocity, stiffness, damping, exponent,
                mu, eps, force):  # pragma: no cover - numba
    """Contact force (3,) [N] of one point into ``force``; returns (depth, f_n, slip speed).

    The arithmetic of the module docstring: Hunt-Crossley normal force, regularised Coulomb
    friction, on the plane ``normal . x = height`` moving at ``ground_velocity``.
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
def accumulate_point(J, p, v, height, normal, ground_velocity, stiffness, damping, exponent,
                     mu, eps, force, out):  # pragma: no cover - numba
    """Add ``J_p^T f`` of one contact point to ``out``; J (6, nv) in LOCAL_WORLD_ALIGNED.

    Returns (depth, f_n, slip speed); the force goes into ``force``.
    """
    nv = v.shape[0]
    velocity = np.zeros(3)
    for r in range(3):
        acc = 0.0
        for c in range(nv):
            acc += J[r, c] * v[c]
        velocity[r] = acc
    depth, fn, speed = point_force(p, velocity, height, normal, ground_velocity, stiffness,
                                   damping, exponent, mu, eps, force)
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
    """Hunt-Crossley normal force and regularised Coulomb friction.

    Attributes:
        stiffness: k [N/m^e].
        damping: d [s/m] (Hunt-Crossley's ``f_n = k delta^e (1 + d deltadot)``).
        exponent: e (1.5: Hertz's sphere on a plane; 1: linear).
        mu: Coulomb friction coefficient.
        slip_velocity: eps [m/s] of the friction's regularisation.
    """

    stiffness: float
    damping: float
    exponent: float = 1.5
    mu: float = 0.5
    slip_velocity: float = 0.05

    def __post_init__(self):
        for name in ("stiffness", "exponent", "slip_velocity"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and float(value) > 0):
                raise ParameterError(f"contact {name} must be > 0, got {value!r}")
        for name in ("damping", "mu"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value)
                    and float(value) >= 0):
                raise ParameterError(f"contact {name} must be >= 0, got {value!r}")

    def force(self, point: ArrayLike, velocity: ArrayLike,
              seabed: Seabed) -> tuple[np.ndarray, float, float, float]:
        """(force (3,) [N], penetration [m], normal force [N], slip speed [m/s]) of a point.

        Args:
            point, velocity: The point's position [m] and velocity [m/s], world frame.
            seabed: The plane.
        """
        force = np.zeros(3)
        depth, fn, speed = point_force(
            np.asarray(point, dtype=float), np.asarray(velocity, dtype=float),
            float(seabed.height), np.array(seabed.normal), np.array(seabed.velocity),
            self.stiffness, self.damping, self.exponent, self.mu, self.slip_velocity, force)
        return force, depth, fn, speed


def contact_sized_for_load(load: float, penetration: float = 1e-3, exponent: float = 1.5,
                           damping_ratio: float = 0.2, gravity: float = 9.81,
                           mu: float = 0.5, slip_velocity: float = 0.05) -> ContactModel:
    """A contact whose static penetration under ``load`` [N] is ``penetration`` [m].

    k = W / delta_0^e; the linearised stiffness ``e W / delta_0`` with the load's mass
    ``W / g`` gets the damping ratio zeta: ``c = 2 zeta sqrt(e W / delta_0 * W / g)`` and
    Hunt-Crossley's d = c / (k delta_0^e) = c / W.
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
                        slip_velocity=slip_velocity)


class SeabedContact(PlantEffect):
    """Contact of the plant's foot points (frames) with the seabed.

    Args:
        points: Frame names of the contact points (feet), one or more.
        seabed: The plane (and its treadmill velocity).
        model: Contact law and its parameters.
    """

    name = "contact"
    kinematics = Kinematics.JACOBIANS  # frame Jacobians and placements on demand

    def __init__(self, points: Sequence[str] | str, seabed: Seabed, model: ContactModel):
        self.points = (points,) if isinstance(points, str) else tuple(points)
        if not self.points:
            raise ParameterError("seabed contact needs at least one contact point (frame)")
        self.seabed = seabed
        self.model = model
        self.normal = np.array(seabed.normal)
        self.ground_velocity = np.array(seabed.velocity)
        self._height = float(seabed.height)
        # One row per point (STATE_* columns): what is logged, in one array a compiled
        # engine advances in place (kernel_form).
        self._state = np.zeros((len(self.points), CONTACT_STATE_WIDTH))
        self._ids: list[int] = []
        self._joints = np.zeros(0, dtype=np.int64)
        self._points = np.zeros((0, 3))
        self._generalized = np.zeros(0)

    def attach(self, leg: EffectHost) -> None:
        """Resolve the contact frames on the plant's model."""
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

    def reset(self, t0: float) -> None:
        """Zero the slip distance and the logged values."""
        self._state[...] = 0.0

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """The contact's arrays for a compiled engine, or None.

        ``{"joints": (k,) the joint carrying each point, "points": (k, 3) the point in that
        joint's frame [m], "law": (stiffness, damping, exponent, mu, slip velocity) of the
        Hunt-Crossley law with regularised Coulomb friction, "plane": (height, normal (3),
        seabed velocity (3)), "state": (k, CONTACT_STATE_WIDTH) the live logged values}``.
        None before :meth:`attach` or for a subclass overriding any of the effect's methods
        (its own methods then run).
        """
        cls = type(self)
        if not self._ids or any(getattr(cls, name) is not getattr(SeabedContact, name)
                                for name in ("attach", "reset", "generalized_force",
                                             "added_inertia", "advance", "signals")):
            return None
        m = self.model
        return {"joints": self._joints, "points": self._points,
                "law": np.array([m.stiffness, m.damping, m.exponent, m.mu, m.slip_velocity],
                                dtype=float),
                "plane": np.array([self._height, *self.normal, *self.ground_velocity],
                                  dtype=float),
                "state": self._state}

    def generalized_force(self, t, q, v, model, data):
        """Sum of ``J_p^T f`` over the contact points at the stage's kinematics."""
        out = self._generalized
        out[:] = 0.0
        m = self.model
        state = self._state
        for i, fid in enumerate(self._ids):
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            p = pin.updateFramePlacement(model, data, fid).translation
            row = state[i]
            row[STATE_POSITION:STATE_POSITION + 3] = p
            depth, fn, speed = accumulate_point(
                J, p, v, self._height, self.normal, self.ground_velocity, m.stiffness,
                m.damping, m.exponent, m.mu, m.slip_velocity,
                row[STATE_FORCE:STATE_FORCE + 3], out)
            row[STATE_DEPTH], row[STATE_NORMAL_FORCE], row[STATE_SLIP_SPEED] = depth, fn, speed
        return out

    def advance(self, t: float, dt: float) -> None:
        """Accumulate the slip distance of the points in contact (:func:`advance_slip`)."""
        advance_slip(self._state, dt)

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
        m = self.model
        return {"effect": self.name, "points": list(self.points),
                "seabed": {"height": self.seabed.height, "normal": list(self.seabed.normal),
                           "velocity": list(self.seabed.velocity)},
                "stiffness": m.stiffness, "damping": m.damping, "exponent": m.exponent,
                "mu": m.mu, "slip_velocity": m.slip_velocity}
