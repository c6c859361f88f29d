"""One short walk per robot and gait (issue 33, item 5); the whole matrix with -m slow.

Every legged robot of example-robot-data, the hexapod of ``tests/data/hexa.urdf`` (legs
horizontal at its zero pose) and the crab, each in its statically stable gait (the wave: a
crawl on four legs) and its dynamic one (the tripod: the trot on four legs), with the body
layer, from the scenario's defaults otherwise (the derived standing, plant steps, sway,
period and gains): a second of standing and the first steps keep the body level and the
feet carry the submerged weight; every robot keeps every envelope there. The 30 s matrix
judged on the walk's targets (``-m slow``), the nonsingular law: every one meets them but
the one of :data:`FAILING` (docs/robots.md, "Every robot walks"); the integral law's are
in that table.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from uwrctl_pin.effects.current_limit import current_limit
from uwrctl_pin.scenario.body import BodySpec
from uwrctl_pin.scenario.robot_walk import RobotWalkScenario, run_robot_walk

HEXA = str(Path(__file__).parent / "data" / "hexa.urdf")
QUADRUPEDS = ["solo12", "go1", "a1", "anymal", "anymal_c", "hyq"]
ROBOTS = QUADRUPEDS + [HEXA, "crab-robot"]
GAITS = ["wave", "tripod"]
#: Robots whose collision geometry displaces more water than their mass: they float in
#: seawater (docs/body-layer.md), so they walk in air here.
FLOATING = {"solo12", "anymal", "anymal_c"}
#: The 30 s walks of the nonsingular law that miss a target (docs/robots.md, "Every robot
#: walks"), since the swing's cruise (2026-12-25): hyq's seawater crawl walks 89.95 % of
#: its command (the 90 % target's edge, where it sat at 89.96-90.0 % before). A walk added
#: here is a strict xfail.
FAILING: set[tuple[str, str]] = {("hyq", "wave")}


def _scenario(robot: str, gait: str, duration: float) -> RobotWalkScenario:
    speed = 0.05 if gait == "wave" else 0.1
    return RobotWalkScenario(name=f"{Path(robot).stem}-{gait}", robot=robot, gait=gait,
                             speed=speed, duration=duration,
                             density=0.0 if robot in FLOATING else 1025.0,
                             direction_deg=0.0 if robot in QUADRUPEDS else 90.0,
                             body=BodySpec(controller="qp"))


@pytest.mark.parametrize("gait", GAITS)
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: Path(r).stem)
def test_a_short_walk(robot, gait):
    outcome = run_robot_walk(_scenario(robot, gait, 1.3), clearance_every=0)
    run, m = outcome.run, outcome.metrics
    assert run.stop == "end" and run.kept, run.events[-1:]
    assert m["max_roll_deg"] < 10.0 and m["max_pitch_deg"] < 10.0
    assert m["engine"] == "compiled" and m["body"]["solves"] > 0
    # the feet carry what the water does not: the submerged share of the weight (its
    # statics, effects.current_limit, at no current), to 5 % over the walk's motion
    share = 1.0
    if outcome.scenario.density > 0:
        still = current_limit(run.robot, 0.0, density=outcome.scenario.density)
        share = still.submerged_weight / still.weight
    assert m["support_ratio"] == pytest.approx(share, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("gait", GAITS)
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: Path(r).stem)
def test_the_30_s_matrix(robot, gait, request):
    # The suite runs `slow` tests by default; this matrix (16 walks of 30 s) only with -m slow.
    if "slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("the 30 s matrix of robots and gaits runs with -m slow")
    if (Path(robot).stem, gait) in FAILING:
        request.applymarker(pytest.mark.xfail(strict=True, reason="docs/robots.md: this "
                                              "walk misses a target"))
    outcome = run_robot_walk(_scenario(robot, gait, 30.0), clearance_every=0)
    assert outcome.success, outcome.reasons
