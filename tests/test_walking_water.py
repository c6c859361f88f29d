"""Walking in water is wet: the stance rig's plant keeps the leg's collision geometry.

Issue #22: the rig rebuilt the model without its geometry, so every link's volume was 0 and
buoyancy, drag and added mass were zero in ``crab-walk`` (in seawater), an explicit
``[water.links.coxa] volume`` applied while femur and tibia stayed dry, and the MuJoCo plant
ran crab-walk although it refuses added mass.
"""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from uwrctl_pin.effects.rig import stance_rig_leg
from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.effects.water.effect import buoyancy_torque
from uwrctl_pin.legs.leg import bundled_leg, example_robot_leg
from uwrctl_pin.scenario import bundled as scenarios
from uwrctl_pin.scenario.spec import parse_scenario, run_scenario
from uwrctl_pin.walking import leg_with_foot

RHO = 1025.0


def _crab_walk(duration: float, water: bool = True, links: dict | None = None):
    data = tomllib.loads((pathlib.Path(scenarios.__file__).parent / "crab-walk.toml")
                         .read_text())
    data["simulation"]["duration"] = duration
    if not water:
        del data["water"]
    elif links:
        data["water"]["links"] = links
    return parse_scenario(data, "<crab-walk>")


@pytest.fixture(scope="module")
def wet_and_dry():
    return (run_scenario(_crab_walk(0.5)), run_scenario(_crab_walk(0.5, water=False)))


def _links(result) -> dict:
    water = next(e for e in result.info["plant"]["effects"] if e["effect"] == "water")
    return water["links"]


def test_the_rig_plant_keeps_every_moving_links_shapes():
    for leg in (bundled_leg("uwr_leg_3link"), example_robot_leg("solo12")):
        fixed = {r.link: r.volume for r in hydrodynamics_from_geometry(
            leg.model, leg.collision_model) if r.sources["volume"] == "geometry"}
        rig = stance_rig_leg(leg, 1.0)
        on_rig = {r.link: r for r in hydrodynamics_from_geometry(rig.model,
                                                                 rig.collision_model)}
        assert fixed, leg.name
        for link, volume in fixed.items():
            assert on_rig[link].sources["volume"] == "geometry", (leg.name, link)
            assert on_rig[link].volume == pytest.approx(volume, rel=1e-12)
        # The base's shapes (trunk, locked legs) went with its inertia: only the leg's remain.
        assert rig.collision_model.ngeoms == sum(
            1 for o in leg.collision_model.geometryObjects if o.parentJoint > 0)


def test_crab_walk_in_seawater_has_buoyancy_on_every_link_with_geometry(wet_and_dry):
    wet, _ = wet_and_dry
    links = _links(wet)
    shaped = {name: rec for name, rec in links.items() if rec["shapes"]}
    assert set(shaped) == {"coxa", "femur", "tibia"}
    # Closed form of the URDF's cylinders, pi r^2 L.
    volumes = {"coxa": math.pi * 0.025 ** 2 * 0.08, "femur": math.pi * 0.02 ** 2 * 0.25,
               "tibia": math.pi * 0.015 ** 2 * 0.3}
    for name, rec in shaped.items():
        assert rec["sources"]["volume"] == "geometry"
        assert rec["volume"] == pytest.approx(volumes[name], rel=1e-12)
    buoyancy = wet.extras["water_buoyancy"]  # (N, nv): slider, coxa, femur, tibia
    # On the vertical slider the buoyancy is the whole leg's rho g V, at every tick.
    np.testing.assert_allclose(buoyancy[:, 0], RHO * 9.81 * sum(volumes.values()),
                               rtol=1e-9)
    # On the joints: the fixed-base leg's buoyancy torque at the same joint angles (a
    # vertical force's moment does not depend on the hip's height). The signal is the
    # tick's last RK4 stage, the state at the end of the tick: the next sample.
    leg, _ = leg_with_foot(bundled_leg("uwr_leg_3link"))
    for k in range(0, wet.q.shape[0] - 1, 50):
        expected = buoyancy_torque(leg, wet.q[k + 1], RHO)
        np.testing.assert_allclose(buoyancy[k, 1:], expected, rtol=0, atol=2e-3)
    # The pitch joints (horizontal axes) feel it; the coxa (vertical axis) cannot.
    assert np.all(np.abs(buoyancy[:, 2]) > 0.5) and np.all(np.abs(buoyancy[:, 3]) > 0.01)
    assert np.max(np.abs(wet.extras["water_drag"][:, 1:])) > 0
    assert np.max(np.abs(wet.extras["water_added"][:, 1:])) > 0


def test_the_water_changes_the_walk(wet_and_dry):
    wet, dry = wet_and_dry
    assert wet.metrics["completed"] and dry.metrics["completed"]
    assert "water" not in [e["effect"] for e in dry.info["plant"]["effects"]]
    buoyant = RHO * 9.81 * (math.pi * (0.025 ** 2 * 0.08 + 0.02 ** 2 * 0.25
                                       + 0.015 ** 2 * 0.3))  # 6.87 N
    # The seabed carries the leg's submerged weight: less by about the leg's buoyancy.
    unloaded = (dry.extras["contact_normal_force"].mean()
                - wet.extras["contact_normal_force"].mean())
    assert 0.5 * buoyant < unloaded < 1.5 * buoyant
    # The controller holds the femur against less weight, and the joints move differently.
    assert abs(wet.tau[:, 1].mean() - dry.tau[:, 1].mean()) > 0.2
    assert np.max(np.abs(wet.q - dry.q)) > 1e-3


def test_an_explicit_link_volume_applies_beside_the_others_geometry():
    wet = run_scenario(_crab_walk(0.02, links={"coxa": {"volume": 1e-3}}))
    links = _links(wet)
    assert links["coxa"]["volume"] == 1e-3 and links["coxa"]["sources"]["volume"] == "file"
    for name in ("femur", "tibia"):
        assert links[name]["volume"] > 0 and links[name]["sources"]["volume"] == "geometry"
    total = 1e-3 + links["femur"]["volume"] + links["tibia"]["volume"]
    np.testing.assert_allclose(wet.extras["water_buoyancy"][:, 0], RHO * 9.81 * total,
                               rtol=1e-9)


def test_crab_walk_on_mujoco_is_refused_by_name_added_mass(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "uwrctl_pin.cli", "run", "crab-walk",
                           "--plant", "mujoco", "--duration", "0.01", "--out",
                           str(tmp_path / "mj"), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "'water' adds inertia (added mass)" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "mj").exists()
