"""One-line terrain specs (effects/terrain_spec.py): each kind against the class built
directly, the round trip, and one named refusal per kind of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwrctl_pin.effects.terrain import FlatTerrain, RoughSeabed, SlopeTerrain, StepsTerrain
from uwrctl_pin.effects.terrain_spec import TERRAIN_KINDS, parse_terrain, terrain_spec
from uwrctl_pin.exceptions import ParameterError, TerrainSpecError

_RNG = np.random.default_rng(3)
_X, _Y = _RNG.uniform(-3.0, 3.0, 300), _RNG.uniform(-3.0, 3.0, 300)

DIRECT = [
    ("flat", FlatTerrain()),
    ("flat:height=0.1", FlatTerrain(height=0.1)),
    ("slope:angle=5,direction=0", SlopeTerrain(math.radians(5.0), 0.0)),
    ("slope:angle=12.5,direction=90,height=-0.2,extent=4x2",
     SlopeTerrain(math.radians(12.5), math.radians(90.0), height=-0.2, extent=(4.0, 2.0))),
    ("steps:rise=0.05,run=0.3,count=3", StepsTerrain(0.05, 0.3, count=3)),
    ("steps:rise=0.05,run=0.3,count=4,direction=30,start=-0.5,extent=3,resolution=0.01",
     StepsTerrain(0.05, 0.3, count=4, direction=math.radians(30.0), start=-0.5, extent=3.0,
                  resolution=0.01)),
    ("rough:rms=0.03,length=0.3,seed=1", RoughSeabed(0.03, 0.3, seed=1)),
    ("rough:rms=0.02,length=0.4,seed=7,extent=4x3,resolution=0.05,height=-1",
     RoughSeabed(0.02, 0.4, seed=7, extent=(4.0, 3.0), resolution=0.05, height=-1.0)),
]


@pytest.mark.parametrize("text, direct", DIRECT, ids=[t for t, _ in DIRECT])
def test_spec_builds_the_class_with_the_same_heights(text, direct):
    """The parsed terrain is the class built directly: same type, grid and heights."""
    terrain = parse_terrain(text)
    assert type(terrain) is type(direct)
    assert terrain.heightfield.shape == direct.heightfield.shape
    # exact: the parser converts degrees with math.radians, as DIRECT does; the same class
    np.testing.assert_array_equal(terrain.heightfield.heights, direct.heightfield.heights)
    np.testing.assert_array_equal(terrain.height(_X, _Y), direct.height(_X, _Y))
    assert terrain.describe() == direct.describe()


def test_slope_angle_is_in_degrees():
    """slope:angle=5 rises tan(5 deg) per metre along its direction (degrees in the text)."""
    terrain = parse_terrain("slope:angle=5,direction=90")
    assert float(terrain.height(0.0, 1.0)) == pytest.approx(math.tan(math.radians(5.0)), 1e-12)
    assert float(terrain.height(1.0, 0.0)) == pytest.approx(0.0, abs=1e-12)


CANONICAL = ["flat", "flat:height=0.1", "slope:angle=5", "slope:angle=30,direction=-45,extent=3",
             "steps:rise=0.05,run=0.3", "steps:rise=0.1,run=0.25,count=5,resolution=0.02",
             "rough:rms=0.03,length=0.3,seed=1",
             "rough:rms=0.03,length=0.3,seed=1,extent=4x2,resolution=0.05,height=0.2"]


@pytest.mark.parametrize("text", CANONICAL)
def test_round_trip_text(text):
    """terrain_spec(parse_terrain(text)) is the text, for a text in the shortest form."""
    assert terrain_spec(parse_terrain(text)) == text


@pytest.mark.parametrize("text, direct", DIRECT, ids=[t for t, _ in DIRECT])
def test_round_trip_terrain(text, direct):
    """parse_terrain(terrain_spec(t)) has the heights of t (defaults left out of the text)."""
    spec = terrain_spec(direct)
    again = parse_terrain(spec)
    np.testing.assert_allclose(again.heightfield.heights, direct.heightfield.heights,
                               rtol=1e-13, atol=1e-15)
    assert terrain_spec(again) == spec
    if text in ("flat", "steps:rise=0.05,run=0.3,count=3"):
        assert spec == text.replace(",count=3", "")  # the defaults are not written


def test_spec_of_another_terrain_is_refused():
    class Custom(FlatTerrain):
        pass

    with pytest.raises(TerrainSpecError, match="Custom has no one-line"):
        terrain_spec(Custom())


BAD = [
    ("rouhg:rms=0.03,length=0.3", ["unknown terrain kind 'rouhg'", "did you mean 'rough'"]),
    ("hills", ["unknown terrain kind 'hills'", "kinds: flat, slope, steps, rough"]),
    ("rough:rms=0.03,lenght=0.3", ["unknown key 'lenght'", "did you mean 'length'"]),
    ("slope:angel=5", ["unknown key 'angel'", "did you mean 'angle'"]),
    ("rough:rms=0.03", ["rough needs length"]),
    ("steps:run=0.3", ["steps needs rise"]),
    ("slope", ["slope needs angle"]),
    ("rough:rms=abc,length=0.3", ["rms='abc' is not a number"]),
    ("flat:height=1m", ["height='1m' is not a number"]),
    ("rough:rms=-0.01,length=0.3", ["rms=-0.01 is negative"]),
    ("steps:rise=0.05,run=-0.3", ["run=-0.3 is negative"]),
    ("flat:extent=-2", ["extent=-2 is negative"]),
    ("slope:angle=-5", ["angle=-5 is negative"]),
    ("rough:rms=0.03,length=0.3,seed=-1", ["seed=-1 is negative"]),
    ("steps:rise=0,run=0.3", ["rise=0 must be > 0"]),
    ("rough:rms=nan,length=0.3", ["rms=nan is not finite"]),
    ("slope:angle=inf", ["angle=inf is not finite"]),
    ("flat:height=-inf", ["height=-inf is not finite"]),
    ("steps:rise=0.05,run=0.3,count=2.5", ["count=2.5 must be an integer >= 1"]),
    ("steps:rise=0.05,run=0.3,count=0", ["count=0 must be an integer >= 1"]),
    ("slope:angle=90", ["angle=90 must be below 90"]),
    ("flat:height=1,height=2", ["key 'height' is given twice"]),
    ("flat:height", ["'height' is not KEY=VALUE"]),
    ("rough:rms=0.01,length=0.3,resolution=0.2", ["resolution=0.2", "coarser than half"]),
    ("rough:rms=0.01,length=0.2,extent=100",
     ["extent=100", "length=0.2", "more than the limit"]),
    ("steps:rise=0.05,run=0.3,extent=50,resolution=0.01",
     ["extent=50", "resolution=0.01", "more than the limit"]),
]


@pytest.mark.parametrize("text, fragments", BAD, ids=[t for t, _ in BAD])
def test_bad_spec_is_a_named_error(text, fragments):
    """Every bad input: TerrainSpecError (a ParameterError) naming the spec, key and value."""
    with pytest.raises(TerrainSpecError) as info:
        parse_terrain(text)
    message = str(info.value)
    assert isinstance(info.value, ParameterError)
    assert repr(text) in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_grid_limit_is_checked_before_building(monkeypatch):
    """A grid over the limit is refused before the terrain class is called at all."""
    calls = []

    def init(self, *args, **kwargs):
        calls.append(kwargs)
        raise AssertionError("built")

    monkeypatch.setattr(RoughSeabed, "__init__", init)
    with pytest.raises(TerrainSpecError, match="more than the limit"):
        parse_terrain("rough:rms=0.01,length=0.05,extent=200")
    assert calls == []
    with pytest.raises(AssertionError, match="built"):  # the patch is what parse calls
        parse_terrain("rough:rms=0.01,length=0.3")
    assert calls == [{"rms": 0.01, "correlation_length": 0.3}]


def test_not_text_is_refused():
    with pytest.raises(TerrainSpecError, match="got float"):
        parse_terrain(0.1)  # type: ignore[arg-type]


def test_kinds_are_listed():
    assert TERRAIN_KINDS == ("flat", "slope", "steps", "rough")
