"""``uwrctl view crab-robot`` and ``uwrctl info crab-robot --terrain`` through the CLI entry
point, without a browser (as tests/test_viewer.py does for a leg): the HTML page's scene
(robot, terrain mesh, water, foot-force arrows) decoded and checked against Pinocchio and
the terrain; the live view's server interrupted with SIGINT; the one-line errors."""

from __future__ import annotations

import base64
import json
import re
import signal
import subprocess
import sys
import threading

import numpy as np
import pinocchio as pin
import pytest

from uwrctl_pin.effects.terrain_spec import parse_terrain
from uwrctl_pin.effects.terrain_stance import stand_on_terrain
from uwrctl_pin.effects.water import DENSITY_PRESETS
from uwrctl_pin.robot import crab_robot

CLI = [sys.executable, "-m", "uwrctl_pin.cli"]
ROUGH = "rough:rms=0.03,length=0.3,seed=1,extent=3,resolution=0.05"


def _one_error_line(status, out, err, *fragments):
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uwrctl: error:"), err
    assert "Traceback" not in err and out == ""
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def _commands(html):
    import umsgpack

    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


# ---------------------------------------------------------------------- info
def test_info_with_terrain_prints_the_stance(cli):
    status, out, err = cli("info", "crab-robot", "--water", "seawater", "--terrain",
                           "slope:angle=5,direction=30")
    assert status == 0 and err == ""
    lines = out.splitlines()
    robot = crab_robot()
    stance = stand_on_terrain(robot, parse_terrain("slope:angle=5,direction=30"),
                              density=DENSITY_PRESETS["seawater"])
    assert "  terrain slope:angle=5,direction=30: slope, 10 x 10 m, 2 x 2 nodes" in out
    rest = next(line for line in lines if line.startswith("  at rest on it in seawater"))
    assert f"body at z = {stance.height:.4g} m" in rest
    assert "  feet touching: L1, L2, L3, R1, R2, R3" in lines
    assert any(line.startswith("  stands: yes") for line in lines)
    forces = next(line for line in lines if line.startswith("  foot forces"))
    submerged = float(sum(stance.forces.values())[2])
    assert f"{submerged:.4g} N up in all" in forces
    assert 150 < submerged < 157  # the 153.7 N submerged weight of docs/crab-robot.md


def test_info_with_terrain_says_when_it_does_not_stand(cli):
    status, out, _ = cli("info", "crab-robot", "--terrain", "slope:angle=60")
    assert status == 0
    assert any(line.startswith("  stands: no, it tips over") for line in out.splitlines())
    assert "foot forces" not in out


@pytest.mark.parametrize("args, fragments", [
    (["info", "crab-robot", "--terrain", "rough:rms=0.03,lenght=0.3"],
     ["unknown key 'lenght'", "did you mean 'length'"]),
    (["info", "crab-robot", "--terrain", "slope:angle=-5"], ["angle=-5 is negative"]),
    (["info", "crab-robot", "--terrain", "rough:rms=0.01,length=0.05,extent=200"],
     ["more than the limit"]),
    (["info", "paper", "--terrain", "flat"], ["--terrain applies to a whole robot"]),
    (["view", "crab-robot", "--terrain", "hilly", "--html", "x.html"],
     ["unknown terrain kind 'hilly'"]),
    (["view", "crab-robot", "--terrain", "flat:height=nan", "--html", "x.html"],
     ["height=nan is not finite"]),
    (["view", "no_such_robot.urdf", "--html", "x.html"], ["no_such_robot.urdf"]),
    (["view", "crab-robt", "--html", "x.html"],
     ["no robot or scenario 'crab-robt'", "did you mean the robot 'crab-robot'"]),
    (["view", "crab-rbt", "--terrain", "flat", "--html", "x.html"],
     ["did you mean the robot 'crab-robot'"]),
    (["view", "crab-robot", "--joints", "L1_coxa_yaw", "--html", "x.html"],
     ["--joints applies to a leg"]),
    (["view", "crab-robot", "--controller", "integral", "--html", "x.html"],
     ["--controller applies to a leg's run"]),
    (["view", "crab-robot", "--fps", "0", "--html", "x.html"], ["fps"]),
    (["view", "paper-4.1", "--terrain", "flat"], ["--terrain applies to a whole robot"]),
    (["view", "paper-4.1", "--water", "seawater"], ["--water applies to a whole robot"]),
])
def test_bad_input_is_one_line(cli, tmp_path, args, fragments):
    _one_error_line(*cli(*args), *fragments)
    assert not (tmp_path / "x.html").exists()


