"""Posture into the current (locomotion/posture.py; issue 34, item 4).

The postured configuration keeps every foot where it stood and turns the body as
documented; the crab leaning into a current along x presses its feet harder by the
carapace's plate lift and its critical current rises; and the robot plant draws the same
line: between the level and the leaned critical currents the level stand slides and the
leaned one holds.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin import cli
from uwrctl_pin.exceptions import ParameterError, UwrctlError, WorkspaceError
from uwrctl_pin.locomotion.posture import (
    Posture,
    posture_into_current,
    postured_configuration,
)
from uwrctl_pin.robot import crab_robot
from uwrctl_pin.scenario.robot_walk import load_robot_scenario, run_robot_stand

LEAN = math.radians(20.0)


@pytest.fixture(scope="module")
def crab():
    return crab_robot()


@pytest.fixture(scope="module")
def study(crab):
    return posture_into_current(crab, (1.0, 0.0, 0.0))


def test_the_posture_keeps_the_feet_and_leans_the_upstream_edge_down(crab):
    q0 = crab.standing_configuration()
    posture = Posture(lean=LEAN, lower=0.02, widen=0.01)
    q = postured_configuration(crab, posture, (1.0, 0.0, 0.0), q0)
    before, after = crab.foot_positions(q0), crab.foot_positions(q)
    for name, p in before.items():
        out = np.array([p[0] - q0[0], p[1] - q0[1], 0.0])
        expected = p + 0.01 * out / np.linalg.norm(out)
        np.testing.assert_allclose(after[name], expected, atol=1e-8)
    assert q[2] == pytest.approx(q0[2] - 0.02, abs=1e-12)
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    # the current flows along +x: the upstream edge (-x) is lowered by the lean
    assert (R @ [-1.0, 0.0, 0.0])[2] == pytest.approx(-math.sin(LEAN), abs=1e-12)
    assert (R @ [0.0, 1.0, 0.0])[2] == pytest.approx(0.0, abs=1e-12)


def test_a_posture_out_of_reach_and_bad_input_are_named(crab):
    with pytest.raises(WorkspaceError, match="leg '"):
        postured_configuration(crab, Posture(lean=math.radians(80.0)), (1.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match="direction"):
        postured_configuration(crab, Posture(), (0.0, 0.0, 1.0))
    with pytest.raises(ParameterError, match="lean"):
        postured_configuration(crab, Posture(lean=math.nan), (1.0, 0.0, 0.0))
    assert issubclass(WorkspaceError, UwrctlError)


def test_leaning_presses_the_feet_by_the_lift_and_raises_the_critical_current(study):
    level, best = study.level, study.best
    assert level.critical == pytest.approx(0.7016, abs=5e-4)  # docs/crab-robot.md
    # the lean within the walks' tilt target (10 deg) less a step: 7.5 deg at most
    assert 0.0 < best.posture.lean <= math.radians(7.5) + 1e-12
    assert best.limit.lift < -0.5  # pressed down at 0.5 m/s
    assert best.limit.normal_load > level.limit.normal_load + 0.5
    # Sliding binds both, drag and lift quadratic in the speed (evaluated at 0.5 m/s):
    # mu (W_sub - L v^2) = D v^2 at v_c^2 = mu W_sub / (D + mu L), D and L per (m/s)^2.
    for entry in (level, best):
        lim = entry.limit
        closed = math.sqrt(lim.mu * lim.submerged_weight
                           / ((lim.drag + lim.mu * lim.lift) / lim.speed ** 2))
        assert entry.critical == pytest.approx(closed, abs=2e-4)
    assert 0.005 < study.gain < 0.05
    assert study.as_dict()["best"]["lean_deg"] == pytest.approx(7.5)
    # leaning further (20 deg, past the tilt target) presses harder: +2.9 %
    steep = posture_into_current(crab_robot(), (1.0, 0.0, 0.0),
                                 leans=(0.0, LEAN), lowers=(0.0,), widens=(0.0,))
    assert steep.gain > study.gain and steep.best.limit.lift < best.limit.lift


def _stand(crab_posture, current):
    """30 s of HoldPlan in crab-robot-walk's plant and laws; the body's planar drift [m]."""
    sc = load_robot_scenario("crab-robot-walk").replace(speed=0.0, duration=30.0,
                                                        current=(current, 0.0, 0.0))
    run = run_robot_stand(sc, crab_posture)
    assert run.kept
    return float(np.linalg.norm(run.q[-1, :2] - run.q[0, :2]))


def test_the_plant_holds_the_leaned_stand_where_the_level_one_slides(study):
    # Between the two critical currents (0.702 and 0.710 m/s): 0.6 % over the level one.
    current = 0.5 * (study.level.critical + study.best.critical)
    level = _stand(Posture(), current)
    leaned = _stand(study.best.posture, current)
    assert level > 0.05  # swept downstream (138 mm in 30 s, docs/crab-robot/posture.md)
    assert leaned < 0.015  # held (7.0 mm in 30 s)


def test_info_prints_the_posture_and_its_options_are_checked(capsys):
    assert cli.main(["info", "crab-robot", "--water", "seawater", "--current", "0.5",
                     "--posture", "--json"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["posture"]["best"]["critical"] > data["posture"]["level"]["critical"]
    assert cli.main(["info", "crab-robot", "--water", "seawater", "--posture"]) == 2
    assert "--posture adapts the posture to --current" in capsys.readouterr().err


def test_a_robot_that_floats_has_no_posture_gain():
    # solo12 floats in seawater: critical current 0, the gain undefined and said so
    from uwrctl_pin.robot import example_robot

    study = posture_into_current(example_robot("solo12"), (1.0, 0.0, 0.0),
                                 leans=(0.0, LEAN), lowers=(0.0,), widens=(0.0,))
    assert study.level.critical == 0.0 and math.isnan(study.gain)
    assert study.as_dict()["gain"] is None
    assert "floats" in study.summary() and "ballast" in study.summary()

