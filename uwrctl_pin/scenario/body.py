"""A robot walk's ``[body]`` table: the body layer between the plan and the legs' laws.

::

    [body]
    controller = "qp"      # "none" (the plan's static stance torques) or "qp"; default:
                           # "qp" where the walk sways, else "none" (robot_walk.walk_plan)
    sway = 0.5             # the CoM's margin in each swing's support polygon, a share of its
                           # inradius (wave); default derived (robot_walk.walk_plan)
    frequency = 6.0        # the body PD's natural frequency [rad/s]; default 2 pi / period
    damping = 1.0          # its damping ratio
    every = 20             # solve the QP every this many ticks; default: at 50 Hz
    min_share = 0.1        # least normal force, share of a foot's part of the weight

docs/body-layer.md; :class:`~uwrctl_pin.locomotion.body_control.BodyController`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..exceptions import ScenarioError
from ..locomotion.body_control import BodyController, BodyLayer

__all__ = ["BodySpec", "parse_body", "make_body", "BODY_RATE", "body_every"]

#: The body layer's default rate [Hz]: the QP solved every ``round(1 / (BODY_RATE dt))``
#: ticks and held in between (docs/body-layer.md, "Engines and cost"). 50 Hz is ten
#: times the body PD's natural frequency on the walks here (wn = 2 pi / T, T = 1-1.5 s:
#: 0.7-1 Hz) and the rate of a body controller on hardware (MIT Cheetah 3's contact-force
#: MPC runs at 30-40 Hz over its 1 kHz joint loop); solved every tick, its QP (0.3-1 ms)
#: would cost more than the rest of the crab's tick (0.07 ms compiled).
BODY_RATE = 50.0


def body_every(every: int | None, dt: float) -> int:
    """The ticks between two solves: ``every`` when given, else at :data:`BODY_RATE`."""
    return every if every is not None else max(1, round(1.0 / (BODY_RATE * dt)))

_KEYS = ("controller", "sway", "frequency", "damping", "every", "min_share")


@dataclass(frozen=True)
class BodySpec:
    """The ``[body]`` table (module docstring)."""

    controller: str | None = None
    sway: float | None = None
    frequency: float | None = None
    damping: float = 1.0
    every: int | None = None
    min_share: float = 0.1

    def __post_init__(self) -> None:
        try:
            if self.controller is not None:  # None: derived from the walk
                BodyLayer(self.controller)
        except ValueError:
            raise ScenarioError(f"body.controller must be one of {', '.join(BodyLayer)}, got "
                                f"{self.controller!r}") from None
        for key, low, high in (("sway", 0.0, 1.0), ("damping", 0.0, math.inf),
                               ("min_share", 0.0, math.inf)):
            value = getattr(self, key)
            if key == "sway" and value is None:
                continue  # derived from the robot and gait
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not low <= value <= high:
                raise ScenarioError(f"body.{key} must be a number in [{low:g}, {high:g}], "
                                    f"got {value!r}")
        if self.frequency is not None and (
                isinstance(self.frequency, bool) or not isinstance(self.frequency, int | float)
                or not (math.isfinite(self.frequency) and self.frequency > 0)):
            raise ScenarioError(f"body.frequency must be > 0 rad/s, got {self.frequency!r}")
        if self.every is not None and (isinstance(self.every, bool)
                                       or not isinstance(self.every, int) or self.every < 1):
            raise ScenarioError(f"body.every must be an integer >= 1, got {self.every!r}")


def parse_body(value: object, where: str) -> BodySpec:
    """A :class:`BodySpec` from the TOML table (unknown keys named with the nearest)."""
    from .tables import check_keys  # the one table reader

    if not isinstance(value, Mapping):
        raise ScenarioError(f"{where} must be a table [body], got {value!r:.60}")
    check_keys(dict(value), set(_KEYS), "body", where)
    return BodySpec(**dict(value))


def make_body(spec: BodySpec, robot: Any, plan: Any, mu: float,
              buoyancy: Callable[..., Any] | None, dt: float = 1e-3,
              water_force: Callable[..., Any] | None = None) -> BodyController | None:
    """The scenario's body layer, or None (``controller = "none"``); ``dt`` the tick."""
    if spec.controller is None or BodyLayer(spec.controller) is BodyLayer.NONE:
        return None
    return BodyController(robot, plan, mu, buoyancy=buoyancy, water_force=water_force,
                          frequency=spec.frequency,
                          damping=spec.damping, min_share=spec.min_share,
                          every=body_every(spec.every, dt))
