"""A robot at rest on a terrain: its standing pose, the feet that touch and their forces.

With its joints held at given angles the robot is one rigid body on sphere feet (radius
:meth:`~uwrctl_pin.robot.Robot.foot_radius`, centred on the foot frames). A foot's
clearance is that of its sphere above the terrain's local tangent plane below its centre,
``gap = (c_z - h(c_x, c_y)) n_z - r`` (the contact law's plane,
:mod:`uwrctl_pin.effects.terrain`). Its (submerged) weight acts at ``p_w``: the centre of
mass, and in water ``(m c - rho V c_B) / (m - rho V)`` (the weight and the buoyancy are one
vertical force ``(m - rho V) g`` there).

The rest pose is found as the body settles quasi-statically with its feet sticking (no
slip), the way a stool comes to rest on uneven ground:

1. level, with its origin at (x, y) and the given yaw, it is lowered until the first foot
   touches;
2. on one touching foot it tips about the horizontal axis through that foot's centre that
   gravity turns it about (perpendicular to the line from the foot to ``p_w``), on two
   about the line through their centres, the way that lowers ``p_w``, until the next foot
   touches (the smallest such angle: a 0.25 deg scan, then 60 bisections); the
   pivot spheres do not move, so they stay in touch exactly;
3. on three feet or more it rests when the vertical through ``p_w`` passes inside their
   support polygon (the convex hull of their contact points); else it tips over the
   polygon's edge that ``p_w`` is farthest outside, on the two feet of that edge (2).

It *stands* when it comes to rest within ``max_tilt`` of level. On a plane the crab's six
feet all touch and its body lies parallel to the plane; on a rough seabed three or more
touch. The feet's forces are the robot's static balance on the touching feet,
:meth:`~uwrctl_pin.robot.Robot.stance_torques` (its least-norm solution; the buoyancy as the
generalized force in water); a resting robot has a pushing solution (vertical forces in the
barycentric proportions of ``p_w``), but the least-norm one can pull on a foot (``pulling``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import ParameterError
from .terrain import Terrain

if TYPE_CHECKING:  # pragma: no cover
    from ..robot.robot import Robot

__all__ = ["TerrainStance", "stand_on_terrain", "convex_hull"]

#: [m] a foot closer than this to the terrain touches it.
TOUCH_TOLERANCE = 1e-7


@dataclass(frozen=True)
class TerrainStance:
    """The robot at rest on a terrain (see the module docstring).

    Attributes:
        q: The floating configuration at rest (Pinocchio's, nq).
        gaps: Each leg's foot clearance above the terrain [m] (0 where it touches).
        touching: The legs whose feet touch (gap below ``TOUCH_TOLERANCE``).
        weight_point: World point [m] where the (submerged) weight acts.
        support_margin: Distance [m] of the weight's vertical inside the support polygon
            (negative outside; -inf with fewer than three feet or collinear ones).
        stands: Whether the robot stands (it came to rest on three feet or more with the
            weight inside their polygon, within ``max_tilt``; it does not float).
        reason: Why it does not stand ("" when it does).
        forces: World force [N] of the ground on each touching foot,
            :meth:`Robot.stance_torques` (least norm; empty when it does not stand).
        tau: Joint torques [N m] holding the stance (empty when it does not stand).
        friction: |F_t| / F_n of each touching foot (the friction coefficient it needs;
            inf where the force pulls).
        pulling: Feet whose force (the least-norm balance) pulls on the ground: the robot
            still stands (its weight is inside the polygon, so vertical pushing forces
            balance it), but not with these forces.
        height_above_terrain: Body origin above the terrain below it [m].
    """

    q: np.ndarray
    gaps: dict[str, float]
    touching: tuple[str, ...]
    weight_point: np.ndarray
    support_margin: float
    stands: bool
    reason: str
    forces: dict[str, np.ndarray] = field(default_factory=dict)
    tau: np.ndarray = field(default_factory=lambda: np.zeros(0))
    friction: dict[str, float] = field(default_factory=dict)
    pulling: tuple[str, ...] = ()
    height_above_terrain: float = math.nan

    @property
    def height(self) -> float:
        """World height z [m] of the body frame's origin."""
        return float(self.q[2])

    @property
    def roll_pitch(self) -> tuple[float, float]:
        """Roll and pitch [rad] of the body (Pinocchio's rpy of the base rotation)."""
        rpy = pin.rpy.matrixToRpy(pin.Quaternion(self.q[6], *self.q[3:6]).matrix())
        return float(rpy[0]), float(rpy[1])


def _weight_point(robot: Robot, q0: np.ndarray, density: float) -> tuple[np.ndarray, float]:
    """p_w in the body frame and the (submerged) mass m - rho V [kg] at q0 (body at origin)."""
    data = robot.model.createData()
    com = np.array(pin.centerOfMass(robot.model, data, q0))
    mass = robot.total_mass
    if density == 0.0:
        return com, mass
    from .water import hydrodynamics_from_geometry

    if robot.collision_model is None:
        raise ParameterError(f"robot '{robot.name}' has no collision geometry: its buoyancy "
                             f"needs it (load it with geometry=True)")
    records = hydrodynamics_from_geometry(robot.model, robot.collision_model)
    volume = sum(r.volume for r in records)
    centre = sum((r.volume * np.asarray(data.oMi[r.joint].act(r.centre)) for r in records),
                 np.zeros(3)) / max(volume, 1e-300)
    submerged = mass - density * volume
    if submerged <= 0.0:
        return com, submerged
    return (mass * com - density * volume * centre) / submerged, submerged


def _buoyancy(robot: Robot, q: np.ndarray, density: float) -> np.ndarray | None:
    """The water's generalized static force at q (nv,), or None dry."""
    if density == 0.0:
        return None
    from .water import Water, WaterEffect

    effect = WaterEffect(Water(density))
    effect.attach(robot)
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    return effect.generalized_force(0.0, q, np.zeros(robot.nv), robot.model, data).copy()


def convex_hull(points: np.ndarray) -> np.ndarray | None:
    """Indices of the 2-D convex hull's vertices, counter-clockwise (None if collinear).

    Andrew's monotone chain: the core dependencies have no hull (SciPy's is not one of
    them), and a robot has a handful of feet.
    """
    order = sorted(range(len(points)), key=lambda i: (points[i, 0], points[i, 1]))

    def cross(o: int, a: int, b: int) -> float:
        return float((points[a, 0] - points[o, 0]) * (points[b, 1] - points[o, 1])
                     - (points[a, 1] - points[o, 1]) * (points[b, 0] - points[o, 0]))

    def chain(indices: list[int]) -> list[int]:
        out: list[int] = []
        for i in indices:
            while len(out) >= 2 and cross(out[-2], out[-1], i) <= 1e-12:
                out.pop()
            out.append(i)
        return out[:-1]

    hull = chain(order) + chain(order[::-1])
    return np.array(hull) if len(hull) >= 3 else None


class _Settling:
    """The quasi-static settling of a rigid body on sphere feet (see the module docstring)."""

    def __init__(self, feet: np.ndarray, radii: np.ndarray, weight: np.ndarray,
                 terrain: Terrain, max_tilt: float) -> None:
        self.P, self.r, self.p_w, self.terrain = feet, radii, weight, terrain
        self.max_tilt = max_tilt

    def centres(self, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        return self.P @ R.T + t

    def normals(self, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        C = self.centres(R, t)
        return self.terrain.normal(C[:, 0], C[:, 1])

    def gaps(self, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Each sphere's clearance above the local tangent plane below its centre [m]."""
        C = self.centres(R, t)
        h, n = self.terrain.height(C[:, 0], C[:, 1]), self.terrain.normal(C[:, 0], C[:, 1])
        return (C[:, 2] - h) * n[:, 2] - self.r

    def margin(self, R: np.ndarray, t: np.ndarray) -> tuple[float, tuple[int, int] | None]:
        """The weight's support margin and the hull edge it is farthest outside (or None)."""
        touching = np.flatnonzero(self.gaps(R, t) < TOUCH_TOLERANCE)
        contacts = (self.centres(R, t) - self.r[:, None] * self.normals(R, t))[touching, :2]
        w = (R @ self.p_w + t)[:2]
        if len(contacts) < 3:
            return -math.inf, None
        hull = convex_hull(contacts)
        if hull is None:  # collinear feet
            return -math.inf, None
        # Signed distances of w outside each edge (counter-clockwise: the inside on the left).
        a, b = contacts[hull], contacts[np.roll(hull, -1)]
        edge_dir = (b - a) / np.linalg.norm(b - a, axis=1)[:, None]
        outside = edge_dir[:, 1] * (w[0] - a[:, 0]) - edge_dir[:, 0] * (w[1] - a[:, 1])
        k = int(np.argmax(outside))
        edge = (int(touching[hull[k]]), int(touching[np.roll(hull, -1)[k]]))
        return float(-outside[k]), edge

    def _rotated(self, R: np.ndarray, t: np.ndarray, A: np.ndarray, u: np.ndarray,
                 angle: float) -> tuple[np.ndarray, np.ndarray]:
        Q = pin.AngleAxis(angle, u).matrix()
        return Q @ R, A + Q @ (t - A)

    def run(self, R: np.ndarray, t: np.ndarray, lower_only: bool = False
            ) -> tuple[np.ndarray, np.ndarray, str]:
        """Lower the body, then pivot it on its touching feet until it rests.

        Returns the pose and why it does not rest ("" when it does).
        """
        g = self.gaps(R, t)
        n_z = self.normals(R, t)[:, 2]
        t = t - np.array([0.0, 0.0, float(np.min(g / n_z))])  # gap is linear in z here
        if lower_only:
            return R, t, ""
        for _ in range(4 * len(self.P) + 8):
            g = self.gaps(R, t)
            touching = [int(k) for k in np.flatnonzero(g < TOUCH_TOLERANCE)]
            C = self.centres(R, t)
            w = R @ self.p_w + t
            if len(touching) >= 3:
                margin, edge = self.margin(R, t)
                if margin > 0.0:
                    return R, t, ""
                if edge is None:  # collinear: pivot on the two farthest apart
                    pts = C[touching]
                    i, j = np.unravel_index(np.argmax(np.linalg.norm(
                        pts[:, None] - pts[None], axis=-1)), (len(pts), len(pts)))
                    edge = (touching[int(i)], touching[int(j)])
                pivots = list(edge)
            else:
                pivots = touching
            A = C[pivots[0]]
            if len(pivots) == 1:  # tip about the horizontal axis gravity turns it about
                d = w - A
                u = np.array([-d[1], d[0], 0.0])
                if np.linalg.norm(u) < 1e-12:
                    u = np.array([1.0, 0.0, 0.0])  # balanced on one foot: tip either way
            else:
                u = C[pivots[1]] - A
            u = u / np.linalg.norm(u)
            if np.cross(u, w - A)[2] > 0.0:  # turn the way that lowers the weight
                u = -u
            free = [k for k in range(len(self.P)) if k not in pivots]
            angle = self._first_touch(R, t, A, u, free)
            if angle is None:
                return R, t, (f"it tips over (no foot touches within "
                              f"{math.degrees(self.max_tilt):.3g} deg of turning)")
            R, t = self._rotated(R, t, A, u, angle)
            rpy = pin.rpy.matrixToRpy(R)
            if max(abs(rpy[0]), abs(rpy[1])) >= self.max_tilt:
                return R, t, f"it tips over (tilt beyond {math.degrees(self.max_tilt):.3g} deg)"
        return R, t, "no rest pose found (the settling did not end)"

    def _first_touch(self, R: np.ndarray, t: np.ndarray, A: np.ndarray, u: np.ndarray,
                     free: list[int]) -> float | None:
        """The smallest turn [rad] about (A, u) at which a free foot touches, or None."""
        step = math.radians(0.25)
        previous = 0.0
        for k in range(1, int(self.max_tilt / step) + 2):
            angle = k * step
            if np.min(self.gaps(*self._rotated(R, t, A, u, angle))[free]) <= 0.0:
                low, high = previous, angle
                for _ in range(60):  # bisection to the touch
                    mid = 0.5 * (low + high)
                    if np.min(self.gaps(*self._rotated(R, t, A, u, mid))[free]) <= 0.0:
                        high = mid
                    else:
                        low = mid
                return high if np.min(self.gaps(*self._rotated(
                    R, t, A, u, high))[free]) > -TOUCH_TOLERANCE else low
            previous = angle
        return None


def stand_on_terrain(robot: Robot, terrain: Terrain,
                     angles: Mapping[str, float] | Sequence[float] | None = None,
                     position: tuple[float, float] = (0.0, 0.0), yaw: float = 0.0,
                     density: float = 0.0, max_tilt: float = math.radians(45.0)
                     ) -> TerrainStance:
    """The robot's rest pose on ``terrain`` with its joints at ``angles`` (module docstring).

    Args:
        robot: The robot.
        terrain: The seabed.
        angles: Joint angles (as :meth:`Robot.configuration`); default the robot's standing
            angles.
        position: (x, y) [m] of the body frame's origin when it is let down (level); the
            settling tips it about its feet from there (they do not slip).
        yaw: Heading [rad] of the body.
        density: Water density [kg/m^3] (0: dry); needs the robot's collision geometry.
        max_tilt: Largest roll or pitch [rad]; a body tipping beyond it does not stand.

    Raises:
        ParameterError: A non-finite position or yaw, a negative density, a robot without
            collision geometry in water, or a terrain that is not a Terrain.
    """
    if not isinstance(terrain, Terrain):
        raise ParameterError(f"terrain must be a Terrain, got {type(terrain).__name__}")
    px, py = (float(c) for c in position)
    if not all(math.isfinite(c) for c in (px, py, float(yaw))):
        raise ParameterError(f"position and yaw must be finite, got {position!r}, {yaw!r}")
    if not (math.isfinite(density) and density >= 0.0):
        raise ParameterError(f"water density must be a finite number >= 0, got {density!r}")
    if not 0.0 < max_tilt < 0.5 * math.pi:
        raise ParameterError(f"max_tilt must be in (0, pi/2) rad, got {max_tilt!r}")
    values = robot.standing_angles if angles is None else angles
    q0 = robot.configuration(values)
    legs = list(robot.legs)
    feet = robot.foot_positions(q0)
    P = np.array([feet[leg] for leg in legs])  # body frame (the body is at the origin)
    r = np.array([robot.foot_radius(leg) for leg in legs])
    p_w, submerged = _weight_point(robot, q0, density)

    reason = ""
    if submerged <= 0.0:
        reason = f"it floats: its buoyancy is at least its weight ({submerged:.4g} kg)"
    settle = _Settling(P, r, p_w, terrain, max_tilt)
    R, t, settled = settle.run(pin.rpy.rpyToMatrix(0.0, 0.0, float(yaw)),
                               np.array([px, py, 0.0]), lower_only=bool(reason))
    reason = reason or settled
    q = robot.configuration(values, base=pin.SE3(R, t))
    g = settle.gaps(R, t)
    touching = tuple(leg for leg, gap in zip(legs, g, strict=True) if gap < TOUCH_TOLERANCE)
    normals = settle.normals(R, t)
    weight_point = R @ p_w + t
    margin = settle.margin(R, t)[0]
    if not reason and len(touching) < 3:
        reason = f"only {len(touching)} feet touch"
    if not reason and margin <= 0.0:
        reason = (f"its weight falls {-margin:.3g} m outside the support polygon of "
                  f"{', '.join(touching)}")
    forces: dict[str, np.ndarray] = {}
    tau = np.zeros(0)
    friction: dict[str, float] = {}
    if not reason:
        tau, forces = robot.stance_torques(q, stance=touching,
                                           generalized_force=_buoyancy(robot, q, density))
        for k, leg in enumerate(legs):
            if leg in forces:
                fn = float(forces[leg] @ normals[k])
                ft = float(np.linalg.norm(forces[leg] - fn * normals[k]))
                friction[leg] = ft / fn if fn > 0 else math.inf
    return TerrainStance(
        q=q, gaps={leg: max(float(gap), 0.0) if gap < TOUCH_TOLERANCE else float(gap)
                   for leg, gap in zip(legs, g, strict=True)},
        touching=touching, weight_point=weight_point, support_margin=margin,
        stands=not reason, reason=reason,
        forces=forces, tau=tau, friction=friction,
        pulling=tuple(leg for leg, ratio in friction.items() if ratio == math.inf),
        height_above_terrain=float(q[2] - terrain.height(q[0], q[1])))
