"""The physical limit of a robot standing in a current (effects/current_limit.py).

Each number against a closed form of the same forces: the drag is quadratic, so the
sliding limit is sqrt(mu W_sub / c); the restoring moment is the submerged weight times
its lever to the edge; on a slope the feet press W_sub cos(theta) and must hold
W_sub sin(theta).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.current_limit import LimitedBy, current_limit
from uwrctl_pin.effects.terrain_spec import parse_terrain
from uwrctl_pin.effects.water import hydrodynamics_from_geometry
from uwrctl_pin.exceptions import ParameterError
from uwrctl_pin.robot import crab_robot


@pytest.fixture(scope="module")
def crab():
    return crab_robot()


@pytest.fixture(scope="module")
def half(crab):
    return current_limit(crab, 0.5)


def test_drag_is_quadratic_and_the_sliding_limit_its_closed_form(crab, half):
    full = current_limit(crab, 1.0)
    assert full.drag / half.drag == pytest.approx(4.0, rel=1e-9)
    assert half.lift == pytest.approx(0.0, abs=1e-9) and full.lift == pytest.approx(0.0, abs=1e-9)
    # docs/crab-robot.md: 39 N at 0.5 m/s, 156 N at 1 m/s
    assert half.drag == pytest.approx(39.0, abs=0.5) and full.drag == pytest.approx(156, abs=1)
    assert half.friction == pytest.approx(0.5 * half.submerged_weight)
    closed = math.sqrt(0.5 * half.submerged_weight / full.drag)
    assert half.critical_sliding == pytest.approx(closed, abs=1e-4)
    # at the limit the drag is what the feet hold
    at = current_limit(crab, half.critical_sliding)
    assert at.drag == pytest.approx(at.friction, rel=1e-3)
    # mu scales it as sqrt(mu)
    low = current_limit(crab, 0.5, mu=0.2)
    assert low.critical_sliding == pytest.approx(closed * math.sqrt(0.4), abs=1e-4)


def test_restoring_moment_is_the_submerged_weight_times_its_lever(crab, half):
    model, data = crab.model, crab.model.createData()
    q = crab.standing_configuration()
    com = pin.centerOfMass(model, data, q).copy()
    records = hydrodynamics_from_geometry(model, crab.collision_model)
    volume = sum(r.volume for r in records)
    cob = sum((r.volume * np.asarray(data.oMi[r.joint].act(r.centre)) for r in records),
              np.zeros(3)) / volume
    g = 9.81
    mass = crab.total_mass
    point = (mass * com - 1025.0 * volume * cob) / (mass - 1025.0 * volume)
    feet = crab.foot_positions(q)
    a, b = feet[half.edge[0]][:2], feet[half.edge[1]][:2]
    u = (b - a) / np.linalg.norm(b - a)
    lever = abs(u[0] * (point[1] - a[1]) - u[1] * (point[0] - a[0]))
    assert half.submerged_weight == pytest.approx((mass - 1025.0 * volume) * g, rel=1e-6)
    assert half.restoring_moment == pytest.approx(half.submerged_weight * lever, rel=1e-6)
    # at the tipping limit the drag's moment about its edge is the restoring one
    at = current_limit(crab, half.critical_tipping)
    assert at.overturning_moment == pytest.approx(at.restoring_moment, rel=1e-3)
    assert half.limited_by == LimitedBy.SLIDING
    assert half.critical == half.critical_sliding < half.critical_tipping


def test_the_added_mass_is_every_links_water_turned_to_the_world(crab, half):
    # a body translating at v moves every link at v: the base's block of J^T M_A J is the
    # sum of the links' translational added masses, each turned from its joint's axes
    model, data = crab.model, crab.model.createData()
    q = crab.standing_configuration()
    pin.forwardKinematics(model, data, q)
    records = hydrodynamics_from_geometry(model, crab.collision_model)
    total = np.zeros((3, 3))
    for r in records:
        R = data.oMi[r.joint].rotation
        total += 1025.0 * R @ r.added_mass[:3, :3] @ R.T
    assert np.allclose(half.added_mass, np.diag(total), rtol=1e-9, atol=1e-9)
    assert min(half.added_mass) > 0.0  # the carapace moves water along every axis
    assert json.loads(json.dumps(half.as_dict()))["added_mass"] == list(half.added_mass)


def test_on_a_slope_the_feet_hold_the_weight_along_it(crab):
    for angle in (10.0, 30.0):
        still = current_limit(crab, 0.0, terrain=parse_terrain(f"slope:angle={angle}"))
        theta = math.radians(angle)
        assert still.normal_load == pytest.approx(still.submerged_weight * math.cos(theta))
        assert still.tangential == pytest.approx(still.submerged_weight * math.sin(theta))
        if math.tan(theta) < 0.5:  # inside the cone: it stands in still water
            assert still.critical_sliding > 0.0
        else:  # beyond it: it slides with no current at all
            assert still.critical_sliding == 0.0 and still.critical == 0.0


def test_a_robot_that_floats_has_no_footing():
    from uwrctl_pin.robot import example_robot

    limit = current_limit(example_robot("solo12"), 0.1)
    assert limit.submerged_weight < 0 and limit.limited_by == LimitedBy.FLOATING
    assert limit.critical == 0.0 and limit.friction == 0.0


def test_as_dict_is_json(half):
    data = json.loads(json.dumps(half.as_dict(), allow_nan=False))
    assert data["limited_by"] == "sliding" and data["edge"] == list(half.edge)


@pytest.mark.parametrize("kwargs, needle", [
    ({"speed": -1.0}, "speed must be a finite number >= 0"),
    ({"speed": math.nan}, "speed must be a finite number"),
    ({"speed": 0.5, "mu": 0.0}, "mu must be a finite number > 0"),
    ({"speed": 0.5, "density": 0.0}, "density must be a finite number > 0"),
    ({"speed": 0.5, "direction": (0.0, 0.0, 1.0)}, "direction must be a finite 3-vector"),
    ({"speed": 0.5, "feet": ("L1", "X9", "R1")}, "unknown leg 'X9'"),
    ({"speed": 0.5, "feet": ("L1", "R1")}, "three feet or more"),
])
def test_bad_input_is_named(crab, kwargs, needle):
    with pytest.raises(ParameterError, match=needle):
        current_limit(crab, **kwargs)


def test_info_prints_the_limit(cli):
    status, out, err = cli("info", "crab-robot", "--water", "seawater", "--current", "0,0.5")
    assert status == 0 and err == ""
    assert "critical current 0.72" in out and "(sliding)" in out
    assert "friction the feet can hold mu x 153.7 N = 76.9 N" in out
    status, out, _ = cli("info", "crab-robot", "--water", "seawater", "--current", "0.5",
                         "--json")
    assert status == 0
    assert json.loads(out)["current_limit"]["critical_sliding"] == pytest.approx(0.7016,
                                                                                abs=2e-4)


@pytest.mark.parametrize("args, needle", [
    (("crab-robot", "--current", "0.5"), "--current needs water"),
    (("crab-robot", "--water", "seawater", "--current", "x"), "--current: cannot read"),
    (("crab-robot", "--water", "seawater", "--mu", "0.5"), "--mu is the friction of"),
    (("crab-robot", "--water", "seawater", "--current", "0.5", "--mu", "-1"),
     "--mu must be a positive"),
    (("paper", "--current", "0.5"), "--current applies to a whole robot"),
])
def test_info_current_bad_input(cli, args, needle):
    status, out, err = cli("info", *args)
    assert status == 2 and out == ""
    assert err.startswith("uwrctl: error: ") and err.count("\n") == 1 and needle in err


def test_walk_warns_beyond_the_critical_current(cli, tmp_path):
    status, out, err = cli("walk", "crab-robot-walk", "--current", "0.8", "--duration", "0.3",
                           "--no-replay", "--out", tmp_path / "w")
    assert "uwrctl: warning: the current 0.8 m/s is beyond the robot's critical current " \
           "0.702 m/s" in err
    metrics = json.loads((tmp_path / "w" / "metrics.json").read_text())
    assert metrics["current_limit"]["beyond"] is True
    status, out, err = cli("walk", "crab-robot-walk", "--current", "0.3", "--duration", "0.3",
                           "--no-replay", "--out", tmp_path / "v")
    assert "warning: the current" not in err
