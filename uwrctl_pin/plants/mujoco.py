"""A second, independent plant: MuJoCo stepping the leg's own URDF.

:class:`MujocoPlant` implements the :class:`~uwrctl_pin.plants.base.Plant` contract with
MuJoCo. The model is MuJoCo's own reading of the leg's URDF (``mujoco.MjSpec``), not a copy
of Pinocchio's model, so a cross-check between the two plants tests the URDF import, the
rigid-body algorithms and the integrators of two engines written independently
(``docs/plants.md``). Set in code through the spec:

* compiler: inertias from the URDF's ``<inertial>`` only (``inertiafromgeom = false``), every
  visual and collision element stripped before parsing (the dynamics need only inertias, and
  MuJoCo cannot read every mesh format a URDF names);
* the joints the Leg locked are removed, their child bodies welded at the Leg's locked
  values (read from the reduced Pinocchio model, where each locked joint is a fixed frame);
* gravity of the Leg, joints mapped by name to the Leg's order, torque through
  ``qfrc_applied`` (passive joints get none);
* joint damping, Coulomb friction (MuJoCo's ``frictionloss``) and armature copied from the
  Leg's Pinocchio model (``model.damping``, ``model.friction``, ``model.armature``, which
  Pinocchio's URDF parser fills), so both plants see the same joints. Pinocchio's ABA honours
  ``model.armature`` but not ``model.damping``: the Pinocchio plant applies damping and
  friction itself (:mod:`~uwrctl_pin.plants.joint_dissipation`); with MuJoCo's RK4 a damping
  too stiff for the step goes to the same backward-Euler step;
* joint limits off by default (the Pinocchio plant has none), MuJoCo's automatic reset on
  a bad state off (a divergence is reported, not hidden);
* optional seabed plane and a foot sphere, with MuJoCo's own soft contact
  (:class:`FootContact`); the contact force is logged in :meth:`MujocoPlant.signals`;
* the integrator (``rk4`` for cross-checks, MuJoCo's default ``euler`` or ``implicitfast``
  for contact runs) and the number of MuJoCo steps per control period.

Effects (:class:`~uwrctl_pin.plants.effect.PlantEffect`: water, damping) are evaluated with
Pinocchio's kinematics at MuJoCo's state inside MuJoCo's passive-force callback, so they act
at every RK4 stage exactly as on the Pinocchio plant. An effect that adds inertia (water's
added mass) is refused: MuJoCo offers no joint-space inertia term, and a lagged force from a
finite-differenced acceleration is the known source of oscillation the water model avoids.
"""

from __future__ import annotations

import contextlib
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any  # MuJoCo ships no type stubs: its specs, models, data are Any

import numpy as np
import pinocchio as pin
from lxml import etree
from numpy.typing import ArrayLike

from ..exceptions import (
    JointSelectionError,
    ParameterError,
    SimulationError,
    URDFError,
)
from ..extras import Extra, require
from ..legs.leg import Leg
from .base import LegPlant
from .effect import PlantEffect, compute_kinematics, kinematics_needed
from .joint_dissipation import JointDissipation
from .mujoco_bridge import (  # CALLBACK_LOCK: re-exported, the name plants used
    CALLBACK_LOCK,
    passive_callback,
    refuse_added_inertia,
    routed_warnings,
)

__all__ = [
    "MujocoPlant",
    "FootContact",
    "INTEGRATORS",
    "Integrator",
    "require_mujoco",
    "mujoco_spec",
    "mujoco_spec_from_model",
    "MODEL_SOURCES",
    "CALLBACK_LOCK",
    "urdf_without_geometry",
]

#: Where :class:`MujocoPlant` takes its model from: the URDF (MuJoCo's own reading, the
#: default when the URDF has every joint of the leg), or the leg's Pinocchio model.
MODEL_SOURCES = ("auto", "urdf", "pinocchio")

#: Integrator names accepted by :class:`MujocoPlant` -> ``mujoco.mjtIntegrator`` member.
class Integrator(StrEnum):
    """MuJoCo's integrators, by the names the scenario's ``[plant] integrator`` takes."""

    RK4 = "rk4"
    EULER = "euler"
    IMPLICIT = "implicit"
    IMPLICITFAST = "implicitfast"


