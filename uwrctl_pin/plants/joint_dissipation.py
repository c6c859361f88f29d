"""A URDF's joint damping and Coulomb friction, integrated so that any step is stable.

A URDF's ``<dynamics damping="d" friction="f">`` adds to (1) the joint torques
``-d_i v_i - f_i s_i`` with ``s_i`` in ``sign(v_i)`` (set-valued at ``v_i = 0``: the joint
sticks while the other torques stay below ``f_i``). Pinocchio's parser stores d and f in
``model.damping`` and ``model.friction`` and its ABA ignores both; MuJoCo applies them
(``dof_damping``, and ``frictionloss`` as a constraint).

Explicitly, both are stiff: a regularised friction ``f tanh(v / eps)`` is a damper of
``f / eps`` (``eps`` = 1 mm/s: 1000 f), and RK4 is stable only while ``h lambda`` stays
below 2.78, ``lambda`` the largest rate of ``M(q)^-1 D``. For example-robot-data's robots at
h = 1 ms, ``h lambda`` of the damping alone is 0.008 (hyq, go1) to 3.4 (z1), 6.4 (icub),
14.6 (xarm7) and 1950 (allegro hand); issue #22 saw the tanh law diverge in 8 ms. So
:class:`JointDissipation` treats them as follows:

* **friction**, always, by one backward-Euler step of ``M v' = -f s`` after each RK4 step:
  ``v+ = argmin 1/2 (v - v*)^T M (v - v*) + h sum f_i |v_i|`` (``v*`` the RK4 result,
  ``M`` at its configuration), the exact set-valued Coulomb law (no regularisation: a
  stuck joint has ``v = 0`` exactly, no creep). Unconditionally stable: the step only
  removes kinetic energy. Solved through its dual, a box-constrained QP in the frictional
  joints' torques ``|lambda_i| <= h f_i`` (``daqp``), then ``v+ = A^-1 (M v* - S^T lambda)``;
* **damping**, inside every RK4 stage (:class:`~uwrctl_pin.effects.damping.JointDamping`,
  fourth order) while ``h lambda <= 0.5`` (a fifth of RK4's limit), ``lambda`` the largest
  generalized eigenvalue of ``(D, M(q))`` over the start and seeded configurations within
  the limits; above, in the same backward-Euler step (``A = M + h D``), first order and
  unconditionally stable. Which one a plant uses is in its ``describe()``.

The splitting is first order in h for what it handles implicitly; the rigid-body ``M``
(with armature) is the step's metric, so a water's added mass does not enter it.
"""

from __future__ import annotations

import math
from typing import Any

import daqp
import numpy as np
import pinocchio as pin

from ..exceptions import ParameterError, SimulationError
from ..legs.leg import Leg

__all__ = ["JointDissipation", "EXPLICIT_DAMPING_LIMIT", "damping_rate", "dissipation_step",
           "mass_matrix_at"]

#: Largest ``h lambda`` of the damping integrated inside the RK4 stages (RK4's real-axis
#: stability limit is 2.785; a fifth of it keeps the explicit damping accurate too).
EXPLICIT_DAMPING_LIMIT = 0.5


def damping_rate(leg: Leg, damping: np.ndarray, q0: np.ndarray | None = None,
                 samples: int = 8, seed: int = 0) -> float:
    """Largest rate [1/s] of ``M(q)^-1 D`` over q0 and seeded configurations in the limits."""
    if not np.any(damping):
        return 0.0
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(leg.lower), leg.lower, -np.pi)
    hi = np.where(np.isfinite(leg.upper), leg.upper, np.pi)
    hi = np.maximum(hi, lo)
    postures = [rng.uniform(lo, hi) for _ in range(samples)]
    if q0 is not None:
        postures.append(np.asarray(q0, dtype=float))
    D = np.diag(damping)
    rate = 0.0
    for q in postures:
        M = leg.mass_matrix(q)
        # Generalized eigenvalues of (D, M) through M's Cholesky factor: L^-1 D L^-T.
        L = np.linalg.cholesky(M)
        Li = np.linalg.inv(L)
        rate = max(rate, float(np.linalg.eigvalsh(Li @ D @ Li.T)[-1]))
    return rate


