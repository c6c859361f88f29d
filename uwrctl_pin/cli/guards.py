"""Checks of command-line values that set an amount of work (limits: uwrctl_pin.limits)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .. import limits
from ..exceptions import ParameterError

if TYPE_CHECKING:
    from ..sim.result import SimulationResult

__all__ = ["check_replay", "check_bench_repeat", "check_bench_realtime"]


def check_replay(result: SimulationResult, fps: float) -> None:
    """Refuse ``--fps`` that is not a positive number or gives too many replay frames.

    Raises:
        ParameterError: Names --fps, its value and the limit.
    """
    if not math.isfinite(fps) or fps <= 0:
        raise ParameterError(f"--fps must be a positive number, got {fps!r}")
    duration = float(result.t[-1] - result.t[0]) if len(result.t) else 0.0
    try:
        limits.check_replay_frames(duration, fps)
    except ParameterError as exc:
        raise ParameterError(f"--fps {fps:g}: {exc}") from None


def check_bench_repeat(repeat: int) -> None:
    """Refuse ``--repeat`` outside 1 .. MAX_BENCH_REPEAT.

    Raises:
        ParameterError: Names --repeat and the valid range.
    """
    if not 1 <= repeat <= limits.MAX_BENCH_REPEAT:
        raise ParameterError(f"--repeat must be between 1 and {limits.MAX_BENCH_REPEAT}, "
                             f"got {repeat}")


def check_bench_realtime(seconds: float, busy: int, fifo: int | None) -> None:
    """Refuse ``--seconds``, ``--busy`` or ``--fifo`` outside their ranges.

    Raises:
        ParameterError: Names the option, its value and the valid range.
    """
    if not (math.isfinite(seconds) and 0 < seconds <= limits.MAX_BENCH_SECONDS):
        raise ParameterError(f"--seconds must be a time in (0, {limits.MAX_BENCH_SECONDS:g}] "
                             f"s, got {seconds!r}")
    if not 0 <= busy <= limits.MAX_BENCH_BUSY:
        raise ParameterError(f"--busy must be between 0 and {limits.MAX_BENCH_BUSY}, got {busy}")
    if fifo is not None and not 1 <= fifo <= 99:
        raise ParameterError(f"--fifo must be a SCHED_FIFO priority between 1 and 99, got "
                             f"{fifo}")
