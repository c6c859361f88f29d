"""Tests of uwrctl_pin.viewer without a browser: recording, HTML export, server, guards.

Each LegViewer starts a private meshcat server subprocess (about 0.3 s), so the paper-leg
viewer is shared by the module where a test does not need a fresh one.
"""

from __future__ import annotations

import base64
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")
umsgpack = pytest.importorskip("umsgpack")

import uwrctl_pin  # noqa: E402
from uwrctl_pin.exceptions import (  # noqa: E402
    NonFiniteError,
    OptionalDependencyError,
    ParameterError,
    ShapeError,
    UwrctlError,
)
from uwrctl_pin.sim.result import Event, SimulationResult  # noqa: E402
from uwrctl_pin.viewer import (  # noqa: E402
    DEFAULT_FPS,
    FAULT_NODE,
    LEG_NODE,
    REFERENCE_NODE,
    LegViewer,
    export_replay,
    show_leg,
)

#: Size limit of the 20 s paper-leg replay at 30 fps (measured: 1 660 481 bytes, of which
#: about 0.85 MB is MeshCat's JavaScript). docs/viewer.md quotes both numbers.
PAPER_REPLAY_LIMIT = 5_000_000


def synthetic_result(leg, duration: float = 20.0, dt: float = 1e-3,
                     faults: tuple[float, ...] = (8.0,)) -> SimulationResult:
    """Build a run by hand: sinusoidal q_d, q = q_d plus a small ripple, fault events."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    phase = np.arange(leg.p)
    q_d = 0.5 * np.sin(2 * np.pi * 0.25 * t[:, None] + phase)
    q = q_d + 0.05 * np.sin(2 * np.pi * 1.0 * t)[:, None]
    zeros = np.zeros_like(q)
    events = [Event(time, "fault_onset", leg.joint_names[0], "test fault") for time in faults]
    return SimulationResult(
        t=t, q=q, v=zeros, q_d=q_d, v_d=zeros, e=q - q_d, bound=np.ones_like(q), tau=zeros,
        tau_applied=zeros, joint_names=leg.joint_names, dt=dt, events=events, leg=leg,
    )


def html_commands(html: str) -> list[dict]:
    """Decode the MeshCat commands embedded in a static HTML export (base64 msgpack)."""
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def html_manifest(html: str) -> dict:
    """Read the JSON manifest export_html adds to the page."""
    match = re.search(r'<script type="application/json" id="uwrctl-replay">(.*?)</script>',
                      html, re.S)
    assert match, "no uwrctl-replay manifest in the HTML"
    return json.loads(match.group(1).replace("<\\/", "</"))


@pytest.fixture(scope="module")
def paper_viewer():
    """One live viewer of the paper's leg for the module (a server subprocess)."""
    viewer = LegViewer(uwrctl_pin.paper_leg())
    yield viewer
    viewer.close()


@pytest.fixture(scope="module")
def paper_result(paper_viewer):
    """Build a 20 s synthetic run of the paper's leg at dt = 1 ms, with a fault at 8 s."""
    return synthetic_result(paper_viewer.leg)


# --------------------------------------------------------------------------- record
@pytest.mark.parametrize("fps", [DEFAULT_FPS, 10, 24.5])
def test_record_has_fps_times_duration_frames(paper_viewer, paper_result, fps):
    """record() downsamples to floor(D fps) + 1 frames, one per 1/fps of sim time."""
    anim = paper_viewer.record(paper_result, fps=fps, play=False)
    duration = paper_result.t[-1] - paper_result.t[0]
    expected = int(np.floor(duration * fps + 1e-9)) + 1
    assert abs(expected - fps * duration) <= 1
    moving = [f"/meshcat/{LEG_NODE}/visuals/{name}"
              for name in paper_viewer.moving_geometry_names]
    clips = {path.lower(): clip for path, clip in anim.clips.items()}
    for path in moving:
        for prop in ("position", "quaternion"):
            frames = clips[path].tracks[prop].frames
            assert len(frames) == expected
            assert frames == list(range(expected))
        assert clips[path].fps == fps


