"""Robustness: fuzzed controller inputs, non-finite inputs, bad initial errors, malformed
scenario files, impossible faults and atomic output writes.

Malformed URDFs through ``load_leg`` (truncated XML, no ``<robot>``, a chain of massless
links, a negative inertia, a missing mesh file, ...) are covered case by case, each
checking that the URDFError names the culprit, in ``tests/test_leg_errors.py``
(``URDF_CASES``: ``malformed_xml_truncated``, ``root_not_robot``, ``massless_chain``,
``negative_inertia``, ``missing_mesh_relative`` / ``missing_mesh_package``, and the file
variants ``test_malformed_file_names_path``, ``test_missing_relative_mesh_of_file_names_mesh``).
Only a case missing there is added below (a longer all-massless generated chain).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import zlib

import numpy as np
import pytest

from uwrctl_pin import (
    BoundViolationError,
    NonFiniteError,
    ParameterError,
    ScenarioError,
    URDFError,
    UwrctlError,
    bundled_leg,
    load_leg,
    paper_leg,
)
from uwrctl_pin.control import CONTROLLERS
from uwrctl_pin.results import folders as outputs
from uwrctl_pin.scenario.spec import load_scenario, run_scenario
from uwrctl_pin.sim.faults import ActuatorFault

NAMES = ("nonsingular", "integral", "asmc", "aftsmc")
PPTSMC = ("nonsingular", "integral")


@functools.cache
def _paper():
    return load_scenario("paper-4.1")


@functools.cache
def _leg(name: str):
    return paper_leg() if name == "paper" else bundled_leg("uwr_leg_3link")


def _controller(leg_name: str, name: str, **gains):
    scenario = _paper()
    return CONTROLLERS[name](_leg(leg_name), performance=scenario.performance, **gains)


def _random_gains(rng, name: str) -> dict:
    """Valid random gains: each default scaled by e^U(-1, 1), interval gains drawn inside
    their interval (the class's ``intervals``), ordered pairs kept ordered by ``check``."""
    cls = CONTROLLERS[name].Gains
    intervals = getattr(cls, "intervals", {})
    gains = {}
    for f in dataclasses.fields(cls):
        default = f.default
        if not isinstance(default, int | float) or isinstance(default, bool):
            continue
        if f.name in intervals:
            low, high = intervals[f.name]
            gains[f.name] = float(rng.uniform(low + 0.02 * (high - low),
                                              high - 0.02 * (high - low)))
        elif f.name == "mu":
            gains[f.name] = float(rng.uniform(0.2, 0.95))
        elif f.name == "nu":
            gains[f.name] = float(rng.uniform(1.05, 1.95))
        elif default > 0:
            gains[f.name] = float(default * math.exp(rng.uniform(-1.0, 1.0)))
    if "mu_T" in gains and gains["mu_T"] >= gains.get("nu_T", 2.0):
        gains["mu_T"], gains["nu_T"] = gains["nu_T"] - 0.01, gains["mu_T"] + 0.01
    return gains

# ---------------------------------------------------------------------- fuzz
@pytest.mark.parametrize("leg_name", ["paper", "3link"])
@pytest.mark.parametrize("name", NAMES)
def test_fuzz_update_is_finite_or_raises_library_error(leg_name, name):
    """Random finite states, references and gains: a finite torque or a UwrctlError."""
    rng = np.random.default_rng(zlib.crc32(f"{leg_name}/{name}".encode()))
    leg = _leg(leg_name)
    p = leg.p
    outcomes = {"torque": 0, "error": 0}
    for _case in range(100):
        try:
            ctrl = _controller(leg_name, name, **_random_gains(rng, name))
        except ParameterError:
            outcomes["error"] += 1
            continue
        t = float(rng.uniform(0.0, 20.0))
        a0 = float(np.min(ctrl.performance.evaluate(t, p)[0]))
        q_d = rng.uniform(-3.0, 3.0, p)
        v_d = rng.normal(0.0, 3.0, p)
        a_d = rng.normal(0.0, 10.0, p)
        # mostly inside the envelope, sometimes far outside
        scale = a0 * (0.9 if rng.random() < 0.8 else 5.0)
        q = q_d + rng.uniform(-scale, scale, p)
        v = v_d + rng.normal(0.0, 2.0, p) * rng.choice([0.01, 1.0, 100.0])
        dt = float(rng.choice([1e-4, 1e-3, 1e-2]))
        try:
            ctrl.reset(t, q, v, q_d, v_d)
            for _tick in range(3):
                tau = np.asarray(ctrl.update(t, q, v, q_d, v_d, a_d, dt))
                assert tau.shape == (p,)
                assert np.isfinite(tau).all(), f"{name}: non-finite torque {tau}"
                t += dt
                q = q + dt * v + rng.normal(0.0, 1e-4, p)
            outcomes["torque"] += 1
        except UwrctlError:
            outcomes["error"] += 1
    assert outcomes["torque"] >= 25, outcomes  # many cases leave the envelope


# ---------------------------------------------------------------------- non-finite inputs
BAD = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("argument", ["q", "v", "q_d", "v_d", "a_d", "t", "dt"])
@pytest.mark.parametrize("bad", BAD, ids=["nan", "inf", "-inf"])
def test_non_finite_input_raises(name, argument, bad):
    """NaN/inf anywhere in the update's inputs: NonFiniteError or ParameterError."""
    scenario = _paper()
    ctrl = scenario.make_controller(name)
    q_d, v_d, a_d = (np.array(x, dtype=float) for x in scenario.reference.evaluate(0.0))
    q = q_d + 0.01
    ctrl.reset(0.0, q, np.zeros(2), q_d, v_d)
    args = {"t": 0.001, "q": q.copy(), "v": np.zeros(2), "q_d": q_d.copy(), "v_d": v_d.copy(),
            "a_d": a_d.copy(), "dt": 0.001}
    if argument in ("t", "dt"):
        args[argument] = bad
    else:
        args[argument][1] = bad
    with pytest.raises((NonFiniteError, ParameterError)):
        ctrl.update(**args)


# ---------------------------------------------------------------------- bound at t = 0
@pytest.mark.parametrize("name", PPTSMC)
def test_initial_error_outside_envelope_raises_from_reset(name):
    """|e(0)| >= a(0): reset raises BoundViolationError naming the joint."""
    scenario = _paper()
    ctrl = scenario.make_controller(name)
    q_d, v_d, _ = scenario.reference.evaluate(0.0)
    a0 = float(np.atleast_1d(scenario.performance.evaluate(0.0, 2)[0])[1])
    q = np.array(q_d, dtype=float)
    q[1] += 1.5 * a0
    with pytest.raises(BoundViolationError) as info:
        ctrl.reset(0.0, q, np.zeros(2), q_d, v_d)
    assert info.value.joint == _leg("paper").joint_names[1]


@pytest.mark.parametrize("name", PPTSMC)
def test_initial_error_outside_envelope_raises_from_run_scenario(name):
    """A scenario whose q0 is far from the reference: run_scenario raises."""
    scenario = dataclasses.replace(_paper(), q0=np.array([4.0, 3.0]))
    with pytest.raises(BoundViolationError):
        run_scenario(scenario, controller=name, duration=0.1)


# ---------------------------------------------------------------------- URDF (missing case)
def test_long_all_massless_chain_names_first_joint(tmp_path):
    """A 4-link chain where no link has mass: URDFError naming the first joint."""
    links = ['<link name="l0"/>']
    joints = []
    for i in range(1, 5):
        links.append(f'<link name="l{i}"/>')
        joints.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                      f'<child link="l{i}"/><origin xyz="0 0 -0.2"/><axis xyz="0 1 0"/>'
                      f'<limit lower="-1" upper="1" effort="10" velocity="5"/></joint>')
    path = tmp_path / "massless.urdf"
    path.write_text(f'<robot name="m">{"".join(links + joints)}</robot>', encoding="utf-8")
    with pytest.raises(URDFError) as info:
        load_leg(path)
    assert "'j1'" in str(info.value) or "'j4'" in str(info.value)
    assert "mass" in str(info.value)


