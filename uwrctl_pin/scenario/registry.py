"""The one registry of world sections: TOML section name -> parser, listed explicitly.

The registry imports the sections; a section imports only :mod:`.world` (the contract), so
there is no circle and no import by string. A user's own section is added with
:func:`register_section` before the scenario is parsed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..exceptions import ScenarioError
from .sections.hardware import parse_actuators, parse_estimator, parse_sensors
from .sections.plant import parse_plant_section
from .sections.walking import parse_contact, parse_gait, parse_rig
from .sections.water import parse_water
from .world import WorldSpec, bind_world

__all__ = ["SECTIONS", "register_section", "section_names", "parse_world"]

#: Section name -> parser ``(table, source) -> WorldSpec``, in the order sections are built.
SECTIONS: dict[str, Callable[[dict[str, Any], str], WorldSpec]] = {
    "water": parse_water,
    "gait": parse_gait,
    "contact": parse_contact,
    "rig": parse_rig,
    "plant": parse_plant_section,
    "sensors": parse_sensors,
    "estimator": parse_estimator,
    "actuators": parse_actuators,
}


def register_section(name: str, parser: Callable[[dict[str, Any], str], WorldSpec]) -> None:
    """Add (or replace) the parser of a world section ``[name]``."""
    SECTIONS[name] = parser


def section_names() -> list[str]:
    """Names of the registered world sections."""
    return list(SECTIONS)


def parse_world(data: dict[str, Any], source: str) -> dict[str, WorldSpec]:
    """The world sections present in a scenario mapping, parsed and validated."""
    world: dict[str, WorldSpec] = {}
    for name, parser in SECTIONS.items():
        if name in data:
            table = data[name]
            if not isinstance(table, dict):
                raise ScenarioError(f"{source}: [{name}] must be a table, got {table!r}")
            world[name] = parser(table, source)
    return bind_world(world)
