"""Rotation matrices, unit quaternions (x, y, z, w: ROS order) and rotation errors, batched.

Every function takes stacks: a leading shape ``(...)`` of any size (``()`` for one rotation).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["matrix_to_quaternion", "quaternion_to_matrix", "rotation_log", "quaternion_angle"]


def matrix_to_quaternion(R):
    """Unit quaternions (x, y, z, w) of rotation matrices, with ``w >= 0``.

    Shepperd's method: the largest of ``4w^2, 4x^2, 4y^2, 4z^2`` is the pivot, so no division by
    a small number whatever the rotation.

    Parameters
    ----------
    R : ndarray of shape (..., 3, 3)
        Rotation matrices.

    Returns
    -------
    ndarray of shape (..., 4)
        Quaternions (x, y, z, w), unit norm, ``w >= 0``.
    """
    R = np.asarray(R, float)
    if R.ndim == 2:
        return _matrix_to_quaternion_one(R)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # 4 * (w^2, x^2, y^2, z^2)
    t = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22,
                  1 - m00 - m11 + m22], axis=-1)
    d21, d02, d10 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], \
        R[..., 1, 0] - R[..., 0, 1]
    s01, s02, s12 = R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0], \
        R[..., 1, 2] + R[..., 2, 1]
    # candidate quaternions (x, y, z, w), each scaled by 4 * its pivot component
    cand = np.stack([
        np.stack([d21, d02, d10, t[..., 0]], axis=-1),
        np.stack([t[..., 1], s01, s02, d21], axis=-1),
        np.stack([s01, t[..., 2], s12, d02], axis=-1),
        np.stack([s02, s12, t[..., 3], d10], axis=-1),
    ], axis=-2)
    pivot = np.argmax(t, axis=-1)
    q = np.take_along_axis(cand, pivot[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0, -q, q)


def _matrix_to_quaternion_one(R):
    """:func:`matrix_to_quaternion` of one matrix, in floats (a tenth of the array version's
    time for a single rotation)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R.tolist()
    t = (1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22)
    k = t.index(max(t))
    if k == 0:
        q = (m21 - m12, m02 - m20, m10 - m01, t[0])
    elif k == 1:
        q = (t[1], m01 + m10, m02 + m20, m21 - m12)
    elif k == 2:
        q = (m01 + m10, t[2], m12 + m21, m02 - m20)
    else:
        q = (m02 + m20, m12 + m21, t[3], m10 - m01)
    scale = (1.0 if q[3] >= 0 else -1.0) / math.sqrt(sum(v * v for v in q))
    return np.array(q) * scale


def quaternion_to_matrix(q):
    """Rotation matrices of quaternions (x, y, z, w); the quaternions are normalised first.

    Parameters
    ----------
    q : ndarray of shape (..., 4)

    Returns
    -------
    ndarray of shape (..., 3, 3)
    """
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return np.stack([
        1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
        2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
        2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy),
    ], axis=-1).reshape(q.shape[:-1] + (3, 3))


def rotation_log(R):
    """Rotation vectors (axis * angle, angle in [0, pi]) of rotation matrices.

    Parameters
    ----------
    R : ndarray of shape (..., 3, 3)

    Returns
    -------
    ndarray of shape (..., 3)
        Rotation vectors, rad. Exact at every angle: near pi the axis comes from the symmetric
        part of ``R``.
    """
    R = np.asarray(R, float)
    if R.ndim == 2:
        return _rotation_log_one(R)
    v = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                        R[..., 1, 0] - R[..., 0, 1]], axis=-1)          # sin(angle) * axis
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)       # cos(angle)
    s = np.linalg.norm(v, axis=-1)
    angle = np.arctan2(s, c)
    small = s < 1e-9
    factor = np.where(small, 1.0, angle / np.where(small, 1.0, s))
    out = v * factor[..., None]
    near_pi = small & (c < 0)
    if np.any(near_pi):
        # angle = pi: R = 2 a a^T - I, so (R + I) / 2 = a a^T; take its largest column
        B = 0.5 * (R[near_pi] + np.eye(3))
        col = np.argmax(np.diagonal(B, axis1=-2, axis2=-1), axis=-1)
        a = np.take_along_axis(B, col[:, None, None], axis=-1)[..., 0]
        a = a / np.linalg.norm(a, axis=-1, keepdims=True)
        out[near_pi] = a * np.pi
    return out


def _rotation_log_one(R):
    """:func:`rotation_log` of one matrix, in floats."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R.tolist()
    vx, vy, vz = 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)
    c = 0.5 * (m00 + m11 + m22 - 1.0)
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    if s >= 1e-9:
        f = math.atan2(s, c) / s
        return np.array((vx * f, vy * f, vz * f))
    if c >= 0:
        return np.array((vx, vy, vz))
    return rotation_log(R[None])[0]


def quaternion_angle(q1, q2):
    """Rotation angle between two orientations given as quaternions (either sign), rad.

    Parameters
    ----------
    q1, q2 : ndarray of shape (..., 4)
        Quaternions (x, y, z, w), normalised first.

    Returns
    -------
    ndarray of shape (...)
        Angles in [0, pi], accurate near 0 (``2 atan2(|vec(q1^-1 q2)|, |w|)``).
    """
    q1 = np.asarray(q1, float)
    q2 = np.asarray(q2, float)
    q1 = q1 / np.linalg.norm(q1, axis=-1, keepdims=True)
    q2 = q2 / np.linalg.norm(q2, axis=-1, keepdims=True)
    v1, w1 = q1[..., :3], q1[..., 3]
    v2, w2 = q2[..., :3], q2[..., 3]
    # conj(q1) * q2
    w = w1 * w2 + np.sum(v1 * v2, axis=-1)
    v = w1[..., None] * v2 - w2[..., None] * v1 - np.cross(v1, v2)
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=-1), np.abs(w))
