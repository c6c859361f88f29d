"""Leg clearance: coal distances between the legs' shapes, and what the envelope guarantees.

The paper constrains each leg's tracking error "such that the legs will not collide with
each other" (Sect. 1; the envelope a(t) of (46) is that constraint). This module measures
the claim on a :class:`~uwrctl_pin.robot.Robot`'s collision model:

* :class:`LegClearance` builds the collision pairs of a robot (a ``pinocchio.GeometryModel``
  with ``CollisionPair`` s) and asks coal (``pin.computeDistances``) for their distances at a
  configuration or along a run: every link of a leg against every link of each
  neighbouring leg, and every link of each leg against the body (:class:`PairRules`);
* :func:`envelope_clearance` bounds from below the clearance of ANY motion whose joints stay
  within their envelopes around a reference, ``d_ref(t) - delta_a(t) - delta_b(t)`` per
  pair, and :func:`guaranteed_width` the uniform envelope width at which that bound stays
  positive (issue 24, item 7).

Distances are between the collision shapes in metres; coal reports a negative distance (the
penetration depth) for shapes in each other where its algorithms give one (spheres, capsules,
cylinders and boxes through GJK/EPA), 0 for meshes in contact. The legs' clearance depends
only on the joint angles: every shape compared is on the robot, so a body pose moves every
shape rigidly and leaves the distances unchanged; they are computed in the body frame.

All functions take plain arrays and a Robot (never the simulator's result type).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..exceptions import LegOverlapError, ParameterError, ShapeError
from ..robot import Robot

__all__ = ["BODY", "ClearancePair", "ClearanceRun", "EnvelopeClearance", "ExcludedPair",
           "LegClearance", "MeshShape", "PairRules", "envelope_clearance", "guaranteed_width",
           "leg_neighbours"]

#: The body's pose at which distances are computed (origin, level): x, y, z, qx, qy, qz, qw.
_BODY_AT_ORIGIN = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])

#: The owner name of the body's (carapace's) geometry in a pair.
BODY = "body"


class MeshShape(StrEnum):
    """How :class:`LegClearance` takes a mesh (a coal ``BVHModel``) of the collision model.

    ``EXACT``: the mesh as it is (coal's BVH distance: exact, 0 in contact, and slow:
    ~1 ms per mesh pair on solo12, see ``benchmarks/clearance_cost.py``). ``CONVEX``: its
    convex hull (``buildConvexHull``, GJK: microseconds), which contains the mesh, so the
    distance is never above the mesh's: a conservative clearance, and a hull's depth when
    two hulls overlap.
    """

    EXACT = "exact"
    CONVEX = "convex"


@dataclass(frozen=True)
class PairRules:
    """Which collision pairs :class:`LegClearance` builds from a robot's tree and geometry.

    Attributes:
        neighbours: Every link of a leg against every link of each neighbouring leg on the
            same side (:func:`leg_neighbours`).
        across: Also the front-most legs of the two sides against each other, and the
            rear-most (a quadruped's front and hind pairs); off by default, the crab's sides
            are a body's width apart.
        body: Every link of each leg against the body, except the link mounted on the body
            by the leg's first joint (adjacent in the tree, as an SRDF's "Adjacent" rule).
        exclude_touching: Leave out the pairs already closer than ``touching`` at the
            standing configuration (they touch by design, as an SRDF's "Default" rule);
            they are listed in :attr:`LegClearance.excluded`.
        touching: The distance [m] below which a pair counts as touching at standing.
    """

    neighbours: bool = True
    across: bool = False
    body: bool = True
    exclude_touching: bool = True
    touching: float = 1e-6


@dataclass(frozen=True)
class ClearancePair:
    """One collision pair: two geometry objects, their links and their owners.

    Attributes:
        geometry_a, geometry_b: Names of the geometry objects (the collision model's).
        link_a, link_b: Names of the links (body frames) the geometries are on.
        leg_a, leg_b: The legs owning them, or :data:`BODY`.
    """

    geometry_a: str
    geometry_b: str
    link_a: str
    link_b: str
    leg_a: str
    leg_b: str

    def as_dict(self) -> dict[str, str]:
        """JSON-ready form."""
        return {"link_a": self.link_a, "link_b": self.link_b, "leg_a": self.leg_a,
                "leg_b": self.leg_b, "geometry_a": self.geometry_a,
                "geometry_b": self.geometry_b}

    def label(self) -> str:
        """``link_a (leg_a) - link_b (leg_b)``."""
        return f"{self.link_a} ({self.leg_a}) - {self.link_b} ({self.leg_b})"


@dataclass(frozen=True)
class ExcludedPair:
    """A pair the rules would build but left out, and why (``adjacent`` or ``touching``).

    Attributes:
        pair: The pair.
        reason: ``"touching"`` (closer than :attr:`PairRules.touching` at standing).
        distance: Its distance at the standing configuration [m].
    """

    pair: ClearancePair
    reason: str
    distance: float


def _json_float(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class ClearanceRun:
    """The legs' clearance along a run (:meth:`LegClearance.over_run`).

    Attributes:
        minimum: The smallest distance [m] of any pair at any sample (negative: penetration).
        time: When it happened [s].
        pair: The pair where it happened.
        per_pair_minimum: Each pair's smallest distance over the run [m], (n_pairs,).
        per_pair_time: When each pair had it [s], (n_pairs,).
        pairs: The pairs, in the order of ``per_pair_minimum``.
        times: The sampled times [s], (m,).
        sample_minimum: The smallest distance of any pair at each sampled time [m], (m,).
    """

    minimum: float
    time: float
    pair: ClearancePair
    per_pair_minimum: np.ndarray = field(repr=False)
    per_pair_time: np.ndarray = field(repr=False)
    pairs: tuple[ClearancePair, ...] = field(repr=False)
    times: np.ndarray = field(repr=False)
    sample_minimum: np.ndarray = field(repr=False)

    @property
    def kept(self) -> bool:
        """Whether every pair stayed apart (minimum > 0) throughout."""
        return self.minimum > 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the minimum, its time and pair, and each pair's minimum."""
        return {"clearance_min": _json_float(self.minimum), "clearance_time": self.time,
                "clearance_pair": self.pair.as_dict(), "clearance_kept": self.kept,
                "samples": int(self.times.size),
                "per_pair": [{"pair": p.label(), "minimum": _json_float(float(d)),
                              "time": float(t)} for p, d, t in
                             zip(self.pairs, self.per_pair_minimum, self.per_pair_time,
                                 strict=True)]}


def _with_meshes(model: pin.GeometryModel, meshes: MeshShape) -> pin.GeometryModel:
    """The collision model, its meshes replaced by their convex hulls for ``CONVEX``."""
    if meshes is MeshShape.EXACT:
        return model
    import coal

    out = model.copy()
    for obj in out.geometryObjects:
        if isinstance(obj.geometry, coal.BVHModelBase):
            mesh = obj.geometry.clone()  # the robot's own mesh is left as it is
            mesh.buildConvexHull(True, "Qt")
            obj.geometry = mesh.convex
    return out


def leg_neighbours(robot: Robot, across: bool = False) -> list[tuple[str, str]]:
    """The pairs of neighbouring legs, derived from where the hips are on the body.

    A leg's side is the sign of its hip's y in the body frame (:meth:`Robot.hip_placement`;
    +y left); the legs of a side, ordered by their hip's x (front to back), neighbour the
    next one. With ``across``, the front-most legs of the two sides neighbour each other,
    and so do the rear-most. A leg whose hip is on the body's mid-plane (|y| < 1 mm) has
    no side and no neighbour.

    Returns:
        Pairs (front leg, rear leg) per side, then the across pairs (left, right).
    """
    sides: dict[int, list[tuple[float, str]]] = {1: [], -1: []}
    for name in robot.leg_names:
        x, y = robot.hip_placement(name).translation[:2]
        if abs(y) >= 1e-3:
            sides[1 if y > 0 else -1].append((float(x), name))
    out: list[tuple[str, str]] = []
    ordered = {s: [n for _, n in sorted(legs, key=lambda item: -item[0])]
               for s, legs in sides.items()}
    for side in (1, -1):
        legs = ordered[side]
        out.extend(zip(legs[:-1], legs[1:], strict=True))
    if across and ordered[1] and ordered[-1]:
        ends = [(ordered[1][0], ordered[-1][0])]
        if len(ordered[1]) > 1 or len(ordered[-1]) > 1:
            ends.append((ordered[1][-1], ordered[-1][-1]))
        out.extend(e for e in ends if e not in out)
    return out


class LegClearance:
    """Coal distances between the collision shapes of a robot's legs and of its body.

    The pairs are built by :class:`PairRules` (default: each leg against its neighbours on
    the same side, each leg against the body but for the link the leg's first joint mounts
    on it, and no pair touching at the standing configuration) or given as
    ``(name_a, name_b)`` tuples of geometry-object or link names (a link stands for all of
    its geometry objects).

    Configurations: a floating configuration (nq,) as a Robot takes it, or the joint angles
    alone (one per joint of ``robot.joint_names``; the body is then put at the origin). A
    Robot's geometry is the collision model ``robot.collision_model`` (coal shapes).

    Args:
        robot: The robot (with its collision model).
        pairs: The rules building the pairs, or the pairs by name.
        standing: The configuration (or joint angles) where touching pairs are found;
            default ``robot.standing_configuration()``.
        tolerance: Coal's GJK tolerance [m] (its default is 1e-6); a penetration depth
            (EPA) keeps coal's 1e-6 m.
        meshes: Meshes as they are or as their convex hulls (:class:`MeshShape`).

    Threads: the object owns its ``pinocchio.Data`` and ``GeometryData``; one per thread.

    Attributes:
        robot: The robot.
        pairs: The pairs compared, in the order of :meth:`distances`.
        excluded: The pairs the rules left out because they touch at standing (a leg's
            link and the body; two legs touching at standing are a LegOverlapError).
        geometry_model: The ``pinocchio.GeometryModel`` holding the pairs (a copy).
    """

    def __init__(self, robot: Robot, pairs: PairRules | Sequence[tuple[str, str]] | None = None,
                 standing: ArrayLike | None = None, tolerance: float = 1e-9,
                 meshes: MeshShape | str = MeshShape.EXACT) -> None:
        if not isinstance(robot, Robot):
            raise ParameterError(f"LegClearance needs a Robot, got {type(robot).__name__}")
        if not (isinstance(tolerance, int | float) and 0 < tolerance <= 1e-3):
            raise ParameterError(f"tolerance must be in (0, 1e-3] m, got {tolerance!r}")
        self._tolerance = float(tolerance)
        if robot.collision_model is None or robot.collision_model.ngeoms == 0:
            raise ParameterError(f"robot '{robot.name}' has no collision geometry (load it "
                                 f"with geometry=True)")
        try:
            self.meshes = MeshShape(meshes)
        except ValueError:
            raise ParameterError(f"meshes must be one of {', '.join(m.value for m in MeshShape)}"
                                 f", got {meshes!r}") from None
        self._collision: pin.GeometryModel = _with_meshes(robot.collision_model, self.meshes)
        self.robot = robot
        self._model = robot.model
        self._data = robot.model.createData()
        source = self._collision
        self._owner = [self._owner_of(obj.parentJoint) for obj in source.geometryObjects]
        names = [obj.name for obj in source.geometryObjects]
        rules = PairRules() if pairs is None else pairs
        if isinstance(rules, PairRules):
            candidates = self._rule_pairs(rules)
        else:
            candidates = self._named_pairs(rules, names)
        self._standing = robot.standing_configuration() if standing is None \
            else self.configuration(standing)
        excluded: list[ExcludedPair] = []
        if isinstance(rules, PairRules) and rules.exclude_touching and candidates:
            at_standing = self._distances_of(candidates, self._standing)
            # Links of two legs are never adjacent: touching, they overlap (refused, not
            # excluded); a leg's link on the body may touch it by design.
            overlap = sorted(((self._pair(a, b).label(), float(d))
                              for (a, b), d in zip(candidates, at_standing, strict=True)
                              if d < rules.touching and self._owner[a] != BODY
                              and self._owner[b] != BODY and self._owner[a] != self._owner[b]),
                             key=lambda item: item[1])
            if overlap:
                raise LegOverlapError(robot.name, tuple(overlap))
            keep = [p for p, d in zip(candidates, at_standing, strict=True)
                    if d >= rules.touching]
            excluded = [ExcludedPair(self._pair(a, b), "touching", float(d))
                        for (a, b), d in zip(candidates, at_standing, strict=True)
                        if d < rules.touching]
            candidates = keep
        if not candidates:
            raise ParameterError(f"no collision pair to compare on robot '{robot.name}' "
                                 f"(rules {rules!r})")
        self._index = candidates
        self.geometry_model, self._geometry_data = self._with_pairs(candidates)
        self.pairs: tuple[ClearancePair, ...] = tuple(self._pair(a, b) for a, b in candidates)
        self.excluded: tuple[ExcludedPair, ...] = tuple(excluded)

    # ------------------------------------------------------------------ building the pairs
    def _owner_of(self, joint: int) -> str | None:
        """The leg moving a joint's geometry, BODY for the free flyer's, else None."""
        if joint == 1:
            return BODY
        chain = set()
        while joint > 1:
            chain.add(joint)
            joint = self._model.parents[joint]
        for name, leg in self.robot.legs.items():
            if chain.intersection(leg.joint_ids):
                return name
        return None

    def _pair(self, a: int, b: int) -> ClearancePair:
        objects = self._collision.geometryObjects
        frames = self._model.frames
        return ClearancePair(objects[a].name, objects[b].name,
                             frames[objects[a].parentFrame].name,
                             frames[objects[b].parentFrame].name,
                             self._owner[a] or "", self._owner[b] or "")

    def _rule_pairs(self, rules: PairRules) -> list[tuple[int, int]]:
        by_leg: dict[str, list[int]] = {name: [] for name in self.robot.leg_names}
        body: list[int] = []
        for i, owner in enumerate(self._owner):
            if owner == BODY:
                body.append(i)
            elif owner is not None:
                by_leg[owner].append(i)
        out: list[tuple[int, int]] = []
        if rules.neighbours or rules.across:
            legs = leg_neighbours(self.robot, across=rules.across)
            if not rules.neighbours:  # the across pairs only
                legs = [p for p in legs if p not in leg_neighbours(self.robot)]
            for a, b in legs:
                out.extend((i, j) for i in by_leg[a] for j in by_leg[b])
        if rules.body:
            objects = self._collision.geometryObjects
            for name, leg in self.robot.legs.items():
                first = leg.joint_ids[0]
                # The link the first joint mounts on the body is adjacent to it: skipped.
                out.extend((i, k) for i in by_leg[name] if objects[i].parentJoint != first
                           for k in body)
        return out

    def _named_pairs(self, pairs: Sequence[tuple[str, str]], names: list[str]
                     ) -> list[tuple[int, int]]:
        frames = self._model.frames
        objects = self._collision.geometryObjects

        def resolve(name: object) -> list[int]:
            if name in names:
                return [names.index(name)]
            found = [i for i, o in enumerate(objects) if frames[o.parentFrame].name == name]
            if not found:
                links = sorted({frames[o.parentFrame].name for o in objects})
                raise ParameterError(f"no collision geometry or link {name!r} in robot "
                                     f"'{self.robot.name}'; links: {', '.join(links)}")
            return found

        out: list[tuple[int, int]] = []
        for item in pairs:
            if isinstance(item, str) or len(item) != 2:
                raise ParameterError(f"a pair is two names (geometry or link), got {item!r}")
            for i in resolve(item[0]):
                for j in resolve(item[1]):
                    if i == j:
                        raise ParameterError(f"pair {item!r} compares geometry "
                                             f"'{names[i]}' with itself")
                    if (i, j) not in out and (j, i) not in out:
                        out.append((i, j))
        return out

    def _with_pairs(self, pairs: list[tuple[int, int]]
                    ) -> tuple[pin.GeometryModel, pin.GeometryData]:
        model = self._collision.copy()
        model.removeAllCollisionPairs()
        for a, b in pairs:
            model.addCollisionPair(pin.CollisionPair(a, b))
        data = pin.GeometryData(model)
        # Coal's GJK stops at 1e-6 m by default, and its result depends on the last query:
        # the same q would give distances differing by ~1e-6 m. Tighter, they agree to
        # ~1e-10 m at no measurable cost on the crab. EPA (the depth of shapes in each
        # other) keeps coal's 1e-6 m: tighter, it fails to converge in its 128 iterations
        # and returns -DBL_MAX.
        for request in data.distanceRequests:
            request.gjk_tolerance = self._tolerance
        return model, data

    def _distances_of(self, pairs: list[tuple[int, int]], q: np.ndarray) -> np.ndarray:
        model, data = self._with_pairs(pairs)
        pin.computeDistances(self._model, self._data, model, data, q)
        return np.array([r.min_distance for r in data.distanceResults])

    # ------------------------------------------------------------------ configurations
    @property
    def n_pairs(self) -> int:
        """Number of pairs compared."""
        return len(self.pairs)

    @property
    def standing(self) -> np.ndarray:
        """The standing configuration the touching pairs were found at (nq,)."""
        return self._standing.copy()

    def configuration(self, q: ArrayLike) -> np.ndarray:
        """The configuration (nq,) the distances are computed at: q's joints, body at origin.

        From q (nq,) or the joint angles alone. The body pose is dropped: it moves every
        shape compared rigidly, so the distances are those in the body frame; computing
        them there keeps them exactly equal under any body pose (coal's GJK, tolerance
        1e-6 m, would otherwise round them differently far from the origin).

        Raises:
            ShapeError: q has neither nq nor one entry per joint.
        """
        q = np.asarray(q, dtype=float)
        nj = len(self.robot.joint_names)
        if q.shape == (self.robot.nq,):
            q = self.robot.check_configuration(q).copy()
            q[:7] = _BODY_AT_ORIGIN
            return q
        if q.shape == (nj,):
            return self.robot.configuration(q)
        raise ShapeError(f"a configuration of robot '{self.robot.name}' has {self.robot.nq} "
                         f"entries (q) or {nj} (joint angles), got shape {q.shape}")

    def configurations(self, Q: ArrayLike, name: str = "Q") -> np.ndarray:
        """Configurations (n, nq), body at the origin, from (n, nq) or angles (n, n_joints)."""
        Q = np.asarray(Q, dtype=float)
        nq, nj = self.robot.nq, len(self.robot.joint_names)
        if Q.ndim != 2 or Q.shape[1] not in (nq, nj):
            raise ShapeError(f"{name} must have shape (n, {nq}) (q) or (n, {nj}) (joint "
                             f"angles) for robot '{self.robot.name}', got {Q.shape}")
        if not np.all(np.isfinite(Q)):
            row = int(np.flatnonzero(~np.all(np.isfinite(Q), axis=1))[0])
            raise ShapeError(f"{name} holds NaN or inf (first at row {row})")
        if Q.shape[1] == nq and nq != nj:
            norms = np.linalg.norm(Q[:, 3:7], axis=1)
            if np.any(np.abs(norms - 1.0) > 1e-6):
                row = int(np.argmax(np.abs(norms - 1.0)))
                raise ShapeError(f"{name}[{row}, 3:7] must be a unit quaternion, got norm "
                                 f"{norms[row]:.6g}")
            out = Q.copy()
            out[:, :7] = _BODY_AT_ORIGIN
            return out
        if nq == nj + 7:  # one coordinate per joint: the angles are q[7:]
            out = np.tile(pin.neutral(self._model), (len(Q), 1))
            out[:, 7:] = Q
            return out
        return np.array([self.robot.configuration(row) for row in Q])

    # ------------------------------------------------------------------ distances
    def distances(self, q: ArrayLike) -> np.ndarray:
        """The distance [m] of every pair at q (nq,) or at the joint angles (n_pairs,).

        Coal's distance between the two shapes (``pin.computeDistances``); negative: the
        shapes are in each other by that depth.
        """
        q = self.configuration(q)
        pin.computeDistances(self._model, self._data, self.geometry_model,
                             self._geometry_data, q)
        return np.fromiter((r.min_distance for r in self._geometry_data.distanceResults),
                           float, self.n_pairs)

    def minimum(self, q: ArrayLike) -> float:
        """The smallest distance [m] of any pair at q."""
        return float(np.min(self.distances(q)))

    def closest(self, q: ArrayLike) -> tuple[float, ClearancePair]:
        """The smallest distance [m] at q and its pair."""
        d = self.distances(q)
        k = int(np.argmin(d))
        return float(d[k]), self.pairs[k]

    def distance_table(self, Q: ArrayLike) -> np.ndarray:
        """Distances [m] of every pair at every configuration of Q: (n, n_pairs)."""
        Q = self.configurations(Q)
        return np.array([self.distances(q) for q in Q]).reshape(len(Q), self.n_pairs)

    def over_run(self, t: ArrayLike, Q: ArrayLike, every: int = 1) -> ClearanceRun:
        """The clearance along a run: every ``every``-th sample of (t, Q), and the last.

        Args:
            t: Sample times [s], (n,).
            Q: Configurations (n, nq) or joint angles (n, n_joints).
            every: Stride of the samples queried (coal queries cost; see docs).

        Returns:
            A :class:`ClearanceRun`: the minimum, when and where, each pair's minimum.
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        Q = self.configurations(Q)
        if len(t) != len(Q) or len(t) == 0:
            raise ShapeError(f"t {t.shape} and Q {Q.shape} must have the same non-zero "
                             f"number of samples")
        if not isinstance(every, int | np.integer) or every < 1:
            raise ParameterError(f"every must be a positive integer, got {every!r}")
        rows = np.arange(0, len(t), int(every))
        if rows[-1] != len(t) - 1:
            rows = np.append(rows, len(t) - 1)
        table = self.distance_table(Q[rows])
        sample = table.min(axis=1)
        k = int(np.argmin(sample))
        pair = int(np.argmin(table[k]))
        per_pair = table.min(axis=0)
        return ClearanceRun(float(sample[k]), float(t[rows[k]]), self.pairs[pair], per_pair,
                            t[rows[np.argmin(table, axis=0)]], self.pairs, t[rows], sample)

    # ------------------------------------------------------------------ envelope geometry
    def pair_indices(self) -> list[tuple[int, int]]:
        """The pairs as indices into ``robot.collision_model.geometryObjects``."""
        return list(self._index)

    def pair_names(self) -> list[tuple[str, str]]:
        """The pairs as (geometry_a, geometry_b) names: a ``pairs=`` for another instance."""
        return [(p.geometry_a, p.geometry_b) for p in self.pairs]

    def owner(self, geometry: int) -> str | None:
        """The leg owning a geometry object (by index), :data:`BODY`, or None."""
        return self._owner[geometry]

    def axis_reach(self, Q: ArrayLike) -> dict[int, np.ndarray]:
        """How far each leg joint's axis is from the farthest point of each paired shape.

        For a geometry object g moved by the leg joints j_1 .. j_k (its chain, from the body
        out), ``rho[g][:, i]`` [m] bounds from above the distance from joint j_i's axis of
        every point of g at the configurations Q, where the joints after j_i are at Q's
        values (a prismatic joint gets 1: its points move by the joint's own deviation).
        The shape's points are bounded conservatively: a sphere by its centre plus radius,
        a capsule or cylinder by its axis segment's end points plus radius (the cylinder is
        inside that capsule), any other shape by the eight corners of coal's local AABB
        (distance to a line is convex, so its maximum over the box is at a corner).

        Returns:
            Geometry index -> (n, k) array, for the paired geometries on legs, with the
            chain's Pinocchio joint ids in :meth:`chain`.
        """
        import coal

        Q = self.configurations(Q)
        model, data = self._model, self._data
        wanted = sorted({g for pair in self._index for g in pair
                         if self._owner[g] not in (BODY, None)})
        objects = self._collision.geometryObjects
        chains = {g: self.chain(g) for g in wanted}
        joints = sorted({j for c in chains.values() for j in c}
                        | {objects[g].parentJoint for g in wanted})
        n = len(Q)
        R = {j: np.empty((n, 3, 3)) for j in joints}
        p = {j: np.empty((n, 3)) for j in joints}
        S = {}
        for s, q in enumerate(Q):
            pin.forwardKinematics(model, data, q)
            for j in joints:
                R[j][s] = data.oMi[j].rotation
                p[j][s] = data.oMi[j].translation
                if s == 0:
                    S[j] = np.array(data.joints[j].S).reshape(6, -1)[:, 0]
        out: dict[int, np.ndarray] = {}
        for g in wanted:
            obj = objects[g]
            shape = obj.geometry
            local = obj.placement
            if isinstance(shape, coal.Sphere):
                points, extra = [local.translation.copy()], float(shape.radius)
            elif isinstance(shape, coal.Capsule | coal.Cylinder):
                half = local.rotation[:, 2] * float(shape.halfLength)
                points = [local.translation + half, local.translation - half]
                extra = float(shape.radius)
            else:
                shape.computeLocalAABB()
                lo, hi = np.array(shape.aabb_local.min_), np.array(shape.aabb_local.max_)
                corners = np.array([[(lo, hi)[b >> i & 1][i] for i in range(3)]
                                    for b in range(8)])
                points, extra = [local.act(c) for c in corners], 0.0
            pj = obj.parentJoint
            # The points in the world at each sample: oMi[parent] * local point, (n, m, 3).
            world = np.einsum("nij,mj->nmi", R[pj], np.array(points)) + p[pj][:, None, :]
            reach = np.empty((n, len(chains[g])))
            for i, j in enumerate(chains[g]):
                angular = S[j][3:]
                if np.linalg.norm(angular) < 1e-12:  # prismatic: every point moves by |e|
                    reach[:, i] = 1.0
                    continue
                axis = R[j] @ (angular / np.linalg.norm(angular))  # (n, 3)
                rel = world - p[j][:, None, :]
                along = np.einsum("nmi,ni->nm", rel, axis)
                off = rel - along[..., None] * axis[:, None, :]
                reach[:, i] = np.linalg.norm(off, axis=-1).max(axis=1) + extra
            out[g] = reach
        return out

    def chain(self, geometry: int) -> tuple[int, ...]:
        """The Pinocchio ids of the leg joints moving a geometry object, body outwards."""
        owner = self._owner[geometry]
        if owner in (BODY, None):
            return ()
        leg = set(self.robot.legs[owner].joint_ids)
        joint = self._collision.geometryObjects[geometry].parentJoint
        chain = []
        while joint > 1:
            if joint in leg:
                chain.append(joint)
            joint = self._model.parents[joint]
        return tuple(chain[::-1])


@dataclass(frozen=True)
class EnvelopeClearance:
    """The clearance an envelope guarantees around a reference (:func:`envelope_clearance`).

    For a pair (g_a, g_b) at sample t: ``lower = d_ref - delta_a - delta_b`` [m], with
    ``delta_g = sum_j rho_gj * a_j`` the bound on how far any point of g moves when each of
    the joints moving it deviates from the reference by at most a_j (a rotation by e moves a
    point at distance rho from the axis by the chord 2 rho sin(|e|/2) <= rho |e|; the joints
    deviated one after the other from the body out, the triangle inequality sums the moves;
    rho of joint j depends only on the joints after j, at the reference, see
    :meth:`LegClearance.axis_reach`). Each shape then stays within delta of where it is on
    the reference, so the pair's distance stays at least ``lower``.

    Attributes:
        times: Sample times [s] (n,) (indices if none were given).
        reference_distance: d_ref, each pair's distance on the reference [m], (n, n_pairs).
        deviation_a, deviation_b: delta of each pair's two shapes [m], (n, n_pairs).
        lower: The guaranteed clearance [m], (n, n_pairs).
        minimum: min of ``lower`` [m]; positive means clearance is guaranteed.
        time: When [s]; pair: where.
        reference_minimum: min of d_ref [m].
        width_star: The uniform envelope width a* [rad] guaranteeing clearance
            (:func:`guaranteed_width` on the same samples).
        pairs: The pairs.
        leg_deviation: Per leg, delta_leg(t) [m] (n,): the largest delta of the leg's
            paired shapes, how far the envelope lets any point of them move.
    """

    times: np.ndarray = field(repr=False)
    reference_distance: np.ndarray = field(repr=False)
    deviation_a: np.ndarray = field(repr=False)
    deviation_b: np.ndarray = field(repr=False)
    lower: np.ndarray = field(repr=False)
    minimum: float
    time: float
    pair: ClearancePair
    reference_minimum: float
    width_star: float
    pairs: tuple[ClearancePair, ...] = field(repr=False)
    leg_deviation: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def guaranteed(self) -> bool:
        """Whether the envelope guarantees that no pair touches (minimum > 0)."""
        return self.minimum > 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"guaranteed_clearance_min": _json_float(self.minimum),
                "guaranteed_clearance_time": self.time,
                "guaranteed_clearance_pair": self.pair.as_dict(),
                "guaranteed": self.guaranteed,
                "reference_clearance_min": _json_float(self.reference_minimum),
                "guaranteed_width": _json_float(self.width_star),
                "leg_deviation_max": {leg: float(np.max(d))
                                      for leg, d in self.leg_deviation.items()}}


def _reach_sums(clearance: LegClearance, Q: np.ndarray, width: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Per pair, (n, n_pairs): delta of each shape (sum rho a), or sum rho if width is None."""
    reach = clearance.axis_reach(Q)
    joint_column = {j: k for k, j in enumerate(range(2, clearance.robot.model.njoints))}
    n = len(Q)
    per_geometry: dict[int, np.ndarray] = {}
    for g, rho in reach.items():
        if width is None:
            per_geometry[g] = rho.sum(axis=1)
        else:
            cols = [joint_column[j] for j in clearance.chain(g)]
            per_geometry[g] = np.einsum("nk,nk->n", rho, width[:, cols])
    zero = np.zeros(n)
    pairs = clearance.pair_indices()
    a = np.stack([per_geometry.get(i, zero) for i, _ in pairs], axis=1)
    b = np.stack([per_geometry.get(j, zero) for _, j in pairs], axis=1)
    return a, b


def _widths(width: ArrayLike, n: int, nj: int) -> np.ndarray:
    a = np.asarray(width, dtype=float)
    if a.ndim == 0:
        a = np.full((n, nj), float(a))
    elif a.shape == (nj,):
        a = np.tile(a, (n, 1))
    elif a.shape != (n, nj):
        raise ShapeError(f"width must be a scalar, one per joint ({nj},) or per sample and "
                         f"joint ({n}, {nj}), got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ParameterError(f"width must be finite and >= 0 [rad], got min "
                             f"{np.nanmin(a):.6g}")
    return a


def envelope_clearance(clearance: LegClearance, reference: ArrayLike, width: ArrayLike,
                       t: ArrayLike | None = None) -> EnvelopeClearance:
    """The clearance guaranteed when every joint stays within ``width`` of the reference.

    ``lower(t) = d_ref(t) - delta_a(t) - delta_b(t)`` per pair (see
    :class:`EnvelopeClearance`): a bound from below on the pair's distance for any joint
    deviations |e_j| <= a_j (the envelope (46) of each joint), whatever the body does.

    Args:
        clearance: The pairs (a :class:`LegClearance`).
        reference: The reference joint trajectory (n, n_joints) in the robot's joint order
            (or configurations (n, nq)).
        width: The envelope width a_j [rad, m for a prismatic joint]: a scalar, one per
            joint (n_joints,), or per sample (n, n_joints) (a(t) of a run).
        t: Sample times [s] (n,); default the sample indices.
    """
    Q = clearance.configurations(reference, "reference")
    n, nj = len(Q), len(clearance.robot.joint_names)
    a = _widths(width, n, nj)
    times = np.arange(n, dtype=float) if t is None else np.asarray(t, float).reshape(-1)
    if times.shape != (n,):
        raise ShapeError(f"t must have shape ({n},), got {times.shape}")
    d_ref = clearance.distance_table(Q)
    da, db = _reach_sums(clearance, Q, a)
    lower = d_ref - da - db
    k, pair = np.unravel_index(int(np.argmin(lower)), lower.shape)
    legs: dict[str, np.ndarray] = {}
    for i, p in enumerate(clearance.pairs):
        for leg, delta in ((p.leg_a, da[:, i]), (p.leg_b, db[:, i])):
            if leg in clearance.robot.legs:
                legs[leg] = np.maximum(legs.get(leg, delta), delta)
    return EnvelopeClearance(times, d_ref, da, db, lower, float(lower[k, pair]),
                             float(times[k]), clearance.pairs[pair], float(d_ref.min()),
                             _width_star(clearance, Q, d_ref), clearance.pairs, legs)


def _width_star(clearance: LegClearance, Q: np.ndarray, d_ref: np.ndarray) -> float:
    sa, sb = _reach_sums(clearance, Q, None)
    total = sa + sb
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(total > 0, d_ref / total, np.inf)
    return float(max(np.min(ratio), 0.0))


def guaranteed_width(clearance: LegClearance, reference: ArrayLike) -> float:
    """The uniform envelope width a* [rad] at which clearance is guaranteed by geometry.

    ``a* = min over pairs and samples of d_ref / (S_a + S_b)``, with ``S_g = sum_j rho_gj``
    the sum of the reach of every joint moving shape g (:meth:`LegClearance.axis_reach`):
    with every |e_j| < a*, ``lower > 0`` everywhere (:func:`envelope_clearance`). 0 when the
    reference itself touches; inf when no pair moves.

    Args:
        clearance: The pairs.
        reference: The reference joint trajectory (n, n_joints) (or configurations (n, nq)).
    """
    Q = clearance.configurations(reference, "reference")
    return _width_star(clearance, Q, clearance.distance_table(Q))
