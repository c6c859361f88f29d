"""Gaits of an N-legged robot: which legs swing when, from the robot's geometry.

A gait is a phase pattern over one period T: each leg i has an **offset** phi_i in [0, 1),
the phase at which its swing starts (its liftoff), and the duty factor beta is the share of
the period it is in stance. Leg i swings over ``[(phi_i + k) T, (phi_i + k + 1 - beta) T)``
for k = 0, 1, ... and stands otherwise; before its first liftoff (at ``phi_i T``) every foot
stands, so a walk starts with all feet on the ground.

The named patterns (:class:`GaitPattern`) come from where the legs are, never from their
names: each leg is on the left (its hip's y > 0 in the body frame, ``robot.hip_placement``)
or on the right (y < 0), and ranked front to back by its hip's x (:func:`leg_sides`).

* **tripod**: neighbours on a side alternate, and the two legs of a pair (same rank on
  both sides) alternate: two groups half a period apart (L1, L3, R2 / L2, R1, R3 on a
  hexapod; on a quadruped the diagonals: a trot). Default duty 0.6 (0.1 T of double
  support at each switch, where the load moves from one group to the other);
* **ripple**: a wave on each side, back to front, its legs 1/n of a period apart (n legs on
  the side), the right side half a period behind the left. Default duty
  ``max(2/3, 1 - 1/n)`` (one leg of each side in swing at a time);
* **wave**: one leg at a time, back to front, the left side then the right, 1/N of a
  period apart. Default duty ``1 - 1/N`` (5/6 on six legs): at most one leg swings.

Defaults derived from the robot (:meth:`RobotGait.resolve`), with h the mean height of the
hips above their feet in the standing posture (``robot.standing_configuration()``):
period ``T = 2 pi sqrt(h / |g|)`` (the pendulum period of the leg, about 1 s for the crab's
h = 0.246 m; 1 s without gravity) and step height ``0.25 h`` (6 cm for the crab, twice the
3 cm RMS of the rough seabed scenario).

A **dynamic** gait (:func:`least_stance`: at some phase at most two feet stand, as in a
quadruped's trot) has no support polygon while a pair swings: the body is an inverted
pendulum about the line of its two stance feet, and an error grows as ``exp(t / tau)``,
``tau = sqrt(h / |g|)``, until the other pair lands. Its defaults bound that growth: the
swing lasts :data:`DYNAMIC_SWING` tau (``T = 0.64 tau / (1 - beta)``, 1.6 tau at the
trot's duty 0.6: an error grows at most 1.9 times in a swing) and the step height is
:data:`DYNAMIC_STEP_HEIGHT_FRACTION` h (a foot that rises and lands in 0.32 tau each way at
0.25 h lands hard: anymal's knees saturate at 80 N m at its touchdowns). Measured on
solo12, go1, a1 and anymal trotting at 0.1 m/s in air (docs/robots.md, "The trot"): at the
pendulum period (0.83-1.17 s) every trot fell about its diagonal within 2.7-4.9 s; with
these rules all of them trot 30 s with both PPTSMC laws.

:func:`support_margin` is the static stability margin of a support polygon: the signed
distance from a point (the centre of mass's projection) to the boundary of the convex hull
of the stance feet, positive inside.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import GaitError
from ..robot.robot import Robot
from ..walking.path import MAX_GAIT_PERIOD

__all__ = ["GaitPattern", "RobotGait", "GaitSchedule", "leg_sides", "neighbour_pairs",
           "phase_offsets", "standing_height", "support_margin", "hull_edges",
           "STEP_HEIGHT_FRACTION", "TRIPOD_DUTY", "RIPPLE_DUTY", "DYNAMIC_SWING",
           "DYNAMIC_STEP_HEIGHT_FRACTION", "least_stance"]

#: Step height as a fraction of the hips' height above the feet when standing.
STEP_HEIGHT_FRACTION = 0.25
#: Default duty factor of the tripod (and trot): 0.1 T of double support at each switch.
TRIPOD_DUTY = 0.6
#: A dynamic gait's swing time [in tau = sqrt(h / |g|)] (module docstring): measured
#: window of the four trotting quadrupeds' 10 s walks at both laws 1.5-1.7 tau (a1's the
#: narrowest: 1.40-1.72 tau; shorter swings land too hard, longer ones fall).
DYNAMIC_SWING = 0.64
#: A dynamic gait's step height as a fraction of h (module docstring).
DYNAMIC_STEP_HEIGHT_FRACTION = 0.1
#: Smallest default duty factor of the ripple.
RIPPLE_DUTY = 2.0 / 3.0
#: Event times closer than this [s] are one instant (a touchdown and the next liftoff of a
#: wave gait: 1/6 and 1 - 5/6 differ in the last bit).
_SNAP = 1e-9


class GaitPattern(StrEnum):
    """The named phase patterns (module docstring)."""

    TRIPOD = "tripod"
    RIPPLE = "ripple"
    WAVE = "wave"


def leg_sides(robot: Robot) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(left, right) legs, each front to back: the sign of the hip's y, then its x.

    Raises:
        GaitError: A hip on the body's mid-plane (|y| < 1 mm): its side is undefined; give
            the gait's offsets.
    """
    left: list[tuple[float, str]] = []
    right: list[tuple[float, str]] = []
    for name in robot.leg_names:
        x, y = robot.hip_placement(name).translation[:2]
        if abs(y) < 1e-3:
            raise GaitError(f"leg '{name}' of robot '{robot.name}' has its hip on the body's "
                            f"mid-plane (y = {y:.3g} m): no side for a named gait pattern; "
                            f"give offsets={{leg: phase}}")
        (left if y > 0 else right).append((-float(x), name))
    return tuple(n for _, n in sorted(left)), tuple(n for _, n in sorted(right))


