"""The compiled engine of :func:`~uwrctl_pin.locomotion.loop.simulate_robot`.

The leg engine's construction (:mod:`uwrctl_pin.sim.engine`) on the whole robot: one
segment per leg, each with its controller's own tick kernel and the model tables of its own
fixed-base leg (:func:`~uwrctl_pin.sim.engine.controller_segment`), on the leg's slice of
the robot's joints, and the floating-base plant's compiled step
(:meth:`~uwrctl_pin.plants.robot_plant.RobotPlant.kernel_form`) on its own arrays. All the
ticks between two Python events run in one call of
:func:`~uwrctl_pin.sim.robot_engine_kernels.robot_ticks`; the events are the fault
tables' chunks (1 000 ticks, as the Python loop tabulates them), a joint's lock (its brake's
gains are found from the state at its onset), the progress reports and the landing
correction's two Python parts: at a leg's liftoff the landing height where the drifted body
puts the foot (the plan's body pose, the terrain map; the touchdowns the feet's contact
forces tell are compiled), and a leg's column J^+ e_z when due
(every 10 ms of an active offset: Pinocchio's frame Jacobian, numpy's solve), each by the
:class:`~uwrctl_pin.locomotion.landing.LandingCorrection`'s own method.

A run has a compiled form when every part has one: each leg's controller (a built-in class
itself), its envelope (the exponential bound (46)) and its reference (a walk's
:class:`~uwrctl_pin.locomotion.plan.WalkReference` or a
:class:`~uwrctl_pin.sim.references.ConstantReference`, neither subclassed), the plan's
feed-forward (``feedforward_form``: :class:`~uwrctl_pin.locomotion.plan.WalkPlan`,
:class:`~uwrctl_pin.locomotion.hold.HoldPlan`), the landing correction if any (a
:class:`~uwrctl_pin.locomotion.landing.LandingCorrection`, not subclassed), and
a :class:`~uwrctl_pin.plants.robot_plant.RobotPlant` (not subclassed, under a constant
current) whose joints are the robot's, one coordinate each, at ``q[7:]``, ``v[6:]``.
Faults (2) are tabulated (always compiled); locked joints are compiled.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.base import Controller
from ..exceptions import BoundViolationError, EngineUnavailableError, SimulationError
from ..limits import MAX_COMPILED_LEGS
from ..plants.robot_kernel import CONTACT_OUT_WIDTH
from ..plants.robot_plant import RobotPlant
from . import robot_engine_kernels as rek
from .engine import controller_segment, refusal
from .faults import FaultModel
from .references import Reference

__all__ = ["CompiledRobot", "compiled_robot", "RobotTicks", "run_robot_ticks", "lock_tick",
           "CHUNK"]

#: Ticks per fault table (the Python loop's chunk: the tables hold the same rows).
CHUNK = 1000


@dataclass
class CompiledRobot:
    """The compiled forms of a robot run's parts, ready for :func:`run_robot_ticks`.

    Attributes:
        segments: (legs, 3) int64: kind, first and end joint of each leg's controller.
        controllers: The controllers, in the plan's leg order.
        lists: The per-controller tuples of :func:`~uwrctl_pin.sim.engine.controller_segment`.
        ref_kind, ref_scalars, ref_times, ref_coeffs: Each leg's reference (see
            :func:`~.robot_engine_kernels.robot_ticks`).
        bounds: Per leg (3, p): b1, b2, b3 of the envelope (46).
        feed_times, feed_values: The plan's feed-forward table (unused when off).
        plant: The plant's arrays (:meth:`RobotPlant.kernel_form`).
        landing: The landing correction and its state
            (:meth:`~uwrctl_pin.locomotion.landing.LandingCorrection.kernel_form`), or None.
        holds: The integral laws' holds (``hold_on`` (legs,), ``hold_next`` (legs,), each
            leg's swings' liftoff and touchdown times;
            :func:`~uwrctl_pin.locomotion.loop.integral_holds`), or None (every leg's
            integrator runs).
    """

    segments: np.ndarray
    controllers: tuple[Controller, ...]
    lists: tuple[Any, ...]
    ref_kind: np.ndarray
    ref_scalars: np.ndarray
    ref_times: tuple[np.ndarray, ...]
    ref_coeffs: tuple[np.ndarray, ...]
    bounds: tuple[np.ndarray, ...]
    feed_times: np.ndarray
    feed_values: np.ndarray
    plant: dict[str, Any]
    landing: tuple[Any, dict[str, Any]] | None = None
    holds: tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...], tuple[np.ndarray, ...]] \
        | None = None


def _reference_form(reference: Reference, p: int
                    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray] | None:
    """(kind, (start, end, span), times, coeffs) of a walk's or a constant reference."""
    form = reference.kernel_form()
    if form is None:
        return None
    if "coeffs" in form:
        coeffs = np.ascontiguousarray(form["coeffs"], dtype=float)
        if coeffs.ndim != 3 or coeffs.shape[2] != p:
            return None
        return (rek.REF_HERMITE, np.array([form["start"], form["end"], form["span"]], float),
                np.ascontiguousarray(form["times"], dtype=float), coeffs)
    if set(form) == {"position"}:
        position = np.asarray(form["position"], dtype=float)
        if position.shape != (p,):
            return None
        return (rek.REF_CONSTANT, np.zeros(3), np.zeros(2),
                np.ascontiguousarray(position.reshape(1, 1, p)))
    return None  # another reference's form (a sinusoid): not this engine's


