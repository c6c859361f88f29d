"""The example of docs/api.md runs and keeps its envelope."""

import importlib.util
from pathlib import Path

import uwrctl_pin as u

EXAMPLE = Path(__file__).parent.parent / "examples" / "robot_stack_loop.py"


def _load():
    spec = importlib.util.spec_from_file_location("robot_stack_loop", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_robot_stack_example_keeps_the_envelope(capsys):
    worst = _load().main([])
    assert 0.0 < worst < 1.0
    assert "largest |e|/a(t)" in capsys.readouterr().out


def test_robot_stack_example_on_a_urdf():
    urdf = str(u.legs.bundled_urdf("uwr_leg_3link"))
    assert _load().main([urdf, "coxa_yaw,femur_pitch,tibia_pitch"]) < 1.0
