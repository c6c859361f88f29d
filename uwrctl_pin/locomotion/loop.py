"""The whole robot's closed loop: one controller per leg on one floating-base plant.

``simulate_robot`` runs a walk (a plan with one joint reference per leg) on a
:class:`~uwrctl_pin.plants.robot_plant.RobotPlant` under one controller per leg, each on its
own fixed-base :class:`~uwrctl_pin.legs.leg.Leg` (``robot.leg(name)``, the model (1) of
Sect. 2), with its own envelope a(t), gains and faults. Each control tick, for every leg:
its reference ``q_d, v_d, a_d`` at t, exactly one ``update`` of its controller on the leg's
measured joints, then the planned stance feed-forward (optional), the effort limits, the
faults (2) ``rho(t) tau + tau_b(t)`` and locked joints; then one plant step (RK4 with the
water and the terrain's contacts). What each fixed-base model misses (the body's motion, the
water, the ground, the other legs) is what each leg's IT2FNN (4)-(8) and switching gain
learn, and what the feed-forward of the plan removes in part.

The run stops at the first envelope a PPTSMC leaves (its barrier (10) is undefined there;
the leg and time are recorded), at a non-finite state, or at the end. Controllers that do
not need the envelope (ASMC, AFTSMC, the computed-torque PD) run on and their envelope is
measured: ``RobotRun.kept`` says whether every |e_i| < a_i(t) at every tick.

This loop is the reference implementation. When every part has a compiled form the same
ticks run in :mod:`~uwrctl_pin.sim.robot_engine` instead (``engine="auto"``, the
default; ``"compiled"`` names a part without one, ``"python"`` runs this loop): the same
stages in the same order on the same arrays, bit for bit the same run where the
controllers' model terms are the same (tests/test_robot_engine.py).
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from ..adapters.walk import StanceSchedule
from ..control.base import Controller, choice, is_real, require_instance
from ..control.estimator_kernels import model_input
from ..control.estimators import Estimator
from ..control.sensors import SensorModel
from ..exceptions import (
    BoundViolationError,
    EngineUnavailableError,
    ParameterError,
    SimulationError,
)
from ..limits import MAX_PLANT_STEPS, check_robot_run, check_run_size, check_run_ticks
from ..plants.robot_plant import RobotPlant
from ..robot.robot import Robot
from ..sim.actuators import ActuatorModel
from ..sim.engine import Engine, as_engine
from ..sim.faults import ActuatorFault, FaultModel
from ..sim.hardware import LoopHardware
from ..sim.imu import BodyReading, ImuModel
from ..sim.references import Reference
from ..sim.robot_engine import compiled_robot, run_robot_ticks

__all__ = ["Feedforward", "LockedJoint", "RobotPlan", "RobotRun", "leg_fault",
           "simulate_robot", "StopReason", "IntegralHold", "integral_holds", "StanceIntegral"]


class StanceIntegral(enum.StrEnum):
    """What an integral-law leg's s_I (33) does while its foot is planned on the ground."""

    HOLD = "hold"  # held (simulate_robot's integral_hold): the walking default
    INTEGRATE = "integrate"  # the paper's (33) throughout


class Feedforward(enum.StrEnum):
    """What is added to each leg's controller output."""

    NONE = "none"
    #: The plan's static stance torques (the weight shared by the stance feet, the water's
    #: buoyancy): :meth:`RobotPlan.feedforward_into`.
    PLANNED = "planned"


class StopReason(enum.StrEnum):
    """Why a run ended."""

    END = "end"
    ENVELOPE = "envelope"
    DIVERGED = "diverged"


class RobotPlan(Protocol):
    """What the loop needs of a walk plan (:class:`~uwrctl_pin.locomotion.plan.WalkPlan`)."""

    @property
    def legs(self) -> tuple[str, ...]:
        """The legs, in the plan's order."""

    @property
    def references(self) -> Mapping[str, Reference]:
        """One joint reference per leg (its fixed-base Leg's joint order)."""

    def stance(self, t: float) -> np.ndarray:
        """Planned stance of each leg at t (n_legs,) bool."""

    def feedforward_into(self, t: float, out: np.ndarray) -> None:
        """Planned joint torques at t into ``out`` (robot joint order)."""

    def body_pose(self, t: float) -> np.ndarray:
        """Planned body pose at t: position, quaternion (x, y, z, w)."""

    def commanded_displacement(self, t: float) -> np.ndarray:
        """Planned (x, y, yaw) displacement of the body from t = 0."""

    def initial_configuration(self) -> np.ndarray:
        """Where the run starts (nq,)."""


