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
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import FootFrameError, ParameterError
from .effects import PlantEffect

__all__ = ["Seabed", "ContactModel", "SeabedContact", "contact_sized_for_load"]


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
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
            raise ParameterError(f"seabed normal must be a non-zero 3-vector, got {self.normal}")
        if not math.isfinite(self.height):
            raise ParameterError(f"seabed height must be finite, got {self.height!r}")
        n = n / np.linalg.norm(n)
        w = np.asarray(self.velocity, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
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
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(f"contact {name} must be > 0, got {value!r}")
        for name in ("damping", "mu"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"contact {name} must be >= 0, got {value!r}")

    def force(self, depth: float, depth_rate: float, slip_velocity: np.ndarray,
              normal: np.ndarray) -> tuple[np.ndarray, float]:
        """(contact force (3,) [N], normal force [N]) at one point."""
        if depth <= 0.0:
            return np.zeros(3), 0.0
        fn = self.stiffness * depth ** self.exponent * (1.0 + self.damping * depth_rate)
        if fn <= 0.0:
            return np.zeros(3), 0.0
        speed2 = float(slip_velocity @ slip_velocity)
        ft = -self.mu * fn / math.sqrt(speed2 + self.slip_velocity ** 2) * slip_velocity
        return fn * normal + ft, fn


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

    def __init__(self, points: Sequence[str] | str, seabed: Seabed, model: ContactModel):
        self.points = (points,) if isinstance(points, str) else tuple(points)
        if not self.points:
            raise ParameterError("seabed contact needs at least one contact point (frame)")
        self.seabed = seabed
        self.model = model
        self.normal = np.array(seabed.normal)
        self.ground_velocity = np.array(seabed.velocity)
        k = len(self.points)
        self._force, self._fn = np.zeros((k, 3)), np.zeros(k)
        self._depth, self._slip_speed = np.zeros(k), np.zeros(k)
        self._slip, self._position = np.zeros(k), np.zeros((k, 3))
        self._ids: list[int] = []
        self._generalized = np.zeros(0)

    def attach(self, leg) -> None:
        """Resolve the contact frames on the plant's model."""
        model = leg.model
        missing = [p for p in self.points if not model.existFrame(p)]
        if missing:
            names = [f.name for f in model.frames][1:]
            raise FootFrameError(f"plant '{leg.name}' has no contact frame(s) "
                                 f"{', '.join(map(repr, missing))}; its frames: "
                                 f"{', '.join(names)}")
        self._ids = [model.getFrameId(p) for p in self.points]
        self._generalized = np.zeros(model.nv)

    def reset(self, t0: float) -> None:
        """Zero the slip distance and the logged values."""
        for array in (self._force, self._fn, self._depth, self._slip_speed, self._slip,
                      self._position):
            array[...] = 0.0

    def generalized_force(self, t, q, v, model, data):
        """Sum of ``J_p^T f`` over the contact points at the stage's kinematics."""
        out = self._generalized
        out[:] = 0.0
        n, w = self.normal, self.ground_velocity
        for i, fid in enumerate(self._ids):
            p = data.oMf[fid].translation
            velocity = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            relative = velocity - w
            depth = self.seabed.height - float(n @ p)
            rate = -float(n @ relative)
            slip = relative + rate * n
            force, fn = self.model.force(depth, rate, slip, n)
            self._position[i] = p
            self._depth[i] = depth
            self._fn[i] = fn
            self._force[i] = force
            self._slip_speed[i] = float(np.linalg.norm(slip)) if fn > 0 else 0.0
            if fn > 0.0:
                J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
                out += J[:3].T @ force
        return out

    def advance(self, t: float, dt: float) -> None:
        """Accumulate the slip distance of the points in contact."""
        self._slip += self._slip_speed * dt

    def signals(self) -> dict[str, np.ndarray]:
        """Contact force, normal force, penetration, slip speed and distance, position."""
        return {"force": self._force.copy(), "normal_force": self._fn.copy(),
                "penetration": np.maximum(self._depth, 0.0),
                "slip_speed": self._slip_speed.copy(), "slip": self._slip.copy(),
                "position": self._position.copy()}

    def describe(self) -> dict:
        """Points, seabed and the contact law."""
        m = self.model
        return {"effect": self.name, "points": list(self.points),
                "seabed": {"height": self.seabed.height, "normal": list(self.seabed.normal),
                           "velocity": list(self.seabed.velocity)},
                "stiffness": m.stiffness, "damping": m.damping, "exponent": m.exponent,
                "mu": m.mu, "slip_velocity": m.slip_velocity}
