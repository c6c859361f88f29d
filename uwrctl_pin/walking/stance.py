"""A leg's own stance: where its foot stands under the hip, and the load it can carry.

Walking needs a mid-stance foot point (the gait's centre) and, on the stance rig, a body
share on the slider. Neither may come from another leg's numbers (issue #22: the crab leg's
0.22 m depth and the middle of the joint ranges put a quadruped's thigh at 1.9 rad). So:

* **posture** (:func:`default_stance`): the foot straight below the hip (the first joint's
  origin) along the up direction ``u = -g/|g|``, at the lateral offset the foot has in the
  neutral posture, at a depth ``d = fraction L``, L the leg's stretched length (the sum of
  the distances between successive joint origins and the foot at the neutral posture).
  Fractions 0.75, 0.7, 0.8, 0.65, 0.6, 0.85, 0.55, 0.5 are tried in this order (then the
  same with the foot out at half the neutral foot's offset along the walk: a leg whose first
  joint turns about the vertical, a crab's coxa, is singular with its foot on that axis);
  each by the foot IK from the neutral, mid-range and 6 seeded postures, keeping the
  solutions within the joint limits whose task Jacobian has ``sigma_min / sigma_max``
  >= 0.15, scored by the smaller of that conditioning and the distance to the nearest
  joint limit (as a fraction of its range); the best of the first fraction that has one
  wins;
* **direction** (:func:`walking_direction`): x, or for a planar leg the horizontal of
  its plane (a leg swinging about x walks along y);
* **stroke** (:func:`stance_gait`): a step of 0.25 d and a swing height of 0.12 d, so the
  foot path is the same shape on every leg (the crab leg's 0.1 m at 0.22 m depth is 0.45 d);
* **load** (:func:`stance_load`): the body share W = m g the leg holds with a fraction
  (default 0.25) of its weakest joint's effort limit at the stance posture, net of the
  leg's own gravity torque: per joint, the static torque of a vertical force W at the foot
  is ``|J_z,i| W`` (``J_z`` the foot Jacobian's vertical row); capped at twice the leg's
  mass (the older default). A leg whose joints cannot hold even its own weight there with
  that fraction is refused (:class:`~uwrctl_pin.exceptions.WorkspaceError` naming the
  joint, the torque and the limit).

Where no fraction gives a posture, :func:`default_stance` raises a WorkspaceError that
names the leg, its length and why (out of reach, a joint limit, a singularity): the
named, explained refusal before any run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import WorkspaceError
from ..legs.leg import Leg
from .foot import foot_task_basis, hip_origin, leg_with_foot
from .ik import FootIK
from .path import GaitParameters

__all__ = ["Stance", "JointBox", "PostureCheck", "check_posture", "default_stance",
           "stance_gait", "stance_load", "leg_length", "walking_direction", "DEPTH_FRACTIONS"]

#: Depths tried, as fractions of the leg's stretched length, in order.
DEPTH_FRACTIONS = (0.75, 0.7, 0.8, 0.65, 0.6, 0.85, 0.55, 0.5)
#: Horizontal offsets tried, as shares of the neutral foot's offset along the walk: 0 is the
#: foot below the hip; 0.5 for a leg whose first joint turns about the vertical (a crab's or
#: a hexapod's coxa), where a foot on that axis is a singularity.
OUTWARD_FRACTIONS = (0.0, 0.5)
#: Smallest sigma_min / sigma_max of the task Jacobian at the stance posture.
MIN_CONDITIONING = 0.15
#: Step length and swing height as fractions of the stance depth.
STEP_FRACTION, HEIGHT_FRACTION = 0.25, 0.12


@dataclass(frozen=True)
class Stance:
    """A leg's default stance.

    Attributes:
        posture: Joint coordinates with the foot at ``center`` [rad or m].
        center: Mid-stance foot point in the hip frame [m].
        foot: The foot frame.
        length: The leg's stretched length L [m].
        depth: Depth of the foot below the hip [m] (``fraction L``).
        fraction: The depth fraction used.
        conditioning: sigma_min / sigma_max of the task Jacobian at the posture.
        outward: Share of the neutral foot's horizontal offset along the walk (0: below).
    """

    posture: np.ndarray
    center: np.ndarray
    foot: str
    length: float
    depth: float
    fraction: float
    conditioning: float
    outward: float = 0.0


def _up(leg: Leg) -> np.ndarray:
    g = leg.gravity
    norm = float(np.linalg.norm(g))
    return np.array([0.0, 0.0, 1.0]) if norm == 0 else -g / norm


@dataclass(frozen=True)
class JointBox:
    """A leg's joint ranges for posture search: missing limits read as one turn."""

    lo: np.ndarray
    hi: np.ndarray
    span: np.ndarray
    unbounded: np.ndarray  # revolute joints without limits (wrapped into one turn)

    @classmethod
    def of(cls, leg: Leg) -> JointBox:
        """The box of ``leg``."""
        lo = np.where(np.isfinite(leg.lower), leg.lower, -np.pi)
        hi = np.maximum(np.where(np.isfinite(leg.upper), leg.upper, np.pi), lo)
        unbounded = np.array([kind in ("revolute", "continuous") for kind in leg.joint_types]) \
            & ~(np.isfinite(leg.lower) & np.isfinite(leg.upper))
        return cls(lo, hi, np.where(hi - lo > 1e-9, hi - lo, 1.0), unbounded)


