"""Tests of pndmp_core.gmr against closed forms and the `gmr` package."""
import re

import gmr as gmr_pkg
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings, strategies as st
from numpy.testing import assert_allclose

from pndmp_core.gmr import gmr_condition, gmr_predict


def _reference(weights, means, covariances, x, idx_in, idx_out):
    """Conditional mean/covariance at one query from the gmr package's conditioned mixture.

    gmr conditions on idx_in and returns the other variables in increasing order; the
    mixture's total covariance uses the textbook form sum p (C + m m^T) - E E^T.
    """
    model = gmr_pkg.GMM(len(weights), priors=weights, means=means, covariances=covariances)
    cond = model.condition(list(idx_in), x)
    rest = [i for i in range(means.shape[1]) if i not in idx_in]
    order = [rest.index(i) for i in idx_out]
    m = cond.means[:, order]
    c = cond.covariances[:, order][:, :, order]
    mean = cond.priors @ m
    second = np.einsum("k,kab->ab", cond.priors, c + m[:, :, None] * m[:, None, :])
    return mean, second - np.outer(mean, mean)


def test_single_component_equals_gaussian_conditional(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 1, 4)
    X = rng.normal(size=(7, 2))
    idx_in, idx_out = [3, 1], [0, 2]
    mean, c = gmr_predict(w, mu, cov, X, idx_in, idx_out)
    s_ii = cov[0][np.ix_(idx_in, idx_in)]
    s_oi = cov[0][np.ix_(idx_out, idx_in)]
    s_oo = cov[0][np.ix_(idx_out, idx_out)]
    gain = scipy.linalg.solve(s_ii, s_oi.T, assume_a="pos").T
    expected_mean = mu[0, idx_out] + (X - mu[0, idx_in]) @ gain.T
    expected_cov = s_oo - gain @ s_oi.T
    assert_allclose(mean, expected_mean, rtol=1e-12, atol=1e-12)
    assert_allclose(c, np.broadcast_to(expected_cov, c.shape), rtol=1e-12, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_components=st.integers(1, 8),
       n_features=st.integers(2, 5), data=st.data())
def test_agrees_with_gmr_package(seed, n_components, n_features, data, mixture_factory):
    rng = np.random.default_rng(seed)
    w, mu, cov = mixture_factory(rng, n_components, n_features)
    perm = data.draw(st.permutations(range(n_features)))
    n_in = data.draw(st.integers(1, n_features - 1))
    idx_in, idx_out = list(perm[:n_in]), list(perm[n_in:])
    X = mu[rng.integers(n_components, size=5)][:, idx_in] + rng.normal(size=(5, n_in))
    mean, c = gmr_predict(w, mu, cov, X, idx_in, idx_out)
    model = gmr_pkg.GMM(n_components, priors=w, means=mu, covariances=cov)
    rest = sorted(set(range(n_features)) - set(idx_in))
    pkg_mean = model.predict(idx_in, X)[:, [rest.index(i) for i in idx_out]]
    assert_allclose(mean, pkg_mean, rtol=1e-10, atol=1e-10)
    for i in range(X.shape[0]):
        ref_mean, ref_cov = _reference(w, mu, cov, X[i], idx_in, idx_out)
        assert_allclose(mean[i], ref_mean, rtol=1e-10, atol=1e-10)
        assert_allclose(c[i], ref_cov, rtol=1e-10, atol=1e-10)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_components=st.integers(1, 10),
       n_features=st.integers(2, 5), data=st.data())
def test_shapes_and_psd_for_any_split(seed, n_components, n_features, data, mixture_factory):
    rng = np.random.default_rng(seed)
    w, mu, cov = mixture_factory(rng, n_components, n_features)
    idx_in = data.draw(st.lists(st.integers(0, n_features - 1), min_size=1,
                                max_size=n_features - 1, unique=True))
    rest = [i for i in range(n_features) if i not in idx_in]
    idx_out = data.draw(st.permutations(rest))
    n = data.draw(st.integers(1, 30))
    X = 4.0 * rng.normal(size=(n, len(idx_in)))
    mean, c = gmr_predict(w, mu, cov, X, idx_in, idx_out)
    assert mean.shape == (n, len(idx_out))
    assert c.shape == (n, len(idx_out), len(idx_out))
    assert_allclose(c, c.transpose(0, 2, 1), rtol=0, atol=1e-12)
    eig = np.linalg.eigvalsh(c)
    assert np.all(eig >= -1e-12 * np.abs(eig).max(axis=1, keepdims=True))


