"""A single-leg test stand: the hip on a passive vertical slider carrying a share of the body.

Single-leg rigs of walking robots hang the hip on a vertical linear guide loaded with the
mass the leg carries in the robot, and run a treadmill under it. Here, in the plant only:

* :func:`stance_rig_leg` builds the plant's model with Pinocchio: a root prismatic joint
  along z (``rig_slider``) carrying the load mass, and the leg's model appended under it
  (``pinocchio.appendModel``). The leg's joints stay the actuated ones; the slider is
  passive. The controller's model stays the fixed-base leg: it never knows about the load;
* :class:`RigSlider` is the slider's world: in water the load's weight is reduced by its
  buoyancy (``buoyancy`` = the fraction of the load's weight buoyancy carries; 0 dry; the
  water model acts on the leg itself), and a compliant stop below the hip's nominal height
  stands for the other legs of the robot: when the leg is in swing the body rests on them
  instead of falling, and at touchdown the leg takes the load back from them (the impacts
  and load changes the controller does not model);
* the treadmill is the seabed moving under the hip at the walking speed
  (:class:`~uwrctl_pin.effects.contact.Seabed` ``velocity``).
"""

from __future__ import annotations

import math
import numbers

import numpy as np
import pinocchio as pin

from .._kernels import jit
from ..exceptions import ParameterError
from ..legs.leg import Leg, LinkMass
from ..plants.effect import EffectHost, Kinematics, PlantEffect

__all__ = ["SLIDER_JOINT", "stance_rig_leg", "RigSlider", "stop_support", "SLIDER_WIDTH"]

#: Name of the rig's passive vertical joint.
SLIDER_JOINT = "rig_slider"


def stance_rig_leg(leg: Leg, load_mass: float, travel: tuple[float, float] = (-1.0, 1.0),
                   name: str | None = None) -> Leg:
    """The plant's model: ``leg`` hanging from a vertical slider that carries ``load_mass``.

    Args:
        leg: The fixed-base leg (its frames, a foot frame included, are kept).
        load_mass: Mass of the body share on the slider [kg] (> 0).
        travel: Slider limits [m] (for the record; the stop is :class:`RigSlider`'s).
        name: Name of the plant leg (default ``<leg>-rig``).

    Returns:
        A Leg whose first joint is ``rig_slider`` (z up, at the leg's base origin) followed
        by the leg's joints in their order.
    """
    if not (isinstance(load_mass, numbers.Real) and math.isfinite(load_mass) and load_mass > 0):
        raise ParameterError(f"rig load mass must be > 0 kg, got {load_mass!r}")
    rig = pin.Model()
    rig.name = f"{leg.name}-rig"
    joint = rig.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), SLIDER_JOINT)
    # A point mass: only its mass enters a prismatic joint's dynamics (no rotation).
    rig.appendBodyToJoint(joint, pin.Inertia(float(load_mass), np.zeros(3), np.zeros((3, 3))),
                          pin.SE3.Identity())
    frame = rig.addBodyFrame("rig_body", joint, pin.SE3.Identity(), 0)
    # The leg's base (a robot's trunk and locked legs, welded to the universe of the
    # fixed-base model) is the body: the slider carries load_mass instead of it.
    base_free = leg.model.copy()
    base_free.inertias[0] = pin.Inertia.Zero()
    # The geometry models go through appendModel with the model, which renumbers their
    # parent joints and frames: the water reads the collision shapes per link (#22: a bare
    # appendModel dropped them and the leg walked dry in water).
    geometries = {}
    model = None
    for kind in ("collision_model", "visual_model"):
        geometry = getattr(leg, kind)
        if geometry is None:
            continue
        # The base's shapes (trunk, locked legs) go with its inertia: the load stands for
        # them, and its buoyancy is RigSlider's ``buoyancy``.
        geometry = geometry.copy()
        for base_shape in [o.name for o in geometry.geometryObjects if o.parentJoint == 0]:
            geometry.removeGeometryObject(base_shape)
        model, geometries[kind] = pin.appendModel(rig, base_free, pin.GeometryModel(),
                                                  geometry, frame, pin.SE3.Identity())
    if model is None:
        model = pin.appendModel(rig, base_free, frame, pin.SE3.Identity())
    model.gravity = leg.model.gravity
    return Leg(
        model=model,
        visual_model=geometries.get("visual_model"),
        joint_types=("prismatic", *leg.joint_types),
        lower=np.concatenate([[travel[0]], leg.lower]),
        upper=np.concatenate([[travel[1]], leg.upper]),
        velocity_limit=np.concatenate([[np.inf], leg.velocity_limit]),
        effort_limit=np.concatenate([[0.0], leg.effort_limit]),
        link_masses=(LinkMass("rig_body", float(load_mass)), *leg.link_masses),
        name=name or f"{leg.name}-rig",
        source=leg.source,
        package_dirs=leg.package_dirs,
        collision_model=geometries.get("collision_model"),
    )


