"""What a tuning study searches and how it scores a run: ranges, weights, the ranges file.

The search space of a controller is derived from its ``Gains`` dataclass
(:mod:`uwrctl_pin.control`), never from a hand-copied list:

* a gain in ``Gains.intervals`` (0 < mu < 1, 1 < mu_T < 2, ...) is searched uniformly
  inside its open interval, inset by 5 % of the width at each end;
* a gain in ``Gains.positive`` is searched on a log scale over two decades around its
  default, ``[default / 10, 10 default]``;
* any other gain is constrained only by ``Gains.check()``: its bounds there are found by
  bisection on the constructor (the other gains at their defaults). With two bounds it is
  searched between them (inset); with one bound b (PPTSMC's nu > 1) from b to
  ``b + max(|b|, 2 (default - b))``, inset, so 1 < nu < 2;
* optionally the decay rate b2 of the performance function (46), log scale over
  ``[b2 / 10, 10 b2]`` around the scenario's value (only for the PPTSMC controllers, the
  ones that enforce the envelope).

Relations between gains that ``check()`` enforces (AFTSMC's mu_T < nu_T) are not folded
into the ranges: a sample that breaks one is pruned at once, before any simulation.

The cost of a run (minimised) is dimensionless::

    cost = w_E1 E1 / E1_0 + w_chattering chattering / chattering_0
         + w_energy energy / energy_0 + w_saturation saturated fraction

where ``_0`` are the default gains' values on the same scenario (so the defaults score
``w_E1 + w_chattering + w_energy`` plus their saturation term) and the saturated fraction
is the share of ticks on which some commanded torque exceeds its joint's effort limit.
Default weights: :data:`DEFAULT_WEIGHTS`.

The ranges file (TOML, ``--ranges``)::

    [ranges.nonsingular]             # one table per controller
    kappa = [5.0, 100.0]             # low, high; log scale when high/low >= 10
    mu = { low = 0.3, high = 0.9 }   # or a table, with an optional log = true/false
    alpha = 100.0                    # a number: not tuned, held at that value
    b2 = [0.5, 3.0]                  # also tune the performance function's b2

    [weights]
    E1 = 1.0
    chattering = 0.5
    energy = 0.2
    saturation = 1.0
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, field
from typing import Any

from ..control import CONTROLLERS, controller_class
from ..control.base import Gains
from ..exceptions import ParameterError
from ..limits import read_text_file

__all__ = [
    "B2",
    "DEFAULT_WEIGHTS",
    "GainRange",
    "TuningSpace",
    "default_ranges",
    "gain_limits",
    "load_tuning_space",
    "tuning_space",
]

#: Name of the performance function's decay rate in a search space.
B2 = "b2"

#: Default weights of the cost terms (each term is 1 for the default gains, but saturation).
DEFAULT_WEIGHTS: dict[str, float] = {
    "E1": 1.0, "chattering": 0.5, "energy": 0.2, "saturation": 1.0,
}

#: Fraction of an interval's width left out at each end.
_INSET = 0.05
#: Span of a positive gain around its default (a factor each way).
_DECADE = 10.0


@dataclass(frozen=True)
class GainRange:
    """The values one gain (or b2) may take in a study.

    Attributes:
        name: Gain name (a field of the controller's Gains), or ``"b2"``.
        low, high: Bounds, low < high (both included in the search).
        log: Sample on a log scale (needs low > 0).
    """

    name: str
    low: float
    high: float
    log: bool = False

    def __post_init__(self):
        for bound in ("low", "high"):
            value = getattr(self, bound)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                    value):
                raise ParameterError(f"range of '{self.name}': {bound} must be a finite number, "
                                     f"got {value!r}")
            object.__setattr__(self, bound, float(value))
        if not self.low < self.high:
            raise ParameterError(f"range of '{self.name}': low must be < high, got low = "
                                 f"{self.low!r}, high = {self.high!r}")
        if self.log and not self.low > 0:
            raise ParameterError(f"range of '{self.name}': a log-scale range needs low > 0, "
                                 f"got {self.low!r}")

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in [low, high]."""
        return self.low <= value <= self.high

    def to_dict(self) -> dict[str, Any]:
        """JSON/TOML-ready mapping."""
        return {"low": self.low, "high": self.high, "log": self.log}


@dataclass(frozen=True)
class TuningSpace:
    """A controller's search space, the gains held fixed and the cost weights.

    Attributes:
        controller: Controller short name.
        ranges: Tuned gains (and maybe ``"b2"``) by name.
        fixed: Gains held at a value other than the scenario's, by name.
        weights: Cost weights by term (E1, chattering, energy, saturation).
    """

    controller: str
    ranges: dict[str, GainRange]
    fixed: dict[str, float] = field(default_factory=dict)
    weights: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_WEIGHTS))

    @property
    def tunes_b2(self) -> bool:
        """Whether b2 of the performance function is searched."""
        return B2 in self.ranges

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (stored with the study to check a resumed run)."""
        return {"controller": self.controller,
                "ranges": {name: r.to_dict() for name, r in self.ranges.items()},
                "fixed": dict(self.fixed), "weights": dict(self.weights)}


def _gains_class(controller: str) -> type[Gains]:
    return controller_class(controller).Gains


def _accepts(cls: type[Gains], name: str, value: float) -> bool:
    try:
        cls(**{name: value})
    except ParameterError:
        return False
    return True


def _check_bound(cls: type[Gains], name: str, default: float, direction: float) -> float | None:
    """The bound ``check()`` puts on ``name`` below (direction -1) or above (+1) its default."""
    scale = max(abs(default), 1.0)
    inside = default
    for exponent in range(-3, 7):
        trial = default + direction * scale * 2.0 ** exponent
        if not _accepts(cls, name, trial):
            outside = trial
            break
        inside = trial
    else:
        return None
    for _ in range(60):
        middle = 0.5 * (inside + outside)
        if _accepts(cls, name, middle):
            inside = middle
        else:
            outside = middle
    return float(f"{outside:.9g}")


def _inset(name: str, low: float, high: float) -> GainRange:
    width = high - low
    return GainRange(name, low + _INSET * width, high - _INSET * width)


def gain_limits(controller: str, name: str) -> tuple[float | None, float | None]:
    """The open bounds (low, high) a gain must lie strictly within (None: unbounded).

    From ``Gains.intervals``, ``Gains.positive`` (low 0), or else found by bisection on
    ``Gains.check()`` with the other gains at their defaults.
    """
    cls = _gains_class(controller)
    if name in cls.intervals:
        low, high = cls.intervals[name]
        return float(low), float(high)
    if name in cls.positive:
        return 0.0, None
    default = getattr(cls(), name)
    return _check_bound(cls, name, default, -1.0), _check_bound(cls, name, default, +1.0)


def default_ranges(controller: str, *, b2: float | None = None) -> dict[str, GainRange]:
    """The derived search space of a controller (see the module docstring for the rules).

    Args:
        controller: Controller short name (nonsingular, integral, asmc, aftsmc).
        b2: The scenario's b2 [1/s] to also search b2 around it; None leaves b2 out.

    Raises:
        ParameterError: Unknown controller, or b2 for a controller without an envelope.
    """
    cls = _gains_class(controller)
    defaults = cls()
    ranges: dict[str, GainRange] = {}
    for f in dataclasses.fields(cls):
        name, default = f.name, getattr(defaults, f.name)
        low, high = gain_limits(controller, name)
        if name in cls.positive:
            ranges[name] = GainRange(name, default / _DECADE, default * _DECADE, log=True)
        elif low is not None and high is not None:
            ranges[name] = _inset(name, low, high)
        elif low is not None:
            ranges[name] = _inset(name, low, low + max(abs(low), 2 * (default - low)))
        elif high is not None:
            ranges[name] = _inset(name, high - max(abs(high), 2 * (high - default)), high)
        else:
            span = max(abs(default), 1.0)
            ranges[name] = GainRange(name, default - span, default + span)
    if b2 is not None:
        _check_b2_applies(controller)
        ranges[B2] = GainRange(B2, b2 / _DECADE, b2 * _DECADE, log=True)
    return ranges


def _check_b2_applies(controller: str) -> None:
    if not CONTROLLERS[controller].enforces_bound:
        enforcing = [name for name, cls in CONTROLLERS.items() if cls.enforces_bound]
        raise ParameterError(f"b2 shapes the envelope a(t) only the {', '.join(enforcing)} "
                             f"controllers enforce; controller '{controller}' does not use it")


def tuning_space(controller: str, *, b2: float | None = None,
                 weights: dict[str, float] | None = None) -> TuningSpace:
    """The default :class:`TuningSpace` of a controller (optionally with b2 and weights)."""
    return TuningSpace(controller, default_ranges(controller, b2=b2),
                       weights=_checked_weights(weights or {}, "weights"))


def _checked_weights(table: dict[str, Any], where: str) -> dict[str, float]:
    weights = dict(DEFAULT_WEIGHTS)
    for key, value in table.items():
        if key not in DEFAULT_WEIGHTS:
            raise ParameterError(f"{where}: unknown cost term '{key}'; valid: "
                                 f"{', '.join(DEFAULT_WEIGHTS)}")
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and value >= 0):
            raise ParameterError(f"{where}: weight '{key}' must be a finite number >= 0, "
                                 f"got {value!r}")
        weights[key] = float(value)
    if not any(weights.values()):
        raise ParameterError(f"{where}: at least one weight must be > 0")
    return weights


def _range_from(name: str, value: Any, where: str) -> GainRange | float:
    if isinstance(value, bool):
        raise ParameterError(f"{where}.{name}: give a number (fixed), [low, high] or "
                             f"{{low, high, log}}, got {value!r}")
    if isinstance(value, int | float):
        return float(value)
    log = None
    if isinstance(value, list):
        if len(value) != 2:
            raise ParameterError(f"{where}.{name}: a range is [low, high], got {value!r}")
        low, high = value
    elif isinstance(value, dict):
        unknown = sorted(set(value) - {"low", "high", "log"})
        if unknown or not {"low", "high"} <= set(value):
            raise ParameterError(f"{where}.{name}: a range table has keys low, high and "
                                 f"optionally log, got {', '.join(sorted(value))}")
        low, high, log = value["low"], value["high"], value.get("log")
        if log is not None and not isinstance(log, bool):
            raise ParameterError(f"{where}.{name}.log must be true or false, got {log!r}")
    else:
        raise ParameterError(f"{where}.{name}: give a number (fixed), [low, high] or "
                             f"{{low, high, log}}, got {value!r}")
    for bound, number in (("low", low), ("high", high)):
        if isinstance(number, bool) or not isinstance(number, int | float):
            raise ParameterError(f"{where}.{name}: {bound} must be a number, got {number!r}")
    if not low < high:
        raise ParameterError(f"{where}.{name}: low must be < high, got low = {low!r}, "
                             f"high = {high!r}")
    if log is None:
        log = low > 0 and high / low >= _DECADE
    try:
        return GainRange(name, low, high, log)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def load_tuning_space(path: str | os.PathLike | None, controller: str, *,
                      b2: float | None = None, tune_b2: bool = False) -> TuningSpace:
    """The search space of ``controller``: the derived one, overridden by a ranges file.

    Args:
        path: The ranges TOML (see the module docstring), or None for the defaults.
        controller: Controller short name.
        b2: The scenario's b2 [1/s] (the centre of b2's default range).
        tune_b2: Search b2 even if the file does not mention it.

    Raises:
        ParameterError: Unknown controller (given or in the file), unknown gain, a range
            with low >= high, a bad weight or value; the message names the file and key.
    """
    _gains_class(controller)
    data: dict[str, Any] = {}
    where = "tuning"
    if path is not None:
        where = str(path)
        try:
            data = tomllib.loads(read_text_file(path, "ranges file"))
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(f"invalid TOML in ranges file {path}: {exc}") from None
    unknown = sorted(set(data) - {"ranges", "weights"})
    if unknown:
        raise ParameterError(f"{where}: unknown table [{unknown[0]}]; valid: [ranges.<controller>]"
                             f", [weights]")
    tables = data.get("ranges", {})
    if not isinstance(tables, dict):
        raise ParameterError(f"{where}: [ranges] must hold one table per controller")
    for name, table in tables.items():
        controller_class(name, where=f"{where}: [ranges.{name}]: ")
        if not isinstance(table, dict):
            raise ParameterError(f"{where}: [ranges.{name}] must be a table of gains")
    weights_table = data.get("weights", {})
    if not isinstance(weights_table, dict):
        raise ParameterError(f"{where}: [weights] must be a table")
    weights = _checked_weights(weights_table, f"{where} [weights]")
    table = tables.get(controller, {})
    wants_b2 = tune_b2 or B2 in table
    if wants_b2 and b2 is None:
        b2 = 1.0
    ranges = default_ranges(controller, b2=b2 if wants_b2 else None)
    fields = {f.name for f in dataclasses.fields(CONTROLLERS[controller].Gains)}
    fixed: dict[str, float] = {}
    cls = CONTROLLERS[controller].Gains
    for gname, raw in table.items():
        if gname not in fields | {B2}:
            raise ParameterError(f"{where}: unknown gain '{gname}' for controller '{controller}' "
                                 f"in [ranges.{controller}]; valid: {', '.join(sorted(fields))}, "
                                 f"{B2}")
        value = _range_from(gname, raw, f"{where} [ranges.{controller}]")
        if isinstance(value, GainRange):
            ranges[gname] = value
        else:
            ranges.pop(gname, None)
            if gname == B2:
                raise ParameterError(f"{where} [ranges.{controller}].b2: give a range; the "
                                     f"scenario sets a fixed b2")
            fixed[gname] = value
    for gname in sorted((fields & set(ranges)) | set(fixed)):
        low, high = gain_limits(controller, gname)
        edges = (ranges[gname].low, ranges[gname].high) if gname in ranges else (fixed[gname],)
        for edge in edges:
            if (low is not None and not edge > low) or (high is not None and not edge < high):
                need = " < ".join(
                    [f"{low:g}"] * (low is not None) + [gname] + [f"{high:g}"] * (high is not None))
                raise ParameterError(f"{where} [ranges.{controller}].{gname}: {edge!r} is "
                                     f"outside what {cls.__name__} allows ({need})")
    if B2 in ranges and not ranges[B2].low > 0:
        raise ParameterError(f"{where} [ranges.{controller}].b2: b2 must be > 0, got low = "
                             f"{ranges[B2].low!r}")
    return TuningSpace(controller, ranges, fixed, weights)
