"""A robot leg: a fixed-base Pinocchio model reduced to the leg's p joints.

The paper's model (1) ``M(q) qdd + C(q, qd) qd + g(q) = tau + omega`` is evaluated with
Pinocchio: ``crba`` for M, ``computeCoriolisMatrix`` for C, ``computeGeneralizedGravity``
for g, ``nonLinearEffects`` for ``C qd + g`` and ``aba`` for the forward dynamics.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree
from numpy.typing import ArrayLike

from .._arrays import as_vector, require_finite
from ..exceptions import JointSelectionError, ParameterError, ShapeError, URDFError
from . import kernels as _kernels
from .robots import bundled_urdf, example_robot_data_share, example_robot_urdf
from .urdf import ONE_DOF_TYPES, URDFDescription, read_urdf, serial_chain_urdf

__all__ = [
    "Leg",
    "load_leg",
    "paper_leg",
    "example_robot_leg",
    "serial_leg",
    "bundled_leg",
    "LinkMass",
    "PAPER_GRAVITY",
]

#: Gravitational acceleration of the paper's Sect. 4 [m/s^2] (Pinocchio's default is 9.81).
PAPER_GRAVITY = 9.8


@dataclass(frozen=True)
class LinkMass:
    """Mass [kg] of a link moved by the leg."""

    name: str
    mass: float


class Leg:
    """A fixed-base leg with p one-coordinate joints, on a reduced Pinocchio model.

    q, v and tau are length-p arrays in ``joint_names`` order (the kinematic order of the
    tree): angles [rad] for revolute and continuous joints, positions [m] for prismatic
    ones. A continuous joint is one angle here; its (cos, sin) pair in Pinocchio stays inside.

    Threads: a Leg owns one ``pinocchio.Data`` and every method writes into it, so a Leg
    must not be used from two threads at once. Give each thread its own with
    :meth:`copy`, which shares the (read-only) model and makes a fresh Data.

    Attributes:
        name: Leg name (the URDF robot's name unless given).
        model: The reduced, fixed-base ``pinocchio.Model``.
        data: This leg's ``pinocchio.Data``.
        visual_model: Reduced ``pinocchio.GeometryModel`` of the visuals, or None.
        collision_model: Reduced ``pinocchio.GeometryModel`` of the collision geometry
            (shapes and meshes through coal; read by the water model), or None.
        joint_names: The leg's joints, in coordinate order.
        joint_types: URDF type of each joint.
        lower, upper: Position limits [rad or m]; -inf/inf where absent or continuous.
        velocity_limit: [rad/s or m/s], inf where absent.
        effort_limit: [N m or N], inf where absent.
        link_masses: Mass of each link the leg moves, outward of its first joint.
        source: File the leg came from ("<string>" for XML text, "<pinocchio model NAME>"
            for :meth:`from_model`).
    """

    def __init__(
        self,
        model: pin.Model,
        visual_model: pin.GeometryModel | None,
        joint_types: tuple[str, ...],
        lower: np.ndarray,
        upper: np.ndarray,
        velocity_limit: np.ndarray,
        effort_limit: np.ndarray,
        link_masses: tuple[LinkMass, ...],
        name: str,
        source: str = "<string>",
        package_dirs: tuple[str, ...] = (),
        collision_model: pin.GeometryModel | None = None,
    ):
        self.model = model
        self.data = model.createData()
        self.visual_model = visual_model
        self.collision_model = collision_model
        self.name = name
        self.source = source
        self.package_dirs = package_dirs
        self.joint_names: tuple[str, ...] = tuple(model.names[1:])
        self.joint_types = joint_types
        self.p = model.nv
        self.lower = lower
        self.upper = upper
        self.velocity_limit = velocity_limit
        self.effort_limit = effort_limit
        self.link_masses = link_masses
        self._idx_q = np.array([model.joints[j].idx_q for j in range(1, model.njoints)])
        self._nq = np.array([model.joints[j].nq for j in range(1, model.njoints)])
        self._identity_config = bool(np.all(self._nq == 1))
        self._cos_sin = np.flatnonzero(self._nq == 2)
        self._config = pin.neutral(model)
        # Measured (docs/performance.md): ABA in the WORLD convention is as fast as LOCAL at
        # p = 2 and 13 % faster at p = 24; CRBA in WORLD is 30 % faster from p ~ 6 on and
        # slightly slower below.
        self.aba_convention = pin.Convention.WORLD
        self.crba_convention = pin.Convention.WORLD if self.p >= 6 else pin.Convention.LOCAL

    # ------------------------------------------------------------------ construction
    def copy(self) -> Leg:
        """A Leg sharing this one's model with a fresh ``pinocchio.Data`` (one per thread)."""
        other = object.__new__(Leg)
        other.__dict__.update(self.__dict__)
        other.data = self.model.createData()
        other._config = self._config.copy()
        return other

    @classmethod
    def from_model(
        cls,
        model: pin.Model,
        visual_model: pin.GeometryModel | None = None,
        collision_model: pin.GeometryModel | None = None,
        joints: list[str] | tuple[str, ...] | str | None = None,
        locked: dict[str, float] | None = None,
        name: str | None = None,
        gravity: float | np.ndarray | None = None,
    ) -> Leg:
        """A leg from a fixed-base Pinocchio model, as :func:`load_leg` makes from a URDF.

        The model may come from Pinocchio's own loaders (``pin.buildModelFromUrdf``,
        ``buildModelFromMJCF``), from robot_descriptions or be built in code. Unselected
        joints are locked with ``pinocchio.buildReducedModel`` (the geometry models are
        reduced with it); the given model is not modified.

        Args:
            model: A fixed-base ``pinocchio.Model`` (no free-flyer or planar root joint).
            visual_model: Its visual ``pinocchio.GeometryModel`` (for the viewer), or None.
            collision_model: Its collision ``pinocchio.GeometryModel``, kept on the leg.
            joints: Joint names (list or comma-separated string) forming the leg; None takes
                every joint with a degree of freedom.
            locked: Positions [rad or m] of locked one-DoF joints; others stay at
                Pinocchio's neutral configuration.
            name: Leg name; default ``model.name`` (or "leg" if that is empty).
            gravity: Gravity magnitude along -z [m/s^2] or a 3-vector; None keeps the
                model's.

        Returns:
            The leg, with limits from the model (inf where the model has none).

        Raises:
            JointSelectionError: The root joint is a free flyer or planar joint, or a
                selected joint is unknown, selected twice or not a one-DoF revolute or
                prismatic joint, or a locked joint is unknown or not one-DoF.
            URDFError: The reduced leg has a singular inertia matrix.
        """
        return _leg_from_model(model, visual_model, collision_model, joints, locked, name,
                               gravity)

    def with_model(self, model: pin.Model, name: str | None = None) -> Leg:
        """This leg on another Pinocchio model of the same joints (e.g. perturbed inertias).

        Raises:
            ParameterError: The model's joints differ from this leg's.
        """
        if tuple(model.names[1:]) != self.joint_names or model.nv != self.p:
            raise ParameterError(
                f"model joints {list(model.names[1:])} differ from leg '{self.name}' joints "
                f"{list(self.joint_names)}")
        other = self.copy()
        other.model = model
        other.data = model.createData()
        other.name = name or self.name
        masses = {}
        for frame in model.frames:
            if frame.type == pin.FrameType.BODY and frame.parentJoint > 0:
                masses[frame.name] = model.inertias[frame.parentJoint].mass
        other.link_masses = tuple(LinkMass(link.name, masses.get(link.name, link.mass))
                                  for link in self.link_masses)
        return other

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector of the model [m/s^2], world frame."""
        return np.array(self.model.gravity.linear)

    @property
    def total_mass(self) -> float:
        """Mass moved by the leg [kg]."""
        return float(sum(link.mass for link in self.link_masses))

    def __repr__(self) -> str:
        return f"Leg({self.name!r}, p={self.p}, joints={list(self.joint_names)})"

    # ------------------------------------------------------------------ coordinates
    def configuration(self, q: ArrayLike) -> np.ndarray:
        """Pinocchio configuration (size ``model.nq``) of leg coordinates q (size p)."""
        q = self._vector(q, "q")
        return self._configuration(q).copy()

    def coordinates(self, configuration: np.ndarray) -> np.ndarray:
        """Leg coordinates q (size p) of a Pinocchio configuration (size ``model.nq``)."""
        configuration = as_vector(configuration, "configuration", self.model.nq)
        if self._identity_config:
            return configuration.copy()
        q = np.empty(self.p)
        for k in range(self.p):
            i = self._idx_q[k]
            if self._nq[k] == 2:
                q[k] = np.arctan2(configuration[i + 1], configuration[i])
            else:
                q[k] = configuration[i]
        return q

    @property
    def identity_configuration(self) -> bool:
        """Whether q is Pinocchio's configuration itself (no continuous joint's (cos, sin))."""
        return self._identity_config

    def configuration_view(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of q, unchecked: q itself or a buffer reused next call.

        The fast path for code that validates q once per tick (controllers, plants).
        """
        return self._configuration(q)

    def _configuration(self, q: np.ndarray) -> np.ndarray:
        if self._identity_config:
            return q
        _kernels.leg_configuration(q, self._idx_q, self._nq, self._config)
        return self._config

    def neutral(self) -> np.ndarray:
        """Leg coordinates of Pinocchio's neutral configuration (zeros for these joints)."""
        return self.coordinates(pin.neutral(self.model))

    # ------------------------------------------------------------------ checks
    def check_vector(self, x: ArrayLike, name: str) -> np.ndarray:
        """X as a finite float array of shape (p,), else a named ShapeError/NonFiniteError."""
        return self._vector(x, name)

    def _vector(self, x: ArrayLike, name: str) -> np.ndarray:
        x = as_vector(x, name, self.p, f" for leg '{self.name}'")
        return require_finite(x, name, self.joint_names)

    # ------------------------------------------------------------------ dynamics (1)
    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """Joint-space inertia M(q) of (1), symmetric positive definite [kg m^2 / kg]."""
        q = self._vector(q, "q")
        M = pin.crba(self.model, self.data, self._configuration(q))
        return np.triu(M) + np.triu(M, 1).T

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Coriolis and centrifugal matrix C(q, qd) of (1), with dM/dt - 2C skew [N m s]."""
        q, v = self._vector(q, "q"), self._vector(v, "v")
        return pin.computeCoriolisMatrix(self.model, self.data, self._configuration(q), v).copy()

    def gravity_torque(self, q: ArrayLike) -> np.ndarray:
        """Gravity term g(q) of (1) [N m or N]."""
        q = self._vector(q, "q")
        return pin.computeGeneralizedGravity(self.model, self.data, self._configuration(q)).copy()

    def bias_torque(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """``C(q, qd) qd + g(q)`` of (1), from one ``nonLinearEffects`` call [N m or N]."""
        q, v = self._vector(q, "q"), self._vector(v, "v")
        return pin.nonLinearEffects(self.model, self.data, self._configuration(q), v).copy()

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """Joint accelerations qdd solving (1) for the applied tau (ABA) [rad/s^2 or m/s^2]."""
        q, v, tau = self._vector(q, "q"), self._vector(v, "v"), self._vector(tau, "tau")
        return pin.aba(self.model, self.data, self._configuration(q), v, tau,
                       self.aba_convention).copy()

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> np.ndarray:
        """Torque ``M a + C v + g`` for the acceleration a (RNEA) [N m or N]."""
        q, v, a = self._vector(q, "q"), self._vector(v, "v"), self._vector(a, "a")
        return pin.rnea(self.model, self.data, self._configuration(q), v, a).copy()

    # Unchecked fast paths for the controllers and the plants, which validate once per
    # tick. They return views into ``data``: copy before the next call if kept.
    def mass_and_bias(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unchecked (M upper triangle, C v + g) as views into ``data`` (fast path)."""
        config = q if self._identity_config else self._configuration(q)
        M = pin.crba(self.model, self.data, config, self.crba_convention)
        b = pin.nonLinearEffects(self.model, self.data, config, v)
        return M, b

    def aba_unchecked(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Unchecked ABA qdd as a view into ``data`` (fast path)."""
        return pin.aba(self.model, self.data, self._configuration(q), v, tau,
                       self.aba_convention)

    def frame_positions(self, q: ArrayLike) -> dict[str, np.ndarray]:
        """World position [m] of every body frame at q (for foot traces and plots)."""
        q = self._vector(q, "q")
        pin.framesForwardKinematics(self.model, self.data, self._configuration(q))
        return {
            frame.name: self.data.oMf[i].translation.copy()
            for i, frame in enumerate(self.model.frames)
            if frame.type == pin.FrameType.BODY
        }

    def summary(self) -> str:
        """Human-readable table: joints, types, limits, link masses, total mass."""
        lines = [f"leg '{self.name}' from {self.source}: p = {self.p} joints, "
                 f"gravity {np.round(self.gravity, 4).tolist()} m/s^2"]
        lines.append(f"  {'joint':<24}{'type':<12}{'lower':>10}{'upper':>10}"
                     f"{'velocity':>10}{'effort':>10}")
        for k, joint in enumerate(self.joint_names):
            lines.append(
                f"  {joint:<24}{self.joint_types[k]:<12}{self.lower[k]:>10.4g}"
                f"{self.upper[k]:>10.4g}{self.velocity_limit[k]:>10.4g}"
                f"{self.effort_limit[k]:>10.4g}"
            )
        lines.append(f"  {'link':<24}{'mass [kg]':>10}")
        for link in self.link_masses:
            lines.append(f"  {link.name:<24}{link.mass:>10.4g}")
        lines.append(f"  total mass moved by the leg: {self.total_mass:.4g} kg")
        return "\n".join(lines)


# ---------------------------------------------------------------------- loading
def _select_joints(desc: URDFDescription, joints: Sequence[str] | str | None) -> list[str]:
    movable = desc.movable_joints
    if not movable:
        raise URDFError(f"URDF {desc.origin} has no movable joint (all joints are fixed)")
    by_name = desc.joint_map
    if joints is None:
        selection = [j.name for j in movable]
    else:
        if isinstance(joints, str):
            joints = [name.strip() for name in joints.split(",") if name.strip()]
        selection = list(joints)
        if not selection:
            raise JointSelectionError(f"empty joint selection for URDF {desc.origin}")
        valid = ", ".join(j.name for j in movable)
        for name in selection:
            if name not in by_name:
                raise JointSelectionError(
                    f"unknown joint '{name}' in URDF {desc.origin}; movable joints: {valid}"
                )
            if by_name[name].type not in ("revolute", "continuous", "prismatic", "floating",
                                          "planar"):
                raise JointSelectionError(
                    f"joint '{name}' in URDF {desc.origin} is {by_name[name].type}, not movable; "
                    f"movable joints: {valid}"
                )
        duplicates = {n for n in selection if selection.count(n) > 1}
        if duplicates:
            raise JointSelectionError(f"joint(s) selected twice: {', '.join(sorted(duplicates))}")
    for name in selection:
        info = by_name[name]
        if info.type not in ONE_DOF_TYPES:
            raise JointSelectionError(
                f"joint '{name}' in URDF {desc.origin} is a {info.type} joint; a leg takes "
                f"revolute, continuous or prismatic joints (select others with joints=...)"
            )
        if info.mimic is not None:
            raise JointSelectionError(
                f"joint '{name}' in URDF {desc.origin} mimics '{info.mimic}'; mimic joints are "
                f"not supported in a leg (leave it out of joints=... to lock it)"
            )
    return selection


def package_folders(package_dirs: object) -> list[str | os.PathLike] | None:
    """``package_dirs`` as a list of folders (one folder is a list of one), else named.

    The check of every loader taking ``package_dirs`` (:func:`load_leg`,
    :func:`~uwrctl_pin.robot.load_robot`): a number, a mapping or a list holding anything
    but paths is a ParameterError, never the TypeError of iterating it.
    """
    if isinstance(package_dirs, str | os.PathLike):
        return [package_dirs]
    if package_dirs is not None and not (
            isinstance(package_dirs, list | tuple)
            and all(isinstance(d, str | os.PathLike) for d in package_dirs)):
        raise ParameterError(f"package_dirs must be a folder or a list of folders, got "
                             f"{package_dirs!r:.60}")
    return None if package_dirs is None else list(package_dirs)


def gravity_vector(gravity: ArrayLike | None) -> np.ndarray | None:
    if gravity is None:
        return None
    try:
        g = np.asarray(gravity, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(
            f"gravity must be a magnitude or a finite 3-vector, got {gravity!r}"
        ) from None
    if g.shape == ():
        g = np.array([0.0, 0.0, -float(g)])
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ShapeError(f"gravity must be a magnitude or a finite 3-vector, got {gravity!r}")
    return g


def _moved_links(desc: URDFDescription, selection: list[str]) -> tuple[LinkMass, ...]:
    children: dict[str, list[str]] = {}
    for joint in desc.joints:
        children.setdefault(joint.parent, []).append(joint.child)
    by_name = desc.joint_map
    seen: list[str] = []
    stack = [by_name[name].child for name in selection]
    while stack:
        link = stack.pop(0)
        if link in seen:
            continue
        seen.append(link)
        stack.extend(children.get(link, []))
    masses = desc.link_map
    return tuple(LinkMass(name, masses[name].mass) for name in seen if name in masses)


def load_leg(
    source: str | os.PathLike,
    joints: list[str] | tuple[str, ...] | str | None = None,
    package_dirs: list[str | os.PathLike] | str | os.PathLike | None = None,
    gravity: float | np.ndarray | None = None,
    locked: dict[str, float] | None = None,
    name: str | None = None,
    geometry: bool = True,
) -> Leg:
    """Load a leg from a URDF, locking every joint that is not selected.

    The base is fixed (no free flyer); a floating joint in the file is locked like any
    unselected joint.

    Args:
        source: URDF path, or the URDF's XML text.
        joints: Joint names (list or comma-separated string) forming the leg; None takes
            every movable joint. The leg's coordinate order is the kinematic order.
        package_dirs: Folders for ``package://`` URIs (one path or a list).
        gravity: Gravity magnitude along -z [m/s^2] or a 3-vector; None keeps 9.81 along -z.
        locked: Positions [rad or m] of locked one-DoF joints; others stay at Pinocchio's
            neutral configuration.
        name: Leg name; default the URDF's robot name.
        geometry: Load the visual geometry (needed by the viewer); meshes must then exist.

    Returns:
        The leg.

    Raises:
        URDFError: The file is missing or malformed, has no movable joint, a bad inertial
            or a missing mesh, or the leg it gives has a singular inertia matrix.
        JointSelectionError: An unknown, floating, planar or mimic joint is selected.
    """
    # Argument types first: each wrong one is named here, not deep inside numpy/Pinocchio.
    if not isinstance(source, str | os.PathLike):
        raise URDFError(f"a leg's source is a URDF file path or the URDF's XML text, got "
                        f"{type(source).__name__} {source!r:.40}")
    package_dirs = package_folders(package_dirs)
    if joints is not None and not isinstance(joints, str) and not (
            isinstance(joints, list | tuple) and all(isinstance(j, str) for j in joints)):
        raise JointSelectionError(f"joints must be a list of joint names or a comma-separated "
                                  f"string, got {joints!r:.60}")
    if locked is not None and not (isinstance(locked, dict)
                                   and all(isinstance(k, str) for k in locked)):
        raise JointSelectionError(f"locked must map joint names to positions, got "
                                  f"{locked!r:.60}")
    locked_values: dict[str, float] = {}
    for joint_name, value in (locked or {}).items():
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer
                                                     | np.floating):
            raise ParameterError(f"locked joint '{joint_name}' needs a position in rad or m, "
                                 f"got {value!r}")
        if not np.isfinite(float(value)):
            raise ParameterError(f"locked joint '{joint_name}' needs a finite position, "
                                 f"got {value!r}")
        locked_values[joint_name] = float(value)
    if name is not None and not isinstance(name, str):
        raise ParameterError(f"name must be a string, got {name!r:.40}")
    dirs = [str(d) for d in (package_dirs or [])]
    desc = read_urdf(source, dirs, check_meshes=geometry)
    selection = _select_joints(desc, joints)
    selected_and_locked = sorted(set(selection) & set(locked_values))
    if selected_and_locked:
        raise JointSelectionError(
            f"joint(s) {', '.join(selected_and_locked)} of URDF {desc.origin} are both "
            f"selected and locked; a locked joint is one left out of joints=...")
    g = gravity_vector(gravity)
    # Pinocchio resolves relative mesh paths only against package_dirs, while read_urdf
    # (like ROS) resolves them against the URDF's folder: put that folder first.
    mesh_dirs = dirs if desc.origin == "<string>" else [str(Path(desc.origin).resolve().parent),
                                                        *dirs]
    xml = _pinocchio_xml(desc)
    try:
        full = pin.buildModelFromXML(xml)
        visual = None
        collision = None
        if geometry:
            visual = pin.buildGeomFromUrdfString(
                full, xml, pin.GeometryType.VISUAL, package_dirs=mesh_dirs
            )
            collision = pin.buildGeomFromUrdfString(
                full, xml, pin.GeometryType.COLLISION, package_dirs=mesh_dirs
            )
    except Exception as exc:  # Pinocchio raises RuntimeError/ValueError with C++ text
        raise URDFError(
            f"Pinocchio cannot build URDF {desc.origin}: {_pinocchio_reason(exc)}"
        ) from None

    reference = _locked_configuration(full, locked_values, f"URDF {desc.origin}")
    to_lock = [full.getJointId(n) for n in full.names[1:] if n not in selection]
    try:
        if visual is not None and collision is not None:
            model, (visual, collision) = pin.buildReducedModel(
                full, [visual, collision], to_lock, reference)
        else:
            model = pin.buildReducedModel(full, to_lock, reference)
    except Exception as exc:  # Pinocchio's C++ text, e.g. an ambiguous frame name
        raise URDFError(
            f"Pinocchio cannot lock the unselected joints of URDF {desc.origin}: "
            f"{_pinocchio_reason(exc)}"
        ) from None
    if g is not None:
        model.gravity.linear = g

    order = list(model.names[1:])
    by_name = desc.joint_map
    leg = Leg(
        model=model,
        visual_model=visual,
        collision_model=collision,
        joint_types=tuple(by_name[n].type for n in order),
        lower=np.array([by_name[n].lower for n in order]),
        upper=np.array([by_name[n].upper for n in order]),
        velocity_limit=np.array([by_name[n].velocity for n in order]),
        effort_limit=np.array([by_name[n].effort for n in order]),
        link_masses=_moved_links(desc, order),
        name=name or desc.name,
        source=desc.origin,
        package_dirs=tuple(dirs),
    )
    _check_inertia_matrix(leg)
    return leg



def _locked_configuration(model: pin.Model, locked: Mapping[str, float],
                          where: str) -> np.ndarray:
    """Pinocchio's neutral configuration with the ``locked`` one-DoF joints set [rad or m].

    ``where`` ends the message of an unknown joint (the file or model, and what it has).
    """
    reference = pin.neutral(model)
    for joint_name, value in locked.items():
        if not model.existJointName(joint_name):
            raise JointSelectionError(f"locked joint '{joint_name}' not in {where}")
        joint = model.joints[model.getJointId(joint_name)]
        if joint.nv != 1:
            raise JointSelectionError(f"locked joint '{joint_name}' is not a one-DoF joint")
        if joint.nq == 2:  # continuous joint: Pinocchio stores (cos, sin)
            reference[joint.idx_q] = np.cos(float(value))
            reference[joint.idx_q + 1] = np.sin(float(value))
        else:
            reference[joint.idx_q] = float(value)
    return reference

def _pinocchio_reason(exc: Exception) -> str:
    """The useful part of a Pinocchio/coal exception text, on one line.

    coal's mesh loader writes ``From file: <C++ source>`` / ``in function: <signature>`` /
    ``at line: N`` / ``message: <reason>`` plus detail lines; keep the reason and details.
    """
    lines = [line.strip() for line in str(exc).strip().splitlines() if line.strip()]
    noise = ("From file:", "in function:", "at line:")
    kept = [line for line in lines if not line.startswith(noise)]
    kept = [line[len("message:"):].strip() if line.startswith("message:") else line
            for line in kept]
    return " ".join(kept) if kept else type(exc).__name__


def pinocchio_xml(desc: URDFDescription) -> str:
    """The URDF text Pinocchio should build (links renamed where a joint has their name).

    See :func:`_pinocchio_xml`; public for the whole-robot loader (``robot/``).
    """
    return _pinocchio_xml(desc)


def _pinocchio_xml(desc: URDFDescription) -> str:
    """The URDF text for Pinocchio, with links renamed where a joint has the same name.

    Pinocchio gives a link and a joint of the same name two frames of that name, and
    ``buildReducedModel`` then fails on the ambiguous name (anymal_c's ``LF_HAA`` is both).
    Such a link becomes ``<name>_link`` in the Pinocchio model (its frame name); the leg's
    ``link_masses`` keep the names of the file.
    """
    joint_names = {joint.name for joint in desc.joints}
    clashes = [link.name for link in desc.links if link.name in joint_names]
    if not clashes:
        return desc.xml
    taken = joint_names | {link.name for link in desc.links}
    rename: dict[str, str] = {}
    for name in clashes:
        new, k = f"{name}_link", 2
        while new in taken:
            new, k = f"{name}_link{k}", k + 1
        taken.add(new)
        rename[name] = new
    root = etree.fromstring(desc.xml.encode("utf-8"))
    for element in root.findall("link"):
        element.set("name", rename.get(element.get("name"), element.get("name")))
    for element in root.findall("joint/parent") + root.findall("joint/child"):
        element.set("link", rename.get(element.get("link"), element.get("link")))
    return etree.tostring(root, encoding="unicode")


def _check_inertia_matrix(leg: Leg) -> None:
    """Reject legs whose M(q) is singular: a joint that moves no mass or inertia."""
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(leg.lower), leg.lower, -np.pi)
    hi = np.where(np.isfinite(leg.upper), leg.upper, np.pi)
    for q in (np.clip(np.zeros(leg.p), lo, hi), rng.uniform(lo, hi)):
        M = leg.mass_matrix(q)
        diag = np.diag(M)
        for k in np.flatnonzero(diag <= 1e-12):
            raise URDFError(
                f"URDF {leg.source}: joint '{leg.joint_names[k]}' moves no mass or inertia "
                f"(M[{k},{k}] = {diag[k]:.3g}); check the <inertial> of the links it carries"
            )
        eig = np.linalg.eigvalsh(M)
        if eig[0] <= 1e-12 * max(1.0, eig[-1]):
            raise URDFError(
                f"URDF {leg.source}: the leg's inertia matrix is singular (eigenvalues "
                f"{np.array2string(eig, precision=3)}); some joint moves no inertia"
            )


def paper_leg() -> Leg:
    """The two-link leg of the paper's Sect. 4 (``urdf/uwr_leg_2link.urdf``, g = 9.8).

    Link 1 is the physically valid equivalent described in ``docs/design.md``: it has the
    paper's first and second moments about joint 1, so M, C and g equal the printed ones.
    """
    return load_leg(bundled_urdf("uwr_leg_2link"), gravity=PAPER_GRAVITY, name="uwr_leg_2link")


def example_robot_leg(
    robot: str,
    joints: list[str] | tuple[str, ...] | str | None = None,
    locked: dict[str, float] | None = None,
    gravity: float | np.ndarray | None = None,
    geometry: bool = True,
) -> Leg:
    """A leg of an example-robot-data robot, e.g. ``example_robot_leg("solo12")``.

    Args:
        robot: Short name (solo12, hyq, anymal, ur5, panda, double_pendulum, ...) or a
            URDF path below example-robot-data's ``robots/`` folder.
        joints: The leg's joints; None takes the robot's default leg (solo12's FL leg,
            hyq's and anymal's LF leg, panda's 7 arm joints) or all movable joints.
        locked: Positions of locked joints (see :func:`load_leg`).
        gravity: As in :func:`load_leg`.
        geometry: Load the visual meshes.
    """
    path, entry = example_robot_urdf(robot)
    return load_leg(
        path,
        joints=joints if joints is not None else entry.default_joints,
        package_dirs=[example_robot_data_share()],
        gravity=gravity,
        locked=locked,
        name=robot if joints is None else None,
        geometry=geometry,
    )


def serial_leg(n: int, **kwargs: Any) -> Leg:
    """An n-link generated serial chain (see :func:`uwrctl_pin.legs.urdf.serial_chain_urdf`).

    Keyword arguments go to ``serial_chain_urdf``; ``gravity`` goes to :func:`load_leg`.
    """
    gravity = kwargs.pop("gravity", None)
    return load_leg(serial_chain_urdf(n, **kwargs), gravity=gravity)


def bundled_leg(name: str, gravity: float | None = None) -> Leg:
    """A leg from a URDF shipped in the package (``uwr_leg_2link``, ``uwr_leg_3link``)."""
    path: Path = bundled_urdf(name)
    return load_leg(path, gravity=gravity, name=name)


# ---------------------------------------------------------------------- Leg.from_model
#: Pinocchio joint models of one coordinate and the URDF type each one stands for.
_PINOCCHIO_ONE_DOF: dict[str, str] = {
    **{f"JointModelR{axis}": "revolute" for axis in "XYZ"},
    "JointModelRevoluteUnaligned": "revolute",
    **{f"JointModelRUB{axis}": "continuous" for axis in "XYZ"},
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    **{f"JointModelP{axis}": "prismatic" for axis in "XYZ"},
    "JointModelPrismaticUnaligned": "prismatic",
}

#: Root joints that make a floating base.
_FLOATING_ROOTS = ("JointModelFreeFlyer", "JointModelPlanar")


def _model_limit(values: np.ndarray, sign: float) -> np.ndarray:
    """Limits of a Pinocchio model with its "none" (+-DBL_MAX) written as +-inf."""
    values = np.array(values, dtype=float)
    values[np.abs(values) >= 1e300] = sign * np.inf
    return values


def _leg_from_model(
    model: pin.Model,
    visual_model: pin.GeometryModel | None,
    collision_model: pin.GeometryModel | None,
    joints: Sequence[str] | str | None,
    locked: dict[str, float] | None,
    name: str | None,
    gravity: ArrayLike | None,
) -> Leg:
    """Body of :meth:`Leg.from_model`."""
    label = f"model '{model.name}'" if model.name else "the Pinocchio model"
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if model.parents[j] == 0 and kind in _FLOATING_ROOTS:
            raise JointSelectionError(
                f"root joint '{model.names[j]}' of {label} is a {kind[len('JointModel'):]} "
                f"joint; a leg needs a fixed base (build the model without a root joint)"
            )
    movable = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nv > 0]
    if not movable:
        raise JointSelectionError(f"{label} has no joint with a degree of freedom")
    if joints is None:
        selection = list(movable)
    else:
        if isinstance(joints, str):
            joints = [n.strip() for n in joints.split(",") if n.strip()]
        selection = list(joints)
        if not selection:
            raise JointSelectionError(f"empty joint selection for {label}")
        duplicates = {n for n in selection if selection.count(n) > 1}
        if duplicates:
            raise JointSelectionError(f"joint(s) selected twice: {', '.join(sorted(duplicates))}")
    valid = ", ".join(movable)
    for joint_name in selection:
        if joint_name not in movable:
            raise JointSelectionError(
                f"unknown joint '{joint_name}' in {label}; joints: {valid}")
        kind = model.joints[model.getJointId(joint_name)].shortname()
        if kind not in _PINOCCHIO_ONE_DOF:
            raise JointSelectionError(
                f"joint '{joint_name}' in {label} is a {kind}; a leg takes one-DoF revolute, "
                f"continuous or prismatic joints (leave it out of joints=... to lock it)"
            )
    reference = _locked_configuration(model, locked or {}, f"{label}; joints: {valid}")
    to_lock = [model.getJointId(n) for n in model.names[1:] if n not in selection]
    geometries = [g for g in (visual_model, collision_model) if g is not None]
    if geometries:
        reduced, reduced_geometries = pin.buildReducedModel(model, geometries, to_lock,
                                                            reference)
        reduced_geometries = list(reduced_geometries)
        visual = reduced_geometries.pop(0) if visual_model is not None else None
        collision = reduced_geometries.pop(0) if collision_model is not None else None
    else:
        reduced = pin.buildReducedModel(model, to_lock, reference)
        visual = collision = None
    g = gravity_vector(gravity)
    if g is not None:
        reduced.gravity.linear = g

    types, lower, upper = [], [], []
    lo_model = _model_limit(reduced.lowerPositionLimit, -1.0)
    hi_model = _model_limit(reduced.upperPositionLimit, 1.0)
    for j in range(1, reduced.njoints):
        joint = reduced.joints[j]
        kind = _PINOCCHIO_ONE_DOF[joint.shortname()]
        types.append(kind)
        bounded = kind != "continuous"
        lower.append(lo_model[joint.idx_q] if bounded else -np.inf)
        upper.append(hi_model[joint.idx_q] if bounded else np.inf)
    link_masses = []
    for j in range(1, reduced.njoints):
        bodies = [f.name for f in reduced.frames
                  if f.type == pin.FrameType.BODY and f.parentJoint == j]
        link_masses.append(LinkMass(bodies[0] if bodies else f"{reduced.names[j]} body",
                                    float(reduced.inertias[j].mass)))
    leg = Leg(
        model=reduced,
        visual_model=visual,
        collision_model=collision,
        joint_types=tuple(types),
        lower=np.array(lower),
        upper=np.array(upper),
        velocity_limit=_model_limit(reduced.velocityLimit, 1.0),
        effort_limit=_model_limit(reduced.effortLimit, 1.0),
        link_masses=tuple(link_masses),
        name=name or model.name or "leg",
        source=f"<pinocchio model {model.name}>" if model.name else "<pinocchio model>",
    )
    _check_inertia_matrix(leg)
    return leg
