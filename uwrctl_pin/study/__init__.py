"""Deprecated aliases of rooms that moved in 0.2 (issue 21); removed in the next release.

``uwrctl_pin.study`` is now ``uwrctl_pin.scenario`` (and ``results``, ``sweep``,
``tune``, ``bench``). Importing a name from here still
works and warns once with :class:`DeprecationWarning`.
"""

import importlib
import warnings
from typing import Any

#: Old name -> module that now holds it.
_MOVED: dict[str, str] = dict.fromkeys([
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
], "uwrctl_pin.scenario")


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        warnings.warn(f"uwrctl_pin.study.{name} moved to {_MOVED[name]}; "
                      f"import it from there", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
