"""Tests of PNGaussianMixture (docs/method.md, sections 3 and 4)."""
import re
import warnings

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings, strategies as st
from threadpoolctl import threadpool_limits
from numpy.testing import assert_allclose
from scipy.optimize import brentq
from scipy.special import logsumexp
from scipy.stats import multivariate_normal
from sklearn.mixture import GaussianMixture

from pndmp_core.validation import NotFittedError
from pndmp_core.mixture import (ConvergenceWarning, PNGaussianMixture,
                                estimate_signed_parameters, match_components)


@pytest.fixture(autouse=True)
def _one_blas_thread():
    """One BLAS/OpenMP thread in this module: on a loaded 2-core machine the threaded
    scikit-learn references spend most of their time synchronising threads."""
    with threadpool_limits(1):
        yield


# ----------------------------------------------------------------------- helpers
def _inverse_spd(c):
    """Precision matrices for scikit-learn's precisions_init (Cholesky solve, test side)."""
    return np.stack([scipy.linalg.cho_solve(scipy.linalg.cho_factor(ck), np.eye(len(ck)))
                     for ck in c])


def _sklearn_step(X, params, reg):
    w, mu, cov = params
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk = GaussianMixture(len(w), covariance_type="full", max_iter=1, tol=0,
                             reg_covar=reg, weights_init=w, means_init=mu,
                             precisions_init=_inverse_spd(cov), warm_start=True).fit(X)
    return sk.weights_, sk.means_, sk.covariances_


def _our_step(X, params, **kwargs):
    w, mu, cov = params
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        m = PNGaussianMixture(len(w), init="given", weights_init=w, means_init=mu,
                              covariances_init=cov, max_iter=1, tol=0, **kwargs).fit(X)
    assert m.n_iter_ == 1 and m.n_backtracks_ == 0
    return m


def _start(X, k, rng):
    idx = rng.choice(len(X), k, replace=False)
    return (np.full(k, 1.0 / k), X[idx].copy(),
            np.repeat(np.cov(X, rowvar=False)[None], k, axis=0))


def _assert_params_close(a, b, rtol=1e-8):
    for x, y in zip(a, b):
        assert_allclose(x, y, rtol=rtol, atol=rtol * np.abs(y).max())


def _log_p(X, w, mu, cov):
    return logsumexp(np.column_stack([np.log(wk) + multivariate_normal(m, c).logpdf(X)
                                      for wk, m, c in zip(w, mu, cov)]), axis=1)


# ----------------------------------------------------------------------- lambda = 0 == EM
@pytest.mark.parametrize("negative_covariance", ["signed", "positive_scatter"])
@pytest.mark.parametrize("reg_mode", ["add", "clip"])
@pytest.mark.parametrize("k", [1, 2, 4, 6])
def test_em_iterates_equal_sklearn_without_regularisation(k, reg_mode, negative_covariance,
                                                          mixture_factory, sampler):
    rng = np.random.default_rng(k)
    X = sampler(rng, *mixture_factory(rng, 4, 3), 400)
    params = _start(X, k, rng)
    for _ in range(6):
        ours = _our_step(X, params, reg=0.0, reg_mode=reg_mode, standardize=False,
                         negative_covariance=negative_covariance)
        _assert_params_close((ours.weights_, ours.means_, ours.covariances_),
                             _sklearn_step(X, params, 0.0))
        params = (ours.weights_, ours.means_, ours.covariances_)


@pytest.mark.parametrize("k", [2, 5])
def test_em_iterates_equal_sklearn_with_added_diagonal_on_standardised_data(k, sampler,
                                                                            mixture_factory):
    rng = np.random.default_rng(10 + k)
    X = sampler(rng, *mixture_factory(rng, 3, 3), 300) * np.array([100.0, 0.01, 1.0])
    params = _start(X, k, rng)
    for _ in range(5):
        ours = _our_step(X, params, reg=1e-3, reg_mode="add", standardize=True)
        z = (X - ours.center_) / ours.scale_
        s = ours.scale_
        w, mu, cov = params
        ref = _sklearn_step(z, (w, (mu - ours.center_) / s, cov / np.outer(s, s)), 1e-3)
        ours_std = (ours.weights_, (ours.means_ - ours.center_) / s,
                    ours.covariances_ / np.outer(s, s))
        _assert_params_close(ours_std, ref)
        params = (ours.weights_, ours.means_, ours.covariances_)