# ---------------------------------------------------------------------- scenario files
def _paper_text() -> str:
    import importlib.resources

    return (importlib.resources.files("uwrctl_pin.scenario.bundled") / "paper-4.1.toml").read_text(
        encoding="utf-8")


SCENARIO_CASES = {
    "unknown_top_key": (lambda s: "colour = 1\n" + s, "colour"),
    "unknown_nested_key": (lambda s: s.replace("[simulation]\n", "[simulation]\nspeed = 2\n"),
                           "simulation.speed"),
    "unknown_gain": (lambda s: s.replace("kappa = 30.0", "kappa = 30.0\nkapa = 3.0"),
                     "controller.gains.nonsingular"),
    "wrong_type_duration": (lambda s: s.replace("duration = 20.0", "duration = [20.0]"),
                            "simulation.duration"),
    "wrong_type_substeps": (lambda s: s.replace("substeps = 1 ", "substeps = 1.5 "),
                            "simulation.substeps"),
    "wrong_type_name": (lambda s: s.replace('name = "nonsingular"', "name = 3"),
                        "controller.name"),
    "bad_number_string": (lambda s: s.replace('"-2*pi/3"', '"-2*pie/3"'), "initial.q[1]"),
    "bad_number_syntax": (lambda s: s.replace("b1 = 3.0", 'b1 = "3 +"'), "performance.b1"),
    "bad_bool": (lambda s: s.replace("effectiveness = 0.6", "effectiveness = true"),
                 "faults[0].effectiveness"),
}


