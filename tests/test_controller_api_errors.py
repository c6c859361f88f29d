"""Bad arguments to the controllers' Python API: always a UwrctlError naming the culprit.

Issue 12: ``switching=["tanh"]`` gave a TypeError, ``Controller(None)`` an AttributeError,
a performance function of the wrong shape a numpy broadcasting error, and
``update("0.5", ...)`` was silently read as t = 0.5. Every case here is checked on every
controller of ``uwrctl_pin.control.CONTROLLERS``; the property test at the end throws
random junk at every constructor option and asks for "a working controller or one
UwrctlError".
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uwrctl_pin.control import CONTROLLERS, make_controller
from uwrctl_pin.control.fuzzy import IT2FNN
from uwrctl_pin.control.performance import (
    ConstantPerformance,
    ExponentialPerformance,
    PerformanceFunction,
)
from uwrctl_pin.exceptions import InputError, NonFiniteError, ParameterError, UwrctlError

NAMES = sorted(CONTROLLERS)
P = 2  # the paper's leg
DT = 1e-3


def _expect(error: type[UwrctlError], argument: str, build) -> UwrctlError:
    """Call ``build``; it must raise ``error`` (a UwrctlError) whose message names ``argument``."""
    assert issubclass(error, UwrctlError)
    with pytest.raises(error) as info:
        build()
    assert argument in str(info.value), str(info.value)
    return info.value


def _zero_state():
    return np.zeros(P), np.zeros(P), np.zeros(P), np.zeros(P)


def _started(name, leg, **kwargs):
    controller = CONTROLLERS[name](leg, **kwargs)
    controller.reset(0.0, *_zero_state())
    return controller


def _tick(controller, t=0.0, dt=DT, **kwargs):
    z = np.zeros(P)
    return controller.update(t, z, z, z, z, z, dt, **kwargs)


# ------------------------------------------------------------------ constructor options
OPTION_CASES = [
    ("switching", ["tanh"]),
    ("switching", {"tanh": 1}),
    ("switching", ("sign",)),
    ("switching", 5),
    ("switching", "TANH"),
    ("boundary_width", "x"),
    ("boundary_width", [0.05]),
    ("boundary_width", True),
    ("boundary_width", 10**400),
    ("boundary_width", -0.1),
    ("anti_windup", 5),
    ("anti_windup", ["freeze"]),
    ("anti_windup", None),
    ("zeta_rate", None),
    ("zeta_rate", ["secant"]),
    ("zeta_rate", {}),
    ("zeta_epsilon", "x"),
    ("zeta_epsilon", 10**400),
    ("fuzzy", "paper"),
    ("fuzzy", IT2FNN),
    ("fuzzy", IT2FNN.paper(P + 1)),
    ("gains", {"kappa": 1.0}),
    ("gains", "paper"),
    ("performance", "exponential"),
    ("performance", ExponentialPerformance),
    ("performance", 0.1),
    ("not_an_option", 1.0),
]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(("option", "value"), OPTION_CASES,
                         ids=[f"{o}={v!r:.20}" for o, v in OPTION_CASES])
def test_bad_option_is_a_parameter_error_naming_it(paper_leg, name, option, value):
    """Every ill-typed option: ParameterError naming the option (never TypeError & co.).

    An option a controller does not take (``fuzzy`` for a baseline, ``zeta_rate`` for
    all but the integral law) is named as unknown.
    """
    _expect(ParameterError, option, lambda: CONTROLLERS[name](paper_leg, **{option: value}))


@pytest.mark.parametrize("name", NAMES)
def test_performance_with_evaluate_into_but_no_base_class_is_refused(paper_leg, name):
    """A duck-typed envelope is refused at construction: it lacks kernel_form and checks."""

    class Duck:
        def evaluate_into(self, t, a, da):
            a[:], da[:] = 1.0, 0.0

    _expect(ParameterError, "performance", lambda: CONTROLLERS[name](paper_leg,
                                                                     performance=Duck()))


@pytest.mark.parametrize("name", NAMES)
def test_gains_of_another_controller_are_refused(paper_leg, name):
    """gains= of another controller's Gains class: ParameterError naming both classes."""
    own = CONTROLLERS[name].Gains
    other = next(cls.Gains for cls in CONTROLLERS.values() if not issubclass(cls.Gains, own))
    error = _expect(ParameterError, "gains", lambda: CONTROLLERS[name](paper_leg,
                                                                       gains=other()))
    assert own.__name__ in str(error) and other.__name__ in str(error)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("leg", [None, "paper", 5, object(), ExponentialPerformance()],
                         ids=["None", "str", "int", "object", "performance"])
