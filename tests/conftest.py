"""Shared fixtures: the paper's leg, a seeded random generator, random leg states."""

from __future__ import annotations

import signal

import numpy as np
import pytest

import uwrctl_pin


@pytest.fixture(scope="session")
def paper_leg_session() -> uwrctl_pin.Leg:
    """Load the paper's two-link leg once per session (read-only use only)."""
    return uwrctl_pin.paper_leg()


@pytest.fixture
def paper_leg(paper_leg_session: uwrctl_pin.Leg) -> uwrctl_pin.Leg:
    """Give one test a private copy of the paper's leg (its own pinocchio.Data)."""
    return paper_leg_session.copy()


@pytest.fixture
def rng() -> np.random.Generator:
    """Return a seeded generator, so that every failure can be reproduced."""
    return np.random.default_rng(20240521)


def _random_state(
    leg: uwrctl_pin.Leg, rng: np.random.Generator, speed: float = 5.0
) -> tuple[np.ndarray, np.ndarray]:
    lo = np.where(np.isfinite(leg.lower), leg.lower, -np.pi)
    hi = np.where(np.isfinite(leg.upper), leg.upper, np.pi)
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    hi = np.maximum(hi, lo)  # a file may declare lower == upper (example-robot-data does)
    q = rng.uniform(lo, hi)
    v = rng.uniform(-speed, speed, leg.p)
    return q, v


@pytest.fixture
def random_state():
    """``random_state(leg, rng, speed=5.0) -> (q, v)``.

    q is uniform inside the joint limits, clipped to [-pi, pi] (and [-pi, pi] where a joint
    is unbounded); v is uniform in [-speed, speed].
    """
    return _random_state


@pytest.fixture(scope="session", autouse=True)
def no_engine_log_in_the_checkout():
    """The library never writes into its caller's directory: after the session, no
    MUJOCO_LOG.TXT (MuJoCo's default warning file) stands in the checkout."""
    from pathlib import Path

    log = Path(__file__).resolve().parents[1] / "MUJOCO_LOG.TXT"
    existed = log.exists()
    yield
    assert existed or not log.exists(), f"a test let MuJoCo write {log}"


#: The longest test files, in seconds of one worker (``pytest --durations=0``, summed per
#: file, 2026-12-17). With ``--dist loadfile --no-loadscope-reorder`` (pyproject.toml)
#: pytest-xdist hands files to the two workers in collection order, so the longest go
#: first; its default order (most tests first) left long files of few tests (mypy, the
#: demo) for the end, one worker idle meanwhile (measured: the workers busy 91 % of the
#: wall time, 93 % in this order).
LONG_FILES = {
    "test_sweep.py": 53, "test_walk_any_leg.py": 38, "test_tuning.py": 36,
    "test_typing.py": 25, "test_cli_run.py": 32, "test_cli_info.py": 31, "test_demo.py": 30,
    "test_viewer_browser.py": 30, "test_signals.py": 29, "test_controllers_closed_loop.py": 23,
    "test_leg_robots.py": 18, "test_probe_interrupts.py": 15, "test_honest_results.py": 15,
    "test_figures.py": 12, "test_light_core.py": 11, "test_viewer.py": 11, "test_wheel.py": 10,
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the longest files first (stable: within a file, and among the rest, as collected)."""
    items.sort(key=lambda item: -LONG_FILES.get(item.path.name, 0))


@pytest.fixture
def cli(capsys, monkeypatch, tmp_path):
    """``cli(*args) -> (status, stdout, stderr)``: ``uwrctl``'s main() in this process, in
    tmp_path; main() installs its SIGINT/SIGTERM handlers, restored afterwards."""
    from uwrctl_pin.cli import main

    monkeypatch.chdir(tmp_path)
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def run(*args):
        try:
            status = main([str(a) for a in args])
        finally:
            for signum, handler in saved.items():
                signal.signal(signum, handler)
        captured = capsys.readouterr()
        return status, captured.out, captured.err

    return run