@pytest.mark.parametrize("case", SCENARIO_CASES, ids=list(SCENARIO_CASES))
def test_malformed_scenario_names_the_key(case, tmp_path):
    """A scenario TOML with an unknown key, a wrong type or a bad number: ScenarioError."""
    edit, key = SCENARIO_CASES[case]
    text = edit(_paper_text())
    assert text != _paper_text()
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert key in str(info.value), str(info.value)


# ---------------------------------------------------------------------- impossible faults
@pytest.mark.parametrize("name", NAMES)
def test_impossible_fault_is_reported_not_raised(name):
    """Every actuator dead at 1 s with a large bias: tracking lost, not an exception."""
    scenario = dataclasses.replace(
        _paper(), faults=(ActuatorFault(onset=1.0, effectiveness=0.0, bias=(80.0, -60.0)),))
    result = run_scenario(scenario, controller=name, duration=3.0)
    kinds = {event.kind for event in result.events}
    assert kinds & {"tracking_lost", "bound_violation"}, kinds
    assert (not result.metrics["completed"]) or result.metrics["bound_violated"]
    if name in PPTSMC:
        assert not result.metrics["completed"]
        lost = [e.time for e in result.events if e.kind == "tracking_lost"]
        assert lost and lost[0] >= 1.0


# ---------------------------------------------------------------------- atomic writes
@pytest.fixture(scope="module")
def short_result():
    return run_scenario(_paper(), duration=0.3)


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_write_run_interrupted_in_npz_keeps_old_file(short_result, tmp_path, monkeypatch):
    """savez_compressed failing midway: the old trajectory.npz is intact, no temp file."""
    outputs.write_run(short_result, tmp_path, figures=False)
    old_npz = (tmp_path / "trajectory.npz").read_bytes()

    def broken(handle, **arrays):
        handle.write(b"PK\x03\x04half")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        outputs.write_run(short_result, tmp_path, figures=False)
    assert (tmp_path / "trajectory.npz").read_bytes() == old_npz
    json.loads((tmp_path / "metrics.json").read_text(encoding="utf-8"))
    assert _leftovers(tmp_path) == []


def test_write_run_interrupted_in_json_keeps_old_file(short_result, tmp_path, monkeypatch):
    """json.dumps failing: the old metrics.json is intact, no half file, no temp file."""
    outputs.write_run(short_result, tmp_path, figures=False)
    old_json = (tmp_path / "metrics.json").read_text(encoding="utf-8")

    def broken(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs.json, "dumps", broken)
    with pytest.raises(KeyboardInterrupt):
        outputs.write_run(short_result, tmp_path, figures=False)
    assert (tmp_path / "metrics.json").read_text(encoding="utf-8") == old_json
    assert _leftovers(tmp_path) == []


def test_write_run_interrupted_first_time_leaves_nothing(short_result, tmp_path, monkeypatch):
    """No old files: an interrupted first write leaves no metrics.json/trajectory.npz."""
    def broken(handle, **arrays):
        handle.write(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    out = tmp_path / "run"
    with pytest.raises(OSError):
        outputs.write_run(short_result, out, figures=False)
    assert not (out / "trajectory.npz").exists()
    assert _leftovers(tmp_path) == []  # no staging folder beside it either
    assert not out.exists() or _leftovers(out) == []
    if (out / "metrics.json").exists():
        json.loads((out / "metrics.json").read_text(encoding="utf-8"))
