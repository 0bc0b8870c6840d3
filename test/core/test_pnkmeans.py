"""Tests of PNKmeans (docs/method.md, 5.2): Lloyd parity, cycles, the mass floor, the GMM init."""
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.cluster import KMeans

from pndmp_core.validation import NotFittedError
from pndmp_core.mixture import PNKMeans, initial_mixture, kmeans_plusplus, pn_kmeans


pytestmark = pytest.mark.usefixtures("one_blas_thread")


def _sklearn_lloyd(X, centres):
    return KMeans(len(centres), init=centres, n_init=1, algorithm="lloyd", tol=0,
                  max_iter=300).fit(X)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_clusters=st.integers(1, 8),
       n_features=st.integers(1, 4))
def test_lambda_zero_equals_sklearn_lloyd(seed, n_clusters, n_features, mixture_factory,
                                          sampler):
    rng = np.random.default_rng(seed)
    X = sampler(rng, *mixture_factory(rng, 4, n_features), 300)
    centres = X[rng.choice(len(X), n_clusters, replace=False)]
    ours = pn_kmeans(X, None, n_clusters, init=centres)
    # Method 5: scikit-learn relocates a cluster that becomes empty, plain Lloyd keeps its centre,
    # so the two agree only on runs where no cluster ever empties (checked iteration by
    # iteration: both are identical up to the first empty cluster).
    for n_iter in range(1, ours["n_iter"] + 1):
        labels = pn_kmeans(X, None, n_clusters, init=centres, max_iter=n_iter)["labels_pos"]
        assume(np.all(np.bincount(labels, minlength=n_clusters) > 0))
    ref = _sklearn_lloyd(X, centres)
    assert ours["converged"] and not ours["cycled"]
    assert_array_equal(ours["labels_pos"], ref.labels_)
    assert_allclose(ours["centres"], ref.cluster_centers_, rtol=1e-10, atol=1e-10)


def test_lambda_zero_equals_sklearn_lloyd_on_letters(letter_b):
    rng = np.random.default_rng(1)
    for k in (3, 6, 10):
        centres = letter_b[rng.choice(len(letter_b), k, replace=False)]
        ours = pn_kmeans(letter_b, None, k, init=centres)
        ref = _sklearn_lloyd(letter_b, centres)
        assert_array_equal(ours["labels_pos"], ref.labels_)
        assert_allclose(ours["centres"], ref.cluster_centers_, rtol=1e-10, atol=1e-10)


def test_negatives_ignored_at_lambda_zero(rng):
    X = rng.normal(size=(100, 2))
    V = rng.normal(size=(20, 2))
    a = pn_kmeans(X, None, 3, random_state=4)
    b = pn_kmeans(X, V, 3, negative_weight=0.0, random_state=4)
    assert_allclose(a["centres"], b["centres"], rtol=0, atol=0)


def test_spec_two_cycle_is_detected():
    # method 5.2: positives {-2.2, -2}, {2, 2.2}, one negative at 0.05, lambda = 0.6
    U = np.array([[-2.2], [-2.0], [2.0], [2.2]])
    V = np.array([[0.05]])
    res = pn_kmeans(U, V, 2, negative_weight=0.6, init=np.array([[-2.1], [2.1]]))
    assert res["cycled"] and not res["converged"]
    assert res["n_iter"] == 2
    # The negative alternates clusters: first the right centre moves out to 4.15, then the
    # left one to -4.25 (mass floor lambda_k = (1 - rho) N+/N- = 0.25, so
    # c = (0.5 ubar - 0.25 v) / 0.25), then the first assignment comes back. A cluster
    # without negatives reports lambda_k = lambda.
    assert_allclose(res["negative_weights"], [0.25, 0.6], rtol=1e-12)
    assert_allclose(res["centres"], [[-4.25], [2.1]], rtol=1e-12)
    assert len(res["objective_history"]) == 2


def test_objective_history_is_the_signed_objective(rng):
    U = rng.normal(size=(60, 2))
    V = rng.normal(size=(15, 2)) + 0.5
    res = pn_kmeans(U, V, 3, negative_weight=0.4, random_state=0, max_iter=1)
    # after one update the labels are those of the seeds; recompute J from scratch
    seeds = kmeans_plusplus(U, 3, random_state=0)
    lu = np.argmin(((U[:, None] - seeds[None]) ** 2).sum(-1), axis=1)
    lv = np.argmin(((V[:, None] - seeds[None]) ** 2).sum(-1), axis=1)
    c = res["centres"]
    j = np.mean(((U - c[lu]) ** 2).sum(1)) - 0.4 * np.mean(((V - c[lv]) ** 2).sum(1))
    assert_allclose(res["objective_history"][0], j, rtol=1e-12)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), lam=st.floats(0.01, 0.95),
       rho=st.floats(0.05, 1.0))
