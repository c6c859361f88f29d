"""The walking sections of a scenario: ``[gait]``, ``[contact]``, ``[rig]``.

* ``[gait]`` replaces the joint reference by the IK of a foot path
  (:class:`~uwrctl_pin.walking.GaitReference`): ``step`` [m], ``height`` [m], ``period`` [s],
  ``duty``, ``phase``, ``speed`` [m/s] (instead of ``step``: ``step = speed duty period``),
  ``foot`` (a frame; default the leg's tip), ``center`` (mid-stance foot point in the hip
  frame [m]; default the leg's own stance, :func:`~uwrctl_pin.walking.stance.default_stance`:
  the foot below the hip at a reachable fraction of the leg's length, within its joint
  limits), ``direction`` (walking direction, default x, or the horizontal of a planar
  leg's plane), ``nodes`` (IK grid per period). It adds the foot frame to the plant when the
  foot is the tip.
* ``[contact]`` adds the seabed contact (:class:`~uwrctl_pin.effects.contact.SeabedContact`)
  at the foot: ``seabed`` (height [m] in the plant's world frame; default the gait's
  stance height), ``stiffness`` [N/m^e], ``damping`` [s/m], ``exponent``, ``mu``,
  ``friction`` (``anchor``, the default: an anchored spring-damper, a stance foot inside its
  cone sticks; ``regularised``: Coulomb regularised by ``slip_velocity`` [m/s], the law
  before 0.2), ``penetration`` [m] and ``damping_ratio`` (the sizing from the load when
  stiffness/damping are not given; the penetration is also where the anchor's stiffness
  linearises the normal law), ``feet`` (contact frames; default the gait's foot).
* ``[rig]`` hangs the leg on the stance rig (:mod:`uwrctl_pin.effects.rig`): ``load_mass``
  [kg] (the body share on the slider) or ``body_mass`` [kg] with ``share``, default the
  share the leg's joints hold with a quarter of their effort limits at its stance
  (:func:`~uwrctl_pin.walking.stance.stance_load`, at most twice the leg's mass); ``buoyancy``
  (fraction of the load's weight buoyancy carries, 0 dry); ``stop`` [m] (where the other
  legs catch the body; default 0.5 % of the stance depth below the hip's height);
  ``treadmill`` (the seabed moves under the hip at the gait's speed).

Parsing and wiring only: the physics is in ``gait/`` and ``sim/``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from typing import Any, cast, overload

import numpy as np

from ...effects.contact import (
    ContactModel,
    Friction,
    Seabed,
    SeabedContact,
    contact_sized_for_load,
    friction_of,
)
from ...effects.rig import RigSlider, stance_rig_leg
from ...exceptions import ParameterError, ScenarioError, WorkspaceError
from ...legs.leg import Leg
from ...limits import MAX_GAIT_NODES
from ...sim.references import Reference
from ...sim.result import SimulationResult
from ...walking import (
    GaitParameters,
    GaitReference,
    StepGait,
    leg_with_foot,
)
from ...walking.metrics import contact_metrics, foot_tracking_metrics
from ...walking.stance import Stance, default_stance, leg_length, stance_load, walking_direction
from ..tables import check_keys
from ..world import WorldSpec

__all__ = ["GaitSpec", "ContactSpec", "RigSpec", "parse_gait", "parse_contact", "parse_rig"]


def _check_keys(table: dict, section: str, allowed: set[str], source: str) -> None:
    check_keys(table, allowed, section, source)


@overload
def _float(table: dict, key: str, section: str, default: float) -> float: ...


@overload
def _float(table: dict, key: str, section: str, default: None = None) -> float | None: ...


def _float(table: dict, key: str, section: str, default: float | None = None) -> float | None:
    value = table.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value):
        raise ScenarioError(f"scenario key '{section}.{key}' must be a finite number, "
                            f"got {value!r}")
    return float(value)


def _vector3(table: dict, key: str, section: str) -> tuple[float, ...] | None:
    value = table.get(key)
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 3
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)):
        raise ScenarioError(f"scenario key '{section}.{key}' must be 3 numbers, got {value!r}")
    return tuple(float(x) for x in value)


# ---------------------------------------------------------------------- [gait]
def _leg_key(leg: Leg) -> tuple:
    """What a gait's reference depends on: the leg's name, joints, file, kinematics, "up".

    A leg and its copy with the foot frame added (or with other inertias, or a gravity of
    another size) give the same key: the IK reference is the same.
    """
    model = leg.model
    placements = tuple(float(x) for j in range(1, model.njoints)
                       for x in (*model.jointPlacements[j].translation,
                                 *model.jointPlacements[j].rotation.ravel()))
    g = np.asarray(leg.gravity, dtype=float)
    up = tuple(np.round(-g / max(float(np.linalg.norm(g)), 1e-12), 12))
    return (leg.name, leg.joint_names, str(leg.source), placements, up)


#: Gait references already built, by (GaitSpec, leg key): a bounded cache of this module
#: (a section is frozen and carries none), so a sweep of many gaits does not grow it.
_REFERENCES: OrderedDict[tuple, GaitReference] = OrderedDict()
_MAX_REFERENCES = 32


@dataclasses.dataclass(frozen=True)
class GaitSpec(WorldSpec):
    """``[gait]``: the foot path whose IK replaces the joint reference.

    Attributes:
        parameters: Step, height, period, duty, phase (and speed) of the foot path.
        foot: The foot frame (None: the leg's tip).
        center: Mid-stance foot point in the hip frame [m]; None: the leg's own stance.
        direction: Walking direction in the hip frame; None: x (or a planar leg's plane).
        nodes: IK grid points per period.
        speed_given: Whether the TOML gave ``speed`` (rather than ``step``).
    """

    parameters: GaitParameters
    foot: str | None = None
    center: tuple[float, ...] | None = None
    direction: tuple[float, ...] | None = None
    nodes: int = 400
    speed_given: bool = False
    section = "gait"

    def gait_reference(self, leg: Leg) -> GaitReference:
        """The GaitReference of this gait on ``leg`` (built once per leg and gait)."""
        key = (self, _leg_key(leg))
        if key in _REFERENCES:
            _REFERENCES.move_to_end(key)
        else:
            center: tuple[float, ...] | np.ndarray | None = self.center
            q_guess = None
            if center is None:
                # The leg's own stance (#22: the middle of the joint ranges put a quadruped's
                # thigh at 1.9 rad); a leg without one is refused here, before any run.
                stance = default_stance(leg, self.foot, self.direction)
                center, q_guess = stance.center, stance.posture
            up = -leg.gravity / max(np.linalg.norm(leg.gravity), 1e-12)
            direction = self.direction or tuple(walking_direction(leg, self.foot))
            path = StepGait(self.parameters, center=center, direction=direction, up=up)
            try:
                built = GaitReference(leg, path, foot=self.foot, nodes=self.nodes,
                                      q_guess=q_guess)
            except WorkspaceError as exc:
                if self.center is not None:
                    raise
                raise WorkspaceError(
                    f"{exc} (the gait's default centre is leg '{leg.name}''s stance, the foot "
                    f"{np.round(center, 4).tolist()} m below its hip; give a smaller step or "
                    f"height, or center = [x, y, z] in the hip frame)") from None
            _REFERENCES[key] = built
            while len(_REFERENCES) > _MAX_REFERENCES:
                _REFERENCES.popitem(last=False)
        return _REFERENCES[key]

    def stance(self, leg: Leg) -> Stance:
        """The leg's mid-stance posture under this gait (the default stance or the centre's)."""
        ref = self.gait_reference(leg)
        path = self._step_gait(ref)
        # Mid-stance: half the duty after touchdown (cycle phase 0).
        t_mid = (0.5 * path.parameters.duty - path.parameters.phase) * ref.period
        q = ref.evaluate(float(np.mod(t_mid, ref.period)))[0]
        depth = float(-(path.center @ path.up))
        length = leg_length(leg, self.foot)
        return Stance(posture=q, center=np.asarray(path.center, float), foot=ref.foot,
                      length=length, depth=depth, fraction=depth / length,
                      conditioning=ref.ik.conditioning(q))

    def stance_height(self, leg: Leg) -> float:
        """Height [m] of the stance stroke in the leg's base frame (the seabed's)."""
        ref = self.gait_reference(leg)
        path = self._step_gait(ref)
        return float((path.center + ref.origin) @ path.up)

    def treadmill_velocity(self, leg: Leg) -> np.ndarray:
        """Seabed velocity under a fixed hip walking at the gait's speed [m/s]."""
        ref = self.gait_reference(leg)
        return -self.parameters.speed * self._step_gait(ref).direction

    @staticmethod
    def _step_gait(ref: GaitReference) -> StepGait:
        # gait_reference builds every reference of this spec on a StepGait.
        return cast(StepGait, ref.path)

    def plant_leg(self, leg: Leg) -> tuple[Leg, list[str] | None, dict[str, Any]] | None:
        """The plant with the foot frame (added when the foot is the tip)."""
        self.gait_reference(leg)
        with_foot, _ = leg_with_foot(leg, self.foot)
        return None if with_foot is leg else (with_foot, None, {})

    def reference(self, leg: Leg, reference: Reference) -> GaitReference:
        """The IK joint reference of the foot path."""
        return self.gait_reference(leg)

    def metrics(self, result: SimulationResult) -> dict[str, Any]:
        """Foot tracking in stance and swing, and the contact indexes when logged.

        Also stores the foot path in ``result.extras``: ``foot_position`` and
        ``foot_desired`` (N, 3) [m] in the hip frame, ``foot_stance`` (N,) (1 in stance).
        """
        if result.leg is None or result.q.shape[0] == 0:
            return {}
        ref = self.gait_reference(result.leg)  # the run's (the controller's) leg
        stance = np.asarray(ref.in_stance(result.t), dtype=bool)
        foot, desired = ref.foot_points(result.q), ref.desired_foot(result.t)
        # Logged with the run (trajectory.npz, figures, replay): the foot in the hip frame.
        result.extras.update(foot_position=foot, foot_desired=desired,
                             foot_stance=stance.astype(float))
        out: dict[str, Any] = foot_tracking_metrics(foot, desired, stance)
        extras = result.extras
        if "contact_force" in extras:
            out.update(contact_metrics(
                extras["contact_force"], extras["contact_normal_force"],
                extras["contact_penetration"], extras["contact_slip"], stance,
                normal=self._step_gait(ref).up))
        out["walking_speed"] = self.parameters.speed
        out["gait_cycles"] = float(result.t[-1] + result.dt - result.t[0]) / ref.period
        return out

    def to_table(self) -> dict[str, Any]:
        """The ``[gait]`` table."""
        par = self.parameters
        table: dict[str, Any] = {"step": par.step, "height": par.height, "period": par.period,
                                 "duty": par.duty, "phase": par.phase, "nodes": self.nodes}
        if self.foot is not None:
            table["foot"] = self.foot
        if self.center is not None:
            table["center"] = list(self.center)
        if self.direction is not None:
            table["direction"] = list(self.direction)
        return table


