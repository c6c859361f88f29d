"""The real-time loop (adapters/realtime.py): its schedule on a fake clock, its torques, its
allocations, its named errors. No test here reads the wall clock: time is what the fake
clock says, advanced by the loop's sleeps and by the work the tests script."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from cli_checks import one_error

import uwrctl_pin as u
from uwrctl_pin.adapters import JointEffortController, LifecycleController
from uwrctl_pin.adapters.realtime import RealtimeLoop, allocations_per_tick, fifo_priority
from uwrctl_pin.bench import realtime as bench
from uwrctl_pin.control import make_controller
from uwrctl_pin.control.performance import ExponentialPerformance
from uwrctl_pin.exceptions import (
    BoundViolationError,
    InterfaceError,
    LifecycleError,
    ParameterError,
    ShapeError,
    UwrctlError,
)
from uwrctl_pin.robot.bundled import CRAB_STANDING_ANGLES, crab_robot

P = 1_000_000  # the period [ns]
T0 = 5_000_000_000  # the fake clock's reading when a run starts [ns]


class FakeClock:
    """A clock in ns that moves only when slept on, scripted work is done, or it is read
    (``step`` ns per reading, so that a spin ends)."""

    def __init__(self, now: int = T0, step: int = 0, oversleep: int = 0, log: bool = True):
        self.now, self.step, self.oversleep, self.log = now, step, oversleep, log
        self.sleeps: list[float] = []

    def clock(self) -> int:
        self.now += self.step
        return self.now

    def sleep(self, seconds: float) -> None:
        if self.log:
            self.sleeps.append(seconds)
        self.now += round(seconds * 1e9) + self.oversleep


class Scripted(LifecycleController):
    """A controller whose tick takes the fake clock's time from a script, and logs its calls."""

    def __init__(self, clock: FakeClock, joints=("a", "b"), work=lambda n: 100_000):
        super().__init__()
        self.fake, self.joints, self.work = clock, joints, work
        self.calls: list[tuple[float, float]] = []

    def on_configure(self, leg, params):
        return self.joints

    def on_activate(self, t0, q, v):
        self.calls.clear()

    def on_update(self, time, period, q, v):
        self.fake.now += self.work(len(self.calls))
        self.calls.append((time, period))
        return -q - v


def scripted_loop(work=lambda n: 100_000, spin=0.0, step=0, oversleep=0, **options):
    fake = FakeClock(step=step, oversleep=oversleep)
    controller = Scripted(fake, work=work)
    controller.configure(None)
    loop = RealtimeLoop([controller], ["a", "b"], 1e-3, spin=spin, clock=fake.clock,
                        sleep=fake.sleep, **options)
    return loop, controller, fake


# ---------------------------------------------------------------------- the schedule
def test_deadlines_are_absolute_the_wake_up_delay_does_not_accumulate():
    """Each sleep wakes 50 us late: every tick is 50 us late, never 50 k us (no drift)."""
    loop, controller, fake = scripted_loop(oversleep=50_000)
    assert loop.run(40) == 40
    records = loop.recorded()
    assert records["tick"].tolist() == list(range(40))
    assert records["jitter_ns"].tolist() == [0] + [50_000] * 39
    assert records["compute_ns"].tolist() == [100_000] * 40
    # woken 50 us late, 100 us of work: 850 us left to the next absolute deadline
    assert fake.sleeps[0] == pytest.approx(900e-6, abs=1e-12)
    assert fake.sleeps[1:] == pytest.approx([850e-6] * 38, abs=1e-12)
    assert fake.now == T0 + 39 * P + 50_000 + 100_000  # the 40th tick's end, on the grid
    assert controller.calls == [(k * 1e-3, 1e-3) for k in range(40)]
    assert loop.overruns == loop.missed == 0


def test_an_overrun_is_counted_and_the_next_deadline_stays_on_the_grid():
    """Tick 2 works 1.5 periods: deadline 3 is missed, the next tick runs at 4 periods."""
    loop, controller, fake = scripted_loop(work=lambda n: 1_500_000 if n == 2 else 100_000)
    loop.run(5)
    records = loop.recorded()
    assert records["tick"].tolist() == [0, 1, 2, 4, 5]
    assert records["jitter_ns"].tolist() == [0, 0, 0, 0, 0]
    assert records["compute_ns"].tolist() == [100_000, 100_000, 1_500_000, 100_000, 100_000]
    assert records["busy_ns"].tolist() == records["compute_ns"].tolist()
    assert (loop.overruns, loop.missed) == (1, 1)
    # the controllers get the grid's times, and the grid time since their last tick
    assert controller.calls == [(0.0, 1e-3), (1e-3, 1e-3), (2e-3, 1e-3), (4e-3, 2e-3),
                                (5e-3, 1e-3)]
    # not shifted to "end of the late tick + period" (3.5 + 1 periods)
    assert fake.sleeps[2] == pytest.approx(0.5e-3, abs=1e-12)
    summary = loop.summary()
    assert (summary["ticks"], summary["overruns"], summary["missed"]) == (5, 1, 1)
    assert summary["compute"]["max_us"] == 1500.0
    assert summary["compute"]["p50_us"] == 100.0