@dataclass(frozen=True)
class LockedJoint:
    """A joint whose brake locks it from ``onset`` on: its actuator's torque is lost.

    The brake holds the joint where it was at the onset with a stiff, critically damped
    spring applied each tick, ``tau = -k (q - q_lock) - d qd``, capped at ``torque_limit``
    (a brake slips beyond what it can hold). Default gains come from the joint's inertia I
    at the onset (the leg's M_jj): ``d = I / (2 dt)``, ``k = d^2 / (4 I)`` (a discrete
    natural frequency of a quarter of the tick rate, inside RK4's stable range), so the
    lock is as stiff as the control rate allows.

    Attributes:
        joint: The joint's name (in the robot's joints).
        onset: When the joint locks [s].
        torque_limit: The most the brake holds [N m]; default twice the joint's effort
            limit (or unlimited when the joint has none).
    """

    joint: str
    onset: float
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.joint, str):
            raise ParameterError(f"a locked joint is named by a string, got {self.joint!r:.40}")
        if not (isinstance(self.onset, int | float) and math.isfinite(self.onset)
                and self.onset >= 0):
            raise ParameterError(f"locked joint '{self.joint}': onset must be a finite "
                                 f"time >= 0 s, got {self.onset!r}")
        if self.torque_limit is not None and not (is_real(self.torque_limit)
                                                  and self.torque_limit > 0):
            raise ParameterError(f"locked joint '{self.joint}': torque_limit must be > 0, "
                                 f"got {self.torque_limit!r}")


@dataclass(frozen=True)
class IntegralHold:
    """An integral-law leg whose s_I holds while its foot is planned on the ground.

    Attributes:
        leg: Its index in the plan's legs; ``name``: its name.
        controller: Its controller (``hold_integral``,
            :class:`~uwrctl_pin.control.integral.IntegralPPTSMC`).
        stance: Its :class:`~uwrctl_pin.adapters.walk.StanceSchedule` (the plan's swings
            ``[liftoff, touchdown)``; it integrates in them): the hosted walk's test.
    """

    leg: int
    name: str
    controller: Any
    stance: StanceSchedule


def integral_holds(plan: RobotPlan, controllers: Mapping[str, Controller]
                   ) -> list[IntegralHold]:
    """The holds of every integral-law leg of the plan (its swings from ``plan.schedule``).

    A plan without a schedule (a stand, :class:`~.hold.HoldPlan`) has every foot down:
    its integral laws hold s_I throughout.
    """
    return [IntegralHold(c, name, controllers[name], StanceSchedule(plan, name))
            for c, name in enumerate(plan.legs)
            if callable(getattr(controllers[name], "hold_integral", None))]


def leg_fault(robot: Robot, leg: str, onset: float, *, effectiveness: float = 1.0,
              bias: float | Sequence[float] = 0.0, ramp: float = 0.0,
              recovery: float | None = None, joints: Sequence[str] | None = None
              ) -> ActuatorFault:
    """An actuator fault (2) on one leg's joints (all of them, or ``joints`` of that leg)."""
    record = require_instance(robot, Robot, "robot", "crab_robot() or load_robot(urdf)"
                              ).robot_leg(leg)
    chosen = list(record.joints) if joints is None else list(joints)
    stray = [j for j in chosen if j not in record.joints]
    if stray:
        raise ParameterError(f"leg '{leg}' has no joint(s) {', '.join(stray)}; its joints: "
                             f"{', '.join(record.joints)}")
    # ActuatorFault checks the numbers (a bias that is not numbers is named there).
    value: Any = bias
    return ActuatorFault(joints=tuple(chosen), onset=onset, effectiveness=effectiveness,
                         bias=value, ramp=ramp, recovery=recovery)


@dataclass
class RobotRun:
    """The record of one walk, sampled every ``log_every`` ticks.

    Joint arrays are in the robot's joint order (``robot.joint_names``), foot arrays in
    ``legs`` order. Row k holds the state at ``t[k]`` and the torques commanded from it.

    Attributes:
        robot: The robot.
        legs: Leg names.
        dt: Control period [s].
        t: Sample times (n,) [s].
        q, v: Floating configuration (n, nq) and velocity (n, nv) (pinocchio's conventions).
        tau_command: Controllers' torque plus the feed-forward, after the effort limits.
        control_torque: ``tau_command`` at every control tick (ticks, nj), not thinned by
            the log: what an actuator is asked to follow, for the actuator metrics
            (:func:`~uwrctl_pin.locomotion.metrics.actuator_metrics`).
        delivered_torque: With drives or a delay (``sensors``, ``actuators``): what they
            deliver at every control tick (ticks, nj), before the faults; else None.
        tau: Torque reaching the joints (faults, locks) (n, nj) [N m].
        q_d, v_d: Joint references (n, nj).
        error: q_joint - q_d (n, nj).
        bound: Envelope a_i(t) of each joint's controller (n, nj).
        foot_force: World contact force on each foot (n, n_legs, 3) [N].
        foot_position: World position of each foot frame (n, n_legs, 3) [m].
        stance: Planned stance (n, n_legs).
        body_plan: Planned body pose (n, 7): position, quaternion (x, y, z, w).
        commanded: Planned (x, y, yaw) displacement of the body from t = 0 (n, 3).
        margin: Per leg, min over every tick of min_i (1 - |e_i| / a_i(t)) (not sampled).
        stop: Why the run ended; ``ended_at``: when [s]; ``stopped_leg``: the leg that left
            its envelope (PPTSMC) or whose controller's torque came out non-finite (a
            diverged run, e.g. kappa = 1e308), or None.
        events: Human-readable events (fault onsets, locks, the stop).
        info: Controllers, plan, plant, timing.
    """

    robot: Robot
    legs: tuple[str, ...]
    dt: float
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_command: np.ndarray
    tau: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    error: np.ndarray
    bound: np.ndarray
    foot_force: np.ndarray
    foot_position: np.ndarray
    stance: np.ndarray
    body_plan: np.ndarray
    commanded: np.ndarray
    margin: dict[str, float]
    stop: StopReason
    ended_at: float
    stopped_leg: str | None = None
    events: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    control_torque: np.ndarray | None = None
    delivered_torque: np.ndarray | None = None

    @property
    def kept(self) -> bool:
        """Every leg kept its envelope at every tick, to the end of the run."""
        return self.stop == StopReason.END and all(m > 0 for m in self.margin.values())

    @property
    def joint_velocity(self) -> np.ndarray:
        """Joint rates (n, nj) (v after the base's six)."""
        return self.v[:, 6:]


