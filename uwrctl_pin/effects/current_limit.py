"""The physical limit of a robot standing in a current: drag, friction, tipping, V_crit.

A robot standing still on its feet in a steady current ``V d`` (d a horizontal unit vector)
feels, besides the ground's contact forces, only non-contact forces: its weight ``m g`` at
the centre of mass, the water's buoyancy ``rho V g`` at the centre of buoyancy and the
water's drag on every link (``WaterEffect``: per-link quadratic drag from the collision
geometry, docs/underwater.md), at rest ``v = 0``. Their sum is the force ``F`` and moment
the feet must hold. Two ways to lose the footing, both closed forms of those forces:

* **sliding**: the feet's Coulomb friction holds the tangential part of ``F`` while
  ``|F_t| <= mu F_n``, ``F_n = -F . n`` the load pressing the ground along its normal n
  (on flat ground ``F_n = W_sub - L``: the submerged weight less the water's lift, the
  upward part of its force on the links). The friction the feet can hold is ``mu F_n``;
* **tipping**: the robot stays on its support polygon (the convex hull of its feet's
  contact points) while, about every edge of the hull, the moment of the non-contact
  forces turns it inwards. The overturning moment is the drag's moment about the worst
  edge, the restoring moment that of the weight less buoyancy (the lever of the submerged
  weight to the edge).

The critical current ``V_crit`` is the smallest speed at which either holds no longer,
found by bisection on the water model itself (the drag need not be exactly quadratic); the
one that binds first is named. It is the line a walk in a current cannot cross by its
controllers alone: a walking robot lifts feet, so its real limit is lower (fewer feet,
a smaller polygon); :func:`current_limit` with ``feet=`` gives it for any stance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import ParameterError
from ..robot.robot import Robot
from .terrain import FlatTerrain, Terrain
from .terrain_stance import convex_hull

__all__ = ["CurrentLimit", "LimitedBy", "current_limit", "MAX_CURRENT"]

#: The fastest current searched [m/s]; beyond it the limit is reported as not reached.
MAX_CURRENT = 20.0

#: Bisection tolerance on the critical current [m/s].
_TOLERANCE = 1e-4


class LimitedBy(StrEnum):
    """What loses the footing first as the current rises."""

    SLIDING = "sliding"
    TIPPING = "tipping"
    FLOATING = "floating"  # no submerged weight: nothing holds the feet down at any current
    NOTHING = "nothing"  # neither up to MAX_CURRENT


@dataclass(frozen=True)
class CurrentLimit:
    """The statics of a robot standing in a current (module docstring). Forces in N.

    Attributes:
        speed: The current evaluated [m/s]; ``direction``: its unit direction (world).
        weight, buoyancy, submerged_weight: m g, rho V g, their difference [N].
        drag: The water's force on the standing robot along the current [N].
        lift: Its upward part [N].
        normal_load: The load pressing the feet onto the ground along its normal [N].
        friction: ``mu`` times it: the tangential force the feet can hold [N].
        tangential: The tangential force they must hold (drag plus the weight's share
            along a slope) [N].
        overturning_moment: The drag's moment about the worst edge of the support polygon
            [N m]; ``restoring_moment``: the submerged weight's about the same edge.
        edge: The two feet of that edge.
        critical_sliding, critical_tipping: The current at which each is reached [m/s]
            (inf: not up to :data:`MAX_CURRENT`).
        critical: The smaller; ``limited_by``: which.
        mu: The friction coefficient used.
        added_mass: The base's translational added mass along the world's x, y, z [kg]
            (the water a body accelerating along each must move with it).
    """

    speed: float
    direction: tuple[float, float, float]
    mu: float
    weight: float
    buoyancy: float
    submerged_weight: float
    drag: float
    lift: float
    normal_load: float
    friction: float
    tangential: float
    overturning_moment: float
    restoring_moment: float
    edge: tuple[str, str]
    critical_sliding: float
    critical_tipping: float
    critical: float
    limited_by: LimitedBy
    added_mass: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (inf as None)."""
        out: dict[str, Any] = {}
        for key, value in self.__dict__.items():
            if isinstance(value, float) and not math.isfinite(value):
                value = None
            out[key] = str(value) if isinstance(value, StrEnum) else value
        out["edge"] = list(self.edge)
        out["direction"] = list(self.direction)
        out["added_mass"] = list(self.added_mass)
        return out

    def summary(self) -> str:
        """Lines for ``uwrctl info``."""
        crit = "not reached" if not math.isfinite(self.critical) \
            else f"{self.critical:.3f} m/s ({self.limited_by})"
        slide = "not reached" if not math.isfinite(self.critical_sliding) \
            else f"{self.critical_sliding:.3f} m/s"
        tip = "not reached" if not math.isfinite(self.critical_tipping) \
            else f"{self.critical_tipping:.3f} m/s"
        return "\n".join([
            f"current {self.speed:g} m/s along {_fmt(self.direction)}: drag {self.drag:.1f} N"
            f" along it, lift {self.lift:.1f} N",
            f"  weight {self.weight:.1f} N, buoyancy {self.buoyancy:.1f} N, submerged "
            f"{self.submerged_weight:.1f} N; feet press {self.normal_load:.1f} N",
            f"  friction the feet can hold mu x {self.normal_load:.1f} N = "
            f"{self.friction:.1f} N (mu {self.mu:g}) against {self.tangential:.1f} N",
            f"  overturning moment {self.overturning_moment:.1f} N m against a restoring "
            f"{self.restoring_moment:.1f} N m (edge {self.edge[0]}-{self.edge[1]})",
            f"  critical current {crit}: sliding at {slide}, tipping at {tip}"])