def neighbour_pairs(robot: Robot) -> list[tuple[str, str]]:
    """Neighbouring legs: successive legs on a side, and the two legs of each rank."""
    left, right = leg_sides(robot)
    pairs = [(a, b) for side in (left, right) for a, b in zip(side[:-1], side[1:],
                                                              strict=True)]
    pairs += list(zip(left, right, strict=False))
    return pairs


def phase_offsets(robot: Robot, pattern: GaitPattern | str) -> dict[str, float]:
    """Leg -> liftoff phase in [0, 1) of a named pattern (module docstring).

    Raises:
        GaitError: An unknown pattern, or a hip on the mid-plane (:func:`leg_sides`).
    """
    pattern = _pattern(pattern)
    left, right = leg_sides(robot)
    offsets: dict[str, float] = {}
    if pattern is GaitPattern.TRIPOD:
        for side, parity in ((left, 0), (right, 1)):
            for rank, name in enumerate(side):
                offsets[name] = 0.5 * ((rank + parity) % 2)
    elif pattern is GaitPattern.RIPPLE:
        for side, shift in ((left, 0.0), (right, 0.5)):
            n = len(side)
            for rank, name in enumerate(reversed(side)):  # back to front
                offsets[name] = math.fmod(rank / n + shift, 1.0)
    else:
        order = [*reversed(left), *reversed(right)]
        for k, name in enumerate(order):
            offsets[name] = k / len(order)
    return {name: offsets[name] for name in robot.leg_names}


def standing_height(robot: Robot, q: ArrayLike | None = None) -> float:
    """Mean height [m] of the hips above their foot frames at q (default: standing)."""
    q = robot.standing_configuration() if q is None else np.asarray(q, dtype=float)
    feet = robot.foot_positions(q)
    base = q[2]
    heights = [base + robot.hip_placement(n).translation[2] - feet[n][2] for n in robot.legs]
    return float(np.mean(heights))


def _pattern(pattern: object) -> GaitPattern:
    try:
        return GaitPattern(str(pattern)) if isinstance(pattern, str) else GaitPattern(
            pattern)  # type: ignore[arg-type]
    except ValueError:
        raise GaitError(f"unknown gait pattern {pattern!r}; patterns: "
                        f"{', '.join(p.value for p in GaitPattern)}") from None


