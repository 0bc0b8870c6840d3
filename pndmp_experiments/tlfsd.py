r"""TLFSD baseline: learning from successful and failed demonstrations via optimisation.

Hertel and Ahmadzadeh, "Learning from successful and failed demonstrations via optimization",
IROS 2021, as described in docs/method.md (section 8.6), implemented here as a comparison
baseline for PNDMP. Two GMMs over the joint variable ``[x, y]`` (normalised time
``x = t / T`` in [0, 1], position ``y``) are fitted, one on the successful and one on the
failed demonstrations (EM: :class:`~pndmp_core.mixture.PNGaussianMixture` with
``negative_weight=0``). GMR at the ``N`` time steps of a request gives the success mean and
covariance ``mu_s,n, Sigma_s,n`` and the failure ones ``mu_f,n, Sigma_f,n``; the trajectory
``xi`` minimises

.. math::

    J(\xi) = \sum_n (\xi_n - \mu_{s,n})^T P_{s,n} (\xi_n - \mu_{s,n})
             - w_n (\xi_n - \mu_{f,n})^T P_{f,n} (\xi_n - \mu_{f,n})
             + \frac{k}{2} \sum_n \|\xi_{n+1} - \xi_n\|^2

with ``P = Sigma^-1``, subject to ``xi_0 = start`` and ``xi_{N-1} = goal``. It is a quadratic,
so the minimiser is one linear solve (banded Cholesky of the ``(N-2) D`` free block).

Choices this implementation makes (documented, not in the spec):

- ``w_n = failure_weight * (1 - exp(-d_n^2 / 2))`` with ``d_n`` the Mahalanobis distance of the
  two means under ``Sigma_s,n``: it grows with the distance between the two means (a failure
  that looks like the success says nothing), from 0 to ``failure_weight``.
- ``w_n`` is then capped so that every pointwise term stays convex with a margin,
  ``w_n P_f,n <= pd_margin P_s,n`` (``w_n <= pd_margin / lambda_max(L_s^T P_f L_s)``), so
  ``J`` has a unique minimiser; with ``pd_margin = 0.5`` a point is pushed at most to the
  mirror image of ``mu_f`` through ``mu_s`` (the analogue of PNEM's mass floor).
- ``k = smoothness * 2 / sigma2`` with ``sigma2`` the mean conditional variance of the success
  model over the steps and dimensions, so that ``smoothness`` is unit-free.
- The request's duration only scales time: the optimisation is in normalised time.

References
----------
T. Hertel, S. R. Ahmadzadeh, "Learning from successful and failed demonstrations via
optimization", IEEE/RSJ IROS 2021.
"""
from __future__ import annotations

import logging
import numbers

import numpy as np
from scipy.linalg import solveh_banded

from pndmp_core.demonstration import as_demonstration
from pndmp_core.validation import NotFittedError, check_array, check_scalar
from pndmp_core.gmr import gmr_predict
from pndmp_core.trajectory import Trajectory

__all__ = ["TLFSD", "failure_weights", "tlfsd_solve"]

logger = logging.getLogger(__name__)


# --------------------------------------------------------------------------- pure functions

def _precisions(covariances):
    """Precision matrices (n, D, D) and Cholesky factors of SPD covariances, without inv."""
    chol = np.linalg.cholesky(covariances)
    eye = np.broadcast_to(np.eye(covariances.shape[-1]), covariances.shape)
    chol_inv = np.linalg.solve(chol, eye)              # L^-1 (triangular system)
    return np.swapaxes(chol_inv, -1, -2) @ chol_inv, chol


