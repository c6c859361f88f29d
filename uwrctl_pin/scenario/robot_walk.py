"""Walking scenarios of a whole robot: the crab robot on the seabed, as code and as TOML.

A :class:`RobotWalkScenario` is everything one walk needs, frozen: the robot, the world
(terrain, water with its current, contact friction), the walk (gait pattern, body
command), the control (the law of every leg, its gains for this robot, its envelope a(t)
(46), the feed-forward), the faults per leg and the targets. :func:`run_robot_walk` builds
the physics (a :class:`~uwrctl_pin.plants.robot_plant.RobotPlant`), the task (a
:class:`~uwrctl_pin.locomotion.plan.WalkPlan` and one controller per leg) and runs the
loop (:func:`~uwrctl_pin.locomotion.loop.simulate_robot`), then measures the walk
(:mod:`~uwrctl_pin.locomotion.metrics`, :mod:`~uwrctl_pin.locomotion.clearance`) and checks
the targets of issue 24 (:class:`WalkTargets`).

Bundled: ``crab-robot-walk`` (flat seabed, still water, tripod, sideways at 0.1 m/s),
``crab-robot-rough`` (RMS 3 cm seabed, 0.3 m/s cross-current), ``crab-robot-fault`` (one
leg loses 60 % effectiveness plus a bias in mid-walk), ``crab-robot-turn`` (walking while
turning), ``crab-robot-close`` (legs passing close: a fast ripple with long steps, for the
no-collision study). ``docs/crab-robot.md`` gives their results.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
import tomllib
from collections.abc import Mapping, MutableMapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control import CONTROLLERS, controller_class
from ..control.base import is_real
from ..control.integral import IntegralPPTSMC
from ..control.performance import ExponentialPerformance
from ..control.ppt import PPTController
from ..effects.contact import Friction, contact_sized_for_load, tangential_mode_rate
from ..effects.terrain_spec import parse_terrain
from ..effects.water.medium import ConstantCurrent, Water
from ..exceptions import ScenarioError, UwrctlError
from ..files import json_ready
from ..limits import (
    MAX_PLANT_STEPS,
    MAX_WALK_NODES,
    RK4_ACCURACY,
    RK4_STABILITY,
    check_robot_run,
    check_run_ticks,
    read_text_file,
)
from ..locomotion.body_control import BodyLayer
from ..locomotion.clearance import LegClearance
from ..locomotion.gait import GaitPattern, RobotGait, least_stance
from ..locomotion.landing import LandingCorrection
from ..locomotion.loop import (
    Feedforward,
    LockedJoint,
    RobotRun,
    StanceIntegral,
    StopReason,
    leg_fault,
    simulate_robot,
)
from ..locomotion.metrics import WalkMetrics, actuator_metrics, walk_metrics
from ..locomotion.plan import BodyCommand, plan_walk
from ..locomotion.standing import stand_robot
from ..plants.robot_plant import RobotPlant
from ..robot.bundled import crab_robot, robot_by_name
from ..robot.robot import Robot, load_robot
from ..sim.engine import Engine
from .body import BodySpec, make_body, parse_body
from .robot_hardware import check_hardware, hardware_parts
from .tables import check_keys, number, string
from .tables import name as folder_name

__all__ = ["RobotWalkScenario", "LegFaultSpec", "WalkTargets", "WalkOutcome", "FailureReason",
           "robot_scenario_names", "load_robot_scenario", "run_robot_walk", "ROBOT_GAINS",
           "robot_gains", "CRAB_ROBOT_NAMES", "body_layer_for", "BODY_LAYER_SWING_RATIO",
           "ballast_for", "BALLAST_SHARE", "current_share", "BODY_LAYER_CURRENT_SHARE", "WalkSetup", "prepare_walk", "run_robot_stand",
           "PLANLESS_FIELDS", "plan_key", "holds_path"]

#: The crab robot's names (its bundled URDF, ``urdf/crab_robot.urdf``).
CRAB_ROBOT_NAMES = ("crab-robot", "crab_robot")

#: The walking gains: every walking robot's default (:func:`robot_gains`, docs/robots.md,
#: "Gains"). The rule: a leg that carries its share of a robot through its foot gets
#: these; a leg alone (a rig, the paper's scenarios) gets the paper's (each law's
#: defaults, Sect. 4.1-4.2). The laws act in acceleration units (M(q) multiplies every
#: term of (18) and (36)), so the same numbers give the same error dynamics on any leg,
#: whatever its size and mass; what a walking leg adds is the load of the body through its
#: foot, an acceleration its fixed-base model does not see, and the pace of a gait (a swing
#: of 0.2-0.5 s where the paper's references take seconds). So the reaching gains of (18)
#: and of the outer loop of (36) are three to four times the paper's and the barrier
#: weight k1 of (10) three times. The integral law's inner zeta gains kappa1, lambda1 of
#: (36) are half the paper's: with the paper's, its command rides the crab's 100 N m effort
#: limit after the mid-walk fault and a leg leaves its envelope; ten times larger, its loop
#: chatters at the limits. Found by standing and walking the crab in a 0.3 m/s current on
#: a 3 cm rough seabed (docs/crab-robot.md); checked on the six example-robot-data
#: quadrupeds and the hexapod of tests/data (docs/robots.md): with the paper's gains solo12
#: crawls 5.3 s and hyq 3.1 s before a joint leaves its envelope, with these 30 s. The
#: baselines' gains are scaled alike (their surface slopes three times, their reaching
#: gains four times, the PD's natural frequency three times): with their defaults ASMC and
#: the PD let the crab fold and roll over.
ROBOT_GAINS: dict[str, dict[str, float]] = {
    "nonsingular": {"kappa": 100.0, "lam": 20.0, "k1": 3.0},
    "integral": {"kappa1": 4.0, "lambda1": 5.0, "kappa2": 120.0, "lambda2": 30.0,
                 "k1": 3.0},
    "asmc": {"k3": 30.0, "k4": 60.0},
    "aftsmc": {"k5": 45.0, "k6": 140.0},
    "ctpd": {"kp": 900.0, "kd": 60.0},
}


#: Smallest commanded distance [m] whose share the distance target judges: the 10 % a
#: walk may fall behind must exceed the few millimetres the body sways and the stance feet
#: slip (0.5-5 mm per stance, docs/crab-robot.md), so 5 cm; a shorter command (a run that
#: ends in its settle time or its speed's ramp) is reported, not judged.
MIN_JUDGED_DISTANCE = 0.05


class FailureReason(enum.StrEnum):
    """Why a walk missed its targets (the first that applies, in this order)."""

    DIVERGED = "diverged"
    ENVELOPE = "envelope"
    TIP_OVER = "tip-over"
    SLIP = "slip"
    FALL_BEHIND = "fall-behind"
    DRIFT = "drift"
    HEADING = "heading"
    HEIGHT = "height"
    COLLISION = "collision"


@dataclass(frozen=True)
class LegFaultSpec:
    """A fault on one leg (2): loss of effectiveness and a bias from ``onset``, or a lock.

    Attributes:
        leg: The leg.
        onset: When [s].
        effectiveness: rho of every joint of the leg once developed, in [0, 1].
        bias: tau_b of every joint [N m].
        ramp: Onset ramp [s].
        lock: Lock this joint of the leg instead (a brake, :class:`LockedJoint`).
    """

    leg: str
    onset: float
    effectiveness: float = 1.0
    bias: float = 0.0
    ramp: float = 0.0
    lock: str | None = None


@dataclass(frozen=True)
class WalkTargets:
    """The targets a walk is judged by (issue 24 item 6).

    Attributes:
        distance_ratio: Distance covered along the command at least this share of it.
        max_tilt_deg: |roll| and |pitch| at most this [deg].
        height_error: Body height within this of the plan [m].
        envelopes: Every leg keeps its envelope.
        clearance: Leg clearance above zero throughout.
        max_slip: Mean horizontal slip of a foot per stance at most this [m].
        drift_share, drift_floor: The body's drift away from its commanded path at most
            ``max(drift_share x commanded distance, drift_floor)`` [m] at every instant:
            across the command (lateral), along the current (downstream; in water with a
            current) and, for a command in place, in any horizontal direction. A walk
            swept sideways cannot pass on its distance alone (docs/crab-robot.md).
        max_heading_deg: The body's yaw error against the command at most this [deg].
    """

    distance_ratio: float = 0.9
    max_tilt_deg: float = 10.0
    height_error: float = 0.03
    envelopes: bool = True
    clearance: bool = True
    max_slip: float = 0.05
    drift_share: float = 0.05
    drift_floor: float = 0.1
    max_heading_deg: float = 5.0

    def drift_limit(self, commanded_distance: float | None) -> float:
        """The largest drift a walk of this commanded distance may show [m]."""
        return max(self.drift_share * (commanded_distance or 0.0), self.drift_floor)

    def __post_init__(self) -> None:
        for name, (low, high, what) in _TARGET_RANGES.items():
            value = getattr(self, name)
            if low is None:  # a switch: a boolean (TOML's true / false), never 0 or 1
                if not isinstance(value, bool):
                    raise ScenarioError(f"targets.{name} must be true or false, got "
                                        f"{value!r:.40}")
                continue
            if not is_real(value) \
                    or not (low < value <= high):
                raise ScenarioError(f"targets.{name} must be a number in ({low:g}, {high:g}] "
                                    f"({what}), got {value!r:.40}")


#: The targets' valid values: (low, high, meaning): a number in (low, high]; None: a boolean.
_TARGET_RANGES: dict[str, tuple[float | None, float, str]] = {
    "distance_ratio": (0.0, 1.0, "a share of the commanded distance"),
    "max_tilt_deg": (0.0, 90.0, "degrees of roll and pitch"),
    "height_error": (0.0, 1000.0, "m of body height"),
    "envelopes": (None, 0.0, ""),
    "clearance": (None, 0.0, ""),
    "max_slip": (0.0, 1000.0, "m of slip per stance"),
    "drift_share": (0.0, 1.0, "a share of the commanded distance"),
    "drift_floor": (0.0, 1000.0, "m of drift"),
    "max_heading_deg": (0.0, 180.0, "degrees of yaw error"),
}


@dataclass(frozen=True)
class RobotWalkScenario:
    """One walk of a robot, frozen (see the module docstring; TOML keys are the fields).

    Attributes:
        name, description: Identity.
        robot: A robot's name (``crab-robot``, a legged example-robot-data robot such as
            ``solo12``: :func:`~uwrctl_pin.robot.bundled.robot_by_name`) or a URDF path.
        hip_spacing: The crab's hips' fore-aft positions scaled (1: as bundled; < 1: legs
            mounted closer, :func:`~uwrctl_pin.robot.bundled.crab_robot`).
        ballast: Mass [kg] added at the body's centre of mass (:meth:`Robot.with_ballast
            <uwrctl_pin.robot.robot.Robot.with_ballast>`), or ``"auto"``: the least that
            makes the weight less buoyancy :data:`BALLAST_SHARE` of the weight
            (:func:`ballast_for`; nothing dry, nothing for a robot already that heavy).
            The outcome's scenario holds the mass used.
        duration, dt: Simulated time and control period [s].
        controller: The law on every leg (a key of CONTROLLERS); ``controllers`` maps legs
            to other laws (mixed).
        gains: Gains per law, on top of the robot's (:func:`robot_gains`: the paper's,
            and :data:`ROBOT_GAINS` on the crab).
        standing: Standing joint angles ``{joint: angle}`` on top of the robot's standing
            posture (its own, or the one derived from it: :mod:`~uwrctl_pin.locomotion.standing`).
        envelope: (b1, b2, b3) of a(t) = b1 exp(-b2 t) + b3 (46) on every joint [rad, 1/s,
            rad].
        switching: The laws' switching term (``sign``, ``tanh``, ``sat``; None: each law's
            default); ``anti_windup``: ``none`` (the paper's) or ``freeze`` (the adaptive
            estimates hold while a torque exceeds its effort limit).
        stance_integral: The integral law's s_I (33) while a leg's foot is planned on the
            ground (:class:`~uwrctl_pin.locomotion.loop.StanceIntegral`): ``hold`` (the
            default: the integrators of legs in a closed chain wind their torques up
            against each other; docs/paper-errata.md) or ``integrate`` (the paper's).
        gait, period, duty, step_height: The gait (None: derived from the robot).
        speed, direction_deg, turn_deg_s, height: The body command: speed [m/s], direction
            in the body plane [deg] (90 = the body's +y: sideways), yaw rate [deg/s],
            height above the terrain [m] (None: the standing height).
        settle: Stand on every foot this long before the first step [s] (the laws'
            adaptation and the contacts settle while a(t) is still wide).
        grid: Step of the plan's reference grid [s] (quintic Hermite between nodes).
        terrain: A terrain spec (``flat``, ``rough:rms=0.03,length=0.3,seed=1``, ...).
        density: Water density [kg/m^3] (0: dry); ``current``: its velocity [m/s] (world).
        mu: Friction coefficient of the feet on the seabed.
        friction: The feet's friction law (:class:`~uwrctl_pin.effects.contact.Friction`):
            ``anchor`` (an anchored spring-damper: a stance foot inside its friction cone
            sticks) or ``regularised`` (Coulomb regularised by ``slip_velocity``, the law
            before 0.2).
        slip_velocity: Slip speed at which the regularised Coulomb friction reaches mu N
            [m/s] (below it a stance foot creeps at a speed proportional to its load; the
            anchored law does not use it).
        damping_ratio: Damping ratio of a foot's Hunt-Crossley contact under its share of
            the dry weight (the stiffness gives 1 mm static penetration under it).
        substeps: RK4 steps of the plant per control tick; None (the default): derived
            from the robot (:func:`plant_substeps`: its fastest contact mode, linearised,
            within ``RK4_ACCURACY`` of a step).
        feedforward: ``planned`` (the plan's stance torques) or ``none``.
        landing: Find each landing's height online where the drifted body puts the foot
            (:class:`~uwrctl_pin.locomotion.landing.LandingCorrection`).
        hold_path: Hold the planned path against the body's drift (the landing
            correction's path hold; needs ``landing``); None (the default): derived,
            :func:`holds_path` (on in a current that takes a quarter of the feet's
            friction or more, and where the feet swing fast with the body layer on; never
            on a walk that sways or trots).
        faults: Faults per leg.
        targets: What the walk is judged by.
        log_every: Log one row every this many ticks.
        body: The body layer (``[body]``: :class:`~uwrctl_pin.scenario.body.BodySpec`,
            docs/body-layer.md); default none (the plan's static stance torques, no sway).
        sensors, estimator, actuators: The ``[sensors]`` (with the body's IMU),
            ``[estimator]`` and ``[actuators]`` tables as given
            (:mod:`~uwrctl_pin.scenario.robot_hardware`, docs/hardware-robot.md), or None:
            the laws read the plant's exact joints and their torque reaches it at once.
        power_layer, zeta_epsilon: The PPTSMC laws' Lipschitz layers (the legs'
            ``[controller]`` keys of docs/hardware-legs.md): ``power_layer`` on sig^mu of
            the reaching term (0: the paper's), the integral law's zeta layer (None: its
            default).
    """

    name: str = "robot-walk"
    description: str = ""
    robot: str = "crab-robot"
    hip_spacing: float = 1.0
    ballast: float | str = 0.0
    duration: float = 30.0
    dt: float = 1e-3
    controller: str = "nonsingular"
    controllers: Mapping[str, str] = field(default_factory=dict)
    gains: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    standing: Mapping[str, float] = field(default_factory=dict)
    envelope: tuple[float, float, float] = (0.3, 1.0, 0.03)
    switching: str | None = None
    anti_windup: str = "none"
    stance_integral: str = "hold"
    gait: str = "tripod"
    period: float | None = None
    duty: float | None = None
    step_height: float | None = None
    speed: float = 0.1
    direction_deg: float = 90.0
    turn_deg_s: float = 0.0
    height: float | None = None
    settle: float = 1.0
    grid: float = 0.02
    terrain: str = "flat"
    density: float = 1025.0
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mu: float = 0.5
    friction: str = "anchor"
    slip_velocity: float = 0.01
    damping_ratio: float = 0.5
    substeps: int | None = None
    feedforward: str = "planned"
    landing: bool = True
    hold_path: bool | None = None
    faults: tuple[LegFaultSpec, ...] = ()
    targets: WalkTargets = WalkTargets()
    log_every: int = 10
    body: BodySpec = BodySpec()
    sensors: Mapping[str, Any] | None = None
    estimator: Mapping[str, Any] | None = None
    actuators: Mapping[str, Any] | None = None
    power_layer: float = 0.0
    zeta_epsilon: float | None = None

    def replace(self, **changes: Any) -> RobotWalkScenario:
        """A copy with some fields changed (unknown names are refused)."""
        fields = {f.name for f in dataclasses.fields(self)}
        check_keys(changes, fields, "scenario", self.name)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping of the fields."""
        return json_ready(dataclasses.asdict(self))


# ---------------------------------------------------------------------- TOML
_SCALARS = {"duration", "dt", "period", "duty", "step_height", "speed", "direction_deg",
            "turn_deg_s", "height", "density", "mu", "settle", "grid", "slip_velocity",
            "damping_ratio", "hip_spacing", "power_layer", "zeta_epsilon"}
_STRINGS = {"name", "description", "robot", "controller", "gait", "terrain", "feedforward",
            "friction",
            "switching", "anti_windup", "stance_integral"}
_FAULT_KEYS = {"leg", "onset", "effectiveness", "bias", "ramp", "lock"}
_TARGET_KEYS = {f.name for f in dataclasses.fields(WalkTargets)}


def _bundled_folder() -> Path:
    # beside this module, in its own package (a file path, as the callers read it)
    return Path(__file__).resolve().parent / "robots"


def robot_scenario_names() -> list[str]:
    """The bundled robot walking scenarios."""
    return sorted(p.stem for p in _bundled_folder().glob("*.toml"))


def parse_robot_scenario(data: Mapping[str, Any], source: str = "<mapping>"
                         ) -> RobotWalkScenario:
    """A scenario from a TOML-like mapping; every bad key or value is a named ScenarioError."""
    fields = {f.name for f in dataclasses.fields(RobotWalkScenario)}
    check_keys(dict(data), fields, "scenario", source)
    out: dict[str, Any] = {}
    for key, value in data.items():
        where = f"{source}: {key}"
        if key in _SCALARS:
            out[key] = number(value, where)
        elif key in _STRINGS:
            out[key] = string(value, where)
        elif key == "ballast":
            out[key] = BALLAST_AUTO if value == BALLAST_AUTO else number(value, where)
        elif key in ("landing", "hold_path"):
            if not isinstance(value, bool):
                raise ScenarioError(f"{where} must be true or false, got {value!r}")
            out[key] = value
        elif key in ("log_every", "substeps"):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ScenarioError(f"{where} must be an integer >= 1, got {value!r}")
            out[key] = value
        elif key in ("envelope", "current"):
            if not isinstance(value, list) or len(value) != 3:
                raise ScenarioError(f"{where} must be a list of three numbers, got {value!r}")
            out[key] = tuple(number(v, f"{where}[{i}]") for i, v in enumerate(value))
        elif key == "controllers":
            if not isinstance(value, dict):
                raise ScenarioError(f"{where} must be a table leg = law, got {value!r}")
            out[key] = {str(leg): string(law, f"{where}.{leg}") for leg, law in value.items()}
        elif key == "gains":
            if not isinstance(value, dict):
                raise ScenarioError(f"{where} must be a table of tables, got {value!r}")
            gains = {}
            for law, table in value.items():
                controller_class(law, f"{where}: ", ScenarioError)
                if not isinstance(table, dict):
                    raise ScenarioError(f"{where}.{law} must be a table, got {table!r}")
                gains[law] = {k: number(v, f"{where}.{law}.{k}") for k, v in table.items()}
            out[key] = gains
        elif key == "standing":
            if not isinstance(value, dict):
                raise ScenarioError(f"{where} must be a table joint = angle, got "
                                    f"{value!r:.60}")
            out[key] = {str(joint): number(angle, f"{where}.{joint}")
                        for joint, angle in value.items()}
        elif key == "faults":
            if not isinstance(value, list):
                raise ScenarioError(f"{where} must be an array of tables [[faults]]")
            specs = []
            for i, item in enumerate(value):
                if not isinstance(item, dict):
                    raise ScenarioError(f"{where}[{i}] must be a table")
                check_keys(item, _FAULT_KEYS, f"faults[{i}]", source)
                if "leg" not in item or "onset" not in item:
                    raise ScenarioError(f"{where}[{i}] needs 'leg' and 'onset'")
                specs.append(LegFaultSpec(
                    leg=string(item["leg"], f"{where}[{i}].leg"),
                    onset=number(item["onset"], f"{where}[{i}].onset"),
                    effectiveness=number(item.get("effectiveness", 1.0),
                                         f"{where}[{i}].effectiveness"),
                    bias=number(item.get("bias", 0.0), f"{where}[{i}].bias"),
                    ramp=number(item.get("ramp", 0.0), f"{where}[{i}].ramp"),
                    lock=None if "lock" not in item else string(item["lock"],
                                                                 f"{where}[{i}].lock")))
            out[key] = tuple(specs)
        elif key == "body":
            out[key] = parse_body(value, where)
        elif key in ("sensors", "estimator", "actuators"):
            if not isinstance(value, dict):
                raise ScenarioError(f"{where} must be a table [{key}], got {value!r:.60}")
            out[key] = dict(value)
        elif key == "targets":
            if not isinstance(value, dict):
                raise ScenarioError(f"{where} must be a table")
            check_keys(value, _TARGET_KEYS, "targets", source)
            # Switches stay as given (WalkTargets refuses 0 for false); numbers as numbers.
            table_fields: dict[str, Any] = {
                k: (v if isinstance(v, bool) or _TARGET_RANGES[k][0] is None
                    else number(v, f"{where}.{k}")) for k, v in value.items()}
            try:
                out[key] = WalkTargets(**table_fields)
            except ScenarioError as exc:
                raise ScenarioError(f"{source}: {exc}") from None
    scenario = RobotWalkScenario(**out)
    check_scenario(scenario, source)
    return scenario


def check_scenario(scenario: RobotWalkScenario, source: str = "") -> None:
    """Refuse values no walk can run with (each named)."""
    where = f"{source}: " if source else ""
    folder_name(scenario.name, "name", source)  # it names the walk's default folder
    controller_class(scenario.controller, where, ScenarioError)
    for law in scenario.controllers.values():
        controller_class(law, where, ScenarioError)
    try:
        GaitPattern(scenario.gait)
    except ValueError:
        raise ScenarioError(f"{where}gait must be one of {', '.join(GaitPattern)}, got "
                            f"{scenario.gait!r}") from None
    try:
        Feedforward(scenario.feedforward)
    except ValueError:
        raise ScenarioError(f"{where}feedforward must be one of {', '.join(Feedforward)}, "
                            f"got {scenario.feedforward!r}") from None
    try:
        Friction(scenario.friction)
    except ValueError:
        raise ScenarioError(f"{where}friction must be one of {', '.join(Friction)}, got "
                            f"{scenario.friction!r}") from None
    try:
        StanceIntegral(scenario.stance_integral)
    except ValueError:
        raise ScenarioError(f"{where}stance_integral must be one of "
                            f"{', '.join(StanceIntegral)}, got "
                            f"{scenario.stance_integral!r}") from None
    for key in ("duration", "dt", "grid"):
        value = getattr(scenario, key)
        if not (math.isfinite(value) and value > 0):
            raise ScenarioError(f"{where}{key} must be > 0, got {value!r}")
    # The amount of work, bounded up front (the quotients may overflow to inf: compared as
    # floats, never converted to an integer): ticks x substeps, and the plan's grid nodes
    # (at least duration / grid on one leg; locomotion.plan.plan_walk counts every leg's).
    ticks = check_run_ticks(scenario.duration, scenario.dt, ScenarioError, where)
    substeps = scenario.substeps or 1  # a derived count is bounded again once known
    if not ticks * substeps <= MAX_PLANT_STEPS:
        raise ScenarioError(
            f"{where}duration = {scenario.duration:.4g} s at dt = {scenario.dt:.4g} s is "
            f"{ticks:.3g} ticks x {substeps} substeps, more than the limit "
            f"{MAX_PLANT_STEPS:.0e} integration steps; shorten duration or lengthen "
            f"dt")
    nodes = scenario.duration / scenario.grid
    if not nodes <= MAX_WALK_NODES:
        raise ScenarioError(
            f"{where}duration = {scenario.duration:.4g} s on a grid = {scenario.grid:.4g} s "
            f"is {nodes:.3g} plan nodes per leg, more than the limit "
            f"{MAX_WALK_NODES:.3g}; shorten duration or coarsen grid")
    if not (math.isfinite(scenario.speed) and scenario.speed >= 0):
        raise ScenarioError(f"{where}speed must be >= 0 m/s, got {scenario.speed!r}")
    if not (math.isfinite(scenario.density) and scenario.density >= 0):
        raise ScenarioError(f"{where}density must be >= 0 kg/m^3, got {scenario.density!r}")
    if scenario.density == 0 and any(c != 0 for c in scenario.current):
        raise ScenarioError(f"{where}current = {list(scenario.current)} m/s needs water, but "
                            f"density = 0 (dry); give density > 0 (seawater: 1025) or drop "
                            f"the current")
    if not (math.isfinite(scenario.mu) and scenario.mu > 0):
        raise ScenarioError(f"{where}mu must be > 0, got {scenario.mu!r}")
    if not (scenario.ballast == BALLAST_AUTO or (
            isinstance(scenario.ballast, int | float) and not isinstance(scenario.ballast, bool)
            and math.isfinite(scenario.ballast) and scenario.ballast >= 0)):
        raise ScenarioError(f"{where}ballast must be a mass >= 0 kg or \"{BALLAST_AUTO}\", got "
                            f"{scenario.ballast!r}")
    if not (math.isfinite(scenario.damping_ratio) and scenario.damping_ratio >= 0):
        raise ScenarioError(f"{where}damping_ratio must be >= 0 (the feet's contact damping "
                            f"ratio), got {scenario.damping_ratio!r}")
    if not (math.isfinite(scenario.slip_velocity) and scenario.slip_velocity > 0):
        raise ScenarioError(f"{where}slip_velocity must be > 0 m/s, got "
                            f"{scenario.slip_velocity!r}")
    _check_fault_specs(scenario.faults, where)
    b1, b2, b3 = scenario.envelope
    if not (b1 >= 0 and b2 > 0 and b3 > 0):
        raise ScenarioError(f"{where}envelope (b1, b2, b3) needs b1 >= 0, b2 > 0, b3 > 0, got "
                            f"{list(scenario.envelope)}")
    parse_terrain(scenario.terrain)  # a bad spec is named before any work
    if not (math.isfinite(scenario.power_layer) and scenario.power_layer >= 0):
        raise ScenarioError(f"{where}power_layer must be >= 0 (0: the paper's sig^mu), got "
                            f"{scenario.power_layer!r}")
    if scenario.zeta_epsilon is not None and not (math.isfinite(scenario.zeta_epsilon)
                                                  and scenario.zeta_epsilon > 0):
        raise ScenarioError(f"{where}zeta_epsilon must be > 0, got {scenario.zeta_epsilon!r}")
    check_hardware(scenario.sensors, scenario.estimator, scenario.actuators,
                   scenario.body.controller is None  # derived: checked again when known
                   or BodyLayer(scenario.body.controller) is not BodyLayer.NONE,
                   source or scenario.name)


def _check_fault_specs(faults: tuple[LegFaultSpec, ...], where: str) -> None:
    """Faults that contradict each other or themselves, each named (no robot needed)."""
    legs: dict[str, int] = {}
    locked: dict[str, int] = {}
    for i, spec in enumerate(faults):
        if spec.lock is not None:
            unused = [f"{key} = {getattr(spec, key)!r}" for key, default in
                      (("effectiveness", 1.0), ("bias", 0.0), ("ramp", 0.0))
                      if getattr(spec, key) != default]
            if unused:
                raise ScenarioError(
                    f"{where}faults[{i}] locks '{spec.lock}' and sets {', '.join(unused)}: a "
                    f"locked joint's torque is its brake's, so a lock takes only leg, onset "
                    f"and lock; give the loss of effectiveness as another [[faults]] entry")
            if spec.lock in locked:
                raise ScenarioError(f"{where}faults[{locked[spec.lock]}] and faults[{i}] both "
                                    f"lock joint '{spec.lock}'")
            locked[spec.lock] = i
        else:
            if spec.leg in legs:
                raise ScenarioError(f"{where}faults[{legs[spec.leg]}] and faults[{i}] are both "
                                    f"actuator faults on leg '{spec.leg}'; give one fault per "
                                    f"leg")
            legs[spec.leg] = i


def check_faults_on(scenario: RobotWalkScenario, robot: Robot) -> None:
    """Each fault's leg is the robot's and each lock a joint of that leg, else named."""
    for i, spec in enumerate(scenario.faults):
        if spec.leg not in robot.legs:
            raise ScenarioError(f"{scenario.name}: faults[{i}].leg = {spec.leg!r} is no leg of "
                                f"robot '{robot.name}'; legs: {', '.join(robot.legs)}")
        joints = robot.robot_leg(spec.leg).joints
        if spec.lock is not None and spec.lock not in joints:
            raise ScenarioError(f"{scenario.name}: faults[{i}].lock = {spec.lock!r} is not a "
                                f"joint of leg '{spec.leg}'; its joints: {', '.join(joints)}")


def load_robot_scenario(name_or_path: str | os.PathLike) -> RobotWalkScenario:
    """A bundled robot scenario by name, or a TOML file.

    Raises:
        ScenarioError: Unknown name (the bundled ones listed), bad TOML, bad keys.
    """
    text = str(name_or_path)
    path = Path(text)
    if text in robot_scenario_names():
        path = _bundled_folder() / f"{text}.toml"
    elif not path.exists():  # an existing file is read whatever its suffix
        raise ScenarioError(f"no robot scenario '{text}': no such file, and not a bundled "
                            f"one ({', '.join(robot_scenario_names())})")
    try:
        # bounded, a regular file, UTF-8: the one reader of input files (limits.py)
        data = tomllib.loads(read_text_file(path, "robot scenario file", ScenarioError))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return parse_robot_scenario(data, str(path.name))


# ---------------------------------------------------------------------- running
@dataclass
class WalkOutcome:
    """A walk and how it measured up.

    Attributes:
        scenario: What was run.
        run: The record (:class:`~uwrctl_pin.locomotion.loop.RobotRun`).
        metrics: The walk's metrics (JSON-ready), clearance included.
        success: Every target met.
        reasons: The targets missed (:class:`FailureReason`), first the decisive one.
    """

    scenario: RobotWalkScenario
    run: RobotRun
    metrics: dict[str, Any]
    success: bool
    reasons: list[FailureReason]


def scenario_robot(scenario: RobotWalkScenario) -> Robot:
    """The scenario's robot, standing (docs/robots.md).

    By name (the bundled crab, another bundled robot, a legged example-robot-data robot:
    :func:`~uwrctl_pin.robot.bundled.robot_by_name`) or a URDF path; its standing angles
    its own when they stand, else derived (:func:`~uwrctl_pin.locomotion.standing.stand_robot`),
    with the scenario's ``standing`` on top; its ``ballast`` added (:func:`ballast_for`).
    """
    return _ballasted(scenario)[0]


def _ballasted(scenario: RobotWalkScenario) -> tuple[Robot, float]:
    """(the scenario's robot, standing and ballasted; the ballast's mass [kg], resolved)."""
    if scenario.robot in CRAB_ROBOT_NAMES:
        robot = crab_robot(hip_spacing=scenario.hip_spacing)
    else:
        if scenario.hip_spacing != 1.0:
            raise ScenarioError(f"{scenario.name}: hip_spacing is the crab robot's; robot "
                                f"'{scenario.robot}' has none")
        path = Path(scenario.robot)
        # a URDF path by its suffix in any case (.urdf, .URDF), or any file that exists
        if path.suffix.lower() == ".urdf" or path.is_file():
            robot = load_robot(path)
        else:
            robot = robot_by_name(scenario.robot)
    try:
        robot = stand_robot(robot, scenario.standing)
    except UwrctlError as exc:
        raise ScenarioError(f"{scenario.name}: {exc}") from None
    mass = ballast_for(robot, scenario.density) if scenario.ballast == BALLAST_AUTO \
        else float(scenario.ballast)
    return robot.with_ballast(mass), mass


#: ``ballast = "auto"``: the weight less buoyancy this share of the (ballasted) weight, the
#: crab's own (34 % in seawater: 154 of 446 N), so a robot that floats presses its feet as
#: the bundled one does.
BALLAST_SHARE = 0.34
BALLAST_AUTO = "auto"


def ballast_for(robot: Robot, density: float, share: float = BALLAST_SHARE) -> float:
    """The least ballast [kg] that makes ``robot``'s weight less buoyancy ``share`` of its weight.

    ``(m + b) g - B = share (m + b) g``, B the buoyancy of its collision geometry
    (:func:`~uwrctl_pin.effects.current_limit.current_limit` at rest), so
    ``b = B / ((1 - share) g) - m``, or 0 where that is negative (a robot already heavy
    enough) or dry (``density = 0``). ``B = rho g V``, V the volume the links' collision
    shapes displace (:func:`~uwrctl_pin.effects.water.hydrodynamics_from_geometry`: the
    buoyancy the water effect applies, whatever the pose).
    """
    g = float(np.linalg.norm(robot.gravity))
    if density <= 0 or g <= 0 or robot.collision_model is None:
        return 0.0
    from ..effects.water import hydrodynamics_from_geometry

    volume = sum(r.volume for r in hydrodynamics_from_geometry(robot.model,
                                                               robot.collision_model))
    return max(0.0, density * volume / (1.0 - share) - robot.total_mass)  # B / g = rho V


def robot_gains(scenario: RobotWalkScenario, law: str) -> dict[str, float]:
    """The gains of ``law`` on the scenario's robot, before the scenario's own ``gains``.

    The walking gains :data:`ROBOT_GAINS` on every robot (their rule is beside them); a law
    without an entry there keeps its own defaults.
    """
    return dict(ROBOT_GAINS.get(law, {}))


def _controllers(scenario: RobotWalkScenario, robot: Robot) -> dict[str, Any]:
    b1, b2, b3 = scenario.envelope
    out = {}
    unknown = sorted(set(scenario.controllers) - set(robot.legs))
    if unknown:
        raise ScenarioError(f"{scenario.name}: controllers name unknown leg '{unknown[0]}'; "
                            f"legs: {', '.join(robot.legs)}")
    for name in robot.legs:
        law = scenario.controllers.get(name, scenario.controller)
        gains: dict[str, Any] = robot_gains(scenario, law) | dict(scenario.gains.get(law, {}))
        options: dict[str, Any] = {"anti_windup": scenario.anti_windup}
        if scenario.switching is not None:
            options["switching"] = scenario.switching
        cls = CONTROLLERS[law]
        if issubclass(cls, PPTController) and scenario.power_layer:
            gains.setdefault("power_layer", scenario.power_layer)
        if issubclass(cls, IntegralPPTSMC) and scenario.zeta_epsilon is not None:
            gains.setdefault("zeta_epsilon", scenario.zeta_epsilon)
        out[name] = CONTROLLERS[law](robot.leg(name),
                                     performance=ExponentialPerformance(b1, b2, b3),
                                     **options, **gains)
    return out


@dataclass(frozen=True)
class WalkSetup:
    """What a walk runs, built from its scenario before any tick (:func:`prepare_walk`).

    Attributes:
        scenario: The scenario with every derived value set (ballast, substeps, period,
            step height, sway and body layer): what the outcome reports.
        robot: The robot (standing, ballasted).
        plant: Its whole-robot plant (terrain, water, contacts).
        plan: The walk's plan (body path, footholds, each leg's joint references).
        controllers: Each leg's law, built as the scenario says.
        terrain: The terrain; ``water``: the water, or None dry.
        clearance: The legs' clearance measure, or None.
    """

    scenario: RobotWalkScenario
    robot: Robot
    plant: RobotPlant
    plan: Any
    controllers: Mapping[str, Any]
    terrain: Any
    water: Any
    clearance: Any


#: Scenario fields that do not enter a walk's plan's geometry: walks that differ only by
#: them share one (a robustness map's runs of one seabed, across its currents and laws; the
#: current's drag enters the feed-forward alone, tabulated per run: WalkPlan.with_water).
PLANLESS_FIELDS = frozenset({"name", "description", "current", "controller", "hold_path"})


def plan_key(scenario: RobotWalkScenario) -> str:
    """The scenario's fields that enter its plan, as one string (:data:`PLANLESS_FIELDS` out)."""
    fields = {k: v for k, v in scenario.to_dict().items() if k not in PLANLESS_FIELDS}
    return json.dumps(fields, sort_keys=True, default=str)


def _walk_contact(scenario: RobotWalkScenario, robot: Robot) -> Any:
    """The scenario's seabed contact, sized for the robot's weight shared by its feet."""
    g = float(np.linalg.norm(robot.gravity))
    return contact_sized_for_load(max(robot.total_mass * g / len(robot.legs), 1e-9),
                                  mu=scenario.mu, slip_velocity=scenario.slip_velocity,
                                  damping_ratio=scenario.damping_ratio,
                                  gravity=max(g, 1e-9), friction=Friction(scenario.friction))


def _with_substeps(scenario: RobotWalkScenario, robot: Robot, contact: Any,
                   still: Any = None) -> RobotWalkScenario:
    """The scenario with its plant's steps derived (:func:`plant_substeps`) if not given.

    ``still``: the robot's statics in still water (its submerged weight), or None.
    """
    if scenario.substeps is not None:
        return scenario
    return scenario.replace(substeps=plant_substeps(
        robot, contact, scenario.dt, density=scenario.density,
        submerged_weight=None if still is None else still.submerged_weight))


def prepare_walk(scenario: RobotWalkScenario, *, clearance_every: int = 5,
                 plans: MutableMapping[str, Any] | None = None) -> WalkSetup:
    """Everything a walk needs before its first tick, every default derived (docs/robots.md).

    :func:`run_robot_walk` runs it; a robot stack hosts its controllers
    (:mod:`uwrctl_pin.adapters.walk`). Raises what :func:`run_robot_walk` raises before
    the run. ``plans``: a cache of plans by :func:`plan_key` (read and filled): a plan is
    built from the robot, the gait, the command, the seabed and the water's density, never
    from the current (whose drag a cached plan's feed-forward takes again,
    ``WalkPlan.with_water``) or the law, and a run only reads it (``tests/test_robot_map.py``: a
    run on a cached plan is the run on its own, bit for bit).
    """
    check_scenario(scenario, scenario.name)  # also a scenario changed by replace()
    robot, ballast = _ballasted(scenario)
    if scenario.ballast == BALLAST_AUTO:  # the outcome says the mass that was added
        scenario = scenario.replace(ballast=ballast)
    mass = robot.total_mass
    g = float(np.linalg.norm(robot.gravity))
    contact = _walk_contact(scenario, robot)
    # The weight less buoyancy, computed once for the rules that read it (the plant's steps,
    # a crawl's period).
    still = None
    if scenario.density > 0 and (scenario.substeps is None or scenario.period is None):
        from ..effects.current_limit import current_limit

        still = current_limit(robot, 0.0, density=scenario.density)
    scenario = _with_substeps(scenario, robot, contact, still)
    # The work (ticks x substeps x joints) and memory (log, legs' models) estimated before
    # any leg model, plan or compiled loop is built (limits.py); the plan's nodes x legs
    # in plan_walk, before its first IK solve.
    check_robot_run(scenario.duration / scenario.dt, scenario.substeps or 1, len(robot.legs),
                    len(robot.joint_names), robot.nq, robot.nv, scenario.log_every,
                    ScenarioError, f"{scenario.name}: ")
    check_faults_on(scenario, robot)
    # Built before any work: legs inside each other at standing are a LegOverlapError.
    shapes = robot.collision_model is not None and robot.collision_model.ngeoms > 0
    clearance = LegClearance(robot) if clearance_every > 0 or shapes else None
    terrain = parse_terrain(scenario.terrain)
    water = (Water(density=scenario.density, current=ConstantCurrent(scenario.current))
             if scenario.density > 0 else None)
    _check_stable_step(scenario, mass * g / len(robot.legs), g, contact)
    plant = RobotPlant.from_robot(robot, terrain=terrain, water=water, contact=contact,
                                  substeps=scenario.substeps)
    _check_stable_friction(scenario, plant)
    gait = RobotGait(pattern=GaitPattern(scenario.gait), **{
        k: getattr(scenario, k) for k in ("period", "duty", "step_height")
        if getattr(scenario, k) is not None})
    command = BodyCommand(speed=scenario.speed, direction=math.radians(scenario.direction_deg),
                          yaw_rate=math.radians(scenario.turn_deg_s), height=scenario.height)
    key = plan_key(scenario) if plans is not None else ""
    if plans is not None and key in plans:
        plan, sway = plans[key]
        if water is not None:  # the feed-forward for this run's current
            plan = plan.with_water(plant.buoyancy, plant.water_force)
    else:
        plan, sway = walk_plan(scenario, robot, gait, command, terrain,
                               plant.buoyancy if water is not None else None,
                               still=still,
                               water_force=plant.water_force if water is not None else None,
                               inertia=plant.inertia)
        if plans is not None:
            plans[key] = (plan, sway)
    # What was derived is what the outcome's scenario says was run (walk_plan's rules).
    layer = scenario.body.controller or str(body_layer_for(
        plan.gait, sway, current_share(scenario, robot)))
    scenario = scenario.replace(period=plan.gait.period, step_height=plan.gait.step_height,
                                body=dataclasses.replace(
        scenario.body, sway=sway, controller=layer),
        hold_path=holds_path(scenario, robot, plan.gait, sway, layer))
    check_hardware(scenario.sensors, scenario.estimator, scenario.actuators,
                   BodyLayer(layer) is not BodyLayer.NONE, scenario.name)
    return WalkSetup(scenario=scenario, robot=robot, plant=plant, plan=plan,
                     controllers=_controllers(scenario, robot), terrain=terrain, water=water,
                     clearance=clearance)


def run_robot_stand(scenario: RobotWalkScenario, posture: Any = None) -> Any:
    """The scenario's robot standing still on every foot: its plant, contact and laws.

    A :class:`~uwrctl_pin.locomotion.hold.HoldPlan` (no scenario has a standing gait:
    ``speed = 0`` steps in place) over ``scenario.duration``, the plant's steps derived as
    a walk's (:func:`plant_substeps`), the body at rest on the
    terrain, or in ``posture`` (:class:`~uwrctl_pin.locomotion.posture.Posture`)
    into the scenario's current (along x without one). Returns the run
    (``simulate_robot``'s); the stands of docs/crab-robot.md ("Near the physical limit",
    "Posture into the current") and ``tests/test_current_posture.py``.
    """
    from ..locomotion.hold import HoldPlan, standing_on_terrain

    check_scenario(scenario, scenario.name)
    robot = scenario_robot(scenario)
    terrain = parse_terrain(scenario.terrain)
    contact = _walk_contact(scenario, robot)
    still = None
    if scenario.density > 0 and scenario.substeps is None:
        from ..effects.current_limit import current_limit

        still = current_limit(robot, 0.0, density=scenario.density)
    scenario = _with_substeps(scenario, robot, contact, still)
    water = (Water(density=scenario.density, current=ConstantCurrent(scenario.current))
             if scenario.density > 0 else None)
    plant = RobotPlant.from_robot(robot, terrain=terrain, contact=contact, water=water,
                                  substeps=scenario.substeps)
    q0 = standing_on_terrain(robot, terrain)
    if posture is not None:
        from ..locomotion.posture import postured_configuration

        flow = np.array([scenario.current[0], scenario.current[1], 0.0])
        direction = flow if np.linalg.norm(flow) > 0 else np.array([1.0, 0.0, 0.0])
        q0 = postured_configuration(robot, posture, direction, q0)
    plan = HoldPlan(robot, q0, buoyancy=plant.buoyancy(q0) if water is not None else None)
    return simulate_robot(robot, plan, _controllers(scenario, robot), plant,
                          scenario.duration, dt=scenario.dt, log_every=scenario.log_every,
                          integral_hold=scenario.stance_integral == StanceIntegral.HOLD)


def run_robot_walk(scenario: RobotWalkScenario, *, clearance_every: int = 5,
                   progress: Any = None, engine: Engine | str = Engine.AUTO,
                   plans: MutableMapping[str, Any] | None = None) -> WalkOutcome:
    """Run a walk and judge it (see the module docstring).

    Args:
        scenario: The walk.
        clearance_every: Measure the legs' clearance on every this many logged rows
            (0: not at all, as the robustness map, whose targets leave it out).
        progress: Called with the simulated time now and then.
        engine: The loop's engine (``simulate_robot``'s: "auto" runs it compiled when every
            part has a compiled form, as the bundled walks' parts have; "compiled",
            "python"); the one used is in ``run.info["engine"]`` and the metrics.
        plans: A cache of plans shared by walks that differ only by their current and
            law (:func:`prepare_walk`).
    """
    setup = prepare_walk(scenario, clearance_every=clearance_every, plans=plans)
    scenario, robot, plant, plan = setup.scenario, setup.robot, setup.plant, setup.plan
    terrain, water, clearance = setup.terrain, setup.water, setup.clearance
    faults, locks = [], []
    for spec in scenario.faults:
        if spec.lock is not None:
            locks.append(LockedJoint(spec.lock, spec.onset))
        else:
            faults.append(leg_fault(robot, spec.leg, spec.onset,
                                    effectiveness=spec.effectiveness, bias=spec.bias,
                                    ramp=spec.ramp))
    run = simulate_robot(robot, plan, dict(setup.controllers), plant,
                         scenario.duration, dt=scenario.dt, faults=faults, locks=locks,
                         feedforward=Feedforward(scenario.feedforward),
                         log_every=scenario.log_every, progress=progress,
                         landing=LandingCorrection(robot, plan, terrain,
                                                   hold_path=bool(scenario.hold_path))
                         if scenario.landing else None, engine=engine,
                         body=make_body(scenario.body, robot, plan, scenario.mu,
                                        plant.buoyancy if water is not None else None,
                                        dt=scenario.dt,
                                        water_force=plant.water_force if water is not None
                                        else None),
                         integral_hold=scenario.stance_integral == StanceIntegral.HOLD,
                         **hardware_parts(scenario.sensors, scenario.estimator,
                                          scenario.actuators, robot, scenario.name))
    if run.t.size < 2:
        # Diverged before its second log row (its first ticks): a diverged result with
        # nothing to measure, never an error (docs/errors.md).
        metrics = WalkMetrics(duration=0.0).as_dict()
    else:
        metrics = walk_metrics(robot=robot, t=run.t, q=run.q, v=run.v, tau=run.tau,
                               joint_velocity=run.joint_velocity, foot_force=run.foot_force,
                               foot_position=run.foot_position, stance=run.stance,
                               body_plan=run.body_plan, commanded=run.commanded,
                               error=run.error, bound=run.bound, legs=run.legs,
                               clearance=clearance if clearance_every > 0 else None,
                               clearance_every=max(clearance_every, 1),
                               current=scenario.current if scenario.density > 0 else None,
                               control_torque=run.control_torque, control_dt=run.dt,
                               foot_target=plan.foot_targets(run.t)).as_dict()
    # The pairs left out of the clearance because they touch at standing (a leg's link on
    # the body), counted and named: the clearance says nothing about them.
    metrics["clearance_excluded"] = [] if clearance is None else [
        {"pair": e.pair.label(), "reason": e.reason, "distance": e.distance}
        for e in clearance.excluded]
    for key in ("max_roll", "max_pitch", "heading_drift", "heading_drift_max"):
        value = metrics.get(key)
        metrics[f"{key}_deg"] = None if value is None else math.degrees(value)
    # Judged against the whole command, also when the run stopped early.
    metrics["scenario_distance"] = scenario.speed * max(
        scenario.duration - scenario.settle - 0.5 * BodyCommand().ramp, 0.0)
    # The distance's share is judged only on a commanded distance the body's sway and
    # the feet's slip (a few mm) cannot swamp: below MIN_JUDGED_DISTANCE it is not judged.
    commanded = metrics.get("commanded_distance")
    metrics["distance_judged"] = bool(commanded is not None
                                      and commanded >= MIN_JUDGED_DISTANCE)
    metrics["distance_note"] = None if metrics["distance_judged"] else (
        f"not judged: commanded distance {commanded or 0.0:.3g} m below "
        f"{MIN_JUDGED_DISTANCE:g} m")
    metrics["drift"] = drift(metrics)
    metrics["drift_limit"] = scenario.targets.drift_limit(commanded)
    metrics["margin"] = dict(run.margin)
    metrics["kept"] = run.kept
    metrics["stop"] = str(run.stop)
    metrics["ended_at"] = run.ended_at
    metrics["real_time_factor"] = run.info["real_time_factor"]
    metrics["engine"] = run.info["engine"]
    metrics["body"] = run.info.get("body")
    # With sensors or drives: the sections and what the drives deliver (the metrics of the
    # command above, on the delivered torque; docs/hardware-robot.md).
    metrics["hardware"] = run.info.get("hardware")
    metrics["imu"] = run.info.get("imu")
    metrics["delivered"] = None
    if run.delivered_torque is not None and run.delivered_torque.shape[0] > 1:
        metrics["delivered"] = actuator_metrics(robot, run.delivered_torque, run.dt,
                                                legs=run.legs)
    metrics["plan_seconds"] = getattr(plan, "precompute_seconds", None)
    metrics["current_limit"] = _standing_limit(scenario, robot, terrain)
    reasons = judge(scenario, run, metrics)
    return WalkOutcome(scenario, run, json_ready(metrics), not reasons, reasons)


def _standing_limit(scenario: RobotWalkScenario, robot: Robot, terrain: Any
                    ) -> dict[str, Any] | None:
    """The robot's physical limit standing in the walk's current (None dry or still).

    :func:`~uwrctl_pin.effects.current_limit.current_limit` on every foot: a walk lifts
    feet, so this is the most the current may be, not what it may walk in.
    """
    speed = math.hypot(scenario.current[0], scenario.current[1])
    if scenario.density <= 0 or speed <= 0 or robot.collision_model is None \
            or robot.collision_model.ngeoms == 0:
        return None
    from ..effects.current_limit import current_limit

    limit = current_limit(robot, speed, direction=scenario.current, density=scenario.density,
                          mu=scenario.mu, terrain=terrain)
    return {"speed": speed, "critical": limit.critical, "limited_by": str(limit.limited_by),
            "drag": limit.drag, "friction": limit.friction,
            "beyond": bool(speed > limit.critical)}


#: The sway a crawl gets when its body must move to keep the CoM inside each swing's
#: support polygon (:func:`walk_plan`): half the polygon's inradius as margin.
DEFAULT_SWAY = 0.5
#: A swing's static margin under this share of the standing height h is too little
#: without sway (a crawl on four legs: under 1 cm on every example-robot-data quadruped,
#: its CoM on a diagonal; 14-15 cm on the crab and the hexapod of tests/data).
SWAY_MARGIN_SHARE = 0.1
#: The share of the feet's friction a crawl's sway may spend accelerating the body and
#: the water it moves (:func:`walk_plan`); the rest holds the stance legs' own forces and
#: the swing's reaction. In air go1's crawl at its pendulum period spends 0.49 of it and
#: walks 30 s (docs/robots.md).
SWAY_FRICTION_SHARE = 0.5
#: The crawl's period is rescaled until its sway's peak is within the limit to this
#: share, at most this many times (:func:`walk_plan`).
SWAY_PERIOD_TOLERANCE = 0.02
SWAY_PERIOD_ITERATIONS = 8


def current_share(scenario: RobotWalkScenario, robot: Robot, terrain: Any = None) -> float:
    """The tangential force the feet must hold standing in the scenario's current, over the
    friction they can hold (``CurrentLimit.tangential / friction``): 0 dry or in still water.

    ``terrain``: the ground under the body (default flat: the current's share alone, what
    :func:`body_layer_for`'s rule reads; a rough seabed's normal under the body at one
    point is not its mean slope: crab-robot-rough's 0.3 m/s current takes 18 % of the
    friction on flat ground, 34 % with the seabed's local slope at its start).
    """
    speed = float(np.linalg.norm(scenario.current[:2]))
    if scenario.density <= 0 or speed == 0.0:
        return 0.0
    from ..effects.current_limit import current_limit

    limit = current_limit(robot, speed, direction=tuple(scenario.current),
                          density=scenario.density, mu=scenario.mu, terrain=terrain)
    return limit.tangential / limit.friction if limit.friction > 0 else math.inf


def body_layer_for(gait: RobotGait, sway: float, current_share: float = 0.0) -> BodyLayer:
    """The body layer a walk gets by default (``[body] controller`` not given).

    ``qp`` where the plan's static stance torques cannot carry the walk, since there the
    body is moved by the feet's forces: where it sways (a crawl on four legs), where its
    gait is dynamic (at most two feet stand at some phase,
    :func:`~uwrctl_pin.locomotion.gait.least_stance`: the trot), and where its feet swing
    at :data:`BODY_LAYER_SWING_RATIO` times the body's speed or faster (``beta / (1 -
    beta)``, the stride over the swing: 5 on a six-legged wave), whose swings' reactions
    (in water their drag and added mass) the stance feet must hold; and where a current
    takes :data:`BODY_LAYER_CURRENT_SHARE` of the feet's friction or more
    (``current_share``, :func:`current_share`), since there the feet's forces must stay
    inside their cones against the drag, which the joint laws' own distribution does not
    see. Else ``none``: the tripod and the ripple of six legs (1.5 and 2 times) in still
    water or a weak current, every bundled crab scenario.
    """
    dynamic, fast = _gait_kinds(gait)
    strong = current_share >= BODY_LAYER_CURRENT_SHARE
    return BodyLayer.QP if sway > 0 or dynamic or fast or strong else BodyLayer.NONE


def _gait_kinds(gait: RobotGait) -> tuple[bool, bool]:
    """(dynamic, fast) of a resolved gait: at most two feet stand at some phase
    (:func:`~uwrctl_pin.locomotion.gait.least_stance`), its feet swing at
    :data:`BODY_LAYER_SWING_RATIO` times the body's speed or faster (``beta / (1 - beta)``)."""
    duty = float(gait.duty or 0.0)
    return (least_stance(gait.offsets or {}, duty) <= 2,
            duty >= BODY_LAYER_SWING_RATIO / (1.0 + BODY_LAYER_SWING_RATIO))


def holds_path(scenario: RobotWalkScenario, robot: Robot, gait: RobotGait | None = None,
               sway: float = 0.0, layer: str | None = None) -> bool:
    """Whether the walk holds its planned path against its drift: ``scenario.hold_path``
    when given, else the rule.

    The landing correction's path hold (:class:`~uwrctl_pin.locomotion.landing.
    LandingCorrection`), in a current that takes :data:`BODY_LAYER_CURRENT_SHARE` of the
    feet's friction or more (:func:`current_share`): there the stance feet slip whenever
    the seabed under them holds less than the drag, and the body, without the hold, stays
    where it was carried. Measured on the crab's tripod across 0.9 x its critical current,
    2 cm rough seabed, seeds 1-3, 30 s: 0.02-0.07 m downstream with it, 0.11-0.29 m
    without (docs/crab-robot/current.md). And where the feet swing at
    :data:`BODY_LAYER_SWING_RATIO` times the body's speed or faster with the body layer on
    (``layer``: a six-legged wave), whose swings' reactions turn the body: the hexapod of
    tests/data walking its wave in seawater turned 6.2 / 5.3 deg without it (nonsingular /
    integral), 2.8 / 2.5 deg with it (docs/robots.md). Not on a walk that sways (``sway`` >
    0, a crawl on four legs) or whose gait is dynamic (``gait``, resolved: a trot): tried
    there in still water, the hold turned anymal's crawl 53 deg and its trot 82 deg and
    lost solo12's crawl an envelope (docs/crab-robot.md, "Drift").
    """
    if scenario.hold_path is not None:
        return bool(scenario.hold_path)
    if sway > 0.0:
        return False
    fast = False
    if gait is not None and gait.offsets is not None and gait.duty is not None:
        dynamic, swings_fast = _gait_kinds(gait)
        if dynamic:
            return False
        fast = swings_fast and layer not in (None, str(BodyLayer.NONE))
    return fast or current_share(scenario, robot) >= BODY_LAYER_CURRENT_SHARE


#: A walk in a current whose drag takes this share of the feet's friction or more gets the
#: body layer by default (:func:`body_layer_for`). Measured on the crab's tripod across
#: 0.9 of its critical current (a share of 0.81), 30 s, 2 cm rough seabed, seeds 1-2, both
#: laws: without the layer it drifted 0.72-1.06 m downstream, turned up to 7.5 deg and
#: walked 92-97 % of its command; with it 0.54-0.58 m, 2.0-2.6 deg, 99 %
#: (docs/crab-robot/current.md).
BODY_LAYER_CURRENT_SHARE = 0.25


#: A gait whose feet swing at this many times the body's speed or faster (the stride over
#: the swing, ``beta / (1 - beta)``) gets the body layer by default (:func:`body_layer_for`).
#: Measured on the hexapod of tests/data (legs horizontal at zero), its wave (5 times) in
#: seawater sideways at 0.1 m/s, 30 s, the nonsingular law: with the plan's static stance
#: torques it fell behind (76 %) and drifted 10.7 cm in 15 s; with the body layer 94 %,
#: 1.1 cm. Its tripod (1.5 times) meets every target either way.
BODY_LAYER_SWING_RATIO = 3.0


def walk_plan(scenario: RobotWalkScenario, robot: Robot, gait: RobotGait,
              command: BodyCommand, terrain: Any, buoyancy: Any = None,
              still: Any = None, water_force: Any = None, inertia: Any = None
              ) -> tuple[Any, float]:
    """(plan, sway share): the walk's plan, its sway and a swaying crawl's period derived.

    * **Sway** (``[body] sway`` not given): :data:`DEFAULT_SWAY` when the gait lifts one
      leg at a time and, unswayed, a swing's static margin (``WalkPlan.stability_margins``
      at its middle) is under :data:`SWAY_MARGIN_SHARE` of the standing height (a crawl
      on four legs, whose CoM lies on a diagonal); else none (six legs keep five feet
      around it).
    * **Body layer** (``[body] controller`` not given, :func:`run_robot_walk`):
      :func:`body_layer_for`.
    * **Period of a swaying crawl** (``period`` not given): the sway moves the body a
      few centimetres between two swings' middles, a quarter period apart, and the feet
      must push it there: its peak acceleration a over the walk is held within
      :data:`SWAY_FRICTION_SHARE` of what the feet's friction can give the body,
      ``mu W_sub / (m + m_A)`` (W_sub the weight less buoyancy, m_A the base's larger
      horizontal added mass, ``CurrentLimit.added_mass``; in air ``mu g``). In seawater
      go1 presses with 45 % of its weight and pushes 141 % of its mass (5.3 kg of water
      sideways). Beyond it the period is lengthened by ``sqrt(a / limit)`` (a ~ 1 / T^2
      at a given sway) and the walk planned again, until the peak is within the limit
      (:data:`SWAY_PERIOD_TOLERANCE`): a longer period moves the footholds, and with them
      the sway's targets, so one rescaling can fall short. go1's crawl at its pendulum
      period (1.01 s) plans a = 2.42 m/s^2, within the 2.45 m/s^2 of air; in seawater
      the limit is 0.78 m/s^2 and T = 1.79 s. Without the added mass (0.5 mu g W_sub / W,
      1.10 m/s^2, T = 1.51 s) go1's seawater crawl lost an envelope at 12.7 s and a1's
      (T = 1.70 s) tipped at 6.5 s; with it both walk 30 s (docs/robots.md).
    """
    sway = scenario.body.sway
    kwargs = dict(grid=scenario.grid, settle=scenario.settle, dt=scenario.dt,
                  buoyancy=buoyancy, water_force=water_force, inertia=inertia)
    if sway is None:
        if GaitPattern(scenario.gait) is not GaitPattern.WAVE:
            return plan_walk(robot, gait, command, terrain, scenario.duration, **kwargs), 0.0
        flat = plan_walk(robot, gait, command, terrain, scenario.duration, **kwargs)
        mids = np.concatenate([0.5 * (f.liftoff + f.touchdown)
                               for f in flat.footholds.values()])
        from ..locomotion.gait import standing_height

        least = SWAY_MARGIN_SHARE * standing_height(robot, robot.standing_configuration())
        if not (mids.size and float(flat.stability_margins(mids).min()) < least):
            return flat, 0.0
        sway = DEFAULT_SWAY
    plan = plan_walk(robot, gait, command, terrain, scenario.duration, sway=sway, **kwargs)
    if sway <= 0.0 or scenario.period is not None or plan.body.sway is None:
        return plan, sway
    g = float(np.linalg.norm(robot.gravity))
    mass = robot.total_mass
    pressing, inertia = mass * g, mass
    if scenario.density > 0:
        if still is None:
            from ..effects.current_limit import current_limit

            still = current_limit(robot, 0.0, density=scenario.density)
        # the feet press with the weight less buoyancy, and the body they push carries
        # the water it moves (the larger horizontal added mass: the sway is sideways and
        # fore-aft)
        pressing = still.submerged_weight
        inertia = mass + max(still.added_mass[0], still.added_mass[1])
    limit = SWAY_FRICTION_SHARE * scenario.mu * pressing / inertia if inertia > 0 else 0.0
    if not limit > 0:
        return plan, sway
    # A longer period moves the footholds (a longer stride at the same speed), so the
    # sway's targets and its peak change too: rescale until the peak is within the limit.
    for _ in range(SWAY_PERIOD_ITERATIONS):
        peak = plan.body.sway.peak_acceleration(until=scenario.duration)
        if peak <= limit * (1.0 + SWAY_PERIOD_TOLERANCE):
            break
        period = float(plan.gait.period or 0.0)  # resolved by plan_walk: always set
        slower = dataclasses.replace(gait, period=period * math.sqrt(peak / limit))
        plan = plan_walk(robot, slower, command, terrain, scenario.duration, sway=sway,
                         **kwargs)
    return plan, sway


def plant_substeps(robot: Robot, contact: Any, dt: float, density: float = 0.0,
                   submerged_weight: float | None = None) -> int:
    """RK4 steps per control tick for a robot's plant, from its contact's modes.

    The modes s are :func:`~uwrctl_pin.effects.contact.contact_modes` of the standing robot
    with every foot loaded by the submerged weight over half its feet (a trot's or a
    tripod's stance; a crawl's sway puts about as much on one foot). The rule: the least n
    for which, with h = dt / n, every mode is inside RK4's stability interval (``|s| h <=
    RK4_STABILITY``) and every oscillating one (complex s) within its accuracy bound
    (``|s| h <= RK4_ACCURACY``). Over-damped modes only need stability: they decay within
    a few steps either way.

    Measured: go1 in air standing has an over-damped mode at 5,550 rad/s (its light
    calves on the loaded Hunt-Crossley damping); integrated in one step of 1 ms its joint
    velocities disagreed with its positions by up to 0.66 rad/s and its crawl lost an
    envelope at 2.3 s; in the two steps the rule gives, it crawls 30 s
    (docs/body-layer.md). The crab in seawater: one step (652 rad/s over-damped, 339
    rad/s oscillating), as before the rule.
    """
    from ..effects.contact import contact_modes, foot_effective_mass
    from ..effects.current_limit import current_limit

    model = robot.model
    ids = [model.getFrameId(robot.legs[name].foot) for name in robot.legs]
    up = -np.asarray(robot.gravity, dtype=float)
    norm = float(np.linalg.norm(up))
    if norm == 0.0:
        return 1  # weightless: no load on the contact, no contact mode
    up /= norm
    offsets = np.array([-robot.foot_radius(name) * up for name in robot.legs])
    q = robot.standing_configuration()
    resolved = contact.for_foot(foot_effective_mass(model, ids, offsets, q))
    weight = robot.total_mass * norm
    if submerged_weight is not None:
        weight = submerged_weight
    elif density > 0:
        weight = current_limit(robot, 0.0, density=density).submerged_weight
    if not weight > 0:
        return 1  # it floats: no load on the contact
    loads = np.full(len(ids), weight / math.ceil(len(ids) / 2))
    modes = contact_modes(model, ids, resolved, loads, offsets, q)
    size = np.abs(modes)
    oscillating = np.abs(modes.imag) > 1e-9 * np.maximum(size, 1e-300)
    need = max(float(size.max(initial=0.0)) / RK4_STABILITY,
               float(size[oscillating].max(initial=0.0)) / RK4_ACCURACY)
    return max(1, math.ceil(need * dt - 1e-9))


def _check_stable_step(scenario: RobotWalkScenario, load: float, g: float,
                       contact: Any) -> None:
    """Refuse an RK4 step the plant cannot integrate stably (before any work).

    The stiffest mode the walk's plant integrates is a foot's contact under its share of
    the weight: linearised stiffness ``e W / delta0`` on the mass ``W / g``, so
    ``omega = sqrt(e g / delta0)`` (121 rad/s for the sized contact's 1 mm under 9.81
    m/s^2); RK4 holds it while ``omega h <= RK4_STABILITY`` (h = dt / substeps <= 23 ms).
    """
    if not (load > 0 and g > 0):
        return  # weightless: no contact load, no contact mode
    penetration = (load / contact.stiffness) ** (1.0 / contact.exponent)
    omega = math.sqrt(contact.exponent * g / penetration)
    _refuse_unstable_step(scenario, omega, f"its feet's contact mode, {omega:.3g} rad/s: "
                          f"RK4 needs omega h <= {RK4_STABILITY:g}")


def _refuse_unstable_step(scenario: RobotWalkScenario, rate: float, mode: str) -> None:
    """The one refusal of an RK4 step beyond ``RK4_STABILITY / rate`` (``mode`` says why)."""
    h = scenario.dt / (scenario.substeps or 1)
    if rate * h > RK4_STABILITY:
        raise ScenarioError(
            f"{scenario.name}: dt = {scenario.dt:.4g} s with substeps = {scenario.substeps} "
            f"is an RK4 step of {h:.4g} s, beyond the {RK4_STABILITY / rate:.3g} s the "
            f"plant integrates stably ({mode}); lower dt or raise substeps")


def drift(metrics: Mapping[str, Any]) -> float:
    """The walk's judged drift [m], the largest over the run of its parts.

    Its lateral drift, its drift along the current (downstream) and, for a command in
    place, its position drift.
    """
    commanded = metrics.get("commanded_distance") or 0.0
    parts = [abs(metrics.get("lateral_drift_max") or 0.0),
             max(metrics.get("current_drift_max") or 0.0, 0.0)]
    if commanded < MIN_JUDGED_DISTANCE:
        parts.append(metrics.get("position_drift_max") or 0.0)
    return max(parts)


def _check_stable_friction(scenario: RobotWalkScenario, plant: RobotPlant) -> None:
    """Refuse an RK4 step the anchored friction's fastest mode cannot take (before the run).

    The lightest foot (effective mass m_f, :attr:`RobotPlant.foot_mass`) on the anchor's
    spring-damper: ``m_f s^2 + d_t s + k_t = 0``, critically damped by the rule
    (:meth:`~uwrctl_pin.effects.contact.ContactModel.tangential_law`), so
    ``|s| = sqrt(k_t / m_f)`` (555 rad/s on the crab, m_f = 0.362 kg: steps up to 5.0 ms).
    """
    if plant.contact.friction is not Friction.ANCHOR or plant.foot_mass is None:
        return
    kt, dt = plant.contact.tangential_law()
    rate = tangential_mode_rate(kt, dt, plant.foot_mass)
    _refuse_unstable_step(scenario, rate, f"its lightest foot, {plant.foot_mass:.3g} kg, on "
                          f"the anchored friction's spring-damper: {rate:.3g} rad/s, RK4 "
                          f"needs |s| h <= {RK4_STABILITY:g}")


def judge(scenario: RobotWalkScenario, run: RobotRun, metrics: Mapping[str, Any]
          ) -> list[FailureReason]:
    """The targets a walk missed, the decisive one first."""
    targets = scenario.targets
    reasons = []
    if run.stop == StopReason.DIVERGED:
        reasons.append(FailureReason.DIVERGED)
    if targets.envelopes and not run.kept:
        reasons.append(FailureReason.ENVELOPE)
    tilt = max(metrics["max_roll_deg"] or 0.0, metrics["max_pitch_deg"] or 0.0)
    if tilt > targets.max_tilt_deg:
        reasons.append(FailureReason.TIP_OVER)
    if (metrics["slip_mean"] or 0.0) > targets.max_slip:
        reasons.append(FailureReason.SLIP)
    # No share judged when (almost) nothing was commanded yet (a run that ends within the
    # settle time or the speed's ramp): metrics["distance_note"] says so.
    ratio = metrics["distance_ratio"]
    if scenario.speed > 0 and metrics.get("distance_judged") and ratio is not None \
            and ratio < targets.distance_ratio:
        reasons.append(FailureReason.FALL_BEHIND)
    if drift(metrics) > targets.drift_limit(metrics.get("commanded_distance")):
        reasons.append(FailureReason.DRIFT)
    if abs(metrics.get("heading_drift_max_deg") or 0.0) > targets.max_heading_deg:
        reasons.append(FailureReason.HEADING)
    if (metrics["height_error_max"] or 0.0) > targets.height_error:
        reasons.append(FailureReason.HEIGHT)
    clearance = metrics.get("clearance")
    if targets.clearance and clearance is not None \
            and (clearance["clearance_min"] is None or clearance["clearance_min"] <= 0):
        reasons.append(FailureReason.COLLISION)
    return reasons
