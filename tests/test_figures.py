"""Tests of uwrctl_pin.results.figures on small synthetic runs (fast: coarse sampling)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure

from uwrctl_pin.exceptions import ParameterError, ShapeError
from uwrctl_pin.results.figures import (
    errors_figure,
    plot_errors,
    plot_run,
    plot_torques,
    torques_figure,
)
from uwrctl_pin.sim.result import Event, SimulationResult

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def synthetic_result(p: int, n: int = 401, dt: float = 0.05, events: bool = True,
                     bound_value: float | None = None) -> SimulationResult:
    """Build a 20 s run: errors decaying inside a = 3 exp(-t) + 0.01, a fault at 10 s."""
    t = np.arange(n) * dt
    a = 3.0 * np.exp(-t) + 0.01
    e = np.column_stack([
        (0.5 + 0.1 * i) * np.exp(-1.5 * t) * np.cos(3 * t)
        + 0.004 * np.sin(np.pi * t + i)
        + np.where(t >= 10.0, 0.003 * np.exp(-(t - 10.0)), 0.0)
        for i in range(p)
    ])
    bound = np.tile(a[:, None], (1, p)) if bound_value is None else np.full((n, p), bound_value)
    tau = np.column_stack([5 * np.sin(np.pi * t) + 10 * (i + 1) * np.exp(-t) for i in range(p)])
    fault = t >= 10.0
    tau_applied = np.where(fault, 0.6, 1.0)[:, None] * tau + np.where(fault, 15.0, 0.0)[:, None]
    zeros = np.zeros_like(e)
    return SimulationResult(
        t=t, q=e, v=zeros, q_d=zeros, v_d=zeros, e=e, bound=bound, tau=tau,
        tau_applied=tau_applied, joint_names=tuple(f"joint_{i + 1}" for i in range(p)),
        dt=dt, events=[Event(10.0, "fault_onset", None, "rho = 0.6, tau_b = 15")] if events
        else [], info={"controller": "synthetic"},
    )


def check_png(path: Path) -> np.ndarray:
    """Assert ``path`` is a valid, non-uniform RGBA PNG and return its pixels."""
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_MAGIC
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[2] in (3, 4)
    assert image.shape[0] > 200 and image.shape[1] > 200
    rgb = np.round(image[..., :3] * 255).astype(np.uint32)
    assert float(rgb.std()) > 2.0
    packed = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    assert np.unique(packed).size > 50  # lines, text, shading: not a blank canvas
    return image


@pytest.mark.parametrize("p", [1, 2, 6])
def test_plot_run_writes_valid_pngs(tmp_path, p):
    """Both figures exist, are valid non-uniform PNGs, and no temporary file is left."""
    out = plot_run(synthetic_result(p), tmp_path / "run")
    assert set(out) == {"errors", "torques"}
    assert out["errors"] == tmp_path / "run" / "errors.png"
    assert out["torques"] == tmp_path / "run" / "torques.png"
    for path in out.values():
        check_png(path)
    assert sorted(f.name for f in (tmp_path / "run").iterdir()) == ["errors.png", "torques.png"]


def test_figure_grows_with_joints(tmp_path):
    """One row per joint: a 6-joint figure is taller than a 1-joint one."""
    one = check_png(plot_errors(synthetic_result(1), tmp_path / "e1.png"))
    six = check_png(plot_errors(synthetic_result(6), tmp_path / "e6.png"))
    assert six.shape[0] > 2 * one.shape[0]
    assert six.shape[1] == one.shape[1]


def vertical_lines_at(ax, x: float) -> int:
    """Count the axes' vertical lines (axvline) at ``x``."""
    return sum(
        1 for line in ax.get_lines()
        if len(line.get_xdata()) == 2 and np.allclose(np.asarray(line.get_xdata(), float), x)
    )


def has_line(ax, y: np.ndarray, linestyle: str | None = None) -> bool:
    """Whether the axes hold a line whose y-data is ``y`` (and style, if given).

    Exact: the plotted arrays are the logged ones (or their negation), read back.
    """
    return any(
        np.array_equal(np.asarray(line.get_ydata(), float), y)
        and (linestyle is None or line.get_linestyle() == linestyle)
        for line in ax.get_lines()
    )


