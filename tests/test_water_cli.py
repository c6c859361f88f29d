"""The [water] section, --water/--current and 'uwrctl info --water': bad input is one line."""

from __future__ import annotations

import tomllib

import pytest

from uwrctl_pin.cli import main
from uwrctl_pin.exceptions import ScenarioError
from uwrctl_pin.scenario.spec import load_scenario, parse_scenario, run_scenario

BASE = load_scenario("paper-4.3-water")


def _scenario_text(water: str) -> str:
    text = BASE.to_toml()
    head = text.split("[water]")[0]
    return head + water


@pytest.mark.parametrize("water, match", [
    ("[water]\ndensity = -5.0\n", "density"),
    ("[water]\npreset = 'brine'\n", "seawater, fresh, none"),
    ("[water]\ncurrent = [0.3, 0.0]\n", "3 components"),
    ("[water]\n[water.links.link1]\nvolume = -1e-3\n", "volume"),
    ("[water]\n[water.links.link1]\ndrag_coefficient = -1.0\n", "drag_coefficient"),
    ("[water]\n[water.links.link1]\nmass = 1.0\n", "water.links.link1.mass"),
    ("[water]\n[water.links.link1]\nlift_slope = -2.0\n", "lift_slope"),
    ("[water]\nnominal = 'wet'\n", "dry, buoyancy"),
])
def test_bad_water_section_is_a_named_scenario_error(water, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(tomllib.loads(_scenario_text(water)), "bad.toml")


def test_unknown_link_names_the_links(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(_scenario_text("[water]\n[water.links.femur]\nvolume = 1e-3\n"))
    with pytest.raises(ScenarioError, match="'femur'.*link1, link2"):
        run_scenario(load_scenario(path), duration=0.01)


@pytest.mark.parametrize("argv, match", [
    (["run", "paper-4.3", "--current", "0.3,0", "--duration", "0.01"], "3 finite components"),
    (["run", "{bad}", "--duration", "0.01"], "density"),
    (["run", "{link}", "--duration", "0.01"], "link1, link2"),
])
def test_cli_bad_water_input_is_one_line_and_exit_2(argv, match, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(_scenario_text("[water]\ndensity = -1.0\n"))
    link = tmp_path / "link.toml"
    link.write_text(_scenario_text("[water]\n[water.links.shin]\nvolume = 1e-3\n"))
    argv = [a.format(bad=bad, link=link) for a in argv] + ["--out", str(tmp_path / "o"),
                                                           "--no-figures", "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uwrctl: error: ") and "\n" not in err and match in err


def test_water_section_round_trips_and_runs(tmp_path):
    text = _scenario_text("[water]\npreset = 'seawater'\n"
                          "current = { mean = [0.3, 0.0, 0.0], min = [0.2, 0.0, 0.0], "
                          "max = [0.4, 0.0, 0.0], mu = 0.5, noise = 0.01, seed = 3 }\n"
                          "[water.links.link2]\nvolume = 5e-4\ndrag_coefficient = 1.0\n")
    scenario = parse_scenario(tomllib.loads(text), "gm.toml")
    again = parse_scenario(tomllib.loads(scenario.to_toml()), "again.toml")
    assert again.world["water"].to_table() == scenario.world["water"].to_table()
    result = run_scenario(again, duration=0.05)
    assert result.metrics["completed"]
    assert result.extras["water_current"].shape[1] == 3


def test_info_lists_water_sources(capsys):
    assert main(["info", "paper", "--water", "seawater"]) == 0
    out = capsys.readouterr().out
    assert "link1" in out and "cylinder r=0.015 L=1" in out and "volume geometry" in out
    assert "7.1" in out  # rho V g = 1025 * pi 0.015^2 * 1 * 9.8 = 7.10 N


def test_water_run_writes_the_water_figure_and_the_viewer_draws_water(tmp_path):
    from uwrctl_pin.results.folders import write_run
    from uwrctl_pin.results.water_figures import has_water, water_label
    from uwrctl_pin.viewer.water import add_water_scene

    result = run_scenario("paper-4.3-water", duration=0.05)
    assert has_water(result) and "1025" in water_label(result)
    paths = write_run(result, tmp_path / "run")
    assert paths["water"].stat().st_size > 1000

    class Node:  # records what meshcat would be sent
        def __init__(self, log, path):
            self.log, self.path = log, path

        def __getitem__(self, key):
            return Node(self.log, f"{self.path}/{key}")

        def set_object(self, geometry, material=None):
            self.log.append((self.path, type(geometry).__name__,
                             getattr(material, "opacity", None)))

        def set_transform(self, matrix):
            self.log.append((self.path, "T", float(matrix[2, 3])))

        def delete(self):
            self.log.append((self.path, "delete", None))

    log: list = []
    add_water_scene(Node(log, ""), seabed_z=-1.0, surface_z=2.0, current=(0.3, 0.0, 0.0))
    assert ("/water/seabed", "Box", 1.0) in log and ("/water/seabed", "T", -1.01) in log
    assert ("/water/surface", "T", 2.0) in log and ("/water/current", "Cylinder", 1.0) in log
    surface = [entry for entry in log if entry[0] == "/water/surface" and entry[1] == "Box"]
    assert surface and 0 < surface[0][2] < 1


def test_nominal_buoyancy_gives_the_controller_the_buoyancy_aware_leg():
    scenario = parse_scenario(tomllib.loads(_scenario_text(
        "[water]\npreset = 'seawater'\nnominal = 'buoyancy'\n")), "nominal.toml")
    ctrl = scenario.make_controller("ctpd")
    assert ctrl.leg.name.endswith("+buoyancy")
    dry = parse_scenario(tomllib.loads(_scenario_text("[water]\n")), "dry.toml")
    assert dry.make_controller("ctpd").leg.name == "uwr_leg_2link"
