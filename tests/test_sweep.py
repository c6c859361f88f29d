"""Monte Carlo sweeps: spec parsing, seeding, plant mismatch, the Parquet store, Dask.

The Dask checks run a real LocalCluster of 2 worker processes: the same table as a serial
sweep; a worker killed (SIGKILL) mid-sweep is survived with no run lost or duplicated; a
``uwrctl sweep`` subprocess killed after it wrote rows resumes. Runs are 0.5-1 s of
simulated time so the whole file stays a few seconds of CPU per check.
"""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pyarrow.parquet as pq
import pytest

from uwrctl_pin import paper_leg
from uwrctl_pin.cli import main
from uwrctl_pin.legs.perturb import UnphysicalInertiaError, foot_point, perturbed_leg
from uwrctl_pin.sweep import runner
from uwrctl_pin.sweep.runner import (
    Execution,
    rerun,
    run_one,
    run_with_result,
    stays_in_process,
    sweep,
)
from uwrctl_pin.sweep.spec import SweepSpecError, parse_sweep_spec, sample_seed, set_path
from uwrctl_pin.sweep.store import TIMING_COLUMNS, SweepStore
from uwrctl_pin.sweep.summary import wilson_interval

ROOT = Path(__file__).resolve().parents[1]


def _spec_data(samples: int = 6, duration: float = 0.5, **parameters) -> dict:
    return {
        "sweep": {"name": "t", "scenario": "paper-4.3", "controllers": ["nonsingular", "asmc"],
                  "samples": samples, "seed": 11},
        "set": {"simulation.duration": duration, "faults.0.onset": 0.2,
                "metrics.window_start": 0.1},
        "parameters": parameters or {
            "plant.mass.*": {"dist": "uniform", "low": -0.5, "high": 0.5},
            "plant.inertia.link2": {"dist": "uniform", "low": -0.5, "high": 0.5},
            "faults.0.effectiveness": {"dist": "uniform", "low": 0.1, "high": 1.0},
            "disturbance.fraction": {"dist": "choice", "values": [0.0, 0.05]},
            "plant.payload": {"dist": "grid", "values": [0.0, 0.5]},
        },
    }


def _spec_file(tmp_path: Path, samples: int = 6, duration: float = 0.5) -> Path:
    data = _spec_data(samples, duration)
    lines = ["[sweep]", 'name = "t"', 'scenario = "paper-4.3"',
             'controllers = ["nonsingular", "asmc"]', f"samples = {samples}", "seed = 11",
             "[set]", f'"simulation.duration" = {duration}', '"faults.0.onset" = 0.2',
             '"metrics.window_start" = 0.1', "[parameters]"]
    for path, table in data["parameters"].items():
        items = ", ".join(f"{k} = {v!r}".replace("'", '"') for k, v in table.items())
        lines.append(f'"{path}" = {{ {items} }}')
    path = tmp_path / "spec.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _without_timing(table):
    return table.drop_columns(list(TIMING_COLUMNS))


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory):
    """The reference: the small sweep run serially in this process."""
    out = tmp_path_factory.mktemp("serial")
    outcome = sweep(parse_sweep_spec(_spec_data()), out, serial=True, progress=False,
                    summary=True)
    return outcome


# --------------------------------------------------------------------------- the spec
def test_runs_and_seeds_follow_the_documented_layout():
    spec = parse_sweep_spec(_spec_data())
    assert spec.n_samples == 6 * 2 and spec.n_runs == 24  # a grid of 2 payloads
    plan = spec.plan(13, paper_leg())
    assert (plan.sample, plan.controller) == (6, "asmc")
    assert plan.values["plant.payload"] == 0.5  # sample 6 is in the second grid cell
    child = np.random.SeedSequence(11).spawn(7)[6]
    assert plan.seed == sample_seed(11, 6) == int(child.generate_state(1, np.uint64)[0])
    # both controllers of a sample meet the same draws
    assert spec.plan(12, paper_leg()).values == plan.values
    for run_id in range(0, 24, 2):
        values = spec.plan(run_id, paper_leg()).values
        assert -0.5 <= values["plant.mass.*"] <= 0.5
        assert 0.1 <= values["faults.0.effectiveness"] <= 1.0
        assert values["disturbance.fraction"] in (0.0, 0.05)
        assert plan.mapping["faults"][0]["onset"] == 0.2  # [set] applied