def test_errors_figure_content():
    """Per joint: error, dashed envelope, fault line at 10 s, zoom fitted to the error."""
    result = synthetic_result(2)
    fig = errors_figure(result)
    assert len(fig.axes) == 4
    zoom = (result.t >= 3.0) & (result.t <= result.t[-1])
    for i, name in enumerate(result.joint_names):
        full, detail = fig.axes[2 * i], fig.axes[2 * i + 1]
        assert full.get_title(loc="left") == name
        assert detail.get_title(loc="left").startswith(name)
        assert full.get_ylabel().endswith("[rad]")
        for ax in (full, detail):
            assert has_line(ax, result.e[:, i])
            assert has_line(ax, result.bound[:, i], "--")
            assert has_line(ax, -result.bound[:, i], "--")
            assert vertical_lines_at(ax, 10.0) == 1
            assert any(text.get_text().strip() == "fault 10 s" for text in ax.texts)
        assert detail.get_xlim() == pytest.approx((3.0, 20.0))
        lo, hi = result.e[zoom, i].min(), result.e[zoom, i].max()
        y0, y1 = detail.get_ylim()
        assert y0 < lo and y1 > hi
        assert y1 - y0 <= 1.25 * (hi - lo)  # fitted to the error, not to the 3 rad bound
    assert fig.axes[-1].get_xlabel() == "t [s]"
    assert fig.axes[0].get_legend() is not None


def test_no_fault_line_without_fault_event():
    """Without a fault_onset event there is no fault mark."""
    fig = errors_figure(synthetic_result(1, events=False))
    assert all(vertical_lines_at(ax, 10.0) == 0 for ax in fig.axes)
    assert all(not ax.texts for ax in fig.axes)


def test_zoom_outside_the_fault_has_no_fault_line():
    """A zoom that excludes 10 s shows no fault mark; the full-run axes still do."""
    fig = errors_figure(synthetic_result(1), zoom=(12.0, 18.0))
    full, detail = fig.axes
    assert vertical_lines_at(full, 10.0) == 1
    assert vertical_lines_at(detail, 10.0) == 0
    assert detail.get_xlim() == pytest.approx((12.0, 18.0))


def test_torques_figure_content():
    """Per joint: commanded torque solid, applied torque dashed, fault line, units."""
    result = synthetic_result(3)
    fig = torques_figure(result)
    assert len(fig.axes) == 3
    for i, ax in enumerate(fig.axes):
        assert ax.get_title(loc="left") == result.joint_names[i]
        assert has_line(ax, result.tau[:, i], "-")
        assert has_line(ax, result.tau_applied[:, i], "--")
        assert vertical_lines_at(ax, 10.0) == 1
        assert ax.get_ylabel().endswith("[N m]")


def test_explicit_zoom_and_unbounded_controller(tmp_path):
    """A chosen zoom works, and an infinite bound (no envelope) is simply not drawn."""
    result = synthetic_result(2, bound_value=np.inf)
    check_png(plot_errors(result, tmp_path / "zoom.png", zoom=(12.0, 18.0)))


def test_short_run_default_zoom(tmp_path):
    """A run shorter than the default zoom start (3 s) still gets a zoom panel."""
    check_png(plot_errors(synthetic_result(1, n=41), tmp_path / "short.png"))


@pytest.mark.parametrize("zoom", [(30.0, 40.0), (8.0, 5.0), (1.0, float("nan")), (1.0,)])
def test_bad_zoom(tmp_path, zoom):
    """Zooms that are reversed, non-finite, malformed or outside the run are refused."""
    with pytest.raises(ParameterError, match="zoom"):
        plot_errors(synthetic_result(1), tmp_path / "x.png", zoom=zoom)
    assert not any(tmp_path.iterdir())


def test_shape_mismatch(tmp_path):
    """Arrays that disagree with t and joint_names raise ShapeError naming both shapes."""
    result = synthetic_result(2)
    result.tau_applied = result.tau_applied[:, :1]
    with pytest.raises(ShapeError, match=r"tau_applied.*\(401, 2\).*\(401, 1\)"):
        plot_torques(result, tmp_path / "x.png")


def test_unknown_suffix(tmp_path):
    """The format comes from the suffix; an unknown one is refused before writing."""
    with pytest.raises(ParameterError, match="suffix"):
        plot_errors(synthetic_result(1), tmp_path / "errors.xyz")
    assert not any(tmp_path.iterdir())


def test_write_is_atomic(tmp_path, monkeypatch):
    """A failing save leaves the previous file intact and no temporary file behind."""
    path = tmp_path / "errors.png"
    path.write_bytes(b"previous")

    def broken_savefig(self, *args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(Figure, "savefig", broken_savefig)
    with pytest.raises(RuntimeError, match="disk full"):
        plot_errors(synthetic_result(1), path)
    assert path.read_bytes() == b"previous"
    assert [f.name for f in tmp_path.iterdir()] == ["errors.png"]
    monkeypatch.undo()
    plot_errors(synthetic_result(1), path)  # replaces the old file
    check_png(path)


def test_pyplot_is_never_imported(tmp_path):
    """Drawing needs no pyplot, so the user's backend choice is left alone."""
    code = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_figures import synthetic_result
        from uwrctl_pin.results.figures import plot_run
        plot_run(synthetic_result(1, n=101, dt=0.2), {str(tmp_path)!r})
        print("pyplot" if "matplotlib.pyplot" in sys.modules else "clean")
        """
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines()[-1] == "clean"
