"""The ros2_control-shaped adapter: bit-for-bit with simulate, and its named errors."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.adapters import JointEffortController
from uwrctl_pin.exceptions import InterfaceError, LifecycleError, ParameterError
from uwrctl_pin.plants.mujoco import MujocoPlant
from uwrctl_pin.plants.pinocchio import PinocchioPlant

EXAMPLES = Path(__file__).parent.parent / "examples"


def _configured(controller="nonsingular"):
    scenario = u.load_scenario("paper-4.1")
    adapter = JointEffortController()
    adapter.configure(scenario.build_leg(), {
        "controller": controller, "reference": scenario.reference,
        "performance": scenario.performance, "gains": scenario.gains[controller]})
    return scenario, adapter


def _state(adapter, q, v):
    return {**{f"{j}/position": float(q[i]) for i, j in enumerate(adapter.joint_names)},
            **{f"{j}/velocity": float(v[i]) for i, j in enumerate(adapter.joint_names)}}


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
def test_a_run_through_the_adapter_equals_simulate_bit_for_bit(engine, controller):
    scenario, adapter = _configured(controller)
    leg = scenario.build_leg()
    settings = u.SimulationSettings(duration=1.0, dt=1e-3)

    def plant():
        return PinocchioPlant(leg) if engine == "pinocchio" else MujocoPlant(leg)

    # the Python loop: the adapter calls the controller's update, tick by tick, as it does
    expected = u.simulate(scenario.make_controller(controller), scenario.reference,
                          scenario.q0, scenario.v0, settings=settings, plant=plant(),
                          engine="python")
    robot = plant()
    robot.reset(0.0, scenario.q0, scenario.v0)
    adapter.activate(0.0, _state(adapter, robot.q, robot.v))
    t_log = settings.dt * np.arange(settings.steps)
    q_log, tau_log = np.empty((settings.steps, 2)), np.empty((settings.steps, 2))
    for n, t in enumerate(t_log):
        q_log[n] = robot.q
        commands = adapter.update(t, settings.dt, _state(adapter, robot.q, robot.v))
        tau = np.array([commands[name] for name in adapter.command_interfaces])
        tau_log[n] = tau
        robot.step(t, tau, settings.dt)
    adapter.deactivate()
    # exact: both loops call the same reference kernel and update on the same plant's state
    assert np.array_equal(q_log, expected.q)
    assert np.array_equal(tau_log, expected.tau)
    assert expected.info["plant"]["plant"] == ("pinocchio-rk4" if engine == "pinocchio"
                                               else "mujoco-rk4")


def test_interfaces_are_named_by_joint():
    _, adapter = _configured()
    assert adapter.state_interfaces == ["J1/position", "J1/velocity", "J2/position",
                                        "J2/velocity"]
    assert adapter.command_interfaces == ["J1/effort", "J2/effort"]
    state = adapter.state_from_arrays(["other", "J2", "J1"], [9.0, 0.2, 0.1], [9.0, 2.0, 1.0])
    assert state == {"J1/position": 0.1, "J1/velocity": 1.0, "J2/position": 0.2,
                     "J2/velocity": 2.0}


def test_wrong_interface_names_list_the_valid_ones():
    scenario, adapter = _configured()
    good = _state(adapter, scenario.q0, scenario.v0)
    bad = dict(good)
    bad["J3/position"] = bad.pop("J2/position")
    with pytest.raises(InterfaceError, match="unknown state interface.*'J3/position'.*valid: "
                       "J1/position, J1/velocity, J2/position, J2/velocity"):
        adapter.activate(0.0, bad)
    missing = dict(good)
    del missing["J2/velocity"]
    with pytest.raises(InterfaceError, match="missing state interface.*J2/velocity"):
        adapter.activate(0.0, missing)
    with pytest.raises(InterfaceError, match="no joint.*J2"):
        adapter.state_from_arrays(["J1"], [0.0], [0.0])


@pytest.mark.parametrize("period", [0.0, -1e-3, float("nan"), float("inf")])
def test_a_period_that_is_not_positive_is_a_named_error(period):
    scenario, adapter = _configured()
    state = _state(adapter, scenario.q0, scenario.v0)
    adapter.activate(0.0, state)
    with pytest.raises(ParameterError, match="period must be a finite time > 0"):
        adapter.update(0.0, period, state)


def test_calls_out_of_lifecycle_order_are_named_errors():
    scenario = u.load_scenario("paper-4.1")
    adapter = JointEffortController()
    with pytest.raises(LifecycleError, match=r"update\(\) called in lifecycle state "
                       "'unconfigured'"):
        adapter.update(0.0, 1e-3, {})
    with pytest.raises(LifecycleError, match="activate.*'unconfigured'.*'inactive'"):
        adapter.activate(0.0, {})
    with pytest.raises(LifecycleError, match="deactivate"):
        adapter.deactivate()
    adapter.configure(scenario.build_leg(), {"reference": scenario.reference,
                                             "performance": scenario.performance})
    state = _state(adapter, scenario.q0, scenario.v0)
    with pytest.raises(LifecycleError, match="'inactive'"):
        adapter.update(0.0, 1e-3, state)
    adapter.activate(0.0, state)
    with pytest.raises(LifecycleError, match="configure.*'active'"):
        adapter.configure(scenario.build_leg(), {"reference": scenario.reference})
    with pytest.raises(LifecycleError, match="activate.*'active'"):
        adapter.activate(0.0, state)
    adapter.deactivate()
    adapter.activate(0.0, state)  # inactive -> active again restarts
    assert adapter.lifecycle_state == "active"


def test_bad_parameters_are_named():
    scenario = u.load_scenario("paper-4.1")
    leg = scenario.build_leg()
    with pytest.raises(ParameterError, match="unknown parameter.*gain.*valid: controller"):
        JointEffortController().configure(leg, {"reference": scenario.reference, "gain": {}})
    with pytest.raises(ParameterError, match="must be a Reference"):
        JointEffortController().configure(leg, {})
    with pytest.raises(ParameterError, match="unknown controller 'pid'"):
        JointEffortController().configure(leg, {"reference": scenario.reference,
                                                "controller": "pid"})


def _load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_mujoco_loop_example_keeps_the_envelope(capsys):
    worst = _load("mujoco_loop").main(["--duration", "2"])
    assert 0.0 < worst < 1.0
    assert "largest |e|/a(t)" in capsys.readouterr().out


def test_the_ros2_node_example_is_importable_without_ros():
    module = _load("ros2_node")
    assert callable(module.main)


def test_a_ready_controller_can_be_hosted_and_its_torque_is_the_command():
    scenario = u.load_scenario("paper-4.1")
    leg = scenario.build_leg()
    hosted = scenario.make_controller("integral")
    twin = scenario.make_controller("integral")
    adapter = JointEffortController()
    adapter.configure(leg, {"controller": hosted, "reference": scenario.reference})
    state = _state(adapter, scenario.q0, scenario.v0)
    adapter.activate(0.0, state)
    q_d, v_d, a_d = scenario.reference.evaluate(0.0)
    twin.reset(0.0, scenario.q0, scenario.v0, q_d, v_d)
    tau = twin.update(0.0, scenario.q0, scenario.v0, q_d, v_d, a_d, 1e-3)
    commands = adapter.update(0.0, 1e-3, state)
    assert [commands["J1/effort"], commands["J2/effort"]] == tau.tolist()
    with pytest.raises(ParameterError, match="gains.*ready Controller"):
        JointEffortController().configure(leg, {"controller": hosted, "gains": {"k1": 2.0},
                                                "reference": scenario.reference})
