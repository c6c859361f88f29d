"""Foot trajectories in the hip frame: a straight stance stroke and a C2 swing arc.

One gait cycle of period T is split by the duty factor beta into a stance of duration
``beta T`` and a swing of duration ``(1 - beta) T``. With the cycle phase
``s = (t / T + phase) mod 1``:

* stance, ``s in [0, beta)``: the foot moves on the ground in a straight line from
  ``+L/2`` to ``-L/2`` along the stroke direction u at the constant speed
  ``v = L / (beta T)`` (the body walks forward at v, the ground goes backward under the hip);
* swing, ``tau = (s - beta) / (1 - beta) in [0, 1)``: the foot returns from ``-L/2`` to
  ``+L/2``. Along u it follows the quintic Hermite polynomial with the stance's velocity
  ``-v`` and zero acceleration at both ends; along the up direction n it follows
  ``z(tau) = h 64 tau^3 (1 - tau)^3``, zero with its first two derivatives at both ends and
  equal to the step height h at its apex tau = 1/2.

So the foot lifts off and touches down with zero velocity and acceleration relative to the
ground and the path is C2 everywhere (its acceleration is continuous, its jerk jumps at
liftoff and touchdown): a joint reference computed from it has a finite a_d.

The point is ``p(t) = c + x(t) u + z(t) n`` in the hip frame, c the mid-stance foot point
on the ground. A whole robot gives each leg its own :class:`StepGait` (its phase offset).
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import GaitError

#: Longest gait period [s] and longest step, height or centre distance [m] a gait takes:
#: beyond them the path's derivatives (L / T, z'' ~ h / T^2) overflow or vanish.
MAX_GAIT_PERIOD = 1e6
MAX_GAIT_LENGTH = 1e3

__all__ = ["FootTrajectory", "GaitParameters", "StepGait"]


class FootTrajectory(ABC):
    """A periodic foot point ``p(t)`` [m] in the hip frame with its first two derivatives."""

    #: Cycle period [s].
    period: float

    @abstractmethod
    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, pdot, pddot) at t, each of shape (3,) [m, m/s, m/s^2]."""

    @abstractmethod
    def in_stance(self, t: ArrayLike) -> np.ndarray | bool:
        """Whether the foot is in stance (on the ground) at t (array of t accepted)."""

    def knots(self) -> np.ndarray:
        """Times in [0, period) where the path's smoothness changes (liftoff, touchdown)."""
        return np.array([0.0])


