"""Terrain (effects/terrain.py): every terrain against its closed form, the rough seabed's
statistics, the same surface in MuJoCo and as a mesh, and the named refusals."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from uwrctl_pin.effects.terrain import (
    FlatTerrain,
    Heightfield,
    RoughSeabed,
    SlopeTerrain,
    StepsTerrain,
)
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.limits import MAX_TERRAIN_CELLS


def _points(rng, n=200, half=8.0):
    # Inside and outside the grid (the edge patches extend): planes stay exact.
    return rng.uniform(-half, half, n), rng.uniform(-half, half, n)


def test_flat_and_slope_are_exact_planes_everywhere():
    rng = np.random.default_rng(0)
    x, y = _points(rng)
    flat = FlatTerrain(height=-0.3, extent=4.0)
    assert np.allclose(flat.height(x, y), -0.3, atol=1e-14)
    assert np.allclose(flat.normal(x, y), [0.0, 0.0, 1.0], atol=1e-14)
    theta, psi = 0.3, 0.7
    slope = SlopeTerrain(theta, psi, height=0.2, extent=4.0)
    g = math.tan(theta)
    expected = 0.2 + g * (x * math.cos(psi) + y * math.sin(psi))
    assert np.allclose(slope.height(x, y), expected, rtol=0, atol=1e-12)
    n = np.array([-g * math.cos(psi), -g * math.sin(psi), 1.0]) / math.sqrt(1 + g * g)
    assert np.allclose(slope.normal(x, y), n, atol=1e-14)
    assert np.isclose(np.degrees(np.arccos(slope.normal(0.0, 0.0)[2])), np.degrees(theta))


def test_normal_is_the_gradient_of_the_height():
    """The normal is the exact gradient of the bilinear height (central differences)."""
    terrain = RoughSeabed(0.05, 0.4, seed=2, extent=4.0, resolution=0.1)
    rng = np.random.default_rng(1)
    # Points away from cell edges, where the bilinear patch is smooth.
    i, j = rng.integers(0, 39, 100), rng.integers(0, 39, 100)
    x = -2.0 + 0.1 * (i + rng.uniform(0.1, 0.9, 100))
    y = -2.0 + 0.1 * (j + rng.uniform(0.1, 0.9, 100))
    e = 1e-6
    gx = (terrain.height(x + e, y) - terrain.height(x - e, y)) / (2 * e)
    gy = (terrain.height(x, y + e) - terrain.height(x, y - e)) / (2 * e)
    n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    assert np.allclose(terrain.normal(x, y), n, atol=1e-7)
    # At the nodes the height is the grid's.
    xs, ys = terrain.heightfield.nodes()
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    assert np.allclose(terrain.height(X, Y), terrain.heightfield.heights, atol=1e-12)


def _autocorrelation(h: np.ndarray) -> np.ndarray:
    """The field's normalised autocorrelation along x (non-periodic, by FFT)."""
    h = h - h.mean()
    nx = h.shape[0]
    f = np.fft.rfft(h, n=2 * nx, axis=0)
    acf = np.fft.irfft(f * np.conj(f), axis=0)[:nx].sum(axis=1)
    acf /= (nx - np.arange(nx))  # unbiased
    return acf / acf[0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rough_seabed_has_its_rms_and_correlation_length(seed):
    """Sample RMS and the 1/e crossing of the autocorrelation (the definition of l)."""
    rms, ell, res = 0.04, 0.5, 0.05
    terrain = RoughSeabed(rms, ell, seed=seed, extent=30.0, resolution=res)
    h = terrain.heightfield.heights
    assert abs(h.std() / rms - 1.0) < 0.06
    assert abs(h.mean()) < 0.15 * rms
    acf = _autocorrelation(h)
    k = int(np.argmax(acf < math.exp(-1.0)))
    # Linear interpolation of the crossing between lags k - 1 and k.
    lag = (k - 1 + (acf[k - 1] - math.exp(-1.0)) / (acf[k - 1] - acf[k])) * res
    assert abs(lag / ell - 1.0) < 0.08
    # The covariance is Gaussian: at r = l / 2 it is exp(-1/4).
    assert abs(acf[int(round(0.5 * ell / res))] - math.exp(-0.25)) < 0.05


def test_rough_seabed_is_seeded():
    a = RoughSeabed(0.03, 0.4, seed=5, extent=3.0).heightfield.heights
    b = RoughSeabed(0.03, 0.4, seed=5, extent=3.0).heightfield.heights
    c = RoughSeabed(0.03, 0.4, seed=6, extent=3.0).heightfield.heights
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert np.all(RoughSeabed(0.0, 0.4, extent=3.0).heightfield.heights == 0.0)


def test_steps_have_their_rise_between_edges():
    stairs = StepsTerrain(rise=0.1, run=0.5, count=3, direction=0.0, start=0.0, extent=6.0)
    x = np.array([-1.0, 0.25, 0.75, 1.25, 2.5])
    assert np.allclose(stairs.height(x, np.zeros_like(x)), [0.0, 0.1, 0.2, 0.3, 0.3])
    assert np.allclose(stairs.normal(0.25, 0.0), [0.0, 0.0, 1.0])
    # An edge on a node is a ramp over the cell before it: midway up at that cell's middle.
    edge = 0.5 - 0.5 * stairs.resolution
    assert np.isclose(stairs.height(edge, 0.0), 0.15)
    assert np.isclose(stairs.height(edge + stairs.resolution, 0.0), 0.2)


def _mujoco_heights(terrain, x, y):
    mujoco = pytest.importorskip("mujoco")
    hf = terrain.to_mujoco_hfield()
    xml = (f"<mujoco><asset>{hf.asset_xml()}</asset><worldbody>{hf.geom_xml()}"
           f"</worldbody></mujoco>")
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geom = np.zeros(1, dtype=np.int32)
    top = float(np.max(terrain.heightfield.heights)) + 1.0
    return np.array([top - mujoco.mj_ray(m, d, np.array([a, b, top]), np.array([0, 0, -1.0]),
                                         None, 1, -1, geom) for a, b in zip(x, y)])


def test_mujoco_heightfield_is_the_same_surface():
    """MuJoCo's hfield (ray cast) equals ours at the nodes (rough) and everywhere (slope)."""
    rough = RoughSeabed(0.05, 0.4, seed=3, extent=(4.0, 3.0), resolution=0.05)
    xs, ys = rough.heightfield.nodes()
    rng = np.random.default_rng(2)
    i, j = rng.integers(1, len(xs) - 1, 60), rng.integers(1, len(ys) - 1, 60)
    got = _mujoco_heights(rough, xs[i], ys[j])
    span = np.ptp(rough.heightfield.heights)
    assert np.allclose(got, rough.heightfield.heights[i, j], atol=1e-6 * span + 1e-9)
    slope = SlopeTerrain(0.3, 0.5, extent=6.0)
    x, y = rng.uniform(-2.9, 2.9, 30), rng.uniform(-2.9, 2.9, 30)
    assert np.allclose(_mujoco_heights(slope, x, y), slope.height(x, y), atol=1e-6)
    flat = FlatTerrain(height=0.25)
    assert np.allclose(_mujoco_heights(flat, x, y), 0.25, atol=1e-7)


def test_mesh_is_the_grid_with_upward_faces():
    terrain = RoughSeabed(0.05, 0.4, seed=1, extent=2.0, resolution=0.1)
    mesh = terrain.to_mesh()
    nx, ny = terrain.heightfield.shape
    assert mesh.vertices.shape == (nx * ny, 3)
    assert mesh.faces.shape == (2 * (nx - 1) * (ny - 1), 3)
    assert np.allclose(mesh.vertices[:, 2], terrain.height(mesh.vertices[:, 0],
                                                           mesh.vertices[:, 1]), atol=1e-12)
    a, b, c = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    assert np.all(np.cross(b - a, c - a)[:, 2] > 0)


@pytest.mark.parametrize("make, words", [
    (lambda: RoughSeabed(-0.01, 0.4), "rms"),
    (lambda: RoughSeabed(0.01, float("nan")), "correlation length"),
    (lambda: RoughSeabed(0.01, 0.4, resolution=0.3), "resolution"),
    (lambda: RoughSeabed(0.01, 0.4, seed=-1), "seed"),
    (lambda: RoughSeabed(0.01, 0.4, extent=(1.0, -2.0)), "extent"),
    (lambda: SlopeTerrain(math.pi / 2), "angle"),
    (lambda: SlopeTerrain(-0.1), "angle"),
    (lambda: StepsTerrain(rise=0.1, run=0.0), "run"),
    (lambda: StepsTerrain(rise=0.1, run=0.5, count=0), "count"),
    (lambda: FlatTerrain(height=float("inf")), "height"),
])
def test_bad_terrain_parameters_are_named(make, words):
    with pytest.raises(ParameterError, match=words):
        make()


def test_too_many_cells_are_refused_before_allocating():
    # 10^12 cells would need 8 TB: refused by count, not by a MemoryError.
    with pytest.raises(ParameterError, match="cells, more than the limit"):
        RoughSeabed(0.01, 0.004, extent=1000.0, resolution=0.001)
    with pytest.raises(ParameterError, match=re.escape(f"{MAX_TERRAIN_CELLS:.3g}")):
        StepsTerrain(rise=0.1, run=0.5, extent=1e4, resolution=0.01)


def test_heightfield_refuses_a_single_row():
    with pytest.raises(ParameterError, match="2 x 2"):
        Heightfield((0.0, 0.0), (1.0, 1.0), np.zeros((1, 5)))