def failure_weights(mu_s, cov_s, mu_f, cov_f, *, failure_weight=1.0, pd_margin=0.5):
    """Per-step weights ``w_n`` of the failure term (see the module docstring).

    Parameters
    ----------
    mu_s, mu_f : ndarray of shape (n_steps, n_dims)
    cov_s, cov_f : ndarray of shape (n_steps, n_dims, n_dims)
    failure_weight : float, default=1.0
        Largest weight before the convexity cap (>= 0).
    pd_margin : float, default=0.5
        Cap ``w_n P_f <= pd_margin P_s``, in (0, 1).

    Returns
    -------
    ndarray of shape (n_steps,)
    """
    prec_s, chol_s = _precisions(cov_s)
    prec_f, _ = _precisions(cov_f)
    diff = mu_f - mu_s
    d2 = np.einsum("ni,nij,nj->n", diff, prec_s, diff)
    w = failure_weight * (1.0 - np.exp(-0.5 * d2))
    a = np.swapaxes(chol_s, -1, -2) @ prec_f @ chol_s
    lam_max = np.linalg.eigvalsh(0.5 * (a + np.swapaxes(a, -1, -2)))[:, -1]
    return np.minimum(w, pd_margin / lam_max)


def tlfsd_solve(mu_s, cov_s, start, goal, smoothing, mu_f=None, cov_f=None, weights=None):
    """Minimise the TLFSD objective for given per-step means, covariances and weights.

    Parameters
    ----------
    mu_s : ndarray of shape (n_steps, n_dims)
    cov_s : ndarray of shape (n_steps, n_dims, n_dims)
    start, goal : ndarray of shape (n_dims,)
        Equality constraints on the first and last point.
    smoothing : float
        ``k`` (>= 0), in 1 / position units squared.
    mu_f, cov_f, weights : optional
        Failure means (n_steps, n_dims), covariances and weights (n_steps,); omitted: no
        failure term.

    Returns
    -------
    xi : ndarray of shape (n_steps, n_dims)

    Raises
    ------
    numpy.linalg.LinAlgError
        When the Hessian is not positive definite (weights beyond the convexity cap).
    """
    n, d = mu_s.shape
    prec_s, _ = _precisions(cov_s)
    a_blocks = prec_s.copy()
    rhs_pts = np.einsum("nij,nj->ni", prec_s, mu_s)
    if weights is not None:
        prec_f, _ = _precisions(cov_f)
        a_blocks -= weights[:, None, None] * prec_f
        rhs_pts -= weights[:, None] * np.einsum("nij,nj->ni", prec_f, mu_f)
    # Hessian of J: 2 blockdiag(A_n) + k (Laplacian of the path graph) (x) I_D
    hess = np.zeros((n, d, n, d))
    idx = np.arange(n)
    hess[idx, :, idx, :] = 2.0 * a_blocks
    deg = np.full(n, 2.0)
    deg[[0, -1]] = 1.0
    eye = np.eye(d)
    hess[idx, :, idx, :] += smoothing * deg[:, None, None] * eye
    hess[idx[:-1], :, idx[1:], :] -= smoothing * eye
    hess[idx[1:], :, idx[:-1], :] -= smoothing * eye
    hess = hess.reshape(n * d, n * d)
    grad0 = 2.0 * rhs_pts.reshape(-1)                  # J = 1/2 xi^T H xi - grad0^T xi + c
    fixed = np.zeros(n * d, dtype=bool)
    fixed[:d] = True
    fixed[-d:] = True
    x_fixed = np.concatenate([start, goal])
    free = ~fixed
    b = grad0[free] - hess[np.ix_(free, fixed)] @ x_fixed
    # the free block is block-tridiagonal (d x d blocks): a banded Cholesky with 2d - 1
    # super-diagonals, O(n d^3) (a dense Cholesky of a few hundred rows is needlessly slow)
    h_free = hess[np.ix_(free, free)]
    upper = 2 * d - 1
    banded = np.zeros((upper + 1, h_free.shape[0]))
    for k in range(upper + 1):
        banded[upper - k, k:] = np.diagonal(h_free, k)
    xi = np.empty(n * d)
    xi[fixed] = x_fixed
    xi[free] = solveh_banded(banded, b)
    return xi.reshape(n, d)


# --------------------------------------------------------------------------- estimator

