"""A walking plan of a legged robot on a known terrain: body path, footholds, joint references.

:func:`plan_walk` precomputes everything a walk needs before it starts (issue 24, item 1):

1. **Body** (:class:`BodyPath`): the command (:class:`BodyCommand`) is a body-frame
   velocity ``v (cos d, sin d)`` and a yaw rate w, both scaled by the ramp
   ``sigma(t / ramp)`` (the quintic smoothstep, ``10 u^3 - 15 u^4 + 6 u^5``). With the
   progress ``S(t) = int_0^t sigma`` [s] (closed form, ``t - ramp / 2`` after the ramp) the
   planar pose is the closed-form arc ``psi = psi0 + w S``,
   ``x = x0 + v S cos(psi0 + d + w S / 2) sinc(w S / 2)``, y likewise with sin (a straight
   line at w = 0). Its height is ``Z(S) + height``: Z the mean terrain height under the
   nominal footholds along the path, smoothed by a Gaussian of half a gait period (in S)
   and carried by a uniform cubic B-spline (C2, so the body's acceleration is continuous);
   roll = pitch = 0. Velocities and accelerations follow by the chain rule (they move the
   feet in the body frame). Given the robot's inertia (``plan_walk(inertia=...)``: the
   plant's, with the water's added mass), the body is then shifted against the swinging
   legs' momentum (:func:`plan_balance`, a few millimetres about the path), so that the
   stance feet's summed force does not swing with the legs and a third pass of the IK
   follows the shifted body.
2. **Footholds**: each leg's nominal foothold is its foot frame in the body frame in the
   standing posture. The touchdown of every step is that point carried by the planned body
   pose at the middle of the next stance (so the stance foot is symmetric about the
   nominal), dropped onto the terrain: the foot frame is the centre of the foot's sphere
   (``robot.foot_radius``), so it sits at ``s + r n(s)`` above the surface point s below the
   nominal. A stance foot's contact point is fixed in the world; a sphere foot's centre
   rolls about it as the shank turns (:func:`rolling_footholds`: ``omega x r n``, 4-5 mm
   per stance on the crab, whose body walked 110 % of its command while its plan held the
   centres fixed), from the first IK pass's shank turn and solved by a second pass.
   A swing goes from its liftoff point (where the roll left the centre) to its touchdown
   point in ``(1 - duty) T``: vertically up to ``max(terrain along the segment,
   sampled at half the terrain's cell) + r + step_height`` over its first half and down
   over its second (quintic smoothsteps), horizontally over the middle
   ``1 - 2 SWING_LIFT_SHARE`` of it: the whole swing (:data:`SWING_LIFT_SHARE` = 0), at a
   cruise (:func:`swing_progress`: its speed ramps up over the first :data:`SWING_RAMP`
   of the swing, holds, and ramps down over the last, so that its peak is 1.33 times its
   mean, not 1.875 times as a quintic smoothstep's, nor 3.1 times as one over the middle
   60 %); the water's drag on a swinging leg goes with the square of its speed, and its
   reaction on the body is what the stance feet's friction must hold (the crab walking
   forward at 0.25 m/s, crab-robot-close, fell behind at 59 % of its command with the
   quintic over the middle 60 %, at 89 % (nonsingular) and 85 % (integral) over the whole
   swing, and walks 95.6 % and 94.8 % at the cruise). The foot still leaves the ground
   steeply: its height rises as ``80 tau^3`` of the swing's rise while its horizontal move
   goes as ``21 tau^3`` of the step (``10 tau^3`` as a quintic). Every piece has zero
   velocity and acceleration at its ends, and the rolls' rates at liftoff and touchdown
   enter and leave the swing by the quintic Hermite's rate terms: the path is C2.
3. **Joint references** (:class:`WalkReference`): on a grid of ``grid`` seconds plus every
   liftoff, touchdown, swing knot, load-ramp end and the body ramp's end, each foot target
   is expressed in the body frame (the planned body pose inverse times the world target,
   with its velocity and acceleration) and solved on the fixed-base ``robot.leg(name)``
   (whose world frame is the body frame) by :class:`~uwrctl_pin.walking.ik.FootIK` (full 3-D
   position task, warm-started from the previous node), then ``v = J^+ pdot`` and
   ``a = J^+ (pddot - Jdot v)``; between nodes a quintic Hermite
   (:func:`~uwrctl_pin.walking.reference.hermite_table`, with a period longer than the run
   so that it never wraps).
4. **Feed-forward**: at every node what each leg's fixed-base model (1) does not hold: the
   stance torques of the planned configuration,
   ``robot.stance_torques(q_plan, stance, buoyancy(q_plan), weights)``, or with the
   water's force at the planned state, ``water_force(q_plan, v_plan)`` (the plant's: its
   buoyancy and its drag on the body and the swinging legs, against the current; without
   it the laws build the force that holds a current only from their errors), less the legs' own
   gravity ``g(q_plan)`` (every law's model torque already holds that: counted twice, the
   legs would push the body up by their own weight), so ``-J^T F - f_buoyancy`` on the
   legs' joints; linearly interpolated between nodes (:attr:`WalkPlan.static_table` keeps
   the whole static torques). Chosen for continuity: each stance foot's weight in the
   force distribution (``min sum |F|^2 / w``) ramps from 0 to 1 over ``load_ramp`` after
   touchdown and back to 0 over the same before liftoff (quintic smoothstep), so a foot is
   loaded and unloaded continuously; a swing leg's share is 0 (its joints hold its own
   weight only).

Cost: everything is precomputed per step before the run (nothing is solved online): per
node and leg one warm-started IK solve (three forward kinematics, one Jacobian), one SVD and
one Jdot v, twice for a sphere foot (the roll's second pass, and one frame Jacobian and
pseudo-inverse per stance node between them) and once more for the balanced body, per
node one balance of the feet's forces (and with ``water_force`` one water stage), and per
balance knot (40 a period) one inertia. The bundled 30 s crab walks take about 4 s
(:attr:`WalkPlan.precompute_seconds`; 2.3-2.9 s before the balance's pass, 1.0 s with
one pass). Online, a reference
costs a compiled table look-up and the feed-forward a compiled linear interpolation. Node
counts are refused beyond :data:`~uwrctl_pin.limits.MAX_WALK_NODES` before any work.

Unreachable targets, joint limits and singular configurations raise
:class:`~uwrctl_pin.exceptions.WorkspaceError` naming the leg, the time and the point.
"""

from __future__ import annotations

import copy
import math
import numbers
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..effects.terrain import Terrain
from ..exceptions import GaitError, ParameterError, WorkspaceError
from ..limits import MAX_WALK_NODES, MIN_SWING_TICKS
from ..robot.robot import Robot
from ..sim.kernels import lerp_table
from ..sim.references import Reference
from ..walking.ik import FootIK
from ..walking.reference import hermite_coefficients, hermite_table
from ..walking.stance import MIN_CONDITIONING
from .gait import GaitSchedule, RobotGait, hull_edges, support_margin
from .standing import standing_angles

__all__ = ["BodyCommand", "BodyPath", "Sway", "WalkReference", "WalkPlan", "plan_walk",
           "plan_sway", "sway_target", "weight_centre", "chebyshev_centre", "lerp_table",
           "SWING_LIFT_SHARE", "SMOOTHING_PERIODS", "DEFAULT_GRID", "rolling_footholds",
           "plan_balance", "BALANCE_STEP", "swing_progress", "SWING_RAMP"]

#: Share of the swing at each end where the foot moves vertically only (module docstring,
#: item 2: 0, the horizontal move spread over the whole swing).
SWING_LIFT_SHARE = 0.0
#: Share of the swing at each end over which its horizontal speed ramps to its cruise
#: (:func:`swing_progress`).
SWING_RAMP = 0.25
#: Standard deviation of the body height's smoothing, in gait periods of progress S.
SMOOTHING_PERIODS = 0.5
#: Default grid step of the joint references [s].
DEFAULT_GRID = 0.005
#: First-order corrections of a rolling foot's roll (:func:`rolling_footholds`): the roll
#: shortens the shank's turn it comes from (by about its share of the step, 7 % on the
#: crab), so each correction shrinks the roll's error by that share: two leave 0.5 % of it
#: (0.02 mm per stance on the crab).
ROLLING_PASSES = 2
#: The knots of the body's balance (:func:`plan_balance`), as a share of the gait period.
BALANCE_STEP = 1.0 / 40.0
#: Smallest sigma_min / sigma_max of a foot Jacobian along the plan.
PLAN_MIN_CONDITIONING = 1e-2


