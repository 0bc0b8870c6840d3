r"""Force extraction from a demonstration and amplitude scaling (docs/method.md, 1.3).

Given samples :math:`y_m` of a demonstration at times :math:`t_m` (duration
:math:`T = t_{M-1} - t_0`), the forcing term in normalised time is

.. math:: f_m = \frac{y''_m - K (g - y_m) + D y'_m}{s_m}, \qquad
          y' = T \dot y, \; y'' = T^2 \ddot y,

and the *applied* term :math:`s_m f_m = y''_m - K (g - y_m) + D y'_m` (no division) is what the
transformation system actually receives. The applied term is bounded (units of
:math:`K \times` position); :math:`f` itself is amplified by up to :math:`1 / s_{end}` (100 by
default) late in the movement, together with the noise of the derivative estimates.
"""
from __future__ import annotations

import dataclasses
import logging

import numpy as np
from scipy.signal import savgol_filter

from ..validation import check_array, check_shape
from ._canonical import phase
from ._settings import DMPSettings

__all__ = ["ForcingSamples", "extract_forcing", "scaled_dimensions", "amplitude_factors",
           "differentiate"]

logger = logging.getLogger(__name__)

# Relative spread of the time steps tolerated as "uniform" by the Savitzky-Golay filter.
_UNIFORM_RTOL = 1e-6


@dataclasses.dataclass(frozen=True)
class ForcingSamples:
    """The forcing term of one demonstration, sample by sample.

    Attributes
    ----------
    x : ndarray of shape (n_samples,)
        Normalised time :math:`(t_m - t_0) / T`, from 0 to 1.
    phase : ndarray of shape (n_samples,)
        :math:`s_m = \\exp(-\\alpha_s x_m)`.
    force : ndarray of shape (n_samples, n_dims)
        :math:`f_m` (divided by ``scale`` per dimension), units of position / normalised
        time^2 divided by the phase.
    applied : ndarray of shape (n_samples, n_dims)
        :math:`s_m f_m` (divided by ``scale``), the term the transformation system receives.
    start, goal : ndarray of shape (n_dims,)
        :math:`y_0` and :math:`g` used.
    duration : float
        :math:`T` in seconds.
    scaled : ndarray of shape (n_dims,), bool
        Dimensions divided by :math:`g - y_0` (all False without amplitude scaling).
    scale : ndarray of shape (n_dims,)
        The divisor per dimension: :math:`g_d - y_{0,d}` where ``scaled``, else 1.
    """

    x: np.ndarray
    phase: np.ndarray
    force: np.ndarray
    applied: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    duration: float
    scaled: np.ndarray
    scale: np.ndarray


def scaled_dimensions(start, goal, extent, settings):
    r"""Which dimensions amplitude scaling applies to.

    Parameters
    ----------
    start, goal : array-like of shape (n_dims,)
    extent : float
        Size of the demonstration (positions units), e.g. its largest per-dimension range.
    settings : DMPSettings

    Returns
    -------
    scaled : ndarray of shape (n_dims,), bool
        ``settings.amplitude_scaling and |g - y0| > settings.scaling_threshold * extent``.
    """
    delta = np.abs(np.asarray(goal, float) - np.asarray(start, float))
    if not settings.amplitude_scaling:
        return np.zeros(delta.shape, dtype=bool)
    return delta > settings.scaling_threshold * float(extent)


def amplitude_factors(start, goal, scaled):
    """Per-dimension amplitude factors: :math:`g_d - y_{0,d}` where ``scaled``, else 1.

    At extraction the force is divided by the factors of the demonstration; at reproduction the
    caller multiplies the applied forcing (and the force covariance, on both sides) by the
    factors of the new start and goal, with the ``scaled`` mask of the training data.
    :func:`~pndmp_core.dmp.rollout` does not scale.

    Parameters
    ----------
    start, goal : array-like of shape (n_dims,)
    scaled : array-like of shape (n_dims,), bool

    Returns
    -------
    factors : ndarray of shape (n_dims,)
    """
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    return np.where(np.asarray(scaled, bool), goal - start, 1.0)


def _savgol_window(n_samples, settings):
    window = min(settings.savgol_window, n_samples if n_samples % 2 else n_samples - 1)
    return window, min(settings.savgol_order, window - 1)


def differentiate(x, positions, settings):
    """First and second derivatives of ``positions`` with respect to ``x``.

    Parameters
    ----------
    x : ndarray of shape (n_samples,)
        Strictly increasing sample coordinates (uniform for ``"savgol"``).
    positions : ndarray of shape (n_samples, n_dims)
    settings : DMPSettings
        ``differentiator``, ``savgol_window``, ``savgol_order``. The Savitzky-Golay filter fits
        a polynomial of degree ``savgol_order`` to each window of ``savgol_window`` samples
        (clipped to the largest odd length <= n_samples, the order to window - 1) and, in
        ``mode="interp"``, uses the polynomial fitted to the first and last windows at the
        edges (no padding). ``"gradient"`` is ``np.gradient(np.gradient(y, x), x)`` with
        second-order central differences inside and first-order one-sided ones at the ends.

    Returns
    -------
    d1, d2 : ndarray of shape (n_samples, n_dims)
    """
    if settings.differentiator == "gradient":
        d1 = np.gradient(positions, x, axis=0)
        return d1, np.gradient(d1, x, axis=0)
    window, order = _savgol_window(x.shape[0], settings)
    delta = (x[-1] - x[0]) / (x.shape[0] - 1)
    d1 = savgol_filter(positions, window, order, deriv=1, delta=delta, axis=0, mode="interp")
    d2 = savgol_filter(positions, window, order, deriv=2, delta=delta, axis=0, mode="interp")
    return d1, d2


