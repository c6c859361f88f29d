"""``uwrctl info``: the summary of a leg, and one-line errors with exit status 2."""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import uwrctl_pin
from uwrctl_pin import cli

THREE_LINK = uwrctl_pin.legs.bundled_urdf("uwr_leg_3link")


def uwrctl(*args: str, cwd: Path, script: bool = False,
           process: bool = False) -> subprocess.CompletedProcess:
    """Run ``uwrctl ARGS``: ``main()`` in this process, in ``cwd`` (its output captured), or
    with ``process`` in a subprocess (``python -m uwrctl_pin.cli``; ``script``: the console
    script), where what C++ writes to the process's stderr and the exit status are real."""
    if not (script or process):
        out, err = io.StringIO(), io.StringIO()
        saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        here = os.getcwd()
        try:
            os.chdir(cwd)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                status = cli.main(list(args))
        finally:
            os.chdir(here)
            for signum, handler in saved.items():
                signal.signal(signum, handler)
        return subprocess.CompletedProcess(list(args), status, out.getvalue(), err.getvalue())
    if script:
        command = [str(Path(sys.executable).with_name("uwrctl")), *args]
    else:
        command = [sys.executable, "-m", "uwrctl_pin.cli", *args]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    return subprocess.run(
        command, cwd=cwd, capture_output=True, text=True, timeout=120, env=env, check=False
    )


