"""``--progress``: the phases of a command as lines on stdout, for scripts and tests.

With ``--progress``, ``uwrctl run`` and ``uwrctl compare`` print one line per phase
(``progress: load``, ``progress: simulate nonsingular``, ``progress: 0.30``,
``progress: write``, ``progress: figures``, ``progress: replace``, ``progress: done``),
flushed at once, so a program driving the CLI can follow it (and a test can send a signal
at a known phase instead of after a sleep).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["add_progress_option", "Phases"]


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
