"""The MuJoCo bridge: MuJoCo's process-wide warning handler and passive callback.

Each is held only while a plant calls MuJoCo, and the caller's is put back after.

Warnings: routed to the run instead of a file in the caller's directory.

MuJoCo's default warning handler prints and appends to ``MUJOCO_LOG.TXT`` in the current
directory. While a :class:`MujocoPlant` calls MuJoCo, :func:`routed_warnings` installs a
handler that keeps the text for the plant (which reports it with the run's events) and
logs it on the ``uwrctl_pin.mujoco`` logger; the caller's own handler is put back after,
so nothing of the caller's process changes.
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import pinocchio as pin

from ..exceptions import ParameterError
from .effect import PlantEffect

__all__ = ["LOGGER", "CALLBACK_LOCK", "routed_warnings", "passive_callback",
           "refuse_added_inertia"]

#: Held while a plant's effects occupy MuJoCo's process-wide passive-force callback: plants
#: with effects step one at a time, so threads running several never see each other's forces.
CALLBACK_LOCK = threading.RLock()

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


@contextlib.contextmanager
def passive_callback(mujoco: Any, callback: Callable[[Any, Any], None],
                     active: bool) -> Iterator[None]:
    """Within the block, MuJoCo's passive-force callback is ``callback`` (when ``active``).

    The caller's callback is put back after.
    """
    if not active:
        yield
        return
    with CALLBACK_LOCK:
        previous = mujoco.get_mjcb_passive()
        mujoco.set_mjcb_passive(callback)
        try:
            yield
        finally:
            mujoco.set_mjcb_passive(previous)


def refuse_added_inertia(effects: Sequence[PlantEffect], model: pin.Model, data: pin.Data,
                         config: Any, plant: str, instead: str) -> None:
    """A ParameterError naming the first effect that adds inertia at ``config``.

    MuJoCo's mass matrix takes no joint-space inertia, and applying added mass as a lagged
    force is what this library refuses to do (docs/plants.md).
    """
    pin.forwardKinematics(model, data, config, pin.utils.zero(model.nv))
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, config)
    for effect in effects:
        if effect.added_inertia(config, model, data) is not None:
            raise ParameterError(
                f"effect '{effect.name}' adds inertia (added mass); {plant} cannot put a "
                f"joint-space inertia into MuJoCo's mass matrix and will not apply it as a "
                f"lagged force. {instead}")
