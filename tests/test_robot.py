"""The floating-base Robot: legs from the tree, fixed-base legs, index maps, statics, errors.

References: Pinocchio's own fixed-base model of the same URDF (``buildModelFromUrdf``
without a root joint) for each leg's M and g; the URDF's declared masses; the closed-form
static balance (foot forces sum to the weight); uniform solids for the crab's inertials.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from uwrctl_pin.exceptions import (
    FixedBaseError,
    FootFrameError,
    FootNotBelowLegError,
    JointSelectionError,
    MissingFootError,
    OptionalDependencyError,
    SharedJointError,
)
from uwrctl_pin.legs.urdf import read_urdf
from uwrctl_pin.robot import (
    CRAB_STANDING_ANGLES,
    Robot,
    bundled_robot_urdf,
    crab_robot,
    example_robot,
    load_robot,
)

#: robot -> (number of legs, foot frames)
EXPECTED = {
    "crab_robot": {f"{s}{k}": f"{s}{k}_foot" for s in "LR" for k in (1, 2, 3)},
    "solo12": {leg: f"{leg}_FOOT" for leg in ("FL", "FR", "HL", "HR")},
    "go1": {leg: f"{leg}_foot" for leg in ("FL", "FR", "RL", "RR")},
    "a1": {leg: f"{leg}_foot" for leg in ("FL", "FR", "RL", "RR")},
    "anymal": {leg: f"{leg}_FOOT" for leg in ("LF", "LH", "RF", "RH")},
    # links named as joints (LF_HAA is both): renamed <name>_link, as for a leg
    "anymal_c": {leg: f"{leg}_FOOT" for leg in ("LF", "LH", "RF", "RH")},
}


def _robot(name: str) -> Robot:
    if name == "crab_robot":
        return crab_robot()
    try:
        return example_robot(name, geometry=False)  # meshes are slow to load, not needed
    except OptionalDependencyError as exc:  # pragma: no cover - dependency missing
        pytest.skip(str(exc))


@pytest.fixture(scope="module", params=sorted(EXPECTED))
def robot(request) -> Robot:
    """Each robot once per module."""
    return _robot(request.param)


def _fixed_model(robot: Robot) -> pin.Model:
    """Pinocchio's fixed-base model of the same URDF, built independently."""
    return pin.buildModelFromUrdf(robot.source)


def test_legs_found_from_the_tree(robot):
    expected = EXPECTED[robot.name]
    assert {name: leg.foot for name, leg in robot.legs.items()} == expected
    for leg in robot.legs.values():
        assert len(leg.joints) == 3
        frame = robot.model.frames[robot.model.getFrameId(leg.foot)]
        # the foot rides on the leg's last joint, and the leg's joints are its ancestors
        assert frame.parentJoint == leg.joint_ids[-1]
        j, chain = frame.parentJoint, []
        while j > 1:
            chain.append(j)
            j = robot.model.parents[j]
        assert tuple(chain[::-1]) == leg.joint_ids
    joints = [j for leg in robot.legs.values() for j in leg.joints]
    assert sorted(joints) == sorted(robot.joint_names)  # every joint in exactly one leg


def test_configuration_convention_and_index_maps(robot):
    m = robot.model
    assert m.joints[1].shortname() == "JointModelFreeFlyer"
    assert robot.nq == robot.nv + 1 == 7 + 3 * len(robot.legs)
    for leg in robot.legs.values():
        assert leg.q_index.tolist() == [m.joints[j].idx_q for j in leg.joint_ids]
        assert leg.v_index.tolist() == [m.joints[j].idx_v for j in leg.joint_ids]
        assert [robot.joint_names[i] for i in leg.joint_index] == list(leg.joints)
    q = robot.neutral()
    assert q[:7].tolist() == [0, 0, 0, 0, 0, 0, 1]  # x y z qx qy qz qw
    # the leg's coordinates sit at its q indices
    rng = np.random.default_rng(3)
    for name, leg in robot.legs.items():
        angles = rng.uniform(-0.5, 0.5, 3)
        q2 = robot.with_leg_coordinates(q, name, angles)
        assert np.array_equal(q2[leg.q_index], angles)
        assert np.array_equal(robot.leg_coordinates(name, q2), angles)


def test_total_mass_is_the_urdfs(robot):
    desc = read_urdf(robot.source, check_meshes=False)
    assert robot.total_mass == pytest.approx(sum(link.mass for link in desc.links), rel=1e-12)