def compiled_robot(robot: Any, plan: Any, controllers: Mapping[str, Controller],
                   plant: RobotPlant, *, feedforward: bool, landing: Any,
                   hardware: Any = None, holds: Sequence[Any] = ()
                   ) -> CompiledRobot | EngineUnavailableError:
    """The compiled forms of a robot run, or the refusal naming the first part without one.

    Parts are checked leg by leg in the plan's order (controller, its envelope, its
    reference), then the plan's feed-forward, the landing correction and the plant. Call
    after ``plant.reset`` and the controllers' ``reset``: the forms are the parts' live
    arrays, which the compiled ticks advance in place. ``hardware`` (a
    :class:`~uwrctl_pin.sim.hardware.LoopHardware`, its arrays given to
    :func:`run_robot_ticks`) has a compiled form of every estimator it takes. ``holds``:
    the integral laws' holds of :func:`~uwrctl_pin.locomotion.loop.integral_holds`.
    """
    legs = tuple(plan.legs)
    nj = len(robot.joint_names)
    if len(legs) > MAX_COMPILED_LEGS:
        return refusal(f"a robot of {len(legs)} legs (more than MAX_COMPILED_LEGS = "
                       f"{MAX_COMPILED_LEGS}: the loop compiled for a new leg count takes "
                       f"minutes, 150 s for 50 legs)")
    segments, arrays, refs, bounds = [], [], [], []
    expected = 0
    for name in legs:
        part = robot.robot_leg(name).joint_slice
        if part.start != expected or part.step not in (None, 1):
            return refusal(f"the legs' joint slices (leg '{name}' starts at joint "
                           f"{part.start}, not {expected}: the plan's legs must tile the "
                           f"robot's joints in order)")
        controller = controllers[name]
        segment = controller_segment(controller, part.start, f"leg '{name}': ")
        if isinstance(segment, EngineUnavailableError):
            return segment
        segments.append(segment[0])
        arrays.append(segment[1])
        expected = segment[0][2]
        form = _reference_form(plan.references[name], controller.p)
        if form is None:
            return refusal(f"leg '{name}': the reference "
                           f"{type(plan.references[name]).__name__}")
        refs.append(form)
        b = controller.performance.kernel_form(controller.p)
        assert b is not None  # controller_segment refused otherwise
        bounds.append(np.ascontiguousarray(np.stack([b["b1"], b["b2"], b["b3"]]), float))
    if expected != nj:
        return refusal(f"the plan's legs ({', '.join(legs)}: {expected} joints; the robot "
                       f"has {nj})")
    feed_times, feed_values = np.zeros(1), np.zeros((1, nj))
    if feedforward:
        form_of = getattr(plan, "feedforward_form", None)
        table = form_of() if form_of is not None else None
        if table is None:
            return refusal(f"the plan's feed-forward ({type(plan).__name__})")
        feed_times = np.ascontiguousarray(table["times"], dtype=float)
        feed_values = np.ascontiguousarray(table["values"], dtype=float)
        if feed_values.shape != (feed_times.size, nj):
            return refusal(f"the plan's feed-forward table (shape {feed_values.shape}, "
                           f"expected ({feed_times.size}, {nj}))")
    landing_form = None
    if landing is not None:
        form_of = getattr(landing, "kernel_form", None)
        landing_form = form_of() if form_of is not None else None
        if landing_form is None or tuple(getattr(landing, "legs", ())) != legs:
            return refusal(f"the landing correction {type(landing).__name__}")
        landing_form["scalars"] = np.append(landing_form["scalars"], 2.0)  # LANDING_TWO
    stepped = plant.kernel_form() if isinstance(plant, RobotPlant) else None
    if stepped is None:
        return refusal(f"the plant {type(plant).__name__} (a subclass, or a current that "
                       f"changes in time)")
    if (plant.nq != plant.nv + 1
            or not np.array_equal(plant.actuated_q, 7 + np.arange(nj))
            or not np.array_equal(plant.actuated_v, 6 + np.arange(nj))):
        return refusal("the plant's joint layout (every joint one coordinate at q[7:], "
                       "v[6:]; continuous joints are two)")
    lists = tuple(zip(*arrays, strict=True))
    return CompiledRobot(
        segments=np.array(segments, dtype=np.int64),
        controllers=tuple(controllers[name] for name in legs), lists=lists,
        ref_kind=np.array([r[0] for r in refs], dtype=np.int64),
        ref_scalars=np.array([r[1] for r in refs], dtype=float),
        ref_times=tuple(r[2] for r in refs), ref_coeffs=tuple(r[3] for r in refs),
        bounds=tuple(bounds), feed_times=feed_times, feed_values=feed_values, plant=stepped,
        landing=None if landing_form is None else (landing, landing_form),
        holds=_hold_form(len(legs), holds))


