"""A walking run's metrics, figures, meshcat overlays, TOML round trip and CLI."""

from __future__ import annotations

import dataclasses
import tomllib

import meshcat.animation as ma
import meshcat.path
import numpy as np
import pytest

from uwrctl_pin.cli import main
from uwrctl_pin.results.walking_figures import plot_walking
from uwrctl_pin.scenario.spec import load_scenario, parse_scenario, run_scenario
from uwrctl_pin.viewer.walking import WALKING_NODE, add_walking_scene, force_arrow_transform

WALKING_KEYS = {"foot_stance_rms", "foot_stance_max", "foot_swing_rms", "foot_swing_max",
                "peak_contact_force", "peak_normal_force", "max_penetration", "slip_distance",
                "max_friction_ratio", "mean_stance_normal_force", "E1", "E2", "T0",
                "min_margin"}


@pytest.fixture(scope="module")
def crab_run():
    return run_scenario("crab-walk", duration=1.2)


def test_crab_walk_metrics(crab_run):
    m = crab_run.metrics
    assert WALKING_KEYS <= set(m), WALKING_KEYS - set(m)
    assert m["completed"]
    assert m["walking_speed"] == pytest.approx(0.1 / 0.6)
    assert m["max_friction_ratio"] <= 0.5 + 1e-9
    # the foot path metric is the distance to the planned path: 0 on the plan itself
    extras = crab_run.extras
    assert extras["foot_position"].shape == extras["foot_desired"].shape == (len(crab_run.t), 3)
    err = np.linalg.norm(extras["foot_position"] - extras["foot_desired"], axis=1)
    stance = extras["foot_stance"].astype(bool)
    assert m["foot_stance_max"] == pytest.approx(err[stance].max())
    assert m["foot_swing_rms"] == pytest.approx(np.sqrt(np.mean(err[~stance] ** 2)))


def test_walking_figures_are_written(crab_run, tmp_path):
    paths = plot_walking(crab_run, tmp_path)
    for name in ("foot_path", "contact_force"):
        assert paths[name].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


class _Recorder:
    """The part of a meshcat.Visualizer the overlays use, recording what they send."""

    def __init__(self, path=None, log=None):
        self.path = path or meshcat.path.Path(("meshcat",))
        self.log = log if log is not None else []

    def __getitem__(self, name):
        return _Recorder(self.path.append(name), self.log)

    def set_object(self, geometry, material=None):
        self.log.append(("object", self.path.lower(), type(geometry).__name__))

    def set_transform(self, matrix):
        self.log.append(("transform", self.path.lower(), np.array(matrix)))

    def set_property(self, key, value):
        self.log.append(("property", self.path.lower(), key, value))


def test_meshcat_overlays(crab_run):
    vis = _Recorder()
    anim = ma.Animation(default_framerate=20)
    drawn = add_walking_scene(vis, crab_run, animation=anim, fps=20)
    assert set(drawn["nodes"]) == {"desired_path", "foot_trace", "seabed", "force"}
    assert drawn["frames"] == len(np.arange(0, crab_run.t[-1] + 1e-12, 1 / 20))
    objects = {entry[1]: entry[2] for entry in vis.log if entry[0] == "object"}
    assert objects[f"/meshcat/{WALKING_NODE}/seabed"] == "Box"
    assert objects[f"/meshcat/{WALKING_NODE}/force"] == "Cylinder"
    clips = {path.lower() for path in anim.clips}
    assert any(p.endswith("walking/force") for p in clips)
    assert any(p.endswith("walking/seabed") for p in clips)
    # the arrow: along the force, based at the foot, scale m per N
    T, length = force_arrow_transform([1.0, 2.0, 3.0], [0.0, 3.0, 4.0], 0.1)
    assert length == pytest.approx(0.5)
    assert np.allclose(T[:3, 1], [0.0, 0.6, 0.8])
    assert np.allclose(T[:3, 3], np.array([1.0, 2.0, 3.0]) + 0.25 * np.array([0, 0.6, 0.8]))
    assert np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3))


def test_walking_scenario_round_trips_through_toml():
    scenario = load_scenario("crab-walk")
    text = scenario.to_toml()
    again = parse_scenario(tomllib.loads(text), "<round-trip>")
    for name in ("gait", "contact", "rig"):
        assert again.world[name].to_table() == scenario.world[name].to_table()
    assert dataclasses.asdict(again.world["gait"].parameters) == \
        dataclasses.asdict(scenario.world["gait"].parameters)


def test_cli_walks_any_leg(tmp_path, capsys):
    status = main(["run", "--robot", "solo12", "--gait",
                   "step=0.04,height=0.03,period=0.5,duty=0.6,center=0:0.06:-0.2",
                   "--foot", "FL_FOOT", "--duration", "0.6", "--out", str(tmp_path),
                   "--quiet", "--no-figures"])
    assert status == 0
    assert "generic-solo12-walk" in capsys.readouterr().out
    assert (tmp_path / "metrics.json").is_file()


@pytest.mark.parametrize("args, message", [
    (["--gait", "duty=1.5"], "duty factor must lie in (0, 1)"),
    (["--gait", "period=-1"], "period must be > 0"),
    (["--gait", "height=-0.1"], "height must be >= 0"),
    (["--gait", "step=0.1,center=0:0.06:-0.2", "--foot", "PAW"], "no frame 'PAW'; its frames:"),
    (["--gait", "center=0:0.06:-0.5"], "cannot reach the point"),
    (["--gait", "stride=2"], "cannot read 'stride=2'"),
    (["--foot", "FL_FOOT"], "--foot names the foot of a gait"),
])
def test_cli_bad_walking_input_is_one_line_and_exit_2(args, message, capsys):
    status = main(["run", "--robot", "solo12", *args, "--duration", "0.1", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("uwrctl: error: ") and err.count("\n") == 1
    assert message in err
