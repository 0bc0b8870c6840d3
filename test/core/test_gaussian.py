"""Tests of pndmp_core.mixture._gaussian against scipy and closed forms."""
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numpy.testing import assert_allclose
from scipy.stats import multivariate_normal

from pndmp_core.mixture import (Standardizer, floor_eigenvalues, log_gaussian_density,
                                precision_cholesky)


@pytest.mark.parametrize("n_components, n_features", [(1, 1), (3, 2), (5, 4)])
def test_log_density_matches_scipy(rng, mixture_factory, n_components, n_features):
    _, means, covs = mixture_factory(rng, n_components, n_features)
    X = 2.0 * rng.normal(size=(50, n_features))
    got = log_gaussian_density(X, means, covs)
    expected = np.column_stack([multivariate_normal(m, c).logpdf(X).reshape(-1)
                                for m, c in zip(means, covs)])
    assert got.shape == (50, n_components)
    assert_allclose(got, expected, rtol=1e-12, atol=1e-10)


def test_log_density_same_for_any_memory_layout(rng, mixture_factory):
    _, means, covs = mixture_factory(rng, 3, 3)
    X = rng.normal(size=(40, 3))
    a = log_gaussian_density(X, means, covs)
    b = log_gaussian_density(np.asfortranarray(X), means, covs)
    c = log_gaussian_density(X, means, prec_chol=precision_cholesky(covs))
    assert_allclose(a, b, rtol=1e-14, atol=1e-14)
    assert_allclose(a, c, rtol=0, atol=0)


def test_precision_cholesky_inverts_the_covariance(rng, mixture_factory):
    _, _, covs = mixture_factory(rng, 4, 3)
    prec = precision_cholesky(covs)
    assert_allclose(np.triu(prec), prec, rtol=0, atol=0)
    eye = prec @ np.swapaxes(prec, 1, 2) @ covs
    assert_allclose(eye, np.broadcast_to(np.eye(3), eye.shape), atol=1e-12)


def test_not_positive_definite_message():
    msg = ("covariances must be positive definite; the fit produced an ill-defined covariance "
           "(for instance from singleton or collapsed samples). Decrease n_components, drop "
           "duplicate samples or increase reg.")
    with pytest.raises(ValueError, match=re.escape(msg)):
        precision_cholesky(np.array([[[1.0, 2.0], [2.0, 1.0]]]))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_features=st.integers(1, 5),
       floor=st.floats(1e-8, 1.0))
def test_floor_eigenvalues_clips_and_keeps_the_rest(seed, n_features, floor):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(4, n_features, n_features))
    sym = a + np.swapaxes(a, 1, 2)                       # indefinite in general
    out = floor_eigenvalues(sym, floor)
    assert_allclose(out, np.swapaxes(out, 1, 2), rtol=0, atol=0)
    vals, vecs = np.linalg.eigh(sym)
    expected = (vecs * np.maximum(vals, floor)[:, None, :]) @ np.swapaxes(vecs, 1, 2)
    assert_allclose(out, expected, rtol=1e-12, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(out) >= floor * (1 - 1e-9) - 1e-12)


def test_floor_eigenvalues_leaves_well_conditioned_matrices_unchanged(rng, mixture_factory):
    _, _, covs = mixture_factory(rng, 3, 3)
    out = floor_eigenvalues(covs, 1e-6)
    assert_allclose(out, 0.5 * (covs + np.swapaxes(covs, 1, 2)), rtol=0, atol=0)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), log_scale=st.floats(-3, 3))
def test_standardizer_maps_densities_with_the_log_jacobian(seed, log_scale, mixture_factory):
    rng = np.random.default_rng(seed)
    w, mu, cov = mixture_factory(rng, 2, 3)
    X = rng.normal(size=(30, 3)) * (10.0 ** log_scale) * np.array([1.0, 3.0, 0.5]) + 7.0
    std = Standardizer.fit(X)
    assert_allclose(std.transform(X).mean(axis=0), 0.0, atol=1e-9)
    assert_allclose(std.transform(X).std(axis=0), 1.0, rtol=1e-9)
    w_d, mu_d, cov_d = std.params_to_data(w, mu, cov)
    back = std.params_to_standard(w_d, mu_d, cov_d)
    for a, b in zip(back, (w, mu, cov)):
        assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    log_std = log_gaussian_density(std.transform(X), mu, cov)
    log_data = log_gaussian_density(X, mu_d, cov_d)
    assert_allclose(log_data, log_std + std.log_jacobian, rtol=1e-10, atol=1e-9)


def test_standardizer_keeps_constant_features_unscaled():
    X = np.column_stack([np.arange(5.0), np.full(5, 2.0)])
    std = Standardizer.fit(X)
    assert_allclose(std.scale[1], 1.0, rtol=0)
    assert_allclose(std.transform(X)[:, 1], 0.0, atol=0)