def test_a_long_overrun_skips_every_deadline_that_passed():
    """3.2 periods of work from deadline 2: deadlines 3, 4, 5 passed, the next tick is 6."""
    loop, controller, _ = scripted_loop(work=lambda n: 3_200_000 if n == 2 else 100_000)
    loop.run(4)
    assert loop.recorded()["tick"].tolist() == [0, 1, 2, 6]
    assert (loop.overruns, loop.missed) == (1, 3)
    assert controller.calls[-1] == (6e-3, 4e-3)


def test_a_late_wake_up_is_jitter_and_a_tick_ending_on_the_next_deadline_is_on_time():
    """Work of exactly one period ends on the next deadline: no overrun, run at once."""
    loop, _, fake = scripted_loop(work=lambda n: P if n == 0 else 100_000)
    loop.run(3)
    assert loop.recorded()["tick"].tolist() == [0, 1, 2]
    assert loop.recorded()["jitter_ns"].tolist() == [0, 0, 0]
    assert loop.overruns == 0 and fake.sleeps == pytest.approx([900e-6], abs=1e-12)


def test_the_loop_sleeps_until_the_spin_margin_then_polls_the_clock():
    """spin = 200 us: the sleep stops 200 us short, the clock is polled up to the deadline."""
    loop, _, fake = scripted_loop(spin=200e-6, step=1_000)
    loop.run(20)
    jitter = loop.recorded()["jitter_ns"]
    assert np.all((jitter >= 0) & (jitter <= 1_000))  # one clock step at most
    # each tick: 100 us of work + a few clock readings, then sleep to 200 us before
    assert all(690e-6 < s < 700e-6 for s in fake.sleeps[1:])
    loop, _, fake = scripted_loop(spin=2e-3, step=1_000)  # spin > period: never sleeps
    loop.run(5)
    assert fake.sleeps == [] and np.all(loop.recorded()["jitter_ns"] <= 1_000)


def test_records_are_a_ring_of_the_last_ticks_and_clear_records_starts_afresh():
    loop, _, _ = scripted_loop(work=lambda n: 1_000 * n, capacity=4)
    loop.run(10)
    assert loop.recorded()["tick"].tolist() == [6, 7, 8, 9]
    assert loop.recorded()["compute_ns"].tolist() == [6_000, 7_000, 8_000, 9_000]
    loop.clear_records()
    assert loop.summary()["ticks"] == 0 and math.isnan(loop.summary()["compute"]["p99_us"])
    loop.run(2)  # a later run continues the controllers' time
    assert loop.recorded()["tick"].tolist() == [10, 11] and loop.ticks == 12


def test_stop_from_the_command_writer_ends_the_run_after_that_tick():
    fake = FakeClock()
    controller = Scripted(fake)
    controller.configure(None)
    written = []

    def write(t, effort):
        written.append(t)
        if len(written) == 3:
            loop.stop()

    loop = RealtimeLoop([controller], ["a", "b"], clock=fake.clock, sleep=fake.sleep,
                        spin=0, write_command=write)
    assert loop.run(10) == 3 and written == [0.0, 1e-3, 2e-3]


def test_a_controller_error_ends_the_run_with_the_ticks_before_it_recorded():
    fake = FakeClock()

    class Failing(Scripted):
        def on_update(self, time, period, q, v):
            if len(self.calls) == 3:
                raise BoundViolationError("a", time, 1.0, 0.5)
            return super().on_update(time, period, q, v)

    controller = Failing(fake)
    controller.configure(None)
    loop = RealtimeLoop([controller], ["a", "b"], clock=fake.clock, sleep=fake.sleep, spin=0)
    with pytest.raises(BoundViolationError):
        loop.run(10)
    assert loop.ticks == 3 and loop.recorded()["tick"].tolist() == [0, 1, 2]


# ---------------------------------------------------------------------- the torques
@pytest.fixture(scope="module")
def crab():
    return crab_robot(geometry=False)


