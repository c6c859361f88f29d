"""Model mismatch: a leg whose link inertias differ from the nominal ones.

The controller keeps the nominal leg; the plant integrates a perturbed copy. Each moving
body's spatial inertia (mass m, centre of mass c, rotational inertia I_c about c) is
changed by relative errors, and the result must still be a physical rigid body: m > 0 and
the principal moments positive and satisfying the triangle inequalities
(I_1 + I_2 >= I_3 and permutations), which is the pseudo-inertia being positive
semidefinite for a body with a mass distribution.

A payload at the foot is a point mass added to the last moving link at its distal end.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ..exceptions import ParameterError, UnphysicalInertiaError
from .leg import Leg

__all__ = ["InertiaPerturbation", "UnphysicalInertiaError", "perturbed_leg",
           "perturbed_inertias", "moving_links",
           "is_physical_inertia", "foot_point"]


class InertiaPerturbation(dict):
    """Per-body relative errors: ``{body: {"mass": dm, "com": dc [m] (3,), "inertia": dI}}``.

    ``mass`` and ``inertia`` are relative (0.2 = +20 %); ``inertia`` is one factor for the
    whole rotational inertia or three for its principal moments; ``com`` is an absolute
    shift of the centre of mass in the body frame [m].
    """


def is_physical_inertia(mass: float, inertia: np.ndarray, tolerance: float = 1e-12) -> bool:
    """Whether (m, I_c) is a rigid body.

    m > 0, and I_c symmetric with principal moments > 0 obeying the triangle inequalities.
    """
    inertia = np.asarray(inertia, dtype=float)
    if not (math.isfinite(mass) and mass > 0 and bool(np.isfinite(inertia).all())):
        return False
    # np.allclose(I, I.T, atol=1e-12), written out: a sweep checks every run's links
    if not bool((np.abs(inertia - inertia.T) <= 1e-12 + 1e-5 * np.abs(inertia.T)).all()):
        return False
    moments = np.linalg.eigvalsh(inertia)
    a, b, c = (float(m) for m in moments)
    if a <= 0 or b <= 0 or c <= 0:
        return False
    scale = tolerance * max(1.0, a, b, c)
    return bool(a + b >= c - scale and a + c >= b - scale and b + c >= a - scale)


def foot_point(leg: Leg) -> tuple[int, np.ndarray]:
    """The foot: (joint index, point [m] in that joint's frame).

    The distal end of the last moving link, taken as twice its centre of mass (a uniform
    link hinged at its joint).
    """
    joint = leg.model.njoints - 1
    return joint, 2.0 * np.array(leg.model.inertias[joint].lever)


def moving_links(leg: Leg) -> list[str]:
    """Names of the links that move with some joint of the leg (the perturbable bodies)."""
    import pinocchio as pin

    return [frame.name for frame in leg.model.frames
            if frame.type == pin.FrameType.BODY and frame.parentJoint > 0]


def perturbed_inertias(leg: Leg, errors: Mapping[str, Mapping[str, object]],
                       payload: float = 0.0, payload_point: np.ndarray | None = None
                       ) -> dict[int, pin.Inertia]:
    """The changed inertias of :func:`perturbed_leg` by joint index, its model untouched.

    The same arguments, checks and errors as :func:`perturbed_leg` (which applies them to
    a copy of the model); a sweep checks each draw with it before the run builds the leg.
    """
    model = leg.model
    bodies = {model.frames[i].name: model.frames[i].parentJoint
              for i in range(len(model.frames))
              if model.frames[i].type == pin.FrameType.BODY and model.frames[i].parentJoint > 0}
    unknown = sorted(set(errors) - set(bodies) - {"*"})
    if unknown:
        raise ParameterError(f"leg '{leg.name}' has no link(s) {', '.join(unknown)}; "
                             f"its moving links: {', '.join(bodies)}")
    touched: dict[int, Mapping[str, object]] = {}
    inertias: dict[int, pin.Inertia] = {}
    for body, joint in bodies.items():
        spec = errors.get(body, errors.get("*"))
        if spec is not None:
            touched[joint] = {**errors.get("*", {}), **spec} if body in errors else spec
    for joint, spec in touched.items():
        bad = sorted(set(spec) - {"mass", "com", "inertia"})
        if bad:
            raise ParameterError(f"unknown perturbation key(s) {', '.join(bad)}; "
                                 f"valid: mass, com, inertia")
        body = next(b for b, j in bodies.items() if j == joint)
        nominal = model.inertias[joint]
        mass = nominal.mass * (1.0 + float(spec.get("mass", 0.0)))  # type: ignore[arg-type]
        com = nominal.lever + np.asarray(spec.get("com", np.zeros(3)), dtype=float)
        factor = np.asarray(spec.get("inertia", 0.0), dtype=float)
        inertia = np.array(nominal.inertia)
        if factor.ndim == 0:
            inertia = inertia * (1.0 + float(factor))
        elif factor.shape == (3,):
            moments, axes = np.linalg.eigh(inertia)
            inertia = axes @ np.diag(moments * (1.0 + factor)) @ axes.T
        else:
            raise ParameterError(f"inertia error of link '{body}' must be one number or three, "
                                 f"got shape {factor.shape}")
        if not is_physical_inertia(mass, inertia):
            raise UnphysicalInertiaError(
                f"perturbed link '{body}' is not a physical rigid body (mass {mass:.4g} kg, "
                f"principal moments {np.linalg.eigvalsh(inertia).round(6).tolist()} kg m^2)")
        inertias[joint] = pin.Inertia(mass, com, inertia)
    if payload:
        joint, point = foot_point(leg)
        point = point if payload_point is None else np.asarray(payload_point, dtype=float)
        total = inertias.get(joint, model.inertias[joint]) + pin.Inertia(
            float(payload), point, np.zeros((3, 3)))
        if not is_physical_inertia(total.mass, np.array(total.inertia)):
            raise UnphysicalInertiaError(
                f"a payload of {payload:g} kg leaves link '{model.names[joint]}' unphysical "
                f"(mass {total.mass:.4g} kg)")
        inertias[joint] = total
    return inertias


def perturbed_leg(leg: Leg, errors: Mapping[str, Mapping[str, object]],
                  name: str | None = None, payload: float = 0.0,
                  payload_point: np.ndarray | None = None) -> Leg:
    """A copy of ``leg`` with each named body's inertia changed by relative errors.

    Args:
        leg: The nominal leg (unchanged).
        errors: Body (link) name -> ``{"mass": dm, "com": (dx, dy, dz), "inertia": dI}``;
            missing entries mean no change. ``"*"`` applies to every moving body.
        name: Name of the perturbed leg (default ``"<leg>-perturbed"``).
        payload: Point mass [kg] carried at the foot (added to the last link; a negative
            value removes mass and must leave the link physical).
        payload_point: Where on the last link [m, in its joint frame]; default
            :func:`foot_point`.

    Returns:
        A new Leg with its own copy of the Pinocchio model.

    Raises:
        ParameterError: An unknown body (the leg's bodies are listed), an unknown key, or
            a perturbation that makes a body unphysical (named; an
            :class:`UnphysicalInertiaError`).
    """
    model = leg.model.copy()
    for joint, inertia in perturbed_inertias(leg, errors, payload, payload_point).items():
        model.inertias[joint] = inertia
    return leg.with_model(model, name=name or f"{leg.name}-perturbed")
