"""The sensors, estimator and actuators of ``uwrctl run`` (docs/hardware-legs.md).

Each option sets one key of the scenario's ``[sensors]``, ``[estimator]`` or
``[actuators]`` section (a section the scenario lacks is added) and the section is parsed
again by its own reader, so an option is checked exactly as the TOML key is. The
controller's layers are ``[controller]`` keys: ``--power-layer``, ``--zeta-epsilon``.
``uwrctl walk`` takes the same options on a robot walk's tables (docs/hardware-robot.md),
and the body's IMU (``--imu-gyro-noise``, ...: ``[sensors]`` keys ``imu_*``).
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from ..control.estimators import ESTIMATORS
from ..control.sensors import VelocitySource
from ..exceptions import ScenarioError
from ..scenario.sections.hardware import parse_actuators, parse_estimator, parse_sensors
from ..scenario.spec import Scenario
from ..scenario.world import bind_world

__all__ = ["add_hardware_options", "apply_hardware_options", "add_imu_options",
           "apply_walk_hardware_options"]

#: option dest -> (section, key)
_OPTIONS = {
    "encoder_bits": ("sensors", "encoder_bits"),
    "velocity_noise": ("sensors", "velocity_noise"),
    "velocity_source": ("sensors", "velocity"),
    "delay_ticks": ("sensors", "delay_ticks"),
    "sensor_seed": ("sensors", "seed"),
    "estimator": ("estimator", "kind"),
    "jerk": ("estimator", "jerk"),
    "lipschitz": ("estimator", "lipschitz"),
    "bandwidth": ("actuators", "bandwidth_hz"),
    "rate_limit": ("actuators", "rate_limit"),
    "no_saturation": ("actuators", "saturate"),
}
_PARSERS = {"sensors": parse_sensors, "estimator": parse_estimator,
            "actuators": parse_actuators}


def add_hardware_options(parser: argparse.ArgumentParser) -> None:
    """The ``[sensors]``, ``[estimator]``, ``[actuators]`` options and the layers."""
    group = parser.add_argument_group(
        "sensors, estimator and actuators (docs/hardware-legs.md; each sets one key of the "
        "scenario's [sensors], [estimator] or [actuators] section)")
    group.add_argument("--encoder-bits", type=int, metavar="N",
                       help="quantise positions to 2^N counts per revolution")
    group.add_argument("--velocity-noise", type=float, metavar="RAD_S",
                       help="std of the velocity sensor's white noise [rad/s]")
    group.add_argument("--velocity", dest="velocity_source", choices=list(VelocitySource),
                       help="the velocity: the sensor's, or finite differences of the counts")
    group.add_argument("--delay-ticks", type=int, metavar="N",
                       help="ticks between computing a torque and applying it")
    group.add_argument("--sensor-seed", type=int, metavar="N", help="seed of the noise")
    group.add_argument("--estimator", choices=list(ESTIMATORS),
                       help="what the controller is given: the measurement, Levant's "
                       "differentiator or the Kalman filter")
    group.add_argument("--jerk", type=float, metavar="J",
                       help="Kalman: spectral density of the unknown acceleration's rate")
    group.add_argument("--lipschitz", metavar="L",
                       help="Levant: L [rad/s^3], or 'leg' (derived from the drives)")
    group.add_argument("--bandwidth", type=float, metavar="HZ",
                       help="first-order lag of the delivered torque [Hz]")
    group.add_argument("--rate-limit", type=float, metavar="NM_S",
                       help="largest torque rate of the drives [N m/s]")
    group.add_argument("--no-saturation", action="store_true", default=None,
                       help="the drives do not clip at the URDF's effort limits")
    group.add_argument("--power-layer", type=float, metavar="W",
                       help="PPTSMC: Lipschitz layer of sig^mu in the reaching term "
                       "([controller] power_layer; 0: the paper's)")
    group.add_argument("--zeta-epsilon", type=float, metavar="E",
                       help="integral PPTSMC: the zeta layer ([controller] zeta_epsilon)")


def _value(dest: str, value: Any) -> Any:
    if dest == "no_saturation":
        return False
    if dest == "lipschitz" and value != "leg":
        try:
            return float(value)
        except ValueError:
            raise ScenarioError(f"--lipschitz must be a number [rad/s^3] or 'leg', got "
                                f"{value!r}") from None
    return value


def apply_hardware_options(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """The scenario with the options' keys set in its sections (each parsed again)."""
    given = {dest: getattr(args, dest) for dest in _OPTIONS
             if getattr(args, dest, None) is not None}
    layer, zeta = getattr(args, "power_layer", None), getattr(args, "zeta_epsilon", None)
    if layer is not None or zeta is not None:
        if layer is not None and not layer >= 0.0:
            raise ScenarioError(f"--power-layer must be >= 0 (0: the paper's sig^mu), got "
                                f"{layer!r}")
        if zeta is not None and not zeta > 0.0:
            raise ScenarioError(f"--zeta-epsilon must be > 0, got {zeta!r}")
        scenario = dataclasses.replace(
            scenario, power_layer=scenario.power_layer if layer is None else layer,
            zeta_epsilon=scenario.zeta_epsilon if zeta is None else zeta)
    if not given:
        return scenario
    world = dict(scenario.world)
    tables: dict[str, dict[str, Any]] = {}
    for dest, value in given.items():
        section, key = _OPTIONS[dest]
        if section not in tables:
            old = world.get(section)
            tables[section] = dict(old.to_table()) if old is not None else {}
        tables[section][key] = _value(dest, value)
    if "estimator" in tables and "kind" in tables["estimator"] and "estimator" in world:
        # another kind: the old kind's options do not apply to it
        if world["estimator"].to_table().get("kind") != tables["estimator"]["kind"]:
            kept = {k: v for k, v in tables["estimator"].items()
                    if k == "kind" or k in {_OPTIONS[d][1] for d in given}}
            tables["estimator"] = kept
    for section, table in tables.items():
        world[section] = _PARSERS[section](table, "command line")
    return dataclasses.replace(scenario, world=bind_world(world))