def extract_forcing(times, positions, settings=None, *, velocities=None, accelerations=None,
                    start=None, goal=None, scaled=None):
    r"""Forcing term of a demonstration, :math:`f_m` and the applied term :math:`s_m f_m`.

    .. math:: s_m f_m = y''_m - K (g - y_m) + D y'_m

    in normalised time (:math:`y' = T \dot y`, :math:`y'' = T^2 \ddot y`, :math:`T` the
    duration). The positions enter unsmoothed; only the derivatives come from the
    differentiator (see :func:`differentiate`) unless supplied.

    Parameters
    ----------
    times : array-like of shape (n_samples,)
        Sample times in seconds, strictly increasing, n_samples >= 3; uniform when a derivative
        is estimated with ``differentiator="savgol"``.
    positions : array-like of shape (n_samples, n_dims)
    settings : DMPSettings, optional
        Defaults to ``DMPSettings()``.
    velocities, accelerations : array-like of shape (n_samples, n_dims), optional
        Real-time derivatives (per second, per second^2) to use instead of estimating them;
        each one not given is estimated from ``positions``.
    start, goal : array-like of shape (n_dims,), optional
        :math:`y_0` and :math:`g`; default the first and last positions.
    scaled : array-like of shape (n_dims,), bool, optional
        Amplitude-scaling mask to use (e.g. one common to all demonstrations of a model);
        default :func:`scaled_dimensions` with the demonstration's extent. Ignored (all False)
        when ``settings.amplitude_scaling`` is off.

    Returns
    -------
    ForcingSamples

    Raises
    ------
    ValueError
        Fewer than 3 samples, non-increasing or non-uniform times, a shape mismatch, NaN/inf.

    Notes
    -----
    Position noise reaches ``force`` with a gain that grows as the phase falls, and
    ``applied`` = s f with a flat gain; hence PNDMP regresses ``applied`` (docs/decisions.md,
    "Regression target s f").
    """
    settings = DMPSettings() if settings is None else settings
    if not isinstance(settings, DMPSettings):
        raise TypeError(f"settings must be a DMPSettings, got {type(settings).__name__}.")
    times = check_array(times, "times", ndim=1, min_rows=3)
    positions = check_array(positions, "positions", ndim=2, min_rows=3)
    n_samples, n_dims = positions.shape
    check_shape(times, (n_samples,), "times")
    steps = np.diff(times)
    if np.any(~(steps > 0)):
        raise ValueError(
            f"times must be strictly increasing, got a step of {float(steps.min())!r} at index "
            f"{int(np.argmin(steps))}."
        )
    duration = float(times[-1] - times[0])
    derivs = {}
    for name, value in (("velocities", velocities), ("accelerations", accelerations)):
        if value is not None:
            arr = check_array(value, name, ndim=2)
            derivs[name] = check_shape(arr, (n_samples, n_dims), name)
    start = positions[0] if start is None else check_shape(
        check_array(start, "start", ndim=1), (n_dims,), "start")
    goal = positions[-1] if goal is None else check_shape(
        check_array(goal, "goal", ndim=1), (n_dims,), "goal")

    x = (times - times[0]) / duration
    x[-1] = 1.0
    if len(derivs) < 2:
        if settings.differentiator == "savgol" and np.ptp(steps) > _UNIFORM_RTOL * steps.mean():
            raise ValueError(
                "times must be uniformly spaced for differentiator='savgol', got steps from "
                f"{float(steps.min())!r} to {float(steps.max())!r}; resample, supply velocities "
                "and accelerations, or use differentiator='gradient'."
            )
        d1, d2 = differentiate(x, positions, settings)
    vel = derivs["velocities"] * duration if "velocities" in derivs else d1
    acc = derivs["accelerations"] * duration**2 if "accelerations" in derivs else d2

    K = settings.stiffness
    applied = acc - K * (goal - positions) + settings.effective_damping * vel
    s = phase(x, settings.alpha_s)
    if scaled is None:
        extent = float(np.max(np.ptp(positions, axis=0)))
        scaled = scaled_dimensions(start, goal, extent, settings)
    else:
        scaled = check_shape(np.asarray(scaled, dtype=bool), (n_dims,), "scaled")
        scaled = scaled & settings.amplitude_scaling
    scale = amplitude_factors(start, goal, scaled)
    if np.any(scale == 0.0):
        raise ValueError(
            f"goal - start must be nonzero in every scaled dimension, got {goal - start}."
        )
    applied = applied / scale
    force = applied / s[:, None]
    logger.debug("extract_forcing: %d samples, %d dims, T=%g s, scaled=%s",
                 n_samples, n_dims, duration, scaled)
    return ForcingSamples(x=x, phase=s, force=force, applied=applied, start=np.array(start),
                          goal=np.array(goal), duration=duration, scaled=np.array(scaled),
                          scale=scale)
