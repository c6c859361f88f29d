"""The metrics of a robot's walk, from the arrays a run logs (issue 24, item 4).

:func:`walk_metrics` takes the logged arrays of a whole-robot run as keywords (the names of
the lead's ``RobotRun``: ``t``, ``q``, ``v``, ``tau``, ``foot_force``, ``foot_position``,
``stance``, ``body_plan``, ``commanded``, ``error``, ``bound``) and a
:class:`~uwrctl_pin.robot.Robot`, never the run's type, and returns a frozen
:class:`WalkMetrics` (``as_dict()`` is JSON-ready). Every array but ``t`` and ``q`` is
optional: a metric whose inputs are missing is None.

Conventions (Pinocchio's, ``uwrctl_pin.robot``): ``q = [x, y, z, qx, qy, qz, qw, joints]``
with the body's orientation a unit quaternion stored (x, y, z, w); ``v = [v_body,
omega_body, joint rates]``; world z up. The commanded displacement ``commanded[:, :2]`` is
the planned body (x, y) from t = 0 in the world frame and ``commanded[:, 2]`` its planned
yaw change [rad] (``WalkPlan.commanded_displacement``). A foot is in contact when its normal
force exceeds ``contact_force`` [N]; the normal force is the force along the ground normal
(world z unless ``ground_normal`` is given). The metrics are in SI units: m, s, rad, N, J.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..exceptions import ParameterError, ShapeError
from ..robot import Robot
from .clearance import ClearanceRun, LegClearance

#: numpy's trapezoid rule: ``trapezoid`` from numpy 2, ``trapz`` before (the floor is 1.24).
_trapezoid = np.trapezoid if hasattr(np, "trapezoid") else np.trapz  # type: ignore[attr-defined]

__all__ = ["LegWalkMetrics", "WalkMetrics", "body_rpy", "stance_phases", "walk_metrics",
           "actuator_metrics"]


@dataclass(frozen=True)
class LegWalkMetrics:
    """One leg's share of a walk.

    Attributes:
        leg: The leg's name.
        mean_normal_force: Mean normal force of the ground on the foot over the run [N].
        max_normal_force: Largest normal force [N].
        weight_share: ``mean_normal_force / (m g)``: the share of the robot's dry weight the
            leg carries on average (the legs' sum is below 1 in water, buoyancy carries the
            rest).
        load_share: ``mean_normal_force`` over the sum of every leg's: its share of the
            load the feet carry.
        stance_phases: Number of stance phases (runs of samples in planned stance AND in
            contact).
        slip_max: Largest slip of a stance phase [m]: the horizontal distance of the foot
            from where the phase began, at its largest in the phase, less its planned
            motion there (a sphere foot's planned roll; ``foot_target`` of :func:`walk_metrics`).
        slip_mean: Mean of the phases' slips [m].
        swing_contact_fraction: Fraction of the leg's planned swing samples with the foot
            touching.
        margin: ``min (1 - |e_j| / a_j)`` over the leg's joints and the run after the first
            tick (1: on the reference; <= 0: out of the envelope).
        envelope_kept: Whether ``|e_j| < a_j`` for every joint after the first tick.
    """

    leg: str
    mean_normal_force: float | None = None
    max_normal_force: float | None = None
    weight_share: float | None = None
    load_share: float | None = None
    stance_phases: int | None = None
    slip_max: float | None = None
    slip_mean: float | None = None
    swing_contact_fraction: float | None = None
    margin: float | None = None
    envelope_kept: bool | None = None


@dataclass(frozen=True)
class WalkMetrics:
    """The metrics of a walk (:func:`walk_metrics`). None: the inputs were not given.

    Attributes:
        duration: ``t[-1] - t[0]`` [s].
        commanded_distance: Length of the commanded displacement at the end [m].
        distance: Body displacement along the commanded direction at the end [m] (its
            horizontal displacement projected on the command).
        distance_ratio: ``distance / commanded_distance`` (None for a command in place).
        mean_speed: Net horizontal displacement of the body over the duration [m/s].
        lateral_drift: Body position error perpendicular to the command at the end [m],
            positive to the left of the command (``c x e`` with e the position minus the
            planned position: the command plus the plan's own offsets from it, a crawl's
            sway, when ``body_plan`` is given; the drifts below likewise).
        lateral_drift_max: Its largest magnitude over the run [m].
        position_drift: Horizontal distance between the body and its commanded position at
            the end [m] (defined for a command in place too).
        position_drift_max: Its largest value over the run [m].
        current_drift: The body's position error along the current's horizontal direction
            at the end [m], downstream positive (when a ``current`` was given).
        current_drift_max: Its largest (most downstream) value over the run [m].
        heading_drift: Yaw error at the end [rad]: the body's yaw change minus the
            commanded yaw change.
        heading_drift_max: Its largest magnitude over the run [rad].
        max_roll, max_pitch: Largest |roll| and |pitch| of the body [rad] (Pinocchio's rpy,
            ``R = Rz(yaw) Ry(pitch) Rx(roll)``).
        height_error_max: Largest |z - z_plan| of the body against the plan [m].
        height_error_rms: Its root mean square [m].
        slip_max: Largest stance-phase slip of any foot [m].
        slip_mean: Mean slip over every leg's stance phases [m].
        support_ratio: Mean sum of the feet's normal forces over ``m g`` (1 dry and still;
            the submerged weight fraction in water).
        swing_contact_fraction: Fraction of the samples with at least one foot in planned
            swing touching the ground.
        energy: ``integral sum_j |tau_j qdot_j| dt`` [J], the positive and the negative
            mechanical work of every joint (trapezoids on t).
        cost_of_transport: ``energy / (m g d)`` with m the robot's (dry) mass, g the
            magnitude of its gravity and d its net horizontal displacement (None for d = 0).
        margin: The smallest leg margin (:attr:`LegWalkMetrics.margin`).
        envelope_kept: Whether every leg kept its envelope.
        legs: Per leg (:class:`LegWalkMetrics`).
        clearance: The legs' clearance over the run, when a :class:`LegClearance` was given.
        actuators: What the actuators were asked, at the control rate, when the command of
            every tick was given (:func:`actuator_metrics`).
    """

    duration: float
    commanded_distance: float | None = None
    distance: float | None = None
    distance_ratio: float | None = None
    mean_speed: float | None = None
    lateral_drift: float | None = None
    lateral_drift_max: float | None = None
    position_drift: float | None = None
    position_drift_max: float | None = None
    current_drift: float | None = None
    current_drift_max: float | None = None
    heading_drift: float | None = None
    heading_drift_max: float | None = None
    max_roll: float | None = None
    max_pitch: float | None = None
    height_error_max: float | None = None
    height_error_rms: float | None = None
    slip_max: float | None = None
    slip_mean: float | None = None
    support_ratio: float | None = None
    swing_contact_fraction: float | None = None
    energy: float | None = None
    cost_of_transport: float | None = None
    margin: float | None = None
    envelope_kept: bool | None = None
    legs: tuple[LegWalkMetrics, ...] = ()
    clearance: ClearanceRun | None = field(default=None, repr=False)
    actuators: dict[str, Any] | None = None

    def leg(self, name: str) -> LegWalkMetrics:
        """The metrics of one leg by name."""
        for leg in self.legs:
            if leg.leg == name:
                return leg
        raise ParameterError(f"no leg '{name}' in these metrics; legs: "
                             f"{', '.join(m.leg for m in self.legs)}")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: every metric (non-finite numbers as None), the legs by name."""
        out = {k: _plain(v) for k, v in asdict(self).items()
               if k not in ("legs", "clearance", "actuators")}
        out["actuators"] = self.actuators
        out["legs"] = {m.leg: {k: _plain(v) for k, v in asdict(m).items() if k != "leg"}
                       for m in self.legs}
        if self.clearance is not None:
            out["clearance"] = self.clearance.as_dict()
        return out


