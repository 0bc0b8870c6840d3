r"""Exact discretisations of the transformation system and the linear recurrence that runs them.

In error coordinates :math:`e = y - g` the transformation system of every dimension is the same
linear time-invariant system driven by the applied forcing :math:`a(x) = s(x) f(s(x))`:

.. math:: z' = A z + B a, \qquad z = (e, y'), \qquad
          A = \begin{pmatrix} 0 & 1 \\ -K & -D \end{pmatrix}, \; B = \begin{pmatrix} 0 \\ 1
          \end{pmatrix}.

Every integrator here is a discretisation :math:`(\Phi, P, Q)` of one step :math:`h` (in
normalised time) such that

.. math:: z_{k+1} = \Phi z_k + P a_k + Q a_{k+1},

the same for all dimensions, so the whole rollout is one linear recurrence on a (2, n_dims)
state:

- ``"foh"`` (first-order hold, the fast path): the input is taken linear between samples and
  the step is exact for that input, from the matrix exponential of the augmented 4x4 matrix
  ``[[A h, B h, 0], [0, 0, 1], [0, 0, 0]]`` (``scipy.linalg.expm``; with critical damping
  :math:`A` has a double eigenvalue, so no eigendecomposition is used). Second order in
  :math:`h` for a smooth input, exact for a piecewise-linear one.
- ``"zoh"`` (zero-order hold): the input is held constant over each step (3x3 augmented
  matrix). First order for a smooth input; kept for comparison.
- ``"euler"`` (semi-implicit Euler, the simple reference):
  :math:`y'_{k+1} = y'_k + h (-K e_k - D y'_k + a_k)`, :math:`e_{k+1} = e_k + h y'_{k+1}`.
  First order.

:func:`propagate` runs the recurrence for a uniform step with ``scipy.signal.lfilter``: by
Cayley-Hamilton (:math:`\Phi^2 = \operatorname{tr}\Phi\,\Phi - \det\Phi\, I`), each state
component :math:`i` obeys the scalar ARMA(2, 2) recurrence

.. math:: z_{k+2} = \operatorname{tr}\Phi\, z_{k+1} - \det\Phi\, z_k
          + c_{0} a_k + c_{1} a_{k+1} + c_{2} a_{k+2},

:math:`(c_0, c_1, c_2)_i` the i-th components of :math:`(M P, P + M Q, Q)`,
:math:`M = \Phi - \operatorname{tr}\Phi\, I`, started from :math:`z_0` and
:math:`z_1 = \Phi z_0 + P a_0 + Q a_1`. Two ``lfilter`` calls (position error and velocity)
filter all n_dims columns in C. The filter coefficients are cached with the discretisation.
Its round-off relative to the plain matrix recurrence (:func:`propagate_loop`) grows like
:math:`\epsilon / (D h)^2` (perturbing the coefficients of a double pole), about 1e-14 at 200
steps. A cached (2 n, n) impulse-response matrix is faster but needs O(n^2) memory per grid
length; the timings are in docs/decisions.md ("FOH rollout through two lfilter calls").
"""
from __future__ import annotations

import functools

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

__all__ = ["INTEGRATORS", "discretise", "propagate", "propagate_loop", "integrate"]

# Steps that differ by less than this fraction are the same step (one discretisation).
_STEP_RTOL = 1e-9


def _foh(stiffness, damping, h):
    m = np.zeros((4, 4))
    m[0, 1] = h
    m[1, 0] = -stiffness * h
    m[1, 1] = -damping * h
    m[1, 2] = h
    m[2, 3] = 1.0
    e = expm(m)
    gamma_a, gamma_b = e[:2, 2], e[:2, 3]
    return e[:2, :2], gamma_a - gamma_b, gamma_b


def _zoh(stiffness, damping, h):
    m = np.zeros((3, 3))
    m[0, 1] = h
    m[1, 0] = -stiffness * h
    m[1, 1] = -damping * h
    m[1, 2] = h
    e = expm(m)
    return e[:2, :2], e[:2, 2].copy(), np.zeros(2)


def _euler(stiffness, damping, h):
    phi = np.array([[1.0 - h * h * stiffness, h * (1.0 - h * damping)],
                    [-h * stiffness, 1.0 - h * damping]])
    return phi, np.array([h * h, h]), np.zeros(2)


#: Discretisations by name: ``name -> function(stiffness, damping, h) -> (Phi, P, Q)``.
INTEGRATORS = {"foh": _foh, "zoh": _zoh, "euler": _euler}


def _check_method(method):
    if method not in INTEGRATORS:
        raise ValueError(
            f"method must be one of {', '.join(repr(k) for k in INTEGRATORS)}, got {method!r}."
        )


@functools.lru_cache(maxsize=256)
def _discretise_full(method, stiffness, damping, h):
    phi, p, q = INTEGRATORS[method](stiffness, damping, h)
    num, den = _arma(phi, p, q)
    for a in (phi, p, q, num, den):
        a.setflags(write=False)
    return phi, p, q, (num, den)


def _discretise_cached(method, stiffness, damping, h):
    return _discretise_full(method, stiffness, damping, h)[:3]


