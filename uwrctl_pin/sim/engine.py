"""The compiled engine of :func:`~uwrctl_pin.sim.simulator.simulate`: all ticks in one call.

When every part of a run offers a compiled form, the run's ticks run in
:func:`uwrctl_pin.sim.engine_kernels.run_ticks` (numba) instead of the Python loop, with the
same stages in the same order and the same logs, events and metrics:

* the controller: a built-in class's own tick kernel (``Controller.kernel_form``; a
  subclass gets None), its model terms M(q) and C qd + g from a compiled CRBA and RNEA
  of its own leg (one degree of freedom per joint, no continuous joint);
* the reference (``SinusoidReference.kernel_form``, or a gait's periodic Hermite table,
  ``GaitReference.kernel_form``), the envelope (``ExponentialPerformance.kernel_form``), the
  disturbance (``kernel_form``: omega = c tau) and the fault table (2) (always: faults are
  tabulated);
* the plant: a ``PinocchioPlant`` (``kernel_form``) with no continuous joint, its passive
  joints (a stance rig's slider) free of torque, with at most one of each of the effects
  that have a compiled form: a ``WaterEffect`` under a constant current
  (``WaterEffect.kernel_form``), a ``SeabedContact`` (Hunt-Crossley and its friction law,
  the anchors in its state; its ``kernel_form``) and a ``RigSlider`` (its
  ``kernel_form``), stepped by the articulated-body RK4 stage
  (:func:`~uwrctl_pin.plants.leg_kernel.leg_rk4_stage`; dry, it is Featherstone's ABA on
  the rigid bodies, Pinocchio's ``aba`` to round-off). The
  effects' signals are logged under the Python loop's names and shapes.

:class:`Engine` chooses: ``auto`` (compiled when every part has a compiled form, else
the Python loop), ``compiled`` (an :class:`~uwrctl_pin.exceptions.EngineUnavailableError`
naming the first part without one) or ``python``. The stage is written for several
controllers on slices of one plant state (``segments``), so a robot with one controller
per leg is the same construction; a single leg is one segment.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.base import Controller
from ..effects.contact import (
    CONTACT_STATE_WIDTH,
    LAW_WIDTH,
    STATE_DEPTH,
    STATE_FORCE,
    STATE_NORMAL_FORCE,
    STATE_POSITION,
    STATE_SLIP,
    STATE_SLIP_SPEED,
)
from ..effects.water.effect import joint_tables
from ..effects.water.kernel import (
    ELEMENT_WIDTH,
    ENV_WIDTH,
    JOINT_FREEFLYER,
    JOINT_WIDTH,
    LINK_WIDTH,
    WORK_WIDTH,
    pack,
)
from ..exceptions import (
    BoundViolationError,
    EngineUnavailableError,
    ParameterError,
    SimulationError,
)
from ..plants.base import Plant
from ..plants.kernels import RK_EXTRA
from ..plants.pinocchio import PinocchioPlant
from . import engine_kernels as ek
from .disturbances import Disturbance
from .hardware import LoopHardware
from .kernels import LogRow
from .references import Reference
from .result import Event

__all__ = ["Engine", "as_engine", "CompiledRun", "compiled_segments", "compiled_run",
           "choose_engine", "controller_segment", "refusal", "run_compiled"]


class Engine(enum.StrEnum):
    """Which engine runs the ticks of :func:`~uwrctl_pin.sim.simulator.simulate`."""

    AUTO = "auto"
    COMPILED = "compiled"
    PYTHON = "python"


def as_engine(value: object) -> Engine:
    """An :class:`Engine` from itself or its name, else a ParameterError naming the value."""
    if isinstance(value, Engine):
        return value
    if isinstance(value, str):
        try:
            return Engine(value)
        except ValueError:
            pass
    raise ParameterError(f"engine must be one of {', '.join(e.value for e in Engine)}, "
                         f"got {value!r}")


_KINDS = {"nonsingular": ek.KIND_NONSINGULAR, "integral": ek.KIND_INTEGRAL,
          "asmc": ek.KIND_ASMC, "aftsmc": ek.KIND_AFTSMC, "ctpd": ek.KIND_CTPD}
_NO_FUZZY, _NO_MATRIX, _NO_VECTOR = np.zeros((1, 1, 1)), np.zeros((1, 1)), np.zeros(0)


@dataclass
class CompiledRun:
    """The compiled forms of a run's parts, ready for :func:`run_ticks`.

    Attributes:
        segments: (controllers, 3) int64: kind, first and end joint of each controller.
        controllers: The controllers, in segment order.
        lists: The per-controller tuples of :func:`~.engine_kernels.run_ticks`.
        reference: (4, p) amplitude, frequency, phase, offset.
        gain: omega = gain tau.
        rk: The plant's packed state (stepped in place).
        substeps: RK4 steps per tick.
        plant_arrays: tables, consts, env, work, parts of the articulated-body stage.
        water: Whether the plant's water signals are logged (the water effect's name).
        current: The constant current's velocity [m/s] (logged with the water).
        reference_kind: ``REF_SINUSOID`` or ``REF_HERMITE`` of :mod:`.engine_kernels`.
        hermite: The Hermite table's times, coefficients and (start, period) (placeholders
            for a sinusoid).
        actuated: The plant's actuated joints, in the controllers' order; ``measured`` (2,
            p) their q and v at each tick.
        contact: joints, points, law, plane and state of the seabed contact (k = 0: none).
        slider: The rig slider's row and its logged push ((0,) and (1,): none).
        passive: The plant's passive joints (logged).
        layout: The logged extras in the Python loop's order: (name, source, columns,
            shape), source "water" (a row of the water's terms, or the current), "tick"
            (columns of the tick log) or "positive" (their positive part).
        shared_terms: The controller's model is the plant's rigid model (:func:`_shares_terms`):
            its model terms come from the plant's first forward pass of each tick.
        hardware: The run's sensors, estimator and drives
            (:meth:`~uwrctl_pin.sim.hardware.LoopHardware.kernel_arrays`), or None.
        sensed: What the controllers read: ``measured`` (the plant's state), or the
            hardware's estimate.
    """

    segments: np.ndarray
    controllers: tuple[Controller, ...]
    lists: tuple[Any, ...]
    reference: np.ndarray
    gain: float
    rk: np.ndarray
    substeps: int
    plant_arrays: tuple[np.ndarray, ...]
    water: str | None
    current: np.ndarray | None
    reference_kind: int
    hermite: tuple[np.ndarray, np.ndarray, np.ndarray]
    actuated: np.ndarray
    measured: np.ndarray
    contact: tuple[np.ndarray, ...]
    slider: tuple[np.ndarray, np.ndarray]
    passive: np.ndarray
    layout: tuple[tuple[str, str, Any, tuple[int, ...]], ...]
    shared_terms: bool = False
    hardware: tuple[np.ndarray, ...] | None = None
    sensed: np.ndarray | None = None


def refusal(part: str) -> EngineUnavailableError:
    """The error of ``engine="compiled"`` where ``part`` has no compiled form."""
    return EngineUnavailableError(f"engine 'compiled' cannot run this simulation: {part} has "
                                  f"no compiled form (engine='auto' runs it in Python)")


#: Recent models' joint tables: (a copy of the model, tables, consts), newest last. A sweep
#: builds the same nominal model for every run; Pinocchio's ``Model ==`` (every joint,
#: placement, inertia and the gravity) finds it again in microseconds.
_TABLES: list[tuple[Any, np.ndarray, np.ndarray]] = []
_TABLES_KEPT = 8


def _model_tables(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """joint_tables packed without links (shared between runs: no kernel writes them)."""
    for cached, tables, consts in reversed(_TABLES):
        if cached == model:
            return tables, consts
    jinfo, jconst = joint_tables(model)
    tables, consts = pack(jinfo, jconst, np.zeros((0, 3), dtype=np.int64),
                          np.zeros((0, LINK_WIDTH)), np.zeros((0, ELEMENT_WIDTH)))
    _TABLES.append((model.copy(), tables, consts))
    del _TABLES[:-_TABLES_KEPT]
    return tables, consts


def controller_segment(controller: Controller, first: int, where: str = ""
                       ) -> tuple[tuple[int, int, int], tuple[np.ndarray, ...]] \
        | EngineUnavailableError:
    """One controller's segment (kind, first, end) and arrays, or the refusal naming it.

    The arrays, in the order of :func:`~.engine_kernels.run_ticks`' per-controller tuples:
    params, fuzzy, W, work, kp, kd (the law's live arrays), then the model tables, consts,
    gravity, scratch, M and bias of :func:`~.engine_kernels.mass_and_bias` on its own leg.
    A robot's engine builds one per leg with the same call (``where`` prefixes the part
    a refusal names, e.g. "leg 'L1': ").
    """
    form = controller.kernel_form()
    if form is None or form["law"] not in _KINDS:
        return refusal(f"{where}the controller {type(controller).__name__} (only the built-in "
                       f"classes themselves have one; a subclass runs its own methods)")
    if not controller.leg.identity_configuration:
        return refusal(f"{where}the controller's leg '{controller.leg.name}' (continuous "
                       f"joints)")
    p = controller.p
    if controller.performance.kernel_form(p) is None:
        return refusal(f"{where}the envelope {controller.performance!r:.80}")
    arguments = form["arguments"]
    kind = _KINDS[form["law"]]
    if kind in (ek.KIND_NONSINGULAR, ek.KIND_INTEGRAL):
        params, fuzzy, W, work = arguments
        kp = kd = _NO_VECTOR
    elif kind == ek.KIND_CTPD:
        params, kp, kd, work = arguments
        fuzzy, W = _NO_FUZZY, _NO_MATRIX
    else:
        params, work = arguments
        fuzzy, W, kp, kd = _NO_FUZZY, _NO_MATRIX, _NO_VECTOR, _NO_VECTOR
    model = controller.leg.model
    tables, consts = _model_tables(model)
    return (kind, first, first + p), (
        params, fuzzy, W, work, kp, kd, tables, consts,
        np.array(model.gravity.linear, dtype=float), np.zeros((model.njoints, ek.MODEL_WIDTH)),
        np.zeros((p, p)), np.zeros(p))


def compiled_segments(controllers: Sequence[tuple[Controller, int]], reference: Reference,
                      disturbance: Disturbance, plant: Plant,
                      hardware: LoopHardware | None = None
                      ) -> CompiledRun | EngineUnavailableError:
    """The compiled forms of several controllers on one plant, or the refusal naming a part.

    ``controllers``: (controller, first joint) pairs, in joint order; controller c drives
    the plant's joints [first, first + p_c), and together they drive each actuated joint
    once. A single leg is one pair (its controller, 0); a robot one pair per leg. Call
    after ``plant.reset`` and the controllers' ``reset``: the forms are the parts' live
    arrays, which the compiled ticks advance in place. ``hardware``: the run's sensors,
    estimator and drives (after its ``reset``), which the ticks run too.

    Raises:
        ParameterError: The slices do not tile the plant's joints.
    """
    segments, arrays = [], []
    for controller, first in controllers:
        segment = controller_segment(controller, first)
        if isinstance(segment, EngineUnavailableError):
            return segment
        segments.append(segment[0])
        arrays.append(segment[1])
    ends = [0] + [end for _, _, end in segments]
    if [first for _, first, _ in segments] != ends[:-1] or ends[-1] != plant.p:
        raise ParameterError(f"the controllers' joints {[s[1:] for s in segments]} do not "
                             f"tile the plant's {plant.p} joints in order")
    ref = reference.kernel_form()
    if ref is None:
        return refusal(f"the reference {type(reference).__name__}")
    omega = disturbance.kernel_form()
    if omega is None:
        return refusal(f"the disturbance {disturbance!r:.80}")
    plant_form = plant.kernel_form() if isinstance(plant, PinocchioPlant) else None
    if plant_form is None or not isinstance(plant, PinocchioPlant):
        return refusal(f"the plant {type(plant).__name__}")
    if not plant.leg.identity_configuration:
        return refusal(f"the plant '{plant.leg.name}' (continuous joints)")
    effects = _effect_forms(plant)
    if isinstance(effects, EngineUnavailableError):
        return effects
    model = plant.leg.model
    water, current = None, None
    if "water" not in effects:
        tables, consts = _model_tables(model)
        env = np.zeros(ENV_WIDTH)
        env[1:4] = model.gravity.linear
        stage = (tables, consts, env, np.zeros((model.njoints, WORK_WIDTH)),
                 np.zeros((4, model.nv)))
    else:
        effect, water_form = effects["water"]
        stage = tuple(water_form[name] for name in ("tables", "consts", "env", "work",
                                                    "parts"))
        water = effect.name
        current = water_form["env"][4:7].copy()
    contact = _NO_CONTACT
    if "contact" in effects:
        form = effects["contact"][1]
        contact = tuple(form[name] for name in ("joints", "points", "law", "plane", "state"))
    slider = (effects["rig"][1]["slider"], effects["rig"][1]["state"]) if "rig" in effects \
        else (_NO_VECTOR, np.zeros(1))
    # Tuples, one entry per controller: numba indexes a tuple of like arrays at run time,
    # and a tuple costs nothing to pass (a typed list costs about 0.1 ms to build).
    lists = tuple(zip(*arrays, strict=True))
    if "coeffs" in ref:  # a gait's Hermite table; the sinusoid's table unused
        kind = ek.REF_HERMITE
        hermite = (ref["times"], ref["coeffs"], ref["span"])
        reference_table = np.zeros((4, plant.p))
    else:
        kind = ek.REF_SINUSOID
        hermite = _NO_HERMITE
        reference_table = np.array([ref["amplitude"], ref["frequency"], ref["phase"],
                                    ref["offset"]], dtype=float)
    passive = np.asarray(plant.passive_index, dtype=np.int64)
    actuated = np.asarray(plant.actuated_index, dtype=np.int64)
    measured = np.zeros((2, plant.p))
    hw = None if hardware is None else hardware.kernel_arrays()
    return CompiledRun(
        segments=np.array(segments, dtype=np.int64),
        controllers=tuple(controller for controller, _ in controllers), lists=lists,
        reference=reference_table, gain=float(omega["gain"]), rk=plant_form["rk"],
        substeps=int(plant_form["substeps"]), plant_arrays=stage, water=water,
        current=current, reference_kind=kind, hermite=hermite,
        actuated=actuated, measured=measured, contact=contact, slider=slider,
        passive=passive, layout=_layout(plant, effects, passive.size, contact[0].size),
        # with hardware the controller's terms are those of its estimate, not the plant's
        shared_terms=hardware is None and len(segments) == 1 and passive.size == 0
        and not contact[0].size and not slider[0].size
        and _shares_terms(arrays[0], stage, actuated),
        hardware=hw, sensed=measured if hw is None else hw[4])


def _shares_terms(arrays: tuple[np.ndarray, ...], stage: tuple[np.ndarray, ...],
                  actuated: np.ndarray) -> bool:
    """Whether a lone controller's model terms can come from the plant's forward pass.

    When the controller's joint tables and gravity are the plant's, bit for bit (a run on
    the nominal leg; not a sweep's perturbed plant), its joints are all the plant's in
    order and no joint is a free-flyer: then the plant's forward pass at the tick's state
    computes the same kinematics and rigid inertias as ``mass_and_bias`` would, with the
    same arithmetic, and the controller's terms are the same bits for less work.
    """
    # controller_segment's arrays: the law's six, then the model's tables, consts, gravity
    c_tables, c_consts, c_gravity = arrays[6:9]
    p_tables, p_consts, p_env, p_work = stage[:4]
    nj = c_tables.shape[0]
    return (p_work.shape[0] == nj and actuated.size == nj - 1
            and np.array_equal(actuated, np.arange(actuated.size))
            and bool(np.all(p_tables[1:nj, 1] != JOINT_FREEFLYER))
            and np.array_equal(p_tables[:nj], c_tables)
            and np.array_equal(p_consts[:nj, :JOINT_WIDTH], c_consts[:nj, :JOINT_WIDTH])
            and np.array_equal(p_env[1:4], c_gravity))


#: The compiled forms of effects, by the key only that kind's form has.
_EFFECT_KINDS = (("tables", "water"), ("joints", "contact"), ("slider", "rig"))
_NO_CONTACT = (np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(LAW_WIDTH),
               np.zeros(7), np.zeros((0, CONTACT_STATE_WIDTH)))
_NO_HERMITE = (np.zeros(2), np.zeros((1, 6, 1)), np.array([0.0, 1.0]))


def _effect_forms(plant: PinocchioPlant) -> dict[str, tuple[Any, dict]] | EngineUnavailableError:
    """The plant's effects' compiled forms by kind (water, contact, rig), or the refusal.

    At most one effect of each kind; any effect without a compiled form (a subclass, an
    effect the engine does not know) is named.
    """
    found: dict[str, tuple[Any, dict]] = {}
    for effect in plant.effects:
        form = getattr(effect, "kernel_form", lambda: None)()
        kind = next((kind for key, kind in _EFFECT_KINDS if key in form), None) \
            if isinstance(form, dict) else None
        if kind is None or not isinstance(form, dict):
            return refusal(f"the plant's effect '{effect.name}' ({type(effect).__name__})")
        if kind in found:
            return refusal(f"the plant's effects '{found[kind][0].name}' and "
                           f"'{effect.name}' (one {kind} effect at most)")
        found[kind] = (effect, form)
    return found


def _layout(plant: PinocchioPlant, effects: dict[str, tuple[Any, dict]], passive: int,
            points: int) -> tuple[tuple[str, str, Any, tuple[int, ...]], ...]:
    """Where each of the Python loop's extras is in the compiled logs, in its order.

    ``plant.signals()``: the passive joints' q and v, then each effect's signals under
    ``<effect>_<signal>`` (see run_ticks for the tick log's columns).
    """
    rows: list[tuple[str, str, Any, tuple[int, ...]]] = []
    if passive:
        rows += [("passive_q", "tick", slice(0, passive), (passive,)),
                 ("passive_v", "tick", slice(passive, 2 * passive), (passive,))]
    after_contact = 2 * passive + ek.CONTACT_LOG_WIDTH * points
    kinds = {id(effect): kind for kind, (effect, _) in effects.items()}
    for effect in plant.effects:
        kind, name = kinds[id(effect)], effect.name
        if kind == "water":
            rows += [(f"{name}_{signal}", "water", row, ())
                     for row, signal in enumerate(("buoyancy", "drag", "added"))]
            rows.append((f"{name}_current", "water", "current", ()))
        elif kind == "contact":
            base = 2 * passive
            for signal, column, shape in (
                    ("force", STATE_FORCE, (points, 3)), ("normal_force", STATE_NORMAL_FORCE,
                                                          (points,)),
                    ("penetration", STATE_DEPTH, (points,)),  # its positive part
                    ("slip_speed", STATE_SLIP_SPEED, (points,)), ("slip", STATE_SLIP,
                                                                  (points,)),
                    ("position", STATE_POSITION, (points, 3))):
                width = int(np.prod(shape[1:], dtype=int))
                columns = [base + c * ek.CONTACT_LOG_WIDTH + column + w
                           for c in range(points) for w in range(width)]
                source = "positive" if signal == "penetration" else "tick"
                rows.append((f"{name}_{signal}", source, np.array(columns), shape))
        else:
            rows.append((f"{name}_support_force", "tick", slice(after_contact,
                                                                 after_contact + 1), ()))
    return tuple(rows)


def compiled_run(controller: Controller, reference: Reference, disturbance: Disturbance,
                 plant: Plant, hardware: LoopHardware | None = None
                 ) -> CompiledRun | EngineUnavailableError:
    """:func:`compiled_segments` of one controller on all of the plant's joints."""
    return compiled_segments([(controller, 0)], reference, disturbance, plant, hardware)


def choose_engine(engine: Engine | str, controller: Controller, reference: Reference,
                  disturbance: Disturbance, plant: Plant,
                  hardware: LoopHardware | None = None) -> CompiledRun | None:
    """The compiled run when the engine is (or may be) compiled, else None (the Python loop).

    Raises:
        ParameterError: ``engine`` is not an engine's name.
        EngineUnavailableError: ``engine`` is "compiled" and some part has no compiled form.
    """
    engine = as_engine(engine)
    if engine is Engine.PYTHON:
        return None
    run = compiled_run(controller, reference, disturbance, plant, hardware)
    if isinstance(run, EngineUnavailableError):
        if engine is Engine.COMPILED:
            raise run
        return None
    return run


@dataclass
class Outcome:
    """What the compiled ticks did: ticks logged, saturated ticks, events, extras."""

    completed: int
    saturated_ticks: int
    events: list[Event]
    extras: dict[str, np.ndarray]
    plant_diverged: bool = False


def run_compiled(run: CompiledRun, plant: Plant, *, t_log: np.ndarray, dt: float,
                 logs: np.ndarray, signals: np.ndarray, joint_names: tuple[str, ...],
                 effort: np.ndarray,
                 saturate: bool, rho_table: np.ndarray, bias_table: np.ndarray,
                 violated: np.ndarray, progress: Callable[[float], None] | None,
                 monitor: Callable[[int, np.ndarray, np.ndarray], None] | None,
                 read_only: Callable[[np.ndarray], np.ndarray]) -> Outcome:
    """Run every tick of ``t_log`` compiled, in chunks between ``progress``/``monitor`` calls.

    ``plant``: the run's plant (whose state ``run`` steps); ``logs``: the simulator's
    (LOG_ROWS, steps, p) log, its envelope row filled; ``signals`` (7, p): q_d, v_d, a_d at
    t0, then tau_c, tau_actual, u, bound. The callbacks are called after the same ticks as
    in the Python loop (every ``max(1, steps // 100)``-th, starting with the first).
    """
    steps = t_log.shape[0]
    p = logs.shape[2]
    out = np.zeros(ek.OUT_WIDTH + p + 1, dtype=np.int64)
    nv = run.plant_arrays[4].shape[1]
    extras = np.full((3, steps, nv), np.nan) if run.water else np.zeros((3, 1, 1))
    (c_params, c_fuzzy, c_W, c_work, c_kp, c_kd, c_tables, c_consts, c_gravity, c_model,
     c_M, c_bias) = run.lists
    tables, consts, env, work, parts = run.plant_arrays
    watched = progress is not None or monitor is not None
    report_every = max(1, steps // 100)
    # The other effects' force row: every effect is inside the compiled stage, so nothing
    # else adds to the joint torque (a Python run of the same plant may have left its own).
    run.rk[RK_EXTRA] = 0.0
    width = 2 * run.passive.size + ek.CONTACT_LOG_WIDTH * run.contact[0].size \
        + (1 if run.slider[0].size else 0)
    tick_log = np.full((steps, width), np.nan)
    times, coeffs, span = run.hermite
    k_joints, k_points, k_law, k_plane, k_state = run.contact
    slider, support = run.slider
    hw = run.hardware if run.hardware is not None else _no_hardware(p)

    def ticks(start: int, stop: int) -> int:
        return ek.run_ticks(start, stop, dt, t_log, run.reference, signals, run.segments,
                            c_params, c_fuzzy, c_W, c_work, c_kp, c_kd, c_tables, c_consts,
                            c_gravity, c_model, c_M, c_bias, effort, saturate, rho_table,
                            bias_table, run.gain, logs, violated, run.rk, run.substeps,
                            tables, consts, env, work, parts, run.water is not None,
                            extras, out, run.reference_kind, times, coeffs, span,
                            run.actuated, run.measured, k_joints, k_points, k_law, k_plane,
                            k_state, slider, support, run.passive, tick_log,
                            run.shared_terms, run.hardware is not None, *hw)

    if not watched:
        ticks(0, steps)
    else:
        start = 0
        error_log, torque_log = logs[LogRow.E], logs[LogRow.TAU]
        while start < steps:
            # The Python loop reports after ticks 0, k, 2k, ...: chunks end on them.
            stop = min(steps, 1 if start == 0 else start + report_every)
            done = ticks(start, stop)
            if done < stop or out[ek.OUT_STOP] != ek.STOP_NONE:
                break
            n = stop - 1
            start = stop
            if n % report_every:
                continue  # the run's last chunk, shorter than the others
            if progress is not None:
                progress(n / steps)
            if monitor is not None:
                monitor(n + 1, read_only(error_log[: n + 1]), read_only(torque_log[: n + 1]))
    completed = int(out[ek.OUT_COMPLETED])
    events: list[Event] = []
    for index in out[ek.OUT_WIDTH: ek.OUT_WIDTH + out[ek.OUT_FLAGGED]]:
        n = int(index)
        error_n, bound_n = logs[LogRow.E, n], logs[LogRow.BOUND, n]
        for i in np.flatnonzero(np.abs(error_n) >= bound_n):
            events.append(Event(t_log[n], "bound_violation", joint_names[i],
                                f"|e| = {abs(error_n[i]):.4g} >= a = {bound_n[i]:.4g}"))
    stop = int(out[ek.OUT_STOP])
    if stop == ek.STOP_CONTROLLER:
        events += _controller_failure(run, int(out[ek.OUT_DETAIL]), t_log[completed], dt,
                                      signals)
    elif stop == ek.STOP_PLANT:
        t = t_log[completed - 1]
        # The Python loop's message (with what the plant says, on plants that say it).
        said = getattr(plant, "divergence_detail", lambda: "")()
        events.append(Event(t + dt, "tracking_lost", None,
                            f"plant state diverged (non-finite) at t = {t + dt:.6g} s "
                            f"under |torque| up to {np.max(np.abs(signals[5])):.3g}"
                            + (f" ({said})" if said else "")))
    logged: dict[str, np.ndarray] = {}
    for name, source, where, shape in run.layout if completed else ():
        if source == "water":
            if where == "current":
                value = np.full((steps, 3), np.nan)
                value[:completed] = run.current
            else:
                value = extras[where]
        else:
            value = tick_log[:, where].reshape(steps, *shape)
            if source == "positive":
                value = np.maximum(value, 0.0)  # the contact logs the depth's positive part
        logged[name] = value
    return Outcome(completed, int(out[ek.OUT_SATURATED]), events, logged,
                   plant_diverged=stop == ek.STOP_PLANT)


def _no_hardware(p: int) -> tuple[np.ndarray, ...]:
    """Placeholders of LoopHardware.kernel_arrays for a run without any (never read)."""
    return (np.zeros(7), np.zeros((1, p)), np.zeros(p), np.zeros((2, p)), np.zeros((2, p)),
            np.zeros(14), np.zeros((5, p)), np.zeros((0, p)), np.zeros(1, dtype=np.int64),
            np.zeros(p), np.zeros(p), np.zeros(p), np.zeros((p, p)), np.zeros((2, p)),
            np.zeros((1, p)))


def _controller_failure(run: CompiledRun, index: int, t: float, dt: float,
                        signals: np.ndarray) -> list[Event]:
    """The events of a controller's failed tick, from its own ``update`` at that tick.

    A failed tick kernel leaves the controller's states as they were, so running the tick
    again through ``update`` raises the controller's own exception with its message.
    """
    controller = run.controllers[index]
    first, end = int(run.segments[index, 1]), int(run.segments[index, 2])
    seen = run.measured if run.sensed is None else run.sensed
    q, v = seen[0, first:end].copy(), seen[1, first:end].copy()
    q_d, v_d, a_d = (signals[row, first:end].copy() for row in range(3))
    try:
        controller.update(t, q, v, q_d, v_d, a_d, dt)
    except BoundViolationError as exc:
        return [Event(exc.time, "bound_violation", exc.joint, str(exc)),
                Event(exc.time, "tracking_lost", exc.joint,
                      f"{controller.name} cannot keep joint '{exc.joint}' inside its "
                      f"envelope; run ended at t = {exc.time:.4g} s")]
    except SimulationError as exc:
        return [Event(t, "tracking_lost", None, str(exc))]
    # Pinocchio's model terms let the tick through where the compiled ones did not (a
    # state at the edge of round-off): the run still ends here, as the compiled tick did.
    return [Event(t, "tracking_lost", None,
                  f"{controller.name} controller produced a non-finite torque at "
                  f"t = {t:.6g} s in the compiled engine")]