def _number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise GaitError(f"gait {name} must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class RobotGait:
    """A gait of a whole robot: a pattern or explicit offsets, period, duty, step height.

    Attributes:
        pattern: A named pattern; ignored when ``offsets`` are given (the resolved gait
            then has pattern None).
        offsets: Leg -> liftoff phase in [0, 1) (overrides the pattern); every leg named.
        period: T [s]; None = ``2 pi sqrt(h / |g|)``, or a dynamic gait's
            ``DYNAMIC_SWING tau / (1 - beta)`` (module docstring).
        duty: beta in (0, 1); None = the pattern's default (module docstring; explicit
            offsets: ``max(0.6, 1 - 1/k)`` with k distinct offsets).
        step_height: Swing apex above the highest terrain under the swing [m]; None =
            0.25 h (a dynamic gait's 0.1 h).

    Raises:
        GaitError: An unknown pattern, neither pattern nor offsets, an offset outside
            [0, 1), a duty outside (0, 1), a period <= 0, a negative step height.
    """

    pattern: GaitPattern | None = GaitPattern.TRIPOD
    offsets: Mapping[str, float] | None = None
    period: float | None = None
    duty: float | None = None
    step_height: float | None = None

    def __post_init__(self) -> None:
        if self.offsets is None:
            if self.pattern is None:
                raise GaitError("a gait needs a pattern (tripod, ripple, wave) or offsets")
            object.__setattr__(self, "pattern", _pattern(self.pattern))
        else:
            if not isinstance(self.offsets, Mapping) or not self.offsets:
                raise GaitError(f"gait offsets must map leg names to phases in [0, 1), got "
                                f"{self.offsets!r:.80}")
            clean = {}
            for leg, value in self.offsets.items():
                phase = _number(f"offset of leg '{leg}'", value)
                if not 0.0 <= phase < 1.0:
                    raise GaitError(f"gait offset of leg '{leg}' must lie in [0, 1), got "
                                    f"{value!r}")
                clean[str(leg)] = phase
            object.__setattr__(self, "offsets", MappingProxyType(clean))
            if self.pattern is not None:
                object.__setattr__(self, "pattern", _pattern(self.pattern))
        if self.period is not None:
            period = _number("period", self.period)
            if not 0.0 < period <= MAX_GAIT_PERIOD:
                raise GaitError(f"gait period must be > 0 s and at most {MAX_GAIT_PERIOD:g} s, "
                                f"got {self.period!r}")
            object.__setattr__(self, "period", period)
        if self.duty is not None:
            duty = _number("duty", self.duty)
            if not 0.0 < duty < 1.0:
                raise GaitError(f"gait duty factor must lie in (0, 1), got {self.duty!r}")
            object.__setattr__(self, "duty", duty)
        if self.step_height is not None:
            height = _number("step height", self.step_height)
            if height < 0.0:
                raise GaitError(f"gait step height must be >= 0 m, got {self.step_height!r}")
            object.__setattr__(self, "step_height", height)

    def resolve(self, robot: Robot, q_standing: ArrayLike | None = None) -> RobotGait:
        """This gait with every field set for ``robot`` (the defaults of the docstring).

        ``q_standing``: the standing configuration the height h is measured at (default
        ``robot.standing_configuration()``).

        Raises:
            GaitError: Offsets naming an unknown leg or missing a leg.
        """
        if self.offsets is not None:
            unknown = sorted(set(self.offsets) - set(robot.leg_names))
            if unknown:
                raise GaitError(f"gait offsets name unknown leg(s) {', '.join(unknown)} of "
                                f"robot '{robot.name}'; legs: {', '.join(robot.leg_names)}")
            missing = [n for n in robot.leg_names if n not in self.offsets]
            if missing:
                raise GaitError(f"gait offsets miss leg(s) {', '.join(missing)} of robot "
                                f"'{robot.name}'")
            offsets = {n: self.offsets[n] for n in robot.leg_names}
            pattern = None  # explicit offsets override the pattern
        else:
            pattern = _pattern(self.pattern)
            offsets = phase_offsets(robot, pattern)
        duty = self.duty if self.duty is not None else _default_duty(robot, pattern, offsets)
        h = standing_height(robot, q_standing)
        g = float(np.linalg.norm(robot.gravity))
        tau = math.sqrt(h / g) if g > 0 and h > 0 else None
        dynamic = least_stance(offsets, duty) <= 2
        if self.period is not None:
            period = self.period
        elif tau is None:
            period = 1.0
        else:
            period = DYNAMIC_SWING * tau / (1.0 - duty) if dynamic else 2.0 * math.pi * tau
        height = self.step_height if self.step_height is not None \
            else (DYNAMIC_STEP_HEIGHT_FRACTION if dynamic else STEP_HEIGHT_FRACTION) * h
        return replace(self, pattern=pattern, offsets=offsets, period=period, duty=duty,
                       step_height=height)

    def describe(self) -> dict:
        """JSON-ready fields."""
        return {"pattern": None if self.pattern is None else str(self.pattern),
                "offsets": None if self.offsets is None else dict(self.offsets),
                "period": self.period, "duty": self.duty, "step_height": self.step_height}


def least_stance(offsets: Mapping[str, float], duty: float) -> int:
    """The fewest feet standing at any phase of a gait (offsets phi_i, duty beta).

    Leg i swings over the phases ``[phi_i, phi_i + 1 - beta)`` (mod 1). Counted between
    every two successive liftoff and touchdown phases (the count is constant there); a
    gait whose least is two or fewer is dynamic (module docstring).
    """
    swing = 1.0 - float(duty)
    starts = [float(p) % 1.0 for p in offsets.values()]
    cuts = sorted({0.0, 1.0, *starts, *((p + swing) % 1.0 for p in starts)})
    least = len(starts)
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if b - a <= _SNAP:
            continue
        mid = 0.5 * (a + b)
        swinging = sum(1 for p in starts if (mid - p) % 1.0 < swing)
        least = min(least, len(starts) - swinging)
    return least


def _default_duty(robot: Robot, pattern: GaitPattern | None,
                  offsets: Mapping[str, float]) -> float:
    if pattern is GaitPattern.TRIPOD:
        return TRIPOD_DUTY
    if pattern is GaitPattern.RIPPLE:
        left, right = leg_sides(robot)
        return max(RIPPLE_DUTY, 1.0 - 1.0 / max(len(left), len(right)))
    if pattern is GaitPattern.WAVE:
        return 1.0 - 1.0 / len(offsets)
    return max(TRIPOD_DUTY, 1.0 - 1.0 / len(set(offsets.values())))


class GaitSchedule:
    """The swing intervals of every leg of a resolved gait over ``[0, duration]``.

    Leg i swings over ``[liftoff[i][k], touchdown[i][k])``; its stance is the rest (module
    docstring). Swings starting after ``duration`` are not listed; the last may end after it.

    Args:
        gait: A resolved :class:`RobotGait` (offsets, period and duty set).
        legs: Leg names, in order.
        duration: Length of the plan [s].
        delay: The gait's clock starts here [s]: every foot stands until then.
    """

    def __init__(self, gait: RobotGait, legs: Sequence[str], duration: float,
                 delay: float = 0.0) -> None:
        if gait.offsets is None or gait.period is None or gait.duty is None:
            raise GaitError("a gait schedule needs a resolved gait (RobotGait.resolve)")
        self.legs = tuple(legs)
        self.period, self.duty = float(gait.period), float(gait.duty)
        T, swing = self.period, (1.0 - self.duty) * self.period
        lift, land = [], []
        for name in self.legs:
            k = np.arange(int(math.floor((duration - delay) / T - gait.offsets[name])) + 1)
            lo = delay + (gait.offsets[name] + k) * T
            lo = lo[lo <= duration]
            lift.append(lo)
            land.append(lo + swing)
        # One instant for event times a rounding apart (module constant _SNAP).
        events = np.unique(np.concatenate([*lift, *land]))
        canon = events[np.concatenate([[True], np.diff(events) > _SNAP])] if events.size \
            else events

        def snap(x: np.ndarray) -> np.ndarray:
            if not canon.size:  # a plan no longer than its settle time: no step at all
                return x
            i = np.clip(np.searchsorted(canon, x - _SNAP), 0, canon.size - 1)
            return np.where(np.abs(canon[i] - x) <= _SNAP, canon[i], x)

        self.liftoff = tuple(snap(x) for x in lift)
        self.touchdown = tuple(snap(x) for x in land)

    def swing_index(self, leg: int, t: ArrayLike) -> np.ndarray:
        """Index k of the swing of leg ``leg`` holding t, or -1 in stance (array of t)."""
        t = np.asarray(t, dtype=float)
        lo, td = self.liftoff[leg], self.touchdown[leg]
        k = np.searchsorted(lo, t, side="right") - 1
        inside = (k >= 0) & (t < td[np.maximum(k, 0)]) if lo.size else np.zeros(t.shape, bool)
        return np.where(inside, k, -1)

    def stance_table(self, times: ArrayLike) -> np.ndarray:
        """(n, n_legs) bool: whether each leg is in stance at each time."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        return np.stack([self.swing_index(i, times) < 0 for i in range(len(self.legs))],
                        axis=1)

    def events(self) -> np.ndarray:
        """Every liftoff and touchdown time, sorted, unique."""
        return np.unique(np.concatenate([*self.liftoff, *self.touchdown]))


def hull_edges(points: np.ndarray, min_length: float = 1e-12,
               proper: bool = True) -> list[tuple[int, int]]:
    """The convex hull's edges of points (n, 2): pairs (i, j) with every point on the left.

    Brute force over the pairs (a handful of feet). Pairs closer than ``min_length`` are
    skipped; ``proper`` also skips an edge with no point strictly on its left (collinear
    points: no polygon).
    """
    edges = []
    n = points.shape[0]
    for i in range(n):
        for j in range(n):
            d = points[j] - points[i]
            length = float(np.hypot(*d))
            if i == j or length < min_length:
                continue
            cross = d[0] * (points[:, 1] - points[i, 1]) - d[1] * (points[:, 0] - points[i, 0])
            if np.all(cross >= -1e-12 * length) and (
                    not proper or np.any(cross > 1e-9 * length)):
                edges.append((i, j))
    return edges


def support_margin(feet: ArrayLike, point: ArrayLike) -> float:
    """Signed distance [m] from ``point`` (2,) to the boundary of the convex hull of ``feet``.

    Positive inside the support polygon (the static stability margin), negative outside;
    with fewer than three non-collinear feet the hull is a segment or a point and the
    margin is minus the distance to it (never positive). The hull's edges are the pairs of
    feet with every other foot on their left (a handful of feet: a brute-force hull).
    """
    P = np.asarray(feet, dtype=float).reshape(-1, 2)
    c = np.asarray(point, dtype=float).reshape(2)
    if P.shape[0] == 0:
        return -math.inf
    edges = hull_edges(P)
    n = P.shape[0]
    if not edges:  # collinear or one point: minus the distance to the segment
        best = math.inf
        for i in range(n):
            for j in range(n):
                d = P[j] - P[i]
                s = 0.0 if not d.any() else float(np.clip((c - P[i]) @ d / (d @ d), 0, 1))
                best = min(best, float(np.hypot(*(P[i] + s * d - c))))
        return -best
    signed = []
    for i, j in edges:
        d = P[j] - P[i]
        signed.append(float((d[0] * (c[1] - P[i, 1]) - d[1] * (c[0] - P[i, 0]))
                            / np.hypot(*d)))
    inside = min(signed)
    if inside >= 0:
        return inside
    # Outside: the distance to the nearest edge segment.
    best = math.inf
    for i, j in edges:
        d = P[j] - P[i]
        s = float(np.clip((c - P[i]) @ d / (d @ d), 0, 1))
        best = min(best, float(np.hypot(*(P[i] + s * d - c))))
    return -best
