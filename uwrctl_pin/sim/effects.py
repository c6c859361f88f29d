"""Forces of the robot's world on a Pinocchio plant: the contract of water, contact and the like.

A :class:`PlantEffect` is one physical model acting on the plant's rigid bodies. The
plant calls it at every integration stage, after Pinocchio's kinematics for the stage are
in ``data`` (``forwardKinematics`` with q and v, ``updateFramePlacements`` and
``computeJointJacobians``), so an effect reads placements, velocities and Jacobians from
there and never runs the kinematics itself. An effect returns a generalized force in the
plant's joint space and, optionally, an added joint-space inertia (water's added mass acts
as inertia, ``M + sum_i J_i^T M_A,i J_i``, not as a lagged force).

Effects know nothing about legs or controllers: they are attached to a
:class:`~uwrctl_pin.legs.leg.Leg` (the plant's model, which may carry passive joints the
controller does not see) and work in that model's coordinates, so a whole robot on a
floating base can reuse them as they are.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pinocchio as pin

    from ..legs.leg import Leg

__all__ = ["PlantEffect", "JointDamping"]


class PlantEffect(ABC):
    """One force model acting on a Pinocchio plant (water, seabed contact, damping, ...).

    Lifecycle: :meth:`attach` once with the plant's leg, :meth:`reset` at the start of each
    run, :meth:`generalized_force` (and :meth:`added_inertia`) at every integration stage,
    :meth:`advance` once per control tick after the plant stepped, :meth:`signals` after
    each tick for the log.
    """

    #: Short name, used as the prefix of the logged signals.
    name: str = "effect"

    def attach(self, leg: Leg) -> None:  # noqa: B027 - optional hook
        """Resolve links and frames on the plant's leg; raise a named error if one is missing."""

    def reset(self, t0: float) -> None:  # noqa: B027 - optional hook
        """Start a run at t0 [s] (reset internal states, e.g. a random current's)."""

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


class JointDamping(PlantEffect):
    """Viscous joint damping ``-d_i v_i`` and Coulomb friction ``-f_i sign(v_i)``.

    Pinocchio's ABA ignores a URDF's ``<dynamics damping friction>``; a plant adds it back
    with this effect (both plants, Pinocchio and MuJoCo, then see the same joints).

    Args:
        damping: Viscous coefficient per velocity coordinate [N m s/rad or N s/m], shape (nv,).
        friction: Coulomb friction per coordinate [N m or N], shape (nv,); default none.
    """

    name = "damping"

    def __init__(self, damping, friction=None):
        self.damping = np.asarray(damping, dtype=float)
        self.friction = None if friction is None else np.asarray(friction, dtype=float)
        self._force = np.zeros(self.damping.shape)

    def generalized_force(self, t, q, v, model, data):
        """``-d v - f tanh(v / 1 mm/s)`` [N m or N]."""
        np.multiply(self.damping, v, out=self._force)
        np.negative(self._force, out=self._force)
        if self.friction is not None:
            self._force -= self.friction * np.tanh(v / 1e-3)
        return self._force

    def describe(self) -> dict:
        """The coefficients."""
        return {"effect": self.name, "damping": self.damping.tolist(),
                "friction": None if self.friction is None else self.friction.tolist()}
