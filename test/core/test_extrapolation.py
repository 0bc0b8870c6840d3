"""Tests of pndmp_core.extrapolation: the log-Euclidean chart and the lambda path."""
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.linalg import expm, logm

from pndmp_core.extrapolation import (
    LambdaPath,
    MixtureParams,
    from_chart,
    sym_expm,
    sym_logm,
    to_chart,
)


def random_params(rng, n_components=3, n_features=3):
    w = rng.dirichlet(np.ones(n_components))
    mu = rng.normal(size=(n_components, n_features))
    A = rng.normal(size=(n_components, n_features, n_features))
    cov = A @ np.swapaxes(A, 1, 2) + 0.1 * np.eye(n_features)
    return MixtureParams(w, mu, cov)


def test_sym_logm_matches_scipy_logm():
    rng = np.random.default_rng(0)
    p = random_params(rng)
    for c in p.covariances:
        assert_allclose(sym_logm(c), logm(c).real, rtol=1e-10, atol=1e-12)


def test_sym_expm_matches_scipy_expm():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(4, 4))
    S = 0.5 * (A + A.T)
    assert_allclose(sym_expm(S), expm(S), rtol=1e-10, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k=st.integers(1, 5), f=st.integers(1, 4))
def test_chart_round_trip(seed, k, f):
    p = random_params(np.random.default_rng(seed), k, f)
    q = from_chart(to_chart(p))
    assert_allclose(q.weights, p.weights, rtol=1e-10)
    assert_allclose(q.means, p.means, rtol=0, atol=0)
    assert_allclose(q.covariances, p.covariances, rtol=1e-8, atol=1e-10)


def make_path(seed=0, grid=(0.0, 0.2, 0.4), max_negative_weight=2.0):
    rng = np.random.default_rng(seed)
    params = [random_params(rng) for _ in grid]
    return LambdaPath(np.array(grid), params, center=rng.normal(size=3),
                      scale=rng.uniform(0.5, 2.0, size=3),
                      max_negative_weight=max_negative_weight)


def test_path_at_grid_points_returns_the_trained_parameters():
    path = make_path()
    for lam, p in zip(path.negative_weights, path.params):
        q = path.standardised_at(float(lam))
        assert_allclose(q.means, p.means, rtol=0, atol=0)
        assert_allclose(q.covariances, p.covariances, rtol=0, atol=0)


def test_path_interpolation_is_linear_in_the_chart():
    path = make_path()
    q = path.standardised_at(0.1)
    a, b = to_chart(path.params[0]), to_chart(path.params[1])
    expected = from_chart(tuple(0.5 * x + 0.5 * y for x, y in zip(a, b)))
    assert_allclose(q.means, expected.means, rtol=1e-12)
    assert_allclose(q.covariances, expected.covariances, rtol=1e-12)
    assert_allclose(q.weights, expected.weights, rtol=1e-12)


def test_path_extrapolates_along_the_last_segment():
    path = make_path()
    # at lambda = 0.6 the chart is phi_2 + (phi_2 - phi_1)
    q = path.standardised_at(0.6)
    assert_allclose(q.means, 2 * path.params[2].means - path.params[1].means, rtol=1e-12)


def test_path_data_units_mapping():
    path = make_path()
    p = path.params[1]
    q = path.at(0.2)
    assert_allclose(q.means, path.center + p.means * path.scale)
    assert_allclose(q.covariances, p.covariances * np.outer(path.scale, path.scale))


def test_path_is_continuous_in_lambda():
    # a realistic path: parameters that drift smoothly away from the lambda = 0 fit
    rng = np.random.default_rng(3)
    base = random_params(rng)
    params = []
    for i in range(3):
        A = np.eye(3) + 0.1 * i * rng.normal(size=(3, 3))
        params.append(MixtureParams(base.weights, base.means + 0.3 * i * rng.normal(size=(3, 3)),
                                    A @ base.covariances @ A.T))
    path = LambdaPath(np.array([0.0, 0.2, 0.4]), params, np.zeros(3), np.ones(3))
    lams = np.linspace(0, 2.0, 401)
    means = np.array([path.standardised_at(float(x)).means for x in lams])
    covs = np.array([path.at(float(x)).covariances for x in lams])
    step = lams[1] - lams[0]
    # Lipschitz-like bound between neighbouring lambdas: no jump larger than a few times the
    # largest slope of the chart segments (here the means are linear, so the bound is tight)
    slopes = [np.abs(path.params[i + 1].means - path.params[i].means).max() / 0.2
              for i in range(2)]
    assert np.abs(np.diff(means, axis=0)).max() <= max(slopes) * step * (1 + 1e-9)
    assert np.all(np.linalg.eigvalsh(covs) > 0)


def test_path_rejects_negative_and_too_large_lambda():
    path = make_path()
    msg = "negative_weight must be in [0, inf), got -0.1."
    with pytest.raises(ValueError, match=re.escape(msg)):
        path.at(-0.1)
    msg = ("negative_weight must be in [0, 2] (the extrapolation limit max_negative_weight), "
           "got 2.5.")
    with pytest.raises(ValueError, match=re.escape(msg)):
        path.at(2.5)


def test_path_rejects_a_bad_grid():
    rng = np.random.default_rng(0)
    params = [random_params(rng) for _ in range(2)]
    msg = "negative_weights must start at 0 and increase strictly, got [0.1, 0.2]."
    with pytest.raises(ValueError, match=re.escape(msg)):
        LambdaPath(np.array([0.1, 0.2]), params, np.zeros(3), np.ones(3))


def test_path_dict_round_trip_is_exact():
    path = make_path()
    again = LambdaPath.from_dict(path.to_dict())
    for lam in (0.0, 0.13, 0.4, 1.7):
        a, b = path.at(lam), again.at(lam)
        assert np.array_equal(a.means, b.means)
        assert np.array_equal(a.covariances, b.covariances)
        assert np.array_equal(a.weights, b.weights)
