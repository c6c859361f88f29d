"""The ``[sensors]``, ``[estimator]`` and ``[actuators]`` sections: a leg's hardware.

```toml
[sensors]                 # what the controller measures (control/sensors.py)
encoder_bits = 16         # counts per revolution 2^16 (absent: exact positions)
velocity_noise = 0.01     # rad/s, std of the velocity sensor's white noise
velocity = "sensor"       # or "difference": (q_k - q_(k-1)) / dt of the counts
delay_ticks = 1           # ticks between computing a torque and applying it
seed = 0

[estimator]               # what the controller is given (control/estimators.py)
kind = "kalman"           # "none" (the measurement), "levant", "kalman"
jerk = 0.5                # kalman: spectral density of the unknown acceleration's rate
model = "torque"          # kalman: predict with the nominal model ("none": const. accel.)
# lipschitz = "leg"       # levant: L [rad/s^3], a number, one per joint, or "leg"

[actuators]               # the drives (sim/actuators.py)
bandwidth_hz = 50.0       # first-order lag of the delivered torque
rate_limit = 20000.0      # N m/s (absent: none)
saturate = true           # the URDF's effort limits
```

Each acts on any plant (Pinocchio, MuJoCo) and in the compiled engine
(:mod:`uwrctl_pin.sim.hardware`); a scenario without them runs as before. ``lipschitz =
"leg"`` (the default of ``kind = "levant"``) is :func:`~uwrctl_pin.control.estimators.
lipschitz_bound` of the leg under the ``[actuators]`` section's largest torque rate.
"""

from __future__ import annotations

import dataclasses
import numbers
from typing import Any, cast

import numpy as np

from ...control.estimators import (
    ESTIMATORS,
    Estimator,
    EstimatorModel,
    KalmanVelocity,
    LevantDifferentiator,
    PassThrough,
    lipschitz_bound,
)
from ...control.sensors import SensorModel, VelocitySource
from ...exceptions import ParameterError, ScenarioError
from ...legs.leg import Leg
from ...sim.actuators import ActuatorModel
from ..tables import check_keys
from ..world import WorldSpec

__all__ = ["SensorsSpec", "EstimatorSpec", "ActuatorsSpec", "leg_lipschitz", "parse_sensors",
           "parse_estimator", "parse_actuators", "SENSOR_KEYS", "ESTIMATOR_KEYS",
           "ACTUATOR_KEYS"]

SENSOR_KEYS = {"encoder_bits", "velocity_noise", "velocity", "delay_ticks", "seed"}
#: Keys of [estimator] by the kind they apply to.
_KIND_KEYS = {"kalman": {"jerk", "model", "position_noise", "velocity_noise"},
              "levant": {"lipschitz"}, "none": set()}
ESTIMATOR_KEYS = {"kind"} | set().union(*_KIND_KEYS.values())
ACTUATOR_KEYS = {"bandwidth_hz", "rate_limit", "saturate"}


def _integer(table: dict[str, Any], key: str, section: str, source: str) -> Any:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f"{source}: scenario key '{section}.{key}' must be an integer, "
                            f"got {value!r}")
    return value


def _number(table: dict[str, Any], key: str, section: str, source: str) -> float:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(f"{source}: scenario key '{section}.{key}' must be a number, got "
                            f"{value!r}")
    return float(value)


def _built(section: str, source: str, make: Any) -> Any:
    try:
        return make()
    except ParameterError as exc:
        raise ScenarioError(f"{source}: [{section}]: {exc}") from None


@dataclasses.dataclass(frozen=True)
class SensorsSpec(WorldSpec):
    """A validated ``[sensors]`` section."""

    model: SensorModel = dataclasses.field(default_factory=SensorModel)
    source: str = ""
    section = "sensors"

    def hardware(self, leg: Leg) -> dict[str, Any]:
        """``sensors=`` of the run."""
        return {"sensors": self.model}

    def to_table(self) -> dict[str, Any]:
        """The section as TOML."""
        return self.model.to_table()


@dataclasses.dataclass(frozen=True)
class ActuatorsSpec(WorldSpec):
    """A validated ``[actuators]`` section."""

    model: ActuatorModel = dataclasses.field(default_factory=ActuatorModel)
    source: str = ""
    section = "actuators"

    def hardware(self, leg: Leg) -> dict[str, Any]:
        """``actuators=`` of the run."""
        return {"actuators": self.model}

    def to_table(self) -> dict[str, Any]:
        """The section as TOML."""
        return self.model.to_table()


