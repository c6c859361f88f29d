"""Drive a headless Debian Chromium with Playwright to check what MeshCat pages draw.

Only the system Chromium is used (``/usr/bin/chromium``, from ``apt-get install chromium``):
Playwright's own browser download is not needed. The flags make WebGL render through
SwiftShader without a GPU or a sandbox, and keep Chromium off the network.

The MeshCat page exposes ``window.viewer`` (a ``MeshCat.Viewer``); its objects live in
``viewer.scene_tree`` (``SceneNode``s with ``children`` by name and a three.js ``object``);
``viewer.animator`` holds the three.js ``AnimationMixer`` actions of ``set_animation``.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
WIDTH, HEIGHT = 800, 600

# Find a scene node without creating it (SceneNode.find creates missing nodes).
_NODE_JS = """
(path) => {
    let node = window.viewer && window.viewer.scene_tree;
    if (!node) return null;
    for (const name of path) {
        node = node.children[name];
        if (node === undefined) return null;
    }
    return node;
}
"""


def chromium_available() -> bool:
    """Whether the system Chromium is installed."""
    return os.access(CHROMIUM, os.X_OK)


def playwright_available() -> bool:
    """Whether the playwright Python package is installed."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass
class Page:
    """A Playwright page plus the errors it logged (console errors and uncaught ones)."""

    page: object
    errors: list[str] = field(default_factory=list)

    # ------------------------------------------------------------------ scene
    def evaluate(self, script: str, arg: object = None) -> object:
        """Run a JS function in the page."""
        return self.page.evaluate(script, arg)

    def missing_meshes(self, paths: list[list[str]]) -> list[str]:
        """Those of the scene paths (each ending at a geometry node) without a drawn mesh.

        A geometry node ``.../<name>`` holds its three.js object at ``.../<name>/<object>``
        once MeshCat has parsed it (STL meshes included).
        """
        return self.evaluate(
            f"""(paths) => {{
                const find = {_NODE_JS};
                return paths.filter(p => {{
                    const n = find(p.concat(["<object>"]));
                    return !(n && n.object && (n.object.isMesh || n.object.isLine));
                }}).map(p => p.join("/"));
            }}""",
            paths,
        )

    def wait_for_meshes(self, paths: list[list[str]], timeout: float = 20.0) -> None:
        """Poll until every path holds a mesh, else raise AssertionError naming the missing."""
        import time

        deadline = time.monotonic() + timeout
        missing = self.missing_meshes(paths)
        while missing and time.monotonic() < deadline:
            self.page.wait_for_timeout(100)
            missing = self.missing_meshes(paths)
        assert not missing, f"not drawn after {timeout:g} s: {missing}; errors: {self.errors}"

    def wait_for_animation(self, timeout: float = 20.0) -> float:
        """Poll until an animation is loaded; returns its duration [s]."""
        self.page.wait_for_function(
            "() => window.viewer && viewer.animator && viewer.animator.actions.length > 0 "
            "&& viewer.animator.duration > 0",
            timeout=timeout * 1000,
        )
        return float(self.evaluate("() => viewer.animator.duration"))

    def set_visible(self, path: list[str], visible: bool) -> None:
        """Show or hide a scene node (what MeshCat's set_property('visible') does)."""
        self.evaluate(
            f"""([path, visible]) => {{
                const n = ({_NODE_JS})(path);
                if (!n) throw new Error("no scene node " + path.join("/"));
                n.set_property("visible", visible);
                viewer.set_dirty();
            }}""",
            [path, visible],
        )

    def seek(self, t: float) -> None:
        """Pause the animation and show it at time t [s] (animator.seek)."""
        self.evaluate(
            """(t) => {
                const a = viewer.animator;
                a.pause();
                for (const action of a.actions) {
                    action.enabled = true;
                    action.paused = false;
                    action.play();   // only active actions are evaluated by the mixer
                }
                a.seek(t);
            }""",
            t,
        )

    def world_matrix(self, path: list[str]) -> np.ndarray:
        """Transform (4x4) of a scene node's three.js object in the MeshCat world (z up).

        three.js's world is y up: MeshCat turns its whole scene by -90 deg about x, so this
        is ``inverse(scene.matrixWorld) @ object.matrixWorld``.
        """
        scene, obj = self.evaluate(
            f"""(path) => {{
                const n = ({_NODE_JS})(path);
                if (!n) throw new Error("no scene node " + path.join("/"));
                n.object.updateWorldMatrix(true, false);
                return [Array.from(viewer.scene.matrixWorld.elements),
                        Array.from(n.object.matrixWorld.elements)];
            }}""",
            path,
        )
        # three.js stores matrices column-major.
        scene = np.array(scene, dtype=float).reshape(4, 4).T
        obj = np.array(obj, dtype=float).reshape(4, 4).T
        return np.linalg.solve(scene, obj)

    # ------------------------------------------------------------------ pixels
    def render(self) -> None:
        """Render now and let two animation frames pass."""
        self.evaluate(
            """() => new Promise(resolve => {
                viewer.set_dirty();
                viewer.render();
                requestAnimationFrame(() => requestAnimationFrame(resolve));
            })"""
        )

    def screenshot(self) -> np.ndarray:
        """Render afresh and return the page as an (H, W, 3) uint8 array."""
        from PIL import Image

        self.render()
        png = self.page.screenshot(type="png")
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def changed_fraction(a: np.ndarray, b: np.ndarray, threshold: int = 24) -> float:
    """Fraction of pixels whose largest channel difference exceeds ``threshold``."""
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)
    return float(np.mean(diff > threshold))


@contextmanager
def chromium() -> Iterator[object]:
    """Run a headless system Chromium with a fresh profile; yields its BrowserContext."""
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="uwrctl-chromium-")
    try:
        with sync_playwright() as pw:
            context = pw.chromium.launch_persistent_context(
                profile,
                executable_path=CHROMIUM,
                headless=True,
                args=CHROMIUM_FLAGS,
                viewport={"width": WIDTH, "height": HEIGHT},
            )
            try:
                yield context
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


@contextmanager
def open_page(context: object, url: str, timeout: float = 30.0) -> Iterator[Page]:
    """Open url in a new tab of ``context``, collecting console errors and page errors."""
    page = context.new_page()
    wrapped = Page(page)

    def on_console(msg) -> None:
        if msg.type == "error":
            wrapped.errors.append(f"console.error: {msg.text}")

    page.on("console", on_console)
    page.on("pageerror", lambda exc: wrapped.errors.append(f"page error: {exc}"))
    try:
        page.goto(url, wait_until="load", timeout=timeout * 1000)
        page.wait_for_function("() => window.viewer && window.viewer.scene_tree",
                               timeout=timeout * 1000)
        yield wrapped
    finally:
        page.close()