def _hold_form(n_legs: int, holds: Sequence[Any]) -> tuple[Any, ...]:
    """(hold_on, hold_next, liftoffs, touchdowns) of the kernel from the loop's holds."""
    on = np.zeros(n_legs, dtype=np.int64)
    lo = [np.zeros(0) for _ in range(n_legs)]
    td = [np.zeros(0) for _ in range(n_legs)]
    for hold in holds:
        on[hold.leg] = 1
        lo[hold.leg] = np.ascontiguousarray(hold.stance.liftoff, dtype=float)
        td[hold.leg] = np.ascontiguousarray(hold.stance.touchdown, dtype=float)
    return on, np.zeros(n_legs, dtype=np.int64), tuple(lo), tuple(td)


def lock_tick(onset: float, dt: float) -> int:
    """The first tick n whose time n dt reaches ``onset`` (the Python loop's test)."""
    n = max(0, math.ceil((onset - 1e-9) / dt) - 1)
    while n * dt < onset - 1e-9:
        n += 1
    return n


@dataclass
class RobotTicks:
    """What the compiled ticks did.

    Attributes:
        rows: Log rows written.
        t: The time of the tick the run stopped at, or steps dt.
        stopped: The leg whose controller failed (its index), or None.
        failure: That controller's own exception (a BoundViolationError, or the
            SimulationError of a non-finite torque).
        diverged: The plant's state came out non-finite.
        locks: The lock events, in order (those the run reached).
    """

    rows: int
    t: float
    stopped: int | None
    failure: BoundViolationError | SimulationError | None
    diverged: bool
    locks: list[str]


@dataclass
class _Records:
    """The records of :func:`~.robot_engine_kernels.robot_ticks` that last the run."""

    controllers: rek.ControllerArrays
    references: rek.References
    landing: rek.Landing
    plant: rek.PlantArrays
    signals: rek.Signals
    logs: rek.Logs
    hardware: rek.Hardware


