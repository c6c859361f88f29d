"""Scenarios written back as TOML, and the CLI's scenario and generic-scenario flags."""

import subprocess
import sys

import numpy as np
import pytest

import uwrctl_pin as u


def _run(scenario, duration=0.5):
    return u.run_scenario(scenario, duration=duration)


@pytest.mark.parametrize("make", [
    lambda: u.load_scenario("paper-4.3"),
    lambda: u.scenario.generic_scenario(u.example_robot_leg("solo12", geometry=False),
                               effectiveness=0.4, fault_time=0.2),
    lambda: u.scenario.generic_scenario(u.bundled_leg("uwr_leg_3link")),
])
def test_round_trip_runs_identically(make, tmp_path):
    scenario = make()
    path = tmp_path / "s.toml"
    path.write_text(scenario.to_toml())
    again = u.load_scenario(path)
    first, second = _run(scenario), _run(again)
    np.testing.assert_array_equal(first.tau, second.tau)
    assert first.metrics["E1"] == second.metrics["E1"]


def test_scenarios_without_a_toml_form_say_why():
    leg = u.legs.serial_leg(2)  # built from URDF text
    with pytest.raises(u.ScenarioError, match="URDF text"):
        u.scenario.generic_scenario(leg).to_toml()
    import dataclasses
    scenario = dataclasses.replace(
        u.load_scenario("paper-4.1"),
        reference=u.sim.CallableReference(lambda t: (np.zeros(2),) * 3, p=2))
    with pytest.raises(u.ScenarioError, match="sinusoid"):
        scenario.to_toml()


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "uwrctl_pin.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_cli_scenario_writes_an_editable_generic_scenario(tmp_path):
    out = tmp_path / "leg.toml"
    urdf = str(u.legs.bundled_urdf("uwr_leg_3link"))
    done = _cli("scenario", "--urdf", urdf, "--effectiveness", "0.3", "--fault-time", "1.5",
                "--disturbance", "0.1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    scenario = u.load_scenario(out)
    assert scenario.faults[0].effectiveness == 0.3 and scenario.faults[0].onset == 1.5
    assert scenario.disturbance.fraction == 0.1
    assert scenario.build_leg().joint_names == ("coxa_yaw", "femur_pitch", "tibia_pitch")
    run = _cli("run", str(out), "--duration", "2", "--quiet", "--no-figures",
               "--out", str(tmp_path / "run"), "--switching", "tanh")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "run" / "metrics.json").is_file()


def test_cli_generic_flags_need_the_generic_scenario():
    done = _cli("run", "paper-4.1", "--effectiveness", "0.3")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--effectiveness" in lines[0] and "Traceback" not in done.stderr


def test_for_leg_round_trips_through_toml_and_runs_the_same(tmp_path):
    import dataclasses
    import tomllib

    import uwrctl_pin as u
    from uwrctl_pin.effects.water import water_preset
    from uwrctl_pin.scenario import WaterSpec, parse_scenario

    leg = u.bundled_leg("uwr_leg_3link")
    s = u.Scenario.for_leg(leg, duration=0.3, controller="integral",
                           water=WaterSpec(water=water_preset("seawater"), preset="seawater"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.name = "x"  # type: ignore[misc]
    again = parse_scenario(tomllib.loads(s.to_toml()), "<round trip>")
    assert again.to_toml() == s.to_toml()
    assert set(again.world) == {"water"}
    a, b = u.run_scenario(s), u.run_scenario(again)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.any(a.extras["water_buoyancy"] != 0.0)  # the water is in the run


def test_for_leg_names_an_unknown_option():
    import uwrctl_pin as u

    with pytest.raises(u.ParameterError, match="durations.*valid options.*duration"):
        u.Scenario.for_leg(u.paper_leg(), durations=1.0)


@pytest.mark.parametrize("table, message", [
    ({"water": {"presett": "seawater"}}, "unknown key 'water.presett' (did you mean 'preset'?)"),
    ({"plant": {"engin": "mujoco"}}, "unknown key 'plant.engin' (did you mean 'engine'?)"),
    ({"simulation": {"durration": 1.0}}, "unknown scenario key 'simulation.durration' "
                                         "(did you mean 'duration'?)"),
    ({"gait": {"stepp": 0.05}}, "unknown key 'gait.stepp' (did you mean 'step'?)"),
])
def test_an_unknown_key_is_named_with_the_nearest_valid_one(table, message):
    import tomllib

    from uwrctl_pin.scenario import parse_scenario

    data = tomllib.loads(u.load_scenario("paper-4.1").to_toml())
    for section, values in table.items():
        data.setdefault(section, {}).update(values)
    with pytest.raises(u.ScenarioError) as info:
        parse_scenario(data, "<test>")
    assert message in str(info.value)


def test_world_sections_are_frozen_dataclasses_with_no_state_of_their_own():
    import dataclasses

    scenario = u.load_scenario("crab-walk")
    assert set(scenario.world) >= {"water", "gait", "contact", "rig"}
    for name, spec in scenario.world.items():
        assert dataclasses.is_dataclass(spec), name
        with pytest.raises(dataclasses.FrozenInstanceError):
            spec.section_note = 1  # type: ignore[attr-defined]
        first = dataclasses.fields(spec)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(spec, first, None)
    # the contact sees the gait and the rig through bind, which returns a new section
    contact = scenario.world["contact"]
    assert contact.gait is scenario.world["gait"] and contact.rig == scenario.world["rig"]
    assert contact.rig.gait is scenario.world["gait"]  # the chain contact -> rig -> gait
    # running the scenario leaves its sections as they were
    before = {name: dataclasses.asdict(spec) if name != "water" else spec.to_table()
              for name, spec in scenario.world.items()}
    u.run_scenario(scenario, duration=0.05)
    after = {name: dataclasses.asdict(spec) if name != "water" else spec.to_table()
             for name, spec in scenario.world.items()}
    assert before.keys() == after.keys()
    for name in before:
        assert str(before[name]) == str(after[name]), name
