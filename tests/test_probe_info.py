"""``uwrctl info --json`` and ``--gait``: the documented shape (docs/info.md), from the leg."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.cli import main
from uwrctl_pin.walking.foot import hip_origin, leg_with_foot


def _info(capsys, *argv: str) -> dict:
    assert main(["info", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_holds_the_leg_by_key(capsys):
    data = _info(capsys, "--robot", "solo12")
    leg = u.example_robot_leg("solo12")
    assert (data["format"], data["version"]) == ("uwrctl-info", 1)
    assert data["leg"]["p"] == leg.p and data["leg"]["name"] == leg.name
    assert [j["name"] for j in data["leg"]["joints"]] == list(leg.joint_names)
    for k, joint in enumerate(data["leg"]["joints"]):
        assert joint["lower"] == pytest.approx(leg.lower[k])
        assert joint["effort_limit"] == pytest.approx(leg.effort_limit[k])
    assert data["leg"]["total_mass"] == pytest.approx(leg.total_mass)
    assert math.fsum(link["mass"] for link in data["leg"]["links"]) \
        == pytest.approx(leg.total_mass)


def test_json_unbounded_limits_are_null_and_water_is_listed(capsys):
    data = _info(capsys, "--robot", "double_pendulum_continuous", "--water", "seawater")
    assert any(j["lower"] is None and j["type"] == "continuous" for j in data["leg"]["joints"])
    water = data["water"]
    assert water["density"] == 1025.0 and water["links"]
    g = 9.81
    for link in water["links"]:
        assert link["buoyancy"] == pytest.approx(1025.0 * link["volume"] * g, rel=1e-3)
        assert np.asarray(link["added_mass"]).shape == (6, 6)


def test_gait_names_the_frame_the_hip_and_the_default_centre(capsys):
    data = _info(capsys, "uwr_leg_3link", "--gait", "step=0.05")
    gait = data["gait"]
    leg = u.bundled_leg("uwr_leg_3link")
    foot_leg, foot = leg_with_foot(leg, None)
    assert gait["foot"] == foot == "tip" and gait["foot_added"] is True
    assert gait["foot_joint"] == leg.joint_names[-1]
    assert gait["hip_origin"] == pytest.approx(hip_origin(foot_leg))
    assert gait["center_default"] is True and gait["refused"] is None
    # the centre is the one the run's reference walks around
    from uwrctl_pin.scenario.sections.walking import parse_gait

    reference = parse_gait({"step": 0.05}, "test").gait_reference(leg)
    assert gait["center"] == pytest.approx(reference.path.center.tolist())
    assert gait["speed"] == pytest.approx(0.05 / 0.6)
    basis = np.asarray(gait["motion_basis"])
    assert basis.shape == (3, 3) and np.allclose(basis @ basis.T, np.eye(3), atol=1e-12)


def test_a_given_centre_is_said_and_an_unwalkable_path_is_explained(capsys):
    data = _info(capsys, "paper", "--gait", "step=0.05,center=1.5:0:0")
    gait = data["gait"]
    assert gait["center_default"] is False and gait["refused"]
    assert "cannot reach" in gait["refused"] and len(gait["motion_basis"]) == 2
    assert main(["info", "paper", "--gait", "step=0.05,center=1.5:0:0"]) == 0
    text = capsys.readouterr().out
    assert "gait: foot frame 'tip'" in text and "hip frame: origin" in text
    assert "cannot walk it:" in text
    # the default centre is the leg's own stance (issue 22), which the paper leg can walk
    assert main(["info", "paper", "--gait", "step=0.05"]) == 0
    text = capsys.readouterr().out
    assert "default: the leg's own stance" in text and "cannot walk it:" not in text


def test_foot_without_gait_is_refused(capsys):
    assert main(["info", "paper", "--foot", "tip"]) == 2
    assert "give --gait too" in capsys.readouterr().err
