"""Scenarios: a whole run described in a TOML file.

A scenario holds the leg, initial state, reference, faults, disturbance, controller,
duration, dt and metrics window. The schema is in ``docs/scenarios.md``.

Numbers may be written as arithmetic on ``pi`` in strings, e.g. ``q = ["4*pi/5", "-2*pi/3"]``.
Such a string is evaluated in floating point with bounded work: at most
``limits.MAX_NUMBER_TEXT`` characters, ``**`` exponents up to ``limits.MAX_EXPONENT`` in
magnitude, and a finite real result; every number of a scenario must be finite.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import inspect
import json
import os
import tomllib
import warnings
from collections.abc import Callable
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import limits
from ..control import CONTROLLERS, Controller, controller_class, make_controller
from ..control.integral import IntegralPPTSMC
from ..control.performance import ExponentialPerformance, PerformanceFunction
from ..control.ppt import PPTController
from ..exceptions import ParameterError, ScenarioError
from ..legs.leg import PAPER_GRAVITY, Leg, bundled_leg, example_robot_leg, load_leg, paper_leg
from ..legs.robots import bundled_urdf, bundled_urdfs
from ..plants.base import Plant
from ..sim.disturbances import Disturbance, NoDisturbance, ProportionalDisturbance
from ..sim.faults import ActuatorFault
from ..sim.metrics import SteadyStateWindow
from ..sim.references import Reference, SinusoidReference
from ..sim.result import SimulationResult
from ..sim.simulator import SimulationSettings, simulate
from . import tables
from .generic import generic_fields
from .registry import parse_world, section_names
from .world import (
    WorldSpec,
    bind_world,
    build_plant,
    world_controller_leg,
    world_hardware,
    world_metrics,
    world_reference,
    world_to_toml,
)

__all__ = [
    "Scenario",
    "generic_scenario",
    "load_scenario",
    "parse_scenario",
    "run_scenario",
    "scenario_names",
    "leg_from_spec",
    "check_leg_spec",
    "LEG_KEYS",
]

@dataclass(frozen=True)
class Scenario:
    """A scenario: a run as data. Frozen; a variant is ``dataclasses.replace(s, ...)``.

    TOML is one serialization of it (:meth:`to_toml`, :func:`load_scenario`); in code,
    :meth:`for_leg` builds one for any leg.

    Attributes:
        name: Scenario name.
        leg: The leg itself (a :class:`~uwrctl_pin.legs.leg.Leg`), or its description:
            {"source": "paper" | bundled name | URDF path, "robot": ..., "joints": [...],
            "package_dirs": [...], "gravity": g}, loaded on first use (and shared by
            equal descriptions, never cached on the object).
        q0, v0: Initial state [rad, rad/s].
        reference: The reference trajectory.
        performance: a(t) for the PPTSMC (and for monitoring the baselines).
        faults: Actuator faults.
        disturbance: omega.
        controller: Default controller name.
        gains: Gain overrides by controller name.
        switching: Switching function name and boundary width.
        power_layer: The PPTSMC laws' Lipschitz layer on sig^mu of the reaching term
            (``PPTController(power_layer=...)``; 0: the paper's).
        zeta_epsilon: The integral law's zeta layer (``IntegralPPTSMC(zeta_epsilon=...)``;
            None: its default).
        settings: Duration, dt, sub-steps, saturation.
        window: Steady-state window of the metrics.
        description: Free text.
        world: The world sections (water, contact, rig, gait, plant engine, sensors,
            estimator, actuators) by name (:mod:`uwrctl_pin.scenario.world`); empty for a
            dry, free-space run with ideal sensors and actuators.
    """

    name: str
    leg: Leg | dict[str, Any]
    q0: np.ndarray
    v0: np.ndarray
    reference: Reference
    performance: PerformanceFunction
    faults: tuple[ActuatorFault, ...]
    disturbance: Disturbance
    controller: str = "nonsingular"
    gains: dict[str, dict[str, float]] = field(default_factory=dict)
    switching: str = "sign"
    boundary_width: float = 0.05
    power_layer: float = 0.0
    zeta_epsilon: float | None = None
    settings: SimulationSettings = field(default_factory=SimulationSettings)
    window: SteadyStateWindow = field(default_factory=lambda: SteadyStateWindow(start=2.0))
    description: str = ""
    source: str = ""
    world: dict[str, WorldSpec] = field(default_factory=dict)
    #: Deprecated (0.2): pass the Leg as ``leg``. Accepted for one release.
    built_leg: InitVar[Leg | None] = None

    def __post_init__(self, built_leg: Leg | None) -> None:
        if built_leg is not None:
            warnings.warn("Scenario(built_leg=...) is deprecated; pass the Leg as leg=",
                          DeprecationWarning, stacklevel=3)
            object.__setattr__(self, "leg", built_leg)
        if not isinstance(self.leg, Leg | dict):
            raise ScenarioError(f"scenario '{self.name}': leg must be a Leg or a leg "
                                f"description (a dict), got {type(self.leg).__name__}")

    @classmethod
    def for_leg(cls, leg: Leg, **options: Any) -> Scenario:
        """The default run for any leg (:func:`~uwrctl_pin.scenario.generic.generic_scenario`).

        ``options`` are those of ``generic_scenario`` (``duration``, ``dt``, ``controller``,
        ``amplitude``, ...) plus any field of this class (``world``, ``gains``, ...), and
        world sections by keyword: ``water=WaterSpec(...)``, ``gait=GaitSpec(...)``,
        ``contact=...``, ``rig=...``, ``plant=...`` (their dataclasses in
        :mod:`uwrctl_pin.scenario.sections`). An unknown option is named.
        """
        from .registry import SECTIONS

        fields = {f.name for f in dataclasses.fields(cls)} - {"leg"}
        sections = {k: options.pop(k) for k in list(options) if k in SECTIONS}
        own = {k: options.pop(k) for k in list(options) if k in fields}
        try:
            scenario = cls(**generic_fields(leg, **options))
        except TypeError as exc:  # an unknown keyword: name it and what is valid
            valid = sorted(set(inspect.signature(generic_fields).parameters) - {"leg"}
                           | fields | set(SECTIONS))
            raise ParameterError(f"Scenario.for_leg: {exc}; valid options: "
                                 f"{', '.join(valid)}") from None
        world = {**scenario.world, **own.pop("world", {}), **sections}
        for name, spec in world.items():
            if not isinstance(spec, WorldSpec):
                raise ScenarioError(f"world section '{name}' must be a WorldSpec, got "
                                    f"{type(spec).__name__}")
        return dataclasses.replace(scenario, world=bind_world(world), **own)

    def build_leg(self) -> Leg:
        """The scenario's leg (loaded from its description on first use in the process)."""
        if isinstance(self.leg, Leg):
            return self.leg
        return _leg_of(json.dumps(self.leg, sort_keys=True, default=str), self.source,
                       _file_stamp(self.leg.get("source")))

    def make_controller(self, name: str | None = None, **overrides: Any) -> Controller:
        """The scenario's controller (or another by name) with its gains."""
        name = name or self.controller
        gains: dict[str, Any] = {}
        if isinstance(name, str):
            gains.update(self.gains.get(name, {}))  # gain name -> value, by keyword
        cls = controller_class(name) if isinstance(name, str) else None
        if cls is not None and issubclass(cls, PPTController) and self.power_layer:
            gains.setdefault("power_layer", self.power_layer)
        if cls is not None and issubclass(cls, IntegralPPTSMC) \
                and self.zeta_epsilon is not None:
            gains.setdefault("zeta_epsilon", self.zeta_epsilon)
        gains.update(overrides)
        return make_controller(  # the one place a controller name is resolved
            name, world_controller_leg(self.world, self.build_leg()),
            performance=self.performance, switching=self.switching,
            boundary_width=self.boundary_width, **gains)


    def to_toml(self) -> str:
        """The scenario as a TOML file that :func:`load_scenario` reads back.

        Raises:
            ScenarioError: A part has no TOML form (a callable reference or disturbance, a
                user-defined performance function, a leg given as XML text).
        """
        return _to_toml(self)


