"""Terrain from a one-line spec, and back: ``rough:rms=0.03,length=0.3,seed=1``.

The text is ``KIND`` or ``KIND:KEY=VALUE,KEY=VALUE,...`` (spaces around the parts are
ignored), the form ``uwrctl info/view --terrain`` and the walking scenarios of issue 24 take:

=========  ==========================================================================
kind       keys (required first; [unit]; default)
=========  ==========================================================================
``flat``   ``height`` [m] (0), ``extent`` [m] (10)
``slope``  ``angle`` [deg] (required, 0 <= angle < 90), ``direction`` [deg] (0),
           ``height`` [m] (0), ``extent`` [m] (10)
``steps``  ``rise`` [m], ``run`` [m] (required), ``count`` (3), ``direction`` [deg] (0),
           ``start`` [m] (0), ``extent`` [m] (10), ``resolution`` [m] (run / 20)
``rough``  ``rms`` [m], ``length`` [m] (the correlation length; required), ``seed`` (0),
           ``extent`` [m] (10), ``resolution`` [m] (length / 4), ``height`` [m] (0)
=========  ==========================================================================

Angles are in **degrees** in the text (``slope:angle=5``) and radians in the classes of
:mod:`uwrctl_pin.effects.terrain`, which every kind builds with the same arguments
(``length`` is ``RoughSeabed``'s ``correlation_length``). ``extent`` is one number (a
square) or ``LXxLY`` (``extent=4x2``). ``count`` and ``seed`` are integers.

:func:`terrain_spec` writes a terrain back as the shortest such text (only the keys that
differ from their defaults, numbers with 15 significant digits), so that
``terrain_spec(parse_terrain(text))`` is ``text`` for a text in that form and
``parse_terrain(terrain_spec(t))`` has the heights of ``t``.

Every bad input is a :class:`~uwrctl_pin.exceptions.TerrainSpecError` naming the spec, the
kind or key and its value: an unknown kind or key (with the nearest name, by
:func:`difflib.get_close_matches`), a missing required key, a repeated key, a value that is
not a number, negative, zero where it must be positive, not finite, and a grid that would
need more nodes than :data:`uwrctl_pin.limits.MAX_TERRAIN_CELLS` (checked before anything
is built, by :func:`uwrctl_pin.limits.check_terrain_grid`, the check the classes make). The
classes' own rules are named the same way: a grid coarser than half its feature (``steps``:
``resolution <= run / 2``, ``rough``: ``resolution <= length / 2``) and heights beyond
+-:data:`uwrctl_pin.limits.MAX_TERRAIN_HEIGHT`.
"""

from __future__ import annotations

import difflib
import enum
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..exceptions import ParameterError, TerrainSpecError
from ..limits import MAX_NUMBER_TEXT, check_terrain_grid
from .terrain import FlatTerrain, RoughSeabed, SlopeTerrain, StepsTerrain, Terrain

__all__ = ["TERRAIN_KINDS", "parse_terrain", "terrain_spec"]


class _Kind(enum.StrEnum):
    """What a value must be: a float of a sign, an integer >= a bound, or an extent."""

    REAL = "real"          # any finite number
    NONNEGATIVE = "nonnegative"
    POSITIVE = "positive"
    DEGREES = "degrees"    # finite, converted to radians
    COUNT = "count"        # integer >= 1
    SEED = "seed"          # integer >= 0
    EXTENT = "extent"      # L or LXxLY, each > 0


@dataclass(frozen=True)
class _Key:
    name: str
    kind: _Kind
    required: bool = False
    argument: str = ""  # the class's argument name, default the key's


@dataclass(frozen=True)
class _TerrainKind:
    cls: type[Terrain]
    keys: tuple[_Key, ...]


_EXTENT = _Key("extent", _Kind.EXTENT)
_HEIGHT = _Key("height", _Kind.REAL)

#: The spec's kinds, their keys in the order :func:`terrain_spec` writes them.
_KINDS: dict[str, _TerrainKind] = {
    "flat": _TerrainKind(FlatTerrain, (_HEIGHT, _EXTENT)),
    "slope": _TerrainKind(SlopeTerrain, (_Key("angle", _Kind.DEGREES, True),
                                         _Key("direction", _Kind.DEGREES), _HEIGHT, _EXTENT)),
    "steps": _TerrainKind(StepsTerrain, (
        _Key("rise", _Kind.POSITIVE, True), _Key("run", _Kind.POSITIVE, True),
        _Key("count", _Kind.COUNT), _Key("direction", _Kind.DEGREES),
        _Key("start", _Kind.REAL), _EXTENT, _Key("resolution", _Kind.POSITIVE))),
    "rough": _TerrainKind(RoughSeabed, (
        _Key("rms", _Kind.NONNEGATIVE, True),
        _Key("length", _Kind.POSITIVE, True, argument="correlation_length"),
        _Key("seed", _Kind.SEED), _EXTENT, _Key("resolution", _Kind.POSITIVE), _HEIGHT)),
}

