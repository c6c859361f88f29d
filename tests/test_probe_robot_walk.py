"""Regression tests of issue 32's robot-walk defects (A, B): each defect's class, by one test.

Unbounded work refused up front (a speed no leg can step at, too many legs for the
compiled engine), and verdicts that never hide a failure: a dt no run can hold, a run that
diverges on its first tick or through a non-finite torque (a diverged result, exit 1, its
folder written), a distance share not judged on a ~0 m command, continuous joints.
"""

from __future__ import annotations

import json
import time

import pytest

from uwrctl_pin.exceptions import ScenarioError
from uwrctl_pin.locomotion.loop import StopReason
from uwrctl_pin.scenario.robot_walk import (
    MIN_JUDGED_DISTANCE,
    FailureReason,
    load_robot_scenario,
    run_robot_walk,
)


def _walk(**changes):
    return load_robot_scenario("crab-robot-walk").replace(**changes)


def test_a_run_that_diverges_on_its_first_tick_is_a_diverged_result(cli, tmp_path):
    """--current 1e6: one log row; was `t must hold at least 2 increasing times` (exit 2)."""
    out = tmp_path / "out"
    status, stdout, stderr = cli("walk", "crab-robot-walk", "--duration", "1.2", "--current",
                                 "1e6", "--no-replay", "--out", out)
    assert status == 1, stderr
    assert "(diverged)" in stdout and "missed: diverged" in stdout
    # the one line on stderr: 1e6 m/s is far beyond the robot's critical current
    assert stderr.startswith("uwrctl: warning: the current 1e+06 m/s is beyond") \
        and stderr.count("\n") == 1
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["stop"] == "diverged" and metrics["kept"] is False


def test_a_non_finite_torque_is_a_diverged_result_on_both_engines():
    """kappa = 1e308: was `non-finite torque` (exit 2, no folder); now a diverged run."""
    scenario = _walk(duration=1.1, gains={"nonsingular": {"kappa": 1e308}})
    stops = []
    for engine in ("compiled", "python"):
        outcome = run_robot_walk(scenario, clearance_every=0, engine=engine)
        run = outcome.run
        assert run.stop == StopReason.DIVERGED and not run.kept and not outcome.success
        assert outcome.reasons[0] == FailureReason.DIVERGED
        assert any("diverged" in e and "non-finite torque" in e for e in run.events)
        stops.append((run.ended_at, run.stopped_leg))
    assert stops[0] == stops[1]  # the same tick, the same leg


def test_a_near_zero_command_is_not_judged_as_a_share():
    """A walk ending in its speed ramp: -0.002 m of 0.000 m was judged -628 %, fall-behind."""
    outcome = run_robot_walk(_walk(duration=0.3), clearance_every=0)
    m = outcome.metrics
    assert m["commanded_distance"] < MIN_JUDGED_DISTANCE and m["distance_judged"] is False
    assert m["distance_note"].startswith("not judged: commanded distance")
    assert FailureReason.FALL_BEHIND not in outcome.reasons and outcome.success
    assert m["distance"] is None or abs(m["distance"]) < 0.01  # the absolute distance kept


@pytest.mark.parametrize("toml, needle", [
    ("duration = 1.5\ndt = 2.0\n", "dt is not shorter than the duration"),
    ("duration = 1e-6\n", "duration = 1e-06 s at dt = 0.001 s"),
    ("duration = 0.005\n", "the run holds 5 ticks"),
    # a step count given that cannot hold the contact (derived, it would be 7 steps)
    ("duration = 1.2\ndt = 0.03\nsubsteps = 1\n", "RK4 step of 0.03 s, beyond the 0.023 s"),
])
def test_a_dt_no_run_can_hold_or_integrate_is_refused_up_front(cli, tmp_path, toml, needle):
    """dt = 2 s on a 1.5 s walk ran one tick, 5,546 km away, judged "end", kept."""
    path = tmp_path / "x.toml"
    path.write_text('name = "x"\n' + toml)
    out = tmp_path / "out"
    status, stdout, stderr = cli("walk", path, "--no-replay", "--out", out)
    assert status == 2 and stdout == "" and not out.exists()
    assert stderr.startswith("uwrctl: error: ") and stderr.count("\n") == 1
    assert needle in stderr


