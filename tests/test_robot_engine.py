"""The robot's compiled engine gives simulate_robot's Python loop's run (sim/robot_engine).

Two comparisons per case:

* **bitwise**, where the arithmetic is the same: with the controllers' model terms M(q),
  C qd + g taken in the Python loop from the compiled CRBA/RNEA the engine uses
  (:func:`uwrctl_pin.sim.engine_kernels.mass_and_bias`, held to Pinocchio's in
  ``tests/test_engine.py``), every field of the two ``RobotRun`` s is equal, bit for bit:
  logs, foot forces and positions, margins, stop, events. This holds every stage of the
  engine (references, envelopes, laws, margins, feed-forward, effort limits, faults (2),
  brakes, the log, the plant's step) to the loop's;
* **as shipped**, Pinocchio's model terms in the loop: they differ from the compiled ones by
  round-off (1e-16), which the closed loop amplifies: the terminal sliding laws where s is
  near 0 (the slope of sig^mu(s), mu < 1, is unbounded there, and a standing robot starts
  at s = 0), ASMC by a factor of ten every 15 ms or so (its tanh layer is thin against its
  gains: 1e-16 at 20 ms, 1e-10 at 0.1 s, 4e-6 at 0.2 s, 0.8 at 0.3 s, with the
  regularised friction before 0.2). The logs agree to ``AS_SHIPPED[law]`` relative on these
  0.2-0.4 s runs (measured standing 0.3 s with the anchored friction: the PD 3.2e-13,
  AFTSMC 1.2e-10, nonsingular 5.8e-10, integral 1.6e-7 (one tick near s = 0, the same at
  0.2 s), ASMC 1.1e-9 at 0.2 s; with the regularised friction: 1.2e-13, 8.6e-11, 2.7e-9,
  3.1e-8 and 6.0e-4), with the same stop, leg and events.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwrctl_pin.control.base as control_base
from uwrctl_pin.control import CONTROLLERS, NonsingularPPTSMC
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed
from uwrctl_pin.effects.water.effect import joint_tables
from uwrctl_pin.effects.water.kernel import ELEMENT_WIDTH, LINK_WIDTH, pack
from uwrctl_pin.effects.water.medium import ConstantCurrent, GaussMarkovCurrent, Water
from uwrctl_pin.exceptions import (
    EngineUnavailableError,
    OptionalDependencyError,
    ParameterError,
)
from uwrctl_pin.locomotion.gait import RobotGait
from uwrctl_pin.locomotion.hold import HoldPlan, standing_on_terrain
from uwrctl_pin.locomotion.landing import LandingCorrection
from uwrctl_pin.locomotion.loop import LockedJoint, StopReason, leg_fault, simulate_robot
from uwrctl_pin.locomotion.plan import BodyCommand, WalkReference, plan_walk
from uwrctl_pin.plants.robot_plant import ReferenceRobotPlant, RobotPlant
from uwrctl_pin.robot import crab_robot, example_robot
from uwrctl_pin.scenario.robot_walk import (
    ROBOT_GAINS,
    LegFaultSpec,
    load_robot_scenario,
    run_robot_walk,
)
from uwrctl_pin.sim.engine_kernels import MODEL_WIDTH, mass_and_bias
from uwrctl_pin.sim.references import ConstantReference
from uwrctl_pin.sim.robot_engine import lock_tick

KINDS = ("nonsingular", "integral", "asmc", "aftsmc", "ctpd")
ARRAYS = ("t", "q", "v", "tau_command", "tau", "q_d", "v_d", "error", "bound", "foot_force",
          "foot_position", "stance", "body_plan", "commanded", "control_torque")
#: Logs of the shipped engines (Pinocchio's model terms in the loop), relative to each
#: signal's largest magnitude: a hundred times what was measured (the module docstring).
AS_SHIPPED = {"nonsingular": 1e-7, "integral": 1e-5, "asmc": 1e-3, "aftsmc": 1e-8,
              "ctpd": 1e-12}


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = np.max(np.abs(a)) if a.size else 0.0
    return float(np.max(np.abs(a - b)) / scale) if scale > 0 else float(np.max(np.abs(b)))


def assert_same_run(python, compiled, rtol: float = 0.0) -> float:
    """Every field of two runs agrees (bitwise at rtol = 0); returns the largest gap."""
    assert python.info["engine"] == "python" and compiled.info["engine"] == "compiled"
    assert python.stop == compiled.stop and python.stopped_leg == compiled.stopped_leg
    assert python.ended_at == compiled.ended_at
    assert python.events == compiled.events
    assert list(python.margin) == list(compiled.margin)
    for run in (python, compiled):  # the log is the every-tick command, thinned
        ticks = np.rint(run.t / run.dt).astype(int)
        inside = ticks < run.control_torque.shape[0]
        np.testing.assert_array_equal(run.control_torque[ticks[inside]],
                                      run.tau_command[inside])
    worst = 0.0
    for name in ARRAYS:
        a, b = getattr(python, name), getattr(compiled, name)
        assert a.shape == b.shape, name
        if rtol == 0.0:  # the same compiled kernels in both loops (the module docstring)
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            gap = _relative(a, b)
            assert gap <= rtol, f"{name} differs by {gap:.3g} (relative)"
            worst = max(worst, gap)
    for leg, value in python.margin.items():
        other = compiled.margin[leg]
        if rtol == 0.0:
            assert value == other, leg
        else:
            assert abs(value - other) <= rtol * max(abs(value), 1.0), leg
    return worst


@pytest.fixture
def same_terms(monkeypatch):
    """The loop's controllers take M and C qd + g from the engine's compiled CRBA/RNEA."""
    forms: dict[int, tuple] = {}
    pending: dict[str, np.ndarray] = {}

    def form(model):
        if id(model) not in forms:
            jinfo, jconst = joint_tables(model)
            tables, consts = pack(jinfo, jconst, np.zeros((0, 3), dtype=np.int64),
                                  np.zeros((0, LINK_WIDTH)), np.zeros((0, ELEMENT_WIDTH)))
            forms[id(model)] = (model, tables, consts, np.array(model.gravity.linear),
                                np.zeros((model.njoints, MODEL_WIDTH)))
        return forms[id(model)]

    def crba(model, data, q, convention):
        pending["M"] = np.zeros((model.nv, model.nv))
        return pending["M"]

    def nle(model, data, q, v):  # the loop calls crba then nle: both filled here
        _, tables, consts, gravity, work = form(model)
        bias = np.zeros(model.nv)
        mass_and_bias(q, v, tables, consts, gravity, work, pending["M"], bias)
        return bias

    monkeypatch.setattr(control_base, "_crba", crba)
    monkeypatch.setattr(control_base, "_nle", nle)


@pytest.fixture(scope="module")
def crab():
    return crab_robot()


def _rough():
    return RoughSeabed(rms=0.03, correlation_length=0.3, seed=1, extent=4.0, resolution=0.05)


def _standing(robot, law="nonsingular", *, terrain=None, current=(0.0, 0.3, 0.0),
              envelope=(0.3, 1.0, 0.03), water=True):
    """A HoldPlan run's parts, fresh: plant, plan, one controller per leg."""
    terrain = _rough() if terrain is None else terrain
    medium = Water(density=1025.0, current=ConstantCurrent(current)) if water else None
    plant = RobotPlant.from_robot(robot, terrain=terrain, water=medium)
    q0 = standing_on_terrain(robot, terrain)
    plan = HoldPlan(robot, q0, buoyancy=plant.buoyancy(q0) if water else None)
    controllers = {name: CONTROLLERS[law](robot.leg(name),
                                          performance=ExponentialPerformance(*envelope),
                                          **ROBOT_GAINS[law]) for name in robot.legs}
    return plant, plan, controllers


