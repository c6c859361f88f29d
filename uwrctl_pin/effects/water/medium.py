"""The medium: water density and the current (constant or first-order Gauss-Markov).

The Gauss-Markov current follows UUV Simulator's ``GaussMarkovProcess``
(``uuv_world_plugins``: ``x <- (1 - dt mu) x + noise U(-1/2, 1/2)`` per update, clipped to
[min, max], one process per quantity) with two deliberate differences: it returns to its
mean (``+ dt mu mean``; UUV's decays towards 0 and is clipped back into [min, max]) and its
noise is Gaussian, ``noise N(0, 1)``, seeded; here one process per world component.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from ...exceptions import ParameterError, ShapeError

__all__ = ["DENSITY_PRESETS", "Current", "ConstantCurrent", "GaussMarkovCurrent", "Water",
           "water_preset"]

#: Density presets [kg/m^3]; "none" is the dry plant (no water effect at all).
DENSITY_PRESETS: dict[str, float] = {"seawater": 1025.0, "fresh": 998.0, "none": 0.0}


def _finite(name: str, value: object, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    if minimum is not None and value < minimum:
        raise ParameterError(f"{name} must be >= {minimum}, got {value!r}")
    return float(value)


def _vector3(name: str, value: ArrayLike) -> np.ndarray:
    try:
        vec = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be 3 numbers (x, y, z) [m/s], got {value!r}") from None
    if vec.shape != (3,):
        raise ShapeError(f"{name} must have 3 components (x, y, z) [m/s], got "
                         f"{vec.size} ({value!r})")
    if not np.all(np.isfinite(vec)):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return vec


class Current(ABC):
    """A uniform water current: a world-frame velocity [m/s] that may change per tick."""

    @abstractmethod
    def reset(self, t0: float) -> None:
        """Start a run at t0 [s]."""

    @abstractmethod
    def velocity(self) -> np.ndarray:
        """The current's velocity now, world frame [m/s], shape (3,) (a view)."""

    def advance(self, t: float, dt: float) -> None:  # noqa: B027 - constant by default
        """Once per control tick."""

    @abstractmethod
    def to_table(self) -> dict[str, Any]:
        """TOML form (see study/water_section.py)."""


class ConstantCurrent(Current):
    """A constant current ``velocity`` [m/s] in the world frame."""

    def __init__(self, velocity: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        self._velocity = _vector3("current", velocity)

    def reset(self, t0: float) -> None:
        """Nothing to restart."""

    def velocity(self) -> np.ndarray:
        """The constant velocity [m/s]."""
        return self._velocity

    def to_table(self) -> dict[str, Any]:
        """``{"current": [x, y, z]}``."""
        return {"current": self._velocity.tolist()}

    def __repr__(self) -> str:
        return f"ConstantCurrent({self._velocity.tolist()})"


class GaussMarkovCurrent(Current):
    """First-order Gauss-Markov current per world component, as in UUV Simulator.

    ``x_{k+1} = clip((1 - dt mu) x_k + dt mu mean + noise w_k, min, max)`` with
    ``w_k ~ N(0, 1)``, advanced once per control tick; seeded so a run is reproducible.

    Args:
        mean, minimum, maximum: Per component (x, y, z) [m/s], min <= mean <= max.
        mu: Rate of return to the mean [1/s], >= 0.
        noise: Amplitude of the per-step noise [m/s], >= 0.
        seed: Seed of the noise.
    """

    def __init__(self, mean: ArrayLike = (0.0, 0.0, 0.0), minimum: ArrayLike | None = None,
                 maximum: ArrayLike | None = None, mu: float = 0.0,
                 noise: float = 0.0, seed: int = 0) -> None:
        self.mean = _vector3("current mean", mean)
        self.minimum = self.mean.copy() if minimum is None else _vector3("current min", minimum)
        self.maximum = self.mean.copy() if maximum is None else _vector3("current max", maximum)
        if np.any(self.minimum > self.mean) or np.any(self.mean > self.maximum):
            raise ParameterError(f"current needs min <= mean <= max per component, got min "
                                 f"{self.minimum.tolist()}, mean {self.mean.tolist()}, max "
                                 f"{self.maximum.tolist()}")
        self.mu = _finite("current mu", mu, 0.0)
        self.noise = _finite("current noise", noise, 0.0)
        # typeshed's int is no numbers.Integral; the check is for untyped callers (TOML).
        if isinstance(seed, bool) or not isinstance(cast(object, seed), numbers.Integral) \
                or int(seed) < 0:
            raise ParameterError(f"current seed must be an integer >= 0, got {seed!r}")
        self.seed = int(seed)
        self._velocity = self.mean.copy()
        self._rng = np.random.default_rng(self.seed)

    def reset(self, t0: float) -> None:
        """Back to the mean, noise reseeded."""
        self._velocity[:] = self.mean
        self._rng = np.random.default_rng(self.seed)

    def velocity(self) -> np.ndarray:
        """The velocity now [m/s]."""
        return self._velocity

    def advance(self, t: float, dt: float) -> None:
        """One Gauss-Markov step of length dt."""
        x = self._velocity
        x *= 1.0 - dt * self.mu
        x += dt * self.mu * self.mean + self.noise * self._rng.standard_normal(3)
        np.clip(x, self.minimum, self.maximum, out=x)

    def to_table(self) -> dict[str, Any]:
        """The process as a TOML table."""
        return {"current": {"mean": self.mean.tolist(), "min": self.minimum.tolist(),
                            "max": self.maximum.tolist(), "mu": self.mu, "noise": self.noise,
                            "seed": self.seed}}

    def __repr__(self) -> str:
        return (f"GaussMarkovCurrent(mean={self.mean.tolist()}, mu={self.mu}, "
                f"noise={self.noise}, seed={self.seed})")


@dataclass
class Water:
    """The fluid around the robot.

    Args:
        density: rho [kg/m^3], >= 0 (0: no water).
        current: A :class:`Current`, or a 3-vector for a constant one [m/s, world frame].
    """

    density: float = 1025.0
    current: Current | Any = field(default_factory=ConstantCurrent)

    def __post_init__(self) -> None:
        self.density = _finite("water density [kg/m^3]", self.density)
        if self.density < 0:
            raise ParameterError(f"water density must be >= 0 kg/m^3, got {self.density}")
        if not isinstance(self.current, Current):
            self.current = ConstantCurrent(self.current)

    @property
    def wet(self) -> bool:
        """Whether there is water at all (density > 0)."""
        return self.density > 0.0

    def to_table(self) -> dict[str, Any]:
        """TOML form: density and current."""
        return {"density": self.density, **self.current.to_table()}


def water_preset(name: str, current: Current | ArrayLike = (0.0, 0.0, 0.0)) -> Water:
    """Water of a named density (seawater 1025, fresh 998, none 0 kg/m^3)."""
    if name not in DENSITY_PRESETS:
        raise ParameterError(f"unknown water '{name}'; choose from {', '.join(DENSITY_PRESETS)}")
    return Water(DENSITY_PRESETS[name], current)