INTEGRATORS: dict[str, str] = {
    Integrator.RK4: "mjINT_RK4",
    Integrator.EULER: "mjINT_EULER",
    Integrator.IMPLICIT: "mjINT_IMPLICIT",
    Integrator.IMPLICITFAST: "mjINT_IMPLICITFAST",
}



def require_mujoco() -> Any:
    """The ``mujoco`` module, or an OptionalDependencyError naming the ``[mujoco]`` extra."""
    return require(Extra.MUJOCO)


@dataclass(frozen=True)
class FootContact:
    """A contact sphere on the leg for MuJoCo's seabed contact.

    Attributes:
        frame: A frame of the plant leg's Pinocchio model (a link, a joint or an operational
            frame such as a foot); the sphere is fixed in it.
        offset: Centre of the sphere in that frame [m].
        radius: Sphere radius [m].
        friction: Coulomb friction coefficient with the seabed.
    """

    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.02
    friction: float = 0.5

    def __post_init__(self):
        if not isinstance(self.frame, str) or not self.frame:
            raise ParameterError(f"FootContact.frame must be a frame name, got {self.frame!r}")
        offset = tuple(float(x) for x in np.asarray(self.offset, dtype=float).reshape(-1))
        if len(offset) != 3 or not all(math.isfinite(x) for x in offset):
            raise ParameterError(f"FootContact.offset must be 3 finite numbers [m], got "
                                 f"{self.offset!r}")
        object.__setattr__(self, "offset", offset)
        for name in ("radius", "friction"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value) or value <= 0:
                raise ParameterError(f"FootContact.{name} must be a number > 0, got {value!r}")
            object.__setattr__(self, name, float(value))


def urdf_without_geometry(source: str, owner: str) -> str:
    """The URDF file's text without its visual, collision, <mujoco>, <gazebo>, <transmission>.

    MuJoCo then parses the dynamics only.

    ``owner`` names what the URDF is of in the messages (``"leg 'x'"``, ``"robot 'y'"``).
    """
    if source == "<string>" or not Path(source).is_file():
        raise URDFError(
            f"{owner} has no URDF file (source {source!r}); the MuJoCo plant parses "
            f"the URDF itself: load it from a file")
    try:
        root = etree.fromstring(Path(source).read_bytes())
    except (OSError, etree.XMLSyntaxError) as exc:
        raise URDFError(f"cannot read URDF {source} for MuJoCo: {exc}") from None
    for tag in ("link/visual", "link/collision", "mujoco", "gazebo", "transmission"):
        for element in root.findall(tag):
            element.getparent().remove(element)
    return etree.tostring(root, encoding="unicode")


def _urdf_has_joints(leg: Leg) -> bool:
    """Whether the leg's source is a URDF file declaring every joint of the leg."""
    if leg.source == "<string>" or not Path(leg.source).is_file():
        return False
    try:
        root = etree.fromstring(Path(leg.source).read_bytes())
    except (OSError, etree.XMLSyntaxError):
        return False
    declared = {joint.get("name") for joint in root.findall("joint")}
    return all(name in declared for name in leg.joint_names)


def _pose_of(body: Any) -> pin.SE3:
    quat = np.asarray(body.quat, dtype=float)  # MuJoCo (w, x, y, z)
    rotation = pin.Quaternion(quat[0], quat[1], quat[2], quat[3]).normalized().matrix()
    return pin.SE3(rotation, np.asarray(body.pos, dtype=float))


def _world_pose(body: Any) -> pin.SE3:
    """World placement of a spec body with every joint at zero (URDF import: joint at origin)."""
    pose = pin.SE3.Identity()
    chain = []
    while body is not None and body.name != "world":
        chain.append(body)
        body = body.parent
    for link in reversed(chain):
        pose = pose * _pose_of(link)
    return pose


