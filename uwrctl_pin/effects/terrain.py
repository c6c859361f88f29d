"""Terrain: the seabed the robot's feet stand on, one surface for every consumer.

Every terrain is, for everything that reads it, one heightfield: a grid of heights
``z[i, j]`` at the nodes ``(x0 + i dx, y0 + j dy)`` with bilinear interpolation in each
cell (:class:`Heightfield`). Its height is that interpolation and its normal the exact
gradient of it, ``n = (-dz/dx, -dz/dy, 1) / |.|``; outside the grid the edge cells'
bilinear patches are extended (so a plane is a plane everywhere). The same grid is

* the compiled plant's surface, through the numba lookup :func:`heightfield_lookup`;
* MuJoCo's heightfield, :meth:`Terrain.to_mujoco_hfield` (MuJoCo triangulates the same
  nodes, two triangles per cell: the same surface on planes and at the nodes, to its
  single-precision heights (1e-6 of their span), within the cell's curvature x cell size^2
  elsewhere);
* a triangle mesh for meshcat or trimesh, :meth:`Terrain.to_mesh`.

A plane is exact in bilinear form, so :class:`FlatTerrain` and :class:`SlopeTerrain` need
2 x 2 nodes. :class:`StepsTerrain` samples a staircase, whose edges become ramps one cell
wide (the resolution sets how sharp). :class:`RoughSeabed` is a seeded Gaussian random
field of given RMS height sigma and correlation length l: white noise convolved (by FFT, on
a grid padded by 4 l so that the circular wrap does not correlate opposite edges) with
``exp(-2 r^2 / l^2)``, scaled so that its covariance is ``sigma^2 exp(-r^2 / l^2)`` (the
autocorrelation falls to 1/e at r = l).

A foot touches the terrain through the seabed law of :mod:`uwrctl_pin.effects.contact`
(Hunt-Crossley normal force, regularised Coulomb friction) against the local tangent plane:
the plane through the surface point below the foot with the local normal.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from .._kernels import jit
from ..exceptions import ParameterError
from ..limits import MAX_TERRAIN_HEIGHT, check_terrain_grid

__all__ = ["Heightfield", "MujocoHeightfield", "TerrainMesh", "Terrain", "FlatTerrain",
           "SlopeTerrain", "StepsTerrain", "RoughSeabed", "heightfield_lookup",
           "heightfield_lookup_many"]

_jit = jit  # the shared compile settings (uwrctl_pin._kernels)


@_jit
def heightfield_lookup(meta, heights, x, y, normal):  # pragma: no cover - numba
    """Height of the bilinear heightfield at (x, y); its unit normal into ``normal`` (3,).

    ``meta`` = (x0, y0, dx, dy); ``heights`` (nx, ny), nx, ny >= 2. Outside the grid the
    edge cell's bilinear patch is extended. A non-finite (x, y) gives NaN.
    """
    nx, ny = heights.shape[0], heights.shape[1]
    fx = (x - meta[0]) / meta[2]
    fy = (y - meta[1]) / meta[3]
    if not (math.isfinite(fx) and math.isfinite(fy)):
        normal[0] = normal[1] = normal[2] = math.nan
        return math.nan
    i = 0 if fx < 0.0 else (nx - 2 if fx >= nx - 2 else int(fx))
    j = 0 if fy < 0.0 else (ny - 2 if fy >= ny - 2 else int(fy))
    s = fx - i
    t = fy - j
    h00, h10 = heights[i, j], heights[i + 1, j]
    h01, h11 = heights[i, j + 1], heights[i + 1, j + 1]
    h = (h00 * (1.0 - s) * (1.0 - t) + h10 * s * (1.0 - t) + h01 * (1.0 - s) * t
         + h11 * s * t)
    gx = ((h10 - h00) * (1.0 - t) + (h11 - h01) * t) / meta[2]
    gy = ((h01 - h00) * (1.0 - s) + (h11 - h10) * s) / meta[3]
    inv = 1.0 / math.sqrt(gx * gx + gy * gy + 1.0)
    normal[0] = -gx * inv
    normal[1] = -gy * inv
    normal[2] = inv
    return h


@_jit
def heightfield_lookup_many(meta, heights, xs, ys, h_out, n_out):  # pragma: no cover
    """:func:`heightfield_lookup` at every point of the flat arrays xs, ys."""
    for k in range(xs.shape[0]):
        h_out[k] = heightfield_lookup(meta, heights, xs[k], ys[k], n_out[k])


def _positive(name: str, value: object, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"terrain {name} must be a finite number {bound}, got {value!r}")
    return float(value)


def _finite(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise ParameterError(f"terrain {name} must be a finite number, got {value!r}")
    return float(value)


def _height(name: str, value: object) -> float:
    """A finite height [m] within +-:data:`~uwrctl_pin.limits.MAX_TERRAIN_HEIGHT`."""
    height = _finite(name, value)
    if abs(height) > MAX_TERRAIN_HEIGHT:
        raise ParameterError(f"terrain {name} {height:.4g} m is beyond the +-"
                             f"{MAX_TERRAIN_HEIGHT:.0e} m a terrain may span "
                             f"(uwrctl_pin.limits.MAX_TERRAIN_HEIGHT)")
    return height


def _resolution(resolution: float, feature: float, what: str) -> float:
    """``resolution`` if the grid has at least two cells across the feature, else named.

    The one check of every gridded kind (a step's run, a rough field's correlation
    length): a coarser grid does not carry the feature (a staircase becomes a ramp, a
    field its aliases). Planes have no grid to check (2 x 2 nodes are exact).
    """
    if resolution > 0.5 * feature:
        raise ParameterError(
            f"terrain resolution {resolution:.4g} m is coarser than half the {what} "
            f"{feature:.4g} m; the grid cannot carry the "
            f"{'steps' if 'run' in what else 'field'} (give resolution <= {0.5 * feature:.4g})")
    return resolution


def _pair(name: str, value: object) -> tuple[float, float]:
    """A positive (x, y) pair from a number or two numbers."""
    items = (value, value) if isinstance(value, numbers.Real) else value
    if not isinstance(items, tuple | list | np.ndarray) or len(items) != 2:
        raise ParameterError(f"terrain {name} must be a number or 2 numbers (x, y) [m], "
                             f"got {value!r}")
    return _positive(f"{name} (x)", items[0]), _positive(f"{name} (y)", items[1])


def _nodes(extent: tuple[float, float], resolution: float, pad: float = 0.0
           ) -> tuple[int, int]:
    """Grid nodes (nx, ny) covering ``extent`` at ``resolution``, refused over the limit.

    Checked before anything is allocated (:func:`uwrctl_pin.limits.check_terrain_grid`,
    which the one-line terrain specs call too); ``pad`` [m] on every side counts too (the
    rough seabed's FFT grid).
    """
    return check_terrain_grid(extent, resolution, pad)


@dataclass(frozen=True)
class Heightfield:
    """Heights on a regular grid with bilinear interpolation (the terrain's kernel form).

    Attributes:
        origin: (x0, y0) [m] of node (0, 0).
        spacing: (dx, dy) [m] between nodes.
        heights: (nx, ny) [m], ``heights[i, j]`` at ``(x0 + i dx, y0 + j dy)`` (read-only).
    """

    origin: tuple[float, float]
    spacing: tuple[float, float]
    heights: np.ndarray

    def __post_init__(self) -> None:
        heights = np.array(self.heights, dtype=float, order="C")
        if heights.ndim != 2 or heights.shape[0] < 2 or heights.shape[1] < 2:
            raise ParameterError(f"a heightfield needs at least 2 x 2 nodes, got shape "
                                 f"{heights.shape}")
        if not np.all(np.isfinite(heights)):
            raise ParameterError("heightfield heights must be finite")
        if heights.size and float(np.max(np.abs(heights))) > MAX_TERRAIN_HEIGHT:
            raise ParameterError(f"terrain heights reach {float(np.max(np.abs(heights))):.4g} "
                                 f"m, beyond the +-{MAX_TERRAIN_HEIGHT:.0e} m a terrain may "
                                 f"span (uwrctl_pin.limits.MAX_TERRAIN_HEIGHT)")
        heights.flags.writeable = False
        object.__setattr__(self, "heights", heights)
        object.__setattr__(self, "origin", (_finite("origin x", self.origin[0]),
                                            _finite("origin y", self.origin[1])))
        object.__setattr__(self, "spacing", (_positive("spacing x", self.spacing[0]),
                                             _positive("spacing y", self.spacing[1])))

    @property
    def meta(self) -> np.ndarray:
        """(x0, y0, dx, dy), the kernel's description of the grid."""
        return np.array([*self.origin, *self.spacing])

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny) nodes."""
        return self.heights.shape[0], self.heights.shape[1]

    @property
    def size(self) -> tuple[float, float]:
        """(Lx, Ly) [m] spanned by the nodes."""
        nx, ny = self.shape
        return (nx - 1) * self.spacing[0], (ny - 1) * self.spacing[1]

    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """The nodes' x (nx,) and y (ny,) [m]."""
        nx, ny = self.shape
        return (self.origin[0] + self.spacing[0] * np.arange(nx),
                self.origin[1] + self.spacing[1] * np.arange(ny))


@dataclass(frozen=True)
class MujocoHeightfield:
    """A terrain as MuJoCo's ``<hfield>`` asset and the geom that places it.

    MuJoCo spans ``x in [-size[0], size[0]]`` over ``ncol`` columns and ``y in [-size[1],
    size[1]]`` over ``nrow`` rows, with heights ``pos[2] + elevation * size[2]``, elevation
    in [0, 1], and a base of depth size[3]. ``elevation`` is in the order of the loaded
    ``MjModel.hfield_data`` (row-major, first row at -y), which is also the order of an
    ``MjSpec`` hfield's ``userdata`` (:meth:`add_to_spec`); MJCF's ``elevation`` attribute
    lists the rows the other way round (first row at +y, as an image), which
    :meth:`asset_xml` writes.

    Attributes:
        nrow, ncol: Grid rows (along y) and columns (along x).
        size: (radius_x, radius_y, elevation_z, base_z) [m].
        elevation: (nrow * ncol,) in [0, 1], row-major.
        pos: Position [m] of the geom (the grid's centre, at the lowest height).
    """

    nrow: int
    ncol: int
    size: tuple[float, float, float, float]
    elevation: np.ndarray
    pos: tuple[float, float, float]

    def asset_xml(self, name: str = "terrain") -> str:
        """The ``<hfield>`` element of an MJCF ``<asset>``."""
        rows = self.elevation.reshape(self.nrow, self.ncol)[::-1]  # MJCF: first row at +y
        data = " ".join(f"{x:.9g}" for x in rows.reshape(-1))
        size = " ".join(f"{x:.12g}" for x in self.size)
        return (f'<hfield name="{name}" nrow="{self.nrow}" ncol="{self.ncol}" size="{size}" '
                f'elevation="{data}"/>')

    def add_to_spec(self, spec: Any, name: str = "terrain") -> Any:
        """Add the hfield asset and its geom (in the world body) to a ``mujoco.MjSpec``.

        Returns the geom (set its friction, contact flags, ... on it).
        """
        import mujoco

        spec.add_hfield(name=name, nrow=self.nrow, ncol=self.ncol, size=list(self.size),
                        userdata=self.elevation.tolist())
        return spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                       hfieldname=name, pos=list(self.pos))

    def geom_xml(self, name: str = "terrain", **attributes: str) -> str:
        """The ``<geom type="hfield">`` element placing it (extra attributes as given)."""
        pos = " ".join(f"{x:.12g}" for x in self.pos)
        extra = "".join(f' {k}="{v}"' for k, v in attributes.items())
        return f'<geom name="{name}" type="hfield" hfield="{name}" pos="{pos}"{extra}/>'


