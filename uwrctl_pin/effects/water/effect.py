"""WaterEffect: buoyancy, added mass, drag and current acting on a Pinocchio plant.

Per body i (joint frame, Pinocchio's (linear, angular) order), with the velocity
``nu_r = nu - (R^T u_c, 0)`` relative to the current ``u_c``:

* buoyancy ``rho V_i g`` upward at the centre of buoyancy;
* added mass as inertia, ``M_added = sum_i J_i^T M_A,i J_i`` (:meth:`added_inertia`, which
  the plant adds to the CRBA inside every RK4 stage, so no acceleration is differentiated or
  lagged), and its velocity terms ``-J_i^T (M_A,i (Jdot_i v + (omega x u_c, 0)) +
  nu_r x* M_A,i nu_r)`` (Fossen's ``C_A(nu_r) nu_r`` for a constant current);
* quadratic drag ``-1/2 rho C_d A |u_r| u_r`` on the relative velocity of each drag element
  (Gauss points along each link: the velocity varies along a rotating link), split into
  cross-flow and axial parts, plus optional linear damping;

all as generalized forces ``J_i^T f_i`` through the Jacobians of the plant's ``data``
(see :mod:`.kernel`). It works on any Pinocchio model whose joints are 1-DoF (revolute,
continuous, prismatic, aligned or not) or free-flyers, so a multi-legged robot on a floating
base reuses it as it is.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ...exceptions import ParameterError
from ...plants.effect import EffectHost, Kinematics, PlantEffect
from .bodies import LinkHydrodynamics, LinkOverride, hydrodynamics_from_geometry
from .kernel import (
    ELEMENT_WIDTH,
    ENV_WIDTH,
    JOINT_FREEFLYER,
    JOINT_PRISMATIC,
    JOINT_REVOLUTE,
    JOINT_REVOLUTE_UNBOUNDED,
    JOINT_WIDTH,
    LINK_WIDTH,
    WORK_WIDTH,
    pack,
    placements,
    water_aba_rk4_stage,
    water_stage,
)
from .medium import ConstantCurrent, Current, Water

if TYPE_CHECKING:
    from ...legs.leg import Leg

__all__ = ["WaterEffect", "joint_tables", "link_tables", "buoyancy_torque", "buoyant_nominal_leg"]

_KINDS = {
    "JointModelRX": JOINT_REVOLUTE, "JointModelRY": JOINT_REVOLUTE,
    "JointModelRZ": JOINT_REVOLUTE, "JointModelRevoluteUnaligned": JOINT_REVOLUTE,
    "JointModelRUBX": JOINT_REVOLUTE_UNBOUNDED, "JointModelRUBY": JOINT_REVOLUTE_UNBOUNDED,
    "JointModelRUBZ": JOINT_REVOLUTE_UNBOUNDED,
    "JointModelRevoluteUnboundedUnaligned": JOINT_REVOLUTE_UNBOUNDED,
    "JointModelPX": JOINT_PRISMATIC, "JointModelPY": JOINT_PRISMATIC,
    "JointModelPZ": JOINT_PRISMATIC, "JointModelPrismaticUnaligned": JOINT_PRISMATIC,
    "JointModelFreeFlyer": JOINT_FREEFLYER,
}


def joint_tables(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """The joint tables of the water kernel, checked against Pinocchio's kinematics.

    Returns ``jinfo`` (nj, 5) ints (parent, kind, idx_q, idx_v, nv) and ``jconst``
    (nj, JOINT_WIDTH): joint placement rotation (9), translation (3), axis (3), then the
    body's mass, centre of mass (3), rotational inertia about it (9) and the armature.

    Raises:
        ParameterError: A joint type the water kinematics do not cover (planar, spherical,
            composite, mimic): the message names the joint.
    """
    nj = model.njoints
    jinfo = np.zeros((nj, 5), dtype=np.int64)
    jconst = np.zeros((nj, JOINT_WIDTH))
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    for j in range(1, nj):
        joint = model.joints[j]
        kind = _KINDS.get(joint.shortname())
        if kind is None:
            raise ParameterError(
                f"the water model does not cover joint '{model.names[j]}' of type "
                f"{joint.shortname()}; it takes revolute, continuous, prismatic and "
                f"free-flyer joints")
        jinfo[j] = (model.parents[j], kind, joint.idx_q, joint.idx_v, joint.nv)
        placement = model.jointPlacements[j]
        jconst[j, 0:9] = placement.rotation.reshape(9)
        jconst[j, 9:12] = placement.translation
        inertia = model.inertias[j]
        jconst[j, 15] = inertia.mass
        jconst[j, 16:19] = inertia.lever
        jconst[j, 19:28] = inertia.inertia.reshape(9)
        jconst[j, 28] = model.armature[joint.idx_v] if joint.nv == 1 else 0.0
        if kind != JOINT_FREEFLYER:
            local = data.oMi[j].inverse().action @ data.J.reshape(6, model.nv)[:, joint.idx_v]
            axis = local[3:] if kind != JOINT_PRISMATIC else local[:3]
            jconst[j, 12:15] = axis / np.linalg.norm(axis)
    # Check the compiled composition against Pinocchio at a generic configuration.
    rng = np.random.default_rng(1)
    q = pin.integrate(model, q0, rng.uniform(-1.0, 1.0, model.nv))
    pin.forwardKinematics(model, data, q)
    work = np.zeros((nj, WORK_WIDTH))
    tables, consts = pack(jinfo, jconst, np.zeros((0, 3), dtype=np.int64),
                          np.zeros((0, LINK_WIDTH)), np.zeros((0, ELEMENT_WIDTH)))
    placements(q, tables, consts, work)
    # np.allclose(atol=1e-9) of every joint's placement at once (one numpy pass per run).
    pinocchio = np.array([np.concatenate((data.oMi[j].rotation.reshape(9),
                                          data.oMi[j].translation)) for j in range(1, nj)]
                         ).reshape(nj - 1, 12)
    close = np.abs(work[1:, :12] - pinocchio) <= 1e-9 + 1e-5 * np.abs(pinocchio)
    if not close.all():
        j = 1 + int(np.flatnonzero(~close.all(axis=1))[0])
        raise ParameterError(f"water kinematics disagree with Pinocchio at joint "
                             f"'{model.names[j]}' ({model.joints[j].shortname()})")
    return jinfo, jconst


def link_tables(records: list[LinkHydrodynamics], density: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The water kernel's link rows of the records that carry water (see :func:`.kernel.pack`).

    Returns ``links`` (nl, 3) ints (joint, first and end element), ``link_data``
    (nl, LINK_WIDTH) (volume, centre, rho M_A) and the drag elements (ne, ELEMENT_WIDTH).
    """
    records = [r for r in records
               if r.volume > 0 or np.any(r.added_mass) or r.elements.shape[0]]
    link_data = np.zeros((len(records), LINK_WIDTH))
    links = np.zeros((len(records), 3), dtype=np.int64)
    elements, start = [], 0
    for i, rec in enumerate(records):
        link_data[i, 0] = rec.volume
        link_data[i, 1:4] = rec.centre
        link_data[i, 4:40] = (density * rec.added_mass).reshape(36)
        elements.append(rec.elements)
        n_elem = rec.elements.shape[0]
        links[i] = (rec.joint, start, start + n_elem)
        start += n_elem
    elem_data = np.ascontiguousarray(np.concatenate(elements)) if elements \
        else np.zeros((0, ELEMENT_WIDTH))
    return links, link_data, elem_data