def test_leg_that_is_not_a_leg(name, leg):
    """Controller(None) and friends: ParameterError naming the leg and the class."""
    error = _expect(ParameterError, "leg", lambda: CONTROLLERS[name](leg))
    assert CONTROLLERS[name].__name__ in str(error)


def test_computed_torque_per_joint_gains_named(paper_leg):
    """ComputedTorquePD's per-joint gains: junk or a wrong length names the argument."""
    ctpd = CONTROLLERS["ctpd"]
    _expect(InputError, "kp_per_joint", lambda: ctpd(paper_leg, kp_per_joint="x"))
    _expect(InputError, "kd_per_joint", lambda: ctpd(paper_leg, kd_per_joint=[1.0, 2.0, 3.0]))
    _expect(ParameterError, "kp_per_joint", lambda: ctpd(paper_leg, kp_per_joint=[1.0, -1.0]))


@pytest.mark.parametrize("name", [["asmc"], None, 5, "ASMC"])
def test_make_controller_with_a_name_that_is_not_one(paper_leg, name):
    """make_controller by an unhashable or unknown name: ParameterError listing the names."""
    error = _expect(ParameterError, "controller", lambda: make_controller(name, paper_leg))
    assert all(known in str(error) for known in CONTROLLERS)


@pytest.mark.parametrize("name", NAMES)
def test_warmup_with_junk_state_is_named(paper_leg, name):
    """warmup (public) checks its state like reset: InputError/ShapeError naming it."""
    controller = CONTROLLERS[name](paper_leg)
    _expect(InputError, "q0", lambda: controller.warmup(0.0, q0="x"))
    _expect(InputError, "v_d0", lambda: controller.warmup(0.0, v_d0=np.zeros(P + 1)))
    _expect(InputError, "t0", lambda: controller.warmup("0"))


# ------------------------------------------------------------------ performance functions
class _Shaped(PerformanceFunction):
    """a(t) = 0.5, da/dt = 0 on ``size`` joints."""

    def __init__(self, size):
        self.size = size

    def evaluate(self, t, p):
        return np.full(self.size, 0.5), np.zeros(self.size)


class _Returns(PerformanceFunction):
    """evaluate returns whatever it was given."""

    def __init__(self, result):
        self.result = result

    def evaluate(self, t, p):
        return self.result


class _NonPositive(PerformanceFunction):
    """a(t) = value on every joint (NaN, 0 or negative)."""

    def __init__(self, value):
        self.value = value

    def evaluate(self, t, p):
        return np.full(p, self.value), np.zeros(p)


class _WritesNothing(PerformanceFunction):
    """An evaluate_into that rebinds its arguments instead of writing into them."""

    def evaluate(self, t, p):
        return np.ones(p), np.zeros(p)

    def evaluate_into(self, t, a, da):
        a = np.ones(3)  # noqa: F841 - the bug under test: nothing reaches the caller's array


class _WritesWrongShape(PerformanceFunction):
    """An evaluate_into that writes an array of 3 entries into the p = 2 row."""

    def evaluate(self, t, p):
        return np.ones(p), np.zeros(p)

    def evaluate_into(self, t, a, da):
        a[:] = np.ones(3)


class _RaisesKeyError(PerformanceFunction):
    def evaluate(self, t, p):
        raise KeyError("b1")


class _BadAfter(PerformanceFunction):
    """A valid envelope (a = 2) until t = 0.5 s, then a(t) = value."""

    def __init__(self, value):
        self.value = value

    def evaluate(self, t, p):
        return np.full(p, 2.0 if t < 0.5 else self.value), np.zeros(p)