def _both(robot, make, duration, **options):
    """The run on each engine; each run's progress calls are in ``info["progress"]``."""
    runs = {}
    for engine in ("python", "compiled"):
        plant, plan, controllers = make()
        calls: list[float] = []
        runs[engine] = simulate_robot(robot, plan, controllers, plant, duration,
                                      engine=engine, progress=calls.append, **options)
        assert runs[engine].info["engine"] == engine
        runs[engine].info["progress"] = calls
    assert runs["python"].info["progress"] == runs["compiled"].info["progress"]
    return runs["python"], runs["compiled"]


def test_standing_in_a_current_on_rough_ground_bitwise(crab, same_terms):
    python, compiled = _both(crab, lambda: _standing(crab), 0.3, log_every=3)
    assert python.stop == StopReason.END and python.kept
    assert_same_run(python, compiled)


def test_standing_as_shipped(crab):
    python, compiled = _both(crab, lambda: _standing(crab), 0.3, log_every=3)
    assert python.stop == StopReason.END
    assert np.any(python.v != compiled.v)  # Pinocchio's terms in one, the compiled in the other
    assert_same_run(python, compiled, AS_SHIPPED["nonsingular"])


@pytest.mark.parametrize("law", KINDS)
def test_every_law_bitwise_and_as_shipped(crab, same_terms, monkeypatch, law):
    python, compiled = _both(crab, lambda: _standing(crab, law), 0.2)
    assert_same_run(python, compiled)
    monkeypatch.undo()  # Pinocchio's model terms again
    python, compiled = _both(crab, lambda: _standing(crab, law), 0.2)
    assert_same_run(python, compiled, AS_SHIPPED[law])


