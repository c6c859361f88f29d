"""Any leg walks: every leg of every legged robot of example-robot-data, on the loaded rig.

The stance (the gait's centre), the rig's load and its stop come from the leg itself
(``gait/stance.py``), never from the crab leg's numbers (issue #22: a quadruped leg lost its
knee envelope in 2.4 s on the rig with the crab-sized defaults). Each leg walks 10 gait
cycles (period 0.3 s; 0.4 s in water, 0.5 s for a leg that floats strongly) on the
treadmill seabed with both PPTSMC laws, in air and in seawater.

By default one leg per robot (its default leg: the front-left) runs, in both media with both
laws; the other legs are the ``slow`` matrix, run only with ``pytest -m slow``. A leg that
cannot walk is refused by name before its run (tested below on legs made unable).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.exceptions import WorkspaceError
from uwrctl_pin.legs.robots import EXAMPLE_ROBOTS
from uwrctl_pin.scenario.spec import parse_scenario, run_scenario
from uwrctl_pin.walking import FootIK, foot_task_basis, hip_origin, leg_with_foot
from uwrctl_pin.walking.stance import (
    MIN_CONDITIONING,
    default_stance,
    leg_length,
    stance_gait,
    stance_load,
)

#: Gait period per medium [s]: slower in water, where drag grows with the speed squared and
#: the added mass adds to a light leg's inertia (0.3 s in water: the "quadruped" FL knee
#: left the integral law's envelope in 1.7 s).
PERIODS = {"air": 0.3, "seawater": 0.4}
#: A leg displacing more than this many times its own mass walks at SLOW_PERIOD in water:
#: only "quadruped" (plain cylinders, 0.19 kg displacing 0.71 kg, 3.7x; next is anymal at
#: 2.1x), whose hind knees left their envelope at 0.4 s (2.7 s nonsingular, 3.1 s
#: integral) and keep it at 0.5 s, with margins of only 0.02.
FLOATING, SLOW_PERIOD = 3.0, 0.5


def _period(leg, medium: str) -> float:
    if medium == "air":
        return PERIODS["air"]
    displaced = 1025.0 * sum(r.volume for r in hydrodynamics_from_geometry(
        leg.model, leg.collision_model))
    return SLOW_PERIOD if displaced > FLOATING * leg.total_mass else PERIODS[medium]
LEGGED = {name: entry.legs for name, entry in EXAMPLE_ROBOTS.items() if entry.legs}
FIRST = [(robot, legs[0]) for robot, legs in LEGGED.items()]
OTHERS = [(robot, joints) for robot, legs in LEGGED.items() for joints in legs[1:]]


def _id(case):
    robot, joints = case
    return f"{robot}-{joints[0]}"


@functools.cache
def _leg(robot: str, joints: tuple[str, ...], geometry: bool):
    return u.example_robot_leg(robot, joints=list(joints), geometry=geometry)


def _scenario(robot, joints, controller, medium):
    leg = _leg(robot, joints, medium == "seawater")
    period = _period(leg, medium)
    gait = stance_gait(_stance(robot, joints), period=period)
    data = {
        "name": f"walk-{robot}", "leg": {"robot": robot, "joints": list(joints)},
        "initial": {"q": [0.0] * leg.p},
        "reference": {"amplitude": 0.0, "frequency": 1.0},
        "performance": {"b1": 0.15, "b2": 1.0, "b3": 0.05},
        "disturbance": {"type": "none"},
        "simulation": {"duration": 10 * period, "dt": 0.001, "substeps": 2},
        # no center, no load, no stop: the leg's own (the step and height scale with it)
        "gait": {"step": gait.step, "height": gait.height, "period": period, "nodes": 120},
        "contact": {}, "rig": {},
        "controller": {"name": controller, "switching": "tanh"},
    }
    if medium == "seawater":
        data["water"] = {"preset": "seawater"}
        data["rig"]["buoyancy"] = 0.5
    # the leg, loaded once (the meshes only where the water reads them)
    scenario = dataclasses.replace(parse_scenario(data, "<walk>"), leg=leg)
    reference = scenario.world["gait"].gait_reference(scenario.build_leg())
    q0, v0 = reference.evaluate(0.0)[:2]
    return dataclasses.replace(scenario, q0=q0, v0=v0)


def _walk(robot, joints, controller, medium):
    scenario = _scenario(robot, joints, controller, medium)
    result = run_scenario(scenario)
    m = result.metrics
    lost = [e.to_dict() for e in result.events if e.kind == "tracking_lost"]
    assert m["completed"] and not m["bound_violated"], (robot, joints, lost)
    assert m["gait_cycles"] >= 10 - 1e-9
    assert m["min_margin"] > 0
    # The foot follows its path: within 5 % of the stance depth in air, 8 % in water, where a
    # floating leg's foot hovers above it (the quadruped leg: 13 mm at 0.24 m).
    depth = _stance_depth(robot, joints)
    assert m["foot_stance_rms"] < (0.05 if medium == "air" else 0.08) * depth
    if medium == "air":
        # It walked: the foot pressed on the seabed in the stance of every cycle.
        stance = result.extras["foot_stance"] > 0
        touching = result.extras["contact_normal_force"][:, 0] > 0
        cycles = np.floor((result.t + 1e-9) / PERIODS["air"]).astype(int)
        assert len(set(cycles[stance & touching])) >= 9, (robot, joints)
    else:
        # The water acts on the leg: buoyancy on the slider (the whole leg's rho g V). Legs
        # built for air displace about their own mass (solo12 FL: 0.346 kg for 0.335 kg):
        # under the unmodelled buoyancy a foot may hover over the seabed while the body rests
        # on the rig's stop, so touching is not asked here, only the envelope.
        assert np.min(result.extras["water_buoyancy"][:, 0]) > 0


@functools.cache
def _stance(robot, joints):
    return default_stance(_leg(robot, joints, False))


def _stance_depth(robot, joints):
    return _stance(robot, joints).depth


@pytest.mark.parametrize("medium", ["air", "seawater"])
@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
@pytest.mark.parametrize("case", FIRST, ids=_id)
def test_each_robots_default_leg_walks_ten_cycles(case, controller, medium):
    _walk(*case, controller, medium)


@pytest.mark.slow
@pytest.mark.parametrize("medium", ["air", "seawater"])
@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
@pytest.mark.parametrize("case", OTHERS, ids=_id)
def test_every_other_leg_walks_ten_cycles(case, controller, medium, request):
    # The project's suite runs `slow` tests by default; this matrix (136 runs, about 3 CPU
    # minutes) only when asked for: pytest -m slow.
    if "slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("the other legs walk with -m slow (136 runs, ~3 CPU min)")
    _walk(*case, controller, medium)


def test_the_matrix_covers_the_legged_robots():
    assert {"solo12", "solo", "hyq", "anymal", "anymal_c", "go1", "go2", "a1", "b1",
            "laikago", "bolt", "quadruped"} <= set(LEGGED)
    assert len(FIRST) + len(OTHERS) == sum(len(legs) for legs in LEGGED.values()) >= 46


# ---------------------------------------------------------------------- the stance itself
def test_leg_length_is_the_stretched_chain():
    # The paper leg: two 1 m links, the tip at the far end of the second.
    assert leg_length(u.paper_leg()) == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("case", FIRST, ids=_id)
def test_the_default_stance_is_below_the_hip_within_limits(case):
    leg = _leg(*case, False)
    stance = _stance(*case)
    foot_leg, foot = leg_with_foot(leg)
    ik = FootIK(foot_leg, foot, foot_task_basis(foot_leg, foot), hip_origin(foot_leg))
    np.testing.assert_allclose(ik.foot(stance.posture), stance.center, atol=1e-9)
    assert stance.center[2] == pytest.approx(-stance.depth, abs=1e-9)
    assert stance.depth == pytest.approx(stance.fraction * leg_length(leg), rel=1e-12)
    assert 0.5 <= stance.fraction <= 0.85
    assert np.all(stance.posture >= leg.lower - 1e-9)
    assert np.all(stance.posture <= leg.upper + 1e-9)
    assert ik.conditioning(stance.posture) >= MIN_CONDITIONING


@pytest.mark.parametrize("case", FIRST, ids=_id)
def test_the_rig_load_is_what_a_quarter_of_the_effort_holds(case):
    leg = _leg(*case, False)
    stance = _stance(*case)
    load = stance_load(leg, stance)
    assert 0 < load <= 2.0 * leg.total_mass + 1e-12
    # Static check with Pinocchio: the foot carrying (load + leg) g, plus the leg's gravity.
    import pinocchio as pin

    foot_leg, foot = leg_with_foot(leg)
    model, data = foot_leg.model, foot_leg.model.createData()
    J = pin.computeFrameJacobian(model, data, foot_leg.configuration(stance.posture),
                                 model.getFrameId(foot), pin.LOCAL_WORLD_ALIGNED)[:3]
    weight = (load + leg.total_mass) * 9.81
    torque = np.abs(J[2] * weight) + np.abs(leg.gravity_torque(stance.posture))
    use = np.max(torque / leg.effort_limit)
    if load < 2.0 * leg.total_mass - 1e-12:  # not capped: the weakest joint at a quarter
        assert use == pytest.approx(0.25, rel=1e-9)
    else:
        assert use <= 0.25 + 1e-12


# ---------------------------------------------------------------------- named refusals
def test_a_leg_too_weak_for_its_own_weight_is_refused_by_name():
    leg = _leg("go1", EXAMPLE_ROBOTS["go1"].legs[0], False)
    weak = leg.copy()
    weak.effort_limit = np.full(leg.p, 0.01)
    with pytest.raises(WorkspaceError, match="FL_(hip|thigh|calf)_joint.*effort limit"):
        stance_load(weak, default_stance(weak))


def test_a_leg_with_no_stance_below_its_hip_is_refused_by_name():
    leg = _leg("go1", EXAMPLE_ROBOTS["go1"].legs[0], False)
    stiff = leg.copy()
    # The knee locked nearly straight and the thigh pointing forward: no foot below the hip.
    stiff.lower = np.array([-0.01, 2.5, -0.95])
    stiff.upper = np.array([0.01, 2.6, -0.9])
    with pytest.raises(WorkspaceError, match=r"leg 'go1' has no stance .* length"):
        default_stance(stiff)


def test_an_unreachable_step_is_refused_before_the_run():
    data = {
        "name": "too-long", "leg": {"robot": "go1"},
        "initial": {"q": [0.0] * 3}, "reference": {"amplitude": 0.0, "frequency": 1.0},
        "simulation": {"duration": 1.0, "dt": 0.001},
        "gait": {"step": 2.0, "height": 0.02, "period": 0.5}, "contact": {}, "rig": {},
    }
    with pytest.raises(WorkspaceError, match="go1.*stance"):
        run_scenario(parse_scenario(data, "<too-long>"))


def test_a_leg_with_a_vertical_first_axis_stands_its_foot_out_from_the_axis():
    # The crab leg's coxa turns about z: a foot on that axis is a singularity, so the stance
    # stands it out at half the neutral (stretched) foot's reach, 0.315 m of 0.63 m.
    leg = u.bundled_leg("uwr_leg_3link")
    stance = default_stance(leg)
    assert stance.outward == 0.5
    assert stance.center[0] == pytest.approx(0.5 * 0.63, abs=1e-9)
    assert stance.center[2] == pytest.approx(-stance.depth, abs=1e-9)
    assert stance.conditioning >= MIN_CONDITIONING
