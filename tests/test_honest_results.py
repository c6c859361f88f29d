"""A run says what happened: a lost envelope is reported, exits non-zero, fails the examples.

Issue #22: a run that ended on ``bound_violation`` / ``tracking_lost`` wrote
``"bound_violated": false`` (the controller raises on the tick leaving the envelope, before
that tick is logged, so the logged samples stay inside), ``uwrctl run`` exited 0, and the
examples printed their result without checking it.
"""

from __future__ import annotations

import json
import pathlib
import runpy
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.adapters import JointEffortController
from uwrctl_pin.scenario import bundled as scenarios
from uwrctl_pin.scenario.spec import parse_scenario, run_scenario

CLI = [sys.executable, "-m", "uwrctl_pin.cli"]
EXAMPLES = pathlib.Path(__file__).parent.parent / "examples"


def _losing_scenario():
    """paper-4.1 with a fault no controller absorbs (2 % effectiveness, 200 N m bias)."""
    text = (pathlib.Path(scenarios.__file__).parent / "paper-4.1.toml").read_text()
    data = tomllib.loads(text)
    data["faults"][0].update(onset=0.3, effectiveness=0.02, bias=[200.0, 100.0])
    data["simulation"] = {"duration": 1.0, "dt": 0.001}
    return parse_scenario(data, "<losing>")


def test_a_run_that_lost_tracking_reports_its_bound_violated():
    result = run_scenario(_losing_scenario())
    kinds = [event.kind for event in result.events]
    assert "tracking_lost" in kinds and "bound_violation" in kinds
    # The logged samples alone look kept: the tick that left the envelope is not logged.
    assert np.max(np.abs(result.e) / result.bound) < 1.0
    assert result.metrics["completed"] is False
    assert result.metrics["bound_violated"] is True


def test_a_completed_run_inside_its_envelope_is_not_violated():
    result = run_scenario("paper-4.1", duration=0.3)
    assert result.metrics["completed"] and not result.metrics["bound_violated"]
    assert np.max(np.abs(result.e) / result.bound) < 1.0


def test_uwrctl_run_exits_1_when_tracking_is_lost_and_writes_the_truth(tmp_path):
    spec = tmp_path / "losing.toml"
    spec.write_text(_losing_scenario().to_toml(), encoding="utf-8")
    out = tmp_path / "run"
    proc = subprocess.run([*CLI, "run", str(spec), "--out", str(out), "--quiet",
                           "--no-figures"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "TRACKING LOST" in proc.stdout
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["completed"] is False and metrics["bound_violated"] is True


def test_uwrctl_run_exits_0_when_the_run_completes(tmp_path):
    proc = subprocess.run([*CLI, "run", "paper-4.1", "--duration", "0.2", "--out",
                           str(tmp_path / "ok"), "--quiet", "--no-figures"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("example, argv", [("mujoco_loop.py", ["--duration", "0.3"]),
                                           ("robot_stack_loop.py", []),
                                           ("robot_walk_stack.py", ["--duration", "1.2"])])
def test_the_examples_exit_0_when_their_envelope_held(example, argv):
    proc = subprocess.run([sys.executable, str(EXAMPLES / example), *argv],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "largest |e|/a(t)" in proc.stdout


def _lose_envelope(*args, **kwargs):
    raise u.BoundViolationError("J1", time=0.0, error=0.2, bound=0.1)


@pytest.mark.parametrize("example, argv, target", [
    ("mujoco_loop.py", ["--duration", "0.3"], (JointEffortController, "update")),
    ("robot_stack_loop.py", [], (u.IntegralPPTSMC, "update")),
    ("robot_walk_stack.py", ["--duration", "0.2"], (u.NonsingularPPTSMC, "update")),
])
def test_the_examples_exit_1_when_their_envelope_is_lost(example, argv, target, monkeypatch,
                                                          capsys):
    monkeypatch.setattr(*target, _lose_envelope)
    monkeypatch.setattr(sys, "argv", [example, *argv])
    with pytest.raises(SystemExit) as exit_info:
        runpy.run_path(str(EXAMPLES / example), run_name="__main__")
    assert exit_info.value.code == 1
    assert "stopping:" in capsys.readouterr().out