@dataclass(frozen=True)
class TerrainMesh:
    """The terrain's surface as triangles (meshcat's ``TriangularMeshGeometry``, trimesh).

    Attributes:
        vertices: (nx * ny, 3) [m], node (i, j) at row ``i * ny + j``.
        faces: (2 (nx - 1)(ny - 1), 3) vertex indices, counter-clockwise seen from above
            (normals up).
    """

    vertices: np.ndarray
    faces: np.ndarray


class Terrain(ABC):
    """A seabed surface ``z = h(x, y)`` with its normal, in the world frame.

    Subclasses build their :attr:`heightfield`; everything else reads that grid.
    """

    name: str = "terrain"

    @property
    @abstractmethod
    def heightfield(self) -> Heightfield:
        """The grid every consumer reads."""

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """JSON-ready parameters."""

    def _lookup(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        shape = xs.shape
        xs, ys = np.ascontiguousarray(xs).reshape(-1), np.ascontiguousarray(ys).reshape(-1)
        h, n = np.empty(xs.size), np.empty((xs.size, 3))
        hf = self.heightfield
        heightfield_lookup_many(hf.meta, hf.heights, xs, ys, h, n)
        return h.reshape(shape), n.reshape(*shape, 3)

    def require_cover(self, x: ArrayLike, y: ArrayLike, what: str) -> None:
        """Refuse points (x, y) [m] outside the terrain's grid, naming both spans.

        Outside its grid a terrain's heights are its edge cells extended: made up. A walk
        (its footholds) or a stance must therefore lie on the grid; the message gives the
        grid's span and extent, the points' span and the extent that would cover them.

        Raises:
            ParameterError: A point outside the grid (``what`` names the points).
        """
        xs, ys = np.asarray(x, dtype=float).reshape(-1), np.asarray(y, dtype=float).reshape(-1)
        if xs.size == 0:
            return
        hf = self.heightfield
        (x0, y0), (lx, ly) = hf.origin, hf.size
        tol = 1e-9 * max(lx, ly, 1.0)
        lo_x, hi_x, lo_y, hi_y = (float(xs.min()), float(xs.max()), float(ys.min()),
                                  float(ys.max()))
        if lo_x >= x0 - tol and hi_x <= x0 + lx + tol and lo_y >= y0 - tol \
                and hi_y <= y0 + ly + tol:
            return
        cx, cy = x0 + 0.5 * lx, y0 + 0.5 * ly
        need_x = 2.0 * max(abs(lo_x - cx), abs(hi_x - cx), 0.5 * lx)
        need_y = 2.0 * max(abs(lo_y - cy), abs(hi_y - cy), 0.5 * ly)
        raise ParameterError(
            f"terrain '{self.name}' of extent {lx:.4g} x {ly:.4g} m (x in [{x0:.4g}, "
            f"{x0 + lx:.4g}], y in [{y0:.4g}, {y0 + ly:.4g}] m) does not cover {what}: x in "
            f"[{lo_x:.4g}, {hi_x:.4g}], y in [{lo_y:.4g}, {hi_y:.4g}] m; give an extent of at "
            f"least {math.ceil(need_x * 100) / 100:g}x{math.ceil(need_y * 100) / 100:g}")

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Height [m] at (x, y) (arrays broadcast; a 0-d array for scalars)."""
        return self._lookup(x, y)[0]

    def normal(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Unit upward normal at (x, y), shape (..., 3)."""
        return self._lookup(x, y)[1]

    def to_mujoco_hfield(self) -> MujocoHeightfield:
        """The same grid as MuJoCo's heightfield (see :class:`MujocoHeightfield`)."""
        hf = self.heightfield
        nx, ny = hf.shape
        lx, ly = hf.size
        low, high = float(hf.heights.min()), float(hf.heights.max())
        span = high - low
        # MuJoCo wants a positive elevation scale even for a flat grid (all elevations 0).
        scale = span if span > 0 else 1.0
        elevation = ((hf.heights - low) / scale).T.reshape(-1)  # rows along y, first at -y
        base = max(0.1, span)
        centre = (hf.origin[0] + 0.5 * lx, hf.origin[1] + 0.5 * ly, low)
        return MujocoHeightfield(nrow=ny, ncol=nx, size=(0.5 * lx, 0.5 * ly, scale, base),
                                 elevation=elevation, pos=centre)

    def to_mesh(self) -> TerrainMesh:
        """The grid as triangles, two per cell (see :class:`TerrainMesh`)."""
        hf = self.heightfield
        nx, ny = hf.shape
        xs, ys = hf.nodes()
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        vertices = np.stack([X, Y, hf.heights], axis=-1).reshape(-1, 3)
        idx = np.arange(nx * ny).reshape(nx, ny)
        a, b = idx[:-1, :-1].reshape(-1), idx[1:, :-1].reshape(-1)
        c, d = idx[1:, 1:].reshape(-1), idx[:-1, 1:].reshape(-1)
        faces = np.concatenate([np.stack([a, b, c], axis=1), np.stack([a, c, d], axis=1)])
        return TerrainMesh(vertices=vertices, faces=faces.astype(np.int64))


def _plane_grid(height: float, slope: tuple[float, float], extent: tuple[float, float],
                centre: tuple[float, float]) -> Heightfield:
    """2 x 2 nodes of the plane ``z = height + g . (x, y)`` over ``extent`` around centre."""
    x0, y0 = centre[0] - 0.5 * extent[0], centre[1] - 0.5 * extent[1]
    xs = np.array([x0, x0 + extent[0]])
    ys = np.array([y0, y0 + extent[1]])
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return Heightfield((x0, y0), extent, height + slope[0] * X + slope[1] * Y)


class FlatTerrain(Terrain):
    """A horizontal seabed at ``height`` [m].

    Args:
        height: Level [m].
        extent: (Lx, Ly) [m] shown in MuJoCo and the viewer (the plant's plane has no edge).
    """

    name = "flat"

    def __init__(self, height: float = 0.0, extent: float | tuple[float, float] = 10.0):
        self.level = _height("height", height)
        self.extent = _pair("extent", extent)
        self._grid = _plane_grid(self.level, (0.0, 0.0), self.extent, (0.0, 0.0))

    @property
    def heightfield(self) -> Heightfield:
        """See :attr:`Terrain.heightfield`."""
        return self._grid

    def describe(self) -> dict[str, Any]:
        """See :meth:`Terrain.describe`."""
        return {"terrain": self.name, "height": self.level, "extent": list(self.extent)}


class SlopeTerrain(Terrain):
    """An inclined plane through (0, 0, height), rising at ``angle`` towards ``direction``.

    ``z = height + tan(angle) (x cos(direction) + y sin(direction))``.

    Args:
        angle: Inclination theta [rad], 0 <= theta < pi/2.
        direction: Azimuth [rad] of the steepest ascent, from +x towards +y.
        height: Height [m] at the origin.
        extent: (Lx, Ly) [m] shown in MuJoCo and the viewer (the plane has no edge).
    """

    name = "slope"

    def __init__(self, angle: float, direction: float = 0.0, height: float = 0.0,
                 extent: float | tuple[float, float] = 10.0):
        self.angle = _positive("slope angle [rad]", angle, allow_zero=True)
        if self.angle >= 0.5 * math.pi:
            raise ParameterError(f"terrain slope angle must be < pi/2 rad, got {angle!r}")
        self.direction = _finite("slope direction [rad]", direction)
        self.level = _height("height", height)
        self.extent = _pair("extent", extent)
        g = math.tan(self.angle)
        self.gradient = (g * math.cos(self.direction), g * math.sin(self.direction))
        self._grid = _plane_grid(self.level, self.gradient, self.extent, (0.0, 0.0))

    @property
    def heightfield(self) -> Heightfield:
        """See :attr:`Terrain.heightfield`."""
        return self._grid

    def describe(self) -> dict[str, Any]:
        """See :meth:`Terrain.describe`."""
        return {"terrain": self.name, "angle": self.angle, "direction": self.direction,
                "height": self.level, "extent": list(self.extent)}


class StepsTerrain(Terrain):
    """A staircase: ``count`` steps of ``rise`` every ``run`` along ``direction``.

    With ``s = x cos(direction) + y sin(direction)``, the height is ``rise`` times the
    number of step edges ``start + k run`` (k = 0..count-1) with s past them, sampled on the
    grid: each edge is a ramp one cell (``resolution``) wide.

    Args:
        rise: Height of each step [m] (> 0).
        run: Length of each step [m] (> 0).
        count: Number of steps (>= 1).
        direction: Azimuth [rad] the stairs climb towards.
        start: s [m] of the first edge.
        extent: (Lx, Ly) [m] of the grid, centred at the origin.
        resolution: Node spacing [m]; default run / 20.
    """

    name = "steps"

    def __init__(self, rise: float, run: float, count: int = 3, direction: float = 0.0,
                 start: float = 0.0, extent: float | tuple[float, float] = 10.0,
                 resolution: float | None = None):
        self.rise = _height("step rise [m]", _positive("step rise [m]", rise))
        self.run = _positive("step run [m]", run)
        # typeshed's int is no numbers.Integral; the check is for untyped callers (TOML).
        if isinstance(count, bool) or not isinstance(cast(object, count), numbers.Integral) \
                or count < 1:
            raise ParameterError(f"terrain step count must be an integer >= 1, got {count!r}")
        self.count = int(count)
        _height("staircase top (rise x count) [m]", self.rise * min(self.count, 10**9))
        self.direction = _finite("steps direction [rad]", direction)
        self.start = _finite("steps start [m]", start)
        self.extent = _pair("extent", extent)
        self.resolution = _resolution(_positive("resolution [m]", self.run / 20.0
                                                if resolution is None else resolution),
                                      self.run, "step run")
        nx, ny = _nodes(self.extent, self.resolution)
        x0, y0 = -0.5 * self.extent[0], -0.5 * self.extent[1]
        xs = x0 + self.resolution * np.arange(nx)
        ys = y0 + self.resolution * np.arange(ny)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        s = X * math.cos(self.direction) + Y * math.sin(self.direction)
        edges = np.floor((s - self.start) / self.run) + 1.0
        heights = self.rise * np.clip(edges, 0.0, self.count)
        self._grid = Heightfield((x0, y0), (self.resolution, self.resolution), heights)

    @property
    def heightfield(self) -> Heightfield:
        """See :attr:`Terrain.heightfield`."""
        return self._grid

    def describe(self) -> dict[str, Any]:
        """See :meth:`Terrain.describe`."""
        return {"terrain": self.name, "rise": self.rise, "run": self.run, "count": self.count,
                "direction": self.direction, "start": self.start,
                "extent": list(self.extent), "resolution": self.resolution}


class RoughSeabed(Terrain):
    """A seeded Gaussian random field: RMS height sigma, correlation length l.

    Covariance ``sigma^2 exp(-r^2 / l^2)`` (see the module docstring), zero mean about
    ``height``, on a grid centred at the origin.

    Args:
        rms: sigma [m] (>= 0; 0 is flat).
        correlation_length: l [m] (> 0, at least 2 cells: ``resolution <= l / 2``).
        seed: Integer seed of the white noise.
        extent: (Lx, Ly) [m] of the grid.
        resolution: Node spacing [m]; default l / 4.
        height: Mean level [m].
    """

    name = "rough"

    def __init__(self, rms: float, correlation_length: float, seed: int = 0,
                 extent: float | tuple[float, float] = 10.0,
                 resolution: float | None = None, height: float = 0.0):
        self.rms = _height("rms height [m]", _positive("rms height [m]", rms, allow_zero=True))
        self.correlation_length = _positive("correlation length [m]", correlation_length)
        # typeshed's int is no numbers.Integral; the check is for untyped callers (TOML).
        if isinstance(seed, bool) or not isinstance(cast(object, seed), numbers.Integral) \
                or seed < 0:
            raise ParameterError(f"terrain seed must be an integer >= 0, got {seed!r}")
        self.seed = int(seed)
        self.extent = _pair("extent", extent)
        self.resolution = _positive("resolution [m]", self.correlation_length / 4.0
                                    if resolution is None else resolution)
        _resolution(self.resolution, self.correlation_length, "correlation length")
        self.level = _height("height", height)
        pad = 4.0 * self.correlation_length
        nx, ny = _nodes(self.extent, self.resolution, pad)
        n_pad = math.ceil(pad / self.resolution)
        heights = self._field(nx + 2 * n_pad, ny + 2 * n_pad)[n_pad:n_pad + nx,
                                                               n_pad:n_pad + ny]
        self._grid = Heightfield((-0.5 * self.extent[0], -0.5 * self.extent[1]),
                                 (self.resolution, self.resolution), self.level + heights)

    def _field(self, px: int, py: int) -> np.ndarray:
        """The zero-mean field on a periodic (px, py) grid."""
        noise = np.random.default_rng(self.seed).standard_normal((px, py))
        if self.rms == 0.0:
            return np.zeros((px, py))
        ix = np.minimum(np.arange(px), px - np.arange(px)) * self.resolution
        iy = np.minimum(np.arange(py), py - np.arange(py)) * self.resolution
        r2 = ix[:, None] ** 2 + iy[None, :] ** 2
        kernel = np.exp(-2.0 * r2 / self.correlation_length ** 2)
        # Unit white noise through the kernel has variance sum(kernel^2).
        field = np.fft.irfft2(np.fft.rfft2(noise) * np.fft.rfft2(kernel), s=(px, py))
        return self.rms / math.sqrt(float(np.sum(kernel ** 2))) * field

    @property
    def heightfield(self) -> Heightfield:
        """See :attr:`Terrain.heightfield`."""
        return self._grid

    def describe(self) -> dict[str, Any]:
        """See :meth:`Terrain.describe`."""
        return {"terrain": self.name, "rms": self.rms,
                "correlation_length": self.correlation_length, "seed": self.seed,
                "extent": list(self.extent), "resolution": self.resolution,
                "height": self.level}