class WaterEffect(PlantEffect):
    """Water acting on the plant's bodies (see the module docstring for the equations).

    Args:
        water: The medium (density, current).
        overrides: Link name -> :class:`~.bodies.LinkOverride` (or a dict of its fields).
        records: Ready-made per-link properties (skip the geometry); default derived from
            the plant leg's ``collision_model`` when attached.

    Signals (logged per tick, generalized forces [N m] of the plant's coordinates at the
    tick's last stage): ``buoyancy``, ``drag``, ``added`` (added-mass velocity terms),
    ``current`` (world velocity [m/s]).

    On a model with one degree of freedom per joint the effect also offers
    ``fused_rk4_stage``: the articulated-body algorithm with ``I + M_A`` per body
    (:func:`~.kernel.water_aba_rk4_stage`), which a plant whose only effect adding inertia
    is the water runs instead of CRBA + nonLinearEffects + a dense solve.
    """

    name = "water"
    kinematics = Kinematics.JACOBIANS  # data.J only; placements are composed in the kernel

    def __init__(self, water: Water,
                 overrides: Mapping[str, LinkOverride | dict[str, Any]] | None = None,
                 records: list[LinkHydrodynamics] | None = None) -> None:
        if not isinstance(water, Water):
            raise ParameterError(f"water must be a Water, got {type(water).__name__}")
        self.water = water
        self.overrides = dict(overrides or {})
        self.records = records
        self._attached = False

    def attach(self, leg: EffectHost) -> None:
        """Derive (or take) the per-link properties and pack them for the kernel."""
        model = leg.model
        if self.records is None:
            self.records = hydrodynamics_from_geometry(model, leg.collision_model,
                                                       self.overrides)
        self._jinfo, self._jconst = joint_tables(model)
        nj, nv = model.njoints, model.nv
        rho = self.water.density
        self._links, self._link_data, elem_data = link_tables(self.records, rho)
        self._tables, self._consts = pack(self._jinfo, self._jconst, self._links,
                                          self._link_data, elem_data)
        self._env = np.zeros(ENV_WIDTH)
        self._env[0] = rho
        self._env[1:4] = model.gravity.linear
        self._work = np.zeros((nj, WORK_WIDTH))
        self._parts = np.zeros((4, nv))
        self._M = np.zeros((nv, nv))
        self._has_inertia = bool(np.any(self._link_data[:, 4:40]))
        self._env[7] = float(self._has_inertia)
        self._scratch = np.zeros((4, nv))
        self._inertia_fresh = False
        self._data: pin.Data | None = None
        self._J = np.zeros((6, nv))
        self._read_current()
        # One degree of freedom per joint: the plant may run the water's articulated-body
        # stage instead of CRBA + nonLinearEffects + a dense solve (see PlantEffect).
        one_dof = bool(np.all(self._jinfo[1:, 4] == 1))
        self.fused_rk4_stage = self._articulated_rk4_stage if one_dof else None
        self._attached = True

    @property
    def adds_inertia(self) -> bool:
        """Whether the links carry added mass (False before :meth:`attach`: not known yet)."""
        return self._attached and self._has_inertia

    def _read_current(self) -> None:
        # The current is held over a control tick (it changes in reset and advance only).
        self._env[4:7] = self.water.current.velocity()

    def reset(self, t0: float) -> None:
        """Restart the current's process."""
        self.water.current.reset(t0)
        self._read_current()

    def __getstate__(self) -> dict[str, Any]:
        # The Jacobian is a view of one pin.Data's memory: a pickled copy would go stale.
        state = dict(self.__dict__)
        state["_data"] = None
        return state

    def _bind_data(self, data: pin.Data) -> None:
        # data.J is a view of Pinocchio's storage: fetched once per data, not per stage.
        J = data.J
        self._J = J.reshape(6, -1) if J.ndim == 1 else J  # eigenpy: 6 x 1 as a vector
        self._data = data

    def _stage(self, q: np.ndarray, v: np.ndarray, data: pin.Data, parts: np.ndarray) -> None:
        if data is not self._data:
            self._bind_data(data)
        water_stage(q, v, self._J, self._tables, self._consts, self._env, self._work, parts,
                    self._M)

    def _articulated_rk4_stage(self, i: int, t: float, h: float, rk: np.ndarray,
                               config: np.ndarray) -> bool:
        """The plant's RK4 stage with the water in one compiled call (see PlantEffect)."""
        return water_aba_rk4_stage(i, h, rk, config, self._tables, self._consts, self._env,
                                   self._work, self._parts)

    def kernel_form(self) -> dict[str, Any] | None:
        """The articulated-body stage's packed arrays for a compiled engine, or None.

        ``{"tables", "consts", "env", "work", "parts"}``: the arguments of
        :func:`~.kernel.water_aba_rk4_stage` after ``(i, h, rk, config)``, live (``parts``
        holds the logged signals). None before :meth:`attach`, without the stage (a joint
        with several degrees of freedom), under a current that changes in time (its
        ``advance`` runs in Python), or for a subclass overriding any of the effect's
        methods.
        """
        cls = type(self)
        if not self._attached or self.fused_rk4_stage is None or any(
                getattr(cls, name) is not getattr(WaterEffect, name)
                for name in ("attach", "reset", "advance", "signals", "generalized_force",
                             "added_inertia", "_articulated_rk4_stage")):
            return None
        current = type(self.water.current)
        if current.advance is not Current.advance or current is not ConstantCurrent:
            return None
        return {"tables": self._tables, "consts": self._consts, "env": self._env,
                "work": self._work, "parts": self._parts}

    def generalized_force(self, t: float, q: np.ndarray, v: np.ndarray, model: pin.Model,
                          data: pin.Data) -> np.ndarray:
        """Buoyancy, drag and added-mass velocity terms [N m] at the stage in ``data``."""
        self._stage(q, v, data, self._parts)
        self._inertia_fresh = True
        return self._parts[3]  # not a stored view: a pickled view would be a stale copy

    def added_inertia(self, q: np.ndarray, model: pin.Model,
                      data: pin.Data) -> np.ndarray | None:
        """``sum_i J_i^T M_A,i J_i`` (nv, nv) at the stage in ``data`` (None without added mass)."""
        if not self._has_inertia:
            return None
        if not self._inertia_fresh:
            # Not right after generalized_force at this stage: M_A does not depend on v.
            self._stage(q, np.zeros(model.nv), data, self._scratch)
        self._inertia_fresh = False
        return self._M

    def advance(self, t: float, dt: float) -> None:
        """Advance the current's process by one tick."""
        self.water.current.advance(t, dt)
        self._read_current()

    def signals(self) -> dict[str, np.ndarray]:
        """Last stage's buoyancy, drag and added-mass terms [N m] and the current [m/s]."""
        nv = self._M.shape[0]
        return {"buoyancy": self._parts[0, :nv].copy(), "drag": self._parts[1, :nv].copy(),
                "added": self._parts[2, :nv].copy(),
                "current": np.array(self.water.current.velocity(), dtype=float)}

    def describe(self) -> dict[str, Any]:
        """Density, current and per-link volumes with their sources."""
        return {"effect": self.name, **self.water.to_table(),
                "links": {r.link: {"volume": r.volume, "sources": dict(r.sources),
                                   "shapes": list(r.shapes)} for r in (self.records or [])}}


