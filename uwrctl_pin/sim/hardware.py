"""What stands between a leg's controller and its plant: sensors, estimator, delay, drives.

:func:`~uwrctl_pin.sim.simulator.simulate` with ``sensors``, ``estimator`` or ``actuators``
runs each tick k as hardware would (docs/hardware-legs.md):

1. the sensors measure the plant's actuated joints (:func:`~uwrctl_pin.control.sensors.sense`:
   the encoder's quantised q, the velocity sensor's noisy qd or the finite difference);
2. the estimator turns the measurement into the (q, qd) the controller is given
   (:mod:`uwrctl_pin.control.estimators`);
3. the controller computes tau_c on that estimate (its model terms too);
4. the delay line holds tau_c for ``delay_ticks`` ticks
   (:func:`~uwrctl_pin.control.sensors.delay_push`);
5. the drives deliver it through their lag, rate limit and saturation
   (:func:`~uwrctl_pin.sim.actuators.actuate`); a model-based estimator is fed the
   nominal acceleration under that delivered torque for its next prediction;
6. the faults (2) and the disturbance act on the delivered torque, and the plant steps.

The log keeps the plant's true state (so the envelope is judged on the real error), the
controller's command as ``tau`` and what reaches the joint as ``tau_applied``.
:class:`LoopHardware` is the one implementation of steps 1, 2, 4 and 5: the Python loop
calls its methods, the compiled engine its arrays with the same kernels. A run without
sensors, estimator and actuators has none (its ticks are those of before, bit for bit).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control.estimators import Estimator, PassThrough
from ..control.sensors import SensorModel, delay_push, quantize, sense
from ..exceptions import ParameterError
from .actuators import ActuatorModel, actuate

__all__ = ["LoopHardware", "HardwareSlots"]

#: Slots of LoopHardware.params (what the compiled ticks read): the encoder's step, the
#: velocity source, the lag's factor, the rate limit's step, whether the drives saturate,
#: whether there are drives at all, whether the estimator takes the model input.
HardwareSlots = ("step", "source", "alpha", "rate_step", "saturate", "drives", "model")


class LoopHardware:
    """The sensors, estimator, delay line and drives of one run (see the module).

    Args:
        sensors: The sensors (None: exact, no delay).
        estimator: The estimator (None: :class:`~uwrctl_pin.control.estimators.PassThrough`).
        actuators: The drives (None: the command is delivered as is).
        p: Joints.
        dt: Control period [s].
        steps: Ticks of the run (the noise table's rows).
        effort: The joints' effort limits [N m] (the drives' saturation).
    """

    def __init__(self, sensors: SensorModel | None, estimator: Estimator | None,
                 actuators: ActuatorModel | None, *, p: int, dt: float, steps: int,
                 effort: np.ndarray) -> None:
        if sensors is not None and not isinstance(sensors, SensorModel):
            raise ParameterError(f"sensors must be a SensorModel (uwrctl_pin.control.sensors), "
                                 f"got {type(sensors).__name__}")
        if estimator is not None and not isinstance(estimator, Estimator):
            raise ParameterError(f"estimator must be an Estimator (e.g. KalmanVelocity()), got "
                                 f"{type(estimator).__name__}")
        if actuators is not None and not isinstance(actuators, ActuatorModel):
            raise ParameterError(f"actuators must be an ActuatorModel "
                                 f"(uwrctl_pin.sim.actuators), got {type(actuators).__name__}")
        self.sensors = sensors if sensors is not None else SensorModel()
        self.estimator = estimator if estimator is not None else PassThrough()
        self.actuators = actuators
        self.dt = float(dt)
        self.effort = np.asarray(effort, dtype=float).copy()
        self.noise = self.sensors.noise_table(steps, p)
        self.q_prev = np.zeros(p)
        self.raw = np.zeros((2, p))  # this tick's measurement (q, qd)
        self.sensed = np.zeros((2, p))  # what the controller is given (the estimate)
        self.delay = np.zeros((self.sensors.delay_ticks, p))
        self.head = np.zeros(1, dtype=np.int64)
        self.command = np.zeros(p)  # the command leaving the delay line
        self.delivered = np.zeros(p)  # the drives' torque (their state)
        drives = actuators is not None
        values = {"step": self.sensors.quantization, "source": float(self.sensors.source),
                  "alpha": actuators.alpha(dt) if drives else 0.0,  # type: ignore[union-attr]
                  "rate_step": actuators.rate_step(dt) if drives else 0.0,  # type: ignore
                  "saturate": float(bool(drives and actuators.saturate)),  # type: ignore
                  "drives": float(drives), "model": float(self.estimator.uses_model)}
        self.params = np.array([values[name] for name in HardwareSlots])
        self.scratch = np.zeros((p, p))
        self.rhs = np.zeros((2, p))
        #: The delivered torque of every tick (the drives' output, before the faults).
        self.log = np.full((max(steps, 1), p), np.nan)

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tick 0's measurement and estimate (the controller's reset and first tick use it)."""
        step = self.sensors.quantization
        for i in range(q0.shape[0]):
            self.q_prev[i] = quantize(float(q0[i]), step)  # the first difference is 0
        self.delay.fill(0.0)
        self.head[0] = 0
        self.command.fill(0.0)
        self.delivered.fill(0.0)
        sense(q0, v0, self.noise[0], step, self.sensors.source, self.dt, self.q_prev,
              self.raw[0], self.raw[1])
        q_hat, v_hat = self.estimator.start(self.sensors, self.dt, self.raw[0], self.raw[1])
        self.sensed[0], self.sensed[1] = q_hat, v_hat
        # the estimator's own output arrays become the ones the compiled ticks write
        return self.sensed[0], self.sensed[1]

    def sense(self, n: int, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tick n's (n >= 1) measurement and estimate: what the controller is given."""
        sense(q, v, self.noise[n], self.sensors.quantization, self.sensors.source, self.dt,
              self.q_prev, self.raw[0], self.raw[1])
        q_hat, v_hat = self.estimator.update(self.raw[0], self.raw[1])
        self.sensed[0], self.sensed[1] = q_hat, v_hat
        return self.sensed[0], self.sensed[1]

    def deliver(self, n: int, tau_c: np.ndarray) -> tuple[np.ndarray, bool]:
        """The torque the drives deliver over tick n, and whether they clipped it."""
        delay_push(self.delay, self.head, np.asarray(tau_c, dtype=float), self.command)
        clipped = False
        if self.actuators is None:
            self.delivered[:] = self.command
        else:
            clipped = bool(actuate(self.command, self.delivered, self.params[2],
                                   self.params[3], self.effort, bool(self.params[4])))
        self.log[n] = self.delivered
        return self.delivered, clipped

    def feed(self, M: np.ndarray, bias: np.ndarray) -> None:
        """A model-based estimator's next input, from the model at this tick's estimate."""
        self.estimator.feed(M, bias, self.delivered)

    @property
    def uses_model(self) -> bool:
        """Whether :meth:`feed` is wanted each tick."""
        return self.estimator.uses_model

    def kernel_arrays(self) -> tuple[Any, ...]:
        """The arrays the compiled ticks advance (see engine_kernels.run_ticks)."""
        est_params, est_state = self.estimator.kernel_arrays()
        return (self.params, self.noise, self.q_prev, self.raw, self.sensed, est_params,
                est_state, self.delay, self.head, self.command, self.delivered, self.effort,
                self.scratch, self.rhs, self.log)

    def describe(self) -> dict[str, Any]:
        """JSON-ready description of the run's sensors, estimator and drives."""
        return {"sensors": self.sensors.describe(), "estimator": self.estimator.describe(),
                "actuators": None if self.actuators is None else self.actuators.describe()}