def _brake_gains(robot: Robot, lock: LockedJoint, q: np.ndarray, dt: float
                 ) -> tuple[int, float, float, float]:
    names = robot.joint_names
    if lock.joint not in names:
        raise ParameterError(f"locked joint '{lock.joint}' is not a joint of robot "
                             f"'{robot.name}'; joints: {', '.join(names)}")
    j = names.index(lock.joint)
    M = pin.crba(robot.model, robot.model.createData(), q)
    inertia = float(M[6 + j, 6 + j])
    d = inertia / (2.0 * dt)
    k = d * d / (4.0 * inertia)
    limit = lock.torque_limit
    if limit is None:
        effort = float(robot.effort_limits()[j])
        limit = 2.0 * effort if math.isfinite(effort) else math.inf
    return j, k, d, limit


#: What simulate_robot reads of a plan (the RobotPlan protocol).
_PLAN_PARTS = ("legs", "references", "stance", "feedforward_into", "body_pose",
               "commanded_displacement", "initial_configuration")


def _check_parts(robot: object, plan: object, controllers: object, plant: object,
                 duration: object, faults: object, locks: object, landing: object,
                 progress: object) -> None:
    """Each argument of :func:`simulate_robot` of the wrong kind, named before any use."""
    require_instance(robot, Robot, "robot", "crab_robot() or load_robot(urdf)")
    missing = [part for part in _PLAN_PARTS if not hasattr(plan, part)]
    if missing:
        raise ParameterError(f"plan must be a walk plan (plan_walk(...) or HoldPlan(...)), "
                             f"got {type(plan).__name__} {plan!r:.40} (no "
                             f"{', '.join(missing)})")
    require_instance(controllers, Mapping, "controllers",
                     "a mapping leg -> controller built on robot.leg(leg)")
    for name, controller in controllers.items():  # type: ignore[attr-defined]
        require_instance(controller, Controller, f"controller of leg {name!r}",
                         "e.g. NonsingularPPTSMC(robot.leg(leg))")
    require_instance(plant, RobotPlant, "plant", "RobotPlant.from_robot(robot, ...)")
    for label, items, kind, how in (("faults", faults, ActuatorFault, "leg_fault(...)"),
                                    ("locks", locks, LockedJoint, "LockedJoint(joint, t)")):
        if isinstance(items, str) or not isinstance(items, Sequence):
            raise ParameterError(f"{label} must be a list of {kind.__name__} ({how}), got "
                                 f"{items!r:.60}")
        for k, item in enumerate(items):
            require_instance(item, kind, f"{label}[{k}]", how)
    if landing is not None and not (hasattr(landing, "update") and hasattr(landing, "apply")):
        raise ParameterError(f"landing must be a LandingCorrection or None, got "
                             f"{type(landing).__name__} {landing!r:.40}")
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress must be a callable of the time, got {progress!r:.40}")
    length = getattr(plan, "duration", None)
    if is_real(duration) and is_real(length) and duration > length * (1.0 + 1e-9):  # type: ignore[operator]
        raise ParameterError(f"duration {duration:.6g} s is longer than the plan's "
                             f"{length:.6g} s (plan_walk(..., duration)); the references "
                             f"end there: plan the walk as long as the run")


