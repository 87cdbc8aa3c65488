"""pycoop.urdf: chains against Pinocchio's own URDF parser, the layout vectors, every refusal.

References: Pinocchio's ``buildModelFromUrdf`` (its urdfdom-based parser merges fixed links into
their moving parent the same way) for joint placements, axes, link inertias and the tip frame;
``pinocchio.rpy.rpyToMatrix`` for the pose convention; docs/model-layout.md for the name lists.
"""
import builtins
import importlib.metadata
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from pycoop.errors import ScenarioError
from pycoop.urdf import (arm_kin, arm_theta, description, kin_names, object_theta, pose_matrix,
                         read_chain, theta_names)

FIXTURES = Path(__file__).resolve().parent / "urdf"
SIX_DOF = FIXTURES / "six_dof.urdf"
WHERE = "mine.toml: arms[0]"
TOL = 1e-12                      # Pinocchio and we do the same arithmetic in another order


def _erd_urdf(name):
    """A URDF shipped by example-robot-data (the data package, located through its file list)."""
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    for f in files:
        if f.name == name and "ur_description" in f.parts:
            return Path(f.locate())
    pytest.skip(f"example-robot-data has no {name}")


UR = ["ur5_robot.urdf", "ur3_robot.urdf", "ur10_robot.urdf"]


def _pin_model(path):
    pin = pytest.importorskip("pinocchio")
    return pin, pin.buildModelFromUrdf(str(path))


def _pin_axis(pin, model, joint_id, kind):
    """The joint axis from Pinocchio's motion subspace S (linear part for prismatic)."""
    jm = model.joints[joint_id]
    jd = jm.createData()
    jm.calc(jd, pin.neutral(model)[jm.idx_q:jm.idx_q + jm.nq])
    s = np.asarray(jd.S).ravel()
    return s[:3] if kind == "prismatic" else s[3:]


def _check_against_pinocchio(path, base_link, tip_link, n_joints=6):
    """The chain against Pinocchio's model of the file with every joint off the chain locked at
    its neutral position (``buildReducedModel``: the same merge of the links behind them)."""
    pin, full = _pin_model(path)
    chain = read_chain(path, base_link, tip_link, WHERE)
    names = {j.name for j in chain.joints}
    off_chain = [i for i in range(1, full.njoints) if full.names[i] not in names]
    model = pin.buildReducedModel(full, off_chain, pin.neutral(full)) if off_chain else full
    base_in_root = model.frames[model.getFrameId(base_link)].placement.homogeneous
    assert len(chain.joints) == n_joints
    for k, (joint, link) in enumerate(zip(chain.joints, chain.links)):
        i = model.getJointId(joint.name)
        assert i < model.njoints, joint.name
        placement = model.jointPlacements[i].homogeneous
        if k == 0:   # Pinocchio's joint 1 is placed in the root link; ours in base_link
            assert model.parents[i] == 0
            placement = np.linalg.inv(base_in_root) @ placement
        else:
            assert model.names[model.parents[i]] == chain.joints[k - 1].name
        np.testing.assert_allclose(joint.origin, placement, rtol=0, atol=TOL, err_msg=joint.name)
        np.testing.assert_allclose(joint.axis, _pin_axis(pin, model, i, joint.type), rtol=0, atol=TOL)
        np.testing.assert_allclose(link.dynamic_parameters(), model.inertias[i].toDynamicParameters(),
                                   rtol=0, atol=TOL, err_msg=link.name)
    tip = model.frames[model.getFrameId(tip_link)]
    assert model.names[tip.parentJoint] == chain.joints[-1].name
    np.testing.assert_allclose(chain.tip, tip.placement.homogeneous, rtol=0, atol=TOL)
    return chain, pin, model


@pytest.mark.parametrize("name", UR)
def test_ur_arms_equal_pinocchio(name):
    chain, _, model = _check_against_pinocchio(_erd_urdf(name), "base_link", "tool0")
    assert [j.name for j in chain.joints] == list(model.names[1:])
    assert {j.type for j in chain.joints} == {"revolute"}
    assert chain.link_names == ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link",
                                "wrist_2_link", "wrist_3_link")
    assert chain.links[-1].merged == ("ee_link", "tool0")     # massless frames, merged as zero


