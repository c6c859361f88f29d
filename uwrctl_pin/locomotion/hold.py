"""A plan that holds a posture: the robot standing still on its feet.

:class:`HoldPlan` has the shape of a walk plan (:class:`~.loop.RobotPlan`): one
constant joint reference per leg (the standing angles), every foot in stance, the body's
planned pose where it starts, and as feed-forward the static stance torques less the legs'
own gravity (the weight shared by all feet, less the water's buoyancy when a plant in
water is given: what each leg's fixed-base model lacks). It is the
first case of :func:`~.loop.simulate_robot` and the benchmark of a robot standing in
a current (``benchmarks/robot_closed_loop.py``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from ..effects.terrain import FlatTerrain, Terrain
from ..robot.robot import Robot
from ..sim.references import ConstantReference, Reference

__all__ = ["HoldPlan", "standing_on_terrain"]


def standing_on_terrain(robot: Robot, terrain: Terrain, angles: Any = None,
                        clearance: float = 1e-3) -> np.ndarray:
    """The standing configuration lifted so every foot's sphere is just above the terrain.

    The body level above the origin at the standing angles (or ``angles``), its height
    chosen so the lowest foot contact (frame minus the foot's radius, against the terrain
    height under it) is ``clearance`` [m] above the seabed and no foot is below it.
    """
    q = robot.standing_configuration(angles)
    feet = robot.foot_positions(q)
    terrain.require_cover([p[0] for p in feet.values()], [p[1] for p in feet.values()],
                          f"the feet of robot '{robot.name}' standing")
    lift = max(float(terrain.height(p[0], p[1])) - p[2] + robot.foot_radius(name)
               for name, p in feet.items())
    q[2] += lift + clearance
    return q


class HoldPlan:
    """Hold the joints at one configuration, every foot in stance.

    Args:
        robot: The robot.
        q0: The configuration to hold (default the standing one on the terrain).
        terrain: The seabed (for the default q0).
        buoyancy: The water's generalized force at q0 (e.g. ``plant.buoyancy(q0)``), for
            the feed-forward; None: dry.
        legs: The legs (default all).
    """

    def __init__(self, robot: Robot, q0: np.ndarray | None = None,
                 terrain: Terrain | None = None, buoyancy: np.ndarray | None = None,
                 legs: Sequence[str] | None = None) -> None:
        self.robot = robot
        terrain = FlatTerrain() if terrain is None else terrain
        self.q0 = (standing_on_terrain(robot, terrain) if q0 is None
                   else robot.check_configuration(q0).copy())
        self.legs = tuple(robot.legs if legs is None else legs)
        self.references: Mapping[str, Reference] = {
            name: ConstantReference(robot.leg_coordinates(name, self.q0)) for name in self.legs}
        tau, _ = robot.stance_torques(self.q0, stance=list(self.legs),
                                      generalized_force=buoyancy)
        # Every law's model torque holds the leg's own gravity: the feed-forward is the rest
        # (the feet's share of the weight, the water's buoyancy), as a walk plan's.
        gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), self.q0)
        self._feedforward = tau - gravity[6:]
        self._stance = np.ones(len(self.legs), dtype=bool)
        self._pose = self.q0[:7].copy()

    def stance(self, t: float) -> np.ndarray:
        """Every foot in stance."""
        return self._stance

    def feedforward_into(self, t: float, out: np.ndarray) -> None:
        """The static stance torques at q0 less the legs' gravity (robot joint order)."""
        out[:] = self._feedforward

    def feedforward_form(self) -> dict[str, np.ndarray] | None:
        """The feed-forward as a one-row table for a compiled engine, or None.

        ``{"times", "values"}`` as :meth:`~.plan.WalkPlan.feedforward_form`'s; None for
        a subclass that overrides :meth:`feedforward_into`.
        """
        if type(self).feedforward_into is not HoldPlan.feedforward_into:
            return None
        return {"times": np.zeros(1), "values": self._feedforward.reshape(1, -1)}

    def body_pose(self, t: float) -> np.ndarray:
        """Where the body starts (position, quaternion x y z w)."""
        return self._pose

    def commanded_displacement(self, t: float) -> np.ndarray:
        """No motion commanded."""
        return np.zeros(3)

    def initial_configuration(self) -> np.ndarray:
        """The held configuration."""
        return self.q0.copy()

    def describe(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {"plan": "hold", "legs": list(self.legs),
                "body": pin.SE3ToXYZQUAT(pin.XYZQUATToSE3(self._pose)).tolist()}