def test_record_skips_still_geometry_and_animates_ghost_and_fault(paper_viewer, paper_result):
    """The base gets no track; the ghost moves; the fault marker pops up at its onset."""
    anim = paper_viewer.record(paper_result, play=False)
    paths = {path.lower() for path in anim.clips}
    assert f"/meshcat/{LEG_NODE}/visuals/body_0" not in paths  # the base does not move
    for name in paper_viewer.moving_geometry_names:
        assert f"/meshcat/{REFERENCE_NODE}/visuals/{name}" in paths
    fault = anim.clips[next(p for p in anim.clips if p.lower() == f"/meshcat/{FAULT_NODE}/fault_0")]
    track = fault.tracks["scale"]
    onset_frame = round(8.0 * DEFAULT_FPS)
    scales = dict(zip(track.frames, (v[0] for v in track.values), strict=True))
    assert scales[0] < 1e-3 and scales[onset_frame - 1] < 1e-3
    assert scales[onset_frame] == pytest.approx(2.0)
    assert scales[max(track.frames)] == pytest.approx(1.0)


def test_record_frames_are_the_nearest_samples(paper_viewer, paper_result):
    """The animated pose of a link at frame k is the leg's pose at t = k / fps."""
    import pinocchio as pin

    leg = paper_viewer.leg
    anim = paper_viewer.record(paper_result, fps=DEFAULT_FPS, play=False)
    name = paper_viewer.moving_geometry_names[-1]
    clip = anim.clips[next(p for p in anim.clips
                           if p.lower() == f"/meshcat/{LEG_NODE}/visuals/{name}")]
    positions = clip.tracks["position"].values
    data = leg.model.createData()
    geom_data = leg.visual_model.createData()
    gid = leg.visual_model.getGeometryId(name)
    for k in (0, 1, 137, 600):
        row = int(round(k / DEFAULT_FPS / paper_result.dt))
        pin.forwardKinematics(leg.model, data, leg.configuration(paper_result.q[row]))
        pin.updateGeometryPlacements(leg.model, data, leg.visual_model, geom_data)
        np.testing.assert_allclose(positions[k], geom_data.oMg[gid].translation, atol=1e-12)


def test_record_stops_at_nonfinite_samples(paper_viewer):
    """A run that blew up is replayed up to its last finite sample, with a warning."""
    result = synthetic_result(paper_viewer.leg, duration=2.0, faults=())
    result.q[1500:] = np.nan
    with pytest.warns(UserWarning, match="not finite"):
        anim = paper_viewer.record(result, fps=10, play=False)
    lengths = {len(track.frames) for clip in anim.clips.values()
               for track in clip.tracks.values()}
    assert lengths == {15}  # t = 0 .. 1.4 s at 10 fps
    result.q[:] = np.nan
    with pytest.raises(NonFiniteError):
        paper_viewer.record(result)


@pytest.mark.parametrize("fps", [0, -1, float("nan"), float("inf")])
def test_record_rejects_bad_fps(paper_viewer, paper_result, fps):
    """The frame rate must be positive and finite."""
    with pytest.raises(ParameterError, match="fps"):
        paper_viewer.record(paper_result, fps=fps)


def test_record_rejects_a_result_of_another_leg(paper_viewer):
    """A result with another number of joints is a ShapeError naming the shape."""
    other = synthetic_result(uwrctl_pin.bundled_leg("uwr_leg_3link"), duration=1.0)
    with pytest.raises(ShapeError, match=r"\(1001, 2\)"):
        paper_viewer.record(other)


def test_animate_plays_to_the_last_frame(paper_viewer):
    """animate() ends at the last sample and shows the fault marker."""
    result = synthetic_result(paper_viewer.leg, duration=1.0, faults=(0.5,))
    paper_viewer.animate(result, fps=20, realtime=False)
    np.testing.assert_array_equal(paper_viewer._q, result.q[-1])
    assert paper_viewer._n_markers == 1


def test_animate_realtime_takes_the_run_duration(paper_viewer):
    """realtime=True paces the frames at the run's speed."""
    import time

    result = synthetic_result(paper_viewer.leg, duration=0.5, faults=())
    start = time.perf_counter()
    paper_viewer.animate(result, fps=20, realtime=True)
    assert 0.45 <= time.perf_counter() - start < 3.0


