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
    "Interval",
    "Options",
    "validate_parameters",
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


# ----------------------------------------------------------------------- constraint tables
class Interval:
    """Constraint: a number of type ``kind`` (bool excluded) in an interval, finite.

    Parameters
    ----------
    kind : numbers.Integral or numbers.Real
    low, high : float or None
        Bounds; None means unbounded.
    closed : {"both", "left", "right", "neither"}, default="both"
        Which bounds belong to the interval.
    """

    def __init__(self, kind, low=None, high=None, *, closed="both"):
        self.kind, self.low, self.high, self.closed = kind, low, high, closed

    def type_ok(self, value):
        return isinstance(value, self.kind) and not isinstance(value, (bool, np.bool_))

    def accepts(self, value):
        if not self.type_ok(value) or not np.isfinite(value):
            return False
        low_closed = self.closed in ("both", "left")
        high_closed = self.closed in ("both", "right")
        if self.low is not None and (value < self.low if low_closed else value <= self.low):
            return False
        if self.high is not None and (value > self.high if high_closed else value >= self.high):
            return False
        return True

    def range_text(self):
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        left = "[" if self.closed in ("both", "left") and self.low is not None else "("
        right = "]" if self.closed in ("both", "right") and self.high is not None else ")"
        return f"in {left}{lo}, {hi}{right}"

    def describe(self):
        return f"{_KIND_NAMES.get(self.kind, 'a number')} {self.range_text()}"


class Options:
    """Constraint: one of a fixed set of values (compared with ``==``)."""

    def __init__(self, values):
        self.values = tuple(values)

    def type_ok(self, value):
        return any(type(value) is type(v) for v in self.values)

    def accepts(self, value):
        return self.type_ok(value) and value in self.values

    def range_text(self):
        return "one of " + ", ".join(repr(v) for v in self.values)

    describe = range_text


class _Boolean:
    def type_ok(self, value):
        return isinstance(value, (bool, np.bool_))

    accepts = type_ok

    def describe(self):
        return "a bool"

    range_text = describe


class _NoneValue:
    def type_ok(self, value):
        return value is None

    accepts = type_ok

    def describe(self):
        return "None"

    range_text = describe


class _RandomState:
    def type_ok(self, value):
        return (isinstance(value, (numbers.Integral, np.random.Generator, np.random.RandomState))
                and not isinstance(value, (bool, np.bool_)))

    def accepts(self, value):
        return self.type_ok(value) and not (isinstance(value, numbers.Integral) and value < 0)

    def describe(self):
        return "an int >= 0, a numpy Generator or RandomState"

    range_text = describe


_NAMED = {"boolean": _Boolean(), None: _NoneValue(), "random_state": _RandomState()}


def _constraint(form):
    if isinstance(form, (Interval, Options)):
        return form
    try:
        return _NAMED[form]
    except (KeyError, TypeError):
        raise ValueError(f"unknown parameter constraint {form!r}.") from None


def validate_parameters(params, constraints):
    """Check every parameter against its constraints (a declarative table).

    Parameters
    ----------
    params : dict
        Parameter name -> value.
    constraints : dict
        Parameter name -> list of allowed forms: :class:`Interval`, :class:`Options`,
        ``"boolean"``, ``"random_state"`` or ``None`` (the value None). A value is valid when
        one form accepts it. Every name of ``params`` must have an entry.

    Raises
    ------
    TypeError
        When no form has the value's type, e.g. ``"n_points must be an integer in [3, inf),
        got 2.5 (float)."``.
    ValueError
        When a form has its type but none accepts it, e.g. ``"negative_weight must be in
        [0, 1), got 1.5."``.
    """
    for name, value in params.items():
        if name not in constraints:
            raise ValueError(f"{name} has no constraint in the parameter table.")
        forms = [_constraint(f) for f in constraints[name]]
        if any(f.accepts(value) for f in forms):
            continue
        if any(f.type_ok(value) for f in forms):
            rule = " or ".join(f.range_text() if f.type_ok(value) else f.describe()
                               for f in forms)
            raise ValueError(f"{name} must be {rule}, got {value!r}.")
        rule = " or ".join(f.describe() for f in forms)
        raise TypeError(f"{name} must be {rule}, got {value!r} ({type(value).__name__}).")
