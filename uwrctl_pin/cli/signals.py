"""How ``uwrctl`` stops on SIGINT (Ctrl-C) and SIGTERM: clean up, one line, 130 or 143.

:func:`install` runs first in :func:`uwrctl_pin.cli.main`, before any heavy import. Both
signals then raise :class:`Interrupted` (a :class:`KeyboardInterrupt`, so every ``finally``
and every ``except KeyboardInterrupt`` cleanup runs: temporary files and staging folders
are removed), and ``main`` prints ``uwrctl: interrupted (SIGINT)`` and returns
:func:`exit_status` (128 + the signal number: 130 for SIGINT, 143 for SIGTERM).

Sections that must not be cut (creating a temporary file, importing trimesh, which catches
``BaseException`` while it imports) hold the signal back with
:func:`uwrctl_pin.interrupts.deferred_signals` and deliver it when they end.

The subcommands' modules are imported only when a command runs (:func:`lazy`), inside
``main``'s error handling, so that an interrupt during those imports is reported like any
other.
"""

from __future__ import annotations

import importlib
import signal
from collections.abc import Callable
from typing import Any

__all__ = ["Interrupted", "install", "exit_status", "exit_interrupted", "signal_name", "lazy",
           "lazy_module", "HANDLED_SIGNALS"]

#: The signals the CLI turns into a clean stop.
HANDLED_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signum`` says which."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signal_name(signum))
        self.signum = int(signum)


def signal_name(signum: int) -> str:
    """``SIGINT``, ``SIGTERM``, ... for a signal number."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _raise_interrupted(signum, frame):  # noqa: ARG001 - signal handler signature
    raise Interrupted(signum)


def install() -> None:
    """Make SIGINT and SIGTERM raise :class:`Interrupted` (main thread only)."""
    for signum in HANDLED_SIGNALS:
        signal.signal(signum, _raise_interrupted)


def exit_status(exc: BaseException) -> int:
    """128 + the signal number (130 for a plain KeyboardInterrupt, i.e. SIGINT)."""
    return 128 + getattr(exc, "signum", int(signal.SIGINT))


def exit_interrupted(status: int) -> None:
    """End the interrupted ``uwrctl`` process now, with ``status``, without finalising.

    Called by :func:`uwrctl_pin.cli.main` once the interrupt is reported, when this process
    is the command (not when ``main`` is called from Python): every ``finally`` has run
    (temporary files and staging folders are gone) and the line is printed. The
    interpreter's finalisation is skipped (``os._exit`` after flushing stdout, stderr and
    the logging handlers): a thread still running there (a compiled kernel's, a C
    extension's, Dask's IO loop) made it abort with ``Fatal Python error: PyThreadState_Get
    ... finalizing`` (status 134) instead of 143.
    """
    import os
    import sys

    if "logging" in sys.modules:
        sys.modules["logging"].shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):  # closed, a broken pipe
            pass
    os._exit(status)


def lazy(module: str, name: str) -> Callable[..., Any]:
    """A function that imports ``module`` on its first call and calls its ``name``.

    Used for the command registry: building ``COMMANDS`` then imports nothing heavy.
    """

    def call(*args, **kwargs):
        return getattr(importlib.import_module(module), name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    call.__doc__ = f"{module}.{name}, imported on first use."
    return call


class _LazyModule:
    """Attribute ``x`` is :func:`lazy` (module, x): nothing is imported until a call."""

    def __init__(self, module: str):
        self.__module_name = module

    def __getattr__(self, name: str) -> Callable[..., Any]:
        if name.startswith("__"):
            raise AttributeError(name)
        return lazy(self.__module_name, name)


def lazy_module(module: str) -> Any:
    """A stand-in for ``module`` whose functions import it on their first call."""
    return _LazyModule(module)