@dataclass(frozen=True)
class PostureCheck:
    """One IK solution judged as a standing posture (:func:`check_posture`).

    Attributes:
        q: The solution, unbounded revolute joints wrapped into one turn.
        outside: Index of the first joint outside its limits, or None.
        conditioning: sigma_min / sigma_max of the foot task there (nan when outside).
        score: min(conditioning, 2 x the nearest limit's margin as a share of its range);
            -inf when outside or below MIN_CONDITIONING.
    """

    q: np.ndarray
    outside: int | None
    conditioning: float
    score: float

    @property
    def singular(self) -> bool:
        """Within the limits but conditioned below MIN_CONDITIONING."""
        return self.outside is None and not self.conditioning >= MIN_CONDITIONING


def check_posture(leg: Leg, ik: FootIK, q: np.ndarray, box: JointBox) -> PostureCheck:
    """Judge an IK solution as a stance: limits, conditioning, then the score."""
    q = np.where(box.unbounded, np.mod(q + np.pi, 2.0 * np.pi) - np.pi, q)
    bad = (q < leg.lower - 1e-9) | (q > leg.upper + 1e-9)
    if np.any(bad):
        return PostureCheck(q, int(np.flatnonzero(bad)[0]), math.nan, -math.inf)
    conditioning = ik.conditioning(q)
    if conditioning < MIN_CONDITIONING:
        return PostureCheck(q, None, conditioning, -math.inf)
    margin = float(np.min(np.minimum(q - box.lo, box.hi - q) / box.span))
    return PostureCheck(q, None, conditioning, min(conditioning, 2.0 * margin))


def leg_length(leg: Leg, foot: str | None = None) -> float:
    """Stretched length [m]: joint origin to joint origin to the foot, at the neutral pose."""
    foot_leg, name = leg_with_foot(leg, foot)
    model, data = foot_leg.model, foot_leg.model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    points = [data.oMi[j].translation for j in range(1, model.njoints)]
    points.append(data.oMf[model.getFrameId(name)].translation)
    return float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:],
                                                           strict=True)))


def walking_direction(leg: Leg, foot: str | None = None) -> np.ndarray:
    """The default walking direction: x, or for a planar leg the horizontal of its plane."""
    foot_leg, name = leg_with_foot(leg, foot)
    basis = foot_task_basis(foot_leg, name)
    if basis.shape[1] == 3:
        return np.array([1.0, 0.0, 0.0])
    up = _up(leg)
    for axis in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        along = basis @ (basis.T @ axis)
        along -= (along @ up) * up
        if np.linalg.norm(along) > 1e-6:
            return along / np.linalg.norm(along)
    raise WorkspaceError(f"leg '{leg.name}' moves its foot '{name}' in a vertical line only: "
                         f"it cannot step")