@dataclass(frozen=True)
class GaitParameters:
    """Step length L [m], step height h [m], period T [s], duty factor beta, phase offset.

    Raises:
        GaitError: ``duty`` outside (0, 1), a period <= 0, a negative step or height, or a
            phase that is not finite.
    """

    step: float = 0.1
    height: float = 0.05
    period: float = 1.0
    duty: float = 0.6
    phase: float = 0.0

    def __post_init__(self):
        for name in ("step", "height", "period", "duty", "phase"):
            value = getattr(self, name)
            # numbers.Real: numpy scalars (np.float32(1.0)) are numbers too
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value):
                raise GaitError(f"gait {name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0 < self.period <= MAX_GAIT_PERIOD:
            raise GaitError(f"gait period must be > 0 s and at most {MAX_GAIT_PERIOD:g} s, "
                            f"got {self.period!r}")
        for name in ("step", "height"):
            if abs(getattr(self, name)) > MAX_GAIT_LENGTH:
                raise GaitError(f"gait {name} must be at most {MAX_GAIT_LENGTH:g} m, got "
                                f"{getattr(self, name)!r}")
        if not 0 < self.duty < 1:
            raise GaitError(f"gait duty factor must lie in (0, 1), got {self.duty!r}")
        if self.step < 0:
            raise GaitError(f"gait step length must be >= 0 m, got {self.step!r}")
        if self.height < 0:
            raise GaitError(f"gait step height must be >= 0 m, got {self.height!r}")

    @property
    def speed(self) -> float:
        """Walking speed ``v = L / (beta T)`` [m/s]: the stance foot's speed under the hip."""
        return self.step / (self.duty * self.period)

    @classmethod
    def from_speed(cls, speed: float, period: float = 1.0, duty: float = 0.6,
                   height: float = 0.05, phase: float = 0.0) -> GaitParameters:
        """Parameters walking at ``speed`` [m/s]: step length ``L = v beta T``."""
        return cls(step=float(speed) * duty * period, height=height, period=period,
                   duty=duty, phase=phase)


def _unit(vector: ArrayLike, name: str) -> np.ndarray:
    v = np.asarray(vector, dtype=float).reshape(3)
    norm = float(np.linalg.norm(v))
    if not (math.isfinite(norm) and norm > 1e-12):
        raise GaitError(f"gait {name} direction must be a non-zero 3-vector, got {vector!r}")
    return v / norm


class StepGait(FootTrajectory):
    """The stance-stroke + C2 swing-arc foot path of the module docstring.

    Args:
        parameters: Step, height, period, duty factor, phase.
        center: Mid-stance foot point c on the ground, hip frame [m], shape (3,).
        direction: Walking direction u (the stance foot moves along -u), hip frame.
        up: Up direction n (opposite gravity), hip frame; u is made orthogonal to it.
    """

    def __init__(self, parameters: GaitParameters, center: ArrayLike,
                 direction: ArrayLike = (1.0, 0.0, 0.0), up: ArrayLike = (0.0, 0.0, 1.0)
                 ) -> None:
        self.parameters = parameters
        self.period = parameters.period
        try:
            self.center = np.asarray(center, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise GaitError(f"gait center must be a 3-vector [m], got {center!r}") from None
        if not np.all(np.isfinite(self.center)) \
                or np.max(np.abs(self.center)) > MAX_GAIT_LENGTH:
            raise GaitError(f"gait center must be a finite 3-vector within "
                            f"{MAX_GAIT_LENGTH:g} m of the hip, got {center!r}")
        self.up = _unit(up, "up")
        u = _unit(direction, "walking")
        u = u - self.up * float(u @ self.up)
        if np.linalg.norm(u) < 1e-9:
            raise GaitError(f"gait walking direction {direction!r} is parallel to up {up!r}")
        self.direction = u / np.linalg.norm(u)
        par = parameters
        self._stance_time = par.duty * par.period
        self._swing_time = (1.0 - par.duty) * par.period
        half, v = 0.5 * par.step, par.speed
        # Quintic Hermite of the swing along u in tau in [0, 1]: x(0) = -L/2, x(1) = L/2,
        # x'(0) = x'(1) = -v Ts (d/dtau), x''(0) = x''(1) = 0.
        self._x_coeffs = _quintic_hermite(-half, -v * self._swing_time, 0.0,
                                          half, -v * self._swing_time, 0.0)

    # ------------------------------------------------------------------ phase
    def cycle_phase(self, t: ArrayLike) -> np.ndarray:
        """Cycle phase s in [0, 1) at t (array of t accepted)."""
        return np.mod(np.asarray(t, dtype=float) / self.period + self.parameters.phase, 1.0)

    def in_stance(self, t: ArrayLike) -> np.ndarray:
        """Whether s(t) < beta."""
        return self.cycle_phase(t) < self.parameters.duty

    def knots(self) -> np.ndarray:
        """Times in [0, T) of touchdown (s = 0) and liftoff (s = beta)."""
        par = self.parameters
        return np.sort(np.mod(np.array([0.0, par.duty]) - par.phase, 1.0) * par.period)

    # ------------------------------------------------------------------ path
    def local(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(x, xdot, xddot, z, zdot, zddot): the path along u and n [m, m/s, m/s^2]."""
        par = self.parameters
        s = float(self.cycle_phase(t))
        if s < par.duty:
            v = par.speed
            x = 0.5 * par.step - v * s * par.period
            return x, -v, 0.0, 0.0, 0.0, 0.0
        ts = self._swing_time
        tau = (s - par.duty) * par.period / ts
        c = self._x_coeffs
        x = ((((c[5] * tau + c[4]) * tau + c[3]) * tau + c[2]) * tau + c[1]) * tau + c[0]
        dx = (((5 * c[5] * tau + 4 * c[4]) * tau + 3 * c[3]) * tau + 2 * c[2]) * tau + c[1]
        ddx = ((20 * c[5] * tau + 12 * c[4]) * tau + 6 * c[3]) * tau + 2 * c[2]
        # z = 64 h (tau (1 - tau))^3 = 64 h w^3, w = tau - tau^2, w' = 1 - 2 tau, w'' = -2.
        h = par.height
        w, dw = tau - tau * tau, 1.0 - 2.0 * tau
        z = 64.0 * h * w ** 3
        dz = 192.0 * h * w * w * dw
        ddz = 192.0 * h * (2.0 * w * dw * dw - 2.0 * w * w)
        return x, dx / ts, ddx / ts ** 2, z, dz / ts, ddz / ts ** 2

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, pdot, pddot) in the hip frame [m, m/s, m/s^2]."""
        x, dx, ddx, z, dz, ddz = self.local(t)
        u, n = self.direction, self.up
        return self.center + x * u + z * n, dx * u + dz * n, ddx * u + ddz * n

    def sample(self, t: ArrayLike) -> np.ndarray:
        """Foot points p(t) [m] for an array of times, shape (N, 3)."""
        return np.array([self.evaluate(float(ti))[0] for ti in np.atleast_1d(t)])

    def __repr__(self) -> str:
        par = self.parameters
        return (f"StepGait(step={par.step}, height={par.height}, period={par.period}, "
                f"duty={par.duty}, phase={par.phase}, center={self.center.tolist()})")


def _quintic_hermite(x0: float, v0: float, a0: float, x1: float, v1: float,
                     a1: float) -> np.ndarray:
    """Coefficients c0..c5 of the quintic on [0, 1] with the given end values and rates."""
    c0, c1, c2 = x0, v0, 0.5 * a0
    # Remaining c3, c4, c5 from the three conditions at tau = 1.
    A = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
    b = np.array([x1 - (c0 + c1 + c2), v1 - (c1 + 2 * c2), a1 - 2 * c2])
    c3, c4, c5 = np.linalg.solve(A, b)
    return np.array([c0, c1, c2, c3, c4, c5])
