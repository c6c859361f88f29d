"""Every error path raises a uwrctl_pin exception whose message names the culprit.

The URDFs are small strings built by the helpers below; each case changes one thing in an
otherwise valid two-link leg, so a case that stopped raising would load a working leg.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest

import uwrctl_pin
from uwrctl_pin import exceptions as exc_module
from uwrctl_pin.exceptions import (
    InputError,
    JointSelectionError,
    NonFiniteError,
    ShapeError,
    URDFError,
    UwrctlError,
)

FORBIDDEN = ("Boost", "C++", "Traceback", ".cpp")


# ---------------------------------------------------------------------- URDF builders
def link(
    name: str,
    mass: float | str | None = 1.0,
    inertia: tuple = (0.01, 0.01, 0.01, 0.0, 0.0, 0.0),
    mesh: str | None = None,
) -> str:
    """Write a <link>; ``mass=None`` omits <inertial>; inertia is (ixx, iyy, izz, ixy, ixz, iyz)."""
    visual = f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>' if mesh else ""
    if mass is None:
        return f'<link name="{name}">{visual}</link>'
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 -0.25"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>'
        f"</inertial>{visual}</link>"
    )


def joint(
    name: str,
    parent: str,
    child: str,
    type: str = "revolute",
    axis: str | None = "0 1 0",
    limit: bool = True,
    extra: str = "",
) -> str:
    """Write a <joint> 0.5 m below its parent's origin."""
    axis_xml = f'<axis xyz="{axis}"/>' if axis is not None else ""
    limit_xml = '<limit lower="-2" upper="2" effort="50" velocity="10"/>' if limit else ""
    return (
        f'<joint name="{name}" type="{type}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 -0.5"/>{axis_xml}{limit_xml}{extra}</joint>'
    )


def robot(*elements: str, name: str = "test_leg") -> str:
    """Write a <robot> holding the given elements."""
    return f'<?xml version="1.0"?>\n<robot name="{name}">' + "".join(elements) + "</robot>"


def two_link(**changes) -> str:
    """Write a valid two-link leg (hip, knee); ``changes`` replaces elements by key."""
    parts = {
        "base": link("base", mass=None),
        "hip": joint("hip", "base", "thigh"),
        "thigh": link("thigh"),
        "knee": joint("knee", "thigh", "shank"),
        "shank": link("shank"),
    }
    parts.update(changes)
    return robot(*(p for p in parts.values() if p))


def assert_clean(message: str) -> None:
    """No C++/Boost leftovers in a user-facing message."""
    for word in FORBIDDEN:
        assert word not in message, f"{word!r} in message: {message}"


def test_helpers_build_a_valid_leg():
    """The unmodified helper URDF loads, so each case fails for its one change."""
    leg = uwrctl_pin.load_leg(two_link())
    assert leg.joint_names == ("hip", "knee")
    assert leg.total_mass == pytest.approx(2.0)


