"""Tests of pndmp_core.dmp._quaternion: algebra against closed forms and scipy's Rotation.

scipy.spatial.transform.Rotation is the independent reference: its ``as_quat()`` is in the
same (x, y, z, w) order, ``p * q`` composes like the Hamilton product ``p (x) q`` (q first),
``as_rotvec()`` and ``magnitude()`` give rotation vectors and angles in [0, pi].
"""
import re

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from pndmp_core.dmp import (check_quaternions, make_sign_continuous, mean_quaternion,
                            orientation_error, quaternion_conjugate, quaternion_distance,
                            quaternion_exp, quaternion_log, quaternion_multiply,
                            resample_quaternions)

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def assert_same_rotation(a, b, atol):
    """Quaternions equal up to their sign (q and -q are one rotation), row by row."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    gap = np.minimum(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))
    assert np.max(gap) <= atol, np.max(gap)


@pytest.fixture(scope="module")
def rotations():
    return Rotation.random(64, random_state=0), Rotation.random(64, random_state=1)


# --- the product, the conjugate ---------------------------------------------------------

def test_product_of_basis_quaternions_is_hamiltons():
    i, j, k = np.eye(4)[:3]
    assert_allclose(quaternion_multiply(i, j), k)
    assert_allclose(quaternion_multiply(j, i), -k)
    assert_allclose(quaternion_multiply(i, i), -IDENTITY)
    assert_allclose(quaternion_multiply(quaternion_multiply(i, j), k), -IDENTITY)   # ijk = -1


def test_product_composes_like_scipy(rotations):
    p, q = rotations
    assert_same_rotation(quaternion_multiply(p.as_quat(), q.as_quat()), (p * q).as_quat(),
                         atol=1e-14)


def test_conjugate_is_scipys_inverse_and_cancels(rotations):
    p, _ = rotations
    q = p.as_quat()
    assert_same_rotation(quaternion_conjugate(q), p.inv().as_quat(), atol=1e-15)
    assert_allclose(quaternion_multiply(q, quaternion_conjugate(q)),
                    np.tile(IDENTITY, (len(q), 1)), atol=1e-15)


def test_functions_leave_their_inputs_alone(rotations):
    q = rotations[0].as_quat()
    copy = q.copy()
    quaternion_conjugate(q)
    make_sign_continuous(-q)
    assert np.array_equal(q, copy)


# --- log and exp ------------------------------------------------------------------------

def test_exp_of_half_the_rotation_vector_is_scipys_quaternion(rotations):
    r = rotations[0].as_rotvec()                              # angles in [0, pi]
    assert_same_rotation(quaternion_exp(r / 2), rotations[0].as_quat(), atol=1e-15)


def test_exp_and_log_closed_forms():
    axis = np.array([2.0, -1.0, 2.0]) / 3.0
    angle = 1.2
    expected = np.append(np.sin(angle / 2) * axis, np.cos(angle / 2))
    assert_allclose(quaternion_exp(angle / 2 * axis), expected, rtol=0, atol=1e-16)
    assert_allclose(quaternion_log(expected), angle / 2 * axis, rtol=0, atol=1e-15)
    assert np.array_equal(quaternion_exp(np.zeros(3)), IDENTITY)
    assert np.array_equal(quaternion_log(IDENTITY), np.zeros(3))
    assert_allclose(quaternion_log(-IDENTITY), [np.pi, 0.0, 0.0])      # any axis would do


def test_log_keeps_the_sign_exp_inverts_it(rotations):
    """log(-q) has the half angle pi - |log q|: the quaternion's own log, no hemisphere."""
    q = rotations[0].as_quat()
    half = np.linalg.norm(quaternion_log(q), axis=1)
    assert_allclose(np.linalg.norm(quaternion_log(-q), axis=1), np.pi - half, atol=1e-14)
    assert_allclose(quaternion_exp(quaternion_log(-q)), -q, atol=1e-15)


def test_orientation_error_is_scipys_relative_rotation_vector(rotations):
    g, q = rotations
    r = orientation_error(g.as_quat(), q.as_quat())
    assert_allclose(r, (g * q.inv()).as_rotvec(), atol=1e-13)
    # the same for -q and -g: the shorter way round
    assert_allclose(orientation_error(-g.as_quat(), q.as_quat()), r, atol=1e-13)
    # exp(r / 2) (x) q is g
    assert_same_rotation(quaternion_multiply(quaternion_exp(r / 2), q.as_quat()), g.as_quat(),
                         atol=1e-14)


def test_distance_is_scipys_relative_angle_and_exact_near_zero(rotations):
    p, q = rotations
    assert_allclose(quaternion_distance(p.as_quat(), q.as_quat()), (p.inv() * q).magnitude(),
                    atol=1e-14)
    assert_allclose(quaternion_distance(p.as_quat(), -q.as_quat()), (p.inv() * q).magnitude(),
                    atol=1e-14)
    tiny = quaternion_multiply(quaternion_exp([0.0, 0.0, 0.5e-9]), p.as_quat()[0])
    assert_allclose(quaternion_distance(p.as_quat()[0], tiny), 1e-9, rtol=1e-6)
    assert isinstance(quaternion_distance(IDENTITY, IDENTITY), float)


# --- hypothesis properties --------------------------------------------------------------