# --------------------------------------------------------------------------- live view
def test_display_and_reference_check_shapes(paper_viewer):
    """Live calls accept the documented shapes and reject others."""
    paper_viewer.display([0.3, -0.2])
    paper_viewer.show_reference([0.1, 0.2])
    paper_viewer.show_reference(np.zeros((50, 2)))
    paper_viewer.mark_fault(1.0)
    with pytest.raises(ShapeError):
        paper_viewer.display([0.1, 0.2, 0.3])
    with pytest.raises(NonFiniteError):
        paper_viewer.display([np.nan, 0.0])
    with pytest.raises(ShapeError):
        paper_viewer.show_reference(np.zeros((4, 3)))
    with pytest.raises(ParameterError):
        paper_viewer.mark_fault(float("nan"))
    paper_viewer.hide_reference()
    paper_viewer.clear_faults()


def test_mark_fault_adds_to_the_result_onsets(paper_viewer):
    """mark_fault() times join the result's own onsets in a replay, without duplicates."""
    result = synthetic_result(paper_viewer.leg, duration=1.0, faults=(0.5,))
    paper_viewer.mark_fault(0.25)
    paper_viewer.mark_fault(0.5)  # the same as the result's: one marker
    try:
        anim = paper_viewer.record(result, fps=20, play=False)
    finally:
        paper_viewer.clear_faults()
    markers = sorted(p.lower() for p in anim.clips
                     if p.lower().startswith(f"/meshcat/{FAULT_NODE}"))
    assert markers == [f"/meshcat/{FAULT_NODE}/fault_0", f"/meshcat/{FAULT_NODE}/fault_1"]
    assert paper_viewer._last_replay["fault_onsets"] == [0.25, 0.5]


def test_foot_is_the_tip_of_the_last_link(paper_viewer):
    """The paper leg's foot is the tip of link 2 (l1 = l2 = 1 m), not its body frame."""
    q = np.array([0.4, -0.9])
    expected = [np.cos(q[0]) + np.cos(q[0] + q[1]), 0.0, np.sin(q[0]) + np.sin(q[0] + q[1])]
    np.testing.assert_allclose(paper_viewer.foot_positions(q)[0], expected, atol=1e-12)


def test_solo12_foot_is_its_foot_frame():
    """solo12's foot is its FL_FOOT frame."""
    leg = uwrctl_pin.example_robot_leg("solo12")
    with LegViewer(leg, ghost=False) as viewer:
        q = np.array([0.1, 0.5, -1.0])
        np.testing.assert_allclose(viewer.foot_positions(q)[0], leg.frame_positions(q)["FL_FOOT"],
                                   atol=1e-12)


def _listen_addresses(port: int) -> list[str]:
    """Local addresses of the sockets listening on a TCP port (Linux /proc/net)."""
    addresses = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        path = Path(table)
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            local, state = fields[1], fields[3]
            address, hex_port = local.rsplit(":", 1)
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                addresses.append(address)
    return addresses


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc/net/tcp")
def test_server_listens_on_loopback_only(paper_viewer):
    """Both the HTTP/websocket and the ZeroMQ port listen on 127.0.0.1 only."""
    match = re.match(r"http://127\.0\.0\.1:(\d+)/static/", paper_viewer.url)
    assert match, paper_viewer.url
    zmq_port = int(paper_viewer.viewer.window.zmq_url.rsplit(":", 1)[1])
    for port in (int(match.group(1)), zmq_port):
        addresses = _listen_addresses(port)
        assert addresses, f"nothing listens on port {port}"
        assert set(addresses) == {"0100007F"}, f"port {port} listens on {addresses}"


def test_close_stops_the_server_and_is_idempotent():
    """close() ends the server subprocess; later calls raise."""
    viewer = show_leg(uwrctl_pin.paper_leg(), q=[0.2, 0.1])
    proc = viewer._server.proc
    assert proc.poll() is None
    viewer.close()
    assert proc.poll() is not None
    viewer.close()
    with pytest.raises(UwrctlError, match="closed"):
        viewer.display([0.0, 0.0])


def test_draws_into_a_given_visualizer_without_owning_it():
    """viewer=... draws into an existing meshcat.Visualizer; close() leaves its server."""
    with LegViewer(uwrctl_pin.paper_leg(), ghost=False) as owner:
        other = LegViewer(uwrctl_pin.bundled_leg("uwr_leg_3link"), viewer=owner.viewer)
        assert other.url == owner.url and other._server is None
        other.display([0.1, 0.2, -0.3])
        other.close()
        assert owner._server.proc.poll() is None
        owner.display([0.0, 0.0])  # the shared connection still works


