"""Issue 35: the [sensors], [estimator], [actuators] sections, the CLI options, the targets."""

from __future__ import annotations

import dataclasses
import json
import tomllib

import numpy as np
import pytest
from cli_checks import one_error

from uwrctl_pin.cli import main
from uwrctl_pin.exceptions import ScenarioError
from uwrctl_pin.scenario.spec import load_scenario, parse_scenario, run_scenario

BASE = load_scenario("paper-4.3")
HARDWARE = load_scenario("paper-4.3-hardware")


def _with(sections: str) -> dict:
    return tomllib.loads(BASE.to_toml() + "\n" + sections)


def test_bundled_hardware_scenario_round_trips():
    again = parse_scenario(tomllib.loads(HARDWARE.to_toml()), "again.toml")
    assert {k: v.to_table() for k, v in again.world.items()} == \
        {k: v.to_table() for k, v in HARDWARE.world.items()}
    assert (again.power_layer, again.zeta_epsilon) == (0.1, 0.01)
    a = run_scenario(HARDWARE, "integral", duration=0.3)
    b = run_scenario(again, "integral", duration=0.3)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert a.info["hardware"]["estimator"]["kind"] == "kalman"
    assert a.info["controller"]["power_layer"] == 0.1
    assert a.info["controller"]["zeta_epsilon"] == 0.01


def test_a_scenario_without_the_sections_has_no_hardware():
    result = run_scenario(BASE, duration=0.2)
    assert "hardware" not in result.info and "tau_delivered" not in result.extras
    assert BASE.power_layer == 0.0 and BASE.zeta_epsilon is None
    assert "power_layer" not in BASE.to_toml()


def test_layers_reach_only_the_laws_that_have_them():
    for name in ("asmc", "aftsmc", "ctpd"):
        HARDWARE.make_controller(name)  # no power_layer / zeta_epsilon passed
    assert HARDWARE.make_controller("nonsingular").power_layer == 0.1
    assert not hasattr(HARDWARE.make_controller("nonsingular"), "zeta_epsilon")
    assert HARDWARE.make_controller("integral").zeta_epsilon == 0.01


