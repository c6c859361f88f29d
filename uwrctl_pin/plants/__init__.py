"""Plants: what the simulator steps (the contract, Pinocchio RK4, MuJoCo).

* :mod:`.base`: the :class:`Plant` contract and :class:`LegPlant` (actuated and passive joints);
* :mod:`.effect`: the :class:`PlantEffect` contract a force model of the world implements;
* :mod:`.kernels`: the packed RK4 state and its compiled stages;
* :mod:`.pinocchio`: :class:`PinocchioPlant`, classical RK4 on Pinocchio;
* :mod:`.mujoco`: :class:`MujocoPlant` (extra ``[mujoco]``), the same leg on MuJoCo.

Imports legs only. See ``docs/design.md``.
"""

from .base import LegPlant, Plant
from .effect import Kinematics, PlantEffect
from .pinocchio import PinocchioPlant, as_plant

__all__ = ["Kinematics", "LegPlant", "PinocchioPlant", "Plant", "PlantEffect", "as_plant"]
