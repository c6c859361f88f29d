"""Open-loop runs (no controller, a given torque) from the API and ``uwrctl run --open-loop``.

Known answers: the gravity torque g(q0) holds the leg still at q0 (to the integrator's
round-off); zero torque lets it fall as the plant alone says, the same on Pinocchio and
MuJoCo (the check open loop exists for).
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import uwrctl_pin as u
from uwrctl_pin.cli import main
from uwrctl_pin.exceptions import ParameterError, SimulationError
from uwrctl_pin.plants.mujoco import MujocoPlant
from uwrctl_pin.plants.pinocchio import PinocchioPlant
from uwrctl_pin.results.folders import read_result

SETTINGS = u.SimulationSettings(duration=0.3, dt=1e-3)


def _gravity(leg: u.Leg, q: np.ndarray) -> np.ndarray:
    return np.array(pin.computeGeneralizedGravity(leg.model, leg.model.createData(), q))


@pytest.mark.parametrize("callable_torque", [False, True])
def test_the_gravity_torque_holds_the_leg_still(callable_torque):
    leg = u.paper_leg()
    q0 = np.array([0.4, -0.7])
    g = _gravity(leg, q0)
    torque = (lambda t: g) if callable_torque else g
    result = u.simulate(u.OpenLoop(leg, torque=torque), u.sim.ConstantReference(q0), q0,
                        settings=SETTINGS)
    assert result.metrics["completed"] and len(result.t) == SETTINGS.steps
    assert np.max(np.abs(result.q - q0)) < 1e-9
    assert np.array_equal(result.tau, np.tile(g, (SETTINGS.steps, 1)))
    assert result.info["controller"]["controller"] == "open-loop"


def test_zero_torque_falls_alike_on_pinocchio_and_mujoco():
    leg = u.paper_leg()
    q0 = np.array([0.4, -0.7])
    runs = [u.simulate(u.OpenLoop(leg), u.sim.ConstantReference(q0), q0, settings=SETTINGS,
                       plant=plant) for plant in (PinocchioPlant(leg), MujocoPlant(leg))]
    fall = np.max(np.abs(runs[0].q[-1] - q0))
    assert fall > 0.05  # it does fall: zero torque is not a hold
    assert np.max(np.abs(runs[0].q - runs[1].q)) < 1e-6 * max(1.0, fall)
    assert not np.any(runs[0].tau)


def test_bad_torques_are_named():
    leg = u.paper_leg()
    with pytest.raises(ParameterError, match="open-loop torque"):
        u.OpenLoop(leg, torque=[1.0, np.nan])
    with pytest.raises(ParameterError, match="open-loop torque"):
        u.OpenLoop(leg, torque=[1.0, 2.0, 3.0])
    q0 = np.zeros(2)
    run = u.simulate(u.OpenLoop(leg, torque=lambda t: [1.0, np.inf if t > 0.01 else 0.0]),
                     u.sim.ConstantReference(q0), q0, settings=SETTINGS)
    assert not run.metrics["completed"]
    assert "not finite" in run.events_of("tracking_lost")[0].detail
    with pytest.raises(SimulationError, match=r"must have shape \(2,\)"):
        u.OpenLoop(leg, torque=lambda t: [1.0]).update(0.0, q0, q0, q0, q0, q0, 1e-3)
    with pytest.raises(SimulationError, match="failed"):
        u.OpenLoop(leg, torque=lambda t: 1 / 0).update(0.0, q0, q0, q0, q0, q0, 1e-3)


def test_run_scenario_takes_an_open_loop():
    import dataclasses

    # the scenario's disturbance acts on any torque (omega = 0.05 tau): without it, g holds
    scenario = dataclasses.replace(u.load_scenario("paper-4.1"),
                                   disturbance=u.sim.NoDisturbance())
    leg = scenario.build_leg()
    g = _gravity(leg, scenario.q0)
    result = u.run_scenario(scenario, controller=u.OpenLoop(leg, torque=g), duration=0.2)
    assert np.max(np.abs(result.q - scenario.q0)) < 1e-9
    with pytest.raises(ParameterError, match="gain overrides kappa"):
        u.run_scenario(scenario, controller=u.OpenLoop(leg), duration=0.2, kappa=3.0)


def test_cli_open_loop_run(tmp_path, capsys):
    out = tmp_path / "open"
    assert main(["run", "paper-4.1", "--open-loop", "--torque", "1.5,-0.5", "--duration",
                 "0.2", "--out", str(out), "--no-figures", "--quiet"]) == 0
    assert "paper-4.1 / open-loop" in capsys.readouterr().out
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["controller"] == "open-loop"
    assert manifest["controller_settings"]["torque"] == [1.5, -0.5]
    result = read_result(out)
    assert np.all(result.tau == [1.5, -0.5])
    for argv, needle in ((["--torque", "1,2"], "give --open-loop"),
                         (["--open-loop", "--torque", "1"], "needs 2 finite numbers"),
                         (["--open-loop", "--controller", "asmc"], "not with --controller")):
        assert main(["run", "paper-4.1", "--duration", "0.1", "--out", str(tmp_path / "x"),
                     *argv]) == 2
        assert needle in capsys.readouterr().err