def discretise(method, stiffness, damping, h):
    r"""One-step discretisation :math:`(\Phi, P, Q)`, cached per (method, K, D, h).

    Parameters
    ----------
    method : {"foh", "zoh", "euler"}
    stiffness, damping : float
        :math:`K` and :math:`D`.
    h : float
        Step in normalised time, > 0.

    Returns
    -------
    phi : ndarray of shape (2, 2)
    p, q : ndarray of shape (2,)
        Read-only (shared by the cache).

    Raises
    ------
    ValueError
        Unknown ``method`` (the message lists the names).
    """
    _check_method(method)
    return _discretise_cached(method, float(stiffness), float(damping), float(h))


def _arma(phi, p, q):
    """Numerators and denominator of the per-component recurrences (see the module notes)."""
    tr = phi[0, 0] + phi[1, 1]
    det = phi[0, 0] * phi[1, 1] - phi[0, 1] * phi[1, 0]
    m = phi - tr * np.eye(2)
    # z_{k+2} = tr z_{k+1} - det z_k + c0 a_k + c1 a_{k+1} + c2 a_{k+2}, per component.
    c = np.stack([m @ p, p + m @ q, q], axis=1)                    # (2 components, 3)
    return c[:, ::-1].copy(), np.array([1.0, -tr, det])


def propagate(phi, p, q, z0, a, arma=None):
    r"""Run :math:`z_{k+1} = \Phi z_k + P a_k + Q a_{k+1}` for all dimensions at once.

    Parameters
    ----------
    phi : ndarray of shape (2, 2)
    p, q : ndarray of shape (2,)
    z0 : ndarray of shape (2, n_dims)
        Initial state :math:`(e_0, y'_0)`.
    a : ndarray of shape (n_steps, n_dims)
        Input samples, n_steps >= 1.
    arma : tuple, optional
        The precomputed ``_arma(phi, p, q)`` (the cache holds it).

    Returns
    -------
    z : ndarray of shape (n_steps, 2, n_dims)
        ``z[0] == z0``.
    """
    n, n_dims = a.shape
    z = np.empty((n, 2, n_dims))
    z[0] = z0
    if n == 1:
        return z
    z1 = phi @ z0 + p[:, None] * a[0] + q[:, None] * a[1]
    z[1] = z1
    if n == 2:
        return z
    num, den = _arma(phi, p, q) if arma is None else arma
    zi = np.empty((2, n_dims))
    for i in range(2):                                  # the two state components
        b0, b1, b2 = num[i]
        # Direct form II transposed state after the "past" samples k = 0, 1.
        zi[0] = b1 * a[1] + b2 * a[0] - den[1] * z1[i] - den[2] * z0[i]
        zi[1] = b2 * a[1] - den[2] * z1[i]
        z[2:, i], _ = lfilter(num[i], den, a[2:], axis=0, zi=zi)
    return z


def propagate_loop(phi, p, q, z0, a):
    """Reference for :func:`propagate`: the same recurrence as a plain loop over steps."""
    n, n_dims = a.shape
    z = np.empty((n, 2, n_dims))
    z[0] = z0
    for k in range(n - 1):
        z[k + 1] = phi @ z[k] + np.outer(p, a[k]) + np.outer(q, a[k + 1])
    return z


def _runs(steps):
    """Start/stop indices of the maximal runs of equal steps (within _STEP_RTOL)."""
    n = steps.shape[0]
    if n == 1:
        return [(0, 1)]
    body = steps[:-1]
    lo, hi = body.min(), body.max()
    if hi - lo <= _STEP_RTOL * hi:                       # uniform, but maybe a short last step
        if abs(steps[-1] - hi) <= _STEP_RTOL * hi:
            return [(0, n)]
        return [(0, n - 1), (n - 1, n)]
    change = np.abs(np.diff(steps)) > _STEP_RTOL * np.maximum(steps[1:], steps[:-1])
    edges = np.concatenate([[0], np.flatnonzero(change) + 1, [steps.shape[0]]])
    return list(zip(edges[:-1], edges[1:]))


def integrate(x, a, z0, stiffness, damping, method="foh"):
    """Integrate the error-coordinate system over the grid ``x`` with input samples ``a``.

    Runs of equal steps (e.g. all but a shortened last step of :func:`time_grid`) are each one
    :func:`propagate` call with their own cached discretisation; a grid with no two equal
    steps costs one call per step.

    Parameters
    ----------
    x : ndarray of shape (n_steps,)
        Strictly increasing normalised times.
    a : ndarray of shape (n_steps, n_dims)
        Applied forcing samples.
    z0 : ndarray of shape (2, n_dims)
    stiffness, damping : float
    method : {"foh", "zoh", "euler"}

    Returns
    -------
    z : ndarray of shape (n_steps, 2, n_dims)
    """
    _check_method(method)
    n, n_dims = a.shape
    z = np.empty((n, 2, n_dims))
    z[0] = z0
    if n == 1:
        return z
    steps = np.diff(x)
    for i, j in _runs(steps):
        h = (x[j] - x[i]) / (j - i)
        phi, p, q, arma = _discretise_full(method, float(stiffness), float(damping), float(h))
        z[i:j + 1] = propagate(phi, p, q, z[i], a[i:j + 1], arma)
    return z
