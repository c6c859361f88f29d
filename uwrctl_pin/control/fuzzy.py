"""The interval type-2 fuzzy neural network approximator (4)-(8) of Sect. 3.1."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import NonFiniteError, ParameterError, ShapeError
from . import fuzzy_kernels

__all__ = ["IT2FNN", "default_centres"]


def default_centres(p: int, magnitude: float = 4.0) -> np.ndarray:
    """The paper's rule base (45) generalised to p joints: 4 rules over x = [q, qd].

    Rule centres are ``magnitude`` times the (q-block sign, qd-block sign) patterns
    (+,+), (+,-), (-,+), (-,-); for p = 2 these are exactly the centres of (45).

    Returns:
        Centres, shape (4, 2p).
    """
    if p < 1:
        raise ParameterError(f"p must be >= 1, got {p}")
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float)
    return magnitude * np.repeat(signs, p, axis=1)


class IT2FNN:
    """IT2FNN activations phi (5) from Gaussian interval type-2 memberships (6)(7)(45).

    Each rule i and input k has a lower and an upper membership
    ``exp(-(x_k - c_k^i)^2 / (2 sigma))`` with sigma unsquared as printed in (45)
    (sigma_lower = 1 < sigma_upper = 2, so the upper one dominates); the product t-norm
    gives the firing interval [f_lo_i, f_up_i] and
    ``phi_i = (f_lo_i + f_up_i) / sum_j (f_lo_j + f_up_j)``. It is computed in the log
    domain, so phi stays finite and sums to 1 for any finite input.

    Args:
        centres: Rule centres, shape (N, m) with m = 2p (inputs x = [q, qd]).
        sigma_lower: Lower-membership widths sigma (scalar or (N, m)), > 0.
        sigma_upper: Upper-membership widths sigma (scalar or (N, m)), > 0.
    """

    def __init__(self, centres, sigma_lower=1.0, sigma_upper=2.0):
        if np.iscomplexobj(centres):
            raise ParameterError(f"IT2FNN centres must be real numbers, got {centres!r:.60}")
        try:
            centres = np.array(centres, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(f"IT2FNN centres must be numbers, got {centres!r:.60}") from None
        if centres.ndim != 2 or centres.shape[0] < 1 or centres.shape[1] < 1:
            raise ShapeError(f"IT2FNN centres must have shape (N, m), got {centres.shape}")
        if not np.all(np.isfinite(centres)):
            raise ParameterError("IT2FNN centres must be finite")
        self.centres = centres
        self.sigma_lower = self._widths("sigma_lower", sigma_lower)
        self.sigma_upper = self._widths("sigma_upper", sigma_upper)
        self._inv2s_lower = 0.5 / self.sigma_lower
        self._inv2s_upper = 0.5 / self.sigma_upper

    def _widths(self, name: str, value: ArrayLike) -> np.ndarray:
        if np.iscomplexobj(value):
            raise ParameterError(f"IT2FNN {name} must be real numbers, got {value!r:.60}")
        try:
            widths = np.asarray(value, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(f"IT2FNN {name} must be numbers, got {value!r:.60}") from None
        try:
            widths = np.broadcast_to(widths, self.centres.shape).copy()
        except ValueError:
            raise ShapeError(
                f"IT2FNN {name} must be a scalar or have shape {self.centres.shape}, "
                f"got {widths.shape}"
            ) from None
        if not np.all(np.isfinite(widths)) or np.any(widths <= 0):
            raise ParameterError(f"IT2FNN {name} must be positive and finite, got {value!r:.60}")
        return widths

    @classmethod
    def paper(cls, p: int) -> IT2FNN:
        """The paper's four rules (45), for p joints."""
        return cls(default_centres(p), 1.0, 2.0)

    @property
    def n_rules(self) -> int:
        """Number of rules N."""
        return self.centres.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m (= 2p)."""
        return self.centres.shape[1]

    def phi(self, x: ArrayLike) -> np.ndarray:
        """Activations (5) for the input x = [q, qd], shape (N,), summing to 1."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_inputs,):
            raise ShapeError(f"IT2FNN input must have shape ({self.n_inputs},), got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise NonFiniteError(f"IT2FNN input holds NaN or inf: {x}")
        x = np.ascontiguousarray(x)
        out = np.empty(self.n_rules)
        fuzzy_kernels.it2fnn_phi(x, self.centres, self._inv2s_lower, self._inv2s_upper, out)
        return out

    def kernel_stack(self) -> np.ndarray:
        """The (3, N, m) stack the control ticks read (a new array).

        Rows: centres, 1/(2 sigma_lower), 1/(2 sigma_upper).
        """
        return np.stack([self.centres, self._inv2s_lower, self._inv2s_upper])

    def output(self, W: ArrayLike, x: ArrayLike) -> np.ndarray:
        """The approximation W^T phi(x) of (4), shape (p,)."""
        W = np.asarray(W, dtype=float)
        if W.ndim != 2 or W.shape[0] != self.n_rules:
            raise ShapeError(f"W must have shape ({self.n_rules}, p), got {W.shape}")
        return W.T @ self.phi(x)

    def __repr__(self) -> str:
        return f"IT2FNN(N={self.n_rules}, m={self.n_inputs})"