def dissipation_step(M: np.ndarray, v: np.ndarray, h: float, damping: np.ndarray,
                     friction: np.ndarray) -> np.ndarray:
    """Backward Euler of ``M v' = -D v - f sign(v)`` from ``v`` over h (a new array).

    ``v+ = argmin 1/2 (x - v)^T M (x - v) + h/2 x^T D x + h sum f_i |x_i|``.

    Raises:
        SimulationError: The QP solver did not find the optimum (a non-finite state).
    """
    A = M + h * np.diag(damping)
    b = M @ v
    rough = np.flatnonzero(friction > 0)
    if rough.size == 0:
        return np.linalg.solve(A, b)
    # Dual: lambda (the frictional joints' torque impulses), |lambda_i| <= h f_i.
    Ainv_b = np.linalg.solve(A, b)
    Ainv_S = np.linalg.solve(A, np.eye(A.shape[0])[:, rough])
    H = Ainv_S[rough]
    H = 0.5 * (H + H.T)
    bound = h * friction[rough]
    lam, _, flag, _ = daqp.solve(H, -Ainv_b[rough], np.zeros((0, rough.size)), bound, -bound)
    if flag < 1 or not np.all(np.isfinite(lam)):
        raise SimulationError(f"joint friction step failed (daqp exit flag {flag}) at "
                              f"|v| up to {np.max(np.abs(v)):.3g}")
    return Ainv_b - Ainv_S @ lam


class JointDissipation:
    """The URDF joint damping and friction of a plant's leg (module docstring).

    Args:
        leg: The plant's leg (``model.damping``, ``model.friction`` per velocity coordinate).
        damping, friction: Override the model's coefficients (shape ``(nv,)``, >= 0).

    Raises:
        ParameterError: A negative or non-finite coefficient.
    """

    def __init__(self, leg: Leg, damping: np.ndarray | None = None,
                 friction: np.ndarray | None = None) -> None:
        self.damping = np.array(leg.model.damping if damping is None else damping,
                                dtype=float).reshape(leg.model.nv)
        self.friction = np.array(leg.model.friction if friction is None else friction,
                                 dtype=float).reshape(leg.model.nv)
        for name, values in (("damping", self.damping), ("friction", self.friction)):
            if not np.all(np.isfinite(values)) or np.any(values < 0):
                bad = int(np.flatnonzero(~np.isfinite(values) | (values < 0))[0])
                raise ParameterError(f"joint {name} of '{leg.joint_names[bad]}' must be a "
                                     f"finite number >= 0, got {values[bad]!r}")
        self.leg = leg
        self.rate = damping_rate(leg, self.damping)
        self.implicit_damping = False
        self.h: float | None = None

    @classmethod
    def of(cls, leg: Leg) -> JointDissipation | None:
        """The leg's URDF damping and friction, or None when it declares neither."""
        if not np.any(leg.model.damping) and not np.any(leg.model.friction):
            return None
        return cls(leg)

    @property
    def has_friction(self) -> bool:
        """Whether some joint has Coulomb friction."""
        return bool(np.any(self.friction))

    def configure(self, h: float, q0: np.ndarray | None = None) -> bool:
        """Choose where the damping goes for steps of h [s]; True when it is implicit."""
        if q0 is not None:
            self.rate = max(self.rate, damping_rate(self.leg, self.damping, q0, samples=0))
        self.h = float(h)
        self.implicit_damping = self.rate * self.h > EXPLICIT_DAMPING_LIMIT
        return self.implicit_damping

    @property
    def implicit(self) -> bool:
        """Whether a backward-Euler step follows each integrator step."""
        return self.has_friction or self.implicit_damping

    def apply(self, M: np.ndarray, v: np.ndarray, h: float) -> None:
        """The backward-Euler step on v in place (M: the joint-space inertia at the state)."""
        damping = self.damping if self.implicit_damping else np.zeros_like(self.damping)
        v[:] = dissipation_step(M, v, h, damping, self.friction)

    def describe(self) -> dict[str, Any]:
        """Coefficients and how each is integrated."""
        h_rate = None if self.h is None else self.rate * self.h
        return {"damping": self.damping.tolist(), "friction": self.friction.tolist(),
                "damping_integration": "backward Euler after each step"
                if self.implicit_damping else "in every RK4 stage",
                "friction_integration": "backward Euler after each step (exact Coulomb)"
                if self.has_friction else None,
                "h_lambda": None if h_rate is None or math.isnan(h_rate) else h_rate}


def mass_matrix_at(model: pin.Model, data: pin.Data, config: np.ndarray) -> np.ndarray:
    """The full symmetric joint-space inertia (armature included) at a configuration."""
    M = pin.crba(model, data, config)
    return np.triu(M) + np.triu(M, 1).T
