"""The whole robot as a plant: a floating base, its legs, the water and the terrain.

:class:`RobotPlant` steps a Pinocchio model whose root is a free-flyer (the body) with
revolute, continuous or prismatic joints below it (the legs), under

* the joint torques ``tau`` of the actuated joints, held over the control tick;
* gravity, and the water on every body (buoyancy, added mass as inertia ``I + M_A``, drag
  and the added-mass terms relative to a current: :mod:`uwrctl_pin.effects.water`);
* the terrain at every contact point (the feet): Hunt-Crossley normal force along the
  terrain's local normal and friction, by default an anchored tangential spring-damper
  clipped to the cone (a loaded foot inside its cone sticks; the anchors are the plant's
  state, updated once per RK4 step), or regularised Coulomb
  (:mod:`uwrctl_pin.effects.contact`, :mod:`uwrctl_pin.effects.terrain`);

with one compiled call per control tick (:func:`~.robot_kernel.robot_step`: the
articulated-body algorithm with the water and the contacts at each of RK4's stages, the
configuration integrated on SE(3) x R^n).

Its contract has the shape of :class:`~uwrctl_pin.plants.base.Plant`'s (``reset``, ``step``,
``q``, ``v``, ``signals``, ``describe``) but the state is the whole robot's, in
Pinocchio's conventions: ``q`` (nq = nv + 1) is the base position [m] in the world, its
orientation as a unit quaternion (qx, qy, qz, qw) and the joint positions in model order;
``v`` (nv) is the base's linear and angular velocity in the base frame, then the joint
velocities. ``tau`` holds the actuated joints only (:attr:`RobotPlant.joint_names`).

:class:`ReferenceRobotPlant` is the same plant on Pinocchio's composite-rigid-body path,
``(M + M_A(q)) qdd = tau + f_water + sum_feet J_p^T f_p - (C qd + g)`` (``crba``,
``nonLinearEffects``, the water's CRBA-path stage and the feet's frame Jacobians), which
the tests hold the compiled plant to.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..effects.contact import (
    ANCHOR_SET,
    ANCHOR_WIDTH,
    ContactModel,
    Friction,
    contact_force,
    contact_sized_for_load,
    foot_effective_mass,
)
from ..effects.terrain import FlatTerrain, Terrain, heightfield_lookup
from ..effects.water.bodies import LinkHydrodynamics, LinkOverride, hydrodynamics_from_geometry
from ..effects.water.effect import joint_tables, link_tables
from ..effects.water.kernel import ENV_WIDTH, JOINT_FREEFLYER, WORK_WIDTH, pack, water_stage
from ..effects.water.medium import ConstantCurrent, Water
from ..exceptions import FootFrameError, JointSelectionError, ParameterError, ShapeError
from ..limits import MAX_SUBSTEPS
from ..robot.robot import Robot
from . import robot_kernel as rk

__all__ = ["RobotPlant", "ReferenceRobotPlant", "free_flyer_model", "merged_by_joint"]


def free_flyer_model(urdf: str | Path, package_dirs: Sequence[str | Path] = ()
                     ) -> tuple[pin.Model, pin.GeometryModel]:
    """A URDF's model on a free-flyer root and its collision geometry."""
    path = str(urdf)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    geometry = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION,
                                     package_dirs=[str(p) for p in package_dirs])
    return model, geometry


def merged_by_joint(records: Sequence[LinkHydrodynamics]) -> list[LinkHydrodynamics]:
    """The links' water properties summed per joint (exact: all are in the joint's frame).

    Volumes add at their volume-weighted centre (the resultant of the buoyancies), added
    masses add (the same frame), drag elements are kept one by one.
    """
    by_joint: dict[int, list[LinkHydrodynamics]] = {}
    for record in records:
        by_joint.setdefault(record.joint, []).append(record)
    out = []
    for joint, group in by_joint.items():
        if len(group) == 1:
            out.append(group[0])
            continue
        volume = sum(r.volume for r in group)
        centre = (sum(r.volume * r.centre for r in group) / volume if volume > 0
                  else group[0].centre.copy())
        out.append(LinkHydrodynamics(
            link="+".join(r.link for r in group), joint=joint,
            placement=group[0].placement, volume=volume, centre=np.asarray(centre),
            added_mass=np.asarray(sum(r.added_mass for r in group)),
            elements=np.concatenate([r.elements for r in group]),
            shapes=[s for r in group for s in r.shapes]))
    return out


