"""What a leg's controller measures: an encoder, a velocity sensor, a delay (docs/hardware-legs.md).

:class:`SensorModel` describes the joints' sensors of a run, the ``[sensors]`` section of a
scenario (``uwrctl run --encoder-bits ...``):

* the position is an encoder's count: q rounded to the step ``2 pi / 2^encoder_bits``
  [rad per count] (:func:`encoder_step`, :func:`quantize`; the same step in metres for a
  prismatic joint); no ``encoder_bits``: the exact position;
* the velocity is either a sensor's, the joint's velocity plus Gaussian noise of standard
  deviation ``velocity_noise`` [rad/s] (white, one draw per joint and tick, from
  ``numpy.random.default_rng(seed)``: the same seed gives the same run), or
  ``velocity = "difference"``: (q_k - q_(k-1)) / dt of the quantised positions, with no
  velocity sensor;
* ``delay_ticks``: control ticks between a torque's computation and its application
  (computation and bus time), zero torque until the first computed one arrives.

:class:`~uwrctl_pin.control.sampled.SampledController` (a controller run at its own period)
quantises with the same :func:`quantize`. The compiled engine runs the same kernels
(:func:`sense`, :func:`delay_push`).
"""

from __future__ import annotations

import dataclasses
import math
from enum import StrEnum
from typing import Any

import numpy as np

from .._arrays import is_real
from .._kernels import jit
from ..exceptions import ParameterError

__all__ = ["SensorModel", "VelocitySource", "encoder_step", "quantize", "sense", "delay_push",
           "VELOCITY_SENSOR", "VELOCITY_DIFFERENCE"]

#: Velocity sources, as the kernels read them.
VELOCITY_SENSOR, VELOCITY_DIFFERENCE = 0, 1


class VelocitySource(StrEnum):
    """Where the controller's velocity comes from before any estimator."""

    SENSOR = "sensor"  # the joint's velocity plus the sensor's noise
    DIFFERENCE = "difference"  # finite differences of the quantised positions


def encoder_step(bits: int) -> float:
    """The angle of one count of a ``bits``-bit encoder per revolution, 2 pi / 2^bits [rad]."""
    if not (isinstance(bits, int | np.integer) and not isinstance(bits, bool)
            and 1 <= bits <= 64):
        raise ParameterError(f"bits must be an integer in [1, 64], got {bits!r}")
    return 2.0 * math.pi / 2.0 ** int(bits)


@jit
def quantize(x, step):
    """``x`` rounded to the nearest multiple of ``step`` (``step`` 0: ``x`` itself)."""
    if step > 0.0:
        return step * math.floor(x / step + 0.5)
    return x


@jit
def sense(q, v, noise, step, source, dt, q_prev, q_out, v_out):
    """One tick's measurement of the joints into (q_out, v_out).

    ``q_out`` is q quantised to ``step``; ``v_out`` is v plus ``noise`` (this tick's row of
    the seeded table) for VELOCITY_SENSOR, or (q_out - q_prev) / dt for
    VELOCITY_DIFFERENCE; ``q_prev`` then holds q_out for the next tick.
    """
    for i in range(q.shape[0]):
        measured = quantize(q[i], step)
        if source == VELOCITY_DIFFERENCE:
            v_out[i] = (measured - q_prev[i]) / dt
        else:
            v_out[i] = v[i] + noise[i]
        q_prev[i] = measured
        q_out[i] = measured


@jit
def delay_push(buffer, head, tau_in, tau_out):
    """A delay line of ``buffer.shape[0]`` ticks: tau_out = the torque pushed that long ago.

    ``buffer`` (d, p) holds the last d torques (zeros at the start), ``head[0]`` the slot of
    the oldest; d = 0 passes ``tau_in`` through.
    """
    d = buffer.shape[0]
    if d == 0:
        for i in range(tau_in.shape[0]):
            tau_out[i] = tau_in[i]
        return
    slot = head[0]
    for i in range(tau_in.shape[0]):
        tau_out[i] = buffer[slot, i]
        buffer[slot, i] = tau_in[i]
    head[0] = (slot + 1) % d


def _count(name: str, value: object, low: int, high: int | None = None) -> int:
    if not (isinstance(value, int | np.integer) and not isinstance(value, bool)
            and value >= low and (high is None or value <= high)):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ParameterError(f"{name} must be an integer {span}, got {value!r}")
    return int(value)


