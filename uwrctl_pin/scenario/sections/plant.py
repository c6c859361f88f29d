"""The ``[plant]`` section of a scenario: which engine integrates the leg, and how.

```toml
[plant]
engine = "mujoco"         # "pinocchio" (RK4 on Pinocchio, the default plant) or "mujoco"
integrator = "rk4"        # mujoco: rk4 | euler | implicit | implicitfast; pinocchio: rk4
timestep = 0.001          # engine step [s]; divides simulation.dt (default dt / substeps)
joint_dynamics = true     # the URDF's joint damping and friction on both engines
joint_limits = false      # mujoco: enforce the URDF position limits
seabed = -0.35            # mujoco: seabed plane height [m] (MuJoCo's own contact)
seabed_velocity = [0.0, 0.0, 0.0]  # mujoco: a treadmill's surface velocity [m/s]

[plant.foot]              # mujoco, with seabed: the contact sphere
frame = "tibia"           # a frame of the leg
offset = [0.3, 0.0, 0.0]  # sphere centre in that frame [m]
radius = 0.02             # [m]
friction = 0.5
```

The section only parses and wires; the physics is in :mod:`uwrctl_pin.plants.mujoco`
and :mod:`uwrctl_pin.sim.plant`. With MuJoCo's seabed, effects named in
``replace_effects`` (default ``["contact"]``: the compliant seabed of a ``[contact]``
section) are left out, so the foot does not meet two grounds.
"""

from __future__ import annotations

import dataclasses
import math
from enum import StrEnum
from typing import Any

from ...exceptions import ParameterError, ScenarioError
from ...legs.leg import Leg
from ...plants.base import Plant
from ...plants.effect import PlantEffect
from ...plants.mujoco import INTEGRATORS, FootContact, MujocoPlant
from ...plants.pinocchio import PinocchioPlant
from ..tables import check_keys
from ..world import WorldSpec

__all__ = ["PlantSpec", "PlantEngine", "ENGINES", "parse_plant_section"]

#: Engine name -> integrators it offers (the first is the default).
class PlantEngine(StrEnum):
    """What integrates the plant: Pinocchio RK4 (the default) or MuJoCo."""

    PINOCCHIO = "pinocchio"
    MUJOCO = "mujoco"


ENGINES: dict[str, tuple[str, ...]] = {
    PlantEngine.PINOCCHIO: ("rk4",),
    PlantEngine.MUJOCO: tuple(INTEGRATORS),
}

_KEYS = {"engine", "integrator", "timestep", "joint_dynamics", "joint_limits", "seabed",
         "foot", "replace_effects", "seabed_velocity"}
_FOOT_KEYS = {"frame", "offset", "radius", "friction"}


@dataclasses.dataclass(frozen=True)
class PlantSpec(WorldSpec):
    """A validated ``[plant]`` section.

    Attributes:
        engine: "pinocchio" or "mujoco".
        integrator: The engine's integrator (None: the engine's first).
        timestep: Engine step [s], or None for ``simulation.dt / simulation.substeps``.
        joint_dynamics: Apply the URDF's joint damping and friction.
        joint_limits: MuJoCo only: enforce position limits.
        seabed: MuJoCo only: seabed height [m] or None.
        foot: MuJoCo only: the contact sphere.
        replace_effects: Names of effects MuJoCo's seabed replaces.
        seabed_velocity: MuJoCo only: the seabed's velocity (a treadmill) [m/s].
    """

    engine: str = "pinocchio"
    integrator: str | None = None
    timestep: float | None = None
    joint_dynamics: bool = True
    joint_limits: bool = False
    seabed: float | None = None
    foot: FootContact | None = None
    replace_effects: tuple[str, ...] = ("contact",)
    seabed_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    section = "plant"

    def __post_init__(self) -> None:
        engine, integrator, timestep = self.engine, self.integrator, self.timestep
        if engine not in ENGINES:
            raise ParameterError(f"unknown plant engine {engine!r}; choose from "
                                 f"{', '.join(ENGINES)}")
        integrator = integrator or ENGINES[engine][0]
        if integrator not in ENGINES[engine]:
            raise ParameterError(f"engine {engine!r} has no integrator {integrator!r}; choose "
                                 f"from {', '.join(ENGINES[engine])}")
        if timestep is not None and not (isinstance(timestep, int | float)
                                         and not isinstance(timestep, bool)
                                         and math.isfinite(timestep) and timestep > 0):
            raise ParameterError(f"plant timestep must be a time > 0 s, got {timestep!r}")
        if engine == "pinocchio" and (self.joint_limits or self.seabed is not None
                                      or self.foot is not None):
            raise ParameterError("joint_limits, seabed and foot are MuJoCo options "
                                 "(engine = \"mujoco\")")
        if self.seabed is not None and self.foot is None:
            raise ParameterError("a [plant] seabed needs a [plant.foot] (frame, offset, radius)")
        velocity = tuple(float(x) for x in self.seabed_velocity)
        if len(velocity) != 3 or not all(map(math.isfinite, velocity)):
            raise ParameterError(f"seabed_velocity must be 3 finite numbers [m/s], got "
                                 f"{self.seabed_velocity!r}")
        # A frozen dataclass normalises its own fields once, here (the values are checked).
        normal = {"integrator": integrator,
                  "timestep": None if timestep is None else float(timestep),
                  "joint_dynamics": bool(self.joint_dynamics),
                  "joint_limits": bool(self.joint_limits),
                  "seabed": None if self.seabed is None else float(self.seabed),
                  "replace_effects": tuple(self.replace_effects), "seabed_velocity": velocity}
        for name, value in normal.items():
            object.__setattr__(self, name, value)

    def substeps(self, settings: Any) -> int:
        """Engine steps per control period."""
        if self.timestep is None:
            return int(settings.substeps)
        ratio = settings.dt / self.timestep
        substeps = int(round(ratio))
        if substeps < 1 or abs(substeps - ratio) > 1e-9 * ratio:
            raise ParameterError(f"plant timestep {self.timestep} s does not divide the control "
                                 f"period dt = {settings.dt} s")
        return substeps

    def make_plant(self, leg: Leg, effects: list[PlantEffect], settings: Any,
                   actuated: list[str] | None, plant_options: dict[str, Any]) -> Plant:
        """The plant of this engine with the world's effects."""
        substeps = self.substeps(settings)
        if self.engine == "pinocchio":
            # The same plant as the default one (no [plant]): one meaning for one name.
            return PinocchioPlant(leg, effects=list(effects), substeps=substeps,
                                  actuated=actuated, joint_dynamics=self.joint_dynamics,
                                  **plant_options)
        if self.seabed is not None:
            effects = [e for e in effects if e.name not in self.replace_effects]
        integrator = self.integrator or ENGINES[self.engine][0]
        return MujocoPlant(leg, effects=effects, integrator=integrator, substeps=substeps,
                           actuated=actuated, seabed=self.seabed, foot=self.foot,
                           seabed_velocity=self.seabed_velocity,
                           joint_limits=self.joint_limits, joint_dynamics=self.joint_dynamics,
                           **plant_options)

    def to_table(self) -> dict[str, Any]:
        """The section as a TOML table."""
        table: dict[str, Any] = {"engine": self.engine, "integrator": self.integrator}
        if self.timestep is not None:
            table["timestep"] = self.timestep
        table["joint_dynamics"] = self.joint_dynamics
        if self.engine == "mujoco":
            table["joint_limits"] = self.joint_limits
        if self.seabed is not None:
            table["seabed"] = self.seabed
            table["replace_effects"] = list(self.replace_effects)
            if any(self.seabed_velocity):
                table["seabed_velocity"] = list(self.seabed_velocity)
        if self.foot is not None:
            table["foot"] = self.foot_table()
        return table

    def foot_table(self) -> dict[str, Any] | None:
        """The ``[plant.foot]`` sub-table, or None."""
        if self.foot is None:
            return None
        return {"frame": self.foot.frame, "offset": list(self.foot.offset),
                "radius": self.foot.radius, "friction": self.foot.friction}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {"section": self.section, **self.to_table()}