#: uwrctl walk's IMU options: dest -> the [sensors] key.
_IMU_OPTIONS = {"imu_gyro_noise": "imu_gyro_noise", "imu_gyro_bias": "imu_gyro_bias",
                "imu_orientation_noise": "imu_orientation_noise",
                "imu_velocity_noise": "imu_velocity_noise"}


def add_imu_options(parser: argparse.ArgumentParser) -> None:
    """The body's IMU of ``uwrctl walk`` (``[sensors]`` keys ``imu_*``; needs ``--body qp``)."""
    group = parser.add_argument_group(
        "the body's IMU, read by the body layer (docs/hardware-robot.md; [sensors] keys)")
    group.add_argument("--imu-gyro-noise", type=float, metavar="RAD_S",
                       help="std of the gyro's white noise [rad/s]")
    group.add_argument("--imu-gyro-bias", type=float, metavar="RAD_S",
                       help="std of the gyro's constant bias, drawn per run [rad/s]")
    group.add_argument("--imu-orientation-noise", type=float, metavar="RAD",
                       help="std of the orientation's white error per axis [rad]")
    group.add_argument("--imu-velocity-noise", type=float, metavar="M_S",
                       help="std of the body's linear velocity's white noise [m/s]")


def apply_walk_hardware_options(args: argparse.Namespace, scenario: Any) -> Any:
    """A robot walk scenario with the options' keys set in its tables (checked again)."""
    from ..scenario.robot_walk import check_scenario

    given = {dest: getattr(args, dest) for dest in _OPTIONS
             if getattr(args, dest, None) is not None}
    imu = {key: getattr(args, dest) for dest, key in _IMU_OPTIONS.items()
           if getattr(args, dest, None) is not None}
    changes: dict[str, Any] = {}
    layer, zeta = getattr(args, "power_layer", None), getattr(args, "zeta_epsilon", None)
    if layer is not None:
        changes["power_layer"] = layer
    if zeta is not None:
        changes["zeta_epsilon"] = zeta
    tables: dict[str, dict[str, Any]] = {}
    for dest, value in given.items():
        section, key = _OPTIONS[dest]
        if section not in tables:
            old = getattr(scenario, section)
            tables[section] = dict(old) if old is not None else {}
        tables[section][key] = _value(dest, value)
    if imu:
        tables.setdefault("sensors", dict(scenario.sensors or {})).update(imu)
    if "estimator" in tables and scenario.estimator is not None \
            and scenario.estimator.get("kind") != tables["estimator"].get("kind"):
        # another kind: the old kind's options do not apply to it
        tables["estimator"] = {k: v for k, v in tables["estimator"].items()
                               if k == "kind" or k in {_OPTIONS[d][1] for d in given}}
    changes.update(tables)
    if not changes:
        return scenario
    scenario = scenario.replace(**changes)
    check_scenario(scenario, "command line")
    return scenario