def generic_scenario(leg: Leg, **options: Any) -> Scenario:
    """The default scenario for any leg (:func:`~uwrctl_pin.scenario.generic.generic_fields`).

    The same as :meth:`Scenario.for_leg` without world sections.
    """
    return Scenario(**generic_fields(leg, **options))


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):  # an inline table (world sections' sub-tables)
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, int | np.integer):
        return str(int(value))
    return repr(float(value))


def _toml_table(name: str, items: dict[str, Any]) -> list[str]:
    lines = [f"[{name}]"] if name else []
    lines += [f"{key} = {_toml_value(value)}" for key, value in items.items()
              if value is not None]
    return lines + [""]


def _to_toml(scenario: Scenario) -> str:
    leg = scenario.build_leg()
    spec = _leg_spec(scenario, leg)
    if spec.get("source") == "<string>":
        raise ScenarioError(
            f"scenario '{scenario.name}': its leg was given as URDF text; write the URDF to a "
            f"file and load it from there to save the scenario as TOML")
    reference, performance = scenario.reference, scenario.performance
    if not isinstance(reference, SinusoidReference):
        raise ScenarioError(f"scenario '{scenario.name}': only sinusoid references have a "
                            f"TOML form, not {type(reference).__name__}")
    if not isinstance(performance, ExponentialPerformance):
        raise ScenarioError(f"scenario '{scenario.name}': only the exponential performance "
                            f"function (46) has a TOML form, not {type(performance).__name__}")
    if isinstance(scenario.disturbance, ProportionalDisturbance):
        disturbance = {"type": "proportional", "fraction": scenario.disturbance.fraction}
    elif isinstance(scenario.disturbance, NoDisturbance):
        disturbance = {"type": "none"}
    else:
        raise ScenarioError(f"scenario '{scenario.name}': a "
                            f"{type(scenario.disturbance).__name__} has no TOML form")
    b1, b2, b3 = performance.per_joint(leg.p)
    lines = _toml_table("", {"name": scenario.name, "description": scenario.description})
    lines += _toml_table("leg", spec)
    lines += _toml_table("initial", {"q": scenario.q0, "v": scenario.v0})
    lines += _toml_table("reference", {
        "type": "sinusoid", "amplitude": reference.amplitude, "frequency": reference.frequency,
        "phase": reference.phase, "offset": reference.offset})
    lines += _toml_table("performance", {"type": "exponential", "b1": b1, "b2": b2, "b3": b3})
    for fault in scenario.faults:
        lines += ["[[faults]]"] + _toml_table("", {
            "joints": "all" if fault.joints is None else list(fault.joints),
            "onset": fault.onset, "effectiveness": fault.effectiveness,
            "bias": fault.bias, "recovery": fault.recovery, "ramp": fault.ramp})
    lines += _toml_table("disturbance", disturbance)
    lines += _toml_table("controller", {"name": scenario.controller,
                                        "switching": scenario.switching,
                                        "boundary_width": scenario.boundary_width,
                                        "power_layer": scenario.power_layer or None,
                                        "zeta_epsilon": scenario.zeta_epsilon})
    for name, gains in scenario.gains.items():
        lines += _toml_table(f"controller.gains.{name}", gains)
    settings = scenario.settings
    lines += _toml_table("simulation", {"duration": settings.duration, "dt": settings.dt,
                                        "substeps": settings.substeps,
                                        "saturate": settings.saturate})
    lines += _toml_table("metrics", {"window_start": scenario.window.start,
                                     "window_end": scenario.window.end})
    for section, table in world_to_toml(scenario.world).items():
        lines += _toml_table(section, table)
    return "\n".join(lines)