@pytest.mark.parametrize("sections, match", [
    ("[sensors]\nencoder_bit = 16\n", r"unknown key 'sensors.encoder_bit' \(did you mean "
                                      r"'encoder_bits'\?\)"),
    ("[sensors]\nencoder_bits = 0\n", "encoder_bits"),
    ("[sensors]\nencoder_bits = 16.5\n", "sensors.encoder_bits"),
    ("[sensors]\nvelocity_noise = -0.01\n", "velocity_noise"),
    ("[sensors]\nvelocity = 'tacho'\n", "sensors.velocity"),
    ("[sensors]\nvelocity = 'difference'\nvelocity_noise = 0.01\n", "no velocity sensor"),
    ("[sensors]\ndelay_ticks = -1\n", "delay_ticks"),
    ("[sensors]\nseed = 'seven'\n", "sensors.seed"),
    ("[estimator]\nkind = 'luenberger'\n", "none, levant, kalman"),
    ("[estimator]\nkind = 'kalman'\njerk = 0\n", "jerk"),
    ("[estimator]\nkind = 'kalman'\nmodel = 'physics'\n", "estimator.model"),
    ("[estimator]\nkind = 'kalman'\nlipschitz = 10.0\n", "applies to kind = \"levant\""),
    ("[estimator]\njerk = 1.0\n", "applies to kind = \"kalman\", not \"none\""),
    ("[estimator]\nkind = 'levant'\nlipschitz = 'auto'\n", "estimator.lipschitz"),
    ("[estimator]\nkind = 'levant'\nlipschitz = -5.0\n", "lipschitz"),
    ("[estimator]\nkinds = 'kalman'\n", "did you mean 'kind'"),
    ("[actuators]\nbandwidth = 50\n", "did you mean 'bandwidth_hz'"),
    ("[actuators]\nbandwidth_hz = 0\n", "bandwidth_hz"),
    ("[actuators]\nrate_limit = 'fast'\n", "actuators.rate_limit"),
    ("[actuators]\nsaturate = 1\n", "actuators.saturate"),
])
def test_bad_sections_are_named(sections, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(_with(sections), "bad.toml")


@pytest.mark.parametrize("key, value, match", [
    ("power_layer", -0.1, "controller.power_layer"),
    ("power_layer", "'wide'", "controller.power_layer"),
    ("zeta_epsilon", 0.0, "controller.zeta_epsilon"),
])
def test_bad_layers_are_named(key, value, match):
    text = BASE.to_toml().replace('switching = "sign"', f'switching = "sign"\n{key} = {value}')
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(tomllib.loads(text), "bad.toml")


def test_levant_lipschitz_from_the_leg_needs_drives():
    spec = parse_scenario(_with("[estimator]\nkind = 'levant'\n"), "levant.toml")
    with pytest.raises(ScenarioError, match="needs an \\[actuators\\] section"):
        run_scenario(spec, duration=0.01)
    spec = parse_scenario(_with("[estimator]\nkind = 'levant'\n[actuators]\n"
                                "bandwidth_hz = 50.0\n"), "levant.toml")
    lipschitz = spec.world["estimator"].build(spec.build_leg()).lipschitz  # type: ignore
    assert lipschitz.shape == (2,) and np.all(lipschitz > 1e5)


@pytest.mark.parametrize("name", ["paper-4.3", "paper-4.3-water"])
@pytest.mark.parametrize("law", ["nonsingular", "integral"])
def test_issue_35_targets(name, law):
    """16-bit encoder, 0.01 rad/s, one tick, 50 Hz drives: envelope kept, worst 1 s window
    <= 500 N m/s, E1 within 20 % of the ideal-sensor run (tools/hardware.py: 5 seeds)."""
    ideal = run_scenario(name, law).metrics
    real = run_scenario(f"{name}-hardware", law).metrics
    assert real["completed"] and not real["bound_violated"]
    assert real["chattering_worst_1s"] <= 500.0
    assert abs(real["E1"] / ideal["E1"] - 1.0) <= 0.2
    assert real["delivered_chattering_worst_1s"] <= real["chattering_worst_1s"]


def test_hardware_scenarios_as_bundled_ideal_parts_are_the_base():
    """-hardware = the base + the sections and layers, nothing else."""
    for name in ("paper-4.3", "paper-4.3-water"):
        hw, base = load_scenario(f"{name}-hardware"), load_scenario(name)
        stripped = dataclasses.replace(
            hw, name=base.name, description=base.description, source=base.source,
            power_layer=0.0, zeta_epsilon=None,
            world={k: v for k, v in hw.world.items()
                   if k not in ("sensors", "estimator", "actuators")})
        assert stripped.to_toml() == base.to_toml()


# ----------------------------------------------------------------------------- CLI
@pytest.mark.parametrize("argv, culprits", [
    (["--encoder-bits", "0"], ["encoder_bits"]),
    (["--velocity-noise", "-1"], ["velocity_noise"]),
    (["--delay-ticks", "-2"], ["delay_ticks"]),
    (["--jerk", "1.0"], ["estimator.jerk", "kalman"]),
    (["--estimator", "kalman", "--jerk", "-1"], ["jerk"]),
    (["--estimator", "levant"], ["lipschitz", "[actuators]"]),
    (["--estimator", "levant", "--lipschitz", "fast"], ["--lipschitz", "fast"]),
    (["--bandwidth", "0"], ["bandwidth_hz"]),
    (["--rate-limit", "-5"], ["rate_limit"]),
    (["--power-layer", "-0.1"], ["--power-layer"]),
    (["--zeta-epsilon", "0"], ["--zeta-epsilon"]),
    (["--velocity", "sonar"], ["--velocity", "sonar"]),
])
def test_cli_bad_hardware_is_one_line_and_exit_2(argv, culprits, tmp_path, capsys):
    status = main(["run", "paper-4.3", "--duration", "0.01", "--quiet", "--no-figures",
                   "--out", str(tmp_path / "run"), *argv])
    one_error(status, capsys.readouterr().err, *culprits)


def test_cli_run_with_hardware_prints_the_actuator_line(tmp_path, capsys):
    out = tmp_path / "run"
    status = main(["run", "paper-4.3", "--duration", "0.3", "--quiet", "--no-figures",
                   "--out", str(out), "--encoder-bits", "16", "--velocity-noise", "0.01",
                   "--delay-ticks", "1", "--bandwidth", "50", "--estimator", "kalman",
                   "--jerk", "0.5", "--power-layer", "0.1", "--rate-limit", "5e4"])
    text = capsys.readouterr().out
    assert status == 0, text
    line = next(x for x in text.splitlines() if x.strip().startswith("actuators:"))
    assert "worst 1 s window" in line and "max |tau| / limit" in line and "delivered" in line
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["delivered_max_torque_rate"] <= 5e4 * (1 + 1e-9)
    manifest = json.loads((out / "manifest.json").read_text())
    hardware = manifest["info"]["hardware"]
    assert hardware["sensors"]["encoder_bits"] == 16
    assert hardware["actuators"] == {"bandwidth_hz": 50.0, "rate_limit": 5e4,
                                     "saturate": True}


def test_cli_plain_run_prints_the_actuator_line_too(tmp_path, capsys):
    status = main(["run", "paper-4.3", "--duration", "0.2", "--quiet", "--no-figures",
                   "--out", str(tmp_path / "run")])
    text = capsys.readouterr().out
    assert status == 0
    assert "actuators: worst 1 s window" in text and "delivered" not in text


def test_cli_options_override_the_scenario_sections(tmp_path, capsys):
    """--estimator none on a -hardware scenario drops the kalman options with its kind."""
    status = main(["run", "paper-4.3-hardware", "--duration", "0.2", "--quiet",
                   "--no-figures", "--out", str(tmp_path / "run"), "--estimator", "none",
                   "--sensor-seed", "4"])
    assert status == 0, capsys.readouterr().err
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert manifest["info"]["hardware"]["estimator"] == {"kind": "none"}
    assert manifest["info"]["hardware"]["sensors"]["seed"] == 4
