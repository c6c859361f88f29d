"""State estimators between the sensors and a controller (the ``[estimator]`` section).

The controller of a run with sensors (:class:`~uwrctl_pin.control.sensors.SensorModel`) is
handed an estimate of (q, qd) instead of the plant's exact state. An :class:`Estimator`
turns each tick's measurement, the encoder's quantised q and the velocity sensor's noisy
qd (or the finite difference of q), into that estimate:

* :class:`PassThrough` (``kind = "none"``): the measurement itself;
* :class:`LevantDifferentiator` (``kind = "levant"``): Levant's second-order robust exact
  differentiator on the encoder's q (A. Levant, "Higher-order sliding modes,
  differentiation and output-feedback control", Int. J. Control 76 (2003) 924-941): exact
  for |q'''| <= L without noise, and with a noise of magnitude eps its velocity error is of
  the order L^(1/3) eps^(2/3) (with a sampling period tau and no noise, L tau^2). L is a
  bound on the joints' jerk, which the leg and its actuators set
  (:func:`lipschitz_bound`);
* :class:`KalmanVelocity` (``kind = "kalman"``): a steady-state Kalman filter per joint
  on x = (q, qd, d) with q'' = u + d, d a random walk of spectral density ``jerk^2``
  (rad^2/s^5 per Hz), measuring q (the quantisation error, variance step^2 / 12) and, when
  a velocity sensor reports, qd (variance ``velocity_noise^2``). With ``model = "none"`` u
  = 0: the constant-acceleration filter. With ``model = "torque"`` (default) u is the
  acceleration the nominal model gives for the torque the actuators deliver,
  M(q_hat)^-1 (tau - C qd_hat - g), so d carries only what the controller's model does not
  know (faults, water, the disturbance) and the filter lags the motion the controller
  commands not at all. Its gain is the Riccati equation's steady state
  (:func:`steady_state_kalman`).

Each estimator is bound to a run by :meth:`Estimator.start` (the sensors, the control
period and the first measurement), then :meth:`Estimator.update` once per tick. The
arithmetic is :mod:`uwrctl_pin.control.estimator_kernels`, which the compiled engine runs.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import is_real
from ..exceptions import ParameterError
from ..legs.leg import Leg
from . import estimator_kernels as k
from .sensors import SensorModel

__all__ = ["Estimator", "PassThrough", "LevantDifferentiator", "KalmanVelocity",
           "EstimatorModel", "ESTIMATORS", "make_estimator", "steady_state_kalman",
           "constant_acceleration_model", "lipschitz_bound", "LEVANT_LAMBDAS",
           "POSITION_FLOOR", "VELOCITY_FLOOR"]

#: Levant's (2003) parameters of the second-order differentiator: lambda_0 (of z2),
#: lambda_1 (z1), lambda_2 (z0).
LEVANT_LAMBDAS = (1.1, 1.5, 2.0)
#: The Kalman filter's smallest measurement noise [rad] and [rad/s]: exact sensors are
#: modelled as this precise (the Riccati equation needs a positive R).
POSITION_FLOOR, VELOCITY_FLOOR = 1e-7, 1e-6


class EstimatorModel(StrEnum):
    """What a Kalman filter's prediction assumes of the joints' acceleration."""

    TORQUE = "torque"  # the nominal model's acceleration under the delivered torque
    NONE = "none"  # none: the constant-acceleration filter


def _positive(name: str, value: object) -> float:
    number = float(value) if is_real(value) else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(number) and number > 0.0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return number


class Estimator:
    """The state a controller is given, estimated from the sensors' measurement.

    The base of the kinds below (its subclasses set ``name`` and ``kind``, the kernel's).

    Attributes:
        name: ``none``, ``levant`` or ``kalman``.
        uses_model: Whether :meth:`feed` wants the nominal model's acceleration.
    """

    name: ClassVar[str] = "estimator"
    kind: ClassVar[int] = k.KIND_NONE
    uses_model: bool = False

    def __init__(self) -> None:
        self.params = np.zeros(len(k.EstimatorSlots))
        self.state = np.zeros((len(k.EstimatorRow), 0))
        self._out = (np.zeros(0), np.zeros(0))

    def _gains(self, sensors: SensorModel, dt: float) -> dict[str, float]:
        """The slots this kind fills from the sensors and the period."""
        return {}

    def _per_joint(self, p: int) -> None:
        """Fill the state's per-joint constants (Levant's L)."""

    def start(self, sensors: SensorModel, dt: float, q_m: ArrayLike,
              v_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Bind to a run and return the estimate at its first measurement.

        Args:
            sensors: The run's sensors (their noise sets a Kalman filter's gain).
            dt: The control period [s] (> 0).
            q_m, v_m: The first measurement (length p).
        """
        if not isinstance(sensors, SensorModel):
            raise ParameterError(f"sensors must be a SensorModel, got "
                                 f"{type(sensors).__name__}")
        dt = _positive("dt", dt)
        q_m = np.asarray(q_m, dtype=float).reshape(-1)
        v_m = np.asarray(v_m, dtype=float).reshape(-1)
        p = q_m.shape[0]
        self.params = np.zeros(len(k.EstimatorSlots))
        self.params[k.EstimatorSlots.kind] = float(self.kind)
        self.params[k.EstimatorSlots.dt] = dt
        self.params[k.EstimatorSlots.measures_velocity] = float(sensors.measures_velocity)
        for name, value in self._gains(sensors, dt).items():
            self.params[k.EstimatorSlots[name]] = value
        self.state = np.zeros((len(k.EstimatorRow), p))
        self._per_joint(p)
        self._out = (np.zeros(p), np.zeros(p))
        return self.update(q_m, v_m)

    def update(self, q_m: np.ndarray, v_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """This tick's estimate (q_hat, qd_hat) from this tick's measurement (views, reused)."""
        q_out, v_out = self._out
        k.estimate(self.params, self.state, np.asarray(q_m, dtype=float),
                   np.asarray(v_m, dtype=float), q_out, v_out)
        return q_out, v_out

    def feed(self, M: np.ndarray, bias: np.ndarray, tau: np.ndarray) -> None:
        """The coming tick's model input from M, C qd + g (at the estimate) and the torque."""
        if not self.uses_model:
            return
        p = bias.shape[0]
        k.model_input(self.params, self.state, 0, np.asarray(M, dtype=float),
                      np.asarray(bias, dtype=float), np.asarray(tau, dtype=float),
                      np.zeros((p, p)), np.zeros((2, p)))

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(params, state): the live arrays the compiled engine advances in place."""
        return self.params, self.state

    def to_table(self) -> dict[str, Any]:
        """The ``[estimator]`` table."""
        return {"kind": self.name}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description."""
        return self.to_table()

    def __repr__(self) -> str:
        options = ", ".join(f"{key}={value!r}" for key, value in self.to_table().items()
                            if key != "kind")
        return f"{type(self).__name__}({options})"


class PassThrough(Estimator):
    """No estimator: the controller is given the measurement itself."""

    name: ClassVar[str] = "none"
    kind: ClassVar[int] = k.KIND_NONE


class LevantDifferentiator(Estimator):
    """Levant's second-order robust exact differentiator on each joint's encoder position.

    Args:
        lipschitz: L [rad/s^3], a bound on |q'''| (one number, or one per joint): the
            differentiator is exact for signals within it and its noise error grows like
            L^(1/3). :func:`lipschitz_bound` derives one from the leg and its actuators.
        lambdas: (lambda_0, lambda_1, lambda_2), default Levant's (1.1, 1.5, 2).
    """

    name: ClassVar[str] = "levant"
    kind: ClassVar[int] = k.KIND_LEVANT

    def __init__(self, lipschitz: float | ArrayLike,
                 lambdas: tuple[float, float, float] = LEVANT_LAMBDAS) -> None:
        super().__init__()
        values = np.atleast_1d(np.asarray(lipschitz, dtype=object))
        if values.ndim != 1 or values.size == 0:
            raise ParameterError(f"lipschitz must be a number or one per joint, got "
                                 f"{lipschitz!r:.60}")
        self.lipschitz = np.array([_positive("lipschitz", x) for x in values])
        if not (isinstance(lambdas, tuple | list) and len(lambdas) == 3):
            raise ParameterError(f"lambdas must be 3 numbers (lambda_0, lambda_1, lambda_2), "
                                 f"got {lambdas!r}")
        self.lambdas = tuple(_positive(f"lambdas[{i}]", x) for i, x in enumerate(lambdas))

    def _gains(self, sensors: SensorModel, dt: float) -> dict[str, float]:
        return {"lam0": self.lambdas[0], "lam1": self.lambdas[1], "lam2": self.lambdas[2]}

    def _per_joint(self, p: int) -> None:
        if self.lipschitz.size not in (1, p):
            raise ParameterError(f"lipschitz has {self.lipschitz.size} values for {p} joints")
        self.state[k.EstimatorRow.LIP] = np.broadcast_to(self.lipschitz, (p,))

    def to_table(self) -> dict[str, Any]:
        """The ``[estimator]`` table."""
        value = float(self.lipschitz[0]) if self.lipschitz.size == 1 \
            else self.lipschitz.tolist()
        return {"kind": self.name, "lipschitz": value}


def constant_acceleration_model(dt: float, jerk: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) of x = (q, qd, d) over dt, d a random walk of spectral density jerk^2.

    F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]] and Q its exact discretisation,
    jerk^2 [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2], [dt^3/6, dt^2/2, dt]].
    """
    F = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    Q = jerk**2 * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6],
                            [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                            [dt**3 / 6, dt**2 / 2, dt]])
    return F, Q


def steady_state_kalman(F: np.ndarray, H: np.ndarray, Q: np.ndarray, R: np.ndarray,
                        iterations: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The steady-state Kalman gain K, prior and posterior covariances of (F, H, Q, R).

    The prior covariance P solves the discrete algebraic Riccati equation
    P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T + Q, found by the structure-preserving
    doubling algorithm (quadratic convergence; no SciPy needed); K = P H^T (H P H^T +
    R)^-1 and the posterior covariance (I - K H) P.

    Raises:
        ParameterError: The iteration did not converge (an undetectable model).
    """
    A = F.T.copy()
    G = H.T @ np.linalg.solve(R, H)
    X = Q.copy()
    n = F.shape[0]
    for _ in range(iterations):
        W = np.eye(n) + G @ X
        A_w = A @ np.linalg.inv(W)
        X_next = X + A.T @ X @ np.linalg.solve(W, A)
        G = G + A_w @ G @ A.T
        A = A_w @ A
        done = np.max(np.abs(X_next - X)) <= 1e-14 * max(1.0, float(np.max(np.abs(X_next))))
        X = X_next
        if done:
            break
    else:
        raise ParameterError("the Kalman filter's Riccati equation did not converge")
    P = 0.5 * (X + X.T)
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    post = (np.eye(n) - K @ H) @ P
    return K, P, 0.5 * (post + post.T)


