"""The paper's closed loops on MuJoCo (full 20 s numbers: docs/plants.md)."""

import dataclasses

import pytest

import uwrctl_pin as u
from uwrctl_pin.scenario.sections.plant import PlantSpec

#: Long enough to cross the faults at t = 10 s and recover.
DURATION = 12.0


def _on(engine, integrator, name):
    scenario = u.load_scenario(name)
    spec = PlantSpec(engine, integrator)
    return dataclasses.replace(scenario, world={**scenario.world, "plant": spec})


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.3"])
@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
def test_both_pptsmc_keep_the_bound_on_mujocos_own_integrator(name, controller):
    result = u.run_scenario(_on("mujoco", "euler", name), controller=controller,
                            duration=DURATION)
    assert result.info["plant"]["plant"] == "mujoco-euler"
    assert result.metrics["completed"]
    assert not result.metrics["bound_violated"]
    assert result.metrics["min_margin"] > 0.0


@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
def test_table_2_pptsmc_rows_on_mujoco_within_5_percent_of_pinocchio(controller):
    mujoco = u.run_scenario(_on("mujoco", "rk4", "paper-4.3"), controller=controller,
                            duration=DURATION).metrics
    pinocchio = u.run_scenario("paper-4.3", controller=controller, duration=DURATION).metrics
    for key in ("E1", "E2", "T0"):
        assert mujoco[key] == pytest.approx(pinocchio[key], rel=0.05), key