def test_default_outputs_are_the_complement(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 3, 4)
    X = rng.normal(size=(6, 1))
    a = gmr_predict(w, mu, cov, X, [2])
    b = gmr_predict(w, mu, cov, X, [2], [0, 1, 3])
    assert_allclose(a[0], b[0], rtol=0, atol=0)
    assert_allclose(a[1], b[1], rtol=0, atol=0)


def test_list_and_array_inputs_agree(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 3, 3)
    X = rng.normal(size=(5, 1))
    a = gmr_predict(w, mu, cov, X, [0], [1, 2])
    b = gmr_predict(w.tolist(), mu.tolist(), cov.tolist(), X.tolist(), (0,), (1, 2))
    c = gmr_predict(w, mu, cov, X[:, 0], 0, np.array([1, 2]))
    for other in (b, c):
        assert_allclose(other[0], a[0], rtol=0, atol=0)
        assert_allclose(other[1], a[1], rtol=0, atol=0)


def test_conditioner_reuse_matches_one_shot(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 4, 3)
    X = rng.normal(size=(9, 1))
    cond = gmr_condition(w, mu, cov, [0], [1, 2])
    mean, c = cond.predict(X)
    ref = gmr_predict(w, mu, cov, X, [0], [1, 2])
    assert_allclose(mean, ref[0], rtol=0, atol=0)
    assert_allclose(c, ref[1], rtol=0, atol=0)
    assert_allclose(cond.predict(X, return_covariance=False), mean, rtol=0, atol=0)
    assert_allclose(cond.responsibilities(X).sum(axis=1), 1.0, rtol=1e-14)


def test_far_query_is_finite_and_follows_the_dominant_component():
    # Both log-densities are below -1e5: a density-space implementation underflows to 0/0.
    w = np.array([0.5, 0.5])
    mu = np.array([[0.0, 0.0], [1.0, 5.0]])
    cov = np.array([[[1.0, 0.3], [0.3, 1.0]], [[1.0, -0.3], [-0.3, 2.0]]])
    X = np.array([[600.0]])
    mean, c = gmr_predict(w, mu, cov, X, [0], [1])
    # component 1 is closer to 600, so it takes all the responsibility
    assert_allclose(mean, [[5.0 - 0.3 * 599.0]], rtol=1e-12)
    assert_allclose(c, [[[2.0 - 0.09]]], rtol=1e-12)


def test_zero_weight_component_is_ignored(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 3, 3)
    w0 = np.array([w[0], w[1], 0.0])
    X = rng.normal(size=(4, 1))
    a = gmr_predict(w0, mu, cov, X, [0], [1, 2])
    b = gmr_predict(w0[:2], mu[:2], cov[:2], X, [0], [1, 2])
    assert_allclose(a[0], b[0], rtol=1e-13, atol=1e-14)
    assert_allclose(a[1], b[1], rtol=1e-13, atol=1e-14)


_W = np.array([0.4, 0.6])
_MU = np.zeros((2, 3))
_COV = np.stack([np.eye(3)] * 2)


