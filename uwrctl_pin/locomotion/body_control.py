"""The body layer: a body pose controller whose wrench the stance feet make (issue 33, 2).

Between the walking plan and the legs' PPTSMC laws (which stay the joint-level loop, each
with its envelope a(t) enforced as before). At each control tick (or every ``every``
ticks, the last torques held between), from the plant's floating base:

1. **Body error** against the plan's body pose and its rates (:meth:`WalkPlan.body_motion`,
   sway included), world frame, of the body frame (the free flyer)::

       e_p = p_d - p,   e_v = v_d - R v_b,
       e_R = log3(R_d R^T),   e_w = w_d - R w_b        (pin.log3)

2. **Desired wrench** about the centre of mass c (world), a PD with feed-forward::

       F = m (a_d + wn^2 e_p + 2 zeta wn e_v) - m g - F_b
       M = I_c (wn^2 e_R + 2 zeta wn e_w) - M_b

   m the total mass, I_c the composite rotational inertia about c (``pin.ccrba``: the
   centroidal inertia at the measured q), g gravity, ``(F_b, M_b)`` the water's buoyancy
   as a wrench about c (the base rows of the plant's buoyancy generalized force, carried
   from the body frame to c), or with ``water_force`` the water's whole force at the
   measured state (buoyancy, and the drag of the current on the body and the legs: the
   current's speed is taken as known, as a robot with a current meter would). **Gain rule**: one natural frequency and damping ratio for
   the six directions, ``wn = 2 pi / T`` (T the gait period: the body settles within about
   one step) and ``zeta = 1`` (critical); the gains are those of the error dynamics
   ``e'' + 2 zeta wn e' + wn^2 e = 0`` of the rigid body of mass m and inertia I_c, so
   they mean the same on any robot. In water the added mass and drag make the body's
   response slower than wn (conservative). Defaults, both overridable.

3. **Distribution**: :func:`~.body_forces.distribute_forces` on the planned stance feet
   (their contact points: the foot frame less its sphere's radius along up), each weighted
   by the plan's load ramp (:meth:`WalkPlan.load_weights`), friction ``mu`` (the
   scenario's) and ``f_min`` = ``min_share`` of a foot's share of the submerged weight.

4. **Torques**: each stance leg gets ``-J_c^T f`` (J_c the contact point's world-aligned
   Jacobian, ``J_c = J_o + r [n]x J_w`` from ``pin.getFrameJacobian`` of the foot frame,
   its leg's columns: the same as the leg's fixed-base foot Jacobian with the body's
   rotation) in place of the plan's static stance torques, and every leg ``-f_b,joint``
   (the water's buoyancy on its joints, or its whole force there with ``water_force``)
   as the plan's feed-forward does; the legs' own gravity stays in the laws' model
   torques. A swing leg gets the water's term only.

What it costs: ``cost`` (mean seconds per solve) is measured: 0.3-1 ms on the crab (the
buoyancy's compiled stage, the kinematics and the QP; docs/body-layer.md). So a scenario
solves it at 50 Hz (``scenario.body.BODY_RATE``) and holds its torques in between; the
compiled loop runs the ticks between two solves in one call and calls :meth:`solve_into`
on the ticks ``0, every, ...`` (``sim/robot_engine.py``), the Python loop calls
:meth:`feedforward_into` every tick: the same run.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..robot.robot import Robot
from ..sim.kernels import lerp_table
from .body_forces import DEFAULT_FACETS, ForceDistribution, distribute_forces

#: Step of the plan's tabulated body motion and load weights [s].
TABLE_STEP = 1e-3

__all__ = ["BodyLayer", "BodyController", "BodyGains"]


class BodyLayer(enum.StrEnum):
    """What sits between the plan and the legs' laws."""

    #: The plan's static stance torques (no body feedback).
    NONE = "none"
    #: The body PD's wrench distributed by the contact-force QP each tick.
    QP = "qp"


