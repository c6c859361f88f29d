"""Walk metrics on synthetic arrays whose answers are known in closed form."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.exceptions import ParameterError, ShapeError
from uwrctl_pin.locomotion.clearance import LegClearance
from uwrctl_pin.locomotion.metrics import body_rpy, stance_phases, walk_metrics
from uwrctl_pin.robot import crab_robot

N = 201
T = 10.0


@pytest.fixture(scope="module")
def crab():
    return crab_robot()


def _t():
    return np.linspace(0.0, T, N)


def _q(crab, xy, z=0.3, rpy=None):
    """Configurations with the body at (x, y, z) and attitude rpy (n, 3), standing joints."""
    q = np.tile(crab.standing_configuration(), (len(xy), 1))
    q[:, :2] = xy
    q[:, 2] = z
    if rpy is not None:
        for row, angles in zip(q, rpy, strict=True):
            row[3:7] = pin.SE3ToXYZQUAT(pin.SE3(pin.rpy.rpyToMatrix(*angles), np.zeros(3)))[3:]
    return q


def _command(direction, speed, t, yaw_rate=0.0):
    return np.column_stack([speed * t * np.cos(direction), speed * t * np.sin(direction),
                            yaw_rate * t])


def test_straight_walk_at_constant_speed(crab):
    t = _t()
    command = _command(np.pi / 2, 0.1, t)  # sideways, crab-like
    q = _q(crab, np.column_stack([np.zeros(N), 0.09 * t]))  # 90 % of the speed
    m = walk_metrics(robot=crab, t=t, q=q, commanded=command)
    assert m.duration == pytest.approx(T)
    assert m.commanded_distance == pytest.approx(1.0)
    assert m.distance == pytest.approx(0.9)
    assert m.distance_ratio == pytest.approx(0.9)
    assert m.mean_speed == pytest.approx(0.09)
    assert m.lateral_drift == pytest.approx(0.0, abs=1e-12)
    assert m.lateral_drift_max == pytest.approx(0.0, abs=1e-12)
    assert m.position_drift == pytest.approx(0.1)
    assert m.heading_drift == pytest.approx(0.0, abs=1e-12)
    assert m.max_roll == pytest.approx(0.0, abs=1e-12)
    assert m.max_pitch == pytest.approx(0.0, abs=1e-12)


def test_lateral_and_heading_drift(crab):
    t = _t()
    command = _command(np.pi / 2, 0.1, t, yaw_rate=0.02)  # along +y, turning left
    # The body drifts to +x (the right of a +y command) by 5 mm/s and turns 10 % slower.
    q = _q(crab, np.column_stack([0.005 * t, 0.1 * t]),
           rpy=np.column_stack([np.zeros(N), np.zeros(N), 0.018 * t]))
    m = walk_metrics(robot=crab, t=t, q=q, commanded=command)
    assert m.distance_ratio == pytest.approx(1.0)
    assert m.lateral_drift == pytest.approx(-0.05)
    assert m.lateral_drift_max == pytest.approx(0.05)
    assert m.heading_drift == pytest.approx(-0.002 * T)
    assert m.heading_drift_max == pytest.approx(0.002 * T)


def test_heading_is_unwrapped_through_pi(crab):
    t = _t()
    yaw = 0.6 * t  # 6 rad: past pi and back round
    q = _q(crab, np.zeros((N, 2)), rpy=np.column_stack([np.zeros(N), np.zeros(N), yaw]))
    np.testing.assert_allclose(body_rpy(q)[:, 2], yaw, atol=1e-9)
    m = walk_metrics(robot=crab, t=t, q=q, commanded=_command(0.0, 0.0, t, yaw_rate=0.6))
    assert m.heading_drift == pytest.approx(0.0, abs=1e-9)
    assert m.distance_ratio is None  # a command in place has no direction
    assert m.position_drift == pytest.approx(0.0)


def test_known_roll_and_pitch(crab):
    t = _t()
    roll = 0.1 * np.sin(2 * np.pi * t / T)
    pitch = -0.2 * np.sin(np.pi * t / T)
    q = _q(crab, np.zeros((N, 2)), rpy=np.column_stack([roll, pitch, 0.3 * np.ones(N)]))
    m = walk_metrics(robot=crab, t=t, q=q)
    assert m.max_roll == pytest.approx(np.max(np.abs(roll)), rel=1e-9)
    assert m.max_pitch == pytest.approx(0.2, rel=1e-9)
    np.testing.assert_allclose(body_rpy(q), np.column_stack([roll, pitch, 0.3 * np.ones(N)]),
                               atol=1e-12)


def test_height_error_against_the_plan(crab):
    t = _t()
    q = _q(crab, np.zeros((N, 2)), z=0.3 + 0.02 * np.sin(2 * np.pi * t / T))
    plan = np.tile([0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0], (N, 1))
    m = walk_metrics(robot=crab, t=t, q=q, body_plan=plan)
    assert m.height_error_max == pytest.approx(0.02, rel=1e-4)
    assert m.height_error_rms == pytest.approx(0.02 / np.sqrt(2), rel=1e-2)
    # The command comes from the plan when not given: a plan standing still.
    assert m.commanded_distance == pytest.approx(0.0)


def _feet(crab, n=N):
    legs = crab.leg_names
    positions = np.zeros((n, len(legs), 3))
    force = np.zeros((n, len(legs), 3))
    stance = np.ones((n, len(legs)), dtype=bool)
    return legs, positions, force, stance


def test_foot_slip_per_stance_phase(crab):
    t = _t()
    legs, feet, force, stance = _feet(crab)
    force[..., 2] = 50.0
    half = N // 2
    # L1: two stance phases; it slides 1 cm in the first (in contact), none in the second.
    stance[half - 10:half + 10, 0] = False
    feet[:half - 10, 0, 0] = np.linspace(0.0, 0.01, half - 10)
    feet[half - 10:, 0, 0] = 0.01
    # L2 slides 3 cm while its stance is planned but it is off the ground (not a slip)...
    force[:, 1, 2] = 0.0
    feet[:, 1, 1] = np.linspace(0.0, 0.03, N)
    # ... and R1 slides 2 cm in swing (not a slip either), then stands still.
    stance[:50, 3] = False
    feet[:50, 3, 0] = np.linspace(0.0, 0.02, 50)
    feet[50:, 3, 0] = 0.02
    m = walk_metrics(robot=crab, t=t, q=_q(crab, np.zeros((N, 2))), foot_force=force,
                     foot_position=feet, stance=stance)
    l1 = m.leg("L1")
    assert l1.stance_phases == 2
    assert l1.slip_max == pytest.approx(0.01)
    assert l1.slip_mean == pytest.approx(0.005)
    assert m.leg("L2").stance_phases == 0 and m.leg("L2").slip_max == 0.0
    assert m.leg("R1").slip_max == 0.0
    assert m.slip_max == pytest.approx(0.01)
    # Phases: L1 2, L3 1, R1 1 (after its swing), R2 1, R3 1; only L1's first slid 1 cm.
    assert m.slip_mean == pytest.approx(0.01 / 6)
    # R1 touched through its swing (50 N): every swing sample of R1 touches.
    assert m.leg("R1").swing_contact_fraction == pytest.approx(1.0)
    assert m.swing_contact_fraction == pytest.approx(70 / N)  # R1's 50 + L1's 20 samples


def test_contact_force_distribution(crab):
    t = _t()
    legs, feet, force, stance = _feet(crab)
    weight = crab.total_mass * 9.81
    shares = np.array([0.1, 0.2, 0.1, 0.2, 0.1, 0.0])  # 70 % of the weight: buoyancy
    force[..., 2] = shares * weight
    force[::2, 0, 2] *= 2.0  # L1 carries twice as much every other sample
    stance[:, 5] = False  # R3 in swing, off the ground
    m = walk_metrics(robot=crab, t=t, q=_q(crab, np.zeros((N, 2))), foot_force=force,
                     stance=stance)
    l1_mean = 0.1 * weight * (1 + 101 / N)
    assert m.leg("L1").mean_normal_force == pytest.approx(l1_mean)
    assert m.leg("L1").max_normal_force == pytest.approx(0.2 * weight)
    assert m.leg("L2").weight_share == pytest.approx(0.2)
    total = l1_mean + 0.6 * weight
    assert m.support_ratio == pytest.approx(total / weight)
    assert m.leg("L2").load_share == pytest.approx(0.2 * weight / total)
    assert sum(leg.load_share for leg in m.legs) == pytest.approx(1.0)
    assert m.swing_contact_fraction == 0.0
    assert m.leg("R3").swing_contact_fraction == 0.0
    # A tilted ground: the normal force is the force along its normal.
    normal = np.tile([0.0, np.sin(0.2), np.cos(0.2)], (len(legs), 1))
    tilted = walk_metrics(robot=crab, t=t, q=_q(crab, np.zeros((N, 2))), foot_force=force,
                          ground_normal=normal)
    assert tilted.leg("L2").mean_normal_force == pytest.approx(0.2 * weight * np.cos(0.2))


def test_cost_of_transport_of_a_known_constant_power(crab):
    t = _t()
    nj = len(crab.joint_names)
    tau = np.zeros((N, nj))
    qdot = np.zeros((N, nj))
    tau[:, 4], qdot[:, 4] = 2.0, 0.5  # +1 W
    tau[:, 7], qdot[:, 7] = -3.0, 1.0  # 3 W absorbed: counted, |tau qdot|
    q = _q(crab, np.column_stack([np.zeros(N), 0.1 * t]))  # 1 m in 10 s
    m = walk_metrics(robot=crab, t=t, q=q, tau=tau, joint_velocity=qdot)
    assert m.energy == pytest.approx(4.0 * T)
    mg = crab.total_mass * np.linalg.norm(crab.gravity)
    assert m.cost_of_transport == pytest.approx(4.0 * T / (mg * 1.0))
    # The joint rates default to v's joint part.
    v = np.zeros((N, crab.nv))
    v[:, 6:] = qdot
    assert walk_metrics(robot=crab, t=t, q=q, tau=tau, v=v).energy == pytest.approx(40.0)
    still = walk_metrics(robot=crab, t=t, q=_q(crab, np.zeros((N, 2))), tau=tau,
                         joint_velocity=qdot)
    assert still.cost_of_transport is None and still.as_dict()["cost_of_transport"] is None


def test_leg_margins_and_envelopes(crab):
    t = _t()
    nj = len(crab.joint_names)
    bound = np.full((N, nj), 0.1)
    error = np.zeros((N, nj))
    error[0, :] = 0.5  # out at t = 0: the first tick does not count
    l2 = crab.legs["L2"].joint_index
    error[40, l2[1]] = -0.05  # L2 at half its envelope
    r3 = crab.legs["R3"].joint_index
    error[120, r3[2]] = 0.12  # R3 out of its envelope
    m = walk_metrics(robot=crab, t=t, q=_q(crab, np.zeros((N, 2))), error=error, bound=bound)
    assert m.leg("L1").margin == pytest.approx(1.0)
    assert m.leg("L1").envelope_kept
    assert m.leg("L2").margin == pytest.approx(0.5)
    assert m.leg("R3").margin == pytest.approx(-0.2)
    assert not m.leg("R3").envelope_kept
    assert m.margin == pytest.approx(-0.2)
    assert not m.envelope_kept
    error[120, r3[2]] = 0.0
    kept = walk_metrics(robot=crab, t=t, q=_q(crab, np.zeros((N, 2))), error=error,
                        bound=bound)
    assert kept.envelope_kept and kept.margin == pytest.approx(0.5)


def test_as_dict_is_json_and_clearance_is_included(crab):
    t = _t()[:11]
    n = len(t)
    q = _q(crab, np.column_stack([np.zeros(n), 0.1 * t]))
    clearance = LegClearance(crab)
    m = walk_metrics(robot=crab, t=t, q=q, commanded=_command(np.pi / 2, 0.1, t),
                     clearance=clearance, clearance_every=5)
    text = json.dumps(m.as_dict(), allow_nan=False)
    back = json.loads(text)
    assert back["distance_ratio"] == pytest.approx(1.0)
    assert back["legs"]["L1"]["margin"] is None
    assert m.clearance is not None and m.clearance.times.size == 3
    assert back["clearance"]["clearance_min"] == pytest.approx(
        clearance.minimum(crab.standing_configuration()), abs=1e-8)


def test_stance_phases_are_runs():
    assert stance_phases([0, 1, 1, 0, 1, 0, 0, 1]) == [(1, 3), (4, 5), (7, 8)]
    assert stance_phases([0, 0]) == []


def test_bad_input_names_the_array(crab):
    t = _t()
    q = _q(crab, np.zeros((N, 2)))
    with pytest.raises(ShapeError, match="foot_force"):
        walk_metrics(robot=crab, t=t, q=q, foot_force=np.zeros((N, 4, 3)))
    with pytest.raises(ShapeError, match="q must"):
        walk_metrics(robot=crab, t=t, q=q[:, :10])
    with pytest.raises(ShapeError, match="increasing"):
        walk_metrics(robot=crab, t=t[::-1], q=q)
    with pytest.raises(ShapeError, match="tau"):
        walk_metrics(robot=crab, t=t, q=q, tau=np.full((N, 18), np.nan))
    with pytest.raises(ParameterError, match="no leg 'X'"):
        walk_metrics(robot=crab, t=t, q=q, legs=["X"] * 6)
    with pytest.raises(ParameterError, match="contact_force"):
        walk_metrics(robot=crab, t=t, q=q, contact_force=-1.0)


def test_drift_along_the_current_and_in_place(crab):
    """A cross current along +x on a +y walk: the downstream drift is the body's x error."""
    t = _t()
    command = _command(np.pi / 2, 0.1, t)
    q = _q(crab, np.column_stack([0.02 * t, 0.1 * t]))  # swept 2 cm/s downstream
    m = walk_metrics(robot=crab, t=t, q=q, commanded=command, current=[0.5, 0.0, 0.0])
    assert m.current_drift == pytest.approx(0.02 * T)
    assert m.current_drift_max == pytest.approx(0.02 * T)
    assert m.lateral_drift == pytest.approx(-0.02 * T)  # the right of the command
    assert m.position_drift_max == pytest.approx(0.02 * T)
    # upstream is not drift away with the flow: its largest downstream value is 0 (t = 0)
    q_up = _q(crab, np.column_stack([-0.02 * t, 0.1 * t]))
    up = walk_metrics(robot=crab, t=t, q=q_up, commanded=command, current=[0.5, 0.0, 0.0])
    assert up.current_drift == pytest.approx(-0.02 * T) and up.current_drift_max == 0.0
    # no current: not measured; a command in place still has its position drift
    still = walk_metrics(robot=crab, t=t, q=q, commanded=command)
    assert still.current_drift is None and still.current_drift_max is None
    in_place = walk_metrics(robot=crab, t=t, q=_q(crab, np.column_stack([0.01 * t, 0 * t])),
                            commanded=np.zeros((N, 3)))
    assert in_place.distance_ratio is None
    assert in_place.position_drift_max == pytest.approx(0.01 * T)


