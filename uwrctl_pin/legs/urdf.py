"""Reading URDFs before Pinocchio sees them, and writing parametric serial chains.

yourdfpy does the parsing: it gives joint types, limits, mimic tags, inertials and mesh
file names as plain Python objects, so every defect can be reported by name before
Pinocchio turns it into a C++ exception. Pinocchio then builds the model from the same text.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from lxml import etree

from ..exceptions import URDFError
from ..interrupts import deferred_signals

__all__ = [
    "JointInfo",
    "LinkInfo",
    "URDFDescription",
    "read_urdf",
    "serial_chain_urdf",
    "MOVABLE_TYPES",
    "ONE_DOF_TYPES",
]


def _yourdfpy():
    """yourdfpy, imported on first use with SIGINT/SIGTERM held back.

    yourdfpy imports trimesh, whose import catches BaseException (a Ctrl-C in it would be
    swallowed); it also costs most of the package's import time (0.8 s).
    """
    with deferred_signals():
        import yourdfpy
    return yourdfpy

#: URDF joint types Pinocchio turns into a joint with degrees of freedom.
MOVABLE_TYPES = ("revolute", "continuous", "prismatic", "floating", "planar")
#: Joint types a leg may be built from: one coordinate each.
ONE_DOF_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class JointInfo:
    """One URDF joint as declared in the file.

    Attributes:
        name: Joint name.
        type: URDF joint type (revolute, continuous, prismatic, fixed, floating, planar).
        parent: Parent link name.
        child: Child link name.
        lower: Lower position limit [rad or m]; -inf where absent or continuous.
        upper: Upper position limit [rad or m]; +inf where absent or continuous.
        velocity: Velocity limit [rad/s or m/s]; inf where absent.
        effort: Effort limit [N m or N]; inf where absent.
        mimic: Name of the joint this one mimics, or None.
    """

    name: str
    type: str
    parent: str
    child: str
    lower: float = -np.inf
    upper: float = np.inf
    velocity: float = np.inf
    effort: float = np.inf
    mimic: str | None = None


@dataclass(frozen=True)
class LinkInfo:
    """One URDF link: its mass [kg] (0 without <inertial>) and visual mesh file names."""

    name: str
    mass: float
    inertia: np.ndarray | None
    meshes: tuple[str, ...] = ()


@dataclass(frozen=True)
class URDFDescription:
    """What a URDF declares, checked for the defects Pinocchio reports badly.

    Attributes:
        xml: The URDF text, as given.
        origin: File path, or "<string>" for XML given directly.
        name: The robot's name.
        joints: Every joint, in file order.
        links: Every link, in file order.
    """

    xml: str
    origin: str
    name: str
    joints: tuple[JointInfo, ...]
    links: tuple[LinkInfo, ...] = field(repr=False)

    @property
    def joint_map(self) -> dict[str, JointInfo]:
        """Joints by name."""
        return {j.name: j for j in self.joints}

    @property
    def link_map(self) -> dict[str, LinkInfo]:
        """Links by name."""
        return {link.name: link for link in self.links}

    @property
    def movable_joints(self) -> tuple[JointInfo, ...]:
        """Joints with degrees of freedom, in file order."""
        return tuple(j for j in self.joints if j.type in MOVABLE_TYPES)


def _finite_or(value: str | float | None, default: float) -> float:
    return default if value is None else float(value)


def _is_xml_text(source: str) -> bool:
    return source.lstrip().startswith("<")


def _read_source(source: str | os.PathLike) -> tuple[str, str]:
    """Return (xml text, origin) for a URDF path or an XML string."""
    if not isinstance(source, str | os.PathLike):
        raise URDFError(f"a URDF is a file path or XML text, got {type(source).__name__}")
    if isinstance(source, str) and _is_xml_text(source):
        return source, "<string>"
    if isinstance(source, str) and not source.strip():
        raise URDFError("empty URDF source: give a file path or the URDF's XML text")
    path = Path(source)
    if not path.is_file():
        raise URDFError(f"URDF file not found: {path}")
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise URDFError(f"cannot read URDF file {path}: {exc}") from None


def resolve_mesh(filename: str, urdf_dir: Path | None, package_dirs: list[Path]) -> Path | None:
    """Map a URDF mesh file name to an existing file, or None.

    Args:
        filename: As written in the URDF: ``package://pkg/...``, ``file://...``, relative
            (to the URDF's folder) or absolute.
        urdf_dir: The URDF's folder (None for XML given as a string).
        package_dirs: Folders searched for ``package://`` resources; a package ``pkg`` is
            looked up as ``dir/pkg`` and, as ROS does for a package root, ``dir`` itself.
    """
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        package, _, relative = rest.partition("/")
        for base in package_dirs:
            for candidate in (base / package / relative, base / relative):
                if candidate.is_file():
                    return candidate
        return None
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    path = Path(filename)
    if not path.is_absolute() and urdf_dir is not None:
        path = urdf_dir / path
    return path if path.is_file() else None


def read_urdf(
    source: str | os.PathLike,
    package_dirs: Sequence[str | os.PathLike] | None = None,
    check_meshes: bool = True,
) -> URDFDescription:
    """Parse and check a URDF given as a path or as XML text.

    Args:
        source: Path to a ``.urdf`` file, or the URDF's XML text (starts with ``<``).
        package_dirs: Folders where ``package://`` mesh URIs are resolved.
        check_meshes: When true, every visual mesh file must exist.

    Returns:
        The URDF's joints and links.

    Raises:
        URDFError: Missing file, malformed XML, no ``<robot>`` root, a negative mass, an
            inertia that is not positive semi-definite, a missing mesh file, or any other
            defect yourdfpy reports; the message names the file and the element.
    """
    xml, origin = _read_source(source)
    try:
        root = etree.fromstring(xml.encode("utf-8"))
    except etree.XMLSyntaxError as exc:
        raise URDFError(f"malformed XML in URDF {origin}: {exc}") from None
    if root.tag != "robot":
        raise URDFError(f"URDF {origin} has root element <{root.tag}>, expected <robot>")
    if root.get("name") is None:
        raise URDFError(f"URDF {origin}: <robot> has no name attribute")
    _check_structure(root, origin)
    try:
        urdf = _yourdfpy().URDF.load(
            io.BytesIO(xml.encode("utf-8")), build_scene_graph=False, load_meshes=False
        )
    except Exception as exc:  # yourdfpy raises KeyError/TypeError/ValueError on bad tags
        raise URDFError(f"invalid URDF {origin}: {type(exc).__name__}: {exc}") from None

    joints = []
    for joint in urdf.robot.joints:
        limit = joint.limit
        unbounded = joint.type in ("continuous", "floating", "planar")
        joints.append(
            JointInfo(
                name=joint.name,
                type=joint.type,
                parent=joint.parent,
                child=joint.child,
                lower=-np.inf if unbounded or limit is None else _finite_or(limit.lower, -np.inf),
                upper=np.inf if unbounded or limit is None else _finite_or(limit.upper, np.inf),
                velocity=np.inf if limit is None else _finite_or(limit.velocity, np.inf),
                effort=np.inf if limit is None else _finite_or(limit.effort, np.inf),
                mimic=None if joint.mimic is None else joint.mimic.joint,
            )
        )
    urdf_dir = None if origin == "<string>" else Path(origin).resolve().parent
    dirs = [Path(d) for d in (package_dirs or [])]
    links = []
    for link in urdf.robot.links:
        mass, inertia = 0.0, None
        if link.inertial is not None:
            mass = float(link.inertial.mass or 0.0)
            inertia = None if link.inertial.inertia is None else np.array(link.inertial.inertia)
            _check_inertial(origin, link.name, mass, inertia)
        meshes = tuple(
            v.geometry.mesh.filename
            for v in link.visuals
            if v.geometry is not None and v.geometry.mesh is not None
        )
        if check_meshes:
            for filename in meshes:
                if resolve_mesh(filename, urdf_dir, dirs) is None:
                    where = f"package_dirs {[str(d) for d in dirs]}" if dirs else "no package_dirs"
                    raise URDFError(
                        f"URDF {origin}: mesh file of link '{link.name}' not found: "
                        f"{filename} ({where})"
                    )
        links.append(LinkInfo(link.name, mass, inertia, meshes))
    return URDFDescription(xml, origin, urdf.robot.name, tuple(joints), tuple(links))


#: Joint types of the URDF specification.
URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def _floats(text: str | None, count: int) -> list[float] | None:
    """``count`` finite floats from a whitespace-separated attribute, or None if not that.

    NaN and inf are refused here: urdfdom accepts them and Pinocchio then builds a model
    whose terms are NaN, failing much later without naming the element.
    """
    if text is None:
        return None
    try:
        values = [float(x) for x in text.split()]
    except ValueError:
        return None
    if len(values) != count or not all(np.isfinite(values)):
        return None
    return values


def _check_origins(root: Any, origin: str) -> None:  # an lxml element (no stubs)
    """Every ``<origin xyz rpy>`` (joints, inertials, visuals, collisions) is 3 finite numbers."""
    for parent in root.iter("joint", "link"):
        for element in parent.iter("origin"):
            for key in ("xyz", "rpy"):
                if element.get(key) is not None and _floats(element.get(key), 3) is None:
                    owner = element.getparent()
                    where = parent.tag if owner is parent else f"{owner.tag} of {parent.tag}"
                    raise URDFError(
                        f"URDF {origin}: <origin {key}> of {where} '{parent.get('name')}' "
                        f"must be 3 finite numbers, got {element.get(key)!r}")


def _check_structure(root: Any, origin: str) -> None:
    """Reject what urdfdom (Pinocchio's parser) would refuse with an anonymous C++ error.

    urdfdom prints its reason on the process's stderr and Pinocchio then raises "The XML
    stream does not contain a valid URDF model"; these checks name the element instead.
    """
    links: list[str] = []
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            raise URDFError(f"URDF {origin}: a <link> has no name attribute")
        if name in links:
            raise URDFError(f"URDF {origin}: link '{name}' is declared twice")
        links.append(name)
        mass = element.find("inertial/mass")
        if mass is not None and _floats(mass.get("value"), 1) is None:
            raise URDFError(
                f"URDF {origin}: link '{name}' has an invalid mass value {mass.get('value')!r}"
            )
        inertia = element.find("inertial/inertia")
        if inertia is not None:
            for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                if inertia.get(key) is not None and _floats(inertia.get(key), 1) is None:
                    raise URDFError(
                        f"URDF {origin}: link '{name}' has an invalid inertia {key}="
                        f"{inertia.get(key)!r}"
                    )
    if not links:
        raise URDFError(f"URDF {origin} declares no <link>")
    joints: list[str] = []
    parent_joint: dict[str, str] = {}
    for element in root.findall("joint"):
        name = element.get("name")
        if not name:
            raise URDFError(f"URDF {origin}: a <joint> has no name attribute")
        if name in joints:
            raise URDFError(f"URDF {origin}: joint '{name}' is declared twice")
        joints.append(name)
        kind = element.get("type")
        if kind not in URDF_JOINT_TYPES:
            raise URDFError(
                f"URDF {origin}: joint '{name}' has type {kind!r}; URDF joint types are "
                f"{', '.join(URDF_JOINT_TYPES)}"
            )
        ends = {}
        for tag in ("parent", "child"):
            end = element.find(tag)
            link = None if end is None else end.get("link")
            if not link:
                raise URDFError(f"URDF {origin}: joint '{name}' has no <{tag} link=\"...\"/>")
            if link not in links:
                raise URDFError(
                    f"URDF {origin}: {tag} link '{link}' of joint '{name}' is not declared"
                )
            ends[tag] = link
        if ends["parent"] == ends["child"]:
            raise URDFError(f"URDF {origin}: joint '{name}' connects link '{ends['child']}' "
                            f"to itself")
        if ends["child"] in parent_joint:
            raise URDFError(
                f"URDF {origin}: link '{ends['child']}' is the child of two joints, "
                f"'{parent_joint[ends['child']]}' and '{name}'"
            )
        parent_joint[ends["child"]] = name
        limit = element.find("limit")
        if limit is None and kind in ("revolute", "prismatic"):
            raise URDFError(f"URDF {origin}: {kind} joint '{name}' has no <limit> (URDF "
                            f"requires effort and velocity limits for it)")
        if limit is not None:
            for key in ("effort", "velocity"):
                if _floats(limit.get(key), 1) is None:
                    raise URDFError(
                        f"URDF {origin}: <limit> of joint '{name}' needs a numeric {key} "
                        f"attribute, got {limit.get(key)!r}"
                    )
            for key in ("lower", "upper"):
                if limit.get(key) is not None and _floats(limit.get(key), 1) is None:
                    raise URDFError(
                        f"URDF {origin}: <limit> of joint '{name}' has an invalid {key} "
                        f"{limit.get(key)!r}"
                    )
            for key in ("effort", "velocity"):
                if (_floats(limit.get(key), 1) or [0.0])[0] < 0:
                    raise URDFError(f"URDF {origin}: <limit> of joint '{name}' has a negative "
                                    f"{key} {limit.get(key)!r}")
            lower = _floats(limit.get("lower"), 1) or [0.0]
            upper = _floats(limit.get("upper"), 1) or [0.0]
            if kind in ("revolute", "prismatic") and lower[0] > upper[0]:
                raise URDFError(f"URDF {origin}: joint '{name}' has lower limit {lower[0]:g} "
                                f"> upper limit {upper[0]:g}")
        axis = element.find("axis")
        if axis is not None and axis.get("xyz") is not None:
            xyz = _floats(axis.get("xyz"), 3)
            if xyz is None:
                raise URDFError(
                    f"URDF {origin}: joint '{name}' has a malformed axis xyz={axis.get('xyz')!r} "
                    f"(3 finite numbers)"
                )
            if kind in ("revolute", "continuous", "prismatic") and not any(xyz):
                raise URDFError(f"URDF {origin}: joint '{name}' has a zero axis")
    roots = [link for link in links if link not in parent_joint]
    if not roots:
        raise URDFError(f"URDF {origin}: no root link; the joints form a cycle")
    if len(roots) > 1:
        raise URDFError(
            f"URDF {origin} is not one tree: {len(roots)} root links "
            f"({', '.join(roots[:5])}{', ...' if len(roots) > 5 else ''}); "
            f"every link but the root must be the child of a joint"
        )
    # One root and one parent per link can still hide a cycle apart from the root
    # (c -> d -> c): every link must be reached from the root.
    children: dict[str, list[str]] = {}
    for element in root.findall("joint"):
        children.setdefault(element.find("parent").get("link"), []).append(
            element.find("child").get("link"))
    reached, stack = {roots[0]}, [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in reached:
                reached.add(child)
                stack.append(child)
    unreached = [link for link in links if link not in reached]
    if unreached:
        raise URDFError(
            f"URDF {origin}: link(s) {', '.join(unreached[:5])}"
            f"{', ...' if len(unreached) > 5 else ''} are not connected to the root link "
            f"'{roots[0]}' (their joints form a cycle)")
    _check_origins(root, origin)
    _check_shapes(root, origin)


#: Size attributes of URDF's primitive shapes (how many numbers each holds).
_SHAPE_SIZES = {"sphere": (("radius", 1),), "box": (("size", 3),),
                "cylinder": (("radius", 1), ("length", 1)), "capsule": (("radius", 1),
                                                                        ("length", 1))}


def _check_shapes(root: Any, origin: str) -> None:  # an lxml element (no stubs)
    """Every primitive shape's size is finite and >= 0.

    A negative radius, side or length gives a negative volume, hence negative buoyancy,
    added mass and drag (the water model reads the collision shapes), silently.
    """
    for link in root.iter("link"):
        for geometry in link.iter("geometry"):
            for shape in geometry:
                for key, count in _SHAPE_SIZES.get(shape.tag, ()):
                    text = shape.get(key)
                    if text is None:
                        continue
                    values = _floats(text, count)
                    if values is None or min(values) < 0:
                        where = geometry.getparent().tag
                        raise URDFError(
                            f"URDF {origin}: <{shape.tag} {key}> of the {where} of link "
                            f"'{link.get('name')}' must be {count} finite number(s) >= 0 [m], "
                            f"got {text!r}")


def _check_inertial(origin: str, link: str, mass: float, inertia: np.ndarray | None) -> None:
    if not np.isfinite(mass) or mass < 0.0:
        raise URDFError(f"URDF {origin}: link '{link}' has an invalid mass {mass!r} kg")
    if inertia is None:
        return
    if not np.all(np.isfinite(inertia)):
        raise URDFError(f"URDF {origin}: link '{link}' has a non-finite inertia")
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    scale = max(1.0, float(np.max(np.abs(eig))))
    if eig[0] < -1e-12 * scale:
        raise URDFError(
            f"URDF {origin}: link '{link}' has an inertia that is not positive semi-definite "
            f"(eigenvalues {np.array2string(eig, precision=4)} kg m^2)"
        )


_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def serial_chain_urdf(
    n: int,
    *,
    total_length: float = 1.0,
    total_mass: float = 2.0,
    axes: str = "yxz",
    joint_type: str = "revolute",
    effort: float = 200.0,
    velocity: float = 20.0,
    name: str | None = None,
) -> str:
    """Write the URDF of an n-link serial chain with uniform slender links.

    Link k is a cylinder of length ``total_length / n`` and mass ``total_mass / n`` along
    the local z axis (hanging down at q = 0); joint k turns about ``axes[k % len(axes)]``.
    Scaling by n keeps the chain's size and weight the same for every n, so p = 1 and p = 24
    ask comparable torques.

    Args:
        n: Number of links and joints (>= 1).
        total_length: Chain length [m].
        total_mass: Chain mass [kg].
        axes: Cycle of joint axes, letters from "xyz".
        joint_type: "revolute" (limits +-pi) or "continuous".
        effort: Effort limit per joint [N m].
        velocity: Velocity limit per joint [rad/s].
        name: Robot name; default ``serial_<n>``.

    Returns:
        The URDF as XML text.
    """
    from ..exceptions import ParameterError

    if not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError(f"serial chain needs n >= 1 links, got n = {n!r}")
    if not (total_length > 0 and total_mass > 0):
        raise ParameterError(
            f"serial chain needs total_length > 0 and total_mass > 0, "
            f"got {total_length!r} m and {total_mass!r} kg"
        )
    if not axes or any(a not in _AXES for a in axes):
        raise ParameterError(f"axes must be letters from 'xyz', got {axes!r}")
    if joint_type not in ("revolute", "continuous"):
        raise ParameterError(f"joint_type must be 'revolute' or 'continuous', got {joint_type!r}")
    yourdfpy = _yourdfpy()
    length, mass = total_length / n, total_mass / n
    radius = 0.02
    i_perp = mass * (3 * radius**2 + length**2) / 12.0
    i_axis = 0.5 * mass * radius**2
    robot = yourdfpy.Robot(name=name or f"serial_{n}")
    robot.links.append(yourdfpy.Link(name="base"))
    parent = "base"
    for k in range(n):
        link = f"link{k + 1}"
        centre = np.eye(4)
        centre[2, 3] = -length / 2
        cylinder = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length))
        robot.links.append(
            yourdfpy.Link(
                name=link,
                inertial=yourdfpy.Inertial(
                    origin=centre, mass=mass, inertia=np.diag([i_perp, i_perp, i_axis])
                ),
                visuals=[yourdfpy.Visual(name=f"{link}_visual", origin=centre, geometry=cylinder)],
            )
        )
        origin = np.eye(4)
        if k > 0:
            origin[2, 3] = -length
        limit = yourdfpy.Limit(effort=effort, velocity=velocity)
        if joint_type == "revolute":
            limit = yourdfpy.Limit(effort=effort, velocity=velocity, lower=-np.pi, upper=np.pi)
        robot.joints.append(
            yourdfpy.Joint(
                name=f"joint{k + 1}",
                type=joint_type,
                parent=parent,
                child=link,
                origin=origin,
                axis=np.array(_AXES[axes[k % len(axes)]]),
                limit=limit,
            )
        )
        parent = link
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    text = urdf.write_xml_string()
    return text.decode("utf-8") if isinstance(text, bytes) else text
