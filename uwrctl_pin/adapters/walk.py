"""A walk's controllers hosted by a robot stack: one joint-effort controller per leg.

:func:`walk_controllers` turns a prepared walk (:func:`~uwrctl_pin.scenario.robot_walk.
prepare_walk`: the robot, its plan, each leg's law, every default derived) into one
configured :class:`~uwrctl_pin.adapters.ros2_control.JointEffortController` per leg: the
leg's law tracking the plan's joint reference, with the plan's feed-forward (its static
stance torques less the legs' own gravity, :class:`PlanFeedforward`) added to the law's
torque each tick. A host (:class:`~uwrctl_pin.adapters.realtime.RealtimeLoop`, a
ros2_control node, a MuJoCo loop) reads the joints, calls each controller once a period and
clips the efforts to the actuators' limits: the tick of
:func:`~uwrctl_pin.locomotion.loop.simulate_robot`'s Python loop, so on the same plant the
hosted walk is that run bit for bit (``tests/test_walk_hosting.py``;
``examples/robot_walk_stack.py``).

What the simulator adds on top is not hosted: the landing correction (online footholds on
a terrain map) and the body layer (the contact-force QP) need the body's measured pose, a
state estimator's job on a robot. A walk that asks for the body layer is refused here,
by name; give ``landing = false`` in its scenario to host it as run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..exceptions import ParameterError
from ..sim.kernels import lerp_table
from .ros2_control import JointEffortController

__all__ = ["PlanFeedforward", "StanceSchedule", "walk_controllers"]


class PlanFeedforward:
    """``f(t, out)``: one leg's part of a walk plan's feed-forward (``WalkPlan.feedforward_into``).

    The leg's columns of the plan's table, interpolated as the plan interpolates the whole
    (the same arithmetic per joint); a plan without a table (a subclass that computes its
    feed-forward) is evaluated whole and the leg's part copied.

    Args:
        plan: The walk's plan.
        robot: Its robot.
        leg: The leg's name.
    """

    def __init__(self, plan: Any, robot: Any, leg: str) -> None:
        if leg not in robot.legs:
            raise ParameterError(f"robot '{robot.name}' has no leg '{leg}'; legs: "
                                 f"{', '.join(robot.legs)}")
        self.leg = leg
        self._slice = robot.robot_leg(leg).joint_slice
        form = plan.feedforward_form() if hasattr(plan, "feedforward_form") else None
        self._plan = plan
        self._whole = np.zeros(len(robot.joint_names))
        self._times: np.ndarray | None = None
        self._table: np.ndarray | None = None
        if form is not None:
            self._times = np.ascontiguousarray(form["times"], dtype=float)
            self._table = np.ascontiguousarray(form["values"][:, self._slice], dtype=float)

    def __call__(self, t: float, out: np.ndarray) -> None:
        """Write the leg's feed-forward at t [s] into out (the leg's joints)."""
        if self._table is not None:
            lerp_table(float(t), self._times, self._table, out)
        else:
            self._plan.feedforward_into(t, self._whole)
            out[:] = self._whole[self._slice]


class StanceSchedule:
    """``f(t) -> bool``: whether one leg's foot is planned on the ground at t (not in a swing).

    The plan's swings ``[liftoff, touchdown)`` of the leg, tested as the walk's loop tests
    them (:func:`~uwrctl_pin.locomotion.loop.integral_holds`: a pointer to the next swing,
    advanced as t grows), so a hosted integral law holds its s_I on the same ticks.
    """

    def __init__(self, plan: Any, leg: str) -> None:
        index = list(plan.legs).index(leg)
        schedule = getattr(plan, "schedule", None)
        self.liftoff = np.zeros(0) if schedule is None else \
            np.asarray(schedule.liftoff[index], float)
        self.touchdown = np.zeros(0) if schedule is None else \
            np.asarray(schedule.touchdown[index], float)
        self._next = 0

    def __call__(self, t: float) -> bool:
        """True when the foot is planned on the ground at t (t never decreasing)."""
        k = self._next
        while k < self.liftoff.size and t >= self.touchdown[k]:
            k += 1
        self._next = k
        return not (k < self.liftoff.size and self.liftoff[k] <= t < self.touchdown[k])


def walk_controllers(setup: Any, *, feedforward: bool = True) -> dict[str, JointEffortController]:
    """One configured (inactive) joint-effort controller per leg of a prepared walk.

    Args:
        setup: :func:`~uwrctl_pin.scenario.robot_walk.prepare_walk`'s record.
        feedforward: Add the plan's feed-forward to each law's torque (the scenario's
            ``feedforward = "planned"``, the default); False: the laws alone.

    Raises:
        ParameterError: The walk asks for the body layer (not hosted: module docstring).
    """
    scenario = setup.scenario
    if scenario.body.controller not in (None, "none"):
        raise ParameterError(f"{scenario.name}: the body layer ([body] controller = "
                             f"'{scenario.body.controller}') is not hosted; host a walk with "
                             f"[body] controller = 'none'")
    plan, robot = setup.plan, setup.robot
    # as run_robot_walk's loop (locomotion.loop.StanceIntegral.HOLD, a room above this one)
    holding = scenario.stance_integral == "hold"
    out = {}
    for name in plan.legs:
        law = setup.controllers[name]
        host = JointEffortController()
        host.configure(law.leg, {
            "controller": law, "reference": plan.references[name],
            "feedforward": PlanFeedforward(plan, robot, name) if feedforward else None,
            "stance": StanceSchedule(plan, name) if holding else None})
        out[name] = host
    return out