@pytest.mark.parametrize("k", [3, 6, 10])
def test_em_iterates_equal_sklearn_on_letter_data(k, letter_b):
    rng = np.random.default_rng(k)
    params = _start(letter_b, k, rng)
    for _ in range(5):
        ours = _our_step(letter_b, params, reg=0.0, reg_mode="add", standardize=False)
        _assert_params_close((ours.weights_, ours.means_, ours.covariances_),
                             _sklearn_step(letter_b, params, 0.0))
        params = (ours.weights_, ours.means_, ours.covariances_)


def test_em_fit_on_letters_never_backtracks(letter_b):
    m = PNGaussianMixture(6, random_state=0, max_iter=300).fit(letter_b)
    assert m.converged_ and not m.stalled_
    assert m.n_backtracks_ == 0
    h = np.array(m.objective_history_)
    assert np.all(np.diff(h) >= -1e-13 * np.maximum(1, np.abs(h[:-1])))


def test_empty_negatives_mean_plain_em(rng):
    X = rng.normal(size=(100, 2))
    a = PNGaussianMixture(2, negative_weight=0.5, random_state=0, max_iter=1000).fit(X)
    for empty in ([], np.zeros((0, 2)), None):
        b = PNGaussianMixture(2, negative_weight=0.5, random_state=0, max_iter=1000).fit(X, empty)
        assert_allclose(b.means_, a.means_, rtol=0, atol=0)
        assert b.effective_negative_weight_ == 0.0


def test_negatives_at_lambda_zero_change_nothing(rng):
    X = rng.normal(size=(200, 2))
    V = rng.normal(size=(30, 2)) + 1.0
    a = PNGaussianMixture(3, random_state=0, max_iter=1000).fit(X)
    b = PNGaussianMixture(3, random_state=0, max_iter=1000).fit(X, V)
    assert_allclose(a.means_, b.means_, rtol=0, atol=0)
    assert b.effective_negative_weight_ == 0.0


# ----------------------------------------------------------------------- lambda > 0
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 4), n_features=st.integers(1, 3),
       lam=st.floats(0.01, 0.9), weighting=st.sampled_from(["posterior", "density"]),
       cap=st.sampled_from([0.25, None]), log_scale=st.floats(-3, 3))
def test_pnem_invariants(seed, k, n_features, lam, weighting, cap, log_scale,
                         mixture_factory, sampler):
    rng = np.random.default_rng(seed)
    mix = mixture_factory(rng, 3, n_features)
    U = sampler(rng, *mix, 150) * 10.0 ** log_scale
    V = (sampler(rng, *mix, 40) * 0.5 + rng.normal(size=n_features)) * 10.0 ** log_scale
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        m = PNGaussianMixture(k, negative_weight=lam, negative_weighting=weighting,
                              covariance_cap=cap, random_state=seed, max_iter=30).fit(U, V)
    h = np.array(m.objective_history_)
    assert len(h) == m.n_iter_ + 1
    assert np.all(np.diff(h) >= -100 * np.finfo(float).eps * np.maximum(1, np.abs(h[:-1])))
    assert_allclose(m.weights_.sum(), 1.0, rtol=1e-12)
    assert np.all(m.weights_ > 0)
    assert np.all(np.linalg.eigvalsh(m.covariances_) > 0)
    assert not (m.converged_ and m.stalled_)
    assert m.lower_bound_ == h[-1]


