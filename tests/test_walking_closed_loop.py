"""Closed loop: both PPTSMC walk the crab leg and solo12's FL leg on the loaded rig.

Ten gait cycles (period 0.5 s) with the foot on a treadmill seabed, in air and in
seawater (the links feel buoyancy, added mass and drag; the rig's load is its submerged
weight; the weights the foot carries are the submerged ones). The scenario goes through
the TOML sections, so the wiring of [gait], [contact] and [rig] is what runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.scenario.spec import parse_scenario, run_scenario

CRAB = {
    "leg": {"source": "uwr_leg_3link"},
    "gait": {"step": 0.05, "height": 0.04, "period": 0.5, "duty": 0.6,
             "center": [0.40, 0.0, -0.22]},
    "contact": {},
    "rig": {"load_mass": 3.0, "stop": -0.01},
    "controller": {"switching": "sign"},
}
SOLO = {
    "leg": {"robot": "solo12"},
    "gait": {"step": 0.04, "height": 0.03, "period": 0.5, "duty": 0.6,
             "center": [0.0, 0.06, -0.2]},
    "contact": {},
    "rig": {"load_mass": 0.2, "stop": -0.003},
    "controller": {"switching": "tanh"},
}


def _scenario(world: dict, controller: str):
    data = {
        "name": "walk-test",
        "initial": {"q": [0.0] * 3},
        "reference": {"amplitude": 0.0, "frequency": 1.0},
        "performance": {"b1": 0.15, "b2": 1.0, "b3": 0.05},
        "disturbance": {"type": "none"},
        "simulation": {"duration": 5.0, "dt": 0.001, "substeps": 2},
        **{k: dict(v) for k, v in world.items()},
    }
    data["controller"] = {**world["controller"], "name": controller}
    scenario = parse_scenario(data, "<test>")
    reference = scenario.world["gait"].gait_reference(scenario.build_leg())
    q0, v0, _ = reference.evaluate(0.0)
    return dataclasses.replace(scenario, q0=q0, v0=v0)


def _in_seawater(world: dict) -> dict:
    return {**world, "water": {"preset": "seawater"},
            "rig": {**world["rig"], "buoyancy": 0.5}}


@pytest.mark.parametrize("medium", ["air", "seawater"])
@pytest.mark.parametrize("world", [CRAB, SOLO], ids=["crab", "solo12-FL"])
@pytest.mark.parametrize("controller", ["nonsingular", "integral"])
def test_pptsmc_keeps_the_bound_walking_loaded(world, controller, medium):
    if medium == "seawater":
        world = _in_seawater(world)
    scenario = _scenario(world, controller)
    result = run_scenario(scenario)
    m = result.metrics
    assert m["completed"] and not m["bound_violated"], result.events[:2]
    assert m["gait_cycles"] >= 10
    leg = scenario.build_leg()
    buoyancy = world["rig"].get("buoyancy", 0.0)
    displaced = 0.0
    if medium == "seawater":  # the leg's own buoyancy (its links' collision volumes)
        displaced = 1025.0 * sum(r.volume for r in hydrodynamics_from_geometry(
            leg.model, leg.collision_model))
        assert np.max(np.abs(result.extras["water_buoyancy"][:, 0])) > 0.9 * displaced * 9.81
    weight = (leg.total_mass - displaced + (1.0 - buoyancy) * world["rig"]["load_mass"]) * 9.81
    if displaced > leg.total_mass and controller == "nonsingular":
        # solo12 FL displaces 0.346 kg for its 0.335 kg: it floats. The nonsingular law's
        # steady error under the unmodelled buoyancy lifts the stance foot above its path,
        # and the body rests on the rig's stop (the other legs) instead.
        stance = result.extras["foot_stance"] > 0
        lift = (result.extras["foot_position"] - result.extras["foot_desired"])[stance, 2]
        assert lift.mean() > 0.003
        assert m["mean_stance_normal_force"] < 0.03 * weight
        return
    # the foot is loaded: it carries the body at touchdown and a share of it in stance
    assert m["peak_normal_force"] > weight
    assert m["mean_stance_normal_force"] > 0.03 * weight
    assert m["max_friction_ratio"] <= 0.5 + 1e-9
    assert m["max_penetration"] < 0.01
    assert 0 < m["foot_stance_rms"] < 0.02 and 0 < m["foot_swing_rms"] < 0.02
    assert result.extras["rig_support_force"].min() >= 0.0