def test_fixed_links_merged_as_pinocchio_does():
    chain, _, _ = _check_against_pinocchio(SIX_DOF, "base_link", "tool0")
    assert [j.type for j in chain.joints] == ["revolute", "revolute", "prismatic", "revolute",
                                              "revolute", "revolute"]      # j2 is continuous
    assert [link.merged for link in chain.links] == [(), ("sensor",), ("spacer", "spacer_frame"),
                                                     (), (), ("finger", "flange", "tool0")]
    # masses from the fixture's <mass> values: the fixed spacer's 0.8 kg sits on link3; the
    # flange's 0.2 kg and the 0.05 kg finger, behind its own prismatic joint locked at 0, on link6
    np.testing.assert_allclose([link.mass for link in chain.links], [3.0, 2.8, 2.3, 1.2, 0.9, 0.65],
                               rtol=1e-15)
    assert [link.locked for link in chain.links] == [()] * 5 + [("finger_joint",)]


def _erd_panda():
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    for f in files:
        if f.name == "panda.urdf" and "panda_description" in f.parts:
            return Path(f.locate())
    pytest.skip("example-robot-data has no panda.urdf")


@pytest.mark.parametrize("tip_link", ["panda_link8", "panda_hand_tcp"])
def test_panda_seven_joints_fingers_locked_as_pinocchio_does(tip_link):
    # Expected: Pinocchio's model of the file with both finger joints locked at 0 (buildReducedModel).
    chain, _, _ = _check_against_pinocchio(_erd_panda(), "panda_link0", tip_link, n_joints=7)
    assert chain.links[-1].locked == ("panda_finger_joint1", "panda_finger_joint2")
    # link 7 carries its own 0.735522 kg, the hand's 0.73 kg and two 0.015 kg fingers (the file's masses)
    assert chain.links[-1].mass == pytest.approx(0.735522 + 0.73 + 2 * 0.015, rel=1e-15)


def _rotation(axis, angle):
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _kin_tip_pose(kin, chain, q):
    """World pose of the tip frame composed from one arm's kin block alone (no chain origins)."""
    frames = kin.reshape(9, 12)

    def transform(row):
        out = np.eye(4)
        out[:3, 3], out[:3, :3] = row[:3], row[3:].reshape(3, 3)
        return out
    pose = transform(frames[0])
    for k, joint in enumerate(chain.joints):
        motion = np.eye(4)
        if joint.type == "revolute":
            motion[:3, :3] = _rotation(joint.axis, q[k])
        else:
            motion[:3, 3] = joint.axis * q[k]
        pose = pose @ transform(frames[1 + k]) @ motion
    return pose @ transform(frames[7])


@pytest.mark.parametrize("path", [SIX_DOF, "ur5_robot.urdf"])
def test_kin_block_gives_pinocchio_forward_kinematics(path):
    path = _erd_urdf(path) if isinstance(path, str) else path
    pin, model = _pin_model(path)
    chain = read_chain(path, "base_link", "tool0", WHERE)
    base, grasp = [0.3, -0.2, 0.1, 0.2, -0.4, 1.1], [-0.15, 0.0, 0.02, 0.0, 1.5708, 0.3]
    kin = arm_kin(chain, base, grasp)
    assert kin.shape == (108,)
    np.testing.assert_array_equal(kin[96:], [*grasp[:3], *pose_matrix(grasp)[:3, :3].ravel()])
    data, rng = model.createData(), np.random.default_rng(10)
    base_in_root = model.frames[model.getFrameId("base_link")].placement.homogeneous
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 6)
        q_pin = pin.neutral(model)
        for k, joint in enumerate(chain.joints):
            jm = model.joints[model.getJointId(joint.name)]
            q_pin[jm.idx_q:jm.idx_q + jm.nq] = [np.cos(q[k]), np.sin(q[k])] if jm.nq == 2 else [q[k]]
        pin.framesForwardKinematics(model, data, q_pin)
        expected = pose_matrix(base) @ np.linalg.inv(base_in_root) @ data.oMf[model.getFrameId("tool0")].homogeneous
        np.testing.assert_allclose(_kin_tip_pose(kin, chain, q), expected, rtol=0, atol=1e-12)