def test_fixed_base_leg_equals_the_full_model_with_the_base_fixed(robot):
    fixed = _fixed_model(robot)
    data = fixed.createData()
    rng = np.random.default_rng(11)
    for name, record in robot.legs.items():
        leg = robot.leg(name)
        assert leg.joint_names == record.joints
        idx = [fixed.joints[fixed.getJointId(j)].idx_v for j in record.joints]
        for _ in range(3):
            q_full = rng.uniform(-1.0, 1.0, fixed.nq)
            q_leg = q_full[idx]
            g_full = pin.computeGeneralizedGravity(fixed, data, q_full)[idx]
            assert np.allclose(leg.gravity_torque(q_leg), g_full, rtol=1e-10, atol=1e-12)
            M_full = pin.crba(fixed, data, q_full)
            M_full = np.triu(M_full) + np.triu(M_full, 1).T
            assert np.allclose(leg.mass_matrix(q_leg), M_full[np.ix_(idx, idx)], rtol=1e-10,
                               atol=1e-12)
            # the foot frame is kept and placed as in the floating model with the base fixed
            q = robot.with_leg_coordinates(robot.neutral(), name, q_leg)
            foot = robot.foot_positions(q)[name]
            assert np.allclose(leg.frame_positions(q_leg)[record.foot], foot, atol=1e-12)


def test_tilted_base_leg_gravity_equals_the_floating_models_joint_rows(robot):
    rng = np.random.default_rng(5)
    base = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.7), np.array([0.1, -0.2, 0.4]))
    q = robot.configuration(rng.uniform(-0.8, 0.8, len(robot.joint_names)), base=base)
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    name = next(iter(robot.legs))
    leg = robot.leg(name, base=base)
    record = robot.legs[name]
    assert np.allclose(leg.gravity_torque(q[record.q_index]), g[record.v_index], rtol=1e-10,
                       atol=1e-12)
    upright = robot.leg(name)
    assert not np.allclose(upright.gravity_torque(q[record.q_index]), g[record.v_index])


def test_hip_placements_and_description_of_the_crab():
    robot = crab_robot(geometry=False)
    for side, sign in (("L", 1.0), ("R", -1.0)):
        for k, x in enumerate((0.16, 0.0, -0.16)):
            hip = robot.hip_placement(f"{side}{k + 1}")
            assert np.allclose(hip.translation, [x, sign * 0.18, 0.0])
            yaw = sign * (np.pi / 2 - 0.35 * (1 - k))
            assert np.allclose(hip.rotation, pin.rpy.rpyToMatrix(0.0, 0.0, yaw))
            # the fixed-base leg's first joint sits at the hip in the body frame
            leg = robot.leg(f"{side}{k + 1}")
            assert leg.model.jointPlacements[1].isApprox(hip)
    import json

    described = json.loads(json.dumps(robot.describe()))
    assert described["nq"] == 25 and described["nv"] == 24
    assert described["legs"]["R3"]["v_index"] == list(range(21, 24))


CONTINUOUS = """<robot name="wheelie">
  <link name="body"><inertial><mass value="2"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="body"/><child link="arm"/>
    <axis xyz="0 0 1"/></joint>
  <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="knee" type="revolute"><parent link="arm"/><child link="shin"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="5" velocity="5"/></joint>
  <link name="shin"><inertial><origin xyz="0 0 -0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="toe_joint" type="fixed"><parent link="shin"/><child link="toe"/>
    <origin xyz="0 0 -0.2"/></joint>
  <link name="toe"/>
</robot>"""


def test_a_continuous_joint_takes_two_coordinates():
    robot = load_robot(CONTINUOUS, geometry=False)
    assert robot.nq == robot.nv + 2  # the quaternion's extra number and (cos, sin)
    leg = robot.legs["toe"]
    assert leg.joints == ("spin", "knee") and len(leg.q_index) == 3
    q = robot.with_leg_coordinates(robot.neutral(), "toe", [2.5, -0.4])
    assert np.allclose(robot.leg_coordinates("toe", q), [2.5, -0.4])
    assert np.allclose(q[leg.q_index[:2]], [np.cos(2.5), np.sin(2.5)])
    fixed = robot.leg("toe")
    assert fixed.joint_types == ("continuous", "revolute")
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    assert np.allclose(fixed.gravity_torque([2.5, -0.4]), g[leg.v_index], atol=1e-12)


def test_leg_is_a_fresh_copy_each_call():
    robot = crab_robot(geometry=False)
    a, b = robot.leg("L1"), robot.leg("L1")
    assert a.model is b.model and a.data is not b.data