@pytest.mark.parametrize("kwargs, msg", [
    (dict(weights=[1.0]), "weights must have shape (2,), got (1,)."),
    (dict(weights=[-0.5, 1.5]), "weights must be non-negative with a positive sum, got "
                                "[-0.5, 1.5]."),
    (dict(weights=[0.0, 0.0]), "weights must be non-negative with a positive sum, got "
                               "[0.0, 0.0]."),
    (dict(covariances=np.ones((2, 3, 2))), "covariances must have shape (2, 3, 3), got "
                                           "(2, 3, 2)."),
    (dict(means=np.zeros(3)), "means must be a 2-D array, got shape (3,)."),
    (dict(means=np.full((2, 3), np.nan)), "means must contain only finite values, got 6 NaN "
                                          "or inf."),
    (dict(input_indices=[3]), "input_indices must be in [0, 2], got [3]."),
    (dict(input_indices=[-1]), "input_indices must be in [0, 2], got [-1]."),
    (dict(input_indices=[0, 0]), "input_indices must not repeat an index, got [0, 0]."),
    (dict(input_indices=[]), "input_indices must be a non-empty 1-D list of integers, got []."),
    (dict(input_indices=[0.5]), "input_indices must be a non-empty 1-D list of integers, got "
                                "[0.5]."),
    (dict(output_indices=[0, 1]), "input_indices and output_indices must be disjoint, got "
                                  "both containing [0]."),
    (dict(input_indices=[0, 1, 2], output_indices=None, X_in=np.zeros((1, 3))),
     "output_indices must be non-empty; input_indices covers all 3 features."),
    (dict(X_in=np.zeros((4, 2))), "X_in must have 1 columns (one per input index), got 2."),
    (dict(X_in=np.zeros((2, 2, 1))), "X_in must be a 2-D array, got shape (2, 2, 1)."),
    (dict(X_in=[[np.inf]]), "X_in must contain only finite values, got 1 NaN or inf."),
    (dict(covariances=np.stack([np.eye(3), -np.eye(3)])),
     "covariances must have a positive definite input block for every component; raise the "
     "eigenvalue floor of the mixture."),
])
def test_error_messages(kwargs, msg):
    args = dict(weights=_W, means=_MU, covariances=_COV, X_in=np.zeros((4, 1)),
                input_indices=[0], output_indices=[1, 2])
    args.update(kwargs)
    with pytest.raises(ValueError, match=re.escape(msg)):
        gmr_predict(**args)


def test_blocked_prediction_of_many_queries_matches_small_batches(rng, mixture_factory):
    w, mu, cov = mixture_factory(rng, 5, 3)
    X = 3.0 * rng.normal(size=(5000, 1))              # more than one block of queries
    cond = gmr_condition(w, mu, cov, [0], [1, 2])
    mean, c = cond.predict(X)
    pieces = [cond.predict(X[i:i + 700]) for i in range(0, 5000, 700)]
    assert_allclose(mean, np.concatenate([p[0] for p in pieces]), rtol=1e-14, atol=1e-14)
    assert_allclose(c, np.concatenate([p[1] for p in pieces]), rtol=1e-14, atol=1e-14)
    pkg = gmr_pkg.GMM(5, priors=w, means=mu, covariances=cov).predict([0], X)
    assert_allclose(mean, pkg, rtol=1e-10, atol=1e-10)


def test_responsibilities_of_rows_without_weight_are_uniform_not_nan():
    """log-sum-exp over components where every term is -inf gives uniform responsibilities."""
    from scipy.special import logsumexp

    from pndmp_core.gmr import GMRConditioner

    means_in = np.array([[0.0], [1.0]])
    prec = np.ones((2, 1, 1))
    coef = np.zeros((2, 1, 1))
    cov = np.ones((2, 1, 1))
    means_out = np.zeros((2, 1))
    x = np.array([[0.2], [3.0]])
    dead = GMRConditioner(np.array([-np.inf, -np.inf]), means_in, means_out, prec, coef, cov)
    np.testing.assert_array_equal(dead.responsibilities(x), np.full((2, 2), 0.5))
    live = GMRConditioner(np.log([0.3, 0.7]), means_in, means_out, prec, coef, cov)
    log_joint = np.log([0.3, 0.7])[:, None] - 0.5 * (x[:, 0][None, :] - means_in) ** 2
    expected = np.exp(log_joint - logsumexp(log_joint, axis=0)).T
    np.testing.assert_allclose(live.responsibilities(x), expected, rtol=1e-12)
