"""A whole robot's standing posture, derived from the robot when its zero pose is not one.

A URDF's zero pose often is no standing pose: a quadruped's straight legs (singular), a
hexapod's legs horizontal (no foot below its hip). :func:`standing_angles` keeps the
robot's own standing angles when they stand (the crab's ``CRAB_STANDING_ANGLES`` are an
override set by its loader; a zero pose that stands is kept too) and otherwise derives
one posture of every leg by one rule (``docs/robots.md``):

* **stands** (:func:`stands`): every leg within its joint limits, its foot Jacobian's
  ``sigma_min / sigma_max >= MIN_CONDITIONING`` (away from singularities), its foot below
  its hip (at least ``MIN_DEPTH_SHARE`` of its stretched length L), and every foot's
  contact point at one height (within ``LEVEL_TOLERANCE`` x the shortest L): the body
  level, every foot on the ground;
* **the rule** (:func:`derive_standing`): each foot at ``hip + b + s L o - d z`` in the
  body frame, with ``o`` the leg's own outward direction (from the body's centre, the root
  frame's origin, through its hip, in the horizontal plane; where the hip is on the
  centre, the neutral foot's horizontal offset, else x), ``b`` a base beside the hip, and
  one common body height H: ``d_i = H + z_hip,i``, ``H = min_i (f L_i - z_hip,i)`` (so
  the leg that needs it reaches exactly ``f`` of its length and every other leg reaches).
  Candidates: two bases ``b`` (zero, and the zero pose's foot offset across ``o``: a
  quadruped's hip flexion joint sits outboard of its abduction joint, and a foot under the
  abduction joint's own origin adducts the hip), outward shares ``s`` of
  :data:`OUTWARD_SHARES`, depth fractions ``f`` of
  :data:`~uwrctl_pin.walking.stance.DEPTH_FRACTIONS`; each leg's posture by the foot IK
  from its neutral, mid-range and the previous candidate's posture, kept within the joint
  limits with the conditioning above; a candidate's score is the worst leg's
  ``min(conditioning, 2 x limit margin)`` (the margin as a share of the joint's range).
  **Of the candidates scoring within** :data:`NEAR_TIE` **of the best, the one farthest
  from its joints' limits stands** (the first in order on a tie): the walk moves every foot
  off its standing point (the sway, a rough seabed's landings), and the conditioning
  alone chose postures a few hundredths better conditioned and far nearer a limit
  (anymal_c's hips adducted to -0.48 rad of [-0.72, 0.49]: its 2 cm seabed's landings asked
  -0.725; now -0.04 rad; the integral law's seawater crawls of go1 and a1, which tipped at
  3.5-7.3 s on the adducted stance, walk 30 s; docs/robots.md).

:func:`stand_robot` sets ``robot.standing_angles`` to the result (with a user's overrides,
``{joint: angle}``, on top: refused by name when a leg is then off its limits, singular or
its foot not below its hip; the feet need not be level), so that every consumer of
``robot.standing_configuration()`` (the plan, the viewer, ``uwrctl info``, the leg
clearance) sees the same posture.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..exceptions import JointSelectionError, ShapeError, WorkspaceError
from ..legs.leg import Leg
from ..robot.robot import Robot
from ..walking.ik import FootIK, foot_ik
from ..walking.stance import DEPTH_FRACTIONS, MIN_CONDITIONING, JointBox, check_posture, leg_length

__all__ = ["StandingCheck", "stands", "derive_standing", "standing_angles", "stand_robot",
           "standing_overrides", "OUTWARD_SHARES", "MIN_DEPTH_SHARE", "LEVEL_TOLERANCE",
           "NEAR_TIE"]

#: Outward shares s of a leg's length L: the foot ``s L`` out from the hip along ``o``.
OUTWARD_SHARES = (0.1, 0.2, 0.3, 0.4)
#: A foot stands below its hip when at least this share of its leg's length below it.
MIN_DEPTH_SHARE = 0.1
#: The feet's contact points at one height within this share of the shortest leg's length.
LEVEL_TOLERANCE = 0.01
#: Candidates scoring at least this share of the best are near-ties: of them the one
#: farthest from its joints' limits stands.
NEAR_TIE = 0.9


@dataclass(frozen=True)
class StandingCheck:
    """Whether a posture stands (:func:`stands`), and why not (the first leg that fails)."""

    ok: bool
    reason: str = ""


def _leg_tools(robot: Robot, name: str) -> tuple[FootIK, np.ndarray, float, np.ndarray]:
    """The leg's foot IK (hip frame), task basis, stretched length and hip origin."""
    ik = foot_ik(robot.leg(name), robot.robot_leg(name).foot, max_iterations=300)
    return ik, ik.basis, leg_length(ik.leg, ik.frame), ik.origin