def parse_gait(table: dict[str, Any], source: str) -> GaitSpec:
    """Parse ``[gait]`` (module docstring); a bad value is a ScenarioError naming it."""
    _check_keys(table, "gait", {"step", "height", "period", "duty", "phase", "speed", "foot",
                                "center", "direction", "nodes"}, source)
    period = _float(table, "period", "gait", 1.0)
    duty = _float(table, "duty", "gait", 0.6)
    step, speed = _float(table, "step", "gait"), _float(table, "speed", "gait")
    try:
        if speed is not None:
            from_speed = GaitParameters.from_speed(speed, period=period, duty=duty)
            if step is not None and abs(step - from_speed.step) > 1e-9 * max(1.0, step):
                raise ScenarioError(
                    f"{source}: [gait] step = {step} m and speed = {speed} m/s disagree: "
                    f"step = speed x duty x period = {from_speed.step:.6g} m; give one")
            step = from_speed.step
        parameters = GaitParameters(
            step=0.1 if step is None else step, height=_float(table, "height", "gait", 0.05),
            period=period, duty=duty, phase=_float(table, "phase", "gait", 0.0))
    except ParameterError as exc:
        raise type(exc)(f"{source}: [gait] {exc}") from None
    foot = table.get("foot")
    if foot is not None and not isinstance(foot, str):
        raise ScenarioError(f"scenario key 'gait.foot' must be a frame name, got {foot!r}")
    nodes = table.get("nodes", 400)
    if isinstance(nodes, bool) or not isinstance(nodes, int) or not 8 <= nodes <= MAX_GAIT_NODES:
        raise ScenarioError(f"scenario key 'gait.nodes' must be an integer in 8 .. "
                            f"{MAX_GAIT_NODES} (an IK solve each, before the run), got {nodes!r}")
    return GaitSpec(parameters, foot=foot, center=_vector3(table, "center", "gait"),
                    direction=_vector3(table, "direction", "gait"), nodes=nodes,
                    speed_given=speed is not None)


