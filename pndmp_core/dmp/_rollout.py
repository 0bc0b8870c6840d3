r"""Reproduction: integrate the transformation system for a given applied forcing (method 1.6).

.. math:: y'' = K (g - y) - D y' + a(x), \qquad y(0) = y_0, \; y'(0) = 0
          \text{ (or a given initial velocity)},

in normalised time :math:`x = (t - t_0) / T`, with :math:`a = s f` the applied forcing sampled
on the grid. Outputs are in real time units.
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from ..validation import check_array, check_scalar, check_shape
from ._integrators import _check_method, _discretise_cached, integrate, propagate
from ._settings import DMPSettings

__all__ = ["RolloutResult", "rollout"]

logger = logging.getLogger(__name__)

#: Default settle tolerance, as a fraction of the trajectory's extent.
SETTLE_RTOL = 1e-3
# Settling extends the rollout by chunks of one duration T, at most this many.
_MAX_SETTLE_CHUNKS = 10


@dataclasses.dataclass(frozen=True)
class RolloutResult:
    """A reproduced trajectory, in real time units.

    Attributes
    ----------
    t : ndarray of shape (n_steps,)
        Times in seconds (the input grid; longer when settling extended it past ``T``).
    position : ndarray of shape (n_steps, n_dims)
    velocity : ndarray of shape (n_steps, n_dims)
        Per second: the normalised derivative divided by ``T``.
    acceleration : ndarray of shape (n_steps, n_dims)
        Per second^2: the right-hand side of the transformation system at each sample
        (the state and the applied-forcing sample there) divided by ``T**2``.
    goal_error : ndarray of shape (n_dims,)
        :math:`y(x=1) - g`, position units: not 0 because :math:`s_{end} f \\neq 0`.
    end_index : int
        Index of the sample at :math:`x = 1` (``n_steps - 1`` unless settling extended).
    settled : bool or None
        ``None`` without settling; otherwise whether the tolerance was met.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    goal_error: np.ndarray
    end_index: int
    settled: bool | None


def _settle_metric(z, a, stiffness):
    """Per-sample bound on the remaining excursion: max_d |e| + |y'|/sqrt(K) + |a|/K."""
    return np.max(np.abs(z[:, 0]) + np.abs(z[:, 1]) / math.sqrt(stiffness)
                  + np.abs(a) / stiffness, axis=1)