def stands(robot: Robot, angles: np.ndarray, level: bool = True) -> StandingCheck:
    """Whether joint angles (one per joint) are a standing posture (module docstring).

    ``level``: also ask every foot at one height (a user's overrides need not: the robot
    then stands on its lowest feet).
    """
    q = robot.configuration(np.asarray(angles, dtype=float))
    feet = robot.foot_positions(q)
    lengths = {}
    contact = []
    for name in robot.legs:
        ik, _, length, origin = _leg_tools(robot, name)
        lengths[name] = length
        qi = robot.leg_coordinates(name, q)
        leg = ik.leg
        if np.any(qi < leg.lower - 1e-9) or np.any(qi > leg.upper + 1e-9):
            return StandingCheck(False, f"leg '{name}' is off its joint limits")
        conditioning = ik.conditioning(qi)
        if conditioning < MIN_CONDITIONING:
            return StandingCheck(False, f"leg '{name}' is near a singularity (sigma_min/"
                                        f"sigma_max {conditioning:.3g} < {MIN_CONDITIONING})")
        depth = float(origin[2] - feet[name][2])
        if depth < MIN_DEPTH_SHARE * length:
            return StandingCheck(False, f"the foot of leg '{name}' is {depth:.3g} m below its "
                                        f"hip, less than {MIN_DEPTH_SHARE:g} of its length "
                                        f"{length:.3g} m")
        contact.append(feet[name][2] - robot.foot_radius(name))
    spread = max(contact) - min(contact)
    if level and spread > LEVEL_TOLERANCE * min(lengths.values()):
        return StandingCheck(False, f"the feet are {spread:.3g} m apart in height (not on one "
                                    f"level ground)")
    return StandingCheck(True)


def _outward(ik: FootIK, origin: np.ndarray) -> np.ndarray:
    horizontal = np.array([origin[0], origin[1], 0.0])
    if np.linalg.norm(horizontal) < 1e-9:
        foot = ik.foot(ik.leg.neutral())
        horizontal = np.array([foot[0], foot[1], 0.0])
    if np.linalg.norm(horizontal) < 1e-9:
        return np.array([1.0, 0.0, 0.0])
    return horizontal / np.linalg.norm(horizontal)


def _beside(ik: FootIK, origin: np.ndarray) -> np.ndarray:
    """The zero pose's foot offset from its hip across the leg's outward direction.

    The horizontal part of the neutral foot (hip frame) less its part along ``o``: zero on
    a leg that points straight out of its hip (the crab's, a hexapod's), the abduction
    offset on a quadruped's.
    """
    foot = ik.foot(ik.leg.neutral())
    horizontal = np.array([foot[0], foot[1], 0.0])
    out = _outward(ik, origin)
    return horizontal - (horizontal @ out) * out


def _margin(leg: Leg, q: np.ndarray) -> float:
    """The nearest joint limit's distance as a share of that joint's range."""
    box = JointBox.of(leg)
    return float(np.min(np.minimum(q - box.lo, box.hi - q) / box.span))


