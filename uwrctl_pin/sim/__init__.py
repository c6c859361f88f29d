"""Simulation: references, faults, disturbances, the plant(s) and the closed loop, results.

Imports legs and control, never study, viewer or cli. See ``docs/design.md``.
"""

from .disturbances import CallableDisturbance, Disturbance, NoDisturbance, ProportionalDisturbance
from .effects import JointDamping, PlantEffect
from .engine import Engine
from .faults import ActuatorFault
from .metrics import SteadyStateWindow, compute_metrics, metrics_of
from .plant import PinocchioPlant, Plant, as_plant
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
    "JointDamping",
    "NoDisturbance",
    "PinocchioPlant",
    "Plant",
    "PlantEffect",
    "ProportionalDisturbance",
    "Reference",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidReference",
    "SteadyStateWindow",
    "as_plant",
    "compute_metrics",
    "metrics_of",
    "simulate",
]