def test_stance_balances_the_weight(robot):
    q = robot.standing_configuration()
    feet = robot.foot_positions(q)
    radii = {name: robot.foot_radius(name) for name in robot.legs}
    assert min(feet[n][2] - radii[n] for n in robot.legs) == pytest.approx(0.0, abs=1e-12)
    tau, forces = robot.stance_torques(q)
    total = sum(forces.values())
    weight = robot.total_mass * -robot.gravity
    assert np.allclose(total, weight, rtol=1e-10, atol=1e-9)
    # moments about the centre of mass balance too: sum (p_f - c) x F_f = 0
    c = pin.centerOfMass(robot.model, robot.model.createData(), q)
    moment = sum(np.cross(feet[n] - c, f) for n, f in forces.items())
    assert np.allclose(moment, 0.0, atol=1e-8)
    # and the joint torques are what the joints need: S^T tau = g - J^T F
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    g = pin.computeGeneralizedGravity(model, data, q)
    JtF = sum(pin.getFrameJacobian(model, data, model.getFrameId(robot.legs[n].foot),
                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3].T @ f
              for n, f in forces.items())
    assert np.allclose(g - JtF, np.r_[np.zeros(6), tau], atol=1e-8)


def test_given_legs_and_feet_equal_the_found_ones():
    found = crab_robot(geometry=False)
    legs = {name: list(leg.joints) for name, leg in found.legs.items()}
    feet = {name: leg.foot for name, leg in found.legs.items()}
    given = Robot.from_model(found.model, legs=legs, feet=feet)
    only_legs = Robot.from_model(found.model, legs=legs)
    only_feet = Robot.from_model(found.model, feet=feet)
    for other in (given, only_legs, only_feet):
        assert {n: (g.joints, g.foot) for n, g in other.legs.items()} == \
            {n: (g.joints, g.foot) for n, g in found.legs.items()}


def test_leaf_frames_are_feet_when_no_name_matches():
    crab = crab_robot(geometry=False)
    robot = Robot.from_model(crab.model, foot_pattern="no-such-frame")
    assert {n: g.foot for n, g in robot.legs.items()} == \
        {f"{s}{k}_foot": f"{s}{k}_foot" for s in "LR" for k in (1, 2, 3)}


# ---------------------------------------------------------------------- the crab itself
def test_crab_urdf_links_have_inertials_collisions_and_limits():
    root = etree.parse(str(bundled_robot_urdf("crab-robot"))).getroot()
    links = root.findall("link")
    assert len(links) == 1 + 6 * 4
    for link in links:
        assert link.find("inertial") is not None, link.get("name")
        collision = link.find("collision/geometry")
        assert collision is not None, link.get("name")
        mass = float(link.find("inertial/mass").get("value"))
        inertia = link.find("inertial/inertia")
        ixx, iyy, izz = (float(inertia.get(k)) for k in ("ixx", "iyy", "izz"))
        shape = collision[0]
        # the inertial is the uniform solid of the collision shape with the link's mass
        if shape.tag == "box":
            a, b, c = (float(x) for x in shape.get("size").split())
            expected = (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12,
                        mass * (a * a + b * b) / 12)
        elif shape.tag == "cylinder":  # laid along x (rpy 0 pi/2 0)
            r, length = float(shape.get("radius")), float(shape.get("length"))
            t = mass * (3 * r * r + length * length) / 12
            expected = (mass * r * r / 2, t, t)
        else:
            r = float(shape.get("radius"))
            expected = (0.4 * mass * r * r,) * 3
        assert np.allclose((ixx, iyy, izz), expected, rtol=1e-5), link.get("name")
    for joint in root.findall("joint"):
        if joint.get("type") == "fixed":
            continue
        limit = joint.find("limit")
        for key in ("lower", "upper", "effort", "velocity"):
            assert limit.get(key) is not None, (joint.get("name"), key)


def test_crab_submerged_weight_is_a_quarter_to_a_half_of_its_dry_weight():
    from uwrctl_pin.effects.water import Water, WaterEffect, hydrodynamics_from_geometry

    robot = crab_robot()
    records = hydrodynamics_from_geometry(robot.model, robot.collision_model)
    volume = sum(r.volume for r in records)
    assert len(records) == 1 + 6 * 4 and all(r.volume > 0 for r in records)
    dry = robot.total_mass
    ratio = (dry - 1025.0 * volume) / dry
    assert 0.25 <= ratio <= 0.5
    # the water model's buoyancy on the standing robot: the feet carry the submerged weight
    effect = WaterEffect(Water(1025.0))
    effect.attach(robot)  # the effect reads .model and .collision_model only
    q = robot.standing_configuration()
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    buoyancy = effect.generalized_force(0.0, q, np.zeros(robot.nv), robot.model, data).copy()
    _, forces = robot.stance_torques(q, generalized_force=buoyancy)
    carried = sum(f[2] for f in forces.values())
    assert carried == pytest.approx(ratio * dry * 9.81, rel=1e-9)