def test_mass_floor_bounds_the_centre_shift(seed, lam, rho):
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(80, 2))
    V = rng.normal(size=(40, 2)) * 0.5 + rng.normal(size=2)
    res = pn_kmeans(U, V, 3, negative_weight=lam, mass_floor=rho, random_state=seed,
                    max_iter=1)
    seeds = kmeans_plusplus(U, 3, random_state=seed)
    lu = np.argmin(((U[:, None] - seeds[None]) ** 2).sum(-1), axis=1)
    lv = np.argmin(((V[:, None] - seeds[None]) ** 2).sum(-1), axis=1)
    for k in range(3):
        if not np.any(lu == k):
            continue
        ubar = U[lu == k].mean(axis=0)
        vbar = V[lv == k].mean(axis=0) if np.any(lv == k) else ubar
        shift = np.linalg.norm(res["centres"][k] - ubar)
        assert shift <= (1 - rho) / rho * np.linalg.norm(ubar - vbar) * (1 + 1e-9) + 1e-12


def test_kmeans_plusplus_picks_distinct_data_points_reproducibly(rng):
    X = rng.normal(size=(200, 3))
    a = kmeans_plusplus(X, 5, random_state=7)
    b = kmeans_plusplus(X, 5, random_state=7)
    assert_allclose(a, b, rtol=0, atol=0)
    rows = [np.flatnonzero((X == c).all(axis=1)) for c in a]
    assert all(len(r) == 1 for r in rows)
    assert len({int(r[0]) for r in rows}) == 5


def test_initial_mixture_at_lambda_zero_is_the_partition_moments(rng):
    X = rng.normal(size=(120, 2))
    res = pn_kmeans(X, None, 3, random_state=0)
    w, mu, cov = initial_mixture(X, np.zeros((0, 2)), res["labels_pos"], res["labels_neg"],
                                 res["centres"], 0.0, 0.5, 1e-6)
    lab = res["labels_pos"]
    assert_allclose(w, np.bincount(lab, minlength=3) / 120, rtol=1e-12)
    assert_allclose(mu, res["centres"], rtol=1e-12, atol=1e-15)
    for k in range(3):
        assert_allclose(cov[k], np.cov(X[lab == k], rowvar=False, bias=True), rtol=1e-10)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), lam=st.floats(0.0, 0.95))
def test_initial_mixture_is_a_valid_mixture(seed, lam):
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(60, 3))
    V = rng.normal(size=(30, 3)) * 0.3
    res = pn_kmeans(U, V, 4, negative_weight=lam, random_state=seed)
    w, mu, cov = initial_mixture(U, V, res["labels_pos"], res["labels_neg"], res["centres"],
                                 lam, 0.5, 1e-6)
    assert_allclose(w.sum(), 1.0, rtol=1e-12)
    assert np.all(w > 0)
    assert np.all(np.linalg.eigvalsh(cov) >= 1e-6 * (1 - 1e-9))


def test_estimator_attributes(rng):
    U = rng.normal(size=(50, 2))
    est = PNKMeans(3, random_state=0).fit(U)
    ref = pn_kmeans(U, None, 3, random_state=0)
    assert_allclose(est.cluster_centers_, ref["centres"], rtol=0, atol=0)
    assert_array_equal(est.labels_, ref["labels_pos"])
    assert est.n_iter_ == ref["n_iter"] and est.cycled_ is False and est.converged_
    assert_array_equal(est.predict(U), est.labels_)
    assert est.objective_history_ == ref["objective_history"]


def test_predict_before_fit_raises():
    msg = ("This PNKMeans instance is not fitted yet; call 'fit' before using this method.")
    with pytest.raises(NotFittedError, match=re.escape(msg)):
        PNKMeans(2).predict(np.zeros((3, 2)))


@pytest.mark.parametrize("kwargs, msg", [
    (dict(n_clusters=11), "n_clusters must be <= the number of positive samples (10), got 11."),
    (dict(negative_weight=1.0), "negative_weight must be in [0, 1), got 1.0."),
    (dict(mass_floor=0.0), "mass_floor must be in (0, 1], got 0.0."),
    (dict(max_iter=0), "max_iter must be in [1, inf), got 0."),
    (dict(init="random"), "init must be 'k-means++' or an array of centres, got 'random'."),
    (dict(init=np.zeros((2, 2))), "init must have shape (3, 2), got (2, 2)."),
    (dict(X_neg=np.zeros((4, 3))), "X_neg must have 2 features (as X_pos), got 3."),
    (dict(X_pos=np.full((10, 2), np.nan)), "X_pos must contain only finite values, got 20 NaN "
                                           "or inf."),
])
def test_error_messages(kwargs, msg):
    args = dict(X_pos=np.arange(20.0).reshape(10, 2), X_neg=None, n_clusters=3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=re.escape(msg)):
        pn_kmeans(**args)


def test_predict_with_wrong_feature_count(rng):
    est = PNKMeans(2, random_state=0).fit(rng.normal(size=(20, 2)))
    with pytest.raises(ValueError, match=re.escape("X must have shape (4, 2), got (4, 3).")):
        est.predict(np.zeros((4, 3)))
