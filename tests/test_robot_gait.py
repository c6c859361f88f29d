"""Gait patterns of N-legged robots (uwrctl_pin.locomotion.gait), from their geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwrctl_pin.exceptions import GaitError
from uwrctl_pin.locomotion.gait import (
    GaitPattern,
    GaitSchedule,
    RobotGait,
    least_stance,
    leg_sides,
    neighbour_pairs,
    phase_offsets,
    standing_height,
    support_margin,
)
from uwrctl_pin.robot import Robot, crab_robot, example_robot


@pytest.fixture(scope="module")
def crab() -> Robot:
    return crab_robot()


@pytest.fixture(scope="module")
def solo() -> Robot:
    return example_robot("solo12")


def _swinging(robot: Robot, pattern: GaitPattern, periods: float = 3.0) -> np.ndarray:
    """(n, legs) True where a leg swings, on random times over a few periods."""
    gait = RobotGait(pattern).resolve(robot)
    schedule = GaitSchedule(gait, robot.leg_names, periods * gait.period)
    times = np.sort(np.random.default_rng(1).uniform(0, periods * gait.period, 20000))
    return ~schedule.stance_table(times)


@pytest.mark.parametrize("name", ["crab", "solo"])
def test_tripod_never_swings_two_neighbours(name, request):
    robot = request.getfixturevalue(name)
    swing = _swinging(robot, GaitPattern.TRIPOD)
    index = {n: i for i, n in enumerate(robot.leg_names)}
    pairs = neighbour_pairs(robot)
    assert len(pairs) == (7 if name == "crab" else 4)
    for a, b in pairs:
        assert not np.any(swing[:, index[a]] & swing[:, index[b]]), (a, b)
    assert swing.any(axis=0).all()  # every leg steps


def test_tripod_on_a_quadruped_is_a_trot(solo):
    offsets = phase_offsets(solo, GaitPattern.TRIPOD)
    assert offsets["FL"] == offsets["HR"] != offsets["FR"] == offsets["HL"]
    assert abs(offsets["FL"] - offsets["FR"]) == 0.5


@pytest.mark.parametrize("name", ["crab", "solo"])
def test_wave_swings_one_leg_at_a_time(name, request):
    robot = request.getfixturevalue(name)
    swing = _swinging(robot, GaitPattern.WAVE)
    assert swing.sum(axis=1).max() == 1
    assert swing.any(axis=0).all()
    # Back to front on the left, then the right.
    offsets = phase_offsets(robot, GaitPattern.WAVE)
    left, right = leg_sides(robot)
    order = [*reversed(left), *reversed(right)]
    assert [offsets[n] for n in order] == sorted(offsets.values())


def test_ripple_is_a_wave_per_side_half_a_period_apart(crab):
    swing = _swinging(crab, GaitPattern.RIPPLE)
    left, right = leg_sides(crab)
    index = {n: i for i, n in enumerate(crab.leg_names)}
    for side in (left, right):
        assert swing[:, [index[n] for n in side]].sum(axis=1).max() == 1
    offsets = phase_offsets(crab, GaitPattern.RIPPLE)
    for a, b in zip(left, right, strict=True):
        assert math.isclose((offsets[b] - offsets[a]) % 1.0, 0.5)
    assert offsets[left[2]] < offsets[left[1]] < offsets[left[0]]  # back to front


def test_patterns_follow_the_geometry_not_the_names(crab):
    """Legs renamed at random keep the offsets of their hips."""
    names = list(crab.leg_names)
    shuffled = [names[i] for i in np.random.default_rng(3).permutation(len(names))]
    renamed = {f"leg{k}": crab.legs[n].joints for k, n in enumerate(shuffled)}
    feet = {f"leg{k}": crab.legs[n].foot for k, n in enumerate(shuffled)}
    other = Robot.from_model(crab.model, legs=renamed, feet=feet,
                             standing_angles=crab.standing_angles)
    for pattern in GaitPattern:
        a, b = phase_offsets(crab, pattern), phase_offsets(other, pattern)
        for k, n in enumerate(shuffled):
            assert b[f"leg{k}"] == a[n]


def test_defaults_derive_from_the_standing_posture(crab):
    gait = RobotGait(GaitPattern.TRIPOD).resolve(crab)
    h = 0.246  # the crab's hip-to-foot height when standing (robot/bundled.py)
    assert gait.step_height == pytest.approx(0.25 * h, abs=1e-3)
    assert gait.period == pytest.approx(2 * math.pi * math.sqrt(h / 9.81), rel=1e-2)
    assert gait.duty == 0.6
    assert RobotGait(GaitPattern.WAVE).resolve(crab).duty == pytest.approx(5 / 6)
    assert RobotGait(GaitPattern.RIPPLE).resolve(crab).duty == pytest.approx(2 / 3)
    given = RobotGait(period=2.0, duty=0.7, step_height=0.01).resolve(crab)
    assert (given.period, given.duty, given.step_height) == (2.0, 0.7, 0.01)


def test_least_stance_counts_the_feet_down_at_every_phase():
    # a trot: the diagonals half a period apart; two feet stand while a pair swings, and
    # a duty of 0.5 or less leaves none for an instant (the swings meet or overlap)
    trot = {"a": 0.0, "b": 0.5, "c": 0.5, "d": 0.0}
    assert least_stance(trot, 0.6) == 2 and least_stance(trot, 0.4) == 0
    crawl = {"a": 0.0, "b": 0.25, "c": 0.5, "d": 0.75}
    assert least_stance(crawl, 0.75) == 3 and least_stance(crawl, 0.7) == 2
    tripod = {k: 0.5 * (k % 2) for k in range(6)}
    assert least_stance(tripod, 0.6) == 3 and least_stance(tripod, 0.4) == 0
    # offsets beyond a period wrap: a swing from 0.9 over 0.3 of a period ends at 0.2
    assert least_stance({"a": 0.9, "b": 0.1}, 0.7) == 0
    assert least_stance({"a": 0.9, "b": 0.3}, 0.7) == 1


def test_a_dynamic_gait_swings_within_its_pendulum_time(solo, crab):
    # the trot on four legs: no support polygon while a pair swings, so its swing lasts
    # DYNAMIC_SWING tau (tau = sqrt(h / g)) and its step is 0.1 h (gait's docstring)
    from uwrctl_pin.locomotion.gait import DYNAMIC_STEP_HEIGHT_FRACTION, DYNAMIC_SWING

    trot = RobotGait(GaitPattern.TRIPOD).resolve(solo)
    h = standing_height(solo)
    tau = math.sqrt(h / 9.81)
    assert trot.duty == 0.6 and least_stance(trot.offsets, trot.duty) == 2
    assert (1 - trot.duty) * trot.period == pytest.approx(DYNAMIC_SWING * tau, rel=1e-12)
    assert trot.step_height == pytest.approx(DYNAMIC_STEP_HEIGHT_FRACTION * h, rel=1e-12)
    # the crawl on the same robot and the tripod on six legs stand on three feet or more:
    # the pendulum period and a quarter of h, as before
    crawl = RobotGait(GaitPattern.WAVE).resolve(solo)
    assert crawl.period == pytest.approx(2 * math.pi * tau, rel=1e-12)
    assert crawl.step_height == pytest.approx(0.25 * h, rel=1e-12)
    six = RobotGait(GaitPattern.TRIPOD).resolve(crab)
    assert least_stance(six.offsets, six.duty) == 3
    assert six.period == pytest.approx(2 * math.pi * math.sqrt(standing_height(crab) / 9.81))
    # a given period or step height is kept on a dynamic gait too
    given = RobotGait(GaitPattern.TRIPOD, period=0.5, step_height=0.02).resolve(solo)
    assert (given.period, given.step_height) == (0.5, 0.02)


@pytest.mark.parametrize("kwargs", [
    {"offsets": {"L1": 1.0}}, {"offsets": {"L1": -0.1}}, {"duty": 0.0}, {"duty": 1.0},
    {"duty": 1.5}, {"period": -1.0}, {"period": 0.0}, {"step_height": -0.01},
    {"pattern": "gallop"}, {"pattern": None}, {"offsets": {"L1": float("nan")}},
])
def test_bad_gaits_are_named_errors(kwargs):
    with pytest.raises(GaitError):
        RobotGait(**kwargs)


def test_offsets_must_name_the_robots_legs(crab):
    offsets = dict.fromkeys(crab.leg_names, 0.0)
    with pytest.raises(GaitError, match="unknown leg.*X9"):
        RobotGait(offsets={**offsets, "X9": 0.5}).resolve(crab)
    del offsets["R3"]
    with pytest.raises(GaitError, match="miss.*R3"):
        RobotGait(offsets=offsets).resolve(crab)


def test_support_margin_of_known_polygons():
    square = [[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]
    assert support_margin(square, [0.5, 0.5]) == pytest.approx(0.5)
    assert support_margin(square, [0.2, 0.6]) == pytest.approx(0.2)
    assert support_margin(square, [2.0, 0.5]) == pytest.approx(-1.0)
    assert support_margin(square, [2.0, 2.0]) == pytest.approx(-math.sqrt(2))
    assert support_margin([[0, 0], [2, 0]], [1, 0.5]) == pytest.approx(-0.5)
    assert support_margin([[0, 0], [2, 0]], [1, 0.0]) == pytest.approx(0.0)


@pytest.mark.parametrize("name", ["crab", "solo"])
def test_a_schedule_within_its_delay_has_no_swing(name, request):
    robot = request.getfixturevalue(name)
    gait = RobotGait(GaitPattern.TRIPOD).resolve(robot)
    schedule = GaitSchedule(gait, robot.leg_names, 0.3, delay=1.0)
    assert all(lo.size == 0 for lo in schedule.liftoff) and schedule.events().size == 0
    assert schedule.stance_table([0.0, 0.29]).all()
