"""Interruptions of the issue-22 probe: early in any command, in a tuning trial, in a sweep.

No sleep: a signal is sent when the process reaches a point it announces (an import it
audits, a line it prints), or raised in-process at a chosen call.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from uwrctl_pin.scenario.spec import load_scenario
from uwrctl_pin.tune.study import tune

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
HANG = 300  # s: only a hang gets this far


def test_the_cli_imports_nothing_heavy_before_its_handlers():
    code = ("import sys, uwrctl_pin.cli; print(sorted({m.split('.')[0] for m in sys.modules} "
            "& {'numpy', 'pinocchio', 'numba', 'scipy', 'matplotlib'}))")
    out = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True,
                         text=True, check=True, timeout=HANG).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("module", ["numpy", "pinocchio"])
def test_a_signal_during_the_first_heavy_import_is_one_line(signum, status, module):
    """The signal arrives while ``uwrctl info paper`` imports numpy or Pinocchio."""
    code = textwrap.dedent(f"""
        import os, sys
        def hook(event, args):
            if event == "import" and args[0] == {module!r} and not hook.sent:
                hook.sent = True
                os.kill(os.getpid(), {int(signum)})
        hook.sent = False
        sys.addaudithook(hook)
        from uwrctl_pin.cli import main
        sys.exit(main(["info", "paper"]))
    """)
    run = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True,
                         text=True, timeout=HANG)
    assert run.returncode == status, run.stderr
    assert run.stderr == f"uwrctl: interrupted ({signal.Signals(signum).name})\n"
    assert run.stdout == ""


def test_a_trial_stopped_while_sampling_is_requeued_without_a_trace(tmp_path, monkeypatch,
                                                                     capfd):
    """Ctrl-C in trial 1's third suggestion (outside the run): one trial failed as
    interrupted, no Optuna trace; the resumed study runs its parameters again."""
    import dataclasses

    scenario = load_scenario("paper-4.1")
    scenario = dataclasses.replace(
        scenario, settings=dataclasses.replace(scenario.settings, duration=0.2))
    original = optuna.trial.Trial.suggest_float
    calls = {"n": 0}

    def suggest(self, name, *args, **kwargs):
        if self.number == 1:
            calls["n"] += 1
            if calls["n"] == 3:
                raise KeyboardInterrupt
        return original(self, name, *args, **kwargs)

    monkeypatch.setattr(optuna.trial.Trial, "suggest_float", suggest)
    out = tmp_path / "tuned"
    with pytest.raises(KeyboardInterrupt):
        tune(scenario, "nonsingular", 3, out=out, figures=False)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    study = optuna.load_study(study_name="tune", storage=f"sqlite:///{out / 'study.db'}")
    stopped = study.trials[1]
    assert stopped.state == TrialState.FAIL and stopped.user_attrs["reason"] == "interrupted"
    partial = stopped.params
    assert len(partial) == 2
    monkeypatch.setattr(optuna.trial.Trial, "suggest_float", original)
    tune(scenario, "nonsingular", 3, out=out, figures=False)
    study = optuna.load_study(study_name="tune", storage=f"sqlite:///{out / 'study.db'}")
    retried = [t for t in study.trials if t.user_attrs.get("retry_of") == 1]
    assert len(retried) == 1
    assert {k: retried[0].params[k] for k in partial} == partial


def test_ctrl_c_of_a_two_worker_sweep_is_one_line(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text("""[sweep]
name = "i"
scenario = "paper-4.3"
controllers = ["nonsingular"]
samples = 8
[set]
"simulation.duration" = 0.3
[parameters]
"faults.0.effectiveness" = { dist = "uniform", low = 0.1, high = 1.0 }
""")
    command = [sys.executable, "-m", "uwrctl_pin.cli", "sweep", str(spec), "--out",
               str(tmp_path / "out"), "--workers", "2", "--cluster", "--flush-every", "1",
               "--progress", "--quiet"]
    process = subprocess.Popen(command, env=ENV, start_new_session=True, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for line in process.stdout:
            if line.startswith("progress: "):
                # the terminal's Ctrl-C: the whole process group, workers included
                os.killpg(process.pid, signal.SIGINT)
                break
        _, err = process.communicate(timeout=HANG)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 130
    assert err == "uwrctl: interrupted (SIGINT)\n", err