def _one_gaussian_case(rng, shift):
    U = rng.normal(size=(400, 2)) @ np.array([[1.0, 0.0], [0.4, 0.7]])
    V = 0.3 * rng.normal(size=(100, 2)) + np.asarray(shift)
    ubar, vbar = U.mean(0), V.mean(0)
    s_pos = np.cov(U, rowvar=False, bias=True)
    s_neg = np.cov(V, rowvar=False, bias=True)
    return U, V, ubar, vbar, s_pos, s_neg


def _signed(t, ubar, vbar, s_pos, s_neg):
    """Closed-form signed mean and scatter of one Gaussian at ratio t (written naively)."""
    mu = (ubar - t * vbar) / (1 - t)
    du, dv = ubar - mu, vbar - mu
    scat = ((s_pos + np.outer(du, du)) - t * (s_neg + np.outer(dv, dv))) / (1 - t)
    return mu, scat


def test_one_component_matches_closed_form_fixed_point(rng):
    U, V, ubar, vbar, s_pos, s_neg = _one_gaussian_case(rng, [0.5, 0.2])
    lam = 0.3
    m = PNGaussianMixture(1, negative_weight=lam, trust_region=None).fit(U, V)
    mu, scat = _signed(lam, ubar, vbar, s_pos, s_neg)       # one component: t = lambda
    # the cap does not bind here (checked independently)
    assert np.linalg.eigvalsh(scipy.linalg.solve(s_pos, scat)).min() > 0.25
    assert m.converged_ and m.stall_safeguards_ is None
    assert_allclose(m.means_[0], mu, rtol=1e-10, atol=1e-12)
    assert_allclose(m.covariances_[0], scat, rtol=1e-9, atol=1e-12)
    # pushed away from the negatives relative to lambda = 0 (whose mean is ubar)
    assert np.linalg.norm(m.means_[0] - vbar) > np.linalg.norm(ubar - vbar)


def test_one_component_cap_binds_at_the_independent_root(rng):
    U, V, ubar, vbar, s_pos, s_neg = _one_gaussian_case(rng, [1.5, 0.0])
    lam, c = 0.45, 0.25

    def margin(t):   # smallest generalised eigenvalue of (S(t), S+) minus c
        return scipy.linalg.eigh(_signed(t, ubar, vbar, s_pos, s_neg)[1], s_pos,
                                 eigvals_only=True)[0] - c

    assert margin(lam) < 0
    t_star = brentq(margin, 0.0, lam, xtol=1e-14)
    m = PNGaussianMixture(1, negative_weight=lam, covariance_cap=c, trust_region=None).fit(U, V)
    mu, scat = _signed(t_star, ubar, vbar, s_pos, s_neg)
    assert m.cap_engaged_ > 0
    assert_allclose(m.means_[0], mu, rtol=1e-8, atol=1e-10)
    assert_allclose(m.covariances_[0], scat, rtol=1e-7, atol=1e-10)


def _random_resp(rng, n, k):
    return rng.dirichlet(np.ones(k) * 0.5, size=n)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 4), lam=st.floats(0.01, 0.9),
       rho=st.floats(0.05, 1.0), cap=st.sampled_from([None, 0.0, 0.25, 0.6]))
def test_m_step_mass_floor_and_covariance_cap(seed, k, lam, rho, cap):
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(120, 2))
    V = 0.6 * rng.normal(size=(60, 2)) + rng.normal(size=2)
    ru, rv = _random_resp(rng, 120, k), _random_resp(rng, 60, k)
    (w, mu, cov), info = estimate_signed_parameters(U, ru, V, rv, lam, mass_floor=rho,
                                                    covariance_cap=cap, reg=1e-9)
    assert_allclose(w.sum(), 1.0, rtol=1e-12)
    for j in range(k):
        ubar = ru[:, j] @ U / ru[:, j].sum()
        vbar = rv[:, j] @ V / rv[:, j].sum()
        bound = (1 - rho) / rho * np.linalg.norm(ubar - vbar)
        assert np.linalg.norm(mu[j] - ubar) <= bound * (1 + 1e-9) + 1e-12
        du = U - ubar
        s_pos = (ru[:, j] * du.T) @ du / ru[:, j].sum()
        if cap is not None:
            gen = scipy.linalg.eigh(info["signed_scatter"][j], s_pos, eigvals_only=True)
            assert gen[0] >= cap - 1e-8
            if info["cap_active"][j]:       # the largest admissible lambda_k: tight
                assert gen[0] <= cap + 1e-6
        lam_j = info["negative_weights"][j]
        assert 0 <= lam_j <= lam * (1 + 1e-12)
    eig = np.linalg.eigvalsh(cov)     # floor, up to the reconstruction's eps * ||S||
    assert np.all(eig >= 1e-9 - 1e-13 * eig.max(axis=1, keepdims=True))


