"""A gain set in a file: what ``uwrctl tune`` writes and ``uwrctl run --gains`` reads.

``gains.toml``::

    controller = "nonsingular"

    [gains]              # every gain of the controller (floats written to round-trip exactly)
    alpha = 100.0
    kappa = 41.27...
    ...

    [performance]        # only when b2 of (46) was tuned
    b2 = 1.73...

    [provenance]         # free-form, not read back: study, storage, trial, cost, scenario

Use it from Python with :func:`load_gains` (the ``Gains`` instance a controller takes:
``NonsingularPPTSMC(leg, gains=load_gains(path))``) or :func:`load_tuned` (controller name,
gains and b2, with :meth:`TunedGains.apply` for a scenario).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control import CONTROLLERS, Controller, controller_class
from ..control.base import Gains
from ..control.performance import ExponentialPerformance, PerformanceFunction
from ..exceptions import ParameterError
from ..files import atomic_write_text
from ..legs.leg import Leg
from ..scenario.spec import Scenario
from ..scenario.tables import nearest_hint

__all__ = ["TunedGains", "load_gains", "load_tuned", "write_gains", "with_b2"]


def with_b2(performance: PerformanceFunction, b2: float) -> ExponentialPerformance:
    """(46) with the same b1, b3 and the decay rate b2 [1/s] on every joint."""
    if not isinstance(performance, ExponentialPerformance):
        raise ParameterError(f"b2 belongs to the exponential performance function (46); this "
                             f"scenario uses {type(performance).__name__}")
    return ExponentialPerformance(b1=performance.b1, b2=float(b2), b3=performance.b3)


@dataclass(frozen=True)
class TunedGains:
    """A controller's complete gain set, with b2 of (46) when it was tuned.

    Attributes:
        controller: Controller short name.
        gains: The validated gains (an instance of the controller's ``Gains``).
        b2: Decay rate of the performance function [1/s], or None (the scenario's).
        provenance: Where the gains came from (study, trial, cost), free-form.
    """

    controller: str
    gains: Gains
    b2: float | None = None
    provenance: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_values(cls, controller: str, values: dict[str, float],
                    base: dict[str, float] | None = None,
                    provenance: dict[str, Any] | None = None) -> TunedGains:
        """From tuned values by name (``"b2"`` included), over ``base`` gains by name.

        Raises:
            ParameterError: Unknown controller or gain, or gains that break the controller's
                constraints (named).
        """
        controller_class(controller)
        values = dict(values)
        b2 = values.pop("b2", None)
        gains_cls = CONTROLLERS[controller].Gains
        gains = gains_cls.with_overrides(None, {**(base or {}), **values})
        if b2 is not None and not (isinstance(b2, int | float) and math.isfinite(b2) and b2 > 0):
            raise ParameterError(f"b2 must be a finite number > 0, got {b2!r}")
        return cls(controller, gains, None if b2 is None else float(b2), dict(provenance or {}))

    def performance(self, base: PerformanceFunction | None = None) -> PerformanceFunction | None:
        """The performance function to run with: ``base`` with this b2 (``base`` if no b2)."""
        if self.b2 is None:
            return base
        return with_b2(base if base is not None else ExponentialPerformance(), self.b2)

    def make_controller(self, leg: Leg, performance: PerformanceFunction | None = None,
                        **kwargs: Any) -> Controller:
        """The controller on ``leg`` with these gains (and b2 applied to ``performance``)."""
        return CONTROLLERS[self.controller](leg, gains=self.gains,
                                            performance=self.performance(performance), **kwargs)

    def apply(self, scenario: Scenario) -> Scenario:
        """``scenario`` running this controller with these gains (and b2)."""
        gains = {**scenario.gains, self.controller: self.gains.to_dict()}
        performance = scenario.performance if self.b2 is None else with_b2(
            scenario.performance, self.b2)
        return dataclasses.replace(scenario, controller=self.controller, gains=gains,
                                   performance=performance)

    def to_toml(self) -> str:
        """The ``gains.toml`` text (see the module docstring); floats round-trip exactly."""
        lines = ["# Gains written by uwrctl tune; use with: uwrctl run ... --gains FILE",
                 f"controller = {json.dumps(self.controller)}", "", "[gains]"]
        lines += [f"{name} = {value!r}" for name, value in self.gains.to_dict().items()]
        if self.b2 is not None:
            lines += ["", "[performance]", f"b2 = {self.b2!r}"]
        if self.provenance:
            lines += ["", "[provenance]"]
            lines += [f"{key} = {_toml_scalar(value)}" for key, value in self.provenance.items()
                      if value is not None]
        return "\n".join(lines) + "\n"


def _toml_scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        value = float(value)
        return repr(value) if math.isfinite(value) else json.dumps(str(value))
    return json.dumps(str(value))


def write_gains(tuned: TunedGains, path: str | os.PathLike) -> Path:
    """Write ``tuned`` as ``gains.toml`` (atomically)."""
    return atomic_write_text(path, tuned.to_toml())


#: The top-level keys of a gains file.
_GAINS_FILE_KEYS = {"controller", "gains", "performance", "provenance"}


def load_tuned(path: str | os.PathLike) -> TunedGains:
    """Read a ``gains.toml``.

    Raises:
        ParameterError: Missing file, invalid TOML, unknown controller, key or gain, or
            gains that break the controller's constraints; the message names the file.
    """
    from ..limits import read_text_file

    try:  # bounded, a regular file, UTF-8 (the message names the file)
        data = tomllib.loads(read_text_file(path, "gains file", ParameterError))
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"invalid TOML in gains file {path}: {exc}") from None
    unknown = sorted(set(data) - _GAINS_FILE_KEYS)
    if unknown:
        raise ParameterError(f"gains file {path}: unknown key '{unknown[0]}'"
                             f"{nearest_hint(unknown[0], _GAINS_FILE_KEYS)}; valid: "
                             f"controller, [gains], [performance], [provenance]")
    controller = data.get("controller")
    controller_class(controller, where=f"gains file {path}: controller must be one of "
                                       f"the controllers: ")
    assert isinstance(controller, str)  # controller_class refused anything else
    gains = data.get("gains", {})
    performance = data.get("performance", {})
    if not isinstance(gains, dict) or not isinstance(performance, dict):
        raise ParameterError(f"gains file {path}: [gains] and [performance] must be tables")
    bad = sorted(set(performance) - {"b2"})
    if bad:
        raise ParameterError(f"gains file {path}: unknown key 'performance.{bad[0]}'; valid: b2")
    values = dict(gains)
    if "b2" in performance:
        values["b2"] = performance["b2"]
    provenance = data.get("provenance", {})
    try:
        return TunedGains.from_values(controller, values,
                                      provenance=provenance if isinstance(provenance, dict)
                                      else {})
    except ParameterError as exc:
        raise ParameterError(f"gains file {path}: {exc}") from None


def load_gains(path: str | os.PathLike) -> Gains:
    """The gain set of a ``gains.toml``, as its controller's ``Gains`` instance.

    ``NonsingularPPTSMC(leg, gains=load_gains(path))`` or ``make_controller(name, leg,
    gains=load_gains(path))``. A tuned b2 is not part of the gains: use :func:`load_tuned`.
    """
    return load_tuned(path).gains