# ---------------------------------------------------------------------- [contact]
@dataclasses.dataclass(frozen=True)
class ContactSpec(WorldSpec):
    """``[contact]``: the seabed contact at the foot (or the named contact frames).

    ``gait`` and ``rig`` are the scenario's other sections, seen through :meth:`bind`.
    """

    seabed: float | None = None
    stiffness: float | None = None
    damping: float | None = None
    exponent: float = 1.5
    mu: float = 0.5
    slip_velocity: float = 0.05
    penetration: float = 1e-3
    damping_ratio: float = 0.2
    feet: tuple[str, ...] | None = None
    friction: str = str(Friction.ANCHOR)
    gait: GaitSpec | None = dataclasses.field(default=None, compare=False, repr=False)
    rig: RigSpec | None = dataclasses.field(default=None, compare=False, repr=False)
    section = "contact"

    def bind(self, world: dict[str, WorldSpec]) -> ContactSpec:
        """This contact reading the gait (foot, stance height, speed) and the rig (load)."""
        # Sections are registered by name: "gait" parses to a GaitSpec, "rig" to a RigSpec.
        return dataclasses.replace(self, gait=cast("GaitSpec | None", world.get("gait")),
                                   rig=cast("RigSpec | None", world.get("rig")))

    def plant_leg(self, leg: Leg) -> tuple[Leg, list[str] | None, dict[str, Any]] | None:
        """Add the foot frame when no gait does."""
        if self.gait is None and self.feet is None:
            with_foot, _ = leg_with_foot(leg)
            return None if with_foot is leg else (with_foot, None, {})
        return None

    def load(self, leg: Leg) -> float:
        """The weight [N] the contact carries at rest: the rig's load plus the leg's."""
        g = float(np.linalg.norm(leg.gravity))
        load = leg.total_mass * g
        if self.rig is not None:
            load += self.rig.load_weight(g, leg)
        return load

    def effects(self, leg: Leg, nominal: Leg | None = None) -> list:
        """The SeabedContact on the plant's foot frames (sized from the nominal leg)."""
        nominal = nominal or leg
        if self.feet is not None:
            feet = list(self.feet)
        elif self.gait is not None:
            feet = [self.gait.gait_reference(nominal).foot]
        else:
            feet = [leg_with_foot(nominal)[1]]
        height = self.seabed
        if height is None:
            if self.gait is None:
                raise ScenarioError("[contact] needs 'seabed' (the seabed height [m]) when "
                                    "the scenario has no [gait]")
            height = self.gait.stance_height(nominal)
        velocity = np.zeros(3)
        if self.rig is not None and self.rig.treadmill and self.gait is not None:
            velocity = self.gait.treadmill_velocity(nominal)
        up = -leg.gravity / max(np.linalg.norm(leg.gravity), 1e-12)
        try:
            sized = contact_sized_for_load(
                self.load(nominal), self.penetration, self.exponent, self.damping_ratio,
                gravity=float(np.linalg.norm(leg.gravity)), mu=self.mu,
                slip_velocity=self.slip_velocity)
            model = ContactModel(
                stiffness=sized.stiffness if self.stiffness is None else self.stiffness,
                damping=sized.damping if self.damping is None else self.damping,
                exponent=self.exponent, mu=self.mu, slip_velocity=self.slip_velocity,
                friction=friction_of(self.friction), nominal_penetration=self.penetration)
            seabed = Seabed(height=float(height), normal=tuple(up), velocity=cast(
                "tuple[float, float, float]", tuple(velocity)))
        except ParameterError as exc:
            raise ScenarioError(f"[contact]: {exc}") from None
        return [SeabedContact(feet, seabed, model)]

    def to_table(self) -> dict[str, Any]:
        """The ``[contact]`` table."""
        table = {"seabed": self.seabed, "stiffness": self.stiffness, "damping": self.damping,
                 "exponent": self.exponent, "mu": self.mu, "slip_velocity": self.slip_velocity,
                 "penetration": self.penetration, "damping_ratio": self.damping_ratio,
                 "feet": None if self.feet is None else list(self.feet),
                 "friction": self.friction}
        return {k: v for k, v in table.items() if v is not None}


