"""Water acting on a Pinocchio plant: the medium, per-link hydrodynamics and the effect.

* :mod:`.medium`: :class:`Water` (density presets, the current: constant or first-order
  Gauss-Markov as in UUV Simulator);
* :mod:`.bodies`: :class:`LinkHydrodynamics` per moving body (volume, centre of buoyancy,
  added mass, drag elements) derived from the collision geometry through coal, with
  overrides and a record of where each value came from;
* :mod:`.effect`: :class:`WaterEffect`, the :class:`~uwrctl_pin.plants.effect.PlantEffect`
  (buoyancy, added mass as inertia with its velocity terms, quadratic and linear drag on
  the velocity relative to the current), one numba kernel per integration stage.

Nothing here knows about legs: the effect works on any Pinocchio model of 1-DoF joints
and free-flyer joints (a crab on a floating base reuses it as it is).
"""

from __future__ import annotations

from .bodies import (
    ADDED_MASS_COEFFICIENTS,
    DRAG_COEFFICIENTS,
    LinkHydrodynamics,
    LinkOverride,
    hydrodynamics_from_geometry,
    hydrodynamics_table,
)
from .effect import WaterEffect, buoyancy_torque, buoyant_nominal_leg
from .medium import (
    DENSITY_PRESETS,
    ConstantCurrent,
    Current,
    GaussMarkovCurrent,
    Water,
    water_preset,
)

__all__ = [
    "ADDED_MASS_COEFFICIENTS",
    "DENSITY_PRESETS",
    "DRAG_COEFFICIENTS",
    "ConstantCurrent",
    "Current",
    "GaussMarkovCurrent",
    "LinkHydrodynamics",
    "LinkOverride",
    "Water",
    "WaterEffect",
    "buoyancy_torque",
    "buoyant_nominal_leg",
    "hydrodynamics_from_geometry",
    "hydrodynamics_table",
    "water_preset",
]