#: Keys of a scenario's ``[leg]`` table (and of a run's recorded ``leg_spec``).
LEG_KEYS = ("source", "robot", "joints", "package_dirs", "gravity")


def check_leg_spec(spec: Any, key: str = "leg") -> dict[str, Any]:
    """A ``[leg]`` table with every key of the right type, else a ScenarioError naming it.

    ``package_dirs`` may be one string or a list of strings; ``gravity`` a number or three.
    """
    spec = tables.table(spec, key, set(LEG_KEYS))
    for name in ("source", "robot"):
        if name in spec:
            tables.string(spec[name], f"{key}.{name}")
    if "joints" in spec and not (isinstance(spec["joints"], list) and spec["joints"]
                                 and all(isinstance(j, str) for j in spec["joints"])):
        raise ScenarioError(f"scenario key '{key}.joints' must be a non-empty list of joint "
                            f"names, got {spec['joints']!r:.60}")
    if "package_dirs" in spec:
        dirs = spec["package_dirs"]
        if isinstance(dirs, str):
            dirs = [dirs]
        if not (isinstance(dirs, list) and all(isinstance(d, str) for d in dirs)):
            raise ScenarioError(f"scenario key '{key}.package_dirs' must be a folder or a list "
                                f"of folders, got {dirs!r:.60}")
        spec = {**spec, "package_dirs": dirs}
    if "gravity" in spec:
        gravity = spec["gravity"]
        if isinstance(gravity, list):
            if len(gravity) != 3:
                raise ScenarioError(f"scenario key '{key}.gravity' must be a number or 3 "
                                    f"numbers, got {len(gravity)}")
            gravity = tables.vector(gravity, f"{key}.gravity")
        else:
            gravity = tables.number(gravity, f"{key}.gravity")
        spec = {**spec, "gravity": gravity}
    if "robot" in spec and "source" in spec:
        raise ScenarioError(f"scenario [{key}]: give 'source' or 'robot', not both")
    if "robot" in spec and "package_dirs" in spec:
        raise ScenarioError(f"scenario key '{key}.package_dirs' applies to a URDF source; an "
                            f"example-robot-data robot finds its meshes itself")
    return spec


