"""Simulation: references, faults, disturbances, the closed loop, results and metrics.

* :mod:`.references`: q_d(t); :mod:`.faults`: actuator faults (2); :mod:`.disturbances`: omega;
* :mod:`.simulator`: :func:`simulate`, the closed loop (ZOH torque on a plant);
* :mod:`.result`: the record of a run; :mod:`.metrics`: Sect. 4.3's indexes and others;
* :mod:`.kernels`: the compiled arithmetic of a tick (reference, actuators, log).

Imports legs, control and plants; never effects, scenario or above. See ``docs/design.md``.
"""

import importlib
import warnings
from typing import Any

from .disturbances import CallableDisturbance, Disturbance, NoDisturbance, ProportionalDisturbance
from .engine import Engine
from .faults import ActuatorFault
from .metrics import SteadyStateWindow, compute_metrics, metrics_of
from .references import CallableReference, ConstantReference, Reference, SinusoidReference
from .result import Event, SimulationResult
from .simulator import SimulationSettings, simulate

__all__ = [
    "ActuatorFault",
    "CallableDisturbance",
    "CallableReference",
    "ConstantReference",
    "Disturbance",
    "Engine",
    "Event",
    "NoDisturbance",
    "ProportionalDisturbance",
    "Reference",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "SteadyStateWindow",
    "compute_metrics",
    "metrics_of",
    "simulate",
]

#: Names that moved out of ``uwrctl_pin.sim`` in 0.2 (deprecated aliases, one release).
_MOVED = {"Plant": "uwrctl_pin.plants", "PinocchioPlant": "uwrctl_pin.plants",
          "PlantEffect": "uwrctl_pin.plants", "as_plant": "uwrctl_pin.plants",
          "JointDamping": "uwrctl_pin.effects"}


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        warnings.warn(f"uwrctl_pin.sim.{name} moved to {_MOVED[name]}; import it from there",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
