"""Properties over hostile input: a result or one named error, with bounded work.

Hypothesis replaces values of a valid scenario mapping (what ``tomllib`` gives: numbers of
any size, inf and NaN, arithmetic strings up to exponent towers, strings, booleans, lists,
tables) and attributes of the paper's URDF (limits, axes, origins, masses, inertias, joint
types, link names). Every example must give a Scenario whose run returns a result, or a
Leg whose terms are finite, or raise one :class:`uwrctl_pin.UwrctlError` with a one-line
message; never another exception, a NaN or a hang.

The work is bounded by running at most 20 control ticks of a scenario; an alarm of
``HANG`` seconds per example only detects a hang (no test asserts a duration).
Deterministic: ``derandomize=True``, no example database.
"""

from __future__ import annotations

import contextlib
import copy
import signal
import tomllib
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from lxml import etree

import uwrctl_pin as u
from uwrctl_pin.scenario.spec import parse_scenario, run_scenario

HANG = 120  # s per example: hang detection only
PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=80,
                    suppress_health_check=[HealthCheck.too_slow])

BASE = tomllib.loads(
    (Path(u.__file__).parent / "scenario" / "bundled" / "paper-4.1.toml").read_text("utf-8"))

#: Where a value may be replaced (and a few keys that do not exist).
KEYS = [
    ("name",), ("leg", "source"), ("leg", "joints"), ("leg", "package_dirs"),
    ("leg", "gravity"), ("initial", "q"), ("initial", "v"), ("reference", "amplitude"),
    ("reference", "frequency"), ("reference", "phase"), ("reference", "offset"),
    ("reference", "type"), ("performance", "b1"), ("performance", "b2"), ("performance", "b3"),
    ("faults", 0, "onset"), ("faults", 0, "effectiveness"), ("faults", 0, "bias"),
    ("faults", 0, "joints"), ("faults", 0, "recovery"), ("faults", 0, "ramp"), ("faults",),
    ("disturbance", "fraction"), ("disturbance", "type"), ("controller", "name"),
    ("controller", "switching"), ("controller", "boundary_width"),
    ("controller", "gains", "nonsingular", "kappa"), ("controller", "gains", "nonsingular", "mu"),
    ("simulation", "duration"), ("simulation", "dt"), ("simulation", "substeps"),
    ("simulation", "saturate"), ("metrics", "window_start"), ("metrics", "window_end"),
    ("simulation", "speed"), ("leg", "colour"),
]

_atoms = st.sampled_from(["pi", "2", "9", "0", "1e308", "0.5", "10.0", "-1"])


@st.composite
def _arithmetic(draw) -> str:
    """Arithmetic strings: sums, products, quotients and power towers of numbers and pi."""
    terms = draw(st.lists(_atoms, min_size=1, max_size=6))
    ops = draw(st.lists(st.sampled_from(["+", "-", "*", "/", "**"]), min_size=len(terms) - 1,
                        max_size=len(terms) - 1))
    text = terms[0]
    for op, term in zip(ops, terms[1:], strict=True):
        text += op + term
    return draw(st.sampled_from([text, f"({text})", f"-{text}", f"{text}**{text}"]))


_scalars = st.one_of(
    st.integers(min_value=-(10**400), max_value=10**400),
    st.integers(min_value=-5, max_value=50),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    _arithmetic(),
    st.text(max_size=12),
    st.booleans(),
)
VALUES = st.one_of(_scalars, st.lists(_scalars, max_size=4),
                   st.dictionaries(st.text(max_size=5), _scalars, max_size=2))


def _set(data: dict, path: tuple, value) -> None:
    target = data
    for key in path[:-1]:
        target = target[key] if isinstance(key, int) else target.setdefault(key, {})
    target[path[-1]] = value


@contextlib.contextmanager
def _hang_detector():
    def hang(signum, frame):
        raise AssertionError(f"no answer within {HANG} s: a hang")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(HANG)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _named(exc: u.UwrctlError) -> None:
    event(f"refused: {type(exc).__name__}")
    message = str(exc)
    assert message and "\n" not in message, repr(message)


@PROPERTY
@given(changes=st.lists(st.tuples(st.sampled_from(KEYS), VALUES), min_size=1, max_size=3))
def test_scenario_values_give_a_result_or_one_named_error(changes):
    data = copy.deepcopy(BASE)
    for path, value in changes:
        _set(data, path, value)
    with _hang_detector():
        try:
            scenario = parse_scenario(data)
            dt = scenario.settings.dt
            result = run_scenario(scenario, duration=min(scenario.settings.duration, 20 * dt))
        except u.UwrctlError as exc:
            _named(exc)
            return
    event("ran")
    assert 1 <= len(result.t) <= 21
    assert np.all(np.isfinite(result.tau[: result.metrics["steps"]]))
    assert isinstance(result.metrics["completed"], bool)


PAPER_URDF = Path(u.legs.bundled_urdf("uwr_leg_2link")).read_text(encoding="utf-8")
#: (XPath of the element, attribute) whose value is replaced.
URDF_ATTRIBUTES = [
    ("joint[@name='J1']/limit", "lower"), ("joint[@name='J1']/limit", "upper"),
    ("joint[@name='J2']/limit", "effort"), ("joint[@name='J2']/limit", "velocity"),
    ("joint[@name='J1']/axis", "xyz"), ("joint[@name='J2']/origin", "xyz"),
    ("joint[@name='J2']/origin", "rpy"), ("link[@name='link1']/inertial/mass", "value"),
    ("link[@name='link2']/inertial/inertia", "ixx"),
    ("link[@name='link2']/inertial/inertia", "ixy"),
    ("link[@name='link1']/inertial/origin", "xyz"), ("joint[@name='J2']", "type"),
    ("joint[@name='J2']/parent", "link"), ("joint[@name='J1']/child", "link"),
    ("joint[@name='J2']", "name"), ("link[@name='link2']", "name"),
]
_number_text = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e309", "-0", "1e-300", "", " ", "x", "0x10"]),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
)
ATTRIBUTE_VALUES = st.one_of(
    _number_text,
    st.lists(_number_text, min_size=1, max_size=4).map(" ".join),
    st.sampled_from(["revolute", "continuous", "prismatic", "fixed", "floating", "planar",
                     "spherical", "body", "link1", "link2", "J1", "nowhere"]),
    st.text(max_size=8),
)


@PROPERTY
@given(changes=st.lists(st.tuples(st.sampled_from(URDF_ATTRIBUTES), ATTRIBUTE_VALUES),
                        min_size=1, max_size=3))
def test_urdf_attributes_give_a_leg_or_one_named_error(changes):
    root = etree.fromstring(PAPER_URDF.encode("utf-8"))
    for (path, attribute), value in changes:
        element = root.find(path)
        if element is not None:
            element.set(attribute, "".join(ch for ch in value if ch.isprintable()))
    xml = etree.tostring(root, encoding="unicode")
    with _hang_detector():
        try:
            leg = u.load_leg(xml)
        except u.UwrctlError as exc:
            _named(exc)
            return
        event("loaded")
        leg.summary()
        q = np.clip(np.zeros(leg.p), leg.lower, leg.upper)
        M = leg.mass_matrix(q)
        g = leg.gravity_torque(q)
    assert np.all(np.isfinite(M)) and np.all(np.isfinite(g))
    assert np.all(np.linalg.eigvalsh(M) > 0)