def mujoco_spec(leg: Leg, gravity: np.ndarray | None = None) -> Any:
    """A ``mujoco.MjSpec`` of ``leg``: its URDF, inertias only, locked joints welded.

    Args:
        leg: The leg; its ``source`` must be a URDF file.
        gravity: World gravity [m/s^2]; default the leg's.

    Returns:
        The spec, not compiled (add geoms or options, then ``spec.compile()``).

    Raises:
        URDFError: No URDF file, or MuJoCo cannot parse it.
        JointSelectionError: A joint the Leg locked has no fixed frame in its model.
    """
    mujoco = require_mujoco()
    xml = urdf_without_geometry(leg.source, f"leg '{leg.name}'")
    try:
        spec = mujoco.MjSpec.from_string(xml)
    except Exception as exc:  # MuJoCo raises ValueError with the parser's text
        raise URDFError(f"MuJoCo cannot parse URDF {leg.source}: {exc}") from None
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.discardvisual = True
    spec.option.gravity = np.asarray(leg.gravity if gravity is None else gravity, dtype=float)
    # Weld the joints the Leg locked, top down, at the placement the reduced Pinocchio
    # model gives their child links (a locked joint is a fixed frame there, placed at the
    # child link with the joint's motion at its locked value).
    model = leg.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    kept = set(leg.joint_names)
    joints = [j for j in spec.joints if j.name not in kept]
    depth = {}
    for joint in joints:
        body, n = joint.parent, 0
        while body is not None and body.name != "world":
            body, n = body.parent, n + 1
        depth[joint.name] = n
    joints = sorted(joints, key=lambda j: depth[j.name])
    removed = {j.name for j in joints}
    for joint in joints:
        name = joint.name
        frame = model.getFrameId(name, pin.FrameType.FIXED_JOINT) \
            if model.existFrame(name, pin.FrameType.FIXED_JOINT) else None
        if frame is None:
            raise JointSelectionError(
                f"joint '{name}' of URDF {leg.source} is neither a joint of leg '{leg.name}' "
                f"nor a locked frame of its model; leg joints: {', '.join(leg.joint_names)}")
        if np.any(np.asarray(joint.pos) != 0.0):
            raise URDFError(f"MuJoCo placed joint '{name}' of URDF {leg.source} off its "
                            f"body origin; cannot weld it")
        body = joint.parent
        relative = _world_pose(body.parent).inverse() * data.oMf[frame]
        body.pos = relative.translation
        q = pin.Quaternion(relative.rotation)
        body.quat = np.array([q.w, q.x, q.y, q.z])
        spec.delete(joint)
    # A mimic joint becomes an equality constraint in MuJoCo; a locked one has none.
    for equality in list(spec.equalities):
        if equality.name1 in removed or equality.name2 in removed:
            spec.delete(equality)
    # Bodies that no joint moves carry no dynamics; MuJoCo still checks their inertias
    # (hyq's base has an invalid one, which Pinocchio never reads): zero them.
    moving = set()
    for joint in spec.joints:
        stack = [joint.parent]
        while stack:
            body = stack.pop()
            moving.add(body.name)
            stack.extend(body.bodies)
    for body in spec.bodies:
        if body.name != "world" and body.name not in moving:
            body.mass = 0.0
            body.fullinertia = np.full(6, np.nan)
            body.inertia = np.zeros(3)
    names = {j.name for j in spec.joints}
    missing = [n for n in leg.joint_names if n not in names]
    if missing:
        raise JointSelectionError(
            f"MuJoCo's reading of URDF {leg.source} has no joint(s) {', '.join(missing)} of "
            f"leg '{leg.name}'")
    return spec


