"""SIGINT and SIGTERM at many points of ``uwrctl run``, ``compare``, ``view`` and ``run --view``.

Every case starts the CLI with ``--progress``, waits for one of the lines it prints
(``progress: load``, ``progress: simulate ...``, ``progress: 0.3``, ``progress: write``,
``progress: figures``), sends the signal, and finds: exit 130 (SIGINT) or 143 (SIGTERM),
exactly one stderr line ``uwrctl: interrupted (SIG...)``, no temporary or staging file
anywhere, and the output folder as it was before the run (an older complete run) or, had
the swap already happened, the new complete run. No sleep: a signal sent right after a
line is pending before the process takes its next step, so it lands in that phase.
The subprocess timeout only detects a hang.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from uwrctl_pin.results import folders as outputs
from uwrctl_pin.scenario.spec import run_scenario

CLI = [sys.executable, "-m", "uwrctl_pin.cli"]
HANG = 300  # s: only a hang gets this far

# Together the points cover start-up imports and leg loading, the compiled kernels' first
# load, the loop, the writes and the figures; about 2 s of CPU each.
RUN_POINTS = [("load", signal.SIGINT), ("simulate nonsingular", signal.SIGTERM),
              ("0.5", signal.SIGINT), ("write", signal.SIGTERM), ("figures", signal.SIGINT)]
COMPARE_POINTS = [("simulate integral", signal.SIGTERM), ("write", signal.SIGINT),
                  ("figures", signal.SIGTERM)]


@pytest.fixture(scope="module")
def old_run(tmp_path_factory) -> Path:
    """A complete earlier run folder, copied into each case's output folder first."""
    out = tmp_path_factory.mktemp("old") / "run"
    outputs.write_run(run_scenario("paper-4.1", duration=0.05), out, figures=False)
    return out


@pytest.fixture(scope="module")
def short_compare(tmp_path_factory) -> Path:
    """paper-4.3 shortened to 0.3 s (compare has no --duration)."""
    import importlib.resources

    text = (importlib.resources.files("uwrctl_pin.scenario.bundled") / "paper-4.3.toml"
            ).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not line.startswith("duration")]
    index = lines.index("[simulation]")
    lines.insert(index + 1, "duration = 0.3")
    path = tmp_path_factory.mktemp("scenario") / "short-4.3.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def interrupt_at(args: list[str], point: str, signum: int, cwd: Path
                 ) -> subprocess.CompletedProcess:
    """Run the CLI, send ``signum`` right after it prints ``progress: <point>``.

    A point ending in ``:`` matches the start of a line instead (``meshcat:``).
    """
    proc = subprocess.Popen([*CLI, *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    watchdog = threading.Timer(HANG, proc.kill)
    watchdog.start()
    seen = []
    try:
        for line in proc.stdout:
            seen.append(line)
            if line.strip() == f"progress: {point}" or (point.endswith(":")
                                                         and line.startswith(point)):
                proc.send_signal(signum)
                break
        else:
            pytest.fail(f"the command ended before '{point}': {''.join(seen)[-500:]}")
        stdout, stderr = proc.communicate()
    finally:
        watchdog.cancel()
    return subprocess.CompletedProcess(proc.args, proc.returncode, "".join(seen) + stdout,
                                       stderr)


def _check_interrupted(proc: subprocess.CompletedProcess, signum: int, root: Path) -> None:
    assert proc.returncode == 128 + signum, (proc.returncode, proc.stderr[-800:])
    name = signal.Signals(signum).name
    assert proc.stderr.strip().splitlines() == [f"uwrctl: interrupted ({name})"], proc.stderr
    hidden = [str(p.relative_to(root)) for p in root.rglob(".*")]
    assert hidden == [], f"temporary files left behind: {hidden}"


def _same_run(folder: Path, reference: Path) -> bool:
    return (json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
            == json.loads((reference / "manifest.json").read_text(encoding="utf-8")))


@pytest.mark.parametrize("point, signum", RUN_POINTS,
                         ids=[f"{p}-{s.name}" for p, s in RUN_POINTS])
def test_run_interrupted(point, signum, tmp_path, old_run):
    out = tmp_path / "run"
    shutil.copytree(old_run, out)
    proc = interrupt_at(["run", "paper-4.1", "--duration", "0.3", "--out", "run", "--quiet",
                         "--progress"], point, signum, tmp_path)
    _check_interrupted(proc, signum, tmp_path)
    outputs.load_run(out)  # whole: the old run (the swap comes after every phase tested)
    assert _same_run(out, old_run)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("point, signum", COMPARE_POINTS,
                         ids=[f"{p}-{s.name}" for p, s in COMPARE_POINTS])
def test_compare_interrupted(point, signum, tmp_path, short_compare):
    proc = interrupt_at(["compare", str(short_compare), "--out", "cmp", "--quiet",
                         "--progress"], point, signum, tmp_path)
    _check_interrupted(proc, signum, tmp_path)
    assert not (tmp_path / "cmp").exists()  # a comparison is written whole or not at all
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["view", "run --view"])
def test_view_ctrl_c_exits_130(command, tmp_path, old_run):
    """Ctrl-C on the live replay is an interruption like any other (it used to exit 0)."""
    if command == "view":
        args = ["view", str(old_run)]
    else:
        args = ["run", "paper-4.1", "--duration", "0.05", "--no-figures", "--quiet",
                "--out", "run", "--view"]
    proc = interrupt_at(args, "meshcat:", signal.SIGINT, tmp_path)
    assert proc.returncode == 130, (proc.returncode, proc.stderr[-800:])
    assert proc.stderr.strip().splitlines() == ["uwrctl: interrupted (SIGINT)"], proc.stderr
