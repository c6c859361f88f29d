"""An IMU on a walking robot's body: what the body layer reads of the floating base.

The body layer (:class:`~uwrctl_pin.locomotion.body_control.BodyController`) reads the
body's pose and twist. On hardware they come from an IMU and a state estimator; this model
gives the body layer, in place of the plant's exact floating base:

* **orientation**: the true one rotated by a small random rotation, R_meas = R exp([n]x)
  with n ~ N(0, ``orientation_noise``^2 I) [rad] per axis (the body frame), white: an
  attitude filter's error, drawn anew at every tick;
* **angular velocity** (body frame): w + b + n_w, n_w ~ N(0, ``gyro_noise``^2 I) [rad/s]
  white, and b a constant gyro bias drawn once per run, b ~ N(0, ``gyro_bias``^2 I) [rad/s]
  per axis (a turn-on bias the attitude filter does not remove);
* **linear velocity** (body frame): v + n_v, n_v ~ N(0, ``velocity_noise``^2 I) [m/s]
  white (the error of a velocity estimate, e.g. a DVL or leg odometry);
* the body's **position** is given exact (position estimation is out of this model's
  scope: the body layer's position error is the plan's against the true pose).

All draws come from ``numpy.random.default_rng([seed, 1])``: the same seed gives the
same run, and the joints' sensor noise (``default_rng(seed)``) is a separate stream. The
noise is tabulated per control tick (row n is tick n's), so the Python loop and the
compiled one read the same numbers whichever ticks the body layer solves on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import ParameterError

__all__ = ["ImuModel", "BodyReading", "IMU_KEYS"]

#: The ``[sensors]`` keys of the IMU (a robot walk's): key -> ImuModel field.
IMU_KEYS = {"imu_gyro_noise": "gyro_noise", "imu_gyro_bias": "gyro_bias",
            "imu_orientation_noise": "orientation_noise",
            "imu_velocity_noise": "velocity_noise"}


def _std(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or value < 0:
        raise ParameterError(f"IMU: {name} must be a finite number >= 0, got {value!r:.40}")
    return float(value)


@dataclass(frozen=True)
class ImuModel:
    """The body's IMU (the module docstring). All zero: the exact floating base.

    Attributes:
        gyro_noise: Std of the angular velocity's white noise [rad/s].
        gyro_bias: Std of the constant gyro bias drawn per run, per axis [rad/s].
        orientation_noise: Std of the orientation's white error, per axis [rad].
        velocity_noise: Std of the linear velocity's white noise [m/s].
        seed: The draws' seed (an integer >= 0).
    """

    gyro_noise: float = 0.0
    gyro_bias: float = 0.0
    orientation_noise: float = 0.0
    velocity_noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("gyro_noise", "gyro_bias", "orientation_noise", "velocity_noise"):
            object.__setattr__(self, name, _std(name, getattr(self, name)))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"IMU: seed must be an integer >= 0, got {self.seed!r:.40}")

    @property
    def exact(self) -> bool:
        """No noise and no bias."""
        return not (self.gyro_noise or self.gyro_bias or self.orientation_noise
                    or self.velocity_noise)

    def tables(self, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """(noise (steps, 9): orientation, gyro, velocity of each tick; bias (3,))."""
        rng = np.random.default_rng([self.seed, 1])
        bias = rng.normal(0.0, 1.0, 3) * self.gyro_bias
        unit = rng.normal(0.0, 1.0, (max(steps, 1), 9))
        scale = np.repeat([self.orientation_noise, self.gyro_noise, self.velocity_noise], 3)
        return unit * scale, bias

    def to_table(self) -> dict[str, Any]:
        """The ``[sensors]`` keys (those not zero)."""
        return {key: getattr(self, name) for key, name in IMU_KEYS.items()
                if getattr(self, name)}

    def describe(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"gyro_noise": self.gyro_noise, "gyro_bias": self.gyro_bias,
                "orientation_noise": self.orientation_noise,
                "velocity_noise": self.velocity_noise, "seed": self.seed}


class BodyReading:
    """What the body layer is given each tick: the IMU's base and the joints' estimate.

    Args:
        imu: The IMU (None: the exact floating base).
        steps: Ticks of the run.
        joints: The joints' estimate the body layer reads, (2, nj) rows q, v (the
            :class:`~uwrctl_pin.sim.hardware.LoopHardware`'s ``sensed``, read live), or
            None (the plant's joints). The caller reads it before the tick's sensing: the
            estimate of the tick before (tick 0: the first measurement's).
    """

    def __init__(self, imu: ImuModel | None, steps: int, joints: np.ndarray | None) -> None:
        self.imu = imu
        self.joints = joints
        if imu is not None:
            self.noise, self.bias = imu.tables(steps)
        self.q = np.zeros(0)
        self.v = np.zeros(0)

    def read(self, n: int, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (q, v) of tick n given to the body layer, from the plant's (q, v)."""
        if self.q.shape != q.shape:
            self.q, self.v = np.empty_like(q), np.empty_like(v)
        qo, vo = self.q, self.v
        qo[:] = q
        vo[:] = v
        if self.joints is not None:
            nj = self.joints.shape[1]
            qo[7:7 + nj] = self.joints[0]
            vo[6:6 + nj] = self.joints[1]
        if self.imu is not None:
            row = self.noise[n]
            if self.imu.orientation_noise:
                quat = pin.Quaternion(q[6], q[3], q[4], q[5])
                turned = quat.toRotationMatrix() @ pin.exp3(row[0:3])
                out = pin.Quaternion(turned)
                out.normalize()
                qo[3:7] = out.coeffs()  # x, y, z, w
            vo[3:6] += self.bias + row[3:6]
            vo[0:3] += row[6:9]
        return qo, vo
