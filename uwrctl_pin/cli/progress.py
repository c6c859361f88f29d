"""Progress of a command: a bar for people (tqdm), phase lines for programs.

The bar (:class:`ProgressBar`, and the sweep's) is tqdm on stderr: off with ``--quiet`` and
when stderr is not a terminal. ``--progress`` is the other audience:

With ``--progress``, ``uwrctl run`` and ``uwrctl compare`` print one line per phase
(``progress: load``, ``progress: simulate nonsingular``, ``progress: 0.30``,
``progress: write``, ``progress: figures``, ``progress: replace``, ``progress: done``),
flushed at once, so a program driving the CLI can follow it (and a test can send a signal
at a known phase instead of after a sleep).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

__all__ = ["add_progress_option", "Phases", "ProgressBar"]


def add_progress_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--progress`` to a subcommand."""
    parser.add_argument("--progress", action="store_true",
                        help="print each phase (and tenths of the simulation) as a line "
                        "'progress: ...' on stdout")


class Phases:
    """Prints ``progress: <phase>`` lines when enabled; silent otherwise."""

    def __init__(self, enabled: bool):
        self.enabled = bool(enabled)

    def __call__(self, phase: str) -> None:
        """Announce a phase."""
        if self.enabled:
            print(f"progress: {phase}", flush=True)

    def fractions(self, inner: Callable[[float], None] | None = None
                  ) -> Callable[[float], None]:
        """A simulate progress callback printing each tenth (and calling ``inner``)."""
        last = [-1]

        def report(fraction: float) -> None:
            if inner is not None:
                inner(fraction)
            tenth = int(10 * fraction)
            if self.enabled and tenth != last[0]:
                last[0] = tenth
                print(f"progress: {tenth / 10:.1f}", flush=True)

        return report


class ProgressBar:
    """A simulation's progress as a tqdm bar on stderr (a ``simulate`` progress callback).

    Silent with ``quiet`` or when stderr is not a terminal (tqdm's own rule, ``disable=None``).
    """

    def __init__(self, label: str, quiet: bool = False):
        self.label = label
        self.quiet = bool(quiet)
        self._bar: Any = None  # a tqdm bar, made on the first call
        self._last = 0

    def __call__(self, fraction: float) -> None:
        """Show the completed fraction (0..1)."""
        if self.quiet:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=100, desc=self.label, unit="%", file=sys.stderr,
                             disable=None, leave=False, dynamic_ncols=True)
        percent = min(100, int(100 * fraction))
        if percent > self._last:
            self._bar.update(percent - self._last)
            self._last = percent
        if fraction >= 1.0:
            self._bar.close()