def mujoco_spec_from_model(leg: Leg, gravity: np.ndarray | None = None) -> Any:
    """A ``mujoco.MjSpec`` built from the leg's reduced Pinocchio model, joint by joint.

    For legs that have no URDF of their own joints: a rig's plant leg (a passive slider
    appended in Pinocchio), a leg built in code. Each Pinocchio joint becomes a body at its
    joint placement carrying the joint's (merged) inertia and a hinge or slide along the
    joint's motion axis. MuJoCo then brings its own rigid-body algorithms and integrators,
    but not its own URDF reading: prefer :func:`mujoco_spec` where the URDF has the joints.
    """
    mujoco = require_mujoco()
    model = leg.model
    spec = mujoco.MjSpec()
    spec.modelname = leg.name
    spec.compiler.degree = False  # joint ranges in radians, as the Leg's
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.gravity = np.asarray(leg.gravity if gravity is None else gravity, dtype=float)
    neutral = pin.neutral(model)
    bodies = {0: spec.worldbody}
    rotates = {0: False}
    for j in range(1, model.njoints):
        rotates[j] = False
        joint = model.joints[j]
        motion = joint.createData()
        joint.calc(motion, neutral)
        axis = np.asarray(motion.S, dtype=float).reshape(6)
        placement = model.jointPlacements[j]
        q = pin.Quaternion(placement.rotation)
        body = bodies[model.parents[j]].add_body(
            name=f"{model.names[j]}_body", pos=placement.translation,
            quat=[q.w, q.x, q.y, q.z])
        inertia = model.inertias[j]
        body.explicitinertial = True
        body.mass = float(inertia.mass)
        body.ipos = np.asarray(inertia.lever, dtype=float)
        matrix = np.asarray(inertia.inertia, dtype=float)
        if rotates[model.parents[j]] or axis[3:].any():
            rotates[j] = True
        elif np.linalg.eigvalsh(matrix)[0] <= 0.0:
            # A body only ever translated (a rig's slider carrying a point mass): its
            # rotational inertia never enters the dynamics, but MuJoCo wants it positive.
            matrix = matrix + 1e-9 * max(float(inertia.mass), 1.0) * np.eye(3)
        body.fullinertia = [matrix[0, 0], matrix[1, 1], matrix[2, 2], matrix[0, 1],
                            matrix[0, 2], matrix[1, 2]]
        if np.linalg.norm(axis[3:]) > 0.5:
            added = body.add_joint(name=model.names[j], type=mujoco.mjtJoint.mjJNT_HINGE,
                                   axis=axis[3:])
        elif np.linalg.norm(axis[:3]) > 0.5:
            added = body.add_joint(name=model.names[j], type=mujoco.mjtJoint.mjJNT_SLIDE,
                                   axis=axis[:3])
        else:
            raise URDFError(f"joint '{model.names[j]}' of leg '{leg.name}' is not a one-axis "
                            f"revolute or prismatic joint; MuJoCo cannot take it")
        k = leg.joint_names.index(model.names[j])
        if np.isfinite(leg.lower[k]) and np.isfinite(leg.upper[k]):
            # Enforced only with MujocoPlant(joint_limits=True), as from a URDF.
            added.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            added.range = [float(leg.lower[k]), float(leg.upper[k])]
        bodies[j] = body
    return spec


