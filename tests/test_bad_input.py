"""Regression tests of issue 12 (bad input and where files go): one per defect found.

Each case failed on the code before the fix (a traceback, a hang, a raw Python error or a
silently wrong answer) and must now give a result or one named ``UwrctlError`` (from the
CLI: one line ``uwrctl: error: ...`` and exit 2). The classes are covered in general by
``tests/test_input_properties.py``; signals by ``tests/test_signals.py``.
"""

from __future__ import annotations

import json
import math
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from cli_checks import one_error

import uwrctl_pin as u
from uwrctl_pin.results import folders as outputs
from uwrctl_pin.scenario.spec import parse_scenario

CLI = [sys.executable, "-m", "uwrctl_pin.cli"]
PAPER_URDF = Path(u.legs.bundled_urdf("uwr_leg_2link")).read_text(encoding="utf-8")
SHORT = u.SimulationSettings(duration=0.02, dt=1e-3)


def _scenario_text(**replace: str) -> str:
    import importlib.resources

    text = (importlib.resources.files("uwrctl_pin.scenario.bundled") / "paper-4.1.toml"
            ).read_text(encoding="utf-8")
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _paper_table(**changes) -> dict:
    import tomllib

    data = tomllib.loads(_scenario_text())
    for dotted, value in changes.items():
        *parents, key = dotted.split(".")
        table = data
        for name in parents:
            table = table.setdefault(name, {})
        table[key] = value
    return data


# ---------------------------------------------------------------------- crashes and hangs
def test_non_utf8_scenario_is_a_named_error(tmp_path, cli):
    path = tmp_path / "latin1.toml"
    path.write_bytes(_scenario_text().encode("utf-8") + b"\n# caf\xe9\n")
    with pytest.raises(u.ScenarioError, match="not UTF-8"):
        u.load_scenario(path)
    one_error(*cli("run", path, "--quiet")[::2], "latin1.toml", "UTF-8")


@pytest.mark.parametrize("duration, dt, culprit", [
    ("1e9", "1e-6", "memory"), ("20", "1e-300", "memory"),
    ("1e300", "1e-300", "unbounded amount of memory")])
def test_run_too_large_for_memory_is_refused_before_allocating(cli, duration, dt, culprit):
    """The message says how much the run would need."""
    status, _, err = cli("run", "paper-4.1", "--duration", duration, "--dt", dt, "--quiet")
    one_error(status, err, culprit)


def test_simulate_refuses_a_run_that_cannot_fit(paper_leg):
    scenario = u.load_scenario("paper-4.1")
    ctrl = scenario.make_controller()
    with pytest.raises(u.ParameterError, match=r"needs .* of memory"):
        u.simulate(ctrl, scenario.reference, scenario.q0,
                   settings=u.SimulationSettings(duration=1e9, dt=1e-6))


@pytest.mark.parametrize("text", ["10.0**400", "1e308*10", "2**2**2**2**2", "(-8)**(1/3)",
                                  "0**-1", "9" * 400])
def test_number_strings_are_bounded_and_finite(text):
    with pytest.raises(u.ScenarioError, match="faults"):
        parse_scenario(_paper_table(**{"faults": [{"onset": text}]}))


