"""The curated namespace: the top level holds the user's names, each room lists its own."""

import ast
import importlib
from pathlib import Path

import pytest

import uwrctl_pin as u

ROOMS = ("legs", "robot", "control", "plants", "effects", "sim", "walking", "locomotion",
         "scenario", "viewer", "cli")
EXAMPLES = Path(__file__).parent.parent / "examples"


@pytest.mark.parametrize("module", ["uwrctl_pin", *(f"uwrctl_pin.{r}" for r in ROOMS)])
def test_every_listed_name_exists(module):
    mod = importlib.import_module(module)
    assert isinstance(mod.__all__, list) and mod.__all__
    missing = [name for name in mod.__all__ if not hasattr(mod, name)]
    assert not missing
    assert len(set(mod.__all__)) == len(mod.__all__)


def test_top_level_holds_the_users_names_not_internals():
    needed = {"Leg", "load_leg", "example_robot_leg", "NonsingularPPTSMC", "IntegralPPTSMC",
              "ASMC", "AFTSMC", "ExponentialPerformance", "IT2FNN", "simulate",
              "SimulationSettings", "Plant", "PinocchioPlant", "Scenario", "run_scenario",
              "compute_metrics", "UwrctlError", "SinusoidReference", "ActuatorFault",
              "ProportionalDisturbance"}
    assert needed <= set(u.__all__)
    for internal in ("sig", "sigma", "example_robot_data_share", "default_centres",
                     "integral_surface_step", "rk4_step"):
        assert internal not in u.__all__
        assert not hasattr(u, internal)
    assert callable(u.Leg.from_model)
    assert len(u.__all__) <= 45  # a curated namespace; the rest lives in the rooms


def test_names_that_left_the_top_level_still_resolve_with_a_warning():
    import warnings

    for name in sorted(u._DEPRECATED):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            value = getattr(u, name)
        is_error = isinstance(value, type) and issubclass(value, u.UwrctlError)
        assert is_error or any(issubclass(w.category, DeprecationWarning) for w in caught), name


def test_whole_robot_names_of_walking_resolve_from_locomotion_with_a_warning():
    """0.2 (issue 33): the whole robot's names left ``walking`` for ``locomotion``."""
    import warnings

    import uwrctl_pin.locomotion as locomotion
    import uwrctl_pin.walking as walking

    assert walking._MOVED and not set(walking._MOVED) & set(walking.__all__)
    for name, home in sorted(walking._MOVED.items()):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            value = getattr(walking, name)
        assert value is getattr(importlib.import_module(home), name) is getattr(locomotion,
                                                                                 name)
        assert [str(w.message) for w in caught if issubclass(w.category, DeprecationWarning)
                ] == [f"uwrctl_pin.walking.{name} moved to {home}; import it from there"]
    with pytest.raises(AttributeError):
        walking.simulate_robot  # noqa: B018 - never a walking name


def test_version_comes_from_the_package_metadata():
    from importlib.metadata import version

    assert u.__version__ == version("uwrctl_pin")


#: Rooms above the library core that a robot stack imports by name.
TOP_ROOMS = {"adapters"}


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.name)
def test_examples_use_only_top_level_public_names(example):
    """``u.X`` with X in ``u.__all__``, or a public room's ``__all__`` (``uwrctl_pin.adapters``);
    no ``u.room.module.name`` reach-through."""
    tree = ast.parse(example.read_text(encoding="utf-8"))
    used, outside = [], []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id == "u":
            used.append(node.attr)
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute) \
                and isinstance(node.value.value, ast.Name) and node.value.value.id == "u":
            room = importlib.import_module(f"uwrctl_pin.{node.value.attr}")  # u.room.name
            if node.attr not in room.__all__:
                outside.append(f"u.{node.value.attr}.{node.attr}")
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("uwrctl_pin."):
            room = node.module.split(".")
            if len(room) == 2 and room[1] in TOP_ROOMS:
                exported = importlib.import_module(node.module).__all__
                outside += [alias.name for alias in node.names if alias.name not in exported]
            else:
                outside.append(node.module)
    assert used
    rooms = {r for r in u._SUBMODULES if r not in ("study", "gait")}
    assert [name for name in used if name not in u.__all__ and name not in rooms] + outside == []
