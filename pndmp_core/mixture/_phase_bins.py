"""Phase-binned initialisation: K equal-count bins of the positives along one feature.

For the joint force samples ``[s, f]`` of a DMP the binned feature is the phase ``s``, and the
bins are K consecutive stretches of the motion (pbdlib's time-based initialisation, with
equal counts instead of equal widths). Deterministic: no random state.
"""
from __future__ import annotations

import numpy as np

from ._gaussian import floor_eigenvalues

__all__ = ["phase_bin_labels", "phase_bin_mixture"]


def phase_bin_labels(X, n_bins, feature=0):
    """Bin index of every row of ``X``: K equal-count bins in the order of ``X[:, feature]``.

    Rows are ranked by ``X[:, feature]`` (ties in row order, a stable sort) and the ranks are
    split into ``n_bins`` consecutive groups whose sizes differ by at most one (the first
    ``n_samples % n_bins`` bins get the extra row).

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    n_bins : int
        K, at most ``n_samples``.
    feature : int, default=0
        Column that orders the rows (the phase of ``[s, f]`` samples).

    Returns
    -------
    ndarray of int, shape (n_samples,)
        Bin of each row, 0 for the smallest values of ``X[:, feature]``.
    """
    n_samples = X.shape[0]
    order = np.argsort(X[:, feature], kind="stable")
    labels = np.empty(n_samples, dtype=int)
    for k, rows in enumerate(np.array_split(order, n_bins)):
        labels[rows] = k
    return labels


def phase_bin_mixture(X, n_components, *, feature=0, reg=1e-6, reg_mode="clip"):
    """Initial mixture parameters from :func:`phase_bin_labels`.

    ``pi_k`` is the bin's share of the rows, ``mu_k`` its mean and ``Sigma_k`` its scatter
    about that mean (biased, as the EM M-step), floored: eigenvalues clipped at ``reg``
    ("clip") or ``reg`` added to the diagonal ("add").

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
        Positive samples (standardised coordinates when called by PNGaussianMixture).
    n_components : int
        K, at most ``n_samples``.
    feature : int, default=0
        Column binned (the phase).
    reg : float, default=1e-6
        Eigenvalue floor, in the units of ``X``.
    reg_mode : {"clip", "add"}, default="clip"

    Returns
    -------
    weights : ndarray of shape (n_components,)
    means : ndarray of shape (n_components, n_features)
    covariances : ndarray of shape (n_components, n_features, n_features)
    """
    labels = phase_bin_labels(X, n_components, feature)
    n_samples, n_features = X.shape
    weights = np.empty(n_components)
    means = np.empty((n_components, n_features))
    scatter = np.empty((n_components, n_features, n_features))
    for k in range(n_components):
        rows = X[labels == k]
        weights[k] = rows.shape[0] / n_samples
        means[k] = rows.mean(axis=0)
        diff = rows - means[k]
        scatter[k] = diff.T @ diff / rows.shape[0]
    if reg_mode == "clip":
        covariances = floor_eigenvalues(scatter, reg)
    else:
        covariances = scatter + reg * np.eye(n_features)
    return weights, means, covariances
