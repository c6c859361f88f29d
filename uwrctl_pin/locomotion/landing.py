"""Footholds found again online: each landing's height where the drifted body puts the foot.

A walk plan (:mod:`.plan`) is computed before the run for the planned body path. In
a current the body drifts from that path (its feet slip a little at every stance), and a
rigid planar drift moves every future foothold with it: in the body frame the legs' foot
targets do not change, but the seabed under the drifted footholds is not at the planned
height. On a rough seabed a swing foot then meets the ground early, at speed, or reaches
for ground that is lower.

:class:`LandingCorrection` corrects that, online, within the tick: at every liftoff it
takes the body's measured planar drift (position and yaw against the plan), carries the
step's planned landing point by it, and reads the terrain map there (height and normal:
the foot frame sits at surface + radius x normal). The difference from the planned landing
height, ``delta_i``, is blended in over the swing (a quintic smoothstep in the swing's
phase) and held through the stance that follows. The body's height follows the feet:
``beta = mean_i delta_i`` is added to the planned body height, and each leg's foot target
in the body frame moves by ``(0, 0, delta_i - beta)`` (the planned body is level, so the
world's vertical is the body's). The joint reference moves by the first-order IK step
``dq = J^+ dp``, ``dqd = J^+ dpd``, ``dqdd = J^+ dpdd`` with J the foot's Jacobian at q_d
(the offsets are centimetres; the neglected terms are second order in them).

**Touchdown** (``touchdown=True``, the default; the loop passes the feet's contacts of the
last step): the seabed under a landing is rarely exactly where the map and the drift put it
(the foot's sphere meets a slope beside the point below it, the body has sagged or tilted,
the joints lag). A foot in contact (vertical contact force at least ``touch_force``) from
half-way through its swing until ``TOUCH_UNTIL`` (90 %) of it, while the plan still drives
it down, has **touched down early**: the rest of the swing's planned descent z(t) (its
second half, :meth:`~.plan.Footholds.evaluate`) is cancelled, ``offset = target - z(t)``
with the landing target moved to ``offset + z`` at the touch, so the reference's position
is continuous (its descent stops there, as the foot has); then over the stance that
follows (``settle_time``: :data:`SETTLE_SHARE` of the gait's stance, ``duty x period``; a
quintic smoothstep from rest) the offset moves to the height the foot
**measures** it stands at: its contact's touching point carried back along the normal by
the sphere's radius and the penetration, less the planned landing (the map's convention,
surface + r n_z). The reference's height at the touch is not the ground's: it also carries
the body's own height error (its sag under load, its tilt, the joints' lag), and held as
the landing it would stay in the body's height through the stance and be met again at the
next touch, a random walk of the body's height (measured on the crab's 6 cm seabed: the
body 3-5 cm below its plan after 10-20 s, the held offsets up to 11 cm above the map's,
the legs swinging from there to an envelope's edge). That height's difference carries the
body's sag as well, centimetres on a 6 cm seabed, which the settle gives back to the body
through this one leg: settled over 0.15 s the leg pushed it up alone at up to 0.2 m/s (the
crab's 6 cm seabed, nonsingular seed 5: 345 N on the foot, femur at its effort limit and
its envelope lost 55 ms after the touch, the body 3.6 cm below its plan); settled over its
stance (0.6 s on the crab's tripod) the other legs' landings share the lift: seeds 1-10
keep every envelope 9 of 10 times with either law, against 5 (nonsingular) and 6
(integral) of 10 over 0.15 s (measured on seeds 1-5 over 0.25, 0.4 and 0.6 s: 4 and 4,
5 and 5, 5 and 4 of 5; all before the swing's cruise, with which seeds 1-5 keep them 4
of 5 times with either law, docs/crab-robot/current.md). A contact in the last tenth of the
swing is the planned landing (the descent left is under 3 mm: the stance takes it), so
that on flat ground, where the crab's feet touch from 93 % of their swings on, the early
touchdown changes nothing (crab-robot-walk with the nonsingular law: bit for bit the walk
without touchdowns; a foot landing after its planned touchdown, as the integral law's or
a strong current's do by 20-30 ms, still starts a reach, 1-2 mm deep before it touches
and settles back). A swing that **ends without contact** reaches
down: the offset goes on down by at most ``reach`` [m] (and by as much again as an early
touch had lifted the target, should the foot have slid off what it touched) over
``reach_time`` [s] (a quintic smoothstep from rest), and where the foot touches settles
likewise to its measured height. The body's height follows the drifted landings (``beta``
the mean of the legs' offsets as the map gives them), not what the touchdowns moved. The
same arithmetic runs in the compiled engine
(:func:`~uwrctl_pin.sim.robot_engine_kernels.landing_update`, called here too).

**Path hold** (``hold_path=True``; a scenario's walk in a strong current, or whose feet
swing fast with the body layer on, :func:`~uwrctl_pin.scenario.robot_walk.holds_path`):
where the seabed under the stance feet
holds less than the current's drag they slip, and the body is carried downstream; the
legs' laws track their joints, not the world, so without more the walk goes on from where
it was carried, every later foothold moved with it. The hold is the walk's integral action
on that drift, through the feet (:func:`~uwrctl_pin.sim.robot_engine_kernels.path_update`):
the body's measured planar drift ``e`` (x, y and yaw against the plan) is integrated into a
correction of the planned path, ``c' = -e / tau`` (tau: ``path_time_constant``, the gait's
period by default), its speed capped at ``path_speed`` (:data:`PATH_SPEED_SHARE` of the
standing height per period: the crab's 2.5 cm/s) and its turn at that speed over the
farthest nominal foot. Each stance foot's target moves horizontally (world) by the
correction's change since its touchdown, ``(c_td - c) + (psi_td - psi) z x r``: the feet
stay where they stand while every stance leg alike carries the body by the change (no leg
pushes against another, and the force is the walk's own: moving the body at a few cm/s
over its stuck feet asks the friction for no more than standing does); a swing blends the
offset it lifted off with to 0, landing where the corrected path puts it. Measured on the
crab's tripod across 0.9 x its critical current (2 cm rough seabed, seeds 1-3, 30 s):
0.02-0.07 m downstream, against 0.11-0.29 m without it (docs/crab-robot/current.md).
The same arithmetic runs in the compiled engine; the drift is the plant's floating base
(on a robot: its odometry).

Cost: one terrain look-up per liftoff, and per tick and leg with a non-zero offset one
frame Jacobian and a small solve (about 10 us per leg); on flat ground nothing (unless a
touchdown moves a landing). The path hold's offsets are never all zero: its columns are
due every :data:`HOLD_RECOMPUTE` on every leg, a Python call between the compiled ticks (a
30 s crab walk in a strong current costs 1.06 times the walk without the hold: 3.5 s
against 3.3 s of CPU, its plan cached, measured in one process).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from ..effects.terrain import Terrain
from ..exceptions import ParameterError
from ..plants.robot_kernel import CONTACT_OUT_WIDTH
from ..robot.robot import Robot
from ..sim import robot_engine_kernels as rek
from .plan import WalkPlan

__all__ = ["LandingCorrection", "TOUCH_FORCE", "TOUCH_FROM", "TOUCH_UNTIL", "SETTLE_SHARE",
           "PATH_SPEED_SHARE", "PATH_TABLE_STEP", "HOLD_RECOMPUTE",
           "REACH", "REACH_TIME"]

#: A foot is on the ground from this vertical contact force [N] (the crab's submerged
#: weight is 25.6 N per foot; a swinging foot in the water feels none).
TOUCH_FORCE = 5.0
#: A contact is an early touchdown from this share of the swing on (its descending half)...
TOUCH_FROM = 0.5
#: ... until this share: later, the planned descent left is a few millimetres (5.8 % of
#: the swing's fall at 90 % of the swing; the crab's fall is 5 cm: 2.9 mm), which the
#: stance takes as planned. On flat ground the crab's feet touch from 93 % of their swings
#: on: no early touchdown there.
TOUCH_UNTIL = 0.9
#: A touched-down leg's offset settles to the foot's measured height over this share of
#: the gait's stance (``duty x period``; module docstring): over the stance that follows.
SETTLE_SHARE = 1.0
#: The path hold (module docstring) carries the body back at most this share of the
#: robot's standing height (hips over feet) per gait period (the crab: 2.5 cm/s).
PATH_SPEED_SHARE = 0.1
#: Step of the path hold's table of the planned body's x, y [s].
PATH_TABLE_STEP = 1e-3
#: Recompute a leg's path-hold columns J^+ e_x, J^+ e_y at most this often [s]: their
#: offsets are centimetres, and each recompute is a Python call between the compiled
#: ticks (every 10 ms, as the vertical column, made a strong-current walk 2.3 times as
#: slow as without the hold).
HOLD_RECOMPUTE = 0.05
#: A swing that ends without contact reaches down by at most REACH [m] over REACH_TIME [s].
REACH = 0.03
REACH_TIME = 0.15


class LandingCorrection:
    """Online landing heights for a precomputed walk (module docstring).

    Args:
        robot: The robot.
        plan: Its walk plan (footholds, swing times, body path).
        terrain: The terrain map the plan used (the feet's real ground may differ only by
            where the drifted body puts them).
        touchdown: End a swing where its foot touches down early, reach down after one
            that ends without contact (module docstring); needs the feet's contact forces
            in :meth:`update`.
        touch_force: The vertical contact force [N] from which a foot is on the ground.
        reach: The deepest a foot reaches down after a swing without contact [m].
        reach_time: Over how long it reaches that deep [s].
        settle_time: Over how long a touched-down leg's offset settles to the height its
            foot measures [s]; None: :data:`SETTLE_SHARE` of the plan's stance (``duty x
            period``; a plan without steps, which never touches down early: ``reach_time``).
        hold_path: Hold the planned path against the body's planar drift (module
            docstring, "Path hold"): the feet's horizontal offsets that carry the body back.
        path_time_constant: The hold's time constant [s]; None: the gait's period.
        path_speed: The fastest it carries the body back [m/s]; None:
            :data:`PATH_SPEED_SHARE` of the standing height per gait period.
    """

    def __init__(self, robot: Robot, plan: WalkPlan, terrain: Terrain, *,
                 touchdown: bool = True, touch_force: float = TOUCH_FORCE,
                 reach: float = REACH, reach_time: float = REACH_TIME,
                 settle_time: float | None = None, hold_path: bool = False,
                 path_time_constant: float | None = None,
                 path_speed: float | None = None) -> None:
        schedule = getattr(plan, "schedule", None)
        if settle_time is None:
            settle_time = (SETTLE_SHARE * schedule.duty * schedule.period
                           if schedule is not None else reach_time)
        steps_of = getattr(plan, "footholds", None) or {}
        hold_path = bool(hold_path) and schedule is not None and bool(steps_of)
        if hold_path and schedule is not None:
            if path_time_constant is None:
                path_time_constant = schedule.period
            if path_speed is None:
                from .gait import standing_height

                path_speed = PATH_SPEED_SHARE * standing_height(
                    robot, robot.standing_configuration()) / schedule.period
        checks = [("touch_force", touch_force), ("reach", reach), ("reach_time", reach_time),
                  ("settle_time", settle_time)]
        if hold_path:
            checks += [("path_time_constant", path_time_constant), ("path_speed", path_speed)]
        for label, value in checks:
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(f"LandingCorrection: {label} must be a finite number "
                                     f"> 0, got {value!r}")
        self.robot, self.plan, self.terrain = robot, plan, terrain
        self.touchdown = bool(touchdown)
        self.legs = tuple(plan.legs)
        self._legs = {name: robot.leg(name) for name in self.legs}
        self._frames = {name: self._legs[name].model.getFrameId(robot.legs[name].foot)
                        for name in self.legs}
        self._radius = {name: robot.foot_radius(name) for name in self.legs}
        self._slices = {name: robot.robot_leg(name).joint_slice for name in self.legs}
        n = len(self.legs)
        #: Per leg: the offset [m] held since the last landing, the one of this swing,
        #: and the swing being corrected (-1: none).
        self.held = np.zeros(n)
        self.target = np.zeros(n)
        self._swing = np.full(n, -1, dtype=np.int64)
        self.offset = np.zeros(n)
        self.offset_rate = np.zeros(n)
        self.offset_acc = np.zeros(n)
        self.body_offset = 0.0
        #: Per leg: J^+ e_z and when it was computed (J moves slowly: every RECOMPUTE s).
        self._column: dict[str, np.ndarray] = {}
        self._column_time = np.full(n, -np.inf)
        self._next = np.zeros(n, dtype=np.int64)
        self._active = False
        self._body_rate = self._body_acc = 0.0
        #: Per leg: its touchdown mode (robot_engine_kernels.TOUCH_PLANNED, TOUCH_EARLY,
        #: TOUCH_REACH) and since when [s].
        self.mode = np.zeros(n, dtype=np.int64)
        self.since = np.zeros(n)
        self._touch = np.zeros(rek.TOUCH_WIDTH)
        self._touch[rek.TOUCH_ON] = float(self.touchdown)
        self._touch[rek.TOUCH_FORCE] = float(touch_force)
        self._touch[rek.TOUCH_DEPTH] = float(reach)
        self._touch[rek.TOUCH_TIME] = float(reach_time)
        self._touch[rek.TOUCH_FROM] = TOUCH_FROM
        self._touch[rek.TOUCH_UNTIL] = TOUCH_UNTIL
        self.settle_time = float(settle_time)
        self._touch[rek.TOUCH_SETTLE_TIME] = self.settle_time
        self._blind = self._touch.copy()
        self._blind[rek.TOUCH_ON] = 0.0
        #: Per leg: the drifted landing of its swing (before any touchdown moved it).
        self.aim = np.zeros(n)
        self._before = np.zeros(n)
        self._gap = np.zeros(n)
        #: Per leg: how far a touched-down leg's offset settles, from the reference's
        #: height at the touch to the foot's measured one.
        self.shift = np.zeros(n)
        self._radii = np.array([self._radius[name] for name in self.legs], dtype=float)
        self._feet = np.zeros((n, CONTACT_OUT_WIDTH))
        self._scalars = np.zeros(rek.LANDING_WIDTH)
        self._scalars[rek.LANDING_TWO] = 2.0
        # A plan without steps (a HoldPlan: every foot stands) has no swing to correct.
        steps = getattr(plan, "footholds", None) or {}
        none = np.zeros(0)
        self._liftoff = tuple(np.ascontiguousarray(steps[name].liftoff, dtype=float)
                              if name in steps else none for name in self.legs)
        self._touchdown = tuple(np.ascontiguousarray(steps[name].touchdown, dtype=float)
                                if name in steps else none for name in self.legs)
        self._apex = tuple(np.ascontiguousarray(steps[name].apex, dtype=float)
                           if name in steps else none for name in self.legs)
        self._ground = tuple(np.ascontiguousarray(steps[name].frames[:, 2], dtype=float)
                             if name in steps else np.zeros(1) for name in self.legs)
        # The path hold (module docstring): the planned body's x, y on a table, its state,
        # each leg's row, each leg's columns J^+ e_x, J^+ e_y (world axes, body frame).
        self.hold_path = hold_path
        self._last_jacobian: tuple[tuple[str, bytes], np.ndarray] | None = None
        width = max(self._slices[name].stop - self._slices[name].start for name in self.legs)
        self.h_columns = np.zeros((n, 2, width))
        self.path = np.zeros(rek.PATH_WIDTH)
        self.holds = np.zeros((n, rek.HOLD_WIDTH))
        if hold_path:
            count = max(2, int(math.ceil(plan.duration / PATH_TABLE_STEP)) + 1)
            self.path_times = np.linspace(0.0, plan.duration, count)
            poses = plan.body_poses(self.path_times)
            # the yaw unwrapped along the plan (a turning walk's table is continuous)
            yaw = np.unwrap([_yaw(p) for p in poses[:, 3:7]])
            self.path_table = np.ascontiguousarray(np.column_stack([poses[:, :2], yaw]))
            self.path[rek.PATH_ON] = 1.0
            tau, speed = float(path_time_constant or 0.0), float(path_speed or 0.0)
            self.path[rek.PATH_TAU] = tau
            self.path[rek.PATH_VMAX] = speed
            reach = max(float(np.hypot(*plan.nominal[i, :2])) for i in range(n))
            self.path[rek.PATH_WMAX] = speed / max(reach, 1e-9)
            self.path[rek.PATH_RECOMPUTE] = HOLD_RECOMPUTE
            for i in range(n):
                self.holds[i, rek.HOLD_NX:rek.HOLD_NY + 1] = plan.nominal[i, :2]
            self.holds[:, rek.HOLD_CTIME] = -np.inf
        else:
            self.path_times = np.zeros(2)
            self.path_table = np.zeros((2, 3))
        self.path_time_constant = path_time_constant if hold_path else None
        self.path_speed = path_speed if hold_path else None

    #: Recompute a leg's vertical-step column J^+ e_z at most this often [s].
    RECOMPUTE = 0.01

    def reset(self) -> None:
        """Back to the plan (no offsets)."""
        self.held[:] = self.target[:] = self.offset[:] = 0.0
        self.offset_rate[:] = self.offset_acc[:] = 0.0
        self._swing[:] = -1
        self.body_offset = 0.0
        self._column.clear()
        self._column_time[:] = -np.inf
        self._next[:] = 0
        self._active = False
        self._body_rate = self._body_acc = 0.0
        self.mode[:] = rek.TOUCH_PLANNED
        self.since[:] = self.aim[:] = self._before[:] = self._gap[:] = self.shift[:] = 0.0
        self._scalars[:rek.LANDING_TWO] = 0.0
        keep = [rek.PATH_ON, rek.PATH_TAU, rek.PATH_VMAX, rek.PATH_WMAX, rek.PATH_RECOMPUTE]
        kept = self.path[keep].copy()
        self.path[:] = 0.0
        self.path[keep] = kept
        nominal = self.holds[:, rek.HOLD_NX:rek.HOLD_NY + 1].copy()
        self.holds[:] = 0.0
        if self.hold_path:
            self.holds[:, rek.HOLD_NX:rek.HOLD_NY + 1] = nominal
            self.holds[:, rek.HOLD_CTIME] = -np.inf
        self.h_columns[:] = 0.0

    def drifted_landing(self, name: str, k: int, t: float, q: np.ndarray) -> float:
        """The landing offset of swing k of a leg, from the body's drift at liftoff t."""
        footholds = self.plan.footholds[name]
        planned = self.plan.body_pose(t)
        yaw_plan = _yaw(planned[3:7])
        yaw_now = _yaw(q[3:7])
        turn = yaw_now - yaw_plan
        c, s = math.cos(turn), math.sin(turn)
        landing = footholds.frames[k + 1]
        rel = landing[:2] - planned[:2]
        moved = q[:2] + np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])
        r = self._radius[name]
        h_plan = landing[2]
        height = float(self.terrain.height(moved[0], moved[1]))
        normal = np.asarray(self.terrain.normal(moved[0], moved[1]), dtype=float).reshape(3)
        return height + r * float(normal[2]) - h_plan

    def update(self, t: float, q: np.ndarray, contacts: np.ndarray | None = None) -> None:
        """Advance the offsets to time t from the measured configuration q.

        ``contacts``: each leg's foot contact row over the last step (legs,
        CONTACT_OUT_WIDTH), the plant's :meth:`~uwrctl_pin.plants.robot_plant.RobotPlant.
        contact_rows` at the legs' feet, for the touchdowns; None senses none (the offsets
        as planned).
        """
        for i, name in enumerate(self.legs):
            lo, td = self._liftoff[i], self._touchdown[i]
            k = self._next[i]  # time only moves forward: walk the swings in order
            while k < lo.size and t >= td[k]:
                k += 1
            self._next[i] = k
            swinging = k < lo.size and lo[k] <= t < td[k]
            if swinging and self._swing[i] != k:  # liftoff: where will this foot land?
                self.held[i] = self.offset[i]
                self.target[i] = self.drifted_landing(name, k, t, q)
                self._swing[i] = k
                self._before[i] = self.aim[i]
                self.aim[i] = self.target[i]
                self.mode[i] = rek.TOUCH_PLANNED
        touch = self._blind
        if contacts is not None and self.touchdown:
            self._feet[:] = contacts
            touch = self._touch
        scalars = self._scalars
        scalars[rek.LANDING_BODY] = self.body_offset
        scalars[rek.LANDING_RATE] = self._body_rate
        scalars[rek.LANDING_ACC] = self._body_acc
        scalars[rek.LANDING_ACTIVE] = float(self._active)
        # The compiled engine's own function: the same arithmetic in both loops.
        rek.landing_update(float(t), self._liftoff, self._touchdown, self.held, self.target,
                           self.offset, self.offset_rate, self.offset_acc, self._swing,
                           self._next, scalars, self._apex, self._ground, self.mode,
                           self.since, self.aim, self._before, self._gap, self._feet, touch,
                           self._radii, self.shift)
        rek.path_update(float(t), q, self._liftoff, self._touchdown, self._next,
                        self.path_times, self.path_table, self.path, self.holds)
        self.body_offset = float(scalars[rek.LANDING_BODY])
        self._body_rate = float(scalars[rek.LANDING_RATE])
        self._body_acc = float(scalars[rek.LANDING_ACC])
        self._active = bool(scalars[rek.LANDING_ACTIVE] != 0.0)

    def apply(self, q_d: np.ndarray, v_d: np.ndarray, a_d: np.ndarray, t: float = 0.0
              ) -> None:
        """Move the joint references (robot joint order, in place) by the offsets at t."""
        holding = self.hold_path
        if not self._active and not holding:
            return
        beta, beta_rate, beta_acc = self.body_offset, self._body_rate, self._body_acc
        for i, name in enumerate(self.legs):
            dz = self.offset[i] - beta
            dzd = self.offset_rate[i] - beta_rate
            dzdd = self.offset_acc[i] - beta_acc
            moved = self._active and not (dz == 0.0 and dzd == 0.0 and dzdd == 0.0)
            row = self.holds[i]
            held = holding and bool(np.any(row[rek.HOLD_OX:rek.HOLD_AY + 1] != 0.0))
            if not moved and not held:
                continue
            s = self._slices[name]
            if moved and (abs(t - self._column_time[i]) >= self.RECOMPUTE
                          or name not in self._column):
                self._column[name] = self.vertical_column(name, q_d[s])
                self._column_time[i] = t
            if held and abs(t - row[rek.HOLD_CTIME]) >= self.path[rek.PATH_RECOMPUTE]:
                self.h_columns[i, :, :s.stop - s.start] = \
                    self.horizontal_columns(name, q_d[s], t)
                row[rek.HOLD_CTIME] = t
            if moved:
                column = self._column[name]
                q_d[s] += dz * column
                v_d[s] += dzd * column
                a_d[s] += dzdd * column
            if held:
                cx, cy = self.h_columns[i, 0, :s.stop - s.start], \
                    self.h_columns[i, 1, :s.stop - s.start]
                q_d[s] += row[rek.HOLD_OX] * cx + row[rek.HOLD_OY] * cy
                v_d[s] += row[rek.HOLD_VX] * cx + row[rek.HOLD_VY] * cy
                a_d[s] += row[rek.HOLD_AX] * cx + row[rek.HOLD_AY] * cy

    def vertical_column(self, name: str, q_leg: np.ndarray) -> np.ndarray:
        """J^+ e_z of a leg at its joints q_leg: the joint motion of a vertical foot step.

        J is the foot's frame Jacobian (translation, world-aligned) of the leg's fixed-base
        model.
        """
        J = self._jacobian(name, q_leg)
        return np.linalg.solve(J, _UP) if J.shape[1] == 3 else np.linalg.pinv(J)[:, 2]

    def _jacobian(self, name: str, q_leg: np.ndarray) -> np.ndarray:
        """The foot's frame Jacobian (translation, world-aligned) of a leg's fixed-base model
        at q_leg; the last one again for the same leg and joints (a tick whose vertical and
        horizontal columns are both due asks twice)."""
        key = (name, q_leg.tobytes())
        if self._last_jacobian is None or self._last_jacobian[0] != key:
            leg = self._legs[name]
            J = pin.computeFrameJacobian(leg.model, leg.data, q_leg, self._frames[name],
                                         pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            self._last_jacobian = (key, J)
        return self._last_jacobian[1]

    def horizontal_columns(self, name: str, q_leg: np.ndarray, t: float) -> np.ndarray:
        """(2, joints) J^+ e_x, J^+ e_y of a leg at q_leg: the joint motion of a foot step.

        Along the world's x and y, carried into the planned body frame at t (its yaw); J as
        in :meth:`vertical_column`.
        """
        J = self._jacobian(name, q_leg)
        # the planned yaw from the hold's table (the plan's body_pose costs 0.3 ms a call)
        yaw = float(np.interp(t, self.path_times, self.path_table[:, 2]))
        c, s = math.cos(yaw), math.sin(yaw)
        steps = np.array([[c, s], [-s, c], [0.0, 0.0]])  # R^T e_x, R^T e_y
        return (np.linalg.solve(J, steps) if J.shape[1] == 3
                else np.linalg.pinv(J) @ steps).T

    def kernel_form(self) -> dict[str, Any] | None:
        """The state a compiled engine advances as :meth:`update` and :meth:`apply` do, or None.

        Live arrays, one entry per leg: ``held``, ``target``, ``offset``, ``offset_rate``,
        ``offset_acc``, ``column_time``, ``since``, ``aim``, ``before``, ``gap``, ``shift``,
        ``radius`` (the feet's sphere radii) (float), ``swing``, ``next``, ``mode`` (int64);
        the plan's ``liftoff`` and ``touchdown`` times, swing ``apex`` and foothold heights
        ``ground`` per leg (tuples); ``touch`` the touchdown's parameters
        (robot_engine_kernels.TOUCH_*); copies of ``scalars`` (body
        offset, its rate and acceleration, whether any offset is active) and ``columns``
        (legs, max joints) the legs' J^+ e_z (zeros where none), which :meth:`restore`
        takes back; ``recompute``: :attr:`RECOMPUTE`; the path hold's live ``path_times``,
        ``path_table`` (the planned body's x, y, yaw), ``path`` (its state,
        robot_engine_kernels.PATH_*), ``holds`` (legs, HOLD_WIDTH) and ``h_columns``
        (legs, 2, max joints: J^+ of the world's x and y in the planned body frame,
        :meth:`horizontal_columns`). The engine calls
        :meth:`drifted_landing` at each liftoff and :meth:`vertical_column` (and with the
        hold :meth:`horizontal_columns`) where a column is due, as :meth:`update` and
        :meth:`apply` do. None for a subclass that overrides any of these methods.
        """
        cls = type(self)
        if any(getattr(cls, name) is not getattr(LandingCorrection, name)
               or name in vars(self) for name in ("update", "apply", "reset",
                                                  "drifted_landing", "vertical_column",
                                                  "horizontal_columns")):
            return None
        width = max(self._slices[name].stop - self._slices[name].start for name in self.legs)
        columns = np.zeros((len(self.legs), width))
        for i, name in enumerate(self.legs):
            if name in self._column:
                columns[i, :self._column[name].size] = self._column[name]
        return {"held": self.held, "target": self.target, "offset": self.offset,
                "offset_rate": self.offset_rate, "offset_acc": self.offset_acc,
                "column_time": self._column_time, "swing": self._swing, "next": self._next,
                "liftoff": self._liftoff, "touchdown": self._touchdown,
                "apex": self._apex, "ground": self._ground, "mode": self.mode,
                "since": self.since, "aim": self.aim, "before": self._before, "gap": self._gap,
                "touch": self._touch if self.touchdown else self._blind,
                "radius": self._radii, "shift": self.shift,
                "path_times": self.path_times, "path_table": self.path_table,
                "path": self.path, "holds": self.holds, "h_columns": self.h_columns,
                "scalars": np.array([self.body_offset, self._body_rate, self._body_acc,
                                     float(self._active)]),
                "columns": columns, "recompute": float(self.RECOMPUTE)}

    def restore(self, scalars: np.ndarray, columns: np.ndarray) -> None:
        """Take back a compiled engine's ``scalars`` and ``columns`` (see :meth:`kernel_form`)."""
        self.body_offset = float(scalars[0])
        self._body_rate, self._body_acc = float(scalars[1]), float(scalars[2])
        self._active = bool(scalars[3] != 0.0)
        for i, name in enumerate(self.legs):
            if math.isfinite(self._column_time[i]):
                p = self._slices[name].stop - self._slices[name].start
                self._column[name] = columns[i, :p].copy()


_UP = np.array([0.0, 0.0, 1.0])


def _yaw(quaternion: np.ndarray) -> float:
    x, y, z, w = (float(v) for v in quaternion)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