def test_simulate_robot_refuses_a_dt_beyond_its_duration():
    """simulate_robot(..., 1.2, dt=5.0) returned an empty run."""
    from uwrctl_pin.control import NonsingularPPTSMC
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.exceptions import ParameterError
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.loop import simulate_robot
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.plants.robot_plant import RobotPlant
    from uwrctl_pin.robot import crab_robot

    robot, terrain = crab_robot(geometry=False), FlatTerrain()
    plant = RobotPlant.from_robot(robot, terrain=terrain)
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, 0.2, grid=0.02)
    laws = {leg: NonsingularPPTSMC(robot.leg(leg)) for leg in robot.legs}
    for dt in (5.0, 0.2, 0.05):
        with pytest.raises(ParameterError, match="a run needs at least 10 ticks"):
            simulate_robot(robot, plan, laws, plant, 0.2, dt=dt)


def _crab_run(continuous: bool, duration: float = 0.4):
    """The crab (coxae continuous or revolute) walking ``duration`` s on the Python loop."""
    import re

    from uwrctl_pin.control import NonsingularPPTSMC
    from uwrctl_pin.control.performance import ExponentialPerformance
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.loop import simulate_robot
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.plants.robot_plant import RobotPlant
    from uwrctl_pin.robot.bundled import CRAB_STANDING_ANGLES, bundled_robot_urdf
    from uwrctl_pin.robot.robot import load_robot
    from uwrctl_pin.scenario.robot_walk import ROBOT_GAINS

    text = bundled_robot_urdf("crab_robot").read_text()
    if continuous:
        text = re.sub(r'(_coxa_yaw" type=")revolute', r"\1continuous", text)
    robot = load_robot(text, geometry=False, standing_angles=CRAB_STANDING_ANGLES,
                       name="crab")
    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(robot, terrain=terrain)
    plan = plan_walk(robot, RobotGait(), BodyCommand(), terrain, duration, grid=0.02,
                     settle=0.1)
    laws = {leg: NonsingularPPTSMC(robot.leg(leg),
                                   performance=ExponentialPerformance(0.3, 1.0, 0.03),
                                   **ROBOT_GAINS["nonsingular"]) for leg in robot.legs}
    return robot, simulate_robot(robot, plan, laws, plant, duration, engine="python")


def test_continuous_joints_are_read_as_angles_not_cosines():
    """A robot with continuous joints failed at t = 0: |e| = 1, its cos read as the angle."""
    robot, run = _crab_run(True)
    assert robot.nq == robot.nv + 7  # six (cos, sin) pairs
    _, same = _crab_run(False)
    assert run.stop == same.stop == StopReason.END
    assert abs(run.error - same.error).max() < 1e-5
    assert all(abs(run.margin[leg] - same.margin[leg]) < 1e-5 for leg in run.legs)


def test_a_speed_no_leg_can_step_at_is_refused_at_once(cli, tmp_path):
    """speed = 1e9 worked 91-129 s (10 GB: the terrain sampled along a 3e8 m swing)."""
    path = tmp_path / "x.toml"
    path.write_text('name = "x"\nduration = 1.5\nspeed = 1e9\n')
    began = time.perf_counter()
    status, stdout, stderr = cli("walk", path, "--no-replay", "--out", tmp_path / "out")
    assert time.perf_counter() - began < 30.0
    assert status == 2 and stdout == "" and stderr.count("\n") == 1
    assert "command speed 1e+09 m/s" in stderr and "beyond its reach 0.7 m" in stderr


@pytest.mark.parametrize("period, needle", [
    (0.01, "a swing of (1 - duty) x period = 0.004 s holds 4 ticks"),
    (0.05, "needs its foot at 11.52 m/s, more than the 6.56 m/s its joints' velocity"),
])
def test_a_step_frequency_no_leg_can_follow_is_refused_before_the_plan(period, needle):
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.exceptions import WorkspaceError
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.robot import crab_robot

    with pytest.raises(WorkspaceError) as caught:
        plan_walk(crab_robot(geometry=False), RobotGait(period=period), BodyCommand(),
                  FlatTerrain(), 3.0, grid=0.02, settle=1.0, dt=1e-3)
    assert needle in str(caught.value)