# ---------------------------------------------------------------------- loading errors
URDF_CASES = {
    # id: (urdf text, load_leg kwargs, exception type, substrings of the message)
    "malformed_xml_truncated": (two_link()[:-40], {}, URDFError, ["malformed XML"]),
    "root_not_robot": ('<?xml version="1.0"?><model name="x"><link name="a"/></model>', {},
                       URDFError, ["<model>", "<robot>"]),
    "robot_without_name": ('<robot><link name="a"/></robot>', {}, URDFError, ["name"]),
    "no_movable_joint": (two_link(hip=joint("hip", "base", "thigh", "fixed"),
                                  knee=joint("knee", "thigh", "shank", "fixed")), {},
                         URDFError, ["no movable joint"]),
    "unknown_joint": (two_link(), {"joints": ["hip", "ankle"]}, JointSelectionError,
                      ["'ankle'", "hip", "knee"]),
    "fixed_joint_selected": (two_link(knee=joint("knee", "thigh", "shank", "fixed")),
                             {"joints": ["hip", "knee"]}, JointSelectionError,
                             ["'knee'", "fixed"]),
    "empty_selection": (two_link(), {"joints": []}, JointSelectionError, ["empty"]),
    "joint_twice": (two_link(), {"joints": ["hip", "hip"]}, JointSelectionError, ["hip"]),
    "negative_mass": (two_link(shank=link("shank", mass=-0.5)), {}, URDFError,
                      ["'shank'", "mass", "-0.5"]),
    "nan_mass": (two_link(shank=link("shank", mass="nan")), {}, URDFError, ["'shank'", "mass"]),
    "non_numeric_mass": (two_link(shank=link("shank", mass="heavy")), {}, URDFError,
                         ["'shank'", "heavy"]),
    "negative_inertia": (two_link(thigh=link("thigh", inertia=(-0.01, 0.01, 0.01, 0, 0, 0))),
                         {}, URDFError, ["'thigh'", "positive semi-definite"]),
    "indefinite_inertia": (two_link(thigh=link("thigh", inertia=(0.01, 0.01, 0.01, 0.5, 0, 0))),
                           {}, URDFError, ["'thigh'", "positive semi-definite"]),
    "massless_chain": (two_link(thigh=link("thigh", mass=None), shank=link("shank", mass=None)),
                       {}, URDFError, ["joint 'hip'", "no mass"]),
    "massless_tip": (two_link(shank=link("shank", mass=None)), {}, URDFError,
                     ["joint 'knee'", "no mass"]),
    "zero_mass_and_inertia": (two_link(shank=link("shank", mass=0.0, inertia=(0,) * 6)), {},
                              URDFError, ["joint 'knee'"]),
    "missing_mesh_package": (two_link(shank=link("shank", mesh="package://legs/shank.stl")), {},
                             URDFError, ["'shank'", "package://legs/shank.stl"]),
    "missing_mesh_relative": (two_link(shank=link("shank", mesh="meshes/nowhere_shank.stl")), {},
                              URDFError, ["'shank'", "meshes/nowhere_shank.stl"]),
    # tree defects that urdfdom would only report on stderr with an anonymous C++ error
    "undeclared_child": (two_link(shank=""), {}, URDFError, ["'shank'", "'knee'"]),
    "two_roots": (two_link(knee=""), {}, URDFError, ["root", "base", "shank"]),
    "link_twice": (two_link(extra=link("thigh")), {}, URDFError, ["'thigh'", "twice"]),
    "joint_twice_in_file": (two_link(knee=joint("hip", "thigh", "shank")), {}, URDFError,
                            ["'hip'", "twice"]),
    "two_parents": (two_link(knee=joint("knee", "base", "thigh")), {}, URDFError,
                    ["'thigh'", "hip", "knee"]),
    "unknown_type": (two_link(knee=joint("knee", "thigh", "shank", "hinge")), {}, URDFError,
                     ["'knee'", "hinge"]),
    "revolute_without_limit": (two_link(knee=joint("knee", "thigh", "shank", limit=False)), {},
                               URDFError, ["'knee'", "<limit>"]),
    "malformed_axis": (two_link(knee=joint("knee", "thigh", "shank", axis="0 one 0")), {},
                       URDFError, ["'knee'", "axis"]),
    "zero_axis": (two_link(knee=joint("knee", "thigh", "shank", axis="0 0 0")), {}, URDFError,
                  ["'knee'", "zero axis"]),
}


@pytest.mark.parametrize("case", sorted(URDF_CASES))
def test_urdf_error(case, capfd):
    """Each defective URDF raises its exception type naming the culprit."""
    text, kwargs, exc_type, fragments = URDF_CASES[case]
    with pytest.raises(exc_type) as info:
        uwrctl_pin.load_leg(text, **kwargs)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    assert isinstance(info.value, UwrctlError)
    assert_clean(message)
    # nothing from urdfdom's C++ logger on the process's stderr either
    assert "Error:" not in capfd.readouterr().err


def test_missing_file_names_path(tmp_path):
    """A missing file raises URDFError with its path."""
    missing = tmp_path / "no_such_leg.urdf"
    with pytest.raises(URDFError, match="no_such_leg.urdf") as info:
        uwrctl_pin.load_leg(missing)
    assert str(missing) in str(info.value)
    with pytest.raises(URDFError, match="no_such_leg.urdf"):
        uwrctl_pin.load_leg(str(missing))