class MujocoPlant(LegPlant):
    """MuJoCo integrating the leg's URDF under the held torque (``docs/plants.md``).

    Args:
        leg: The plant's model (its URDF file is what MuJoCo loads). Its joints are the
            actuated ones unless ``actuated`` names a subset; the rest are passive.
        effects: Forces of the world (water, damping), evaluated with Pinocchio at MuJoCo's
            state at every integrator stage. Effects with added inertia are refused.
        integrator: ``rk4`` (default, the cross-check's), ``euler`` (MuJoCo's default,
            implicit in joint damping), ``implicit`` or ``implicitfast``.
        substeps: MuJoCo steps per control period (>= 1).
        actuated: Names of the joints the controller drives, in its order; default all.
        q_passive, v_passive: Initial state of the passive joints (default zeros).
        seabed: Height [m] of a seabed plane normal to gravity, measured along -g/|g|
            (``z = seabed`` for gravity along -z); None for no seabed (contact off).
        foot: The contact sphere touching the seabed (required with ``seabed``).
        seabed_velocity: Tangential velocity of the seabed's surface [m/s, world] (a
            treadmill under a rig, MuJoCo's ``surfacevel``); default still.
        joint_limits: Enforce the URDF position limits with MuJoCo's limit constraints
            (off by default, as on the Pinocchio plant).
        joint_dynamics: Copy the Leg's damping, friction and armature into MuJoCo (default);
            False gives MuJoCo bare joints (armature still copied: Pinocchio's ABA honours it).
        model_source: ``urdf`` (MuJoCo parses the leg's URDF file), ``pinocchio`` (built
            from the leg's Pinocchio model: rigs, legs made in code) or ``auto`` (urdf when
            the file declares every joint of the leg).

    Raises:
        OptionalDependencyError: MuJoCo is not installed.
        URDFError: The leg has no URDF file or MuJoCo cannot compile it.
        ParameterError: An unknown integrator, a bad substeps, a seabed without a foot, an
            effect that adds inertia.
    """

    name = "mujoco"

    def __init__(
        self,
        leg: Leg,
        effects: Sequence[PlantEffect] = (),
        integrator: str = "rk4",
        substeps: int = 1,
        actuated: Sequence[str] | None = None,
        q_passive: ArrayLike | None = None,
        v_passive: ArrayLike | None = None,
        seabed: float | None = None,
        foot: FootContact | None = None,
        seabed_velocity: ArrayLike = (0.0, 0.0, 0.0),
        joint_limits: bool = False,
        joint_dynamics: bool = True,
        model_source: str = "auto",
    ) -> None:
        mujoco = require_mujoco()
        self._mj = mujoco
        if not isinstance(leg, Leg):
            raise ParameterError(f"a MujocoPlant needs a Leg, got {type(leg).__name__}")
        if integrator not in INTEGRATORS:
            raise ParameterError(f"unknown MuJoCo integrator {integrator!r}; choose from "
                                 f"{', '.join(INTEGRATORS)}")
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) \
                or substeps < 1:
            raise ParameterError(f"substeps must be an integer >= 1, got {substeps!r}")
        if seabed is not None and foot is None:
            raise ParameterError("a seabed needs a foot: give foot=FootContact(frame, ...)")
        if seabed is not None and not (isinstance(seabed, numbers.Real)
                                       and not isinstance(seabed, bool)
                                       and math.isfinite(seabed)):
            raise ParameterError(f"seabed must be a height [m], got {seabed!r}")
        self.leg = leg.copy()
        self.integrator = integrator
        self.substeps = int(substeps)
        self.seabed = None if seabed is None else float(seabed)
        self.foot = foot
        velocity = np.asarray(seabed_velocity, dtype=float)
        if velocity.shape != (3,) or not np.all(np.isfinite(velocity)):
            raise ParameterError(f"seabed_velocity must be a finite 3-vector [m/s], got "
                                 f"{seabed_velocity!r}")
        self.seabed_velocity = velocity
        self.joint_limits = bool(joint_limits)
        self.joint_dynamics = bool(joint_dynamics)
        self.name = f"mujoco-{integrator}"

        # ----- which joints the controller drives, the effects
        self._select_joints(leg, actuated, q_passive, v_passive)
        self._attach_effects(effects)
        self._kinematics = kinematics_needed(self.effects)

        # ----- the MuJoCo model
        if model_source not in MODEL_SOURCES:
            raise ParameterError(f"unknown model_source {model_source!r}; choose from "
                                 f"{', '.join(MODEL_SOURCES)}")
        if model_source == "auto":
            model_source = "urdf" if _urdf_has_joints(self.leg) else "pinocchio"
        self.model_source = model_source
        #: MuJoCo's warnings since the last reset (also logged on ``uwrctl_pin.mujoco``);
        #: its parser's and compiler's warnings land here too, never in MUJOCO_LOG.TXT.
        self.warning_log: list[str] = []
        with routed_warnings(mujoco, self.warning_log):
            spec = mujoco_spec(self.leg) if model_source == "urdf" else \
                mujoco_spec_from_model(self.leg)
        spec.option.integrator = getattr(mujoco.mjtIntegrator, INTEGRATORS[integrator])
        self._foot_geom_name: str | None = None
        if self.seabed is not None and foot is not None:
            self._add_seabed(spec, foot)
        try:
            with routed_warnings(mujoco, self.warning_log):
                self.model = spec.compile()
        except Exception as exc:
            what = f"URDF {self.leg.source}" if model_source == "urdf" else \
                f"the Pinocchio model of leg '{self.leg.name}'"
            raise URDFError(f"MuJoCo cannot compile {what}: {exc}") from None
        m = self.model
        disable = mujoco.mjtDisableBit
        m.opt.disableflags |= disable.mjDSBL_AUTORESET
        if not self.joint_limits:
            m.opt.disableflags |= disable.mjDSBL_LIMIT
        if self.seabed is None:
            m.opt.disableflags |= disable.mjDSBL_CONTACT
        self.data = mujoco.MjData(m)
        joint_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in leg.joint_names]
        self._qadr = np.array([m.jnt_qposadr[j] for j in joint_ids], dtype=int)
        self._dadr = np.array([m.jnt_dofadr[j] for j in joint_ids], dtype=int)
        if m.nv != leg.p:
            raise URDFError(f"MuJoCo's model of URDF {leg.source} has {m.nv} degrees of "
                            f"freedom, leg '{leg.name}' has {leg.p}")
        pin_model = self.leg.model
        m.dof_armature[self._dadr] = np.asarray(pin_model.armature, dtype=float)
        if self.joint_dynamics:
            m.dof_damping[self._dadr] = np.asarray(pin_model.damping, dtype=float)
            m.dof_frictionloss[self._dadr] = np.asarray(pin_model.friction, dtype=float)
        else:
            m.dof_damping[:] = 0.0
            m.dof_frictionloss[:] = 0.0
        # MuJoCo's RK4 integrates dof_damping explicitly: a damping too stiff for the step
        # goes to the Pinocchio plant's backward-Euler step instead (sim/joint_dissipation;
        # Euler and the implicit integrators treat it implicitly themselves, and friction is
        # MuJoCo's frictionloss constraint on every integrator).
        self._dissipation: JointDissipation | None = None
        if self.joint_dynamics and integrator == "rk4" and np.any(pin_model.damping):
            self._dissipation = JointDissipation(self.leg, friction=np.zeros(self.leg.p))
        self._foot_geom = -1 if self._foot_geom_name is None else \
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, self._foot_geom_name)

        n = leg.p
        self._full_q, self._full_v = np.zeros(n), np.zeros(n)
        self._u = np.zeros(n)
        self._force = np.zeros(n)
        self._contact = np.zeros(3)
        self._wrench = np.zeros(6)
        self._penetration = 0.0
        self._callback_error: BaseException | None = None
        warnings = mujoco.mjtWarning
        self._bad_warnings = np.array([int(warnings.mjWARN_BADQACC), int(warnings.mjWARN_BADQPOS),
                                       int(warnings.mjWARN_BADQVEL)])
        self._identity_order = np.array_equal(self._qadr, np.arange(n)) and \
            np.array_equal(self._dadr, np.arange(n))
        self._timestep = float(m.opt.timestep)
        self._bind()

    _UNPICKLED = ("_mj", "_mj_step", "_qpos", "_qvel", "_qfrc", "_warnings")

    def _bind(self) -> None:
        """The MuJoCo module and live views into mjData (its arrays share MuJoCo's memory)."""
        self._mj = require_mujoco()
        self._mj_step = self._mj.mj_step
        d = self.data
        self._qpos, self._qvel, self._qfrc = d.qpos, d.qvel, d.qfrc_applied
        self._warnings = d.warning.number

    def __getstate__(self) -> dict[str, Any]:
        # MjModel and MjData pickle; the module and the views are rebuilt on load.
        return {k: v for k, v in self.__dict__.items() if k not in self._UNPICKLED}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    # ------------------------------------------------------------------ construction helpers
    def _add_seabed(self, spec: Any, foot: FootContact) -> None:
        mujoco = self._mj
        model = self.leg.model
        if not model.existFrame(foot.frame):
            frames = sorted({f.name for f in model.frames})
            raise ParameterError(f"leg '{self.leg.name}' has no frame '{foot.frame}' for the "
                                 f"foot; its frames: {', '.join(frames)}")
        frame = model.frames[model.getFrameId(foot.frame)]
        if frame.parentJoint == 0:
            raise ParameterError(f"foot frame '{foot.frame}' does not move with leg "
                                 f"'{self.leg.name}' (it is fixed to the base)")
        joint_name = model.names[frame.parentJoint]
        body = spec.joint(joint_name).parent
        # Pinocchio's joint frame is the URDF child link's frame, i.e. this MuJoCo body's.
        centre = frame.placement.act(np.asarray(foot.offset))
        self._foot_geom_name = "uwrctl_foot"
        body.add_geom(name=self._foot_geom_name, type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      size=[foot.radius, 0, 0], pos=centre, contype=1, conaffinity=1,
                      condim=3, friction=[foot.friction, 0.005, 0.0001])
        g = np.asarray(self.leg.gravity, dtype=float)
        up = np.array([0.0, 0.0, 1.0]) if np.linalg.norm(g) == 0 else -g / np.linalg.norm(g)
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), up)
        tangential = self.seabed_velocity - (self.seabed_velocity @ up) * up
        spec.worldbody.add_geom(name="uwrctl_seabed", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                size=[0, 0, 1], pos=self.seabed * up,
                                quat=[rotation.w, rotation.x, rotation.y, rotation.z],
                                contype=1, conaffinity=1, condim=3,
                                friction=[foot.friction, 0.005, 0.0001],
                                # a treadmill: the surface slides under the foot
                                surfacevel=np.r_[rotation.matrix().T @ tangential, 0, 0, 0])

    # ------------------------------------------------------------------ contract
    def reset(self, t0: float, q0: ArrayLike, v0: ArrayLike) -> None:
        """Set the actuated joints to (q0, v0) at t0, the passive ones to their start."""
        mujoco = self._mj
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        full_q, full_v = np.zeros(self.leg.p), np.zeros(self.leg.p)
        self._start_state(q0, v0, full_q, full_v)
        d.qpos[self._qadr] = full_q
        d.qvel[self._dadr] = full_v
        d.time = float(t0)
        for effect in self.effects:
            effect.reset(t0)
        if self.effects:
            self._check_no_added_inertia(full_q)
        self.warning_log.clear()
        with routed_warnings(mujoco, self.warning_log):
            mujoco.mj_forward(m, d)
        self._read_state()
        self._contact[:] = 0.0
        self._penetration = 0.0

    def step(self, t: float, tau: np.ndarray, dt: float) -> bool:
        """Advance by dt in ``substeps`` MuJoCo steps under ``tau`` held in ``qfrc_applied``."""
        m, d = self.model, self.data
        if self._all_actuated and self._identity_order:
            self._qfrc[:] = tau
        else:
            u = self._u
            u[:] = 0.0
            u[self.actuated_index] = tau
            self._qfrc[self._dadr] = u
        h = dt / self.substeps
        if h != self._timestep:
            m.opt.timestep = self._timestep = h
        if self._dissipation is not None and self._dissipation.h != h:
            implicit = self._dissipation.configure(h, self._full_q.copy())
            m.dof_damping[self._dadr] = 0.0 if implicit else self._dissipation.damping
        bad = int(self._warnings[self._bad_warnings].sum())
        with routed_warnings(self._mj, self.warning_log):
            if self.effects:
                with self._callback():
                    self._advance(m, d, t, h)
            else:
                self._advance(m, d, t, h)
        if self.effects:
            if self._callback_error is not None:
                error, self._callback_error = self._callback_error, None
                raise error
            for effect in self.effects:
                effect.advance(t, dt)
        self._read_state()
        if self._foot_geom >= 0:
            self._read_contact()
        return math.isfinite(self._full_q.sum() + self._full_v.sum()) and \
            int(self._warnings[self._bad_warnings].sum()) == bad

    def _advance(self, m: Any, d: Any, t: float, h: float) -> None:
        mj_step = self._mj_step
        if self._dissipation is not None and self._dissipation.implicit:
            for i in range(self.substeps):
                d.time = t + i * h
                mj_step(m, d)
                self._implicit_damping(h)
            return
        if self.substeps == 1:
            d.time = t
            mj_step(m, d)
            return
        for i in range(self.substeps):
            d.time = t + i * h
            mj_step(m, d)

    def divergence_detail(self) -> str:
        """MuJoCo's last warnings, for the run's ``tracking_lost`` event."""
        return "; ".join(f"MuJoCo: {text}" for text in self.warning_log[-3:])

    def signals(self) -> dict[str, np.ndarray]:
        """Passive states, the seabed's force on the foot [N, world] and penetration [m].

        The contact values are those MuJoCo solved in the tick's last step: at its start
        for Euler and the implicit integrators, at the last stage for RK4.
        """
        out = super().signals()
        if self._foot_geom >= 0:
            out["mujoco_contact_force"] = self._contact.copy()
            out["mujoco_penetration"] = np.array(self._penetration)
        return out

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: engine, version, integrator, options, effects."""
        return {
            "plant": self.name,
            "engine": "mujoco",
            "mujoco_version": self._mj.__version__,
            "integrator": self.integrator,
            "model_source": self.model_source,
            "leg": self.leg.name,
            "urdf": self.leg.source,
            "substeps": self.substeps,
            "joint_limits": self.joint_limits,
            "joint_dynamics": self.joint_dynamics,
            "seabed": self.seabed,
            "seabed_velocity": self.seabed_velocity.tolist(),
            "foot": None if self.foot is None else {
                "frame": self.foot.frame, "offset": list(self.foot.offset),
                "radius": self.foot.radius, "friction": self.foot.friction},
            "passive_joints": [self.leg.joint_names[i] for i in self.passive_index],
            "effects": [effect.describe() for effect in self.effects],
        }

    # ------------------------------------------------------------------ internals
    def _implicit_damping(self, h: float) -> None:
        """The backward-Euler damping step on MuJoCo's velocities (M from Pinocchio)."""
        assert self._dissipation is not None
        q, v = self._qpos[self._qadr], self._qvel[self._dadr]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return  # reported as diverged by step()
        M = self.leg.mass_matrix(q)  # MuJoCo's hinge angles are the leg's coordinates
        self._dissipation.apply(M, v, h)
        self._qvel[self._dadr] = v

    def _read_state(self) -> None:
        if self._identity_order:
            self._full_q[:] = self._qpos
            self._full_v[:] = self._qvel
        else:
            self._full_q[:] = self._qpos[self._qadr]
            self._full_v[:] = self._qvel[self._dadr]

    def _read_contact(self) -> None:
        """World-frame force of the seabed on the foot over the last step, and penetration."""
        mujoco = self._mj
        m, d = self.model, self.data
        total = np.zeros(3)
        depth = 0.0
        for i in range(d.ncon):
            contact = d.contact[i]
            if self._foot_geom not in (contact.geom1, contact.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, self._wrench)
            frame = np.asarray(contact.frame).reshape(3, 3)
            # MuJoCo's contact force acts on geom2, along a normal from geom1 to geom2.
            force = frame.T @ self._wrench[:3]
            total += force if contact.geom2 == self._foot_geom else -force
            depth = max(depth, -float(contact.dist))
        self._contact[:] = total
        self._penetration = depth

    def _check_no_added_inertia(self, full_q: np.ndarray) -> None:
        refuse_added_inertia(self.effects, self.leg.model, self.leg.data,
                             self.leg.configuration(full_q), "the MuJoCo plant",
                             "Turn the added mass off in that effect or use the Pinocchio "
                             "plant (--plant pinocchio)")

    def _callback(self) -> contextlib.AbstractContextManager[None]:
        """MuJoCo's passive-force callback set to this plant's effects while stepping."""
        return passive_callback(self._mj, self._passive, bool(self.effects))

    def _passive(self, m: Any, d: Any) -> None:
        """Add the effects' generalized forces at MuJoCo's current (stage) state."""
        if self._callback_error is not None:
            return
        try:
            leg = self.leg
            q = np.asarray(d.qpos)[self._qadr]
            v = np.asarray(d.qvel)[self._dadr]
            model, data = leg.model, leg.data
            config = leg.configuration_view(q)
            compute_kinematics(model, data, config, v, self._kinematics)
            force = self._force
            force[:] = 0.0
            t = float(d.time)
            for effect in self.effects:
                force += effect.generalized_force(t, config, v, model, data)
                if effect.added_inertia(config, model, data) is not None:
                    raise ParameterError(f"effect '{effect.name}' started adding inertia "
                                         f"during the run; the MuJoCo plant cannot apply it")
            d.qfrc_passive[self._dadr] += force
        except BaseException as exc:  # re-raised after mj_step, not inside MuJoCo's C code
            self._callback_error = exc if isinstance(exc, Exception) else SimulationError(
                str(exc))

    def __repr__(self) -> str:
        return (f"MujocoPlant({self.leg.name!r}, p={self.p}, integrator={self.integrator!r}, "
                f"substeps={self.substeps}, effects={[e.name for e in self.effects]})")
