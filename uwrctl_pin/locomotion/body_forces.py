"""Contact-force distribution: the stance feet's forces that make a body wrench (a QP).

Issue 33, item 2.1. Given the stance feet's contact points ``p_i`` (world), the centre of
mass ``c``, the wrench ``w = (F, M)`` the feet should apply to the robot (force, and moment
about ``c``, world frame) and the friction coefficient ``mu``, :func:`distribute_forces`
solves (daqp)::

    minimise    || A f - w ||_W^2  +  sum_i (eps / l_i) |f_i|^2
    subject to  n_i . f_i >= l_i f_min                    (unilateral, a least push)
                d_ij . f_i <= mu cos(pi / k) n_i . f_i    (j = 1..k, the friction pyramid)

with ``A = [[I, ..., I], [[p_1 - c]x, ..., [p_n - c]x]]`` (6 x 3n: the total force and
moment of the feet's forces), ``W = diag(1, 1, 1, 1/L^2, 1/L^2, 1/L^2)`` (a moment's error
of ``L`` N m weighs as one newton's; ``L`` the feet's RMS distance from the CoM by
default), ``n_i`` the up direction (or each foot's terrain normal), ``d_ij`` the ``k``
unit directions of the tangent plane at angles ``2 pi j / k`` from ``t_1`` (the world x
projected on the tangent plane, or y when x is along n), and ``l_i`` in (0, 1] each foot's
load weight (the plan's load ramp: a foot being loaded or unloaded carries a share in
proportion, and a foot of weight 0 is left out).

* **The pyramid is the inner approximation** of the cone ``|f_t| <= mu f_n``: its facets
  are tangent to the circle of radius ``mu cos(pi / k) f_n`` inscribed in the cone's
  section, so every force it admits the true cone admits. Along a facet's normal
  direction ``d_ij`` the tangential force is clipped at ``mu cos(pi / k) f_n``
  (``k = 8``: 0.924 mu), towards a vertex at ``mu f_n``.
* **Beyond the cone** (a tangential force ``> mu N`` asked) the QP returns the feasible
  forces nearest the wrench in the ``W`` norm: on one foot (or the equal forces of a
  symmetric stance) the Euclidean projection of ``(F_t, F_n)`` onto the facet,
  ``((F_t mu' + F_n) / (1 + mu'^2)) (mu', 1)`` with ``mu' = mu cos(pi / k)``: the normal
  force grows a little and the tangential one shrinks. What the feet cannot make is the
  **residual** ``A f - w`` (:attr:`ForceDistribution.residual`), never hidden: a moment
  one point foot cannot make (a yaw moment on one foot below the CoM) is in it whole.
* ``eps`` (default 1e-6 of ``W``) makes the QP strictly convex and, when the wrench is
  reachable with room to spare, picks its least-norm distribution weighted by ``l_i``
  (``min sum |f_i|^2 / l_i`` subject to ``A f = w``: what
  :meth:`~uwrctl_pin.robot.Robot.stance_torques` returns, tested), to ``eps``.

Costs (measured on a shared 2-core machine, 6 feet, k = 8): about 0.17 ms per call, of
which daqp's solve is a small part (the rest is numpy set-up and the input checks).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import daqp
import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError, SimulationError

__all__ = ["ForceDistribution", "distribute_forces", "DEFAULT_FACETS", "DEFAULT_EPS",
           "wrench_matrix", "tangent_basis"]

#: Facets of the friction pyramid.
DEFAULT_FACETS = 8
#: Regularisation of the forces relative to the wrench residual.
DEFAULT_EPS = 1e-6
#: A load weight below this leaves the foot out of the distribution.
MIN_LOAD = 1e-6
#: daqp's "no bound".
_INF = 1e30


@dataclass(frozen=True)
class ForceDistribution:
    """The feet's forces and what they make.

    Attributes:
        forces: (n, 3) world force of the ground on each foot [N] (zeros for a foot left
            out: load weight 0).
        wrench: (6,) the force and moment about the CoM the forces make, ``A f``.
        residual: (6,) ``A f - w``: what the feet could not make (0 when reachable).
        active: (n,) bool: a constraint of the foot is active (on its pyramid or at f_min).
        iterations: daqp's iterations.
    """

    forces: np.ndarray
    wrench: np.ndarray
    residual: np.ndarray
    active: np.ndarray
    iterations: int


def _array(value: ArrayLike, name: str) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array of numbers, got {value!r:.60}") from None


def wrench_matrix(points: np.ndarray, com: np.ndarray) -> np.ndarray:
    """(6, 3n) A: forces at ``points`` (n, 3) -> their total force and moment about com."""
    n = points.shape[0]
    r = points - com
    A = np.zeros((6, n, 3))
    A[0, :, 0] = A[1, :, 1] = A[2, :, 2] = 1.0
    A[3, :, 1], A[3, :, 2] = -r[:, 2], r[:, 1]     # [r]x rows: (0, -z, y)
    A[4, :, 0], A[4, :, 2] = r[:, 2], -r[:, 0]     # (z, 0, -x)
    A[5, :, 0], A[5, :, 1] = -r[:, 1], r[:, 0]     # (-y, x, 0)
    return A.reshape(6, 3 * n)


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t1, t2): world x projected on the plane normal to ``normal`` (y if x is along it)."""
    for axis in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        t1 = axis - (axis @ normal) * normal
        norm = float(np.linalg.norm(t1))
        if norm > 1e-6:
            t1 /= norm
            return t1, np.cross(normal, t1)
    raise ParameterError(f"no tangent plane for the normal {normal.tolist()}")  # unreachable


