"""The meshcat server subprocess of a LegViewer, bound to 127.0.0.1 only.

meshcat 0.3.2's own ``meshcat.Visualizer()`` binds its ZeroMQ socket to 127.0.0.1 but its
HTTP/websocket server to every interface (0.0.0.0 and ::), which would expose the viewer to
the network; the subprocess here runs meshcat's ``ZMQWebSocketBridge`` with the tornado
``listen`` address set to 127.0.0.1, and exits when the Python process that started it does.
"""

from __future__ import annotations

import select
import subprocess
import sys
import tempfile
import time
import weakref
from typing import IO, Any

from ..exceptions import OptionalDependencyError, UwrctlError

__all__ = [
    "INSTALL_HINT",
    "MeshcatServer",
    "REPLY_TIMEOUT_MS",
    "SERVER_TIMEOUT",
    "meshcat_visualizer_class",
    "require_meshcat",
    "zmq_module",
]

#: [s] to start the server.
SERVER_TIMEOUT = 30.0
#: [ms] to wait for a reply from the server (get_scene of a mesh-heavy scene).
REPLY_TIMEOUT_MS = 120_000
#: What to do when meshcat is missing.
INSTALL_HINT = "the 3-D viewer needs meshcat: pip install meshcat"

# Run in a subprocess by MeshcatServer: meshcat's server with its HTTP/websocket side on
# 127.0.0.1 only (meshcat's tornado ``app.listen(port)`` binds every interface), and an
# empty /favicon.ico instead of a 404.
SERVER_SCRIPT = r"""
import os
import threading
import time

import tornado.web
from meshcat.servers.zmqserver import ZMQWebSocketBridge


def exit_with_parent(parent):
    # The server must not outlive the Python process that started it (even on SIGKILL).
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(0)


threading.Thread(target=exit_with_parent, args=(os.getppid(),), daemon=True).start()


class NoFavicon(tornado.web.RequestHandler):
    def get(self):
        self.set_status(204)  # not 404: Chromium would log it as a console error


class LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        app.add_handlers(r".*", [(r"/favicon\.ico", NoFavicon)])
        listen = app.listen

        def listen_loopback(port, **kwargs):
            kwargs.setdefault("address", "127.0.0.1")
            return listen(port, **kwargs)

        app.listen = listen_loopback
        return app


bridge = LoopbackBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
bridge.run()
"""



def require_meshcat() -> Any:
    """Import meshcat (and the parts used here), or raise OptionalDependencyError."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        from pinocchio.visualize import MeshcatVisualizer  # noqa: F401
    except ImportError as exc:
        raise OptionalDependencyError(f"{INSTALL_HINT} ({exc})") from exc
    return meshcat


def meshcat_visualizer_class() -> type:
    """Pinocchio's ``MeshcatVisualizer`` class (imported on first use)."""
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


def zmq_module() -> Any:
    """The ``zmq`` module meshcat talks through (imported on first use)."""
    import zmq

    return zmq


class MeshcatServer:
    """A meshcat server subprocess listening on 127.0.0.1 (ZeroMQ and HTTP)."""

    def __init__(self) -> None:
        self._log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-c", SERVER_SCRIPT],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._log,
            bufsize=0,  # unbuffered, so that select() sees every line not yet read
            start_new_session=True,
        )
        self._finalizer = weakref.finalize(self, MeshcatServer._stop, self.proc, self._log)
        try:
            self.zmq_url = self._read_value("zmq_url")
            self.web_url = self._read_value("web_url")
        except BaseException:
            self.stop()
            raise

    def _read_value(self, key: str) -> str:
        deadline = time.monotonic() + SERVER_TIMEOUT
        stdout = self.proc.stdout
        assert stdout is not None  # Popen(stdout=PIPE)
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise UwrctlError(f"the meshcat server did not start in {SERVER_TIMEOUT:g} s"
                                  f"{self._stderr_tail()}")
            ready, _, _ = select.select([stdout], [], [], remaining)
            if not ready:
                continue
            line = stdout.readline().decode("utf-8", "replace").strip()
            if not line and self.proc.poll() is not None:
                raise UwrctlError(f"the meshcat server exited with code {self.proc.returncode}"
                                  f"{self._stderr_tail()}")
            if line.startswith(key + "="):
                return line[len(key) + 1:]

    def _stderr_tail(self) -> str:
        try:
            self._log.seek(0)
            text = self._log.read().decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return ":\n" + "\n".join(text.splitlines()[-10:]) if text else ""

    @staticmethod
    def _stop(proc: subprocess.Popen, log: IO[bytes]) -> None:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()
        log.close()

    def stop(self) -> None:
        """Stop the server (idempotent)."""
        self._finalizer()
