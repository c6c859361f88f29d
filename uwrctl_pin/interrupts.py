"""Deferring SIGINT and SIGTERM over sections that must not be cut in the middle.

Two kinds of code must not see an interrupt half-way:

- creating or removing a temporary file or folder (an interrupt between ``mkstemp`` and the
  ``try`` that removes it leaves the file behind);
- importing a dependency that catches ``BaseException`` during its import (trimesh, which
  yourdfpy imports, does so around its optional imports): an interrupt raised there is
  swallowed and the program runs on as if nothing happened.

Inside :func:`deferred_signals` a SIGINT or SIGTERM is only recorded; when the block ends
the handler that was in place before (Python's KeyboardInterrupt, the CLI's handler, or the
default action) runs once for it. The block is a no-op outside the main thread (signal
handlers can only be changed there, and only the main thread runs them).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["deferred_signals", "DEFERRED_SIGNALS", "EARLY_SIGNALS", "hold_early_signals",
           "is_the_command"]

#: SIGINT / SIGTERM that came while the ``uwrctl`` command imported its modules, before
#: ``uwrctl_pin.cli.main`` installed its handling: ``main`` reports the first as an
#: interrupt (one line, 130 / 143). Python's own handler would raise KeyboardInterrupt
#: inside the console script's ``from uwrctl_pin.cli import main``, outside any handling:
#: a traceback. Only when this process is the command (its console script or ``python -m
#: uwrctl_pin.cli``); a program importing the library keeps its handlers.
EARLY_SIGNALS: list[int] = []
_state = {"command": False}


def is_the_command() -> bool:
    """Whether this process is the ``uwrctl`` command (as :func:`hold_early_signals` found).

    Then an interrupted ``main`` ends the process itself
    (:func:`uwrctl_pin.cli.signals.exit_interrupted`).
    """
    return _state["command"]


#: ``python -m`` of the command's module (a name compared with argv; nothing imports it).
_CLI_MODULE = f"{__name__.rpartition('.')[0]}.cli"


def _command_process() -> bool:
    argv = getattr(sys, "orig_argv", sys.argv)
    script = sys.argv[0].replace("\\", "/").rsplit("/", 1)[-1] if sys.argv else ""
    return script.removesuffix(".exe") in ("uwrctl", "uwrctl-script.py") or any(
        a == "-m" and b == _CLI_MODULE for a, b in zip(argv, argv[1:], strict=False))


def _hold(signum: int, frame: object) -> None:  # noqa: ARG001 - signal handler
    EARLY_SIGNALS.append(signum)


def hold_early_signals() -> None:
    """In the ``uwrctl`` command only: record SIGINT / SIGTERM until ``main`` handles them.

    Called first by ``uwrctl_pin/__init__.py``; a no-op in any other process.
    """
    _state["command"] = _command_process()
    if _state["command"]:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, _hold)


#: The signals :func:`deferred_signals` holds back.
DEFERRED_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then deliver the first one that came."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def record(signum, frame):  # noqa: ARG001 - signal handler signature
        if not pending:
            pending.append(signum)

    previous: dict[int, Any] = {}
    try:
        for signum in DEFERRED_SIGNALS:
            previous[signum] = signal.signal(signum, record)
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
    if pending:
        _deliver(pending[0], previous[pending[0]])


def _deliver(signum: int, handler: Any) -> None:
    """Run what would have run had the signal not been deferred."""
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        os.kill(os.getpid(), signum)  # the default action (terminate) with the restored handler
    # SIG_IGN (or None: a handler installed outside Python): nothing to do
