"""Input validation shared by every public entry point of :mod:`pndmp_core`.

Validate once, at the boundary: public ``fit``/``generate`` methods and value objects call
these helpers; private helpers and hot loops trust their inputs. Messages follow the form
``"<name> must be <rule>, got <value>."``.
"""
from __future__ import annotations

import numbers

import numpy as np

__all__ = [
    "NotFittedError",
    "check_array",
    "check_shape",
    "check_random_state",
    "check_scalar",
    "check_option",
    "check_is_fitted",
]


_KIND_NAMES = {numbers.Real: "a real number", numbers.Integral: "an integer"}


class NotFittedError(ValueError):
    """Raised when a model is used before ``fit``."""


def check_array(X, name, *, ndim=2, finite=True, min_rows=1, dtype=float):
    """Convert ``X`` to a float array and check its rank and values.

    Parameters
    ----------
    X : array-like
        The input.
    name : str
        Name used in error messages.
    ndim : int, default=2
        Required number of dimensions.
    finite : bool, default=True
        Reject NaN and infinite values.
    min_rows : int, default=1
        Minimum length of the first axis.

    Returns
    -------
    ndarray
        A new float array (the caller's array is never mutated).
    """
    try:
        arr = np.array(X, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name} must be a numeric array, got {type(X).__name__} ({exc})."
        ) from None
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {arr.shape}.")
    if ndim >= 1 and arr.shape[0] < min_rows:
        raise ValueError(f"{name} must have at least {min_rows} rows, got {arr.shape[0]}.")
    if finite and not np.all(np.isfinite(arr)):
        n_bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise ValueError(f"{name} must contain only finite values, got {n_bad} NaN or inf.")
    return arr


def check_shape(arr, shape, name):
    """Raise ValueError unless ``arr.shape == shape``."""
    arr = np.asarray(arr)
    if tuple(arr.shape) != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {tuple(arr.shape)}.")
    return arr


def check_scalar(value, name, *, kind=numbers.Real, low=None, high=None,
                 low_closed=True, high_closed=True, allow_none=False):
    """Check a scalar hyperparameter against a type and an interval.

    Raises TypeError for a wrong type and ValueError for a value outside the interval, e.g.
    ``"negative_weight must be in [0, 1), got 1.5."``.
    """
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, kind):
        kind_name = _KIND_NAMES.get(kind, getattr(kind, "__name__", str(kind)).lower())
        raise TypeError(f"{name} must be {kind_name}, got {value!r} ({type(value).__name__}).")
    if isinstance(value, numbers.Real) and not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}.")
    bad_low = low is not None and (value < low if low_closed else value <= low)
    bad_high = high is not None and (value > high if high_closed else value >= high)
    if bad_low or bad_high:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        left = "[" if (low_closed and low is not None) else "("
        right = "]" if (high_closed and high is not None) else ")"
        raise ValueError(f"{name} must be in {left}{lo}, {hi}{right}, got {value!r}.")
    return value


def check_option(value, name, options):
    """Raise ValueError unless ``value`` is one of ``options`` (listed in the message)."""
    if value not in options:
        allowed = ", ".join(repr(o) for o in options)
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}.")
    return value


def check_random_state(seed):
    """Turn ``None``, an int, a ``np.random.Generator`` or a ``RandomState`` into a Generator."""
    if seed is None or isinstance(seed, (numbers.Integral, np.integer)):
        return np.random.default_rng(seed)
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.RandomState):
        return np.random.default_rng(seed.randint(0, 2**31 - 1))
    raise TypeError(f"random_state must be None, an int or a numpy Generator, got {seed!r}.")


def check_is_fitted(estimator, attribute):
    """Raise NotFittedError if ``estimator`` has no attribute ``attribute``."""
    if not hasattr(estimator, attribute):
        raise NotFittedError(
            f"This {type(estimator).__name__} instance is not fitted yet; call 'fit' before "
            "using this method."
        )
