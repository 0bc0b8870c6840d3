"""Canonical system and time grids (docs/method.md, section 1.1).

One canonical system drives every dimension: the phase :math:`s(x) = \\exp(-\\alpha_s x)`
decays from 1 at :math:`x = 0` to :math:`s_{end}` at :math:`x = 1`, where :math:`x = t / T` is
normalised time.
"""
from __future__ import annotations

import numbers

import numpy as np

from ..validation import check_scalar

__all__ = ["phase", "phase_to_time", "time_grid"]

# Remainders of T / dt below this fraction of dt are round-off, not a short last step.
_GRID_RTOL = 1e-9


def phase(x, alpha):
    r"""Phase of the canonical system at normalised time ``x``.

    Parameters
    ----------
    x : float or array-like of shape (n_steps,)
        Normalised time :math:`x = t / T` (any real values, not only [0, 1]).
    alpha : float
        :math:`\alpha_s > 0` (``DMPSettings.alpha_s``).

    Returns
    -------
    s : float or ndarray of shape (n_steps,)
        :math:`s = \exp(-\alpha_s x)`, dimensionless.
    """
    check_scalar(alpha, "alpha", low=0.0, low_closed=False)
    return np.exp(-alpha * np.asarray(x, dtype=float))


def phase_to_time(s, alpha):
    r"""Inverse of :func:`phase`: normalised time :math:`x = -\ln(s) / \alpha_s`.

    Parameters
    ----------
    s : float or array-like
        Phase values, > 0.
    alpha : float
        :math:`\alpha_s > 0`.

    Returns
    -------
    x : float or ndarray
    """
    check_scalar(alpha, "alpha", low=0.0, low_closed=False)
    s = np.asarray(s, dtype=float)
    if np.any(~(s > 0)):
        raise ValueError(f"s must be > 0, got minimum {float(np.min(s))!r}.")
    return -np.log(s) / alpha


def time_grid(duration, n_points=None, dt=None):
    """Sample times from 0 to ``duration`` inclusive, given a count or a step.

    Give exactly one of ``n_points`` (a uniform grid, ``np.linspace``) or ``dt``. With ``dt``
    the steps are ``dt`` except the last, which is shortened so that the grid ends at
    ``duration`` exactly when ``duration / dt`` is not an integer (a remainder below
    ``1e-9 * dt`` is treated as round-off and absorbed: the last point is set to ``duration``).

    Parameters
    ----------
    duration : float
        :math:`T > 0`, in seconds.
    n_points : int, optional
        Number of points, >= 2.
    dt : float, optional
        Step in seconds, in (0, duration].

    Returns
    -------
    t : ndarray of shape (n_steps,)
        ``t[0] == 0.0`` and ``t[-1] == duration`` exactly.

    Raises
    ------
    ValueError
        Both or neither of ``n_points`` and ``dt`` given, or a value out of its domain.
    """
    check_scalar(duration, "duration", low=0.0, low_closed=False)
    if (n_points is None) == (dt is None):
        raise ValueError(
            f"exactly one of n_points and dt must be given, got n_points={n_points!r}, "
            f"dt={dt!r}."
        )
    if n_points is not None:
        check_scalar(n_points, "n_points", kind=numbers.Integral, low=2)
        return np.linspace(0.0, float(duration), int(n_points))
    check_scalar(dt, "dt", low=0.0, high=duration, low_closed=False)
    duration = float(duration)
    dt = float(dt)
    n_full = int(np.floor(duration / dt * (1.0 + _GRID_RTOL)))
    t = np.arange(n_full + 1) * dt
    if duration - t[-1] > _GRID_RTOL * dt:
        t = np.append(t, duration)
    else:
        t[-1] = duration
    return t