def test_leg_without_geometry_is_rejected():
    """A leg loaded with geometry=False cannot be shown."""
    leg = uwrctl_pin.load_leg(uwrctl_pin.legs.bundled_urdf("uwr_leg_2link"), geometry=False)
    with pytest.raises(ParameterError, match="geometry=True"):
        LegViewer(leg)


# --------------------------------------------------------------------------- HTML export
def test_export_html_of_a_20s_paper_run(paper_viewer, paper_result, tmp_path):
    """A 20 s paper-leg replay stays under the size limit and holds the leg's geometry."""
    path = paper_viewer.export_html(paper_result, tmp_path / "sub" / "replay.html")
    assert path == tmp_path / "sub" / "replay.html"
    size = path.stat().st_size
    assert size < PAPER_REPLAY_LIMIT, f"{size} bytes"
    assert [p.name for p in path.parent.iterdir()] == ["replay.html"]  # no temp file left
    html = path.read_text(encoding="utf-8")
    assert "<title>uwr_leg_2link replay (uwrctl_pin)</title>" in html

    manifest = html_manifest(html)
    names = [obj.name for obj in paper_viewer.leg.visual_model.geometryObjects]
    assert manifest["geometry"] == names
    assert manifest["frames"] == 601 and manifest["fps"] == DEFAULT_FPS
    assert manifest["duration"] == pytest.approx(20.0)
    assert manifest["fault_onsets"] == [8.0]

    commands = html_commands(html)
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    for name in names:
        assert f"/meshcat/{LEG_NODE}/visuals/{name}" in objects
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1
    lengths = [len(track["keys"]) for clip in animations[0]["animations"]
               for track in clip["clip"]["tracks"] if track["name"] == ".position"]
    assert max(lengths) == 601


def test_export_replay_of_solo12_embeds_its_meshes(tmp_path):
    """Every solo12 visual is embedded as an STL mesh."""
    leg = uwrctl_pin.example_robot_leg("solo12")
    result = synthetic_result(leg, duration=2.0)
    path = export_replay(result, tmp_path / "solo12.html", fps=15)
    html = path.read_text(encoding="utf-8")
    stl = [c for c in html_commands(html) if c["type"] == "set_object"
           and c["object"]["geometries"]
           and c["object"]["geometries"][0].get("format") == "stl"]
    assert {c["path"].rsplit("/", 1)[1] for c in stl if f"/{LEG_NODE}/" in c["path"]} == {
        obj.name for obj in leg.visual_model.geometryObjects}
    assert html_manifest(html)["frames"] == 31


def test_export_replay_needs_the_leg(paper_result, tmp_path):
    """Without result.leg, export_replay needs leg=..."""
    result = synthetic_result(uwrctl_pin.paper_leg(), duration=0.5)
    result.leg = None
    with pytest.raises(ParameterError, match="leg"):
        export_replay(result, tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()
    path = export_replay(result, tmp_path / "x.html", leg=uwrctl_pin.paper_leg())
    assert path.exists()


def test_export_overwrites_atomically(paper_viewer, tmp_path):
    """An existing file is replaced whole, with no temporary file left."""
    result = synthetic_result(paper_viewer.leg, duration=0.5, faults=())
    path = tmp_path / "replay.html"
    path.write_text("old")
    paper_viewer.export_html(result, path, fps=10)
    assert path.read_text(encoding="utf-8").lstrip().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]


# --------------------------------------------------------------------------- guard
@pytest.mark.parametrize("call", ["viewer", "show_leg", "export_replay"])
def test_missing_meshcat_raises_optional_dependency_error(monkeypatch, tmp_path, call):
    """Without meshcat every entry point raises OptionalDependencyError."""
    for name in [m for m in sys.modules if m == "meshcat" or m.startswith("meshcat.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "meshcat", None)  # makes ``import meshcat`` fail
    leg = uwrctl_pin.paper_leg()
    with pytest.raises(OptionalDependencyError, match="pip install meshcat") as info:
        if call == "viewer":
            LegViewer(leg)
        elif call == "show_leg":
            show_leg(leg)
        else:
            export_replay(synthetic_result(leg, duration=0.1), tmp_path / "x.html")
    assert isinstance(info.value, ImportError)
    assert not (tmp_path / "x.html").exists()
