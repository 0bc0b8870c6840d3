"""Forward kinematics and the Jacobian, against PyBullet (pinocchio: bench/kinematics.py) and
against finite differences; quaternions unit; stacks equal to one-by-one."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from kin_helpers import REST, PyBulletReference, mixed_joints, urdf_text
from scipy.spatial.transform import Rotation

from pndmp_kinematics import (KinematicChain, matrix_to_quaternion, quaternion_angle,
                              quaternion_to_matrix)
from pndmp_kinematics._rotations import rotation_log

N_CONFIGS = 48          # the benchmark (bench/kinematics.py) checks 1000


def _check_against(ref, chain, Q, base=None):
    pos, quat = chain.forward(Q)
    for k, q in enumerate(Q):
        p_ref, o_ref = ref.pose(chain.joint_names, q, chain.tip_link, base)
        assert np.linalg.norm(pos[k] - p_ref) < 1e-6
        assert quaternion_angle(quat[k], o_ref) < 1e-5


def test_panda_matches_pybullet(panda, pybullet_panda):
    Q = panda.random_configurations(N_CONFIGS, random_state=0)
    _check_against(pybullet_panda, panda, np.vstack([Q, REST]))


def test_panda_at_the_home_pose(panda):
    """The sim bridge's REST_POSE puts the grasp target at (0.3, 0, 0.45), hand down."""
    pos, quat = panda.forward(REST)
    np.testing.assert_allclose(pos, [0.3, 0.0, 0.45], atol=1e-5)
    assert quaternion_angle(quat, Rotation.from_euler("xyz", [np.pi, 0, 0]).as_quat()) < 1e-5


@pytest.mark.parametrize("base,tip", [("panda_link3", "panda_hand"),
                                      ("panda_link0", "panda_link7"),
                                      ("panda_hand", "panda_leftfinger"),
                                      ("panda_link5", "panda_grasptarget")])
def test_other_panda_frames_match_pybullet(panda_urdf, pybullet_panda, base, tip):
    chain = KinematicChain.from_urdf(panda_urdf, base, tip)
    Q = chain.random_configurations(12, random_state=1)
    _check_against(pybullet_panda, chain, Q, base=base)


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """The made-up chain (every joint kind, skewed axes) and PyBullet on the same file."""
    pytest.importorskip("pybullet")
    text = urdf_text(mixed_joints())
    path = tmp_path_factory.mktemp("urdf") / "mixed.urdf"
    path.write_text(text)
    ref = PyBulletReference(str(path))
    yield KinematicChain.from_urdf(text, "base", "tool"), ref
    ref.close()


def test_mixed_chain_matches_pybullet(mixed):
    chain, ref = mixed
    assert chain.joint_types == ("revolute", "revolute", "prismatic", "continuous",
                                 "revolute", "revolute")
    Q = chain.random_configurations(N_CONFIGS, random_state=2)
    Q[:, 3] = np.random.default_rng(3).uniform(-6, 6, N_CONFIGS)   # continuous: any angle
    _check_against(ref, chain, Q)


def test_mixed_chain_from_a_middle_link(mixed):
    chain, ref = mixed
    sub = KinematicChain.from_urdf(urdf_text(mixed_joints()), "l2", "tool")
    assert sub.joint_names == ("j3", "j4", "j5", "j6")
    _check_against(ref, sub, sub.random_configurations(12, random_state=4), base="l2")


def _fd_jacobian(chain, q, h=1e-6):
    J = np.empty((6, chain.n_joints))
    for i in range(chain.n_joints):
        dq = np.zeros(chain.n_joints)
        dq[i] = h
        Tp, Tm = chain.forward_matrix(q + dq), chain.forward_matrix(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = rotation_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
    return J


def test_jacobian_is_the_derivative(panda, mixed):
    for chain in (panda, mixed[0]):
        for q in chain.random_configurations(6, random_state=6, margin=1e-3):
            np.testing.assert_allclose(chain.jacobian(q), _fd_jacobian(chain, q), atol=1e-8)


def test_stacks_equal_one_by_one(panda):
    Q = panda.random_configurations(20, random_state=7)
    pos, quat = panda.forward(Q)
    J = panda.jacobian(Q)
    T = panda.forward_matrix(Q)
    assert pos.shape == (20, 3) and quat.shape == (20, 4) and J.shape == (20, 6, 7)
    for k, q in enumerate(Q):
        p1, o1 = panda.forward(q)
        np.testing.assert_allclose(p1, pos[k], atol=1e-15)
        np.testing.assert_allclose(o1, quat[k], atol=1e-15)
        np.testing.assert_allclose(panda.jacobian(q), J[k], atol=1e-15)
        np.testing.assert_allclose(panda.forward_matrix(q), T[k], atol=1e-15)


def test_quaternions_are_unit_and_ros_ordered(panda):
    Q = panda.random_configurations(200, random_state=8)
    _, quat = panda.forward(Q)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-14)
    assert np.all(quat[:, 3] >= 0)
    R = panda.forward_matrix(Q)[:, :3, :3]
    np.testing.assert_allclose(Rotation.from_quat(quat).as_matrix(), R, atol=1e-12)