#: The kinds a spec may name.
TERRAIN_KINDS: tuple[str, ...] = tuple(_KINDS)

#: A terrain's own defaults, as the classes set them (for the shortest spec).
_DEFAULT_EXTENT = (10.0, 10.0)


def _suggest(word: str, choices: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.5)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _number(spec: str, key: str, text: str) -> float:
    if len(text) > MAX_NUMBER_TEXT:
        raise TerrainSpecError(f"terrain spec {spec!r}: {key}={text[:20]}... is longer than "
                               f"{MAX_NUMBER_TEXT} characters")
    try:
        value = float(text)
    except ValueError:
        raise TerrainSpecError(f"terrain spec {spec!r}: {key}={text!r} is not a number"
                               ) from None
    if not math.isfinite(value):
        raise TerrainSpecError(f"terrain spec {spec!r}: {key}={text} is not finite")
    return value


def _integer(spec: str, key: str, text: str, low: int) -> int:
    value = _number(spec, key, text)
    if value < 0:
        raise TerrainSpecError(f"terrain spec {spec!r}: {key}={text} is negative; it must be "
                               f"an integer >= {low}")
    if value != int(value) or value < low:
        raise TerrainSpecError(f"terrain spec {spec!r}: {key}={text} must be an integer "
                               f">= {low}")
    return int(text) if text.strip().lstrip("+").isdigit() else int(value)


def _value(spec: str, key: _Key, text: str) -> Any:
    """The class argument a key's text gives (degrees become radians)."""
    name = key.name
    if key.kind == _Kind.COUNT:
        return _integer(spec, name, text, 1)
    if key.kind == _Kind.SEED:
        return _integer(spec, name, text, 0)
    if key.kind == _Kind.EXTENT:
        parts = text.lower().split("x")
        if len(parts) not in (1, 2):
            raise TerrainSpecError(f"terrain spec {spec!r}: extent={text!r} must be L or LXxLY "
                                   f"[m]")
        sides = tuple(_positive(spec, name, part.strip()) for part in parts)
        return sides * 2 if len(sides) == 1 else sides
    value = _number(spec, name, text)
    if key.kind == _Kind.DEGREES:
        if name == "angle":
            if value < 0:
                raise TerrainSpecError(f"terrain spec {spec!r}: angle={text} is negative; a "
                                       f"slope angle is 0 <= angle < 90 [deg]")
            if value >= 90:
                raise TerrainSpecError(f"terrain spec {spec!r}: angle={text} must be below "
                                       f"90 [deg]")
        return math.radians(value)
    if key.kind == _Kind.NONNEGATIVE and value < 0:
        raise TerrainSpecError(f"terrain spec {spec!r}: {name}={text} is negative; it must be "
                               f">= 0")
    if key.kind == _Kind.POSITIVE:
        return _positive(spec, name, text)
    return value


def _positive(spec: str, name: str, text: str) -> float:
    value = _number(spec, name, text)
    if value < 0:
        raise TerrainSpecError(f"terrain spec {spec!r}: {name}={text} is negative; it must be "
                               f"> 0")
    if value == 0:
        raise TerrainSpecError(f"terrain spec {spec!r}: {name}={text} must be > 0")
    return value


def _check_grid(spec: str, kind: str, args: dict[str, Any], given: dict[str, str]) -> None:
    """Refuse a grid over the size limit before the terrain allocates it."""
    if kind not in ("steps", "rough"):
        return  # planes are 2 x 2 nodes
    extent = args.get("extent", _DEFAULT_EXTENT)
    if kind == "steps":
        resolution = args.get("resolution", args["run"] / 20.0)
        pad = 0.0
    else:
        length = args["correlation_length"]
        resolution = args.get("resolution", length / 4.0)
        pad = 4.0 * length
    try:
        check_terrain_grid(extent, resolution, pad)
    except ParameterError as exc:
        keys = ", ".join(f"{k}={given[k]}" for k in ("extent", "resolution", "length", "run")
                         if k in given)
        raise TerrainSpecError(f"terrain spec {spec!r}: {keys}: {exc}") from None