def test_log_uniform_and_normal_draws_have_their_laws():
    spec = parse_sweep_spec(_spec_data(
        samples=400, **{
            "controller.gains.nonsingular.kappa": {"dist": "log-uniform", "low": 10,
                                                   "high": 1000},
            "initial.q.0": {"dist": "normal", "mean": 0.2, "std": 0.01}}))
    draws = [spec.plan(2 * k).values for k in range(400)]
    logs = np.log10([d["controller.gains.nonsingular.kappa"] for d in draws])
    assert logs.min() >= 1 and logs.max() <= 3
    # log10 kappa ~ U(1, 3): mean 2, sd 2/sqrt(12); 400 draws -> 4 standard errors
    assert abs(logs.mean() - 2.0) < 4 * (2 / math.sqrt(12)) / 20
    q0 = np.array([d["initial.q.0"] for d in draws])
    assert abs(q0.mean() - 0.2) < 4 * 0.01 / 20 and 0.008 < q0.std() < 0.012
    assert spec.plan(0).mapping["initial"]["q"][0] == draws[0]["initial.q.0"]


def test_set_path_sets_lists_and_creates_tables():
    mapping = {"reference": {"amplitude": [1.0, 2.0]}, "faults": [{"onset": 1.0}]}
    set_path(mapping, "reference.amplitude", 0.3)
    set_path(mapping, "faults.0.onset", 4.0)
    set_path(mapping, "water.current.speed", 0.5, create=True)
    assert mapping == {"reference": {"amplitude": [0.3, 0.3]}, "faults": [{"onset": 4.0}],
                       "water": {"current": {"speed": 0.5}}}
    with pytest.raises(SweepSpecError, match="faults.1"):
        set_path(mapping, "faults.1.onset", 2.0)


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d["parameters"].update({"faults.0.effectivenes": {"dist": "uniform", "low": 0,
                                                                 "high": 1}}),
     "unknown parameter path 'faults.0.effectivenes'; valid paths: .*faults.0.effectiveness"
     ".*plant.mass.link1.*plant.payload"),
    (lambda d: d["parameters"].update({"faults.0.onset": {"dist": "uniform", "low": 3,
                                                          "high": 1}}),
     "'faults.0.onset': low = 3 > high = 1"),
    (lambda d: d["sweep"].update(samples=0), "'sweep.samples' must be an integer >= 1, got 0"),
    (lambda d: d["sweep"].update(samples=-3), "must be an integer >= 1, got -3"),
    (lambda d: d["parameters"].update({"plant.mass.link9": {"dist": "uniform", "low": 0,
                                                            "high": 1}}),
     "unknown parameter path 'plant.mass.link9'"),
    (lambda d: d["parameters"].update({"faults.0.onset": {"dist": "beta", "low": 0}}),
     "unknown dist 'beta'; choose from uniform, normal, log-uniform, choice, grid"),
    (lambda d: d["sweep"].update(controllers=["pid"]), "unknown controller 'pid'"),
    (lambda d: d["set"].update({"simulation.dt": -1.0}), "dt must be > 0"),
])
def test_bad_specs_name_the_culprit(change, message):
    data = copy.deepcopy(_spec_data())
    change(data)
    with pytest.raises(SweepSpecError, match=message):
        parse_sweep_spec(data)