def smoothstep(u: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic smoothstep ``10 u^3 - 15 u^4 + 6 u^5`` with its first two derivatives.

    u is clipped to [0, 1]; both derivatives are zero at both ends.
    """
    x: np.ndarray = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    x2 = x * x
    return (x2 * x * (10.0 + x * (-15.0 + 6.0 * x)),
            30.0 * x2 * (1.0 - x) ** 2,
            60.0 * x * (1.0 - x) * (1.0 - 2.0 * x))


def swing_progress(u: ArrayLike, ramp: float | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s, ds/du, d2s/du2): a swing's horizontal progress over u in [0, 1], at a cruise.

    Its speed ramps up over the first ``ramp`` of the swing (the cubic smoothstep
    ``3 x^2 - 2 x^3`` of the cruise speed, so the acceleration is continuous and 0 at both
    ends: C2), holds, and ramps down over the last ``ramp``; the cruise speed
    ``1 / (1 - ramp)`` times the mean (:data:`SWING_RAMP` = 0.25: 1.33 times, where the
    quintic smoothstep peaks at 1.875). The water's drag on a swinging leg goes with the
    square of its speed: at the peak 0.51 times the quintic's, and its mean over the swing
    1.22 times the mean speed's square against the quintic's 1.43 (module docstring, item
    2). Outside [0, 1] held at 0 or 1.
    """
    ramp = SWING_RAMP if ramp is None else ramp
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    if ramp <= 0.0:
        return u, np.ones_like(u), np.zeros_like(u)
    top = 1.0 / (1.0 - ramp)
    late = u > 0.5
    w = np.where(late, 1.0 - u, u)  # the ramp from the nearer end
    x = np.minimum(w / ramp, 1.0)
    on = w < ramp
    s_near = np.where(on, top * ramp * (x ** 3 - 0.5 * x ** 4),
                      top * (0.5 * ramp + (w - ramp)))
    v = np.where(on, top * (3.0 * x ** 2 - 2.0 * x ** 3), top)
    a = np.where(on, top * (6.0 * x - 6.0 * x ** 2) / ramp, 0.0)
    return np.where(late, 1.0 - s_near, s_near), v, np.where(late, -a, a)


def _real(name: str, value: object, low: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if low is not None and (value < low or (strict and value == low)):
        raise ParameterError(f"{name} must be {'>' if strict else '>='} {low:g}, got {value!r}")
    return value


@dataclass(frozen=True)
class BodyCommand:
    """What the body does: speed, direction and yaw rate in its plane, height, ramp.

    Attributes:
        speed: Walking speed [m/s] (>= 0).
        direction: Direction of the velocity in the body frame [rad] from +x towards +y;
            pi/2 = +y, the crab's sideways walk (the default).
        yaw_rate: Turn rate [rad/s] (counter-clockwise seen from above).
        height: Body frame above the smoothed terrain under the feet [m] (> 0); None = the
            standing height.
        ramp: Time [s] over which speed and yaw rate rise from 0 (>= 0; quintic smoothstep).

    Raises:
        ParameterError: A negative speed, height or ramp, or a value that is not finite.
    """

    speed: float = 0.1
    direction: float = 0.5 * math.pi
    yaw_rate: float = 0.0
    height: float | None = None
    ramp: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _real("command speed [m/s]", self.speed, 0.0))
        object.__setattr__(self, "direction", _real("command direction [rad]", self.direction))
        object.__setattr__(self, "yaw_rate", _real("command yaw rate [rad/s]", self.yaw_rate))
        if self.height is not None:
            object.__setattr__(self, "height", _real("command height [m]", self.height, 0.0,
                                                     strict=True))
        object.__setattr__(self, "ramp", _real("command ramp [s]", self.ramp, 0.0))

    def describe(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {"speed": self.speed, "direction": self.direction, "yaw_rate": self.yaw_rate,
                "height": self.height, "ramp": self.ramp}


class BodyPath:
    """The planned body pose (module docstring, item 1) with its rates.

    Args:
        command: The body command (its height set).
        start: (x0, y0, psi0) of the body at t = 0 [m, m, rad].
        nominal: (n_legs, 3) nominal foot frames in the body frame [m].
        terrain: The terrain.
        period: Gait period T [s] (sets the smoothing and the sampling of Z).
        duration: Length of the plan [s].
        delay: The body starts moving here [s] (it stands still before).
    """

    def __init__(self, command: BodyCommand, start: Sequence[float], nominal: np.ndarray,
                 terrain: Terrain, period: float, duration: float, delay: float = 0.0
                 ) -> None:
        self.command = command
        self.delay = float(delay)
        self.start = tuple(float(s) for s in start)
        if command.height is None:
            raise ParameterError("a body path needs the command's height set")
        self.height = float(command.height)
        self.step = period / 20.0
        s_end = float(self.progress(np.array([duration]))[0][0]) + 2.0 * period
        n = int(math.ceil(s_end / self.step)) + 1
        S = self.step * np.arange(n)
        x, y, psi = self.planar(S)[:3]
        c, s = np.cos(psi), np.sin(psi)
        fx = x[:, None] + c[:, None] * nominal[None, :, 0] - s[:, None] * nominal[None, :, 1]
        fy = y[:, None] + s[:, None] * nominal[None, :, 0] + c[:, None] * nominal[None, :, 1]
        raw = np.mean(terrain.height(fx, fy), axis=1)
        sigma = SMOOTHING_PERIODS * period / self.step
        half = int(math.ceil(4.0 * sigma))
        kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
        kernel /= kernel.sum()
        smooth = np.convolve(np.pad(raw, half, mode="edge"), kernel, mode="valid")
        #: Control points of the cubic B-spline Z (two edge copies each side).
        self.control = np.pad(smooth, 2, mode="edge")
        self.s_max = S[-1]
        #: The CoM's sway (:class:`Sway`, world xy added to the position) or None.
        self.sway: Sway | None = None
        #: The body's balance of the legs' momentum (:func:`plan_balance`, world xyz added
        #: to the position) or None.
        self.balance: Sway | None = None

    # ------------------------------------------------------------------ progress, plane
    def progress(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(S, dS/dt, d2S/dt2) at t: the ramped progress [s] (0 before the delay)."""
        t = np.asarray(t, dtype=float) - self.delay
        R = self.command.ramp
        if R == 0.0:
            on = t >= 0.0
            return np.where(on, t, 0.0), on.astype(float), np.zeros_like(t)
        u = np.clip(t / R, 0.0, 1.0)
        sig, dsig, _ = smoothstep(u)
        S = np.where(t >= R, t - 0.5 * R, R * u ** 4 * (2.5 + u * (-3.0 + u)))
        return np.where(t > 0.0, S, 0.0), sig, dsig / R

    def planar(self, S: ArrayLike) -> tuple[np.ndarray, ...]:
        """(x, y, psi, x', y', psi', x'', y''): the pose at progress S and its S-rates."""
        S = np.asarray(S, dtype=float)
        v, d, w = self.command.speed, self.command.direction, self.command.yaw_rate
        x0, y0, psi0 = self.start
        half = 0.5 * w * S
        chord = v * S * np.sinc(half / math.pi)
        mid = psi0 + d + half
        heading = psi0 + d + w * S
        x, y = x0 + chord * np.cos(mid), y0 + chord * np.sin(mid)
        cos, sin = np.cos(heading), np.sin(heading)
        return (x, y, psi0 + w * S, v * cos, v * sin, np.full_like(S, w),
                -v * w * sin, v * w * cos)

    def terrain_level(self, S: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Z, Z', Z''): the smoothed terrain under the footprint at progress S (B-spline)."""
        s: np.ndarray = np.clip(np.asarray(S, dtype=float), 0.0, self.s_max)
        f = s / self.step
        j = np.minimum(np.floor(f).astype(int), self.control.size - 5)
        u = f - j
        P = self.control
        p0, p1, p2, p3 = P[j], P[j + 1], P[j + 2], P[j + 3]  # P[j + 1] is node j
        m = 1.0 - u
        Z = (m ** 3 * p0 + (3 * u ** 3 - 6 * u ** 2 + 4) * p1
             + (-3 * u ** 3 + 3 * u ** 2 + 3 * u + 1) * p2 + u ** 3 * p3) / 6.0
        dZ = (-3 * m ** 2 * p0 + (9 * u ** 2 - 12 * u) * p1 + (-9 * u ** 2 + 6 * u + 3) * p2
              + 3 * u ** 2 * p3) / (6.0 * self.step)
        ddZ = (6 * m * p0 + (18 * u - 12) * p1 + (-18 * u + 6) * p2 + 6 * u * p3) \
            / (6.0 * self.step ** 2)
        return Z, dZ, ddZ

    def state(self, t: ArrayLike) -> tuple[np.ndarray, ...]:
        """(position (n, 3), velocity (n, 3), acceleration (n, 3), yaw, yaw rate, yaw acc)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        S, dS, ddS = self.progress(t)
        x, y, psi, x1, y1, psi1, x2, y2 = self.planar(S)
        Z, Z1, Z2 = self.terrain_level(S)
        position = np.stack([x, y, Z + self.height], axis=1)
        velocity = np.stack([x1, y1, Z1], axis=1) * dS[:, None]
        acceleration = np.stack([x2, y2, Z2], axis=1) * (dS ** 2)[:, None] \
            + np.stack([x1, y1, Z1], axis=1) * ddS[:, None]
        for shift in (self.sway, self.balance):
            if shift is not None:
                o, do, ddo = shift.evaluate(t)
                d = o.shape[1]
                position[:, :d] += o
                velocity[:, :d] += do
                acceleration[:, :d] += ddo
        return position, velocity, acceleration, psi, psi1 * dS, psi1 * ddS

    def poses(self, t: ArrayLike) -> np.ndarray:
        """(n, 7) xyz + quaternion (x, y, z, w) of pure yaw."""
        position, _, _, psi = self.state(t)[:4]
        half = 0.5 * psi
        zeros = np.zeros_like(psi)
        return np.column_stack([position, zeros, zeros, np.sin(half), np.cos(half)])


class Sway:
    """A horizontal shift of the body (world xy) through knots: a C2 quintic Hermite.

    The knots' rates are Catmull-Rom's, ``v_k = (o_{k+1} - o_{k-1}) / (t_{k+1} - t_{k-1})``,
    their accelerations the same difference of the rates, both 0 at the first and last
    knot (:func:`~uwrctl_pin.walking.reference.hermite_coefficients` between knots); o_0
    before the first knot and the last after. The body passes through each knot's shift
    without stopping (a stop at each, smoothsteps between, asked 2-3 times the
    acceleration: a crawl's sway crosses a support triangle every (1 - duty) T).

    Attributes:
        times: (K,) increasing knot times [s]; offsets: (K, 2) the shifts there [m].
    """

    def __init__(self, times: np.ndarray, offsets: np.ndarray) -> None:
        self.times = np.asarray(times, dtype=float)
        offsets = np.asarray(offsets, dtype=float)
        # (K, 2) a horizontal shift; (K, 3) one with a height (plan_balance)
        self.offsets = offsets if offsets.ndim == 2 and offsets.shape[1] == 3 \
            else offsets.reshape(-1, 2)
        if self.times.size != self.offsets.shape[0] or self.times.size < 1 \
                or np.any(np.diff(self.times) <= 0.0):
            raise ParameterError("a sway needs increasing knot times, one offset each")
        K = self.times.size
        d = self.offsets.shape[1]
        V, A = np.zeros((K, d)), np.zeros((K, d))
        if K > 2:
            span = (self.times[2:] - self.times[:-2])[:, None]
            V[1:-1] = (self.offsets[2:] - self.offsets[:-2]) / span
            A[1:-1] = (V[2:] - V[:-2]) / span
        self.rates, self.accelerations = V, A
        self.coeffs = hermite_coefficients(self.times, self.offsets, V, A) if K > 1 else None

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(o, o', o'') at t: (n, d) each (d = 2, or 3 with a height)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        K = self.times.size
        d = self.offsets.shape[1]
        o, do, ddo = (np.repeat(self.offsets[:1], t.size, axis=0), np.zeros((t.size, d)),
                      np.zeros((t.size, d)))
        if self.coeffs is None:
            return o, do, ddo
        after = t >= self.times[-1]
        o[after] = self.offsets[-1]
        inside = (t > self.times[0]) & ~after
        if not np.any(inside):
            return o, do, ddo
        ti = t[inside]
        j = np.clip(np.searchsorted(self.times, ti, side="right") - 1, 0, K - 2)
        h = (self.times[j + 1] - self.times[j])[:, None]
        u = ((ti - self.times[j]) / h[:, 0])[:, None]
        c = self.coeffs[j]  # (n, 6, 2)
        o[inside] = c[:, 0] + u * (c[:, 1] + u * (c[:, 2] + u * (c[:, 3] + u * (
            c[:, 4] + u * c[:, 5]))))
        do[inside] = (c[:, 1] + u * (2 * c[:, 2] + u * (3 * c[:, 3] + u * (
            4 * c[:, 4] + u * 5 * c[:, 5])))) / h
        ddo[inside] = (2 * c[:, 2] + u * (6 * c[:, 3] + u * (12 * c[:, 4] + u * 20
                                                              * c[:, 5]))) / h ** 2
        return o, do, ddo

    def peak_acceleration(self, until: float | None = None) -> float:
        """The largest |o''| [m/s^2] (sampled at 200 points per knot interval) up to ``until``.

        ``until``: the walk's end [s] (None: the last knot). The sway's last interval, the
        hold after the last swing (:func:`plan_sway`), is short and turns the last rate
        to rest; past the walk's end it never runs, so a walk's rules measure up to it.
        """
        if self.coeffs is None:
            return 0.0
        t = np.concatenate([np.linspace(a, b, 200) for a, b in zip(self.times[:-1],
                                                                    self.times[1:],
                                                                    strict=True)])
        if until is not None:
            t = t[t <= until]
            if t.size == 0:
                return 0.0
        return float(np.max(np.linalg.norm(self.evaluate(t)[2], axis=1)))


def _hull_halfplanes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(normals (e, 2), offsets (e,)): the convex hull of points (n, 2) as ``N x <= b``.

    Each hull edge is a pair of points with every other point on its left (a handful of
    feet: :func:`~.gait.hull_edges`); outward unit normals.
    """
    normals, offsets = [], []
    for i, j in hull_edges(points, min_length=1e-9, proper=False):
        d = points[j] - points[i]
        nrm = np.array([d[1], -d[0]]) / float(np.hypot(*d))  # outward: the right of i -> j
        normals.append(nrm)
        offsets.append(float(nrm @ points[i]))
    return np.array(normals).reshape(-1, 2), np.array(offsets)


def chebyshev_centre(points: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre (2,), radius): the largest circle inside the convex hull of points (n, 2).

    Its centre is equidistant from three edges: every triple of edges' equations
    ``n_e . x + r = b_e`` is solved and the feasible solution of largest r kept (exact;
    a support polygon has at most a few edges). Radius 0 (and the points' mean) for fewer
    than three non-collinear points.
    """
    N, b = _hull_halfplanes(points)
    best, centre = 0.0, points.mean(axis=0)
    e = N.shape[0]
    for i in range(e):
        for j in range(i + 1, e):
            for k in range(j + 1, e):
                M = np.column_stack([N[[i, j, k]], np.ones(3)])
                if abs(np.linalg.det(M)) < 1e-12:
                    continue
                x = np.linalg.solve(M, b[[i, j, k]])
                if x[2] > best and np.all(N @ x[:2] + x[2] <= b + 1e-9):
                    best, centre = float(x[2]), x[:2]
    return centre, best


def sway_target(feet: np.ndarray, com: np.ndarray, share: float) -> np.ndarray:
    """The point nearest com inside the support polygon shrunk by ``share`` x its inradius.

    The support polygon of the feet (n, 2) is ``N x <= b``; the target is
    ``argmin |x - com|^2`` subject to ``N x <= b - share r`` (daqp), r the polygon's
    inradius (:func:`chebyshev_centre`): share 0 moves the CoM only onto the polygon, share
    1 to the point of largest margin (the incentre of a triangle).
    """
    import daqp

    N, b = _hull_halfplanes(feet)
    centre, r = chebyshev_centre(feet)
    if r <= 0.0 or N.shape[0] < 3:
        return centre
    x, _, flag, _ = daqp.solve(np.eye(2), -np.asarray(com, dtype=float), N,
                               b - share * r * (1.0 - 1e-9), np.full(b.size, -1e30))
    return np.asarray(x, dtype=float) if flag == 1 else centre


def weight_centre(robot: Robot, q: np.ndarray,
                  buoyancy: Callable[[np.ndarray], ArrayLike] | None = None) -> np.ndarray:
    """Where the robot's weight less its buoyancy acts (world, 3,): what its feet must carry.

    Dry, the centre of mass c. Wet, the net static force ``F = m g + F_b`` (F_b, M_b the
    water's buoyancy wrench at the body frame, the base rows of ``buoyancy(q)`` turned to
    the world) and its moment about the body frame's origin o, ``M = (c - o) x m g + M_b``,
    act along one vertical line; the point returned is that line's point at c's height:
    ``o + (-M_y / F_z, M_x / F_z, c_z - o_z)`` for a vertical gravity. A support polygon must
    contain this point, not c: in seawater go1's buoyancy takes 55 % of its weight, and a
    centre of buoyancy 1 cm from c moves the point 1.2 cm. A robot that floats
    (``F_z >= 0``) or a gravity that is not vertical gets c.
    """
    model = robot.model
    data = model.createData()
    com = pin.centerOfMass(model, data, q)
    if buoyancy is None:
        return com
    g = np.asarray(model.gravity.linear, dtype=float)
    if abs(g[0]) > 1e-12 or abs(g[1]) > 1e-12:
        return com
    fb = np.asarray(buoyancy(np.array(q, dtype=float)), dtype=float)
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    origin = np.asarray(q[:3], dtype=float)
    weight = float(pin.computeTotalMass(model)) * g
    force = weight + R @ fb[:3]
    if force[2] >= 0.0:
        return com
    moment = np.cross(com - origin, weight) + R @ fb[3:6]
    return origin + np.array([-moment[1] / force[2], moment[0] / force[2],
                              com[2] - origin[2]])


def _smooth(x: np.ndarray, sigma: float) -> np.ndarray:
    """x (n, d) smoothed along its rows by a Gaussian of ``sigma`` rows (edges held)."""
    half = int(math.ceil(4.0 * sigma))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(x, ((half, half), (0, 0)), mode="edge")
    return np.stack([np.convolve(padded[:, c], kernel, mode="valid")
                     for c in range(x.shape[1])], axis=1)


def plan_balance(robot: Robot, body: BodyPath, references: Mapping[str, WalkReference],
                 duration: float, period: float,
                 inertia: Callable[[np.ndarray], ArrayLike]) -> Sway:
    """The body's shift that keeps the robot's momentum smooth as its legs swing (item 1).

    A swinging leg's momentum, with the water it carries along (its added mass), is taken
    from the body through the stance feet: lifting the crab's three tripod legs 6 cm in
    0.17 s and stopping them moves its feet's summed normal force between 70 N and 230 N
    about its 154 N submerged weight (measured, 0.63 m/s current), and at the low the
    feet's friction no longer holds the current's drag. So the body moves against the
    legs: with ``P(t)`` the momentum of the legs' motion in the body along the plan (the
    base rows of ``inertia(q)`` times the joints' velocities, the water's added mass in
    them when ``inertia`` is the plant's
    :meth:`~uwrctl_pin.plants.robot_plant.RobotPlant.inertia`; the body's own planned
    motion, a crawl's sway included, is not countered), world frame, and ``B`` the
    robot's translational inertia (its base block), the body's velocity is shifted by
    ``-B^-1 (P - P_s)``, P_s being P smoothed by a Gaussian of :data:`SMOOTHING_PERIODS`
    gait periods (the gait's own rhythm, twice per period on a tripod, is what is taken
    out; the walk's mean motion stays). Its integral, less its own smoothed part (the shift
    oscillates about 0: the body stays on its path on average), sampled every
    :data:`BALANCE_STEP` of a period, is carried as a C2 :class:`Sway` in x, y and z. One
    pass, first order: the shift moves the stance legs' joints too (they are in P), which
    the shift computed from the unshifted plan does not see.
    """
    model = robot.model
    step = BALANCE_STEP * period
    times = np.append(np.arange(0.0, duration, step), duration)
    position, velocity, _, psi, dpsi, _ = body.state(times)
    q, v = pin.neutral(model), np.zeros(model.nv)
    momentum = np.zeros((times.size, 3))
    B = np.zeros((times.size, 3, 3))
    for k, t in enumerate(times):
        c, s = math.cos(psi[k]), math.sin(psi[k])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q[:3] = position[k]
        q[3:7] = (0.0, 0.0, math.sin(0.5 * psi[k]), math.cos(0.5 * psi[k]))
        v[:3], v[3:5], v[5] = R.T @ velocity[k], 0.0, dpsi[k]
        for name, ref in references.items():
            qd, vd, _ = ref.evaluate(float(t))
            record = robot.legs[name]
            if record.q_index.size == qd.size:
                q[record.q_index] = qd
            else:
                q = robot.with_leg_coordinates(q, name, qd)
            v[record.v_index] = vd
        M = np.asarray(inertia(q.copy()), dtype=float)
        momentum[k] = R @ (M[:3, 6:] @ v[6:])
        B[k] = R @ M[:3, :3] @ R.T
    sigma = SMOOTHING_PERIODS / BALANCE_STEP
    rate = -np.linalg.solve(B, (momentum - _smooth(momentum, sigma))[:, :, None])[:, :, 0]
    shift = np.concatenate([np.zeros((1, 3)), np.cumsum(
        0.5 * (rate[1:] + rate[:-1]) * np.diff(times)[:, None], axis=0)])
    return Sway(times, shift - _smooth(shift, sigma))


def plan_sway(schedule: GaitSchedule, footholds: Mapping[str, Footholds], body: BodyPath,
              com_offset: np.ndarray, share: float, period: float) -> Sway:
    """The CoM's sway of a one-leg-at-a-time gait (issue 33, item 2.3).

    At the middle of each swing (of one leg, the others standing) the body's shift puts
    the planned CoM's horizontal projection on :func:`sway_target`: the nearest point to
    where it would be that keeps a margin of ``share`` x the inradius of that swing's
    support polygon (the standing feet: a triangle on four legs); the least motion that
    gives the margin, so the body sways a few cm, not from centroid to centroid. Between
    these knots a C2 quintic Hermite (:class:`Sway`). It starts from no shift half a
    period before the first liftoff and holds the last shift from a knot interval (at least
    half a swing) after the last swing's middle.

    The unshifted CoM is the planned body position plus ``com_offset`` (the standing
    CoM in the body frame) turned by the planned yaw: the legs' motion moves the CoM a
    little (``WalkPlan.stability_margins`` measures the result on the true CoM).

    Raises:
        GaitError: Two legs swing at once (sway is for statically stable gaits: ``wave``).
    """
    legs = schedule.legs
    swings = sorted((float(lo), float(td), i) for i, name in enumerate(legs)
                    for lo, td in zip(schedule.liftoff[i], schedule.touchdown[i],
                                      strict=True))
    for (_, td, a), (lo, _, b) in zip(swings[:-1], swings[1:], strict=True):
        if lo < td - 1e-9:
            raise GaitError(f"sway needs one leg swinging at a time (a wave gait): legs "
                            f"'{legs[a]}' and '{legs[b]}' swing together at t = {lo:.4g} s")
    if not swings:
        return Sway(np.zeros(1), np.zeros((1, 2)))
    times = [max(0.0, swings[0][0] - 0.5 * period)]
    offsets = [np.zeros(2)]
    for lo, td, i in swings:
        mid = 0.5 * (lo + td)
        stand = [n for k, n in enumerate(legs) if k != i]
        feet = np.array([footholds[n].evaluate(np.array([mid]))[0][0, :2] for n in stand])
        position, _, _, psi = body.state(np.array([mid]))[:4]
        c, s = math.cos(psi[0]), math.sin(psi[0])
        com = position[0, :2] + np.array([c * com_offset[0] - s * com_offset[1],
                                          s * com_offset[0] + c * com_offset[1]])
        if mid > times[-1] + 1e-9:
            times.append(mid)
            offsets.append(sway_target(feet, com, share) - com)
    # The hold comes to rest over a knot interval, as the sway moves between swings: over
    # the half swing it had, the last rate stopped at twice the peak acceleration of the
    # rest of the walk (go1's crawl: 4.05 against 2.35 m/s^2, in its last 2 s).
    last = swings[-1]
    rest = max(0.5 * (last[1] - last[0]), times[-1] - times[-2] if len(times) > 1 else 0.0)
    times.append(times[-1] + rest + 1e-6)
    offsets.append(offsets[-1])
    return Sway(np.array(times), np.array(offsets))


class WalkReference(Reference):
    """A leg's joint reference of a walk: a non-wrapping quintic Hermite table.

    ``evaluate_into`` clamps t to the plan's ``[times[0], times[-1]]`` and looks up
    :func:`~uwrctl_pin.walking.reference.hermite_table` with a period longer than the plan
    (so it never wraps): q_d is C2 and v_d, a_d are its exact derivatives.

    Attributes:
        leg: Leg name; joint_names: its joints (the fixed-base Leg's order); times, q_nodes,
        v_nodes, a_nodes: the grid and the IK at its nodes.
    """

    def __init__(self, leg: str, joint_names: Sequence[str], times: np.ndarray,
                 Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> None:
        self.leg = leg
        self.joint_names = tuple(joint_names)
        self.p = Q.shape[1]
        self.times = np.ascontiguousarray(times, dtype=float)
        self.q_nodes, self.v_nodes, self.a_nodes = Q, V, A
        self.coeffs = hermite_coefficients(self.times, Q, V, A)
        self.start, self.end = float(self.times[0]), float(self.times[-1])
        self.span = 2.0 * (self.end - self.start) + 1.0

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, v_d, a_d) at t (clamped to the plan)."""
        q, v, a = np.empty(self.p), np.empty(self.p), np.empty(self.p)
        self.evaluate_into(t, q, v, a)
        return q, v, a

    def evaluate_into(self, t: float, q_d: np.ndarray, v_d: np.ndarray,
                      a_d: np.ndarray) -> None:
        """Write (q_d, v_d, a_d) at t into preallocated arrays (compiled look-up)."""
        s = min(max(float(t), self.start), self.end)
        hermite_table(s, self.start, self.span, self.times, self.coeffs, q_d, v_d, a_d)

    def kernel_form(self) -> dict[str, Any] | None:
        """The table a compiled engine looks up, unless a subclass overrides ``evaluate``.

        ``{"times", "coeffs", "start", "end", "span"}``: what :meth:`evaluate_into` passes
        to :func:`~uwrctl_pin.walking.reference.hermite_table` (t clamped to [start, end]);
        None when a subclass overrides :meth:`evaluate` or :meth:`evaluate_into`.
        """
        cls = type(self)
        if (cls.evaluate is not WalkReference.evaluate
                or cls.evaluate_into is not WalkReference.evaluate_into):
            return None
        return {"times": self.times, "coeffs": self.coeffs, "start": self.start,
                "end": self.end, "span": self.span}

    def __repr__(self) -> str:
        return f"WalkReference(leg={self.leg!r}, nodes={self.times.size})"


def _yaw_frame(d: np.ndarray, dd: np.ndarray, ddd: np.ndarray, psi: np.ndarray,
               dpsi: np.ndarray, ddpsi: np.ndarray) -> tuple[np.ndarray, ...]:
    """World offsets d (n, 3) and their rates in the body frame rotated by yaw psi.

    ``p = A d`` with ``A = Rz(-psi)``; with ``theta = -psi`` and ``S`` the cross product
    with z: ``pdot = theta' S A d + A d'``, ``pddot = theta'' S A d + theta'^2 S^2 A d +
    2 theta' S A d' + A d''``.
    """
    c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]

    def rot(v):  # Rz(-psi) v
        return np.column_stack([c[:, 0] * v[:, 0] + s[:, 0] * v[:, 1],
                                -s[:, 0] * v[:, 0] + c[:, 0] * v[:, 1], v[:, 2]])

    def cross_z(v):
        return np.column_stack([-v[:, 1], v[:, 0], np.zeros(len(v))])

    th1, th2 = -dpsi[:, None], -ddpsi[:, None]
    Ad, Add, Addd = rot(d), rot(dd), rot(ddd)
    SAd = cross_z(Ad)
    p = Ad
    pd = th1 * SAd + Add
    pdd = th2 * SAd + th1 ** 2 * cross_z(SAd) + 2.0 * th1 * cross_z(Add) + Addd
    return p, pd, pdd



def _quintic_basis(s: np.ndarray) -> tuple[tuple[np.ndarray, ...], ...]:
    """The quintic Hermite basis on [0, 1] and its first two derivatives in s.

    Each a 6-tuple weighing (p0, h v0, h^2 a0, p1, h v1, h^2 a1) of an interval of length h.
    """
    s2, s3, s4, s5 = s * s, s ** 3, s ** 4, s ** 5
    basis = (1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5,
             0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5, 10 * s3 - 15 * s4 + 6 * s5,
             -4 * s3 + 7 * s4 - 3 * s5, 0.5 * s3 - s4 + 0.5 * s5)
    slope = (-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4,
             s - 4.5 * s2 + 6 * s3 - 2.5 * s4, 30 * s2 - 60 * s3 + 30 * s4,
             -12 * s2 + 28 * s3 - 15 * s4, 1.5 * s2 - 4 * s3 + 2.5 * s4)
    bend = (-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3,
            1 - 9 * s + 18 * s2 - 10 * s3, 60 * s - 180 * s2 + 120 * s3,
            -24 * s + 84 * s2 - 60 * s3, 3 * s - 12 * s2 + 10 * s3)
    return basis, slope, bend


@dataclass(frozen=True)
class Footholds:
    """A leg's steps: footholds, swing times and apexes (world frame).

    Attributes:
        frames: (K + 1, 3) foot frame at each foothold (sphere centre), K swings.
        surface: (K + 1, 3) the terrain point below each (the contact point).
        liftoff, touchdown: (K,) swing times [s].
        apex: (K,) the foot frame's height at mid-swing [m].
        rolling: None, or (times, displacement, velocity, acceleration), each (n, 3) but
            the times: the sphere centre's roll from its foothold in stance
            (:func:`rolling_footholds`), a quintic Hermite between the times; a swing starts
            where its stance's roll ended.
    """

    frames: np.ndarray
    surface: np.ndarray
    liftoff: np.ndarray
    touchdown: np.ndarray
    apex: np.ndarray
    rolling: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def _roll(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The roll's displacement, velocity and acceleration (n, 3) at t.

        A quintic Hermite between the table's nodes (as the joint references between theirs).
        """
        times, disp, vel, acc = self.rolling  # type: ignore[misc]
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
        h = (times[i + 1] - times[i])[:, None]
        s = ((t - times[i])[:, None]) / h
        basis, slope, bend = _quintic_basis(s)
        ends = (disp[i], h * vel[i], h * h * acc[i], disp[i + 1], h * vel[i + 1],
                h * h * acc[i + 1])
        beyond = ((t < times[0]) | (t > times[-1]))[:, None]  # no roll tabulated: none
        d = np.where(beyond, 0.0, sum(b * e for b, e in zip(basis, ends, strict=True)))
        v = np.where(beyond, 0.0, sum(b * e for b, e in zip(slope, ends, strict=True)) / h)
        a = np.where(beyond, 0.0, sum(b * e for b, e in zip(bend, ends, strict=True)) / (h * h))
        return d, v, a

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World foot frame target (n, 3) at times t with velocity and acceleration."""
        t = np.asarray(t, dtype=float)
        n = t.size
        j = np.searchsorted(self.liftoff, t, side="right")  # liftoffs at or before t
        p = self.frames[j].copy()
        pd, pdd = np.zeros((n, 3)), np.zeros((n, 3))
        k = j - 1
        swing = (k >= 0) & (t < self.touchdown[np.maximum(k, 0)]) if self.liftoff.size \
            else np.zeros(n, bool)
        if self.rolling is not None and np.any(~swing):
            d, v, a = self._roll(t[~swing])
            p[~swing] += d
            pd[~swing] = v
            pdd[~swing] = a
        if not np.any(swing):
            return p, pd, pdd
        k = k[swing]
        lo, td = self.liftoff[k], self.touchdown[k]
        Ts = td - lo
        tau = (t[swing] - lo) / Ts
        P0, P1 = self.frames[k], self.frames[k + 1]
        if self.rolling is not None:  # from where the stance's roll left the centre
            roll_lo = self._roll(lo)
            P0 = P0 + roll_lo[0]
        move = 1.0 - 2.0 * SWING_LIFT_SHARE
        sg, dsg, ddsg = swing_progress((tau - SWING_LIFT_SHARE) / move)
        delta = P1 - P0
        h = (move * Ts)[:, None]
        xy = P0[:, :2] + delta[:, :2] * sg[:, None]
        vxy = delta[:, :2] * (dsg[:, None] / h)
        axy = delta[:, :2] * (ddsg[:, None] / h ** 2)
        up = tau < 0.5
        base = np.where(up, P0[:, 2], self.apex[k])
        rise = np.where(up, self.apex[k] - P0[:, 2], P1[:, 2] - self.apex[k])
        zs, dzs, ddzs = smoothstep(np.where(up, 2.0 * tau, 2.0 * tau - 1.0))
        p[swing] = np.column_stack([xy, base + rise * zs])
        pd[swing] = np.column_stack([vxy, rise * dzs * 2.0 / Ts])
        pdd[swing] = np.column_stack([axy, rise * ddzs * 4.0 / Ts ** 2])
        if self.rolling is not None:
            # The roll's rates at liftoff and at the next touchdown, carried into and out of
            # the swing by the quintic Hermite's rate terms (zero at both ends): C2 across.
            _, v0, a0 = roll_lo
            _, v1, a1 = self._roll(td)
            basis, slope, bend = _quintic_basis(tau[:, None])
            span = Ts[:, None]
            p[swing] += span * (v0 * basis[1] + v1 * basis[4]) \
                + span * span * (a0 * basis[2] + a1 * basis[5])
            pd[swing] += v0 * slope[1] + v1 * slope[4] \
                + span * (a0 * slope[2] + a1 * slope[5])
            pdd[swing] += (v0 * bend[1] + v1 * bend[4]) / span + a0 * bend[2] + a1 * bend[5]
        return p, pd, pdd

    def knots(self) -> np.ndarray:
        """Times where the swing path changes piece (liftoff, touchdown, inner knots)."""
        Ts = self.touchdown - self.liftoff
        a = SWING_LIFT_SHARE
        b = a + (1.0 - 2.0 * a) * SWING_RAMP
        return np.concatenate([self.liftoff, self.touchdown, self.liftoff + a * Ts,
                               self.liftoff + 0.5 * Ts, self.touchdown - a * Ts,
                               self.liftoff + b * Ts, self.touchdown - b * Ts])


class WalkPlan:
    """A precomputed walk (module docstring); build it with :func:`plan_walk`.

    Attributes:
        robot, gait (resolved), command (its height set), terrain, duration, grid: inputs.
        legs: Leg names, in the robot's order.
        references: Leg -> :class:`WalkReference` (the fixed-base Leg's joint order).
        times: The grid's nodes [s].
        schedule: The gait's :class:`~uwrctl_pin.locomotion.gait.GaitSchedule`.
        body: The :class:`BodyPath`.
        footholds: Leg -> :class:`Footholds`.
        nominal: (n_legs, 3) nominal foot frames in the body frame [m].
        standing: The standing configuration the nominal footholds come from.
        load_ramp: Load-in / load-out time of a stance foot in the feed-forward [s].
        precompute_seconds: Wall time of :func:`plan_walk` [s].
    """

    def __init__(self, *, robot: Robot, gait: RobotGait, command: BodyCommand,
                 terrain: Terrain, duration: float, grid: float,
                 references: dict[str, WalkReference], times: np.ndarray,
                 schedule: GaitSchedule, body: BodyPath, footholds: dict[str, Footholds],
                 nominal: np.ndarray, standing: np.ndarray, load_ramp: float,
                 buoyancy: Callable[[np.ndarray], ArrayLike] | None = None,
                 water_force: Callable[[np.ndarray, np.ndarray], ArrayLike] | None = None
                 ) -> None:
        self.robot, self.gait, self.command, self.terrain = robot, gait, command, terrain
        self.duration, self.grid = duration, grid
        self.legs: tuple[str, ...] = robot.leg_names
        self.references, self.times, self.schedule, self.body = (references, times,
                                                                 schedule, body)
        self.footholds, self.nominal, self.standing = footholds, nominal, standing
        self.load_ramp = load_ramp
        self.precompute_seconds = 0.0
        #: (nodes, n_joints) the static stance torques at the nodes (module docstring, 4).
        self.static_table, gravity = self._tabulate(buoyancy, water_force)
        #: (nodes, n_joints) the feed-forward: the static torques less the legs' gravity.
        self.feedforward_table = self.static_table - gravity

    def _tabulate(self, buoyancy: Callable[[np.ndarray], ArrayLike] | None,
                  water_force: Callable[[np.ndarray, np.ndarray], ArrayLike] | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Stance torques and the legs' own gravity torques at every node.

        Each foot is weighted by its load ramp in the force distribution. The balance is
        static with ``buoyancy(q)``; with ``water_force(q, v)`` it is the planned state's
        (module docstring, item 4): the water's drag on the body and the swinging legs at
        the planned velocities, against the current, is held too.
        """
        robot, legs, times = self.robot, self.legs, self.times
        weights = self.load_weights(times)
        poses = self.body.poses(times)
        table = np.zeros((times.size, len(robot.joint_names)))
        gravity = np.zeros_like(table)
        data = robot.model.createData()
        q = pin.neutral(robot.model)
        v = np.zeros(robot.model.nv)
        force: ArrayLike | None
        if water_force is not None:
            # The free flyer's velocity is in the body frame; the planned body is level, so
            # its frame is a yaw about z.
            _, velocity, _, psi, dpsi, _ = self.body.state(times)
            c, s = np.cos(psi), np.sin(psi)
            body_velocity = np.column_stack([c * velocity[:, 0] + s * velocity[:, 1],
                                             -s * velocity[:, 0] + c * velocity[:, 1],
                                             velocity[:, 2]])
        direct = all(r.q_index.size == len(r.joints) for r in robot.legs.values())
        for k in range(times.size):
            q[:7] = poses[k]
            for name in legs:
                Q = self.references[name].q_nodes
                if direct:  # one coordinate per joint: write q_d as it is
                    q[robot.legs[name].q_index] = Q[k]
                else:
                    q = robot.with_leg_coordinates(q, name, Q[k])
            stance = {n: float(weights[k, i]) for i, n in enumerate(legs)
                      if weights[k, i] > 0.0}
            if not stance:
                # A node where one foot's load ramp ends as another's begins (a touchdown at
                # another foot's liftoff): every weight 0. The distribution's limit as the
                # new foot's weight rises from 0: the planned stance feet, equally.
                planned = self.stance_table([float(times[k])])[0]
                stance = {n: 1.0 for i, n in enumerate(legs) if planned[i]}
            if water_force is not None:
                v[:3], v[3:5], v[5] = body_velocity[k], 0.0, dpsi[k]
                for name in legs:
                    v[robot.legs[name].v_index] = self.references[name].v_nodes[k]
                force = water_force(q.copy(), v.copy())
            else:
                force = None if buoyancy is None else buoyancy(q.copy())
            table[k] = robot.stance_torques(q, stance=list(stance), generalized_force=force,
                                            weights=stance)[0]
            gravity[k] = pin.computeGeneralizedGravity(robot.model, data, q)[6:]
        return table, gravity

    def with_water(self, buoyancy: Callable[[np.ndarray], ArrayLike] | None,
                   water_force: Callable[[np.ndarray, np.ndarray], ArrayLike] | None
                   ) -> WalkPlan:
        """This plan with its feed-forward tabulated for another water (its current).

        The body, footholds and joint references do not depend on the water's current, the
        feed-forward's balance does (module docstring, item 4): a copy sharing the rest,
        whose tables are those :func:`plan_walk` would have made with these (the same
        arithmetic). A robustness map's runs of one seabed share the geometry.
        """
        plan = copy.copy(self)
        plan.static_table, gravity = plan._tabulate(buoyancy, water_force)
        plan.feedforward_table = plan.static_table - gravity
        return plan

    # ------------------------------------------------------------------ gait
    def stance(self, t: float) -> np.ndarray:
        """(n_legs,) bool: planned stance at t."""
        return self.schedule.stance_table([float(t)])[0]

    def stance_table(self, times: ArrayLike) -> np.ndarray:
        """(n, n_legs) bool: planned stance at each time."""
        return self.schedule.stance_table(times)

    def load_weights(self, times: ArrayLike) -> np.ndarray:
        """(n, n_legs) weight of each foot in the force distribution (0 in swing)."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        out = np.zeros((times.size, len(self.legs)))
        r = self.load_ramp
        for i, name in enumerate(self.legs):
            f = self.footholds[name]
            j = np.searchsorted(f.liftoff, times, side="right")
            previous = np.where(j > 0, f.touchdown[np.maximum(j - 1, 0)], -np.inf) \
                if f.liftoff.size else np.full(times.size, -np.inf)
            following = np.where(j < f.liftoff.size, f.liftoff[np.minimum(j, f.liftoff.size
                                                                          - 1)], np.inf) \
                if f.liftoff.size else np.full(times.size, np.inf)
            share = np.minimum(times - previous, following - times) / r
            out[:, i] = np.where(share >= 0.0, smoothstep(share)[0], 0.0)
        return out

    # ------------------------------------------------------------------ body, feet
    def body_pose(self, t: float) -> np.ndarray:
        """(7,) planned body pose: xyz + quaternion (x, y, z, w)."""
        return self.body.poses([float(t)])[0]

    def body_poses(self, times: ArrayLike) -> np.ndarray:
        """(n, 7) planned body poses."""
        return self.body.poses(times)

    def body_motion(self, t: float) -> tuple[np.ndarray, ...]:
        """(pose (7,), velocity, angular velocity, acceleration, angular acceleration).

        The planned body frame at t (sway included), its rates in the world frame (the
        angular ones about z: the plan keeps the body level).
        """
        position, velocity, acceleration, psi, dpsi, ddpsi = self.body.state([float(t)])
        half = 0.5 * float(psi[0])
        pose = np.concatenate([position[0], [0.0, 0.0, math.sin(half), math.cos(half)]])
        return (pose, velocity[0], np.array([0.0, 0.0, float(dpsi[0])]), acceleration[0],
                np.array([0.0, 0.0, float(ddpsi[0])]))

    def commanded_displacement(self, t: float) -> np.ndarray:
        """(3,) planned (x, y, yaw) of the body at t minus that at t = 0 (world frame)."""
        S = self.body.progress(np.array([float(t), 0.0]))[0]
        x, y, psi = self.body.planar(S)[:3]
        return np.array([x[0] - x[1], y[0] - y[1], psi[0] - psi[1]])

    def commanded_displacements(self, times: ArrayLike) -> np.ndarray:
        """(n, 3) :meth:`commanded_displacement` at each time."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        S = self.body.progress(np.concatenate([times, [0.0]]))[0]
        x, y, psi = self.body.planar(S)[:3]
        return np.column_stack([x[:-1] - x[-1], y[:-1] - y[-1], psi[:-1] - psi[-1]])

    def foot_targets(self, times: ArrayLike) -> np.ndarray:
        """(n, n_legs, 3) planned world foot frame positions."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        return np.stack([self.footholds[n].evaluate(times)[0] for n in self.legs], axis=1)

    def joint_references(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, v_d, a_d) of every joint at t in the robot's joint order."""
        nj = len(self.robot.joint_names)
        q, v, a = np.zeros(nj), np.zeros(nj), np.zeros(nj)
        for name in self.legs:
            index = self.robot.legs[name].joint_index
            qi, vi, ai = self.references[name].evaluate(t)
            q[index], v[index], a[index] = qi, vi, ai
        return q, v, a

    def configuration(self, t: float) -> np.ndarray:
        """(nq,) planned configuration: body pose and every leg's q_d at t."""
        q = pin.neutral(self.robot.model)
        q[:7] = self.body_pose(t)
        for name in self.legs:
            q = self.robot.with_leg_coordinates(q, name, self.references[name].evaluate(t)[0])
        return q

    def initial_configuration(self) -> np.ndarray:
        """The plan at t = 0 with its lowest foot contact point on the terrain.

        Every foot stands at t = 0 on its first foothold (a contact point on the terrain to
        the IK's tolerance); the body is shifted vertically by the lowest foot's gap (a
        rounding) so that foot touches exactly.
        """
        q = self.configuration(0.0)
        feet = self.robot.foot_positions(q)
        gaps = [self._gap(name, feet[name]) for name in self.legs]
        q[2] -= min(gaps)
        return q

    def _gap(self, name: str, frame: np.ndarray) -> float:
        """Height of the foot sphere's lowest point along the normal above the terrain."""
        r = self.robot.foot_radius(name)
        s = frame.copy()
        for _ in range(5):  # the surface point s with frame = s + r n(s)
            n = self.terrain.normal(s[0], s[1])
            s = frame - r * n
        return float(s[2] - self.terrain.height(s[0], s[1]))

    def feedforward_into(self, t: float, out: np.ndarray) -> None:
        """Write the feed-forward at t into out (n_joints,), robot order.

        The planned static stance torques less the legs' own gravity (module docstring,
        item 4).
        """
        lerp_table(float(t), self.times, self.feedforward_table, out)

    def feedforward_form(self) -> dict[str, np.ndarray] | None:
        """The feed-forward's table for a compiled engine, unless a subclass overrides it.

        ``{"times", "values"}``: the rows :meth:`feedforward_into` interpolates
        (:func:`lerp_table`); None when a subclass overrides :meth:`feedforward_into`.
        """
        if type(self).feedforward_into is not WalkPlan.feedforward_into:
            return None
        return {"times": self.times, "values": self.feedforward_table}

    def stability_margins(self, times: ArrayLike) -> np.ndarray:
        """(n,) static margin [m] of the planned support polygon about the planned CoM.

        The stance feet (their planned frames, the spheres' centres: above their contact
        points on flat ground) and the centre of mass of the planned configuration,
        projected on the horizontal (:func:`support_margin`).
        """
        times = np.atleast_1d(np.asarray(times, dtype=float))
        stance = self.stance_table(times)
        targets = self.foot_targets(times)
        out = np.empty(times.size)
        model, data = self.robot.model, self.robot.model.createData()
        for k, t in enumerate(times):
            com = pin.centerOfMass(model, data, self.configuration(float(t)))
            out[k] = support_margin(targets[k, stance[k], :2], com[:2])
        return out

    def describe(self) -> dict[str, Any]:
        """JSON-ready description of the plan."""
        return {"robot": self.robot.name, "legs": list(self.legs),
                "gait": self.gait.describe(), "command": self.command.describe(),
                "terrain": self.terrain.describe(), "duration": self.duration,
                "grid": self.grid, "nodes": int(self.times.size),
                "load_ramp": self.load_ramp,
                "steps": {n: int(self.footholds[n].liftoff.size) for n in self.legs},
                "precompute_seconds": self.precompute_seconds}


def _leg_references(ik: FootIK, name: str, holds: Footholds, times: np.ndarray,
                    state: tuple[np.ndarray, ...], q0: np.ndarray) -> tuple[np.ndarray, ...]:
    """(Q, V, A) of one leg at the plan's nodes (module docstring, item 3).

    Its foot targets in the body frame solved by the foot IK, each warm-started from the
    previous node's Taylor step (the first from ``q0``).
    """
    position, velocity, acceleration, psi, dpsi, ddpsi = state
    leg = ik.leg
    world, world_d, world_dd = holds.evaluate(times)
    p, pd, pdd = _yaw_frame(world - position, world_d - velocity,
                            world_dd - acceleration, psi, dpsi, ddpsi)
    n, m = times.size, leg.p
    Q, V, A = np.zeros((n, m)), np.zeros((n, m)), np.zeros((n, m))
    q = q0
    for k in range(n):
        tk = float(times[k])
        if k:  # warm start: the Taylor step of the previous node
            h = tk - times[k - 1]
            q = Q[k - 1] + h * (V[k - 1] + 0.5 * h * A[k - 1])
        try:
            q = ik.solve(p[k], q, t=tk)
        except WorkspaceError as exc:
            raise WorkspaceError(f"leg '{name}' cannot reach its foot target "
                                 f"{_where(tk, world[k], p[k])}: {exc}") from None
        J = ik.jacobian(q)
        U, sv, Vt = np.linalg.svd(J)
        conditioning = sv[-1] / sv[0] if sv[0] > 0 else 0.0
        if conditioning < PLAN_MIN_CONDITIONING:
            raise WorkspaceError(
                f"leg '{name}' passes a singularity {_where(tk, world[k], p[k])}: "
                f"sigma_min/sigma_max = "
                f"{conditioning:.3g} < {PLAN_MIN_CONDITIONING:g} (q = "
                f"{np.round(q, 4).tolist()})")
        off = np.flatnonzero((q < leg.lower - 1e-9) | (q > leg.upper + 1e-9))
        if off.size:
            j = int(off[0])
            raise WorkspaceError(
                f"leg '{name}' needs joint '{leg.joint_names[j]}' at {q[j]:.4g}, outside "
                f"its limits [{leg.lower[j]:.4g}, {leg.upper[j]:.4g}] "
                f"{_where(tk, world[k], p[k])}")
        # A leg with fewer joints than the task's three rows (solo's planar legs): the thin
        # U (a square J keeps the full one, the same arithmetic as before)
        J_pinv = (Vt.T / sv) @ U[:, :sv.size].T
        Q[k] = q
        V[k] = J_pinv @ pd[k]
        A[k] = J_pinv @ (pdd[k] - ik.drift(q, V[k]))
    return Q, V, A


def rolling_footholds(ik: FootIK, holds: Footholds, times: np.ndarray, Q: np.ndarray,
                      V: np.ndarray, psi: np.ndarray, dpsi: np.ndarray) -> Footholds:
    """``holds`` with each stance's roll of the foot sphere (module docstring, item 2).

    A sphere foot whose contact point holds (the seabed's friction inside its cone) rolls:
    its centre moves at ``v_c = omega x (c - s)``, omega the foot body's angular velocity
    (world), c - s the contact point to the centre (``r n``). Over a stance the shank turns
    (the crab's tibia by about 0.2 rad in a sideways step of 6 cm) and the centre, which the
    first pass held fixed, moves ``r`` times that (5 mm per stance on the crab's 2.5 cm
    spheres): a plan holding the centre walks the body that much further per step than
    commanded. Here omega = Rz(psi) (J_omega(q) v) + dpsi z at every node (q, v the fixed
    centre's solution: the body frame is the leg model's world), ``v_c`` integrated over
    each stance by the trapezoid rule from its touchdown (0 there), its rate by finite
    differences over the stance's nodes. The roll itself moves the centre in the body frame
    and so turns the shank less (by about the roll's share of the step, 7 % on the crab):
    ``v`` is corrected to first order, ``v + J_p^+ Rz(-psi) v_c``, :data:`ROLLING_PASSES`
    times (each shrinks the roll's error by that share; the IK then solves the rolled
    targets exactly). The roll is kept horizontal: on a slope its vertical part (the
    horizontal roll times the slope, under 1 mm per stance on a 10 degree slope) is left
    out, so that a swing's height is the closed form the landing correction
    (:mod:`~uwrctl_pin.locomotion.landing`, compiled) evaluates.
    """
    leg = ik.leg
    model, data = leg.model, leg.data
    n = times.size
    j = np.searchsorted(holds.liftoff, times, side="right")
    k = j - 1
    swing = (k >= 0) & (times < holds.touchdown[np.maximum(k, 0)]) if holds.liftoff.size \
        else np.zeros(n, bool)
    lifting = np.zeros(n, bool)  # the node at each liftoff: its stance's last
    lifting[np.searchsorted(times, holds.liftoff)[holds.liftoff <= times[-1]]] = True
    rolling = ~swing | lifting
    stance = np.where(~swing, j, k)  # the stance a rolling node belongs to
    nodes = np.flatnonzero(rolling)
    arm = (holds.frames - holds.surface)[stance[nodes]]
    turn_w = np.zeros((nodes.size, 3, leg.p))  # angular Jacobian (body frame)
    lift = np.zeros((nodes.size, leg.p, 3))  # J_p^+ (body frame)
    for row, i in enumerate(nodes):
        J = pin.computeFrameJacobian(model, data, leg.configuration(Q[i]), ik.frame_id,
                                     pin.LOCAL_WORLD_ALIGNED)
        turn_w[row] = J[3:]
        lift[row] = np.linalg.pinv(J[:3])
    c, s = np.cos(psi[nodes]), np.sin(psi[nodes])
    v_c = np.zeros((nodes.size, 3))
    for _ in range(1 + ROLLING_PASSES):
        body_v = np.column_stack([c * v_c[:, 0] + s * v_c[:, 1], -s * v_c[:, 0] + c * v_c[:, 1],
                                  v_c[:, 2]])  # Rz(-psi) v_c
        rates = V[nodes] + np.einsum("npk,nk->np", lift, body_v)
        w = np.einsum("nkp,np->nk", turn_w, rates)
        omega = np.column_stack([c * w[:, 0] - s * w[:, 1], s * w[:, 0] + c * w[:, 1],
                                 w[:, 2] + dpsi[nodes]])
        v_c = np.cross(omega, arm)
        v_c[:, 2] = 0.0  # horizontal: the swing's height stays the landing's closed form
    vel = np.zeros((n, 3))
    vel[nodes] = v_c
    disp, acc = np.zeros((n, 3)), np.zeros((n, 3))
    joined = np.zeros(n, bool)  # node i continues node i - 1's stance
    joined[1:] = rolling[1:] & rolling[:-1] & (stance[1:] == stance[:-1]) & ~lifting[:-1]
    for i in np.flatnonzero(joined):
        disp[i] = disp[i - 1] + 0.5 * (times[i] - times[i - 1]) * (vel[i] + vel[i - 1])
    starts = np.flatnonzero(rolling & ~joined)
    for a in starts:  # each stance's nodes: the rate of v_c by finite differences
        b = a + 1
        while b < n and joined[b]:
            b += 1
        if b - a >= 2:
            acc[a:b] = np.gradient(vel[a:b], times[a:b], axis=0, edge_order=1)
    return Footholds(holds.frames, holds.surface, holds.liftoff, holds.touchdown, holds.apex,
                     rolling=(times.copy(), disp, vel, acc))


def _where(t: float, world: np.ndarray, body: np.ndarray) -> str:
    return (f"at t = {t:.6g} s, foot target {np.round(world, 6).tolist()} m (world), "
            f"{np.round(body, 6).tolist()} m (body frame)")


def _standing(robot: Robot, angles: Mapping[str, float] | Sequence[float] | None
              ) -> np.ndarray:
    """The standing configuration of the plan's nominal footholds.

    A leg singular or off its limits there (when no angles are given): every leg takes the
    derived standing posture (:func:`~uwrctl_pin.locomotion.standing.standing_angles`).
    """
    q = robot.standing_configuration(angles)
    for name, record in robot.legs.items():
        leg = robot.leg(name)
        ik = FootIK(leg, record.foot, np.eye(3), method="clik")
        qi = robot.leg_coordinates(name, q)
        within = np.all(qi >= leg.lower - 1e-9) and np.all(qi <= leg.upper + 1e-9)
        conditioning = ik.conditioning(qi)
        if conditioning >= MIN_CONDITIONING and within:
            continue
        if angles is not None:
            raise WorkspaceError(
                f"leg '{name}' of robot '{robot.name}' stands singular or off its limits in "
                f"the given standing angles (sigma_min/sigma_max {conditioning:.3g}, q = "
                f"{np.round(qi, 4).tolist()}); give another posture")
        # One posture of every leg at one body height (locomotion/standing.py, docs/robots.md).
        return robot.standing_configuration(standing_angles(robot).tolist())
    return q


def _check_command(robot: Robot, q_stand: np.ndarray, nominal: np.ndarray,
                   command: BodyCommand, T: float, duty: float, step_height: float,
                   duration: float, settle: float, dt: float | None) -> None:
    """Refuse at once a command no leg can step at (before any footholds or IK).

    At the fastest speed the walk reaches (its ramp may end after the run), each stance
    carries a foot by ``speed x duty x T`` (plus the yaw's arc) relative to its hip: both
    ends of that stride must lie within the leg's reach (the sum of its segments, joint to
    joint to the foot: no posture reaches farther). A swing carries the foot over a step
    in ``(1 - duty) T``: its peak speed relative to the body must be one the joints'
    velocity limits can give (``sum_j qdot_max_j r_j``, r_j the reach beyond joint j), and,
    with ``dt`` given, the swing must hold at least MIN_SWING_TICKS control ticks.

    Raises:
        WorkspaceError: Names the leg, the stride or the speed needed, and its limit.
    """
    R = command.ramp
    moving = duration - settle
    if moving <= 0.0 or command.speed == 0.0 and command.yaw_rate == 0.0:
        return  # never steps with a speed: the stand is planned as it is
    share = float(smoothstep(moving / R)[0]) if R > 0 else 1.0
    speed, yaw = command.speed * share, command.yaw_rate * share
    swing = (1.0 - duty) * T
    if dt is not None and swing < MIN_SWING_TICKS * dt * (1.0 - 1e-9):
        raise WorkspaceError(
            f"a swing of (1 - duty) x period = {swing:.4g} s holds {swing / dt:.3g} ticks of "
            f"dt = {dt:.4g} s, fewer than {MIN_SWING_TICKS} (a step frequency of "
            f"{1.0 / T:.3g} Hz); lengthen the gait's period or lower dt")
    velocity = speed * np.array([math.cos(command.direction), math.sin(command.direction)])
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q_stand)
    base = q_stand[:3]
    limits = np.asarray(model.velocityLimit, dtype=float)
    for i, name in enumerate(robot.leg_names):
        record = robot.legs[name]
        points = [data.oMi[j].translation - base for j in record.joint_ids]
        points.append(data.oMf[model.getFrameId(record.foot)].translation - base)
        segments = [float(np.linalg.norm(b - a)) for a, b in zip(points[:-1], points[1:],
                                                                   strict=True)]
        if any("Prismatic" in model.joints[j].shortname() for j in record.joint_ids):
            continue  # a sliding joint stretches the leg: no fixed reach
        reach = sum(segments)
        hip, foot = points[0], nominal[i]
        # The foot's travel relative to the hip over a stance: the body's translation and
        # its yaw about the body's centre (the foot is carried back by both).
        arc = yaw * np.array([-foot[1], foot[0]])
        half = 0.5 * duty * T * (velocity + arc)
        out = foot[:2] - hip[:2]
        far = max(float(np.hypot(*(out + half)) ** 2 + (foot[2] - hip[2]) ** 2),
                  float(np.hypot(*(out - half)) ** 2 + (foot[2] - hip[2]) ** 2)) ** 0.5
        if far > reach:
            raise WorkspaceError(
                f"command speed {command.speed:.4g} m/s (yaw rate {command.yaw_rate:.4g} "
                f"rad/s) is one no leg can step at: each stance of duty x period = "
                f"{duty * T:.4g} s carries the foot of leg '{name}' "
                f"{2 * np.linalg.norm(half):.4g} m, so {far:.4g} m from its hip, beyond its "
                f"reach {reach:.4g} m; lower the "
                f"speed or shorten the gait's period")
        rates = limits[record.v_index]
        if not np.all(np.isfinite(rates) & (rates > 0)):
            continue  # no velocity limits to hold the swing to
        beyond = np.cumsum(segments[::-1])[::-1]  # reach beyond each joint
        fastest = float(rates @ beyond)
        # Peak foot speeds of the swing (module docstring, item 2: smoothsteps of slope
        # 1.875): horizontal over the middle 1 - 2 SWING_LIFT_SHARE, relative to the body,
        # vertical up in half the swing.
        travel = float(np.linalg.norm(velocity + arc)) * T
        horizontal = 1.875 * travel / ((1.0 - 2.0 * SWING_LIFT_SHARE) * swing) \
            - float(np.linalg.norm(velocity + arc))
        vertical = 1.875 * step_height / (0.5 * swing)
        needed = max(horizontal, vertical)
        if needed > fastest:
            raise WorkspaceError(
                f"the gait steps too fast for leg '{name}': a swing of {swing:.4g} s (period "
                f"{T:.4g} s, duty {duty:.3g}) at {command.speed:.4g} m/s needs its foot at "
                f"{needed:.4g} m/s, more than the {fastest:.4g} m/s its joints' velocity "
                f"limits give; lower the speed or lengthen the period")


def plan_walk(robot: Robot, gait: RobotGait, command: BodyCommand, terrain: Terrain,
              duration: float, *, grid: float = DEFAULT_GRID,
              buoyancy: Callable[[np.ndarray], ArrayLike] | None = None,
              water_force: Callable[[np.ndarray, np.ndarray], ArrayLike] | None = None,
              inertia: Callable[[np.ndarray], ArrayLike] | None = None,
              standing: Mapping[str, float] | Sequence[float] | None = None,
              start: Sequence[float] = (0.0, 0.0, 0.0),
              load_ramp: float | None = None, settle: float = 0.0,
              dt: float | None = None, sway: float = 0.0) -> WalkPlan:
    """Precompute a walk of ``robot`` on ``terrain`` (module docstring).

    Args:
        robot: A :class:`~uwrctl_pin.robot.Robot`.
        gait: Its gait; unset fields take the robot's defaults (:meth:`RobotGait.resolve`).
        command: The body command.
        terrain: The known terrain (heights and normals).
        duration: Length of the plan [s] (> 0).
        grid: Step of the reference grid [s] (> 0).
        buoyancy: Optional ``q -> generalized force (nv,)`` of the water's buoyancy (where
            the weight less buoyancy acts, for the sway; the feed-forward's balance unless
            ``water_force`` is given).
        water_force: Optional ``(q, v) -> generalized force (nv,)`` of the water at a state
            (``RobotPlant.water_force``: buoyancy, drag, the added mass's velocity terms):
            the feed-forward balances it at the planned state (module docstring, item 4).
        inertia: Optional ``q -> (nv, nv)`` generalized inertia (``RobotPlant.inertia``:
            with the water's added inertia): the body is shifted against the legs'
            momentum (:func:`plan_balance`); None: no shift.
        standing: Standing joint angles (default the robot's; a leg singular there takes
            :func:`~uwrctl_pin.locomotion.standing.standing_angles`, e.g. solo12's straight legs).
        start: (x, y, yaw) of the body at t = 0 [m, m, rad].
        load_ramp: Load ramp of a stance foot in the feed-forward [s]; default 0.1 of the
            stance time.
        settle: Stand still on every foot for this long first [s] (the controllers'
            adaptation and the contacts settle before the first liftoff).
        dt: The control period the plan will run at [s], if known: a swing must hold at
            least :data:`~uwrctl_pin.limits.MIN_SWING_TICKS` ticks.
        sway: The CoM's margin in each swing's support polygon as a share in [0, 1] of
            the polygon's inradius (:func:`plan_sway`; 0: no sway, the default). Needs a
            gait with one leg swinging at a time (``wave``).

    Raises:
        ParameterError: Bad duration, grid, start, buoyancy or load ramp; too many nodes
            (:data:`~uwrctl_pin.limits.MAX_WALK_NODES`).
        GaitError: Bad gait (offsets naming unknown legs, ...).
        WorkspaceError: A foot target out of reach, a joint limit or a singularity (names
            the leg, the time and the point).
    """
    began = time.perf_counter()
    if not isinstance(robot, Robot):
        raise ParameterError(f"plan_walk needs a Robot, got {type(robot).__name__}")
    if not isinstance(gait, RobotGait):
        raise GaitError(f"plan_walk needs a RobotGait, got {type(gait).__name__}")
    if not isinstance(command, BodyCommand):
        raise ParameterError(f"plan_walk needs a BodyCommand, got {type(command).__name__}")
    if not isinstance(terrain, Terrain):
        raise ParameterError(f"plan_walk needs a Terrain, got {type(terrain).__name__}")
    duration = _real("walk duration [s]", duration, 0.0, strict=True)
    grid = _real("walk grid [s]", grid, 0.0, strict=True)
    settle = _real("settle time [s]", settle, 0.0)
    sway = _real("sway share", sway, 0.0)
    if sway > 1.0:
        raise ParameterError(f"sway share must be in [0, 1], got {sway!r}")
    if dt is not None:
        dt = _real("control period dt [s]", dt, 0.0, strict=True)
    if buoyancy is not None and not callable(buoyancy):
        raise ParameterError(f"buoyancy must be a callable q -> generalized force, got "
                             f"{buoyancy!r:.60}")
    if inertia is not None and not callable(inertia):
        raise ParameterError(f"inertia must be a callable q -> (nv, nv) inertia, got "
                             f"{inertia!r:.60}")
    if water_force is not None and not callable(water_force):
        raise ParameterError(f"water_force must be a callable (q, v) -> generalized force, "
                             f"got {water_force!r:.60}")
    try:
        start = tuple(_real("start", s) for s in start)
    except TypeError:
        raise ParameterError(f"start must be (x, y, yaw), got {start!r}") from None
    if len(start) != 3:
        raise ParameterError(f"start must be (x, y, yaw), got {start!r}")

    q_stand = _standing(robot, standing)
    gait = gait.resolve(robot, q_stand)
    legs = robot.leg_names
    if gait.period is None or gait.duty is None or gait.step_height is None:
        raise GaitError(f"gait {gait!r} did not resolve")  # resolve sets every field
    T, duty, step_height = gait.period, gait.duty, gait.step_height
    # The node count, bounded before any work: the uniform grid plus 7 knots per swing.
    nodes = duration / grid  # inf for duration = 1e300 on grid = 1e-300: no ceil of it
    estimate = ((math.ceil(nodes) if math.isfinite(nodes) else nodes) + 1
                + len(legs) * 7 * (duration / T + 2)) * len(legs)
    if estimate > MAX_WALK_NODES:
        raise ParameterError(
            f"a walk of {duration:.4g} s on a {grid:.4g} s grid with {len(legs)} legs needs "
            f"about {estimate:.3g} IK solves, more than the limit {MAX_WALK_NODES:.3g}; "
            f"shorten the duration or coarsen the grid")
    ramp = 0.1 * duty * T if load_ramp is None else _real("load ramp [s]", load_ramp, 0.0,
                                                          strict=True)
    if ramp > 0.5 * duty * T:
        raise ParameterError(f"load ramp {ramp:.4g} s is longer than half the stance "
                             f"{0.5 * duty * T:.4g} s")

    base = q_stand[:3]
    feet = robot.foot_positions(q_stand)
    nominal = np.array([feet[n] - base for n in legs])
    _check_command(robot, q_stand, nominal, command, T, duty, step_height, duration, settle,
                   dt)
    height = float(q_stand[2]) if command.height is None else command.height
    command = BodyCommand(command.speed, command.direction, command.yaw_rate, height,
                          command.ramp)
    body = BodyPath(command, start, nominal, terrain, T, duration, delay=settle)
    schedule = GaitSchedule(gait, legs, duration, delay=settle)

    # Footholds of every step (module docstring, item 2).
    spacing = 0.5 * min(terrain.heightfield.spacing)
    footholds: dict[str, Footholds] = {}
    for i, name in enumerate(legs):
        lo, td = schedule.liftoff[i], schedule.touchdown[i]
        mids = np.concatenate([[0.0], td + 0.5 * duty * T])
        position, _, _, psi = body.state(mids)[:4]
        S = body.progress(mids)[0]
        x, y = body.planar(S)[:2]
        c, s = np.cos(psi), np.sin(psi)
        fx = x + c * nominal[i, 0] - s * nominal[i, 1]
        fy = y + s * nominal[i, 0] + c * nominal[i, 1]
        r = robot.foot_radius(name)
        surface = np.column_stack([fx, fy, terrain.height(fx, fy)])
        frames = surface + r * terrain.normal(fx, fy)
        apex = np.empty(lo.size)
        for k in range(lo.size):
            a, b = frames[k, :2], frames[k + 1, :2]
            count = max(9, int(math.ceil(np.linalg.norm(b - a) / spacing)) + 1)
            u = np.linspace(0.0, 1.0, count)
            line = a[None, :] + u[:, None] * (b - a)[None, :]
            apex[k] = float(np.max(terrain.height(line[:, 0], line[:, 1]))) + r + step_height
        footholds[name] = Footholds(frames, surface, lo, td, apex)
    # The robot's footprint and its walk on the terrain's grid (beyond it, made-up heights).
    terrain.require_cover(np.concatenate([f.surface[:, 0] for f in footholds.values()]),
                          np.concatenate([f.surface[:, 1] for f in footholds.values()]),
                          f"the footholds of the robot's {duration:.4g} s walk")
    if sway > 0.0:  # the footholds stay where the unshifted body puts them
        centre = weight_centre(robot, q_stand, buoyancy)
        rot = pin.Quaternion(q_stand[6], q_stand[3], q_stand[4], q_stand[5]).toRotationMatrix()
        body.sway = plan_sway(schedule, footholds, body, rot.T @ (centre - base), sway, T)

    # The grid: uniform, plus every knot (event, swing piece, load ramp, body ramp).
    pieces = [np.array([0.0, duration, min(settle, duration),
                        min(settle + command.ramp, duration)])]
    if body.sway is not None:
        pieces.append(body.sway.times)
    for name in legs:
        f = footholds[name]
        pieces += [f.knots(), f.touchdown + ramp, f.liftoff - ramp]
    knots = np.concatenate(pieces)
    knots = np.unique(knots[(knots >= 0.0) & (knots <= duration)])
    uniform = np.linspace(0.0, duration, int(math.ceil(duration / grid)) + 1)
    near = np.searchsorted(knots, uniform)
    gap = np.minimum(np.abs(uniform - knots[np.clip(near, 0, knots.size - 1)]),
                     np.abs(uniform - knots[np.clip(near - 1, 0, knots.size - 1)]))
    times = np.unique(np.concatenate([knots, uniform[gap > 1e-3 * grid]]))
    times = times[np.concatenate([[True], np.diff(times) > 1e-9])]

    # Joint references per leg (module docstring, item 3).
    state = body.state(times)
    psi, dpsi = state[3], state[4]
    references: dict[str, WalkReference] = {}
    for name in legs:
        record = robot.legs[name]
        leg = robot.leg(name)
        ik = FootIK(leg, record.foot, np.eye(3), method="clik")
        q0 = robot.leg_coordinates(name, q_stand)
        Q, V, A = _leg_references(ik, name, footholds[name], times, state, q0)
        if robot.foot_radius(name) > 0.0:
            # A stance foot's sphere rolls (its contact point holds, its centre moves with
            # the shank's turn): the second pass follows the rolling centre (module
            # docstring, item 2).
            footholds[name] = rolling_footholds(ik, footholds[name], times, Q, V, psi, dpsi)
            Q, V, A = _leg_references(ik, name, footholds[name], times, state, q0)
        references[name] = WalkReference(name, leg.joint_names, times, Q, V, A)
    if inertia is not None and duration > 0.0:
        # The body against the legs' momentum (plan_balance), and the legs' joints again
        # for the shifted body (the footholds stay: the shift is a centimetre about 0).
        # One pass: a second (from the shifted plan, for the stance legs' share) took the
        # crab's drift across 0.9 x critical from 0.234 to 0.208 m for 1.2 s more planning.
        body.balance = plan_balance(robot, body, references, duration, T, inertia)
        state = body.state(times)
        for name in legs:
            leg = robot.leg(name)
            ik = FootIK(leg, robot.legs[name].foot, np.eye(3), method="clik")
            Q, V, A = _leg_references(ik, name, footholds[name], times, state,
                                      robot.leg_coordinates(name, q_stand))
            references[name] = WalkReference(name, leg.joint_names, times, Q, V, A)

    plan = WalkPlan(robot=robot, gait=gait, command=command, terrain=terrain,
                    duration=duration, grid=grid, references=references, times=times,
                    schedule=schedule, body=body, footholds=footholds, nominal=nominal,
                    standing=q_stand, load_ramp=ramp, buoyancy=buoyancy,
                    water_force=water_force)
    plan.precompute_seconds = time.perf_counter() - began
    return plan
