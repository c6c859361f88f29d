"""``uwrctl tune``: search space, cost, gains files, resumable studies, workers, bad input."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pytest
from optuna.trial import TrialState

import uwrctl_pin
from uwrctl_pin.cli import main
from uwrctl_pin.control import CONTROLLERS
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.scenario.sections.mismatch import perturbed_scenario, seeded_errors
from uwrctl_pin.scenario.spec import load_scenario, run_scenario
from uwrctl_pin.tune.gains import TunedGains, load_gains, load_tuned
from uwrctl_pin.tune.objective import Reference, RunningCost, score_run
from uwrctl_pin.tune.space import DEFAULT_WEIGHTS, default_ranges, gain_limits, load_tuning_space
from uwrctl_pin.tune.study import tune

CLI = [sys.executable, "-m", "uwrctl_pin.cli"]
#: A short run: 0.5 s of paper-4.1 (500 ticks, ~30 ms).
SHORT = ["paper-4.1", "--controller", "nonsingular", "--duration", "0.5"]
TRIAL_LINE = re.compile(r"^trial (\d+) (complete|pruned)")


def _study(out: Path, name: str = "tune") -> optuna.Study:
    return optuna.load_study(study_name=name, storage=f"sqlite:///{out / 'study.db'}")


def _finished(study: optuna.Study) -> list:
    return study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))


def _short_scenario(duration: float = 0.5):
    scenario = load_scenario("paper-4.1")
    settings = dataclasses.replace(scenario.settings, duration=duration)
    return dataclasses.replace(scenario, settings=settings)


# ---------------------------------------------------------------------- search space
@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_search_space_follows_the_gains_constraints(controller):
    cls = CONTROLLERS[controller].Gains
    defaults = cls()
    ranges = default_ranges(controller)
    assert set(ranges) == {f.name for f in dataclasses.fields(cls)}
    for name, r in ranges.items():
        default = getattr(defaults, name)
        if name in cls.positive:
            assert r.log and math.isclose(r.low, default / 10)
            assert math.isclose(r.high, 10 * default)
        else:
            low, high = gain_limits(controller, name)
            assert not r.log and low < r.low < r.high < (math.inf if high is None else high)
        # Every edge alone is a valid gain set, except where check() relates two gains.
        for edge in (r.low, r.high):
            if controller != "aftsmc":
                cls(**{name: edge})


def test_nu_bound_found_in_check_and_mu_from_intervals():
    assert gain_limits("nonsingular", "nu") == (1.0, None)   # PPTGains.check(): nu > 1
    nu, mu = default_ranges("integral")["nu"], default_ranges("integral")["mu"]
    assert (nu.low, nu.high) == pytest.approx((1.05, 1.95))   # (1, 2) inset by 5 %
    assert (mu.low, mu.high) == pytest.approx((0.05, 0.95))   # (0, 1) inset by 5 %
    assert gain_limits("aftsmc", "mu_T") == (1.0, 2.0)


def test_ranges_file_overrides(tmp_path):
    path = tmp_path / "ranges.toml"
    path.write_text('[ranges.nonsingular]\nkappa = [5.0, 100.0]\nmu = {low = 0.3, high = 0.9}\n'
                    'lam = [1.0, 4.0]\nalpha = 50.0\nb2 = [0.5, 3.0]\n'
                    '[ranges.integral]\nkappa1 = [1.0, 2.0]\n[weights]\nchattering = 2.0\n',
                    encoding="utf-8")
    space = load_tuning_space(path, "nonsingular", b2=1.0)
    assert space.ranges["kappa"].log and not space.ranges["lam"].log   # 20x vs 4x
    assert (space.ranges["mu"].low, space.ranges["mu"].high) == (0.3, 0.9)
    assert "alpha" not in space.ranges and space.fixed == {"alpha": 50.0}
    assert space.tunes_b2 and space.ranges["b2"].high == 3.0
    assert space.weights == {**DEFAULT_WEIGHTS, "chattering": 2.0}
    assert not load_tuning_space(None, "nonsingular", b2=1.0).tunes_b2
    assert load_tuning_space(None, "nonsingular", b2=2.0, tune_b2=True).ranges["b2"].high == 20.0


# ---------------------------------------------------------------------- cost and monitor
def test_monitor_sees_the_logged_run_and_changes_nothing():
    scenario = _short_scenario()
    calls = []

    def monitor(ticks, e, tau):
        assert not e.flags.writeable and e.shape == (ticks, 2) and tau.shape == (ticks, 2)
        calls.append((ticks, e.copy(), tau.copy()))

    watched = run_scenario(scenario, monitor=monitor)
    plain = run_scenario(scenario)
    assert np.array_equal(watched.tau, plain.tau) and watched.metrics["E1"] == plain.metrics["E1"]
    steps = scenario.settings.steps
    every = max(1, steps // 100)
    assert [c[0] for c in calls] == [n + 1 for n in range(0, steps, every)]
    for ticks, e, tau in calls:
        assert np.array_equal(e, watched.e[:ticks]) and np.array_equal(tau, watched.tau[:ticks])


def test_running_cost_ends_at_the_cost_of_the_run():
    scenario = _short_scenario()
    default = run_scenario(scenario)
    reference = Reference.of(default)
    weights = {"E1": 1.0, "chattering": 0.5, "energy": 0.2, "saturation": 3.0}
    effort = np.array([30.0, 30.0])   # lower than the leg's, so the saturation term counts
    tuned = run_scenario(scenario, kappa=12.0, lam=2.0)
    score = score_run(tuned, reference, weights, effort)
    running = RunningCost(reference, weights, effort, tuned.dt)
    n = len(tuned.t)
    for ticks in (1, 7, 100, 333, n):   # uneven chunks, folded in one after the other
        value = running.update(ticks, tuned.e[:ticks], tuned.tau[:ticks])
    assert value == pytest.approx(score.cost, rel=1e-12)
    saturated = np.mean(np.any(np.abs(tuned.tau) > effort, axis=1))
    assert 0 < saturated < 1 and score.metrics["saturation"] == pytest.approx(saturated)
    # Closed form of the cost: each term over the default's value.
    m, d = tuned.metrics, default.metrics
    expected = (m["E1"] / d["E1"] + 0.5 * m["chattering"] / d["chattering"]
                + 0.2 * m["torque_energy"] / d["torque_energy"] + 3.0 * saturated)
    assert score.cost == pytest.approx(expected, rel=1e-12)


def test_perturbed_plants_are_the_same_for_one_seed():
    leg = uwrctl_pin.paper_leg()
    first, again, other = (seeded_errors(leg, 3, 7), seeded_errors(leg, 3, 7),
                           seeded_errors(leg, 3, 8))
    assert first == again and first != other
    assert all(abs(v) <= 0.2 for errors in first for link in errors.values()
               for v in link.values())
    scenario = _short_scenario()
    nominal = run_scenario(scenario)
    plant = run_scenario(perturbed_scenario(scenario, first[0]))
    assert plant.metrics["E1"] != nominal.metrics["E1"]
    assert plant.metrics["E1"] == run_scenario(perturbed_scenario(scenario, first[0])).metrics["E1"]


# ---------------------------------------------------------------------- gains files
def test_gains_file_round_trips_exactly(tmp_path):
    tuned = TunedGains.from_values("integral", {"kappa1": 1 / 3, "mu": 0.1 + 0.2, "b2": math.pi},
                                   provenance={"trial": 4, "cost": 0.1})
    path = tmp_path / "gains.toml"
    path.write_text(tuned.to_toml(), encoding="utf-8")
    back = load_tuned(path)
    assert back.controller == "integral" and back.gains == tuned.gains and back.b2 == math.pi
    gains = load_gains(path)
    assert isinstance(gains, uwrctl_pin.control.IntegralGains) and gains.kappa1 == 1 / 3
    ctrl = uwrctl_pin.make_controller("integral", uwrctl_pin.paper_leg(), gains=gains)
    assert ctrl.gains == tuned.gains


@pytest.mark.parametrize(("text", "needle"), [
    ('controller = "pid"\n[gains]\n', "controller must be one of"),
    ('controller = "asmc"\n[gains]\nkappa = 1.0\n', "unknown gain(s) kappa"),
    ('controller = "asmc"\n[gains]\nk3 = -1.0\n', "k3 must be > 0"),
    ('controller = "asmc"\n[gains\n', "invalid TOML"),
])
def test_bad_gains_file_is_named(tmp_path, text, needle):
    path = tmp_path / "g.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=re.escape(needle)) as info:
        load_tuned(path)
    assert str(path) in str(info.value)


# ---------------------------------------------------------------------- the command
def test_six_trials_write_gains_that_run_reproduces(tmp_path, capsys):
    out = tmp_path / "tuned"
    assert main(["tune", *SHORT, "--trials", "6", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert len([line for line in printed.splitlines() if TRIAL_LINE.match(line)]) == 6
    for name in ("gains.toml", "summary.md", "history.png", "trials.csv", "study.db"):
        assert (out / name).is_file(), name
    study = _study(out)
    assert len(_finished(study)) == 6 and len(study.trials) == 6
    # Trial 0 is the defaults: every scaled term is 1, so the cost is the sum of the weights.
    assert study.trials[0].user_attrs["defaults"]
    assert study.trials[0].value == pytest.approx(1.0 + 0.5 + 0.2, rel=1e-12)
    tuned = load_tuned(out / "gains.toml")
    best = study.trials[tuned.provenance["trial"]]
    complete = [t for t in study.trials if t.state == TrialState.COMPLETE and
                t.user_attrs["feasible"]]
    assert best.value == min(t.value for t in complete)
    assert main(["run", *SHORT, "--gains", str(out / "gains.toml"), "--out", str(tmp_path / "run"),
                 "--no-figures", "--quiet"]) == 0
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text(encoding="utf-8"))
    for key, value in best.user_attrs["metrics"].items():
        if key in metrics:
            assert metrics[key] == value, key          # exactly, not approximately
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "| | defaults | tuned |" in summary and f"best: trial {best.number}" in summary
    # The API takes the file too.
    gains = load_gains(out / "gains.toml")
    ctrl = uwrctl_pin.NonsingularPPTSMC(uwrctl_pin.paper_leg(), gains=gains)
    assert ctrl.gains == tuned.gains


def _tune_process(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "tune", *SHORT, "--trials", "6", "--out", str(out),
                             "--no-figures", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})


def test_killed_study_resumes_with_the_same_command(tmp_path):
    out = tmp_path / "tuned"
    process = _tune_process(out)
    finished_lines = 0
    for line in process.stdout:
        finished_lines += bool(TRIAL_LINE.match(line))
        if finished_lines == 3:
            process.kill()
            break
    process.wait(timeout=60)
    process.stdout.close()
    process.stderr.close()
    assert process.returncode != 0
    before = {t.number: (t.state, t.params, t.values) for t in _finished(_study(out))}
    assert len(before) >= 3
    again = _tune_process(out)
    stdout, stderr = again.communicate(timeout=300)
    assert again.returncode == 0, stderr
    study = _study(out)
    finished = _finished(study)
    assert len(finished) == 6
    after = {t.number: (t.state, t.params, t.values) for t in finished}
    assert all(after[n] == kept for n, kept in before.items())    # none lost, none changed
    numbers = [t.number for t in study.trials]
    assert numbers == sorted(set(numbers))
    fresh = [t for t in finished if "retry_of" not in t.user_attrs]
    assert len({tuple(sorted(t.params.items())) for t in fresh}) == len(fresh)


def test_trial_of_a_dead_process_is_failed_and_run_again(tmp_path):
    out = tmp_path / "tuned"
    scenario = _short_scenario(0.3)
    tune(scenario, "nonsingular", 2, out=out, figures=False)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    study = _study(out)
    trial = study.ask()
    trial.set_user_attr("owner", {"host": socket.gethostname(), "pid": dead.pid})
    params = {name: trial.suggest_float(name, r.low, r.high, log=r.log)
              for name, r in default_ranges("nonsingular").items()}
    tune(scenario, "nonsingular", 4, out=out, figures=False)
    study = _study(out)
    stale = study.trials[trial.number]
    assert stale.state == TrialState.FAIL and "process ended" in stale.user_attrs["reason"]
    retried = [t for t in study.trials if t.user_attrs.get("retry_of") == trial.number]
    assert len(retried) == 1 and retried[0].params == params
    assert retried[0].state in (TrialState.COMPLETE, TrialState.PRUNED)
    assert len(_finished(study)) == 4


def test_two_workers_share_one_storage(tmp_path):
    out = tmp_path / "tuned"
    process = _tune_process(out, "--workers", "2")
    stdout, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr
    study = _study(out)
    assert len(study.trials) == 6 and len(_finished(study)) == 6
    assert sorted(t.number for t in study.trials) == list(range(6))
    owners = {t.user_attrs["owner"]["pid"] for t in study.trials}
    assert len(owners) == 2
    assert len({tuple(sorted(t.params.items())) for t in study.trials}) == 6
    assert sorted(int(TRIAL_LINE.match(line).group(1)) for line in stdout.splitlines()
                  if TRIAL_LINE.match(line)) == list(range(6))


@pytest.mark.parametrize(("ranges", "extra", "needle"), [
    ('[ranges.nonsingular]\nkapa = [1.0, 10.0]\n', [], "unknown gain 'kapa'"),
    ('[ranges.pid]\nkp = [1.0, 10.0]\n', [], "[ranges.pid]: unknown controller 'pid'"),
    ('[ranges.nonsingular]\nkappa = [10.0, 10.0]\n', [], "low must be < high"),
    ('[ranges.nonsingular]\nmu = [0.5, 1.5]\n', [], "outside what NonsingularGains allows"),
    (None, ["--storage", "not-a-url"], "invalid storage URL"),
    (None, ["--storage", "nosuchdb://host/x"], "cannot open storage"),
    (None, ["--trials", "0"], "--trials: must be >= 1"),
    (None, ["--trials", "-2"], "--trials: must be >= 1"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, ranges, extra, needle):
    args = ["tune", *SHORT, "--out", str(tmp_path / "o")]
    if ranges is not None:
        (tmp_path / "r.toml").write_text(ranges, encoding="utf-8")
        args += ["--ranges", str(tmp_path / "r.toml")]
    if "--trials" not in extra:
        args += ["--trials", "3"]
    assert main(args + extra) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uwrctl: error:") and needle in lines[0]
    assert not (tmp_path / "o" / "study.db").exists()


def test_resume_with_other_options_is_refused(tmp_path, capsys):
    out = tmp_path / "tuned"
    scenario = _short_scenario(0.3)
    tune(scenario, "nonsingular", 1, out=out, figures=False)
    assert main(["tune", *SHORT, "--trials", "2", "--out", str(out), "--pareto"]) == 2
    assert "was made with another pareto" in capsys.readouterr().err


def test_pareto_study_saves_the_front(tmp_path):
    out = tmp_path / "front"
    result = tune(_short_scenario(0.3), "nonsingular", 5, out=out, pareto=True)
    for name in ("pareto.csv", "pareto.png", "history.png", "gains.toml"):
        assert (out / name).is_file(), name
    front = result.front
    assert front and result.best_trial in front
    values = [t.values for t in front]
    for a in values:   # no member of the front dominates another
        assert not any(b[0] <= a[0] and b[1] <= a[1] and b != a for b in values)
    assert sorted(p.name for p in (out / "pareto").iterdir()) == sorted(
        f"trial-{t.number}.toml" for t in front)


def test_robust_trials_run_on_the_same_plants(tmp_path):
    result = tune(_short_scenario(0.3), "nonsingular", 2, out=tmp_path / "r", robust=2,
                  figures=False)
    trials = [t for t in result.study.trials if t.state == TrialState.COMPLETE]
    assert trials
    for trial in trials:
        plants = trial.user_attrs["plants"]
        assert len(plants) == 2
        assert trial.value == pytest.approx(np.mean([p["cost"] for p in plants]), rel=1e-12)
    assert len(result.tuned.scores) == 2 and len(result.defaults.scores) == 2


def test_trials_run_on_the_compiled_engine(tmp_path, monkeypatch):
    """The tuner's runs (with their running-cost monitor) take the compiled engine as they are."""
    import uwrctl_pin.tune.objective as objective

    engines: list[str] = []
    real = objective.run_scenario

    def recording(*args, **kwargs):
        result = real(*args, **kwargs)
        engines.append(result.info["engine"])
        return result

    monkeypatch.setattr(objective, "run_scenario", recording)
    tune(_short_scenario(0.3), "nonsingular", 2, out=tmp_path / "t", figures=False)
    assert len(engines) >= 2 and set(engines) == {"compiled"}