def _plain(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


# ---------------------------------------------------------------------- helpers
def _array(x: ArrayLike | None, name: str, shape: tuple[int | None, ...],
           dtype: type = float) -> np.ndarray | None:
    """The array ``x`` of ``shape`` (None: any size), or None; a ShapeError naming it."""
    if x is None:
        return None
    return _required(x, name, shape, dtype)


def _required(x: ArrayLike, name: str, shape: tuple[int | None, ...],
              dtype: type = float) -> np.ndarray:
    """The array ``x`` of ``shape`` (None: any size); a ShapeError naming it."""
    try:
        a: np.ndarray = np.asarray(x, dtype=dtype)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a numeric array, got {type(x).__name__}") from None
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape,
                                                                            strict=True)):
        expected = "(" + ", ".join("?" if s is None else str(s) for s in shape) + ")"
        raise ShapeError(f"{name} must have shape {expected}, got {a.shape}")
    if dtype is float and not np.all(np.isfinite(a)):
        raise ShapeError(f"{name} holds NaN or inf (first at flat index "
                         f"{int(np.flatnonzero(~np.isfinite(a))[0])})")
    return a


def body_rpy(q: ArrayLike) -> np.ndarray:
    """Roll, pitch and yaw [rad] of the body at each configuration: (n, 3).

    From the quaternion ``q[:, 3:7]`` (x, y, z, w as Pinocchio stores it) through
    ``pin.rpy.matrixToRpy``; the yaw is unwrapped along the samples (continuous).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] < 7:
        raise ShapeError(f"q must have shape (n, nq >= 7), got {q.shape}")
    rpy = np.array([pin.rpy.matrixToRpy(pin.Quaternion(row[3:7] / np.linalg.norm(row[3:7]))
                                        .toRotationMatrix()) for row in q]).reshape(-1, 3)
    rpy[:, 2] = np.unwrap(rpy[:, 2])
    return rpy


def stance_phases(mask: ArrayLike) -> list[tuple[int, int]]:
    """The runs of True of a boolean series, as (first, last + 1) sample indices."""
    m = np.asarray(mask, dtype=bool).reshape(-1).astype(np.int8)
    edges = np.diff(np.concatenate([[0], m, [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return list(zip(starts.tolist(), stops.tolist(), strict=True))


def _slips(position: np.ndarray, mask: np.ndarray) -> list[float]:
    """Per phase of ``mask``: the largest horizontal distance from where the phase began.

    ``position`` the foot's, less its planned one where given.
    """
    out = []
    for a, b in stance_phases(mask):
        moved = position[a:b, :2] - position[a, :2]
        out.append(float(np.max(np.linalg.norm(moved, axis=1))))
    return out


def _normal_forces(force: np.ndarray, normal: np.ndarray | None) -> np.ndarray:
    if normal is None:
        return force[..., 2]
    unit = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
    return np.einsum("...i,...i->...", force, unit)


# ---------------------------------------------------------------------- the metrics
def walk_metrics(*, robot: Robot, t: ArrayLike, q: ArrayLike, v: ArrayLike | None = None,
                 tau: ArrayLike | None = None, joint_velocity: ArrayLike | None = None,
                 foot_force: ArrayLike | None = None, foot_position: ArrayLike | None = None,
                 stance: ArrayLike | None = None, body_plan: ArrayLike | None = None,
                 commanded: ArrayLike | None = None, error: ArrayLike | None = None,
                 bound: ArrayLike | None = None, legs: Sequence[str] | None = None,
                 contact_force: float = 1.0, ground_normal: ArrayLike | None = None,
                 clearance: LegClearance | None = None, clearance_every: int = 1,
                 current: ArrayLike | None = None, control_torque: ArrayLike | None = None,
                 control_dt: float | None = None,
                 foot_target: ArrayLike | None = None) -> WalkMetrics:
    """The metrics of a walk from its logged arrays (see :class:`WalkMetrics`).

    Args:
        robot: The robot (its mass, gravity, legs and joint order).
        t: Sample times [s] (n,), increasing.
        q: Configurations (n, nq).
        v: Velocities (n, nv); its joint part is the joint rates when ``joint_velocity``
            is not given.
        tau: Applied joint torques (n, nj) [N m] in the robot's joint order.
        joint_velocity: Joint rates (n, nj) [rad/s]; default ``v[:, 6:]``.
        foot_force: World force of the ground on each foot (n, n_legs, 3) [N].
        foot_position: World position of each foot frame (n, n_legs, 3) [m].
        foot_target: The plan's world position of each foot frame (n, n_legs, 3) [m]: a
            sphere foot's centre rolls in stance as planned
            (:func:`~uwrctl_pin.locomotion.plan.rolling_footholds`), so the slip is the
            foot's motion less the target's; None: less nothing (the foot held fixed).
        stance: Planned stance of each leg (n, n_legs) (bool).
        body_plan: Planned body pose (n, 7) (xyz + quaternion xyzw).
        commanded: Planned (x, y, yaw) displacement of the body from t = 0 (n, 3) [m, rad];
            default from ``body_plan``.
        error: Joint tracking errors ``q_j - q_d`` (n, nj) [rad].
        bound: Envelope a(t) of each joint (n, nj) [rad].
        legs: The legs' order of the per-leg arrays; default ``robot.leg_names``.
        contact_force: Normal force [N] above which a foot counts as touching.
        ground_normal: The ground's normal under each foot, (n_legs, 3) or (n, n_legs, 3);
            default world z.
        current: The water's current (world velocity, 3 or 2 components) [m/s]: the
            body's drift along it is measured (``current_drift``); None or zero: not.
        control_torque, control_dt: The command of every control tick (ticks, nj) and the
            control period [s]: the actuator metrics (:func:`actuator_metrics`).
        clearance: A :class:`LegClearance` to measure the legs' clearance along q.
        clearance_every: Stride of the clearance's samples.

    Raises:
        ShapeError: An array of the wrong shape or with NaN; the message names it.
        ParameterError: An unknown leg, a bad threshold.
    """
    if not isinstance(robot, Robot):
        raise ParameterError(f"walk_metrics needs a Robot, got {type(robot).__name__}")
    times = _required(t, "t", (None,))
    n = len(times)
    if n < 2 or np.any(np.diff(times) <= 0):
        raise ShapeError(f"t must hold at least 2 increasing times, got {n} samples")
    nj = len(robot.joint_names)
    configs = _required(q, "q", (n, robot.nq))
    legs = tuple(robot.leg_names if legs is None else legs)
    for name in legs:
        robot.robot_leg(name)
    k = len(legs)
    if not (isinstance(contact_force, int | float) and contact_force >= 0):
        raise ParameterError(f"contact_force must be >= 0 [N], got {contact_force!r}")
    v = _array(v, "v", (n, robot.nv))
    tau = _array(tau, "tau", (n, nj))
    qdot = _array(joint_velocity, "joint_velocity", (n, nj))
    if qdot is None and v is not None:
        qdot = v[:, 6:]
    force = _array(foot_force, "foot_force", (n, k, 3))
    feet = _array(foot_position, "foot_position", (n, k, 3))
    targets = _array(foot_target, "foot_target", (n, k, 3))
    slipping = feet if feet is None or targets is None else feet - targets
    planned = _array(stance, "stance", (n, k), dtype=bool)
    plan = _array(body_plan, "body_plan", (n, 7))
    command = _array(commanded, "commanded", (n, 3))
    error = _array(error, "error", (n, nj))
    bound = _array(bound, "bound", (n, nj))
    normal = None
    if ground_normal is not None:
        normal = np.asarray(ground_normal, dtype=float)
        if normal.shape not in ((k, 3), (n, k, 3)):
            raise ShapeError(f"ground_normal must have shape ({k}, 3) or ({n}, {k}, 3), got "
                             f"{normal.shape}")
    weight = robot.total_mass * float(np.linalg.norm(robot.gravity))
    out: dict[str, Any] = {"duration": float(times[-1] - times[0])}
    duration = out["duration"]

    # The body: displacement against the command, drift, attitude, height.
    rpy = body_rpy(configs)
    moved = configs[:, :2] - configs[0, :2]
    out["mean_speed"] = float(np.linalg.norm(moved[-1]) / duration)
    out["max_roll"] = float(np.max(np.abs(rpy[:, 0])))
    out["max_pitch"] = float(np.max(np.abs(rpy[:, 1])))
    if command is None and plan is not None:
        plan_yaw = body_rpy(plan)[:, 2]
        command = np.column_stack([plan[:, :2] - plan[0, :2], plan_yaw - plan_yaw[0]])
    if command is not None:
        c = command[:, :2] - command[0, :2]
        e = moved - c
        if plan is not None:
            # The drift is the body's error from its planned path: the command plus what
            # the plan adds to it on purpose (a crawl's sway: hyq's planned 12.8 cm to
            # the side was counted as drift). Without sway the offset is exactly zero
            # (the same arithmetic: BodyPath.planar).
            e = e - ((plan[:, :2] - plan[0, :2]) - c)
        length = float(np.linalg.norm(c[-1]))
        out["commanded_distance"] = length
        out["position_drift"] = float(np.linalg.norm(e[-1]))
        out["position_drift_max"] = float(np.max(np.linalg.norm(e, axis=1)))
        flow = None if current is None else np.asarray(current, dtype=float).reshape(-1)[:2]
        if flow is not None and np.all(np.isfinite(flow)) and np.linalg.norm(flow) > 1e-12:
            # The body's position error along the current's horizontal direction
            # (downstream > 0): what a current sweeps away, whatever the walk's direction.
            downstream = e @ (flow / np.linalg.norm(flow))
            out["current_drift"] = float(downstream[-1])
            out["current_drift_max"] = float(np.max(downstream))
        if length > 1e-9:
            u = c[-1] / length
            lateral = u[0] * e[:, 1] - u[1] * e[:, 0]
            out["distance"] = float(moved[-1] @ u)
            out["distance_ratio"] = out["distance"] / length
            out["lateral_drift"] = float(lateral[-1])
            out["lateral_drift_max"] = float(np.max(np.abs(lateral)))
        heading = (rpy[:, 2] - rpy[0, 2]) - (command[:, 2] - command[0, 2])
        out["heading_drift"] = float(heading[-1])
        out["heading_drift_max"] = float(np.max(np.abs(heading)))
    if plan is not None:
        dz = configs[:, 2] - plan[:, 2]
        out["height_error_max"] = float(np.max(np.abs(dz)))
        out["height_error_rms"] = float(np.sqrt(np.mean(dz ** 2)))

    # The joints: mechanical work and the envelopes.
    if tau is not None and qdot is not None:
        power = np.sum(np.abs(tau * qdot), axis=1)
        out["energy"] = float(_trapezoid(power, times))
        d = float(np.linalg.norm(moved[-1]))
        # undefined (None) without distance or without weight (zero gravity)
        out["cost_of_transport"] = out["energy"] / (weight * d) if d > 1e-9 and weight > 0 \
            else None
    per_leg: dict[str, dict[str, Any]] = {name: {} for name in legs}
    if error is not None and bound is not None:
        if np.any(bound[1:] <= 0):
            raise ShapeError("bound must be > 0 after the first tick (an envelope a(t))")
        ratio = 1.0 - np.abs(error[1:]) / bound[1:]  # after the first tick
        for name in legs:
            columns = robot.legs[name].joint_index
            margin = float(np.min(ratio[:, columns]))
            per_leg[name]["margin"] = margin
            per_leg[name]["envelope_kept"] = bool(margin > 0.0)
        out["margin"] = min(m["margin"] for m in per_leg.values())
        out["envelope_kept"] = all(m["envelope_kept"] for m in per_leg.values())

    # The feet: forces, contact, slip.
    if force is not None:
        fn = _normal_forces(force, normal)  # (n, k)
        touching = fn > contact_force
        means = fn.mean(axis=0)
        total = float(np.sum(means))
        out["support_ratio"] = total / weight
        for i, name in enumerate(legs):
            per_leg[name].update(mean_normal_force=float(means[i]),
                                 max_normal_force=float(np.max(fn[:, i])),
                                 weight_share=float(means[i]) / weight,
                                 load_share=float(means[i]) / total if total > 0 else None)
        if planned is not None:
            swing = ~planned
            out["swing_contact_fraction"] = float(np.mean(np.any(swing & touching, axis=1)))
            slips: list[float] = []
            for i, name in enumerate(legs):
                n_swing = int(np.sum(swing[:, i]))
                per_leg[name]["swing_contact_fraction"] = \
                    float(np.sum(swing[:, i] & touching[:, i]) / n_swing) if n_swing else 0.0
                if slipping is not None:
                    leg_slips = _slips(slipping[:, i], planned[:, i] & touching[:, i])
                    slips.extend(leg_slips)
                    per_leg[name].update(stance_phases=len(leg_slips),
                                         slip_max=max(leg_slips, default=0.0),
                                         slip_mean=float(np.mean(leg_slips)) if leg_slips
                                         else 0.0)
            if feet is not None:
                out["slip_max"] = max(slips, default=0.0)
                out["slip_mean"] = float(np.mean(slips)) if slips else 0.0

    if clearance is not None:
        if not isinstance(clearance, LegClearance):
            raise ParameterError(f"clearance must be a LegClearance, got "
                                 f"{type(clearance).__name__}")
        out["clearance"] = clearance.over_run(times, configs, every=clearance_every)
    if control_torque is not None:
        out["actuators"] = actuator_metrics(robot, control_torque, control_dt, legs=legs)
    out["legs"] = tuple(LegWalkMetrics(name, **values) for name, values in per_leg.items())
    return WalkMetrics(**out)


def actuator_metrics(robot: Robot, control_torque: ArrayLike, dt: float | None, *,
                     legs: Sequence[str] | None = None, width: float = 1.0,
                     skip: float = 1.0) -> dict[str, Any]:
    """What the actuators are asked to follow, at the control rate (issue 35, item 4).

    From the command of every control tick (``RobotRun.control_torque``, not the thinned
    log), per joint and per leg:

    * ``limit_ratio``: max |tau| over the joint's effort limit (the URDF's); ``saturated``:
      the share of ticks at the limit (within 1e-9 of it);
    * ``worst_window``: the worst sliding 1 s window of the torque's total variation
      [N m/s] (:func:`~uwrctl_pin.sim.metrics.worst_window_chattering`, after the first
      second, the leg runs' definition; a leg's sums its joints' ``|d tau|``, as a leg
      run's does);
    * ``max_rate``: the largest ``|tau_{k+1} - tau_k| / dt`` [N m/s].

    Returns:
        ``{"joints": {name: {...}}, "legs": {leg: {...}}, "worst_window_max",
        "worst_window_leg", "max_rate_max", "max_rate_joint", "limit_ratio_max",
        "limit_ratio_joint", "ticks", "dt"}``.

    Raises:
        ShapeError: ``control_torque`` is not (ticks, nj) or holds NaN.
        ParameterError: ``dt`` is not a positive time.
    """
    from ..sim.metrics import torque_rate, worst_window_chattering

    names = robot.joint_names
    tau = _required(control_torque, "control_torque", (None, len(names)))
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ParameterError(f"control_dt must be the control period [s] > 0, got {dt!r}")
    limits = np.asarray(robot.effort_limits(), dtype=float)
    legs = tuple(robot.leg_names if legs is None else legs)
    out: dict[str, Any] = {"ticks": int(tau.shape[0]), "dt": float(dt), "joints": {},
                           "legs": {}}
    if tau.shape[0] < 2:
        return out
    peak = np.max(np.abs(tau), axis=0)
    at_limit = np.abs(tau) >= limits * (1.0 - 1e-9)
    for j, name in enumerate(names):
        column = tau[:, j:j + 1]
        out["joints"][name] = {
            "max_abs": float(peak[j]), "limit": float(limits[j]),
            "limit_ratio": float(peak[j] / limits[j]) if limits[j] > 0 else None,
            "saturated": float(np.mean(at_limit[:, j])),
            "worst_window": worst_window_chattering(column, dt, width, skip),
            "max_rate": torque_rate(column, dt)["max"]}
    for leg in legs:
        columns = robot.legs[leg].joint_index
        block = tau[:, columns]
        out["legs"][leg] = {
            "worst_window": worst_window_chattering(block, dt, width, skip),
            "max_rate": torque_rate(block, dt)["max"],
            "limit_ratio": max((out["joints"][names[c]]["limit_ratio"] or 0.0)
                               for c in columns),
            "saturated": float(np.mean(np.any(at_limit[:, columns], axis=1)))}
    worst_leg = max(out["legs"], key=lambda k: out["legs"][k]["worst_window"])
    fastest = max(out["joints"], key=lambda k: out["joints"][k]["max_rate"])
    closest = max(out["joints"], key=lambda k: out["joints"][k]["limit_ratio"] or 0.0)
    out.update(worst_window_max=out["legs"][worst_leg]["worst_window"],
               worst_window_leg=worst_leg,
               max_rate_max=out["joints"][fastest]["max_rate"], max_rate_joint=fastest,
               limit_ratio_max=out["joints"][closest]["limit_ratio"],
               limit_ratio_joint=closest)
    return out
