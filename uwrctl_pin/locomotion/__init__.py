"""Locomotion: a whole legged robot walking, from its gait to the measures of its walk.

The modules in the order data flows (each leg reuses the leg on a rig of
:mod:`uwrctl_pin.walking`: its foot frame, its IK, its Hermite reference):

* ``gait``: gait patterns of N legs from the robot's geometry (:class:`RobotGait`, the
  :class:`GaitSchedule` of every leg's swings, the support margin);
* ``plan``: the walking plan on a terrain (:func:`plan_walk`: body path, footholds, one
  :class:`WalkReference` per leg, the feed-forward, the sway of the body layer);
* ``standing``: a standing posture derived from the robot when its zero pose is not one;
  ``landing``: each landing's height found again online where the drifted body puts the
  foot (:class:`LandingCorrection`); ``hold``: a plan that holds a posture
  (:class:`HoldPlan`);
* the body layer: ``body_forces`` (the stance feet's contact forces for a body wrench, a
  QP on daqp) and ``body_control`` (the body PD whose wrench they make);
* ``loop``: the closed loop (:func:`simulate_robot`: one controller per leg on one
  floating-base plant, faults and locked joints per leg); its compiled engine is
  :mod:`uwrctl_pin.sim.robot_engine`, beside the leg's;
* ``metrics`` (a walk's measures from its logged arrays, :func:`walk_metrics`) and
  ``clearance`` (coal distances between the legs' and the body's collision shapes, and the
  clearance an envelope guarantees).
"""

from .body_control import BodyController, BodyGains, BodyLayer
from .body_forces import ForceDistribution, distribute_forces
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
from .gait import GaitPattern, GaitSchedule, RobotGait, phase_offsets, support_margin
from .hold import HoldPlan, standing_on_terrain
from .landing import LandingCorrection
from .loop import (
    Feedforward,
    LockedJoint,
    RobotPlan,
    RobotRun,
    StopReason,
    leg_fault,
    simulate_robot,
)
from .metrics import LegWalkMetrics, WalkMetrics, walk_metrics
from .plan import BodyCommand, WalkPlan, WalkReference, plan_walk
from .standing import stand_robot, standing_angles, stands

__all__ = [
    # gait -> plan
    "GaitPattern", "GaitSchedule", "RobotGait", "phase_offsets", "support_margin",
    "BodyCommand", "WalkPlan", "WalkReference", "plan_walk",
    # standing, landing, hold
    "stand_robot", "standing_angles", "stands", "LandingCorrection", "HoldPlan",
    "standing_on_terrain",
    # the body layer
    "ForceDistribution", "distribute_forces", "BodyController", "BodyGains", "BodyLayer",
    # the loop
    "Feedforward", "LockedJoint", "RobotPlan", "RobotRun", "StopReason", "leg_fault",
    "simulate_robot",
    # its measures
    "LegWalkMetrics", "WalkMetrics", "walk_metrics", "ClearanceRun", "EnvelopeClearance",
    "LegClearance", "MeshShape", "PairRules", "envelope_clearance", "guaranteed_width",
    "leg_neighbours",
]