unit_quaternions = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(4)]).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
axes = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3)]).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
angles = st.floats(1e-6, 3.1)            # radians, from a micro-rotation to nearly a half turn


@hsettings(max_examples=50)
@given(unit_quaternions)
def test_exp_of_log_is_the_quaternion(q):
    assert_allclose(quaternion_exp(quaternion_log(q)), q, atol=1e-15)


@hsettings(max_examples=50)
@given(axes, angles)
def test_log_of_exp_is_the_vector(axis, angle):
    v = 0.5 * angle * axis                                    # |v| < pi / 2 < pi
    assert_allclose(quaternion_log(quaternion_exp(v)), v, rtol=1e-12, atol=1e-16)


@hsettings(max_examples=50)
@given(unit_quaternions, axes, angles)
def test_error_recovers_the_turn_at_every_scale(q, axis, angle):
    """orientation_error(exp(r/2) (x) q, q) = r, and the distance is |r|, for |r| < pi."""
    r = angle * axis
    g = quaternion_multiply(quaternion_exp(r / 2), q)
    assert_allclose(orientation_error(g, q), r, rtol=1e-9, atol=1e-14)
    assert_allclose(quaternion_distance(q, g), angle, rtol=1e-9, atol=1e-14)
    assert_allclose(Rotation.from_quat(g).as_rotvec(),
                    (Rotation.from_rotvec(r) * Rotation.from_quat(q)).as_rotvec(), atol=1e-12)


@hsettings(max_examples=30)
@given(unit_quaternions, unit_quaternions, unit_quaternions)
def test_product_is_associative_and_keeps_unit_norm(p, q, r):
    left = quaternion_multiply(quaternion_multiply(p, q), r)
    right = quaternion_multiply(p, quaternion_multiply(q, r))
    assert_allclose(left, right, atol=1e-15)
    assert abs(np.linalg.norm(left) - 1.0) < 1e-15 * 8


# --- sign continuity, mean, resampling --------------------------------------------------

def test_sign_continuity_undoes_random_flips():
    t = np.linspace(0.0, 1.0, 100)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    q = quaternion_exp(0.5 * 3.0 * t[:, None] * axis)          # a 3 rad turn: w changes sign
    flips = np.where(np.random.default_rng(0).random(100) < 0.4, -1.0, 1.0)
    fixed = make_sign_continuous(q * flips[:, None])
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) > 0)
    assert_allclose(fixed, q * flips[0])
    assert fixed[0] @ q[0] * flips[0] > 0                     # the first sign is kept


def test_mean_is_scipys_mean_whatever_the_signs():
    rots = Rotation.from_rotvec(np.array([0.3, -0.2, 1.0]) + 0.1 * np.random.default_rng(0)
                                .normal(size=(20, 3)))
    q = rots.as_quat() * np.where(np.arange(20) % 3 == 0, -1.0, 1.0)[:, None]
    mean = mean_quaternion(q)
    assert_same_rotation(mean, rots.mean().as_quat(), atol=1e-12)
    assert mean @ q[0] >= 0.0
    assert_allclose(np.linalg.norm(mean), 1.0, atol=1e-15)


def test_resampling_a_uniform_turn_follows_it():
    axis = np.array([0.0, 0.6, 0.8])
    t = np.sort(np.concatenate([[0.0, 2.0], np.random.default_rng(1).uniform(0.0, 2.0, 60)]))
    q = quaternion_exp(0.5 * (t[:, None] * 0.8) * axis)      # 0.8 rad/s about one axis
    out = resample_quaternions(t, -q, 50)                     # signs flipped: still smooth
    expected = quaternion_exp(0.5 * np.linspace(0.0, 2.0, 50)[:, None] * 0.8 * axis)
    assert np.max(quaternion_distance(out, expected)) < 1e-5
    assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-15)
    uniform = np.linspace(0.0, 2.0, 50)
    assert np.array_equal(resample_quaternions(uniform, expected, 50), expected)


# --- checks -----------------------------------------------------------------------------

def test_check_normalises_nearly_unit_quaternions():
    q = check_quaternions([[0.0, 0.0, 0.0, 1.0005], [0.6, 0.0, 0.0, 0.8]], "orientations")
    assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)


@pytest.mark.parametrize("value, ndim, msg", [
    (np.zeros((5, 3)), 2,
     "orientations must have shape (n_samples, 4) (quaternions x, y, z, w), got (5, 3)."),
    ([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.2]], 2,
     "orientations must hold unit quaternions (x, y, z, w), got norm 1.2 at row 1; normalise "
     "them (norms within 0.001 of 1 are accepted)."),
    ([[0.0, 0.0, 0.0, np.nan]], 2, "orientations must contain only finite values, got 1 NaN"),
    ([0.0, 0.0, 0.0, 2.0], 1, "orientations must be a unit quaternion (x, y, z, w), got norm "
     "2.0."),
    ([0.0, 0.0, 1.0], 1, "orientations must have shape (4,) (quaternions x, y, z, w), got (3,)."),
    ([0.0, 0.0, 0.0, 1.0], 2, "orientations must be a 2-D array, got shape (4,)."),
])
def test_check_errors(value, ndim, msg):
    with pytest.raises(ValueError, match=re.escape(msg)):
        check_quaternions(value, "orientations", ndim=ndim)
