"""Posture into the current (issue 34, item 4): lean, lower, widen; each one's critical current.

:func:`~uwrctl_pin.effects.current_limit.current_limit` gives the statics of a robot
standing at one configuration. Here the configuration is adapted to the current's direction ``d``
(horizontal, unit) and the limit searched over three moves of the body, the feet staying
on the ground:

* **lean** [rad]: the body turned about the horizontal axis ``k = z x d`` by ``-lean``,
  so that a positive lean lowers the body's upstream edge (leaning into the flow). On a
  flat body it is a negative angle of attack: the carapace's plate lift
  (:mod:`uwrctl_pin.effects.water.bodies`, Helmbold's slope) presses it down, the feet
  press harder and hold more friction; it also moves the centre of mass upstream, over
  the edge the drag tips the robot about;
* **lower** [m]: the body lowered (the drag's lever arm over the feet shorter);
* **widen** [m]: each foot moved outward, horizontally, from the body's centre (a larger
  support polygon: the restoring moment's lever longer).

Each leg's joints by its foot IK (``walking.ik.foot_ik``: the leg's fixed-base model in
the body frame, the target carried there), from the standing posture; a posture a leg cannot
reach within its joint limits is left out of the search. The limit of each posture is that
of the same water model the plants integrate (buoyancy, per-link strip drag, the plates'
lift), so a posture's critical current is the line the simulation itself draws
(``tests/test_current_posture.py`` stands the crab in the plant between the two lines).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..effects.current_limit import CurrentLimit, current_limit
from ..effects.terrain import Terrain
from ..exceptions import ParameterError, WorkspaceError
from ..robot.robot import Robot
from ..walking.ik import foot_ik

__all__ = ["Posture", "PostureLimit", "PostureStudy", "postured_configuration",
           "posture_into_current", "LEAN_STEP", "LEANS", "LOWERS", "WIDENS"]

#: The search's grid (defaults): leans [rad] in steps of 2.5 deg up to the walks' tilt
#: target (|roll|, |pitch| at most 10 deg, ``WalkTargets.max_tilt_deg``) less one step for
#: the body's own sway about the lean; lowerings and widenings as shares of the body's
#: standing height above the ground.
LEAN_STEP = math.radians(2.5)
LEANS = tuple(LEAN_STEP * k for k in range(4))
LOWERS = (0.0, 0.1, 0.2)
WIDENS = (0.0, 0.1, 0.2)


@dataclass(frozen=True)
class Posture:
    """A posture into the current: lean [rad], lower [m], widen [m] (module docstring)."""

    lean: float = 0.0
    lower: float = 0.0
    widen: float = 0.0

    def as_dict(self) -> dict[str, float]:
        """JSON-ready (the lean in degrees)."""
        return {"lean_deg": math.degrees(self.lean), "lower": self.lower, "widen": self.widen}


@dataclass(frozen=True)
class PostureLimit:
    """One posture's statics: every foot's limit and each stance's (``stances``)."""

    posture: Posture
    q: np.ndarray
    limit: CurrentLimit
    stances: dict[tuple[str, ...], CurrentLimit] = field(default_factory=dict)

    @property
    def critical(self) -> float:
        """The smallest critical current over every foot and each given stance [m/s]."""
        return min([self.limit.critical] + [c.critical for c in self.stances.values()])

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the posture, its critical current, the limits on every foot."""
        return {**self.posture.as_dict(), "critical": _finite(self.critical),
                "every_foot": self.limit.as_dict(),
                "stances": {"-".join(k): v.as_dict() for k, v in self.stances.items()}}


@dataclass(frozen=True)
class PostureStudy:
    """The level posture, the best one, and every posture searched."""

    level: PostureLimit
    best: PostureLimit
    searched: list[PostureLimit]
    refused: int

    @property
    def gain(self) -> float:
        """The best posture's critical current over the level one's, less 1.

        nan where the level one is 0 (a robot that floats) or not reached at all.
        """
        level = self.level.critical
        if not (0.0 < level < math.inf):
            return math.nan
        return self.best.critical / level - 1.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the level and best postures, the gain, the refused ones."""
        return {"level": self.level.as_dict(), "best": self.best.as_dict(),
                "gain": _finite(self.gain), "refused": self.refused,
                "searched": [{**p.posture.as_dict(), "critical": _finite(p.critical)}
                             for p in self.searched]}

    def summary(self) -> str:
        """Lines for ``uwrctl info``."""
        lv, bs = self.level, self.best
        if not math.isfinite(self.gain):
            why = ("the robot floats (no submerged weight presses its feet): give it ballast"
                   if lv.critical <= 0.0 else
                   "its feet hold at every current searched: nothing to raise")
            return f"posture into the current: none searched: {why}"
        return "\n".join([
            f"posture into the current: level {lv.critical:.3f} m/s "
            f"({lv.limit.limited_by}); best {bs.critical:.3f} m/s (+{100 * self.gain:.1f} %)"
            f" leaning {math.degrees(bs.posture.lean):.1f} deg, lowered "
            f"{1000 * bs.posture.lower:.0f} mm, feet {1000 * bs.posture.widen:.0f} mm wider",
            f"  there: lift {bs.limit.lift:.1f} N at {bs.limit.speed:g} m/s, feet press "
            f"{bs.limit.normal_load:.1f} N (level {lv.limit.normal_load:.1f} N), "
            f"{len(self.searched)} postures searched, {self.refused} out of reach"])


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _direction(direction: ArrayLike) -> np.ndarray:
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d[:2]) < 1e-12:
        raise ParameterError(f"direction must be a finite 3-vector with a horizontal part, "
                             f"got {direction!r:.60}")
    return np.array([d[0], d[1], 0.0]) / np.linalg.norm(d[:2])