def assert_one_line_error(result: subprocess.CompletedProcess, *fragments: str) -> str:
    """Exit status 2, nothing on stdout, exactly one ``uwrctl: error:`` line on stderr."""
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("uwrctl: error: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert result.stdout == ""
    return lines[0]


def table(stdout: str) -> dict[str, list[str]]:
    """Split the summary into rows, keyed by their first word (joint or link name)."""
    return {line.split()[0]: line.split()[1:] for line in stdout.splitlines()[1:] if line.strip()}


# ---------------------------------------------------------------------- success
def test_info_paper(tmp_path):
    """``uwrctl info paper`` prints J1, J2, both link masses and the total 3.16 kg."""
    result = uwrctl("info", "paper", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    rows = table(result.stdout)
    assert rows["J1"][0] == "revolute" and rows["J2"][0] == "revolute"
    assert float(rows["J1"][1]) == pytest.approx(-3.142, abs=1e-3)
    assert float(rows["J2"][4]) == pytest.approx(500.0)  # effort limit
    assert float(rows["link1"][0]) == pytest.approx(2.04)
    assert float(rows["link2"][0]) == pytest.approx(1.12)
    assert "total mass moved by the leg: 3.16 kg" in result.stdout
    assert "-9.8]" in result.stdout.splitlines()[0]  # the paper's g, not 9.81
    assert "p = 2 joints" in result.stdout


def test_info_paper_matches_library_summary(tmp_path):
    """The command prints exactly ``Leg.summary()``."""
    result = uwrctl("info", "paper", cwd=tmp_path)
    assert result.stdout == uwrctl_pin.paper_leg().summary() + "\n"


def test_info_joints_on_urdf_path(tmp_path):
    """``--joints`` selects joints of a URDF file and locks the others."""
    result = uwrctl("info", str(THREE_LINK), "--joints", "femur_pitch,tibia_pitch",
                    cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    rows = table(result.stdout)
    assert "femur_pitch" in rows and "tibia_pitch" in rows
    assert "coxa_yaw" not in rows
    assert "coxa" not in rows  # the locked joint's link is not moved by the leg
    assert "p = 2 joints" in result.stdout
    assert "total mass moved by the leg: 1.3 kg" in result.stdout

    everything = uwrctl("info", str(THREE_LINK), cwd=tmp_path)
    assert everything.returncode == 0, everything.stderr
    assert "coxa_yaw" in table(everything.stdout)
    assert "p = 3 joints" in everything.stdout


def test_info_relative_path_and_bundled_name(tmp_path):
    """A relative URDF path and a bundled leg's name both work."""
    (tmp_path / "legs").mkdir()
    (tmp_path / "legs" / "three.urdf").write_text(THREE_LINK.read_text())
    by_path = uwrctl("info", "legs/three.urdf", cwd=tmp_path)
    by_name = uwrctl("info", "uwr_leg_3link", cwd=tmp_path)
    assert by_path.returncode == 0 and by_name.returncode == 0, (by_path, by_name)
    assert table(by_path.stdout) == table(by_name.stdout)


def test_info_example_robot(tmp_path):
    """``--robot solo12`` and ``solo12`` give solo12's default FL leg."""
    result = uwrctl("info", "--robot", "solo12", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    rows = table(result.stdout)
    assert {"FL_HAA", "FL_HFE", "FL_KFE"} <= set(rows)
    assert "HR_KFE" not in rows


def test_info_example_robot_in_process(capsys):
    """A robot as LEG equals --robot, and --joints applies to it."""
    assert cli.main(["info", "--robot", "solo12"]) == 0
    by_option = capsys.readouterr().out
    assert cli.main(["info", "solo12"]) == 0
    assert capsys.readouterr().out == by_option
    assert cli.main(["info", "--robot", "solo12", "--joints", "FL_KFE"]) == 0
    knee = table(capsys.readouterr().out)
    assert "FL_KFE" in knee and "FL_HFE" not in knee


@pytest.mark.skipif(
    not Path(sys.executable).with_name("uwrctl").exists(), reason="uwrctl script not installed"
)
def test_installed_script(tmp_path):
    """The ``uwrctl`` console script runs ``main``."""
    result = uwrctl("info", "paper", cwd=tmp_path, script=True)
    assert result.returncode == 0, result.stderr
    assert "3.16 kg" in result.stdout
    assert_one_line_error(uwrctl("info", "nowhere.urdf", cwd=tmp_path, script=True))


# ---------------------------------------------------------------------- errors
def test_missing_file(tmp_path):
    """A missing URDF names the path."""
    missing = tmp_path / "missing_leg.urdf"
    assert_one_line_error(uwrctl("info", str(missing), cwd=tmp_path), str(missing))


def test_malformed_xml(tmp_path):
    """A truncated URDF file is a one-line URDF error naming the file."""
    path = tmp_path / "broken.urdf"
    text = THREE_LINK.read_text()
    path.write_text(text[: len(text) // 2])
    assert_one_line_error(uwrctl("info", str(path), cwd=tmp_path, process=True),
                          "malformed XML", str(path))


def test_unknown_joint(tmp_path):
    """An unknown joint is named, with the valid ones."""
    result = uwrctl("info", str(THREE_LINK), "--joints", "femur_pitch,ankle", cwd=tmp_path)
    assert_one_line_error(result, "'ankle'", "coxa_yaw", "femur_pitch", "tibia_pitch")


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["info"], ["leg is required"]),
        (["info", "paper", "--robot", "solo12"], ["not both"]),
        (["info", "no_such_robot"], ["'no_such_robot'", "paper", "solo12"]),
        (["info", "--robot", "no_such_robot"], ["'no_such_robot'", "solo12"]),
        (["info", "paper", "--bogus"], ["--bogus"]),
        (["frobnicate"], ["frobnicate"]),
        ([], ["COMMAND"]),
        (["info", "--robot", "panda", "--joints", "panda_finger_joint2"],
         ["'panda_finger_joint2'", "mimic"]),
    ],
)
def test_usage_and_library_errors(capsys, args, fragments):
    """Usage errors and library errors share the one-line format and status 2 (in-process)."""
    status = cli.main(args)
    captured = capsys.readouterr()
    result = subprocess.CompletedProcess(args, status, captured.out, captured.err)
    assert_one_line_error(result, *fragments)


def test_urdf_with_tree_defect_leaves_stderr_clean(tmp_path):
    """A URDF urdfdom would reject logs nothing from C++: still one stderr line."""
    path = tmp_path / "two_roots.urdf"
    text = THREE_LINK.read_text().replace('<child link="coxa"/>', '<child link="femur"/>', 1)
    assert text != THREE_LINK.read_text()
    path.write_text(text)
    assert_one_line_error(uwrctl("info", str(path), cwd=tmp_path, process=True), "'femur'")


def test_help_and_version(tmp_path):
    """``--help`` lists info; ``--version`` prints the package version; both exit 0."""
    result = uwrctl("--help", cwd=tmp_path, process=True)
    assert result.returncode == 0
    assert "info" in result.stdout
    version = uwrctl("--version", cwd=tmp_path, process=True)
    assert version.returncode == 0
    assert uwrctl_pin.__version__ in version.stdout


# ---------------------------------------------------------------------- in-process
def _register(monkeypatch, name: str, run) -> None:
    monkeypatch.setitem(
        cli.COMMANDS, name, cli.Command(help="test command", add_arguments=lambda p: None,
                                        run=run)
    )


def test_main_returns_status_of_handler(monkeypatch, capsys):
    """``main`` dispatches through COMMANDS and returns the handler's status."""
    _register(monkeypatch, "answer", lambda args: 7)
    assert cli.main(["answer"]) == 7
    assert cli.main(["info", "paper"]) == 0
    assert "3.16 kg" in capsys.readouterr().out


def test_keyboard_interrupt(monkeypatch, capsys):
    """Ctrl-C in a handler prints one line and gives 130."""
    def interrupted(args: argparse.Namespace) -> int:
        raise KeyboardInterrupt

    _register(monkeypatch, "wait", interrupted)
    assert cli.main(["wait"]) == 130
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "interrupted" in err


@pytest.mark.parametrize(
    "error",
    [
        uwrctl_pin.URDFError("first line\nsecond line"),
        uwrctl_pin.SimulationError("plant state is not finite"),
        uwrctl_pin.exceptions.BoundViolationError("J1", 0.5, 0.3, 0.2),
        FileNotFoundError(2, "No such file or directory", "scenario.toml"),
    ],
)
def test_errors_in_handlers_are_one_line(monkeypatch, capsys, error):
    """Every UwrctlError (multi-line too) and a missing file print one line, status 2."""
    def failing(args: argparse.Namespace) -> int:
        raise error

    _register(monkeypatch, "fail", failing)
    assert cli.main(["fail"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("uwrctl: error: ")


def test_other_exceptions_are_not_hidden(monkeypatch):
    """A bug (not a reported error) still raises, so it is not mistaken for bad input."""
    def buggy(args: argparse.Namespace) -> int:
        raise ZeroDivisionError("bug")

    _register(monkeypatch, "bug", buggy)
    with pytest.raises(ZeroDivisionError):
        cli.main(["bug"])