class KalmanVelocity(Estimator):
    """A steady-state Kalman filter of (q, qd, d) per joint on the encoder and velocity sensor.

    Args:
        jerk: Spectral density of d's rate [rad/s^3 per sqrt(Hz)] (> 0): how fast the
            unknown acceleration is allowed to change. Smaller filters more and lags d
            more (docs/hardware-legs.md has the measured trade; default 0.5).
        model: ``"torque"`` (default): q'' = M^-1 (tau - C qd - g) + d, the nominal model
            under the delivered torque (:meth:`feed`); ``"none"``: q'' = d.
        position_noise, velocity_noise: The measurement noise [rad], [rad/s] the filter
            assumes; default the sensors' (the quantisation's step / sqrt(12), the
            velocity sensor's noise), floored at :data:`POSITION_FLOOR`,
            :data:`VELOCITY_FLOOR`.
    """

    name: ClassVar[str] = "kalman"
    kind: ClassVar[int] = k.KIND_KALMAN

    def __init__(self, jerk: float = 0.5, model: str = EstimatorModel.TORQUE,
                 position_noise: float | None = None,
                 velocity_noise: float | None = None) -> None:
        super().__init__()
        self.jerk = _positive("jerk", jerk)
        if not isinstance(model, str) or model not in list(EstimatorModel):
            raise ParameterError(f"model must be one of {', '.join(EstimatorModel)}, got "
                                 f"{model!r}")
        self.model = EstimatorModel(model)
        self.uses_model = self.model is EstimatorModel.TORQUE
        self.position_noise = None if position_noise is None \
            else _positive("position_noise", position_noise)
        self.velocity_noise = None if velocity_noise is None \
            else _positive("velocity_noise", velocity_noise)
        self.covariance: np.ndarray | None = None

    def matrices(self, sensors: SensorModel, dt: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(F, H, Q, R) of the filter on these sensors at this period."""
        F, Q = constant_acceleration_model(dt, self.jerk)
        sq = self.position_noise if self.position_noise is not None \
            else max(sensors.position_std, POSITION_FLOOR)
        if sensors.measures_velocity:
            sv = self.velocity_noise if self.velocity_noise is not None \
                else max(sensors.velocity_noise, VELOCITY_FLOOR)
            H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
            R = np.diag([sq * sq, sv * sv])
        else:
            H = np.array([[1.0, 0.0, 0.0]])
            R = np.array([[sq * sq]])
        return F, H, Q, R

    def _gains(self, sensors: SensorModel, dt: float) -> dict[str, float]:
        F, H, Q, R = self.matrices(sensors, dt)
        K, _, post = steady_state_kalman(F, H, Q, R)
        self.covariance = post
        gains = {"model": float(self.uses_model)}
        for row in range(3):
            for col in range(2):
                gains[f"k{row}{col}"] = float(K[row, col]) if col < K.shape[1] else 0.0
        return gains

    def to_table(self) -> dict[str, Any]:
        """The ``[estimator]`` table."""
        table: dict[str, Any] = {"kind": self.name, "jerk": self.jerk, "model": str(self.model)}
        if self.position_noise is not None:
            table["position_noise"] = self.position_noise
        if self.velocity_noise is not None:
            table["velocity_noise"] = self.velocity_noise
        return table


#: Estimator kind -> class.
ESTIMATORS: dict[str, type[Estimator]] = {"none": PassThrough, "levant": LevantDifferentiator,
                                          "kalman": KalmanVelocity}


def make_estimator(kind: str, **options: Any) -> Estimator:
    """An estimator by kind (``none``, ``levant``, ``kalman``); an unknown option is named."""
    if not isinstance(kind, str) or kind not in ESTIMATORS:
        raise ParameterError(f"estimator kind must be one of {', '.join(ESTIMATORS)}, got "
                             f"{kind!r}")
    try:
        return ESTIMATORS[kind](**options)
    except TypeError as exc:
        raise ParameterError(f"estimator '{kind}': {exc}") from None


def lipschitz_bound(leg: Leg, torque_rate: float | ArrayLike, samples: int = 2048
                    ) -> np.ndarray:
    """L_i = sum_j max_q |M^-1(q)_ij| rate_j: a bound on the jerk |q_i'''| [rad/s^3].

    q'' = M^-1 (tau - b), so q''' = M^-1 tau' + (d M^-1/dt) (tau - b) - M^-1 b'. The first
    term, bounded by the largest torque rate the actuators can produce (their rate limit,
    or 2 pi f times twice the effort limit for a first-order lag of bandwidth f), is the
    one a sliding-mode law drives; the others are of the order of the motion's own jerk
    and are left out. max_q |M^-1(q)_ij| is taken over ``samples`` configurations drawn
    uniformly (seed 0) within the joint limits (+-pi where a joint has none).

    Args:
        leg: The controller's leg.
        torque_rate: The largest |tau_j'| [N m/s], one number or one per joint (finite,
            > 0).
        samples: Configurations sampled (>= 1).
    """
    rate = np.broadcast_to(np.asarray(torque_rate, dtype=float), (leg.p,))
    if not np.all(np.isfinite(rate) & (rate > 0.0)):
        raise ParameterError(f"torque_rate must be finite numbers > 0 [N m/s], got "
                             f"{torque_rate!r}")
    if not (isinstance(samples, int) and not isinstance(samples, bool) and samples >= 1):
        raise ParameterError(f"samples must be an integer >= 1, got {samples!r}")
    low = np.where(np.isfinite(leg.lower), leg.lower, -math.pi)
    high = np.where(np.isfinite(leg.upper), leg.upper, math.pi)
    rng = np.random.default_rng(0)
    norms = np.zeros((leg.p, leg.p))
    for q in rng.uniform(low, high, (samples, leg.p)):
        norms = np.maximum(norms, np.abs(np.linalg.inv(leg.mass_matrix(q))))
    return norms @ rate
