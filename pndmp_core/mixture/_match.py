"""Matching the components of two mixtures (docs/method.md, 4.5 and 6.1).

Used by the PNEM trust region (to pair each component with its lambda = 0 counterpart) and by
the lambda continuation (to keep component k meaning the same thing along the path).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ._gaussian import precision_cholesky

__all__ = ["match_components", "symmetric_kl"]


def symmetric_kl(means_a, covariances_a, means_b, covariances_b):
    """Symmetric Kullback-Leibler divergence ``KL(a||b) + KL(b||a)`` between all pairs.

    Parameters
    ----------
    means_a : ndarray of shape (K_a, n_features)
    covariances_a : ndarray of shape (K_a, n_features, n_features)
    means_b : ndarray of shape (K_b, n_features)
    covariances_b : ndarray of shape (K_b, n_features, n_features)

    Returns
    -------
    ndarray of shape (K_a, K_b)
        ``1/2 [tr(Sb^-1 Sa) + tr(Sa^-1 Sb) + d^T (Sa^-1 + Sb^-1) d] - F`` with ``d = ma - mb``
        (the log-determinants cancel in the symmetric sum).
    """
    n_features = means_a.shape[1]
    prec_a = precision_cholesky(covariances_a)        # Sigma^-1 = P P^T
    prec_b = precision_cholesky(covariances_b)
    inv_a = prec_a @ np.swapaxes(prec_a, 1, 2)
    inv_b = prec_b @ np.swapaxes(prec_b, 1, 2)
    tr_ba = np.einsum("lij,kji->kl", inv_b, covariances_a)    # tr(Sb^-1 Sa)
    tr_ab = np.einsum("kij,lji->kl", inv_a, covariances_b)    # tr(Sa^-1 Sb)
    d = means_a[:, None, :] - means_b[None, :, :]              # (K_a, K_b, F)
    maha = (np.einsum("kli,kij,klj->kl", d, inv_a, d)
            + np.einsum("kli,lij,klj->kl", d, inv_b, d))
    return 0.5 * (tr_ba + tr_ab + maha) - n_features


def match_components(params_a, params_b):
    """Permutation of the components of ``b`` that best matches those of ``a``.

    Hungarian assignment (:func:`scipy.optimize.linear_sum_assignment`) on the symmetric KL
    divergence between component Gaussians (weights are not used).

    Parameters
    ----------
    params_a, params_b : tuple (weights, means, covariances)
        Mixtures with the same number of components and features, shapes (K,), (K, F),
        (K, F, F).

    Returns
    -------
    perm : ndarray of shape (K,)
        Component ``perm[k]`` of ``b`` is matched to component ``k`` of ``a``, so that
        ``means_b[perm]`` lines up with ``means_a``.
    """
    _, means_a, cov_a = params_a
    _, means_b, cov_b = params_b
    cost = symmetric_kl(np.asarray(means_a, float), np.asarray(cov_a, float),
                        np.asarray(means_b, float), np.asarray(cov_b, float))
    rows, cols = linear_sum_assignment(cost)
    perm = np.empty(len(rows), dtype=int)
    perm[rows] = cols
    return perm
