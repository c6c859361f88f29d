"""Studies: scenarios, the generic scenario for any leg, outputs, figures, reports, benchmarks.

Imports legs, control and sim; never viewer or cli. Figures (matplotlib) and benchmarks are
imported from their modules when needed, not here. See ``docs/design.md``.
"""

from .generic import generic_scenario, posture_of
from .scenario import (
    Scenario,
    leg_from_spec,
    load_scenario,
    parse_scenario,
    run_scenario,
    scenario_names,
)
from .world import WorldSpec, register_section, section_names

__all__ = [
    "Scenario",
    "WorldSpec",
    "generic_scenario",
    "leg_from_spec",
    "load_scenario",
    "parse_scenario",
    "posture_of",
    "register_section",
    "run_scenario",
    "scenario_names",
    "section_names",
]
