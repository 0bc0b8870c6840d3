r"""Unit quaternions in ROS order (x, y, z, w): algebra, log/exp maps, checks (method 1.8).

Every function takes stacks: a leading shape ``(...)`` of any size (``()`` for one
quaternion) and a last axis of 4 components ``(x, y, z, w)``, the order of
``geometry_msgs/Quaternion`` (scipy's ``Rotation.as_quat()`` order too; pytransform3d and
movement_primitives use ``(w, x, y, z)``).

Conventions, those of Ude, Nemec, Petric and Morimoto (2014):

- the Hamilton product :math:`p \otimes q`; :math:`\bar q` the conjugate;
- :math:`\exp(v) = (\sin\|v\|\, v / \|v\|, \cos\|v\|)` for :math:`v \in \mathbb R^3` and its
  inverse :math:`\log q`, with :math:`\|\log q\| \in [0, \pi]` (half the rotation angle);
- :math:`2 \log(g \otimes \bar q)` is the rotation vector (axis times angle, radians, world
  frame) that turns :math:`q` into :math:`g`; :func:`orientation_error` takes the shorter of
  the two quaternions of that rotation, so its angle is in :math:`[0, \pi]`;
- a quaternion's angular velocity :math:`\omega` (world frame) satisfies
  :math:`\dot q = \tfrac12\, \omega \otimes q`.

References
----------
A. Ude, B. Nemec, T. Petric, J. Morimoto, "Orientation in Cartesian space dynamic movement
primitives", IEEE ICRA 2014, pp. 2997-3004, doi:10.1109/ICRA.2014.6907291.
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from ..validation import check_array

__all__ = ["UNIT_ATOL", "check_quaternions", "make_sign_continuous", "mean_quaternion",
           "orientation_error", "quaternion_conjugate", "quaternion_distance", "quaternion_exp",
           "quaternion_log", "quaternion_multiply", "resample_quaternions"]

#: Largest accepted deviation of a quaternion's norm from 1 (inputs are then normalised).
UNIT_ATOL = 1e-3


def quaternion_multiply(p, q):
    r"""Hamilton product :math:`p \otimes q` of quaternions (x, y, z, w).

    Parameters
    ----------
    p, q : array-like of shape (..., 4)
        Quaternions in ROS order (x, y, z, w); the leading shapes broadcast.

    Returns
    -------
    ndarray of shape (..., 4)
        :math:`(p_w q_v + q_w p_v + p_v \times q_v,\; p_w q_w - p_v \cdot q_v)`, order
        (x, y, z, w). As rotations: first :math:`q`, then :math:`p`.
    """
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pv, pw = p[..., :3], p[..., 3:]
    qv, qw = q[..., :3], q[..., 3:]
    vector = pw * qv + qw * pv + np.cross(pv, qv)
    scalar = pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)
    return np.concatenate([vector, scalar], axis=-1)


def quaternion_conjugate(q):
    r"""Conjugate :math:`\bar q = (-x, -y, -z, w)` (the inverse of a unit quaternion).

    Parameters
    ----------
    q : array-like of shape (..., 4)
        Quaternions in ROS order (x, y, z, w).

    Returns
    -------
    ndarray of shape (..., 4)
    """
    q = np.array(q, dtype=float)
    q[..., :3] *= -1.0
    return q


def quaternion_log(q):
    r"""Logarithmic map of unit quaternions (x, y, z, w): :math:`v` with :math:`\exp(v) = q`.

    :math:`\log q = \operatorname{atan2}(\|q_v\|, q_w)\, q_v / \|q_v\|`, so
    :math:`\|\log q\| \in [0, \pi]` is half the rotation angle; :math:`q` and :math:`-q` (the
    same rotation) have different logarithms. ``(0, 0, 0, -1)``, where the direction is
    undefined, maps to ``(pi, 0, 0)``.

    Parameters
    ----------
    q : array-like of shape (..., 4)
        Unit quaternions in ROS order (x, y, z, w) (not checked; see
        :func:`check_quaternions`).

    Returns
    -------
    v : ndarray of shape (..., 3)
        In radians (half-angle times unit axis).
    """
    q = np.asarray(q, dtype=float)
    qv, qw = q[..., :3], q[..., 3]
    norm = np.linalg.norm(qv, axis=-1)
    half = np.arctan2(norm, qw)
    zero = norm == 0.0
    factor = np.where(zero, 0.0, half / np.where(zero, 1.0, norm))
    v = qv * factor[..., None]
    undefined = zero & (qw < 0.0)
    if np.any(undefined):
        v[undefined] = (np.pi, 0.0, 0.0)
    return v


def quaternion_exp(v):
    r"""Exponential map :math:`\exp(v) = (\sin\|v\|\, v / \|v\|,\ \cos\|v\|)`, order (x, y, z, w).

    Parameters
    ----------
    v : array-like of shape (..., 3)
        In radians: half the rotation angle times the unit axis (so
        ``quaternion_exp(r / 2)`` is the rotation of rotation vector ``r``).

    Returns
    -------
    ndarray of shape (..., 4)
        Unit quaternions in ROS order (x, y, z, w); ``exp(0) = (0, 0, 0, 1)``.
    """
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.concatenate([v * np.sinc(norm / np.pi), np.cos(norm)], axis=-1)


def orientation_error(goal, q):
    r"""Rotation vector :math:`2 \log(g \otimes \bar q)` that turns ``q`` into ``goal``.

    Of the two quaternions of the rotation :math:`g \otimes \bar q` the one with
    :math:`w \ge 0` is taken, so the angle (the norm) is in :math:`[0, \pi]`: the shorter way
    round, the same for ``q`` and ``-q``. This is the attractor term of the orientation DMP,
    the counterpart of :math:`g - y` for positions.

    Parameters
    ----------
    goal : array-like of shape (..., 4)
        Unit quaternions (x, y, z, w), broadcast against ``q``.
    q : array-like of shape (..., 4)
        Unit quaternions in ROS order (x, y, z, w).

    Returns
    -------
    r : ndarray of shape (..., 3)
        Rotation vector in radians, world frame: ``goal = exp(r / 2) (x) q`` up to sign.
    """
    p = quaternion_multiply(goal, quaternion_conjugate(q))
    p = np.where(p[..., 3:] < 0.0, -p, p)
    return 2.0 * quaternion_log(p)


def quaternion_distance(p, q):
    r"""Angle of the rotation between two orientations, in radians, in :math:`[0, \pi]`.

    :math:`2 \operatorname{atan2}(\|v\|, |w|)` of :math:`\bar p \otimes q = (v, w)`: the same
    for ``p`` and ``-p``, and accurate near 0 (unlike :math:`2 \arccos |p \cdot q|`).

    Parameters
    ----------
    p, q : array-like of shape (..., 4)
        Unit quaternions in ROS order (x, y, z, w); the leading shapes broadcast.

    Returns
    -------
    float or ndarray of shape (...)
        Radians.
    """
    d = quaternion_multiply(quaternion_conjugate(p), q)
    angle = 2.0 * np.arctan2(np.linalg.norm(d[..., :3], axis=-1), np.abs(d[..., 3]))
    return float(angle) if angle.ndim == 0 else angle


def make_sign_continuous(q):
    r"""Flip signs so that consecutive quaternions have a positive dot product.

    :math:`q` and :math:`-q` are the same rotation; a sampled path is smooth in
    :math:`\mathbb R^4` only when each sample is on the side of its predecessor. The first
    quaternion keeps its sign. Does not modify ``q``.

    Parameters
    ----------
    q : array-like of shape (n_samples, 4)
        Quaternions in ROS order (x, y, z, w).

    Returns
    -------
    ndarray of shape (n_samples, 4)
        ``q`` with some rows negated, ``sum(q[m] * q[m - 1]) >= 0`` for every m.
    """
    q = np.asarray(q, dtype=float)
    dots = np.sum(q[1:] * q[:-1], axis=1)
    signs = np.concatenate([[1.0], np.cumprod(np.where(dots < 0.0, -1.0, 1.0))])
    return q * signs[:, None]


def mean_quaternion(q):
    r"""Average orientation of a set of quaternions, insensitive to their signs.

    The unit eigenvector of the largest eigenvalue of :math:`\sum_i q_i q_i^T` (Markley et
    al., "Averaging quaternions", J. Guidance, Control and Dynamics 30(4), 2007), the
    orientation that minimises the summed squared chordal distances; its sign is that of
    the first quaternion (non-negative dot product with ``q[0]``).

    Parameters
    ----------
    q : array-like of shape (n_samples, 4)
        Unit quaternions in ROS order (x, y, z, w).

    Returns
    -------
    ndarray of shape (4,)
        Unit quaternion (x, y, z, w).
    """
    q = np.asarray(q, dtype=float)
    _, vectors = np.linalg.eigh(q.T @ q)
    mean = vectors[:, -1]
    return -mean if mean @ q[0] < 0.0 else mean


def resample_quaternions(times, q, n_points):
    """Resample an orientation path to ``n_points`` uniform times from 0 to ``times[-1]``.

    The same grid and the same interpolation as the positions of a demonstration: an
    interpolating cubic spline (``scipy.interpolate.make_interp_spline``) through the
    sign-continuous components, normalised afterwards; no interpolation when the times are
    already that grid.

    Parameters
    ----------
    times : ndarray of shape (n_samples,)
        Seconds from 0, strictly increasing.
    q : ndarray of shape (n_samples, 4)
        Unit quaternions in ROS order (x, y, z, w).
    n_points : int
        Samples of the result, >= 2.

    Returns
    -------
    ndarray of shape (n_points, 4)
        Unit, sign-continuous quaternions (x, y, z, w) at ``linspace(0, times[-1], n_points)``.
    """
    q = make_sign_continuous(q)
    uniform = np.linspace(0.0, times[-1], n_points)
    if len(times) == n_points and np.allclose(np.diff(times), times[-1] / (n_points - 1)):
        return q
    k = min(3, len(times) - 1)
    out = make_interp_spline(times, q, k=k, axis=0)(uniform)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def check_quaternions(q, name, *, ndim=2, atol=UNIT_ATOL):
    """Validate quaternions in ROS order (x, y, z, w) and return them normalised.

    Parameters
    ----------
    q : array-like of shape (n_samples, 4), or (4,) with ``ndim=1``
        Quaternions in ROS order (x, y, z, w).
    name : str
        Used in error messages.
    ndim : {1, 2}, default=2
    atol : float, default=UNIT_ATOL
        Largest accepted ``| |q| - 1 |``.

    Returns
    -------
    ndarray of the same shape
        Float copy, each quaternion divided by its norm.

    Raises
    ------
    ValueError
        Wrong shape, NaN/inf, or a norm farther than ``atol`` from 1, e.g.
        ``"goal must be a unit quaternion (x, y, z, w), got norm 2.0."``.
    """
    q = check_array(q, name, ndim=ndim)
    if q.shape[-1] != 4:
        shape = "(4,)" if ndim == 1 else "(n_samples, 4)"
        raise ValueError(
            f"{name} must have shape {shape} (quaternions x, y, z, w), got {q.shape}.")
    norm = np.linalg.norm(q, axis=-1)
    bad = np.abs(norm - 1.0) > atol
    if np.any(bad):
        if ndim == 1:
            raise ValueError(
                f"{name} must be a unit quaternion (x, y, z, w), got norm {float(norm)!r}.")
        i = int(np.argmax(bad))
        raise ValueError(
            f"{name} must hold unit quaternions (x, y, z, w), got norm {float(norm[i])!r} at "
            f"row {i}; normalise them (norms within {atol} of 1 are accepted).")
    return q / norm[..., None]