def buoyancy_torque(leg: Leg, q: ArrayLike, density: float,
                    records: list[LinkHydrodynamics] | None = None) -> np.ndarray:
    """The generalized static buoyancy force [N m] on the leg at q (no velocity)."""
    effect = WaterEffect(Water(density), records=records)
    effect.attach(leg)
    data = leg.model.createData()
    config = leg.configuration(q)
    pin.computeJointJacobians(leg.model, data, config)
    return effect.generalized_force(0.0, config, np.zeros(leg.model.nv), leg.model,
                                    data).copy()


def buoyant_nominal_leg(leg: Leg, density: float,
                        records: list[LinkHydrodynamics] | None = None,
                        overrides: Mapping[str, LinkOverride | dict[str, Any]] | None = None
                        ) -> Leg:
    """The leg as a controller's nominal model that knows the static buoyancy.

    Each link keeps its second moment about its joint and loses the displaced mass at the
    centre of buoyancy: mass ``m - rho V`` with first moment ``m c - rho V c_b``. Then the
    model's g(q) is gravity plus buoyancy exactly; its M differs from the dry one in the
    translation of distal links (by rho V), and drag, added mass and current stay unknown.

    Raises:
        ParameterError: A link is neutrally or positively buoyant (m - rho V <= 0), which a
            rigid body cannot represent, or the result is not a physical inertia.
    """
    if isinstance(density, bool) or not isinstance(density, numbers.Real) \
            or not math.isfinite(density) or density < 0:
        raise ParameterError(f"water density must be a finite number >= 0 [kg/m^3], got "
                             f"{density!r}")
    model = leg.model
    if records is None:
        records = hydrodynamics_from_geometry(model, leg.collision_model, overrides)
    nominal = model.copy()
    by_joint: dict[int, list[LinkHydrodynamics]] = {}
    for rec in records:
        by_joint.setdefault(rec.joint, []).append(rec)
    for joint, recs in by_joint.items():
        inertia = nominal.inertias[joint]
        m, h = inertia.mass, inertia.mass * inertia.lever
        K = inertia.inertia + m * (inertia.lever @ inertia.lever * np.eye(3)
                                   - np.outer(inertia.lever, inertia.lever))
        displaced = sum(density * r.volume for r in recs)
        if displaced <= 0:
            continue
        h_new = h - sum(density * r.volume * r.centre for r in recs)
        m_new = m - displaced
        names = ", ".join(r.link for r in recs)
        if m_new <= 1e-9:
            raise ParameterError(f"link(s) {names}: displaced mass {displaced:.4g} kg >= "
                                 f"mass {m:.4g} kg; a buoyancy-aware rigid nominal needs a "
                                 f"negatively buoyant link")
        c_new = h_new / m_new
        I_new = K - m_new * (c_new @ c_new * np.eye(3) - np.outer(c_new, c_new))
        I_new = 0.5 * (I_new + I_new.T)
        if np.linalg.eigvalsh(I_new)[0] < -1e-12:
            raise ParameterError(f"link(s) {names}: the buoyancy-aware nominal inertia is not "
                                 f"positive semi-definite; give the leg's buoyancy as an "
                                 f"override the rigid model can carry")
        nominal.inertias[joint] = pin.Inertia(m_new, c_new, I_new)
    return leg.with_model(nominal, name=f"{leg.name}+buoyancy")