def parse_contact(table: dict[str, Any], source: str) -> ContactSpec:
    """Parse ``[contact]`` (module docstring)."""
    _check_keys(table, "contact", {"seabed", "stiffness", "damping", "exponent", "mu",
                                   "slip_velocity", "penetration", "damping_ratio", "feet",
                                   "friction"},
                source)
    friction = table.get("friction", str(Friction.ANCHOR))
    try:
        friction = str(friction_of(friction))
    except ParameterError:
        raise ScenarioError(f"scenario key 'contact.friction' must be one of "
                            f"{', '.join(Friction)}, got {friction!r}") from None
    feet = table.get("feet")
    if feet is not None and not (isinstance(feet, list) and feet
                                 and all(isinstance(f, str) for f in feet)):
        raise ScenarioError(f"scenario key 'contact.feet' must be a list of frame names, "
                            f"got {feet!r}")
    # Any: the numbers go to ContactSpec by keyword once the defaults fill the Nones.
    values: dict[str, Any] = {key: _float(table, key, "contact") for key in
              ("seabed", "stiffness", "damping", "exponent", "mu", "slip_velocity",
               "penetration", "damping_ratio")}
    for key in ("stiffness", "exponent", "slip_velocity", "penetration"):
        if values[key] is not None and values[key] <= 0:
            raise ScenarioError(f"scenario key 'contact.{key}' must be > 0, got {values[key]}")
    for key in ("damping", "mu", "damping_ratio"):
        if values[key] is not None and values[key] < 0:
            raise ScenarioError(f"scenario key 'contact.{key}' must be >= 0, "
                                f"got {values[key]}")
    defaults = {"exponent": 1.5, "mu": 0.5, "slip_velocity": 0.05, "penetration": 1e-3,
                "damping_ratio": 0.2}
    for key, value in defaults.items():
        if values[key] is None:
            values[key] = value
    return ContactSpec(feet=None if feet is None else tuple(feet), friction=friction, **values)