def crab_adapters(robot, legs, law="integral"):
    performance = ExponentialPerformance(b1=0.3, b2=1.0, b3=0.05)
    adapters, references = [], []
    for name in legs:
        leg = robot.leg(name)
        reference = u.SinusoidReference(amplitude=0.1, frequency=2.0, phase=0.0,
                                        offset=CRAB_STANDING_ANGLES, p=leg.p)
        adapter = JointEffortController()
        adapter.configure(leg, {"controller": make_controller(law, leg,
                                                              performance=performance),
                                "reference": reference})
        adapters.append(adapter)
        references.append(reference)
    return adapters, references


KIND = {"coxa_yaw": 0, "femur_pitch": 1, "tibia_pitch": 2}


def measured_state(joint_names):
    """A deterministic state source: each joint 0.01 rad off the legs' reference."""
    offset = np.array([CRAB_STANDING_ANGLES[KIND.get(j.partition("_")[2], 0)]
                       for j in joint_names])

    def read(t, position, velocity):
        position[:] = offset + 0.1 * np.sin(2.0 * t) + 0.01
        velocity[:] = 0.2 * np.cos(2.0 * t)

    return read


@pytest.mark.parametrize("order", ["robot", "shuffled"])
def test_the_loop_gives_the_torques_of_calling_the_controllers_directly(crab, order):
    """Bit for bit: the same update calls, the same times, periods and states."""
    legs = ("L1", "R2", "L3")
    joint_names = [j for name in legs for j in crab.robot_leg(name).joints]
    if order == "shuffled":  # the legs' joints interleaved: gathered and scattered
        joint_names = joint_names[::3] + joint_names[1::3] + joint_names[2::3] + ["spare"]
    read = measured_state(joint_names)
    log = []
    fake = FakeClock(step=100)
    adapters, _ = crab_adapters(crab, legs)
    loop = RealtimeLoop(adapters, joint_names, read_state=read, clock=fake.clock,
                        sleep=fake.sleep, write_command=lambda t, e: log.append(e.copy()))
    loop.run(300)
    assert loop.unclaimed == (("spare",) if order == "shuffled" else ())

    # the same adapters, called as a host calls them: named interfaces, update()
    direct, references = crab_adapters(crab, legs)
    position, velocity = np.zeros(len(joint_names)), np.zeros(len(joint_names))
    read(0.0, position, velocity)
    for adapter in direct:
        adapter.activate(0.0, adapter.state_from_arrays(joint_names, position, velocity))
    # and the bare controllers: Controller.update on the reference, as the simulator does
    bare, _ = crab_adapters(crab, legs)
    controllers = [adapter.controller for adapter in bare]
    index = {name: i for i, name in enumerate(joint_names)}
    for controller, reference in zip(controllers, references, strict=True):
        where = [index[j] for j in controller.joint_names]
        q_d, v_d, _ = reference.evaluate(0.0)
        controller.reset(0.0, position[where], velocity[where], q_d, v_d)
    for k in range(300):
        t = k * 1e-3
        read(t, position, velocity)
        expected = np.zeros(len(joint_names))
        bare_effort = np.zeros(len(joint_names))
        state = {f"{j}/{kind}": float(x) for j, p, v in zip(joint_names, position, velocity,
                                                              strict=True)
                 for kind, x in (("position", p), ("velocity", v))}
        for adapter, controller, reference in zip(direct, controllers, references,
                                                  strict=True):
            sub = {name: state[name] for name in adapter.state_interfaces}
            commands = adapter.update(t, 1e-3, sub)
            for name, value in commands.items():
                expected[index[name.rpartition("/")[0]]] = value
            where = [index[j] for j in controller.joint_names]
            q_d, v_d, a_d = np.empty(3), np.empty(3), np.empty(3)
            reference.evaluate_into(t, q_d, v_d, a_d)
            bare_effort[where] = controller.update(t, position[where], velocity[where], q_d,
                                                   v_d, a_d, 1e-3)
        assert np.array_equal(log[k], expected), k
        assert np.array_equal(log[k], bare_effort), k