# ---------------------------------------------------------------------- view --html
def test_view_html_shows_the_robot_at_rest_with_its_foot_forces(cli, tmp_path):
    pytest.importorskip("meshcat")
    status, out, err = cli("view", "crab-robot", "--terrain", ROUGH, "--water", "seawater",
                           "--current", "0.3,0,0", "--html", tmp_path / "crab.html")
    assert status == 0, err
    assert f"wrote {tmp_path / 'crab.html'}" in out and "stands: yes" in out
    html = (tmp_path / "crab.html").read_text(encoding="utf-8")
    manifest = json.loads(re.search(r'id="uwrctl-robot-replay">(.*?)</script>', html,
                                    re.S).group(1).replace("<\\/", "</"))
    assert manifest["robot"] == "crab_robot" and manifest["frames"] == 1
    assert manifest["foot_forces"]
    commands = _commands(html)
    objects = {c["path"]: c for c in commands if c["type"] == "set_object"}

    robot = crab_robot()
    terrain = parse_terrain(ROUGH)
    stance = stand_on_terrain(robot, terrain, density=DENSITY_PRESETS["seawater"])
    # The terrain's own mesh is the ground.
    ground = objects["/meshcat/ground"]["object"]["geometries"][0]
    vertices = np.frombuffer(ground["data"]["attributes"]["position"]["array"].data,
                             dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(vertices, terrain.to_mesh().vertices, atol=1e-6)
    assert any(path.startswith("/meshcat/water") for path in objects)
    # The robot's pose in the page is the rest pose: each visual where Pinocchio puts it.
    animation = next(c for c in commands if c["type"] == "set_animation")
    tracks = {(clip["path"], track["name"]): track["keys"]
              for clip in animation["animations"] for track in clip["clip"]["tracks"]}
    data, gdata = robot.model.createData(), robot.visual_model.createData()
    pin.forwardKinematics(robot.model, data, stance.q)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
    for name in ("carapace", "L1_tibia", "R3_foot"):
        gid = next(i for i, obj in enumerate(robot.visual_model.geometryObjects)
                   if obj.name.startswith(name))
        path = f"/meshcat/robot/visuals/{robot.visual_model.geometryObjects[gid].name}"
        position = np.array(tracks[(path, ".position")][0]["value"])
        np.testing.assert_allclose(position, gdata.oMg[gid].translation, atol=1e-9)
    # One arrow per touching foot, from the foot along the force, 1/400 m per newton; the
    # feet in the air get none (a vanishing scale).
    feet = robot.foot_positions(stance.q)
    for leg in robot.legs:
        path = f"/meshcat/overlays/foot_forces/{leg}"
        assert path in objects
        scale = np.array(tracks[(path, ".scale")][0]["value"])
        position = np.array(tracks[(path, ".position")][0]["value"])
        if leg in stance.touching:
            force = stance.forces[leg]
            length = np.linalg.norm(force) / 400.0
            assert scale[1] == pytest.approx(length, rel=1e-6)
            np.testing.assert_allclose(position, feet[leg] + 0.5 * length * force
                                       / np.linalg.norm(force), atol=1e-9)
            x, y, z, w = tracks[(path, ".quaternion")][0]["value"]
            along = pin.Quaternion(w, x, y, z).matrix() @ [0.0, 1.0, 0.0]
            np.testing.assert_allclose(along, force / np.linalg.norm(force), atol=1e-9)
        else:
            assert np.all(scale < 1e-5)


def test_view_of_a_robot_urdf_path(cli, tmp_path):
    """A *_robot.urdf file is a whole robot (flat ground by default)."""
    pytest.importorskip("meshcat")
    from uwrctl_pin.robot import bundled_robot_urdf

    status, out, err = cli("view", bundled_robot_urdf("crab_robot"), "--html",
                           tmp_path / "r.html")
    assert status == 0, err
    assert "feet touching: L1, L2, L3, R1, R2, R3" in out and (tmp_path / "r.html").exists()


# ---------------------------------------------------------------------- live view
def test_live_view_serves_until_ctrl_c(tmp_path):
    """The live view prints its 127.0.0.1 URL and runs until SIGINT: one line, exit 130."""
    pytest.importorskip("meshcat")
    proc = subprocess.Popen([*CLI, "view", "crab-robot", "--terrain", "steps:rise=0.02,"
                             "run=0.2,direction=90"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    watchdog = threading.Timer(120, proc.kill)
    watchdog.start()
    seen = []
    try:
        for line in proc.stdout:
            seen.append(line)
            if line.startswith("meshcat:"):
                proc.send_signal(signal.SIGINT)
                break
        else:
            pytest.fail(f"no meshcat line: {''.join(seen)[-500:]}")
        _, stderr = proc.communicate()
    finally:
        watchdog.cancel()
    assert re.match(r"meshcat: http://127\.0\.0\.1:\d+/static/", seen[-1]), seen[-1]
    assert any(line.startswith("  stands: yes") for line in seen)
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines() == ["uwrctl: interrupted (SIGINT)"]
    assert list(tmp_path.iterdir()) == []