def leg_from_spec(spec: dict[str, Any], origin: str = "") -> Leg:
    """The leg a scenario's ``[leg]`` table describes (paths relative to ``origin``'s folder).

    Every key applies to every source: ``joints``, ``package_dirs`` and ``gravity`` shape
    the paper's and the bundled legs too (the paper's gravity defaults to 9.8). Also reads
    the ``leg_spec`` stored in a run folder's manifest.

    Raises:
        ScenarioError: A key has the wrong type.
        URDFError, JointSelectionError: The leg cannot be built.
    """
    spec = check_leg_spec(spec)
    joints = spec.get("joints")
    gravity = spec.get("gravity")
    dirs = spec.get("package_dirs")
    if "robot" in spec:
        return example_robot_leg(spec["robot"], joints=joints, gravity=gravity)
    source = spec.get("source", "paper")
    if source == "paper":
        if joints is None and dirs is None and gravity is None:
            return paper_leg()
        return load_leg(bundled_urdf("uwr_leg_2link"), joints=joints, package_dirs=dirs,
                        gravity=PAPER_GRAVITY if gravity is None else gravity,
                        name="uwr_leg_2link")
    if source in bundled_urdfs():
        if joints is None and dirs is None:
            return bundled_leg(source, gravity=gravity)
        return load_leg(bundled_urdf(source), joints=joints, package_dirs=dirs,
                        gravity=gravity, name=source)
    path = Path(source)
    if not path.is_absolute() and origin and origin != "<builtin>":
        path = Path(origin).parent / path
    return load_leg(path, joints=joints, package_dirs=dirs, gravity=gravity)


_TOP = {"name", "description", "leg", "initial", "reference", "performance", "faults",
        "disturbance", "controller", "simulation", "metrics"}


