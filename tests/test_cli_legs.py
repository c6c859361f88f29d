"""One leg grammar: the same options pick the same leg in info, run, scenario and view."""

from __future__ import annotations

import argparse
import subprocess
import tomllib

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin import cli
from uwrctl_pin.cli.legs import add_leg_options, resolve_leg
from uwrctl_pin.cli.usage import UsageError

THREE_LINK = str(u.legs.bundled_urdf("uwr_leg_3link"))
COMMANDS = ("info", "run", "scenario", "view")


def _parse(command: str, leg_args: list[str]) -> argparse.Namespace:
    """Parse ``uwrctl COMMAND <leg options>`` with that command's own parser."""
    parser = argparse.ArgumentParser()
    cli.COMMANDS[command].add_arguments(parser)
    if command == "info":
        return parser.parse_args(leg_args)
    # the other commands take LEG as --leg; translate a leading positional LEG
    if leg_args and not leg_args[0].startswith("--"):
        leg_args = ["--leg", *leg_args]
    return parser.parse_args(leg_args)


LEG_LINES = {
    "bundled": ["uwr_leg_3link", "--joints", "femur_pitch,tibia_pitch",
                "--lock", "coxa_yaw=0.4", "--gravity", "9.8", "--no-geometry"],
    "urdf": ["--urdf", THREE_LINK, "--joints", "femur_pitch,tibia_pitch",
             "--lock", "coxa_yaw=0.4", "--gravity", "9.8", "--no-geometry"],
    "robot": ["--robot", "solo12", "--joints", "FL_HFE,FL_KFE", "--lock", "FL_HAA=0.2",
              "--no-geometry"],
}
EXPECTED = {
    "bundled": lambda: u.load_leg(THREE_LINK, joints=["femur_pitch", "tibia_pitch"],
                                  locked={"coxa_yaw": 0.4}, gravity=9.8, geometry=False),
    "urdf": lambda: u.load_leg(THREE_LINK, joints=["femur_pitch", "tibia_pitch"],
                               locked={"coxa_yaw": 0.4}, gravity=9.8, geometry=False),
    "robot": lambda: u.example_robot_leg("solo12", joints=["FL_HFE", "FL_KFE"],
                                         locked={"FL_HAA": 0.2}, geometry=False),
}


@pytest.mark.parametrize("case", LEG_LINES)
def test_every_command_resolves_the_same_leg(case):
    expected = EXPECTED[case]()
    q = np.array([0.3, -0.7])
    for command in COMMANDS:
        leg = resolve_leg(_parse(command, LEG_LINES[case]))
        assert leg.joint_names == expected.joint_names, command
        np.testing.assert_allclose(leg.gravity, expected.gravity)
        np.testing.assert_allclose(leg.mass_matrix(q), expected.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(leg.gravity_torque(q), expected.gravity_torque(q),
                                   atol=1e-12)


def test_lock_changes_the_leg():
    """A locked hip angle reaches the model: solo12's FL gravity torque depends on FL_HAA."""
    q = np.array([0.3, -0.7])
    base = ["--robot", "solo12", "--joints", "FL_HFE,FL_KFE", "--no-geometry"]
    flat = resolve_leg(_parse("run", base))
    tilted = resolve_leg(_parse("run", [*base, "--lock", "FL_HAA=0.5"]))
    assert not np.allclose(flat.gravity_torque(q), tilted.gravity_torque(q))


def _parser_error(args: list[str]) -> str:
    parser = argparse.ArgumentParser()
    add_leg_options(parser)
    with pytest.raises(UsageError) as info:
        resolve_leg(parser.parse_args(args))
    return str(info.value)


def test_grammar_errors_are_named():
    assert "not both" in _parser_error(["--leg", "paper", "--robot", "solo12"])
    message = _parser_error(["--urdf", THREE_LINK, "--robot", "solo12"])
    assert "--urdf" in message and "'solo12'" in message
    assert "a leg is required" in _parser_error([])
    message = _parser_error(["--leg", "paper", "--joints", "J1"])
    assert "'paper'" in message and "--joints" in message
    assert "'coxa_yaw=abc'" in _parser_error(["--urdf", THREE_LINK, "--lock", "coxa_yaw=abc"])
    assert "JOINT=VALUE" in _parser_error(["--urdf", THREE_LINK, "--lock", "coxa_yaw"])
    assert "--package-dir" in _parser_error(["--robot", "solo12", "--package-dir", "/tmp"])
    assert "'nowhere'" in _parser_error(["--leg", "nowhere"])


def _main(capsys, *args: str) -> tuple[int, str, str]:
    status = cli.main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


def test_scenario_writes_the_leg_options(capsys):
    status, out, err = _main(capsys, "scenario", "--leg", "uwr_leg_3link", "--joints",
                             "femur_pitch,tibia_pitch", "--gravity", "9.7", "--duration", "1")
    assert status == 0, err
    table = tomllib.loads(out)["leg"]
    assert table["joints"] == ["femur_pitch", "tibia_pitch"]
    rebuilt = u.scenario.leg_from_spec(table)
    assert rebuilt.joint_names == ("femur_pitch", "tibia_pitch")
    np.testing.assert_allclose(rebuilt.gravity, [0.0, 0.0, -9.7])


def test_scenario_refuses_lock(capsys):
    status, out, err = _main(capsys, "scenario", "--leg", "uwr_leg_3link", "--lock",
                             "coxa_yaw=0.1")
    assert status == 2 and out == ""
    assert err.startswith("uwrctl: error: --lock does not apply") and len(err.splitlines()) == 1


def test_info_positional_and_flag_agree(capsys):
    by_positional = _main(capsys, "info", THREE_LINK, "--joints", "femur_pitch,tibia_pitch")
    by_flag = _main(capsys, "info", "--urdf", THREE_LINK, "--joints", "femur_pitch,tibia_pitch")
    assert by_positional == by_flag and by_flag[0] == 0


def test_run_with_two_legs_is_one_line_error(capsys):
    status, out, err = _main(capsys, "run", "--leg", "paper", "--urdf", THREE_LINK)
    result = subprocess.CompletedProcess([], status, out, err)
    assert result.returncode == 2 and result.stdout == ""
    assert err.count("\n") == 1 and "not both" in err


def test_view_needs_a_source_or_a_leg(capsys):
    status, out, err = _main(capsys, "view")
    assert status == 2 and out == ""
    assert err.startswith("uwrctl: error: give a SCENARIO") and "--leg LEG" in err
