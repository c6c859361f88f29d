"""Regression tests of issue 32 (a hostile-input probe): each defect's class, by one test.

Tracebacks from the CLI (files that are not UTF-8, devices, FIFOs, absurd durations, a
robot without mass), interrupts, files and folders (sizes, names, ``--out``), misleading
messages. From the CLI every refusal is one line ``uwrctl: error: ...``, exit 2, and
nothing written.
"""

from __future__ import annotations

import os
import signal

import pytest

from uwrctl_pin.cli import main
from uwrctl_pin.exceptions import ParameterError, ScenarioError, UwrctlError
from uwrctl_pin.robot.bundled import bundled_robot_urdf

ROBOT_SCENARIO = 'name = "probe"\nrobot = "crab-robot"\nduration = 2.0\n'
LEG_SCENARIO = 'name = "probe"\n[leg]\nsource = "paper"\n'


@pytest.fixture
def cli(capsys, monkeypatch, tmp_path):
    """``cli(*args) -> (status, stdout, stderr)``: main() in this process, in tmp_path."""
    monkeypatch.chdir(tmp_path)
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def run(*args):
        try:
            status = main([str(a) for a in args])
        finally:
            for signum, handler in saved.items():
                signal.signal(signum, handler)
        captured = capsys.readouterr()
        return status, captured.out, captured.err

    return run


def one_error(status: int, err: str, *culprits: str) -> str:
    """The one error line (exit 2) naming every culprit."""
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uwrctl: error: "), err
    for culprit in culprits:
        assert culprit in lines[0], (culprit, lines[0])
    return lines[0]


def walk(cli, scenario, *options):
    """``uwrctl walk SCENARIO --no-replay --out out/ID OPTIONS`` (ID fixed)."""
    return cli("walk", scenario, "--no-replay", "--out", "out/walk", *options)


# ------------------------------------------------------------------ 1. tracebacks
@pytest.mark.parametrize("content", [b'name = "caf\xe9"\n', bytes(range(256)) * 4],
                         ids=["latin-1", "random-bytes"])
@pytest.mark.parametrize("command", ["walk", "run"])
def test_a_scenario_that_is_not_utf8_is_one_line_naming_the_byte(cli, tmp_path, command,
                                                                 content):
    (tmp_path / "x.toml").write_bytes(content)
    status, _, err = walk(cli, "x.toml") if command == "walk" else cli("run", "x.toml")
    one_error(status, err, "x.toml", "not UTF-8", "byte")
    assert not (tmp_path / "out").exists() and not (tmp_path / "results").exists()


@pytest.mark.parametrize("kind", ["device", "fifo", "folder"])
@pytest.mark.parametrize("command", ["walk", "run"])
def test_a_scenario_that_is_no_regular_file_is_refused_unread(cli, tmp_path, command, kind):
    # a symlink to /dev/zero was read until memory ran out; a FIFO's open blocks
    target = tmp_path / "x.toml"
    if kind == "device":
        target.symlink_to("/dev/zero")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    status, _, err = walk(cli, "x.toml") if command == "walk" else cli("run", "x.toml")
    one_error(status, err, "x.toml", "not a regular file")


def test_every_scenario_reader_reads_at_most_the_limit(tmp_path, monkeypatch):
    # the limit is checked on what is read, not only on the size stat reports
    from uwrctl_pin import limits
    from uwrctl_pin.scenario.robot_walk import load_robot_scenario
    from uwrctl_pin.scenario.spec import load_scenario
    from uwrctl_pin.tune.gains import load_tuned

    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * 2_000_000 + "\n")
    for load in (load_scenario, load_robot_scenario):
        with pytest.raises(ScenarioError, match="big.toml is 2000003 bytes, more than the "
                           "limit 1000000"):
            load(big)
    with pytest.raises(ParameterError, match="gains file .*big.toml is 2000003 bytes"):
        load_tuned(big)
    monkeypatch.setattr(limits, "MAX_SCENARIO_BYTES", 10)
    small = tmp_path / "small.toml"
    small.write_text("a = 1\n")
    assert limits.read_text_file(small, "scenario file") == "a = 1\n"
    small.write_text("a = 12345678\n")
    with pytest.raises(ParameterError, match="small.toml is 13 bytes"):
        limits.read_text_file(small, "scenario file")


@pytest.mark.parametrize("options, toml, culprits", [
    (("--duration", "1e308"), "", ("duration = 1e+308", "dt = 0.001", "limit")),
    ((), "duration = 1e300\ngrid = 1e-300\n", ("duration = 1e+300", "limit")),
    ((), "duration = 1e300\ndt = 1e-300\n", ("duration = 1e+300", "dt = 1e-300", "limit")),
    ((), "duration = 3000.0\ngrid = 1e-5\n", ("grid = 1e-05", "plan nodes", "limit")),
    ((), "grid = 0.0\n", ("grid must be > 0",)),
])
def test_an_absurd_walk_duration_is_refused_up_front(cli, tmp_path, options, toml, culprits):
    (tmp_path / "x.toml").write_text('name = "probe"\n' + toml)
    status, _, err = walk(cli, "x.toml", *options)
    one_error(status, err, *culprits)
    assert not (tmp_path / "out").exists()


def test_the_walk_plan_and_loop_bound_their_work_without_overflow():
    # the plan's node estimate ceil(1e300 / 1e-300) raised OverflowError
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.robot import crab_robot
    from uwrctl_pin.walking.robot_gait import RobotGait
    from uwrctl_pin.walking.robot_plan import BodyCommand, plan_walk

    robot = crab_robot(geometry=False)
    with pytest.raises(ParameterError, match="IK solves, more than the limit"):
        plan_walk(robot, RobotGait(), BodyCommand(), FlatTerrain(), 1e300, grid=1e-300)


def test_a_robot_without_mass_is_refused_at_load(cli, tmp_path):
    # every link of mass 0: ZeroDivisionError in cost_of_transport after the walk
    from uwrctl_pin.robot.robot import load_robot

    text = bundled_robot_urdf("crab_robot").read_text(encoding="utf-8")
    import re

    zero = tmp_path / "zero_robot.urdf"
    zero.write_text(re.sub(r'<mass value="[^"]*"', '<mass value="0"', text))
    with pytest.raises(ParameterError, match="zero_robot.urdf: total mass 0 kg") as caught:
        load_robot(zero)
    assert isinstance(caught.value, UwrctlError) and isinstance(caught.value, ValueError)
    (tmp_path / "x.toml").write_text(f'name = "probe"\nrobot = "{zero}"\nduration = 2.0\n')
    status, _, err = walk(cli, "x.toml")
    one_error(status, err, "zero_robot.urdf", "total mass 0 kg")
    assert not (tmp_path / "out").exists()