def parse_scenario(data: dict[str, Any], source: str = "<mapping>") -> Scenario:
    """Build a Scenario from a TOML mapping; every unknown key or wrong type is named."""
    tables.table(data, "", _TOP | set(section_names()), {"initial", "reference"})
    world = parse_world(data, source)
    # an explicit name names the output folder: one harmless path component (tables.name)
    name = tables.name(data["name"], "name", source) if "name" in data else \
        Path(source).stem
    leg = check_leg_spec(data.get("leg", {"source": "paper"}))

    initial = tables.table(data["initial"], "initial", {"q", "v"}, {"q"})
    q0 = np.array(tables.vector(initial["q"], "initial.q"))
    v0 = np.array(tables.vector(initial.get("v", [0.0] * len(q0)), "initial.v"))
    if v0.shape != q0.shape:
        raise ScenarioError(f"scenario key 'initial.v' needs {len(q0)} values, got {len(v0)}")

    ref = tables.table(data["reference"], "reference",
                 {"type", "amplitude", "frequency", "phase", "offset"}, {"amplitude", "frequency"})
    if ref.get("type", "sinusoid") != "sinusoid":
        raise ScenarioError(
            f"scenario key 'reference.type' must be 'sinusoid', got {ref['type']!r}")
    try:
        reference = SinusoidReference(
            tables.vector(ref["amplitude"], "reference.amplitude"),
            tables.vector(ref["frequency"], "reference.frequency"),
            tables.vector(ref.get("phase", 0.0), "reference.phase"),
            tables.vector(ref.get("offset", 0.0), "reference.offset"),
            p=len(q0),
        )
    except (ParameterError, ValueError) as exc:
        raise ScenarioError(f"scenario [reference]: {exc}") from None

    perf = tables.table(data.get("performance", {}), "performance", {"type", "b1", "b2", "b3"})
    if perf.get("type", "exponential") != "exponential":
        raise ScenarioError("scenario key 'performance.type' must be 'exponential'")
    try:
        performance = ExponentialPerformance(
            *(np.array(tables.vector(perf.get(k, d), f"performance.{k}")).squeeze()
              for k, d in (("b1", 3.0), ("b2", 1.0), ("b3", 0.01)))
        )
    except ParameterError as exc:
        raise ScenarioError(f"scenario [performance]: {exc}") from None

    faults_data = data.get("faults", [])
    if not isinstance(faults_data, list):
        raise ScenarioError("scenario key 'faults' must be an array of tables [[faults]]")
    faults = []
    for i, item in enumerate(faults_data):
        key = f"faults[{i}]"
        item = tables.table(item, key, {"joints", "onset", "effectiveness", "bias", "recovery",
                                        "ramp"}, {"onset"})
        joints = item.get("joints", "all")
        if joints != "all" and not (isinstance(joints, list)
                                    and all(isinstance(j, str | int) for j in joints)):
            raise ScenarioError(f"scenario key '{key}.joints' must be \"all\" or a list")
        bias = tables.vector(item.get("bias", 0.0), f"{key}.bias")
        try:
            faults.append(ActuatorFault(
                onset=tables.number(item["onset"], f"{key}.onset"),
                effectiveness=tables.number(item.get("effectiveness", 1.0), f"{key}.effectiveness"),
                bias=bias[0] if len(bias) == 1 else tuple(bias),
                joints=None if joints == "all" else tuple(joints),
                recovery=None if "recovery" not in item
                else tables.number(item["recovery"], f"{key}.recovery"),
                ramp=tables.number(item.get("ramp", 0.0), f"{key}.ramp"),
            ))
        except ParameterError as exc:
            raise ScenarioError(f"scenario [[faults]] #{i}: {exc}") from None

    dist = tables.table(data.get("disturbance", {"type": "none"}), "disturbance",
                        {"type", "fraction"})
    kind = dist.get("type", "proportional")
    if kind == "none":
        disturbance: Disturbance = NoDisturbance()
    elif kind == "proportional":
        try:
            disturbance = ProportionalDisturbance(
                tables.number(dist.get("fraction", 0.05), "disturbance.fraction"))
        except ParameterError as exc:
            raise ScenarioError(f"scenario [disturbance]: {exc}") from None
    else:
        raise ScenarioError(
            f"scenario key 'disturbance.type' must be 'none' or 'proportional', got {kind!r}")

    ctrl = tables.table(data.get("controller", {}), "controller",
                  {"name", "switching", "boundary_width", "gains", "power_layer",
                   "zeta_epsilon"})
    controller = tables.string(ctrl.get("name", "nonsingular"), "controller.name")
    controller_class(controller, where="scenario key 'controller.name': ", error=ScenarioError)
    gains_data = tables.table(ctrl.get("gains", {}), "controller.gains", set(CONTROLLERS))
    gains: dict[str, dict[str, float]] = {}
    for cname, table in gains_data.items():
        fields = {f.name for f in dataclasses.fields(CONTROLLERS[cname].Gains)}
        table = tables.table(table, f"controller.gains.{cname}", fields)
        gains[cname] = {k: tables.number(v, f"controller.gains.{cname}.{k}")
                        for k, v in table.items()}
        try:
            CONTROLLERS[cname].Gains.with_overrides(None, gains[cname])
        except ParameterError as exc:
            raise ScenarioError(f"scenario [controller.gains.{cname}]: {exc}") from None

    sim = tables.table(data.get("simulation", {}), "simulation",
                 {"duration", "dt", "substeps", "saturate"})
    substeps = sim.get("substeps", 1)
    if not isinstance(substeps, int) or isinstance(substeps, bool):
        raise ScenarioError(f"scenario key 'simulation.substeps' must be an integer, "
                            f"got {substeps!r}")
    saturate = sim.get("saturate", False)
    if not isinstance(saturate, bool):
        raise ScenarioError(f"scenario key 'simulation.saturate' must be true or false, "
                            f"got {saturate!r}")
    try:
        settings = SimulationSettings(
            duration=tables.number(sim.get("duration", 20.0), "simulation.duration"),
            dt=tables.number(sim.get("dt", 1e-3), "simulation.dt"),
            substeps=substeps, saturate=saturate,
        )
    except ParameterError as exc:
        raise ScenarioError(f"scenario [simulation]: {exc}") from None

    met = tables.table(data.get("metrics", {}), "metrics", {"window_start", "window_end"})
    try:
        window = SteadyStateWindow(
            start=tables.number(met.get("window_start", 2.0), "metrics.window_start"),
            end=None if "window_end" not in met
            else tables.number(met["window_end"], "metrics.window_end"),
        )
    except ParameterError as exc:
        raise ScenarioError(f"scenario [metrics]: {exc}") from None
    switching = tables.string(ctrl.get("switching", "sign"), "controller.switching")
    power_layer = tables.number(ctrl.get("power_layer", 0.0), "controller.power_layer")
    if power_layer < 0.0:
        raise ScenarioError(f"scenario key 'controller.power_layer' must be >= 0 (0: the "
                            f"paper's sig^mu), got {power_layer!r}")
    zeta_epsilon = None if "zeta_epsilon" not in ctrl \
        else tables.number(ctrl["zeta_epsilon"], "controller.zeta_epsilon")
    if zeta_epsilon is not None and zeta_epsilon <= 0.0:
        raise ScenarioError(f"scenario key 'controller.zeta_epsilon' must be > 0, got "
                            f"{zeta_epsilon!r}")
    return Scenario(
        name=name, leg=dict(leg), q0=q0, v0=v0, reference=reference, performance=performance,
        faults=tuple(faults), disturbance=disturbance, controller=controller, gains=gains,
        switching=switching,
        boundary_width=tables.number(ctrl.get("boundary_width", 0.05), "controller.boundary_width"),
        power_layer=power_layer, zeta_epsilon=zeta_epsilon,
        settings=settings, window=window,
        description=tables.string(data.get("description", ""), "description"), source=source,
        world=world,
    )