def rollout(start, goal, times, applied_forcing, settings=None, *, method="foh", settle=False,
            initial_velocity=None):
    r"""Integrate the DMP transformation system on a time grid.

    The applied forcing is used as given: with amplitude scaling the caller multiplies it by
    :func:`~pndmp_core.dmp.amplitude_factors` of the new start and goal first.

    Parameters
    ----------
    start, goal : array-like of shape (n_dims,)
        :math:`y_0` and :math:`g`, position units.
    times : array-like of shape (n_steps,)
        Strictly increasing times in seconds, n_steps >= 2, e.g. from
        :func:`~pndmp_core.dmp.time_grid`; :math:`T = t_{-1} - t_0`. Runs of equal steps share
        one cached discretisation (a shortened last step gets its own).
    applied_forcing : array-like of shape (n_steps, n_dims)
        :math:`a_k = s_k f(s_k)` at each time, units of :math:`K \times` position.
    settings : DMPSettings, optional
        ``stiffness`` and ``damping`` (and ``alpha_s`` for settling). Default ``DMPSettings()``.
    method : {"foh", "zoh", "euler"}, default="foh"
        See :mod:`pndmp_core.dmp._integrators`: ``"foh"`` is exact for the input linear
        between samples (second order for a smooth input), ``"euler"`` (semi-implicit) and
        ``"zoh"`` are first order.
    settle : bool or float, default=False
        ``False``: stop at :math:`x = 1`. Otherwise integrate past :math:`x = 1` with the step of
        the first interval, continuing the forcing as if :math:`f` stayed at its last value
        while the phase keeps decaying, :math:`a(x) = a_{-1} \exp(-\alpha_s (x - 1))`, until
        :math:`|e| + |y'| / \sqrt{K} + |a| / K` (normalised units) is below the tolerance in
        every dimension, and return the extended trajectory (``t`` goes past ``T``; the
        original end is ``end_index``). The tolerance is ``settle`` in position units when a
        float, or ``1e-3`` times the extent (the largest per-dimension range of the positions
        up to :math:`x = 1`, start and goal included) when ``True``. At most 10 extra durations
        are added; if still not settled a warning is logged and ``settled`` is False. The
        continuation keeps the input continuous (no acceleration jump) and is what the
        canonical system implies, but it decays at :math:`\alpha_s` (4.6 by default), slower
        than the system (:math:`\sqrt{K}` = 10), so the path can drift by up to
        :math:`|a_{-1}| / K` after :math:`x = 1` before returning (goal errors with and
        without settling: docs/decisions.md, "Settling past x = 1").
    initial_velocity : array-like of shape (n_dims,), optional
        :math:`\dot y(t_0)` in position units per second; default 0 (a DMP starts at rest).
        A demonstration that is already moving at its first sample is reproduced from rest
        with an error that peaks near :math:`x = 1/\sqrt{K}` (docs/decisions.md, "Settling
        past x = 1").

    Returns
    -------
    RolloutResult

    Raises
    ------
    ValueError
        Shapes that do not match, NaN/inf, non-increasing times, fewer than 2 times, unknown
        ``method``.
    """
    settings = DMPSettings() if settings is None else settings
    if not isinstance(settings, DMPSettings):
        raise TypeError(f"settings must be a DMPSettings, got {type(settings).__name__}.")
    _check_method(method)
    times = check_array(times, "times", ndim=1, min_rows=2)
    n_steps = times.shape[0]
    applied = check_array(applied_forcing, "applied_forcing", ndim=2)
    n_dims = applied.shape[1]
    check_shape(applied, (n_steps, n_dims), "applied_forcing")
    start = check_shape(check_array(start, "start", ndim=1), (n_dims,), "start")
    goal = check_shape(check_array(goal, "goal", ndim=1), (n_dims,), "goal")
    steps = np.diff(times)
    if np.any(~(steps > 0)):
        raise ValueError(
            f"times must be strictly increasing, got a step of {float(steps.min())!r} at index "
            f"{int(np.argmin(steps))}."
        )
    if initial_velocity is not None:
        initial_velocity = check_shape(check_array(initial_velocity, "initial_velocity", ndim=1),
                                       (n_dims,), "initial_velocity")
    if settle is not False:
        if settle is True:
            tol = None
        else:
            tol = float(check_scalar(settle, "settle", low=0.0, low_closed=False))

    K = settings.stiffness
    D = settings.effective_damping
    duration = float(times[-1] - times[0])
    x = (times - times[0]) / duration
    x[-1] = 1.0
    z0 = np.empty((2, n_dims))
    z0[0] = start - goal
    z0[1] = 0.0 if initial_velocity is None else initial_velocity * duration
    z = integrate(x, applied, z0, K, D, method)

    settled = None
    t_out = times
    if settle is not False:
        if tol is None:
            pts = np.vstack([z[:, 0], (start - goal)[None, :], np.zeros((1, n_dims))])
            tol = SETTLE_RTOL * float(np.max(np.ptp(pts, axis=0)))
        z, applied, t_out, settled = _settle(z, applied, times, x, K, D, settings.alpha_s,
                                             method, tol, duration)

    e, v = z[:, 0], z[:, 1]
    acc = -K * e - D * v + applied
    position = e + goal
    position[0] = start                     # exactly, not (start - goal) + goal
    return RolloutResult(
        t=np.array(t_out),
        position=position,
        velocity=v / duration,
        acceleration=acc / duration**2,
        goal_error=z[n_steps - 1, 0].copy(),
        end_index=n_steps - 1,
        settled=settled,
    )


def _settle(z, applied, times, x, stiffness, damping, alpha, method, tol, duration):
    """Extend (z, applied, times) past x = 1 until the settle metric drops below tol."""
    if _settle_metric(z[-1:], applied[-1:], stiffness)[0] <= tol:
        return z, applied, times, True
    h = x[1] - x[0]
    n_chunk = max(int(math.ceil(1.0 / h)), 1)
    phi, p, q = _discretise_cached(method, float(stiffness), float(damping), float(h))
    a_last = applied[-1]
    zs, as_, ts = [z], [applied], [times]
    x_end = 1.0
    for _ in range(_MAX_SETTLE_CHUNKS):
        xk = x_end + h * np.arange(n_chunk + 1)
        ak = a_last[None, :] * np.exp(-alpha * (xk - 1.0))[:, None]
        zk = propagate(phi, p, q, zs[-1][-1], ak)
        metric = _settle_metric(zk[1:], ak[1:], stiffness)
        hit = np.flatnonzero(metric <= tol)
        stop = hit[0] + 2 if hit.size else n_chunk + 1
        zs.append(zk[1:stop])
        as_.append(ak[1:stop])
        ts.append(times[0] + duration * xk[1:stop])
        if hit.size:
            return np.concatenate(zs), np.concatenate(as_), np.concatenate(ts), True
        x_end = xk[-1]
    logger.warning("rollout did not settle to %g within %d extra durations", tol,
                   _MAX_SETTLE_CHUNKS)
    return np.concatenate(zs), np.concatenate(as_), np.concatenate(ts), False