@dataclasses.dataclass(frozen=True)
class SensorModel:
    """The joints' sensors of a run (the ``[sensors]`` section).

    Attributes:
        encoder_bits: Counts per revolution 2^bits (1 to 64); None: exact positions.
        velocity_noise: Standard deviation of the velocity sensor's noise [rad/s] (>= 0).
        velocity: ``"sensor"`` (default) or ``"difference"`` (no velocity sensor: the
            velocity is the finite difference of the quantised positions; then
            ``velocity_noise`` must be 0).
        delay_ticks: Control ticks between computing a torque and applying it (>= 0).
        seed: Seed of the noise (an integer >= 0).

    Raises:
        ParameterError: A bad value, named with it.
    """

    encoder_bits: int | None = None
    velocity_noise: float = 0.0
    velocity: str = VelocitySource.SENSOR
    delay_ticks: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.encoder_bits is not None:
            object.__setattr__(self, "encoder_bits",
                               _count("encoder_bits", self.encoder_bits, 1, 64))
        noise = float(self.velocity_noise) if is_real(self.velocity_noise) else math.nan
        if not (math.isfinite(noise) and noise >= 0.0):
            raise ParameterError(f"velocity_noise must be a finite number >= 0 [rad/s], got "
                                 f"{self.velocity_noise!r}")
        object.__setattr__(self, "velocity_noise", noise)
        if not isinstance(self.velocity, str) or self.velocity not in list(VelocitySource):
            raise ParameterError(f"velocity must be one of "
                                 f"{', '.join(VelocitySource)}, got {self.velocity!r}")
        object.__setattr__(self, "velocity", VelocitySource(self.velocity))
        if self.velocity is VelocitySource.DIFFERENCE and noise > 0.0:
            raise ParameterError("velocity = \"difference\" has no velocity sensor: "
                                 f"velocity_noise must be 0, got {noise!r}")
        object.__setattr__(self, "delay_ticks", _count("delay_ticks", self.delay_ticks, 0,
                                                       1000))
        object.__setattr__(self, "seed", _count("seed", self.seed, 0))

    @property
    def quantization(self) -> float:
        """One encoder count [rad] (0: exact positions)."""
        return 0.0 if self.encoder_bits is None else encoder_step(self.encoder_bits)

    @property
    def source(self) -> int:
        """The velocity source as the kernels read it (VELOCITY_*)."""
        return VELOCITY_DIFFERENCE if self.velocity is VelocitySource.DIFFERENCE \
            else VELOCITY_SENSOR

    @property
    def measures_velocity(self) -> bool:
        """Whether a velocity sensor reports (an estimator may fuse it)."""
        return self.velocity is VelocitySource.SENSOR

    @property
    def position_std(self) -> float:
        """Standard deviation of the quantisation error, step / sqrt(12) [rad]."""
        return self.quantization / math.sqrt(12.0)

    @property
    def ideal(self) -> bool:
        """Exact positions and velocities, no delay: the controller sees the plant's state."""
        return (self.encoder_bits is None and self.velocity_noise == 0.0
                and self.velocity is VelocitySource.SENSOR and self.delay_ticks == 0)

    def noise_table(self, steps: int, p: int) -> np.ndarray:
        """The run's velocity noise, (steps, p): row k is tick k's (zeros without noise)."""
        if self.velocity_noise == 0.0 or self.velocity is VelocitySource.DIFFERENCE:
            return np.zeros((max(steps, 1), p))
        rng = np.random.default_rng(self.seed)
        return rng.normal(0.0, self.velocity_noise, (max(steps, 1), p))

    def to_table(self) -> dict[str, Any]:
        """The ``[sensors]`` table (round trip)."""
        table: dict[str, Any] = {}
        if self.encoder_bits is not None:
            table["encoder_bits"] = self.encoder_bits
        table.update(velocity_noise=self.velocity_noise, velocity=str(self.velocity),
                     delay_ticks=self.delay_ticks, seed=self.seed)
        return table

    def describe(self) -> dict[str, Any]:
        """JSON-ready description (with the step in rad)."""
        return {**self.to_table(), "quantization": self.quantization}