def _fmt(v: Sequence[float]) -> str:
    return "[" + ", ".join(f"{x:.3g}" for x in v) + "]"


def current_limit(robot: Robot, speed: float, *, direction: Sequence[float] = (1.0, 0.0, 0.0),
                  density: float = 1025.0, mu: float = 0.5, terrain: Terrain | None = None,
                  q: np.ndarray | None = None, feet: Sequence[str] | None = None
                  ) -> CurrentLimit:
    """The statics of ``robot`` standing at ``q`` in a current of ``speed`` along ``direction``.

    Args:
        robot: The robot (its collision geometry gives the water's drag and buoyancy).
        speed: The current's speed [m/s] (>= 0).
        direction: Its direction (world; the horizontal part is used).
        density: Water density [kg/m^3] (> 0).
        mu: The feet's friction coefficient.
        terrain: The ground (its normal under the body; default flat).
        q: The standing configuration (default ``robot.standing_configuration()`` on the
            terrain's height under the body).
        feet: The legs whose feet stand (default every leg).

    Raises:
        ParameterError: A bad speed, direction, density or mu, unknown feet, fewer than
            three feet or collinear ones (no support polygon), no collision geometry.
    """
    from .water import ConstantCurrent, Water, WaterEffect

    speed = _number("speed", speed, 0.0)
    density = _number("density", density, 0.0, strict=True)
    mu = _number("mu", mu, 0.0, strict=True)
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d[:2]) < 1e-12:
        raise ParameterError(f"direction must be a finite 3-vector with a horizontal part, "
                             f"got {direction!r:.60}")
    d = np.array([d[0], d[1], 0.0]) / np.linalg.norm(d[:2])
    if robot.collision_model is None or robot.collision_model.ngeoms == 0:
        raise ParameterError(f"robot '{robot.name}' has no collision geometry: the water's "
                             f"drag and buoyancy need it")
    legs = tuple(robot.legs if feet is None else feet)
    unknown = [leg for leg in legs if leg not in robot.legs]
    if unknown:
        raise ParameterError(f"feet name unknown leg '{unknown[0]}'; legs: "
                             f"{', '.join(robot.legs)}")
    terrain = terrain if terrain is not None else FlatTerrain()
    if q is None:
        ground = float(terrain.height(np.array([0.0]), np.array([0.0]))[0])
        q = robot.standing_configuration(ground=ground)
    q = robot.check_configuration(q)
    normal = np.asarray(terrain.normal(np.array([q[0]]), np.array([q[1]])),
                        dtype=float).reshape(-1)[:3]
    normal = normal / np.linalg.norm(normal)

    model = robot.model
    data = model.createData()
    pin.centerOfMass(model, data, q)
    com = np.array(data.com[0])
    gravity = np.asarray(model.gravity.linear, dtype=float)
    mass = robot.total_mass
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    base = np.array(q[:3])
    positions = robot.foot_positions(q)
    points = np.array([positions[leg] - robot.foot_radius(leg) * np.array([0.0, 0.0, 1.0])
                       for leg in legs])
    if len(legs) < 3:
        raise ParameterError(f"a support polygon needs three feet or more, got {len(legs)}")
    hull = convex_hull(points[:, :2])
    if hull is None:
        raise ParameterError(f"the feet {', '.join(legs)} are collinear: no support polygon")

    records: list[Any] = []

    def water_wrench(v_current: float) -> tuple[np.ndarray, np.ndarray]:
        """The water's force and moment about the world origin on the robot at rest."""
        effect = WaterEffect(Water(density=density,
                                   current=ConstantCurrent(tuple(v_current * d))),
                             records=records[0] if records else None)
        effect.attach(robot)
        if not records:  # the links' hydrodynamics from the geometry once
            records.append(effect.records)
        wdata = model.createData()
        pin.computeJointJacobians(model, wdata, q)
        tau = np.asarray(effect.generalized_force(0.0, q, np.zeros(model.nv), model, wdata))
        # a free flyer's generalized force: the base's spatial force in its local frame
        f, n = R @ tau[:3], R @ tau[3:6]
        return f, n + np.cross(base, f)

    f_still, n_still = water_wrench(0.0)  # buoyancy (the water at rest)
    # The base's translational added mass (world axes): the water the body must push to
    # accelerate; the free flyer's rows of the added inertia are in the base's frame.
    effect = WaterEffect(Water(density=density), records=records[0])
    effect.attach(robot)
    wdata = model.createData()
    pin.computeJointJacobians(model, wdata, q)
    effect.generalized_force(0.0, q, np.zeros(model.nv), model, wdata)
    added_inertia = effect.added_inertia(q, model, wdata)
    added = np.zeros(3) if added_inertia is None else np.diag(
        R @ np.asarray(added_inertia)[:3, :3] @ R.T).copy()
    weight_f = mass * gravity
    weight_n = np.cross(com, weight_f)

    def statics(v_current: float) -> dict[str, Any]:
        f_w, n_w = water_wrench(v_current)
        drag_f, drag_n = f_w - f_still, n_w - n_still
        force = weight_f + f_w
        pressing = -float(force @ normal)
        tangential = float(np.linalg.norm(force - (force @ normal) * normal))
        # About each hull edge a -> b (counter-clockwise: the polygon on its left, so a
        # positive rotation about u = b - a lifts the inside, u x (z x u) = z): a moment
        # about the edge with M . u > 0 tips the robot over it. The weight less buoyancy
        # inside the polygon gives M . u < 0, the restoring moment -M . u.
        edges = []
        for k in range(len(hull)):
            ia, ib = int(hull[k]), int(hull[(k + 1) % len(hull)])
            a, b = points[ia], points[ib]
            axis = (b - a) / np.linalg.norm(b - a)
            outward = float((drag_n - np.cross(a, drag_f)) @ axis)
            restoring = -float(((weight_n + n_still) - np.cross(a, weight_f + f_still))
                               @ axis)
            edges.append((outward - restoring, outward, restoring, (legs[ia], legs[ib])))
        tips = max(e[0] for e in edges) > 0.0
        # the edge reported: the one the current pushes over hardest (the downstream one;
        # in still water the one with the least restoring moment)
        worst = max(edges, key=lambda e: (e[1], -e[2])) if v_current > 0 \
            else min(edges, key=lambda e: e[2])
        return {"drag": float(drag_f @ d), "lift": float(drag_f[2]), "pressing": pressing,
                "tangential": tangential, "slides": tangential > mu * max(pressing, 0.0)
                or pressing <= 0.0, "tips": tips, "overturning": worst[1],
                "restoring": worst[2], "edge": worst[3]}

    here = statics(speed)
    weight = mass * float(np.linalg.norm(gravity))
    buoyancy = float(f_still @ -gravity / max(np.linalg.norm(gravity), 1e-300))
    still = statics(0.0)

    def critical(key: str) -> float:
        if still[key]:
            return 0.0
        low, high = 0.0, 1.0
        while not statics(high)[key]:
            low, high = high, 2.0 * high
            if high > MAX_CURRENT:
                if not statics(MAX_CURRENT)[key]:
                    return math.inf
                high = MAX_CURRENT
                break
        while high - low > _TOLERANCE:
            mid = 0.5 * (low + high)
            if statics(mid)[key]:
                high = mid
            else:
                low = mid
        return 0.5 * (low + high)

    sliding, tipping = critical("slides"), critical("tips")
    crit = min(sliding, tipping)
    if weight - buoyancy <= 0.0:
        limited = LimitedBy.FLOATING
    elif not math.isfinite(crit):
        limited = LimitedBy.NOTHING
    else:
        limited = LimitedBy.SLIDING if sliding <= tipping else LimitedBy.TIPPING
    return CurrentLimit(
        speed=speed, direction=(float(d[0]), float(d[1]), 0.0), mu=mu, weight=weight,
        buoyancy=buoyancy, submerged_weight=weight - buoyancy, drag=here["drag"],
        lift=here["lift"], normal_load=here["pressing"],
        friction=mu * max(here["pressing"], 0.0), tangential=here["tangential"],
        overturning_moment=here["overturning"], restoring_moment=here["restoring"],
        edge=here["edge"], critical_sliding=sliding, critical_tipping=tipping,
        critical=crit, limited_by=limited,
        added_mass=(float(added[0]), float(added[1]), float(added[2])))


def _number(name: str, value: object, low: float, strict: bool = False) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r:.40}") from None
    if not math.isfinite(x) or x < low or (strict and x <= low) or isinstance(value, bool):
        raise ParameterError(f"{name} must be a finite number {'>' if strict else '>='} "
                             f"{low:g}, got {value!r:.40}")
    return x