# ---------------------------------------------------------------------- allocations
def test_a_tick_keeps_no_allocation(crab):
    """Six crab legs on the fake clock: 2 x 300 traced ticks keep nothing per tick."""
    fake = FakeClock(step=100, log=False)
    adapters, _ = crab_adapters(crab, crab.leg_names)
    position, velocity = np.zeros(18), np.zeros(18)
    measured_state(crab.joint_names)(0.0, position, velocity)

    def read(t, position, velocity):  # a host's in-place copy (a message buffer)
        np.copyto(position, start_q)
        np.copyto(velocity, start_v)

    start_q, start_v = position.copy(), velocity.copy()
    loop = RealtimeLoop(adapters, crab.joint_names, read_state=read, clock=fake.clock,
                        sleep=fake.sleep, capacity=1000)
    loop.run(100)  # warm: kernels loaded, every branch taken once
    tracemalloc.start()
    try:
        before, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        loop.run(300)
        after, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert after - before < 512  # one block of 32 bytes kept per tick would be 9.6 kB
    assert peak - before < 8192  # one tick's transient wrappers, not 300 ticks' worth
    # tracemalloc traces every thread: pytest-xdist's I/O thread once left 3 blocks in one
    # 300-tick run (0.01 per tick) on a fresh clone. A tick that keeps memory keeps it in
    # every run (300 blocks or more); one clean run of three shows the ticks keep nothing.
    reports = []
    for _ in range(3):
        reports.append(allocations_per_tick(loop, 300, warmup=0))
        if reports[-1]["blocks_per_tick"] == 0 and reports[-1]["bytes_per_tick"] == 0:
            break
    report = reports[-1]
    assert report["blocks_per_tick"] == 0 and report["bytes_per_tick"] == 0, reports
    assert report["peak_bytes"] < 8192
    assert loop.ticks == 100 + 300 + 600 * len(reports)  # each report: 2 x 300 ticks


def test_update_into_is_the_update_tick_and_keeps_nothing(paper_leg):
    scenario = u.load_scenario("paper-4.1")
    pair = []
    for _ in range(2):
        adapter = JointEffortController()
        adapter.configure(paper_leg, {"reference": scenario.reference,
                                      "performance": scenario.performance})
        adapter.activate(0.0, adapter.state_from_arrays(adapter.joint_names, scenario.q0,
                                                        scenario.v0))
        pair.append(adapter)
    q, v, out = scenario.q0.copy(), scenario.v0.copy(), np.empty(2)
    for k in range(50):
        t = k * 1e-3
        state = pair[0].state_from_arrays(pair[0].joint_names, q, v)
        commands = pair[0].update(t, 1e-3, state)
        assert pair[1].update_into(t, 1e-3, q, v, out) is out
        assert out.tolist() == [commands[name] for name in pair[0].command_interfaces]


# ---------------------------------------------------------------------- bad input
def configured(fake=None):
    controller = Scripted(fake or FakeClock())
    controller.configure(None)
    return controller


@pytest.mark.parametrize("period", [0, 0.0, -1e-3, math.nan, math.inf, "1ms", None, True,
                                    1e-12])
def test_a_bad_period_is_a_parameter_error_naming_it(period):
    with pytest.raises(ParameterError, match="period") as error:
        RealtimeLoop([configured()], ["a", "b"], period)
    assert repr(period) in str(error.value)


def test_state_arrays_of_another_joint_count_are_a_shape_error_naming_both():
    for name in ("position", "velocity", "effort"):
        with pytest.raises(ShapeError, match=rf"{name} has shape \(3,\).*2 joints.*\(2,\)"):
            RealtimeLoop([configured()], ["a", "b"], **{name: np.zeros(3)})
    with pytest.raises(ParameterError, match="float64"):
        RealtimeLoop([configured()], ["a", "b"], position=np.zeros(2, dtype=np.float32))
    with pytest.raises(ParameterError, match="float64"):
        RealtimeLoop([configured()], ["a", "b"], position=[0.0, 0.0])


def test_a_controller_joint_the_loop_lacks_or_two_controllers_claim_is_named(crab):
    adapters, _ = crab_adapters(crab, ("L1", "R1"))
    lacking = [j for j in crab.joint_names if j != "R1_femur_pitch"]
    with pytest.raises(InterfaceError, match="R1_femur_pitch/position"):
        RealtimeLoop(adapters, lacking)
    twice, _ = crab_adapters(crab, ("L1", "L1"))
    with pytest.raises(InterfaceError, match="L1_coxa_yaw is claimed by controllers"):
        RealtimeLoop(twice, crab.joint_names)


@pytest.mark.parametrize("options, match", [
    ({"capacity": 0}, "capacity must be an integer >= 1, got 0"),
    ({"capacity": 2.5}, "capacity"),
    ({"spin": -1e-4}, "spin must be a finite time >= 0 s, got -0.0001"),
    ({"read_state": 3}, "read_state must be a callable"),
    ({"clock": None}, "clock must be a callable"),
])
def test_bad_options_are_parameter_errors_naming_them(options, match):
    with pytest.raises(ParameterError, match=match):
        RealtimeLoop([configured()], ["a", "b"], **options)