def test_arm_theta_is_pinocchio_dynamic_parameters_in_order():
    path = _erd_urdf("ur5_robot.urdf")
    _, model = _pin_model(path)
    theta = arm_theta(read_chain(path, "base_link", "tool0", WHERE))
    expected = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, 7)])
    np.testing.assert_allclose(theta, expected, rtol=0, atol=TOL)
    assert theta[0] == 3.7 and theta[10] == 8.393         # ur5_robot.urdf: shoulder, upper arm masses


def test_missing_meshes_load():
    meshes = re.findall(r'filename="([^"]+)"', SIX_DOF.read_text())
    assert len(meshes) == 4 and not any(Path(m.split("://")[-1]).exists() for m in meshes)
    assert read_chain(SIX_DOF, "base_link", "tool0", WHERE).link_names[-1] == "link6"


def test_no_mesh_file_is_looked_up_or_opened(tmp_path, monkeypatch):
    # an existing mesh file (yourdfpy with meshes enabled would check it and hand it to trimesh)
    trap = tmp_path / "trap.stl"
    trap.write_text("not a mesh")
    path = _variant(tmp_path, ("package://no_such_package/meshes/link1.dae", str(trap)))
    touched, real_open, real_isfile = [], builtins.open, os.path.isfile

    def open_spy(file, *args, **kwargs):
        touched.append(str(file))
        return real_open(file, *args, **kwargs)

    def isfile_spy(name):
        touched.append(str(name))
        return real_isfile(name)

    def no_mesh(*args, **kwargs):
        touched.append(str(args[0]))
        raise AssertionError(f"a mesh was loaded: {args}")
    import trimesh
    monkeypatch.setattr(builtins, "open", open_spy)
    monkeypatch.setattr(os.path, "isfile", isfile_spy)
    monkeypatch.setattr(trimesh, "load", no_mesh)
    read_chain(path, "base_link", "tool0", WHERE)
    assert str(trap) not in touched


def test_chain_is_frozen():
    chain = read_chain(SIX_DOF, "base_link", "tool0", WHERE)
    with pytest.raises(AttributeError):
        chain.tip_link = "link6"
    with pytest.raises(ValueError):
        chain.joints[0].origin[0, 3] = 1.0


# --- layout (docs/model-layout.md) ----------------------------------------------------------

