"""Sliding surfaces of the paper: sigma (11), sig^k, the PPT surface (10) and (33).

These are the vectorised public forms of the kernels the controllers run each tick.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .. import _kernels as k
from ..exceptions import BoundViolationError, ParameterError, ShapeError
from . import surface_kernels

__all__ = ["sigma", "sig", "ppt_surface", "integral_surface_step"]


def sigma(x: ArrayLike, alpha: float) -> np.ndarray:
    """(11) ``sigma(x) = (e^{alpha x} - 1)/(e^{alpha x} + 1) = tanh(alpha x / 2)``.

    The paper writes sigma(e_i) in (10) and sigma(alpha e_i) in (32)-(33); there is one alpha,
    inside sigma (docs/paper-errata.md).
    """
    return np.tanh(0.5 * alpha * np.asarray(x, dtype=float))


def sig(x: ArrayLike, power: float) -> np.ndarray:
    """``sig^k(x) = |x|^k sgn(x)`` (Table 1)."""
    x = np.asarray(x, dtype=float)
    return np.abs(x) ** power * np.sign(x)


def _vec(name: str, x: ArrayLike, p: int | None = None) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=float)
    if x.ndim != 1 or (p is not None and x.shape != (p,)):
        want = f"({p},)" if p is not None else "(p,)"
        raise ShapeError(f"{name} must have shape {want}, got {x.shape}")
    return x


def ppt_surface(
    e: ArrayLike,
    de: ArrayLike,
    a: ArrayLike,
    da: ArrayLike,
    k1: float = 1.0,
    k2: float = 1.0,
    alpha: float = 100.0,
    t: float = float("nan"),
    joint_names: Sequence[str] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The prescribed-performance terminal sliding surface (10) and Psi.

    ``s_i = -k1 sigma(e_i) / ln|e_i / a_i(t)| + k2 de_i``. ``Psi_i`` is the exact time
    derivative of the first term (docs/paper-errata.md; (14) as printed is not):
    ``Psi = -k1/L (sigma'(e) de - sigma(e) (de/e - da/a) / L)`` with ``L = ln|e/a|``;
    both are finite at e = 0, where the first term and Psi vanish.

    Args:
        e, de: Tracking error (9) [rad] and its rate [rad/s], shape (p,).
        a, da: Performance bound a(t) [rad] and da/dt [rad/s], shape (p,).
        k1, k2: Surface gains (> 0).
        alpha: Slope of sigma (> 0).
        t: Time [s], only for the error message.
        joint_names: Names for the error message.

    Returns:
        (s, Psi), each of shape (p,).

    Raises:
        BoundViolationError: Some |e_i| >= a_i(t).
        ParameterError: Some a_i(t) <= 0.
    """
    e = _vec("e", e)
    p = e.shape[0]
    de, a, da = _vec("de", de, p), _vec("a", a, p), _vec("da", da, p)
    s, psi = np.empty(p), np.empty(p)
    status = surface_kernels.ppt_surface(e, de, a, da, float(k1), float(k2), float(alpha), s, psi)
    if status == k.BAD_BOUND:
        raise ParameterError(f"performance bound must be positive and finite, got a = {a}")
    if status > 0:
        i = status - 1
        name = joint_names[i] if joint_names is not None else f"#{i}"
        raise BoundViolationError(name, t, abs(e[i]), a[i])
    return s, psi


def integral_surface_step(s_integral: ArrayLike, s: ArrayLike, dt: float) -> np.ndarray:
    """(33) ``s_I = integral of s dt``, advanced one control tick (explicit Euler)."""
    if not dt > 0:
        raise ParameterError(f"dt must be > 0, got {dt!r}")
    return np.asarray(s_integral, dtype=float) + dt * np.asarray(s, dtype=float)
