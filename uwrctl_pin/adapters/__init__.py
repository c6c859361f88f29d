"""Hosting the controllers in someone else's loop (ROS 2 ros2_control, a MuJoCo loop, ...)."""

from .lifecycle import LifecycleController
from .realtime import RealtimeLoop
from .ros2_control import JointEffortController
from .walk import PlanFeedforward, StanceSchedule, walk_controllers

__all__ = ["LifecycleController", "JointEffortController", "RealtimeLoop", "PlanFeedforward",
           "StanceSchedule", "walk_controllers"]
