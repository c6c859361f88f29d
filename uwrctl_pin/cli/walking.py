"""``uwrctl run --gait ... --foot FRAME``: walk any leg on the seabed rig.

``--gait step=0.1,height=0.05,period=1.0,duty=0.6`` (also ``phase``, ``speed``, ``nodes``,
``center=x:y:z`` and ``direction=x:y:z`` in the hip frame) replaces the scenario's joint
reference by the IK of the foot path (``[gait]``), and adds the seabed contact at the foot
(``[contact]``) and the stance rig with a treadmill (``[rig]``, load ``--load-mass``,
default derived from the leg's stance and effort limits, ``gait/stance.py``) unless
``--no-contact`` / ``--no-rig``. The gait's default centre is the leg's own stance. The run
starts on the reference (q0 = q_d(0), v0 = v_d(0)) with the walking envelope
a(t) = 0.15 e^-t + 0.05.
"""

from __future__ import annotations

import argparse
import dataclasses

from ..control.performance import ExponentialPerformance
from ..exceptions import ScenarioError
from ..scenario.sections.walking import parse_contact, parse_gait, parse_rig
from ..scenario.spec import Scenario
from ..scenario.world import bind_world

__all__ = ["add_gait_options", "apply_gait_options", "parse_gait_option"]

_NUMBER_KEYS = ("step", "height", "period", "duty", "phase", "speed")
_VECTOR_KEYS = ("center", "direction")


def add_gait_options(parser: argparse.ArgumentParser) -> None:
    """The walking options of ``uwrctl run``."""
    group = parser.add_argument_group("walking (docs/walking.md)")
    group.add_argument("--gait", metavar="K=V,...",
                       help="walk: step=0.1,height=0.05,period=1.0,duty=0.6 (also phase, "
                       "speed, nodes, center=x:y:z, direction=x:y:z in the hip frame)")
    group.add_argument("--foot", metavar="FRAME",
                       help="the foot frame (default: the last link's tip)")
    group.add_argument("--load-mass", type=float, metavar="KG",
                       help="body share on the rig's slider [kg] (default: what a quarter "
                       "of the leg's effort limits holds at its stance, at most 2 x its mass)")
    group.add_argument("--no-contact", action="store_true", help="walk in the air")
    group.add_argument("--no-rig", action="store_true",
                       help="fixed hip, still seabed (no slider, no treadmill)")


def parse_gait_option(text: str) -> dict:
    """The ``[gait]`` table of a ``--gait`` string; a bad item is a ScenarioError."""
    table: dict = {}
    allowed = (*_NUMBER_KEYS, *_VECTOR_KEYS, "nodes")
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in allowed:
            raise ScenarioError(f"--gait: cannot read {item!r}; give key=value items with "
                                f"keys {', '.join(allowed)}")
        if key in table:
            raise ScenarioError(f"--gait: {key} is given twice ({text!r}); give it once")
        try:
            if key in _VECTOR_KEYS:
                table[key] = [float(x) for x in value.split(":")]
            elif key == "nodes":
                table[key] = int(value)
            else:
                table[key] = float(value)
        except ValueError:
            raise ScenarioError(f"--gait: {key} = {value!r} is not a number") from None
    return table


def apply_gait_options(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """The scenario walking as ``--gait``/``--foot`` say (unchanged without ``--gait``)."""
    gait_text = getattr(args, "gait", None)
    if gait_text is None:
        if getattr(args, "foot", None) is not None:
            raise ScenarioError("--foot names the foot of a gait: give --gait too")
        for option, given in (("--load-mass", getattr(args, "load_mass", None) is not None),
                              ("--no-rig", getattr(args, "no_rig", False)),
                              ("--no-contact", getattr(args, "no_contact", False))):
            if given:
                raise ScenarioError(f"{option} applies to a walking run: give --gait too")
        return scenario
    table = parse_gait_option(gait_text)
    if args.foot is not None:
        table["foot"] = args.foot
    leg = scenario.build_leg()
    world = dict(scenario.world)
    world["gait"] = gait = parse_gait(table, "--gait")
    # A scenario's own [contact] and [rig] stay; --gait adds the defaults where missing.
    if args.no_contact:
        world.pop("contact", None)
    elif "contact" not in world:
        world["contact"] = parse_contact({}, "--gait")
    if args.no_rig:
        world.pop("rig", None)
    elif "rig" not in world or args.load_mass is not None:
        table = {} if args.load_mass is None else {"load_mass": args.load_mass}
        world["rig"] = parse_rig(table, "--load-mass")
    world = bind_world(world)
    reference = gait.reference(leg, scenario.reference)
    q0, v0, _ = reference.evaluate(0.0)
    return dataclasses.replace(
        scenario, name=f"{scenario.name}-walk", world=world, q0=q0, v0=v0,
        performance=ExponentialPerformance(b1=0.15, b2=1.0, b3=0.05))