def _walk_scenario():
    """The bundled fault walk, short: a fault (2) at 0.15 s, a brake at 0.25 s."""
    return load_robot_scenario("crab-robot-fault").replace(
        duration=0.4, settle=0.1, landing=False,
        faults=(LegFaultSpec(leg="R2", onset=0.15, effectiveness=0.4, bias=2.0, ramp=0.05),
                LegFaultSpec(leg="L1", onset=0.25, lock="L1_tibia_pitch")))


def test_walking_with_faults_and_a_lock_bitwise(same_terms):
    scenario = _walk_scenario()
    robot = crab_robot()
    assert "L1_tibia_pitch" in robot.joint_names
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0)  # auto: every part compiled
    assert compiled.run.info["engine"] == "compiled" and compiled.metrics["engine"] == "compiled"
    assert any("locked" in e for e in python.run.events)
    assert any("fault on" in e for e in python.run.events)
    assert_same_run(python.run, compiled.run)
    skip = {"real_time_factor", "engine", "plan_seconds"}  # wall and CPU times, the engine

    def untimed(metrics):  # a body layer's measured seconds per solve is a wall time too
        out = {k: v for k, v in metrics.items() if k not in skip}
        if isinstance(out.get("body"), dict):
            out["body"] = {k: v for k, v in out["body"].items() if k != "seconds_per_solve"}
        return out

    assert untimed(python.metrics) == untimed(compiled.metrics)


def test_walking_with_the_integral_law_held_in_stance_bitwise(same_terms):
    """The integral laws' stance hold (integral_hold) is the same tick in both engines."""
    scenario = _walk_scenario().replace(controller="integral", faults=())
    assert scenario.stance_integral == "hold"
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0)
    assert compiled.run.info["engine"] == "compiled"
    assert python.run.info["integral_hold"] == list(python.run.legs)
    assert compiled.run.info["integral_hold"] == list(python.run.legs)
    assert_same_run(python.run, compiled.run)
    # and it held: the same walk integrating in stance is another run
    free = run_robot_walk(scenario.replace(stance_integral="integrate"), clearance_every=0)
    assert "integral_hold" not in free.run.info
    assert np.any(free.run.tau_command != compiled.run.tau_command)


def test_walking_as_shipped():
    scenario = _walk_scenario()
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0, engine="compiled")
    assert_same_run(python.run, compiled.run, AS_SHIPPED["nonsingular"])