def test_bad_specs_on_the_command_line_are_one_line_exit_2(tmp_path, capsys):
    good = _spec_file(tmp_path)
    text = good.read_text()
    cases = {
        "path": text.replace('"faults.0.effectiveness"', '"faults.0.rho"'),
        "order": text.replace("low = 0.1, high = 1.0", "low = 1.0, high = 0.1"),
        "samples": text.replace("samples = 6", "samples = 0"),
    }
    for name, body in cases.items():
        spec = tmp_path / f"{name}.toml"
        spec.write_text(body)
        assert main(["sweep", str(spec), "--out", str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("uwrctl: error: ") and err.count("\n") == 1, err
    assert main(["sweep", str(good), "--out", str(tmp_path / "s"), "--scheduler",
                 "tcp://127.0.0.1:9", "--connect-timeout", "0.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err


# --------------------------------------------------------------------------- plant mismatch
def test_perturbed_leg_mass_and_payload_against_closed_forms():
    leg = paper_leg()
    nominal = leg.model.inertias[2]
    plant = perturbed_leg(leg, {"link2": {"mass": 0.5}}, payload=0.3)
    joint, point = foot_point(leg)
    assert joint == 2 and np.allclose(point, 2 * nominal.lever)
    m = 1.5 * nominal.mass
    total = plant.model.inertias[2]
    assert math.isclose(total.mass, m + 0.3)
    np.testing.assert_allclose(total.lever, (m * nominal.lever + 0.3 * point) / (m + 0.3))
    # a point mass adds m_p |r|^2 about the joint axis (z): I_zz about the joint
    about_joint = lambda inertia: inertia.inertia[2, 2] + inertia.mass * (  # noqa: E731
        inertia.lever[0] ** 2 + inertia.lever[1] ** 2)
    scaled = pin.Inertia(m, nominal.lever, nominal.inertia)
    assert math.isclose(about_joint(total), about_joint(scaled) + 0.3 * point[0] ** 2)
    assert leg.model.inertias[2].mass == nominal.mass  # the nominal leg is untouched
    with pytest.raises(UnphysicalInertiaError, match="link2"):
        perturbed_leg(leg, {"link2": {"inertia": -1.5}})


def test_unphysical_draws_are_redrawn_then_rejected_and_counted(tmp_path):
    # inertia errors ~ N(-0.9, 0.3): about a third of the draws go below -1 (unphysical)
    data = _spec_data(samples=12, **{"plant.inertia.*": {"dist": "normal", "mean": -0.9,
                                                         "std": 0.3}})
    spec = parse_sweep_spec(data)
    plans = [spec.plan(2 * k, paper_leg()) for k in range(12)]
    assert any(p.resampled for p in plans)
    assert all(p.values["plant.inertia.*"] > -1 for p in plans)
    data["sweep"]["max_resample"] = 0
    data["parameters"] = {"plant.inertia.*": {"dist": "uniform", "low": -3, "high": -2}}
    row = run_one(parse_sweep_spec(data), 1)
    assert row["status"] == "rejected" and "not a physical rigid body" in row["message"]
    assert row["E1"] is None


def test_the_controller_keeps_the_nominal_model(tmp_path):
    spec = parse_sweep_spec(_spec_data(**{"plant.mass.link2": {"dist": "grid",
                                                               "values": [1.0]}}))
    row, result = run_with_result(spec, 0)
    assert math.isclose(result.leg.model.inertias[2].mass, 2 * paper_leg().model.inertias[2].mass)
    assert result.info["leg_spec"] == {"source": "paper"}
    nominal = run_one(parse_sweep_spec(_spec_data(**{"plant.mass.link2": {
        "dist": "grid", "values": [0.0]}})), 0)
    assert row["E1"] != nominal["E1"]  # the plant differs, so the tracking does


# --------------------------------------------------------------------------- the store
def test_store_dedupes_ignores_torn_writes_and_refuses_another_sweep(tmp_path, serial_table):
    spec = parse_sweep_spec(_spec_data())
    store = SweepStore(tmp_path, spec)
    rows = serial_table.table.to_pylist()
    store.append(rows[:5])
    store.consolidate()
    store.append(rows[3:8])  # a client killed after consolidating, before deleting parts
    (store.parts / ".part-torn.parquet.x1.parquet").write_bytes(b"PAR1 torn")
    with pytest.raises(SweepSpecError, match="another uwrctl sweep is writing"):
        SweepStore(tmp_path, spec)  # a second client while the first one writes
    store.close()
    store = SweepStore(tmp_path, spec)  # a restart
    assert not list(store.parts.glob(".*"))
    table = store.table()
    assert table.column("run_id").to_pylist() == list(range(8))
    assert table.equals(serial_table.table.slice(0, 8))
    with pytest.raises(SweepSpecError, match="holds another sweep"):
        SweepStore(tmp_path, parse_sweep_spec(_spec_data(samples=7)))
    store.close()


def test_summary_and_wilson_interval(serial_table):
    z = 1.959963984540054
    for n in (1, 10, 250):
        assert wilson_interval(0, n) == pytest.approx((0.0, z * z / (n + z * z)))
        assert wilson_interval(n, n) == pytest.approx((n / (n + z * z), 1.0))
    low, high = wilson_interval(30, 100)
    assert low == pytest.approx(0.2189, abs=1e-4) and high == pytest.approx(0.3958, abs=1e-4)
    text = serial_table.summary["summary"].read_text()
    kept = sum(serial_table.table.column("bound_kept").to_pylist())
    assert "| nonsingular | 12 |" in text and "## Worst runs" in text
    assert kept >= 1 and serial_table.summary["quantiles"].is_file()
    assert serial_table.summary["kept:plant.mass.*"].is_file()


def test_a_rerun_reproduces_its_row_bit_for_bit(tmp_path, serial_table):
    spec = parse_sweep_spec(_spec_data())
    expected = _without_timing(serial_table.table).to_pylist()
    for run_id in (0, 17):
        row = rerun(spec, run_id, tmp_path / f"run-{run_id}", figures=False)
        assert {k: v for k, v in row.items() if k not in TIMING_COLUMNS} == expected[run_id]
        assert (tmp_path / f"run-{run_id}" / "trajectory.npz").is_file()
    with pytest.raises(SweepSpecError, match="not in 0 .. 23"):
        rerun(spec, 24, tmp_path / "x")


# --------------------------------------------------------------------------- Dask
@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=50) as local, Client(local) as client:
        yield client


def test_two_workers_give_the_serial_table(tmp_path, cluster, serial_table):
    outcome = sweep(parse_sweep_spec(_spec_data()), tmp_path, cluster, progress=False)
    assert outcome.ran == 24 and outcome.table.num_rows == 24
    assert _without_timing(outcome.table).equals(_without_timing(serial_table.table))
    assert len(cluster.scheduler_info()["workers"]) == 2


def test_a_killed_worker_is_survived(tmp_path, cluster, serial_table):
    killed = []

    def kill_a_busy_worker(rows):
        if killed:
            return
        busy = [addr for addr, keys in cluster.processing().items() if keys]
        if busy:
            pid = cluster.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed.append(busy[0])

    spec = parse_sweep_spec(_spec_data(samples=20))
    outcome = sweep(spec, tmp_path, cluster, progress=False, flush_rows=1,
                    on_rows=kill_a_busy_worker)
    assert killed, "no worker was busy when the first rows arrived"
    ids = outcome.table.column("run_id").to_pylist()
    assert ids == list(range(spec.n_runs))  # none lost, none duplicated
    assert set(outcome.table.column("status").to_pylist()) <= {"completed", "tracking_lost"}
    reference = sweep(spec, tmp_path / "serial", serial=True, progress=False, summary=False)
    assert _without_timing(outcome.table).equals(_without_timing(reference.table))
    cluster.wait_for_workers(2, timeout=60)  # the nanny restarted it


def test_auto_runs_a_small_sweep_here_and_a_large_one_on_a_cluster(tmp_path, serial_table,
                                                                    monkeypatch):
    spec = parse_sweep_spec(_spec_data())
    here = sweep(spec, tmp_path / "here", progress=False, summary=False)
    assert (here.execution, here.in_process, here.ran) == (Execution.SERIAL, 24, 24)
    assert _without_timing(here.table).equals(_without_timing(serial_table.table))
    # No work is small enough: after the one run that measures, the rest goes to a
    # LocalCluster of one worker, and the table is the same.
    monkeypatch.setattr(runner, "IN_PROCESS_SECONDS", 0.0)
    there = sweep(spec, tmp_path / "there", workers=1, progress=False, summary=False)
    assert (there.execution, there.in_process, there.ran) == (Execution.CLUSTER, 1, 24)
    assert _without_timing(there.table).equals(_without_timing(serial_table.table))


@pytest.mark.parametrize(("times", "left", "here"), [
    ([], 10_000, True),                 # nothing measured yet: one run measures
    ([5.0], 1, True),                   # 5 s left
    ([5.0], 3, False),                  # 15 s left
    ([3.0, 0.02, 0.04], 300, True),     # the first run (kernels loading) is not typical
    ([3.0, 0.02, 0.04], 400, False),    # 12 s left
    ([60.0], 0, True),                  # nothing left
])
def test_stays_in_process_estimates_the_work_left(times, left, here):
    assert runner.IN_PROCESS_SECONDS == 10.0
    assert stays_in_process(times, left) is here


def test_bad_execution_and_flags_are_named(tmp_path, capsys):
    with pytest.raises(SweepSpecError, match="execution must be one of auto, cluster, serial, "
                                             "got 'threads'"):
        sweep(parse_sweep_spec(_spec_data()), tmp_path / "a", execution="threads")
    with pytest.raises(SweepSpecError, match="workers must be an integer >= 1, got 0"):
        sweep(parse_sweep_spec(_spec_data()), tmp_path / "b", workers=0)
    spec_path = _spec_file(tmp_path)
    assert main(["sweep", str(spec_path), "--out", str(tmp_path / "c"), "--serial",
                 "--cluster"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--serial runs in this process" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "c").exists()


def test_a_killed_client_resumes_with_the_same_command(tmp_path, serial_table):
    spec_path = _spec_file(tmp_path, samples=6)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "uwrctl_pin.cli", "sweep", str(spec_path), "--out",
               str(out), "--workers", "1", "--cluster", "--flush-every", "1", "--progress",
               "--quiet"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen(command, env=env, start_new_session=True,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        # wait for the client to say a part is on disk (not for time)
        for line in process.stdout:
            if line.startswith("progress: "):
                break
        else:
            raise AssertionError("the sweep ended before writing a part")
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the client and its cluster, at once
        process.wait()
    written = SweepStore(out, parse_sweep_spec(_spec_data())).table().num_rows
    assert 1 <= written < 24
    again = subprocess.run(command[:-2], env=env, capture_output=True, text=True, check=True)
    assert f"{24 - written} runs done now, {written} found done, 24 / 24" in again.stdout
    table = pq.read_table(out / "results.parquet")
    assert _without_timing(table).equals(_without_timing(serial_table.table))
    assert not list((out / "parts").iterdir())


def test_cli_rerun_and_summary_only(tmp_path, serial_table, capsys):
    spec_path = _spec_file(tmp_path)
    out = serial_table.out
    assert main(["sweep", str(spec_path), "--out", str(out), "--rerun", "3"]) == 0
    row = json.loads((out / "run-3" / "row.json").read_text())
    expected = _without_timing(serial_table.table).to_pylist()[3]
    assert {k: v for k, v in row.items() if k in expected} == expected
    assert (out / "run-3" / "errors.png").is_file()
    assert main(["sweep", str(spec_path), "--out", str(out), "--summary-only"]) == 0
    assert "24 / 24 runs; summary:" in capsys.readouterr().out


@pytest.mark.parametrize("execution", ["serial", "auto"])
def test_a_run_that_raises_is_an_error_row_here_too(tmp_path, monkeypatch, execution):
    """In this process as on Dask (a task Dask gives up on): the run's row says error."""
    real = runner.run_scenario

    def flaky(scenario, controller=None, **kwargs):
        if controller == "asmc":
            raise TypeError("a bug in a user's part")
        return real(scenario, controller=controller, **kwargs)

    monkeypatch.setattr(runner, "run_scenario", flaky)
    outcome = sweep(parse_sweep_spec(_spec_data(samples=2, duration=0.1)), tmp_path / "out",
                    execution=execution, progress=False, summary=False)
    rows = outcome.table.to_pylist()
    assert outcome.ran == len(rows) == 8  # 2 samples x 2 payloads x 2 controllers
    for row in rows:
        if row["controller"] == "asmc":
            assert row["status"] == "error", row
            assert row["message"] == "TypeError: a bug in a user's part"
        else:
            assert row["status"] in ("completed", "tracking_lost"), row
        assert row["wall_time"] >= 0
