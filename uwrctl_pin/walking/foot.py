"""The foot of a leg: which Pinocchio frame it is, and the subspace the joints move it in.

The foot is a frame of the leg's model:

* a frame the scenario names (any frame of the URDF: a ``FL_FOOT`` link, a joint, ...);
* by default, the last body frame carried by the leg's last joint when it sits away from
  that joint (a fixed child link such as solo12's ``FL_FOOT``); otherwise the leg's last
  link is a bare link (the paper's leg, the crab leg) and the foot is its **tip**: the far
  end of a uniform link, twice its centre of mass from its joint, added to the model as an
  operational frame named ``tip``.

The task space: a planar leg (every revolute axis parallel, every prismatic axis
perpendicular to them) moves its foot in a plane only, so its foot path is handled in that
plane (2 coordinates); any other leg in 3D. :func:`foot_task_basis` finds the span of the
foot's translational Jacobian columns over several configurations, so it needs no
assumption about the URDF's axes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import FootFrameError
from ..legs.leg import Leg

__all__ = ["TIP_FRAME", "resolve_foot", "leg_with_foot", "foot_task_basis", "hip_origin",
           "frame_names"]

#: Name of the frame added at the tip of a bare last link.
TIP_FRAME = "tip"


def frame_names(leg: Leg) -> list[str]:
    """Names of the leg's frames, in model order (universe excluded)."""
    return [frame.name for frame in leg.model.frames][1:]


def _last_joint(leg: Leg) -> int:
    return leg.model.njoints - 1


def resolve_foot(leg: Leg, foot: str | None = None) -> tuple[str, pin.SE3 | None]:
    """The foot frame's name and, when it must be added, its placement on the last joint.

    Args:
        leg: The leg.
        foot: A frame name of the leg's model, or None for the default (module docstring).

    Returns:
        (name, placement): placement is None when the frame already exists.

    Raises:
        FootFrameError: ``foot`` is not a frame of the leg (the frames are listed), or the
            default tip cannot be placed (the last link's centre of mass is on its joint).
    """
    model = leg.model
    if foot is not None:
        if not isinstance(foot, str) or not model.existFrame(foot):
            raise FootFrameError(f"leg '{leg.name}' has no frame {foot!r}; its frames: "
                                 f"{', '.join(frame_names(leg))}")
        return foot, None
    if model.existFrame(TIP_FRAME):
        return TIP_FRAME, None
    last = _last_joint(leg)
    bodies = [f for f in model.frames if f.parentJoint == last and f.type == pin.FrameType.BODY]
    if bodies and np.linalg.norm(bodies[-1].placement.translation) > 1e-9:
        return bodies[-1].name, None
    lever = np.array(model.inertias[last].lever)
    if np.linalg.norm(lever) < 1e-9:
        raise FootFrameError(
            f"leg '{leg.name}': its last link has its centre of mass on joint "
            f"'{model.names[last]}', so its tip is undefined; name the foot frame; its frames: "
            f"{', '.join(frame_names(leg))}")
    return TIP_FRAME, pin.SE3(np.eye(3), 2.0 * lever)


def leg_with_foot(leg: Leg, foot: str | None = None) -> tuple[Leg, str]:
    """The leg with its foot frame present (added as ``tip`` when needed), and its name.

    The joints, their order and the dynamics are unchanged (a frame carries no inertia), so
    the result can be the controller's leg or a plant's.
    """
    name, placement = resolve_foot(leg, foot)
    if placement is None:
        return leg, name
    model = leg.model.copy()
    last = _last_joint(leg)
    parent = max(i for i, f in enumerate(model.frames) if f.parentJoint == last)
    model.addFrame(pin.Frame(name, last, parent, placement, pin.FrameType.OP_FRAME))
    return leg.with_model(model, name=leg.name), name


def hip_origin(leg: Leg) -> np.ndarray:
    """Where the hip frame's origin is in the leg's base frame [m]: the first joint's origin.

    The hip frame has the base's orientation (its z stays vertical for a level body).
    """
    return np.array(leg.model.jointPlacements[1].translation)


def foot_task_basis(leg: Leg, frame: str, samples: int = 6, seed: int = 0,
                    tolerance: float = 1e-8) -> np.ndarray:
    """Orthonormal basis (3, m) of the directions the joints can move the foot in.

    m = 2 for a planar leg (the plane of motion), 3 otherwise. Found from the SVD of the
    foot's translational Jacobian columns at ``samples`` random configurations.
    """
    model, data = leg.model, leg.model.createData()
    fid = model.getFrameId(frame)
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(leg.lower), leg.lower, -np.pi)
    hi = np.where(np.isfinite(leg.upper), leg.upper, np.pi)
    columns = []
    for _ in range(samples):
        q = leg.configuration(rng.uniform(lo, hi))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        # reshape: a one-joint leg's 6 x 1 Jacobian comes back from eigenpy as a vector
        J = np.reshape(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED),
                       (6, -1))[:3]
        columns.append(J)
    U, S, _ = np.linalg.svd(np.hstack(columns))
    rank = int(np.sum(S > tolerance * max(1.0, S[0])))
    return U[:, :max(rank, 1)]