@dataclasses.dataclass(frozen=True)
class EstimatorSpec(WorldSpec):
    """A validated ``[estimator]`` section (built per run: Levant's L may need the leg).

    Attributes:
        kind: ``none``, ``levant`` or ``kalman``.
        options: The kind's options as given (``lipschitz`` may be ``"leg"``).
        actuators: The scenario's ``[actuators]`` (bound), for ``lipschitz = "leg"``.
    """

    kind: str = "none"
    options: tuple[tuple[str, Any], ...] = ()
    source: str = ""
    actuators: ActuatorsSpec | None = None
    section = "estimator"

    def bind(self, world: dict[str, WorldSpec]) -> EstimatorSpec:
        """This estimator reading the ``[actuators]`` section (Levant's derived L)."""
        return dataclasses.replace(self, actuators=cast("ActuatorsSpec | None",
                                                        world.get("actuators")))

    def build(self, leg: Leg) -> Estimator:
        """The estimator for a run on ``leg``."""
        options = dict(self.options)
        if self.kind == "levant" and options.get("lipschitz", "leg") == "leg":
            drives = self.actuators.model if self.actuators is not None else None
            options["lipschitz"] = leg_lipschitz(leg, drives, self.source)
        return _built("estimator", self.source, lambda: ESTIMATORS[self.kind](**options))

    def hardware(self, leg: Leg) -> dict[str, Any]:
        """``estimator=`` of the run."""
        return {"estimator": self.build(leg)}

    def to_table(self) -> dict[str, Any]:
        """The section as TOML."""
        table: dict[str, Any] = {"kind": self.kind}
        for key, value in self.options:
            table[key] = list(value) if isinstance(value, tuple | np.ndarray) else value
        return table

    def describe(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {"section": self.section, **self.to_table()}


def parse_sensors(table: dict[str, Any], source: str) -> SensorsSpec:
    """Validate a ``[sensors]`` table (every bad key or value named)."""
    check_keys(table, SENSOR_KEYS, "sensors", source)
    values: dict[str, Any] = {}
    for key in ("encoder_bits", "delay_ticks", "seed"):
        if key in table:
            values[key] = _integer(table, key, "sensors", source)
    if "velocity_noise" in table:
        values["velocity_noise"] = _number(table, "velocity_noise", "sensors", source)
    if "velocity" in table:
        velocity = table["velocity"]
        if not isinstance(velocity, str) or velocity not in list(VelocitySource):
            raise ScenarioError(f"{source}: scenario key 'sensors.velocity' must be one of "
                                f"{', '.join(VelocitySource)}, got {velocity!r}")
        values["velocity"] = velocity
    return SensorsSpec(model=_built("sensors", source, lambda: SensorModel(**values)),
                       source=source)


def parse_actuators(table: dict[str, Any], source: str) -> ActuatorsSpec:
    """Validate an ``[actuators]`` table (every bad key or value named)."""
    check_keys(table, ACTUATOR_KEYS, "actuators", source)
    values: dict[str, Any] = {}
    for key in ("bandwidth_hz", "rate_limit"):
        if key in table:
            values[key] = _number(table, key, "actuators", source)
    if "saturate" in table:
        if not isinstance(table["saturate"], bool):
            raise ScenarioError(f"{source}: scenario key 'actuators.saturate' must be true or "
                                f"false, got {table['saturate']!r}")
        values["saturate"] = table["saturate"]
    return ActuatorsSpec(model=_built("actuators", source, lambda: ActuatorModel(**values)),
                         source=source)


def leg_lipschitz(leg: Leg, drives: Any, source: str) -> Any:
    """Levant's ``lipschitz = "leg"``: the leg's jerk bound from its drives' torque rate.

    :func:`~uwrctl_pin.control.estimators.lipschitz_bound` of the rate ``drives`` (an
    ``ActuatorModel`` or None) gives at the leg's effort limits; a ScenarioError naming
    what to add when they give none.
    """
    rate = None if drives is None else drives.torque_rate(leg.effort_limit)
    if rate is None:
        raise ScenarioError(
            f"{source}: [estimator] lipschitz = \"leg\" bounds the joints' jerk by the "
            f"torque rate of the drives: it needs an [actuators] section with rate_limit, "
            f"or bandwidth_hz with saturate = true and finite effort limits; or give "
            f"estimator.lipschitz [rad/s^3]")
    return lipschitz_bound(leg, rate)


def parse_estimator(table: dict[str, Any], source: str) -> EstimatorSpec:
    """Validate an ``[estimator]`` table: its kind, and only that kind's keys."""
    check_keys(table, ESTIMATOR_KEYS, "estimator", source)
    kind = table.get("kind", "none")
    if not isinstance(kind, str) or kind not in ESTIMATORS:
        raise ScenarioError(f"{source}: scenario key 'estimator.kind' must be one of "
                            f"{', '.join(ESTIMATORS)}, got {kind!r}")
    foreign = sorted(set(table) - {"kind"} - _KIND_KEYS[kind])
    if foreign:
        owner = next(k for k, keys in _KIND_KEYS.items() if foreign[0] in keys)
        raise ScenarioError(f"{source}: scenario key 'estimator.{foreign[0]}' applies to "
                            f"kind = \"{owner}\", not \"{kind}\"")
    options: dict[str, Any] = {}
    for key in ("jerk", "position_noise", "velocity_noise"):
        if key in table:
            options[key] = _number(table, key, "estimator", source)
    if "model" in table:
        model = table["model"]
        if not isinstance(model, str) or model not in list(EstimatorModel):
            raise ScenarioError(f"{source}: scenario key 'estimator.model' must be one of "
                                f"{', '.join(EstimatorModel)}, got {model!r}")
        options["model"] = model
    if "lipschitz" in table:
        value = table["lipschitz"]
        if value != "leg":
            items = value if isinstance(value, list) else [value]
            if not items or not all(isinstance(x, numbers.Real) and not isinstance(x, bool)
                                    for x in items):
                raise ScenarioError(f"{source}: scenario key 'estimator.lipschitz' must be "
                                    f"\"leg\", a number [rad/s^3] or one per joint, got "
                                    f"{value!r}")
            value = tuple(float(x) for x in items) if isinstance(value, list) \
                else float(value)
        options["lipschitz"] = value
    spec = EstimatorSpec(kind=kind, options=tuple(options.items()), source=source)
    # Validate now what can be (an explicit Levant L, the Kalman's numbers).
    if kind == "kalman":
        _built("estimator", source, lambda: KalmanVelocity(**options))
    elif kind == "levant" and options.get("lipschitz", "leg") != "leg":
        _built("estimator", source, lambda: LevantDifferentiator(**options))
    elif kind == "none":
        PassThrough()
    return spec