# ---------------------------------------------------------------------- [rig]
#: The default stop below the hip's height, as a fraction of the stance depth: the other
#: legs catch a body that barely drops (a deeper drop is an impact the controller does not
#: model: 1.5 % lost anymal's knee envelope in 2.8 s, 0.5 % keeps it).
STOP_FRACTION = 0.005


@dataclasses.dataclass(frozen=True)
class RigSpec(WorldSpec):
    """``[rig]``: the passive vertical slider with the body share, and the treadmill.

    ``load_mass`` and ``stop`` None: derived from the leg's stance (module docstring).
    ``gait``: the scenario's gait, seen through :meth:`bind`.
    """

    load_mass: float | None = None
    buoyancy: float = 0.0
    stop: float | None = None
    treadmill: bool = True
    gait: GaitSpec | None = dataclasses.field(default=None, compare=False, repr=False)
    section = "rig"

    def bind(self, world: dict[str, WorldSpec]) -> RigSpec:
        """This rig reading the gait (its stance gives the default load and stop)."""
        return dataclasses.replace(self, gait=cast("GaitSpec | None", world.get("gait")))

    def resolved(self, leg: Leg) -> tuple[float, float]:
        """(load [kg], stop [m]) on ``leg``: the given ones, else from the leg's stance.

        Raises:
            WorkspaceError: The leg has no stance, or its joints cannot carry a load there
                (named by :func:`~uwrctl_pin.walking.stance.stance_load`).
        """
        if self.load_mass is not None and self.stop is not None:
            return self.load_mass, self.stop
        stance = self.gait.stance(leg) if self.gait is not None else default_stance(leg)
        load = self.load_mass
        if load is None:
            load = stance_load(leg, stance)
            if not load > 0:
                raise WorkspaceError(
                    f"leg '{leg.name}' cannot carry a body share on the rig: a quarter of "
                    f"its effort limits holds only its own weight at its stance; give "
                    f"[rig] load_mass")
        stop = self.stop if self.stop is not None else -STOP_FRACTION * stance.depth
        return float(load), float(stop)

    def load_weight(self, g: float, leg: Leg | None = None) -> float:
        """The load's weight in the fluid [N] (``leg``: to derive a default load)."""
        load = self.load_mass
        if load is None:
            if leg is None:
                raise ScenarioError("[rig] load_mass is derived from the leg: give the leg")
            load = self.resolved(leg)[0]
        return (1.0 - self.buoyancy) * load * g

    def plant_leg(self, leg: Leg) -> tuple[Leg, list[str] | None, dict[str, Any]] | None:
        """The leg on the slider; the leg's joints stay the actuated ones."""
        load, _ = self.resolved(leg)
        return (stance_rig_leg(leg, load), list(leg.joint_names),
                {"q_passive": [0.0], "v_passive": [0.0]})

    def effects(self, leg: Leg, nominal: Leg | None = None) -> list:
        """The slider's buoyancy and stop (derived from the nominal leg)."""
        load, stop = self.resolved(nominal or leg)
        return [RigSlider(load, buoyancy=self.buoyancy, stop=stop)]

    def to_table(self) -> dict[str, Any]:
        """The ``[rig]`` table (a derived load or stop is left out: it is derived again)."""
        table = {"load_mass": self.load_mass, "buoyancy": self.buoyancy, "stop": self.stop,
                 "treadmill": self.treadmill}
        return {k: v for k, v in table.items() if v is not None}