def simulate_robot(robot: Robot, plan: RobotPlan, controllers: Mapping[str, Controller],
                   plant: RobotPlant, duration: float, *, dt: float = 1e-3,
                   faults: Sequence[ActuatorFault] = (), locks: Sequence[LockedJoint] = (),
                   feedforward: Feedforward | str = Feedforward.PLANNED, log_every: int = 10,
                   q0: np.ndarray | None = None, landing: Any = None,
                   progress: Callable[[float], None] | None = None,
                   engine: Engine | str = Engine.AUTO, body: Any = None,
                   sensors: SensorModel | None = None, estimator: Estimator | None = None,
                   actuators: ActuatorModel | None = None,
                   imu: ImuModel | None = None, integral_hold: bool = False) -> RobotRun:
    """Walk the robot: one controller update per leg per tick, one plant step per tick.

    Args:
        robot: The robot (its legs, joint order, effort limits).
        plan: The walk (one joint reference per leg, stance, feed-forward, body plan).
        controllers: One controller per leg of the plan, each built on that leg's
            fixed-base ``robot.leg(name)`` (the same law on every leg, or mixed).
        plant: The whole-robot plant (its actuated joints in the robot's joint order).
        duration: Simulated time [s].
        dt: Control period [s] (the plant steps once per tick).
        faults: Actuator faults (2) on robot joints (:func:`leg_fault` builds one per leg).
        locks: Joints that lock at a time (:class:`LockedJoint`).
        feedforward: Add the plan's stance torques to each controller's output.
        log_every: Log one row every this many ticks (the envelope is checked every tick).
        q0: Initial configuration; default the plan's (``plan.initial_configuration()``),
            started at rest.
        landing: An online landing correction (:class:`~.landing.LandingCorrection`):
            each tick, after the references and before the laws, the references move to
            the heights where the drifted body puts the feet, and where the feet's contacts
            of the last step tell an early or a late touchdown (logged so: q_d,
            body_plan).
        progress: Called with the simulated time now and then (a progress bar).
        engine: Which engine runs the ticks (:class:`~uwrctl_pin.sim.engine.Engine` or its
            name): "auto" (the default) the compiled one
            (:mod:`~uwrctl_pin.sim.robot_engine`: the same stages, logs, events and
            margins) when every part has a compiled form, else this loop; "compiled" (an
            ``EngineUnavailableError`` naming the first part without one); "python".
            Recorded in ``run.info["engine"]``.
        body: A body layer (:class:`~.body_control.BodyController`): each tick its
            ``feedforward_into(t, q, v, out)`` from the plant's state replaces the plan's
            feed-forward (the contact-force QP's ``-J^T f``); needs ``feedforward =
            "planned"``. The compiled loop solves it (``solve_into``) on the ticks ``0,
            every, ...`` and holds it in between: the Python loop's run.
            Its description and measured cost per tick are in ``run.info["body"]``.
        sensors, estimator, actuators: The hardware between the legs' controllers and
            the plant (:class:`~uwrctl_pin.sim.hardware.LoopHardware` on all the robot's
            joints, docs/hardware-robot.md): each tick the sensors measure the plant's
            joints, the estimator turns the measurement into the (q, qd) each leg's
            controller is given (its slice), the command (laws plus feed-forward, after
            the effort limits) passes the delay line and the drives, and the faults act on
            what the drives deliver. A model-based estimator is fed each leg's nominal
            acceleration M^-1 (tau_delivered - tau_ff - (C qd + g)) at the estimate: the
            feed-forward tau_ff stands for what the fixed-base leg does not see (the
            ground's and the water's forces it balances). The log keeps the plant's true
            state and the margins are the true error's; ``tau_command`` is the command,
            ``delivered_torque`` what the drives deliver. None of them: the run of before,
            bit for bit.
        imu: The body's IMU (:class:`~uwrctl_pin.sim.imu.ImuModel`), read by the body
            layer in place of the plant's floating base. With the hardware the body layer
            also reads the joints' estimate (of the tick before: it is solved before the
            tick's measurement). Needs ``body``.
        integral_hold: Hold each integral-law leg's s_I (33) while its foot is planned on
            the ground, outside its swings (:func:`integral_holds`,
            :meth:`~uwrctl_pin.control.integral.IntegralPPTSMC.hold_integral`): the
            integrators of legs in a closed chain wind their torques up against each
            other. False: the paper's law throughout.

    Raises:
        ParameterError: A leg without a controller or a controller on no leg, a controller
            whose leg has another number of joints, a plant whose joints are not the
            robot's, bad numbers (named), an argument of the wrong kind, a duration longer
            than the plan's.
    """
    _check_parts(robot, plan, controllers, plant, duration, faults, locks, landing, progress)
    feedforward = choice("feedforward", feedforward, Feedforward)
    legs = tuple(plan.legs)
    if set(controllers) != set(legs):
        raise ParameterError(f"one controller per leg: the plan's legs are {', '.join(legs)},"
                             f" controllers were given for {', '.join(controllers) or 'none'}")
    if tuple(plant.joint_names) != tuple(robot.joint_names):
        raise ParameterError("the plant's actuated joints must be the robot's joints in its "
                             "order (RobotPlant.from_robot(robot, ...))")
    for name in legs:
        if controllers[name].p != len(robot.robot_leg(name).joints):
            raise ParameterError(f"controller of leg '{name}' has {controllers[name].p} "
                                 f"joints; the leg has {len(robot.robot_leg(name).joints)}")
    if not (isinstance(dt, float | int) and math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt must be a positive number of seconds, got {dt!r}")
    if not (isinstance(duration, float | int) and math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be a positive number of seconds, got "
                             f"{duration!r}")
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        raise ParameterError(f"log_every must be an integer >= 1, got {log_every!r}")
    engine = as_engine(engine)
    if body is not None:
        if not callable(getattr(body, "feedforward_into", None)):
            raise ParameterError(f"body must be a body layer (BodyController), got "
                                 f"{type(body).__name__} {body!r:.40}")
        if Feedforward(feedforward) is not Feedforward.PLANNED:
            raise ParameterError("a body layer replaces the planned feed-forward: it needs "
                                 "feedforward = 'planned', got 'none'")
    if imu is not None and not isinstance(imu, ImuModel):
        raise ParameterError(f"imu must be an ImuModel (uwrctl_pin.sim.imu), got "
                             f"{type(imu).__name__}")
    if imu is not None and body is None:
        raise ParameterError("imu: the IMU is read by the body layer; give body= (a "
                             "BodyController) or no imu")
    # dt >= duration ran one tick (or none: an empty run); fewer than MIN_RUN_TICKS refused.
    tick_count = check_run_ticks(duration, dt)  # may be inf (1e300 / 1e-300): refused below
    if not tick_count * plant.substeps <= MAX_PLANT_STEPS:
        raise ParameterError(f"a walk of {duration:.4g} s at dt = {dt:.4g} s is "
                             f"{tick_count:.3g} ticks x {plant.substeps} substeps, more than "
                             f"the limit {MAX_PLANT_STEPS:.0e}; shorten the duration or "
                             f"lengthen dt")
    # The work and memory estimated before anything is compiled or run (limits.py).
    check_robot_run(tick_count, plant.substeps, len(legs), len(robot.joint_names), robot.nq,
                    robot.nv, log_every)
    steps = int(round(tick_count))
    # The record holds about six numbers per joint per logged row (joints and feet).
    check_run_size(steps // log_every + 1, 6 * robot.nv, plant.substeps * log_every)
    mode = Feedforward(feedforward)
    slices = {name: robot.robot_leg(name).joint_slice for name in legs}
    nj, nq, nv, nl = len(robot.joint_names), robot.nq, robot.nv, len(legs)
    feet = [robot.legs[name].foot for name in legs]
    foot_ids = [robot.model.getFrameId(f) for f in feet]
    plant_feet = list(plant.feet)
    foot_rows = [plant_feet.index(f) for f in feet]

    q_start = plan.initial_configuration() if q0 is None else robot.check_configuration(q0)
    plant.reset(0.0, q_start, np.zeros(nv))
    q_d, v_d, a_d = np.zeros(nj), np.zeros(nj), np.zeros(nj)
    a_now, da_now = np.zeros(nj), np.zeros(nj)
    for name in legs:
        s = slices[name]
        plan.references[name].evaluate_into(0.0, q_d[s], v_d[s], a_d[s])
    # Continuous joints hold (cos, sin) in q: their angle is atan2(sin, cos), followed
    # tick to tick (unwrapped) from the one nearest the reference at t = 0.
    wraps = [(j, int(i)) for j, i in enumerate(plant.actuated_q)
             if robot.model.joints[robot.model.getJointId(robot.joint_names[j])].nq == 2]
    joints0 = plant.q[plant.actuated_q].copy()
    turned = np.zeros(len(wraps))
    for k, (j, i) in enumerate(wraps):
        angle = math.atan2(plant.q[i + 1], plant.q[i])
        turned[k] = joints0[j] = q_d[j] + math.remainder(angle - q_d[j], 2.0 * math.pi)
    hardware = None
    if sensors is not None or estimator is not None or actuators is not None:
        if wraps and body is not None:
            raise ParameterError("sensors, estimator or actuators with a body layer need "
                                 "one coordinate per joint (the robot has continuous joints)")
        known = robot.effort_limits()
        known[~(known > 0)] = np.inf  # a non-positive URDF effort reads as none
        hardware = LoopHardware(sensors, estimator, actuators, p=nj, dt=dt, steps=steps,
                                effort=known)
        q_start_hat, v_start_hat = hardware.reset(joints0, plant.joint_v.copy())
    for name in legs:
        s = slices[name]
        if hardware is None:
            controllers[name].reset(0.0, joints0[s], plant.joint_v[s], q_d[s], v_d[s])
        else:
            controllers[name].reset(0.0, q_start_hat[s].copy(), v_start_hat[s].copy(),
                                    q_d[s], v_d[s])
    reading = None
    if body is not None and (imu is not None or hardware is not None):
        reading = BodyReading(imu, steps, None if hardware is None else hardware.sensed)

    fault_model = FaultModel(list(faults), robot.joint_names)
    limits = robot.effort_limits()
    brakes: list[tuple[LockedJoint, int, float, float, float, float]] = []
    lock_pending = sorted(locks, key=lambda lock: lock.onset)

    rows = steps // log_every + 2
    log = {key: np.zeros((rows,) + shape) for key, shape in (
        ("t", ()), ("q", (nq,)), ("v", (nv,)), ("tau_command", (nj,)), ("tau", (nj,)),
        ("q_d", (nj,)), ("v_d", (nj,)), ("bound", (nj,)), ("foot_force", (nl, 3)),
        ("foot_position", (nl, 3)), ("stance", (nl,)), ("body_plan", (7,)),
        ("commanded", (3,)))}
    control = np.zeros((steps, nj))  # the command of every tick (actuator metrics)
    margin = {name: math.inf for name in legs}
    command = np.zeros(nj)
    feed = np.zeros(nj)
    applied = np.zeros(nj)
    events: list[str] = []
    for fault in faults:
        events.append(f"{fault.onset:g} s: fault on {', '.join(map(str, fault.joints or ()))}"
                      f" (effectiveness {fault.effectiveness:g}, bias {fault.bias})")
    data = robot.model.createData()
    stop, stopped_leg, ended = StopReason.END, None, steps * dt
    chunk = 1000
    rho_table = bias_table = np.zeros((0, nj))
    started = time.process_time()
    row = 0
    t = 0.0
    # Every per-leg view bound once: the tick touches no dict and slices nothing.
    q_meas, v_meas = np.zeros(nj), np.zeros(nj)
    q_index, v_index = plant.actuated_q, plant.actuated_v
    # the controllers read the estimate with hardware, the plant's joints without
    q_seen, v_seen = (q_meas, v_meas) if hardware is None else hardware.sensed
    ticks = [(name, plan.references[name].evaluate_into,
              controllers[name].performance.evaluate_into, controllers[name].update,
              q_seen[s], v_seen[s], q_d[s], v_d[s], a_d[s], a_now[s], da_now[s], command[s])
             for name, s in slices.items()]
    known_torque = np.zeros(nj)
    fed = [] if hardware is None or not hardware.uses_model else [
        (slices[name].start, getattr(controllers[name], "model_terms", None)
         or controllers[name].leg.mass_and_bias, q_seen[slices[name]], v_seen[slices[name]],
         known_torque[slices[name]], np.zeros((len(q_seen[slices[name]]),) * 2),
         np.zeros((2, len(q_seen[slices[name]])))) for name in legs]
    starts = np.array([slices[name].start for name in legs], dtype=np.intp)
    worst = np.zeros(nl)
    gap = np.zeros(nj)
    compiled = None
    planned = mode == Feedforward.PLANNED and body is None
    if not isinstance(integral_hold, bool):
        raise ParameterError(f"integral_hold must be True or False, got {integral_hold!r:.40}")
    holds = integral_holds(plan, controllers) if integral_hold else []
    if engine is not Engine.PYTHON:
        form = compiled_robot(robot, plan, controllers, plant, feedforward=planned,
                              landing=landing, hardware=hardware, holds=holds)
        if isinstance(form, EngineUnavailableError):
            if engine is Engine.COMPILED:
                raise form
        else:
            compiled = form
    if compiled is not None:
        leg_margin = np.full(nl, math.inf)

        def on_lock(lock: LockedJoint, t: float) -> tuple[tuple[float, ...], str]:
            j, kb, db, cap = _brake_gains(robot, lock, plant.q, dt)
            q_lock = float(plant.q[q_index[j]])
            return (j, kb, db, cap, q_lock), _lock_event(t, lock, q_lock)

        outcome = run_robot_ticks(
            compiled, steps=steps, dt=dt, log_every=log_every,
            feedforward=planned, limits=limits, faults=fault_model,
            locks=lock_pending, on_lock=on_lock,
            signals={"q_d": q_d, "v_d": v_d, "a_d": a_d, "a_now": a_now, "da_now": da_now,
                     "command": command, "feed": feed, "applied": applied},
            margin=leg_margin, foot_rows=np.array(foot_rows, dtype=np.int64), log=log,
            control=control, body=body, hardware=hardware, reading=reading,
            progress=progress)
        t, row = outcome.t, outcome.rows
        events += outcome.locks
        for c, name in enumerate(legs):
            margin[name] = float(leg_margin[c])
        for k in range(row):  # the logged rows' feet, as _log_row finds them
            pin.framesForwardKinematics(robot.model, data, log["q"][k])
            for c, frame in enumerate(foot_ids):
                log["foot_position"][k, c] = data.oMf[frame].translation
        if outcome.diverged:
            stop, ended = StopReason.DIVERGED, t
            events.append(_diverged_event(t))
        elif outcome.stopped is not None and not isinstance(outcome.failure,
                                                            BoundViolationError):
            name = legs[outcome.stopped]  # a non-finite torque: the run diverged
            stop, stopped_leg, ended = StopReason.DIVERGED, name, t
            events.append(_controller_diverged_event(t, name, outcome.failure))
        elif outcome.stopped is not None:
            name = legs[outcome.stopped]
            stop, stopped_leg, ended = StopReason.ENVELOPE, name, t
            margin[name] = min(margin[name], 0.0)
            events.append(_envelope_event(t, name, outcome.failure))
    else:
        for n in range(steps):
            t = n * dt
            if n % chunk == 0:
                rho_table, bias_table = fault_model.tabulate(
                    np.arange(n, min(n + chunk, steps)) * dt)
            np.take(plant.q, q_index, out=q_meas)
            for k, (j, i) in enumerate(wraps):  # a continuous joint's angle, unwrapped
                angle = math.atan2(plant.q[i + 1], plant.q[i])
                turned[k] += math.remainder(angle - turned[k], 2.0 * math.pi)
                q_meas[j] = turned[k]
            np.take(plant.v, v_index, out=v_meas)
            for _name, ref, _perf, _update, _qm, _vm, qd, vd, ad, _a, _da, _out in ticks:
                ref(t, qd, vd, ad)
            if landing is not None:
                landing.update(t, plant.q, plant.contact_rows()[foot_rows])
                landing.apply(q_d, v_d, a_d, t)
            if reading is not None:  # before the tick's measurement (the compiled loop's)
                q_body, v_body = reading.read(n, plant.q, plant.v)
            if hardware is not None and n:
                hardware.sense(n, q_meas, v_meas)
            for hold in holds:
                hold.controller.hold_integral(hold.stance(t))
            try:
                for name, _ref, perf, update, qm, vm, qd, vd, ad, a, da, out in ticks:  # noqa: B007
                    perf(t, a, da)
                    update(t, qm, vm, qd, vd, ad, dt, out)
            except BoundViolationError as exc:
                stop, stopped_leg, ended = StopReason.ENVELOPE, name, t
                margin[name] = min(margin[name], 0.0)
                events.append(_envelope_event(t, name, exc))
                break
            except SimulationError as exc:  # a non-finite torque: diverged, a result
                stop, stopped_leg, ended = StopReason.DIVERGED, name, t
                events.append(_controller_diverged_event(t, name, exc))
                break
            np.subtract(q_meas, q_d, out=gap)
            np.abs(gap, out=gap)
            gap /= a_now
            np.maximum.reduceat(gap, starts, out=worst)
            for c, name in enumerate(legs):
                if 1.0 - worst[c] < margin[name]:
                    margin[name] = 1.0 - float(worst[c])
            if body is not None:
                if reading is not None:
                    body.feedforward_into(t, q_body, v_body, feed)
                else:
                    body.feedforward_into(t, plant.q, plant.v, feed)
                command += feed
            elif mode == Feedforward.PLANNED:
                plan.feedforward_into(t, feed)
                command += feed
            np.clip(command, -limits, limits, out=command)
            control[n] = command
            k = n % chunk
            delivered = command
            if hardware is not None:
                delivered, _ = hardware.deliver(n, command)
                if fed:
                    np.subtract(delivered, feed, out=known_torque)
                    for first, terms, qh, vh, known_leg, scratch, rhs in fed:
                        M, b = terms(qh, vh)
                        model_input(hardware.estimator.params, hardware.estimator.state,
                                    first, M, b, known_leg, scratch, rhs)
            np.multiply(rho_table[k], delivered, out=applied)
            applied += bias_table[k]
            while lock_pending and t >= lock_pending[0].onset - 1e-9:
                lock = lock_pending.pop(0)
                j, kb, db, cap = _brake_gains(robot, lock, plant.q, dt)
                brakes.append((lock, j, kb, db, cap, float(q_meas[j])))
                events.append(_lock_event(t, lock, float(q_meas[j])))
            for _lock, j, kb, db, cap, q_lock in brakes:
                applied[j] = min(cap, max(-cap, -kb * (q_meas[j] - q_lock) - db * v_meas[j]))
            if n % log_every == 0:
                _log_row(log, row, t, plant, plan, command, applied, q_d, v_d, a_now, data,
                         robot, foot_ids, foot_rows, landing)
                row += 1
                if progress is not None and row % 100 == 0:
                    progress(t)
            if not plant.step(t, applied, dt):
                stop, ended = StopReason.DIVERGED, t
                events.append(_diverged_event(t))
                break
        else:
            t = steps * dt
    # The state where the run ended (its last torques), unless that row is logged already.
    finite = bool(np.all(np.isfinite(plant.q)) and np.all(np.isfinite(plant.v)))
    if finite and (row == 0 or log["t"][row - 1] < t - 0.5 * dt):
        for name in legs:
            s = slices[name]
            plan.references[name].evaluate_into(t, q_d[s], v_d[s], a_d[s])
            controllers[name].performance.evaluate_into(t, a_now[s], da_now[s])
        if landing is not None:
            landing.update(t, plant.q, plant.contact_rows()[foot_rows])
            landing.apply(q_d, v_d, a_d, t)
        _log_row(log, row, t, plant, plan, command, applied, q_d, v_d, a_now, data,
                 robot, foot_ids, foot_rows, landing)
        row += 1
    cpu = time.process_time() - started
    if row == 0:
        raise SimulationError("the run stopped before its first sample")
    cut = {key: value[:row] for key, value in log.items()}
    _plan_rows(plan, cut)
    info = {"controllers": {name: type(controllers[name]).__name__ for name in legs},
            "feedforward": str(mode), "dt": dt, "duration": duration,
            "log_every": log_every, "cpu_seconds": cpu,
            "engine": str(Engine.PYTHON if compiled is None else Engine.COMPILED),
            "real_time_factor": (ended / cpu) if cpu > 0 else math.inf,
            "plant": plant.describe()}
    if holds:
        info["integral_hold"] = [hold.name for hold in holds]
    if body is not None:
        info["body"] = body.describe()
    if hardware is not None:
        info["hardware"] = hardware.describe()
    if imu is not None:
        info["imu"] = imu.describe()
    joints = cut["q"][:, 7:] if nq == nv + 1 else None
    if joints is None:  # continuous joints: read each leg's coordinates
        joints = np.array([[c for name in legs for c in robot.leg_coordinates(name, qk)]
                           for qk in cut["q"]]).reshape(row, nj)
    error = joints - cut["q_d"]
    for j, _i in wraps:  # an angle's error is the shortest turn to its reference
        error[:, j] = np.remainder(error[:, j] + math.pi, 2.0 * math.pi) - math.pi
    for hold in holds:  # the controllers left as the paper's law (a later run's own choice)
        hold.controller.hold_integral(False)
    return RobotRun(robot=robot, legs=legs, dt=dt, t=cut["t"], q=cut["q"], v=cut["v"],
                    tau_command=cut["tau_command"], tau=cut["tau"], q_d=cut["q_d"],
                    v_d=cut["v_d"], error=error, bound=cut["bound"],
                    foot_force=cut["foot_force"], foot_position=cut["foot_position"],
                    stance=cut["stance"].astype(bool), body_plan=cut["body_plan"],
                    commanded=cut["commanded"], margin=margin, stop=stop, ended_at=ended,
                    stopped_leg=stopped_leg, events=events, info=info,
                    control_torque=control[:min(int(round(ended / dt)), steps)],
                    delivered_torque=None if hardware is None else
                    np.nan_to_num(hardware.log[:min(int(round(ended / dt)), steps)], nan=0.0))


def _envelope_event(t: float, leg: str, exc: BaseException | None) -> str:
    return f"{t:.3f} s: leg {leg} left its envelope ({exc})"


def _controller_diverged_event(t: float, leg: str, exc: BaseException | None) -> str:
    return f"{t:.3f} s: the controller of leg {leg} diverged ({exc})"


def _lock_event(t: float, lock: LockedJoint, q_lock: float) -> str:
    return f"{t:.3f} s: joint {lock.joint} locked at {q_lock:.4f} rad"


def _diverged_event(t: float) -> str:
    return f"{t:.3f} s: the plant's state came out non-finite"


def _plan_rows(plan: RobotPlan, log: dict[str, np.ndarray]) -> None:
    """Fill the plan's columns of the logged rows (vectorised where the plan offers it)."""
    times = log["t"]
    offset = log["body_plan"][:, 2].copy()
    table = getattr(plan, "stance_table", None)
    poses = getattr(plan, "body_poses", None)
    log["stance"][:] = table(times) if table is not None else [plan.stance(t) for t in times]
    log["body_plan"][:] = poses(times) if poses is not None else [plan.body_pose(t)
                                                                   for t in times]
    log["body_plan"][:, 2] += offset
    commanded = getattr(plan, "commanded_displacements", None)
    log["commanded"][:] = commanded(times) if commanded is not None else [
        plan.commanded_displacement(float(t)) for t in times]


def _log_row(log: dict[str, np.ndarray], row: int, t: float, plant: RobotPlant,
             plan: RobotPlan, command: np.ndarray, applied: np.ndarray, q_d: np.ndarray,
             v_d: np.ndarray, bound: np.ndarray, data: pin.Data, robot: Robot,
             foot_ids: list[int], foot_rows: list[int], landing: Any = None) -> None:
    log["t"][row] = t
    log["q"][row] = plant.q
    log["v"][row] = plant.v
    log["tau_command"][row] = command
    log["tau"][row] = applied
    log["q_d"][row] = q_d
    log["v_d"][row] = v_d
    log["bound"][row] = bound
    log["foot_force"][row] = plant.contact_forces()[foot_rows]
    pin.framesForwardKinematics(robot.model, data, plant.q)
    for c, frame in enumerate(foot_ids):
        log["foot_position"][row, c] = data.oMf[frame].translation
    # The plan's own signals (stance, body pose, command) are functions of t: they are
    # evaluated for every row at once after the run (_plan_rows); the online part here.
    log["body_plan"][row, 2] = 0.0 if landing is None else landing.body_offset
