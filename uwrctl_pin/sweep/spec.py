"""Sweep specs: a base scenario, controllers, N samples, a root seed and dispersions.

A sweep spec is a TOML file (schema in ``docs/sweeps.md``)::

    [sweep]
    name = "mismatch"
    scenario = "paper-4.3"          # shipped name, or a scenario file (relative to the spec)
    controllers = ["nonsingular", "asmc"]
    samples = 500                   # random draws (per grid cell, when a grid is given)
    seed = 2026                     # root of every run's seed

    [set]                           # fixed changes to the base scenario's mapping
    "simulation.duration" = 6.0

    [parameters]                    # dispersions, by parameter path
    "plant.mass.*" = { dist = "uniform", low = -0.5, high = 0.5 }
    "faults.0.effectiveness" = { dist = "uniform", low = 0.1, high = 1.0 }

A parameter path is either a path into the base scenario's TOML mapping (after ``[set]``),
dotted, with list indices as integers (``faults.0.onset``, ``initial.q.0``,
``controller.gains.nonsingular.kappa``, ``water.density``: any section, including those other
rooms register, works unchanged), applied before
:func:`~uwrctl_pin.scenario.spec.parse_scenario`; a number given to a path that holds a
list sets every element. Or a plant-mismatch path, which perturbs the plant's model only
(:func:`~uwrctl_pin.legs.perturb.perturbed_leg`) while the controller keeps the nominal leg:
``plant.mass.<link>|*`` and ``plant.inertia.<link>|*`` (relative errors),
``plant.com.<link>.x|y|z`` (shift [m]) and ``plant.payload`` (point mass at the foot [kg]).

Runs: sample k (k = 0 .. samples x grid cells - 1) with controller c is run
``k * len(controllers) + c``; every controller of a sample meets the same draws (common
random numbers). The sample's seed is ``SeedSequence(seed, spawn_key=(k,))``'s first 64-bit
state word, so a run can be rerun alone from its id (or its stored seed).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import tomllib
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control import controller_class
from ..exceptions import SweepSpecError, UwrctlError
from ..legs.leg import Leg
from ..legs.perturb import moving_links
from ..limits import MAX_SWEEP_RUNS, read_text_file
from ..scenario.spec import Scenario, parse_scenario, scenario_names
from ..scenario.tables import check_keys, nearest_hint

__all__ = [
    "SweepSpecError",
    "Dispersion",
    "Uniform",
    "Normal",
    "LogUniform",
    "Choice",
    "Grid",
    "DISPERSIONS",
    "MISMATCH_PREFIX",
    "SweepSpec",
    "RunPlan",
    "load_sweep_spec",
    "parse_sweep_spec",
    "mapping_paths",
    "set_path",
    "mismatch_paths",
    "sample_seed",
]

#: Parameter paths starting with this go to the plant's model, not to the scenario mapping.
MISMATCH_PREFIX = "plant."
_MISMATCH_KINDS = ("mass", "inertia", "com", "payload")
_AXES = {"x": 0, "y": 1, "z": 2}


# --------------------------------------------------------------------------- dispersions
class Dispersion(ABC):
    """How one parameter is dispersed over the runs."""

    kind: str = ""
    #: Grid dispersions are enumerated (Cartesian product), not drawn.
    enumerated: bool = False

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> Any:
        """One draw from ``rng``."""

    @classmethod
    @abstractmethod
    def from_table(cls, path: str, table: dict) -> Dispersion:
        """Parse the TOML table ``{dist = ..., ...}`` of parameter ``path``."""

    def grid(self) -> list[Any]:
        """The enumerated values (grid dispersions only)."""
        raise NotImplementedError

    def value_type(self) -> str:
        """Column type of the sampled values: "float", "int", "string" or "bool"."""
        return "float"

    def to_table(self) -> dict[str, Any]:
        """The TOML table (``dist`` and its keys)."""
        return {"dist": self.kind, **{k: v for k, v in vars(self).items()}}


def _numbers(path: str, table: dict, keys: tuple[str, ...]) -> list[float]:
    values = []
    for key in keys:
        if key not in table:
            raise SweepSpecError(f"parameter '{path}': dist = {table['dist']!r} needs "
                                 f"'{key}' (it takes {', '.join(keys)})")
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int | float) \
                or not math.isfinite(value):
            raise SweepSpecError(f"parameter '{path}': '{key}' must be a finite number, "
                                 f"got {value!r}")
        values.append(float(value))
    extra = sorted(set(table) - set(keys) - {"dist"})
    if extra:
        raise SweepSpecError(f"parameter '{path}': unknown key '{extra[0]}'"
                             f"{nearest_hint(extra[0], keys)} for "
                             f"dist = {table['dist']!r} (it takes {', '.join(keys)})")
    return values


def _ordered(path: str, low: float, high: float) -> None:
    if low > high:
        raise SweepSpecError(f"parameter '{path}': low = {low:g} > high = {high:g}")


@dataclass(frozen=True)
class Uniform(Dispersion):
    """U(low, high)."""

    low: float
    high: float
    kind = "uniform"

    def sample(self, rng: np.random.Generator) -> float:  # noqa: D102
        return float(rng.uniform(self.low, self.high))

    @classmethod
    def from_table(cls, path: str, table: dict) -> Uniform:
        """Parse ``{dist = "uniform", low, high}``."""
        low, high = _numbers(path, table, ("low", "high"))
        _ordered(path, low, high)
        return cls(low, high)


@dataclass(frozen=True)
class Normal(Dispersion):
    """N(mean, std^2)."""

    mean: float
    std: float
    kind = "normal"

    def sample(self, rng: np.random.Generator) -> float:  # noqa: D102
        return float(rng.normal(self.mean, self.std))

    @classmethod
    def from_table(cls, path: str, table: dict) -> Normal:
        """Parse ``{dist = "normal", mean, std}``."""
        mean, std = _numbers(path, table, ("mean", "std"))
        if std < 0:
            raise SweepSpecError(f"parameter '{path}': std must be >= 0, got {std:g}")
        return cls(mean, std)


@dataclass(frozen=True)
class LogUniform(Dispersion):
    """exp(U(ln low, ln high)), 0 < low <= high."""

    low: float
    high: float
    kind = "log-uniform"

    def sample(self, rng: np.random.Generator) -> float:  # noqa: D102
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))

    @classmethod
    def from_table(cls, path: str, table: dict) -> LogUniform:
        """Parse ``{dist = "log-uniform", low, high}``."""
        low, high = _numbers(path, table, ("low", "high"))
        if low <= 0:
            raise SweepSpecError(f"parameter '{path}': log-uniform needs low > 0, got {low:g}")
        _ordered(path, low, high)
        return cls(low, high)


def _values(path: str, table: dict, allowed: set[str]) -> list[Any]:
    extra = sorted(set(table) - allowed - {"dist"})
    if extra:
        raise SweepSpecError(f"parameter '{path}': unknown key '{extra[0]}'"
                             f"{nearest_hint(extra[0], allowed)} for "
                             f"dist = {table['dist']!r} (it takes {', '.join(sorted(allowed))})")
    values = table.get("values")
    if not isinstance(values, list) or not values:
        raise SweepSpecError(f"parameter '{path}': 'values' must be a non-empty list")
    kinds = {_value_kind(v) for v in values}
    if kinds == {"int", "float"}:  # numbers, some written 1 and some 1.5: all floats
        kinds = {"float"}
    if len(kinds) != 1 or None in kinds:
        raise SweepSpecError(f"parameter '{path}': 'values' must be all numbers, all strings "
                             f"or all booleans, got {values!r}")
    # Integers stay integers: an integer key (simulation.substeps) refuses 2.0.
    return [float(v) if kinds == {"float"} else v for v in values]


def _value_kind(value: Any) -> str | None:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int" if abs(value) < 2**63 else None
    if isinstance(value, float):
        return "float" if math.isfinite(value) else None
    if isinstance(value, str):
        return "string"
    return None


@dataclass(frozen=True)
class Choice(Dispersion):
    """One of ``values`` (optionally with ``weights``), drawn."""

    values: tuple
    weights: tuple | None = None
    kind = "choice"

    def sample(self, rng: np.random.Generator) -> Any:  # noqa: D102
        p = None if self.weights is None else np.asarray(self.weights) / sum(self.weights)
        return self.values[int(rng.choice(len(self.values), p=p))]

    def value_type(self) -> str:  # noqa: D102
        return _value_kind(self.values[0]) or "float"

    def to_table(self) -> dict[str, Any]:  # noqa: D102
        table = {"dist": self.kind, "values": list(self.values)}
        if self.weights is not None:
            table["weights"] = list(self.weights)
        return table

    @classmethod
    def from_table(cls, path: str, table: dict) -> Choice:
        """Parse ``{dist = "choice", values = [...], weights = [...]}``."""
        values = _values(path, table, {"values", "weights"})
        weights = table.get("weights")
        if weights is not None:
            if not (isinstance(weights, list) and len(weights) == len(values)
                    and all(_value_kind(w) in ("int", "float") and w >= 0 for w in weights)
                    and sum(weights) > 0):
                raise SweepSpecError(f"parameter '{path}': 'weights' must be {len(values)} "
                                     f"numbers >= 0, not all 0")
            weights = tuple(float(w) for w in weights)
        return cls(tuple(values), weights)


@dataclass(frozen=True)
class Grid(Dispersion):
    """Every value of ``values`` (or of ``linspace(low, high, num)``), enumerated.

    The sweep takes the Cartesian product of its grids and draws ``samples`` runs per cell.
    """

    values: tuple
    kind = "grid"
    enumerated = True

    def sample(self, rng: np.random.Generator) -> Any:  # noqa: D102
        raise NotImplementedError("grid values are enumerated, not drawn")

    def grid(self) -> list[Any]:  # noqa: D102
        return list(self.values)

    def value_type(self) -> str:  # noqa: D102
        return _value_kind(self.values[0]) or "float"

    def to_table(self) -> dict[str, Any]:  # noqa: D102
        return {"dist": self.kind, "values": list(self.values)}

    @classmethod
    def from_table(cls, path: str, table: dict) -> Grid:
        """Parse ``{dist = "grid", values = [...]}`` or ``{dist = "grid", low, high, num}``."""
        if "values" in table:
            return cls(tuple(_values(path, table, {"values"})))
        num = table.get("num")
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise SweepSpecError(f"parameter '{path}': grid needs 'values' or low, high and "
                                 f"an integer num >= 1, got num = {num!r}")
        if num > MAX_SWEEP_RUNS:  # refused before linspace allocates it
            raise SweepSpecError(f"parameter '{path}': grid num = {num} is more than the "
                                 f"limit of {MAX_SWEEP_RUNS} runs of a sweep")
        low, high = _numbers(path, {k: v for k, v in table.items() if k != "num"},
                             ("low", "high"))
        _ordered(path, low, high)
        values = np.linspace(low, high, num)
        if all(_value_kind(table[k]) == "int" for k in ("low", "high")) \
                and np.all(values == np.round(values)):
            return cls(tuple(int(v) for v in values))  # low = 1, high = 4, num = 4: 1 .. 4
        return cls(tuple(float(v) for v in values))


#: Dispersion parsers by ``dist`` name.
DISPERSIONS: dict[str, type[Dispersion]] = {"uniform": Uniform, "normal": Normal,
                                "log-uniform": LogUniform, "choice": Choice, "grid": Grid}


def _dispersion(path: str, table: Any) -> Dispersion:
    if not isinstance(table, dict):
        raise SweepSpecError(f"parameter '{path}' must be a table {{dist = ..., ...}}, "
                             f"got {table!r}")
    kind = table.get("dist")
    if kind not in DISPERSIONS:
        raise SweepSpecError(f"parameter '{path}': unknown dist {kind!r}; choose from "
                             f"{', '.join(DISPERSIONS)}")
    return DISPERSIONS[kind].from_table(path, table)


# --------------------------------------------------------------------------- paths
def _scalar(value: Any) -> bool:
    return isinstance(value, bool | int | float | str)


def mapping_paths(mapping: Any, prefix: str = "") -> list[str]:
    """Every settable path of a TOML mapping: scalars, lists of scalars and their elements."""
    paths: list[str] = []
    if isinstance(mapping, dict):
        for key, value in mapping.items():
            paths += mapping_paths(value, f"{prefix}{key}.")
    elif isinstance(mapping, list):
        if mapping and all(_scalar(v) for v in mapping):
            paths.append(prefix[:-1])
        for i, value in enumerate(mapping):
            paths += mapping_paths(value, f"{prefix}{i}.")
    elif _scalar(mapping):
        paths.append(prefix[:-1])
    return paths


def set_path(mapping: dict, path: str, value: Any, create: bool = False) -> None:
    """Set ``path`` of ``mapping`` in place (a scalar to a list path sets every element).

    Args:
        mapping: A TOML mapping (changed).
        path: Dotted path; integers index lists.
        value: The new value.
        create: Create missing tables on the way (``[set]``); else the path must exist.

    Raises:
        SweepSpecError: The path does not exist (and ``create`` is False) or crosses a scalar.
    """
    tokens = path.split(".")
    node: Any = mapping
    for depth, token in enumerate(tokens):
        last = depth == len(tokens) - 1
        where = ".".join(tokens[:depth + 1])
        if isinstance(node, list):
            if not token.isdigit() or int(token) >= len(node):
                raise SweepSpecError(f"path '{path}': '{where}' indexes a list of "
                                     f"{len(node)} items")
            key: Any = int(token)
        elif isinstance(node, dict):
            key = token
            if key not in node:
                if not create:
                    raise SweepSpecError(f"path '{path}': no key '{where}' in the base scenario")
                node[key] = value if last else {}
        else:
            raise SweepSpecError(f"path '{path}': '{'.'.join(tokens[:depth])}' is not a table")
        if last:
            old = node[key]
            if isinstance(old, list) and _scalar(value):
                node[key] = [value] * len(old)
            else:
                node[key] = value
        else:
            node = node[key]


def mismatch_paths(leg: Leg) -> list[str]:
    """The plant-mismatch paths of a leg."""
    links = moving_links(leg)
    paths = [f"plant.mass.{link}" for link in [*links, "*"]]
    paths += [f"plant.inertia.{link}" for link in [*links, "*"]]
    paths += [f"plant.com.{link}.{axis}" for link in links for axis in _AXES]
    return paths + ["plant.payload"]


def sample_seed(root: int, sample: int) -> int:
    """Seed of sample ``sample``: the first 64-bit state word of its spawned SeedSequence."""
    sequence = np.random.SeedSequence(root, spawn_key=(sample,))
    return int(sequence.generate_state(1, np.uint64)[0])


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class RunPlan:
    """What one run is: its id, sample, controller, seed, and the sampled values."""

    run_id: int
    sample: int
    controller: str
    seed: int
    values: dict[str, Any]
    mapping: dict[str, Any]
    errors: dict[str, dict[str, Any]]
    payload: float
    resampled: int = 0


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec.

    Attributes:
        name: Sweep name.
        scenario: The base scenario as given (shipped name or path).
        source: Where the base scenario's relative paths resolve from.
        base: The base scenario's TOML mapping after ``[set]``.
        controllers: Controller names.
        samples: Random draws per grid cell (>= 1).
        seed: Root seed.
        parameters: Dispersions by parameter path, in spec order.
        max_resample: Redraws allowed when a perturbed inertia is not physical.
        tolerance: Optional tracking tolerance [rad] of the summary: the rate of completed
            runs with E2 <= tolerance (for controllers that do not know the envelope).
        fixed: The ``[set]`` table (for the record).
    """

    name: str
    scenario: str
    source: str
    base: dict[str, Any]
    controllers: tuple[str, ...]
    samples: int
    seed: int
    parameters: dict[str, Dispersion]
    max_resample: int = 20
    tolerance: float | None = None
    fixed: dict[str, Any] = field(default_factory=dict)

    @property
    def cells(self) -> list[dict[str, Any]]:
        """The grid cells (one empty cell when no grid is given)."""
        grids = {p: d.grid() for p, d in self.parameters.items() if d.enumerated}
        return [dict(zip(grids, combo, strict=True))
                for combo in itertools.product(*grids.values())]

    @property
    def n_cells(self) -> int:
        """Grid cells: the product of the grids' sizes (1 without a grid)."""
        return math.prod(len(d.grid()) for d in self.parameters.values() if d.enumerated)

    def cell(self, index: int) -> dict[str, Any]:
        """Grid cell ``index`` (``cells[index]``, without building the product)."""
        grids = {p: d.grid() for p, d in self.parameters.items() if d.enumerated}
        values = {}
        for path in reversed(list(grids)):  # the last grid varies fastest, as in product()
            index, i = divmod(index, len(grids[path]))
            values[path] = grids[path][i]
        return {p: values[p] for p in grids}

    @property
    def n_samples(self) -> int:
        """Samples in all: ``samples`` x grid cells."""
        return self.samples * self.n_cells

    @property
    def n_runs(self) -> int:
        """Runs in all: samples x controllers."""
        return self.n_samples * len(self.controllers)

    def fingerprint(self) -> str:
        """SHA-256 of everything that decides the runs' rows.

        Not the name, nor where the files are (a study folder stays valid when the checkout
        moves): the base scenario enters by its content.
        """
        content = {"base": self.base,
                   "controllers": list(self.controllers), "samples": self.samples,
                   "seed": self.seed, "max_resample": self.max_resample,
                   "parameters": {p: d.to_table() for p, d in self.parameters.items()}}
        text = json.dumps(content, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def describe(self) -> dict[str, Any]:
        """JSON-ready description (stored beside the table)."""
        return {"name": self.name, "scenario": self.scenario,
                "controllers": list(self.controllers), "samples": self.samples,
                "seed": self.seed, "n_runs": self.n_runs, "set": self.fixed,
                "max_resample": self.max_resample, "tolerance": self.tolerance,
                "fingerprint": self.fingerprint(),
                "parameters": {p: d.to_table() for p, d in self.parameters.items()}}

    def plan(self, run_id: int, leg: Leg | None = None) -> RunPlan:
        """The run ``run_id``: its draws, the mapping to parse and the plant's errors.

        A draw whose perturbed inertia is not physical is redrawn (all random parameters of
        the sample, from the same stream) up to ``max_resample`` times; ``resampled`` counts
        the redraws and the plan's ``errors`` then carry the last, still unphysical, draw
        (the run is reported as rejected).

        Raises:
            SweepSpecError: ``run_id`` outside 0 .. n_runs - 1.
        """
        from ..legs.perturb import UnphysicalInertiaError, perturbed_inertias

        if not (isinstance(run_id, int | np.integer) and 0 <= run_id < self.n_runs):
            raise SweepSpecError(f"run id {run_id!r} is not in 0 .. {self.n_runs - 1} "
                                 f"(sweep '{self.name}' has {self.n_runs} runs)")
        run_id = int(run_id)
        sample, c = divmod(run_id, len(self.controllers))
        cell = self.cell(sample // self.samples)
        seed = sample_seed(self.seed, sample)
        rng = np.random.default_rng(seed)
        random = [p for p, d in self.parameters.items() if not d.enumerated]
        resampled = 0
        while True:
            values = {p: (cell[p] if p in cell else None) for p in self.parameters}
            for p in random:
                values[p] = self.parameters[p].sample(rng)
            errors, payload = _plant_errors(values)
            if not errors and not payload or leg is None:
                break
            try:
                perturbed_inertias(leg, errors, payload=payload)
                break
            except UnphysicalInertiaError:
                if resampled >= self.max_resample:
                    break
                resampled += 1
        mapping = copy.deepcopy(self.base)
        for path, value in values.items():
            if not _is_mismatch(path):
                set_path(mapping, path, value)
        return RunPlan(run_id=run_id, sample=sample, controller=self.controllers[c], seed=seed,
                       values=values, mapping=mapping, errors=errors, payload=payload,
                       resampled=resampled)


def _is_mismatch(path: str) -> bool:
    parts = path.split(".")
    return len(parts) >= 2 and parts[0] == "plant" and parts[1] in _MISMATCH_KINDS


def _plant_errors(values: dict[str, Any]) -> tuple[dict[str, dict[str, Any]], float]:
    """perturbed_leg's ``errors`` and ``payload`` from the sampled mismatch paths."""
    errors: dict[str, dict[str, Any]] = {}
    payload = 0.0
    for path, value in values.items():
        if not _is_mismatch(path):
            continue
        parts = path.split(".")
        if parts[1] == "payload":
            payload = float(value)
        elif parts[1] == "com":
            com = errors.setdefault(parts[2], {}).setdefault("com", [0.0, 0.0, 0.0])
            com[_AXES[parts[3]]] = float(value)
        else:
            errors.setdefault(parts[2], {})[parts[1]] = float(value)
    return errors, payload


_SWEEP_KEYS = {"name", "scenario", "controllers", "samples", "seed", "max_resample",
               "tolerance"}


def parse_sweep_spec(data: dict[str, Any], origin: str = "<mapping>") -> SweepSpec:
    """Build a SweepSpec from a TOML mapping; every bad key, path or value is named.

    Args:
        data: The spec's mapping (``[sweep]``, ``[set]``, ``[parameters]``).
        origin: The spec file's path (relative scenario paths resolve from its folder).

    Raises:
        SweepSpecError: An unknown key, an unknown parameter path (the valid ones are
            listed), a bad dispersion (low > high, ...), N <= 0, an unknown controller, or an
            invalid base scenario.
    """
    unknown = sorted(set(data) - {"sweep", "set", "parameters"})
    if unknown:
        raise SweepSpecError(f"{origin}: unknown table [{unknown[0]}]; a sweep spec has "
                             f"[sweep], [set], [parameters]")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise SweepSpecError(f"{origin}: a sweep spec needs a [sweep] table")
    check_keys(head, _SWEEP_KEYS, "sweep", origin, error=SweepSpecError,
               allowed_label="allowed")
    for key in ("scenario", "samples"):
        if key not in head:
            raise SweepSpecError(f"{origin}: missing key 'sweep.{key}'")
    samples, seed = head["samples"], head.get("seed", 0)
    for key, value, low in (("samples", samples, 1), ("seed", seed, 0),
                            ("max_resample", head.get("max_resample", 20), 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise SweepSpecError(f"{origin}: 'sweep.{key}' must be an integer >= {low}, "
                                 f"got {value!r}")
    tolerance = head.get("tolerance")
    if tolerance is not None and (isinstance(tolerance, bool)
                                  or not isinstance(tolerance, int | float) or tolerance <= 0):
        raise SweepSpecError(f"{origin}: 'sweep.tolerance' must be a number > 0 [rad], "
                             f"got {tolerance!r}")
    controllers = head.get("controllers", ["nonsingular"])
    if isinstance(controllers, str):
        controllers = [controllers]
    if not (isinstance(controllers, list) and controllers):
        raise SweepSpecError(f"{origin}: 'sweep.controllers' must be a non-empty list")
    for name in controllers:
        controller_class(name, where=f"{origin}: sweep.controllers: ", error=SweepSpecError)
    if len(set(controllers)) != len(controllers):
        raise SweepSpecError(f"{origin}: sweep.controllers lists a controller twice")

    scenario = head["scenario"]
    if isinstance(scenario, Scenario):  # in code: the same forms as run_scenario and tune
        base, source = tomllib.loads(scenario.to_toml()), scenario.source or "<scenario>"
        scenario = scenario.name
    elif not isinstance(scenario, str | os.PathLike):
        raise SweepSpecError(f"{origin}: 'sweep.scenario' must be a scenario name, a TOML "
                             f"file or a Scenario, got {scenario!r}")
    else:
        base, source = _base_mapping(os.fspath(scenario), origin)
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise SweepSpecError(f"{origin}: [set] must be a table of path = value")
    for path, value in fixed.items():
        set_path(base, path, value, create=True)
    try:
        parsed = parse_scenario(copy.deepcopy(base), source)
        leg = parsed.build_leg()
    except UwrctlError as exc:
        raise SweepSpecError(f"{origin}: base scenario '{scenario}' (after [set]): {exc}"
                             ) from None

    table = data.get("parameters", {})
    if not isinstance(table, dict):
        raise SweepSpecError(f"{origin}: [parameters] must be a table of path = {{dist = ...}}")
    valid = [p for p in mapping_paths(base) if p not in ("name", "description")]
    valid += mismatch_paths(leg)
    parameters: dict[str, Dispersion] = {}
    for path, spec in table.items():
        if path not in valid:
            raise SweepSpecError(f"{origin}: unknown parameter path '{path}'; valid paths: "
                                 f"{', '.join(valid)}")
        parameters[path] = _dispersion(path, spec)
    grids = {p: len(d.grid()) for p, d in parameters.items() if d.enumerated}
    runs = samples * math.prod(grids.values()) * len(controllers)
    if runs > MAX_SWEEP_RUNS:  # refused before anything is planned, allocated or written
        cells = " x ".join(f"{n} ({p})" for p, n in grids.items())
        raise SweepSpecError(
            f"{origin}: the sweep has {runs:.3g} runs ({samples} samples"
            + (f" x {cells} grid cells" if grids else "")
            + f" x {len(controllers)} controllers), more than the limit {MAX_SWEEP_RUNS:.0e}")
    return SweepSpec(name=str(head.get("name", Path(origin).stem)), scenario=scenario,
                     source=source, base=base, controllers=tuple(controllers),
                     samples=samples, seed=seed, parameters=parameters,
                     max_resample=head.get("max_resample", 20), fixed=dict(fixed),
                     tolerance=tolerance)


def _base_mapping(scenario: str, origin: str) -> tuple[dict[str, Any], str]:
    import importlib.resources

    if scenario in scenario_names():
        resource = importlib.resources.files("uwrctl_pin.scenario.bundled") / f"{scenario}.toml"
        text, source = resource.read_text(encoding="utf-8"), f"{scenario}.toml"
    else:
        path = Path(scenario)
        if not path.is_absolute() and origin not in ("<mapping>", ""):
            path = Path(origin).parent / path
        if not path.is_file():
            raise SweepSpecError(f"{origin}: base scenario '{scenario}' is not a file nor one "
                                 f"of {', '.join(scenario_names())}")
        text, source = read_text_file(path, "base scenario", SweepSpecError), \
            str(path.resolve())
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError(f"invalid TOML in base scenario {scenario}: {exc}") from None


def load_sweep_spec(path: str | os.PathLike) -> SweepSpec:
    """Read a sweep spec file.

    Raises:
        SweepSpecError: Missing file, invalid TOML, or any error of :func:`parse_sweep_spec`.
    """
    path = Path(path)
    if not path.is_file():
        raise SweepSpecError(f"sweep spec not found: {path}")
    try:
        data = tomllib.loads(read_text_file(path, "sweep spec", SweepSpecError))
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError(f"invalid TOML in sweep spec {path}: {exc}") from None
    return parse_sweep_spec(data, str(path))