class RobotPlant:
    """A floating-base robot in water on a terrain, one compiled call per control tick.

    Args:
        model: Pinocchio model whose root joint is a free-flyer (e.g.
            ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``).
        feet: Frame names of the contact points (their origins touch the terrain).
        terrain: The seabed (default flat at z = 0).
        water: The medium (density, current); None or density 0: dry.
        contact: The contact law; default sized for the dry weight shared by the feet
            (1 mm static penetration, mu 0.5, anchored friction). The anchored law's
            damping, where not given, is resolved for the lightest foot's effective mass
            (:func:`~uwrctl_pin.effects.contact.foot_effective_mass` at the model's neutral
            configuration, the touching point of each foot's sphere): :attr:`contact` is
            the resolved law, :attr:`foot_mass` that mass.
        collision_model: Collision geometry the water's volumes, added mass and drag come
            from (:func:`~uwrctl_pin.effects.water.bodies.hydrodynamics_from_geometry`).
        records: Ready-made per-link water properties (instead of the geometry's).
        overrides: Per-link overrides of the geometry's water properties.
        actuated: Joint names the torque drives, in its order; default every joint below
            the base, in model order.
        substeps: RK4 steps per control tick (>= 1).
        foot_radius: Radius [m] of each foot's sphere centred on its frame (one number or
            one per foot; 0: the frame's origin is the contact point).

    Raises:
        ParameterError: The root is not a free-flyer, a joint type is not covered, a
            free-flyer's armature is not zero, or an argument is invalid (named).
        FootFrameError: A foot frame does not exist (the model's frames listed).
        JointSelectionError: An actuated joint is unknown or is the base.
    """

    name = "robot-aba-rk4"

    def __init__(self, model: pin.Model, feet: Sequence[str], terrain: Terrain | None = None,
                 water: Water | None = None, contact: ContactModel | None = None,
                 collision_model: pin.GeometryModel | None = None,
                 records: list[LinkHydrodynamics] | None = None,
                 overrides: Mapping[str, LinkOverride | dict[str, Any]] | None = None,
                 actuated: Sequence[str] | None = None, substeps: int = 1,
                 foot_radius: ArrayLike | float = 0.0) -> None:
        if not isinstance(model, pin.Model):
            raise ParameterError(f"a RobotPlant needs a pinocchio.Model, got "
                                 f"{type(model).__name__}")
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer" \
                or model.parents[1] != 0:
            root = model.joints[1].shortname() if model.njoints > 1 else "none"
            raise ParameterError(f"a RobotPlant's root joint must be a free-flyer, got "
                                 f"{root} ('{model.names[1] if model.njoints > 1 else ''}');"
                                 f" build the model with pin.JointModelFreeFlyer()")
        # typeshed's int is no numbers.Integral; the check is for untyped callers (TOML).
        if isinstance(substeps, bool) \
                or not isinstance(cast(object, substeps), numbers.Integral) \
                or not 1 <= substeps <= MAX_SUBSTEPS:
            raise ParameterError(f"substeps must be an integer in [1, {MAX_SUBSTEPS}], got "
                                 f"{substeps!r}")
        self.model = model.copy()
        self.data = self.model.createData()
        self.collision_model = collision_model
        self.substeps = int(substeps)
        self.terrain = FlatTerrain() if terrain is None else terrain
        if not isinstance(self.terrain, Terrain):
            raise ParameterError(f"terrain must be a Terrain, got {type(terrain).__name__}")
        self.water = water
        if water is not None and not isinstance(water, Water):
            raise ParameterError(f"water must be a Water, got {type(water).__name__}")
        jinfo, jconst = joint_tables(self.model)  # refuses joint types it does not cover
        extra_ff = [self.model.names[j] for j in range(2, self.model.njoints)
                    if jinfo[j, 1] == JOINT_FREEFLYER]
        if extra_ff:
            raise ParameterError(f"only the root may be a free-flyer; also free-flyers: "
                                 f"{', '.join(extra_ff)}")
        if np.any(self.model.armature[:6] != 0.0):
            raise ParameterError(f"the base's armature must be zero, got "
                                 f"{self.model.armature[:6].tolist()}")
        self._select_actuated(actuated)
        self._attach_feet(feet, foot_radius)
        mass = sum(inertia.mass for inertia in self.model.inertias[1:])
        self.mass = float(mass)
        g = float(np.linalg.norm(self.model.gravity.linear))
        self.contact = contact if contact is not None else contact_sized_for_load(
            max(self.mass * max(g, 1e-9) / max(len(self.feet), 1), 1e-9))
        if not isinstance(self.contact, ContactModel):
            raise ParameterError(f"contact must be a ContactModel, got "
                                 f"{type(self.contact).__name__}")
        self.foot_mass: float | None = None
        if self.contact.friction is Friction.ANCHOR and self.contact.tangential_damping is None:
            down = np.array([0.0, 0.0, -1.0])
            self.foot_mass = foot_effective_mass(
                self.model, self._foot_ids, self.foot_radii[:, None] * down)
        self.contact = self.contact.for_foot(self.foot_mass)
        self._pack_water(jinfo, jconst, records, overrides)
        nq, nv = self.model.nq, self.model.nv
        self.nq, self.nv = nq, nv
        self._q = pin.neutral(self.model)
        self._v = np.zeros(nv)
        self._tau = np.zeros(nv)
        self._law = self.contact.law()
        hf = self.terrain.heightfield
        self._hf_meta, self._heights = hf.meta, np.ascontiguousarray(hf.heights)
        k = len(self.feet)
        self._scratch = np.zeros((k, rk.CONTACT_SCRATCH_WIDTH))
        self._cout = np.zeros((k, rk.CONTACT_OUT_WIDTH))
        self._cmean = np.zeros((k, 4))
        self._parts = np.zeros((4, nv))
        self._st = rk.step_scratch(nq)
        self._acc = np.zeros(nv)

    @classmethod
    def from_robot(cls, robot: Robot, **options: Any) -> RobotPlant:
        """The plant of a :class:`~uwrctl_pin.robot.robot.Robot`.

        Its model, collision geometry (the water's), every leg's foot with its sphere's
        radius, its joints actuated; ``options`` as the constructor's (terrain, water,
        contact, ...).
        """
        if not isinstance(robot, Robot):
            raise ParameterError(f"from_robot needs a Robot, got {type(robot).__name__}")
        names = list(robot.legs)
        options.setdefault("collision_model", robot.collision_model)
        options.setdefault("foot_radius", [robot.foot_radius(n) for n in names])
        return cls(robot.model, [robot.legs[n].foot for n in names], **options)

    # ------------------------------------------------------------------ set-up
    def _select_actuated(self, actuated: Sequence[str] | None) -> None:
        model = self.model
        joints = list(model.names)[2:]
        names = joints if actuated is None else list(actuated)
        unknown = [n for n in names if n not in joints]
        if unknown:
            raise JointSelectionError(
                f"robot has no actuated joint(s) {', '.join(map(repr, unknown))}; its "
                f"joints below the base: {', '.join(joints)}")
        if len(set(names)) != len(names):
            raise JointSelectionError(f"actuated joints named twice: {names}")
        self.joint_names = tuple(names)
        self.p = len(names)
        ids = [model.getJointId(n) for n in names]
        self.actuated_v = np.array([model.joints[j].idx_v for j in ids], dtype=np.int64)
        self.actuated_q = np.array([model.joints[j].idx_q for j in ids], dtype=np.int64)
        #: Actuated joints that are continuous: their q holds (cos, sin) from actuated_q.
        self.continuous = np.array([model.joints[j].nq == 2 for j in ids], dtype=bool)
        self.effort_limit = np.array(model.effortLimit)[self.actuated_v]

    def _attach_feet(self, feet: Sequence[str], radii: ArrayLike | float) -> None:
        model = self.model
        feet = (feet,) if isinstance(feet, str) else tuple(feet)
        missing = [f for f in feet if not model.existFrame(f)]
        if missing:
            names = [f.name for f in model.frames][1:]
            raise FootFrameError(f"robot has no foot frame(s) {', '.join(map(repr, missing))};"
                                 f" its frames: {', '.join(names)}")
        try:
            r = np.broadcast_to(np.asarray(radii, dtype=float), (len(feet),)).copy()
        except (TypeError, ValueError):
            raise ParameterError(f"foot_radius must be one number or one per foot "
                                 f"({len(feet)}), got {radii!r}") from None
        if not np.all(np.isfinite(r)) or np.any(r < 0):
            raise ParameterError(f"foot radii must be finite and >= 0 m, got {r.tolist()}")
        self.foot_radii = r
        self.feet = feet
        self._foot_ids = [model.getFrameId(f) for f in feet]
        self._contacts = np.array([model.frames[i].parentJoint for i in self._foot_ids],
                                  dtype=np.int64)
        self._points = np.zeros((len(feet), 4))
        for c, i in enumerate(self._foot_ids):
            self._points[c, :3] = model.frames[i].placement.translation
        self._points[:, 3] = self.foot_radii
        self._slip = np.zeros(len(feet))

    def _pack_water(self, jinfo: np.ndarray, jconst: np.ndarray,
                    records: list[LinkHydrodynamics] | None,
                    overrides: Mapping[str, LinkOverride | dict[str, Any]] | None) -> None:
        wet = self.water is not None and self.water.wet
        rho = self.water.density if wet and self.water is not None else 0.0
        if wet:
            if records is None:
                records = hydrodynamics_from_geometry(self.model, self.collision_model,
                                                      overrides)
            self.records = records
        else:
            self.records = []
        # One row per joint, not per link: the kernel's per-body work is per joint.
        links, link_data, elements = link_tables(merged_by_joint(self.records), rho)
        self._tables, self._consts = pack(jinfo, jconst, links, link_data, elements)
        self._env = np.zeros(ENV_WIDTH)
        self._env[0] = rho
        self._env[1:4] = self.model.gravity.linear
        self._env[7] = 1.0
        self._work = np.zeros((self.model.njoints, WORK_WIDTH))
        self._read_current()

    def _read_current(self) -> None:
        if self.water is not None:
            self._env[4:7] = self.water.current.velocity()

    # ------------------------------------------------------------------ contract
    def check_state(self, q: ArrayLike, v: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) as float arrays of the model's sizes, finite, the quaternion normalised.

        Raises:
            ShapeError: Wrong sizes (nq, nv named).
            ParameterError: Non-finite entries or a zero quaternion.
        """
        q = np.array(q, dtype=float).reshape(-1)
        v = np.array(v, dtype=float).reshape(-1)
        if q.shape != (self.nq,) or v.shape != (self.nv,):
            raise ShapeError(f"robot state needs q of {self.nq} (position, quaternion x y z w,"
                             f" joints) and v of {self.nv}, got {q.size} and {v.size}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise ParameterError("robot state (q, v) must be finite")
        norm = float(np.linalg.norm(q[3:7]))
        if norm < 1e-12:
            raise ParameterError(f"base quaternion must be non-zero, got {q[3:7].tolist()}")
        q[3:7] /= norm
        return q, v

    def reset(self, t0: float, q0: ArrayLike, v0: ArrayLike) -> None:
        """Set the whole state (q0 of nq, v0 of nv) at t0; restart the current's process."""
        q, v = self.check_state(q0, v0)
        self._q[:] = q
        self._v[:] = v
        self._slip[:] = 0.0
        self._cout[:] = 0.0
        self._scratch[:] = 0.0  # every anchor released: set where a foot touches
        self._parts[:] = 0.0
        if self.water is not None:
            self.water.current.reset(t0)
        self._read_current()

    def step(self, t: float, tau: ArrayLike, dt: float) -> bool:
        """Advance by dt under ``tau`` (p,) held on the actuated joints.

        Returns:
            False if the state came out non-finite.

        Raises:
            ShapeError: ``tau`` is not of the actuated joints' size.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.p,):
            raise ShapeError(f"robot torque needs {self.p} values (the actuated joints), got "
                             f"shape {tau.shape}")
        self._tau[self.actuated_v] = tau
        ok = self._advance(dt / self.substeps)
        self._slip += self._cout[:, 5] * dt
        if self.water is not None:
            self.water.current.advance(t, dt)
            self._read_current()
        return ok

    def _advance(self, h: float) -> bool:
        return bool(rk.robot_step(h, self.substeps, self._q, self._v, self._tau, self._tables,
                                  self._consts, self._env, self._work, self._contacts,
                                  self._points, self._law, self._hf_meta, self._heights,
                                  self._scratch, self._cout, self._parts, self._st,
                                  self._cmean))

    def kernel_form(self) -> dict[str, Any] | None:
        """The live arrays of :func:`~.robot_kernel.robot_step` for a compiled engine, or None.

        ``{"q", "v", "tau", "tables", "consts", "env", "work", "contacts", "points", "law",
        "hf_meta", "heights", "scratch", "cout", "parts", "st", "cmean"}`` in that call's
        order, then ``"slip"`` (the feet's slip distances :meth:`step` accumulates) and
        ``"substeps"``. An engine that steps them as :meth:`step` does (``tau`` of the
        actuated joints at ``actuated_v``, ``h = dt / substeps``, ``slip += cout[:, 5] dt``)
        leaves the plant as its own steps would. None for a subclass that overrides
        ``reset``, ``step``, ``acceleration`` or ``_advance`` (the reference plant), or under
        a current that changes in time (its ``advance`` runs in Python).
        """
        cls = type(self)
        if any(getattr(cls, name) is not getattr(RobotPlant, name)
               or name in vars(self) for name in ("reset", "step", "acceleration", "_advance")):
            return None
        if self.water is not None and type(self.water.current) is not ConstantCurrent:
            return None
        return {"q": self._q, "v": self._v, "tau": self._tau, "tables": self._tables,
                "consts": self._consts, "env": self._env, "work": self._work,
                "contacts": self._contacts, "points": self._points, "law": self._law,
                "hf_meta": self._hf_meta, "heights": self._heights, "scratch": self._scratch,
                "cout": self._cout, "parts": self._parts, "st": self._st, "cmean": self._cmean,
                "slip": self._slip, "substeps": self.substeps}

    @property
    def q(self) -> np.ndarray:
        """The configuration (nq,) (a view: copy to keep)."""
        return self._q

    @property
    def v(self) -> np.ndarray:
        """The velocity (nv,) (a view: copy to keep)."""
        return self._v

    @property
    def kernel_tables(self) -> np.ndarray:
        """The compiled kernel's joint and link table (read-only; see ``pack``)."""
        return self._tables

    @property
    def joint_q(self) -> np.ndarray:
        """Actuated joint positions (p,) (a copy).

        A continuous joint's is its angle ``atan2(sin, cos)`` of its two coordinates.
        """
        q = self._q[self.actuated_q]
        if self.continuous.any():
            i = self.actuated_q[self.continuous]
            q[self.continuous] = np.arctan2(self._q[i + 1], self._q[i])
        return q

    @property
    def joint_v(self) -> np.ndarray:
        """Actuated joint velocities (p,) (a copy)."""
        return self._v[self.actuated_v]

    def acceleration(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """Accelerations (nv,) at (q, v) under the generalized force ``tau`` (nv, a copy).

        The compiled stage (water, contacts, free-flyer ABA), at the current's velocity now.
        """
        q, v = self.check_state(q, v)
        tau = np.array(tau, dtype=float).reshape(self.nv)
        rk.robot_dynamics(q, v, tau, self._tables, self._consts, self._env, self._work,
                          self._contacts, self._points, self._law, self._hf_meta,
                          self._heights, self._scratch, self._cout, self._acc)
        return self._acc.copy()

    def buoyancy(self, q: ArrayLike) -> np.ndarray:
        """The water's buoyancy as a generalized force (nv,) at q (zeros when dry).

        The compiled stage run at q at rest, and the water's parts of that stage read
        (``aba_water_parts``): the same numbers the plant integrates; the plant's own state is
        not touched. A plan's feed-forward uses it:
        ``robot.stance_torques(q, generalized_force=plant.buoyancy(q))``. (Before 0.2 this
        read the parts the last :meth:`step` had left, which its ``acceleration`` does not
        compute: zeros before the first step, whatever q, so every wet plan's feed-forward
        carried the dry weight.)
        """
        return self._water_parts(q, np.zeros(self.nv))[0]

    def water_force(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """The water's generalized force (nv,) at (q, v): buoyancy, drag and the added
        mass's velocity terms, at the current's velocity now (zeros when dry).

        As :meth:`buoyancy` (the compiled stage's water parts, the plant's state untouched),
        less the added mass's acceleration term, which needs the acceleration. A walk plan's
        feed-forward balances it at the planned state (``plan_walk(water_force=...)``).
        """
        return self._water_parts(q, v)[3]

    def inertia(self, q: ArrayLike) -> np.ndarray:
        """The generalized inertia (nv, nv) at q with the water's added inertia: M(q) + M_A(q).

        ``pin.crba`` and the water's stage (``sum_i J_i^T M_A,i J_i``) as the plant's
        CRBA path computes them (:class:`ReferenceRobotPlant`); dry, M(q) alone. Its base
        rows times v are the whole robot's momentum with the water it carries along (in
        the base frame): a walk plan keeps their linear part smooth
        (``plan_walk(inertia=...)``).
        """
        q, _ = self.check_state(q, np.zeros(self.nv))
        model, data = self.model, self.data
        pin.crba(model, data, q, pin.Convention.WORLD)
        M = np.triu(data.M) + np.triu(data.M, 1).T
        if not (self.water is not None and self.water.wet):
            return M
        pin.computeJointJacobians(model, data, q)
        J = data.J.reshape(6, model.nv)
        parts, added = np.zeros((4, model.nv)), np.zeros((model.nv, model.nv))
        water_stage(q, np.zeros(model.nv), J, self._tables, self._consts, self._env.copy(),
                    np.zeros_like(self._work), parts, added)
        return M + added

    def _water_parts(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """(4, nv) the water's parts (buoyancy, drag, added-mass velocity terms, sum) at
        (q, v), the plant's state untouched."""
        if not (self.water is not None and self.water.wet):
            return np.zeros((4, self.nv))
        saved = (self._cout.copy(), self._parts.copy(), self._scratch.copy(),
                 self._work.copy())
        self.acceleration(q, v, np.zeros(self.nv))
        parts = np.zeros_like(self._parts)
        rk.aba_water_parts(self._tables, self._work, parts)
        self._cout[:], self._parts[:], self._scratch[:], self._work[:] = saved
        return parts.copy()

    def contact_forces(self) -> np.ndarray:
        """Each foot's contact force (k, 3) [N, world] over the last step (a copy).

        The RK4-weighted mean of its stages, ``(f1 + 2 f2 + 2 f3 + f4) / 6``: the force
        whose impulse over the step the integration applied (a stiff contact's last stage
        alone can be far from it). After :meth:`acceleration`, the force at that state.
        """
        return self._cout[:, 0:3].copy()

    def contact_rows(self) -> np.ndarray:
        """Each foot's contact output over the last step (k, CONTACT_OUT_WIDTH) (a copy).

        Columns: the force (3, world) and the normal force as :meth:`contact_forces`, the
        penetration and slip speed, the point touching (3, world: a foot sphere's lowest
        point along the normal) and the normal (3), those at the step's last stage.
        """
        return self._cout.copy()

    def signals(self) -> dict[str, np.ndarray]:
        """Logged extras of the last tick.

        The contacts' forces as :meth:`contact_forces`; their positions, depths and slip
        speeds at the tick's last stage. Per foot: force (k, 3) [N, world], normal force,
        penetration, slip speed and distance, position (k, 3); the water's generalized
        buoyancy, drag and added-mass terms (nv).
        """
        c = self._cout
        return {"contact_force": c[:, 0:3].copy(), "contact_normal_force": c[:, 3].copy(),
                "contact_penetration": np.maximum(c[:, 4], 0.0),
                "contact_slip_speed": c[:, 5].copy(), "contact_slip": self._slip.copy(),
                "contact_position": c[:, 6:9].copy(),
                "water_buoyancy": self._parts[0].copy(), "water_drag": self._parts[1].copy(),
                "water_added": self._parts[2].copy()}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description."""
        m = self.contact
        return {"plant": self.name, "model": self.model.name, "nq": self.nq, "nv": self.nv,
                "mass": self.mass, "substeps": self.substeps, "feet": list(self.feet),
                "actuated": list(self.joint_names), "terrain": self.terrain.describe(),
                "water": None if self.water is None else self.water.to_table(),
                "contact": {**m.describe(), "foot_mass": self.foot_mass}}

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self.model.name!r}, nv={self.nv}, "
                f"feet={len(self.feet)}, substeps={self.substeps})")


class ReferenceRobotPlant(RobotPlant):
    """The same robot on Pinocchio's composite-rigid-body path (the reference).

    Each stage: ``crba`` (world convention) and ``computeJointJacobians``, the water's
    CRBA-path stage (:func:`~uwrctl_pin.effects.water.kernel.water_stage`: its generalized
    forces and ``sum_i J_i^T M_A,i J_i``), ``nonLinearEffects``, the feet's forces as
    ``J_p^T f_p`` with J_p the frame Jacobian (``LOCAL_WORLD_ALIGNED``), and a dense solve.
    The step is the same RKMK4 written with ``pin.integrate``, the anchors (the same state,
    in the same scratch) updated at each step's first stage, their material points placed
    with Pinocchio's ``oMi``. Slow; for tests.
    """

    name = "robot-crba-rk4"

    def acceleration(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """See :meth:`RobotPlant.acceleration` (here through Pinocchio)."""
        q, v = self.check_state(q, v)
        return self._stage(q, v, tau, False)

    def _stage(self, q: np.ndarray, v: np.ndarray, tau: ArrayLike, update: bool) -> np.ndarray:
        tau = np.array(tau, dtype=float).reshape(self.nv)
        model, data = self.model, self.data
        pin.crba(model, data, q, pin.Convention.WORLD)
        M = np.triu(data.M) + np.triu(data.M, 1).T
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = data.J.reshape(6, model.nv)
        parts, added = np.zeros((4, model.nv)), np.zeros((model.nv, model.nv))
        water_stage(q, v, J, self._tables, self._consts, self._env,
                    np.zeros_like(self._work), parts, added)
        rhs = tau + parts[3] - pin.nonLinearEffects(model, data, q, v)
        hf = self.terrain.heightfield
        meta, heights = hf.meta, hf.heights
        normal, force = np.zeros(3), np.zeros(3)
        still = np.zeros(3)
        b0, m0 = rk.SCRATCH_BODY_POINT, rk.SCRATCH_MATERIAL
        for c, fid in enumerate(self._foot_ids):
            J6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            centre = data.oMf[fid].translation.copy()
            h = heightfield_lookup(meta, heights, centre[0], centre[1], normal)
            offset = float(normal @ (centre[0], centre[1], h))
            # The contact point p = centre - r n: velocity v + omega x (-r n), wrench at the
            # frame (f, -r n x f).
            r = self.foot_radii[c]
            p = centre - r * normal
            twist = J6 @ v
            velocity = twist[:3] - r * np.cross(twist[3:], normal)
            row = self._scratch[c]
            anchor = row[rk.SCRATCH_ANCHOR:rk.SCRATCH_ANCHOR + ANCHOR_WIDTH]
            placement = data.oMi[int(self._contacts[c])]
            material = (placement.act(row[b0:b0 + 3]) if anchor[ANCHOR_SET] != 0.0
                        else p.copy())
            row[m0:m0 + 3] = material
            depth, fn, speed = contact_force(p, material, velocity, offset, normal, still,
                                             self._law, anchor, update, 0.0, 0.0, force)
            if update and anchor[ANCHOR_SET] != 0.0:
                row[b0:b0 + 3] = placement.actInv(p)
            rhs += J6.T @ np.concatenate([force, -r * np.cross(normal, force)])
            self._cout[c, 0:3], self._cout[c, 3:6] = force, (fn, depth, speed)
            self._cout[c, 6:9], self._cout[c, 9:12] = p, normal
        self._parts[:] = parts
        return np.linalg.solve(M + added, rhs)

    def _advance(self, h: float) -> bool:
        model = self.model
        q, v, tau = self._q, self._v, self._tau
        mean = np.zeros((len(self.feet), 4))
        share = 1.0 / (6.0 * self.substeps)
        for _ in range(self.substeps):
            a1 = self._stage(*self.check_state(q, v), tau, True)
            mean += share * self._cout[:, 0:4]
            ksum, asum = v.copy(), a1.copy()
            slope, acc = v.copy(), a1
            for c, w in ((0.5 * h, 2.0), (0.5 * h, 2.0), (h, 1.0)):
                xi = c * slope
                vs = v + c * acc
                acc = self.acceleration(pin.integrate(model, q, xi), vs, tau)
                mean += w * share * self._cout[:, 0:4]
                slope = vs.copy()
                slope[:6] = _dexp_inverse(xi[:6], vs[:6])
                ksum += w * slope
                asum += w * acc
            q[:] = pin.integrate(model, q, h / 6.0 * ksum)
            v += h / 6.0 * asum
        self._cout[:, 0:4] = mean  # as the compiled step: the tick's RK4-weighted force
        return bool(np.all(np.isfinite(q)) and np.all(np.isfinite(v)))


def _ad(xi: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.concatenate([np.cross(xi[3:], u[:3]) + np.cross(xi[:3], u[3:]),
                           np.cross(xi[3:], u[3:])])


def _dexp_inverse(xi: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v + 1/2 ad_xi v + 1/12 ad_xi^2 v`` (see :func:`~.robot_kernel.dexp_inverse`)."""
    a = _ad(xi, v)
    return v + 0.5 * a + _ad(xi, a) / 12.0
