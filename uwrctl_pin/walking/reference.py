"""A joint reference q_d(t), v_d(t), a_d(t) that walks a foot path: IK on a time grid.

Over one gait period the foot path is sampled on a grid whose nodes include liftoff and
touchdown. At each node the IK (:class:`~uwrctl_pin.walking.ik.FootIK`) gives q_k, then
``v_k = J^+ pdot_d`` and ``a_k = J^+ (pddot_d - Jdot v_k)``. Between nodes each joint
follows the quintic Hermite polynomial matching (q, v, a) at both ends, so q_d is C2, v_d
and a_d are exactly its derivatives (the simulator and the controllers see one consistent
reference) and ``evaluate`` costs a table look-up and a Horner step. The path is smooth
inside every interval (its jerk jumps only at nodes), so the interpolation error of the
foot point is far below 1e-6 m on the default grid.

Everything that can go wrong is found here, before a run starts: a point outside the
workspace, a singular configuration (``sigma_min / sigma_max`` of the task Jacobian below
``min_conditioning``), a joint limit, an IK that does not close over a period (a branch
change) are :class:`~uwrctl_pin.exceptions.WorkspaceError` s naming the time and the point.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import GaitError, WorkspaceError
from ..legs.leg import Leg
from ..limits import MAX_GAIT_NODES
from ..sim.kernels import hermite_table
from ..sim.references import Reference
from .foot import foot_task_basis, hip_origin, leg_with_foot
from .ik import FootIK
from .path import FootTrajectory

__all__ = ["GaitReference", "mid_range_posture", "hermite_table", "hermite_coefficients"]


def hermite_coefficients(times: np.ndarray, Q: np.ndarray, V: np.ndarray,
                         A: np.ndarray) -> np.ndarray:
    """The table ``coeffs`` of :func:`hermite_table`: (intervals, 6, p) quintic pieces.

    On node interval k, tau in [0, 1], each joint's quintic matches q, q' (= v h) and
    q'' (= a h^2) of nodes k and k + 1 (h the interval), so q is C2 across nodes.
    """
    h = np.diff(times)[:, None]
    dq = Q[1:] - Q[:-1]
    v0, v1, a0, a1 = V[:-1] * h, V[1:] * h, A[:-1] * h * h, A[1:] * h * h
    return np.stack([
        Q[:-1], v0, 0.5 * a0,
        10 * dq - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1,
        -15 * dq + 8 * v0 + 7 * v1 + 1.5 * a0 - a1,
        6 * dq - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1,
    ], axis=1).copy()


def mid_range_posture(leg: Leg) -> np.ndarray:
    """The middle of each joint's range (0 where a limit is missing) [rad or m]."""
    bounded = np.isfinite(leg.lower) & np.isfinite(leg.upper)
    return np.where(bounded, 0.5 * (np.where(bounded, leg.lower, 0.0)
                                     + np.where(bounded, leg.upper, 0.0)), 0.0)