def test_trust_region_bounds_the_mahalanobis_displacement(rng):
    U = np.concatenate([rng.normal(-2, 0.5, (150, 2)), rng.normal(2, 0.5, (150, 2))])
    V = rng.normal(0, 0.3, (60, 2)) + [2.0, 0.6]
    ref = PNGaussianMixture(2, random_state=0).fit(U)
    kappa = 0.5
    ref_params = (ref.weights_, ref.means_, ref.covariances_)
    m = PNGaussianMixture(2, negative_weight=0.6, trust_region=kappa, covariance_cap=None,
                          trust_region_reference=ref_params, random_state=0).fit(U, V)
    perm = match_components((m.weights_, m.means_, m.covariances_), ref_params)
    assert m.trust_engaged_ > 0
    for j in range(2):
        d = m.means_[j] - ref.means_[perm[j]]
        maha = np.sqrt(d @ scipy.linalg.solve(ref.covariances_[perm[j]], d))
        assert maha <= kappa * (1 + 1e-9)


def test_stall_is_reported_as_a_stall():
    # The two-cluster case of method 3/4: lambda times the right cluster's share of negatives (0.6)
    # exceeds its share of positives (0.5), so L grows as pi_2 -> 0; from pi_2 = 0.1 the
    # mass floor pushes pi_2 back up to 1/3, a descent direction for every step size.
    z = np.sqrt(2) * scipy.special.erfinv(np.linspace(-0.98, 0.98, 50))[:, None]
    U = np.concatenate([z - 4.0, z + 4.0])
    V = z + 4.0
    init = dict(weights_init=[0.9, 0.1], means_init=[[-4.0], [4.0]],
                covariances_init=[[[1.0]], [[1.0]]])
    m = PNGaussianMixture(2, negative_weight=0.6, standardize=False, **init).fit(U, V)
    assert m.stalled_ and not m.converged_
    assert m.n_iter_ == 0 and len(m.objective_history_) == 1
    assert 1 <= m.n_backtracks_ <= 30
    assert_allclose(m.weights_, [0.9, 0.1], rtol=1e-12)
    # the right component's ratio t = min(0.6 * 1 / 0.5, 1 - rho) sits on the mass floor; its
    # negatives have the positives' spread and mean, so the cap is slack (S = S+)
    assert m.stall_safeguards_ == dict(mass_floor=1, covariance_cap=0, trust_region=0)


# ----------------------------------------------------------------------- scoring, state
def test_score_is_the_data_unit_objective(rng):
    U = rng.normal(size=(200, 2)) * [30.0, 0.2] + 5.0
    V = rng.normal(size=(40, 2)) * [30.0, 0.2] + [20.0, 5.2]
    lam = 0.4
    m = PNGaussianMixture(2, negative_weight=lam, random_state=0).fit(U, V)
    direct = (np.mean(_log_p(U, m.weights_, m.means_, m.covariances_))
              - lam * np.mean(_log_p(V, m.weights_, m.means_, m.covariances_)))
    assert_allclose(m.score(U, V), direct, rtol=1e-10)
    log_jac = -np.sum(np.log(m.scale_))
    assert_allclose(m.score(U, V), m.lower_bound_ + (1 - lam) * log_jac, rtol=1e-10)
    assert_allclose(m.score_samples(U), _log_p(U, m.weights_, m.means_, m.covariances_),
                    rtol=1e-10)
    assert_allclose(m.predict_proba(U).sum(axis=1), 1.0, rtol=1e-12)


