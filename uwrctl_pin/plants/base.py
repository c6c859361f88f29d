"""The plant contract: what the simulator steps, and the joint bookkeeping plants share.

A :class:`Plant` holds the true state of the robot the controller acts on. Each control
tick the simulator hands it the torque actually reaching the actuated joints (after
faults, saturation and disturbance), held over [t, t + dt] (zero-order hold), and reads
back the measured joint positions and velocities, plus any logged extras (contact forces,
water forces, passive-joint states). The controller never sees the plant: its own model
stays the nominal leg.

:class:`LegPlant` is what the plants of a :class:`~uwrctl_pin.legs.leg.Leg` share: which
joints are actuated and which passive, the effects attached to the plant's leg, and the
state views (:mod:`.pinocchio` and :mod:`.mujoco` implement it).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import JointSelectionError, ParameterError
from ..legs.leg import Leg
from .effect import PlantEffect

__all__ = ["Plant", "LegPlant"]


class Plant(ABC):
    """A simulated robot stepped by the simulator under a held joint torque.

    Attributes:
        name: What the plant is ("pinocchio-rk4", "mujoco", ...), recorded in results.
        joint_names: The actuated joints, in the controller's order (length p).
        p: Number of actuated joints.
        effort_limit: Effort limit of each actuated joint [N m or N].
    """

    name: str = "plant"
    joint_names: tuple[str, ...]
    p: int
    effort_limit: np.ndarray

    @abstractmethod
    def reset(self, t0: float, q0: np.ndarray, v0: np.ndarray) -> None:
        """Set the actuated joints to (q0, v0) at t0 (passive joints to their own start)."""

    @abstractmethod
    def step(self, t: float, tau: np.ndarray, dt: float) -> bool:
        """Advance by dt under ``tau`` [N m] held on the actuated joints.

        Returns:
            False if the state came out non-finite (the run is then over).
        """

    @property
    @abstractmethod
    def q(self) -> np.ndarray:
        """Actuated joint positions now [rad or m], shape (p,) (a view: copy to keep)."""

    @property
    @abstractmethod
    def v(self) -> np.ndarray:
        """Actuated joint velocities now [rad/s or m/s], shape (p,) (a view: copy to keep)."""

    def divergence_detail(self) -> str:
        """What the engine said when the state became non-finite ('' if nothing)."""
        return ""

    def signals(self) -> dict[str, np.ndarray]:
        """Extras to log after each tick, by name, with shapes fixed for the run."""
        return {}

    def describe(self) -> dict[str, Any]:
        """JSON-ready description, stored in the result."""
        return {"plant": self.name}


class LegPlant(Plant):
    """A plant of a Leg's joints, some actuated and some passive, with effects acting on it.

    What the Pinocchio and MuJoCo plants share: which joints the controller drives (in its
    order), the passive joints' start, the effects attached to the plant's leg, the
    actuated views ``q``/``v`` of the full state, and the passive and effect signals.
    Subclasses hold the full state in ``_full_q``, ``_full_v`` (the plant leg's order).
    """

    leg: Leg
    effects: tuple[PlantEffect, ...]
    _full_q: np.ndarray
    _full_v: np.ndarray

    def _select_joints(self, leg: Leg, actuated: Sequence[str] | None,
                       q_passive: ArrayLike | None, v_passive: ArrayLike | None) -> None:
        """The actuated joints (named, in the controller's order) and the passive ones."""
        if actuated is None:
            index = np.arange(leg.p)
        else:
            names = list(actuated)
            unknown = [n for n in names if n not in leg.joint_names]
            if unknown:
                raise JointSelectionError(
                    f"plant '{leg.name}' has no joint(s) {', '.join(map(repr, unknown))}; "
                    f"its joints: {', '.join(leg.joint_names)}")
            index = np.array([leg.joint_names.index(n) for n in names], dtype=int)
        self.actuated_index = index
        self.joint_names = tuple(leg.joint_names[i] for i in index)
        self.p = len(index)
        self.effort_limit = leg.effort_limit[index]
        self.passive_index = np.setdiff1d(np.arange(leg.p), index)
        self._all_actuated = self.passive_index.size == 0 \
            and np.array_equal(index, np.arange(leg.p))
        self._q0_passive = np.zeros(self.passive_index.size) if q_passive is None \
            else np.asarray(q_passive, dtype=float).reshape(self.passive_index.size)
        self._v0_passive = np.zeros(self.passive_index.size) if v_passive is None \
            else np.asarray(v_passive, dtype=float).reshape(self.passive_index.size)

    def _attach_effects(self, effects: Sequence[PlantEffect]) -> None:
        self.effects = tuple(effects)
        for effect in self.effects:
            if not isinstance(effect, PlantEffect):
                raise ParameterError(f"effects must be PlantEffect instances, got "
                                     f"{type(effect).__name__}")
            effect.attach(self.leg)

    def _start_state(self, q0: ArrayLike, v0: ArrayLike, full_q: np.ndarray,
                     full_v: np.ndarray) -> None:
        """The actuated joints at (q0, v0), the passive ones at their start, into full_q/v."""
        full_q[self.actuated_index] = np.asarray(q0, dtype=float).reshape(self.p)
        full_v[self.actuated_index] = np.asarray(v0, dtype=float).reshape(self.p)
        full_q[self.passive_index] = self._q0_passive
        full_v[self.passive_index] = self._v0_passive

    @property
    def q(self) -> np.ndarray:
        """See :meth:`Plant.q`."""
        return self._full_q if self._all_actuated else self._full_q[self.actuated_index]

    @property
    def v(self) -> np.ndarray:
        """See :meth:`Plant.v`."""
        return self._full_v if self._all_actuated else self._full_v[self.actuated_index]

    @property
    def full_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of every joint's (q, v), passive ones included, in the plant leg's order."""
        return self._full_q.copy(), self._full_v.copy()

    def signals(self) -> dict[str, np.ndarray]:
        """The passive joints' state and each effect's signals (prefixed by its name)."""
        out: dict[str, np.ndarray] = {}
        if self.passive_index.size:
            out["passive_q"] = self._full_q[self.passive_index].copy()
            out["passive_v"] = self._full_v[self.passive_index].copy()
        for effect in self.effects:
            for key, value in effect.signals().items():
                out[f"{effect.name}_{key}"] = np.asarray(value, dtype=float)
        return out
