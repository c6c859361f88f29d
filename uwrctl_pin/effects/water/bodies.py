"""Hydrodynamic properties of each moving link, from its collision geometry (coal).

For every link a Pinocchio model moves (a BODY frame on a joint other than the universe)
this module gathers the collision shapes attached to it (``leg.collision_model``; shape
volumes and centroids from coal, meshes included) and derives:

* the displaced volume V [m^3] and the centre of buoyancy (the volume centroid);
* the added-mass matrix M_A (6 x 6, Pinocchio's (linear, angular) order) from standard
  coefficients: a sphere ``C_a rho V`` on each axis (C_a = 1/2); a cylinder by strip
  theory ``C_a rho pi r^2 L`` across its axis (C_a = 1), none along it, and
  ``C_a rho pi r^2 L^3 / 12`` about its transverse axes; a box by strip theory along its
  longest side with the ellipse inscribed in the section (``rho pi b^2`` per length across
  each side); a mesh as the sphere of its volume;
* drag elements: Gauss-Legendre points along a cylinder's or box's axis carrying the
  cross-flow term ``C_d D dl`` and the axial term ``C_d,axial A_end dl / L``, a sphere's
  centre carrying ``C_d pi r^2``;
* lift: a **flat box** (its thinnest side at most :data:`PLATE_RATIO` of the next: the
  crab's carapace, 0.10 of 0.36 m) is also a flat plate, one plate element at its centre
  carrying the potential-flow normal force ``1/2 rho S K U^2 sin(alpha) cos^2(alpha)``
  (S its planform, K the lift slope by Helmbold's formula from the aspect ratio across
  the flow, :mod:`.kernel`). The strip drag treats a box as a prism of its mean width, so
  without it a tilted carapace in a current feels no lift at all; a lift slope of 0 in
  the link's override turns it off, any other value replaces Helmbold's.

Every value can be overridden per link (:class:`LinkOverride`, the scenario's
``[water.links.<link>]``), and each record says where each value came from: ``geometry
(...)``, ``file`` (an override) or ``missing``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ...exceptions import ParameterError
from .kernel import (
    ELEMENT_WIDTH,
    PLATE_A,
    PLATE_AREA,
    PLATE_B,
    PLATE_SLOPE,
    PLATE_X,
    PLATE_Y,
)

__all__ = ["ADDED_MASS_COEFFICIENTS", "DRAG_COEFFICIENTS", "PLATE_RATIO", "LinkOverride",
           "LinkHydrodynamics", "hydrodynamics_from_geometry", "hydrodynamics_table",
           "moving_links"]

#: Default added-mass coefficients C_a by shape (translational, across the axis).
ADDED_MASS_COEFFICIENTS: dict[str, float] = {"sphere": 0.5, "cylinder": 1.0, "box": 1.0,
                                             "mesh": 0.5}
#: Default drag coefficients (cross-flow, axial) by shape, subcritical Reynolds numbers.
DRAG_COEFFICIENTS: dict[str, tuple[float, float]] = {"sphere": (0.47, 0.47),
                                                     "cylinder": (1.2, 0.82),
                                                     "box": (1.2, 1.05), "mesh": (0.47, 0.47)}
#: Gauss-Legendre points per cylinder or box (exact for the strip integral of a rotating
#: link, whose drag density is a cubic in the distance along it).
GAUSS_POINTS = 4
#: A box is a flat plate (it carries lift) when its thinnest side is at most this share of
#: its middle one.
PLATE_RATIO = 1.0 / 3.0


def _nonnegative(link: str, key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise ParameterError(f"water override for link '{link}': {key} must be a finite "
                             f"number, got {value!r}")
    if value < 0:
        raise ParameterError(f"water override for link '{link}': {key} must be >= 0, "
                             f"got {value!r}")
    return float(value)


@dataclass(frozen=True)
class LinkOverride:
    """Measured or declared values replacing the geometry's, for one link.

    Attributes:
        volume: Displaced volume [m^3].
        centre: Centre of buoyancy in the link frame [m] (3 values).
        added_mass: Diagonal of M_A about the centre of buoyancy, link axes
            (x, y, z, rx, ry, rz) [kg, kg m^2] (6 values).
        added_mass_coefficient: C_a replacing the shapes' defaults.
        drag_coefficient: Cross-flow C_d replacing the shapes' defaults.
        axial_drag_coefficient: Axial C_d replacing the shapes' defaults.
        drag_area: Area [m^2] of an isotropic drag element at the centre (for a link with no
            geometry; adds to the shapes' elements), with ``drag_coefficient`` (default 1).
        linear_damping: Linear damping [N s/m] of the link's relative velocity, spread over
            its drag elements.
        lift_slope: The lift slope K [1/rad] of the link's flat boxes (0: no lift; default
            Helmbold's from each plate's aspect ratio across the flow).
    """

    volume: float | None = None
    centre: tuple[float, float, float] | None = None
    added_mass: tuple[float, ...] | None = None
    added_mass_coefficient: float | None = None
    drag_coefficient: float | None = None
    axial_drag_coefficient: float | None = None
    drag_area: float | None = None
    linear_damping: float | None = None
    lift_slope: float | None = None

    def check(self, link: str) -> LinkOverride:
        """This override validated (negative or non-finite values named), with floats."""
        values: dict[str, Any] = {}
        for key in ("volume", "added_mass_coefficient", "drag_coefficient",
                    "axial_drag_coefficient", "drag_area", "linear_damping", "lift_slope"):
            value = getattr(self, key)
            values[key] = None if value is None else _nonnegative(link, key, value)
        for key, size in (("centre", 3), ("added_mass", 6)):
            value = getattr(self, key)
            if value is None:
                values[key] = None
                continue
            if not isinstance(value, list | tuple | np.ndarray) or len(value) != size:
                raise ParameterError(f"water override for link '{link}': {key} needs {size} "
                                     f"numbers, got {value!r}")
            if key == "centre":
                items = []
                for x in value:
                    if isinstance(x, bool) or not isinstance(x, numbers.Real) \
                            or not math.isfinite(x):
                        raise ParameterError(f"water override for link '{link}': centre must "
                                             f"be 3 finite numbers [m], got {value!r}")
                    items.append(float(x))
                values[key] = tuple(items)
            else:
                values[key] = tuple(_nonnegative(link, f"{key}[{i}]", x)
                                    for i, x in enumerate(value))
        return LinkOverride(**values)

    def to_table(self) -> dict[str, Any]:
        """The set values, TOML-ready."""
        return {key: (list(value) if isinstance(value, tuple) else value)
                for key, value in self.__dict__.items() if value is not None}


@dataclass
class LinkHydrodynamics:
    """Water properties of one link, in its parent joint's frame.

    Attributes:
        link: Link (BODY frame) name.
        joint: Pinocchio id of the joint that moves it.
        placement: The link frame in the joint frame.
        volume: Displaced volume V [m^3].
        centre: Centre of buoyancy in the joint frame [m].
        added_mass: M_A about the joint frame's origin, joint axes, (6, 6) [kg, kg m, kg m^2]
            (per unit density: multiplied by rho when the effect is attached).
        elements: Drag elements, rows (point (3), axis (3), c_n, c_a, c_s [m^2], c_lin
            [N s/m], then a plate's area, in-plane axes, sides and lift slope: the
            kernel's ``ELEMENT_WIDTH`` columns) in the joint frame; c_n, c_a, c_s already
            include C_d.
        shapes: The collision shapes it came from ("cylinder r=0.015 L=1", ...).
        sources: Field -> "geometry", "file" or "missing".
    """

    link: str
    joint: int
    placement: pin.SE3
    volume: float = 0.0
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    added_mass: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    elements: np.ndarray = field(default_factory=lambda: np.zeros((0, ELEMENT_WIDTH)))
    shapes: list[str] = field(default_factory=list)
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def centre_in_link(self) -> np.ndarray:
        """Centre of buoyancy in the link frame [m]."""
        return self.placement.actInv(self.centre)

    def drag_summary(self) -> tuple[float, float, float]:
        """Sums of the cross-flow, axial and isotropic C_d A of the elements [m^2]."""
        if self.elements.shape[0] == 0:
            return 0.0, 0.0, 0.0
        cross, axial, isotropic = (float(x) for x in self.elements[:, 6:9].sum(axis=0))
        return cross, axial, isotropic


def moving_links(model: pin.Model) -> list[tuple[str, int, int]]:
    """(name, frame id, joint id) of every BODY frame a joint moves, in model order."""
    return [(frame.name, i, frame.parentJoint) for i, frame in enumerate(model.frames)
            if frame.type == pin.FrameType.BODY and frame.parentJoint > 0]


def _spatial_transform(placement: pin.SE3, inertia: np.ndarray) -> np.ndarray:
    """A 6x6 added-mass matrix given in frame S, expressed in frame J (placement = J M S)."""
    X = placement.inverse().action  # motion J -> S
    return X.T @ inertia @ X


def _axis_frame(axis: int) -> np.ndarray:
    """A rotation whose z column is the coordinate axis ``axis`` (for boxes)."""
    return np.eye(3)[:, [(axis + 1) % 3, (axis + 2) % 3, axis]]


def _strip_shape(radius_a: float, radius_b: float, length: float, ca: float, cd: float,
                 cd_axial: float, end_area: float) -> tuple[np.ndarray, np.ndarray]:
    """Added mass (per unit density, shape axes, z = long axis) and elements of a prism."""
    ma_x = ca * math.pi * radius_b ** 2 * length  # motion along x: the section's half-width b
    ma_y = ca * math.pi * radius_a ** 2 * length
    A = np.zeros((6, 6))
    A[0, 0], A[1, 1] = ma_x, ma_y
    A[3, 3] = ma_y * length ** 2 / 12.0  # rotation about x moves the section along y
    A[4, 4] = ma_x * length ** 2 / 12.0
    A[5, 5] = ca * math.pi / 8.0 * (radius_a ** 2 - radius_b ** 2) ** 2 * length
    s, w = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    elements = np.zeros((GAUSS_POINTS, ELEMENT_WIDTH))
    elements[:, 2] = 0.5 * length * s
    elements[:, 5] = 1.0
    width = radius_a + radius_b  # mean diameter of the section
    elements[:, 6] = cd * width * 0.5 * length * w
    elements[:, 7] = cd_axial * end_area * 0.5 * w
    return A, elements


def _plate_element(half: np.ndarray) -> np.ndarray | None:
    """A flat box's plate element (shape frame, at its centre), or None (not flat).

    Its axis the thinnest side (the plate's normal), x_p the longest, y_p the middle; the
    lift slope left to Helmbold's (negative).
    """
    order = np.argsort(half)  # thinnest, middle, longest
    thin, middle, longest = (int(i) for i in order)
    if not half[thin] <= PLATE_RATIO * half[middle] or half[middle] <= 0.0:
        return None
    row = np.zeros((1, ELEMENT_WIDTH))
    row[0, 3 + thin] = 1.0
    row[0, PLATE_X + longest] = 1.0
    row[0, PLATE_Y + middle] = 1.0
    row[0, PLATE_A] = 2.0 * half[longest]
    row[0, PLATE_B] = 2.0 * half[middle]
    row[0, PLATE_AREA] = row[0, PLATE_A] * row[0, PLATE_B]
    row[0, PLATE_SLOPE] = -1.0
    return row


def _shape_properties(geometry: Any, ca: float | None, cd: float | None,
                      cd_axial: float | None
                      ) -> tuple[str, str, float, np.ndarray, np.ndarray, np.ndarray]:
    """(kind, description, volume, centroid (shape frame), A (per rho), elements) of a shape.

    Raises:
        ParameterError: A primitive with a negative or non-finite size (its volume, hence
            its buoyancy and added mass, would be negative).
    """
    import coal

    sizes = {coal.Sphere: ("radius",), coal.Cylinder: ("radius", "halfLength"),
             coal.Capsule: ("radius", "halfLength"), coal.Box: ("halfSide",)}
    for cls, names in sizes.items():
        if isinstance(geometry, cls):
            for name in names:
                value = np.asarray(getattr(geometry, name), dtype=float)
                if not np.all(np.isfinite(value)) or np.any(value < 0):
                    raise ParameterError(f"{cls.__name__.lower()} {name} must be finite and "
                                         f">= 0 [m], got {value.tolist()}")

    if isinstance(geometry, coal.Sphere):
        r = geometry.radius
        volume = 4.0 / 3.0 * math.pi * r ** 3
        c_a = ADDED_MASS_COEFFICIENTS["sphere"] if ca is None else ca
        c_d = DRAG_COEFFICIENTS["sphere"][0] if cd is None else cd
        A = np.zeros((6, 6))
        A[:3, :3] = c_a * volume * np.eye(3)
        elements = np.zeros((1, ELEMENT_WIDTH))
        elements[0, 5] = 1.0
        elements[0, 8] = c_d * math.pi * r ** 2
        return "sphere", f"sphere r={r:.4g}", volume, np.zeros(3), A, elements
    if isinstance(geometry, coal.Cylinder | coal.Capsule):
        r, length = geometry.radius, 2.0 * geometry.halfLength
        volume = float(geometry.computeVolume())
        kind = "cylinder"
        if isinstance(geometry, coal.Capsule):
            length = volume / (math.pi * r ** 2)  # the cylinder of the same volume
            kind = "capsule"
        c_a = ADDED_MASS_COEFFICIENTS["cylinder"] if ca is None else ca
        c_d = DRAG_COEFFICIENTS["cylinder"][0] if cd is None else cd
        c_ax = DRAG_COEFFICIENTS["cylinder"][1] if cd_axial is None else cd_axial
        A, elements = _strip_shape(r, r, length, c_a, c_d, c_ax, math.pi * r ** 2)
        A[2, 2] = 0.0
        return kind, f"{kind} r={r:.4g} L={length:.4g}", volume, np.zeros(3), A, elements
    if isinstance(geometry, coal.Box):
        half = np.asarray(geometry.halfSide, dtype=float)
        axis = int(np.argmax(half))
        R = _axis_frame(axis)
        hb = half[(axis + 1) % 3]
        ha = half[(axis + 2) % 3]
        volume = float(8.0 * np.prod(half))
        c_a = ADDED_MASS_COEFFICIENTS["box"] if ca is None else ca
        c_d = DRAG_COEFFICIENTS["box"][0] if cd is None else cd
        c_ax = DRAG_COEFFICIENTS["box"][1] if cd_axial is None else cd_axial
        # In the prism's axes (x', y', z' = long): x' = axis+1 (half hb), y' = axis+2 (ha);
        # motion along x' sees the half-width ha across it, motion along y' sees hb.
        A_p, elements = _strip_shape(hb, ha, 2.0 * half[axis], c_a, c_d, c_ax, 4 * ha * hb)
        X = pin.SE3(R, np.zeros(3))
        A = _spatial_transform(X, A_p)
        elements[:, 0:3] = elements[:, 0:3] @ R.T
        elements[:, 3:6] = elements[:, 3:6] @ R.T
        plate = _plate_element(half)
        if plate is not None:
            elements = np.vstack([elements, plate])
        text = f"box {2 * half[0]:.4g}x{2 * half[1]:.4g}x{2 * half[2]:.4g}"
        return ("box", text + (" (a plate: lift)" if plate is not None else ""), volume,
                np.zeros(3), A, elements)
    # Meshes and other coal geometries: volume and centroid from coal, sphere-equivalent.
    try:
        volume = abs(float(geometry.computeVolume()))
        centroid = np.asarray(geometry.computeCOM(), dtype=float)
    except Exception:  # a geometry coal cannot measure
        return "unknown", type(geometry).__name__, 0.0, np.zeros(3), np.zeros((6, 6)), \
            np.zeros((0, ELEMENT_WIDTH))
    r = (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)
    c_a = ADDED_MASS_COEFFICIENTS["mesh"] if ca is None else ca
    c_d = DRAG_COEFFICIENTS["mesh"][0] if cd is None else cd
    A = np.zeros((6, 6))
    A[:3, :3] = c_a * volume * np.eye(3)
    elements = np.zeros((1, ELEMENT_WIDTH))
    elements[0, 0:3] = centroid
    elements[0, 5] = 1.0
    elements[0, 8] = c_d * math.pi * r ** 2
    return "mesh", f"mesh V={volume:.4g} (as a sphere)", volume, centroid, A, elements


def hydrodynamics_from_geometry(model: pin.Model, collision_model: pin.GeometryModel | None,
                                overrides: Mapping[str, LinkOverride | dict[str, Any]]
                                | None = None
                                ) -> list[LinkHydrodynamics]:
    """The water properties of every moving link, from the collision shapes and overrides.

    Args:
        model: The Pinocchio model (the plant's).
        collision_model: Its collision GeometryModel (None: every link has only overrides).
        overrides: Link name -> :class:`LinkOverride` (or a dict of its fields).

    Raises:
        ParameterError: An override names a link the model does not move (the message lists
            them) or holds a negative or non-finite value.
    """
    links = moving_links(model)
    names = [name for name, _, _ in links]
    given = dict(overrides or {})
    for name in given:
        if name not in names:
            raise ParameterError(f"water override for unknown link '{name}'; the model's "
                                 f"moving links: {', '.join(names)}")
    checked = {name: (o if isinstance(o, LinkOverride) else LinkOverride(**o)).check(name)
               for name, o in given.items()}
    geoms: dict[int, list] = {}
    if collision_model is not None:
        for obj in collision_model.geometryObjects:
            geoms.setdefault(obj.parentFrame, []).append(obj)
    out = []
    for name, frame_id, joint in links:
        frame = model.frames[frame_id]
        record = LinkHydrodynamics(link=name, joint=joint, placement=frame.placement.copy())
        ov = checked.get(name, LinkOverride())
        volume, moment = 0.0, np.zeros(3)
        A = np.zeros((6, 6))
        elements = []
        for obj in geoms.get(frame_id, []):
            try:
                kind, text, vol, centroid, A_s, elem = _shape_properties(
                    obj.geometry, ov.added_mass_coefficient, ov.drag_coefficient,
                    ov.axial_drag_coefficient)
            except ParameterError as exc:
                raise ParameterError(f"collision shape '{obj.name}' of link '{name}': "
                                     f"{exc}") from None
            placement = obj.placement  # shape frame in the joint frame
            record.shapes.append(text)
            volume += vol
            moment += vol * placement.act(centroid)
            A += _spatial_transform(placement, A_s)
            elem = elem.copy()
            elem[:, 0:3] = elem[:, 0:3] @ placement.rotation.T + placement.translation
            for first in (3, PLATE_X, PLATE_Y):  # the axis and a plate's in-plane axes
                elem[:, first:first + 3] = elem[:, first:first + 3] @ placement.rotation.T
            if ov.lift_slope is not None:
                plates = elem[:, PLATE_AREA] > 0.0
                elem[plates, PLATE_SLOPE] = ov.lift_slope
                if ov.lift_slope == 0.0:
                    elem[plates, PLATE_AREA] = 0.0
            elements.append(elem)
        from_geometry = bool(record.shapes)
        tag = "geometry" if from_geometry else "missing"
        record.volume = volume
        record.centre = moment / volume if volume > 0 else frame.placement.translation.copy()
        record.sources = {"volume": tag, "centre": tag, "added_mass": tag, "drag": tag}
        if ov.volume is not None:
            record.volume = ov.volume
            record.sources["volume"] = "file"
        if ov.centre is not None:
            record.centre = frame.placement.act(np.asarray(ov.centre, dtype=float))
            record.sources["centre"] = "file"
        if ov.added_mass is not None:
            A_c = np.diag(ov.added_mass)  # about the centre, link axes
            centre_frame = pin.SE3(frame.placement.rotation, record.centre)
            A = _spatial_transform(centre_frame, A_c)
            record.sources["added_mass"] = "file"
        elif ov.added_mass_coefficient is not None and from_geometry:
            record.sources["added_mass"] = "geometry, C_a from file"
        record.added_mass = A
        if ov.drag_area is not None:
            cd = 1.0 if ov.drag_coefficient is None else ov.drag_coefficient
            extra = np.zeros((1, ELEMENT_WIDTH))
            extra[0, 0:3] = record.centre
            extra[0, 5] = 1.0
            extra[0, 8] = cd * ov.drag_area
            elements.append(extra)
            record.sources["drag"] = "file" if not from_geometry else "geometry + file"
        elif from_geometry and (ov.drag_coefficient is not None
                                or ov.axial_drag_coefficient is not None):
            record.sources["drag"] = "geometry, C_d from file"
        record.elements = np.concatenate(elements) if elements else np.zeros((0, ELEMENT_WIDTH))
        if ov.linear_damping is not None:
            if record.elements.shape[0] == 0:
                extra = np.zeros((1, ELEMENT_WIDTH))
                extra[0, 0:3] = record.centre
                extra[0, 5] = 1.0
                record.elements = extra
            # over the drag elements, not a plate's (which sits at a box's centre)
            strips = record.elements[:, PLATE_AREA] <= 0.0
            if not np.any(strips):
                strips[:] = True
            record.elements[strips, 9] = ov.linear_damping / int(np.count_nonzero(strips))
            record.sources["linear_damping"] = "file"
        out.append(record)
    return out


def hydrodynamics_table(records: list[LinkHydrodynamics], density: float,
                        gravity: float) -> str:
    """Human-readable table: per link V, buoyancy, added mass, drag and their sources."""
    lines = [f"  water: density {density:g} kg/m^3 (buoyancy = rho V g with g = {gravity:.4g} "
             f"m/s^2; added mass and drag at this density)",
             f"  {'link':<16}{'V [m^3]':>11}{'buoy. [N]':>11}{'CoB (link) [m]':>24}"
             f"{'m_A x,y,z [kg]':>24}{'CdA n/ax/iso [m^2]':>22}  sources / shapes"]
    for rec in records:
        cob = rec.centre_in_link
        placement = pin.SE3(rec.placement.rotation, rec.centre)
        A_c = _spatial_transform(placement.inverse(), rec.added_mass) * density
        ma = np.diag(A_c)[:3]
        drag = rec.drag_summary()
        sources = ", ".join(f"{k} {v}" for k, v in rec.sources.items())
        shapes = "; ".join(rec.shapes) if rec.shapes else "no collision geometry"
        lines.append(
            f"  {rec.link:<16}{rec.volume:>11.4g}{density * rec.volume * gravity:>11.4g}"
            f"{np.array2string(cob, precision=3, suppress_small=True):>24}"
            f"{np.array2string(ma, precision=3, suppress_small=True):>24}"
            f"{'/'.join(f'{x:.3g}' for x in drag):>22}  {sources} [{shapes}]")
    return "\n".join(lines)