def run_robot_ticks(run: CompiledRobot, *, steps: int, dt: float, log_every: int,
                    feedforward: bool, limits: np.ndarray, faults: FaultModel,
                    locks: Sequence[Any], on_lock: Callable[[Any, float],
                                                            tuple[tuple[float, ...], str]],
                    signals: Mapping[str, np.ndarray], margin: np.ndarray,
                    foot_rows: np.ndarray, log: Mapping[str, np.ndarray],
                    progress: Callable[[float], None] | None,
                    control: np.ndarray | None = None, body: Any = None,
                    hardware: Any = None, reading: Any = None) -> RobotTicks:
    """Run every tick compiled, in calls between the Python events (the module docstring).

    ``signals``: the loop's joint vectors ``q_d, v_d, a_d, a_now, da_now, command, feed,
    applied`` (advanced in place, as the Python loop leaves them); ``margin`` (legs,)
    lowered in place; ``control`` (steps, nj): receives the command of every tick (None:
    not kept); ``body``: a body layer (``solve_into(t, q, v, out)`` and ``every``) whose
    torques replace the plan's feed-forward: each call ends on the ticks ``0, every, ...``,
    where it is solved from the plant's state before the tick (as the Python loop's
    ``feedforward_into`` does), and the kernel holds them in between; ``log``: the loop's
    log arrays (rows from 0 on; the foot positions and the plan's columns but the
    landing's body offset are left to the caller); ``hardware``: the run's
    :class:`~uwrctl_pin.sim.hardware.LoopHardware` (its arrays advanced in place) or None;
    ``reading``: a :class:`~uwrctl_pin.sim.imu.BodyReading` the body layer is solved on
    (the IMU's base and the joints' estimate before the tick) instead of the plant's state.
    ``on_lock(lock, t)`` gives a lock's brake row (joint, k, d, cap, q_lock) and event
    from the plant's state at its onset. The run's forms and these arrays are packed once
    into the kernel's records (:class:`~.robot_engine_kernels.ControllerArrays`, ...); the
    actuation record is made for each call (a chunk's fault tables, the brakes so far).

    Raises:
        The failed controller's own exception when it is not a bound violation (as the
        Python loop lets it through); SimulationError when its ``update`` passes the tick
        its kernel failed.
    """
    s = signals
    nj = s["q_d"].shape[0]
    gap = np.zeros(nj)
    out = np.zeros(rek.OUT_WIDTH, dtype=np.int64)
    pending = sorted(((lock_tick(lock.onset, dt), lock) for lock in locks),
                     key=lambda item: item[1].onset)  # stable: the Python loop's order
    reached: list[tuple[int, str]] = []
    n_legs = run.segments.shape[0]
    request = np.zeros(n_legs, dtype=np.int64)
    if run.landing is not None:
        landing, lf = run.landing
        state = rek.Landing(on=True, request=request,
                            feet=np.zeros((n_legs, CONTACT_OUT_WIDTH)), **lf)
    else:  # unused arrays of the same types (one compiled specialization)
        landing, lf = None, {}
        state = rek.Landing(False, run.ref_times, run.ref_times, np.zeros(n_legs),
                            np.zeros(n_legs), np.zeros(n_legs), np.zeros(n_legs),
                            np.zeros(n_legs), np.zeros(n_legs, dtype=np.int64),
                            np.zeros(n_legs, dtype=np.int64), np.zeros(rek.LANDING_WIDTH),
                            np.zeros((n_legs, 1)), np.zeros(n_legs), 0.0, request,
                            run.ref_times, run.ref_times, np.zeros(n_legs, dtype=np.int64),
                            np.zeros(n_legs), np.zeros(n_legs), np.zeros(n_legs),
                            np.zeros(n_legs), np.zeros(rek.TOUCH_WIDTH),
                            np.zeros((n_legs, CONTACT_OUT_WIDTH)), np.zeros(n_legs),
                            np.zeros(n_legs), np.zeros(2), np.zeros((2, 3)),
                            np.zeros(rek.PATH_WIDTH), np.zeros((n_legs, rek.HOLD_WIDTH)),
                            np.zeros((n_legs, 2, 1)))
    records = _Records(
        controllers=rek.ControllerArrays(run.segments, *run.lists,
                                         *(run.holds or _hold_form(n_legs, ()))),
        references=rek.References(run.ref_kind, run.ref_scalars, run.ref_times,
                                  run.ref_coeffs, run.bounds),
        landing=state,
        plant=rek.PlantArrays(**run.plant),
        signals=rek.Signals(**s, gap=gap, margin=margin),
        logs=rek.Logs(foot_rows, log["t"], log["q"], log["v"], log["tau_command"], log["tau"],
                      log["q_d"], log["v_d"], log["bound"], log["foot_force"],
                      log["body_plan"],
                      np.zeros((steps, nj)) if control is None else control),
        hardware=_hardware_record(hardware, nj))
    try:
        return _ticks(run, steps, dt, log_every, feedforward, limits, faults, pending, on_lock,
                      s, log, progress, out, reached, landing, records, body, reading)
    finally:
        if landing is not None:  # the object's scalars and columns are the engine's again
            landing.restore(lf["scalars"], lf["columns"])


