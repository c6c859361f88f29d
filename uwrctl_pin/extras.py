"""The optional engines: which extra installs which import, and one guard for all of them.

The core (a controller on a Pinocchio plant, the viewer, the CLI's ``run``) needs only the
core dependencies. MuJoCo, Dask, Optuna, pink, matplotlib and rosbags are extras; code that
needs one calls :func:`require` at the point of use, so a missing engine is one line naming
the extra to install, never an ``ImportError`` from deep inside a module.
"""

from __future__ import annotations

import importlib
from enum import StrEnum
from types import ModuleType

from .exceptions import OptionalDependencyError

__all__ = ["Extra", "require", "EXTRA_MODULES"]


class Extra(StrEnum):
    """An optional dependency group of ``uwrctl_pin`` (``pip install 'uwrctl_pin[NAME]'``)."""

    MUJOCO = "mujoco"
    SWEEP = "sweep"
    TUNE = "tune"
    WALK = "walk"
    PLOTS = "plots"
    BAG = "bag"


#: The top-level modules each extra provides (what :func:`require` imports to check it).
EXTRA_MODULES: dict[Extra, tuple[str, ...]] = {
    Extra.MUJOCO: ("mujoco",),
    Extra.SWEEP: ("dask", "distributed", "pyarrow"),
    Extra.TUNE: ("optuna",),
    Extra.WALK: ("pink",),
    Extra.PLOTS: ("matplotlib",),
    Extra.BAG: ("rosbags",),
}

#: What each extra is for, as the message says it ("sweeps need uwrctl_pin[sweep]").
_PURPOSE: dict[Extra, str] = {
    Extra.MUJOCO: "the MuJoCo plant needs",
    Extra.SWEEP: "sweeps need",
    Extra.TUNE: "tuning needs",
    Extra.WALK: "inverse kinematics of redundant legs needs",
    Extra.PLOTS: "figures need",
    Extra.BAG: "ROS 2 bags (--bag) need",
}


def require(extra: Extra | str, module: str | None = None) -> ModuleType:
    """Import ``module`` (default: the extra's first module) or say which extra installs it.

    Raises:
        OptionalDependencyError: the module cannot be imported; the message names the extra,
            e.g. ``sweeps need uwrctl_pin[sweep] (pip install 'uwrctl_pin[sweep]'):
            No module named 'dask'``.
    """
    extra = Extra(extra)
    names = EXTRA_MODULES[extra] if module is None else (module,)
    first = None
    for name in names:
        try:
            loaded = importlib.import_module(name)
        except ImportError as exc:
            raise OptionalDependencyError(
                f"{_PURPOSE[extra]} uwrctl_pin[{extra}] (pip install 'uwrctl_pin[{extra}]'): "
                f"{exc}") from None
        first = first or loaded
    assert first is not None
    return first