@pytest.mark.parametrize("stance", [None, ("L1", "R2", "L3"), ("R1", "L2", "R3")])
def test_crab_stands_dry_within_its_effort_limits(stance):
    robot = crab_robot(geometry=False)
    q = robot.standing_configuration(CRAB_STANDING_ANGLES)
    tau, forces = robot.stance_torques(q, stance=stance)
    assert all(f[2] > 0 for f in forces.values())  # no foot pulls
    assert np.all(np.abs(tau) < robot.effort_limits())
    # on a tripod the femur carries a third of the weight at its reach (closed form)
    if stance is not None:
        reach = 0.30 * math.cos(CRAB_STANDING_ANGLES[1])  # femur joint to foot, horizontally
        assert abs(tau[robot.legs[stance[1]].v_index[1] - 6]) == pytest.approx(
            forces[stance[1]][2] * reach, rel=0.25)


# ---------------------------------------------------------------------- bad input
WORLD_FIXED = """<robot name="bolted">
  <link name="world"/>
  <joint name="bolt" type="fixed"><parent link="world"/><child link="base"/></joint>
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hip" type="revolute"><parent link="base"/><child link="shin"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="shin"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="ankle" type="fixed"><parent link="shin"/><child link="foot"/>
    <origin xyz="0 0 -0.3"/></joint>
  <link name="foot"/>
</robot>"""


def test_a_urdf_fixed_to_the_world_is_refused():
    with pytest.raises(FixedBaseError, match="'world'.*'bolt'"):
        load_robot(WORLD_FIXED, geometry=False)
    floating = WORLD_FIXED.replace('type="fixed"><parent link="world"',
                                   'type="floating"><parent link="world"')
    robot = load_robot(floating, geometry=False)  # its own floating joint is the free flyer
    assert robot.model.names[1] == "bolt" and robot.nv == 7
    assert {n: g.foot for n, g in robot.legs.items()} == {"foot": "foot"}


def test_a_model_without_a_free_flyer_is_refused():
    with pytest.raises(FixedBaseError, match="free-flyer"):
        Robot(pin.buildModelFromUrdf(str(bundled_robot_urdf("crab_robot"))))


@pytest.fixture(scope="module")
def crab_model() -> pin.Model:
    return crab_robot(geometry=False).model


def test_a_leg_without_a_foot_is_named(crab_model):
    with pytest.raises(MissingFootError, match="leg 'X'.*'L1_coxa_yaw'"):
        Robot(crab_model, legs={"X": ["L1_coxa_yaw"]}, foot_pattern="R1_foot")
    with pytest.raises(MissingFootError, match="on the body"):
        Robot(crab_model, feet={"X": "carapace"})


def test_legs_sharing_a_joint_are_named(crab_model):
    with pytest.raises(SharedJointError, match="'A' and 'B'.*'L1_femur_pitch'"):
        Robot(crab_model, legs={"A": ["L1_coxa_yaw", "L1_femur_pitch"],
                                "B": ["L1_femur_pitch", "L1_tibia_pitch"]})


def test_a_foot_not_below_its_leg_is_named(crab_model):
    with pytest.raises(FootNotBelowLegError, match="'R1_foot' of leg 'A'.*L1_coxa_yaw"):
        Robot(crab_model, legs={"A": ["L1_coxa_yaw", "L1_femur_pitch", "L1_tibia_pitch"]},
              feet={"A": "R1_foot"})


def test_unknown_names_are_named(crab_model):
    with pytest.raises(JointSelectionError, match="unknown joint 'knee' in leg 'A'"):
        Robot(crab_model, legs={"A": ["L1_coxa_yaw", "knee"]})
    with pytest.raises(FootFrameError, match="unknown foot frame 'paw'.*L1_foot"):
        Robot(crab_model, feet={"A": "paw"})
    with pytest.raises(JointSelectionError, match="unknown joint 'knee'"):
        crab_robot(geometry=False).standing_configuration({"knee": 0.1})


# ---------------------------------------------------------------------- the CLI
def test_cli_info_crab_robot_in_seawater(capsys):
    from uwrctl_pin import cli

    assert cli.main(["info", "crab-robot", "--water", "seawater"]) == 0
    out = capsys.readouterr().out
    robot = crab_robot()
    for name, leg in robot.legs.items():
        assert f"{name} " in out and leg.foot in out
        for joint in leg.joints:
            assert joint in out
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines() if line.strip()}
    assert float(rows["carapace"][0]) == 26 and float(rows["carapace"][1]) == 0.018
    from uwrctl_pin.effects.water import hydrodynamics_from_geometry

    volume = sum(r.volume for r in hydrodynamics_from_geometry(robot.model,
                                                              robot.collision_model))
    submerged = (robot.total_mass - 1025.0 * volume) * 9.81
    assert f"submerged weight {submerged:.4g} N = " \
        f"{100 * submerged / (robot.total_mass * 9.81):.3g} % of the dry weight" in out
    assert f"dry weight {robot.total_mass * 9.81:.4g} N" in out


