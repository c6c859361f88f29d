"""A robot walk's ``[sensors]``, ``[estimator]`` and ``[actuators]`` tables.

The legs' sections (:mod:`uwrctl_pin.scenario.sections.hardware`, docs/hardware-legs.md)
on all the robot's joints at once (one
:class:`~uwrctl_pin.sim.hardware.LoopHardware`, each leg's controller given its slice of
the estimate), and the body's IMU in ``[sensors]`` (:class:`~uwrctl_pin.sim.imu.ImuModel`,
read by the ``[body]`` layer)::

    [sensors]
    encoder_bits = 16
    velocity_noise = 0.01          # rad/s
    delay_ticks = 1
    seed = 0
    imu_gyro_noise = 0.005         # rad/s, white, body frame
    imu_gyro_bias = 0.002          # rad/s, std of the constant bias drawn per run
    imu_orientation_noise = 0.005  # rad, white, per axis
    imu_velocity_noise = 0.01      # m/s, white, the body's linear velocity

    [estimator]
    kind = "kalman"
    jerk = 0.5

    [actuators]
    bandwidth_hz = 50.0

The tables are kept as given in :class:`~uwrctl_pin.scenario.robot_walk.RobotWalkScenario`
(``sensors``, ``estimator``, ``actuators``) and parsed by the legs' readers (every bad key
or value named the same way); :func:`hardware_parts` builds the run's models.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..exceptions import ParameterError, ScenarioError
from ..sim.imu import IMU_KEYS, ImuModel
from .sections.hardware import (
    SENSOR_KEYS,
    leg_lipschitz,
    parse_actuators,
    parse_estimator,
    parse_sensors,
)
from .tables import check_keys, number

__all__ = ["ROBOT_SENSOR_KEYS", "check_hardware", "hardware_parts", "parse_imu"]

#: ``[sensors]`` of a robot walk: the legs' keys and the IMU's.
ROBOT_SENSOR_KEYS = SENSOR_KEYS | set(IMU_KEYS)


def _table(value: Any, section: str, source: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{source}: scenario key '{section}' must be a table [{section}], "
                            f"got {value!r:.60}")
    return dict(value)


def parse_imu(table: Mapping[str, Any], source: str) -> ImuModel | None:
    """The IMU of a ``[sensors]`` table (its ``imu_*`` keys and ``seed``), or None."""
    given = {IMU_KEYS[key]: number(value, f"{source}: sensors.{key}")
             for key, value in table.items() if key in IMU_KEYS}
    if not given:
        return None
    seed = table.get("seed", 0)
    try:
        return ImuModel(**given, seed=seed)
    except ParameterError as exc:
        raise ScenarioError(f"{source}: [sensors]: {exc}") from None


def check_hardware(sensors: Any, estimator: Any, actuators: Any, body_layer: bool,
                   source: str) -> None:
    """Refuse a bad table, key or value (each named), before any work."""
    if sensors is not None:
        table = _table(sensors, "sensors", source)
        check_keys(table, ROBOT_SENSOR_KEYS, "sensors", source)
        parse_sensors({k: v for k, v in table.items() if k not in IMU_KEYS}, source)
        if parse_imu(table, source) is not None and not body_layer:
            raise ScenarioError(f"{source}: the IMU keys of [sensors] "
                                f"({', '.join(k for k in table if k in IMU_KEYS)}) are read "
                                f"by the body layer: give [body] controller = \"qp\", or "
                                f"drop them")
    if estimator is not None:
        parse_estimator(_table(estimator, "estimator", source), source)
    if actuators is not None:
        parse_actuators(_table(actuators, "actuators", source), source)


def hardware_parts(sensors: Mapping[str, Any] | None, estimator: Mapping[str, Any] | None,
                   actuators: Mapping[str, Any] | None, robot: Any, source: str
                   ) -> dict[str, Any]:
    """``simulate_robot``'s ``sensors``, ``estimator``, ``actuators`` and ``imu``.

    Levant's ``lipschitz = "leg"`` is each leg's bound
    (:func:`~uwrctl_pin.control.estimators.lipschitz_bound`) on its joints.
    """
    parts: dict[str, Any] = {}
    joint_keys = {} if sensors is None else {k: v for k, v in sensors.items()
                                             if k not in IMU_KEYS}
    imu = None if sensors is None else parse_imu(sensors, source)
    if imu is not None:
        parts["imu"] = imu
    drives = None if actuators is None else parse_actuators(dict(actuators), source)
    if drives is not None:
        parts["actuators"] = drives.model
    if sensors is not None and (set(joint_keys) - {"seed"} or imu is None):
        parts["sensors"] = parse_sensors(joint_keys, source).model
    if estimator is not None:
        spec = parse_estimator(dict(estimator), source)
        if spec.kind == "levant" and dict(spec.options).get("lipschitz", "leg") == "leg":
            model = None if drives is None else drives.model
            bound = np.zeros(len(robot.joint_names))
            for name in robot.legs:  # each leg's bound, the one rule (sections.hardware)
                bound[robot.robot_leg(name).joint_slice] = leg_lipschitz(
                    robot.leg(name), model, source)
            spec = parse_estimator({"kind": "levant", "lipschitz": [float(x) for x in bound]},
                                   source)
        parts["estimator"] = spec.build(None)  # type: ignore[arg-type]
    return parts