@pytest.mark.parametrize("terms", ["same", "shipped"])
def test_envelope_stop_same_tick_leg_and_event(crab, request, terms):
    if terms == "same":
        request.getfixturevalue("same_terms")
    tiny = (0.0, 1.0, 2e-4)  # |e| < 0.2 mrad: the current pushes some leg out in ticks
    python, compiled = _both(crab, lambda: _standing(crab, envelope=tiny), 0.2)
    assert python.stop == StopReason.ENVELOPE and 0.0 < python.ended_at < 0.2
    assert "left its envelope" in python.events[-1]
    assert_same_run(python, compiled, 0.0 if terms == "same" else AS_SHIPPED["nonsingular"])
    assert python.margin[python.stopped_leg] == compiled.margin[compiled.stopped_leg] == 0.0


def test_locks_reach_their_tick():
    """The brake's tick is the loop's: the first n with n dt >= onset - 1e-9."""
    for onset, dt in ((0.0, 1e-3), (0.25, 1e-3), (0.3, 1e-3), (0.1234, 1e-3), (0.7, 2e-3),
                      (1e-10, 1e-3)):
        n = lock_tick(onset, dt)
        assert n * dt >= onset - 1e-9 and (n == 0 or (n - 1) * dt < onset - 1e-9)


def test_brakes_and_faults_on_standing_bitwise(crab, same_terms):
    faults = [leg_fault(crab, "L2", 0.05, effectiveness=0.5, bias=1.0, ramp=0.02)]
    locks = [LockedJoint("R1_coxa_yaw", 0.1), LockedJoint("R1_tibia_pitch", 0.1, torque_limit=5.0)]
    python, compiled = _both(crab, lambda: _standing(crab), 0.2, faults=faults, locks=locks,
                             log_every=1)
    assert sum("locked" in e for e in python.events) == 2
    assert python.info["progress"] == [0.099, 0.199]  # every 100 rows
    assert_same_run(python, compiled)


class _Subclassed(NonsingularPPTSMC):
    pass


class _ShiftedReference(WalkReference):
    def evaluate(self, t):
        q, v, a = super().evaluate(t)
        return q + 0.01, v, a


def test_compiled_names_what_has_no_compiled_form_and_auto_falls_back(crab):
    plant, plan, controllers = _standing(crab, water=False, terrain=FlatTerrain())
    controllers["L2"] = _Subclassed(crab.leg("L2"),
                                    performance=ExponentialPerformance(0.3, 1.0, 0.03))
    with pytest.raises(EngineUnavailableError, match="leg 'L2': the controller _Subclassed"):
        simulate_robot(crab, plan, controllers, plant, 0.01, engine="compiled")
    run = simulate_robot(crab, plan, controllers, plant, 0.01)
    assert run.info["engine"] == "python"

    class _Landing(LandingCorrection):
        def update(self, t, q):
            super().update(t, q)

    plant, plan, controllers = _standing(crab, water=False, terrain=FlatTerrain())
    with pytest.raises(EngineUnavailableError, match="the landing correction _Landing"):
        simulate_robot(crab, plan, controllers, plant, 0.01, engine="compiled",
                       landing=_Landing(crab, plan, FlatTerrain()))

    plant, plan, controllers = _standing(crab, water=False, terrain=FlatTerrain())
    plan.references = dict(plan.references)

    class _Constant(ConstantReference):
        def evaluate(self, t):
            return super().evaluate(t)

    plan.references["R3"] = _Constant(plan.references["R3"].position)
    with pytest.raises(EngineUnavailableError, match="leg 'R3': the reference _Constant"):
        simulate_robot(crab, plan, controllers, plant, 0.01, engine="compiled")

    plant, plan, controllers = _standing(crab, water=False, terrain=FlatTerrain())
    reference = ReferenceRobotPlant.from_robot(crab, terrain=FlatTerrain())
    with pytest.raises(EngineUnavailableError, match="the plant ReferenceRobotPlant"):
        simulate_robot(crab, plan, controllers, reference, 0.01, engine="compiled")
    gusty = RobotPlant.from_robot(crab, terrain=FlatTerrain(), water=Water(
        current=GaussMarkovCurrent(mean=(0.1, 0.0, 0.0), maximum=(0.3, 0.0, 0.0), mu=1.0,
                                   noise=0.01, seed=2)))
    with pytest.raises(EngineUnavailableError, match="the plant RobotPlant"):
        simulate_robot(crab, plan, controllers, gusty, 0.01, engine="compiled")
    assert simulate_robot(crab, plan, controllers, gusty, 0.01).info["engine"] == "python"


