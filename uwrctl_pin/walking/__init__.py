"""Walking: foot trajectories in the hip frame and the joint references that follow them.

``path`` (stance stroke + C2 swing arc), ``foot`` (which frame is the foot, the plane a
planar leg moves it in), ``ik`` (Pinocchio CLIK / pink), ``reference`` (a
:class:`~uwrctl_pin.sim.references.Reference` from the IK on a grid). A whole robot
reuses these per leg: one :class:`StepGait` per leg (its phase), one
:class:`GaitReference` per leg; or ``robot_gait`` (gait patterns of N legs from the robot's
geometry) and ``robot_plan`` (:func:`plan_walk`: body path, footholds from the terrain, one
:class:`WalkReference` per leg and the feed-forward); ``robot_loop`` (:func:`simulate_robot`:
one controller per leg on one floating-base plant; ``robot_engine``, ``robot_engine_kernels``:
its compiled engine) and ``hold`` (standing still).
``clearance`` (coal distances between the legs' and the body's collision shapes, and the
clearance an envelope guarantees) and ``walk_metrics`` (a whole robot's walk from its
logged arrays) measure it.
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
from .robot_gait import GaitPattern, GaitSchedule, RobotGait, phase_offsets, support_margin
from .robot_plan import BodyCommand, WalkPlan, WalkReference, plan_walk
from .walk_metrics import LegWalkMetrics, WalkMetrics, walk_metrics

__all__ = ["TIP_FRAME", "BodyCommand", "ClearanceRun", "EnvelopeClearance", "FootIK",
           "FootTrajectory", "GaitParameters", "GaitPattern", "GaitReference", "GaitSchedule",
           "LegClearance", "LegWalkMetrics", "MeshShape", "PairRules", "RobotGait", "StepGait",
           "WalkMetrics", "WalkPlan", "WalkReference", "envelope_clearance", "foot_task_basis",
           "guaranteed_width", "hip_origin", "leg_neighbours", "leg_with_foot",
           "mid_range_posture", "phase_offsets", "plan_walk", "resolve_foot", "support_margin",
           "walk_metrics"]