def _bool(table: dict[str, Any], key: str, default: bool, source: str) -> bool:
    value = table.get(key, default)
    if not isinstance(value, bool):
        raise ScenarioError(f"{source}: [plant] {key} must be true or false, got {value!r}")
    return value


def _number(value: Any, key: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{source}: [plant] {key} must be a number, got {value!r}")
    return float(value)


def _velocity(value: Any, source: str) -> tuple[float, float, float]:
    if not (isinstance(value, list) and len(value) == 3):
        raise ScenarioError(f"{source}: [plant] seabed_velocity must be 3 numbers [m/s], got "
                            f"{value!r}")
    x, y, z = (_number(x, "seabed_velocity", source) for x in value)
    return x, y, z


def parse_plant_section(table: dict[str, Any], source: str) -> PlantSpec:
    """Parse and validate a ``[plant]`` table (every unknown key or bad value named)."""
    check_keys(table, _KEYS, "plant", source)
    foot = None
    if "foot" in table:
        foot_table = table["foot"]
        if not isinstance(foot_table, dict):
            raise ScenarioError(f"{source}: [plant.foot] must be a table")
        check_keys(foot_table, _FOOT_KEYS, "plant.foot", source)
        if "frame" not in foot_table:
            raise ScenarioError(f"{source}: [plant.foot] needs a frame; allowed in "
                                f"[plant.foot]: {', '.join(sorted(_FOOT_KEYS))}")
        try:
            foot = FootContact(
                frame=foot_table["frame"], offset=tuple(foot_table.get("offset", (0, 0, 0))),
                radius=foot_table.get("radius", 0.02), friction=foot_table.get("friction", 0.5))
        except (ParameterError, TypeError, ValueError) as exc:
            raise ScenarioError(f"{source}: [plant.foot]: {exc}") from None
    engine = table.get("engine", "pinocchio")
    integrator = table.get("integrator")
    for key, value in (("engine", engine), ("integrator", integrator)):
        if value is not None and not isinstance(value, str):
            raise ScenarioError(f"{source}: [plant] {key} must be a string, got {value!r}")
    replace = table.get("replace_effects", ["contact"])
    if not (isinstance(replace, list) and all(isinstance(x, str) for x in replace)):
        raise ScenarioError(f"{source}: [plant] replace_effects must be a list of effect names")
    try:
        return PlantSpec(
            engine=engine, integrator=integrator,
            timestep=None if "timestep" not in table
            else _number(table["timestep"], "timestep", source),
            joint_dynamics=_bool(table, "joint_dynamics", True, source),
            joint_limits=_bool(table, "joint_limits", False, source),
            seabed=None if "seabed" not in table else _number(table["seabed"], "seabed", source),
            foot=foot, replace_effects=tuple(replace),
            seabed_velocity=_velocity(table.get("seabed_velocity", [0.0, 0.0, 0.0]), source))
    except ParameterError as exc:
        raise ScenarioError(f"{source}: [plant]: {exc}") from None
