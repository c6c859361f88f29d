"""Raw exceptions and accepted nonsense of the issue-22 probe: each is now a named error.

API inputs (adapter states, seabeds, currents, gaits, geometry, densities) and the CLI
inputs (a journal storage that is not one) that used to raise numpy, JSON or Optuna errors,
or to run with negative volumes.
"""

from __future__ import annotations

import re

import coal
import numpy as np
import pinocchio as pin
import pytest

import uwrctl_pin as u
from uwrctl_pin.adapters import JointEffortController
from uwrctl_pin.cli import main
from uwrctl_pin.effects.contact import Seabed
from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.effects.water.effect import buoyant_nominal_leg
from uwrctl_pin.effects.water.medium import GaussMarkovCurrent
from uwrctl_pin.exceptions import (
    GaitError,
    InputError,
    ParameterError,
    ScenarioError,
    URDFError,
    WorkspaceError,
)
from uwrctl_pin.walking import GaitParameters, StepGait
from uwrctl_pin.walking.reference import GaitReference


# ------------------------------------------------------------------ API inputs
@pytest.mark.parametrize("value", ["0.1", 0.1 + 0.2j, None, [0.1]])
def test_an_adapter_state_that_is_not_real_is_named(value):
    scenario = u.load_scenario("paper-4.1")
    adapter = JointEffortController()
    adapter.configure(scenario.build_leg(), {"controller": "nonsingular",
                                             "reference": scenario.reference})
    state = {name: 0.0 for name in adapter.state_interfaces}
    adapter.activate(0.0, state)
    name = adapter.state_interfaces[1]
    with pytest.raises(InputError, match=f"state interface {name} must be a real number"):
        adapter.update(0.001, 0.001, {**state, name: value})
    commands = adapter.update(0.001, 0.001, {**state, name: np.float32(0.1)})
    assert all(np.isfinite(list(commands.values())))


@pytest.mark.parametrize("kwargs, needle", [
    ({"height": "abc"}, "height must be a finite number"),
    ({"normal": "abc"}, "normal must be a non-zero 3-vector"),
    ({"normal": (0.0, 0.0, 1j)}, "normal must be a non-zero 3-vector"),
    ({"velocity": ("a", 0, 0)}, "velocity must be a finite 3-vector"),
])
def test_a_seabed_of_strings_or_complex_is_named(kwargs, needle):
    with pytest.raises(ParameterError, match=needle):
        Seabed(**kwargs)


def test_a_negative_current_seed_is_named():
    with pytest.raises(ParameterError, match="seed must be an integer >= 0, got -5"):
        GaussMarkovCurrent(seed=-5)


@pytest.mark.parametrize("kwargs, needle", [
    ({"period": 1e300}, "period must be > 0 s and at most 1e\\+06 s"),
    ({"step": 1e300}, "step must be at most 1000 m"),
    ({"height": float("inf")}, "height must be a finite number"),
])
def test_a_gait_beyond_its_limits_is_named(kwargs, needle):
    with pytest.raises(GaitError, match=needle):
        GaitParameters(**kwargs)


def test_numpy_scalars_are_gait_numbers():
    par = GaitParameters(period=np.float32(0.5), step=np.float64(0.05), duty=np.float32(0.6))
    assert par.period == 0.5 and type(par.period) is float
    assert par.speed == pytest.approx(0.05 / (0.6 * 0.5), rel=1e-6)


def test_a_far_gait_centre_blames_the_centre():
    with pytest.raises(GaitError, match="gait center must be a finite 3-vector within"):
        StepGait(GaitParameters(), center=(1e308, 0.0, 0.0))


def test_a_gait_grid_is_bounded():
    leg = u.bundled_leg("uwr_leg_3link")
    path = StepGait(GaitParameters(), center=(0.1, 0.0, -0.1))
    with pytest.raises(GaitError, match="8 .. 10000"):
        GaitReference(leg, path, nodes=100_000)


def test_a_gait_on_a_one_joint_leg_is_a_named_refusal():
    leg = u.legs.serial_leg(1)  # one revolute joint: its foot moves on a circle
    assert leg.p == 1
    path = StepGait(GaitParameters(step=0.02, height=0.01), center=(0.0, 0.0, -0.3))
    with pytest.raises(WorkspaceError, match="1 joints but moves its foot"):
        GaitReference(leg, path)


# ------------------------------------------------------------------ negative geometry
@pytest.mark.parametrize("before, after", [
    ('<cylinder radius="0.025"', '<cylinder radius="-0.025"'),
    ('length="0.08"', 'length="-0.08"'),
    ('<box size="0.08', '<box size="-0.08'),
])
def test_a_negative_urdf_shape_is_refused(before, after):
    text = open(u.legs.bundled_urdf("uwr_leg_3link"), encoding="utf-8").read()
    assert before in text
    with pytest.raises(URDFError, match=re.escape("must be") + ".*>= 0"):
        u.load_leg(text.replace(before, after, 1))


@pytest.mark.parametrize("shape", [coal.Sphere(-0.1), coal.Box(0.1, -0.1, 0.1),
                                   coal.Cylinder(0.05, -0.2)])