def _ticks(run: CompiledRobot, steps: int, dt: float, log_every: int, feedforward: bool,
           limits: np.ndarray, faults: FaultModel, pending: list[tuple[int, Any]],
           on_lock: Callable[[Any, float], tuple[tuple[float, ...], str]],
           s: Mapping[str, np.ndarray], log: Mapping[str, np.ndarray],
           progress: Callable[[float], None] | None, out: np.ndarray,
           reached: list[tuple[int, str]], landing: Any, records: _Records,
           body: Any = None, reading: Any = None) -> RobotTicks:
    """The chunks of :func:`run_robot_ticks` (its arguments, its scratch, the records)."""
    nj = s["q_d"].shape[0]
    names = tuple(landing.legs) if landing is not None else ()
    rho_table = bias_table = np.zeros((0, nj))
    table_start = -1
    brakes = np.zeros((0, rek.BRAKE_WIDTH))
    every = int(body.every) if body is not None else 0
    solved = -1  # the last tick the body layer was solved on (a tick may run twice)
    n = 0
    while n < steps:
        base = (n // CHUNK) * CHUNK
        if base != table_start:
            rho_table, bias_table = faults.tabulate(np.arange(base, min(base + CHUNK, steps))
                                                    * dt)
            table_start = base
        while pending and pending[0][0] <= n:
            tick, lock = pending.pop(0)
            brake, text = on_lock(lock, tick * dt)
            brakes = np.vstack([brakes, np.array(brake, dtype=float)[None, :]])
            reached.append((tick, text))
        end = min(base + CHUNK, steps)
        if pending:
            end = min(end, pending[0][0])
        if body is not None:
            if n % every == 0 and solved != n:
                if reading is not None:  # the IMU's base, the joints' estimate so far
                    q_body, v_body = reading.read(n, run.plant["q"], run.plant["v"])
                    body.solve_into(n * dt, q_body, v_body, s["feed"])
                else:
                    body.solve_into(n * dt, run.plant["q"], run.plant["v"], s["feed"])
                solved = n
            end = min(end, (n // every + 1) * every)
        before = int(out[rek.OUT_ROW])
        actuation = rek.Actuation(feedforward, body is not None, run.feed_times,
                                  run.feed_values, limits, rho_table, bias_table, table_start,
                                  brakes)
        done = rek.robot_ticks(n, end, dt, log_every, records.controllers, records.references,
                               actuation, records.landing, records.plant, records.signals,
                               records.logs, records.hardware, out)
        rows = int(out[rek.OUT_ROW])
        if progress is not None:
            for r in range(before + 1, rows + 1):
                if r % 100 == 0:
                    progress(float(log["t"][r - 1]))
        stop = int(out[rek.OUT_STOP])
        if stop == rek.STOP_NONE:
            n = end
            continue
        if stop in (rek.STOP_LIFTOFF, rek.STOP_COLUMN):
            _landing_event(landing, names, stop, done * dt, records.landing, run, s,
                           run.plant["q"])
            out[rek.OUT_STOP] = rek.STOP_NONE
            n = done  # the same tick again, its Python part done
            continue
        t = done * dt
        # A lock at the failed tick came after its controllers: only a plant's failure
        # (after the locks) reached it.
        events = [text for tick, text in reached
                  if tick < done or (tick == done and stop == rek.STOP_PLANT)]
        if stop == rek.STOP_PLANT:
            return RobotTicks(rows, t, None, None, True, events)
        leg = int(out[rek.OUT_LEG])
        sensed = records.hardware.sensed if records.hardware.on else None
        return RobotTicks(rows, t, leg, _failure(run, leg, t, dt, s, int(out[rek.OUT_STATUS]),
                                                 sensed), False, events)
    return RobotTicks(int(out[rek.OUT_ROW]), steps * dt, None, None, False,
                      [text for _, text in reached])


def _hardware_record(hardware: Any, nj: int) -> rek.Hardware:
    """The kernel's record of a LoopHardware, or unused arrays of the same types."""
    if hardware is not None:
        arrays = tuple(hardware.kernel_arrays())
        return rek.Hardware(True, *arrays, np.zeros(nj))  # type: ignore[call-arg]
    from ..control.estimator_kernels import EstimatorRow, EstimatorSlots
    from .hardware import HardwareSlots

    return rek.Hardware(False, np.zeros(len(HardwareSlots)), np.zeros((1, nj)), np.zeros(nj),
                        np.zeros((2, nj)), np.zeros((2, nj)), np.zeros(len(EstimatorSlots)),
                        np.zeros((len(EstimatorRow), nj)), np.zeros((0, nj)),
                        np.zeros(1, dtype=np.int64), np.zeros(nj), np.zeros(nj),
                        np.zeros(nj), np.zeros((nj, nj)), np.zeros((2, nj)),
                        np.zeros((1, nj)), np.zeros(nj))


def _landing_event(landing: Any, names: tuple[str, ...], stop: int, t: float,
                   state: rek.Landing, run: CompiledRobot, signals: Mapping[str, np.ndarray],
                   q: np.ndarray) -> None:
    """The landing correction's Python part of a tick, as its ``update``/``apply`` do it.

    At a liftoff: the leg's held offset, its drifted landing's target, the swing and its
    touchdown mode (as planned). Where a
    column is due: J^+ e_z at the leg's references (not yet moved at this tick) and its time,
    and the path hold's J^+ e_x, J^+ e_y where they are.
    """
    held, target, offset, swing = state.held, state.target, state.offset, state.swing
    columns, column_time, request = state.columns, state.column_time, state.request
    for i, name in enumerate(names):
        if stop == rek.STOP_LIFTOFF and request[i] >= 0:
            k = int(request[i])
            held[i] = offset[i]
            target[i] = landing.drifted_landing(name, k, t, q)
            swing[i] = k
            state.before[i] = state.aim[i]
            state.aim[i] = target[i]
            state.mode[i] = rek.TOUCH_PLANNED
        elif stop == rek.STOP_COLUMN and request[i]:
            first, end = int(run.segments[i, 1]), int(run.segments[i, 2])
            if request[i] & rek.DUE_VERTICAL:
                columns[i, :end - first] = landing.vertical_column(name,
                                                                   signals["q_d"][first:end])
                column_time[i] = t
            if request[i] & rek.DUE_HORIZONTAL:
                state.h_columns[i, :, :end - first] = landing.horizontal_columns(
                    name, signals["q_d"][first:end], t)
                state.holds[i, rek.HOLD_CTIME] = t


def _failure(run: CompiledRobot, leg: int, t: float, dt: float,
             signals: Mapping[str, np.ndarray], status: int,
             sensed: np.ndarray | None = None) -> BoundViolationError | SimulationError:
    """The failed leg's own exception, from its ``update`` at that tick.

    A BoundViolationError (the leg left its envelope) or the SimulationError of a
    non-finite torque (the run diverged: a result, not an error).

    A failed tick kernel leaves the controller's states as they were, so the same tick
    through ``update`` (Pinocchio's model terms) raises what the Python loop saw.
    """
    controller = run.controllers[leg]
    first, end = int(run.segments[leg, 1]), int(run.segments[leg, 2])
    q, v = run.plant["q"], run.plant["v"]
    qm, vm = q[7 + first:7 + end].copy(), v[6 + first:6 + end].copy()
    if sensed is not None:  # the laws read the estimate (this tick's, already made)
        qm, vm = sensed[0, first:end].copy(), sensed[1, first:end].copy()
    q_d, v_d, a_d = (signals[name][first:end].copy() for name in ("q_d", "v_d", "a_d"))
    try:
        controller.update(t, qm, vm, q_d, v_d, a_d, dt, np.empty(end - first))
    except (BoundViolationError, SimulationError) as exc:  # a non-finite torque: diverged
        return exc
    raise SimulationError(f"the compiled tick of {controller.name} on leg {leg} failed at "
                          f"t = {t:.6g} s (status {status}) where its update passed; run "
                          f"with engine='python'")