def derive_standing(robot: Robot) -> np.ndarray:
    """Joint angles (one per joint) of the derived standing posture (module docstring).

    Raises:
        WorkspaceError: No candidate stands every leg; names the leg and why.
    """
    tools = {name: _leg_tools(robot, name) for name in robot.legs}
    z_hip = {name: float(t[3][2]) for name, t in tools.items()}
    previous: dict[str, np.ndarray] = {}
    candidates: list[tuple[float, float, dict[str, np.ndarray]]] = []
    reason = "no candidate"
    # The feet's horizontal bases: the hip itself, and where the leg's zero pose puts the
    # foot beside it (a hip whose next joint sits outboard of it, as a quadruped's
    # abduction joint and its hip flexion: a foot under the hip's own origin adducts it).
    bases = [{n: np.zeros(3) for n in tools}]
    beside = {n: _beside(t[0], t[3]) for n, t in tools.items()}
    if any(np.linalg.norm(b) > 1e-9 for b in beside.values()):
        bases.append(beside)
    grid = [(b, s, f) for b in bases for s in OUTWARD_SHARES for f in DEPTH_FRACTIONS]
    for base, share, fraction in grid:
        height = min(fraction * t[2] - z_hip[n] for n, t in tools.items())
        postures: dict[str, np.ndarray] = {}
        worst = math.inf
        margin = math.inf
        for name, (ik, basis, length, origin) in tools.items():
            leg = ik.leg
            depth = height + z_hip[name]
            out = _outward(ik, origin)
            target = base[name] + share * length * out - depth * np.array([0.0, 0.0, 1.0])
            neutral = leg.neutral()
            if basis.shape[1] < 3:  # a planar leg: the target in its plane
                here = ik.foot(neutral)
                target = here + basis @ (basis.T @ (target - here))
            box = JointBox.of(leg)
            starts = [np.clip(neutral, box.lo, box.hi), 0.5 * (box.lo + box.hi)]
            if name in previous:
                starts.insert(0, previous[name])
            found: tuple[float, np.ndarray] | None = None
            for start in starts:
                ik.posture = start
                try:
                    qi = ik.solve(target, start)
                except WorkspaceError as exc:
                    reason = str(exc)
                    continue
                check = check_posture(leg, ik, qi, box)
                if check.outside is not None:
                    reason = f"leg '{name}' would leave its joint limits"
                    continue
                if check.singular:
                    reason = (f"leg '{name}' would stand near a singularity "
                              f"(sigma_min/sigma_max {check.conditioning:.3g})")
                    continue
                if found is None or check.score > found[0] + 1e-9:
                    found = (check.score, check.q)
            if found is None:
                postures = {}
                break
            postures[name] = found[1]
            worst = min(worst, found[0])
            margin = min(margin, _margin(leg, found[1]))
        if not postures:
            continue
        previous = postures
        candidates.append((worst, margin, postures))
    if not candidates:
        raise WorkspaceError(
            f"robot '{robot.name}' has no standing posture by the rule (each foot out "
            f"{min(OUTWARD_SHARES):g}-{max(OUTWARD_SHARES):g} of its leg's length from its hip "
            f"and below it at one body height, {min(DEPTH_FRACTIONS):g}-"
            f"{max(DEPTH_FRACTIONS):g} of the length): {reason}; give standing = "
            f"{{joint = angle, ...}}")
    # Of the candidates scoring within NEAR_TIE of the best, the one farthest from its
    # joints' limits (the first on a tie): a walk moves the feet off the standing posture.
    top = max(c[0] for c in candidates)
    chosen = max((c for c in candidates if c[0] >= NEAR_TIE * top), key=lambda c: c[1])
    values = np.zeros(len(robot.joint_names))
    for name, qi in chosen[2].items():
        values[robot.robot_leg(name).joint_index] = qi
    return values


def standing_overrides(robot: Robot, overrides: Mapping[str, object] | None) -> dict[str, float]:
    """``{joint: angle}`` checked against the robot: an unknown joint or a non-number named."""
    out: dict[str, float] = {}
    names = robot.joint_names
    for joint, value in (overrides or {}).items():
        if joint not in names:
            raise JointSelectionError(f"standing: unknown joint '{joint}' of robot "
                                      f"'{robot.name}'; joints: {', '.join(names)}")
        if isinstance(value, bool) or not isinstance(value, int | float) \
                or not math.isfinite(float(value)):
            raise ShapeError(f"standing: the angle of joint '{joint}' must be a finite number "
                             f"[rad or m], got {value!r:.40}")
        out[joint] = float(value)
    return out


def standing_angles(robot: Robot, overrides: Mapping[str, object] | None = None
                    ) -> np.ndarray:
    """The robot's standing angles: its own when they stand, else derived; overrides on top.

    Raises:
        JointSelectionError, ShapeError: A bad override (unknown joint, not a number).
        WorkspaceError: No derived posture (see :func:`derive_standing`), or the posture
            with the overrides does not stand (:func:`stands`, the reason named).
    """
    given = standing_overrides(robot, overrides)
    own = np.array(robot.standing_angles, dtype=float)
    values = own if stands(robot, own).ok else derive_standing(robot)
    values = values.copy()
    for joint, value in given.items():
        values[robot.joint_names.index(joint)] = value
    if given:
        check = stands(robot, values, level=False)
        if not check.ok:
            raise WorkspaceError(f"standing angles {given} of robot '{robot.name}' do not "
                                 f"stand: {check.reason}")
    return values


def stand_robot(robot: Robot, overrides: Mapping[str, object] | None = None) -> Robot:
    """Set ``robot.standing_angles`` to :func:`standing_angles` and return the robot."""
    robot.standing_angles = standing_angles(robot, overrides)
    return robot