def test_cli_info_crab_robot_refuses_leg_options(capsys):
    from uwrctl_pin import cli

    assert cli.main(["info", "crab-robot", "--joints", "L1_coxa_yaw"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "--joints applies to a leg" in err[0]


# ---------------------------------------------------------------------- the viewer
def test_html_replay_of_the_crab_holds_every_link(tmp_path):
    pytest.importorskip("meshcat")
    import base64
    import json
    import re

    import umsgpack

    from uwrctl_pin.viewer.robot import GROUND_NODE, ROBOT_NODE, export_robot_replay

    robot = crab_robot()
    standing = robot.standing_configuration()
    t = np.linspace(0.0, 1.0, 101)
    q = np.array([robot.configuration(np.asarray(robot.standing_angles)
                                      + 0.2 * np.sin(2 * np.pi * s), base=pin.SE3(
                                          pin.rpy.rpyToMatrix(0.0, 0.0, 0.3 * s),
                                          np.array([0.0, 0.1 * s, standing[2]])))
                  for s in t])
    _, forces = robot.stance_torques(standing)
    foot_forces = np.repeat(np.array([forces[n] for n in robot.legs])[None], len(t), axis=0)
    from uwrctl_pin.effects.terrain import RoughSeabed

    terrain = RoughSeabed(0.02, 0.4, seed=1, extent=2.0, resolution=0.1)
    path = export_robot_replay(robot, t, q, tmp_path / "crab.html", fps=20,
                               foot_forces=foot_forces, terrain=terrain, water=(0.3, 0, 0))
    html = path.read_text(encoding="utf-8")
    manifest = json.loads(re.search(r'id="uwrctl-robot-replay">(.*?)</script>', html,
                                    re.S).group(1).replace("<\\/", "</"))
    links = [link.get("name") for link in
             etree.parse(str(bundled_robot_urdf("crab_robot"))).getroot().findall("link")]
    assert sorted(manifest["links"]) == sorted(links)
    assert manifest["frames"] == 21 and manifest["foot_forces"]
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    commands = [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    for obj in robot.visual_model.geometryObjects:
        assert f"/meshcat/{ROBOT_NODE}/visuals/{obj.name}" in objects
    ground = next(c for c in commands if c["type"] == "set_object"
                  and c["path"] == f"/meshcat/{GROUND_NODE}")
    geometry = ground["object"]["geometries"][0]  # the terrain's own mesh, not a slab
    assert geometry["type"] == "BufferGeometry"
    positions = np.frombuffer(geometry["data"]["attributes"]["position"]["array"].data,
                              dtype=np.float32).reshape(-1, 3)
    assert np.allclose(positions, terrain.to_mesh().vertices, atol=1e-6)
    assert any(p.startswith("/meshcat/water") for p in objects)
    for link in links:  # every link has its geometry on the page
        assert any(f"/visuals/{link}_" in path for path in objects), link
    animation = next(c for c in commands if c["type"] == "set_animation")
    animated = {clip["path"] for clip in animation["animations"]}
    assert any("L1_tibia" in p for p in animated) and any("carapace" in p for p in animated)
    assert any("foot_forces/L1" in p for p in animated)


def test_an_installed_robot_is_built_once_and_each_load_gets_its_own_copies():
    """example-robot-data's URDFs (site-packages) are built once per process: go1's meshes
    take seconds; each load gets copies, so one robot's changes never reach another; a
    user's file (not installed) is read every time."""
    import numpy as np

    from uwrctl_pin.robot import robot as robot_module

    first, second = example_robot("go1"), example_robot("go1")
    assert first.model is not second.model
    assert first.collision_model is not second.collision_model
    assert first.collision_model.ngeoms == second.collision_model.ngeoms > 0
    np.testing.assert_array_equal(first.standing_configuration(),
                                  second.standing_configuration())
    second.model.gravity.linear = np.array([0.0, 0.0, -1.0])
    assert first.model.gravity.linear[2] == -9.81
    hexa = str(Path(__file__).parent / "data" / "hexa.urdf")
    assert not robot_module._installed(hexa)
    assert robot_module._installed(first.source)
