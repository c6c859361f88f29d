"""A controller as hardware runs it: sampled, quantised, noisy and late.

The paper's claims are continuous-time; a robot's controller reads an encoder every period,
differentiates or filters a noisy velocity, and its torque reaches the motor a tick later.
:class:`SampledController` wraps any controller so that the closed loop (the simulator, or a
robot stack) is unchanged: it is called every loop tick like any controller, and

* runs the inner controller only at the sample instants ``t0 + k period`` (the first loop
  tick at or after each; choose ``period`` a multiple of the loop's dt), with ``dt =
  period`` for the inner controller's internal states;
* gives it the position rounded to the encoder's resolution ``quantization`` [rad] and the
  velocity plus Gaussian noise of standard deviation ``velocity_noise`` [rad/s] (seeded);
* applies the torque computed ``delay_ticks`` samples earlier (zero torque until the first
  computed one arrives), and holds it between samples (zero-order hold).

With period = the loop's dt, no quantisation, no noise and no delay it returns exactly the
inner controller's torques. The encoder is :mod:`uwrctl_pin.control.sensors`' (whose
:class:`~uwrctl_pin.control.sensors.SensorModel` is the ``[sensors]`` section of a run at the
loop's own period, with an estimator and actuators: docs/hardware-legs.md).
"""

from __future__ import annotations

import collections
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from .base import Controller, is_real
from .sensors import encoder_step, quantize

__all__ = ["SampledController", "encoder_step"]


def _non_negative(name: str, value: object) -> float:
    number = float(value) if is_real(value) else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(number) and number >= 0.0):
        raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
    return number


class SampledController(Controller):
    """Run ``inner`` at ``period`` on quantised, noisy measurements, with a delay.

    Args:
        inner: The controller to run (any :class:`~uwrctl_pin.control.base.Controller`).
        period: Control period [s] (> 0).
        quantization: Encoder resolution [rad] (0: exact positions), e.g.
            ``encoder_step(16)``.
        velocity_noise: Standard deviation of the velocity noise [rad/s] (0: none).
        delay_ticks: Samples between computing a torque and applying it (>= 0).
        seed: Seed of the noise generator (the same seed gives the same run).

    Raises:
        ParameterError: a bad inner controller, period, resolution, noise, delay or seed.
    """

    def __init__(self, inner: Controller, period: float, quantization: float = 0.0,
                 velocity_noise: float = 0.0, delay_ticks: int = 0, seed: int = 0) -> None:
        # The wrapper owns no control law: it does not build the base's kernel buffers.
        if not isinstance(inner, Controller):
            raise ParameterError(f"inner must be a Controller, got {type(inner).__name__}")
        self.inner = inner
        self.period = _non_negative("period", period)
        if self.period == 0.0:
            raise ParameterError(f"period must be a finite number > 0 s, got {period!r}")
        self.quantization = _non_negative("quantization", quantization)
        self.velocity_noise = _non_negative("velocity_noise", velocity_noise)
        if not (isinstance(delay_ticks, int) and not isinstance(delay_ticks, bool)
                and delay_ticks >= 0):
            raise ParameterError(f"delay_ticks must be an integer >= 0, got {delay_ticks!r}")
        self.delay_ticks = delay_ticks
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
        self.seed = seed
        self.name = f"{inner.name}@{self.period * 1e3:g}ms"  # type: ignore[misc]
        self.leg = inner.leg
        self.p = inner.p
        self.joint_names = inner.joint_names
        self.gains = inner.gains
        self.performance = inner.performance
        self.switching = inner.switching
        self.enforces_bound = inner.enforces_bound  # type: ignore[misc]
        self._reset_states()

    def _reset_states(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._t0 = -math.inf
        self._next = -math.inf
        self._held = np.zeros(self.p)
        self._pipeline: collections.deque[np.ndarray] = collections.deque()
        self._samples = 0

    def _state_items(self) -> dict[str, Any]:
        return {**self.inner.state, "samples": self._samples}

    def _kernel_arguments(self) -> tuple:
        return ()

    def measure(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the sensors report: q rounded to the resolution, v plus the noise."""
        q_meas = np.array(q, dtype=float)
        if self.quantization > 0.0:  # the encoder of control/sensors.py
            for i in range(q_meas.shape[0]):
                q_meas[i] = quantize(q_meas[i], self.quantization)
        v_meas = np.array(v, dtype=float)
        if self.velocity_noise > 0.0:
            v_meas = v_meas + self._rng.normal(0.0, self.velocity_noise, self.p)
        return q_meas, v_meas

    def reset(self, t0: float, q0: ArrayLike, v0: ArrayLike, q_d0: ArrayLike,
              v_d0: ArrayLike) -> None:
        """Reset the wrapper and the inner controller (on the measured initial state)."""
        self._reset_states()
        q_meas, v_meas = self.measure(np.asarray(q0, dtype=float), np.asarray(v0, dtype=float))
        self.inner.reset(t0, q_meas, v_meas, q_d0, v_d0)
        self._rng = np.random.default_rng(self.seed)  # the run's noise starts at its seed
        self._t0 = self._next = float(t0)

    def warmup(self, *args: Any, **kwargs: Any) -> None:
        """Warm up the inner controller."""
        self.inner.warmup(*args, **kwargs)

    def update(self, t: float, q: np.ndarray, v: np.ndarray, q_d: np.ndarray,
               v_d: np.ndarray, a_d: np.ndarray, dt: float,
               out: np.ndarray | None = None) -> np.ndarray:
        """One loop tick: a new sample when one is due, else the held torque."""
        # A tick within 1e-6 periods of a sample instant is that sample (float times); the
        # instants are t0 + k period, computed, not accumulated (a sum drifts by 1e-11 s).
        if t >= self._next - 1e-6 * self.period:
            q_meas, v_meas = self.measure(q, v)
            tau = self.inner.update(t, q_meas, v_meas, q_d, v_d, a_d, self.period)
            self._pipeline.append(np.array(tau, dtype=float))
            if len(self._pipeline) > self.delay_ticks:
                self._held = self._pipeline.popleft()
            self._samples += 1
            # The next instant after t (a loop slower than the period skips missed ones).
            k = max(self._samples, math.floor((t - self._t0) / self.period + 1e-6) + 1)
            self._next = self._t0 + k * self.period
        if out is None:
            return self._held.copy()
        out[:] = self._held
        return out

    @property
    def ticks(self) -> int:
        """Samples taken since reset."""
        return self._samples

    @property
    def state(self) -> dict[str, Any]:
        """The inner controller's states and the sample count."""
        return self._state_items()

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """The inner controller's diagnostics of its last sample, and the applied torque."""
        out = self.inner.diagnostics
        out["tau_applied"] = self._held.copy()
        return out

    def describe(self) -> dict[str, Any]:
        """The inner controller's description and the sampling."""
        return {**self.inner.describe(), "sampled": {
            "period": self.period, "quantization": self.quantization,
            "velocity_noise": self.velocity_noise, "delay_ticks": self.delay_ticks,
            "seed": self.seed}}

    def __repr__(self) -> str:
        return (f"SampledController({self.inner!r}, period={self.period:g}, quantization="
                f"{self.quantization:g}, velocity_noise={self.velocity_noise:g}, "
                f"delay_ticks={self.delay_ticks})")

    # Pickling: plain attributes only (the base's views do not exist here).
    def __getstate__(self) -> dict[str, Any]:
        return dict(self.__dict__)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