@functools.lru_cache(maxsize=64)
def _pyramid(normal: tuple[float, float, float], mu: float, k: int) -> np.ndarray:
    """(k + 1, 3): the normal row, then the k facet rows ``d_j - mu cos(pi / k) n``."""
    n = np.array(normal)
    t1, t2 = tangent_basis(n)
    angles = 2.0 * math.pi * np.arange(k) / k
    block = np.empty((k + 1, 3))
    block[0] = n
    block[1:] = (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2
                 - mu * math.cos(math.pi / k) * n)
    block.setflags(write=False)
    return block


#: How far outside [0, 1] a load weight may be by rounding (then clipped to it).
LOAD_TOLERANCE = 1e-9


def distribute_forces(points: ArrayLike, com: ArrayLike, wrench: ArrayLike, mu: float, *,
                      up: ArrayLike = (0.0, 0.0, 1.0), f_min: float = 0.0,
                      facets: int = DEFAULT_FACETS, loads: ArrayLike | None = None,
                      eps: float = DEFAULT_EPS, length: float | None = None
                      ) -> ForceDistribution:
    """The stance feet's contact forces nearest the wrench inside their friction pyramids.

    Args:
        points: (n, 3) the stance feet's contact points, world [m].
        com: (3,) the centre of mass (the moment's point) [m].
        wrench: (6,) force [N] and moment about com [N m] the feet should apply (world):
            e.g. the weight less buoyancy upwards, plus a body controller's wrench.
        mu: Friction coefficient (> 0).
        up: The contact normal: (3,) for every foot or (n, 3) one per foot (normalised).
        f_min: The least normal force of a fully loaded foot [N] (>= 0; scaled by its load).
        facets: Facets k of the inner friction pyramid (>= 3).
        loads: (n,) load weight of each foot in [0, 1] (default all 1).
        eps: Regularisation of the forces (> 0), relative to the residual's weight.
        length: The moments' length scale L [m] in W (default the feet's RMS distance
            from com, at least 1 cm).

    Raises:
        ParameterError: Bad shapes or values (named).
        SimulationError: daqp fails (its exit flag named); an infeasible problem (f_min
            with no foot) cannot occur: the constraints always admit f = f_min n.
    """
    P = np.atleast_2d(_array(points, "points"))
    if P.ndim != 2 or P.shape[1] != 3:
        raise ParameterError(f"points must be (n, 3), got shape {P.shape}")
    n = P.shape[0]
    c = _array(com, "com")
    w = _array(wrench, "wrench")
    if c.shape != (3,) or w.shape != (6,):
        raise ParameterError(f"com must be (3,) and wrench (6,), got {c.shape} and {w.shape}")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(c)) and np.all(np.isfinite(w))):
        raise ParameterError("points, com and wrench must be finite")
    if not (isinstance(mu, int | float) and math.isfinite(mu) and mu > 0):
        raise ParameterError(f"friction coefficient mu must be > 0, got {mu!r}")
    if not (isinstance(f_min, int | float) and math.isfinite(f_min) and f_min >= 0):
        raise ParameterError(f"f_min must be >= 0 N, got {f_min!r}")
    if isinstance(facets, bool) or not isinstance(facets, int) or facets < 3:
        raise ParameterError(f"facets must be an integer >= 3, got {facets!r}")
    if not (isinstance(eps, int | float) and math.isfinite(eps) and eps > 0):
        raise ParameterError(f"eps must be > 0, got {eps!r}")
    normals = np.atleast_2d(_array(up, "up"))
    if normals.shape == (1, 3):
        normals = np.repeat(normals, n, axis=0)
    if normals.shape != (n, 3) or not np.all(np.isfinite(normals)) \
            or np.any(np.linalg.norm(normals, axis=1) < 1e-12):
        raise ParameterError(f"up must be a nonzero (3,) or (n, 3) = ({n}, 3), got "
                             f"shape {normals.shape}")
    normals = normals / np.linalg.norm(normals, axis=1)[:, None]
    load = np.ones(n) if loads is None else _array(loads, "loads")
    # A weight a rounding above 1 (a quintic ramp at its end, 1 + 2e-16) is 1: refused
    # only beyond LOAD_TOLERANCE (a go1 crawl's 1.6 s period stopped on one).
    if load.shape != (n,) or not np.all(np.isfinite(load) & (load >= -LOAD_TOLERANCE)
                                        & (load <= 1.0 + LOAD_TOLERANCE)):
        raise ParameterError(f"loads must be ({n},) in [0, 1], got {np.asarray(loads)!r:.80}")
    load = np.clip(load, 0.0, 1.0)
    forces = np.zeros((n, 3))
    used = np.flatnonzero(load >= MIN_LOAD)
    active = np.zeros(n, bool)
    if used.size == 0:
        return ForceDistribution(forces, np.zeros(6), -w.copy(), active, 0)
    Pu = P[used]
    if length is None:
        length = max(float(np.sqrt(np.mean(np.sum((Pu - c) ** 2, axis=1)))), 1e-2)
    elif not (isinstance(length, int | float) and math.isfinite(length) and length > 0):
        raise ParameterError(f"length must be > 0 m, got {length!r}")
    A = wrench_matrix(Pu, c)
    weight = np.array([1.0, 1.0, 1.0] + [1.0 / length ** 2] * 3)
    m = used.size
    H = A.T @ (weight[:, None] * A)
    H[np.diag_indices(3 * m)] += eps * np.repeat(1.0 / load[used], 3)
    g = -A.T @ (weight * w)
    # Constraints: per foot one normal row, k facet rows (block diagonal).
    k = facets
    blocks = np.empty((m, k + 1, 3))
    for a, nrm in enumerate(normals[used]):
        blocks[a] = _pyramid(tuple(nrm), float(mu), k)
    per_foot = np.zeros((m, k + 1, m, 3))
    per_foot[np.arange(m), :, np.arange(m), :] = blocks
    rows = per_foot.reshape(m * (k + 1), 3 * m)
    upper_2d = np.zeros((m, k + 1))
    lower_2d = np.full((m, k + 1), -_INF)
    upper_2d[:, 0] = _INF
    lower_2d[:, 0] = f_min * load[used]
    upper, lower = upper_2d.ravel(), lower_2d.ravel()
    x, _, flag, info = daqp.solve(H, g, rows, upper, lower)
    if flag != 1:
        raise SimulationError(f"contact-force distribution failed (daqp exit flag {flag}) "
                              f"with {m} feet, mu = {mu:g}, wrench {np.round(w, 3).tolist()}")
    x = np.asarray(x, dtype=float)
    forces[used] = x.reshape(m, 3)
    made = A @ x
    lam = np.asarray(info.get("lam", np.zeros(rows.shape[0])), dtype=float)
    if lam.size == rows.shape[0]:
        active[used] = np.abs(lam.reshape(m, k + 1)).max(axis=1) > 0.0
    return ForceDistribution(forces, made, made - w, active, int(info.get("iterations", 0)))