def parse_rig(table: dict[str, Any], source: str) -> RigSpec:
    """Parse ``[rig]`` (module docstring)."""
    _check_keys(table, "rig", {"load_mass", "body_mass", "share", "buoyancy", "stop",
                               "treadmill"}, source)
    load = _float(table, "load_mass", "rig")
    body, share = _float(table, "body_mass", "rig"), _float(table, "share", "rig")
    if load is None and body is None and share is not None:
        raise ScenarioError("[rig] 'share' needs 'body_mass' [kg]")
    if load is None and body is not None:
        share = 1.0 / 3.0 if share is None else share
        if not 0 < share <= 1:
            raise ScenarioError(f"scenario key 'rig.share' must lie in (0, 1], got {share}")
        load = body * share
    elif load is not None and (body is not None or share is not None):
        raise ScenarioError("[rig]: give 'load_mass', or 'body_mass' with 'share', not both")
    if load is not None and not load > 0:
        raise ScenarioError(f"scenario key 'rig.load_mass' must be > 0 kg, got {load}")
    buoyancy = _float(table, "buoyancy", "rig", 0.0)
    if not 0 <= buoyancy < 1:
        raise ScenarioError(f"scenario key 'rig.buoyancy' must lie in [0, 1), got {buoyancy}")
    treadmill = table.get("treadmill", True)
    if not isinstance(treadmill, bool):
        raise ScenarioError(f"scenario key 'rig.treadmill' must be true or false, "
                            f"got {treadmill!r}")
    return RigSpec(load, buoyancy=buoyancy, stop=_float(table, "stop", "rig"),
                   treadmill=treadmill)


# Registration order matters: the gait adds the foot frame before the rig wraps the leg.
