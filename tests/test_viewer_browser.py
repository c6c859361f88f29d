"""The viewer in a real browser: headless Debian Chromium driven by Playwright.

For the paper's leg (boxes, cylinders, spheres) and solo12's FL leg (STL meshes), in the
live view (the private meshcat server's URL) and in the exported HTML (file://):

* every visual of the leg becomes a three.js mesh in ``viewer.scene_tree``;
* the leg draws pixels: screenshots with the ``leg`` node shown and hidden differ;
* the animation moves the last link: at two ``viewer.animator.seek`` times its world pose
  is the one Pinocchio computes for the samples at those times, and they differ;
* the fault marker is hidden before the onset and shown after it;
* the page logs no console error and raises no page error.

Runtime: about 20 s in all (Chromium starts once for the module).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from browser import changed_fraction, chromium, chromium_available, open_page
from test_viewer import synthetic_result

import uwrctl_pin
from uwrctl_pin.viewer import FAULT_NODE, LEG_NODE, REFERENCE_NODE, TRACE_NODE, LegViewer

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not chromium_available(),
                       reason="needs headless Chromium at /usr/bin/chromium "
                              "(apt-get install chromium chromium-driver)"),
]

#: Least fraction of the 800x600 screenshot the leg must cover (measured: 0.8-1.1 % for
#: the paper leg's thin links, about 6 % for the whole solo12 robot).
MIN_LEG_PIXELS = 0.003
DURATION = 6.0
FAULT_AT = 3.0
T1, T2 = 1.0, 2.5  # seek times [s] (sim time from the first sample)

LEGS = {
    "paper": uwrctl_pin.paper_leg,
    "solo12": lambda: uwrctl_pin.example_robot_leg("solo12"),
}


@pytest.fixture(scope="module")
def browser_context():
    """One headless Chromium for the module."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.fail("the browser tests need playwright: pip install playwright "
                    "(the system Chromium is used; no `playwright install`)")
    with chromium() as context:
        yield context


@pytest.fixture(scope="module", params=sorted(LEGS))
def case(request):
    """(leg, synthetic run of DURATION s with a fault at FAULT_AT s) for each leg."""
    leg = LEGS[request.param]()
    return leg, synthetic_result(leg, duration=DURATION, faults=(FAULT_AT,))


def scene_path(node: str, *names: str) -> list[str]:
    """Path in ``viewer.scene_tree`` of a LegViewer node."""
    return ["meshcat", *node.split("/"), *names]


def expected_translation(leg, q: np.ndarray, name: str) -> np.ndarray:
    """World position of a visual's origin at leg coordinates q, from Pinocchio."""
    data = leg.model.createData()
    geom_data = leg.visual_model.createData()
    pin.forwardKinematics(leg.model, data, leg.configuration(q))
    pin.updateGeometryPlacements(leg.model, data, leg.visual_model, geom_data)
    return np.array(geom_data.oMg[leg.visual_model.getGeometryId(name)].translation)


def check_drawn(page, viewer: LegViewer) -> None:
    """All visuals (leg and ghost) are meshes and the leg covers many pixels."""
    leg_paths = [scene_path(LEG_NODE, "visuals", name) for name in viewer.geometry_names]
    ghost_paths = [scene_path(REFERENCE_NODE, "visuals", name)
                   for name in viewer.moving_geometry_names]
    page.wait_for_meshes(leg_paths + ghost_paths + [scene_path(TRACE_NODE)])
    shown = page.screenshot()
    page.set_visible(scene_path(LEG_NODE), False)
    hidden = page.screenshot()
    page.set_visible(scene_path(LEG_NODE), True)
    shown_again = page.screenshot()
    leg_pixels = changed_fraction(shown, hidden)
    assert leg_pixels > MIN_LEG_PIXELS, f"the leg changes only {leg_pixels:.3%} of the pixels"
    assert changed_fraction(shown, shown_again) < 0.1 * leg_pixels, "rendering is not stable"


def check_animation(page, viewer: LegViewer, result) -> None:
    """Seeking moves the last link to Pinocchio's pose; the fault marker pops up."""
    duration = page.wait_for_animation()
    assert duration == pytest.approx(result.t[-1] - result.t[0], abs=1.0 / 30)
    name = viewer.moving_geometry_names[-1]
    node = scene_path(LEG_NODE, "visuals", name)
    marker = scene_path(FAULT_NODE, "fault_0")
    poses = []
    for t in (T1, T2):
        page.seek(t)
        poses.append(page.world_matrix(node)[:3, 3])
        row = int(np.argmin(np.abs(result.t - (result.t[0] + t))))
        np.testing.assert_allclose(poses[-1], expected_translation(viewer.leg, result.q[row], name),
                                   atol=1e-5, err_msg=f"pose of {name} at t = {t} s")
        scale = np.linalg.norm(page.world_matrix(marker)[:3, 0])
        assert scale < 1e-3, f"fault marker shown before the onset (scale {scale:g})"
    moved = float(np.linalg.norm(poses[1] - poses[0]))
    assert moved > 0.02, f"{name} moved only {moved:.4f} m between {T1} s and {T2} s"
    page.seek(FAULT_AT + 1.0)
    assert np.linalg.norm(page.world_matrix(marker)[:3, 0]) == pytest.approx(1.0, abs=1e-3)


def test_live_view_draws_and_animates(browser_context, case):
    """The live view of the private server (http://127.0.0.1:<port>/static/)."""
    leg, result = case
    with LegViewer(leg) as viewer:
        viewer.display(result.q[len(result.t) // 3])
        viewer.show_reference(result.q_d)
        with open_page(browser_context, viewer.url) as page:
            check_drawn(page, viewer)
            viewer.record(result)  # reaches the open page through the websocket
            check_animation(page, viewer, result)
            assert not page.errors, page.errors


def test_exported_html_draws_and_animates(browser_context, case, tmp_path):
    """The self-contained HTML export, opened from file:// with the server gone."""
    leg, result = case
    with LegViewer(leg) as viewer:
        path = viewer.export_html(result, tmp_path / "replay.html")
    with open_page(browser_context, path.resolve().as_uri()) as page:
        page.wait_for_animation()
        page.seek(T1)  # stop the autoplay, so that the leg stands still for the screenshots
        check_drawn(page, viewer)
        check_animation(page, viewer, result)
        assert not page.errors, page.errors
