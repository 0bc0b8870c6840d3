"""The URDF reader and the chain between two links: names, types, limits, frames, errors."""
import math

import numpy as np
import pytest
from kin_helpers import mixed_joints, urdf_text

from pndmp_kinematics import KinematicChain, URDFError
from pndmp_kinematics._urdf import parse_urdf, rpy_matrix

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


def test_panda_chain_is_the_urdf_chain(panda):
    assert panda.joint_names == PANDA_ARM
    assert panda.joint_types == ("revolute",) * 7
    assert panda.n_joints == 7
    np.testing.assert_allclose(panda.lower, [-2.9671, -1.8326, -2.9671, -3.1416, -2.9671,
                                             -0.0873, -2.9671])
    np.testing.assert_allclose(panda.upper, [2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223,
                                             2.9671])
    np.testing.assert_allclose(panda.velocity_limits, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(panda.effort_limits, [87] * 4 + [12] * 3)
    # every joint from the base, the fixed ones included
    assert [j.name for j in panda.joints] == list(PANDA_ARM) + [
        "panda_joint8", "panda_hand_joint", "panda_grasptarget_hand"]
    assert "panda_grasptarget" in repr(panda)


def test_defaults_are_the_root_and_the_one_leaf(panda_urdf):
    text = urdf_text(mixed_joints()[:8])          # no side branch: one leaf
    chain = KinematicChain.from_urdf(text)
    assert (chain.base_link, chain.tip_link) == ("base", "tool")
    assert chain.joint_names == ("j1", "j2", "j3", "j4", "j5", "j6")
    assert chain.joint_types == ("revolute", "revolute", "prismatic", "continuous",
                                 "revolute", "revolute")
    assert chain.lower[3] == -math.inf and chain.upper[3] == math.inf
    with pytest.raises(URDFError, match="tip_link must be given.*'panda_leftfinger'"):
        KinematicChain.from_urdf(panda_urdf)


def test_a_different_base_and_tip(panda_urdf):
    chain = KinematicChain.from_urdf(panda_urdf, "panda_link3", "panda_hand")
    assert chain.joint_names == ("panda_joint4", "panda_joint5", "panda_joint6",
                                 "panda_joint7")
    finger = KinematicChain.from_urdf(panda_urdf, "panda_hand", "panda_leftfinger")
    assert finger.joint_names == ("panda_finger_joint1",)
    assert finger.joint_types == ("prismatic",)
    assert (finger.lower[0], finger.upper[0]) == (0.0, 0.04)
    empty = KinematicChain.from_urdf(panda_urdf, "panda_hand", "panda_grasptarget")
    assert empty.n_joints == 0
    np.testing.assert_allclose(empty.forward_matrix(np.zeros(0))[:3, 3], [0, 0, 0.105])
    assert empty.jacobian(np.zeros(0)).shape == (6, 0)


def test_joint_names_reorder_the_vectors(panda_urdf, panda):
    order = PANDA_ARM[::-1]
    rev = KinematicChain.from_urdf(panda_urdf, "panda_link0", "panda_grasptarget",
                                   joint_names=order)
    assert rev.joint_names == order
    q = panda.random_configurations(5, random_state=0)
    np.testing.assert_allclose(rev.forward_matrix(q[:, ::-1]), panda.forward_matrix(q))
    np.testing.assert_allclose(rev.jacobian(q[:, ::-1]), panda.jacobian(q)[..., ::-1])
    np.testing.assert_allclose(rev.lower, panda.lower[::-1])
    with pytest.raises(URDFError, match="joint_names must name each movable joint.*"
                                        "panda_joint1.*got panda_joint1, panda_joint2"):
        KinematicChain.from_urdf(panda_urdf, "panda_link0", "panda_grasptarget",
                                 joint_names=["panda_joint1", "panda_joint2"])


def test_joint_vector_from_a_joint_state(panda):
    names = ["panda_finger_joint1"] + list(PANDA_ARM[::-1]) + ["panda_finger_joint2"]
    positions = [0.04] + [0.7, 0.6, 0.5, -0.4, 0.3, 0.2, 0.1] + [0.04]
    np.testing.assert_allclose(panda.joint_vector(names, positions),
                               [0.1, 0.2, 0.3, -0.4, 0.5, 0.6, 0.7])
    with pytest.raises(ValueError, match="missing: panda_joint3"):
        panda.joint_vector([n for n in names if n != "panda_joint3"], positions[:-1])
    with pytest.raises(ValueError, match="same length, got 9 names and 8 positions"):
        panda.joint_vector(names, positions[:-1])


@pytest.mark.parametrize("base,tip,match", [
    ("panda_link9", "panda_grasptarget", "base_link must be a link of robot 'panda'"),
    ("panda_link0", "grasp", r"tip_link must be a link of robot 'panda': one of "
                             r"'panda_link0'.*got 'grasp'"),
    ("panda_hand", "panda_link3", "base_link must be tip_link 'panda_link3' or one of its "
                                  "ancestors.*got 'panda_hand'"),
    ("panda_leftfinger", "panda_rightfinger", "ancestors"),
])
def test_unknown_or_unrelated_frames(panda_urdf, base, tip, match):
    with pytest.raises(URDFError, match=match):
        KinematicChain.from_urdf(panda_urdf, base, tip)


def test_urdf_error_is_a_value_error():
    assert issubclass(URDFError, ValueError)


BAD = [
    ("<robot name='r'><link name='a'/>", "not well-formed XML"),
    ("panda.urdf", "must be the URDF text.*from_urdf_file"),
    ("", "must be the URDF text"),
    ("<sdf><model/></sdf>", "must have a <robot> root element, got <sdf>"),
    ("<robot name='r'></robot>", "at least one <link>"),
    ("<robot name='r'><link name='a'/><link name='a'/></robot>", "unique, got 'a' twice"),
    ("<robot name='r'><link name='a'/><link name='b'/></robot>", "exactly one root link"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='hinge'>"
     "<parent link='a'/><child link='b'/></joint></robot>", "type must be one of revolute"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
     "<parent link='a'/><child link='b'/></joint></robot>", "must have a <limit> element"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='fixed'>"
     "<parent link='a'/><child link='c'/></joint></robot>", "child link 'c' is not a declared"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='fixed'>"
     "<parent link='a'/></joint></robot>", r"must have a <child link=.*/> element"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='fixed'>"
     "<parent link='a'/><child link='b'/><origin xyz='0 0'/></joint></robot>",
     "xyz=\"0 0\" must be 3 finite numbers"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='continuous'>"
     "<parent link='a'/><child link='b'/><axis xyz='0 0 0'/></joint></robot>",
     "axis must be non-zero"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
     "<parent link='a'/><child link='b'/><limit lower='1' upper='-1'/></joint></robot>",
     "lower must be <= upper"),
    ("<robot name='r'><link name='a'/><link name='b'/><link name='c'/>"
     "<joint name='j1' type='fixed'><parent link='b'/><child link='c'/></joint>"
     "<joint name='j2' type='fixed'><parent link='c'/><child link='b'/></joint></robot>",
     "must form a tree, got a loop"),
    ("<robot name='r'><link name='a'/><link name='b'/><link name='c'/>"
     "<joint name='j1' type='fixed'><parent link='a'/><child link='c'/></joint>"
     "<joint name='j2' type='fixed'><parent link='b'/><child link='c'/></joint></robot>",
     "link 'c' has two parent joints"),
]


@pytest.mark.parametrize("text,match", BAD, ids=[m for _, m in BAD])
def test_bad_urdf(text, match):
    with pytest.raises(URDFError, match=match):
        KinematicChain.from_urdf(text)


def test_not_text():
    with pytest.raises(TypeError, match="urdf must be the URDF text.*got int"):
        KinematicChain.from_urdf(3)


def test_bytes_and_file(tmp_path, panda_urdf, panda):
    chain = KinematicChain.from_urdf(panda_urdf.encode(), "panda_link0", "panda_grasptarget")
    assert chain.joint_names == panda.joint_names
    path = tmp_path / "panda.urdf"
    path.write_text(panda_urdf)
    chain = KinematicChain.from_urdf_file(path, "panda_link0", "panda_grasptarget")
    np.testing.assert_allclose(chain.forward_matrix(np.zeros(7)),
                               panda.forward_matrix(np.zeros(7)))


def test_unsupported_joints_in_the_chain():
    joints = [dict(name="free", type="floating", parent="world", child="body"),
              dict(name="j1", type="revolute", parent="body", child="tip", axis=(0, 0, 1))]
    with pytest.raises(URDFError, match="joint 'free'.*is floating; a chain's joints must be "
                                        "one of revolute, continuous, prismatic, fixed"):
        KinematicChain.from_urdf(urdf_text(joints), "world", "tip")
    assert KinematicChain.from_urdf(urdf_text(joints), "body", "tip").n_joints == 1
    mimic = ("<robot name='r'><link name='a'/><link name='b'/><link name='c'/>"
             "<joint name='j1' type='continuous'><parent link='a'/><child link='b'/></joint>"
             "<joint name='j2' type='continuous'><parent link='b'/><child link='c'/>"
             "<mimic joint='j1' multiplier='-1'/></joint></robot>")
    assert parse_urdf(mimic).joints["j2"].mimic == ("j1", -1.0, 0.0)
    with pytest.raises(URDFError, match="'j2'.*mimics 'j1'"):
        KinematicChain.from_urdf(mimic, "a", "c")


def test_urdf_defaults():
    """Origin identity, axis 1 0 0, continuous limits infinite (URDF specification)."""
    tree = parse_urdf("<robot name='r'><link name='a'/><link name='b'/>"
                      "<joint name='j' type='continuous'><parent link='a'/><child link='b'/>"
                      "</joint></robot>")
    j = tree.joints["j"]
    np.testing.assert_array_equal(j.origin, np.eye(4))
    np.testing.assert_array_equal(j.axis, [1, 0, 0])
    assert (j.lower, j.upper, j.velocity) == (-math.inf, math.inf, math.inf)
    assert tree.root == "a" and tree.leaves() == ["b"] and tree.ancestors("b") == ["b", "a"]


def test_rpy_is_fixed_axis_xyz():
    from scipy.spatial.transform import Rotation

    r, p, y = 0.3, -1.1, 2.0
    np.testing.assert_allclose(rpy_matrix(r, p, y),
                               Rotation.from_euler("xyz", [r, p, y]).as_matrix(), atol=1e-15)
