"""Tests of uwrctl_pin.sim.metrics on synthetic signals whose indexes are known in closed form."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from uwrctl_pin.exceptions import InputError, NonFiniteError, ParameterError, ShapeError
from uwrctl_pin.sim.metrics import (
    SteadyStateWindow,
    arrival_time,
    chattering_index,
    compute_metrics,
    iae,
    max_abs_torque,
    metrics_of,
    min_bound_margin,
    reference_error,
    rms_error,
    rough_error,
    settled_arrival_time,
    settling_start,
    torque_energy,
    torque_rate,
)
from uwrctl_pin.sim.result import Event, SimulationResult

DT = 0.01


def times(n: int, t0: float = 0.0) -> np.ndarray:
    """Sample times t0 + k/100 (k/100 is the double nearest to k * 0.01)."""
    return t0 + np.arange(n) / 100.0


# --------------------------------------------------------------------------- window


def test_window_describe_bounded():
    """A bounded window's definition names [start, end) and the rule for T0."""
    window = SteadyStateWindow(5.0, 10.0)
    text = window.describe()
    assert text.startswith("E2 = max E over t in [5, 10) s; ")
    assert ("T0 = earliest sample time after which E stays <= max E from t_s on until the "
            "window's end (10 s), t_s = where E stops decreasing at or after 5 s") in text
    assert "T0_window: the same with E2 as the band" in text
    assert "||e||_1" in text


def test_window_describe_open_end():
    """An open window's definition says it runs to the end of the run."""
    text = SteadyStateWindow(3.5).describe()
    assert "t >= 3.5 s" in text
    assert "until the end of the run" in text


def test_window_to_dict_is_json():
    """to_dict gives plain floats (or None) that JSON accepts."""
    assert SteadyStateWindow(5, 10).to_dict() == {"start": 5.0, "end": 10.0}
    assert SteadyStateWindow(2).to_dict() == {"start": 2.0, "end": None}
    json.dumps(SteadyStateWindow(2).to_dict())


def test_window_is_frozen():
    """A window cannot be changed after construction."""
    window = SteadyStateWindow(1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        window.start = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("start", "end", "named"),
    [(-1.0, None, "-1.0"), (-0.5, 3.0, "-0.5"), (float("nan"), None, "nan"),
     (5.0, 5.0, "5.0"), (5.0, 4.0, "4.0"), (0.0, float("inf"), "inf"), ("x", None, "'x'")],
)
def test_window_validation_names_the_value(start, end, named):
    """Invalid start/end raise ParameterError naming the offending value."""
    with pytest.raises(ParameterError, match=named):
        SteadyStateWindow(start, end)


def test_window_is_half_open():
    """A sample at the start is inside the window, one at the end is not."""
    t = times(2001)  # 0 .. 20 s
    E = np.full(t.shape, 0.01)
    E[500] = 0.5  # exactly at start = 5 s: inside
    assert rough_error(t, E, SteadyStateWindow(5.0, 10.0)) == 0.5
    E = np.full(t.shape, 0.01)
    E[1000] = 0.5  # exactly at end = 10 s: outside
    assert rough_error(t, E, SteadyStateWindow(5.0, 10.0)) == 0.01
    assert rough_error(t, E, SteadyStateWindow(5.0)) == 0.5


def test_empty_window_raises():
    """A window holding no samples is an error, not a NaN."""
    t = times(1001)  # 0 .. 10 s
    E = np.ones(t.shape)
    with pytest.raises(ParameterError, match="no samples"):
        rough_error(t, E, SteadyStateWindow(12.0))
    with pytest.raises(ParameterError, match="no samples"):
        rough_error(t, E, SteadyStateWindow(5.001, 5.009))
    with pytest.raises(ParameterError, match="no samples"):
        arrival_time(t, E, 1.0, SteadyStateWindow(12.0))


def test_window_must_be_a_window():
    """A bare tuple is refused as a window."""
    t = times(10)
    with pytest.raises(ParameterError, match="SteadyStateWindow"):
        rough_error(t, np.ones(10), (0.0, 1.0))