def test_exponent_tower_does_not_hang(tmp_path):
    """``9**9**9**9`` used to grow memory without end; a subprocess timeout detects a hang."""
    path = tmp_path / "tower.toml"
    path.write_text(_scenario_text(**{"duration = 20.0": 'duration = "9**9**9**9"'}),
                    encoding="utf-8")
    code = ("import sys, uwrctl_pin as u\ntry:\n    u.load_scenario(sys.argv[1])\n"
            "except u.ScenarioError as e:\n    print('refused:', e)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and "refused:" in proc.stdout, proc.stderr[-500:]
    assert "simulation.duration" in proc.stdout


def test_huge_substeps_are_refused():
    with pytest.raises(u.ScenarioError, match="substeps"):
        parse_scenario(_paper_table(**{"simulation.substeps": 100000000000}))
    with pytest.raises(u.ParameterError, match="substeps"):
        u.SimulationSettings(substeps=10**11)


def _run_dir(tmp_path: Path, duration: float = 0.05) -> Path:
    result = u.run_scenario("paper-4.1", duration=duration)
    out = tmp_path / "run"
    outputs.write_run(result, out, figures=False)
    return out


def test_view_refuses_an_absurd_fps(tmp_path, cli):
    run = _run_dir(tmp_path)
    status, _, err = cli("view", run, "--html", tmp_path / "x.html", "--fps", "1e9")
    one_error(status, err, "--fps", "frames")
    assert not (tmp_path / "x.html").exists()


def _corrupt(kind: str, run: Path) -> None:
    npz, metrics = run / "trajectory.npz", run / "metrics.json"
    manifest = run / "manifest.json"
    if kind == "truncated":
        npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])
    elif kind == "bit_flipped":
        data = bytearray(npz.read_bytes())
        data[len(data) // 3] ^= 0xFF
        npz.write_bytes(bytes(data))
    elif kind == "empty":
        npz.write_bytes(b"")
    elif kind == "missing_array":
        with np.load(npz) as data:
            arrays = {name: data[name] for name in data.files if name != "tau"}
        np.savez(npz, **arrays)
    elif kind == "metrics_list":
        metrics.write_text("[1]", encoding="utf-8")
    elif kind == "string_leg_spec":
        record = json.loads(manifest.read_text(encoding="utf-8"))
        record["info"]["leg_spec"] = "paper"
        manifest.write_text(json.dumps(record), encoding="utf-8")
    elif kind == "wrong_shape":
        with np.load(npz) as data:
            arrays = {name: data[name] for name in data.files}
        arrays["q"] = arrays["q"][:-1]
        np.savez(npz, **arrays)


CORRUPTIONS = ["truncated", "bit_flipped", "empty", "missing_array", "metrics_list",
               "string_leg_spec", "wrong_shape"]


@pytest.mark.parametrize("kind", CORRUPTIONS)
def test_damaged_run_folder_is_a_named_error(tmp_path, kind):
    run = _run_dir(tmp_path)
    _corrupt(kind, run)
    with pytest.raises(u.exceptions.InputError, match=str(run)):
        outputs.read_result(run)


def test_view_of_a_damaged_run_folder_is_one_line(tmp_path, cli):
    run = _run_dir(tmp_path)
    _corrupt("bit_flipped", run)
    one_error(*cli("view", run, "--html", tmp_path / "x.html")[::2], "trajectory.npz")


def _urdf(old: str, new: str) -> str:
    assert old in PAPER_URDF
    return PAPER_URDF.replace(old, new, 1)


CYCLE = ('<link name="c"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" '
         'iyz="0" izz="1"/></inertial></link><link name="d"><inertial><mass value="1"/>'
         '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
         '<joint name="jc" type="revolute"><parent link="c"/><child link="d"/>'
         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
         '<joint name="jd" type="revolute"><parent link="d"/><child link="c"/>'
         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
         '</robot>')
URDF_DEFECTS = {
    "lower_above_upper": (('lower="-3.14159265" upper="3.14159265"', 'lower="1" upper="-1"'),
                          "J1"),
    "cycle_apart_from_root": (("</robot>", CYCLE), "not connected"),
    "nan_limit": (('lower="-3.14159265"', 'lower="nan"'), "J1"),
    "inf_effort": (('effort="500"', 'effort="inf"'), "J1"),
    "nan_axis": (('<axis xyz="0 -1 0"/>', '<axis xyz="0 nan 0"/>'), "J1"),
    "nan_origin": (('<origin xyz="0 0 0" rpy="0 0 0"/>', '<origin xyz="nan 0 0" rpy="0 0 0"/>'),
                   "J1"),
}


@pytest.mark.parametrize("case", URDF_DEFECTS)
def test_urdf_defect_is_named_before_pinocchio(case, capfd):
    (old, new), culprit = URDF_DEFECTS[case]
    with pytest.raises(u.URDFError, match=culprit):
        u.load_leg(_urdf(old, new))
    assert "urdfdom" not in capfd.readouterr().err  # urdfdom's anonymous lines never printed


def test_leg_package_dirs_of_wrong_type(tmp_path):
    with pytest.raises(u.ScenarioError, match="leg.package_dirs"):
        parse_scenario(_paper_table(**{"leg.package_dirs": 5}))
    with pytest.raises(u.ParameterError, match="package_dirs"):
        u.load_leg(u.legs.bundled_urdf("uwr_leg_2link"), package_dirs=5)


def test_bench_repeat_zero_is_refused(cli):
    one_error(*cli("bench", "--repeat", "0", "--quick")[::2], "--repeat")


def test_absurd_state_gives_the_tracking_lost_result():
    """kappa = 1e308: the first update fails; the run is a result with completed False."""
    scenario = u.load_scenario("paper-4.1")
    ctrl = u.NonsingularPPTSMC(scenario.build_leg(), performance=scenario.performance,
                               kappa=1e308)
    result = u.simulate(ctrl, scenario.reference, scenario.q0, settings=SHORT)
    assert result.metrics["completed"] is False
    assert [e.kind for e in result.events] == ["tracking_lost"]
    assert len(result.t) == 1 and np.all(result.tau == 0.0)  # the initial state, no torque
    np.testing.assert_array_equal(result.q[0], scenario.q0)


# ---------------------------------------------------------------------- silently wrong
def test_leg_keys_apply_to_the_paper_and_bundled_legs():
    paper = parse_scenario(_paper_table(**{"leg.gravity": 3.0, "leg.joints": ["J1"]}))
    leg = paper.build_leg()
    assert leg.joint_names == ("J1",)
    np.testing.assert_allclose(leg.gravity, [0.0, 0.0, -3.0])
    from uwrctl_pin.scenario.spec import leg_from_spec

    three = leg_from_spec({"source": "uwr_leg_3link", "joints": ["femur_pitch", "tibia_pitch"],
                           "gravity": 1.5})
    assert three.joint_names == ("femur_pitch", "tibia_pitch")
    np.testing.assert_allclose(three.gravity, [0.0, 0.0, -1.5])


def test_fault_naming_a_joint_twice_is_refused():
    with pytest.raises(u.ScenarioError, match="J1 twice"):
        parse_scenario(_paper_table(faults=[{"onset": 1.0, "joints": ["J1", "J1"],
                                               "bias": [15, 5]}]))
    from uwrctl_pin.sim.faults import FaultModel

    with pytest.raises(u.ParameterError, match="J1 twice"):
        FaultModel([u.ActuatorFault(onset=1.0, joints=("J1", 0), bias=(15.0, 5.0))],
                   ("J1", "J2"))


def test_complex_state_is_refused(paper_leg):
    with pytest.raises(u.exceptions.InputError, match="real"):
        paper_leg.mass_matrix(np.array([0.1 + 1j, 0.2]))


def test_locked_values_and_selection_are_checked():
    path = u.legs.bundled_urdf("uwr_leg_3link")
    with pytest.raises(u.ParameterError, match="tibia_pitch.*finite"):
        u.load_leg(path, joints=["coxa_yaw", "femur_pitch"], locked={"tibia_pitch": math.nan})
    with pytest.raises(u.ParameterError, match="tibia_pitch"):
        u.load_leg(path, joints=["coxa_yaw", "femur_pitch"], locked={"tibia_pitch": "x"})
    with pytest.raises(u.exceptions.JointSelectionError, match="femur_pitch.*selected and locked"):
        u.load_leg(path, joints=["coxa_yaw", "femur_pitch"], locked={"femur_pitch": 0.1})


def test_reference_needs_a_joint():
    with pytest.raises(u.ParameterError, match="p >= 1"):
        u.SinusoidReference(1.0, 1.0, p=0)


def test_numpy_scalars_are_numbers():
    settings = u.SimulationSettings(duration=np.float64(1.0), dt=np.float32(1e-3),
                                    substeps=np.int64(2))
    assert settings.substeps == 2 and isinstance(settings.dt, float)
    assert settings.steps == 1000


def test_metrics_json_is_strict_json(tmp_path):
    result = u.run_scenario("paper-4.1", duration=0.05)
    result.metrics["T0"] = math.inf
    result.metrics["E2"] = math.nan
    out = tmp_path / "run"
    outputs.write_run(result, out, figures=False)

    def refuse(constant):
        raise AssertionError(f"non-JSON constant {constant}")

    for name in ("metrics.json", "manifest.json"):
        data = json.loads((out / name).read_text(encoding="utf-8"), parse_constant=refuse)
    data = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert data["T0"] is None and data["E2"] is None


@pytest.mark.parametrize("call, error", [
    (lambda: u.load_leg(None), u.URDFError),
    (lambda: u.load_leg(u.legs.bundled_urdf("uwr_leg_2link"), joints=5),
     u.exceptions.JointSelectionError),
    (lambda: u.load_leg(u.legs.bundled_urdf("uwr_leg_2link"), joints=["J1"], locked={"J2": "x"}),
     u.ParameterError),
    (lambda: u.ActuatorFault(onset=1.0, bias="x"), u.ParameterError),
    (lambda: u.SinusoidReference("x", 1.0), u.ParameterError),
    (lambda: u.load_scenario(None), u.ScenarioError),
], ids=["load_leg_none", "joints_5", "locked_x", "bias_x", "sinusoid_x", "scenario_none"])
def test_api_raises_named_errors(call, error):
    with pytest.raises(error):
        call()


def test_simulate_settings_of_wrong_type():
    scenario = u.load_scenario("paper-4.1")
    with pytest.raises(u.ParameterError, match="SimulationSettings"):
        u.simulate(scenario.make_controller(), scenario.reference, scenario.q0, settings={})


# ---------------------------------------------------------------------- where files go
@pytest.mark.parametrize("name", ["/elsewhere/x", "../../../../elsewhere/x", "..", ".hidden"])
def test_scenario_name_never_leaves_the_output_root(tmp_path, cli, name):
    # issue 12 made such a name into one path component; issue 32 refuses it by name (a
    # scenario file's name is one folder name: tests/test_probe_hostile.py)
    path = tmp_path / "s.toml"
    path.write_text(_scenario_text(**{'name = "paper-4.1"': f"name = {json.dumps(name)}",
                                      "duration = 20.0": "duration = 0.02"}),
                    encoding="utf-8")
    status, out, err = cli("run", path, "--quiet", "--no-figures")
    one_error(status, err, "scenario key 'name'", repr(name))
    assert not (tmp_path / "results").exists()


def test_robot_name_never_leaves_the_output_root(tmp_path, cli):
    urdf = tmp_path / "evil.urdf"
    urdf.write_text(PAPER_URDF.replace('<robot name="uwr_leg_2link">',
                                       '<robot name="../../../../elsewhere/x">'),
                    encoding="utf-8")
    status, _, err = cli("run", "--urdf", urdf, "--duration", "0.02", "--quiet",
                         "--no-figures")
    assert status == 0, err
    runs = list((tmp_path / "results").iterdir())
    assert len(runs) == 1 and "/" not in runs[0].name and ".." not in runs[0].name
    assert not (tmp_path.parent / "elsewhere").exists()  # ../../.. from results/ in tmp_path


def test_rerun_without_figures_leaves_no_old_png(tmp_path):
    result = u.run_scenario("paper-4.1", duration=0.05)
    out = tmp_path / "run"
    outputs.write_run(result, out, figures=False)
    (out / "errors.png").write_bytes(b"\x89PNG old figure")  # as a run with figures left it
    outputs.write_run(result, out, figures=False)
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "metrics.json",
                                                     "trajectory.npz"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging left


def test_concurrent_writers_leave_one_whole_run(tmp_path):
    """Two runs into one folder at once: manifest, metrics and trajectory of the same run."""
    short = u.run_scenario("paper-4.1", duration=0.03)
    longer = u.run_scenario("paper-4.1", duration=0.06)
    out = tmp_path / "run"
    errors = []

    def writer(result):
        try:
            for _ in range(6):
                outputs.write_run(result, out, figures=False)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(r,)) for r in (short, longer)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, errors
    record, arrays = outputs.load_run(out)
    assert record["duration"] == pytest.approx(len(arrays["t"]) * 1e-3)
    assert record["metrics"]["steps"] == len(arrays["t"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_out_folder_that_is_not_a_run_is_not_replaced(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious", encoding="utf-8")
    result = u.run_scenario("paper-4.1", duration=0.02)
    with pytest.raises(u.exceptions.InputError, match="mine"):
        outputs.write_run(result, mine, figures=False)
    assert (mine / "thesis.tex").read_text(encoding="utf-8") == "precious"


def test_error_names_the_users_path_not_the_temporary_file(tmp_path, cli):
    folder = tmp_path / "existing"
    folder.mkdir()
    status, _, err = cli("scenario", "paper-4.1", "--out", folder)
    line = one_error(status, err, str(folder))
    assert ".tmp" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing"]  # no temporary file


def test_run_files_are_0644_under_umask_022(tmp_path):
    result = u.run_scenario("paper-4.1", duration=0.05)
    previous = os.umask(0o022)
    try:
        paths = outputs.write_run(result, tmp_path / "run", figures=True)
    finally:
        os.umask(previous)
    for path in paths.values():
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path
    assert stat.S_IMODE((tmp_path / "run").stat().st_mode) == 0o755


def test_old_result_folders_are_still_read(tmp_path):
    """A folder of the old layout (one metrics.json holding the manifest) still loads."""
    run = _run_dir(tmp_path)
    record = json.loads((run / "manifest.json").read_text(encoding="utf-8"))
    metrics = json.loads((run / "metrics.json").read_text(encoding="utf-8"))
    (run / "manifest.json").unlink()
    old = {**metrics, **{k: v for k, v in record.items() if k not in ("format", "version",
                                                                      "files")}}
    (run / "metrics.json").write_text(json.dumps(old), encoding="utf-8")
    result = outputs.read_result(run)
    assert result.metrics["E1"] == pytest.approx(metrics["E1"])
    assert result.joint_names == ("J1", "J2") and len(result.t) == 50