def scenario_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    folder = importlib.resources.files("uwrctl_pin.scenario.bundled")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path.

    Shipped: ``paper-4.1``, ``paper-4.2``, ``paper-4.3``.

    Raises:
        ScenarioError: Unknown name, missing file, invalid TOML, unknown key, wrong type.
    """
    if not isinstance(name_or_path, str | os.PathLike):
        raise ScenarioError(f"a scenario is a shipped name ({', '.join(scenario_names())}) or "
                            f"a TOML file path, got {type(name_or_path).__name__}")
    text_name = str(name_or_path)
    if text_name in scenario_names():
        resource = importlib.resources.files("uwrctl_pin.scenario.bundled") / f"{text_name}.toml"
        text, source = resource.read_text(encoding="utf-8"), "<builtin>"
    else:
        path = Path(name_or_path)
        if not path.exists():  # a device or FIFO is refused by name by _read_text
            raise ScenarioError(
                f"no scenario '{text_name}': not a file, and not one of "
                f"{', '.join(scenario_names())}")
        text, source = _read_text(path), str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"invalid TOML in scenario {text_name}: {exc}") from None
    scenario = parse_scenario(data, source if source != "<builtin>" else f"{text_name}.toml")
    return dataclasses.replace(scenario, source=source)


def _read_text(path: Path) -> str:
    """A scenario file's text: a regular file, bounded size, UTF-8 (limits.read_text_file)."""
    return limits.read_text_file(path, "scenario file", ScenarioError)