def test_a_walk_reference_subclass_is_refused():
    robot = crab_robot(geometry=False)
    terrain = FlatTerrain()
    plan = plan_walk(robot, RobotGait(), BodyCommand(speed=0.05), terrain, 0.2, settle=0.1)
    reference = plan.references["L1"]
    assert reference.kernel_form() is not None
    shifted = _ShiftedReference(reference.leg, reference.joint_names, reference.times,
                                reference.q_nodes, reference.v_nodes, reference.a_nodes)
    assert shifted.kernel_form() is None
    plan.references["L1"] = shifted
    plant = RobotPlant.from_robot(robot, terrain=terrain)
    controllers = {name: NonsingularPPTSMC(robot.leg(name),
                                           performance=ExponentialPerformance(0.3, 1.0, 0.03),
                                           **ROBOT_GAINS["nonsingular"]) for name in robot.legs}
    with pytest.raises(EngineUnavailableError, match="leg 'L1': the reference _Shifted"):
        simulate_robot(robot, plan, controllers, plant, 0.01, engine="compiled")


def test_a_quadruped_standing(same_terms, monkeypatch):
    try:
        robot = example_robot("solo12", geometry=False)
    except OptionalDependencyError as exc:  # pragma: no cover - dependency missing
        pytest.skip(str(exc))
    assert len(robot.legs) == 4

    def make():
        return _standing(robot, terrain=FlatTerrain(), water=False)

    python, compiled = _both(robot, make, 0.3)
    assert python.stop == StopReason.END
    assert_same_run(python, compiled)
    monkeypatch.undo()
    python, compiled = _both(robot, make, 0.3)
    assert_same_run(python, compiled, AS_SHIPPED["nonsingular"])
    assert math.isfinite(compiled.info["real_time_factor"])


def test_divergence_same_tick_and_event(crab, same_terms):
    """Feet 5 cm into the seabed at 10 ms ticks: the contact blows the state up at 20 ms.
    (At 5 ms ticks, this test's until 0.3, the anchored friction holds it: the run ends.)"""
    def make():
        return _standing(crab, "ctpd", terrain=FlatTerrain(), water=False)

    q0 = make()[1].initial_configuration()
    q0[2] -= 0.05
    python, compiled = _both(crab, make, 0.3, dt=0.01, q0=q0, log_every=1)
    assert python.stop == StopReason.DIVERGED and python.ended_at < 0.05
    assert python.events[-1].endswith("the plant's state came out non-finite")
    assert_same_run(python, compiled)


def test_a_failed_law_is_a_diverged_run_on_both_engines(crab, same_terms):
    """A torque that is not finite ends the run as diverged in both engines, its event the
    controller's SimulationError (the same terms: at the edge of overflow, round-off decides
    the tick). A result, not an error (issue 32: kappa = 1e308 was exit 2, no folder)."""
    messages = {}
    for engine in ("python", "compiled"):
        plant, plan, _ = _standing(crab, water=False, terrain=FlatTerrain())
        controllers = {name: CONTROLLERS["ctpd"](
            crab.leg(name), performance=ExponentialPerformance(0.3, 1.0, 0.03),
            kp=1e308, kd=1e308) for name in crab.legs}
        q0 = plan.initial_configuration()
        q0[7] += 0.01  # an error for the gains to blow up
        run = simulate_robot(crab, plan, controllers, plant, 0.05, q0=q0, engine=engine)
        assert run.stop == StopReason.DIVERGED and run.stopped_leg is not None
        messages[engine] = run.events[-1]
    assert messages["python"] == messages["compiled"]
    assert "non-finite torque" in messages["python"]


def test_a_bad_engine_name_is_named(crab):
    plant, plan, controllers = _standing(crab, water=False, terrain=FlatTerrain())
    with pytest.raises(ParameterError, match="engine must be one of auto, compiled, python, "
                       "got 'numba'"):
        simulate_robot(crab, plan, controllers, plant, 0.01, engine="numba")


