"""A robot at rest on a terrain: its standing pose, the feet that touch and their forces.

With its joints held at given angles the robot is one rigid body on point feet (spheres of
:meth:`~uwrctl_pin.robot.Robot.foot_radius` on the foot frames). Placed above (x, y) with a
given yaw and let down, it comes to rest where its potential energy is least with no foot
in the ground: the rest pose minimises the height of the point where its (submerged) weight
acts,

    min over (z, roll, pitch) of  e_z . (R p_w + t)   subject to   gap_f(z, roll, pitch) >= 0,

with ``p_w`` the centre of mass in the body frame (in water ``(m c - rho V c_B) / (m - rho
V)``, the centre of mass and of buoyancy combined: the weight and the buoyancy are then one
vertical force ``(m - rho V) g`` there) and ``gap_f`` the clearance of foot f's sphere
above the terrain's local tangent plane, ``(c_z - h(c_x, c_y)) n_z - r`` (the contact law's
plane, :mod:`uwrctl_pin.effects.terrain`), with ``t`` such that the weight point stays above
the given (x, y) (the feet slide over the terrain without friction while the body settles;
a fixed body origin instead would let it lean on two feet, held sideways). It is solved by
SLSQP (SciPy), and by COBYLA then SLSQP where a kink of the terrain under a foot stalls
SLSQP (a step's edge, a cell edge of the bilinear grid). On a plane the
crab's six feet all touch and the body lies parallel to it; on a rough seabed three or more
touch. The robot *stands* when at least three feet touch and the vertical through ``p_w``
passes inside their support polygon (the convex hull of their contact points), at a tilt
below ``max_tilt`` (the classical static criterion), and the feet's forces from the robot's
static balance, :meth:`~uwrctl_pin.robot.Robot.stance_torques` on the touching feet (with
the buoyancy as the generalized force in water; its least-norm solution), push on every
foot. On a rough seabed the frictionless settling can end with the weight just outside the
polygon (the local normals are tilted): reported as not standing, with the reason.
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

__all__ = ["TerrainStance", "stand_on_terrain"]

#: [m] a foot closer than this to the terrain touches it.
TOUCH_TOLERANCE = 1e-4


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
        stands: Whether the robot stands (three feet or more, the weight inside, the tilt
            below the limit, the pose found).
        reason: Why it does not stand ("" when it does).
        forces: World force [N] of the ground on each touching foot (empty when it does
            not stand).
        tau: Joint torques [N m] holding the stance (empty when it does not stand).
        friction: |F_t| / F_n of each touching foot (the friction coefficient it needs).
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


def _support_margin(points: np.ndarray, point: np.ndarray) -> float:
    """Signed distance of ``point`` (2,) inside the convex hull of ``points`` (k, 2)."""
    if len(points) < 3:
        return -math.inf
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except QhullError:  # collinear feet
        return -math.inf
    return float(-np.max(hull.equations[:, :2] @ point + hull.equations[:, 2]))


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
        position: (x, y) [m] the weight point stays above (the centre of mass, dry); the
            body's origin is where the rest pose puts it (above it when level).
        yaw: Heading [rad] of the body.
        density: Water density [kg/m^3] (0: dry); needs the robot's collision geometry.
        max_tilt: Largest roll or pitch [rad] searched; a rest pose at it does not stand.

    Raises:
        ParameterError: A non-finite position or yaw, a negative density, a robot without
            collision geometry in water, or a terrain that is not a Terrain.
    """
    from scipy.optimize import minimize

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

    def pose(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # The weight point stays above (px, py): the body pivots on its feet instead of
        # sliding (a fixed body origin would let it lean on two feet, held sideways).
        R = pin.rpy.rpyToMatrix(float(x[1]), float(x[2]), float(yaw))
        w = R @ p_w
        return R, np.array([px - w[0], py - w[1], float(x[0])])

    def gaps(x: np.ndarray) -> np.ndarray:
        R, t = pose(x)
        C = P @ R.T + t
        h, n = terrain.height(C[:, 0], C[:, 1]), terrain.normal(C[:, 0], C[:, 1])
        return (C[:, 2] - h) * n[:, 2] - r

    def height(x: np.ndarray) -> float:
        R, t = pose(x)
        return float((R @ p_w + t)[2])

    def support(x: np.ndarray) -> tuple[tuple[str, ...], np.ndarray, float]:
        """The touching legs, every foot's normal and the weight's support margin at x."""
        R, t = pose(x)
        C = P @ R.T + t
        normals = terrain.normal(C[:, 0], C[:, 1])
        g = gaps(x)
        touching = tuple(leg for leg, gap in zip(legs, g, strict=True)
                         if gap < TOUCH_TOLERANCE)
        contacts = np.array([C[k] - r[k] * normals[k] for k, leg in enumerate(legs)
                             if leg in touching]).reshape(-1, 3)
        w = R @ p_w + t
        return touching, normals, _support_margin(contacts[:, :2], w[:2])

    start = np.zeros(3)
    start[0] = -float(np.min(gaps(start)) / terrain.normal(px, py)[2])  # lowest foot touches
    start[0] -= float(np.min(gaps(start)))  # exact on a level patch, close elsewhere
    reason = ""
    if submerged <= 0.0:
        x, reason = start, f"it floats: its buoyancy is at least its weight ({submerged:.4g} kg)"
    else:
        tilt = (-max_tilt, max_tilt)
        bounds = [(None, None), tilt, tilt]
        constraints = [{"type": "ineq", "fun": gaps}]

        def slsqp(x0: np.ndarray) -> np.ndarray:
            return minimize(height, x0, method="SLSQP", bounds=bounds, constraints=constraints,
                            options={"ftol": 1e-12, "maxiter": 200}).x

        def cobyla(x0: np.ndarray) -> np.ndarray:
            return minimize(height, x0, method="COBYLA", bounds=bounds, constraints=constraints,
                            options={"tol": 1e-10, "maxiter": 5000, "rhobeg": 0.01}).x

        def score(x: np.ndarray) -> tuple[bool, bool, float]:
            return (bool(np.min(gaps(x)) > -1e-7), support(x)[2] > 0.0, -height(x))

        x = slsqp(start)
        if not all(score(x)[:2]):
            # A kink of the terrain under a foot (a step's edge, a cell's edge of the
            # bilinear grid) can stall SLSQP short of the rest pose (it stops on two
            # feet, or with the weight outside): derivative-free COBYLA, then SLSQP again.
            again = slsqp(cobyla(start))
            x = max((x, again), key=score)
        if not score(x)[0]:
            reason = "no rest pose found (the feet stay in the ground)"
        elif max(abs(x[1]), abs(x[2])) >= max_tilt - 1e-6:
            reason = f"it tips over (tilt reaches {math.degrees(max_tilt):.3g} deg)"
    R, t = pose(x)
    q = robot.configuration(values, base=pin.SE3(R, t))
    g = gaps(x)
    touching, normals, margin = support(x)
    weight_point = R @ p_w + t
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
        pulling = []
        for k, leg in enumerate(legs):
            if leg in forces:
                fn = float(forces[leg] @ normals[k])
                ft = float(np.linalg.norm(forces[leg] - fn * normals[k]))
                friction[leg] = ft / fn if fn > 0 else math.inf
                if fn <= 0.0:
                    pulling.append(f"{leg} ({fn:.3g} N)")
        if pulling:
            reason = (f"the balancing foot forces (Robot.stance_torques, least norm) pull on "
                      f"{', '.join(pulling)}")
            forces, tau, friction = {}, np.zeros(0), {}
    return TerrainStance(
        q=q, gaps={leg: max(float(gap), 0.0) if gap < TOUCH_TOLERANCE else float(gap)
                   for leg, gap in zip(legs, g, strict=True)},
        touching=touching, weight_point=weight_point, support_margin=margin,
        stands=not reason, reason=reason,
        forces=forces, tau=tau, friction=friction,
        height_above_terrain=float(q[2] - terrain.height(q[0], q[1])))
