"""PNKmeans: Lloyd iterations with signed sample weights (docs/method.md, section 5.2).

Positives ``u_i`` carry ``a_i = 1/N_U``, negatives ``v_j`` carry ``b_j = -lambda/N_V``. Each
point goes to its nearest centre; a centre moves to the signed weighted mean of its cluster
with the PNEM mass floor ``lambda_k = min(lambda, (1 - rho) N_k^+ / N_k^-)``. The objective
``J = sum_i a_i ||u_i - c||^2 + sum_j b_j ||v_j - c||^2`` is recorded but is not monotone
(a negative lowers J most at its *farthest* centre), so the loop ends on an unchanged
assignment, on a repeated one (a cycle, reported) or at ``max_iter``.
"""
from __future__ import annotations

import logging
import numbers

import numpy as np

from ..validation import (check_array, check_is_fitted, check_random_state, check_scalar,
                          check_shape)
from ._mstep import POSITIVE_MASS_THRESHOLD, estimate_signed_parameters

__all__ = ["PNKMeans", "initial_mixture", "kmeans_plusplus", "pn_kmeans"]

logger = logging.getLogger(__name__)


def _sq_distances(X, centres):
    """Squared Euclidean distances, shape (n_samples, n_clusters), loop over clusters only."""
    out = np.empty((X.shape[0], centres.shape[0]))
    for k in range(centres.shape[0]):
        diff = X - centres[k]
        out[:, k] = np.einsum("ij,ij->i", diff, diff)
    return out


def kmeans_plusplus(X, n_clusters, random_state=None):
    """Greedy k-means++ seeding (Arthur & Vassilvitskii 2007) on the rows of ``X``.

    Each step draws ``2 + int(log n_clusters)`` candidates with probability proportional to
    the squared distance to the nearest chosen centre and keeps the one that lowers the
    potential most (the variant scikit-learn uses).

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    n_clusters : int
    random_state : None, int or numpy Generator

    Returns
    -------
    centres : ndarray of shape (n_clusters, n_features)
        Rows of ``X`` (copies).
    """
    rng = check_random_state(random_state)
    n_samples = X.shape[0]
    n_trials = 2 + int(np.log(n_clusters))
    idx = [int(rng.integers(n_samples))]
    closest = _sq_distances(X, X[idx])[:, 0]
    for _ in range(1, n_clusters):
        pot = closest.sum()
        if pot <= 0:  # all remaining points coincide with a centre
            cand = rng.integers(n_samples, size=n_trials)
        else:
            cum = np.cumsum(closest)
            cand = np.searchsorted(cum, rng.random(n_trials) * cum[-1], side="right")
            cand = np.minimum(cand, n_samples - 1)
        d_cand = np.minimum(closest[:, None], _sq_distances(X, X[cand]))
        best = int(np.argmin(d_cand.sum(axis=0)))
        idx.append(int(cand[best]))
        closest = d_cand[:, best]
    return X[idx].copy()


def _signed_centres(U, V, labels_u, labels_v, centres, negative_weight, mass_floor):
    """Signed weighted means with the mass floor; clusters without positive mass stay put.

    Returns the new centres (K, F), the floored per-cluster weights lambda_k (K,) and the
    positive masses N_k^+ (K,).
    """
    n_clusters, n_features = centres.shape
    n_u = U.shape[0]
    pos_mass = np.bincount(labels_u, minlength=n_clusters) / n_u
    sum_u = np.zeros((n_clusters, n_features))
    np.add.at(sum_u, labels_u, U)
    sum_u /= n_u
    lam_k = np.zeros(n_clusters)
    sum_v = np.zeros((n_clusters, n_features))
    neg_mass = np.zeros(n_clusters)
    if V is not None and V.shape[0] and negative_weight > 0:
        n_v = V.shape[0]
        neg_mass = np.bincount(labels_v, minlength=n_clusters) / n_v
        np.add.at(sum_v, labels_v, V)
        sum_v /= n_v
        with np.errstate(divide="ignore", invalid="ignore"):
            cap = np.where(neg_mass > 0, (1.0 - mass_floor) * pos_mass / neg_mass, np.inf)
        lam_k = np.minimum(negative_weight, cap)
    mass = pos_mass - lam_k * neg_mass
    active = pos_mass >= POSITIVE_MASS_THRESHOLD
    new = centres.copy()
    new[active] = (sum_u[active] - lam_k[active, None] * sum_v[active]) / mass[active, None]
    return new, lam_k, pos_mass


def _signed_objective(U, V, labels_u, labels_v, centres, negative_weight):
    """J with the global weights a_i = 1/N_U, b_j = -lambda/N_V."""
    j = np.mean(np.sum((U - centres[labels_u]) ** 2, axis=1))
    if V is not None and V.shape[0] and negative_weight > 0:
        j -= negative_weight * np.mean(np.sum((V - centres[labels_v]) ** 2, axis=1))
    return float(j)


