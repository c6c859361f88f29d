"""Walking: foot trajectories in the hip frame and the joint references that follow them.

A leg on a rig: ``path`` (stance stroke + C2 swing arc), ``foot`` (which frame is the foot,
the plane a planar leg moves it in), ``ik`` (Pinocchio CLIK / pink), ``reference`` (a
:class:`~uwrctl_pin.sim.references.Reference` from the IK on a grid), ``metrics`` (the
foot's tracking) and ``stance`` (a default stance and rig load derived from the leg). A
whole robot reuses these per leg: its gaits, plans, loop and metrics are
:mod:`uwrctl_pin.locomotion` (its compiled engine :mod:`uwrctl_pin.sim.robot_engine`).

The whole-robot names this room exported before 0.2's ``locomotion`` room (``RobotGait``,
``plan_walk``, ``walk_metrics``, the clearance classes, ...) still import from here and
warn once with :class:`DeprecationWarning`; removed in the next release.
"""

import importlib
import warnings
from typing import Any

from .foot import TIP_FRAME, foot_task_basis, hip_origin, leg_with_foot, resolve_foot
from .ik import FootIK
from .path import FootTrajectory, GaitParameters, StepGait
from .reference import GaitReference, mid_range_posture

__all__ = ["TIP_FRAME", "FootIK", "FootTrajectory", "GaitParameters", "GaitReference",
           "StepGait", "foot_task_basis", "hip_origin", "leg_with_foot", "mid_range_posture",
           "resolve_foot"]

#: Old name -> module that now holds it (issue 33: the whole robot's room).
_MOVED: dict[str, str] = {
    **dict.fromkeys(["ClearanceRun", "EnvelopeClearance", "LegClearance", "MeshShape",
                     "PairRules", "envelope_clearance", "guaranteed_width",
                     "leg_neighbours"], "uwrctl_pin.locomotion.clearance"),
    **dict.fromkeys(["GaitPattern", "GaitSchedule", "RobotGait", "phase_offsets",
                     "support_margin"], "uwrctl_pin.locomotion.gait"),
    **dict.fromkeys(["BodyCommand", "WalkPlan", "WalkReference", "plan_walk"],
                    "uwrctl_pin.locomotion.plan"),
    **dict.fromkeys(["LegWalkMetrics", "WalkMetrics", "walk_metrics"],
                    "uwrctl_pin.locomotion.metrics"),
}


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        warnings.warn(f"uwrctl_pin.walking.{name} moved to {_MOVED[name]}; "
                      f"import it from there", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
