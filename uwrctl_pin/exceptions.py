"""Exceptions raised by uwrctl_pin.

Every error the library raises on purpose derives from :class:`UwrctlError`, so a robot
stack can catch one class. Subclasses that mean "bad input" also derive from
:class:`ValueError` so generic handlers keep working.
"""

from __future__ import annotations

__all__ = [
    "UwrctlError",
    "UnphysicalInertiaError",
    "SweepSpecError",
    "TerrainSpecError",
    "URDFError",
    "JointSelectionError",
    "InputError",
    "ShapeError",
    "NonFiniteError",
    "ParameterError",
    "BoundViolationError",
    "ScenarioError",
    "SimulationError",
    "EngineUnavailableError",
    "OptionalDependencyError",
    "InterfaceError",
    "LifecycleError",
    "GaitError",
    "FootFrameError",
    "WorkspaceError",
    "FixedBaseError",
    "LegDefinitionError",
    "MissingFootError",
    "SharedJointError",
    "FootNotBelowLegError",
    "LegOverlapError",
]


class UwrctlError(Exception):
    """Base class of every exception raised by uwrctl_pin."""


class URDFError(UwrctlError, ValueError):
    """A URDF cannot be turned into a leg: missing file, malformed XML, invalid model."""


class JointSelectionError(URDFError):
    """The requested joints do not form a valid leg (unknown name, floating joint, mimic)."""


class InputError(UwrctlError, ValueError):
    """A numeric input (state, reference, torque) is invalid."""


class ShapeError(InputError):
    """An array has the wrong shape; the message names the expected and the given shape."""


class NonFiniteError(InputError):
    """An input array holds NaN or inf."""


class ParameterError(UwrctlError, ValueError):
    """A controller, fault, performance-function or simulation parameter is invalid."""


class BoundViolationError(UwrctlError):
    """A tracking error reached its prescribed performance bound, |e_i| >= a_i(t).

    Attributes:
        joint: Name of the joint whose error left the envelope.
        time: Time of the violation [s].
        error: |e_i| at that time [rad or m].
        bound: a_i(t) at that time [rad or m].
    """

    def __init__(self, joint: str, time: float, error: float, bound: float, hint: str = ""):
        self.joint = joint
        self.time = float(time)
        self.error = float(error)
        self.bound = float(bound)
        message = (
            f"tracking error of joint '{joint}' left its performance bound at t = {time:.6g} s: "
            f"|e| = {error:.6g} >= a(t) = {bound:.6g}"
        )
        if hint:
            message += f" ({hint})"
        super().__init__(message)


class ScenarioError(UwrctlError, ValueError):
    """A scenario file or mapping is invalid; the message names the offending key."""


class SimulationError(UwrctlError):
    """The closed loop cannot continue (e.g. the plant state became non-finite)."""


class EngineUnavailableError(ParameterError):
    """``engine="compiled"`` was asked for a run with a part that has no compiled form.

    The message names the part (controller, reference, envelope, disturbance, plant or one
    of its effects) and why.
    """


class OptionalDependencyError(UwrctlError, ImportError):
    """An optional dependency needed by a feature is missing."""


class InterfaceError(UwrctlError, ValueError):
    """A state or command interface name is unknown or missing; the message lists the valid ones."""


class LifecycleError(UwrctlError, RuntimeError):
    """A controller adapter was called out of lifecycle order (e.g. update before activate)."""


class GaitError(ParameterError):
    """A gait parameter is invalid (duty factor outside (0, 1), a negative period or height)."""


class FootFrameError(ParameterError):
    """A foot frame is not on the leg; the message lists the leg's frames."""


class WorkspaceError(ParameterError):
    """A foot path leaves the leg's workspace, crosses a singularity or a joint limit.

    The message names the time [s] and the point [m] where it first happens.
    """


class FixedBaseError(URDFError):
    """A robot model has no floating base (a root fixed to ``world``, no free-flyer joint)."""


class LegDefinitionError(JointSelectionError):
    """The legs of a floating-base robot cannot be found or do not form valid legs."""


class MissingFootError(LegDefinitionError):
    """A leg has no foot frame below its last joint (the message lists the candidates)."""


class SharedJointError(LegDefinitionError):
    """Two legs of a robot share a joint (the message names both legs and the joint)."""


class FootNotBelowLegError(LegDefinitionError):
    """A foot frame is not moved by every joint of its leg (it is on another branch)."""


class LegOverlapError(LegDefinitionError):
    """Two legs' collision shapes are inside each other at the standing configuration.

    Links of two legs are never adjacent, so no design makes them touch: the legs overlap
    (hips mounted on top of each other, ``crab_robot(hip_spacing=1e-6)``).

    Attributes:
        robot: The robot's name.
        pairs: ((pair label, distance [m]), ...) of every overlapping pair, deepest first.
    """

    def __init__(self, robot: str, pairs: tuple[tuple[str, float], ...]):
        self.robot = robot
        self.pairs = pairs
        label, depth = pairs[0]
        legs = sorted({leg for text, _ in pairs for leg in _legs_of(text)})
        super().__init__(
            f"robot '{robot}': {len(pairs)} collision pair(s) of legs {', '.join(legs)} are "
            f"inside each other at the standing configuration, deepest {label} at "
            f"{depth:.4g} m; the legs overlap (mount them farther apart)")


def _legs_of(label: str) -> list[str]:
    """The two owners of a pair label ``link_a (leg_a) - link_b (leg_b)``."""
    return [part.rsplit("(", 1)[-1].rstrip(") ") for part in label.split(" - ")]


class UnphysicalInertiaError(ParameterError):
    """A perturbation (or payload) left a link without a physical spatial inertia."""


class SweepSpecError(ScenarioError):
    """A sweep spec is invalid; the message names the key, path or value."""


class TerrainSpecError(ParameterError):
    """A one-line terrain spec (``rough:rms=0.03,length=0.3``) is invalid.

    The message names the spec, the kind or key that is wrong and its value (with the
    nearest valid name for a misspelt one).
    """
