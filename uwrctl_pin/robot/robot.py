"""A legged robot on a floating base: a Pinocchio free-flyer model and its legs.

The robot is one ``pinocchio.Model`` whose root joint is a free flyer (the body's six
degrees of freedom) and whose other joints belong to the legs. Its legs are branches of the
kinematic tree, each from the body to a foot frame; they are found from the tree (feet by
name, else as leaf frames) or given by name. Each leg is also offered as the fixed-base
:class:`~uwrctl_pin.legs.leg.Leg` the paper's controller uses: the leg as if its hip were
bolted to a body standing still (the model (1) of one leg, Sect. 2).

Pinocchio's conventions, used throughout (``docs/crab-robot.md``):

* ``q = [x, y, z, qx, qy, qz, qw, joints...]``: the body frame's position in the world [m],
  its orientation as a unit quaternion (world from body; Pinocchio stores (x, y, z, w), the
  scalar last), then the joint coordinates in the model's order (one angle per revolute
  joint; a continuous joint takes two, (cos, sin));
* ``v = [v_body (3), omega_body (3), joint velocities...]``: the body's linear and angular
  velocity both expressed in the BODY frame (not the world), then the joint rates;
* so ``nq = nv + 1`` for revolute and prismatic legs (the quaternion's four numbers for
  three rotational degrees of freedom); configurations are moved with ``pin.integrate``,
  never added.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._arrays import as_float, as_vector, is_real, require_finite
from ..exceptions import (
    FixedBaseError,
    FootFrameError,
    FootNotBelowLegError,
    JointSelectionError,
    LegDefinitionError,
    MissingFootError,
    ParameterError,
    ShapeError,
    SharedJointError,
    URDFError,
)
from ..legs.leg import Leg, gravity_vector, package_folders, pinocchio_xml
from ..legs.robots import example_robot_data_share, example_robot_urdf
from ..legs.urdf import read_urdf

__all__ = ["Robot", "RobotLeg", "load_robot", "example_robot", "FOOT_PATTERN"]

#: Frames whose name matches this (case-insensitive) are taken as feet when none are given.
FOOT_PATTERN = r"foot|toe"

#: Joint models of one coordinate a robot leg may hold (as in :meth:`Leg.from_model`).
_ONE_DOF = {*(f"JointModel{kind}{axis}" for kind in ("R", "RUB", "P") for axis in "XYZ"),
            "JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned",
            "JointModelPrismaticUnaligned"}


@dataclass(frozen=True)
class RobotLeg:
    """One leg of a :class:`Robot`: its joints, its foot and where they sit in q and v.

    Attributes:
        name: Leg name (``L1``, ``FL``, ...).
        joints: The leg's joints, from the body outwards (the fixed-base Leg's order).
        foot: Name of the foot frame.
        joint_ids: Pinocchio joint ids in the floating model.
        q_index: Indices of the leg's joints in the floating configuration q (a continuous
            joint contributes two, its (cos, sin)).
        v_index: Indices of the leg's joints in v (and in tau of the full model).
    """

    name: str
    joints: tuple[str, ...]
    foot: str
    joint_ids: tuple[int, ...]
    q_index: np.ndarray
    v_index: np.ndarray

    @property
    def joint_index(self) -> np.ndarray:
        """Indices of the leg's joints among the joints after the free flyer (v_index - 6).

        Where the leg sits in a whole-robot plant's joint torque and joint velocity.
        """
        return self.v_index - 6

    @property
    def joint_slice(self) -> slice:
        """:attr:`joint_index` as a slice (a view into a whole-robot joint array).

        Raises:
            ParameterError: The leg's joints are not consecutive in the robot's order.
        """
        index = self.joint_index
        start = int(index[0])
        if not np.array_equal(index, np.arange(start, start + len(index))):
            raise ParameterError(f"leg '{self.name}': its joints are not consecutive in the "
                                 f"robot's joint order ({index.tolist()})")
        return slice(start, start + len(index))


class Robot:
    """A legged robot: a free-flyer Pinocchio model, its geometry and its legs.

    Build it with :func:`load_robot` (a URDF), :func:`example_robot` (example-robot-data's
    solo12, go1, a1, anymal, ...), :func:`~uwrctl_pin.robot.crab_robot` (the bundled crab)
    or :meth:`Robot.from_model` (a ``pinocchio.Model`` with a free-flyer root).

    Configuration convention: see the module docstring (``q = [x, y, z, qx, qy, qz, qw,
    joints...]``, body-frame velocities, ``nq = nv + 1``).

    Threads: a Robot owns one ``pinocchio.Data`` used by its methods; give each thread its
    own Robot (or use ``robot.model.createData()``).

    Attributes:
        name: Robot name.
        model: The floating-base ``pinocchio.Model`` (joint 1 is the free flyer).
        data: Its ``pinocchio.Data``.
        visual_model, collision_model: ``pinocchio.GeometryModel`` of the visuals and of the
            collision shapes (read by the water and contact models), or None.
        legs: The legs by name, in the order found (the kinematic order of their first
            joint) or given.
        base_frame: Name of the body's frame (the root link).
        source: The URDF file, "<string>" or "<pinocchio model NAME>".
    """

    def __init__(self, model: pin.Model, visual_model: pin.GeometryModel | None = None,
                 collision_model: pin.GeometryModel | None = None,
                 legs: Mapping[str, Sequence[str]] | None = None,
                 feet: Mapping[str, str] | None = None, name: str | None = None,
                 source: str | None = None, foot_pattern: str = FOOT_PATTERN,
                 standing_angles: Mapping[str, float] | Sequence[float] | None = None
                 ) -> None:
        if not isinstance(model, pin.Model):
            raise ParameterError(f"a Robot needs a pinocchio.Model, got {type(model).__name__}")
        label = f"model '{model.name}'" if model.name else "the Pinocchio model"
        _check_floating_root(model, label)
        # A robot without weight cannot stand on its feet (its contacts are sized for their
        # share of it) and its cost of transport, energy / (m g d), has no meaning: refused
        # here, at load, by name.
        mass = float(pin.computeTotalMass(model))
        if not (math.isfinite(mass) and mass > 0):
            raise ParameterError(f"robot {source or label}: total mass {mass:g} kg (every "
                                 f"link's <mass> is 0?); a walking robot needs a mass > 0")
        self.model = model
        self.data = model.createData()
        self.visual_model = visual_model
        self.collision_model = collision_model
        self.name = name or model.name or "robot"
        self.source = source or (f"<pinocchio model {model.name}>" if model.name
                                 else "<pinocchio model>")
        self.base_frame = _base_frame(model)
        self.legs: dict[str, RobotLeg] = _find_legs(model, legs, feet, foot_pattern, label)
        self._leg_cache: dict[str, Leg] = {}
        #: Default joint angles of :meth:`standing_configuration`, one per joint.
        self.standing_angles = np.zeros(len(self.joint_names)) if standing_angles is None \
            else self._angles(standing_angles)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_model(cls, model: pin.Model, visual_model: pin.GeometryModel | None = None,
                   collision_model: pin.GeometryModel | None = None,
                   legs: Mapping[str, Sequence[str]] | None = None,
                   feet: Mapping[str, str] | None = None, name: str | None = None,
                   gravity: float | ArrayLike | None = None,
                   foot_pattern: str = FOOT_PATTERN,
                   standing_angles: Mapping[str, float] | Sequence[float] | None = None
                   ) -> Robot:
        """A robot from a Pinocchio model with a free-flyer root joint.

        Build the model with ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``
        (or ``buildModelFromMJCF``, robot_descriptions, code); the given model is copied
        when gravity is set, never modified.

        Args:
            model: The floating-base model.
            visual_model, collision_model: Its geometry models, or None.
            legs: Leg name -> joint names (from the body outwards); None finds the legs.
            feet: Leg name -> foot frame; None finds the feet (name pattern, then leaves).
            name: Robot name; default the model's.
            gravity: Gravity magnitude along -z [m/s^2] or a 3-vector; None keeps the model's.
            foot_pattern: Regular expression (case-insensitive) of foot frame names.
            standing_angles: Default joint angles of :meth:`standing_configuration` (a
                mapping, a per-leg pattern or one per joint).

        Raises:
            FixedBaseError: The root joint is not a free flyer.
            JointSelectionError: An unknown joint name, a joint that is not one-DoF.
            MissingFootError, SharedJointError, FootNotBelowLegError: Bad legs.
            FootFrameError: An unknown foot frame.
        """
        if gravity is not None:
            model = model.copy()
            model.gravity.linear = gravity_vector(gravity)
        return cls(model, visual_model, collision_model, legs, feet, name,
                   foot_pattern=foot_pattern, standing_angles=standing_angles)

    def with_ballast(self, mass: float) -> Robot:
        """The robot with ``mass`` [kg] of ballast at its body's centre of mass.

        A point mass on the root body (no volume: it displaces no water, so it adds weight
        and no buoyancy), where the body's own mass centre is, so the body's balance about
        its frame is unchanged; every leg, foot, geometry and standing angle is the
        robot's. This robot is not modified. A robot whose collision geometry displaces
        more water than its mass floats; ballast is what sinks it (docs/robots.md).

        Raises:
            ParameterError: A mass that is not a finite number >= 0.
        """
        if isinstance(mass, bool) or not isinstance(mass, int | float) \
                or not math.isfinite(mass) or mass < 0:
            raise ParameterError(f"robot '{self.name}': ballast must be a finite mass >= 0 kg, "
                                 f"got {mass!r}")
        if mass == 0:
            return self
        model = self.model.copy()
        body = model.inertias[1]
        centre = body.lever.copy() if body.mass > 0 else np.zeros(3)
        model.inertias[1] = body + pin.Inertia(float(mass), centre, np.zeros((3, 3)))
        return Robot(model, self.visual_model, self.collision_model,
                     legs={name: leg.joints for name, leg in self.legs.items()},
                     feet={name: leg.foot for name, leg in self.legs.items()},
                     name=self.name, source=self.source,
                     standing_angles=self.standing_angles.tolist())

    # ------------------------------------------------------------------ sizes and masses
    @property
    def nq(self) -> int:
        """Size of a configuration (7 + the joints' coordinates)."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of a velocity (6 + the joints' degrees of freedom)."""
        return self.model.nv

    @property
    def gravity(self) -> np.ndarray:
        """World gravity [m/s^2]."""
        return np.array(self.model.gravity.linear)

    @property
    def total_mass(self) -> float:
        """Mass of every body [kg] (``pin.computeTotalMass``)."""
        return float(pin.computeTotalMass(self.model))

    @property
    def leg_names(self) -> tuple[str, ...]:
        """The legs' names, in order."""
        return tuple(self.legs)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every joint after the free flyer, in the model's (and q's) order."""
        return tuple(self.model.names[2:])

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, "
                f"legs={{{', '.join(f'{n}: {len(g.joints)}' for n, g in self.legs.items())}}})")

    # ------------------------------------------------------------------ the legs
    def robot_leg(self, name: str) -> RobotLeg:
        """The :class:`RobotLeg` record of a leg (joints, foot, indices)."""
        if not isinstance(name, str) or name not in self.legs:
            raise ParameterError(f"robot '{self.name}' has no leg '{name}'; legs: "
                                 f"{', '.join(self.legs)}")
        return self.legs[name]

    def leg(self, name: str, base: pin.SE3 | None = None) -> Leg:
        """The fixed-base :class:`Leg` of a leg: the leg as if its hip were fixed on the body.

        The free flyer is locked with the body at ``base`` (default: at the origin, level),
        every other leg's joints are locked at zero; the leg keeps the robot's gravity, its
        foot frame and its geometry. Its M, C and g are those of the floating model with the
        body held still (the leg model (1) of each leg's controller).

        Args:
            name: The leg's name.
            base: Placement of the body in the world (tilts gravity in the leg's frame).

        Returns:
            A fresh Leg (its own Data) named ``<robot>.<leg>``.
        """
        record = self.robot_leg(name)
        if base is None and name in self._leg_cache:
            return self._leg_cache[name].copy()
        _check_base(base)
        reference = pin.neutral(self.model)
        if base is not None:
            reference[:7] = pin.SE3ToXYZQUAT(base)
        geometries = [g for g in (self.visual_model, self.collision_model) if g is not None]
        if geometries:
            fixed, reduced = pin.buildReducedModel(self.model, geometries, [1], reference)
            reduced = list(reduced)
            visual = reduced.pop(0) if self.visual_model is not None else None
            collision = reduced.pop(0) if self.collision_model is not None else None
        else:
            fixed = pin.buildReducedModel(self.model, [1], reference)
            visual = collision = None
        fixed.name = self.model.name
        leg = Leg.from_model(fixed, visual, collision, joints=list(record.joints),
                             name=f"{self.name}.{name}")
        if base is None:
            self._leg_cache[name] = leg
            return leg.copy()
        return leg

    def hip_placement(self, name: str) -> pin.SE3:
        """Placement of a leg's first joint frame in the body frame (at zero joint angles)."""
        record = self.robot_leg(name)
        placement = pin.SE3.Identity()
        j = record.joint_ids[0]
        while j > 1:  # compose up to the free flyer (joints between are the body's)
            placement = self.model.jointPlacements[j] * placement
            j = self.model.parents[j]
        return placement

    def foot_radius(self, name: str) -> float:
        """Radius [m] of a sphere on the leg's foot frame in the collision model, else 0."""
        record = self.robot_leg(name)
        if self.collision_model is None:
            return 0.0
        import coal

        frame = self.model.frames[self.model.getFrameId(record.foot)]
        # A geometry's placement is in its parent joint's frame, as the frame's is.
        radii = [obj.geometry.radius for obj in self.collision_model.geometryObjects
                 if obj.parentJoint == frame.parentJoint and isinstance(obj.geometry, coal.Sphere)
                 and np.allclose(obj.placement.translation, frame.placement.translation,
                                 atol=1e-9)]
        return float(max(radii)) if radii else 0.0

    # ------------------------------------------------------------------ coordinates
    def check_configuration(self, q: ArrayLike, name: str = "q") -> np.ndarray:
        """Q as a finite (nq,) float array with a unit quaternion, else a named error."""
        q = as_vector(q, name, self.nq, f" for robot '{self.name}'")
        require_finite(q, name, [f"q[{i}]" for i in range(self.nq)])
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > 1e-6:
            raise ParameterError(f"{name}[3:7] must be a unit quaternion (qx, qy, qz, qw), "
                                 f"got norm {norm:.6g}")
        return q

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration: body at the origin, level, joints at zero."""
        return pin.neutral(self.model)

    def leg_coordinates(self, name: str, q: ArrayLike) -> np.ndarray:
        """The leg's coordinates (its fixed-base Leg's q) in a floating configuration q."""
        record = self.robot_leg(name)
        q = self.check_configuration(q)
        out = []
        for j in record.joint_ids:
            joint = self.model.joints[j]
            i = joint.idx_q
            out.append(np.arctan2(q[i + 1], q[i]) if joint.nq == 2 else q[i])
        return np.array(out, dtype=float)

    def with_leg_coordinates(self, q: ArrayLike, name: str, q_leg: ArrayLike) -> np.ndarray:
        """A copy of q with the leg's coordinates set to ``q_leg``."""
        record = self.robot_leg(name)
        q = self.check_configuration(q).copy()
        q_leg = as_vector(q_leg, "q_leg", len(record.joints), f" for leg '{name}'")
        require_finite(q_leg, "q_leg", record.joints)
        for value, j in zip(q_leg, record.joint_ids, strict=True):
            joint = self.model.joints[j]
            i = joint.idx_q
            if joint.nq == 2:
                q[i], q[i + 1] = np.cos(value), np.sin(value)
            else:
                q[i] = value
        return q

    def _angles(self, angles: Mapping[str, float] | Sequence[float] | ArrayLike) -> np.ndarray:
        """Joint angles, one per joint after the free flyer.

        A mapping names joints (the others 0); a sequence of one angle per joint is taken as
        it is; a sequence of a leg's length is every leg's (legs of equal length).
        """
        names = self.joint_names
        out = np.zeros(len(names))
        if isinstance(angles, Mapping):
            for joint, value in angles.items():
                if joint not in names:
                    raise JointSelectionError(f"unknown joint '{joint}' in robot '{self.name}';"
                                              f" joints: {', '.join(names)}")
                if not is_real(value):
                    raise ShapeError(f"angle of joint '{joint}' must be a number [rad or m], "
                                     f"got {value!r:.60}")
                out[names.index(joint)] = as_float(value)
            return require_finite(out, "angles", names)
        try:
            pattern = np.asarray(angles, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ShapeError(f"angles must be numbers, got {angles!r:.60}") from None
        if pattern.size == len(names):
            return require_finite(pattern.copy(), "angles", names)
        sizes = {len(leg.joints) for leg in self.legs.values()}
        if len(sizes) != 1 or pattern.size != sizes.pop():
            raise ShapeError(f"a per-leg angle pattern needs one angle per joint of every "
                             f"leg (legs of {sorted(len(g.joints) for g in self.legs.values())} "
                             f"joints), got {pattern.size}")
        for leg in self.legs.values():
            for joint, value in zip(leg.joints, pattern, strict=True):
                out[names.index(joint)] = value
        return require_finite(out, "angles", names)

    def configuration(self, angles: Mapping[str, float] | Sequence[float] | ArrayLike,
                      base: pin.SE3 | None = None) -> np.ndarray:
        """The floating configuration of joint angles with the body at ``base``.

        ``angles``: a mapping, a per-leg pattern or one angle per joint; ``base`` default
        the origin, level.
        """
        _check_base(base)
        values = self._angles(angles)
        q = pin.neutral(self.model)
        if base is not None:
            q[:7] = pin.SE3ToXYZQUAT(base)
        for k, j in enumerate(range(2, self.model.njoints)):
            joint = self.model.joints[j]
            i = joint.idx_q
            if joint.nq == 2:
                q[i], q[i + 1] = np.cos(values[k]), np.sin(values[k])
            else:
                q[i] = values[k]
        return q

    def standing_configuration(self, angles: Mapping[str, float] | Sequence[float]
                               | None = None, ground: float = 0.0) -> np.ndarray:
        """The body level above x = y = 0, its lowest foot touching the ground plane z = ground.

        Args:
            angles: Joint angles (a mapping, a per-leg pattern or one per joint); default
                the robot's ``standing_angles`` (zeros unless the loader set them).
            ground: Height of the ground [m].

        The contact point of a foot is its frame minus its sphere's radius
        (:meth:`foot_radius`) along z.
        """
        if not (is_real(ground) and math.isfinite(as_float(ground))):
            raise ParameterError(f"ground must be a finite height [m], got {ground!r:.60}")
        values = self.standing_angles if angles is None else angles
        q = self.configuration(values)
        feet = self.foot_positions(q)
        lowest = min(feet[leg][2] - self.foot_radius(leg) for leg in self.legs)
        q[2] = float(ground) - lowest
        return q

    # ------------------------------------------------------------------ kinematics, statics
    def foot_positions(self, q: ArrayLike) -> dict[str, np.ndarray]:
        """World position [m] of every foot frame at q."""
        q = self.check_configuration(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return {name: self.data.oMf[self.model.getFrameId(leg.foot)].translation.copy()
                for name, leg in self.legs.items()}

    def stance_torques(self, q: ArrayLike, stance: Sequence[str] | None = None,
                       generalized_force: ArrayLike | None = None,
                       weights: Mapping[str, float] | None = None
                       ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Joint torques and foot forces holding the robot still at q on the stance feet.

        Static balance of the floating model, ``g(q) - f_ext = S^T tau + sum_f J_f^T F_f``
        with ``J_f`` the feet's world-aligned linear Jacobians: the body's six rows fix the
        feet's forces F (the least-norm solution, ``lstsq``), the joint rows then give tau.

        Args:
            q: Configuration (nq,).
            stance: Legs whose feet carry the robot; default all.
            generalized_force: Another generalized force acting (nv,), e.g. the water's
                buoyancy (:func:`~uwrctl_pin.effects.water.buoyancy_torque`-like); default none.
            weights: Stance leg -> load weight w >= 0: the forces then minimise
                ``sum |F_f|^2 / w_f`` (the least-norm solution of the scaled system
                ``J_b W^1/2``, ``F = W^1/2 y``); a foot of weight 0 carries nothing, so a
                weight ramped to 0 unloads a foot continuously. Default (and all 1): the
                least-norm solution.

        Returns:
            (tau, forces): tau of the joints after the free flyer (nv - 6,) [N m], and the
            world force [N] of the ground on each stance foot.

        Raises:
            ParameterError: An unknown leg in ``stance``, a weight that is negative, not
                finite or of a leg not in ``stance``.
        """
        q = self.check_configuration(q)
        if stance is not None and (isinstance(stance, str)
                                   or not isinstance(stance, Sequence | set | frozenset)):
            raise ParameterError(f"stance must be a list of leg names, got {stance!r:.60}; "
                                 f"legs: {', '.join(self.legs)}")
        legs = list(self.legs) if stance is None else list(stance)
        for name in legs:
            self.robot_leg(name)
        if not legs:
            raise ParameterError(f"stance names no leg: a robot with no foot down has no "
                                 f"static balance; legs: {', '.join(self.legs)}")
        twice = sorted({n for n in legs if legs.count(n) > 1})
        if twice:
            raise ParameterError(f"stance names leg(s) {', '.join(twice)} twice")
        scale = None
        if weights is not None:
            off = sorted(set(weights) - set(legs))
            if off:
                raise ParameterError(f"weights of leg(s) {', '.join(map(str, off))} not in the "
                                     f"stance {legs}")
            w = np.array([float(weights.get(n, 1.0)) for n in legs])
            if not np.all(np.isfinite(w) & (w >= 0)):
                raise ParameterError(f"stance weights must be finite and >= 0, got "
                                     f"{dict(weights)}")
            scale = np.repeat(np.sqrt(w), 3)
        model, data = self.model, self.data
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        if generalized_force is not None:
            f_ext = as_vector(generalized_force, "generalized_force", model.nv)
            g -= require_finite(f_ext, "generalized_force", [str(i) for i in range(model.nv)])
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows = [pin.getFrameJacobian(model, data, model.getFrameId(self.legs[n].foot),
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3] for n in legs]
        J = np.vstack(rows) if rows else np.zeros((0, model.nv))
        if not rows:
            forces = np.zeros(0)
        elif scale is None:
            forces = np.linalg.lstsq(J[:, :6].T, g[:6], rcond=None)[0]
        else:
            forces = scale * np.linalg.lstsq(J[:, :6].T * scale, g[:6], rcond=None)[0]
        tau = (g - J.T @ forces)[6:]
        return tau, {n: forces[3 * k:3 * k + 3].copy() for k, n in enumerate(legs)}

    # ------------------------------------------------------------------ description
    def effort_limits(self) -> np.ndarray:
        """Effort limit of each joint after the free flyer [N m or N] (inf where none)."""
        limits = np.array(self.model.effortLimit[6:], dtype=float)
        limits[np.abs(limits) >= 1e300] = np.inf
        return limits

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: sizes, mass, gravity, legs with joints, foot and indices."""
        return {
            "robot": self.name,
            "source": self.source,
            "nq": self.nq,
            "nv": self.nv,
            "configuration": "q = [x, y, z, qx, qy, qz, qw, joints...] (pinocchio), "
                             "v = [v_body, omega_body, joint rates]",
            "base_frame": self.base_frame,
            "total_mass": self.total_mass,
            "gravity": self.gravity.tolist(),
            "legs": {name: {"joints": list(leg.joints), "foot": leg.foot,
                            "q_index": leg.q_index.tolist(), "v_index": leg.v_index.tolist(),
                            "foot_radius": self.foot_radius(name)}
                     for name, leg in self.legs.items()},
        }

    def summary(self) -> str:
        """Human-readable table: sizes, mass, each leg's joints, foot and indices."""
        lines = [f"robot '{self.name}' from {self.source}: nq = {self.nq}, nv = {self.nv} "
                 f"(free flyer + {self.nv - 6} joints), mass {self.total_mass:.4g} kg, "
                 f"gravity {np.round(self.gravity, 4).tolist()} m/s^2",
                 "  q = [x, y, z, qx, qy, qz, qw, joints...]; v = [v_body, omega_body, "
                 "joint rates] (pinocchio)",
                 f"  {'leg':<8}{'foot':<18}{'q index':<16}{'v index':<16}joints"]
        for name, leg in self.legs.items():
            qi = f"{leg.q_index.min()}..{leg.q_index.max()}"
            vi = f"{leg.v_index.min()}..{leg.v_index.max()}"
            lines.append(f"  {name:<8}{leg.foot:<18}{qi:<16}{vi:<16}{', '.join(leg.joints)}")
        return "\n".join(lines)


# ---------------------------------------------------------------------- loading
def _check_base(base: object) -> None:
    """A body placement must be a ``pinocchio.SE3`` (or None), never Boost's ArgumentError."""
    if base is not None and not isinstance(base, pin.SE3):
        raise ParameterError(f"base must be a pinocchio.SE3 placement of the body, got "
                             f"{type(base).__name__} {base!r:.40}")


def load_robot(source: str | os.PathLike, legs: Mapping[str, Sequence[str]] | None = None,
               feet: Mapping[str, str] | None = None,
               package_dirs: Sequence[str | os.PathLike] | str | os.PathLike | None = None,
               gravity: float | ArrayLike | None = None, geometry: bool = True,
               name: str | None = None, foot_pattern: str = FOOT_PATTERN,
               standing_angles: Mapping[str, float] | Sequence[float] | None = None
               ) -> Robot:
    """A floating-base robot from a URDF: Pinocchio's free flyer at its root link.

    The URDF is read and checked first (:func:`~uwrctl_pin.legs.urdf.read_urdf`), then
    built with ``pin.buildModelFromUrdf(..., pin.JointModelFreeFlyer())``. A URDF whose
    root link connects to the rest by a ``floating`` joint already floats: it is built as
    it is (that joint is the free flyer).

    Args:
        source: URDF path or XML text.
        legs, feet, foot_pattern: As in :meth:`Robot.from_model`.
        package_dirs: Folders for ``package://`` URIs.
        gravity: Gravity magnitude along -z [m/s^2] or a 3-vector; None keeps 9.81 along -z.
        geometry: Load the visual and collision geometry (meshes must then exist).
        name: Robot name; default the URDF's.
        standing_angles: Default joint angles of :meth:`Robot.standing_configuration`.

    Raises:
        URDFError: The file is missing or malformed (see ``read_urdf``).
        FixedBaseError: The URDF fixes its root to a ``world`` link (the ROS convention for
            a bolted robot), or its root joint is planar: a Robot floats in 3-D.
        JointSelectionError and its subclasses: Bad legs (see :meth:`Robot.from_model`).
    """
    dirs = [str(d) for d in (package_folders(package_dirs) or [])]
    desc = read_urdf(source, dirs, check_meshes=geometry)
    children = {j.child for j in desc.joints}
    roots = [link.name for link in desc.links if link.name not in children]
    root = roots[0] if roots else ""
    from_root = [j for j in desc.joints if j.parent == root]
    if root == "world" and not any(j.type == "floating" for j in from_root):
        fixing = ", ".join(f"'{j.name}' ({j.type})" for j in from_root) or "none"
        raise FixedBaseError(
            f"URDF {desc.origin} fixes the robot to the world: its root link is 'world' "
            f"(joint(s) {fixing}); a Robot has a floating base: remove the world link and "
            f"its joint (or load one leg with load_leg for a fixed base)")
    planar = [j.name for j in desc.joints if j.type == "planar"]
    if planar:
        raise FixedBaseError(f"URDF {desc.origin} has planar joint(s) {', '.join(planar)}; a "
                             f"Robot's base is a 3-D free flyer")
    floating = [j for j in desc.joints if j.type == "floating"]
    own_flyer = len(floating) == 1 and floating[0].parent == root and len(from_root) == 1
    if floating and not own_flyer:
        raise JointSelectionError(
            f"URDF {desc.origin}: floating joint(s) {', '.join(j.name for j in floating)} "
            f"below the root link '{root}'; only the body may float")
    mesh_dirs = dirs if desc.origin == "<string>" else [str(Path(desc.origin).resolve().parent),
                                                        *dirs]
    # A link named as a joint becomes <name>_link (Pinocchio's reduced models would find
    # two frames of that name; anymal_c's LF_HAA is both), as for a leg.
    xml = pinocchio_xml(desc)
    key = (xml, tuple(mesh_dirs), own_flyer, geometry)
    built = _INSTALLED_BUILDS.get(key) if _installed(desc.origin) else None
    if built is None:
        try:
            model = pin.buildModelFromXML(xml) if own_flyer else \
                pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())
            visual = collision = None
            if geometry:
                visual = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL,
                                                     package_dirs=mesh_dirs)
                collision = pin.buildGeomFromUrdfString(model, xml,
                                                        pin.GeometryType.COLLISION,
                                                        package_dirs=mesh_dirs)
        except Exception as exc:  # Pinocchio's C++ text
            reason = " ".join(str(exc).split())
            raise URDFError(f"Pinocchio cannot build URDF {desc.origin}: {reason}") from None
        built = (model, visual, collision)
        if _installed(desc.origin):
            _INSTALLED_BUILDS[key] = built
    model = built[0].copy()
    visual, collision = (None if x is None else x.copy() for x in built[1:])
    if gravity is not None:
        model.gravity.linear = gravity_vector(gravity)
    return Robot(model, visual, collision, legs, feet, name or desc.name, source=desc.origin,
                 foot_pattern=foot_pattern, standing_angles=standing_angles)


#: Models and geometries built from installed URDFs (example-robot-data's, in
#: site-packages), by their text, mesh folders and options: each load gets copies. Their
#: meshes take seconds to read (go1's visuals 3-4 s) and an installed package's files do
#: not change while the process runs; any other file is read every time.
_INSTALLED_BUILDS: dict[tuple[Any, ...], tuple[Any, Any, Any]] = {}


def _installed(origin: str) -> bool:
    """Whether a URDF lies in an installed package (site-packages or dist-packages)."""
    if origin == "<string>":
        return False
    return any(part in ("site-packages", "dist-packages") for part in Path(origin).parts)


def example_robot(robot: str, legs: Mapping[str, Sequence[str]] | None = None,
                  feet: Mapping[str, str] | None = None, gravity: float | ArrayLike | None = None,
                  geometry: bool = True) -> Robot:
    """An example-robot-data robot on a floating base, e.g. ``example_robot("solo12")``.

    Args:
        robot: A short name of :data:`~uwrctl_pin.legs.robots.EXAMPLE_ROBOTS` (solo12, go1,
            a1, anymal, hyq, ...) or a URDF path below example-robot-data's ``robots/``.
    """
    path, _ = example_robot_urdf(robot)
    return load_robot(path, legs, feet, package_dirs=[example_robot_data_share()],
                      gravity=gravity, geometry=geometry, name=robot)


# ---------------------------------------------------------------------- the tree
def _check_floating_root(model: pin.Model, label: str) -> None:
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer" \
            or model.parents[1] != 0:
        first = model.joints[1].shortname() if model.njoints > 1 else "none"
        raise FixedBaseError(
            f"{label} has no free-flyer root joint (joint 1 is {first}); a Robot has a "
            f"floating base: build the model with pin.buildModelFromUrdf(path, "
            f"pin.JointModelFreeFlyer())")
    others = [model.names[j] for j in range(2, model.njoints)
              if model.joints[j].shortname() in ("JointModelFreeFlyer", "JointModelPlanar")]
    if others:
        raise JointSelectionError(f"{label}: joint(s) {', '.join(others)} float below the "
                                  f"body; only the root joint may")


def _base_frame(model: pin.Model) -> str:
    bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY
              and f.parentJoint == 1]
    return bodies[0] if bodies else model.names[1]


def _chain(model: pin.Model, joint: int) -> list[int]:
    """Joint ids from below the free flyer down to ``joint`` (the body outwards)."""
    chain = []
    while joint > 1:
        chain.append(joint)
        joint = model.parents[joint]
    return chain[::-1]


def _leaf_feet(model: pin.Model) -> list[int]:
    """Frames ending a branch: on a joint with no child joint, the farthest body there."""
    has_child = {model.parents[j] for j in range(1, model.njoints)}
    feet = []
    for j in range(2, model.njoints):
        if j in has_child:
            continue
        bodies = [i for i, f in enumerate(model.frames)
                  if f.parentJoint == j and f.type == pin.FrameType.BODY]
        if bodies:
            feet.append(max(bodies, key=lambda i: np.linalg.norm(
                model.frames[i].placement.translation)))
    return feet


def _pattern_feet(model: pin.Model, pattern: re.Pattern[str]) -> list[int]:
    found = [i for i, f in enumerate(model.frames)
             if f.type == pin.FrameType.BODY and f.parentJoint > 1 and pattern.search(f.name)]
    if found:
        return found
    # Frames of other types (an operational frame named foot) when no body matches.
    return [i for i, f in enumerate(model.frames)
            if f.type == pin.FrameType.OP_FRAME and f.parentJoint > 1 and pattern.search(f.name)]


def _leg_name(foot: str, pattern: re.Pattern[str]) -> str:
    stripped = pattern.sub("", foot).strip("_-. ")
    return stripped or foot


def _movable(model: pin.Model) -> list[str]:
    return [model.names[j] for j in range(2, model.njoints)]


def _find_legs(model: pin.Model, legs: Mapping[str, Sequence[str]] | None,
               feet: Mapping[str, str] | None, foot_pattern: str,
               label: str) -> dict[str, RobotLeg]:
    """The legs, found from the tree or checked from the given names."""
    try:
        pattern = re.compile(foot_pattern, re.IGNORECASE)
    except (re.error, TypeError) as exc:
        raise ParameterError(f"foot_pattern {foot_pattern!r} is not a regular expression: "
                             f"{exc}") from None
    frame_names = [f.name for f in model.frames]
    if feet is not None and not isinstance(feet, Mapping):
        raise ParameterError(f"feet must map leg names to foot frames, got {feet!r:.60}")
    if legs is not None and not isinstance(legs, Mapping):
        raise ParameterError(f"legs must map leg names to joint lists, got {legs!r:.60}")
    foot_ids: dict[str, int] = {}
    for leg, foot in (feet or {}).items():
        if not isinstance(foot, str) or not model.existFrame(foot):
            candidates = sorted({model.frames[i].name for i in _pattern_feet(model, pattern)
                                 + _leaf_feet(model)})
            raise FootFrameError(f"unknown foot frame {foot!r} of leg '{leg}' in {label}; "
                                 f"candidates: {', '.join(candidates)}")
        foot_ids[leg] = model.getFrameId(foot)

    if legs is None:
        if feet is None:
            # A foot frame on the body is no leg's foot: named, never dropped (the leg
            # whose foot it was would vanish from the robot).
            on_body = [f.name for f in model.frames if f.parentJoint <= 1
                       and f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
                       and pattern.search(f.name) and f.name != _base_frame(model)]
            if on_body:
                raise MissingFootError(
                    f"foot frame(s) {', '.join(on_body)} of {label} are fixed to the body: "
                    f"no joint moves them, so they are no leg's foot; attach each foot below "
                    f"its leg's last joint, or give legs=... and feet=...")
            found = _pattern_feet(model, pattern) or _leaf_feet(model)
            found = [i for i in found if _chain(model, model.frames[i].parentJoint)]
            if not found:
                raise MissingFootError(f"no foot frame found in {label} (no frame matches "
                                       f"'{foot_pattern}' and no leaf frame moves); give "
                                       f"feet={{leg: frame}}")
            names = [_leg_name(model.frames[i].name, pattern) for i in found]
            if len(set(names)) < len(names):
                names = [model.frames[i].name for i in found]
            foot_ids = dict(zip(names, found, strict=True))
        joints_of = {leg: [model.names[j] for j in _chain(model, model.frames[i].parentJoint)]
                     for leg, i in foot_ids.items()}
    else:
        movable = _movable(model)
        joints_of = {}
        for leg, joints in legs.items():
            if isinstance(joints, str):
                joints = [n.strip() for n in joints.split(",") if n.strip()]
            joints = list(joints)
            if not joints:
                raise JointSelectionError(f"leg '{leg}' of {label} has no joints")
            for joint in joints:
                if joint not in movable:
                    raise JointSelectionError(f"unknown joint '{joint}' in leg '{leg}' of "
                                              f"{label}; joints: {', '.join(movable)}")
            twice = sorted({n for n in joints if joints.count(n) > 1})
            if twice:
                raise JointSelectionError(f"leg '{leg}' of {label} lists joint(s) "
                                          f"{', '.join(twice)} twice")
            joints_of[str(leg)] = joints
        unknown = [leg for leg in foot_ids if leg not in joints_of]
        if unknown:
            raise ParameterError(f"feet given for unknown leg(s) {', '.join(unknown)}; legs: "
                                 f"{', '.join(joints_of)}")
        candidates = _pattern_feet(model, pattern) or _leaf_feet(model)
        for leg, joints in joints_of.items():
            if leg in foot_ids:
                continue
            last = model.getJointId(joints[-1])
            below = [i for i in candidates
                     if last in _chain(model, model.frames[i].parentJoint)]
            if len(below) != 1:
                what = "no foot frame" if not below else \
                    f"{len(below)} foot frames ({', '.join(frame_names[i] for i in below)})"
                raise MissingFootError(
                    f"leg '{leg}' of {label} has {what} below its last joint '{joints[-1]}'; "
                    f"give feet={{'{leg}': frame}}")
            foot_ids[leg] = below[0]

    # Every leg's joints must move its foot, and no joint may be in two legs.
    owner: dict[str, str] = {}
    out: dict[str, RobotLeg] = {}
    for leg, joints in joints_of.items():
        foot_id = foot_ids[leg]
        chain = _chain(model, model.frames[foot_id].parentJoint)
        chain_names = [model.names[j] for j in chain]
        if not joints:
            raise MissingFootError(f"foot frame '{frame_names[foot_id]}' of leg '{leg}' in {label} "
                                   f"is on the body: no joint moves it")
        off = [j for j in joints if j not in chain_names]
        if off:
            raise FootNotBelowLegError(
                f"foot frame '{frame_names[foot_id]}' of leg '{leg}' in {label} is not below "
                f"joint(s) {', '.join(off)} of the leg (it is moved by "
                f"{', '.join(chain_names) or 'no joint'})")
        for joint in joints:
            if joint in owner:
                raise SharedJointError(f"legs '{owner[joint]}' and '{leg}' of {label} share "
                                       f"joint '{joint}'; give legs=... with disjoint joints")
            owner[joint] = leg
        ordered = [n for n in chain_names if n in joints]  # kinematic order
        ids = tuple(model.getJointId(n) for n in ordered)
        for n, j in zip(ordered, ids, strict=True):
            kind = model.joints[j].shortname()
            if kind not in _ONE_DOF:
                raise JointSelectionError(f"joint '{n}' of leg '{leg}' in {label} is a "
                                          f"{kind}; a leg takes one-DoF joints")
        q_index = np.concatenate([np.arange(model.joints[j].idx_q,
                                            model.joints[j].idx_q + model.joints[j].nq)
                                  for j in ids])
        v_index = np.array([model.joints[j].idx_v for j in ids])
        out[leg] = RobotLeg(leg, tuple(ordered), frame_names[foot_id], ids, q_index, v_index)
    if not out:
        raise LegDefinitionError(f"{label} has no legs")
    # The order of the legs' first joints in the model (a stable, tree-derived order).
    return dict(sorted(out.items(), key=lambda item: item[1].joint_ids[0])) if legs is None \
        else out