def test_kin_names_follow_the_layout():
    names = kin_names()
    assert len(names) == 3 + 2 * 12 * 9 == 219 and len(set(names)) == 219
    assert names[:4] == ["gravity_x", "gravity_y", "gravity_z", "a.base.x"]
    assert names[3:15] == ["a.base." + f for f in
                           ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22")]
    assert names[15] == "a.joint1.x" and names[3 + 12 * 6] == "a.joint6.x"
    assert names[3 + 12 * 7] == "a.tip.x" and names[3 + 12 * 8] == "a.grasp.x"
    assert names[111] == "b.base.x" and names[-1] == "b.grasp.R22"


def test_theta_names_follow_the_layout():
    names = theta_names()
    assert len(names) == 2 * 6 * 10 + 10 == 130 and len(set(names)) == 130
    assert names[:10] == ["a.link1." + f for f in
                          ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")]
    assert names[59] == "a.link6.Izz" and names[60] == "b.link1.m"
    assert names[120:] == ["object." + f for f in
                           ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")]


def test_object_theta_reorders_the_scenario_inertia():
    # scenario order [ixx, iyy, izz, ixy, ixz, iyz] -> Θ order (m, m c, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)
    np.testing.assert_array_equal(object_theta(5.0, [0.05, 0.04, 0.03, 0.001, 0.002, 0.003]),
                                  [5.0, 0.0, 0.0, 0.0, 0.05, 0.001, 0.04, 0.002, 0.003, 0.03])


def test_object_theta_moves_the_inertia_to_the_frame():
    # reference: Pinocchio's Inertia(m, c, I_c).toDynamicParameters() (its own parallel-axis theorem)
    pin = pytest.importorskip("pinocchio")
    c, inertia = [0.03, -0.05, 0.08], [0.05, 0.04, 0.03, 0.001, 0.002, 0.003]
    ic = np.array([[0.05, 0.001, 0.002], [0.001, 0.04, 0.003], [0.002, 0.003, 0.03]])
    np.testing.assert_allclose(object_theta(5.0, inertia, com=c),
                               pin.Inertia(5.0, np.array(c), ic).toDynamicParameters(), rtol=1e-15, atol=1e-16)


@pytest.mark.parametrize("mass, inertia, match", [
    (0.0, [0.05, 0.04, 0.03, 0, 0, 0], r"mass 0\.0; expected a finite mass > 0"),
    (5.0, [0.05, 0.04], r"expected 6 finite numbers"),
    (5.0, [0.01, 0.01, 0.05, 0, 0, 0], r"not physical .*0\.01 \+ 0\.01 < 0\.05"),
    (5.0, [0.01, 0.01, 0.01, 0.02, 0, 0], r"not physical .*one negative"),
])
def test_object_theta_refusals(mass, inertia, match):
    with pytest.raises(ScenarioError, match=r"mine\.toml: object: .*" + match):
        object_theta(mass, inertia, where="mine.toml: object")


@pytest.mark.parametrize("com", [[0.1, 0.2], [0.0, float("nan"), 0.0]])
def test_object_theta_refuses_a_bad_com(com):
    with pytest.raises(ScenarioError, match=r"mine\.toml: object: com .*expected 3 finite numbers \[x, y, z\] in m"):
        object_theta(5.0, [0.05, 0.04, 0.03, 0, 0, 0], where="mine.toml: object", com=com)


def test_pose_matrix_is_urdf_rpy():
    pin = pytest.importorskip("pinocchio")
    rng = np.random.default_rng(3)
    for _ in range(10):
        pose = rng.uniform(-3, 3, 6)
        t = pose_matrix(pose)
        np.testing.assert_allclose(t[:3, :3], pin.rpy.rpyToMatrix(*pose[3:]), rtol=0, atol=1e-15)
        np.testing.assert_array_equal(t[:3, 3], pose[:3])
        np.testing.assert_array_equal(t[3], [0, 0, 0, 1])
    # closed form: yaw = π/2 takes x to y; pitch = π/2 takes x to -z
    np.testing.assert_allclose(pose_matrix([0, 0, 0, 0, 0, np.pi / 2])[:3, 0], [0, 1, 0], atol=1e-16)
    np.testing.assert_allclose(pose_matrix([0, 0, 0, 0, np.pi / 2, 0])[:3, 0], [0, 0, -1], atol=1e-16)
    with pytest.raises(ValueError, match=r"base: expected 6 finite numbers"):
        pose_matrix([0, 0, 0], where="base")


def test_description_is_structure_only():
    chain_a = read_chain(_erd_urdf("ur5_robot.urdf"), "base_link", "tool0", WHERE)
    chain_b = read_chain(SIX_DOF, "base_link", "tool0", WHERE)
    desc = description([chain_a, chain_b])
    assert json.loads(json.dumps(desc)) == desc
    assert desc["kind"] == "spatial" and desc["task_dim"] == 6
    assert [arm["tag"] for arm in desc["arms"]] == ["a", "b"]
    assert desc["arms"][0]["urdf"] == "ur5_robot.urdf"          # file name only
    assert desc["arms"][0]["joints"][0] == {"name": "shoulder_pan_joint", "type": "revolute",
                                            "axis": [0.0, 0.0, 1.0], "link": "shoulder_link"}
    b = desc["arms"][1]["joints"]
    assert [j["type"] for j in b] == ["revolute", "revolute", "prismatic", "revolute", "revolute", "revolute"]
    np.testing.assert_allclose(b[3]["axis"], [0, 2 ** -0.5, 2 ** -0.5], rtol=0, atol=2.3e-16)
    with pytest.raises(ValueError, match=r"chains: expected 2 chains"):
        description([chain_a])


def test_description_ignores_numbers(tmp_path):
    text = SIX_DOF.read_text()
    changed = text.replace('<mass value="0.9"/>', '<mass value="1.7"/>').replace(
        'xyz="0 0.08 0" rpy="0 0 0"', 'xyz="0.1 0.08 0" rpy="0.2 0 0"')
    assert changed != text
    path = tmp_path / "six_dof.urdf"
    path.write_text(changed)
    a, b = (read_chain(p, "base_link", "tool0", WHERE) for p in (SIX_DOF, path))
    assert description([a, a]) == description([b, b])
    assert arm_theta(a)[40] == 0.9 and arm_theta(b)[40] == 1.7


# --- refusals ---------------------------------------------------------------------------------

def _variant(tmp_path, *edits, name="variant.urdf"):
    """The six-DOF fixture with each (old, new) edit applied exactly once, written to tmp_path."""
    text = SIX_DOF.read_text()
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def _refused(path, match, base_link="base_link", tip_link="tool0"):
    with pytest.raises(ScenarioError, match=match) as info:
        read_chain(path, base_link, tip_link, WHERE)
    message = str(info.value)
    assert message.startswith(f"{WHERE}: URDF {path}: "), message
    return message


LINK6_INERTIAL = ('<inertial>\n      <origin xyz="0.01 0 0"/>\n      <mass value="0.4"/>\n      '
                  '<inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>\n    </inertial>')
LINK5_INERTIAL = ('<inertial>\n      <mass value="0.9"/>\n      <inertia ixx="0.0011" ixy="0" ixz="0" '
                  'iyy="0.0012" iyz="0" izz="0.0013"/>\n    </inertial>')


def test_refuses_missing_file(tmp_path):
    _refused(tmp_path / "nope.urdf", r"nope\.urdf: no such file; expected a URDF file")
    _refused(tmp_path, r"is a folder, not a file; expected a URDF file")  # a directory


def test_refuses_unreadable_file(tmp_path, monkeypatch):
    path = _variant(tmp_path)

    def denied(self):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(Path, "read_bytes", denied)
    _refused(path, r"cannot be read \(Permission denied\)")


def test_refuses_non_xml(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x"><link name="a"></robot>')
    _refused(path, r"broken\.urdf: not XML: .*expected a URDF <robot> document")
    path.write_bytes(b"\x00\xff binary")
    _refused(path, r"not XML")
    path.write_text('<sdf version="1.6"/>')
    _refused(path, r"root element <sdf>; expected <robot>")


def test_refuses_links_not_in_the_file(tmp_path):
    _refused(SIX_DOF, r"base_link 'base' is not a link of this file; expected one of: base_link, "
             r"base_mount, finger", base_link="base")
    _refused(SIX_DOF, r"tip_link 'tool1' is not a link", tip_link="tool1")


def test_refuses_tip_not_below_base():
    _refused(SIX_DOF, r"tip_link 'tool0' is not a descendant of base_link 'sensor': going up from it "
             r"ends at the root link 'world'; expected a chain", base_link="sensor")
    _refused(SIX_DOF, r"tip_link 'link1' is not a descendant of base_link 'link3'",
             base_link="link3", tip_link="link1")


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_refuses_floating_and_planar_joints(tmp_path, kind):
    path = _variant(tmp_path, ('<joint name="j3" type="prismatic">', f'<joint name="j3" type="{kind}">'))
    _refused(path, rf"joint 'j3' is {kind}; expected revolute, continuous, prismatic or fixed")


def test_refuses_unknown_joint_type(tmp_path):
    path = _variant(tmp_path, ('<joint name="j3" type="prismatic">', '<joint name="j3" type="ball">'))
    _refused(path, r"joint 'j3' has type 'ball'; expected revolute, continuous, prismatic or fixed")


def test_refuses_mimic_joint(tmp_path):
    path = _variant(tmp_path, ('<axis xyz="0 0 -1"/>', '<axis xyz="0 0 -1"/><mimic joint="j4" multiplier="-1"/>'))
    _refused(path, r"joint 'j5' is a mimic joint \(of 'j4'\); expected independent joints")


def test_seven_joints_read_too_many_or_five_refused(tmp_path, monkeypatch):
    path = _variant(tmp_path, ('<joint name="spacer_joint" type="fixed">',
                               '<joint name="spacer_joint" type="revolute">'))
    chain = read_chain(path, "base_link", "tool0", WHERE)
    assert [j.name for j in chain.joints] == ["j1", "j2", "j3", "spacer_joint", "j4", "j5", "j6"]
    monkeypatch.setattr("pycoop.urdf.MAX_ARM_JOINTS", 6)
    _refused(path, r"7 moving joints between base_link 'base_link' and tip_link 'tool0' "
             r"\(j1, j2, j3, spacer_joint, j4, j5, j6\); expected from 6 \(the task dimension\) to 6")
    _refused(SIX_DOF, r"5 moving joints .*\(j1, j2, j3, j4, j5\); expected from 6", tip_link="link5")
    _refused(SIX_DOF, r"0 moving joints between base_link 'link6' and tip_link 'tool0'; expected from 6",
             base_link="link6")


def test_refuses_moving_link_without_mass(tmp_path):
    # a mesh-only moving link, with nothing fixed to it that carries mass
    mesh_only = '<visual><geometry><mesh filename="package://gone/link5.stl"/></geometry></visual>'
    path = _variant(tmp_path, (LINK5_INERTIAL, mesh_only))
    _refused(path, r"moving link 'link5' \(child of joint 'j5'\) carries no mass: no <inertial> with "
             r"mass > 0 on 'link5'; expected a mass > 0")


def test_massless_moving_link_with_a_massive_fixed_link_is_fine(tmp_path):
    # link6 without <inertial>: the flange fixed to it still carries its 0.2 kg (COM 0.06 m out),
    # and the finger locked at 0 its 0.05 kg (at (0.06, 0.02, 0)): 0.25 kg at (0.06, 0.004, 0)
    path = _variant(tmp_path, (LINK6_INERTIAL, ""))
    link6 = read_chain(path, "base_link", "tool0", WHERE).links[5]
    assert link6.mass == 0.25 and link6.merged == ("finger", "flange", "tool0")
    np.testing.assert_allclose(link6.com, [0.06, 0.004, 0], rtol=0, atol=1e-15)


def test_zero_mass_frame_with_zero_inertia_is_fine(tmp_path):
    # an explicit massless frame (as ur5_robot.urdf writes ee_link and tool0) on link6
    path = _variant(tmp_path, ('<mass value="0.4"/>', '<mass value="0"/>'),
                    ('<inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>',
                     '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'))
    # link6's own 0.4 kg zeroed: the flange's 0.2 kg and the locked finger's 0.05 kg remain
    assert read_chain(path, "base_link", "tool0", WHERE).links[5].mass == 0.25


@pytest.mark.parametrize("edit, match", [
    (('<mass value="0.9"/>', ""), r"link 'link5' has an <inertial> without <mass value=\.\.\.>"),
    (('<mass value="0.9"/>', "<mass/>"), r"link 'link5' has an <inertial> without <mass value=\.\.\.>"),
    (('iyy="0.0012" iyz="0" izz="0.0013"', 'iyy="0.0012" iyz="0"'),
     r"link 'link5' has an <inertial> without <inertia izz>; expected all of ixx, ixy, ixz, iyy, iyz, izz"),
    (('<inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0013"/>', ""),
     r"link 'link5' has an <inertial> without <inertia ixx ixy ixz iyy iyz izz>"),
    (('<mass value="0.9"/>', '<mass value="-0.9"/>'), r"link 'link5' has mass -0\.9 kg; expected a mass > 0"),
    (('<mass value="0.9"/>', '<mass value="0"/>'), r"link 'link5' has mass 0 kg; expected a mass > 0"),
    (('<mass value="0.8"/>', '<mass value="-0.8"/>'), r"link 'spacer' has mass -0\.8 kg"),   # merged into link3
    (('<mass value="0.9"/>', '<mass value="nan"/>'), r"link 'link5' has non-finite inertial data"),
    (('ixx="0.0011" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0013"',
      'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.005"'),
     r"link 'link5' has an inertia that is not physical \(principal moments .*: 0\.001 \+ 0\.001 < 0\.005\); "
     r"expected a symmetric positive semi-definite tensor"),
    (('ixx="0.0011" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0013"',
      'ixx="0.0011" ixy="0.002" ixz="0" iyy="0.0012" iyz="0" izz="0.0013"'),
     r"link 'link5' has an inertia that is not physical \(principal moments .*one negative\)"),
    (('<inertia ixx="0.0004" ixy="0.00005"', '<inertia ixx="-0.0004" ixy="0.00005"'),
     r"link 'sensor' has an inertia that is not physical"),                            # merged into link2
])
def test_refuses_bad_inertial_data(tmp_path, edit, match):
    _refused(_variant(tmp_path, edit), match)


def test_refuses_zero_axis(tmp_path):
    _refused(_variant(tmp_path, ('<axis xyz="0 0 -1"/>', '<axis xyz="0 0 0"/>')),
             r"joint 'j5' has axis \[0\. 0\. 0\.\]; expected 3 finite numbers, not all zero")


def test_refuses_a_urdf_that_is_not_a_tree(tmp_path):
    _refused(_variant(tmp_path, ('<link name="finger">', '<link name="link4"/>\n  <link name="finger">')),
             r"two <link> elements named 'link4'; expected unique names")
    _refused(_variant(tmp_path, ('<parent link="link6"/><child link="finger"/>',
                                 '<parent link="link6"/><child link="link5"/>')),
             r"link 'link5' is the child of two joints, 'j5' and 'finger_joint'; expected a tree")
    _refused(_variant(tmp_path, ('<parent link="link5"/><child link="link6"/>', '<child link="link6"/>')),
             r"not a valid URDF .*expected every <link> and <joint> with a name")


@pytest.mark.parametrize("name", UR)
def test_joint_limits_equal_pinocchios(name):
    """Reference: Pinocchio's URDF parser (lowerPositionLimit, upperPositionLimit,
    velocityLimit, effortLimit), which shares no code with yourdfpy."""
    path = _erd_urdf(name)
    pin, model = _pin_model(path)
    limits = read_chain(path, "base_link", "tool0", WHERE).joint_limits()
    chain = read_chain(path, "base_link", "tool0", WHERE)
    for k, joint in enumerate(chain.joints):
        i = model.getJointId(joint.name)
        iq, iv = model.idx_qs[i], model.idx_vs[i]
        assert limits["lower"][k] == pytest.approx(model.lowerPositionLimit[iq], abs=1e-12)
        assert limits["upper"][k] == pytest.approx(model.upperPositionLimit[iq], abs=1e-12)
        assert limits["velocity"][k] == pytest.approx(model.velocityLimit[iv], abs=1e-12)
        assert limits["effort"][k] == pytest.approx(model.effortLimit[iv], abs=1e-12)


def test_joint_limits_absent_or_continuous_are_infinite(tmp_path):
    """Reference: the fixture's own <limit> elements (j1 revolute ±3 rad, 100 N m, 3 rad/s; j2
    continuous: no position limit; j3 prismatic ±0.1 m)."""
    limits = read_chain(SIX_DOF, "base_link", "tool0", WHERE).joint_limits()
    assert (limits["lower"][0], limits["upper"][0], limits["effort"][0], limits["velocity"][0]) == (-3, 3, 100, 3)
    assert limits["lower"][1] == -np.inf and limits["upper"][1] == np.inf
    assert (limits["lower"][2], limits["upper"][2]) == (-0.1, 0.1)
    no_limit = tmp_path / "no_limit.urdf"
    no_limit.write_text(SIX_DOF.read_text().replace('<limit lower="-3" upper="3" effort="100" velocity="3"/>', ""))
    first = read_chain(no_limit, "base_link", "tool0", WHERE).joint_limits()
    assert [first[k][0] for k in ("lower", "upper", "velocity", "effort")] == [-np.inf, np.inf, np.inf, np.inf]
    crossed = tmp_path / "crossed.urdf"
    crossed.write_text(SIX_DOF.read_text().replace('lower="-3" upper="3" effort="100"', 'lower="1" upper="-1" effort="100"'))
    with pytest.raises(ScenarioError, match=r"j1.*lower=1 upper=-1.*expected lower <= upper"):
        read_chain(crossed, "base_link", "tool0", WHERE)