def parse_terrain(text: str) -> Terrain:
    """The terrain a one-line spec describes (see the module docstring for the grammar).

    Example: ``parse_terrain("slope:angle=5,direction=90")`` is
    ``SlopeTerrain(math.radians(5), math.radians(90))``.

    Raises:
        TerrainSpecError: An unknown kind or key, a missing or repeated key, a bad value, or
            a grid over the size limit; the message names it and its value.
    """
    if not isinstance(text, str):
        raise TerrainSpecError(f"a terrain spec is text such as 'flat' or "
                               f"'rough:rms=0.03,length=0.3', got {type(text).__name__}")
    spec = text.strip()
    kind_text, colon, rest = spec.partition(":")
    kind = kind_text.strip()
    if kind not in _KINDS:
        raise TerrainSpecError(f"unknown terrain kind {kind!r} in spec {text!r}"
                               f"{_suggest(kind, TERRAIN_KINDS)}; kinds: "
                               f"{', '.join(TERRAIN_KINDS)}")
    table = _KINDS[kind]
    keys = {key.name: key for key in table.keys}
    given: dict[str, str] = {}
    items = rest.split(",") if colon else []
    for item in items:
        name, equals, value = (part.strip() for part in item.partition("="))
        if not equals or not name or not value:
            raise TerrainSpecError(f"terrain spec {text!r}: {item.strip()!r} is not KEY=VALUE "
                                   f"(keys of {kind}: {', '.join(keys)})")
        if name not in keys:
            raise TerrainSpecError(f"terrain spec {text!r}: unknown key {name!r} (={value}) for "
                                   f"{kind}{_suggest(name, list(keys))}; keys: "
                                   f"{', '.join(keys)}")
        if name in given:
            raise TerrainSpecError(f"terrain spec {text!r}: key {name!r} is given twice "
                                   f"({given[name]} and {value})")
        given[name] = value
    missing = [key.name for key in table.keys if key.required and key.name not in given]
    if missing:
        raise TerrainSpecError(f"terrain spec {text!r}: {kind} needs {', '.join(missing)} "
                               f"(e.g. {_EXAMPLES[kind]})")
    args = {(keys[name].argument or name): _value(text, keys[name], value)
            for name, value in given.items()}
    _check_grid(text, kind, args, given)
    try:
        return table.cls(**args)
    except TerrainSpecError:
        raise
    except ParameterError as exc:  # a rule between keys (resolution vs length)
        raise TerrainSpecError(f"terrain spec {text!r}: {exc}") from None


_EXAMPLES = {"flat": "flat:height=0.1", "slope": "slope:angle=5,direction=0",
             "steps": "steps:rise=0.05,run=0.3,count=3",
             "rough": "rough:rms=0.03,length=0.3,seed=1"}


def _format(x: float) -> str:
    text = f"{x:.15g}"
    return "0" if text == "-0" else text


def _written(key: _Key, value: Any) -> str:
    if key.kind == _Kind.EXTENT:
        lx, ly = value
        return _format(lx) if lx == ly else f"{_format(lx)}x{_format(ly)}"
    if key.kind in (_Kind.COUNT, _Kind.SEED):
        return str(int(value))
    if key.kind == _Kind.DEGREES:
        return _format(math.degrees(value))
    return _format(value)


#: Each kind's attributes by key (the classes' attribute names) and defaults.
_ATTRIBUTES: dict[str, Callable[[Any], dict[str, tuple[Any, Any]]]] = {
    "flat": lambda t: {"height": (t.level, 0.0), "extent": (t.extent, _DEFAULT_EXTENT)},
    "slope": lambda t: {"angle": (t.angle, None), "direction": (t.direction, 0.0),
                        "height": (t.level, 0.0), "extent": (t.extent, _DEFAULT_EXTENT)},
    "steps": lambda t: {"rise": (t.rise, None), "run": (t.run, None), "count": (t.count, 3),
                        "direction": (t.direction, 0.0), "start": (t.start, 0.0),
                        "extent": (t.extent, _DEFAULT_EXTENT),
                        "resolution": (t.resolution, t.run / 20.0)},
    "rough": lambda t: {"rms": (t.rms, None), "length": (t.correlation_length, None),
                        "seed": (t.seed, 0), "extent": (t.extent, _DEFAULT_EXTENT),
                        "resolution": (t.resolution, t.correlation_length / 4.0),
                        "height": (t.level, 0.0)},
}


def terrain_spec(terrain: Terrain) -> str:
    """The shortest one-line spec of a terrain (the inverse of :func:`parse_terrain`).

    Required keys always, the others only where they differ from the default; angles in
    degrees; numbers with 15 significant digits.

    Raises:
        TerrainSpecError: The terrain is not one of the four kinds (a Heightfield-only
            subclass has no one-line form).
    """
    kind = next((name for name, table in _KINDS.items() if type(terrain) is table.cls), None)
    if kind is None:
        raise TerrainSpecError(f"a {type(terrain).__name__} has no one-line terrain spec; "
                               f"kinds: {', '.join(TERRAIN_KINDS)}")
    keys = {key.name: key for key in _KINDS[kind].keys}
    parts = []
    for name, (value, default) in _ATTRIBUTES[kind](terrain).items():
        written = _written(keys[name], value)
        if default is None or written != _written(keys[name], default):
            parts.append(f"{name}={written}")
    return kind + (":" + ",".join(parts) if parts else "")
