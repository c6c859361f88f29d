"""Forces of the robot's world on a Pinocchio plant: the contract of water, contact and the like.

A :class:`PlantEffect` is one physical model acting on the plant's rigid bodies. The
plant calls it at every integration stage, after Pinocchio's kinematics for the stage are
in ``data``, so an effect reads placements, velocities and Jacobians from there and never
runs the kinematics itself. What is in ``data`` is what the effect declares it reads
(:class:`Kinematics`): by default everything (``forwardKinematics`` with q and v,
``updateFramePlacements`` and ``computeJointJacobians``); an effect that reads less says
so, and a plant whose effects all read less skips the calls nobody needs. An effect returns
a generalized force in the plant's joint space and, optionally, an added joint-space inertia
(water's added mass acts as inertia, ``M + sum_i J_i^T M_A,i J_i``, not as a lagged force).

Effects know nothing about legs or controllers: they are attached to an
:class:`EffectHost`, a :class:`~uwrctl_pin.legs.leg.Leg` (the plant's model, which may carry
passive joints the controller does not see) or a :class:`~uwrctl_pin.robot.robot.Robot`, and
work in that model's coordinates, so a whole robot on a floating base can reuse them as they
are.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from enum import IntEnum
from typing import Protocol

import numpy as np
import pinocchio as pin

__all__ = ["Kinematics", "EffectHost", "PlantEffect", "kinematics_needed",
           "compute_kinematics"]


class Kinematics(IntEnum):
    """What an effect reads from the plant's ``data`` at a stage (each level includes the last).

    Attributes:
        NONE: Nothing: joint-space forces of q and v only (damping, a rig's stop).
        JACOBIANS: ``data.oMi`` and the world-frame joint Jacobians ``data.J`` (what
            ``computeJointJacobians`` fills; frames on demand with ``updateFramePlacement``).
        FULL: Also ``data.v`` (``forwardKinematics`` with v) and every ``data.oMf``
            (``updateFramePlacements``). The default, so an effect written against the
            original contract keeps it.
    """

    NONE = 0
    JACOBIANS = 1
    FULL = 2


class EffectHost(Protocol):
    """What :meth:`PlantEffect.attach` reads: the plant's model, named, with its geometry.

    A :class:`~uwrctl_pin.legs.leg.Leg` (its model from the first joint) and a
    :class:`~uwrctl_pin.robot.robot.Robot` (its model on a free-flyer) both are one.

    Attributes:
        name: Name used in error messages.
        model: The plant's ``pinocchio.Model`` (the effect works in its coordinates).
        collision_model: Its collision geometry (the water's volumes), or None.
        joint_names: The model's joints the host names (a leg's, a robot's below the base).
    """

    @property
    def name(self) -> str:
        """See the class docstring."""

    @property
    def model(self) -> pin.Model:
        """See the class docstring."""

    @property
    def collision_model(self) -> pin.GeometryModel | None:
        """See the class docstring."""

    @property
    def joint_names(self) -> Sequence[str]:
        """See the class docstring."""


class PlantEffect(ABC):
    """One force model acting on a Pinocchio plant (water, seabed contact, damping, ...).

    Lifecycle: :meth:`attach` once with the plant's leg or robot, :meth:`reset` at the start of each
    run, :meth:`begin_step` before each RK4 step by a plant that integrates in RK4 stages,
    :meth:`generalized_force` (and :meth:`added_inertia`) at every integration stage,
    :meth:`advance` once per control tick after the plant stepped, :meth:`signals` after
    each tick for the log.
    """

    #: Short name, used as the prefix of the logged signals.
    name: str = "effect"
    #: What the effect reads from ``data`` (the plant runs at least that much kinematics).
    kinematics: Kinematics = Kinematics.FULL

    #: Optional compiled fast path, ``fused_rk4_stage(i, t, h, rk, config) -> bool``: the
    #: whole RK4 stage i of the plant's packed array ``rk`` (rows ``plants.kernels.RK_*``) at
    #: the stage's configuration ``config``: the rigid-body dynamics of the plant's model
    #: with this effect's force and added inertia under the torque ``rk[RK_TORQUE] +
    #: rk[RK_EXTRA]`` (the plant puts the other effects' forces in RK_EXTRA), and the stage
    #: update, in one call. A plant uses it when this is its only effect adding inertia; it
    #: must give what :meth:`generalized_force`, :meth:`added_inertia` and the plant's
    #: CRBA + nonLinearEffects solve give (tested for the water).
    fused_rk4_stage: Callable[[int, float, float, np.ndarray, np.ndarray], bool] | None = None

    @property
    def adds_inertia(self) -> bool:
        """Whether :meth:`added_inertia` can return a matrix (then the plant solves with M).

        True when a subclass overrides :meth:`added_inertia`; an effect that knows better
        (water without added mass) says False.
        """
        return type(self).added_inertia is not PlantEffect.added_inertia

    def attach(self, leg: EffectHost) -> None:  # noqa: B027 - optional hook
        """Resolve links and frames on the plant's leg or robot; raise a named error if missing."""

    def reset(self, t0: float) -> None:  # noqa: B027 - optional hook
        """Start a run at t0 [s] (reset internal states, e.g. a random current's)."""

    def begin_step(self, t: float, h: float) -> None:  # noqa: B027 - optional hook
        """An RK4 step of h [s] from t starts: the next four stages are its.

        For state kept per step (the contact's anchors). Plants that do not step in RK4
        stages (MuJoCo) never call it.
        """

    @abstractmethod
    def generalized_force(self, t: float, q: np.ndarray, v: np.ndarray,
                          model: pin.Model, data: pin.Data) -> np.ndarray:
        """Generalized force [N m or N] of shape (nv,) at the kinematics held in ``data``.

        Args:
            t: Time [s].
            q: Pinocchio configuration (size ``model.nq``).
            v: Generalized velocity (size ``model.nv``).
            model, data: The plant's model and its data, kinematics already computed.
        """

    def added_inertia(self, q: np.ndarray, model: pin.Model,
                      data: pin.Data) -> np.ndarray | None:
        """Added joint-space inertia (nv, nv) at the kinematics held in ``data``, or None."""
        return None

    def advance(self, t: float, dt: float) -> None:  # noqa: B027 - optional hook
        """Once per control tick after the plant advanced from t to t + dt."""

    def signals(self) -> dict[str, np.ndarray]:
        """Values to log this tick, by name (fixed shapes across ticks)."""
        return {}

    def describe(self) -> dict:
        """JSON-ready description."""
        return {"effect": self.name}


def kinematics_needed(effects: Iterable[PlantEffect]) -> Kinematics:
    """The most any of the effects reads (NONE for no effect)."""
    return max((Kinematics(effect.kinematics) for effect in effects), default=Kinematics.NONE)


def compute_kinematics(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray,
                       level: Kinematics) -> None:
    """Run the Pinocchio kinematics ``level`` asks for at (q, v) (configuration q)."""
    if level >= Kinematics.FULL:
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
    if level >= Kinematics.JACOBIANS:
        pin.computeJointJacobians(model, data, q)
