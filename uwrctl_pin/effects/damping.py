"""Joint damping and friction, the forces a URDF's ``<dynamics>`` declares."""

from __future__ import annotations

import numpy as np

from ..legs.leg import Leg
from ..plants.effect import Kinematics, PlantEffect

__all__ = ["JointDamping", "joint_damping_effect"]


class JointDamping(PlantEffect):
    """Viscous joint damping ``-d_i v_i`` and Coulomb friction ``-f_i sign(v_i)``.

    Pinocchio's ABA ignores a URDF's ``<dynamics damping friction>``; a plant adds it back
    with this effect (both plants, Pinocchio and MuJoCo, then see the same joints).

    Args:
        damping: Viscous coefficient per velocity coordinate [N m s/rad or N s/m], shape (nv,).
        friction: Coulomb friction per coordinate [N m or N], shape (nv,); default none.
    """

    name = "damping"
    kinematics = Kinematics.NONE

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


def joint_damping_effect(leg: Leg) -> JointDamping | None:
    """The URDF joint damping and friction of ``leg`` as an effect for the Pinocchio plant.

    Pinocchio's URDF parser stores ``<dynamics damping friction>`` in ``model.damping`` and
    ``model.friction`` but its ABA ignores them; MuJoCo applies them natively. None when
    the leg declares neither.
    """
    damping = np.array(leg.model.damping, dtype=float)
    friction = np.array(leg.model.friction, dtype=float)
    if not np.any(damping) and not np.any(friction):
        return None
    return JointDamping(damping, friction if np.any(friction) else None)
