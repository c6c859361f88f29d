"""MuJoCo's warnings, routed to the run instead of a file in the caller's directory.

MuJoCo's default warning handler prints and appends to ``MUJOCO_LOG.TXT`` in the current
directory. While a :class:`MujocoPlant` calls MuJoCo, :func:`routed_warnings` installs a
handler that keeps the text for the plant (which reports it with the run's events) and
logs it on the ``uwrctl_pin.mujoco`` logger; the caller's own handler is put back after,
so nothing of the caller's process changes.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from typing import Any

__all__ = ["LOGGER", "routed_warnings"]

#: Where MuJoCo's warnings go (besides the plant's record of them).
LOGGER = logging.getLogger("uwrctl_pin.mujoco")


@contextlib.contextmanager
def routed_warnings(mujoco: Any, sink: list[str]) -> Iterator[None]:
    """Within the block, MuJoCo's warnings are appended to ``sink`` and logged."""
    previous = mujoco.get_mju_user_warning()

    def handle(message: str) -> None:
        text = str(message).strip()
        sink.append(text)
        LOGGER.warning("MuJoCo: %s", text)

    mujoco.set_mju_user_warning(handle)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)