BAD_AT_RESET = {
    "shape (3,)": _Shaped(3),
    "shape (1,)": _Shaped(1),
    "shape (2, 2)": _Shaped((2, 2)),
    "returns None": _Returns(None),
    "returns one array": _Returns(np.ones(P)),
    "returns strings": _Returns(("x", "y")),
    "returns complex": _Returns((np.ones(P) + 1j, np.zeros(P))),
    "a NaN": _NonPositive(math.nan),
    "a zero": _NonPositive(0.0),
    "a negative": _NonPositive(-1.0),
    "writes nothing": _WritesNothing(),
    "writes shape (3,)": _WritesWrongShape(),
    "raises KeyError": _RaisesKeyError(),
    "constant of 3 widths": ConstantPerformance([0.1, 0.2, 0.3]),
}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("case", list(BAD_AT_RESET))
def test_bad_performance_function_at_reset(paper_leg, name, case):
    """A user's envelope of the wrong shape, NaN, <= 0 or failing: ParameterError at reset.

    A scalar or a (1,) array would broadcast silently over the p joints; a numpy error or
    a KeyError would not name the performance function.
    """
    controller = CONTROLLERS[name](paper_leg, performance=BAD_AT_RESET[case])
    _expect(ParameterError, "performance", lambda: controller.reset(0.0, *_zero_state()))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("value", [math.nan, 0.0, -1.0])
def test_performance_going_bad_during_a_run(paper_leg, name, value):
    """a(t) turning NaN or <= 0 mid-run: ParameterError at the first update (the PPT laws,
    which use a(t) every tick) or when the diagnostics are read (the others, which only
    monitor it); never a NaN bound."""
    controller = _started(name, paper_leg, performance=_BadAfter(value))
    _tick(controller, t=0.4)
    assert np.all(controller.diagnostics["bound"] == 2.0)
    if CONTROLLERS[name].enforces_bound:
        _expect(ParameterError, "performance", lambda: _tick(controller, t=0.6))
    else:
        _tick(controller, t=0.6)
        _expect(ParameterError, "performance", lambda: controller.diagnostics)


@pytest.mark.parametrize("name", NAMES)
def test_scalar_envelope_is_the_same_on_every_joint(paper_leg, name):
    """evaluate returning scalars is accepted: a(t) is that value on all p joints."""
    controller = _started(name, paper_leg, performance=_Returns((0.7, -0.1)))
    _tick(controller)
    np.testing.assert_array_equal(controller.diagnostics["bound"], [0.7, 0.7])


@pytest.mark.parametrize("kernel_form", [
    {"b1": [1.0, 1.0]},
    {"b1": [1.0, 1.0], "b2": [1.0, 1.0], "b3": [0.0, 0.01]},
    {"b1": [1.0], "b2": [1.0], "b3": [0.01]},
    "compiled",
])
@pytest.mark.parametrize("name", ["nonsingular", "integral"])
def test_bad_kernel_form_is_named(paper_leg, name, kernel_form):
    """A subclass whose kernel_form (the compiled-envelope hook) gives junk: ParameterError."""

    class BadForm(ExponentialPerformance):
        def kernel_form(self, p):
            return kernel_form

    _expect(ParameterError, "kernel_form",
            lambda: CONTROLLERS[name](paper_leg, performance=BadForm()))


# ------------------------------------------------------------------ update's arguments
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("out", [np.zeros(3), np.zeros(P, dtype=np.float32),
                                 np.zeros(P, dtype=int), np.zeros((P, 1)), [0.0, 0.0], "x"],
                         ids=["shape3", "float32", "int", "column", "list", "str"])
def test_bad_out_is_refused_before_the_tick(paper_leg, name, out):
    """update(out=...) of the wrong shape or dtype: ParameterError naming out, its dtype
    or type, and nothing advanced (the tick count and the states are as before)."""
    controller = _started(name, paper_leg)
    _tick(controller)
    before = controller.state
    error = _expect(ParameterError, "out", lambda: _tick(controller, t=DT, out=out))
    given = out.dtype.name if isinstance(out, np.ndarray) else type(out).__name__
    assert given in str(error)
    assert controller.ticks == 1
    for key, value in before.items():
        np.testing.assert_array_equal(controller.state[key], value)


