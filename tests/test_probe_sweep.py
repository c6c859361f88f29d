"""Sweep defects of the issue-22 probe: fingerprints on every entry point, damaged stores,
summaries of failed runs, integer keys, unbounded sweeps and schedulers that are not Dask.

The sweeps here are tiny (one or two controllers, 0.1-0.2 s runs, serial) so each check
costs a few seconds.
"""

from __future__ import annotations

import json
import socket
import struct
import threading
import warnings
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from uwrctl_pin.cli import main
from uwrctl_pin.limits import MAX_SWEEP_RUNS
from uwrctl_pin.sweep.runner import connect, rerun, sweep
from uwrctl_pin.sweep.spec import SweepSpecError, load_sweep_spec, parse_sweep_spec
from uwrctl_pin.sweep.store import TIMING_COLUMNS, SweepStore, SweepStoreWarning
from uwrctl_pin.sweep.summary import write_summary


def _data(seed: int = 11, samples: int = 3, **parameters) -> dict:
    return {"sweep": {"name": "p", "scenario": "paper-4.3", "controllers": ["nonsingular"],
                      "samples": samples, "seed": seed},
            "set": {"simulation.duration": 0.1},
            "parameters": parameters or {
                "faults.0.effectiveness": {"dist": "uniform", "low": 0.1, "high": 1.0}}}


def _spec_file(folder: Path, seed: int) -> Path:
    path = folder / f"spec-{seed}.toml"
    path.write_text(f"""[sweep]
name = "p"
scenario = "paper-4.3"
controllers = ["nonsingular"]
samples = 3
seed = {seed}
[set]
"simulation.duration" = 0.1
[parameters]
"faults.0.effectiveness" = {{ dist = "uniform", low = 0.1, high = 1.0 }}
""")
    return path


def _plain(table: pa.Table) -> list[dict]:
    return table.drop_columns(list(TIMING_COLUMNS)).to_pylist()


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """A complete 3-run sweep folder (never changed: tests copy it)."""
    out = tmp_path_factory.mktemp("done") / "sweep"
    outcome = sweep(parse_sweep_spec(_data()), out, serial=True, progress=False, summary=False)
    return out, outcome.table


def _copy(done, tmp_path: Path) -> Path:
    import shutil

    out = tmp_path / "sweep"
    shutil.copytree(done[0], out)
    return out