def pn_kmeans(X_pos, X_neg=None, n_clusters=8, *, negative_weight=0.0, mass_floor=0.5,
              max_iter=300, init="k-means++", random_state=None):
    """PNKmeans clustering of positives (and negatives), docs/method.md, 5.2.

    Parameters
    ----------
    X_pos : array-like of shape (n_pos, n_features)
        Positive points U.
    X_neg : array-like of shape (n_neg, n_features), default=None
        Negative points V (None or empty: plain Lloyd k-means).
    n_clusters : int, default=8
        Number of clusters K (<= n_pos).
    negative_weight : float, default=0.0
        lambda in [0, 1).
    mass_floor : float, default=0.5
        rho in (0, 1]: each cluster keeps ``N_k >= rho N_k^+``.
    max_iter : int, default=300
        Maximum number of Lloyd iterations.
    init : "k-means++" or array-like of shape (n_clusters, n_features), default="k-means++"
        Initial centres; k-means++ runs on the positives only.
    random_state : None, int or numpy Generator
        Seed of the k-means++ draw.

    Returns
    -------
    result : dict
        ``centres`` (K, F); ``labels_pos`` (n_pos,); ``labels_neg`` (n_neg,); ``n_iter``
        (number of assignment steps whose centres were updated); ``cycled`` (an assignment
        repeated a non-immediately-preceding one); ``converged`` (the assignment stopped
        changing); ``objective_history`` (J after each centre update, not monotone);
        ``negative_weights`` (the floored lambda_k of the last update).

    Notes
    -----
    With lambda = 0 this is Lloyd's algorithm and matches scikit-learn's
    ``KMeans(init=centres, n_init=1, algorithm="lloyd", tol=0)`` from data-point centres.
    Empty clusters keep their centre (scikit-learn relocates them instead).
    """
    U = check_array(X_pos, "X_pos", ndim=2)
    n_clusters = check_scalar(n_clusters, "n_clusters", kind=numbers.Integral, low=1)
    V = _check_negatives(X_neg, U.shape[1])
    negative_weight = check_scalar(negative_weight, "negative_weight", low=0.0, high=1.0,
                                   high_closed=False)
    mass_floor = check_scalar(mass_floor, "mass_floor", low=0.0, high=1.0, low_closed=False)
    max_iter = check_scalar(max_iter, "max_iter", kind=numbers.Integral, low=1)
    if n_clusters > U.shape[0]:
        raise ValueError(
            f"n_clusters must be <= the number of positive samples ({U.shape[0]}), "
            f"got {n_clusters}."
        )
    if isinstance(init, str):
        if init != "k-means++":
            raise ValueError(f"init must be 'k-means++' or an array of centres, got {init!r}.")
        centres = kmeans_plusplus(U, n_clusters, random_state)
    else:
        centres = check_array(init, "init", ndim=2)
        check_shape(centres, (n_clusters, U.shape[1]), "init")
    use_neg = V.shape[0] > 0 and negative_weight > 0

    def assign(c):
        lu = np.argmin(_sq_distances(U, c), axis=1)
        lv = np.argmin(_sq_distances(V, c), axis=1) if use_neg else np.zeros(0, dtype=int)
        return lu, lv

    labels_u, labels_v = assign(centres)
    seen = {_key(labels_u, labels_v)}
    history = []
    cycled = converged = False
    lam_k = np.zeros(n_clusters)
    n_iter = 0
    for n_iter in range(1, max_iter + 1):
        centres, lam_k, _ = _signed_centres(U, V, labels_u, labels_v, centres,
                                            negative_weight if use_neg else 0.0, mass_floor)
        history.append(_signed_objective(U, V, labels_u, labels_v, centres,
                                         negative_weight if use_neg else 0.0))
        new_u, new_v = assign(centres)
        if np.array_equal(new_u, labels_u) and np.array_equal(new_v, labels_v):
            converged = True
            break
        key = _key(new_u, new_v)
        labels_u, labels_v = new_u, new_v
        if key in seen:
            cycled = True
            logger.info("pn_kmeans: assignment cycle detected after %d iterations", n_iter)
            break
        seen.add(key)
    return dict(centres=centres, labels_pos=labels_u, labels_neg=labels_v, n_iter=n_iter,
                cycled=cycled, converged=converged, objective_history=history,
                negative_weights=lam_k)


def _key(labels_u, labels_v):
    return labels_u.tobytes() + b"|" + labels_v.tobytes()


def _check_negatives(X_neg, n_features):
    """None or empty -> (0, F); otherwise a 2-D finite array with F columns."""
    if X_neg is None:
        return np.zeros((0, n_features))
    if isinstance(X_neg, (list, tuple)) and len(X_neg) == 0:
        return np.zeros((0, n_features))
    V = check_array(X_neg, "X_neg", ndim=2, min_rows=0)
    if V.shape[0] and V.shape[1] != n_features:
        raise ValueError(
            f"X_neg must have {n_features} features (as X_pos), got {V.shape[1]}."
        )
    if V.shape[0] == 0:
        V = np.zeros((0, n_features))
    return V