def postured_configuration(robot: Robot, posture: Posture, direction: ArrayLike,
                           q: np.ndarray | None = None) -> np.ndarray:
    """The configuration of ``posture`` from the standing one ``q``, the feet on the ground.

    Raises:
        ParameterError: A bad direction or a non-finite posture.
        WorkspaceError: A leg cannot put its foot there within its joint limits (named).
    """
    for key, value in posture.__dict__.items():
        if not math.isfinite(value):
            raise ParameterError(f"posture {key} must be finite, got {value!r}")
    d = _direction(direction)
    q0 = robot.check_configuration(robot.standing_configuration() if q is None else q)
    feet = robot.foot_positions(q0)
    R0 = pin.Quaternion(q0[6], q0[3], q0[4], q0[5]).toRotationMatrix()
    k = np.cross([0.0, 0.0, 1.0], d)
    R = pin.exp3(-posture.lean * k) @ R0
    qt = q0.copy()
    qt[2] -= posture.lower
    qt[3:7] = pin.Quaternion(R).coeffs()
    centre = q0[:3]
    for name, p in feet.items():
        target = p.copy()
        out = np.array([p[0] - centre[0], p[1] - centre[1], 0.0])
        if np.linalg.norm(out) > 1e-12:
            target += posture.widen * out / np.linalg.norm(out)
        # the leg's fixed-base model is in the body frame: the target there, from its hip
        ik = foot_ik(robot.leg(name), robot.robot_leg(name).foot)
        hip_target = R.T @ (target - qt[:3]) - ik.origin
        try:
            q_leg = ik.solve(hip_target, robot.leg_coordinates(name, q0))
        except WorkspaceError as exc:
            raise WorkspaceError(f"posture {posture.as_dict()}: {exc}") from None
        leg = ik.leg
        outside = np.flatnonzero((q_leg < leg.lower - 1e-9) | (q_leg > leg.upper + 1e-9))
        if outside.size:
            raise WorkspaceError(f"leg '{name}' would leave the limits of joint "
                                 f"'{leg.joint_names[outside[0]]}' for posture "
                                 f"{posture.as_dict()}")
        qt = robot.with_leg_coordinates(qt, name, q_leg)
    return qt


def posture_into_current(robot: Robot, direction: ArrayLike = (1.0, 0.0, 0.0), *,
                         density: float = 1025.0, mu: float = 0.5,
                         terrain: Terrain | None = None,
                         stances: Sequence[Sequence[str]] = (),
                         leans: Sequence[float] = LEANS, lowers: Sequence[float] = LOWERS,
                         widens: Sequence[float] = WIDENS) -> PostureStudy:
    """Search the postures (leans x lowers x widens) for the highest critical current.

    ``lowers`` and ``widens`` are shares of the standing body's height above the ground;
    ``stances``: feet sets whose limit also binds (a walk's tripods), beside every foot.
    """
    d = _direction(direction)
    q0 = robot.standing_configuration()
    feet = robot.foot_positions(q0)
    ground = min(p[2] - robot.foot_radius(n) for n, p in feet.items())
    height = float(q0[2] - ground)
    sets = [tuple(s) for s in stances]
    searched, refused = [], 0
    level = None
    for lean in leans:
        for lower in lowers:
            for widen in widens:
                posture = Posture(float(lean), float(lower) * height, float(widen) * height)
                try:
                    q = postured_configuration(robot, posture, d, q0)
                except WorkspaceError:
                    refused += 1
                    continue
                limits = dict(_limits(robot, q, d, density, mu, terrain, sets))
                entry = PostureLimit(posture, q, limits.pop(()), limits)
                searched.append(entry)
                if lean == 0.0 and lower == 0.0 and widen == 0.0:
                    level = entry
    if level is None:
        q = postured_configuration(robot, Posture(), d, q0)
        limits = dict(_limits(robot, q, d, density, mu, terrain, sets))
        level = PostureLimit(Posture(), q, limits.pop(()), limits)
    best = max(searched, key=lambda p: p.critical) if searched else level
    return PostureStudy(level, best, searched, refused)


def _limits(robot: Robot, q: np.ndarray, d: np.ndarray, density: float, mu: float,
            terrain: Terrain | None, sets: Sequence[tuple[str, ...]]
            ) -> Iterator[tuple[tuple[str, ...], CurrentLimit]]:
    direction = tuple(float(x) for x in d)
    yield (), current_limit(robot, 0.5, direction=direction, density=density, mu=mu,
                            terrain=terrain, q=q)
    for feet in sets:
        yield feet, current_limit(robot, 0.5, direction=direction, density=density, mu=mu,
                                  terrain=terrain, q=q, feet=feet)
