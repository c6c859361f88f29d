"""Inverse kinematics of a foot point on Pinocchio: positions, velocities, accelerations.

With the task Jacobian ``J(q) = B^T J_p(q)`` (B the foot's task basis, J_p the foot's
translational Jacobian in the base orientation, from ``getFrameJacobian``):

* position: ``q`` with ``B^T (p_foot(q) - p_d) = 0``. A square task (p = m, e.g. a planar
  2-link leg or a 3-joint leg with a 3D foot) is solved by Pinocchio-style damped
  least-squares CLIK, ``dq = J^T (J J^T + lambda^2 I)^-1 e``; a redundant leg (p > m) by
  pink's QP (a position-only ``FrameTask`` plus a light ``PostureTask`` and pink's
  configuration limits, solved with daqp), each then polished by Newton steps;
* velocity: ``v = J^+ B^T pdot_d``;
* acceleration: ``a = J^+ B^T (pddot_d - Jdot v)``, ``Jdot v`` being the foot's classical
  acceleration at zero joint acceleration (``getFrameClassicalAcceleration``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..exceptions import WorkspaceError
from ..legs.leg import Leg

__all__ = ["FootIK", "foot_ik"]


class FootIK:
    """IK of one foot frame of a leg, in the task basis B.

    Args:
        leg: The leg (its model must hold ``frame``; see :func:`..foot.leg_with_foot`).
        frame: Foot frame name.
        basis: Task basis (3, m) from :func:`..foot.foot_task_basis`.
        origin: Hip origin in the base frame [m]; targets are in the hip frame.
        method: "clik", "pink" or "auto" (CLIK when square, pink when redundant).
        tolerance: Position tolerance of the solution [m].
    """

    def __init__(self, leg: Leg, frame: str, basis: np.ndarray,
                 origin: ArrayLike = (0.0, 0.0, 0.0), method: str = "auto",
                 tolerance: float = 1e-10, max_iterations: int = 200) -> None:
        self.leg = leg.copy()
        self.model, self.data = self.leg.model, self.leg.data
        self.frame = frame
        self.frame_id = self.model.getFrameId(frame)
        self.basis = np.asarray(basis, dtype=float)
        self.m = self.basis.shape[1]
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        if method == "auto":
            method = "clik" if leg.p == self.m else "pink"
        if method not in ("clik", "pink"):
            raise ValueError(f"IK method must be 'clik', 'pink' or 'auto', got {method!r}")
        self.method = method
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        #: Posture the redundant (pink) IK stays closest to; set by the reference.
        self.posture: np.ndarray | None = None

    # ------------------------------------------------------------------ kinematics
    def foot(self, q: ArrayLike) -> np.ndarray:
        """Foot point [m] in the hip frame at leg coordinates q."""
        config = self.leg.configuration(q)
        pin.framesForwardKinematics(self.model, self.data, config)
        return self.data.oMf[self.frame_id].translation - self.origin

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """Task Jacobian ``B^T J_p`` (m, p) at q."""
        config = self.leg.configuration(q)
        J = pin.computeFrameJacobian(self.model, self.data, config, self.frame_id,
                                     pin.LOCAL_WORLD_ALIGNED)[:3]
        return self.basis.T @ J

    def drift(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """``Jdot v`` of the foot point [m/s^2] in the hip frame (3,) at (q, v)."""
        config = self.leg.configuration(q)
        pin.forwardKinematics(self.model, self.data, config, np.asarray(v, float),
                              np.zeros(self.model.nv))
        return np.array(pin.getFrameClassicalAcceleration(
            self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED).linear)

    def rates(self, q: ArrayLike, pdot: ArrayLike,
              pddot: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(v, a) of the joints for the foot velocity pdot and acceleration pddot at q."""
        J = self.jacobian(q)
        J_pinv = np.linalg.pinv(J)
        v = J_pinv @ (self.basis.T @ np.asarray(pdot, float))
        a = J_pinv @ (self.basis.T @ (np.asarray(pddot, float) - self.drift(q, v)))
        return v, a

    def conditioning(self, q: ArrayLike) -> float:
        """sigma_min / sigma_max of the task Jacobian (0 at a singularity)."""
        S = np.linalg.svd(self.jacobian(q), compute_uv=False)
        return float(S[-1] / S[0]) if S[0] > 0 else 0.0

    # ------------------------------------------------------------------ position
    def solve(self, target: ArrayLike, q_start: ArrayLike,
              t: float | None = None) -> np.ndarray:
        """Joint coordinates putting the foot on ``target`` (hip frame) [m], from q_start.

        Raises:
            WorkspaceError: No configuration reaches the target (names the point and t).
        """
        target = np.asarray(target, dtype=float).reshape(3)
        q = np.array(q_start, dtype=float)
        if self.method == "pink":
            q = self._pink(target, q)
        q = self._clik(target, q)
        residual = np.linalg.norm(self.basis.T @ (target - self.foot(q)))
        if not residual <= max(self.tolerance, 1e-9):
            when = "" if t is None else f" at t = {t:.6g} s"
            raise WorkspaceError(
                f"foot '{self.frame}' of leg '{self.leg.name}' cannot reach the point "
                f"{np.round(target, 6).tolist()} m (hip frame){when}: the IK stops "
                f"{residual:.3g} m away (outside the workspace)")
        return q

    def _foot_unchecked(self, q: np.ndarray) -> np.ndarray:
        """:meth:`foot` of a q known finite and of the leg's size (the CLIK's own iterates)."""
        pin.framesForwardKinematics(self.model, self.data, self.leg.configuration_view(q))
        return self.data.oMf[self.frame_id].translation - self.origin

    def _jacobian_unchecked(self, q: np.ndarray) -> np.ndarray:
        """:meth:`jacobian` of a q known finite and of the leg's size."""
        J = pin.computeFrameJacobian(self.model, self.data, self.leg.configuration_view(q),
                                     self.frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        return self.basis.T @ J

    def _clik(self, target: np.ndarray, q: np.ndarray) -> np.ndarray:
        # The iterates are the solver's own (q_start checked by the caller's finite
        # arithmetic below): the unchecked kinematics, the same numbers as foot/jacobian.
        damping2 = 1e-8
        for _ in range(self.max_iterations):
            error = self.basis.T @ (target - self._foot_unchecked(q))
            if not np.all(np.isfinite(error)):
                break  # a non-finite start: the residual check names the point
            if np.linalg.norm(error) < 0.1 * self.tolerance:
                break
            J = self._jacobian_unchecked(q)
            step = J.T @ np.linalg.solve(J @ J.T + damping2 * np.eye(self.m), error)
            # Keep a step bounded (0.3 rad) so a far start does not jump branches.
            norm = np.linalg.norm(step)
            if norm > 0.3:
                step *= 0.3 / norm
            q = q + step
        return q

    def _pink(self, target: np.ndarray, q: np.ndarray) -> np.ndarray:
        from ..extras import Extra, require

        pink = require(Extra.WALK)
        from pink.tasks import FrameTask, PostureTask

        config = pink.Configuration(self.model, self.model.createData(),
                                    self.leg.configuration(q))
        position = FrameTask(self.frame, position_cost=1.0, orientation_cost=0.0)
        # A fixed posture target makes the redundancy resolution a function of the target
        # point alone (the same q for the same point: the reference closes over a period).
        posture = PostureTask(cost=1e-2)
        posture.set_target(self.leg.configuration(self.posture if self.posture is not None
                                                  else q))
        goal = pin.SE3(np.eye(3), target + self.origin)
        previous = None
        for _ in range(self.max_iterations):
            current = config.get_transform_frame_to_world(self.frame)
            goal.rotation = current.rotation
            position.set_target(goal)
            velocity = pink.solve_ik(config, [position, posture], 1.0, solver="daqp")
            config.integrate_inplace(velocity, 1.0)
            if previous is not None and np.max(np.abs(config.q - previous)) < 1e-12:
                break
            previous = config.q.copy()
        return self.leg.coordinates(config.q)


def foot_ik(leg: Leg, foot: str | None = None, **options: Any) -> FootIK:
    """The foot IK of a leg in its hip frame, everything from the leg.

    The foot frame present (``leg_with_foot``), the task basis of the directions its joints
    move the foot in (``foot_task_basis``), the hip's origin (``hip_origin``); CLIK where
    the task is square, pink where the leg is redundant. ``options``: FootIK's
    ``tolerance`` and ``max_iterations``.
    """
    from .foot import foot_task_basis, hip_origin, leg_with_foot

    leg, frame = leg_with_foot(leg, foot)
    return FootIK(leg, frame, foot_task_basis(leg, frame), hip_origin(leg), **options)

