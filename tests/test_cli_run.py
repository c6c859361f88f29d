"""``uwrctl run`` / ``compare`` as a subprocess: outputs, bad inputs, Ctrl-C."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import uwrctl_pin
from uwrctl_pin.results.folders import PAPER_TABLE2

CLI = [sys.executable, "-m", "uwrctl_pin.cli"]
METRIC_KEYS = {"E1", "E2", "T0", "bound_violated", "min_margin", "max_abs_tau", "chattering",
               "window"}
MANIFEST_KEYS = {"dt", "duration", "controller", "scenario", "leg", "joints", "events", "info"}
ARRAYS = {"t", "q", "v", "q_d", "e", "bound", "tau", "tau_applied"}


def uwrctl(*args, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def _check_run_dir(out: Path, figures: bool) -> dict:
    """The run folder's manifest merged with its metrics."""
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert METRIC_KEYS <= set(metrics), METRIC_KEYS - set(metrics)
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert MANIFEST_KEYS <= set(manifest), MANIFEST_KEYS - set(manifest)
    metrics = {**manifest, **metrics}
    with np.load(out / "trajectory.npz") as data:
        assert ARRAYS <= set(data.files), ARRAYS - set(data.files)
        assert np.isfinite(data["tau"]).all()
    for name in ("errors.png", "torques.png"):
        assert (out / name).is_file() == figures
    return metrics


def test_run_paper(tmp_path):
    """run paper-4.1: metrics.json, trajectory.npz and both figures."""
    out = tmp_path / "run"
    proc = uwrctl("run", "paper-4.1", "--duration", 3, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    metrics = _check_run_dir(out, figures=True)
    assert metrics["scenario"] == "paper-4.1"
    assert metrics["duration"] == pytest.approx(3.0)
    assert metrics["bound_violated"] is False
    for name in ("errors.png", "torques.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_urdf_generic(tmp_path):
    """run --urdf <bundled 3-link> --controller integral: the generic scenario."""
    out = tmp_path / "run"
    urdf = uwrctl_pin.legs.bundled_urdf("uwr_leg_3link")
    proc = uwrctl("run", "--urdf", urdf, "--duration", 2, "--controller", "integral",
                  "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    metrics = _check_run_dir(out, figures=True)
    assert metrics["controller"] == "integral"
    assert len(metrics["joints"]) == 3


def test_run_robot_no_figures(tmp_path):
    """run --robot solo12 --no-figures."""
    out = tmp_path / "run"
    proc = uwrctl("run", "--robot", "solo12", "--duration", 2, "--out", out, "--quiet",
                  "--no-figures")
    assert proc.returncode == 0, proc.stderr
    metrics = _check_run_dir(out, figures=False)
    assert len(metrics["joints"]) == 3


def test_compare_table2(tmp_path):
    """compare paper-4.3: the table beside the paper's values, table2.json and table2.md."""
    out = tmp_path / "cmp"
    proc = uwrctl("compare", "paper-4.3", "--out", out, "--quiet", "--no-figures", timeout=300)
    assert proc.returncode == 0, proc.stderr
    for name, values in PAPER_TABLE2.items():
        for key in ("E1", "E2", "T0"):
            assert f"{values[key]:.4g}" in proc.stdout, (name, key)
    table = json.loads((out / "table2.json").read_text(encoding="utf-8"))
    for name in ("asmc", "aftsmc", "nonsingular", "integral"):
        assert set(table[name]) >= {"E1", "E2", "T0"}
        assert all(np.isfinite(table[name][k]) for k in ("E1", "E2", "T0"))
    markdown = (out / "table2.md").read_text(encoding="utf-8")
    assert "Nonsingular PPTSMC" in markdown and "Integral PPTSMC" in markdown


def _bad_urdf(tmp_path: Path) -> list:
    path = tmp_path / "broken.urdf"
    path.write_text('<?xml version="1.0"?>\n<robot name="x"><link name="a">', encoding="utf-8")
    return ["run", "--urdf", path, "--duration", 1, "--out", tmp_path / "o", "--quiet"]


def _unknown_key(tmp_path: Path) -> list:
    import importlib.resources

    text = (importlib.resources.files("uwrctl_pin.scenario.bundled") / "paper-4.1.toml").read_text(
        encoding="utf-8")
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("[simulation]\n", "[simulation]\nspeed = 3\n"),
                    encoding="utf-8")
    return ["run", path, "--out", tmp_path / "o", "--quiet"]


BAD_INPUTS = {
    "unknown_scenario": (lambda tmp: ["run", "no-such-scenario", "--out", tmp / "o", "--quiet"],
                         "no-such-scenario"),
    "malformed_urdf": (_bad_urdf, "broken.urdf"),
    "unknown_joint": (lambda tmp: ["run", "--robot", "solo12", "--joints", "FL_HAA,FL_ANKLE",
                                   "--duration", 1, "--out", tmp / "o", "--quiet"], "FL_ANKLE"),
    "scenario_unknown_key": (_unknown_key, "simulation.speed"),
    "negative_dt": (lambda tmp: ["run", "paper-4.1", "--dt", -1, "--out", tmp / "o", "--quiet"],
                    "dt"),
}


@pytest.mark.parametrize("case", BAD_INPUTS, ids=list(BAD_INPUTS))
def test_bad_input_exits_2_with_one_line(case, tmp_path):
    """Bad inputs: exit status 2, exactly one stderr line naming the culprit, no traceback."""
    make, culprit = BAD_INPUTS[case]
    proc = uwrctl(*make(tmp_path))
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert lines[0].startswith("uwrctl: error:"), lines[0]
    assert culprit in lines[0], lines[0]
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_ctrl_c_exits_130_without_half_files(tmp_path):
    """SIGINT inside the simulation loop: exit 130, one line, no half-written metrics.json.

    Synchronised on the run's own ``progress: 0.1`` line (never on a sleep): the signal
    arrives while the loop runs, however loaded the machine is.
    """
    out = tmp_path / "run"
    proc = subprocess.Popen([*CLI, "run", "paper-4.1", "--duration", "20", "--out", str(out),
                             "--quiet", "--progress"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    watchdog = threading.Timer(300, proc.kill)  # hang detection only
    watchdog.start()
    try:
        for line in proc.stdout:
            if line.strip() == "progress: 0.1":
                break
        assert proc.poll() is None, "the run ended before the interrupt"
        proc.send_signal(signal.SIGINT)
    finally:
        watchdog.cancel()
    try:
        _, stderr = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    assert proc.returncode == 130, (proc.returncode, stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0], stderr
    assert "Traceback" not in stderr
    if (out / "metrics.json").exists():
        json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    if out.exists():
        assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