def test_warm_start_continues_from_the_fitted_parameters(rng):
    X = np.concatenate([rng.normal(-2, 1, (100, 2)), rng.normal(2, 1, (100, 2))])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        m = PNGaussianMixture(2, max_iter=3, tol=0, random_state=0, warm_start=True).fit(X)
        first = list(m.objective_history_)
        m.fit(X)
    assert_allclose(m.objective_history_[0], first[-1], rtol=1e-12)
    full = PNGaussianMixture(2, max_iter=6, tol=0, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        full.fit(X)
    assert_allclose(first + m.objective_history_[1:], full.objective_history_, rtol=1e-12)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), log_scale=st.floats(-3, 3))
def test_fit_is_equivariant_under_feature_scaling(seed, log_scale):
    rng = np.random.default_rng(seed)
    U = np.concatenate([rng.normal(-2, 1, (60, 2)), rng.normal(2, 1, (60, 2))])
    V = rng.normal(0, 0.5, (20, 2)) + [1.5, 0.0]
    a = 10.0 ** log_scale * np.array([1.0, 7.0])
    b = np.array([3.0, -1.0])
    m1 = PNGaussianMixture(2, negative_weight=0.3, random_state=seed).fit(U, V)
    m2 = PNGaussianMixture(2, negative_weight=0.3, random_state=seed).fit(U * a + b, V * a + b)
    assert_allclose(m2.objective_history_, m1.objective_history_, rtol=1e-6, atol=1e-9)
    assert_allclose(m2.means_, m1.means_ * a + b, rtol=1e-6, atol=1e-6 * np.abs(a).max())


def test_convergence_warning_when_max_iter_runs_out(rng):
    X = rng.normal(size=(100, 2))
    with pytest.warns(ConvergenceWarning, match=re.escape(
            "PNGaussianMixture did not converge in max_iter=1 iterations (last improvement "
            "above tol=0); increase max_iter or tol.")):
        PNGaussianMixture(3, max_iter=1, tol=0, random_state=0).fit(X)


@pytest.mark.parametrize("method, args", [("score_samples", (np.zeros((2, 2)),)),
                                          ("predict_proba", (np.zeros((2, 2)),)),
                                          ("score", (np.zeros((2, 2)),))])
def test_not_fitted(method, args):
    msg = ("This PNGaussianMixture instance is not fitted yet; call 'fit' before using this "
           "method.")
    with pytest.raises(NotFittedError, match=re.escape(msg)):
        getattr(PNGaussianMixture(2), method)(*args)


def test_feature_mismatch_after_fit(rng):
    m = PNGaussianMixture(1).fit(rng.normal(size=(20, 2)))
    with pytest.raises(ValueError, match=re.escape(
            "X must have 2 features (as the fitted model), got 3.")):
        m.score_samples(np.zeros((4, 3)))


_GIVEN = dict(weights_init=[0.5, 0.5], means_init=[[0.0, 0.0], [1.0, 1.0]],
              covariances_init=[np.eye(2), np.eye(2)])