def test_actuator_metrics_closed_forms(crab):
    """A square wave, a ramp and a joint at its limit: the figures an actuator reads."""
    from uwrctl_pin.locomotion.metrics import actuator_metrics

    dt, ticks = 1e-3, 3000
    nj = len(crab.joint_names)
    tau = np.zeros((ticks, nj))
    limits = crab.effort_limits()
    amplitude = 2.0
    tau[:, 0] = amplitude * np.where(np.arange(ticks) % 2, 1.0, -1.0)  # flips every tick
    rate = 20.0
    tau[:, 4] = rate * dt * np.arange(ticks)  # a ramp of 20 N m/s, to 60 N m
    tau[:, 7] = limits[7]  # held at its effort limit
    a = actuator_metrics(crab, tau, dt)
    first = crab.joint_names[0]
    assert a["joints"][first]["worst_window"] == pytest.approx(2 * amplitude / dt)
    assert a["joints"][first]["max_rate"] == pytest.approx(2 * amplitude / dt)
    assert a["joints"][first]["limit_ratio"] == pytest.approx(amplitude / limits[0])
    ramp = a["joints"][crab.joint_names[4]]
    assert ramp["max_rate"] == pytest.approx(rate) and ramp["worst_window"] == pytest.approx(rate)
    held = a["joints"][crab.joint_names[7]]
    assert held["limit_ratio"] == pytest.approx(1.0) and held["saturated"] == 1.0
    assert held["worst_window"] == 0.0
    leg = crab.leg_names[0]  # joint 0's leg: its window is its joints' summed variation
    assert a["legs"][leg]["worst_window"] == pytest.approx(2 * amplitude / dt)
    assert a["worst_window_leg"] == leg and a["max_rate_joint"] == first
    assert a["limit_ratio_joint"] == crab.joint_names[7] and a["ticks"] == ticks
    json.dumps(a, allow_nan=False)
    with pytest.raises(ShapeError, match="control_torque"):
        actuator_metrics(crab, tau[:, :3], dt)
    with pytest.raises(ParameterError, match="control_dt"):
        actuator_metrics(crab, tau, 0.0)