def _as_demo(demo, name):
    d = as_demonstration(demo, name)
    return d.times, d.positions


def _joint_samples(demos, n_points):
    """Stack [x, y] samples (n_demos * n_points, 1 + D), each demo resampled linearly."""
    x = np.linspace(0.0, 1.0, n_points)
    rows = []
    for times, pos in demos:
        xd = times / times[-1]
        y = np.column_stack([np.interp(x, xd, pos[:, j]) for j in range(pos.shape[1])])
        rows.append(np.column_stack([x, y]))
    return np.vstack(rows)


class TLFSD:
    """TLFSD baseline (module docstring): separate success/failure GMMs, one QP per request.

    Parameters
    ----------
    n_components : int, default=6
        Components of the success GMM.
    n_failure_components : int or None, default=None
        Components of the failure GMM (None: ``n_components``, capped at the number of
        failure samples).
    n_points : int, default=200
        Samples per demonstration after resampling; default steps of :meth:`generate`.
    smoothness : float, default=10.0
        Unit-free smoothness weight (``k = smoothness * 2 / sigma2``).
    failure_weight : float, default=1.0
        Largest failure weight before the convexity cap.
    pd_margin : float, default=0.5
        Convexity cap of the failure term, in (0, 1).
    reg, tol, max_iter : EM settings of the two GMMs.
    random_state : int or None, default=None

    Attributes
    ----------
    success_ : PNGaussianMixture
    failure_ : PNGaussianMixture or None
    n_dims_ : int
    duration_ : float
        Mean duration of the positives, seconds.
    positives_, negatives_ : list of (times, positions)
    """

    def __init__(self, n_components=6, *, n_failure_components=None, n_points=200,
                 smoothness=10.0, failure_weight=1.0, pd_margin=0.5, reg=1e-6, tol=1e-6,
                 max_iter=200, random_state=None):
        self.n_components = n_components
        self.n_failure_components = n_failure_components
        self.n_points = n_points
        self.smoothness = smoothness
        self.failure_weight = failure_weight
        self.pd_margin = pd_margin
        self.reg = reg
        self.tol = tol
        self.max_iter = max_iter
        self.random_state = random_state

    def _validate(self):
        check_scalar(self.n_components, "n_components", kind=numbers.Integral, low=1)
        check_scalar(self.n_failure_components, "n_failure_components",
                     kind=numbers.Integral, low=1, allow_none=True)
        check_scalar(self.n_points, "n_points", kind=numbers.Integral, low=3)
        check_scalar(self.smoothness, "smoothness", low=0.0)
        check_scalar(self.failure_weight, "failure_weight", low=0.0)
        check_scalar(self.pd_margin, "pd_margin", low=0.0, high=1.0, low_closed=False,
                     high_closed=False)

    def _gmm(self, n_components, X):
        from pndmp_core.mixture import PNGaussianMixture

        return PNGaussianMixture(n_components, negative_weight=0.0, reg=self.reg,
                                 tol=self.tol, max_iter=self.max_iter,
                                 random_state=self.random_state).fit(X)

    def fit(self, positives, negatives=()):
        """Fit the success GMM on ``positives`` and the failure GMM on ``negatives``.

        Parameters
        ----------
        positives, negatives : sequences of demos, each (M, n_dims) (1 s long) or
            (times (M,), positions (M, n_dims))

        Returns
        -------
        self
        """
        self._validate()
        positives = [_as_demo(d, f"positives[{i}]") for i, d in enumerate(positives)]
        if not positives:
            raise ValueError("positives must contain at least one demonstration, got 0.")
        n_dims = positives[0][1].shape[1]
        negatives = [_as_demo(d, f"negatives[{i}]") for i, d in enumerate(negatives)]
        for i, (_, pos) in enumerate(positives + negatives):
            if pos.shape[1] != n_dims:
                raise ValueError(f"demonstration {i} must have {n_dims} dimensions like the "
                                 f"first positive, got {pos.shape[1]}.")
        self.n_dims_ = n_dims
        self.positives_ = positives
        self.negatives_ = negatives
        self.duration_ = float(np.mean([t[-1] for t, _ in positives]))
        self.success_ = self._gmm(self.n_components,
                                  _joint_samples(positives, self.n_points))
        self._fit_failure()
        return self

    def _fit_failure(self):
        if not self.negatives_:
            self.failure_ = None
            return
        X = _joint_samples(self.negatives_, self.n_points)
        k = self.n_failure_components or self.n_components
        self.failure_ = self._gmm(min(k, len(X)), X)

    def partial_fit(self, positives=(), negatives=()):
        """Add demonstrations and refit the GMM(s) they change."""
        if not hasattr(self, "success_"):
            raise NotFittedError("This TLFSD instance is not fitted yet; call 'fit' before "
                                 "using 'partial_fit'.")
        positives = list(positives)
        negatives = list(negatives)
        if positives:
            return self.fit(self.positives_ + positives, self.negatives_ + negatives)
        self.negatives_ = self.negatives_ + [
            _as_demo(d, f"negatives[{i}]") for i, d in enumerate(negatives)]
        self._fit_failure()
        return self

    def _gmr(self, mixture, x):
        mean, cov = gmr_predict(mixture.weights_, mixture.means_, mixture.covariances_,
                                x[:, None], [0], list(range(1, self.n_dims_ + 1)))
        return mean, cov

    def generate(self, start, goal, duration=None, n_points=None, negative_weight=None):
        """Solve the TLFSD problem for a request (same signature as ``PNDMP.generate``).

        Parameters
        ----------
        start, goal : array-like of shape (n_dims,)
        duration : float, optional
            Seconds (default: mean duration of the positives).
        n_points : int, optional
            Number of steps (default ``n_points``).
        negative_weight : float, optional
            Overrides ``failure_weight`` for this request.

        Returns
        -------
        Trajectory
            ``force_covariance`` holds the success model's conditional *position* covariance
            (TLFSD has no forcing term).
        """
        if not hasattr(self, "success_"):
            raise NotFittedError("This TLFSD instance is not fitted yet; call 'fit' before "
                                 "using 'generate'.")
        d = self.n_dims_
        start = check_array(start, "start", ndim=1)
        goal = check_array(goal, "goal", ndim=1)
        if start.shape != (d,) or goal.shape != (d,):
            raise ValueError(f"start and goal must have shape ({d},), got {start.shape} and "
                             f"{goal.shape}.")
        T = self.duration_ if duration is None else check_scalar(
            duration, "duration", low=0.0, low_closed=False)
        n = self.n_points if n_points is None else check_scalar(
            n_points, "n_points", kind=numbers.Integral, low=3)
        weight = self.failure_weight if negative_weight is None else check_scalar(
            negative_weight, "negative_weight", low=0.0)
        x = np.linspace(0.0, 1.0, int(n))
        mu_s, cov_s = self._gmr(self.success_, x)
        sigma2 = float(np.mean(np.trace(cov_s, axis1=1, axis2=2)) / d)
        k = self.smoothness * 2.0 / sigma2
        if self.failure_ is not None and weight > 0:
            mu_f, cov_f = self._gmr(self.failure_, x)
            w = failure_weights(mu_s, cov_s, mu_f, cov_f, failure_weight=weight,
                                pd_margin=self.pd_margin)
            xi = tlfsd_solve(mu_s, cov_s, start, goal, k, mu_f, cov_f, w)
        else:
            xi = tlfsd_solve(mu_s, cov_s, start, goal, k)
        t = x * T
        vel = np.gradient(xi, t, axis=0)
        acc = np.gradient(vel, t, axis=0)
        return Trajectory(t=t, position=xi, velocity=vel, acceleration=acc,
                          force_covariance=cov_s, start=start, goal=goal,
                          negative_weight=float(weight))

    def __repr__(self):
        return f"TLFSD(n_components={self.n_components}, failure_weight={self.failure_weight})"