def test_bad_controllers_and_joint_names_are_named():
    with pytest.raises(LifecycleError, match=r"controllers\[0\] is unconfigured"):
        RealtimeLoop([Scripted(FakeClock())], ["a", "b"])
    with pytest.raises(ParameterError, match="LifecycleController"):
        RealtimeLoop([object()], ["a", "b"])
    with pytest.raises(ParameterError, match="non-empty"):
        RealtimeLoop([], ["a", "b"])
    with pytest.raises(ParameterError, match="joint_names repeat a"):
        RealtimeLoop([configured()], ["a", "b", "a"])
    with pytest.raises(ParameterError, match="joint_names must be a sequence"):
        RealtimeLoop([configured()], "ab")
    loop = RealtimeLoop([configured()], ["a", "b"])
    with pytest.raises(ParameterError, match="ticks must be an integer >= 0, got -1"):
        loop.run(-1)


def test_update_into_refuses_bad_calls_before_the_tick():
    fake = FakeClock()
    controller = configured(fake)
    q = np.zeros(2)
    with pytest.raises(LifecycleError, match="update_into"):
        controller.update_into(0.0, 1e-3, q, q, np.zeros(2))
    controller.activate(0.0, {"a/position": 0.0, "a/velocity": 0.0, "b/position": 0.0,
                              "b/velocity": 0.0})
    for out in (np.zeros(3), np.zeros(2, dtype=np.float32), [0.0, 0.0]):
        with pytest.raises(ParameterError, match=r"out must be .*shape \(2,\).*a, b"):
            controller.update_into(0.0, 1e-3, q, q, out)
    with pytest.raises(ParameterError, match="period .* got -0.001"):
        controller.update_into(0.0, -1e-3, q, q, np.zeros(2))
    with pytest.raises(ParameterError, match="time"):
        controller.update_into(math.nan, 1e-3, q, q, np.zeros(2))
    read_only = np.zeros(2)
    read_only.flags.writeable = False
    with pytest.raises(ParameterError, match="read-only"):
        controller.update_into(0.0, 1e-3, q, q, read_only)
    assert controller.calls == [(0.0, 1e-3)]  # only the read-only call ran its tick


def test_fifo_priority_checks_its_value_and_none_asks_for_nothing():
    for bad in (0, 100, 1.5, True):
        with pytest.raises(ParameterError, match="1..99"):
            with fifo_priority(bad):
                pass
    with fifo_priority(None) as granted:
        assert granted is False


def test_allocations_per_tick_refuses_to_nest_in_a_trace():
    loop, _, _ = scripted_loop()
    tracemalloc.start()
    try:
        with pytest.raises(UwrctlError, match="already tracing"):
            allocations_per_tick(loop, 10)
    finally:
        tracemalloc.stop()


# ---------------------------------------------------------------------- the bench
@pytest.mark.parametrize("build", [bench.paper_loop, bench.crab_loop])
def test_the_bench_cases_run_on_a_fake_clock_and_fill_their_row(build):
    """The bench's loops (plant stand-in in read_state / write_command), not its timing."""
    fake = FakeClock(step=1_000, log=False)
    loop = build("integral", capacity=500, clock=fake.clock, sleep=fake.sleep)
    row = bench.measure(loop, 300, warmup=50, alloc_ticks=100)
    assert row["stopped"] is None and row["ticks"] == 300 and row["overruns"] == 0
    assert row["legs"] == (1 if build is bench.paper_loop else 6)
    assert row["allocations"]["bytes_per_tick"] == 0
    # the plants advanced with the loop: one period per tick, the envelope kept
    assert loop.controllers[0].controller.ticks == 50 + 300 + 200
    report = {"seconds": 0.3, "busy": 0, "fifo": None, "fifo_granted": False,
              "load_before": 0.5, "cpus": 2, "cases": {"case": {"integral": row}}}
    table = bench.format_realtime_table(report)
    assert "| case | integral |" in table and "default scheduling" in table


def test_busy_processes_are_started_and_killed_after():
    with bench.busy_processes(1) as processes:
        assert len(processes) == 1 and processes[0].poll() is None
    assert processes[0].poll() is not None


@pytest.mark.parametrize("args, culprit", [
    (("--seconds", "0"), "--seconds"), (("--seconds", "nan"), "--seconds"),
    (("--busy", "-1"), "--busy"), (("--fifo", "0"), "--fifo"), (("--fifo", "100"), "--fifo"),
])
def test_bench_realtime_options_out_of_range_are_refused(cli, args, culprit):
    one_error(*cli("bench", "--only", "realtime", *args)[::2], culprit)