# ------------------------------------------------------------------ fingerprints
def test_rerun_and_summary_of_another_spec_are_refused_and_write_nothing(done, tmp_path,
                                                                          capsys):
    out = _copy(done, tmp_path)
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    other = parse_sweep_spec(_data(seed=12))
    with pytest.raises(SweepSpecError, match="holds another sweep"):
        rerun(other, 1, out / "run-1", figures=False)
    spec_path = _spec_file(tmp_path, seed=12)
    for extra in (["--rerun", "1"], ["--summary-only"]):
        assert main(["sweep", str(spec_path), "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "holds another sweep" in err
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
    # the same spec reruns, and its row.json names the sweep it belongs to
    row = rerun(parse_sweep_spec(_data()), 1, out / "run-1", figures=False)
    assert row["E1"] == done[1].column("E1")[1].as_py()
    record = json.loads((out / "run-1" / "row.json").read_text())
    assert record["fingerprint"] == parse_sweep_spec(_data()).fingerprint()


def test_summary_only_of_an_empty_folder_creates_nothing(tmp_path, capsys):
    spec_path = _spec_file(tmp_path, seed=11)
    out = tmp_path / "none"
    assert main(["sweep", str(spec_path), "--out", str(out), "--summary-only"]) == 2
    assert "holds no rows" in capsys.readouterr().err
    assert not out.exists()


# ------------------------------------------------------------------ damaged stores
@pytest.mark.parametrize("damage", ["truncated table", "empty part", "garbage table"])
def test_a_damaged_file_is_named_and_its_runs_run_again(done, tmp_path, damage):
    out = _copy(done, tmp_path)
    spec = parse_sweep_spec(_data())
    table = out / "results.parquet"
    if damage == "empty part":
        # rows 1-2 in the table, row 0's part emptied (a torn disk, not a torn write)
        pq.write_table(done[1].slice(1, 2), table)
        part = out / "parts" / "part-00000000000000000001-1-1.parquet"
        part.write_bytes(b"")
        damaged = part
    else:
        data = table.read_bytes()
        table.write_bytes(data[:len(data) // 2] if damage == "truncated table" else b"x" * 99)
        damaged = table
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with SweepStore(out, spec, readonly=True) as store:
            partial = store.table()
    assert [str(damaged) in str(w.message) for w in caught if w.category is SweepStoreWarning]\
        == [True]
    assert damaged.is_file()  # a summary moves nothing
    with pytest.warns(SweepStoreWarning, match="run again"):
        outcome = sweep(spec, out, serial=True, progress=False, summary=False)
    assert outcome.ran == 3 - partial.num_rows
    assert _plain(outcome.table) == _plain(done[1])
    assert len(list((out / "damaged").iterdir())) == 1


def test_a_damaged_sweep_json_is_rewritten_or_refused(done, tmp_path, capsys):
    out = _copy(done, tmp_path)
    (out / "sweep.json").write_text("{not json")
    with pytest.warns(SweepStoreWarning, match="sweep.json"):
        outcome = sweep(parse_sweep_spec(_data()), out, serial=True, progress=False,
                        summary=False)
    assert outcome.ran == 0
    assert json.loads((out / "sweep.json").read_text())["fingerprint"] \
        == parse_sweep_spec(_data()).fingerprint()
    (out / "sweep.json").write_bytes(b"\xff\xfe")
    spec_path = _spec_file(tmp_path, seed=12)
    assert main(["sweep", str(spec_path), "--out", str(out), "--serial"]) == 2
    err = capsys.readouterr().err
    assert "sweep.json is damaged" in err and "results.parquet holds another sweep" in err


# ------------------------------------------------------------------ summaries
def test_a_summary_of_failures_is_a_summary(tmp_path):
    spec = parse_sweep_spec({**_data(samples=2), "parameters": {
        "faults.0.effectiveness": {"dist": "uniform", "low": 2.0, "high": 3.0}}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no log scale of no data, no empty-slice warning
        outcome = sweep(spec, tmp_path / "all-errors", serial=True, progress=False)
    assert set(outcome.table.column("status").to_pylist()) == {"error"}
    text = outcome.summary["summary"].read_text()
    assert "| nonsingular | 2 | 0 / 0 | - |" in text and "rho must lie in [0, 1]" in text


def test_a_summary_with_one_controller_all_failed_or_none_completed(done, tmp_path):
    spec = parse_sweep_spec(_data())
    table = done[1]
    for status in ("error", "tracking_lost"):
        column = pa.array([status] * table.num_rows)
        broken = table.set_column(table.schema.get_field_index("status"), "status", column)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            paths = write_summary(broken, spec, tmp_path / status)
        assert paths["summary"].is_file() and paths["quantiles"].is_file()


# ------------------------------------------------------------------ integer keys, sizes
def test_an_integer_key_is_swept_with_integers(tmp_path):
    spec = parse_sweep_spec({**_data(samples=1), "set": {"simulation.duration": 0.05,
                                                         "simulation.substeps": 1},
                             "parameters": {"simulation.substeps": {
                                 "dist": "grid", "low": 1, "high": 3, "num": 3},
                                 "disturbance.fraction": {"dist": "choice",
                                                          "values": [0, 0.05]}}})
    assert spec.parameters["simulation.substeps"].grid() == [1, 2, 3]
    outcome = sweep(spec, tmp_path, serial=True, progress=False, summary=False)
    assert outcome.table.column("status").to_pylist() == ["completed"] * 3
    assert outcome.table.column("param.simulation.substeps").to_pylist() == [1, 2, 3]
    assert outcome.table.column("steps").to_pylist() == [50] * 3
    assert outcome.table.column("param.disturbance.fraction").type == pa.float64()


@pytest.mark.parametrize("parameters, samples, needle", [
    ({"plant.payload": {"dist": "grid", "low": 0.0, "high": 1.0, "num": 10**9}}, 1,
     "num = 1000000000"),
    ({"plant.payload": {"dist": "grid", "low": 0.0, "high": 1.0, "num": 1000},
      "faults.0.effectiveness": {"dist": "grid", "low": 0.1, "high": 1.0, "num": 1001}}, 1,
     "1e+06 runs (1 samples x 1000 (plant.payload) x 1001 (faults.0.effectiveness)"),
    ({}, 10**12, "1e+12 runs"),
])
def test_an_unbounded_sweep_is_refused_before_any_work(tmp_path, parameters, samples, needle):
    data = _data(samples=samples)
    if parameters:
        data["parameters"] = parameters
    with pytest.raises(SweepSpecError, match="limit") as error:
        parse_sweep_spec(data)
    assert needle in str(error.value) and str(MAX_SWEEP_RUNS) in str(error.value).replace(
        f"{MAX_SWEEP_RUNS:.0e}", str(MAX_SWEEP_RUNS))


def test_a_spec_that_is_not_utf8_is_named(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(_spec_file(tmp_path, 11).read_bytes().replace(b'"p"', b'"\xe9"'))
    with pytest.raises(SweepSpecError, match=r"not UTF-8 text \(byte"):
        load_sweep_spec(path)


# ------------------------------------------------------------------ schedulers
class _Peer:
    """A TCP server on a free port that sends ``greeting`` (maybe nothing) and holds on."""

    def __init__(self, greeting: bytes):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.greeting = greeting
        self.clients: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                client, _ = self.sock.accept()
            except OSError:
                return
            self.clients.append(client)
            client.sendall(self.greeting)

    def close(self) -> None:
        self.sock.close()
        for client in self.clients:
            client.close()


@pytest.mark.parametrize("greeting, needle", [
    (b"", "no Dask handshake"),                                       # an HTTP server
    (struct.pack("<Q", 2**61), "first message of 2305843009213693952 bytes"),  # huge length
])
def test_a_scheduler_that_is_not_dask_is_one_line_within_the_timeout(tmp_path, capsys,
                                                                     greeting, needle):
    peer = _Peer(greeting)
    try:
        out = tmp_path / "out"
        code = main(["sweep", str(_spec_file(tmp_path, 11)), "--out", str(out),
                     "--scheduler", f"tcp://127.0.0.1:{peer.port}", "--connect-timeout", "1"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and needle in err
        assert not out.exists()  # no .lock, parts/, table or sweep.json
    finally:
        peer.close()


@pytest.mark.parametrize("timeout", [float("nan"), float("inf"), -1.0, 0.0])
def test_a_bad_connect_timeout_is_named(timeout):
    with pytest.raises(SweepSpecError, match="connect timeout"):
        connect("tcp://127.0.0.1:9", timeout=timeout)


def test_a_real_scheduler_passes_the_handshake_check():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        client, owned = connect(cluster.scheduler_address, timeout=10)
        assert owned is None and client.scheduler_info()["address"] == cluster.scheduler_address
        client.close()


def test_a_summary_where_one_controller_only_failed(done, tmp_path):
    spec = parse_sweep_spec(_data())
    good = done[1]
    bad = good.set_column(good.schema.get_field_index("controller"), "controller",
                          pa.array(["asmc"] * good.num_rows))
    bad = bad.set_column(bad.schema.get_field_index("status"), "status",
                         pa.array(["rejected"] * good.num_rows))
    bad = bad.set_column(bad.schema.get_field_index("run_id"), "run_id",
                         pa.array([i + good.num_rows for i in range(good.num_rows)]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = write_summary(pa.concat_tables([good, bad]), spec, tmp_path)
    text = paths["summary"].read_text()
    assert "| asmc | 3 | 0 / 0 | - |" in text and "| nonsingular | 3 |" in text


def test_a_sweep_takes_a_scenario_object_as_run_scenario_and_tune_do():
    import uwrctl_pin as u
    from uwrctl_pin.sweep.spec import parse_sweep_spec

    def spec(scenario):
        return parse_sweep_spec({"sweep": {"scenario": scenario, "samples": 3, "seed": 1,
                                           "controllers": ["nonsingular"]},
                                 "parameters": {"simulation.duration": {
                                     "dist": "uniform", "low": 0.1, "high": 0.2}}})

    by_name, by_object = spec("paper-4.1"), spec(u.load_scenario("paper-4.1"))
    assert by_name.n_runs == by_object.n_runs == 3
    for run in range(3):
        a, b = by_name.plan(run, None), by_object.plan(run, None)
        assert a.values == b.values
        assert u.scenario.parse_scenario(a.mapping).to_toml() == \
            u.scenario.parse_scenario(b.mapping).to_toml()