def _positive(name: str, value: object, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ParameterError(f"body layer: {name} must be a finite number "
                             f"{'>=' if allow_zero else '>'} 0, got {value!r}")
    return float(value)


class BodyGains:
    """The body PD's gains from a natural frequency and a damping ratio (module docstring)."""

    def __init__(self, frequency: float, damping: float = 1.0) -> None:
        self.frequency = _positive("natural frequency wn [rad/s]", frequency)
        self.damping = _positive("damping ratio", damping, allow_zero=True)
        self.kp = self.frequency ** 2
        self.kd = 2.0 * self.damping * self.frequency

    def describe(self) -> dict[str, float]:
        """JSON-ready."""
        return {"frequency": self.frequency, "damping": self.damping, "kp": self.kp,
                "kd": self.kd}


class BodyController:
    """The body layer of a walk (module docstring): ``feedforward_into(t, q, v, out)``.

    Args:
        robot: The robot.
        plan: A walk plan (:class:`~.plan.WalkPlan`: ``body_motion``,
            ``load_weights``, ``gait.period``); a plan without ``body_motion`` holds its
            ``body_pose`` at rest.
        mu: Friction coefficient of the feet.
        buoyancy: ``q -> generalized force (nv,)`` of the water (``plant.buoyancy``), or
            None (dry).
        water_force: ``(q, v) -> generalized force (nv,)`` of the water at the measured
            state (``plant.water_force``: buoyancy, drag, the added mass's velocity terms),
            used in place of ``buoyancy`` in the wrench when given: the feet then hold the
            drag too.
        frequency: wn [rad/s]; default ``2 pi / T`` (T the gait period, 1 s without one).
        damping: zeta (default 1).
        min_share: f_min as a share of a foot's part of the submerged weight (default 0.1).
        facets: The friction pyramid's facets.
        every: Solve every this many calls (the torques held between).
        up: The contact normal (default against gravity).
    """

    def __init__(self, robot: Robot, plan: Any, mu: float, *,
                 buoyancy: Callable[[np.ndarray], ArrayLike] | None = None,
                 water_force: Callable[[np.ndarray, np.ndarray], ArrayLike] | None = None,
                 frequency: float | None = None, damping: float = 1.0,
                 min_share: float = 0.1, facets: int = DEFAULT_FACETS, every: int = 1,
                 up: ArrayLike | None = None) -> None:
        if not isinstance(robot, Robot):
            raise ParameterError(f"body layer needs a Robot, got {type(robot).__name__}")
        self.robot, self.plan = robot, plan
        self.mu = _positive("mu", mu)
        if buoyancy is not None and not callable(buoyancy):
            raise ParameterError(f"body layer: buoyancy must be a callable, got {buoyancy!r:.40}")
        if water_force is not None and not callable(water_force):
            raise ParameterError(f"body layer: water_force must be a callable, got "
                                 f"{water_force!r:.40}")
        self.buoyancy, self.water_force = buoyancy, water_force
        period = getattr(getattr(plan, "gait", None), "period", None) or 1.0
        self.gains = BodyGains(2.0 * math.pi / period if frequency is None else frequency,
                               damping)
        self.min_share = _positive("min_share", min_share, allow_zero=True)
        self.facets = facets
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ParameterError(f"body layer: every must be an integer >= 1, got {every!r}")
        self.every = every
        model = robot.model
        self.model, self.data = model, model.createData()
        self.mass = float(pin.computeTotalMass(model))
        self.gravity = np.array(model.gravity.linear, dtype=float)
        g = float(np.linalg.norm(self.gravity))
        self.up = (-self.gravity / g if g > 0 else np.array([0.0, 0.0, 1.0])) if up is None \
            else np.asarray(up, dtype=float) / np.linalg.norm(up)
        self.legs = tuple(plan.legs)
        self.foot_ids = [model.getFrameId(robot.legs[n].foot) for n in self.legs]
        self.radius = np.array([robot.foot_radius(n) for n in self.legs])
        self.columns = [np.asarray(robot.legs[n].v_index, dtype=int) for n in self.legs]
        self.calls = 0
        self.solves = 0
        self.seconds = 0.0
        self.last: ForceDistribution | None = None
        self.last_wrench = np.zeros(6)
        self.residual_max = 0.0
        self._held = np.zeros(model.nv - 6)
        # The submerged weight at the start (for f_min): from the plan's start.
        self._weight = self.mass * g
        self._now_loads = np.zeros(len(self.legs))
        self._tabulate()

    # ------------------------------------------------------------------ plan
    def _tabulate(self) -> None:
        """The plan's body motion and load weights on a TABLE_STEP grid (linear look-up).

        A walk plan's body path and load ramps are closed forms of t; evaluated per tick
        in Python they cost more than the QP, so they are tabulated once (at 1 ms the
        look-up differs from the closed form by < 1e-6 m in position).
        """
        plan = self.plan
        end = float(getattr(plan, "duration", 0.0))
        motion = getattr(plan, "body_motion", None)
        weights = getattr(plan, "load_weights", None)
        if motion is None or weights is None or end <= 0.0:
            self._table = None
            return
        times = np.linspace(0.0, end, int(math.ceil(end / TABLE_STEP)) + 1)
        position, velocity, acceleration, psi, dpsi, ddpsi = plan.body.state(times)
        rows = np.column_stack([position, velocity, acceleration, psi, dpsi, ddpsi,
                                weights(times)])
        self._table = (times, np.ascontiguousarray(rows))
        self._row = np.zeros(rows.shape[1])

    def _plan_at(self, t: float) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
        """(body motion (pose, v, w, a, dw), load weights) of the plan at t."""
        if self._table is None:
            motion = getattr(self.plan, "body_motion", None)
            if motion is not None:
                body = motion(t)
            else:
                pose = np.asarray(self.plan.body_pose(t), dtype=float)
                z = np.zeros(3)
                body = (pose, z, z, z, z)
            weights = getattr(self.plan, "load_weights", None)
            loads = np.asarray(weights([t])[0] if weights is not None
                               else self.plan.stance(t), dtype=float)
            return body, loads
        times, rows = self._table
        r = self._row
        lerp_table(float(t), times, rows, r)
        half = 0.5 * r[9]
        pose = np.array([r[0], r[1], r[2], 0.0, 0.0, math.sin(half), math.cos(half)])
        return ((pose, r[3:6].copy(), np.array([0.0, 0.0, r[10]]), r[6:9].copy(),
                 np.array([0.0, 0.0, r[11]])), r[12:].copy())

    # ------------------------------------------------------------------ tick
    def wrench(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                      np.ndarray]:
        """(w (6,), com (3,), generalized buoyancy (nv,)): the feet's wrench about the CoM."""
        model, data = self.model, self.data
        (pose, v_d, w_d, a_d, dw_d), self._now_loads = self._plan_at(t)
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        R_d = pin.Quaternion(pose[6], pose[3], pose[4], pose[5]).toRotationMatrix()
        e_p = pose[:3] - q[:3]
        e_v = v_d - R @ v[:3]
        e_R = pin.log3(R_d @ R.T)
        e_w = w_d - R @ v[3:6]
        pin.ccrba(model, data, q, v)
        com = data.com[0].copy()
        inertia = data.Ig.inertia
        kp, kd = self.gains.kp, self.gains.kd
        force = self.mass * (a_d + kp * e_p + kd * e_v - self.gravity)
        moment = inertia @ (dw_d + kp * e_R + kd * e_w)
        if self.water_force is not None:
            fb = np.asarray(self.water_force(q.copy(), v.copy()), dtype=float)
        else:
            fb = np.zeros(model.nv) if self.buoyancy is None \
                else np.asarray(self.buoyancy(q.copy()), dtype=float)
        if self.buoyancy is not None or self.water_force is not None:
            F_b = R @ fb[:3]
            M_b = R @ fb[3:6] + np.cross(q[:3] - com, F_b)
            force -= F_b
            moment -= M_b
        return np.concatenate([force, moment]), com, fb

    def feedforward_into(self, t: float, q: np.ndarray, v: np.ndarray,
                         out: np.ndarray) -> None:
        """The legs' feed-forward at t from the measured state (robot joint order).

        Called every control tick: the QP is solved on the calls ``0, every, 2 every, ...``
        (:meth:`solve_into`) and its torques held in between.
        """
        self.calls += 1
        if (self.calls - 1) % self.every:
            out[:] = self._held
            return
        self.solve_into(t, q, v, out)

    def solve_into(self, t: float, q: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
        """Solve the body layer now: ``out`` (and the held torques) from the state (q, v).

        What :meth:`feedforward_into` does on a solving call; the compiled loop calls it
        on the ticks ``0, every, 2 every, ...`` and holds ``out`` in between itself.
        """
        began = time.perf_counter()
        model, data = self.model, self.data
        w, com, fb = self.wrench(t, q, v)
        loads = self._now_loads
        stance = np.flatnonzero(loads > 0.0)
        out[:] = -fb[6:]
        if stance.size:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            points = np.empty((stance.size, 3))
            jacobians = []
            for a, i in enumerate(stance):
                frame = self.foot_ids[i]
                J = pin.getFrameJacobian(model, data, frame,
                                         pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                r = self.radius[i]
                points[a] = data.oMf[frame].translation - r * self.up
                # the contact point r below the sphere's centre: v_c = v_o + w x (-r up)
                jacobians.append(J[:3] + r * _skew(self.up) @ J[3:])
            share = self._support() / max(stance.size, 1)
            result = distribute_forces(points, com, w, self.mu, up=self.up,
                                       f_min=self.min_share * share, facets=self.facets,
                                       loads=loads[stance])
            for a, i in enumerate(stance):
                cols = self.columns[i]
                out[cols - 6] -= jacobians[a][:, cols].T @ result.forces[a]
            self.last = result
            self.residual_max = max(self.residual_max,
                                    float(np.linalg.norm(result.residual[:3])))
        self.last_wrench = w
        self._held = out.copy()
        self.solves += 1
        self.seconds += time.perf_counter() - began

    def _support(self) -> float:
        """The submerged weight the feet carry at rest [N] (once, at the plan's start)."""
        if not hasattr(self, "_submerged"):
            q = self.plan.initial_configuration() if hasattr(self.plan,
                                                             "initial_configuration") \
                else pin.neutral(self.model)
            weight = self._weight
            if self.buoyancy is not None:
                R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
                weight -= float((R @ np.asarray(self.buoyancy(q.copy()))[:3]) @ self.up)
            self._submerged = max(weight, 0.0)
        return self._submerged

    @property
    def cost(self) -> float:
        """Mean seconds per solve so far."""
        return self.seconds / self.solves if self.solves else math.nan

    def describe(self) -> dict[str, Any]:
        """JSON-ready: gains, rate, the measured cost per solve and the worst residual."""
        return {"layer": str(BodyLayer.QP), "gains": self.gains.describe(), "mu": self.mu,
                "facets": self.facets, "every": self.every, "min_share": self.min_share,
                "solves": self.solves, "seconds_per_solve": self.cost,
                "residual_force_max": self.residual_max}


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
