"""Checking the arrays users hand in: one place for the shape, type and finiteness errors."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from .exceptions import InputError, NonFiniteError, ShapeError


def as_vector(x: ArrayLike, name: str, size: int, context: str = "") -> np.ndarray:
    """``x`` as a contiguous float vector of ``size`` entries.

    Raises:
        InputError: x is not numeric.
        ShapeError: x has another shape; the message names the expected and the given one.
    """
    if np.iscomplexobj(x):  # float() would drop the imaginary part (with a mere warning)
        raise InputError(f"{name} must be a real numeric array{context}, got a complex one")
    try:
        array = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} must be a numeric array of shape ({size},){context}, "
            f"got {type(x).__name__} {x!r}"
        ) from None
    if array.shape != (size,):
        raise ShapeError(f"{name} must have shape ({size},){context}, got {array.shape}")
    return np.ascontiguousarray(array)


def require_finite(x: np.ndarray, name: str, joint_names: Sequence[str]) -> np.ndarray:
    """``x`` unchanged, or a NonFiniteError naming the joints where it is NaN or inf."""
    if not np.all(np.isfinite(x)):
        bad = [joint_names[int(i)] for i in np.flatnonzero(~np.isfinite(x))]
        raise NonFiniteError(f"{name} holds NaN or inf at joint(s) {', '.join(bad)}: {x}")
    return x


def is_real(value: object) -> bool:
    """Whether ``value`` is a real number (numpy scalars included, bools and arrays not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def as_float(value: object) -> float:
    """A real number (see :func:`is_real`) as a float; one too large for a float is +-inf."""
    real = cast(float, value)
    try:
        return float(real)
    except OverflowError:  # an int beyond 1e308
        return math.inf if real > 0 else -math.inf