#: The slider's row of :meth:`RigSlider.kernel_form`: its q and v index, the stop [m], its
#: stiffness [N/m] and damping [N s/m], the load's buoyancy [N].
SLIDER_WIDTH = 6


@jit
def stop_support(z, zdot, stop, stiffness, damping):  # pragma: no cover - numba
    """The stop's push [N] on the slider at height z [m] moving at zdot [m/s], never a pull.

    A spring-damper below ``stop``: ``max(0, k (stop - z) - c zdot)`` for z < stop, else 0.
    """
    if z < stop:
        push = stiffness * (stop - z) - damping * zdot
        if push > 0.0:
            return push
    return 0.0


class RigSlider(PlantEffect):
    """Forces on the rig's slider: the load's buoyancy and the stop of the other legs.

    Args:
        load_mass: The body share on the slider [kg].
        buoyancy: Fraction of the load's weight carried by buoyancy, in [0, 1) (0 dry).
        stop: Slider position of the support stop [m] (below the nominal 0).
        stop_stiffness: [N/m]; default ``W / 1 mm`` with W the load's weight in the fluid.
        stop_damping_ratio: Damping ratio of the stop with the load's mass.
    """

    name = "rig"
    kinematics = Kinematics.NONE

    def __init__(self, load_mass: float, buoyancy: float = 0.0, stop: float = -0.005,
                 stop_stiffness: float | None = None, stop_damping_ratio: float = 1.0):
        if not 0.0 <= buoyancy < 1.0:
            raise ParameterError(f"rig buoyancy must lie in [0, 1), got {buoyancy!r}")
        if not math.isfinite(stop):
            raise ParameterError(f"rig stop must be finite, got {stop!r}")
        self.load_mass = float(load_mass)
        self.buoyancy = float(buoyancy)
        self.stop = float(stop)
        self.stop_stiffness = stop_stiffness
        self.stop_damping_ratio = float(stop_damping_ratio)
        self._force = np.zeros(0)
        self._support = np.zeros(1)  # the logged push, in an array a compiled engine writes
        self._index = self._q_index = 0

    def attach(self, leg: EffectHost) -> None:
        """Find the slider and size the stop from the load's weight in the fluid."""
        if SLIDER_JOINT not in leg.joint_names:
            raise ParameterError(f"plant '{leg.name}' has no joint '{SLIDER_JOINT}' (build it "
                                 f"with stance_rig_leg)")
        model = leg.model
        slider = model.joints[model.getJointId(SLIDER_JOINT)]
        self._index, self._q_index = slider.idx_v, slider.idx_q
        self._force = np.zeros(model.nv)
        g = float(np.linalg.norm(model.gravity.linear))
        self.weight = (1.0 - self.buoyancy) * self.load_mass * g
        if self.stop_stiffness is None:
            self.stop_stiffness = max(self.weight, 1e-3) / 1e-3
        self._damping = 2.0 * self.stop_damping_ratio * math.sqrt(
            self.stop_stiffness * self.load_mass)
        self._lift = self.buoyancy * self.load_mass * g

    def generalized_force(self, t, q, v, model, data):
        """Buoyancy of the load plus the stop's push (never a pull)."""
        i = self._index
        support = stop_support(float(q[self._q_index]), float(v[i]), self.stop,
                               float(self.stop_stiffness or 0.0), self._damping)
        self._support[0] = support
        self._force[i] = self._lift + support
        return self._force

    def kernel_form(self) -> dict[str, np.ndarray] | None:
        """The slider's arrays for a compiled engine, or None.

        ``{"slider": (SLIDER_WIDTH,) its indices, stop and load buoyancy, "state": (1,) the
        live logged push}``. None before :meth:`attach` or for a subclass overriding any of
        the effect's methods.
        """
        cls = type(self)
        if not self._force.size or any(getattr(cls, name) is not getattr(RigSlider, name)
                                       for name in ("attach", "reset", "generalized_force",
                                                    "added_inertia", "advance", "signals")):
            return None
        return {"slider": np.array([self._q_index, self._index, self.stop,
                                    float(self.stop_stiffness or 0.0), self._damping,
                                    self._lift],
                                   dtype=float),
                "state": self._support}

    def signals(self) -> dict[str, np.ndarray]:
        """Force of the stop (the other legs) on the body [N]."""
        return {"support_force": np.array(self._support[0])}

    def describe(self) -> dict:
        """Load, buoyancy and stop."""
        return {"effect": self.name, "load_mass": self.load_mass, "buoyancy": self.buoyancy,
                "stop": self.stop, "stop_stiffness": self.stop_stiffness}
