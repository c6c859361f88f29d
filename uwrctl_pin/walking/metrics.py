"""Walking indexes of one run: foot tracking in stance and swing, contact force, slip.

Alongside the joint-space indexes of Sect. 4.3 (E1, E2, T0, bound margin in
:mod:`uwrctl_pin.sim.metrics`), a walking run is judged by its foot:

* ``foot_stance_rms``, ``foot_stance_max``, ``foot_swing_rms``, ``foot_swing_max`` [m]:
  the distance between the foot (forward kinematics of the measured q) and the desired
  foot path, over the stance and the swing samples;
* ``peak_contact_force`` [N] (largest |f| over the points), ``peak_normal_force`` [N],
  ``mean_stance_normal_force`` [N] (the load the foot carries on average in stance),
  ``max_penetration`` [m], ``slip_distance`` [m] (total, summed over the points),
  ``max_friction_ratio`` (largest |f_t| / f_n: <= mu inside the friction cone).

All functions take plain arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ShapeError

__all__ = ["foot_tracking_metrics", "contact_metrics"]


def foot_tracking_metrics(foot: np.ndarray, desired: np.ndarray, stance: np.ndarray
                          ) -> dict[str, float]:
    """RMS and max foot error [m] in stance and in swing.

    Args:
        foot: Measured foot points (N, 3) [m].
        desired: Desired foot points (N, 3) [m].
        stance: Whether each sample is in stance (N,).
    """
    foot, desired = np.asarray(foot, float), np.asarray(desired, float)
    stance = np.asarray(stance, dtype=bool)
    if foot.shape != desired.shape or foot.ndim != 2 or stance.shape != foot.shape[:1]:
        raise ShapeError(f"foot {foot.shape}, desired {desired.shape} and stance "
                         f"{stance.shape} must be (N, 3), (N, 3) and (N,)")
    error = np.linalg.norm(foot - desired, axis=1)
    out: dict[str, float] = {}
    for name, mask in (("stance", stance), ("swing", ~stance)):
        part = error[mask]
        out[f"foot_{name}_rms"] = float(np.sqrt(np.mean(part ** 2))) if part.size else 0.0
        out[f"foot_{name}_max"] = float(np.max(part)) if part.size else 0.0
    return out


def contact_metrics(force: np.ndarray, normal_force: np.ndarray, penetration: np.ndarray,
                    slip: np.ndarray, stance: np.ndarray | None = None,
                    normal: ArrayLike = (0.0, 0.0, 1.0)) -> dict[str, float]:
    """Peak forces, penetration, slip and friction ratio of a run's contact signals.

    Args:
        force: Contact forces (N, k, 3) [N].
        normal_force: Normal forces (N, k) [N].
        penetration: Penetrations (N, k) [m].
        slip: Slip distance so far (N, k) [m].
        stance: Stance samples (N,) for the mean stance load; None skips it.
        normal: Seabed normal.
    """
    force = np.asarray(force, float)
    fn = np.asarray(normal_force, float)
    n = np.asarray(normal, float)
    tangential = force - (force @ n)[..., None] * n
    ft = np.linalg.norm(tangential, axis=-1)
    loaded = fn > 1e-9
    out = {
        "peak_contact_force": float(np.max(np.linalg.norm(force, axis=-1), initial=0.0)),
        "peak_normal_force": float(np.max(fn, initial=0.0)),
        "max_penetration": float(np.max(penetration, initial=0.0)),
        "slip_distance": float(np.sum(np.asarray(slip, float)[-1])) if len(slip) else 0.0,
        "max_friction_ratio": float(np.max(ft[loaded] / fn[loaded], initial=0.0)),
    }
    if stance is not None:
        stance = np.asarray(stance, dtype=bool)
        out["mean_stance_normal_force"] = float(np.mean(fn[stance].sum(axis=-1))) \
            if stance.any() else 0.0
    return out