@pytest.mark.parametrize("name", NAMES)
def test_read_only_out_is_named(paper_leg, name):
    controller = _started(name, paper_leg)
    out = np.zeros(P)
    out.flags.writeable = False
    error = _expect(ParameterError, "out", lambda: _tick(controller, out=out))
    assert "read-only" in str(error)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dt", [np.float32(0.01), np.int64(1), 1, np.float16(0.5)],
                         ids=["float32", "int64", "int", "float16"])
def test_numpy_and_integer_time_step_is_a_number(paper_leg, name, dt):
    """dt as a numpy float32 or an int: the same tick as with float(dt)."""
    q = np.array([0.05, -0.02])
    torques, states = [], []
    for step in (dt, float(dt)):
        controller = CONTROLLERS[name](paper_leg)
        controller.reset(0.0, q, np.zeros(P), np.zeros(P), np.zeros(P))
        z = np.zeros(P)
        torques.append(controller.update(0.0, q, z, z, z, z, step))
        controller.update(float(step), q, z, z, z, z, step)
        states.append(controller.state)
    np.testing.assert_array_equal(torques[0], torques[1])
    for key in states[0]:
        np.testing.assert_array_equal(states[0][key], states[1][key])


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("t", ["0.5", "x", None, True, np.array(0.5), np.zeros(P), [0.5]],
                         ids=["numeric-str", "str", "None", "bool", "0d-array", "array", "list"])
def test_time_that_is_not_a_number(paper_leg, name, t):
    """t as a string (even "0.5"), None, a bool or an array: InputError naming t, in update
    and (as t0) in reset; nothing advanced."""
    controller = _started(name, paper_leg)
    _expect(InputError, "t (the time", lambda: _tick(controller, t=t))
    assert controller.ticks == 0
    _expect(InputError, "t0", lambda: controller.reset(t, *_zero_state()))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dt", ["0.001", None, True, np.array([DT, DT]), 10**400],
                         ids=["str", "None", "bool", "array", "huge-int"])
def test_time_step_that_is_not_a_number(paper_leg, name, dt):
    """dt as a string, None, a bool, an array or an int beyond float: ParameterError naming dt."""
    controller = _started(name, paper_leg)
    _expect(ParameterError, "dt", lambda: _tick(controller, dt=dt))
    assert controller.ticks == 0


@pytest.mark.parametrize("name", NAMES)
def test_numpy_time_is_a_number(paper_leg, name):
    """t as np.float32, np.int64 or int: accepted as that time (the tick count advances)."""
    controller = _started(name, paper_leg)
    for t in (np.float32(0.001), np.int64(0), 0):
        _tick(controller, t=t)
    assert controller.ticks == 3
    _expect(NonFiniteError, "time", lambda: _tick(controller, t=np.float32("nan")))


# ------------------------------------------------------------------ property: junk options
_JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.complex_numbers(max_magnitude=10.0),
    st.text(max_size=6),
    st.sampled_from(["sign", "tanh", "sat", "none", "freeze", "secant", "smoothed", "paper"]),
    st.lists(st.one_of(st.floats(-5, 5), st.text(max_size=3)), max_size=4),
    st.dictionaries(st.text(max_size=3), st.floats(-5, 5), max_size=2),
    st.builds(np.full, st.sampled_from([(), (1,), (P,), (P + 1,), (P, P)]),
              st.floats(allow_nan=True, allow_infinity=True)),
    st.sampled_from([object(), ExponentialPerformance, IT2FNN, PerformanceFunction]),
)


class _Build:
    """A constructor call drawn by hypothesis and made inside the test (it may raise)."""

    def __init__(self, function, *args):
        self.function, self.args = function, args

    def __call__(self):
        return self.function(*self.args)

    def __repr__(self):
        return f"{getattr(self.function, '__qualname__', self.function)}{self.args!r:.200}"


def _built(function, *strategies):
    return st.builds(_Build, st.just(function), *strategies)


