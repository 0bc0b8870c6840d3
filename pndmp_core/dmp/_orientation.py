r"""The orientation DMP on unit quaternions: force extraction and rollout (docs/method.md, 1.8).

The formulation of Ude, Nemec, Petric and Morimoto (2014), in the normalised time
:math:`x = (t - t_0) / T` and with the phase :math:`s = \exp(-\alpha_s x)` of the position DMP
(one :class:`~pndmp_core.dmp.DMPSettings` for both, so orientation and position share the
phase, :math:`K`, :math:`D` and the time handling):

.. math:: \eta' = K\, 2 \log(g \otimes \bar q) - D\, \eta + s f(s), \qquad
          q' = \tfrac12\, \eta \otimes q,

with :math:`q` the orientation (a unit quaternion, ROS order x, y, z, w), :math:`g` the goal
orientation (the attractor), :math:`\eta = T \omega` the world-frame angular velocity in
radians per unit of normalised time and :math:`a = s f` the applied forcing (3 components, a
rotation vector's units: rad / normalised time^2). :math:`2 \log(g \otimes \bar q)`
(:func:`~pndmp_core.dmp.orientation_error`, the shorter way round) replaces :math:`g - y`.

The system is not linear, so the position DMP's exact first-order-hold recurrence does not
apply. :func:`orientation_rollout` integrates it on the unit sphere with the exponential map,
by default with a second-order Strang splitting (``"splitting"``); ``"euler"`` is the
semi-implicit Euler step of movement_primitives' ``CartesianDMP``, first order, kept as the
reference.

References
----------
A. Ude, B. Nemec, T. Petric, J. Morimoto, "Orientation in Cartesian space dynamic movement
primitives", IEEE ICRA 2014, pp. 2997-3004, doi:10.1109/ICRA.2014.6907291.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from scipy.signal import savgol_filter

from ..validation import check_array, check_option, check_scalar
from ._canonical import phase
from ._forcing import _UNIFORM_RTOL, _savgol_window, differentiate
from ._quaternion import (check_quaternions, make_sign_continuous, orientation_error,
                          quaternion_conjugate, quaternion_distance, quaternion_multiply)
from ._settings import DMPSettings

__all__ = ["EDGE_MODES", "ORIENTATION_INTEGRATORS", "OrientationForcingSamples",
           "OrientationRolloutResult", "angular_velocities", "extract_orientation_forcing",
           "orientation_rollout"]

# Normalised times within this of 1 count as x = 1 (the end of the nominal movement).
_END_ATOL = 1e-9
#: How the Savitzky-Golay derivatives treat the first and last samples (``edges``).
EDGE_MODES = ("mirror", "interp")


@dataclasses.dataclass(frozen=True)
class OrientationForcingSamples:
    """The orientation forcing term of one demonstration, sample by sample.

    Attributes
    ----------
    x : ndarray of shape (n_samples,)
        Normalised time, from 0 to 1.
    phase : ndarray of shape (n_samples,)
        :math:`s_m`.
    force : ndarray of shape (n_samples, 3)
        :math:`f_m`, rad / normalised time^2 divided by the phase (world frame).
    applied : ndarray of shape (n_samples, 3)
        :math:`s_m f_m`, rad / normalised time^2, what the transformation system receives.
    start, goal : ndarray of shape (4,)
        :math:`q_0` and :math:`g` used, unit quaternions in ROS order (x, y, z, w).
    duration : float
        :math:`T` in seconds.
    """

    x: np.ndarray
    phase: np.ndarray
    force: np.ndarray
    applied: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    duration: float


def angular_velocities(x, quaternions, settings, *, edges="mirror"):
    r"""World-frame angular velocity and acceleration of an orientation path, normalised time.

    The components of the sign-continuous quaternions are differentiated like positions
    (``settings.differentiator``, window and order; see
    :func:`~pndmp_core.dmp.differentiate`), except at the ends with ``edges="mirror"``, then
    :math:`\eta = 2\, \mathrm{vec}(q' \otimes \bar q)` and
    :math:`\eta' = 2\, \mathrm{vec}(q'' \otimes \bar q)` (exact for a unit-norm path, since
    :math:`q' \otimes \bar q'` is real; the vector part also discards any error of the
    estimates along :math:`q`).

    Parameters
    ----------
    x : ndarray of shape (n_samples,)
        Strictly increasing normalised times (uniform for ``"savgol"``).
    quaternions : ndarray of shape (n_samples, 4)
        Unit, sign-continuous quaternions in ROS order (x, y, z, w).
    settings : DMPSettings
    edges : {"mirror", "interp"}, default="mirror"
        Savitzky-Golay only: ``"mirror"`` reflects the path about its first and last samples
        (``savgol_filter(mode="mirror")``: a demonstration at rest there, as a DMP starts and
        settles); ``"interp"`` fits the end windows' polynomials, the positions' choice, whose
        second derivative at the last sample has 5 times the centre's noise gain
        (docs/decisions.md, "Orientation: a quaternion DMP on the positions' phase").

    Returns
    -------
    eta, eta_prime : ndarray of shape (n_samples, 3)
        :math:`\eta = T \omega` (rad per unit normalised time) and :math:`\eta'`
        (rad per unit normalised time^2).
    """
    if settings.differentiator == "savgol" and edges == "mirror":
        window, order = _savgol_window(x.shape[0], settings)
        delta = (x[-1] - x[0]) / (x.shape[0] - 1)
        d1, d2 = (savgol_filter(quaternions, window, order, deriv=k, delta=delta, axis=0,
                                mode="mirror") for k in (1, 2))
    else:
        d1, d2 = differentiate(x, quaternions, settings)
    conj = quaternion_conjugate(quaternions)
    eta = 2.0 * quaternion_multiply(d1, conj)[:, :3]
    return eta, 2.0 * quaternion_multiply(d2, conj)[:, :3]


def extract_orientation_forcing(times, quaternions, settings=None, *, start=None, goal=None,
                                edges="mirror"):
    r"""Orientation forcing term of a demonstration, :math:`f_m` and :math:`s_m f_m`.

    .. math:: s_m f_m = \eta'_m - K\, 2 \log(g \otimes \bar q_m) + D\, \eta_m

    in normalised time, the counterpart of :func:`~pndmp_core.dmp.extract_forcing` with
    :math:`2 \log(g \otimes \bar q)` for :math:`g - y` (see :func:`angular_velocities` for the
    derivatives). Orientation forces are never amplitude-scaled.

    Parameters
    ----------
    times : array-like of shape (n_samples,)
        Sample times in seconds, strictly increasing, n_samples >= 3; uniform with
        ``differentiator="savgol"``.
    quaternions : array-like of shape (n_samples, 4)
        Orientations at ``times``, unit quaternions in ROS order (x, y, z, w) (norms within
        1e-3 of 1; normalised, and made sign-continuous, before use).
    settings : DMPSettings, optional
        Default ``DMPSettings()``; the same settings as the positions' share the phase.
    start, goal : array-like of shape (4,), optional
        :math:`q_0` and :math:`g`, unit quaternions (x, y, z, w); default the first and last
        orientations.
    edges : {"mirror", "interp"}, default="mirror"
        End treatment of the Savitzky-Golay derivatives (see :func:`angular_velocities`).

    Returns
    -------
    OrientationForcingSamples

    Raises
    ------
    ValueError
        Fewer than 3 samples, a shape that is not (n_samples, 4), a number of quaternions that
        differs from the number of times, non-unit quaternions, non-increasing or (for
        ``"savgol"``) non-uniform times, NaN/inf, an unknown ``edges``.
    """
    settings = DMPSettings() if settings is None else settings
    if not isinstance(settings, DMPSettings):
        raise TypeError(f"settings must be a DMPSettings, got {type(settings).__name__}.")
    check_option(edges, "edges", EDGE_MODES)
    times = check_array(times, "times", ndim=1, min_rows=3)
    q = check_quaternions(quaternions, "quaternions")
    if q.shape[0] != times.shape[0]:
        raise ValueError(
            f"quaternions must have one row per time, got {q.shape[0]} quaternions for "
            f"{times.shape[0]} times.")
    steps = np.diff(times)
    if np.any(~(steps > 0)):
        raise ValueError(
            f"times must be strictly increasing, got a step of {float(steps.min())!r} at index "
            f"{int(np.argmin(steps))}.")
    if settings.differentiator == "savgol" and np.ptp(steps) > _UNIFORM_RTOL * steps.mean():
        raise ValueError(
            "times must be uniformly spaced for differentiator='savgol', got steps from "
            f"{float(steps.min())!r} to {float(steps.max())!r}; resample, or use "
            "differentiator='gradient'.")
    q = make_sign_continuous(q)
    start = q[0] if start is None else check_quaternions(start, "start", ndim=1)
    goal = q[-1] if goal is None else check_quaternions(goal, "goal", ndim=1)
    duration = float(times[-1] - times[0])
    x = (times - times[0]) / duration
    x[-1] = 1.0
    eta, eta_prime = angular_velocities(x, q, settings, edges=edges)
    applied = (eta_prime - settings.stiffness * orientation_error(goal, q)
               + settings.effective_damping * eta)
    s = phase(x, settings.alpha_s)
    return OrientationForcingSamples(x=x, phase=s, force=applied / s[:, None], applied=applied,
                                     start=np.array(start), goal=np.array(goal),
                                     duration=duration)


@dataclasses.dataclass(frozen=True)
class OrientationRolloutResult:
    """A reproduced orientation path, in real time units.

    Attributes
    ----------
    t : ndarray of shape (n_steps,)
        Times in seconds (the input grid).
    orientation : ndarray of shape (n_steps, 4)
        Unit, sign-continuous quaternions in ROS order (x, y, z, w); ``orientation[0]`` is the
        start as given (normalised).
    angular_velocity : ndarray of shape (n_steps, 3)
        World frame, rad/s (:math:`\\eta / T`).
    angular_acceleration : ndarray of shape (n_steps, 3)
        World frame, rad/s^2: the right-hand side of the transformation system at each sample,
        divided by ``T**2``.
    goal_error : float
        Angle in radians between the orientation at :math:`x = 1` and the goal.
    end_index : int
        Index of the sample at :math:`x = 1` (earlier than ``n_steps - 1`` when the grid runs
        past the duration).
    """

    t: np.ndarray
    orientation: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    goal_error: float
    end_index: int


def _error(g, q):
    """orientation_error(g, q) for one pair of float 4-tuples (x, y, z, w): a float 3-tuple."""
    gx, gy, gz, gw = g
    qx, qy, qz, qw = q
    # p = g (x) conj(q)
    px = qw * gx - gw * qx - (gy * qz - gz * qy)
    py = qw * gy - gw * qy - (gz * qx - gx * qz)
    pz = qw * gz - gw * qz - (gx * qy - gy * qx)
    pw = gw * qw + gx * qx + gy * qy + gz * qz
    if pw < 0.0:
        px, py, pz, pw = -px, -py, -pz, -pw
    norm = math.sqrt(px * px + py * py + pz * pz)
    if norm == 0.0:
        return 0.0, 0.0, 0.0
    k = 2.0 * math.atan2(norm, pw) / norm
    return k * px, k * py, k * pz


def _turn(r, q):
    """exp(r / 2) (x) q for a float rotation vector r and a float 4-tuple q, renormalised."""
    rx, ry, rz = r
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    k = math.sin(0.5 * angle) / angle if angle > 0.0 else 0.5
    ax, ay, az, aw = k * rx, k * ry, k * rz, math.cos(0.5 * angle)
    qx, qy, qz, qw = q
    x = aw * qx + qw * ax + ay * qz - az * qy
    y = aw * qy + qw * ay + az * qx - ax * qz
    z = aw * qz + qw * az + ax * qy - ay * qx
    w = aw * qw - ax * qx - ay * qy - az * qz
    n = 1.0 / math.sqrt(x * x + y * y + z * z + w * w)
    return x * n, y * n, z * n, w * n


def _splitting(q0, eta0, goal, a, h, stiffness, damping):
    """Strang splitting: half a velocity step, the rotation, half a velocity step.

    The velocity sub-flow (q frozen) :math:`\\eta' = -D \\eta + u`, :math:`u = K r(q) + a`,
    is solved exactly over h/2 with u held at the step's end point; the rotation sub-flow
    (eta frozen) is exactly :math:`q \\leftarrow \\exp(h \\eta / 2) \\otimes q`. Second order
    in h, one orientation error per step.
    """
    n = a.shape[0]
    c = np.exp(-0.5 * damping * h)
    b = ((1.0 - c) / damping).tolist()
    c = c.tolist()
    a = a.tolist()
    h = h.tolist()
    q = [None] * n
    eta = [None] * n
    q[0], eta[0] = q0, eta0
    r = _error(goal, q0)
    qk = q0
    ex, ey, ez = eta0
    for k in range(n - 1):
        ck, bk, hk = c[k], b[k], h[k]
        ak = a[k]
        ex = ck * ex + bk * (stiffness * r[0] + ak[0])
        ey = ck * ey + bk * (stiffness * r[1] + ak[1])
        ez = ck * ez + bk * (stiffness * r[2] + ak[2])
        qk = _turn((hk * ex, hk * ey, hk * ez), qk)
        r = _error(goal, qk)
        ak = a[k + 1]
        ex = ck * ex + bk * (stiffness * r[0] + ak[0])
        ey = ck * ey + bk * (stiffness * r[1] + ak[1])
        ez = ck * ez + bk * (stiffness * r[2] + ak[2])
        q[k + 1], eta[k + 1] = qk, (ex, ey, ez)
    return q, eta


def _euler(q0, eta0, goal, a, h, stiffness, damping):
    """Semi-implicit Euler on the sphere (movement_primitives' CartesianDMP step): first order.

    :math:`\\eta_{k+1} = \\eta_k + h (K r(q_k) - D \\eta_k + a_k)`,
    :math:`q_{k+1} = \\exp(h \\eta_{k+1} / 2) \\otimes q_k`.
    """
    n = a.shape[0]
    a = a.tolist()
    h = h.tolist()
    q = [None] * n
    eta = [None] * n
    q[0], eta[0] = q0, eta0
    qk = q0
    ex, ey, ez = eta0
    for k in range(n - 1):
        hk, ak = h[k], a[k]
        r = _error(goal, qk)
        ex += hk * (stiffness * r[0] - damping * ex + ak[0])
        ey += hk * (stiffness * r[1] - damping * ey + ak[1])
        ez += hk * (stiffness * r[2] - damping * ez + ak[2])
        qk = _turn((hk * ex, hk * ey, hk * ez), qk)
        q[k + 1], eta[k + 1] = qk, (ex, ey, ez)
    return q, eta


#: One-step schemes by name: ``name -> function(q0, eta0, goal, a, h, K, D) -> (q, eta)``.
ORIENTATION_INTEGRATORS = {"splitting": _splitting, "euler": _euler}


def orientation_rollout(start, goal, times, applied_forcing, settings=None, *,
                        method="splitting", duration=None, initial_velocity=None):
    r"""Integrate the orientation DMP on the unit sphere, from ``start`` towards ``goal``.

    Each step turns the orientation by the exponential map,
    :math:`q_{k+1} = \exp(h_k \eta / 2) \otimes q_k` (renormalised), so every sample is a unit
    quaternion and consecutive samples are on the same side (dot product
    :math:`\cos(h_k |\eta| / 2) > 0`). The goal pulls the shorter way round: the path ends at
    ``goal`` or at ``-goal`` (the same rotation), whichever it reaches continuously.

    Parameters
    ----------
    start, goal : array-like of shape (4,)
        :math:`q_0` and :math:`g`, unit quaternions in ROS order (x, y, z, w) (norm within
        1e-3 of 1, normalised).
    times : array-like of shape (n_steps,)
        Strictly increasing times in seconds, n_steps >= 2 (any steps: e.g. the grid of a
        position rollout, settling tail included).
    applied_forcing : array-like of shape (n_steps, 3)
        :math:`a_k = s_k f(s_k)` at each time, rad / normalised time^2 (world frame).
    settings : DMPSettings, optional
        ``stiffness`` and ``damping``; default ``DMPSettings()``.
    method : {"splitting", "euler"}, default="splitting"
        ``"splitting"``: Strang splitting, second order, the velocity half-steps exact for
        the damping. ``"euler"``: semi-implicit Euler, first order (movement_primitives).
    duration : float, optional
        :math:`T` in seconds, the time of :math:`x = 1`; default ``times[-1] - times[0]``.
        The grid may run past it (the forcing is then the caller's, e.g.
        :math:`a(1) e^{-\alpha_s (x - 1)}` as a settling position rollout continues it).
    initial_velocity : array-like of shape (3,), optional
        Angular velocity at ``times[0]``, world frame, rad/s; default 0 (at rest).

    Returns
    -------
    OrientationRolloutResult

    Raises
    ------
    ValueError
        Shapes that do not match, non-unit ``start`` or ``goal``, NaN/inf, non-increasing
        times, a ``duration`` beyond the grid, an unknown ``method``.

    Notes
    -----
    Times enter only through :math:`x = (t - t_0) / T`: scaling ``times`` and ``duration`` by
    c leaves the orientations unchanged and divides the angular velocity by c.
    """
    settings = DMPSettings() if settings is None else settings
    if not isinstance(settings, DMPSettings):
        raise TypeError(f"settings must be a DMPSettings, got {type(settings).__name__}.")
    if method not in ORIENTATION_INTEGRATORS:
        raise ValueError(
            f"method must be one of {', '.join(repr(k) for k in ORIENTATION_INTEGRATORS)}, "
            f"got {method!r}.")
    times = check_array(times, "times", ndim=1, min_rows=2)
    n_steps = times.shape[0]
    applied = check_array(applied_forcing, "applied_forcing", ndim=2)
    if applied.shape != (n_steps, 3):
        raise ValueError(
            f"applied_forcing must have shape ({n_steps}, 3), got {applied.shape}.")
    start = check_quaternions(start, "start", ndim=1)
    goal = check_quaternions(goal, "goal", ndim=1)
    steps = np.diff(times)
    if np.any(~(steps > 0)):
        raise ValueError(
            f"times must be strictly increasing, got a step of {float(steps.min())!r} at index "
            f"{int(np.argmin(steps))}.")
    span = float(times[-1] - times[0])
    if duration is None:
        duration = span
    else:
        check_scalar(duration, "duration", low=0.0, low_closed=False)
        duration = float(duration)
        if duration > span * (1.0 + _END_ATOL):
            raise ValueError(
                f"duration must be at most the span of times ({span!r} s), got {duration!r}.")
    eta0 = (0.0, 0.0, 0.0)
    if initial_velocity is not None:
        w0 = check_array(initial_velocity, "initial_velocity", ndim=1)
        if w0.shape != (3,):
            raise ValueError(f"initial_velocity must have shape (3,), got {w0.shape}.")
        eta0 = tuple((w0 * duration).tolist())

    x = (times - times[0]) / duration
    end_index = int(np.flatnonzero(x <= 1.0 + _END_ATOL)[-1])
    x[end_index] = 1.0
    K, D = settings.stiffness, settings.effective_damping
    q, eta = ORIENTATION_INTEGRATORS[method](tuple(start.tolist()), eta0, tuple(goal.tolist()),
                                             applied, np.diff(x), K, D)
    q = np.array(q)
    q[0] = start
    eta = np.array(eta)
    rhs = K * orientation_error(goal, q) - D * eta + applied
    return OrientationRolloutResult(
        t=times, orientation=q, angular_velocity=eta / duration,
        angular_acceleration=rhs / duration**2,
        goal_error=quaternion_distance(q[end_index], goal), end_index=end_index)