@pytest.mark.parametrize("kwargs, data, msg", [
    (dict(n_components=12), None,
     "n_components must be <= the number of positive samples (10), got 12."),
    (dict(negative_weight=1.0), None, "negative_weight must be in [0, 1), got 1.0."),
    (dict(negative_weight=-0.1), None, "negative_weight must be in [0, 1), got -0.1."),
    (dict(mass_floor=0.0), None, "mass_floor must be in (0, 1], got 0.0."),
    (dict(covariance_cap=1.0), None, "covariance_cap must be in [0, 1), got 1.0."),
    (dict(trust_region=0.0), None, "trust_region must be in (0, inf), got 0.0."),
    (dict(reg=-1e-3), None, "reg must be in [0, inf), got -0.001."),
    (dict(tol=-1.0), None, "tol must be in [0, inf), got -1.0."),
    (dict(max_iter=0), None, "max_iter must be in [1, inf), got 0."),
    (dict(init="random"), None,
     "init must be one of 'pnkmeans', 'kmeans', 'phase_bins', 'given', got 'random'."),
    (dict(negative_weighting="prior"), None,
     "negative_weighting must be one of 'posterior', 'density', got 'prior'."),
    (dict(reg_mode="diag"), None, "reg_mode must be one of 'clip', 'add', got 'diag'."),
    (dict(init="given"), None,
     "init='given' requires weights_init, means_init and covariances_init."),
    (dict(means_init=[[0.0, 0.0]]), None,
     "weights_init, means_init and covariances_init must be given together, got only "
     "means_init."),
    (dict(_GIVEN, weights_init=[1.0]), None, "weights_init must have shape (2,), got (1,)."),
    (dict(_GIVEN, weights_init=[0.7, 0.7]), None,
     "weights_init must be non-negative and sum to 1, got sum 1.4."),
    (dict(_GIVEN, means_init=[[0.0, 0.0, 0.0]] * 2), None,
     "means_init must have shape (2, 2), got (2, 3)."),
    (dict(_GIVEN, covariances_init=[np.eye(2)]), None,
     "covariances_init must have shape (2, 2, 2), got (1, 2, 2)."),
    (dict(_GIVEN, covariances_init=[np.eye(2), -np.eye(2)]), None,
     "covariances_init must be positive definite."),
    (dict(_GIVEN, covariances_init=[np.eye(2), [[1.0, 0.5], [0.0, 1.0]]]), None,
     "covariances_init must be symmetric."),
    (dict(negative_weight=0.5, trust_region_reference=([1.0], [[0.0, 0.0]], [np.eye(2)])),
     None, "trust_region_reference weights must have shape (2,), got (1,)."),
    (dict(), (np.full((10, 2), np.nan), None),
     "X_pos must contain only finite values, got 20 NaN or inf."),
    (dict(), (np.zeros((10, 2)), np.zeros((3, 3))),
     "X_neg must have 2 features (as X_pos), got 3."),
    (dict(), (np.zeros((10, 2)), np.array([[np.nan, 0.0]])),
     "X_neg must contain only finite values, got 1 NaN or inf."),
    (dict(), (np.zeros(10), None), "X_pos must be a 2-D array, got shape (10,)."),
])
def test_error_messages(kwargs, data, msg):
    rng = np.random.default_rng(0)
    X_pos, X_neg = data if data is not None else (rng.normal(size=(10, 2)),
                                                  rng.normal(size=(3, 2)))
    args = dict(n_components=2)
    args.update(kwargs)
    with pytest.raises(ValueError, match=re.escape(msg)):
        PNGaussianMixture(**args).fit(X_pos, X_neg)


def test_degenerate_data_without_regularisation_explains_the_remedy():
    X = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])     # collinear: singular covariance
    msg = ("covariances must be positive definite; the fit produced an ill-defined covariance "
           "(for instance from singleton or collapsed samples). Decrease n_components, drop "
           "duplicate samples or increase reg.")
    with pytest.raises(ValueError, match=re.escape(msg)):
        PNGaussianMixture(1, reg=0.0, reg_mode="add").fit(X)


def test_wrong_hyperparameter_type_is_a_type_error(rng):
    with pytest.raises(TypeError, match=re.escape(
            "n_components must be an integer, got 1.5 (float).")):
        PNGaussianMixture(1.5).fit(rng.normal(size=(10, 2)))


def test_warm_start_with_other_feature_count(rng):
    m = PNGaussianMixture(2, warm_start=True, random_state=0).fit(rng.normal(size=(30, 2)))
    with pytest.raises(ValueError, match=re.escape(
            "warm_start needs the fitted shape (2, 3), got means_ of shape (2, 2).")):
        m.fit(rng.normal(size=(30, 3)))