def default_stance(leg: Leg, foot: str | None = None,
                   direction: tuple[float, ...] | np.ndarray | None = None) -> Stance:
    """The leg's default stance posture (module docstring).

    ``direction``: the walking direction (default :func:`walking_direction`).

    Raises:
        WorkspaceError: No depth fraction gives a posture within the limits, away from a
            singularity; the message names the leg, its length and the last reason.
    """
    foot_leg, name = leg_with_foot(leg, foot)
    origin = hip_origin(foot_leg)
    basis = foot_task_basis(foot_leg, name)
    if direction is None:
        direction = walking_direction(leg, foot)
    ik = FootIK(foot_leg, name, basis, origin, method="clik" if leg.p == basis.shape[1]
                else "pink", max_iterations=300)
    length = leg_length(leg, foot)
    if not length > 1e-6:
        raise WorkspaceError(f"leg '{leg.name}': foot '{name}' sits on the hip (length "
                             f"{length:.3g} m); it cannot step")
    up = _up(leg)
    walk = np.asarray(direction, dtype=float)
    walk = walk - (walk @ up) * up
    walk /= np.linalg.norm(walk)
    side = np.cross(up, walk)
    neutral = leg.neutral()
    neutral_foot = ik.foot(neutral)
    box = JointBox.of(leg)
    lo, hi = box.lo, box.hi
    rng = np.random.default_rng(0)
    mid = 0.5 * (lo + hi)
    starts = [np.clip(neutral, lo, hi), mid, *(rng.uniform(lo, hi) for _ in range(6))]
    reason = "no IK solution"
    horizontal = neutral_foot - (neutral_foot @ up) * up
    for out, fraction in ((o, f) for o in OUTWARD_FRACTIONS for f in DEPTH_FRACTIONS):
        depth = fraction * length
        # Below the hip (out = 0): the neutral foot's sideways offset only; further out, a
        # share of its whole horizontal offset (a foot on a vertical first axis is singular).
        target = (neutral_foot @ side) * side + out * (horizontal - (horizontal @ side) * side) \
            - depth * up
        if basis.shape[1] < 3:  # a planar leg: the target in its plane through the neutral
            offset = target - neutral_foot
            target = neutral_foot + basis @ (basis.T @ offset)
        best: tuple[float, np.ndarray, float] | None = None
        for start in starts:
            ik.posture = start
            try:
                q = ik.solve(target, start)
            except WorkspaceError as exc:
                reason = str(exc)
                continue
            check = check_posture(leg, ik, q, box)
            if check.outside is not None:
                i, q = check.outside, check.q
                reason = (f"joint '{leg.joint_names[i]}' would be at {q[i]:.4g}, outside "
                          f"[{leg.lower[i]:.4g}, {leg.upper[i]:.4g}]")
                continue
            if check.singular:
                reason = (f"the foot Jacobian's sigma_min/sigma_max is "
                          f"{check.conditioning:.3g} < {MIN_CONDITIONING} there (near a "
                          f"singularity)")
                continue
            if best is None or check.score > best[0] + 1e-9:
                best = (check.score, check.q, check.conditioning)
        if best is not None:
            return Stance(posture=best[1], center=ik.foot(best[1]), foot=name, length=length,
                          depth=depth, fraction=fraction, conditioning=best[2], outward=out)
    raise WorkspaceError(
        f"leg '{leg.name}' has no stance with its foot '{name}' below the hip (or out by "
        f"{max(OUTWARD_FRACTIONS):g} of its neutral reach) at {min(DEPTH_FRACTIONS):g}-"
        f"{max(DEPTH_FRACTIONS):g} of its length {length:.4g} m: "
        f"{reason}; give the gait's center = [x, y, z] in the hip frame")


def stance_gait(stance: Stance, period: float = 1.0, duty: float = 0.6,
                phase: float = 0.0) -> GaitParameters:
    """Step and height scaled to the stance depth (module docstring)."""
    return GaitParameters(step=STEP_FRACTION * stance.depth,
                          height=HEIGHT_FRACTION * stance.depth, period=period, duty=duty,
                          phase=phase)


def stance_load(leg: Leg, stance: Stance, effort_fraction: float = 0.25) -> float:
    """Body share [kg] for the rig: what a fraction of the effort limits holds (docstring).

    Raises:
        WorkspaceError: The joints cannot hold the leg's own weight at the stance posture
            with ``effort_fraction`` of their limits (names the joint).
    """
    foot_leg, name = leg_with_foot(leg, stance.foot)
    model, data = foot_leg.model, foot_leg.model.createData()
    config = foot_leg.configuration(stance.posture)
    J = pin.computeFrameJacobian(model, data, config, model.getFrameId(name),
                                 pin.LOCAL_WORLD_ALIGNED)[:3]
    up = _up(leg)
    g = float(np.linalg.norm(leg.gravity))
    if g == 0:
        return 2.0 * leg.total_mass
    lever = np.abs(up @ J)  # joint torque per newton of vertical foot force
    own = np.abs(leg.gravity_torque(stance.posture))
    limit = np.where(np.isfinite(leg.effort_limit) & (leg.effort_limit > 0),
                     leg.effort_limit, np.inf)
    budget = effort_fraction * limit - own
    bad = np.flatnonzero(budget <= 0)
    if bad.size:
        i = int(bad[0])
        raise WorkspaceError(
            f"leg '{leg.name}': joint '{leg.joint_names[i]}' needs {own[i]:.3g} N m to hold "
            f"the leg itself at its stance posture, over {effort_fraction:g} of its effort "
            f"limit {limit[i]:.3g} N m; it cannot carry a body share")
    with np.errstate(divide="ignore"):
        weight = np.min(np.where(lever > 1e-9, budget / lever, np.inf))
    # The foot's own weight is carried by the leg too: the share is what remains.
    return float(min(2.0 * leg.total_mass, max(weight / g - leg.total_mass, 0.0)))