# --------------------------------------------------------------------------- E and E1


def test_reference_error_is_one_norm():
    """E is the 1-norm of each sample's error vector."""
    e = np.array([[1.0, -2.0, 0.0], [0.5, 0.5, -0.25], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(reference_error(e), [3.0, 1.25, 0.0])


def test_rms_of_sinusoid():
    """RMS of A sin over whole periods is A/sqrt(2); with offset c, sqrt(c^2 + A^2/2)."""
    # 3 whole periods of a 1 Hz sine sampled 100 times per period: mean of sin^2 is 1/2.
    t = times(300)
    A = 0.2
    E = A * np.sin(2 * np.pi * t)
    assert rms_error(E) == pytest.approx(A / math.sqrt(2), rel=1e-12)
    # Offset c plus the sine: sqrt(c^2 + A^2/2) (the cross term averages to zero).
    c = 0.05
    assert rms_error(c + E) == pytest.approx(math.sqrt(c**2 + A**2 / 2), rel=1e-12)


def test_rms_of_constant_and_of_steps():
    """RMS of a constant is the constant; of (3, 4) it is sqrt(12.5)."""
    assert rms_error(np.full(7, 0.3)) == pytest.approx(0.3, rel=1e-15)
    assert rms_error(np.array([3.0, 4.0])) == pytest.approx(math.sqrt(12.5))


# --------------------------------------------------------------------------- E2 and T0


def test_exponential_decay_plus_constant():
    """One joint, e = 3 exp(-t) + 0.01: E2 = E(5 s) and T0 = 5 s for window [5, 10)."""
    # e = 3 exp(-t) + 0.01 (the paper's bound shape, one joint): E decreases, so over
    # [5, 10) its maximum is at t = 5 and E stays below it from t = 5 on.
    t = times(2001)
    e = (3.0 * np.exp(-t) + 0.01)[:, None]
    E = reference_error(e)
    window = SteadyStateWindow(5.0, 10.0)
    E2 = rough_error(t, E, window)
    assert E2 == pytest.approx(3.0 * math.exp(-5.0) + 0.01, rel=1e-12)
    assert arrival_time(t, E, E2, window) == 5.0


def test_two_joints_sum_in_E2():
    """Joint errors of opposite signs add in the 1-norm."""
    # Joint errors of opposite signs add in the 1-norm.
    t = times(2001)
    e = np.column_stack([2.0 * np.exp(-t) + 0.01, -(np.exp(-2 * t) + 0.02)])
    window = SteadyStateWindow(5.0)
    E2 = rough_error(t, reference_error(e), window)
    assert E2 == pytest.approx(2 * math.exp(-5) + math.exp(-10) + 0.03, rel=1e-12)


def test_E2_is_interior_maximum_of_steady_oscillation():
    """E2 is the peak of a steady oscillation inside the window."""
    # Transient of 1 before t = 3 s, then E = 0.01 + 0.005 sin^2(pi t / 2) peaks at odd t.
    t = times(2001)
    E = np.where(t < 3.0, 1.0, 0.01 + 0.005 * np.sin(np.pi * t / 2) ** 2)
    E2 = rough_error(t, E, SteadyStateWindow(5.0, 10.0))
    assert E2 == pytest.approx(0.015, rel=1e-12)
    # The peaks at t = 3 s (and before 5 s) are equal up to round-off, so T0 is 3 s or just
    # after it: at most the samples of the t = 3 s peak are above E2.
    T0 = arrival_time(t, E, E2, SteadyStateWindow(5.0, 10.0))
    assert 3.0 <= T0 <= 3.01 + 1e-12


def test_late_reexcursion_sets_T0():
    """A bump above E2 before the window moves T0 to the sample after it."""
    # Converged by 2 s, then a bump over [7.5, 7.6] s before the window [10, 20): T0 is the
    # first sample after the bump.
    t = times(2001)
    E = np.where(t < 2.0, 1.0, 0.02)
    E[(t >= 7.5) & (t <= 7.6 + 1e-9)] = 0.5
    window = SteadyStateWindow(10.0)
    E2 = rough_error(t, E, window)
    assert E2 == 0.02
    assert arrival_time(t, E, E2, window) == pytest.approx(7.61, abs=1e-12)
    # Without the bump, T0 is the first sample of the steady part.
    E_smooth = np.where(t < 2.0, 1.0, 0.02)
    assert arrival_time(t, E_smooth, E2, window) == 2.0


def test_excursion_after_window_end_does_not_count():
    """A spike after the window's end changes neither E2 nor T0."""
    t = times(2001)
    E = np.where(t < 1.0, 1.0, 0.02)
    E[1500] = 3.0  # t = 15 s, after the window's end
    window = SteadyStateWindow(5.0, 10.0)
    E2 = rough_error(t, E, window)
    assert E2 == 0.02
    assert arrival_time(t, E, E2, window) == 1.0
    # With the window running to the end of the run, the spike is E2 itself.
    open_window = SteadyStateWindow(5.0)
    assert rough_error(t, E, open_window) == 3.0
    assert arrival_time(t, E, 3.0, open_window) == 0.0


def test_T0_is_first_sample_when_never_above():
    """If E never exceeds E2, T0 is the first sample time (here t0 = 2 s)."""
    t = times(500, t0=2.0)
    E = np.full(t.shape, 0.1)
    window = SteadyStateWindow(3.0)
    assert arrival_time(t, E, rough_error(t, E, window), window) == 2.0


def test_T0_with_a_given_threshold():
    """E = exp(-t), threshold exp(-2): T0 is the first sample at or after 2 s."""
    # E = exp(-t), threshold exp(-2): the first sample with E <= exp(-2) is t = 2 s.
    t = times(1001)
    E = np.exp(-t)
    # np.exp (numpy's SIMD exp) and math.exp (libm) may differ by an ulp at t = 2 s: the
    # threshold sits 1e-12 above exp(-2), far below the 1 % step to the neighbouring samples.
    assert arrival_time(t, E, math.exp(-2.0) * (1.0 + 1e-12), SteadyStateWindow(5.0)) == 2.0


def test_T0_raises_when_E_never_settles():
    """A threshold E never settles below, or a NaN one, is an error."""
    t = times(1001)
    E = np.exp(-t)
    with pytest.raises(ParameterError, match="never converges"):
        arrival_time(t, E, 0.5 * E[-1], SteadyStateWindow(5.0))
    with pytest.raises(ParameterError, match="E2 must be finite"):
        arrival_time(t, E, float("nan"), SteadyStateWindow(5.0))


# --------------------------------------------------------------------------- bound margin


def test_margin_inside_bound():
    """Margin is min 1 - |e|/a over samples and joints."""
    e = np.array([[0.5, -0.25], [0.1, 0.0]])
    bound = np.array([[1.0, 1.0], [0.2, 0.2]])
    assert min_bound_margin(e, bound) == pytest.approx(0.5)


def test_violation_gives_negative_margin_and_flag():
    """|e| = 1.5 a gives margin -0.5 and bound_violated True."""
    t = times(4)
    e = np.array([[0.1, 0.0], [1.5, 0.0], [0.0, -0.2], [0.0, 0.0]])
    bound = np.ones((4, 2))
    assert min_bound_margin(e, bound) == pytest.approx(-0.5)
    m = compute_metrics(t, e, bound, np.zeros((4, 2)), DT, SteadyStateWindow(0.02))
    assert m["bound_violated"] is True
    assert m["min_margin"] == pytest.approx(-0.5)


def test_touching_the_bound_counts_as_violation():
    """|e| = a gives margin 0 and counts as a violation."""
    t = times(3)
    e = np.array([[0.0], [-0.3], [0.0]])
    bound = np.full((3, 1), 0.3)
    m = compute_metrics(t, e, bound, np.zeros((3, 1)), DT, SteadyStateWindow(0.0))
    assert m["min_margin"] == 0.0
    assert m["bound_violated"] is True


def test_infinite_bound_means_no_constraint():
    """A bound of +inf contributes margin 1."""
    e = np.array([[0.4, -0.2]])
    bound = np.array([[np.inf, 1.0]])
    assert min_bound_margin(e, bound) == pytest.approx(0.8)
    assert min_bound_margin(e, np.full((1, 2), np.inf)) == 1.0


def test_bad_bounds():
    """Non-positive or NaN bounds are refused."""
    e = np.zeros((2, 1))
    with pytest.raises(InputError, match="bound must be > 0"):
        min_bound_margin(e, np.array([[1.0], [0.0]]))
    with pytest.raises(NonFiniteError):
        min_bound_margin(e, np.array([[1.0], [np.nan]]))


# --------------------------------------------------------------------------- integrals


def test_iae_of_constant_and_exponential():
    """IAE of a constant is c N dt; of exp(-t) a geometric series."""
    t = times(1000)
    assert iae(t, np.full(1000, 0.2), DT) == pytest.approx(0.2 * 1000 * DT, rel=1e-12)
    # dt * sum_k exp(-k dt) = dt (1 - r^N) / (1 - r), r = exp(-dt).
    r = math.exp(-DT)
    expected = DT * (1 - r**1000) / (1 - r)
    assert iae(t, np.exp(-t), DT) == pytest.approx(expected, rel=1e-12)


def test_torque_energy():
    """Energy of a constant torque and of a sine over whole periods."""
    N = 400
    tau = np.tile([3.0, -4.0], (N, 1))  # ||tau||^2 = 25
    assert torque_energy(tau, DT) == pytest.approx(25.0 * N * DT, rel=1e-12)
    # A sine of amplitude A over whole periods: mean tau^2 = A^2 / 2.
    t = times(N)
    A = 7.0
    sine = (A * np.sin(2 * np.pi * t))[:, None]
    assert torque_energy(sine, DT) == pytest.approx(A**2 / 2 * N * DT, rel=1e-12)


def test_chattering_of_alternating_sign():
    """A torque flipping sign every sample has N - 1 jumps of 2A."""
    N, A = 200, 2.5
    tau = (A * (-1.0) ** np.arange(N))[:, None]
    # N - 1 jumps of 2A over a duration N dt.
    assert chattering_index(tau, DT) == pytest.approx(2 * A * (N - 1) / (N * DT), rel=1e-12)


def test_chattering_of_square_wave_plus_ramp():
    """Square wave jumps plus a monotone ramp's change, per second."""
    m, periods, A = 25, 8, 4.0  # half-period of m samples
    N = 2 * m * periods
    k = np.arange(N)
    square = np.where((k // m) % 2 == 0, A, -A)
    ramp = 0.5 * k * DT  # monotone: total variation = its total change
    tau = np.column_stack([square, ramp, np.full(N, 9.0)])
    switches = N // m - 1
    expected = (2 * A * switches + 0.5 * (N - 1) * DT) / (N * DT)
    assert chattering_index(tau, DT) == pytest.approx(expected, rel=1e-12)
    assert chattering_index(np.full((N, 2), 3.0), DT) == 0.0


def test_max_abs_torque():
    """The largest magnitude over samples and joints."""
    assert max_abs_torque(np.array([[1.0, -5.0], [2.0, 3.0]])) == 5.0


def test_bad_dt():
    """The period dt must be finite and positive."""
    tau = np.ones((3, 1))
    for dt in (0.0, -0.01, float("nan"), float("inf")):
        with pytest.raises(ParameterError, match="dt"):
            torque_energy(tau, dt)
        with pytest.raises(ParameterError, match="dt"):
            chattering_index(tau, dt)


# --------------------------------------------------------------------------- shapes


def test_shape_errors_name_expected_and_given():
    """Shape errors state the expected and the given shape."""
    t = times(5)
    with pytest.raises(ShapeError, match=r"\(N, p\).*\(5,\)"):
        reference_error(np.zeros(5))
    with pytest.raises(ShapeError, match=r"\(5,\).*\(4,\)"):
        rough_error(t, np.zeros(4), SteadyStateWindow(0.0))
    with pytest.raises(ShapeError, match=r"\(5, 2\).*\(5, 3\)"):
        min_bound_margin(np.zeros((5, 2)), np.ones((5, 3)))
    with pytest.raises(ShapeError, match=r"\(N,\).*\(5, 1\)"):
        rms_error(np.zeros((5, 1)))
    with pytest.raises(ShapeError, match=r"\(N,\).*\(0,\)"):
        rms_error(np.zeros(0))
    with pytest.raises(ShapeError):
        max_abs_torque(np.zeros((5, 0)))


def test_compute_metrics_shape_errors():
    """compute_metrics checks every array against t and e."""
    t = times(5)
    e, bound, tau = np.zeros((5, 2)), np.ones((5, 2)), np.zeros((5, 2))
    window = SteadyStateWindow(0.0)
    with pytest.raises(ShapeError, match=r"\(5, p\).*\(4, 2\)"):
        compute_metrics(t, e[:4], bound[:4], tau, DT, window)
    with pytest.raises(ShapeError, match=r"tau.*\(5, 2\).*\(5, 1\)"):
        compute_metrics(t, e, bound, tau[:, :1], DT, window)
    with pytest.raises(ShapeError, match=r"bound.*\(5, 2\).*\(5,\)"):
        compute_metrics(t, e, bound[:, 0], tau, DT, window)
    with pytest.raises(ShapeError, match=r"t must have shape"):
        compute_metrics(t[:, None], e, bound, tau, DT, window)


def test_non_finite_and_non_monotone_inputs():
    """NaN/inf inputs and non-increasing t are refused."""
    t = times(5)
    window = SteadyStateWindow(0.0)
    e = np.zeros((5, 1))
    e[2, 0] = np.nan
    with pytest.raises(NonFiniteError, match="e holds NaN"):
        reference_error(e)
    with pytest.raises(NonFiniteError, match="tau"):
        max_abs_torque(np.array([[np.inf]]))
    with pytest.raises(NonFiniteError, match="t holds"):
        rough_error(np.array([0.0, np.nan]), np.zeros(2), window)
    with pytest.raises(InputError, match="strictly increasing"):
        rough_error(t[::-1], np.zeros(5), window)


# --------------------------------------------------------------------------- all at once


def synthetic_run(n: int = 2001, p: int = 2) -> tuple[np.ndarray, ...]:
    """t, e, bound, tau of a decaying error inside the paper's bound shape."""
    t = times(n)
    decay = 0.5 * np.exp(-t) + 0.005
    e = np.column_stack([decay * (-1) ** i for i in range(p)])
    bound = np.tile((3.0 * np.exp(-t) + 0.01)[:, None], (1, p))
    tau = np.column_stack([np.sin(np.pi * t) + i for i in range(p)])
    return t, e, bound, tau


def test_compute_metrics_values_and_types():
    """compute_metrics agrees with the single functions and closed forms."""
    t, e, bound, tau = synthetic_run()
    window = SteadyStateWindow(5.0, 10.0)
    m = compute_metrics(t, e, bound, tau, DT, window)
    assert set(m) == {
        "E1", "E2", "T0", "T0_window", "min_margin", "bound_violated", "IAE",
        "torque_energy", "chattering", "chattering_worst_1s", "max_torque_rate",
        "rms_torque_rate", "max_abs_tau", "window",
    }
    for key in set(m) - {"bound_violated", "window"}:
        assert type(m[key]) is float, key
    assert type(m["bound_violated"]) is bool
    json.dumps(m)

    E = reference_error(e)
    assert m["E2"] == pytest.approx(2 * (0.5 * math.exp(-5) + 0.005), rel=1e-12)
    # E falls through the whole window [5, 10): it settles at its last sample, 9.99 s; the
    # former reading, against E2 = E(5 s), is the window's start.
    assert m["T0"] == 9.99
    assert m["T0_window"] == 5.0
    # tau = sin(pi t) + i: largest difference quotient sin(pi dt)/dt (at the start), RMS
    # about pi/sqrt(2) over the 20 s.
    assert m["max_torque_rate"] == pytest.approx(math.sin(math.pi * DT) / DT, rel=1e-9)
    assert m["rms_torque_rate"] == pytest.approx(math.pi / math.sqrt(2), rel=1e-3)
    assert m["E1"] == rms_error(E)
    assert m["IAE"] == iae(t, E, DT)
    assert m["torque_energy"] == torque_energy(tau, DT)
    assert m["chattering"] == chattering_index(tau, DT)
    assert m["max_abs_tau"] == pytest.approx(2.0, abs=1e-9)  # 1 + sin at t = 0.5 s
    assert m["bound_violated"] is False
    # Margin 1 - |e|/a is smallest at the end: (0.5 e^-t + 0.005)/(3 e^-t + 0.01) -> 1/2.
    worst = (0.5 * math.exp(-20) + 0.005) / (3 * math.exp(-20) + 0.01)
    assert m["min_margin"] == pytest.approx(1 - worst, rel=1e-9)
    assert m["window"] == {"start": 5.0, "end": 10.0, "definition": window.describe()}


def test_metrics_of_simulation_result():
    """metrics_of reads the commanded torque of a SimulationResult."""
    t, e, bound, tau = synthetic_run(p=3)
    zeros = np.zeros_like(e)
    result = SimulationResult(
        t=t, q=e, v=zeros, q_d=zeros, v_d=zeros, e=e, bound=bound, tau=tau,
        tau_applied=0.6 * tau + 15.0, joint_names=("a", "b", "c"), dt=DT,
        events=[Event(10.0, "fault_onset")],
    )
    window = SteadyStateWindow(5.0)
    m = metrics_of(result, window)
    assert m == compute_metrics(t, e, bound, tau, DT, window)
    # The commanded torque, not the applied one, is what the torque indexes measure.
    assert m["max_abs_tau"] == pytest.approx(3.0, abs=1e-9)
    assert result.metrics == {}


# --------------------------------------------------------------------------- settled T0


def falling_then_settled(n: int = 1001) -> tuple[np.ndarray, np.ndarray]:
    """E = exp(-t) until 3 s, then exp(-3) (1 + 0.1 sin(2 pi (t - 3))): settled from 3 s."""
    t = times(n)
    E = np.where(t < 3.0, np.exp(-t), math.exp(-3.0) * (1 + 0.1 * np.sin(2 * np.pi * (t - 3.0))))
    return t, E


def test_T0_exceeds_the_window_start_when_E_settles_later():
    t, E = falling_then_settled()
    window = SteadyStateWindow(2.0)
    assert settling_start(t, E, window) == 3.0
    # Band 1.1 exp(-3); exp(-t) enters it at 3 - ln 1.1 = 2.9047 s: first sample 2.91 s.
    assert settled_arrival_time(t, E, window) == 2.91
    # The former reading is the window's start: E2 = E(2 s) is reached there by construction.
    assert arrival_time(t, E, rough_error(t, E, window), window) == 2.0


def test_T0_equals_the_former_reading_when_E_has_settled_at_the_start():
    t, E = falling_then_settled()
    window = SteadyStateWindow(4.0)  # E rises at 4 s (sin(2 pi) -> up)
    assert settling_start(t, E, window) == 4.0
    E2 = rough_error(t, E, window)
    assert settled_arrival_time(t, E, window) == arrival_time(t, E, E2, window)


def test_E_falling_to_the_window_end_settles_at_its_last_sample():
    t = times(1001)
    window = SteadyStateWindow(2.0, 6.0)
    E = np.exp(-t)
    assert settling_start(t, E, window) == 5.99
    assert settled_arrival_time(t, E, window) == 5.99


def test_torque_rate_of_a_square_wave():
    """Amplitude A switching sign every sample: rate 2 A / dt everywhere."""
    tau = 3.0 * (-1.0) ** np.arange(50)[:, None] * np.ones((1, 2))
    rate = torque_rate(tau, DT)
    assert rate["max"] == pytest.approx(6.0 / DT)
    assert rate["rms"] == pytest.approx(6.0 / DT)
    assert torque_rate(tau[:1], DT) == {"max": 0.0, "rms": 0.0}
    with pytest.raises(ParameterError):
        torque_rate(tau, 0.0)