_PERFORMANCE = st.one_of(
    _JUNK,
    _built(ExponentialPerformance, _JUNK, _JUNK, _JUNK),
    _built(ConstantPerformance, _JUNK),
    _built(_Returns, _JUNK),
    _built(_Returns, st.tuples(_JUNK, _JUNK)),
)
_FUZZY = st.one_of(
    _JUNK,
    _built(IT2FNN.paper, st.integers(1, 3)),
    _built(IT2FNN, _JUNK, _JUNK, _JUNK),
)
def _valid_or_junk(valid, junk=_JUNK):
    """A valid value three times in four (so that controllers do get built), else junk.

    (Not ``st.one_of``: it flattens the junk's many branches and junk would dominate.)
    """
    return st.integers(0, 3).flatmap(lambda i: junk if i == 0 else valid)


_COMMON = {
    "switching": _valid_or_junk(st.sampled_from(["sign", "tanh", "sat"])),
    "boundary_width": _valid_or_junk(st.floats(1e-6, 10.0)),
    "anti_windup": _valid_or_junk(st.sampled_from(["none", "freeze"])),
    "performance": _valid_or_junk(st.one_of(
        _built(ExponentialPerformance, st.floats(0.0, 5.0), st.floats(0.1, 5.0),
               st.floats(1e-3, 1.0)),
        _built(ConstantPerformance, st.floats(0.5, 5.0)),
    ), _PERFORMANCE),
}
#: The options only some controllers take (the others must name them as unknown).
_SPECIFIC = {
    "fuzzy": ("nonsingular", "integral"),
    "zeta_rate": ("integral",),
    "zeta_epsilon": ("integral",),
    "kp_per_joint": ("ctpd",),
    "kd_per_joint": ("ctpd",),
}
_SPECIFIC_VALID = {
    "fuzzy": _valid_or_junk(_built(IT2FNN.paper, st.just(P)), _FUZZY),
    "zeta_rate": _valid_or_junk(st.sampled_from(["secant", "smoothed"])),
    "zeta_epsilon": _valid_or_junk(st.floats(1e-8, 1.0)),
    "kp_per_joint": _valid_or_junk(st.lists(st.floats(0.1, 500.0), min_size=P, max_size=P)),
    "kd_per_joint": _valid_or_junk(st.lists(st.floats(0.1, 50.0), min_size=P, max_size=P)),
}


def _options(name: str):
    """Constructor keywords for controller ``name``: its options and gains, valid or junk,
    and now and then an option or a gain it does not take."""
    own = {key: strategy for key, strategy in _SPECIFIC_VALID.items() if name in _SPECIFIC[key]}
    foreign = {key: _JUNK for key in _SPECIFIC if name not in _SPECIFIC[key]}
    own_gains = CONTROLLERS[name].Gains
    gains = sorted(f.name for f in dataclasses.fields(own_gains))
    gain_set = _valid_or_junk(st.just(own_gains()), st.one_of(
        _JUNK, st.sampled_from([cls.Gains() for cls in CONTROLLERS.values()])))
    options = st.fixed_dictionaries({}, optional={**_COMMON, **own, "gains": gain_set})
    overrides = st.dictionaries(st.sampled_from(gains), _valid_or_junk(st.floats(0.05, 2.0)),
                                max_size=2)
    stray = _valid_or_junk(st.just({}), st.dictionaries(
        st.sampled_from(sorted(foreign) + ["kapa"]), _JUNK, min_size=1, max_size=1))
    return st.tuples(options, overrides, stray).map(lambda parts: {**parts[2], **parts[1],
                                                                   **parts[0]})


@pytest.mark.parametrize("name", NAMES)
@settings(derandomize=True, max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_junk_options_give_a_controller_or_one_named_error(paper_leg_session, name, data):
    """Any mix of valid and junk options: a controller whose reset and first update give a
    finite torque and a positive finite bound, or a single UwrctlError; never TypeError,
    AttributeError, ValueError, ..."""
    options = data.draw(_options(name), label="options")
    try:
        options = {key: value() if isinstance(value, _Build) else value
                   for key, value in options.items()}
        controller = CONTROLLERS[name](paper_leg_session, **options)
        controller.reset(0.0, *_zero_state())
        torque = _tick(controller)
        diagnostics = controller.diagnostics
    except UwrctlError:
        return
    assert torque.shape == (P,) and np.all(np.isfinite(torque))
    assert np.all(np.isfinite(diagnostics["bound"])) and np.all(diagnostics["bound"] > 0)
