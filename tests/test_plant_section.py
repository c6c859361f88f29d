"""The [plant] scenario section and `uwrctl run --plant`."""

import json
import tomllib

import pytest

import uwrctl_pin as u
from uwrctl_pin.cli import main
from uwrctl_pin.exceptions import ScenarioError
from uwrctl_pin.plants.mujoco import MujocoPlant
from uwrctl_pin.plants.pinocchio import PinocchioPlant
from uwrctl_pin.scenario.sections.plant import PlantSpec
from uwrctl_pin.scenario.spec import parse_scenario
from uwrctl_pin.scenario.world import build_plant

BASE = {"initial": {"q": [0.3, 0.2]},
        "reference": {"amplitude": [0.1, 0.1], "frequency": [1.0, 1.0]},
        "simulation": {"duration": 0.2, "dt": 0.001}}


def _scenario(plant):
    return parse_scenario({**BASE, "plant": plant}, "test.toml")


def test_the_section_builds_the_engine_it_names():
    scenario = _scenario({"engine": "mujoco", "integrator": "euler", "timestep": 0.0005})
    plant = build_plant(scenario.world, scenario.build_leg(), scenario.settings)
    assert isinstance(plant, MujocoPlant)
    assert plant.integrator == "euler" and plant.substeps == 2
    scenario = _scenario({"engine": "pinocchio"})
    assert isinstance(build_plant(scenario.world, scenario.build_leg(), scenario.settings),
                      PinocchioPlant)


def test_a_leg_with_urdf_damping_gets_it_on_the_pinocchio_engine_too():
    leg = u.example_robot_leg("double_pendulum_continuous", geometry=False)
    settings = u.SimulationSettings(duration=1.0, dt=1e-3)
    plant = PlantSpec("pinocchio").make_plant(leg, [], settings, None, {})
    assert [e.name for e in plant.effects] == ["damping"]
    assert list(plant.effects[0].damping) == list(leg.model.damping)


def test_the_section_round_trips_through_toml():
    scenario = _scenario({"engine": "mujoco", "integrator": "rk4", "seabed": -0.5,
                          "foot": {"frame": "link2", "offset": [1.0, 0.0, 0.0],
                                   "radius": 0.03}})
    text = scenario.to_toml()
    data = tomllib.loads(text)
    assert data["plant"]["engine"] == "mujoco" and data["plant"]["seabed"] == -0.5
    assert data["plant"]["foot"] == {"frame": "link2", "offset": [1.0, 0.0, 0.0],
                                     "radius": 0.03, "friction": 0.5}
    again = parse_scenario(data, "again.toml")
    assert again.world["plant"].to_table() == scenario.world["plant"].to_table()


@pytest.mark.parametrize("table, message", [
    ({"engine": "bullet"}, "unknown plant engine 'bullet'; choose from pinocchio, mujoco"),
    ({"engine": "pinocchio", "integrator": "euler"}, "no integrator 'euler'"),
    ({"engine": "mujoco", "step": 0.001}, "unknown key 'plant.step'"),
    ({"engine": "mujoco", "seabed": -1.0}, "needs a \\[plant.foot\\]"),
    ({"engine": "mujoco", "seabed": -1.0, "foot": {"radius": 0.1}}, "needs a frame"),
    ({"engine": "mujoco", "timestep": -1.0}, "timestep must be a time > 0"),
    ({"engine": "mujoco", "joint_limits": "yes"}, "joint_limits must be true or false"),
])
def test_bad_sections_name_the_key(table, message):
    with pytest.raises(ScenarioError, match=message):
        _scenario(table)


def test_cli_plant_mujoco_runs_and_the_result_names_its_plant(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "paper-4.1", "--plant", "mujoco", "--integrator", "euler",
                 "--duration", "0.3", "--out", str(out), "--no-figures", "--quiet"]) == 0
    info = json.loads((out / "manifest.json").read_text())["info"]
    assert info["plant"]["plant"] == "mujoco-euler"
    assert info["world"]["plant"]["engine"] == "mujoco"
    assert "completed" in capsys.readouterr().out


def test_cli_bad_plant_options_are_one_line_and_exit_2(tmp_path, capsys):
    code = main(["run", "paper-4.1", "--plant", "pinocchio", "--integrator", "euler",
                 "--duration", "0.1", "--out", str(tmp_path), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("uwrctl: error:") and "euler" in err[0]
    code = main(["run", "paper-4.1", "--plant", "mujoco", "--plant-timestep", "0.0003",
                 "--duration", "0.1", "--out", str(tmp_path), "--quiet"])
    assert code == 2
    assert "does not divide" in capsys.readouterr().err
