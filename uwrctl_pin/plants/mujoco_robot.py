"""The whole robot on MuJoCo: a free joint, the robot's own URDF, feet on the ground.

:class:`MujocoRobotPlant` is the second engine for a :class:`~uwrctl_pin.robot.Robot`, as
:class:`~uwrctl_pin.plants.mujoco.MujocoPlant` is for one leg: MuJoCo's own reading of
the robot's URDF (``mujoco.MjSpec``), so a cross-check against the Pinocchio plant tests
two independent URDF imports, rigid-body algorithms and integrators. Set in code:

* compiler: inertias from the URDF's ``<inertial>`` only, every visual and collision
  element stripped (the dynamics need only inertias; the contacts are the feet's);
* a free joint on the root link (the body), named as Pinocchio's root joint;
* one contact sphere per foot, centred on the foot frame, of the foot's collision sphere
  radius (:meth:`Robot.foot_radius`) or ``foot_radius``; feet touch the ground only (not
  each other);
* the ground: a plane ``z = ground``, or a terrain's MuJoCo heightfield (any object with
  ``to_mujoco_hfield()``, e.g. :mod:`uwrctl_pin.effects.terrain`'s terrains);
* gravity of the robot, joint limits off by default (as on the Pinocchio plants), joint
  damping, friction and armature copied from the Pinocchio model.

Conventions. The state is exchanged in Pinocchio's (the Robot's docstring): ``q = [x, y, z,
qx, qy, qz, qw, joints...]``, ``v = [v_body, omega_body, joint rates]``. MuJoCo stores the
free joint as ``qpos = [x, y, z, qw, qx, qy, qz]`` and ``qvel = [v_world, omega_body]``
(linear velocity in the world frame, angular in the body frame): the plant converts, and
maps joints by name. A generalized force of the Pinocchio model (an effect's) has the dual
layout ``[f_body, m_body, joint torques]``; MuJoCo's is ``[f_world, m_body, ...]``.

Effects (:class:`~uwrctl_pin.plants.effect.PlantEffect`: water's buoyancy and drag, damping)
are evaluated with Pinocchio's kinematics at MuJoCo's state inside MuJoCo's passive-force
callback, at every integrator stage, as on :class:`MujocoPlant`. An effect is attached to
the Robot (it reads ``robot.model`` and ``robot.collision_model``). An effect that adds
inertia (water's added mass) is refused by name: MuJoCo has no joint-space inertia term.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from typing import Any  # MuJoCo ships no type stubs

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._arrays import as_vector, require_finite
from ..exceptions import ParameterError, SimulationError, URDFError
from ..robot.robot import Robot
from .effect import PlantEffect, compute_kinematics, kinematics_needed
from .mujoco import INTEGRATORS, require_mujoco, urdf_without_geometry
from .mujoco_bridge import passive_callback, refuse_added_inertia, routed_warnings

__all__ = ["MujocoRobotPlant", "robot_mujoco_spec"]


def robot_mujoco_spec(robot: Robot) -> Any:
    """A ``mujoco.MjSpec`` of the robot's URDF with a free joint on its body, not compiled.

    Raises:
        URDFError: No URDF file, MuJoCo cannot parse it, or its tree differs from the
            Robot's (a joint of the robot missing, the body not a root link).
    """
    mujoco = require_mujoco()
    text = urdf_without_geometry(robot.source, f"robot '{robot.name}'")
    try:
        spec = mujoco.MjSpec.from_string(text)
    except Exception as exc:  # MuJoCo raises ValueError with the parser's text
        raise URDFError(f"MuJoCo cannot parse URDF {robot.source}: {exc}") from None
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.discardvisual = True
    spec.option.gravity = robot.gravity
    body = spec.body(robot.base_frame)
    if body is None or body.parent is None or body.parent.name != "world":
        raise URDFError(f"MuJoCo's reading of URDF {robot.source} has no root body "
                        f"'{robot.base_frame}' (the robot's body)")
    body.add_freejoint(name=robot.model.names[1])
    names = {joint.name for joint in spec.joints}
    missing = [n for n in robot.joint_names if n not in names]
    if missing:
        raise URDFError(f"MuJoCo's reading of URDF {robot.source} has no joint(s) "
                        f"{', '.join(missing)} of robot '{robot.name}'")
    return spec


class MujocoRobotPlant:
    """MuJoCo integrating the whole robot under held joint torques, feet on the ground.

    Args:
        robot: The robot (its URDF file is what MuJoCo loads).
        effects: Forces of the world evaluated with Pinocchio at MuJoCo's state at every
            stage (water without added mass, damping); attached to ``robot``.
        integrator: ``rk4`` (cross-checks in free space), ``euler``, ``implicit`` or
            ``implicitfast`` (contact runs).
        substeps: MuJoCo steps per control period (>= 1).
        ground: Height [m] of the ground plane z = ground; None for no ground (free space).
        terrain: Instead of the plane, an object with ``to_mujoco_hfield()`` (a
            :class:`~uwrctl_pin.effects.terrain.Terrain`): a MuJoCo heightfield.
        friction: Coulomb friction coefficient of the feet on the ground.
        foot_radius: Radius [m] of every foot's contact sphere; default each foot's
            collision sphere (:meth:`Robot.foot_radius`), 0.02 m where it has none.
        solref: MuJoCo's contact ``solref`` (time constant [s], damping ratio).
        joint_limits: Enforce the URDF position limits (off by default).

    Raises:
        OptionalDependencyError: MuJoCo is not installed.
        URDFError: MuJoCo cannot read or compile the URDF, or its model's sizes differ
            from the Robot's.
        ParameterError: A bad integrator, substeps, ground, friction or radius, or an
            effect that adds inertia (at :meth:`reset`).
    """

    def __init__(self, robot: Robot, effects: Sequence[PlantEffect] = (),
                 integrator: str = "rk4", substeps: int = 1, ground: float | None = 0.0,
                 terrain: Any = None, friction: float = 0.8, foot_radius: float | None = None,
                 solref: tuple[float, float] = (0.02, 1.0), joint_limits: bool = False
                 ) -> None:
        mujoco = require_mujoco()
        self._mj = mujoco
        if not isinstance(robot, Robot):
            raise ParameterError(f"a MujocoRobotPlant needs a Robot, got "
                                 f"{type(robot).__name__}")
        if integrator not in INTEGRATORS:
            raise ParameterError(f"unknown MuJoCo integrator {integrator!r}; choose from "
                                 f"{', '.join(INTEGRATORS)}")
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) \
                or substeps < 1:
            raise ParameterError(f"substeps must be an integer >= 1, got {substeps!r}")
        for label, value in (("friction", friction), ("foot_radius", foot_radius),
                             ("ground", ground)):
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not math.isfinite(value) or (label != "ground" and value <= 0):
                kind = "a height [m]" if label == "ground" else "a number > 0"
                raise ParameterError(f"{label} must be {kind}, got {value!r}")
        if terrain is not None and not callable(getattr(terrain, "to_mujoco_hfield", None)):
            raise ParameterError(f"terrain must offer to_mujoco_hfield() (a Terrain), got "
                                 f"{type(terrain).__name__}")
        self.robot = robot
        self.model_pin = robot.model
        self.data_pin = robot.model.createData()
        self.integrator = integrator
        self.substeps = int(substeps)
        self.ground = None if ground is None or terrain is not None else float(ground)
        self.terrain = terrain
        self.friction = float(friction)
        self.joint_limits = bool(joint_limits)
        self.name = f"mujoco-robot-{integrator}"
        self.joint_names = robot.joint_names
        self.feet = tuple(leg.foot for leg in robot.legs.values())
        self.effects = list(effects)
        for effect in self.effects:
            if not isinstance(effect, PlantEffect):
                raise ParameterError(f"an effect must be a PlantEffect, got "
                                     f"{type(effect).__name__}")
            effect.attach(robot)  # an effect reads robot.model and robot.collision_model
        self._kinematics = kinematics_needed(self.effects)

        #: MuJoCo's warnings since the last reset (also logged on ``uwrctl_pin.mujoco``);
        #: its parser's and compiler's warnings land here too, never in MUJOCO_LOG.TXT.
        self.warning_log: list[str] = []
        with routed_warnings(mujoco, self.warning_log):
            spec = robot_mujoco_spec(robot)
        spec.option.integrator = getattr(mujoco.mjtIntegrator, INTEGRATORS[integrator])
        self.foot_radii = self._add_feet(spec, foot_radius, solref)
        self._add_ground(spec, solref)
        try:
            with routed_warnings(mujoco, self.warning_log):
                self.model = spec.compile()
        except Exception as exc:
            raise URDFError(f"MuJoCo cannot compile URDF {robot.source}: {exc}") from None
        m = self.model
        if m.nv != robot.nv or m.nq != robot.nq:
            raise URDFError(f"MuJoCo's model of URDF {robot.source} has nq = {m.nq}, nv = "
                            f"{m.nv}; robot '{robot.name}' has {robot.nq}, {robot.nv}")
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        if not self.joint_limits:
            m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
        if self.ground is None and self.terrain is None:
            m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self.data = mujoco.MjData(m)
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.joint_names]
        self._qadr = np.array([m.jnt_qposadr[j] for j in ids], dtype=int)
        self._dadr = np.array([m.jnt_dofadr[j] for j in ids], dtype=int)
        free = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, robot.model.names[1])
        self._free_q, self._free_v = int(m.jnt_qposadr[free]), int(m.jnt_dofadr[free])
        pm = robot.model
        m.dof_armature[self._dadr] = np.asarray(pm.armature[6:], dtype=float)
        m.dof_damping[self._dadr] = np.asarray(pm.damping[6:], dtype=float)
        m.dof_frictionloss[self._dadr] = np.asarray(pm.friction[6:], dtype=float)
        self._foot_geoms = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM,
                                                       f"uwrctl_foot_{leg}")
                                     for leg in robot.legs], dtype=int)
        self._q = pin.neutral(pm)
        self._v = np.zeros(pm.nv)
        self._forces = np.zeros((len(self.feet), 3))
        self._wrench = np.zeros(6)
        self._u = np.zeros(m.nv)
        self._callback_error: BaseException | None = None
        warnings = mujoco.mjtWarning
        self._bad = np.array([int(warnings.mjWARN_BADQACC), int(warnings.mjWARN_BADQPOS),
                              int(warnings.mjWARN_BADQVEL)])

    # ------------------------------------------------------------------ construction helpers
    def _add_feet(self, spec: Any, radius: float | None,
                  solref: tuple[float, float]) -> dict[str, float]:
        mujoco = self._mj
        model = self.robot.model
        radii = {}
        for name, leg in self.robot.legs.items():
            frame = model.frames[model.getFrameId(leg.foot)]
            r = radius if radius is not None else (self.robot.foot_radius(name) or 0.02)
            body = spec.joint(model.names[frame.parentJoint]).parent
            # Pinocchio's joint frame is the URDF child link's frame: this MuJoCo body's.
            body.add_geom(name=f"uwrctl_foot_{name}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                          size=[r, 0, 0], pos=frame.placement.translation, contype=2,
                          conaffinity=1, condim=3, friction=[self.friction, 0.005, 0.0001],
                          solref=list(solref))
            radii[name] = float(r)
        return radii

    def _add_ground(self, spec: Any, solref: tuple[float, float]) -> None:
        mujoco = self._mj
        common = dict(contype=1, conaffinity=2, condim=3, solref=list(solref),
                      friction=[self.friction, 0.005, 0.0001])
        if self.terrain is not None:
            # the terrain's own MjSpec form (the same grid as RobotPlant's heightfield)
            geom = self.terrain.to_mujoco_hfield().add_to_spec(spec, name="uwrctl_terrain")
            for key, value in common.items():
                setattr(geom, key, value)
        elif self.ground is not None:
            spec.worldbody.add_geom(name="uwrctl_ground", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    size=[0, 0, 1], pos=[0, 0, self.ground], **common)

    # ------------------------------------------------------------------ the contract
    @property
    def q(self) -> np.ndarray:
        """The robot's configuration now, Pinocchio's convention (nq,) (a view)."""
        return self._q

    @property
    def v(self) -> np.ndarray:
        """The robot's velocity now, Pinocchio's convention (nv,) (a view)."""
        return self._v

    @property
    def joint_q(self) -> np.ndarray:
        """Joint positions (the actuated joints, model order)."""
        return self._q[7:]

    @property
    def joint_v(self) -> np.ndarray:
        """Joint velocities (model order)."""
        return self._v[6:]

    def reset(self, t0: float, q0: ArrayLike, v0: ArrayLike) -> None:
        """Set the whole state (Pinocchio's q (nq,) and v (nv,)) at t0."""
        mujoco = self._mj
        q0 = self.robot.check_configuration(q0, "q0")
        v0 = require_finite(as_vector(v0, "v0", self.robot.nv, f" for robot "
                                      f"'{self.robot.name}'"), "v0",
                            [f"v[{i}]" for i in range(self.robot.nv)])
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self._write_state(q0, v0, d)
        d.time = float(t0)
        for effect in self.effects:
            effect.reset(t0)
        self._check_no_added_inertia(q0)
        self.warning_log.clear()
        with routed_warnings(mujoco, self.warning_log):
            mujoco.mj_forward(m, d)
        self._read_state()
        self._forces[:] = 0.0

    def step(self, t: float, tau: ArrayLike, dt: float) -> bool:
        """Advance by dt in ``substeps`` MuJoCo steps under the joint torques ``tau`` held.

        Returns:
            False if the state came out non-finite or MuJoCo flagged a bad state.
        """
        m, d = self.model, self.data
        tau = as_vector(tau, "tau", self.robot.nv - 6, f" for robot '{self.robot.name}'")
        self._u[:] = 0.0
        self._u[self._dadr] = tau
        d.qfrc_applied[:] = self._u
        h = float(dt) / self.substeps
        m.opt.timestep = h
        before = int(d.warning.number[self._bad].sum())
        with self._callback(), routed_warnings(self._mj, self.warning_log):
            for i in range(self.substeps):
                d.time = t + i * h
                self._mj.mj_step(m, d)
        if self._callback_error is not None:
            error, self._callback_error = self._callback_error, None
            raise error
        for effect in self.effects:
            effect.advance(t, dt)
        self._read_state()
        self._read_contacts()
        return bool(np.all(np.isfinite(self._q)) and np.all(np.isfinite(self._v))
                    and int(d.warning.number[self._bad].sum()) == before)

    def contact_forces(self) -> np.ndarray:
        """World force [N] of the ground on each foot (rows in the legs' order), last step."""
        return self._forces.copy()

    def signals(self) -> dict[str, np.ndarray]:
        """The body's pose and the feet's contact forces."""
        return {"base_pose": self._q[:7].copy(), "foot_forces": self._forces.copy()}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: engine, integrator, ground, feet, effects."""
        return {
            "plant": self.name, "engine": "mujoco", "mujoco_version": self._mj.__version__,
            "robot": self.robot.name, "urdf": self.robot.source, "integrator": self.integrator,
            "substeps": self.substeps, "ground": self.ground,
            "terrain": None if self.terrain is None else type(self.terrain).__name__,
            "friction": self.friction, "feet": dict(zip(self.robot.legs, self.feet,
                                                        strict=True)),
            "foot_radii": self.foot_radii, "joint_limits": self.joint_limits,
            "effects": [effect.describe() for effect in self.effects],
        }

    def __repr__(self) -> str:
        return (f"MujocoRobotPlant({self.robot.name!r}, integrator={self.integrator!r}, "
                f"ground={self.ground}, effects={[e.name for e in self.effects]})")

    # ------------------------------------------------------------------ conversions
    def _write_state(self, q: np.ndarray, v: np.ndarray, d: Any) -> None:
        fq, fv = self._free_q, self._free_v
        d.qpos[fq:fq + 3] = q[:3]
        d.qpos[fq + 3:fq + 7] = [q[6], q[3], q[4], q[5]]  # MuJoCo (w, x, y, z)
        rotation = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
        d.qvel[fv:fv + 3] = rotation @ v[:3]  # MuJoCo: linear velocity in the world
        d.qvel[fv + 3:fv + 6] = v[3:6]  # both: angular velocity in the body frame
        d.qpos[self._qadr] = q[7:]
        d.qvel[self._dadr] = v[6:]

    def _pinocchio_state(self, d: Any, q: np.ndarray, v: np.ndarray) -> None:
        fq, fv = self._free_q, self._free_v
        qpos, qvel = np.asarray(d.qpos), np.asarray(d.qvel)
        w, x, y, z = qpos[fq + 3:fq + 7]
        q[:3] = qpos[fq:fq + 3]
        q[3:7] = (x, y, z, w)
        rotation = pin.Quaternion(w, x, y, z).normalized().matrix()
        v[:3] = rotation.T @ qvel[fv:fv + 3]
        v[3:6] = qvel[fv + 3:fv + 6]
        q[7:] = qpos[self._qadr]
        v[6:] = qvel[self._dadr]

    def _read_state(self) -> None:
        self._pinocchio_state(self.data, self._q, self._v)

    def _read_contacts(self) -> None:
        mujoco = self._mj
        m, d = self.model, self.data
        self._forces[:] = 0.0
        for i in range(d.ncon):
            contact = d.contact[i]
            for k, geom in enumerate(self._foot_geoms):
                if geom not in (contact.geom1, contact.geom2):
                    continue
                mujoco.mj_contactForce(m, d, i, self._wrench)
                frame = np.asarray(contact.frame).reshape(3, 3)
                # MuJoCo's contact force acts on geom2, along a normal from geom1 to geom2.
                force = frame.T @ self._wrench[:3]
                self._forces[k] += force if contact.geom2 == geom else -force

    # ------------------------------------------------------------------ effects
    def _check_no_added_inertia(self, q: np.ndarray) -> None:
        refuse_added_inertia(self.effects, self.model_pin, self.data_pin, q,
                             "the MuJoCo robot plant",
                             "Turn the added mass off in that effect (zero added-mass "
                             "overrides) or use the Pinocchio robot plant")

    def _callback(self) -> contextlib.AbstractContextManager[None]:
        """MuJoCo's process-wide passive callback set to this plant's effects while stepping."""
        return passive_callback(self._mj, self._passive, bool(self.effects))

    def _passive(self, m: Any, d: Any) -> None:
        """Add the effects' generalized forces at MuJoCo's current (stage) state."""
        if self._callback_error is not None:
            return
        try:
            model, data = self.model_pin, self.data_pin
            q, v = self._q.copy(), self._v.copy()
            self._pinocchio_state(d, q, v)
            compute_kinematics(model, data, q, v, self._kinematics)
            force = np.zeros(model.nv)
            t = float(d.time)
            for effect in self.effects:
                force += effect.generalized_force(t, q, v, model, data)
                if effect.added_inertia(q, model, data) is not None:
                    raise ParameterError(f"effect '{effect.name}' started adding inertia "
                                         f"during the run; the MuJoCo plant cannot apply it")
            rotation = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
            fv = self._free_v
            qfrc = d.qfrc_passive
            qfrc[fv:fv + 3] += rotation @ force[:3]  # dual of MuJoCo's world linear velocity
            qfrc[fv + 3:fv + 6] += force[3:6]
            qfrc[self._dadr] += force[6:]
        except BaseException as exc:  # re-raised after mj_step, not inside MuJoCo's C code
            self._callback_error = exc if isinstance(exc, Exception) else SimulationError(
                str(exc))
