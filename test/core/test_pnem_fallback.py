"""Tests of PNEM's gradient fallback (``gradient_fallback=True``): the means-only step taken
when the safeguarded M-step is not an ascent direction."""
import re
import warnings

import numpy as np
import pytest
import scipy.special
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from pndmp_core.mixture import PNGaussianMixture, log_gaussian_density
from pndmp_core.mixture._mstep import gradient_mean_step


def objective(U, V, lam, w, mu, cov):
    def log_p(X):
        return scipy.special.logsumexp(log_gaussian_density(X, mu, cov) + np.log(w), axis=1)
    return np.mean(log_p(U)) - lam * np.mean(log_p(V))


def responsibilities(X, w, mu, cov):
    lj = log_gaussian_density(X, mu, cov) + np.log(w)
    return np.exp(lj - scipy.special.logsumexp(lj, axis=1, keepdims=True))


def problem(seed, n_components=3, n_features=2):
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(120, n_features)) + rng.choice([-3.0, 0.0, 3.0], size=(120, 1))
    V = rng.normal(size=(40, n_features)) * 0.7 + 1.0
    w = rng.dirichlet(np.ones(n_components) * 5)
    mu = rng.normal(size=(n_components, n_features)) * 2
    a = rng.normal(size=(n_components, n_features, n_features))
    cov = a @ np.swapaxes(a, 1, 2) / n_features + 0.5 * np.eye(n_features)
    return U, V, w, mu, cov


def test_at_zero_negative_weight_it_is_the_em_mean_update():
    U, V, w, mu, cov = problem(0)
    r = responsibilities(U, w, mu, cov)
    expected = (r.T @ U) / r.sum(axis=0)[:, None]
    got = gradient_mean_step(U, r, V[:0], None, 0.0, mu)
    assert_allclose(got, expected, rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_step_is_an_ascent_direction_by_finite_differences(seed):
    U, V, w, mu, cov = problem(seed)
    lam = 0.6
    step = gradient_mean_step(U, responsibilities(U, w, mu, cov), V,
                              responsibilities(V, w, mu, cov), lam, mu) - mu
    h = 1e-6
    grad = np.zeros_like(mu)
    for k in range(mu.shape[0]):
        for f in range(mu.shape[1]):
            e = np.zeros_like(mu)
            e[k, f] = h
            grad[k, f] = (objective(U, V, lam, w, mu + e, cov)
                          - objective(U, V, lam, w, mu - e, cov)) / (2 * h)
    # d_k = Sigma_k grad_k / N_k^+ : positive inner product with the gradient
    assert np.sum(grad * step) > 0
    # and the closed form: Sigma_k^-1 d_k N_k^+ equals the gradient
    n_pos = responsibilities(U, w, mu, cov).sum(axis=0) / len(U)
    implied = np.einsum("kfg,kg->kf", np.linalg.inv(cov), step) * n_pos[:, None]
    assert_allclose(implied, grad, rtol=1e-5, atol=1e-8)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), lam=st.floats(0.05, 0.9), k=st.integers(1, 4),
       cap=st.sampled_from([0.25, None]))
def test_fallback_only_adds_ascent_steps(seed, lam, k, cap):
    # Both runs are identical until the plain run stalls; the fallback run then continues
    # with accepted (non-decreasing) steps, so it ends at least as high.
    U, V, *_ = problem(seed, n_components=k)
    kw = dict(negative_weight=lam, covariance_cap=cap, random_state=seed, max_iter=60)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = PNGaussianMixture(k, **kw).fit(U, V)
        fb = PNGaussianMixture(k, gradient_fallback=True, **kw).fit(U, V)
    h = np.array(fb.objective_history_)
    assert np.all(np.diff(h) >= -1e-12 * max(1.0, np.abs(h).max()))
    assert fb.lower_bound_ >= plain.lower_bound_ - 1e-10 * max(1.0, abs(plain.lower_bound_))
    assert fb.n_iter_ >= plain.n_iter_
    assert np.all(np.linalg.eigvalsh(fb.covariances_) > 0)
    assert_allclose(fb.weights_.sum(), 1.0, rtol=1e-12)
    if not plain.stalled_:
        assert fb.n_fallback_steps_ == 0


def test_fallback_respects_the_trust_region():
    U, V, w, mu, cov = problem(3)
    ref = PNGaussianMixture(3, random_state=3, standardize=False).fit(U)
    kappa = 0.5
    m = PNGaussianMixture(3, negative_weight=0.8, gradient_fallback=True, trust_region=kappa,
                          standardize=False, covariance_cap=None, random_state=3,
                          trust_region_reference=(ref.weights_, ref.means_, ref.covariances_),
                          weights_init=ref.weights_, means_init=ref.means_,
                          covariances_init=ref.covariances_).fit(U, V)
    d = m.means_ - ref.means_
    maha = np.sqrt(np.einsum("kf,kfg,kg->k", d, np.linalg.inv(ref.covariances_), d))
    assert np.all(maha <= kappa * (1 + 1e-9))


def test_a_stall_in_the_weights_stays_a_stall():
    # The method's two-cluster case: the failing direction is in the weights (the mass floor
    # pushes pi_2 back up), the means already sit at their clusters' centres, so the means-only
    # fallback has nothing (above tol) to add and the stall is still reported.
    z = np.sqrt(2) * scipy.special.erfinv(np.linspace(-0.98, 0.98, 50))[:, None]
    U = np.concatenate([z - 4.0, z + 4.0])
    V = z + 4.0
    init = dict(weights_init=[0.9, 0.1], means_init=[[-4.0], [4.0]],
                covariances_init=[[[1.0]], [[1.0]]])
    m = PNGaussianMixture(2, negative_weight=0.6, standardize=False, gradient_fallback=True,
                          **init).fit(U, V)
    assert m.stalled_ and not m.converged_
    assert_allclose(m.weights_, [0.9, 0.1], rtol=1e-12)
    assert_allclose(m.means_.ravel(), [-4.0, 4.0], atol=1e-5)


def test_gradient_fallback_must_be_a_bool():
    with pytest.raises(TypeError, match=re.escape("gradient_fallback must be a bool, got 1.")):
        PNGaussianMixture(1, gradient_fallback=1).fit(np.zeros((3, 1)) + [[0.0], [1], [2]])
