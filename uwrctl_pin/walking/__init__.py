"""Walking: foot trajectories in the hip frame and the joint references that follow them.

``path`` (stance stroke + C2 swing arc), ``foot`` (which frame is the foot, the plane a
planar leg moves it in), ``ik`` (Pinocchio CLIK / pink), ``reference`` (a
:class:`~uwrctl_pin.sim.references.Reference` from the IK on a grid). A whole robot
reuses these per leg: one :class:`StepGait` per leg (its phase), one
:class:`GaitReference` per leg. ``clearance`` (coal distances between the legs' and the
body's collision shapes, and the clearance an envelope guarantees) and ``walk_metrics``
(a whole robot's walk from its logged arrays) measure it.
"""

from .clearance import (
    ClearanceRun,
    EnvelopeClearance,
    LegClearance,
    MeshShape,
    PairRules,
    envelope_clearance,
    guaranteed_width,
    leg_neighbours,
)
from .foot import TIP_FRAME, foot_task_basis, hip_origin, leg_with_foot, resolve_foot
from .ik import FootIK
from .path import FootTrajectory, GaitParameters, StepGait
from .reference import GaitReference, mid_range_posture
from .walk_metrics import LegWalkMetrics, WalkMetrics, walk_metrics

__all__ = ["TIP_FRAME", "ClearanceRun", "EnvelopeClearance", "FootIK", "FootTrajectory",
           "GaitParameters", "GaitReference", "LegClearance", "LegWalkMetrics", "MeshShape",
           "PairRules", "StepGait", "WalkMetrics", "envelope_clearance", "foot_task_basis",
           "guaranteed_width", "hip_origin", "leg_neighbours", "leg_with_foot",
           "mid_range_posture", "resolve_foot", "walk_metrics"]