def test_a_planned_sway_is_not_drift_and_a_departure_from_it_is(crab):
    t = _t()
    command = _command(0.0, 0.05, t)  # a crawl along +x
    sway = 0.12 * np.sin(2 * np.pi * t / 2.0)  # the plan sways the body 12 cm sideways
    planned = _q(crab, np.column_stack([0.05 * t, sway]))
    plan = np.column_stack([planned[:, :3], planned[:, 3:7]])
    # the body follows its swaying plan exactly: no drift, the whole distance
    m = walk_metrics(robot=crab, t=t, q=planned, commanded=command, body_plan=plan)
    assert m.lateral_drift_max == pytest.approx(0.0, abs=1e-12)
    assert m.position_drift_max == pytest.approx(0.0, abs=1e-12)
    assert m.distance_ratio == pytest.approx(1.0)
    # judged against the command alone the sway would have been 12 cm of drift
    alone = walk_metrics(robot=crab, t=t, q=planned, commanded=command)
    assert alone.lateral_drift_max == pytest.approx(0.12, rel=1e-3)
    # a body 4 cm beside its swaying plan drifts 4 cm
    off = planned.copy()
    off[:, 1] += 0.04 * t / T
    m = walk_metrics(robot=crab, t=t, q=off, commanded=command, body_plan=plan)
    assert m.lateral_drift == pytest.approx(0.04) and m.lateral_drift_max == pytest.approx(0.04)
