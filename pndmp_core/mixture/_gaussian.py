"""Gaussian building blocks: Cholesky log-densities, the eigenvalue floor, the standardiser.

Everything here works on stacks of full covariances ``(n_components, n_features, n_features)``
and is vectorised over samples; the only Python loops run over components.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dtrtri as _trtri

__all__ = [
    "Standardizer",
    "cholesky_factors",
    "floor_eigenvalues",
    "log_gaussian_density",
    "precision_cholesky",
]

_LOG_2PI = np.log(2.0 * np.pi)
#: largest K * F * n computed as one stacked product in log_gaussian_density (16 MB)
_STACKED_MAX = 2 ** 21

_SINGULAR_MSG = (
    "covariances must be positive definite; the fit produced an ill-defined covariance "
    "(for instance from singleton or collapsed samples). Decrease n_components, drop "
    "duplicate samples or increase reg."
)


def cholesky_factors(covariances):
    """Lower Cholesky factors ``L_k`` with ``Sigma_k = L_k L_k^T``.

    Parameters
    ----------
    covariances : ndarray of shape (n_components, n_features, n_features)

    Returns
    -------
    ndarray of shape (n_components, n_features, n_features)

    Raises
    ------
    ValueError
        If a covariance is not positive definite.
    """
    try:
        return np.linalg.cholesky(covariances)
    except np.linalg.LinAlgError:
        raise ValueError(_SINGULAR_MSG) from None


def precision_cholesky(covariances):
    """Upper triangular ``P_k = L_k^-T``, so that ``Sigma_k^-1 = P_k P_k^T``.

    This is scikit-learn's ``precisions_cholesky_`` convention; the triangular inverse comes
    from LAPACK ``trtri`` on the Cholesky factor (never an inverse of ``Sigma``).

    Parameters
    ----------
    covariances : ndarray of shape (n_components, n_features, n_features)

    Returns
    -------
    ndarray of shape (n_components, n_features, n_features)
    """
    chol = cholesky_factors(covariances)
    prec = np.empty_like(chol)
    for k in range(chol.shape[0]):
        inv_l, info = _trtri(chol[k], lower=1)
        if info != 0:
            raise ValueError(_SINGULAR_MSG)
        prec[k] = inv_l.T
    return prec


def log_gaussian_density(X, means, covariances=None, *, prec_chol=None):
    """``log N(x_i | mu_k, Sigma_k)`` for every sample and component.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    means : ndarray of shape (n_components, n_features)
    covariances : ndarray of shape (n_components, n_features, n_features), optional
        Needed unless ``prec_chol`` is given.
    prec_chol : ndarray of shape (n_components, n_features, n_features), optional
        Precomputed :func:`precision_cholesky` (saves the factorisation when the caller
        already has it).

    Returns
    -------
    ndarray of shape (n_samples, n_components)
        ``-F/2 log 2 pi - 1/2 log det Sigma_k - 1/2 ||P_k^T (x_i - mu_k)||^2``, with
        ``log det Sigma_k = 2 sum log diag L_k``.
    """
    if prec_chol is None:
        prec_chol = precision_cholesky(covariances)
    n_samples, n_features = X.shape
    n_components = means.shape[0]
    log_det_prec = np.log(np.diagonal(prec_chol, axis1=1, axis2=2)).sum(axis=1)
    # Feature-major work: (F, F) @ (F, n) products are ~20x faster in OpenBLAS than the
    # tall-skinny (n, F) @ (F, F) ones for small F (measured 1-3 ms vs 52 ms at n = 2e5, F = 3).
    # The result is computed as (K, n) and returned as its (n, K) transpose (a view), so that
    # reductions over components run along contiguous memory. X^T is made contiguous first
    # (a copy only when X is C-ordered): the broadcast subtractions on the strided view cost
    # ~3x as much (measured 0.15 ms vs 0.05 ms at n = 1200, F = 4, K = 6; the copy 4 us).
    XT = np.ascontiguousarray(X.T)
    prec_T = prec_chol.transpose(0, 2, 1)
    if n_components * n_features * n_samples <= _STACKED_MAX:
        # one stacked product for all components: the same GEMM per component as the loop
        # below (bit-identical), without K rounds of Python overhead (measured 0.68-0.75 of
        # the loop's time at n = 1400-2000, K = 5-10)
        y = np.matmul(prec_T, XT[None] - means[:, :, None])
        out = np.einsum("kij,kij->kj", y, y)
    else:   # large n: one component at a time keeps the temporaries at (F, n)
        out = np.empty((n_components, n_samples))
        for k in range(n_components):
            y = prec_T[k] @ (XT - means[k][:, None])
            out[k] = np.einsum("ij,ij->j", y, y)
    out = -0.5 * (n_features * _LOG_2PI + out) + log_det_prec[:, None]
    return out.T


def floor_eigenvalues(covariances, floor):
    """Clip the eigenvalues of symmetric matrices from below at ``floor``.

    Parameters
    ----------
    covariances : ndarray of shape (n_components, n_features, n_features)
        Symmetric matrices (the symmetric part is used).
    floor : float
        Smallest eigenvalue allowed (>= 0).

    Returns
    -------
    ndarray of shape (n_components, n_features, n_features)
        ``V max(Lambda, floor) V^T``, exactly symmetric; matrices whose eigenvalues are all
        above the floor are returned unchanged (bit for bit).
    """
    sym = 0.5 * (covariances + np.swapaxes(covariances, -1, -2))
    eigval, eigvec = np.linalg.eigh(sym)
    low = eigval[..., 0] < floor
    out = sym.copy()
    if np.any(low):
        vals = np.maximum(eigval[low], floor)
        vecs = eigvec[low]
        rebuilt = (vecs * vals[:, None, :]) @ np.swapaxes(vecs, -1, -2)
        out[low] = 0.5 * (rebuilt + np.swapaxes(rebuilt, -1, -2))
    return out


class Standardizer:
    """Affine map ``z = (x - center) / scale`` fitted on the positive set.

    The negatives use the same transform. Features with zero spread keep ``scale = 1``.

    Parameters
    ----------
    center : ndarray of shape (n_features,)
    scale : ndarray of shape (n_features,)

    Notes
    -----
    Densities transform as ``log p_x(x) = log p_z(z) - sum log scale``, so an objective
    written as per-set averages of log-densities changes by ``log_jacobian * (1 - lambda)``
    (with negatives) or ``log_jacobian`` (without), where ``log_jacobian = -sum log scale``.
    """

    def __init__(self, center, scale):
        self.center = np.asarray(center, dtype=float)
        self.scale = np.asarray(scale, dtype=float)

    @classmethod
    def fit(cls, X):
        """Centre and scale of ``X`` of shape (n_samples, n_features)."""
        center = X.mean(axis=0)
        scale = X.std(axis=0)
        scale = np.where(scale > 0, scale, 1.0)
        return cls(center, scale)

    @classmethod
    def identity(cls, n_features):
        """The identity map (``standardize=False``)."""
        return cls(np.zeros(n_features), np.ones(n_features))

    @property
    def log_jacobian(self):
        """``log |dz/dx| = -sum log scale``, added to a log-density in z to get one in x."""
        return -float(np.sum(np.log(self.scale)))

    def transform(self, X):
        """Data units -> standardised units, shape preserved."""
        return (X - self.center) / self.scale

    def params_to_data(self, weights, means, covariances):
        """Map mixture parameters from standardised to data units (new arrays)."""
        s = self.scale
        return (weights.copy(), means * s + self.center,
                covariances * s[:, None] * s[None, :])

    def params_to_standard(self, weights, means, covariances):
        """Map mixture parameters from data to standardised units (new arrays)."""
        s = self.scale
        return (np.array(weights, dtype=float), (means - self.center) / s,
                covariances / (s[:, None] * s[None, :]))
