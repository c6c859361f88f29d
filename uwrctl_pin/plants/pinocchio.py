"""The Pinocchio plant: classical RK4 on Pinocchio's dynamics (1), with effects.

:class:`PinocchioPlant` integrates (1) with classical RK4 on Pinocchio, optionally with
:class:`~uwrctl_pin.plants.effect.PlantEffect` s (water, seabed contact, joint damping) and
passive joints (a test-rig slider) that the controller does not know about; the URDF's own
joint damping and friction go through :mod:`.joint_dissipation`, stable at any step. The
contract it implements is :class:`~uwrctl_pin.plants.base.Plant`.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..effects.damping import JointDamping
from ..exceptions import ParameterError
from ..legs.leg import Leg
from . import kernels as k
from .base import LegPlant, Plant
from .effect import Kinematics, PlantEffect, compute_kinematics, kinematics_needed
from .joint_dissipation import JointDissipation, mass_matrix_at

__all__ = ["PinocchioPlant", "as_plant"]


class PinocchioPlant(LegPlant):
    """Classical RK4 on Pinocchio for ``M(q) qdd + C qd + g = tau + f_effects``.

    Without effects, each stage is one ``aba``. With effects, the stage runs the kinematics
    the effects read (:class:`~uwrctl_pin.plants.effect.Kinematics`: none, the joint
    Jacobians, or everything), sums the effects' generalized forces and calls ``aba`` with
    them. When an effect adds inertia, the stage is Pinocchio's ``crba`` (world convention,
    which fills the same joint Jacobians as ``computeJointJacobians``), the effects,
    ``nonLinearEffects``, then one compiled call that solves
    ``(M + M_added) qdd = tau + f - (C qd + g)`` by Cholesky and advances the RK4 stage, so
    added mass acts as inertia inside every stage.

    Args:
        leg: The plant's model. Its joints are the actuated ones unless ``actuated`` names
            a subset; the rest are passive (zero torque, e.g. a rig's vertical slider).
        effects: Forces of the world on the plant (water, contact, damping).
        substeps: RK4 steps per control period (>= 1).
        actuated: Names of the joints the controller drives, in its order; default all.
        q_passive, v_passive: Initial state of the passive joints (default zeros).
        joint_dynamics: Apply the leg's URDF joint damping and Coulomb friction
            (``model.damping``, ``model.friction``; default, as the MuJoCo plant does), with
            :class:`~uwrctl_pin.plants.joint_dissipation.JointDissipation`: friction by a
            backward-Euler step after each RK4 step, damping in the RK4 stages unless it is
            too stiff for the step (then in that backward-Euler step). False: bare joints.
    """

    name = "pinocchio-rk4"

    def __init__(
        self,
        leg: Leg,
        effects: Sequence[PlantEffect] = (),
        substeps: int = 1,
        actuated: Sequence[str] | None = None,
        q_passive: ArrayLike | None = None,
        v_passive: ArrayLike | None = None,
        joint_dynamics: bool = True,
    ) -> None:
        if not isinstance(leg, Leg):
            raise ParameterError(f"a PinocchioPlant needs a Leg, got {type(leg).__name__}")
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) \
                or substeps < 1:
            raise ParameterError(f"substeps must be an integer >= 1, got {substeps!r}")
        self.leg = leg.copy()
        self.model, self.data = self.leg.model, self.leg.data
        self.substeps = int(substeps)
        self._select_joints(leg, actuated, q_passive, v_passive)
        # The URDF's damping and friction (#22: the default plant ignored them while the
        # named one added an explicit f tanh(v / 1 mm/s) that diverged at 1 ms).
        self.joint_dynamics = bool(joint_dynamics)
        self._dissipation = JointDissipation.of(self.leg) if self.joint_dynamics else None
        self._damping_effect: JointDamping | None = None
        if self._dissipation is not None and np.any(self._dissipation.damping):
            self._damping_effect = JointDamping(self._dissipation.damping.copy())
            effects = (*effects, self._damping_effect)
        self._attach_effects(effects)
        # The effects that keep state per RK4 step (the contact's anchors): told of each.
        self._stepped = tuple(e for e in self.effects
                              if type(e).begin_step is not PlantEffect.begin_step)
        n = leg.p
        # The state, the RK4 stage state, the slopes, the acceleration and the torque in one
        # array (rows k.RK_*), so that one compiled call per stage advances them all; q, v,
        # q_s, v_s and u are views of its rows.
        self._rk = np.zeros((k.RK_ROWS, n))
        self._rhs = np.zeros(n)
        self._qdd = np.zeros(n)
        self._n = n
        # Straight to Pinocchio's ABA when q is the configuration (no continuous joints)
        # and nothing else acts: the stages then make no Python call but aba's.
        self._plain = not self.effects and self.leg.identity_configuration
        self._kinematics = kinematics_needed(self.effects)
        self._inertial = any(effect.adds_inertia for effect in self.effects)
        self._force = np.zeros(n)
        self._added = np.zeros((n, n))
        # crba (world convention) leaves oMi and data.J as computeJointJacobians does; where
        # a Pinocchio version does not, the inertial stage calls the latter too.
        self._crba_jacobians = not self._inertial or _crba_fills_jacobians(self.model)
        # An effect's own compiled stage (the dynamics with its forces and inertia and the
        # RK4 update in one call) when it is the only one adding inertia; the others' forces
        # (contact, damping) enter that stage as joint torques.
        inertial = [effect for effect in self.effects if effect.adds_inertia]
        self._fused = len(inertial) == 1 and inertial[0].fused_rk4_stage is not None
        self._fused_effect = inertial[0] if self._fused else None
        self._others = tuple(e for e in self.effects if e is not self._fused_effect)
        self._others_kinematics = kinematics_needed(self._others)
        self._bind()

    #: Attributes rebuilt by _bind (views of the packed state and of Pinocchio's data, the
    #: acceleration function).
    _BOUND = ("_full_q", "_full_v", "_q_stage", "_v_stage", "_u", "_extra", "_acceleration",
              "_mass", "_bias", "_fused_stage")

    def __getstate__(self) -> dict[str, Any]:
        # Views would be pickled as independent arrays: rebuild them from x and xs.
        return {key: value for key, value in self.__dict__.items() if key not in self._BOUND}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.model, self.data = self.leg.model, self.leg.data
        self._bind()

    def _bind(self) -> None:
        rk = self._rk
        self._full_q, self._full_v = rk[k.RK_Q], rk[k.RK_V]
        self._q_stage, self._v_stage = rk[k.RK_QS], rk[k.RK_VS]
        self._u = rk[k.RK_TORQUE]
        self._extra = rk[k.RK_EXTRA]
        if self._plain:
            aba = functools.partial(pin.aba, self.model, self.data)
            convention = self.leg.aba_convention
            self._acceleration = lambda t, q, v, u: aba(q, v, u, convention)
        elif not self.effects:
            self._acceleration = lambda t, q, v, u: self.leg.aba_unchecked(q, v, u)
        else:
            self._acceleration = self._acceleration_with_effects
        # Views of Pinocchio's storage (valid while self.data lives; never resized).
        self._mass, self._bias = self.data.M, self.data.nle
        self._fused_stage = None if self._fused_effect is None \
            else self._fused_effect.fused_rk4_stage

    # ------------------------------------------------------------------ contract
    def reset(self, t0: float, q0: ArrayLike, v0: ArrayLike) -> None:
        """See :meth:`Plant.reset`."""
        self._start_state(q0, v0, self._full_q, self._full_v)
        for effect in self.effects:
            effect.reset(t0)

    def step(self, t: float, tau: np.ndarray, dt: float) -> bool:
        """See :meth:`Plant.step`."""
        u = self._u
        if self._all_actuated:
            u[:] = tau
        else:
            u[self.actuated_index] = tau
        h = dt / self.substeps
        finite = True
        rk4 = self._rk4_aba if self._plain else self._rk4_fused if self._fused \
            else self._rk4_inertial if self._inertial else self._rk4
        dissipation = self._dissipation
        if dissipation is not None and dissipation.h != h:
            self._configure_dissipation(h)
        stepped = self._stepped
        for i in range(self.substeps):
            for effect in stepped:
                effect.begin_step(t + i * h, h)
            finite = rk4(t + i * h, u, h) and finite
            if dissipation is not None and dissipation.implicit and finite:
                config = self.leg.configuration_view(self._full_q)
                dissipation.apply(mass_matrix_at(self.model, self.data, config),
                                  self._full_v, h)
        for effect in self.effects:
            effect.advance(t, dt)
        return finite

    def kernel_form(self) -> dict[str, Any] | None:
        """The packed state a compiled engine steps in place, or None for a subclass.

        ``{"rk": the (RK_ROWS, n) array of sim.kernels (state rows RK_Q, RK_V), "substeps":
        int}``. Given only while ``reset``, ``step``, ``q``, ``v`` and ``signals`` are this
        class's own; which effects and joints an engine can step is its own check.
        """
        if self._dissipation is not None:
            return None  # the URDF's friction/damping step is not in the compiled engine
        cls = type(self)
        if any(getattr(cls, name) is not getattr(PinocchioPlant, name)
               or name in vars(self) for name in ("reset", "step", "q", "v", "signals")):
            return None
        return {"rk": self._rk, "substeps": self.substeps}

    def _configure_dissipation(self, h: float) -> None:
        """Where the URDF damping goes for steps of h: the RK4 stages or the implicit step."""
        assert self._dissipation is not None
        implicit = self._dissipation.configure(h, self._full_q.copy())
        if self._damping_effect is not None:
            self._damping_effect.damping[:] = 0.0 if implicit else self._dissipation.damping

    def describe(self) -> dict[str, Any]:
        """See :meth:`Plant.describe`."""
        return {
            "plant": self.name,
            "leg": self.leg.name,
            "substeps": self.substeps,
            "passive_joints": [self.leg.joint_names[i] for i in self.passive_index],
            "effects": [effect.describe() for effect in self.effects],
            "joint_dynamics": None if self._dissipation is None
            else self._dissipation.describe(),
        }

    # ------------------------------------------------------------------ dynamics
    def acceleration(self, t: float, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """Joint accelerations of every plant joint at (q, v) under ``tau`` (full size, copy)."""
        q = self.leg.check_vector(q, "q")
        v = self.leg.check_vector(v, "v")
        tau = self.leg.check_vector(tau, "tau")
        return np.array(self._acceleration(t, q, v, tau))

    def _acceleration_with_effects(self, t: float, q: np.ndarray, v: np.ndarray,
                                   u: np.ndarray) -> np.ndarray:
        model, data = self.model, self.data
        config = self.leg.configuration_view(q)
        if self._inertial:
            force, added = self._inertial_terms(t, config, v)
            rhs = self._rhs
            np.add(u, force, out=rhs)
            rhs -= self._bias
            k.solve_with_added_inertia(self._mass, added, rhs, self._qdd)
            return self._qdd
        if self._kinematics:
            compute_kinematics(model, data, config, v, self._kinematics)
        rhs, effects = self._rhs, self.effects
        np.add(u, effects[0].generalized_force(t, config, v, model, data), out=rhs)
        for effect in effects[1:]:
            rhs += effect.generalized_force(t, config, v, model, data)
        return pin.aba(model, data, config, v, rhs, self.leg.aba_convention)

    def _inertial_terms(self, t: float, config: np.ndarray,
                        v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M (upper) and b into their views, and the effects' summed force and inertia."""
        model, data = self.model, self.data
        pin.crba(model, data, config, pin.Convention.WORLD)  # also oMi and data.J
        if self._kinematics is Kinematics.FULL:
            pin.forwardKinematics(model, data, config, v)
            pin.updateFramePlacements(model, data)
        if not self._crba_jacobians and self._kinematics:
            pin.computeJointJacobians(model, data, config)
        effects = self.effects
        if len(effects) == 1:
            force = effects[0].generalized_force(t, config, v, model, data)
            added = effects[0].added_inertia(config, model, data)
        else:
            force, added = self._force, self._added
            force[:] = 0.0
            added[:] = 0.0
            for effect in effects:
                force += effect.generalized_force(t, config, v, model, data)
                extra = effect.added_inertia(config, model, data)
                if extra is not None:
                    added += extra
        pin.nonLinearEffects(model, data, config, v)
        return force, self._added if added is None else added

    def _rk4(self, t: float, u: np.ndarray, h: float) -> bool:
        """One classical RK4 step of x = [q, v] under u; False on a non-finite state."""
        acc, stage, rk = self._acceleration, k.rk4_stage, self._rk
        qs, vs = self._q_stage, self._v_stage
        stage(0, acc(t, self._full_q, self._full_v, u), rk, h)
        stage(1, acc(t + 0.5 * h, qs, vs, u), rk, h)
        stage(2, acc(t + 0.5 * h, qs, vs, u), rk, h)
        return stage(3, acc(t + h, qs, vs, u), rk, h)

    def _rk4_inertial(self, t: float, u: np.ndarray, h: float) -> bool:
        """:meth:`_rk4` for effects that add inertia: each stage's solve and update compiled."""
        stage = k.added_inertia_rk4_stage
        terms, view = self._inertial_terms, self.leg.configuration_view
        rk, M, b = self._rk, self._mass, self._bias
        qs, vs = self._q_stage, self._v_stage
        f, A = terms(t, view(self._full_q), self._full_v)
        stage(0, h, rk, M, A, b, f)
        f, A = terms(t + 0.5 * h, view(qs), vs)
        stage(1, h, rk, M, A, b, f)
        f, A = terms(t + 0.5 * h, view(qs), vs)
        stage(2, h, rk, M, A, b, f)
        f, A = terms(t + h, view(qs), vs)
        return stage(3, h, rk, M, A, b, f)

    def _rk4_fused(self, t: float, u: np.ndarray, h: float) -> bool:
        """:meth:`_rk4_inertial` through the inertial effect's compiled stages."""
        stage = self._fused_stage
        assert stage is not None  # checked in __init__
        view, rk, qs = self.leg.configuration_view, self._rk, self._q_stage
        if self._others:
            return self._rk4_fused_with_others(stage, t, h)
        stage(0, t, h, rk, view(self._full_q))
        stage(1, t + 0.5 * h, h, rk, view(qs))
        stage(2, t + 0.5 * h, h, rk, view(qs))
        return stage(3, t + h, h, rk, view(qs))

    def _rk4_fused_with_others(self, stage: Any, t: float, h: float) -> bool:
        view, rk, others = self.leg.configuration_view, self._rk, self._other_forces
        config = view(self._full_q)
        others(t, config, self._full_v)
        stage(0, t, h, rk, config)
        qs, vs = self._q_stage, self._v_stage
        finite = True
        for i, ti in ((1, t + 0.5 * h), (2, t + 0.5 * h), (3, t + h)):
            config = view(qs)
            others(ti, config, vs)
            finite = stage(i, ti, h, rk, config)
        return finite

    def _other_forces(self, t: float, config: np.ndarray, v: np.ndarray) -> None:
        """The non-inertial effects' summed force into the fused stage's torque row."""
        model, data = self.model, self.data
        if self._others_kinematics:
            compute_kinematics(model, data, config, v, self._others_kinematics)
        row = self._extra
        others = self._others
        np.copyto(row, others[0].generalized_force(t, config, v, model, data))
        for effect in others[1:]:
            row += effect.generalized_force(t, config, v, model, data)

    def _rk4_aba(self, t: float, u: np.ndarray, h: float) -> bool:
        """:meth:`_rk4` with Pinocchio's ABA called in place (no effects, q = configuration)."""
        aba, model, data, convention = pin.aba, self.model, self.data, self.leg.aba_convention
        stage, rk = k.rk4_stage, self._rk
        qs, vs = self._q_stage, self._v_stage
        stage(0, aba(model, data, self._full_q, self._full_v, u, convention), rk, h)
        stage(1, aba(model, data, qs, vs, u, convention), rk, h)
        stage(2, aba(model, data, qs, vs, u, convention), rk, h)
        return stage(3, aba(model, data, qs, vs, u, convention), rk, h)

    def __repr__(self) -> str:
        return (f"PinocchioPlant({self.leg.name!r}, p={self.p}, substeps={self.substeps}, "
                f"effects={[e.name for e in self.effects]})")


def _crba_fills_jacobians(model: pin.Model) -> bool:
    """Whether ``crba`` (world convention) leaves ``computeJointJacobians``' oMi and J.

    Pinocchio's world-convention CRBA computes both on its way (3.x does); checked once
    per model on a generic configuration, so another version falls back to the explicit
    calls instead of handing an effect stale Jacobians.
    """
    data_crba, data_jac = model.createData(), model.createData()
    rng = np.random.default_rng(7)
    config = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
    pin.crba(model, data_crba, config, pin.Convention.WORLD)
    pin.nonLinearEffects(model, data_crba, config, rng.uniform(-1.0, 1.0, model.nv))
    pin.computeJointJacobians(model, data_jac, config)
    return bool(np.allclose(data_crba.J, data_jac.J, atol=1e-12) and all(
        np.allclose(a.homogeneous, b.homogeneous, atol=1e-12)
        for a, b in zip(data_crba.oMi, data_jac.oMi, strict=True)))


def as_plant(plant: Plant | Leg | None, default: Leg, substeps: int = 1) -> Plant:
    """A Plant from a Plant, a Leg (RK4 on its model) or None (RK4 on ``default``)."""
    if plant is None:
        return PinocchioPlant(default, substeps=substeps)
    if isinstance(plant, Plant):
        return plant
    if isinstance(plant, Leg):
        return PinocchioPlant(plant, substeps=substeps)
    raise ParameterError(f"plant must be a Plant or a Leg, got {type(plant).__name__}")