def initial_mixture(U, V, labels_u, labels_v, centres, negative_weight, mass_floor, reg, *,
                    covariance_cap=None, reg_mode="clip", negative_covariance="signed"):
    """GMM parameters from a (PN)Kmeans partition (docs/method.md, 5.3).

    The signed M-step of PNEM with hard (one-hot) responsibilities: ``pi_k`` from the signed
    masses ``N_k^+ - lambda_k N_k^-``, ``mu_k`` the signed cluster mean (the PNKmeans centre
    of a converged partition), ``Sigma_k`` the signed scatter, floored. With
    ``covariance_cap`` given, the cap of PNEM lowers ``lambda_k`` here too (then ``mu_k``
    moves back towards the positive mean). Without it, a cluster whose negatives spread like
    its positives gets a floor-thin initial covariance and an absurd objective (measured: one
    Gaussian, negatives shifted by 1.5 sigma, lambda = 0.45: L = 3.8e5 at the initial
    parameters and PNEM stalled at iteration 0). A cluster without positive mass (below
    ``POSITIVE_MASS_THRESHOLD``) gets its centre, the positives' overall covariance and weight
    ``POSITIVE_MASS_THRESHOLD`` before renormalisation.

    Parameters
    ----------
    U : ndarray of shape (n_pos, n_features)
    V : ndarray of shape (n_neg, n_features)
    labels_u : ndarray of int, shape (n_pos,)
    labels_v : ndarray of int, shape (n_neg,) (may be empty)
    centres : ndarray of shape (n_components, n_features)
    negative_weight, mass_floor, reg : float
    covariance_cap : float or None, default=None
    reg_mode : {"clip", "add"}, default="clip"
    negative_covariance : {"signed", "positive_scatter"}, default="signed"
        See :func:`~pndmp_core.mixture.estimate_signed_parameters`.

    Returns
    -------
    weights (K,), means (K, F), covariances (K, F, F)
    """
    n_clusters, n_features = centres.shape
    resp_u = np.zeros((U.shape[0], n_clusters))
    resp_u[np.arange(U.shape[0]), labels_u] = 1.0
    use_neg = V.shape[0] > 0 and negative_weight > 0 and labels_v.size == V.shape[0]
    resp_v = None
    if use_neg:
        resp_v = np.zeros((V.shape[0], n_clusters))
        resp_v[np.arange(V.shape[0]), labels_v] = 1.0
    overall = np.cov(U, rowvar=False, bias=True).reshape(n_features, n_features)
    previous = (None, centres, np.repeat(overall[None], n_clusters, axis=0))
    (weights, means, covariances), info = estimate_signed_parameters(
        U, resp_u, V, resp_v, negative_weight if use_neg else 0.0, mass_floor=mass_floor,
        covariance_cap=covariance_cap, reg=reg, reg_mode=reg_mode, previous=previous,
        negative_covariance=negative_covariance)
    empty = info["positive_mass"] < POSITIVE_MASS_THRESHOLD
    if np.any(empty):
        weights = np.where(empty, POSITIVE_MASS_THRESHOLD, weights)
        weights = weights / weights.sum()
    return weights, means, covariances


class PNKMeans:
    """Estimator wrapper of :func:`pn_kmeans`.

    Parameters
    ----------
    n_clusters : int, default=8
    negative_weight : float, default=0.0
        lambda in [0, 1).
    mass_floor : float, default=0.5
        rho in (0, 1].
    max_iter : int, default=300
    init : "k-means++" or array-like of shape (n_clusters, n_features), default="k-means++"
    random_state : None, int or numpy Generator

    Attributes
    ----------
    cluster_centers_ : ndarray of shape (n_clusters, n_features)
    labels_ : ndarray of shape (n_pos,)
        Cluster of each positive point.
    labels_neg_ : ndarray of shape (n_neg,)
        Cluster of each negative point (empty without negatives or with lambda = 0).
    n_iter_ : int
    cycled_ : bool
    converged_ : bool
    objective_history_ : list of float
    """

    def __init__(self, n_clusters=8, *, negative_weight=0.0, mass_floor=0.5, max_iter=300,
                 init="k-means++", random_state=None):
        self.n_clusters = n_clusters
        self.negative_weight = negative_weight
        self.mass_floor = mass_floor
        self.max_iter = max_iter
        self.init = init
        self.random_state = random_state

    def fit(self, X_pos, X_neg=None):
        """Cluster; returns self."""
        res = pn_kmeans(X_pos, X_neg, self.n_clusters, negative_weight=self.negative_weight,
                        mass_floor=self.mass_floor, max_iter=self.max_iter, init=self.init,
                        random_state=self.random_state)
        self.cluster_centers_ = res["centres"]
        self.labels_ = res["labels_pos"]
        self.labels_neg_ = res["labels_neg"]
        self.n_iter_ = res["n_iter"]
        self.cycled_ = res["cycled"]
        self.converged_ = res["converged"]
        self.objective_history_ = res["objective_history"]
        return self

    def predict(self, X):
        """Nearest centre of each row of ``X`` of shape (n_samples, n_features)."""
        check_is_fitted(self, "cluster_centers_")
        X = check_array(X, "X", ndim=2)
        check_shape(X, (X.shape[0], self.cluster_centers_.shape[1]), "X")
        return np.argmin(_sq_distances(X, self.cluster_centers_), axis=1)
