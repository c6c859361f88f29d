"""The compiled engine of simulate gives the Python loop's logs, events and metrics.

Every bundled scenario (air, water and the walking rig) and five random serial legs, every
controller:
``engine="compiled"`` and ``engine="python"`` agree to 1e-12 relative (each logged signal
against its largest magnitude; every metric but the wall times). A part without a compiled
form falls back to Python under ``auto`` and is named under ``compiled``; a subclass of a
built-in class is never bypassed.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest

import uwrctl_pin.scenario.spec as scenario_module
from uwrctl_pin import paper_leg, serial_leg
from uwrctl_pin.control import ASMC, NonsingularPPTSMC
from uwrctl_pin.effects.water.effect import joint_tables
from uwrctl_pin.effects.water.kernel import ELEMENT_WIDTH, LINK_WIDTH, pack
from uwrctl_pin.exceptions import EngineUnavailableError, ParameterError
from uwrctl_pin.legs import EXAMPLE_ROBOTS
from uwrctl_pin.scenario.spec import generic_scenario, load_scenario, run_scenario
from uwrctl_pin.sim import engine_kernels as ek
from uwrctl_pin.sim.engine import Engine
from uwrctl_pin.sim.references import SinusoidReference
from uwrctl_pin.sim.simulator import SimulationSettings, simulate

CONTROLLERS = ("nonsingular", "integral", "asmc", "aftsmc", "ctpd")
SIGNALS = ("q", "v", "q_d", "v_d", "e", "bound", "tau", "tau_applied")
TIMES = ("wall_time", "time_per_step")
CONTACT_METRICS = ("peak_contact_force", "peak_normal_force", "mean_stance_normal_force",
                   "max_penetration", "slip_distance", "max_friction_ratio")
RTOL = 1e-12
#: Random legs and the sweep's 6 s runs: the engines' model terms differ by round-off
#: (the compiled ABA from Pinocchio's aba by up to ~5e-13 relative at p = 12, see
#: test_model_terms_are_pinocchios), which the sliding-mode loops amplify over a run
#: (measured: up to 8e-11 on the random legs, 7.7e-8 for AFTSMC on paper-4.3 over 6 s,
#: docs/performance.md); there the logs agree to this.
LOOSE = 1e-7


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.max(np.abs(a)) if a.size else 0.0
    return float(np.max(np.abs(a - b)) / scale) if scale > 0 else float(np.max(np.abs(b)))


def _same_numbers(x, y, rtol: float = RTOL) -> bool:
    if isinstance(x, float) and isinstance(y, float):
        if (np.isnan(x) and np.isnan(y)) or x == y:
            return True
        return abs(x - y) <= rtol * max(abs(x), abs(y), 1e-300)
    if isinstance(x, list) and isinstance(y, list):  # per-joint metrics (tau_limit_ratio)
        return len(x) == len(y) and all(_same_numbers(a, b, rtol)
                                        for a, b in zip(x, y, strict=True))
    return x == y


def assert_same_run(python, compiled, label: str, rtol: float = RTOL,
                    extras_rtol: float | None = None) -> None:
    """Logs, extras, events and metrics of two results agree (see the module docstring);
    the extras to ``extras_rtol`` when given (else rtol)."""
    assert python.info["engine"] == "python" and compiled.info["engine"] == "compiled"
    assert python.t.shape == compiled.t.shape, label
    for name in SIGNALS:
        gap = _relative(getattr(python, name), getattr(compiled, name))
        assert gap <= rtol, f"{label}: {name} differs by {gap:.3g} (relative)"
    assert list(python.extras) == list(compiled.extras), label
    for name, value in python.extras.items():
        assert _relative(value, compiled.extras[name]) <= (extras_rtol or rtol), \
            f"{label}: extras {name}"
    assert [e.to_dict() for e in python.events] == [e.to_dict() for e in compiled.events], label
    keys = [k for k in python.metrics if k not in TIMES]
    assert keys == [k for k in compiled.metrics if k not in TIMES], label
    for key in keys:
        # the contact's metrics are of the contact's extras (walking/metrics.py)
        tolerance = (extras_rtol or rtol) if key in CONTACT_METRICS else rtol
        assert _same_numbers(python.metrics[key], compiled.metrics[key], tolerance), (
            f"{label}: metric {key}: {python.metrics[key]!r} != {compiled.metrics[key]!r}")


def _both(monkeypatch, scenario, **kwargs):
    results = {}
    for engine in ("python", "compiled"):
        monkeypatch.setattr(scenario_module, "simulate", functools.partial(simulate,
                                                                           engine=engine))
        results[engine] = run_scenario(scenario, **kwargs)
    return results["python"], results["compiled"]


def _slider_arm() -> pin.Model:
    """A prismatic joint under two unaligned revolute ones, with armature."""
    model = pin.Model()
    rng = np.random.default_rng(5)
    parent = 0
    for k, joint in enumerate((pin.JointModelPZ(), pin.JointModelRX(),
                               pin.JointModelRevoluteUnaligned(np.array([0.6, 0.0, 0.8])))):
        placement = pin.SE3(pin.exp3(rng.uniform(-1, 1, 3)), rng.uniform(-0.3, 0.3, 3))
        parent = model.addJoint(parent, joint, placement, f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    model.armature[:] = [0.1, 0.02, 0.05]
    return model


@pytest.mark.parametrize("model", [paper_leg().model, serial_leg(6).model,
                                   serial_leg(12, axes="zyx").model, _slider_arm()],
                         ids=["paper", "chain6", "chain12", "slider-arm"])
def test_model_terms_are_pinocchios(model):
    """The engine's CRBA and RNEA give Pinocchio's crba and nonLinearEffects."""
    jinfo, jconst = joint_tables(model)
    tables, consts = pack(jinfo, jconst, np.zeros((0, 3), dtype=np.int64),
                          np.zeros((0, LINK_WIDTH)), np.zeros((0, ELEMENT_WIDTH)))
    nv = model.nv
    work = np.zeros((model.njoints, ek.MODEL_WIDTH))
    M, bias = np.zeros((nv, nv)), np.zeros(nv)
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, nv), rng.uniform(-3, 3, nv)
        ek.mass_and_bias(q, v, tables, consts, model.gravity.linear.copy(), work, M, bias)
        upper = pin.crba(model, data, q)
        expected = np.triu(upper) + np.triu(upper, 1).T
        assert np.allclose(M, expected, rtol=0, atol=1e-13 * np.max(np.abs(expected)))
        nle = pin.nonLinearEffects(model, data, q, v)
        assert np.allclose(bias, nle, rtol=0, atol=1e-13 * np.max(np.abs(nle)))


def _terms_model(name: str) -> pin.Model:
    """The named test model, or the leg of an example-robot-data robot (its Pinocchio model)."""
    import uwrctl_pin

    makers = {"paper": lambda: paper_leg().model,
              "chain12": lambda: serial_leg(12, axes="zyx").model, "slider-arm": _slider_arm}
    if name in makers:
        return makers[name]()
    try:
        leg = uwrctl_pin.example_robot_leg(name, geometry=False)
    except uwrctl_pin.OptionalDependencyError as exc:  # pragma: no cover - dependency missing
        pytest.skip(str(exc))
    if not leg.identity_configuration:
        pytest.skip(f"{name}: continuous joints (the engine refuses them)")
    return leg.model


@pytest.mark.parametrize("name", ["paper", "chain12", "slider-arm",
                                  *sorted(EXAMPLE_ROBOTS)])
def test_terms_from_the_plants_forward_pass_are_the_same_bits(name):
    """A lone controller on the plant's own model takes its M and C qd + g from the plant's
    forward pass (aba_forward_terms, then the backward pass of mass_and_bias): the same
    bits as mass_and_bias's own, and the plant's forward pass is unchanged by it; on the
    test models and the leg of every example-robot-data robot."""
    model = _terms_model(name)
    from uwrctl_pin.effects.water.kernel import (
        ENV_WIDTH,
        WORK_WIDTH,
        aba_forward,
        aba_forward_terms,
    )

    jinfo, jconst = joint_tables(model)
    tables, consts = pack(jinfo, jconst, np.zeros((0, 3), dtype=np.int64),
                          np.zeros((0, LINK_WIDTH)), np.zeros((0, ELEMENT_WIDTH)))
    nv, nj = model.nv, model.njoints
    gravity = model.gravity.linear.copy()
    env = np.zeros(ENV_WIDTH)
    env[1:4] = gravity
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, nv), rng.uniform(-3, 3, nv)
        own, shared = np.zeros((nj, ek.MODEL_WIDTH)), np.full((nj, ek.MODEL_WIDTH), np.nan)
        M, bias = np.zeros((nv, nv)), np.zeros(nv)
        ek.mass_and_bias(q, v, tables, consts, gravity, own, M, bias)
        plain, with_terms = np.zeros((nj, WORK_WIDTH)), np.zeros((nj, WORK_WIDTH))
        aba_forward(v, q, tables, consts, env.copy(), plain)
        aba_forward_terms(v, q, tables, consts, env.copy(), with_terms, shared)
        # exact by construction: numba kernels (fastmath off: no reassociation, no FMA
        # contraction) doing the same operations in the same order
        np.testing.assert_array_equal(with_terms, plain)
        M2, bias2 = np.full((nv, nv), np.nan), np.full(nv, np.nan)
        ek.model_terms_backward(tables, consts, shared, M2, bias2)
        np.testing.assert_array_equal(M2, M)
        np.testing.assert_array_equal(bias2, bias)


def test_terms_are_shared_only_with_the_plants_own_model(monkeypatch):
    """The shared forward pass is taken on the nominal plant (air and water), not on a
    perturbed plant (a sweep's), another gravity or the walking rig; taking it changes no
    bit of a run."""
    import uwrctl_pin.sim.simulator as simulator_module
    from uwrctl_pin.effects.water import WaterEffect, water_preset
    from uwrctl_pin.plants.pinocchio import PinocchioPlant
    from uwrctl_pin.sim import engine as engine_module

    leg = paper_leg()

    def in_water() -> PinocchioPlant:
        return PinocchioPlant(leg, effects=[WaterEffect(water_preset("seawater",
                                                                     (0.3, 0.0, 0.0)))])
    scenario = generic_scenario(leg, duration=0.3, fault_time=0.15)

    def shares(plant) -> bool:
        run = engine_module.compiled_run(scenario.make_controller("nonsingular"),
                                         scenario.reference, scenario.disturbance, plant)
        return run.shared_terms

    assert shares(PinocchioPlant(leg)) and shares(in_water())
    heavier, tilted = leg.model.copy(), leg.model.copy()
    inertia = heavier.inertias[2]
    heavier.inertias[2] = pin.Inertia(inertia.mass * 1.1, inertia.lever, inertia.inertia)
    tilted.gravity.linear = np.array([0.5, 0.0, -9.8])
    assert not shares(PinocchioPlant(leg.with_model(heavier)))
    assert not shares(PinocchioPlant(leg.with_model(tilted)))
    seen = []

    def recording(run, *args, **kwargs):
        seen.append(run.shared_terms)
        return engine_module.run_compiled(run, *args, **kwargs)

    monkeypatch.setattr(simulator_module, "run_compiled", recording)
    rig = load_scenario("crab-walk")
    run_scenario(dataclasses.replace(rig, settings=dataclasses.replace(rig.settings,
                                                                         duration=0.01)))
    assert seen == [False]
    monkeypatch.undo()

    def run(share: bool, plant):
        if not share:
            monkeypatch.setattr(engine_module, "_shares_terms", lambda *args: False)
        result = simulate(scenario.make_controller("integral"), scenario.reference,
                          scenario.q0, scenario.v0, settings=scenario.settings,
                          faults=scenario.faults, disturbance=scenario.disturbance,
                          plant=plant, engine="compiled")
        monkeypatch.undo()
        return result

    for make in (in_water, lambda: PinocchioPlant(leg, substeps=3)):
        shared, own = run(True, make()), run(False, make())
        # exact: the shared terms are mass_and_bias's bits (the test above)
        for name in SIGNALS:
            np.testing.assert_array_equal(getattr(shared, name), getattr(own, name),
                                          err_msg=name)


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.1-water",
                                  "paper-4.3-water", "crab-leg-water"])
def test_bundled_scenarios_same_run(monkeypatch, name):
    scenario = load_scenario(name)
    for controller in CONTROLLERS:
        python, compiled = _both(monkeypatch, scenario, controller=controller, duration=0.6)
        assert_same_run(python, compiled, f"{name} / {controller}")


def test_fault_and_violation_events_same(monkeypatch):
    """A fault beyond what ASMC absorbs: bound violations logged the same; a PPTSMC run ends
    at the same tick with the same events."""
    scenario = load_scenario("paper-4.3")

    fault = dataclasses.replace(scenario.faults[0], onset=0.3, effectiveness=0.05,
                                bias=(80.0, -60.0))
    harsh = dataclasses.replace(scenario, faults=[fault])
    for controller in ("asmc", "nonsingular"):
        python, compiled = _both(monkeypatch, harsh, controller=controller, duration=1.5)
        kinds = {e.kind for e in python.events}
        assert "bound_violation" in kinds, controller
        assert_same_run(python, compiled, controller)


def _walking_variant(kind: str):
    """crab-walk and the variants its options build: dry, on a still seabed, another leg."""
    import tomllib
    from pathlib import Path

    from uwrctl_pin.scenario.spec import parse_scenario

    if kind == "crab-walk":
        return load_scenario("crab-walk")
    if kind == "solo-rig":  # solo's front leg on the rig sized from its own stance, in air
        from uwrctl_pin import example_robot_leg
        from uwrctl_pin.walking.stance import default_stance, stance_gait

        joints = ["FL_HFE", "FL_KFE"]
        leg = example_robot_leg("solo", joints=joints, geometry=False)
        gait = stance_gait(default_stance(leg), period=0.3)
        data = {"name": "walk-solo", "leg": {"robot": "solo", "joints": joints},
                "initial": {"q": [0.0] * leg.p},
                "reference": {"amplitude": 0.0, "frequency": 1.0},
                "performance": {"b1": 0.15, "b2": 1.0, "b3": 0.05},
                "disturbance": {"type": "none"},
                "simulation": {"duration": 1.0, "dt": 0.001, "substeps": 2},
                "gait": {"step": gait.step, "height": gait.height, "period": 0.3,
                         "nodes": 120},
                "contact": {}, "rig": {}, "controller": {"name": "integral",
                                                         "switching": "tanh"}}
        scenario = dataclasses.replace(parse_scenario(data, "<solo-rig>"), leg=leg)
    else:
        path = Path(scenario_module.__file__).parent / "bundled" / "crab-walk.toml"
        data = tomllib.loads(path.read_text())
        if kind == "dry":
            del data["water"]
            data["rig"]["buoyancy"] = 0.0
        else:  # "still": no treadmill
            data["rig"]["treadmill"] = False
        return parse_scenario(data, f"<crab-walk {kind}>")  # crab-walk's own start
    reference = scenario.world["gait"].gait_reference(scenario.build_leg())
    q0, v0 = reference.evaluate(0.0)[:2]
    return dataclasses.replace(scenario, q0=q0, v0=v0)


#: Where the logs agree to less than RTOL. With water the plant's stage is the Python
#: plant's to 1e-12 (test_rig_stage_is_the_python_plant; the same bits with this checkout's
#: Pinocchio build, the contact kinematics apart), so mainly the controller's model
#: terms differ (the engine's CRBA/RNEA against Pinocchio's crba and nonLinearEffects,
#: ~1e-16): the integral PPTSMC on crab-walk amplifies them on one tick (t = 0.407 s, near
#: s = 0) to 1.3e-11 relative in its torque and 2.8e-11 in the slip speed (the state within
#: 6e-15, every other tick within 1e-12). Dry, the Python plant solves with Pinocchio's aba
#: and the compiled one with Featherstone's ABA in the world convention (round-off apart, as
#: on the random legs); measured here within 7.7e-13 (solo, ASMC), so RTOL holds with
#: little margin (1.2e-12 was seen on dry crab-walk from a start 1e-9 away).
RIG_TOLERANCE = {("crab-walk", "integral"): 1e-10}
#: The contact's extras (0.2: the anchored friction). A stance foot's tangential force is
#: k_t (1e4-1e5 N/m) times its stretch, a difference of positions, so a position's
#: round-off (the Python contact's Pinocchio kinematics, the kernel's own) is ~1e-12 N;
#: and a foot the treadmill carries slips at |v - w|, the difference of two ~0.1 m/s
#: speeds, a thousand times below them. Measured (0.6 s, every law): the slip speed within
#: 5.5e-12 relative (dry, CTPD), the contact force 1.1e-12 (solo, CTPD), the logged states
#: within 1.6e-13 (the signals keep RTOL).
RIG_CONTACT_TOLERANCE = 1e-11


@pytest.mark.parametrize("kind", ["crab-walk", "dry", "still", "solo-rig"])
def test_walking_rig_same_run(monkeypatch, kind):
    """The walking rig (a gait's Hermite reference, the passive slider, Hunt-Crossley
    contact with the treadmill, the rig's stop and buoyancy, water) runs compiled under auto
    and gives the Python loop's logs, contact and rig extras, events and metrics."""
    scenario = _walking_variant(kind)
    for controller in CONTROLLERS:
        python, compiled = _both(monkeypatch, scenario, controller=controller, duration=0.6)
        assert {"contact_force", "contact_slip", "rig_support_force",
                "passive_q"} <= set(compiled.extras), kind
        rtol = RIG_TOLERANCE.get((kind, controller), RTOL)
        assert_same_run(python, compiled, f"{kind} / {controller}", rtol,
                        max(rtol, RIG_CONTACT_TOLERANCE))
    monkeypatch.setattr(scenario_module, "simulate", simulate)
    assert run_scenario(scenario, duration=0.05).info["engine"] == "compiled"


def test_walking_rig_fault_events_same(monkeypatch):
    """A fault (2) beyond what the laws absorb on the rig: a PPTSMC run ends at the same tick
    with the same events (its failed tick replayed on the actuated joints, not the
    slider), ASMC logs the same bound violations. The logs to 1e-11: PPTSMC losing track
    amplifies the round-off of the anchored friction's force (RIG_CONTACT_TOLERANCE) to
    1.0e-12 in its torque and 3.7e-12 in the water's terms (the state within 1.1e-14)."""
    fault = dataclasses.replace(load_scenario("paper-4.3").faults[0], onset=0.2,
                                effectiveness=0.02, bias=(0.0, 5.0, -5.0))
    harsh = dataclasses.replace(load_scenario("crab-walk"), faults=(fault,))
    for controller in ("nonsingular", "asmc"):
        python, compiled = _both(monkeypatch, harsh, controller=controller, duration=0.5)
        kinds = {e.kind for e in python.events}
        assert "bound_violation" in kinds, controller
        assert ("tracking_lost" in kinds) == (controller == "nonsingular"), controller
        assert_same_run(python, compiled, controller, 1e-11)


@pytest.mark.parametrize("medium", ["water", "dry"])
def test_rig_stage_is_the_python_plant(medium):
    """The compiled RK4 stage (ABA with water, the contact's J^T f, the slider) steps the
    crab-walk plant as the Python PinocchioPlant does under random torques: to 1e-12 with
    water (the same ABA kernel; the contact's kinematics Pinocchio's in Python, the kernel's
    compiled: the same bits on one build, round-off on another), to round-off dry
    (Pinocchio's aba there)."""
    from uwrctl_pin.effects.contact import advance_slip
    from uwrctl_pin.effects.water.kernel import ENV_WIDTH, WORK_WIDTH
    from uwrctl_pin.plants import kernels as pk
    from uwrctl_pin.plants.leg_kernel import leg_rk4_stage
    from uwrctl_pin.scenario.world import build_plant

    scenario = _walking_variant("crab-walk" if medium == "water" else "dry")
    leg = scenario.build_leg()
    plants = [build_plant(scenario.world, leg, scenario.settings) for _ in range(2)]
    for plant in plants:
        plant.reset(0.0, scenario.q0, scenario.v0)
    python, compiled = plants
    forms = {effect.name: effect.kernel_form() for effect in compiled.effects}
    model = compiled.leg.model
    if medium == "water":
        stage = [forms["water"][k] for k in ("tables", "consts", "env", "work", "parts")]
    else:
        jinfo, jconst = joint_tables(model)
        tables, consts = pack(jinfo, jconst, np.zeros((0, 3), dtype=np.int64),
                              np.zeros((0, LINK_WIDTH)), np.zeros((0, ELEMENT_WIDTH)))
        env = np.zeros(ENV_WIDTH)
        env[1:4] = model.gravity.linear
        stage = [tables, consts, env, np.zeros((model.njoints, WORK_WIDTH)),
                 np.zeros((4, model.nv))]
    contact, rig = forms["contact"], forms["rig"]
    rk = compiled.kernel_form()["rk"]
    rng = np.random.default_rng(0)
    dt, substeps = scenario.settings.dt, compiled.substeps
    touched = 0
    for n in range(400):
        tau = rng.uniform(-3.0, 3.0, compiled.p)
        python.step(n * dt, tau, dt)
        rk[pk.RK_TORQUE, compiled.actuated_index] = tau
        for _ in range(substeps):
            for i in range(4):
                leg_rk4_stage(i, dt / substeps, rk, rk[pk.RK_Q if i == 0 else pk.RK_QS],
                              *stage, *(contact[k] for k in ("joints", "points", "law",
                                                             "plane", "state")),
                              rig["slider"], rig["state"])
        advance_slip(contact["state"], dt)
        touched += python.signals()["contact_normal_force"][0] > 0
    assert touched > 100  # the foot pressed on the seabed, the stop or the load acted
    expected, got = python.signals(), compiled.signals()
    states = zip(python.full_state, compiled.full_state, strict=True)
    # Water: the same ABA kernel, but the Python contact reads Pinocchio's frame placement
    # and Jacobian (C++, whose build may fuse multiply-adds), the stage its own; dry: also
    # Pinocchio's aba against the kernel's ABA. Round-off either way (1e-11 for the signals:
    # a contact force is of a depth, a difference of positions).
    for a, b in states:
        assert _relative(a, b) <= RTOL
    for name, value in expected.items():
        assert _relative(value, got[name]) <= 1e-11, name


def test_walking_rig_falls_back_and_is_refused(monkeypatch):
    """A subclass of the contact effect, the rig's slider or the gait reference is never
    bypassed: auto runs Python (its own methods run), compiled names it."""
    import uwrctl_pin.scenario.sections.walking as walking_section
    from uwrctl_pin.effects.contact import SeabedContact
    from uwrctl_pin.effects.rig import RigSlider
    from uwrctl_pin.scenario.world import build_plant, world_reference
    from uwrctl_pin.walking.reference import GaitReference

    calls = []

    class CountedContact(SeabedContact):
        def generalized_force(self, *args):
            calls.append(1)
            return super().generalized_force(*args)

    class StifferStop(RigSlider):
        def generalized_force(self, *args):
            return 2.0 * super().generalized_force(*args)

    scenario = load_scenario("crab-walk")
    for name, cls in (("contact", CountedContact), ("rig", StifferStop)):
        with monkeypatch.context() as patch:
            patch.setattr(walking_section, cls.__mro__[1].__name__, cls)
            patch.setattr(scenario_module, "simulate", simulate)
            result = run_scenario(scenario, duration=0.05)
            assert result.info["engine"] == "python"
            patch.setattr(scenario_module, "simulate",
                          functools.partial(simulate, engine="compiled"))
            with pytest.raises(EngineUnavailableError,
                               match=f"effect '{name}' \\({cls.__name__}\\)"):
                run_scenario(scenario, duration=0.05)
    assert len(calls) >= 4 * 2 * 50  # every stage of every tick of the auto run

    class Lifted(GaitReference):
        def evaluate_into(self, t, q_d, v_d, a_d):
            super().evaluate_into(t, q_d, v_d, a_d)
            q_d += 0.001

    leg = scenario.build_leg()
    gait = world_reference(scenario.world, leg, scenario.reference)
    lifted = Lifted(leg, gait.path, nodes=40)  # the default foot: the tip, as the gait
    controller = scenario.make_controller(None)
    settings = SimulationSettings(duration=0.05, substeps=2)
    result = simulate(controller, lifted, scenario.q0, scenario.v0, settings=settings,
                      plant=build_plant(scenario.world, leg, settings))
    assert result.info["engine"] == "python"
    assert np.allclose(result.q_d[3], gait.evaluate(result.t[3])[0] + 0.001, atol=1e-4)
    with pytest.raises(EngineUnavailableError, match="reference Lifted"):
        simulate(scenario.make_controller(None), lifted, scenario.q0, scenario.v0,
                 settings=settings, plant=build_plant(scenario.world, leg, settings),
                 engine="compiled")


def _random_legs():
    rng = np.random.default_rng(2026)
    legs = []
    for k in range(5):
        n = int(rng.integers(2, 7))
        axes = "".join(rng.choice(list("xyz"), size=3))
        legs.append(serial_leg(n, axes=axes, total_length=float(rng.uniform(0.4, 1.5)),
                               total_mass=float(rng.uniform(0.5, 5.0)), name=f"random{k}"))
    return legs


@pytest.mark.parametrize("leg", _random_legs(), ids=lambda leg: leg.name)
def test_random_legs_same_run(monkeypatch, leg):
    # 0.15 s, the fault at 0.05 s: the two engines' ABA differ by round-off (1e-15) and a
    # sliding-mode loop amplifies it; over longer runs a one-ulp difference in s at s ~ 0
    # flips the paper's sgn on one tick in one engine only (seen: 1.2e-4 on random1 with the
    # integral law after 0.2 s). The bundled scenarios below are compared over longer runs.
    scenario = generic_scenario(leg, duration=0.15, fault_time=0.05)
    for controller in CONTROLLERS:
        python, compiled = _both(monkeypatch, scenario, controller=controller)
        assert_same_run(python, compiled, f"{leg.name} / {controller}", 1e-10)


def _paper_parts():
    leg = paper_leg()
    reference = SinusoidReference([0.3, 0.2], [1.5, 3.0], offset=[0.2, 0.3])
    return leg, reference, np.array([0.25, 0.35])


def test_engine_names_and_record():
    leg, reference, q0 = _paper_parts()
    settings = SimulationSettings(duration=0.05)
    for engine in (Engine.COMPILED, "compiled", "auto"):
        result = simulate(NonsingularPPTSMC(leg), reference, q0, settings=settings,
                          engine=engine)
        assert result.info["engine"] == "compiled"
    with pytest.raises(ParameterError, match="'fast'"):
        simulate(NonsingularPPTSMC(leg), reference, q0, settings=settings, engine="fast")


def test_subclasses_are_never_bypassed():
    """A subclass of a built-in controller or reference runs in Python under auto (its own
    methods run) and is refused, by name, under compiled."""
    leg, reference, q0 = _paper_parts()
    settings = SimulationSettings(duration=0.05)
    calls = []

    class Counted(ASMC):
        def update(self, *args, **kwargs):
            calls.append(1)
            return super().update(*args, **kwargs)

    class Shifted(SinusoidReference):
        def evaluate(self, t):
            q, v, a = super().evaluate(t)
            return q + 0.01, v, a

    result = simulate(Counted(leg), reference, q0, settings=settings)
    # Every tick called the subclass's update (reset's warm-up calls it twice more).
    assert result.info["engine"] == "python" and len(calls) >= settings.steps
    with pytest.raises(EngineUnavailableError, match="controller Counted"):
        simulate(Counted(leg), reference, q0, settings=settings, engine="compiled")
    shifted = Shifted([0.3, 0.2], [1.5, 3.0], offset=[0.2, 0.3])
    result = simulate(ASMC(leg), shifted, q0, settings=settings)
    assert result.info["engine"] == "python"
    assert np.allclose(result.q_d[1], shifted.evaluate(result.t[1])[0])
    with pytest.raises(EngineUnavailableError, match="reference Shifted"):
        simulate(ASMC(leg), shifted, q0, settings=settings, engine="compiled")


def test_monitor_sees_the_same_ticks():
    """progress and monitor are called after the same ticks with the same logs."""
    leg, reference, q0 = _paper_parts()
    settings = SimulationSettings(duration=0.35)
    seen = {}
    for engine in ("python", "compiled"):
        calls = []
        simulate(ASMC(leg), reference, q0, settings=settings, engine=engine,
                 monitor=lambda n, e, tau, calls=calls: calls.append((n, e[-1].copy())),
                 progress=lambda f, calls=calls: calls.append(f))
        seen[engine] = calls
    assert len(seen["python"]) == len(seen["compiled"]) > 100
    for a, b in zip(seen["python"], seen["compiled"], strict=True):
        if isinstance(a, tuple):
            assert a[0] == b[0] and np.allclose(a[1], b[1], rtol=RTOL, atol=0)
        else:
            assert a == b


#: Metrics of the torque's rate, which a sign-switching law makes chatter: they amplify the
#: engines' round-off most (run 1 of the spec: 7e-4 relative on ``chattering``, every other
#: metric of its row within 1e-12; docs/performance.md).
RATE_METRICS = ("chattering", "max_torque_rate", "rms_torque_rate")


def test_sweep_rows_same(monkeypatch):
    """Runs of docs/sweeps/robustness-paper.toml (6 s, a perturbed plant): the same rows.

    Every value to 1e-12 relative but the torque-rate metrics (to LOOSE).
    """
    from pathlib import Path

    from uwrctl_pin.sweep import runner as sweep
    from uwrctl_pin.sweep.spec import load_sweep_spec

    spec = load_sweep_spec(Path(__file__).parents[1] / "docs/sweeps/robustness-paper.toml")
    for run_id in (0, 2, 3, 4, 5):
        rows = {}
        for engine in ("python", "compiled"):
            monkeypatch.setattr(scenario_module, "simulate",
                                functools.partial(simulate, engine=engine))
            rows[engine] = sweep.run_one(spec, run_id)
        assert list(rows["python"]) == list(rows["compiled"])
        for key, value in rows["python"].items():
            if key in ("wall_time", "sim_time", *TIMES):
                continue
            rtol = LOOSE if key in RATE_METRICS else RTOL
            assert _same_numbers(value, rows["compiled"][key], rtol), (run_id, key)


def test_manifest_records_the_engine(tmp_path):
    import json

    from uwrctl_pin.results.folders import write_run

    leg, reference, q0 = _paper_parts()
    settings = SimulationSettings(duration=0.05)
    for engine in ("python", "compiled"):
        result = simulate(ASMC(leg), reference, q0, settings=settings, engine=engine)
        paths = write_run(result, tmp_path / engine, figures=False)
        manifest = json.loads(paths["manifest"].read_text())
        assert manifest["engine"] == engine and manifest["info"]["engine"] == engine


@pytest.mark.filterwarnings("ignore:overflow encountered")  # the diverged run's metrics
def test_saturation_and_divergence_same():
    """Clipped ticks, a non-finite torque on the first tick and a diverging plant: the same
    events and metrics from both engines."""
    from uwrctl_pin.control import ComputedTorquePD

    leg, reference, q0 = _paper_parts()
    cases = {
        "saturated": (lambda: NonsingularPPTSMC(leg, kappa=300.0),
                      SimulationSettings(duration=0.3, saturate=True)),
        "torque": (lambda: NonsingularPPTSMC(leg, kappa=1e308),
                   SimulationSettings(duration=0.1)),
        "plant": (lambda: ComputedTorquePD(leg, kp=1e150, kd=1e150),
                  SimulationSettings(duration=0.1)),
    }
    kinds = {}
    for label, (make, settings) in cases.items():
        python = simulate(make(), reference, q0 + 0.02, settings=settings, engine="python")
        compiled = simulate(make(), reference, q0 + 0.02, settings=settings,
                            engine="compiled")
        assert_same_run(python, compiled, label)
        kinds[label] = {e.kind for e in python.events}
    assert "saturation" in kinds["saturated"]
    assert "tracking_lost" in kinds["torque"] and "tracking_lost" in kinds["plant"]


def test_two_controllers_on_one_plant_are_two_legs():
    """The robot's construction: two controllers on the slices of one plant holding two
    copies of the paper leg give, bit for bit, the two single-leg compiled runs."""
    from uwrctl_pin import Leg
    from uwrctl_pin.plants.pinocchio import PinocchioPlant
    from uwrctl_pin.sim import kernels
    from uwrctl_pin.sim.disturbances import NoDisturbance
    from uwrctl_pin.sim.engine import compiled_segments, run_compiled

    leg = paper_leg()
    twin = leg.model.copy()
    for j in range(1, twin.njoints):
        twin.names[j] = f"{twin.names[j]}_b"
    for i in range(1, len(twin.frames)):
        frame = twin.frames[i]
        frame.name = f"{frame.name}_b"
        twin.frames[i] = frame
    both = pin.appendModel(leg.model, twin, 0, pin.SE3.Identity())
    both.gravity = leg.model.gravity
    robot = Leg.from_model(both, name="two-legs")
    references = (SinusoidReference([0.3, 0.2], [1.5, 3.0], offset=[0.2, 0.3]),
                  SinusoidReference([0.25, 0.1], [2.0, 1.0], phase=[0.3, 0.0],
                                    offset=[0.1, 0.4]))
    starts = (np.array([0.25, 0.35]), np.array([0.05, 0.5]))
    settings = SimulationSettings(duration=0.4)
    makers = (NonsingularPPTSMC, ASMC)
    single = [simulate(make(leg), ref, q0, settings=settings, engine="compiled")
              for make, ref, q0 in zip(makers, references, starts, strict=True)]

    reference = SinusoidReference(*(np.concatenate([getattr(r, name) for r in references])
                                    for name in ("amplitude", "frequency", "phase",
                                                 "offset")))
    q0, zeros = np.concatenate(starts), np.zeros(4)
    plant = PinocchioPlant(robot)
    plant.reset(0.0, q0, zeros)
    q_d, v_d, a_d = np.zeros(4), np.zeros(4), np.zeros(4)
    reference.evaluate_into(0.0, q_d, v_d, a_d)
    controllers = [make(leg) for make in makers]
    for k, controller in enumerate(controllers):
        part = slice(2 * k, 2 * k + 2)
        controller.reset(0.0, q0[part], zeros[part], q_d[part], v_d[part])
    run = compiled_segments([(controllers[0], 0), (controllers[1], 2)], reference,
                            NoDisturbance(), plant)
    assert not isinstance(run, Exception)
    steps, dt = settings.steps, settings.dt
    t_log = dt * np.arange(steps)
    logs = np.empty((8, steps, 4))
    b1, b2, b3 = controllers[0].performance.per_joint(4)
    kernels.exponential_table(t_log, b1, b2, b3, logs[5])
    held = np.stack([q_d, v_d, a_d, zeros, zeros, zeros, zeros])
    outcome = run_compiled(run, plant, t_log=t_log, dt=dt, logs=logs, signals=held,
                           joint_names=robot.joint_names, effort=plant.effort_limit,
                           saturate=False, rho_table=np.ones((steps, 4)),
                           bias_table=np.zeros((steps, 4)), violated=np.zeros(4, dtype=bool),
                           progress=None, monitor=None, read_only=lambda x: x)
    assert outcome.completed == steps and not outcome.events
    for k, result in enumerate(single):
        part = slice(2 * k, 2 * k + 2)
        for row, name in enumerate(("q", "v", "q_d", "v_d", "e", "bound", "tau")):
            # exact: the same compiled kernels; a tree's branches take the same per-joint
            # operations whatever else the tree holds
            np.testing.assert_array_equal(logs[row, :, part], getattr(result, name),
                                          err_msg=f"leg {k}: {name}")


def test_one_compiled_specialisation_serves_every_single_leg_run():
    """Nothing is recompiled per run: every controller, air and water, another leg, the
    walking rig (a gait's Hermite table, the slider, contact) and a perturbed sweep run
    reuse the one specialisation of run_ticks the first run made (or loaded from numba's
    cache)."""
    from pathlib import Path

    from uwrctl_pin.sweep import runner as sweep
    from uwrctl_pin.sweep.spec import load_sweep_spec

    def short(name: str, **changes):
        scenario = load_scenario(name)
        return dataclasses.replace(scenario, settings=dataclasses.replace(
            scenario.settings, duration=0.02), **changes)

    before = set(ek.run_ticks.signatures)
    first = run_scenario(short("paper-4.3"), controller="nonsingular")
    assert first.info["engine"] == "compiled"
    made = set(ek.run_ticks.signatures)
    assert len(made - before) <= 1
    for name in ("paper-4.1", "paper-4.3-water", "crab-leg-water", "crab-walk"):
        for controller in CONTROLLERS:
            result = run_scenario(short(name), controller=controller)
            assert result.info["engine"] == "compiled", (name, controller)
    spec = load_sweep_spec(Path(__file__).parents[1] / "docs/sweeps/robustness-paper.toml")
    for run_id in range(4):
        assert sweep.run_one(spec, run_id)["status"] == "completed"
    assert set(ek.run_ticks.signatures) == made
