"""Deprecated aliases of rooms that moved in 0.2 (issue 21); removed in the next release.

``uwrctl_pin.gait`` is now ``uwrctl_pin.walking``. Importing a name from here still
works and warns once with :class:`DeprecationWarning`.
"""

import importlib
import warnings
from typing import Any

#: Old name -> module that now holds it.
_MOVED: dict[str, str] = dict.fromkeys([
    "FootIK",
    "FootTrajectory",
    "GaitParameters",
    "GaitReference",
    "StepGait",
    "TIP_FRAME",
    "foot_task_basis",
    "hip_origin",
    "leg_with_foot",
    "mid_range_posture",
    "resolve_foot",
], "uwrctl_pin.walking")


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        warnings.warn(f"uwrctl_pin.gait.{name} moved to {_MOVED[name]}; "
                      f"import it from there", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