def run_scenario(
    scenario: Scenario | str | os.PathLike,
    controller: str | Controller | None = None,
    duration: float | None = None,
    dt: float | None = None,
    progress: Callable[[float], None] | None = None,
    monitor: Callable[[int, np.ndarray, np.ndarray], None] | None = None,
    **gain_overrides: Any,
) -> SimulationResult:
    """Run a scenario (optionally with another controller, duration or dt).

    ``scenario``: a :class:`Scenario`, a bundled scenario's name or a TOML file.
    ``progress`` and ``monitor`` are passed to :func:`~uwrctl_pin.sim.simulator.simulate`.
    A plant mismatch (the plant's model differs from the controller's) is a world section:
    :func:`~uwrctl_pin.scenario.sections.mismatch.perturbed_scenario`.
    ``controller``: a name (the scenario's gains apply), or a Controller built by the caller
    on the scenario's controller leg, e.g. ``OpenLoop(leg, torque=...)`` for an open-loop run.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    settings = scenario.settings
    if duration is not None or dt is not None:
        settings = dataclasses.replace(
            settings,
            duration=settings.duration if duration is None else duration,
            dt=settings.dt if dt is None else dt,
        )
    if isinstance(controller, Controller):  # built by the caller (e.g. an OpenLoop)
        if gain_overrides:
            raise ParameterError(f"gain overrides {', '.join(gain_overrides)} apply to a "
                                 f"controller named here, not to the given {controller.name}")
        ctrl = controller
    else:
        ctrl = scenario.make_controller(controller, **gain_overrides)
    leg = scenario.build_leg()
    if len(scenario.q0) != leg.p:
        raise ScenarioError(
            f"scenario '{scenario.name}': initial.q has {len(scenario.q0)} values, "
            f"leg '{leg.name}' has p = {leg.p} joints ({', '.join(leg.joint_names)})")
    window = scenario.window
    moved = window.start >= settings.duration
    if moved:
        window = SteadyStateWindow(start=0.5 * settings.duration)
    plant: Plant | Leg | None = build_plant(scenario.world, leg, settings)
    reference = world_reference(scenario.world, leg, scenario.reference)
    result = simulate(
        ctrl, reference, scenario.q0, scenario.v0, settings=settings,
        faults=scenario.faults, disturbance=scenario.disturbance, window=window,
        progress=progress, plant=plant, monitor=monitor,
        **world_hardware(scenario.world, leg),
        info={"scenario": scenario.name, "window": window.describe(),
              "leg_spec": _leg_spec(scenario, leg),
              "world": {name: spec.describe() for name, spec in scenario.world.items()}},
    )
    result.metrics.update(world_metrics(scenario.world, result))
    if moved and "window_note" not in result.metrics:
        result.metrics["window_note"] = (
            f"window moved from {scenario.window.start:g} s to {window.start:g} s (half the "
            f"{settings.duration:g} s run)")
    return result


@functools.lru_cache(maxsize=64)
def _leg_of(spec_json: str, source: str, stamp: tuple[int, int] | None) -> Leg:
    """One Leg per distinct description (a leg is loaded once per process, not per run).

    ``stamp`` (the URDF file's mtime and size) is part of the key, so an edited file is
    read again rather than answered from the cache.
    """
    return leg_from_spec(json.loads(spec_json), source)


def _file_stamp(source: Any) -> tuple[int, int] | None:
    if not isinstance(source, str) or "<" in source:
        return None
    try:
        stat = os.stat(source)
    except (OSError, ValueError):
        return None
    return stat.st_mtime_ns, stat.st_size


def _leg_spec(scenario: Scenario, leg: Leg) -> dict[str, Any]:
    """Enough to rebuild the leg later (``uwrctl view RESULT_DIR``)."""
    spec: dict[str, Any] = {"source": leg.source} if isinstance(scenario.leg, Leg) \
        else dict(scenario.leg)
    if spec.get("source", "paper") != "paper" or "robot" in spec:
        spec.setdefault("source", leg.source)
        spec["joints"] = list(leg.joint_names)
        spec.setdefault("package_dirs", list(leg.package_dirs))
        if leg.source != "<string>":
            spec["source"] = leg.source
            spec.pop("robot", None)
        spec["gravity"] = leg.gravity.tolist()
    return spec