@pytest.mark.parametrize("q,match", [
    (np.zeros(6), r"q must have shape \(7,\) or \(n, 7\).*panda_joint1.*got shape \(6,\)"),
    (np.zeros((2, 3, 7)), r"got shape \(2, 3, 7\)"),
    (np.full(7, np.nan), "finite"),
])
def test_bad_joint_vectors(panda, q, match):
    with pytest.raises(ValueError, match=match):
        panda.forward(q)


def test_limits_helpers(panda):
    assert panda.within_limits(REST)
    assert not panda.within_limits(np.zeros(7) + [0, 0, 0, 0.1, 0, 0, 0])
    assert panda.within_limits(np.zeros(7) + [0, 0, 0, 0.1, 0, 0, 0], tol=0.2)
    np.testing.assert_array_equal(panda.within_limits(np.vstack([REST, REST])), [True, True])
    np.testing.assert_allclose(panda.clip(np.full(7, 10.0)), panda.upper)
    Q = panda.random_configurations(500, random_state=0, margin=0.01)
    assert np.all(Q >= panda.lower + 0.01) and np.all(Q <= panda.upper - 0.01)


# --- the rotation helpers against scipy ---------------------------------------------------

def test_rotation_helpers_match_scipy():
    rots = Rotation.random(300, random_state=0)
    R = rots.as_matrix()
    q = matrix_to_quaternion(R)
    ref = rots.as_quat()
    ref = np.where(ref[:, 3:] < 0, -ref, ref)
    np.testing.assert_allclose(q, ref, atol=1e-12)
    np.testing.assert_allclose(np.array([matrix_to_quaternion(r) for r in R]), q, atol=1e-15)
    np.testing.assert_allclose(quaternion_to_matrix(ref), R, atol=1e-12)
    np.testing.assert_allclose(rotation_log(R), rots.as_rotvec(), atol=1e-10)
    np.testing.assert_allclose(np.array([rotation_log(r) for r in R]), rots.as_rotvec(),
                               atol=1e-10)


@pytest.mark.parametrize("axis", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [-1, 2, 0.5]])
def test_rotation_log_at_and_near_a_half_turn(axis):
    a = np.array(axis, float) / np.linalg.norm(axis)
    for angle in (np.pi, np.pi - 1e-7, np.pi - 1e-3, 1e-9, 0.0):
        R = Rotation.from_rotvec(a * angle).as_matrix()
        v = rotation_log(R)
        assert abs(np.linalg.norm(v) - angle) < 1e-6
        np.testing.assert_allclose(Rotation.from_rotvec(v).as_matrix(), R, atol=1e-6)
        np.testing.assert_allclose(rotation_log(R[None])[0], v, atol=1e-9)


# --- properties on random configurations ---------------------------------------------------

def _configurations(chain, n=None):
    lo, hi = chain.lower, chain.upper
    elements = st.floats(0.0, 1.0, allow_nan=False)
    shape = chain.n_joints if n is None else (n, chain.n_joints)
    return arrays(float, shape, elements=elements).map(lambda u: lo + u * (hi - lo))


@pytest.fixture(scope="module")
def panda_m(panda_urdf):
    return KinematicChain.from_urdf(panda_urdf, "panda_link0", "panda_grasptarget")


@settings(max_examples=40)
@given(data=st.data())
def test_property_unit_quaternion_and_stack(panda_m, data):
    Q = data.draw(_configurations(panda_m, 3))
    pos, quat = panda_m.forward(Q)
    assert np.all(np.abs(np.linalg.norm(quat, axis=1) - 1) < 1e-12)
    for k in range(3):
        p1, o1 = panda_m.forward(Q[k])
        assert np.allclose(p1, pos[k], atol=1e-14) and np.allclose(o1, quat[k], atol=1e-14)


@settings(max_examples=30)
@given(data=st.data())
def test_property_jacobian_is_the_derivative(panda_m, data):
    q = data.draw(_configurations(panda_m))
    q = np.clip(q, panda_m.lower + 1e-5, panda_m.upper - 1e-5)
    np.testing.assert_allclose(panda_m.jacobian(q), _fd_jacobian(panda_m, q), atol=1e-7)


@settings(max_examples=30)
@given(data=st.data())
def test_property_chains_compose(panda_urdf, panda_m, data):
    """link0 -> tip = (link0 -> link4) (link4 -> tip): frames chain like transforms."""
    q = data.draw(_configurations(panda_m))
    lower = KinematicChain.from_urdf(panda_urdf, "panda_link0", "panda_link4")
    upper = KinematicChain.from_urdf(panda_urdf, "panda_link4", "panda_grasptarget")
    T = lower.forward_matrix(q[:4]) @ upper.forward_matrix(q[4:])
    np.testing.assert_allclose(T, panda_m.forward_matrix(q), atol=1e-13)


def test_a_longer_axis_is_normalised():
    """URDF axes are unit vectors; a longer one means the same direction (as in pinocchio)."""
    unit = mixed_joints()
    long = mixed_joints()
    for j in long:
        if "axis" in j:
            j["axis"] = tuple(3.0 * np.array(j["axis"]))
    a = KinematicChain.from_urdf(urdf_text(unit), "base", "tool")
    b = KinematicChain.from_urdf(urdf_text(long), "base", "tool")
    Q = a.random_configurations(10, random_state=9)
    np.testing.assert_allclose(b.forward_matrix(Q), a.forward_matrix(Q), atol=1e-14)
    assert all(abs(np.linalg.norm(j.axis) - 1) < 1e-15 for j in b.joints if j.movable)