class GaitReference(Reference):
    """Joint reference of a leg whose foot follows a :class:`FootTrajectory` (hip frame).

    Args:
        leg: The (controller's) leg; the foot frame is added to a copy when it is the tip.
        path: The foot path in the hip frame.
        foot: Foot frame name, or None for the default (:func:`..foot.resolve_foot`).
        nodes: Grid nodes per gait period (>= 8).
        q_guess: Start of the IK at the first node; default the mid-range posture.
        method: IK method ("auto", "clik", "pink").
        min_conditioning: Smallest allowed sigma_min / sigma_max of the task Jacobian.

    Raises:
        WorkspaceError: The path is unreachable, singular, outside the joint limits, out of
            the leg's plane of motion, or its IK does not close over a period.
        FootFrameError: Unknown foot frame.
    """

    def __init__(self, leg: Leg, path: FootTrajectory, foot: str | None = None,
                 nodes: int = 400, q_guess: ArrayLike | None = None, method: str = "auto",
                 min_conditioning: float = 1e-2) -> None:
        if isinstance(nodes, bool) or not isinstance(nodes, int | np.integer) \
                or not 8 <= nodes <= MAX_GAIT_NODES:
            raise GaitError(f"gait grid needs an integer number of nodes in 8 .. "
                            f"{MAX_GAIT_NODES} (an IK solve each, before the run), got "
                            f"{nodes!r}")
        self.leg, self.foot = leg_with_foot(leg, foot)
        self.p = leg.p
        self.path = path
        self.period = float(path.period)
        self.origin = hip_origin(self.leg)
        self.basis = foot_task_basis(self.leg, self.foot)
        if self.basis.shape[1] > leg.p:
            raise WorkspaceError(
                f"leg '{leg.name}' has {leg.p} joints but moves its foot '{self.foot}' in "
                f"{self.basis.shape[1]} dimensions: a foot path needs as many joints")
        self.ik = FootIK(self.leg, self.foot, self.basis, self.origin, method=method)
        self.min_conditioning = float(min_conditioning)
        start = mid_range_posture(leg) if q_guess is None else np.asarray(q_guess, float)
        self.ik.posture = start
        self._build(int(nodes), start)

    # ------------------------------------------------------------------ grid
    def _grid(self, nodes: int) -> np.ndarray:
        # One period from the first knot (touchdown or liftoff), every knot a node.
        knots = np.unique(np.mod(self.path.knots(), self.period))
        bounds = np.append(knots, knots[0] + self.period)
        times = [bounds[:1]]
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            n = max(2, int(round(nodes * (b - a) / self.period)))
            times.append(np.linspace(a, b, n + 1)[1:])
        return np.concatenate(times)

    def _build(self, nodes: int, q_guess: np.ndarray) -> None:
        t = self._grid(nodes)
        n, p = t.size, self.p
        Q, V, A = np.zeros((n, p)), np.zeros((n, p)), np.zeros((n, p))
        targets = np.zeros((n, 3))
        q = q_guess
        for k, tk in enumerate(t):
            point, pdot, pddot = self.path.evaluate(float(tk))
            targets[k] = point
            self._check_plane(point, float(tk))
            if k:
                q = Q[k - 1] + V[k - 1] * (tk - t[k - 1])
            q = self.ik.solve(point, q, t=float(tk))
            self._check_configuration(q, point, float(tk))
            Q[k] = q
            V[k], A[k] = self.ik.rates(q, pdot, pddot)
        closure = np.max(np.abs(Q[-1] - Q[0]))
        if closure > 1e-6:
            raise WorkspaceError(
                f"the IK of foot '{self.foot}' does not close over one gait period (it "
                f"changes branch): q differs by {closure:.3g} between t = {t[0]:.6g} s and "
                f"t = {t[-1]:.6g} s at the point {np.round(targets[0], 6).tolist()} m")
        self.times, self.q_nodes, self.v_nodes, self.a_nodes = t, Q, V, A
        self.targets = targets
        self._coeffs = hermite_coefficients(t, Q, V, A)
        self._start = float(t[0])

    def _check_plane(self, point: np.ndarray, t: float) -> None:
        if self.basis.shape[1] == 3:
            return
        # The foot of a planar leg stays in the affine plane through its neutral point.
        reference = self.ik.foot(self.leg.neutral())
        off = (point - reference) - self.basis @ (self.basis.T @ (point - reference))
        if np.linalg.norm(off) > 1e-9:
            raise WorkspaceError(
                f"foot path point {np.round(point, 6).tolist()} m at t = {t:.6g} s leaves the "
                f"plane leg '{self.leg.name}' moves its foot '{self.foot}' in by "
                f"{np.linalg.norm(off):.3g} m")

    def _check_configuration(self, q: np.ndarray, point: np.ndarray, t: float) -> None:
        where = f"at t = {t:.6g} s, foot point {np.round(point, 6).tolist()} m"
        conditioning = self.ik.conditioning(q)
        if conditioning < self.min_conditioning:
            raise WorkspaceError(
                f"foot path of leg '{self.leg.name}' passes a singularity {where}: "
                f"sigma_min/sigma_max of the foot Jacobian = {conditioning:.3g} < "
                f"{self.min_conditioning:g} (q = {np.round(q, 4).tolist()})")
        low, high = q < self.leg.lower - 1e-9, q > self.leg.upper + 1e-9
        for i in np.flatnonzero(low | high):
            raise WorkspaceError(
                f"foot path of leg '{self.leg.name}' needs joint '{self.leg.joint_names[i]}' "
                f"at {q[i]:.4g}, outside its limits [{self.leg.lower[i]:.4g}, "
                f"{self.leg.upper[i]:.4g}] {where}")

    # ------------------------------------------------------------------ Reference
    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, v_d, a_d) at t from the periodic quintic Hermite table."""
        q, v, a = np.empty(self.p), np.empty(self.p), np.empty(self.p)
        self.evaluate_into(t, q, v, a)
        return q, v, a

    def evaluate_into(self, t: float, q_d: np.ndarray, v_d: np.ndarray,
                      a_d: np.ndarray) -> None:
        """Write (q_d, v_d, a_d) at t into preallocated float arrays (compiled look-up)."""
        hermite_table(float(t), self._start, self.period, self.times, self._coeffs,
                      q_d, v_d, a_d)

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """The Hermite table for a compiled engine, unless a subclass overrides the look-up.

        ``{"times": (nodes,), "coeffs": (intervals, 6, p), "span": (start, period)}``: the
        arguments of :func:`hermite_table` (start the first node's time [s]).
        """
        cls = type(self)
        if cls.evaluate is not GaitReference.evaluate \
                or cls.evaluate_into is not GaitReference.evaluate_into:
            return None
        return {"times": self.times, "coeffs": self._coeffs,
                "span": np.array([self._start, self.period])}

    # ------------------------------------------------------------------ foot
    def foot_point(self, q: ArrayLike) -> np.ndarray:
        """Foot point [m] in the hip frame at joint coordinates q (forward kinematics)."""
        return self.ik.foot(q)

    def foot_points(self, Q: ArrayLike) -> np.ndarray:
        """Foot points (N, 3) [m] in the hip frame for joint rows Q (N, p)."""
        return np.array([self.ik.foot(row) for row in np.atleast_2d(Q)])

    def desired_foot(self, t: ArrayLike) -> np.ndarray:
        """The foot path p_d(t) [m], shape (N, 3), for an array of times."""
        return np.array([self.path.evaluate(float(ti))[0] for ti in np.atleast_1d(t)])

    def in_stance(self, t: ArrayLike) -> np.ndarray | bool:
        """Whether the foot is in stance at t (array accepted)."""
        return self.path.in_stance(t)

    def __repr__(self) -> str:
        return (f"GaitReference(leg={self.leg.name!r}, foot={self.foot!r}, path={self.path!r}, "
                f"nodes={self.times.size - 1})")