def test_walk_cli_engine_option(tmp_path, capsys):
    """``uwrctl walk --engine`` runs the loop on that engine and says which ran; a bad name
    is a usage error (exit 2)."""
    from uwrctl_pin import cli

    args = ["walk", "crab-robot-walk", "--duration", "1.1", "--no-replay"]
    for engine in ("compiled", "python"):
        status = cli.main(args + ["--engine", engine, "--out", str(tmp_path / engine)])
        assert status in (0, 1) and f"({engine} engine)" in capsys.readouterr().out
    assert cli.main(args + ["--engine", "numba"]) == 2
    assert "invalid choice: 'numba'" in capsys.readouterr().err


def test_a_walk_across_fault_tables_bitwise(same_terms):
    """1.6 s: the fault tables' chunk ends at 1 s, inside a fault's ramp; a brake after it."""
    scenario = load_robot_scenario("crab-robot-rough").replace(
        duration=1.6, settle=0.5, landing=False, controller="integral",
        faults=(LegFaultSpec(leg="L3", onset=0.95, effectiveness=0.5, bias=-1.5, ramp=0.1),
                LegFaultSpec(leg="R1", onset=1.2345, lock="R1_femur_pitch")))
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0, engine="compiled")
    assert any("locked" in e for e in python.run.events)
    assert_same_run(python.run, compiled.run)


def _landing_walk():
    """The rough walk in a cross-current, 2 s: the body drifts, the landings move."""
    return load_robot_scenario("crab-robot-rough").replace(duration=2.0, settle=0.5)


def test_walking_with_the_landing_correction_bitwise(same_terms):
    scenario = _landing_walk()
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0)
    assert compiled.run.info["engine"] == "compiled"
    assert_same_run(python.run, compiled.run)
    # The correction acted: its references are not the plan's alone.
    plain = run_robot_walk(scenario.replace(landing=False), clearance_every=0)
    assert np.max(np.abs(plain.run.q_d - compiled.run.q_d)) > 1e-4


def test_walking_with_the_path_hold_bitwise(same_terms):
    """Across a strong current on a rough seabed the walk holds its path (the landing
    correction's path hold, robot_walk.holds_path): the same run in both loops."""
    scenario = load_robot_scenario("crab-robot-walk").replace(
        duration=2.0, settle=0.5, terrain="rough:rms=0.02,length=0.3,seed=2",
        current=(0.6315, 0.0, 0.0))
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0, engine="compiled")
    assert compiled.run.info["engine"] == "compiled"
    assert_same_run(python.run, compiled.run)


def test_walking_with_the_landing_correction_as_shipped():
    scenario = _landing_walk()
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0, engine="compiled")
    assert_same_run(python.run, compiled.run, AS_SHIPPED["nonsingular"])


@pytest.mark.parametrize("every", [1, 7])
def test_the_body_layer_compiled_bitwise(same_terms, every):
    """The body layer in the compiled loop: solved in Python on the ticks 0, every, ...
    from the state before the tick, held by the kernel in between; the same run."""
    from uwrctl_pin.scenario.body import BodySpec

    scenario = load_robot_scenario("crab-robot-walk").replace(
        duration=0.35, settle=0.1, body=BodySpec(controller="qp", every=every))
    python = run_robot_walk(scenario, clearance_every=0, engine="python")
    compiled = run_robot_walk(scenario, clearance_every=0, engine="compiled")
    assert python.run.info["engine"] == "python"
    assert compiled.run.info["engine"] == "compiled"
    assert_same_run(python.run, compiled.run)
    solves = -(-350 // every)  # ticks 0, every, ... below 350
    assert python.run.info["body"]["solves"] == compiled.run.info["body"]["solves"] == solves
    # the body layer acts: its torques are not the plan's stance table's
    planned = run_robot_walk(scenario.replace(body=BodySpec()), clearance_every=0,
                             engine="compiled")
    assert not np.array_equal(planned.run.tau_command, compiled.run.tau_command)