def test_directory_is_not_a_urdf(tmp_path):
    """A directory is reported as not a URDF file."""
    with pytest.raises(URDFError, match=str(tmp_path)):
        uwrctl_pin.load_leg(tmp_path)


def test_empty_source():
    """An empty string is neither a path nor XML."""
    with pytest.raises(URDFError, match="empty URDF source"):
        uwrctl_pin.load_leg("")


def test_malformed_file_names_path(tmp_path):
    """A truncated file raises URDFError naming the file."""
    path = tmp_path / "truncated.urdf"
    path.write_text(two_link()[: len(two_link()) // 2])
    with pytest.raises(URDFError) as info:
        uwrctl_pin.load_leg(path)
    assert str(path) in str(info.value)
    assert "malformed XML" in str(info.value)


def test_missing_relative_mesh_of_file_names_mesh(tmp_path):
    """A missing relative mesh names the mesh and its link."""
    path = tmp_path / "leg.urdf"
    path.write_text(two_link(shank=link("shank", mesh="meshes/shank.stl")))
    with pytest.raises(URDFError, match="meshes/shank.stl") as info:
        uwrctl_pin.load_leg(path)
    assert "'shank'" in str(info.value)
    leg = uwrctl_pin.load_leg(path, geometry=False)  # without geometry the mesh is not needed
    assert leg.p == 2


TRIANGLE_STL = """solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
endsolid t
"""


def test_relative_mesh_resolves_against_urdf_folder(tmp_path, monkeypatch):
    """Regression: a mesh path relative to the URDF's folder loads (Pinocchio alone fails)."""
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "shank.stl").write_text(TRIANGLE_STL)
    path = tmp_path / "leg.urdf"
    path.write_text(two_link(shank=link("shank", mesh="meshes/shank.stl")))
    monkeypatch.chdir("/")
    leg = uwrctl_pin.load_leg(path)
    mesh_paths = [Path(g.meshPath) for g in leg.visual_model.geometryObjects]
    assert (tmp_path / "meshes" / "shank.stl").resolve() in [p.resolve() for p in mesh_paths]


def test_unreadable_mesh_message_has_no_cpp_text(tmp_path):
    """A mesh assimp cannot read gives a message without C++ file/function text."""
    (tmp_path / "shank.stl").write_text("this is not an STL file\n")
    path = tmp_path / "leg.urdf"
    path.write_text(two_link(shank=link("shank", mesh="shank.stl")))
    with pytest.raises(URDFError) as info:
        uwrctl_pin.load_leg(path)
    assert "shank.stl" in str(info.value)
    assert_clean(str(info.value))


# ---------------------------------------------------------------------- joint selection
FLOATING_PLANAR = robot(
    link("world", mass=None),
    joint("float", "world", "trunk", "floating", axis=None, limit=False),
    link("trunk"),
    joint("slide", "trunk", "sled", "planar", axis="0 0 1", limit=False),
    link("sled"),
    joint("hip", "sled", "thigh"),
    link("thigh"),
)


@pytest.mark.parametrize("name, kind", [("float", "floating"), ("slide", "planar")])
def test_floating_or_planar_joint_selected(name, kind):
    """Selecting a floating or planar joint raises JointSelectionError naming it."""
    with pytest.raises(JointSelectionError) as info:
        uwrctl_pin.load_leg(FLOATING_PLANAR, joints=[name, "hip"])
    assert f"'{name}'" in str(info.value)
    assert kind in str(info.value)


def test_floating_and_planar_joints_are_locked_when_not_selected():
    """Unselected floating and planar joints are locked."""
    leg = uwrctl_pin.load_leg(FLOATING_PLANAR, joints="hip")
    assert leg.joint_names == ("hip",)
    assert leg.model.nq == 1


def test_default_selection_with_floating_joint_asks_for_joints():
    """The default selection refuses a floating joint by name."""
    with pytest.raises(JointSelectionError, match="'float'.*floating"):
        uwrctl_pin.load_leg(FLOATING_PLANAR)


def test_mimic_joint_selected_hand_written():
    """A selected mimic joint is refused, naming it and the joint it mimics."""
    text = two_link(knee=joint("knee", "thigh", "shank", extra='<mimic joint="hip"/>'))
    with pytest.raises(JointSelectionError) as info:
        uwrctl_pin.load_leg(text, joints=["hip", "knee"])
    assert "'knee'" in str(info.value)
    assert "mimic" in str(info.value)
    assert "'hip'" in str(info.value)
    assert uwrctl_pin.load_leg(text, joints=["hip"]).p == 1  # locking it is fine


def test_mimic_joint_selected_panda():
    """Panda's mimic finger joint is refused."""
    with pytest.raises(JointSelectionError) as info:
        uwrctl_pin.example_robot_leg(
            "panda", joints=["panda_joint1", "panda_finger_joint2"], geometry=False
        )
    assert "'panda_finger_joint2'" in str(info.value)
    assert "panda_finger_joint1" in str(info.value)


def test_unknown_joint_lists_valid_joints_of_real_robot():
    """An unknown joint of solo12 lists solo12's movable joints."""
    with pytest.raises(JointSelectionError) as info:
        uwrctl_pin.example_robot_leg("solo12", joints=["FL_HAA", "FL_ANKLE"], geometry=False)
    message = str(info.value)
    assert "'FL_ANKLE'" in message
    for valid in ("FL_HAA", "FL_HFE", "FL_KFE", "HR_KFE"):
        assert valid in message


def test_locked_joint_not_in_urdf():
    """Locking a joint that does not exist names it."""
    with pytest.raises(JointSelectionError, match="'ankle'"):
        uwrctl_pin.load_leg(two_link(), joints=["hip"], locked={"ankle": 0.1})


def test_unknown_example_robot_lists_known_names():
    """An unknown robot name lists the known ones."""
    with pytest.raises(URDFError) as info:
        uwrctl_pin.example_robot_leg("robby")
    assert "'robby'" in str(info.value)
    assert "solo12" in str(info.value)


def test_unknown_bundled_urdf_lists_bundled():
    """An unknown bundled URDF lists the bundled ones."""
    with pytest.raises(URDFError) as info:
        uwrctl_pin.bundled_leg("uwr_leg_9link")
    assert "uwr_leg_2link" in str(info.value)


@pytest.mark.parametrize("gravity", [[0.0, -9.8], "down", np.nan])
def test_bad_gravity(gravity):
    """A gravity that is not a magnitude or a 3-vector raises ShapeError."""
    with pytest.raises(ShapeError, match="gravity"):
        uwrctl_pin.load_leg(two_link(), gravity=gravity)


@pytest.mark.parametrize(
    "kwargs", [{"n": 0}, {"n": 2.5}, {"n": 3, "axes": "xw"}, {"n": 3, "total_mass": -1.0}]
)
def test_bad_serial_chain(kwargs):
    """Invalid chain parameters raise ParameterError."""
    with pytest.raises(uwrctl_pin.ParameterError):
        uwrctl_pin.legs.serial_leg(**kwargs)


# ---------------------------------------------------------------------- numeric inputs
@pytest.fixture(scope="module")
def leg():
    """Load the paper's leg (p = 2)."""
    return uwrctl_pin.paper_leg()


def _calls(leg, q, v, tau):
    return {
        "mass_matrix": lambda: leg.mass_matrix(q),
        "gravity_torque": lambda: leg.gravity_torque(q),
        "bias_torque": lambda: leg.bias_torque(q, v),
        "coriolis_matrix": lambda: leg.coriolis_matrix(q, v),
        "forward_dynamics": lambda: leg.forward_dynamics(q, v, tau),
        "inverse_dynamics": lambda: leg.inverse_dynamics(q, v, tau),
        "frame_positions": lambda: leg.frame_positions(q),
        "configuration": lambda: leg.configuration(q),
    }


@pytest.mark.parametrize("argument", ["q", "v", "tau"])
@pytest.mark.parametrize("bad_shape", [(3,), (1,), (2, 1), (), (1, 2)])
def test_wrong_shape(leg, argument, bad_shape):
    """Wrong shapes name the expected (2,) and the given shape."""
    good = np.zeros(2)
    arrays = {"q": good, "v": good, "tau": good}
    arrays[argument] = np.zeros(bad_shape)
    calls = _calls(leg, arrays["q"], arrays["v"], arrays["tau"])
    uses = {"q": list(calls), "v": ["bias_torque", "coriolis_matrix", "forward_dynamics",
                                   "inverse_dynamics"],
            "tau": ["forward_dynamics", "inverse_dynamics"]}[argument]
    for name in uses:
        with pytest.raises(ShapeError) as info:
            calls[name]()
        message = str(info.value)
        assert "(2,)" in message, (name, message)
        assert str(bad_shape) in message, (name, message)
        assert_clean(message)


def test_wrong_configuration_shape():
    """coordinates() names the configuration size nq = 4."""
    leg = uwrctl_pin.example_robot_leg("double_pendulum_continuous", geometry=False)
    with pytest.raises(ShapeError) as info:
        leg.coordinates(np.zeros(2))
    assert "(4,)" in str(info.value) and "(2,)" in str(info.value)


@pytest.mark.parametrize("argument", ["q", "v", "tau"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite(leg, argument, bad):
    """NaN and inf raise NonFiniteError naming the joint."""
    arrays = {"q": np.zeros(2), "v": np.zeros(2), "tau": np.zeros(2)}
    arrays[argument] = np.array([0.1, bad])
    calls = _calls(leg, arrays["q"], arrays["v"], arrays["tau"])
    uses = {"q": list(calls), "v": ["bias_torque", "coriolis_matrix", "forward_dynamics",
                                   "inverse_dynamics"],
            "tau": ["forward_dynamics", "inverse_dynamics"]}[argument]
    for name in uses:
        with pytest.raises(NonFiniteError) as info:
            calls[name]()
        message = str(info.value)
        assert "J2" in message, (name, message)  # the joint holding the bad value
        assert "J1" not in message.split(":")[0], (name, message)
        assert_clean(message)


def test_non_numeric_input(leg):
    """Regression: strings and complex numbers raise InputError, not a bare ValueError."""
    for bad in (["a", "b"], [1 + 1j, 0.0], "ab"):
        with pytest.raises(InputError, match="numeric"):
            leg.mass_matrix(bad)
        with pytest.raises(InputError, match="numeric"):
            leg.forward_dynamics(np.zeros(2), np.zeros(2), bad)


def test_lists_and_ints_are_accepted(leg):
    """Lists of ints are valid inputs."""
    np.testing.assert_array_equal(leg.mass_matrix([0, 1]), leg.mass_matrix(np.array([0.0, 1.0])))


# ---------------------------------------------------------------------- the hierarchy
def test_every_exception_derives_from_uwrctl_error():
    """Every exception of the package derives from UwrctlError."""
    classes = [getattr(exc_module, name) for name in exc_module.__all__]
    assert len(classes) >= 10
    for cls in classes:
        assert inspect.isclass(cls) and issubclass(cls, UwrctlError), cls
        assert getattr(uwrctl_pin, cls.__name__) is cls  # re-exported
    for cls in (URDFError, JointSelectionError, InputError, ShapeError, NonFiniteError):
        assert issubclass(cls, ValueError)
    assert issubclass(JointSelectionError, URDFError)
    assert issubclass(ShapeError, InputError) and issubclass(NonFiniteError, InputError)


def test_bound_violation_error_message():
    """BoundViolationError names the joint, the time and the hint."""
    err = uwrctl_pin.exceptions.BoundViolationError("J2", 1.5, 0.2, 0.1, hint="raise a_inf")
    assert "'J2'" in str(err) and "1.5" in str(err) and "raise a_inf" in str(err)
    assert (err.joint, err.time, err.error, err.bound) == ("J2", 1.5, 0.2, 0.1)