def test_the_work_of_a_robot_run_is_estimated_against_the_limits():
    from uwrctl_pin import limits
    from uwrctl_pin.exceptions import ParameterError

    crab = dict(legs=6, joints=18, nq=25, nv=24, log_every=10)
    estimate = limits.check_robot_run(30_000, 1, **crab)  # a 30 s crab walk
    assert estimate["joint_steps"] == 5.4e5 and estimate["log_bytes"] < 1e8
    with pytest.raises(ParameterError, match="joint steps, more than the limit 1e"):
        limits.check_robot_run(1e9, 1, **crab)
    with pytest.raises(ParameterError, match="of memory"):
        limits.check_robot_run(5e7, 1, legs=6, joints=18, nq=25, nv=24, log_every=1)
    with pytest.raises(ParameterError, match="of memory"):
        limits.check_robot_run(10, 1, legs=10**6, joints=18, nq=25, nv=24, log_every=1)


def test_a_robot_of_many_legs_is_not_compiled_for_minutes():
    """A 50-leg robot was still compiling the loop after 120 s: beyond MAX_COMPILED_LEGS
    the compiled engine is refused before it compiles, and "auto" runs the Python loop."""
    import re

    from uwrctl_pin.control import NonsingularPPTSMC
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.exceptions import EngineUnavailableError
    from uwrctl_pin.limits import MAX_COMPILED_LEGS
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.loop import simulate_robot
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.plants.robot_plant import RobotPlant
    from uwrctl_pin.robot.bundled import CRAB_STANDING_ANGLES, bundled_robot_urdf
    from uwrctl_pin.robot.robot import load_robot

    text = bundled_robot_urdf("crab_robot").read_text()
    first, last = text.index("  <!-- leg L1 -->"), text.rindex("</robot>")
    legs = text[first:last]
    copies = []
    for k in range(2, 4):  # 18 legs: the crab's six, and two copies further back
        copy = re.sub(r"\b([LR][123])_", rf"\g<1>k{k}_", legs)
        copy = re.sub(r'(<origin xyz=")(-?[0-9.]+)( -?0\.18 0")',
                      lambda m, k=k: f"{m[1]}{float(m[2]) - 0.5 * (k - 1)}{m[3]}", copy)
        copies.append(copy)
    robot = load_robot(text[:last] + "".join(copies) + text[last:], geometry=False,
                       standing_angles=CRAB_STANDING_ANGLES, name="crab18")
    assert len(robot.legs) == 18 > MAX_COMPILED_LEGS
    terrain = FlatTerrain()
    plant = RobotPlant.from_robot(robot, terrain=terrain)
    plan = plan_walk(robot, RobotGait(), BodyCommand(speed=0.0), terrain, 0.02, grid=0.01)
    laws = {leg: NonsingularPPTSMC(robot.leg(leg)) for leg in robot.legs}
    with pytest.raises(EngineUnavailableError, match="a robot of 18 legs"):
        simulate_robot(robot, plan, laws, plant, 0.02, engine="compiled")
    run = simulate_robot(robot, plan, laws, plant, 0.02)
    assert run.info["engine"] == "python" and run.stop == StopReason.END


def test_drift_and_heading_are_targets():
    """A walk swept sideways cannot pass on its distance alone (issue 34, item 2)."""
    from uwrctl_pin.scenario.robot_walk import WalkTargets, drift

    targets = WalkTargets()
    assert targets.drift_limit(3.0) == pytest.approx(0.15)  # 5 % of 3 m
    assert targets.drift_limit(0.5) == pytest.approx(0.1)   # the floor
    assert targets.drift_limit(None) == pytest.approx(0.1)
    walked = {"commanded_distance": 2.0, "lateral_drift_max": 0.04, "current_drift_max": 0.3,
              "position_drift_max": 0.5}
    assert drift(walked) == pytest.approx(0.3)  # downstream beats lateral
    # a command in place judges the position drift too; a walk does not (its along-command
    # error is the distance's share)
    assert drift(dict(walked, commanded_distance=0.0)) == pytest.approx(0.5)
    assert drift({"commanded_distance": 2.0, "current_drift_max": -0.2}) == 0.0
    with pytest.raises(ScenarioError, match="targets.drift_share"):
        WalkTargets(drift_share=0.0)
    with pytest.raises(ScenarioError, match="targets.max_heading_deg"):
        WalkTargets(max_heading_deg=-1.0)