def test_a_negative_shape_of_a_model_is_refused(shape):
    leg = u.paper_leg()
    geometry = pin.GeometryModel()
    frame = leg.model.getFrameId("link2") if leg.model.existFrame("link2") else \
        next(i for i, f in enumerate(leg.model.frames) if f.parentJoint == 2)
    geometry.addGeometryObject(pin.GeometryObject("bad", 2, frame, pin.SE3.Identity(), shape))
    with pytest.raises(ParameterError, match="collision shape 'bad' of link .* >= 0"):
        hydrodynamics_from_geometry(leg.model, geometry)


@pytest.mark.parametrize("density", [-1025.0, float("nan"), "1025"])
def test_a_buoyant_nominal_leg_refuses_a_bad_density(density):
    with pytest.raises(ParameterError, match="water density must be a finite number >= 0"):
        buoyant_nominal_leg(u.bundled_leg("uwr_leg_3link"), density)


# ------------------------------------------------------------------ CLI inputs
@pytest.mark.parametrize("content, needle", [(b"garbage{\n", "JSONDecodeError"),
                                             (b'{"a": 1}\n', "without op_code")])
def test_a_journal_that_is_not_one_is_one_line_and_no_out(tmp_path, capsys, content, needle):
    journal = tmp_path / "j.log"
    journal.write_bytes(content)
    out = tmp_path / "tuned"
    code = main(["tune", "paper-4.1", "--trials", "2", "--duration", "0.1", "--out", str(out),
                 "--storage", f"journal:{journal}"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "is not an Optuna journal" in err and needle in err
    assert not out.exists()


def test_a_ranges_file_that_is_not_utf8_is_named(tmp_path, capsys):
    ranges = tmp_path / "ranges.toml"
    ranges.write_bytes(b"[ranges.nonsingular]\nkappa = { low = 1, high = 2 } # \xe9\n")
    code = main(["tune", "paper-4.1", "--trials", "2", "--out", str(tmp_path / "t"),
                 "--ranges", str(ranges)])
    err = capsys.readouterr().err
    assert code == 2 and "is not UTF-8 text (byte" in err and str(ranges) in err


def test_a_scenario_gait_with_too_many_nodes_is_refused():
    from uwrctl_pin.scenario.sections.walking import parse_gait

    with pytest.raises(ScenarioError, match="8 .. 10000"):
        parse_gait({"nodes": 100_000}, "test")


# ------------------------------------------------------------------ minor
@pytest.mark.parametrize("argv, needle", [
    (["--gait", "step=0.1,step=0.2"], "step is given twice"),
    (["--no-rig"], "--no-rig applies to a walking run"),
    (["--load-mass", "2"], "--load-mass applies to a walking run"),
    (["--no-contact"], "--no-contact applies to a walking run"),
])
def test_walking_options_are_not_ignored(tmp_path, capsys, argv, needle):
    assert main(["run", "paper-4.1", "--duration", "0.05", "--out", str(tmp_path / "r"),
                 *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
    assert not (tmp_path / "r").exists()


def test_an_unwritable_out_names_the_users_folder(tmp_path, monkeypatch):
    import errno
    import os
    import tempfile

    from uwrctl_pin.results import folders as outputs

    def refuse(prefix, suffix, dir):  # noqa: A002 - tempfile's signature
        raise PermissionError(errno.EACCES, "Permission denied",
                              os.path.join(dir, f"{prefix}x1{suffix}"))

    monkeypatch.setattr(tempfile, "mkdtemp", refuse)
    out = tmp_path / "run"
    with pytest.raises(PermissionError) as error, outputs.staged_folder(out):
        pass
    assert error.value.filename == str(out) and ".staging" not in str(error.value)


def test_a_first_tick_divergence_holds_zero_torque_and_finite_water_signals():
    result = u.run_scenario("paper-4.1-water", duration=0.05, kappa=1e300)
    assert not result.metrics["completed"] and len(result.t) == 1
    assert not np.any(result.tau) and not np.any(result.tau_applied)
    assert result.extras and all(np.all(np.isfinite(v)) for v in result.extras.values())
    assert "e+300" in result.events_of("tracking_lost")[0].detail


def test_numpy_scalars_are_numbers_across_the_api():
    from uwrctl_pin.limits import check_replay_frames

    scenario = u.load_scenario("paper-4.1")
    adapter = JointEffortController()
    adapter.configure(scenario.build_leg(), {"controller": "nonsingular",
                                             "reference": scenario.reference})
    state = {name: 0.0 for name in adapter.state_interfaces}
    adapter.activate(np.float32(0.0), state)
    commands = adapter.update(np.float64(0.001), np.float32(0.001), state)
    assert all(np.isfinite(list(commands.values())))
    assert u.ProportionalDisturbance(np.float32(0.05)).kernel_form() is not None
    check_replay_frames(1.0, np.float32(30.0))
    with pytest.raises(ParameterError, match="period must be a finite time > 0"):
        adapter.update(0.002, np.float32(-1.0), state)
