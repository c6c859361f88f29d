"""Walking: foot trajectories in the hip frame and the joint references that follow them.

``path`` (stance stroke + C2 swing arc), ``foot`` (which frame is the foot, the plane a
planar leg moves it in), ``ik`` (Pinocchio CLIK / pink), ``reference`` (a
:class:`~uwrctl_pin.sim.references.Reference` from the IK on a grid). A whole robot
reuses these per leg: one :class:`StepGait` per leg (its phase), one
:class:`GaitReference` per leg.
"""

from .foot import TIP_FRAME, foot_task_basis, hip_origin, leg_with_foot, resolve_foot
from .ik import FootIK
from .path import FootTrajectory, GaitParameters, StepGait
from .reference import GaitReference, mid_range_posture

__all__ = ["TIP_FRAME", "FootIK", "FootTrajectory", "GaitParameters", "GaitReference",
           "StepGait", "foot_task_basis", "hip_origin", "leg_with_foot", "mid_range_posture",
           "resolve_foot"]
